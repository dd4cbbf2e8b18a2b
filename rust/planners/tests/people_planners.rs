//! The planners that read people (ORCA, the social-force robot) in closed loop: the engine's
//! unicycle (acceleration-limited, 0.1 s steps) on costmaps built from known geometry
//! (costmap_2d's inflation of the exact distance to walls and bodies), people walking at a
//! constant velocity whatever the robot does (the worst case: they never give way).

use nav_core_planners::{
    CostmapView, LocalPlanner, LocalPlannerConfig, MotionLimits, PersonState, PlannerKind,
};

const SIZE: usize = 60;
const RES: f32 = 0.1;
const ROBOT_RADIUS: f32 = 0.25;
const PERSON_RADIUS: f32 = 0.25;
const INFLATION: f32 = 0.6;
const PERIOD: f32 = 0.1;

/// Axis-aligned walls `[x0, y0, x1, y1]` and people walking straight (`[x, y]`, `[vx, vy]`).
struct World {
    walls: Vec<[f32; 4]>,
    people: Vec<([f32; 2], [f32; 2])>,
}

impl World {
    fn people_at(&self, t: f32) -> Vec<[f32; 2]> {
        self.people
            .iter()
            .map(|(p, v)| [p[0] + v[0] * t, p[1] + v[1] * t])
            .collect()
    }

    /// Distance from `p` to the nearest wall surface and to the nearest person's body.
    fn distances(&self, p: [f32; 2], t: f32) -> (f32, f32) {
        let wall = self
            .walls
            .iter()
            .map(|b| {
                let dx = (b[0] - p[0]).max(p[0] - b[2]).max(0.0);
                let dy = (b[1] - p[1]).max(p[1] - b[3]).max(0.0);
                dx.hypot(dy)
            })
            .fold(f32::INFINITY, f32::min);
        let person = self
            .people_at(t)
            .iter()
            .map(|q| (q[0] - p[0]).hypot(q[1] - p[1]) - PERSON_RADIUS)
            .fold(f32::INFINITY, f32::min);
        (wall, person)
    }

    /// The robot-centred, heading-up costmap at `pose` and time `t`.
    fn costmap(&self, pose: [f32; 3], t: f32, out: &mut [u8]) {
        let (s, c) = pose[2].sin_cos();
        let h = SIZE as f32 / 2.0;
        for row in 0..SIZE {
            for col in 0..SIZE {
                let (x, y) = ((h - row as f32 - 0.5) * RES, (h - col as f32 - 0.5) * RES);
                let p = [pose[0] + c * x - s * y, pose[1] + s * x + c * y];
                let (wall, person) = self.distances(p, t);
                let d = wall.min(person);
                out[row * SIZE + col] = if d <= 0.0 {
                    254
                } else if d <= ROBOT_RADIUS {
                    253
                } else if d <= INFLATION {
                    (252.0 * (-10.0 * (d - ROBOT_RADIUS)).exp()) as u8
                } else {
                    0
                };
            }
        }
    }
}

/// What a closed-loop drive did.
struct Drive {
    reached: bool,
    steps: usize,
    /// Closest footprint gap to a wall and to a person [m].
    wall_gap: f32,
    person_gap: f32,
    commands: Vec<[f32; 2]>,
}

/// The engine robot's planner of `kind` (its defaults for the engine's limits).
fn planner(kind: PlannerKind) -> Box<dyn LocalPlanner> {
    LocalPlannerConfig {
        kind,
        ..LocalPlannerConfig::for_robot(&MotionLimits {
            v_max: 1.5,
            w_max: 1.5,
            acc_v: 2.5,
            acc_w: 3.2,
            control_period: PERIOD,
        })
    }
    .build()
    .unwrap()
}

/// Drives from `start` along the straight path to `goal` until within 0.5 m of it, telling the
/// planner where the people are (robot frame) before every decision.
fn drive(kind: PlannerKind, world: &World, start: [f32; 3], goal: [f32; 2], steps: usize) -> Drive {
    let mut planner = planner(kind);
    let mut pose = start;
    let mut vel = [0.0f32, 0.0f32];
    let mut map = vec![0u8; SIZE * SIZE];
    let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
    let n = (dx.hypot(dy) / 0.1).ceil() as usize;
    let path: Vec<[f32; 2]> = (0..=n)
        .map(|i| {
            let t = i as f32 / n as f32;
            [start[0] + t * dx, start[1] + t * dy]
        })
        .collect();
    let mut out = Drive {
        reached: false,
        steps: 0,
        wall_gap: f32::INFINITY,
        person_gap: f32::INFINITY,
        commands: Vec::new(),
    };
    for step in 0..steps {
        let t = step as f32 * PERIOD;
        let (wall, person) = world.distances([pose[0], pose[1]], t);
        out.wall_gap = out.wall_gap.min(wall - ROBOT_RADIUS);
        out.person_gap = out.person_gap.min(person - ROBOT_RADIUS);
        if (pose[0] - goal[0]).hypot(pose[1] - goal[1]) < 0.5 {
            out.reached = true;
            break;
        }
        world.costmap(pose, t, &mut map);
        let view = CostmapView::new(&map, SIZE, RES).unwrap();
        let (s, c) = pose[2].sin_cos();
        let to_robot = |p: [f32; 2]| {
            let (x, y) = (p[0] - pose[0], p[1] - pose[1]);
            [c * x + s * y, -s * x + c * y]
        };
        let rotate = |v: [f32; 2]| [c * v[0] + s * v[1], -s * v[0] + c * v[1]];
        let people: Vec<PersonState> = world
            .people_at(t)
            .iter()
            .zip(&world.people)
            .map(|(p, (_, v))| PersonState {
                position: to_robot(*p),
                velocity: rotate(*v),
                radius: PERSON_RADIUS,
            })
            .collect();
        planner.set_people(&people);
        let nearest = path
            .iter()
            .enumerate()
            .map(|(i, p)| (i, (p[0] - pose[0]).hypot(p[1] - pose[1])))
            .fold((0, f32::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
            .0;
        let local: Vec<[f32; 2]> = path[nearest..]
            .iter()
            .map(|&p| to_robot(p))
            .take_while(|q| q[0].abs() < 3.0 && q[1].abs() < 3.0)
            .take(80)
            .collect();
        let r = planner.plan(&view, &local, to_robot(goal), vel).unwrap();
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
fn corridor(width: f32, people: Vec<([f32; 2], [f32; 2])>) -> World {
    let h = 0.5 * width;
    World {
        walls: vec![[-5.0, h, 30.0, h + 0.2], [-5.0, -h - 0.2, 30.0, -h]],
        people,
    }
}

const PEOPLE_PLANNERS: [PlannerKind; 2] = [PlannerKind::Orca, PlannerKind::SocialForce];

#[test]
fn each_reaches_the_goal_down_an_empty_corridor() {
    for kind in PEOPLE_PLANNERS {
        let d = drive(
            kind,
            &corridor(2.0, vec![]),
            [0.0, 0.0, 0.0],
            [10.0, 0.0],
            200,
        );
        let name = kind.name();
        assert!(d.reached, "{name}: not at the goal after {} steps", d.steps);
        assert!(
            d.wall_gap > 0.3,
            "{name}: came within {} m of a wall",
            d.wall_gap
        );
        // 10 m at up to 1.5 m/s: well under twice the straight-line time at full speed.
        assert!(d.steps < 130, "{name}: took {} steps", d.steps);
    }
}

#[test]
fn each_reaches_the_goal_round_a_bend_without_touching_a_wall() {
    // An L: down a 2 m corridor along x, then left up one along y.
    let world = World {
        walls: vec![
            [-5.0, -1.2, 6.0, -1.0],
            [6.0, -1.2, 6.2, 10.0],
            [-5.0, 1.0, 4.0, 1.2],
            [3.8, 1.0, 4.0, 10.0],
        ],
        people: vec![],
    };
    for kind in PEOPLE_PLANNERS {
        let mut planner_path = drive(kind, &world, [0.0, 0.0, 0.0], [5.0, 0.0], 100);
        assert!(planner_path.reached, "{}: first leg", kind.name());
        planner_path = drive(kind, &world, [5.0, 0.0, 1.2], [5.0, 7.0], 150);
        assert!(planner_path.reached, "{}: second leg", kind.name());
        assert!(
            planner_path.wall_gap > 0.0,
            "{}: touched a wall ({} m)",
            kind.name(),
            planner_path.wall_gap
        );
    }
}

#[test]
fn orca_passes_an_oncoming_person_on_a_collision_course_without_contact() {
    // Head on down the middle of a 3 m corridor at 1.2 m/s: without avoiding, contact after
    // about 3 s. The person never gives way.
    for offset in [0.0, 0.1, -0.2] {
        let world = corridor(3.0, vec![([8.0, offset], [-1.2, 0.0])]);
        let d = drive(PlannerKind::Orca, &world, [0.0, 0.0, 0.0], [12.0, 0.0], 300);
        assert!(
            d.reached,
            "offset {offset}: not at the goal after {} steps",
            d.steps
        );
        assert!(
            d.person_gap > 0.0,
            "offset {offset}: touched the person (gap {} m)",
            d.person_gap
        );
        assert!(d.wall_gap > 0.0, "offset {offset}: touched a wall");
    }
}

#[test]
fn results_are_identical_run_to_run() {
    let world = corridor(
        3.0,
        vec![([6.0, 0.2], [-1.0, 0.0]), ([3.0, -1.0], [0.3, 0.4])],
    );
    for kind in PEOPLE_PLANNERS {
        let a = drive(kind, &world, [0.0, 0.0, 0.0], [10.0, 0.0], 200);
        let b = drive(kind, &world, [0.0, 0.0, 0.0], [10.0, 0.0], 200);
        assert!(!a.commands.is_empty());
        let bits = |d: &Drive| -> Vec<[u32; 2]> {
            d.commands
                .iter()
                .map(|c| [c[0].to_bits(), c[1].to_bits()])
                .collect()
        };
        assert_eq!(bits(&a), bits(&b), "{}", kind.name());
    }
}

#[test]
fn the_people_planners_read_people_and_the_others_do_not() {
    for &(name, kind) in PlannerKind::ALL {
        let reads = matches!(kind, PlannerKind::Orca | PlannerKind::SocialForce);
        assert_eq!(planner(kind).uses_people(), reads, "{name}");
    }
}
