//! What the planners that model the robot as a holonomic agent (ORCA, the social-force robot)
//! share: the carrot on the path they head for, and their velocity vector turned into a
//! differential drive's `(v, w)` within the robot's limits; the checks of their inputs, their
//! legality and the people they keep.

use crate::costmap::{CostmapView, INSCRIBED};
use crate::error::{check_point, PlannerError};
use crate::local::PersonState;

/// The checks of one `plan` call's inputs: the costmap, the goal, the velocity and every path
/// point finite (the first bad one named).
pub(crate) fn check_plan_inputs(
    costmap: &CostmapView,
    path: &[[f32; 2]],
    goal: [f32; 2],
    velocity: [f32; 2],
) -> Result<(), PlannerError> {
    costmap.validate()?;
    check_point("goal", goal)?;
    check_point("velocity", velocity)?;
    if let Some(k) = path
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        check_point(&format!("path[{k}]"), path[k])?;
    }
    Ok(())
}

/// Whether the robot may move: not inside an inscribed cell (touching something), where the
/// control step backs off, as for DWA and MPPI.
pub(crate) fn legal_here(costmap: &CostmapView) -> bool {
    costmap.cost_at([0.0, 0.0]).is_none_or(|c| c < INSCRIBED)
}

/// `people` into `kept`, those with a finite position and velocity only.
pub(crate) fn keep_finite_people(kept: &mut Vec<PersonState>, people: &[PersonState]) {
    kept.clear();
    kept.extend(
        people
            .iter()
            .filter(|p| p.position.iter().chain(&p.velocity).all(|x| x.is_finite())),
    );
}

/// The carrot: the first `path` point at least `lookahead` \[m\] from the robot (the frame's
/// origin), else the path's last point, else `goal` (an empty path).
pub fn path_carrot(path: &[[f32; 2]], goal: [f32; 2], lookahead: f32) -> [f32; 2] {
    let far = lookahead * lookahead;
    path.iter()
        .copied()
        .find(|p| p[0] * p[0] + p[1] * p[1] >= far)
        .or_else(|| path.last().copied())
        .unwrap_or(goal)
}

/// A differential drive's limits, for [`Unicycle::command`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unicycle {
    /// Largest linear velocity \[m/s\] (the lowest is 0: no reversing).
    pub v_max: f32,
    /// Largest |angular velocity| \[rad/s\].
    pub w_max: f32,
    /// Linear acceleration limit \[m/s²\].
    pub acc_v: f32,
    /// Angular acceleration limit \[rad/s²\].
    pub acc_w: f32,
    /// Control period \[s\]: one command holds this long.
    pub control_period: f32,
    /// Turn rate per radian of heading error \[1/s\].
    pub turn_gain: f32,
}

impl Unicycle {
    /// The command for robot-frame velocity `u` \[m/s\] from the measured `velocity` `[v, w]`:
    /// turn toward `u` at `turn_gain` times the heading error, drive at `u`'s component along
    /// the heading (none while `u` points behind), both clipped to the limits and to what one
    /// control period of acceleration reaches.
    pub fn command(&self, u: [f32; 2], velocity: [f32; 2]) -> [f32; 2] {
        let speed = u[0].hypot(u[1]);
        let (v_want, w_want) = if speed < 1e-6 {
            (0.0, 0.0)
        } else {
            let heading_error = u[1].atan2(u[0]);
            (u[0].max(0.0), self.turn_gain * heading_error)
        };
        let dv = self.acc_v * self.control_period;
        let dw = self.acc_w * self.control_period;
        let v = v_want
            .clamp(velocity[0] - dv, velocity[0] + dv)
            .clamp(0.0, self.v_max);
        let w = w_want
            .clamp(velocity[1] - dw, velocity[1] + dw)
            .clamp(-self.w_max, self.w_max);
        [v, w]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROBOT: Unicycle = Unicycle {
        v_max: 1.5,
        w_max: 1.5,
        acc_v: 2.5,
        acc_w: 3.2,
        control_period: 0.1,
        turn_gain: 2.0,
    };

    #[test]
    fn the_carrot_is_the_first_point_past_the_lookahead() {
        let path = [[0.2, 0.0], [0.6, 0.0], [1.1, 0.1], [1.6, 0.2]];
        assert_eq!(path_carrot(&path, [9.0, 9.0], 1.0), [1.1, 0.1]);
        assert_eq!(path_carrot(&path, [9.0, 9.0], 5.0), [1.6, 0.2]);
        assert_eq!(path_carrot(&[], [9.0, 9.0], 1.0), [9.0, 9.0]);
    }

    #[test]
    fn commands_follow_the_vector_within_the_limits() {
        // Ahead at full speed, already moving: full speed, no turn.
        assert_eq!(ROBOT.command([1.5, 0.0], [1.5, 0.0]), [1.5, 0.0]);
        // From rest: one period of acceleration.
        let c = ROBOT.command([1.5, 0.0], [0.0, 0.0]);
        assert!((c[0] - 0.25).abs() < 1e-6 && c[1] == 0.0, "{c:?}");
        // Left and behind: no forward speed, the fastest reachable left turn.
        let c = ROBOT.command([-1.0, 0.5], [0.0, 0.0]);
        assert!(c[0] == 0.0 && (c[1] - 0.32).abs() < 1e-6, "{c:?}");
        // Right of the heading: turn right, drive the forward component, never past v_max.
        let c = ROBOT.command([3.0, -1.0], [1.5, -1.5]);
        assert!(c[0] == 1.5 && c[1] < 0.0 && c[1] >= -1.5, "{c:?}");
        // Standing still is a stop.
        assert_eq!(ROBOT.command([0.0, 0.0], [0.0, 0.0]), [0.0, 0.0]);
    }
}
