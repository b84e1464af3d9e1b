//! The robot's rectangular footprint and the point queries the planners run against it.
//!
//! Robot frame: x forward, y to the left, meters, origin at the robot's reference point (the
//! center of the rectangle). The dissertation models the robot as a square for the elastic
//! band's closest-obstacle queries and checks "the robot shape" along each DWA arc (5.2.2.3).

use nalgebra::{Isometry2, Point2, Vector2};

use crate::NavError;
use crate::error::check_range;

/// Largest half extent [`Footprint::validate`] accepts, meters: far beyond any robot, and
/// small enough that the planners' geometry stays finite in `f32`.
pub const MAX_HALF_EXTENT_M: f32 = 100.0;

/// An axis-aligned rectangle centerd on the robot's reference point (robot frame).
///
/// # Example
/// ```
/// use beobot_nav::footprint::Footprint;
/// use nalgebra::Point2;
/// let f = Footprint::square(0.6).unwrap();
/// assert!(f.contains(Point2::new(0.29, -0.29)));
/// assert!((f.distance_to(Point2::new(1.0, 0.0)) - 0.7).abs() < 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Footprint {
    /// Half the length along the robot's x axis (forward), meters; > 0 and at most
    /// [`MAX_HALF_EXTENT_M`].
    pub half_length_m: f32,
    /// Half the width along the robot's y axis (left), meters; > 0 and at most
    /// [`MAX_HALF_EXTENT_M`].
    pub half_width_m: f32,
}

impl Default for Footprint {
    /// A 0.60 m square: the elastic band models the robot as a square (5.2.2.3), with the side
    /// the larger of Beobot 2.0's 57 cm x 60 cm (Table 3.1).
    fn default() -> Self {
        Self {
            half_length_m: 0.3,
            half_width_m: 0.3,
        }
    }
}

impl Footprint {
    /// A `length_m` x `width_m` rectangle (length along x). `None` unless both are finite
    /// and > 0. (The planners also require [`Footprint::validate`]'s upper bound.)
    #[must_use]
    pub fn rectangle(length_m: f32, width_m: f32) -> Option<Self> {
        let ok = |v: f32| v.is_finite() && v > 0.0;
        (ok(length_m) && ok(width_m)).then(|| Self {
            half_length_m: length_m / 2.0,
            half_width_m: width_m / 2.0,
        })
    }

    /// Checks the footprint the planners are given (its fields are public, and
    /// [`Footprint::inflated`] does not check its margin).
    ///
    /// # Errors
    /// [`NavError::InvalidParameter`] unless both half extents are > 0 and at most
    /// [`MAX_HALF_EXTENT_M`] (NaN fails).
    pub fn validate(&self) -> Result<(), NavError> {
        const REASON: &str = "must be > 0 and <= MAX_HALF_EXTENT_M (100 m)";
        for (name, v) in [
            ("footprint.half_length_m", self.half_length_m),
            ("footprint.half_width_m", self.half_width_m),
        ] {
            check_range(name, v, f32::MIN_POSITIVE, MAX_HALF_EXTENT_M, REASON)?;
        }
        Ok(())
    }

    /// A square of side `side_m`. `None` unless the side is finite and > 0.
    #[must_use]
    pub fn square(side_m: f32) -> Option<Self> {
        Self::rectangle(side_m, side_m)
    }

    /// The same footprint grown by `margin_m` on every side (a negative margin shrinks it).
    /// Not checked: a NaN or excessive margin gives a footprint the planners reject.
    #[must_use]
    pub fn inflated(self, margin_m: f32) -> Self {
        Self {
            half_length_m: self.half_length_m + margin_m,
            half_width_m: self.half_width_m + margin_m,
        }
    }

    /// Distance from the center to a corner, meters.
    #[must_use]
    pub fn circumradius(&self) -> f32 {
        self.half_length_m.hypot(self.half_width_m)
    }

    /// Whether `p` (robot frame) lies inside or on the rectangle.
    #[must_use]
    pub fn contains(&self, p: Point2<f32>) -> bool {
        p.x.abs() <= self.half_length_m && p.y.abs() <= self.half_width_m
    }

    /// Euclidean distance from `p` (robot frame) to the rectangle, 0 inside.
    #[must_use]
    pub fn distance_to(&self, p: Point2<f32>) -> f32 {
        self.offset_to(p).norm()
    }

    /// The vector from the rectangle's closest point to `p`: zero when `p` is inside.
    #[must_use]
    pub(crate) fn offset_to(&self, p: Point2<f32>) -> Vector2<f32> {
        let dx = (p.x.abs() - self.half_length_m).max(0.0);
        let dy = (p.y.abs() - self.half_width_m).max(0.0);
        Vector2::new(dx.copysign(p.x), dy.copysign(p.y))
    }

    /// Whether the footprint placed at `pose` contains the obstacle `o` (both in the same
    /// frame).
    #[must_use]
    pub fn contains_at(&self, pose: &Isometry2<f32>, o: Point2<f32>) -> bool {
        self.contains(pose.inverse_transform_point(&o))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_and_offset_by_hand() {
        let f = Footprint::rectangle(1.0, 0.4).unwrap();
        // Corner region: (0.8, 0.5) is 0.3 beyond x and 0.3 beyond y.
        let d = f.distance_to(Point2::new(0.8, -0.5));
        assert!((d - 0.3f32.hypot(0.3)).abs() < 1e-6);
        assert_eq!(f.offset_to(Point2::new(0.8, -0.5)), Vector2::new(0.3, -0.3));
        assert_eq!(f.distance_to(Point2::new(0.1, 0.1)), 0.0);
        assert!(f.contains(Point2::new(0.5, 0.2)));
        assert!(!f.contains(Point2::new(0.51, 0.0)));
        assert!(Footprint::square(0.0).is_none());
        assert!(Footprint::square(f32::NAN).is_none());
    }

    #[test]
    fn contains_at_rotated_pose() {
        let f = Footprint::rectangle(1.0, 0.2).unwrap();
        // Rotated by 90 deg at (1, 1) the long axis points along world y.
        let t = std::f32::consts::FRAC_PI_2;
        let pose = Isometry2::new(Vector2::new(1.0, 1.0), t);
        assert!(f.contains_at(&pose, Point2::new(1.0, 1.45)));
        assert!(!f.contains_at(&pose, Point2::new(1.45, 1.0)));
    }
}
