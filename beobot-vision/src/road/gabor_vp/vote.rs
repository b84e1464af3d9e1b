//! Steps 3-4 of the Gabor VP: the eq. 4.3 vote of the confident pixels over the candidates
//! (dissertation 4.2.2), for a single image and in a sequence.

use nalgebra::Point2;

use super::{GaborCandidates, GaborVpParams, OrientationField, VoteRule};

/// A voter: position and unit edge direction.
#[derive(Debug, Clone, Copy)]
pub(super) struct Voter {
    pub(super) x: f32,
    pub(super) y: f32,
    pub(super) ux: f32,
    pub(super) uy: f32,
}

fn voters(field: &OrientationField, params: &GaborVpParams) -> Vec<Voter> {
    let step = params.voter_step.max(1) as usize;
    // |cos| of the direction's angle from vertical below which a voter is near vertical.
    let min_dx = params.near_vertical_deg.to_radians().sin();
    let mut v = Vec::new();
    for y in (0..field.height as usize).step_by(step) {
        for x in (0..field.width as usize).step_by(step) {
            let i = y * field.width as usize + x;
            if field.confidence[i] > params.min_confidence {
                let (s, c) = field.direction[i].sin_cos();
                if c.abs() < min_dx {
                    continue;
                }
                v.push(Voter {
                    x: x as f32,
                    y: y as f32,
                    ux: c,
                    uy: s,
                });
            }
        }
    }
    v
}

/// The per-candidate constants of [`vote_at`] and [`contribution`].
#[derive(Debug, Clone, Copy)]
pub(super) struct VoteConsts {
    diag: f32,
    r2: f32,
    cos_max: f32,
    reject_below: f32,
    half_disk: bool,
    rule: VoteRule,
}

impl VoteConsts {
    pub(super) fn new(diag: f32, params: &GaborVpParams) -> Self {
        let r = params.radius_fraction * diag;
        let cos_max = params.max_gamma_deg.to_radians().cos();
        // Eq. 4.3 counts only voters within max_gamma of the candidate: a test on squares
        // (with a margin for rounding) skips the others before the square root; the exact
        // test in `contribution` still decides, so the total is the same to the bit.
        let reject_below = if params.rule == VoteRule::Eq43 {
            cos_max * cos_max * (1.0 - 1e-4)
        } else {
            0.0
        };
        Self {
            diag,
            r2: r * r,
            cos_max,
            reject_below,
            half_disk: params.half_disk,
            rule: params.rule,
        }
    }
}

/// The vote of voter `p` for candidate (vx, vy): eq. 4.3 or Kong's rule; `None` when it
/// casts none.
#[inline]
fn contribution(vx: f32, vy: f32, p: &Voter, k: &VoteConsts) -> Option<f32> {
    let (dx, dy) = (p.x - vx, p.y - vy);
    let d2 = dx * dx + dy * dy;
    if k.half_disk && (dy <= 0.0 || d2 > k.r2) || d2 < 1.0 {
        return None;
    }
    let dot = dx * p.ux + dy * p.uy;
    if dot * dot < k.reject_below * d2 {
        return None;
    }
    let dist = d2.sqrt();
    let c = dot.abs() / dist;
    let d = dist / k.diag;
    match k.rule {
        VoteRule::Eq43 => (c >= k.cos_max).then(|| {
            let g = c.min(1.0).acos().to_degrees();
            1.0 / (1.0 + g * d)
        }),
        VoteRule::Kong => {
            let g = c.min(1.0).acos().to_degrees();
            (g <= 5.0 / (1.0 + 2.0 * d)).then(|| 1.0 / (1.0 + (g * d).powi(2)))
        }
    }
}

/// Total vote of all voters for candidate (vx, vy).
pub(super) fn vote_at(
    vx: f32,
    vy: f32,
    voters: &[Voter],
    diag: f32,
    params: &GaborVpParams,
) -> f32 {
    let k = VoteConsts::new(diag, params);
    let mut total = 0.0f32;
    for p in voters {
        if let Some(v) = contribution(vx, vy, p, &k) {
            total += v;
        }
    }
    total
}

/// Totals of eq. 4.3 over a grid of candidates `(xs[i], ys[j])` (`xs` increasing), stored
/// row-major in `totals` (`ys.len() × xs.len()`), the same to the bit as [`vote_at`] on
/// each. Seen from a voter at angle θ, the candidates of row `ys[j]` within the vote's angle
/// γ of its line fill an interval of columns (θ within [γ, 180° − γ]) or all but one (a
/// near-horizontal voter), so each voter visits only those columns, found with γ widened by
/// a quarter degree and a column more on each side, and the exact test still decides.
/// Every candidate adds its voters' votes in voter order, as [`vote_at`] does. A vote angle
/// over 60° visits every candidate.
pub(super) fn vote_grid(
    xs: &[f32],
    ys: &[f32],
    voters: &[Voter],
    diag: f32,
    params: &GaborVpParams,
    totals: &mut Vec<f32>,
) {
    let k = VoteConsts::new(diag, params);
    let (nx, ny) = (xs.len(), ys.len());
    totals.clear();
    totals.resize(nx * ny, 0.0);
    // Kong's rule accepts γ ≤ 5° / (1 + 2d) ≤ 5°.
    let gamma = match params.rule {
        VoteRule::Eq43 => params.max_gamma_deg,
        VoteRule::Kong => 5.0,
    } + 0.25;
    let bounded = gamma <= 60.0;
    let (sg, cg) = gamma.to_radians().sin_cos();
    let add = |i: usize, y: f32, row: &mut [f32], p: &Voter| {
        if let Some(v) = contribution(xs[i], y, p, &k) {
            row[i] += v;
        }
    };
    for p in voters {
        // The voter's direction pointing down (+y), at angle θ in [0°, 180°].
        let (ux, uy) = if p.uy < 0.0 {
            (-p.ux, -p.uy)
        } else {
            (p.ux, p.uy)
        };
        // cot(θ − γ) and cot(θ + γ).
        let cot_lo = (ux * cg + uy * sg) / (uy * cg - ux * sg);
        let cot_hi = (ux * cg - uy * sg) / (uy * cg + ux * sg);
        let prune = bounded && cot_lo.is_finite() && cot_hi.is_finite();
        // θ in [γ, 180° − γ] ⇔ sin θ ≥ sin γ: the candidates lie between the ends;
        // otherwise outside them.
        let inside = uy >= sg;
        for (j, &y) in ys.iter().enumerate() {
            let row = &mut totals[j * nx..(j + 1) * nx];
            if !prune {
                for i in 0..nx {
                    add(i, y, row, p);
                }
                continue;
            }
            // On row y, D = y − p.y from the voter, the directions θ ∓ γ meet the row at
            // p.x + D·cot(θ ∓ γ) (above the voter, D < 0, the same by symmetry).
            let d = y - p.y;
            let (a, b) = (p.x + d * cot_lo, p.x + d * cot_hi);
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            // First column ≥ lo, one back; first column > hi, one on.
            let i_lo = xs.partition_point(|&x| x < lo).saturating_sub(1);
            let i_hi = (xs.partition_point(|&x| x <= hi) + 1).min(nx);
            if inside {
                for i in i_lo..i_hi {
                    add(i, y, row, p);
                }
            } else {
                // Outside (lo, hi): the columns up to lo and from hi, with the same margin.
                let below = (xs.partition_point(|&x| x <= lo) + 1).min(nx);
                let above = xs.partition_point(|&x| x < hi).saturating_sub(1);
                if below >= above {
                    for i in 0..nx {
                        add(i, y, row, p);
                    }
                } else {
                    for i in (0..below).chain(above..nx) {
                        add(i, y, row, p);
                    }
                }
            }
        }
    }
}

/// A voted vanishing point (work-image pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GaborVp {
    /// VP position (work-image pixels).
    pub point: Point2<f32>,
    /// Vote total.
    pub score: f32,
    /// Candidates evaluated.
    pub candidates: usize,
}

/// The best of the given candidates (work pixels); `None` when nothing votes, when the
/// field is not [consistent](OrientationField::is_consistent) or the parameters are invalid.
/// Candidates outside the field are skipped.
#[must_use]
pub fn vote_candidates(
    field: &OrientationField,
    candidates: &[(u32, u32)],
    params: &GaborVpParams,
) -> Option<GaborVp> {
    if !field.is_consistent() || params.validate().is_err() {
        return None;
    }
    let vs = voters(field, params);
    best_of(&vs, field, candidates, params)
}

fn best_of(
    vs: &[Voter],
    field: &OrientationField,
    candidates: &[(u32, u32)],
    params: &GaborVpParams,
) -> Option<GaborVp> {
    let (w, h) = (u64::from(field.width), u64::from(field.height));
    let diag = ((w * w + h * h) as f32).sqrt();
    let mut best: Option<GaborVp> = None;
    for &(x, y) in candidates {
        if x >= field.width || y >= field.height {
            continue;
        }
        let s = vote_at(x as f32, y as f32, vs, diag, params);
        if s > 0.0 && best.is_none_or(|b| s > b.score) {
            best = Some(GaborVp {
                point: Point2::new(x as f32, y as f32),
                score: s,
                candidates: candidates.len(),
            });
        }
    }
    best
}

fn candidate_box(field: &OrientationField, params: &GaborVpParams) -> (u32, u32, u32, u32) {
    let (w, h) = (field.width as f32, field.height as f32);
    // Clamped so even unchecked fractions give a box inside a non-empty field.
    let x0 = ((params.candidate_x.0 * w).floor().max(0.0) as u32).min(field.width - 1);
    let x1 = ((params.candidate_x.1 * w).ceil() as u32)
        .min(field.width)
        .max(x0 + 1);
    let y0 = ((params.candidate_y.0 * h).floor().max(0.0) as u32).min(field.height - 1);
    let y1 = ((params.candidate_y.1 * h).ceil() as u32)
        .min(field.height)
        .max(y0 + 1);
    (x0, x1, y0, y1)
}

/// Single-image VP: coarse grid over the candidate region, then every pixel within one coarse
/// step of the best coarse cell. `None` as for [`vote_candidates`].
#[must_use]
pub fn detect_vanishing_point(field: &OrientationField, params: &GaborVpParams) -> Option<GaborVp> {
    if !field.is_consistent() || params.validate().is_err() {
        return None;
    }
    let vs = voters(field, params);
    if let GaborCandidates::Camera { .. } = params.candidates {
        return detect_on_camera_grid(&vs, field, params);
    }
    let (x0, x1, y0, y1) = candidate_box(field, params);
    let step = params.coarse_step.max(1);
    let coarse: Vec<(u32, u32)> = (y0..y1)
        .step_by(step as usize)
        .flat_map(|y| (x0..x1).step_by(step as usize).map(move |x| (x, y)))
        .collect();
    let c = best_of(&vs, field, &coarse, params)?;
    let (cx, cy) = (c.point.x as u32, c.point.y as u32);
    let fine: Vec<(u32, u32)> = (cy.saturating_sub(step)
        ..cy.saturating_add(step).saturating_add(1).min(y1))
        .flat_map(|y| {
            (cx.saturating_sub(step)..cx.saturating_add(step).saturating_add(1).min(x1))
                .map(move |x| (x, y))
        })
        .collect();
    let f = best_of(&vs, field, &fine, params).unwrap_or(c);
    Some(GaborVp {
        candidates: coarse.len() + fine.len(),
        ..f
    })
}

/// The camera-direction search of [`GaborCandidates::Camera`] (work pixels).
fn detect_on_camera_grid(
    vs: &[Voter],
    field: &OrientationField,
    params: &GaborVpParams,
) -> Option<GaborVp> {
    let GaborCandidates::Camera {
        focal_per_width,
        principal_x,
        horizon_y,
        max_azimuth_deg,
        max_pitch_deg,
        coarse_deg,
        fine_deg,
    } = params.candidates
    else {
        return None;
    };
    let (w, h) = (field.width as f32, field.height as f32);
    let diag = (w * w + h * h).sqrt();
    let f = focal_per_width * w;
    let (cx, cy) = (principal_x * w - 0.5, horizon_y * h - 0.5);
    let at =
        |a: f32, b: f32| Point2::new(cx + f * a.to_radians().tan(), cy + f * b.to_radians().tan());
    let steps = |r: f32, s: f32| (r / s).floor() as i32;
    let (na, nb) = (
        steps(max_azimuth_deg, coarse_deg),
        steps(max_pitch_deg, coarse_deg),
    );
    let mut best: Option<(f32, f32, f32)> = None;
    // The coarse grid voter by voter (same totals as `consider`, candidate by candidate),
    // then the same scan for the best.
    let xs: Vec<f32> = (-na..=na)
        .map(|i| at(i as f32 * coarse_deg, 0.0).x)
        .collect();
    let ys: Vec<f32> = (-nb..=nb)
        .map(|j| at(0.0, j as f32 * coarse_deg).y)
        .collect();
    let mut totals = Vec::new();
    vote_grid(&xs, &ys, vs, diag, params, &mut totals);
    for (jj, j) in (-nb..=nb).enumerate() {
        for (ii, i) in (-na..=na).enumerate() {
            let s = totals[jj * xs.len() + ii];
            if s > 0.0 && best.is_none_or(|(_, _, bs)| s > bs) {
                best = Some((i as f32 * coarse_deg, j as f32 * coarse_deg, s));
            }
        }
    }
    let mut count = totals.len();
    let mut consider = |a: f32, b: f32, best: &mut Option<(f32, f32, f32)>| {
        let p = at(a, b);
        count += 1;
        let s = vote_at(p.x, p.y, vs, diag, params);
        if s > 0.0 && best.is_none_or(|(_, _, bs)| s > bs) {
            *best = Some((a, b, s));
        }
    };
    let (a0, b0, _) = best?;
    let nf = steps(coarse_deg, fine_deg);
    for j in -nf..=nf {
        for i in -nf..=nf {
            let (a, b) = (a0 + i as f32 * fine_deg, b0 + j as f32 * fine_deg);
            if a.abs() <= max_azimuth_deg + coarse_deg && b.abs() <= max_pitch_deg + coarse_deg {
                consider(a, b, &mut best);
            }
        }
    }
    let (a, b, score) = best?;
    Some(GaborVp {
        point: at(a, b),
        score,
        candidates: count,
    })
}

/// Sequence candidates (the non-uniform sampling of 4.2.2): dense windows of (w/10 × h/10) around each remembered VP plus
/// the sparse grid of `coarse_step` × 2 over the candidate region; deduplicated. Empty for
/// a field that is not [consistent](OrientationField::is_consistent) or invalid parameters.
#[must_use]
pub fn tracking_candidates(
    field: &OrientationField,
    memory: &[Point2<f32>],
    params: &GaborVpParams,
) -> Vec<(u32, u32)> {
    if !field.is_consistent() || params.validate().is_err() {
        return Vec::new();
    }
    let (x0, x1, y0, y1) = candidate_box(field, params);
    let (w, h) = (field.width as usize, field.height as usize);
    let mut mark = vec![false; w * h];
    let sparse = params.coarse_step.max(1).saturating_mul(2) as usize;
    for y in (y0 as usize..y1 as usize).step_by(sparse) {
        for x in (x0 as usize..x1 as usize).step_by(sparse) {
            mark[y * w + x] = true;
        }
    }
    let (hw, hh) = ((w / 20) as i64, (h / 20) as i64);
    for p in memory {
        if !(p.x.is_finite() && p.y.is_finite()) {
            continue;
        }
        let (px, py) = (p.x.round() as i64, p.y.round() as i64);
        // Saturating: a remembered point at ±3e38 casts to i64::MAX.
        for y in
            py.saturating_sub(hh).max(i64::from(y0))..=py.saturating_add(hh).min(i64::from(y1) - 1)
        {
            for x in px.saturating_sub(hw).max(i64::from(x0))
                ..=px.saturating_add(hw).min(i64::from(x1) - 1)
            {
                mark[y as usize * w + x as usize] = true;
            }
        }
    }
    mark.iter()
        .enumerate()
        .filter(|(_, m)| **m)
        .map(|(i, _)| ((i % w) as u32, (i / w) as u32))
        .collect()
}
