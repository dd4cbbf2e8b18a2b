//! Back-off: the supervisor's answer to a critical situation (an obstacle closer than 0.3 m).
//!
//! Reverse slowly, straight, when the rear is clear; otherwise turn in place so that the front
//! swings away from the nearest obstacle; stop when the footprint already touches something.

use crate::error::{check_positive, check_range, PlannerError};
use std::f32::consts::PI;

/// Parameters of the back-off manoeuvre.
#[derive(Debug, Clone, PartialEq)]
pub struct BackoffConfig {
    /// Reverse speed \[m/s\] (the command is `v = -speed`). Default 0.15.
    pub speed: f32,
    /// Free distance needed behind the footprint \[m\]. Default 0.3.
    pub rear_clearance: f32,
    /// Half-width of the rear sector around the back \[rad\]. Default 30° (pi / 6).
    pub rear_half_angle: f32,
    /// Angular speed of the turn in place \[rad/s\]. Default 0.5.
    pub turn_rate: f32,
    /// Reversing also counts as blocked by returns this close beside the swept strip \[m\]
    /// (the costmap's footprint padding): a robot reversing while almost parallel to a wall a
    /// centimetre from its side would otherwise graze it. Default 0.05.
    pub side_margin: f32,
}

impl Default for BackoffConfig {
    fn default() -> Self {
        Self {
            speed: 0.15,
            rear_clearance: 0.3,
            rear_half_angle: PI / 6.0,
            turn_rate: 0.5,
            side_margin: 0.05,
        }
    }
}

impl BackoffConfig {
    /// Checks every field; the error names the field and its valid range.
    pub fn validate(&self) -> Result<(), PlannerError> {
        check_positive("speed", self.speed, "finite and > 0 [m/s]")?;
        check_range(
            "rear_clearance",
            self.rear_clearance,
            0.0,
            f32::MAX,
            "finite and >= 0 [m]",
        )?;
        check_range(
            "rear_half_angle",
            self.rear_half_angle,
            0.0,
            PI,
            "in [0, pi] [rad]",
        )?;
        check_positive("turn_rate", self.turn_rate, "finite and > 0 [rad/s]")?;
        check_range("side_margin", self.side_margin, 0.0, 1.0, "in [0, 1] [m]")
    }
}

/// The back-off command `[v, w]` \[m/s, rad/s\] from a LaserScan (lidar at the robot centre).
///
/// * `ranges` \[m\]: `inf`, NaN, zero and negative values are "no return" and ignored.
/// * `angle_min`, `angle_increment` \[rad\]: beam `i` points at `angle_min + i * angle_increment`
///   (0 = forward, counter-clockwise).
/// * `robot_radius` \[m\]: the circular footprint.
///
/// The rear is blocked when a return lies in the rear sector (`±rear_half_angle` around the
/// back) closer than `robot_radius + rear_clearance`, or when one lies in the strip the footprint
/// (widened by `side_margin`) sweeps while reversing `rear_clearance` (which catches close
/// returns outside the sector, and walls grazing the side).
/// Rear clear: `[-speed, 0]`. Rear blocked: `[0, ∓turn_rate]`, turning the front away from the
/// side of the nearest return; `[0, 0]` when that return is within `robot_radius` (touching).
pub fn backoff(
    ranges: &[f32],
    angle_min: f32,
    angle_increment: f32,
    robot_radius: f32,
    cfg: &BackoffConfig,
) -> Result<[f32; 2], PlannerError> {
    cfg.validate()?;
    for (what, v) in [
        ("angle_min", angle_min),
        ("angle_increment", angle_increment),
    ] {
        if !v.is_finite() {
            return Err(PlannerError::NonFinite {
                what: what.into(),
                value: v,
            });
        }
    }
    check_positive("robot_radius", robot_radius, "finite and > 0 [m]")?;
    let r = robot_radius;
    let sector_range = r + cfg.rear_clearance;
    // |angle from the back| <= half angle  <=>  cos(a - pi) = -cos(a) >= cos(half angle).
    let cos_half = cfg.rear_half_angle.cos();
    let mut rear_blocked = false;
    let mut nearest: Option<(f32, f32)> = None; // (range, sin of its angle)
                                                // Beam directions by rotating one increment at a time, re-anchored every 64 beams.
    let (si, ci) = angle_increment.sin_cos();
    let (mut sa, mut ca) = (0.0f32, 1.0f32);
    for (i, &range) in ranges.iter().enumerate() {
        if i % 64 == 0 {
            (sa, ca) = (angle_min + i as f32 * angle_increment).sin_cos();
        } else {
            (sa, ca) = (sa * ci + ca * si, ca * ci - sa * si);
        }
        if !(range.is_finite() && range > 0.0) {
            continue;
        }
        if nearest.is_none_or(|(d, _)| range < d) {
            nearest = Some((range, sa));
        }
        let in_sector = -ca >= cos_half && range < sector_range;
        let (px, py) = (range * ca, range * sa);
        let wide = r + cfg.side_margin;
        let in_strip = px < 0.0
            && py.abs() < wide
            && -px - (wide * wide - py * py).sqrt() < cfg.rear_clearance;
        rear_blocked |= in_sector || in_strip;
    }
    match nearest {
        _ if !rear_blocked => Ok([-cfg.speed, 0.0]),
        Some((d, _)) if d <= r => Ok([0.0, 0.0]),
        Some((_, side)) => Ok([
            0.0,
            if side > 0.0 {
                -cfg.turn_rate
            } else {
                cfg.turn_rate
            },
        ]),
        None => Ok([-cfg.speed, 0.0]),
    }
}
