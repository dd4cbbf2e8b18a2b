use std::sync::Arc;
use std::time::Instant;
use nav_core_engine::testmaps::hospital;
use nav_core_engine::{StaticMap, World, WorldConfig};
fn main() {
    let mut cfg = WorldConfig::default();
    for beams in [8usize, 720] {
    for n in [0usize, 12] {
        cfg.crowd.n_pedestrians = n;
        cfg.lidar.n_beams = beams;
        cfg.lidar.angle_increment = 6.28 / beams as f32;
            let map = Arc::new(StaticMap::new(hospital(), vec![], &cfg).unwrap());
            let mut w = World::new(map, cfg, 0).unwrap();
            let t = Instant::now();
            for _ in 0..2000 { w.step(0.5, 0.3).unwrap(); }
            println!("beams {beams} peds {n}: {:.1} us/step  pose {:?}", t.elapsed().as_secs_f64() / 2000.0 * 1e6, w.robot_pose());
    }
    }
}
