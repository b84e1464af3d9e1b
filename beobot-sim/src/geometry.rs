//! The world's solid geometry with parry2d: laser ray casts and footprint collision checks
//! against walls, static obstacles and pedestrians; and a hand-written grid ray tracer that the
//! benchmarks compare parry2d's bounding-volume-hierarchy casts against.
//!
//! Walls and obstacle outlines go into one parry2d [`Polyline`] (its BVH answers a ray in
//! logarithmic time); circles are outlined by 32-gons for the rays (at most 0.5 % short of the
//! true radius) and tested exactly for collisions; pedestrians are parry2d [`Ball`]s.
//!
//! ```
//! use beobot_sim::geometry::Scene;
//! use beobot_sim::world::Obstacle;
//! use nalgebra::Point2;
//!
//! // A wall along x = 5 and a 1 m box at (0, 3).
//! let wall = vec![Point2::new(5.0, -10.0), Point2::new(5.0, 10.0)];
//! let boxes = [Obstacle::Box {
//!     center: Point2::new(0.0, 3.0),
//!     half_extents_m: [0.5, 0.5],
//!     angle_rad: 0.0,
//! }];
//! let scene = Scene::from_parts(&[wall], &boxes);
//! let ahead = scene.cast(Point2::origin(), 0.0, 30.0).unwrap();
//! assert!((ahead - 5.0).abs() < 1e-4);
//! let left = scene.cast(Point2::origin(), std::f32::consts::FRAC_PI_2, 30.0).unwrap();
//! assert!((left - 2.5).abs() < 1e-4, "the box's near face");
//! assert_eq!(scene.cast(Point2::origin(), std::f32::consts::PI, 30.0), None);
//! ```

use nalgebra::{Isometry2, Point2, Vector2};
use parry2d::math::{Pose2, Vec2};
use parry2d::query::{Ray, RayCast, intersection_test};
use parry2d::shape::{Ball, Cuboid, Polyline};

use crate::world::{Obstacle, World};

/// Radius of a simulated pedestrian, meters (shoulder half-width).
pub const PEDESTRIAN_RADIUS_M: f32 = 0.25;
/// Sides of the polygon that outlines a circular obstacle for ray casts.
const CIRCLE_SIDES: usize = 32;

/// What a footprint touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Contact {
    /// A wall or building face.
    Wall,
    /// A static obstacle.
    Obstacle,
    /// A pedestrian (index into the crowd).
    Pedestrian(usize),
}

/// The static geometry of a world.
#[derive(Debug, Clone)]
pub struct Scene {
    polyline: Option<Polyline>,
    /// Every segment of the polyline (walls and obstacle outlines), for [`Scene::near`].
    segments: Vec<[Point2<f32>; 2]>,
    /// Wall segments only (for the "never through a wall" check).
    wall_segments: Vec<[Point2<f32>; 2]>,
    obstacles: Vec<Obstacle>,
}

fn v(p: Point2<f32>) -> Vec2 {
    Vec2::new(p.x, p.y)
}

fn pose(iso: &Isometry2<f32>) -> Pose2 {
    Pose2::new(
        Vec2::new(iso.translation.x, iso.translation.y),
        iso.rotation.angle(),
    )
}

impl Scene {
    /// Builds the scene of a (validated) world.
    #[must_use]
    pub fn new(world: &World) -> Self {
        Self::from_parts(&world.walls, &world.obstacles)
    }

    /// Builds a scene from wall polylines and obstacles.
    #[must_use]
    pub fn from_parts(walls: &[Vec<Point2<f32>>], obstacles: &[Obstacle]) -> Self {
        let mut verts: Vec<Vec2> = Vec::new();
        let mut idx: Vec<[u32; 2]> = Vec::new();
        let mut wall_segments = Vec::new();
        let mut add_loop = |pts: &[Point2<f32>], closed: bool, verts: &mut Vec<Vec2>| {
            let base = verts.len() as u32;
            verts.extend(pts.iter().map(|p| v(*p)));
            let n = pts.len() as u32;
            for i in 0..n - 1 {
                idx.push([base + i, base + i + 1]);
            }
            if closed {
                idx.push([base + n - 1, base]);
            }
        };
        for w in walls {
            add_loop(w, false, &mut verts);
            wall_segments.extend(w.windows(2).map(|s| [s[0], s[1]]));
        }
        for o in obstacles {
            add_loop(&outline(o), true, &mut verts);
        }
        let segments = idx
            .iter()
            .map(|[a, b]| {
                let (a, b) = (verts[*a as usize], verts[*b as usize]);
                [Point2::new(a.x, a.y), Point2::new(b.x, b.y)]
            })
            .collect();
        let polyline = (!idx.is_empty()).then(|| Polyline::new(verts, Some(idx)));
        Self {
            polyline,
            segments,
            wall_segments,
            obstacles: obstacles.to_vec(),
        }
    }

    /// The part of the scene within `radius_m` of `center`: every wall and outline segment
    /// that comes that close, and the obstacles whose outline does. A ray of length `r` cast
    /// from a point within `radius_m - r` of `center` hits the same first surface in both
    /// scenes, and the smaller hierarchy answers it several times faster (the episode runner
    /// keeps one around the robot for the laser and rebuilds it every few meters).
    #[must_use]
    pub fn near(&self, center: Point2<f32>, radius_m: f32) -> Self {
        let keep = |s: &[Point2<f32>; 2]| seg_distance(center, s[0], s[1]) <= radius_m;
        let mut verts: Vec<Vec2> = Vec::new();
        let mut idx: Vec<[u32; 2]> = Vec::new();
        let mut segments = Vec::new();
        for s in self.segments.iter().filter(|s| keep(s)) {
            let base = verts.len() as u32;
            verts.push(v(s[0]));
            verts.push(v(s[1]));
            idx.push([base, base + 1]);
            segments.push(*s);
        }
        let polyline = (!idx.is_empty()).then(|| Polyline::new(verts, Some(idx)));
        Self {
            polyline,
            segments,
            wall_segments: self
                .wall_segments
                .iter()
                .filter(|s| keep(s))
                .copied()
                .collect(),
            obstacles: self
                .obstacles
                .iter()
                .filter(|o| {
                    let ring = outline(o);
                    (0..ring.len()).any(|k| {
                        let s = [ring[k], ring[(k + 1) % ring.len()]];
                        seg_distance(center, s[0], s[1]) <= radius_m + 0.01 * radius_m.max(1.0)
                    })
                })
                .cloned()
                .collect(),
        }
    }

    /// Distance along the ray from `origin` in direction `angle` to the first static surface,
    /// if one lies within `max_m`.
    #[must_use]
    pub fn cast(&self, origin: Point2<f32>, angle: f32, max_m: f32) -> Option<f32> {
        let pl = self.polyline.as_ref()?;
        let ray = Ray::new(v(origin), Vec2::new(angle.cos(), angle.sin()));
        pl.cast_local_ray(&ray, max_m, true)
    }

    /// The first surface — static or one of the pedestrians at `peds` — along each beam of a
    /// scan from `sensor` (world pose), beams at `angles` (sensor frame); `f32::INFINITY`
    /// where nothing lies within `max_m`. Pedestrians are only tested on the beams their
    /// angular extent covers.
    #[must_use]
    pub fn scan(
        &self,
        sensor: &Isometry2<f32>,
        angles: &[f32],
        max_m: f32,
        peds: &[Point2<f32>],
    ) -> Vec<f32> {
        let origin = Point2::from(sensor.translation.vector);
        let heading = sensor.rotation.angle();
        let mut out: Vec<f32> = angles
            .iter()
            .map(|a| {
                self.cast(origin, heading + a, max_m)
                    .unwrap_or(f32::INFINITY)
            })
            .collect();
        if angles.is_empty() {
            return out;
        }
        let ball = Ball::new(PEDESTRIAN_RADIUS_M);
        let sorted = angles.windows(2).all(|w| w[0] <= w[1]);
        for p in peds {
            let d = p - origin;
            let dist = d.norm();
            if dist > max_m + PEDESTRIAN_RADIUS_M {
                continue;
            }
            let bearing = d.y.atan2(d.x) - heading;
            let half = if dist <= PEDESTRIAN_RADIUS_M {
                std::f32::consts::PI
            } else {
                (PEDESTRIAN_RADIUS_M / dist).asin() + 1e-3
            };
            let at = Pose2::from_translation(v(*p));
            for i in beams_within(angles, sorted, bearing, half) {
                let a = &angles[i];
                if wrap(a - bearing).abs() > half {
                    continue;
                }
                let dir = heading + a;
                let ray = Ray::new(v(origin), Vec2::new(dir.cos(), dir.sin()));
                if let Some(t) = ball.cast_ray(&at, &ray, max_m, true)
                    && t < out[i]
                {
                    out[i] = t;
                }
            }
        }
        out
    }

    /// The first thing a `half_extents` rectangle at `robot` (world pose) overlaps: a wall or
    /// obstacle outline (parry2d intersection test against the polyline), the inside of an
    /// obstacle, or a pedestrian.
    #[must_use]
    pub fn footprint_contact(
        &self,
        robot: &Isometry2<f32>,
        half_extents: [f32; 2],
        peds: &[Point2<f32>],
    ) -> Option<Contact> {
        let cuboid = Cuboid::new(Vec2::new(half_extents[0], half_extents[1]));
        let at = pose(robot);
        if let Some(pl) = &self.polyline
            && intersection_test(&at, &cuboid, &Pose2::IDENTITY, pl).is_ok_and(|i| i.intersecting)
        {
            let c = Point2::from(robot.translation.vector);
            let near_wall = self.wall_segments.iter().any(|s| {
                seg_distance(c, s[0], s[1]) <= half_extents[0].hypot(half_extents[1]) + 1e-3
            });
            return Some(if near_wall {
                Contact::Wall
            } else {
                Contact::Obstacle
            });
        }
        let center = Point2::from(robot.translation.vector);
        if self.obstacles.iter().any(|o| inside(o, center)) {
            return Some(Contact::Obstacle);
        }
        let ball = Ball::new(PEDESTRIAN_RADIUS_M);
        let reach = half_extents[0].hypot(half_extents[1]) + PEDESTRIAN_RADIUS_M;
        for (i, p) in peds.iter().enumerate() {
            if (p - center).norm() > reach {
                continue;
            }
            if intersection_test(&at, &cuboid, &Pose2::from_translation(v(*p)), &ball)
                .is_ok_and(|i| i.intersecting)
            {
                return Some(Contact::Pedestrian(i));
            }
        }
        None
    }

    /// Whether the straight move from `a` to `b` crosses a wall segment.
    #[must_use]
    pub fn crosses_wall(&self, a: Point2<f32>, b: Point2<f32>) -> bool {
        self.wall_segments
            .iter()
            .any(|s| segments_cross(a, b, s[0], s[1]))
    }

    /// The wall segments.
    #[must_use]
    pub fn wall_segments(&self) -> &[[Point2<f32>; 2]] {
        &self.wall_segments
    }
}

/// The indices of the beams of `angles` that may lie within `half` of `bearing` (all of
/// them unless `sorted`): for ascending angles, the up to three index ranges of the window
/// `bearing ± half` and its copies a turn either way, so the test costs a few binary
/// searches instead of one comparison per beam.
fn beams_within(
    angles: &[f32],
    sorted: bool,
    bearing: f32,
    half: f32,
) -> impl Iterator<Item = usize> + '_ {
    use std::f32::consts::{PI, TAU};
    let all = !sorted || half >= PI;
    let b = wrap(bearing);
    let range = move |k: f32| {
        if all {
            return if k == 0.0 { 0..angles.len() } else { 0..0 };
        }
        let (lo, hi) = (b - half + k * TAU, b + half + k * TAU);
        angles.partition_point(|a| *a < lo)..angles.partition_point(|a| *a <= hi)
    };
    range(-1.0).chain(range(0.0)).chain(range(1.0))
}

/// An obstacle's outline as a closed polygon (counter-clockwise).
fn outline(o: &Obstacle) -> Vec<Point2<f32>> {
    match *o {
        Obstacle::Circle { center, radius_m } => (0..CIRCLE_SIDES)
            .map(|k| {
                let a = std::f32::consts::TAU * k as f32 / CIRCLE_SIDES as f32;
                center + Vector2::new(a.cos(), a.sin()) * radius_m
            })
            .collect(),
        Obstacle::Box {
            center,
            half_extents_m: [hx, hy],
            angle_rad,
        } => {
            let iso = Isometry2::new(center.coords, angle_rad);
            [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
                .iter()
                .map(|&(x, y)| iso * Point2::new(x, y))
                .collect()
        }
    }
}

fn inside(o: &Obstacle, p: Point2<f32>) -> bool {
    match *o {
        Obstacle::Circle { center, radius_m } => (p - center).norm() < radius_m,
        Obstacle::Box {
            center,
            half_extents_m: [hx, hy],
            angle_rad,
        } => {
            let q = Isometry2::new(center.coords, angle_rad).inverse_transform_point(&p);
            q.x.abs() < hx && q.y.abs() < hy
        }
    }
}

fn seg_distance(p: Point2<f32>, a: Point2<f32>, b: Point2<f32>) -> f32 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

fn cross(a: Vector2<f32>, b: Vector2<f32>) -> f32 {
    a.x * b.y - a.y * b.x
}

/// Whether segments `ab` and `cd` intersect (touching counts).
pub(crate) fn segments_cross(
    a: Point2<f32>,
    b: Point2<f32>,
    c: Point2<f32>,
    d: Point2<f32>,
) -> bool {
    let (r, s) = (b - a, d - c);
    let den = cross(r, s);
    if den.abs() < 1e-12 {
        return false;
    }
    let t = cross(c - a, s) / den;
    let u = cross(c - a, r) / den;
    (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)
}

/// Wraps an angle into (-pi, pi].
pub(crate) fn wrap(a: f32) -> f32 {
    let r = a.rem_euclid(std::f32::consts::TAU);
    if r > std::f32::consts::PI {
        r - std::f32::consts::TAU
    } else {
        r
    }
}

/// A hand-written alternative to parry2d's casts: the static scene rasterised into an
/// occupancy bitmap and rays marched cell by cell (Amanatides & Woo 1987). Its answer is the
/// distance to the entry of the first occupied cell, so it is within a cell of the exact one.
#[derive(Debug, Clone)]
pub struct GridTracer {
    origin: Point2<f32>,
    cell: f32,
    width: usize,
    height: usize,
    occupied: Vec<bool>,
}

impl GridTracer {
    /// Rasterises `scene`'s walls and obstacle outlines within `[min, max]` at `cell_m`.
    #[must_use]
    pub fn new(world: &World, min: Point2<f32>, max: Point2<f32>, cell_m: f32) -> Self {
        let width = (((max.x - min.x) / cell_m).ceil() as usize).max(1);
        let height = (((max.y - min.y) / cell_m).ceil() as usize).max(1);
        let mut me = Self {
            origin: min,
            cell: cell_m,
            width,
            height,
            occupied: vec![false; width * height],
        };
        let mut segs: Vec<[Point2<f32>; 2]> = Vec::new();
        for w in &world.walls {
            segs.extend(w.windows(2).map(|s| [s[0], s[1]]));
        }
        for o in &world.obstacles {
            let pts = outline(o);
            for i in 0..pts.len() {
                segs.push([pts[i], pts[(i + 1) % pts.len()]]);
            }
        }
        for [a, b] in segs {
            let n = ((b - a).norm() / (cell_m * 0.5)).ceil() as usize + 1;
            for k in 0..=n {
                let p = a + (b - a) * (k as f32 / n as f32);
                me.mark(p);
            }
        }
        me
    }

    fn mark(&mut self, p: Point2<f32>) {
        let c = ((p.x - self.origin.x) / self.cell).floor();
        let r = ((p.y - self.origin.y) / self.cell).floor();
        if c >= 0.0 && r >= 0.0 && (c as usize) < self.width && (r as usize) < self.height {
            self.occupied[r as usize * self.width + c as usize] = true;
        }
    }

    /// Distance to the first occupied cell along the ray, if within `max_m`.
    #[must_use]
    pub fn cast(&self, origin: Point2<f32>, angle: f32, max_m: f32) -> Option<f32> {
        let (dx, dy) = (angle.cos(), angle.sin());
        let fx = (origin.x - self.origin.x) / self.cell;
        let fy = (origin.y - self.origin.y) / self.cell;
        let (mut cx, mut cy) = (fx.floor() as i64, fy.floor() as i64);
        let step_x: i64 = if dx >= 0.0 { 1 } else { -1 };
        let step_y: i64 = if dy >= 0.0 { 1 } else { -1 };
        let t_dx = if dx != 0.0 {
            (1.0 / dx).abs()
        } else {
            f32::INFINITY
        };
        let t_dy = if dy != 0.0 {
            (1.0 / dy).abs()
        } else {
            f32::INFINITY
        };
        let mut t_x = if dx > 0.0 {
            (cx as f32 + 1.0 - fx) * t_dx
        } else if dx < 0.0 {
            (fx - cx as f32) * t_dx
        } else {
            f32::INFINITY
        };
        let mut t_y = if dy > 0.0 {
            (cy as f32 + 1.0 - fy) * t_dy
        } else if dy < 0.0 {
            (fy - cy as f32) * t_dy
        } else {
            f32::INFINITY
        };
        let max_t = max_m / self.cell;
        let mut t = 0.0;
        while t <= max_t {
            if cx < 0 || cy < 0 || cx as usize >= self.width || cy as usize >= self.height {
                return None;
            }
            if self.occupied[cy as usize * self.width + cx as usize] {
                return Some(t * self.cell);
            }
            if t_x < t_y {
                t = t_x;
                t_x += t_dx;
                cx += step_x;
            } else {
                t = t_y;
                t_y += t_dy;
                cy += step_y;
            }
        }
        None
    }
}
