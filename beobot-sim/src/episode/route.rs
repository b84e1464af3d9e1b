//! The route as a polyline, for the world's ground truth: where the robot is along it, how
//! far off its center line, and where an operator puts it back.

use beobot_map::topological::Location;
use nalgebra::Point2;

use crate::world::World;

/// The route as a polyline through its legs' nodes, for projections.
#[derive(Debug, Clone)]
pub(crate) struct RoutePath {
    /// Per leg: segment, its node points and cumulative lengths.
    legs: Vec<(usize, Vec<Point2<f32>>, Vec<f32>)>,
    start: Vec<f32>,
    pub(crate) length: f32,
}

/// A point's projection on the route.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Projection {
    pub(crate) leg: usize,
    /// Meters along the leg.
    pub(crate) along: f32,
    /// Signed offset, positive left.
    pub(crate) lateral: f32,
    /// Direction of the road there.
    pub(crate) heading: f32,
    /// Index of the piece (edge) within the leg.
    pub(crate) piece: usize,
    pub(crate) point: Point2<f32>,
}

impl RoutePath {
    pub(crate) fn new(world: &World, legs: &[usize]) -> Self {
        let mut out = Vec::new();
        let mut start = Vec::new();
        let mut total = 0.0;
        for &s in legs {
            let pts: Vec<Point2<f32>> = world
                .map
                .segment_nodes(s)
                .unwrap_or(&[])
                .iter()
                .map(|&n| world.map.nodes()[n])
                .collect();
            let mut cum = vec![0.0];
            for w in pts.windows(2) {
                let l = cum.last().copied().unwrap_or(0.0) + (w[1] - w[0]).norm();
                cum.push(l);
            }
            start.push(total);
            total += cum.last().copied().unwrap_or(0.0);
            out.push((s, pts, cum));
        }
        Self {
            legs: out,
            start,
            length: total,
        }
    }

    pub(crate) fn leg_count(&self) -> usize {
        self.legs.len()
    }

    pub(crate) fn leg_segment(&self, leg: usize) -> usize {
        self.legs[leg].0
    }

    pub(crate) fn leg_length(&self, leg: usize) -> f32 {
        self.legs[leg].2.last().copied().unwrap_or(0.0)
    }

    pub(crate) fn route_distance(&self, p: &Projection) -> f32 {
        self.start[p.leg] + p.along
    }

    /// Projection on legs `lo..=hi`, the nearest piece.
    pub(crate) fn project(&self, q: Point2<f32>, lo: usize, hi: usize) -> Projection {
        let mut best: Option<(f32, Projection)> = None;
        for leg in lo..=hi.min(self.legs.len() - 1) {
            let (_, pts, cum) = &self.legs[leg];
            for i in 0..pts.len() - 1 {
                let (a, b) = (pts[i], pts[i + 1]);
                let ab = b - a;
                let len = ab.norm();
                let u = ab / len;
                let t = (q - a).dot(&u).clamp(0.0, len);
                let foot = a + u * t;
                let d = (q - foot).norm();
                let lateral = u.x * (q.y - a.y) - u.y * (q.x - a.x);
                let p = Projection {
                    leg,
                    along: cum[i] + t,
                    lateral,
                    heading: u.y.atan2(u.x),
                    piece: i,
                    point: foot,
                };
                if best.is_none_or(|(bd, _)| d < bd - 1e-4) {
                    best = Some((d, p));
                }
            }
        }
        best.map(|(_, p)| p).unwrap_or(Projection {
            leg: 0,
            along: 0.0,
            lateral: 0.0,
            heading: 0.0,
            piece: 0,
            point: q,
        })
    }

    /// The point and road heading `along` meters into `leg`.
    pub(crate) fn at(&self, leg: usize, along: f32) -> (Point2<f32>, f32) {
        let (_, pts, cum) = &self.legs[leg];
        let along = along.clamp(0.0, cum.last().copied().unwrap_or(0.0));
        for i in 0..pts.len() - 1 {
            if along <= cum[i + 1] || i + 2 == pts.len() {
                let u = (pts[i + 1] - pts[i]).normalize();
                return (pts[i] + u * (along - cum[i]), u.y.atan2(u.x));
            }
        }
        (pts[0], 0.0)
    }

    /// The leg, point and road heading `d` meters along the whole route.
    pub(crate) fn at_distance(&self, d: f32) -> (usize, Point2<f32>, f32) {
        let d = d.clamp(0.0, self.length);
        let mut leg = 0;
        while leg + 1 < self.legs.len() && self.start[leg + 1] <= d {
            leg += 1;
        }
        let (q, h) = self.at(leg, d - self.start[leg]);
        (leg, q, h)
    }

    /// The map location `along` meters into `leg`.
    pub(crate) fn location(&self, leg: usize, along: f32) -> Location {
        let len = self.leg_length(leg).max(1e-6);
        Location::new(self.legs[leg].0, f64::from((along / len).clamp(0.0, 1.0)))
    }

    /// The location `d` meters along the whole route.
    pub(crate) fn location_at_distance(&self, d: f32) -> Location {
        let d = d.clamp(0.0, self.length);
        let mut leg = 0;
        while leg + 1 < self.legs.len() && self.start[leg + 1] <= d {
            leg += 1;
        }
        self.location(leg, d - self.start[leg])
    }
}
