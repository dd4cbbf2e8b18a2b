//! Sensing: the 2D lidar (walls from the grid, people as discs) and the egocentric costmap
//! image built from a scan, with costmap_2d's inflation.

use rand::Rng;
use rand_distr::{Distribution, Normal};

use crate::error::{check_range, config_error, Result};
use crate::raycast::RectIndex;

/// A 360-degree (or narrower) planar lidar at the robot centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarConfig {
    /// Number of beams.
    pub n_beams: usize,
    /// Angle of the first beam relative to the heading [rad].
    pub angle_min: f32,
    /// Angle between consecutive beams [rad].
    pub angle_increment: f32,
    /// Maximum range [m]; beyond it a beam reports `inf` (no return).
    pub range_max: f32,
    /// Standard deviation of additive Gaussian range noise [m] (0 = exact).
    pub noise_std: f32,
}

impl Default for LidarConfig {
    fn default() -> Self {
        Self {
            n_beams: 720,
            angle_min: -std::f32::consts::PI,
            angle_increment: 2.0 * std::f32::consts::PI / 720.0,
            range_max: 10.0,
            noise_std: 0.0,
        }
    }
}

impl LidarConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        if self.n_beams == 0 || self.n_beams > 10_000 {
            return Err(config_error(
                "lidar.n_beams",
                format!("got {}, expected 1..=10000", self.n_beams),
            ));
        }
        check_range("lidar.angle_min", self.angle_min, -7.0, 7.0)?;
        check_range("lidar.angle_increment", self.angle_increment, 1e-5, 1.0)?;
        check_range("lidar.range_max", self.range_max, 0.1, 100.0)?;
        check_range("lidar.noise_std", self.noise_std, 0.0, 1.0)
    }
}

/// A disc that the lidar sees (a person), in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    /// Centre [m].
    pub center: [f32; 2],
    /// Radius [m].
    pub radius: f32,
}

/// Distance along a unit ray from `p` to a disc, if it hits within `max`.
#[inline]
fn ray_disc(p: [f32; 2], dir: [f32; 2], disc: &Disc, max: f32) -> Option<f32> {
    let (ox, oy) = (p[0] - disc.center[0], p[1] - disc.center[1]);
    let b = ox * dir[0] + oy * dir[1];
    let c = ox * ox + oy * oy - disc.radius * disc.radius;
    let disc2 = b * b - c;
    if disc2 < 0.0 {
        return None;
    }
    let t = -b - disc2.sqrt();
    let t = if t >= 0.0 {
        t
    } else if c <= 0.0 {
        0.0
    } else {
        return None;
    };
    (t <= max).then_some(t)
}

/// Casts every beam from `pose = (x, y, theta)` and writes ranges [m] (`inf` = no return).
pub fn scan_into<R: Rng>(
    cfg: &LidarConfig,
    walls: &RectIndex,
    discs: &[Disc],
    pose: [f32; 3],
    rng: &mut R,
    out: &mut [f32],
) {
    debug_assert_eq!(out.len(), cfg.n_beams);
    let p = [pose[0], pose[1]];
    // Beam directions by rotating (cos, sin) by one increment: one sin_cos per scan, not per beam.
    let (s0, c0) = (pose[2] + cfg.angle_min).sin_cos();
    let (si, ci) = cfg.angle_increment.sin_cos();
    let mut dir = [c0, s0];
    for (k, r) in out.iter_mut().enumerate() {
        if k % 64 == 0 {
            // Re-anchor periodically so rounding never accumulates.
            let (s, c) = (pose[2] + cfg.angle_min + k as f32 * cfg.angle_increment).sin_cos();
            dir = [c, s];
        }
        *r = walls.cast(p, dir, cfg.range_max).unwrap_or(f32::INFINITY);
        dir = [dir[0] * ci - dir[1] * si, dir[0] * si + dir[1] * ci];
    }
    // People: only beams inside each disc's angular extent can hit it.
    let two_pi = 2.0 * std::f32::consts::PI;
    for disc in discs {
        let (dx, dy) = (disc.center[0] - p[0], disc.center[1] - p[1]);
        let dist = (dx * dx + dy * dy).sqrt();
        if dist - disc.radius > cfg.range_max {
            continue;
        }
        let half = if dist <= disc.radius {
            std::f32::consts::PI
        } else {
            (disc.radius / dist).asin()
        };
        let bearing = dy.atan2(dx) - pose[2] - cfg.angle_min;
        let k_lo = ((bearing - half) / cfg.angle_increment).floor() as i64;
        let k_hi = ((bearing + half) / cfg.angle_increment).ceil() as i64;
        let n = cfg.n_beams as i64;
        let span = (two_pi / cfg.angle_increment).round() as i64;
        for k in k_lo..=k_hi {
            let idx = k.rem_euclid(span.max(1));
            if idx >= n {
                continue;
            }
            let a = pose[2] + cfg.angle_min + idx as f32 * cfg.angle_increment;
            let dir = [a.cos(), a.sin()];
            let slot = &mut out[idx as usize];
            let max = if slot.is_finite() {
                *slot
            } else {
                cfg.range_max
            };
            if let Some(t) = ray_disc(p, dir, disc, max) {
                *slot = t;
            }
        }
    }
    if cfg.noise_std > 0.0 {
        let normal = Normal::new(0.0f32, cfg.noise_std).expect("validated noise_std");
        for r in out.iter_mut().filter(|r| r.is_finite()) {
            *r = (*r + normal.sample(rng)).max(0.0);
        }
    }
}

/// The egocentric costmap image: size, resolution and costmap_2d inflation parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostmapConfig {
    /// Side length of the square window [m] (default 6 m).
    pub size_m: f32,
    /// Cell size [m] (default 0.1 m -> 60 x 60 px).
    pub resolution: f32,
    /// Robot radius: cells this close to a hit (plus the padding) are "inscribed" (253) [m].
    pub inscribed_radius: f32,
    /// costmap_2d's footprint_padding: added to the inscribed radius so that planners which
    /// only avoid inscribed cells keep this clearance from obstacles [m].
    pub footprint_padding: f32,
    /// Cells farther than this from every hit cost 0 [m].
    pub inflation_radius: f32,
    /// costmap_2d's cost_scaling_factor [1/m].
    pub cost_scaling: f32,
}

impl Default for CostmapConfig {
    fn default() -> Self {
        Self {
            size_m: 6.0,
            resolution: 0.1,
            inscribed_radius: 0.25,
            footprint_padding: 0.05,
            inflation_radius: 0.6,
            cost_scaling: 10.0,
        }
    }
}

/// costmap_2d's lethal value.
pub const LETHAL: u8 = 254;
/// costmap_2d's inscribed value.
pub const INSCRIBED: u8 = 253;

impl CostmapConfig {
    /// Pixels per side.
    pub fn pixels(&self) -> usize {
        (self.size_m / self.resolution).round() as usize
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        check_range("costmap.size_m", self.size_m, 0.5, 50.0)?;
        check_range("costmap.resolution", self.resolution, 0.005, 1.0)?;
        if self.pixels() < 4 || self.pixels() > 1024 {
            return Err(config_error(
                "costmap.resolution",
                format!(
                    "size_m / resolution = {} px; expected 4..=1024",
                    self.pixels()
                ),
            ));
        }
        check_range("costmap.inscribed_radius", self.inscribed_radius, 0.0, 5.0)?;
        check_range(
            "costmap.footprint_padding",
            self.footprint_padding,
            0.0,
            1.0,
        )?;
        check_range(
            "costmap.inflation_radius",
            self.inflation_radius,
            self.inscribed_radius + self.footprint_padding,
            10.0,
        )?;
        let reach = (self.inflation_radius / self.resolution).ceil();
        if reach > 90.0 {
            return Err(config_error(
                "costmap.inflation_radius",
                format!(
                    "inflation_radius / resolution = {reach} cells; expected at most 90 \
                     (raise the resolution or shrink the inflation)"
                ),
            ));
        }
        check_range("costmap.cost_scaling", self.cost_scaling, 0.0, 1e3)
    }

    /// costmap_2d's cost for a cell at distance `d` [m] from the nearest lethal cell.
    pub fn cost_at(&self, d: f32) -> u8 {
        let inscribed = self.inscribed_radius + self.footprint_padding;
        if d <= 0.0 {
            LETHAL
        } else if d <= inscribed {
            INSCRIBED
        } else if d <= self.inflation_radius {
            ((INSCRIBED as f32 - 1.0) * (-self.cost_scaling * (d - inscribed)).exp()) as u8
        } else {
            0
        }
    }
}

/// Builds costmap images from scans.
///
/// A cell's cost depends only on its distance to the nearest lethal (hit) cell, and falls with
/// it, so inflating is "cost of the distance to the nearest hit". The squared distance is
/// found exactly by two separable passes limited to the inflation reach (row pass: nearest
/// hit in the row; column pass: `min over dr of dr² + row result`), then looked up in a table
/// of costs by squared distance. This equals costmap_2d's max-of-stamps inflation cell for
/// cell, in time independent of the number of hits.
#[derive(Debug, Clone)]
pub struct CostmapBuilder {
    cfg: CostmapConfig,
    size: usize,
    /// Inflation reach [cells]: cells farther than this from every hit cost 0.
    reach: usize,
    /// Cost by squared cell distance `0..=2 reach²`, then one 0 for "farther".
    cost_by_d2: Vec<u8>,
    /// 0 at hits, FAR elsewhere: `size` rows of `size + 2 reach` columns (padded left and
    /// right).
    hits: Vec<i16>,
    /// Squared distance to the nearest hit in the same row (capped), `size + 2 reach` rows of
    /// `size` columns (padded above and below).
    row_d2: Vec<i16>,
    col_d2: Vec<i16>,
    /// Beam directions (cos, sin) for the last (angle_min, angle_increment, beams).
    beams: (f32, f32, Vec<[f32; 2]>),
}

impl CostmapBuilder {
    /// Far: larger than every in-reach squared distance (2 reach² <= 16200), small enough that
    /// `FAR + 2 reach²` fits an i16 (signed: SSE2 has a vector min for i16, not for u16).
    const FAR: i16 = 0x4000;

    /// Precomputes the cost table.
    pub fn new(cfg: CostmapConfig) -> Result<Self> {
        cfg.validate()?;
        let size = cfg.pixels();
        let reach = (cfg.inflation_radius / cfg.resolution).ceil() as usize;
        let cost_by_d2 = (0..=2 * reach * reach)
            .map(|d2| cfg.cost_at((d2 as f32).sqrt() * cfg.resolution))
            .chain([0])
            .collect();
        Ok(Self {
            cfg,
            size,
            reach,
            cost_by_d2,
            hits: Vec::new(),
            row_d2: Vec::new(),
            col_d2: Vec::new(),
            beams: (f32::NAN, f32::NAN, Vec::new()),
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &CostmapConfig {
        &self.cfg
    }

    /// Pixels per side.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Writes the costmap (row 0 = front, col 0 = left; see docs/conventions.md) of a scan taken
    /// at the robot centre. Non-finite and negative ranges are ignored.
    pub fn build(&mut self, ranges: &[f32], angle_min: f32, angle_increment: f32, out: &mut [u8]) {
        let (s, reach) = (self.size, self.reach);
        debug_assert_eq!(out.len(), s * s);
        let padded = s + 2 * reach;
        let (a0, inc, dirs) = &mut self.beams;
        if *a0 != angle_min || *inc != angle_increment || dirs.len() != ranges.len() {
            dirs.clear();
            dirs.extend((0..ranges.len()).map(|k| {
                let a = angle_min + k as f32 * angle_increment;
                [a.cos(), a.sin()]
            }));
            (*a0, *inc) = (angle_min, angle_increment);
        }
        self.hits.clear();
        self.hits.resize(s * padded, Self::FAR);
        let half = s as f32 / 2.0;
        let inv = 1.0 / self.cfg.resolution;
        let sf = s as f32;
        for (&r, d) in ranges.iter().zip(dirs.iter()) {
            if !(r.is_finite() && r >= 0.0) {
                continue;
            }
            let row = half - r * d[0] * inv;
            let col = half - r * d[1] * inv;
            // Also false for NaN; inside, truncation is the floor.
            if row >= 0.0 && col >= 0.0 && row < sf && col < sf {
                self.hits[row as usize * padded + col as usize + reach] = 0;
            }
        }
        // Row pass.
        self.row_d2.clear();
        self.row_d2.resize(padded * s, Self::FAR);
        for r in 0..s {
            let hits = &self.hits[r * padded..(r + 1) * padded];
            let out_row = &mut self.row_d2[(r + reach) * s..(r + reach + 1) * s];
            for dc in 0..=2 * reach {
                let d2 = ((dc as i32 - reach as i32).pow(2)) as i16;
                for (o, &h) in out_row.iter_mut().zip(&hits[dc..dc + s]) {
                    *o = (*o).min(h + d2);
                }
            }
        }
        // Column pass and cost lookup.
        self.col_d2.clear();
        self.col_d2.resize(s, Self::FAR);
        let last = (self.cost_by_d2.len() - 1) as i16;
        for r in 0..s {
            let acc = &mut self.col_d2[..];
            acc.fill(Self::FAR);
            for dr in 0..=2 * reach {
                let d2 = ((dr as i32 - reach as i32).pow(2)) as i16;
                let src = &self.row_d2[(r + dr) * s..(r + dr + 1) * s];
                for (a, &v) in acc.iter_mut().zip(src) {
                    *a = (*a).min(v + d2);
                }
            }
            for (o, &d2) in out[r * s..(r + 1) * s].iter_mut().zip(acc.iter()) {
                *o = self.cost_by_d2[d2.min(last) as usize];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use rand::SeedableRng;

    fn index(g: &Grid) -> RectIndex {
        let ext = [
            g.width as f32 * g.resolution,
            g.height as f32 * g.resolution,
        ];
        RectIndex::new(g.merged_rectangles(), g.origin, ext, 1.0)
    }

    fn box_room(w: usize, h: usize, res: f32) -> Grid {
        let mut obs = vec![false; w * h];
        for r in 0..h {
            for c in 0..w {
                if r == 0 || c == 0 || r == h - 1 || c == w - 1 {
                    obs[r * w + c] = true;
                }
            }
        }
        Grid::new(w, h, res, [0.0, 0.0], obs).unwrap()
    }

    #[test]
    fn ranges_in_a_box_room_match_geometry() {
        // Inner walls at x = 0.05 and x = 4.95, y = 0.05 and y = 2.95.
        let grid = box_room(100, 60, 0.05);
        let cfg = LidarConfig::default();
        let mut out = vec![0.0; cfg.n_beams];
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
        let pose = [1.7, 1.1, 0.3];
        scan_into(&cfg, &index(&grid), &[], pose, &mut rng, &mut out);
        for (k, &r) in out.iter().enumerate() {
            let a = pose[2] + cfg.angle_min + k as f32 * cfg.angle_increment;
            let (c, s) = (a.cos(), a.sin());
            let tx = if c > 1e-6 {
                (4.95 - pose[0]) / c
            } else if c < -1e-6 {
                (0.05 - pose[0]) / c
            } else {
                f32::INFINITY
            };
            let ty = if s > 1e-6 {
                (2.95 - pose[1]) / s
            } else if s < -1e-6 {
                (0.05 - pose[1]) / s
            } else {
                f32::INFINITY
            };
            let exact = tx.min(ty);
            assert!((r - exact).abs() < 1e-3, "beam {k}: {r} vs {exact}");
        }
    }

    #[test]
    fn person_disc_is_seen() {
        let grid = box_room(200, 200, 0.05);
        let cfg = LidarConfig::default();
        let mut out = vec![0.0; cfg.n_beams];
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
        let disc = Disc {
            center: [7.0, 5.0],
            radius: 0.25,
        };
        scan_into(
            &cfg,
            &index(&grid),
            &[disc],
            [5.0, 5.0, 0.0],
            &mut rng,
            &mut out,
        );
        // Beam straight ahead is index 360 (angle_min = -pi).
        assert!((out[360] - 1.75).abs() < 1e-4, "{}", out[360]);
    }

    #[test]
    fn costmap_marks_hits_and_inflates() {
        let cfg = CostmapConfig::default();
        let mut b = CostmapBuilder::new(cfg).unwrap();
        let n = 720;
        let inc = 2.0 * std::f32::consts::PI / n as f32;
        let mut ranges = vec![f32::INFINITY; n];
        ranges[360] = 1.55; // straight ahead, 1.55 m
        ranges[0] = f32::NAN;
        let mut img = vec![0u8; 3600];
        b.build(&ranges, -std::f32::consts::PI, inc, &mut img);
        // x = 1.55 -> row floor(30 - 15.5) = 14; y = 0 -> col 30.
        assert_eq!(img[14 * 60 + 30], LETHAL);
        assert_eq!(img[14 * 60 + 32], INSCRIBED); // 0.2 m to the side
        assert_eq!(img[14 * 60 + 40], 0); // 1.0 m away
        assert!(img[14 * 60 + 34] > 0 && img[14 * 60 + 34] < INSCRIBED); // 0.4 m: decaying
        assert!(img[14 * 60 + 35] < img[14 * 60 + 34]);
        assert_eq!(img.iter().filter(|&&v| v == LETHAL).count(), 1);
    }

    /// costmap_2d's inflation by stamping a disc of costs around every hit (the reference).
    fn build_by_stamping(cfg: &CostmapConfig, ranges: &[f32], angle_min: f32, inc: f32) -> Vec<u8> {
        let s = cfg.pixels();
        let mut out = vec![0u8; s * s];
        let reach = (cfg.inflation_radius / cfg.resolution).ceil() as i32;
        let half = s as f32 / 2.0;
        for (k, &r) in ranges.iter().enumerate() {
            if !(r.is_finite() && r >= 0.0) {
                continue;
            }
            let a = angle_min + k as f32 * inc;
            let inv = 1.0 / cfg.resolution;
            let (x, y) = (r * a.cos(), r * a.sin());
            let row = (half - x * inv).floor();
            let col = (half - y * inv).floor();
            if row < 0.0 || col < 0.0 || row >= s as f32 || col >= s as f32 {
                continue;
            }
            for dr in -reach..=reach {
                for dc in -reach..=reach {
                    let (rr, cc) = (row as i32 + dr, col as i32 + dc);
                    if rr < 0 || cc < 0 || rr >= s as i32 || cc >= s as i32 {
                        continue;
                    }
                    let d = ((dr * dr + dc * dc) as f32).sqrt() * cfg.resolution;
                    let cell = &mut out[rr as usize * s + cc as usize];
                    *cell = (*cell).max(cfg.cost_at(d));
                }
            }
        }
        out
    }

    #[test]
    fn costmap_equals_stamped_inflation() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let configs = [
            CostmapConfig::default(),
            CostmapConfig {
                inflation_radius: 1.0,
                resolution: 0.05,
                ..CostmapConfig::default()
            },
        ];
        for cfg in configs {
            let mut b = CostmapBuilder::new(cfg).unwrap();
            let s = cfg.pixels();
            let mut img = vec![0u8; s * s];
            for trial in 0..200 {
                let n = 1 + rng.random_range(0..720);
                let inc = 2.0 * std::f32::consts::PI / n as f32;
                let angle_min = rng.random_range(-3.2f32..0.0);
                let ranges: Vec<f32> = (0..n)
                    .map(|_| match rng.random_range(0..20) {
                        0 => f32::NAN,
                        1 => f32::INFINITY,
                        2 => -1.0,
                        _ => rng.random_range(0.0f32..5.0),
                    })
                    .collect();
                b.build(&ranges, angle_min, inc, &mut img);
                let want = build_by_stamping(&cfg, &ranges, angle_min, inc);
                assert_eq!(img, want, "trial {trial}");
            }
        }
    }
}
