//! Probabilistic Hough line segments (OpenCV `HoughLinesP` semantics, Matas et al. 2000):
//! random point order from a fixed seed, votes over all angles, a walk
//! along the winning line with a gap tolerance, and un-voting of accepted pixels.

use image::GrayImage;

use super::LineSegment;
use crate::VisionError;

mod accumulator;
use accumulator::{Accumulator, AngleTable, Folded, ProductTable, VoteCell, Wide};

/// Parameters of [`hough_segments`]; defaults are INVT BeoRoadFinder's `computeHoughSegments`
/// (Matas, Galambos & Kittler 2000, as OpenCV's HoughLinesP).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct HoughSegmentParams {
    /// Distance resolution of the accumulator in pixels. Default 1.
    pub rho: f32,
    /// Angle resolution in radians. Default π/180.
    pub theta: f32,
    /// Minimum accumulator votes for a line. Default 10.
    pub threshold: u32,
    /// Minimum segment extent max(|dx|, |dy|) in pixels (OpenCV's `HoughLinesP` test). Default 5.
    pub min_line_length: u32,
    /// Largest run of missing edge pixels bridged inside a segment. Default 2.
    pub max_line_gap: u32,
    /// Seed of the point-order shuffle (OpenCV uses a fixed seed too). Default 0x1234_5678.
    pub seed: u64,
}

impl Default for HoughSegmentParams {
    fn default() -> Self {
        Self {
            rho: 1.0,
            theta: std::f32::consts::PI / 180.0,
            threshold: 10,
            min_line_length: 5,
            max_line_gap: 2,
            seed: 0x1234_5678,
        }
    }
}

/// splitmix64: a tiny deterministic generator for the point shuffle.
pub(super) fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Probabilistic Hough transform (OpenCV `HoughLinesP` semantics) on an edge map (non-zero =
/// edge). Returns integer-valued end points in detection order.
///
/// # Errors
/// [`VisionError::InvalidParameter`] when `rho` or `theta` is not a positive finite number,
/// or `threshold` is 0, when `theta` gives more than 65536 angles, or when (width + height) / rho
/// ≥ 30000 (the fixed-point accumulator index would overflow). An empty image gives an empty
/// list.
///
/// # Example
/// ```
/// use beobot_vision::edges::{hough_segments, HoughSegmentParams};
/// let mut e = image::GrayImage::new(40, 40);
/// for x in 5..35 { e.put_pixel(x, 20, image::Luma([255])); }
/// let segs = hough_segments(&e, &HoughSegmentParams::default()).unwrap();
/// assert_eq!(segs.len(), 1);
/// assert_eq!(segs[0].length(), 29.0);
/// ```
pub fn hough_segments(
    edges: &GrayImage,
    params: &HoughSegmentParams,
) -> Result<Vec<LineSegment>, VisionError> {
    hough_segments_with(edges, params, &mut HoughScratch::default())
}

/// Image width and height with the bits of `rho` and `theta`: what the tables depend on.
type TableKey = (i32, i32, u32, u32);

/// Reusable buffers of [`hough_segments_with`]: the angle and product tables (kept while the
/// image size, `rho` and `theta` stay the same), the accumulator, the edge mask, the point
/// list and the per-angle indices. A frame loop that keeps one avoids rebuilding
/// and re-faulting about 0.6 MB per 320×240 frame.
#[derive(Clone, Default)]
pub struct HoughScratch {
    /// The tables with the (width, height, rho bits, theta bits) they were built for.
    tables: Option<(TableKey, (AngleTable, ProductTable))>,
    acc16: Vec<i16>,
    acc32: Vec<i32>,
    mask: Vec<u8>,
    points: Vec<(i32, i32)>,
    idx16: Vec<u16>,
    idx32: Vec<u32>,
}

impl std::fmt::Debug for HoughScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HoughScratch")
            .field("built_for", &self.tables.as_ref().map(|t| t.0))
            .finish_non_exhaustive()
    }
}

/// [`hough_segments`] with caller-owned buffers; the same result.
///
/// # Errors
/// As [`hough_segments`].
///
/// # Example
/// ```
/// use beobot_vision::edges::{hough_segments, hough_segments_with, HoughScratch, HoughSegmentParams};
/// let mut e = image::GrayImage::new(40, 40);
/// for x in 5..35 { e.put_pixel(x, 20, image::Luma([255])); }
/// let p = HoughSegmentParams::default();
/// let mut scratch = HoughScratch::default();
/// for _ in 0..2 {
///     assert_eq!(hough_segments_with(&e, &p, &mut scratch).unwrap(), hough_segments(&e, &p).unwrap());
/// }
/// ```
pub fn hough_segments_with(
    edges: &GrayImage,
    params: &HoughSegmentParams,
    scratch: &mut HoughScratch,
) -> Result<Vec<LineSegment>, VisionError> {
    if !(params.rho.is_finite() && params.rho > 0.0) {
        return Err(VisionError::InvalidParameter {
            name: "rho",
            reason: "must be positive".into(),
        });
    }
    if !(params.theta.is_finite() && params.theta > 0.0) {
        return Err(VisionError::InvalidParameter {
            name: "theta",
            reason: "must be positive".into(),
        });
    }
    if params.threshold == 0 {
        return Err(VisionError::InvalidParameter {
            name: "threshold",
            reason: "must be at least 1".into(),
        });
    }
    if edges.width() == 0 || edges.height() == 0 {
        return Ok(Vec::new());
    }
    // The accumulator and point coordinates are i32; wider images (over 2^30 px per side)
    // cannot be indexed.
    if edges.width() > 1 << 30 || edges.height() > 1 << 30 {
        return Err(VisionError::TooLarge {
            width: edges.width(),
            height: edges.height(),
            reason: "Hough coordinates are 32-bit",
        });
    }
    let (w, h) = (edges.width() as i32, edges.height() as i32);
    let irho = 1.0 / params.rho;
    if (w + h) as f32 * irho >= 30_000.0 {
        // Keeps the 16.16 fixed-point rho computation in range.
        return Err(VisionError::InvalidParameter {
            name: "rho",
            reason: format!(
                "{w}x{h} image at rho {}: (width + height) / rho must stay below 30000",
                params.rho
            ),
        });
    }
    let numangle = ((std::f32::consts::PI / params.theta).round() as usize).max(1);
    if numangle > 1 << 16 {
        return Err(VisionError::InvalidParameter {
            name: "theta",
            reason: format!("{} rad gives more than 65536 angles", params.theta),
        });
    }
    let key = (w, h, params.rho.to_bits(), params.theta.to_bits());
    let HoughScratch {
        tables,
        acc16,
        acc32,
        mask,
        points,
        idx16,
        idx32,
    } = scratch;
    if tables.as_ref().is_some_and(|(k, _)| *k != key) {
        *tables = None;
    }
    let (_, tables) = tables.get_or_insert_with(|| {
        let table = AngleTable::new(numangle, params.theta, irho, w, h);
        let prod = ProductTable::new(&table, w, h);
        (key, (table, prod))
    });
    let mut bufs = Buffers {
        mask,
        points,
        idx16,
        idx32,
    };
    // A cell counts pixels of one 1-rho-wide strip: at most (rho·√2 + 1)·max(w, h) of them
    // (and un-voting can take it as far below zero), so i16 cells suffice for frame-sized
    // images and halve the accumulator's cache footprint.
    let bound = (f64::from(params.rho) * 1.5 + 2.0) * f64::from(w.max(h));
    if bound < f64::from(i16::MAX) {
        Ok(hough_core(edges, params, tables, acc16, true, &mut bufs))
    } else {
        Ok(hough_core(edges, params, tables, acc32, true, &mut bufs))
    }
}

/// The per-call buffers of [`hough_core`] other than the accumulator: the edge mask, the
/// shuffled points and the per-angle indices of both accumulator forms.
struct Buffers<'a> {
    mask: &'a mut Vec<u8>,
    points: &'a mut Vec<(i32, i32)>,
    idx16: &'a mut Vec<u16>,
    idx32: &'a mut Vec<u32>,
}

/// The transform on `T` cells: [`Folded`] when the tables are folded and `fold` allows it
/// (always, outside the tests), [`Wide`] otherwise.
fn hough_core<T: VoteCell>(
    edges: &GrayImage,
    params: &HoughSegmentParams,
    tables: &(AngleTable, ProductTable),
    accum: &mut Vec<T>,
    fold: bool,
    bufs: &mut Buffers<'_>,
) -> Vec<LineSegment> {
    // Signed as in OpenCV: un-voting also removes pixels that had not voted yet, so cells can
    // go negative.
    accum.clear();
    let Buffers {
        mask,
        points,
        idx16,
        idx32,
    } = bufs;
    if fold && tables.1.folded {
        accum.resize(1 << 16, T::default());
        if let Ok(cells) = <&mut [T; 1 << 16]>::try_from(&mut accum[..]) {
            let mut acc = Folded(cells);
            return ppht(edges, params, tables, &mut acc, idx16, mask, points);
        }
    }
    accum.clear();
    accum.resize(tables.0.cells, T::default());
    let mut acc = Wide(&mut accum[..]);
    ppht(edges, params, tables, &mut acc, idx32, mask, points)
}

/// The progressive probabilistic Hough transform proper (OpenCV's `HoughLinesP` loop).
#[allow(clippy::too_many_arguments)]
fn ppht<A: Accumulator>(
    edges: &GrayImage,
    params: &HoughSegmentParams,
    tables: &(AngleTable, ProductTable),
    accum: &mut A,
    idx: &mut Vec<A::Index>,
    mask: &mut Vec<u8>,
    points: &mut Vec<(i32, i32)>,
) -> Vec<LineSegment> {
    let (w, h) = (edges.width() as i32, edges.height() as i32);
    let trig = &tables.0.trig;
    idx.clear();
    idx.resize(tables.0.base.len(), A::Index::default());
    let idx = &mut idx[..];
    // One maximum per block of eight angles (the last block may be partial).
    let mut block_max = vec![A::Cell::MIN; idx.len().div_ceil(8)];
    mask.clear();
    mask.extend(edges.as_raw().iter().map(|&v| u8::from(v != 0)));
    let mask = &mut mask[..];
    points.clear();
    for (i, &m) in mask.iter().enumerate() {
        if m != 0 {
            points.push(((i as i32) % w, (i as i32) / w));
        }
    }
    let points = &mut points[..];
    let mut state = params.seed;
    for i in (1..points.len()).rev() {
        let j = (splitmix(&mut state) % (i as u64 + 1)) as usize;
        points.swap(i, j);
    }
    let threshold = params.threshold.min(i32::MAX as u32) as i32;
    let gap_max = params.max_line_gap as i32;
    let min_len = params.min_line_length as i32;
    const SHIFT: i32 = 16;
    let mut out = Vec::new();
    for &(px, py) in points.iter() {
        if mask[(py * w + px) as usize] == 0 {
            continue;
        }
        // Index pass (vectorizes), then the scatter in blocks of eight angles, keeping each
        // block's maximum: the first angle with the overall maximum is then found from the
        // block maxima and one block, not by re-reading the cells from the first angle on.
        accum.indices(tables, px, py, idx);
        let mut blocks = idx.chunks_exact(8);
        for (q, bm) in blocks.by_ref().zip(block_max.iter_mut()) {
            let v0 = accum.cell(q[0]).vote().max(accum.cell(q[1]).vote());
            let v1 = accum.cell(q[2]).vote().max(accum.cell(q[3]).vote());
            let v2 = accum.cell(q[4]).vote().max(accum.cell(q[5]).vote());
            let v3 = accum.cell(q[6]).vote().max(accum.cell(q[7]).vote());
            *bm = v0.max(v1).max(v2.max(v3));
        }
        if let Some(bm) = block_max.get_mut(idx.len() / 8) {
            *bm = A::Cell::MIN;
            for &i in blocks.remainder() {
                *bm = (*bm).max(accum.cell(i).vote());
            }
        }
        let max_val = block_max.iter().copied().fold(A::Cell::MIN, Ord::max);
        if max_val.count() < threshold {
            continue;
        }
        // OpenCV keeps the first angle with the maximum count.
        let max_n = block_max.iter().position(|&m| m == max_val).map_or(0, |k| {
            8 * k
                + idx[8 * k..]
                    .iter()
                    .position(|&i| *accum.cell(i) == max_val)
                    .unwrap_or(0)
        });
        let a = -trig[2 * max_n + 1];
        let b = trig[2 * max_n];
        let xflag = a.abs() > b.abs();
        let (x0, y0, dx0, dy0) = if xflag {
            let dy0 = ((b * (1 << SHIFT) as f32) / a.abs()).round() as i32;
            (
                px,
                (py << SHIFT) + (1 << (SHIFT - 1)),
                if a > 0.0 { 1 } else { -1 },
                dy0,
            )
        } else {
            let dx0 = ((a * (1 << SHIFT) as f32) / b.abs()).round() as i32;
            (
                (px << SHIFT) + (1 << (SHIFT - 1)),
                py,
                dx0,
                if b > 0.0 { 1 } else { -1 },
            )
        };
        let to_pixel = |x: i32, y: i32| {
            if xflag {
                (x, y >> SHIFT)
            } else {
                (x >> SHIFT, y)
            }
        };
        let mut line_end = [(px, py); 2];
        for (k, end) in line_end.iter_mut().enumerate() {
            let (mut x, mut y) = (x0, y0);
            let (dx, dy) = if k == 0 { (dx0, dy0) } else { (-dx0, -dy0) };
            let mut gap = 0;
            loop {
                let (j1, i1) = to_pixel(x, y);
                if j1 < 0 || j1 >= w || i1 < 0 || i1 >= h {
                    break;
                }
                if mask[(i1 * w + j1) as usize] != 0 {
                    gap = 0;
                    *end = (j1, i1);
                } else {
                    gap += 1;
                    if gap > gap_max {
                        break;
                    }
                }
                x += dx;
                y += dy;
            }
        }
        let good = (line_end[1].0 - line_end[0].0).abs() >= min_len
            || (line_end[1].1 - line_end[0].1).abs() >= min_len;
        for (k, end) in line_end.iter().enumerate() {
            let (mut x, mut y) = (x0, y0);
            let (dx, dy) = if k == 0 { (dx0, dy0) } else { (-dx0, -dy0) };
            loop {
                let (j1, i1) = to_pixel(x, y);
                if j1 < 0 || j1 >= w || i1 < 0 || i1 >= h {
                    break;
                }
                let pix = (i1 * w + j1) as usize;
                if mask[pix] != 0 {
                    if good {
                        accum.indices(tables, j1, i1, idx);
                        let mut blocks = idx.chunks_exact(8);
                        for b in blocks.by_ref() {
                            for &i in b {
                                accum.cell(i).unvote();
                            }
                        }
                        for &i in blocks.remainder() {
                            accum.cell(i).unvote();
                        }
                    }
                    mask[pix] = 0;
                }
                if (j1, i1) == *end {
                    break;
                }
                x += dx;
                y += dy;
            }
        }
        if good {
            out.push(LineSegment::new(
                line_end[0].0 as f32,
                line_end[0].1 as f32,
                line_end[1].0 as f32,
                line_end[1].1 as f32,
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;

    #[test]
    fn hough_finds_a_diagonal_and_a_vertical() {
        let mut e = GrayImage::new(50, 50);
        for i in 5..40 {
            e.put_pixel(i, i, Luma([255]));
            e.put_pixel(45, i, Luma([255]));
        }
        let mut segs = hough_segments(&e, &HoughSegmentParams::default()).unwrap();
        segs.sort_by(|a, b| a.p0.x.total_cmp(&b.p0.x));
        assert_eq!(segs.len(), 2);
        let (lo, hi) = segs[0].lower_first();
        assert_eq!((lo.x, lo.y, hi.x, hi.y), (39.0, 39.0, 5.0, 5.0));
        let (lo, hi) = segs[1].lower_first();
        assert_eq!((lo.x, lo.y, hi.x, hi.y), (45.0, 39.0, 45.0, 5.0));
    }

    #[test]
    fn hough_bridges_small_gaps_only() {
        let mut e = GrayImage::new(60, 10);
        for x in (0..20).chain(22..40).chain(44..60) {
            e.put_pixel(x, 5, Luma([255]));
        }
        let segs = hough_segments(&e, &HoughSegmentParams::default()).unwrap();
        let mut spans: Vec<(f32, f32)> = segs
            .iter()
            .map(|s| (s.p0.x.min(s.p1.x), s.p0.x.max(s.p1.x)))
            .collect();
        spans.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!(spans, vec![(0.0, 39.0), (44.0, 59.0)]);
    }

    #[test]
    fn hough_rejects_bad_params() {
        let e = GrayImage::new(4, 4);
        let p = HoughSegmentParams {
            threshold: 0,
            ..Default::default()
        };
        assert!(hough_segments(&e, &p).is_err());
        let p = HoughSegmentParams {
            rho: f32::NAN,
            ..Default::default()
        };
        assert!(hough_segments(&e, &p).is_err());
        // Accumulators that would overflow the fixed-point index or memory are refused.
        let p = HoughSegmentParams {
            theta: 1e-6,
            ..Default::default()
        };
        assert!(hough_segments(&e, &p).is_err());
        let p = HoughSegmentParams {
            rho: 0.01,
            ..Default::default()
        };
        assert!(hough_segments(&GrayImage::new(200, 200), &p).is_err());
        assert!(hough_segments(&e, &p).is_ok());
    }

    #[test]
    fn compact_rows_never_overlap() {
        // Row extents come from the corners: the indices of every pixel for angle n must stay
        // inside row n, i.e. the per-angle index ranges are disjoint, ordered and in bounds.
        use std::f32::consts::PI;
        for (w, h, rho, theta) in [
            (7, 5, 1.0, 0.3),
            (320, 240, 1.0, PI / 180.0),
            (9, 40, 1.7, 0.05),
            // More than 2^16 cells: the offsets are not folded into the x table.
            (400, 300, 1.0, PI / 180.0),
        ] {
            let na = (PI / theta).round() as usize;
            let t = AngleTable::new(na, theta, 1.0 / rho, w, h);
            let mut idx = vec![0u32; na];
            let mut range = vec![(u32::MAX, 0u32); na];
            for y in 0..h {
                for x in 0..w {
                    t.indices(x, y, &mut idx);
                    for (r, &i) in range.iter_mut().zip(&idx) {
                        *r = (r.0.min(i), r.1.max(i));
                    }
                }
            }
            let prod = ProductTable::new(&t, w, h);
            assert_eq!(prod.folded, t.cells <= 1 << 16, "{w}x{h}");
            assert_eq!(prod.folded, w < 400, "both table forms are checked");
            let mut fast = vec![0u32; na];
            for y in 0..h {
                for x in 0..w {
                    t.indices(x, y, &mut idx);
                    prod.indices(&t, x, y, &mut fast);
                    assert_eq!(idx, fast, "({x},{y})");
                }
            }
            assert_eq!(range[0].0, 0);
            assert_eq!(range[na - 1].1 as usize, t.cells - 1);
            for n in 1..na {
                assert_eq!(range[n].0, range[n - 1].1 + 1, "{w}x{h} angle {n}");
            }
        }
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn accumulator_forms_agree(w in 1u32..60, h in 1u32..60, density in 1u64..6, seed in any::<u64>()) {
            let mut s = seed;
            let e = GrayImage::from_fn(w, h, |_, _| image::Luma([if splitmix(&mut s).is_multiple_of(density) { 255 } else { 0 }]));
            let p = HoughSegmentParams { threshold: 4, ..Default::default() };
            let t = AngleTable::new(180, p.theta, 1.0, w as i32, h as i32);
            let prod = ProductTable::new(&t, w as i32, h as i32);
            let tables = (t, prod);
            let (mut mask, mut points, mut idx16, mut idx32) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            let mut bufs = Buffers { mask: &mut mask, points: &mut points, idx16: &mut idx16, idx32: &mut idx32 };
            // i16 and i32 cells, each on the folded (u16-indexed) and the unfolded accumulator.
            prop_assert!(tables.1.folded);
            let folded16 = hough_core(&e, &p, &tables, &mut Vec::<i16>::new(), true, &mut bufs);
            for fold in [true, false] {
                let other16 = hough_core(&e, &p, &tables, &mut Vec::<i16>::new(), fold, &mut bufs);
                let other32 = hough_core(&e, &p, &tables, &mut Vec::<i32>::new(), fold, &mut bufs);
                prop_assert_eq!(&folded16, &other16);
                prop_assert_eq!(&folded16, &other32);
            }
        }

    }
}
