//! nav_core's engine: the simulated hospital and its hot paths, in plain Rust.
//!
//! - [`grid`]: the static occupancy grid, its feature transform and merged wall rectangles.
//! - [`astar`]: the global planner and waypoint extraction.
//! - [`sensing`]: the lidar and the egocentric costmap image.
//! - [`social_force`]: the pedestrians' force model.
//! - [`world`]: one rapier2d world (config, the shared static map, physics, crowd) and
//!   [`batch`]: many worlds stepped in parallel.
//! - [`task`] and [`control`]: the navigation episode and the one control step (costmap,
//!   waypoint, DWA expert, safe layer) that the env and the robot share.
//! - [`delay`]: actuation-delay compensation (the state predicted when a command applies).
//! - [`tracking`]: people from the lidar (scan clusters, gated nearest neighbour, a
//!   constant-velocity Kalman filter per track).
//! - [`social`]: people for the robot's layers, the social costmap layer and reward term.
//! - [`settings`]: what each setting is declared as besides its value (unit, meaning, valid
//!   range), read by the bindings and the robot node's parameters.
//!
//! Python bindings live in a separate crate; nothing here knows about Python.
#![warn(missing_docs)]

#[macro_use]
mod fields;
pub mod astar;
pub mod batch;
pub mod control;
pub mod crowd_models;
pub mod delay;
pub mod error;
pub mod grid;
pub mod raycast;
pub mod sensing;
pub mod settings;
pub mod social;
pub mod social_force;
pub mod task;
pub mod tracking;
pub mod world;

pub use astar::{waypoint_ahead, AStar, CostGrid, Path, PlannerConfig};
pub use batch::BatchWorld;
pub use control::{scan_clearance, ControlConfig, ControlStep, Replanner, Sensing, REJOIN_AHEAD};
pub use crowd_models::{CrowdModel, OrcaConfig, TtcConfig};
pub use error::{EngineError, Result};
pub use grid::{Grid, Rect};
pub use sensing::{CostmapBuilder, CostmapConfig, LidarConfig};
pub use settings::{Bounds, Setting};
pub use social::{PeopleCostConfig, PersonState, SocialRewardConfig};
pub use social_force::SocialForceConfig;
pub use task::{DistanceReference, NavTask, RewardKind, StepInfo, TaskConfig};
pub use tracking::{PeopleTracker, ScanGeometry, TrackedPerson, TrackerConfig};
pub use world::{
    Contacts, ConversationSpec, CrowdConfig, GroupConfig, KindConfig, PedestrianScript, PersonKind,
    PerturbConfig, QueueEvent, QueueSpec, Reaction, ReactionConfig, RobotConfig, ScriptEnd,
    ScriptPoint, StaticMap, Timing, World, WorldConfig,
};
