//! The chapter-3 steering vote (lateral difference estimation, dissertation 3.2.1.2, adapted
//! from Chen & Birchfield's (dissertation ref. 24) on matched salient regions).
//!
//! Each SIFT keypoint pair of a matched region votes with its horizontal coordinates, origin
//! at the image center: `X_t` in the input region, `X_d` in the database region.
//! * `X_t > X_d` and `X_t > 0`: turn right;
//! * else `X_t < X_d` and `X_t < 0`: turn left;
//! * else go straight.
//!
//! The majority wins. The rotation command is proportional to the mean horizontal difference
//! of the winning pairs, in [-1, 1], positive = counter-clockwise (left), the workspace's angle
//! convention (the dissertation's 3.2.1.2 mixes sign conventions; this is our choice).

use crate::VisionError;

/// The three candidate headings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Turn {
    /// Turn left (counter-clockwise).
    Left,
    /// Keep the heading.
    Straight,
    /// Turn right (clockwise).
    Right,
}

/// Parameters of [`steering_vote`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SteeringParams {
    /// Mean horizontal difference, as a fraction of the image width, that commands a full
    /// turn (|rotation| = 1). The dissertation says only "proportional"; 0.5 (half the image)
    /// is our choice.
    pub full_turn_fraction: f32,
}

impl Default for SteeringParams {
    fn default() -> Self {
        Self {
            full_turn_fraction: 0.5,
        }
    }
}

/// Outcome of the vote.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SteeringVote {
    /// The majority heading; ties and an empty vote give [`Turn::Straight`].
    pub turn: Turn,
    /// Votes for left, straight and right.
    pub votes: [usize; 3],
    /// Mean |X_t - X_d| of the pairs that voted for `turn`, pixels (0 when straight).
    pub mean_difference_px: f32,
    /// Rotation command in [-1, 1], positive counter-clockwise (left).
    pub rotation: f32,
}

/// The vote of one pair, `x_input` and `x_database` relative to the image center (pixels).
#[must_use]
pub fn pair_vote(x_input: f32, x_database: f32) -> Turn {
    if x_input > x_database && x_input > 0.0 {
        Turn::Right
    } else if x_input < x_database && x_input < 0.0 {
        Turn::Left
    } else {
        Turn::Straight
    }
}

/// Majority vote over keypoint pairs `(x_input, x_database)` given as pixel columns of
/// images `image_width` pixels wide (pixel centers; the origin is moved to the image center,
/// `(width - 1) / 2`).
///
/// Errors: [`VisionError::InvalidParameter`] for a zero width or a non-positive
/// `full_turn_fraction`; [`VisionError::NonFinite`] for NaN coordinates.
///
/// # Example
/// ```
/// use beobot_vision::steering::{steering_vote, SteeringParams, Turn};
/// // 640 px wide, center 319.5. The landmark sits 40 px further right in the input than in
/// // the database, right of center: both pairs say "turn right".
/// let v = steering_vote(&[(400.0, 360.0), (500.0, 460.0)], 640, &SteeringParams::default()).unwrap();
/// assert_eq!(v.turn, Turn::Right);
/// assert_eq!(v.votes, [0, 0, 2]);
/// assert_eq!(v.mean_difference_px, 40.0);
/// assert_eq!(v.rotation, -0.125); // 40 / (0.5 * 640), clockwise
/// ```
pub fn steering_vote(
    pairs: &[(f32, f32)],
    image_width: u32,
    params: &SteeringParams,
) -> Result<SteeringVote, VisionError> {
    if image_width == 0 {
        return Err(VisionError::InvalidParameter {
            name: "image_width",
            reason: "must be > 0".to_string(),
        });
    }
    if !(params.full_turn_fraction.is_finite() && params.full_turn_fraction > 0.0) {
        return Err(VisionError::InvalidParameter {
            name: "full_turn_fraction",
            reason: "must be finite and > 0".to_string(),
        });
    }
    if pairs.iter().any(|(a, b)| !(a.is_finite() && b.is_finite())) {
        return Err(VisionError::NonFinite);
    }
    let center = (image_width as f32 - 1.0) / 2.0;
    let mut votes = [0usize; 3];
    let mut sums = [0.0f64; 3];
    for &(t, d) in pairs {
        let (xt, xd) = (t - center, d - center);
        let k = match pair_vote(xt, xd) {
            Turn::Left => 0,
            Turn::Straight => 1,
            Turn::Right => 2,
        };
        votes[k] += 1;
        sums[k] += f64::from((xt - xd).abs());
    }
    let max = *votes.iter().max().unwrap_or(&0);
    let winners = votes.iter().filter(|&&v| v == max).count();
    let turn = if max == 0 || winners > 1 {
        Turn::Straight
    } else if votes[0] == max {
        Turn::Left
    } else if votes[2] == max {
        Turn::Right
    } else {
        Turn::Straight
    };
    let (mean, sign) = match turn {
        Turn::Left => ((sums[0] / votes[0] as f64) as f32, 1.0),
        Turn::Right => ((sums[2] / votes[2] as f64) as f32, -1.0),
        Turn::Straight => (0.0, 0.0),
    };
    let full = params.full_turn_fraction * image_width as f32;
    let rotation = (sign * mean / full).clamp(-1.0, 1.0);
    Ok(SteeringVote {
        turn,
        votes,
        mean_difference_px: mean,
        rotation,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn the_six_cases_of_figure_3_5() {
        // Right: X_t > X_d with X_t > 0, for X_d on either side of the midline.
        assert_eq!(pair_vote(50.0, 10.0), Turn::Right);
        assert_eq!(pair_vote(50.0, -10.0), Turn::Right);
        // Left: X_t < X_d with X_t < 0.
        assert_eq!(pair_vote(-50.0, -10.0), Turn::Left);
        assert_eq!(pair_vote(-50.0, 10.0), Turn::Left);
        // Straight: the landmark moved toward the center, or did not move.
        assert_eq!(pair_vote(10.0, 50.0), Turn::Straight);
        assert_eq!(pair_vote(-10.0, -50.0), Turn::Straight);
        assert_eq!(pair_vote(5.0, 5.0), Turn::Straight);
    }

    #[test]
    fn majority_ties_and_empty() {
        let p = SteeringParams::default();
        // Width 101: center 50. Two left votes (x_t = 20 < x_d = 30, left of center), one right.
        let v = steering_vote(&[(20.0, 30.0), (10.0, 40.0), (90.0, 80.0)], 101, &p).unwrap();
        assert_eq!(v.turn, Turn::Left);
        assert_eq!(v.votes, [2, 0, 1]);
        assert_eq!(v.mean_difference_px, 20.0);
        assert!((v.rotation - 20.0 / 50.5).abs() < 1e-6);
        let tie = steering_vote(&[(20.0, 30.0), (90.0, 80.0)], 101, &p).unwrap();
        assert_eq!((tie.turn, tie.rotation), (Turn::Straight, 0.0));
        let none = steering_vote(&[], 101, &p).unwrap();
        assert_eq!((none.turn, none.votes), (Turn::Straight, [0, 0, 0]));
        assert!(steering_vote(&[(f32::NAN, 1.0)], 101, &p).is_err());
        assert!(steering_vote(&[], 0, &p).is_err());
    }

    proptest! {
        #[test]
        fn mirroring_swaps_left_and_right(ints in proptest::collection::vec((0u16..640, 0u16..640), 0..40)) {
            // Whole and half pixels keep the mirrored arithmetic exact.
            let pairs: Vec<(f32, f32)> = ints.iter().map(|&(a, b)| (f32::from(a) * 0.5 + 100.0, f32::from(b) * 0.5 + 100.0)).collect();
            let p = SteeringParams::default();
            let v = steering_vote(&pairs, 640, &p).unwrap();
            let mirrored: Vec<(f32, f32)> = pairs.iter().map(|&(a, b)| (639.0 - a, 639.0 - b)).collect();
            let m = steering_vote(&mirrored, 640, &p).unwrap();
            prop_assert_eq!(v.votes[0], m.votes[2]);
            prop_assert_eq!(v.votes[2], m.votes[0]);
            prop_assert!((v.rotation + m.rotation).abs() < 1e-5);
            prop_assert!(v.rotation.abs() <= 1.0);
            prop_assert_eq!(v.votes.iter().sum::<usize>(), pairs.len());
        }
    }
}
