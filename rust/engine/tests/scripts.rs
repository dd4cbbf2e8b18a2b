//! Scripted pedestrians follow their scripts, and a world without scripts is what it was.
use nav_core_engine::{PedestrianScript, ScriptEnd, ScriptPoint, World, WorldConfig};

mod common;
use common::room;

fn config(n: usize) -> WorldConfig {
    let mut cfg = WorldConfig::default();
    cfg.crowd.n_pedestrians = n;
    cfg
}

fn point(x: f32, y: f32, wait: f32) -> ScriptPoint {
    ScriptPoint { pos: [x, y], wait }
}

fn run(world: &mut World, steps: usize) -> Vec<Vec<[f32; 4]>> {
    (0..steps)
        .map(|_| {
            world.step(0.0, 0.0).unwrap();
            world.pedestrians()
        })
        .collect()
}

#[test]
fn empty_scripts_change_nothing() {
    let map = room();
    let mut a = World::new(map.clone(), config(4), 7).unwrap();
    let mut b = World::new(map, config(4), 7).unwrap();
    b.set_scripts(Vec::new()).unwrap();
    for w in [&mut a, &mut b] {
        w.reset([1.0, 1.0, 0.0], [19.0, 5.0], Some(3)).unwrap();
    }
    assert_eq!(run(&mut a, 60), run(&mut b, 60));
}

#[test]
fn a_scripted_person_walks_its_waypoints_after_its_delay_and_stops() {
    let mut world = World::new(room(), config(0), 1).unwrap();
    world
        .set_scripts(vec![PedestrianScript {
            start: [4.0, 3.0],
            waypoints: vec![point(10.0, 3.0, 2.0), point(16.0, 4.0, 0.0)],
            speed: 1.0,
            delay: 1.5,
            end: ScriptEnd::Stop,
            ..PedestrianScript::default()
        }])
        .unwrap();
    world.reset([1.0, 1.0, 0.0], [19.0, 5.0], Some(2)).unwrap();
    assert_eq!(world.desired_speeds()[0], 1.0);
    let rows = run(&mut world, 250);
    // Stands during the delay.
    let at = |k: usize| [rows[k][0][0], rows[k][0][1]];
    assert!((at(12)[0] - 4.0).abs() < 0.05, "{:?}", at(12));
    // Reaches the first point, waits there, then the last, and stays.
    let first = rows
        .iter()
        .position(|r| (r[0][0] - 10.0).hypot(r[0][1] - 3.0) < 0.2)
        .expect("reaches (10, 3)");
    assert!((60..90).contains(&first), "reached at step {first}");
    let later = at(first + 15);
    assert!(
        (later[0] - 10.0).hypot(later[1] - 3.0) < 0.3,
        "waits at (10, 3): {later:?}"
    );
    let end = at(249);
    assert!(
        (end[0] - 16.0).hypot(end[1] - 4.0) < 0.3,
        "stands at the end: {end:?}"
    );
    let speed = rows[249][0][2].hypot(rows[249][0][3]);
    assert!(speed < 0.1, "standing still: {speed}");
}

#[test]
fn the_scripted_people_come_first_then_the_crowd() {
    let mut world = World::new(room(), config(3), 1).unwrap();
    world
        .set_scripts(vec![PedestrianScript {
            start: [4.0, 3.0],
            speed: 0.5,
            ..PedestrianScript::default()
        }])
        .unwrap();
    world.reset([1.0, 1.0, 0.0], [19.0, 5.0], Some(2)).unwrap();
    let p = world.pedestrians();
    assert_eq!(p.len(), 4);
    assert_eq!([p[0][0], p[0][1]], [4.0, 3.0]);
    assert_eq!(world.desired_speeds()[0], 0.5);
    // The crowd keeps 1 m from the scripted person.
    for q in &p[1..] {
        assert!((q[0] - 4.0).hypot(q[1] - 3.0) >= 1.0);
    }
}

#[test]
fn a_standing_person_holds_its_spot_and_a_loop_goes_round() {
    let mut world = World::new(room(), config(0), 1).unwrap();
    world
        .set_scripts(vec![
            PedestrianScript {
                start: [6.0, 4.5],
                ..PedestrianScript::default()
            },
            PedestrianScript {
                start: [12.0, 2.0],
                waypoints: vec![point(16.0, 2.0, 0.0), point(12.0, 2.0, 0.0)],
                speed: 1.2,
                end: ScriptEnd::Loop,
                ..PedestrianScript::default()
            },
        ])
        .unwrap();
    world.reset([1.0, 1.0, 0.0], [19.0, 5.0], Some(2)).unwrap();
    let rows = run(&mut world, 300);
    for r in &rows {
        assert!((r[0][0] - 6.0).hypot(r[0][1] - 4.5) < 0.05);
    }
    // The loop passes x = 16 more than once in 30 s (8 m a lap at 1.2 m/s).
    let near_end: Vec<usize> = (1..rows.len())
        .filter(|&k| rows[k][1][0] > 15.4 && rows[k - 1][1][0] <= 15.4)
        .collect();
    assert!(near_end.len() >= 2, "laps: {near_end:?}");
}

#[test]
fn a_group_walks_side_by_side_and_a_bad_script_names_its_field() {
    let mut world = World::new(room(), config(0), 1).unwrap();
    let pair = |y: f32| PedestrianScript {
        start: [3.0, y],
        waypoints: vec![point(17.0, y, 0.0)],
        speed: 0.6,
        group: 1,
        ..PedestrianScript::default()
    };
    world.set_scripts(vec![pair(2.7), pair(3.3)]).unwrap();
    world.reset([1.0, 1.0, 0.0], [19.0, 5.0], Some(2)).unwrap();
    let rows = run(&mut world, 150);
    for r in &rows {
        let gap = (r[0][0] - r[1][0]).hypot(r[0][1] - r[1][1]);
        assert!((gap - 0.6).abs() < 0.1, "the pair keeps together: {gap}");
    }
    let bad = PedestrianScript {
        speed: -1.0,
        ..PedestrianScript::default()
    };
    let err = world
        .set_scripts(vec![PedestrianScript::default(), bad])
        .unwrap_err();
    assert!(err.to_string().contains("people[1].speed"), "{err}");
    world
        .set_scripts(vec![PedestrianScript {
            start: [0.05, 0.05],
            ..PedestrianScript::default()
        }])
        .unwrap();
    let err = world
        .reset([1.0, 1.0, 0.0], [19.0, 5.0], Some(2))
        .unwrap_err();
    assert!(err.to_string().contains("people[0].start"), "{err}");
}
