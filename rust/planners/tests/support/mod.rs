//! Costmaps for tests and benchmarks, built independently of the crate (costmap_2d inflation
//! by brute force over the lethal cells).
#![allow(dead_code)]

/// costmap_2d's default `cost_scaling_factor` [1/m].
pub const COST_SCALING: f32 = 10.0;
/// Robot radius [m] (inscribed radius).
pub const ROBOT_RADIUS: f32 = 0.25;
/// Inflation radius [m].
pub const INFLATION_RADIUS: f32 = 0.5;

/// A square robot-frame grid of lethal cells.
#[derive(Debug, Clone)]
pub struct Grid {
    pub size: usize,
    pub res: f32,
    pub lethal: Vec<bool>,
}

impl Grid {
    pub fn new(size: usize, res: f32) -> Self {
        Self {
            size,
            res,
            lethal: vec![false; size * size],
        }
    }

    /// Robot-frame centre of cell (row, col), from docs/conventions.md.
    pub fn centre(&self, row: usize, col: usize) -> [f32; 2] {
        let h = self.size as f32 / 2.0;
        [
            (h - row as f32 - 0.5) * self.res,
            (h - col as f32 - 0.5) * self.res,
        ]
    }

    /// (row, col) holding robot-frame point p, if on the map.
    pub fn cell(&self, p: [f32; 2]) -> Option<(usize, usize)> {
        let h = self.size as f32 / 2.0;
        let row = (h - p[0] / self.res).floor();
        let col = (h - p[1] / self.res).floor();
        let s = self.size as f32;
        (row >= 0.0 && row < s && col >= 0.0 && col < s).then_some((row as usize, col as usize))
    }

    /// Marks the cell holding p lethal.
    pub fn hit(&mut self, p: [f32; 2]) {
        if let Some((r, c)) = self.cell(p) {
            self.lethal[r * self.size + c] = true;
        }
    }

    /// Marks every cell whose centre lies within `radius` of `c` lethal (a filled blob).
    pub fn disc(&mut self, c: [f32; 2], radius: f32) {
        for row in 0..self.size {
            for col in 0..self.size {
                let p = self.centre(row, col);
                if (p[0] - c[0]).hypot(p[1] - c[1]) <= radius {
                    self.lethal[row * self.size + col] = true;
                }
            }
        }
    }

    /// Lidar-like hits along the segment a-b, one every half cell.
    pub fn wall(&mut self, a: [f32; 2], b: [f32; 2]) {
        let n = (((b[0] - a[0]).hypot(b[1] - a[1])) / (0.5 * self.res)).ceil() as usize + 1;
        for i in 0..=n {
            let t = i as f32 / n as f32;
            self.hit([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }

    /// Lidar-like hits on a circle of `radius` around `c`.
    pub fn ring(&mut self, c: [f32; 2], radius: f32) {
        let n = (2.0 * std::f32::consts::PI * radius / (0.5 * self.res)).ceil() as usize + 4;
        for i in 0..n {
            let a = i as f32 / n as f32 * 2.0 * std::f32::consts::PI;
            self.hit([c[0] + radius * a.cos(), c[1] + radius * a.sin()]);
        }
    }

    /// costmap_2d values: 254 lethal, 253 within the robot radius, exponential decay to 0 at
    /// the inflation radius.
    pub fn inflate(&self) -> Vec<u8> {
        let lethal: Vec<[f32; 2]> = (0..self.size * self.size)
            .filter(|&i| self.lethal[i])
            .map(|i| self.centre(i / self.size, i % self.size))
            .collect();
        let mut out = vec![0u8; self.size * self.size];
        for row in 0..self.size {
            for col in 0..self.size {
                let i = row * self.size + col;
                if self.lethal[i] {
                    out[i] = 254;
                    continue;
                }
                let p = self.centre(row, col);
                let d = lethal
                    .iter()
                    .map(|q| (p[0] - q[0]).hypot(p[1] - q[1]))
                    .fold(f32::INFINITY, f32::min);
                out[i] = if d <= ROBOT_RADIUS {
                    253
                } else if d <= INFLATION_RADIUS {
                    (252.0 * (-COST_SCALING * (d - ROBOT_RADIUS)).exp()) as u8
                } else {
                    0
                };
            }
        }
        out
    }

    /// Cost at p from an inflated image, with this module's own lookup.
    pub fn cost(&self, data: &[u8], p: [f32; 2]) -> Option<u8> {
        self.cell(p).map(|(r, c)| data[r * self.size + c])
    }
}

/// The benchmark scene: a 2 m wide corridor that bends left, two people in it, and a curved
/// path down its middle (60 x 60 at 0.1 m, the default costmap).
pub fn corridor_scene() -> (Grid, Vec<u8>, Vec<[f32; 2]>) {
    let mut g = Grid::new(60, 0.1);
    // Corridor walls y = ±1.0 up to x = 1.5, then bending left by 30°.
    let bend = 30f32.to_radians();
    let (c, s) = (bend.cos(), bend.sin());
    g.wall([-3.0, 1.0], [1.5, 1.0]);
    g.wall([1.5, 1.0], [1.5 + 3.0 * c, 1.0 + 3.0 * s]);
    g.wall([-3.0, -1.0], [1.5, -1.0]);
    g.wall([1.5, -1.0], [1.5 + 3.0 * c, -1.0 + 3.0 * s]);
    // Two people (lidar sees their fronts as arcs; we mark the full ring).
    g.ring([1.2, -0.45], 0.2);
    g.ring([2.4, 0.9], 0.2);
    let data = g.inflate();
    let mut path = Vec::new();
    for i in 0..=60 {
        let d = i as f32 * 0.1;
        // Down the middle, a small swerve around the first person, then along the bend.
        let p = if d <= 1.5 {
            [d, 0.25 * (std::f32::consts::PI * d / 1.5).sin()]
        } else {
            [1.5 + (d - 1.5) * c, (d - 1.5) * s]
        };
        path.push(p);
    }
    (g, data, path)
}

/// One DWA decision recorded inside the hospital env (`benchmarks/record_dwa_scenes.py`).
#[derive(Debug, Clone)]
pub struct Scene {
    pub velocity: [f32; 2],
    pub goal: [f32; 2],
    pub path: Vec<[f32; 2]>,
    pub costmap: Vec<u8>,
}

/// The recorded scenes and the costmap (size, resolution) they share.
pub fn recorded_scenes() -> (Vec<Scene>, usize, f32) {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../benchmarks/data/dwa_scenes.bin"
    );
    let bytes = std::fs::read(file).unwrap_or_else(|e| panic!("reading {file}: {e}"));
    assert_eq!(&bytes[..8], b"DWASCN01", "{file}: not a DWA scene file");
    let mut at = 8;
    let mut take = |n: usize| {
        let s = &bytes[at..at + n];
        at += n;
        s
    };
    let u32_of = |b: &[u8]| u32::from_le_bytes(b.try_into().unwrap());
    let f32s = |b: &[u8]| -> Vec<f32> {
        b.chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    let n = u32_of(take(4)) as usize;
    let size = u32_of(take(4)) as usize;
    let res = f32s(take(4))[0];
    let scenes = (0..n)
        .map(|_| {
            let n_path = u32_of(take(4)) as usize;
            let head = f32s(take(16));
            let path = f32s(take(8 * n_path))
                .chunks_exact(2)
                .map(|p| [p[0], p[1]])
                .collect();
            Scene {
                velocity: [head[0], head[1]],
                goal: [head[2], head[3]],
                path,
                costmap: take(size * size).to_vec(),
            }
        })
        .collect();
    (scenes, size, res)
}
