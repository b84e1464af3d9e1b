//! The exact first contact between the footprint driving an arc and the laser points.

use std::f64::consts::TAU;

use super::STRAIGHT_W;

/// The footprint's half extents, meters.
#[derive(Debug, Clone, Copy)]
pub(super) struct Body {
    pub(super) hx: f64,
    pub(super) hy: f64,
}

impl Body {
    pub(super) fn contains(&self, x: f64, y: f64) -> bool {
        x.abs() <= self.hx && y.abs() <= self.hy
    }
}

/// Lanes of the blocks [`first_contact`] culls at once.
const B: usize = 8;

/// The obstacles `[x, y, |(x, y)|]`, sorted by the norm, and their coordinates as separate
/// arrays padded with NaN to whole blocks of [`B`].
#[derive(Debug)]
pub(super) struct Sorted {
    points: Vec<[f64; 3]>,
    xs: Vec<f64>,
    ys: Vec<f64>,
}

impl Sorted {
    /// `points` must already be sorted by the norm.
    /// Number of obstacles (without the padding).
    pub(super) fn points_len(&self) -> usize {
        self.points.len()
    }

    pub(super) fn new(points: Vec<[f64; 3]>) -> Self {
        let padded = points.len().div_ceil(B) * B;
        let mut xs: Vec<f64> = points.iter().map(|o| o[0]).collect();
        let mut ys: Vec<f64> = points.iter().map(|o| o[1]).collect();
        xs.resize(padded, f64::NAN);
        ys.resize(padded, f64::NAN);
        Self { points, xs, ys }
    }
}

/// A monotone stand-in in [0, 4) for the angle of `(x, y)` in [0, 2 pi), without trigonometry.
fn pseudo_angle(y: f64, x: f64) -> f64 {
    let s = x.abs() + y.abs();
    if s == 0.0 {
        return 0.0;
    }
    let p = y / s;
    if x >= 0.0 {
        if y >= 0.0 { p } else { 4.0 + p }
    } else {
        2.0 - p
    }
}

/// Time, seconds, at which the footprint driving `(v, w)` from the origin first touches one
/// of `obstacles` (`[x, y, |(x, y)|]`, sorted by the norm) within `look_m` of travel (or one
/// full turn); infinity if it never does.
// Kept out of line: inlined into `dwa_command`, its block loop's code generation varied with
// unrelated edits elsewhere in the crate (up to 12 % more instructions).
#[inline(never)]
pub(super) fn first_contact(sorted: &Sorted, body: &Body, v: f64, w: f64, look_m: f64) -> f64 {
    let obstacles = &sorted.points[..];
    let mut best = f64::INFINITY;
    // The center must travel at least |o| - circumradius before the body can touch o.
    let reach = body.hx.hypot(body.hy);
    let beyond = |o: &[f64; 3], best: f64| o[2] - reach > (v * best).min(look_m);
    if w.abs() < STRAIGHT_W {
        // Straight: obstacles slide backwards through the body frame at speed v.
        if v <= 0.0 {
            return if obstacles.iter().any(|o| body.contains(o[0], o[1])) {
                0.0
            } else {
                best
            };
        }
        for o in obstacles {
            if beyond(o, best) {
                break;
            }
            if o[1].abs() <= body.hy && o[0] >= -body.hx {
                let s = (o[0] - body.hx).max(0.0);
                if s <= look_m {
                    best = best.min(s / v);
                }
            }
        }
        return best;
    }
    // Turning about c = (0, r): in the body frame each obstacle circles c at rate -w.
    let r = v / w;
    let ar = r.abs();
    let rho_min = (ar - body.hy).max(0.0);
    let rho_max2 = body.hx * body.hx + (ar + body.hy) * (ar + body.hy);
    let max_turn = if v > 0.0 { (look_m / ar).min(TAU) } else { TAU };
    let rho_min2 = rho_min * rho_min;
    let mut best_pa = f64::INFINITY;
    // The unnormalized cosine and sine of the best sweep not yet turned into a time.
    let mut pending: Option<(f64, f64)> = None;
    let settle = |pending: &mut Option<(f64, f64)>, best: &mut f64| {
        if let Some((d, c)) = pending.take() {
            let sweep = c.atan2(d);
            // atan2 lies in [-pi, pi]: one addition is `rem_euclid(TAU)` without fmod.
            let sweep = if sweep < 0.0 { sweep + TAU } else { sweep };
            if sweep <= max_turn {
                *best = best.min(sweep / w.abs());
            }
        }
    };
    // Blocks of obstacles are culled by the annulus rho_min <= |o - c| <= rho_max that the
    // body sweeps, branch-free, before the exact contact of the few inside it. The order of
    // the exact tests does not matter (the result is a minimum), and an obstacle of a block
    // that lies beyond the best contact cannot improve it.
    let blocks = sorted.xs.chunks_exact(B).zip(sorted.ys.chunks_exact(B));
    for (i, (bx, by)) in blocks.enumerate() {
        let block = &obstacles[i * B..];
        settle(&mut pending, &mut best);
        if v > 0.0 && beyond(&block[0], best) {
            break;
        }
        if v <= 0.0 && block[0][2] > reach {
            // Turning in place sweeps only the disc of the circumradius.
            break;
        }
        // Lane-wise and without branches, so that it vectorises; the NaN padding never
        // passes.
        let mut mask = 0u32;
        for l in 0..B {
            let qy = by[l] - r;
            let rho2 = bx[l] * bx[l] + qy * qy;
            mask |= u32::from((rho2 <= rho_max2) & (rho2 >= rho_min2)) << l;
        }
        while mask != 0 {
            let o = &block[mask.trailing_zeros() as usize];
            mask &= mask - 1;
            let (qx, qy) = (o[0], o[1] - r);
            let Some((pa, d, c)) = turning_entry(o, body, r, qx * qx + qy * qy, w) else {
                continue;
            };
            if pa == 0.0 {
                return 0.0;
            }
            // All candidates of one arc turn at the same rate, so the smallest sweep wins:
            // ranked by its pseudo-angle, only a block's best improvement is turned into
            // radians, before the next block's distance test needs it.
            if pa < best_pa {
                best_pa = pa;
                pending = Some((d, c));
            }
        }
    }
    settle(&mut pending, &mut best);
    best
}

/// Where the obstacle `o` (body frame) enters the body turning at `w` about `(0, r)`;
/// `rho2 = |o - (0, r)|^2`. Returns the pseudo-angle of the sweep (0 if `o` is already
/// inside) and the sweep's unnormalized cosine and sine `(d, c)`, or `None` if the
/// obstacle's circle misses the body.
fn turning_entry(o: &[f64; 3], body: &Body, r: f64, rho2: f64, w: f64) -> Option<(f64, f64, f64)> {
    if body.contains(o[0], o[1]) {
        return Some((0.0, 0.0, 0.0));
    }
    let (qx, qy) = (o[0], o[1] - r);
    let sign = w.signum();
    // Where the obstacle's circle crosses the rectangle's edges, relative to c; the first
    // crossing in the direction of motion is the entry. Candidates are ranked by a
    // pseudo-angle.
    let mut first: Option<(f64, [f64; 2])> = None;
    let mut offer = |u: [f64; 2]| {
        // Sweep from q to u in the obstacle's direction of motion (clockwise if w > 0).
        let (d, c) = (u[0] * qx + u[1] * qy, sign * (u[0] * qy - u[1] * qx));
        let pa = pseudo_angle(c, d);
        if pa > 0.0 && first.is_none_or(|(b, _)| pa < b) {
            first = Some((pa, u));
        }
    };
    // Edges x = +-hx, |y| <= hy.
    for x in [body.hx, -body.hx] {
        let h2 = rho2 - x * x;
        if h2 >= 0.0 {
            let h = h2.sqrt();
            for uy in [h, -h] {
                if (r + uy).abs() <= body.hy {
                    offer([x, uy]);
                }
            }
        }
    }
    // Edges y = +-hy, |x| <= hx.
    for y in [body.hy, -body.hy] {
        let uy = y - r;
        let h2 = rho2 - uy * uy;
        if h2 >= 0.0 {
            let h = h2.sqrt();
            for ux in [h, -h] {
                if ux.abs() <= body.hx {
                    offer([ux, uy]);
                }
            }
        }
    }
    let (pa, u) = first?;
    Some((pa, u[0] * qx + u[1] * qy, sign * (u[0] * qy - u[1] * qx)))
}
