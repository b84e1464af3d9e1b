//! Felzenszwalb–Huttenlocher graph-based segmentation (IJCV 2004; original C++ semantics,
//! Felzenszwalb & Huttenlocher 2004), used by the road-region estimator of dissertation 4.2.1.
//!
//! Steps: separable Gaussian smoothing of R, G, B (sigma, mask length ⌈4σ⌉+1); an
//! 8-connected grid graph built as four forward edges per pixel weighted by the Euclidean
//! distance of the smoothed RGB vectors; edges sorted (stable radix sort on the f32 bit
//! pattern); union–find merging when `w ≤ min(Int(C1) + k/|C1|, Int(C2) + k/|C2|)`; a final
//! pass joining components smaller than `min_size`. Because 8-connectivity can leave a
//! component connected only through a diagonal, labels are finally split into 4-connected
//! pieces and pieces below `min_size` join a 4-adjacent piece, so every output segment is
//! 4-connected.

use image::RgbImage;

use crate::VisionError;

/// Parameters of [`segment_image`]. Defaults: sigma 0.5, k 400, min size 100 (INVT
/// `SuperPixelRoadSegmenter`, dissertation 4.2.1 on the 80×60 image).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SegmentationParams {
    /// Gaussian pre-smoothing sigma (pixels, in `0 ..=` [`MAX_SIGMA`]; values below 0.01 are
    /// raised to 0.01). The mask has ⌈4σ⌉ + 1 taps per side, so the bound keeps it at most
    /// 201 taps.
    pub sigma: f32,
    /// Scale constant k of tau(C) = k/|C| (color units, finite, ≥ 0). Default 400.
    pub k: f32,
    /// Components smaller than this (pixels) are merged into a neighbor. Default 100.
    pub min_size: usize,
}

impl Default for SegmentationParams {
    fn default() -> Self {
        Self {
            sigma: 0.5,
            k: 400.0,
            min_size: 100,
        }
    }
}

/// Largest accepted [`SegmentationParams::sigma`], pixels. Smoothing wider than this has no
/// use on the 80×60 road image and would make the mask (and the time) grow without bound.
pub const MAX_SIGMA: f32 = 50.0;

/// A label image: one segment id per pixel, ids dense in `0..count`, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Segmentation {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major labels.
    pub labels: Vec<u32>,
    /// Number of segments.
    pub count: usize,
}

impl Segmentation {
    /// Label of pixel (x, y).
    ///
    /// # Panics
    /// When (x, y) is outside the image, like slice indexing.
    #[must_use]
    pub fn label(&self, x: u32, y: u32) -> u32 {
        assert!(
            x < self.width && y < self.height,
            "pixel outside the label image"
        );
        self.labels[y as usize * self.width as usize + x as usize]
    }

    /// Pixel count of every segment.
    #[must_use]
    pub fn sizes(&self) -> Vec<usize> {
        let mut s = vec![0usize; self.count];
        for &l in &self.labels {
            s[l as usize] += 1;
        }
        s
    }

    /// Mean RGB color of every segment in `image` (which must have the same size).
    #[must_use]
    pub fn mean_colors(&self, image: &RgbImage) -> Vec<[f32; 3]> {
        let mut sum = vec![[0f64; 3]; self.count];
        let mut n = vec![0usize; self.count];
        for (p, &l) in image.pixels().zip(&self.labels) {
            for c in 0..3 {
                sum[l as usize][c] += f64::from(p[c]);
            }
            n[l as usize] += 1;
        }
        sum.iter()
            .zip(&n)
            .map(|(s, &k)| {
                let k = k.max(1) as f64;
                [(s[0] / k) as f32, (s[1] / k) as f32, (s[2] / k) as f32]
            })
            .collect()
    }
}

/// Smooths one channel plane separably (rows then columns) with the FH mask, clamping at the
/// borders like the original `convolve_even`.
fn smooth(plane: &[f32], w: usize, h: usize, sigma: f32) -> Vec<f32> {
    let sigma = sigma.max(0.01);
    let len = (4.0 * sigma).ceil() as usize + 1;
    let mut mask: Vec<f32> = (0..len)
        .map(|i| (-0.5 * (i as f32 / sigma).powi(2)).exp())
        .collect();
    let sum: f32 = 2.0 * mask.iter().sum::<f32>() - mask[0];
    for m in &mut mask {
        *m /= sum;
    }
    let mut tmp = vec![0f32; w * h];
    for y in 0..h {
        let row = &plane[y * w..(y + 1) * w];
        for x in 0..w {
            let mut acc = mask[0] * row[x];
            for (i, &m) in mask.iter().enumerate().skip(1) {
                acc += m * (row[x.saturating_sub(i)] + row[(x + i).min(w - 1)]);
            }
            tmp[y * w + x] = acc;
        }
    }
    let mut out = vec![0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut acc = mask[0] * tmp[y * w + x];
            for (i, &m) in mask.iter().enumerate().skip(1) {
                acc += m * (tmp[y.saturating_sub(i) * w + x] + tmp[(y + i).min(h - 1) * w + x]);
            }
            out[y * w + x] = acc;
        }
    }
    out
}

/// Union–find with union by size and path halving (the FH `universe`). Parent, size and the
/// merge threshold of a node share one record so a lookup touches one cache line.
struct Universe {
    nodes: Vec<Node>,
}

#[derive(Clone, Copy)]
struct Node {
    parent: u32,
    size: u32,
    thr: f32,
}

impl Universe {
    fn new(n: usize, thr: f32) -> Self {
        Self {
            nodes: (0..n as u32)
                .map(|i| Node {
                    parent: i,
                    size: 1,
                    thr,
                })
                .collect(),
        }
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.nodes[x as usize].parent != x {
            let p = self.nodes[x as usize].parent;
            self.nodes[x as usize].parent = self.nodes[p as usize].parent;
            x = p;
        }
        x
    }
    fn size(&self, r: u32) -> usize {
        self.nodes[r as usize].size as usize
    }
    fn join(&mut self, a: u32, b: u32) -> u32 {
        let (big, small) = if self.nodes[a as usize].size >= self.nodes[b as usize].size {
            (a, b)
        } else {
            (b, a)
        };
        self.nodes[small as usize].parent = big;
        self.nodes[big as usize].size += self.nodes[small as usize].size;
        big
    }
}

/// Stable LSD radix sort of (key, payload) by key (3 passes of 11 bits). Non-negative f32
/// bit patterns sort like the floats.
fn radix_sort(keys: &mut Vec<u32>, vals: &mut Vec<u32>) {
    let n = keys.len();
    let mut k2 = vec![0u32; n];
    let mut v2 = vec![0u32; n];
    for pass in 0..3 {
        let shift = pass * 11;
        let mut count = [0usize; 2049];
        for &k in keys.iter() {
            count[((k >> shift) & 0x7FF) as usize + 1] += 1;
        }
        for i in 0..2048 {
            count[i + 1] += count[i];
        }
        for i in 0..n {
            let b = ((keys[i] >> shift) & 0x7FF) as usize;
            k2[count[b]] = keys[i];
            v2[count[b]] = vals[i];
            count[b] += 1;
        }
        std::mem::swap(keys, &mut k2);
        std::mem::swap(vals, &mut v2);
    }
}

/// Segments an RGB image (Felzenszwalb–Huttenlocher, see the module docs).
///
/// # Errors
/// [`VisionError::EmptyImage`] for a zero-sized image; [`VisionError::InvalidParameter`] for a
/// negative or non-finite sigma or k, or sigma above [`MAX_SIGMA`];
/// [`VisionError::TooLarge`] when the edge list (4 edges per pixel, 32-bit edge ids) cannot
/// be indexed: at most 2^30 − 1 pixels.
///
/// # Example
/// ```
/// use beobot_vision::segmentation::{segment_image, SegmentationParams};
/// // Two flat halves, no smoothing: two segments.
/// let img = image::RgbImage::from_fn(40, 20, |x, _| image::Rgb(if x < 20 { [0, 0, 0] } else { [200, 50, 50] }));
/// let s = segment_image(&img, &SegmentationParams { sigma: 0.0, min_size: 10, ..Default::default() }).unwrap();
/// assert_eq!(s.count, 2);
/// assert_ne!(s.label(0, 0), s.label(39, 0));
/// ```
pub fn segment_image(
    image: &RgbImage,
    params: &SegmentationParams,
) -> Result<Segmentation, VisionError> {
    let (wu, hu) = image.dimensions();
    if wu == 0 || hu == 0 {
        return Err(VisionError::EmptyImage {
            width: wu,
            height: hu,
        });
    }
    if !(params.sigma.is_finite() && params.sigma >= 0.0 && params.sigma <= MAX_SIGMA) {
        return Err(VisionError::InvalidParameter {
            name: "sigma",
            reason: format!(
                "must be finite and in [0, {MAX_SIGMA}], got {}",
                params.sigma
            ),
        });
    }
    if !(params.k.is_finite() && params.k >= 0.0) {
        return Err(VisionError::InvalidParameter {
            name: "k",
            reason: format!("must be finite and >= 0, got {}", params.k),
        });
    }
    // Edge ids are pixel << 2 | direction in a u32; checked before anything is allocated.
    let n = crate::numeric::checked_len(wu, hu, 4, 8, "segmentation edge list")? / 4;
    if n > (u32::MAX >> 2) as usize {
        return Err(VisionError::TooLarge {
            width: wu,
            height: hu,
            reason: "too many pixels for 32-bit edge ids",
        });
    }
    let (w, h) = (wu as usize, hu as usize);
    let raw = image.as_raw();
    let planes: Vec<Vec<f32>> = (0..3)
        .map(|c| {
            let p: Vec<f32> = (0..n).map(|i| f32::from(raw[3 * i + c])).collect();
            smooth(&p, w, h, params.sigma)
        })
        .collect();
    // Interleaved copy: one cache line serves all three channels of a pixel.
    let rgb: Vec<[f32; 3]> = (0..n)
        .map(|i| [planes[0][i], planes[1][i], planes[2][i]])
        .collect();
    let diff = |a: usize, b: usize| {
        let (p, q) = (rgb[a], rgb[b]);
        let (d0, d1, d2) = (p[0] - q[0], p[1] - q[1], p[2] - q[2]);
        (d0 * d0 + d1 * d1 + d2 * d2).sqrt()
    };
    // Edges as (weight bits, edge id); the id encodes pixel and direction.
    let mut keys = Vec::with_capacity(4 * n);
    let mut ids = Vec::with_capacity(4 * n);
    for y in 0..h {
        for x in 0..w {
            let a = y * w + x;
            let base = (a as u32) << 2;
            if x + 1 < w {
                keys.push(diff(a, a + 1).to_bits());
                ids.push(base);
            }
            if y + 1 < h {
                keys.push(diff(a, a + w).to_bits());
                ids.push(base | 1);
            }
            if x + 1 < w && y + 1 < h {
                keys.push(diff(a, a + w + 1).to_bits());
                ids.push(base | 2);
            }
            if x + 1 < w && y > 0 {
                keys.push(diff(a, a - w + 1).to_bits());
                ids.push(base | 3);
            }
        }
    }
    radix_sort(&mut keys, &mut ids);
    let other = |id: u32| {
        let a = (id >> 2) as usize;
        match id & 3 {
            0 => a + 1,
            1 => a + w,
            2 => a + w + 1,
            _ => a + 1 - w,
        }
    };
    let mut u = Universe::new(n, params.k);
    for (&kb, &id) in keys.iter().zip(&ids) {
        let wgt = f32::from_bits(kb);
        let a = u.find(id >> 2);
        let b = u.find(other(id) as u32);
        if a != b && wgt <= u.nodes[a as usize].thr && wgt <= u.nodes[b as usize].thr {
            let r = u.join(a, b);
            u.nodes[r as usize].thr = wgt + params.k / u.size(r) as f32;
        }
    }
    if params.min_size > 1 {
        for &id in &ids {
            let a = u.find(id >> 2);
            let b = u.find(other(id) as u32);
            if a != b && (u.size(a) < params.min_size || u.size(b) < params.min_size) {
                u.join(a, b);
            }
        }
    }
    let roots: Vec<u32> = (0..n as u32).map(|i| u.find(i)).collect();
    let split = split_four_connected(&roots, wu, hu);
    Ok(merge_small_four_connected(&split, params.min_size))
}

/// The min-size rule again after the 4-connected split: a piece smaller than `min_size`
/// joins a 4-adjacent piece (raster order), so the result stays 4-connected.
fn merge_small_four_connected(seg: &Segmentation, min_size: usize) -> Segmentation {
    if min_size <= 1 || seg.count <= 1 {
        return seg.clone();
    }
    let (w, h) = (seg.width as usize, seg.height as usize);
    let mut u = Universe::new(seg.count, 0.0);
    for (l, s) in seg.sizes().into_iter().enumerate() {
        u.nodes[l].size = s as u32;
    }
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            for j in [(x + 1 < w).then(|| i + 1), (y + 1 < h).then(|| i + w)]
                .into_iter()
                .flatten()
            {
                let (a, b) = (u.find(seg.labels[i]), u.find(seg.labels[j]));
                if a != b && (u.size(a) < min_size || u.size(b) < min_size) {
                    u.join(a, b);
                }
            }
        }
    }
    let mut map = vec![u32::MAX; seg.count];
    let mut next = 0u32;
    let labels = seg
        .labels
        .iter()
        .map(|&l| {
            let r = u.find(l) as usize;
            if map[r] == u32::MAX {
                map[r] = next;
                next += 1;
            }
            map[r]
        })
        .collect();
    Segmentation {
        width: seg.width,
        height: seg.height,
        labels,
        count: next as usize,
    }
}

/// Relabels so that each label is one 4-connected component of equal input labels, ids in
/// raster order of first appearance.
fn split_four_connected(input: &[u32], w: u32, h: u32) -> Segmentation {
    let (wu, hu) = (w as usize, h as usize);
    let mut labels = vec![u32::MAX; input.len()];
    let mut count = 0u32;
    let mut stack = Vec::new();
    for start in 0..input.len() {
        if labels[start] != u32::MAX {
            continue;
        }
        let src = input[start];
        labels[start] = count;
        stack.push(start);
        while let Some(p) = stack.pop() {
            let (x, y) = (p % wu, p / wu);
            let mut visit = |q: usize| {
                if labels[q] == u32::MAX && input[q] == src {
                    labels[q] = count;
                    stack.push(q);
                }
            };
            if x > 0 {
                visit(p - 1);
            }
            if x + 1 < wu {
                visit(p + 1);
            }
            if y > 0 {
                visit(p - wu);
            }
            if y + 1 < hu {
                visit(p + wu);
            }
        }
        count += 1;
    }
    Segmentation {
        width: w,
        height: h,
        labels,
        count: count as usize,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn smoothing_mask_is_normalized() {
        let p = vec![10.0f32; 25];
        let s = smooth(&p, 5, 5, 0.8);
        assert!(s.iter().all(|v| (v - 10.0).abs() < 1e-4));
        // sigma 0.5: taps exp(0), exp(-2), exp(-8) over 1 + 2(e^-2 + e^-8).
        let mut imp = vec![0.0f32; 9];
        imp[4] = 1.0;
        let s = smooth(&imp, 9, 1, 0.5);
        let z = 1.0 + 2.0 * ((-2.0f32).exp() + (-8.0f32).exp());
        assert!((s[4] - 1.0 / z).abs() < 1e-6);
        assert!((s[3] - (-2.0f32).exp() / z).abs() < 1e-6);
    }

    #[test]
    fn k_controls_merging_hand_example() {
        // 3×1 pixels 0, 10, 200 (grey), no smoothing effect to speak of (sigma 0.01).
        let img = RgbImage::from_fn(3, 1, |x, _| {
            let v = [0u8, 10, 200][x as usize];
            Rgb([v, v, v])
        });
        let d1 = (3.0f32 * 100.0).sqrt(); // 17.32: first edge
        let d2 = (3.0f32 * 190.0 * 190.0).sqrt(); // 329.1
        let p = |k| SegmentationParams {
            sigma: 0.0,
            k,
            min_size: 0,
        };
        // k just above d1 merges the first pair only; k/2 + d1 must exceed d2 to merge all.
        assert_eq!(segment_image(&img, &p(d1 + 0.1)).unwrap().count, 2);
        assert_eq!(segment_image(&img, &p(d1 - 0.1)).unwrap().count, 3);
        assert_eq!(
            segment_image(&img, &p(2.0 * (d2 - d1) + 1.0))
                .unwrap()
                .count,
            1
        );
        assert_eq!(
            segment_image(&img, &p(2.0 * (d2 - d1) - 1.0))
                .unwrap()
                .count,
            2
        );
    }

    #[test]
    fn min_size_absorbs_small_segments() {
        let img = RgbImage::from_fn(10, 10, |x, y| {
            if x == 5 && y == 5 {
                Rgb([255, 0, 0])
            } else {
                Rgb([0, 0, 0])
            }
        });
        let small = SegmentationParams {
            sigma: 0.0,
            k: 1.0,
            min_size: 0,
        };
        assert_eq!(segment_image(&img, &small).unwrap().count, 2);
        let big = SegmentationParams {
            min_size: 2,
            ..small
        };
        assert_eq!(segment_image(&img, &big).unwrap().count, 1);
    }

    #[test]
    fn diagonal_only_segments_are_split() {
        // A checkerboard: each label's two pixels touch only diagonally.
        let s = split_four_connected(&[7, 1, 1, 7], 2, 2);
        assert_eq!(s.labels, vec![0, 1, 2, 3]);
        assert_eq!(s.count, 4);
        let s = split_four_connected(&[7, 7, 1, 7], 2, 2);
        assert_eq!(s.labels, vec![0, 0, 1, 0]);
    }

    #[test]
    fn errors() {
        assert!(segment_image(&RgbImage::new(0, 3), &SegmentationParams::default()).is_err());
        let p = SegmentationParams {
            sigma: f32::NAN,
            ..Default::default()
        };
        assert!(segment_image(&RgbImage::new(3, 3), &p).is_err());
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn labels_cover_and_are_4_connected(w in 1u32..20, h in 1u32..20, data in prop::collection::vec(any::<u8>(), 1200), k in 0f32..800.0, min in 0usize..30) {
            let img = RgbImage::from_fn(w, h, |x, y| {
                let i = ((y * w + x) * 3) as usize;
                image::Rgb([data[i % 1200], data[(i + 1) % 1200], data[(i + 2) % 1200]])
            });
            let s = segment_image(&img, &SegmentationParams { sigma: 0.5, k, min_size: min }).unwrap();
            prop_assert_eq!(s.labels.len(), (w * h) as usize);
            prop_assert!(s.labels.iter().all(|&l| (l as usize) < s.count));
            // Relabelling by 4-connected components must not change anything.
            let again = split_four_connected(&s.labels, w, h);
            prop_assert_eq!(again.count, s.count);
            // Every segment reaches min size unless the image is smaller.
            if (w * h) as usize >= min {
                prop_assert!(s.sizes().iter().all(|&n| n >= min.max(1)) || s.count == 1);
            }
            prop_assert!(s.sizes().iter().all(|&n| n > 0));
        }
    }
}
