//! Line fitness on the edge map (dissertation 5.2.2.1) and the exact early exit that the
//! tracker's 121-candidate search uses.

use image::GrayImage;
use nalgebra::Point2;

use super::{RoadLineParams, line_steps};
use crate::numeric::round_i32;

/// Fitness of the line through `support` and `bottom` on the edge map (dissertation 5.2.2.1
/// item 7): effective length (edge runs of at least `min_run` pixels, 1-px horizontal
/// bridging) over the line length; 0 when the line is not longer than `min_line_length`, or
/// when the on-line edge count is below the sum of the counts on the two lines shifted
/// ±`texture_shift` px (texture rejection: twice their mean).
///
/// # Example
/// ```
/// use beobot_vision::road::lines::{line_fitness, RoadLineParams};
/// use nalgebra::Point2;
/// let mut e = image::GrayImage::new(320, 240);
/// for y in 150..240 { e.put_pixel(100, y, image::Luma([255])); }
/// let f = line_fitness(&e, Point2::new(100.0, 150.0), Point2::new(100.0, 239.0), &RoadLineParams::default());
/// assert_eq!(f, 1.0);
/// ```
#[must_use]
pub fn line_fitness(
    edges: &GrayImage,
    support: Point2<f32>,
    bottom: Point2<f32>,
    params: &RoadLineParams,
) -> f32 {
    fitness_above(
        &RawProbe(edges),
        support,
        bottom,
        params,
        Floor::NONE,
        &mut Vec::new(),
    )
}

/// "Is there an edge at x or x ± 1 on row y" for the fitness walk.
pub(super) trait HitProbe {
    fn hit(&self, x: i32, y: i32) -> bool;
}

/// Probes the edge map directly (three reads per pixel).
struct RawProbe<'a>(&'a GrayImage);

impl HitProbe for RawProbe<'_> {
    #[inline]
    fn hit(&self, x: i32, y: i32) -> bool {
        // Row offsets in usize: y · w can pass i32::MAX on a large edge map.
        let (w, h) = (self.0.width() as usize, self.0.height() as usize);
        let wi = i32::try_from(w).unwrap_or(i32::MAX);
        y >= 0 && (y as usize) < h && {
            let y = y as usize;
            let row = &self.0.as_raw()[y * w..(y + 1) * w];
            (x.max(1) - 1..=x.saturating_add(1).min(wi - 1)).any(|xx| row[xx as usize] != 0)
        }
    }
}

/// The edge map dilated by one pixel along x, with one extra column on each side (x = −1
/// and x = w still touch the border pixels): one read per probe. Built once per frame for
/// the tracker's 121 candidates × 3 walks per line.
#[derive(Debug, Clone)]
pub(crate) struct HitMap {
    pw: usize,
    /// min(pw, 2^31): every column an i32 probe can name is below 2^31.
    col_limit: u32,
    h: i32,
    data: Vec<u8>,
}

impl HitMap {
    pub(crate) fn new(edges: &GrayImage) -> Self {
        let (w, h) = (edges.width() as usize, edges.height() as usize);
        let pw = w + 2;
        let mut data = vec![0u8; pw * h];
        let mut pad = vec![0u8; w + 4];
        if w > 0 {
            for (out, row) in data
                .chunks_exact_mut(pw)
                .zip(edges.as_raw().chunks_exact(w))
            {
                // out[i] covers x = i − 1, i.e. edges at x − 1, x, x + 1 = pad[i..i + 3].
                pad[2..w + 2].copy_from_slice(row);
                for (i, o) in out.iter_mut().enumerate() {
                    *o = pad[i] | pad[i + 1] | pad[i + 2];
                }
            }
        }
        Self {
            pw,
            col_limit: pw.min(1 << 31) as u32,
            h: h as i32,
            data,
        }
    }
}

impl HitProbe for HitMap {
    #[inline]
    fn hit(&self, x: i32, y: i32) -> bool {
        // Saturating: far-off lines round to i32::MAX. A negative i32 is at least 2^31 as
        // u32, above both limits, so one unsigned comparison per axis tests both ends.
        let (col, row) = (x.saturating_add(1) as u32, y as u32);
        row < self.h as u32
            && col < self.col_limit
            && self
                .data
                .get(row as usize * self.pw + col as usize)
                .is_some_and(|&v| v != 0)
    }
}

/// What a tracking candidate must score to matter: more than `value`, or exactly `value`
/// when `tie` (it would win a tie against the current best). `from_b` walks the line from its
/// bottom end (where a candidate that moved that end first misses).
#[derive(Debug, Clone, Copy)]
pub(super) struct Floor {
    pub(super) value: f32,
    pub(super) tie: bool,
    pub(super) from_b: bool,
}

impl Floor {
    /// No floor: every score counts.
    pub(super) const NONE: Self = Self {
        value: -1.0,
        tie: false,
        from_b: false,
    };

    fn fails(self, score: f32) -> bool {
        if self.tie {
            score < self.value
        } else {
            score <= self.value
        }
    }
}

/// Largest effective length whose run score effective / `total` fails the floor (−1 when
/// none does). f32 division is monotone, so an upper bound on the final effective length at
/// or below it proves that the candidate fails.
fn floor_limit(floor: Floor, total: usize) -> isize {
    let fails = |e: isize| floor.fails(e as f32 / total as f32);
    let total = total as isize;
    if !fails(0) {
        return -1;
    }
    if fails(total) {
        return total;
    }
    let mut e = ((floor.value * total as f32).floor() as isize).clamp(0, total);
    while e > 0 && !fails(e) {
        e -= 1;
    }
    while fails(e + 1) {
        e += 1;
    }
    e
}

/// Walks the line from `a` to `b` on the probe, recording its pixels in `px`: (hits,
/// effective length from runs ≥ `min_run`, pixel count). `None` as soon as the run score
/// effective / count can no longer pass `floor` (`px` is then incomplete).
fn walk_hits(
    probe: &impl HitProbe,
    a: Point2<f32>,
    b: Point2<f32>,
    min_run: usize,
    floor: Floor,
    px: &mut Vec<(i32, i32)>,
) -> Option<(usize, usize, usize)> {
    px.clear();
    let (n, sx, sy) = line_steps(a, b);
    let total = n as usize + 1;
    let limit = floor_limit(floor, total);
    if total as isize <= limit {
        // Not even a full score would pass (a perfect line is being tracked).
        return None;
    }
    let (mut hits, mut run, mut effective) = (0usize, 0usize, 0usize);
    // Runs, hits and pixels are the same walked either way; starting at `b` finds the misses
    // of a candidate whose `b` end moved first.
    let reverse = floor.from_b;
    // Tracker lines run between integer rows with y the major axis: then a.y + ±1·i is an
    // exact integer and needs no rounding.
    let y_exact = sy.abs() == 1.0 && a.y.fract() == 0.0 && a.y.abs() < 8_388_608.0;
    let (y0, ystep) = (a.y as i32, sy as i32);
    for k in 0..=n {
        let i = if reverse { n - k } else { k };
        let x = round_i32(a.x + sx * i as f32);
        let y = if y_exact {
            y0 + ystep * i
        } else {
            round_i32(a.y + sy * i as f32)
        };
        px.push((x, y));
        // Hit or miss is a coin flip along a line: count without branching on it.
        let hit = probe.hit(x, y);
        hits += usize::from(hit);
        effective += if !hit && run >= min_run { run } else { 0 };
        run = if hit { run + 1 } else { 0 };
        // Even if every remaining pixel hits (and the current run counts), the candidate
        // fails the floor. Checked at every pixel: at a miss it is the bound of the
        // run-by-run count, at a hit a looser one, so it fires no later.
        if (effective + run + (n - k) as usize) as isize <= limit {
            return None;
        }
    }
    if run >= min_run {
        effective += run;
    }
    Some((hits, effective, total))
}

/// Edge hits of the pixels `px` shifted by `shift` columns (the texture probes).
fn shifted_hits(probe: &impl HitProbe, px: &[(i32, i32)], shift: i32) -> usize {
    px.iter()
        .filter(|&&(x, y)| probe.hit(x.saturating_add(shift), y))
        .count()
}

/// [`line_fitness`], skipping the texture probes (and returning 0) when the run score cannot
/// pass `floor`: the tracker's 121-candidate search only needs candidates that beat the best.
/// `buf` holds the line's pixels (reused between calls).
pub(super) fn fitness_above(
    probe: &impl HitProbe,
    support: Point2<f32>,
    bottom: Point2<f32>,
    params: &RoadLineParams,
    floor: Floor,
    buf: &mut Vec<(i32, i32)>,
) -> f32 {
    let len = (bottom - support).norm();
    if len.is_nan() || len <= params.min_line_length {
        return 0.0;
    }
    let Some((hits, effective, total)) =
        walk_hits(probe, support, bottom, params.min_run, floor, buf)
    else {
        return 0.0;
    };
    let score = effective as f32 / total as f32;
    if hits == 0 || floor.fails(score) {
        return 0.0;
    }
    let count = |shift| shifted_hits(probe, buf, shift);
    if hits < count(params.texture_shift.saturating_neg()) + count(params.texture_shift) {
        return 0.0;
    }
    score
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]
        /// The dilated map answers every probe, inside or outside the image, like the
        /// three-pixel test on the edge map.
        #[test]
        fn hit_map_matches_raw_probe(w in 1u32..12, h in 1u32..6, seed in any::<u64>()) {
            let mut s = seed;
            let e = GrayImage::from_fn(w, h, |_, _| {
                s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                image::Luma([if s >> 61 == 0 { 255 } else { 0 }])
            });
            let map = HitMap::new(&e);
            for y in -2..h as i32 + 2 {
                for x in -4..w as i32 + 4 {
                    prop_assert_eq!(map.hit(x, y), RawProbe(&e).hit(x, y), "({}, {})", x, y);
                }
            }
        }

        /// The tracker's early exit is exact: the pruned score is the full score whenever the
        /// latter beats the floor, and 0 otherwise.
        #[test]
        fn pruned_fitness_is_exact(
            seed in any::<u32>(),
            density in 1u32..4,
            col in 1u32..8,
            (o0, o1) in (-2.5f32..2.5, -2.5f32..2.5),
            sy in -5.0f32..25.0, by in 25.0f32..70.0,
            floor in -0.1f32..1.1,
            tie in any::<bool>(),
            from_b in any::<bool>(),
            int_rows in any::<bool>(),
        ) {
            // Integer end rows (the tracker's case) take the exact-row path of the walk.
            let (sy, by) = if int_rows { (sy.round(), by.round()) } else { (sy, by) };
            // Lines roughly along a mostly-on column: long runs broken by gaps, scores over
            // the whole range, so the early exit fires near the floor.
            let e = GrayImage::from_fn(80, 60, |x, y| {
                let v = (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ seed) % 7;
                image::Luma([if x % 9 == 0 && v != 0 || v < density - 1 { 255 } else { 0 }])
            });
            let p = RoadLineParams { min_line_length: 3.0, ..Default::default() };
            let x = (9 * col) as f32;
            let (s, b) = (Point2::new(x + o0, sy), Point2::new(x + o1, by));
            let full = line_fitness(&e, s, b, &p);
            let floor = Floor { value: floor, tie, from_b };
            let pruned = fitness_above(&HitMap::new(&e), s, b, &p, floor, &mut Vec::new());
            let passes = if tie { full >= floor.value } else { full > floor.value };
            prop_assert_eq!(pruned, if passes { full } else { 0.0 });
            // Exact ties: a tie-eligible candidate keeps its score, another one is dropped.
            let map = HitMap::new(&e);
            let at = |tie| fitness_above(&map, s, b, &p, Floor { value: full, tie, from_b }, &mut Vec::new());
            prop_assert_eq!(at(true), full);
            prop_assert_eq!(at(false), 0.0);
        }
    }
}
