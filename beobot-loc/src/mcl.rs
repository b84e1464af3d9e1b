//! Monte-Carlo localization over (segment, fraction) particles on the topological map
//! (dissertation 5.2.1; Fox, Burgard, Dellaert & Thrun 1999, "Monte Carlo localization").
//!
//! * Motion: each particle advances by u_t plus Gaussian noise (σ = 3 cm), crossing segment
//!   ends by the intersection rule (random continuing segment, stay at a dead end; as an
//!   option a particle a dead end stopped loses weight, [`MclParams::dead_end_sigma_m`]).
//! * Gist, eq. 5.1: p(z′|x) = (φ_k / Σ_j φ_j) · φ_k for the particle's segment k.
//! * Landmarks, eq. 5.4: p(z″|x) = Π_j p(o_j|x), each factor the probability that a
//!   Gaussian draw (σ = 5 % of the map diagonal) is longer than the along-graph distance d
//!   between the particle and where the matched region was recorded: erfc(d / (σ√2))
//!   (Siagian & Itti 2009, "Biologically inspired mobile robot vision localization"). Late observations are first moved to where the robot is now
//!   ([`crate::latency`]).
//! * Resampling when more than 75 % of the particles lie within the robot width (60 cm) of
//!   the best particle: 95 % drawn by weight (systematic resampling), 5 % uniformly
//!   (random segment, random fraction). As an addition to the dissertation (without it a
//!   spread-out population never resamples), also when the effective sample size falls
//!   below [`MclParams::min_effective_fraction`]·N; set it to 0 for the literal rule.
//! * Estimate: the highest-weight particle, or the weighted mean of its cluster.
//!
//! Weights are f64 and every update works in the log domain (log-likelihoods summed,
//! max subtracted, then normalized), so neither long runs nor many matches underflow.
//! The RNG always comes from the caller.
//!
//! ```
//! use beobot_loc::mcl::{MclParams, MonteCarloLocalizer};
//! use beobot_map::topological::{Location, TopologicalMap};
//! use nalgebra::Point2;
//! use rand::{SeedableRng, rngs::StdRng};
//!
//! let map = TopologicalMap::new(
//!     vec![Point2::new(0.0, 0.0), Point2::new(100.0, 0.0)], vec![[0, 1]], vec![vec![0]],
//! ).unwrap();
//! let mut rng = StdRng::seed_from_u64(1);
//! let mut mcl = MonteCarloLocalizer::new_at(&map, Location::new(0, 0.1), MclParams::default()).unwrap();
//! mcl.predict(&map, 0.1, 1.0, &mut rng).unwrap(); // 1 m forward at t = 0.1 s
//! let est = mcl.estimate(&map, beobot_loc::mcl::EstimateKind::Best).unwrap();
//! assert!((est.location.fraction * 100.0 - 11.0).abs() < 0.2);
//! ```

use beobot_map::topological::{Location, TopologicalMap};
use nalgebra::Point2;
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

use crate::LocError;
use crate::latency::OdometryHistory;

/// Largest accepted [`MclParams::num_particles`] (2²⁰).
pub const MAX_PARTICLES: usize = 1 << 20;
/// Largest accepted [`MclParams::max_branches`]: each branch costs one distance field (one
/// f64 per map node) per landmark observation.
pub const MAX_BRANCHES: usize = 64;
/// Largest accepted length parameter ([`MclParams::motion_sigma_m`],
/// [`MclParams::robot_width_m`]), meters.
pub const MAX_LENGTH_PARAM_M: f64 = 1e3;
/// Largest accepted [`MclParams::history_s`], seconds (one day).
pub const MAX_HISTORY_S: f64 = 86_400.0;
/// Largest accepted [`MclParams::landmark_sigma_fraction`].
pub const MAX_LANDMARK_SIGMA_FRACTION: f64 = 100.0;

/// Parameters of Monte-Carlo localization; defaults are the dissertation's (5.2.1). Every
/// field is checked (finite, and within the bound given on it) when a filter is built.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct MclParams {
    /// Number of particles N (100, 5.2.1); 1 ..= [`MAX_PARTICLES`].
    pub num_particles: usize,
    /// Motion noise σ per update, meters (3 cm, "about 1/6th of a typical single step");
    /// 0 ..= [`MAX_LENGTH_PARAM_M`].
    pub motion_sigma_m: f64,
    /// Landmark σ of eq. 5.4 as a fraction of the map diagonal (5 %); above 0, at most
    /// [`MAX_LANDMARK_SIGMA_FRACTION`].
    pub landmark_sigma_fraction: f64,
    /// Robot width, meters (60 cm): the collapse radius is half of it; 0 ..=
    /// [`MAX_LENGTH_PARAM_M`].
    pub robot_width_m: f64,
    /// Resample when more than this fraction of particles is collapsed (0.75).
    pub collapse_fraction: f64,
    /// Fraction of particles drawn by weight when resampling (0.95); the rest is uniform.
    pub keep_fraction: f64,
    /// Also resample when the effective sample size 1/Σw² falls below this fraction of N
    /// (0.5; not in the dissertation, 0 disables).
    pub min_effective_fraction: f64,
    /// Odometry history kept for latency compensation, seconds (10 s; matching takes
    /// ~3 s on average, 5.2.1); 0 ..= [`MAX_HISTORY_S`].
    pub history_s: f64,
    /// Most branches a late landmark location is split into at intersections (8);
    /// 1 ..= [`MAX_BRANCHES`].
    pub max_branches: usize,
    /// σ of the odometry error, meters, that a particle stopped at a dead end would need;
    /// 0 (the default, as 5.2.1: a particle stays at a dead end) disables it; 0 ..=
    /// [`MAX_LENGTH_PARAM_M`]. A particle that a dead end stops `b` meters short of its move
    /// has its weight multiplied by exp(−b²/2σ²): the robot drove on, so it is not there.
    /// Without it, particles ahead of the robot wait at the end of the route's last segment
    /// and can outweigh the robot's cluster before it arrives (beobot-sim's camera mode:
    /// athletic seed 1 stopped 2.4 m short). With the motion noise's 3 cm the pile goes,
    /// but the weight it takes lowers the effective sample size at every side road's end:
    /// more resampling, fewer particles elsewhere, and on the same route a late landmark
    /// then moved the estimate 7 m behind the robot for a minute, so it is off by default.
    pub dead_end_sigma_m: f64,
}

impl Default for MclParams {
    fn default() -> Self {
        Self {
            num_particles: 100,
            motion_sigma_m: 0.03,
            landmark_sigma_fraction: 0.05,
            robot_width_m: 0.6,
            collapse_fraction: 0.75,
            keep_fraction: 0.95,
            min_effective_fraction: 0.5,
            history_s: 10.0,
            max_branches: 8,
            dead_end_sigma_m: 0.0,
        }
    }
}

impl MclParams {
    /// The defaults with `n` particles.
    #[must_use]
    pub fn with_particles(self, n: usize) -> Self {
        Self {
            num_particles: n,
            ..self
        }
    }

    /// Checks every field against the bound documented on it.
    ///
    /// # Errors
    /// [`LocError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), LocError> {
        let frac = |v: f64| (0.0..=1.0).contains(&v);
        let length = |v: f64| (0.0..=MAX_LENGTH_PARAM_M).contains(&v);
        let checks = [
            (
                "num_particles",
                self.num_particles as f64,
                (1..=MAX_PARTICLES).contains(&self.num_particles),
            ),
            (
                "motion_sigma_m",
                self.motion_sigma_m,
                length(self.motion_sigma_m),
            ),
            (
                "landmark_sigma_fraction",
                self.landmark_sigma_fraction,
                self.landmark_sigma_fraction > 0.0
                    && self.landmark_sigma_fraction <= MAX_LANDMARK_SIGMA_FRACTION,
            ),
            (
                "robot_width_m",
                self.robot_width_m,
                length(self.robot_width_m),
            ),
            (
                "collapse_fraction",
                self.collapse_fraction,
                frac(self.collapse_fraction),
            ),
            (
                "keep_fraction",
                self.keep_fraction,
                frac(self.keep_fraction),
            ),
            (
                "min_effective_fraction",
                self.min_effective_fraction,
                frac(self.min_effective_fraction),
            ),
            (
                "history_s",
                self.history_s,
                (0.0..=MAX_HISTORY_S).contains(&self.history_s),
            ),
            (
                "dead_end_sigma_m",
                self.dead_end_sigma_m,
                length(self.dead_end_sigma_m),
            ),
            (
                "max_branches",
                self.max_branches as f64,
                (1..=MAX_BRANCHES).contains(&self.max_branches),
            ),
        ];
        for (name, value, ok) in checks {
            if !(ok && value.is_finite()) {
                return Err(LocError::InvalidParameter { name, value });
            }
        }
        Ok(())
    }
}

/// A landmark match arriving at the filter: where the matched database region was
/// recorded, and the time of the frame it was matched in.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LandmarkObservation {
    /// Time of the camera frame the query regions came from, seconds (same clock as
    /// [`MonteCarloLocalizer::predict`]).
    pub frame_time_s: f64,
    /// Where the matched database region was recorded.
    pub location: Location,
}

/// How [`MonteCarloLocalizer::estimate`] summarises the belief.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum EstimateKind {
    /// The highest-weight particle (5.2.1).
    Best,
    /// The weighted mean of the particles within half the robot width of the best one,
    /// projected onto the best particle's segment.
    ClusterMean,
}

/// The location estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Estimate {
    /// Estimated location.
    pub location: Location,
    /// Its metric coordinates, meters.
    pub point: Point2<f32>,
    /// Weight of the best particle.
    pub best_weight: f64,
    /// Fraction of particles within half the robot width of the best particle.
    pub cluster_fraction: f64,
    /// Total weight of that cluster.
    pub cluster_weight: f64,
}

/// What [`MonteCarloLocalizer::step`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StepOutcome {
    /// The estimate after the observation updates.
    pub estimate: Estimate,
    /// Whether the step resampled.
    pub resampled: bool,
}

/// Monte-Carlo localizer: particles, weights and the odometry history for latency
/// compensation. Plain data; every update takes the map (and RNG) from the caller.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarloLocalizer {
    params: MclParams,
    particles: Vec<Location>,
    /// Normalized weights (sum 1).
    weights: Vec<f64>,
    history: OdometryHistory,
    /// Scratch for likelihoods (kept to avoid reallocation).
    scratch: Vec<f64>,
    /// Second scratch (eq. 5.4 prefactors).
    scratch_t: Vec<f64>,
}

impl MonteCarloLocalizer {
    /// All particles at `start` (runs "start from a given location", 5.2.1).
    ///
    /// # Errors
    /// [`LocError::InvalidParameter`], map errors for an invalid `start`.
    pub fn new_at(
        map: &TopologicalMap,
        start: Location,
        params: MclParams,
    ) -> Result<Self, LocError> {
        params.validate()?;
        map.validate(start)?;
        let n = params.num_particles;
        Ok(Self {
            params,
            particles: vec![start; n],
            weights: vec![1.0 / n as f64; n],
            history: OdometryHistory::new(params.history_s),
            scratch: Vec::with_capacity(n),
            scratch_t: Vec::with_capacity(n),
        })
    }

    /// Particles spread uniformly: random segment, random fraction (kidnapped start).
    ///
    /// # Errors
    /// [`LocError::InvalidParameter`], [`LocError::EmptyMap`].
    pub fn new_uniform<R: Rng + ?Sized>(
        map: &TopologicalMap,
        params: MclParams,
        rng: &mut R,
    ) -> Result<Self, LocError> {
        params.validate()?;
        if map.segment_count() == 0 {
            return Err(LocError::EmptyMap);
        }
        let mut me = Self::new_at(map, Location::new(0, 0.0), params)?;
        me.reseed_uniform(map, rng)?;
        Ok(me)
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &MclParams {
        &self.params
    }

    /// Particle locations.
    #[must_use]
    pub fn particles(&self) -> &[Location] {
        &self.particles
    }

    /// Normalized particle weights (sum 1).
    #[must_use]
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The kept odometry history.
    #[must_use]
    pub fn history(&self) -> &OdometryHistory {
        &self.history
    }

    /// Replaces every particle by a uniform one (random segment, random fraction) with
    /// equal weights: a full re-initialization after a kidnapping.
    ///
    /// # Errors
    /// [`LocError::EmptyMap`].
    pub fn reseed_uniform<R: Rng + ?Sized>(
        &mut self,
        map: &TopologicalMap,
        rng: &mut R,
    ) -> Result<(), LocError> {
        let nseg = map.segment_count();
        if nseg == 0 {
            return Err(LocError::EmptyMap);
        }
        for p in &mut self.particles {
            *p = uniform_location(nseg, rng);
        }
        let n = self.particles.len();
        self.weights.fill(1.0 / n as f64);
        Ok(())
    }

    /// Motion update p(S_t | S_{t−1}, u_t): every particle moves by `u_m` meters plus
    /// N(0, σ²) noise, following the intersection rule (with
    /// [`MclParams::dead_end_sigma_m`], one a dead end stopped loses weight); the motion is
    /// recorded at `time_s` for latency compensation. |`u_m`| ≤ [`MAX_STEP_M`](crate::latency::MAX_STEP_M);
    /// the time per particle does not grow with the distance
    /// ([`TopologicalMap::advance`]).
    ///
    /// # Errors
    /// [`LocError::NonFiniteInput`], [`LocError::InputOutOfRange`],
    /// [`LocError::TimeNotMonotonic`], map errors (a particle validated against another
    /// map, a move through too many intersections). On error nothing changes.
    pub fn predict<R: Rng + ?Sized>(
        &mut self,
        map: &TopologicalMap,
        time_s: f64,
        u_m: f64,
        rng: &mut R,
    ) -> Result<(), LocError> {
        self.history.check(time_s, u_m)?;
        let sigma = self.params.motion_sigma_m;
        let s = self.params.dead_end_sigma_m;
        let mut moved = Vec::with_capacity(self.particles.len());
        self.scratch.clear();
        for p in &self.particles {
            let noise: f64 = rng.sample(StandardNormal);
            let a = map.advance_blocked(*p, u_m + sigma * noise, rng)?;
            moved.push(a.location);
            if s > 0.0 {
                // The likelihood that the robot's motion stopped where the particle did.
                self.scratch
                    .push((-0.5 * (a.blocked_m / s) * (a.blocked_m / s)).exp());
            }
        }
        self.particles = moved;
        if self.scratch.iter().any(|&l| l < 1.0) {
            // Every likelihood underflowing (every particle far past a dead end) says
            // nothing about where the robot is: the weights stay.
            let _ = self.apply_likelihoods();
        }
        self.history.push(time_s, u_m)
    }

    /// Effective sample size 1 / Σ w².
    #[must_use]
    pub fn effective_sample_size(&self) -> f64 {
        1.0 / self.weights.iter().map(|w| w * w).sum::<f64>()
    }

    fn best_index(&self) -> usize {
        // First maximum: deterministic on ties.
        let mut best = 0;
        for (i, &w) in self.weights.iter().enumerate() {
            if w > self.weights[best] {
                best = i;
            }
        }
        best
    }

    /// Metric point of every particle.
    fn points(&self, map: &TopologicalMap) -> Result<Vec<Point2<f32>>, LocError> {
        self.particles
            .iter()
            .map(|p| map.point(*p).map_err(LocError::from))
            .collect()
    }

    /// Whether particle `i` lies within half the robot width of `center`.
    fn in_cluster(&self, points: &[Point2<f32>], center: Point2<f32>, i: usize) -> bool {
        let r = self.params.robot_width_m * 0.5;
        f64::from((points[i] - center).norm_squared()) <= r * r
    }

    /// Resamples if the population collapsed (> `collapse_fraction` of the particles
    /// within the robot width of the best one) or its effective sample size is low:
    /// `keep_fraction`·N particles drawn by weight (systematic resampling), the rest
    /// uniform; weights reset to 1/N. Returns whether it resampled.
    ///
    /// # Errors
    /// Map errors.
    pub fn resample_if_needed<R: Rng + ?Sized>(
        &mut self,
        map: &TopologicalMap,
        rng: &mut R,
    ) -> Result<bool, LocError> {
        let points = self.points(map)?;
        self.resample_if_needed_with(map, &points, rng)
    }

    fn resample_if_needed_with<R: Rng + ?Sized>(
        &mut self,
        map: &TopologicalMap,
        points: &[Point2<f32>],
        rng: &mut R,
    ) -> Result<bool, LocError> {
        let n = self.particles.len();
        let center = points[self.best_index()];
        let members = (0..n)
            .filter(|&i| self.in_cluster(points, center, i))
            .count();
        let collapsed = members as f64 > self.params.collapse_fraction * n as f64;
        let degenerate =
            self.effective_sample_size() < self.params.min_effective_fraction * n as f64;
        if !(collapsed || degenerate) {
            return Ok(false);
        }
        self.resample(map, rng)?;
        Ok(true)
    }

    /// Unconditional resampling step (see [`resample_if_needed`](Self::resample_if_needed)).
    ///
    /// # Errors
    /// [`LocError::EmptyMap`].
    pub fn resample<R: Rng + ?Sized>(
        &mut self,
        map: &TopologicalMap,
        rng: &mut R,
    ) -> Result<(), LocError> {
        let nseg = map.segment_count();
        if nseg == 0 {
            return Err(LocError::EmptyMap);
        }
        let n = self.particles.len();
        let keep = ((self.params.keep_fraction * n as f64).round() as usize).min(n);
        let mut out = Vec::with_capacity(n);
        if keep > 0 {
            // Systematic resampling: one uniform offset, `keep` evenly spaced pointers.
            let step = 1.0 / keep as f64;
            let mut u = rng.random::<f64>() * step;
            let mut cum = self.weights[0];
            let mut i = 0;
            for _ in 0..keep {
                while u > cum && i + 1 < n {
                    i += 1;
                    cum += self.weights[i];
                }
                out.push(self.particles[i]);
                u += step;
            }
        }
        while out.len() < n {
            out.push(uniform_location(nseg, rng));
        }
        self.particles = out;
        self.weights.fill(1.0 / n as f64);
        Ok(())
    }

    /// One full filter step: motion, gist (if given), landmarks, the estimate of kind
    /// `kind` (taken before resampling, while the weights still carry the evidence), then
    /// resampling if needed.
    ///
    /// # Errors
    /// As the individual updates. A [`LocError::ZeroLikelihood`] from an observation is
    /// not an error here: that observation is skipped. A bad `phi` is reported before the
    /// motion update (nothing changes); a landmark error after it (the motion is kept).
    #[allow(clippy::too_many_arguments)]
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        map: &TopologicalMap,
        time_s: f64,
        u_m: f64,
        phi: Option<&[f64]>,
        landmarks: &[LandmarkObservation],
        kind: EstimateKind,
        rng: &mut R,
    ) -> Result<StepOutcome, LocError> {
        if let Some(phi) = phi {
            observation::check_phi(map, phi)?;
        }
        self.predict(map, time_s, u_m, rng)?;
        if let Some(phi) = phi {
            skip_zero(self.update_gist(map, phi))?;
        }
        // Particles do not move until resampling: convert them to edges once.
        let els = self.edge_locations(map)?;
        skip_zero(self.update_landmarks_at(map, landmarks, &els))?;
        let points = els
            .iter()
            .map(|el| map.point_on_edge(*el).map_err(LocError::from))
            .collect::<Result<Vec<_>, _>>()?;
        let estimate = self.estimate_with(map, kind, &points)?;
        let resampled = self.resample_if_needed_with(map, &points, rng)?;
        Ok(StepOutcome {
            estimate,
            resampled,
        })
    }

    /// The location estimate: the best particle (5.2.1) or the weighted mean of its
    /// cluster.
    ///
    /// # Errors
    /// Map errors.
    pub fn estimate(&self, map: &TopologicalMap, kind: EstimateKind) -> Result<Estimate, LocError> {
        let points = self.points(map)?;
        self.estimate_with(map, kind, &points)
    }

    fn estimate_with(
        &self,
        map: &TopologicalMap,
        kind: EstimateKind,
        points: &[Point2<f32>],
    ) -> Result<Estimate, LocError> {
        let n = self.particles.len();
        let best = self.best_index();
        let center = points[best];
        let (mut members, mut cluster_weight) = (0usize, 0.0);
        for i in 0..n {
            if self.in_cluster(points, center, i) {
                members += 1;
                cluster_weight += self.weights[i];
            }
        }
        let best_loc = self.particles[best];
        let location = match kind {
            EstimateKind::Best => best_loc,
            EstimateKind::ClusterMean => {
                // Signed offsets projected on the segment direction at the best particle.
                let len = map.segment_length_m(best_loc.segment).ok_or(
                    beobot_map::topological::TopologicalMapError::InvalidLocation {
                        segment: best_loc.segment,
                        fraction: best_loc.fraction,
                        segments: map.segment_count(),
                    },
                )?;
                let step = (0.05 / len).min(0.5);
                let ahead = map.point(Location::new(
                    best_loc.segment,
                    (best_loc.fraction + step).min(1.0),
                ))?;
                let behind = map.point(Location::new(
                    best_loc.segment,
                    (best_loc.fraction - step).max(0.0),
                ))?;
                let dir = ahead - behind;
                let norm = dir.norm();
                let mut shift = 0.0;
                if norm > 0.0 && cluster_weight > 0.0 {
                    let dir = dir / norm;
                    for i in (0..n).filter(|&i| self.in_cluster(points, center, i)) {
                        shift += self.weights[i] * f64::from((points[i] - center).dot(&dir));
                    }
                    shift /= cluster_weight;
                }
                Location::new(
                    best_loc.segment,
                    (best_loc.fraction + shift / len).clamp(0.0, 1.0),
                )
            }
        };
        Ok(Estimate {
            location,
            point: map.point(location)?,
            best_weight: self.weights[best],
            cluster_fraction: members as f64 / n as f64,
            cluster_weight,
        })
    }
}

fn skip_zero(r: Result<(), LocError>) -> Result<(), LocError> {
    match r {
        Err(LocError::ZeroLikelihood) => Ok(()),
        other => other,
    }
}

fn uniform_location<R: Rng + ?Sized>(nseg: usize, rng: &mut R) -> Location {
    Location::new(rng.random_range(0..nseg), rng.random::<f64>())
}

mod observation;

pub use observation::ln_erfc;

#[cfg(test)]
mod tests;
