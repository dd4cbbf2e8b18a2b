//! Hot-path benchmarks on the built-in hospital: scan, social force, costmap, A*, full step.
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
mod support;

use nav_core_engine::sensing::{scan_into, Disc};
use nav_core_engine::{
    AStar, BatchWorld, CostmapBuilder, CostmapConfig, CrowdModel, LidarConfig, NavTask, StaticMap,
    TaskConfig, World, WorldConfig,
};
use rand::SeedableRng;
use support::maps::hospital;

fn places() -> Vec<[f32; 2]> {
    // Room centres of the built-in hospital (hospital_places.yaml): two far-apart ones first.
    let text = include_str!("../../../python/nav_core/data/hospital_places.yaml");
    text.lines()
        .filter_map(|l| {
            let (_, rest) = l.split_once(':')?;
            let rest = rest.trim().trim_start_matches('[').trim_end_matches(']');
            let (x, y) = rest.split_once(',')?;
            Some([x.trim().parse().ok()?, y.trim().parse().ok()?])
        })
        .collect()
}

fn static_map(n: usize) -> (Arc<StaticMap>, WorldConfig) {
    let mut cfg = WorldConfig::default();
    cfg.crowd.n_pedestrians = n;
    (
        Arc::new(StaticMap::new(hospital(), places(), &cfg).unwrap()),
        cfg,
    )
}

fn farthest_pair(p: &[[f32; 2]]) -> ([f32; 2], [f32; 2]) {
    let mut best = (p[0], p[1], 0.0);
    for a in p {
        for b in p {
            let d = (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
            if d > best.2 {
                best = (*a, *b, d);
            }
        }
    }
    (best.0, best.1)
}

fn benches(c: &mut Criterion) {
    let (map, cfg) = static_map(12);
    let mut world = World::new(map.clone(), cfg, 0).unwrap();
    for _ in 0..20 {
        world.step(0.8, 0.2).unwrap();
    }
    let pose = world.robot_pose();
    let discs: Vec<Disc> = world
        .pedestrians()
        .iter()
        .map(|p| Disc {
            center: [p[0], p[1]],
            radius: 0.25,
        })
        .collect();
    let lidar = LidarConfig::default();
    let mut out = vec![0.0; lidar.n_beams];
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
    c.bench_function("scan_720_beams_12_people", |b| {
        b.iter(|| scan_into(&lidar, &map.walls, &discs, pose, &mut rng, &mut out))
    });

    let mut cm = CostmapBuilder::new(CostmapConfig::default()).unwrap();
    let scan = world.scan().to_vec();
    let mut img = vec![0u8; 3600];
    c.bench_function("costmap_60x60_inflated", |b| {
        b.iter(|| cm.build(&scan, lidar.angle_min, lidar.angle_increment, &mut img))
    });

    let (s, g) = farthest_pair(&map.places);
    let mut astar = AStar::new();
    c.bench_function("astar_farthest_rooms_hospital", |b| {
        b.iter(|| astar.plan(&map.robot_costs, s, g, 0.6).unwrap())
    });

    for n in [12usize, 100] {
        let (map_n, cfg_n) = static_map(n);
        let mut w = World::new(map_n, cfg_n, 1).unwrap();
        c.bench_function(&format!("crowd_step_{n}_pedestrians"), |b| {
            b.iter(|| w.crowd_only_step())
        });
        // A mixed crowd (crowd.reaction.*, crowd.kind.*): a sixth each of the six reactions,
        // a fifth each of patients, staff and trolleys.
        let (map_n, mut cfg_n) = static_map(n);
        let r = &mut cfg_n.crowd.reaction;
        (r.impassive, r.surprised, r.curious, r.scared, r.threatening) =
            (1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0);
        let k = &mut cfg_n.crowd.kind;
        (k.patient, k.staff, k.trolley) = (0.2, 0.2, 0.2);
        let mut w = World::new(map_n, cfg_n, 1).unwrap();
        c.bench_function(&format!("crowd_step_{n}_pedestrians_mixed"), |b| {
            b.iter(|| w.crowd_only_step())
        });
        // The other pedestrian models (crowd.model): the same crowd, moved by each.
        for (name, model) in CrowdModel::ALL.iter().skip(1) {
            let (map_n, mut cfg_n) = static_map(n);
            cfg_n.crowd.model = *model;
            let mut w = World::new(map_n, cfg_n, 1).unwrap();
            c.bench_function(&format!("crowd_step_{n}_pedestrians_{name}"), |b| {
                b.iter(|| w.crowd_only_step())
            });
        }
        // Walking groups, conversations and a queue (world/groups.rs) in the social force.
        let (map_n, mut cfg_n) = static_map(n);
        cfg_n.crowd.groups.fraction = 0.5;
        cfg_n.crowd.groups.conversations = n.div_ceil(12);
        cfg_n.crowd.groups.queues = 1;
        cfg_n.crowd.groups.queue_length = 3;
        let mut w = World::new(map_n, cfg_n, 1).unwrap();
        c.bench_function(&format!("crowd_step_{n}_pedestrians_groups"), |b| {
            b.iter(|| w.crowd_only_step())
        });
        // The headway rule (world/headway.rs) at its calibrated values, in the social force.
        let (map_n, mut cfg_n) = static_map(n);
        cfg_n.crowd.headway.time = 0.2;
        cfg_n.crowd.headway.min_gap = 0.0;
        let mut w = World::new(map_n, cfg_n, 1).unwrap();
        c.bench_function(&format!("crowd_step_{n}_pedestrians_headway"), |b| {
            b.iter(|| w.crowd_only_step())
        });
    }

    let mut w = World::new(map.clone(), cfg, 2).unwrap();
    c.bench_function("full_world_step_12_pedestrians", |b| {
        b.iter(|| w.step(0.8, 0.1).unwrap())
    });

    // The env's step: the world, then the control step (the expert's planner, the safe layer),
    // driving the expert; a new episode whenever one ends.
    let rooms = places();
    let (start, goal) = ([rooms[0][0], rooms[0][1], 0.0], rooms[1]);
    let world = World::new(map.clone(), cfg, 3).unwrap();
    let mut task = NavTask::new(world, TaskConfig::for_world(&cfg)).unwrap();
    task.reset(start, goal, Some(3)).unwrap();
    c.bench_function("task_step_12_pedestrians", |b| {
        b.iter(|| match task.step(task.expert_action()) {
            Ok(info) if !(info.terminated || info.truncated) => {}
            _ => task.reset(start, goal, Some(3)).unwrap(),
        })
    });

    let mut batch = BatchWorld::new(
        (0..16)
            .map(|s| World::new(map.clone(), cfg, s).unwrap())
            .collect(),
    );
    let acts = vec![[0.8f32, 0.1f32]; 16];
    c.bench_function("batch16_world_step", |b| {
        b.iter(|| batch.step(&acts).unwrap())
    });
}

criterion_group! {
    name = engine;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = benches
}
criterion_main!(engine);
