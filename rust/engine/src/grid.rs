//! The static occupancy grid and what is derived from it once per map: the nearest-obstacle
//! (feature) transform, exact distances to obstacle cells, and the merged wall rectangles.
//!
//! Layout follows `nav_msgs/OccupancyGrid`: row 0 is the row at the origin (lowest y), cell
//! `(row, col)` covers `[ox + col*res, ox + (col+1)*res] x [oy + row*res, oy + (row+1)*res]`.

use crate::error::{EngineError, Result};

/// An axis-aligned rectangle of obstacle cells, in world coordinates [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Lower-left corner x [m].
    pub x0: f32,
    /// Lower-left corner y [m].
    pub y0: f32,
    /// Upper-right corner x [m].
    pub x1: f32,
    /// Upper-right corner y [m].
    pub y1: f32,
}

/// A binary obstacle grid with its feature transform.
#[derive(Debug, Clone)]
pub struct Grid {
    /// Number of columns.
    pub width: usize,
    /// Number of rows.
    pub height: usize,
    /// Cell size [m].
    pub resolution: f32,
    /// World position of the lower-left corner of cell (0, 0) [m].
    pub origin: [f32; 2],
    /// `true` where the cell is an obstacle (occupied or unknown), row-major.
    pub obstacle: Vec<bool>,
    /// For each cell, (row, col) of the nearest obstacle cell by centre distance, or
    /// `[u32::MAX; 2]` when the map has no obstacle at all.
    nearest: Vec<[u32; 2]>,
}

impl Grid {
    /// Builds a grid from a row-major obstacle mask.
    pub fn new(
        width: usize,
        height: usize,
        resolution: f32,
        origin: [f32; 2],
        obstacle: Vec<bool>,
    ) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(EngineError::Map(format!(
                "grid is {height} x {width}; expected at least 1 x 1 cells"
            )));
        }
        if obstacle.len() != width * height {
            return Err(EngineError::Map(format!(
                "obstacle mask has {} cells; expected width * height = {}",
                obstacle.len(),
                width * height
            )));
        }
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(EngineError::Map(format!(
                "resolution is {resolution}; expected a finite number > 0 [m/cell]"
            )));
        }
        if !(origin[0].is_finite() && origin[1].is_finite()) {
            return Err(EngineError::Map(format!(
                "origin is {origin:?}; expected finite numbers [m]"
            )));
        }
        let nearest = feature_transform(width, height, &obstacle)
            .into_iter()
            .map(|f| {
                if f == usize::MAX {
                    [u32::MAX; 2]
                } else {
                    [(f / width) as u32, (f % width) as u32]
                }
            })
            .collect();
        Ok(Self {
            width,
            height,
            resolution,
            origin,
            obstacle,
            nearest,
        })
    }

    /// Cell containing a world point, or `None` outside the map.
    #[inline]
    pub fn cell_of(&self, x: f32, y: f32) -> Option<(usize, usize)> {
        let c = ((x - self.origin[0]) / self.resolution).floor();
        let r = ((y - self.origin[1]) / self.resolution).floor();
        if c < 0.0 || r < 0.0 || c >= self.width as f32 || r >= self.height as f32 {
            None
        } else {
            Some((r as usize, c as usize))
        }
    }

    /// World coordinates of a cell centre.
    #[inline]
    pub fn cell_center(&self, row: usize, col: usize) -> [f32; 2] {
        [
            self.origin[0] + (col as f32 + 0.5) * self.resolution,
            self.origin[1] + (row as f32 + 0.5) * self.resolution,
        ]
    }

    /// `true` if the point is outside the map or on an obstacle cell.
    #[inline]
    pub fn is_blocked(&self, x: f32, y: f32) -> bool {
        match self.cell_of(x, y) {
            Some((r, c)) => self.obstacle[r * self.width + c],
            None => true,
        }
    }

    /// `true` if cell `(row, col)` is an obstacle; signed indices outside the map count as obstacles.
    #[inline]
    pub fn blocked_cell(&self, row: isize, col: isize) -> bool {
        if row < 0 || col < 0 || row >= self.height as isize || col >= self.width as isize {
            true
        } else {
            self.obstacle[row as usize * self.width + col as usize]
        }
    }

    /// Distance from a point to the box of obstacle cell `idx` (0 inside it).
    #[inline]
    fn box_distance(&self, rc: [u32; 2], p: [f32; 2]) -> (f32, [f32; 2]) {
        let (row, col) = (rc[0], rc[1]);
        let x0 = self.origin[0] + col as f32 * self.resolution;
        let y0 = self.origin[1] + row as f32 * self.resolution;
        let qx = p[0].clamp(x0, x0 + self.resolution);
        let qy = p[1].clamp(y0, y0 + self.resolution);
        (((p[0] - qx).powi(2) + (p[1] - qy).powi(2)).sqrt(), [qx, qy])
    }

    /// Nearest point on any obstacle and its distance from `p` [m]. Points outside the map
    /// report distance 0. Exact up to the feature transform's choice among near-ties (checked
    /// over the 3 x 3 neighbourhood, which bounds the error far below one cell).
    pub fn nearest_obstacle(&self, p: [f32; 2]) -> Option<(f32, [f32; 2])> {
        let (row, col) = self.cell_of(p[0], p[1])?;
        let mut best: Option<(f32, [f32; 2])> = None;
        for dr in -1isize..=1 {
            for dc in -1isize..=1 {
                let (r, c) = (row as isize + dr, col as isize + dc);
                if r < 0 || c < 0 || r >= self.height as isize || c >= self.width as isize {
                    continue;
                }
                let f = self.nearest[r as usize * self.width + c as usize];
                if f[0] == u32::MAX {
                    continue;
                }
                let cand = self.box_distance(f, p);
                if best.is_none_or(|b| cand.0 < b.0) {
                    best = Some(cand);
                }
            }
        }
        best
    }

    /// Nearest obstacle point using only the feature of the cell containing `p`: within about
    /// one cell of exact, at a ninth of the cost (social forces call it every substep).
    #[inline]
    pub fn nearest_obstacle_fast(&self, p: [f32; 2]) -> Option<(f32, [f32; 2])> {
        let (row, col) = self.cell_of(p[0], p[1])?;
        let f = self.nearest[row * self.width + col];
        (f[0] != u32::MAX).then(|| self.box_distance(f, p))
    }

    /// Distance [m] from `p` to the nearest obstacle (0 outside the map, `f32::INFINITY` for a
    /// map without obstacles).
    pub fn obstacle_distance(&self, p: [f32; 2]) -> f32 {
        if self.cell_of(p[0], p[1]).is_none() {
            return 0.0;
        }
        self.nearest_obstacle(p).map_or(f32::INFINITY, |(d, _)| d)
    }

    /// Euclidean distance [m] from each cell centre to the nearest obstacle cell centre.
    pub fn center_distances(&self) -> Vec<f32> {
        (0..self.width * self.height)
            .map(|i| {
                let f = self.nearest[i];
                if f[0] == u32::MAX {
                    return f32::INFINITY;
                }
                let dr = (i / self.width) as f32 - f[0] as f32;
                let dc = (i % self.width) as f32 - f[1] as f32;
                (dr * dr + dc * dc).sqrt() * self.resolution
            })
            .collect()
    }

    /// Obstacle cells merged into axis-aligned rectangles: runs along rows, then identical runs
    /// stacked across consecutive rows. Walls become a handful of shapes instead of one per cell.
    pub fn merged_rectangles(&self) -> Vec<Rect> {
        // Open rectangles: (col_start, col_end_exclusive, row_start).
        let mut open: Vec<(usize, usize, usize)> = Vec::new();
        let mut done: Vec<(usize, usize, usize, usize)> = Vec::new();
        for row in 0..=self.height {
            let mut runs: Vec<(usize, usize)> = Vec::new();
            if row < self.height {
                let line = &self.obstacle[row * self.width..(row + 1) * self.width];
                let mut c = 0;
                while c < self.width {
                    if line[c] {
                        let s = c;
                        while c < self.width && line[c] {
                            c += 1;
                        }
                        runs.push((s, c));
                    } else {
                        c += 1;
                    }
                }
            }
            let mut next_open = Vec::with_capacity(runs.len());
            for &(s, e, r0) in &open {
                if let Some(pos) = runs.iter().position(|&(rs, re)| rs == s && re == e) {
                    runs.swap_remove(pos);
                    next_open.push((s, e, r0));
                } else {
                    done.push((s, e, r0, row));
                }
            }
            next_open.extend(runs.into_iter().map(|(s, e)| (s, e, row)));
            next_open.sort_unstable();
            open = next_open;
        }
        done.sort_unstable_by_key(|&(s, _, r0, _)| (r0, s));
        let res = self.resolution;
        done.into_iter()
            .map(|(s, e, r0, r1)| Rect {
                x0: self.origin[0] + s as f32 * res,
                y0: self.origin[1] + r0 as f32 * res,
                x1: self.origin[0] + e as f32 * res,
                y1: self.origin[1] + r1 as f32 * res,
            })
            .collect()
    }

    /// Distance along a ray to the first obstacle cell boundary, up to `max_range` [m]: an
    /// exact Amanatides-Woo walk over every cell (the reference for the fast lidar in
    /// `raycast`). `dir` must be a unit vector; outside the map counts as an obstacle.
    pub fn raycast(&self, p: [f32; 2], dir: [f32; 2], max_range: f32) -> Option<f32> {
        let res = self.resolution;
        let gx = (p[0] - self.origin[0]) / res;
        let gy = (p[1] - self.origin[1]) / res;
        let mut col = gx.floor() as isize;
        let mut row = gy.floor() as isize;
        if self.blocked_cell(row, col) {
            return Some(0.0);
        }
        let step_c: isize = if dir[0] >= 0.0 { 1 } else { -1 };
        let step_r: isize = if dir[1] >= 0.0 { 1 } else { -1 };
        let inv_x = if dir[0] != 0.0 {
            1.0 / dir[0].abs()
        } else {
            f32::INFINITY
        };
        let inv_y = if dir[1] != 0.0 {
            1.0 / dir[1].abs()
        } else {
            f32::INFINITY
        };
        let fx = gx - col as f32;
        let fy = gy - row as f32;
        let mut t_max_x = if step_c > 0 {
            (1.0 - fx) * inv_x
        } else {
            fx * inv_x
        };
        let mut t_max_y = if step_r > 0 {
            (1.0 - fy) * inv_y
        } else {
            fy * inv_y
        };
        let max_cells = max_range / res;
        loop {
            let t = if t_max_x < t_max_y {
                col += step_c;
                let t = t_max_x;
                t_max_x += inv_x;
                t
            } else {
                row += step_r;
                let t = t_max_y;
                t_max_y += inv_y;
                t
            };
            if t > max_cells {
                return None;
            }
            if self.blocked_cell(row, col) {
                return Some(t * res);
            }
        }
    }
}

/// Exact Euclidean feature transform (nearest obstacle cell by centre distance) with the
/// separable lower-envelope algorithm of Felzenszwalb & Huttenlocher, tracking argmins.
fn feature_transform(width: usize, height: usize, obstacle: &[bool]) -> Vec<usize> {
    const NONE: usize = usize::MAX;
    // Pass 1: along each column, nearest obstacle row (1D, exact).
    let mut col_nearest_row = vec![NONE; width * height];
    for c in 0..width {
        let mut last = NONE;
        for r in 0..height {
            if obstacle[r * width + c] {
                last = r;
            }
            col_nearest_row[r * width + c] = last;
        }
        let mut last = NONE;
        for r in (0..height).rev() {
            if obstacle[r * width + c] {
                last = r;
            }
            let cur = col_nearest_row[r * width + c];
            if last != NONE && (cur == NONE || last - r < r - cur) {
                col_nearest_row[r * width + c] = last;
            }
        }
    }
    // Pass 2: along each row, lower envelope of parabolas f(q) = (q - c)^2 + g(c)^2.
    let mut out = vec![NONE; width * height];
    let mut v = vec![0usize; width];
    let mut z = vec![0f64; width + 1];
    for r in 0..height {
        let g = |c: usize| -> f64 {
            let nr = col_nearest_row[r * width + c];
            if nr == NONE {
                f64::INFINITY
            } else {
                let d = nr as f64 - r as f64;
                d * d
            }
        };
        let mut k: isize = -1;
        for q in 0..width {
            let gq = g(q);
            if !gq.is_finite() {
                continue;
            }
            loop {
                if k < 0 {
                    k = 0;
                    v[0] = q;
                    z[0] = f64::NEG_INFINITY;
                    z[1] = f64::INFINITY;
                    break;
                }
                let p = v[k as usize];
                let s = ((gq + (q * q) as f64) - (g(p) + (p * p) as f64))
                    / (2.0 * (q as f64 - p as f64));
                if s <= z[k as usize] {
                    k -= 1;
                    continue;
                }
                k += 1;
                v[k as usize] = q;
                z[k as usize] = s;
                z[k as usize + 1] = f64::INFINITY;
                break;
            }
        }
        if k < 0 {
            continue;
        }
        let mut j = 0usize;
        for q in 0..width {
            while z[j + 1] < q as f64 {
                j += 1;
            }
            let c = v[j];
            out[r * width + q] = col_nearest_row[r * width + c] * width + c;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_from(rows: &[&str], res: f32) -> Grid {
        // rows[0] is the TOP row (as drawn); flip to OccupancyGrid order.
        let h = rows.len();
        let w = rows[0].len();
        let mut obs = vec![false; w * h];
        for (i, line) in rows.iter().enumerate() {
            for (c, ch) in line.chars().enumerate() {
                obs[(h - 1 - i) * w + c] = ch == '#';
            }
        }
        Grid::new(w, h, res, [0.0, 0.0], obs).unwrap()
    }

    #[test]
    fn feature_transform_matches_brute_force() {
        let mut state = 12345u64;
        for _ in 0..20 {
            let (w, h) = (23, 17);
            let obs: Vec<bool> = (0..w * h)
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (state >> 33) % 9 == 0
                })
                .collect();
            let g = Grid::new(w, h, 0.1, [0.0, 0.0], obs.clone()).unwrap();
            let d = g.center_distances();
            for (i, di) in d.iter().enumerate() {
                let mut best = f32::INFINITY;
                for (j, _) in obs.iter().enumerate().filter(|(_, &o)| o) {
                    let dr = (i / w) as f32 - (j / w) as f32;
                    let dc = (i % w) as f32 - (j % w) as f32;
                    best = best.min((dr * dr + dc * dc).sqrt() * 0.1);
                }
                assert!((di - best).abs() < 1e-5, "cell {i}: {di} vs {best}");
            }
        }
    }

    #[test]
    fn merged_rectangles_cover_exactly_the_obstacles() {
        let g = grid_from(
            &[
                "##########",
                "#........#",
                "#..##....#",
                "#..##....#",
                "##########",
            ],
            1.0,
        );
        let rects = g.merged_rectangles();
        assert!(rects.len() <= 5, "got {} rectangles", rects.len());
        for r in 0..g.height {
            for c in 0..g.width {
                let [x, y] = g.cell_center(r, c);
                let covered = rects
                    .iter()
                    .any(|q| x > q.x0 && x < q.x1 && y > q.y0 && y < q.y1);
                assert_eq!(covered, g.obstacle[r * g.width + c], "cell ({r}, {c})");
            }
        }
    }

    #[test]
    fn raycast_hits_cell_boundary() {
        let g = grid_from(&["#####", "#...#", "#...#", "#...#", "#####"], 1.0);
        // From the centre (2.5, 2.5) east: wall cell starts at x = 4.
        let d = g.raycast([2.5, 2.5], [1.0, 0.0], 10.0).unwrap();
        assert!((d - 1.5).abs() < 1e-5);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let d = g.raycast([2.5, 2.5], [s, s], 10.0).unwrap();
        assert!((d - 1.5 * std::f32::consts::SQRT_2).abs() < 1e-4);
        assert!(g.raycast([2.5, 2.5], [1.0, 0.0], 1.0).is_none());
    }

    #[test]
    fn obstacle_distance_is_exact_to_boxes() {
        let g = grid_from(&["#####", "#...#", "#...#", "#...#", "#####"], 1.0);
        assert!((g.obstacle_distance([2.5, 2.5]) - 1.5).abs() < 1e-5);
        assert!((g.obstacle_distance([1.2, 2.5]) - 0.2).abs() < 1e-5);
        assert_eq!(g.obstacle_distance([-1.0, 0.0]), 0.0);
    }

    #[test]
    fn bad_grids_are_map_errors() {
        assert!(matches!(
            Grid::new(0, 3, 0.1, [0.0, 0.0], vec![]),
            Err(EngineError::Map(_))
        ));
        assert!(matches!(
            Grid::new(2, 2, -0.1, [0.0, 0.0], vec![false; 4]),
            Err(EngineError::Map(_))
        ));
        assert!(matches!(
            Grid::new(2, 2, 0.1, [0.0, 0.0], vec![false; 3]),
            Err(EngineError::Map(_))
        ));
    }
}
