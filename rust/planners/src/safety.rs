//! The supervisor's two fallback actions with the memory that keeps them making progress: one
//! implementation for the simulator and the robot.
//!
//! Every control step [`SafetyController::update`] returns the *safe* action (pure pursuit
//! toward the path, [`pure_pursuit`]) and the *back-off* action ([`backoff`]); the supervisor
//! picks one of them or the policy's. Memory across steps:
//!
//! * a back-off turn in place keeps its first direction while the way stays blocked (the side
//!   of the nearest return flips as the robot turns; following it would rock the robot in
//!   place beside a door jamb instead of turning it away);
//! * **escalation**: when the robot has moved less than `stuck_distance` over the last
//!   `stuck_steps` steps, the safe action follows a *detour* for `detour_steps` steps: a path
//!   planned by A* on the costmap (which holds people and walls as the lidar sees them) from
//!   the robot to the farthest passable point of the local path (the farthest reachable one
//!   when that is walled off), cheapest where clearance is largest.
//!   With no detour (fully boxed in) it turns in place toward the path.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::backoff::{backoff_near, check_scan, BackoffConfig, BackoffMode, NearReturns};
use crate::costmap::{CostmapView, INSCRIBED, LETHAL};
use crate::error::{check_positive, check_range, PlannerError};
use crate::pure_pursuit::{pure_pursuit, target_point, PurePursuitConfig};

/// When the safe policy gives up on the path and plans a detour.
#[derive(Debug, Clone, PartialEq)]
pub struct EscalationConfig {
    /// Window of the progress check \[steps\] (0 = never escalate). Default 30 (3 s at 10 Hz).
    pub stuck_steps: u32,
    /// Moved less than this over the window = stuck \[m\]. Default 0.2.
    pub stuck_distance: f32,
    /// Steps the detour is followed once escalated. Default 40.
    pub detour_steps: u32,
    /// Extra cost of a detour cell per unit of costmap value (0..252) \[m / m\]: how much
    /// longer a detour may be to keep clear of obstacles. Default 0.05 (a cell of cost 100
    /// costs 6x a free one).
    pub clearance_weight: f32,
    /// While detouring, the safe action may drive the footprint down to this clearance \[m\]
    /// (instead of `SafetyConfig::clearance`): a robot stuck in a door narrower than the
    /// usual margin squeezes through instead of turning in place forever. Default 0.15
    /// (above the supervisor's back-off band, 0.1 m + 0.05 m release, so they do not fight).
    pub squeeze_clearance: f32,
}

impl Default for EscalationConfig {
    fn default() -> Self {
        Self {
            stuck_steps: 30,
            stuck_distance: 0.2,
            detour_steps: 40,
            clearance_weight: 0.05,
            squeeze_clearance: 0.15,
        }
    }
}

impl EscalationConfig {
    /// Checks every field; the error names the field and its valid range.
    pub fn validate(&self) -> Result<(), PlannerError> {
        check_positive("stuck_distance", self.stuck_distance, "finite and > 0 [m]")?;
        check_range(
            "clearance_weight",
            self.clearance_weight,
            0.0,
            100.0,
            "in [0, 100]",
        )?;
        check_range(
            "squeeze_clearance",
            self.squeeze_clearance,
            0.0,
            1.3,
            "in [0, 1.3] [m]",
        )
    }
}

/// Settings of the safe and back-off actions.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyConfig {
    /// The safe policy (the paper: pure pursuit at 0.5 m/s).
    pub pursuit: PurePursuitConfig,
    /// The safe action does not drive the footprint closer than this to an obstacle \[m\]
    /// (predicted over `horizon`); it turns in place instead. Default 0.2: above the
    /// supervisor's back-off band (0.1 m + 0.05 m release), so that safe and back-off do not
    /// alternate, and below the 0.3 m a centred robot keeps in a 1.1 m door (at 0.35 m the safe
    /// action stalled in every such door; docs/supervisor.md).
    pub clearance: f32,
    /// Prediction horizon of the clearance check \[s\]. Default 0.3.
    pub horizon: f32,
    /// The back-off manoeuvre.
    pub backoff: BackoffConfig,
    /// When to detour.
    pub escalation: EscalationConfig,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            pursuit: PurePursuitConfig::default(),
            clearance: 0.2,
            horizon: 0.3,
            backoff: BackoffConfig::default(),
            escalation: EscalationConfig::default(),
        }
    }
}

impl SafetyConfig {
    /// Checks every part.
    pub fn validate(&self) -> Result<(), PlannerError> {
        check_range("clearance", self.clearance, 0.0, 5.0, "in [0, 5] [m]")?;
        check_range("horizon", self.horizon, 0.0, 5.0, "in [0, 5] [s]")?;
        self.pursuit.validate()?;
        self.backoff.validate()?;
        self.escalation.validate()
    }
}

/// What one step of the controller decided.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SafetyActions {
    /// The safe action `[v, w]` \[m/s, rad/s\].
    pub safe: [f32; 2],
    /// The back-off action `[v, w]` \[m/s, rad/s\].
    pub backoff: [f32; 2],
    /// The straight-back back-off ([`BackoffMode::Reverse`]): the expert's recovery, as
    /// move_base's.
    pub recovery: [f32; 2],
    /// The safe action follows a detour this step (escalated).
    pub escalated: bool,
}

/// The lidar scan the back-off reads (a `sensor_msgs/LaserScan`'s fields).
#[derive(Debug, Clone, Copy)]
pub struct Scan<'a> {
    /// Ranges \[m\]; `inf`, NaN, zero and negative are "no return".
    pub ranges: &'a [f32],
    /// Angle of beam 0 \[rad\] (0 = forward, counter-clockwise).
    pub angle_min: f32,
    /// Angle between beams \[rad\].
    pub angle_increment: f32,
}

/// Positions of the last `len` control steps (a ring buffer): how far the robot moved over
/// them. Shared by the safe layer's escalation and the expert's recovery.
#[derive(Debug, Clone, Default)]
pub struct MotionWindow {
    recent: Vec<[f32; 2]>,
    /// Slot of the oldest position once the window is full.
    oldest: usize,
    len: usize,
}

impl MotionWindow {
    /// A window over `len` steps (0: never full).
    pub fn new(len: usize) -> Self {
        Self {
            recent: Vec::with_capacity(len),
            oldest: 0,
            len,
        }
    }

    /// Records this step's position; once the window is full, returns the distance [m] from
    /// the position `len` steps ago.
    pub fn push(&mut self, position: [f32; 2]) -> Option<f32> {
        if self.len == 0 {
            return None;
        }
        if self.recent.len() < self.len {
            self.recent.push(position);
            return None;
        }
        let then = std::mem::replace(&mut self.recent[self.oldest], position);
        self.oldest = (self.oldest + 1) % self.len;
        Some((position[0] - then[0]).hypot(position[1] - then[1]))
    }

    /// Starts a fresh window (judge what follows on its own movement).
    pub fn clear(&mut self) {
        self.recent.clear();
        self.oldest = 0;
    }

    /// Forgets everything (a new episode).
    pub fn reset(&mut self) {
        self.clear();
    }
}

/// Safe and back-off actions with their memory; see the module docs.
#[derive(Debug, Clone)]
pub struct SafetyController {
    cfg: SafetyConfig,
    /// World positions of the last `stuck_steps` steps.
    recent: MotionWindow,
    detour_left: u32,
    /// Direction (+1 / -1, 0 = not turning) of the back-off's current turn in place.
    backoff_turn: f32,
    /// The same for the recovery.
    recovery_turn: f32,
    recovery_cfg: BackoffConfig,
    detour: Vec<[f32; 2]>,
    search: GridSearch,
}

impl SafetyController {
    /// A controller with no history.
    pub fn new(cfg: SafetyConfig) -> Result<Self, PlannerError> {
        cfg.validate()?;
        let recovery_cfg = BackoffConfig {
            mode: BackoffMode::Reverse,
            ..cfg.backoff.clone()
        };
        Ok(Self {
            recent: MotionWindow::new(cfg.escalation.stuck_steps as usize),
            recovery_cfg,
            recovery_turn: 0.0,
            cfg,
            detour_left: 0,
            backoff_turn: 0.0,
            detour: Vec::new(),
            search: GridSearch::default(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &SafetyConfig {
        &self.cfg
    }

    /// Forgets the history (a new episode or a new goal).
    pub fn reset(&mut self) {
        self.recent.reset();
        self.detour_left = 0;
        self.backoff_turn = 0.0;
        self.recovery_turn = 0.0;
    }

    /// Whether the safe action currently follows a detour.
    pub fn escalated(&self) -> bool {
        self.detour_left > 0
    }

    /// The actions for the current state.
    ///
    /// * `position`: the robot's position in any fixed frame \[m\] (only its movement counts);
    /// * `local_path`: the path ahead in the robot frame \[m\], nearest point first (>= 1 point);
    /// * `costmap`: the robot-centred costmap image;
    /// * `scan`: the lidar, at the robot centre; `robot_radius` \[m\]: the circular footprint.
    pub fn update(
        &mut self,
        position: [f32; 2],
        local_path: &[[f32; 2]],
        costmap: &CostmapView<'_>,
        scan: Scan<'_>,
        robot_radius: f32,
    ) -> Result<SafetyActions, PlannerError> {
        if !(position[0].is_finite() && position[1].is_finite()) {
            crate::error::check_point("position", position)?;
        }
        costmap.validate()?;
        self.track_progress(position);
        check_scan(scan.angle_min, scan.angle_increment, robot_radius)?;
        // One pass over the scan for both back-offs and the clearance guard.
        let p = &self.cfg.pursuit;
        let reach = NearReturns::reach_for(robot_radius, &self.cfg.backoff)
            .max(robot_radius + self.cfg.clearance + p.speed * self.cfg.horizon + 0.05);
        let near = NearReturns::collect(
            scan.ranges,
            scan.angle_min,
            scan.angle_increment,
            robot_radius,
            reach,
        );
        let away = latch_turn(
            &mut self.backoff_turn,
            backoff_near(&near, &self.cfg.backoff),
        );
        let recovery = latch_turn(
            &mut self.recovery_turn,
            backoff_near(&near, &self.recovery_cfg),
        );
        let along = pure_pursuit(local_path, &self.cfg.pursuit)?;
        let escalated = self.detour_left > 0;
        let safe = if escalated {
            self.detour_left -= 1;
            let floor = self
                .cfg
                .escalation
                .squeeze_clearance
                .min(self.cfg.clearance);
            let (detour, backwards) = self.detour_action(local_path, costmap)?;
            // A detour that leads back behind the robot (in a door that the single-scan
            // costmap closes, it went back out through gaps in a wall seen at grazing angles)
            // defers to squeezing along the path: turning toward it every step spun the robot
            // in the door until the timeout.
            let squeeze = backwards
                .then(|| self.keep_clear(along, &near, floor))
                .filter(|s| s[0] > 0.0);
            squeeze.unwrap_or_else(|| self.keep_clear(detour, &near, floor))
        } else {
            self.keep_clear(along, &near, self.cfg.clearance)
        };
        Ok(SafetyActions {
            safe,
            backoff: away,
            recovery,
            escalated,
        })
    }

    /// `cmd` if following it for `horizon` keeps the footprint at least `clearance` from every
    /// return (or no closer than now); else the admissible arc at the same speed whose turn
    /// rate is nearest to `cmd`'s; else a turn in place in `cmd`'s direction.
    fn keep_clear(&self, cmd: [f32; 2], near: &NearReturns, clearance: f32) -> [f32; 2] {
        if cmd[0] == 0.0 {
            return cmd;
        }
        let now = near
            .nearest
            .map_or(f32::INFINITY, |(d, _, _)| d - near.radius);
        let floor = clearance.min(now);
        // Returns beyond the collected reach stay farther than `clearance` over the horizon.
        let admissible = |c: [f32; 2]| clearance_after(near, c, self.cfg.horizon) >= floor;
        if admissible(cmd) {
            return cmd;
        }
        let w_max = self.cfg.pursuit.w_max;
        const ARCS: usize = 30;
        // The admissible arc nearest to cmd's turn rate: try them in that order, stop at the
        // first (ties go to the smaller turn rate, as a scan from -w_max would).
        let mut arcs: [f32; ARCS + 1] =
            std::array::from_fn(|k| -w_max + 2.0 * w_max * k as f32 / ARCS as f32);
        arcs.sort_by(|a, b| (a - cmd[1]).abs().total_cmp(&(b - cmd[1]).abs()));
        arcs.iter()
            .copied()
            .find(|&w| admissible([cmd[0], w]))
            .map_or([0.0, if cmd[1] >= 0.0 { w_max } else { -w_max }], |w| {
                [cmd[0], w]
            })
    }

    /// Escalates when the robot moved less than `stuck_distance` over `stuck_steps` steps.
    fn track_progress(&mut self, position: [f32; 2]) {
        let e = &self.cfg.escalation;
        let moved = self.recent.push(position);
        if self.detour_left == 0 && moved.is_some_and(|m| m < e.stuck_distance) {
            self.detour_left = e.detour_steps;
            // A fresh window: judge the detour on its own movement.
            self.recent.clear();
        }
    }

    /// Pure pursuit on a detour round what blocks the local path; a turn toward the path when
    /// no detour exists. Also says whether the detour's pursuit target lies behind the robot.
    fn detour_action(
        &mut self,
        local_path: &[[f32; 2]],
        costmap: &CostmapView<'_>,
    ) -> Result<([f32; 2], bool), PlannerError> {
        let weight = self.cfg.escalation.clearance_weight;
        let found = self
            .search
            .detour(costmap, local_path, weight, &mut self.detour);
        if found {
            let p = &self.cfg.pursuit;
            let backwards = target_point(&self.detour, p.lookahead, p.rejoin_margin)[0] < 0.0;
            return Ok((pure_pursuit(&self.detour, p)?, backwards));
        }
        // Boxed in: face the path (turning in place is always safe), then wait.
        let [x, y] = local_path[local_path.len().min(3) - 1];
        let w_max = self.cfg.pursuit.w_max;
        if y.abs() > 0.2 * x.abs() || x < 0.0 {
            return Ok(([0.0, if y >= 0.0 { w_max } else { -w_max }], false));
        }
        Ok(([0.0, 0.0], false))
    }
}

/// A turn in place keeps the direction it started with while it lasts (`turn`: +1 / -1, 0 =
/// not turning).
fn latch_turn(turn: &mut f32, [v, w]: [f32; 2]) -> [f32; 2] {
    if v == 0.0 && w != 0.0 {
        if *turn == 0.0 {
            *turn = w.signum();
        }
        [0.0, w.abs() * *turn]
    } else {
        *turn = 0.0;
        [v, w]
    }
}

/// The horizons [`command_clearance`] accepts \[s\], inclusive: the one bound of the
/// action-aware supervisor's `command_horizon` (Python reads it as
/// `nav_core._core.COMMAND_HORIZON_RANGE`). 2 s at the default top speed (1.5 m/s) looks 3 m
/// ahead, the half-width of the costmap; farther the straight-arc prediction means little.
pub const COMMAND_HORIZON_RANGE: (f32, f32) = (0.0, 2.0);
/// [`COMMAND_HORIZON_RANGE`] as the error message states it.
const COMMAND_HORIZON_EXPECTED: &str = "in [0, 2] s";

/// The footprint clearance \[m\] to the nearest lidar return while following `cmd` = `(v, w)`
/// for `horizon` seconds (unicycle arcs; the least over the arc's quarter points, the start
/// excluded); infinite with no return. The action-aware supervisor compares it with the clearance now:
/// a command that keeps it or opens it stays with the policy.
pub fn command_clearance(
    scan: Scan<'_>,
    robot_radius: f32,
    cmd: [f32; 2],
    horizon: f32,
) -> Result<f32, PlannerError> {
    check_scan(scan.angle_min, scan.angle_increment, robot_radius)?;
    crate::error::check_point("command", cmd)?;
    let (lo, hi) = COMMAND_HORIZON_RANGE;
    crate::error::check_range("horizon", horizon, lo, hi, COMMAND_HORIZON_EXPECTED)?;
    // Every return the arc can come within 1.5 m of (beyond, the clearance is not in doubt).
    let reach = robot_radius + cmd[0].abs() * horizon + 1.5;
    let near = NearReturns::collect(
        scan.ranges,
        scan.angle_min,
        scan.angle_increment,
        robot_radius,
        reach,
    );
    if near.close.is_empty() {
        return Ok(near
            .nearest
            .map_or(f32::INFINITY, |(d, _, _)| d - robot_radius));
    }
    Ok((1..=4)
        .map(|k| clearance_after(&near, cmd, horizon * k as f32 / 4.0))
        .fold(f32::INFINITY, f32::min))
}

/// Footprint distance to the nearest collected return after following `[v, w]` for `t`
/// seconds (unicycle, exact arcs); infinite without returns.
fn clearance_after(near: &NearReturns, [v, w]: [f32; 2], t: f32) -> f32 {
    let th = w * t;
    let (x, y) = if w.abs() < 1e-6 {
        (v * t, 0.0)
    } else {
        (v / w * th.sin(), v / w * (1.0 - th.cos()))
    };
    let d2 = near
        .close
        .iter()
        .map(|&(_, px, py)| (px - x) * (px - x) + (py - y) * (py - y))
        .fold(f32::INFINITY, f32::min);
    d2.sqrt() - near.radius
}

/// A* (Dijkstra when the goal is unreachable) on the costmap image, reusable buffers.
#[derive(Debug, Clone, Default)]
struct GridSearch {
    cost: Vec<f32>,
    parent: Vec<u32>,
    start_blob: Vec<bool>,
    heap: BinaryHeap<Reverse<(u32, u32)>>,
}

/// The 8 neighbours of cell `i` in an `n x n` image, with the step length in cells.
fn neighbours(i: usize, n: usize) -> impl Iterator<Item = (usize, f32)> {
    const MOVES: [(isize, isize, f32); 8] = [
        (-1, 0, 1.0),
        (1, 0, 1.0),
        (0, -1, 1.0),
        (0, 1, 1.0),
        (-1, -1, std::f32::consts::SQRT_2),
        (-1, 1, std::f32::consts::SQRT_2),
        (1, -1, std::f32::consts::SQRT_2),
        (1, 1, std::f32::consts::SQRT_2),
    ];
    let (row, col) = ((i / n) as isize, (i % n) as isize);
    MOVES.into_iter().filter_map(move |(dr, dc, len)| {
        let (r, c) = (row + dr, col + dc);
        (r >= 0 && c >= 0 && r < n as isize && c < n as isize)
            .then(|| (r as usize * n + c as usize, len))
    })
}

impl GridSearch {
    /// Plans from the robot (the image centre) to the farthest point of `local_path` that is
    /// reachable without entering a cell within the robot radius of an obstacle; writes the
    /// robot-frame cell centres to `out`. False when no point of the path is reachable.
    fn detour(
        &mut self,
        map: &CostmapView<'_>,
        local_path: &[[f32; 2]],
        clearance_weight: f32,
        out: &mut Vec<[f32; 2]>,
    ) -> bool {
        let n = map.size;
        let cells = n * n;
        self.cost.clear();
        self.cost.resize(cells, f32::INFINITY);
        self.parent.clear();
        self.parent.resize(cells, u32::MAX);
        self.heap.clear();
        let Some(start) = map.cell_index([0.0, 0.0]) else {
            return false;
        };
        // Passable: cells whose centre is farther than the robot radius from any obstacle,
        // plus the inflated blob the robot may already stand in (it must be able to leave it).
        self.start_blob.clear();
        self.start_blob.resize(cells, false);
        if map.data[start] >= INSCRIBED {
            let mut stack = vec![start];
            self.start_blob[start] = true;
            while let Some(i) = stack.pop() {
                for j in neighbours(i, n).map(|(j, _)| j) {
                    let c = map.data[j];
                    if !self.start_blob[j] && (INSCRIBED..LETHAL).contains(&c) {
                        self.start_blob[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        // A* toward the farthest passable point of the local path; when that one cannot be
        // reached the search has settled every reachable cell, and the farthest reachable
        // path point is taken instead.
        let passable = |i: usize| map.data[i] < INSCRIBED || self.start_blob[i];
        let target = local_path
            .iter()
            .rev()
            .filter_map(|&p| map.cell_index(p))
            .find(|&i| passable(i));
        let res = map.resolution;
        let h = |i: usize| -> f32 {
            target.map_or(0.0, |t| {
                let (dr, dc) = (
                    (i / n).abs_diff(t / n) as f32,
                    (i % n).abs_diff(t % n) as f32,
                );
                res * (dr.max(dc) + (std::f32::consts::SQRT_2 - 1.0) * dr.min(dc))
            })
        };
        self.cost[start] = 0.0;
        self.heap.push(Reverse((h(start).to_bits(), start as u32)));
        let mut reached = false;
        while let Some(Reverse((key, i))) = self.heap.pop() {
            let i = i as usize;
            let g = self.cost[i];
            if f32::from_bits(key) > g + h(i) + 1e-6 {
                continue; // stale entry
            }
            if Some(i) == target {
                reached = true;
                break;
            }
            for (j, len) in neighbours(i, n) {
                let c = map.data[j];
                if c >= INSCRIBED && !self.start_blob[j] {
                    continue;
                }
                let g2 = g + len * res * (1.0 + clearance_weight * f32::from(c.min(252)));
                if g2 < self.cost[j] {
                    self.cost[j] = g2;
                    self.parent[j] = i as u32;
                    self.heap.push(Reverse(((g2 + h(j)).to_bits(), j as u32)));
                }
            }
        }
        let goal = if reached {
            target
        } else {
            local_path
                .iter()
                .rev()
                .filter_map(|&p| map.cell_index(p))
                .find(|&i| self.cost[i].is_finite())
        };
        let Some(goal) = goal else {
            return false;
        };
        out.clear();
        let mut i = goal;
        while i != start {
            let (r, c) = (i / n, i % n);
            out.push(map.cell_center(r, c));
            i = self.parent[i] as usize;
        }
        out.reverse();
        if out.is_empty() {
            return false;
        }
        true
    }
}
