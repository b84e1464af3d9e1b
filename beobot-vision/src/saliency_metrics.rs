//! Saliency evaluation against human fixations (Bylinskii, Judd, Oliva, Torralba & Durand,
//! "What do different evaluation metrics tell us about saliency models?", PAMI 2019, and the
//! MIT Saliency Benchmark code), and the two simple baselines a model has to beat: a centerd
//! Gaussian and spectral-residual saliency (Hou & Zhang, CVPR 2007).
//!
//! Maps are plain `f64` slices of one size, row-major. Location-based metrics ([`auc_judd`],
//! [`nss`]) take fixation points as pixel indices; distribution-based ones ([`cc`], [`kl`],
//! [`sim`]) take a human fixation-density map.

use crate::VisionError;
use crate::pyramid::FloatImage;

fn check_pair(a: &[f64], b: &[f64]) -> Result<(), VisionError> {
    if a.is_empty() {
        return Err(VisionError::EmptyImage {
            width: 0,
            height: 0,
        });
    }
    if a.len() != b.len() {
        return Err(VisionError::SizeMismatch {
            expected: (a.len() as u32, 1),
            actual: (b.len() as u32, 1),
        });
    }
    if a.iter().chain(b).any(|v| !v.is_finite()) {
        return Err(VisionError::NonFinite);
    }
    Ok(())
}

fn check_fixations(map: &[f64], fixations: &[usize]) -> Result<(), VisionError> {
    if map.is_empty() {
        return Err(VisionError::EmptyImage {
            width: 0,
            height: 0,
        });
    }
    if map.iter().any(|v| !v.is_finite()) {
        return Err(VisionError::NonFinite);
    }
    if fixations.is_empty() || fixations.iter().any(|&i| i >= map.len()) {
        return Err(VisionError::InvalidParameter {
            name: "fixations",
            reason: "need at least one fixation, each a pixel index inside the map".into(),
        });
    }
    Ok(())
}

/// AUC-Judd: thresholds at the saliency of every fixated pixel; true-positive rate = share of
/// fixated pixels at or above the threshold, false-positive rate = share of the other pixels
/// at or above it; area by the trapezoid rule from (0, 0) to (1, 1). 0.5 is chance. Equal
/// values are one threshold (the benchmark breaks ties with a tiny random jitter instead).
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::NonFinite`], [`VisionError::InvalidParameter`]
/// for no fixations or an index outside the map.
///
/// # Example
/// ```
/// use beobot_vision::saliency_metrics::auc_judd;
/// // The fixated pixel is the most salient: perfect separation.
/// assert_eq!(auc_judd(&[0.0, 0.1, 0.9, 0.2], &[2]).unwrap(), 1.0);
/// ```
pub fn auc_judd(map: &[f64], fixations: &[usize]) -> Result<f64, VisionError> {
    check_fixations(map, fixations)?;
    let mut fixated = vec![false; map.len()];
    for &i in fixations {
        fixated[i] = true;
    }
    // Distinct fixated pixels, as the benchmark's fixation map is binary.
    let mut th: Vec<f64> = (0..map.len())
        .filter(|&i| fixated[i])
        .map(|i| map[i])
        .collect();
    th.sort_by(|a, b| b.total_cmp(a));
    let n_fix = th.len();
    let n_pix = map.len();
    if n_pix == n_fix {
        return Ok(0.5);
    }
    let mut all: Vec<f64> = map.to_vec();
    all.sort_by(|a, b| b.total_cmp(a));
    let (mut area, mut prev_tp, mut prev_fp) = (0.0, 0.0, 0.0);
    let mut above = 0usize; // pixels with value >= current threshold
    for (k, &t) in th.iter().enumerate() {
        // Equal fixated values are one threshold (the benchmark jitters the map instead).
        if th.get(k + 1) == Some(&t) {
            continue;
        }
        while above < n_pix && all[above] >= t {
            above += 1;
        }
        let tp = (k + 1) as f64 / n_fix as f64;
        let fp = (above.saturating_sub(k + 1)) as f64 / (n_pix - n_fix) as f64;
        area += (fp - prev_fp) * (tp + prev_tp) / 2.0;
        (prev_tp, prev_fp) = (tp, fp);
    }
    area += (1.0 - prev_fp) * (1.0 + prev_tp) / 2.0;
    Ok(area)
}

/// Normalized scanpath saliency: mean of the z-scored map (population mean, sample standard
/// deviation) at the fixations. 0 is chance; a flat map scores 0.
///
/// # Errors
/// As [`auc_judd`].
///
/// # Example
/// ```
/// use beobot_vision::saliency_metrics::nss;
/// let m = [0.0, 0.0, 0.0, 4.0];
/// // mean 1, std sqrt(4) = 2: z at the peak = 1.5.
/// assert!((nss(&m, &[3]).unwrap() - 1.5).abs() < 1e-12);
/// ```
pub fn nss(map: &[f64], fixations: &[usize]) -> Result<f64, VisionError> {
    check_fixations(map, fixations)?;
    let n = map.len() as f64;
    let mean = map.iter().sum::<f64>() / n;
    let var = map.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    if var <= 0.0 {
        return Ok(0.0);
    }
    let sd = var.sqrt();
    Ok(fixations.iter().map(|&i| (map[i] - mean) / sd).sum::<f64>() / fixations.len() as f64)
}

/// Pearson correlation of two maps (0 when either is flat).
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::SizeMismatch`], [`VisionError::NonFinite`].
///
/// # Example
/// ```
/// use beobot_vision::saliency_metrics::cc;
/// assert!((cc(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]).unwrap() - 1.0).abs() < 1e-12);
/// ```
pub fn cc(a: &[f64], b: &[f64]) -> Result<f64, VisionError> {
    check_pair(a, b)?;
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    Ok(if saa == 0.0 || sbb == 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    })
}

/// Both maps as distributions: negatives clamped to 0, divided by the sum (uniform if 0).
fn to_dist(v: &[f64]) -> Vec<f64> {
    let s: f64 = v.iter().map(|x| x.max(0.0)).sum();
    if s > 0.0 {
        v.iter().map(|x| x.max(0.0) / s).collect()
    } else {
        vec![1.0 / v.len() as f64; v.len()]
    }
}

/// KL divergence of the model from the human density, `sum p log(eps + p / (q + eps))` with
/// `eps = 2.2e-16` (the benchmark's); lower is better.
///
/// # Errors
/// As [`cc`].
///
/// # Example
/// ```
/// use beobot_vision::saliency_metrics::kl;
/// assert!(kl(&[1.0, 3.0], &[1.0, 3.0]).unwrap().abs() < 1e-9);
/// ```
pub fn kl(human: &[f64], model: &[f64]) -> Result<f64, VisionError> {
    check_pair(human, model)?;
    const EPS: f64 = 2.2e-16;
    let (p, q) = (to_dist(human), to_dist(model));
    Ok(p.iter()
        .zip(&q)
        .map(|(p, q)| p * (EPS + p / (q + EPS)).ln())
        .sum())
}

/// Similarity (histogram intersection) of the two distributions, in `[0, 1]`.
///
/// # Errors
/// As [`cc`].
///
/// # Example
/// ```
/// use beobot_vision::saliency_metrics::sim;
/// assert!((sim(&[1.0, 1.0], &[1.0, 0.0]).unwrap() - 0.5).abs() < 1e-12);
/// ```
pub fn sim(a: &[f64], b: &[f64]) -> Result<f64, VisionError> {
    check_pair(a, b)?;
    let (p, q) = (to_dist(a), to_dist(b));
    Ok(p.iter().zip(&q).map(|(x, y)| x.min(*y)).sum())
}

/// Pseudo-fixations from a fixation-density map, for eye-tracking sets that publish only
/// density maps: `n` pixels drawn with probability proportional to the density (inverse-CDF
/// sampling at the stratified quantiles `(i + 0.5) / n`, so the result is deterministic).
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::NonFinite`], [`VisionError::InvalidParameter`]
/// for `n == 0` or a density without positive mass.
///
/// # Example
/// ```
/// use beobot_vision::saliency_metrics::fixations_from_density;
/// let f = fixations_from_density(&[0.0, 1.0, 0.0, 3.0], 4).unwrap();
/// assert_eq!(f, vec![1, 3, 3, 3]);
/// ```
pub fn fixations_from_density(density: &[f64], n: usize) -> Result<Vec<usize>, VisionError> {
    if density.is_empty() {
        return Err(VisionError::EmptyImage {
            width: 0,
            height: 0,
        });
    }
    if density.iter().any(|v| !v.is_finite()) {
        return Err(VisionError::NonFinite);
    }
    let total: f64 = density.iter().map(|v| v.max(0.0)).sum();
    if n == 0 || total <= 0.0 {
        return Err(VisionError::InvalidParameter {
            name: "density",
            reason: "need n >= 1 and a density with positive mass".into(),
        });
    }
    let mut out = Vec::with_capacity(n);
    let (mut i, mut cum) = (0usize, density[0].max(0.0));
    for k in 0..n {
        let q = (k as f64 + 0.5) / n as f64 * total;
        while cum < q && i + 1 < density.len() {
            i += 1;
            cum += density[i].max(0.0);
        }
        out.push(i);
    }
    Ok(out)
}

/// A centerd Gaussian of standard deviation `sigma` times each side (the center-bias
/// baseline; `sigma = 0.25` is common), row-major `w * h` values with peak 1.
///
/// # Example
/// ```
/// let g = beobot_vision::saliency_metrics::center_gaussian(3, 3, 0.25);
/// assert_eq!(g[4], 1.0);
/// assert!(g[0] < g[1]);
/// ```
#[must_use]
pub fn center_gaussian(w: u32, h: u32, sigma: f64) -> Vec<f64> {
    let (sx, sy) = (w as f64 * sigma, h as f64 * sigma);
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    (0..h)
        .flat_map(|y| {
            (0..w).map(move |x| {
                let dx = (x as f64 - cx) / sx;
                let dy = (y as f64 - cy) / sy;
                (-(dx * dx + dy * dy) / 2.0).exp()
            })
        })
        .collect()
}

/// In-place DFT of `n` complex values spaced `stride` apart (`inverse` flips the sign; no
/// scaling). O(n^2), fine for the 64-px images spectral residual works on.
fn dft_line(re: &mut [f64], im: &mut [f64], idx: &[usize], inverse: bool) {
    let n = idx.len();
    let s = if inverse { 1.0 } else { -1.0 };
    let (xr, xi): (Vec<f64>, Vec<f64>) = idx.iter().map(|&i| (re[i], im[i])).unzip();
    let tw: Vec<(f64, f64)> = (0..n)
        .map(|k| {
            let a = s * 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            (a.cos(), a.sin())
        })
        .collect();
    for (k, &o) in idx.iter().enumerate() {
        let (mut ar, mut ai) = (0.0, 0.0);
        for t in 0..n {
            let (c, sn) = tw[(k * t) % n];
            ar += xr[t] * c - xi[t] * sn;
            ai += xr[t] * sn + xi[t] * c;
        }
        re[o] = ar;
        im[o] = ai;
    }
}

fn dft2(re: &mut [f64], im: &mut [f64], w: usize, h: usize, inverse: bool) {
    for y in 0..h {
        let idx: Vec<usize> = (y * w..(y + 1) * w).collect();
        dft_line(re, im, &idx, inverse);
    }
    for x in 0..w {
        let idx: Vec<usize> = (0..h).map(|y| y * w + x).collect();
        dft_line(re, im, &idx, inverse);
    }
}

/// Spectral-residual saliency (Hou & Zhang 2007) of a grey image: the image resized so its
/// width is 64 px, log amplitude spectrum minus its 3x3 mean, inverse transform with the
/// original phase, squared magnitude, Gaussian blur (sigma 2.5 px at 64 px, about the
/// paper's 8 px at its scale). Returned at the 64-px working size.
///
/// # Errors
/// [`VisionError::EmptyImage`]; [`VisionError::NonFinite`].
///
/// # Example
/// ```
/// use beobot_vision::saliency_metrics::spectral_residual;
/// use beobot_vision::pyramid::FloatImage;
/// let mut img = FloatImage::from_pixel(128, 96, image::Luma([50.0]));
/// for y in 40..50 { for x in 90..100 { img.put_pixel(x, y, image::Luma([250.0])); } }
/// let s = spectral_residual(&img).unwrap();
/// assert_eq!(s.dimensions(), (64, 48));
/// let best = (0..s.width() * s.height()).max_by(|&a, &b| {
///     s.as_raw()[a as usize].total_cmp(&s.as_raw()[b as usize])
/// }).unwrap();
/// let (bx, by) = (best % 64, best / 64);
/// assert!((40..54).contains(&bx) && (16..28).contains(&by), "{bx} {by}");
/// ```
pub fn spectral_residual(grey: &FloatImage) -> Result<FloatImage, VisionError> {
    crate::pyramid::check_image(grey)?;
    let w = 64usize;
    let h = ((grey.height() as f64 * 64.0 / grey.width() as f64).round() as usize).max(1);
    let small = crate::pyramid::resize_bilinear(grey, w as u32, h as u32)?;
    let mut re: Vec<f64> = small.as_raw().iter().map(|&v| f64::from(v)).collect();
    let mut im = vec![0.0f64; w * h];
    dft2(&mut re, &mut im, w, h, false);
    let amp: Vec<f64> = re.iter().zip(&im).map(|(r, i)| r.hypot(*i)).collect();
    let log: Vec<f64> = amp.iter().map(|a| (a + 1e-12).ln()).collect();
    // 3x3 mean with wrap-around (the spectrum is periodic).
    let mut resid = vec![0.0f64; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for dy in [h - 1, 0, 1] {
                for dx in [w - 1, 0, 1] {
                    s += log[((y + dy) % h) * w + (x + dx) % w];
                }
            }
            resid[y * w + x] = log[y * w + x] - s / 9.0;
        }
    }
    for i in 0..w * h {
        let e = resid[i].exp();
        let (c, s) = if amp[i] > 0.0 {
            (re[i] / amp[i], im[i] / amp[i])
        } else {
            (1.0, 0.0)
        };
        re[i] = e * c;
        im[i] = e * s;
    }
    dft2(&mut re, &mut im, w, h, true);
    let mag: Vec<f32> = re
        .iter()
        .zip(&im)
        .map(|(r, i)| (r * r + i * i) as f32)
        .collect();
    let mut out = vec![0.0f32; w * h];
    crate::normalize::gaussian_blur_raw(&mag, w, h, 2.5, w.min(h) / 2, &mut out);
    Ok(FloatImage::from_raw(w as u32, h as u32, out).expect("size"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auc_hand_values() {
        // Map 4 3 2 1; fixation on the value-3 pixel: threshold 3 -> tp 1, fp 1/3.
        // Area = (1/3) * (1 + 0) / 2 + (2/3) * (1 + 1) / 2 = 1/6 + 2/3 = 5/6.
        let a = auc_judd(&[4.0, 3.0, 2.0, 1.0], &[1]).unwrap();
        assert!((a - 5.0 / 6.0).abs() < 1e-12, "{a}");
        // Fixating the least salient pixel: fp 1 at tp 1 -> 0.5 * 1 = 0.5.
        assert!((auc_judd(&[4.0, 3.0, 2.0, 1.0], &[3]).unwrap() - 0.5).abs() < 1e-12);
        // A flat map is at chance.
        assert!((auc_judd(&[1.0; 10], &[2, 5]).unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn distribution_metrics_hand_values() {
        assert!((cc(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]).unwrap() + 1.0).abs() < 1e-12);
        assert_eq!(cc(&[1.0, 1.0], &[1.0, 2.0]).unwrap(), 0.0);
        // p = (1/2, 1/2), q = (1, 0): KL = 1/2 ln(1/2 / 1) + 1/2 ln(1/2 / eps) > 0.
        assert!(kl(&[1.0, 1.0], &[1.0, 0.0]).unwrap() > 10.0);
        assert!((sim(&[1.0, 3.0], &[1.0, 3.0]).unwrap() - 1.0).abs() < 1e-12);
        assert!(cc(&[1.0], &[1.0, 2.0]).is_err());
        assert!(nss(&[1.0, f64::NAN], &[0]).is_err());
        assert!(auc_judd(&[1.0, 2.0], &[2]).is_err());
        assert!(fixations_from_density(&[0.0, 0.0], 3).is_err());
    }

    #[test]
    fn center_gaussian_prefers_center() {
        let g = center_gaussian(41, 31, 0.25);
        let c = g[15 * 41 + 20];
        assert!((c - 1.0).abs() < 1e-12);
        assert!(g.iter().all(|&v| v <= c && v > 0.0));
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn metric_ranges(map in proptest::collection::vec(0.0f64..10.0, 2..60), seed in any::<u64>()) {
            let n = map.len();
            let fix: Vec<usize> = (0..3).map(|k| ((seed >> (8 * k)) as usize) % n).collect();
            let a = auc_judd(&map, &fix).unwrap();
            prop_assert!((0.0..=1.0).contains(&a));
            let c = cc(&map, &map).unwrap();
            prop_assert!(c == 0.0 || (c - 1.0).abs() < 1e-9);
            let s = sim(&map, &map.iter().rev().copied().collect::<Vec<_>>()).unwrap();
            prop_assert!((0.0..=1.0 + 1e-12).contains(&s));
            prop_assert!(kl(&map, &map).unwrap().abs() < 1e-9);
            // AUC is invariant to a monotone transform of the map.
            let sq: Vec<f64> = map.iter().map(|v| v * v + 1.0).collect();
            prop_assert!((auc_judd(&sq, &fix).unwrap() - a).abs() < 1e-12);
            let f = fixations_from_density(&map.iter().map(|v| v + 0.1).collect::<Vec<_>>(), 7).unwrap();
            prop_assert!(f.len() == 7 && f.iter().all(|&i| i < n) && f.windows(2).all(|p| p[0] <= p[1]));
        }
    }
}
