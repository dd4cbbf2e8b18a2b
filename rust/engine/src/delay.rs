//! Actuation-delay compensation, a Smith-predictor step (docs/robustness.md, "Delay
//! compensation").
//!
//! With an actuation delay of k control periods a command given now applies only after the
//! k commands still in flight. A controller that decides for the state it senses decides for
//! a state the robot has left by the time its command acts: the dynamic window opens round a
//! velocity the drive no longer has, the safe action turns toward a heading already passed,
//! the supervisor judges a clearance that the commands in flight still change. The control
//! step then decides for the **predicted** state instead: the pose and drive velocity after
//! playing the commands in flight through the drive's acceleration limits
//! ([`predict_motion`]), and the scan as seen from that pose ([`scan_from`]: every return
//! moved into the predicted robot frame), from which the costmap and the clearance are built
//! as from a measured scan. With nothing in flight the prediction is the state itself.

use crate::world::{wrap_angle, RobotConfig};

/// Pose and drive velocity after the commands `in_flight` (oldest first) have each applied for
/// one control `period`, starting from `pose` (x, y, theta) and the drive velocity `drive`
/// (v, w), with the world's drive model: per substep the drive moves toward the command by at
/// most the acceleration limits, the robot moves along its heading at the drive's speed, then
/// turns. The commands are clipped to the velocity limits as the world clips them. Not
/// modelled: `actuation.lag`, velocity noise and slip, contacts.
pub fn predict_motion(
    pose: [f32; 3],
    drive: [f32; 2],
    in_flight: &[[f32; 2]],
    robot: &RobotConfig,
    period: f32,
    substeps: u32,
) -> ([f32; 3], [f32; 2]) {
    let [mut x, mut y, mut th] = pose;
    let mut d = drive;
    let sub = substeps.max(1);
    let dt = period / sub as f32;
    for cmd in in_flight {
        let target = [
            cmd[0].clamp(robot.v_min, robot.v_max),
            cmd[1].clamp(-robot.w_max, robot.w_max),
        ];
        for _ in 0..sub {
            d[0] += (target[0] - d[0]).clamp(-robot.acc_v * dt, robot.acc_v * dt);
            d[1] += (target[1] - d[1]).clamp(-robot.acc_w * dt, robot.acc_w * dt);
            let (s, c) = th.sin_cos();
            x += d[0] * c * dt;
            y += d[0] * s * dt;
            th = wrap_angle(th + d[1] * dt);
        }
    }
    ([x, y, th], d)
}

/// `to`, a pose in the frame of `from`'s pose: (x forward, y left, heading change).
pub fn relative_pose(from: [f32; 3], to: [f32; 3]) -> [f32; 3] {
    let (s, c) = from[2].sin_cos();
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    [
        c * dx + s * dy,
        -s * dx + c * dy,
        wrap_angle(to[2] - from[2]),
    ]
}

/// Consecutive returns closer together than this [m] belong to one surface: the beams between
/// them in the moved scan read the surface (moving toward a wall spreads its returns over more
/// beams, which would otherwise read "no return" in between).
const SURFACE_GAP: f32 = 0.15;

/// The scan `ranges` (beam `i` at `angle_min + i * angle_increment`, robot frame) as seen from
/// `offset` (a pose in that frame, [`relative_pose`]), in the same beam geometry, into `out`:
/// each finite return moved into the new frame and binned to its nearest beam (the nearest
/// return wins); the beams between two neighbouring returns of one surface read that surface
/// (points on the segment between them, rounded to their nearest beam: a beam may read the
/// segment a little nearer than its own return, never farther); a beam without a return reads
/// `+inf`. Non-finite readings (no
/// return, dropout) are left out. A scan over the full circle wraps round.
pub fn scan_from(
    ranges: &[f32],
    angle_min: f32,
    angle_increment: f32,
    offset: [f32; 3],
    out: &mut Vec<f32>,
) {
    let n = ranges.len();
    out.clear();
    out.resize(n, f32::INFINITY);
    if n == 0 || angle_increment <= 0.0 {
        return;
    }
    let full = n as f32 * angle_increment >= std::f32::consts::TAU - 0.5 * angle_increment;
    let (s, c) = offset[2].sin_cos();
    // (fractional beam index, range, x, y) of each moved return; None where there is none.
    let moved = |i: usize| -> Option<(f32, f32, f32, f32)> {
        let r = ranges[i];
        if !r.is_finite() {
            return None;
        }
        let a = angle_min + i as f32 * angle_increment;
        let (px, py) = (r * a.cos() - offset[0], r * a.sin() - offset[1]);
        let (qx, qy) = (c * px + s * py, -s * px + c * py);
        let mut at = (qy.atan2(qx) - angle_min) / angle_increment;
        if full {
            at = at.rem_euclid(n as f32);
        }
        Some((at, qx.hypot(qy), qx, qy))
    };
    let put = |at: f32, range: f32, out: &mut Vec<f32>| {
        let mut k = at.round() as i64;
        if full {
            k = k.rem_euclid(n as i64);
        }
        if (0..n as i64).contains(&k) {
            let cell = &mut out[k as usize];
            *cell = cell.min(range);
        }
    };
    let mut prev: Option<(f32, f32, f32, f32)> = None;
    let count = if full { n + 1 } else { n };
    for j in 0..count {
        let cur = moved(j % n);
        if let Some((at, r, x, y)) = cur {
            put(at, r, out);
            if let Some((at0, r0, x0, y0)) = prev {
                if (x - x0).hypot(y - y0) < SURFACE_GAP {
                    let mut span = at - at0;
                    if full {
                        // the short way round
                        span = (span + n as f32 / 2.0).rem_euclid(n as f32) - n as f32 / 2.0;
                    }
                    let steps = span.abs().floor() as usize;
                    for m in 1..=steps {
                        let t = m as f32 / (steps + 1) as f32;
                        // the point on the segment, re-measured (not the ranges' mean)
                        let (ix, iy) = (x0 + t * (x - x0), y0 + t * (y - y0));
                        put(at0 + t * span, ix.hypot(iy), out);
                    }
                    let _ = r0;
                }
            }
        }
        prev = cur;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> RobotConfig {
        RobotConfig::default()
    }

    #[test]
    fn nothing_in_flight_predicts_the_state_itself() {
        let (p, d) = predict_motion([1.0, 2.0, 0.5], [0.3, -0.2], &[], &robot(), 0.1, 10);
        assert_eq!(p, [1.0, 2.0, 0.5]);
        assert_eq!(d, [0.3, -0.2]);
    }

    #[test]
    fn a_held_speed_moves_straight_ahead() {
        let (p, d) = predict_motion(
            [0.0, 0.0, 0.0],
            [1.0, 0.0],
            &[[1.0, 0.0]; 2],
            &robot(),
            0.1,
            10,
        );
        assert!(
            (p[0] - 0.2).abs() < 1e-5 && p[1].abs() < 1e-6 && p[2] == 0.0,
            "{p:?}"
        );
        assert_eq!(d, [1.0, 0.0]);
    }

    #[test]
    fn the_scan_from_where_the_robot_stands_is_the_scan() {
        let n = 720;
        let inc = std::f32::consts::TAU / n as f32;
        let ranges: Vec<f32> = (0..n)
            .map(|i| 2.0 + 0.5 * ((i as f32) * 0.01).sin())
            .collect();
        let mut out = Vec::new();
        scan_from(&ranges, -std::f32::consts::PI, inc, [0.0; 3], &mut out);
        // A beam reads its own return, or the surface between it and a neighbour's where that
        // is nearer (the fill between returns of one surface rounds to the neighbouring beams):
        // never farther than its return, and nearer by at most half the step to a neighbour.
        for (i, (a, b)) in ranges.iter().zip(&out).enumerate() {
            let step = (ranges[(i + 1) % n] - a)
                .abs()
                .max((ranges[(i + n - 1) % n] - a).abs());
            assert!(
                *b <= a + 1e-5 && a - b <= 0.5 * step + 1e-4,
                "beam {i}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn a_wall_ahead_comes_closer_by_the_distance_moved() {
        // A wall 1 m ahead (x = 1), seen from 0.3 m closer: 0.7 m ahead, and no beam toward it
        // reads "no return" although its returns spread over more beams.
        let n = 720;
        let inc = std::f32::consts::TAU / n as f32;
        let amin = -std::f32::consts::PI;
        let ranges: Vec<f32> = (0..n)
            .map(|i| {
                let a = amin + i as f32 * inc;
                if a.cos() > 0.3 {
                    1.0 / a.cos()
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        let mut out = Vec::new();
        scan_from(&ranges, amin, inc, [0.3, 0.0, 0.0], &mut out);
        for (i, r) in out.iter().enumerate() {
            let a = amin + i as f32 * inc;
            if a.cos() > 0.6 {
                let want = 0.7 / a.cos();
                assert!((r - want).abs() < 0.01, "beam {i} at {a}: {r} vs {want}");
            }
        }
    }
}
