//! DWA decision time on a realistic scene: a bending corridor with two people, a curved path,
//! the default 20 x 40 samples over 1.7 s.
use criterion::{criterion_group, criterion_main, Criterion};
use nav_core_planners::{CostmapView, DwaConfig, DwaPlanner};
use std::hint::black_box;

#[path = "../tests/support/mod.rs"]
mod support;

fn bench_dwa(c: &mut Criterion) {
    let (g, data, path) = support::corridor_scene();
    let map = CostmapView::new(&data, g.size, g.res).unwrap();
    let goal = path[20];
    let mut planner = DwaPlanner::new(DwaConfig::default()).unwrap();
    for (name, vel) in [("cruise", [0.8f32, 0.1f32]), ("start", [0.0, 0.0])] {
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
                    .plan_with_trajectories(&map, black_box(&path), black_box(goal), black_box(vel))
                    .unwrap()
            })
        });
    }
}

criterion_group!(benches, bench_dwa);
criterion_main!(benches);
