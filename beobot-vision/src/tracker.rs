//! Salient-region tracker of dissertation 3.2.1.1 (Siagian & Itti 2009): template matching with
//! squared error (OpenCV `TM_SQDIFF`) on the 7 conspicuity maps (40x30 for a 160x120 input),
//! one 7x7 template per map around the region's salient point, the 7 distance maps summed and
//! weighted by the distance to the previous position; the new position is the minimum.
//! Templates adapt by eq. 3.1, `T_t = 0.9 T_{t-1} + 0.1 N_{t-1}`, unless the new template
//! differs too much from the current one (a sign of failure); three such frames in a row and
//! the track is lost.
//!
//! Choices the dissertation leaves open: the distance weighting multiplies the summed
//! distance by `1 + (d / distance_scale_px)^2` (a small constant is added first so a perfect
//! match far away still loses to one nearby), and a change is "too drastic" when
//! `||N - T|| / ||T|| > max_relative_change`. Templates are sampled with clamp-to-edge, so
//! every map cell is a candidate and positions never leave the map.

use crate::VisionError;
use crate::pyramid::FloatImage;

/// Parameters of the tracker.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct TrackerParams {
    /// Template half-width, map pixels, at most 64. Default 3 (7x7, dissertation 3.2.1.1).
    pub template_half: u32,
    /// Candidates within this many map pixels of the previous position, at most 4096.
    /// Default 8.
    pub search_radius_px: u32,
    /// Distance scale of the temporal weighting, map pixels (finite, in `[1e-3, 1e6]`).
    /// Default 4.
    pub distance_scale_px: f32,
    /// Update rate of eq. 3.1 (in `[0, 1]`). Default 0.1.
    pub update_rate: f32,
    /// Relative template change above which the update is skipped (finite, ≥ 0).
    /// Default 0.5.
    pub max_relative_change: f32,
    /// Skipped updates in a row after which the track is lost. Default 3 (dissertation 3.2.1.1).
    pub max_skips: u32,
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self {
            template_half: 3,
            search_radius_px: 8,
            distance_scale_px: 4.0,
            update_rate: 0.1,
            max_relative_change: 0.5,
            max_skips: 3,
        }
    }
}

impl TrackerParams {
    /// Checks every field against the range its doc states.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), VisionError> {
        use crate::numeric::{count_in, in_range};
        count_in("template_half", self.template_half as usize, 0, 64)?;
        count_in("search_radius_px", self.search_radius_px as usize, 0, 4096)?;
        in_range("distance_scale_px", self.distance_scale_px, 1e-3, 1e6)?;
        in_range("update_rate", self.update_rate, 0.0, 1.0)?;
        in_range(
            "max_relative_change",
            self.max_relative_change,
            0.0,
            f32::MAX,
        )?;
        Ok(())
    }
}

/// What one tracking step concluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TrackStatus {
    /// Found; templates updated.
    Tracked,
    /// Found, but the template would change too much: kept the old one.
    Skipped,
    /// Too many skips in a row: the track is lost (and stays lost).
    Lost,
    /// The maps have another size than the previous frame's: the track restarted at its
    /// position rescaled to the new size, with templates cut from the new maps (the old ones
    /// describe another scale) and the skip count cleared.
    Reset,
}

/// One tracked region.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RegionTrack {
    /// Current position, map pixels.
    pub x: u32,
    /// Current position, map pixels.
    pub y: u32,
    /// One template per conspicuity map, row-major `(2h+1)^2`.
    pub templates: Vec<Vec<f32>>,
    /// Consecutive skipped updates.
    pub skips: u32,
    /// Whether the track is lost.
    pub lost: bool,
    /// (width, height) of the maps the templates were cut from.
    #[cfg_attr(feature = "serde", serde(default))]
    map_size: (u32, u32),
}

fn check_maps(maps: &[FloatImage]) -> Result<(u32, u32), VisionError> {
    let first = maps.first().ok_or(VisionError::InvalidParameter {
        name: "maps",
        reason: "need at least one conspicuity map".into(),
    })?;
    let dims = first.dimensions();
    if dims.0 == 0 || dims.1 == 0 {
        return Err(VisionError::EmptyImage {
            width: dims.0,
            height: dims.1,
        });
    }
    for m in maps {
        if m.dimensions() != dims {
            return Err(VisionError::SizeMismatch {
                expected: dims,
                actual: m.dimensions(),
            });
        }
        if m.as_raw().iter().any(|v| !v.is_finite()) {
            return Err(VisionError::NonFinite);
        }
    }
    Ok(dims)
}

fn template(m: &FloatImage, x: u32, y: u32, half: u32) -> Vec<f32> {
    let (w, h) = (i64::from(m.width()), i64::from(m.height()));
    let hh = i64::from(half);
    let mut t = Vec::with_capacity(((2 * half + 1) * (2 * half + 1)) as usize);
    for dy in -hh..=hh {
        let yy = (i64::from(y) + dy).clamp(0, h - 1);
        for dx in -hh..=hh {
            let xx = (i64::from(x) + dx).clamp(0, w - 1);
            t.push(m.as_raw()[(yy * w + xx) as usize]);
        }
    }
    t
}

impl RegionTrack {
    /// Starts a track at map cell `(x, y)` with templates cut from `maps` (the 7 conspicuity
    /// maps of the frame).
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] for no maps or parameters outside their documented
    /// ranges, [`VisionError::SizeMismatch`] for maps of different sizes or a position
    /// outside them, [`VisionError::EmptyImage`], [`VisionError::NonFinite`].
    ///
    /// # Example
    /// ```
    /// use beobot_vision::pyramid::FloatImage;
    /// use beobot_vision::tracker::{RegionTrack, TrackerParams, TrackStatus};
    /// let blob = |cx: i32| FloatImage::from_fn(40, 30, |x, y| {
    ///     let d = (x as i32 - cx).pow(2) + (y as i32 - 15).pow(2);
    ///     image::Luma([100.0 * (-(d as f32) / 8.0).exp()])
    /// });
    /// let p = TrackerParams::default();
    /// let mut t = RegionTrack::new(&[blob(20)], 20, 15, &p).unwrap();
    /// assert_eq!(t.update(&[blob(22)], &p).unwrap(), TrackStatus::Tracked);
    /// assert_eq!((t.x, t.y), (22, 15));
    /// ```
    pub fn new(
        maps: &[FloatImage],
        x: u32,
        y: u32,
        params: &TrackerParams,
    ) -> Result<Self, VisionError> {
        params.validate()?;
        let (w, h) = check_maps(maps)?;
        if x >= w || y >= h {
            return Err(VisionError::SizeMismatch {
                expected: (w, h),
                actual: (x, y),
            });
        }
        Ok(Self {
            x,
            y,
            templates: maps
                .iter()
                .map(|m| template(m, x, y, params.template_half))
                .collect(),
            skips: 0,
            lost: false,
            map_size: (w, h),
        })
    }

    /// Tracks into the next frame's maps.
    ///
    /// Maps of another size than the previous frame's restart the track
    /// ([`TrackStatus::Reset`]); a lost track stays lost.
    ///
    /// # Errors
    /// As [`RegionTrack::new`]; [`VisionError::SizeMismatch`] when the number of maps changed.
    pub fn update(
        &mut self,
        maps: &[FloatImage],
        params: &TrackerParams,
    ) -> Result<TrackStatus, VisionError> {
        params.validate()?;
        let (w, h) = check_maps(maps)?;
        if maps.len() != self.templates.len() {
            return Err(VisionError::SizeMismatch {
                expected: (u32::try_from(self.templates.len()).unwrap_or(u32::MAX), 1),
                actual: (u32::try_from(maps.len()).unwrap_or(u32::MAX), 1),
            });
        }
        if self.map_size == (0, 0) {
            // Unknown (a track saved before the size was recorded): this frame's size, with
            // no rescaling.
            self.map_size = (w, h);
        }
        let (px, py) = (self.x.min(w - 1), self.y.min(h - 1));
        if self.lost {
            (self.x, self.y) = (px, py);
            self.map_size = (w, h);
            return Ok(TrackStatus::Lost);
        }
        if self.map_size != (w, h) {
            // Pixel centers map onto pixel centers: x' = (x + 0.5) w' / w - 0.5.
            let rescale = |v: u32, old: u32, new: u32| {
                let old = f64::from(old.max(1));
                let r = ((f64::from(v) + 0.5) * f64::from(new) / old - 0.5).round();
                (r.max(0.0) as u32).min(new - 1)
            };
            let (ow, oh) = self.map_size;
            self.x = rescale(self.x, ow, w);
            self.y = rescale(self.y, oh, h);
            self.templates = maps
                .iter()
                .map(|m| template(m, self.x, self.y, params.template_half))
                .collect();
            self.skips = 0;
            self.map_size = (w, h);
            return Ok(TrackStatus::Reset);
        }
        let r = params.search_radius_px;
        let energy: f32 = self.templates.iter().flatten().map(|v| v * v).sum::<f32>();
        let eps = 1e-3 * (energy / self.templates.len().max(1) as f32) + 1e-9;
        let (mut best, mut bx, mut by) = (f32::INFINITY, px, py);
        for cy in py.saturating_sub(r)..=py.saturating_add(r).min(h - 1) {
            for cx in px.saturating_sub(r)..=px.saturating_add(r).min(w - 1) {
                let mut d = 0.0f32;
                for (m, t) in maps.iter().zip(&self.templates) {
                    let c = template(m, cx, cy, params.template_half);
                    d += c.iter().zip(t).map(|(a, b)| (a - b) * (a - b)).sum::<f32>();
                }
                let dx = cx as f32 - px as f32;
                let dy = cy as f32 - py as f32;
                let dist2 =
                    (dx * dx + dy * dy) / (params.distance_scale_px * params.distance_scale_px);
                let score = (d + eps) * (1.0 + dist2);
                if score < best {
                    best = score;
                    bx = cx;
                    by = cy;
                }
            }
        }
        self.x = bx;
        self.y = by;
        let fresh: Vec<Vec<f32>> = maps
            .iter()
            .map(|m| template(m, bx, by, params.template_half))
            .collect();
        let diff: f32 = fresh
            .iter()
            .flatten()
            .zip(self.templates.iter().flatten())
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        if diff.sqrt() > params.max_relative_change * energy.sqrt().max(1e-6) {
            self.skips += 1;
            if self.skips >= params.max_skips {
                self.lost = true;
                return Ok(TrackStatus::Lost);
            }
            return Ok(TrackStatus::Skipped);
        }
        self.skips = 0;
        let a = params.update_rate;
        for (t, n) in self.templates.iter_mut().zip(&fresh) {
            for (tv, nv) in t.iter_mut().zip(n) {
                *tv = (1.0 - a) * *tv + a * nv;
            }
        }
        Ok(TrackStatus::Tracked)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;

    fn blob(cx: f32, cy: f32, amp: f32) -> FloatImage {
        FloatImage::from_fn(40, 30, |x, y| {
            let d = (x as f32 - cx).powi(2) + (y as f32 - cy).powi(2);
            Luma([amp * (-d / 8.0).exp()])
        })
    }

    #[test]
    fn eq_3_1_update_hand_value() {
        // Template of a constant 10 map, next frame constant 12: relative change
        // 2 / 10 = 0.2 < 0.5 -> updated to 0.9 * 10 + 0.1 * 12 = 10.2.
        let p = TrackerParams::default();
        let mut t =
            RegionTrack::new(&[FloatImage::from_pixel(10, 10, Luma([10.0]))], 5, 5, &p).unwrap();
        assert_eq!(
            t.update(&[FloatImage::from_pixel(10, 10, Luma([12.0]))], &p)
                .unwrap(),
            TrackStatus::Tracked
        );
        assert!(t.templates[0].iter().all(|&v| (v - 10.2).abs() < 1e-5));
        assert_eq!((t.x, t.y), (5, 5)); // all equal: the distance weight keeps it in place
    }

    #[test]
    fn drastic_change_three_times_is_lost() {
        let p = TrackerParams::default();
        let mut t = RegionTrack::new(&[blob(20.0, 15.0, 100.0)], 20, 15, &p).unwrap();
        let gone = [FloatImage::new(40, 30)];
        assert_eq!(t.update(&gone, &p).unwrap(), TrackStatus::Skipped);
        assert_eq!(t.update(&gone, &p).unwrap(), TrackStatus::Skipped);
        assert_eq!(t.update(&gone, &p).unwrap(), TrackStatus::Lost);
        assert_eq!(
            t.update(&[blob(20.0, 15.0, 100.0)], &p).unwrap(),
            TrackStatus::Lost
        );
    }

    #[test]
    fn skip_counter_resets() {
        let p = TrackerParams::default();
        let mut t = RegionTrack::new(&[blob(20.0, 15.0, 100.0)], 20, 15, &p).unwrap();
        let gone = [FloatImage::new(40, 30)];
        assert_eq!(t.update(&gone, &p).unwrap(), TrackStatus::Skipped);
        assert_eq!(
            t.update(&[blob(21.0, 15.0, 100.0)], &p).unwrap(),
            TrackStatus::Tracked
        );
        assert_eq!(t.skips, 0);
        assert_eq!(t.x, 21);
    }

    #[test]
    fn errors() {
        let p = TrackerParams::default();
        assert!(RegionTrack::new(&[], 0, 0, &p).is_err());
        assert!(RegionTrack::new(&[FloatImage::new(4, 4)], 4, 0, &p).is_err());
        let mut t = RegionTrack::new(&[FloatImage::new(4, 4)], 1, 1, &p).unwrap();
        assert!(
            t.update(&[FloatImage::new(4, 4), FloatImage::new(4, 4)], &p)
                .is_err()
        );
        assert!(t.update(&[FloatImage::new(5, 4)], &p).is_ok());
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use image::Luma;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn position_stays_inside(w in 1u32..30, h in 1u32..30, x in 0u32..30, y in 0u32..30, seed in any::<u32>(), steps in 1usize..5) {
            let p = TrackerParams::default();
            let mk = |s: u32, w: u32, h: u32| FloatImage::from_fn(w, h, |a, b| Luma([((a * 31 + b * 17 + s) % 97) as f32]));
            let (x, y) = (x % w, y % h);
            let mut t = RegionTrack::new(&[mk(seed, w, h), mk(seed ^ 5, w, h)], x, y, &p).unwrap();
            for k in 0..steps {
                // Maps may even change size between frames.
                let (w2, h2) = (1 + (w + k as u32 * 3) % 30, 1 + (h + k as u32 * 7) % 30);
                let st = t.update(&[mk(seed + k as u32, w2, h2), mk(seed ^ 9, w2, h2)], &p).unwrap();
                let _ = st;
                prop_assert!(t.x < w2 && t.y < h2);
            }
        }
    }
}
