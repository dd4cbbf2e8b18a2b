//! Maps for the benchmarks: the built-in hospital read from the package's PGM.

use nav_core_engine::Grid;

/// Reads a binary PGM (P5) in map_server trinary semantics with default thresholds
/// (dark = occupied); image row 0 is the top of the map, so rows are flipped.
pub fn grid_from_pgm(bytes: &[u8], resolution: f32) -> Option<Grid> {
    let mut fields = Vec::new();
    let mut i = 0;
    while fields.len() < 4 && i < bytes.len() {
        while i < bytes.len() && bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        let s = i;
        while i < bytes.len() && !bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        fields.push(std::str::from_utf8(&bytes[s..i]).ok()?.to_string());
    }
    if fields.first()? != "P5" {
        return None;
    }
    let (w, h): (usize, usize) = (fields[1].parse().ok()?, fields[2].parse().ok()?);
    let data = &bytes[i + 1..];
    if data.len() < w * h {
        return None;
    }
    let mut obs = vec![false; w * h];
    for r in 0..h {
        for c in 0..w {
            let p = (255.0 - data[r * w + c] as f32) / 255.0;
            obs[(h - 1 - r) * w + c] = p > 0.196; // occupied or unknown
        }
    }
    Grid::new(w, h, resolution, [0.0, 0.0], obs).ok()
}

/// The built-in hospital (from the package data in the repository).
pub fn hospital() -> Grid {
    let bytes = include_bytes!("../../../../python/nav_core/data/hospital.pgm");
    grid_from_pgm(bytes, 0.05).expect("hospital.pgm is a valid P5 image")
}
