//! The one error type of the planners.

use thiserror::Error;

/// Why a planner refused its input. Every message names what was wrong and what would be right.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlannerError {
    /// A configuration field is out of its valid range.
    #[error("invalid planner config: `{field}` = {value} but it must be {expected}")]
    InvalidConfig {
        /// Name of the offending field, as spelled in the config struct.
        field: &'static str,
        /// The value that was given.
        value: f64,
        /// The valid range, in words (e.g. "finite and > 0 \[s\]").
        expected: &'static str,
    },
    /// The costmap view does not describe a square image.
    #[error(
        "invalid costmap: data has {len} bytes but size {size} needs size * size = {expected} \
         (a square uint8 image, row-major)"
    )]
    CostmapShape {
        /// Length of the data slice.
        len: usize,
        /// Side length that was given.
        size: usize,
        /// `size * size`.
        expected: usize,
    },
    /// The costmap resolution is not a positive finite number.
    #[error("invalid costmap: resolution = {0} m/cell but it must be finite and > 0")]
    CostmapResolution(f32),
    /// The costmap has no cells.
    #[error("invalid costmap: size is 0; it must be >= 1 cell per side")]
    CostmapEmpty,
    /// A path was empty where at least one point is needed.
    #[error("empty path: {0} needs at least one [x, y] point in the robot frame")]
    EmptyPath(&'static str),
    /// An input value (path point, goal, velocity, scan parameter) is NaN or infinite.
    #[error("non-finite input: {what} = {value} but it must be a finite number")]
    NonFinite {
        /// Which input, e.g. `"path[3].x"`.
        what: String,
        /// The value given.
        value: f32,
    },
}

/// Checks that `value` is finite and lies in `[lo, hi]`; `expected` describes that range.
pub(crate) fn check_range(
    field: &'static str,
    value: f32,
    lo: f32,
    hi: f32,
    expected: &'static str,
) -> Result<(), PlannerError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(PlannerError::InvalidConfig {
            field,
            value: f64::from(value),
            expected,
        })
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn check_positive(
    field: &'static str,
    value: f32,
    expected: &'static str,
) -> Result<(), PlannerError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PlannerError::InvalidConfig {
            field,
            value: f64::from(value),
            expected,
        })
    }
}

/// Checks that a point is finite; `what` names it in the error.
pub(crate) fn check_point(what: &str, p: [f32; 2]) -> Result<(), PlannerError> {
    for (axis, v) in ["x", "y"].iter().zip(p) {
        if !v.is_finite() {
            return Err(PlannerError::NonFinite {
                what: format!("{what}.{axis}"),
                value: v,
            });
        }
    }
    Ok(())
}
