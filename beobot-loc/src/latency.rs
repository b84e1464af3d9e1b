//! Latency compensation (5.2.1, Fig. 5.4): landmark matching takes seconds, so the filter
//! keeps the longitudinal odometry since each frame and applies a late observation where
//! the robot is now — the matched location advanced by the distance driven since its
//! frame ("adds the longitudinal movement offset before sending the resulting location").

use std::collections::VecDeque;

use beobot_map::topological::{
    Location, MAX_BRANCH_CHOICES, TopologicalMap, TopologicalMapError, Walk,
};

use crate::LocError;

/// Largest accepted odometry step, meters (10 000 km): one motion update longer than this is
/// [`LocError::InputOutOfRange`], so cumulative distances stay finite and exact enough.
pub const MAX_STEP_M: f64 = 1e7;

/// Most entries an [`OdometryHistory`] keeps; past it the oldest are dropped (an
/// observation from before the kept span is then [`LocError::ObservationTooOld`]). Bounds
/// the memory when many motions arrive within the horizon (or with equal time stamps).
pub const MAX_HISTORY_ENTRIES: usize = 1 << 16;

/// Time-stamped cumulative longitudinal odometry, kept for a bounded horizon and at most
/// [`MAX_HISTORY_ENTRIES`] entries.
///
/// ```
/// use beobot_loc::latency::OdometryHistory;
/// let mut h = OdometryHistory::new(10.0);
/// h.push(0.0, 0.0).unwrap();
/// h.push(1.0, 0.5).unwrap();
/// h.push(2.0, 0.5).unwrap();
/// assert_eq!(h.distance_since(0.5).unwrap(), 0.75); // interpolated at t = 0.5 s
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct OdometryHistory {
    horizon_s: f64,
    /// (time s, cumulative longitudinal meters).
    entries: VecDeque<(f64, f64)>,
}

impl OdometryHistory {
    /// An empty history keeping `horizon_s` seconds (at least the longest matching
    /// latency; the dissertation's landmark search averages 3 s). A NaN horizon prunes by
    /// the entry bound only; a negative one keeps just the latest two entries.
    #[must_use]
    pub fn new(horizon_s: f64) -> Self {
        Self {
            horizon_s,
            entries: VecDeque::new(),
        }
    }

    /// Records a motion of `delta_m` meters (signed, longitudinal, |δ| ≤ [`MAX_STEP_M`])
    /// ending at `time_s`.
    ///
    /// # Errors
    /// [`LocError::NonFiniteInput`], [`LocError::InputOutOfRange`],
    /// [`LocError::TimeNotMonotonic`]; the history is unchanged.
    pub fn push(&mut self, time_s: f64, delta_m: f64) -> Result<(), LocError> {
        self.check(time_s, delta_m)?;
        let last_d = self.entries.back().map_or(0.0, |e| e.1);
        self.entries.push_back((time_s, last_d + delta_m));
        if self.entries.len() > MAX_HISTORY_ENTRIES {
            self.entries.pop_front();
        }
        // Keep one entry at or before the horizon so interpolation still works there.
        while self.entries.len() > 2 && self.entries[1].0 <= time_s - self.horizon_s {
            self.entries.pop_front();
        }
        Ok(())
    }

    /// Number of kept entries (at most [`MAX_HISTORY_ENTRIES`]).
    #[must_use]
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when nothing was recorded yet.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The checks of [`push`](Self::push), without recording.
    ///
    /// # Errors
    /// As [`push`](Self::push).
    pub fn check(&self, time_s: f64, delta_m: f64) -> Result<(), LocError> {
        for (name, value) in [("time_s", time_s), ("delta_m", delta_m)] {
            if !value.is_finite() {
                return Err(LocError::NonFiniteInput { name, value });
            }
        }
        if delta_m.abs() > MAX_STEP_M {
            return Err(LocError::InputOutOfRange {
                name: "delta_m",
                value: delta_m,
                limit: MAX_STEP_M,
            });
        }
        match self.entries.back() {
            Some(&(last_s, _)) if time_s < last_s => {
                Err(LocError::TimeNotMonotonic { time_s, last_s })
            }
            _ => Ok(()),
        }
    }

    /// Oldest time still covered, seconds (`None` while empty).
    #[must_use]
    pub fn oldest_s(&self) -> Option<f64> {
        self.entries.front().map(|e| e.0)
    }

    /// Longitudinal meters driven between `time_s` and the latest entry (linear
    /// interpolation between entries; 0 for times after the latest).
    ///
    /// # Errors
    /// [`LocError::ObservationTooOld`] when `time_s` is before the oldest entry, not
    /// finite, or the history is empty.
    pub fn distance_since(&self, time_s: f64) -> Result<f64, LocError> {
        let too_old = || LocError::ObservationTooOld {
            time_s,
            oldest_s: self.oldest_s().unwrap_or(f64::NAN),
        };
        let (&(t0, _), &(tn, dn)) = match (self.entries.front(), self.entries.back()) {
            (Some(a), Some(b)) => (a, b),
            _ => return Err(too_old()),
        };
        if !time_s.is_finite() || time_s < t0 {
            return Err(too_old());
        }
        if time_s >= tn {
            return Ok(0.0);
        }
        // First entry strictly after time_s; it exists because time_s < tn.
        let i = self.entries.partition_point(|e| e.0 <= time_s);
        let (ta, da) = self.entries[i - 1];
        let (tb, db) = self.entries[i];
        let d_at = if tb > ta {
            // Halved (exactly) so that time stamps near ±f64::MAX cannot overflow to ∞/∞.
            let t = (0.5 * time_s - 0.5 * ta) / (0.5 * tb - 0.5 * ta);
            da + (db - da) * t
        } else {
            db
        };
        Ok(dn - d_at)
    }
}

/// Every location reached by moving `loc` by `distance_m` along the map, one per branch
/// at intersections (the intersection rule of 5.2.1 without choosing), at most
/// `max_branches` of them (the first ones in map order). Time does not grow with the
/// distance: loops without choices are skipped arithmetically
/// ([`TopologicalMap::walk`]) and at most [`MAX_BRANCH_CHOICES`] intersections are expanded.
///
/// # Errors
/// Map errors for an invalid location; [`LocError::NonFiniteInput`] for a NaN or infinite
/// distance; [`TopologicalMapError::TooManyBranches`] past the intersection bound.
pub fn advance_all_branches(
    map: &TopologicalMap,
    loc: Location,
    distance_m: f64,
    max_branches: usize,
) -> Result<Vec<Location>, LocError> {
    map.validate(loc)?;
    if !distance_m.is_finite() {
        return Err(LocError::NonFiniteInput {
            name: "distance_m",
            value: distance_m,
        });
    }
    let (seg, forward, remaining) = map.start_move(loc, distance_m)?;
    let mut out = Vec::new();
    // Work list of (segment entered, meters still to go from its entry end).
    let mut work = vec![(seg, remaining)];
    let mut expanded = 0usize;
    while let Some((seg, r)) = work.pop() {
        match map.walk(seg, forward, r)? {
            Walk::Arrived(l) | Walk::DeadEnd { location: l, .. } => out.push(l),
            Walk::Branch {
                candidates,
                remaining_m,
            } => {
                expanded += 1;
                if expanded > MAX_BRANCH_CHOICES {
                    return Err(TopologicalMapError::TooManyBranches {
                        limit: MAX_BRANCH_CHOICES,
                    }
                    .into());
                }
                // Room for new branches: each pending item ends as one output.
                let room = max_branches.saturating_sub(out.len() + work.len()).max(1);
                for &s in candidates.iter().take(room).rev() {
                    work.push((s, remaining_m));
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    #[test]
    fn history_interpolates_and_prunes() {
        let mut h = OdometryHistory::new(2.0);
        for i in 0..=10 {
            h.push(f64::from(i) * 0.5, 0.25).unwrap();
        }
        // Cumulative 2.75 m at t = 5 s; 0.5 m/s.
        assert!((h.distance_since(4.0).unwrap() - 0.5).abs() < 1e-12);
        assert!((h.distance_since(3.25).unwrap() - 0.875).abs() < 1e-12);
        assert_eq!(h.distance_since(6.0).unwrap(), 0.0);
        // Pruned to about the 2 s horizon.
        assert_eq!(h.oldest_s(), Some(3.0));
        assert!(matches!(
            h.distance_since(1.0),
            Err(LocError::ObservationTooOld { .. })
        ));
        assert!(matches!(
            h.push(4.0, 0.1),
            Err(LocError::TimeNotMonotonic { .. })
        ));
        assert!(OdometryHistory::new(1.0).distance_since(0.0).is_err());
    }

    #[test]
    fn branches_at_an_intersection() {
        // West road (10 m) into a T with north and south branches (5 m each).
        let map = TopologicalMap::new(
            vec![
                Point2::new(-10.0, 0.0),
                Point2::new(0.0, 0.0),
                Point2::new(0.0, 5.0),
                Point2::new(0.0, -5.0),
            ],
            vec![[0, 1], [1, 2], [1, 3]],
            vec![vec![0], vec![1], vec![2]],
        )
        .unwrap();
        let got = advance_all_branches(&map, Location::new(0, 0.8), 3.0, 8).unwrap();
        assert_eq!(got, vec![Location::new(1, 0.2), Location::new(2, 0.2)]);
        let got = advance_all_branches(&map, Location::new(0, 0.8), 1.0, 8).unwrap();
        assert_eq!(got, vec![Location::new(0, 0.9)]);
        let got = advance_all_branches(&map, Location::new(1, 0.2), -3.0, 8).unwrap();
        assert_eq!(got, vec![Location::new(0, 0.8)]);
        let got = advance_all_branches(&map, Location::new(0, 0.8), 30.0, 8).unwrap();
        assert_eq!(got, vec![Location::new(1, 1.0), Location::new(2, 1.0)]);
    }
}
