//! The static map shared by worlds: grid, colliders, planning costs, places, route cache.

use std::sync::Arc;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use engine::{Grid, StaticMap as EStatic};
use nav_core_engine as engine;

use crate::config::parse_config;
use crate::convert::{points_to_py, rows2};
use crate::errors::{config_error, IntoPyResult};

/// The static map shared by worlds: grid, colliders, planning costs, places.
#[pyclass(frozen, module = "nav_core._core")]
pub(crate) struct StaticMap {
    pub(crate) inner: Arc<EStatic>,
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

    /// Writes the remembered episode routes between the map's places to `path` atomically,
    /// checksummed; returns how many.
    /// OSError when the file cannot be written.
    fn save_routes(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<usize> {
        let inner = self.inner.clone();
        Ok(py.detach(|| inner.save_routes(&path))?)
    }

    /// Adds the routes of a file written by `save_routes` (same map and planner settings) to
    /// the route cache; returns how many the cache holds. OSError naming the file and the
    /// problem (a damaged, foreign or outdated file: checksum, version, costs, or a route that
    /// is not one of the map's) leaves the cache unchanged.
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
