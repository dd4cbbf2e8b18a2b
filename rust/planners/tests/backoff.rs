//! Back-off decisions on synthetic 720-beam scans.
use nav_core_planners::{backoff, BackoffConfig};
use std::f32::consts::PI;

const N: usize = 720;
const INC: f32 = 2.0 * PI / N as f32;
const R: f32 = 0.25;

fn empty() -> Vec<f32> {
    vec![f32::INFINITY; N]
}

/// Beam index closest to `angle` (angle_min = -pi).
fn beam(angle: f32) -> usize {
    (((angle + PI) / INC).round() as usize) % N
}

/// Sets every beam within `half` of `angle` to `range`.
fn set(scan: &mut [f32], angle: f32, half: f32, range: f32) {
    let k = (half / INC).round() as isize;
    let b = beam(angle) as isize;
    for i in -k..=k {
        scan[(b + i).rem_euclid(N as isize) as usize] = range;
    }
}

fn decide(scan: &[f32]) -> [f32; 2] {
    backoff(scan, -PI, INC, R, &BackoffConfig::default()).unwrap()
}

#[test]
fn reverses_when_the_rear_is_clear() {
    let mut scan = empty();
    set(&mut scan, 0.0, 0.3, 0.3); // the obstacle that made the situation critical, in front
    set(&mut scan, PI, 0.6, 1.0); // a wall 1 m behind: beyond 0.25 + 0.3
    let [v, w] = decide(&scan);
    assert_eq!(v, -0.15);
    assert!(w.abs() < 1e-4, "straight back: w = {w}");
    assert_eq!(decide(&empty()), [-0.15, 0.0]);
}

#[test]
fn does_not_reverse_into_an_obstacle_behind() {
    let mut scan = empty();
    set(&mut scan, 0.3, 0.1, 0.35); // nearest return: front-left
    set(&mut scan, PI, 0.2, 0.45); // wall behind, within 0.55 m
    let [v, w] = decide(&scan);
    assert_eq!(v, 0.0);
    assert!(
        w < 0.0,
        "front should swing right, away from the left obstacle: w = {w}"
    );
    // Mirror: nearest on the right turns left.
    let mut scan = empty();
    set(&mut scan, -0.3, 0.1, 0.35);
    set(&mut scan, PI, 0.2, 0.45);
    assert!(decide(&scan)[1] > 0.0);
}

#[test]
fn a_close_return_beside_the_rear_blocks_even_outside_the_sector() {
    // Front-left at 0.3 m pushes the robot back; 120° (behind-left, outside the ±30° rear
    // sector) at 0.28 m lies inside the swept strip and blocks reversing.
    let mut scan = empty();
    set(&mut scan, 0.2, 0.1, 0.3);
    scan[beam(120f32.to_radians())] = 0.28;
    assert_eq!(decide(&scan)[0], 0.0);
    // Alone, the return behind-left pushes the robot forward, away from it.
    let mut scan = empty();
    scan[beam(120f32.to_radians())] = 0.28;
    let [v, w] = decide(&scan);
    assert_eq!(v, 0.15);
    assert!(w < 0.0, "travel turns right, away from the left: w = {w}");
}

#[test]
fn moves_away_from_an_obstacle_beside_it_not_along_it() {
    // A return square on the left: reverse, the rear swinging right (front turning left), so
    // that the travel direction leaves the obstacle behind; mirrored on the right.
    let mut scan = empty();
    scan[beam(90f32.to_radians())] = 0.3;
    let [v, w] = decide(&scan);
    assert_eq!(v, -0.15);
    assert!(w > 0.0, "w = {w}");
    let mut scan = empty();
    scan[beam(-90f32.to_radians())] = 0.3;
    let [v, w] = decide(&scan);
    assert_eq!(v, -0.15);
    assert!(w < 0.0, "w = {w}");
}

/// Footprint distance to a point obstacle after following `cmd` for `t` seconds (unicycle).
fn distance_after(cmd: [f32; 2], obstacle: [f32; 2], t: f32) -> f32 {
    let (mut x, mut y, mut th) = (0.0f32, 0.0f32, 0.0f32);
    for _ in 0..(t / 0.01) as usize {
        x += cmd[0] * th.cos() * 0.01;
        y += cmd[0] * th.sin() * 0.01;
        th += cmd[1] * 0.01;
    }
    (obstacle[0] - x).hypot(obstacle[1] - y) - R
}

#[test]
fn clearance_grows_for_an_obstacle_in_any_direction() {
    // One close return at each of 24 bearings: the command (held for 1 s) increases clearance.
    for k in 0..24 {
        let a = -PI + (k as f32 + 0.5) * 2.0 * PI / 24.0;
        let mut scan = empty();
        let b = beam(a);
        scan[b] = 0.45;
        let a = -PI + b as f32 * INC;
        let cmd = decide(&scan);
        let after = distance_after(cmd, [0.45 * a.cos(), 0.45 * a.sin()], 1.0);
        assert!(
            after > 0.2 + 0.05,
            "bearing {a:.2}: cmd {cmd:?} -> {after:.3} m"
        );
    }
}

#[test]
fn stops_when_already_touching_and_the_rear_is_blocked() {
    let mut scan = empty();
    set(&mut scan, PI, 0.3, 0.4);
    set(&mut scan, 0.5, 0.05, 0.2);
    assert_eq!(decide(&scan), [0.0, 0.0]);
}

#[test]
fn nan_inf_and_zero_ranges_are_no_returns() {
    let mut scan = empty();
    set(&mut scan, PI, 0.6, f32::NAN);
    set(&mut scan, PI / 2.0, 0.2, 0.0);
    set(&mut scan, -PI / 2.0, 0.2, -1.0);
    assert_eq!(decide(&scan), [-0.15, 0.0]);
    // But a real return among the NaNs still counts: one behind sends the robot forward.
    scan[beam(PI)] = 0.4;
    assert_eq!(decide(&scan)[0], 0.15);
}

#[test]
fn bad_parameters_are_errors() {
    let scan = empty();
    assert!(backoff(&scan, f32::NAN, INC, R, &BackoffConfig::default()).is_err());
    assert!(backoff(&scan, -PI, INC, 0.0, &BackoffConfig::default()).is_err());
    let cfg = BackoffConfig {
        speed: -0.1,
        ..BackoffConfig::default()
    };
    let msg = backoff(&scan, -PI, INC, R, &cfg).unwrap_err().to_string();
    assert!(msg.contains("`speed`"), "{msg}");
}

/// A straight wall parallel to the robot's heading, `gap` [m] from its left side.
fn wall_on_the_left(gap: f32) -> Vec<f32> {
    let y = R + gap;
    (0..N)
        .map(|i| {
            let a = -PI + i as f32 * INC;
            if a.sin() > 1e-3 {
                y / a.sin()
            } else {
                f32::INFINITY
            }
        })
        .collect()
}

#[test]
fn a_wall_grazing_the_side_blocks_reversing() {
    // A narrow rear sector, so that only the side margin can see the wall.
    let cfg = BackoffConfig {
        rear_half_angle: PI / 9.0,
        ..BackoffConfig::default()
    };
    let decide = |scan: &[f32], cfg: &BackoffConfig| backoff(scan, -PI, INC, R, cfg).unwrap();
    // 1 cm from the side: reversing at the slightest angle would scrape it, so turn instead.
    let [v, w] = decide(&wall_on_the_left(0.01), &cfg);
    assert_eq!(v, 0.0);
    assert!(
        w < 0.0,
        "front should swing right, away from the wall: w = {w}"
    );
    // Without the margin it reverses, arcing off the wall (rear to the right).
    let no_margin = BackoffConfig {
        side_margin: 0.0,
        ..cfg.clone()
    };
    let [v, w] = decide(&wall_on_the_left(0.01), &no_margin);
    assert_eq!(v, -0.15);
    assert!(w > 0.0, "w = {w}");
    // 10 cm away (beyond the 5 cm side margin): reversing is fine.
    assert_eq!(decide(&wall_on_the_left(0.10), &cfg)[0], -0.15);
}

#[test]
fn reverse_mode_backs_straight_off_whatever_is_close() {
    // A return square on the left: "away" would arc off it; Reverse goes straight back.
    let cfg = BackoffConfig {
        mode: nav_core_planners::BackoffMode::Reverse,
        ..BackoffConfig::default()
    };
    let mut scan = empty();
    scan[beam(90f32.to_radians())] = 0.3;
    assert_eq!(backoff(&scan, -PI, INC, R, &cfg).unwrap(), [-0.15, 0.0]);
    // One behind: Reverse does not drive forward; the rear is blocked, so it turns in place.
    let mut scan = empty();
    scan[beam(PI)] = 0.4;
    let [v, w] = backoff(&scan, -PI, INC, R, &cfg).unwrap();
    assert_eq!(v, 0.0);
    assert!(w != 0.0);
}
