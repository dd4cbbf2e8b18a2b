//! The control step and the safety controller, for the robot node.

use std::sync::Arc;

use numpy::ndarray::Array2;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray2, PyArrayLike2, PyReadonlyArray1, PyReadonlyArray2,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use engine::CostmapBuilder;
use nav_core_engine as engine;
use nav_core_planners as planners;

use crate::config::{parse_config, parse_task};
use crate::convert::{pairs_to_py, rows2};
use crate::errors::{config_error, to_py, IntoPyResult};
use crate::static_map::StaticMap;
use crate::task::supervisor_people;

/// A `(v, w)` command [m/s, rad/s].
pub(crate) type Command = (f32, f32);

/// Largest `|angle_min|` \[rad\]: beam 0 within two turns of forward (farther, the float32 beam
/// angles lose the increment). Python: `nav_core_robot.convert.MAX_ABS_ANGLE_MIN`.
const MAX_ABS_ANGLE_MIN: f64 = 4.0 * std::f64::consts::PI;
/// Smallest `|angle_increment|` \[rad\]: a smaller one is a driver's 0, every beam one way.
const MIN_ABS_ANGLE_INCREMENT: f64 = 1e-6;
/// Rounding allowed \[rad\] when the beams cover exactly one full turn.
const SPAN_TOLERANCE: f64 = 1e-3;

/// Refuses a degenerate scan geometry (a `ConfigError` naming the field), as the robot's
/// `scan_geometry_fault` does: `angle_min` not finite or beyond two turns, `angle_increment`
/// not finite, (nearly) 0 or over a full turn, or `n_beams` spanning more than a full turn. A 0 increment once
/// passed: every beam then lay along `angle_min`, and a wall ahead looked like open space.
pub(crate) fn check_scan_geometry(
    n_beams: usize,
    angle_min: f32,
    angle_increment: f32,
) -> PyResult<()> {
    if !angle_min.is_finite() || f64::from(angle_min).abs() > MAX_ABS_ANGLE_MIN {
        return Err(config_error(
            "angle_min",
            format!("must be finite and within two turns (4 pi rad) of forward, got {angle_min}"),
        ));
    }
    let inc = f64::from(angle_increment).abs();
    if !angle_increment.is_finite() || inc < MIN_ABS_ANGLE_INCREMENT {
        return Err(config_error(
            "angle_increment",
            format!(
                "must be finite with |angle_increment| >= 1e-6 rad (with 0 every beam points \
                 along angle_min), got {angle_increment}"
            ),
        ));
    }
    // (the planners' bound: float32 2 pi, so a driver's 2 pi passes)
    if inc > f64::from(2.0 * std::f32::consts::PI) {
        return Err(config_error(
            "angle_increment",
            format!("must be at most a full turn (2 pi rad), got {angle_increment}"),
        ));
    }
    let span = n_beams.saturating_sub(1) as f64 * inc;
    if span > 2.0 * std::f64::consts::PI + SPAN_TOLERANCE {
        return Err(config_error(
            "angle_increment",
            format!(
                "{n_beams} beams {angle_increment} rad apart span {span:.3} rad, more than a \
                 full turn (2 pi)"
            ),
        ));
    }
    Ok(())
}

/// The control step of the env's tasks, for a robot: from (scan, pose, velocity, global path)
/// to the costmap, the waypoint and the DWA, safe and back-off actions, with the same state
/// (path progress, waypoint, expert recovery, safe-layer memory) and the same settings
/// (`config`: engine overrides as `nav_core.default_config()`; `task`: the env's task overrides).
#[pyclass(name = "ControlStep", module = "nav_core._core")]
pub(crate) struct PyControlStep {
    pub(crate) inner: engine::ControlStep,
    pub(crate) costmap: CostmapBuilder,
    pub(crate) image: Vec<u8>,
    pub(crate) resolution: f32,
    pub(crate) robot_radius: f32,
    /// Body radius of a person given without one [m] (`crowd.radius`).
    pub(crate) person_radius: f32,
    /// The static map to re-plan on when the robot is pushed off its path (`set_map`).
    pub(crate) map: Option<(Arc<engine::StaticMap>, engine::AStar)>,
    /// Delay compensation (`task.delay_compensation`): the robot's limits and timing to predict
    /// with, and the scan and costmap seen from the predicted pose.
    pub(crate) compensate: bool,
    pub(crate) robot: engine::RobotConfig,
    pub(crate) timing: engine::Timing,
    pub(crate) predicted_scan: Vec<f32>,
    pub(crate) predicted_image: Vec<u8>,
}

#[pymethods]
impl PyControlStep {
    #[new]
    #[pyo3(signature = (config=None, task=None))]
    fn new(config: Option<&Bound<'_, PyDict>>, task: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let cfg = parse_config(config)?;
        let t = parse_task(task, &cfg)?;
        let costmap = CostmapBuilder::new(cfg.costmap).py()?;
        let s = costmap.size();
        Ok(Self {
            inner: engine::ControlStep::new(t.control()).py()?,
            costmap,
            image: vec![0; s * s],
            resolution: cfg.costmap.resolution,
            robot_radius: cfg.robot.radius,
            person_radius: cfg.crowd.radius,
            map: None,
            compensate: t.delay_compensation > 0,
            robot: cfg.robot,
            timing: cfg.timing,
            predicted_scan: Vec::new(),
            predicted_image: vec![0; s * s],
        })
    }

    /// The static map (`nav_core.static_map(grid_map)`) to re-plan on when the robot is
    /// pushed more than `task.replan_distance` off its path, as the env's task does; `None`
    /// forgets it (the robot then keeps its path, however far off).
    #[pyo3(signature = (static_map))]
    fn set_map(&mut self, static_map: Option<PyRef<'_, StaticMap>>) {
        self.map = static_map.map(|m| (m.inner.clone(), engine::AStar::new()));
    }

    /// Follow a new global path `(N >= 1, 2)` [m] (map frame) from `position`; forgets history.
    fn set_path(&mut self, path: PyReadonlyArray2<'_, f32>, position: (f32, f32)) -> PyResult<()> {
        let pts = rows2(&path, "path")?;
        self.inner.set_path(pts, [position.0, position.1]).py()
    }

    /// The global path being followed `(N, 2)` [m].
    fn path<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let p = self.inner.path();
        pairs_to_py(py, p.iter().copied(), p.len())
    }

    /// Whether the expert reads people (its planner does, ORCA or the social-force robot, or
    /// the people cost is on): then `step` wants the `people` the robot sees.
    #[getter]
    fn reads_people(&self) -> bool {
        self.inner.reads_people()
    }

    /// One control period: `ranges` [m] with `angle_min`, `angle_increment` [rad], `pose`
    /// (x, y, theta) in the path's frame, `velocity` (v, w); `people` (optional) the people the
    /// robot sees, rows (x, y, vx, vy[, radius]) in the path's frame [m, m/s, m] (a row not all
    /// finite is nobody; no radius: `crowd.radius`), given to the expert's planner and social
    /// layers as the env's task gives its ground truth (None: nobody). Returns a dict: `costmap`
    /// (S, S) uint8 (the lidar's, without the people cost), `waypoint` and `waypoint_robot`
    /// (x, y) [m], `waypoint_reached`, `expert_action`, `expert_legal`, `safe_action`,
    /// `backoff_action`, `safe_escalated`, `scan_clearance` (footprint distance to the nearest
    /// return [m]) and, with `people`, `people` (8, 4) float32: the people-aware supervisor's
    /// input as the env's `info["people"]` (nearest first, robot frame, inf rows for nobody).
    /// Pushed off the path, it re-plans on the map given to `set_map`, as the env does.
    /// `in_flight` (optional): the commands given and not applied yet (the actuation delay),
    /// oldest first; with `task.delay_compensation` on, the step decides for the state they
    /// lead to and also returns `control_scan`, the scan seen from there.
    #[pyo3(signature = (ranges, angle_min, angle_increment, pose, velocity, people=None, in_flight=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        ranges: PyReadonlyArray1<'_, f32>,
        angle_min: f32,
        angle_increment: f32,
        pose: (f32, f32, f32),
        velocity: (f32, f32),
        people: Option<PyArrayLike2<'py, f32, AllowTypeChange>>,
        in_flight: Option<Vec<(f32, f32)>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        for (what, v) in [
            ("pose.x", pose.0),
            ("pose.y", pose.1),
            ("pose.theta", pose.2),
            ("velocity.v", velocity.0),
            ("velocity.w", velocity.1),
        ] {
            if !v.is_finite() {
                return Err(config_error(what, format!("must be finite, got {v}")));
            }
        }
        let r = ranges.as_slice()?;
        check_scan_geometry(r.len(), angle_min, angle_increment)?;
        let pose3 = [pose.0, pose.1, pose.2];
        let seen = match &people {
            Some(rows) => Some(people_in_robot_frame(rows, self.person_radius, pose3)?),
            None => None,
        };
        if self.inner.reads_people() {
            self.inner.set_people(seen.as_deref().unwrap_or(&[]));
        }
        self.costmap
            .build(r, angle_min, angle_increment, &mut self.image);
        let min_d = engine::scan_clearance(r, self.robot_radius);
        let size = self.costmap.size();
        let view = planners::CostmapView::new(&self.image, size, self.resolution)
            .map_err(|e| to_py(e.into()))?;
        let map = &mut self.map;
        let mut replan = |a: [f32; 2], b: [f32; 2]| -> Option<Vec<[f32; 2]>> {
            let (m, astar) = map.as_mut()?;
            m.plan(astar, a, b, m.snap_radius).ok().map(|p| p.points)
        };
        let commands: Vec<[f32; 2]> = in_flight
            .unwrap_or_default()
            .into_iter()
            .map(|(v, w)| [v, w])
            .collect();
        if let Some(bad) = commands
            .iter()
            .find(|c| !(c[0].is_finite() && c[1].is_finite()))
        {
            return Err(config_error(
                "in_flight",
                format!("every command must be finite, got ({}, {})", bad[0], bad[1]),
            ));
        }
        let sensed = engine::Sensing {
            pose: pose3,
            velocity: [velocity.0, velocity.1],
            scan: planners::Scan {
                ranges: r,
                angle_min,
                angle_increment,
            },
            costmap: view,
            min_obstacle_distance: min_d,
            robot_radius: self.robot_radius,
        };
        // The env's task does the same (NavTask::update_predicted_references).
        let predicted = self.compensate && !commands.is_empty();
        let mut decided_d = min_d;
        let reached = if predicted {
            let (ahead, drive) = engine::delay::predict_motion(
                pose3,
                [velocity.0, velocity.1],
                &commands,
                &self.robot,
                self.timing.control_period,
                self.timing.substeps,
            );
            engine::delay::scan_from(
                r,
                angle_min,
                angle_increment,
                engine::delay::relative_pose(pose3, ahead),
                &mut self.predicted_scan,
            );
            self.costmap.build(
                &self.predicted_scan,
                angle_min,
                angle_increment,
                &mut self.predicted_image,
            );
            decided_d = engine::scan_clearance(&self.predicted_scan, self.robot_radius);
            let predicted_view =
                planners::CostmapView::new(&self.predicted_image, size, self.resolution)
                    .map_err(|e| to_py(e.into()))?;
            let decide_for = engine::Sensing {
                pose: ahead,
                velocity: drive,
                scan: planners::Scan {
                    ranges: &self.predicted_scan,
                    angle_min,
                    angle_increment,
                },
                costmap: predicted_view,
                min_obstacle_distance: decided_d,
                robot_radius: self.robot_radius,
            };
            self.inner
                .step_for(&sensed, &decide_for, &mut replan)
                .py()?
        } else {
            self.inner.step(&sensed, &mut replan).py()?
        };
        let c = &self.inner;
        let pair = |a: [f32; 2]| (a[0], a[1]);
        let d = PyDict::new(py);
        d.set_item(
            "costmap",
            Array2::from_shape_vec((size, size), self.image.clone())
                .expect("shape")
                .into_pyarray(py),
        )?;
        d.set_item("waypoint", pair(c.waypoint()))?;
        d.set_item("waypoint_robot", pair(c.waypoint_robot(pose3)))?;
        d.set_item("waypoint_reached", reached)?;
        d.set_item("expert_action", pair(c.expert_action()))?;
        d.set_item("expert_legal", c.expert_legal())?;
        d.set_item("safe_action", pair(c.safe_action()))?;
        d.set_item("backoff_action", pair(c.backoff_action()))?;
        d.set_item("safe_escalated", c.safe_escalated())?;
        d.set_item("scan_clearance", decided_d)?;
        if let Some(seen) = seen {
            let rows = supervisor_people(seen);
            let flat: Vec<f32> = rows.iter().flatten().copied().collect();
            let people = Array2::from_shape_vec((rows.len(), 4), flat).expect("shape");
            d.set_item("people", people.into_pyarray(py))?;
        }
        if predicted {
            // what the action-aware supervisor judges the policy's command on
            d.set_item(
                "control_scan",
                numpy::ndarray::Array1::from_vec(self.predicted_scan.clone()).into_pyarray(py),
            )?;
        }
        Ok(d)
    }
}

/// `ControlStep.step`'s `people` rows (x, y, vx, vy[, radius]) in the path's frame, seen from
/// `pose`: robot frame, by the transform of the env's ground truth
/// ([`engine::social::person_in_robot_frame`]). A row not all finite is nobody (the env's
/// inf rows); a radius must be > 0.
fn people_in_robot_frame(
    rows: &PyArrayLike2<'_, f32, AllowTypeChange>,
    default_radius: f32,
    pose: [f32; 3],
) -> PyResult<Vec<engine::PersonState>> {
    let a = rows.as_array();
    if a.ncols() != 4 && a.ncols() != 5 {
        return Err(config_error(
            "people",
            format!(
                "shape {:?}, expected (N, 4) or (N, 5) rows (x, y, vx, vy[, radius])",
                a.shape()
            ),
        ));
    }
    let mut out = Vec::with_capacity(a.nrows());
    for (k, row) in a.rows().into_iter().enumerate() {
        if !row.iter().all(|x| x.is_finite()) {
            continue;
        }
        let radius = if a.ncols() == 5 {
            row[4]
        } else {
            default_radius
        };
        if radius <= 0.0 {
            return Err(config_error(
                "people",
                format!("row {k}: radius must be > 0 m, got {radius}"),
            ));
        }
        let person = engine::PersonState {
            position: [row[0], row[1]],
            velocity: [row[2], row[3]],
            radius,
        };
        out.push(engine::social::person_in_robot_frame(&person, pose));
    }
    Ok(out)
}

/// The supervisor's safe and back-off actions with their memory (turn latch, escalation to a
/// detour): the same controller the env's tasks run, for a robot node.
#[pyclass(name = "SafetyController", module = "nav_core._core")]
pub(crate) struct SafetyController {
    pub(crate) inner: planners::SafetyController,
}

#[pymethods]
impl SafetyController {
    /// `overrides`: `pure_pursuit.*`, `safety.*`, `backoff.*`, `escalation.*` fields as in the
    /// env's `task`; `w_max` [rad/s]: the robot's turn limit (None: the default robot's).
    #[new]
    #[pyo3(signature = (overrides=None, *, w_max=None))]
    fn new(overrides: Option<&Bound<'_, PyDict>>, w_max: Option<f32>) -> PyResult<Self> {
        if let Some(d) = overrides {
            for k in d.keys() {
                let key: String = k.extract().unwrap_or_default();
                if !["pure_pursuit.", "safety.", "backoff.", "escalation."]
                    .iter()
                    .any(|p| key.starts_with(p))
                {
                    return Err(config_error(
                        &key,
                        "unknown safety field; expected pure_pursuit.*, safety.*, backoff.* or \
                         escalation.*"
                            .into(),
                    ));
                }
            }
        }
        let mut world = engine::WorldConfig::default();
        world.robot.w_max = w_max.unwrap_or(world.robot.w_max);
        let t = parse_task(overrides, &world)?;
        Ok(Self {
            inner: planners::SafetyController::new(t.safety).map_err(|e| to_py(e.into()))?,
        })
    }

    /// Forget the history (a new goal).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// Whether the safe action currently follows a detour.
    #[getter]
    fn escalated(&self) -> bool {
        self.inner.escalated()
    }

    /// One control step: returns `((v, w) safe, (v, w) back-off, escalated)`.
    #[pyo3(signature = (position, path_robot, costmap, ranges, angle_min, angle_increment, *, resolution=0.1, robot_radius=0.25))]
    #[allow(clippy::too_many_arguments)]
    fn update(
        &mut self,
        position: (f32, f32),
        path_robot: PyReadonlyArray2<'_, f32>,
        costmap: PyReadonlyArray2<'_, u8>,
        ranges: PyReadonlyArray1<'_, f32>,
        angle_min: f32,
        angle_increment: f32,
        resolution: f32,
        robot_radius: f32,
    ) -> PyResult<(Command, Command, bool)> {
        let path = rows2(&path_robot, "path_robot")?;
        let c = costmap.as_array();
        if c.nrows() != c.ncols() {
            return Err(config_error(
                "costmap",
                format!(
                    "shape {:?}, expected a square (S, S) uint8 image",
                    c.shape()
                ),
            ));
        }
        let data: Vec<u8> = c.iter().copied().collect();
        let view = planners::CostmapView::new(&data, c.nrows(), resolution)
            .map_err(|e| to_py(e.into()))?;
        let scan = planners::Scan {
            ranges: ranges.as_slice()?,
            angle_min,
            angle_increment,
        };
        let a = self
            .inner
            .update([position.0, position.1], &path, &view, scan, robot_radius)
            .map_err(|e| to_py(e.into()))?;
        Ok((
            (a.safe[0], a.safe[1]),
            (a.backoff[0], a.backoff[1]),
            a.escalated,
        ))
    }
}
