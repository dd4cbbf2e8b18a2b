//! People waiting in line at a place (a desk, a counter): they join at the tail, keep their
//! spacing, move up when the person at the head has been served, and keep their order.
//! Hooked into the crowd step by `groups.rs` (the roles `Queues` and `GoesToQueue`).

use rand::Rng;

use super::groups::Role;
use super::World;
use crate::error::{config_error, Result};

/// A queue placed at every reset ([`World::set_gatherings`]): `length` new people in line
/// from `head` along `direction`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QueueSpec {
    /// Where the person being served stands (x, y) [m].
    pub head: [f32; 2],
    /// From the head toward the tail (any length; normalised); None: the freest of 16
    /// directions from the head, as for the random queues.
    pub direction: Option<[f32; 2]>,
    /// People in line at the start, and what walkers joining keep it at.
    pub length: usize,
    /// Mean service time at the head (each drawn in [0.5, 1.5] of it) [s].
    pub service_time: f32,
    /// Distance between people in line [m], 0.3 to 3 (None: `crowd.queues.spacing`).
    pub spacing: Option<f32>,
}

impl QueueSpec {
    /// Checks the numbers; `index` names it in the error (`queues[index].field`).
    pub fn validate(&self, index: usize) -> Result<()> {
        let field = |f: &str| format!("queues[{index}].{f}");
        if !self.head.iter().all(|v| v.is_finite()) {
            return Err(config_error(
                &field("head"),
                format!("got {:?}, expected finite (x, y) [m]", self.head),
            ));
        }
        if let Some(d) = self.direction {
            let n = d[0].hypot(d[1]);
            if !(n.is_finite() && n > 1e-6) {
                return Err(config_error(
                    &field("direction"),
                    format!("got {d:?}, expected a non-zero (dx, dy)"),
                ));
            }
        }
        if let Some(s) = self.spacing {
            if !(s.is_finite() && (0.3..=3.0).contains(&s)) {
                return Err(config_error(
                    &field("spacing"),
                    format!("got {s}, expected 0.3 to 3 m"),
                ));
            }
        }
        if !(1..=50).contains(&self.length) {
            return Err(config_error(
                &field("length"),
                format!("got {}, expected 1..=50", self.length),
            ));
        }
        if !(self.service_time.is_finite() && self.service_time >= 0.0) {
            return Err(config_error(
                &field("service_time"),
                format!(
                    "got {}, expected a finite number >= 0 [s]",
                    self.service_time
                ),
            ));
        }
        Ok(())
    }
}

/// One queue event: at `time` [s], pedestrian `person` joined queue `queue` at its tail, or
/// was served at its head and left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QueueEvent {
    /// Simulated time [s].
    pub time: f32,
    /// Which queue (the gatherings' first, then the random ones).
    pub queue: usize,
    /// Pedestrian index.
    pub person: usize,
    /// True: served and gone; false: joined.
    pub served: bool,
}

/// A queue in an episode.
#[derive(Debug, Clone)]
pub(super) struct Queue {
    pub(super) head: [f32; 2],
    /// Unit vector from the head toward the tail.
    pub(super) direction: [f32; 2],
    /// Pedestrian indices in line, the head first.
    pub(super) members: Vec<usize>,
    pub(super) length: usize,
    pub(super) service_time: f32,
    /// When the person at the head will have been served (None: not at the head yet) [s].
    pub(super) served_at: Option<f32>,
    /// Walkers on their way to the tail.
    pub(super) coming: usize,
    /// Distance between people in line [m].
    pub(super) spacing: f32,
}

/// The person at the head counts as arrived within this distance of its spot [m].
const AT_HEAD: f32 = 0.3;
/// A walker joins once this close to the tail's spot [m].
const AT_TAIL: f32 = 0.8;
/// A walker gives up on a queue it has not reached after this long [s].
const GIVE_UP: f32 = 60.0;

impl Queue {
    /// An empty queue of `spec` (its spacing, when not given, `spacing`; its direction is
    /// filled in by [`World::set_gatherings`] or the random draw).
    pub(super) fn from_spec(spec: &QueueSpec, spacing: f32) -> Self {
        let d = spec.direction.unwrap_or([1.0, 0.0]);
        let n = d[0].hypot(d[1]);
        Queue {
            head: spec.head,
            direction: [d[0] / n, d[1] / n],
            members: Vec::new(),
            length: spec.length,
            service_time: spec.service_time,
            served_at: None,
            coming: 0,
            spacing: spec.spacing.unwrap_or(spacing),
        }
    }

    /// Where place `k` in line stands (0: the head).
    pub(super) fn spot(&self, k: usize) -> [f32; 2] {
        let s = self.spacing * k as f32;
        [
            self.head[0] + self.direction[0] * s,
            self.head[1] + self.direction[1] * s,
        ]
    }
}

impl World {
    /// Every queue event since the reset, in order.
    pub fn queue_events(&self) -> &[QueueEvent] {
        &self.social.events
    }

    /// The queues: each one's pedestrian indices in line, the head first.
    pub fn queues(&self) -> Vec<Vec<usize>> {
        self.social
            .queues
            .iter()
            .map(|q| q.members.clone())
            .collect()
    }

    pub(super) fn start_queue(&mut self, spec: &QueueSpec, members: Vec<usize>) {
        let q = self.social.queues.len();
        let mut queue = Queue::from_spec(spec, self.cfg.crowd.groups.queue_spacing);
        for (k, &m) in members.iter().enumerate() {
            self.teleport(m, queue.spot(k));
            self.social.roles[m] = Role::Queues(q);
            self.social.events.push(QueueEvent {
                time: self.time,
                queue: q,
                person: m,
                served: false,
            });
        }
        queue.members = members;
        self.social.queues.push(queue);
    }

    /// The direction from `head` along which `length` people `spacing` apart stand farthest
    /// from walls (16 directions, the first best one), or None when no line fits.
    pub(super) fn freest_line(
        &self,
        head: [f32; 2],
        length: usize,
        spacing: f32,
    ) -> Option<[f32; 2]> {
        let need = self.cfg.crowd.radius + 0.1;
        let mut best: Option<(f32, [f32; 2])> = None;
        for k in 0..16 {
            let a = std::f32::consts::TAU * k as f32 / 16.0;
            let d = [a.cos(), a.sin()];
            let clearance = (0..length.max(2))
                .map(|j| {
                    let s = spacing * j as f32;
                    let p = [head[0] + d[0] * s, head[1] + d[1] * s];
                    if self.crowd_cell_passable(p) {
                        self.map.grid.obstacle_distance(p)
                    } else {
                        0.0
                    }
                })
                .fold(f32::INFINITY, f32::min);
            if clearance >= need && best.is_none_or(|b| clearance > b.0) {
                best = Some((clearance, d));
            }
        }
        best.map(|b| b.1)
    }

    /// Serves the head, moves walkers who reached the tail into line, and sends a lone walker
    /// toward a queue that is short (at `crowd.queues.join_rate`).
    pub(super) fn update_queues(&mut self) {
        let g = self.cfg.crowd.groups;
        let time = self.time;
        for q in 0..self.social.queues.len() {
            // The head: its service starts once it stands at the front, then it leaves.
            if let Some(&head) = self.social.queues[q].members.first() {
                let pos = self.physics.position(self.peds[head].body);
                let front = self.social.queues[q].head;
                let queue = &self.social.queues[q];
                match queue.served_at {
                    None if (pos[0] - front[0]).hypot(pos[1] - front[1]) < AT_HEAD => {
                        let t = queue.service_time * self.rng.random_range(0.5..=1.5);
                        self.social.queues[q].served_at = Some(time + t);
                    }
                    Some(t) if time >= t => {
                        let queue = &mut self.social.queues[q];
                        queue.members.remove(0);
                        queue.served_at = None;
                        self.social.roles[head] = Role::Alone;
                        self.social.events.push(QueueEvent {
                            time,
                            queue: q,
                            person: head,
                            served: true,
                        });
                        self.pick_new_goal(head);
                    }
                    _ => {}
                }
            }
        }
        // Walkers arriving at the tail join it, in the order they arrive.
        for i in 0..self.peds.len() {
            let Role::GoesToQueue(q) = self.social.roles[i] else {
                continue;
            };
            let pos = self.physics.position(self.peds[i].body);
            let queue = &self.social.queues[q];
            let tail = queue.spot(queue.members.len());
            let near = (tail[0] - pos[0]).hypot(tail[1] - pos[1]) < AT_TAIL;
            let late = self.peds[i].stuck_steps as f32 * self.cfg.timing.control_period > GIVE_UP;
            let ped = &mut self.peds[i];
            ped.stuck_steps += 1;
            if near {
                let queue = &mut self.social.queues[q];
                queue.members.push(i);
                queue.coming -= 1;
                self.social.roles[i] = Role::Queues(q);
                self.social.events.push(QueueEvent {
                    time,
                    queue: q,
                    person: i,
                    served: false,
                });
            } else if late {
                self.social.queues[q].coming -= 1;
                self.social.roles[i] = Role::Alone;
                self.pick_new_goal(i);
            } else if ped.path_index + 1 >= ped.path.len() {
                // At the end of its path but the tail moved back: walk on to the tail.
                ped.path = vec![tail];
                ped.path_index = 0;
            }
        }
        if g.queue_join_rate <= 0.0 {
            return;
        }
        let p = g.queue_join_rate * self.cfg.timing.control_period;
        for q in 0..self.social.queues.len() {
            let queue = &self.social.queues[q];
            if queue.members.len() + queue.coming >= queue.length || self.rng.random::<f32>() >= p {
                continue;
            }
            // The nearest lone walker of the crowd goes.
            let tail = queue.spot(queue.members.len() + queue.coming);
            let walker = (0..self.peds.len())
                .filter(|&i| self.social.roles[i] == Role::Alone && self.peds[i].script.is_none())
                .map(|i| {
                    let pos = self.physics.position(self.peds[i].body);
                    ((pos[0] - tail[0]).hypot(pos[1] - tail[1]), i)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let Some((_, i)) = walker else { continue };
            let pos = self.physics.position(self.peds[i].body);
            let Ok(path) = self.planner.plan(&self.map.crowd_costs, pos, tail, 0.6) else {
                continue;
            };
            let ped = &mut self.peds[i];
            ped.path = path.points;
            ped.path_index = 0;
            ped.stuck_steps = 0;
            ped.best_distance = f32::INFINITY;
            self.social.roles[i] = Role::GoesToQueue(q);
            self.social.queues[q].coming += 1;
        }
    }
}
