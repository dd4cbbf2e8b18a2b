//! Pure pursuit on a path given in the robot frame: the supervisor's safe policy.
//!
//! The target is where the path leaves the lookahead circle around the robot, walking forward
//! from the path point closest to the robot (the interpolated circle-polyline intersection).
//! Starting from the closest point, rather than taking the furthest crossing anywhere, keeps a
//! path that bends back past the robot (a hairpin, a U-turn in a corridor) from being cut short.
//! Then `kappa = 2 y / L²` with `L` the distance to the target and `w = v kappa`, clipped to
//! `w_max` (Coulter 1992).
//!
//! Two additions make it a safe policy that always makes progress: a robot farther from the
//! path than the lookahead aims `rejoin_margin` beyond its cross-track error along the path (so
//! it rejoins the path diagonally, moving forward along it, instead of aiming square at the
//! nearest point, which beside a door jamb is along the wall), and a target more than
//! `turn_in_place_angle` off the heading is first turned to in place (a circular robot turning
//! in place never gets closer to anything).

use crate::error::{check_point, check_positive, check_range, PlannerError};

/// Parameters of pure pursuit. Defaults are the paper's safe policy.
#[derive(Debug, Clone, PartialEq)]
pub struct PurePursuitConfig {
    /// Lookahead distance \[m\]. Default 0.3.
    pub lookahead: f32,
    /// Forward speed \[m/s\]. Default 0.5.
    pub speed: f32,
    /// Largest angular speed \[rad/s\]. Default 1.5.
    pub w_max: f32,
    /// Stop (`v = 0, w = 0`) when the path's end is closer than this \[m\]. Default 0.05.
    pub goal_tolerance: f32,
    /// Off the path by more than the lookahead, aim this far beyond the cross-track error \[m\].
    /// Default 0.3.
    pub rejoin_margin: f32,
    /// Turn in place when the target is more than this off the heading \[rad\]. Default 1.0.
    pub turn_in_place_angle: f32,
}

impl Default for PurePursuitConfig {
    fn default() -> Self {
        Self {
            lookahead: 0.3,
            speed: 0.5,
            w_max: 1.5,
            goal_tolerance: 0.05,
            rejoin_margin: 0.3,
            turn_in_place_angle: 1.0,
        }
    }
}

impl PurePursuitConfig {
    /// Checks every field; the error names the field and its valid range.
    pub fn validate(&self) -> Result<(), PlannerError> {
        check_positive("lookahead", self.lookahead, "finite and > 0 [m]")?;
        check_range("speed", self.speed, 0.0, f32::MAX, "finite and >= 0 [m/s]")?;
        check_positive("w_max", self.w_max, "finite and > 0 [rad/s]")?;
        check_range(
            "goal_tolerance",
            self.goal_tolerance,
            0.0,
            f32::MAX,
            "finite and >= 0 [m]",
        )?;
        check_range(
            "rejoin_margin",
            self.rejoin_margin,
            0.0,
            f32::MAX,
            "finite and >= 0 [m]",
        )?;
        check_range(
            "turn_in_place_angle",
            self.turn_in_place_angle,
            0.0,
            std::f32::consts::PI,
            "in [0, pi] [rad]",
        )
    }
}

/// The pure-pursuit command `[v, w]` \[m/s, rad/s\] that follows `path`.
///
/// `path`: robot-frame points \[m\] (x forward, y left), from near the robot to the goal.
/// * The path's end within `goal_tolerance`: stop, `[0, 0]`.
/// * Target: where the path leaves the lookahead circle after the point closest to the robot;
///   the path's end if it never does. A robot farther than the lookahead from the path uses
///   the circle of radius `cross-track error + rejoin_margin` instead (to rejoin it ahead).
/// * Target more than `turn_in_place_angle` off the heading (always when it is behind):
///   turn in place toward it, `[0, ±w_max]`.
/// * Otherwise `[v, v * 2 y / L²]` with `v = speed`, slowed to `w_max / |kappa|` where the arc
///   is tighter than `w_max` allows at `speed` (the robot stays on the arc instead of skidding
///   wide of it).
pub fn pure_pursuit(path: &[[f32; 2]], cfg: &PurePursuitConfig) -> Result<[f32; 2], PlannerError> {
    cfg.validate()?;
    let (&end, _) = path
        .split_last()
        .ok_or(PlannerError::EmptyPath("pure pursuit"))?;
    for (i, &p) in path.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            check_point(&format!("path[{i}]"), p)?;
        }
    }
    if norm2(end) <= cfg.goal_tolerance * cfg.goal_tolerance {
        return Ok([0.0, 0.0]);
    }
    let [x, y] = target_point(path, cfg.lookahead, cfg.rejoin_margin);
    let l2 = x * x + y * y;
    if x < 0.0 || y.atan2(x).abs() > cfg.turn_in_place_angle {
        let sign = if y < 0.0 { -1.0 } else { 1.0 };
        return Ok([0.0, sign * cfg.w_max]);
    }
    if l2 <= f32::EPSILON {
        return Ok([0.0, 0.0]);
    }
    let kappa = 2.0 * y / l2;
    // Slow down where the arc is tighter than w_max allows, so the robot still follows it.
    let v = if kappa.abs() * cfg.speed > cfg.w_max {
        cfg.w_max / kappa.abs()
    } else {
        cfg.speed
    };
    Ok([v, (v * kappa).clamp(-cfg.w_max, cfg.w_max)])
}

/// The pursuit target on `path` for lookahead `l` and rejoin margin (see [`pure_pursuit`]).
pub(crate) fn target_point(path: &[[f32; 2]], l: f32, rejoin_margin: f32) -> [f32; 2] {
    let end = path[path.len() - 1];
    if path.len() == 1 {
        return end;
    }
    // Closest point: segment index and parameter.
    let (mut best_d2, mut seg, mut t_seg) = (f32::INFINITY, 0usize, 0.0f32);
    for (i, ab) in path.windows(2).enumerate() {
        let (a, b) = (ab[0], ab[1]);
        let d = [b[0] - a[0], b[1] - a[1]];
        let dd = norm2(d);
        let t = if dd > 0.0 {
            (-(a[0] * d[0] + a[1] * d[1]) / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = [a[0] + t * d[0], a[1] + t * d[1]];
        let d2 = norm2(q);
        if d2 < best_d2 {
            (best_d2, seg, t_seg) = (d2, i, t);
        }
    }
    let l = if best_d2 > l * l {
        best_d2.sqrt() + rejoin_margin
    } else {
        l
    };
    let l2 = l * l;
    if best_d2 >= l2 {
        // Only with rejoin_margin = 0: aim at the closest point.
        let (a, b) = (path[seg], path[seg + 1]);
        return [a[0] + t_seg * (b[0] - a[0]), a[1] + t_seg * (b[1] - a[1])];
    }
    // Walk forward to the first exit from the circle.
    for (i, ab) in path.windows(2).enumerate().skip(seg) {
        let (a, b) = (ab[0], ab[1]);
        if norm2(b) < l2 {
            continue;
        }
        // |a + t d|² = l², larger root: the exit (the segment's part from t_seg is inside).
        let d = [b[0] - a[0], b[1] - a[1]];
        let qa = norm2(d);
        let qb = a[0] * d[0] + a[1] * d[1];
        let qc = norm2(a) - l2;
        let disc = (qb * qb - qa * qc).max(0.0);
        let t0 = if i == seg { t_seg } else { 0.0 };
        let t = ((-qb + disc.sqrt()) / qa).clamp(t0, 1.0);
        return [a[0] + t * d[0], a[1] + t * d[1]];
    }
    end
}

#[inline]
fn norm2(p: [f32; 2]) -> f32 {
    p[0] * p[0] + p[1] * p[1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn target_interpolates_the_circle_crossing() {
        // Straight path along x: the target is (L, 0); with an offset y0 it is (sqrt(L²-y0²), y0).
        let path = [[-1.0, 0.1], [2.0, 0.1]];
        let t = target_point(&path, 0.3, 0.3);
        assert!((t[0] - (0.09f32 - 0.01).sqrt()).abs() < 1e-5 && (t[1] - 0.1).abs() < 1e-6);
        // Whole path inside the circle: aim at the end.
        assert_eq!(
            target_point(&[[0.0, 0.0], [0.1, 0.05]], 0.3, 0.3),
            [0.1, 0.05]
        );
        // Robot 1 m from the path (more than L): the circle grows to 1 + 0.3 m, so the target
        // lies ahead along the path, not square across at the closest point.
        let t = target_point(&[[-1.0, 1.0], [1.0, 1.0]], 0.3, 0.3);
        assert!((t[0] - (1.69f32 - 1.0).sqrt()).abs() < 1e-5 && (t[1] - 1.0).abs() < 1e-6);
        // No margin: the closest point itself.
        let t = target_point(&[[-1.0, 1.0], [1.0, 1.0]], 0.3, 0.0);
        assert!((t[0]).abs() < 1e-6 && (t[1] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn hairpin_returning_past_the_robot_is_not_cut() {
        // Out along y = 0, back along y = 0.2: the furthest crossing would be on the way back.
        let path = [[0.0, 0.0], [2.0, 0.0], [2.0, 0.2], [-1.0, 0.2]];
        let t = target_point(&path, 0.3, 0.3);
        assert!((t[0] - 0.3).abs() < 1e-5 && t[1].abs() < 1e-6, "{t:?}");
    }

    #[test]
    fn command_is_v_times_two_y_over_l_squared() {
        let cfg = PurePursuitConfig::default();
        // A single point at distance 0.25 (inside the lookahead), 37° off: aimed at directly;
        // the arc (kappa = 4.8 /m) is tighter than 1.5 rad/s allows at 0.5 m/s: slowed down.
        let p = [0.2f32, 0.15f32];
        let [v, w] = pure_pursuit(&[p], &cfg).unwrap();
        let kappa: f32 = 2.0 * 0.15 / (0.2 * 0.2 + 0.15 * 0.15);
        assert!((v - 1.5 / kappa).abs() < 1e-6, "v {v}");
        assert!((w - 1.5).abs() < 1e-6, "w {w}");
        // A point needing less than w_max: exact, unclipped.
        let [v, w] = pure_pursuit(&[[0.3, 0.02]], &cfg).unwrap();
        let expected = 0.5 * 2.0 * 0.02 / (0.09 + 0.0004);
        assert_eq!(v, 0.5);
        assert!((w - expected).abs() < 1e-6, "w {w} expected {expected}");
    }

    #[test]
    fn turns_in_place_toward_a_target_behind_and_stops_at_the_end() {
        let cfg = PurePursuitConfig::default();
        assert_eq!(pure_pursuit(&[[-0.5, -0.1]], &cfg).unwrap(), [0.0, -1.5]);
        assert_eq!(pure_pursuit(&[[-0.5, 0.1]], &cfg).unwrap(), [0.0, 1.5]);
        assert_eq!(
            pure_pursuit(&[[0.3, 0.0], [0.03, 0.0]], &cfg).unwrap(),
            [0.0, 0.0]
        );
        assert!(matches!(
            pure_pursuit(&[], &cfg),
            Err(PlannerError::EmptyPath(_))
        ));
        assert!(pure_pursuit(&[[f32::NAN, 0.0]], &cfg).is_err());
    }

    #[test]
    fn turns_in_place_first_when_the_target_is_far_off_the_heading() {
        let cfg = PurePursuitConfig::default();
        // 60° to the left (more than the 1 rad default): turn in place.
        let (s, c) = 60f32.to_radians().sin_cos();
        assert_eq!(
            pure_pursuit(&[[0.3 * c, 0.3 * s]], &cfg).unwrap(),
            [0.0, 1.5]
        );
        assert_eq!(
            pure_pursuit(&[[0.3 * c, -0.3 * s]], &cfg).unwrap(),
            [0.0, -1.5]
        );
        // 50°: drive along the arc (slowly: it is tight).
        let (s, c) = 50f32.to_radians().sin_cos();
        assert!(pure_pursuit(&[[0.3 * c, 0.3 * s]], &cfg).unwrap()[0] > 0.0);
    }
}
