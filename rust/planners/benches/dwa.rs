//! DWA decision time, default 20 x 40 samples over 1.7 s on the 60 x 60 costmap at 0.1 m:
//! * `corridor_*`: a corridor bending left with two people and a curved path (the typical case);
//! * `boxed_in`: a ring of obstacles 0.9 m around the robot at 0.8 m/s, where every trajectory
//!   is illegal and all of them must be simulated (the worst case).
//!
//! * `hospital_scenes`: 100 decisions recorded inside the hospital env (12 pedestrians, DWA
//!   driving; `benchmarks/record_dwa_scenes.py`), one iteration = all 100 (divide by 100).
//!
//! `dwa_decision_*` is the production path (`DwaPlanner::plan`), `dwa_exhaustive_*` scores every
//! sample (`plan_exhaustive`, the work a vectorised numpy DWA does), `dwa_pictures_*` also keeps
//! every point of every trajectory (`plan_with_trajectories`).
use criterion::{criterion_group, criterion_main, Criterion};
use nav_core_planners::{CostmapView, DwaConfig, DwaPlanner};
use std::hint::black_box;

#[path = "../tests/support/mod.rs"]
mod support;

fn bench_dwa(c: &mut Criterion) {
    let (g, corridor, path) = support::corridor_scene();
    let mut ring = support::Grid::new(60, 0.1);
    ring.ring([0.0, 0.0], 0.9);
    let boxed_in = ring.inflate();
    let mut planner = DwaPlanner::new(DwaConfig::default()).unwrap();
    let goal = path[20];
    let cases = [
        ("corridor_cruise", &corridor, [0.8f32, 0.1f32]),
        ("corridor_start", &corridor, [0.0, 0.0]),
        ("boxed_in", &boxed_in, [0.8, 0.1]),
    ];
    for (name, data, vel) in cases {
        let map = CostmapView::new(data, g.size, g.res).unwrap();
        c.bench_function(&format!("dwa_decision_{name}"), |b| {
            b.iter(|| {
                planner
                    .plan(&map, black_box(&path), black_box(goal), black_box(vel))
                    .unwrap()
            })
        });
        c.bench_function(&format!("dwa_exhaustive_{name}"), |b| {
            b.iter(|| {
                planner
                    .plan_exhaustive(&map, black_box(&path), black_box(goal), black_box(vel))
                    .unwrap()
            })
        });
        if name == "corridor_cruise" {
            c.bench_function(&format!("dwa_pictures_{name}"), |b| {
                b.iter(|| {
                    planner
                        .plan_with_trajectories(
                            &map,
                            black_box(&path),
                            black_box(goal),
                            black_box(vel),
                        )
                        .unwrap()
                })
            });
        }
    }
}

fn bench_recorded(c: &mut Criterion) {
    let (scenes, size, res) = support::recorded_scenes();
    let maps: Vec<_> = scenes
        .iter()
        .map(|s| CostmapView::new(&s.costmap, size, res).unwrap())
        .collect();
    let mut planner = DwaPlanner::new(DwaConfig::default()).unwrap();
    c.bench_function("dwa_decision_hospital_scenes_x100", |b| {
        b.iter(|| {
            for (s, map) in scenes.iter().zip(&maps) {
                black_box(
                    planner
                        .plan(map, black_box(&s.path), s.goal, s.velocity)
                        .unwrap(),
                );
            }
        })
    });
    c.bench_function("dwa_exhaustive_hospital_scenes_x100", |b| {
        b.iter(|| {
            for (s, map) in scenes.iter().zip(&maps) {
                black_box(
                    planner
                        .plan_exhaustive(map, black_box(&s.path), s.goal, s.velocity)
                        .unwrap(),
                );
            }
        })
    });
}

criterion_group!(benches, bench_dwa, bench_recorded);
criterion_main!(benches);
