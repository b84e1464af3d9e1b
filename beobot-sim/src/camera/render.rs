//! The renderer, the camera sensor of the episode runner and the conversion of the road
//! recognizer's estimate into the navigator's road observation.

use beobot_nav::navigator::RoadObservation;
use beobot_vision::road::{Camera, RoadEstimate, RoadEstimator, RoadMethod};
use image::{Rgb, RgbImage};
use nalgebra::{Isometry2, Point2, Vector2};
use rand::rngs::StdRng;
use rand::{Rng, RngExt, SeedableRng};

use super::RenderParams;
use crate::SimError;
use crate::geometry::PEDESTRIAN_RADIUS_M;
use crate::world::{Obstacle, World};

impl RenderParams {
    /// The same camera as beobot-vision describes it, for the road estimator: focal length,
    /// principal point at the image center (pixel centers on integers), height.
    ///
    /// # Errors
    /// As [`RenderParams::validate`].
    pub fn camera(&self) -> Result<Camera, SimError> {
        self.validate()?;
        Camera::from_hfov(self.width, self.height, self.hfov_deg, self.height_m).map_err(|_| {
            SimError::InvalidParameter {
                name: "camera",
                reason: "not a valid pinhole camera",
            }
        })
    }
}

/// The camera of the episode runner: renders the view each step and runs the beobot-vision
/// Hough road recognizer (dissertation 5.2.2.1) on it, stepped as a sequence (its line
/// tracker and VP prior carry over between frames), and converts the estimate with
/// [`road_observation`]. A frame on which the tracked recognizer gives no road is estimated
/// again by a freshly started one (its full detection pipeline alone), because the tracker
/// does not recover by itself from a lost boundary.
#[derive(Debug)]
pub struct CameraSensor {
    params: RenderParams,
    camera: Camera,
    estimator: RoadEstimator,
    rng: StdRng,
    last: Option<RoadEstimate>,
    restarts: u64,
}

impl CameraSensor {
    /// A sensor for `params`, its image noise drawn from `seed`.
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] for parameters out of range.
    pub fn new(params: RenderParams, seed: u64) -> Result<Self, SimError> {
        let camera = params.camera()?;
        let estimator = RoadEstimator::new(RoadMethod::Hough, camera)
            .map_err(|e| SimError::Camera(e.to_string()))?;
        Ok(Self {
            params,
            camera,
            estimator,
            rng: StdRng::seed_from_u64(seed),
            last: None,
            restarts: 0,
        })
    }

    /// Renders the view from `pose` among `pedestrians`, estimates the road on it and
    /// returns the road observation (`None`: no estimate this frame).
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] for a non-finite pose; [`SimError::Camera`] if the
    /// recognizer fails on the frame (not expected).
    pub fn observe(
        &mut self,
        world: &World,
        pose: &Isometry2<f32>,
        pedestrians: &[Point2<f32>],
    ) -> Result<Option<RoadObservation>, SimError> {
        let frame = render_view(world, pose, pedestrians, &self.params, &mut self.rng)?;
        let fail = |e: beobot_vision::VisionError| SimError::Camera(e.to_string());
        let mut e = self.estimator.step(&frame).map_err(fail)?;
        let mut obs = road_observation(&e, &self.camera, self.params.forward_m);
        if obs.is_none() {
            // The tracked lines lost the road (a boundary leaving through the image side is
            // dropped after a few frames and the VP prior then holds the wrong place): start
            // the recognizer afresh on the same frame, its full detection alone.
            self.estimator.reset();
            self.restarts += 1;
            e = self.estimator.step(&frame).map_err(fail)?;
            obs = road_observation(&e, &self.camera, self.params.forward_m);
        }
        self.last = Some(e);
        Ok(obs)
    }

    /// The last frame's road estimate.
    #[must_use]
    pub fn last_estimate(&self) -> Option<&RoadEstimate> {
        self.last.as_ref()
    }

    /// How many frames the recognizer was restarted on because its tracked lines gave no
    /// road.
    #[must_use]
    pub fn restarts(&self) -> u64 {
        self.restarts
    }

    /// Forgets the tracked road lines (after the robot was moved by an operator).
    pub fn reset(&mut self) {
        self.estimator.reset();
        self.last = None;
    }
}

/// The navigator's road observation from a road estimate of a level camera `forward_m` in
/// front of the robot's center: the heading is the estimate's (VP direction, counter-clockwise
/// positive); the lateral offset, which the estimator gives on the ground at its center row
/// `d = f·h / (y_center − y_vp)` meters ahead along the optical axis, is carried back to the
/// robot along the road: with the road at angle θ to the camera axis, the camera's offset
/// from the center line is `o = r·cos θ + d·sin θ` for the reported `r`, and the robot's
/// `o + forward_m · sin θ`. `None` when the estimate lacks the VP or the road center (a
/// drop-out, as the abstract sensor has).
#[must_use]
pub fn road_observation(
    e: &RoadEstimate,
    camera: &Camera,
    forward_m: f32,
) -> Option<RoadObservation> {
    let heading = e.heading_deg?.to_radians();
    let r = e.lateral_offset_m?;
    let vp = e.vp?;
    let dy = e.center_y - vp.y;
    if !(dy > 0.5 && heading.is_finite() && r.is_finite()) {
        return None;
    }
    let d = camera.focal_px * camera.height_m / dy;
    let lateral = r * heading.cos() + (d + forward_m) * heading.sin();
    lateral.is_finite().then_some(RoadObservation {
        heading_rad: heading,
        lateral_m: lateral,
    })
}

const SKY_TOP: [f32; 3] = [110.0, 150.0, 210.0];
const SKY_HORIZON: [f32; 3] = [200.0, 215.0, 230.0];
const GRASS: [f32; 3] = [62.0, 100.0, 46.0];
const ROAD: [f32; 3] = [152.0, 150.0, 146.0];
const WALL: [f32; 3] = [124.0, 92.0, 76.0];
const OBSTACLE: [f32; 3] = [96.0, 70.0, 48.0];
const HAZE: [f32; 3] = [170.0, 175.0, 170.0];
/// Share of the grass color in an open area's road surface.
const OPEN_BLEND: f32 = 0.55;

/// A corridor's paved road as the renderer paints it: from `a` along `u`, `len` long, `half`
/// wide on each side of its center line.
struct Strip {
    a: Point2<f32>,
    u: Vector2<f32>,
    len: f32,
    half: f32,
    open: bool,
}

/// A vertical surface hit by a column's ray: forward depth, height, color.
#[derive(Clone, Copy)]
struct Hit {
    depth: f32,
    height: f32,
    color: [f32; 3],
}

/// Renders the view from the robot at `pose` (map frame, the robot's center and heading)
/// among `pedestrians` (their centers).
///
/// # Errors
/// [`SimError::InvalidParameter`] for parameters out of range ([`RenderParams::validate`])
/// or a pose that is not finite.
pub fn render_view<R: Rng + ?Sized>(
    world: &World,
    pose: &Isometry2<f32>,
    pedestrians: &[Point2<f32>],
    params: &RenderParams,
    rng: &mut R,
) -> Result<RgbImage, SimError> {
    params.validate()?;
    let t = pose.translation.vector;
    let yaw = pose.rotation.angle();
    if !(t.x.is_finite() && t.y.is_finite() && yaw.is_finite()) {
        return Err(SimError::InvalidParameter {
            name: "pose",
            reason: "must be finite",
        });
    }
    let brightness = 1.0 + params.brightness_jitter * (2.0 * rng.random::<f32>() - 1.0);
    let frame_seed: u64 = rng.random();

    let (w, h) = (params.width, params.height);
    let f = params.focal_px();
    let (cx, cy) = ((w as f32 - 1.0) * 0.5, (h as f32 - 1.0) * 0.5);
    let forward = Vector2::new(yaw.cos(), yaw.sin());
    let left = Vector2::new(-forward.y, forward.x);
    let cam = Point2::from(t) + forward * params.forward_m;
    let range = params.max_range_m;
    let near = |p: Point2<f32>, r: f32| (p - cam).norm() <= range + r;

    let nodes = world.map.nodes();
    let strips: Vec<Strip> = world
        .corridors
        .iter()
        .filter_map(|c| {
            let e = world.map.edges().get(c.edge)?;
            let (a, b) = (nodes[e.from], nodes[e.to]);
            let len = (b - a).norm();
            if len <= 0.0 {
                return None;
            }
            let u = (b - a) / len;
            let half = c.width_m / 2.0;
            let strip = Strip {
                a: a - u * half,
                u,
                len: len + 2.0 * half,
                half: (half - params.verge_m).max(0.25 * half),
                open: c.open,
            };
            // Drop the strips wholly out of range: the nearest point of their center line.
            let s = (cam - strip.a).dot(&u).clamp(0.0, strip.len);
            near(strip.a + u * s, half).then_some(strip)
        })
        .collect();
    let walls: Vec<(usize, [Point2<f32>; 2])> = world
        .walls
        .iter()
        .enumerate()
        .flat_map(|(i, line)| line.windows(2).map(move |p| (i, [p[0], p[1]])))
        .filter(|(_, [a, b])| {
            let ab = b - a;
            let l2 = ab.norm_squared();
            let s = if l2 > 0.0 {
                ((cam - a).dot(&ab) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            near(a + ab * s, 0.0)
        })
        .collect();
    let obstacles: Vec<&Obstacle> = world
        .obstacles
        .iter()
        .filter(|o| match o {
            Obstacle::Circle { center, radius_m } => near(*center, *radius_m),
            Obstacle::Box {
                center,
                half_extents_m,
                ..
            } => near(*center, half_extents_m[0].hypot(half_extents_m[1])),
        })
        .collect();
    let peds: Vec<(usize, Point2<f32>)> = pedestrians
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, p)| p.x.is_finite() && p.y.is_finite() && near(*p, PEDESTRIAN_RADIUS_M))
        .collect();

    let mut img = RgbImage::new(w, h);
    let mut hits: Vec<Hit> = Vec::new();
    for x in 0..w {
        // The ray through column x, scaled so that its parameter is the forward depth.
        let d = forward + left * ((cx - x as f32) / f);
        hits.clear();
        let mut wall: Option<Hit> = None;
        for (i, seg) in &walls {
            if let Some((depth, normal)) = ray_segment(cam, d, seg[0], seg[1])
                && depth <= range
                && wall.is_none_or(|h| depth < h.depth)
            {
                let tone = 0.85 + 0.15 * hash01(*i as u64, 17);
                wall = Some(Hit {
                    depth,
                    height: params.wall_height_m,
                    color: scale(WALL, tone * lambert(normal)),
                });
            }
        }
        let limit = wall.map_or(range, |h| h.depth);
        for o in &obstacles {
            let hit = match o {
                Obstacle::Circle { center, radius_m } => ray_circle(cam, d, *center, *radius_m),
                Obstacle::Box {
                    center,
                    half_extents_m,
                    angle_rad,
                } => ray_box(cam, d, *center, *half_extents_m, *angle_rad),
            };
            if let Some((depth, normal)) = hit
                && depth < limit
            {
                hits.push(Hit {
                    depth,
                    height: params.obstacle_height_m,
                    color: scale(OBSTACLE, lambert(normal)),
                });
            }
        }
        for (i, p) in &peds {
            if let Some((depth, normal)) = ray_circle(cam, d, *p, PEDESTRIAN_RADIUS_M)
                && depth < limit
            {
                hits.push(Hit {
                    depth,
                    height: params.pedestrian_height_m,
                    color: scale(person_color(*i), lambert(normal)),
                });
            }
        }
        hits.extend(wall);
        hits.sort_by(|a, b| b.depth.total_cmp(&a.depth));

        for y in 0..h {
            let dy = y as f32 - cy;
            let mut c = if dy > 0.0 {
                let depth = f * params.height_m / dy;
                if depth > range {
                    HAZE
                } else {
                    let g = cam + d * depth;
                    let mut c = ground_color(&strips, g);
                    let tex = params.texture * (2.0 * texture(g) - 1.0);
                    c = [c[0] + tex, c[1] + tex, c[2] + tex];
                    // Distant ground fades into the haze.
                    mix(c, HAZE, (depth / range).powi(2))
                }
            } else {
                let s = (-dy / cy.max(1.0)).clamp(0.0, 1.0);
                mix(SKY_HORIZON, SKY_TOP, s)
            };
            // The ground at this row lies at `f·height/dy` forward; a surface covers the
            // row when it is nearer and spans it.
            for hit in &hits {
                let top = cy - f * (hit.height - params.height_m) / hit.depth;
                let bottom = cy + f * params.height_m / hit.depth;
                if (y as f32) >= top && (y as f32) <= bottom {
                    c = mix(hit.color, HAZE, (hit.depth / range).powi(2));
                }
            }
            let n = params.noise * 3f32.sqrt() * (2.0 * hash01(frame_seed, pixel_key(x, y)) - 1.0);
            let px = |v: f32| (v * brightness + n).round().clamp(0.0, 255.0) as u8;
            img.put_pixel(x, y, Rgb([px(c[0]), px(c[1]), px(c[2])]));
        }
    }
    Ok(img)
}

/// The ground's color at map point `g`: road on a walled corridor, road blended towards
/// grass on an open one, grass elsewhere.
fn ground_color(strips: &[Strip], g: Point2<f32>) -> [f32; 3] {
    let mut open = false;
    for s in strips {
        let q = g - s.a;
        let along = q.dot(&s.u);
        if !(0.0..=s.len).contains(&along) {
            continue;
        }
        let across = (s.u.x * q.y - s.u.y * q.x).abs();
        if across > s.half {
            continue;
        }
        if !s.open {
            return ROAD;
        }
        open = true;
    }
    if open {
        mix(ROAD, GRASS, OPEN_BLEND)
    } else {
        GRASS
    }
}

/// Forward depth `t` and unit normal where the ray `o + t·d` first meets segment `a b`.
fn ray_segment(
    o: Point2<f32>,
    d: Vector2<f32>,
    a: Point2<f32>,
    b: Point2<f32>,
) -> Option<(f32, Vector2<f32>)> {
    let e = b - a;
    let denom = d.x * e.y - d.y * e.x;
    if denom.abs() < 1e-9 {
        return None;
    }
    let q = a - o;
    let t = (q.x * e.y - q.y * e.x) / denom;
    let s = (q.x * d.y - q.y * d.x) / denom;
    if t > 1e-3 && (0.0..=1.0).contains(&s) {
        let n = Vector2::new(-e.y, e.x).try_normalize(1e-12)?;
        Some((t, n))
    } else {
        None
    }
}

/// Forward depth and outward normal where the ray `o + t·d` enters the circle.
fn ray_circle(
    o: Point2<f32>,
    d: Vector2<f32>,
    c: Point2<f32>,
    r: f32,
) -> Option<(f32, Vector2<f32>)> {
    let q = o - c;
    let (a, b, cc) = (d.norm_squared(), 2.0 * q.dot(&d), q.norm_squared() - r * r);
    let disc = b * b - 4.0 * a * cc;
    if disc < 0.0 || a <= 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / (2.0 * a);
    if t <= 1e-3 {
        return None;
    }
    let n = (o + d * t - c).try_normalize(1e-12)?;
    Some((t, n))
}

/// Forward depth and normal of the ray's first hit on a rotated rectangle's sides.
fn ray_box(
    o: Point2<f32>,
    d: Vector2<f32>,
    c: Point2<f32>,
    half: [f32; 2],
    angle: f32,
) -> Option<(f32, Vector2<f32>)> {
    let (u, v) = (
        Vector2::new(angle.cos(), angle.sin()),
        Vector2::new(-angle.sin(), angle.cos()),
    );
    let corners = [
        c + u * half[0] + v * half[1],
        c - u * half[0] + v * half[1],
        c - u * half[0] - v * half[1],
        c + u * half[0] - v * half[1],
    ];
    (0..4)
        .filter_map(|i| ray_segment(o, d, corners[i], corners[(i + 1) % 4]))
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// Diffuse shading of a vertical face by its normal, for a sun low in the south-west; both
/// faces of a thin wall get the same light.
fn lambert(n: Vector2<f32>) -> f32 {
    let sun = Vector2::new(-0.6f32, -0.8);
    0.7 + 0.3 * n.dot(&sun).abs()
}

fn person_color(i: usize) -> [f32; 3] {
    let k = i as u64;
    [
        40.0 + 160.0 * hash01(k, 1),
        40.0 + 160.0 * hash01(k, 2),
        40.0 + 160.0 * hash01(k, 3),
    ]
}

/// The ground texture at a map point, in [0, 1]: a value per 25 cm cell.
fn texture(g: Point2<f32>) -> f32 {
    let (i, j) = ((g.x * 4.0).floor() as i64, (g.y * 4.0).floor() as i64);
    hash01(i as u64, j as u64)
}

fn pixel_key(x: u32, y: u32) -> u64 {
    (u64::from(x) << 32) | u64::from(y)
}

/// A hash of two words to [0, 1) (SplitMix64's finalizer).
fn hash01(a: u64, b: u64) -> f32 {
    let mut z = a
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(b.wrapping_mul(0xBF58_476D_1CE4_E5B9))
        .wrapping_add(0x94D0_49BB_1331_11EB);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 40) as f32 / (1u64 << 24) as f32
}

fn mix(a: [f32; 3], b: [f32; 3], s: f32) -> [f32; 3] {
    let s = s.clamp(0.0, 1.0);
    [
        a[0] + (b[0] - a[0]) * s,
        a[1] + (b[1] - a[1]) * s,
        a[2] + (b[2] - a[2]) * s,
    ]
}

fn scale(c: [f32; 3], s: f32) -> [f32; 3] {
    [c[0] * s, c[1] * s, c[2] * s]
}
