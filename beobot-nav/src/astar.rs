//! A* on 8-connected grids (dissertation 5.2.2.3).
//!
//! A step from a cell to one of its eight neighbours costs its length (1 or √2) plus the
//! *entry cost* of the destination cell, which the caller supplies through [`CostGrid`] (the
//! dissertation's F(i,j) of eq. 5.9 is [`path_consistency_costs`]). Cells with no entry cost are
//! never entered. With `corner_cutting` off (the MovingAI rule), a diagonal step is allowed only
//! when both orthogonal cells it passes are enterable. The octile distance is the heuristic; it
//! is admissible because entry costs are never negative (negative values are treated as 0 and
//! NaN as blocked), so returned paths are optimal.

use beobot_map::grid::{OCCUPIED, OccupancyGrid};
use beobot_map::movingai::MovingAiMap;

const SQRT_2: f64 = std::f64::consts::SQRT_2;

/// What A* searches: a `width × height` grid of cells, each blocked or with an entry cost.
pub trait CostGrid {
    /// Columns.
    fn width(&self) -> usize;
    /// Rows.
    fn height(&self) -> usize;
    /// Extra cost (≥ 0) of stepping into `(col, row)`, or `None` if the cell may never be
    /// entered. Called at most once per cell and search.
    fn entry_cost(&self, col: usize, row: usize) -> Option<f64>;
    /// Whether a step between two adjacent enterable cells is allowed (terrain rules such as
    /// MovingAI water/land). Defaults to always.
    fn can_step(&self, _from: (usize, usize), _to: (usize, usize)) -> bool {
        true
    }
    /// Set when [`CostGrid::entry_cost`] is a plain lookup: A* then calls it again instead of
    /// caching its value per search (the cache only pays for computed costs such as eq. 5.9).
    const CHEAP_ENTRY_COST: bool = false;
}

/// A* options.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AstarParams {
    /// Allow a diagonal step past a blocked orthogonal neighbour (MovingAI benchmarks: no;
    /// the dissertation's local map: not stated, and no is the safe choice for a robot body).
    pub corner_cutting: bool,
}

/// A found path.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GridPath {
    /// Cells `(col, row)` from start to goal, both included.
    pub cells: Vec<(usize, usize)>,
    /// Total cost: step lengths plus entry costs of every cell after the start.
    pub cost: f64,
    /// Number of cells expanded (taken from the open list and closed).
    pub expanded: usize,
}

/// Why A* returned no path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum AstarError {
    /// The start or goal lies outside the grid.
    #[error("{which} ({col}, {row}) is outside the {width}x{height} grid")]
    OutOfGrid {
        /// "start" or "goal".
        which: &'static str,
        /// Column.
        col: usize,
        /// Row.
        row: usize,
        /// Grid width.
        width: usize,
        /// Grid height.
        height: usize,
    },
    /// The goal cell may not be entered.
    #[error("goal ({0}, {1}) is blocked")]
    GoalBlocked(usize, usize),
    /// No path connects start and goal; `expanded` cells were searched. The dissertation's
    /// straight-ahead fallback is [`crate::fallback::straight_ahead`].
    #[error("goal unreachable after expanding {expanded} cells")]
    Unreachable {
        /// Cells expanded before the open list ran dry.
        expanded: usize,
    },
}

/// Resolution of the open-list ordering, in cost units. Keys are `f` quantised to this, so
/// that paths whose costs differ only by rounding (√2 sums in different orders) tie exactly;
/// returned costs stay exact and optimal to within one quantum.
const F_QUANTUM: f64 = 1.0 / (1u64 << 24) as f64;

#[inline]
fn quantise(x: f64) -> u64 {
    (x / F_QUANTUM).round() as u64
}

/// Monotone priority queue (radix heap, Ahuja et al. 1990) keyed by quantised `f`. A* with a
/// consistent heuristic and non-negative costs pops non-decreasing `f`, which is all a radix
/// heap needs; pushes are O(1) and pops amortised O(log C), several times cheaper than a binary
/// heap here. Equal keys pop last-in first-out, which favours the deeper node as the usual
/// larger-`g` tie-break does.
#[derive(Debug, Clone)]
struct RadixHeap {
    buckets: Vec<Vec<(u64, u32)>>,
    last: u64,
}

impl Default for RadixHeap {
    fn default() -> Self {
        Self {
            buckets: vec![Vec::new(); 65],
            last: 0,
        }
    }
}

impl RadixHeap {
    fn clear(&mut self) {
        for b in &mut self.buckets {
            b.clear();
        }
        self.last = 0;
    }

    #[inline]
    fn bucket(&self, key: u64) -> usize {
        (64 - (key ^ self.last).leading_zeros()) as usize
    }

    #[inline]
    fn push(&mut self, key: u64, idx: u32) {
        // Rounding can put a successor's key one quantum below the current minimum.
        let key = key.max(self.last);
        let b = self.bucket(key);
        self.buckets[b].push((key, idx));
    }

    fn pop(&mut self) -> Option<u32> {
        if self.buckets[0].is_empty() {
            let i = self.buckets.iter().position(|b| !b.is_empty())?;
            let items = std::mem::take(&mut self.buckets[i]);
            self.last = items.iter().map(|&(k, _)| k).min().unwrap_or(self.last);
            for &(k, v) in &items {
                let b = self.bucket(k);
                self.buckets[b].push((k, v));
            }
            // Keep the allocation of the emptied bucket.
            let mut items = items;
            items.clear();
            if self.buckets[i].is_empty() {
                self.buckets[i] = items;
            }
        }
        self.buckets[0].pop().map(|(_, v)| v)
    }
}

/// Per-cell search state, kept together so one cache line serves a cell's whole visit.
#[derive(Debug, Clone, Copy, Default)]
struct Cell {
    g: f64,
    /// Cached entry cost (valid when `cost_stamp == stamp`); infinity = blocked.
    cost: f64,
    parent: u32,
    /// `stamp` = opened in this search, `stamp + 1` = closed.
    mark: u32,
    cost_stamp: u32,
}

/// Reusable A* buffers: keep one per thread and call [`AstarSearch::find`] repeatedly to avoid
/// reallocating per query (the MovingAI benchmark runs thousands of queries per map).
#[derive(Debug, Default, Clone)]
pub struct AstarSearch {
    cells: Vec<Cell>,
    stamp: u32,
    heap: RadixHeap,
}

impl AstarSearch {
    /// Empty buffers; they grow to the first grid searched.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    fn reset(&mut self, n: usize) {
        if self.cells.len() != n {
            self.cells = vec![Cell::default(); n];
            self.stamp = 0;
        }
        if self.stamp >= u32::MAX - 3 {
            self.cells.fill(Cell::default());
            self.stamp = 0;
        }
        self.stamp += 2;
        self.heap.clear();
    }

    #[inline]
    fn cost_of<G: CostGrid>(&mut self, grid: &G, idx: usize, col: usize, row: usize) -> f64 {
        if G::CHEAP_ENTRY_COST {
            return match grid.entry_cost(col, row) {
                Some(c) if c >= 0.0 => c,
                Some(c) if c.is_nan() => f64::INFINITY,
                Some(_) => 0.0,
                None => f64::INFINITY,
            };
        }
        let cell = &mut self.cells[idx];
        if cell.cost_stamp == self.stamp {
            return cell.cost;
        }
        let c = match grid.entry_cost(col, row) {
            Some(c) if c.is_nan() => f64::INFINITY,
            Some(c) => c.max(0.0),
            None => f64::INFINITY,
        };
        cell.cost = c;
        cell.cost_stamp = self.stamp;
        c
    }

    /// Finds a least-cost path from `start` to `goal` (`(col, row)`).
    ///
    /// The start cell is never charged its entry cost and may itself be blocked (a robot
    /// standing in an inflated obstacle must still be able to leave it).
    ///
    /// # Errors
    /// [`AstarError::OutOfGrid`], [`AstarError::GoalBlocked`], [`AstarError::Unreachable`].
    ///
    /// ```
    /// use beobot_map::movingai::MovingAiMap;
    /// use beobot_nav::astar::{AstarParams, AstarSearch};
    /// let map = MovingAiMap::parse("type octile\nheight 3\nwidth 3\nmap\n...\n.@.\n...\n")?;
    /// let p = AstarSearch::new().find(&map, (0, 0), (2, 2), &AstarParams::default())?;
    /// // Around the blocked centre without cutting its corners: four straight steps.
    /// assert_eq!(p.cost, 4.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn find<G: CostGrid>(
        &mut self,
        grid: &G,
        start: (usize, usize),
        goal: (usize, usize),
        params: &AstarParams,
    ) -> Result<GridPath, AstarError> {
        let (w, h) = (grid.width(), grid.height());
        for (which, (col, row)) in [("start", start), ("goal", goal)] {
            if col >= w || row >= h {
                return Err(AstarError::OutOfGrid {
                    which,
                    col,
                    row,
                    width: w,
                    height: h,
                });
            }
        }
        self.reset(w * h);
        let s = start.1 * w + start.0;
        let t = goal.1 * w + goal.0;
        if s != t && self.cost_of(grid, t, goal.0, goal.1).is_infinite() {
            return Err(AstarError::GoalBlocked(goal.0, goal.1));
        }
        let heuristic = |col: usize, row: usize| -> f64 {
            let dx = col.abs_diff(goal.0) as f64;
            let dy = row.abs_diff(goal.1) as f64;
            dx.max(dy) + (SQRT_2 - 1.0) * dx.min(dy)
        };
        let stamp = self.stamp;
        self.cells[s].g = 0.0;
        self.cells[s].parent = u32::MAX;
        self.cells[s].mark = stamp;
        self.heap
            .push(quantise(heuristic(start.0, start.1)), s as u32);
        let mut expanded = 0;
        while let Some(idx) = self.heap.pop() {
            let cur = idx as usize;
            if self.cells[cur].mark == stamp + 1 {
                continue; // stale heap entry of a closed cell
            }
            self.cells[cur].mark = stamp + 1;
            let g = self.cells[cur].g;
            expanded += 1;
            if cur == t {
                return Ok(self.reconstruct(s, t, w, expanded));
            }
            let (cx, cy) = (cur % w, cur / w);
            // Orthogonal neighbours first: their enterability decides the diagonals.
            // Order: left, right, up, down.
            let mut open_dir = [false; 4];
            let orth = [
                (cx > 0, cx.wrapping_sub(1), cy),
                (cx + 1 < w, cx + 1, cy),
                (cy > 0, cx, cy.wrapping_sub(1)),
                (cy + 1 < h, cx, cy + 1),
            ];
            for (k, (inside, nx, ny)) in orth.into_iter().enumerate() {
                if !inside {
                    continue;
                }
                let n = ny * w + nx;
                let c = self.cost_of(grid, n, nx, ny);
                if c.is_infinite() || !grid.can_step((cx, cy), (nx, ny)) {
                    continue;
                }
                open_dir[k] = true;
                self.relax(cur, n, g + 1.0 + c, heuristic(nx, ny));
            }
            let diag = [
                (
                    open_dir[0] && open_dir[2],
                    cx > 0 && cy > 0,
                    cx.wrapping_sub(1),
                    cy.wrapping_sub(1),
                ),
                (
                    open_dir[1] && open_dir[2],
                    cx + 1 < w && cy > 0,
                    cx + 1,
                    cy.wrapping_sub(1),
                ),
                (
                    open_dir[0] && open_dir[3],
                    cx > 0 && cy + 1 < h,
                    cx.wrapping_sub(1),
                    cy + 1,
                ),
                (
                    open_dir[1] && open_dir[3],
                    cx + 1 < w && cy + 1 < h,
                    cx + 1,
                    cy + 1,
                ),
            ];
            for (corners_open, inside, nx, ny) in diag {
                if !inside || !(params.corner_cutting || corners_open) {
                    continue;
                }
                let n = ny * w + nx;
                let c = self.cost_of(grid, n, nx, ny);
                if c.is_infinite() || !grid.can_step((cx, cy), (nx, ny)) {
                    continue;
                }
                self.relax(cur, n, g + SQRT_2 + c, heuristic(nx, ny));
            }
        }
        Err(AstarError::Unreachable { expanded })
    }

    #[inline]
    fn relax(&mut self, from: usize, to: usize, g: f64, h: f64) {
        let stamp = self.stamp;
        let cell = &mut self.cells[to];
        if cell.mark == stamp + 1 || (cell.mark == stamp && g >= cell.g) {
            return;
        }
        cell.mark = stamp;
        cell.g = g;
        cell.parent = from as u32;
        self.heap.push(quantise(g + h), to as u32);
    }

    fn reconstruct(&self, s: usize, t: usize, w: usize, expanded: usize) -> GridPath {
        let mut cells = vec![(t % w, t / w)];
        let mut cur = t;
        while cur != s {
            cur = self.cells[cur].parent as usize;
            cells.push((cur % w, cur / w));
        }
        cells.reverse();
        GridPath {
            cells,
            cost: self.cells[t].g,
            expanded,
        }
    }
}

/// One-shot A* with fresh buffers; see [`AstarSearch::find`].
///
/// # Errors
/// As [`AstarSearch::find`].
pub fn astar<G: CostGrid>(
    grid: &G,
    start: (usize, usize),
    goal: (usize, usize),
    params: &AstarParams,
) -> Result<GridPath, AstarError> {
    AstarSearch::new().find(grid, start, goal, params)
}

impl CostGrid for MovingAiMap {
    const CHEAP_ENTRY_COST: bool = true;
    fn width(&self) -> usize {
        self.width
    }
    fn height(&self) -> usize {
        self.height
    }
    fn entry_cost(&self, col: usize, row: usize) -> Option<f64> {
        self.tiles[row * self.width + col]
            .is_passable()
            .then_some(0.0)
    }
    fn can_step(&self, from: (usize, usize), to: (usize, usize)) -> bool {
        let t = |(c, r): (usize, usize)| self.tiles[r * self.width + c];
        t(from).can_move_to(t(to))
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
        (self.cells()[row * OccupancyGrid::width(self) + col] < OCCUPIED).then_some(0.0)
    }
}

/// A precomputed cost grid: `costs[row * width + col]`, `f32::INFINITY` (or NaN) = blocked.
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
        let c = self.costs[row * self.width + col];
        c.is_finite().then_some(f64::from(c))
    }
}

/// Parameters of the path-consistency cost F of eq. 5.9.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PathBiasParams {
    /// Cap on F for every cell that is not fully occupied (5.2.2.3: 0.99).
    pub cap: f32,
    /// The bias is zeroed for cells closer than this to an occupied cell, in cells
    /// (5.2.2.3: 2).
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
/// `blurred` must have the size of `discrete`; cells it lacks count as B = 0.
///
/// ```
/// use beobot_map::blur::{blurred, BlurParams};
/// use beobot_map::grid::OccupancyGrid;
/// use beobot_nav::astar::{path_consistency_costs, CostGrid, PathBiasParams};
/// use nalgebra::Point2;
/// let d = OccupancyGrid::from_cells(3, 4, 0.15, Point2::origin(), vec![0.0; 12])?;
/// let b = blurred(&d, &BlurParams::default());
/// let f = path_consistency_costs(&d, &b, &[(0, 0)], &PathBiasParams::default());
/// // lambda = 5 (3-4-5 diagonal): cell (0, 3) is 3 cells from the path.
/// assert!((f.entry_cost(0, 3).unwrap() - 0.6).abs() < 1e-6);
/// # Ok::<(), beobot_map::grid::GridError>(())
/// ```
#[must_use]
pub fn path_consistency_costs(
    discrete: &OccupancyGrid,
    blurred: &OccupancyGrid,
    previous_path: &[(usize, usize)],
    params: &PathBiasParams,
) -> CostMap {
    let (w, h) = (discrete.width(), discrete.height());
    let d = discrete.cells();
    let lambda = ((w * w + h * h) as f32).sqrt();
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
    if bias.is_some() && r > 0.0 {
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
    CostMap {
        width: w,
        height: h,
        costs,
    }
}

/// Exact squared Euclidean distance transform of `f` (0 at seeds, infinity elsewhere), by the
/// lower-envelope algorithm of Felzenszwalb & Huttenlocher (2012), columns then rows.
fn squared_distance_transform(f: &[f32], w: usize, h: usize) -> Vec<f32> {
    let n = w.max(h);
    let (mut v, mut z, mut line, mut out) = (
        vec![0usize; n],
        vec![0f32; n + 1],
        vec![0f32; n],
        vec![0f32; n],
    );
    let mut grid = f.to_vec();
    // Columns.
    for c in 0..w {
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

#[cfg(test)]
mod tests;
