//! Kalman fusion of the road-region and road-boundary estimators (dissertation 4.2.3, eq. 4.6).
//!
//! State X_k = [R_r, R_g, R_b, x_k]: the road color (RGB) and the horizontal road-middle
//! position (pixels). The prediction model is zero acceleration (constant state, F = I) with
//! process noise; each estimator's output is a measurement of (part of) the state with its own
//! noise. The covariance is diagonal-measurement, so each component is updated as an exact
//! scalar Kalman step in turn. The fused color and center are fed back to both estimators
//! (the color prior of the region estimator and R_road of the boundary color difference).

use nalgebra::{Matrix4, Vector4};

use crate::VisionError;
use crate::road::gabor_boundary::{BoundaryParams, GaborRoad, GaborRoadTracker};
use crate::road::gabor_vp::GaborVpParams;
use crate::road::region::{RoadRegion, RoadRegionEstimator, RoadRegionParams};

/// Noise parameters of [`RoadFusion`] (standard deviations) and its validation gate. The
/// region's observation values are the Beobot 2.0 toolkit's (10 px position, 25 per color
/// channel, dissertation 4.2.1); the boundary's position noise is measured (see
/// `boundary_x_sd`). Every standard deviation must be finite and in `(0, 1e6]` (squared, it
/// stays far from overflow in the covariance).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RoadFusionParams {
    /// Process noise per frame, color channels. Default 5.
    pub process_color_sd: f64,
    /// Process noise per frame, road middle (pixels). Default 5.
    pub process_x_sd: f64,
    /// Region estimator: color observation noise. Default 25.
    pub region_color_sd: f64,
    /// Region estimator: road-middle observation noise (pixels). Default 10.
    pub region_x_sd: f64,
    /// Boundary estimator: color observation noise. Default 25.
    pub boundary_color_sd: f64,
    /// Boundary estimator: road-middle observation noise (pixels). Default 20, twice the
    /// region's: on the CamVid tuning frames of `testdata/road` the Gabor boundaries' middle
    /// misses by about three times the region's (they land on a sidewalk's outer edge or
    /// leave the image at the sides); the Beobot toolkit's 5 px let it outvote the region.
    pub boundary_x_sd: f64,
    /// Validation gate on the road middle: a measurement whose innovation exceeds this many
    /// standard deviations of the innovation (sqrt(P + R)) is not fused, so one estimator's
    /// gross miss (a boundary on the sidewalk's outer edge) does not drag the estimate off
    /// the road. 0 = no gate. Default 2 (about 95 % of a Gaussian innovation passes).
    pub gate_sd: f64,
}

impl Default for RoadFusionParams {
    fn default() -> Self {
        Self {
            process_color_sd: 5.0,
            process_x_sd: 5.0,
            region_color_sd: 25.0,
            region_x_sd: 10.0,
            boundary_color_sd: 25.0,
            boundary_x_sd: 20.0,
            gate_sd: 2.0,
        }
    }
}

/// One estimator's measurement: the road middle (pixels) and optionally the road color.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RoadMeasurement {
    /// Road middle x (pixels).
    pub center_x: f32,
    /// Road color (RGB 0..255), when the estimator reports one.
    pub color: Option<[f32; 3]>,
}

/// The fused estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FusedRoad {
    /// Road color (RGB).
    pub color: [f32; 3],
    /// Road middle x (pixels).
    pub center_x: f32,
    /// Standard deviation of the road middle (pixels).
    pub center_sd: f32,
}

/// The 4-state Kalman filter of eq. 4.6.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadFusion {
    params: RoadFusionParams,
    state: Vector4<f64>,
    cov: Matrix4<f64>,
    initialized: [bool; 4],
}

impl RoadFusion {
    /// A filter with no estimate yet; the first measurement of each component initializes it.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] when a standard deviation is not finite and in
    /// `(0, 1e6]`.
    pub fn new(params: RoadFusionParams) -> Result<Self, VisionError> {
        for v in [
            params.process_color_sd,
            params.process_x_sd,
            params.region_color_sd,
            params.region_x_sd,
            params.boundary_color_sd,
            params.boundary_x_sd,
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1e6) {
                return Err(VisionError::InvalidParameter {
                    name: "sd",
                    reason: format!("standard deviations must be in (0, 1e6], got {v}"),
                });
            }
        }
        if !(params.gate_sd.is_finite() && params.gate_sd >= 0.0) {
            return Err(VisionError::InvalidParameter {
                name: "gate_sd",
                reason: format!("must be finite and >= 0, got {}", params.gate_sd),
            });
        }
        Ok(Self {
            params,
            state: Vector4::zeros(),
            cov: Matrix4::zeros(),
            initialized: [false; 4],
        })
    }

    /// Prediction with the zero-acceleration model: the state stays, covariance grows by Q.
    pub fn predict(&mut self) {
        let qc = self.params.process_color_sd.powi(2);
        let qx = self.params.process_x_sd.powi(2);
        for (i, q) in [qc, qc, qc, qx].into_iter().enumerate() {
            if self.initialized[i] {
                self.cov[(i, i)] += q;
            }
        }
    }

    fn update_component(&mut self, i: usize, z: f64, sd: f64) {
        self.update_gated(i, z, sd, 0.0);
    }

    /// Scalar update of component `i`; with `gate > 0` a measurement more than `gate`
    /// innovation standard deviations from the estimate is dropped (returns false).
    fn update_gated(&mut self, i: usize, z: f64, sd: f64, gate: f64) -> bool {
        if !z.is_finite() {
            return false;
        }
        let r = sd * sd;
        if !self.initialized[i] {
            self.state[i] = z;
            self.cov[(i, i)] = r;
            self.initialized[i] = true;
            return true;
        }
        // Scalar update with H = e_i: K = P e_i / (P_ii + r).
        let s = self.cov[(i, i)] + r;
        if gate > 0.0 && (z - self.state[i]).abs() > gate * s.sqrt() {
            return false;
        }
        let k: Vector4<f64> = self.cov.column(i) / s;
        let innov = z - self.state[i];
        self.state += k * innov;
        let row = self.cov.row(i).into_owned();
        self.cov -= k * row;
        true
    }

    /// Folds in one estimator's measurement; its color only when its road middle passed
    /// the gate (a measurement of the wrong region has the wrong color too).
    fn measure(&mut self, m: &RoadMeasurement, color_sd: f64, x_sd: f64) {
        if !self.update_gated(3, f64::from(m.center_x), x_sd, self.params.gate_sd) {
            return;
        }
        if let Some(c) = m.color {
            for (i, &v) in c.iter().enumerate() {
                self.update_component(i, f64::from(v), color_sd);
            }
        }
    }

    /// One frame: predict, then fold in whichever measurements are present.
    ///
    /// # Example
    /// ```
    /// use beobot_vision::road::fusion::{RoadFusion, RoadFusionParams, RoadMeasurement};
    /// let mut f = RoadFusion::new(RoadFusionParams::default()).unwrap();
    /// let region = RoadMeasurement { center_x: 150.0, color: Some([100.0, 100.0, 100.0]) };
    /// let boundary = RoadMeasurement { center_x: 160.0, color: None };
    /// let out = f.update(Some(&region), Some(&boundary)).unwrap();
    /// // First frame: inverse-variance mix of 150 (sd 10) and 160 (sd 20) = 152.
    /// assert!((out.center_x - 152.0).abs() < 1e-4);
    /// ```
    pub fn update(
        &mut self,
        region: Option<&RoadMeasurement>,
        boundary: Option<&RoadMeasurement>,
    ) -> Option<FusedRoad> {
        self.predict();
        let p = self.params;
        if let Some(m) = region {
            self.measure(m, p.region_color_sd, p.region_x_sd);
        }
        if let Some(m) = boundary {
            self.measure(m, p.boundary_color_sd, p.boundary_x_sd);
        }
        self.estimate()
    }

    /// The current estimate, once the road middle has been measured.
    #[must_use]
    pub fn estimate(&self) -> Option<FusedRoad> {
        if !self.initialized[3] {
            return None;
        }
        let c = |i: usize| {
            if self.initialized[i] {
                self.state[i] as f32
            } else {
                f32::NAN
            }
        };
        Some(FusedRoad {
            color: [c(0), c(1), c(2)],
            center_x: self.state[3] as f32,
            center_sd: self.cov[(3, 3)].sqrt() as f32,
        })
    }

    /// The fused road color, if measured (feedback for both estimators).
    #[must_use]
    pub fn color(&self) -> Option<[f32; 3]> {
        self.initialized[..3].iter().all(|&b| b).then(|| {
            [
                self.state[0] as f32,
                self.state[1] as f32,
                self.state[2] as f32,
            ]
        })
    }
}

/// One frame of [`FusedRoadEstimator`].
#[derive(Debug, Clone, PartialEq)]
pub struct FusedFrame {
    /// The road-region estimator's output.
    pub region: RoadRegion,
    /// The Gabor boundary estimator's output.
    pub boundary: GaborRoad,
    /// Row (input pixels) at which both centers are measured and fused.
    pub center_row: f32,
    /// The fused estimate.
    pub fused: Option<FusedRoad>,
}

/// The complete chapter-4 system: road region (4.2.1) and Gabor road boundary (4.2.2) fused by
/// the Kalman filter (4.2.3), whose color is fed back to both estimators.
///
/// Frame size: the fused road middle is in input pixels of one frame size. A frame of another
/// size than the previous one starts a new sequence: both estimators and the Kalman filter
/// are reset first. Measurements outside the image (`0 ..= width − 1`) are not fused, so the
/// fused center always lies inside the image.
#[derive(Debug, Clone)]
pub struct FusedRoadEstimator {
    region: RoadRegionEstimator,
    region_params: RoadRegionParams,
    boundary: GaborRoadTracker,
    fusion: RoadFusion,
    frame_size: Option<(u32, u32)>,
}

impl FusedRoadEstimator {
    /// A fresh system.
    ///
    /// # Errors
    /// As [`RoadFusion::new`]; [`VisionError::InvalidParameter`] for region, VP or boundary
    /// parameters outside their documented ranges.
    pub fn new(
        region: RoadRegionParams,
        vp: GaborVpParams,
        boundary: BoundaryParams,
        fusion: RoadFusionParams,
    ) -> Result<Self, VisionError> {
        region.validate()?;
        vp.validate()?;
        boundary.validate()?;
        Ok(Self {
            region: RoadRegionEstimator::new(region),
            region_params: region,
            boundary: GaborRoadTracker::new(vp, boundary),
            fusion: RoadFusion::new(fusion)?,
            frame_size: None,
        })
    }

    /// Forgets everything learnt from earlier frames (as a frame of a new size does).
    pub fn reset(&mut self) {
        self.region = RoadRegionEstimator::new(self.region_params);
        self.boundary.reset();
        self.fusion = RoadFusion {
            state: Vector4::zeros(),
            cov: Matrix4::zeros(),
            initialized: [false; 4],
            ..self.fusion.clone()
        };
        self.frame_size = None;
    }

    /// All defaults.
    ///
    /// # Errors
    /// Never with the defaults; kept for symmetry with [`FusedRoadEstimator::new`].
    pub fn with_defaults() -> Result<Self, VisionError> {
        Self::new(
            RoadRegionParams::default(),
            GaborVpParams::default(),
            BoundaryParams::default(),
            RoadFusionParams::default(),
        )
    }

    /// One frame: both estimators, the Kalman update, and the color feedback.
    ///
    /// # Errors
    /// As [`RoadRegionEstimator::update`] and [`GaborRoadTracker::update`].
    pub fn update(&mut self, frame: &image::RgbImage) -> Result<FusedFrame, VisionError> {
        let size = frame.dimensions();
        if self.frame_size.is_some_and(|s| s != size) {
            self.reset();
        }
        self.frame_size = Some(size);
        let region = self.region.update(frame)?;
        // Before any fused color, the boundary's R_road (eq. 4.5) starts from the region's
        // road color: the two share one road color from the first frame on (4.2.3).
        if self.boundary.road_color().is_none() && region.pixels > 0 {
            self.boundary.set_road_color(region.region_color);
        }
        let boundary = self.boundary.update(frame)?;
        // The region estimator reads its center `center_row` work rows above the bottom;
        // measure the boundary middle on the same row.
        let p = self.region_params;
        let sy = frame.height() as f32 / p.work_height as f32;
        let row_work = p.work_height as f32 - 1.0 - p.center_row as f32;
        let center_row = (row_work + 0.5) * sy - 0.5;
        let inside = |x: &f32| (0.0..=(size.0 - 1) as f32).contains(x);
        let rm = region.center_x.filter(inside).map(|x| RoadMeasurement {
            center_x: x,
            color: Some(region.region_color),
        });
        let bm = boundary
            .visible_center_at(center_row, size.0)
            .filter(inside)
            .map(|x| RoadMeasurement {
                center_x: x,
                color: boundary.road_color,
            });
        let fused = self.update_measurements(rm.as_ref(), bm.as_ref());
        Ok(FusedFrame {
            region,
            boundary,
            center_row,
            fused,
        })
    }

    fn update_measurements(
        &mut self,
        rm: Option<&RoadMeasurement>,
        bm: Option<&RoadMeasurement>,
    ) -> Option<FusedRoad> {
        let fused = self.fusion.update(rm, bm);
        if let Some(c) = self.fusion.color() {
            self.region.set_road_color(c);
            self.boundary.set_road_color(c);
        }
        fused
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_worked_two_frames() {
        let mut f = RoadFusion::new(RoadFusionParams::default()).unwrap();
        let m = RoadMeasurement {
            center_x: 100.0,
            color: None,
        };
        // Frame 1: initialized to 100 with variance 100 (sd 10).
        let e = f.update(Some(&m), None).unwrap();
        assert_eq!((e.center_x, e.center_sd), (100.0, 10.0));
        assert_eq!(f.color(), None);
        // Frame 2: P = 100 + 25 = 125; measurement 110 with r = 100: K = 125/225.
        let m2 = RoadMeasurement {
            center_x: 110.0,
            color: Some([1.0, 2.0, 3.0]),
        };
        let e = f.update(Some(&m2), None).unwrap();
        assert!((f64::from(e.center_x) - (100.0 + 10.0 * 125.0 / 225.0)).abs() < 1e-4);
        assert!((f64::from(e.center_sd) - (125.0f64 * 100.0 / 225.0).sqrt()).abs() < 1e-4);
        assert_eq!(f.color(), Some([1.0, 2.0, 3.0]));
    }

    #[test]
    fn gate_drops_a_gross_miss_with_its_color() {
        let five = RoadFusionParams {
            boundary_x_sd: 5.0,
            ..Default::default()
        };
        let mut f = RoadFusion::new(five).unwrap();
        let region = RoadMeasurement {
            center_x: 100.0,
            color: Some([90.0, 90.0, 90.0]),
        };
        // Innovation sd sqrt(100 + 25) = 11.18 px; the gate (2 sd) is 22.4 px: 130 is out,
        // and its color with it.
        let miss = RoadMeasurement {
            center_x: 130.0,
            color: Some([200.0, 200.0, 200.0]),
        };
        let e = f.update(Some(&region), Some(&miss)).unwrap();
        assert_eq!(e.center_x, 100.0);
        assert_eq!(f.color(), Some([90.0, 90.0, 90.0]));
        // 120 is inside the next frame's gate (P = 100 + 25; sqrt(125 + 25) = 12.2 px, 24.5 px).
        let near = RoadMeasurement {
            center_x: 120.0,
            color: None,
        };
        let e = f.update(None, Some(&near)).unwrap();
        assert!(
            (e.center_x - (100.0 + 20.0 * 125.0 / 150.0)).abs() < 1e-3,
            "{e:?}"
        );
        // No gate: the miss is fused, 100 + 30 · 100/125 = 124.
        let mut f = RoadFusion::new(RoadFusionParams {
            gate_sd: 0.0,
            ..five
        })
        .unwrap();
        let e = f.update(Some(&region), Some(&miss)).unwrap();
        assert!((e.center_x - 124.0).abs() < 1e-3, "{e:?}");
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let p = RoadFusionParams {
                gate_sd: bad,
                ..Default::default()
            };
            assert!(RoadFusion::new(p).is_err(), "{bad}");
        }
    }

    #[test]
    fn converges_to_constant_truth_and_rejects_bad_params() {
        let mut f = RoadFusion::new(RoadFusionParams::default()).unwrap();
        for i in 0..200 {
            let n = if i % 2 == 0 { 8.0 } else { -8.0 };
            let m = RoadMeasurement {
                center_x: 160.0 + n,
                color: Some([90.0 - n, 90.0, 90.0 + n]),
            };
            f.update(
                Some(&m),
                Some(&RoadMeasurement {
                    center_x: 160.0 - n / 2.0,
                    color: None,
                }),
            );
        }
        let e = f.estimate().unwrap();
        assert!((e.center_x - 160.0).abs() < 3.0);
        assert!((e.color[0] - 90.0).abs() < 5.0);
        let bad = RoadFusionParams {
            region_x_sd: 0.0,
            ..Default::default()
        };
        assert!(RoadFusion::new(bad).is_err());
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn estimate_stays_within_measurement_hull(xs in prop::collection::vec(-500f32..800.0, 1..40)) {
            let mut f = RoadFusion::new(RoadFusionParams::default()).unwrap();
            let (lo, hi) = xs.iter().fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            for &x in &xs {
                let e = f.update(Some(&RoadMeasurement { center_x: x, color: None }), None).unwrap();
                prop_assert!(e.center_x.is_finite() && e.center_sd > 0.0);
                prop_assert!(e.center_x >= lo - 1e-2 && e.center_x <= hi + 1e-2);
            }
        }
    }
}
