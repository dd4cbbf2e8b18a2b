//! Batched navigation tasks: what the gymnasium envs step.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use engine::task::{reset_some, step_all};
use engine::NavTask;
use engine::World as EWorld;
use nav_core_engine as engine;

use crate::config::{parse_config, parse_task, task_dict, world_dict};
use crate::convert::{pairs_to_py, points_to_py};
use crate::errors::{config_error, IntoPyResult};
use crate::gatherings::{gatherings_to_py, parse_gatherings};
use crate::scripts::{parse_scripts, scripts_to_py};
use crate::static_map::StaticMap;

/// N navigation tasks (world + route + rewards + DWA/pure-pursuit/back-off references),
/// stepped together in Rust with the GIL released. The single env is a batch of one.
/// Rows of `references()["people"]`: the nearest people the lidar sees, padded with inf rows
/// (not NaN: a NaN never equals itself, and the info of two identical steps must compare equal).
pub(crate) const PEOPLE_ROWS: usize = 8;

/// The people-aware supervisor's input (`info["people"]`) from `seen` (robot frame): the
/// [`PEOPLE_ROWS`] nearest (centre distance), rows (x, y, vx, vy), padded with inf rows. The
/// env's references and a robot's control step both build it here.
pub(crate) fn supervisor_people(mut seen: Vec<engine::PersonState>) -> [[f32; 4]; PEOPLE_ROWS] {
    seen.sort_by(|a, b| {
        let da = a.position[0].hypot(a.position[1]);
        let db = b.position[0].hypot(b.position[1]);
        da.total_cmp(&db)
    });
    let mut rows = [[f32::INFINITY; 4]; PEOPLE_ROWS];
    for (row, p) in rows.iter_mut().zip(&seen) {
        *row = [p.position[0], p.position[1], p.velocity[0], p.velocity[1]];
    }
    rows
}

#[pyclass(module = "nav_core._core")]
pub(crate) struct BatchNavTask {
    pub(crate) tasks: Vec<NavTask>,
}

impl BatchNavTask {
    fn task(&self, i: usize) -> PyResult<&NavTask> {
        let n = self.tasks.len();
        self.tasks
            .get(i)
            .ok_or_else(|| config_error("index", format!("{i} out of range 0..{n}")))
    }

    fn task_mut(&mut self, i: usize) -> PyResult<&mut NavTask> {
        let n = self.tasks.len();
        self.tasks
            .get_mut(i)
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
        let tcfg = parse_task(task, &cfg)?;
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

    /// Scripted people of world `index` from its next reset on (pedestrians `0..len(people)`;
    /// the crowd's `crowd.n_pedestrians` follow): dicts with `start` (x, y) and optionally
    /// `waypoints` [(x, y) or (x, y, wait)], `speed`, `delay`, `end` ("stop", "wander",
    /// "loop"), `group`, `ignore_robot`. An empty list removes them.
    fn set_scripts(&mut self, index: usize, people: &Bound<'_, PyAny>) -> PyResult<()> {
        let scripts = parse_scripts(people)?;
        self.task_mut(index)?.world.set_scripts(scripts).py()
    }

    /// Conversations and queues at given spots in world `index` from its next reset on, each
    /// with people of its own (appended after the crowd): `{"conversations": [{"centre": (x, y),
    /// "size": 2..5, "radius": m (optional), "duration": s (0: for good)}], "queues":
    /// [{"head": (x, y), "direction": (dx, dy) (optional: the freest line), "length": 1..50,
    /// "spacing": m (optional), "service_time": s (optional)}]}`, checked against the map;
    /// None or empty lists remove them.
    #[pyo3(signature = (index, gatherings=None))]
    fn set_gatherings(
        &mut self,
        index: usize,
        gatherings: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let world = &mut self.task_mut(index)?.world;
        let service_time = world.config().crowd.groups.service_time;
        let (c, q) = parse_gatherings(gatherings, service_time)?;
        world.set_gatherings(c, q).py()
    }

    /// The gatherings of world `index`, as [`BatchNavTask::set_gatherings`] takes them, with
    /// what the world filled in (radius, direction, spacing, service time).
    fn gatherings<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyDict>> {
        let (c, q) = self.task(index)?.world.gatherings();
        gatherings_to_py(py, c, q)
    }

    /// The perturbations of world `index` from its next reset on (domain randomisation,
    /// docs/robustness.md): `{dotted.name: number}` over `actuation.*`, `odometry.*`,
    /// `lidar.dropout*` and `timing.jitter`; keys not given are off.
    fn set_perturbations(&mut self, index: usize, settings: &Bound<'_, PyDict>) -> PyResult<()> {
        let mut pairs = Vec::new();
        for (k, v) in settings.iter() {
            let key: String = k.extract().map_err(|_| {
                config_error("perturbations", format!("keys must be strings, got {k}"))
            })?;
            let value: f64 = v
                .extract()
                .map_err(|_| config_error(&key, format!("expected a number, got {v}")))?;
            pairs.push((key, value));
        }
        self.task_mut(index)?
            .world
            .set_perturbation_settings(&pairs)
            .py()
    }

    /// The pose world `i`'s robot believes it has (x, y, theta): its true pose plus the
    /// odometry drift (`odometry.*`); the frame its waypoints are followed in.
    fn estimated_pose(&self, i: usize) -> PyResult<(f32, f32, f32)> {
        let p = self.task(i)?.world.estimated_pose();
        Ok((p[0], p[1], p[2]))
    }

    /// The scripts of world `index`, as [`BatchNavTask::set_scripts`] takes them.
    fn scripts<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyList>> {
        scripts_to_py(py, self.task(index)?.world.scripts())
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
        d.set_item("r_social", f(|i| i.r_social))?;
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
        // What a robot measures, and what the supervisor decides on in the env and on the robot.
        d.set_item(
            "scan_clearance",
            Array1::from_iter(self.tasks.iter().map(|t| t.scan_clearance())).into_pyarray(py),
        )?;
        d.set_item(
            "safe_escalated",
            Array1::from_iter(self.tasks.iter().map(|t| t.safe_escalated())).into_pyarray(py),
        )?;
        d.set_item(
            "expert_legal",
            Array1::from_iter(self.tasks.iter().map(|t| t.expert_legal())).into_pyarray(py),
        )?;
        // The people-aware supervisor's input: the nearest people the lidar sees, robot frame.
        let mut people = Array3::from_elem((n, PEOPLE_ROWS, 4), f32::INFINITY);
        for (i, t) in self.tasks.iter().enumerate() {
            for (k, row) in supervisor_people(t.people()).into_iter().enumerate() {
                for (j, x) in row.into_iter().enumerate() {
                    people[[i, k, j]] = x;
                }
            }
        }
        d.set_item("people", people.into_pyarray(py))?;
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

    /// World `i`'s people its expert's layers and `references()["people"]` are built from,
    /// in the world frame: rows (x, y, vx, vy, radius) (what `ControlStep.step(people=...)`
    /// takes to decide as this task does).
    fn people_seen<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let seen = self.task(i)?.people_seen();
        let v: Vec<f32> = seen
            .iter()
            .flat_map(|p| {
                [
                    p.position[0],
                    p.position[1],
                    p.velocity[0],
                    p.velocity[1],
                    p.radius,
                ]
            })
            .collect();
        Ok(Array2::from_shape_vec((seen.len(), 5), v)
            .expect("shape")
            .into_pyarray(py))
    }

    fn pedestrian_radii<'py>(
        &self,
        py: Python<'py>,
        i: usize,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        Ok(PyArray1::from_vec(
            py,
            self.task(i)?.world.pedestrian_radii(),
        ))
    }

    fn robot_pose(&self, i: usize) -> PyResult<(f32, f32, f32)> {
        let p = self.task(i)?.world.robot_pose();
        Ok((p[0], p[1], p[2]))
    }

    /// Per world, the footprint clearance [m] to the nearest return of its current scan while
    /// following its row of `commands` (N, 2) for `horizon` seconds.
    fn command_clearance<'py>(
        &self,
        py: Python<'py>,
        commands: PyReadonlyArray2<'_, f32>,
        horizon: f32,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let c = commands.as_array();
        let n = self.tasks.len();
        if c.shape() != [n, 2] {
            return Err(config_error(
                "commands",
                format!(
                    "shape {:?}; expected ({n}, 2): one (v, w) per world",
                    c.shape()
                ),
            ));
        }
        let out: Vec<f32> = self
            .tasks
            .iter()
            .zip(c.rows())
            .map(|(t, r)| t.command_clearance([r[0], r[1]], horizon))
            .collect::<Result<_, _>>()
            .py()?;
        Ok(Array1::from(out).into_pyarray(py))
    }

    /// Every engine setting the worlds run with, resolved (defaults, derived values and the
    /// overrides), as `nav_core.default_config()` spells them: what the env's spaces and
    /// control period are read from.
    fn world_config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        world_dict(py, self.task(0)?.world.config())
    }

    /// Every task setting, resolved, as `nav_core.default_task_config()` spells them.
    fn task_config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        task_dict(py, self.task(0)?.config())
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
