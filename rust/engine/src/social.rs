//! People-aware pieces of the task (docs/social.md): the people the robot's layers are given,
//! the social costmap layer the expert's local planner reads, and the social reward term.
//!
//! Where people come from is one function, [`people_ground_truth`]: the simulator's own
//! positions and velocities (privileged information a real robot does not have), limited to
//! the people the lidar sees. A lidar people tracker can replace it by producing the same
//! [`PersonState`] list.

use nav_core_planners::{CostmapView, INSCRIBED};

use crate::error::{check_range, Result};
use crate::world::World;

/// One person as the robot's layers see it, in the robot frame (x forward, y left): centre,
/// velocity and body radius (the planners' type, so the expert's planner reads the same list).
pub use nav_core_planners::PersonState;

/// The social costmap layer: an asymmetric Gaussian around each person, stretched ahead of
/// them along their velocity (Kirby 2010; the shape of ROS's social_navigation_layers and
/// Nav2's people layers). Off while `amplitude` is 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeopleCostConfig {
    /// Cost at a person's centre, in costmap units (0 = off; at most 252, below the
    /// inscribed value, so the layer never makes a cell illegal).
    pub amplitude: f32,
    /// Width of the Gaussian beside and behind a person [m].
    pub sigma: f32,
    /// The width ahead of a person is `sigma + front_per_speed * speed` [s].
    pub front_per_speed: f32,
    /// The expert's local path (and goal) is bent round each person to at least this from
    /// their centre [m] (0 = not bent; [`bend_round_people`]): DWA's path terms pull its
    /// trajectories back to the path, so the cost alone hardly moves it sideways.
    pub path_clearance: f32,
}

impl Default for PeopleCostConfig {
    fn default() -> Self {
        Self {
            amplitude: 0.0,
            sigma: 0.6,
            front_per_speed: 1.0,
            path_clearance: 0.0,
        }
    }
}

/// The social reward term (off while both weights are 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SocialRewardConfig {
    /// Weight of the intrusion term `-w * sum (1 - d / r_ps) * max(0, closing speed)` over the
    /// people whose footprint gap `d` is below `personal_space`.
    pub intrusion_weight: f32,
    /// Personal-space radius, footprint to footprint [m] (the metrics' 0.45 m by default).
    pub personal_space: f32,
    /// Weight of the passing-side term: `-w * (1 - d / passing_range)` for each oncoming
    /// person ahead on the robot's right (right-hand traffic: people pass on the robot's left).
    pub passing_side_weight: f32,
    /// Footprint gap within which the passing-side term counts a person [m].
    pub passing_range: f32,
}

impl Default for SocialRewardConfig {
    fn default() -> Self {
        Self {
            intrusion_weight: 0.0,
            personal_space: 0.45,
            passing_side_weight: 0.0,
            passing_range: 2.0,
        }
    }
}

impl PeopleCostConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        check_range("people_cost.amplitude", self.amplitude, 0.0, 252.0)?;
        check_range("people_cost.sigma", self.sigma, 0.05, 5.0)?;
        check_range(
            "people_cost.front_per_speed",
            self.front_per_speed,
            0.0,
            10.0,
        )?;
        check_range("people_cost.path_clearance", self.path_clearance, 0.0, 3.0)
    }
}

impl SocialRewardConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        check_range("social.intrusion_weight", self.intrusion_weight, 0.0, 1e3)?;
        check_range("social.personal_space", self.personal_space, 0.05, 5.0)?;
        check_range(
            "social.passing_side_weight",
            self.passing_side_weight,
            0.0,
            1e3,
        )?;
        check_range("social.passing_range", self.passing_range, 0.05, 10.0)
    }

    /// Whether the term is on at all.
    pub fn enabled(&self) -> bool {
        self.intrusion_weight > 0.0 || self.passing_side_weight > 0.0
    }
}

/// A person counts as seen when the lidar beam toward their centre returns no closer than
/// this in front of their body [m] (the beam is not blocked by a wall before them).
const VISIBILITY_TOLERANCE: f32 = 0.1;

/// The people the lidar sees, in the robot frame, from the simulator's ground truth
/// (privileged: positions and velocities exactly, whatever the scan's noise). A person is seen
/// when they are within the lidar's range and the beam toward their centre is not blocked
/// before their body. The one source of people for the social layer and the supervisor's
/// people input; a lidar tracker's output can stand in for it.
pub fn people_ground_truth(world: &World) -> Vec<PersonState> {
    let pose = world.robot_pose();
    people_seen(world)
        .iter()
        .map(|p| person_in_robot_frame(p, pose))
        .collect()
}

/// The people of [`people_ground_truth`] in the world frame (positions and velocities as the
/// simulator has them): what a robot's control step is handed in its path frame
/// (`ControlStep.step(people=...)`) to decide exactly as the env's task does.
pub fn people_seen(world: &World) -> Vec<PersonState> {
    let cfg = world.config();
    let lidar = cfg.lidar;
    let person_radius = cfg.crowd.radius;
    let pose = world.robot_pose();
    let scan = world.scan();
    let n = scan.len();
    let mut out = Vec::new();
    let radii = world.pedestrian_radii();
    for (row, radius) in world.pedestrians().into_iter().zip(radii) {
        if !row.iter().all(|x| x.is_finite()) {
            continue;
        }
        let person = PersonState {
            position: [row[0], row[1]],
            velocity: [row[2], row[3]],
            radius,
        };
        let position = person_in_robot_frame(&person, pose).position;
        let d = position[0].hypot(position[1]);
        if d - person_radius > lidar.range_max {
            continue;
        }
        if n > 0 && lidar.angle_increment > 0.0 {
            let bearing = position[1].atan2(position[0]);
            let k = ((bearing - lidar.angle_min) / lidar.angle_increment).round() as i64;
            let range = scan[k.rem_euclid(n as i64) as usize];
            if range.is_finite() && range < d - person_radius - VISIBILITY_TOLERANCE {
                continue;
            }
        }
        out.push(person);
    }
    out
}

/// `person` (world frame, or any frame `pose` is given in) as the robot at `pose` (x, y,
/// theta) sees it: centre and velocity rotated into the robot frame (x forward, y left).
/// The one transform of the env's ground truth and of the people a robot's control step is
/// handed, so that both give the planners the same numbers.
pub fn person_in_robot_frame(person: &PersonState, pose: [f32; 3]) -> PersonState {
    let (sin, cos) = pose[2].sin_cos();
    let (dx, dy) = (person.position[0] - pose[0], person.position[1] - pose[1]);
    let [vx, vy] = person.velocity;
    PersonState {
        position: [cos * dx + sin * dy, -sin * dx + cos * dy],
        velocity: [cos * vx + sin * vy, -sin * vx + cos * vy],
        radius: person.radius,
    }
}

/// The social layer's cost at robot-frame point `p` for one person (0 when the layer is off).
pub fn person_cost(cfg: &PeopleCostConfig, person: &PersonState, p: [f32; 2]) -> f32 {
    if cfg.amplitude <= 0.0 {
        return 0.0;
    }
    let [vx, vy] = person.velocity;
    let speed = vx.hypot(vy);
    // Axes: along the person's motion (their facing when still is unknown: the x axis) and
    // across it.
    let (ux, uy) = if speed > 1e-3 {
        (vx / speed, vy / speed)
    } else {
        (1.0, 0.0)
    };
    let (dx, dy) = (p[0] - person.position[0], p[1] - person.position[1]);
    let along = dx * ux + dy * uy;
    let across = -dx * uy + dy * ux;
    let sigma_along = if along > 0.0 {
        cfg.sigma + cfg.front_per_speed * speed
    } else {
        cfg.sigma
    };
    let e = 0.5 * (along / sigma_along).powi(2) + 0.5 * (across / cfg.sigma).powi(2);
    cfg.amplitude * (-e).exp()
}

/// Writes the social layer into a robot-centred, heading-up costmap image (`size * size`
/// cells of `resolution` m, the layout of [`nav_core_planners::CostmapView`]): each cell
/// takes the larger of its value and the people's cost (as costmap_2d's max combination),
/// so lethal and inscribed cells stay what they are.
pub fn add_people_cost(
    cfg: &PeopleCostConfig,
    people: &[PersonState],
    costmap: &mut [u8],
    size: usize,
    resolution: f32,
) {
    if cfg.amplitude <= 0.0 || people.is_empty() {
        return;
    }
    let half = 0.5 * size as f32;
    for row in 0..size {
        let x = (half - row as f32 - 0.5) * resolution;
        for col in 0..size {
            let y = (half - col as f32 - 0.5) * resolution;
            let cost = people
                .iter()
                .map(|q| person_cost(cfg, q, [x, y]))
                .fold(0.0, f32::max);
            let value = cost.round().min(252.0) as u8;
            let cell = &mut costmap[row * size + col];
            if value > *cell {
                *cell = value;
            }
        }
    }
}

/// How far before and after a person the bend of [`bend_round_people`] tapers off [m].
pub const BEND_TAPER: f32 = 2.0;

/// Bends a robot-frame path round people: each point beside a person (within `clearance` of
/// them along the path's direction there) moves sideways until it passes `clearance` from their
/// centre, to the side away from the person, or to the robot's right for a person on the path
/// (right-hand traffic); before and after, the sideways offset tapers to 0 over
/// [`BEND_TAPER`]. A move that would put the point on an
/// inscribed or lethal cell of `costmap` is shortened to the last free cell (in 0.05 m steps).
/// `goal` moves with the path's last direction.
pub fn bend_round_people(
    path: &mut [[f32; 2]],
    goal: &mut [f32; 2],
    people: &[PersonState],
    clearance: f32,
    costmap: &CostmapView<'_>,
) {
    if clearance <= 0.0 || people.is_empty() {
        return;
    }
    // each point moves across the path's own direction there (the neighbours before any
    // moved): the previous point as it was, kept aside
    let n = path.len();
    let mut last_dir = [1.0f32, 0.0];
    let mut prev = [0.0f32, 0.0];
    for k in 0..n {
        let next = if k + 1 < n { path[k + 1] } else { *goal };
        let dir = unit([next[0] - prev[0], next[1] - prev[1]]).unwrap_or(last_dir);
        last_dir = dir;
        prev = path[k];
        path[k] = bend_point(path[k], dir, people, clearance, costmap);
    }
    *goal = bend_point(*goal, last_dir, people, clearance, costmap);
}

fn unit(v: [f32; 2]) -> Option<[f32; 2]> {
    let l = v[0].hypot(v[1]);
    (l > 1e-6).then(|| [v[0] / l, v[1] / l])
}

fn bend_point(
    p: [f32; 2],
    dir: [f32; 2],
    people: &[PersonState],
    clearance: f32,
    costmap: &CostmapView<'_>,
) -> [f32; 2] {
    let normal = [-dir[1], dir[0]]; // the path's left
    let mut shift = 0.0f32;
    for q in people {
        let rel = [q.position[0] - p[0], q.position[1] - p[1]];
        let along = (rel[0] * dir[0] + rel[1] * dir[1]).abs();
        // the full clearance beside the person, tapering to none BEND_TAPER before and after
        // (DWA scores a trajectory's end point, metres ahead: a bend only beside the person
        // would lie between the end points)
        let needed = clearance * (1.0 - (along - clearance).max(0.0) / BEND_TAPER).max(0.0);
        let side = rel[0] * normal[0] + rel[1] * normal[1];
        if side.abs() >= needed {
            continue;
        }
        // person on the left (or on the path): move right; on the right: move left
        let wanted = if side >= 0.0 {
            side - needed
        } else {
            side + needed
        };
        if wanted.abs() > shift.abs() {
            shift = wanted;
        }
    }
    if shift == 0.0 {
        return p;
    }
    let free = |s: f32| {
        let at = [p[0] + normal[0] * s, p[1] + normal[1] * s];
        costmap.cost_at(at).is_none_or(|c| c < INSCRIBED)
    };
    let step = 0.05f32.copysign(shift);
    let mut s = 0.0f32;
    while (s + step).abs() <= shift.abs() && free(s + step) {
        s += step;
    }
    if free(shift) && (shift - s).abs() < step.abs() {
        s = shift;
    }
    [p[0] + normal[0] * s, p[1] + normal[1] * s]
}

/// The robot for the social reward: world-frame position [m] and velocity [m/s], footprint
/// radius [m].
#[derive(Debug, Clone, Copy)]
pub struct RobotMotion {
    /// Position [m].
    pub position: [f32; 2],
    /// Heading [rad].
    pub heading: f32,
    /// Velocity [m/s].
    pub velocity: [f32; 2],
    /// Footprint radius [m].
    pub radius: f32,
}

/// The social reward term (<= 0) for the robot among `people` (world-frame rows x, y, vx, vy;
/// non-finite rows ignored) of body radius `person_radius`:
/// `-intrusion_weight * sum (1 - d / personal_space) * max(0, closing speed)` over the people
/// whose footprint gap `d` is below `personal_space` (closing speed: how fast the gap
/// shrinks, both motions counted), plus `-passing_side_weight * (1 - d / passing_range)` for
/// each person within `passing_range` ahead of the robot, walking toward it, on its right.
pub fn social_reward(
    cfg: &SocialRewardConfig,
    robot: &RobotMotion,
    people: &[[f32; 4]],
    person_radius: f32,
) -> f32 {
    if !cfg.enabled() {
        return 0.0;
    }
    let (sin, cos) = robot.heading.sin_cos();
    let mut intrusion = 0.0f32;
    let mut wrong_side = 0.0f32;
    for row in people {
        if !row.iter().all(|x| x.is_finite()) {
            continue;
        }
        let rel = [row[0] - robot.position[0], row[1] - robot.position[1]];
        let centre = rel[0].hypot(rel[1]);
        let gap = (centre - robot.radius - person_radius).max(0.0);
        if gap < cfg.personal_space && centre > 1e-6 {
            let rel_v = [row[2] - robot.velocity[0], row[3] - robot.velocity[1]];
            let closing = -(rel[0] * rel_v[0] + rel[1] * rel_v[1]) / centre;
            intrusion += (1.0 - gap / cfg.personal_space) * closing.max(0.0);
        }
        if gap < cfg.passing_range {
            // In the robot frame: ahead (x > 0), on the right (y < 0), walking toward it.
            let x = cos * rel[0] + sin * rel[1];
            let y = -sin * rel[0] + cos * rel[1];
            let vx = cos * row[2] + sin * row[3];
            if x > 0.0 && y < 0.0 && vx < 0.0 {
                wrong_side += 1.0 - gap / cfg.passing_range;
            }
        }
    }
    let penalty = cfg.intrusion_weight * intrusion + cfg.passing_side_weight * wrong_side;
    if penalty > 0.0 {
        -penalty
    } else {
        0.0 // (not -0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn on() -> PeopleCostConfig {
        PeopleCostConfig {
            amplitude: 200.0,
            ..PeopleCostConfig::default()
        }
    }

    #[test]
    fn the_layer_costs_more_ahead_of_a_walking_person_than_behind() {
        let walker = PersonState {
            position: [2.0, 0.0],
            velocity: [-1.2, 0.0],
            radius: 0.25,
        };
        let cfg = on();
        for d in [0.5f32, 1.0, 1.5] {
            let ahead = person_cost(&cfg, &walker, [2.0 - d, 0.0]);
            let behind = person_cost(&cfg, &walker, [2.0 + d, 0.0]);
            assert!(
                ahead > behind + 1.0,
                "at {d} m: ahead {ahead}, behind {behind}"
            );
        }
        // A standing person's cost is symmetric, and the layer is off at amplitude 0.
        let still = PersonState {
            velocity: [0.0, 0.0],
            ..walker
        };
        let a = person_cost(&cfg, &still, [1.0, 0.0]);
        let b = person_cost(&cfg, &still, [3.0, 0.0]);
        assert!((a - b).abs() < 1e-3, "{a} {b}");
        assert_eq!(
            person_cost(&PeopleCostConfig::default(), &walker, [1.0, 0.0]),
            0.0
        );
    }

    #[test]
    fn the_layer_keeps_lethal_cells_and_raises_free_ones_near_people() {
        let size = 60;
        let mut map = vec![0u8; size * size];
        map[0] = 254;
        let person = PersonState {
            position: [1.0, 0.0],
            velocity: [0.0, 0.0],
            radius: 0.25,
        };
        add_people_cost(&on(), &[person], &mut map, size, 0.1);
        assert_eq!(map[0], 254);
        // The cell holding (1.05, 0.05): row 30 - 10 - 1 = 19, col 29.
        assert!(map[19 * size + 29] >= 195, "{}", map[19 * size + 29]);
        assert!(map.iter().all(|&c| c <= 252 || c == 254));
        let mut off = vec![0u8; size * size];
        add_people_cost(&PeopleCostConfig::default(), &[person], &mut off, size, 0.1);
        assert!(off.iter().all(|&c| c == 0));
    }

    #[test]
    fn the_path_bends_away_from_a_person_and_to_the_right_for_one_on_it() {
        let free = vec![0u8; 60 * 60];
        let map = CostmapView::new(&free, 60, 0.1).unwrap();
        let straight: Vec<[f32; 2]> = (0..25).map(|k| [0.1 * k as f32, 0.0]).collect();
        for (person_y, want_side) in [(0.3f32, -1.0f32), (-0.3, 1.0), (0.0, -1.0)] {
            let mut path = straight.clone();
            let mut goal = [2.5, 0.0];
            let person = PersonState {
                position: [1.5, person_y],
                velocity: [0.0, 0.0],
                radius: 0.25,
            };
            bend_round_people(&mut path, &mut goal, &[person], 1.0, &map);
            let nearest = path
                .iter()
                .map(|p| (p[0] - 1.5).hypot(p[1] - person_y))
                .fold(f32::INFINITY, f32::min);
            assert!(nearest > 0.95, "person at y {person_y}: {nearest}");
            let beside = path[15];
            assert!(
                beside[1] * want_side > 0.5,
                "person at y {person_y}: {beside:?}"
            );
            // the bend tapers off before the person
            assert!(
                path[0][1].abs() < beside[1].abs(),
                "{:?} {beside:?}",
                path[0]
            );
        }
    }

    #[test]
    fn the_bent_path_stops_at_walls() {
        // a wall 0.4 m to the robot's right: the path cannot move more than that
        let mut data = vec![0u8; 60 * 60];
        for row in 0..60 {
            for col in 34..60 {
                data[row * 60 + col] = 253;
            }
        }
        let map = CostmapView::new(&data, 60, 0.1).unwrap();
        let mut path: Vec<[f32; 2]> = (0..25).map(|k| [0.1 * k as f32, 0.0]).collect();
        let mut goal = [2.5, 0.0];
        let person = PersonState {
            position: [1.5, 0.1],
            velocity: [0.0, 0.0],
            radius: 0.25,
        };
        bend_round_people(&mut path, &mut goal, &[person], 1.0, &map);
        for p in &path {
            assert!(map.cost_at(*p).unwrap() < 253, "{p:?}");
        }
    }

    fn robot(v: f32) -> RobotMotion {
        RobotMotion {
            position: [0.0, 0.0],
            heading: 0.0,
            velocity: [v, 0.0],
            radius: 0.25,
        }
    }

    #[test]
    fn the_social_reward_is_zero_far_from_people_and_negative_closing_in() {
        let cfg = SocialRewardConfig {
            intrusion_weight: 1.0,
            ..SocialRewardConfig::default()
        };
        // Nobody near (3 m away) or nobody at all: 0.
        assert_eq!(
            social_reward(&cfg, &robot(1.0), &[[3.0, 0.0, 0.0, 0.0]], 0.25),
            0.0
        );
        assert_eq!(social_reward(&cfg, &robot(1.0), &[], 0.25), 0.0);
        // A standing person 0.2 m from the footprint, the robot driving at them: negative.
        let close = [[0.7, 0.0, 0.0, 0.0]];
        let r = social_reward(&cfg, &robot(1.0), &close, 0.25);
        assert!(r < -0.1, "{r}");
        // The same person while the robot backs away or stands: no closing speed, 0.
        assert_eq!(social_reward(&cfg, &robot(-0.3), &close, 0.25), 0.0);
        assert_eq!(social_reward(&cfg, &robot(0.0), &close, 0.25), 0.0);
        // Off by default.
        let default = SocialRewardConfig::default();
        assert_eq!(social_reward(&default, &robot(1.0), &close, 0.25), 0.0);
    }

    #[test]
    fn the_passing_side_term_counts_oncoming_people_on_the_right_only() {
        let cfg = SocialRewardConfig {
            passing_side_weight: 1.0,
            ..SocialRewardConfig::default()
        };
        let right = [[1.5, -0.6, -1.0, 0.0]];
        let left = [[1.5, 0.6, -1.0, 0.0]];
        let same_way = [[1.5, -0.6, 1.0, 0.0]];
        assert!(social_reward(&cfg, &robot(0.5), &right, 0.25) < 0.0);
        assert_eq!(social_reward(&cfg, &robot(0.5), &left, 0.25), 0.0);
        assert_eq!(social_reward(&cfg, &robot(0.5), &same_way, 0.25), 0.0);
    }
}
