//! MPPI's tests: its pieces, and closed-loop drives on costmaps built from known geometry
//! (costmap_2d's inflation of the exact distance to the obstacles, the engine's defaults).

use super::config::MppiConfig;
use super::critics::{fast_atan2, wrap};
use super::planner::{test_small_sin_cos, MppiPlanner};
use crate::costmap::CostmapView;
use crate::error::PlannerError;
use crate::local::{LocalPlannerConfig, MotionLimits, PlannerKind};

const SIZE: usize = 60;
const RES: f32 = 0.1;
const RADIUS: f32 = 0.25;
const INFLATION: f32 = 0.6;
const SCALING: f32 = 10.0;
const PERIOD: f32 = 0.1;

/// The engine's robot on its 6 m costmap: MPPI's default.
fn robot_config() -> MppiConfig {
    MppiConfig::default()
}

/// Nav2's defaults with the engine robot's limits (`for_robot`).
fn limits_config() -> MppiConfig {
    LocalPlannerConfig::for_robot(&MotionLimits {
        v_max: 1.5,
        w_max: 1.5,
        acc_v: 2.5,
        acc_w: 3.2,
        control_period: PERIOD,
    })
    .mppi
}

/// costmap_2d's value at distance `d` from the nearest obstacle.
fn cost_of(d: f32) -> u8 {
    if d <= 0.0 {
        254
    } else if d <= RADIUS {
        253
    } else if d <= INFLATION {
        (252.0 * (-SCALING * (d - RADIUS)).exp()) as u8
    } else {
        0
    }
}

/// A world of axis-aligned boxes `[x0, y0, x1, y1]`.
struct World {
    boxes: Vec<[f32; 4]>,
}

impl World {
    fn distance(&self, p: [f32; 2]) -> f32 {
        self.boxes
            .iter()
            .map(|b| {
                let dx = (b[0] - p[0]).max(p[0] - b[2]).max(0.0);
                let dy = (b[1] - p[1]).max(p[1] - b[3]).max(0.0);
                dx.hypot(dy)
            })
            .fold(f32::INFINITY, f32::min)
    }

    /// The robot-centred, heading-up costmap at `pose`.
    fn costmap(&self, pose: [f32; 3], out: &mut [u8]) {
        let (s, c) = pose[2].sin_cos();
        let h = SIZE as f32 / 2.0;
        for row in 0..SIZE {
            for col in 0..SIZE {
                let (x, y) = ((h - row as f32 - 0.5) * RES, (h - col as f32 - 0.5) * RES);
                let p = [pose[0] + c * x - s * y, pose[1] + s * x + c * y];
                out[row * SIZE + col] = cost_of(self.distance(p));
            }
        }
    }
}

/// What a closed-loop drive did.
struct Drive {
    reached: bool,
    steps: usize,
    closest: f32,
    commands: Vec<[f32; 2]>,
}

/// Drives the engine's unicycle (acceleration-limited, 0.1 s steps) from `start` along the
/// straight path to `goal` with `planner` until within 0.5 m of the goal.
fn drive(
    planner: &mut MppiPlanner,
    world: &World,
    start: [f32; 3],
    goal: [f32; 2],
    max_steps: usize,
) -> Drive {
    let mut pose = start;
    let mut vel = [0.0f32, 0.0f32];
    let mut map = vec![0u8; SIZE * SIZE];
    let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
    let length = dx.hypot(dy);
    let n = (length / 0.1).ceil() as usize;
    let world_path: Vec<[f32; 2]> = (0..=n)
        .map(|i| {
            let t = i as f32 / n as f32;
            [start[0] + t * dx, start[1] + t * dy]
        })
        .collect();
    let mut out = Drive {
        reached: false,
        steps: 0,
        closest: f32::INFINITY,
        commands: Vec::new(),
    };
    let mut local = Vec::new();
    for step in 0..max_steps {
        out.closest = out.closest.min(world.distance([pose[0], pose[1]]) - RADIUS);
        if (pose[0] - goal[0]).hypot(pose[1] - goal[1]) < 0.5 {
            out.reached = true;
            out.steps = step;
            break;
        }
        world.costmap(pose, &mut map);
        let view = CostmapView::new(&map, SIZE, RES).unwrap();
        let (s, c) = pose[2].sin_cos();
        let to_robot = |p: [f32; 2]| {
            let (x, y) = (p[0] - pose[0], p[1] - pose[1]);
            [c * x + s * y, -s * x + c * y]
        };
        let nearest = world_path
            .iter()
            .enumerate()
            .map(|(i, p)| (i, (p[0] - pose[0]).hypot(p[1] - pose[1])))
            .fold((0, f32::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
            .0;
        local.clear();
        local.extend(
            world_path[nearest..]
                .iter()
                .map(|&p| to_robot(p))
                .take_while(|q| q[0].abs() < 3.0 && q[1].abs() < 3.0)
                .take(80),
        );
        let r = planner
            .plan(&view, &local, to_robot(goal), vel)
            .expect("valid inputs");
        out.commands.push([r.v, r.w]);
        // The engine's drive: velocity limits, then acceleration limits.
        let target = [r.v.clamp(-0.5, 1.5), r.w.clamp(-1.5, 1.5)];
        vel[0] += (target[0] - vel[0]).clamp(-2.5 * PERIOD, 2.5 * PERIOD);
        vel[1] += (target[1] - vel[1]).clamp(-3.2 * PERIOD, 3.2 * PERIOD);
        pose[0] += vel[0] * PERIOD * pose[2].cos();
        pose[1] += vel[0] * PERIOD * pose[2].sin();
        pose[2] += vel[1] * PERIOD;
        out.steps = step + 1;
    }
    out
}

/// A 2 m wide corridor along x, walls 0.2 m thick.
fn corridor() -> World {
    World {
        boxes: vec![[-5.0, 1.0, 20.0, 1.2], [-5.0, -1.2, 20.0, -1.0]],
    }
}

#[test]
fn reaches_the_goal_down_an_empty_corridor() {
    let mut p = MppiPlanner::new(robot_config()).unwrap();
    let d = drive(&mut p, &corridor(), [0.0, 0.0, 0.0], [10.0, 0.0], 200);
    assert!(d.reached, "not at the goal after {} steps", d.steps);
    assert!(d.closest > 0.3, "came within {} m of a wall", d.closest);
    // 10 m at up to 1.5 m/s: well under twice the straight-line time at full speed.
    assert!(d.steps < 140, "took {} steps", d.steps);
    let top = d.commands.iter().map(|c| c[0]).fold(0.0, f32::max);
    assert!(top > 1.0, "never faster than {top} m/s");
}

#[test]
fn goes_around_a_box_on_its_path() {
    // A 3 m wide corridor with a 0.6 m box in its middle, on the straight path.
    let world = World {
        boxes: vec![
            [-5.0, 1.5, 20.0, 1.7],
            [-5.0, -1.7, 20.0, -1.5],
            [4.0, -0.3, 4.6, 0.3],
        ],
    };
    let mut p = MppiPlanner::new(robot_config()).unwrap();
    let d = drive(&mut p, &world, [0.0, 0.0, 0.0], [9.0, 0.0], 250);
    assert!(d.reached, "not at the goal after {} steps", d.steps);
    assert!(d.closest > 0.0, "touched an obstacle ({} m)", d.closest);
}

#[test]
fn same_seed_same_commands_bit_for_bit_whatever_the_threads() {
    let world = World {
        boxes: vec![[-5.0, 1.5, 20.0, 1.7], [3.0, -0.4, 3.4, 0.2]],
    };
    let run = |threads: usize, seed: u32, regenerate: bool| {
        let mut p = MppiPlanner::new(MppiConfig {
            threads,
            seed,
            regenerate_noises: regenerate,
            ..robot_config()
        })
        .unwrap();
        drive(&mut p, &world, [0.0, 0.0, 0.1], [8.0, 0.0], 40).commands
    };
    let bits = |c: Vec<[f32; 2]>| -> Vec<[u32; 2]> {
        c.iter().map(|x| [x[0].to_bits(), x[1].to_bits()]).collect()
    };
    for regenerate in [false, true] {
        let a = bits(run(1, 7, regenerate));
        assert_eq!(a, bits(run(1, 7, regenerate)), "two runs differ");
        assert_eq!(a, bits(run(3, 7, regenerate)), "threads changed the answer");
        assert_ne!(a, bits(run(1, 8, regenerate)), "the seed changes nothing");
    }
}

#[test]
fn no_collision_free_motion_is_reported_illegal() {
    // The robot's own cell is inscribed.
    let mut map = vec![0u8; SIZE * SIZE];
    let c = SIZE / 2;
    for r in c - 2..c + 2 {
        for k in c - 2..c + 2 {
            map[r * SIZE + k] = 253;
        }
    }
    let view = CostmapView::new(&map, SIZE, RES).unwrap();
    let mut p = MppiPlanner::new(robot_config()).unwrap();
    let r = p
        .plan(&view, &[[1.0, 0.0]], [1.0, 0.0], [0.0, 0.0])
        .unwrap();
    assert!(!r.legal);
    assert_eq!((r.v, r.w), (0.0, 0.0));
    assert!(p.sequence().all(|u| u == [0.0, 0.0]));
}

#[test]
fn commands_stay_within_the_limits_and_one_period_of_the_velocity() {
    let world = corridor();
    let mut map = vec![0u8; SIZE * SIZE];
    world.costmap([0.0, 0.0, 0.0], &mut map);
    let view = CostmapView::new(&map, SIZE, RES).unwrap();
    let cfg = robot_config();
    let mut p = MppiPlanner::new(cfg.clone()).unwrap();
    let path: Vec<[f32; 2]> = (0..30).map(|i| [i as f32 * 0.1, 0.0]).collect();
    for vel in [[0.0, 0.0], [1.5, 0.0], [0.5, 1.5], [0.2, -1.0]] {
        let r = p.plan(&view, &path, path[29], vel).unwrap();
        assert!(r.legal);
        assert!(r.v >= cfg.v_min && r.v <= cfg.v_max && r.w.abs() <= cfg.w_max);
        assert!((r.v - vel[0]).abs() <= cfg.acc_v * cfg.control_period + 1e-5);
        assert!((r.w - vel[1]).abs() <= cfg.acc_w * cfg.control_period + 1e-5);
    }
}

#[test]
fn bad_settings_and_inputs_are_named() {
    let bad = [
        MppiConfig {
            batch_size: 0,
            ..MppiConfig::default()
        },
        MppiConfig {
            temperature: 0.0,
            ..MppiConfig::default()
        },
        MppiConfig {
            model_dt: f32::NAN,
            ..MppiConfig::default()
        },
        MppiConfig {
            path_angle_max_angle: 4.0,
            ..MppiConfig::default()
        },
        MppiConfig {
            v_min: 2.0,
            ..MppiConfig::default()
        },
    ];
    let names = [
        "batch_size",
        "temperature",
        "model_dt",
        "path_angle_max_angle",
        "v_min",
    ];
    for (cfg, name) in bad.into_iter().zip(names) {
        match MppiPlanner::new(cfg) {
            Err(PlannerError::InvalidConfig { field, .. }) => assert_eq!(field, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    let e = MppiPlanner::new(MppiConfig {
        time_steps: 1,
        ..MppiConfig::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("`time_steps`") && e.contains("[2, 1000]"), "{e}");
    let map = vec![0u8; 16];
    let view = CostmapView::new(&map, 4, 0.1).unwrap();
    let mut p = MppiPlanner::new(MppiConfig::default()).unwrap();
    let e = p
        .plan(
            &view,
            &[[0.1, 0.0], [f32::NAN, 0.0]],
            [1.0, 0.0],
            [0.0, 0.0],
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("path[1].x"), "{e}");
    assert!(p
        .plan(&view, &[], [1.0, 0.0], [f32::INFINITY, 0.0])
        .is_err());
}

#[test]
fn nav2_defaults_and_the_robot_limits() {
    let n = MppiConfig::nav2();
    assert_eq!(
        (n.batch_size, n.time_steps, n.iteration_count),
        (2000, 56, 1)
    );
    assert_eq!((n.model_dt, n.temperature, n.gamma), (0.05, 0.3, 0.015));
    assert_eq!((n.vx_std, n.wz_std, n.v_max, n.w_max), (0.2, 0.4, 0.5, 1.9));
    let own = n.clone().sized_for(1.5);
    assert_eq!(
        (own.time_steps, own.gamma, own.vx_std),
        (56, 0.015, 0.2),
        "Nav2's own sizing"
    );
    let d = MppiConfig::default();
    assert_eq!((d.v_max, d.w_max, d.acc_v, d.acc_w), (1.5, 1.5, 2.5, 3.2));
    assert_eq!((d.time_steps, d.path_align_offset), (40, 10));
    assert!((d.gamma - 0.005).abs() < 1e-7 && (d.vx_std - 0.2 * 3f32.sqrt()).abs() < 1e-6);
    assert_eq!(d.shift(), 2);
    assert_eq!(
        (d.temperature, d.cost_weight),
        (0.1, 10.0),
        "this engine's two weights"
    );
    assert_eq!(
        limits_config(),
        d,
        "for_robot of the project's robot is the default"
    );
    let cfg = LocalPlannerConfig {
        kind: PlannerKind::Mppi,
        ..LocalPlannerConfig::default()
    };
    assert_eq!(cfg.build().unwrap().name(), "mppi");
}

#[test]
fn helpers_match_libm() {
    for i in -200..=200 {
        let a = i as f32 * 0.005;
        let (c, s) = test_small_sin_cos(a);
        assert!(
            (c - a.cos()).abs() < 1e-6 && (s - a.sin()).abs() < 1e-6,
            "{a}"
        );
    }
    for i in 0..720 {
        let a = (i as f32).to_radians() * 0.5 - 3.1;
        let (y, x) = (a.sin() * 2.0, a.cos() * 2.0);
        assert!((fast_atan2(y, x) - y.atan2(x)).abs() < 2e-5, "{a}");
        assert!((wrap(a + std::f32::consts::TAU) - wrap(a)).abs() < 1e-5);
    }
}

/// Tuning aid, not a check: `MPPI_TRY="gamma=0.005 vx_std=0.4" cargo test --release -p
/// nav_core_planners explore -- --ignored --nocapture` prints both drives for those settings.
#[test]
#[ignore]
fn explore() {
    let mut cfg = robot_config();
    for kv in std::env::var("MPPI_TRY")
        .unwrap_or_default()
        .split_whitespace()
    {
        let (k, v) = kv.split_once('=').unwrap();
        let x: f32 = v.parse().unwrap();
        match k {
            "gamma" => cfg.gamma = x,
            "vx_std" => cfg.vx_std = x,
            "wz_std" => cfg.wz_std = x,
            "temperature" => cfg.temperature = x,
            "cost_weight" => cfg.cost_weight = x,
            "path_align_weight" => cfg.path_align_weight = x,
            "path_follow_weight" => cfg.path_follow_weight = x,
            "path_angle_weight" => cfg.path_angle_weight = x,
            "goal_weight" => cfg.goal_weight = x,
            "twirling_weight" => cfg.twirling_weight = x,
            "path_follow_offset" => cfg.path_follow_offset = x as usize,
            "path_align_offset" => cfg.path_align_offset = x as usize,
            "time_steps" => cfg.time_steps = x as usize,
            "regen" => cfg.regenerate_noises = x > 0.0,
            _ => panic!("unknown {k}"),
        }
    }
    let boxed = World {
        boxes: vec![
            [-5.0, 1.5, 20.0, 1.7],
            [-5.0, -1.7, 20.0, -1.5],
            [4.0, -0.3, 4.6, 0.3],
        ],
    };
    for (name, world, goal) in [
        ("corridor", corridor(), [10.0, 0.0]),
        ("box", boxed, [9.0, 0.0]),
    ] {
        let mut p = MppiPlanner::new(cfg.clone()).unwrap();
        let d = drive(&mut p, &world, [0.0, 0.0, 0.0], goal, 250);
        let top = d.commands.iter().map(|c| c[0]).fold(0.0, f32::max);
        println!(
            "{name}: reached {} steps {} closest {:.3} top {top:.2}",
            d.reached, d.steps, d.closest
        );
        if std::env::var("MPPI_TRACE").is_ok() {
            for (i, c) in d.commands.iter().enumerate().step_by(5) {
                println!("  {i}: {:.2} {:.2}", c[0], c[1]);
            }
        }
    }
}
