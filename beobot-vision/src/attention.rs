//! Winner-take-all with inhibition of return and salient-region extraction, as Beobot's
//! localiser runs it (INVT `BeobotBrainMT::findObjects`; Walther & Koch 2006): the winner
//! is the arg-max of the current saliency map; its region is grown from the winning
//! feature map (Walther & Koch 2006 shape, falling back to the conspicuity map and then the
//! saliency map); the region, blurred, is then suppressed in the saliency map.
//!
//! The morphological clean-up of Walther's `estimateShape` (opening and closing with a 5x5
//! diamond) is not applied: the mask is the raw 4-connected component.

use crate::normalize::gaussian_blur_rows_raw;
use crate::pyramid::FloatImage;
use crate::saliency::SaliencyMaps;

/// Parameters of [`salient_regions`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct AttentionParams {
    /// Most regions returned. Default 5 (BeobotBrainMT).
    pub max_regions: usize,
    /// Stop when the current maximum falls to this fraction of the first. Default 0.05.
    pub stop_fraction: f32,
    /// Segmentation threshold relative to the seed value. Default 0.4. Walther & Koch's 0.05
    /// (SaliencyToolbox `fastSegmentMap`) belongs with maps normalized by the iterative N(.),
    /// whose inhibition removes the broad halo a coarse surround leaves around an object; the
    /// local-maxima N(.) Beobot runs only scales a map, so at 0.05 the first region covers
    /// most of the frame (1.05 regions a frame on the 100 MIT1003 images at 160 px). At 0.4
    /// the default front end gives 4.88 regions a frame of 38.0 map cells mean on those images
    /// and 4.97 of 32.4 on every third CamVid frame, as the iterative N(.) at 0.05 does (4.84
    /// of 38.0; 4.98 of 30.0) and close to the 4.78-4.98 regions a frame of dissertation
    /// Table 2.12. Shapes larger than `max_shape_fraction` fall back to the conspicuity and
    /// then the saliency map.
    pub segment_threshold: f32,
    /// A shape is accepted only below this fraction of the map area. Default 0.10.
    pub max_shape_fraction: f32,
    /// Stop once a region covers this fraction of the map. Default 0.5.
    pub stop_area_fraction: f32,
    /// Sigma of the suppression blur, map pixels. Default 4 (INVT convGauss 4,4).
    pub ior_sigma_px: f32,
    /// A region whose box overlaps an earlier one by more than this (mean of the two
    /// overlap/area ratios) is discarded. Default 0.66.
    pub max_overlap: f32,
    /// Box sides forced into `[min, max]` fractions of the image side (the correction for
    /// SIFT matching; Siagian & Itti 2009). Default 0.35 and 0.5; `0.0` and `1.0` turn it off.
    pub box_min_fraction: f32,
    /// See `box_min_fraction`.
    pub box_max_fraction: f32,
}

impl Default for AttentionParams {
    fn default() -> Self {
        Self {
            max_regions: 5,
            stop_fraction: 0.05,
            segment_threshold: 0.4,
            max_shape_fraction: 0.10,
            stop_area_fraction: 0.5,
            ior_sigma_px: 4.0,
            max_overlap: 0.66,
            box_min_fraction: 0.35,
            box_max_fraction: 0.5,
        }
    }
}

impl AttentionParams {
    /// Checks the fields: every fraction and threshold finite, the fractions of the map and
    /// image in `[0, 1]` (`stop_fraction`, `max_shape_fraction`, `stop_area_fraction`, the box
    /// fractions), `segment_threshold` and `max_overlap` finite, `ior_sigma_px` in
    /// `[0, 1e4]`. [`salient_regions`] itself takes any values (a NaN compares false, so it
    /// only stops early); [`crate::frontend::front_end`] refuses invalid ones.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`](crate::VisionError::InvalidParameter) naming the first field out of range.
    pub fn validate(&self) -> Result<(), crate::VisionError> {
        use crate::numeric::in_range;
        in_range("stop_fraction", self.stop_fraction, 0.0, 1.0)?;
        in_range(
            "segment_threshold",
            self.segment_threshold,
            f32::MIN,
            f32::MAX,
        )?;
        in_range("max_shape_fraction", self.max_shape_fraction, 0.0, 1.0)?;
        in_range("stop_area_fraction", self.stop_area_fraction, 0.0, 1.0)?;
        in_range("ior_sigma_px", self.ior_sigma_px, 0.0, 1e4)?;
        in_range("max_overlap", self.max_overlap, f32::MIN, f32::MAX)?;
        in_range("box_min_fraction", self.box_min_fraction, 0.0, 1.0)?;
        in_range("box_max_fraction", self.box_max_fraction, 0.0, 1.0)?;
        Ok(())
    }
}

/// A winner of the saliency competition.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SalientPoint {
    /// Position in input-image pixels (center of the winning map cell).
    pub x: f32,
    /// Position in input-image pixels.
    pub y: f32,
    /// Saliency-map value at the win (before suppression of earlier winners took effect it
    /// may be lower than the first winner's).
    pub value: f32,
    /// Map-level column of the winner.
    pub map_x: u32,
    /// Map-level row of the winner.
    pub map_y: u32,
    /// Index of the winning sub-channel in [`SaliencyMaps::channels`].
    pub channel: usize,
    /// Index of the winning center-surround map in that sub-channel.
    pub cs_index: usize,
}

/// Which map the region shape came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ShapeSource {
    /// The winning center-surround feature map.
    FeatureMap,
    /// The winning sub-channel's conspicuity map.
    ConspicuityMap,
    /// The saliency map.
    SaliencyMap,
}

/// A binary mask at the map level.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RegionMask {
    /// Map width.
    pub width: u32,
    /// Map height.
    pub height: u32,
    /// Row-major membership.
    pub bits: Vec<bool>,
}

impl RegionMask {
    /// Number of set cells.
    #[must_use]
    pub fn area(&self) -> usize {
        self.bits.iter().filter(|&&b| b).count()
    }

    /// Whether cell `(x, y)` is set (false outside).
    #[must_use]
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x < self.width
            && y < self.height
            && self.bits.get(y as usize * self.width as usize + x as usize) == Some(&true)
    }
}

/// A salient region: its winner, a bounding box in input pixels and a mask at map level.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SalientRegion {
    /// The salient point.
    pub point: SalientPoint,
    /// Bounding box `[x0, y0, x1, y1]` in input pixels, end exclusive, after the size
    /// correction.
    pub bbox: [u32; 4],
    /// Box of the mask itself (padded by one map cell), input pixels, end exclusive.
    pub mask_bbox: [u32; 4],
    /// The region's cells at map level.
    pub mask: RegionMask,
    /// Which map gave the shape.
    pub source: ShapeSource,
}

/// 4-connected component of `{v >= t * v(seed)}` containing the seed.
fn grow(map: &[f32], w: usize, h: usize, seed: (usize, usize), t: f32) -> Option<Vec<bool>> {
    let sv = map[seed.1 * w + seed.0];
    if sv.is_nan() || sv <= 1e-3 * map.iter().copied().fold(0.0f32, f32::max) || sv <= 0.0 {
        return None;
    }
    let thr = t * sv;
    let mut bits = vec![false; w * h];
    let mut stack = vec![seed];
    bits[seed.1 * w + seed.0] = true;
    while let Some((x, y)) = stack.pop() {
        let mut push = |nx: usize, ny: usize| {
            let i = ny * w + nx;
            if !bits[i] && map[i] >= thr {
                bits[i] = true;
                stack.push((nx, ny));
            }
        };
        if x > 0 {
            push(x - 1, y);
        }
        if x + 1 < w {
            push(x + 1, y);
        }
        if y > 0 {
            push(x, y - 1);
        }
        if y + 1 < h {
            push(x, y + 1);
        }
    }
    Some(bits)
}

/// Places a window of length `target` on `0..n` around the old span `[lo, hi)` keeping `p` at
/// least `slack` inside.
fn fit_axis(lo: f32, hi: f32, p: f32, n: f32, minf: f32, maxf: f32, slack: f32) -> (u32, u32) {
    let len = hi - lo;
    let target = len.clamp(minf * n, maxf * n).min(n);
    let mid = 0.5 * (lo + hi);
    let mut a = mid - target / 2.0;
    let (lo_p, hi_p) = (p + slack - target, p - slack);
    if lo_p <= hi_p {
        a = a.clamp(lo_p, hi_p);
    }
    a = a.clamp(0.0, n - target);
    (
        a.round() as u32,
        ((a + target).round() as u32).min(n as u32),
    )
}

fn overlap(a: &[u32; 4], b: &[u32; 4]) -> f32 {
    let ix = a[2].min(b[2]).saturating_sub(a[0].max(b[0])) as f32;
    let iy = a[3].min(b[3]).saturating_sub(a[1].max(b[1])) as f32;
    let inter = ix * iy;
    let area = |r: &[u32; 4]| ((r[2] - r[0]) as f32 * (r[3] - r[1]) as f32).max(1.0);
    0.5 * (inter / area(a) + inter / area(b))
}

/// Ordered salient regions of one frame (the first is the most salient).
///
/// Never fails: a map with no positive value yields no regions.
///
/// # Example
/// ```
/// use beobot_vision::attention::{salient_regions, AttentionParams};
/// use beobot_vision::saliency::{saliency_maps, SaliencyParams};
/// let mut img = image::RgbImage::from_pixel(160, 120, image::Rgb([40, 40, 40]));
/// for y in 20..36 { for x in 20..36 { img.put_pixel(x, y, image::Rgb([250, 250, 30])); } }
/// let maps = saliency_maps(&img, &SaliencyParams::default()).unwrap();
/// let regions = salient_regions(&maps, &AttentionParams::default());
/// let p = regions[0].point;
/// assert!((16.0..40.0).contains(&p.x) && (16.0..40.0).contains(&p.y), "{p:?}");
/// ```
#[must_use]
pub fn salient_regions(maps: &SaliencyMaps, params: &AttentionParams) -> Vec<SalientRegion> {
    let (mw, mh) = (
        maps.saliency.width() as usize,
        maps.saliency.height() as usize,
    );
    let (sx, sy) = maps.map_scale();
    let (iw, ih) = (maps.input_size.0 as f32, maps.input_size.1 as f32);
    let mut sm = maps.saliency.as_raw().clone();
    let first = sm.iter().copied().fold(0.0f32, f32::max);
    let mut out: Vec<SalientRegion> = Vec::new();
    if first.is_nan() || first <= 0.0 || params.max_regions == 0 {
        return out;
    }
    let mut blur = vec![0.0f32; mw * mh];
    // Each round suppresses the winner, so this terminates; the cap guards discarded overlaps.
    for _round in 0..params.max_regions.saturating_mul(4) {
        if out.len() >= params.max_regions {
            break;
        }
        let (mut bi, mut bv) = (0usize, f32::NEG_INFINITY);
        for (i, &v) in sm.iter().enumerate() {
            if v > bv {
                bv = v;
                bi = i;
            }
        }
        if bv <= params.stop_fraction * first || bv <= 0.0 {
            break;
        }
        let (x, y) = (bi % mw, bi / mw);
        // Winning sub-channel and feature map at the winner.
        let (mut ch, mut chv) = (0usize, f32::NEG_INFINITY);
        for (j, c) in maps.channels.iter().enumerate() {
            let v = c.weight * c.conspicuity.as_raw()[bi];
            if v > chv {
                chv = v;
                ch = j;
            }
        }
        let c = &maps.channels[ch];
        let (mut cs, mut csv) = (0usize, f32::NEG_INFINITY);
        for (k, m) in c.normalized_cs.iter().enumerate() {
            if m.as_raw()[bi] > csv {
                csv = m.as_raw()[bi];
                cs = k;
            }
        }
        let area_cap = params.max_shape_fraction * (mw * mh) as f32;
        let candidates: [(&[f32], ShapeSource); 3] = [
            (c.normalized_cs[cs].as_raw(), ShapeSource::FeatureMap),
            (c.conspicuity.as_raw(), ShapeSource::ConspicuityMap),
            (&sm, ShapeSource::SaliencyMap),
        ];
        let mut chosen = None;
        for (m, src) in candidates {
            if let Some(bits) = grow(m, mw, mh, (x, y), params.segment_threshold) {
                let a = bits.iter().filter(|&&b| b).count();
                let ok = a > 0 && (a as f32) < area_cap;
                if ok || src == ShapeSource::SaliencyMap {
                    chosen = Some((bits, src));
                    break;
                }
            }
        }
        let (bits, source) = chosen.unwrap_or_else(|| {
            let mut b = vec![false; mw * mh];
            b[bi] = true;
            (b, ShapeSource::SaliencyMap)
        });
        let area = bits.iter().filter(|&&b| b).count();
        // The mask's extent (empty: x0 > x1, y0 > y1).
        let (mut x0, mut y0, mut x1, mut y1) = (mw, mh, 0usize, 0usize);
        for (i, _) in bits.iter().enumerate().filter(|(_, b)| **b) {
            x0 = x0.min(i % mw);
            x1 = x1.max(i % mw);
            y0 = y0.min(i / mw);
            y1 = y1.max(i / mw);
        }
        // Suppress: blurred mask scaled to [0, 3], clamped to 1 (BeobotBrainMT). The blur
        // skips the rows outside the mask (same result).
        let maskf: Vec<f32> = bits.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
        gaussian_blur_rows_raw(
            &maskf,
            (mw, mh),
            params.ior_sigma_px.max(0.1),
            mw.max(mh),
            y0..y1 + 1,
            &mut blur,
        );
        let bmax = blur.iter().copied().fold(0.0f32, f32::max);
        if bmax > 0.0 {
            for (s, b) in sm.iter_mut().zip(&blur) {
                *s *= 1.0 - (3.0 * b / bmax).min(1.0);
            }
        }
        sm[bi] = 0.0;
        // Boxes: the extent and a map pixel around it.
        let (x0, y0) = (x0.saturating_sub(1), y0.saturating_sub(1));
        let (x1, y1) = ((x1 + 2).min(mw), (y1 + 2).min(mh));
        let mask_bbox = [
            (x0 as f32 * sx) as u32,
            (y0 as f32 * sy) as u32,
            ((x1 as f32 * sx).ceil() as u32).min(maps.input_size.0),
            ((y1 as f32 * sy).ceil() as u32).min(maps.input_size.1),
        ];
        let point = SalientPoint {
            x: (x as f32 + 0.5) * sx,
            y: (y as f32 + 0.5) * sy,
            value: bv,
            map_x: x as u32,
            map_y: y as u32,
            channel: ch,
            cs_index: cs,
        };
        let stop = area as f32 >= params.stop_area_fraction * (mw * mh) as f32;
        if out
            .iter()
            .all(|r| overlap(&r.mask_bbox, &mask_bbox) <= params.max_overlap)
        {
            let (bx0, bx1) = fit_axis(
                mask_bbox[0] as f32,
                mask_bbox[2] as f32,
                point.x,
                iw,
                params.box_min_fraction,
                params.box_max_fraction,
                5.0,
            );
            let (by0, by1) = fit_axis(
                mask_bbox[1] as f32,
                mask_bbox[3] as f32,
                point.y,
                ih,
                params.box_min_fraction,
                params.box_max_fraction,
                5.0,
            );
            out.push(SalientRegion {
                point,
                bbox: [bx0, by0, bx1, by1],
                mask_bbox,
                mask: RegionMask {
                    width: mw as u32,
                    height: mh as u32,
                    bits,
                },
                source,
            });
        }
        if stop {
            break;
        }
    }
    out
}

/// The saliency map resampled to the input size (bilinear), for display or evaluation.
///
/// # Example
/// ```
/// use beobot_vision::saliency::{saliency_maps, SaliencyParams};
/// let img = image::RgbImage::from_pixel(64, 64, image::Rgb([9, 9, 9]));
/// let maps = saliency_maps(&img, &SaliencyParams::default()).unwrap();
/// assert_eq!(beobot_vision::attention::saliency_at_input_size(&maps).dimensions(), (64, 64));
/// ```
#[must_use]
pub fn saliency_at_input_size(maps: &SaliencyMaps) -> FloatImage {
    // Maps from `saliency_maps` are never empty; hand-built empty or oversized ones give an
    // empty image rather than a panic.
    crate::pyramid::resize_bilinear(&maps.saliency, maps.input_size.0, maps.input_size.1)
        .unwrap_or_else(|_| FloatImage::new(0, 0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::saliency::{SaliencyParams, saliency_maps};
    use image::{Rgb, RgbImage};

    #[test]
    fn fit_axis_hand_values() {
        // A 10-px span at 40..50 in a 160-px image grows to 56 px (35%) around its middle 45:
        // 17..73.
        assert_eq!(fit_axis(40.0, 50.0, 45.0, 160.0, 0.35, 0.5, 5.0), (17, 73));
        // A 120-px span is cut to 80 px; centerd on 60 it would start at 20, but p = 20 must
        // stay 5 px inside, so it starts at 15: 15..95.
        assert_eq!(fit_axis(0.0, 120.0, 20.0, 160.0, 0.35, 0.5, 5.0), (15, 95));
        // Disabled correction keeps the span.
        assert_eq!(fit_axis(40.0, 50.0, 45.0, 160.0, 0.0, 1.0, 5.0), (40, 50));
    }

    #[test]
    fn overlap_hand_values() {
        assert_eq!(overlap(&[0, 0, 10, 10], &[0, 0, 10, 10]), 1.0);
        assert_eq!(overlap(&[0, 0, 10, 10], &[5, 0, 15, 10]), 0.5);
        assert_eq!(overlap(&[0, 0, 10, 10], &[20, 20, 30, 30]), 0.0);
    }

    #[test]
    fn two_blobs_found_in_order() {
        let mut img = RgbImage::from_pixel(160, 120, Rgb([60, 60, 60]));
        for y in 16..32 {
            for x in 16..32 {
                img.put_pixel(x, y, Rgb([255, 30, 30]));
            }
        }
        for y in 80..92 {
            for x in 120..132 {
                img.put_pixel(x, y, Rgb([30, 30, 200]));
            }
        }
        let maps = saliency_maps(&img, &SaliencyParams::default()).unwrap();
        let r = salient_regions(
            &maps,
            &AttentionParams {
                box_min_fraction: 0.0,
                box_max_fraction: 1.0,
                ..AttentionParams::default()
            },
        );
        assert!(r.len() >= 2, "{}", r.len());
        let near =
            |p: &SalientPoint, x: f32, y: f32| (p.x - x).abs() < 16.0 && (p.y - y).abs() < 16.0;
        assert!(near(&r[0].point, 24.0, 24.0) || near(&r[0].point, 126.0, 86.0));
        assert!(r.iter().take(3).any(|q| near(&q.point, 24.0, 24.0)));
        assert!(r.iter().take(3).any(|q| near(&q.point, 126.0, 86.0)));
        for q in &r {
            assert!(q.mask.area() > 0);
            assert!(q.mask.contains(q.point.map_x, q.point.map_y));
            assert!(q.bbox[0] as f32 <= q.point.x && q.point.x <= q.bbox[2] as f32);
        }
    }

    #[test]
    fn flat_image_has_no_regions() {
        let img = RgbImage::from_pixel(64, 64, Rgb([100, 100, 100]));
        let maps = saliency_maps(&img, &SaliencyParams::default()).unwrap();
        assert!(salient_regions(&maps, &AttentionParams::default()).is_empty());
    }
}
