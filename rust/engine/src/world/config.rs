//! World settings: the robot, the crowd, timing, and the dotted-name access the bindings use.

use super::groups::GroupConfig;
use super::headway::HeadwayConfig;
use crate::astar::PlannerConfig;
use crate::crowd_models::{CrowdModel, OrcaConfig, TtcConfig};
use crate::error::{check_range, config_error, Result};
use crate::sensing::{CostmapConfig, LidarConfig};
use crate::social_force::SocialForceConfig;

use super::kinds::KindConfig;
use super::perturb::PerturbConfig;
use super::reactions::ReactionConfig;

/// The differential-drive robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotConfig {
    /// Footprint radius [m].
    pub radius: f32,
    /// Minimum (most negative) linear velocity [m/s].
    pub v_min: f32,
    /// Maximum linear velocity [m/s].
    pub v_max: f32,
    /// Maximum |angular velocity| [rad/s].
    pub w_max: f32,
    /// Linear acceleration limit [m/s^2].
    pub acc_v: f32,
    /// Angular acceleration limit [rad/s^2].
    pub acc_w: f32,
    /// Mass [kg] (how hard it pushes and is pushed in contacts).
    pub mass: f32,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            radius: 0.25,
            v_min: -0.5,
            v_max: 1.5,
            w_max: 1.5,
            acc_v: 2.5,
            acc_w: 3.2,
            mass: 40.0,
        }
    }
}

/// The pedestrians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrowdConfig {
    /// Number of pedestrians.
    pub n_pedestrians: usize,
    /// Body radius [m].
    pub radius: f32,
    /// Mean desired speed [m/s].
    pub speed_mean: f32,
    /// Standard deviation of the desired speed [m/s].
    pub speed_std: f32,
    /// Desired speeds are clipped to [speed_min, speed_max] [m/s].
    pub speed_min: f32,
    /// See `speed_min` [m/s].
    pub speed_max: f32,
    /// Mass [kg].
    pub mass: f32,
    /// A pedestrian picks a new goal within this distance of its goal [m].
    pub goal_tolerance: f32,
    /// Resolution of the coarse grid pedestrians plan on [m].
    pub planning_resolution: f32,
    /// The robot's repulsion on pedestrians, as a multiple of another pedestrian's (people
    /// give a moving machine a wider berth than each other, as pedsim's robot force).
    pub robot_repulsion: f32,
    /// Sidestep from the robot, as a fraction of its repulsion: a push across the walking
    /// direction, away from the side the robot is on (to the right when it is dead ahead).
    /// Radial repulsion alone lets a pedestrian whose path runs through the robot stand
    /// facing it for good, in a doorway or a corridor; people step aside. 0 disables.
    pub robot_evasion: f32,
    /// The force model.
    pub forces: SocialForceConfig,
    /// Which pedestrian model moves the crowd (`crowd.model`; the social force by default).
    pub model: CrowdModel,
    /// The time-to-collision model's parameters (`crowd.model` "ttc").
    pub ttc: TtcConfig,
    /// ORCA's parameters (`crowd.model` "orca").
    pub orca: OrcaConfig,
    /// The mix of reactions to the robot and their parameters (`crowd.reaction.*`).
    pub reaction: ReactionConfig,
    /// The mix of kinds of people and their bodies (`crowd.kind.*`).
    pub kind: KindConfig,
    /// Walking groups, conversations and queues (`world/groups.rs`; all off by default).
    pub groups: GroupConfig,
    /// The headway rule: desired speed capped by the gap to the person ahead
    /// (`crowd.headway.*`; off by default).
    pub headway: HeadwayConfig,
}

impl Default for CrowdConfig {
    fn default() -> Self {
        Self {
            n_pedestrians: 12,
            radius: 0.25,
            speed_mean: 1.34,
            speed_std: 0.26,
            speed_min: 0.6,
            speed_max: 2.0,
            mass: 70.0,
            goal_tolerance: 0.6,
            planning_resolution: 0.2,
            robot_repulsion: 3.0,
            robot_evasion: 1.0,
            forces: SocialForceConfig::default(),
            model: CrowdModel::default(),
            ttc: TtcConfig::default(),
            orca: OrcaConfig::default(),
            reaction: ReactionConfig::default(),
            kind: KindConfig::default(),
            groups: GroupConfig::default(),
            headway: HeadwayConfig::default(),
        }
    }
}

/// Everything that configures a world.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WorldConfig {
    /// Control period [s] and physics substeps per period.
    pub timing: Timing,
    /// The robot.
    pub robot: RobotConfig,
    /// The lidar.
    pub lidar: LidarConfig,
    /// The egocentric costmap.
    pub costmap: CostmapConfig,
    /// The pedestrians.
    pub crowd: CrowdConfig,
    /// The global planner's cost model (the robot's; pedestrians use it with their radius).
    pub planner: PlannerConfig,
    /// What a real robot adds: delay, lag, noise, drift, dropout, jitter (all off by default;
    /// docs/robustness.md).
    pub perturb: PerturbConfig,
}

/// Control period and physics substeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Control period [s].
    pub control_period: f32,
    /// Physics substeps per control period.
    pub substeps: u32,
}

impl Default for Timing {
    fn default() -> Self {
        Self {
            control_period: 0.1,
            substeps: 2,
        }
    }
}

impl WorldConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "timing.control_period",
            self.timing.control_period,
            1e-3,
            1.0,
        )?;
        if self.timing.substeps == 0 || self.timing.substeps > 100 {
            return Err(config_error(
                "timing.substeps",
                format!("got {}, expected 1..=100", self.timing.substeps),
            ));
        }
        let r = &self.robot;
        check_range("robot.radius", r.radius, 0.05, 2.0)?;
        check_range("robot.v_max", r.v_max, 0.0, 10.0)?;
        check_range("robot.v_min", r.v_min, -10.0, r.v_max)?;
        check_range("robot.w_max", r.w_max, 0.0, 20.0)?;
        check_range("robot.acc_v", r.acc_v, 1e-3, 100.0)?;
        check_range("robot.acc_w", r.acc_w, 1e-3, 100.0)?;
        check_range("robot.mass", r.mass, 1e-3, 1e4)?;
        let c = &self.crowd;
        if c.n_pedestrians > 1000 {
            return Err(config_error(
                "crowd.n_pedestrians",
                format!("got {}, expected 0..=1000", c.n_pedestrians),
            ));
        }
        check_range("crowd.radius", c.radius, 0.05, 1.0)?;
        check_range("crowd.speed_min", c.speed_min, 0.0, 5.0)?;
        check_range("crowd.speed_max", c.speed_max, c.speed_min, 5.0)?;
        check_range("crowd.speed_mean", c.speed_mean, 0.0, 5.0)?;
        check_range("crowd.speed_std", c.speed_std, 0.0, 5.0)?;
        check_range("crowd.mass", c.mass, 1e-3, 1e4)?;
        check_range("crowd.goal_tolerance", c.goal_tolerance, 0.05, 10.0)?;
        check_range(
            "crowd.planning_resolution",
            c.planning_resolution,
            0.01,
            2.0,
        )?;
        check_range("crowd.robot_repulsion", c.robot_repulsion, 0.0, 100.0)?;
        check_range("crowd.robot_evasion", c.robot_evasion, 0.0, 100.0)?;
        c.forces.validate()?;
        c.ttc.validate()?;
        c.orca.validate()?;
        c.reaction.validate()?;
        c.kind.validate()?;
        c.groups.validate()?;
        c.headway.validate()?;
        self.lidar.validate()?;
        self.costmap.validate()?;
        self.perturb.validate()?;
        self.planner.validate()
    }
}

/// Lists every numeric field of [`WorldConfig`] once, for `get`/`set`/`settings` by dotted
/// name: type, the range [`WorldConfig::validate`] accepts, unit, meaning (syntax: `fields.rs`).
macro_rules! config_fields {
    ($m:ident) => {
        $m! {
            "timing.control_period" => timing.control_period: f32, closed(1e-3, 1.0), "s", "control period (one env step)",
            "timing.substeps" => timing.substeps: u32, closed(1.0, 100.0), "", "physics substeps per control period",
            "robot.radius" => robot.radius: f32, closed(0.05, 2.0), "m", "footprint radius",
            "robot.v_min" => robot.v_min: f32, closed(-10.0, 10.0), "m/s", "lowest linear velocity (reversing below 0; at most robot.v_max)",
            "robot.v_max" => robot.v_max: f32, closed(0.0, 10.0), "m/s", "highest linear velocity",
            "robot.w_max" => robot.w_max: f32, closed(0.0, 20.0), "rad/s", "largest |angular velocity|",
            "robot.acc_v" => robot.acc_v: f32, closed(1e-3, 100.0), "m/s^2", "linear acceleration limit",
            "robot.acc_w" => robot.acc_w: f32, closed(1e-3, 100.0), "rad/s^2", "angular acceleration limit",
            "robot.mass" => robot.mass: f32, closed(1e-3, 1e4), "kg", "robot mass (how hard it pushes and is pushed)",
            "lidar.n_beams" => lidar.n_beams: usize, closed(1.0, 10_000.0), "", "number of lidar beams (lidar.angle_increment follows unless given)",
            "lidar.angle_min" => lidar.angle_min: f32, closed(-7.0, 7.0), "rad", "angle of the first beam from the heading",
            "lidar.angle_increment" => lidar.angle_increment: f32, closed(1e-5, 1.0), "rad", "angle between consecutive beams",
            "lidar.range_max" => lidar.range_max: f32, closed(0.1, 100.0), "m", "lidar range; beyond it a beam reports no return",
            "lidar.noise_std" => lidar.noise_std: f32, closed(0.0, 1.0), "m", "standard deviation of the range noise (0 = exact)",
            "costmap.size_m" => costmap.size_m: f32, closed(0.5, 50.0), "m", "side of the egocentric costmap (4 to 1024 px at costmap.resolution)",
            "costmap.resolution" => costmap.resolution: f32, closed(0.005, 1.0), "m/px", "costmap cell size (costmap.size_m / resolution: 4 to 1024 px)",
            "costmap.inscribed_radius" => costmap.inscribed_radius: f32, closed(0.0, 5.0), "m", "inscribed radius of the costmap (follows robot.radius unless given)",
            "costmap.footprint_padding" => costmap.footprint_padding: f32, closed(0.0, 1.0), "m", "clearance added to the inscribed radius (costmap_2d footprint_padding)",
            "costmap.inflation_radius" => costmap.inflation_radius: f32, closed(0.0, 10.0), "m", "costmap inflation radius (at least inscribed radius + padding, at most 90 cells)",
            "costmap.cost_scaling" => costmap.cost_scaling: f32, closed(0.0, 1e3), "1/m", "exponential decay of the inflation cost (costmap_2d cost_scaling_factor)",
            "crowd.n_pedestrians" => crowd.n_pedestrians: usize, closed(0.0, 1000.0), "", "number of pedestrians",
            "crowd.radius" => crowd.radius: f32, closed(0.05, 1.0), "m", "pedestrian body radius",
            "crowd.speed_mean" => crowd.speed_mean: f32, closed(0.0, 5.0), "m/s", "mean desired walking speed",
            "crowd.speed_std" => crowd.speed_std: f32, closed(0.0, 5.0), "m/s", "standard deviation of the desired speed",
            "crowd.speed_min" => crowd.speed_min: f32, closed(0.0, 5.0), "m/s", "lowest desired speed (at most crowd.speed_max)",
            "crowd.speed_max" => crowd.speed_max: f32, closed(0.0, 5.0), "m/s", "highest desired speed (at least crowd.speed_min)",
            "crowd.mass" => crowd.mass: f32, closed(1e-3, 1e4), "kg", "pedestrian mass",
            "crowd.goal_tolerance" => crowd.goal_tolerance: f32, closed(0.05, 10.0), "m", "a pedestrian picks a new goal within this distance of its goal",
            "crowd.planning_resolution" => crowd.planning_resolution: f32, closed(0.01, 2.0), "m", "cell size of the grid pedestrians plan on",
            "crowd.robot_repulsion" => crowd.robot_repulsion: f32, closed(0.0, 100.0), "", "the robot's repulsion on pedestrians, as a multiple of a pedestrian's",
            "crowd.robot_evasion" => crowd.robot_evasion: f32, closed(0.0, 100.0), "", "sidestep from the robot, as a fraction of its repulsion (0 = off)",
            "crowd.tau" => crowd.forces.tau: f32, closed(1e-3, 100.0), "s", "relaxation time toward the desired velocity",
            "crowd.v0" => crowd.forces.v0: f32, closed(0.0, 1e3), "m^2/s^2", "pedestrian repulsion strength V0",
            "crowd.sigma" => crowd.forces.sigma: f32, closed(1e-3, 10.0), "m", "pedestrian repulsion range sigma",
            "crowd.u0" => crowd.forces.u0: f32, closed(0.0, 1e3), "m^2/s^2", "wall repulsion strength U0",
            "crowd.r" => crowd.forces.r: f32, closed(1e-3, 10.0), "m", "wall repulsion range R",
            "crowd.fov_deg" => crowd.forces.fov_deg: f32, closed(0.0, 180.0), "deg", "half field of view of a pedestrian",
            "crowd.out_of_view_weight" => crowd.forces.out_of_view_weight: f32, closed(0.0, 1.0), "", "weight of forces from outside the field of view",
            "crowd.step_time" => crowd.forces.step_time: f32, closed(0.0, 10.0), "s", "time step of the elliptical potential's step length",
            "crowd.cutoff" => crowd.forces.cutoff: f32, closed(0.0, 100.0), "m", "agents and walls farther than this exert no force",
            "crowd.vmax_factor" => crowd.forces.vmax_factor: f32, closed(1.0, 10.0), "", "speed cap as a multiple of the desired speed",
            "crowd.ttc.k" => crowd.ttc.k: f32, closed(0.0, 100.0), "m^2/s^2", "time-to-collision model (crowd.model ttc): interaction strength k",
            "crowd.ttc.tau0" => crowd.ttc.tau0: f32, closed(1e-2, 100.0), "s", "time-to-collision model: truncation time tau0",
            "crowd.ttc.horizon" => crowd.ttc.horizon: f32, closed(1e-2, 100.0), "s", "time-to-collision model: collisions predicted later are ignored",
            "crowd.ttc.range" => crowd.ttc.range: f32, closed(0.0, 100.0), "m", "time-to-collision model: neighbours farther are ignored",
            "crowd.ttc.max_force" => crowd.ttc.max_force: f32, closed(0.0, 1e3), "m/s^2", "time-to-collision model: cap on the summed interaction force",
            "crowd.ttc.side_bias" => crowd.ttc.side_bias: f32, closed(0.0, 10.0), "", "time-to-collision model: push to the right, as a fraction of each interaction (breaks head-on symmetry)",
            "crowd.ttc.margin" => crowd.ttc.margin: f32, closed(0.0, 2.0), "m", "time-to-collision model: personal space added to the sum of two radii",
            "crowd.orca.time_horizon" => crowd.orca.time_horizon: f32, closed(1e-2, 100.0), "s", "ORCA (crowd.model orca): time horizon for other agents",
            "crowd.orca.range" => crowd.orca.range: f32, closed(0.0, 100.0), "m", "ORCA: neighbours farther are ignored",
            "crowd.orca.max_neighbours" => crowd.orca.max_neighbours: usize, closed(1.0, 1000.0), "", "ORCA: at most this many nearest neighbours",
            "crowd.orca.margin" => crowd.orca.margin: f32, closed(0.0, 2.0), "m", "ORCA: personal space added to each agent's radius",
            "crowd.orca.side_bias" => crowd.orca.side_bias: f32, closed(0.0, 10.0), "", "ORCA: with neighbours near, lean right by this fraction of the desired speed (breaks deadlocks)",
            "crowd.reaction.impassive" => crowd.reaction.impassive: f32, closed(0.0, 1.0), "", "share of the crowd that does not react to the robot (reaction shares sum to at most 1; the rest react regularly)",
            "crowd.reaction.surprised" => crowd.reaction.surprised: f32, closed(0.0, 1.0), "", "share of the crowd that stops briefly when the robot comes close in front",
            "crowd.reaction.curious" => crowd.reaction.curious: f32, closed(0.0, 1.0), "", "share of the crowd that walks up to the robot, watches it, then walks on",
            "crowd.reaction.scared" => crowd.reaction.scared: f32, closed(0.0, 1.0), "", "share of the crowd that keeps a larger distance from the robot and hurries away",
            "crowd.reaction.threatening" => crowd.reaction.threatening: f32, closed(0.0, 1.0), "", "share of the crowd that steps into the robot's path and blocks it",
            "crowd.reaction.surprise_distance" => crowd.reaction.surprise_distance: f32, closed(0.0, 20.0), "m", "surprised: stops when the robot's footprint comes this close in front",
            "crowd.reaction.surprise_time" => crowd.reaction.surprise_time: f32, closed(0.0, 60.0), "s", "surprised: how long it stands before walking on",
            "crowd.reaction.curious_distance" => crowd.reaction.curious_distance: f32, closed(0.0, 20.0), "m", "curious: notices the robot this close (footprint to footprint)",
            "crowd.reaction.curious_speed" => crowd.reaction.curious_speed: f32, closed(0.0, 5.0), "m/s", "curious: walks toward the robot at most this fast",
            "crowd.reaction.curious_gap" => crowd.reaction.curious_gap: f32, closed(0.0, 10.0), "m", "curious: stops this far from the robot (footprint to footprint)",
            "crowd.reaction.curious_time" => crowd.reaction.curious_time: f32, closed(0.0, 60.0), "s", "curious: watches the robot this long, then walks on",
            "crowd.reaction.scared_distance" => crowd.reaction.scared_distance: f32, closed(0.0, 20.0), "m", "scared: flees the robot within this distance (footprint to footprint)",
            "crowd.reaction.scared_repulsion" => crowd.reaction.scared_repulsion: f32, closed(0.0, 100.0), "", "scared: the robot's repulsion as a multiple of what a regular person feels",
            "crowd.reaction.scared_speed" => crowd.reaction.scared_speed: f32, closed(1.0, 3.0), "", "scared: fleeing, desired and top speed as a multiple of its own",
            "crowd.reaction.threat_distance" => crowd.reaction.threat_distance: f32, closed(0.0, 20.0), "m", "threatening: goes for the robot's path when it comes this close (footprint to footprint)",
            "crowd.reaction.threat_lead" => crowd.reaction.threat_lead: f32, closed(0.0, 5.0), "m", "threatening: stands this far in front of the robot's footprint, on its heading",
            "crowd.reaction.threat_time" => crowd.reaction.threat_time: f32, closed(0.0, 600.0), "s", "threatening: blocks the robot at most this long per encounter",
            "crowd.kind.patient" => crowd.kind.patient: f32, closed(0.0, 1.0), "", "share of the crowd that are slow patients with a walker or wheelchair (kind shares sum to at most 1; the rest are adults)",
            "crowd.kind.staff" => crowd.kind.staff: f32, closed(0.0, 1.0), "", "share of the crowd that are staff in a hurry",
            "crowd.kind.trolley" => crowd.kind.trolley: f32, closed(0.0, 1.0), "", "share of the crowd that are pushed beds or trolleys (wide, slow, heavy)",
            "crowd.kind.patient_radius" => crowd.kind.patient_radius: f32, closed(0.05, 1.5), "m", "patient: radius with its walker or wheelchair",
            "crowd.kind.patient_speed_min" => crowd.kind.patient_speed_min: f32, closed(0.0, 5.0), "m/s", "patient: lowest desired speed (uniform draw; at most crowd.kind.patient_speed_max)",
            "crowd.kind.patient_speed_max" => crowd.kind.patient_speed_max: f32, closed(0.0, 5.0), "m/s", "patient: highest desired speed (at least crowd.kind.patient_speed_min)",
            "crowd.kind.staff_speed_min" => crowd.kind.staff_speed_min: f32, closed(0.0, 5.0), "m/s", "staff: lowest desired speed (uniform draw; at most crowd.kind.staff_speed_max)",
            "crowd.kind.staff_speed_max" => crowd.kind.staff_speed_max: f32, closed(0.0, 5.0), "m/s", "staff: highest desired speed (at least crowd.kind.staff_speed_min)",
            "crowd.kind.trolley_radius" => crowd.kind.trolley_radius: f32, closed(0.05, 1.5), "m", "trolley: radius of the disc it and its pusher take",
            "crowd.kind.trolley_speed_min" => crowd.kind.trolley_speed_min: f32, closed(0.0, 5.0), "m/s", "trolley: lowest desired speed (uniform draw; at most crowd.kind.trolley_speed_max)",
            "crowd.kind.trolley_speed_max" => crowd.kind.trolley_speed_max: f32, closed(0.0, 5.0), "m/s", "trolley: highest desired speed (at least crowd.kind.trolley_speed_min)",
            "crowd.kind.trolley_mass" => crowd.kind.trolley_mass: f32, closed(1e-3, 1e4), "kg", "trolley: mass with its pusher",
            "crowd.groups.fraction" => crowd.groups.fraction: f32, closed(0.0, 1.0), "", "share of the crowd's people who walk in groups (0 = none)",
            "crowd.groups.size_max" => crowd.groups.size_max: usize, closed(2.0, 4.0), "", "largest walking group (sizes drawn uniformly from 2)",
            "crowd.groups.gaze" => crowd.groups.gaze: f32, closed(0.0, 100.0), "1/s", "walking groups: gaze force per radian of head turn times the velocity (Moussaid 2010 beta1)",
            "crowd.groups.coherence" => crowd.groups.coherence: f32, closed(0.0, 100.0), "m/s^2", "walking groups: pull toward the centre of mass beyond (N-1)/2 m (beta2)",
            "crowd.groups.repulsion" => crowd.groups.repulsion: f32, closed(0.0, 100.0), "m/s^2", "walking groups: push between members closer than 2 radii + personal space (beta3)",
            "crowd.groups.personal_space" => crowd.groups.personal_space: f32, closed(0.0, 2.0), "m", "walking groups: clearance members keep between their discs",
            "crowd.groups.leave_rate" => crowd.groups.leave_rate: f32, closed(0.0, 10.0), "1/s", "rate at which a member leaves its group for a goal of its own (0 = never)",
            "crowd.groups.join_rate" => crowd.groups.join_rate: f32, closed(0.0, 10.0), "1/s", "rate at which a lone walker joins a group within crowd.groups.join_range (0 = never)",
            "crowd.groups.join_range" => crowd.groups.join_range: f32, closed(0.0, 100.0), "m", "a lone walker joins only a group whose centre of mass is this near",
            "crowd.conversations.count" => crowd.groups.conversations: usize, closed(0.0, 100.0), "", "standing conversations (F-formations) drawn from the crowd at each reset",
            "crowd.conversations.size_max" => crowd.groups.conversation_size_max: usize, closed(2.0, 5.0), "", "largest conversation (sizes drawn uniformly from 2)",
            "crowd.conversations.duration" => crowd.groups.conversation_duration: f32, closed(0.0, 1e5), "s", "mean time a conversation stands before it disperses (each in [0.5, 1.5] of it)",
            "crowd.conversations.spacing" => crowd.groups.conversation_spacing: f32, closed(0.5, 2.0), "m", "distance between neighbours on a conversation's circle",
            "crowd.conversations.repulsion" => crowd.groups.ospace_repulsion: f32, closed(0.0, 1e3), "m/s^2", "push of a conversation's o-space on people not in it",
            "crowd.conversations.range" => crowd.groups.ospace_range: f32, closed(0.01, 10.0), "m", "decay length of that push beyond the members' circle",
            "crowd.queues.count" => crowd.groups.queues: usize, closed(0.0, 100.0), "", "queues drawn at the map's places at each reset (from the crowd)",
            "crowd.queues.length" => crowd.groups.queue_length: usize, closed(1.0, 50.0), "", "people in a queue at the reset, and what walkers joining keep it at",
            "crowd.queues.service_time" => crowd.groups.service_time: f32, closed(0.0, 1e5), "s", "mean service time at a queue's head (each in [0.5, 1.5] of it)",
            "crowd.queues.spacing" => crowd.groups.queue_spacing: f32, closed(0.3, 3.0), "m", "distance between people in a queue",
            "crowd.queues.join_rate" => crowd.groups.queue_join_rate: f32, closed(0.0, 10.0), "1/s", "rate at which a lone walker is sent to a queue shorter than crowd.queues.length",
            "crowd.headway.time" => crowd.headway.time: f32, closed(0.0, 10.0), "s", "headway rule: a walker's desired speed is capped at (free gap to the person ahead walking its way - crowd.headway.min_gap) / this (0 = off; docs/crowd.md)",
            "crowd.headway.min_gap" => crowd.headway.min_gap: f32, closed(0.0, 5.0), "m", "headway rule: free gap (footprint to footprint) to the person ahead at which a walker stands",
            "planner.lethal_radius" => planner.lethal_radius: f32, closed(0.0, 5.0), "m", "global planner: cells closer than this to an obstacle are impassable",
            "planner.cost_radius" => planner.cost_radius: f32, closed(0.0, 10.0), "m", "global planner: cells closer than this to an obstacle cost extra",
            "planner.cost_weight" => planner.cost_weight: f32, closed(0.0, 1e4), "", "global planner: extra cost per metre at the lethal radius",
            "planner.cost_decay" => planner.cost_decay: f32, closed(0.0, 1e3), "1/m", "global planner: exponential decay of the extra cost",
            "planner.snap_radius" => planner.snap_radius: f32, closed(0.0, 10.0), "m", "global planner: a start or goal in the lethal zone moves to a free cell this close",
            "actuation.delay_steps" => perturb.delay_steps: u32, closed(0.0, 100.0), "", "actuation delay: a command applies this many control periods after it is given (0 = at once)",
            "actuation.lag" => perturb.lag: f32, closed(0.0, 10.0), "s", "time constant of a first-order lag from the command to the tracked velocity (0 = none)",
            "actuation.velocity_noise" => perturb.velocity_noise: f32, closed(0.0, 1.0), "", "velocity-tracking noise: relative std of the achieved v and w, per control period (0 = exact)",
            "actuation.slip" => perturb.slip: f32, closed(0.0, 0.9), "", "wheel slip: per control period a fraction uniform in [0, slip] of the motion is lost, unseen by the odometry",
            "odometry.drift" => perturb.drift: f32, closed(0.0, 1.0), "", "odometry drift: the pose the task and the policy see moves from the true one by this fraction of the distance travelled",
            "odometry.heading_drift" => perturb.heading_drift: f32, closed(0.0, 1.0), "rad/m", "odometry drift of the seen heading per metre travelled",
            "odometry.jump_rate" => perturb.jump_rate: f32, closed(0.0, 10.0), "1/s", "localisation jumps per second (Poisson; size odometry.jump_std)",
            "odometry.jump_std" => perturb.jump_std: f32, closed(0.0, 10.0), "m", "standard deviation of a localisation jump in x and in y",
            "lidar.dropout" => perturb.dropout: f32, closed(0.0, 1.0), "", "fraction of lidar beams dropped per scan (NaN, REP 117's invalid reading)",
            "lidar.dropout_inf" => perturb.dropout_inf: f32, closed(0.0, 1.0), "", "share of the dropped beams that read +inf (REP 117's no return) instead of NaN",
            "timing.jitter" => perturb.jitter: f32, closed(0.0, 0.9), "", "control-period jitter: each period lasts control_period * (1 + u), u uniform in [-jitter, jitter]",
        }
    };
}

impl WorldConfig {
    config_fields!(impl_get);
    config_fields!(impl_set);
    config_fields!(impl_settings);

    /// Applies `(key, value)` overrides, then validates. Derived settings follow their source
    /// unless their own key is among the overrides ("set explicitly" = given here, whatever
    /// the value): `lidar.angle_increment` spreads `lidar.n_beams` over 360 degrees and
    /// `costmap.inscribed_radius` is `robot.radius` (the task's settings that follow the
    /// world: `TaskConfig::for_world`).
    pub fn with_overrides(mut self, overrides: &[(String, f64)]) -> Result<Self> {
        for (k, v) in overrides {
            self.set(k, *v)?;
        }
        let given = |key: &str| overrides.iter().any(|(k, _)| k == key);
        if !given("lidar.angle_increment") {
            self.lidar.angle_increment =
                2.0 * std::f32::consts::PI / self.lidar.n_beams.max(1) as f32;
        }
        if !given("costmap.inscribed_radius") {
            self.costmap.inscribed_radius = self.robot.radius;
        }
        self.validate()?;
        Ok(self)
    }
}
