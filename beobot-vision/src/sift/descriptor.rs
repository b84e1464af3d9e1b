//! SIFT orientation assignment (36-bin histogram, peaks >= 0.8 of the maximum) and the
//! 4x4x8 descriptor with trilinear interpolation, the 0.2 clamp and u8 quantisation
//! (Lowe 2004 sections 5-6; OpenCV `calcOrientationHist` / `calcSIFTDescriptor`).
//!
//! Internally angles follow OpenCV: gradients use `dy = I(y-1) - I(y+1)` (up is positive) and
//! the histogram angle is counter-clockwise on screen. The public keypoint angle is the
//! clockwise-on-screen one (`atan2` of the gradient with y pointing down), in radians.

use super::blur::Plane;

/// Descriptor length: 4 x 4 spatial cells x 8 orientation bins.
pub const DESCRIPTOR_LEN: usize = 128;
const D: usize = 4;
const N: usize = 8;
/// Cell width in units of the keypoint sigma (`SIFT_DESCR_SCL_FCTR`).
const DESCR_SCL_FCTR: f32 = 3.0;
/// Clamp of normalised entries (Lowe 2004 section 6.1).
pub(crate) const DESCR_MAG_THR: f32 = 0.2;
/// Scale of the float descriptor before rounding to u8.
const INT_DESCR_FCTR: f32 = 512.0;

/// 36-bin orientation histogram around (x, y) with Gaussian weight `sigma` (octave pixels),
/// smoothed with the circular [1 4 6 4 1]/16 filter. Returns the smoothed histogram.
pub(crate) fn orientation_histogram(
    img: &Plane,
    x: usize,
    y: usize,
    radius: isize,
    sigma: f32,
    bins: usize,
) -> Vec<f32> {
    let expf_scale = -1.0 / (2.0 * sigma * sigma);
    let mut raw = vec![0.0f32; bins];
    let (w, h) = (img.width as isize, img.height as isize);
    for i in -radius..=radius {
        let yy = y as isize + i;
        if yy <= 0 || yy >= h - 1 {
            continue;
        }
        for j in -radius..=radius {
            let xx = x as isize + j;
            if xx <= 0 || xx >= w - 1 {
                continue;
            }
            let (xu, yu) = (xx as usize, yy as usize);
            let dx = img.at(xu + 1, yu) - img.at(xu - 1, yu);
            let dy = img.at(xu, yu - 1) - img.at(xu, yu + 1);
            let weight = (((i * i + j * j) as f32) * expf_scale).exp();
            let mag = (dx * dx + dy * dy).sqrt();
            let mut ori = dy.atan2(dx).to_degrees();
            if ori < 0.0 {
                ori += 360.0;
            }
            let mut bin = (ori * bins as f32 / 360.0).round() as isize;
            if bin >= bins as isize {
                bin -= bins as isize;
            }
            if bin < 0 {
                bin += bins as isize;
            }
            raw[bin as usize] += weight * mag;
        }
    }
    let n = bins as isize;
    let at = |k: isize| raw[k.rem_euclid(n) as usize];
    (0..n)
        .map(|k| {
            (at(k - 2) + at(k + 2)) * (1.0 / 16.0)
                + (at(k - 1) + at(k + 1)) * (4.0 / 16.0)
                + at(k) * (6.0 / 16.0)
        })
        .collect()
}

/// Dominant orientations (degrees, counter-clockwise on screen, [0, 360)) of a smoothed
/// histogram: every local peak at least `peak_ratio` times the maximum, parabola-refined.
pub(crate) fn dominant_orientations(hist: &[f32], peak_ratio: f32) -> Vec<f32> {
    let n = hist.len();
    let max = hist.iter().copied().fold(0.0f32, f32::max);
    if max <= 0.0 {
        return Vec::new();
    }
    let thr = max * peak_ratio;
    let mut out = Vec::new();
    for j in 0..n {
        let l = if j > 0 { j - 1 } else { n - 1 };
        let r = if j + 1 < n { j + 1 } else { 0 };
        if hist[j] > hist[l] && hist[j] > hist[r] && hist[j] >= thr {
            let denom = hist[l] - 2.0 * hist[j] + hist[r];
            let mut bin = j as f32 + 0.5 * (hist[l] - hist[r]) / denom;
            if bin < 0.0 {
                bin += n as f32;
            } else if bin >= n as f32 {
                bin -= n as f32;
            }
            out.push(bin * 360.0 / n as f32);
        }
    }
    out
}

/// The normalised float descriptor (unit L2 norm after the 0.2 clamp, or all zeros where the
/// patch has no gradient) at (x, y) in octave pixels, orientation `ori_deg` (counter-clockwise
/// on screen) and keypoint sigma `scl` in octave pixels.
pub(crate) fn float_descriptor(
    img: &Plane,
    x: f32,
    y: f32,
    ori_deg: f32,
    scl: f32,
) -> [f32; DESCRIPTOR_LEN] {
    let (cx, cy) = (x.round() as isize, y.round() as isize);
    let (cos_t, sin_t) = (ori_deg.to_radians().cos(), ori_deg.to_radians().sin());
    let bins_per_deg = N as f32 / 360.0;
    let exp_scale = -1.0 / (D as f32 * D as f32 * 0.5);
    let hist_width = DESCR_SCL_FCTR * scl;
    let (w, h) = (img.width as isize, img.height as isize);
    let max_radius = ((w * w + h * h) as f32).sqrt();
    let radius = (hist_width * std::f32::consts::SQRT_2 * (D as f32 + 1.0) * 0.5)
        .round()
        .min(max_radius) as isize;
    let (cos_t, sin_t) = (cos_t / hist_width, sin_t / hist_width);
    // (D + 2) x (D + 2) x (N + 2) with a guard cell on each side for trilinear spill-over.
    let mut hist = [0.0f32; (D + 2) * (D + 2) * (N + 2)];
    let half = D as f32 / 2.0 - 0.5;
    for i in -radius..=radius {
        let r = cy + i;
        if r <= 0 || r >= h - 1 {
            continue;
        }
        for j in -radius..=radius {
            let c = cx + j;
            if c <= 0 || c >= w - 1 {
                continue;
            }
            let c_rot = j as f32 * cos_t - i as f32 * sin_t;
            let r_rot = j as f32 * sin_t + i as f32 * cos_t;
            let rbin = r_rot + half;
            let cbin = c_rot + half;
            if rbin <= -1.0 || rbin >= D as f32 || cbin <= -1.0 || cbin >= D as f32 {
                continue;
            }
            let (cu, ru) = (c as usize, r as usize);
            let dx = img.at(cu + 1, ru) - img.at(cu - 1, ru);
            let dy = img.at(cu, ru - 1) - img.at(cu, ru + 1);
            let weight = ((c_rot * c_rot + r_rot * r_rot) * exp_scale).exp();
            let mag = (dx * dx + dy * dy).sqrt() * weight;
            if mag == 0.0 {
                continue;
            }
            let mut ori = dy.atan2(dx).to_degrees();
            if ori < 0.0 {
                ori += 360.0;
            }
            let obin = (ori - ori_deg) * bins_per_deg;
            let (r0, c0, o0) = (rbin.floor(), cbin.floor(), obin.floor());
            let (fr, fc, fo) = (rbin - r0, cbin - c0, obin - o0);
            let mut o0 = o0 as isize;
            let n = N as isize;
            if o0 < 0 {
                o0 += n;
            }
            if o0 >= n {
                o0 -= n;
            }
            let (r0, c0) = (r0 as isize, c0 as isize);
            for (dr, wr) in [(0, 1.0 - fr), (1, fr)] {
                for (dc, wc) in [(0, 1.0 - fc), (1, fc)] {
                    let base = (((r0 + 1 + dr) * (D as isize + 2) + c0 + 1 + dc) * (N as isize + 2)
                        + o0) as usize;
                    let v = mag * wr * wc;
                    hist[base] += v * (1.0 - fo);
                    hist[base + 1] += v * fo;
                }
            }
        }
    }
    let mut dst = [0.0f32; DESCRIPTOR_LEN];
    for i in 0..D {
        for j in 0..D {
            let base = ((i + 1) * (D + 2) + j + 1) * (N + 2);
            // Fold the wrap-around orientation bins back.
            hist[base] += hist[base + N];
            hist[base + 1] += hist[base + N + 1];
            for k in 0..N {
                dst[(i * D + j) * N + k] = hist[base + k];
            }
        }
    }
    normalise_clamp(&mut dst);
    dst
}

/// L2-normalise, clamp entries at 0.2 and renormalise (Lowe 2004 section 6.1). An all-zero
/// vector stays zero.
pub(crate) fn normalise_clamp(v: &mut [f32; DESCRIPTOR_LEN]) {
    let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    if norm <= f32::EPSILON {
        v.fill(0.0);
        return;
    }
    let thr = norm * DESCR_MAG_THR;
    v.iter_mut().for_each(|x| *x = x.min(thr));
    let norm2 = v
        .iter()
        .map(|x| x * x)
        .sum::<f32>()
        .sqrt()
        .max(f32::EPSILON);
    v.iter_mut().for_each(|x| *x /= norm2);
}

/// Rounds a normalised descriptor to bytes (x512, saturating), as OpenCV and the Beobot
/// database store it.
pub(crate) fn quantise(v: &[f32; DESCRIPTOR_LEN]) -> [u8; DESCRIPTOR_LEN] {
    let mut out = [0u8; DESCRIPTOR_LEN];
    for (o, &x) in out.iter_mut().zip(v) {
        *o = (x * INT_DESCR_FCTR).round().clamp(0.0, 255.0) as u8;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_peak_histogram_gives_one_refined_orientation() {
        let mut h = vec![0.0f32; 36];
        h[10] = 10.0;
        h[9] = 5.0;
        h[11] = 5.0;
        assert_eq!(dominant_orientations(&h, 0.8), vec![100.0]);
        // Asymmetric neighbours shift the parabola vertex toward the larger one:
        // 10 + 0.5 * (8 - 2) / (8 - 20 + 2) = 9.7 bins = 97 degrees.
        h[9] = 8.0;
        h[11] = 2.0;
        let o = dominant_orientations(&h, 0.8);
        assert_eq!(o.len(), 1);
        assert!((o[0] - 97.0).abs() < 1e-4, "{o:?}");
    }

    #[test]
    fn secondary_peak_above_ratio_is_kept() {
        let mut h = vec![0.0f32; 36];
        h[3] = 10.0;
        h[20] = 8.5;
        h[30] = 7.9;
        let o = dominant_orientations(&h, 0.8);
        assert_eq!(o, vec![30.0, 200.0]);
        assert!(dominant_orientations(&[0.0; 36], 0.8).is_empty());
    }

    #[test]
    fn clamp_keeps_unit_norm() {
        let mut v = [0.0f32; DESCRIPTOR_LEN];
        v[0] = 10.0;
        v[1] = 1.0;
        normalise_clamp(&mut v);
        let n: f32 = v.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((n - 1.0).abs() < 1e-5);
        // 10 is clamped to 0.2 * sqrt(101) = 2.00998, then both renormalised.
        let c = 0.2 * 101f32.sqrt();
        assert!((v[0] - c / (c * c + 1.0).sqrt()).abs() < 1e-5);
        assert_eq!(
            quantise(&v)[1],
            (512.0 / (c * c + 1.0).sqrt()).round() as u8
        );
    }
}
