//! Road-line extraction, fitness and tracking on a Canny edge map (dissertation
//! 5.2.2.1).
//!
//! A road line is the least-squares line through edge pixels collected along the VP's
//! supporting Hough segments, grown from the longest segment. It is described by its crossings
//! with the horizon row, the horizon-support row (20 px below the horizon) and the image bottom
//! (or side). Its fitness is the share of the support→bottom stretch covered by edge runs of at
//! least five pixels. Tracking re-searches the support and bottom points ±10 px in 2-px steps.

use image::GrayImage;
use nalgebra::{Point2, Vector2};

use crate::edges::LineSegment;
use crate::numeric::round_i32;

mod fitness;
pub(crate) use fitness::HitMap;
pub use fitness::line_fitness;
use fitness::{Floor, fitness_above};

/// Parameters of road-line extraction, fitness and tracking (the Beobot 2.0 values for
/// 320×240, dissertation 5.2.2.1).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RoadLineParams {
    /// Horizon row (pixels). Default 130.
    pub horizon_y: f32,
    /// Horizon-support row (pixels). Default 150.
    pub support_y: f32,
    /// A segment is absorbed when all its edgels are within this distance of the seed line
    /// (pixels, the five-pixel rule). Default 5.
    pub absorb_dist: f32,
    /// Looser absorption distance, allowed with enough edgels on each side (pixels). Default 7.
    pub absorb_dist_loose: f32,
    /// Edgels needed on each side of the line for the loose rule. Default 2.
    pub absorb_min_each_side: usize,
    /// Minimum edgels supporting an extracted line (dissertation). Default 50.
    pub min_edgels: usize,
    /// Minimum fitness of an extracted line (dissertation 5.2.2.1). Default 0.5.
    pub min_fitness: f32,
    /// Lines whose support→bottom stretch is this long or shorter have fitness 0 (pixels).
    /// Default 50.
    pub min_line_length: f32,
    /// Shortest edge run counted in the fitness (pixels). Default 5.
    pub min_run: usize,
    /// Horizontal shift of the texture-rejection probes (pixels, `-1000..=1000`). Default 4.
    pub texture_shift: i32,
    /// Tracking search half-range for the support and bottom points (pixels,
    /// `0..=`[`MAX_TRACK_RANGE`]; the search has `(2·range/step + 1)²` candidates). Default 10.
    pub track_range: i32,
    /// Tracking search step (pixels, `0..=`[`MAX_TRACK_RANGE`]; 0 counts as 1). Default 2.
    pub track_step: i32,
    /// Segments below the VP whose direction is within this angle of the ray to the VP seed
    /// and grow the road lines (degrees, finite, in `(0, 20]`). Default 6, three times the
    /// vote's cone: dashed lane markings give short segments a few degrees off.
    pub support_gamma_deg: f32,
}

impl Default for RoadLineParams {
    fn default() -> Self {
        Self {
            horizon_y: 130.0,
            support_y: 150.0,
            absorb_dist: 5.0,
            absorb_dist_loose: 7.0,
            absorb_min_each_side: 2,
            min_edgels: 50,
            min_fitness: 0.5,
            min_line_length: 50.0,
            min_run: 5,
            texture_shift: 4,
            track_range: 10,
            track_step: 2,
            support_gamma_deg: 6.0,
        }
    }
}

/// Largest accepted [`RoadLineParams::track_range`] (and step), pixels. The road trackers
/// refuse larger values; [`track_line`] clamps to it.
pub const MAX_TRACK_RANGE: i32 = 100;

impl RoadLineParams {
    /// Checks every field against the range its doc states.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`](crate::VisionError::InvalidParameter) naming the first field out of range.
    pub fn validate(&self) -> Result<(), crate::VisionError> {
        use crate::numeric::in_range;
        in_range("horizon_y", self.horizon_y, f32::MIN, f32::MAX)?;
        in_range("support_y", self.support_y, f32::MIN, f32::MAX)?;
        in_range("absorb_dist", self.absorb_dist, 0.0, f32::MAX)?;
        in_range("absorb_dist_loose", self.absorb_dist_loose, 0.0, f32::MAX)?;
        in_range("min_fitness", self.min_fitness, f32::MIN, f32::MAX)?;
        in_range("min_line_length", self.min_line_length, f32::MIN, f32::MAX)?;
        if !(self.support_gamma_deg > 0.0 && self.support_gamma_deg <= 20.0) {
            return Err(crate::VisionError::InvalidParameter {
                name: "support_gamma_deg",
                reason: format!("must be in (0, 20], got {}", self.support_gamma_deg),
            });
        }
        let range = MAX_TRACK_RANGE;
        if !(0..=range).contains(&self.track_range) {
            return Err(crate::VisionError::InvalidParameter {
                name: "track_range",
                reason: format!("must be in 0..={range}, got {}", self.track_range),
            });
        }
        if !(0..=MAX_TRACK_RANGE).contains(&self.track_step) {
            return Err(crate::VisionError::InvalidParameter {
                name: "track_step",
                reason: format!("must be in 0..={range}, got {}", self.track_step),
            });
        }
        if !(-1000..=1000).contains(&self.texture_shift) {
            return Err(crate::VisionError::InvalidParameter {
                name: "texture_shift",
                reason: format!("must be in -1000..=1000, got {}", self.texture_shift),
            });
        }
        Ok(())
    }

    /// The defaults with the horizon and support rows scaled from 240 rows to `height`.
    #[must_use]
    pub fn for_size(_width: u32, height: u32) -> Self {
        let sy = height as f32 / 240.0;
        let d = Self::default();
        Self {
            horizon_y: d.horizon_y * sy,
            support_y: d.support_y * sy,
            min_line_length: d.min_line_length * sy,
            ..d
        }
    }
}

/// One road line (pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RoadLine {
    /// Crossing with the horizon row.
    pub horizon_point: Point2<f32>,
    /// Crossing with the horizon-support row.
    pub support_point: Point2<f32>,
    /// Crossing with the bottom row, or with the image side when that is off-screen.
    pub bottom_point: Point2<f32>,
    /// Line angle in [0, π) radians from +x towards +y.
    pub angle_rad: f32,
    /// Fitness in [0, 1] (share of the support→bottom stretch on edge runs).
    pub score: f32,
    /// Edge pixels that supported the fit (0 for a tracked line that was not refitted).
    pub edgels: usize,
}

impl RoadLine {
    /// Builds the line description from two points on the line; `None` for a horizontal line.
    #[must_use]
    pub fn through(
        a: Point2<f32>,
        b: Point2<f32>,
        width: u32,
        height: u32,
        params: &RoadLineParams,
    ) -> Option<Self> {
        let d = b - a;
        if !(d.y.abs() > 1e-3 && d.x.is_finite() && d.y.is_finite()) {
            return None;
        }
        let x_at = |y: f32| a.x + (y - a.y) * d.x / d.y;
        let bottom_y = height as f32 - 1.0;
        let w1 = width as f32 - 1.0;
        let xb = x_at(bottom_y);
        let bottom_point = if (0.0..=w1).contains(&xb) {
            Point2::new(xb, bottom_y)
        } else {
            let side = if xb < 0.0 { 0.0 } else { w1 };
            Point2::new(side, a.y + (side - a.x) * d.y / d.x)
        };
        let mut angle = d.y.atan2(d.x);
        if angle < 0.0 {
            angle += std::f32::consts::PI;
        }
        if angle >= std::f32::consts::PI {
            angle -= std::f32::consts::PI;
        }
        Some(Self {
            horizon_point: Point2::new(x_at(params.horizon_y), params.horizon_y),
            support_point: Point2::new(x_at(params.support_y), params.support_y),
            bottom_point,
            angle_rad: angle,
            score: 0.0,
            edgels: 0,
        })
    }
}

impl RoadLine {
    /// x of the line at row `y` (pixels, extrapolated beyond the image).
    #[must_use]
    pub fn x_at(&self, y: f32) -> f32 {
        let (a, b) = (self.horizon_point, self.support_point);
        a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y)
    }
}

fn is_edge(edges: &GrayImage, x: i32, y: i32) -> bool {
    x >= 0
        && y >= 0
        && (x as u32) < edges.width()
        && (y as u32) < edges.height()
        && edges.as_raw()[y as usize * edges.width() as usize + x as usize] != 0
}

/// Steps of the straight line from `a` to `b`: (n, dx, dy) with pixels at
/// round(a + i·(dx, dy)) for i in 0..=n.
fn line_steps(a: Point2<f32>, b: Point2<f32>) -> (i32, f32, f32) {
    let d = b - a;
    let n = d.x.abs().max(d.y.abs()).ceil().min(100_000.0) as i32;
    if n == 0 {
        (0, 0.0, 0.0)
    } else {
        (n, d.x / n as f32, d.y / n as f32)
    }
}

/// Integer pixels of the straight line from `a` to `b` (one per step of the major axis).
fn line_pixels(a: Point2<f32>, b: Point2<f32>, mut f: impl FnMut(i32, i32)) {
    let (n, sx, sy) = line_steps(a, b);
    for i in 0..=n {
        f(
            round_i32(a.x + sx * i as f32),
            round_i32(a.y + sy * i as f32),
        );
    }
}

/// Edge pixels along a segment, bridging one pixel across the line (a Canny edge may sit one
/// pixel off the integer Hough segment).
#[must_use]
pub fn edgels_along(edges: &GrayImage, segment: &LineSegment) -> Vec<(i32, i32)> {
    let d = segment.p1 - segment.p0;
    let x_major = d.x.abs() >= d.y.abs();
    let mut out = Vec::new();
    line_pixels(segment.p0, segment.p1, |x, y| {
        // Saturating: a segment far outside the image rounds to i32::MAX.
        let probes = if x_major {
            [(x, y), (x, y.saturating_sub(1)), (x, y.saturating_add(1))]
        } else {
            [(x, y), (x.saturating_sub(1), y), (x.saturating_add(1), y)]
        };
        if let Some(&p) = probes.iter().find(|&&(px, py)| is_edge(edges, px, py)) {
            out.push(p);
        }
    });
    out
}

/// Total-least-squares line (centroid, unit direction) through pixels; `None` for fewer than
/// two distinct points.
#[must_use]
pub fn fit_line(points: &[(i32, i32)]) -> Option<(Point2<f32>, Vector2<f32>)> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let (mut mx, mut my) = (0.0f64, 0.0f64);
    for &(x, y) in points {
        mx += f64::from(x);
        my += f64::from(y);
    }
    mx /= n;
    my /= n;
    let (mut sxx, mut sxy, mut syy) = (0.0f64, 0.0f64, 0.0f64);
    for &(x, y) in points {
        let (dx, dy) = (f64::from(x) - mx, f64::from(y) - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    if sxx + syy <= 0.0 {
        return None;
    }
    // Principal axis of the 2×2 scatter matrix.
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    Some((
        Point2::new(mx as f32, my as f32),
        Vector2::new(theta.cos() as f32, theta.sin() as f32),
    ))
}

/// Refits a line to the edge pixels within ±2 px of it between the support row and the bottom
/// point; returns the refitted line or `None` with too few pixels.
fn refit(edges: &GrayImage, line: &RoadLine, params: &RoadLineParams) -> Option<RoadLine> {
    let (a, b) = (line.support_point, line.bottom_point);
    let mut pts = Vec::new();
    line_pixels(a, b, |x, y| {
        for dx in [0, -1, 1, -2, 2] {
            if is_edge(edges, x.saturating_add(dx), y) {
                pts.push((x.saturating_add(dx), y));
                break;
            }
        }
    });
    if pts.len() < params.min_run * 2 {
        return None;
    }
    let (c, d) = fit_line(&pts)?;
    let mut out = RoadLine::through(c, c + d, edges.width(), edges.height(), params)?;
    out.edgels = pts.len();
    Some(out)
}

/// Road lines grown from the VP's supporting segments (dissertation 5.2.2.1): longest
/// segment first, absorbing segments whose edgels lie within 5 px of the seed line (or 7 px
/// with at least two on each side), least-squares refit after each absorption; a line is kept
/// with at least `min_edgels` edgels and fitness ≥ `min_fitness` (dissertation 5.2.2.1). Sorted by score,
/// best first.
#[must_use]
pub fn extract_road_lines(
    edges: &GrayImage,
    segments: &[LineSegment],
    params: &RoadLineParams,
) -> Vec<RoadLine> {
    let (w, h) = edges.dimensions();
    let mut order: Vec<usize> = (0..segments.len()).collect();
    order.sort_by(|&a, &b| segments[b].length().total_cmp(&segments[a].length()));
    let pixels: Vec<Vec<(i32, i32)>> = segments.iter().map(|s| edgels_along(edges, s)).collect();
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    for (oi, &seed) in order.iter().enumerate() {
        if used[seed] {
            continue;
        }
        used[seed] = true;
        let mut pts = pixels[seed].clone();
        let mut fit = fit_line(&pts).unwrap_or((
            segments[seed].p0,
            (segments[seed].p1 - segments[seed].p0).normalize(),
        ));
        if !(fit.1.x.is_finite() && fit.1.y.is_finite()) {
            continue;
        }
        for &other in &order[oi + 1..] {
            if used[other] || pixels[other].is_empty() {
                continue;
            }
            let normal = Vector2::new(-fit.1.y, fit.1.x);
            let d: Vec<f32> = pixels[other]
                .iter()
                .map(|&(x, y)| (Point2::new(x as f32, y as f32) - fit.0).dot(&normal))
                .collect();
            let tight = d.iter().all(|v| v.abs() <= params.absorb_dist);
            let loose = d.iter().all(|v| v.abs() <= params.absorb_dist_loose)
                && d.iter().filter(|v| **v > 0.0).count() >= params.absorb_min_each_side
                && d.iter().filter(|v| **v < 0.0).count() >= params.absorb_min_each_side;
            if tight || loose {
                used[other] = true;
                pts.extend_from_slice(&pixels[other]);
                if let Some(f) = fit_line(&pts) {
                    fit = f;
                }
            }
        }
        pts.sort_unstable();
        pts.dedup();
        if pts.len() < params.min_edgels {
            continue;
        }
        let Some(mut line) = RoadLine::through(fit.0, fit.0 + fit.1, w, h, params) else {
            continue;
        };
        line.edgels = pts.len();
        line.score = line_fitness(edges, line.support_point, line.bottom_point, params);
        if line.score >= params.min_fitness {
            lines.push(line);
        }
    }
    lines.sort_by(|a, b| b.score.total_cmp(&a.score));
    lines
}

/// One tracking step (dissertation 5.2.2.1): every shift of the support and bottom points
/// by −range..=+range px in `track_step` steps along x (11×11 candidates by default); the best
/// fitness wins and the line is refitted to the edge pixels near it. The score is the best
/// fitness (0 if the line was lost). `track_range` and `track_step` are clamped to
/// [`MAX_TRACK_RANGE`].
#[must_use]
pub fn track_line(edges: &GrayImage, line: &RoadLine, params: &RoadLineParams) -> RoadLine {
    track_line_on(
        edges,
        &HitMap::new(edges),
        &search_order(params),
        line,
        params,
    )
}

/// The tracker's candidate shifts (ds, db, raster position), every shift of
/// −range..=range in `track_step` steps except (0, 0), nearest first.
pub(crate) fn search_order(params: &RoadLineParams) -> Vec<(i32, i32, usize)> {
    // Clamped: unchecked parameters must not make the search quadratic in i32::MAX.
    let range = params.track_range.clamp(0, MAX_TRACK_RANGE);
    let step = params.track_step.clamp(1, MAX_TRACK_RANGE) as usize;
    let mut order: Vec<(i32, i32, usize)> = (-range..=range)
        .step_by(step)
        .flat_map(|ds| (-range..=range).step_by(step).map(move |db| (ds, db)))
        .enumerate()
        .filter(|&(_, (ds, db))| (ds, db) != (0, 0))
        .map(|(r, (ds, db))| (ds, db, r))
        .collect();
    order.sort_by_key(|&(ds, db, _)| ds * ds + db * db);
    order
}

/// [`track_line`] with the frame's [`HitMap`] and the [`search_order`] built once by the
/// caller.
pub(crate) fn track_line_on(
    edges: &GrayImage,
    map: &HitMap,
    order: &[(i32, i32, usize)],
    line: &RoadLine,
    params: &RoadLineParams,
) -> RoadLine {
    let (w, h) = edges.dimensions();
    let mut buf = Vec::new();
    let f0 = fitness_above(
        map,
        line.support_point,
        line.bottom_point,
        params,
        Floor::NONE,
        &mut buf,
    );
    // The result is the raster-order search's: the best score, ties to the unshifted line,
    // then to the earlier raster position. Candidates are visited nearest first, so a good
    // floor is found early and most walks stop after a few pixels.
    // (score, ds, db, raster position + 1; 0 for the unshifted line).
    let mut best = (f0, 0, 0, 0usize);
    let on_side = line.bottom_point.y < h as f32 - 1.5;
    // The candidate's end points: the support point moves along x, a bottom point on the
    // image side along the side.
    let shifted = |ds: i32, db: i32| {
        let s = line.support_point + Vector2::new(ds as f32, 0.0);
        let b = if on_side {
            line.bottom_point + Vector2::new(0.0, db as f32)
        } else {
            line.bottom_point + Vector2::new(db as f32, 0.0)
        };
        (s, b)
    };
    for &(ds, db, r) in order {
        let (s, b) = shifted(ds, db);
        let floor = Floor {
            value: best.0,
            tie: r + 1 < best.3,
            from_b: db.abs() > ds.abs(),
        };
        let f = fitness_above(map, s, b, params, floor, &mut buf);
        if f > best.0 || (floor.tie && f == best.0 && f > 0.0) {
            best = (f, ds, db, r + 1);
        }
    }
    let (s, b) = shifted(best.1, best.2);
    let mut moved = RoadLine::through(s, b, w, h, params).unwrap_or(*line);
    moved.edgels = 0;
    if best.0 > 0.0
        && let Some(r) = refit(edges, &moved, params)
    {
        let f = fitness_above(
            map,
            r.support_point,
            r.bottom_point,
            params,
            Floor::NONE,
            &mut buf,
        );
        if f >= best.0 {
            return RoadLine { score: f, ..r };
        }
    }
    moved.score = best.0;
    moved
}

/// Forward projection (dissertation 5.2.2.1): runs [`track_line`] on each line over every
/// edge map received while the full recognizer was busy, oldest first.
#[must_use]
pub fn forward_project(
    lines: &[RoadLine],
    edge_maps: &[GrayImage],
    params: &RoadLineParams,
) -> Vec<RoadLine> {
    let mut out = lines.to_vec();
    let order = search_order(params);
    for e in edge_maps {
        let map = HitMap::new(e);
        for l in &mut out {
            *l = track_line_on(e, &map, &order, l, params);
        }
    }
    out
}

/// VP refinement (dissertation 5.2.2.1): score-weighted mean of the lines' horizon-point x,
/// on the horizon row; `None` without lines of positive score.
#[must_use]
pub fn refine_vanishing_point(lines: &[RoadLine], horizon_y: f32) -> Option<Point2<f32>> {
    let (mut sw, mut sx) = (0.0f32, 0.0f32);
    for l in lines {
        if l.score > 0.0 && l.horizon_point.x.is_finite() {
            sw += l.score;
            sx += l.score * l.horizon_point.x;
        }
    }
    (sw > 0.0).then(|| Point2::new(sx / sw, horizon_y))
}

/// The left and right road boundaries among `lines`: the best-scoring line whose bottom point
/// lies left (right) of the VP's x.
#[must_use]
pub fn pick_boundaries(lines: &[RoadLine], vp_x: f32) -> (Option<RoadLine>, Option<RoadLine>) {
    let best = |left: bool| {
        lines
            .iter()
            .filter(|l| (l.bottom_point.x < vp_x) == left && l.score > 0.0)
            .max_by(|a, b| a.score.total_cmp(&b.score))
            .copied()
    };
    (best(true), best(false))
}

#[cfg(test)]
mod tests {
    use super::*;

    use image::Luma;

    fn draw(e: &mut GrayImage, a: (f32, f32), b: (f32, f32)) {
        line_pixels(Point2::new(a.0, a.1), Point2::new(b.0, b.1), |x, y| {
            if x >= 0 && y >= 0 && (x as u32) < e.width() && (y as u32) < e.height() {
                e.put_pixel(x as u32, y as u32, Luma([255]));
            }
        });
    }

    #[test]
    fn line_description_hand_values() {
        let p = RoadLineParams::default();
        // Line through (160,130) and (60,230): slope −1.
        let l = RoadLine::through(
            Point2::new(160.0, 130.0),
            Point2::new(60.0, 230.0),
            320,
            240,
            &p,
        )
        .unwrap();
        assert_eq!(l.horizon_point, Point2::new(160.0, 130.0));
        assert_eq!(l.support_point, Point2::new(140.0, 150.0));
        assert_eq!(l.bottom_point, Point2::new(51.0, 239.0));
        assert!((l.angle_rad - 3.0 * std::f32::consts::FRAC_PI_4).abs() < 1e-6);
        // Shallow line leaving through the left side: x = 0 at y = 130 + 160·0.25 = 170.
        let s = RoadLine::through(
            Point2::new(160.0, 130.0),
            Point2::new(0.0, 170.0),
            320,
            240,
            &p,
        )
        .unwrap();
        assert_eq!(s.bottom_point, Point2::new(0.0, 170.0));
        assert!(
            RoadLine::through(Point2::new(0.0, 5.0), Point2::new(9.0, 5.0), 320, 240, &p).is_none()
        );
    }

    #[test]
    fn fitness_runs_and_texture() {
        let p = RoadLineParams::default();
        let mut e = GrayImage::new(320, 240);
        // 90 rows 150..=239; edge on rows 150..195 (46) and 200..203 (a 4-run, not counted).
        for y in (150..196).chain(200..204) {
            e.put_pixel(100, y, Luma([255]));
        }
        let f = line_fitness(&e, Point2::new(100.0, 150.0), Point2::new(100.0, 239.0), &p);
        assert!((f - 46.0 / 90.0).abs() < 1e-6);
        // Texture at ±4 px kills it.
        for y in 150..240 {
            e.put_pixel(96, y, Luma([255]));
        }
        assert_eq!(
            line_fitness(&e, Point2::new(100.0, 150.0), Point2::new(100.0, 239.0), &p),
            0.0
        );
        // Too short.
        assert_eq!(
            line_fitness(&e, Point2::new(100.0, 200.0), Point2::new(100.0, 239.0), &p),
            0.0
        );
    }

    #[test]
    fn extraction_merges_collinear_segments_and_tracking_follows_a_shift() {
        let p = RoadLineParams::default();
        let mut e = GrayImage::new(320, 240);
        draw(&mut e, (140.0, 150.0), (51.0, 239.0));
        let segs = [
            LineSegment::new(140.0, 150.0, 100.0, 190.0),
            LineSegment::new(99.0, 191.0, 51.0, 239.0),
        ];
        let lines = extract_road_lines(&e, &segs, &p);
        assert_eq!(lines.len(), 1);
        let l = lines[0];
        assert!((l.horizon_point.x - 160.0).abs() < 0.5, "{l:?}");
        assert!((l.bottom_point.x - 51.0).abs() < 0.5);
        assert_eq!(l.edgels, 90);
        assert_eq!(l.score, 1.0);
        // Shift the edge 6 px right: the tracker follows.
        let mut e2 = GrayImage::new(320, 240);
        draw(&mut e2, (146.0, 150.0), (57.0, 239.0));
        let t = track_line(&e2, &l, &p);
        assert_eq!(t.score, 1.0);
        assert!((t.bottom_point.x - 57.0).abs() < 0.5 && (t.support_point.x - 146.0).abs() < 0.5);
        let fp = forward_project(&[l], &[e2.clone(), e2], &p);
        assert!((fp[0].bottom_point.x - 57.0).abs() < 0.5);
    }

    #[test]
    fn refinement_and_boundaries() {
        let p = RoadLineParams::default();
        let mut a = RoadLine::through(
            Point2::new(150.0, 130.0),
            Point2::new(50.0, 239.0),
            320,
            240,
            &p,
        )
        .unwrap();
        let mut b = RoadLine::through(
            Point2::new(180.0, 130.0),
            Point2::new(300.0, 239.0),
            320,
            240,
            &p,
        )
        .unwrap();
        a.score = 1.0;
        b.score = 0.5;
        let vp = refine_vanishing_point(&[a, b], 130.0).unwrap();
        assert!((vp.x - 160.0).abs() < 1e-4);
        let (l, r) = pick_boundaries(&[a, b], vp.x);
        assert_eq!(l.unwrap().bottom_point.x, 50.0);
        assert_eq!(r.unwrap().bottom_point.x, 300.0);
        assert_eq!(refine_vanishing_point(&[], 130.0), None);
    }

    #[test]
    fn fit_line_exact() {
        let (c, d) = fit_line(&[(0, 0), (1, 1), (2, 2), (3, 3)]).unwrap();
        assert_eq!(c, Point2::new(1.5, 1.5));
        assert!((d.x.abs() - d.y.abs()).abs() < 1e-6);
        assert!(fit_line(&[(1, 1)]).is_none());
    }
}
