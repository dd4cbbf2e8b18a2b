//! Fast exact ray casting against the merged wall rectangles, through a uniform grid of bins
//! (each bin lists the rectangles overlapping it). Beams grazing along walls cost a few slab
//! tests per metre instead of a walk over every 5 cm cell.

use crate::grid::Rect;

/// Rectangles binned on a coarse uniform grid.
#[derive(Debug, Clone)]
pub struct RectIndex {
    rects: Vec<Rect>,
    origin: [f32; 2],
    bin: f32,
    nx: usize,
    ny: usize,
    /// CSR layout: rectangles of bin `b` are `items[offsets[b]..offsets[b + 1]]`.
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl RectIndex {
    /// Bins `rects` over the box `[origin, origin + extent]` with square bins of side `bin` [m].
    pub fn new(rects: Vec<Rect>, origin: [f32; 2], extent: [f32; 2], bin: f32) -> Self {
        let nx = ((extent[0] / bin).ceil() as usize).max(1);
        let ny = ((extent[1] / bin).ceil() as usize).max(1);
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for (k, r) in rects.iter().enumerate() {
            let c0 = (((r.x0 - origin[0]) / bin).floor().max(0.0) as usize).min(nx - 1);
            let c1 = (((r.x1 - origin[0]) / bin).floor().max(0.0) as usize).min(nx - 1);
            let r0 = (((r.y0 - origin[1]) / bin).floor().max(0.0) as usize).min(ny - 1);
            let r1 = (((r.y1 - origin[1]) / bin).floor().max(0.0) as usize).min(ny - 1);
            for row in r0..=r1 {
                for col in c0..=c1 {
                    lists[row * nx + col].push(k as u32);
                }
            }
        }
        let mut offsets = Vec::with_capacity(nx * ny + 1);
        let mut items = Vec::new();
        offsets.push(0);
        for l in &lists {
            items.extend_from_slice(l);
            offsets.push(items.len() as u32);
        }
        Self {
            rects,
            origin,
            bin,
            nx,
            ny,
            offsets,
            items,
        }
    }

    /// Distance along the unit ray `p + t * dir` to the first rectangle, if within `max_range`.
    /// A ray starting inside a rectangle hits at 0. Outside the binned box counts as a hit.
    pub fn cast(&self, p: [f32; 2], dir: [f32; 2], max_range: f32) -> Option<f32> {
        let inv = [1.0 / dir[0], 1.0 / dir[1]];
        let gx = (p[0] - self.origin[0]) / self.bin;
        let gy = (p[1] - self.origin[1]) / self.bin;
        // Truncation is the floor for the usual start inside the box (and skips a libm call).
        let cell = |g: f32| {
            if g >= 0.0 {
                g as isize
            } else {
                g.floor() as isize
            }
        };
        let mut col = cell(gx);
        let mut row = cell(gy);
        let step_c: isize = if dir[0] >= 0.0 { 1 } else { -1 };
        let step_r: isize = if dir[1] >= 0.0 { 1 } else { -1 };
        let dt_x = (self.bin * inv[0]).abs();
        let dt_y = (self.bin * inv[1]).abs();
        let fx = gx - col as f32;
        let fy = gy - row as f32;
        let mut t_x = if dir[0] == 0.0 {
            f32::INFINITY
        } else if step_c > 0 {
            (1.0 - fx) * dt_x
        } else {
            fx * dt_x
        };
        let mut t_y = if dir[1] == 0.0 {
            f32::INFINITY
        } else if step_r > 0 {
            (1.0 - fy) * dt_y
        } else {
            fy * dt_y
        };
        let mut best = f32::INFINITY;
        loop {
            if col < 0 || row < 0 || col >= self.nx as isize || row >= self.ny as isize {
                // Left the map: the map border is a wall.
                let t_exit = t_x.min(t_y).min(best);
                return (t_exit <= max_range).then_some(best.min(t_exit.max(0.0)));
            }
            let b = row as usize * self.nx + col as usize;
            for &k in &self.items[self.offsets[b] as usize..self.offsets[b + 1] as usize] {
                let r = &self.rects[k as usize];
                let (mut t0, mut t1) = slab(p[0], inv[0], r.x0, r.x1);
                let (u0, u1) = slab(p[1], inv[1], r.y0, r.y1);
                t0 = t0.max(u0);
                t1 = t1.min(u1);
                if t1 >= t0.max(0.0) && t0 < best {
                    best = t0.max(0.0);
                }
            }
            let t_exit = t_x.min(t_y);
            if best <= t_exit {
                return (best <= max_range).then_some(best);
            }
            if t_exit > max_range {
                return None;
            }
            if t_x < t_y {
                col += step_c;
                t_x += dt_x;
            } else {
                row += step_r;
                t_y += dt_y;
            }
        }
    }
}

/// Entry and exit parameters of a ray through the slab `[lo, hi]` along one axis.
#[inline]
fn slab(p: f32, inv: f32, lo: f32, hi: f32) -> (f32, f32) {
    if inv.is_infinite() {
        // Parallel to the slab: inside it for all t, or never.
        return if p >= lo && p <= hi {
            (f32::NEG_INFINITY, f32::INFINITY)
        } else {
            (f32::INFINITY, f32::NEG_INFINITY)
        };
    }
    let a = (lo - p) * inv;
    let b = (hi - p) * inv;
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use proptest::prelude::*;

    fn random_grid(seed: u64) -> Grid {
        let (w, h) = (60, 40);
        let mut s = seed.wrapping_add(0x9E3779B97F4A7C15);
        let mut obs = vec![false; w * h];
        for _ in 0..12 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let (c, r) = ((s >> 20) as usize % w, (s >> 40) as usize % h);
            let (dw, dh) = (1 + (s >> 8) as usize % 8, 1 + (s >> 14) as usize % 5);
            for rr in r..(r + dh).min(h) {
                for cc in c..(c + dw).min(w) {
                    obs[rr * w + cc] = true;
                }
            }
        }
        for r in 0..h {
            for c in 0..w {
                if r == 0 || c == 0 || r == h - 1 || c == w - 1 {
                    obs[r * w + c] = true;
                }
            }
        }
        Grid::new(w, h, 0.05, [0.0, 0.0], obs).unwrap()
    }

    proptest! {
        #[test]
        fn matches_exact_grid_walk(seed in 0u64..500, x in 0.1f32..2.9, y in 0.1f32..1.9, a in -3.2f32..3.2) {
            let g = random_grid(seed);
            prop_assume!(!g.is_blocked(x, y));
            let idx = RectIndex::new(g.merged_rectangles(), g.origin, [3.0, 2.0], 0.5);
            let dir = [a.cos(), a.sin()];
            let fast = idx.cast([x, y], dir, 10.0);
            let exact = g.raycast([x, y], dir, 10.0);
            match (fast, exact) {
                (Some(f), Some(e)) => prop_assert!((f - e).abs() < 1e-3, "{} vs {}", f, e),
                (f, e) => prop_assert!(false, "{:?} vs {:?}", f, e),
            }
        }
    }
}
