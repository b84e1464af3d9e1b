//! The contour-based road recognizer of dissertation 5.2.2.1 as a whole: Canny → Hough segments →
//! filtering → horizon VP vote (eqs. 5.5/5.6) → road lines, and the line tracker with its
//! health rules, detector/tracker merging, VP refinement and lateral offset (dissertation 5.2.2.1).
//!
//! [`recognize_road`] handles one image on its own; [`HoughRoadTracker::update`] runs the
//! full pipeline per frame, tracks the lines through frames and feeds the VP back as the
//! prior of eq. 5.6.
//!
//! # Cost
//! On the demo's bundled 320×240 CamVid frames (about 10 k edge pixels each) an
//! [`HoughRoadTracker::update`] is about 37.6 M instructions, 5.2 ms on one core of a shared
//! 2-core host: Hough segments 45 %, the VP vote 20 %, tracking 18 %, Canny 15 %. Coarser
//! grids trade accuracy for time (York Urban VPs within 5° of 51 images; CamVid center error
//! tuning / held-out half):
//!
//! | `HoughVpParams::step_deg`, `HoughSegmentParams::theta` | instructions | York Urban | CamVid |
//! |---|---|---|---|
//! | 1°, 1° (default) | 37.6 M | 36 | 4.9 / 10.6 % |
//! | 2°, 1° | 32.7 M | 34 | 5.8 / 9.4 % |
//! | 1°, 2° | 34.9 M | 31 | 12.3 / 4.5 % |
//! | 2°, 2° | 31.8 M | 38 | 10.9 / 5.8 % |
//!
//! Or the full recognition runs on one frame in `k` and the others only track
//! ([`HoughRoadParams::detection_interval`], the dissertation's two pipelines): at 3, on a real
//! frame moving 1 px per frame, 2.3–2.7 ms per frame instead of 5.0–5.6 ms; on a synthetic road
//! turning 0.4° per frame the VP stays within 5.6 px of the truth instead of 1.3 px.

use image::GrayImage;
use nalgebra::Point2;

use crate::VisionError;
use crate::edges::{
    CannyScratch, HoughScratch, HoughSegmentParams, SobelCannyParams, canny_sobel_with,
    hough_segments_with,
};
use crate::road::heading::{RoadGeometryParams, vp_heading_deg};
use crate::road::hough_vp::{HoughVpParams, filter_segments, vote_vanishing_point};
use crate::road::lines::{
    HitMap, RoadLine, RoadLineParams, extract_road_lines, pick_boundaries, refine_vanishing_point,
    search_order, track_line_on,
};

/// All parameters of the Hough road recognizer.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct HoughRoadParams {
    /// Edge detection.
    pub canny: SobelCannyParams,
    /// Probabilistic Hough transform.
    pub hough: HoughSegmentParams,
    /// Segment filter and VP vote.
    pub vp: HoughVpParams,
    /// Road-line extraction and tracking.
    pub lines: RoadLineParams,
    /// Heading and lateral factors.
    pub geometry: RoadGeometryParams,
    /// Frames per full recognition in [`HoughRoadTracker::update`]: 1 (default) runs the
    /// full pipeline (segments, VP vote, line extraction) on every frame; `k > 1` runs it on
    /// every `k`-th frame and only tracks the healthy lines on the others, refining the VP
    /// from them, as the dissertation's two pipelines balance accuracy and timeliness
    /// (5.2.2.1, fig. 5.5: the full recognition "may fall behind the camera frame rate" while
    /// the tracker runs in real time). A frame without a healthy line to track always gets
    /// the full recognition.
    pub detection_interval: usize,
}

impl Default for HoughRoadParams {
    fn default() -> Self {
        Self {
            canny: SobelCannyParams::default(),
            hough: HoughSegmentParams::default(),
            vp: HoughVpParams::default(),
            lines: RoadLineParams::default(),
            geometry: RoadGeometryParams::default(),
            detection_interval: 1,
        }
    }
}

/// Largest [`HoughRoadParams::detection_interval`] (about a minute at 30 Hz).
pub const MAX_DETECTION_INTERVAL: usize = 2048;

impl HoughRoadParams {
    /// Checks the sub-parameters that [`recognize_road`] does not reach through its stages'
    /// own checks: the road-line ranges ([`RoadLineParams::validate`]), the VP vote
    /// ([`HoughVpParams::validate`]) and finite geometry factors.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), VisionError> {
        crate::numeric::count_in(
            "detection_interval",
            self.detection_interval,
            1,
            MAX_DETECTION_INTERVAL,
        )?;
        self.lines.validate()?;
        self.vp.validate()?;
        crate::numeric::in_range(
            "geometry.deg_per_px",
            self.geometry.deg_per_px,
            f32::MIN,
            f32::MAX,
        )?;
        crate::numeric::in_range(
            "geometry.mm_per_px",
            self.geometry.mm_per_px,
            f32::MIN,
            f32::MAX,
        )?;
        Ok(())
    }

    /// Defaults for the Beobot camera at `width`×`height` ([`HoughRoadParams::for_camera`]).
    #[must_use]
    pub fn for_size(width: u32, height: u32) -> Self {
        Self::for_camera(&super::Camera::beobot(width, height))
    }

    /// Defaults for `camera`: VP candidates from its focal length and principal point
    /// ([`HoughVpParams::for_camera`]), road-line rows and heading factor from its size.
    #[must_use]
    pub fn for_camera(camera: &super::Camera) -> Self {
        let (width, height) = (camera.width.max(1), camera.height.max(1));
        let geometry = RoadGeometryParams {
            deg_per_px: (0.5 * width as f32 / camera.focal_px).atan().to_degrees()
                / (0.5 * width as f32),
            mm_per_px: RoadGeometryParams::default().mm_per_px * 320.0 / width as f32,
        };
        Self {
            vp: HoughVpParams::for_camera(camera),
            lines: RoadLineParams::for_size(width, height),
            geometry,
            ..Self::default()
        }
    }

    /// The road-line parameters for a VP on row `vp_y` of an image `height` rows high: the
    /// horizon row at the VP and the support row 20 rows (of 240) below it.
    #[must_use]
    pub fn lines_at(&self, vp_y: f32, height: u32) -> RoadLineParams {
        let gap = self.lines.support_y - self.lines.horizon_y;
        let y = vp_y.clamp(-(height as f32), height as f32 - 1.0 - gap);
        RoadLineParams {
            horizon_y: y,
            support_y: y + gap,
            ..self.lines
        }
    }
}

/// Result of the Hough road recognizer for one frame (pixels, degrees).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HoughRoad {
    /// Vanishing point, if any segment voted (refined from tracked lines when tracking).
    pub vp: Option<Point2<f32>>,
    /// Left road boundary.
    pub left: Option<RoadLine>,
    /// Right road boundary.
    pub right: Option<RoadLine>,
    /// All road lines of this frame, best first.
    pub lines: Vec<RoadLine>,
    /// Road center x on the bottom row: midpoint of the two boundaries there (each
    /// extrapolated past the image side when needed); `None` when the midpoint itself falls
    /// outside the image (`0 ..= width − 1`).
    pub center_x: Option<f32>,
    /// Heading deviation from the VP (degrees, counter-clockwise positive: positive when the
    /// road heads left).
    pub heading_deg: Option<f32>,
    /// Number of Hough segments kept by the filter.
    pub segments: usize,
}

fn assemble(
    vp: Option<Point2<f32>>,
    lines: Vec<RoadLine>,
    segments: usize,
    (width, height): (u32, u32),
    g: &RoadGeometryParams,
) -> HoughRoad {
    let (left, right) = match vp {
        Some(v) => pick_boundaries(&lines, v.x),
        None => (None, None),
    };
    let center_x = match (&left, &right) {
        (Some(l), Some(r)) => {
            // On the bottom row, extrapolated when a boundary leaves through the side.
            let yb = height as f32 - 1.0;
            Some(0.5 * (l.x_at(yb) + r.x_at(yb)))
        }
        _ => None,
    }
    .filter(|c| (0.0..=width.saturating_sub(1) as f32).contains(c));
    HoughRoad {
        heading_deg: vp.map(|v| vp_heading_deg(v.x, width, g)),
        vp,
        left,
        right,
        lines,
        center_x,
        segments,
    }
}

/// The tracker's reusable Canny and Hough buffers. They are caches, so a cloned tracker
/// starts with empty ones instead of copying about 2 MB.
#[derive(Debug, Default)]
struct Scratch(CannyScratch, HoughScratch);

impl Clone for Scratch {
    fn clone(&self) -> Self {
        Self::default()
    }
}

/// Edge map and detected lines of one frame (the expensive part of the pipeline).
type Detection = (GrayImage, Option<Point2<f32>>, Vec<RoadLine>, usize);

fn detect(
    gray: &GrayImage,
    previous_vp: Option<Point2<f32>>,
    params: &HoughRoadParams,
    scratch: &mut Scratch,
) -> Result<Detection, VisionError> {
    params.validate()?;
    let edges = canny_sobel_with(gray, &params.canny, &mut scratch.0)?;
    let segs = hough_segments_with(&edges, &params.hough, &mut scratch.1)?;
    let kept = filter_segments(&segs, &params.vp);
    let vote = vote_vanishing_point(&kept, previous_vp, &params.vp)?;
    let Some(vote) = vote else {
        return Ok((edges, None, Vec::new(), kept.len()));
    };
    let vp = Point2::new(vote.x, vote.y);
    // Road boundaries run below the VP: segments above it (buildings, ceilings) vote for
    // the VP but are not road lines.
    // The lines grow from every segment below the VP that points at it within
    // `support_gamma_deg`, a wider cone than the vote's: dashed lane markings make short
    // segments whose direction is a few degrees off, and they are the road lines.
    let tan_gamma = params.lines.support_gamma_deg.to_radians().tan();
    let support: Vec<_> = kept
        .iter()
        .copied()
        .filter(|s| s.p0.y > vp.y && s.p1.y > vp.y && points_at(s, vp, tan_gamma))
        .collect();
    let lines = extract_road_lines(&edges, &support, &params.lines_at(vp.y, gray.height()));
    Ok((edges, Some(vp), lines, kept.len()))
}

/// Whether the line of `s` passes `vp` within the cone of half-angle atan(`tan_gamma`) seen
/// from the segment's midpoint (or within 2 px). Unlike the vote, a segment that ends at the
/// VP counts: a road edge running up to the VP is the best road line there is.
fn points_at(s: &crate::edges::LineSegment, vp: Point2<f32>, tan_gamma: f32) -> bool {
    let d = s.p1 - s.p0;
    let m = Point2::from((s.p0.coords + s.p1.coords) * 0.5);
    let v = vp - m;
    let (ld, lv) = (d.norm(), v.norm());
    if !(ld > 0.0 && ld.is_finite() && lv.is_finite()) {
        return false;
    }
    let off = (d.x * v.y - d.y * v.x).abs() / ld;
    off <= (lv * tan_gamma).max(2.0)
}

/// Runs the whole Hough road pipeline on one grey image without temporal state.
///
/// # Errors
/// [`VisionError::EmptyImage`] for a zero-sized image; [`VisionError::InvalidParameter`] for
/// parameters outside their documented ranges ([`HoughRoadParams::validate`] and each stage's
/// own).
///
/// # Example
/// ```
/// use beobot_vision::road::hough::{recognize_road, HoughRoadParams};
/// let img = image::GrayImage::new(320, 240);
/// let r = recognize_road(&img, &HoughRoadParams::default()).unwrap();
/// assert!(r.vp.is_none()); // a blank frame has no edges
/// ```
pub fn recognize_road(
    gray: &GrayImage,
    params: &HoughRoadParams,
) -> Result<HoughRoad, VisionError> {
    let (_, vp, lines, n) = detect(gray, None, params, &mut Scratch::default())?;
    Ok(assemble(vp, lines, n, gray.dimensions(), &params.geometry))
}

/// Health of a tracked line (dissertation 5.2.2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LineHealth {
    /// New: needs more than 5 of its first 7 scores above 0.5.
    Starting,
    /// Established: dropped when 5 of its last 7 scores are below 0.3.
    Healthy,
}

/// A road line with its identity and history.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TrackedLine {
    /// Identity, unique within one tracker.
    pub id: u64,
    /// Current geometry and score.
    pub line: RoadLine,
    /// Health state.
    pub health: LineHealth,
    /// Frames since the line was added.
    pub age: u32,
    /// Up to the last 7 scores, oldest first.
    pub history: Vec<f32>,
    /// Bottom-point x when the line became healthy (pixels).
    pub anchor_x: Option<f32>,
}

/// Stateful Hough road recognizer: detection every frame plus line tracking.
///
/// Frame size: the tracked lines are in pixels of the first frame and the parameters are
/// sized for it ([`HoughRoadParams::for_size`]), so a frame of another size is refused with
/// [`VisionError::FrameSizeChanged`]; build a new tracker with parameters for the new size
/// (or call [`HoughRoadTracker::reset`] if the parameters suit both sizes).
#[derive(Debug, Clone)]
pub struct HoughRoadTracker {
    params: HoughRoadParams,
    lines: Vec<TrackedLine>,
    next_id: u64,
    previous_vp: Option<Point2<f32>>,
    scratch: Box<Scratch>,
    frame_size: Option<(u32, u32)>,
    /// Frames tracked only since the last full recognition.
    tracked_only: usize,
}

const HISTORY: usize = 7;

/// Lines whose support- and bottom-point distances sum below this (pixels) are the same line
/// (the Beobot 2.0 merge radius, 5.2.2.1).
const MERGE_RADIUS: f32 = 7.0;

/// The merge distance of two lines: support-point plus bottom-point distance, pixels.
fn endpoint_distance(a: &RoadLine, b: &RoadLine) -> f32 {
    (a.support_point - b.support_point).norm() + (a.bottom_point - b.bottom_point).norm()
}

impl HoughRoadTracker {
    /// A tracker with no lines.
    #[must_use]
    pub fn new(params: HoughRoadParams) -> Self {
        Self {
            params,
            lines: Vec::new(),
            next_id: 0,
            previous_vp: None,
            scratch: Box::default(),
            frame_size: None,
            tracked_only: 0,
        }
    }

    /// Drops the tracked lines, the VP prior and the frame size (the next frame may have any
    /// size).
    pub fn reset(&mut self) {
        self.lines.clear();
        self.previous_vp = None;
        self.frame_size = None;
        self.tracked_only = 0;
    }

    /// The lines currently tracked.
    #[must_use]
    pub fn lines(&self) -> &[TrackedLine] {
        &self.lines
    }

    /// Tracking only (no detection): moves every line to its best fit on `edges` and applies
    /// the health rules. This is also forward projection when called on buffered edge maps.
    ///
    /// # Errors
    /// [`VisionError::FrameSizeChanged`] for an edge map of another size than the tracker's
    /// frames (the lines are in pixels of that size); the lines are left as they were.
    pub fn track(&mut self, edges: &GrayImage) -> Result<(), VisionError> {
        if let Some(expected) = self.frame_size
            && expected != edges.dimensions()
        {
            return Err(VisionError::FrameSizeChanged {
                expected,
                actual: edges.dimensions(),
            });
        }
        let p = self.params.lines;
        let map = HitMap::new(edges);
        let order = search_order(&p);
        for t in &mut self.lines {
            t.line = track_line_on(edges, &map, &order, &t.line, &p);
            t.age += 1;
            t.history.push(t.line.score);
            if t.history.len() > HISTORY {
                t.history.remove(0);
            }
            if t.health == LineHealth::Starting
                && t.history.iter().filter(|&&s| s > 0.5).count() > 5
            {
                t.health = LineHealth::Healthy;
                t.anchor_x = Some(t.line.bottom_point.x);
            }
        }
        self.lines.retain(|t| match t.health {
            LineHealth::Starting => t.age < HISTORY as u32,
            LineHealth::Healthy => t.history.iter().filter(|&&s| s < 0.3).count() < 5,
        });
        self.drop_converged();
        Ok(())
    }

    /// Tracked lines that moved onto the same edge (end-point distances summing below the
    /// 7 px merge radius of [`merge`](Self::merge)) are one line: keep the healthy one, then
    /// the higher score, then the older. Without this the set grows on a changing scene
    /// ("typically ≤ 6 lines", 5.2.2.1).
    fn drop_converged(&mut self) {
        let rank = |t: &TrackedLine| (t.health == LineHealth::Healthy, t.line.score);
        let mut keep = vec![true; self.lines.len()];
        for i in 0..self.lines.len() {
            for j in i + 1..self.lines.len() {
                if !(keep[i] && keep[j]) {
                    continue;
                }
                let (a, b) = (&self.lines[i], &self.lines[j]);
                if endpoint_distance(&a.line, &b.line) < MERGE_RADIUS {
                    // Lines are stored oldest first, so ties keep i.
                    if rank(b) > rank(a) {
                        keep[i] = false;
                    } else {
                        keep[j] = false;
                    }
                }
            }
        }
        let mut k = keep.iter();
        self.lines.retain(|_| *k.next().unwrap_or(&true));
    }

    /// Merges detector lines into the track set: a detection whose support- and bottom-point
    /// distances to a tracked line sum below 7 px replaces it when its score is higher (below
    /// 3 px it is a duplicate); other detections start new lines.
    pub fn merge(&mut self, detections: &[RoadLine]) {
        for d in detections {
            let near = self
                .lines
                .iter_mut()
                .map(|t| (endpoint_distance(&t.line, d), t))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            match near {
                Some((s, t)) if s < MERGE_RADIUS => {
                    if s >= 3.0 && d.score > t.line.score {
                        t.line = *d;
                    }
                }
                _ => {
                    self.lines.push(TrackedLine {
                        id: self.next_id,
                        line: *d,
                        health: LineHealth::Starting,
                        age: 0,
                        history: vec![d.score],
                        anchor_x: None,
                    });
                    self.next_id += 1;
                }
            }
        }
    }

    /// Lateral offset (pixels): score-weighted mean over healthy lines of the bottom-point
    /// shift since each became healthy (dissertation 5.2.2.1).
    #[must_use]
    pub fn lateral_offset_px(&self) -> Option<f32> {
        let (mut sw, mut s) = (0.0f32, 0.0f32);
        for t in &self.lines {
            if let (LineHealth::Healthy, Some(a)) = (t.health, t.anchor_x) {
                sw += t.line.score;
                s += t.line.score * (t.line.bottom_point.x - a);
            }
        }
        (sw > 0.0).then(|| s / sw)
    }

    /// The lines of `health` with a positive score.
    fn scored(&self, health: LineHealth) -> impl Iterator<Item = RoadLine> + '_ {
        self.lines
            .iter()
            .filter(move |t| t.health == health && t.line.score > 0.0)
            .map(|t| t.line)
    }

    /// One frame: track existing lines, detect with the previous VP as prior, merge, refine
    /// the VP from healthy lines (the vote when there are none); a side of the road without
    /// a healthy line takes this frame's best detection on that side. Between full
    /// recognitions ([`HoughRoadParams::detection_interval`] above 1) the frame is only
    /// tracked: the VP is refined from the healthy lines on the previous VP's row and
    /// [`HoughRoad::segments`] is 0.
    ///
    /// # Errors
    /// As [`recognize_road`]; [`VisionError::FrameSizeChanged`] for a frame of another size
    /// than the first (see the type docs).
    pub fn update(&mut self, gray: &GrayImage) -> Result<HoughRoad, VisionError> {
        let size = gray.dimensions();
        if let Some(expected) = self.frame_size
            && expected != size
        {
            return Err(VisionError::FrameSizeChanged {
                expected,
                actual: size,
            });
        }
        if let Some(r) = self.track_only(gray)? {
            return Ok(r);
        }
        let (edges, vote, detections, n) =
            detect(gray, self.previous_vp, &self.params, &mut self.scratch)?;
        self.frame_size = Some(size);
        self.tracked_only = 0;
        self.track(&edges)?;
        self.merge(&detections);
        let healthy: Vec<RoadLine> = self.scored(LineHealth::Healthy).collect();
        // A side of the road without a healthy line takes this frame's best detection there:
        // a boundary the tracker lost (one that leaves through the image side moves faster
        // than the ±10 px search when the robot turns) is back as soon as it is detected
        // again, not only once its new track has become healthy 6 frames later; meanwhile
        // one line alone would move the refined VP to its own horizon crossing.
        let mut lines = healthy;
        if let (Some(v), false) = (vote, lines.is_empty()) {
            let (l, r) = pick_boundaries(&lines, v.x);
            let (dl, dr) = pick_boundaries(&detections, v.x);
            lines.extend(l.is_none().then_some(dl).flatten());
            lines.extend(r.is_none().then_some(dr).flatten());
        }
        // VP refinement (item 9) from those lines, on the voted VP's row.
        let vp = vote.map(|v| refine_vanishing_point(&lines, v.y).unwrap_or(v));
        self.previous_vp = vp.or(self.previous_vp);
        let lines = if lines.is_empty() { detections } else { lines };
        Ok(assemble(
            vp,
            lines,
            n,
            gray.dimensions(),
            &self.params.geometry,
        ))
    }

    /// A frame between full recognitions: `None` when this frame gets the full recognition
    /// (its turn, no VP yet, or no healthy line left after tracking; the tracked lines are
    /// then left as they were).
    fn track_only(&mut self, gray: &GrayImage) -> Result<Option<HoughRoad>, VisionError> {
        let (Some(prev), true) = (
            self.previous_vp,
            self.tracked_only + 1 < self.params.detection_interval,
        ) else {
            return Ok(None);
        };
        if self.scored(LineHealth::Healthy).next().is_none() {
            return Ok(None);
        }
        self.params.validate()?;
        let edges = canny_sobel_with(gray, &self.params.canny, &mut self.scratch.0)?;
        let before = self.lines.clone();
        self.track(&edges)?;
        let mut lines: Vec<RoadLine> = self.scored(LineHealth::Healthy).collect();
        if lines.is_empty() {
            // Lost them all: this frame gets the full recognition on the lines it started
            // with, as with an interval of 1.
            self.lines = before;
            return Ok(None);
        }
        self.tracked_only += 1;
        // A side without a healthy line takes its best line still starting, the last
        // detection projected forward (as a full frame takes its best detection there).
        let (l, r) = pick_boundaries(&lines, prev.x);
        if l.is_none() || r.is_none() {
            let starting: Vec<RoadLine> = self.scored(LineHealth::Starting).collect();
            let (sl, sr) = pick_boundaries(&starting, prev.x);
            lines.extend(l.is_none().then_some(sl).flatten());
            lines.extend(r.is_none().then_some(sr).flatten());
        }
        let vp = refine_vanishing_point(&lines, prev.y).unwrap_or(prev);
        self.previous_vp = Some(vp);
        Ok(Some(assemble(
            Some(vp),
            lines,
            0,
            gray.dimensions(),
            &self.params.geometry,
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::edges::LineSegment;

    #[test]
    fn points_at_accepts_segments_that_end_at_the_vp() {
        let t = 6f32.to_radians().tan();
        let vp = Point2::new(118.0, 131.0);
        // A road edge running up to 6 px short of the VP: the vote ignores it (the VP is
        // within 10 % of its length past its end), the road lines must not.
        let edge = LineSegment::new(1.0, 202.0, 112.0, 133.0);
        assert!(points_at(&edge, vp, t));
        // Midpoint (56.5, 167.5), 71.5 px from the VP; the line misses it by 45 px.
        let off = LineSegment::new(1.0, 202.0, 112.0, 173.0);
        assert!(!points_at(&off, vp, t));
        // Within the cone: 71.5·tan 6° = 7.5 px; 5 px off passes, 10 px off does not.
        let mid = Point2::new(56.5, 167.5);
        let dir = (vp - mid).normalize();
        let n = nalgebra::Vector2::new(-dir.y, dir.x);
        for (k, want) in [(5.0, true), (10.0, false)] {
            let a = mid - 40.0 * dir + k * n;
            let b = mid + 40.0 * dir + k * n;
            let s = LineSegment::new(a.x, a.y, b.x, b.y);
            assert_eq!(points_at(&s, vp, t), want, "offset {k}");
        }
        // A zero-length segment points nowhere.
        assert!(!points_at(&LineSegment::new(5.0, 5.0, 5.0, 5.0), vp, t));
    }
}
