//! Occupancy grids of any size, with cell ↔ meter conversion and laser ray tracing
//! (dissertation 5.2.2.2).
//!
//! Cell values follow the dissertation: [`UNKNOWN`] = −1, [`FREE`] = 0, [`OCCUPIED`] = 1, and
//! anything in between is a partial occupancy (the blurred map B of eq. 5.8 lives in the same
//! type).
//!
//! Coordinates: cell `(col, row)` covers the metric square
//! `[origin.x + col·res, origin.x + (col+1)·res) × [origin.y + row·res, origin.y + (row+1)·res)`,
//! so `x` grows with the column and `y` with the row. Continuous *cell coordinates* (used by the
//! ray tracer) measure the same thing in cells: the center of cell `(c, r)` is `(c + 0.5, r + 0.5)`.

use nalgebra::{Isometry2, Point2};

/// Most cells a grid may have: 2²⁷ = 134 217 728 (512 MiB of `f32`). Every constructor checks
/// `width × height` against it (with checked arithmetic) before allocating.
pub const MAX_CELLS: usize = 1 << 27;
/// Smallest accepted resolution, meters per cell (1 µm).
pub const MIN_RESOLUTION_M: f32 = 1e-6;
/// Largest accepted resolution, meters per cell (1000 km).
pub const MAX_RESOLUTION_M: f32 = 1e6;
/// Largest accepted absolute coordinate of a grid origin or sensor position, meters
/// (10 000 km), so that cell coordinates stay finite at every resolution.
pub const MAX_COORDINATE_M: f32 = 1e7;
/// Largest accepted scan range limit (`max_range`, `no_return_distance`), meters.
pub const MAX_RANGE_M: f32 = 1e6;

/// `width × height` if it is at least one cell and at most `max_cells`.
///
/// # Errors
/// [`GridError::ZeroSize`] or [`GridError::TooLarge`] (also when the product overflows).
pub fn checked_cells(width: usize, height: usize, max_cells: usize) -> Result<usize, GridError> {
    if width == 0 || height == 0 {
        return Err(GridError::ZeroSize { width, height });
    }
    width
        .checked_mul(height)
        .filter(|&n| n <= max_cells)
        .ok_or(GridError::TooLarge {
            width,
            height,
            max_cells,
        })
}

/// Value of a cell whose occupancy was never observed.
pub const UNKNOWN: f32 = -1.0;
/// Value of a cell observed free.
pub const FREE: f32 = 0.0;
/// Value of a cell observed occupied.
pub const OCCUPIED: f32 = 1.0;

/// Errors from building or querying grids.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GridError {
    /// Width or height is zero. Grids need at least one cell.
    #[error("grid size {width}x{height} has no cells")]
    ZeroSize {
        /// Columns asked for.
        width: usize,
        /// Rows asked for.
        height: usize,
    },
    /// The grid would have more than `max_cells` cells ([`MAX_CELLS`]), or `width × height`
    /// overflows.
    #[error("grid size {width}x{height} exceeds the limit of {max_cells} cells")]
    TooLarge {
        /// Columns asked for.
        width: usize,
        /// Rows asked for.
        height: usize,
        /// The limit.
        max_cells: usize,
    },
    /// The resolution is not a finite number of meters per cell in
    /// [[`MIN_RESOLUTION_M`], [`MAX_RESOLUTION_M`]].
    #[error("resolution {0} m/cell is not finite and within [1e-6, 1e6]")]
    BadResolution(f32),
    /// A parameter (origin, sensor position, scan limit, blur size, ...) lies outside its
    /// documented range.
    #[error("{name} = {value} is outside [{min}, {max}]")]
    OutOfRange {
        /// Which parameter.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
    },
    /// The cell vector's length is not `width * height`.
    #[error("expected {expected} cells, got {actual}")]
    CellCount {
        /// `width * height`.
        expected: usize,
        /// Length supplied.
        actual: usize,
    },
    /// A scan's `ranges` and `angles` have different lengths.
    #[error("scan has {ranges} ranges but {angles} angles")]
    ScanLength {
        /// Number of ranges.
        ranges: usize,
        /// Number of angles.
        angles: usize,
    },
    /// A pose, origin, cell value, distance, angle or scan parameter is NaN or infinite.
    #[error("non-finite {0}")]
    NonFinite(&'static str),
}

/// The cell index `floor(v)` of a continuous cell coordinate when it lies in `[0, n)`,
/// `None` otherwise (NaN included). For `v >= 0` truncation is the floor, so this needs no
/// call to `floorf` (a library call on the baseline x86-64 target, in every ray step).
#[inline]
pub(crate) fn cell_index(v: f32, n: usize) -> Option<usize> {
    if n <= 1 << 24 {
        // `n` is exact in f32, and `floor(v) < n` exactly when `v < n`; then `v < 2^24`
        // converts exactly through the cheap `i32` truncation.
        (v >= 0.0 && v < n as f32).then_some(v as i32 as usize)
    } else {
        // `as usize` saturates, so a huge `v` fails the bound as its floor would.
        (v >= 0.0 && (v as usize) < n).then_some(v as usize)
    }
}

/// `v.floor() as i64`, without the library call: truncation, one less for a negative
/// non-integer. Equal to it for every `f32`, NaN (0) and the saturating ends included.
#[inline]
pub(crate) fn floor_i64(v: f32) -> i64 {
    let t = v as i64;
    if (t as f32) > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// `Err(OutOfRange)` unless `min <= value <= max` (NaN fails).
pub(crate) fn in_range(
    name: &'static str,
    value: f64,
    min: f64,
    max: f64,
) -> Result<(), GridError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(GridError::OutOfRange {
            name,
            value,
            min,
            max,
        })
    }
}

/// One planar laser scan: beam `i` measured `ranges[i]` meters at `angles[i]` radians
/// (counter-clockwise from the sensor's forward axis).
///
/// A range that is not finite (NaN, ±∞: the sensor reported no valid echo) or at/above
/// `max_range` is a *no-return*: it marks free cells up to `no_return_distance` and no occupied
/// end cell. A finite range below `min_range` (negative ones included) is ignored, and so is a
/// beam whose angle is not finite.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LaserScan {
    /// Measured distances, meters.
    pub ranges: Vec<f32>,
    /// Beam directions in the sensor frame, radians.
    pub angles: Vec<f32>,
    /// Readings below this are ignored entirely, meters (the Beobot code ignores < 30 mm).
    pub min_range: f32,
    /// The sensor's maximum range, meters; a reading at or beyond it marks free cells only.
    pub max_range: f32,
    /// How far a no-return beam is traced as free, meters (the Beobot code treats invalid
    /// readings as 10 m). [`LaserScan::evenly_spaced`] sets it to `max_range`.
    pub no_return_distance: f32,
}

impl LaserScan {
    /// A scan whose `n` beams are spread evenly from `first_angle` in steps of `step`
    /// radians (the CARMEN and Hokuyo convention).
    ///
    /// ```
    /// use beobot_map::grid::LaserScan;
    /// let s = LaserScan::evenly_spaced(vec![1.0, 2.0, 3.0], -0.5, 0.5, 0.03, 30.0);
    /// assert_eq!(s.angles, vec![-0.5, 0.0, 0.5]);
    /// ```
    #[must_use]
    pub fn evenly_spaced(
        ranges: Vec<f32>,
        first_angle: f32,
        step: f32,
        min_range: f32,
        max_range: f32,
    ) -> Self {
        let angles = (0..ranges.len())
            .map(|i| first_angle + step * i as f32)
            .collect();
        Self {
            ranges,
            angles,
            min_range,
            max_range,
            no_return_distance: max_range,
        }
    }

    /// The same scan with another [`LaserScan::no_return_distance`].
    #[must_use]
    pub fn with_no_return_distance(mut self, meters: f32) -> Self {
        self.no_return_distance = meters;
        self
    }

    /// Checks lengths and the limits: finite, `0 <= min_range`, and `max_range` and
    /// `no_return_distance` in `[0, MAX_RANGE_M]`.
    ///
    /// # Errors
    /// [`GridError::ScanLength`], [`GridError::NonFinite`] or [`GridError::OutOfRange`].
    pub fn validate(&self) -> Result<(), GridError> {
        if self.ranges.len() != self.angles.len() {
            return Err(GridError::ScanLength {
                ranges: self.ranges.len(),
                angles: self.angles.len(),
            });
        }
        if !self.max_range.is_finite()
            || !self.min_range.is_finite()
            || !self.no_return_distance.is_finite()
        {
            return Err(GridError::NonFinite("scan range limit"));
        }
        let max = f64::from(MAX_RANGE_M);
        in_range("min_range", f64::from(self.min_range), 0.0, max)?;
        in_range("max_range", f64::from(self.max_range), 0.0, max)?;
        in_range(
            "no_return_distance",
            f64::from(self.no_return_distance),
            0.0,
            max,
        )
    }

    /// The end points of the beams that returned (valid ranges), in the sensor frame, meters.
    #[must_use]
    pub fn points(&self) -> Vec<Point2<f32>> {
        self.ranges
            .iter()
            .zip(&self.angles)
            .filter(|(r, a)| self.is_return(**r) && a.is_finite())
            .map(|(r, a)| Point2::new(r * a.cos(), r * a.sin()))
            .collect()
    }

    /// Whether a range is a real obstacle return.
    #[must_use]
    pub fn is_return(&self, range: f32) -> bool {
        range.is_finite() && range >= self.min_range && range < self.max_range
    }
}

/// A rectangular occupancy grid, row-major, values as in the module docs. Deserialisation
/// (feature `serde`) goes through [`OccupancyGrid::from_cells`], so a decoded grid is as
/// valid as a constructed one.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "GridData"))]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    resolution: f32,
    origin: Point2<f32>,
    cells: Vec<f32>,
}

/// The serialised fields of an [`OccupancyGrid`], validated into one on load.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct GridData {
    width: usize,
    height: usize,
    resolution: f32,
    origin: Point2<f32>,
    cells: Vec<f32>,
}

#[cfg(feature = "serde")]
impl TryFrom<GridData> for OccupancyGrid {
    type Error = GridError;

    fn try_from(d: GridData) -> Result<Self, GridError> {
        Self::from_cells(d.width, d.height, d.resolution, d.origin, d.cells)
    }
}

impl OccupancyGrid {
    /// A grid of `width × height` cells of `resolution` meters, all [`UNKNOWN`], whose cell
    /// `(0, 0)` starts at `origin` (meters).
    ///
    /// Limits: at most [`MAX_CELLS`] cells, resolution in
    /// [[`MIN_RESOLUTION_M`], [`MAX_RESOLUTION_M`]], origin coordinates within
    /// ±[`MAX_COORDINATE_M`]. Sizes are checked before anything is allocated.
    ///
    /// # Errors
    /// [`GridError::ZeroSize`], [`GridError::TooLarge`], [`GridError::BadResolution`],
    /// [`GridError::NonFinite`], [`GridError::OutOfRange`] (origin).
    ///
    /// ```
    /// use beobot_map::grid::{OccupancyGrid, UNKNOWN};
    /// use nalgebra::Point2;
    /// let g = OccupancyGrid::new(4, 3, 0.5, Point2::origin())?;
    /// assert_eq!((g.width(), g.height()), (4, 3));
    /// assert_eq!(g.get(3, 2), Some(UNKNOWN));
    /// assert_eq!(g.get(4, 0), None);
    /// # Ok::<(), beobot_map::grid::GridError>(())
    /// ```
    pub fn new(
        width: usize,
        height: usize,
        resolution: f32,
        origin: Point2<f32>,
    ) -> Result<Self, GridError> {
        let n = Self::check_geometry(width, height, resolution, origin)?;
        Ok(Self {
            width,
            height,
            resolution,
            origin,
            cells: vec![UNKNOWN; n],
        })
    }

    /// Checks everything but the cells; returns the cell count.
    fn check_geometry(
        width: usize,
        height: usize,
        resolution: f32,
        origin: Point2<f32>,
    ) -> Result<usize, GridError> {
        let n = checked_cells(width, height, MAX_CELLS)?;
        if !(resolution.is_finite() && (MIN_RESOLUTION_M..=MAX_RESOLUTION_M).contains(&resolution))
        {
            return Err(GridError::BadResolution(resolution));
        }
        if !(origin.x.is_finite() && origin.y.is_finite()) {
            return Err(GridError::NonFinite("origin"));
        }
        let max = f64::from(MAX_COORDINATE_M);
        in_range("origin x", f64::from(origin.x), -max, max)?;
        in_range("origin y", f64::from(origin.y), -max, max)?;
        Ok(n)
    }

    /// A grid from row-major cell values (each finite; the module docs give their meaning).
    ///
    /// # Errors
    /// As [`OccupancyGrid::new`], plus [`GridError::CellCount`] and
    /// [`GridError::NonFinite`] for a NaN or infinite cell.
    pub fn from_cells(
        width: usize,
        height: usize,
        resolution: f32,
        origin: Point2<f32>,
        cells: Vec<f32>,
    ) -> Result<Self, GridError> {
        let n = Self::check_geometry(width, height, resolution, origin)?;
        if cells.len() != n {
            return Err(GridError::CellCount {
                expected: n,
                actual: cells.len(),
            });
        }
        if !cells.iter().all(|v| v.is_finite()) {
            return Err(GridError::NonFinite("cell value"));
        }
        Ok(Self {
            width,
            height,
            resolution,
            origin,
            cells,
        })
    }

    /// Number of columns.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of rows.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Meters per cell side.
    #[must_use]
    pub fn resolution(&self) -> f32 {
        self.resolution
    }

    /// Metric position of the outer corner of cell `(0, 0)`.
    #[must_use]
    pub fn origin(&self) -> Point2<f32> {
        self.origin
    }

    /// Row-major cell values.
    #[must_use]
    pub fn cells(&self) -> &[f32] {
        &self.cells
    }

    /// Mutable row-major cell values. Callers keep them finite (the blur treats NaN as
    /// unknown).
    pub fn cells_mut(&mut self) -> &mut [f32] {
        &mut self.cells
    }

    /// Value at `(col, row)`, `None` outside the grid.
    #[must_use]
    pub fn get(&self, col: usize, row: usize) -> Option<f32> {
        (col < self.width && row < self.height).then(|| self.cells[row * self.width + col])
    }

    /// Sets `(col, row)`; returns `false` (and changes nothing) outside the grid.
    pub fn set(&mut self, col: usize, row: usize, value: f32) -> bool {
        if col < self.width && row < self.height {
            self.cells[row * self.width + col] = value;
            true
        } else {
            false
        }
    }

    pub(crate) fn cells_mut_vec(&mut self) -> &mut Vec<f32> {
        &mut self.cells
    }

    /// Sets every cell to `value`.
    pub fn fill(&mut self, value: f32) {
        self.cells.fill(value);
    }

    /// The cell containing a metric point, `None` outside the grid.
    ///
    /// ```
    /// use beobot_map::grid::OccupancyGrid;
    /// use nalgebra::Point2;
    /// let g = OccupancyGrid::new(10, 10, 0.5, Point2::new(-1.0, -1.0))?;
    /// assert_eq!(g.cell_of(Point2::new(0.0, 0.0)), Some((2, 2)));
    /// assert_eq!(g.cell_of(Point2::new(-1.1, 0.0)), None);
    /// # Ok::<(), beobot_map::grid::GridError>(())
    /// ```
    #[must_use]
    pub fn cell_of(&self, p: Point2<f32>) -> Option<(usize, usize)> {
        let c = self.to_cell_coords(p);
        cell_index(c.x, self.width).zip(cell_index(c.y, self.height))
    }

    /// Center of cell `(col, row)` in the world frame, meters (any indices, also outside the
    /// grid).
    #[must_use]
    pub fn cell_center(&self, col: i64, row: i64) -> Point2<f32> {
        Point2::new(
            self.origin.x + (col as f32 + 0.5) * self.resolution,
            self.origin.y + (row as f32 + 0.5) * self.resolution,
        )
    }

    /// Metric point → continuous cell coordinates.
    #[must_use]
    pub fn to_cell_coords(&self, p: Point2<f32>) -> Point2<f32> {
        Point2::new(
            (p.x - self.origin.x) / self.resolution,
            (p.y - self.origin.y) / self.resolution,
        )
    }

    /// Integrates one scan taken by a sensor at `sensor_pose` (sensor frame → grid frame,
    /// meters): every cell a beam crosses becomes [`FREE`], the cell a returning beam ends in
    /// becomes [`OCCUPIED`] (dissertation 5.2.2.2: "an observed 1.0 or 0.0 overwrites").
    /// A no-return beam clears cells up to `max_range`. Beams leaving the grid are clipped.
    ///
    /// # Errors
    /// [`GridError::ScanLength`], [`GridError::NonFinite`] (non-finite pose) or
    /// [`GridError::OutOfRange`] (scan limits, or a sensor farther than
    /// [`MAX_COORDINATE_M`] from the origin of coordinates).
    ///
    /// ```
    /// use beobot_map::grid::{LaserScan, OccupancyGrid, FREE, OCCUPIED, UNKNOWN};
    /// use nalgebra::{Isometry2, Point2};
    /// let mut g = OccupancyGrid::new(10, 1, 1.0, Point2::origin())?;
    /// let scan = LaserScan::evenly_spaced(vec![5.2], 0.0, 0.0, 0.0, 30.0);
    /// g.integrate_scan(&scan, &Isometry2::translation(0.5, 0.5))?;
    /// assert_eq!(&g.cells()[..7], &[FREE, FREE, FREE, FREE, FREE, OCCUPIED, UNKNOWN]);
    /// # Ok::<(), beobot_map::grid::GridError>(())
    /// ```
    pub fn integrate_scan(
        &mut self,
        scan: &LaserScan,
        sensor_pose: &Isometry2<f32>,
    ) -> Result<(), GridError> {
        let mut cells = std::mem::take(&mut self.cells);
        let r = self.visit_scan(scan, sensor_pose, |i, v| cells[i] = v);
        self.cells = cells;
        r
    }

    /// Ray-traces a scan like [`OccupancyGrid::integrate_scan`] but, instead of writing, calls
    /// `visit(cell_index, observed)` (row-major index; `observed` is [`FREE`] or
    /// [`OCCUPIED`]) for every cell each beam observes, so callers can merge observations their
    /// own way (hit counting, log-odds). The grid is not changed.
    ///
    /// # Errors
    /// As [`OccupancyGrid::integrate_scan`].
    pub fn visit_scan(
        &self,
        scan: &LaserScan,
        sensor_pose: &Isometry2<f32>,
        mut visit: impl FnMut(usize, f32),
    ) -> Result<(), GridError> {
        scan.validate()?;
        check_sensor_pose(sensor_pose)?;
        let t = sensor_pose.translation.vector;
        let from = self.to_cell_coords(Point2::new(t.x, t.y));
        for_each_beam(scan, sensor_pose, |end, hit| {
            trace_ray(
                self.width,
                self.height,
                from,
                self.to_cell_coords(end),
                hit,
                &mut visit,
            );
        });
        Ok(())
    }
}

/// A sensor pose must be finite and within ±[`MAX_COORDINATE_M`].
pub(crate) fn check_sensor_pose(pose: &Isometry2<f32>) -> Result<(), GridError> {
    let t = pose.translation.vector;
    if !(t.x.is_finite() && t.y.is_finite() && pose.rotation.angle().is_finite()) {
        return Err(GridError::NonFinite("sensor pose"));
    }
    let max = f64::from(MAX_COORDINATE_M);
    in_range("sensor x", f64::from(t.x), -max, max)?;
    in_range("sensor y", f64::from(t.y), -max, max)
}

/// Calls `f(end_point, hit)` for every usable beam of a scan, the end point transformed by
/// `sensor_pose`: returns at their range, no-returns at `no_return_distance`.
pub(crate) fn for_each_beam(
    scan: &LaserScan,
    sensor_pose: &Isometry2<f32>,
    mut f: impl FnMut(Point2<f32>, bool),
) {
    for (&range, &angle) in scan.ranges.iter().zip(&scan.angles) {
        if !angle.is_finite() || (range.is_finite() && range < scan.min_range) {
            continue;
        }
        let hit = scan.is_return(range);
        let length = if hit { range } else { scan.no_return_distance };
        f(
            sensor_pose * Point2::new(length * angle.cos(), length * angle.sin()),
            hit,
        );
    }
}

/// Walks the cells a segment crosses in continuous cell coordinates (Amanatides–Woo), calling
/// `visit(index, FREE)` for each crossed cell inside the grid and, if `hit` and the end lies in
/// the grid, `visit(index, OCCUPIED)` for the end cell (row-major indices). The segment is first clipped to the grid
/// (Liang–Barsky), so the walk is bounded by the grid size whatever the coordinates.
pub(crate) fn trace_ray(
    width: usize,
    height: usize,
    from: Point2<f32>,
    to: Point2<f32>,
    hit: bool,
    visit: &mut impl FnMut(usize, f32),
) {
    if !(from.x.is_finite() && from.y.is_finite() && to.x.is_finite() && to.y.is_finite()) {
        return;
    }
    let (w, h) = (width as i64, height as i64);
    let (dx, dy) = (to.x - from.x, to.y - from.y);
    // Liang–Barsky clip of from + t·d, t in [0, 1], against [0, w] × [0, h].
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for (p, q) in [
        (-dx, from.x),
        (dx, width as f32 - from.x),
        (-dy, from.y),
        (dy, height as f32 - from.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return;
    }
    let clamp_cell = |v: f32, n: i64| floor_i64(v).clamp(0, n - 1);
    let (sx, sy) = (from.x + t0 * dx, from.y + t0 * dy);
    let (mut cx, mut cy) = (clamp_cell(sx, w), clamp_cell(sy, h));
    let end_inside = t1 >= 1.0 && to.x < width as f32 && to.y < height as f32;
    let (ex, ey) = (
        clamp_cell(from.x + t1 * dx, w),
        clamp_cell(from.y + t1 * dy, h),
    );
    let step_x: i64 = if dx > 0.0 { 1 } else { -1 };
    let step_y: i64 = if dy > 0.0 { 1 } else { -1 };
    // Parametric distance to the next vertical / horizontal cell boundary, and per cell.
    let boundary = |c: i64, s: i64, p: f32, d: f32| -> (f32, f32) {
        if d == 0.0 {
            return (f32::INFINITY, f32::INFINITY);
        }
        let b = if s > 0 { (c + 1) as f32 } else { c as f32 };
        ((b - p) / d, 1.0 / d.abs())
    };
    let (mut t_max_x, t_delta_x) = boundary(cx, step_x, from.x, dx);
    let (mut t_max_y, t_delta_y) = boundary(cy, step_y, from.y, dy);
    let steps = (ex - cx).abs() + (ey - cy).abs();
    for i in 0..=steps {
        let last = i == steps;
        let value = if last && hit && end_inside {
            OCCUPIED
        } else {
            FREE
        };
        visit((cy * w + cx) as usize, value);
        if last {
            break;
        }
        // Never step past the end column/row: float error at corners must not overshoot.
        if cy == ey || (cx != ex && t_max_x < t_max_y) {
            cx += step_x;
            t_max_x += t_delta_x;
        } else {
            cy += step_y;
            t_max_y += t_delta_y;
        }
        if cx < 0 || cy < 0 || cx >= w || cy >= h {
            break;
        }
    }
}

#[cfg(test)]
mod tests;
