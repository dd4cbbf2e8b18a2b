//! Pure pursuit closed-loop: a simulated unicycle follows circles and lines.
use nav_core_planners::{pure_pursuit, PurePursuitConfig};

/// World-frame pose (x, y, heading).
type Pose = [f32; 3];

fn to_robot(pose: Pose, p: [f32; 2]) -> [f32; 2] {
    let (s, c) = pose[2].sin_cos();
    let (dx, dy) = (p[0] - pose[0], p[1] - pose[1]);
    [c * dx + s * dy, -s * dx + c * dy]
}

/// Exact unicycle step.
fn step(pose: Pose, [v, w]: [f32; 2], dt: f32) -> Pose {
    if w.abs() < 1e-9 {
        let (s, c) = pose[2].sin_cos();
        [pose[0] + v * dt * c, pose[1] + v * dt * s, pose[2]]
    } else {
        let th = pose[2] + w * dt;
        [
            pose[0] + v / w * (th.sin() - pose[2].sin()),
            pose[1] - v / w * (th.cos() - pose[2].cos()),
            th,
        ]
    }
}

/// Follows `world_path` (densely sampled) from `pose` for `steps` control periods; returns the
/// poses. The planner sees the path from the point nearest the robot, 3 m ahead.
fn follow(world_path: &[[f32; 2]], mut pose: Pose, steps: usize) -> Vec<Pose> {
    let cfg = PurePursuitConfig::default();
    let mut out = Vec::new();
    for _ in 0..steps {
        let nearest = (0..world_path.len())
            .min_by(|&a, &b| {
                let da = to_robot(pose, world_path[a]);
                let db = to_robot(pose, world_path[b]);
                da[0].hypot(da[1]).total_cmp(&db[0].hypot(db[1]))
            })
            .unwrap();
        let ahead: Vec<[f32; 2]> = (0..60)
            .map(|k| to_robot(pose, world_path[(nearest + k) % world_path.len()]))
            .collect();
        let cmd = pure_pursuit(&ahead, &cfg).unwrap();
        pose = step(pose, cmd, 0.1);
        out.push(pose);
    }
    out
}

#[test]
fn circle_of_radius_one_and_a_half_is_tracked_within_five_centimetres() {
    let r = 1.5f32;
    let n = (2.0 * std::f32::consts::PI * r / 0.05) as usize;
    let circle: Vec<[f32; 2]> = (0..n)
        .map(|i| {
            let a = i as f32 / n as f32 * 2.0 * std::f32::consts::PI;
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    // Start 0.15 m outside the circle, heading along it (counter-clockwise).
    let poses = follow(&circle, [r + 0.15, 0.0, std::f32::consts::FRAC_PI_2], 400);
    let errors: Vec<f32> = poses.iter().map(|p| (p[0].hypot(p[1]) - r).abs()).collect();
    let settled = errors[100..].iter().fold(0.0f32, |a, &b| a.max(b));
    assert!(
        settled < 0.05,
        "cross-track error after settling {settled} m"
    );
    // It went round (20 m at 0.5 m/s is > 2 laps) rather than stopping.
    let turned: f32 = poses.windows(2).map(|w| w[1][2] - w[0][2]).sum();
    assert!(
        turned > 2.0 * 2.0 * std::f32::consts::PI,
        "turned {turned} rad"
    );
}

#[test]
fn straight_line_from_an_offset_converges() {
    let line: Vec<[f32; 2]> = (0..400).map(|i| [i as f32 * 0.05, 0.0]).collect();
    let poses = follow(&line, [0.0, 0.25, -0.4], 150);
    let last = poses.last().unwrap();
    assert!(last[1].abs() < 0.01, "lateral error {} m", last[1]);
    assert!(last[2].abs() < 0.05, "heading error {} rad", last[2]);
    // The error shrinks: no overshoot beyond a few centimetres.
    assert!(poses.iter().all(|p| p[1] > -0.05), "overshoot");
}

#[test]
fn stops_at_the_end_of_the_path() {
    let line: Vec<[f32; 2]> = (0..=20).map(|i| [i as f32 * 0.05, 0.0]).collect();
    let cfg = PurePursuitConfig::default();
    let mut pose: Pose = [0.0, 0.0, 0.0];
    for _ in 0..100 {
        let rel: Vec<[f32; 2]> = line.iter().map(|p| to_robot(pose, *p)).collect();
        pose = step(pose, pure_pursuit(&rel, &cfg).unwrap(), 0.1);
    }
    assert!(
        (pose[0] - 1.0).abs() <= 0.06 && pose[1].abs() < 0.01,
        "{pose:?}"
    );
    let rel: Vec<[f32; 2]> = line.iter().map(|p| to_robot(pose, *p)).collect();
    assert_eq!(pure_pursuit(&rel, &cfg).unwrap(), [0.0, 0.0]);
}
