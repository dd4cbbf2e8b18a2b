//! `nav_core._core`: the thin PyO3 layer over the engine. It converts arguments, releases the
//! GIL around long calls and maps engine errors onto `nav_core.errors`. No logic lives here.

mod config;
mod control;
mod convert;
mod errors;
mod gatherings;
mod planners;
mod scripts;
mod static_map;
mod task;
mod tracking;
mod world;

use pyo3::prelude::*;

use config::{
    crowd_models, default_config, default_task_config, local_planners, resolve_config,
    settings_schema,
};
use control::{PyControlStep, SafetyController};
use planners::{
    backoff, command_clearance, costmap_from_scan, dwa_plan, pure_pursuit, waypoint_ahead,
};
use static_map::StaticMap;
use task::BatchNavTask;
use tracking::PyPeopleTracker;
use world::{BatchWorld, World};

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<StaticMap>()?;
    m.add_class::<World>()?;
    m.add_class::<BatchWorld>()?;
    m.add_class::<BatchNavTask>()?;
    m.add_class::<SafetyController>()?;
    m.add_class::<PyControlStep>()?;
    m.add_class::<PyPeopleTracker>()?;
    m.add_function(wrap_pyfunction!(dwa_plan, m)?)?;
    m.add_function(wrap_pyfunction!(pure_pursuit, m)?)?;
    m.add_function(wrap_pyfunction!(backoff, m)?)?;
    m.add_function(wrap_pyfunction!(command_clearance, m)?)?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(resolve_config, m)?)?;
    m.add_function(wrap_pyfunction!(default_task_config, m)?)?;
    m.add_function(wrap_pyfunction!(settings_schema, m)?)?;
    m.add_function(wrap_pyfunction!(local_planners, m)?)?;
    m.add_function(wrap_pyfunction!(crowd_models, m)?)?;
    m.add_function(wrap_pyfunction!(gatherings::check_gatherings, m)?)?;
    m.add_function(wrap_pyfunction!(costmap_from_scan, m)?)?;
    m.add_function(wrap_pyfunction!(waypoint_ahead, m)?)?;
    // The one bound of the supervisor's command_horizon [s] (nav_core.supervisor reads it).
    m.add(
        "COMMAND_HORIZON_RANGE",
        nav_core_planners::COMMAND_HORIZON_RANGE,
    )?;
    Ok(())
}
