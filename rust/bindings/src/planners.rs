//! The planners as plain functions: costmap from a scan, waypoint, DWA, pure pursuit, back-off.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use engine::{CostmapBuilder, CostmapConfig, EngineError};
use nav_core_engine as engine;
use nav_core_planners as planners;

use crate::convert::rows2;
use crate::errors::{config_error, to_py, IntoPyResult};

/// The egocentric costmap image (uint8, S x S, row 0 = front, col 0 = left) of a scan.
#[pyfunction]
#[pyo3(signature = (ranges, angle_min, angle_increment, *, size_m=6.0, resolution=0.1, robot_radius=0.25, footprint_padding=0.05, inflation_radius=0.6, cost_scaling=10.0))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn costmap_from_scan<'py>(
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
pub(crate) fn waypoint_ahead(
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

/// DWA (ROS dwa_local_planner semantics) on a robot-frame costmap: returns (v, w, legal).
/// The limits left None are the default robot's (`robot.v_max`, `robot.w_max`, ...).
#[pyfunction]
#[pyo3(signature = (costmap, path_robot, goal_robot, velocity, *, resolution=0.1, v_max=None, w_max=None, acc_v=None, acc_w=None, sim_time=1.7, v_samples=20, w_samples=40))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn dwa_plan(
    py: Python<'_>,
    costmap: PyReadonlyArray2<'_, u8>,
    path_robot: PyReadonlyArray2<'_, f32>,
    goal_robot: (f32, f32),
    velocity: (f32, f32),
    resolution: f32,
    v_max: Option<f32>,
    w_max: Option<f32>,
    acc_v: Option<f32>,
    acc_w: Option<f32>,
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
    let robot = engine::RobotConfig::default();
    let cfg = planners::DwaConfig {
        v_max: v_max.unwrap_or(robot.v_max),
        w_max: w_max.unwrap_or(robot.w_max),
        acc_v: acc_v.unwrap_or(robot.acc_v),
        acc_w: acc_w.unwrap_or(robot.acc_w),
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
/// `w_max` None: the default robot's `robot.w_max`.
#[pyfunction]
#[pyo3(signature = (path_robot, lookahead=0.3, speed=0.5, w_max=None))]
pub(crate) fn pure_pursuit(
    path_robot: PyReadonlyArray2<'_, f32>,
    lookahead: f32,
    speed: f32,
    w_max: Option<f32>,
) -> PyResult<(f32, f32)> {
    let path = rows2(&path_robot, "path_robot")?;
    let cfg = planners::PurePursuitConfig {
        lookahead,
        speed,
        w_max: w_max.unwrap_or(engine::RobotConfig::default().w_max),
        ..planners::PurePursuitConfig::default()
    };
    let a = planners::pure_pursuit(&path, &cfg).map_err(|e| to_py(e.into()))?;
    Ok((a[0], a[1]))
}

/// Footprint clearance [m] to the nearest lidar return while following (v, w) for `horizon`
/// seconds (the least over the arc; `inf` with no return): what the action-aware supervisor
/// compares with the clearance now.
#[pyfunction]
#[pyo3(signature = (ranges, angle_min, angle_increment, command, robot_radius=0.25, horizon=0.3))]
pub(crate) fn command_clearance(
    ranges: PyReadonlyArray1<'_, f32>,
    angle_min: f32,
    angle_increment: f32,
    command: (f32, f32),
    robot_radius: f32,
    horizon: f32,
) -> PyResult<f32> {
    let r = ranges.as_slice()?;
    crate::control::check_scan_geometry(r.len(), angle_min, angle_increment)?;
    let scan = planners::Scan {
        ranges: r,
        angle_min,
        angle_increment,
    };
    planners::command_clearance(scan, robot_radius, [command.0, command.1], horizon)
        .map_err(|e| to_py(e.into()))
}

/// Back-off: move slowly away from close returns (backward or forward, steering away) when
/// the way is clear, else turn in place away or stop: returns (v, w).
#[pyfunction]
#[pyo3(signature = (ranges, angle_min, angle_increment, robot_radius=0.25, speed=0.15, rear_clearance=0.3))]
pub(crate) fn backoff(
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
