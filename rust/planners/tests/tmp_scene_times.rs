use nav_core_planners::{CostmapView, DwaConfig, DwaPlanner};
#[path = "support/mod.rs"]
mod support;
#[test]
fn times() {
    let (scenes, size, res) = support::recorded_scenes();
    let mut planner = DwaPlanner::new(DwaConfig::default()).unwrap();
    let mut rows = vec![];
    for (i, s) in scenes.iter().enumerate() {
        let map = CostmapView::new(&s.costmap, size, res).unwrap();
        let t = std::time::Instant::now();
        let mut r = None;
        for _ in 0..50 {
            r = Some(planner.plan(&map, &s.path, s.goal, s.velocity).unwrap());
        }
        let us = t.elapsed().as_secs_f64() * 1e6 / 50.0;
        let r = r.unwrap();
        rows.push((us, i, r.legal, s.velocity, s.path.len()));
    }
    rows.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    let mean: f64 = rows.iter().map(|r| r.0).sum::<f64>() / rows.len() as f64;
    println!("mean {mean:.1} us");
    let il: Vec<_> = rows.iter().filter(|r| !r.2).map(|r| r.0).collect();
    println!(
        "illegal n={} mean {:.1}",
        il.len(),
        il.iter().sum::<f64>() / il.len() as f64
    );
    for r in rows.iter().take(15) {
        println!(
            "{:.1} us scene {} legal {} vel {:?} path {}",
            r.0, r.1, r.2, r.3, r.4
        );
    }
}
