//! The simulated hospital: rapier2d bodies for walls, the differential-drive robot and the
//! pedestrians, stepped at the control period with social forces and acceleration limits.

mod config;
mod crowd;
mod groups;
mod headway;
mod kinds;
mod models;
mod perturb;
mod physics;
mod queues;
mod reactions;
mod script;
mod static_map;

pub use config::{CrowdConfig, RobotConfig, Timing, WorldConfig};
pub use groups::{ConversationSpec, GroupConfig};
pub use headway::HeadwayConfig;
pub use kinds::{KindConfig, PersonKind};
pub use perturb::PerturbConfig;
pub use physics::Contacts;
pub use queues::{QueueEvent, QueueSpec};
pub use reactions::{Reaction, ReactionConfig};
pub use script::{PedestrianScript, ScriptEnd, ScriptPoint};
pub use static_map::StaticMap;

use std::sync::Arc;

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64Mcg;
use rapier2d::prelude::*;

use crate::astar::AStar;
use crate::error::{config_error, EngineError, Result};
use crate::sensing::{scan_into, CostmapBuilder, Disc};

use crowd::Pedestrian;
use perturb::Perturbations;
use physics::Physics;
use rand::Rng;
use reactions::ReactionState;
use script::ScriptState;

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
    /// Scripted people placed at every reset before the crowd ([`World::set_scripts`]).
    scripts: Vec<PedestrianScript>,
    /// Conversations and queues placed at every reset ([`World::set_gatherings`]).
    gatherings: (Vec<ConversationSpec>, Vec<QueueSpec>),
    /// The episode's walking groups, conversations and queues (`groups.rs`).
    social: groups::Social,
    /// Delay, lag, noise, drift, dropout, jitter (docs/robustness.md; off by default).
    perturb: Perturbations,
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
            scripts: Vec::new(),
            gatherings: (Vec::new(), Vec::new()),
            social: groups::Social::default(),
            perturb: Perturbations::new(cfg.perturb, seed),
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

    /// Scripted people for the following resets (until replaced; empty: none): pedestrians
    /// `0..scripts.len()` follow them, the crowd's `crowd.n_pedestrians` come after. Checked
    /// here (the numbers) and at the reset (each start must be free space).
    pub fn set_scripts(&mut self, scripts: Vec<PedestrianScript>) -> Result<()> {
        for (k, s) in scripts.iter().enumerate() {
            s.validate(k)?;
        }
        self.scripts = scripts;
        Ok(())
    }

    /// The scripts set by [`World::set_scripts`].
    pub fn scripts(&self) -> &[PedestrianScript] {
        &self.scripts
    }

    /// Starts a new episode: the robot at `pose = (x, y, theta)` at rest, the scripted people
    /// at their starts ([`World::set_scripts`]), the other pedestrians respawned at random free
    /// places (at least 1 m from the robot and the scripted people). With `seed`, the world's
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
        self.perturb.reset(seed);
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
        for (k, script) in self.scripts.iter().enumerate() {
            let p = script.start;
            if self.map.grid.obstacle_distance(p) < crowd.radius * 0.5 {
                return Err(config_error(
                    &format!("people[{k}].start"),
                    format!("{p:?} is outside the map or on an obstacle"),
                ));
            }
            taken.push(p);
            let person = crowd.kind.body(script.kind, &crowd);
            let body = self.physics.add_body(p, person.radius, person.mass);
            self.peds.push(Pedestrian {
                body,
                desired_speed: script.speed,
                path: vec![p],
                path_index: 0,
                stuck_steps: 0,
                best_distance: f32::INFINITY,
                script: Some(ScriptState::new(script.clone())),
                radius: person.radius,
                kind: script.kind,
                reaction: ReactionState::new(script.reaction()),
            });
        }
        let scripted = self.peds.len();
        for _ in 0..crowd.n_pedestrians {
            // Kinds and reactions are drawn only when mixed: no draw keeps today's stream.
            let kind = self.draw_kind();
            let person = crowd.kind.body(kind, &crowd);
            let pos = self.sample_free_point(person.radius + 0.15, &taken)?;
            taken.push(pos);
            let body = self.physics.add_body(pos, person.radius, person.mass);
            let mut desired_speed = speed
                .sample(&mut self.rng)
                .clamp(crowd.speed_min, crowd.speed_max);
            if let Some((lo, hi)) = person.speed {
                desired_speed = lo + (hi - lo) * self.rng.random::<f32>();
            }
            let reaction = ReactionState::new(self.draw_reaction());
            self.peds.push(Pedestrian {
                body,
                desired_speed,
                path: Vec::new(),
                path_index: 0,
                stuck_steps: 0,
                best_distance: f32::INFINITY,
                script: None,
                radius: person.radius,
                kind,
                reaction,
            });
        }
        for i in scripted..self.peds.len() {
            self.pick_new_goal(i);
        }
        self.place_social(scripted)?;
        self.sense();
        Ok(())
    }

    /// Advances one control period with the command `(v, w)` (clipped to the limits, then
    /// rate-limited by the acceleration limits). Non-finite commands are an error.
    pub fn step(&mut self, v: f32, w: f32) -> Result<()> {
        if !(v.is_finite() && w.is_finite()) {
            return Err(config_error("action", format!("({v}, {w}) must be finite")));
        }
        let rc = self.cfg.robot;
        let target = [v.clamp(rc.v_min, rc.v_max), w.clamp(-rc.w_max, rc.w_max)];
        let target = self.perturb.delayed(target);
        let sub = self.cfg.timing.substeps;
        let period = self.perturb.period(self.cfg.timing.control_period);
        let dt = period / sub as f32;
        if self.perturb.cfg.jitter > 0.0 {
            self.physics.params.dt = dt;
        }
        let tracking = self.perturb.tracking();
        let start = self.physics.position(self.physics.robot);
        let mut contacts = Contacts::default();
        self.update_crowd_goals();
        let mut drive_heading = self.heading;
        for _ in 0..sub {
            self.perturb.track(&mut self.drive, target, &rc, dt);
            drive_heading = self.heading;
            let (s, c) = self.heading.sin_cos();
            let robot = self.physics.robot;
            let moved = self.drive[0] * tracking[0];
            self.physics.bodies[robot].set_linvel(Vector::new(moved * c, moved * s), true);
            self.apply_social_forces(dt);
            self.physics.step();
            self.heading = wrap_angle(self.heading + self.drive[1] * tracking[1] * dt);
            let cs = self.physics.robot_contacts();
            contacts.wall |= cs.wall;
            contacts.person |= cs.person;
        }
        // Rapier's contacts lag the last substep's motion: also check the final overlap.
        let pos = self.physics.position(self.physics.robot);
        let touch = rc.radius + 1e-3;
        contacts.wall |= self.map.grid.obstacle_distance(pos) < touch;
        contacts.person |= self.peds.iter().any(|p| {
            let q = self.physics.position(p.body);
            (q[0] - pos[0]).powi(2) + (q[1] - pos[1]).powi(2) < (touch + p.radius).powi(2)
        });
        // The drive cannot move sideways: what it achieved along the heading it drove with
        // (that of the last substep) is its speed.
        let vel = self.physics.velocity(self.physics.robot);
        let (s, c) = drive_heading.sin_cos();
        let along = vel[0] * c + vel[1] * s;
        if along.abs() < (self.drive[0] * tracking[0]).abs() {
            self.drive[0] = along / tracking[0];
        }
        self.perturb.odometry(start, pos, period);
        self.contacts = contacts;
        self.time += period;
        self.steps += 1;
        self.sense();
        Ok(())
    }

    /// Recomputes the scan and the costmap for the current state.
    fn sense(&mut self) {
        let discs: Vec<Disc> = self
            .peds
            .iter()
            .map(|p| Disc {
                center: self.physics.position(p.body),
                radius: p.radius,
            })
            .collect();
        let pose = self.robot_pose();
        scan_into(
            &self.cfg.lidar,
            &self.map.walls,
            &discs,
            pose,
            &mut self.perturb.lidar_rng,
            &mut self.scan,
        );
        self.perturb.drop_beams(&mut self.scan);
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

    /// The pose the robot believes it has (x, y, theta): [`World::robot_pose`] plus the
    /// odometry drift and localisation jumps (`odometry.*`); the true pose when they are off.
    /// The task follows its waypoints and the policy sees its waypoint in this frame.
    pub fn estimated_pose(&self) -> [f32; 3] {
        let p = self.robot_pose();
        if !self.perturb.cfg.drifts() {
            return p;
        }
        let o = self.perturb.offset();
        [p[0] + o[0], p[1] + o[1], wrap_angle(p[2] + o[2])]
    }

    /// Distance the robot travelled since the reset while its pose can drift [m] (0 when
    /// `odometry.*` are off).
    pub fn distance_travelled(&self) -> f32 {
        self.perturb.travelled()
    }

    /// Changes the perturbations (docs/robustness.md) from the next reset on: the per-episode
    /// draws of domain randomisation. Checked as [`WorldConfig::validate`] does.
    pub fn set_perturbations(&mut self, cfg: PerturbConfig) -> Result<()> {
        cfg.validate()?;
        self.cfg.perturb = cfg;
        self.perturb.cfg = cfg;
        Ok(())
    }

    /// [`World::set_perturbations`] by dotted name (only [`PerturbConfig::KEYS`]): the
    /// perturbations become their defaults (off) with `overrides` applied.
    pub fn set_perturbation_settings(&mut self, overrides: &[(String, f64)]) -> Result<()> {
        let mut cfg = WorldConfig {
            perturb: PerturbConfig::default(),
            ..self.cfg
        };
        for (k, v) in overrides {
            if !PerturbConfig::KEYS.contains(&k.as_str()) {
                return Err(config_error(
                    k,
                    format!(
                        "not a perturbation; expected one of: {}",
                        PerturbConfig::KEYS.join(", ")
                    ),
                ));
            }
            cfg.set(k, *v)?;
        }
        self.set_perturbations(cfg.perturb)
    }

    /// Commands given but not yet applied (`actuation.delay_steps` of them, oldest first: the
    /// one that applies at the next step first), appended to `out` after clearing it.
    pub fn commands_in_flight(&self, out: &mut Vec<[f32; 2]>) {
        out.clear();
        out.extend(self.perturb.in_flight());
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
        for ped in &self.peds {
            let q = self.physics.position(ped.body);
            let dd = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt() - ped.radius;
            d = d.min(dd);
        }
        (d - self.cfg.robot.radius).max(0.0)
    }

    /// Distance from the robot's footprint to the nearest person only [m] (inf without people).
    pub fn min_person_distance(&self) -> f32 {
        let p = self.physics.position(self.physics.robot);
        self.peds
            .iter()
            .map(|ped| {
                let q = self.physics.position(ped.body);
                (((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt()
                    - ped.radius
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

    /// Teleports pedestrian `i` and sets its velocity and desired speed (tests, hand-made
    /// scenes); a `goal` makes a scripted person an unscripted one walking there.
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
            ped.script = None;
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
