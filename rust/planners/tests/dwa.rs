//! DWA behaviour: legality, the dynamic window, and the scenes a local planner must get right.
mod support;

use nav_core_planners::{
    dwa_plan, dwa_plan_with_trajectories, CostmapView, DwaConfig, DwaPlanner, DwaResult,
    PlannerError, ScoredTrajectory,
};
use proptest::prelude::*;
use support::Grid;

fn straight_path(len: f32) -> Vec<[f32; 2]> {
    (0..=(len / 0.1) as usize)
        .map(|i| [i as f32 * 0.1, 0.0])
        .collect()
}

/// The trajectory the planner chose, from the exhaustive listing.
fn chosen<'a>(all: &'a [ScoredTrajectory], r: &DwaResult) -> &'a ScoredTrajectory {
    all.iter()
        .find(|t| t.v == r.v && t.w == r.w && t.legal)
        .expect("the chosen (v, w) is one of the legal samples")
}

fn assert_points_avoid_obstacles(g: &Grid, data: &[u8], t: &ScoredTrajectory) {
    for p in &t.points[1..] {
        if let Some(c) = g.cost(data, *p) {
            assert!(
                c < 253,
                "point {p:?} of (v {}, w {}) is on cost {c}",
                t.v,
                t.w
            );
        }
    }
}

#[test]
fn open_map_straight_path_drives_forward_at_full_speed() {
    let g = Grid::new(60, 0.1);
    let data = g.inflate();
    let map = CostmapView::new(&data, 60, 0.1).unwrap();
    let path = straight_path(4.0);
    let cfg = DwaConfig::default();
    let r = dwa_plan(&map, &path, [2.0, 0.0], [1.5, 0.0], &cfg).unwrap();
    assert!(r.legal);
    assert_eq!(r.v, 1.5);
    assert_eq!(r.w, 0.0);
    // From rest it accelerates as hard as the window allows: 2.5 m/s² * 0.1 s.
    let r = dwa_plan(&map, &path, [2.0, 0.0], [0.0, 0.0], &cfg).unwrap();
    assert!(r.legal && (r.v - 0.25).abs() < 1e-6 && r.w == 0.0, "{r:?}");
}

#[test]
fn path_to_the_left_turns_left() {
    let g = Grid::new(60, 0.1);
    let data = g.inflate();
    let map = CostmapView::new(&data, 60, 0.1).unwrap();
    let path: Vec<[f32; 2]> = (0..=20).map(|i| [0.0, i as f32 * 0.1]).collect();
    let r = dwa_plan(&map, &path, [0.0, 2.0], [0.3, 0.0], &DwaConfig::default()).unwrap();
    // Every forward motion leaves the path, so DWA slows down while it turns toward it.
    assert!(r.legal && r.w > 0.1, "{r:?}");
}

#[test]
fn obstacle_on_the_path_is_avoided_by_slowing_or_turning() {
    let mut g = Grid::new(60, 0.1);
    g.ring([1.2, 0.0], 0.15);
    let data = g.inflate();
    let map = CostmapView::new(&data, 60, 0.1).unwrap();
    let path = straight_path(3.0);
    let cfg = DwaConfig::default();
    let (r, all) = dwa_plan_with_trajectories(&map, &path, [2.5, 0.0], [0.5, 0.0], &cfg).unwrap();
    assert!(r.legal, "{r:?}");
    // Going straight at any speed that reaches x = 0.8 within 1.7 s hits the inscribed zone.
    let straight_fast: Vec<_> = all.iter().filter(|t| t.w == 0.0 && t.v > 0.5).collect();
    assert!(!straight_fast.is_empty() && straight_fast.iter().all(|t| !t.legal));
    let t = chosen(&all, &r);
    assert_points_avoid_obstacles(&g, &data, t);
    // In the open it would go straight at the window's top speed, 0.75 m/s.
    assert!(r.w != 0.0 || r.v < 0.75, "{r:?}");
    // Every legal listed trajectory is really clear.
    for t in all.iter().filter(|t| t.legal) {
        assert_points_avoid_obstacles(&g, &data, t);
    }
}

#[test]
fn wall_across_the_path_is_not_driven_into() {
    // A wall 1.5 m ahead across the path, open on the left beyond y = 0.4.
    let mut g = Grid::new(60, 0.1);
    g.wall([1.5, -3.0], [1.5, 0.4]);
    let data = g.inflate();
    let map = CostmapView::new(&data, 60, 0.1).unwrap();
    let path = straight_path(3.0);
    let cfg = DwaConfig::default();
    for vel in [[0.5f32, 0.0f32], [0.8, 0.3], [0.2, -0.5]] {
        let (r, all) = dwa_plan_with_trajectories(&map, &path, [2.5, 0.0], vel, &cfg).unwrap();
        assert!(r.legal, "{vel:?}: {r:?}");
        let t = chosen(&all, &r);
        assert_points_avoid_obstacles(&g, &data, t);
        // The chosen trajectory stops short of the wall's inscribed zone or passes left of it.
        let end = *t.points.last().unwrap();
        assert!(end[0] < 1.25 || end[1] > 0.6, "{vel:?}: ends at {end:?}");
        // Straight on at the top of the window would have hit it.
        assert!(r.w != 0.0 || r.v * cfg.sim_time < 1.25, "{vel:?}: {r:?}");
    }
}

#[test]
fn boxed_in_at_speed_rotates_in_place_toward_the_path() {
    let mut g = Grid::new(60, 0.1);
    g.ring([0.0, 0.0], 0.9);
    let data = g.inflate();
    let map = CostmapView::new(&data, 60, 0.1).unwrap();
    // At 1 m/s the window is [0.75, 1.25] m/s: every trajectory runs > 1.2 m into the ring.
    let path: Vec<[f32; 2]> = (0..=20).map(|i| [0.0, i as f32 * 0.1]).collect();
    let cfg = DwaConfig::default();
    let (r, all) = dwa_plan_with_trajectories(&map, &path, [0.0, 2.0], [1.0, 0.0], &cfg).unwrap();
    assert!(all.iter().all(|t| !t.legal));
    assert!(!r.legal && r.best_cost.is_infinite());
    assert_eq!(r.v, 0.0);
    // Toward the path (left), as fast as the window allows: 3.2 rad/s² * 0.1 s.
    assert!((r.w - 0.32).abs() < 1e-6, "{r:?}");
    // Path on the right: rotate right.
    let right: Vec<[f32; 2]> = path.iter().map(|p| [p[0], -p[1]]).collect();
    let r = dwa_plan(&map, &right, [0.0, -2.0], [1.0, 0.0], &cfg).unwrap();
    assert!(!r.legal && r.v == 0.0 && r.w < 0.0, "{r:?}");
}

#[test]
fn robot_already_in_an_inscribed_cell_stops() {
    let mut g = Grid::new(60, 0.1);
    g.hit([0.15, 0.05]);
    let data = g.inflate();
    let map = CostmapView::new(&data, 60, 0.1).unwrap();
    assert!(map.cost_at([0.0, 0.0]).unwrap() >= 253);
    let path: Vec<[f32; 2]> = (0..=20).map(|i| [0.0, i as f32 * 0.1]).collect();
    let r = dwa_plan(&map, &path, [0.0, 2.0], [0.2, 0.0], &DwaConfig::default()).unwrap();
    assert_eq!(
        r,
        DwaResult {
            v: 0.0,
            w: 0.0,
            legal: false,
            best_cost: f32::INFINITY
        }
    );
}

#[test]
fn corridor_scene_picks_a_legal_trajectory_matching_exhaustive_scoring() {
    let (g, data, path) = support::corridor_scene();
    let map = CostmapView::new(&data, g.size, g.res).unwrap();
    let mut planner = DwaPlanner::new(DwaConfig::default()).unwrap();
    for vel in [
        [0.0f32, 0.0f32],
        [0.8, 0.1],
        [1.5, -0.5],
        [0.3, 1.2],
        [1.0, 0.0],
    ] {
        let r = planner.plan(&map, &path, path[20], vel).unwrap();
        let (r_all, all) = planner
            .plan_with_trajectories(&map, &path, path[20], vel)
            .unwrap();
        assert_eq!(
            r, r_all,
            "pruned and exhaustive scoring disagree at {vel:?}"
        );
        if vel[0] > 1.2 {
            // Too fast for the bend and the people within one window: escape, not a collision.
            assert!(all.iter().all(|t| !t.legal) && !r.legal && r.v == 0.0);
            continue;
        }
        assert!(r.legal, "{vel:?}: {r:?}");
        assert_points_avoid_obstacles(&g, &data, chosen(&all, &r));
        let best = all
            .iter()
            .filter(|t| t.legal)
            .map(|t| t.cost)
            .fold(f32::INFINITY, f32::min);
        assert_eq!(r.best_cost, best);
    }
}

#[test]
fn recorded_hospital_scenes_match_exhaustive_scoring() {
    // 100 decisions recorded in the hospital env (benchmarks/record_dwa_scenes.py): the pruned
    // search and the early-stopping waves must pick what scoring every trajectory picks.
    let (scenes, size, res) = support::recorded_scenes();
    let mut planner = DwaPlanner::new(DwaConfig::default()).unwrap();
    let mut legal = 0;
    for (i, s) in scenes.iter().enumerate() {
        let map = CostmapView::new(&s.costmap, size, res).unwrap();
        let r = planner.plan(&map, &s.path, s.goal, s.velocity).unwrap();
        let (r_all, all) = planner
            .plan_with_trajectories(&map, &s.path, s.goal, s.velocity)
            .unwrap();
        assert_eq!(r, r_all, "scene {i}");
        if r.legal {
            legal += 1;
            let best = all
                .iter()
                .filter(|t| t.legal)
                .map(|t| t.cost)
                .fold(f32::INFINITY, f32::min);
            assert_eq!(r.best_cost, best, "scene {i}");
        } else {
            // No legal trajectory ends where the path and goal can be reached.
            assert!(
                all.iter().all(|t| !t.legal || t.cost.is_infinite()),
                "scene {i}"
            );
        }
    }
    assert!(legal >= 50, "only {legal} of {} scenes legal", scenes.len());
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let data = vec![0u8; 60 * 60];
    let map = CostmapView {
        data: &data,
        size: 59,
        resolution: 0.1,
    };
    let cfg = DwaConfig::default();
    assert!(matches!(
        dwa_plan(&map, &[], [1.0, 0.0], [0.0, 0.0], &cfg),
        Err(PlannerError::CostmapShape { .. })
    ));
    let map = CostmapView::new(&data, 60, 0.1).unwrap();
    let e = dwa_plan(
        &map,
        &[[0.0, 0.0], [f32::NAN, 1.0]],
        [1.0, 0.0],
        [0.0, 0.0],
        &cfg,
    );
    assert!(e.unwrap_err().to_string().contains("path[1].x"));
    assert!(dwa_plan(&map, &[], [1.0, 0.0], [f32::INFINITY, 0.0], &cfg).is_err());
    let bad = DwaConfig {
        v_samples: 0,
        ..cfg
    };
    assert!(matches!(
        dwa_plan(&map, &[], [1.0, 0.0], [0.0, 0.0], &bad),
        Err(PlannerError::InvalidConfig {
            field: "v_samples",
            ..
        })
    ));
    // An empty path uses the goal alone: without the forward point the trajectory ends as
    // near it as sampling allows; with it, the end stops short by at most the forward distance.
    let no_fwd = DwaConfig {
        forward_point_distance: 0.0,
        ..DwaConfig::default()
    };
    let r = dwa_plan(&map, &[], [2.0, 0.0], [1.0, 0.0], &no_fwd).unwrap();
    assert!(
        r.legal && r.w == 0.0 && (r.v * 1.7 - 2.0).abs() < 0.03,
        "{r:?}"
    );
    let r = dwa_plan(&map, &[], [2.0, 0.0], [1.0, 0.0], &DwaConfig::default()).unwrap();
    let end = r.v * 1.7;
    assert!(
        r.legal && r.w == 0.0 && (2.0 - 0.325 - 0.03..=2.0 + 0.03).contains(&end),
        "{r:?}"
    );
}

/// A random scene: obstacle blobs and scattered hits, a random polyline path and goal, a random
/// current velocity (also outside the limits).
fn scene() -> impl Strategy<Value = (Grid, Vec<[f32; 2]>, [f32; 2], [f32; 2], f32)> {
    let blob = (-3.0f32..3.0, -3.0f32..3.0, 0.0f32..0.6);
    (
        prop::collection::vec(blob, 0..8),
        prop::collection::vec((-3.0f32..3.0, -3.0f32..3.0), 0..30),
        prop::collection::vec((-3.5f32..3.5, -3.5f32..3.5), 0..8),
        (-4.0f32..4.0, -4.0f32..4.0),
        (-1.0f32..2.0, -2.0f32..2.0),
        prop::bool::ANY,
    )
        .prop_map(|(blobs, hits, path, goal, vel, fine)| {
            let (size, res) = if fine { (80, 0.075) } else { (60, 0.1) };
            let mut g = Grid::new(size, res);
            for (x, y, r) in blobs {
                g.disc([x, y], r);
            }
            for (x, y) in hits {
                g.hit([x, y]);
            }
            let path: Vec<[f32; 2]> = path.into_iter().map(|(x, y)| [x, y]).collect();
            (g, path, [goal.0, goal.1], [vel.0, vel.1], res)
        })
}

proptest! {
    // 96 cases by default (light on shared machines); PROPTEST_CASES=N for a longer search.
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|n| n.parse().ok()).unwrap_or(96)
    ))]

    #[test]
    fn chosen_trajectory_never_touches_lethal_or_inscribed_cells_and_stays_in_the_window(
        (g, path, goal, vel, _res) in scene(),
    ) {
        let data = g.inflate();
        let map = CostmapView::new(&data, g.size, g.res).unwrap();
        let cfg = DwaConfig { v_samples: 8, w_samples: 12, ..DwaConfig::default() };
        let r = dwa_plan(&map, &path, goal, vel, &cfg).unwrap();
        let (r_all, all) = dwa_plan_with_trajectories(&map, &path, goal, vel, &cfg).unwrap();
        prop_assert_eq!(r, r_all);
        let r_ex = DwaPlanner::new(cfg.clone()).unwrap().plan_exhaustive(&map, &path, goal, vel);
        prop_assert_eq!(r, r_ex.unwrap());
        let (vw, ww) = cfg.dynamic_window(vel);
        let stop = r.v == 0.0 && r.w == 0.0;
        prop_assert!(
            (r.w >= ww[0] && r.w <= ww[1] && r.w.abs() <= cfg.w_max) || (stop && !r.legal),
            "{:?} {:?}", r, ww
        );
        if r.legal {
            prop_assert!(r.v >= vw[0] && r.v <= vw[1], "{:?} {:?}", r, vw);
            prop_assert!(r.v >= cfg.v_min && r.v <= cfg.v_max);
            let t = chosen(&all, &r);
            for p in &t.points[1..] {
                if let Some(c) = g.cost(&data, *p) {
                    prop_assert!(c < 253, "point {:?} on cost {}", p, c);
                }
            }
            prop_assert!(r.best_cost.is_finite());
        } else {
            // No choice: every trajectory collides or ends where the path and goal cannot be
            // reached (walled off on the grid).
            prop_assert!(all.iter().all(|t| !t.legal || !t.cost.is_finite()));
            prop_assert_eq!(r.v, 0.0);
        }
    }
}
