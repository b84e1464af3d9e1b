//! Geometric verification of keypoint matches: RANSAC (Fischler & Bolles 1981) for a 2-D
//! affine transform (3-point samples, least-squares refit) and a homography (4-point samples,
//! Hartley-normalized DLT refit), plus the dissertation's acceptance rule for a landmark match:
//! at least 3 keypoint matches "in a proper affine configuration" (dissertation 5.2.1; Lowe 2004, section 7.3).
//!
//! Matrices are nalgebra `Matrix3<f64>` acting on homogeneous pixel coordinates
//! `(x, y, 1)` of the source image and giving the destination image's; for an affine fit the
//! last row is `(0, 0, 1)`. The RNG is the caller's (seed it in tests).

use nalgebra::{Matrix3, Point2, SMatrix, SymmetricEigen, Vector3};
use rand::{Rng, RngExt};

use crate::VisionError;

/// Parameters of [`ransac_affine`] and [`ransac_homography`]. `Default` is OpenCV's
/// `findHomography(RANSAC)`: 3 px reprojection threshold, 2000 iterations, 0.995 confidence.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RansacParams {
    /// Largest destination-image distance of an inlier from its prediction, pixels (finite,
    /// > 0).
    pub threshold_px: f32,
    /// Most hypotheses drawn, `1..=`[`MAX_ITERATIONS`].
    pub max_iterations: usize,
    /// Stop early once the chance of having missed an all-inlier sample is below
    /// `1 - confidence` (in (0, 1)).
    pub confidence: f64,
}

/// Largest accepted [`RansacParams::max_iterations`]: 500 times OpenCV's 2000, far beyond
/// what any inlier ratio needs, and a bound on the time an unchecked count could take.
pub const MAX_ITERATIONS: usize = 1_000_000;

impl Default for RansacParams {
    fn default() -> Self {
        Self {
            threshold_px: 3.0,
            max_iterations: 2000,
            confidence: 0.995,
        }
    }
}

impl AcceptanceParams {
    /// Checks the fields: `max_scale` and `max_anisotropy` finite and ≥ 1, `min_spread_px`
    /// finite and ≥ 0.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), VisionError> {
        use crate::numeric::in_range;
        in_range("max_scale", self.max_scale, 1.0, f64::MAX)?;
        in_range("max_anisotropy", self.max_anisotropy, 1.0, f64::MAX)?;
        in_range("min_spread_px", self.min_spread_px, 0.0, f64::MAX)?;
        Ok(())
    }
}

/// The acceptance rule for a region match. `Default` encodes the dissertation's "at least 3
/// keypoints in a proper affine configuration" (5.2.1) with our reading of "proper": no
/// mirror image, scale between 1/4 and 4, anisotropy at most 3, and inliers that span an
/// area rather than a line. The dissertation leaves those bounds out; these are Lowe's (2004
/// section 7.3) practice of rejecting degenerate affine solutions.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct AcceptanceParams {
    /// Fewest inliers (3).
    pub min_inliers: usize,
    /// Largest singular value of the linear part, and inverse of the smallest (4).
    pub max_scale: f64,
    /// Largest ratio of the two singular values (3).
    pub max_anisotropy: f64,
    /// Smallest standard deviation of the inliers along their thinnest direction, source
    /// pixels (1.0): collinear or coincident inliers do not pin down an affine map.
    pub min_spread_px: f64,
}

impl Default for AcceptanceParams {
    fn default() -> Self {
        Self {
            min_inliers: 3,
            max_scale: 4.0,
            max_anisotropy: 3.0,
            min_spread_px: 1.0,
        }
    }
}

/// A transform and the indices of the correspondences consistent with it.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TransformFit {
    /// Source-to-destination transform on homogeneous pixel coordinates.
    pub matrix: Matrix3<f64>,
    /// Indices (into the correspondence lists) within the threshold, ascending.
    pub inliers: Vec<usize>,
}

/// Applies a homogeneous transform to a point; `None` when it maps to infinity.
#[must_use]
pub fn apply(m: &Matrix3<f64>, p: Point2<f32>) -> Option<Point2<f64>> {
    let v = m * Vector3::new(f64::from(p.x), f64::from(p.y), 1.0);
    (v.z.abs() > 1e-12).then(|| Point2::new(v.x / v.z, v.y / v.z))
}

fn check_inputs(src: &[Point2<f32>], dst: &[Point2<f32>]) -> Result<(), VisionError> {
    if src.len() != dst.len() {
        return Err(VisionError::SizeMismatch {
            expected: (src.len() as u32, 1),
            actual: (dst.len() as u32, 1),
        });
    }
    if src
        .iter()
        .chain(dst)
        .any(|p| !(p.x.is_finite() && p.y.is_finite()))
    {
        return Err(VisionError::NonFinite);
    }
    Ok(())
}

pub(crate) fn check_params(p: &RansacParams) -> Result<(), VisionError> {
    let bad = |name, reason: &str| {
        Err(VisionError::InvalidParameter {
            name,
            reason: reason.to_string(),
        })
    };
    if !(p.threshold_px.is_finite() && p.threshold_px > 0.0) {
        return bad("threshold_px", "must be finite and > 0");
    }
    if p.max_iterations == 0 || p.max_iterations > MAX_ITERATIONS {
        return bad("max_iterations", "must be in 1..=1000000");
    }
    if !(p.confidence > 0.0 && p.confidence < 1.0) {
        return bad("confidence", "must be in (0, 1)");
    }
    Ok(())
}

/// Least-squares affine transform mapping `src` to `dst` (at least 3 non-collinear pairs;
/// `None` otherwise).
///
/// # Example
/// ```
/// use beobot_vision::ransac::fit_affine;
/// use nalgebra::Point2;
/// let src = [Point2::new(0.0, 0.0), Point2::new(1.0, 0.0), Point2::new(0.0, 1.0)];
/// let dst = [Point2::new(5.0, 1.0), Point2::new(7.0, 1.0), Point2::new(5.0, 3.0)];
/// let m = fit_affine(&src, &dst).unwrap();
/// assert!((m[(0, 0)] - 2.0).abs() < 1e-9 && (m[(0, 2)] - 5.0).abs() < 1e-9);
/// assert!((m[(1, 1)] - 2.0).abs() < 1e-9 && (m[(1, 2)] - 1.0).abs() < 1e-9);
/// ```
#[must_use]
pub fn fit_affine(src: &[Point2<f32>], dst: &[Point2<f32>]) -> Option<Matrix3<f64>> {
    if src.len() < 3 || src.len() != dst.len() {
        return None;
    }
    // Center both sets so the 2x2 normal equations are well conditioned.
    let n = src.len() as f64;
    let cs = src.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + f64::from(p.x), a.1 + f64::from(p.y))
    });
    let cd = dst.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + f64::from(p.x), a.1 + f64::from(p.y))
    });
    let (sx, sy, dx, dy) = (cs.0 / n, cs.1 / n, cd.0 / n, cd.1 / n);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    let (mut ux, mut uy, mut vx, mut vy) = (0.0, 0.0, 0.0, 0.0);
    for (p, q) in src.iter().zip(dst) {
        let (x, y) = (f64::from(p.x) - sx, f64::from(p.y) - sy);
        let (u, v) = (f64::from(q.x) - dx, f64::from(q.y) - dy);
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
        ux += u * x;
        uy += u * y;
        vx += v * x;
        vy += v * y;
    }
    let det = sxx * syy - sxy * sxy;
    let scale = (sxx + syy).max(1e-12);
    if det.abs() <= 1e-9 * scale * scale {
        return None;
    }
    let a = (ux * syy - uy * sxy) / det;
    let b = (uy * sxx - ux * sxy) / det;
    let c = (vx * syy - vy * sxy) / det;
    let d = (vy * sxx - vx * sxy) / det;
    let tx = dx - a * sx - b * sy;
    let ty = dy - c * sx - d * sy;
    Some(Matrix3::new(a, b, tx, c, d, ty, 0.0, 0.0, 1.0))
}

/// Hartley normalization: translate the centroid to 0 and scale the mean distance to sqrt 2.
fn normalizer(pts: &[Point2<f32>]) -> Option<Matrix3<f64>> {
    let n = pts.len() as f64;
    let (mx, my) = pts.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + f64::from(p.x), a.1 + f64::from(p.y))
    });
    let (mx, my) = (mx / n, my / n);
    let md = pts
        .iter()
        .map(|p| (f64::from(p.x) - mx).hypot(f64::from(p.y) - my))
        .sum::<f64>()
        / n;
    if md <= 1e-12 {
        return None;
    }
    let s = std::f64::consts::SQRT_2 / md;
    Some(Matrix3::new(
        s,
        0.0,
        -s * mx,
        0.0,
        s,
        -s * my,
        0.0,
        0.0,
        1.0,
    ))
}

/// Homography mapping `src` to `dst` by the normalized direct linear transform (at least 4
/// pairs in general position; `None` for degenerate sets). Least squares in the algebraic
/// error for more than 4 pairs.
#[must_use]
pub fn fit_homography(src: &[Point2<f32>], dst: &[Point2<f32>]) -> Option<Matrix3<f64>> {
    if src.len() < 4 || src.len() != dst.len() {
        return None;
    }
    let ts = normalizer(src)?;
    let td = normalizer(dst)?;
    let mut ata = SMatrix::<f64, 9, 9>::zeros();
    for (p, q) in src.iter().zip(dst) {
        let a = ts * Vector3::new(f64::from(p.x), f64::from(p.y), 1.0);
        let b = td * Vector3::new(f64::from(q.x), f64::from(q.y), 1.0);
        let (x, y, u, v) = (a.x, a.y, b.x, b.y);
        let r1 = [-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u];
        let r2 = [0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v];
        for r in [r1, r2] {
            for i in 0..9 {
                for j in 0..9 {
                    ata[(i, j)] += r[i] * r[j];
                }
            }
        }
    }
    let eig = SymmetricEigen::new(ata);
    let (k, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let h = eig.eigenvectors.column(k);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let m = td.try_inverse()? * hn * ts;
    let z = m[(2, 2)];
    if z.abs() < 1e-12 || !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    // Degenerate when the recovered map collapses the plane.
    let m = m / z;
    (m.determinant().abs() > 1e-12).then_some(m)
}

fn cross(o: Point2<f32>, a: Point2<f32>, b: Point2<f32>) -> f64 {
    let (ax, ay) = (f64::from(a.x - o.x), f64::from(a.y - o.y));
    let (bx, by) = (f64::from(b.x - o.x), f64::from(b.y - o.y));
    ax * by - ay * bx
}

/// True when three points are (nearly) on one line: triangle area under 0.5 px^2.
fn collinear(a: Point2<f32>, b: Point2<f32>, c: Point2<f32>) -> bool {
    cross(a, b, c).abs() < 1.0
}

fn sample<R: Rng + ?Sized>(n: usize, k: usize, rng: &mut R, out: &mut Vec<usize>) {
    out.clear();
    while out.len() < k {
        let i = rng.random_range(0..n);
        if !out.contains(&i) {
            out.push(i);
        }
    }
}

fn inliers_of(
    m: &Matrix3<f64>,
    src: &[Point2<f32>],
    dst: &[Point2<f32>],
    thr: f64,
) -> (Vec<usize>, f64) {
    let thr2 = thr * thr;
    let mut idx = Vec::new();
    let mut err = 0.0;
    for (i, (p, q)) in src.iter().zip(dst).enumerate() {
        if let Some(r) = apply(m, *p) {
            let e = (r.x - f64::from(q.x)).powi(2) + (r.y - f64::from(q.y)).powi(2);
            if e <= thr2 {
                idx.push(i);
                err += e;
            }
        }
    }
    (idx, err)
}

fn ransac<R: Rng + ?Sized>(
    src: &[Point2<f32>],
    dst: &[Point2<f32>],
    params: &RansacParams,
    rng: &mut R,
    k: usize,
    degenerate: impl Fn(&[Point2<f32>]) -> bool,
    fit: impl Fn(&[Point2<f32>], &[Point2<f32>]) -> Option<Matrix3<f64>>,
) -> Result<Option<TransformFit>, VisionError> {
    check_inputs(src, dst)?;
    check_params(params)?;
    let n = src.len();
    if n < k {
        return Ok(None);
    }
    let thr = f64::from(params.threshold_px);
    let mut best: Option<(Vec<usize>, f64, Matrix3<f64>)> = None;
    let mut needed = params.max_iterations;
    let mut it = 0;
    let mut s = Vec::with_capacity(k);
    let (mut ps, mut qs) = (Vec::with_capacity(k), Vec::with_capacity(k));
    while it < needed.min(params.max_iterations) {
        it += 1;
        sample(n, k, rng, &mut s);
        ps.clear();
        qs.clear();
        ps.extend(s.iter().map(|&i| src[i]));
        qs.extend(s.iter().map(|&i| dst[i]));
        if degenerate(&ps) || degenerate(&qs) {
            continue;
        }
        let Some(m) = fit(&ps, &qs) else { continue };
        let (idx, err) = inliers_of(&m, src, dst, thr);
        let better = match &best {
            None => idx.len() >= k,
            Some((bi, be, _)) => idx.len() > bi.len() || (idx.len() == bi.len() && err < *be),
        };
        if better {
            let w = idx.len() as f64 / n as f64;
            let p_fail = 1.0 - w.powi(k as i32);
            needed = if p_fail <= f64::EPSILON {
                0
            } else {
                let v = (1.0 - params.confidence).ln() / p_fail.ln();
                if v.is_finite() {
                    v.ceil().max(1.0) as usize
                } else {
                    params.max_iterations
                }
            };
            best = Some((idx, err, m));
        }
    }
    let Some((mut idx, _, mut m)) = best else {
        return Ok(None);
    };
    // Refit on all inliers twice: the refit can gain inliers the sample's fit missed.
    for _ in 0..2 {
        let ps: Vec<Point2<f32>> = idx.iter().map(|&i| src[i]).collect();
        let qs: Vec<Point2<f32>> = idx.iter().map(|&i| dst[i]).collect();
        let Some(r) = fit(&ps, &qs) else { break };
        let (ri, _) = inliers_of(&r, src, dst, thr);
        if ri.len() < idx.len() {
            break;
        }
        (idx, m) = (ri, r);
    }
    Ok(Some(TransformFit {
        matrix: m,
        inliers: idx,
    }))
}

/// RANSAC for an affine transform from `src` to `dst` (index-aligned correspondences).
/// `Ok(None)` when fewer than 3 pairs or no non-degenerate sample was found.
///
/// Errors: [`VisionError::SizeMismatch`] for lists of different length,
/// [`VisionError::NonFinite`] for NaN or infinite coordinates,
/// [`VisionError::InvalidParameter`] for bad params.
pub fn ransac_affine<R: Rng + ?Sized>(
    src: &[Point2<f32>],
    dst: &[Point2<f32>],
    params: &RansacParams,
    rng: &mut R,
) -> Result<Option<TransformFit>, VisionError> {
    ransac(
        src,
        dst,
        params,
        rng,
        3,
        |p| collinear(p[0], p[1], p[2]),
        fit_affine,
    )
}

/// RANSAC for a homography from `src` to `dst`; samples with three collinear points are
/// skipped. `Ok(None)` when fewer than 4 pairs or nothing was found. Errors as
/// [`ransac_affine`].
///
/// # Example
/// ```
/// use beobot_vision::ransac::{ransac_homography, RansacParams};
/// use nalgebra::Point2;
/// use rand::SeedableRng;
/// let src: Vec<Point2<f32>> = (0..20).map(|i| Point2::new((i % 5) as f32 * 10.0, (i / 5) as f32 * 10.0)).collect();
/// let dst: Vec<Point2<f32>> = src.iter().map(|p| Point2::new(p.x + 3.0, p.y - 2.0)).collect();
/// let mut rng = rand::rngs::StdRng::seed_from_u64(0);
/// let fit = ransac_homography(&src, &dst, &RansacParams::default(), &mut rng).unwrap().unwrap();
/// assert_eq!(fit.inliers.len(), 20);
/// assert!((fit.matrix[(0, 2)] - 3.0).abs() < 1e-6);
/// ```
pub fn ransac_homography<R: Rng + ?Sized>(
    src: &[Point2<f32>],
    dst: &[Point2<f32>],
    params: &RansacParams,
    rng: &mut R,
) -> Result<Option<TransformFit>, VisionError> {
    let degenerate = |p: &[Point2<f32>]| {
        collinear(p[0], p[1], p[2])
            || collinear(p[0], p[1], p[3])
            || collinear(p[0], p[2], p[3])
            || collinear(p[1], p[2], p[3])
    };
    ransac(src, dst, params, rng, 4, degenerate, fit_homography)
}

/// The dissertation's acceptance rule (5.2.1): `fit` (an affine fit of `src` points) has at
/// least `min_inliers` inliers in a proper affine configuration (see [`AcceptanceParams`]).
/// False for parameters that fail [`AcceptanceParams::validate`] (a NaN bound must not
/// accept everything) and for a non-finite matrix.
#[must_use]
pub fn is_proper_affine(
    fit: &TransformFit,
    src: &[Point2<f32>],
    params: &AcceptanceParams,
) -> bool {
    if params.validate().is_err() || fit.matrix.iter().any(|v| !v.is_finite()) {
        return false;
    }
    if fit.inliers.len() < params.min_inliers.max(3) {
        return false;
    }
    let m = &fit.matrix;
    let a = nalgebra::Matrix2::new(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
    if a.determinant() <= 0.0 {
        return false;
    }
    let sv = a.singular_values();
    let (s1, s2) = (sv[0].max(sv[1]), sv[0].min(sv[1]));
    if s1 > params.max_scale || s2 < 1.0 / params.max_scale || s1 > params.max_anisotropy * s2 {
        return false;
    }
    let pts: Vec<Point2<f32>> = fit
        .inliers
        .iter()
        .filter_map(|&i| src.get(i).copied())
        .collect();
    if pts.len() < 3 {
        return false;
    }
    let n = pts.len() as f64;
    let (mx, my) = pts.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + f64::from(p.x), a.1 + f64::from(p.y))
    });
    let (mx, my) = (mx / n, my / n);
    let (mut cxx, mut cxy, mut cyy) = (0.0, 0.0, 0.0);
    for p in &pts {
        let (x, y) = (f64::from(p.x) - mx, f64::from(p.y) - my);
        cxx += x * x;
        cxy += x * y;
        cyy += y * y;
    }
    let (cxx, cxy, cyy) = (cxx / n, cxy / n, cyy / n);
    // Smallest eigenvalue of the 2x2 covariance.
    let tr = cxx + cyy;
    let disc = ((cxx - cyy).powi(2) + 4.0 * cxy * cxy).sqrt();
    let lmin = 0.5 * (tr - disc);
    lmin.max(0.0).sqrt() >= params.min_spread_px
}

#[cfg(test)]
#[path = "ransac_tests.rs"]
mod tests;
