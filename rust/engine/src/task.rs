//! The navigation task on top of a world: a route (start -> goal), the A* path, waypoints 2 m
//! ahead, the paper's rewards, termination/truncation, and the three reference actions at every
//! state: the expert (a local planner, DWA by default), pure pursuit (the safe policy) and
//! back-off.

use nav_core_planners::{CostmapView, LocalPlannerConfig, MotionLimits, SafetyConfig, Scan};
use rayon::prelude::*;

use crate::control::{dist, scan_clearance, ControlConfig, ControlStep, Sensing};
use crate::error::{check_range, config_error, Result};
use crate::sensing::CostmapBuilder;
use crate::social::{
    people_ground_truth, people_seen, social_reward, PeopleCostConfig, RobotMotion,
    SocialRewardConfig,
};
use crate::tracking::TrackerConfig;
use crate::world::{World, WorldConfig};

/// Which of the paper's reward functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RewardKind {
    /// (1): step penalty + r_collision + signed progress toward the waypoint.
    Dense,
    /// (2): step penalty + r_collision + a bonus per waypoint reached.
    Sparse,
}

/// From where obstacle distances are measured for r_collision and the critical flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DistanceReference {
    /// From the footprint's edge (ours, the default): contact at 0 m.
    Footprint,
    /// From the robot centre, as the lidar measures (the authors' code): the footprint
    /// distance plus the robot radius.
    Centre,
}

/// Episode and reward settings (defaults from the paper and docs/design.md).
#[derive(Debug, Clone, PartialEq)]
pub struct TaskConfig {
    /// The reward function.
    pub reward: RewardKind,
    /// Steps before truncation.
    pub max_steps: u32,
    /// A new waypoint is the first path point this far ahead [m].
    pub waypoint_lookahead: f32,
    /// A waypoint (and the goal) counts as reached within this distance [m].
    pub waypoint_tolerance: f32,
    /// Penalty per step.
    pub step_penalty: f32,
    /// Sparse bonus per waypoint reached.
    pub waypoint_bonus: f32,
    /// r_collision = -(|v| + 1) while the footprint is closer than this to an obstacle [m].
    pub collision_distance: f32,
    /// Reward added in each step the robot touches a wall (<= 0; 0, the default, leaves the
    /// paper's reward as it was). r_collision is the same at 0.49 m as in contact, so without
    /// it the critic cannot tell touching a wall from passing near one (docs/learning.md).
    pub wall_contact_penalty: f32,
    /// A step is critical when the footprint is closer than this [m].
    pub critical_distance: f32,
    /// What `collision_distance` and `critical_distance` are measured from.
    pub distance_reference: DistanceReference,
    /// Re-plan when the robot is farther than this from its path [m].
    pub replan_distance: f32,
    /// Recovery (move_base style): the robot counts as stuck when it moved less than
    /// `stuck_distance` [m] over the last `stuck_steps` steps while closer than
    /// `critical_distance` to an obstacle; the expert then backs off for
    /// `recovery_steps` steps before its planner resumes.
    pub stuck_steps: u32,
    /// See `stuck_steps` [m].
    pub stuck_distance: f32,
    /// See `stuck_steps`.
    pub recovery_steps: u32,
    /// The expert's local planner (DWA by default) and each planner's settings.
    pub planner: LocalPlannerConfig,
    /// The safe policy (pure pursuit), the back-off and their escalation.
    pub safety: SafetyConfig,
    /// The people tracker over the scan (`tracking.*`; the env's `people_source="tracker"`
    /// and the robot node run it; the step itself does not).
    pub tracking: TrackerConfig,
    /// The social layer in the costmap the expert's planner reads (off by default; the
    /// policy's observation never shows it).
    pub people_cost: PeopleCostConfig,
    /// The social reward term (off by default).
    pub social: SocialRewardConfig,
    /// 1: the control step compensates the actuation delay (`actuation.delay_steps`): the
    /// expert, the safe and back-off actions and the scan clearance are computed for the state
    /// predicted when the next command applies, after the commands still in flight
    /// ([`crate::delay`]). 0 (the default): for the state sensed.
    pub delay_compensation: u32,
}

impl Default for TaskConfig {
    /// The settings for the default world ([`TaskConfig::for_world`]).
    fn default() -> Self {
        Self::for_world(&WorldConfig::default())
    }
}

impl TaskConfig {
    /// The default settings for `world`: the local planners follow the robot's limits
    /// ([`LocalPlannerConfig::for_robot`]; DWA samples them: `dwa.v_max`, `dwa.w_max`,
    /// `dwa.acc_v`, `dwa.acc_w` follow `robot.*`) in a dynamic window sized by the
    /// world's control period, and the safe policy turns at most at `robot.w_max`
    /// (`pure_pursuit.w_max`). Overrides of those keys, applied afterwards, win. `dwa.v_min`
    /// stays 0 whatever `robot.v_min` (DWA does not plan reversing, as ROS's `min_vel_x`).
    pub fn for_world(world: &WorldConfig) -> Self {
        let r = &world.robot;
        let mut safety = SafetyConfig::default();
        safety.pursuit.w_max = r.w_max;
        Self {
            reward: RewardKind::Sparse,
            max_steps: 400,
            waypoint_lookahead: 2.0,
            waypoint_tolerance: 0.5,
            step_penalty: -0.5,
            waypoint_bonus: 10.0,
            collision_distance: 0.5,
            wall_contact_penalty: 0.0,
            critical_distance: 0.3,
            distance_reference: DistanceReference::Footprint,
            replan_distance: 1.0,
            stuck_steps: 30,
            stuck_distance: 0.15,
            recovery_steps: 10,
            planner: mppi_for_world(
                LocalPlannerConfig::for_robot(&MotionLimits {
                    v_max: r.v_max,
                    w_max: r.w_max,
                    acc_v: r.acc_v,
                    acc_w: r.acc_w,
                    control_period: world.timing.control_period,
                }),
                world,
            ),
            safety,
            tracking: TrackerConfig::default(),
            people_cost: PeopleCostConfig::default(),
            social: SocialRewardConfig::default(),
            delay_compensation: 0,
        }
    }
}

/// MPPI sized for the world's costmap ([`nav_core_planners::MppiConfig::sized_for`]; the
/// robot's limits are already in) and ORCA's footprint the world's robot's.
fn mppi_for_world(mut planner: LocalPlannerConfig, world: &WorldConfig) -> LocalPlannerConfig {
    planner.mppi = planner.mppi.sized_for(0.5 * world.costmap.size_m);
    // ORCA's footprint is the robot's.
    planner.orca.radius = world.robot.radius;
    planner
}

/// Lists every numeric field of [`TaskConfig`] once, for `get`/`set`/`settings` by dotted name
/// (the env's `task` overrides; `reward`, `distance_reference`, `backoff.mode` and
/// `local_planner` are strings, apart), with the range [`TaskConfig::validate`] accepts, unit
/// and meaning (syntax: `fields.rs`). Each local planner's fields are `<its name>.*`.
macro_rules! task_fields {
    ($m:ident) => {
        $m! {
            "task.max_steps" => max_steps: u32, at_least(1.0), "", "steps before an episode is truncated",
            "task.waypoint_lookahead" => waypoint_lookahead: f32, closed(0.1, 50.0), "m", "a new waypoint is the first path point this far ahead",
            "task.waypoint_tolerance" => waypoint_tolerance: f32, closed(0.01, 10.0), "m", "a waypoint (and the goal) counts as reached within this distance",
            "task.step_penalty" => step_penalty: f32, closed(-1e3, 1e3), "", "reward per step",
            "task.waypoint_bonus" => waypoint_bonus: f32, closed(-1e3, 1e3), "", "sparse reward per waypoint reached",
            "task.collision_distance" => collision_distance: f32, closed(0.0, 10.0), "m", "r_collision applies while the footprint is closer than this to an obstacle",
            "task.wall_contact_penalty" => wall_contact_penalty: f32, closed(-1e3, 0.0), "", "reward added in each step the robot touches a wall (0 = off)",
            "task.critical_distance" => critical_distance: f32, closed(0.0, 10.0), "m", "a step is critical when the footprint is closer than this",
            "task.replan_distance" => replan_distance: f32, closed(0.1, 100.0), "m", "farther than this from its path, the robot plans back onto it",
            "task.stuck_steps" => stuck_steps: u32, any(), "", "expert recovery: window of the stuck check, in steps",
            "task.stuck_distance" => stuck_distance: f32, closed(0.0, 10.0), "m", "expert recovery: moved less than this over the window = stuck",
            "task.recovery_steps" => recovery_steps: u32, any(), "", "expert recovery: steps the expert backs off once stuck",
            "task.delay_compensation" => delay_compensation: u32, closed(0.0, 1.0), "", "1: the control step (expert, safe and back-off actions, scan clearance) decides for the state predicted after the commands in flight (actuation.delay_steps); 0: for the state sensed",
            "dwa.v_min" => planner.dwa.v_min: f32, closed(-20.0, 20.0), "m/s", "DWA: lowest sampled linear velocity (at most dwa.v_max)",
            "dwa.v_max" => planner.dwa.v_max: f32, open_closed(0.0, 20.0), "m/s", "DWA: highest sampled linear velocity (follows robot.v_max)",
            "dwa.w_max" => planner.dwa.w_max: f32, open_closed(0.0, 20.0), "rad/s", "DWA: largest sampled |angular velocity| (follows robot.w_max)",
            "dwa.acc_v" => planner.dwa.acc_v: f32, above(0.0), "m/s^2", "DWA: linear acceleration limit (follows robot.acc_v)",
            "dwa.acc_w" => planner.dwa.acc_w: f32, above(0.0), "rad/s^2", "DWA: angular acceleration limit (follows robot.acc_w)",
            "dwa.sim_time" => planner.dwa.sim_time: f32, closed(0.1, 10.0), "s", "DWA: forward-simulation horizon (at least DWA's 0.1 s simulation step)",
            "dwa.v_samples" => planner.dwa.v_samples: usize, closed(2.0, 1000.0), "", "DWA: linear velocity samples across the window",
            "dwa.w_samples" => planner.dwa.w_samples: usize, closed(2.0, 1000.0), "", "DWA: angular velocity samples across the window",
            "dwa.path_distance_bias" => planner.dwa.path_distance_bias: f32, at_least(0.0), "", "DWA: weight of the distance to the path",
            "dwa.goal_distance_bias" => planner.dwa.goal_distance_bias: f32, at_least(0.0), "", "DWA: weight of the distance to the local goal",
            "dwa.occdist_scale" => planner.dwa.occdist_scale: f32, at_least(0.0), "", "DWA: weight of the largest cell cost along a trajectory",
            "mppi.batch_size" => planner.mppi.batch_size: usize, closed(1.0, 100000.0), "", "MPPI: sampled control sequences per iteration (Nav2 batch_size)",
            "mppi.time_steps" => planner.mppi.time_steps: usize, closed(2.0, 1000.0), "", "MPPI: steps per sequence (Nav2 56; sized so the horizon at robot.v_max fits the costmap)",
            "mppi.model_dt" => planner.mppi.model_dt: f32, closed(0.001, 1.0), "s", "MPPI: time between steps (Nav2 model_dt)",
            "mppi.iteration_count" => planner.mppi.iteration_count: usize, closed(1.0, 100.0), "", "MPPI: sample-and-update rounds per decision",
            "mppi.temperature" => planner.mppi.temperature: f32, closed(1e-6, 1e6), "", "MPPI: softmax temperature over the trajectory costs",
            "mppi.gamma" => planner.mppi.gamma: f32, closed(0.0, 1e3), "", "MPPI: weight of the control cost (Nav2 0.015 at 0.5 m/s, scaled by 0.5 / robot.v_max)",
            "mppi.vx_std" => planner.mppi.vx_std: f32, closed(0.0, 20.0), "m/s", "MPPI: linear velocity noise (Nav2 0.2 at 0.5 m/s, scaled by sqrt(robot.v_max / 0.5))",
            "mppi.wz_std" => planner.mppi.wz_std: f32, closed(0.0, 20.0), "rad/s", "MPPI: angular velocity noise",
            "mppi.v_min" => planner.mppi.v_min: f32, closed(-20.0, 20.0), "m/s", "MPPI: lowest linear velocity (at most mppi.v_max)",
            "mppi.v_max" => planner.mppi.v_max: f32, open_closed(0.0, 20.0), "m/s", "MPPI: highest linear velocity (follows robot.v_max)",
            "mppi.w_max" => planner.mppi.w_max: f32, open_closed(0.0, 20.0), "rad/s", "MPPI: largest |angular velocity| (follows robot.w_max)",
            "mppi.acc_v" => planner.mppi.acc_v: f32, open_closed(0.0, 100.0), "m/s^2", "MPPI: linear acceleration limit of the motion model (follows robot.acc_v)",
            "mppi.acc_w" => planner.mppi.acc_w: f32, open_closed(0.0, 100.0), "rad/s^2", "MPPI: angular acceleration limit of the motion model (follows robot.acc_w)",
            "mppi.seed" => planner.mppi.seed: u32, any(), "", "MPPI: seed of the planner's noise",
            "mppi.threads" => planner.mppi.threads: usize, closed(1.0, 256.0), "", "MPPI: threads scoring the samples (same commands for any count)",
            "mppi.constraint_weight" => planner.mppi.constraint_weight: f32, closed(0.0, 1e9), "", "MPPI constraint critic weight",
            "mppi.cost_weight" => planner.mppi.cost_weight: f32, closed(0.0, 1e9), "", "MPPI cost critic weight (mean costmap value / 254)",
            "mppi.collision_cost" => planner.mppi.collision_cost: f32, closed(0.0, 1e9), "", "MPPI cost critic: cost of a trajectory through an inscribed cell",
            "mppi.goal_weight" => planner.mppi.goal_weight: f32, closed(0.0, 1e9), "", "MPPI goal critic weight",
            "mppi.goal_angle_weight" => planner.mppi.goal_angle_weight: f32, closed(0.0, 1e9), "", "MPPI goal angle critic weight",
            "mppi.path_align_weight" => planner.mppi.path_align_weight: f32, closed(0.0, 1e9), "", "MPPI path align critic weight",
            "mppi.path_align_offset" => planner.mppi.path_align_offset: usize, closed(0.0, 10000.0), "", "MPPI path align critic: path points some trajectory must reach first",
            "mppi.path_follow_weight" => planner.mppi.path_follow_weight: f32, closed(0.0, 1e9), "", "MPPI path follow critic weight",
            "mppi.path_follow_offset" => planner.mppi.path_follow_offset: usize, closed(0.0, 10000.0), "", "MPPI path follow critic: target this many points beyond the furthest reached",
            "mppi.path_angle_weight" => planner.mppi.path_angle_weight: f32, closed(0.0, 1e9), "", "MPPI path angle critic weight",
            "mppi.prefer_forward_weight" => planner.mppi.prefer_forward_weight: f32, closed(0.0, 1e9), "", "MPPI prefer forward critic weight",
            "mppi.twirling_weight" => planner.mppi.twirling_weight: f32, closed(0.0, 1e9), "", "MPPI twirling critic weight (0: off, as Nav2's example configuration)",
            "orca.v_max" => planner.orca.v_max: f32, closed(0.001, 20.0), "m/s", "ORCA: largest linear velocity and ORCA's speed limit (follows robot.v_max)",
            "orca.w_max" => planner.orca.w_max: f32, closed(0.001, 20.0), "rad/s", "ORCA: largest |angular velocity| (follows robot.w_max)",
            "orca.acc_v" => planner.orca.acc_v: f32, above(0.0), "m/s^2", "ORCA: linear acceleration limit (follows robot.acc_v)",
            "orca.acc_w" => planner.orca.acc_w: f32, above(0.0), "rad/s^2", "ORCA: angular acceleration limit (follows robot.acc_w)",
            "orca.radius" => planner.orca.radius: f32, closed(0.01, 5.0), "m", "ORCA: the robot's footprint radius (follows robot.radius)",
            "orca.margin" => planner.orca.margin: f32, closed(0.0, 2.0), "m", "ORCA: added to the footprint for people and obstacles (room for the differential drive's lag)",
            "orca.time_horizon" => planner.orca.time_horizon: f32, closed(0.01, 100.0), "s", "ORCA: people closer in time than this constrain the velocity (RVO2 timeHorizon)",
            "orca.obstacle_time_horizon" => planner.orca.obstacle_time_horizon: f32, closed(0.01, 100.0), "s", "ORCA: costmap obstacles closer in time than this constrain the velocity (RVO2 timeHorizonObst)",
            "orca.range" => planner.orca.range: f32, closed(0.0, 100.0), "m", "ORCA: people (simulator ground truth the lidar sees: privileged) farther than this, footprint gap, are ignored (RVO2 neighborDist)",
            "orca.max_neighbours" => planner.orca.max_neighbours: usize, closed(1.0, 1000.0), "", "ORCA: at most this many nearest people (RVO2 maxNeighbors)",
            "orca.responsibility" => planner.orca.responsibility: f32, closed(0.001, 1.0), "", "ORCA: the robot's share of avoiding a person (0.5 reciprocal, 1 all of it)",
            "orca.lookahead" => planner.orca.lookahead: f32, closed(0.0, 50.0), "m", "ORCA: heads for the first path point this far ahead",
            "orca.turn_gain" => planner.orca.turn_gain: f32, closed(0.01, 100.0), "1/s", "ORCA: turn rate per radian between the heading and ORCA's velocity",
            "social_force.v_max" => planner.social_force.v_max: f32, closed(0.001, 20.0), "m/s", "social-force robot: largest linear velocity and the model's speed cap (follows robot.v_max)",
            "social_force.w_max" => planner.social_force.w_max: f32, closed(0.001, 20.0), "rad/s", "social-force robot: largest |angular velocity| (follows robot.w_max)",
            "social_force.acc_v" => planner.social_force.acc_v: f32, above(0.0), "m/s^2", "social-force robot: linear acceleration limit (follows robot.acc_v)",
            "social_force.acc_w" => planner.social_force.acc_w: f32, above(0.0), "rad/s^2", "social-force robot: angular acceleration limit (follows robot.acc_w)",
            "social_force.speed" => planner.social_force.speed: f32, closed(0.0, 20.0), "m/s", "social-force robot: desired speed toward the carrot (follows robot.v_max)",
            "social_force.tau" => planner.social_force.tau: f32, closed(0.001, 100.0), "s", "social-force robot: relaxation time toward the desired velocity (crowd.tau's default)",
            "social_force.v0" => planner.social_force.v0: f32, closed(0.0, 1e3), "m^2/s^2", "social-force robot: person repulsion strength V0 (people: simulator ground truth the lidar sees, privileged)",
            "social_force.sigma" => planner.social_force.sigma: f32, closed(0.001, 10.0), "m", "social-force robot: person repulsion range sigma",
            "social_force.step_time" => planner.social_force.step_time: f32, closed(0.0, 10.0), "s", "social-force robot: time of the elliptical potential's step length",
            "social_force.u0" => planner.social_force.u0: f32, closed(0.0, 1e3), "m^2/s^2", "social-force robot: repulsion strength U0 of the nearest costmap obstacle",
            "social_force.r" => planner.social_force.r: f32, closed(0.001, 10.0), "m", "social-force robot: obstacle repulsion range R",
            "social_force.fov_deg" => planner.social_force.fov_deg: f32, closed(0.0, 180.0), "deg", "social-force robot: half field of view",
            "social_force.out_of_view_weight" => planner.social_force.out_of_view_weight: f32, closed(0.0, 1.0), "", "social-force robot: weight of people outside the field of view",
            "social_force.cutoff" => planner.social_force.cutoff: f32, closed(0.0, 100.0), "m", "social-force robot: people and obstacles farther than this are ignored",
            "social_force.lookahead" => planner.social_force.lookahead: f32, closed(0.0, 50.0), "m", "social-force robot: heads for the first path point this far ahead",
            "social_force.turn_gain" => planner.social_force.turn_gain: f32, closed(0.01, 100.0), "1/s", "social-force robot: turn rate per radian between the heading and the model's velocity",
            "pure_pursuit.lookahead" => safety.pursuit.lookahead: f32, above(0.0), "m", "safe policy: pure-pursuit lookahead",
            "pure_pursuit.speed" => safety.pursuit.speed: f32, at_least(0.0), "m/s", "safe policy: pure-pursuit speed",
            "pure_pursuit.w_max" => safety.pursuit.w_max: f32, above(0.0), "rad/s", "safe policy: largest |angular velocity| (follows robot.w_max)",
            "pure_pursuit.rejoin_margin" => safety.pursuit.rejoin_margin: f32, at_least(0.0), "m", "safe policy: off the path, aim this far beyond the cross-track error",
            "pure_pursuit.turn_in_place_angle" => safety.pursuit.turn_in_place_angle: f32, closed(0.0, std::f64::consts::PI), "rad", "safe policy: turn in place when the target is more than this off the heading",
            "safety.clearance" => safety.clearance: f32, closed(0.0, 5.0), "m", "the safe action keeps the footprint this far from obstacles",
            "safety.horizon" => safety.horizon: f32, closed(0.0, 5.0), "s", "prediction horizon of the safe action's clearance check",
            "backoff.speed" => safety.backoff.speed: f32, above(0.0), "m/s", "back-off speed",
            "backoff.rear_clearance" => safety.backoff.rear_clearance: f32, at_least(0.0), "m", "back-off: free distance needed behind the footprint",
            "backoff.influence" => safety.backoff.influence: f32, closed(0.0, 5.0), "m", "back-off: returns closer than this to the footprint push the robot away",
            "backoff.turn_rate" => safety.backoff.turn_rate: f32, above(0.0), "rad/s", "back-off: largest |angular velocity|",
            "escalation.stuck_steps" => safety.escalation.stuck_steps: u32, any(), "", "safe policy: window of the progress check, in steps (0 = never detour)",
            "escalation.stuck_distance" => safety.escalation.stuck_distance: f32, above(0.0), "m", "safe policy: moved less than this over the window = stuck",
            "escalation.detour_steps" => safety.escalation.detour_steps: u32, any(), "", "safe policy: steps a detour is followed once stuck",
            "escalation.clearance_weight" => safety.escalation.clearance_weight: f32, closed(0.0, 100.0), "", "detour: extra cost per unit of costmap value, per metre",
            "escalation.squeeze_clearance" => safety.escalation.squeeze_clearance: f32, closed(0.0, 1.3), "m", "detour: the safe action may come this close to obstacles",
            "tracking.max_range" => tracking.max_range: f32, closed(0.1, 100.0), "m", "people tracker: returns farther than this are ignored",
            "tracking.cluster_gap" => tracking.cluster_gap: f32, closed(0.01, 2.0), "m", "people tracker: consecutive returns farther apart than this start a new cluster",
            "tracking.min_points" => tracking.min_points: usize, closed(1.0, 100.0), "", "people tracker: fewest returns of a cluster that can be a person",
            "tracking.min_width" => tracking.min_width: f32, closed(0.0, 5.0), "m", "people tracker: narrowest person-sized cluster, first to last return (at most tracking.max_width)",
            "tracking.max_width" => tracking.max_width: f32, closed(0.01, 5.0), "m", "people tracker: widest person-sized cluster",
            "tracking.static_margin" => tracking.static_margin: f32, closed(0.0, 2.0), "m", "people tracker: returns this close to an obstacle of the known map are static",
            "tracking.gate" => tracking.gate: f32, closed(0.01, 5.0), "m", "people tracker: a detection farther than this from a track's prediction is not that track's",
            "tracking.birth_hits" => tracking.birth_hits: u32, closed(1.0, 32.0), "", "people tracker: scans with a detection a new track needs within tracking.birth_window (at most it)",
            "tracking.birth_window" => tracking.birth_window: u32, closed(1.0, 32.0), "", "people tracker: see tracking.birth_hits (scans)",
            "tracking.max_misses" => tracking.max_misses: u32, closed(0.0, 1000.0), "", "people tracker: a track is dropped after more consecutive scans than this unseen",
            "tracking.measurement_std" => tracking.measurement_std: f32, closed(0.001, 1.0), "m", "people tracker: standard deviation of a detection's position",
            "tracking.accel_std" => tracking.accel_std: f32, closed(0.01, 20.0), "m/s^2", "people tracker: standard deviation of a person's acceleration (process noise)",
            "tracking.velocity_std" => tracking.velocity_std: f32, closed(0.01, 10.0), "m/s", "people tracker: standard deviation of a new track's velocity",
            "tracking.max_tracks" => tracking.max_tracks: usize, closed(1.0, 1000.0), "", "people tracker: most tracks kept at once",
            "people_cost.amplitude" => people_cost.amplitude: f32, closed(0.0, 252.0), "", "social layer in the expert's costmap: cost at a person's centre (0 = off; docs/social.md)",
            "people_cost.sigma" => people_cost.sigma: f32, closed(0.05, 5.0), "m", "social layer: Gaussian width beside and behind a person",
            "people_cost.front_per_speed" => people_cost.front_per_speed: f32, closed(0.0, 10.0), "s", "social layer: the width ahead of a person is sigma + this times their speed",
            "people_cost.path_clearance" => people_cost.path_clearance: f32, closed(0.0, 3.0), "m", "the expert's local path is bent round people to at least this from their centre (0 = not bent)",
            "social.intrusion_weight" => social.intrusion_weight: f32, closed(0.0, 1e3), "", "reward: weight of personal-space intrusion times closing speed (0 = off)",
            "social.personal_space" => social.personal_space: f32, closed(0.05, 5.0), "m", "reward: personal-space radius, footprint to footprint",
            "social.passing_side_weight" => social.passing_side_weight: f32, closed(0.0, 1e3), "", "reward: weight of passing an oncoming person on the robot's right (0 = off)",
            "social.passing_range" => social.passing_range: f32, closed(0.05, 10.0), "m", "reward: footprint gap within which the passing-side term counts a person",
        }
    };
}

impl TaskConfig {
    task_fields!(impl_get);
    task_fields!(impl_set);
    task_fields!(impl_settings);

    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        if self.max_steps == 0 {
            return Err(config_error("task.max_steps", "got 0, expected >= 1"));
        }
        check_range("task.step_penalty", self.step_penalty, -1e3, 1e3)?;
        check_range("task.waypoint_bonus", self.waypoint_bonus, -1e3, 1e3)?;
        check_range(
            "task.collision_distance",
            self.collision_distance,
            0.0,
            10.0,
        )?;
        check_range(
            "task.wall_contact_penalty",
            self.wall_contact_penalty,
            -1e3,
            0.0,
        )?;
        check_range("task.replan_distance", self.replan_distance, 0.1, 100.0)?;
        if self.delay_compensation > 1 {
            return Err(config_error(
                "task.delay_compensation",
                format!(
                    "got {}, expected 0 (off) or 1 (on)",
                    self.delay_compensation
                ),
            ));
        }
        self.tracking.validate()?;
        self.people_cost.validate()?;
        self.social.validate()?;
        self.control().validate()
    }
}

/// What one step produced (the reward terms and the info the env reports).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepInfo {
    /// Total reward of the step.
    pub reward: f32,
    /// The r_collision term (<= 0).
    pub r_collision: f32,
    /// The social term (<= 0; 0 while `social.*` weights are 0).
    pub r_social: f32,
    /// Progress toward the waypoint [m] (the dense term; reported for both rewards).
    pub progress: f32,
    /// The goal was reached (terminal).
    pub terminated: bool,
    /// The step cap was hit (not terminal: bootstrap).
    pub truncated: bool,
    /// A waypoint was reached this step.
    pub waypoint_reached: bool,
    /// Footprint closer than the critical distance.
    pub critical: bool,
    /// Contacts during the step.
    pub contact_wall: bool,
    /// See `contact_wall`.
    pub contact_person: bool,
    /// Footprint distance to the nearest obstacle after the step [m].
    pub min_obstacle_distance: f32,
}

/// One world with its navigation task.
pub struct NavTask {
    /// The simulated world.
    pub world: World,
    cfg: TaskConfig,
    control: ControlStep,
    goal: [f32; 2],
    steps: u32,
    done: bool,
    /// The goal's waypoint bonus was paid this episode (counted while the seen pose drifts).
    goal_waypoint_paid: bool,
    /// Footprint distance to the nearest lidar return at the current state [m].
    clearance: f32,
    /// Delay compensation's buffers: the commands in flight, the scan seen from the predicted
    /// pose and its costmap, and whether the current references were computed from them.
    in_flight: Vec<[f32; 2]>,
    predicted_scan: Vec<f32>,
    predicted_costmap: Vec<u8>,
    predicted_costmap_builder: Option<CostmapBuilder>,
    predicted: bool,
}

impl TaskConfig {
    /// The part the control step uses (shared with the robot node).
    pub fn control(&self) -> ControlConfig {
        ControlConfig {
            waypoint_lookahead: self.waypoint_lookahead,
            waypoint_tolerance: self.waypoint_tolerance,
            stuck_steps: self.stuck_steps,
            stuck_distance: self.stuck_distance,
            recovery_steps: self.recovery_steps,
            critical_distance: self.critical_distance,
            replan_distance: self.replan_distance,
            planner: self.planner.clone(),
            safety: self.safety.clone(),
            people_cost: self.people_cost,
        }
    }
}

impl NavTask {
    /// Wraps a world; call [`NavTask::reset`] before stepping.
    pub fn new(world: World, cfg: TaskConfig) -> Result<Self> {
        cfg.validate()?;
        let mut control = ControlStep::new(cfg.control())?;
        let here = world.robot_pose();
        // Until the first reset the "path" is the robot's own position: never empty.
        control.set_path(vec![[here[0], here[1]]], [here[0], here[1]])?;
        let clearance = scan_clearance(world.scan(), world.config().robot.radius);
        Ok(Self {
            world,
            cfg,
            control,
            goal: [0.0, 0.0],
            steps: 0,
            done: true,
            goal_waypoint_paid: false,
            clearance,
            in_flight: Vec::new(),
            predicted_scan: Vec::new(),
            predicted_costmap: Vec::new(),
            predicted_costmap_builder: None,
            predicted: false,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &TaskConfig {
        &self.cfg
    }

    /// Starts an episode from `start = (x, y, theta)` to `goal`, planning the global path.
    pub fn reset(&mut self, start: [f32; 3], goal: [f32; 2], seed: Option<u64>) -> Result<()> {
        self.world.reset(start, goal, seed)?;
        let path = self.world.plan_route([start[0], start[1]], goal)?.points;
        self.control.set_path(path, [start[0], start[1]])?;
        self.goal = goal;
        self.steps = 0;
        self.done = false;
        self.goal_waypoint_paid = false;
        let radius = self.world.config().robot.radius;
        self.update_references(scan_clearance(self.world.scan(), radius))?;
        Ok(())
    }

    /// Advances one control period with `action = (v, w)`.
    pub fn step(&mut self, action: [f32; 2]) -> Result<StepInfo> {
        if self.done {
            return Err(config_error(
                "step",
                "the episode is over; call reset() first",
            ));
        }
        let wp = self.waypoint();
        // The navigator works in the pose it believes (odometry.*: drifted), the goal is
        // judged on the true one.
        let before = self.world.estimated_pose();
        let d_before = dist([before[0], before[1]], wp);
        self.world.step(action[0], action[1])?;
        self.steps += 1;
        let pose = self.world.estimated_pose();
        let pos = [pose[0], pose[1]];
        let truth = self.world.robot_pose();
        let d_after = dist(pos, wp);
        let min_d = self.world.min_obstacle_distance();
        let speed = self.world.robot_velocity()[0].abs();
        let c = &self.cfg;
        let measured = match c.distance_reference {
            DistanceReference::Footprint => min_d,
            DistanceReference::Centre => min_d + self.world.config().robot.radius,
        };
        let r_collision = if measured < c.collision_distance {
            -(speed + 1.0)
        } else {
            0.0
        };
        let progress = d_before - d_after;
        // Waypoints: fixed until reached, then the next one 2 m further along the path.
        let mut waypoint_reached = self.control.advance(pos);
        let last = self.control.path().len() - 1;
        let at_goal = dist([truth[0], truth[1]], self.goal) < c.waypoint_tolerance;
        if at_goal && !waypoint_reached && self.control.waypoint_index() == last {
            waypoint_reached = true;
        }
        if waypoint_reached
            && self.control.waypoint_index() == last
            && self.world.config().perturb.drifts()
        {
            // With drift the believed pose can stay on the goal while the true one is not
            // there: the goal's waypoint pays once, not every step (docs/robustness.md).
            waypoint_reached = !self.goal_waypoint_paid;
            self.goal_waypoint_paid = true;
        }
        let terminated = at_goal;
        let truncated = !terminated && self.steps >= c.max_steps;
        let shaping = match c.reward {
            RewardKind::Dense => progress,
            RewardKind::Sparse => {
                if waypoint_reached {
                    c.waypoint_bonus
                } else {
                    0.0
                }
            }
        };
        let r_social = if c.social.enabled() {
            let v = self.world.robot_velocity()[0];
            let robot = RobotMotion {
                position: pos,
                heading: pose[2],
                velocity: [v * pose[2].cos(), v * pose[2].sin()],
                radius: self.world.config().robot.radius,
            };
            let people = self.world.pedestrians();
            social_reward(&c.social, &robot, &people, self.world.config().crowd.radius)
        } else {
            0.0
        };
        let mut reward = c.step_penalty + r_collision + shaping;
        if r_social != 0.0 {
            // (only then: the default reward stays bit for bit what it was)
            reward += r_social;
        }
        let contacts = self.world.contacts();
        if contacts.wall && c.wall_contact_penalty != 0.0 {
            reward += c.wall_contact_penalty;
        }
        let info = StepInfo {
            reward,
            r_collision,
            r_social,
            progress,
            terminated,
            truncated,
            waypoint_reached,
            critical: measured < c.critical_distance,
            contact_wall: contacts.wall,
            contact_person: contacts.person,
            min_obstacle_distance: min_d,
        };
        self.done = terminated || truncated;
        if !self.done {
            let world = &mut self.world;
            self.control
                .rejoin_path(pos, &mut |a, b| world.plan(a, b).ok().map(|p| p.points))?;
        }
        let radius = self.world.config().robot.radius;
        let clearance = scan_clearance(self.world.scan(), radius);
        self.control.track_progress(pos, clearance);
        self.update_references(clearance)?;
        Ok(info)
    }

    /// Recomputes the expert, safe and back-off actions for the current state.
    /// `clearance`: the footprint distance to the nearest lidar return ([`scan_clearance`]).
    fn update_references(&mut self, clearance: f32) -> Result<()> {
        self.clearance = clearance;
        self.predicted = false;
        if self.cfg.delay_compensation > 0 {
            self.world.commands_in_flight(&mut self.in_flight);
            if !self.in_flight.is_empty() {
                return self.update_predicted_references();
            }
        }
        let w = &self.world;
        let pose = w.estimated_pose();
        let resolution = w.config().costmap.resolution;
        // The expert's social layers and a planner that plans round people (ORCA, the
        // social-force robot) get the people the lidar sees from the ground truth: privileged
        // information (docs/planners.md); the control step adds the people cost itself.
        if self.control.reads_people() {
            self.control.set_people(&people_ground_truth(w));
        }
        let costmap = CostmapView::new(w.costmap(), w.costmap_size(), resolution)?;
        self.control.update(&Sensing {
            pose,
            velocity: w.robot_velocity(),
            scan: lidar_scan(w),
            costmap,
            min_obstacle_distance: clearance,
            robot_radius: w.config().robot.radius,
        })
    }

    /// [`NavTask::update_references`] for the state predicted after the commands in flight
    /// (`self.in_flight`, not empty): pose and drive velocity by [`crate::delay::predict_motion`],
    /// the scan from that pose by [`crate::delay::scan_from`], its costmap and clearance as for
    /// a sensed scan. People (the social layer, a planner that reads them) stay where they are
    /// seen now.
    fn update_predicted_references(&mut self) -> Result<()> {
        let w = &self.world;
        let wc = w.config();
        let pose = w.estimated_pose();
        let (ahead, drive) = crate::delay::predict_motion(
            pose,
            w.robot_velocity(),
            &self.in_flight,
            &wc.robot,
            wc.timing.control_period,
            wc.timing.substeps,
        );
        let l = wc.lidar;
        crate::delay::scan_from(
            w.scan(),
            l.angle_min,
            l.angle_increment,
            crate::delay::relative_pose(pose, ahead),
            &mut self.predicted_scan,
        );
        if self.predicted_costmap_builder.is_none() {
            self.predicted_costmap_builder = Some(CostmapBuilder::new(wc.costmap)?);
        }
        let builder = self.predicted_costmap_builder.as_mut().expect("just built");
        let size = builder.size();
        self.predicted_costmap.resize(size * size, 0);
        builder.build(
            &self.predicted_scan,
            l.angle_min,
            l.angle_increment,
            &mut self.predicted_costmap,
        );
        let radius = wc.robot.radius;
        let clearance = scan_clearance(&self.predicted_scan, radius);
        self.clearance = clearance;
        self.predicted = true;
        let resolution = wc.costmap.resolution;
        // People stay where they are seen now (as in update_references; the control step
        // adds the people cost itself).
        if self.control.reads_people() {
            self.control.set_people(&people_ground_truth(w));
        }
        let costmap = CostmapView::new(&self.predicted_costmap, size, resolution)?;
        self.control.update(&Sensing {
            pose: ahead,
            velocity: drive,
            scan: Scan {
                ranges: &self.predicted_scan,
                angle_min: l.angle_min,
                angle_increment: l.angle_increment,
            },
            costmap,
            min_obstacle_distance: clearance,
            robot_radius: radius,
        })
    }

    /// Current waypoint (world frame) [m].
    pub fn waypoint(&self) -> [f32; 2] {
        self.control.waypoint()
    }

    /// Current waypoint in the robot frame (x forward, y left) [m].
    pub fn waypoint_robot(&self) -> [f32; 2] {
        self.control.waypoint_robot(self.world.estimated_pose())
    }

    /// The expert's action for the current state (back-off when its planner finds no legal
    /// motion).
    pub fn expert_action(&self) -> [f32; 2] {
        self.control.expert_action()
    }

    /// Whether the expert's planner found a legal motion for the current state.
    pub fn expert_legal(&self) -> bool {
        self.control.expert_legal()
    }

    /// Pure pursuit's action for the current state.
    pub fn safe_action(&self) -> [f32; 2] {
        self.control.safe_action()
    }

    /// The back-off action for the current state.
    pub fn backoff_action(&self) -> [f32; 2] {
        self.control.backoff_action()
    }

    /// Footprint distance to the nearest lidar return [m] ([`scan_clearance`]): what a robot
    /// measures, and what the supervisor decides on.
    pub fn scan_clearance(&self) -> f32 {
        self.clearance
    }

    /// Footprint clearance to the nearest lidar return of the current scan while following
    /// `cmd` for `horizon` seconds ([`nav_core_planners::command_clearance`]).
    pub fn command_clearance(&self, cmd: [f32; 2], horizon: f32) -> Result<f32> {
        let w = &self.world;
        Ok(nav_core_planners::command_clearance(
            self.control_scan(),
            w.config().robot.radius,
            cmd,
            horizon,
        )?)
    }

    /// Whether the safe action follows a detour (escalated: the robot made no progress).
    pub fn safe_escalated(&self) -> bool {
        self.control.safe_escalated()
    }

    /// The global path (world frame).
    pub fn path(&self) -> &[[f32; 2]] {
        self.control.path()
    }

    /// Steps since the reset.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// The goal.
    pub fn goal(&self) -> [f32; 2] {
        self.goal
    }

    /// The people the robot's layers are given now ([`people_ground_truth`]: robot frame).
    pub fn people(&self) -> Vec<crate::social::PersonState> {
        people_ground_truth(&self.world)
    }

    /// [`NavTask::people`] in the world frame ([`people_seen`]): what a robot's control step
    /// is handed to decide as this task does.
    pub fn people_seen(&self) -> Vec<crate::social::PersonState> {
        people_seen(&self.world)
    }
}

/// Steps every task with its action, in parallel over tasks.
pub fn step_all(tasks: &mut [NavTask], actions: &[[f32; 2]]) -> Result<Vec<StepInfo>> {
    if actions.len() != tasks.len() {
        return Err(config_error(
            "actions",
            format!("got {} actions for {} worlds", actions.len(), tasks.len()),
        ));
    }
    tasks
        .par_iter_mut()
        .zip(actions.par_iter())
        .map(|(t, a)| t.step(*a))
        .collect()
}

/// One reset request: world index, start pose (x, y, theta), goal, optional seed.
pub type Reset = (usize, [f32; 3], [f32; 2], Option<u64>);

/// Resets the tasks at `indices` (in parallel): routes `(start, goal)` and seeds.
pub fn reset_some(tasks: &mut [NavTask], resets: &[Reset]) -> Result<()> {
    let n = tasks.len();
    if let Some(bad) = resets.iter().find(|r| r.0 >= n) {
        return Err(config_error(
            "index",
            format!("{} out of range 0..{n}", bad.0),
        ));
    }
    let mut slots: Vec<Option<&Reset>> = vec![None; n];
    for r in resets {
        slots[r.0] = Some(r);
    }
    tasks
        .par_iter_mut()
        .zip(slots.par_iter())
        .filter_map(|(t, r)| r.map(|r| t.reset(r.1, r.2, r.3)))
        .collect::<Result<Vec<()>>>()?;
    Ok(())
}

impl NavTask {
    /// The scan the control step decided on: the world's, or with delay compensation the one
    /// seen from the predicted pose.
    fn control_scan(&self) -> Scan<'_> {
        if !self.predicted {
            return lidar_scan(&self.world);
        }
        let l = self.world.config().lidar;
        Scan {
            ranges: &self.predicted_scan,
            angle_min: l.angle_min,
            angle_increment: l.angle_increment,
        }
    }
}

/// The world's current lidar scan with its geometry.
fn lidar_scan(w: &World) -> Scan<'_> {
    let l = w.config().lidar;
    Scan {
        ranges: w.scan(),
        angle_min: l.angle_min,
        angle_increment: l.angle_increment,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_task_defaults_give_the_control_step_defaults() {
        // ControlConfig::default() (the robot-side control step) and TaskConfig's control part
        // (the env's) are written in two places: they must agree.
        assert_eq!(TaskConfig::default().control(), ControlConfig::default());
    }
}
