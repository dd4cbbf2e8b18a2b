//! World and task settings from Python dicts: defaults out, overrides in (by dotted name).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use engine::WorldConfig;
use engine::{RewardKind, TaskConfig};
use nav_core_engine as engine;
use nav_core_planners as planners;

use crate::errors::{config_error, IntoPyResult};

/// Reads `{dotted.name: number}` overrides into a validated config.
pub(crate) fn parse_config(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<WorldConfig> {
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
pub(crate) fn default_config(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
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
pub(crate) fn default_task_config(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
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

/// A string override that must be one of `options` (name, value); the error lists the names.
pub(crate) fn choice<T: Copy>(
    key: &str,
    v: &Bound<'_, PyAny>,
    options: &[(&str, T)],
) -> PyResult<T> {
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

/// Reads task overrides: `reward` ("dense" | "sparse"), `distance_reference` ("footprint" |
/// "centre") and numeric `task.*`, `dwa.*`, `pure_pursuit.*`, `backoff.*`, `escalation.*` fields.
pub(crate) fn parse_task(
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
