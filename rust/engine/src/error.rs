//! The one error type of the engine; the bindings map each variant onto a Python exception.

use thiserror::Error;

/// Everything that can go wrong in the engine, by kind.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EngineError {
    /// A map (grid, resolution, origin) is malformed.
    #[error("map error: {0}")]
    Map(String),
    /// No path exists, or a start/goal is outside the map or inside an obstacle.
    #[error("planning error: {0}")]
    Planning(String),
    /// A configuration value is out of range.
    #[error("config error: {field}: {message}")]
    Config {
        /// The offending field, e.g. `lidar.n_beams`.
        field: String,
        /// What was wrong and what would be right.
        message: String,
    },
}

/// Shorthand for engine results.
pub type Result<T> = std::result::Result<T, EngineError>;

/// Builds a [`EngineError::Config`].
pub(crate) fn config_error(field: &str, message: impl Into<String>) -> EngineError {
    EngineError::Config {
        field: field.to_string(),
        message: message.into(),
    }
}

/// Checks `lo <= value <= hi` (and finiteness) for a config field.
pub(crate) fn check_range(field: &str, value: f32, lo: f32, hi: f32) -> Result<()> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(config_error(
            field,
            format!("got {value}, expected a finite number in [{lo}, {hi}]"),
        ))
    }
}

impl From<nav_core_planners::PlannerError> for EngineError {
    fn from(e: nav_core_planners::PlannerError) -> Self {
        use nav_core_planners::PlannerError as P;
        match e {
            P::InvalidConfig { field, .. } => EngineError::Config {
                field: field.to_string(),
                message: e.to_string(),
            },
            P::CostmapShape { .. } | P::CostmapResolution(_) | P::CostmapEmpty => {
                EngineError::Map(e.to_string())
            }
            _ => EngineError::Planning(e.to_string()),
        }
    }
}
