//! The pedestrians: where they walk (goals between the map's places, cost-to-go fields) and
//! the social forces that move them.

use rand::Rng;
use rapier2d::prelude::*;

use super::script::{ScriptEvent, ScriptState};
use super::World;
use crate::error::{EngineError, Result};
use crate::social_force::{
    agent_repulsion, integrate_velocity, view_weight, wall_repulsion, Agent,
};

/// One pedestrian's state beyond what rapier holds.
#[derive(Debug, Clone)]
pub(super) struct Pedestrian {
    pub(super) body: RigidBodyHandle,
    pub(super) desired_speed: f32,
    pub(super) path: Vec<[f32; 2]>,
    pub(super) path_index: usize,
    /// Steps since the last real progress toward the current path point.
    pub(super) stuck_steps: u32,
    pub(super) best_distance: f32,
    /// A scenario's script (None: an unscripted pedestrian of the crowd).
    pub(super) script: Option<ScriptState>,
    /// Body radius [m] (its kind's; world/kinds.rs).
    pub(super) radius: f32,
    pub(super) kind: super::kinds::PersonKind,
    /// How it reacts to the robot (world/reactions.rs).
    pub(super) reaction: super::reactions::ReactionState,
}

impl Pedestrian {
    /// The group it walks with (0: none).
    pub(super) fn group(&self) -> u32 {
        self.script.as_ref().map_or(0, |s| s.script.group)
    }
}

impl World {
    /// A random free point with `clearance` from walls and at least 1 m from every `taken` point.
    pub(super) fn sample_free_point(
        &mut self,
        clearance: f32,
        taken: &[[f32; 2]],
    ) -> Result<[f32; 2]> {
        let g = &self.map.grid;
        let (w, h) = (
            g.width as f32 * g.resolution,
            g.height as f32 * g.resolution,
        );
        for _ in 0..10_000 {
            let p = [
                g.origin[0] + self.rng.random::<f32>() * w,
                g.origin[1] + self.rng.random::<f32>() * h,
            ];
            if g.obstacle_distance(p) < clearance {
                continue;
            }
            // Only points pedestrians can plan from (not sealed-off pockets).
            if !self.crowd_cell_passable(p) {
                continue;
            }
            if taken
                .iter()
                .all(|q| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) >= 1.0)
            {
                return Ok(p);
            }
        }
        Err(EngineError::Map(format!(
            "could not find free space with {clearance} m clearance for a pedestrian or robot; the map is too crowded or has no free cells"
        )))
    }

    pub(super) fn crowd_cell_passable(&self, p: [f32; 2]) -> bool {
        let cg = &self.map.crowd_costs;
        let c = ((p[0] - cg.origin[0]) / cg.resolution).floor();
        let r = ((p[1] - cg.origin[1]) / cg.resolution).floor();
        c >= 0.0
            && r >= 0.0
            && (c as usize) < cg.width
            && (r as usize) < cg.height
            && cg.penalty[r as usize * cg.width + c as usize].is_finite()
    }

    /// Chooses a new destination for pedestrian `i` and plans to it (coarse A*).
    pub(super) fn pick_new_goal(&mut self, i: usize) {
        let pos = self.physics.position(self.peds[i].body);
        for _ in 0..8 {
            let goal = if self.map.places.len() >= 2 {
                let k = self.rng.random_range(0..self.map.places.len());
                self.map.places[k]
            } else {
                match self.sample_free_point(0.4, &[]) {
                    Ok(p) => p,
                    Err(_) => break,
                }
            };
            if (goal[0] - pos[0]).powi(2) + (goal[1] - pos[1]).powi(2) < 4.0 {
                continue;
            }
            // Shortest path: down the place's shared cost-to-go field, else A*.
            let path = match self
                .map
                .places
                .iter()
                .position(|p| *p == goal)
                .and_then(|k| self.map.crowd_fields[k].as_ref())
            {
                Some(field) => crate::astar::descend(&self.map.crowd_costs, field, pos, goal),
                None => self
                    .planner
                    .plan(&self.map.crowd_costs, pos, goal, 0.6)
                    .ok()
                    .map(|p| p.points),
            };
            if let Some(points) = path {
                let ped = &mut self.peds[i];
                ped.path = points;
                ped.path_index = 0;
                ped.stuck_steps = 0;
                ped.best_distance = f32::INFINITY;
                return;
            }
        }
        // Nowhere to go: stand still until the next attempt.
        let ped = &mut self.peds[i];
        ped.path = vec![pos];
        ped.path_index = 0;
    }

    /// Desired direction of pedestrian `i` (unit vector, or zero when it has arrived).
    pub(super) fn desired_direction(&mut self, i: usize, pos: [f32; 2]) -> [f32; 2] {
        let ped = &mut self.peds[i];
        // Advance along the path past points already close.
        while ped.path_index + 1 < ped.path.len() {
            let p = ped.path[ped.path_index];
            if (p[0] - pos[0]).powi(2) + (p[1] - pos[1]).powi(2) < 0.5 * 0.5 {
                ped.path_index += 1;
                ped.best_distance = f32::INFINITY;
            } else {
                break;
            }
        }
        let target = ped.path[ped.path_index.min(ped.path.len() - 1)];
        let d = [target[0] - pos[0], target[1] - pos[1]];
        let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if n < 1e-3 {
            return [0.0, 0.0];
        }
        [d[0] / n, d[1] / n]
    }

    /// The crowd's share of a control step without physics: goal updates and the social
    /// forces for every substep (what the crowd benchmarks time).
    pub fn crowd_only_step(&mut self) {
        self.update_crowd_goals();
        let dt = self.cfg.timing.control_period / self.cfg.timing.substeps as f32;
        for _ in 0..self.cfg.timing.substeps {
            self.apply_social_forces(dt);
        }
    }

    /// Re-plans for pedestrians that arrived or are stuck.
    pub(super) fn update_crowd_goals(&mut self) {
        let tol = self.cfg.crowd.goal_tolerance;
        let time = self.time;
        for i in 0..self.peds.len() {
            let pos = self.physics.position(self.peds[i].body);
            // Its group's leader, its conversation or its queue decides (groups.rs).
            if self.social_steers(i) {
                continue;
            }
            let ped = &mut self.peds[i];
            // A script is never re-planned: it advances, and a `Wander` one ends in the crowd.
            if let Some(script) = ped.script.as_mut() {
                if script.update(pos, time) == ScriptEvent::Release {
                    ped.script = None;
                    self.pick_new_goal(i);
                }
                continue;
            }
            let last = *ped.path.last().unwrap_or(&pos);
            let arrived = (last[0] - pos[0]).powi(2) + (last[1] - pos[1]).powi(2) < tol * tol;
            let target = ped.path[ped.path_index.min(ped.path.len().saturating_sub(1))];
            let d = ((target[0] - pos[0]).powi(2) + (target[1] - pos[1]).powi(2)).sqrt();
            if d + 0.05 < ped.best_distance {
                ped.best_distance = d;
                ped.stuck_steps = 0;
            } else {
                ped.stuck_steps += 1;
            }
            // Stuck for 8 s (e.g. blocked by the robot in a doorway): choose elsewhere.
            if arrived || ped.stuck_steps > 80 {
                self.pick_new_goal(i);
            }
        }
        self.update_social();
    }

    /// Sets every pedestrian's velocity from the social force model for one substep.
    pub(super) fn apply_social_forces(&mut self, dt: f32) {
        // The other pedestrian models (crowd.model): world/models.rs.
        if self.cfg.crowd.model != crate::crowd_models::CrowdModel::SocialForce {
            return self.apply_crowd_model(dt);
        }
        let f = self.cfg.crowd.forces;
        let robot_agent = Agent {
            pos: self.physics.position(self.physics.robot),
            vel: self.physics.velocity(self.physics.robot),
        };
        let agents: Vec<Agent> = self
            .peds
            .iter()
            .map(|p| Agent {
                pos: self.physics.position(p.body),
                vel: self.physics.velocity(p.body),
            })
            .collect();
        let cutoff2 = f.cutoff * f.cutoff;
        let f_standing = crate::social_force::SocialForceConfig {
            step_time: 0.0,
            ..f
        };
        let time = self.time;
        let headway = self.cfg.crowd.headway.time > 0.0;
        let positions: Vec<[f32; 2]> = if self.social.active() || headway {
            agents.iter().map(|a| a.pos).collect()
        } else {
            Vec::new()
        };
        let velocities: Vec<[f32; 2]> = if headway {
            agents.iter().map(|a| a.vel).collect()
        } else {
            Vec::new()
        };
        for i in 0..self.peds.len() {
            let a = agents[i];
            let v0 = self.peds[i].desired_speed;
            let held = self.held_desired(i, a.pos, v0);
            let (e, desired) = match &self.peds[i].script {
                _ if held.is_some() => held.expect("checked"),
                Some(script) => {
                    let (e, scale) = script.desired(a.pos, time);
                    (e, [e[0] * v0 * scale, e[1] * v0 * scale])
                }
                None => {
                    let e = self.desired_direction(i, a.pos);
                    (e, [e[0] * v0, e[1] * v0])
                }
            };
            let react = self.react(i, a.pos, e, desired);
            let (e, desired) = (react.direction, react.desired);
            let group = self.peds[i].group();
            let social = self.social.active();
            let (e, desired) = if social && held.is_none() {
                self.steer_around(i, a.pos, e, desired)
            } else {
                (e, desired)
            };
            let (desired, headway_cap) = if headway && held.is_none() {
                self.headway_limit(i, &positions, &velocities, desired)
            } else {
                (desired, None)
            };
            // A person standing at a spot (checked clear of walls when it was set) stays there:
            // the walls' push, meant to keep walkers off them, would shove a member who
            // stands by a wall into the o-space.
            let mut force = match held {
                Some(_) => [0.0; 2],
                None => wall_repulsion(&f, &self.map.grid, a.pos),
            };
            let near = |b: &Agent| {
                (a.pos[0] - b.pos[0]).powi(2) + (a.pos[1] - b.pos[1]).powi(2) <= cutoff2
            };
            for (j, b) in agents.iter().enumerate() {
                if j == i
                    || !near(b)
                    || (group != 0 && self.peds[j].group() == group)
                    || (social && self.social_pair_exempt(i, j))
                {
                    continue;
                }
                // Standing at a spot (groups.rs): the push of where others are, not of where
                // they walk to (the potential's step length, for walkers, left out).
                let fr = match held {
                    Some(_) => agent_repulsion(&f_standing, &a, b),
                    None => agent_repulsion(&f, &a, b),
                };
                let wgt = view_weight(&f, e, a.pos, b.pos);
                force[0] += wgt * fr[0];
                force[1] += wgt * fr[1];
            }
            if near(&robot_agent) && react.robot_gain > 0.0 {
                let robot_k = self.cfg.crowd.robot_repulsion * react.robot_gain;
                let fr = agent_repulsion(&f, &a, &robot_agent);
                let wgt = robot_k * view_weight(&f, e, a.pos, robot_agent.pos);
                force[0] += wgt * fr[0];
                force[1] += wgt * fr[1];
                let to_robot = [robot_agent.pos[0] - a.pos[0], robot_agent.pos[1] - a.pos[1]];
                let ahead = to_robot[0] * e[0] + to_robot[1] * e[1];
                let evasion = self.cfg.crowd.robot_evasion;
                if evasion > 0.0 && ahead > 0.0 {
                    // Across the walking direction, away from the robot's side (right if dead
                    // ahead).
                    let robot_on_right = e[0] * to_robot[1] - e[1] * to_robot[0] < -1e-3;
                    let side = if robot_on_right {
                        [-e[1], e[0]]
                    } else {
                        [e[1], -e[0]]
                    };
                    let mag = evasion * robot_k * fr[0].hypot(fr[1]);
                    force[0] += mag * side[0];
                    force[1] += mag * side[1];
                }
            }
            if social {
                let fs = self.social_force(i, &positions, a.pos, a.vel, e);
                force[0] += fs[0];
                force[1] += fs[1];
            }
            let vmax = f.vmax_factor * v0 * react.speed_cap;
            let v = integrate_velocity(&f, a.vel, desired, force, dt, vmax);
            let v = super::headway::forward_capped(v, headway_cap);
            let body = self.peds[i].body;
            self.physics.bodies[body].set_linvel(Vector::new(v[0], v[1]), true);
        }
    }
}
