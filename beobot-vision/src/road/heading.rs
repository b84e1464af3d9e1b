//! Road heading from the vanishing point and the histogram filter over recent headings
//! (dissertation 5.2.2.1), plus the lateral deviation of the road
//! bottom points.
//!
//! The filter keeps the last 100 absolute road headings in 72 bins of 5°. It outputs a new
//! estimate only when at least 75 % of the stored values fall in 3 adjacent bins (the mean of
//! those values), and it discards inputs more than 30° from the current estimate (our outlier rule).

use std::collections::VecDeque;

use crate::VisionError;

/// Pixel-to-angle and pixel-to-distance factors of the road outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RoadGeometryParams {
    /// Degrees of heading per pixel of VP offset. Default 0.16875 (the Beobot 2.0 camera: 27° per
    /// 160 px, the Beobot 60°-class lens at 320 px; see [`RoadGeometryParams::from_fov`]).
    pub deg_per_px: f32,
    /// Millimeters of lateral offset per pixel at the image bottom. Default 9.525.
    pub mm_per_px: f32,
}

impl Default for RoadGeometryParams {
    fn default() -> Self {
        Self {
            deg_per_px: 0.16875,
            mm_per_px: 9.525,
        }
    }
}

impl RoadGeometryParams {
    /// Linear heading factor from the horizontal field of view: `fov_deg / width_px`. The
    /// code's 0.16875°/px at 320 px corresponds to a 54° effective field.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] for a field of view outside (0, 180) or zero width.
    ///
    /// # Example
    /// ```
    /// use beobot_vision::road::heading::RoadGeometryParams;
    /// let g = RoadGeometryParams::from_fov(54.0, 320).unwrap();
    /// assert!((g.deg_per_px - 0.16875).abs() < 1e-7);
    /// ```
    pub fn from_fov(fov_deg: f32, width_px: u32) -> Result<Self, VisionError> {
        if !(fov_deg > 0.0 && fov_deg < 180.0) || width_px == 0 {
            return Err(VisionError::InvalidParameter {
                name: "fov_deg",
                reason: format!("need 0 < fov < 180 and width > 0, got {fov_deg}, {width_px}"),
            });
        }
        Ok(Self {
            deg_per_px: fov_deg / width_px as f32,
            ..Self::default()
        })
    }
}

/// Heading deviation of the road from the VP: `(W/2 − vp_x) · deg_per_px` (degrees,
/// counter-clockwise positive: positive when the VP, so the road, is to the left). A plain formula: a non-finite `vp_x` or factor gives a non-finite
/// result, so pass only VPs the estimators reported (always finite).
///
/// # Example
/// ```
/// use beobot_vision::road::heading::{vp_heading_deg, RoadGeometryParams};
/// assert!((vp_heading_deg(200.0, 320, &RoadGeometryParams::default()) + 6.75).abs() < 1e-5);
/// ```
#[must_use]
pub fn vp_heading_deg(vp_x: f32, width: u32, params: &RoadGeometryParams) -> f32 {
    (width as f32 / 2.0 - vp_x) * params.deg_per_px
}

/// Lateral deviation in millimeters of the road center from the image center at the bottom:
/// `(center_x − W/2) · mm_per_px`. A plain formula, like [`vp_heading_deg`]: non-finite in,
/// non-finite out.
///
/// # Example
/// ```
/// use beobot_vision::road::heading::{lateral_deviation_mm, RoadGeometryParams};
/// assert!((lateral_deviation_mm(170.0, 320, &RoadGeometryParams::default()) - 95.25).abs() < 1e-4);
/// ```
#[must_use]
pub fn lateral_deviation_mm(center_x: f32, width: u32, params: &RoadGeometryParams) -> f32 {
    (center_x - width as f32 / 2.0) * params.mm_per_px
}

/// Parameters of [`HeadingFilter`] (dissertation 5.2.2.1).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct HeadingFilterParams {
    /// Headings kept, `1..=100_000`. Default 100.
    pub capacity: usize,
    /// Histogram bins over 360°, `1..=3600`. Default 72 (5° each).
    pub bins: usize,
    /// Adjacent bins that must hold the mass, `1..=bins`. Default 3.
    pub window_bins: usize,
    /// Share of stored headings needed in the window, in `(0, 1]`. Default 0.75.
    pub min_fraction: f64,
    /// Inputs farther than this from the current estimate are discarded (degrees, > 0;
    /// infinity keeps every input). Default 30.
    pub reject_deg: f64,
}

impl Default for HeadingFilterParams {
    fn default() -> Self {
        Self {
            capacity: 100,
            bins: 72,
            window_bins: 3,
            min_fraction: 0.75,
            reject_deg: 30.0,
        }
    }
}

/// Signed difference a − b wrapped to [−180, 180).
fn wrap_diff(a: f64, b: f64) -> f64 {
    (a - b + 180.0).rem_euclid(360.0) - 180.0
}

/// Histogram filter over recent absolute road headings (degrees).
///
/// Frame size: it holds headings in degrees only, which do not depend on the frame size
/// (the pixel-to-degree factor is applied before, by [`vp_heading_deg`] with the caller's
/// [`RoadGeometryParams`]), so frames of any size may feed one filter.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingFilter {
    params: HeadingFilterParams,
    values: VecDeque<f64>,
    estimate: Option<f64>,
}

impl HeadingFilter {
    /// An empty filter.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] for a capacity or bin count outside its documented
    /// range, a window wider than the histogram, or a fraction outside (0, 1].
    pub fn new(params: HeadingFilterParams) -> Result<Self, VisionError> {
        if !(1..=100_000).contains(&params.capacity)
            || !(1..=3600).contains(&params.bins)
            || params.window_bins == 0
            || params.window_bins > params.bins
            || !(params.min_fraction > 0.0 && params.min_fraction <= 1.0)
            || params.reject_deg.is_nan()
            || params.reject_deg <= 0.0
        {
            return Err(VisionError::InvalidParameter {
                name: "params",
                reason: format!("invalid heading filter parameters {params:?}"),
            });
        }
        Ok(Self {
            params,
            values: VecDeque::with_capacity(params.capacity),
            estimate: None,
        })
    }

    /// The current estimate (degrees in [0, 360)), if any.
    #[must_use]
    pub fn estimate(&self) -> Option<f64> {
        self.estimate
    }

    /// Adds one heading (degrees, any range; NaN is ignored) and returns the estimate.
    ///
    /// # Example
    /// ```
    /// use beobot_vision::road::heading::{HeadingFilter, HeadingFilterParams};
    /// let mut f = HeadingFilter::new(HeadingFilterParams::default()).unwrap();
    /// for h in [10.0, 11.0, 12.0, 11.0] { f.update(h); }
    /// assert_eq!(f.estimate(), Some(11.0));
    /// assert_eq!(f.update(80.0), Some(11.0)); // 69° away: rejected
    /// ```
    pub fn update(&mut self, heading_deg: f64) -> Option<f64> {
        if !heading_deg.is_finite() {
            return self.estimate;
        }
        let h = heading_deg.rem_euclid(360.0);
        if let Some(e) = self.estimate
            && wrap_diff(h, e).abs() > self.params.reject_deg
        {
            return self.estimate;
        }
        if self.values.len() == self.params.capacity {
            self.values.pop_front();
        }
        self.values.push_back(h);
        let nb = self.params.bins;
        let bw = 360.0 / nb as f64;
        let mut hist = vec![0usize; nb];
        for &v in &self.values {
            hist[((v / bw) as usize).min(nb - 1)] += 1;
        }
        let wb = self.params.window_bins;
        let (mut best, mut best_start) = (0usize, 0usize);
        for s in 0..nb {
            let c: usize = (0..wb).map(|k| hist[(s + k) % nb]).sum();
            if c > best {
                best = c;
                best_start = s;
            }
        }
        if (best as f64) < self.params.min_fraction * self.values.len() as f64 {
            return self.estimate;
        }
        // Mean of the values in the window, unwrapped around the window's center.
        let center = (best_start as f64 + wb as f64 / 2.0) * bw;
        let (mut sum, mut n) = (0.0, 0usize);
        for &v in &self.values {
            let b = ((v / bw) as usize).min(nb - 1);
            if (b + nb - best_start) % nb < wb {
                sum += wrap_diff(v, center);
                n += 1;
            }
        }
        self.estimate = Some((center + sum / n as f64).rem_euclid(360.0));
        self.estimate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn needs_75_percent_in_three_bins() {
        let mut f = HeadingFilter::new(HeadingFilterParams::default()).unwrap();
        // Bins of 5°: 0 → bin 0, 7 → bin 1, 12 → bin 2, 100 → bin 20.
        assert_eq!(f.update(0.0), Some(0.0));
        assert_eq!(f.update(7.0), Some(3.5));
        // 20 (bin 4) is stored, but the best window (bins 0..2) holds 2 of 3 < 75 %: unchanged.
        assert_eq!(f.update(20.0), Some(3.5));
        // 12 (bin 2): bins 0..2 now hold 3 of 4 = 75 % → mean of 0, 7, 12.
        let e = f.update(12.0).unwrap();
        assert!((e - 19.0 / 3.0).abs() < 1e-9);
        // 40° from the estimate: rejected and not stored.
        assert_eq!(f.update(47.0), Some(e));
    }

    #[test]
    fn wraps_around_north() {
        let mut f = HeadingFilter::new(HeadingFilterParams::default()).unwrap();
        for h in [358.0, 359.0, 1.0, 2.0] {
            f.update(h);
        }
        let e = f.estimate().unwrap();
        assert!(wrap_diff(e, 0.0).abs() < 1e-9, "{e}");
    }

    #[test]
    fn bad_params() {
        let p = HeadingFilterParams {
            window_bins: 80,
            ..Default::default()
        };
        assert!(HeadingFilter::new(p).is_err());
    }

    #[test]
    fn eq_5_7_example_lateral_angle() {
        // Fig. 5.8: 22.8 px at 9.525 mm/px over 7.2 m → 1.73°.
        let d = 22.8 * RoadGeometryParams::default().mm_per_px / 1000.0;
        assert!(((d / 7.2f32).atan().to_degrees() - 1.73).abs() < 0.01);
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]
        #[test]
        fn output_within_30_of_some_input(hs in prop::collection::vec(-720f64..720.0, 1..150)) {
            let mut f = HeadingFilter::new(HeadingFilterParams::default()).unwrap();
            for (i, &h) in hs.iter().enumerate() {
                if let Some(e) = f.update(h) {
                    prop_assert!(hs[..=i].iter().any(|&g| wrap_diff(g, e).abs() <= 30.0));
                    prop_assert!((0.0..360.0).contains(&e));
                }
            }
        }
    }
}
