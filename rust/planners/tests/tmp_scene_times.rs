use nav_core_planners::{CostmapView, DwaConfig, DwaPlanner};
#[path = "support/mod.rs"]
mod support;
#[test]
fn times() {
    let (scenes, size, res) = support::recorded_scenes();
    let mut planner = DwaPlanner::new(DwaConfig::default()).unwrap();
    let maps: Vec<_> = scenes
        .iter()
        .map(|s| CostmapView::new(&s.costmap, size, res).unwrap())
        .collect();
    let mut best = f64::MAX;
    for _ in 0..10 {
        let t = std::time::Instant::now();
        for _ in 0..30 {
            for (s, map) in scenes.iter().zip(&maps) {
                std::hint::black_box(planner.plan(map, &s.path, s.goal, s.velocity).unwrap());
            }
        }
        best = best.min(t.elapsed().as_secs_f64() * 1e6 / 30.0 / scenes.len() as f64);
    }
    println!("min mean {:.1} us", best);
}
