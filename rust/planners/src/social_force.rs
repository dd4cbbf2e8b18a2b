//! The social-force robot: the robot as one more pedestrian of Helbing & Molnar's (1995)
//! social force model, the baseline of CrowdNav and Robot-SF, with the forces of the engine's
//! crowd ([`crate::forces`], one implementation for both).
//!
//! Each decision integrates one control period of the model for the robot: relaxation toward
//! the desired velocity (`speed` toward the carrot on the path, [`path_carrot`]) over `tau`,
//! the elliptical repulsion of each person it is told about ([`LocalPlanner::set_people`]: in
//! the simulator their ground truth, privileged information) weighted by the field of view,
//! and the exponential repulsion of its nearest static obstacle: the nearest of the costmap's
//! lidar hits (lethal cells) that is no known person, as the crowd's people feel the nearest
//! wall. The new velocity vector, from the measured one, is turned into `(v, w)` within the
//! robot's limits ([`Unicycle::command`]). Stateless: the people last given are its only
//! memory.

use crate::costmap::{CostmapView, LETHAL};
use crate::error::{check_positive, check_range, PlannerError};
use crate::forces::{agent_repulsion, integrate_velocity, obstacle_repulsion, view_weight, Agent};
use crate::holonomic::{check_plan_inputs, keep_finite_people, legal_here, path_carrot, Unicycle};
use crate::local::{LocalCommand, LocalPlanner, PersonState, PlannerKind};

/// The social-force robot's settings (`social_force.*` in the task settings); the force
/// parameters' defaults are the crowd's (`crowd.*`, Helbing & Molnar 1995 and pedsim).
#[derive(Debug, Clone, PartialEq)]
pub struct SocialForcePlannerConfig {
    /// Largest linear velocity and the model's speed cap \[m/s\] (follows `robot.v_max`).
    pub v_max: f32,
    /// Largest |angular velocity| \[rad/s\] (follows `robot.w_max`).
    pub w_max: f32,
    /// Linear acceleration limit \[m/s²\] (follows `robot.acc_v`).
    pub acc_v: f32,
    /// Angular acceleration limit \[rad/s²\] (follows `robot.acc_w`).
    pub acc_w: f32,
    /// Control period \[s\]: the model's time step.
    pub control_period: f32,
    /// Desired speed toward the carrot \[m/s\] (follows `robot.v_max`).
    pub speed: f32,
    /// Relaxation time toward the desired velocity \[s\].
    pub tau: f32,
    /// Person repulsion strength V0 \[m²/s²\].
    pub v0: f32,
    /// Person repulsion range sigma \[m\].
    pub sigma: f32,
    /// Time of the elliptical potential's step length `v_b * step_time` \[s\].
    pub step_time: f32,
    /// Obstacle repulsion strength U0 \[m²/s²\].
    pub u0: f32,
    /// Obstacle repulsion range R \[m\].
    pub r: f32,
    /// Half field of view \[deg\]; people outside it count `out_of_view_weight`.
    pub fov_deg: f32,
    /// Weight of the people outside the field of view.
    pub out_of_view_weight: f32,
    /// People and obstacles farther than this (centre to centre) are ignored \[m\].
    pub cutoff: f32,
    /// The carrot is the first path point this far ahead \[m\].
    pub lookahead: f32,
    /// Turn rate per radian between the heading and the model's velocity \[1/s\].
    pub turn_gain: f32,
}

impl Default for SocialForcePlannerConfig {
    /// The engine's robot (1.5 m/s, 1.5 rad/s) with the crowd's force parameters.
    fn default() -> Self {
        Self {
            v_max: 1.5,
            w_max: 1.5,
            acc_v: 2.5,
            acc_w: 3.2,
            control_period: 0.1,
            speed: 1.5,
            tau: 0.5,
            v0: 2.1,
            sigma: 0.3,
            step_time: 2.0,
            u0: 10.0,
            r: 0.2,
            fov_deg: 100.0,
            out_of_view_weight: 0.5,
            cutoff: 4.0,
            lookahead: 1.0,
            turn_gain: 2.0,
        }
    }
}

impl SocialForcePlannerConfig {
    /// Checks every field; the error names the field and its valid range.
    pub fn validate(&self) -> Result<(), PlannerError> {
        check_range("v_max", self.v_max, 1e-3, 20.0, "in [0.001, 20] [m/s]")?;
        check_range("w_max", self.w_max, 1e-3, 20.0, "in [0.001, 20] [rad/s]")?;
        check_positive("acc_v", self.acc_v, "finite and > 0 [m/s^2]")?;
        check_positive("acc_w", self.acc_w, "finite and > 0 [rad/s^2]")?;
        check_range(
            "control_period",
            self.control_period,
            1e-3,
            10.0,
            "in [0.001, 10] [s]",
        )?;
        check_range("speed", self.speed, 0.0, 20.0, "in [0, 20] [m/s]")?;
        check_range("tau", self.tau, 1e-3, 100.0, "in [0.001, 100] [s]")?;
        check_range("v0", self.v0, 0.0, 1e3, "in [0, 1000] [m^2/s^2]")?;
        check_range("sigma", self.sigma, 1e-3, 10.0, "in [0.001, 10] [m]")?;
        check_range("step_time", self.step_time, 0.0, 10.0, "in [0, 10] [s]")?;
        check_range("u0", self.u0, 0.0, 1e3, "in [0, 1000] [m^2/s^2]")?;
        check_range("r", self.r, 1e-3, 10.0, "in [0.001, 10] [m]")?;
        check_range("fov_deg", self.fov_deg, 0.0, 180.0, "in [0, 180] [deg]")?;
        check_range(
            "out_of_view_weight",
            self.out_of_view_weight,
            0.0,
            1.0,
            "in [0, 1]",
        )?;
        check_range("cutoff", self.cutoff, 0.0, 100.0, "in [0, 100] [m]")?;
        check_range("lookahead", self.lookahead, 0.0, 50.0, "in [0, 50] [m]")?;
        check_range(
            "turn_gain",
            self.turn_gain,
            0.01,
            100.0,
            "in [0.01, 100] [1/s]",
        )
    }

    fn unicycle(&self) -> Unicycle {
        Unicycle {
            v_max: self.v_max,
            w_max: self.w_max,
            acc_v: self.acc_v,
            acc_w: self.acc_w,
            control_period: self.control_period,
            turn_gain: self.turn_gain,
        }
    }
}

/// The robot as a social-force pedestrian (see the module docs).
pub struct SocialForcePlanner {
    cfg: SocialForcePlannerConfig,
    people: Vec<PersonState>,
}

impl SocialForcePlanner {
    /// A planner with validated settings.
    pub fn new(cfg: SocialForcePlannerConfig) -> Result<Self, PlannerError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            people: Vec::new(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &SocialForcePlannerConfig {
        &self.cfg
    }

    /// The model's velocity after one control period \[m/s\] (robot frame).
    fn model_velocity(
        &self,
        costmap: &CostmapView,
        carrot: [f32; 2],
        velocity: [f32; 2],
    ) -> [f32; 2] {
        let c = &self.cfg;
        let me = Agent {
            pos: [0.0, 0.0],
            vel: [velocity[0], 0.0],
        };
        let distance = carrot[0].hypot(carrot[1]);
        let e = if distance > 1e-6 {
            [carrot[0] / distance, carrot[1] / distance]
        } else {
            [1.0, 0.0]
        };
        let desired = if distance > 1e-6 {
            [e[0] * c.speed, e[1] * c.speed]
        } else {
            [0.0, 0.0]
        };
        let mut force =
            obstacle_repulsion(c.u0, c.r, c.cutoff, me.pos, self.nearest_obstacle(costmap));
        let cutoff2 = c.cutoff * c.cutoff;
        for p in &self.people {
            if p.position[0] * p.position[0] + p.position[1] * p.position[1] > cutoff2 {
                continue;
            }
            let other = Agent {
                pos: p.position,
                vel: p.velocity,
            };
            let fr = agent_repulsion(c.v0, c.sigma, c.step_time, &me, &other);
            let wgt = view_weight(c.fov_deg, c.out_of_view_weight, e, me.pos, other.pos);
            force[0] += wgt * fr[0];
            force[1] += wgt * fr[1];
        }
        integrate_velocity(c.tau, me.vel, desired, force, c.control_period, c.v_max)
    }

    /// The nearest static obstacle (distance \[m\] and point): the nearest lethal cell's centre
    /// that no known person covers.
    fn nearest_obstacle(&self, costmap: &CostmapView) -> Option<(f32, [f32; 2])> {
        let res = costmap.resolution;
        let mut best: Option<(f32, [f32; 2])> = None;
        for (i, &cost) in costmap.data.iter().enumerate() {
            if cost != LETHAL {
                continue;
            }
            let q = costmap.cell_center(i / costmap.size, i % costmap.size);
            let d = q[0].hypot(q[1]);
            if best.is_some_and(|(b, _)| b <= d) {
                continue;
            }
            // A hit on a person lies within half a cell's diagonal of their body.
            if self.people.iter().any(|p| p.covers(q, res)) {
                continue;
            }
            best = Some((d, q));
        }
        best
    }
}

/// The social-force robot as the control step's expert.
impl LocalPlanner for SocialForcePlanner {
    fn name(&self) -> &'static str {
        PlannerKind::SocialForce.name()
    }

    fn plan(
        &mut self,
        costmap: &CostmapView,
        path: &[[f32; 2]],
        goal: [f32; 2],
        velocity: [f32; 2],
    ) -> Result<LocalCommand, PlannerError> {
        check_plan_inputs(costmap, path, goal, velocity)?;
        let carrot = path_carrot(path, goal, self.cfg.lookahead);
        let u = self.model_velocity(costmap, carrot, velocity);
        let [v, w] = self.cfg.unicycle().command(u, velocity);
        Ok(LocalCommand {
            v,
            w,
            legal: legal_here(costmap),
        })
    }

    fn uses_people(&self) -> bool {
        true
    }

    fn set_people(&mut self, people: &[PersonState]) {
        keep_finite_people(&mut self.people, people);
    }
}
