//! Road-region estimation (dissertation 4.2.1; Felzenszwalb & Huttenlocher 2004 segmentation).
//!
//! The frame is reduced to 80×60 and its bottom rows are segmented (Felzenszwalb–Huttenlocher,
//! k 400, sigma 0.5, min size 100). The segments hitting a 21×5 search window at the bottom center are the
//! candidates; the one closest in mean color to the current road color is the road. The
//! window is W_fixed (bottom center) normally and W_float (same size, at the previous road
//! center) after the region changed too much in pixel count, position or color; it returns
//! to W_fixed when the two windows overlap by at least 60 %. The road center is read off a
//! least-squares line through the row-wise road midpoints of the bottom rows, each halfway
//! between the row's outermost road pixels: the line that bisects the region.

use image::RgbImage;

use crate::VisionError;
#[doc(hidden)]
pub use crate::imageops::downsample_rgb;
use crate::segmentation::{Segmentation, SegmentationParams, segment_image};

/// Parameters of the road-region estimator (dissertation 4.2.1; sizes in work-image pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RoadRegionParams {
    /// Work-image width (pixels, `1..=1024`). Default 80.
    pub work_width: u32,
    /// Work-image height (pixels, `1..=1024`). Default 60.
    pub work_height: u32,
    /// Graph segmentation (default sigma 0.5, k 400, min size 100).
    pub segmentation: SegmentationParams,
    /// Half width of the search window (pixels). Default 10 (21 columns).
    pub window_half_width: u32,
    /// Lowest window row, counted up from the bottom row (0 = bottom). Default 1.
    pub window_row_low: u32,
    /// Highest window row, counted up from the bottom row. Default 5.
    pub window_row_high: u32,
    /// Candidates smaller than this are ignored when a road color is known (pixels).
    /// Default 100.
    pub min_region_px: usize,
    /// Accept a candidate whose mean color is within this RGB distance (finite, ≥ 0).
    /// Default 50.
    pub color_accept: f32,
    /// Weight of the old road color when blending towards a rejected candidate (in
    /// `[0, 1]`). Default 0.8.
    pub blend: f32,
    /// Single-candidate case: minimum green channel to accept (outdoor concrete; finite).
    /// Default 150.
    pub single_min_green: f32,
    /// Switch to W_float when the pixel count changes by more than this fraction (finite,
    /// ≥ 0). Default 0.5.
    pub change_pixels: f32,
    /// Switch to W_float when the road center moves more than this (pixels, finite, ≥ 0).
    /// Default 10.
    pub change_center: f32,
    /// Return to W_fixed at this window overlap (finite). Default 0.6.
    pub overlap_back: f32,
    /// Center fit uses rows bottom−`fit_rows_top` ..= bottom−`fit_rows_bottom`. Default 21.
    pub fit_rows_top: u32,
    /// See `fit_rows_top`. Default 5.
    pub fit_rows_bottom: u32,
    /// Stretch each color channel of the work image to 0..255 (from its 1st to 99th
    /// percentile) before segmenting, so that k acts on the same contrast in dull and
    /// bright frames. Default true.
    pub stretch_contrast: bool,
    /// Neighboring segments whose mean color is within this RGB distance of the chosen
    /// segment's join the road region (finite, ≥ 0; 0 = the chosen segment alone): lane
    /// markings and shadows split the road into several segments. Default 0.
    pub merge_color: f32,
    /// The center is read off the fitted line this many rows above the bottom. Default 4:
    /// the middle of the bottom 15 % of the image, where the road center is scored (the code
    /// reads 8 rows up, which on roads with a car ahead lands on the car).
    pub center_row: u32,
    /// How a row's road middle is taken for the center fit. Default [`RowMiddle::Extent`].
    pub row_middle: RowMiddle,
    /// Share of the work image's rows, counted from the bottom, that is segmented (in
    /// `(0, 1]`; 1 = the whole frame, as the dissertation does). Default 0.3 (the bottom
    /// 18 of 60 rows): far up the road, road and sidewalk blur into one color at the work
    /// size and the graph segmentation joins them through that weakest link, so the road
    /// region took in the sidewalk behind a thin curb; the center is measured on the
    /// bottom rows only. Camera dependent: the rows that show the ground near the robot.
    pub segment_share: f32,
}

/// A row's road middle in the center fit of [`road_center`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum RowMiddle {
    /// The mean x of the row's road pixels (holes such as a car or lane marking pull it).
    MeanX,
    /// Halfway between the row's leftmost and rightmost road pixel: the line bisecting the
    /// region (dissertation 4.2.1), which holes inside the road do not move.
    #[default]
    Extent,
}

impl Default for RoadRegionParams {
    fn default() -> Self {
        Self {
            work_width: 80,
            work_height: 60,
            segmentation: SegmentationParams::default(),
            window_half_width: 10,
            window_row_low: 1,
            window_row_high: 5,
            min_region_px: 100,
            color_accept: 50.0,
            blend: 0.8,
            single_min_green: 150.0,
            change_pixels: 0.5,
            change_center: 10.0,
            overlap_back: 0.6,
            fit_rows_top: 21,
            fit_rows_bottom: 5,
            center_row: 4,
            stretch_contrast: true,
            merge_color: 0.0,
            row_middle: RowMiddle::Extent,
            segment_share: 0.3,
        }
    }
}

impl RoadRegionParams {
    /// Checks every field against the range its doc states, and that the window rows are
    /// not empty (`window_row_low ≤ window_row_high`; rows beyond the work image are allowed:
    /// they are skipped).
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), VisionError> {
        use crate::numeric::{count_in, in_range};
        count_in("work_width", self.work_width as usize, 1, 1024)?;
        count_in("work_height", self.work_height as usize, 1, 1024)?;
        if self.window_row_low > self.window_row_high {
            return Err(VisionError::InvalidParameter {
                name: "window_row_low",
                reason: format!(
                    "window rows {}..={} are empty",
                    self.window_row_low, self.window_row_high
                ),
            });
        }
        in_range("color_accept", self.color_accept, 0.0, f32::MAX)?;
        in_range("blend", self.blend, 0.0, 1.0)?;
        in_range(
            "single_min_green",
            self.single_min_green,
            f32::MIN,
            f32::MAX,
        )?;
        in_range("change_pixels", self.change_pixels, 0.0, f32::MAX)?;
        in_range("change_center", self.change_center, 0.0, f32::MAX)?;
        in_range("overlap_back", self.overlap_back, f32::MIN, f32::MAX)?;
        in_range("merge_color", self.merge_color, 0.0, f32::MAX)?;
        if !(self.segment_share > 0.0 && self.segment_share <= 1.0) {
            return Err(VisionError::InvalidParameter {
                name: "segment_share",
                reason: format!("must be in (0, 1], got {}", self.segment_share),
            });
        }
        let s = &self.segmentation;
        in_range(
            "segmentation.sigma",
            s.sigma,
            0.0,
            crate::segmentation::MAX_SIGMA,
        )?;
        in_range("segmentation.k", s.k, 0.0, f32::MAX)?;
        Ok(())
    }
}

/// Which search window found the road.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum WindowMode {
    /// W_fixed at the bottom center.
    Fixed,
    /// W_float at the previous road center.
    Floating,
}

/// One frame's road region.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RoadRegion {
    /// Work-image width.
    pub work_width: u32,
    /// Work-image height.
    pub work_height: u32,
    /// Road mask on the work image, row-major (true = road).
    pub mask: Vec<bool>,
    /// Road pixel count (work pixels).
    pub pixels: usize,
    /// Road center x in input-image pixels, if the bottom rows hold road and the fitted
    /// line's center falls inside the image (`0 ..= width − 1`).
    pub center_x: Option<f32>,
    /// Mean RGB color of the road region.
    pub region_color: [f32; 3],
    /// The estimator's road color after this frame (the color prior).
    pub road_color: [f32; 3],
    /// Window used this frame.
    pub window: WindowMode,
}

fn color_dist(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Segments hitting the search window centerd at column `center_x` (work pixels), with their
/// hit counts, most hits first (ties: lower label first).
#[must_use]
pub fn window_candidates(
    seg: &Segmentation,
    center_x: f32,
    params: &RoadRegionParams,
) -> Vec<(u32, usize)> {
    let (w, h) = (seg.width as i64, seg.height as i64);
    let c = center_x.round() as i64;
    let hw = i64::from(params.window_half_width);
    let mut hits: Vec<(u32, usize)> = Vec::new();
    if seg.labels.len() != seg.width as usize * seg.height as usize || seg.labels.is_empty() {
        return hits;
    }
    // Rows above the image are skipped, so the loop never runs past the image height.
    let high = params.window_row_high.min(seg.height);
    for r in params.window_row_low..=high {
        let y = h - 1 - i64::from(r);
        if y < 0 {
            continue;
        }
        for x in (c - hw).max(0)..=(c + hw).min(w - 1) {
            let l = seg.label(x as u32, y as u32);
            match hits.iter_mut().find(|(k, _)| *k == l) {
                Some(e) => e.1 += 1,
                None => hits.push((l, 1)),
            }
        }
    }
    hits.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    hits
}

/// The road-color decision of dissertation 4.2.1: returns the chosen label, the new
/// road color and whether the choice was a rejection (which sends the estimator to W_float).
/// `None` without candidates, or when a candidate label has no entry in `means` or `sizes`.
#[must_use]
pub fn select_road_segment(
    candidates: &[(u32, usize)],
    means: &[[f32; 3]],
    sizes: &[usize],
    road_color: Option<[f32; 3]>,
    params: &RoadRegionParams,
) -> Option<(u32, [f32; 3], bool)> {
    let &(first, _) = candidates.first()?;
    if candidates
        .iter()
        .any(|&(l, _)| l as usize >= means.len() || l as usize >= sizes.len())
    {
        return None;
    }
    let Some(road) = road_color else {
        return Some((first, means[first as usize], false));
    };
    let blend = |c: [f32; 3]| {
        let b = params.blend;
        [
            b * road[0] + (1.0 - b) * c[0],
            b * road[1] + (1.0 - b) * c[1],
            b * road[2] + (1.0 - b) * c[2],
        ]
    };
    if candidates.len() == 1 {
        let c = means[first as usize];
        let d = color_dist(c, road);
        return Some(
            if d < params.color_accept && c[1] > params.single_min_green {
                (first, c, false)
            } else {
                (first, blend(c), true)
            },
        );
    }
    let best = candidates
        .iter()
        .filter(|(l, _)| sizes[*l as usize] >= params.min_region_px)
        .map(|&(l, _)| (l, color_dist(means[l as usize], road)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match best {
        Some((l, d)) if d < params.color_accept => Some((l, means[l as usize], false)),
        _ => Some((first, blend(means[first as usize]), true)),
    }
}

/// Stretches each channel linearly so its 1st and 99th percentiles become 0 and 255 (a
/// channel spanning fewer than 16 levels is left alone: stretching it amplifies noise).
pub fn stretch_contrast(img: &mut RgbImage) {
    let n = img.as_raw().len() / 3;
    if n == 0 {
        return;
    }
    for c in 0..3 {
        let mut hist = [0usize; 256];
        for p in img.pixels() {
            hist[p[c] as usize] += 1;
        }
        let pick = |q: usize| {
            let mut acc = 0;
            for (v, &h) in hist.iter().enumerate() {
                acc += h;
                if acc > q {
                    return v as f32;
                }
            }
            255.0
        };
        let (lo, hi) = (pick(n / 100), pick(n - 1 - n / 100));
        if hi - lo < 16.0 {
            continue;
        }
        for p in img.pixels_mut() {
            p[c] = ((f32::from(p[c]) - lo) * 255.0 / (hi - lo))
                .round()
                .clamp(0.0, 255.0) as u8;
        }
    }
}

/// The chosen segment plus every segment connected to it through neighbors whose mean
/// color is within `merge_color` of the chosen one's; a flag per label.
#[must_use]
pub fn grow_region(
    seg: &Segmentation,
    means: &[[f32; 3]],
    seed: u32,
    merge_color: f32,
) -> Vec<bool> {
    let mut member = vec![false; seg.count.max(means.len())];
    if (seed as usize) >= member.len() {
        return member;
    }
    member[seed as usize] = true;
    if merge_color <= 0.0 || seg.labels.len() != seg.width as usize * seg.height as usize {
        return member;
    }
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); member.len()];
    let (w, h) = (seg.width as usize, seg.height as usize);
    for y in 0..h {
        for x in 0..w {
            let l = seg.labels[y * w + x];
            for (nx, ny) in [(x + 1, y), (x, y + 1)] {
                if nx < w && ny < h {
                    let m = seg.labels[ny * w + nx];
                    if m != l && !adj[l as usize].contains(&m) {
                        adj[l as usize].push(m);
                        adj[m as usize].push(l);
                    }
                }
            }
        }
    }
    let base = means[seed as usize];
    let mut stack = vec![seed];
    while let Some(l) = stack.pop() {
        for &m in &adj[l as usize] {
            let mi = m as usize;
            if !member[mi] && mi < means.len() && color_dist(means[mi], base) < merge_color {
                member[mi] = true;
                stack.push(m);
            }
        }
    }
    member
}

/// Road center x on the work image: least-squares line x = a·y + b through the mean x of road
/// pixels of rows bottom−`fit_rows_top` ..= bottom−`fit_rows_bottom`, read at bottom−
/// `center_row`. `None` with fewer than two rows holding road, when the read-out falls
/// outside the mask's columns (`0 ..= w − 1`), or for a mask that is not `w × h`.
#[must_use]
pub fn road_center(mask: &[bool], w: u32, h: u32, params: &RoadRegionParams) -> Option<f32> {
    if mask.len() != w as usize * h as usize || mask.is_empty() {
        return None;
    }
    let bottom = i64::from(h) - 1;
    let (mut n, mut sy, mut sx, mut syy, mut sxy) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
    // Rows above the image are skipped, so the loop never runs past the image height.
    for r in params.fit_rows_bottom..=params.fit_rows_top.min(h) {
        let y = bottom - i64::from(r);
        if y < 0 {
            continue;
        }
        let row = &mask[(y as usize) * w as usize..(y as usize + 1) * w as usize];
        let (mut c, mut s) = (0usize, 0usize);
        let (mut lo, mut hi) = (usize::MAX, 0usize);
        for (x, &m) in row.iter().enumerate() {
            if m {
                c += 1;
                s += x;
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        if c > 0 {
            let xf = match params.row_middle {
                RowMiddle::MeanX => s as f64 / c as f64,
                RowMiddle::Extent => 0.5 * (lo + hi) as f64,
            };
            let yf = y as f64;
            n += 1.0;
            sy += yf;
            sx += xf;
            syy += yf * yf;
            sxy += yf * xf;
        }
    }
    if n < 2.0 {
        return None;
    }
    let den = n * syy - sy * sy;
    let a = if den.abs() < 1e-12 {
        0.0
    } else {
        (n * sxy - sy * sx) / den
    };
    let b = (sx - a * sy) / n;
    let c = (a * (bottom - i64::from(params.center_row)) as f64 + b) as f32;
    // An extrapolated line (center row far outside the fitted rows) can leave the image.
    (0.0..=(w - 1) as f32).contains(&c).then_some(c)
}

/// Stateful road-region estimator (dissertation 4.2.1).
#[derive(Debug, Clone)]
pub struct RoadRegionEstimator {
    params: RoadRegionParams,
    road_color: Option<[f32; 3]>,
    mode: WindowMode,
    last_center: Option<f32>,
    last_pixels: Option<usize>,
}

impl RoadRegionEstimator {
    /// An estimator with no road color yet.
    #[must_use]
    pub fn new(params: RoadRegionParams) -> Self {
        Self {
            params,
            road_color: None,
            mode: WindowMode::Fixed,
            last_center: None,
            last_pixels: None,
        }
    }

    /// The current road color, if any.
    #[must_use]
    pub fn road_color(&self) -> Option<[f32; 3]> {
        self.road_color
    }

    /// Feedback from the Kalman fusion (dissertation 4.2.3): replaces the road color prior.
    pub fn set_road_color(&mut self, color: [f32; 3]) {
        if color.iter().all(|c| c.is_finite()) {
            self.road_color = Some(color);
        }
    }

    /// Processes one frame.
    ///
    /// # Errors
    /// [`VisionError::EmptyImage`] for an empty frame;
    /// [`VisionError::InvalidParameter`] for parameters outside their documented ranges
    /// ([`RoadRegionParams::validate`]).
    ///
    /// Frame size: the state (window mode, last center and pixel count) is in work-image
    /// pixels, whose size is fixed by the parameters, so frames of any size may follow each
    /// other.
    pub fn update(&mut self, frame: &RgbImage) -> Result<RoadRegion, VisionError> {
        let p = self.params;
        if frame.width() == 0 || frame.height() == 0 {
            return Err(VisionError::EmptyImage {
                width: frame.width(),
                height: frame.height(),
            });
        }
        p.validate()?;
        let small = downsample_rgb(frame, p.work_width, p.work_height)?;
        // The segmented rows always hold the search window.
        let rows = ((p.work_height as f32 * p.segment_share).round() as u32)
            .max(p.window_row_high.saturating_add(1))
            .clamp(1, p.work_height);
        let top = p.work_height - rows;
        let small = if top > 0 {
            image::imageops::crop_imm(&small, 0, top, p.work_width, rows).to_image()
        } else {
            small
        };
        let seg = if p.stretch_contrast {
            let mut s = small.clone();
            stretch_contrast(&mut s);
            segment_image(&s, &p.segmentation)?
        } else {
            segment_image(&small, &p.segmentation)?
        };
        // Colors (the road-color prior, the fusion's measurement) stay in input units.
        let means = seg.mean_colors(&small);
        let sizes = seg.sizes();
        let fixed_c = (p.work_width as f32 - 1.0) / 2.0;
        let center = match (self.mode, self.last_center) {
            (WindowMode::Floating, Some(c)) => c,
            _ => fixed_c,
        };
        let cands = window_candidates(&seg, center, &p);
        let Some((label, color, rejected)) =
            select_road_segment(&cands, &means, &sizes, self.road_color, &p)
        else {
            // Only when the work image is shorter than the window's lowest row.
            return Err(VisionError::TooSmall {
                width: p.work_width,
                height: p.work_height,
                min_width: 1,
                min_height: p.window_row_low.saturating_add(1),
            });
        };
        let members = grow_region(&seg, &means, label, p.merge_color);
        let mut mask = vec![false; (top * p.work_width) as usize];
        mask.extend(seg.labels.iter().map(|&l| members[l as usize]));
        let pixels = mask.iter().filter(|&&m| m).count();
        let c_work = road_center(&mask, p.work_width, p.work_height, &p);
        let changed = match (self.last_pixels, self.last_center, c_work) {
            (Some(n0), Some(c0), Some(c1)) => {
                (pixels as f32 - n0 as f32).abs() > p.change_pixels * n0.max(1) as f32
                    || (c1 - c0).abs() > p.change_center
            }
            _ => false,
        };
        let window = self.mode;
        if rejected || changed {
            self.mode = WindowMode::Floating;
        } else if self.mode == WindowMode::Floating {
            let c = c_work.unwrap_or(fixed_c);
            let width = 2.0 * p.window_half_width as f32 + 1.0;
            let overlap = 1.0 - (c - fixed_c).abs() / width;
            if overlap >= p.overlap_back {
                self.mode = WindowMode::Fixed;
            }
        }
        self.road_color = Some(color);
        if c_work.is_some() {
            self.last_center = c_work;
        }
        self.last_pixels = Some(pixels);
        let sx = frame.width() as f32 / p.work_width as f32;
        Ok(RoadRegion {
            work_width: p.work_width,
            work_height: p.work_height,
            mask,
            pixels,
            // Clamped: for inputs narrower than the work image the work column's center can
            // map up to half an input pixel outside the outermost input pixel center.
            center_x: c_work.map(|c| ((c + 0.5) * sx - 0.5).clamp(0.0, (frame.width() - 1) as f32)),
            region_color: means[label as usize],
            road_color: color,
            window,
        })
    }
}

#[cfg(test)]
mod tests;
