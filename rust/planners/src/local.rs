//! The local-planner interface: what the control step's expert is, whichever algorithm it runs.
//!
//! Two halves, on purpose:
//! * [`LocalPlanner`], a trait: the running planner (its settings, scratch memory and state),
//!   held as `Box<dyn LocalPlanner>`, so the control step never names an algorithm and a caller
//!   may plug in its own.
//! * [`LocalPlannerConfig`], plain data: which planner runs ([`PlannerKind`], chosen by name)
//!   and every planner's settings. Data and not a trait object, so the task settings stay
//!   `Clone + PartialEq + Debug` and every planner's fields stay tunable by dotted name,
//!   whichever one runs.
//!
//! A new planner: its module implementing [`LocalPlanner`], a [`PlannerKind`] variant with its
//! name, its settings field here with the arms in [`LocalPlannerConfig`]'s methods, and its
//! dotted field names in the engine's task settings (docs/design.md, "Extending nav_core").

use crate::costmap::CostmapView;
use crate::dwa::{DwaConfig, DwaPlanner};
use crate::error::PlannerError;
use crate::mppi::{MppiConfig, MppiPlanner};
use crate::orca::{OrcaPlanner, OrcaPlannerConfig};
use crate::social_force::{SocialForcePlanner, SocialForcePlannerConfig};

/// One local-planner decision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalCommand {
    /// Linear velocity \[m/s\].
    pub v: f32,
    /// Angular velocity \[rad/s\], counter-clockwise positive.
    pub w: f32,
    /// Whether the planner found a legal motion. False: `(v, w)` is its fallback, and the
    /// control step's expert backs off instead (the robot is inside an inscribed cell).
    pub legal: bool,
}

/// One person as a planner is told about them, in the robot frame (x forward, y left).
///
/// In the simulator the engine's `people_ground_truth` fills these from the simulated people
/// the lidar sees (privileged information: exact positions and velocities); a people tracker
/// over the scan can fill them on a robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonState {
    /// Centre \[m\].
    pub position: [f32; 2],
    /// Velocity \[m/s\] (the person's own, not relative to the robot).
    pub velocity: [f32; 2],
    /// Body radius \[m\].
    pub radius: f32,
}

impl PersonState {
    /// Whether robot-frame point `p` lies on this person's body grown by `margin` \[m\]:
    /// the costmap's lidar hits that are this person and not a static obstacle.
    pub fn covers(&self, p: [f32; 2], margin: f32) -> bool {
        let (dx, dy) = (p[0] - self.position[0], p[1] - self.position[1]);
        dx * dx + dy * dy <= (self.radius + margin).powi(2)
    }
}

/// A local planner: from the costmap, the path, the goal and the velocity to a command.
///
/// Frames as the crate docs say: `costmap` robot-centred and heading-up, `path` robot-frame
/// points from near the robot to the goal (possibly empty), `goal` the current waypoint in the
/// robot frame, `velocity` the measured `[v, w]`. The pose is the frame's origin: the caller
/// transforms path and goal into it. An implementation validates its settings when built and
/// its inputs on every call, and should not allocate after its first call. `Send + Sync`: the
/// tasks of a batch step on several threads, and Python objects hold control steps.
pub trait LocalPlanner: Send + Sync {
    /// The planner's name, as [`PlannerKind::name`] spells it.
    fn name(&self) -> &'static str;

    /// One decision.
    fn plan(
        &mut self,
        costmap: &CostmapView,
        path: &[[f32; 2]],
        goal: [f32; 2],
        velocity: [f32; 2],
    ) -> Result<LocalCommand, PlannerError>;

    /// A new episode: forget anything carried from the previous decisions (a warm start), so
    /// an episode's commands do not depend on the episodes run before it. Stateless planners
    /// keep the default, which does nothing.
    fn reset(&mut self) {}

    /// Whether the planner reads people ([`LocalPlanner::set_people`]): the control step
    /// gathers them only for a planner that does, so the others cost nothing more.
    fn uses_people(&self) -> bool {
        false
    }

    /// The people around the robot for the next decisions (robot frame, the frame `plan`
    /// gets). Planners that do not read people keep the default, which ignores them.
    fn set_people(&mut self, _people: &[PersonState]) {}
}

/// Which local planner the expert runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlannerKind {
    /// The Dynamic Window Approach ([`DwaPlanner`]).
    #[default]
    Dwa,
    /// Model Predictive Path Integral control, as Nav2's ([`MppiPlanner`]).
    Mppi,
    /// The robot as an ORCA agent among the people it is told about ([`OrcaPlanner`]).
    Orca,
    /// The robot as one more pedestrian of the social force model ([`SocialForcePlanner`]).
    SocialForce,
}

impl PlannerKind {
    /// Every kind with its name, the one list the settings parsers read.
    pub const ALL: &'static [(&'static str, PlannerKind)] = &[
        ("dwa", PlannerKind::Dwa),
        ("mppi", PlannerKind::Mppi),
        ("orca", PlannerKind::Orca),
        ("social_force", PlannerKind::SocialForce),
    ];

    /// The kind's name in the settings (`"dwa"`).
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, k)| *k == self)
            .map(|(n, _)| *n)
            .expect("every kind is listed in ALL")
    }

    /// The kind called `name`, `None` for an unknown name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, k)| *k)
    }
}

/// Costmap radius \[m\] that [`LocalPlannerConfig::for_robot`] sizes MPPI for (the default
/// 6 m costmap; a task on another costmap sizes it again).
const MPPI_COSTMAP_RADIUS: f32 = 3.0;

/// The robot's limits that the planners' defaults follow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionLimits {
    /// Largest linear velocity \[m/s\].
    pub v_max: f32,
    /// Largest angular speed \[rad/s\].
    pub w_max: f32,
    /// Linear acceleration limit \[m/s²\].
    pub acc_v: f32,
    /// Angular acceleration limit \[rad/s²\].
    pub acc_w: f32,
    /// Control period \[s\].
    pub control_period: f32,
}

/// The local planners' settings: which one runs and each one's own settings.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LocalPlannerConfig {
    /// The planner that runs.
    pub kind: PlannerKind,
    /// DWA's settings.
    pub dwa: DwaConfig,
    /// MPPI's settings.
    pub mppi: MppiConfig,
    /// ORCA's settings.
    pub orca: OrcaPlannerConfig,
    /// The social-force robot's settings.
    pub social_force: SocialForcePlannerConfig,
}

impl LocalPlannerConfig {
    /// The defaults for a robot with `limits`: DWA samples up to the robot's limits in a
    /// dynamic window sized by the control period (`v_min` stays 0: DWA does not plan
    /// reversing, as ROS' `min_vel_x`); MPPI's motion model takes the robot's velocity and
    /// acceleration limits, its warm start shifts by the control period, and its horizon,
    /// noise and control cost are sized for `v_max` on the default 6 m costmap
    /// ([`MppiConfig::sized_for`]; its `v_min` stays Nav2's -0.35 m/s); ORCA takes the
    /// velocity and acceleration limits and the control period as its time step (its
    /// footprint radius is the engine's to set: `MotionLimits` has none); the social-force
    /// robot the same limits, its desired speed `v_max`.
    pub fn for_robot(limits: &MotionLimits) -> Self {
        Self {
            kind: PlannerKind::default(),
            dwa: DwaConfig {
                v_max: limits.v_max,
                w_max: limits.w_max,
                acc_v: limits.acc_v,
                acc_w: limits.acc_w,
                control_period: limits.control_period,
                ..DwaConfig::default()
            },
            mppi: MppiConfig {
                v_max: limits.v_max,
                w_max: limits.w_max,
                acc_v: limits.acc_v,
                acc_w: limits.acc_w,
                control_period: limits.control_period,
                ..MppiConfig::default()
            }
            .sized_for(MPPI_COSTMAP_RADIUS),
            orca: OrcaPlannerConfig {
                v_max: limits.v_max,
                w_max: limits.w_max,
                acc_v: limits.acc_v,
                acc_w: limits.acc_w,
                control_period: limits.control_period,
                ..OrcaPlannerConfig::default()
            },
            social_force: SocialForcePlannerConfig {
                v_max: limits.v_max,
                w_max: limits.w_max,
                acc_v: limits.acc_v,
                acc_w: limits.acc_w,
                control_period: limits.control_period,
                speed: limits.v_max,
                ..SocialForcePlannerConfig::default()
            },
        }
    }

    /// Checks every planner's settings, not only the running one's: a wrong value is reported
    /// when it is set, not when the kind is switched later.
    pub fn validate(&self) -> Result<(), PlannerError> {
        self.dwa.validate()?;
        self.mppi.validate()?;
        self.orca.validate()?;
        self.social_force.validate()
    }

    /// The running planner of kind `self.kind` (its settings validated).
    pub fn build(&self) -> Result<Box<dyn LocalPlanner>, PlannerError> {
        match self.kind {
            PlannerKind::Dwa => Ok(Box::new(DwaPlanner::new(self.dwa.clone())?)),
            PlannerKind::Mppi => Ok(Box::new(MppiPlanner::new(self.mppi.clone())?)),
            PlannerKind::Orca => Ok(Box::new(OrcaPlanner::new(self.orca.clone())?)),
            PlannerKind::SocialForce => Ok(Box::new(SocialForcePlanner::new(
                self.social_force.clone(),
            )?)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_round_trip_through_their_names() {
        for &(name, kind) in PlannerKind::ALL {
            assert_eq!(kind.name(), name);
            assert_eq!(PlannerKind::from_name(name), Some(kind));
            let cfg = LocalPlannerConfig {
                kind,
                ..LocalPlannerConfig::default()
            };
            assert_eq!(cfg.build().unwrap().name(), name);
        }
        assert_eq!(PlannerKind::from_name("teb"), None);
    }

    /// Through the trait, DWA answers exactly as called directly.
    #[test]
    fn the_trait_object_plans_as_dwa() {
        let data = vec![0u8; 60 * 60];
        let map = CostmapView::new(&data, 60, 0.1).unwrap();
        let path = [[0.5, 0.1], [1.5, 0.4], [2.5, 0.9]];
        let mut boxed = LocalPlannerConfig::default().build().unwrap();
        let mut direct = DwaPlanner::new(DwaConfig::default()).unwrap();
        for vel in [[0.0, 0.0], [0.8, 0.1], [1.2, -0.5]] {
            let a = boxed.plan(&map, &path, path[2], vel).unwrap();
            let b = direct.plan(&map, &path, path[2], vel).unwrap();
            assert_eq!((a.v, a.w, a.legal), (b.v, b.w, b.legal));
        }
    }
}
