//! The modified elastic band of dissertation 5.2.2.3 (eqs. 5.10–5.12), after Quinlan &
//! Khatib 1993: the A* path is deformed against the current laser points.
//!
//! Every interior path point `k` is updated `t_max = 20` times (the end points stay fixed):
//!
//! * eq. 5.10, attraction `A = (P[k+1] + P[k-1]) / 2 - P[k]` straightens the path;
//! * eq. 5.11, repulsion `R = C/|C| * (m - |C|)/|C|` with `C = P[k] - closestObs(P[k])`,
//!   distances in grid cells, `m = 5`, and `R = 0` beyond `m`; the robot is modelled as a
//!   square, so `|C|` is the distance from the obstacle to the square centerd at `P[k]`;
//! * eq. 5.12, `P[k] += W_t (A/3 + 2R/3)` with `W_t = 0.2 (1 - t/t_max)` (0.2 down to 0.01).
//!
//! The dissertation calls the weight of eq. 5.11 "exponential" although it is hyperbolic; we
//! implement the formula as printed and cap its magnitude at 2 cells, which is what the
//! Beobot code returns for `|C| = 0`; when obstacles lie inside the
//! square, the one nearest its center counts and pushes the center straight away from it.
//! Updates are simultaneous (Jacobi).
//! A move that would put an obstacle inside the footprint of a point whose footprint was free
//! is refused (the point keeps its place for that iteration), so the band never drives the
//! path into an obstacle. The footprint stays axis-aligned with the robot frame: the local
//! grid is robot-centric, and the path's first meters, which the DWA uses, run close to the
//! robot's heading.
//!
//! Frame: robot frame, x forward, y left, meters, for the path and the laser points alike.

use nalgebra::{Point2, Vector2};

use crate::NavError;
use crate::error::{check_len, check_points, check_range};
use crate::footprint::Footprint;

/// Most update rounds, [`ElasticBandParams::iterations`] (the dissertation uses 20).
pub const MAX_ITERATIONS: u32 = 1000;
/// Most path points [`elastic_band`] accepts.
pub const MAX_PATH_POINTS: usize = 1 << 16;
/// Most point updates per call, `iterations × path points` (2²⁰; the dissertation's local
/// path takes about 20 × 60).
pub const MAX_UPDATES: u64 = 1 << 20;
/// Most `iterations × path points × laser points` per call (2²⁸, about a second when the
/// laser points crowd around the path; 20 rounds over 60 points with a 1081-beam scan take
/// 1.3 million).
pub const MAX_WORK: u64 = 1 << 28;
/// Largest path coordinate magnitude, meters (robot frame), so that the band's sums stay
/// finite in `f32`.
pub const MAX_COORD_M: f32 = 1e6;

/// Parameters of [`elastic_band`]. `Default` holds the values of dissertation 5.2.2.3.
///
/// Limits ([`ElasticBandParams::validate`]; NaN fails each): `iterations` at most
/// [`MAX_ITERATIONS`]; `initial_weight`, `attraction_share` and `repulsion_share` in
/// `[0, 1]` (so that one step keeps a point between itself and its neighbours' midpoint);
/// `influence_cells` in `(0, 1000]`, `max_repulsion_cells` in `[0, 1000]`, `cell_size_m` in
/// `(0, 100]`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ElasticBandParams {
    /// `t_max`, the number of update rounds (5.2.2.3: 20), at most [`MAX_ITERATIONS`]. 0
    /// returns the path unchanged.
    pub iterations: u32,
    /// `W_0`, the step weight of the first round; `W_t = W_0 (1 - t/t_max)` (eq. 5.12: 0.2).
    pub initial_weight: f32,
    /// `m`, the largest obstacle distance that still repels, in cells (eq. 5.11: 5).
    pub influence_cells: f32,
    /// Size of one grid cell in meters: eq. 5.11 measures `|C|` in cells (5.2.2: 0.15 m).
    pub cell_size_m: f32,
    /// Cap on the repulsion magnitude, in cells (Beobot code: 2 when `|C| = 0`).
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

    /// Checks the limits listed on [`ElasticBandParams`].
    ///
    /// # Errors
    /// [`NavError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), NavError> {
        if self.iterations > MAX_ITERATIONS {
            return Err(NavError::InvalidParameter {
                name: "iterations",
                reason: "must be <= MAX_ITERATIONS (1000)",
            });
        }
        const POS: f32 = f32::MIN_POSITIVE;
        const UNIT: &str = "must lie in [0, 1]";
        let checks: [(&'static str, f32, f32, f32, &'static str); 6] = [
            ("initial_weight", self.initial_weight, 0.0, 1.0, UNIT),
            (
                "influence_cells",
                self.influence_cells,
                POS,
                1000.0,
                "must be > 0 and <= 1000",
            ),
            (
                "cell_size_m",
                self.cell_size_m,
                POS,
                100.0,
                "must be > 0 and <= 100",
            ),
            (
                "max_repulsion_cells",
                self.max_repulsion_cells,
                0.0,
                1000.0,
                "must lie in [0, 1000]",
            ),
            ("attraction_share", self.attraction_share, 0.0, 1.0, UNIT),
            ("repulsion_share", self.repulsion_share, 0.0, 1.0, UNIT),
        ];
        for (name, v, lo, hi, reason) in checks {
            check_range(name, v, lo, hi, reason)?;
        }
        Ok(())
    }
}

/// The deformed path returned by [`elastic_band`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ElasticBand {
    /// The deformed path, robot frame, meters; same length and end points as the input.
    pub path: Vec<Point2<f32>>,
    /// How many point updates were refused because they would have moved an obstacle into
    /// the footprint (summed over all rounds).
    pub rejected_moves: usize,
}

/// Deforms `path` (e.g. the A* path converted to meters) away from the laser points
/// `obstacles` by eqs. 5.10–5.12, with `footprint` as the robot body.
///
/// * `path`: robot frame, meters, at least one point. Paths of one or two points have no
///   interior point and come back unchanged.
/// * `obstacles`: laser end points, robot frame, meters; may be empty (pure smoothing).
///
/// Time is linear in `iterations × path points`, times the laser points near the path in the
/// worst case; see [`MAX_UPDATES`] and [`MAX_WORK`].
///
/// # Errors
/// [`NavError::EmptyInput`] for an empty path, [`NavError::TooLarge`] for more than
/// [`MAX_PATH_POINTS`] path points or [`crate::MAX_OBSTACLES`] laser points, or more than
/// [`MAX_UPDATES`] updates or [`MAX_WORK`] work (reported against `path`),
/// [`NavError::NonFinite`] for a NaN or infinite coordinate in either slice,
/// [`NavError::InvalidParameter`] for a path coordinate beyond [`MAX_COORD_M`] or a
/// parameter or footprint out of its limits (see [`ElasticBandParams`],
/// [`Footprint::validate`]).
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
    check_len("path", path.len(), MAX_PATH_POINTS)?;
    check_len("obstacles", obstacles.len(), crate::MAX_OBSTACLES)?;
    check_points("path", path)?;
    check_points("obstacles", obstacles)?;
    if path
        .iter()
        .any(|p| p.x.abs() > MAX_COORD_M || p.y.abs() > MAX_COORD_M)
    {
        return Err(NavError::InvalidParameter {
            name: "path",
            reason: "coordinates must lie within +-MAX_COORD_M (1e6 m)",
        });
    }
    params.validate()?;
    footprint.validate()?;
    // At most 1000 x 2^16 x 2^16: no overflow in u64.
    let updates = u64::from(params.iterations) * path.len() as u64;
    let work = updates * (obstacles.len() as u64).max(1);
    if updates > MAX_UPDATES || work > MAX_WORK {
        let per_point = if updates > MAX_UPDATES {
            MAX_UPDATES
        } else {
            MAX_WORK / (obstacles.len() as u64).max(1)
        };
        return Err(NavError::TooLarge {
            what: "path",
            len: path.len(),
            max: (per_point / u64::from(params.iterations.max(1))) as usize,
        });
    }

    let mut current = path.to_vec();
    let mut rejected_moves = 0;
    if path.len() < 3 || params.iterations == 0 {
        return Ok(ElasticBand {
            path: current,
            rejected_moves,
        });
    }
    let influence_m = params.influence_cells * params.cell_size_m;
    // Queries look a little beyond the influence radius, so that the clearance they return
    // stays a useful lower bound while the point moves: a square moved by `s` comes at most
    // `|s|` closer to any point, and a point whose bound exceeds the influence radius has
    // R = 0 without a query (most points of a path down a corridor).
    let query_reach = influence_m + 2.0 * params.cell_size_m;
    let reach =
        Vector2::new(footprint.half_length_m, footprint.half_width_m).add_scalar(query_reach);
    // Attraction keeps each point inside the hull of its neighbours, so a point can leave the
    // path's bounding box only through the repulsion, by at most its capped step summed over
    // the rounds; laser points farther than the query reach from that box never matter.
    let t_max = params.iterations as f32;
    let drift: f32 = (0..params.iterations)
        .map(|t| params.initial_weight * (1.0 - t as f32 / t_max))
        .sum::<f32>()
        * params.repulsion_share
        * params.max_repulsion_cells
        * params.cell_size_m;
    let (lo, hi) = bounds(path);
    let index = Buckets::new(
        obstacles,
        lo - reach.add_scalar(drift),
        hi + reach.add_scalar(drift),
        // Buckets of 4 cells (0.6 m): fewer, longer runs per query beat tighter boxes here
        // (laser points on nearby walls lie about 1 cm apart).
        params.cell_size_m * 4.0,
    );
    let mut colliding: Vec<bool> = current
        .iter()
        .map(|p| index.any_inside(footprint, *p))
        .collect();
    let mut next = current.clone();
    let mut lower_bound = vec![f32::NEG_INFINITY; current.len()];
    for t in 0..params.iterations {
        let w = params.initial_weight * (1.0 - t as f32 / t_max);
        for k in 1..current.len() - 1 {
            let p = current[k];
            // Eq. 5.10.
            let a = (current[k + 1].coords + current[k - 1].coords) / 2.0 - p.coords;
            // Eq. 5.11, computed in cells and converted back to meters.
            let (r, clearance) = if lower_bound[k] > influence_m + 1e-5 {
                (Vector2::zeros(), lower_bound[k])
            } else {
                let found = repulsion(&index, footprint, p, params, query_reach);
                lower_bound[k] = found.1;
                found
            };
            let r = r * params.cell_size_m;
            // Eq. 5.12.
            let step = w * (params.attraction_share * a + params.repulsion_share * r);
            let candidate = p + step;
            // Moving the square by `step` brings it at most |step| closer to any point, so a
            // step shorter than the clearance cannot reach an obstacle.
            let hits = if clearance > step.norm() + 1e-6 {
                false
            } else {
                index.any_inside(footprint, candidate)
            };
            next[k] = if hits && !colliding[k] {
                rejected_moves += 1;
                p
            } else {
                colliding[k] = hits;
                lower_bound[k] -= step.norm();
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

/// Corner-wise minimum and maximum of `points` (non-empty).
fn bounds(points: &[Point2<f32>]) -> (Point2<f32>, Point2<f32>) {
    points
        .iter()
        .fold((points[0], points[0]), |(lo, hi), p| (lo.inf(p), hi.sup(p)))
}

/// Eq. 5.11 in cells for the footprint centerd at `p`: zero when no obstacle lies within
/// `m` cells of the square. Also returns a lower bound on the square's clearance, meters,
/// exact up to `reach_m` (at least the influence radius).
fn repulsion(
    index: &Buckets,
    footprint: &Footprint,
    p: Point2<f32>,
    params: &ElasticBandParams,
    reach_m: f32,
) -> (Vector2<f32>, f32) {
    let Some((c, obstacle)) = index.closest(footprint, p, reach_m) else {
        return (Vector2::zeros(), reach_m);
    };
    let clearance = c.norm().min(reach_m);
    let dist_cells = c.norm() / params.cell_size_m;
    if dist_cells > params.influence_cells {
        return (Vector2::zeros(), clearance);
    }
    if dist_cells <= 0.0 {
        // The obstacle is inside the square: push the center straight away from it.
        let away = p - obstacle;
        let n = away.norm();
        let r = if n > 0.0 {
            away / n * params.max_repulsion_cells
        } else {
            Vector2::zeros()
        };
        return (r, 0.0);
    }
    let magnitude =
        ((params.influence_cells - dist_cells) / dist_cells).min(params.max_repulsion_cells);
    (c / c.norm() * magnitude, clearance)
}

mod buckets;
use buckets::Buckets;

#[cfg(test)]
mod tests;
