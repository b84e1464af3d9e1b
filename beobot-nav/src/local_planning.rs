//! The per-frame local planning of dissertation 5.2.2.3 on a [`LocalGrid`]: blur the discrete
//! map (eq. 5.8), run A* with the path-consistency cost F (eq. 5.9) to the goal in the border
//! ring, deform the path with the elastic band against the laser points (eqs. 5.10–5.12) and
//! pick the motor command with the dynamic window approach, aimed along the smoothed path at
//! its farthest point in a clear straight line ([`LocalPlanParams::sight_m`]). When A* finds
//! no path, the straight-ahead fallback decides between driving on and spinning in place.

use beobot_map::blur::{BlurParams, blurred};
use beobot_map::grid::{OCCUPIED, OccupancyGrid};
use beobot_map::local_grid::{LocalGrid, RingCell};
use nalgebra::Point2;

use crate::NavError;
use crate::astar::{
    AstarError, AstarParams, AstarSearch, CostGrid, PathBiasParams, path_consistency_costs,
};
use crate::dwa::{DwaCommand, DwaGoal, DwaParams, Velocity, dwa_command};
use crate::elastic_band::{ElasticBandParams, elastic_band};
use crate::error::{check_len, check_non_negative, check_points, check_range};
use crate::fallback::{Fallback, straight_ahead};
use crate::footprint::Footprint;

/// Largest [`BlurParams::n_size`] [`plan_local`] accepts: eq. 5.8 costs `(2n + 1)²` per
/// occupied cell, and 32 cells (4.8 m at 15 cm) is eight times the dissertation's 4.
pub const MAX_BLUR_N_SIZE: usize = beobot_map::blur::MAX_N_SIZE;

/// Everything the local planner is tuned by; `Default` is the dissertation's set-up.
///
/// Limits, checked by [`plan_local`] before any work: `blur.n_size` at most
/// [`MAX_BLUR_N_SIZE`], `blur.unknown_value` in `[0, 1]`, the local grid plus its ring at
/// most [`AstarSearch::max_cells`] cells, and the limits of [`PathBiasParams`],
/// [`ElasticBandParams`], [`DwaParams`] and [`Footprint::validate`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct LocalPlanParams {
    /// Eq. 5.8.
    pub blur: BlurParams,
    /// Eq. 5.9.
    pub bias: PathBiasParams,
    /// A* options.
    pub astar: AstarParams,
    /// Eqs. 5.10–5.12.
    pub band: ElasticBandParams,
    /// The dynamic window.
    pub dwa: DwaParams,
    /// Robot body, for the band and the DWA arcs (default 0.6 m square).
    pub footprint: Footprint,
    /// The DWA is aimed at the farthest point of the smoothed path, at most this far from
    /// the robot, that the footprint reaches in a straight line without an occupied cell
    /// within its half width, meters; 0 aims along the path's first step alone. 5.2.2.3
    /// follows the smoothed path's first step, but an A* path on the 8-connected grid
    /// starts with a 45° diagonal towards any goal that lies even one cell to the side,
    /// and in free space the band leaves it there: the first step alone swings the robot
    /// 45° off a road that is 5° off its heading, and the path runs on parallel to the
    /// straight line to the goal after its diagonal (ours: 7.5 m, the whole path to the
    /// ring goal 7.35 m ahead of the default local grid's robot cell, the `long(g)` of
    /// eq. 5.7).
    pub sight_m: f32,
}

impl Default for LocalPlanParams {
    fn default() -> Self {
        Self {
            blur: BlurParams::default(),
            bias: PathBiasParams::default(),
            astar: AstarParams::default(),
            band: ElasticBandParams::default(),
            dwa: DwaParams::default(),
            footprint: Footprint::default(),
            sight_m: 7.5,
        }
    }
}

/// One frame's planning input.
#[derive(Debug, Clone, Copy)]
pub struct LocalPlanInput<'a> {
    /// The discrete local map D, already updated with this frame's scan.
    pub grid: &'a LocalGrid,
    /// This frame's laser end points, robot frame, meters (obstacles for the band and DWA).
    pub obstacles: &'a [Point2<f32>],
    /// Goal cell, usually in the border ring ([`LocalGrid::border_goal`]).
    pub goal: RingCell,
    /// The previous frame's path cells (`(col, row)` inside the map) for the eq. 5.9 bias;
    /// empty for none.
    pub previous_path: &'a [(usize, usize)],
    /// The robot's current velocity.
    pub velocity: Velocity,
    /// Added to the DWA goal heading (the direction to the smoothed path's farthest point
    /// in sight, [`LocalPlanParams::sight_m`]), radians, counter-clockwise positive: the
    /// lateral correction of eq. 5.7 times a gain (the Beobot code's 2.5;
    /// [`crate::navigator::NavigatorParams::lateral_gain`]); 0 for none.
    pub heading_offset_rad: f32,
}

/// What the robot should do this frame.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LocalCommand {
    /// Follow the DWA command along the smoothed path.
    Dwa(DwaCommand),
    /// A* found no path: the 5.2.2.3 fallback.
    Fallback(Fallback),
}

/// The planner's output for one frame.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LocalPlan {
    /// A* path cells inside the map, robot cell first (feed back as `previous_path`).
    pub path_cells: Vec<(usize, usize)>,
    /// The A* path in meters (robot frame), goal ring cell included.
    pub path_m: Vec<Point2<f32>>,
    /// The elastic-band path, meters.
    pub band_m: Vec<Point2<f32>>,
    /// A* cost (f64 sum of step lengths and F values).
    pub cost: f64,
    /// A* node expansions.
    pub expanded: usize,
    /// The command.
    pub command: LocalCommand,
}

/// A cost grid one cell larger on every side: ring cells are blocked except the goal.
struct Ringed<'a, G> {
    inner: &'a G,
    goal: (usize, usize),
}

impl<G: CostGrid> CostGrid for Ringed<'_, G> {
    const CHEAP_ENTRY_COST: bool = G::CHEAP_ENTRY_COST;
    // Saturating: an absurd inner size then fails A*'s cell limit instead of wrapping.
    fn width(&self) -> usize {
        self.inner.width().saturating_add(2)
    }
    fn height(&self) -> usize {
        self.inner.height().saturating_add(2)
    }
    fn check_cells(&self) -> Result<(), AstarError> {
        self.inner.check_cells()
    }
    fn entry_cost(&self, col: usize, row: usize) -> Option<f64> {
        let (w, h) = (self.inner.width(), self.inner.height());
        if col == 0 || row == 0 || col > w || row > h {
            return ((col, row) == self.goal).then_some(0.0);
        }
        self.inner.entry_cost(col - 1, row - 1)
    }
}

/// Runs one frame of 5.2.2.3 planning. `search` holds reusable A* buffers.
///
/// All parameters and inputs are checked before any work, so a bad one fails the same way
/// whether or not A* finds a path.
///
/// # Errors
/// [`NavError::InvalidParameter`] for a goal outside the map and its ring or a parameter out
/// of its range (see [`LocalPlanParams`]); [`NavError::NonFinite`] for a non-finite obstacle
/// or velocity; [`NavError::TooLarge`] for more than
/// [`crate::MAX_OBSTACLES`] obstacles; [`NavError::Search`] when A* fails for
/// a reason other than "no path" (grid beyond [`AstarSearch::max_cells`], cost overflow); and the
/// errors of [`elastic_band`] and [`dwa_command`] ([`NavError::NoAdmissibleCommand`] when
/// every arc collides).
///
/// ```
/// use beobot_map::grid::LaserScan;
/// use beobot_map::local_grid::{LocalGrid, LocalGridParams};
/// use beobot_nav::astar::AstarSearch;
/// use beobot_nav::dwa::Velocity;
/// use beobot_nav::local_planning::{plan_local, LocalCommand, LocalPlanInput, LocalPlanParams};
/// use nalgebra::Isometry2;
/// let mut grid = LocalGrid::new(&LocalGridParams::default())?;
/// // A corridor: walls 1.5 m either side, seen by a 181-beam scan.
/// let ranges: Vec<f32> = (0..181)
///     .map(|i| {
///         let a = (i as f32 - 90.0).to_radians();
///         if a.sin().abs() > 1e-3 { (1.5 / a.sin().abs()).min(30.0) } else { 30.0 }
///     })
///     .collect();
/// let scan = LaserScan::evenly_spaced(ranges, -std::f32::consts::FRAC_PI_2, 1f32.to_radians(), 0.03, 30.0);
/// grid.update_from_scan(&scan, &Isometry2::identity())?;
/// let obstacles = scan.points();
/// let input = LocalPlanInput {
///     grid: &grid, obstacles: &obstacles, goal: grid.border_goal(0.0),
///     previous_path: &[], velocity: Velocity::new(0.5, 0.0), heading_offset_rad: 0.0,
/// };
/// let plan = plan_local(&input, &LocalPlanParams::default(), &mut AstarSearch::new())?;
/// let LocalCommand::Dwa(cmd) = plan.command else { panic!("corridor has a path") };
/// assert!(cmd.velocity.v_mps > 0.0 && cmd.velocity.w_radps.abs() < 0.2);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn plan_local(
    input: &LocalPlanInput<'_>,
    params: &LocalPlanParams,
    search: &mut AstarSearch,
) -> Result<LocalPlan, NavError> {
    let grid = input.grid;
    let (w, h) = (grid.width(), grid.height());
    let goal = input.goal;
    let inside = |v: i32, n: usize| v >= -1 && i64::from(v) <= n as i64;
    if !(inside(goal.col, w) && inside(goal.row, h)) {
        return Err(NavError::InvalidParameter {
            name: "goal",
            reason: "outside the local map and its border ring",
        });
    }
    validate(input, params, search.max_cells())?;
    let discrete: &OccupancyGrid = grid.discrete();
    let b = blurred(discrete, &params.blur)?;
    let f = path_consistency_costs(discrete, &b, input.previous_path, &params.bias)?;
    let padded_goal = ((goal.col + 1) as usize, (goal.row + 1) as usize);
    let ringed = Ringed {
        inner: &f,
        goal: padded_goal,
    };
    let (rc, rr) = grid.robot_cell();
    let found = search.find(&ringed, (rc + 1, rr + 1), padded_goal, &params.astar);
    let path = match found {
        Ok(p) => p,
        // No path, or the goal cell itself is occupied: the 5.2.2.3 fallback.
        Err(e @ (AstarError::Unreachable { .. } | AstarError::GoalBlocked(..))) => {
            let expanded = match e {
                AstarError::Unreachable { expanded } => expanded,
                _ => 0,
            };
            let fb = straight_ahead(
                grid,
                2.0 * params.footprint.half_width_m,
                2.0 * params.footprint.half_length_m,
            )?;
            return Ok(LocalPlan {
                path_cells: Vec::new(),
                path_m: Vec::new(),
                band_m: Vec::new(),
                cost: f64::INFINITY,
                expanded,
                command: LocalCommand::Fallback(fb),
            });
        }
        Err(e) => return Err(NavError::Search(e)),
    };
    let path_m: Vec<Point2<f32>> = path
        .cells
        .iter()
        .map(|&(c, r)| grid.cell_center(c as i32 - 1, r as i32 - 1))
        .collect();
    let path_cells = path
        .cells
        .iter()
        .filter(|&&(c, r)| c >= 1 && r >= 1 && c <= w && r <= h)
        .map(|&(c, r)| (c - 1, r - 1))
        .collect();
    let band = elastic_band(&path_m, input.obstacles, &params.footprint, &params.band)?;
    // 5.2.2.3: the command follows the smoothed path, towards its farthest point in
    // sight (see `LocalPlanParams::sight_m`).
    let heading = sight_heading(
        &band.path,
        grid,
        params.footprint.half_width_m,
        params.sight_m,
    ) + input.heading_offset_rad;
    let cmd = dwa_command(
        input.velocity,
        DwaGoal::Heading(heading),
        input.obstacles,
        &params.footprint,
        &params.dwa,
    )?;
    Ok(LocalPlan {
        path_cells,
        path_m,
        band_m: band.path,
        cost: path.cost,
        expanded: path.expanded,
        command: LocalCommand::Dwa(cmd),
    })
}

/// The checks of [`plan_local`] that do not depend on A*'s result.
fn validate(
    input: &LocalPlanInput<'_>,
    params: &LocalPlanParams,
    max_cells: usize,
) -> Result<(), NavError> {
    let (w, h) = (input.grid.width(), input.grid.height());
    let cells = w
        .checked_add(2)
        .zip(h.checked_add(2))
        .and_then(|(a, b)| a.checked_mul(b));
    if cells.is_none_or(|n| n > max_cells) {
        return Err(NavError::Search(AstarError::GridTooLarge {
            width: w.saturating_add(2),
            height: h.saturating_add(2),
            max_cells,
        }));
    }
    check_non_negative("sight_m", params.sight_m)?;
    // The same bounds as beobot-map's BlurParams::validate, named as this crate's fields.
    if params.blur.n_size > MAX_BLUR_N_SIZE {
        return Err(NavError::InvalidParameter {
            name: "blur.n_size",
            reason: "must be <= MAX_BLUR_N_SIZE (32)",
        });
    }
    check_range(
        "blur.unknown_value",
        params.blur.unknown_value,
        0.0,
        1.0,
        "must be in [0, 1]",
    )?;
    check_non_negative("bias.cap", params.bias.cap)?;
    check_non_negative(
        "bias.obstacle_clearance_cells",
        params.bias.obstacle_clearance_cells,
    )?;
    params.band.validate()?;
    params.dwa.validate()?;
    params.footprint.validate()?;
    check_len("obstacles", input.obstacles.len(), crate::MAX_OBSTACLES)?;
    check_points("obstacles", input.obstacles)?;
    crate::dwa::check_velocity("velocity", input.velocity)?;
    crate::error::check_finite("heading_offset_rad", input.heading_offset_rad)
}

/// The direction, robot frame, from the path's first point to its farthest point within
/// `sight_m` of it that a body `half_width_m` to either side reaches in a straight line
/// without an occupied cell of `grid`; the first step's direction when no later point is in
/// sight (or `sight_m` is 0), 0 for a path of one point.
fn sight_heading(path: &[Point2<f32>], grid: &LocalGrid, half_width_m: f32, sight_m: f32) -> f32 {
    let Some((&start, rest)) = path.split_first() else {
        return 0.0;
    };
    let Some(&first) = rest.first() else {
        return 0.0;
    };
    let res = grid.resolution();
    // Cells to either side (0 for a negative half width, whose distance test fails).
    let k = (half_width_m / res).ceil() as usize;
    let discrete = grid.discrete();
    // Most samples lie far from every occupied cell: one look-up in the occupied cells
    // dilated by the square of `k` settles them, and only the rest are tested exactly.
    let near = dilated_occupied(discrete, k);
    let occupied = |p: Point2<f32>| {
        let Some((c, r)) = grid.cell_of(p) else {
            return false;
        };
        if !near[r * discrete.width() + c] {
            return false;
        }
        // The cells within `k` of (c, r), clipped to the map, read row by row.
        let (w, h) = (discrete.width(), discrete.height());
        let (c0, c1) = (c.saturating_sub(k), c.saturating_add(k).min(w - 1));
        let (r0, r1) = (r.saturating_sub(k), r.saturating_add(k).min(h - 1));
        let cells = discrete.cells();
        (r0..=r1).any(|rr| {
            let row = &cells[rr * w..(rr + 1) * w];
            (c0..=c1).any(|cc| {
                // The cell's value first: most cells are free, and the distance is then
                // not needed.
                row[cc] >= OCCUPIED
                    && (grid.cell_center(cc as i32, rr as i32) - p).norm() <= half_width_m
            })
        })
    };
    let clear = |end: Point2<f32>| {
        let d = end - start;
        let n = ((d.norm() / (0.5 * res)).ceil() as usize).max(1);
        (1..=n).all(|k| !occupied(start + d * (k as f32 / n as f32)))
    };
    let mut aim = first;
    for &p in rest.iter().skip(1) {
        if (p - start).norm() > sight_m || !clear(p) {
            break;
        }
        aim = p;
    }
    let d = aim - start;
    d.y.atan2(d.x)
}

/// Per cell of `grid` (row-major): whether an occupied cell lies within `reach` cells of it
/// in both directions (the square of side `2 reach + 1`, clipped to the grid): the
/// occupied cells dilated along the rows, then along the columns, each by a forward and a
/// backward sweep that counts the cells since the last occupied one.
fn dilated_occupied(grid: &OccupancyGrid, reach: usize) -> Vec<bool> {
    let w = grid.width();
    let reach = u32::try_from(reach)
        .unwrap_or(u32::MAX - 1)
        .min(u32::MAX - 1);
    let far = reach + 1;
    let step = |since: u32, hit: bool| if hit { 0 } else { since.saturating_add(1) };
    let mut rows: Vec<bool> = grid.cells().iter().map(|&v| v >= OCCUPIED).collect();
    let mut fwd = vec![false; w];
    for row in rows.chunks_exact_mut(w) {
        let mut since = far;
        for (&hit, f) in row.iter().zip(fwd.iter_mut()) {
            since = step(since, hit);
            *f = since <= reach;
        }
        since = far;
        for (cell, &f) in row.iter_mut().zip(fwd.iter()).rev() {
            since = step(since, *cell);
            *cell = f || since <= reach;
        }
    }
    let mut out = vec![false; rows.len()];
    let mut since = vec![far; w];
    for (src, dst) in rows.chunks_exact(w).zip(out.chunks_exact_mut(w)) {
        for ((s, &hit), d) in since.iter_mut().zip(src).zip(dst) {
            *s = step(*s, hit);
            *d = *s <= reach;
        }
    }
    since.fill(far);
    for (src, dst) in rows.chunks_exact(w).zip(out.chunks_exact_mut(w)).rev() {
        for ((s, &hit), d) in since.iter_mut().zip(src).zip(dst) {
            *s = step(*s, hit);
            *d |= *s <= reach;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use beobot_map::grid::{LaserScan, OCCUPIED};
    use beobot_map::local_grid::LocalGridParams;
    use nalgebra::{Isometry2, Vector2};
    use std::f32::consts::FRAC_PI_4;

    fn corridor_scan(half_width: f32) -> LaserScan {
        let ranges: Vec<f32> = (0..181)
            .map(|i| {
                let a = (i as f32 - 90.0).to_radians();
                if a.sin().abs() > 1e-3 {
                    (half_width / a.sin().abs()).min(30.0)
                } else {
                    30.0
                }
            })
            .collect();
        LaserScan::evenly_spaced(
            ranges,
            -std::f32::consts::FRAC_PI_2,
            1f32.to_radians(),
            0.03,
            30.0,
        )
    }

    #[test]
    fn straight_corridor_goes_straight_to_the_ring_goal() {
        let mut grid = LocalGrid::new(&LocalGridParams::default()).unwrap();
        let scan = corridor_scan(1.5);
        grid.update_from_scan(&scan, &Isometry2::identity())
            .unwrap();
        let obstacles = scan.points();
        let input = LocalPlanInput {
            grid: &grid,
            obstacles: &obstacles,
            goal: grid.border_goal(0.0),
            previous_path: &[],
            velocity: Velocity::new(0.5, 0.0),
            heading_offset_rad: 0.0,
        };
        let plan =
            plan_local(&input, &LocalPlanParams::default(), &mut AstarSearch::new()).unwrap();
        // Straight up column 32 from row 48 to the ring row -1: 49 unit steps, free cells with
        // B = 0 (walls are 10 cells away, beyond n_size = 4).
        assert_eq!(plan.cost, 49.0);
        assert_eq!(plan.path_cells.len(), 49);
        assert!(plan.path_cells.iter().all(|&(c, _)| c == 32));
        assert!((plan.path_m.last().unwrap().x - 7.35).abs() < 1e-4);
    }

    #[test]
    fn walled_in_robot_falls_back() {
        let mut grid = LocalGrid::new(&LocalGridParams::default()).unwrap();
        for c in 0..64 {
            grid.discrete_mut().set(c, 40, OCCUPIED);
        }
        let input = LocalPlanInput {
            grid: &grid,
            obstacles: &[],
            goal: grid.border_goal(0.0),
            previous_path: &[],
            velocity: Velocity::default(),
            heading_offset_rad: 0.0,
        };
        let plan =
            plan_local(&input, &LocalPlanParams::default(), &mut AstarSearch::new()).unwrap();
        // Unknown cells behind the robot are enterable (0.99), but the wall spans the map, so
        // the goal is cut off. 7 free rows = 1.05 m < two robot lengths (1.2 m): spin.
        assert_eq!(plan.command, LocalCommand::Fallback(Fallback::Spin));
        let bad = LocalPlanInput {
            goal: RingCell { col: 70, row: 0 },
            ..input
        };
        assert!(plan_local(&bad, &LocalPlanParams::default(), &mut AstarSearch::new()).is_err());
    }

    fn open_grid() -> LocalGrid {
        let mut grid = LocalGrid::new(&LocalGridParams::default()).unwrap();
        let scan = LaserScan::evenly_spaced(vec![f32::INFINITY; 271], -2.356, 0.01745, 0.03, 30.0);
        grid.update_from_scan(&scan, &Isometry2::identity())
            .unwrap();
        grid
    }

    #[test]
    fn a_goal_slightly_to_the_side_is_aimed_at_not_taken_at_45_degrees() {
        // Free space, the goal 0.1 rad to the left: the A* path starts with a diagonal step;
        // aiming along it alone turned the robot at the largest rate.
        let grid = open_grid();
        let plan = |sight_m| {
            let input = LocalPlanInput {
                grid: &grid,
                obstacles: &[],
                goal: grid.border_goal(0.1),
                previous_path: &[],
                velocity: Velocity::new(0.7, 0.0),
                heading_offset_rad: 0.0,
            };
            let params = LocalPlanParams {
                sight_m,
                ..LocalPlanParams::default()
            };
            let plan = plan_local(&input, &params, &mut AstarSearch::new()).unwrap();
            let LocalCommand::Dwa(cmd) = &plan.command else {
                panic!("free space has a path")
            };
            let w = cmd.velocity.w_radps;
            (plan, w)
        };
        let (first_step, w_first) = plan(0.0);
        let b = &first_step.band_m;
        assert!(((b[1].y - b[0].y).atan2(b[1].x - b[0].x) - FRAC_PI_4).abs() < 1e-3);
        assert!(w_first > 0.9, "{w_first}");
        let (_, w) = plan(7.5);
        // 0.1 rad over the 0.8 s DWA horizon: about 0.13 rad/s, one 0.1 rad/s step.
        assert!(w > 0.0 && w <= 0.25, "{w}");
        // The farthest point in sight: the goal (one cell's rounding off 0.1 rad).
        let h = sight_heading(&first_step.path_m, &grid, 0.35, 7.5);
        assert!((h - 0.1).abs() < 0.03, "{h}");
    }

    #[test]
    fn the_aim_never_passes_an_occupied_cell() {
        // A path straight on for 2 m, then bending left to (3, 0.6); an occupied cell 1.5 m
        // ahead and 0.45 m left, on the straight line to the far end: the aim stops short
        // of the end, at a point whose line keeps the 0.35 m half width clear of the cell.
        let mut grid = open_grid();
        let wall = Point2::new(1.5, 0.45);
        let (c, r) = grid.cell_of(wall).unwrap();
        grid.discrete_mut().set(c, r, OCCUPIED);
        let path: Vec<Point2<f32>> = (0..=20)
            .map(|k| Point2::new(0.15 * k as f32, 0.0))
            .collect();
        let bent: Vec<Point2<f32>> = path
            .iter()
            .map(|p| Point2::new(p.x, if p.x > 2.0 { 0.6 * (p.x - 2.0) } else { 0.0 }))
            .collect();
        let h = sight_heading(&bent, &grid, 0.35, 3.0);
        let end = bent.last().unwrap();
        // The far end is not in sight...
        assert!(h < end.y.atan2(end.x) - 0.05, "{h}");
        // ...and whatever is aimed at keeps the line clear of it.
        let q = grid.cell_center(c as i32, r as i32);
        let dir = Vector2::new(h.cos(), h.sin());
        let along = q.coords.dot(&dir).max(0.0);
        assert!((q.coords - dir * along).norm() > 0.3, "{h}");
        // Straight ahead with nothing in the way: straight ahead.
        assert!(sight_heading(&path, &open_grid(), 0.35, 3.0).abs() < 1e-6);
        // One point: no direction to take.
        assert_eq!(sight_heading(&path[..1], &grid, 0.35, 3.0), 0.0);
    }

    proptest::proptest! {
        #[test]
        fn the_dilated_mask_is_the_square_neighborhood_test(
            w in 1usize..12,
            h in 1usize..12,
            reach in 0usize..5,
            seed in proptest::collection::vec(proptest::bool::weighted(0.1), 144),
        ) {
            let mut g = OccupancyGrid::new(w, h, 0.15, Point2::origin()).unwrap();
            for r in 0..h {
                for c in 0..w {
                    if seed[r * 12 + c] {
                        g.set(c, r, OCCUPIED);
                    }
                }
            }
            let mask = dilated_occupied(&g, reach);
            for r in 0..h {
                for c in 0..w {
                    let brute = (r.saturating_sub(reach)..(r + reach + 1).min(h)).any(|rr| {
                        (c.saturating_sub(reach)..(c + reach + 1).min(w))
                            .any(|cc| g.get(cc, rr).is_some_and(|v| v >= OCCUPIED))
                    });
                    proptest::prop_assert_eq!(mask[r * w + c], brute, "({}, {})", c, r);
                }
            }
        }
    }
}
