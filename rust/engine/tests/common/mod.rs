//! Helpers shared by the integration tests (each test file is its own crate: `mod common;`).
use std::sync::Arc;

use nav_core_engine::{Grid, StaticMap, WorldConfig};

/// A 20 x 6 m room with a wall all round (0.1 m cells), places at both ends and mid-sides.
pub fn room() -> Arc<StaticMap> {
    let (w, h) = (200, 60);
    let mut obs = vec![false; w * h];
    for r in 0..h {
        for c in 0..w {
            obs[r * w + c] = r < 2 || c < 2 || r >= h - 2 || c >= w - 2;
        }
    }
    let grid = Grid::new(w, h, 0.1, [0.0, 0.0], obs).unwrap();
    let places = vec![[2.0, 3.0], [18.0, 3.0], [10.0, 1.5], [10.0, 4.5]];
    Arc::new(StaticMap::new(grid, places, &WorldConfig::default()).unwrap())
}
