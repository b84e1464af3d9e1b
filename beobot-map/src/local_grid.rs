//! The robot-centric local grid map of dissertation 5.2.2 and 5.2.2.2.
//!
//! 64 × 64 cells of 15 cm by default (9.6 m square), with the robot at the horizontal center
//! three quarters of the way down (7.2 m look-ahead). The map is robot-centric in position and
//! allocentric in heading (aligned with the road): rows shift as the robot advances and the
//! content is rotated once a turn completes. A one-cell ring around the map holds goals that lie
//! outside it; the default goal is straight ahead in that ring (column 32, row −1).
//!
//! Frames: the *robot frame* has `x` forward and `y` to the left, in meters. In the grid, column
//! numbers grow to the robot's right and row numbers grow backwards (row 0 is the far edge).
//! The robot sits at the center of cell [`LocalGrid::robot_cell`].

use crate::blur::{BlurParams, blurred};
use crate::grid::{
    GridError, LaserScan, OccupancyGrid, UNKNOWN, check_sensor_pose, for_each_beam, trace_ray,
};
use nalgebra::{Isometry2, Point2, Rotation2};

/// Geometry of a local grid (dissertation 5.2.2). The limits of
/// [`OccupancyGrid::new`] apply (at most [`MAX_CELLS`](crate::grid::MAX_CELLS) cells,
/// resolution in [1 µm, 1000 km]).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct LocalGridParams {
    /// Columns (5.2.2: 64).
    pub width: usize,
    /// Rows (5.2.2: 64).
    pub height: usize,
    /// Cell side in meters (5.2.2: 0.15).
    pub resolution: f32,
    /// Robot column as a fraction of the width (5.2.2: 0.5, the horizontal center).
    pub robot_col_ratio: f32,
    /// Robot row as a fraction of the height (5.2.2: 0.75, three quarters down).
    pub robot_row_ratio: f32,
}

impl Default for LocalGridParams {
    fn default() -> Self {
        Self {
            width: 64,
            height: 64,
            resolution: 0.15,
            robot_col_ratio: 0.5,
            robot_row_ratio: 0.75,
        }
    }
}

/// A cell index that may lie in the one-cell border ring (−1 ..= width, −1 ..= height).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RingCell {
    /// Column, −1 ..= width.
    pub col: i32,
    /// Row, −1 ..= height.
    pub row: i32,
}

/// The discrete local map D with its robot-centric geometry. Deserialisation (feature
/// `serde`) validates the robot cell and the pending advance.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "LocalGridData"))]
pub struct LocalGrid {
    discrete: OccupancyGrid,
    robot_col: usize,
    robot_row: usize,
    /// Forward travel not yet turned into a whole-row shift, meters.
    pending_advance: f32,
}

/// The serialised fields of a [`LocalGrid`], validated into one on load.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct LocalGridData {
    discrete: OccupancyGrid,
    robot_col: usize,
    robot_row: usize,
    pending_advance: f32,
}

#[cfg(feature = "serde")]
impl TryFrom<LocalGridData> for LocalGrid {
    type Error = GridError;

    fn try_from(d: LocalGridData) -> Result<Self, GridError> {
        let (w, h) = (d.discrete.width(), d.discrete.height());
        crate::grid::in_range("robot_col", d.robot_col as f64, 0.0, (w - 1) as f64)?;
        crate::grid::in_range("robot_row", d.robot_row as f64, 0.0, (h - 1) as f64)?;
        let res = f64::from(d.discrete.resolution());
        crate::grid::in_range("pending_advance", f64::from(d.pending_advance), -res, res)?;
        Ok(Self {
            discrete: d.discrete,
            robot_col: d.robot_col,
            robot_row: d.robot_row,
            pending_advance: d.pending_advance,
        })
    }
}

impl LocalGrid {
    /// An all-unknown local grid.
    ///
    /// # Errors
    /// [`GridError::ZeroSize`], [`GridError::TooLarge`], [`GridError::BadResolution`], or
    /// [`GridError::NonFinite`] for a ratio outside `[0, 1)`.
    ///
    /// ```
    /// use beobot_map::local_grid::{LocalGrid, LocalGridParams};
    /// let g = LocalGrid::new(&LocalGridParams::default())?;
    /// assert_eq!(g.robot_cell(), (32, 48));
    /// # Ok::<(), beobot_map::grid::GridError>(())
    /// ```
    pub fn new(params: &LocalGridParams) -> Result<Self, GridError> {
        let ratio_ok = |r: f32| r.is_finite() && (0.0..1.0).contains(&r);
        if !ratio_ok(params.robot_col_ratio) || !ratio_ok(params.robot_row_ratio) {
            return Err(GridError::NonFinite("robot ratio in [0, 1)"));
        }
        let discrete = OccupancyGrid::new(
            params.width,
            params.height,
            params.resolution,
            Point2::origin(),
        )?;
        // In f64 and clamped: a ratio just below 1 must not round to the cell past the edge.
        let cell = |ratio: f32, n: usize| ((f64::from(ratio) * n as f64) as usize).min(n - 1);
        Ok(Self {
            robot_col: cell(params.robot_col_ratio, params.width),
            robot_row: cell(params.robot_row_ratio, params.height),
            discrete,
            pending_advance: 0.0,
        })
    }

    /// The discrete map D (−1 unknown, 0 free, 1 occupied), indexed `(col, row)`.
    #[must_use]
    pub fn discrete(&self) -> &OccupancyGrid {
        &self.discrete
    }

    /// Mutable access to D, for callers that draw obstacles themselves.
    pub fn discrete_mut(&mut self) -> &mut OccupancyGrid {
        &mut self.discrete
    }

    /// The blurred map B of eq. 5.8.
    ///
    /// # Errors
    /// As [`crate::blur::blurred`].
    pub fn blurred(&self, params: &BlurParams) -> Result<OccupancyGrid, GridError> {
        blurred(&self.discrete, params)
    }

    /// `(col, row)` of the robot's cell.
    #[must_use]
    pub fn robot_cell(&self) -> (usize, usize) {
        (self.robot_col, self.robot_row)
    }

    /// Columns.
    #[must_use]
    pub fn width(&self) -> usize {
        self.discrete.width()
    }

    /// Rows.
    #[must_use]
    pub fn height(&self) -> usize {
        self.discrete.height()
    }

    /// Cell side, meters.
    #[must_use]
    pub fn resolution(&self) -> f32 {
        self.discrete.resolution()
    }

    /// Robot-frame point (meters) → continuous cell coordinates (cell `(c, r)` spans
    /// `[c, c+1) × [r, r+1)`).
    #[must_use]
    pub fn cell_coords_of(&self, p: Point2<f32>) -> Point2<f32> {
        let res = self.resolution();
        Point2::new(
            self.robot_col as f32 + 0.5 - p.y / res,
            self.robot_row as f32 + 0.5 - p.x / res,
        )
    }

    /// Robot-frame position (meters) of the center of a cell (ring cells included).
    ///
    /// ```
    /// use beobot_map::local_grid::{LocalGrid, LocalGridParams};
    /// let g = LocalGrid::new(&LocalGridParams::default())?;
    /// let p = g.cell_center(32, -1);
    /// assert!((p.x - 7.35).abs() < 1e-5 && p.y == 0.0); // 49 rows ahead
    /// # Ok::<(), beobot_map::grid::GridError>(())
    /// ```
    #[must_use]
    pub fn cell_center(&self, col: i32, row: i32) -> Point2<f32> {
        let res = self.resolution();
        // i64: no overflow for any i32 index.
        Point2::new(
            (self.robot_row as i64 - i64::from(row)) as f32 * res,
            (self.robot_col as i64 - i64::from(col)) as f32 * res,
        )
    }

    /// The in-map cell containing a robot-frame point, `None` outside.
    #[must_use]
    pub fn cell_of(&self, p: Point2<f32>) -> Option<(usize, usize)> {
        let c = self.cell_coords_of(p);
        crate::grid::cell_index(c.x, self.width()).zip(crate::grid::cell_index(c.y, self.height()))
    }

    /// Ray-traces one scan from a sensor at `sensor_pose` (sensor → robot frame): cells a beam
    /// crosses become free, the end cell of a returning beam occupied, and a no-return beam
    /// clears up to the scan's `max_range` (5.2.2.2). Observed values overwrite old ones.
    ///
    /// # Errors
    /// [`GridError::ScanLength`], [`GridError::NonFinite`], [`GridError::OutOfRange`] (as
    /// [`OccupancyGrid::visit_scan`]).
    ///
    /// ```
    /// use beobot_map::grid::{LaserScan, FREE, OCCUPIED};
    /// use beobot_map::local_grid::{LocalGrid, LocalGridParams};
    /// use nalgebra::Isometry2;
    /// let mut g = LocalGrid::new(&LocalGridParams::default())?;
    /// // One beam straight ahead hitting something 1.5 m (10 cells) away.
    /// let scan = LaserScan::evenly_spaced(vec![1.5], 0.0, 0.0, 0.03, 30.0);
    /// g.update_from_scan(&scan, &Isometry2::identity())?;
    /// assert_eq!(g.discrete().get(32, 38), Some(OCCUPIED));
    /// assert_eq!(g.discrete().get(32, 40), Some(FREE));
    /// # Ok::<(), beobot_map::grid::GridError>(())
    /// ```
    pub fn update_from_scan(
        &mut self,
        scan: &LaserScan,
        sensor_pose: &Isometry2<f32>,
    ) -> Result<(), GridError> {
        scan.validate()?;
        check_sensor_pose(sensor_pose)?;
        let t = sensor_pose.translation.vector;
        let from = self.cell_coords_of(Point2::new(t.x, t.y));
        let (w, h) = (self.width(), self.height());
        let mut cells = std::mem::take(self.discrete.cells_mut_vec());
        for_each_beam(scan, sensor_pose, |end, hit| {
            trace_ray(w, h, from, self.cell_coords_of(end), hit, &mut |i, v| {
                cells[i] = v;
            });
        });
        *self.discrete.cells_mut_vec() = cells;
        Ok(())
    }

    /// Records forward travel (meters, negative = backwards). Whole rows are shifted toward the
    /// robot's rear as they accumulate; the rows entering at the far edge are unknown. Returns
    /// the number of rows shifted (signed, saturated to `i32`). Any finite distance is handled
    /// in time bounded by the grid size; a move of a whole map height or more leaves every
    /// cell unknown.
    ///
    /// # Errors
    /// [`GridError::NonFinite`] for a NaN or infinite distance (nothing changes).
    ///
    /// ```
    /// use beobot_map::grid::{OCCUPIED, UNKNOWN};
    /// use beobot_map::local_grid::{LocalGrid, LocalGridParams};
    /// let mut g = LocalGrid::new(&LocalGridParams::default())?;
    /// g.discrete_mut().set(10, 5, OCCUPIED);
    /// assert_eq!(g.advance(0.1)?, 0); // less than one 15 cm row
    /// assert_eq!(g.advance(0.25)?, 2); // 0.35 m in all
    /// assert_eq!(g.discrete().get(10, 7), Some(OCCUPIED));
    /// assert_eq!(g.discrete().get(10, 0), Some(UNKNOWN));
    /// # Ok::<(), beobot_map::grid::GridError>(())
    /// ```
    pub fn advance(&mut self, meters: f32) -> Result<i32, GridError> {
        if !meters.is_finite() {
            return Err(GridError::NonFinite("advance distance"));
        }
        // f64 and an exact remainder: a huge move must not leave a huge or NaN remainder.
        let res = f64::from(self.resolution());
        let total = f64::from(self.pending_advance) + f64::from(meters);
        let rest = total % res;
        let rows = ((total - rest) / res).round();
        self.pending_advance = rest as f32;
        let rows = rows as i64;
        let (w, h) = (self.width(), self.height() as i64);
        let cells = self.discrete.cells_mut();
        if rows.unsigned_abs() >= h as u64 {
            cells.fill(UNKNOWN);
        } else if rows > 0 {
            let k = rows as usize * w;
            cells.copy_within(..cells.len() - k, k);
            cells[..k].fill(UNKNOWN);
        } else if rows < 0 {
            let k = (-rows) as usize * w;
            let n = cells.len();
            cells.copy_within(k.., 0);
            cells[n - k..].fill(UNKNOWN);
        }
        Ok(rows.clamp(i32::MIN as i64, i32::MAX as i64) as i32)
    }

    /// Re-aligns the map after the robot turned by `angle` radians (counter-clockwise
    /// positive) in place: content rotates by `−angle` about the robot, by nearest-neighbour
    /// resampling; cells that come from outside the map become unknown (5.2.2.3: "the map is
    /// rotated after a turn").
    ///
    /// # Errors
    /// [`GridError::NonFinite`] for a NaN or infinite angle (nothing changes).
    pub fn rotate(&mut self, angle: f32) -> Result<(), GridError> {
        if !angle.is_finite() {
            return Err(GridError::NonFinite("rotation angle"));
        }
        if angle == 0.0 {
            return Ok(());
        }
        let rot = Rotation2::new(angle);
        let m = rot.matrix();
        let (m00, m01, m10, m11) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
        let (w, h) = (self.width(), self.height());
        let res = self.resolution();
        let (rc, rr) = (self.robot_col as f32 + 0.5, self.robot_row as f32 + 0.5);
        // A point now at p was at rot * p before the turn. Written out as the products
        // `rot * p` sums (m00 x + m01 y, m10 x + m11 y), each product computed once per
        // row or column, and the cell look-up of `cell_of`: the same floats, cell for cell.
        let centers = |n: usize, robot: usize| -> Vec<f32> {
            (0..n)
                .map(|i| (robot as i64 - i as i64) as f32 * res)
                .collect()
        };
        let xs = centers(h, self.robot_row);
        let ys = centers(w, self.robot_col);
        let (y0, y1): (Vec<f32>, Vec<f32>) = ys.iter().map(|&y| (m01 * y, m11 * y)).unzip();
        let old = self.discrete.cells().to_vec();
        let cells = self.discrete.cells_mut();
        for (row, &x) in xs.iter().enumerate() {
            let (x0, x1) = (m00 * x, m10 * x);
            let out = &mut cells[row * w..(row + 1) * w];
            for ((cell, &a), &b) in out.iter_mut().zip(&y0).zip(&y1) {
                let (sx, sy) = (x0 + a, x1 + b);
                let src = crate::grid::cell_index(rc - sy / res, w)
                    .zip(crate::grid::cell_index(rr - sx / res, h));
                *cell = src.map_or(UNKNOWN, |(c, r)| old[r * w + c]);
            }
        }
        Ok(())
    }

    /// The ring cell where a goal at `angle` radians from straight ahead (counter-clockwise
    /// positive) leaves the map: the intermediate goal of 5.2.2.3. `angle = 0` gives the
    /// default goal straight ahead, `(robot column, −1)`; a NaN or infinite angle is taken
    /// as 0 (straight ahead).
    ///
    /// ```
    /// use beobot_map::local_grid::{LocalGrid, LocalGridParams, RingCell};
    /// let g = LocalGrid::new(&LocalGridParams::default())?;
    /// assert_eq!(g.border_goal(0.0), RingCell { col: 32, row: -1 });
    /// assert_eq!(g.border_goal(std::f32::consts::FRAC_PI_2), RingCell { col: -1, row: 48 });
    /// # Ok::<(), beobot_map::grid::GridError>(())
    /// ```
    #[must_use]
    pub fn border_goal(&self, angle: f32) -> RingCell {
        let angle = if angle.is_finite() { angle } else { 0.0 };
        let (w, h) = (self.width() as f32, self.height() as f32);
        let o = Point2::new(self.robot_col as f32 + 0.5, self.robot_row as f32 + 0.5);
        // Robot-frame direction (cos, sin) → cell-coordinate direction (−sin, −cos).
        let (dx, dy) = (-angle.sin(), -angle.cos());
        let reach = |d: f32, o: f32, n: f32| -> f32 {
            if d > 1e-6 {
                (n + 0.5 - o) / d
            } else if d < -1e-6 {
                (-0.5 - o) / d
            } else {
                f32::INFINITY
            }
        };
        let t = reach(dx, o.x, w).min(reach(dy, o.y, h));
        let (px, py) = (o.x + t * dx, o.y + t * dy);
        RingCell {
            col: ((px - 0.5).round() as i32).clamp(-1, w as i32),
            row: ((py - 0.5).round() as i32).clamp(-1, h as i32),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{FREE, OCCUPIED};

    #[test]
    fn max_range_reading_marks_free_only() {
        let mut g = LocalGrid::new(&LocalGridParams::default()).unwrap();
        let scan = LaserScan::evenly_spaced(vec![4.0], 0.0, 0.0, 0.03, 4.0);
        g.update_from_scan(&scan, &Isometry2::identity()).unwrap();
        assert!(g.discrete().cells().iter().all(|&v| v != OCCUPIED));
        // 4 m / 0.15 m = 26.7 cells ahead are free.
        assert_eq!(g.discrete().get(32, 48 - 26), Some(FREE));
        assert_eq!(g.discrete().get(32, 48 - 28), Some(UNKNOWN));
    }

    #[test]
    fn beam_to_the_left_goes_to_lower_columns() {
        let mut g = LocalGrid::new(&LocalGridParams::default()).unwrap();
        let scan =
            LaserScan::evenly_spaced(vec![0.9], std::f32::consts::FRAC_PI_2, 0.0, 0.03, 30.0);
        g.update_from_scan(&scan, &Isometry2::identity()).unwrap();
        assert_eq!(g.discrete().get(32 - 6, 48), Some(OCCUPIED));
    }

    #[test]
    fn rotation_by_quarter_turn_moves_obstacle() {
        let mut g = LocalGrid::new(&LocalGridParams::default()).unwrap();
        // Obstacle 1.5 m ahead; the robot turns left 90 degrees: it is now 1.5 m to the right.
        g.discrete_mut().set(32, 38, OCCUPIED);
        g.rotate(std::f32::consts::FRAC_PI_2).unwrap();
        assert_eq!(g.discrete().get(42, 48), Some(OCCUPIED));
        assert_eq!(g.discrete().get(32, 38), Some(UNKNOWN));
    }

    #[test]
    fn backward_advance_and_full_reset() {
        let mut g = LocalGrid::new(&LocalGridParams::default()).unwrap();
        g.discrete_mut().set(3, 10, OCCUPIED);
        assert_eq!(g.advance(-0.15).unwrap(), -1);
        assert_eq!(g.discrete().get(3, 9), Some(OCCUPIED));
        assert_eq!(g.discrete().get(3, 63), Some(UNKNOWN));
        assert_eq!(g.advance(100.0).unwrap(), 666);
        assert!(g.discrete().cells().iter().all(|&v| v == UNKNOWN));
        assert_eq!(
            g.advance(f32::NAN),
            Err(GridError::NonFinite("advance distance"))
        );
    }

    #[test]
    fn border_goal_diagonals() {
        let g = LocalGrid::new(&LocalGridParams::default()).unwrap();
        // 45 degrees right: column grows as fast as the row shrinks; row reaches -1 after
        // 49 steps but the column would hit 64 after 32: the right ring, 32 rows up.
        let c = g.border_goal(-std::f32::consts::FRAC_PI_4);
        assert_eq!(c, RingCell { col: 64, row: 16 });
        let back = g.border_goal(std::f32::consts::PI);
        assert_eq!(back, RingCell { col: 32, row: 64 });
    }

    #[test]
    fn bad_ratio_is_an_error() {
        let p = LocalGridParams {
            robot_row_ratio: 1.0,
            ..LocalGridParams::default()
        };
        assert!(LocalGrid::new(&p).is_err());
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    /// The rotation as first written: `rot * p` and `cell_of` per cell.
    fn rotated_reference(g: &LocalGrid, angle: f32) -> Vec<f32> {
        let rot = Rotation2::new(angle);
        let mut out = g.discrete().clone();
        for row in 0..g.height() {
            for col in 0..g.width() {
                let src = rot * g.cell_center(col as i32, row as i32);
                let v = g
                    .cell_of(src)
                    .and_then(|(c, r)| g.discrete().get(c, r))
                    .unwrap_or(UNKNOWN);
                out.set(col, row, v);
            }
        }
        out.cells().to_vec()
    }

    proptest! {
        #[test]
        fn rotation_equals_the_per_cell_reference_bit_for_bit(
            angle in -7.0f32..7.0,
            w in 1usize..40,
            h in 1usize..40,
            values in proptest::collection::vec(-1.0f32..1.0, 1600),
        ) {
            let params = LocalGridParams { width: w, height: h, ..LocalGridParams::default() };
            let mut g = LocalGrid::new(&params).unwrap();
            for (c, v) in g.discrete_mut().cells_mut().iter_mut().zip(&values) {
                *c = *v;
            }
            let want = rotated_reference(&g, angle);
            g.rotate(angle).unwrap();
            let got: Vec<u32> = g.discrete().cells().iter().map(|v| v.to_bits()).collect();
            let want: Vec<u32> = want.iter().map(|v| v.to_bits()).collect();
            prop_assert_eq!(got, want);
        }

        #[test]
        fn cell_center_round_trips(col in 0i32..64, row in 0i32..64) {
            let g = LocalGrid::new(&LocalGridParams::default()).unwrap();
            prop_assert_eq!(g.cell_of(g.cell_center(col, row)), Some((col as usize, row as usize)));
        }

        #[test]
        fn border_goal_is_on_the_ring(angle in -10.0f32..10.0) {
            let g = LocalGrid::new(&LocalGridParams::default()).unwrap();
            let c = g.border_goal(angle);
            let on_ring = c.col == -1 || c.row == -1 || c.col == 64 || c.row == 64;
            prop_assert!(on_ring, "{:?}", c);
        }

        #[test]
        fn advance_then_back_keeps_surviving_rows(rows in 1i32..20) {
            let mut g = LocalGrid::new(&LocalGridParams::default()).unwrap();
            for r in 0..64 { g.discrete_mut().set(5, r, crate::grid::OCCUPIED); }
            // Offsets keep the totals away from row boundaries (float truncation).
            prop_assert_eq!(g.advance(rows as f32 * 0.15 + 0.07).unwrap(), rows);
            prop_assert_eq!(g.advance(-(rows as f32 * 0.15 + 0.14)).unwrap(), -rows);
            for r in 0..(64 - rows as usize) {
                prop_assert_eq!(g.discrete().get(5, r), Some(crate::grid::OCCUPIED));
            }
        }
    }
}
