//! World and task settings from Python dicts: defaults out, overrides in (by dotted name).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use engine::WorldConfig;
use engine::{RewardKind, TaskConfig};
use nav_core_engine as engine;
use nav_core_planners as planners;

use crate::errors::{config_error, IntoPyResult};

/// Reads `{dotted.name: number}` overrides into a validated config; `crowd.model` takes a
/// [`engine::CrowdModel::ALL`] name ("social_force" by default, "ttc", "orca").
pub(crate) fn parse_config(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<WorldConfig> {
    let mut pairs = Vec::new();
    let mut model = engine::CrowdModel::default();
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| config_error("config", format!("keys must be strings, got {k}")))?;
            if key == "crowd.model" {
                model = choice(&key, &v, engine::CrowdModel::ALL)?;
                continue;
            }
            let value: f64 = v
                .extract()
                .map_err(|_| config_error(&key, format!("expected a number, got {v}")))?;
            pairs.push((key, value));
        }
    }
    let mut cfg = WorldConfig::default();
    cfg.crowd.model = model;
    cfg.with_overrides(&pairs).py()
}

/// The pedestrian models by name: the choices of the world key `crowd.model`, in
/// [`engine::CrowdModel::ALL`] order (the first, "social_force", is the default).
#[pyfunction]
pub(crate) fn crowd_models() -> Vec<&'static str> {
    engine::CrowdModel::ALL
        .iter()
        .map(|(name, _)| *name)
        .collect()
}

/// The world settings `overrides` resolve to, as `{dotted.name: value}` (`default_config()`'s
/// keys): the defaults, the derived values and the overrides, checked as a world checks them
/// (a ConfigError naming the key); `crowd.model` is checked, not listed.
#[pyfunction]
#[pyo3(signature = (overrides=None))]
pub(crate) fn resolve_config<'py>(
    py: Python<'py>,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    world_dict(py, &parse_config(overrides)?)
}

/// Every config field and its default, as `{dotted.name: value}`.
#[pyfunction]
pub(crate) fn default_config(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    world_dict(py, &WorldConfig::default().with_overrides(&[]).py()?)
}

/// The engine's local planners by name: the choices of the task key `local_planner`, in
/// [`planners::PlannerKind::ALL`] order (the Python controller registry offers each one).
#[pyfunction]
pub(crate) fn local_planners() -> Vec<&'static str> {
    planners::PlannerKind::ALL
        .iter()
        .map(|(name, _)| *name)
        .collect()
}

/// Every task setting with its default, as the env's `task` overrides spell them (the
/// controller limits follow the default robot, as in an env).
#[pyfunction]
pub(crate) fn default_task_config(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    task_dict(py, &parse_task(None, &WorldConfig::default())?)
}

/// Every numeric setting, world and task, as `{dotted.name: {default, unit, description, min,
/// max, min_inclusive, max_inclusive, integer, scope, perturbation}}`: the engine's declaration
/// of each (min or max None = unbounded; `scope` "world" for `default_config()` keys, "task"
/// for `default_task_config()` ones; `perturbation` for `PerturbConfig::KEYS`).
#[pyfunction]
pub(crate) fn settings_schema(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let world = WorldConfig::default().with_overrides(&[]).py()?;
    let task = parse_task(None, &world)?;
    let out = PyDict::new(py);
    let scoped = world.settings().into_iter().map(|s| ("world", s));
    for (scope, s) in scoped.chain(task.settings().into_iter().map(|s| ("task", s))) {
        let d = PyDict::new(py);
        // Integers as Python ints (their bounds are their type's at most: they fit an i64).
        let number = |x: f64| -> PyResult<Bound<'_, PyAny>> {
            Ok(if s.integer {
                (x as i64).into_pyobject(py)?.into_any()
            } else {
                x.into_pyobject(py)?.into_any()
            })
        };
        d.set_item("default", number(s.value)?)?;
        d.set_item("unit", s.unit)?;
        d.set_item("description", s.description)?;
        d.set_item("min", s.bounds.min.map(number).transpose()?)?;
        d.set_item("max", s.bounds.max.map(number).transpose()?)?;
        d.set_item("min_inclusive", s.bounds.min_inclusive)?;
        d.set_item("max_inclusive", s.bounds.max_inclusive)?;
        d.set_item("integer", s.integer)?;
        d.set_item("scope", scope)?;
        // The real-robot perturbations, which an env may change per episode (randomisation).
        d.set_item(
            "perturbation",
            engine::PerturbConfig::KEYS.contains(&s.name),
        )?;
        out.set_item(s.name, d)?;
    }
    Ok(out)
}

/// `cfg`'s numeric fields as `{dotted.name: value}` (`nav_core.default_config()` keys).
pub(crate) fn world_dict<'py>(py: Python<'py>, cfg: &WorldConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in cfg.fields() {
        d.set_item(k, v)?;
    }
    Ok(d)
}

/// `t` as `{key: value}` (`nav_core.default_task_config()` keys, strings included).
pub(crate) fn task_dict<'py>(py: Python<'py>, t: &TaskConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let reward = match t.reward {
        RewardKind::Dense => "dense",
        RewardKind::Sparse => "sparse",
    };
    let reference = match t.distance_reference {
        engine::DistanceReference::Footprint => "footprint",
        engine::DistanceReference::Centre => "centre",
    };
    let mode = match t.safety.backoff.mode {
        planners::BackoffMode::Away => "away",
        planners::BackoffMode::Reverse => "reverse",
    };
    d.set_item("reward", reward)?;
    d.set_item("distance_reference", reference)?;
    d.set_item("backoff.mode", mode)?;
    d.set_item("local_planner", t.planner.kind.name())?;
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
/// "centre"), `local_planner` (a [`planners::PlannerKind::ALL`] name: the expert's planner)
/// and numeric `task.*`, `dwa.*`, `pure_pursuit.*`, `backoff.*`, `escalation.*` fields, over
/// the defaults for `world` (DWA and pure pursuit follow its robot unless given).
pub(crate) fn parse_task(
    overrides: Option<&Bound<'_, PyDict>>,
    world: &WorldConfig,
) -> PyResult<TaskConfig> {
    let mut t = TaskConfig::for_world(world);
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
                "local_planner" => {
                    t.planner.kind = choice(&key, &v, planners::PlannerKind::ALL)?;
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
                return Err(config_error(&key, "unknown task field; expected reward, distance_reference, backoff.mode, local_planner or one of nav_core.default_task_config()'s keys (task.*, dwa.*, pure_pursuit.*, safety.*, backoff.*, escalation.*, people_cost.*, social.*)".into()));
            }
        }
    }
    t.validate().py()?;
    Ok(t)
}
