//! The headway rule (`crowd.headway.*`): in a dense periodic corridor people walk slower with
//! it than without, under every crowd model, and near their free speed when the corridor is
//! nearly empty; off by default (nothing changes).
use std::sync::Arc;

use nav_core_engine::{CrowdModel, Grid, StaticMap, World, WorldConfig};

const RES: f32 = 0.1;
/// The corridor's free space: x in [0.2, 20.2], y in [0.2, 3.2].
const X0: f32 = 0.2;
const Y0: f32 = 0.2;
const LENGTH: f32 = 20.0;
const WIDTH: f32 = 3.0;
/// The periodic span: a person past `HI` reappears `HI - LO` back.
const LO: f32 = X0 + 1.5;
const HI: f32 = X0 + LENGTH - 1.5;

/// The corridor and, above it behind a wall open only past the far end of the periodic span,
/// a hall where the world first spawns its people and where the robot is parked.
fn corridor(cfg: &WorldConfig) -> Arc<StaticMap> {
    let (w, h) = (
        ((LENGTH + 0.4) / RES).round() as usize,
        ((WIDTH + 0.2 + 22.0 + 0.4) / RES).round() as usize,
    );
    let (wall_r0, wall_r1) = (
        ((Y0 + WIDTH) / RES).round() as usize,
        ((Y0 + WIDTH + 0.2) / RES).round() as usize,
    );
    let wall_c1 = ((X0 + LENGTH - 1.0) / RES).round() as usize;
    let mut obstacle = vec![false; w * h];
    for r in 0..h {
        for c in 0..w {
            let border = r < 2 || c < 2 || r >= h - 2 || c >= w - 2;
            obstacle[r * w + c] = border || (wall_r0..wall_r1).contains(&r) && c < wall_c1;
        }
    }
    let grid = Grid::new(w, h, RES, [0.0, 0.0], obstacle).unwrap();
    Arc::new(StaticMap::new(grid, vec![], cfg).unwrap())
}

/// Mean x speed [m/s] of the people in the middle 10 m over the last 10 s of 20 s, `n`
/// people walking +x from a lattice over the periodic span (all of desired speed 1.34 m/s).
fn corridor_speed(model: CrowdModel, n: usize, headway: Option<(f32, f32)>) -> f32 {
    let mut cfg = WorldConfig::default();
    cfg.crowd.model = model;
    cfg.crowd.n_pedestrians = n;
    if let Some((time, min_gap)) = headway {
        cfg.crowd.headway.time = time;
        cfg.crowd.headway.min_gap = min_gap;
    }
    let mut w = World::new(corridor(&cfg), cfg, 3).unwrap();
    let hall = [X0 + LENGTH / 2.0, Y0 + WIDTH + 12.0];
    w.reset([hall[0], hall[1], 0.0], [hall[0] + 1.0, hall[1]], Some(3))
        .unwrap();
    let span_w = WIDTH - 0.6;
    let cols = ((n as f32 * (HI - LO) / span_w).sqrt().round() as usize).max(1);
    let rows = n.div_ceil(cols);
    let (dx, dy) = ((HI - LO) / cols as f32, span_w / rows as f32);
    let goal_x = X0 + LENGTH - 0.3;
    for i in 0..n {
        let (r, c) = (i / cols, i % cols);
        // A small deterministic stagger, so the lanes are not exactly aligned.
        let x = LO + (c as f32 + 0.5 + 0.1 * (r % 2) as f32) * dx;
        let y = Y0 + 0.3 + (r as f32 + 0.5) * dy;
        w.set_pedestrian(i, [x, y], [0.0, 0.0], Some([goal_x, y]), Some(1.34))
            .unwrap();
    }
    let (mut sum, mut count) = (0.0f64, 0usize);
    for k in 0..200 {
        w.step(0.0, 0.0).unwrap();
        let people = w.pedestrians();
        for (i, p) in people.iter().enumerate() {
            if p[0] > HI {
                let x = p[0] - (HI - LO);
                w.set_pedestrian(i, [x, p[1]], [p[2], p[3]], Some([goal_x, p[1]]), None)
                    .unwrap();
            } else if k % 40 == 0 {
                // Keep everyone heading +x (no re-planning to a random place).
                w.set_pedestrian(i, [p[0], p[1]], [p[2], p[3]], Some([goal_x, p[1]]), None)
                    .unwrap();
            }
        }
        if k >= 100 {
            for p in people
                .iter()
                .filter(|p| (X0 + 5.0..=X0 + 15.0).contains(&p[0]))
            {
                sum += p[2] as f64;
                count += 1;
            }
        }
    }
    (sum / count.max(1) as f64) as f32
}

/// The calibrated values docs/crowd.md gives (time headway [s], minimum gap [m]).
const CALIBRATED: (f32, f32) = (0.2, 0.0);

#[test]
fn headway_slows_a_dense_corridor_and_not_an_empty_one() {
    for (name, model) in CrowdModel::ALL {
        // About 3 people/m^2 over the 17 m x 2.8 m span, and about 0.25/m^2.
        let dense_without = corridor_speed(*model, 140, None);
        let dense_with = corridor_speed(*model, 140, Some(CALIBRATED));
        let sparse_with = corridor_speed(*model, 12, Some(CALIBRATED));
        println!(
            "{name}: dense {dense_without:.3} -> {dense_with:.3} m/s with the headway; sparse {sparse_with:.3} m/s"
        );
        assert!(
            dense_with < dense_without - 0.2,
            "{name}: dense corridor at {dense_with} m/s with the headway, {dense_without} without"
        );
        assert!(
            sparse_with > 0.85 * 1.34,
            "{name}: a nearly empty corridor at {sparse_with} m/s with the headway (free 1.34)"
        );
    }
}

#[test]
fn headway_off_changes_nothing() {
    // time 0 is off whatever the gap: the same crowd as the default, bit for bit.
    let run = |min_gap: f32| {
        let mut cfg = WorldConfig::default();
        cfg.crowd.n_pedestrians = 40;
        cfg.crowd.headway.min_gap = min_gap;
        let mut w = World::new(corridor(&cfg), cfg, 5).unwrap();
        w.reset([10.0, 15.0, 0.0], [11.0, 15.0], Some(5)).unwrap();
        for _ in 0..100 {
            w.step(0.0, 0.0).unwrap();
        }
        w.pedestrians()
    };
    assert_eq!(run(0.0), run(2.0));
}
