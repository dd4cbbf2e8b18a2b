//! The real-robot perturbations (docs/robustness.md): each does what its setting says, each is
//! deterministic by seed and draws from its own stream (turning one on leaves the crowd's draws
//! alone), and the costmap the policy sees does not depend on the lidar's beam count.
use nav_core_engine::{PerturbConfig, World, WorldConfig};

mod common;
use common::room;

fn config(people: usize, perturb: PerturbConfig) -> WorldConfig {
    let mut cfg = WorldConfig::default();
    cfg.crowd.n_pedestrians = people;
    cfg.perturb = perturb;
    cfg
}

fn world(cfg: WorldConfig, seed: u64) -> World {
    let mut w = World::new(room(), cfg, seed).unwrap();
    w.reset([2.0, 3.0, 0.0], [18.0, 3.0], Some(seed)).unwrap();
    w
}

/// A command sequence that changes every step (so that a shift by one shows).
fn commands(n: usize) -> Vec<[f32; 2]> {
    (0..n)
        .map(|t| {
            let t = t as f32;
            [0.6 + 0.5 * (0.37 * t).sin(), 0.8 * (0.23 * t).cos()]
        })
        .collect()
}

/// Velocity and pose after each command.
fn response(w: &mut World, cmds: &[[f32; 2]]) -> Vec<([f32; 2], [f32; 3])> {
    cmds.iter()
        .map(|c| {
            w.step(c[0], c[1]).unwrap();
            (w.robot_velocity(), w.robot_pose())
        })
        .collect()
}

#[test]
fn a_delay_of_k_periods_shifts_the_velocity_response_by_exactly_k_periods() {
    let cmds = commands(40);
    let undelayed = response(&mut world(config(0, PerturbConfig::default()), 5), &cmds);
    for k in 1..=3usize {
        let cfg = config(
            0,
            PerturbConfig {
                delay_steps: k as u32,
                ..PerturbConfig::default()
            },
        );
        let delayed = response(&mut world(cfg, 5), &cmds);
        for (t, (v, pose)) in delayed.iter().enumerate() {
            if t < k {
                assert_eq!(
                    *v,
                    [0.0, 0.0],
                    "k {k}: moved at step {t} before any command"
                );
                assert_eq!(*pose, [2.0, 3.0, 0.0], "k {k}, step {t}");
            } else {
                assert_eq!(*v, undelayed[t - k].0, "k {k}: velocity at step {t}");
                assert_eq!(*pose, undelayed[t - k].1, "k {k}: pose at step {t}");
            }
        }
    }
}

#[test]
fn a_first_order_lag_follows_its_time_constant() {
    let tau = 0.5;
    let cfg = config(
        0,
        PerturbConfig {
            lag: tau,
            ..PerturbConfig::default()
        },
    );
    let mut w = world(cfg, 1);
    // 0.4 m/s: the lag's largest step (0.4 * (1 - e^-0.1) per 0.05 s substep) stays under the
    // acceleration limit (2.5 m/s^2 * 0.05 s), so the response is the lag's alone.
    for t in 1..=10 {
        w.step(0.4, 0.0).unwrap();
        let want = 0.4 * (1.0 - (-(t as f32) * 0.1 / tau).exp());
        let got = w.robot_velocity()[0];
        assert!((got - want).abs() < 1e-4, "step {t}: {got} vs {want}");
    }
}

#[test]
fn drift_accumulates_at_the_set_rate_of_the_distance_travelled() {
    for rate in [0.01f32, 0.03] {
        let cfg = config(
            0,
            PerturbConfig {
                drift: rate,
                heading_drift: 0.02,
                ..PerturbConfig::default()
            },
        );
        let mut w = world(cfg, 11);
        let mut travelled = 0.0f32;
        let mut last = w.robot_pose();
        for c in commands(60) {
            w.step(c[0], c[1]).unwrap();
            let p = w.robot_pose();
            travelled += ((p[0] - last[0]).powi(2) + (p[1] - last[1]).powi(2)).sqrt();
            last = p;
        }
        assert!(travelled > 3.0, "the robot hardly moved: {travelled} m");
        assert!((w.distance_travelled() - travelled).abs() < 1e-3);
        let (seen, truth) = (w.estimated_pose(), w.robot_pose());
        let error = ((seen[0] - truth[0]).powi(2) + (seen[1] - truth[1]).powi(2)).sqrt();
        assert!(
            (error - rate * travelled).abs() < 1e-4,
            "rate {rate}: {error} m off after {travelled} m"
        );
        let dh = nav_core_engine::world::wrap_angle(seen[2] - truth[2]).abs();
        assert!((dh - 0.02 * travelled).abs() < 1e-4, "heading {dh}");
    }
}

#[test]
fn without_drift_the_seen_pose_is_the_true_pose() {
    let mut w = world(config(4, PerturbConfig::default()), 3);
    for c in commands(30) {
        w.step(c[0], c[1]).unwrap();
        assert_eq!(w.estimated_pose(), w.robot_pose());
    }
    assert_eq!(w.distance_travelled(), 0.0);
}

#[test]
fn localisation_jumps_come_at_their_rate() {
    let cfg = config(
        0,
        PerturbConfig {
            jump_rate: 0.5,
            jump_std: 0.3,
            ..PerturbConfig::default()
        },
    );
    let mut w = world(cfg, 2);
    let (mut jumps, mut last) = (0, [0.0f32; 2]);
    let steps = 2000;
    for _ in 0..steps {
        w.step(0.0, 0.0).unwrap();
        let (s, t) = (w.estimated_pose(), w.robot_pose());
        let off = [s[0] - t[0], s[1] - t[1]];
        if off != last {
            jumps += 1;
        }
        last = off;
    }
    // 200 s at 0.5 / s: 100 expected (Poisson, sd 10).
    assert!((60..=140).contains(&jumps), "{jumps} jumps");
}

fn nan_and_inf(scan: &[f32]) -> (usize, usize) {
    (
        scan.iter().filter(|r| r.is_nan()).count(),
        scan.iter().filter(|r| r.is_infinite()).count(),
    )
}

#[test]
fn dropout_gives_nan_or_inf_and_leaves_the_other_beams_and_the_crowd_alone() {
    let clean = config(6, PerturbConfig::default());
    for (dropout_inf, expect_nan) in [(0.0, true), (1.0, false)] {
        let dropped = config(
            6,
            PerturbConfig {
                dropout: 0.3,
                dropout_inf,
                ..PerturbConfig::default()
            },
        );
        let (mut a, mut b) = (world(clean, 9), world(dropped, 9));
        let (mut n_dropped, mut n_beams) = (0usize, 0usize);
        for c in commands(20) {
            a.step(c[0], c[1]).unwrap();
            b.step(c[0], c[1]).unwrap();
            assert_eq!(a.pedestrians(), b.pedestrians(), "dropout moved the crowd");
            for (&x, &y) in a.scan().iter().zip(b.scan()) {
                if x.to_bits() != y.to_bits() {
                    n_dropped += 1;
                    if expect_nan {
                        assert!(y.is_nan(), "a dropped beam reads {y}");
                    } else {
                        assert_eq!(y, f32::INFINITY);
                    }
                } else {
                    assert!(!x.is_nan());
                }
            }
            n_beams += a.scan().len();
        }
        // A beam that already read inf (no return) and drops to inf looks unchanged.
        let share = n_dropped as f32 / n_beams as f32;
        let upper = 0.3 + 3.0 * (0.3f32 * 0.7 / n_beams as f32).sqrt();
        assert!(share > 0.2 && share < upper, "{share} of the beams dropped");
        if expect_nan {
            assert!((share - 0.3).abs() < 3.0 * (0.21f32 / n_beams as f32).sqrt());
        }
        let (nan, _) = nan_and_inf(b.scan());
        assert_eq!(nan > 0, expect_nan);
    }
}

fn every_perturbation() -> PerturbConfig {
    PerturbConfig {
        delay_steps: 2,
        lag: 0.2,
        velocity_noise: 0.1,
        slip: 0.1,
        drift: 0.02,
        heading_drift: 0.01,
        jump_rate: 0.2,
        jump_std: 0.2,
        dropout: 0.2,
        dropout_inf: 0.5,
        jitter: 0.2,
    }
}

/// Everything observable after each step, bit for bit (NaN included).
fn trace(w: &mut World, steps: usize) -> Vec<Vec<u32>> {
    commands(steps)
        .iter()
        .map(|c| {
            w.step(c[0], c[1]).unwrap();
            let mut row: Vec<u32> = w.scan().iter().map(|r| r.to_bits()).collect();
            row.extend(w.robot_pose().iter().map(|x| x.to_bits()));
            row.extend(w.estimated_pose().iter().map(|x| x.to_bits()));
            row.extend(w.robot_velocity().iter().map(|x| x.to_bits()));
            row.push(w.time().to_bits());
            row.extend(w.costmap().iter().map(|&x| u32::from(x)));
            row
        })
        .collect()
}

#[test]
fn every_perturbation_is_deterministic_by_seed() {
    let singles = [
        PerturbConfig {
            velocity_noise: 0.1,
            ..PerturbConfig::default()
        },
        PerturbConfig {
            slip: 0.2,
            ..PerturbConfig::default()
        },
        PerturbConfig {
            jump_rate: 1.0,
            jump_std: 0.2,
            ..PerturbConfig::default()
        },
        PerturbConfig {
            dropout: 0.2,
            ..PerturbConfig::default()
        },
        PerturbConfig {
            jitter: 0.2,
            ..PerturbConfig::default()
        },
        every_perturbation(),
    ];
    for p in singles {
        let cfg = config(6, p);
        let first = trace(&mut world(cfg, 21), 40);
        assert_eq!(first, trace(&mut world(cfg, 21), 40), "{p:?}");
        // A reset with the same seed replays the episode.
        let mut w = world(cfg, 21);
        trace(&mut w, 10);
        w.reset([2.0, 3.0, 0.0], [18.0, 3.0], Some(21)).unwrap();
        assert_eq!(first, trace(&mut w, 40), "{p:?} after a reset");
        assert_ne!(
            first,
            trace(&mut world(cfg, 22), 40),
            "{p:?}: the seed does nothing"
        );
    }
}

#[test]
fn perturbations_do_not_change_the_crowds_random_draws() {
    // Same seed, with and without every perturbation: the people start at the same places
    // with the same desired speeds.
    let a = world(config(8, PerturbConfig::default()), 4);
    let b = world(config(8, every_perturbation()), 4);
    assert_eq!(a.pedestrians(), b.pedestrians());
    assert_eq!(a.desired_speeds(), b.desired_speeds());
}

#[test]
fn jitter_varies_each_period_within_its_bounds() {
    let cfg = config(
        0,
        PerturbConfig {
            jitter: 0.3,
            ..PerturbConfig::default()
        },
    );
    let mut w = world(cfg, 8);
    let (mut last, mut lo, mut hi) = (0.0f32, f32::INFINITY, 0.0f32);
    for _ in 0..200 {
        w.step(0.5, 0.0).unwrap();
        let period = w.time() - last;
        last = w.time();
        lo = lo.min(period);
        hi = hi.max(period);
    }
    assert!(lo >= 0.07 - 1e-5 && hi <= 0.13 + 1e-5, "{lo} .. {hi}");
    assert!(lo < 0.075 && hi > 0.125, "hardly varied: {lo} .. {hi}");
    assert!((w.time() / 200.0 - 0.1).abs() < 0.005);
}

#[test]
fn velocity_noise_and_slip_change_the_motion_not_the_drive() {
    let clean = config(0, PerturbConfig::default());
    let slipping = config(
        0,
        PerturbConfig {
            slip: 0.4,
            ..PerturbConfig::default()
        },
    );
    let (mut a, mut b) = (world(clean, 3), world(slipping, 3));
    for _ in 0..20 {
        a.step(0.8, 0.0).unwrap();
        b.step(0.8, 0.0).unwrap();
    }
    // The drive (wheel odometry) reports the same speed; the slipping robot got less far
    // (on average 20 % less).
    assert_eq!(a.robot_velocity(), b.robot_velocity());
    let (pa, pb) = (a.robot_pose()[0] - 2.0, b.robot_pose()[0] - 2.0);
    assert!(pb < 0.9 * pa && pb > 0.65 * pa, "{pb} vs {pa}");
}

#[test]
fn the_costmap_does_not_depend_on_the_beam_count() {
    // The same scene seen by 360, 720 (default) and 1440 beams over 360 degrees: the costmap
    // (the policy's image) differs in at most a few cells out of 3600.
    let shapes = [360usize, 1440];
    let scene = |n: usize| {
        let mut cfg = config(6, PerturbConfig::default());
        cfg = cfg
            .with_overrides(&[("lidar.n_beams".to_string(), n as f64)])
            .unwrap();
        let mut w = world(cfg, 17);
        let mut images = Vec::new();
        for c in commands(30) {
            w.step(c[0], c[1]).unwrap();
            images.push(w.costmap().to_vec());
        }
        images
    };
    let reference = scene(720);
    for n in shapes {
        let other = scene(n);
        let (mut differ, mut blocked, mut total, mut abs) = (0usize, 0usize, 0usize, 0u64);
        for (a, b) in reference.iter().zip(&other) {
            for (&x, &y) in a.iter().zip(b) {
                differ += usize::from(x != y);
                abs += u64::from(x.abs_diff(y));
                // What a planner treats as a collision (inscribed or lethal) in one, free in
                // the other.
                blocked += usize::from((x >= 253) != (y >= 253) && x.min(y) == 0);
            }
            total += a.len();
        }
        let share = differ as f64 / total as f64;
        let mean = abs as f64 / total as f64;
        let flips = blocked as f64 / total as f64;
        println!("{n} beams vs 720: {share:.4} of cells differ, mean |diff| {mean:.3}, blocked vs free {flips:.5}");
        assert!(
            flips < 1e-3,
            "{n} beams: {flips} of the cells flip between blocked and free"
        );
        assert!(mean < 2.0, "{n} beams: mean |difference| {mean} of 254");
    }
}

#[test]
fn a_270_degree_front_lidar_at_a_quarter_degree_runs() {
    let step = 0.25f64.to_radians();
    let cfg = config(6, PerturbConfig::default())
        .with_overrides(&[
            ("lidar.n_beams".to_string(), 1081.0),
            ("lidar.angle_min".to_string(), -135f64.to_radians()),
            ("lidar.angle_increment".to_string(), step),
        ])
        .unwrap();
    let front = world(cfg, 5);
    let round = world(config(6, PerturbConfig::default()), 5);
    assert_eq!(front.scan().len(), 1081);
    // At x = 2 facing +x, the wall behind is 1.8 m back (the inner wall face at x = 0.2):
    // row 30 + 18 of the heading-up costmap, the centre column. The 360-degree lidar marks it,
    // the front lidar cannot; straight ahead both see the same (nothing within 3 m).
    let s = front.costmap_size();
    let behind = 48 * s + s / 2;
    assert_eq!(round.costmap()[behind], 254);
    assert_eq!(front.costmap()[behind], 0);
    assert_eq!(front.costmap()[s / 2], round.costmap()[s / 2]);
}

#[test]
fn settings_are_range_checked() {
    for (key, bad) in [
        ("actuation.delay_steps", 101.0),
        ("actuation.lag", -0.1),
        ("actuation.slip", 0.95),
        ("odometry.drift", 1.5),
        ("lidar.dropout", 1.1),
        ("timing.jitter", 0.95),
    ] {
        let r = WorldConfig::default().with_overrides(&[(key.to_string(), bad)]);
        assert!(r.is_err(), "{key} = {bad} accepted");
    }
    let mut w = world(config(0, PerturbConfig::default()), 1);
    assert!(w
        .set_perturbations(PerturbConfig {
            dropout: 2.0,
            ..PerturbConfig::default()
        })
        .is_err());
}

#[test]
fn perturbations_set_by_name_apply_from_the_next_reset() {
    let mut w = world(config(0, PerturbConfig::default()), 1);
    w.set_perturbation_settings(&[("actuation.delay_steps".to_string(), 2.0)])
        .unwrap();
    w.reset([2.0, 3.0, 0.0], [18.0, 3.0], Some(1)).unwrap();
    w.step(1.0, 0.0).unwrap();
    w.step(1.0, 0.0).unwrap();
    assert_eq!(w.robot_velocity(), [0.0, 0.0]);
    w.step(1.0, 0.0).unwrap();
    assert!(w.robot_velocity()[0] > 0.0);
    assert_eq!(w.config().perturb.delay_steps, 2);
    // Only perturbations, each range-checked.
    assert!(w
        .set_perturbation_settings(&[("robot.v_max".to_string(), 1.0)])
        .is_err());
    assert!(w
        .set_perturbation_settings(&[("lidar.dropout".to_string(), 1.5)])
        .is_err());
    // Every key names a declared world setting.
    let names: Vec<&str> = WorldConfig::default()
        .fields()
        .iter()
        .map(|f| f.0)
        .collect();
    for k in PerturbConfig::KEYS {
        assert!(names.contains(&k), "{k}");
    }
}

#[test]
fn with_drift_the_goal_waypoint_pays_once_while_the_robot_believes_it_is_there() {
    use nav_core_engine::{NavTask, TaskConfig};
    // 5 % drift in a direction drawn per episode: after the 16 m route the believed pose is
    // 0.8 m from the true one, beyond the 0.5 m tolerance; where the robot stops on the goal
    // it believes it has reached, the bonus must not be paid every step until the time limit.
    let cfg = config(
        0,
        PerturbConfig {
            drift: 0.05,
            ..PerturbConfig::default()
        },
    );
    let mut stuck = 0;
    for seed in 0..6 {
        let world = World::new(room(), cfg, seed).unwrap();
        let mut task = NavTask::new(world, TaskConfig::for_world(&cfg)).unwrap();
        task.reset([2.0, 3.0, 0.0], [18.0, 3.0], Some(seed))
            .unwrap();
        let mut bonuses = 0;
        loop {
            let info = task.step(task.expert_action()).unwrap();
            bonuses += usize::from(info.waypoint_reached);
            if info.truncated {
                stuck += 1;
            }
            if info.terminated || info.truncated {
                break;
            }
        }
        // A waypoint every 2 m of a 16 m path at most, whatever the number of steps.
        assert!(bonuses <= 10, "seed {seed}: {bonuses} waypoint bonuses");
    }
    assert!(
        stuck > 0,
        "no episode stopped short of the true goal: the case is not tested"
    );
}
