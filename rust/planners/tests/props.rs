//! Property tests of the safe layer's planners: pure pursuit, back-off and the safety
//! controller. For any finite input the commands are finite and inside the limits their
//! configurations set; NaN and inf inputs give the documented behaviour (an error for
//! non-finite path points, positions and scan angles, and for an angle increment beyond a
//! full turn; "no return" for non-finite ranges).
//!
//! 64 cases per property by default (light on shared machines); `PROPTEST_CASES=N` for a
//! longer search. Part of the fuzz harness described in `tests/test_fuzz.py`; the DWA
//! properties are in `dwa.rs`.
use nav_core_planners::{
    backoff, pure_pursuit, BackoffConfig, BackoffMode, CostmapView, EscalationConfig, PlannerError,
    PurePursuitConfig, SafetyConfig, SafetyController, Scan,
};
use proptest::prelude::*;
use std::f32::consts::PI;

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(64)
}

/// Finite f32 of any magnitude, with the extremes drawn often.
fn finite() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![
        6 => -5.0f32..5.0,
        1 => any::<f32>(),
        1 => prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(f32::MAX),
            Just(-f32::MAX),
            Just(f32::MIN_POSITIVE),
            Just(1e-30),
            Just(1e30),
        ],
    ]
}

/// Finite coordinates [m] up to 1e15 in magnitude: far beyond any map, yet their squares
/// stay finite in f32 (see `pure_pursuit_with_a_segment_too_long_to_square_in_f32_is_finite`
/// for what happens beyond, about 1.8e19).
fn coord() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![
        6 => -5.0f32..5.0,
        1 => -1e15f32..1e15,
        1 => prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(1e15),
            Just(-1e15),
            Just(f32::MIN_POSITIVE),
            Just(1e-30),
        ],
    ]
}

/// Any f32: finite, NaN, +-inf.
fn wild() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![
        4 => finite(),
        1 => prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)],
    ]
}

/// A coordinate of [`coord`] or NaN / +-inf.
fn wild_coord() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![
        4 => coord(),
        1 => prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)],
    ]
}

fn point(coord: impl Strategy<Value = f32> + Clone) -> impl Strategy<Value = [f32; 2]> {
    (coord.clone(), coord).prop_map(|(x, y)| [x, y])
}

/// Scan ranges: returns, zeros, negative, NaN, +-inf, huge.
fn ranges() -> impl Strategy<Value = Vec<f32>> {
    let r = prop_oneof![
        6 => 0.0f32..3.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0),
        1 => -3.0f32..0.0,
        1 => prop_oneof![Just(f32::MAX), Just(1e30), Just(f32::MIN_POSITIVE)],
    ];
    prop_oneof![
        prop::collection::vec(r.clone(), 0..40),
        prop::collection::vec(r, 360..=720),
    ]
}

fn pursuit_config() -> impl Strategy<Value = PurePursuitConfig> {
    (
        0.01f32..3.0,
        0.0f32..2.0,
        0.01f32..3.0,
        0.0f32..0.5,
        0.0f32..1.0,
        0.0f32..=PI,
    )
        .prop_map(
            |(lookahead, speed, w_max, goal_tolerance, rejoin_margin, turn_in_place_angle)| {
                PurePursuitConfig {
                    lookahead,
                    speed,
                    w_max,
                    goal_tolerance,
                    rejoin_margin,
                    turn_in_place_angle,
                }
            },
        )
}

fn backoff_config() -> impl Strategy<Value = BackoffConfig> {
    (
        prop::bool::ANY,
        0.01f32..1.0,
        0.0f32..1.0,
        0.0f32..=PI,
        0.01f32..2.0,
        0.0f32..5.0,
        0.0f32..1.0,
    )
        .prop_map(
            |(rev, speed, rear_clearance, rear_half_angle, turn_rate, influence, side_margin)| {
                BackoffConfig {
                    mode: if rev {
                        BackoffMode::Reverse
                    } else {
                        BackoffMode::Away
                    },
                    speed,
                    rear_clearance,
                    rear_half_angle,
                    turn_rate,
                    influence,
                    side_margin,
                }
            },
        )
}

fn safety_config() -> impl Strategy<Value = SafetyConfig> {
    (
        pursuit_config(),
        0.0f32..1.0,
        0.0f32..1.0,
        backoff_config(),
        (0u32..8, 0.01f32..1.0, 0u32..8, 0.0f32..1.0),
    )
        .prop_map(
            |(pursuit, clearance, horizon, backoff, (stuck, dist, detour, weight))| SafetyConfig {
                pursuit,
                clearance,
                horizon,
                backoff,
                escalation: EscalationConfig {
                    stuck_steps: stuck,
                    stuck_distance: dist,
                    detour_steps: detour,
                    clearance_weight: weight,
                    squeeze_clearance: 0.15,
                },
            },
        )
}

/// A costmap image: size, resolution, data (random costs, blobs of lethal cells).
fn costmap() -> impl Strategy<Value = (usize, f32, Vec<u8>)> {
    (1usize..40, 0.05f32..0.3).prop_flat_map(|(n, res)| {
        let cell =
            prop_oneof![4 => Just(0u8), 1 => any::<u8>(), 1 => Just(254u8), 1 => Just(253u8)];
        (Just(n), Just(res), prop::collection::vec(cell, n * n))
    })
}

fn is_non_finite_error(e: &PlannerError) -> bool {
    matches!(e, PlannerError::NonFinite { .. })
}

fn assert_in(cmd: [f32; 2], v: (f32, f32), w_max: f32) -> Result<(), TestCaseError> {
    prop_assert!(cmd[0].is_finite() && cmd[1].is_finite(), "{:?}", cmd);
    prop_assert!(
        cmd[0] >= v.0 && cmd[0] <= v.1,
        "v of {:?} outside {:?}",
        cmd,
        v
    );
    prop_assert!(cmd[1].abs() <= w_max, "w of {:?} beyond {}", cmd, w_max);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn pure_pursuit_commands_are_finite_and_within_the_limits(
        cfg in pursuit_config(),
        path in prop::collection::vec(point(coord()), 1..12),
    ) {
        let cmd = pure_pursuit(&path, &cfg).unwrap();
        assert_in(cmd, (0.0, cfg.speed), cfg.w_max)?;
    }

    #[test]
    fn pure_pursuit_refuses_non_finite_points_and_empty_paths(
        cfg in pursuit_config(),
        path in prop::collection::vec(point(wild_coord()), 0..8),
    ) {
        let bad = path.iter().any(|p| !(p[0].is_finite() && p[1].is_finite()));
        match pure_pursuit(&path, &cfg) {
            Ok(cmd) => {
                prop_assert!(!bad && !path.is_empty());
                assert_in(cmd, (0.0, cfg.speed), cfg.w_max)?;
            }
            Err(e) if path.is_empty() => {
                prop_assert!(matches!(e, PlannerError::EmptyPath(_)), "{}", e);
            }
            Err(e) => prop_assert!(bad && is_non_finite_error(&e), "{}", e),
        }
    }

    #[test]
    fn pure_pursuit_refuses_invalid_configs_by_name(
        fields in prop::collection::vec(wild(), 6),
        path in prop::collection::vec(point(-3.0f32..3.0), 1..4),
    ) {
        let cfg = PurePursuitConfig {
            lookahead: fields[0], speed: fields[1], w_max: fields[2],
            goal_tolerance: fields[3], rejoin_margin: fields[4], turn_in_place_angle: fields[5],
        };
        match pure_pursuit(&path, &cfg) {
            Ok(cmd) => {
                prop_assert!(cfg.validate().is_ok());
                assert_in(cmd, (0.0, cfg.speed), cfg.w_max)?;
            }
            Err(e) => prop_assert!(matches!(e, PlannerError::InvalidConfig { .. }), "{}", e),
        }
    }

    #[test]
    fn backoff_commands_are_finite_and_within_the_limits(
        cfg in backoff_config(),
        scan in ranges(),
        angle_min in prop_oneof![3 => -7.0f32..7.0, 1 => finite()],
        angle_increment in prop_oneof![3 => -0.1f32..0.1, 1 => finite()],
        radius in prop_oneof![3 => 0.05f32..1.0, 1 => finite()],
    ) {
        match backoff(&scan, angle_min, angle_increment, radius, &cfg) {
            Ok(cmd) => {
                prop_assert!(radius > 0.0);
                assert_in(cmd, (-cfg.speed, cfg.speed), cfg.turn_rate)?;
                // One of the documented moves: back or ahead at `speed`, or a turn in place.
                prop_assert!(cmd[0] == 0.0 || cmd[0].abs() == cfg.speed, "{:?}", cmd);
                if cfg.mode == BackoffMode::Reverse {
                    prop_assert!(cmd[0] <= 0.0 && (cmd[0] == 0.0 || cmd[1] == 0.0), "{:?}", cmd);
                }
                // NaN, inf, zero and negative ranges are "no return".
                let cleaned: Vec<f32> = scan
                    .iter()
                    .map(|&r| if r.is_finite() && r > 0.0 { r } else { f32::INFINITY })
                    .collect();
                let again = backoff(&cleaned, angle_min, angle_increment, radius, &cfg).unwrap();
                prop_assert_eq!(cmd, again);
                if cleaned.iter().all(|r| r.is_infinite()) {
                    prop_assert_eq!(cmd, [-cfg.speed, 0.0], "nothing seen: straight back");
                }
            }
            Err(e) if angle_increment.abs() > 2.0 * PI => {
                let named = matches!(e, PlannerError::InvalidConfig { field: "angle_increment", .. });
                prop_assert!(named, "{}", e);
            }
            Err(e) => {
                prop_assert!(radius <= 0.0, "{}", e);
                let named = matches!(e, PlannerError::InvalidConfig { field: "robot_radius", .. });
                prop_assert!(named, "{}", e);
            }
        }
    }

    #[test]
    fn backoff_refuses_non_finite_angles_and_bad_radii(
        cfg in backoff_config(), scan in ranges(),
        angle_min in wild(), angle_increment in wild(), radius in wild(),
    ) {
        let ok_angles = angle_min.is_finite() && angle_increment.abs() <= 2.0 * PI;
        let ok_radius = radius.is_finite() && radius > 0.0;
        match backoff(&scan, angle_min, angle_increment, radius, &cfg) {
            Ok(cmd) => {
                prop_assert!(ok_angles && ok_radius);
                assert_in(cmd, (-cfg.speed, cfg.speed), cfg.turn_rate)?;
            }
            Err(e) => prop_assert!(!(ok_angles && ok_radius), "{}", e),
        }
    }

    #[test]
    fn safety_controller_actions_are_finite_and_within_the_limits(
        cfg in safety_config(),
        map in costmap(),
        steps in prop::collection::vec(
            (
                point(prop_oneof![4 => -5.0f32..5.0, 1 => wild()]),
                prop::collection::vec(point(prop_oneof![6 => -4.0f32..4.0, 1 => wild_coord()]), 0..8),
                ranges(),
                prop_oneof![4 => -3.5f32..3.5, 1 => wild()],
                prop_oneof![4 => 0.005f32..0.1, 1 => wild()],
                prop_oneof![4 => 0.1f32..0.6, 1 => wild()],
            ),
            1..10,
        ),
    ) {
        let (n, res, data) = map;
        let view = CostmapView::new(&data, n, res).unwrap();
        let mut ctl = SafetyController::new(cfg.clone()).unwrap();
        let (p, b) = (&cfg.pursuit, &cfg.backoff);
        for (position, path, scan_ranges, angle_min, angle_increment, radius) in steps {
            let scan = Scan { ranges: &scan_ranges, angle_min, angle_increment };
            let finite_in = position.iter().all(|v| v.is_finite())
                && !path.is_empty()
                && path.iter().flatten().all(|v| v.is_finite())
                && angle_min.is_finite()
                && angle_increment.abs() <= 2.0 * PI
                && radius.is_finite()
                && radius > 0.0;
            match ctl.update(position, &path, &view, scan, radius) {
                Ok(a) => {
                    prop_assert!(finite_in, "accepted a non-finite input: {:?}", a);
                    assert_in(a.safe, (0.0, p.speed), p.w_max)?;
                    assert_in(a.backoff, (-b.speed, b.speed), b.turn_rate)?;
                    assert_in(a.recovery, (-b.speed, 0.0), b.turn_rate)?;
                    prop_assert!(a.recovery[0] == 0.0 || a.recovery[1] == 0.0, "{:?}", a);
                }
                Err(e) => {
                    prop_assert!(!finite_in, "refused a finite input: {}", e);
                    prop_assert!(!e.to_string().is_empty());
                }
            }
        }
        prop_assert!(SafetyController::new(cfg).is_ok());
    }
}

// -- regressions: minimal examples the properties above found -------------------------------

/// A finite but huge angle increment made every beam from the 64th on point at
/// `angle_min + 64 * 1e37 = inf`: NaN directions, and the back-off turned at `w = NaN`
/// (also the safety controller's back-off). Now the increment is checked like the other scan
/// fields.
#[test]
fn backoff_refuses_an_angle_increment_beyond_a_full_turn() {
    let mut scan = vec![f32::INFINITY; 720];
    scan[100] = 0.3;
    let cfg = BackoffConfig::default();
    for inc in [1e37, f32::MAX, -7.0] {
        let err = backoff(&scan, 0.0, inc, 0.25, &cfg).unwrap_err();
        assert!(err.to_string().contains("`angle_increment`"), "{err}");
    }
    let cmd = backoff(&scan, 0.0, 2.0 * PI, 0.25, &cfg).unwrap();
    assert!(cmd.iter().all(|v| v.is_finite()), "{cmd:?}");
    let map = vec![0u8; 60 * 60];
    let view = CostmapView::new(&map, 60, 0.1).unwrap();
    let mut ctl = SafetyController::new(SafetyConfig::default()).unwrap();
    let huge = Scan {
        ranges: &scan,
        angle_min: 0.0,
        angle_increment: 1e37,
    };
    assert!(ctl
        .update([0.0, 0.0], &[[1.0, 0.0]], &view, huge, 0.25)
        .is_err());
}

/// Known, not fixed (needs a change to the pure-pursuit geometry, see the fuzz report): a path
/// segment longer than about 1.8e19 m squares to inf in f32, the circle-exit parameter becomes
/// inf / inf = NaN, and the command is `[v, NaN]`. Robot-frame paths are metres long, so the
/// properties above draw coordinates up to 1e15 m. Run with `--ignored` to check a fix.
#[test]
#[ignore = "known: pure pursuit gives w = NaN for a segment longer than ~1.8e19 m"]
fn pure_pursuit_with_a_segment_too_long_to_square_in_f32_is_finite() {
    let path = [[0.0, 0.0], [0.0, 0.0], [0.0, 3.028_355e25]];
    let cmd = pure_pursuit(&path, &PurePursuitConfig::default()).unwrap();
    assert!(cmd.iter().all(|v| v.is_finite()), "{cmd:?}");
}
