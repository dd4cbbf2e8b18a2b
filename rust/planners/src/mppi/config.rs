//! MPPI's settings: Nav2's published defaults, the robot's limits, and their checks.

use crate::error::{check_range, PlannerError};

/// Parameters of the MPPI planner.
///
/// [`MppiConfig::nav2`] is Nav2's `nav2_mppi_controller` as published (its README's parameter
/// tables and example configuration, for a 0.5 m/s robot). The default is that, with the
/// project's robot limits (as DWA's defaults) and sized for them by Nav2's own rules
/// ([`MppiConfig::sized_for`] on the 3 m costmap radius): 40 steps, not 56, and so on.
#[derive(Debug, Clone, PartialEq)]
pub struct MppiConfig {
    /// Sampled control sequences per iteration (Nav2 `batch_size`). Default 2000, Nav2's
    /// example configuration (its parameter table declares 1000).
    pub batch_size: usize,
    /// Steps of each sequence (Nav2 `time_steps` 56; default 40, [`MppiConfig::sized_for`]).
    pub time_steps: usize,
    /// Time between steps \[s\] (Nav2 `model_dt`). Default 0.05: horizon 56 x 0.05 = 2.8 s.
    pub model_dt: f32,
    /// Sample-and-update rounds per decision (Nav2 `iteration_count`). Default 1.
    pub iteration_count: usize,
    /// Softmax temperature over the trajectory costs (Nav2 `temperature`); near 0 takes the
    /// best sample, large values the plain mean. Default 0.3.
    pub temperature: f32,
    /// Weight of the control cost between the previous sequence and each sample (Nav2
    /// `gamma` 0.015, Williams et al.'s information-theoretic term; default 0.005,
    /// [`MppiConfig::sized_for`]).
    pub gamma: f32,
    /// Standard deviation of the linear velocity noise \[m/s\] (Nav2 `vx_std` 0.2; default
    /// 0.35, [`MppiConfig::sized_for`]).
    pub vx_std: f32,
    /// Standard deviation of the angular velocity noise \[rad/s\] (Nav2 `wz_std`). Default 0.4.
    pub wz_std: f32,
    /// Lowest linear velocity \[m/s\] (Nav2 `vx_min`, -0.35: MPPI may reverse). Default -0.35.
    pub v_min: f32,
    /// Highest linear velocity \[m/s\] (Nav2 `vx_max` 0.5; default the robot's 1.5).
    pub v_max: f32,
    /// Largest angular speed \[rad/s\] (Nav2 `wz_max` 1.9; default the robot's 1.5).
    pub w_max: f32,
    /// Linear acceleration limit of the motion model \[m/s²\] (Nav2 `ax_max` 3.0; follows the
    /// robot's `acc_v`, 2.5 by default).
    pub acc_v: f32,
    /// Angular acceleration limit of the motion model \[rad/s²\] (Nav2 `az_max` 3.5; follows
    /// the robot's `acc_w`, 3.2 by default).
    pub acc_w: f32,
    /// Control period \[s\]: the warm start shifts the previous sequence by
    /// `round(control_period / model_dt)` steps (Nav2 shifts one step, its advice being
    /// `model_dt` = control period), and the command stays within what one period reaches.
    /// Default 0.1.
    pub control_period: f32,
    /// Seed of the planner's own noise generator: same seed, same inputs, same commands.
    /// Default 0.
    pub seed: u32,
    /// Draw fresh noise every decision (Nav2 `regenerate_noises`) instead of once, at the
    /// first decision, for all (Nav2's default, false).
    pub regenerate_noises: bool,
    /// Threads that score the samples (1 = on the caller's thread, no allocation). The
    /// samples are split into fixed blocks merged in order, so every thread count gives the
    /// same commands, bit for bit. Default 1.
    pub threads: usize,
    /// Constraint critic weight (Nav2 4.0): velocities beyond the limits, times `model_dt`.
    pub constraint_weight: f32,
    /// Cost critic weight (Nav2 3.81): the mean costmap value of the checked points / 254.
    pub cost_weight: f32,
    /// Cost critic: cost of a trajectory with a point on an inscribed or lethal cell (Nav2
    /// `collision_cost` 1e6).
    pub collision_cost: f32,
    /// Cost critic: within this distance of the goal only collisions count \[m\] (Nav2
    /// `near_goal_distance`, 0.5 in its table).
    pub cost_near_goal_distance: f32,
    /// Cost critic: every how many trajectory points the costmap is read (Nav2
    /// `trajectory_point_step` 2).
    pub cost_point_step: usize,
    /// Goal critic weight (Nav2 5.0): mean distance of the trajectory's points to the goal.
    pub goal_weight: f32,
    /// Goal critic applies within this distance of the goal \[m\] (Nav2 1.4).
    pub goal_threshold: f32,
    /// Goal angle critic weight (Nav2 3.0): mean heading error to the path's final direction.
    pub goal_angle_weight: f32,
    /// Goal angle critic applies within this distance of the goal \[m\] (Nav2 0.5).
    pub goal_angle_threshold: f32,
    /// Path align critic weight (Nav2 10.0 in its table, 14.0 in its example): mean distance
    /// of trajectory points to the path point at the same distance travelled.
    pub path_align_weight: f32,
    /// Path align critic applies farther than this from the goal \[m\] (Nav2 0.5).
    pub path_align_threshold: f32,
    /// Path align critic applies once some trajectory reaches this many path points (Nav2
    /// `offset_from_furthest` 20 for its 0.025 m path spacing; default 10,
    /// [`MppiConfig::sized_for`]).
    pub path_align_offset: usize,
    /// Path align critic: every how many trajectory points are compared (Nav2 4).
    pub path_align_point_step: usize,
    /// Path align critic is off when more than this share of the path is in collision (Nav2
    /// `max_path_occupancy_ratio` 0.07): the obstacle and path follow critics take over.
    pub path_align_max_occupancy: f32,
    /// Path follow critic weight (Nav2 5.0): the trajectory end's distance to the path point
    /// `path_follow_offset` beyond the furthest one any trajectory reaches.
    pub path_follow_weight: f32,
    /// Path follow critic: points beyond the furthest reached (Nav2 6).
    pub path_follow_offset: usize,
    /// Path follow critic applies farther than this from the goal \[m\] (Nav2 1.4).
    pub path_follow_threshold: f32,
    /// Path angle critic weight (Nav2 2.2): mean angle between heading and the direction to
    /// the path point `path_angle_offset` beyond the furthest reached.
    pub path_angle_weight: f32,
    /// Path angle critic: points beyond the furthest reached (Nav2 4).
    pub path_angle_offset: usize,
    /// Path angle critic applies farther than this from the goal \[m\] (Nav2 0.5).
    pub path_angle_threshold: f32,
    /// Path angle critic applies only when that path point is more than this off the robot's
    /// heading \[rad\] (Nav2 `max_angle_to_furthest` 0.785398, pi / 4).
    pub path_angle_max_angle: f32,
    /// Prefer forward critic weight (Nav2 5.0): reversing distance, sum of max(-v, 0) dt.
    pub prefer_forward_weight: f32,
    /// Prefer forward critic applies farther than this from the goal \[m\] (Nav2 0.5).
    pub prefer_forward_threshold: f32,
    /// Twirling critic weight: mean |w|. Nav2's table gives 10.0 when enabled; its example
    /// configuration leaves the critic out, so the default is 0 (off).
    pub twirling_weight: f32,
}

/// Nav2's robot speed its defaults are tuned for \[m/s\] (its `vx_max`).
const NAV2_SPEED: f32 = 0.5;
/// The engine's path spacing \[m\] (its A* grid).
const PATH_SPACING: f32 = 0.1;
/// The engine's costmap radius \[m\] (6 m side).
const COSTMAP_RADIUS: f32 = 3.0;

/// The softmax temperature for this engine (Nav2's 0.3): at 0.3 the weighted mean of the
/// samples dithered the robot within 0.1-0.35 m of walls until the time limit on generated
/// layouts (docs/planners.md, measured).
pub const ENGINE_TEMPERATURE: f32 = 0.1;
/// The cost critic's weight for this engine's costmap (Nav2's 3.81): with the lower
/// temperature alone the sampled motion still hugged walls (docs/planners.md, measured).
pub const ENGINE_COST_WEIGHT: f32 = 10.0;

impl Default for MppiConfig {
    /// Nav2's defaults for the project's robot (1.5 m/s, 1.5 rad/s, 2.5 m/s², 3.2 rad/s²,
    /// 0.1 s control period) on its 6 m costmap, with this engine's temperature and cost
    /// weight ([`ENGINE_TEMPERATURE`], [`ENGINE_COST_WEIGHT`]).
    fn default() -> Self {
        Self {
            v_max: 1.5,
            w_max: 1.5,
            acc_v: 2.5,
            acc_w: 3.2,
            temperature: ENGINE_TEMPERATURE,
            cost_weight: ENGINE_COST_WEIGHT,
            ..Self::nav2()
        }
        .sized_for(COSTMAP_RADIUS)
    }
}

impl MppiConfig {
    /// Nav2's published defaults, its robot's limits included (`vx_max` 0.5 m/s, `wz_max`
    /// 1.9 rad/s, `ax_max` 3 m/s², `az_max` 3.5 rad/s²).
    pub fn nav2() -> Self {
        Self {
            batch_size: 2000,
            time_steps: 56,
            model_dt: 0.05,
            iteration_count: 1,
            temperature: 0.3,
            gamma: 0.015,
            vx_std: 0.2,
            wz_std: 0.4,
            v_min: -0.35,
            v_max: 0.5,
            w_max: 1.9,
            acc_v: 3.0,
            acc_w: 3.5,
            control_period: 0.1,
            seed: 0,
            regenerate_noises: false,
            threads: 1,
            constraint_weight: 4.0,
            cost_weight: 3.81,
            collision_cost: 1.0e6,
            cost_near_goal_distance: 0.5,
            cost_point_step: 2,
            goal_weight: 5.0,
            goal_threshold: 1.4,
            goal_angle_weight: 3.0,
            goal_angle_threshold: 0.5,
            path_align_weight: 10.0,
            path_align_threshold: 0.5,
            path_align_offset: 20,
            path_align_point_step: 4,
            path_align_max_occupancy: 0.07,
            path_follow_weight: 5.0,
            path_follow_offset: 6,
            path_follow_threshold: 1.4,
            path_angle_weight: 2.2,
            path_angle_offset: 4,
            path_angle_threshold: 0.5,
            path_angle_max_angle: std::f32::consts::FRAC_PI_4,
            prefer_forward_weight: 5.0,
            prefer_forward_threshold: 0.5,
            twirling_weight: 0.0,
        }
    }

    /// Nav2's settings sized for this config's `v_max` on a costmap of `costmap_radius` \[m\],
    /// by the rules of Nav2's README ("Prediction Horizon, Costmap Sizing, and Offsets"), from
    /// Nav2's values for its 0.5 m/s: the horizon at `v_max` stays within the costmap radius
    /// (at most Nav2's 56 steps; 40 at 1.5 m/s and 3 m: a longer one holds the robot to the
    /// path the costmap shows), the path align offset is a third of that distance in path
    /// points (0.1 m apart; Nav2's `horizon * speed / resolution / 3`), the linear noise grows
    /// with the speed ("the faster the robot, the higher the std"; as its square root: 0.35
    /// m/s at 1.5 m/s) and `gamma` falls with it (0.005), so that the control cost does not
    /// hold the robot near Nav2's speed.
    pub fn sized_for(mut self, costmap_radius: f32) -> Self {
        let nav2 = Self::nav2();
        let speed = self.v_max.max(0.05);
        let steps = (costmap_radius.max(0.0) / (speed * self.model_dt)).floor() as usize;
        self.time_steps = steps.clamp(2, nav2.time_steps);
        let reach = self.time_steps as f32 * self.model_dt * speed;
        self.path_align_offset = (reach / PATH_SPACING / 3.0).round() as usize;
        self.vx_std = nav2.vx_std * (speed / NAV2_SPEED).sqrt();
        self.gamma = nav2.gamma * NAV2_SPEED / speed;
        self
    }
}

fn check_count(
    field: &'static str,
    n: usize,
    lo: usize,
    hi: usize,
    expected: &'static str,
) -> Result<(), PlannerError> {
    if (lo..=hi).contains(&n) {
        Ok(())
    } else {
        Err(PlannerError::InvalidConfig {
            field,
            value: n as f64,
            expected,
        })
    }
}

impl MppiConfig {
    /// Checks every field; the error names the field and its valid range.
    pub fn validate(&self) -> Result<(), PlannerError> {
        check_count(
            "batch_size",
            self.batch_size,
            1,
            100_000,
            "an integer in [1, 100000]",
        )?;
        check_count(
            "time_steps",
            self.time_steps,
            2,
            1000,
            "an integer in [2, 1000]",
        )?;
        check_count(
            "iteration_count",
            self.iteration_count,
            1,
            100,
            "an integer in [1, 100]",
        )?;
        check_count("threads", self.threads, 1, 256, "an integer in [1, 256]")?;
        for (field, n) in [
            ("cost_point_step", self.cost_point_step),
            ("path_align_point_step", self.path_align_point_step),
        ] {
            check_count(field, n, 1, 1000, "an integer in [1, 1000]")?;
        }
        for (field, n) in [
            ("path_align_offset", self.path_align_offset),
            ("path_follow_offset", self.path_follow_offset),
            ("path_angle_offset", self.path_angle_offset),
        ] {
            check_count(field, n, 0, 10_000, "an integer in [0, 10000]")?;
        }
        check_range("model_dt", self.model_dt, 1e-3, 1.0, "in [0.001, 1] [s]")?;
        check_range("temperature", self.temperature, 1e-6, 1e6, "in [1e-6, 1e6]")?;
        check_range("gamma", self.gamma, 0.0, 1e3, "in [0, 1000]")?;
        check_range("vx_std", self.vx_std, 0.0, 20.0, "in [0, 20] [m/s]")?;
        check_range("wz_std", self.wz_std, 0.0, 20.0, "in [0, 20] [rad/s]")?;
        check_range(
            "v_max",
            self.v_max,
            f32::MIN_POSITIVE,
            20.0,
            "in (0, 20] [m/s]",
        )?;
        check_range(
            "v_min",
            self.v_min,
            -20.0,
            self.v_max,
            "finite and in [-20, v_max] [m/s]",
        )?;
        check_range(
            "w_max",
            self.w_max,
            f32::MIN_POSITIVE,
            20.0,
            "in (0, 20] [rad/s]",
        )?;
        check_range(
            "acc_v",
            self.acc_v,
            f32::MIN_POSITIVE,
            100.0,
            "in (0, 100] [m/s^2]",
        )?;
        check_range(
            "acc_w",
            self.acc_w,
            f32::MIN_POSITIVE,
            100.0,
            "in (0, 100] [rad/s^2]",
        )?;
        check_range(
            "control_period",
            self.control_period,
            1e-3,
            10.0,
            "in [0.001, 10] [s]",
        )?;
        for (field, w) in [
            ("constraint_weight", self.constraint_weight),
            ("cost_weight", self.cost_weight),
            ("collision_cost", self.collision_cost),
            ("goal_weight", self.goal_weight),
            ("goal_angle_weight", self.goal_angle_weight),
            ("path_align_weight", self.path_align_weight),
            ("path_follow_weight", self.path_follow_weight),
            ("path_angle_weight", self.path_angle_weight),
            ("prefer_forward_weight", self.prefer_forward_weight),
            ("twirling_weight", self.twirling_weight),
        ] {
            check_range(field, w, 0.0, 1e9, "in [0, 1e9]")?;
        }
        for (field, d) in [
            ("cost_near_goal_distance", self.cost_near_goal_distance),
            ("goal_threshold", self.goal_threshold),
            ("goal_angle_threshold", self.goal_angle_threshold),
            ("path_align_threshold", self.path_align_threshold),
            ("path_follow_threshold", self.path_follow_threshold),
            ("path_angle_threshold", self.path_angle_threshold),
            ("prefer_forward_threshold", self.prefer_forward_threshold),
        ] {
            check_range(field, d, 0.0, 100.0, "in [0, 100] [m]")?;
        }
        check_range(
            "path_align_max_occupancy",
            self.path_align_max_occupancy,
            0.0,
            1.0,
            "in [0, 1]",
        )?;
        check_range(
            "path_angle_max_angle",
            self.path_angle_max_angle,
            0.0,
            std::f32::consts::PI,
            "in [0, pi] [rad]",
        )?;
        if self.batch_size.saturating_mul(self.time_steps) > 10_000_000 {
            return Err(PlannerError::InvalidConfig {
                field: "batch_size",
                value: self.batch_size as f64,
                expected: "small enough for batch_size * time_steps <= 1e7",
            });
        }
        Ok(())
    }

    /// Steps the warm start shifts the previous sequence by: one control period.
    pub(super) fn shift(&self) -> usize {
        ((self.control_period / self.model_dt).round() as usize).clamp(1, self.time_steps)
    }
}
