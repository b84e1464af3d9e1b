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

/// Total vote of all voters for candidate (vx, vy).
pub(super) fn vote_at(
    vx: f32,
    vy: f32,
    voters: &[Voter],
    diag: f32,
    params: &GaborVpParams,
) -> f32 {
    let r = params.radius_fraction * diag;
    let r2 = r * r;
    let cos_max = params.max_gamma_deg.to_radians().cos();
    // Eq. 4.3 counts only voters within max_gamma of the candidate: a test on squares
    // (with a margin for rounding) skips the others before the square root; the exact test
    // below still decides, so the total is the same to the bit.
    let reject_below = if params.rule == VoteRule::Eq43 {
        cos_max * cos_max * (1.0 - 1e-4)
    } else {
        0.0
    };
    let mut total = 0.0f32;
    for p in voters {
        let (dx, dy) = (p.x - vx, p.y - vy);
        let d2 = dx * dx + dy * dy;
        if params.half_disk && (dy <= 0.0 || d2 > r2) || d2 < 1.0 {
            continue;
        }
        let dot = dx * p.ux + dy * p.uy;
        if dot * dot < reject_below * d2 {
            continue;
        }
        let dist = d2.sqrt();
        let c = dot.abs() / dist;
        let d = dist / diag;
        match params.rule {
            VoteRule::Eq43 => {
                if c >= cos_max {
                    let g = c.min(1.0).acos().to_degrees();
                    total += 1.0 / (1.0 + g * d);
                }
            }
            VoteRule::Kong => {
                let g = c.min(1.0).acos().to_degrees();
                if g <= 5.0 / (1.0 + 2.0 * d) {
                    total += 1.0 / (1.0 + (g * d).powi(2));
                }
            }
        }
    }
    total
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
    let mut count = 0usize;
    let mut consider = |a: f32, b: f32, best: &mut Option<(f32, f32, f32)>| {
        let p = at(a, b);
        count += 1;
        let s = vote_at(p.x, p.y, vs, diag, params);
        if s > 0.0 && best.is_none_or(|(_, _, bs)| s > bs) {
            *best = Some((a, b, s));
        }
    };
    for j in -nb..=nb {
        for i in -na..=na {
            consider(i as f32 * coarse_deg, j as f32 * coarse_deg, &mut best);
        }
    }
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
