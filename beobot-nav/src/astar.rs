//! A* on 8-connected grids (dissertation 5.2.2.3).
//!
//! A step from a cell to one of its eight neighbours costs its length (1 or √2) plus the
//! *entry cost* of the destination cell, which the caller supplies through [`CostGrid`] (the
//! dissertation's F(i,j) of eq. 5.9 is [`path_consistency_costs`]). Cells with no entry cost are
//! never entered. With `corner_cutting` off (the MovingAI rule), a diagonal step is allowed only
//! when both orthogonal cells it passes are enterable. The octile distance is the heuristic; it
//! is admissible because entry costs are never negative (negative values are treated as 0 and
//! NaN as blocked), so returned paths are optimal.
//!
//! # Limits
//! A search allocates about 32 bytes per grid cell, so a grid may hold at most
//! [`AstarSearch::max_cells`] cells (default [`DEFAULT_MAX_CELLS`] = 2²², about 135 MB of
//! search state; never more than [`MAX_CELLS_LIMIT`]); a larger one is
//! [`AstarError::GridTooLarge`]. The search ends after at most one expansion per cell, so its
//! time is bounded by the same limit. Path costs must stay below [`MAX_PATH_COST`] (2⁴⁰),
//! the range in which the open list orders them exactly; a goal only reachable at a higher
//! cost is [`AstarError::CostOverflow`] rather than a possibly non-optimal path.

mod costs;
#[cfg(test)]
use beobot_map::grid::OccupancyGrid;
#[cfg(test)]
use costs::squared_distance_transform;
pub use costs::{CostMap, PathBiasParams, path_consistency_costs};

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
    /// Whether a search may start in a cell that may not be entered. Defaults to yes: a
    /// robot standing in an inflated obstacle must still be able to leave it. Grids whose
    /// rules forbid it (MovingAI benchmarks: start and goal lie on passable tiles) return
    /// `false`, and A* then reports [`AstarError::StartBlocked`].
    fn start_may_be_blocked(&self) -> bool {
        true
    }
    /// Checks that the grid's storage matches its `width × height` (a grid built from public
    /// fields may not); A* calls it before searching. Defaults to `Ok`.
    ///
    /// # Errors
    /// [`AstarError::CellCountMismatch`] when the storage does not hold `width × height`
    /// cells.
    fn check_cells(&self) -> Result<(), AstarError> {
        Ok(())
    }
}

/// Default of [`AstarSearch::max_cells`]: 2²² cells (2048 × 2048; about 135 MB of search
/// state and a few seconds for a search that expands them all), as large as the largest
/// MovingAI benchmark maps. Larger grids need [`AstarSearch::with_max_cells`].
pub const DEFAULT_MAX_CELLS: usize = 1 << 22;

/// The most cells [`AstarSearch::with_max_cells`] can allow: cell indices are 32-bit.
pub const MAX_CELLS_LIMIT: usize = (u32::MAX - 1) as usize;

/// Path costs at or above this (2⁴⁰) cannot be ordered exactly by the open list; see
/// [`AstarError::CostOverflow`].
pub const MAX_PATH_COST: f64 = (1u64 << 40) as f64;

/// A* options.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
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

/// Why A* returned no path. Each variant's message names the cause: out of the grid, start
/// blocked, goal blocked, unreachable, or a grid or cost beyond the search's limits.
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
    /// The start cell may not be entered and the grid does not allow starting in such a cell
    /// ([`CostGrid::start_may_be_blocked`]; MovingAI maps: a wall or tree tile).
    #[error("start ({0}, {1}) is blocked")]
    StartBlocked(usize, usize),
    /// The grid has more cells than [`AstarSearch::max_cells`] allows (or `width × height`
    /// overflows).
    #[error("the {width}x{height} grid exceeds the A* limit of {max_cells} cells")]
    GridTooLarge {
        /// Grid width.
        width: usize,
        /// Grid height.
        height: usize,
        /// The limit in force.
        max_cells: usize,
    },
    /// The grid's storage does not hold `width × height` cells.
    #[error("the grid declares {expected} cells but stores {actual}")]
    CellCountMismatch {
        /// `width × height`.
        expected: usize,
        /// Cells stored.
        actual: usize,
    },
    /// The goal's cheapest path costs at least [`MAX_PATH_COST`], beyond the range in which
    /// the open list orders costs exactly, so optimality could not be guaranteed. Scale the
    /// entry costs down.
    #[error("path cost reaches {cost}, beyond the A* limit of 2^40")]
    CostOverflow {
        /// The cost at which the goal was reached, rounded down (saturating).
        cost: u64,
    },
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
#[derive(Debug, Clone)]
pub struct AstarSearch {
    cells: Vec<Cell>,
    stamp: u32,
    heap: RadixHeap,
    max_cells: usize,
}

impl Default for AstarSearch {
    fn default() -> Self {
        Self::with_max_cells(DEFAULT_MAX_CELLS)
    }
}

impl AstarSearch {
    /// Empty buffers; they grow to the first grid searched, up to [`DEFAULT_MAX_CELLS`].
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Empty buffers that grow to grids of at most `max_cells` cells (`width × height`;
    /// about 32 bytes each); values above [`MAX_CELLS_LIMIT`] act as that limit. A larger
    /// grid is [`AstarError::GridTooLarge`].
    #[must_use]
    pub fn with_max_cells(max_cells: usize) -> Self {
        Self {
            cells: Vec::new(),
            stamp: 0,
            heap: RadixHeap::default(),
            max_cells: max_cells.min(MAX_CELLS_LIMIT),
        }
    }

    /// The largest grid this search accepts, in cells.
    #[must_use]
    pub fn max_cells(&self) -> usize {
        self.max_cells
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
    /// standing in an inflated obstacle must still be able to leave it) unless the grid
    /// forbids it ([`CostGrid::start_may_be_blocked`]).
    ///
    /// # Errors
    /// In the order checked: [`AstarError::GridTooLarge`] beyond [`AstarSearch::max_cells`],
    /// [`AstarError::CellCountMismatch`] from [`CostGrid::check_cells`],
    /// [`AstarError::OutOfGrid`] for a start or goal outside the grid,
    /// [`AstarError::StartBlocked`], [`AstarError::GoalBlocked`], [`AstarError::Unreachable`]
    /// when no path exists, [`AstarError::CostOverflow`] when the path costs
    /// [`MAX_PATH_COST`] or more.
    ///
    /// ```
    /// use beobot_map::movingai::MovingAiMap;
    /// use beobot_nav::astar::{AstarParams, AstarSearch};
    /// let map = MovingAiMap::parse("type octile\nheight 3\nwidth 3\nmap\n...\n.@.\n...\n")?;
    /// let p = AstarSearch::new().find(&map, (0, 0), (2, 2), &AstarParams::default())?;
    /// // Around the blocked center without cutting its corners: four straight steps.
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
        let max_cells = self.max_cells;
        let n = match w.checked_mul(h) {
            Some(n) if n <= max_cells => n,
            _ => {
                return Err(AstarError::GridTooLarge {
                    width: w,
                    height: h,
                    max_cells,
                });
            }
        };
        grid.check_cells()?;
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
        self.reset(n);
        let s = start.1 * w + start.0;
        let t = goal.1 * w + goal.0;
        if !grid.start_may_be_blocked() && self.cost_of(grid, s, start.0, start.1).is_infinite() {
            return Err(AstarError::StartBlocked(start.0, start.1));
        }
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
                // Keys of costs below the limit are exact, and every saturated key is larger,
                // so the goal popped below the limit is optimal; at or above it, it may not be.
                if g >= MAX_PATH_COST {
                    return Err(AstarError::CostOverflow {
                        cost: g as u64, // saturating cast
                    });
                }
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

#[cfg(test)]
mod tests;
