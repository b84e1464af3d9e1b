//! The observation half of the localiser: the gist update (eq. 5.1) and the landmark update
//! (eqs. 5.2–5.3) with their likelihood bookkeeping, and the ln erfc the landmark model needs.

use beobot_map::topological::{DistanceField, EdgeLocation, TopologicalMap};

use super::{LandmarkObservation, MonteCarloLocalizer};
use crate::LocError;
use crate::latency::advance_all_branches;

impl MonteCarloLocalizer {
    /// Gist observation update, eq. 5.1: `phi[j]` is the segment classifier's likelihood
    /// of segment j (φ_{t,j}); each weight is multiplied by (φ_k / Σ_j φ_j) · φ_k. Any
    /// finite non-negative φ works: the factor is computed as (φ_k / max φ)², which differs
    /// by a constant only, so huge values (Σ φ = ∞) cannot overflow.
    ///
    /// # Errors
    /// [`LocError::LikelihoodLength`], [`LocError::BadLikelihood`],
    /// [`LocError::ZeroLikelihood`] (weights unchanged) when every particle's segment has
    /// φ = 0 (including an all-zero φ).
    pub fn update_gist(&mut self, map: &TopologicalMap, phi: &[f64]) -> Result<(), LocError> {
        check_phi(map, phi)?;
        let max = phi.iter().copied().fold(0.0, f64::max);
        if max <= 0.0 {
            return Err(LocError::ZeroLikelihood);
        }
        self.scratch.clear();
        self.scratch.extend(self.particles.iter().map(|p| {
            // (φ_k/Σφ)·φ_k = (φ_k/max)² · max²/Σφ; the constant drops out on normalizing.
            let f = phi.get(p.segment).copied().unwrap_or(0.0) / max;
            f * f
        }));
        self.apply_likelihoods()
    }

    /// Landmark observation update, eq. 5.4, for the matched regions of one or more late
    /// frames: each observation's location is advanced by the odometry driven since its
    /// frame (every branch kept at intersections; the particle uses the nearest), then each
    /// weight is multiplied by Π_j erfc(d_j / (σ√2)), d_j the along-graph distance.
    ///
    /// # Errors
    /// [`LocError::ObservationTooOld`], map errors, [`LocError::ZeroLikelihood`] (weights
    /// unchanged).
    pub fn update_landmarks(
        &mut self,
        map: &TopologicalMap,
        observations: &[LandmarkObservation],
    ) -> Result<(), LocError> {
        if observations.is_empty() {
            return Ok(());
        }
        let els = self.edge_locations(map)?;
        self.update_landmarks_at(map, observations, &els)
    }

    /// Edge location of every particle.
    pub(super) fn edge_locations(
        &self,
        map: &TopologicalMap,
    ) -> Result<Vec<EdgeLocation>, LocError> {
        self.particles
            .iter()
            .map(|p| map.edge_location(*p).map_err(LocError::from))
            .collect()
    }

    /// [`update_landmarks`](Self::update_landmarks) with the particles' edge locations
    /// already computed.
    pub(super) fn update_landmarks_at(
        &mut self,
        map: &TopologicalMap,
        observations: &[LandmarkObservation],
        els: &[EdgeLocation],
    ) -> Result<(), LocError> {
        if observations.is_empty() {
            return Ok(());
        }
        let sigma = self.params.landmark_sigma_fraction * map.diagonal_m();
        if sigma.is_nan() || sigma <= 0.0 {
            return Err(LocError::InvalidParameter {
                name: "landmark sigma (map diagonal)",
                value: sigma,
            });
        }
        let inv = 1.0 / (sigma * std::f64::consts::SQRT_2);
        // Per particle Π_j erfc(z_j) = (Π_j t_j) · exp(Σ_j s_j) (see `erfc_parts`): the
        // exponent is taken relative to the largest one, so many small factors cannot
        // underflow everywhere, and each particle costs one exp and no log. One
        // observation's distance fields at a time: memory is bounded by `max_branches`
        // fields, whatever the number of observations.
        self.scratch.clear();
        self.scratch.resize(els.len(), 0.0);
        self.scratch_t.clear();
        self.scratch_t.resize(els.len(), 1.0);
        for obs in observations {
            let shift = self.history.distance_since(obs.frame_time_s)?;
            let sources = advance_all_branches(map, obs.location, shift, self.params.max_branches)?;
            let fields = sources
                .into_iter()
                .map(|s| map.distance_field(s))
                .collect::<Result<Vec<DistanceField>, _>>()?;
            for ((&el, s_sum), t_prod) in els
                .iter()
                .zip(self.scratch.iter_mut())
                .zip(self.scratch_t.iter_mut())
            {
                let mut d = f64::INFINITY;
                for f in &fields {
                    d = d.min(f.to_edge_location(map, el)?);
                }
                let (t, s) = erfc_parts(d * inv);
                *t_prod *= t;
                *s_sum += s;
            }
        }
        let max = self
            .scratch
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        if max == f64::NEG_INFINITY {
            return Err(LocError::ZeroLikelihood);
        }
        for (l, t) in self.scratch.iter_mut().zip(&self.scratch_t) {
            *l = t * (*l - max).exp();
        }
        self.apply_likelihoods()
    }

    /// Multiplies the weights by the likelihoods in `scratch` and normalizes; if every
    /// product underflows, redoes it in the log domain (largest log weight → 1). With no
    /// positive product at all the weights stay unchanged.
    pub(super) fn apply_likelihoods(&mut self) -> Result<(), LocError> {
        let total: f64 = self
            .weights
            .iter()
            .zip(&self.scratch)
            .map(|(w, l)| w * l)
            .sum();
        if total > 0.0 && total.is_finite() {
            let inv = 1.0 / total;
            for (w, l) in self.weights.iter_mut().zip(&self.scratch) {
                *w *= l * inv;
            }
            return Ok(());
        }
        let max = self
            .weights
            .iter()
            .zip(&self.scratch)
            .map(|(w, l)| w.ln() + l.ln())
            .fold(f64::NEG_INFINITY, f64::max);
        if !max.is_finite() {
            return Err(LocError::ZeroLikelihood);
        }
        let mut total = 0.0;
        for (w, l) in self.weights.iter_mut().zip(&self.scratch) {
            *w = (w.ln() + l.ln() - max).exp();
            total += *w;
        }
        for w in &mut self.weights {
            *w /= total;
        }
        Ok(())
    }
}

/// One finite non-negative φ per segment.
pub(super) fn check_phi(map: &TopologicalMap, phi: &[f64]) -> Result<(), LocError> {
    if phi.len() != map.segment_count() {
        return Err(LocError::LikelihoodLength {
            got: phi.len(),
            segments: map.segment_count(),
        });
    }
    if let Some((index, &value)) = phi
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
    {
        return Err(LocError::BadLikelihood { index, value });
    }
    Ok(())
}

/// erfc(z) = t · exp(s) for z ≥ 0 (NaN → erfc of +∞): the Chebyshev fit
/// t = 1/(1 + z/2), s = −z² + P(t) (Numerical Recipes `erfcc`, relative error < 1.2e-7).
fn erfc_parts(z: f64) -> (f64, f64) {
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    (t, -z * z + poly)
}

/// ln erfc(x) without underflow for large x (erfc(x) = t·exp(−x² + P(t)), Numerical
/// Recipes `erfcc` Chebyshev fit, relative error < 1.2e-7 everywhere).
#[must_use]
pub fn ln_erfc(x: f64) -> f64 {
    let (t, s) = erfc_parts(x.abs());
    let ln_pos = t.ln() + s;
    if x >= 0.0 {
        ln_pos
    } else {
        // erfc(−z) = 2 − erfc(z).
        (2.0 - ln_pos.exp()).ln()
    }
}
