//! One decision of each local planner on the DWA bench's corridor scene (a 2 m corridor
//! bending left, two people, a curved path; 60 x 60 costmap at 0.1 m), at 0.8 m/s, in one run:
//!
//! * `dwa_decision`: DWA at its defaults (20 x 40 samples over 1.7 s);
//! * `mppi_nav2_2000x56`: MPPI at Nav2's batch and horizon (2000 samples, 56 steps of 0.05 s,
//!   one iteration) with the project's robot limits, on the caller's thread;
//! * `mppi_nav2_4000x56`: twice the batch;
//! * `mppi_engine_2000x40`: MPPI's default (the horizon sized for 1.5 m/s on the 3 m radius);
//! * `orca_decision`, `social_force_decision`: ORCA and the social-force robot at their
//!   defaults, told about the scene's two people (walking toward the robot at 1 m/s); their
//!   static obstacles are the costmap's other lethal cells.
//!
//! MPPI keeps its warm start between iterations, as between control periods. Run on one
//! core: `taskset -c 0 cargo bench -p nav_core_planners --bench local_planners`.
use criterion::{criterion_group, criterion_main, Criterion};
use nav_core_planners::{
    CostmapView, DwaConfig, DwaPlanner, LocalPlanner, MppiConfig, MppiPlanner, OrcaPlanner,
    OrcaPlannerConfig, PersonState, SocialForcePlanner, SocialForcePlannerConfig,
};
use std::hint::black_box;

#[path = "../tests/support/mod.rs"]
mod support;

fn bench_local_planners(c: &mut Criterion) {
    let (g, corridor, path) = support::corridor_scene();
    let map = CostmapView::new(&corridor, g.size, g.res).unwrap();
    let vel = [0.8f32, 0.1f32];
    let goal = path[20];
    let mut dwa = DwaPlanner::new(DwaConfig::default()).unwrap();
    c.bench_function("dwa_decision", |b| {
        b.iter(|| {
            dwa.plan(&map, black_box(&path), black_box(goal), black_box(vel))
                .unwrap()
        })
    });
    // The project's robot (MPPI's default) at Nav2's batch and horizon, twice the batch,
    // and the horizon the project's costmap holds at 1.5 m/s (the default).
    let nav2 = MppiConfig::nav2();
    for (name, cfg) in [
        (
            "mppi_nav2_2000x56",
            MppiConfig {
                batch_size: nav2.batch_size,
                time_steps: nav2.time_steps,
                ..MppiConfig::default()
            },
        ),
        (
            "mppi_nav2_4000x56",
            MppiConfig {
                batch_size: 2 * nav2.batch_size,
                time_steps: nav2.time_steps,
                ..MppiConfig::default()
            },
        ),
        ("mppi_engine_2000x40", MppiConfig::default()),
    ] {
        let mut mppi = MppiPlanner::new(cfg).unwrap();
        c.bench_function(name, |b| {
            b.iter(|| {
                mppi.plan(&map, black_box(&path), black_box(goal), black_box(vel))
                    .unwrap()
            })
        });
    }
    // The scene's two people (support::corridor_scene's rings), walking toward the robot.
    let people = [
        PersonState {
            position: [1.2, -0.45],
            velocity: [-1.0, 0.0],
            radius: 0.2,
        },
        PersonState {
            position: [2.4, 0.9],
            velocity: [-0.9, -0.3],
            radius: 0.2,
        },
    ];
    let mut orca = OrcaPlanner::new(OrcaPlannerConfig::default()).unwrap();
    let mut social_force = SocialForcePlanner::new(SocialForcePlannerConfig::default()).unwrap();
    let people_planners: [(&str, &mut dyn LocalPlanner); 2] = [
        ("orca_decision", &mut orca),
        ("social_force_decision", &mut social_force),
    ];
    for (name, planner) in people_planners {
        planner.set_people(&people);
        c.bench_function(name, |b| {
            b.iter(|| {
                planner
                    .plan(&map, black_box(&path), black_box(goal), black_box(vel))
                    .unwrap()
            })
        });
    }
}

criterion_group!(benches, bench_local_planners);
criterion_main!(benches);
