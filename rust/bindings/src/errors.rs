//! Engine errors as `nav_core.errors` exceptions.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyType;

use engine::EngineError;
use nav_core_engine as engine;

/// Raises the `nav_core.errors` class matching an engine error.
pub(crate) fn to_py(err: EngineError) -> PyErr {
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

pub(crate) trait IntoPyResult<T> {
    fn py(self) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for Result<T, EngineError> {
    fn py(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}

pub(crate) fn config_error(field: &str, message: String) -> PyErr {
    to_py(EngineError::Config {
        field: field.into(),
        message,
    })
}
