//! One control step, shared by the simulator's task and the robot node: from the robot's pose,
//! velocity, lidar scan, costmap and global path to the waypoint and the three reference
//! actions (the expert, a [`LocalPlanner`]: DWA by default; pure pursuit, the safe action;
//! back-off).
//!
//! State kept across steps: progress along the path (the nearest path index never goes back),
//! the current waypoint (fixed until reached, then the first path point `waypoint_lookahead`
//! ahead), the expert's recovery (move_base style: stuck close to something -> back off for a
//! while) and the safe layer's memory ([`SafetyController`]).

use nav_core_planners::{
    CostmapView, LocalPlanner, LocalPlannerConfig, MotionWindow, SafetyActions, SafetyConfig,
    SafetyController, Scan,
};

use crate::astar::waypoint_ahead;
use crate::error::{check_range, config_error, Result};
use crate::social::{add_people_cost, bend_round_people, PeopleCostConfig, PersonState};

/// Settings of the control step (a part of `TaskConfig`).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlConfig {
    /// A new waypoint is the first path point this far ahead [m].
    pub waypoint_lookahead: f32,
    /// A waypoint counts as reached within this distance [m].
    pub waypoint_tolerance: f32,
    /// The expert's recovery: the robot counts as stuck when it moved less than
    /// `stuck_distance` [m] over the last `stuck_steps` steps while its footprint was closer than
    /// `critical_distance` [m] to an obstacle; the expert then backs off for `recovery_steps`.
    pub stuck_steps: u32,
    /// See `stuck_steps` [m].
    pub stuck_distance: f32,
    /// See `stuck_steps`.
    pub recovery_steps: u32,
    /// See `stuck_steps` [m].
    pub critical_distance: f32,
    /// Farther than this from the path (pushed off by a back-off or a detour round people),
    /// the robot plans back onto it, [`REJOIN_AHEAD`] ahead of the nearest point [m].
    pub replan_distance: f32,
    /// The expert's local planner (DWA by default) and each planner's settings.
    pub planner: LocalPlannerConfig,
    /// The safe policy, the back-off and their escalation.
    pub safety: SafetyConfig,
    /// The social layers of the expert: the people cost in its costmap and its local path
    /// bent round people (off by default; [`ControlStep::set_people`]).
    pub people_cost: PeopleCostConfig,
}

impl Default for ControlConfig {
    fn default() -> Self {
        Self {
            waypoint_lookahead: 2.0,
            waypoint_tolerance: 0.5,
            stuck_steps: 30,
            stuck_distance: 0.15,
            recovery_steps: 10,
            critical_distance: 0.3,
            replan_distance: 1.0,
            planner: LocalPlannerConfig::default(),
            safety: SafetyConfig::default(),
            people_cost: PeopleCostConfig::default(),
        }
    }
}

impl ControlConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "task.waypoint_lookahead",
            self.waypoint_lookahead,
            0.1,
            50.0,
        )?;
        check_range(
            "task.waypoint_tolerance",
            self.waypoint_tolerance,
            0.01,
            10.0,
        )?;
        check_range("task.critical_distance", self.critical_distance, 0.0, 10.0)?;
        check_range("task.stuck_distance", self.stuck_distance, 0.0, 10.0)?;
        check_range("task.replan_distance", self.replan_distance, 0.1, 100.0)?;
        self.planner.validate()?;
        self.safety.validate()?;
        self.people_cost.validate()
    }
}

/// What the robot senses in one control period.
#[derive(Debug, Clone, Copy)]
pub struct Sensing<'a> {
    /// (x, y, theta) in the path's frame [m, m, rad].
    pub pose: [f32; 3],
    /// Measured (v, w) [m/s, rad/s].
    pub velocity: [f32; 2],
    /// The lidar, at the robot centre.
    pub scan: Scan<'a>,
    /// The robot-centred costmap image built from that scan.
    pub costmap: CostmapView<'a>,
    /// Footprint distance to the nearest lidar return [m] ([`scan_clearance`]).
    pub min_obstacle_distance: f32,
    /// Footprint radius [m].
    pub robot_radius: f32,
}

/// The control step's state; see the module docs.
pub struct ControlStep {
    cfg: ControlConfig,
    /// The expert's planner, behind the trait: this file names no algorithm.
    planner: Box<dyn LocalPlanner>,
    safety: SafetyController,
    path: Vec<[f32; 2]>,
    path_index: usize,
    waypoint_index: usize,
    local_path: Vec<[f32; 2]>,
    /// Robot positions of the last `stuck_steps` steps.
    recent: MotionWindow,
    recovery_left: u32,
    expert: [f32; 2],
    expert_legal: bool,
    actions: SafetyActions,
    /// No step since the last `set_path`: the next one only looks (as the env's reset does).
    fresh: bool,
    /// The people (robot frame) the expert's social layers read ([`ControlStep::set_people`]).
    people: Vec<PersonState>,
    /// The expert's local path once bent (the safe layer keeps `local_path`).
    expert_path: Vec<[f32; 2]>,
    /// The costmap with the people cost added (the observation keeps the lidar costmap).
    expert_costmap: Vec<u8>,
}

/// How many points of the path, from the nearest one, the local planners see at most.
const LOCAL_PATH_POINTS: usize = 80;
/// How far ahead of the last nearest index the nearest path point is searched.
const NEAREST_WINDOW: usize = 200;
/// A robot pushed off its path plans back onto the path point this far ahead [m].
pub const REJOIN_AHEAD: f32 = 3.0;

/// A global planner for re-joining the path: the path from `start` to `goal` (world frame),
/// or `None` when there is none (or no map to plan on).
pub type Replanner<'a> = dyn FnMut([f32; 2], [f32; 2]) -> Option<Vec<[f32; 2]>> + 'a;

impl ControlStep {
    /// A control step with the path "here" until [`ControlStep::set_path`]; the expert runs
    /// the planner `cfg.planner` names.
    pub fn new(cfg: ControlConfig) -> Result<Self> {
        // Settings first, so that the first wrong one is reported whichever part it is in.
        cfg.validate()?;
        let planner = cfg.planner.build()?;
        Self::assemble(cfg, planner)
    }

    /// [`ControlStep::new`] with the expert running `planner` instead of the one `cfg.planner`
    /// names (whose settings are still validated).
    pub fn with_planner(cfg: ControlConfig, planner: Box<dyn LocalPlanner>) -> Result<Self> {
        cfg.validate()?;
        Self::assemble(cfg, planner)
    }

    /// The control step of validated settings.
    fn assemble(cfg: ControlConfig, planner: Box<dyn LocalPlanner>) -> Result<Self> {
        Ok(Self {
            planner,
            safety: SafetyController::new(cfg.safety.clone())?,
            recent: MotionWindow::new(cfg.stuck_steps as usize),
            cfg,
            path: vec![[0.0, 0.0]],
            path_index: 0,
            waypoint_index: 0,
            local_path: Vec::with_capacity(LOCAL_PATH_POINTS),
            recovery_left: 0,
            expert: [0.0, 0.0],
            expert_legal: true,
            actions: SafetyActions::default(),
            fresh: true,
            people: Vec::new(),
            expert_path: Vec::with_capacity(LOCAL_PATH_POINTS),
            expert_costmap: Vec::new(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &ControlConfig {
        &self.cfg
    }

    /// Follows a new global path (world frame, >= 1 point) from `position`; forgets all history.
    pub fn set_path(&mut self, path: Vec<[f32; 2]>, position: [f32; 2]) -> Result<()> {
        self.replace_path(path, position)?;
        self.recent.reset();
        self.recovery_left = 0;
        self.safety.reset();
        self.planner.reset();
        self.fresh = true;
        Ok(())
    }

    /// Follows a new global path but keeps the history (a re-plan in the middle of an episode).
    pub fn replace_path(&mut self, path: Vec<[f32; 2]>, position: [f32; 2]) -> Result<()> {
        if path.is_empty() {
            return Err(config_error("path", "needs at least one point"));
        }
        if let Some(p) = path
            .iter()
            .find(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(config_error("path", format!("point {p:?} is not finite")));
        }
        self.path = path;
        self.path_index = 0;
        let (k, _) = waypoint_ahead(&self.path, position, self.cfg.waypoint_lookahead, 0);
        self.waypoint_index = k;
        Ok(())
    }

    /// After the robot moved to `position`: advance along the path and to the next waypoint.
    /// Returns whether the current waypoint was reached.
    pub fn advance(&mut self, position: [f32; 2]) -> bool {
        let c = &self.cfg;
        let to_waypoint = dist(position, self.waypoint());
        let last = self.path.len() - 1;
        let near = self.nearest_path_index(position);
        self.path_index = near;
        let mut reached = false;
        if to_waypoint < c.waypoint_tolerance || near >= self.waypoint_index {
            reached = to_waypoint < c.waypoint_tolerance;
            if self.waypoint_index < last {
                let (k, _) = waypoint_ahead(&self.path, position, c.waypoint_lookahead, near);
                self.waypoint_index = k.max(self.waypoint_index.min(last));
            }
        }
        reached
    }

    /// Farther than `replan_distance` from the path: plans back onto it [`REJOIN_AHEAD`]
    /// ahead of the nearest point and keeps the rest of the path (a short search: the static
    /// map has not changed), or, when that fails, all the way to the path's end. Returns
    /// whether the path was replaced (history kept, as [`ControlStep::replace_path`]).
    pub fn rejoin_path(&mut self, position: [f32; 2], plan: &mut Replanner<'_>) -> Result<bool> {
        let near = self.path_index;
        if dist(position, self.path[near]) <= self.cfg.replan_distance {
            return Ok(false);
        }
        let (k, rejoin) = waypoint_ahead(&self.path, position, REJOIN_AHEAD, near);
        let end = self.path[self.path.len() - 1];
        let new_path = match plan(position, rejoin) {
            Some(p) => Some([&p[..], &self.path[k + 1..]].concat()),
            None => plan(position, end),
        };
        match new_path {
            Some(path) if !path.is_empty() => {
                self.replace_path(path, position)?;
                Ok(true)
            }
            _ => Ok(false),
        }
    }

    /// One whole control period on the robot: [`ControlStep::advance`], re-joining the path
    /// when pushed off it ([`ControlStep::rejoin_path`] with `plan`), the recovery's progress
    /// check, [`ControlStep::update`]; the first call after [`ControlStep::set_path`] only
    /// updates (the robot has not moved on this path yet, as at an env reset). The env's task
    /// runs the same sequence. Returns whether a waypoint was reached.
    pub fn step(&mut self, s: &Sensing<'_>, plan: &mut Replanner<'_>) -> Result<bool> {
        self.step_for(s, s, plan)
    }

    /// [`ControlStep::step`] with the actions computed for `decide_for` instead of `sensed`:
    /// the path's progress, the re-join and the recovery's progress check read the sensed
    /// state, the expert, safe and back-off actions the state predicted when the next command
    /// applies (delay compensation, [`crate::delay`]; the env's task does the same).
    pub fn step_for(
        &mut self,
        sensed: &Sensing<'_>,
        decide_for: &Sensing<'_>,
        plan: &mut Replanner<'_>,
    ) -> Result<bool> {
        if std::mem::take(&mut self.fresh) {
            self.update(decide_for)?;
            return Ok(false);
        }
        let position = [sensed.pose[0], sensed.pose[1]];
        let reached = self.advance(position);
        self.rejoin_path(position, plan)?;
        self.track_progress(position, sensed.min_obstacle_distance);
        self.update(decide_for)?;
        Ok(reached)
    }

    /// Recomputes the expert, safe and back-off actions for what the robot senses now (and the
    /// people last given to [`ControlStep::set_people`]).
    pub fn update(&mut self, s: &Sensing<'_>) -> Result<()> {
        let pc = self.cfg.people_cost;
        // With the people cost on, the expert's planner and the safe layer read the lidar
        // costmap plus the social layer (the caller's observation keeps the lidar costmap).
        let costmap = if pc.amplitude > 0.0 && !self.people.is_empty() {
            let lidar = s.costmap;
            self.expert_costmap.clear();
            self.expert_costmap.extend_from_slice(lidar.data);
            add_people_cost(
                &pc,
                &self.people,
                &mut self.expert_costmap,
                lidar.size,
                lidar.resolution,
            );
            CostmapView::new(&self.expert_costmap, lidar.size, lidar.resolution)?
        } else {
            s.costmap
        };
        let position = [s.pose[0], s.pose[1]];
        let (sin, cos) = s.pose[2].sin_cos();
        let to_robot = |p: [f32; 2]| -> [f32; 2] {
            let (dx, dy) = (p[0] - s.pose[0], p[1] - s.pose[1]);
            [cos * dx + sin * dy, -sin * dx + cos * dy]
        };
        // The path inside the costmap window, in the robot frame.
        let half = costmap.half_extent();
        self.local_path.clear();
        let start = self.path_index.min(self.path.len() - 1);
        for p in &self.path[start..] {
            let q = to_robot(*p);
            if q[0].abs() > half || q[1].abs() > half {
                if !self.local_path.is_empty() {
                    break;
                }
                continue;
            }
            self.local_path.push(q);
            if self.local_path.len() >= LOCAL_PATH_POINTS {
                break;
            }
        }
        let goal = to_robot(self.waypoint());
        if self.local_path.is_empty() {
            self.local_path.push(goal);
        }
        let r = if pc.path_clearance > 0.0 && !self.people.is_empty() {
            // the expert alone plans on the bent path; the safe layer follows the path itself
            self.expert_path.clear();
            self.expert_path.extend_from_slice(&self.local_path);
            let mut bent_goal = goal;
            bend_round_people(
                &mut self.expert_path,
                &mut bent_goal,
                &self.people,
                pc.path_clearance,
                &costmap,
            );
            self.planner
                .plan(&costmap, &self.expert_path, bent_goal, s.velocity)?
        } else {
            self.planner
                .plan(&costmap, &self.local_path, goal, s.velocity)?
        };
        self.actions =
            self.safety
                .update(position, &self.local_path, &costmap, s.scan, s.robot_radius)?;
        // With no legal motion the robot is inside an inscribed cell: the planner's own escape
        // (DWA: rotate or stop) would stop it for good, so the expert backs off instead, as
        // move_base's recovery behaviours do.
        self.expert_legal = r.legal;
        self.expert = if r.legal && self.recovery_left == 0 {
            [r.v, r.w]
        } else {
            self.actions.recovery
        };
        Ok(())
    }

    /// Whether the expert reads people: its planner does (ORCA, the social-force robot) or
    /// the social layers are on (`people_cost.amplitude` or `people_cost.path_clearance`).
    /// The env's task gives people only then; so does a robot's control step.
    pub fn reads_people(&self) -> bool {
        let pc = &self.cfg.people_cost;
        pc.amplitude > 0.0 || pc.path_clearance > 0.0 || self.planner.uses_people()
    }

    /// The people (robot frame) the expert reads from the next [`ControlStep::update`] on:
    /// its local path and goal bent round them to `people_cost.path_clearance` from their
    /// centres ([`crate::social::bend_round_people`]), the social layer of `people_cost` in its
    /// costmap ([`crate::social::add_people_cost`]) and its planner's people when it reads
    /// them ([`LocalPlanner::set_people`]). The env's task and a robot's control step both
    /// hand people here.
    pub fn set_people(&mut self, people: &[PersonState]) {
        self.people.clear();
        self.people.extend_from_slice(people);
        if self.planner.uses_people() {
            self.planner.set_people(people);
        }
    }

    /// Starts a recovery when the robot has been stuck close to something for `stuck_steps`
    /// (call once per control period, after the robot moved).
    pub fn track_progress(&mut self, position: [f32; 2], min_obstacle_distance: f32) {
        let moved = self.recent.push(position);
        // Only a robot stuck close to something recovers; one waiting in the open for
        // people to pass just waits.
        let cornered = min_obstacle_distance < self.cfg.critical_distance;
        if self.recovery_left > 0 {
            // Every step counts: the window refills only after `stuck_steps`, and a countdown
            // that waited for it reversed for stuck_steps + recovery_steps (4 s, not 1 s).
            self.recovery_left -= 1;
        } else if cornered && moved.is_some_and(|m| m < self.cfg.stuck_distance) {
            self.recovery_left = self.cfg.recovery_steps;
            // Forget the stuck history so that one recovery is not followed by another at once.
            self.recent.clear();
        }
    }

    fn nearest_path_index(&self, position: [f32; 2]) -> usize {
        // Search a window ahead of the last index: progress along the path is monotone.
        let end = (self.path_index + NEAREST_WINDOW).min(self.path.len());
        (self.path_index..end)
            .min_by(|&a, &b| dist(self.path[a], position).total_cmp(&dist(self.path[b], position)))
            .unwrap_or(self.path_index)
    }

    /// The global path (world frame).
    pub fn path(&self) -> &[[f32; 2]] {
        &self.path
    }

    /// Index of the path point nearest the robot (never decreases along a path).
    pub fn path_index(&self) -> usize {
        self.path_index
    }

    /// Index of the current waypoint in the path.
    pub fn waypoint_index(&self) -> usize {
        self.waypoint_index
    }

    /// Current waypoint (world frame) [m].
    pub fn waypoint(&self) -> [f32; 2] {
        self.path[self.waypoint_index.min(self.path.len() - 1)]
    }

    /// Current waypoint in the frame of `pose` (x forward, y left) [m].
    pub fn waypoint_robot(&self, pose: [f32; 3]) -> [f32; 2] {
        let wp = self.waypoint();
        let (s, c) = pose[2].sin_cos();
        let (dx, dy) = (wp[0] - pose[0], wp[1] - pose[1]);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// The expert's action: its planner's, or the recovery back-off when the planner finds no
    /// legal motion or the robot is recovering.
    pub fn expert_action(&self) -> [f32; 2] {
        self.expert
    }

    /// Whether the expert's planner found a legal motion.
    pub fn expert_legal(&self) -> bool {
        self.expert_legal
    }

    /// The expert's planner's name ([`nav_core_planners::PlannerKind::name`]).
    pub fn planner_name(&self) -> &'static str {
        self.planner.name()
    }

    /// The safe action.
    pub fn safe_action(&self) -> [f32; 2] {
        self.actions.safe
    }

    /// The back-off action.
    pub fn backoff_action(&self) -> [f32; 2] {
        self.actions.backoff
    }

    /// Whether the safe action follows a detour (escalated: the robot made no progress).
    pub fn safe_escalated(&self) -> bool {
        self.actions.escalated
    }
}

/// Footprint distance to the nearest valid lidar return [m] (`inf` without one): what a robot
/// measures, and what the control step's recovery check uses in the simulator too.
pub fn scan_clearance(ranges: &[f32], robot_radius: f32) -> f32 {
    let nearest = ranges
        .iter()
        .copied()
        .filter(|r| r.is_finite() && *r > 0.0)
        .fold(f32::INFINITY, f32::min);
    (nearest - robot_radius).max(0.0)
}

#[inline]
pub(crate) fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nav_core_planners::{LocalCommand, PlannerError};

    /// A planner that always answers the same.
    struct Fixed(LocalCommand);

    impl LocalPlanner for Fixed {
        fn name(&self) -> &'static str {
            "fixed"
        }

        fn plan(
            &mut self,
            _: &CostmapView,
            _: &[[f32; 2]],
            _: [f32; 2],
            _: [f32; 2],
        ) -> std::result::Result<LocalCommand, PlannerError> {
            Ok(self.0)
        }
    }

    /// The expert is whatever planner the step holds; with no legal motion it backs off.
    #[test]
    fn the_expert_runs_the_planner_it_is_given() {
        let costmap = vec![0u8; 60 * 60];
        let ranges = vec![f32::INFINITY; 360];
        let sensing = Sensing {
            pose: [0.0, 0.0, 0.0],
            velocity: [0.0, 0.0],
            scan: Scan {
                ranges: &ranges,
                angle_min: 0.0,
                angle_increment: std::f32::consts::TAU / 360.0,
            },
            costmap: CostmapView::new(&costmap, 60, 0.1).unwrap(),
            min_obstacle_distance: f32::INFINITY,
            robot_radius: 0.25,
        };
        for legal in [true, false] {
            let fixed = Fixed(LocalCommand {
                v: 0.3,
                w: -0.2,
                legal,
            });
            let mut step =
                ControlStep::with_planner(ControlConfig::default(), Box::new(fixed)).unwrap();
            assert_eq!(step.planner_name(), "fixed");
            step.set_path(vec![[0.0, 0.0], [5.0, 0.0]], [0.0, 0.0])
                .unwrap();
            step.update(&sensing).unwrap();
            assert_eq!(step.expert_legal(), legal);
            let want = if legal {
                [0.3, -0.2]
            } else {
                step.actions.recovery
            };
            assert_eq!(step.expert_action(), want);
        }
        let dwa = ControlStep::new(ControlConfig::default()).unwrap();
        assert_eq!(dwa.planner_name(), "dwa");
    }

    /// A robot standing 0.2 m from a wall ahead (closer than `critical_distance`) is stuck: the
    /// expert reverses for exactly `recovery_steps` steps, then DWA drives again.
    #[test]
    fn the_recovery_lasts_recovery_steps() {
        let cfg = ControlConfig::default();
        let mut step = ControlStep::new(cfg.clone()).unwrap();
        step.set_path(vec![[0.0, 0.0], [5.0, 0.0]], [0.0, 0.0])
            .unwrap();
        let costmap = vec![0u8; 60 * 60];
        // A wall ahead (beams within 60 degrees of forward), nothing behind.
        let ranges: Vec<f32> = (0..360)
            .map(|i| {
                if i <= 60 || i >= 300 {
                    0.45
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        let sensing = Sensing {
            pose: [0.0, 0.0, 0.0],
            velocity: [0.0, 0.0],
            scan: Scan {
                ranges: &ranges,
                angle_min: 0.0,
                angle_increment: std::f32::consts::TAU / 360.0,
            },
            costmap: CostmapView::new(&costmap, 60, 0.1).unwrap(),
            min_obstacle_distance: 0.2,
            robot_radius: 0.25,
        };
        let mut plan = |_: [f32; 2], _: [f32; 2]| None;
        // The robot never moves: reversing = the expert's recovery (DWA plans v >= 0).
        let reversing: Vec<bool> = (0..120)
            .map(|_| {
                step.step(&sensing, &mut plan).unwrap();
                step.expert_action()[0] < 0.0
            })
            .collect();
        let mut runs = Vec::new();
        let mut k = 0;
        while k < reversing.len() {
            if reversing[k] {
                let start = k;
                while k < reversing.len() && reversing[k] {
                    k += 1;
                }
                runs.push((start, k - start));
            } else {
                k += 1;
            }
        }
        let n = cfg.recovery_steps as usize;
        assert!(
            runs.len() >= 2,
            "expected repeated recoveries, got {runs:?}"
        );
        // The last run may be cut off by the end of the loop.
        for &(_, len) in &runs[..runs.len() - 1] {
            assert_eq!(len, n, "recoveries {runs:?}");
        }
        // Stuck is judged again on a full window (stuck_steps + 1 positions) after each recovery.
        let gap = runs[1].0 - (runs[0].0 + runs[0].1);
        assert_eq!(gap, cfg.stuck_steps as usize + 1 - n, "recoveries {runs:?}");
    }
}
