//! The crowd step for the models beside the social force (`crowd.model` "ttc" or "orca"):
//! each person's desired velocity toward its next path point, the model's response to the
//! other people and to the robot (an agent like them: its disc and velocity), and the walls
//! through the social force's wall repulsion (`crowd.u0`, `crowd.r`; A* paths already keep
//! people clear of them). The result is set as the person's rapier velocity, as the social
//! force's is, so contacts and physics are unchanged.

use rapier2d::prelude::*;

use super::World;
use crate::crowd_models::orca::{orca_velocity, OrcaAgent};
use crate::crowd_models::ttc::{clamp_force, ttc_force};
use crate::crowd_models::CrowdModel;
use crate::social_force::{integrate_velocity, wall_repulsion};

impl World {
    /// One substep of the `crowd.model` named model (anything but the social force).
    pub(super) fn apply_crowd_model(&mut self, dt: f32) {
        let robot = OrcaAgent {
            pos: self.physics.position(self.physics.robot),
            vel: self.physics.velocity(self.physics.robot),
            radius: self.cfg.robot.radius,
            responsibility: 0.0,
        };
        let people: Vec<OrcaAgent> = self
            .peds
            .iter()
            .map(|p| OrcaAgent {
                pos: self.physics.position(p.body),
                vel: self.physics.velocity(p.body),
                radius: p.radius,
                responsibility: 1.0,
            })
            .collect();
        let f = self.cfg.crowd.forces;
        let mut near: Vec<(f32, usize)> = Vec::new();
        let social = self.social.active();
        let headway = self.cfg.crowd.headway.time > 0.0;
        let positions: Vec<[f32; 2]> = if social || headway {
            people.iter().map(|p| p.pos).collect()
        } else {
            Vec::new()
        };
        let velocities: Vec<[f32; 2]> = if headway {
            people.iter().map(|p| p.vel).collect()
        } else {
            Vec::new()
        };
        for i in 0..self.peds.len() {
            let a = people[i];
            let v0 = self.peds[i].desired_speed;
            // Standing in a conversation or a queue, or walking (groups.rs).
            let held = self.held_desired(i, a.pos, v0);
            let walking = held.is_none();
            let (e, desired) = match held {
                Some(held) => held,
                None => {
                    let e = self.desired_direction(i, a.pos);
                    (e, [e[0] * v0, e[1] * v0])
                }
            };
            // A reaction to the robot (world/reactions.rs) sets the desired velocity and how
            // much the robot counts.
            let react = self.react(i, a.pos, e, desired);
            let (e, desired) = (react.direction, react.desired);
            let (e, desired) = if social {
                self.steer_around(i, a.pos, e, desired)
            } else {
                (e, desired)
            };
            // The headway rule (world/headway.rs; off by default).
            let (desired, headway_cap) = if headway && walking {
                self.headway_limit(i, &positions, &velocities, desired)
            } else {
                (desired, None)
            };
            let vmax = f.vmax_factor * v0 * react.speed_cap;
            // Standing at a spot: no push of the walls (as for the social force, crowd.rs).
            let mut wall = if walking {
                wall_repulsion(&f, &self.map.grid, a.pos)
            } else {
                [0.0; 2]
            };
            if social {
                // The group forces and the o-space, with the walls (outside the ttc cap,
                // a velocity term for ORCA).
                let fs = self.social_force(i, &positions, a.pos, a.vel, e);
                wall = [wall[0] + fs[0], wall[1] + fs[1]];
            }
            let v = match self.cfg.crowd.model {
                CrowdModel::Ttc => {
                    let c = self.cfg.crowd.ttc;
                    let range2 = c.range * c.range;
                    let mut force = [0.0f32; 2];
                    let others = people
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i && !(social && self.social_pair_exempt(i, *j)));
                    let robot_gain = react.robot_gain;
                    let with_robot = (robot_gain > 0.0).then_some(&robot);
                    for b in others.map(|(_, b)| b).chain(with_robot) {
                        let p = [a.pos[0] - b.pos[0], a.pos[1] - b.pos[1]];
                        if p[0] * p[0] + p[1] * p[1] > range2 {
                            continue;
                        }
                        let rel = [a.vel[0] - b.vel[0], a.vel[1] - b.vel[1]];
                        let mut fr = ttc_force(&c, p, rel, a.radius + b.radius + c.margin);
                        if b.responsibility == 0.0 {
                            // The robot (the only agent without responsibility).
                            fr = [fr[0] * robot_gain, fr[1] * robot_gain];
                        }
                        let side = c.side_bias * fr[0].hypot(fr[1]);
                        // Right of the walking direction e: (e_y, -e_x).
                        force[0] += fr[0] + side * e[1];
                        force[1] += fr[1] - side * e[0];
                    }
                    let force = clamp_force(force, c.max_force);
                    let total = [force[0] + wall[0], force[1] + wall[1]];
                    integrate_velocity(&f, a.vel, desired, total, dt, vmax)
                }
                CrowdModel::Orca | CrowdModel::SocialForce => {
                    let c = self.cfg.crowd.orca;
                    let range2 = c.range * c.range;
                    near.clear();
                    for (j, b) in people.iter().enumerate() {
                        let d2 = (a.pos[0] - b.pos[0]).powi(2) + (a.pos[1] - b.pos[1]).powi(2);
                        if j != i && d2 <= range2 && !(social && self.social_pair_exempt(i, j)) {
                            near.push((d2, j));
                        }
                    }
                    if near.len() > c.max_neighbours {
                        near.select_nth_unstable_by(c.max_neighbours, |x, y| {
                            x.0.total_cmp(&y.0).then(x.1.cmp(&y.1))
                        });
                        near.truncate(c.max_neighbours);
                    }
                    let mut agents: Vec<OrcaAgent> = near.iter().map(|&(_, j)| people[j]).collect();
                    let dr2 = (a.pos[0] - robot.pos[0]).powi(2) + (a.pos[1] - robot.pos[1]).powi(2);
                    if dr2 <= range2 && react.robot_gain > 0.0 {
                        agents.push(robot);
                    }
                    // Walls as a velocity: the speed the wall repulsion would relax to.
                    let mut preferred =
                        [desired[0] + f.tau * wall[0], desired[1] + f.tau * wall[1]];
                    if !agents.is_empty() {
                        // Lean right of the walking direction e: (e_y, -e_x).
                        preferred[0] += c.side_bias * v0 * e[1];
                        preferred[1] -= c.side_bias * v0 * e[0];
                    }
                    for g in &mut agents {
                        g.radius += c.margin;
                    }
                    let me = OrcaAgent {
                        radius: a.radius + c.margin,
                        ..a
                    };
                    orca_velocity(&c, &me, &agents, preferred, vmax, dt)
                }
            };
            let v = super::headway::forward_capped(v, headway_cap);
            let body = self.peds[i].body;
            self.physics.bodies[body].set_linvel(Vector::new(v[0], v[1]), true);
        }
    }
}
