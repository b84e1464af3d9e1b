//! Road recognition (dissertation chapter 4 and 5.2.2.1): four estimators behind one
//! interface, [`RoadEstimator`], which all return a [`RoadEstimate`].
//!
//! | [`RoadMethod`] | module | what it finds |
//! |---|---|---|
//! | `Hough` | [`hough`] ([`hough_vp`], [`lines`]) | Canny edges, Hough segments, VP vote, road lines and their tracking (5.2.2.1) |
//! | `Gabor` | [`gabor_vp`], [`gabor_boundary`] | Gabor texture-orientation VP and GRVS × color boundaries (4.2.2) |
//! | `Region` | [`region`] | road region from graph segmentation (4.2.1) |
//! | `Fused` | [`fusion`] | region and Gabor boundary centers fused by the Kalman filter (4.2.3); the VP is the Hough recognizer's (the complete system of 5.2.2.1), the Gabor one where no segment votes |
//!
//! The road heading histogram filter of 5.2.2.1 is in [`heading`].
//!
//! # Camera
//! Heading and lateral offset are in physical units through a pinhole [`Camera`] (focal
//! length in pixels, principal point, height above the ground). [`Camera::beobot`] is the
//! Beobot 2.0 camera at any image size; [`Camera::from_hfov`] and [`Camera::new`] describe
//! others. Pixel coordinates have integer values at pixel centers, x right, y down.
//!
//! # Example
//! ```
//! use beobot_vision::road::{Camera, RoadEstimator, RoadMethod};
//! let frame = image::RgbImage::new(320, 240);
//! let mut est = RoadEstimator::new(RoadMethod::Hough, Camera::beobot(320, 240)).unwrap();
//! let r = est.step(&frame).unwrap();
//! assert!(r.vp.is_none() && r.reason.is_some()); // a blank frame has no road
//! ```

pub mod fusion;
pub mod gabor_boundary;
pub mod gabor_vp;
pub mod heading;
pub mod hough;
pub mod hough_vp;
pub mod lines;
mod one_boundary;
pub mod region;

use image::RgbImage;
use nalgebra::Point2;

use crate::VisionError;
use crate::channels::intensity_u8;
use fusion::{FusedRoadEstimator, RoadFusionParams};
use gabor_boundary::{BoundaryParams, GaborRoad, GaborRoadTracker};
use gabor_vp::GaborVpParams;
use hough::{HoughRoadParams, HoughRoadTracker};
use region::{RoadRegion, RoadRegionEstimator, RoadRegionParams};

/// Half the horizontal field of view of the Beobot 2.0 camera (degrees): the Beobot
/// recognizer's 0.16875°/px (dissertation 5.2.2.1) at 320 px is a 54° field.
pub const BEOBOT_HALF_HFOV_DEG: f32 = 27.0;

/// Height of the Beobot 2.0 camera above the ground (meters): with its 54° field and a level
/// camera this gives the Beobot recognizer's 9.525 mm per pixel on the bottom row of a 320×240 frame.
pub const BEOBOT_CAMERA_HEIGHT_M: f32 = 1.13;

/// A pinhole camera for one image size (pixels, meters).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Camera {
    /// Image width the other fields belong to (pixels).
    pub width: u32,
    /// Image height (pixels).
    pub height: u32,
    /// Focal length (pixels).
    pub focal_px: f32,
    /// Principal point (pixels).
    pub principal: Point2<f32>,
    /// Height of the optical center above the ground plane (meters).
    pub height_m: f32,
}

impl Camera {
    /// A camera with the given focal length and principal point.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] for a zero size, a focal length or height that is
    /// not positive and finite, or a non-finite principal point.
    pub fn new(
        width: u32,
        height: u32,
        focal_px: f32,
        principal: Point2<f32>,
        height_m: f32,
    ) -> Result<Self, VisionError> {
        let c = Self {
            width,
            height,
            focal_px,
            principal,
            height_m,
        };
        c.validate()?;
        Ok(c)
    }

    /// A level camera with horizontal field of view `hfov_deg` and the principal point at the
    /// image center.
    ///
    /// # Errors
    /// As [`Camera::new`]; also a field of view outside (0, 180) degrees.
    pub fn from_hfov(
        width: u32,
        height: u32,
        hfov_deg: f32,
        height_m: f32,
    ) -> Result<Self, VisionError> {
        if !(hfov_deg > 0.0 && hfov_deg < 180.0) {
            return Err(VisionError::InvalidParameter {
                name: "hfov_deg",
                reason: format!("must be in (0, 180), got {hfov_deg}"),
            });
        }
        let f = 0.5 * width as f32 / (0.5 * hfov_deg).to_radians().tan();
        Self::new(width, height, f, center(width, height), height_m)
    }

    /// The Beobot 2.0 camera (54° horizontal field, 1.13 m high, level) at `width`×`height`.
    /// A zero size gives a camera whose estimators report [`VisionError::EmptyImage`].
    #[must_use]
    pub fn beobot(width: u32, height: u32) -> Self {
        let f = 0.5 * width.max(1) as f32 / BEOBOT_HALF_HFOV_DEG.to_radians().tan();
        Self {
            width,
            height,
            focal_px: f,
            principal: center(width, height),
            height_m: BEOBOT_CAMERA_HEIGHT_M,
        }
    }

    /// Checks the fields (see [`Camera::new`]).
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), VisionError> {
        if self.width == 0 || self.height == 0 {
            return Err(VisionError::InvalidParameter {
                name: "camera.width",
                reason: format!("zero image size {}x{}", self.width, self.height),
            });
        }
        for (v, n) in [
            (self.focal_px, "camera.focal_px"),
            (self.height_m, "camera.height_m"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(VisionError::InvalidParameter {
                    name: n,
                    reason: format!("must be positive and finite, got {v}"),
                });
            }
        }
        if !(self.principal.x.is_finite() && self.principal.y.is_finite()) {
            return Err(VisionError::InvalidParameter {
                name: "camera.principal",
                reason: "must be finite".into(),
            });
        }
        Ok(())
    }

    /// The same camera for images resized to `width`×`height` (pixel centers map as
    /// `(x + 0.5)·s − 0.5`; the focal length scales with the width).
    #[must_use]
    pub fn scaled_to(&self, width: u32, height: u32) -> Self {
        if (width, height) == (self.width, self.height) {
            return *self;
        }
        let sx = width as f32 / self.width.max(1) as f32;
        let sy = height as f32 / self.height.max(1) as f32;
        Self {
            width,
            height,
            focal_px: self.focal_px * sx,
            principal: Point2::new(
                (self.principal.x + 0.5) * sx - 0.5,
                (self.principal.y + 0.5) * sy - 0.5,
            ),
            height_m: self.height_m,
        }
    }

    /// Heading of the direction through image column `x` relative to the optical axis
    /// (degrees, counter-clockwise positive: positive when the column is left of the
    /// principal point): `atan((cx − x) / f)`.
    #[must_use]
    pub fn heading_deg(&self, x: f32) -> f32 {
        ((self.principal.x - x) / self.focal_px).atan().to_degrees()
    }

    /// Lateral position on the ground plane of image point (`x`, `y`) (meters, positive
    /// right), for a horizon on row `horizon_y`: `(x − cx) · height / (y − horizon_y)`.
    /// `None` at or above the horizon.
    #[must_use]
    pub fn lateral_m(&self, x: f32, y: f32, horizon_y: f32) -> Option<f32> {
        let dy = y - horizon_y;
        (dy > 0.5 && dy.is_finite()).then(|| (x - self.principal.x) * self.height_m / dy)
    }
}

fn center(width: u32, height: u32) -> Point2<f32> {
    Point2::new(
        (width as f32 - 1.0).max(0.0) * 0.5,
        (height as f32 - 1.0).max(0.0) * 0.5,
    )
}

/// How far from the principal point, in image widths, a road center outside the image still
/// gives [`RoadEstimate::lateral_offset_m`] (1.5: a Beobot robot 2 m off the middle of a 6 m
/// road puts it about 0.8 widths out; farther, two nearly parallel boundaries meet the row
/// too far out to trust).
pub const OFF_IMAGE_CENTER_SPAN: f32 = 1.5;

/// The row every estimator reports its road center on: the top of the bottom 15 % of the
/// image, the region estimator's read-out row (8 of 60 rows above the bottom, 4.2.1).
#[must_use]
pub fn center_row(height: u32) -> f32 {
    let p = RoadRegionParams::default();
    let sy = height as f32 / p.work_height as f32;
    ((p.work_height - 1 - p.center_row) as f32 + 0.5) * sy - 0.5
}

/// Which road estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum RoadMethod {
    /// Canny edges, Hough segments, VP vote and road lines (5.2.2.1).
    Hough,
    /// Gabor vanishing point and GRVS × color boundaries (4.2.2).
    Gabor,
    /// Road region from graph segmentation (4.2.1).
    Region,
    /// Region and Gabor boundary fused by the Kalman filter (4.2.3).
    Fused,
}

impl RoadMethod {
    /// All four, in table order.
    pub const ALL: [RoadMethod; 4] = [Self::Hough, Self::Gabor, Self::Region, Self::Fused];

    /// Lower-case name (`"hough"`, …).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Hough => "hough",
            Self::Gabor => "gabor",
            Self::Region => "region",
            Self::Fused => "fused",
        }
    }
}

/// Why an estimate lacks a vanishing point, boundaries or center.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum NoRoadReason {
    /// No edge segment or oriented texture voted for a vanishing point.
    NoVanishingPoint,
    /// A VP was found but not both road boundaries.
    NoBoundaries,
    /// The boundaries (or region) do not put the road center inside the image.
    CenterOutside,
    /// The road region estimator found no road under its search window.
    NoRegion,
    /// This method does not estimate a vanishing point (the region estimator).
    NotEstimated,
}

impl NoRoadReason {
    /// A short English explanation.
    #[must_use]
    pub fn describe(self) -> &'static str {
        match self {
            Self::NoVanishingPoint => "no edges or texture voted for a vanishing point",
            Self::NoBoundaries => "vanishing point found but not both road boundaries",
            Self::CenterOutside => "the road center falls outside the image",
            Self::NoRegion => "no road region under the search window",
            Self::NotEstimated => "the region method estimates no vanishing point",
        }
    }
}

/// One frame's road, the same for every estimator (input-image pixels; degrees; meters).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RoadEstimate {
    /// The estimator.
    pub method: RoadMethod,
    /// Vanishing point of the road (may lie outside the image).
    pub vp: Option<Point2<f32>>,
    /// Left road boundary as a segment from the image bottom (or side) towards the VP.
    pub left: Option<[Point2<f32>; 2]>,
    /// Right road boundary, as `left`.
    pub right: Option<[Point2<f32>; 2]>,
    /// Road center x on row `center_y`, inside the image: the middle of the road visible on
    /// that row (a boundary leaving through the image side counts the image edge as the
    /// road's visible edge), as the region method and a labelled frame measure it. The
    /// Hough method with one boundary puts it half the road width from that boundary, the
    /// width as measured on the frames with both in the last 5 s; without that width (a
    /// single image) in the middle of the road seen between the boundary and the image side
    /// beyond the VP; without boundaries at the VP's column, the center of a road the robot
    /// is centered on (`reason` says [`NoRoadReason::NoBoundaries`] whenever one boundary
    /// is missing).
    pub center_x: Option<f32>,
    /// The row of `center_x` ([`center_row`]).
    pub center_y: f32,
    /// Road heading: the direction of the VP relative to the optical axis (degrees,
    /// counter-clockwise positive, so positive when the road heads to the robot's left;
    /// [`Camera::heading_deg`] of the VP's column).
    pub heading_deg: Option<f32>,
    /// Lateral offset of the robot from the road center on the ground plane at row
    /// `center_y` (meters): positive when the robot is left of the road center (the center
    /// then lies right of the camera, [`Camera::lateral_m`]). `None` where the center is
    /// not measured: the Hough method without a boundary, or with one and no recent road
    /// width, assumes it (or sees only one of its edges). The Hough and Gabor methods with
    /// both boundaries take their middle extrapolated along them, the road's center on the
    /// ground, which the image sides do not narrow; a center outside the image (the robot
    /// near one side of a wide road), within [`OFF_IMAGE_CENTER_SPAN`] image widths of the
    /// principal point, still gives the offset.
    pub lateral_offset_m: Option<f32>,
    /// Share of the outputs found, in [0, 1]: VP, both boundaries and center count a third
    /// each (the region method: center 1).
    pub confidence: f32,
    /// Why something is missing (`None` when every output is present; the region method
    /// always says [`NoRoadReason::NotEstimated`] or why its center is missing).
    pub reason: Option<NoRoadReason>,
}

/// Parameters of one estimator.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum RoadParams {
    /// The Hough recognizer.
    Hough(HoughRoadParams),
    /// The Gabor VP and boundaries.
    Gabor(GaborVpParams, BoundaryParams),
    /// The road region.
    Region(RoadRegionParams),
    /// The fusion of region and Gabor boundary, with the Hough recognizer's VP.
    Fused(Box<FusedParams>),
}

/// Parameters of [`RoadMethod::Fused`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct FusedParams {
    /// Road region.
    pub region: RoadRegionParams,
    /// Gabor VP.
    pub gabor: GaborVpParams,
    /// Gabor boundaries.
    pub boundary: BoundaryParams,
    /// Kalman filter.
    pub fusion: RoadFusionParams,
    /// Hough recognizer (the VP).
    pub hough: HoughRoadParams,
}

impl RoadParams {
    /// The defaults of `method` for `camera` (the Hough candidates from its focal length
    /// and principal point).
    #[must_use]
    pub fn defaults(method: RoadMethod, camera: &Camera) -> Self {
        match method {
            RoadMethod::Hough => Self::Hough(HoughRoadParams::for_camera(camera)),
            RoadMethod::Gabor => {
                Self::Gabor(GaborVpParams::steerable(camera), BoundaryParams::default())
            }
            RoadMethod::Region => Self::Region(RoadRegionParams::default()),
            RoadMethod::Fused => Self::Fused(Box::new(FusedParams {
                region: RoadRegionParams::default(),
                gabor: GaborVpParams::for_camera(camera),
                boundary: BoundaryParams::default(),
                fusion: RoadFusionParams::default(),
                hough: HoughRoadParams::for_camera(camera),
            })),
        }
    }

    /// The method these parameters are for.
    #[must_use]
    pub fn method(&self) -> RoadMethod {
        match self {
            Self::Hough(_) => RoadMethod::Hough,
            Self::Gabor(..) => RoadMethod::Gabor,
            Self::Region(_) => RoadMethod::Region,
            Self::Fused(_) => RoadMethod::Fused,
        }
    }
}

#[derive(Debug, Clone)]
enum Inner {
    Hough(Box<HoughRoadTracker>),
    Gabor(Box<GaborRoadTracker>),
    Region(Box<RoadRegionEstimator>),
    Fused(Box<FusedRoadEstimator>, Box<HoughRoadTracker>),
}

/// Any of the four road estimators, built from a method (or its parameters) and a camera
/// and stepped one frame at a time. State carries over between [`RoadEstimator::step`]
/// calls (line tracking, VP memory, road color, Kalman filter); [`RoadEstimator::reset`]
/// or [`RoadEstimator::estimate_once`] give single-image results.
///
/// Frames of another size than the camera's are handled by scaling the camera; the Hough
/// recognizer is rebuilt (its parameters depend on the size), the others reset.
#[derive(Debug, Clone)]
pub struct RoadEstimator {
    params: RoadParams,
    camera: Camera,
    inner: Inner,
    last_region: Option<RoadRegion>,
    /// The Hough method's road width (meters, across the road) from the last frames with
    /// both boundaries, and the frames since it was last measured.
    road_width: Option<(f32, u32)>,
}

impl RoadEstimator {
    /// The estimator `method` with its defaults for `camera`.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] for a bad camera.
    pub fn new(method: RoadMethod, camera: Camera) -> Result<Self, VisionError> {
        Self::with_params(RoadParams::defaults(method, &camera), camera)
    }

    /// An estimator with explicit parameters.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] for a bad camera or parameters out of range.
    pub fn with_params(params: RoadParams, camera: Camera) -> Result<Self, VisionError> {
        camera.validate()?;
        let inner = build(&params)?;
        Ok(Self {
            params,
            camera,
            inner,
            last_region: None,
            road_width: None,
        })
    }

    /// One frame, estimated and then forgotten: the single-image result of `method`.
    ///
    /// # Errors
    /// As [`RoadEstimator::step`].
    pub fn estimate_once(
        method: RoadMethod,
        camera: Camera,
        frame: &RgbImage,
    ) -> Result<RoadEstimate, VisionError> {
        Self::new(method, camera)?.step(frame)
    }

    /// The method.
    #[must_use]
    pub fn method(&self) -> RoadMethod {
        self.params.method()
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &RoadParams {
        &self.params
    }

    /// The camera (for the size of the last frame).
    #[must_use]
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The road region of the last frame, for the region and fused methods.
    #[must_use]
    pub fn region(&self) -> Option<&RoadRegion> {
        self.last_region.as_ref()
    }

    /// Forgets everything learnt from earlier frames.
    pub fn reset(&mut self) {
        if let Ok(inner) = build(&self.params) {
            self.inner = inner;
        }
        self.last_region = None;
        self.road_width = None;
    }

    /// Estimates the road on the next frame.
    ///
    /// # Errors
    /// [`VisionError::EmptyImage`] for an empty frame; the estimators' own errors.
    pub fn step(&mut self, frame: &RgbImage) -> Result<RoadEstimate, VisionError> {
        let (w, h) = frame.dimensions();
        if w == 0 || h == 0 {
            return Err(VisionError::EmptyImage {
                width: w,
                height: h,
            });
        }
        if (w, h) != (self.camera.width, self.camera.height) {
            self.camera = self.camera.scaled_to(w, h);
            match &mut self.params {
                RoadParams::Hough(h) => *h = HoughRoadParams::for_camera(&self.camera),
                RoadParams::Fused(f) => f.hough = HoughRoadParams::for_camera(&self.camera),
                _ => {}
            }
            self.inner = build(&self.params)?;
        }
        let cy = center_row(h);
        let cam = self.camera;
        let method = self.method();
        // The Hough and Gabor methods' center on the ground, for the lateral offset: the
        // boundaries' middle extrapolated along them (the visible road's middle is narrowed
        // by the image sides), or (Hough) the one boundary's shifted by the measured width;
        // none where the center is assumed or only one road edge is seen. The region and
        // fused methods measure the visible middle, `center_x`.
        let mut ground: Option<Option<f32>> = None;
        let mut e = match &mut self.inner {
            Inner::Hough(t) => {
                let r = t.update(&intensity_u8(frame))?;
                let seg = |l: &lines::RoadLine| [l.bottom_point, l.horizon_point];
                let (center, from) = one_boundary::hough_center(&r, &cam, cy, &mut self.road_width);
                ground = Some(match (from, &r.left, &r.right) {
                    (one_boundary::CenterFrom::Boundaries, Some(l), Some(rt)) => {
                        Some(0.5 * (l.x_at(cy) + rt.x_at(cy)))
                    }
                    (one_boundary::CenterFrom::OneBoundary, ..) => center,
                    _ => None,
                });
                partial(
                    method,
                    r.vp,
                    r.left.as_ref().map(seg),
                    r.right.as_ref().map(seg),
                    center,
                    cy,
                )
            }
            Inner::Gabor(t) => {
                let r = t.update(frame)?;
                let visible = r.visible_center_at(cy, w);
                // As the Hough method's: the lateral offset from the boundaries' middle on
                // the ground, which the image sides do not narrow.
                ground = Some(r.center_at(cy).filter(|_| visible.is_some()));
                gabor_estimate(method, &r, visible, cy)
            }
            Inner::Region(t) => {
                let r = t.update(frame)?;
                let mut e = partial(method, None, None, None, r.center_x, cy);
                let pixels = r.pixels;
                self.last_region = Some(r);
                e.reason = if pixels == 0 {
                    Some(NoRoadReason::NoRegion)
                } else if e.center_x.is_none() {
                    Some(NoRoadReason::CenterOutside)
                } else {
                    Some(NoRoadReason::NotEstimated)
                };
                e.confidence = if e.center_x.is_some() { 1.0 } else { 0.0 };
                e
            }
            Inner::Fused(t, hough) => {
                let r = t.update(frame)?;
                let mut e = gabor_estimate(
                    method,
                    &r.boundary,
                    r.fused.map(|f| f.center_x),
                    r.center_row,
                );
                // The VP and heading of the complete system (5.2.2.1) are the Hough
                // recognizer's; the Gabor VP stands in where no segment voted.
                let h = hough.update(&intensity_u8(frame))?;
                if let Some(v) = h.vp {
                    e.vp = Some(v);
                    if e.reason == Some(NoRoadReason::NoVanishingPoint) {
                        e.reason = None;
                    }
                }
                self.last_region = Some(r.region);
                e
            }
        };
        // The lateral offset: from the center on the ground where the method has one, else
        // from `center_x` as reported. A center off the image (the robot near one side of
        // the road, whose middle the lens does not see at the bottom rows) still gives it,
        // within OFF_IMAGE_CENTER_SPAN; an assumed center gives none (a steering loop would
        // take it for a zero error).
        let span = |c: &f32| {
            c.is_finite() && (c - cam.principal.x).abs() <= OFF_IMAGE_CENTER_SPAN * w as f32
        };
        let lateral_center = ground.unwrap_or(e.center_x).filter(span);
        e.center_x = e
            .center_x
            .filter(|c| c.is_finite() && (0.0..=(w - 1) as f32).contains(c));
        if e.reason.is_none() && e.center_x.is_none() && method != RoadMethod::Region {
            e.reason = Some(NoRoadReason::CenterOutside);
        }
        e.heading_deg = e.vp.map(|v| cam.heading_deg(v.x));
        let horizon = e.vp.map_or(cam.principal.y, |v| v.y);
        e.lateral_offset_m = lateral_center.and_then(|c| cam.lateral_m(c, e.center_y, horizon));
        Ok(e)
    }
}

fn build(params: &RoadParams) -> Result<Inner, VisionError> {
    Ok(match params {
        RoadParams::Hough(p) => {
            p.validate()?;
            Inner::Hough(Box::new(HoughRoadTracker::new(*p)))
        }
        RoadParams::Gabor(v, b) => {
            v.validate()?;
            b.validate()?;
            Inner::Gabor(Box::new(GaborRoadTracker::new(v.clone(), *b)))
        }
        RoadParams::Region(p) => {
            p.validate()?;
            Inner::Region(Box::new(RoadRegionEstimator::new(*p)))
        }
        RoadParams::Fused(f) => {
            f.hough.validate()?;
            Inner::Fused(
                Box::new(FusedRoadEstimator::new(
                    f.region,
                    f.gabor.clone(),
                    f.boundary,
                    f.fusion,
                )?),
                Box::new(HoughRoadTracker::new(f.hough)),
            )
        }
    })
}

fn partial(
    method: RoadMethod,
    vp: Option<Point2<f32>>,
    left: Option<[Point2<f32>; 2]>,
    right: Option<[Point2<f32>; 2]>,
    center_x: Option<f32>,
    center_y: f32,
) -> RoadEstimate {
    let both = left.is_some() && right.is_some();
    let reason = if vp.is_none() {
        Some(NoRoadReason::NoVanishingPoint)
    } else if !both {
        Some(NoRoadReason::NoBoundaries)
    } else {
        None
    };
    let confidence = [vp.is_some(), both, center_x.is_some()]
        .iter()
        .filter(|&&b| b)
        .count() as f32
        / 3.0;
    RoadEstimate {
        method,
        vp,
        left,
        right,
        center_x,
        center_y,
        heading_deg: None,
        lateral_offset_m: None,
        confidence,
        reason,
    }
}

fn gabor_estimate(method: RoadMethod, r: &GaborRoad, center: Option<f32>, cy: f32) -> RoadEstimate {
    // Gabor segments run from the VP to the image border; report them bottom first.
    let flip = |s: &[Point2<f32>; 2]| [s[1], s[0]];
    partial(
        method,
        r.vp,
        r.left.as_ref().map(flip),
        r.right.as_ref().map(flip),
        center,
        cy,
    )
}
