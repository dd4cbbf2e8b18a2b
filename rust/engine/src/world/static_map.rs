//! What is derived once per map and shared by every world on it: colliders, planning costs,
//! the crowd's cost-to-go fields and the cache of episode routes.

use std::collections::HashMap;
use std::sync::Mutex;

use rapier2d::prelude::*;
use rayon::prelude::*;

use super::WorldConfig;
use crate::astar::{AStar, CostGrid, PlannerConfig};
use crate::error::{EngineError, Result};
use crate::grid::{Grid, Rect};
use crate::raycast::RectIndex;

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

/// Route files start with this, then [`ROUTE_FILE_VERSION`].
const ROUTE_FILE_MAGIC: &[u8; 8] = b"NCROUTES";
/// The layout of route files and the planner that filled them: bump it with any change to A*
/// or the cost model, so that older files are refused instead of served. Version 3 ends the
/// file with an FNV-1a checksum of everything before it.
const ROUTE_FILE_VERSION: u32 = 3;
/// Magic, version, costs digest, route count.
const ROUTE_FILE_HEADER: usize = 8 + 4 + 8 + 4;
/// The checksum that ends a route file.
const ROUTE_FILE_TRAILER: usize = 8;

/// 64-bit FNV-1a: a few lines, no dependency, and any change of a single byte (a bit flip, a
/// moved point) always changes the digest, since each step is a bijection of the state.
#[derive(Debug, Clone, Copy)]
struct Fnv1a(u64);

impl Fnv1a {
    const fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn eat(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn digest(bytes: &[u8]) -> u64 {
        let mut h = Self::new();
        h.eat(bytes);
        h.0
    }
}

impl StaticMap {
    /// FNV-1a digest of the robot's planning costs (size, resolution, origin, penalties): a
    /// route file is valid only for the costs it was planned on.
    fn costs_digest(&self) -> u64 {
        let c = &self.robot_costs;
        let mut h = Fnv1a::new();
        h.eat(&(c.width as u64).to_le_bytes());
        h.eat(&(c.height as u64).to_le_bytes());
        for v in [c.resolution, c.origin[0], c.origin[1]]
            .iter()
            .chain(&c.penalty)
        {
            h.eat(&v.to_bits().to_le_bytes());
        }
        h.0
    }

    /// Why a route is not one of this map's episode routes as A* plans them, if it is not:
    /// what a checksum cannot tell (a file written by a faulty build, or damaged and summed
    /// again). Its ends must be two of the map's places at the map's snap radius, and its
    /// points finite, from the start to the goal, outside obstacles, a cell or so apart.
    fn route_problem(&self, key: &[u32; 5], path: &crate::astar::Path) -> Option<String> {
        let [sx, sy, gx, gy, snap] = key.map(f32::from_bits);
        if key[4] != self.snap_radius.to_bits() {
            return Some(format!(
                "snap radius {snap} m, this map plans with {} m",
                self.snap_radius
            ));
        }
        let is_place = |x: u32, y: u32| {
            self.places
                .iter()
                .any(|p| p[0].to_bits() == x && p[1].to_bits() == y)
        };
        if !is_place(key[0], key[1]) || !is_place(key[2], key[3]) {
            return Some(format!(
                "({sx}, {sy}) -> ({gx}, {gy}) is not a route between the map's places"
            ));
        }
        if !(path.cost.is_finite() && path.cost >= 0.0) {
            return Some(format!("cost {} is not a finite number >= 0", path.cost));
        }
        let pts = &path.points;
        if pts.len() < 2 {
            return Some(format!("{} points, a path has at least 2", pts.len()));
        }
        if let Some(k) = pts
            .iter()
            .position(|q| !(q[0].is_finite() && q[1].is_finite()))
        {
            return Some(format!("point {k} is {:?}, not finite", pts[k]));
        }
        let bits = |q: &[f32; 2]| q.map(f32::to_bits);
        if bits(&pts[0]) != [key[0], key[1]] || bits(&pts[pts.len() - 1]) != [key[2], key[3]] {
            return Some(format!(
                "the path runs from {:?} to {:?}, not from ({sx}, {sy}) to ({gx}, {gy})",
                pts[0],
                pts[pts.len() - 1]
            ));
        }
        if let Some(k) = pts.iter().position(|q| self.grid.is_blocked(q[0], q[1])) {
            return Some(format!("point {k} {:?} is in an obstacle", pts[k]));
        }
        // An end to the cell next to its own, then cell to cell (diagonals included).
        let max_step = 2.5 * self.robot_costs.resolution;
        let step = |w: &[[f32; 2]]| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        if let Some(k) = pts.windows(2).position(|w| step(w) > max_step) {
            return Some(format!(
                "point {} is {} m from the one before (a path moves a cell at a time)",
                k + 1,
                step(&pts[k..k + 2])
            ));
        }
        None
    }

    /// Writes the remembered episode routes between the map's places to `path` (through a
    /// temporary file and a rename, so a reader never sees half a file), checksummed; returns
    /// how many were written. Routes from elsewhere (a replan, a chosen start pose) stay out:
    /// [`StaticMap::load_routes`] would refuse them.
    pub fn save_routes(&self, path: &std::path::Path) -> std::io::Result<usize> {
        let cache = self.route_cache.lock().unwrap_or_else(|e| e.into_inner());
        let mut entries: Vec<_> = cache
            .iter()
            .filter(|(k, p)| self.route_problem(k, p).is_none())
            .collect();
        entries.sort_by_key(|(k, _)| **k); // the same routes make the same bytes
        let out = self.encode_routes(&entries);
        let count = entries.len();
        drop(entries);
        drop(cache);
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("routes");
        let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
        std::fs::write(&tmp, &out)
            .and_then(|()| std::fs::rename(&tmp, path))
            .inspect_err(|_| {
                let _ = std::fs::remove_file(&tmp);
            })?;
        Ok(count)
    }

    /// The bytes of a route file: header, routes, then the checksum of all that.
    fn encode_routes(&self, entries: &[(&[u32; 5], &crate::astar::Path)]) -> Vec<u8> {
        let mut out = Vec::with_capacity(64 + entries.len() * 512);
        out.extend_from_slice(ROUTE_FILE_MAGIC);
        out.extend_from_slice(&ROUTE_FILE_VERSION.to_le_bytes());
        out.extend_from_slice(&self.costs_digest().to_le_bytes());
        out.extend_from_slice(&(entries.len() as u32).to_le_bytes());
        for (key, p) in entries {
            for k in key.iter() {
                out.extend_from_slice(&k.to_le_bytes());
            }
            out.extend_from_slice(&p.cost.to_bits().to_le_bytes());
            out.extend_from_slice(&(p.expansions as u64).to_le_bytes());
            out.extend_from_slice(&(p.points.len() as u32).to_le_bytes());
            for q in &p.points {
                out.extend_from_slice(&q[0].to_bits().to_le_bytes());
                out.extend_from_slice(&q[1].to_bits().to_le_bytes());
            }
        }
        let checksum = Fnv1a::digest(&out);
        out.extend_from_slice(&checksum.to_le_bytes());
        out
    }

    /// Adds the routes of a file written by [`StaticMap::save_routes`] for the same planning
    /// costs to the route cache; returns how many it holds. A file of another version or
    /// other costs, a damaged one (its checksum), or one holding a route that is not one of
    /// this map's as A* plans them ([`StaticMap::route_problem`]) is an `InvalidData` error
    /// naming the problem, and changes nothing: the caller plans again.
    pub fn load_routes(&self, path: &std::path::Path) -> std::io::Result<usize> {
        let file = std::fs::read(path)?;
        let bad = |what: &str| {
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("route file {}: {what}", path.display()),
            )
        };
        let mut r = Reader {
            bytes: &file,
            at: 0,
        };
        if r.take(8) != Some(ROUTE_FILE_MAGIC.as_slice()) {
            return Err(bad("not a nav_core route file"));
        }
        let version = r.u32().ok_or_else(|| bad("truncated header"))?;
        if version != ROUTE_FILE_VERSION {
            return Err(bad(&format!(
                "version {version}, this build reads {ROUTE_FILE_VERSION}"
            )));
        }
        if file.len() < ROUTE_FILE_HEADER + ROUTE_FILE_TRAILER {
            return Err(bad("truncated header"));
        }
        let (bytes, trailer) = file.split_at(file.len() - ROUTE_FILE_TRAILER);
        let stored = u64::from_le_bytes(trailer.try_into().expect("8 bytes"));
        if Fnv1a::digest(bytes) != stored {
            return Err(bad(
                "checksum mismatch (the file is damaged: truncated, cut or altered)",
            ));
        }
        let mut r = Reader { bytes, at: r.at };
        if r.u64().ok_or_else(|| bad("truncated header"))? != self.costs_digest() {
            return Err(bad(
                "planned on other costs (another map or planner setting)",
            ));
        }
        let n = r.u32().ok_or_else(|| bad("truncated header"))? as usize;
        let mut routes = Vec::with_capacity(n.min(ROUTE_CACHE_CAPACITY));
        for i in 0..n {
            let truncated = || bad(&format!("truncated at route {i} of {n}"));
            let mut key = [0u32; 5];
            for k in &mut key {
                *k = r.u32().ok_or_else(truncated)?;
            }
            let cost = f32::from_bits(r.u32().ok_or_else(truncated)?);
            let expansions = r.u64().ok_or_else(truncated)? as usize;
            let len = r.u32().ok_or_else(truncated)? as usize;
            if len > r.remaining() / 8 {
                return Err(truncated());
            }
            let points = (0..len)
                .map(|_| {
                    let x = f32::from_bits(r.u32().expect("length checked"));
                    [x, f32::from_bits(r.u32().expect("length checked"))]
                })
                .collect();
            let path = crate::astar::Path {
                points,
                cost,
                expansions,
            };
            if let Some(why) = self.route_problem(&key, &path) {
                return Err(bad(&format!("route {i} of {n}: {why}")));
            }
            routes.push((key, path));
        }
        if r.remaining() != 0 {
            return Err(bad("trailing bytes after the last route"));
        }
        let mut keys: Vec<_> = routes.iter().map(|(k, _)| *k).collect();
        keys.sort_unstable();
        if keys.windows(2).any(|w| w[0] == w[1]) {
            return Err(bad("a route is listed twice"));
        }
        let mut cache = self.route_cache.lock().unwrap_or_else(|e| e.into_inner());
        for (key, path) in routes {
            if cache.len() >= ROUTE_CACHE_CAPACITY {
                break;
            }
            cache.insert(key, path);
        }
        Ok(cache.len())
    }
}

/// Little-endian fields off a byte slice; `None` past the end.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let s = self.bytes.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn remaining(&self) -> usize {
        self.bytes.len() - self.at
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 6 x 4 m room with a wall across the middle and a 1 m gap, and four places.
    fn room() -> StaticMap {
        let (w, h) = (120, 80);
        let mut obs = vec![false; w * h];
        for r in 0..h {
            for c in 0..w {
                let border = r == 0 || c == 0 || r == h - 1 || c == w - 1;
                obs[r * w + c] = border || (c == 60 && !(30..50).contains(&r));
            }
        }
        let grid = Grid::new(w, h, 0.05, [0.0, 0.0], obs).unwrap();
        let places = vec![[1.0, 1.0], [5.0, 3.0], [1.0, 3.0], [5.0, 1.0]];
        StaticMap::new(grid, places, &WorldConfig::default()).unwrap()
    }

    fn routes(map: &StaticMap) -> Vec<([f32; 2], [f32; 2])> {
        let p = &map.places;
        vec![(p[0], p[1]), (p[1], p[0]), (p[2], p[3])]
    }

    fn cached(map: &StaticMap) -> usize {
        map.route_cache.lock().unwrap().len()
    }

    type Entry = ([u32; 5], crate::astar::Path);

    /// The routes of a route file's bytes (what `encode_routes` wrote), to alter in tests.
    fn decode(bytes: &[u8]) -> Vec<Entry> {
        let mut r = Reader {
            bytes: &bytes[..bytes.len() - ROUTE_FILE_TRAILER],
            at: ROUTE_FILE_HEADER - 4,
        };
        let n = r.u32().unwrap();
        let f = |r: &mut Reader| f32::from_bits(r.u32().unwrap());
        (0..n)
            .map(|_| {
                let key = [(); 5].map(|()| r.u32().unwrap());
                let cost = f(&mut r);
                let expansions = r.u64().unwrap() as usize;
                let len = r.u32().unwrap();
                let points = (0..len).map(|_| [f(&mut r), f(&mut r)]).collect();
                let path = crate::astar::Path {
                    points,
                    cost,
                    expansions,
                };
                (key, path)
            })
            .collect()
    }

    /// A route file of `entries` for `map`, checksum included (damage a checksum misses).
    fn encode(map: &StaticMap, entries: &[Entry]) -> Vec<u8> {
        let refs: Vec<_> = entries.iter().map(|(k, p)| (k, p)).collect();
        map.encode_routes(&refs)
    }

    /// A saved file of the three test routes, its folder, and the map that wrote it.
    fn saved(tag: &str) -> (std::path::PathBuf, std::path::PathBuf, StaticMap) {
        let dir = std::env::temp_dir().join(format!("nav_core_{tag}_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("routes.bin");
        let a = room();
        a.plan_routes(&routes(&a));
        assert_eq!(a.save_routes(&file).unwrap(), 3);
        (dir, file, a)
    }

    #[test]
    fn fnv1a_gives_the_reference_digests() {
        // The published FNV-1a 64 test vectors.
        assert_eq!(Fnv1a::digest(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(Fnv1a::digest(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(Fnv1a::digest(b"foobar"), 0x8594_4171_f739_67e8);
        let mut h = Fnv1a::new(); // fed in pieces, the same digest
        h.eat(b"foo");
        h.eat(b"bar");
        assert_eq!(h.0, Fnv1a::digest(b"foobar"));
    }

    #[test]
    fn every_flipped_bit_of_a_route_file_is_refused() {
        let (dir, file, a) = saved("routes_flip");
        let good = std::fs::read(&file).unwrap();
        assert_eq!(
            u64::from_le_bytes(good[good.len() - 8..].try_into().unwrap()),
            Fnv1a::digest(&good[..good.len() - 8])
        );
        let b = room();
        let bad = dir.join("bad.bin");
        for i in 0..good.len() {
            for bit in [i % 8, (i + 3) % 8] {
                let mut bytes = good.clone();
                bytes[i] ^= 1 << bit;
                std::fs::write(&bad, &bytes).unwrap();
                let err = b.load_routes(&bad).unwrap_err();
                assert_eq!(err.kind(), std::io::ErrorKind::InvalidData, "byte {i}");
                if i >= 12 {
                    assert!(err.to_string().contains("checksum"), "byte {i}: {err}");
                }
                assert_eq!(cached(&b), 0, "byte {i}");
            }
        }
        assert_eq!(b.load_routes(&file).unwrap(), 3);
        drop(a);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn altered_routes_with_a_valid_checksum_are_refused() {
        let (dir, file, a) = saved("routes_content");
        let good = decode(&std::fs::read(&file).unwrap());
        assert_eq!(encode(&a, &good), std::fs::read(&file).unwrap());
        type Damage = fn(&mut Vec<Entry>);
        let cases: [(&str, Damage, &str); 9] = [
            (
                "every point moved 3 m",
                |e| e[0].1.points.iter_mut().for_each(|q| q[1] += 3.0),
                "runs from",
            ),
            (
                "inner points moved 3 m",
                |e| {
                    let n = e[0].1.points.len();
                    e[0].1.points[1..n - 1].iter_mut().for_each(|q| q[0] += 3.0);
                },
                "route 0 of 3",
            ),
            (
                "keys swapped",
                |e| {
                    let k = e[0].0;
                    e[0].0 = e[1].0;
                    e[1].0 = k;
                },
                "runs from",
            ),
            (
                "a NaN point",
                |e| e[1].1.points[3][0] = f32::NAN,
                "not finite",
            ),
            ("an infinite cost", |e| e[2].1.cost = f32::INFINITY, "cost"),
            (
                "a route not between places",
                |e| {
                    e[0].0[0] = 2.0f32.to_bits();
                    e[0].1.points[0][0] = 2.0;
                },
                "the map's places",
            ),
            (
                "another snap radius",
                |e| e[0].0[4] = 9.0f32.to_bits(),
                "snap radius",
            ),
            (
                "points left out",
                |e| drop(e[0].1.points.drain(3..6)),
                "from the one before",
            ),
            (
                "a route twice",
                |e| {
                    let twin = e[0].clone();
                    e.insert(1, twin);
                },
                "twice",
            ),
        ];
        let b = room();
        let bad = dir.join("bad.bin");
        for (what, damage, says) in cases {
            let mut entries = good.clone();
            damage(&mut entries);
            std::fs::write(&bad, encode(&a, &entries)).unwrap();
            let err = b.load_routes(&bad).unwrap_err();
            assert_eq!(err.kind(), std::io::ErrorKind::InvalidData, "{what}");
            assert!(err.to_string().contains(says), "{what}: {err}");
            assert_eq!(cached(&b), 0, "{what}");
        }
        assert_eq!(b.load_routes(&file).unwrap(), 3);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn routes_not_between_places_are_not_saved() {
        let (dir, file, a) = saved("routes_other");
        let mut planner = AStar::new();
        a.plan_route(&mut planner, [2.0, 2.0], a.places[1], a.snap_radius)
            .unwrap();
        assert_eq!(cached(&a), 4);
        assert_eq!(a.save_routes(&file).unwrap(), 3);
        assert_eq!(room().load_routes(&file).unwrap(), 3);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn saved_routes_load_back_identical() {
        let dir = std::env::temp_dir().join(format!("nav_core_routes_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("routes.bin");
        let a = room();
        let planned: Vec<_> = a
            .plan_routes(&routes(&a))
            .into_iter()
            .map(Result::unwrap)
            .collect();
        assert_eq!(a.save_routes(&file).unwrap(), 3);

        let b = room();
        assert_eq!(b.load_routes(&file).unwrap(), 3);
        let mut never = AStar::new(); // a cache hit does not touch the planner
        for ((s, g), want) in routes(&b).into_iter().zip(&planned) {
            let got = b.plan_route(&mut never, s, g, b.snap_radius).unwrap();
            assert_eq!(&got, want);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn damaged_or_foreign_route_files_are_refused_and_change_nothing() {
        let dir = std::env::temp_dir().join(format!("nav_core_routes_bad_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("routes.bin");
        let a = room();
        a.plan_routes(&routes(&a));
        a.save_routes(&file).unwrap();
        let bytes = std::fs::read(&file).unwrap();

        let b = room();
        let bad = dir.join("bad.bin");
        for cut in [0, 7, 12, 20, 24, 40, bytes.len() / 2, bytes.len() - 1] {
            std::fs::write(&bad, &bytes[..cut]).unwrap();
            let err = b.load_routes(&bad).unwrap_err();
            assert_eq!(err.kind(), std::io::ErrorKind::InvalidData, "cut at {cut}");
            assert_eq!(cached(&b), 0, "cut at {cut}");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        std::fs::write(&bad, &longer).unwrap();
        assert!(b.load_routes(&bad).is_err());

        // the same file for a planner with another inflation: other costs
        let cfg = WorldConfig {
            planner: PlannerConfig {
                cost_radius: 0.9,
                ..PlannerConfig::default()
            },
            ..WorldConfig::default()
        };
        let other = StaticMap::new(room().grid.clone(), room().places.clone(), &cfg).unwrap();
        let err = other.load_routes(&file).unwrap_err();
        assert!(err.to_string().contains("other costs"), "{err}");
        assert_eq!(cached(&other), 0);
        assert_eq!(
            b.load_routes(&dir.join("missing.bin")).unwrap_err().kind(),
            std::io::ErrorKind::NotFound
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
