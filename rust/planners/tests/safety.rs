//! The safety controller: escalation to a detour, the back-off turn latch, the clearance guard.
use nav_core_planners::{CostmapView, SafetyConfig, SafetyController, Scan, INSCRIBED, LETHAL};
use std::f32::consts::PI;

const N: usize = 720;
const INC: f32 = 2.0 * PI / N as f32;
const R: f32 = 0.25;
const SIZE: usize = 60; // 6 m at 0.1 m
const RES: f32 = 0.1;

/// A costmap with a lethal disc of radius `r` at robot-frame `centre`, inscribed around it.
fn costmap_with_disc(centre: [f32; 2], r: f32) -> Vec<u8> {
    let mut data = vec![0u8; SIZE * SIZE];
    let view = CostmapView::new(&data, SIZE, RES).unwrap();
    let mut cells = Vec::new();
    for row in 0..SIZE {
        for col in 0..SIZE {
            let p = view.cell_center(row, col);
            let d = (p[0] - centre[0]).hypot(p[1] - centre[1]) - r;
            cells.push(if d <= 0.0 {
                LETHAL
            } else if d <= R {
                INSCRIBED
            } else if d <= 0.6 {
                (252.0 * (-10.0 * (d - R)).exp()) as u8
            } else {
                0
            });
        }
    }
    data.copy_from_slice(&cells);
    data
}

/// A scan of a disc of radius `r` at robot-frame `centre` (exact ray-circle intersection).
fn scan_of_disc(centre: [f32; 2], r: f32) -> Vec<f32> {
    (0..N)
        .map(|i| {
            let a = -PI + i as f32 * INC;
            let (s, c) = a.sin_cos();
            let along = centre[0] * c + centre[1] * s;
            let perp2 = centre[0].powi(2) + centre[1].powi(2) - along * along;
            if along > 0.0 && perp2 <= r * r {
                along - (r * r - perp2).sqrt()
            } else {
                f32::INFINITY
            }
        })
        .collect()
}

/// A scan of a wall across the whole front, `distance` [m] ahead of the lidar.
fn wall_ahead(distance: f32) -> Vec<f32> {
    (0..N)
        .map(|i| {
            let a = -PI + i as f32 * INC;
            if a.cos() > 0.05 {
                (distance / a.cos()).min(10.0)
            } else {
                f32::INFINITY
            }
        })
        .collect()
}

fn straight_path(len: f32) -> Vec<[f32; 2]> {
    (1..=(len / 0.1) as usize)
        .map(|i| [i as f32 * 0.1, 0.0])
        .collect()
}

fn scan(ranges: &[f32]) -> Scan<'_> {
    Scan {
        ranges,
        angle_min: -PI,
        angle_increment: INC,
    }
}

#[test]
fn escalates_after_the_stuck_window_and_detours_round_the_blocker() {
    // A person-sized obstacle 1.2 m ahead, right on the path; the robot does not move.
    let (centre, r) = ([1.2, 0.0], 0.25);
    let map = costmap_with_disc(centre, r);
    let view = CostmapView::new(&map, SIZE, RES).unwrap();
    let ranges = scan_of_disc(centre, r);
    let path = straight_path(2.8);
    let mut ctl = SafetyController::new(SafetyConfig::default()).unwrap();
    let window = ctl.config().escalation.stuck_steps as usize;
    let mut first_escalated = None;
    for k in 0..window + 5 {
        let a = ctl
            .update([0.0, 0.0], &path, &view, scan(&ranges), R)
            .unwrap();
        if a.escalated && first_escalated.is_none() {
            first_escalated = Some(k);
            // The detour leaves the path sideways: it steers, the plain pursuit would not.
            assert!(a.safe[1].abs() > 0.05, "detour command {:?}", a.safe);
        }
    }
    // The window fills on steps 0..window-1; the next step sees no movement over it.
    assert_eq!(first_escalated, Some(window), "escalation step");
    // Moving (0.1 m per step) never escalates.
    ctl.reset();
    for k in 0..3 * window {
        let a = ctl
            .update([0.1 * k as f32, 0.0], &path, &view, scan(&ranges), R)
            .unwrap();
        assert!(!a.escalated, "escalated while moving at step {k}");
    }
}

#[test]
fn the_safe_action_keeps_clear_instead_of_driving_at_a_wall() {
    // A wall 0.4 m ahead across the whole front (footprint 0.15 m from it), path straight on.
    let ranges = wall_ahead(0.4);
    let map = vec![0u8; SIZE * SIZE];
    let view = CostmapView::new(&map, SIZE, RES).unwrap();
    let mut ctl = SafetyController::new(SafetyConfig::default()).unwrap();
    let a = ctl
        .update([0.0, 0.0], &straight_path(2.0), &view, scan(&ranges), R)
        .unwrap();
    // Straight on would close in on the wall: no forward arc keeps clear, so it turns in place.
    assert_eq!(a.safe[0], 0.0, "{:?}", a.safe);
    assert!(a.safe[1] != 0.0);
}

#[test]
fn a_back_off_turn_keeps_its_direction() {
    // Blocked behind and in front-left: the back-off turns in place (front swinging right).
    let mut ranges = vec![f32::INFINITY; N];
    let beam = |a: f32| (((a + PI) / INC).round() as usize) % N;
    for k in -20i32..=20 {
        ranges[(beam(PI) as i32 + k).rem_euclid(N as i32) as usize] = 0.45;
    }
    for k in -10i32..=10 {
        ranges[(beam(0.3) as i32 + k).rem_euclid(N as i32) as usize] = 0.35;
    }
    let map = vec![0u8; SIZE * SIZE];
    let view = CostmapView::new(&map, SIZE, RES).unwrap();
    let mut ctl = SafetyController::new(SafetyConfig::default()).unwrap();
    let path = straight_path(2.0);
    let first = ctl
        .update([0.0, 0.0], &path, &view, scan(&ranges), R)
        .unwrap();
    assert_eq!(first.backoff[0], 0.0);
    assert!(first.backoff[1] < 0.0, "{:?}", first.backoff);
    // The same obstacle now on the front-right (as after turning): a stateless back-off would
    // turn back left; the controller keeps turning right.
    let mut mirrored = vec![f32::INFINITY; N];
    for (i, &r) in ranges.iter().enumerate() {
        mirrored[(N - i) % N] = r;
    }
    let second = ctl
        .update([0.0, 0.0], &path, &view, scan(&mirrored), R)
        .unwrap();
    assert!(second.backoff[1] < 0.0, "{:?}", second.backoff);
}

#[test]
fn bad_inputs_are_errors() {
    let map = vec![0u8; SIZE * SIZE];
    let view = CostmapView::new(&map, SIZE, RES).unwrap();
    let ranges = vec![f32::INFINITY; N];
    let mut ctl = SafetyController::new(SafetyConfig::default()).unwrap();
    assert!(ctl
        .update(
            [f32::NAN, 0.0],
            &straight_path(1.0),
            &view,
            scan(&ranges),
            R
        )
        .is_err());
    assert!(ctl
        .update([0.0, 0.0], &[], &view, scan(&ranges), R)
        .is_err());
    let cfg = SafetyConfig {
        clearance: -1.0,
        ..SafetyConfig::default()
    };
    let msg = SafetyController::new(cfg).unwrap_err().to_string();
    assert!(msg.contains("`clearance`"), "{msg}");
}

#[test]
fn the_motion_window_measures_exactly_len_steps_back() {
    use nav_core_planners::MotionWindow;
    let len = 7;
    let mut w = MotionWindow::new(len);
    // Position k is (k^2 / 100, 0): every step a different distance, so an off-by-one shows.
    let pos = |k: usize| [(k * k) as f32 / 100.0, 0.0];
    let mut start = 0;
    for k in 0..40 {
        if k == 23 {
            w.clear(); // a fresh window: the next full one starts here
            start = k;
        }
        let moved = w.push(pos(k));
        if k - start < len {
            assert_eq!(moved, None, "step {k}");
        } else {
            let expect = pos(k)[0] - pos(k - len)[0];
            let got = moved.unwrap();
            assert!((got - expect).abs() < 1e-4, "step {k}: {got} != {expect}");
        }
    }
}

#[test]
fn command_clearance_is_the_least_clearance_along_the_arc() {
    use nav_core_planners::command_clearance;
    // A wall 0.8 m ahead across the whole front: footprint clearance 0.55 m now.
    let ranges = wall_ahead(0.8);
    let cc = |cmd: [f32; 2]| command_clearance(scan(&ranges), R, cmd, 0.3).unwrap();
    // Straight at it at 1 m/s for 0.3 s: 0.3 m closer.
    assert!((cc([1.0, 0.0]) - 0.25).abs() < 0.01, "{}", cc([1.0, 0.0]));
    // Turning in place or backing away never comes closer than now.
    assert!((cc([0.0, 1.5]) - 0.55).abs() < 0.01, "{}", cc([0.0, 1.5]));
    assert!(cc([-0.3, 0.0]) >= 0.55 - 0.01, "{}", cc([-0.3, 0.0]));
    // Nothing seen: infinite.
    let empty = vec![f32::INFINITY; N];
    assert_eq!(
        command_clearance(scan(&empty), R, [1.0, 0.0], 0.3).unwrap(),
        f32::INFINITY
    );
    // Bad inputs are errors naming the input.
    let err = command_clearance(scan(&ranges), R, [f32::NAN, 0.0], 0.3).unwrap_err();
    assert!(err.to_string().contains("command"), "{err}");
    let err = command_clearance(scan(&ranges), R, [1.0, 0.0], -1.0).unwrap_err();
    assert!(err.to_string().contains("horizon"), "{err}");
}

#[test]
fn command_clearance_accepts_exactly_the_declared_horizons() {
    use nav_core_planners::{command_clearance, COMMAND_HORIZON_RANGE};
    // One bound for the supervisor's command_horizon: both ends in, just past the top out.
    let ranges = wall_ahead(0.8);
    let (lo, hi) = COMMAND_HORIZON_RANGE;
    assert_eq!((lo, hi), (0.0, 2.0));
    for h in [lo, hi] {
        assert!(
            command_clearance(scan(&ranges), R, [1.0, 0.0], h).is_ok(),
            "{h}"
        );
    }
    let err = command_clearance(scan(&ranges), R, [1.0, 0.0], hi + 0.01).unwrap_err();
    assert!(err.to_string().contains("[0, 2] s"), "{err}");
}
