//! `nav_core._core`: the thin PyO3 layer over the engine. It converts arguments, releases the
//! GIL around long calls and maps engine errors onto `nav_core.errors`. No logic lives here.

use std::sync::Arc;

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};

use engine::task::{reset_some, step_all};
use engine::{
    BatchWorld as EBatch, CostmapBuilder, CostmapConfig, EngineError, Grid, StaticMap as EStatic,
    World as EWorld, WorldConfig,
};
use engine::{NavTask, RewardKind, TaskConfig};
use nav_core_engine as engine;
use nav_core_planners as planners;

/// Raises the `nav_core.errors` class matching an engine error.
fn to_py(err: EngineError) -> PyErr {
    let (name, msg) = match &err {
        EngineError::Map(m) => ("MapError", m.clone()),
        EngineError::Planning(m) => ("PlanningError", m.clone()),
        EngineError::Config { field, message } => ("ConfigError", format!("{field}: {message}")),
    };
    Python::attach(|py| {
        let cls = py
            .import("nav_core.errors")
            .and_then(|m| m.getattr(name))
            .and_then(|c| c.cast_into::<PyType>().map_err(PyErr::from));
        match cls {
            Ok(cls) => PyErr::from_type(cls, msg),
            Err(_) => PyValueError::new_err(format!("{name}: {msg}")),
        }
    })
}

trait IntoPyResult<T> {
    fn py(self) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for Result<T, EngineError> {
    fn py(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}

fn config_error(field: &str, message: String) -> PyErr {
    to_py(EngineError::Config {
        field: field.into(),
        message,
    })
}

/// Reads `{dotted.name: number}` overrides into a validated config.
fn parse_config(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<WorldConfig> {
    let mut pairs = Vec::new();
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| config_error("config", format!("keys must be strings, got {k}")))?;
            let value: f64 = v
                .extract()
                .map_err(|_| config_error(&key, format!("expected a number, got {v}")))?;
            pairs.push((key, value));
        }
    }
    WorldConfig::default().with_overrides(&pairs).py()
}

/// Every config field and its default, as `{dotted.name: value}`.
#[pyfunction]
fn default_config(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    let cfg = WorldConfig::default().with_overrides(&[]).py()?;
    for (k, v) in cfg.fields() {
        d.set_item(k, v)?;
    }
    Ok(d)
}

/// Every task setting with its default, as the env's `task` overrides spell them (the
/// controller limits follow the default robot, as in an env).
#[pyfunction]
fn default_task_config(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let t = parse_task(None, &engine::RobotConfig::default())?;
    let d = PyDict::new(py);
    d.set_item("reward", "sparse")?;
    d.set_item("distance_reference", "footprint")?;
    d.set_item("backoff.mode", "away")?;
    for (k, v) in t.fields() {
        d.set_item(k, v)?;
    }
    Ok(d)
}

/// The static map shared by worlds: grid, colliders, planning costs, places.
#[pyclass(frozen, module = "nav_core._core")]
struct StaticMap {
    inner: Arc<EStatic>,
}

#[pymethods]
impl StaticMap {
    #[new]
    #[pyo3(signature = (obstacle, resolution, origin, places, config=None))]
    fn new(
        py: Python<'_>,
        obstacle: PyReadonlyArray2<'_, bool>,
        resolution: f32,
        origin: (f32, f32),
        places: Vec<(f32, f32)>,
        config: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let cfg = parse_config(config)?;
        let shape = obstacle.as_array().shape().to_vec();
        let mask: Vec<bool> = obstacle.as_array().iter().copied().collect();
        let places: Vec<[f32; 2]> = places.into_iter().map(|(x, y)| [x, y]).collect();
        let inner = py
            .detach(|| {
                Grid::new(shape[1], shape[0], resolution, [origin.0, origin.1], mask)
                    .and_then(|g| EStatic::new(g, places, &cfg))
            })
            .py()?;
        Ok(Self {
            inner: Arc::new(inner),
        })
    }

    /// Number of merged wall rectangles (static colliders).
    #[getter]
    fn n_colliders(&self) -> usize {
        self.inner.rects.len()
    }

    /// Merged wall rectangles as rows (x0, y0, x1, y1) [m].
    fn rectangles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let r = &self.inner.rects;
        let v: Vec<f32> = r.iter().flat_map(|q| [q.x0, q.y0, q.x1, q.y1]).collect();
        Array2::from_shape_vec((r.len(), 4), v)
            .expect("shape")
            .into_pyarray(py)
    }

    /// A* path from `start` to `goal` (world [m]) as an (N, 2) array, and its cost.
    fn plan<'py>(
        &self,
        py: Python<'py>,
        start: (f32, f32),
        goal: (f32, f32),
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, f32, usize)> {
        let inner = self.inner.clone();
        let path = py
            .detach(|| {
                inner.plan(
                    &mut engine::AStar::new(),
                    [start.0, start.1],
                    [goal.0, goal.1],
                    inner.snap_radius,
                )
            })
            .py()?;
        Ok((points_to_py(py, &path.points), path.cost, path.expansions))
    }

    /// A* paths of many routes at once, in parallel (and remembered for the episodes that
    /// drive them): `starts` and `goals` are (N, 2) arrays; one (M, 2) path or None (no path)
    /// per route.
    fn plan_routes<'py>(
        &self,
        py: Python<'py>,
        starts: PyReadonlyArray2<'py, f32>,
        goals: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Vec<Option<Bound<'py, PyArray2<f32>>>>> {
        let (s, g) = (rows2(&starts, "starts")?, rows2(&goals, "goals")?);
        if s.iter().chain(&g).flatten().any(|v| !v.is_finite()) {
            return Err(config_error(
                "plan_routes",
                "expected finite numbers".into(),
            ));
        }
        if s.len() != g.len() {
            return Err(config_error(
                "goals",
                format!(
                    "got {} starts and {} goals; expected as many of each",
                    s.len(),
                    g.len()
                ),
            ));
        }
        let routes: Vec<_> = s.into_iter().zip(g).collect();
        let inner = self.inner.clone();
        let paths = py.detach(|| inner.plan_routes(&routes));
        Ok(paths
            .into_iter()
            .map(|p| p.ok().map(|p| points_to_py(py, &p.points)))
            .collect())
    }

    /// Writes the remembered episode routes to `path` atomically; returns how many.
    /// OSError when the file cannot be written.
    fn save_routes(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<usize> {
        let inner = self.inner.clone();
        Ok(py.detach(|| inner.save_routes(&path))?)
    }

    /// Adds the routes of a file written by `save_routes` (same map and planner settings) to
    /// the route cache; returns how many the cache holds. OSError (errno EINVAL for a damaged,
    /// foreign or outdated file) leaves the cache unchanged.
    fn load_routes(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<usize> {
        let inner = self.inner.clone();
        Ok(py.detach(|| inner.load_routes(&path))?)
    }

    /// Distance [m] from a point to the nearest static obstacle.
    fn obstacle_distance(&self, x: f32, y: f32) -> f32 {
        self.inner.grid.obstacle_distance([x, y])
    }

    /// The robot planner's per-cell penalty (inf = impassable), (H, W).
    fn robot_costs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let c = &self.inner.robot_costs;
        Array2::from_shape_vec((c.height, c.width), c.penalty.clone())
            .expect("shape")
            .into_pyarray(py)
    }
}

fn points_to_py<'py>(py: Python<'py>, pts: &[[f32; 2]]) -> Bound<'py, PyArray2<f32>> {
    let v: Vec<f32> = pts.iter().flat_map(|p| [p[0], p[1]]).collect();
    Array2::from_shape_vec((pts.len(), 2), v)
        .expect("shape")
        .into_pyarray(py)
}

fn finite_pair(field: &str, p: (f32, f32)) -> PyResult<[f32; 2]> {
    if p.0.is_finite() && p.1.is_finite() {
        Ok([p.0, p.1])
    } else {
        Err(config_error(
            field,
            format!("got {p:?}, expected finite numbers"),
        ))
    }
}

/// One simulated hospital world.
#[pyclass(module = "nav_core._core")]
struct World {
    inner: EWorld,
}

#[pymethods]
impl World {
    #[new]
    #[pyo3(signature = (static_map, config=None, seed=0))]
    fn new(
        py: Python<'_>,
        static_map: &StaticMap,
        config: Option<&Bound<'_, PyDict>>,
        seed: u64,
    ) -> PyResult<Self> {
        let cfg = parse_config(config)?;
        let map = static_map.inner.clone();
        let inner = py.detach(|| EWorld::new(map, cfg, seed)).py()?;
        Ok(Self { inner })
    }

    #[pyo3(signature = (robot_pose, goal, seed=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        robot_pose: (f32, f32, f32),
        goal: (f32, f32),
        seed: Option<u64>,
    ) -> PyResult<()> {
        let w = &mut self.inner;
        py.detach(|| {
            w.reset(
                [robot_pose.0, robot_pose.1, robot_pose.2],
                [goal.0, goal.1],
                seed,
            )
        })
        .py()
    }

    fn step(&mut self, py: Python<'_>, v: f32, w: f32) -> PyResult<()> {
        let world = &mut self.inner;
        py.detach(|| world.step(v, w)).py()
    }

    fn scan<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, self.inner.scan())
    }

    fn costmap<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u8>> {
        let s = self.inner.costmap_size();
        Array2::from_shape_vec((s, s), self.inner.costmap().to_vec())
            .expect("shape")
            .into_pyarray(py)
    }

    fn robot_pose(&self) -> (f32, f32, f32) {
        let p = self.inner.robot_pose();
        (p[0], p[1], p[2])
    }

    fn robot_velocity(&self) -> (f32, f32) {
        let v = self.inner.robot_velocity();
        (v[0], v[1])
    }

    fn pedestrians<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let p = self.inner.pedestrians();
        let v: Vec<f32> = p.iter().flatten().copied().collect();
        Array2::from_shape_vec((p.len(), 4), v)
            .expect("shape")
            .into_pyarray(py)
    }

    fn min_obstacle_distance(&self) -> f32 {
        self.inner.min_obstacle_distance()
    }

    fn min_person_distance(&self) -> f32 {
        self.inner.min_person_distance()
    }

    #[getter]
    fn contact_wall(&self) -> bool {
        self.inner.contacts().wall
    }

    #[getter]
    fn contact_person(&self) -> bool {
        self.inner.contacts().person
    }

    #[getter]
    fn time(&self) -> f32 {
        self.inner.time()
    }

    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }

    #[getter]
    fn goal(&self) -> (f32, f32) {
        let g = self.inner.goal();
        (g[0], g[1])
    }

    /// (angle_min, angle_increment, range_max) of the lidar.
    fn scan_angles(&self) -> (f32, f32, f32) {
        let l = self.inner.config().lidar;
        (l.angle_min, l.angle_increment, l.range_max)
    }

    fn plan<'py>(
        &mut self,
        py: Python<'py>,
        start: (f32, f32),
        goal: (f32, f32),
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (s, g) = (finite_pair("start", start)?, finite_pair("goal", goal)?);
        let w = &mut self.inner;
        let path = py.detach(|| w.plan(s, g)).py()?;
        Ok(points_to_py(py, &path.points))
    }

    #[pyo3(signature = (index, position, velocity, goal=None, desired_speed=None))]
    fn set_pedestrian(
        &mut self,
        index: usize,
        position: (f32, f32),
        velocity: (f32, f32),
        goal: Option<(f32, f32)>,
        desired_speed: Option<f32>,
    ) -> PyResult<()> {
        self.inner
            .set_pedestrian(
                index,
                [position.0, position.1],
                [velocity.0, velocity.1],
                goal.map(|g| [g.0, g.1]),
                desired_speed,
            )
            .py()
    }

    fn desired_speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_vec(py, self.inner.desired_speeds())
    }
}

/// N worlds stepped together in one call, in parallel, with the GIL released.
#[pyclass(module = "nav_core._core")]
struct BatchWorld {
    inner: EBatch,
}

#[pymethods]
impl BatchWorld {
    #[new]
    #[pyo3(signature = (static_map, seeds, config=None))]
    fn new(
        py: Python<'_>,
        static_map: &StaticMap,
        seeds: Vec<u64>,
        config: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let cfg = parse_config(config)?;
        let map = static_map.inner.clone();
        let worlds = py
            .detach(|| {
                seeds
                    .iter()
                    .map(|&s| EWorld::new(map.clone(), cfg, s))
                    .collect::<Result<Vec<_>, _>>()
            })
            .py()?;
        Ok(Self {
            inner: EBatch::new(worlds),
        })
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    #[pyo3(signature = (index, robot_pose, goal, seed=None))]
    fn reset(
        &mut self,
        index: usize,
        robot_pose: (f32, f32, f32),
        goal: (f32, f32),
        seed: Option<u64>,
    ) -> PyResult<()> {
        let n = self.inner.len();
        let w = self
            .inner
            .worlds
            .get_mut(index)
            .ok_or_else(|| config_error("index", format!("{index} out of range 0..{n}")))?;
        w.reset(
            [robot_pose.0, robot_pose.1, robot_pose.2],
            [goal.0, goal.1],
            seed,
        )
        .py()
    }

    /// Steps every world; `actions` is (N, 2) float32 of (v, w).
    fn step(&mut self, py: Python<'_>, actions: PyReadonlyArray2<'_, f32>) -> PyResult<()> {
        let a = actions.as_array();
        if a.shape() != [self.inner.len(), 2] {
            return Err(config_error(
                "actions",
                format!("shape {:?}, expected ({}, 2)", a.shape(), self.inner.len()),
            ));
        }
        let acts: Vec<[f32; 2]> = a.rows().into_iter().map(|r| [r[0], r[1]]).collect();
        let b = &mut self.inner;
        py.detach(|| b.step(&acts)).py()
    }

    fn scans<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let n = self.inner.len();
        let beams = self.inner.worlds.first().map_or(0, |w| w.scan().len());
        let v: Vec<f32> = self
            .inner
            .worlds
            .iter()
            .flat_map(|w| w.scan().iter().copied())
            .collect();
        Array2::from_shape_vec((n, beams), v)
            .expect("shape")
            .into_pyarray(py)
    }

    fn costmaps<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<u8>> {
        let n = self.inner.len();
        let s = self.inner.worlds.first().map_or(0, |w| w.costmap_size());
        let v: Vec<u8> = self
            .inner
            .worlds
            .iter()
            .flat_map(|w| w.costmap().iter().copied())
            .collect();
        Array3::from_shape_vec((n, s, s), v)
            .expect("shape")
            .into_pyarray(py)
    }

    fn robot_poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let v: Vec<f32> = self
            .inner
            .worlds
            .iter()
            .flat_map(|w| w.robot_pose())
            .collect();
        Array2::from_shape_vec((self.inner.len(), 3), v)
            .expect("shape")
            .into_pyarray(py)
    }

    fn min_obstacle_distances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        let v: Vec<f32> = self
            .inner
            .worlds
            .iter()
            .map(|w| w.min_obstacle_distance())
            .collect();
        Array1::from_vec(v).into_pyarray(py)
    }
}

/// The egocentric costmap image (uint8, S x S, row 0 = front, col 0 = left) of a scan.
#[pyfunction]
#[pyo3(signature = (ranges, angle_min, angle_increment, *, size_m=6.0, resolution=0.1, robot_radius=0.25, footprint_padding=0.05, inflation_radius=0.6, cost_scaling=10.0))]
#[allow(clippy::too_many_arguments)]
fn costmap_from_scan<'py>(
    py: Python<'py>,
    ranges: PyReadonlyArray1<'_, f32>,
    angle_min: f32,
    angle_increment: f32,
    size_m: f32,
    resolution: f32,
    robot_radius: f32,
    footprint_padding: f32,
    inflation_radius: f32,
    cost_scaling: f32,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let cfg = CostmapConfig {
        size_m,
        resolution,
        inscribed_radius: robot_radius,
        footprint_padding,
        inflation_radius,
        cost_scaling,
    };
    let mut b = CostmapBuilder::new(cfg).py()?;
    let s = b.size();
    let mut out = vec![0u8; s * s];
    let r = ranges.as_slice()?;
    b.build(r, angle_min, angle_increment, &mut out);
    Ok(Array2::from_shape_vec((s, s), out)
        .expect("shape")
        .into_pyarray(py))
}

/// Index and point of the first path point >= `lookahead` m ahead of the point nearest `position`.
#[pyfunction]
#[pyo3(signature = (path, position, lookahead=2.0, from_index=0))]
fn waypoint_ahead(
    path: PyReadonlyArray2<'_, f32>,
    position: (f32, f32),
    lookahead: f32,
    from_index: usize,
) -> PyResult<(usize, (f32, f32))> {
    let a = path.as_array();
    if a.ncols() != 2 {
        return Err(config_error(
            "path",
            format!("shape {:?}, expected (N, 2)", a.shape()),
        ));
    }
    let pts: Vec<[f32; 2]> = a.rows().into_iter().map(|r| [r[0], r[1]]).collect();
    let (k, p) = engine::waypoint_ahead(&pts, [position.0, position.1], lookahead, from_index);
    Ok((k, (p[0], p[1])))
}

/// Reads task overrides: `reward` ("dense" | "sparse"), `distance_reference` ("footprint" |
/// "centre") and numeric `task.*`, `dwa.*`, `pure_pursuit.*`, `backoff.*`, `escalation.*` fields.
/// A string override that must be one of `options` (name, value); the error lists the names.
fn choice<T: Copy>(key: &str, v: &Bound<'_, PyAny>, options: &[(&str, T)]) -> PyResult<T> {
    let names = options
        .iter()
        .map(|(n, _)| format!("{n:?}"))
        .collect::<Vec<_>>()
        .join(" or ");
    let s: String = v
        .extract()
        .map_err(|_| config_error(key, format!("expected {names}, got {v}")))?;
    options
        .iter()
        .find(|(n, _)| *n == s)
        .map(|(_, x)| *x)
        .ok_or_else(|| config_error(key, format!("expected {names}, got {s:?}")))
}

fn parse_task(
    overrides: Option<&Bound<'_, PyDict>>,
    robot: &engine::RobotConfig,
) -> PyResult<TaskConfig> {
    let mut t = TaskConfig::default();
    // DWA samples the robot's own limits unless told otherwise.
    t.dwa.v_max = robot.v_max;
    t.dwa.w_max = robot.w_max;
    t.dwa.acc_v = robot.acc_v;
    t.dwa.acc_w = robot.acc_w;
    t.safety.pursuit.w_max = robot.w_max;
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| config_error("task", format!("keys must be strings, got {k}")))?;
            match key.as_str() {
                "reward" => {
                    t.reward = choice(
                        &key,
                        &v,
                        &[("dense", RewardKind::Dense), ("sparse", RewardKind::Sparse)],
                    )?;
                    continue;
                }
                "backoff.mode" => {
                    t.safety.backoff.mode = choice(
                        &key,
                        &v,
                        &[
                            ("away", planners::BackoffMode::Away),
                            ("reverse", planners::BackoffMode::Reverse),
                        ],
                    )?;
                    continue;
                }
                "distance_reference" => {
                    t.distance_reference = choice(
                        &key,
                        &v,
                        &[
                            ("footprint", engine::DistanceReference::Footprint),
                            ("centre", engine::DistanceReference::Centre),
                            ("center", engine::DistanceReference::Centre),
                        ],
                    )?;
                    continue;
                }
                _ => {}
            }
            let x: f64 = v
                .extract()
                .map_err(|_| config_error(&key, format!("expected a number, got {v}")))?;
            if t.fields().iter().any(|(name, _)| *name == key) {
                t.set(&key, x).py()?;
            } else {
                return Err(config_error(&key, "unknown task field; expected reward, distance_reference, backoff.mode or one of nav_core.default_task_config()'s keys (task.*, dwa.*, pure_pursuit.*, safety.*, backoff.*, escalation.*)".into()));
            }
        }
    }
    t.validate().py()?;
    Ok(t)
}

fn pairs_to_py<'py>(
    py: Python<'py>,
    v: impl Iterator<Item = [f32; 2]>,
    n: usize,
) -> Bound<'py, PyArray2<f32>> {
    let flat: Vec<f32> = v.flatten().collect();
    Array2::from_shape_vec((n, 2), flat)
        .expect("shape")
        .into_pyarray(py)
}

/// N navigation tasks (world + route + rewards + DWA/pure-pursuit/back-off references),
/// stepped together in Rust with the GIL released. The single env is a batch of one.
#[pyclass(module = "nav_core._core")]
struct BatchNavTask {
    tasks: Vec<NavTask>,
}

impl BatchNavTask {
    fn task(&self, i: usize) -> PyResult<&NavTask> {
        let n = self.tasks.len();
        self.tasks
            .get(i)
            .ok_or_else(|| config_error("index", format!("{i} out of range 0..{n}")))
    }
}

#[pymethods]
impl BatchNavTask {
    #[new]
    #[pyo3(signature = (static_map, seeds, config=None, task=None))]
    fn new(
        py: Python<'_>,
        static_map: &StaticMap,
        seeds: Vec<u64>,
        config: Option<&Bound<'_, PyDict>>,
        task: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let cfg = parse_config(config)?;
        let tcfg = parse_task(task, &cfg.robot)?;
        let map = static_map.inner.clone();
        let tasks = py
            .detach(|| {
                seeds
                    .iter()
                    .map(|&s| {
                        EWorld::new(map.clone(), cfg, s).and_then(|w| NavTask::new(w, tcfg.clone()))
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .py()?;
        Ok(Self { tasks })
    }

    fn __len__(&self) -> usize {
        self.tasks.len()
    }

    /// Resets worlds `indices` to routes `starts[k] = (x, y, theta)` -> `goals[k]`, seeded.
    #[pyo3(signature = (indices, starts, goals, seeds=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        indices: Vec<usize>,
        starts: PyReadonlyArray2<'_, f32>,
        goals: PyReadonlyArray2<'_, f32>,
        seeds: Option<Vec<u64>>,
    ) -> PyResult<()> {
        let (s, g) = (starts.as_array(), goals.as_array());
        let k = indices.len();
        if s.shape() != [k, 3]
            || g.shape() != [k, 2]
            || seeds.as_ref().is_some_and(|v| v.len() != k)
        {
            return Err(config_error(
                "reset",
                format!(
                    "expected starts ({k}, 3), goals ({k}, 2) and {k} seeds; got {:?}, {:?}",
                    s.shape(),
                    g.shape()
                ),
            ));
        }
        let resets: Vec<_> = (0..k)
            .map(|j| {
                (
                    indices[j],
                    [s[[j, 0]], s[[j, 1]], s[[j, 2]]],
                    [g[[j, 0]], g[[j, 1]]],
                    seeds.as_ref().map(|v| v[j]),
                )
            })
            .collect();
        let tasks = &mut self.tasks;
        py.detach(|| reset_some(tasks, &resets)).py()
    }

    /// Steps every world with `actions` (N, 2); returns the per-step arrays as a dict.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'_, f32>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let a = actions.as_array();
        let n = self.tasks.len();
        if a.shape() != [n, 2] {
            return Err(config_error(
                "actions",
                format!("shape {:?}, expected ({n}, 2)", a.shape()),
            ));
        }
        let acts: Vec<[f32; 2]> = a.rows().into_iter().map(|r| [r[0], r[1]]).collect();
        let tasks = &mut self.tasks;
        let infos = py.detach(|| step_all(tasks, &acts)).py()?;
        let d = PyDict::new(py);
        let f = |g: fn(&engine::StepInfo) -> f32| {
            Array1::from_iter(infos.iter().map(g)).into_pyarray(py)
        };
        let b = |g: fn(&engine::StepInfo) -> bool| {
            Array1::from_iter(infos.iter().map(g)).into_pyarray(py)
        };
        d.set_item("reward", f(|i| i.reward))?;
        d.set_item("r_collision", f(|i| i.r_collision))?;
        d.set_item("progress", f(|i| i.progress))?;
        d.set_item("min_obstacle_distance", f(|i| i.min_obstacle_distance))?;
        d.set_item("terminated", b(|i| i.terminated))?;
        d.set_item("truncated", b(|i| i.truncated))?;
        d.set_item("waypoint_reached", b(|i| i.waypoint_reached))?;
        d.set_item("critical", b(|i| i.critical))?;
        d.set_item("contact_wall", b(|i| i.contact_wall))?;
        d.set_item("contact_person", b(|i| i.contact_person))?;
        Ok(d)
    }

    /// Observations of every world: costmap (N, S, S) uint8, velocity (N, 2), waypoint (N, 2).
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.tasks.len();
        let s = self.tasks.first().map_or(0, |t| t.world.costmap_size());
        let mut img = Vec::with_capacity(n * s * s);
        for t in &self.tasks {
            img.extend_from_slice(t.world.costmap());
        }
        let d = PyDict::new(py);
        d.set_item(
            "costmap",
            Array3::from_shape_vec((n, s, s), img)
                .expect("shape")
                .into_pyarray(py),
        )?;
        d.set_item(
            "velocity",
            pairs_to_py(py, self.tasks.iter().map(|t| t.world.robot_velocity()), n),
        )?;
        d.set_item(
            "waypoint",
            pairs_to_py(py, self.tasks.iter().map(|t| t.waypoint_robot()), n),
        )?;
        Ok(d)
    }

    /// The reference actions for the current states and the footprint distances.
    fn references<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.tasks.len();
        let d = PyDict::new(py);
        d.set_item(
            "expert_action",
            pairs_to_py(py, self.tasks.iter().map(|t| t.expert_action()), n),
        )?;
        d.set_item(
            "safe_action",
            pairs_to_py(py, self.tasks.iter().map(|t| t.safe_action()), n),
        )?;
        d.set_item(
            "backoff_action",
            pairs_to_py(py, self.tasks.iter().map(|t| t.backoff_action()), n),
        )?;
        d.set_item(
            "min_obstacle_distance",
            Array1::from_iter(self.tasks.iter().map(|t| t.world.min_obstacle_distance()))
                .into_pyarray(py),
        )?;
        d.set_item(
            "min_person_distance",
            Array1::from_iter(self.tasks.iter().map(|t| t.world.min_person_distance()))
                .into_pyarray(py),
        )?;
        // The authors' distance: the lidar's nearest return, measured from the robot centre.
        d.set_item(
            "min_obstacle_distance_centre",
            Array1::from_iter(self.tasks.iter().map(|t| {
                t.world
                    .scan()
                    .iter()
                    .copied()
                    .filter(|r| r.is_finite() && *r > 0.0)
                    .fold(f32::INFINITY, f32::min)
            }))
            .into_pyarray(py),
        )?;
        d.set_item(
            "safe_escalated",
            Array1::from_iter(self.tasks.iter().map(|t| t.safe_escalated())).into_pyarray(py),
        )?;
        d.set_item(
            "expert_legal",
            Array1::from_iter(self.tasks.iter().map(|t| t.expert_legal())).into_pyarray(py),
        )?;
        let poses: Vec<f32> = self
            .tasks
            .iter()
            .flat_map(|t| t.world.robot_pose())
            .collect();
        d.set_item(
            "robot_pose",
            Array2::from_shape_vec((n, 3), poses)
                .expect("shape")
                .into_pyarray(py),
        )?;
        Ok(d)
    }

    /// Global path of world `i` (world frame).
    fn path<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray2<f32>>> {
        Ok(points_to_py(py, self.task(i)?.path()))
    }

    fn waypoint(&self, i: usize) -> PyResult<(f32, f32)> {
        let w = self.task(i)?.waypoint();
        Ok((w[0], w[1]))
    }

    fn goal(&self, i: usize) -> PyResult<(f32, f32)> {
        let g = self.task(i)?.goal();
        Ok((g[0], g[1]))
    }

    fn scan<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<f32>>> {
        Ok(PyArray1::from_slice(py, self.task(i)?.world.scan()))
    }

    fn pedestrians<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let p = self.task(i)?.world.pedestrians();
        let v: Vec<f32> = p.iter().flatten().copied().collect();
        Ok(Array2::from_shape_vec((p.len(), 4), v)
            .expect("shape")
            .into_pyarray(py))
    }

    fn robot_pose(&self, i: usize) -> PyResult<(f32, f32, f32)> {
        let p = self.task(i)?.world.robot_pose();
        Ok((p[0], p[1], p[2]))
    }

    fn scan_angles(&self) -> (f32, f32, f32) {
        let l = self
            .tasks
            .first()
            .map(|t| t.world.config().lidar)
            .unwrap_or_default();
        (l.angle_min, l.angle_increment, l.range_max)
    }
}

fn rows2(a: &PyReadonlyArray2<'_, f32>, field: &str) -> PyResult<Vec<[f32; 2]>> {
    let v = a.as_array();
    if v.ncols() != 2 {
        return Err(config_error(
            field,
            format!("shape {:?}, expected (N, 2)", v.shape()),
        ));
    }
    Ok(v.rows().into_iter().map(|r| [r[0], r[1]]).collect())
}

/// DWA (ROS dwa_local_planner semantics) on a robot-frame costmap: returns (v, w, legal).
#[pyfunction]
#[pyo3(signature = (costmap, path_robot, goal_robot, velocity, *, resolution=0.1, v_max=1.5, w_max=1.5, acc_v=2.5, acc_w=3.2, sim_time=1.7, v_samples=20, w_samples=40))]
#[allow(clippy::too_many_arguments)]
fn dwa_plan(
    py: Python<'_>,
    costmap: PyReadonlyArray2<'_, u8>,
    path_robot: PyReadonlyArray2<'_, f32>,
    goal_robot: (f32, f32),
    velocity: (f32, f32),
    resolution: f32,
    v_max: f32,
    w_max: f32,
    acc_v: f32,
    acc_w: f32,
    sim_time: f32,
    v_samples: usize,
    w_samples: usize,
) -> PyResult<(f32, f32, bool)> {
    let c = costmap.as_array();
    if c.nrows() != c.ncols() {
        return Err(to_py(EngineError::Map(format!(
            "costmap shape {:?}, expected a square (S, S) uint8 image",
            c.shape()
        ))));
    }
    let data: Vec<u8> = c.iter().copied().collect();
    let path = rows2(&path_robot, "path_robot")?;
    let cfg = planners::DwaConfig {
        v_max,
        w_max,
        acc_v,
        acc_w,
        sim_time,
        v_samples,
        w_samples,
        ..planners::DwaConfig::default()
    };
    let size = c.nrows();
    let r = py
        .detach(|| -> Result<planners::DwaResult, EngineError> {
            let view = planners::CostmapView::new(&data, size, resolution)?;
            Ok(planners::dwa_plan(
                &view,
                &path,
                [goal_robot.0, goal_robot.1],
                [velocity.0, velocity.1],
                &cfg,
            )?)
        })
        .py()?;
    Ok((r.v, r.w, r.legal))
}

/// Pure pursuit toward the path point `lookahead` ahead, at fixed `speed`: returns (v, w).
#[pyfunction]
#[pyo3(signature = (path_robot, lookahead=0.3, speed=0.5, w_max=1.5))]
fn pure_pursuit(
    path_robot: PyReadonlyArray2<'_, f32>,
    lookahead: f32,
    speed: f32,
    w_max: f32,
) -> PyResult<(f32, f32)> {
    let path = rows2(&path_robot, "path_robot")?;
    let cfg = planners::PurePursuitConfig {
        lookahead,
        speed,
        w_max,
        ..planners::PurePursuitConfig::default()
    };
    let a = planners::pure_pursuit(&path, &cfg).map_err(|e| to_py(e.into()))?;
    Ok((a[0], a[1]))
}

/// Back-off: move slowly away from close returns (backward or forward, steering away) when
/// the way is clear, else turn in place away or stop: returns (v, w).
#[pyfunction]
#[pyo3(signature = (ranges, angle_min, angle_increment, robot_radius=0.25, speed=0.15, rear_clearance=0.3))]
fn backoff(
    ranges: PyReadonlyArray1<'_, f32>,
    angle_min: f32,
    angle_increment: f32,
    robot_radius: f32,
    speed: f32,
    rear_clearance: f32,
) -> PyResult<(f32, f32)> {
    let cfg = planners::BackoffConfig {
        speed,
        rear_clearance,
        ..planners::BackoffConfig::default()
    };
    let a = planners::backoff(
        ranges.as_slice()?,
        angle_min,
        angle_increment,
        robot_radius,
        &cfg,
    )
    .map_err(|e| to_py(e.into()))?;
    Ok((a[0], a[1]))
}

/// A `(v, w)` command [m/s, rad/s].
type Command = (f32, f32);

/// The control step of the env's tasks, for a robot: from (scan, pose, velocity, global path)
/// to the costmap, the waypoint and the DWA, safe and back-off actions, with the same state
/// (path progress, waypoint, expert recovery, safe-layer memory) and the same settings
/// (`config`: engine overrides as `nav_core.default_config()`; `task`: the env's task overrides).
#[pyclass(name = "ControlStep", module = "nav_core._core")]
struct PyControlStep {
    inner: engine::ControlStep,
    costmap: CostmapBuilder,
    image: Vec<u8>,
    resolution: f32,
    robot_radius: f32,
}

#[pymethods]
impl PyControlStep {
    #[new]
    #[pyo3(signature = (config=None, task=None))]
    fn new(config: Option<&Bound<'_, PyDict>>, task: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let cfg = parse_config(config)?;
        let t = parse_task(task, &cfg.robot)?;
        let costmap = CostmapBuilder::new(cfg.costmap).py()?;
        let s = costmap.size();
        Ok(Self {
            inner: engine::ControlStep::new(t.control()).py()?,
            costmap,
            image: vec![0; s * s],
            resolution: cfg.costmap.resolution,
            robot_radius: cfg.robot.radius,
        })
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

    /// One control period: `ranges` [m] with `angle_min`, `angle_increment` [rad], `pose`
    /// (x, y, theta) in the path's frame, `velocity` (v, w). Returns a dict: `costmap` (S, S)
    /// uint8, `waypoint` and `waypoint_robot` (x, y) [m], `waypoint_reached`, `expert_action`,
    /// `expert_legal`, `safe_action`, `backoff_action`, `safe_escalated`,
    /// `min_obstacle_distance` (footprint distance to the nearest return [m]).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        ranges: PyReadonlyArray1<'_, f32>,
        angle_min: f32,
        angle_increment: f32,
        pose: (f32, f32, f32),
        velocity: (f32, f32),
    ) -> PyResult<Bound<'py, PyDict>> {
        for (what, v) in [
            ("pose.x", pose.0),
            ("pose.y", pose.1),
            ("pose.theta", pose.2),
            ("velocity.v", velocity.0),
            ("velocity.w", velocity.1),
            ("angle_min", angle_min),
            ("angle_increment", angle_increment),
        ] {
            if !v.is_finite() {
                return Err(config_error(what, format!("must be finite, got {v}")));
            }
        }
        let r = ranges.as_slice()?;
        self.costmap
            .build(r, angle_min, angle_increment, &mut self.image);
        let min_d = engine::scan_clearance(r, self.robot_radius);
        let pose3 = [pose.0, pose.1, pose.2];
        let size = self.costmap.size();
        let view = planners::CostmapView::new(&self.image, size, self.resolution)
            .map_err(|e| to_py(e.into()))?;
        let reached = self
            .inner
            .step(&engine::Sensing {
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
            })
            .py()?;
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
        d.set_item("min_obstacle_distance", min_d)?;
        Ok(d)
    }
}

/// The supervisor's safe and back-off actions with their memory (turn latch, escalation to a
/// detour): the same controller the env's tasks run, for a robot node.
#[pyclass(name = "SafetyController", module = "nav_core._core")]
struct SafetyController {
    inner: planners::SafetyController,
}

#[pymethods]
impl SafetyController {
    /// `overrides`: `pure_pursuit.*`, `backoff.*`, `escalation.*` fields as in the env's `task`.
    #[new]
    #[pyo3(signature = (overrides=None, *, w_max=1.5))]
    fn new(overrides: Option<&Bound<'_, PyDict>>, w_max: f32) -> PyResult<Self> {
        if let Some(d) = overrides {
            for k in d.keys() {
                let key: String = k.extract().unwrap_or_default();
                if !["pure_pursuit.", "backoff.", "escalation."]
                    .iter()
                    .any(|p| key.starts_with(p))
                {
                    return Err(config_error(
                        &key,
                        "unknown safety field; expected pure_pursuit.*, backoff.* or escalation.*"
                            .into(),
                    ));
                }
            }
        }
        let robot = engine::RobotConfig {
            w_max,
            ..engine::RobotConfig::default()
        };
        let t = parse_task(overrides, &robot)?;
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

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<StaticMap>()?;
    m.add_class::<World>()?;
    m.add_class::<BatchWorld>()?;
    m.add_class::<BatchNavTask>()?;
    m.add_class::<SafetyController>()?;
    m.add_class::<PyControlStep>()?;
    m.add_function(wrap_pyfunction!(dwa_plan, m)?)?;
    m.add_function(wrap_pyfunction!(pure_pursuit, m)?)?;
    m.add_function(wrap_pyfunction!(backoff, m)?)?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(default_task_config, m)?)?;
    m.add_function(wrap_pyfunction!(costmap_from_scan, m)?)?;
    m.add_function(wrap_pyfunction!(waypoint_ahead, m)?)?;
    Ok(())
}
