//! The grids A* searches: the [`CostGrid`] implementations of the map types, the precomputed
//! [`CostMap`], and the path-consistency cost F of eq. 5.9.

use beobot_map::grid::{OCCUPIED, OccupancyGrid};
use beobot_map::movingai::MovingAiMap;

use super::{AstarError, CostGrid};
use crate::NavError;
use crate::error::check_non_negative;

/// Row-major index of `(col, row)` in a `width`-wide grid, `None` outside it or on overflow.
fn index(col: usize, row: usize, width: usize) -> Option<usize> {
    (col < width).then(|| row.checked_mul(width)?.checked_add(col))?
}

/// [`AstarError::CellCountMismatch`] unless `stored == width × height`.
fn check_count(width: usize, height: usize, stored: usize) -> Result<(), AstarError> {
    match width.checked_mul(height) {
        Some(n) if n == stored => Ok(()),
        expected => Err(AstarError::CellCountMismatch {
            expected: expected.unwrap_or(usize::MAX),
            actual: stored,
        }),
    }
}

/// A MovingAI map: passable tiles cost nothing extra, the terrain rule of
/// [`beobot_map::movingai::Tile::can_move_to`] applies, and a search may not start on an
/// impassable tile (the benchmark's start and goal are passable). Cells outside the stored
/// tiles count as blocked.
impl CostGrid for MovingAiMap {
    const CHEAP_ENTRY_COST: bool = true;
    fn width(&self) -> usize {
        self.width
    }
    fn height(&self) -> usize {
        self.height
    }
    fn entry_cost(&self, col: usize, row: usize) -> Option<f64> {
        let tile = self.tiles.get(index(col, row, self.width)?)?;
        tile.is_passable().then_some(0.0)
    }
    fn can_step(&self, from: (usize, usize), to: (usize, usize)) -> bool {
        let t = |(c, r): (usize, usize)| self.tiles.get(index(c, r, self.width)?).copied();
        match (t(from), t(to)) {
            (Some(a), Some(b)) => a.can_move_to(b),
            _ => false,
        }
    }
    fn start_may_be_blocked(&self) -> bool {
        false
    }
    fn check_cells(&self) -> Result<(), AstarError> {
        check_count(self.width, self.height, self.tiles.len())
    }
}

/// An occupancy grid searched with fully occupied cells blocked and every other cell
/// (unknown included) free of extra cost.
impl CostGrid for OccupancyGrid {
    const CHEAP_ENTRY_COST: bool = true;
    fn width(&self) -> usize {
        OccupancyGrid::width(self)
    }
    fn height(&self) -> usize {
        OccupancyGrid::height(self)
    }
    fn entry_cost(&self, col: usize, row: usize) -> Option<f64> {
        let v = *self
            .cells()
            .get(index(col, row, OccupancyGrid::width(self))?)?;
        (v < OCCUPIED).then_some(0.0)
    }
    fn check_cells(&self) -> Result<(), AstarError> {
        check_count(
            OccupancyGrid::width(self),
            OccupancyGrid::height(self),
            self.cells().len(),
        )
    }
}

/// A precomputed cost grid: `costs[row * width + col]`, `f32::INFINITY` (or NaN) = blocked.
/// `costs` must hold `width × height` values ([`AstarError::CellCountMismatch`] otherwise);
/// [`CostGrid::entry_cost`] treats a cell it lacks as blocked.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CostMap {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Entry costs, row-major.
    pub costs: Vec<f32>,
}

impl CostGrid for CostMap {
    const CHEAP_ENTRY_COST: bool = true;
    fn width(&self) -> usize {
        self.width
    }
    fn height(&self) -> usize {
        self.height
    }
    fn entry_cost(&self, col: usize, row: usize) -> Option<f64> {
        let c = *self.costs.get(index(col, row, self.width)?)?;
        c.is_finite().then_some(f64::from(c))
    }
    fn check_cells(&self) -> Result<(), AstarError> {
        check_count(self.width, self.height, self.costs.len())
    }
}

/// Parameters of the path-consistency cost F of eq. 5.9.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PathBiasParams {
    /// Cap on F for every cell that is not fully occupied (5.2.2.3: 0.99); finite, >= 0.
    pub cap: f32,
    /// The bias is zeroed for cells closer than this to an occupied cell, in cells
    /// (5.2.2.3: 2); finite, >= 0. Radii beyond the grid's size act as the grid's size.
    pub obstacle_clearance_cells: f32,
}

impl Default for PathBiasParams {
    fn default() -> Self {
        Self {
            cap: 0.99,
            obstacle_clearance_cells: 2.0,
        }
    }
}

/// The dissertation's F(i,j) (eq. 5.9) as a [`CostMap`]:
/// `F = min(cap, B(i,j) + min_k ‖P_k − (i,j)‖ / λ)`, with B the blurred map (eq. 5.8), P the
/// previous A* path (`(col, row)` cells; empty for no bias), λ the map's diagonal in cells.
/// Cells whose discrete value D is 1 are blocked, and the bias is zeroed closer than
/// `obstacle_clearance_cells` to an occupied cell so the planner may hug obstacles when it
/// must (5.2.2.3).
///
/// The distance to the path comes from an exact Euclidean distance transform (Felzenszwalb &
/// Huttenlocher 2012), so the whole map costs O(cells) rather than O(cells × path length).
///
/// `blurred` must have the size of `discrete`; cells it lacks count as B = 0. Time and memory
/// are linear in the grid's cells whatever the clearance radius.
///
/// # Errors
/// [`NavError::InvalidParameter`] for a NaN, infinite or negative `cap` or
/// `obstacle_clearance_cells`; [`NavError::Search`] with [`AstarError::CellCountMismatch`]
/// when `discrete` does not store `width × height` cells.
///
/// ```
/// use beobot_map::blur::{blurred, BlurParams};
/// use beobot_map::grid::OccupancyGrid;
/// use beobot_nav::astar::{path_consistency_costs, CostGrid, PathBiasParams};
/// use nalgebra::Point2;
/// let d = OccupancyGrid::from_cells(3, 4, 0.15, Point2::origin(), vec![0.0; 12])?;
/// let b = blurred(&d, &BlurParams::default())?;
/// let f = path_consistency_costs(&d, &b, &[(0, 0)], &PathBiasParams::default())?;
/// // lambda = 5 (3-4-5 diagonal): cell (0, 3) is 3 cells from the path.
/// assert!((f.entry_cost(0, 3).unwrap() - 0.6).abs() < 1e-6);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn path_consistency_costs(
    discrete: &OccupancyGrid,
    blurred: &OccupancyGrid,
    previous_path: &[(usize, usize)],
    params: &PathBiasParams,
) -> Result<CostMap, NavError> {
    check_non_negative("cap", params.cap)?;
    check_non_negative("obstacle_clearance_cells", params.obstacle_clearance_cells)?;
    let (w, h) = (discrete.width(), discrete.height());
    check_count(w, h, discrete.cells().len())?;
    let d = discrete.cells();
    // In f64: w² + h² is exact there, and its square root rounds to the f32 one.
    let lambda = ((w as f64) * (w as f64) + (h as f64) * (h as f64)).sqrt() as f32;
    let bias = if previous_path.is_empty() {
        None
    } else {
        let mut seeds = vec![f32::INFINITY; w * h];
        for &(c, r) in previous_path {
            if c < w && r < h {
                seeds[r * w + c] = 0.0;
            }
        }
        Some(squared_distance_transform(&seeds, w, h))
    };
    // Cells within the clearance radius of an occupied cell get no bias.
    let mut near = vec![false; w * h];
    let r = params.obstacle_clearance_cells;
    // Past this radius a scatter from each occupied cell costs more than a distance
    // transform; both mark the same cells.
    const SCATTER_MAX_RADIUS: f32 = 8.0;
    if bias.is_some() && r > SCATTER_MAX_RADIUS {
        let occupied: Vec<f32> = d
            .iter()
            .map(|&v| if v >= OCCUPIED { 0.0 } else { f32::INFINITY })
            .collect();
        let dist2 = squared_distance_transform(&occupied, w, h);
        for (n, d2) in near.iter_mut().zip(&dist2) {
            *n = *d2 < r * r;
        }
    } else if bias.is_some() && r > 0.0 {
        let k = r.ceil() as i64;
        for (i, _) in d.iter().enumerate().filter(|&(_, &v)| v >= OCCUPIED) {
            let (col, row) = ((i % w) as i64, (i / w) as i64);
            for dy in -k..=k {
                for dx in -k..=k {
                    let (x, y) = (col + dx, row + dy);
                    if x >= 0
                        && y >= 0
                        && x < w as i64
                        && y < h as i64
                        && ((dx * dx + dy * dy) as f32) < r * r
                    {
                        near[y as usize * w + x as usize] = true;
                    }
                }
            }
        }
    }
    let costs = (0..w * h)
        .map(|i| {
            if d[i] >= OCCUPIED {
                return f32::INFINITY;
            }
            let mut f = blurred.cells().get(i).copied().unwrap_or(0.0).max(0.0);
            if let Some(b) = bias.as_ref().filter(|_| !near[i]) {
                f += b[i].sqrt() / lambda;
            }
            f.min(params.cap)
        })
        .collect();
    Ok(CostMap {
        width: w,
        height: h,
        costs,
    })
}

/// Exact squared Euclidean distance transform of `f` (0 at seeds, infinity elsewhere), by the
/// lower-envelope algorithm of Felzenszwalb & Huttenlocher (2012), columns then rows.
pub(super) fn squared_distance_transform(f: &[f32], w: usize, h: usize) -> Vec<f32> {
    if w == 0 || h == 0 {
        return Vec::new();
    }
    let n = w.max(h);
    let (mut v, mut z, mut line, mut out) = (
        vec![0usize; n],
        vec![0f32; n + 1],
        vec![0f32; n],
        vec![0f32; n],
    );
    // Columns. One without a finite value comes out infinite (the previous path's seeds lie
    // in a few columns only).
    let mut finite_col = vec![false; w];
    for row in f.chunks_exact(w) {
        for (any, v) in finite_col.iter_mut().zip(row) {
            *any |= v.is_finite();
        }
    }
    let mut grid: Vec<f32> = f
        .chunks_exact(w)
        .flat_map(|row| {
            row.iter()
                .zip(&finite_col)
                .map(|(&v, &any)| if any { v } else { f32::INFINITY })
        })
        .collect();
    for c in (0..w).filter(|&c| finite_col[c]) {
        for r in 0..h {
            line[r] = grid[r * w + c];
        }
        edt_1d(&line[..h], &mut out[..h], &mut v, &mut z);
        for r in 0..h {
            grid[r * w + c] = out[r];
        }
    }
    // Rows.
    for r in 0..h {
        line[..w].copy_from_slice(&grid[r * w..(r + 1) * w]);
        edt_1d(&line[..w], &mut out[..w], &mut v, &mut z);
        grid[r * w..(r + 1) * w].copy_from_slice(&out[..w]);
    }
    grid
}

/// One-dimensional squared distance transform of a sampled function (lower envelope of
/// parabolas). Infinite samples are skipped; an all-infinite line stays infinite.
fn edt_1d(f: &[f32], d: &mut [f32], v: &mut [usize], z: &mut [f32]) {
    let n = f.len();
    let mut k: usize = 0;
    let mut any = false;
    for q in 0..n {
        if !f[q].is_finite() {
            continue;
        }
        if !any {
            any = true;
            v[0] = q;
            z[0] = f32::NEG_INFINITY;
            z[1] = f32::INFINITY;
            continue;
        }
        loop {
            let p = v[k];
            let s = ((f[q] + (q * q) as f32) - (f[p] + (p * p) as f32)) / (2.0 * (q - p) as f32);
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                // k == 0 and the new parabola hides the old one everywhere.
                v[0] = q;
                z[0] = f32::NEG_INFINITY;
                z[1] = f32::INFINITY;
            } else {
                k += 1;
                v[k] = q;
                z[k] = s;
                z[k + 1] = f32::INFINITY;
            }
            break;
        }
    }
    if !any {
        d.fill(f32::INFINITY);
        return;
    }
    k = 0;
    for (q, out) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f32 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f32 - p as f32;
        *out = dq * dq + f[p];
    }
}
