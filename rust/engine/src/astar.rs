//! Global planning: A* on the inflated static map (8-connected, octile costs, no corner
//! cutting, cost-aware near walls), and the waypoint taken 2 m ahead along the path.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

use crate::error::{check_range, EngineError, Result};
use crate::grid::Grid;

/// How the planner turns the obstacle grid into traversal costs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerConfig {
    /// Cells whose centre is closer than this to an obstacle are impassable [m] (robot radius + margin).
    pub lethal_radius: f32,
    /// Beyond `lethal_radius`, cells closer than this to an obstacle cost extra [m].
    pub cost_radius: f32,
    /// Extra cost per metre at the lethal radius, decaying exponentially [dimensionless].
    pub cost_weight: f32,
    /// Exponential decay rate of the extra cost [1/m].
    pub cost_decay: f32,
    /// A start or goal inside the lethal zone is moved to the nearest passable cell within this [m].
    pub snap_radius: f32,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            lethal_radius: 0.3,
            cost_radius: 1.0,
            cost_weight: 2.0,
            cost_decay: 4.0,
            snap_radius: 0.6,
        }
    }
}

impl PlannerConfig {
    /// Traversal penalty of a cell whose centre is `d` [m] from the nearest obstacle:
    /// impassable inside the lethal radius, exponential decay out to the cost radius.
    pub fn penalty(&self, d: f32) -> f32 {
        if d < self.lethal_radius {
            f32::INFINITY
        } else if d < self.cost_radius {
            self.cost_weight * (-self.cost_decay * (d - self.lethal_radius)).exp()
        } else {
            0.0
        }
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        check_range("planner.lethal_radius", self.lethal_radius, 0.0, 5.0)?;
        check_range("planner.cost_radius", self.cost_radius, 0.0, 10.0)?;
        check_range("planner.cost_weight", self.cost_weight, 0.0, 1e4)?;
        check_range("planner.cost_decay", self.cost_decay, 0.0, 1e3)?;
        check_range("planner.snap_radius", self.snap_radius, 0.0, 10.0)
    }
}

/// Per-cell traversal cost: moving into a cell costs `length * (1 + penalty)`; `INFINITY` = impassable.
#[derive(Debug, Clone)]
pub struct CostGrid {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Cell size [m].
    pub resolution: f32,
    /// Lower-left corner of cell (0, 0) [m].
    pub origin: [f32; 2],
    /// Penalty per cell (row-major), `f32::INFINITY` where impassable.
    pub penalty: Vec<f32>,
    /// Cells that are obstacles themselves, not only inside their inflation (row-major): a
    /// plan end is never snapped across them. Empty when unknown ([`CostGrid::from_penalties`]).
    pub obstacle: Vec<bool>,
}

impl CostGrid {
    /// Inflates the obstacles of `grid` as described by `cfg`.
    pub fn from_grid(grid: &Grid, cfg: &PlannerConfig) -> Result<Self> {
        cfg.validate()?;
        let mut penalty = vec![0.0; grid.width * grid.height];
        for row in 0..grid.height {
            for col in 0..grid.width {
                let i = row * grid.width + col;
                if grid.obstacle[i] {
                    penalty[i] = f32::INFINITY;
                    continue;
                }
                let d = grid.obstacle_distance(grid.cell_center(row, col));
                penalty[i] = cfg.penalty(d);
            }
        }
        Ok(Self {
            width: grid.width,
            height: grid.height,
            resolution: grid.resolution,
            origin: grid.origin,
            penalty,
            obstacle: grid.obstacle.clone(),
        })
    }

    /// Builds a cost grid directly from penalties (tests, custom maps).
    pub fn from_penalties(
        width: usize,
        height: usize,
        resolution: f32,
        origin: [f32; 2],
        penalty: Vec<f32>,
    ) -> Result<Self> {
        if penalty.len() != width * height || width == 0 || height == 0 {
            return Err(EngineError::Map(format!(
                "cost grid has {} cells; expected {width} x {height} > 0",
                penalty.len()
            )));
        }
        Ok(Self {
            width,
            height,
            resolution,
            origin,
            penalty,
            obstacle: Vec::new(),
        })
    }

    fn cell_of(&self, p: [f32; 2]) -> Option<usize> {
        let c = ((p[0] - self.origin[0]) / self.resolution).floor();
        let r = ((p[1] - self.origin[1]) / self.resolution).floor();
        if !(c >= 0.0 && r >= 0.0 && c < self.width as f32 && r < self.height as f32) {
            return None;
        }
        Some(r as usize * self.width + c as usize)
    }

    fn center(&self, idx: usize) -> [f32; 2] {
        [
            self.origin[0] + ((idx % self.width) as f32 + 0.5) * self.resolution,
            self.origin[1] + ((idx / self.width) as f32 + 0.5) * self.resolution,
        ]
    }

    #[inline]
    fn passable(&self, idx: usize) -> bool {
        self.penalty[idx].is_finite()
    }

    /// Cost [m-equivalent] of moving into cell `to` over `len` cells.
    #[inline]
    fn move_cost(&self, to: usize, len: f32) -> f32 {
        len * self.resolution * (1.0 + self.penalty[to])
    }

    #[inline]
    fn is_obstacle(&self, idx: usize) -> bool {
        self.obstacle.get(idx).copied().unwrap_or(false)
    }

    /// Nearest passable cell to `idx` within `radius`, reached through inflated cells but never
    /// through an obstacle (a wall between the end and a free cell is not crossed). Returns the
    /// 4-connected chain of cells from `idx` to that cell, both included, so a path can follow it.
    fn snap(&self, idx: usize, radius: f32) -> Option<Vec<usize>> {
        if self.passable(idx) {
            return Some(vec![idx]);
        }
        let max = (radius / self.resolution).ceil() as isize;
        let (r0, c0) = ((idx / self.width) as isize, (idx % self.width) as isize);
        // Breadth-first over (cell, index of its parent in `seen`).
        let mut seen: Vec<(usize, usize)> = vec![(idx, usize::MAX)];
        let mut queue = VecDeque::from([0usize]);
        let mut best: Option<(f32, usize)> = None;
        while let Some(k) = queue.pop_front() {
            let i = seen[k].0;
            let (r, c) = ((i / self.width) as isize, (i % self.width) as isize);
            for (dr, dc) in [(0isize, 1isize), (0, -1), (1, 0), (-1, 0)] {
                let (rr, cc) = (r + dr, c + dc);
                if rr < 0 || cc < 0 || rr >= self.height as isize || cc >= self.width as isize {
                    continue;
                }
                if (rr - r0).abs() > max || (cc - c0).abs() > max {
                    continue;
                }
                let j = rr as usize * self.width + cc as usize;
                if seen.iter().any(|&(cell, _)| cell == j) {
                    continue;
                }
                seen.push((j, k));
                let d = (((rr - r0).pow(2) + (cc - c0).pow(2)) as f32).sqrt();
                if self.passable(j) {
                    if best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, seen.len() - 1));
                    }
                } else if !self.is_obstacle(j) {
                    queue.push_back(seen.len() - 1);
                }
            }
        }
        let (d, mut k) = best?;
        if d * self.resolution > radius {
            return None;
        }
        let mut chain = Vec::new();
        while k != usize::MAX {
            chain.push(seen[k].0);
            k = seen[k].1;
        }
        chain.reverse();
        Some(chain)
    }
}

/// A planned path and its cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// World points [m], from the start to the goal (cell centres in between).
    pub points: Vec<[f32; 2]>,
    /// Sum of move costs between the cell centres [m-equivalent].
    pub cost: f32,
    /// Cells expanded by the search.
    pub expansions: usize,
}

/// A* planner with reusable scratch buffers (allocation-free after the first call per map size).
#[derive(Debug, Default, Clone)]
pub struct AStar {
    g: Vec<f32>,
    parent: Vec<u32>,
    stamp: Vec<u32>,
    generation: u32,
    heap: BinaryHeap<Reverse<(u32, u32)>>,
}

impl AStar {
    /// Creates an empty planner.
    pub fn new() -> Self {
        Self::default()
    }

    /// Plans from `start` to `goal` (world [m]) on `grid`. Start and goal inside the lethal zone
    /// are snapped to the nearest passable cell within `snap_radius`.
    pub fn plan(
        &mut self,
        grid: &CostGrid,
        start: [f32; 2],
        goal: [f32; 2],
        snap_radius: f32,
    ) -> Result<Path> {
        let s0 = grid
            .cell_of(start)
            .ok_or_else(|| EngineError::Planning(format!("start {start:?} is outside the map")))?;
        let g0 = grid
            .cell_of(goal)
            .ok_or_else(|| EngineError::Planning(format!("goal {goal:?} is outside the map")))?;
        let to_start = grid.snap(s0, snap_radius).ok_or_else(|| {
            EngineError::Planning(format!(
                "start {start:?} is inside an obstacle or its inflation, with no free cell within {snap_radius} m"
            ))
        })?;
        let to_goal = grid.snap(g0, snap_radius).ok_or_else(|| {
            EngineError::Planning(format!(
                "goal {goal:?} is inside an obstacle or its inflation, with no free cell within {snap_radius} m"
            ))
        })?;
        let (s, g) = (to_start[to_start.len() - 1], to_goal[to_goal.len() - 1]);
        let (cells, cost, expansions) = self.search(grid, s, g, true).ok_or_else(|| {
            EngineError::Planning(format!("no collision-free path from {start:?} to {goal:?}"))
        })?;
        // A snapped end reaches the search through the inflated cells it was snapped across.
        // A chain holds at least its end cell: chain[1..inner] are the cells between its two ends.
        let inner = |chain: &[usize]| chain.len().max(2) - 1;
        let into_start = &to_start[1..inner(&to_start)];
        let out_of_goal = to_goal[1..inner(&to_goal)].iter().rev();
        let mut points = Vec::with_capacity(cells.len() + into_start.len() + to_goal.len() + 2);
        points.push(start);
        points.extend(into_start.iter().map(|&i| grid.center(i)));
        points.extend(cells.iter().map(|&i| grid.center(i)));
        points.extend(out_of_goal.map(|&i| grid.center(i)));
        points.push(goal);
        Ok(Path {
            points,
            cost,
            expansions,
        })
    }

    /// Core search between two passable cells; returns the cell sequence, cost, expansions.
    /// With `use_heuristic = false` this is Dijkstra (the exact reference used in tests).
    pub fn search(
        &mut self,
        grid: &CostGrid,
        start: usize,
        goal: usize,
        use_heuristic: bool,
    ) -> Option<(Vec<usize>, f32, usize)> {
        let n = grid.width * grid.height;
        if self.g.len() != n {
            self.g = vec![f32::INFINITY; n];
            self.parent = vec![u32::MAX; n];
            self.stamp = vec![0; n];
            self.generation = 0;
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 || self.generation >= (1 << 31) {
            self.stamp.fill(0);
            self.generation = 1;
        }
        let gen = self.generation;
        let width = grid.width;
        let (gr, gc) = ((goal / width) as f32, (goal % width) as f32);
        let res = grid.resolution;
        // Octile distance in metres from (row, col): admissible, since every move costs at
        // least its length.
        let h = |r: usize, c: usize| -> f32 {
            if !use_heuristic {
                return 0.0;
            }
            let dr = (r as f32 - gr).abs();
            let dc = (c as f32 - gc).abs();
            let (lo, hi) = if dr < dc { (dr, dc) } else { (dc, dr) };
            (hi + (std::f32::consts::SQRT_2 - 1.0) * lo) * res
        };
        // Closed cells are marked with the generation's high bit in `stamp`.
        const CLOSED: u32 = 1 << 31;
        let open_gen = gen & !CLOSED;
        let closed_gen = open_gen | CLOSED;
        self.heap.clear();
        self.stamp[start] = open_gen;
        self.g[start] = 0.0;
        self.parent[start] = u32::MAX;
        self.heap.push(Reverse((
            h(start / width, start % width).to_bits(),
            start as u32,
        )));
        let mut expansions = 0;
        let (h_rows, w_cols) = (grid.height, width);
        let diag_len = std::f32::consts::SQRT_2;
        while let Some(Reverse((_, i))) = self.heap.pop() {
            let i = i as usize;
            if self.stamp[i] == closed_gen {
                continue; // stale entry of an already expanded cell
            }
            self.stamp[i] = closed_gen;
            let gi = self.g[i];
            expansions += 1;
            if i == goal {
                let mut cells = vec![goal];
                let mut cur = goal;
                while self.parent[cur] != u32::MAX {
                    cur = self.parent[cur] as usize;
                    cells.push(cur);
                }
                cells.reverse();
                return Some((cells, gi, expansions));
            }
            let (r, c) = (i / width, i % width);
            // Passability of the 4 orthogonal neighbours, reused by the diagonal corner checks.
            let up = r + 1 < h_rows && grid.passable(i + width);
            let down = r > 0 && grid.passable(i - width);
            let right = c + 1 < w_cols && grid.passable(i + 1);
            let left = c > 0 && grid.passable(i - 1);
            let mut relax = |j: usize, rr: usize, cc: usize, len: f32| {
                let st = self.stamp[j];
                if st == closed_gen {
                    return;
                }
                let cand = gi + grid.move_cost(j, len);
                if st != open_gen || cand < self.g[j] {
                    self.stamp[j] = open_gen;
                    self.g[j] = cand;
                    self.parent[j] = i as u32;
                    self.heap
                        .push(Reverse(((cand + h(rr, cc)).to_bits(), j as u32)));
                }
            };
            if up {
                relax(i + width, r + 1, c, 1.0);
            }
            if down {
                relax(i - width, r - 1, c, 1.0);
            }
            if right {
                relax(i + 1, r, c + 1, 1.0);
            }
            if left {
                relax(i - 1, r, c - 1, 1.0);
            }
            if up && right && grid.passable(i + width + 1) {
                relax(i + width + 1, r + 1, c + 1, diag_len);
            }
            if up && left && grid.passable(i + width - 1) {
                relax(i + width - 1, r + 1, c - 1, diag_len);
            }
            if down && right && grid.passable(i - width + 1) {
                relax(i - width + 1, r - 1, c + 1, diag_len);
            }
            if down && left && grid.passable(i - width - 1) {
                relax(i - width - 1, r - 1, c - 1, diag_len);
            }
        }
        None
    }
}

/// Cost-to-go from every cell to `source` (Dijkstra on the same moves and costs as A*;
/// `INFINITY` where unreachable). Descending it from any cell follows a shortest path, so
/// agents that go to fixed places can share one field per place instead of running A*.
pub fn cost_to_go(grid: &CostGrid, source: [f32; 2]) -> Option<Vec<f32>> {
    let s = *grid.snap(grid.cell_of(source)?, 1.0)?.last()?;
    let (w, h) = (grid.width, grid.height);
    let mut dist = vec![f32::INFINITY; w * h];
    let mut heap = BinaryHeap::new();
    dist[s] = 0.0;
    heap.push(Reverse((0f32.to_bits(), s as u32)));
    while let Some(Reverse((dbits, i))) = heap.pop() {
        let i = i as usize;
        let d = f32::from_bits(dbits);
        if d > dist[i] {
            continue;
        }
        for (j, len) in moves(grid, i) {
            // Moving i -> j costs what entering j costs; the field is walked backwards
            // (from j toward the source), so use the cost of entering i from j.
            let nd = d + grid.move_cost(i, len);
            if nd < dist[j] {
                dist[j] = nd;
                heap.push(Reverse((nd.to_bits(), j as u32)));
            }
        }
    }
    Some(dist)
}

/// The legal moves out of cell `i`: 8-connected, no corner cutting, (cell, length in cells).
fn moves(grid: &CostGrid, i: usize) -> impl Iterator<Item = (usize, f32)> + '_ {
    let (w, h) = (grid.width as isize, grid.height as isize);
    let (r, c) = ((i / grid.width) as isize, (i % grid.width) as isize);
    let ok = move |rr: isize, cc: isize| {
        rr >= 0 && cc >= 0 && rr < h && cc < w && grid.passable((rr * w + cc) as usize)
    };
    const STEPS: [(isize, isize); 8] = [
        (0, 1),
        (0, -1),
        (1, 0),
        (-1, 0),
        (1, 1),
        (1, -1),
        (-1, 1),
        (-1, -1),
    ];
    STEPS.into_iter().filter_map(move |(dr, dc)| {
        let (rr, cc) = (r + dr, c + dc);
        let diagonal = dr != 0 && dc != 0;
        let legal = ok(rr, cc) && (!diagonal || (ok(r + dr, c) && ok(r, c + dc)));
        legal.then(|| {
            (
                (rr * w + cc) as usize,
                if diagonal {
                    std::f32::consts::SQRT_2
                } else {
                    1.0
                },
            )
        })
    })
}

/// Follows a cost-to-go field downhill from `start` to its source: cell centres [m], ending
/// at `goal`. `None` when `start` cannot reach the source.
pub fn descend(
    grid: &CostGrid,
    field: &[f32],
    start: [f32; 2],
    goal: [f32; 2],
) -> Option<Vec<[f32; 2]>> {
    let mut i = *grid.snap(grid.cell_of(start)?, 1.0)?.last()?;
    if !field[i].is_finite() {
        return None;
    }
    let mut points = vec![start];
    while field[i] > 0.0 {
        // The next cell on a shortest path minimises (cost of the move) + (cost to go).
        let next = moves(grid, i)
            .map(|(j, len)| (j, grid.move_cost(j, len) + field[j]))
            .min_by(|a, b| a.1.total_cmp(&b.1))?
            .0;
        if field[next] >= field[i] {
            break; // numerical plateau at the source
        }
        i = next;
        points.push(grid.center(i));
    }
    points.push(goal);
    Some(points)
}

/// Index and point of the first path point at least `lookahead` [m] ahead along the path of
/// the path point nearest to `position`, searching from `from_index` on (progress is
/// monotone). Returns the last point when the path ends sooner.
pub fn waypoint_ahead(
    path: &[[f32; 2]],
    position: [f32; 2],
    lookahead: f32,
    from_index: usize,
) -> (usize, [f32; 2]) {
    if path.is_empty() {
        return (0, position);
    }
    let from = from_index.min(path.len() - 1);
    let dist2 = |p: [f32; 2]| (p[0] - position[0]).powi(2) + (p[1] - position[1]).powi(2);
    let nearest = (from..path.len())
        .min_by(|&a, &b| dist2(path[a]).total_cmp(&dist2(path[b])))
        .unwrap_or(from);
    let mut along = 0.0;
    for k in nearest + 1..path.len() {
        along +=
            ((path[k][0] - path[k - 1][0]).powi(2) + (path[k][1] - path[k - 1][1]).powi(2)).sqrt();
        if along >= lookahead {
            return (k, path[k]);
        }
    }
    (path.len() - 1, path[path.len() - 1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn random_grid(w: usize, h: usize, seed: u64, density: u64) -> CostGrid {
        let mut state = seed
            .wrapping_mul(2862933555777941757)
            .wrapping_add(3037000493);
        let penalty = (0..w * h)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let r = (state >> 33) % 100;
                if r < density {
                    f32::INFINITY
                } else {
                    (r % 7) as f32 * 0.5
                }
            })
            .collect();
        CostGrid::from_penalties(w, h, 0.1, [0.0, 0.0], penalty).unwrap()
    }

    #[test]
    fn an_end_is_never_snapped_across_a_wall() {
        // 8 x 8 cells of 0.1 m, a full-height wall in column 2, lethal within 0.15 m: the
        // start's pocket (columns 0-1) is all inflation, and no free cell is reachable from it.
        let mut obs = vec![false; 64];
        for r in 0..8 {
            obs[r * 8 + 2] = true;
        }
        let grid = crate::grid::Grid::new(8, 8, 0.1, [0.0, 0.0], obs).unwrap();
        let cfg = PlannerConfig {
            lethal_radius: 0.15,
            ..PlannerConfig::default()
        };
        let costs = CostGrid::from_grid(&grid, &cfg).unwrap();
        let err = AStar::new().plan(&costs, [0.05, 0.45], [0.75, 0.45], 0.5);
        assert!(matches!(err, Err(EngineError::Planning(_))), "{err:?}");
    }

    #[test]
    fn a_snapped_end_follows_the_inflated_cells_to_the_free_cell() {
        // A wall along row 0; the start in the inflation next to it is joined to the first
        // free cell by 4-neighbour steps, never by a jump.
        let mut obs = vec![false; 100];
        obs[..10].fill(true);
        let grid = crate::grid::Grid::new(10, 10, 0.1, [0.0, 0.0], obs).unwrap();
        let cfg = PlannerConfig {
            lethal_radius: 0.25,
            ..PlannerConfig::default()
        };
        let costs = CostGrid::from_grid(&grid, &cfg).unwrap();
        let path = AStar::new()
            .plan(&costs, [0.55, 0.15], [0.55, 0.85], 0.5)
            .unwrap();
        for w in path.points.windows(2) {
            let step = (w[1][0] - w[0][0]).abs().max((w[1][1] - w[0][1]).abs());
            assert!(step <= 0.1 + 1e-5, "jump {w:?} in {:?}", path.points);
        }
        assert!(path.points.iter().all(|p| p[1] > 0.1), "{:?}", path.points);
    }

    proptest! {
        #[test]
        fn astar_cost_equals_dijkstra(seed in 0u64..10_000, density in 0u64..35) {
            let grid = random_grid(40, 30, seed, density);
            let mut astar = AStar::new();
            let free: Vec<usize> = (0..grid.penalty.len()).filter(|&i| grid.passable(i)).collect();
            prop_assume!(free.len() > 2);
            let s = free[(seed as usize) % free.len()];
            let g = free[(seed as usize * 7 + 13) % free.len()];
            let a = astar.search(&grid, s, g, true);
            let d = astar.search(&grid, s, g, false);
            match (a, d) {
                (Some((pa, ca, ea)), Some((_, cd, ed))) => {
                    prop_assert!((ca - cd).abs() <= 1e-4 * cd.max(1.0), "A* {} vs Dijkstra {}", ca, cd);
                    prop_assert!(ea <= ed);
                    // The path is made of legal moves whose costs add up to the reported cost.
                    let mut sum = 0.0;
                    for w in pa.windows(2) {
                        let (r0, c0) = ((w[0] / 40) as isize, (w[0] % 40) as isize);
                        let (r1, c1) = ((w[1] / 40) as isize, (w[1] % 40) as isize);
                        prop_assert!((r1 - r0).abs() <= 1 && (c1 - c0).abs() <= 1);
                        if r1 != r0 && c1 != c0 {
                            prop_assert!(grid.passable((r1 * 40 + c0) as usize));
                            prop_assert!(grid.passable((r0 * 40 + c1) as usize));
                        }
                        let len = if r1 != r0 && c1 != c0 { std::f32::consts::SQRT_2 } else { 1.0 };
                        sum += grid.move_cost(w[1], len);
                    }
                    prop_assert!((sum - ca).abs() < 1e-3);
                }
                (None, None) => {}
                (a, d) => prop_assert!(false, "A* and Dijkstra disagree on reachability: {:?} {:?}", a.is_some(), d.is_some()),
            }
        }
    }

    #[test]
    fn octile_cost_on_empty_grid() {
        let grid = CostGrid::from_penalties(20, 20, 1.0, [0.0, 0.0], vec![0.0; 400]).unwrap();
        let mut astar = AStar::new();
        let (_, cost, _) = astar.search(&grid, 0, 5 * 20 + 10, true).unwrap();
        // 5 diagonal + 5 straight moves.
        assert!((cost - (5.0 * std::f32::consts::SQRT_2 + 5.0)).abs() < 1e-4);
    }

    #[test]
    fn no_corner_cutting() {
        // Two blocked cells touching at a corner: the diagonal between them is illegal.
        let mut p = vec![0.0; 9];
        p[1] = f32::INFINITY; // (0, 1)
        p[3] = f32::INFINITY; // (1, 0)
        let grid = CostGrid::from_penalties(3, 3, 1.0, [0.0, 0.0], p).unwrap();
        assert!(AStar::new().search(&grid, 0, 4, true).is_none());
    }

    #[test]
    fn walled_off_goal_is_a_planning_error() {
        let mut p = vec![0.0; 100];
        for r in 0..10 {
            p[r * 10 + 5] = f32::INFINITY;
        }
        let grid = CostGrid::from_penalties(10, 10, 1.0, [0.0, 0.0], p).unwrap();
        let err = AStar::new()
            .plan(&grid, [1.5, 1.5], [8.5, 8.5], 0.5)
            .unwrap_err();
        assert!(matches!(err, EngineError::Planning(_)));
        let err = AStar::new()
            .plan(&grid, [-1.0, 1.5], [8.5, 8.5], 0.5)
            .unwrap_err();
        assert!(matches!(err, EngineError::Planning(_)));
    }

    #[test]
    fn descending_the_cost_to_go_field_is_a_shortest_path() {
        for seed in 0..30u64 {
            let grid = random_grid(40, 30, seed, 20);
            let free: Vec<usize> = (0..grid.penalty.len())
                .filter(|&i| grid.passable(i))
                .collect();
            let (s, g) = (
                free[(seed as usize * 13) % free.len()],
                free[(seed as usize * 7 + 3) % free.len()],
            );
            let Some(field) = cost_to_go(&grid, grid.center(g)) else {
                continue;
            };
            let dijkstra = AStar::new().search(&grid, s, g, false).map(|(_, c, _)| c);
            match (
                descend(&grid, &field, grid.center(s), grid.center(g)),
                dijkstra,
            ) {
                (Some(points), Some(cost)) => {
                    // Cost along the descended cells equals the exact shortest-path cost.
                    let cells: Vec<usize> = points[1..points.len() - 1]
                        .iter()
                        .map(|p| grid.cell_of(*p).unwrap())
                        .collect();
                    let mut sum = 0.0;
                    let mut prev = s;
                    for &c in &cells {
                        let diag = (prev / 40 != c / 40) && (prev % 40 != c % 40);
                        sum += grid.move_cost(c, if diag { std::f32::consts::SQRT_2 } else { 1.0 });
                        prev = c;
                    }
                    assert!(
                        (sum - cost).abs() < 1e-3 * cost.max(1.0),
                        "seed {seed}: {sum} vs {cost}"
                    );
                }
                (None, None) => {}
                (a, b) => panic!("seed {seed}: field {:?} vs Dijkstra {:?}", a.is_some(), b),
            }
        }
    }

    #[test]
    fn waypoint_is_two_metres_ahead() {
        let path: Vec<[f32; 2]> = (0..50).map(|i| [i as f32 * 0.1, 0.0]).collect();
        let (k, p) = waypoint_ahead(&path, [0.52, 0.1], 2.0, 0);
        assert_eq!(k, 25);
        assert!((p[0] - 2.5).abs() < 1e-5);
        let (k, _) = waypoint_ahead(&path, [4.8, 0.0], 2.0, 0);
        assert_eq!(k, 49);
    }
}
