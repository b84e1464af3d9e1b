//! Pedestrians: they walk along the corridors in both directions at the crowd's speed, keep
//! their lane and do not yield to the robot (they never step aside for it in advance). A
//! pedestrian whose next step would come within 5 cm (plus half a second of the robot's
//! speed) of the circle the robot sweeps turning in place waits instead of walking into it; after
//! waiting [`SIDESTEP_AFTER_S`] it steps 0.6 m sideways, away from the robot, as people do
//! when someone blocks their way. A pedestrian reaching a corridor's end re-enters at the
//! other end, so the density stays constant.

use nalgebra::{Isometry2, Point2, Vector2};
use rand::{Rng, RngExt};

use crate::geometry::PEDESTRIAN_RADIUS_M;
use crate::world::{CrowdLevel, World};

/// Seconds a blocked pedestrian waits before stepping aside.
pub const SIDESTEP_AFTER_S: f32 = 1.0;
/// Clearance a pedestrian keeps from the robot's footprint, meters.
const KEEP_M: f32 = 0.05;

/// One pedestrian on a corridor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pedestrian {
    /// Corridor edge.
    pub edge: usize,
    /// Meters from the edge's `from` node.
    pub along_m: f32,
    /// Offset from the corridor center, meters, positive left of `from → to`.
    pub lateral_m: f32,
    /// +1 walking `from → to`, -1 the other way.
    pub direction: f32,
    /// Walking speed, m/s.
    pub speed_mps: f32,
    /// Seconds blocked by the robot.
    pub blocked_s: f32,
}

/// The crowd of a world at one crowd level.
#[derive(Debug, Clone)]
pub struct Crowd {
    peds: Vec<Pedestrian>,
    /// Per edge: (from point, unit direction, length, half width).
    geo: Vec<(Point2<f32>, Vector2<f32>, f32, f32)>,
    positions: Vec<Point2<f32>>,
}

impl Crowd {
    /// Places `level.density_per_m` pedestrians per meter on every corridor of `world`,
    /// uniformly along it, in lanes drawn uniformly across it (0.5 m from the kerbs), half
    /// in each direction, speeds `level.speed_mps` ± 10 %.
    pub fn new<R: Rng + ?Sized>(world: &World, level: CrowdLevel, rng: &mut R) -> Self {
        let nodes = world.map.nodes();
        let mut geo = vec![(Point2::origin(), Vector2::x(), 0.0, 0.0); world.map.edges().len()];
        let mut peds = Vec::new();
        for c in &world.corridors {
            let e = world.map.edges()[c.edge];
            let (a, b) = (nodes[e.from], nodes[e.to]);
            let len = (b - a).norm();
            let half = c.width_m / 2.0;
            geo[c.edge] = (a, (b - a) / len, len, half);
            let n = (level.density_per_m * len).round() as usize;
            let lane = (half - 0.5).max(0.0);
            for _ in 0..n {
                peds.push(Pedestrian {
                    edge: c.edge,
                    along_m: rng.random::<f32>() * len,
                    lateral_m: (rng.random::<f32>() * 2.0 - 1.0) * lane,
                    direction: if rng.random::<bool>() { 1.0 } else { -1.0 },
                    speed_mps: level.speed_mps * (0.9 + 0.2 * rng.random::<f32>()),
                    blocked_s: 0.0,
                });
            }
        }
        let mut me = Self {
            peds,
            geo,
            positions: Vec::new(),
        };
        me.refresh();
        me
    }

    fn position(&self, p: &Pedestrian) -> Point2<f32> {
        let (a, u, _, _) = self.geo[p.edge];
        a + u * p.along_m + Vector2::new(-u.y, u.x) * p.lateral_m
    }

    fn refresh(&mut self) {
        self.positions = self.peds.iter().map(|p| self.position(p)).collect();
    }

    /// Pedestrian centers, meters.
    #[must_use]
    pub fn positions(&self) -> &[Point2<f32>] {
        &self.positions
    }

    /// The pedestrians.
    #[must_use]
    pub fn pedestrians(&self) -> &[Pedestrian] {
        &self.peds
    }

    /// Moves every pedestrian standing within `radius_m` of `center` forward along its
    /// lane, half a meter at a time, until it is clear: nobody starts an episode inside the
    /// robot.
    pub fn keep_clear_of(&mut self, center: Point2<f32>, radius_m: f32) {
        for i in 0..self.peds.len() {
            let mut p = self.peds[i];
            let len = self.geo[p.edge].2;
            for _ in 0..(2.0 * len.max(0.0)).ceil() as usize + 1 {
                if (self.position(&p) - center).norm() >= radius_m {
                    break;
                }
                p.along_m = (p.along_m + 0.5 * p.direction).rem_euclid(len.max(1e-3));
            }
            self.peds[i] = p;
        }
        self.refresh();
    }

    /// Advances every pedestrian by `dt_s`, the robot being the `half_extents` rectangle at
    /// `robot` driving at `robot_speed_mps`.
    pub fn step(
        &mut self,
        dt_s: f32,
        robot: &Isometry2<f32>,
        half_extents: [f32; 2],
        robot_speed_mps: f32,
    ) {
        // People keep clear of the whole circle the robot sweeps when it turns in place,
        // and of where a moving robot will be half a second from now.
        let robot_at = Point2::from(robot.translation.vector);
        let reach = half_extents[0].hypot(half_extents[1])
            + PEDESTRIAN_RADIUS_M
            + KEEP_M
            + 0.5 * robot_speed_mps.abs();
        let touches = |q: Point2<f32>| (q - robot_at).norm() < reach;
        // Distance from the robot's body (its rectangle), for those already too close.
        let inv = robot.inverse();
        let body_gap = |q: Point2<f32>| {
            let l = inv * q;
            let dx = (l.x.abs() - half_extents[0]).max(0.0);
            let dy = (l.y.abs() - half_extents[1]).max(0.0);
            dx.hypot(dy)
        };
        // A step is allowed when it stays clear of the robot or, already too close (the
        // robot came to them), when it leads away from its body (not merely from its
        // center: walking past a corner can be farther from the center and still into it).
        let allowed =
            |from: Point2<f32>, to: Point2<f32>| !touches(to) || body_gap(to) > body_gap(from);
        for i in 0..self.peds.len() {
            let mut p = self.peds[i];
            let (_, u, len, half) = self.geo[p.edge];
            let mut next = p;
            next.along_m += p.direction * p.speed_mps * dt_s;
            if next.along_m > len {
                next.along_m -= len;
            } else if next.along_m < 0.0 {
                next.along_m += len;
            }
            let q = self.position(&next);
            if !allowed(self.position(&p), q) {
                p.blocked_s += dt_s;
                if p.blocked_s >= SIDESTEP_AFTER_S {
                    let n = Vector2::new(-u.y, u.x);
                    let away = if (self.position(&p) - robot_at).dot(&n) >= 0.0 {
                        1.0
                    } else {
                        -1.0
                    };
                    let lane = (half - 0.3).max(0.0);
                    let mut side = p;
                    side.lateral_m = (p.lateral_m + away * 0.6).clamp(-lane, lane);
                    if allowed(self.position(&p), self.position(&side)) {
                        p = side;
                    }
                    p.blocked_s = 0.0;
                }
            } else {
                p = next;
                p.blocked_s = 0.0;
            }
            self.peds[i] = p;
        }
        self.refresh();
    }
}
