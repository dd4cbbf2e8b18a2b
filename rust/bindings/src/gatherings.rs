//! Conversations and queues at given spots from Python dicts (`nav_core.gatherings` writes
//! them): `{"conversations": [...], "queues": [...]}`.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use engine::{ConversationSpec, GroupConfig, QueueSpec};
use nav_core_engine as engine;

use crate::errors::{config_error, IntoPyResult};

const TOP_KEYS: [&str; 2] = ["conversations", "queues"];
const CONVERSATION_KEYS: [&str; 4] = ["centre", "size", "radius", "duration"];
const QUEUE_KEYS: [&str; 5] = ["head", "direction", "length", "spacing", "service_time"];

/// `item` as a dict whose keys are all in `keys`; errors name `path`.
fn dict_of<'a, 'py>(
    path: &str,
    item: &'a Bound<'py, PyAny>,
    keys: &[&str],
) -> PyResult<&'a Bound<'py, PyDict>> {
    let d = item.cast::<PyDict>().map_err(|_| {
        config_error(
            path,
            format!(
                "expected a mapping with keys {}, got {item}",
                keys.join(", ")
            ),
        )
    })?;
    for (k, _) in d.iter() {
        let key: String = k.extract().unwrap_or_else(|_| k.to_string());
        if !keys.contains(&key.as_str()) {
            return Err(config_error(
                &format!("{path}.{key}"),
                format!("unknown key; expected one of {}", keys.join(", ")),
            ));
        }
    }
    Ok(d)
}

/// The list under `key` (missing or None: empty).
fn list_of<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Vec<Bound<'py, PyAny>>> {
    match d.get_item(key)? {
        None => Ok(Vec::new()),
        Some(v) if v.is_none() => Ok(Vec::new()),
        Some(v) => v
            .extract()
            .map_err(|_| config_error(key, format!("expected a list of mappings, got {v}"))),
    }
}

/// Two numbers, from a tuple or a list (a YAML file gives lists).
fn pair(path: &str, v: &Bound<'_, PyAny>) -> PyResult<[f32; 2]> {
    let wrong = || config_error(path, format!("expected (x, y) [m], got {v}"));
    if let Ok(p) = v.extract::<(f32, f32)>() {
        return Ok([p.0, p.1]);
    }
    if v.is_instance_of::<pyo3::types::PyString>() {
        return Err(wrong());
    }
    match v.extract::<Vec<f32>>() {
        Ok(p) if p.len() == 2 => Ok([p[0], p[1]]),
        _ => Err(wrong()),
    }
}

fn number(path: &str, v: &Bound<'_, PyAny>) -> PyResult<f32> {
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(config_error(path, format!("expected a number, got {v}")));
    }
    v.extract::<f32>()
        .map_err(|_| config_error(path, format!("expected a number, got {v}")))
}

fn count(path: &str, v: &Bound<'_, PyAny>) -> PyResult<usize> {
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(config_error(path, format!("expected an integer, got {v}")));
    }
    v.extract::<usize>()
        .map_err(|_| config_error(path, format!("expected an integer >= 0, got {v}")))
}

/// `d[key]` read by `parse` (errors name `path.key`); an error saying `what` was expected
/// when absent.
fn required<T>(
    path: &str,
    d: &Bound<'_, PyDict>,
    key: &str,
    what: &str,
    parse: fn(&str, &Bound<'_, PyAny>) -> PyResult<T>,
) -> PyResult<T> {
    let v = d.get_item(key)?.ok_or_else(|| {
        config_error(
            &format!("{path}.{key}"),
            format!("missing; expected {what}"),
        )
    })?;
    parse(&format!("{path}.{key}"), &v)
}

/// `d[key]` read by `parse` (errors name `path.key`); None when absent or None.
fn optional<T>(
    path: &str,
    d: &Bound<'_, PyDict>,
    key: &str,
    parse: fn(&str, &Bound<'_, PyAny>) -> PyResult<T>,
) -> PyResult<Option<T>> {
    d.get_item(key)?
        .filter(|v| !v.is_none())
        .map(|v| parse(&format!("{path}.{key}"), &v))
        .transpose()
}

/// The conversations and queues of `items` (None: none), their numbers checked (the map is
/// the world's to check, [`engine::World::set_gatherings`]); a queue's `service_time`
/// defaults to `service_time` [s]. Errors name `conversations[k].key` / `queues[k].key`.
pub(crate) fn parse_gatherings(
    items: Option<&Bound<'_, PyAny>>,
    service_time: f32,
) -> PyResult<(Vec<ConversationSpec>, Vec<QueueSpec>)> {
    let Some(items) = items.filter(|v| !v.is_none()) else {
        return Ok((Vec::new(), Vec::new()));
    };
    let top = items.cast::<PyDict>().map_err(|_| {
        config_error(
            "gatherings",
            format!("expected a mapping with keys conversations, queues, got {items}"),
        )
    })?;
    for (k, _) in top.iter() {
        let key: String = k.extract().unwrap_or_else(|_| k.to_string());
        if !TOP_KEYS.contains(&key.as_str()) {
            return Err(config_error(
                &key,
                "unknown key; expected conversations, queues".into(),
            ));
        }
    }
    let mut conversations = Vec::new();
    for (k, item) in list_of(top, "conversations")?.iter().enumerate() {
        let path = format!("conversations[{k}]");
        let d = dict_of(&path, item, &CONVERSATION_KEYS)?;
        let spec = ConversationSpec {
            centre: required(&path, d, "centre", "(x, y) [m]", pair)?,
            size: required(&path, d, "size", "2 to 5 people", count)?,
            duration: optional(&path, d, "duration", number)?.unwrap_or(0.0),
            radius: optional(&path, d, "radius", number)?,
        };
        spec.validate(k).py()?;
        conversations.push(spec);
    }
    let mut queues = Vec::new();
    for (k, item) in list_of(top, "queues")?.iter().enumerate() {
        let path = format!("queues[{k}]");
        let d = dict_of(&path, item, &QUEUE_KEYS)?;
        let spec = QueueSpec {
            head: required(&path, d, "head", "(x, y) [m]", pair)?,
            direction: optional(&path, d, "direction", pair)?,
            length: required(&path, d, "length", "1 to 50 people", count)?,
            service_time: optional(&path, d, "service_time", number)?.unwrap_or(service_time),
            spacing: optional(&path, d, "spacing", number)?,
        };
        spec.validate(k).py()?;
        queues.push(spec);
    }
    Ok((conversations, queues))
}

/// The gatherings as the dict [`parse_gatherings`] reads (optional values written only when
/// set).
pub(crate) fn gatherings_to_py<'py>(
    py: Python<'py>,
    conversations: &[ConversationSpec],
    queues: &[QueueSpec],
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let cs = PyList::empty(py);
    for c in conversations {
        let d = PyDict::new(py);
        d.set_item("centre", (c.centre[0], c.centre[1]))?;
        d.set_item("size", c.size)?;
        if let Some(r) = c.radius {
            d.set_item("radius", r)?;
        }
        d.set_item("duration", c.duration)?;
        cs.append(d)?;
    }
    let qs = PyList::empty(py);
    for q in queues {
        let d = PyDict::new(py);
        d.set_item("head", (q.head[0], q.head[1]))?;
        if let Some(v) = q.direction {
            d.set_item("direction", (v[0], v[1]))?;
        }
        d.set_item("length", q.length)?;
        if let Some(s) = q.spacing {
            d.set_item("spacing", s)?;
        }
        d.set_item("service_time", q.service_time)?;
        qs.append(d)?;
    }
    out.set_item("conversations", cs)?;
    out.set_item("queues", qs)?;
    Ok(out)
}

/// Checks `gatherings` (the dict of `World.set_gatherings`) for keys, types and numbers, not
/// against a map (a world does that when they are set); a ConfigError naming the key.
#[pyfunction]
#[pyo3(signature = (gatherings))]
pub(crate) fn check_gatherings(gatherings: &Bound<'_, PyAny>) -> PyResult<()> {
    parse_gatherings(Some(gatherings), GroupConfig::default().service_time).map(|_| ())
}
