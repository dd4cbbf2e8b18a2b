//! The simulated hospital: rapier2d bodies for walls, the differential-drive robot and the
//! pedestrians, stepped at the control period with social forces and acceleration limits.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64Mcg;
use rapier2d::prelude::*;
use rayon::prelude::*;

use crate::astar::{AStar, CostGrid, PlannerConfig};
use crate::error::{check_range, config_error, EngineError, Result};
use crate::grid::{Grid, Rect};
use crate::raycast::RectIndex;
use crate::sensing::{scan_into, CostmapBuilder, CostmapConfig, Disc, LidarConfig};
use crate::social_force::{
    agent_repulsion, integrate_velocity, view_weight, wall_repulsion, Agent, SocialForceConfig,
};

/// The differential-drive robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotConfig {
    /// Footprint radius [m].
    pub radius: f32,
    /// Minimum (most negative) linear velocity [m/s].
    pub v_min: f32,
    /// Maximum linear velocity [m/s].
    pub v_max: f32,
    /// Maximum |angular velocity| [rad/s].
    pub w_max: f32,
    /// Linear acceleration limit [m/s^2].
    pub acc_v: f32,
    /// Angular acceleration limit [rad/s^2].
    pub acc_w: f32,
    /// Mass [kg] (how hard it pushes and is pushed in contacts).
    pub mass: f32,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            radius: 0.25,
            v_min: -0.5,
            v_max: 1.5,
            w_max: 1.5,
            acc_v: 2.5,
            acc_w: 3.2,
            mass: 40.0,
        }
    }
}

/// The pedestrians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrowdConfig {
    /// Number of pedestrians.
    pub n_pedestrians: usize,
    /// Body radius [m].
    pub radius: f32,
    /// Mean desired speed [m/s].
    pub speed_mean: f32,
    /// Standard deviation of the desired speed [m/s].
    pub speed_std: f32,
    /// Desired speeds are clipped to [speed_min, speed_max] [m/s].
    pub speed_min: f32,
    /// See `speed_min` [m/s].
    pub speed_max: f32,
    /// Mass [kg].
    pub mass: f32,
    /// A pedestrian picks a new goal within this distance of its goal [m].
    pub goal_tolerance: f32,
    /// Resolution of the coarse grid pedestrians plan on [m].
    pub planning_resolution: f32,
    /// The robot's repulsion on pedestrians, as a multiple of another pedestrian's (people
    /// give a moving machine a wider berth than each other, as pedsim's robot force).
    pub robot_repulsion: f32,
    /// Sidestep from the robot, as a fraction of its repulsion: a push across the walking
    /// direction, away from the side the robot is on (to the right when it is dead ahead).
    /// Radial repulsion alone lets a pedestrian whose path runs through the robot stand
    /// facing it for good, in a doorway or a corridor; people step aside. 0 disables.
    pub robot_evasion: f32,
    /// The force model.
    pub forces: SocialForceConfig,
}

impl Default for CrowdConfig {
    fn default() -> Self {
        Self {
            n_pedestrians: 12,
            radius: 0.25,
            speed_mean: 1.34,
            speed_std: 0.26,
            speed_min: 0.6,
            speed_max: 2.0,
            mass: 70.0,
            goal_tolerance: 0.6,
            planning_resolution: 0.2,
            robot_repulsion: 3.0,
            robot_evasion: 1.0,
            forces: SocialForceConfig::default(),
        }
    }
}

/// Everything that configures a world.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WorldConfig {
    /// Control period [s] and physics substeps per period.
    pub timing: Timing,
    /// The robot.
    pub robot: RobotConfig,
    /// The lidar.
    pub lidar: LidarConfig,
    /// The egocentric costmap.
    pub costmap: CostmapConfig,
    /// The pedestrians.
    pub crowd: CrowdConfig,
    /// The global planner's cost model (the robot's; pedestrians use it with their radius).
    pub planner: PlannerConfig,
}

/// Control period and physics substeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Control period [s].
    pub control_period: f32,
    /// Physics substeps per control period.
    pub substeps: u32,
}

impl Default for Timing {
    fn default() -> Self {
        Self {
            control_period: 0.1,
            substeps: 2,
        }
    }
}

impl WorldConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "timing.control_period",
            self.timing.control_period,
            1e-3,
            1.0,
        )?;
        if self.timing.substeps == 0 || self.timing.substeps > 100 {
            return Err(config_error(
                "timing.substeps",
                format!("got {}, expected 1..=100", self.timing.substeps),
            ));
        }
        let r = &self.robot;
        check_range("robot.radius", r.radius, 0.05, 2.0)?;
        check_range("robot.v_max", r.v_max, 0.0, 10.0)?;
        check_range("robot.v_min", r.v_min, -10.0, r.v_max)?;
        check_range("robot.w_max", r.w_max, 0.0, 20.0)?;
        check_range("robot.acc_v", r.acc_v, 1e-3, 100.0)?;
        check_range("robot.acc_w", r.acc_w, 1e-3, 100.0)?;
        check_range("robot.mass", r.mass, 1e-3, 1e4)?;
        let c = &self.crowd;
        if c.n_pedestrians > 1000 {
            return Err(config_error(
                "crowd.n_pedestrians",
                format!("got {}, expected 0..=1000", c.n_pedestrians),
            ));
        }
        check_range("crowd.radius", c.radius, 0.05, 1.0)?;
        check_range("crowd.speed_min", c.speed_min, 0.0, 5.0)?;
        check_range("crowd.speed_max", c.speed_max, c.speed_min, 5.0)?;
        check_range("crowd.speed_mean", c.speed_mean, 0.0, 5.0)?;
        check_range("crowd.speed_std", c.speed_std, 0.0, 5.0)?;
        check_range("crowd.mass", c.mass, 1e-3, 1e4)?;
        check_range("crowd.goal_tolerance", c.goal_tolerance, 0.05, 10.0)?;
        check_range(
            "crowd.planning_resolution",
            c.planning_resolution,
            0.01,
            2.0,
        )?;
        check_range("crowd.robot_repulsion", c.robot_repulsion, 0.0, 100.0)?;
        check_range("crowd.robot_evasion", c.robot_evasion, 0.0, 100.0)?;
        c.forces.validate()?;
        self.lidar.validate()?;
        self.costmap.validate()?;
        self.planner.validate()
    }
}

/// What is derived once per map and shared (read-only) by every world on it.
#[derive(Debug)]
pub struct StaticMap {
    /// The obstacle grid.
    pub grid: Grid,
    /// Obstacle cells merged into rectangles (the static colliders).
    pub rects: Vec<Rect>,
    /// The same rectangles binned for the lidar.
    pub walls: RectIndex,
    /// The same rectangles as one compound shape, shared by every world's wall collider:
    /// one broad-phase leaf per world instead of hundreds (`None` without walls).
    pub wall_shape: Option<SharedShape>,
    /// The robot's planning costs.
    pub robot_costs: CostGrid,
    /// The pedestrians' coarse planning costs.
    pub crowd_costs: CostGrid,
    /// Named places pedestrians walk between (world [m]).
    pub places: Vec<[f32; 2]>,
    /// Per place, the pedestrians' cost-to-go field on `crowd_costs` (shortest paths to it).
    pub crowd_fields: Vec<Option<Vec<f32>>>,
    /// How far [m] plan ends inside an obstacle's inflation are moved to a passable cell (the
    /// planner config this map was built with).
    pub snap_radius: f32,
    /// Episode plans by (start, goal, snap radius) bits: episodes run between the map's
    /// places, so the same routes are planned again and again (see [`StaticMap::plan_route`]).
    route_cache: Mutex<HashMap<[u32; 5], crate::astar::Path>>,
}

/// Most routes [`StaticMap::plan_route`] keeps (a few MB at most).
const ROUTE_CACHE_CAPACITY: usize = 2048;

impl StaticMap {
    /// Derives colliders and planning grids. `places` are the destinations pedestrians walk
    /// between; with fewer than two, free points are sampled instead.
    pub fn new(grid: Grid, places: Vec<[f32; 2]>, cfg: &WorldConfig) -> Result<Self> {
        cfg.validate()?;
        for (i, p) in places.iter().enumerate() {
            if grid.is_blocked(p[0], p[1]) {
                return Err(EngineError::Map(format!(
                    "place #{i} at {p:?} is outside the map or inside an obstacle"
                )));
            }
        }
        let rects = grid.merged_rectangles();
        let extent = [
            grid.width as f32 * grid.resolution,
            grid.height as f32 * grid.resolution,
        ];
        let walls = RectIndex::new(rects.clone(), grid.origin, extent, 1.0);
        let parts: Vec<_> = rects
            .iter()
            .map(|r| {
                let centre = Vector::new((r.x0 + r.x1) * 0.5, (r.y0 + r.y1) * 0.5);
                let half = [(r.x1 - r.x0) * 0.5, (r.y1 - r.y0) * 0.5];
                (
                    Pose::from_translation(centre),
                    SharedShape::cuboid(half[0], half[1]),
                )
            })
            .collect();
        let wall_shape = (!parts.is_empty()).then(|| SharedShape::compound(parts));
        let robot_costs = CostGrid::from_grid(&grid, &cfg.planner)?;
        let crowd_cfg = PlannerConfig {
            lethal_radius: cfg.crowd.radius + 0.05,
            ..cfg.planner
        };
        let crowd_costs = coarse_costs(&grid, &crowd_cfg, cfg.crowd.planning_resolution)?;
        let crowd_fields = places
            .iter()
            .map(|p| crate::astar::cost_to_go(&crowd_costs, *p))
            .collect();
        Ok(Self {
            grid,
            rects,
            walls,
            wall_shape,
            robot_costs,
            crowd_costs,
            places,
            crowd_fields,
            snap_radius: cfg.planner.snap_radius,
            route_cache: Mutex::new(HashMap::new()),
        })
    }
}

impl StaticMap {
    /// A* for the robot. Ends inside an obstacle (or outside the map) are a `PlanningError`;
    /// ends merely in the inflated zone near a wall are moved to the nearest passable cell
    /// within `snap_radius`.
    pub fn plan(
        &self,
        planner: &mut AStar,
        start: [f32; 2],
        goal: [f32; 2],
        snap_radius: f32,
    ) -> Result<crate::astar::Path> {
        for (what, p) in [("start", start), ("goal", goal)] {
            if self.grid.is_blocked(p[0], p[1]) {
                return Err(EngineError::Planning(format!(
                    "{what} {p:?} is outside the map or inside an obstacle"
                )));
            }
        }
        planner.plan(&self.robot_costs, start, goal, snap_radius)
    }

    /// [`StaticMap::plan`], remembered for the next time the same route is asked for (A* is
    /// deterministic, so the answer is the same). For episode routes, not for replans from
    /// wherever the robot happens to be.
    pub fn plan_route(
        &self,
        planner: &mut AStar,
        start: [f32; 2],
        goal: [f32; 2],
        snap_radius: f32,
    ) -> Result<crate::astar::Path> {
        let key = [start[0], start[1], goal[0], goal[1], snap_radius].map(f32::to_bits);
        let cache = || self.route_cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(path) = cache().get(&key) {
            return Ok(path.clone());
        }
        let path = self.plan(planner, start, goal, snap_radius)?;
        let mut cache = cache();
        if cache.len() < ROUTE_CACHE_CAPACITY {
            cache.insert(key, path.clone());
        }
        Ok(path)
    }

    /// [`StaticMap::plan_route`] for many `(start, goal)` routes at once, in parallel, with
    /// this map's snap radius: an env plans all its routes up front (to know their lengths),
    /// which also fills the cache its episodes then hit.
    pub fn plan_routes(&self, routes: &[([f32; 2], [f32; 2])]) -> Vec<Result<crate::astar::Path>> {
        routes
            .par_iter()
            .map_init(AStar::new, |planner, (s, g)| {
                self.plan_route(planner, *s, *g, self.snap_radius)
            })
            .collect()
    }
}

/// Planning costs sampled at a coarser resolution than the grid (pedestrians' cheap A*).
fn coarse_costs(grid: &Grid, cfg: &PlannerConfig, resolution: f32) -> Result<CostGrid> {
    let res = resolution.max(grid.resolution);
    let w = ((grid.width as f32 * grid.resolution) / res)
        .floor()
        .max(1.0) as usize;
    let h = ((grid.height as f32 * grid.resolution) / res)
        .floor()
        .max(1.0) as usize;
    let mut penalty = vec![0.0; w * h];
    for r in 0..h {
        for c in 0..w {
            let p = [
                grid.origin[0] + (c as f32 + 0.5) * res,
                grid.origin[1] + (r as f32 + 0.5) * res,
            ];
            let d = if grid.is_blocked(p[0], p[1]) {
                0.0
            } else {
                grid.obstacle_distance(p)
            };
            penalty[r * w + c] = cfg.penalty(d);
        }
    }
    CostGrid::from_penalties(w, h, res, grid.origin, penalty)
}

/// One pedestrian's state beyond what rapier holds.
#[derive(Debug, Clone)]
struct Pedestrian {
    body: RigidBodyHandle,
    desired_speed: f32,
    path: Vec<[f32; 2]>,
    path_index: usize,
    /// Steps since the last real progress toward the current path point.
    stuck_steps: u32,
    best_distance: f32,
}

/// Contacts of the robot during the last control step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Contacts {
    /// The robot touched a wall or furniture.
    pub wall: bool,
    /// The robot touched a person.
    pub person: bool,
}

/// The rapier2d sets of one world.
struct Physics {
    pipeline: PhysicsPipeline,
    params: IntegrationParameters,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    walls: RigidBodyHandle,
    robot: RigidBodyHandle,
    robot_collider: ColliderHandle,
    /// Whether bodies use continuous collision detection (see `Physics::new`).
    use_ccd: bool,
}

impl Physics {
    fn new(map: &StaticMap, cfg: &WorldConfig, dt: f32) -> Self {
        // Continuous collision detection only where a body could tunnel: a ball that moves
        // less than its radius per substep keeps its centre on its own side of any wall, so
        // the contact pushes it back. With the defaults (2.6 m/s at most, 0.05 s substeps,
        // 0.25 m balls) it is off; it cost a quarter of the world step.
        let fastest = cfg
            .robot
            .v_max
            .abs()
            .max(cfg.robot.v_min.abs())
            .max(cfg.crowd.forces.vmax_factor * cfg.crowd.speed_max);
        let ccd = fastest * dt >= cfg.robot.radius.min(cfg.crowd.radius);
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let walls = bodies.insert(RigidBodyBuilder::fixed().build());
        if let Some(shape) = &map.wall_shape {
            let co = ColliderBuilder::new(shape.clone()).friction(0.0).build();
            colliders.insert_with_parent(co, walls, &mut bodies);
        }
        // Its motors hold the robot: people bump into it but cannot shove it (dominance).
        let robot = bodies.insert(
            RigidBodyBuilder::dynamic()
                .lock_rotations()
                .can_sleep(false)
                .ccd_enabled(ccd)
                .dominance_group(1)
                .build(),
        );
        let area = std::f32::consts::PI * cfg.robot.radius * cfg.robot.radius;
        let robot_collider = colliders.insert_with_parent(
            ColliderBuilder::ball(cfg.robot.radius)
                .density(cfg.robot.mass / area)
                .friction(0.0)
                .build(),
            robot,
            &mut bodies,
        );
        let params = IntegrationParameters {
            dt,
            ..IntegrationParameters::default()
        };
        Self {
            pipeline: PhysicsPipeline::new(),
            params,
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            walls,
            robot,
            robot_collider,
            use_ccd: ccd,
        }
    }

    fn add_pedestrian(&mut self, pos: [f32; 2], cfg: &CrowdConfig) -> RigidBodyHandle {
        let h = self.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(pos[0], pos[1]))
                .lock_rotations()
                .can_sleep(false)
                .ccd_enabled(self.use_ccd)
                .build(),
        );
        let area = std::f32::consts::PI * cfg.radius * cfg.radius;
        self.colliders.insert_with_parent(
            ColliderBuilder::ball(cfg.radius)
                .density(cfg.mass / area)
                .friction(0.0)
                .build(),
            h,
            &mut self.bodies,
        );
        h
    }

    fn step(&mut self) {
        self.pipeline.step(
            Vector::ZERO,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
    }

    fn robot_contacts(&self) -> Contacts {
        let mut c = Contacts::default();
        for pair in self.narrow_phase.contact_pairs_with(self.robot_collider) {
            if !pair.has_any_active_contact() {
                continue;
            }
            let other = if pair.collider1 == self.robot_collider {
                pair.collider2
            } else {
                pair.collider1
            };
            match self.colliders.get(other).and_then(|co| co.parent()) {
                Some(parent) if parent == self.walls => c.wall = true,
                Some(_) => c.person = true,
                None => c.wall = true,
            }
        }
        c
    }

    fn position(&self, h: RigidBodyHandle) -> [f32; 2] {
        let t = self.bodies[h].translation();
        [t.x, t.y]
    }

    fn velocity(&self, h: RigidBodyHandle) -> [f32; 2] {
        let v = self.bodies[h].linvel();
        [v.x, v.y]
    }
}

/// One simulated hospital: physics, crowd, robot, sensors.
pub struct World {
    map: Arc<StaticMap>,
    cfg: WorldConfig,
    physics: Physics,
    peds: Vec<Pedestrian>,
    rng: Pcg64Mcg,
    planner: AStar,
    costmap_builder: CostmapBuilder,
    heading: f32,
    /// Velocity the drive actually tracks (after acceleration limits): (v, w).
    drive: [f32; 2],
    goal: [f32; 2],
    time: f32,
    steps: u64,
    contacts: Contacts,
    scan: Vec<f32>,
    costmap: Vec<u8>,
    seed: u64,
}

impl World {
    /// A world on `map`; call [`World::reset`] to place the robot (it starts at the first place).
    pub fn new(map: Arc<StaticMap>, cfg: WorldConfig, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let dt = cfg.timing.control_period / cfg.timing.substeps as f32;
        let physics = Physics::new(&map, &cfg, dt);
        let costmap_builder = CostmapBuilder::new(cfg.costmap)?;
        let s = costmap_builder.size();
        let start = map.places.first().copied();
        let mut world = Self {
            physics,
            peds: Vec::new(),
            rng: Pcg64Mcg::seed_from_u64(seed),
            planner: AStar::new(),
            costmap_builder,
            heading: 0.0,
            drive: [0.0, 0.0],
            goal: [0.0, 0.0],
            time: 0.0,
            steps: 0,
            contacts: Contacts::default(),
            scan: vec![f32::INFINITY; cfg.lidar.n_beams],
            costmap: vec![0; s * s],
            seed,
            map,
            cfg,
        };
        let start = match start {
            Some(p) => [p[0], p[1], 0.0],
            None => {
                let p = world.sample_free_point(cfg.robot.radius + 0.2, &[])?;
                [p[0], p[1], 0.0]
            }
        };
        world.reset(start, [start[0], start[1]], Some(seed))?;
        Ok(world)
    }

    /// The shared static map.
    pub fn map(&self) -> &Arc<StaticMap> {
        &self.map
    }

    /// The configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }

    /// Starts a new episode: the robot at `pose = (x, y, theta)` at rest, the pedestrians
    /// respawned at random free places (at least 1 m from the robot). With `seed`, the world's
    /// random stream restarts from it, so the episode depends on nothing before the reset.
    pub fn reset(&mut self, pose: [f32; 3], goal: [f32; 2], seed: Option<u64>) -> Result<()> {
        if !pose.iter().chain(goal.iter()).all(|v| v.is_finite()) {
            return Err(config_error(
                "reset",
                format!("pose {pose:?} and goal {goal:?} must be finite"),
            ));
        }
        if self.map.grid.obstacle_distance([pose[0], pose[1]]) < self.cfg.robot.radius * 0.5 {
            return Err(EngineError::Planning(format!(
                "robot pose {pose:?} is outside the map or overlaps an obstacle"
            )));
        }
        if let Some(s) = seed {
            self.seed = s;
            self.rng = Pcg64Mcg::seed_from_u64(s);
        }
        // A fresh physics world: no contact or solver state leaks from the previous episode.
        let dt = self.cfg.timing.control_period / self.cfg.timing.substeps as f32;
        self.physics = Physics::new(&self.map, &self.cfg, dt);
        let robot = self.physics.robot;
        self.physics.bodies[robot].set_translation(Vector::new(pose[0], pose[1]), true);
        self.heading = wrap_angle(pose[2]);
        self.drive = [0.0, 0.0];
        self.goal = goal;
        self.time = 0.0;
        self.steps = 0;
        self.contacts = Contacts::default();
        self.peds.clear();
        let crowd = self.cfg.crowd;
        let speed = Normal::new(crowd.speed_mean, crowd.speed_std.max(1e-6)).expect("validated");
        let mut taken: Vec<[f32; 2]> = vec![[pose[0], pose[1]]];
        for _ in 0..crowd.n_pedestrians {
            let pos = self.sample_free_point(crowd.radius + 0.15, &taken)?;
            taken.push(pos);
            let body = self.physics.add_pedestrian(pos, &crowd);
            let desired_speed = speed
                .sample(&mut self.rng)
                .clamp(crowd.speed_min, crowd.speed_max);
            self.peds.push(Pedestrian {
                body,
                desired_speed,
                path: Vec::new(),
                path_index: 0,
                stuck_steps: 0,
                best_distance: f32::INFINITY,
            });
        }
        for i in 0..self.peds.len() {
            self.pick_new_goal(i);
        }
        self.sense();
        Ok(())
    }

    /// A random free point with `clearance` from walls and at least 1 m from every `taken` point.
    fn sample_free_point(&mut self, clearance: f32, taken: &[[f32; 2]]) -> Result<[f32; 2]> {
        let g = &self.map.grid;
        let (w, h) = (
            g.width as f32 * g.resolution,
            g.height as f32 * g.resolution,
        );
        for _ in 0..10_000 {
            let p = [
                g.origin[0] + self.rng.random::<f32>() * w,
                g.origin[1] + self.rng.random::<f32>() * h,
            ];
            if g.obstacle_distance(p) < clearance {
                continue;
            }
            // Only points pedestrians can plan from (not sealed-off pockets).
            if !self.crowd_cell_passable(p) {
                continue;
            }
            if taken
                .iter()
                .all(|q| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) >= 1.0)
            {
                return Ok(p);
            }
        }
        Err(EngineError::Map(format!(
            "could not find free space with {clearance} m clearance for a pedestrian or robot; the map is too crowded or has no free cells"
        )))
    }

    fn crowd_cell_passable(&self, p: [f32; 2]) -> bool {
        let cg = &self.map.crowd_costs;
        let c = ((p[0] - cg.origin[0]) / cg.resolution).floor();
        let r = ((p[1] - cg.origin[1]) / cg.resolution).floor();
        c >= 0.0
            && r >= 0.0
            && (c as usize) < cg.width
            && (r as usize) < cg.height
            && cg.penalty[r as usize * cg.width + c as usize].is_finite()
    }

    /// Chooses a new destination for pedestrian `i` and plans to it (coarse A*).
    fn pick_new_goal(&mut self, i: usize) {
        let pos = self.physics.position(self.peds[i].body);
        for _ in 0..8 {
            let goal = if self.map.places.len() >= 2 {
                let k = self.rng.random_range(0..self.map.places.len());
                self.map.places[k]
            } else {
                match self.sample_free_point(0.4, &[]) {
                    Ok(p) => p,
                    Err(_) => break,
                }
            };
            if (goal[0] - pos[0]).powi(2) + (goal[1] - pos[1]).powi(2) < 4.0 {
                continue;
            }
            // Shortest path: down the place's shared cost-to-go field, else A*.
            let path = match self
                .map
                .places
                .iter()
                .position(|p| *p == goal)
                .and_then(|k| self.map.crowd_fields[k].as_ref())
            {
                Some(field) => crate::astar::descend(&self.map.crowd_costs, field, pos, goal),
                None => self
                    .planner
                    .plan(&self.map.crowd_costs, pos, goal, 0.6)
                    .ok()
                    .map(|p| p.points),
            };
            if let Some(points) = path {
                let ped = &mut self.peds[i];
                ped.path = points;
                ped.path_index = 0;
                ped.stuck_steps = 0;
                ped.best_distance = f32::INFINITY;
                return;
            }
        }
        // Nowhere to go: stand still until the next attempt.
        let ped = &mut self.peds[i];
        ped.path = vec![pos];
        ped.path_index = 0;
    }

    /// Desired direction of pedestrian `i` (unit vector, or zero when it has arrived).
    fn desired_direction(&mut self, i: usize, pos: [f32; 2]) -> [f32; 2] {
        let ped = &mut self.peds[i];
        // Advance along the path past points already close.
        while ped.path_index + 1 < ped.path.len() {
            let p = ped.path[ped.path_index];
            if (p[0] - pos[0]).powi(2) + (p[1] - pos[1]).powi(2) < 0.5 * 0.5 {
                ped.path_index += 1;
                ped.best_distance = f32::INFINITY;
            } else {
                break;
            }
        }
        let target = ped.path[ped.path_index.min(ped.path.len() - 1)];
        let d = [target[0] - pos[0], target[1] - pos[1]];
        let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if n < 1e-3 {
            return [0.0, 0.0];
        }
        [d[0] / n, d[1] / n]
    }

    /// Advances one control period with the command `(v, w)` (clipped to the limits, then
    /// rate-limited by the acceleration limits). Non-finite commands are an error.
    pub fn step(&mut self, v: f32, w: f32) -> Result<()> {
        if !(v.is_finite() && w.is_finite()) {
            return Err(config_error("action", format!("({v}, {w}) must be finite")));
        }
        let rc = self.cfg.robot;
        let target = [v.clamp(rc.v_min, rc.v_max), w.clamp(-rc.w_max, rc.w_max)];
        let sub = self.cfg.timing.substeps;
        let dt = self.cfg.timing.control_period / sub as f32;
        let mut contacts = Contacts::default();
        self.update_crowd_goals();
        let mut drive_heading = self.heading;
        for _ in 0..sub {
            self.drive[0] += (target[0] - self.drive[0]).clamp(-rc.acc_v * dt, rc.acc_v * dt);
            self.drive[1] += (target[1] - self.drive[1]).clamp(-rc.acc_w * dt, rc.acc_w * dt);
            drive_heading = self.heading;
            let (s, c) = self.heading.sin_cos();
            let robot = self.physics.robot;
            self.physics.bodies[robot]
                .set_linvel(Vector::new(self.drive[0] * c, self.drive[0] * s), true);
            self.apply_social_forces(dt);
            self.physics.step();
            self.heading = wrap_angle(self.heading + self.drive[1] * dt);
            let cs = self.physics.robot_contacts();
            contacts.wall |= cs.wall;
            contacts.person |= cs.person;
        }
        // Rapier's contacts lag the last substep's motion: also check the final overlap.
        let pos = self.physics.position(self.physics.robot);
        let touch = rc.radius + 1e-3;
        contacts.wall |= self.map.grid.obstacle_distance(pos) < touch;
        let pr = self.cfg.crowd.radius;
        contacts.person |= self.peds.iter().any(|p| {
            let q = self.physics.position(p.body);
            (q[0] - pos[0]).powi(2) + (q[1] - pos[1]).powi(2) < (touch + pr).powi(2)
        });
        // The drive cannot move sideways: what it achieved along the heading it drove with
        // (that of the last substep) is its speed.
        let vel = self.physics.velocity(self.physics.robot);
        let (s, c) = drive_heading.sin_cos();
        let along = vel[0] * c + vel[1] * s;
        if along.abs() < self.drive[0].abs() {
            self.drive[0] = along;
        }
        self.contacts = contacts;
        self.time += self.cfg.timing.control_period;
        self.steps += 1;
        self.sense();
        Ok(())
    }

    /// The crowd's share of a control step without physics: goal updates and the social
    /// forces for every substep (what the crowd benchmarks time).
    pub fn crowd_only_step(&mut self) {
        self.update_crowd_goals();
        let dt = self.cfg.timing.control_period / self.cfg.timing.substeps as f32;
        for _ in 0..self.cfg.timing.substeps {
            self.apply_social_forces(dt);
        }
    }

    /// Re-plans for pedestrians that arrived or are stuck.
    fn update_crowd_goals(&mut self) {
        let tol = self.cfg.crowd.goal_tolerance;
        for i in 0..self.peds.len() {
            let pos = self.physics.position(self.peds[i].body);
            let ped = &mut self.peds[i];
            let last = *ped.path.last().unwrap_or(&pos);
            let arrived = (last[0] - pos[0]).powi(2) + (last[1] - pos[1]).powi(2) < tol * tol;
            let target = ped.path[ped.path_index.min(ped.path.len().saturating_sub(1))];
            let d = ((target[0] - pos[0]).powi(2) + (target[1] - pos[1]).powi(2)).sqrt();
            if d + 0.05 < ped.best_distance {
                ped.best_distance = d;
                ped.stuck_steps = 0;
            } else {
                ped.stuck_steps += 1;
            }
            // Stuck for 8 s (e.g. blocked by the robot in a doorway): choose elsewhere.
            if arrived || ped.stuck_steps > 80 {
                self.pick_new_goal(i);
            }
        }
    }

    /// Sets every pedestrian's velocity from the social force model for one substep.
    fn apply_social_forces(&mut self, dt: f32) {
        let f = self.cfg.crowd.forces;
        let robot_agent = Agent {
            pos: self.physics.position(self.physics.robot),
            vel: self.physics.velocity(self.physics.robot),
        };
        let agents: Vec<Agent> = self
            .peds
            .iter()
            .map(|p| Agent {
                pos: self.physics.position(p.body),
                vel: self.physics.velocity(p.body),
            })
            .collect();
        let cutoff2 = f.cutoff * f.cutoff;
        for i in 0..self.peds.len() {
            let a = agents[i];
            let e = self.desired_direction(i, a.pos);
            let v0 = self.peds[i].desired_speed;
            let desired = [e[0] * v0, e[1] * v0];
            let mut force = wall_repulsion(&f, &self.map.grid, a.pos);
            let near = |b: &Agent| {
                (a.pos[0] - b.pos[0]).powi(2) + (a.pos[1] - b.pos[1]).powi(2) <= cutoff2
            };
            for (j, b) in agents.iter().enumerate() {
                if j == i || !near(b) {
                    continue;
                }
                let fr = agent_repulsion(&f, &a, b);
                let wgt = view_weight(&f, e, a.pos, b.pos);
                force[0] += wgt * fr[0];
                force[1] += wgt * fr[1];
            }
            if near(&robot_agent) {
                let robot_k = self.cfg.crowd.robot_repulsion;
                let fr = agent_repulsion(&f, &a, &robot_agent);
                let wgt = robot_k * view_weight(&f, e, a.pos, robot_agent.pos);
                force[0] += wgt * fr[0];
                force[1] += wgt * fr[1];
                let to_robot = [robot_agent.pos[0] - a.pos[0], robot_agent.pos[1] - a.pos[1]];
                let ahead = to_robot[0] * e[0] + to_robot[1] * e[1];
                let evasion = self.cfg.crowd.robot_evasion;
                if evasion > 0.0 && ahead > 0.0 {
                    // Across the walking direction, away from the robot's side (right if dead
                    // ahead).
                    let robot_on_right = e[0] * to_robot[1] - e[1] * to_robot[0] < -1e-3;
                    let side = if robot_on_right {
                        [-e[1], e[0]]
                    } else {
                        [e[1], -e[0]]
                    };
                    let mag = evasion * robot_k * fr[0].hypot(fr[1]);
                    force[0] += mag * side[0];
                    force[1] += mag * side[1];
                }
            }
            let v = integrate_velocity(&f, a.vel, desired, force, dt, f.vmax_factor * v0);
            let body = self.peds[i].body;
            self.physics.bodies[body].set_linvel(Vector::new(v[0], v[1]), true);
        }
    }

    /// Recomputes the scan and the costmap for the current state.
    fn sense(&mut self) {
        let r = self.cfg.crowd.radius;
        let discs: Vec<Disc> = self
            .peds
            .iter()
            .map(|p| Disc {
                center: self.physics.position(p.body),
                radius: r,
            })
            .collect();
        let pose = self.robot_pose();
        scan_into(
            &self.cfg.lidar,
            &self.map.walls,
            &discs,
            pose,
            &mut self.rng,
            &mut self.scan,
        );
        let l = self.cfg.lidar;
        self.costmap_builder.build(
            &self.scan,
            l.angle_min,
            l.angle_increment,
            &mut self.costmap,
        );
    }

    /// Robot pose (x, y, theta) [m, m, rad].
    pub fn robot_pose(&self) -> [f32; 3] {
        let p = self.physics.position(self.physics.robot);
        [p[0], p[1], self.heading]
    }

    /// Robot velocity (v, w) as the drive tracks it [m/s, rad/s].
    pub fn robot_velocity(&self) -> [f32; 2] {
        self.drive
    }

    /// Pedestrian rows (x, y, vx, vy).
    pub fn pedestrians(&self) -> Vec<[f32; 4]> {
        self.peds
            .iter()
            .map(|p| {
                let x = self.physics.position(p.body);
                let v = self.physics.velocity(p.body);
                [x[0], x[1], v[0], v[1]]
            })
            .collect()
    }

    /// Distance from the robot's footprint to the nearest wall, furniture or person [m] (0 when touching).
    pub fn min_obstacle_distance(&self) -> f32 {
        let p = self.physics.position(self.physics.robot);
        let mut d = self.map.grid.obstacle_distance(p);
        let pr = self.cfg.crowd.radius;
        for ped in &self.peds {
            let q = self.physics.position(ped.body);
            let dd = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt() - pr;
            d = d.min(dd);
        }
        (d - self.cfg.robot.radius).max(0.0)
    }

    /// Distance from the robot's footprint to the nearest person only [m] (inf without people).
    pub fn min_person_distance(&self) -> f32 {
        let p = self.physics.position(self.physics.robot);
        let pr = self.cfg.crowd.radius;
        self.peds
            .iter()
            .map(|ped| {
                let q = self.physics.position(ped.body);
                (((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt()
                    - pr
                    - self.cfg.robot.radius)
                    .max(0.0)
            })
            .fold(f32::INFINITY, f32::min)
    }

    /// Contacts of the last step.
    pub fn contacts(&self) -> Contacts {
        self.contacts
    }

    /// The latest scan ranges [m].
    pub fn scan(&self) -> &[f32] {
        &self.scan
    }

    /// The latest costmap image (row-major, S x S).
    pub fn costmap(&self) -> &[u8] {
        &self.costmap
    }

    /// Costmap side in pixels.
    pub fn costmap_size(&self) -> usize {
        self.costmap_builder.size()
    }

    /// Simulated time since the reset [s].
    pub fn time(&self) -> f32 {
        self.time
    }

    /// Control steps since the reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The goal given at the reset.
    pub fn goal(&self) -> [f32; 2] {
        self.goal
    }

    /// The seed of the current random stream.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Plans a robot path (A* on the inflated static map).
    pub fn plan(&mut self, start: [f32; 2], goal: [f32; 2]) -> Result<crate::astar::Path> {
        self.map
            .plan(&mut self.planner, start, goal, self.cfg.planner.snap_radius)
    }

    /// [`World::plan`] for an episode's route, cached per map ([`StaticMap::plan_route`]).
    pub fn plan_route(&mut self, start: [f32; 2], goal: [f32; 2]) -> Result<crate::astar::Path> {
        self.map
            .plan_route(&mut self.planner, start, goal, self.cfg.planner.snap_radius)
    }

    /// Teleports pedestrian `i` and sets its velocity and desired speed (tests, scripted scenes).
    pub fn set_pedestrian(
        &mut self,
        i: usize,
        pos: [f32; 2],
        vel: [f32; 2],
        goal: Option<[f32; 2]>,
        desired_speed: Option<f32>,
    ) -> Result<()> {
        let n = self.peds.len();
        let ped = self
            .peds
            .get_mut(i)
            .ok_or_else(|| config_error("pedestrian", format!("index {i} out of range 0..{n}")))?;
        let b = &mut self.physics.bodies[ped.body];
        b.set_translation(Vector::new(pos[0], pos[1]), true);
        b.set_linvel(Vector::new(vel[0], vel[1]), true);
        if let Some(s) = desired_speed {
            ped.desired_speed = s;
        }
        if let Some(g) = goal {
            ped.path = vec![g];
            ped.path_index = 0;
            ped.stuck_steps = 0;
            ped.best_distance = f32::INFINITY;
        }
        Ok(())
    }

    /// Desired speed of each pedestrian [m/s].
    pub fn desired_speeds(&self) -> Vec<f32> {
        self.peds.iter().map(|p| p.desired_speed).collect()
    }
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(a: f32) -> f32 {
    let mut x = a.rem_euclid(2.0 * std::f32::consts::PI);
    if x > std::f32::consts::PI {
        x -= 2.0 * std::f32::consts::PI;
    }
    x
}

/// Lists every numeric field of [`WorldConfig`] once, for `get`/`set` by dotted name.
macro_rules! config_fields {
    ($m:ident) => {
        $m! {
            "timing.control_period" => timing.control_period: f32,
            "timing.substeps" => timing.substeps: u32,
            "robot.radius" => robot.radius: f32,
            "robot.v_min" => robot.v_min: f32,
            "robot.v_max" => robot.v_max: f32,
            "robot.w_max" => robot.w_max: f32,
            "robot.acc_v" => robot.acc_v: f32,
            "robot.acc_w" => robot.acc_w: f32,
            "robot.mass" => robot.mass: f32,
            "lidar.n_beams" => lidar.n_beams: usize,
            "lidar.angle_min" => lidar.angle_min: f32,
            "lidar.angle_increment" => lidar.angle_increment: f32,
            "lidar.range_max" => lidar.range_max: f32,
            "lidar.noise_std" => lidar.noise_std: f32,
            "costmap.size_m" => costmap.size_m: f32,
            "costmap.resolution" => costmap.resolution: f32,
            "costmap.inscribed_radius" => costmap.inscribed_radius: f32,
            "costmap.footprint_padding" => costmap.footprint_padding: f32,
            "costmap.inflation_radius" => costmap.inflation_radius: f32,
            "costmap.cost_scaling" => costmap.cost_scaling: f32,
            "crowd.n_pedestrians" => crowd.n_pedestrians: usize,
            "crowd.radius" => crowd.radius: f32,
            "crowd.speed_mean" => crowd.speed_mean: f32,
            "crowd.speed_std" => crowd.speed_std: f32,
            "crowd.speed_min" => crowd.speed_min: f32,
            "crowd.speed_max" => crowd.speed_max: f32,
            "crowd.mass" => crowd.mass: f32,
            "crowd.goal_tolerance" => crowd.goal_tolerance: f32,
            "crowd.planning_resolution" => crowd.planning_resolution: f32,
            "crowd.robot_repulsion" => crowd.robot_repulsion: f32,
            "crowd.robot_evasion" => crowd.robot_evasion: f32,
            "crowd.tau" => crowd.forces.tau: f32,
            "crowd.v0" => crowd.forces.v0: f32,
            "crowd.sigma" => crowd.forces.sigma: f32,
            "crowd.u0" => crowd.forces.u0: f32,
            "crowd.r" => crowd.forces.r: f32,
            "crowd.fov_deg" => crowd.forces.fov_deg: f32,
            "crowd.out_of_view_weight" => crowd.forces.out_of_view_weight: f32,
            "crowd.step_time" => crowd.forces.step_time: f32,
            "crowd.cutoff" => crowd.forces.cutoff: f32,
            "crowd.vmax_factor" => crowd.forces.vmax_factor: f32,
            "planner.lethal_radius" => planner.lethal_radius: f32,
            "planner.cost_radius" => planner.cost_radius: f32,
            "planner.cost_weight" => planner.cost_weight: f32,
            "planner.cost_decay" => planner.cost_decay: f32,
            "planner.snap_radius" => planner.snap_radius: f32
        }
    };
}

impl WorldConfig {
    config_fields!(impl_get);
    config_fields!(impl_set);

    /// Applies `(key, value)` overrides, then validates (a consistent default for the lidar
    /// increment: when only `lidar.n_beams` changes, beams stay spread over 360 degrees).
    pub fn with_overrides(mut self, overrides: &[(String, f64)]) -> Result<Self> {
        let mut increment_given = false;
        for (k, v) in overrides {
            self.set(k, *v)?;
            increment_given |= k == "lidar.angle_increment";
        }
        if !increment_given {
            self.lidar.angle_increment =
                2.0 * std::f32::consts::PI / self.lidar.n_beams.max(1) as f32;
        }
        self.validate()?;
        Ok(self)
    }
}
