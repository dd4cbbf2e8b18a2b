//! Dynamic Window Approach, as ROS `dwa_local_planner` (base_local_planner's
//! `SimpleTrajectoryGenerator` with `use_dwa = true`, scored by its obstacle, path and goal
//! critics).
//!
//! One decision:
//! 1. **Dynamic window**: `[v - acc_v * T_c, v + acc_v * T_c] ∩ [v_min, v_max]` and
//!    `[w - acc_w * T_c, w + acc_w * T_c] ∩ [-w_max, w_max]`, `T_c` the control period. A current
//!    velocity outside the limits collapses its window onto the nearest limit.
//! 2. **Samples**: `v_samples` x `w_samples` evenly spaced values including both window ends, plus
//!    zero when the window straddles it (as ROS' `VelocityIterator`) and the current velocity, so
//!    that "stop" and "keep going" are always candidates when reachable.
//! 3. **Simulation**: each `(v, w)` is held constant for `sim_time` (as ROS with `use_dwa`), on the
//!    exact unicycle arc. Points are spaced at most `sim_dt` in time, `sim_granularity` in
//!    distance (at the window's fastest `|v|`: all samples of one `w` share one time grid, so a
//!    trajectory is its `w`'s unit-speed arc scaled by `v`) and `angular_sim_granularity` in
//!    heading. The start pose is not scored (it cannot be changed); points `1..=n` are.
//! 4. **Scoring** (ROS `DWAPlanner::reconfigure` scales, which keep ROS' numbers meaningful):
//!    `cost = 0.5 * path_distance_bias * d_path + 0.5 * goal_distance_bias * d_goal +
//!    resolution * occdist_scale * max_cost`, with `d_path`/`d_goal` in cells times the
//!    resolution (ROS' MapGrid units). `d_path` is the grid distance of the trajectory's end
//!    cell to the local path's cells, `d_goal` to the local goal's cell: waves that go around
//!    obstacles (never entering inscribed or lethal cells), 8-connected with steps of 1 and 1.4
//!    cells (ROS uses 4-connected steps). `max_cost` is the largest cell value along the
//!    trajectory.
//! 5. **Legality**: a point on a lethal (254) or inscribed (253) cell makes the trajectory
//!    illegal (the robot centre in an inscribed cell means the footprint touches an obstacle).
//!    Points off the costmap are ignored (unknown space), unless `off_map_illegal` is set (ROS
//!    itself rejects them; with the default 6 m map and limits every trajectory stays on it).
//! 6. **Choice**: the legal trajectory with the least cost; ties go to the larger `v`, then the
//!    smaller `|w|`, then the smaller `w` (deterministic). With none legal: rotate in place toward
//!    the path if the robot's own cell is legal, else stop.
//!
//! The end pose's forward point (`forward_point_distance` ahead) is scored too, against the path
//! and the local goal, as ROS' alignment and goal-front critics do; without it a robot whose
//! path lies behind it would find standing still as good as turning.
//!
//! Not taken from ROS: its `min_trans_vel`/`min_rot_vel` filter (which drops near-standstill
//! samples, so stopping is never a legal choice there), the oscillation critic, and recovery
//! behaviours beyond the rotate-or-stop escape.
//!
//! Speed: the end-point terms do not need the simulation, so they are computed for all samples
//! first, and only samples whose end-point cost can still beat the best legal total (the
//! obstacle term adds at most `resolution * occdist_scale * 252`) are simulated, nearest
//! candidates first. The two waves stop as soon as every queried cell (trajectory end and
//! forward points) is final. This returns exactly the trajectory that exhaustive scoring picks
//! ([`DwaPlanner::plan_exhaustive`] and [`DwaPlanner::plan_with_trajectories`] score all).

use std::cell::RefCell;

use crate::costmap::{CostmapView, INSCRIBED};
use crate::error::{check_positive, check_range, PlannerError};
use crate::local::{LocalCommand, LocalPlanner, PlannerKind};

/// Largest legal cell value (252): everything above it is inscribed or lethal.
const MAX_LEGAL_COST: f32 = (INSCRIBED - 1) as f32;

/// Most points one simulated trajectory may have (bounds the scratch memory).
const MAX_STEPS: f32 = 10_000.0;

/// Parameters of the DWA planner. Defaults are the project's (docs/design.md) and ROS
/// dwa_local_planner's.
#[derive(Debug, Clone, PartialEq)]
pub struct DwaConfig {
    /// Smallest sampled linear velocity \[m/s\]. Default 0.0: like ROS (`min_vel_x = 0`), DWA does
    /// not plan reversing even though the robot may reverse to -0.5 m/s (back-off does that).
    pub v_min: f32,
    /// Largest linear velocity \[m/s\]. Default 1.5.
    pub v_max: f32,
    /// Largest angular speed \[rad/s\]; `w` is sampled in `[-w_max, w_max]`. Default 1.5.
    pub w_max: f32,
    /// Linear acceleration limit \[m/s²\]. Default 2.5.
    pub acc_v: f32,
    /// Angular acceleration limit \[rad/s²\]. Default 3.2.
    pub acc_w: f32,
    /// Forward-simulation horizon \[s\]. Default 1.7.
    pub sim_time: f32,
    /// Largest time between simulated points \[s\]. Default 0.1.
    pub sim_dt: f32,
    /// Largest distance between simulated points \[m\] (ROS `sim_granularity`, 0.025 there).
    /// Default 0.05 = half a default cell.
    pub sim_granularity: f32,
    /// Largest heading change between simulated points \[rad\] (ROS `angular_sim_granularity`).
    /// Default 0.1.
    pub angular_sim_granularity: f32,
    /// Control period \[s\] that sizes the dynamic window (ROS `sim_period`). Default 0.1.
    pub control_period: f32,
    /// Number of linear velocity samples across the window (>= 2). Default 20.
    pub v_samples: usize,
    /// Number of angular velocity samples across the window (>= 2). Default 40.
    pub w_samples: usize,
    /// Weight of the end point's distance to the path (ROS `path_distance_bias`). Default 32.
    pub path_distance_bias: f32,
    /// Weight of the end point's distance to the local goal (ROS `goal_distance_bias`).
    /// Default 24.
    pub goal_distance_bias: f32,
    /// Weight of the largest cell cost along the trajectory (ROS `occdist_scale`). Default 0.01.
    pub occdist_scale: f32,
    /// Treat trajectory points off the costmap as illegal (ROS) instead of ignoring them.
    /// Default false.
    pub off_map_illegal: bool,
    /// ROS `forward_point_distance` [m]: a point this far ahead of each trajectory's end pose
    /// is also scored against the path (ROS alignment critic, weight `path_distance_bias`) and
    /// the local goal (ROS goal-front critic, weight `goal_distance_bias`). It is what makes
    /// DWA turn toward a path behind it instead of standing still. 0 disables. Default 0.325.
    pub forward_point_distance: f32,
}

impl Default for DwaConfig {
    fn default() -> Self {
        Self {
            v_min: 0.0,
            v_max: 1.5,
            w_max: 1.5,
            acc_v: 2.5,
            acc_w: 3.2,
            sim_time: 1.7,
            sim_dt: 0.1,
            sim_granularity: 0.05,
            angular_sim_granularity: 0.1,
            control_period: 0.1,
            v_samples: 20,
            w_samples: 40,
            path_distance_bias: 32.0,
            goal_distance_bias: 24.0,
            occdist_scale: 0.01,
            off_map_illegal: false,
            forward_point_distance: 0.325,
        }
    }
}

impl DwaConfig {
    /// Checks every field; the error names the field and its valid range.
    pub fn validate(&self) -> Result<(), PlannerError> {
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
        check_positive("acc_v", self.acc_v, "finite and > 0 [m/s^2]")?;
        check_positive("acc_w", self.acc_w, "finite and > 0 [rad/s^2]")?;
        check_range(
            "sim_time",
            self.sim_time,
            f32::MIN_POSITIVE,
            10.0,
            "in (0, 10] [s]",
        )?;
        check_range(
            "sim_dt",
            self.sim_dt,
            f32::MIN_POSITIVE,
            self.sim_time,
            "in (0, sim_time] [s]",
        )?;
        check_range(
            "sim_granularity",
            self.sim_granularity,
            1e-3,
            f32::MAX,
            "finite and >= 0.001 [m]",
        )?;
        check_range(
            "angular_sim_granularity",
            self.angular_sim_granularity,
            1e-3,
            0.5,
            "in [0.001, 0.5] [rad]",
        )?;
        check_range(
            "control_period",
            self.control_period,
            f32::MIN_POSITIVE,
            10.0,
            "in (0, 10] [s]",
        )?;
        for (field, n) in [("v_samples", self.v_samples), ("w_samples", self.w_samples)] {
            if !(2..=1000).contains(&n) {
                return Err(PlannerError::InvalidConfig {
                    field,
                    value: n as f64,
                    expected: "an integer in [2, 1000]",
                });
            }
        }
        check_range(
            "path_distance_bias",
            self.path_distance_bias,
            0.0,
            f32::MAX,
            "finite and >= 0",
        )?;
        check_range(
            "goal_distance_bias",
            self.goal_distance_bias,
            0.0,
            f32::MAX,
            "finite and >= 0",
        )?;
        check_range(
            "occdist_scale",
            self.occdist_scale,
            0.0,
            f32::MAX,
            "finite and >= 0",
        )?;
        check_range(
            "forward_point_distance",
            self.forward_point_distance,
            0.0,
            10.0,
            "finite and in [0, 10] [m]",
        )?;
        let v_abs = self.v_min.abs().max(self.v_max.abs());
        for (field, value, steps) in [
            ("sim_dt", self.sim_dt, self.sim_time / self.sim_dt),
            (
                "sim_granularity",
                self.sim_granularity,
                v_abs * self.sim_time / self.sim_granularity,
            ),
            (
                "angular_sim_granularity",
                self.angular_sim_granularity,
                self.w_max * self.sim_time / self.angular_sim_granularity,
            ),
        ] {
            if steps > MAX_STEPS {
                return Err(PlannerError::InvalidConfig {
                    field,
                    value: f64::from(value),
                    expected: "coarse enough for at most 10000 points per trajectory \
                               (sim_time / sim_dt, max|v| * sim_time / sim_granularity, \
                               w_max * sim_time / angular_sim_granularity)",
                });
            }
        }
        Ok(())
    }

    /// The dynamic window `([v_lo, v_hi], [w_lo, w_hi])` reachable from `velocity = [v, w]`
    /// within one control period, clipped to the limits.
    pub fn dynamic_window(&self, velocity: [f32; 2]) -> ([f32; 2], [f32; 2]) {
        let v = window(
            velocity[0],
            self.acc_v * self.control_period,
            self.v_min,
            self.v_max,
        );
        let w = window(
            velocity[1],
            self.acc_w * self.control_period,
            -self.w_max,
            self.w_max,
        );
        (v, w)
    }
}

/// `[x - dx, x + dx] ∩ [lo, hi]`, collapsed onto the nearest limit when empty.
fn window(x: f32, dx: f32, lo: f32, hi: f32) -> [f32; 2] {
    let a = (x - dx).max(lo);
    let b = (x + dx).min(hi);
    if a <= b {
        [a, b]
    } else {
        let c = x.clamp(lo, hi);
        [c, c]
    }
}

/// The command DWA chose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DwaResult {
    /// Linear velocity \[m/s\].
    pub v: f32,
    /// Angular velocity \[rad/s\], counter-clockwise positive.
    pub w: f32,
    /// Whether `(v, w)` is a legal scored trajectory. False means the escape behaviour answered:
    /// rotate in place toward the path (`v = 0`, `w` the window end in that direction) or stop
    /// (`v = 0, w = 0`); `v = 0` may then lie outside the dynamic window.
    pub legal: bool,
    /// Cost of the chosen trajectory (ROS units); `f32::INFINITY` when `legal` is false.
    pub best_cost: f32,
}

/// One sampled trajectory with its score, for pictures and debugging.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoredTrajectory {
    /// Linear velocity \[m/s\].
    pub v: f32,
    /// Angular velocity \[rad/s\].
    pub w: f32,
    /// Robot-frame points \[m\]: `points[0]` is the start `(0, 0)`, then the scored points.
    pub points: Vec<[f32; 2]>,
    /// Total cost (ROS units); `f32::INFINITY` when illegal.
    pub cost: f32,
    /// False when a point lies on a lethal or inscribed cell (or off the map with
    /// `off_map_illegal`).
    pub legal: bool,
}

/// Reusable DWA planner: a validated config plus scratch buffers, so that
/// [`DwaPlanner::plan`] does not allocate after its first call.
#[derive(Debug, Clone)]
pub struct DwaPlanner {
    cfg: DwaConfig,
    scratch: Scratch,
}

impl DwaPlanner {
    /// A planner for `cfg` (validated).
    pub fn new(cfg: DwaConfig) -> Result<Self, PlannerError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            scratch: Scratch::default(),
        })
    }

    /// The planner's configuration.
    pub fn config(&self) -> &DwaConfig {
        &self.cfg
    }

    /// One DWA decision; see [`dwa_plan`].
    pub fn plan(
        &mut self,
        costmap: &CostmapView,
        path: &[[f32; 2]],
        goal: [f32; 2],
        velocity: [f32; 2],
    ) -> Result<DwaResult, PlannerError> {
        plan_impl(
            &self.cfg,
            &mut self.scratch,
            costmap,
            path,
            goal,
            velocity,
            Mode::Pruned,
        )
    }

    /// [`DwaPlanner::plan`] without the pruning: every sample is simulated (each stops at its
    /// first illegal point). Same answer, bit for bit; for cross-checks and fair benchmarks.
    pub fn plan_exhaustive(
        &mut self,
        costmap: &CostmapView,
        path: &[[f32; 2]],
        goal: [f32; 2],
        velocity: [f32; 2],
    ) -> Result<DwaResult, PlannerError> {
        plan_impl(
            &self.cfg,
            &mut self.scratch,
            costmap,
            path,
            goal,
            velocity,
            Mode::Exhaustive,
        )
    }

    /// One DWA decision that also returns every sampled trajectory, fully simulated and scored;
    /// see [`dwa_plan_with_trajectories`].
    pub fn plan_with_trajectories(
        &mut self,
        costmap: &CostmapView,
        path: &[[f32; 2]],
        goal: [f32; 2],
        velocity: [f32; 2],
    ) -> Result<(DwaResult, Vec<ScoredTrajectory>), PlannerError> {
        let mut all = Vec::new();
        let result = plan_impl(
            &self.cfg,
            &mut self.scratch,
            costmap,
            path,
            goal,
            velocity,
            Mode::Pictures(&mut all),
        )?;
        Ok((result, all))
    }
}

/// DWA as the control step's expert.
impl LocalPlanner for DwaPlanner {
    fn name(&self) -> &'static str {
        PlannerKind::Dwa.name()
    }

    fn plan(
        &mut self,
        costmap: &CostmapView,
        path: &[[f32; 2]],
        goal: [f32; 2],
        velocity: [f32; 2],
    ) -> Result<LocalCommand, PlannerError> {
        let r = DwaPlanner::plan(self, costmap, path, goal, velocity)?;
        Ok(LocalCommand {
            v: r.v,
            w: r.w,
            legal: r.legal,
        })
    }
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// One DWA decision.
///
/// * `costmap`: the robot-frame costmap image (`docs/conventions.md`).
/// * `path`: the path in the robot frame \[m\], from near the robot to the goal. Its prefix that
///   lies on the costmap is the local path (all of it if its first point is off the map; the goal
///   alone if it is empty).
/// * `goal`: the waypoint in the robot frame \[m\], used as the local path (and local goal) when
///   `path` is empty. Otherwise the local goal is the last point of the local path, as in ROS
///   (`transformGlobalPlan`): with a path that runs off the 6 m map, the local goal sits near the
///   map's edge, beyond the 2.55 m a trajectory reaches, so DWA cruises at full speed instead of
///   slowing to end its trajectories on a waypoint 2 m ahead. Pass a path that ends at the goal
///   to stop there.
/// * `velocity`: the current `[v, w]` \[m/s, rad/s\].
///
/// Uses a per-thread scratch buffer, so it does not allocate after the first call on a thread.
pub fn dwa_plan(
    costmap: &CostmapView,
    path: &[[f32; 2]],
    goal: [f32; 2],
    velocity: [f32; 2],
    cfg: &DwaConfig,
) -> Result<DwaResult, PlannerError> {
    cfg.validate()?;
    SCRATCH.with(|s| {
        plan_impl(
            cfg,
            &mut s.borrow_mut(),
            costmap,
            path,
            goal,
            velocity,
            Mode::Pruned,
        )
    })
}

/// [`dwa_plan`], also returning every sampled trajectory (fully simulated, no early exit, in the
/// tie-breaking order: `v` descending, then `|w|` ascending, then `w` ascending).
pub fn dwa_plan_with_trajectories(
    costmap: &CostmapView,
    path: &[[f32; 2]],
    goal: [f32; 2],
    velocity: [f32; 2],
    cfg: &DwaConfig,
) -> Result<(DwaResult, Vec<ScoredTrajectory>), PlannerError> {
    DwaPlanner::new(cfg.clone())?.plan_with_trajectories(costmap, path, goal, velocity)
}

/// How much of the sample grid to simulate.
enum Mode<'a> {
    /// Only samples whose end-point cost can still win.
    Pruned,
    /// Every sample, stopping each at its first illegal point.
    Exhaustive,
    /// Every sample, every point, collected.
    Pictures(&'a mut Vec<ScoredTrajectory>),
}

/// Buffers reused across decisions.
#[derive(Debug, Clone, Default)]
struct Scratch {
    vs: Vec<f32>,
    ws: Vec<f32>,
    /// Per-w: (cos, sin, sinc) of half the end heading `w * sim_time / 2`.
    w_half: Vec<[f32; 3]>,
    /// Per-w: offset of its unit arc in `arc_x`/`arc_y`, its length, and whether it is filled.
    arc_off: Vec<usize>,
    arc_len: Vec<usize>,
    arc_ready: Vec<bool>,
    arc_x: Vec<f32>,
    arc_y: Vec<f32>,
    /// Local path, decimated.
    path: Vec<[f32; 2]>,
    /// Per sample (index iv * nw + iw): end x, end y, then end-point cost.
    end_x: Vec<f32>,
    end_y: Vec<f32>,
    end_cost: Vec<f32>,
    /// Per end/forward point: its padded map cell, `Wave::OFF_MAP` off the map.
    end_cell: Vec<u32>,
    /// Wave distances (padded grid, 5 per cell) to the path and to the local goal (ROS
    /// MapGrid), and the wave that fills them.
    path_dist: Vec<u32>,
    goal_dist: Vec<u32>,
    wave: Wave,
}

/// Sorted, de-duplicated samples of `[lo, hi]`: `n` evenly spaced values, zero if inside, and
/// `current` if inside.
fn samples(out: &mut Vec<f32>, [lo, hi]: [f32; 2], n: usize, current: f32) {
    out.clear();
    if hi - lo <= 1e-6 {
        out.push(lo);
        return;
    }
    let step = (hi - lo) / (n - 1) as f32;
    out.extend((0..n - 1).map(|i| lo + step * i as f32));
    out.push(hi);
    if lo < 0.0 && hi > 0.0 {
        out.push(0.0);
    }
    if current > lo && current < hi {
        out.push(current);
    }
}

fn dedup_close(v: &mut Vec<f32>) {
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-6);
}

/// `(cos a, sin a)` by Taylor series, accurate to f32 rounding for `|a| <= 0.5`.
#[inline]
fn small_sin_cos(a: f32) -> (f32, f32) {
    let a2 = a * a;
    let s = a * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0))));
    let c = 1.0 - a2 / 2.0 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0 * (1.0 - a2 / 56.0)));
    (c, s)
}

/// `sin(a) / a`, stable near 0.
#[inline]
fn sinc(a: f32, sin_a: f32) -> f32 {
    if a.abs() < 1e-3 {
        1.0 - a * a / 6.0
    } else {
        sin_a / a
    }
}

/// Number of points per trajectory of angular velocity `w` when the window's fastest `|v|` is
/// `v_abs_max`: spacing at most `sim_dt` in time, `sim_granularity` in distance and
/// `angular_sim_granularity` in heading.
fn steps_for(cfg: &DwaConfig, v_abs_max: f32, w: f32) -> usize {
    let t = cfg.sim_time;
    (t / cfg.sim_dt)
        .ceil()
        .max((v_abs_max * t / cfg.sim_granularity).ceil())
        .max((w.abs() * t / cfg.angular_sim_granularity).ceil())
        .max(1.0) as usize
}

/// Fills `xs`, `ys` with the `n` points of the unit-speed (v = 1 m/s) arc of angular velocity
/// `w` at times `k * sim_time / n`, `k = 1..=n`. A trajectory `(v, w)` is this arc scaled by `v`.
///
/// Exact unicycle arc by chords: the chord of step k has length `dt sinc(w dt / 2)` and the
/// mid-step heading `w (k + 1/2) dt`; the chord direction turns by `w dt` each step.
fn unit_arc(cfg: &DwaConfig, w: f32, xs: &mut [f32], ys: &mut [f32]) {
    let dt = cfg.sim_time / xs.len() as f32;
    let phi = 0.5 * w * dt; // |phi| <= angular_sim_granularity / 2 <= 0.25
    let (c, s) = small_sin_cos(phi);
    let chord = dt * sinc(phi, s);
    let (c2, s2) = (c * c - s * s, 2.0 * s * c);
    let (mut ux, mut uy) = (c, s);
    let (mut px, mut py) = (0.0f32, 0.0f32);
    for (x, y) in xs.iter_mut().zip(ys.iter_mut()) {
        px += chord * ux;
        py += chord * uy;
        (ux, uy) = (ux * c2 - uy * s2, ux * s2 + uy * c2);
        (*x, *y) = (px, py);
    }
}

/// Scores trajectory `v * (arc_x, arc_y)`: `None` if illegal, else the largest cell cost.
/// `on_point` sees every point; with `early_exit` the scan stops at the first illegal point.
#[inline]
fn simulate(
    cfg: &DwaConfig,
    map: &CostmapView,
    v: f32,
    arc_x: &[f32],
    arc_y: &[f32],
    mut on_point: impl FnMut([f32; 2]),
    early_exit: bool,
) -> Option<f32> {
    let size = map.size;
    let sf = size as f32;
    let half = 0.5 * sf;
    let inv_res = 1.0 / map.resolution;
    let mut max_cost = 0u8;
    let mut legal = true;
    // Standing still: every point is the start; one look suffices.
    let steps = if v == 0.0 && early_exit {
        1
    } else {
        arc_x.len()
    };
    for (&ux, &uy) in arc_x[..steps].iter().zip(&arc_y[..steps]) {
        let (px, py) = (v * ux, v * uy);
        on_point([px, py]);
        let r = half - px * inv_res;
        let col = half - py * inv_res;
        if r >= 0.0 && r < sf && col >= 0.0 && col < sf {
            // 0 <= r, col < size here, so the truncations are the cell's row and column.
            let idx = (r as i32 as usize) * size + col as i32 as usize;
            let cost = map.data[idx];
            if cost >= INSCRIBED {
                legal = false;
                if early_exit {
                    return None;
                }
            }
            max_cost = max_cost.max(cost);
        } else if cfg.off_map_illegal {
            legal = false;
            if early_exit {
                return None;
            }
        }
    }
    legal.then_some(f32::from(max_cost))
}

/// One decision: the steps of the module docs, one function each.
fn plan_impl(
    cfg: &DwaConfig,
    s: &mut Scratch,
    map: &CostmapView,
    path: &[[f32; 2]],
    goal: [f32; 2],
    velocity: [f32; 2],
    mode: Mode,
) -> Result<DwaResult, PlannerError> {
    check_inputs(map, path, goal, velocity)?;
    let local_goal = s.local_path(map, path, goal);
    let (v_win, w_win) = s.sample(cfg, velocity);
    s.end_points(cfg);
    s.end_point_costs(cfg, map, local_goal);
    s.layout_arcs(cfg, v_win);
    // Split borrows: the arcs fill their buffers while the samples and costs are read.
    let Scratch {
        path: local_path,
        vs,
        ws,
        end_cost,
        arc_off,
        arc_len,
        arc_ready,
        arc_x,
        arc_y,
        ..
    } = s;
    let mut arcs = Arcs {
        off: arc_off,
        len: arc_len,
        ready: arc_ready,
        x: arc_x,
        y: arc_y,
    };
    let best = choose(cfg, map, vs, ws, end_cost, &mut arcs, mode);
    if let Some((cost, i)) = best {
        let nw = ws.len();
        return Ok(DwaResult {
            v: vs[i / nw],
            w: ws[i % nw],
            legal: true,
            best_cost: cost,
        });
    }
    Ok(escape(cfg, map, local_path, local_goal, w_win))
}

/// The costmap, and every input value finite.
fn check_inputs(
    map: &CostmapView,
    path: &[[f32; 2]],
    goal: [f32; 2],
    velocity: [f32; 2],
) -> Result<(), PlannerError> {
    map.validate()?;
    crate::error::check_point("goal", goal)?;
    crate::error::check_point("velocity", velocity)?;
    for (i, p) in path.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            crate::error::check_point(&format!("path[{i}]"), *p)?;
        }
    }
    Ok(())
}

impl Scratch {
    /// Fills `self.path` with the local path (decimated to points >= one cell apart) and
    /// returns the local goal, its last point.
    fn local_path(&mut self, map: &CostmapView, path: &[[f32; 2]], goal: [f32; 2]) -> [f32; 2] {
        self.path.clear();
        let inside = path.iter().take_while(|p| map.contains(**p)).count();
        let local: &[[f32; 2]] = match (path.len(), inside) {
            (0, _) => std::slice::from_ref(&goal),
            (_, 0) => path,
            (_, k) => &path[..k],
        };
        let min_gap2 = map.resolution * map.resolution;
        for (i, &p) in local.iter().enumerate() {
            let keep = match self.path.last() {
                None => true,
                Some(q) => i + 1 == local.len() || dist2(p, *q) >= min_gap2,
            };
            if keep {
                self.path.push(p);
            }
        }
        *self.path.last().expect("local path is never empty")
    }

    /// Steps 1 and 2: the dynamic window and its samples, `vs` and `ws` in tie-breaking order;
    /// returns the window.
    fn sample(&mut self, cfg: &DwaConfig, velocity: [f32; 2]) -> ([f32; 2], [f32; 2]) {
        let (v_win, w_win) = cfg.dynamic_window(velocity);
        samples(&mut self.vs, v_win, cfg.v_samples, velocity[0]);
        self.vs.sort_unstable_by(|a, b| b.total_cmp(a));
        dedup_close(&mut self.vs);
        samples(&mut self.ws, w_win, cfg.w_samples, velocity[1]);
        self.ws
            .sort_unstable_by(|a, b| a.abs().total_cmp(&b.abs()).then(a.total_cmp(b)));
        dedup_close(&mut self.ws);
        (v_win, w_win)
    }

    /// The end point of every sample (index `iv * nw + iw`), then, with a forward point
    /// distance, every sample's forward point: `end_x`/`end_y` and `w_half`.
    fn end_points(&mut self, cfg: &DwaConfig) {
        // End points: v * T * sinc(wT/2) * (cos(wT/2), sin(wT/2)).
        let t = cfg.sim_time;
        self.w_half.clear();
        self.w_half.extend(self.ws.iter().map(|&w| {
            let a = 0.5 * w * t;
            let (sa, ca) = a.sin_cos();
            [ca, sa, sinc(a, sa)]
        }));
        self.end_x.clear();
        self.end_y.clear();
        for &v in &self.vs {
            for h in &self.w_half {
                let r = v * t * h[2];
                self.end_x.push(r * h[0]);
                self.end_y.push(r * h[1]);
            }
        }
        // Forward points (ROS alignment / goal-front critics): `forward_point_distance` ahead
        // of each end pose, whose heading is w * T = twice the half angle.
        let fwd = cfg.forward_point_distance;
        let nw = self.ws.len();
        if fwd > 0.0 {
            for i in 0..self.vs.len() * nw {
                let h = self.w_half[i % nw];
                let (c2, s2) = (h[0] * h[0] - h[1] * h[1], 2.0 * h[0] * h[1]);
                self.end_x.push(self.end_x[i] + fwd * c2);
                self.end_y.push(self.end_y[i] + fwd * s2);
            }
        }
    }

    /// Step 4's end-point terms, per sample (`end_cost`): its end and forward points' path and
    /// goal distances, weighted.
    fn end_point_costs(&mut self, cfg: &DwaConfig, map: &CostmapView, local_goal: [f32; 2]) {
        let n = self.vs.len() * self.ws.len();
        let m = self.end_x.len();
        // Grid distances that go around obstacles (ROS MapGrid: a breadth-first wave from the
        // path cells and one from the local goal cell, not entering lethal or inscribed cells).
        // Straight-line distances would pull trajectories toward goals behind wall corners,
        // where DWA then stalls.
        let w = &mut self.wave;
        w.resize(map.size);
        Wave::padded_cells(map, &self.end_x, &self.end_y, &mut self.end_cell);
        w.prepare(map, &self.end_cell);
        w.seeds.clear();
        w.seeds
            .extend(self.path.iter().filter_map(|p| Wave::padded_cell(map, *p)));
        w.run(&mut self.path_dist);
        w.seeds.clear();
        w.seeds.extend(Wave::padded_cell(map, local_goal));
        w.run(&mut self.goal_dist);
        self.end_cost.clear();
        self.end_cost.resize(m, f32::INFINITY);
        let kp = 0.5 * cfg.path_distance_bias * map.resolution;
        let kg = 0.5 * cfg.goal_distance_bias * map.resolution;
        for i in 0..m {
            self.end_cost[i] = match Wave::cell(self.end_cell[i]) {
                Some(c) => match (
                    Wave::cells(self.path_dist[c]),
                    Wave::cells(self.goal_dist[c]),
                ) {
                    (Some(dp), Some(dg)) => kp * dp + kg * dg,
                    // Unreachable from the path or goal (walled off): never chosen.
                    _ => f32::INFINITY,
                },
                // Off the map: fall back to straight-line distance to the goal.
                None => {
                    let (gx, gy) = (self.end_x[i] - local_goal[0], self.end_y[i] - local_goal[1]);
                    kg / map.resolution * (gx * gx + gy * gy).sqrt()
                }
            };
        }
        // A forward point's terms add to its sample's.
        for i in n..m {
            self.end_cost[i - n] += self.end_cost[i];
        }
        self.end_cost.truncate(n);
    }

    /// Room for each `w`'s unit arc, filled on first use ([`Arcs::get`]).
    fn layout_arcs(&mut self, cfg: &DwaConfig, v_win: [f32; 2]) {
        let v_abs_max = v_win[0].abs().max(v_win[1].abs());
        self.arc_off.clear();
        self.arc_len.clear();
        let mut total = 0;
        for &w in &self.ws {
            let len = steps_for(cfg, v_abs_max, w);
            self.arc_off.push(total);
            self.arc_len.push(len);
            total += len;
        }
        self.arc_x.resize(total, 0.0);
        self.arc_y.resize(total, 0.0);
        self.arc_ready.clear();
        self.arc_ready.resize(self.ws.len(), false);
    }
}

/// Steps 3 to 6: simulates the samples `mode` asks for and returns the best legal one,
/// `(cost, index)`.
fn choose(
    cfg: &DwaConfig,
    map: &CostmapView,
    vs: &[f32],
    ws: &[f32],
    end_cost: &[f32],
    arcs: &mut Arcs,
    mode: Mode,
) -> Option<(f32, usize)> {
    let (n, nw) = (vs.len() * ws.len(), ws.len());
    let occ_k = map.resolution * cfg.occdist_scale;
    let mut best: Option<(f32, usize)> = None;
    match mode {
        Mode::Pictures(all) => {
            // Exhaustive scoring, every point kept.
            all.clear();
            for i in 0..n {
                let (v, w) = (vs[i / nw], ws[i % nw]);
                let mut points = vec![[0.0f32, 0.0]];
                let (ax, ay) = arcs.get(cfg, ws, i % nw);
                let occ = simulate(cfg, map, v, ax, ay, |p| points.push(p), false);
                let cost = occ.map_or(f32::INFINITY, |m| end_cost[i] + occ_k * m);
                if occ.is_some() {
                    consider(&mut best, cost, i);
                }
                all.push(ScoredTrajectory {
                    v,
                    w,
                    points,
                    cost,
                    legal: occ.is_some(),
                });
            }
        }
        Mode::Exhaustive => {
            for i in 0..n {
                let (ax, ay) = arcs.get(cfg, ws, i % nw);
                if let Some(m) = simulate(cfg, map, vs[i / nw], ax, ay, |_| {}, true) {
                    consider(&mut best, end_cost[i] + occ_k * m, i);
                }
            }
        }
        Mode::Pruned => {
            // Pass 1: the samples whose end-point cost is within the largest obstacle term of
            // the least one. If one of them is legal, its total bounds every other sample's
            // from below. Pass 2 (only then needed): the rest, skipping those that can no
            // longer win.
            let g_min = end_cost.iter().fold(f32::INFINITY, |a, &g| a.min(g));
            let hi = g_min + occ_k * MAX_LEGAL_COST;
            for pass in 0..2 {
                for i in 0..n {
                    let g = end_cost[i];
                    let in_pass = if pass == 0 { g <= hi } else { g > hi };
                    if in_pass && best.is_none_or(|(c, _)| g <= c) {
                        let (ax, ay) = arcs.get(cfg, ws, i % nw);
                        if let Some(m) = simulate(cfg, map, vs[i / nw], ax, ay, |_| {}, true) {
                            consider(&mut best, g + occ_k * m, i);
                        }
                    }
                }
                if best.is_some_and(|(c, _)| c <= hi) {
                    break;
                }
            }
        }
    }
    best
}

/// No legal trajectory: rotate in place toward the local path if the robot's own cell is
/// legal, else stop.
fn escape(
    cfg: &DwaConfig,
    map: &CostmapView,
    local_path: &[[f32; 2]],
    local_goal: [f32; 2],
    w_win: [f32; 2],
) -> DwaResult {
    let own_legal = map.cost_at([0.0, 0.0]).is_none_or(|c| c < INSCRIBED);
    let target = local_path
        .iter()
        .find(|p| dist2(**p, [0.0, 0.0]) >= 0.25)
        .copied()
        .unwrap_or(local_goal);
    let bearing = target[1].atan2(target[0]);
    let w = if own_legal && bearing.abs() > 1e-3 {
        (bearing.signum() * cfg.w_max).clamp(w_win[0], w_win[1])
    } else {
        0.0
    };
    DwaResult {
        v: 0.0,
        w,
        legal: false,
        best_cost: f32::INFINITY,
    }
}

/// Grid distances from seed cells over cells below INSCRIBED (seeds always count),
/// 8-connected without corner cutting, with integer step costs 5 (straight) and 7 (diagonal)
/// so that Dial's bucket queue computes them in linear time. ROS' MapGrid uses 4-connected
/// steps; the diagonal moves keep the metric close to Euclidean (within 1 %), so trajectories
/// that turn toward a path at 45 degrees are not penalised by 41 %.
///
/// Works on a padded copy of the map (one blocked cell all round, so the inner loop needs no
/// bounds checks), shared by the decision's two waves. Only the distances at the query cells
/// (trajectory end and forward points) are read, so a wave stops once all of them are final.
#[derive(Debug, Default, Clone)]
struct Wave {
    /// Side of the padded grid.
    side: usize,
    /// Side of the map.
    size: usize,
    free: Vec<bool>,
    /// Query cells (padded indices, distinct) and their membership mask.
    queries: Vec<u32>,
    is_query: Vec<bool>,
    seeds: Vec<usize>,
    lists: [Vec<u32>; 8],
}

impl Wave {
    const STRAIGHT: u32 = 5;
    const DIAGONAL: u32 = 7;
    /// Bucket count, > DIAGONAL: a circular bucket array suffices.
    const NB: usize = 8;

    /// Sizes the wave for maps of side `size`.
    fn resize(&mut self, size: usize) {
        (self.size, self.side) = (size, size + 2);
    }

    /// Padded index of the map cell holding robot-frame point `p`, `None` off the map.
    #[inline]
    fn padded_cell(map: &CostmapView, p: [f32; 2]) -> Option<usize> {
        map.cell_of(p)
            .map(|(r, c)| (r + 1) * (map.size + 2) + c + 1)
    }

    /// Marks a point off the map in [`Wave::padded_cells`].
    const OFF_MAP: u32 = u32::MAX;

    /// [`Wave::padded_cell`] of every point `(xs[i], ys[i])`, `OFF_MAP` for points off the
    /// map; branch-free, so that it vectorises.
    fn padded_cells(map: &CostmapView, xs: &[f32], ys: &[f32], out: &mut Vec<u32>) {
        let half = 0.5 * map.size as f32;
        let inv_res = 1.0 / map.resolution;
        let (s, last, side) = (map.size as f32, map.size as i32 - 1, map.size as i32 + 2);
        out.clear();
        out.resize(xs.len(), Self::OFF_MAP);
        for ((o, &x), &y) in out.iter_mut().zip(xs).zip(ys) {
            let r = half - x * inv_res;
            let c = half - y * inv_res;
            // False for NaN too; the clamps only guard the arithmetic of off-map points.
            let inside = r >= 0.0 && r < s && c >= 0.0 && c < s;
            let idx = ((r as i32).clamp(0, last) + 1) * side + (c as i32).clamp(0, last) + 1;
            *o = if inside { idx as u32 } else { Self::OFF_MAP };
        }
    }

    /// The padded cell of an entry of [`Wave::padded_cells`].
    #[inline]
    fn cell(c: u32) -> Option<usize> {
        (c != Self::OFF_MAP).then_some(c as usize)
    }

    /// A wave distance in cells, `None` where the wave did not reach.
    #[inline]
    fn cells(d: u32) -> Option<f32> {
        (d != u32::MAX).then(|| d as f32 / Self::STRAIGHT as f32)
    }

    /// Builds the free mask of `map` and the query set (padded indices; `OFF_MAP` is skipped).
    fn prepare(&mut self, map: &CostmapView, queries: &[u32]) {
        let (n, p) = (self.size, self.side);
        self.free.clear();
        self.free.resize(p * p, false);
        for (r, row) in map.data.chunks_exact(n).enumerate() {
            let out = &mut self.free[(r + 1) * p + 1..(r + 1) * p + 1 + n];
            for (f, &v) in out.iter_mut().zip(row) {
                *f = v < INSCRIBED;
            }
        }
        self.is_query.clear();
        self.is_query.resize(p * p, false);
        self.queries.clear();
        for pc in queries.iter().filter_map(|&c| Self::cell(c)) {
            if !self.is_query[pc] {
                self.is_query[pc] = true;
                self.queries.push(pc as u32);
            }
        }
    }

    /// Fills `best` (padded, `u32::MAX` = not reached) from `self.seeds` (padded indices),
    /// exact at every query cell.
    fn run(&mut self, best: &mut Vec<u32>) {
        let p = self.side;
        best.clear();
        best.resize(p * p, u32::MAX);
        for l in self.lists.iter_mut() {
            l.clear();
        }
        for &pc in &self.seeds {
            if best[pc] != 0 {
                best[pc] = 0;
                self.lists[0].push(pc as u32);
            }
        }
        // Query cells the wave can settle: free ones and seeds (walled-off ones keep it going
        // to the end, which is still correct).
        let free = &self.free;
        let mut remaining = self
            .queries
            .iter()
            .filter(|&&q| free[q as usize] || best[q as usize] == 0)
            .count();
        let is_query = &self.is_query;
        let lists = &mut self.lists;
        let straight = [p.wrapping_neg(), p, usize::MAX, 1]; // up, down, left, right (wrapping adds)
        let mut cost = 0u32;
        let mut pending: usize = lists[0].len();
        while pending > 0 && remaining > 0 {
            let slot = (cost as usize) % Self::NB;
            while let Some(c) = lists[slot].pop() {
                pending -= 1;
                let c = c as usize;
                if best[c] != cost {
                    continue; // stale entry
                }
                // Cells leave the queue in cost order, so this one's distance is final.
                if is_query[c] {
                    remaining -= 1;
                }
                let mut open = [false; 4];
                for (k, off) in straight.iter().enumerate() {
                    let j = c.wrapping_add(*off);
                    open[k] = free[j];
                    let nc = cost + Self::STRAIGHT;
                    // `&` not `&&`: one branch, not two hard-to-predict ones.
                    if open[k] & (nc < best[j]) {
                        best[j] = nc;
                        lists[nc as usize % Self::NB].push(j as u32);
                        pending += 1;
                    }
                }
                // Diagonals only between two open orthogonal neighbours (no corner cutting).
                for (a, b) in [(0usize, 2usize), (0, 3), (1, 2), (1, 3)] {
                    let j = c.wrapping_add(straight[a]).wrapping_add(straight[b]);
                    let nc = cost + Self::DIAGONAL;
                    if open[a] & open[b] & free[j] & (nc < best[j]) {
                        best[j] = nc;
                        lists[nc as usize % Self::NB].push(j as u32);
                        pending += 1;
                    }
                }
            }
            cost += 1;
        }
    }
}

/// The per-w unit arcs of one decision, filled on first use.
struct Arcs<'a> {
    off: &'a [usize],
    len: &'a [usize],
    ready: &'a mut [bool],
    x: &'a mut [f32],
    y: &'a mut [f32],
}

impl Arcs<'_> {
    /// The unit arc of sample `ws[j]`.
    fn get(&mut self, cfg: &DwaConfig, ws: &[f32], j: usize) -> (&[f32], &[f32]) {
        let range = self.off[j]..self.off[j] + self.len[j];
        if !self.ready[j] {
            unit_arc(
                cfg,
                ws[j],
                &mut self.x[range.clone()],
                &mut self.y[range.clone()],
            );
            self.ready[j] = true;
        }
        (&self.x[range.clone()], &self.y[range])
    }
}

/// Keeps the better of `best` and `(total, i)`: lower cost wins; equal costs go to the earlier
/// sample (the tie-breaking order), whatever order the samples were scored in.
#[inline]
fn consider(best: &mut Option<(f32, usize)>, total: f32, i: usize) {
    // An end point unreachable from the path or goal is never a candidate.
    if !total.is_finite() {
        return;
    }
    if best.is_none_or(|(c, j)| total < c || (total == c && i < j)) {
        *best = Some((total, i));
    }
}

#[inline]
fn dist2(a: [f32; 2], b: [f32; 2]) -> f32 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    dx * dx + dy * dy
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_sin_cos_matches_libm() {
        for i in -50..=50 {
            let a = i as f32 * 0.01;
            let (c, s) = small_sin_cos(a);
            assert!(
                (c - a.cos()).abs() < 1e-6 && (s - a.sin()).abs() < 1e-6,
                "a = {a}"
            );
        }
    }

    #[test]
    fn simulated_arc_ends_on_the_exact_unicycle_arc() {
        let cfg = DwaConfig::default();
        let data = vec![0u8; 100 * 100];
        let map = CostmapView::new(&data, 100, 0.1).unwrap();
        for (v, w) in [(1.0f32, 0.0f32), (1.2, 1.5), (0.5, -0.7), (0.0, 1.0)] {
            let mut last = [0.0, 0.0];
            let n = steps_for(&cfg, v, w);
            let (mut ax, mut ay) = (vec![0.0; n], vec![0.0; n]);
            unit_arc(&cfg, w, &mut ax, &mut ay);
            simulate(&cfg, &map, v, &ax, &ay, |p| last = p, false).unwrap();
            let t = cfg.sim_time;
            let exact = if w == 0.0 {
                [v * t, 0.0]
            } else {
                [v / w * (w * t).sin(), v / w * (1.0 - (w * t).cos())]
            };
            assert!(
                dist2(last, exact) < 1e-8,
                "v {v} w {w}: {last:?} vs {exact:?}"
            );
        }
    }

    #[test]
    fn window_collapses_onto_the_nearest_limit() {
        assert_eq!(window(2.0, 0.25, 0.0, 1.5), [1.5, 1.5]);
        assert_eq!(window(-0.4, 0.25, 0.0, 1.5), [0.0, 0.0]);
        assert_eq!(window(0.1, 0.25, 0.0, 1.5), [0.0, 0.35]);
    }

    #[test]
    fn samples_include_window_ends_zero_and_current() {
        let mut out = Vec::new();
        samples(&mut out, [-0.3, 0.34], 4, 0.02);
        assert!(out.contains(&-0.3) && out.contains(&0.34));
        assert!(out.contains(&0.0) && out.contains(&0.02));
        assert_eq!(out.len(), 6);
    }

    #[test]
    fn config_errors_name_the_field_and_range() {
        let cfg = DwaConfig {
            sim_time: -1.0,
            ..DwaConfig::default()
        };
        let msg = cfg.validate().unwrap_err().to_string();
        assert!(
            msg.contains("`sim_time`") && msg.contains("(0, 10]"),
            "{msg}"
        );
        let cfg = DwaConfig {
            w_samples: 1,
            ..DwaConfig::default()
        };
        let msg = cfg.validate().unwrap_err().to_string();
        assert!(
            msg.contains("`w_samples`") && msg.contains("[2, 1000]"),
            "{msg}"
        );
        let cfg = DwaConfig {
            sim_granularity: 1e-3,
            v_max: 10.0,
            ..DwaConfig::default()
        };
        let msg = cfg.validate().unwrap_err().to_string();
        assert!(
            msg.contains("`sim_granularity`") && msg.contains("10000 points"),
            "{msg}"
        );
        assert!(DwaConfig::default().validate().is_ok());
    }

    /// Reference: Dijkstra with a binary heap over the same moves.
    fn reference_distances(data: &[u8], n: usize, seeds: &[usize]) -> Vec<u32> {
        use std::cmp::Reverse;
        let free = |r: i64, c: i64| {
            r >= 0
                && c >= 0
                && r < n as i64
                && c < n as i64
                && data[r as usize * n + c as usize] < INSCRIBED
        };
        let mut d = vec![u32::MAX; n * n];
        let mut heap = std::collections::BinaryHeap::new();
        for &s in seeds {
            d[s] = 0;
            heap.push(Reverse((0u32, s)));
        }
        while let Some(Reverse((k, i))) = heap.pop() {
            if k > d[i] {
                continue;
            }
            let (r, c) = ((i / n) as i64, (i % n) as i64);
            for dr in -1i64..=1 {
                for dc in -1i64..=1 {
                    let diagonal = dr != 0 && dc != 0;
                    if (dr, dc) == (0, 0) || !free(r + dr, c + dc) {
                        continue;
                    }
                    if diagonal && !(free(r + dr, c) && free(r, c + dc)) {
                        continue;
                    }
                    let j = (r + dr) as usize * n + (c + dc) as usize;
                    let nk = k + if diagonal { 7 } else { 5 };
                    if nk < d[j] {
                        d[j] = nk;
                        heap.push(Reverse((nk, j)));
                    }
                }
            }
        }
        d
    }

    #[test]
    fn wave_distances_equal_dijkstra_at_every_query_cell() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move |m: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state % m
        };
        let n = 24;
        let mut wave = Wave::default();
        let mut best = Vec::new();
        for trial in 0..300 {
            let density = 1 + next(5);
            let data: Vec<u8> = (0..n * n)
                .map(|_| match next(10) {
                    k if k < density => LETHAL_FOR_TEST,
                    k if k == density => INSCRIBED,
                    _ => next(INSCRIBED as u64) as u8,
                })
                .collect();
            let map = CostmapView::new(&data, n, 0.1).unwrap();
            let seeds: Vec<usize> = (0..1 + next(6))
                .map(|_| next((n * n) as u64) as usize)
                .collect();
            // Few queries (early exit) in some trials, every cell in others.
            let queries: Vec<usize> = if trial % 3 == 0 {
                (0..n * n).collect()
            } else {
                (0..1 + next(20))
                    .map(|_| next((n * n) as u64) as usize)
                    .collect()
            };
            let padded = |c: usize| (c / n + 1) * (n + 2) + c % n + 1;
            wave.resize(n);
            let padded_queries: Vec<_> = queries.iter().map(|&q| padded(q) as u32).collect();
            wave.prepare(&map, &padded_queries);
            wave.seeds.clear();
            wave.seeds.extend(seeds.iter().map(|&c| padded(c)));
            wave.run(&mut best);
            let want = reference_distances(&data, n, &seeds);
            for &q in &queries {
                let seed = seeds.contains(&q);
                let expected = if data[q] < INSCRIBED || seed {
                    want[q]
                } else {
                    u32::MAX
                };
                assert_eq!(best[padded(q)], expected, "trial {trial}, cell {q}");
            }
        }
    }

    const LETHAL_FOR_TEST: u8 = 254;
}
