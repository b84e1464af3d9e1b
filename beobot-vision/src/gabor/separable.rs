//! The separable path of the Gabor bank (envelope with `elongation == 1`): modulation,
//! separable Gaussian passes and demodulation, with the row passes shared between
//! orientations as the parent module's documentation describes.

use super::GaborParams;
use crate::pyramid::{separable_cols, separable_rows};

/// Precomputed pieces of the separable path.
#[derive(Debug, Clone)]
pub(crate) struct SeparableBank {
    pub(crate) g1: Vec<f32>,
    omega: f32,
}

/// Reusable buffers for [`SeparableBank::response`] and [`SeparableBank::magnitudes`].
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    /// Row pass of the image.
    rows_i: Vec<f32>,
    /// Row passes of the image times the cosine and sine carrier along x.
    hc: Vec<f32>,
    hs: Vec<f32>,
    /// Row passes of the modulated image (real and imaginary parts), then their column passes.
    re: Vec<f32>,
    im: Vec<f32>,
    bre: Vec<f32>,
    bim: Vec<f32>,
    blur: Vec<f32>,
    even: Vec<f32>,
    odd: Vec<f32>,
}

impl Scratch {
    fn ensure(&mut self, n: usize) {
        for b in [
            &mut self.rows_i,
            &mut self.hc,
            &mut self.hs,
            &mut self.re,
            &mut self.im,
            &mut self.bre,
            &mut self.bim,
            &mut self.blur,
            &mut self.even,
            &mut self.odd,
        ] {
            if b.len() < n {
                b.resize(n, 0.0);
            }
        }
    }
}

/// `(sin, cos)` of orientation `k` of `n` (`theta = k pi / n`) with the symmetries kept
/// exact: `cos(pi/2) = 0` and `cos(pi - theta) = -cos(theta)`, so mirrored orientations share
/// their row passes ([`SeparableBank::magnitudes`]).
fn orientation_trig(k: usize, n: usize) -> (f32, f32) {
    if 2 * k == n {
        (1.0, 0.0)
    } else if 2 * k > n {
        let (s, c) = orientation_trig(n - k, n);
        (s, -c)
    } else {
        (k as f32 * std::f32::consts::PI / n as f32).sin_cos()
    }
}

/// The carrier `e^{i a x}` of one row, `(sin, cos)` per column.
fn phasors(a: f32, n: usize) -> Vec<(f32, f32)> {
    (0..n).map(|x| (a * x as f32).sin_cos()).collect()
}

impl SeparableBank {
    pub(crate) fn new(params: &GaborParams) -> Self {
        Self {
            g1: params.envelope_1d(),
            omega: params.omega(),
        }
    }

    /// Border-aware `kappa` along one axis: for each position `i` of `n`,
    /// `e^{-i a i} * sum_j g1(j - i) e^{i a j} / sum_j g1(j - i)` over taps inside `0..n`
    /// (= the real `C(a) = sum g1(t) cos(a t)` in the interior).
    fn kappa_axis(&self, a: f32, n: usize) -> Vec<(f32, f32)> {
        let r = (self.g1.len() / 2) as isize;
        // The tap phasors are the same for every position: one sin_cos per tap, not per
        // (position, tap); same values and summation order as evaluating them in the loop.
        let taps: Vec<(f32, f32)> = (-r..=r).map(|t| (a * t as f32).sin_cos()).collect();
        let at = |i: isize| {
            let (mut re, mut im, mut ws) = (0.0f32, 0.0f32, 0.0f32);
            for t in -r..=r {
                let j = i + t;
                if j < 0 || j >= n as isize {
                    continue;
                }
                let g = self.g1[(t + r) as usize];
                let (s, c) = taps[(t + r) as usize];
                re += g * c;
                im += g * s;
                ws += g;
            }
            (re / ws, im / ws)
        };
        if n as isize <= 2 * r {
            return (0..n as isize).map(at).collect();
        }
        // Every interior position keeps all taps, so it has the same value.
        let interior = at(r);
        (0..n as isize)
            .map(|i| {
                if i >= r && i < n as isize - r {
                    interior
                } else {
                    at(i)
                }
            })
            .collect()
    }

    /// Row passes of `src` times the carrier `px` (`(sin, cos)` per column) into `s.hc`
    /// (cosine) and `s.hs` (sine).
    fn carrier_rows(&self, src: &[f32], w: usize, h: usize, px: &[(f32, f32)], s: &mut Scratch) {
        let n = w * h;
        for (y, row) in src.chunks_exact(w).enumerate().take(h) {
            let re = &mut s.re[y * w..(y + 1) * w];
            let im = &mut s.im[y * w..(y + 1) * w];
            for (((&(sx, cx), &v), r), m) in px.iter().zip(row).zip(re.iter_mut()).zip(im) {
                *r = v * cx;
                *m = v * sx;
            }
        }
        separable_rows(&s.re[..n], w, h, &self.g1, &mut s.hc[..n]);
        separable_rows(&s.im[..n], w, h, &self.g1, &mut s.hs[..n]);
    }

    /// Even/odd response at orientation `(st, ct)` from the carrier's row passes.
    ///
    /// The modulated image is `I px(x) py(y)`; `py` is constant along a row, so its row pass
    /// is `py(y) (H(I cx) + i H(I sx))` and only the column passes depend on `st`. Then
    /// demodulate: `e^{-i omega u} (Zr + i Zi) - kappa(x, y) * blur(I)`, `kappa = kx * ky`.
    /// `hs = None` stands for a zero sine part (`ct = 0`); `flip` negates it and `px`'s sine
    /// (the mirrored orientation, `ct < 0`, of a carrier computed for `|ct|`).
    #[allow(clippy::too_many_arguments)]
    fn oriented(
        &self,
        (hc, hs, flip): (&[f32], Option<&[f32]>, bool),
        px: &[(f32, f32)],
        blur_i: &[f32],
        w: usize,
        h: usize,
        (st, ct): (f32, f32),
        s: &mut Scratch,
        out: (&mut [f32], &mut [f32]),
    ) {
        let n = w * h;
        let py = phasors(self.omega * st, h);
        let sign = if flip { -1.0 } else { 1.0 };
        for (y, &(sy, cy)) in py.iter().enumerate() {
            let r = y * w..(y + 1) * w;
            let hc = &hc[r.clone()];
            let (re, im) = (&mut s.re[r.clone()], &mut s.im[r.clone()]);
            match hs {
                Some(hs) => {
                    for (((&c, &sn), r), m) in hc.iter().zip(&hs[r]).zip(re).zip(im) {
                        let sn = sign * sn;
                        *r = cy * c - sy * sn;
                        *m = cy * sn + sy * c;
                    }
                }
                None => {
                    for ((&c, r), m) in hc.iter().zip(re).zip(im) {
                        *r = cy * c;
                        *m = sy * c;
                    }
                }
            }
        }
        separable_cols(&s.re[..n], w, h, &self.g1, &mut s.bre[..n]);
        separable_cols(&s.im[..n], w, h, &self.g1, &mut s.bim[..n]);
        let kx = self.kappa_axis(self.omega * ct, w);
        let ky = self.kappa_axis(self.omega * st, h);
        let (even, odd) = out;
        for (y, (&(sy, cy), &(kyr, kyi))) in py.iter().zip(&ky).enumerate() {
            let r = y * w..(y + 1) * w;
            let it = px
                .iter()
                .zip(&kx)
                .zip(&s.bre[r.clone()])
                .zip(&s.bim[r.clone()])
                .zip(&blur_i[r.clone()])
                .zip(even[r.clone()].iter_mut().zip(odd[r].iter_mut()));
            for (((((&(sx, cx), &(kxr, kxi)), &zr), &zi), &bi), (e, o)) in it {
                let sx = sign * sx;
                let c = cx * cy - sx * sy;
                let sn = sx * cy + cx * sy;
                let kr = kxr * kyr - kxi * kyi;
                let ki = kxr * kyi + kxi * kyr;
                *e = c * zr + sn * zi - kr * bi;
                *o = c * zi - sn * zr - ki * bi;
            }
        }
    }

    /// Even/odd response at `theta` given the image and its envelope blur `blur_i`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn response(
        &self,
        src: &[f32],
        blur_i: &[f32],
        w: usize,
        h: usize,
        theta: f32,
        s: &mut Scratch,
        even: &mut [f32],
        odd: &mut [f32],
    ) {
        let n = w * h;
        s.ensure(n);
        let (st, ct) = theta.sin_cos();
        let px = phasors(self.omega * ct, w);
        self.carrier_rows(src, w, h, &px, s);
        let (hc, hs) = (std::mem::take(&mut s.hc), std::mem::take(&mut s.hs));
        let rows = (&hc[..n], Some(&hs[..n]), false);
        self.oriented(rows, &px, blur_i, w, h, (st, ct), s, (even, odd));
        (s.hc, s.hs) = (hc, hs);
    }

    /// The image's row pass (`s.rows_i`) and envelope blur (`s.blur`) of one level.
    fn level_rows(&self, src: &[f32], w: usize, h: usize, s: &mut Scratch) {
        let n = w * h;
        s.ensure(n);
        separable_rows(src, w, h, &self.g1, &mut s.rows_i[..n]);
        separable_cols(&s.rows_i[..n], w, h, &self.g1, &mut s.blur[..n]);
    }

    /// Magnitudes of the orientations `targets` of `n` that use the carrier of orientation
    /// `base` (`base` itself and its mirror `n - base`), after [`level_rows`](Self::level_rows).
    /// The carrier of `theta = pi/2` is constant along x, so its row pass is the image's.
    #[allow(clippy::too_many_arguments)]
    fn carrier_magnitudes(
        &self,
        src: &[f32],
        w: usize,
        h: usize,
        base: usize,
        n: usize,
        targets: &[usize],
        s: &mut Scratch,
    ) -> Vec<Vec<f32>> {
        let len = w * h;
        let (_, cb) = orientation_trig(base, n);
        let px = phasors(self.omega * cb, w);
        if cb != 0.0 {
            self.carrier_rows(src, w, h, &px, s);
        }
        // Take the level buffers out of the scratch so the passes can borrow it mutably.
        let (rows_i, blur_i) = (std::mem::take(&mut s.rows_i), std::mem::take(&mut s.blur));
        let (hc, hs) = (std::mem::take(&mut s.hc), std::mem::take(&mut s.hs));
        let (mut even, mut odd) = (std::mem::take(&mut s.even), std::mem::take(&mut s.odd));
        let out = targets
            .iter()
            .map(|&k| {
                let rows = if cb == 0.0 {
                    (&rows_i[..len], None, false)
                } else {
                    (&hc[..len], Some(&hs[..len]), k != base)
                };
                let trig = orientation_trig(k, n);
                let eo = (&mut even[..len], &mut odd[..len]);
                self.oriented(rows, &px, &blur_i[..len], w, h, trig, s, eo);
                even[..len]
                    .iter()
                    .zip(&odd[..len])
                    .map(|(a, b)| (a * a + b * b).sqrt())
                    .collect()
            })
            .collect();
        (s.rows_i, s.blur, s.hc, s.hs, s.even, s.odd) = (rows_i, blur_i, hc, hs, even, odd);
        out
    }

    /// Magnitudes of all `orientations` (`theta_k = k pi / n`, [`orientation_trig`]) of one
    /// level, one buffer per orientation. The image's row pass serves the envelope blur and
    /// `theta = pi/2`, and mirrored orientations `k` and `n - k` share one carrier's row
    /// passes ([`carrier_groups`]): 5 row passes instead of 9 for 4 orientations.
    pub(crate) fn magnitudes(
        &self,
        src: &[f32],
        w: usize,
        h: usize,
        orientations: usize,
        s: &mut Scratch,
    ) -> Vec<Vec<f32>> {
        self.level_rows(src, w, h, s);
        let mut out = vec![Vec::new(); orientations];
        for (base, targets) in carrier_groups(orientations) {
            let maps = self.carrier_magnitudes(src, w, h, base, orientations, &targets, s);
            for (t, m) in targets.into_iter().zip(maps) {
                out[t] = m;
            }
        }
        out
    }

    /// One group of [`carrier_groups`] of [`magnitudes`](Self::magnitudes) alone (bitwise the
    /// same maps, in `targets` order), for one parallel job per (level, carrier).
    #[cfg_attr(not(feature = "saliency"), allow(dead_code))]
    pub(crate) fn group_magnitudes(
        &self,
        src: &[f32],
        (w, h): (usize, usize),
        (base, targets): (usize, &[usize]),
        orientations: usize,
    ) -> Vec<Vec<f32>> {
        let mut s = Scratch::default();
        self.level_rows(src, w, h, &mut s);
        self.carrier_magnitudes(src, w, h, base, orientations, targets, &mut s)
    }
}

/// The orientations of `n` grouped by shared x carrier: `(base, [base])` for `theta = 0` and
/// `pi/2`, `(k, [k, n - k])` for the mirrored pairs in between; every orientation once.
pub(crate) fn carrier_groups(n: usize) -> Vec<(usize, Vec<usize>)> {
    (0..n)
        .filter(|&k| 2 * k <= n)
        .map(|k| {
            let mirror = n - k;
            let targets = if k == 0 || mirror == k {
                vec![k]
            } else {
                vec![k, mirror]
            };
            (k, targets)
        })
        .collect()
}
