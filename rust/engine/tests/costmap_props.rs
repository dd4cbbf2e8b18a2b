//! Property tests of the egocentric costmap ([`CostmapBuilder`]): any configuration is
//! accepted or refused without a panic, and any scan (NaN, inf, zero, negative, huge ranges,
//! any beam count and angles) gives an image of the configured size whose values are
//! costmap_2d's: lethal exactly at the cells holding a return, inscribed within the padded
//! footprint radius of one, decaying out to the inflation radius, 0 beyond.
//!
//! 64 cases per property by default (light on shared machines); `PROPTEST_CASES=N` for a
//! longer search. Part of the fuzz harness described in `tests/test_fuzz.py`.
use nav_core_engine::sensing::{INSCRIBED, LETHAL};
use nav_core_engine::{CostmapBuilder, CostmapConfig};
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(64)
}

/// Any f32, NaN and the infinities included, with the special values drawn often.
fn wild() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => -10.0f32..10.0,
        1 => prop::num::f32::ANY,
        1 => prop_oneof![
            Just(f32::NAN),
            Just(f32::INFINITY),
            Just(f32::NEG_INFINITY),
            Just(0.0),
            Just(-0.0),
            Just(f32::MAX),
            Just(-f32::MAX),
            Just(f32::MIN_POSITIVE),
        ],
    ]
}

/// Scan ranges as drivers send them: returns, no-echo zeros, NaN, +-inf, negative, huge.
fn range() -> impl Strategy<Value = f32> {
    prop_oneof![
        6 => 0.0f32..5.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0),
        1 => -5.0f32..0.0,
        1 => prop_oneof![Just(f32::MAX), Just(1e30), Just(f32::MIN_POSITIVE)],
    ]
}

/// Valid configurations, small enough for the brute-force reference (at most 100 px a side).
fn config() -> impl Strategy<Value = CostmapConfig> {
    (
        1.0f32..8.0,
        0.05f32..0.3,
        0.0f32..0.5,
        0.0f32..0.1,
        0.0f32..1.0,
        0.0f32..20.0,
    )
        .prop_map(
            |(size_m, resolution, inscribed_radius, footprint_padding, extra, cost_scaling)| {
                CostmapConfig {
                    size_m,
                    resolution,
                    inscribed_radius,
                    footprint_padding,
                    inflation_radius: inscribed_radius + footprint_padding + extra,
                    cost_scaling,
                }
            },
        )
        .prop_filter("valid and at most 100 px a side", |c| {
            c.validate().is_ok() && c.pixels() <= 100
        })
}

/// A scan: beams, angle_min, angle_increment (mostly sensible angles, sometimes not).
fn scan() -> impl Strategy<Value = (Vec<f32>, f32, f32)> {
    (
        prop::collection::vec(range(), 0..400),
        prop_oneof![4 => -3.5f32..3.5, 1 => wild()],
        prop_oneof![4 => 0.001f32..0.1, 1 => -0.1f32..0.0, 1 => wild()],
    )
}

/// (row, col) of the cell holding return `k`, the builder's documented geometry (row 0 ahead,
/// col 0 to the left, robot at the centre); None for no return or one off the image.
fn hit_cell(cfg: &CostmapConfig, r: f32, angle: f32) -> Option<(usize, usize)> {
    if !(r.is_finite() && r >= 0.0) {
        return None;
    }
    let s = cfg.pixels() as f32;
    let half = s / 2.0;
    let inv = 1.0 / cfg.resolution;
    let row = half - r * angle.cos() * inv;
    let col = half - r * angle.sin() * inv;
    (row >= 0.0 && col >= 0.0 && row < s && col < s).then_some((row as usize, col as usize))
}

fn build(b: &mut CostmapBuilder, ranges: &[f32], a0: f32, inc: f32) -> Vec<u8> {
    let s = b.size();
    let mut out = vec![0xAAu8; s * s]; // junk: every cell must be written
    b.build(ranges, a0, inc, &mut out);
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn any_configuration_is_accepted_or_refused_without_panicking(
        size_m in wild(), resolution in wild(), inscribed_radius in wild(),
        footprint_padding in wild(), inflation_radius in wild(), cost_scaling in wild(),
    ) {
        let cfg = CostmapConfig {
            size_m, resolution, inscribed_radius, footprint_padding, inflation_radius,
            cost_scaling,
        };
        match CostmapBuilder::new(cfg) {
            Ok(mut b) => {
                prop_assert!(cfg.validate().is_ok());
                prop_assert_eq!(b.size(), cfg.pixels());
                prop_assert!((4..=1024).contains(&b.size()));
                let img = build(&mut b, &[1.0, f32::NAN, 0.5], 0.0, 0.1);
                prop_assert!(img.iter().all(|&v| v <= LETHAL));
            }
            Err(e) => {
                prop_assert!(cfg.validate().is_err());
                prop_assert!(e.to_string().contains("costmap."), "{}", e);
            }
        }
    }

    #[test]
    fn costmap_of_any_scan_is_costmap_2d_inflation_of_its_returns(
        cfg in config(), (ranges, a0, inc) in scan(),
    ) {
        let mut b = CostmapBuilder::new(cfg).unwrap();
        let img = build(&mut b, &ranges, a0, inc);
        let s = cfg.pixels();
        prop_assert_eq!(img.len(), s * s);
        prop_assert!(img.iter().all(|&v| v <= LETHAL), "a value above LETHAL");
        // The hit cells, as documented.
        let mut hits = vec![false; s * s];
        for (k, &r) in ranges.iter().enumerate() {
            if let Some((row, col)) = hit_cell(&cfg, r, a0 + k as f32 * inc) {
                hits[row * s + col] = true;
            }
        }
        let hit_list: Vec<(i64, i64)> = (0..s * s)
            .filter(|&i| hits[i])
            .map(|i| ((i / s) as i64, (i % s) as i64))
            .collect();
        let inscribed = cfg.inscribed_radius + cfg.footprint_padding;
        for row in 0..s {
            for col in 0..s {
                let v = img[row * s + col];
                // Lethal exactly where a return lies.
                prop_assert_eq!(v == LETHAL, hits[row * s + col], "cell ({}, {})", row, col);
                let d2 = hit_list
                    .iter()
                    .map(|&(r, c)| (r - row as i64).pow(2) + (c - col as i64).pow(2))
                    .min();
                let Some(d2) = d2 else {
                    prop_assert_eq!(v, 0, "no return, yet cell ({}, {}) costs {}", row, col, v);
                    continue;
                };
                let d = (d2 as f32).sqrt() * cfg.resolution;
                prop_assert_eq!(v, cfg.cost_at(d), "cell ({}, {}) at {} m", row, col, d);
                if d2 > 0 && d <= inscribed {
                    prop_assert_eq!(v, INSCRIBED, "inside the padded footprint radius");
                } else if d > inscribed {
                    prop_assert!(v < INSCRIBED);
                }
                if d > cfg.inflation_radius {
                    prop_assert_eq!(v, 0, "beyond the inflation radius");
                }
            }
        }
    }

    #[test]
    fn no_return_values_are_ignored_and_builders_are_reusable(
        cfg in config(), (ranges, a0, inc) in scan(), (other, b0, binc) in scan(),
    ) {
        let mut b = CostmapBuilder::new(cfg).unwrap();
        let first = build(&mut b, &ranges, a0, inc);
        // NaN, inf, negative ranges are no return: the same image without them.
        let cleaned: Vec<f32> = ranges
            .iter()
            .map(|&r| if r.is_finite() && r >= 0.0 { r } else { f32::INFINITY })
            .collect();
        prop_assert_eq!(&build(&mut b, &cleaned, a0, inc), &first);
        // Another scan in between (other beam count and angles) changes nothing after it.
        let _ = build(&mut b, &other, b0, binc);
        prop_assert_eq!(&build(&mut b, &ranges, a0, inc), &first);
        // A fresh builder agrees with the reused one.
        prop_assert_eq!(&build(&mut CostmapBuilder::new(cfg).unwrap(), &ranges, a0, inc), &first);
    }

    #[test]
    fn obstacle_nearer_than_the_padded_footprint_radius_makes_the_centre_inscribed(
        cfg in config(), r in 0.0f32..1.0, angle in -3.2f32..3.2,
    ) {
        // One return at distance r [m]: the robot's own cell is at most ~1 cell diagonal
        // plus r from it, so inside the padded footprint radius the centre is inscribed.
        let mut b = CostmapBuilder::new(cfg).unwrap();
        let img = build(&mut b, &[r], angle, 0.01);
        let s = cfg.pixels();
        let centre = img[(s / 2) * s + s / 2];
        let slack = 1.5 * cfg.resolution; // cell quantisation of the hit and of the centre
        if r + slack <= cfg.inscribed_radius + cfg.footprint_padding {
            prop_assert!(centre >= INSCRIBED, "centre {} with a return {} m away", centre, r);
        }
        if r > cfg.inflation_radius + slack {
            prop_assert_eq!(centre, 0);
        }
    }
}
