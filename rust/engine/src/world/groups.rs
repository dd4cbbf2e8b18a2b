//! People together: walking groups (Moussaïd et al. 2010) and standing conversations
//! (Kendon's F-formation), beside the queues of `queues.rs`. All of it is off by default
//! (`crowd.groups.*`, `crowd.conversations.*`, `crowd.queues.*` at 0, no gathering set with
//! [`World::set_gatherings`]): the crowd step then takes none of these paths and draws nothing
//! more from the world's random stream, so today's crowd is reproduced bit for bit.
//!
//! The state lives beside the pedestrians ([`Social`], one role per person) and reaches the
//! crowd step through four hooks: [`World::social_steers`] (the person's goal is not its own),
//! [`World::held_desired`] (standing at a spot), [`World::social_force`] (the group forces and
//! the o-space) and [`World::social_pair_exempt`] (members of one group do not push each other
//! with the social force), plus [`World::update_social`] once per control step and
//! [`World::place_social`] at the reset.

use rand::Rng;
use rapier2d::prelude::*;

use super::queues::{Queue, QueueEvent, QueueSpec};
use super::World;
use crate::error::{check_range, config_error, Result};

/// Walking groups, conversations and queues: the settings (`crowd.groups.*`,
/// `crowd.conversations.*`, `crowd.queues.*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupConfig {
    /// Share of the crowd's people who walk in groups [0, 1].
    pub fraction: f32,
    /// Largest walking group (sizes are drawn uniformly from 2 to this).
    pub size_max: usize,
    /// Moussaïd's beta1: the gaze force, per radian of head turn, times the walking
    /// velocity [1/s].
    pub gaze: f32,
    /// Moussaïd's beta2: the pull toward the group's centre of mass [m/s^2].
    pub coherence: f32,
    /// Moussaïd's beta3: the push between members closer than 2 radii + personal space [m/s^2].
    pub repulsion: f32,
    /// Clearance members keep between their discs [m].
    pub personal_space: f32,
    /// Rate at which a member leaves its group for a goal of its own [1/s].
    pub leave_rate: f32,
    /// Rate at which a lone walker joins a walking group within `join_range` [1/s].
    pub join_rate: f32,
    /// How near (to its centre of mass) a group must be for a lone walker to join it [m].
    pub join_range: f32,
    /// Standing conversations drawn at each reset (from the crowd's people).
    pub conversations: usize,
    /// Largest conversation (sizes are drawn uniformly from 2 to this).
    pub conversation_size_max: usize,
    /// Mean time a conversation stands before it disperses (drawn in [0.5, 1.5] of it) [s].
    pub conversation_duration: f32,
    /// Distance between neighbours on the conversation's circle [m].
    pub conversation_spacing: f32,
    /// Strength of the o-space's push on people who are not members [m/s^2].
    pub ospace_repulsion: f32,
    /// Range of that push beyond the members' circle [m].
    pub ospace_range: f32,
    /// Queues drawn at each reset, at the map's places.
    pub queues: usize,
    /// People in a queue: at the reset, and what walkers joining keep it at.
    pub queue_length: usize,
    /// Mean service time of the person at the head (drawn in [0.5, 1.5] of it) [s].
    pub service_time: f32,
    /// Distance between people in a queue [m].
    pub queue_spacing: f32,
    /// Rate at which a lone walker is sent to a queue shorter than `queue_length` [1/s].
    pub queue_join_rate: f32,
}

impl Default for GroupConfig {
    fn default() -> Self {
        Self {
            fraction: 0.0,
            size_max: 3,
            gaze: 4.0,
            coherence: 3.0,
            repulsion: 1.0,
            personal_space: 0.25,
            leave_rate: 0.0,
            join_rate: 0.0,
            join_range: 3.0,
            conversations: 0,
            conversation_size_max: 4,
            conversation_duration: 60.0,
            conversation_spacing: 0.8,
            ospace_repulsion: 5.0,
            ospace_range: 0.5,
            queues: 0,
            queue_length: 4,
            service_time: 20.0,
            queue_spacing: 0.8,
            queue_join_rate: 0.05,
        }
    }
}

impl GroupConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        check_range("crowd.groups.fraction", self.fraction, 0.0, 1.0)?;
        let count = |name: &str, v: usize, lo: usize, hi: usize| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(config_error(name, format!("got {v}, expected {lo}..={hi}")))
            }
        };
        count("crowd.groups.size_max", self.size_max, 2, 4)?;
        check_range("crowd.groups.gaze", self.gaze, 0.0, 100.0)?;
        check_range("crowd.groups.coherence", self.coherence, 0.0, 100.0)?;
        check_range("crowd.groups.repulsion", self.repulsion, 0.0, 100.0)?;
        check_range("crowd.groups.personal_space", self.personal_space, 0.0, 2.0)?;
        check_range("crowd.groups.leave_rate", self.leave_rate, 0.0, 10.0)?;
        check_range("crowd.groups.join_rate", self.join_rate, 0.0, 10.0)?;
        check_range("crowd.groups.join_range", self.join_range, 0.0, 100.0)?;
        count("crowd.conversations.count", self.conversations, 0, 100)?;
        count(
            "crowd.conversations.size_max",
            self.conversation_size_max,
            2,
            5,
        )?;
        check_range(
            "crowd.conversations.duration",
            self.conversation_duration,
            0.0,
            1e5,
        )?;
        check_range(
            "crowd.conversations.spacing",
            self.conversation_spacing,
            0.5,
            2.0,
        )?;
        check_range(
            "crowd.conversations.repulsion",
            self.ospace_repulsion,
            0.0,
            1e3,
        )?;
        check_range("crowd.conversations.range", self.ospace_range, 0.01, 10.0)?;
        count("crowd.queues.count", self.queues, 0, 100)?;
        count("crowd.queues.length", self.queue_length, 1, 50)?;
        check_range("crowd.queues.service_time", self.service_time, 0.0, 1e5)?;
        check_range("crowd.queues.spacing", self.queue_spacing, 0.3, 3.0)?;
        check_range("crowd.queues.join_rate", self.queue_join_rate, 0.0, 10.0)
    }
}

/// A standing conversation placed at every reset ([`World::set_gatherings`]): `size` new
/// people on a circle around `centre`, facing it, for `duration` seconds (0: for good).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConversationSpec {
    /// Centre of the o-space (x, y) [m].
    pub centre: [f32; 2],
    /// Number of people, 2 to 5.
    pub size: usize,
    /// Seconds before they disperse into the crowd (0: they never do) [s].
    pub duration: f32,
    /// The members' circle [m] (None: neighbours `crowd.conversations.spacing` apart); at
    /// most a range that keeps neighbours 0.5 to 2 m apart ([`conversation_radius_range`]).
    pub radius: Option<f32>,
}

/// The members' circle radii [m] a conversation of `size` may have: neighbours 0.5 to 2 m
/// apart (the range of `crowd.conversations.spacing`).
pub fn conversation_radius_range(size: usize) -> (f32, f32) {
    (ring_radius(size, 0.5), ring_radius(size, 2.0))
}

impl ConversationSpec {
    /// Checks the numbers; `index` names it in the error (`conversations[index].field`).
    pub fn validate(&self, index: usize) -> Result<()> {
        let field = |f: &str| format!("conversations[{index}].{f}");
        if !self.centre.iter().all(|v| v.is_finite()) {
            return Err(config_error(
                &field("centre"),
                format!("got {:?}, expected finite (x, y) [m]", self.centre),
            ));
        }
        if !(2..=5).contains(&self.size) {
            return Err(config_error(
                &field("size"),
                format!("got {}, expected 2..=5", self.size),
            ));
        }
        if !(self.duration.is_finite() && self.duration >= 0.0) {
            return Err(config_error(
                &field("duration"),
                format!("got {}, expected a finite number >= 0 [s]", self.duration),
            ));
        }
        if let Some(r) = self.radius {
            let (lo, hi) = conversation_radius_range(self.size);
            if !(r.is_finite() && (lo - 1e-4..=hi + 1e-4).contains(&r)) {
                return Err(config_error(
                    &field("radius"),
                    format!(
                        "got {r}, expected {lo:.2} to {hi:.2} m for {} people (neighbours 0.5 \
                         to 2 m apart)",
                        self.size
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A walking group: members share the leader's path and speed.
#[derive(Debug, Clone)]
pub(super) struct WalkingGroup {
    /// Pedestrian indices, the leader (who plans) first.
    pub(super) members: Vec<usize>,
}

/// A standing conversation (F-formation).
#[derive(Debug, Clone)]
pub(super) struct Conversation {
    pub(super) centre: [f32; 2],
    /// The members' circle [m].
    pub(super) radius: f32,
    pub(super) members: Vec<usize>,
    /// Each member's spot on the circle.
    pub(super) spots: Vec<[f32; 2]>,
    /// When it disperses [s] (infinite: never).
    pub(super) until: f32,
}

/// What a person is doing with others.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Role {
    Alone,
    /// In walking group `g`: the leader plans, the others follow its path.
    Leads(usize),
    Follows(usize),
    /// Member `k` of conversation `c`.
    Talks(usize, usize),
    /// In queue `q` (its place in line: `Queue::members`).
    Queues(usize),
    /// Walking to the tail of queue `q`.
    GoesToQueue(usize),
}

/// Every group, conversation and queue of the episode; empty when none is configured.
#[derive(Debug, Clone, Default)]
pub(super) struct Social {
    pub(super) walking: Vec<WalkingGroup>,
    pub(super) conversations: Vec<Conversation>,
    pub(super) queues: Vec<Queue>,
    /// One per pedestrian while anything is active, else empty.
    pub(super) roles: Vec<Role>,
    /// Facing of each pedestrian [rad] (while anything is active).
    pub(super) headings: Vec<f32>,
    pub(super) events: Vec<QueueEvent>,
}

impl Social {
    pub(super) fn active(&self) -> bool {
        !self.roles.is_empty()
    }

    pub(super) fn role(&self, i: usize) -> Role {
        self.roles.get(i).copied().unwrap_or(Role::Alone)
    }
}

/// How fast a standing person walks back to its spot: the spot offset over this [s] (with
/// the relaxation time `crowd.tau` of 0.5 s, 1 s damps the approach without overshoot).
const HOLD_TIME: f32 = 1.0;
/// The same for a conversation's members, who do not walk up a line: stiffer [s].
const STAND_TIME: f32 = 0.3;
/// A conversation ahead within this distance makes walkers steer past it [m].
const OSPACE_LOOKAHEAD: f32 = 3.0;
/// Walkers pass a conversation's members with this much room between the discs [m].
const OSPACE_CLEARANCE: f32 = 0.2;
/// Moussaïd's vision half-angle: the centre of mass beyond it makes a member turn its head.
const VISION_HALF_ANGLE: f32 = std::f32::consts::FRAC_PI_2;
/// People turn at most this fast [rad/s].
const TURN_RATE: f32 = 3.0;

impl World {
    /// Conversations and queues placed at every reset (until replaced; empty: none), with
    /// people of their own appended after the crowd; the random ones of `crowd.conversations.*`
    /// and `crowd.queues.*` come from the crowd beside them.
    ///
    /// Checked against the map: every spot a member may stand on (a conversation's whole
    /// circle, whatever its turn) inside the map, its whole body clear of walls (standing
    /// people feel no wall force: crowd.rs, which would otherwise shove them off). What
    /// was left to the world is filled in: a conversation's radius, a queue's spacing and its
    /// direction (the freest line from the head, as for the random queues); [`World::gatherings`]
    /// gives them back so.
    pub fn set_gatherings(
        &mut self,
        mut conversations: Vec<ConversationSpec>,
        mut queues: Vec<QueueSpec>,
    ) -> Result<()> {
        let g = self.cfg.crowd.groups;
        let body = self.cfg.crowd.radius;
        for (k, c) in conversations.iter_mut().enumerate() {
            c.validate(k)?;
            let radius = *c
                .radius
                .get_or_insert_with(|| ring_radius(c.size, g.conversation_spacing));
            self.check_clear(
                &format!("conversations[{k}].centre"),
                c.centre,
                radius + body,
                &format!("the circle of {} people ({radius:.2} m)", c.size),
            )?;
        }
        for (k, q) in queues.iter_mut().enumerate() {
            q.validate(k)?;
            let spacing = *q.spacing.get_or_insert(g.queue_spacing);
            let field = format!("queues[{k}].head");
            self.check_clear(&field, q.head, body, "the person at the head")?;
            if q.direction.is_none() {
                q.direction =
                    Some(self.freest_line(q.head, q.length, spacing).ok_or_else(|| {
                        config_error(
                            &format!("queues[{k}].direction"),
                            format!(
                                "no line of {} people {spacing} m apart fits from {:?} in any of \
                             16 directions; give one",
                                q.length, q.head
                            ),
                        )
                    })?);
            }
            let queue = Queue::from_spec(q, spacing);
            for j in 1..q.length {
                self.check_clear(
                    &format!("queues[{k}]"),
                    queue.spot(j),
                    body,
                    &format!("place {j} in line"),
                )?;
            }
        }
        self.gatherings = (conversations, queues);
        Ok(())
    }

    /// The gatherings placed at every reset, as [`World::set_gatherings`] completed them.
    pub fn gatherings(&self) -> (&[ConversationSpec], &[QueueSpec]) {
        (&self.gatherings.0, &self.gatherings.1)
    }

    /// `p` lies inside the map with `clearance` [m] to the nearest obstacle; else an error
    /// naming `field` and `what` stands there.
    fn check_clear(&self, field: &str, p: [f32; 2], clearance: f32, what: &str) -> Result<()> {
        if self.map.grid.cell_of(p[0], p[1]).is_none() {
            return Err(config_error(
                field,
                format!("{what} at ({}, {}) is outside the map", p[0], p[1]),
            ));
        }
        let d = self.map.grid.obstacle_distance(p);
        if d < clearance {
            let inside = if d <= 0.0 { "inside" } else { "too near" };
            return Err(config_error(
                field,
                format!(
                    "{what} at ({}, {}) is {inside} an obstacle ({d:.2} m from it, needs {clearance:.2} m)",
                    p[0], p[1]
                ),
            ));
        }
        Ok(())
    }

    /// Walking groups: each one's pedestrian indices, the leader first.
    pub fn walking_groups(&self) -> Vec<Vec<usize>> {
        self.social
            .walking
            .iter()
            .map(|g| g.members.clone())
            .collect()
    }

    /// Conversations still standing: centre (x, y) [m] and member indices.
    pub fn conversations(&self) -> Vec<([f32; 2], Vec<usize>)> {
        self.social
            .conversations
            .iter()
            .filter(|c| c.until > self.time)
            .map(|c| (c.centre, c.members.clone()))
            .collect()
    }

    /// Which way each pedestrian faces [rad]: its walking direction, or the centre of its
    /// conversation while it stands in one, or the head of its queue.
    pub fn pedestrian_headings(&self) -> Vec<f32> {
        if self.social.active() {
            return self.social.headings.clone();
        }
        self.peds
            .iter()
            .map(|p| {
                let v = self.physics.velocity(p.body);
                v[1].atan2(v[0])
            })
            .collect()
    }

    /// Sends pedestrian `i` (and its walking group, when it leads one) to `goal` along a
    /// planned path (tests, hand-made scenes); a scripted person becomes an unscripted one.
    pub fn send_pedestrian(&mut self, i: usize, goal: [f32; 2]) -> Result<()> {
        let n = self.peds.len();
        if i >= n {
            return Err(config_error(
                "pedestrian",
                format!("index {i} out of range 0..{n}"),
            ));
        }
        let pos = self.physics.position(self.peds[i].body);
        let path = self
            .planner
            .plan(&self.map.crowd_costs, pos, goal, 0.6)?
            .points;
        let ped = &mut self.peds[i];
        ped.script = None;
        ped.path = path;
        ped.path_index = 0;
        ped.stuck_steps = 0;
        ped.best_distance = f32::INFINITY;
        self.sync_group_paths();
        Ok(())
    }

    /// Whether someone else decides where pedestrian `i` goes (its group's leader, its
    /// conversation, its queue): the crowd does not re-plan it.
    pub(super) fn social_steers(&self, i: usize) -> bool {
        !matches!(self.social.role(i), Role::Alone | Role::Leads(_))
    }

    /// Pedestrians `i` and `j` walk or stand together (no social-force push between them).
    #[inline]
    pub(super) fn social_pair_exempt(&self, i: usize, j: usize) -> bool {
        match (self.social.role(i), self.social.role(j)) {
            (Role::Leads(a) | Role::Follows(a), Role::Leads(b) | Role::Follows(b)) => a == b,
            (Role::Talks(a, _), Role::Talks(b, _)) => a == b,
            _ => false,
        }
    }

    /// For a person standing at a spot (a conversation, a queue): its facing direction and
    /// the velocity back to the spot (offset / 0.5 s, at most its desired speed `v0`).
    pub(super) fn held_desired(
        &self,
        i: usize,
        pos: [f32; 2],
        v0: f32,
    ) -> Option<([f32; 2], [f32; 2])> {
        let (spot, facing, hold) = match self.social.role(i) {
            Role::Talks(c, k) => {
                let c = &self.social.conversations[c];
                (c.spots[k], c.centre, STAND_TIME)
            }
            Role::Queues(q) => {
                let q = &self.social.queues[q];
                let k = q.members.iter().position(|&m| m == i)?;
                (q.spot(k), q.head, HOLD_TIME)
            }
            _ => return None,
        };
        let f = [facing[0] - pos[0], facing[1] - pos[1]];
        let fn_ = f[0].hypot(f[1]).max(1e-6);
        let e = [f[0] / fn_, f[1] / fn_];
        let d = [spot[0] - pos[0], spot[1] - pos[1]];
        let dist = d[0].hypot(d[1]);
        let speed = (dist / hold).min(v0);
        if dist < 1e-3 {
            return Some((e, [0.0, 0.0]));
        }
        Some((e, [d[0] / dist * speed, d[1] / dist * speed]))
    }

    /// The group forces on pedestrian `i` at `pos` with velocity `vel` walking along `e`
    /// (Moussaïd 2010's gaze, coherence and repulsion among a walking group's members) plus
    /// the push of every conversation's o-space it is not part of [m/s^2].
    pub(super) fn social_force(
        &self,
        i: usize,
        positions: &[[f32; 2]],
        pos: [f32; 2],
        vel: [f32; 2],
        e: [f32; 2],
    ) -> [f32; 2] {
        let g = self.cfg.crowd.groups;
        let mut force = [0.0f32; 2];
        let role = self.social.role(i);
        if let Role::Leads(w) | Role::Follows(w) = role {
            let members = &self.social.walking[w].members;
            let n = members.len() as f32;
            let mut com = [0.0f32; 2];
            for &m in members {
                com[0] += positions[m][0];
                com[1] += positions[m][1];
            }
            com = [com[0] / n, com[1] / n];
            // Gaze: the head turns to keep the others' centre of mass in view; the further
            // beyond the vision field, the more the person slows (-beta1 alpha v).
            let others = [
                (com[0] * n - pos[0]) / (n - 1.0),
                (com[1] * n - pos[1]) / (n - 1.0),
            ];
            let to = [others[0] - pos[0], others[1] - pos[1]];
            let dn = to[0].hypot(to[1]);
            if dn > 1e-6 {
                let cos = ((e[0] * to[0] + e[1] * to[1]) / dn).clamp(-1.0, 1.0);
                let turn = cos.acos() - VISION_HALF_ANGLE;
                if turn > 0.0 {
                    force[0] -= g.gaze * turn * vel[0];
                    force[1] -= g.gaze * turn * vel[1];
                }
            }
            // Coherence: back toward the centre of mass beyond (N - 1) / 2 m of it.
            let c = [com[0] - pos[0], com[1] - pos[1]];
            let cn = c[0].hypot(c[1]);
            if cn > (n - 1.0) * 0.5 {
                force[0] += g.coherence * c[0] / cn;
                force[1] += g.coherence * c[1] / cn;
            }
            // Repulsion: members closer than two radii plus personal space push apart.
            let reach = 2.0 * self.cfg.crowd.radius + g.personal_space;
            for &m in members {
                if m == i {
                    continue;
                }
                let d = [pos[0] - positions[m][0], pos[1] - positions[m][1]];
                let dd = d[0].hypot(d[1]);
                if dd < reach && dd > 1e-6 {
                    force[0] += g.repulsion * d[0] / dd;
                    force[1] += g.repulsion * d[1] / dd;
                }
            }
        }
        // The o-space is taken: people walk around it, not through.
        for (c, conv) in self.social.conversations.iter().enumerate() {
            if matches!(role, Role::Talks(k, _) if k == c) || conv.until <= self.time {
                continue;
            }
            let d = [pos[0] - conv.centre[0], pos[1] - conv.centre[1]];
            let dd = d[0].hypot(d[1]).max(1e-6);
            let edge = conv.radius + self.cfg.crowd.radius;
            let gap = dd - edge;
            if gap > 4.0 * g.ospace_range {
                continue;
            }
            let mag = g.ospace_repulsion * (-gap.max(0.0) / g.ospace_range).exp();
            let radial = [d[0] / dd, d[1] / dd];
            force[0] += mag * radial[0];
            force[1] += mag * radial[1];
        }
        force
    }

    /// A walker whose way (`e`) runs into a conversation within the look-ahead turns to the
    /// nearer tangent of the members' circle widened by a body and a clearance, keeping its
    /// speed: it walks around the group instead of braking at it (none for the members).
    pub(super) fn steer_around(
        &self,
        i: usize,
        pos: [f32; 2],
        e: [f32; 2],
        desired: [f32; 2],
    ) -> ([f32; 2], [f32; 2]) {
        let role = self.social.role(i);
        if matches!(role, Role::Talks(..) | Role::Queues(_)) {
            return (e, desired);
        }
        let (mut e, speed, mut turned) = (e, desired[0].hypot(desired[1]), false);
        for (c, conv) in self.social.conversations.iter().enumerate() {
            if matches!(role, Role::Talks(k, _) if k == c) || conv.until <= self.time {
                continue;
            }
            let to = [conv.centre[0] - pos[0], conv.centre[1] - pos[1]];
            let d = to[0].hypot(to[1]).max(1e-6);
            let r = conv.radius + 2.0 * self.cfg.crowd.radius + OSPACE_CLEARANCE;
            let ahead = to[0] * e[0] + to[1] * e[1];
            let across = e[0] * to[1] - e[1] * to[0];
            if ahead <= 0.0 || d > r + OSPACE_LOOKAHEAD || across.abs() >= r {
                continue;
            }
            // Pass with the centre on the side it already lies (right when dead ahead).
            let sign = if across < -1e-3 { 1.0 } else { -1.0 };
            let base = to[1].atan2(to[0]);
            let half = if d > r {
                (r / d).asin()
            } else {
                std::f32::consts::FRAC_PI_2
            };
            let a = base + sign * half;
            e = [a.cos(), a.sin()];
            turned = true;
        }
        if !turned {
            return (e, desired);
        }
        (e, [e[0] * speed, e[1] * speed])
    }

    /// At the reset, after the crowd: the gatherings of [`World::set_gatherings`] (their own
    /// people), then the random conversations, queues and walking groups of the settings, from
    /// the crowd's people. Draws from the random stream only when one of them is configured.
    pub(super) fn place_social(&mut self, crowd_start: usize) -> Result<()> {
        self.social = super::groups::Social::default();
        let g = self.cfg.crowd.groups;
        let specs = self.gatherings.clone();
        let any = !specs.0.is_empty()
            || !specs.1.is_empty()
            || g.conversations > 0
            || g.queues > 0
            || g.fraction > 0.0;
        if !any {
            return Ok(());
        }
        self.social.roles = vec![Role::Alone; self.peds.len()];
        let crowd_end = self.peds.len();
        let spacing = g.conversation_spacing;
        for spec in &specs.0 {
            let until = if spec.duration > 0.0 {
                spec.duration
            } else {
                f32::INFINITY
            };
            let members: Vec<usize> = (0..spec.size)
                .map(|_| self.spawn_person(spec.centre))
                .collect();
            let turn = self.rng.random::<f32>() * std::f32::consts::TAU;
            let radius = spec
                .radius
                .unwrap_or_else(|| ring_radius(spec.size, spacing));
            self.start_conversation(spec.centre, members, turn, until, radius);
        }
        for spec in &specs.1 {
            let members: Vec<usize> = (0..spec.length)
                .map(|_| self.spawn_person(spec.head))
                .collect();
            self.start_queue(spec, members);
        }
        // Crowd people standing where a gathering was put move elsewhere.
        if crowd_end < self.peds.len() {
            let placed: Vec<[f32; 2]> = (crowd_end..self.peds.len())
                .map(|m| self.physics.position(self.peds[m].body))
                .collect();
            for i in crowd_start..crowd_end {
                let p = self.physics.position(self.peds[i].body);
                if placed
                    .iter()
                    .all(|q| (q[0] - p[0]).hypot(q[1] - p[1]) >= 0.8)
                {
                    continue;
                }
                let mut taken: Vec<[f32; 2]> = self
                    .peds
                    .iter()
                    .map(|q| self.physics.position(q.body))
                    .collect();
                taken.push(self.physics.position(self.physics.robot));
                let spot = self.sample_free_point(self.cfg.crowd.radius + 0.15, &taken)?;
                self.teleport(i, spot);
                self.pick_new_goal(i);
            }
        }
        let mut free: std::collections::VecDeque<usize> = (crowd_start..crowd_end).collect();
        for _ in 0..g.conversations {
            let size = self.rng.random_range(2..=g.conversation_size_max);
            if free.len() < size {
                break;
            }
            let radius = ring_radius(size, spacing);
            let taken: Vec<[f32; 2]> = vec![self.physics.position(self.physics.robot)];
            let Ok(centre) = self.sample_free_point(radius + self.cfg.crowd.radius + 0.2, &taken)
            else {
                break;
            };
            let members: Vec<usize> = free.drain(..size).collect();
            let turn = self.rng.random::<f32>() * std::f32::consts::TAU;
            let until = self.rng.random_range(0.5..=1.5) * g.conversation_duration;
            self.start_conversation(centre, members, turn, until, radius);
        }
        let places = self.map.places.clone();
        for _ in 0..g.queues {
            if places.is_empty() || free.len() < g.queue_length {
                break;
            }
            let head = places[self.rng.random_range(0..places.len())];
            let Some(direction) = self.freest_line(head, g.queue_length, g.queue_spacing) else {
                continue;
            };
            let spec = QueueSpec {
                head,
                direction: Some(direction),
                length: g.queue_length,
                service_time: g.service_time,
                spacing: Some(g.queue_spacing),
            };
            let members: Vec<usize> = free.drain(..g.queue_length).collect();
            self.start_queue(&spec, members);
        }
        let mut wanted = (g.fraction * free.len() as f32).round() as usize;
        while wanted >= 2 {
            let size = self.rng.random_range(2..=g.size_max).min(wanted);
            let Some(leader) = free.pop_front() else {
                break;
            };
            let mut members = vec![leader];
            for _ in 1..size {
                let Some(m) = free.pop_front() else { break };
                if self.place_beside(leader, members.len(), m) {
                    members.push(m);
                } else {
                    free.push_back(m);
                }
            }
            wanted = wanted.saturating_sub(size);
            if members.len() >= 2 {
                self.add_walking_group(members);
            }
        }
        self.social.headings = self.pedestrian_headings_by_velocity();
        self.update_headings(0.0);
        Ok(())
    }

    fn pedestrian_headings_by_velocity(&self) -> Vec<f32> {
        self.peds
            .iter()
            .map(|p| {
                let v = self.physics.velocity(p.body);
                v[1].atan2(v[0])
            })
            .collect()
    }

    /// A new unscripted person at `pos` (placed properly by its gathering), walking at the
    /// crowd's mean speed: an adult, with a reaction to the robot drawn from the crowd's mix.
    fn spawn_person(&mut self, pos: [f32; 2]) -> usize {
        let crowd = self.cfg.crowd;
        let kind = super::PersonKind::Adult;
        let person = crowd.kind.body(kind, &crowd);
        let body = self.physics.add_body(pos, person.radius, person.mass);
        let reaction = super::reactions::ReactionState::new(self.draw_reaction());
        self.peds.push(super::crowd::Pedestrian {
            body,
            desired_speed: crowd.speed_mean,
            path: vec![pos],
            path_index: 0,
            stuck_steps: 0,
            best_distance: f32::INFINITY,
            script: None,
            radius: person.radius,
            kind,
            reaction,
        });
        self.social.roles.push(Role::Alone);
        self.peds.len() - 1
    }

    pub(super) fn teleport(&mut self, i: usize, pos: [f32; 2]) {
        let b = &mut self.physics.bodies[self.peds[i].body];
        b.set_translation(Vector::new(pos[0], pos[1]), true);
        b.set_linvel(Vector::new(0.0, 0.0), true);
        let ped = &mut self.peds[i];
        ped.path = vec![pos];
        ped.path_index = 0;
    }

    fn start_conversation(
        &mut self,
        centre: [f32; 2],
        members: Vec<usize>,
        turn: f32,
        until: f32,
        radius: f32,
    ) {
        let n = members.len();
        let c = self.social.conversations.len();
        let spots: Vec<[f32; 2]> = (0..n)
            .map(|k| {
                let a = turn + std::f32::consts::TAU * k as f32 / n as f32;
                [centre[0] + radius * a.cos(), centre[1] + radius * a.sin()]
            })
            .collect();
        for (k, &m) in members.iter().enumerate() {
            self.teleport(m, spots[k]);
            self.social.roles[m] = Role::Talks(c, k);
        }
        self.social.conversations.push(Conversation {
            centre,
            radius,
            members,
            spots,
            until,
        });
    }

    /// Puts `m` beside `leader` as its `k`-th companion (alternating sides across the leader's
    /// way, then behind), where there is room; false when there is none.
    fn place_beside(&mut self, leader: usize, k: usize, m: usize) -> bool {
        let lp = self.physics.position(self.peds[leader].body);
        let path = &self.peds[leader].path;
        let next = path.get(1).or(path.first()).copied().unwrap_or(lp);
        let d = [next[0] - lp[0], next[1] - lp[1]];
        let dn = d[0].hypot(d[1]);
        let e = if dn > 1e-3 {
            [d[0] / dn, d[1] / dn]
        } else {
            [1.0, 0.0]
        };
        let gap = 2.0 * self.cfg.crowd.radius + self.cfg.crowd.groups.personal_space;
        let side = if k % 2 == 1 { 1.0 } else { -1.0 };
        let across = gap * k.div_ceil(2) as f32 * side;
        let candidates = [
            [lp[0] - e[1] * across, lp[1] + e[0] * across],
            [lp[0] + e[1] * across, lp[1] - e[0] * across],
            [lp[0] - e[0] * gap * k as f32, lp[1] - e[1] * gap * k as f32],
        ];
        let clearance = self.cfg.crowd.radius + 0.1;
        for p in candidates {
            let clear =
                self.map.grid.obstacle_distance(p) >= clearance && self.crowd_cell_passable(p);
            let apart = self.peds.iter().enumerate().all(|(j, q)| {
                if j == m {
                    return true;
                }
                let q = self.physics.position(q.body);
                (q[0] - p[0]).hypot(q[1] - p[1]) >= gap * 0.9
            });
            if clear && apart {
                self.teleport(m, p);
                return true;
            }
        }
        false
    }

    fn add_walking_group(&mut self, members: Vec<usize>) {
        let w = self.social.walking.len();
        let leader = members[0];
        let speed = self.peds[leader].desired_speed;
        for (k, &m) in members.iter().enumerate() {
            self.social.roles[m] = if k == 0 {
                Role::Leads(w)
            } else {
                Role::Follows(w)
            };
            self.peds[m].desired_speed = speed;
        }
        self.social.walking.push(WalkingGroup { members });
        self.sync_group_paths();
    }

    /// Followers take their leader's path whenever it changed (a new goal).
    pub(super) fn sync_group_paths(&mut self) {
        for w in 0..self.social.walking.len() {
            let members = self.social.walking[w].members.clone();
            let Some((&leader, followers)) = members.split_first() else {
                continue;
            };
            for &m in followers {
                let same = {
                    let (a, b) = (&self.peds[leader].path, &self.peds[m].path);
                    a.len() == b.len() && a.first() == b.first() && a.last() == b.last()
                };
                if !same {
                    let path = self.peds[leader].path.clone();
                    let ped = &mut self.peds[m];
                    ped.path = path;
                    ped.path_index = 0;
                    ped.stuck_steps = 0;
                    ped.best_distance = f32::INFINITY;
                }
            }
        }
    }

    /// Once per control step, after the crowd's goals: leaving and joining walking groups,
    /// conversations that disperse, queues (service, joining), and who faces where.
    pub(super) fn update_social(&mut self) {
        if !self.social.active() {
            return;
        }
        let dt = self.cfg.timing.control_period;
        let g = self.cfg.crowd.groups;
        if g.leave_rate > 0.0 {
            self.leave_groups(g.leave_rate * dt);
        }
        if g.join_rate > 0.0 {
            self.join_groups(g.join_rate * dt, g.join_range, g.size_max);
        }
        self.sync_group_paths();
        for c in 0..self.social.conversations.len() {
            let conv = &self.social.conversations[c];
            if conv.until <= self.time && !conv.members.is_empty() {
                let members = std::mem::take(&mut self.social.conversations[c].members);
                for m in members {
                    self.social.roles[m] = Role::Alone;
                    self.pick_new_goal(m);
                }
            }
        }
        self.update_queues();
        self.update_headings(dt);
    }

    fn leave_groups(&mut self, p: f32) {
        for w in 0..self.social.walking.len() {
            let mut k = 0;
            while k < self.social.walking[w].members.len() {
                if self.social.walking[w].members.len() < 2 || self.rng.random::<f32>() >= p {
                    k += 1;
                    continue;
                }
                let m = self.social.walking[w].members.remove(k);
                self.social.roles[m] = Role::Alone;
                self.pick_new_goal(m);
            }
            let members = &self.social.walking[w].members;
            if members.len() == 1 {
                let last = members[0];
                self.social.walking[w].members.clear();
                self.social.roles[last] = Role::Alone;
            } else if let Some(&leader) = members.first() {
                self.social.roles[leader] = Role::Leads(w);
            }
        }
    }

    fn join_groups(&mut self, p: f32, range: f32, size_max: usize) {
        for i in 0..self.peds.len() {
            if self.social.roles[i] != Role::Alone || self.peds[i].script.is_some() {
                continue;
            }
            if self.rng.random::<f32>() >= p {
                continue;
            }
            let pos = self.physics.position(self.peds[i].body);
            let mut best: Option<(f32, usize)> = None;
            for (w, group) in self.social.walking.iter().enumerate() {
                if group.members.is_empty() || group.members.len() >= size_max {
                    continue;
                }
                let n = group.members.len() as f32;
                let (mut cx, mut cy) = (0.0, 0.0);
                for &m in &group.members {
                    let q = self.physics.position(self.peds[m].body);
                    cx += q[0] / n;
                    cy += q[1] / n;
                }
                let d = (cx - pos[0]).hypot(cy - pos[1]);
                if d <= range && best.is_none_or(|b| d < b.0) {
                    best = Some((d, w));
                }
            }
            if let Some((_, w)) = best {
                let leader = self.social.walking[w].members[0];
                self.peds[i].desired_speed = self.peds[leader].desired_speed;
                self.social.walking[w].members.push(i);
                self.social.roles[i] = Role::Follows(w);
            }
        }
    }

    fn update_headings(&mut self, dt: f32) {
        for i in 0..self.peds.len() {
            let pos = self.physics.position(self.peds[i].body);
            let vel = self.physics.velocity(self.peds[i].body);
            let facing = match self.social.roles[i] {
                Role::Talks(c, _) if vel[0].hypot(vel[1]) < 0.3 => {
                    Some(self.social.conversations[c].centre)
                }
                Role::Queues(q) if vel[0].hypot(vel[1]) < 0.3 => Some(self.social.queues[q].head),
                _ => None,
            };
            let target = match facing {
                Some(f) => (f[1] - pos[1]).atan2(f[0] - pos[0]),
                None if vel[0].hypot(vel[1]) > 0.1 => vel[1].atan2(vel[0]),
                None => continue,
            };
            let h = &mut self.social.headings[i];
            if dt <= 0.0 {
                *h = target;
                continue;
            }
            let step = super::wrap_angle(target - *h).clamp(-TURN_RATE * dt, TURN_RATE * dt);
            *h = super::wrap_angle(*h + step);
        }
    }
}

/// Radius of a circle of `n` people `spacing` apart (two face each other across it).
fn ring_radius(n: usize, spacing: f32) -> f32 {
    if n <= 2 {
        return spacing * 0.5;
    }
    spacing / (2.0 * (std::f32::consts::PI / n as f32).sin())
}
