//! ORCA for the robot (van den Berg, Guy, Lin & Manocha 2011, "Reciprocal n-body collision
//! avoidance"), through the `dodgy_2d` crate (a port of RVO2) as the crowd's ORCA model uses it.
//!
//! The robot is one ORCA agent heading for the carrot on its path ([`path_carrot`]): the
//! people it is told about ([`LocalPlanner::set_people`]: in the simulator their ground truth,
//! privileged information) are its neighbours with their positions, velocities and radii; the
//! static obstacles are the costmap's lidar hits (its lethal cells) that are no known person,
//! as dodgy's polygon obstacles: one rectangle per run of lethal cells along a costmap row.
//! Obstacles rather than the hits as small standing agents, because RVO2 keeps obstacle
//! constraints hard and relaxes only the agents' when the velocity program is infeasible: a
//! crowded corridor gives up distance to people before it gives up the walls. The velocity
//! ORCA picks is turned into `(v, w)` within the robot's limits ([`Unicycle::command`]); the
//! footprint grows by `margin` in ORCA, room for a differential drive that follows the
//! holonomic velocity only after turning.

use std::borrow::Cow;

use dodgy_2d::{Agent, AvoidanceOptions, Obstacle, Vec2};

use crate::costmap::{CostmapView, LETHAL};
use crate::error::{check_positive, check_range, PlannerError};
use crate::holonomic::{check_plan_inputs, keep_finite_people, legal_here, path_carrot, Unicycle};
use crate::local::{LocalCommand, LocalPlanner, PersonState, PlannerKind};

/// ORCA's settings (`orca.*` in the task settings).
#[derive(Debug, Clone, PartialEq)]
pub struct OrcaPlannerConfig {
    /// Largest linear velocity and ORCA's speed limit \[m/s\] (follows `robot.v_max`).
    pub v_max: f32,
    /// Largest |angular velocity| \[rad/s\] (follows `robot.w_max`).
    pub w_max: f32,
    /// Linear acceleration limit \[m/s²\] (follows `robot.acc_v`).
    pub acc_v: f32,
    /// Angular acceleration limit \[rad/s²\] (follows `robot.acc_w`).
    pub acc_w: f32,
    /// Control period \[s\]: ORCA's time step, over which an overlap is resolved.
    pub control_period: f32,
    /// The robot's footprint radius \[m\] (follows `robot.radius`).
    pub radius: f32,
    /// Added to the footprint in ORCA, for people and obstacles alike \[m\].
    pub margin: f32,
    /// People closer in time than this constrain the velocity \[s\] (RVO2's timeHorizon).
    pub time_horizon: f32,
    /// Obstacles closer in time than this constrain the velocity \[s\] (timeHorizonObst).
    pub obstacle_time_horizon: f32,
    /// People farther than this are ignored \[m\] (RVO2's neighborDist).
    pub range: f32,
    /// At most this many nearest people (RVO2's maxNeighbors).
    pub max_neighbours: usize,
    /// The robot's share of avoiding a person, in (0, 1]: 0.5 is ORCA's reciprocity, 1 the
    /// robot avoiding people that do not avoid it.
    pub responsibility: f32,
    /// The carrot is the first path point this far ahead \[m\].
    pub lookahead: f32,
    /// Turn rate per radian between the heading and ORCA's velocity \[1/s\].
    pub turn_gain: f32,
}

impl Default for OrcaPlannerConfig {
    /// The engine's robot (1.5 m/s, 1.5 rad/s, 0.25 m) and the defaults of docs/planners.md.
    fn default() -> Self {
        Self {
            v_max: 1.5,
            w_max: 1.5,
            acc_v: 2.5,
            acc_w: 3.2,
            control_period: 0.1,
            radius: 0.25,
            margin: 0.1,
            time_horizon: 2.0,
            obstacle_time_horizon: 1.0,
            range: 5.0,
            max_neighbours: 10,
            responsibility: 1.0,
            lookahead: 1.0,
            turn_gain: 2.0,
        }
    }
}

impl OrcaPlannerConfig {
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
        check_range("radius", self.radius, 0.01, 5.0, "in [0.01, 5] [m]")?;
        check_range("margin", self.margin, 0.0, 2.0, "in [0, 2] [m]")?;
        check_range(
            "time_horizon",
            self.time_horizon,
            0.01,
            100.0,
            "in [0.01, 100] [s]",
        )?;
        check_range(
            "obstacle_time_horizon",
            self.obstacle_time_horizon,
            0.01,
            100.0,
            "in [0.01, 100] [s]",
        )?;
        check_range("range", self.range, 0.0, 100.0, "in [0, 100] [m]")?;
        if !(1..=1000).contains(&self.max_neighbours) {
            return Err(PlannerError::InvalidConfig {
                field: "max_neighbours",
                value: self.max_neighbours as f64,
                expected: "an integer in [1, 1000]",
            });
        }
        check_range(
            "responsibility",
            self.responsibility,
            1e-3,
            1.0,
            "in [0.001, 1]",
        )?;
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

/// The robot as an ORCA agent (see the module docs). Stateless between decisions apart from
/// the people last given; dodgy allocates its constraint lines on every call.
pub struct OrcaPlanner {
    cfg: OrcaPlannerConfig,
    people: Vec<PersonState>,
    /// (footprint gap, index) of the people in range, nearest first.
    nearest: Vec<(f32, usize)>,
    neighbours: Vec<Cow<'static, Agent>>,
    obstacles: Vec<Cow<'static, Obstacle>>,
}

impl OrcaPlanner {
    /// A planner with validated settings.
    pub fn new(cfg: OrcaPlannerConfig) -> Result<Self, PlannerError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            people: Vec::new(),
            nearest: Vec::new(),
            neighbours: Vec::new(),
            obstacles: Vec::new(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &OrcaPlannerConfig {
        &self.cfg
    }

    /// The velocity ORCA picks \[m/s\] (robot frame) for heading to `carrot` at `velocity`.
    fn avoiding_velocity(
        &mut self,
        costmap: &CostmapView,
        carrot: [f32; 2],
        velocity: [f32; 2],
    ) -> [f32; 2] {
        let c = self.cfg.clone();
        let me = Agent {
            position: Vec2::ZERO,
            velocity: Vec2::new(velocity[0], 0.0),
            radius: c.radius + c.margin,
            avoidance_responsibility: c.responsibility,
        };
        // The nearest people in range, nearest first (ties by the given order: deterministic).
        let near = &mut self.nearest;
        near.clear();
        near.extend(
            self.people
                .iter()
                .enumerate()
                .map(|(k, p)| (p.position[0].hypot(p.position[1]) - p.radius, k))
                .filter(|(d, _)| *d <= c.range),
        );
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        near.truncate(c.max_neighbours);
        self.neighbours.clear();
        for &(_, k) in near.iter() {
            let p = &self.people[k];
            self.neighbours.push(Cow::Owned(Agent {
                position: Vec2::new(p.position[0], p.position[1]),
                velocity: Vec2::new(p.velocity[0], p.velocity[1]),
                radius: p.radius,
                // dodgy splits the avoidance in the ratio of the two responsibilities
                avoidance_responsibility: (1.0 - c.responsibility).max(0.0),
            }));
        }
        self.collect_obstacles(costmap);
        let distance = carrot[0].hypot(carrot[1]);
        let preferred = if distance > 1e-6 {
            Vec2::new(carrot[0], carrot[1]) * (c.v_max / distance)
        } else {
            Vec2::ZERO
        };
        let options = AvoidanceOptions {
            obstacle_margin: c.radius + c.margin,
            time_horizon: c.time_horizon,
            obstacle_time_horizon: c.obstacle_time_horizon,
        };
        let v = me.compute_avoiding_velocity(
            &self.neighbours,
            &self.obstacles,
            preferred,
            c.v_max,
            c.control_period,
            &options,
        );
        if v.is_finite() {
            [v.x, v.y]
        } else {
            [0.0, 0.0]
        }
    }

    /// The static obstacles: runs of lethal cells along each costmap row, as rectangles, within
    /// the reach of the obstacle horizon, leaving out the cells of the known people.
    fn collect_obstacles(&mut self, costmap: &CostmapView) {
        let c = &self.cfg;
        let res = costmap.resolution;
        let reach = c.obstacle_time_horizon * c.v_max + c.radius + c.margin + res;
        let half = 0.5 * costmap.size as f32;
        // A hit on a person lies within half a cell's diagonal of their body.
        let person_margin = res;
        let people = &self.people;
        let is_static = |row: usize, col: usize| {
            if costmap.data[row * costmap.size + col] != LETHAL {
                return false;
            }
            let p = costmap.cell_center(row, col);
            p[0].hypot(p[1]) <= reach && !people.iter().any(|q| q.covers(p, person_margin))
        };
        self.obstacles.clear();
        for row in 0..costmap.size {
            let x_hi = (half - row as f32) * res;
            let x_lo = x_hi - res;
            if x_lo > reach || x_hi < -reach {
                continue;
            }
            let mut col = 0;
            while col < costmap.size {
                if !is_static(row, col) {
                    col += 1;
                    continue;
                }
                let first = col;
                while col < costmap.size && is_static(row, col) {
                    col += 1;
                }
                // Columns grow to the robot's right (smaller y).
                let y_hi = (half - first as f32) * res;
                let y_lo = (half - col as f32) * res;
                // Counter-clockwise: dodgy keeps agents out of a closed loop turning left.
                self.obstacles.push(Cow::Owned(Obstacle::Closed {
                    vertices: vec![
                        Vec2::new(x_lo, y_lo),
                        Vec2::new(x_hi, y_lo),
                        Vec2::new(x_hi, y_hi),
                        Vec2::new(x_lo, y_hi),
                    ],
                }));
            }
        }
    }
}

/// ORCA as the control step's expert.
impl LocalPlanner for OrcaPlanner {
    fn name(&self) -> &'static str {
        PlannerKind::Orca.name()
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
        let u = self.avoiding_velocity(costmap, carrot, velocity);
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
