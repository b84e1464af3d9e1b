//! The blurred map B of dissertation eq. 5.8.
//!
//! `B(i,j) = max_{-n ≤ di,dj ≤ n} D(i+di, j+dj) · (1 − √(di²+dj²) / √((n+1)² + (n+1)²))`
//! with `n = n_size = 4`: the center weighs 1.0 and the farthest corners 0.2. Unknown cells
//! ([`UNKNOWN`](crate::grid::UNKNOWN)) neither spread nor take part in the maximum, and are then
//! given the conservative value 0.99 so a planner may still cross them when nothing else is
//! left (5.2.2.2).

use crate::grid::{GridError, OccupancyGrid, in_range};

/// Largest accepted [`BlurParams::n_size`]: 32 cells, so one occupied cell spreads over at
/// most 65 × 65 cells and the blur costs at most 4225 operations per occupied cell.
pub const MAX_N_SIZE: usize = 32;

/// Most weight applications one blur may need, `cells × (2·n_size + 1)²` (2³²): bounds its
/// time on large grids (a 64 × 64 local grid needs 331 776 at the default n_size = 4).
pub const MAX_BLUR_WORK: u64 = 1 << 32;

/// Parameters of eq. 5.8.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct BlurParams {
    /// Neighbourhood half-size `n_size` in cells (eq. 5.8: 4, "a full robot width");
    /// at most [`MAX_N_SIZE`].
    pub n_size: usize,
    /// Value given to unknown cells after blurring (5.2.2.2: 0.99), in [0, 1].
    pub unknown_value: f32,
}

impl BlurParams {
    /// Checks `n_size <= MAX_N_SIZE` and `unknown_value` in [0, 1].
    ///
    /// # Errors
    /// [`GridError::OutOfRange`] naming the parameter.
    pub fn validate(&self) -> Result<(), GridError> {
        in_range("n_size", self.n_size as f64, 0.0, MAX_N_SIZE as f64)?;
        in_range("unknown_value", f64::from(self.unknown_value), 0.0, 1.0)
    }
}

impl Default for BlurParams {
    fn default() -> Self {
        Self {
            n_size: 4,
            unknown_value: 0.99,
        }
    }
}

/// The weight table of eq. 5.8, `(2n+1)²` values row-major, center = 1.
///
/// # Errors
/// [`GridError::OutOfRange`] for `n_size > MAX_N_SIZE`.
pub fn blur_weights(n_size: usize) -> Result<Vec<f32>, GridError> {
    in_range("n_size", n_size as f64, 0.0, MAX_N_SIZE as f64)?;
    let n = n_size as i64;
    let denom = (2.0 * ((n + 1) * (n + 1)) as f64).sqrt();
    let weights = (-n..=n)
        .flat_map(|di| (-n..=n).map(move |dj| (di, dj)))
        .map(|(di, dj)| (1.0 - (((di * di + dj * dj) as f64).sqrt() / denom)) as f32)
        .collect();
    Ok(weights)
}

/// Eq. 5.8 on a discrete map `D` (values −1 unknown, 0..1 known; a NaN cell counts as
/// unknown). Same size and geometry.
///
/// Implemented as a scatter from the occupied cells (free cells contribute 0 to a maximum of
/// non-negative values), which is exact and costs `O(occupied · (2n+1)²)` instead of
/// `O(cells · (2n+1)²)`.
///
/// ```
/// use beobot_map::blur::{blurred, BlurParams};
/// use beobot_map::grid::OccupancyGrid;
/// use nalgebra::Point2;
/// // One occupied cell in the middle of a free 9x1 strip, n_size = 4.
/// let mut cells = vec![0.0; 9];
/// cells[4] = 1.0;
/// let d = OccupancyGrid::from_cells(9, 1, 1.0, Point2::origin(), cells)?;
/// let b = blurred(&d, &BlurParams::default())?;
/// // Weight at distance k is 1 - k/sqrt(50).
/// let w1 = 1.0 - 1.0 / 50f32.sqrt();
/// assert!((b.get(3, 0).unwrap() - w1).abs() < 1e-6);
/// assert_eq!(b.get(4, 0), Some(1.0));
/// # Ok::<(), beobot_map::grid::GridError>(())
/// ```
///
/// # Errors
/// [`GridError::OutOfRange`] from [`BlurParams::validate`], or naming `"blur work"` when
/// the grid is too large for the neighbourhood ([`MAX_BLUR_WORK`]); [`GridError::NonFinite`]
/// if `cells_mut` wrote an infinite cell.
pub fn blurred(discrete: &OccupancyGrid, params: &BlurParams) -> Result<OccupancyGrid, GridError> {
    params.validate()?;
    let side = 2 * params.n_size as u64 + 1;
    let work = (discrete.cells().len() as u64).saturating_mul(side * side);
    in_range("blur work", work as f64, 0.0, MAX_BLUR_WORK as f64)?;
    let (w, h) = (discrete.width(), discrete.height());
    let weights = blur_weights(params.n_size)?;
    let d = discrete.cells();
    // Known cells start at their own value (center weight 1). Unknown ones take no part:
    // the scatter may write them (that keeps its inner loop free of branches, so it
    // vectorizes) and the last pass gives them the unknown value.
    let mut b: Vec<f32> = d.iter().map(|&v| if v >= 0.0 { v } else { 0.0 }).collect();
    let n = params.n_size;
    let side = 2 * n + 1;
    for (i, &v) in d.iter().enumerate() {
        // NaN fails this test too: it neither spreads nor is known.
        if v.is_nan() || v <= 0.0 {
            continue;
        }
        let (row, col) = (i / w, i % w);
        let (r0, r1) = (row.saturating_sub(n), (row + n).min(h - 1));
        let (c0, c1) = (col.saturating_sub(n), (col + n).min(w - 1));
        let span = c1 - c0 + 1;
        for r in r0..=r1 {
            let wrow = &weights[(r + n - row) * side + c0 + n - col..][..span];
            let brow = &mut b[r * w + c0..][..span];
            for (t, &wt) in brow.iter_mut().zip(wrow) {
                let x = v * wt;
                *t = if x > *t { x } else { *t };
            }
        }
    }
    for (x, &v) in b.iter_mut().zip(d) {
        if v.is_nan() || v < 0.0 {
            *x = params.unknown_value;
        }
    }
    OccupancyGrid::from_cells(w, h, discrete.resolution(), discrete.origin(), b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{OCCUPIED, UNKNOWN};
    use nalgebra::Point2;

    /// Direct (gather) form of eq. 5.8, the reference for the scatter implementation.
    pub(crate) fn blurred_reference(d: &OccupancyGrid, p: &BlurParams) -> Vec<f32> {
        let (w, h) = (d.width() as i64, d.height() as i64);
        let n = p.n_size as i64;
        let denom = (2.0 * ((n + 1) * (n + 1)) as f64).sqrt();
        let mut out = vec![0.0; (w * h) as usize];
        for i in 0..h {
            for j in 0..w {
                let c = d.cells()[(i * w + j) as usize];
                if c < 0.0 {
                    out[(i * w + j) as usize] = p.unknown_value;
                    continue;
                }
                let mut best = 0.0f32;
                for di in -n..=n {
                    for dj in -n..=n {
                        let (a, b) = (i + di, j + dj);
                        if a < 0 || b < 0 || a >= h || b >= w {
                            continue;
                        }
                        let v = d.cells()[(a * w + b) as usize];
                        if v < 0.0 {
                            continue;
                        }
                        let wt = (1.0 - (((di * di + dj * dj) as f64).sqrt() / denom)) as f32;
                        best = best.max(v * wt);
                    }
                }
                out[(i * w + j) as usize] = best;
            }
        }
        out
    }

    #[test]
    fn weights_match_the_dissertation() {
        let w = blur_weights(4).unwrap();
        assert_eq!(w.len(), 81);
        assert_eq!(w[40], 1.0);
        assert!((w[0] - 0.2).abs() < 1e-6, "far corner weighs 0.2");
    }

    #[test]
    fn unknown_cells_do_not_spread_and_become_099() {
        let mut cells = vec![0.0; 25];
        cells[12] = UNKNOWN;
        cells[0] = OCCUPIED;
        let d = OccupancyGrid::from_cells(5, 5, 0.15, Point2::origin(), cells).unwrap();
        let b = blurred(&d, &BlurParams::default()).unwrap();
        assert_eq!(b.get(2, 2), Some(0.99));
        // (1,1) is one diagonal step from the obstacle: 1 - sqrt(2)/sqrt(50) = 0.8.
        assert!((b.get(1, 1).unwrap() - 0.8).abs() < 1e-6);
        assert_eq!(
            b.cells(),
            &blurred_reference(&d, &BlurParams::default())[..]
        );
    }
}

#[cfg(test)]
mod proptests {
    use super::tests::blurred_reference;
    use super::*;
    use nalgebra::Point2;
    use proptest::prelude::*;

    fn grid() -> impl Strategy<Value = OccupancyGrid> {
        (1usize..24, 1usize..24).prop_flat_map(|(w, h)| {
            proptest::collection::vec(
                prop_oneof![Just(-1.0f32), Just(0.0f32), Just(1.0f32), 0.0f32..1.0],
                w * h,
            )
            .prop_map(move |c| OccupancyGrid::from_cells(w, h, 0.15, Point2::origin(), c).unwrap())
        })
    }

    proptest! {
        #[test]
        fn blurred_in_unit_range_and_never_below_discrete(d in grid(), n in 0usize..6) {
            let p = BlurParams { n_size: n, ..BlurParams::default() };
            let b = blurred(&d, &p).unwrap();
            for (&bv, &dv) in b.cells().iter().zip(d.cells()) {
                prop_assert!((0.0..=1.0).contains(&bv));
                prop_assert!(bv >= dv);
            }
            prop_assert_eq!(b.cells(), &blurred_reference(&d, &p)[..]);
        }
    }
}
