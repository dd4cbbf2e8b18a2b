//! Local planners of nav_core, in plain Rust over slices (no Python in here):
//!
//! * [`LocalPlanner`]: the interface of the expert's local planner, [`LocalPlannerConfig`] its
//!   settings (which planner, chosen by name, and each planner's own).
//! * [`dwa_plan`]: the Dynamic Window Approach as ROS `dwa_local_planner`, the expert.
//! * [`MppiPlanner`]: Model Predictive Path Integral control as Nav2's
//!   `nav2_mppi_controller`.
//! * [`OrcaPlanner`]: the robot as an ORCA agent among the people (`dodgy_2d`).
//! * [`SocialForcePlanner`]: the robot as one more pedestrian of the social force model.
//! * [`pure_pursuit`]: the supervisor's safe policy.
//! * [`backoff`]: moving away from what is close, after checking the way.
//! * [`SafetyController`]: both of them with the memory that keeps them making progress.
//!
//! Frames and layouts follow `docs/conventions.md`: the costmap is the robot-centred,
//! heading-up image ([`CostmapView`]); paths are `[x, y]` points in the robot frame (x forward,
//! y left) \[m\], ordered from near the robot to the goal; commands are `[v, w]` \[m/s, rad/s\].
#![warn(missing_docs)]

mod backoff;
mod costmap;
mod dwa;
mod error;
pub mod forces;
mod holonomic;
mod local;
mod mppi;
mod orca;
mod pure_pursuit;
mod safety;
mod social_force;

pub use backoff::{backoff, BackoffConfig, BackoffMode};
pub use costmap::{CostmapView, INSCRIBED, LETHAL};
pub use dwa::{
    dwa_plan, dwa_plan_with_trajectories, DwaConfig, DwaPlanner, DwaResult, ScoredTrajectory,
};
pub use error::PlannerError;
pub use holonomic::{path_carrot, Unicycle};
pub use local::{
    LocalCommand, LocalPlanner, LocalPlannerConfig, MotionLimits, PersonState, PlannerKind,
};
pub use mppi::{MppiConfig, MppiPlanner, MppiResult};
pub use orca::{OrcaPlanner, OrcaPlannerConfig};
pub use pure_pursuit::{pure_pursuit, PurePursuitConfig};
pub use safety::{
    command_clearance, EscalationConfig, MotionWindow, SafetyActions, SafetyConfig,
    SafetyController, Scan, COMMAND_HORIZON_RANGE,
};
pub use social_force::{SocialForcePlanner, SocialForcePlannerConfig};
