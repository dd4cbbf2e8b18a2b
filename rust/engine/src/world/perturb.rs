//! What a real robot adds to the perfect simulator (issue 31, docs/robustness.md): actuation
//! delay and lag, velocity-tracking noise and wheel slip, odometry drift with localisation
//! jumps, lidar beam dropout and control-period jitter. Every one is off by default (the
//! world then takes exactly the code path it took before) and draws from its own random
//! stream, seeded from the episode's seed, so turning one on changes neither the crowd's draws
//! nor another perturbation's.

use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64Mcg;

use crate::error::{check_range, config_error, Result};

use super::RobotConfig;

/// The perturbations' settings (`actuation.*`, `odometry.*`, `lidar.dropout*`,
/// `timing.jitter`); all 0 = the perfect simulator.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PerturbConfig {
    /// A command applies this many control periods after it was given (zeros before).
    pub delay_steps: u32,
    /// Time constant of a first-order lag between the command and the velocity the drive
    /// tracks, before the acceleration limits [s] (0 = none).
    pub lag: f32,
    /// Standard deviation of the relative velocity-tracking error, drawn per control period
    /// for v and w apart (0.1 = the robot moves 10 % faster or slower than its drive says).
    pub velocity_noise: f32,
    /// Wheel slip: per control period, a fraction uniform in [0, slip] of the drive's motion
    /// is lost (the drive, i.e. the wheel odometry, does not see it).
    pub slip: f32,
    /// Odometry drift: the pose the task and the policy see moves away from the true pose by
    /// this fraction of the distance travelled, in a direction drawn per episode.
    pub drift: f32,
    /// Heading drift of that pose [rad per metre travelled], sign drawn per episode.
    pub heading_drift: f32,
    /// Localisation jumps per second (Poisson): the seen pose jumps by N(0, jump_std) in x
    /// and y.
    pub jump_rate: f32,
    /// See `jump_rate` [m].
    pub jump_std: f32,
    /// Fraction of the lidar's beams dropped per scan, each independently.
    pub dropout: f32,
    /// Share of the dropped beams that read +inf (REP 117: no return) rather than NaN
    /// (REP 117: an invalid measurement).
    pub dropout_inf: f32,
    /// Control-period jitter: each period lasts `timing.control_period * (1 + u)`, u uniform
    /// in [-jitter, jitter].
    pub jitter: f32,
}

impl PerturbConfig {
    /// The dotted names of its fields (declared with the world's in `config_fields!`).
    pub const KEYS: [&'static str; 11] = [
        "actuation.delay_steps",
        "actuation.lag",
        "actuation.velocity_noise",
        "actuation.slip",
        "odometry.drift",
        "odometry.heading_drift",
        "odometry.jump_rate",
        "odometry.jump_std",
        "lidar.dropout",
        "lidar.dropout_inf",
        "timing.jitter",
    ];

    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        if self.delay_steps > 100 {
            return Err(config_error(
                "actuation.delay_steps",
                format!("got {}, expected 0..=100", self.delay_steps),
            ));
        }
        check_range("actuation.lag", self.lag, 0.0, 10.0)?;
        check_range("actuation.velocity_noise", self.velocity_noise, 0.0, 1.0)?;
        check_range("actuation.slip", self.slip, 0.0, 0.9)?;
        check_range("odometry.drift", self.drift, 0.0, 1.0)?;
        check_range("odometry.heading_drift", self.heading_drift, 0.0, 1.0)?;
        check_range("odometry.jump_rate", self.jump_rate, 0.0, 10.0)?;
        check_range("odometry.jump_std", self.jump_std, 0.0, 10.0)?;
        check_range("lidar.dropout", self.dropout, 0.0, 1.0)?;
        check_range("lidar.dropout_inf", self.dropout_inf, 0.0, 1.0)?;
        check_range("timing.jitter", self.jitter, 0.0, 0.9)
    }

    /// Whether the seen pose can differ from the true one.
    pub fn drifts(&self) -> bool {
        self.drift > 0.0
            || self.heading_drift > 0.0
            || (self.jump_rate > 0.0 && self.jump_std > 0.0)
    }
}

/// Stream constants: each perturbation's generator is the episode seed mixed with its own.
const ACTUATION_STREAM: u64 = 0x5eed_0000_0000_ac70;
const ODOMETRY_STREAM: u64 = 0x5eed_0000_0000_0d0e;
const LIDAR_STREAM: u64 = 0x5eed_0000_0000_11da;
const TIMING_STREAM: u64 = 0x5eed_0000_0000_717e;

fn stream(seed: u64, constant: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(seed ^ constant)
}

/// The perturbations' state in one world: their generators, the commands in flight, the
/// seen pose's offset from the true one.
#[derive(Debug, Clone)]
pub(super) struct Perturbations {
    pub(super) cfg: PerturbConfig,
    actuation_rng: Pcg64Mcg,
    odometry_rng: Pcg64Mcg,
    /// The lidar's range noise (`lidar.noise_std`) and dropout draw from it.
    pub(super) lidar_rng: Pcg64Mcg,
    timing_rng: Pcg64Mcg,
    /// Commands given but not yet applied, oldest first (`delay_steps` of them).
    in_flight: VecDeque<[f32; 2]>,
    /// Seen minus true position [m] and heading [rad].
    offset: [f32; 3],
    /// Unit direction (world frame) in which the seen position drifts this episode.
    drift_direction: [f32; 2],
    /// +1 or -1: the direction of this episode's heading drift.
    heading_sign: f32,
    /// Distance travelled since the reset [m].
    travelled: f32,
}

impl Perturbations {
    pub(super) fn new(cfg: PerturbConfig, seed: u64) -> Self {
        let mut p = Self {
            cfg,
            actuation_rng: stream(seed, ACTUATION_STREAM),
            odometry_rng: stream(seed, ODOMETRY_STREAM),
            lidar_rng: stream(seed, LIDAR_STREAM),
            timing_rng: stream(seed, TIMING_STREAM),
            in_flight: VecDeque::new(),
            offset: [0.0; 3],
            drift_direction: [1.0, 0.0],
            heading_sign: 1.0,
            travelled: 0.0,
        };
        p.reset(Some(seed));
        p
    }

    /// A new episode: streams restart from `seed` when given; nothing in flight, no offset.
    pub(super) fn reset(&mut self, seed: Option<u64>) {
        if let Some(s) = seed {
            self.actuation_rng = stream(s, ACTUATION_STREAM);
            self.odometry_rng = stream(s, ODOMETRY_STREAM);
            self.lidar_rng = stream(s, LIDAR_STREAM);
            self.timing_rng = stream(s, TIMING_STREAM);
        }
        self.in_flight.clear();
        self.in_flight.extend(std::iter::repeat_n(
            [0.0, 0.0],
            self.cfg.delay_steps as usize,
        ));
        self.offset = [0.0; 3];
        self.travelled = 0.0;
        if self.cfg.drifts() {
            let a = self
                .odometry_rng
                .random_range(-std::f32::consts::PI..std::f32::consts::PI);
            self.drift_direction = [a.cos(), a.sin()];
            self.heading_sign = if self.odometry_rng.random_bool(0.5) {
                1.0
            } else {
                -1.0
            };
        }
    }

    /// Commands given but not yet applied, oldest first (the next to apply first).
    pub(super) fn in_flight(&self) -> impl Iterator<Item = [f32; 2]> + '_ {
        self.in_flight.iter().copied()
    }

    /// The command that applies now, given `command` now.
    pub(super) fn delayed(&mut self, command: [f32; 2]) -> [f32; 2] {
        if self.cfg.delay_steps == 0 {
            return command;
        }
        self.in_flight.push_back(command);
        self.in_flight.pop_front().unwrap_or(command)
    }

    /// This control period's duration [s].
    pub(super) fn period(&mut self, nominal: f32) -> f32 {
        if self.cfg.jitter == 0.0 {
            return nominal;
        }
        let j = self.cfg.jitter;
        nominal * (1.0 + self.timing_rng.random_range(-j..=j))
    }

    /// Multipliers of (v, w) from the drive to the motion this period (1 without noise and
    /// slip).
    pub(super) fn tracking(&mut self) -> [f32; 2] {
        let mut f = [1.0f32, 1.0];
        if self.cfg.velocity_noise > 0.0 {
            let n = Normal::new(0.0f32, self.cfg.velocity_noise).expect("validated");
            for x in &mut f {
                *x *= 1.0 + n.sample(&mut self.actuation_rng);
            }
        }
        if self.cfg.slip > 0.0 {
            for x in &mut f {
                *x *= 1.0 - self.actuation_rng.random_range(0.0..=self.cfg.slip);
            }
        }
        // Never reversed, never stopped outright: the wheels still drive.
        if f != [1.0, 1.0] {
            for x in &mut f {
                *x = x.clamp(0.05, 3.0);
            }
        }
        f
    }

    /// One substep of the drive toward `target` over `dt`: the first-order lag (if any),
    /// then the acceleration limits.
    pub(super) fn track(&self, drive: &mut [f32; 2], target: [f32; 2], rc: &RobotConfig, dt: f32) {
        if self.cfg.lag > 0.0 {
            let alpha = 1.0 - (-dt / self.cfg.lag).exp();
            drive[0] += ((target[0] - drive[0]) * alpha).clamp(-rc.acc_v * dt, rc.acc_v * dt);
            drive[1] += ((target[1] - drive[1]) * alpha).clamp(-rc.acc_w * dt, rc.acc_w * dt);
        } else {
            drive[0] += (target[0] - drive[0]).clamp(-rc.acc_v * dt, rc.acc_v * dt);
            drive[1] += (target[1] - drive[1]).clamp(-rc.acc_w * dt, rc.acc_w * dt);
        }
    }

    /// Moves the seen pose's offset after the robot moved from `before` to `after` (true
    /// positions) during a period of `period` seconds.
    pub(super) fn odometry(&mut self, before: [f32; 2], after: [f32; 2], period: f32) {
        if !self.cfg.drifts() {
            return;
        }
        let ds = ((after[0] - before[0]).powi(2) + (after[1] - before[1]).powi(2)).sqrt();
        self.travelled += ds;
        let c = &self.cfg;
        self.offset[0] += c.drift * ds * self.drift_direction[0];
        self.offset[1] += c.drift * ds * self.drift_direction[1];
        self.offset[2] += c.heading_drift * ds * self.heading_sign;
        if c.jump_rate > 0.0 && c.jump_std > 0.0 {
            let p = 1.0 - (-c.jump_rate * period).exp();
            if self.odometry_rng.random_bool(f64::from(p.clamp(0.0, 1.0))) {
                let n = Normal::new(0.0f32, c.jump_std).expect("validated");
                self.offset[0] += n.sample(&mut self.odometry_rng);
                self.offset[1] += n.sample(&mut self.odometry_rng);
            }
        }
    }

    /// Seen minus true pose (x, y, theta) [m, m, rad].
    pub(super) fn offset(&self) -> [f32; 3] {
        self.offset
    }

    /// Distance travelled since the reset [m] (counted while the seen pose can drift).
    pub(super) fn travelled(&self) -> f32 {
        self.travelled
    }

    /// Drops beams of `scan`: NaN, or +inf for the `dropout_inf` share.
    pub(super) fn drop_beams(&mut self, scan: &mut [f32]) {
        let c = self.cfg;
        if c.dropout == 0.0 {
            return;
        }
        for r in scan.iter_mut() {
            if self.lidar_rng.random_bool(f64::from(c.dropout)) {
                *r = if c.dropout_inf > 0.0 && self.lidar_rng.random_bool(f64::from(c.dropout_inf))
                {
                    f32::INFINITY
                } else {
                    f32::NAN
                };
            }
        }
    }
}
