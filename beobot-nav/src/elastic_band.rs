//! The modified elastic band of dissertation 5.2.2.3 (eqs. 5.10–5.12), after Quinlan &
//! Khatib 1993: the A* path is deformed against the current laser points.
//!
//! Every interior path point `k` is updated `t_max = 20` times (the end points stay fixed):
//!
//! * eq. 5.10, attraction `A = (P[k+1] + P[k-1]) / 2 - P[k]` straightens the path;
//! * eq. 5.11, repulsion `R = C/|C| * (m - |C|)/|C|` with `C = P[k] - closestObs(P[k])`,
//!   distances in grid cells, `m = 5`, and `R = 0` beyond `m`; the robot is modelled as a
//!   square, so `|C|` is the distance from the obstacle to the square centred at `P[k]`;
//! * eq. 5.12, `P[k] += W_t (A/3 + 2R/3)` with `W_t = 0.2 (1 - t/t_max)` (0.2 down to 0.01).
//!
//! The dissertation calls the weight of eq. 5.11 "exponential" although it is hyperbolic; we
//! implement the formula as printed and cap its magnitude at 2 cells, which is what the
//! Beobot code returns for `|C| = 0` (algorithms.md A20). Updates are simultaneous (Jacobi).
//! A move that would put an obstacle inside the footprint of a point whose footprint was free
//! is refused (the point keeps its place for that iteration), so the band never drives the
//! path into an obstacle. The footprint stays axis-aligned with the robot frame: the local
//! grid is robot-centric, and the path's first metres, which the DWA uses, run close to the
//! robot's heading.
//!
//! Frame: robot frame, x forward, y left, metres, for the path and the laser points alike.

use nalgebra::{Point2, Vector2};

use crate::NavError;
use crate::error::{check_non_negative, check_points, check_positive};
use crate::footprint::Footprint;

/// Parameters of [`elastic_band`]. `Default` holds the values of dissertation 5.2.2.3.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ElasticBandParams {
    /// `t_max`, the number of update rounds (5.2.2.3: 20). 0 returns the path unchanged.
    pub iterations: u32,
    /// `W_0`, the step weight of the first round; `W_t = W_0 (1 - t/t_max)` (eq. 5.12: 0.2).
    pub initial_weight: f32,
    /// `m`, the largest obstacle distance that still repels, in cells (eq. 5.11: 5).
    pub influence_cells: f32,
    /// Size of one grid cell in metres: eq. 5.11 measures `|C|` in cells (5.2.2: 0.15 m).
    pub cell_size_m: f32,
    /// Cap on the repulsion magnitude, in cells (Beobot code: 2 when `|C| = 0`; A20).
    pub max_repulsion_cells: f32,
    /// Share of the attraction in eq. 5.12 (1/3).
    pub attraction_share: f32,
    /// Share of the repulsion in eq. 5.12 (2/3).
    pub repulsion_share: f32,
}

impl Default for ElasticBandParams {
    fn default() -> Self {
        Self {
            iterations: 20,
            initial_weight: 0.2,
            influence_cells: 5.0,
            cell_size_m: 0.15,
            max_repulsion_cells: 2.0,
            attraction_share: 1.0 / 3.0,
            repulsion_share: 2.0 / 3.0,
        }
    }
}

impl ElasticBandParams {
    /// The same parameters with `t_max` set to `iterations`.
    #[must_use]
    pub fn with_iterations(mut self, iterations: u32) -> Self {
        self.iterations = iterations;
        self
    }

    fn validate(&self) -> Result<(), NavError> {
        check_non_negative("initial_weight", self.initial_weight)?;
        check_positive("influence_cells", self.influence_cells)?;
        check_positive("cell_size_m", self.cell_size_m)?;
        check_non_negative("max_repulsion_cells", self.max_repulsion_cells)?;
        check_non_negative("attraction_share", self.attraction_share)?;
        check_non_negative("repulsion_share", self.repulsion_share)
    }
}

/// The deformed path returned by [`elastic_band`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ElasticBand {
    /// The deformed path, robot frame, metres; same length and end points as the input.
    pub path: Vec<Point2<f32>>,
    /// How many point updates were refused because they would have moved an obstacle into
    /// the footprint (summed over all rounds).
    pub rejected_moves: usize,
}

/// Deforms `path` (e.g. the A* path converted to metres) away from the laser points
/// `obstacles` by eqs. 5.10–5.12, with `footprint` as the robot body.
///
/// * `path`: robot frame, metres, at least one point. Paths of one or two points have no
///   interior point and come back unchanged.
/// * `obstacles`: laser end points, robot frame, metres; may be empty (pure smoothing).
///
/// # Errors
/// [`NavError::EmptyInput`] for an empty path, [`NavError::NonFinite`] for a NaN or infinite
/// coordinate in either slice, [`NavError::InvalidParameter`] for a negative weight or a
/// non-positive cell size or influence radius.
///
/// # Example
/// ```
/// use beobot_nav::elastic_band::{elastic_band, ElasticBandParams};
/// use beobot_nav::footprint::Footprint;
/// use nalgebra::Point2;
/// // One round on a kinked three-point path without obstacles: eq. 5.10 gives
/// // A = (0, -0.3), eq. 5.12 moves the middle point by 0.2 * A / 3.
/// let path = [Point2::new(0.0, 0.0), Point2::new(1.0, 0.3), Point2::new(2.0, 0.0)];
/// let band = elastic_band(&path, &[], &Footprint::default(),
///     &ElasticBandParams::default().with_iterations(1)).unwrap();
/// assert!((band.path[1].y - 0.28).abs() < 1e-6);
/// assert_eq!(band.path[0], path[0]);
/// ```
pub fn elastic_band(
    path: &[Point2<f32>],
    obstacles: &[Point2<f32>],
    footprint: &Footprint,
    params: &ElasticBandParams,
) -> Result<ElasticBand, NavError> {
    if path.is_empty() {
        return Err(NavError::EmptyInput { what: "path" });
    }
    check_points("path", path)?;
    check_points("obstacles", obstacles)?;
    params.validate()?;
    check_positive("footprint.half_length_m", footprint.half_length_m)?;
    check_positive("footprint.half_width_m", footprint.half_width_m)?;

    let mut current = path.to_vec();
    let mut rejected_moves = 0;
    if path.len() < 3 || params.iterations == 0 {
        return Ok(ElasticBand {
            path: current,
            rejected_moves,
        });
    }
    let influence_m = params.influence_cells * params.cell_size_m;
    let index = Buckets::new(
        obstacles,
        footprint.half_length_m.max(footprint.half_width_m) + influence_m,
    );
    let mut next = current.clone();
    let t_max = params.iterations as f32;
    for t in 0..params.iterations {
        let w = params.initial_weight * (1.0 - t as f32 / t_max);
        for k in 1..current.len() - 1 {
            let p = current[k];
            // Eq. 5.10.
            let a = (current[k + 1].coords + current[k - 1].coords) / 2.0 - p.coords;
            // Eq. 5.11, computed in cells and converted back to metres.
            let r = repulsion(&index, footprint, p, params) * params.cell_size_m;
            // Eq. 5.12.
            let candidate = p + w * (params.attraction_share * a + params.repulsion_share * r);
            next[k] = if index.any_inside(footprint, candidate) && !index.any_inside(footprint, p) {
                rejected_moves += 1;
                p
            } else {
                candidate
            };
        }
        std::mem::swap(&mut current, &mut next);
    }
    Ok(ElasticBand {
        path: current,
        rejected_moves,
    })
}

/// Eq. 5.11 in cells for the footprint centred at `p`: zero when no obstacle lies within
/// `m` cells of the square.
fn repulsion(
    index: &Buckets,
    footprint: &Footprint,
    p: Point2<f32>,
    params: &ElasticBandParams,
) -> Vector2<f32> {
    let Some((c, obstacle)) = index.closest(footprint, p) else {
        return Vector2::zeros();
    };
    let dist_cells = c.norm() / params.cell_size_m;
    if dist_cells > params.influence_cells {
        return Vector2::zeros();
    }
    if dist_cells <= 0.0 {
        // The obstacle is inside the square: push the centre straight away from it.
        let away = p - obstacle;
        let n = away.norm();
        return if n > 0.0 {
            away / n * params.max_repulsion_cells
        } else {
            Vector2::zeros()
        };
    }
    let magnitude =
        ((params.influence_cells - dist_cells) / dist_cells).min(params.max_repulsion_cells);
    c / c.norm() * magnitude
}

/// A uniform bucket grid over the laser points so that each query reads only the 3 x 3
/// buckets around it. The bucket side is the largest distance at which a point matters.
#[derive(Debug)]
struct Buckets {
    origin: Point2<f32>,
    side: f32,
    nx: usize,
    ny: usize,
    starts: Vec<u32>,
    points: Vec<Point2<f32>>,
}

impl Buckets {
    /// At most this many buckets per axis; a scan spread further gets larger buckets.
    const MAX_PER_AXIS: usize = 128;

    fn new(points: &[Point2<f32>], reach: f32) -> Self {
        let mut min = Point2::new(f32::INFINITY, f32::INFINITY);
        let mut max = Point2::new(f32::NEG_INFINITY, f32::NEG_INFINITY);
        for p in points {
            min = min.inf(p);
            max = max.sup(p);
        }
        if points.is_empty() {
            min = Point2::origin();
            max = Point2::origin();
        }
        let extent = (max.x - min.x).max(max.y - min.y);
        let side = reach.max(extent / Self::MAX_PER_AXIS as f32).max(1e-3);
        let nx = ((max.x - min.x) / side) as usize + 1;
        let ny = ((max.y - min.y) / side) as usize + 1;
        let cell_of = |p: &Point2<f32>| {
            let cx = (((p.x - min.x) / side) as usize).min(nx - 1);
            let cy = (((p.y - min.y) / side) as usize).min(ny - 1);
            cy * nx + cx
        };
        let mut starts = vec![0u32; nx * ny + 1];
        for p in points {
            starts[cell_of(p) + 1] += 1;
        }
        for i in 0..nx * ny {
            starts[i + 1] += starts[i];
        }
        let mut fill = starts.clone();
        let mut sorted = vec![Point2::origin(); points.len()];
        for p in points {
            let c = cell_of(p);
            sorted[fill[c] as usize] = *p;
            fill[c] += 1;
        }
        Self {
            origin: min,
            side,
            nx,
            ny,
            starts,
            points: sorted,
        }
    }

    /// Calls `f` on every point in the 3 x 3 buckets around `p`.
    fn for_near(&self, p: Point2<f32>, mut f: impl FnMut(Point2<f32>)) {
        let fx = ((p.x - self.origin.x) / self.side).floor();
        let fy = ((p.y - self.origin.y) / self.side).floor();
        // Outside the grid by more than one bucket: nothing is near.
        if fx < -1.0 || fy < -1.0 || fx > self.nx as f32 || fy > self.ny as f32 {
            return;
        }
        let (cx, cy) = (fx as i64, fy as i64);
        for y in (cy - 1).max(0)..=(cy + 1).min(self.ny as i64 - 1) {
            let row = y as usize * self.nx;
            let x0 = (cx - 1).max(0) as usize;
            let x1 = (cx + 1).min(self.nx as i64 - 1);
            if x1 < x0 as i64 {
                continue;
            }
            let lo = self.starts[row + x0] as usize;
            let hi = self.starts[row + x1 as usize + 1] as usize;
            for &o in &self.points[lo..hi] {
                f(o);
            }
        }
    }

    /// The vector `C` from the closest obstacle to the footprint at `p`, and that obstacle.
    fn closest(
        &self,
        footprint: &Footprint,
        p: Point2<f32>,
    ) -> Option<(Vector2<f32>, Point2<f32>)> {
        let mut best: Option<(f32, Vector2<f32>, Point2<f32>)> = None;
        self.for_near(p, |o| {
            let off = footprint.offset_to(Point2::from(o - p));
            let d2 = off.norm_squared();
            if best.is_none_or(|(b, _, _)| d2 < b) {
                best = Some((d2, -off, o));
            }
        });
        best.map(|(_, c, o)| (c, o))
    }

    /// Whether any obstacle lies inside the footprint centred at `p`.
    fn any_inside(&self, footprint: &Footprint, p: Point2<f32>) -> bool {
        let mut hit = false;
        self.for_near(p, |o| hit |= footprint.contains(Point2::from(o - p)));
        hit
    }
}

#[cfg(test)]
mod tests;
