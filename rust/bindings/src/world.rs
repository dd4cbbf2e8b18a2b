//! One world and a batch of worlds (physics, crowd, robot, sensors).

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use engine::{BatchWorld as EBatch, World as EWorld};
use nav_core_engine as engine;

use crate::config::parse_config;
use crate::convert::{finite_pair, points_to_py};
use crate::errors::{config_error, IntoPyResult};
use crate::gatherings::{gatherings_to_py, parse_gatherings};
use crate::scripts::{parse_scripts, scripts_to_py};
use crate::static_map::StaticMap;

/// One simulated hospital world.
#[pyclass(module = "nav_core._core")]
pub(crate) struct World {
    pub(crate) inner: EWorld,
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

    /// The pose the robot believes it has: the true pose plus the odometry drift and
    /// localisation jumps (`odometry.*`); the true pose when those are off.
    fn estimated_pose(&self) -> (f32, f32, f32) {
        let p = self.inner.estimated_pose();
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

    fn pedestrian_radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_vec(py, self.inner.pedestrian_radii())
    }

    fn pedestrian_kinds(&self) -> Vec<&'static str> {
        self.inner
            .pedestrian_kinds()
            .iter()
            .map(|k| k.name())
            .collect()
    }

    fn pedestrian_reactions(&self) -> Vec<&'static str> {
        self.inner
            .pedestrian_reactions()
            .iter()
            .map(|r| r.name())
            .collect()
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

    /// Scripted people from the next reset on (see `BatchNavTask.set_scripts`).
    fn set_scripts(&mut self, people: &Bound<'_, PyAny>) -> PyResult<()> {
        let scripts = parse_scripts(people)?;
        self.inner.set_scripts(scripts).py()
    }

    /// The scripts, as `set_scripts` takes them.
    fn scripts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        scripts_to_py(py, self.inner.scripts())
    }

    /// Conversations and queues at given spots from the next reset on, with people of their
    /// own after the crowd (see `BatchNavTask.set_gatherings`); None or empty lists: none.
    #[pyo3(signature = (gatherings=None))]
    fn set_gatherings(&mut self, gatherings: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let service_time = self.inner.config().crowd.groups.service_time;
        let (c, q) = parse_gatherings(gatherings, service_time)?;
        self.inner.set_gatherings(c, q).py()
    }

    /// The gatherings, as `set_gatherings` takes them, with what the world filled in.
    fn gatherings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (c, q) = self.inner.gatherings();
        gatherings_to_py(py, c, q)
    }

    /// Conversations standing now: (centre (x, y), member pedestrian indices).
    fn conversations(&self) -> Vec<((f32, f32), Vec<usize>)> {
        self.inner
            .conversations()
            .into_iter()
            .map(|(c, m)| ((c[0], c[1]), m))
            .collect()
    }

    /// The queues: each one's pedestrian indices in line, the head first.
    fn queues(&self) -> Vec<Vec<usize>> {
        self.inner.queues()
    }

    /// Every queue event since the reset: (time [s], queue, person, served).
    fn queue_events(&self) -> Vec<(f32, usize, usize, bool)> {
        self.inner
            .queue_events()
            .iter()
            .map(|e| (e.time, e.queue, e.person, e.served))
            .collect()
    }

    /// Which way each pedestrian faces [rad].
    fn pedestrian_headings<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_vec(py, self.inner.pedestrian_headings())
    }
}

/// N worlds stepped together in one call, in parallel, with the GIL released.
#[pyclass(module = "nav_core._core")]
pub(crate) struct BatchWorld {
    pub(crate) inner: EBatch,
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
