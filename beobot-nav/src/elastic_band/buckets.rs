//! A uniform bucket grid over the laser points near the band, so that each query reads only
//! the buckets overlapping its search box.

use nalgebra::{Point2, Vector2};

use crate::footprint::Footprint;

#[derive(Debug)]
pub(super) struct Buckets {
    origin: Point2<f32>,
    side: f32,
    nx: usize,
    ny: usize,
    starts: Vec<u32>,
    /// The indexed points, bucket by bucket, as separate x and y arrays for the scans.
    xs: Vec<f32>,
    ys: Vec<f32>,
}

impl Buckets {
    /// At most this many buckets per axis; a larger region gets larger buckets.
    const MAX_PER_AXIS: usize = 256;

    /// Indexes the `points` inside the box `lo..=hi` with buckets of about `side` meters.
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
            xs: sorted.iter().map(|p| p.x).collect(),
            ys: sorted.iter().map(|p| p.y).collect(),
        }
    }

    /// Bucket index range on one axis overlapping `[a, b]`, or `None` if outside the grid.
    fn range(&self, a: f32, b: f32, origin: f32, n: usize) -> Option<(usize, usize)> {
        // Truncation equals floor once clamped at 0 (and `floor` is a libm call on baseline
        // x86-64).
        let fa = (a - origin) / self.side;
        let fb = (b - origin) / self.side;
        // NaN compares false everywhere and is rejected here too.
        if !(fb >= 0.0 && fa < n as f32) {
            return None;
        }
        Some((fa.max(0.0) as usize, (fb as usize).min(n - 1)))
    }

    /// Calls `f(start, end)` for each row's run of indexed points in the buckets overlapping
    /// the box `lo..=hi` (a row's buckets are contiguous).
    fn for_box(&self, lo: Point2<f32>, hi: Point2<f32>, mut f: impl FnMut(usize, usize)) {
        let Some((x0, x1)) = self.range(lo.x, hi.x, self.origin.x, self.nx) else {
            return;
        };
        let Some((y0, y1)) = self.range(lo.y, hi.y, self.origin.y, self.ny) else {
            return;
        };
        for y in y0..=y1 {
            let row = y * self.nx;
            f(
                self.starts[row + x0] as usize,
                self.starts[row + x1 + 1] as usize,
            );
        }
    }

    /// Squared distance and position of the indexed point nearest the rectangle of half
    /// extents `h` centerd at `p`, among the buckets overlapping that rectangle grown by
    /// `rho`. Each row's run of points is scanned in eight independent lanes, which the
    /// compiler vectorises.
    fn nearest(&self, p: Point2<f32>, h: Vector2<f32>, rho: f32) -> Option<(f32, Point2<f32>)> {
        const L: usize = 8;
        let dist2 = |x: f32, y: f32| {
            let dx = (x - p.x).abs() - h.x;
            let dy = (y - p.y).abs() - h.y;
            let dx = if dx > 0.0 { dx } else { 0.0 };
            let dy = if dy > 0.0 { dy } else { 0.0 };
            dx * dx + dy * dy
        };
        let mut best_d = [f32::INFINITY; L];
        let mut best_i = [u32::MAX; L];
        self.for_box(p - h.add_scalar(rho), p + h.add_scalar(rho), |a, b| {
            let (xs, ys) = (&self.xs[a..b], &self.ys[a..b]);
            let mut base = a as u32;
            for (cx, cy) in xs.chunks_exact(L).zip(ys.chunks_exact(L)) {
                for l in 0..L {
                    let d = dist2(cx[l], cy[l]);
                    let better = d < best_d[l];
                    best_d[l] = if better { d } else { best_d[l] };
                    best_i[l] = if better { base + l as u32 } else { best_i[l] };
                }
                base += L as u32;
            }
            for k in xs.len() / L * L..xs.len() {
                let d = dist2(xs[k], ys[k]);
                if d < best_d[0] {
                    best_d[0] = d;
                    best_i[0] = (a + k) as u32;
                }
            }
        });
        let (mut d, mut i) = (f32::INFINITY, u32::MAX);
        for l in 0..L {
            if best_i[l] != u32::MAX && (best_d[l] < d || (best_d[l] == d && best_i[l] < i)) {
                (d, i) = (best_d[l], best_i[l]);
            }
        }
        (i != u32::MAX).then(|| (d, Point2::new(self.xs[i as usize], self.ys[i as usize])))
    }

    /// The vector `C` from the closest indexed obstacle to the footprint centerd at `p`, and
    /// that obstacle, searching up to `reach` meters from the footprint (exact within it).
    /// Among obstacles inside the footprint the one nearest its center counts.
    pub(super) fn closest(
        &self,
        footprint: &Footprint,
        p: Point2<f32>,
        reach: f32,
    ) -> Option<(Vector2<f32>, Point2<f32>)> {
        let h = Vector2::new(footprint.half_length_m, footprint.half_width_m);
        // A small box first: any point outside the box grown by rho is at least rho away.
        let rho = self.side.min(reach);
        let found = match self.nearest(p, h, rho) {
            Some((d2, o)) if d2 <= rho * rho => Some((d2, o)),
            Some((d2, _)) => self.nearest(p, h, d2.sqrt().min(reach)),
            None if rho < reach => self.nearest(p, h, reach),
            None => None,
        };
        let (d2, mut o) = found?;
        if d2 == 0.0 {
            // Inside the square: the one nearest the center.
            let mut best = f32::INFINITY;
            self.for_box(p - h, p + h, |a, b| {
                for k in a..b {
                    let (x, y) = (self.xs[k], self.ys[k]);
                    if (x - p.x).abs() <= h.x && (y - p.y).abs() <= h.y {
                        let c2 = (x - p.x).powi(2) + (y - p.y).powi(2);
                        if c2 < best {
                            best = c2;
                            o = Point2::new(x, y);
                        }
                    }
                }
            });
        }
        Some((-footprint.offset_to(Point2::from(o - p)), o))
    }

    /// Whether any indexed obstacle lies inside the footprint centerd at `p`.
    pub(super) fn any_inside(&self, footprint: &Footprint, p: Point2<f32>) -> bool {
        let h = Vector2::new(footprint.half_length_m, footprint.half_width_m);
        let mut hit = false;
        self.for_box(p - h, p + h, |a, b| {
            // A fold instead of `any`, so that the loop has no early exit and vectorises.
            hit |= self.xs[a..b]
                .iter()
                .zip(&self.ys[a..b])
                .fold(false, |acc, (&x, &y)| {
                    acc | (((x - p.x).abs() <= h.x) & ((y - p.y).abs() <= h.y))
                });
        });
        hit
    }
}
