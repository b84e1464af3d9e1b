//! A* on 8-connected grids (dissertation 5.2.2.3).
//!
//! A step from a cell to one of its eight neighbours costs its length (1 or √2) plus the
//! *entry cost* of the destination cell, which the caller supplies through [`CostGrid`] (the
//! dissertation's F(i,j) of eq. 5.9 is [`PathConsistencyCost`]). Cells with no entry cost are
//! never entered. With `corner_cutting` off (the MovingAI rule), a diagonal step is allowed only
//! when both orthogonal cells it passes are enterable. The octile distance is the heuristic; it
//! is admissible because entry costs are never negative (negative values are treated as 0 and
//! NaN as blocked), so returned paths are optimal.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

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

#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    g: f64,
    idx: u32,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on f; among equal f prefer the larger g (deeper node, fewer re-expansions).
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| self.g.total_cmp(&other.g))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Reusable A* buffers: keep one per thread and call [`AstarSearch::find`] repeatedly to avoid
/// reallocating per query (the MovingAI benchmark runs thousands of queries per map).
#[derive(Debug, Default, Clone)]
pub struct AstarSearch {
    g: Vec<f64>,
    parent: Vec<u32>,
    /// Per cell: `stamp` = seen in this search, `stamp + 1` = closed.
    mark: Vec<u32>,
    /// Cached entry cost per cell (valid where `cost_stamp == stamp`); infinity = blocked.
    cost: Vec<f64>,
    cost_stamp: Vec<u32>,
    stamp: u32,
    heap: BinaryHeap<Open>,
}

impl AstarSearch {
    /// Empty buffers; they grow to the first grid searched.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    fn reset(&mut self, n: usize) {
        if self.g.len() != n {
            self.g = vec![0.0; n];
            self.parent = vec![u32::MAX; n];
            self.mark = vec![0; n];
            self.cost = vec![0.0; n];
            self.cost_stamp = vec![0; n];
            self.stamp = 0;
        }
        if self.stamp >= u32::MAX - 3 {
            self.mark.fill(0);
            self.cost_stamp.fill(0);
            self.stamp = 0;
        }
        self.stamp += 2;
        self.heap.clear();
    }

    #[inline]
    fn cost_of<G: CostGrid>(&mut self, grid: &G, idx: usize, w: usize) -> f64 {
        if self.cost_stamp[idx] == self.stamp {
            return self.cost[idx];
        }
        let c = match grid.entry_cost(idx % w, idx / w) {
            Some(c) if c.is_nan() => f64::INFINITY,
            Some(c) => c.max(0.0),
            None => f64::INFINITY,
        };
        self.cost[idx] = c;
        self.cost_stamp[idx] = self.stamp;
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
        if s != t && self.cost_of(grid, t, w).is_infinite() {
            return Err(AstarError::GoalBlocked(goal.0, goal.1));
        }
        let heuristic = |idx: usize| -> f64 {
            let dx = (idx % w).abs_diff(goal.0) as f64;
            let dy = (idx / w).abs_diff(goal.1) as f64;
            dx.max(dy) + (SQRT_2 - 1.0) * dx.min(dy)
        };
        let stamp = self.stamp;
        self.g[s] = 0.0;
        self.parent[s] = u32::MAX;
        self.mark[s] = stamp;
        self.heap.push(Open {
            f: heuristic(s),
            g: 0.0,
            idx: s as u32,
        });
        let mut expanded = 0;
        while let Some(Open { g, idx, .. }) = self.heap.pop() {
            let cur = idx as usize;
            if self.mark[cur] == stamp + 1 || g > self.g[cur] {
                continue; // stale heap entry
            }
            self.mark[cur] = stamp + 1;
            expanded += 1;
            if cur == t {
                return Ok(self.reconstruct(s, t, w, expanded));
            }
            let (cx, cy) = (cur % w, cur / w);
            // Orthogonal neighbours first: their enterability decides the diagonals.
            let mut open_dir = [false; 4]; // left, right, up, down
            let orth = [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)];
            for (k, (dx, dy)) in orth.into_iter().enumerate() {
                let (nx, ny) = (cx as i64 + dx, cy as i64 + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                let n = ny as usize * w + nx as usize;
                let c = self.cost_of(grid, n, w);
                if c.is_infinite() {
                    continue;
                }
                open_dir[k] = true;
                if grid.can_step((cx, cy), (nx as usize, ny as usize)) {
                    self.relax(cur, n, g + 1.0 + c, heuristic(n));
                } else {
                    open_dir[k] = false;
                }
            }
            let diag = [
                (-1i64, -1i64, 0usize, 2usize),
                (1, -1, 1, 2),
                (-1, 1, 0, 3),
                (1, 1, 1, 3),
            ];
            for (dx, dy, hx, vy) in diag {
                let (nx, ny) = (cx as i64 + dx, cy as i64 + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                if !(params.corner_cutting || (open_dir[hx] && open_dir[vy])) {
                    continue;
                }
                let n = ny as usize * w + nx as usize;
                let c = self.cost_of(grid, n, w);
                if c.is_infinite() || !grid.can_step((cx, cy), (nx as usize, ny as usize)) {
                    continue;
                }
                self.relax(cur, n, g + SQRT_2 + c, heuristic(n));
            }
        }
        Err(AstarError::Unreachable { expanded })
    }

    #[inline]
    fn relax(&mut self, from: usize, to: usize, g: f64, h: f64) {
        let stamp = self.stamp;
        let seen = self.mark[to] >= stamp;
        if self.mark[to] == stamp + 1 || (seen && g >= self.g[to]) {
            return;
        }
        self.mark[to] = stamp;
        self.g[to] = g;
        self.parent[to] = from as u32;
        self.heap.push(Open {
            f: g + h,
            g,
            idx: to as u32,
        });
    }

    fn reconstruct(&self, s: usize, t: usize, w: usize, expanded: usize) -> GridPath {
        let mut cells = vec![(t % w, t / w)];
        let mut cur = t;
        while cur != s {
            cur = self.parent[cur] as usize;
            cells.push((cur % w, cur / w));
        }
        cells.reverse();
        GridPath {
            cells,
            cost: self.g[t],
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

/// The dissertation's F(i,j) (eq. 5.9) as a [`CostGrid`]:
/// `F = min(cap, B(i,j) + min_k ‖P_k − (i,j)‖ / λ)`, with B the blurred map (eq. 5.8), P the
/// previous A* path, λ the map's diagonal in cells; cells whose discrete value D is 1 are never
/// entered, and the bias is zeroed near obstacles so the planner may hug them when it must.
#[derive(Debug, Clone)]
pub struct PathConsistencyCost<'a> {
    discrete: &'a OccupancyGrid,
    blurred: &'a OccupancyGrid,
    previous_path: &'a [(usize, usize)],
    lambda: f32,
    params: PathBiasParams,
}

impl<'a> PathConsistencyCost<'a> {
    /// F over `discrete` (D) and `blurred` (B, same size) biased toward `previous_path`
    /// (empty: no bias).
    ///
    /// ```
    /// use beobot_map::blur::{blurred, BlurParams};
    /// use beobot_map::grid::OccupancyGrid;
    /// use beobot_nav::astar::{CostGrid, PathBiasParams, PathConsistencyCost};
    /// use nalgebra::Point2;
    /// let d = OccupancyGrid::from_cells(3, 4, 0.15, Point2::origin(), vec![0.0; 12])?;
    /// let b = blurred(&d, &BlurParams::default());
    /// let f = PathConsistencyCost::new(&d, &b, &[(0, 0)], PathBiasParams::default());
    /// // lambda = 5 (3-4-5 diagonal): cell (0, 3) is 3 cells from the path.
    /// assert!((f.entry_cost(0, 3).unwrap() - 0.6).abs() < 1e-6);
    /// # Ok::<(), beobot_map::grid::GridError>(())
    /// ```
    #[must_use]
    pub fn new(
        discrete: &'a OccupancyGrid,
        blurred: &'a OccupancyGrid,
        previous_path: &'a [(usize, usize)],
        params: PathBiasParams,
    ) -> Self {
        let (w, h) = (discrete.width() as f32, discrete.height() as f32);
        Self {
            discrete,
            blurred,
            previous_path,
            lambda: (w * w + h * h).sqrt(),
            params,
        }
    }

    fn near_obstacle(&self, col: usize, row: usize) -> bool {
        let r = self.params.obstacle_clearance_cells;
        let k = r.ceil() as i64;
        let (w, h) = (self.discrete.width() as i64, self.discrete.height() as i64);
        for dy in -k..=k {
            for dx in -k..=k {
                let (x, y) = (col as i64 + dx, row as i64 + dy);
                if x < 0 || y < 0 || x >= w || y >= h || ((dx * dx + dy * dy) as f32) >= r * r {
                    continue;
                }
                if self.discrete.cells()[(y * w + x) as usize] >= OCCUPIED {
                    return true;
                }
            }
        }
        false
    }
}

impl CostGrid for PathConsistencyCost<'_> {
    fn width(&self) -> usize {
        self.discrete.width()
    }
    fn height(&self) -> usize {
        self.discrete.height()
    }
    fn entry_cost(&self, col: usize, row: usize) -> Option<f64> {
        let i = row * self.discrete.width() + col;
        if self.discrete.cells()[i] >= OCCUPIED {
            return None;
        }
        let mut f = self.blurred.cells().get(i).copied().unwrap_or(0.0).max(0.0);
        if !self.previous_path.is_empty() && !self.near_obstacle(col, row) {
            let d2 = self
                .previous_path
                .iter()
                .map(|&(pc, pr)| {
                    let (dx, dy) = (pc as f32 - col as f32, pr as f32 - row as f32);
                    dx * dx + dy * dy
                })
                .fold(f32::INFINITY, f32::min);
            f += d2.sqrt() / self.lambda;
        }
        Some(f64::from(f.min(self.params.cap)))
    }
}

#[cfg(test)]
#[path = "astar_tests.rs"]
mod tests;
