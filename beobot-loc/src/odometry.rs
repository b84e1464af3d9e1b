//! Kalman filter fusing wheel encoders and IMU heading (dissertation 5.2.1).
//!
//! State x = (θ, d): absolute heading θ (radians, counter-clockwise, wrapped to (−π, π])
//! and distance travelled d (meters). The wheel encoders drive the prediction of a
//! differential-drive base: for left/right wheel distances l, r and track width b,
//! θ ← θ + (r − l)/b and d ← d + (l + r)/2, with each wheel's error σ_w = k·|w| + c
//! (k = slip fraction, c = quantisation floor) propagated through the Jacobian, so the
//! process noise has the θ–d cross term (σ_r² − σ_l²)/(2b). The IMU measures θ directly
//! (H = [1 0]). The motion fed to Monte-Carlo localization is the longitudinal distance
//! u_t = Δd · cos(θ − θψ) (5.2.1), θψ being the filtered road direction
//! of 5.2.2.1.
//!
//! ```
//! use beobot_loc::odometry::{OdometryKalman, OdometryParams};
//! let mut kf = OdometryKalman::new(0.0, OdometryParams::default());
//! kf.predict_wheels(0.10, 0.10).unwrap(); // both wheels 10 cm: straight ahead
//! kf.update_imu_heading(0.0).unwrap();
//! assert!((kf.distance_m() - 0.10).abs() < 1e-12);
//! // Road heading 60° off the robot heading: half the distance is longitudinal.
//! let u = kf.take_longitudinal_m(std::f64::consts::FRAC_PI_3).unwrap();
//! assert!((u - 0.05).abs() < 1e-12);
//! ```

use nalgebra::{Matrix2, Vector2};

use crate::LocError;

/// Largest accepted wheel travel per [`OdometryKalman::predict_wheels`] call, meters.
pub const MAX_WHEEL_STEP_M: f64 = 1e3;

/// Beobot 2.0's wheel separation, meters (Beobot 2.0 code; the same value as
/// `beobot_nav::robot::WHEEL_SEPARATION_M` and `beobot_hw`'s odometry default).
pub const WHEEL_SEPARATION_M: f64 = 0.51;

/// Noise parameters of [`OdometryKalman`]. The dissertation gives none; the defaults are
/// typical of a wheelchair base with quadrature encoders and a MEMS IMU. Every field must be
/// finite and within the range given on it (checked by each update), so that the filter
/// cannot produce NaN or infinite states.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct OdometryParams {
    /// Distance between the wheel contact points, meters ([`WHEEL_SEPARATION_M`], the
    /// Beobot 2.0 code's 0.51 m); [0.001, 1000].
    pub track_width_m: f64,
    /// Wheel-distance error as a fraction of the wheel's travel (slip), dimensionless;
    /// [0, 10].
    pub wheel_slip_fraction: f64,
    /// Additive wheel-distance error per prediction, meters (encoder quantisation);
    /// [0, 1000].
    pub wheel_noise_m: f64,
    /// Standard deviation of an IMU heading reading, radians (1° default); [1e-9, 1000]
    /// (above 0, so the Kalman gain's denominator never vanishes).
    pub imu_heading_sigma_rad: f64,
    /// Initial heading standard deviation, radians; [0, 1000].
    pub initial_heading_sigma_rad: f64,
}

impl Default for OdometryParams {
    fn default() -> Self {
        Self {
            track_width_m: WHEEL_SEPARATION_M,
            wheel_slip_fraction: 0.05,
            wheel_noise_m: 1e-4,
            imu_heading_sigma_rad: 1f64.to_radians(),
            initial_heading_sigma_rad: 10f64.to_radians(),
        }
    }
}

impl OdometryParams {
    /// Checks every field against the range documented on it.
    ///
    /// # Errors
    /// [`LocError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), LocError> {
        let checks = [
            ("track_width_m", self.track_width_m, 1e-3, 1e3),
            ("wheel_slip_fraction", self.wheel_slip_fraction, 0.0, 10.0),
            ("wheel_noise_m", self.wheel_noise_m, 0.0, 1e3),
            (
                "imu_heading_sigma_rad",
                self.imu_heading_sigma_rad,
                1e-9,
                1e3,
            ),
            (
                "initial_heading_sigma_rad",
                self.initial_heading_sigma_rad,
                0.0,
                1e3,
            ),
        ];
        for (name, value, lo, hi) in checks {
            if !(lo..=hi).contains(&value) {
                return Err(LocError::InvalidParameter { name, value });
            }
        }
        Ok(())
    }
}

/// Wraps an angle to (−π, π] (NaN and ±∞ give NaN). Exact remainder, so even huge finite
/// angles land in range.
#[must_use]
pub fn wrap_angle_rad(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    // rem_euclid is exact (fmod), unlike a − 2π·round(a/2π), which leaves |a| ≫ π for
    // |a| above ~1e16.
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

/// The fused-odometry Kalman filter of 5.2.1 (state θ, d; see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct OdometryKalman {
    params: OdometryParams,
    /// (θ rad, d m).
    state: Vector2<f64>,
    covariance: Matrix2<f64>,
    /// d at the last [`take_longitudinal_m`](Self::take_longitudinal_m).
    taken_m: f64,
}

impl OdometryKalman {
    /// A filter at heading `heading_rad`, distance 0, with the initial heading σ of
    /// `params`. Invalid parameters and a NaN or infinite heading are reported by every
    /// update ([`LocError::InvalidParameter`], [`LocError::NonFiniteInput`]).
    #[must_use]
    pub fn new(heading_rad: f64, params: OdometryParams) -> Self {
        let s = params.initial_heading_sigma_rad;
        Self {
            params,
            state: Vector2::new(wrap_angle_rad(heading_rad), 0.0),
            covariance: Matrix2::new(s * s, 0.0, 0.0, 0.0),
            taken_m: 0.0,
        }
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &OdometryParams {
        &self.params
    }

    /// Heading estimate θ in radians, (−π, π].
    #[must_use]
    pub fn heading_rad(&self) -> f64 {
        self.state[0]
    }

    /// Distance travelled d in meters since construction.
    #[must_use]
    pub fn distance_m(&self) -> f64 {
        self.state[1]
    }

    /// State covariance [[σθ², σθd], [σθd, σd²]].
    #[must_use]
    pub fn covariance(&self) -> Matrix2<f64> {
        self.covariance
    }

    /// Prediction from the wheel encoders: `left_m`, `right_m` are the distances each
    /// wheel rolled since the last call (negative = backwards).
    ///
    /// # Errors
    /// [`LocError::NonFiniteInput`], [`LocError::InputOutOfRange`] (a wheel travel beyond
    /// ±[`MAX_WHEEL_STEP_M`]), [`LocError::InvalidParameter`]; the state is unchanged.
    pub fn predict_wheels(&mut self, left_m: f64, right_m: f64) -> Result<(), LocError> {
        self.check()?;
        for (name, value) in [("left_m", left_m), ("right_m", right_m)] {
            if !value.is_finite() {
                return Err(LocError::NonFiniteInput { name, value });
            }
            if value.abs() > MAX_WHEEL_STEP_M {
                return Err(LocError::InputOutOfRange {
                    name,
                    value,
                    limit: MAX_WHEEL_STEP_M,
                });
            }
        }
        let b = self.params.track_width_m;
        self.state[0] = wrap_angle_rad(self.state[0] + (right_m - left_m) / b);
        self.state[1] += 0.5 * (left_m + right_m);
        let sigma = |w: f64| self.params.wheel_slip_fraction * w.abs() + self.params.wheel_noise_m;
        let (vl, vr) = (sigma(left_m).powi(2), sigma(right_m).powi(2));
        // J = d(θ, d)/d(l, r) = [[-1/b, 1/b], [1/2, 1/2]]; Q = J diag(vl, vr) Jᵀ.
        let q = Matrix2::new(
            (vl + vr) / (b * b),
            (vr - vl) / (2.0 * b),
            (vr - vl) / (2.0 * b),
            (vl + vr) / 4.0,
        );
        self.covariance += q;
        Ok(())
    }

    /// Correction from an absolute IMU heading reading `yaw_rad` (the innovation is
    /// wrapped to (−π, π]).
    ///
    /// # Errors
    /// [`LocError::NonFiniteInput`], [`LocError::InvalidParameter`]; the state is unchanged.
    pub fn update_imu_heading(&mut self, yaw_rad: f64) -> Result<(), LocError> {
        self.check()?;
        if !yaw_rad.is_finite() {
            return Err(LocError::NonFiniteInput {
                name: "yaw_rad",
                value: yaw_rad,
            });
        }
        let r = self.params.imu_heading_sigma_rad.powi(2);
        let p = self.covariance;
        let innovation = wrap_angle_rad(yaw_rad - self.state[0]);
        let s = p[(0, 0)] + r;
        let k = Vector2::new(p[(0, 0)] / s, p[(1, 0)] / s);
        self.state += k * innovation;
        self.state[0] = wrap_angle_rad(self.state[0]);
        // Joseph form keeps the covariance symmetric positive semi-definite.
        let i_kh = Matrix2::new(1.0 - k[0], 0.0, -k[1], 1.0);
        self.covariance = i_kh * p * i_kh.transpose() + k * k.transpose() * r;
        Ok(())
    }

    /// Parameters valid and the state (from the initial heading) finite.
    fn check(&self) -> Result<(), LocError> {
        self.params.validate()?;
        for (name, value) in [
            ("initial heading_rad", self.state[0]),
            ("distance_m", self.state[1]),
        ] {
            if !value.is_finite() {
                return Err(LocError::NonFiniteInput { name, value });
            }
        }
        Ok(())
    }

    /// Total longitudinal distance d·cos(θ − θψ) in meters for road direction
    /// `road_heading_rad` (5.2.1).
    ///
    /// # Errors
    /// [`LocError::NonFiniteInput`] for a non-finite road heading or filter state.
    pub fn longitudinal_m(&self, road_heading_rad: f64) -> Result<f64, LocError> {
        self.check_road(road_heading_rad)?;
        Ok(self.state[1] * (self.state[0] - road_heading_rad).cos())
    }

    fn check_road(&self, road_heading_rad: f64) -> Result<(), LocError> {
        if !road_heading_rad.is_finite() {
            return Err(LocError::NonFiniteInput {
                name: "road_heading_rad",
                value: road_heading_rad,
            });
        }
        self.check()
    }

    /// The motion input of Monte-Carlo localization: the distance travelled since the
    /// previous call, times cos(θ − θψ) (u_t of 5.2.1), in meters.
    ///
    /// # Errors
    /// [`LocError::NonFiniteInput`] for a non-finite road heading or filter state;
    /// [`LocError::InvalidParameter`].
    pub fn take_longitudinal_m(&mut self, road_heading_rad: f64) -> Result<f64, LocError> {
        self.check_road(road_heading_rad)?;
        let delta = self.state[1] - self.taken_m;
        self.taken_m = self.state[1];
        Ok(delta * (self.state[0] - road_heading_rad).cos())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn noiseless() -> OdometryParams {
        OdometryParams {
            wheel_slip_fraction: 0.0,
            wheel_noise_m: 0.0,
            ..OdometryParams::default()
        }
    }

    #[test]
    fn straight_line_closed_form() {
        // No process noise, a wrong initial heading θ0 = 0.3 rad with variance P0 and a
        // constant IMU reading z = 0: after n updates the scalar Kalman recursion gives
        // P_n = P0·R/(R + n·P0) and θ_n = θ0·R/(R + n·P0).
        let params = OdometryParams {
            initial_heading_sigma_rad: 0.2,
            imu_heading_sigma_rad: 0.1,
            ..noiseless()
        };
        let (p0, r) = (0.04, 0.01);
        let mut kf = OdometryKalman::new(0.3, params);
        for n in 1..=20 {
            kf.predict_wheels(0.05, 0.05).unwrap();
            kf.update_imu_heading(0.0).unwrap();
            let expect = 0.3 * r / (r + f64::from(n) * p0);
            assert!((kf.heading_rad() - expect).abs() < 1e-12, "n={n}");
            let pn = p0 * r / (r + f64::from(n) * p0);
            assert!((kf.covariance()[(0, 0)] - pn).abs() < 1e-15);
            assert!((kf.distance_m() - 0.05 * f64::from(n)).abs() < 1e-12);
        }
        assert_eq!(kf.covariance()[(1, 1)], 0.0);
    }

    #[test]
    fn process_noise_of_a_turn() {
        // Left 0.1 m, right 0.2 m, k = 0.1, c = 0, b = 0.5: σl = 0.01, σr = 0.02;
        // Q = [[(1e-4+4e-4)/0.25, (4e-4-1e-4)/1.0], [.., (5e-4)/4]].
        let params = OdometryParams {
            track_width_m: 0.5,
            wheel_slip_fraction: 0.1,
            wheel_noise_m: 0.0,
            initial_heading_sigma_rad: 0.0,
            ..OdometryParams::default()
        };
        let mut kf = OdometryKalman::new(0.0, params);
        kf.predict_wheels(0.1, 0.2).unwrap();
        assert!((kf.heading_rad() - 0.2).abs() < 1e-12);
        assert!((kf.distance_m() - 0.15).abs() < 1e-12);
        let p = kf.covariance();
        assert!((p[(0, 0)] - 2e-3).abs() < 1e-15);
        assert!((p[(0, 1)] - 3e-4).abs() < 1e-15);
        assert!((p[(1, 1)] - 1.25e-4).abs() < 1e-15);
        // An IMU reading then also moves d through the cross covariance: K_d = 3e-4/S.
        kf.update_imu_heading(0.1).unwrap();
        let s = 2e-3 + 1f64.to_radians().powi(2);
        assert!((kf.distance_m() - (0.15 + 3e-4 / s * -0.1)).abs() < 1e-12);
    }

    #[test]
    fn heading_wraps_and_innovation_wraps() {
        let mut kf = OdometryKalman::new(3.1, noiseless());
        kf.update_imu_heading(-3.1).unwrap();
        // The innovation is +0.083 rad across ±π, not −6.2 rad.
        assert!(kf.heading_rad().abs() > 3.1);
        assert!((wrap_angle_rad(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle_rad(-std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mut kf = OdometryKalman::new(0.0, OdometryParams::default());
        assert!(matches!(
            kf.predict_wheels(f64::NAN, 0.0),
            Err(LocError::NonFiniteInput { name: "left_m", .. })
        ));
        assert!(kf.update_imu_heading(f64::INFINITY).is_err());
        assert!(kf.take_longitudinal_m(f64::NAN).is_err());
        let mut bad = OdometryKalman::new(
            0.0,
            OdometryParams {
                track_width_m: 0.0,
                ..OdometryParams::default()
            },
        );
        assert!(matches!(
            bad.predict_wheels(0.1, 0.1),
            Err(LocError::InvalidParameter {
                name: "track_width_m",
                ..
            })
        ));
    }

    proptest! {
        #[test]
        fn covariance_stays_symmetric_psd(
            steps in prop::collection::vec((-0.2f64..0.2, -0.2f64..0.2, -4.0f64..4.0), 1..60)
        ) {
            let mut kf = OdometryKalman::new(0.0, OdometryParams::default());
            for (l, r, yaw) in steps {
                kf.predict_wheels(l, r).unwrap();
                kf.update_imu_heading(yaw).unwrap();
                let p = kf.covariance();
                prop_assert!((p[(0, 1)] - p[(1, 0)]).abs() < 1e-12);
                prop_assert!(p[(0, 0)] >= 0.0 && p[(1, 1)] >= 0.0);
                prop_assert!(p.determinant() >= -1e-15);
                prop_assert!(kf.heading_rad() > -std::f64::consts::PI - 1e-12);
                prop_assert!(kf.heading_rad() <= std::f64::consts::PI + 1e-12);
            }
        }
    }
}
