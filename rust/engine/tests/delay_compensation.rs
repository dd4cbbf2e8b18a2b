//! Actuation-delay compensation (docs/robustness.md, "Delay compensation"): the prediction is
//! where the delayed robot gets to, the scan seen from there is the scan measured there, and
//! with the setting off (or no delay) the task is what it was.
use nav_core_engine::delay::{predict_motion, relative_pose, scan_from};
use nav_core_engine::task::{NavTask, TaskConfig};
use nav_core_engine::{PerturbConfig, World, WorldConfig};

mod common;
use common::room;

fn delayed(k: u32) -> WorldConfig {
    let mut cfg = WorldConfig::default();
    cfg.crowd.n_pedestrians = 0;
    cfg.perturb = PerturbConfig {
        delay_steps: k,
        ..PerturbConfig::default()
    };
    cfg
}

/// Commands that change every step: accelerating, braking and turning both ways.
fn commands(n: usize) -> Vec<[f32; 2]> {
    (0..n)
        .map(|t| {
            let t = t as f32;
            [0.7 + 0.6 * (0.41 * t).sin(), 1.2 * (0.29 * t).cos()]
        })
        .collect()
}

#[test]
fn the_prediction_is_the_pose_and_velocity_the_delayed_robot_reaches() {
    for k in 1..=3usize {
        let cfg = delayed(k as u32);
        let mut w = World::new(room(), cfg, 3).unwrap();
        w.reset([3.0, 3.0, 0.0], [18.0, 3.0], Some(3)).unwrap();
        let cmds = commands(30);
        let mut in_flight = Vec::new();
        let mut predicted = Vec::new();
        let mut reached = Vec::new();
        for c in &cmds {
            w.commands_in_flight(&mut in_flight);
            assert_eq!(in_flight.len(), k, "k {k}: commands in flight");
            predicted.push(predict_motion(
                w.robot_pose(),
                w.robot_velocity(),
                &in_flight,
                &cfg.robot,
                cfg.timing.control_period,
                cfg.timing.substeps,
            ));
            w.step(c[0], c[1]).unwrap();
            reached.push((w.robot_pose(), w.robot_velocity()));
        }
        // Given before step t, the commands in flight have all applied after step t + k - 1,
        // whatever was given from t on.
        let mut worst = (0.0f32, 0.0f32, 0.0f32);
        for t in 0..cmds.len() - k {
            let ((pose, drive), (truth, v)) = (predicted[t], reached[t + k - 1]);
            worst.0 = worst.0.max((truth[0] - pose[0]).hypot(truth[1] - pose[1]));
            worst.1 = worst.1.max((truth[2] - pose[2]).abs());
            worst.2 = worst
                .2
                .max((v[0] - drive[0]).abs().max((v[1] - drive[1]).abs()));
        }
        assert!(
            worst.0 < 1e-3 && worst.1 < 1e-4 && worst.2 < 1e-5,
            "k {k}: worst error {worst:?}"
        );
        // and it is not the pose now: the robot moves meanwhile
        let (a, b) = (reached[20].0, reached[20 - k].0);
        let moved = (a[0] - b[0]).hypot(a[1] - b[1]);
        assert!(moved > 0.05, "k {k}: moved {moved} m");
    }
}

#[test]
fn the_scan_seen_from_the_predicted_pose_is_the_scan_measured_there() {
    let cfg = delayed(2);
    let run = |extra: usize| {
        let mut w = World::new(room(), cfg, 1).unwrap();
        // Toward the near wall at an angle, with a turn: the returns move and spread.
        w.reset([14.0, 2.0, 0.6], [18.0, 3.0], Some(1)).unwrap();
        for c in [[0.8, 0.3], [1.0, 0.4], [1.0, -0.2]] {
            w.step(c[0], c[1]).unwrap();
        }
        for _ in 0..extra {
            w.step(0.0, 0.0).unwrap();
        }
        w
    };
    let w = run(0);
    let mut in_flight = Vec::new();
    w.commands_in_flight(&mut in_flight);
    let (ahead, _) = predict_motion(
        w.robot_pose(),
        w.robot_velocity(),
        &in_flight,
        &cfg.robot,
        cfg.timing.control_period,
        cfg.timing.substeps,
    );
    let l = cfg.lidar;
    let mut seen = Vec::new();
    scan_from(
        w.scan(),
        l.angle_min,
        l.angle_increment,
        relative_pose(w.robot_pose(), ahead),
        &mut seen,
    );
    // The same world two periods on: at the predicted pose, a fresh scan.
    let there = run(2);
    let p = there.robot_pose();
    assert!(
        (p[0] - ahead[0]).hypot(p[1] - ahead[1]) < 1e-3,
        "{p:?} vs {ahead:?}"
    );
    let measured = there.scan();
    let near: Vec<usize> = (0..measured.len()).filter(|&i| measured[i] < 3.0).collect();
    assert!(near.len() > 100, "the walls are in view");
    let mut worst = 0.0f32;
    for &i in &near {
        worst = worst.max((seen[i] - measured[i]).abs());
    }
    // Beams graze the room's corners differently from the two poses: a few cm at most.
    assert!(
        worst < 0.05,
        "worst range error {worst} m over {} beams",
        near.len()
    );
    let nearest = |r: &[f32]| {
        r.iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(f32::INFINITY, f32::min)
    };
    assert!((nearest(&seen) - nearest(measured)).abs() < 0.01);
}

/// Steps a task with the references it offers (the safe action) and returns its trace.
fn trace(cfg: WorldConfig, task: TaskConfig, steps: usize) -> Vec<([f32; 2], [f32; 2], f32)> {
    let w = World::new(room(), cfg, 7).unwrap();
    let mut t = NavTask::new(w, task).unwrap();
    t.reset([2.5, 3.0, 0.0], [17.0, 3.5], Some(7)).unwrap();
    let mut out = Vec::new();
    for _ in 0..steps {
        let e = t.expert_action();
        out.push((e, t.safe_action(), t.scan_clearance()));
        let info = t.step(e).unwrap();
        if info.terminated || info.truncated {
            break;
        }
    }
    out
}

#[test]
fn without_a_delay_compensation_changes_nothing() {
    let on = TaskConfig {
        delay_compensation: 1,
        ..TaskConfig::default()
    };
    assert_eq!(
        trace(delayed(0), on, 120),
        trace(delayed(0), TaskConfig::default(), 120),
        "compensation with nothing in flight must be the plain control step"
    );
}

#[test]
fn with_a_delay_compensation_changes_the_decisions() {
    let on = TaskConfig {
        delay_compensation: 1,
        ..TaskConfig::default()
    };
    let plain = trace(delayed(2), TaskConfig::default(), 60);
    let compensated = trace(delayed(2), on, 60);
    assert_ne!(plain, compensated);
}

#[test]
fn the_setting_is_range_checked() {
    let bad = TaskConfig {
        delay_compensation: 2,
        ..TaskConfig::default()
    };
    let err = bad.validate().unwrap_err().to_string();
    assert!(err.contains("task.delay_compensation"), "{err}");
}
