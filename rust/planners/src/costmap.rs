//! Read-only view of the robot-frame costmap image (see `docs/conventions.md`).

use crate::error::PlannerError;

/// costmap_2d value of a cell holding an obstacle (a lidar hit).
pub const LETHAL: u8 = 254;
/// costmap_2d value of a cell whose centre lies within the robot radius of a lethal cell.
pub const INSCRIBED: u8 = 253;

/// A square, robot-centred, heading-up costmap image borrowed from the caller.
///
/// Row 0 is the far front, column 0 is the robot's left. Pixel `(row, col)` has its centre at
/// `x = (S/2 - row - 0.5) * res`, `y = (S/2 - col - 0.5) * res` in the robot frame (x forward,
/// y left). Values follow ROS costmap_2d: [`LETHAL`] 254, [`INSCRIBED`] 253, then decaying to 0.
#[derive(Debug, Clone, Copy)]
pub struct CostmapView<'a> {
    /// Row-major `size * size` cell values.
    pub data: &'a [u8],
    /// Side length S \[cells\].
    pub size: usize,
    /// Cell side \[m/cell\].
    pub resolution: f32,
}

impl<'a> CostmapView<'a> {
    /// Builds a view and checks it ([`CostmapView::validate`]).
    pub fn new(data: &'a [u8], size: usize, resolution: f32) -> Result<Self, PlannerError> {
        let view = Self {
            data,
            size,
            resolution,
        };
        view.validate()?;
        Ok(view)
    }

    /// Checks that the data is a non-empty square image with a positive finite resolution.
    pub fn validate(&self) -> Result<(), PlannerError> {
        if self.size == 0 {
            return Err(PlannerError::CostmapEmpty);
        }
        let expected = self.size.saturating_mul(self.size);
        if self.data.len() != expected {
            return Err(PlannerError::CostmapShape {
                len: self.data.len(),
                size: self.size,
                expected,
            });
        }
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return Err(PlannerError::CostmapResolution(self.resolution));
        }
        Ok(())
    }

    /// Half the side length \[m\]: the map covers `|x|, |y| <= half_extent()`.
    pub fn half_extent(&self) -> f32 {
        0.5 * self.size as f32 * self.resolution
    }

    /// Whether a robot-frame point lies on the map.
    pub fn contains(&self, p: [f32; 2]) -> bool {
        self.cell_index(p).is_some()
    }

    /// Row-major index of the cell holding robot-frame point `p` \[m\], `None` off the map.
    #[inline]
    pub fn cell_index(&self, p: [f32; 2]) -> Option<usize> {
        self.cell_of(p).map(|(r, c)| r * self.size + c)
    }

    /// `(row, col)` of the cell holding robot-frame point `p` \[m\], `None` off the map.
    #[inline]
    pub fn cell_of(&self, p: [f32; 2]) -> Option<(usize, usize)> {
        let half = 0.5 * self.size as f32;
        let inv_res = 1.0 / self.resolution;
        let r = half - p[0] * inv_res;
        let c = half - p[1] * inv_res;
        // `r >= 0.0` is false for NaN, so NaN points are off the map.
        let s = self.size as f32;
        if r >= 0.0 && r < s && c >= 0.0 && c < s {
            Some((
                (r as usize).min(self.size - 1),
                (c as usize).min(self.size - 1),
            ))
        } else {
            None
        }
    }

    /// Cost of the cell holding robot-frame point `p` \[m\], `None` off the map.
    #[inline]
    pub fn cost_at(&self, p: [f32; 2]) -> Option<u8> {
        self.cell_index(p).map(|i| self.data[i])
    }

    /// Robot-frame centre \[m\] of cell `(row, col)`.
    pub fn cell_center(&self, row: usize, col: usize) -> [f32; 2] {
        let half = 0.5 * self.size as f32;
        [
            (half - row as f32 - 0.5) * self.resolution,
            (half - col as f32 - 0.5) * self.resolution,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_centres_round_trip_through_cell_index() {
        let data = vec![0u8; 60 * 60];
        let map = CostmapView::new(&data, 60, 0.1).unwrap();
        for (row, col) in [(0, 0), (29, 30), (59, 59), (10, 47)] {
            assert_eq!(
                map.cell_index(map.cell_center(row, col)),
                Some(row * 60 + col)
            );
        }
        // Far front-left corner is row 0, col 0; the robot's right-behind is the last cell.
        assert_eq!(map.cell_index([2.95, 2.95]), Some(0));
        assert_eq!(map.cell_index([-2.95, -2.95]), Some(60 * 60 - 1));
        assert_eq!(map.cell_index([3.01, 0.0]), None);
        assert_eq!(map.cell_index([0.0, -3.01]), None);
        assert_eq!(map.cell_index([f32::NAN, 0.0]), None);
    }

    #[test]
    fn bad_views_are_rejected_with_the_reason() {
        let data = vec![0u8; 10];
        assert!(matches!(
            CostmapView::new(&data, 3, 0.1),
            Err(PlannerError::CostmapShape { expected: 9, .. })
        ));
        assert!(matches!(
            CostmapView::new(&data[..9], 3, 0.0),
            Err(PlannerError::CostmapResolution(_))
        ));
        assert!(matches!(
            CostmapView::new(&[], 0, 0.1),
            Err(PlannerError::CostmapEmpty)
        ));
        let msg = CostmapView::new(&data, 3, 0.1).unwrap_err().to_string();
        assert!(msg.contains("size * size = 9"), "{msg}");
    }
}
