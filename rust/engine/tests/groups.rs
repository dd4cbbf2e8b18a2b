//! People together (world/groups.rs, world/queues.rs): a walking group stays together and
//! passes a pillar on one side, a conversation stands facing its centre while a passer-by
//! walks around it, a queue serves people in the order they joined.
use std::sync::Arc;

use nav_core_engine::{
    ConversationSpec, CrowdModel, Grid, QueueSpec, StaticMap, World, WorldConfig,
};

/// A `w` m x `h` m room with walls around it, `pillars` (x0, y0, x1, y1) inside, and `places`.
fn room(
    cfg: &WorldConfig,
    w: f32,
    h: f32,
    pillars: &[[f32; 4]],
    places: Vec<[f32; 2]>,
) -> Arc<StaticMap> {
    let res = 0.1f32;
    let (cols, rows) = ((w / res).round() as usize, (h / res).round() as usize);
    let mut obstacle = vec![false; cols * rows];
    for r in 0..rows {
        for c in 0..cols {
            let (x, y) = ((c as f32 + 0.5) * res, (r as f32 + 0.5) * res);
            let wall = r < 2 || c < 2 || r >= rows - 2 || c >= cols - 2;
            let pillar = pillars
                .iter()
                .any(|p| x >= p[0] && x <= p[2] && y >= p[1] && y <= p[3]);
            obstacle[r * cols + c] = wall || pillar;
        }
    }
    let grid = Grid::new(cols, rows, res, [0.0, 0.0], obstacle).unwrap();
    Arc::new(StaticMap::new(grid, places, cfg).unwrap())
}

fn xy(p: [f32; 4]) -> [f32; 2] {
    [p[0], p[1]]
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// A world whose crowd of 3 walks as one group of 3 (the first seed that draws that size).
fn group_of_three(model: CrowdModel) -> (World, Vec<usize>) {
    let mut cfg = WorldConfig::default();
    cfg.crowd.model = model;
    cfg.crowd.n_pedestrians = 3;
    cfg.crowd.groups.fraction = 1.0;
    cfg.crowd.groups.size_max = 3;
    let map = room(
        &cfg,
        30.0,
        8.0,
        &[[14.7, 3.7, 15.3, 4.3]],
        vec![[3.0, 4.0], [27.0, 4.0]],
    );
    for seed in 0..20 {
        let w = World::new(map.clone(), cfg, seed).unwrap();
        if let Some(g) = w.walking_groups().into_iter().find(|g| g.len() == 3) {
            return (w, g);
        }
    }
    panic!("no seed drew a group of 3");
}

#[test]
fn a_walking_group_stays_together_and_passes_a_pillar_on_one_side() {
    for model in [CrowdModel::SocialForce, CrowdModel::Ttc] {
        let (mut w, group) = group_of_three(model);
        w.reset([1.0, 1.0, 0.0], [1.0, 1.0], None).unwrap();
        let starts = [[3.0, 4.0], [3.0, 3.25], [3.0, 4.75]];
        for (k, &m) in group.iter().enumerate() {
            w.set_pedestrian(m, starts[k], [0.0, 0.0], None, Some(1.2))
                .unwrap();
        }
        // The leader plans around the pillar; the others take its path.
        w.send_pedestrian(group[0], [27.0, 4.0]).unwrap();
        let mut spread: f32 = 0.0;
        let mut side_y = [f32::NAN; 3];
        let mut arrived = [f32::NAN; 3];
        for step in 0..600 {
            w.step(0.0, 0.0).unwrap();
            let t = step as f32 * 0.1;
            let p = w.pedestrians();
            let com = group.iter().fold([0.0, 0.0], |c, &m| {
                [c[0] + p[m][0] / 3.0, c[1] + p[m][1] / 3.0]
            });
            if t > 2.0 && arrived.iter().all(|a| a.is_nan()) {
                for &m in &group {
                    spread = spread.max(dist(xy(p[m]), com));
                }
            }
            for (k, &m) in group.iter().enumerate() {
                if side_y[k].is_nan() && p[m][0] > 15.0 {
                    side_y[k] = p[m][1];
                }
                if arrived[k].is_nan() && p[m][0] > 25.0 {
                    arrived[k] = t;
                }
            }
        }
        assert!(
            arrived.iter().all(|a| a.is_finite()),
            "{model:?}: not all arrived: {arrived:?}"
        );
        assert!(
            spread < 1.2,
            "{model:?}: a member was {spread} m from the group's centre"
        );
        let above = side_y.iter().all(|&y| y > 4.0);
        let below = side_y.iter().all(|&y| y < 4.0);
        assert!(
            above || below,
            "{model:?}: the group split around the pillar: {side_y:?}"
        );
        let first = arrived.iter().cloned().fold(f32::INFINITY, f32::min);
        let last = arrived.iter().cloned().fold(0.0, f32::max);
        eprintln!(
            "{model:?}: spread {spread:.2} m, y at the pillar {side_y:?}, arrivals {arrived:?} s"
        );
        assert!(
            last - first < 3.0,
            "{model:?}: arrivals {arrived:?} s apart"
        );
    }
}

#[test]
fn without_group_forces_the_same_people_drift_apart() {
    // The spread above can fail: three people walking the same way at 0.7, 1.1 and 1.5 m/s
    // drift apart when they are not a group.
    let mut cfg = WorldConfig::default();
    cfg.crowd.n_pedestrians = 3;
    let map = room(
        &cfg,
        30.0,
        8.0,
        &[[14.7, 3.7, 15.3, 4.3]],
        vec![[3.0, 4.0], [27.0, 4.0]],
    );
    let mut w = World::new(map, cfg, 0).unwrap();
    w.reset([1.0, 1.0, 0.0], [1.0, 1.0], None).unwrap();
    assert!(w.walking_groups().is_empty());
    let starts = [[3.0, 4.0], [3.0, 3.25], [3.0, 4.75]];
    for (k, start) in starts.iter().enumerate() {
        w.set_pedestrian(k, *start, [0.0, 0.0], None, Some(0.7 + 0.4 * k as f32))
            .unwrap();
        w.send_pedestrian(k, [27.0, 4.0]).unwrap();
    }
    let mut spread: f32 = 0.0;
    for _ in 0..150 {
        w.step(0.0, 0.0).unwrap();
        let p = w.pedestrians();
        let com = (0..3).fold([0.0, 0.0], |c, m| {
            [c[0] + p[m][0] / 3.0, c[1] + p[m][1] / 3.0]
        });
        for q in &p {
            spread = spread.max(dist(xy(*q), com));
        }
    }
    eprintln!("without group forces: spread {spread:.2} m");
    assert!(
        spread > 1.2,
        "people at 0.7 and 1.5 m/s stayed within {spread} m of their centre"
    );
}

#[test]
fn groups_are_deterministic_by_seed_and_off_by_default() {
    let mut cfg = WorldConfig::default();
    cfg.crowd.n_pedestrians = 12;
    let map = room(
        &cfg,
        20.0,
        10.0,
        &[],
        vec![[3.0, 3.0], [17.0, 7.0], [10.0, 5.0]],
    );
    let run = |cfg: WorldConfig, seed| {
        let mut w = World::new(map.clone(), cfg, seed).unwrap();
        for _ in 0..150 {
            w.step(0.3, 0.2).unwrap();
        }
        (w.pedestrians(), w.walking_groups().len())
    };
    let plain = run(cfg, 4);
    assert_eq!(plain.1, 0);
    let mut on = cfg;
    on.crowd.groups.fraction = 0.6;
    on.crowd.groups.leave_rate = 0.05;
    on.crowd.groups.join_rate = 0.05;
    on.crowd.groups.conversations = 1;
    on.crowd.groups.queues = 1;
    let (a, b) = (run(on, 4), run(on, 4));
    assert_eq!(a, b, "same seed, different crowd");
    assert!(a.1 >= 1, "no walking group formed");
    assert_ne!(a.0, plain.0, "the groups changed nothing");
}

#[test]
fn a_conversation_stands_facing_its_centre_while_a_passer_by_walks_around() {
    for model in [CrowdModel::SocialForce, CrowdModel::Ttc, CrowdModel::Orca] {
        let mut cfg = WorldConfig::default();
        cfg.crowd.model = model;
        cfg.crowd.n_pedestrians = 1;
        let map = room(&cfg, 20.0, 10.0, &[], vec![[3.0, 3.0], [17.0, 7.0]]);
        let mut w = World::new(map, cfg, 1).unwrap();
        let centre = [10.0, 5.0];
        let spec = ConversationSpec {
            centre,
            size: 3,
            duration: 0.0,
            radius: None,
        };
        w.set_gatherings(vec![spec], vec![]).unwrap();
        w.reset([1.0, 1.0, 0.0], [1.0, 1.0], Some(1)).unwrap();
        let (_, members) = w.conversations()[0].clone();
        assert_eq!(members, vec![1, 2, 3]);
        let spots: Vec<[f32; 2]> = members.iter().map(|&m| xy(w.pedestrians()[m])).collect();
        let radius = dist(spots[0], centre);
        // The passer-by's path runs straight through the o-space.
        w.set_pedestrian(0, [3.0, 5.05], [0.0, 0.0], Some([17.0, 5.0]), Some(1.3))
            .unwrap();
        let (mut moved, mut heading_error, mut closest, mut reached) =
            (0.0f32, 0.0f32, f32::INFINITY, 0.0f32);
        for step in 0..300 {
            w.step(0.0, 0.0).unwrap();
            let p = w.pedestrians();
            let h = w.pedestrian_headings();
            for (k, &m) in members.iter().enumerate() {
                moved = moved.max(dist(xy(p[m]), spots[k]));
                if step >= 10 {
                    let want = (centre[1] - p[m][1]).atan2(centre[0] - p[m][0]);
                    heading_error =
                        heading_error.max(nav_core_engine::world::wrap_angle(h[m] - want).abs());
                }
            }
            closest = closest.min(dist(xy(p[0]), centre));
            if std::env::var("DEBUG_GROUPS").is_ok() && step % 10 == 0 {
                eprintln!(
                    "{model:?} t={step} passer={:?} moved={moved} members={:?}",
                    p[0],
                    members.iter().map(|&m| p[m]).collect::<Vec<_>>()
                );
            }
            reached = reached.max(p[0][0]);
        }
        eprintln!("{model:?}: members moved {moved:.3} m, heading error {heading_error:.3} rad, passer-by {closest:.2} m from the centre (circle {radius:.2} m)");
        assert!(
            reached > 16.0,
            "{model:?}: the passer-by got to x = {reached}"
        );
        assert!(
            moved < 0.2,
            "{model:?}: a member moved {moved} m off its spot"
        );
        assert!(
            heading_error < 0.2,
            "{model:?}: a member faced {heading_error} rad off the centre"
        );
        assert!(
            closest > radius + 0.3,
            "{model:?}: the passer-by came {closest} m from the centre (members' circle {radius} m)"
        );
    }
}

#[test]
fn a_queue_serves_people_in_the_order_they_joined() {
    let mut cfg = WorldConfig::default();
    cfg.crowd.n_pedestrians = 6;
    cfg.crowd.groups.queue_join_rate = 0.5;
    let map = room(
        &cfg,
        20.0,
        10.0,
        &[],
        vec![[3.0, 3.0], [17.0, 7.0], [4.0, 8.0]],
    );
    let mut w = World::new(map, cfg, 3).unwrap();
    let head = [10.0, 8.5];
    let spec = QueueSpec {
        head,
        direction: Some([0.0, -1.0]),
        length: 4,
        service_time: 4.0,
        spacing: None,
    };
    w.set_gatherings(vec![], vec![spec]).unwrap();
    w.reset([1.0, 1.0, 0.0], [1.0, 1.0], Some(3)).unwrap();
    assert_eq!(w.queues()[0], vec![6, 7, 8, 9]);
    let mut checked = 0;
    for _ in 0..1200 {
        let before = w.queues()[0].clone();
        let p = w.pedestrians();
        let seen = w.queue_events().len();
        w.step(0.0, 0.0).unwrap();
        for e in &w.queue_events()[seen..] {
            if !e.served {
                continue;
            }
            // The one served stood at the front: nearer the head than everyone behind it.
            let d = dist(xy(p[e.person]), head);
            assert!(d < 0.4, "person {} served {d} m from the head", e.person);
            for &m in &before {
                if m != e.person {
                    let dm = dist(xy(p[m]), head);
                    assert!(
                        dm > d + 0.1,
                        "{m} ({dm} m from the head) stood ahead of {} ({d} m) at {} s; line {before:?}",
                        e.person,
                        e.time
                    );
                }
            }
            checked += 1;
        }
    }
    let joined: Vec<usize> = w
        .queue_events()
        .iter()
        .filter(|e| !e.served)
        .map(|e| e.person)
        .collect();
    let served: Vec<usize> = w
        .queue_events()
        .iter()
        .filter(|e| e.served)
        .map(|e| e.person)
        .collect();
    eprintln!("queue: joined {joined:?}, served {served:?}");
    assert!(served.len() >= 8, "only {} served in 120 s", served.len());
    assert!(joined.len() > 4, "nobody joined: {joined:?}");
    assert_eq!(served[..], joined[..served.len()], "served out of order");
    assert_eq!(checked, served.len());
}

#[test]
fn gatherings_are_checked_against_the_map_and_completed() {
    let cfg = WorldConfig::default();
    let map = room(&cfg, 20.0, 10.0, &[[9.0, 4.0, 11.0, 6.0]], vec![[3.0, 3.0]]);
    let mut w = World::new(map, cfg, 1).unwrap();
    let conv = |centre: [f32; 2], radius: Option<f32>| ConversationSpec {
        centre,
        size: 3,
        duration: 0.0,
        radius,
    };
    let queue = |head: [f32; 2], direction: Option<[f32; 2]>, length: usize| QueueSpec {
        head,
        direction,
        length,
        service_time: 10.0,
        spacing: None,
    };
    let refused = |w: &mut World, c: Vec<ConversationSpec>, q: Vec<QueueSpec>| -> String {
        w.set_gatherings(c, q).unwrap_err().to_string()
    };
    // Off the map, inside the pillar, a circle that reaches a wall, a bad radius.
    let e = refused(&mut w, vec![conv([25.0, 5.0], None)], vec![]);
    assert!(
        e.contains("conversations[0].centre") && e.contains("outside the map"),
        "{e}"
    );
    let e = refused(&mut w, vec![conv([10.0, 5.0], None)], vec![]);
    assert!(
        e.contains("conversations[0].centre") && e.contains("inside"),
        "{e}"
    );
    let e = refused(&mut w, vec![conv([3.0, 0.5], None)], vec![]);
    assert!(e.contains("conversations[0].centre"), "{e}");
    let e = refused(&mut w, vec![conv([3.0, 5.0], Some(0.1))], vec![]);
    assert!(e.contains("conversations[0].radius"), "{e}");
    // A queue whose line runs into the pillar; one with no room in any direction.
    let e = refused(&mut w, vec![], vec![queue([7.5, 5.0], Some([1.0, 0.0]), 4)]);
    assert!(
        e.contains("queues[0]") && e.contains("place 2 in line"),
        "{e}"
    );
    let e = refused(&mut w, vec![], vec![queue([5.0, 5.0], None, 40)]);
    assert!(e.contains("queues[0].direction"), "{e}");
    let e = refused(
        &mut w,
        vec![],
        vec![queue([5.0, 5.0], None, 0), queue([5.0, 5.0], None, 3)],
    );
    assert!(e.contains("queues[0].length"), "{e}");
    // Nothing was set by a refused call; a good one is completed.
    assert!(w.gatherings().0.is_empty() && w.gatherings().1.is_empty());
    w.set_gatherings(
        vec![conv([3.0, 5.0], None)],
        vec![queue([8.5, 5.0], None, 4)],
    )
    .unwrap();
    let (c, q) = w.gatherings();
    let r = c[0].radius.unwrap();
    assert!((r - 0.8 / (2.0 * (std::f32::consts::PI / 3.0).sin())).abs() < 1e-6);
    // Beside the pillar (x from 9 m) the line does not run into it.
    let d = q[0].direction.unwrap();
    assert!(
        d[0] < 1e-3,
        "the line from beside the pillar runs into it: {d:?}"
    );
    assert_eq!(q[0].spacing, Some(cfg.crowd.groups.queue_spacing));
}

#[test]
fn a_given_radius_and_spacing_place_the_people() {
    let mut cfg = WorldConfig::default();
    cfg.crowd.n_pedestrians = 0;
    let map = room(&cfg, 20.0, 10.0, &[], vec![[3.0, 3.0]]);
    let mut w = World::new(map, cfg, 1).unwrap();
    let conv = ConversationSpec {
        centre: [5.0, 5.0],
        size: 4,
        duration: 0.0,
        radius: Some(1.2),
    };
    let q = QueueSpec {
        head: [15.0, 2.0],
        direction: Some([0.0, 2.0]),
        length: 3,
        service_time: 1e4,
        spacing: Some(1.5),
    };
    w.set_gatherings(vec![conv], vec![q]).unwrap();
    w.reset([1.0, 1.0, 0.0], [1.0, 1.0], Some(2)).unwrap();
    let p = w.pedestrians();
    for member in &p[..4] {
        assert!((dist(xy(*member), [5.0, 5.0]) - 1.2).abs() < 1e-4);
    }
    for (k, m) in (4..7).enumerate() {
        assert!(
            dist(xy(p[m]), [15.0, 2.0 + 1.5 * k as f32]) < 1e-4,
            "{:?}",
            p[m]
        );
    }
}
