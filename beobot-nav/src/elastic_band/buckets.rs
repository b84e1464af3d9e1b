//! A uniform bucket grid over the laser points near the band, so that each query reads only
//! the buckets overlapping its search box.

use nalgebra::{Point2, Vector2};

use crate::footprint::Footprint;

/// A closest-point candidate: its ordering key, the vector `C` and the obstacle.
type Candidate = ((f32, f32), Vector2<f32>, Point2<f32>);

#[derive(Debug)]
pub(super) struct Buckets {
    origin: Point2<f32>,
    side: f32,
    nx: usize,
    ny: usize,
    starts: Vec<u32>,
    points: Vec<Point2<f32>>,
}

impl Buckets {
    /// At most this many buckets per axis; a larger region gets larger buckets.
    const MAX_PER_AXIS: usize = 256;

    /// Indexes the `points` inside the box `lo..=hi` with buckets of about `side` metres.
    pub(super) fn new(points: &[Point2<f32>], lo: Point2<f32>, hi: Point2<f32>, side: f32) -> Self {
        let extent = (hi.x - lo.x).max(hi.y - lo.y).max(0.0);
        let side = side.max(extent / Self::MAX_PER_AXIS as f32).max(1e-3);
        let nx = (((hi.x - lo.x) / side) as usize + 1).min(Self::MAX_PER_AXIS + 1);
        let ny = (((hi.y - lo.y) / side) as usize + 1).min(Self::MAX_PER_AXIS + 1);
        let inside = |p: &&Point2<f32>| p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y;
        let cell_of = |p: &Point2<f32>| {
            let cx = (((p.x - lo.x) / side) as usize).min(nx - 1);
            let cy = (((p.y - lo.y) / side) as usize).min(ny - 1);
            cy * nx + cx
        };
        let mut starts = vec![0u32; nx * ny + 1];
        for p in points.iter().filter(inside) {
            starts[cell_of(p) + 1] += 1;
        }
        for i in 0..nx * ny {
            starts[i + 1] += starts[i];
        }
        let mut fill = starts.clone();
        let mut sorted = vec![Point2::origin(); starts[nx * ny] as usize];
        for p in points.iter().filter(inside) {
            let c = cell_of(p);
            sorted[fill[c] as usize] = *p;
            fill[c] += 1;
        }
        Self {
            origin: lo,
            side,
            nx,
            ny,
            starts,
            points: sorted,
        }
    }

    /// Bucket index range on one axis overlapping `[a, b]`, or `None` if outside the grid.
    fn range(&self, a: f32, b: f32, origin: f32, n: usize) -> Option<(usize, usize)> {
        let fa = ((a - origin) / self.side).floor();
        let fb = ((b - origin) / self.side).floor();
        // NaN compares false everywhere and is rejected here too.
        if !(fb >= 0.0 && fa < n as f32) {
            return None;
        }
        Some((fa.max(0.0) as usize, (fb as usize).min(n - 1)))
    }

    /// Calls `f` on every indexed point in the buckets overlapping the box `lo..=hi`.
    fn for_box(&self, lo: Point2<f32>, hi: Point2<f32>, mut f: impl FnMut(Point2<f32>)) {
        let Some((x0, x1)) = self.range(lo.x, hi.x, self.origin.x, self.nx) else {
            return;
        };
        let Some((y0, y1)) = self.range(lo.y, hi.y, self.origin.y, self.ny) else {
            return;
        };
        for y in y0..=y1 {
            let row = y * self.nx;
            let a = self.starts[row + x0] as usize;
            let b = self.starts[row + x1 + 1] as usize;
            for &o in &self.points[a..b] {
                f(o);
            }
        }
    }

    /// The vector `C` from the closest indexed obstacle to the footprint centred at `p`, and
    /// that obstacle, searching up to `reach` metres from the footprint (exact within it).
    pub(super) fn closest(
        &self,
        footprint: &Footprint,
        p: Point2<f32>,
        reach: f32,
    ) -> Option<(Vector2<f32>, Point2<f32>)> {
        let h = Vector2::new(footprint.half_length_m, footprint.half_width_m);
        let search = |rho: f32| {
            // Ordered by distance to the square, then (for points inside it) to the centre.
            let mut best: Option<Candidate> = None;
            self.for_box(p - h.add_scalar(rho), p + h.add_scalar(rho), |o| {
                let off = footprint.offset_to(Point2::from(o - p));
                let key = (off.norm_squared(), (o - p).norm_squared());
                if best.is_none_or(|(b, _, _)| key < b) {
                    best = Some((key, -off, o));
                }
            });
            best
        };
        // A small box first: any point outside the box grown by rho is at least rho away.
        let rho = self.side.min(reach);
        let first = search(rho);
        let found = match first {
            Some(((d2, _), ..)) if d2 <= rho * rho => first,
            Some(((d2, _), ..)) => search(d2.sqrt().min(reach)),
            None if rho < reach => search(reach),
            None => None,
        };
        found.map(|(_, c, o)| (c, o))
    }

    /// Whether any indexed obstacle lies inside the footprint centred at `p`.
    pub(super) fn any_inside(&self, footprint: &Footprint, p: Point2<f32>) -> bool {
        let h = Vector2::new(footprint.half_length_m, footprint.half_width_m);
        let mut hit = false;
        self.for_box(p - h, p + h, |o| {
            hit |= footprint.contains(Point2::from(o - p))
        });
        hit
    }
}
