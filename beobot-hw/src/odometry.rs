//! Wheel-encoder odometry for a differential drive (Beobot 2.0's BeoPilot board: 10-inch
//! wheels, 21:1 gearing, 4000 counts per motor revolution → 105 267.836 counts per meter,
//! wheel separation 0.51 m).
//!
//! Per sample, with counts ΔL, ΔR since the last sample, k meters per count and track W:
//! dl = ΔL·k, dr = ΔR·k, d = (dl + dr)/2, dθ = (dr − dl)/W, then by default the midpoint rule
//! x' = x + d·cos(θ + dθ/2), y' = y + d·sin(θ + dθ/2), θ' = θ + dθ (the iLab code used the new
//! heading θ', available as [`Integration::NewHeading`]). Counter differences use wrapping
//! 32-bit subtraction, so rollover is harmless. x forward, y left, θ counter-clockwise.

use crate::error::HwError;

/// How the heading enters the position update.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Integration {
    /// cos/sin of θ + dθ/2 (second order; the default).
    Midpoint,
    /// cos/sin of the new heading θ + dθ (what the iLab BeoPilot code does).
    NewHeading,
}

/// Odometry parameters; `Default` = Beobot 2.0's values.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct WheelOdometryParams {
    /// Encoder counts per meter of wheel travel (84 000 per wheel revolution / (π · 10 in)).
    pub ticks_per_meter: f64,
    /// Distance between the wheels, meters.
    pub wheel_base_m: f64,
    /// Sign applied to left counts (+1 or −1; the two iLab versions disagree).
    pub left_sign: f64,
    /// Sign applied to right counts.
    pub right_sign: f64,
    /// Swap the left and right counters.
    pub swap_sides: bool,
    /// Position update rule.
    pub integration: Integration,
}

impl Default for WheelOdometryParams {
    fn default() -> Self {
        Self {
            ticks_per_meter: 105_267.836,
            wheel_base_m: 0.51,
            left_sign: 1.0,
            right_sign: 1.0,
            swap_sides: false,
            integration: Integration::Midpoint,
        }
    }
}

impl WheelOdometryParams {
    /// Checks the parameters: ticks per meter and the wheel base finite and positive, each
    /// sign ±1.
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] naming the first parameter that breaks a rule (the value is
    /// reported truncated to an integer; NaN as 0).
    pub fn validate(&self) -> Result<(), HwError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.ticks_per_meter) {
            return Err(HwError::OutOfRange {
                what: "ticks per meter",
                value: self.ticks_per_meter as i64,
            });
        }
        if !pos(self.wheel_base_m) {
            return Err(HwError::OutOfRange {
                what: "wheel base (mm)",
                value: (self.wheel_base_m * 1000.0) as i64,
            });
        }
        if self.left_sign.abs() != 1.0 || self.right_sign.abs() != 1.0 {
            return Err(HwError::OutOfRange {
                what: "encoder sign",
                value: 0,
            });
        }
        Ok(())
    }
}

/// A planar pose in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pose2 {
    /// x, meters.
    pub x_m: f64,
    /// y, meters.
    pub y_m: f64,
    /// Heading, radians (not wrapped: it accumulates turns).
    pub theta_rad: f64,
}

/// Advances `pose` by counter increments (ΔL, ΔR, already signed and assigned).
///
/// # Errors
/// [`HwError::OutOfRange`] when the parameters fail [`WheelOdometryParams::validate`], an
/// increment or the pose is not finite (`"ticks"`, `"pose"`), or the new pose would not be
/// finite (`"pose"`, e.g. x = 1.7e308 moved further).
///
/// # Example
/// ```
/// use beobot_hw::odometry::{integrate, WheelOdometryParams, Pose2};
/// let p = integrate(Pose2::default(), 105_268.0, 105_268.0, &WheelOdometryParams::default())?;
/// assert!((p.x_m - 1.0).abs() < 1e-5 && p.y_m == 0.0 && p.theta_rad == 0.0);
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn integrate(
    pose: Pose2,
    dl_ticks: f64,
    dr_ticks: f64,
    p: &WheelOdometryParams,
) -> Result<Pose2, HwError> {
    p.validate()?;
    if !(dl_ticks.is_finite() && dr_ticks.is_finite()) {
        return Err(HwError::OutOfRange {
            what: "ticks",
            value: if dl_ticks.is_finite() {
                dr_ticks as i64
            } else {
                dl_ticks as i64
            },
        });
    }
    pose.check()?;
    let (dl, dr) = (dl_ticks / p.ticks_per_meter, dr_ticks / p.ticks_per_meter);
    let d = (dl + dr) / 2.0;
    let dth = (dr - dl) / p.wheel_base_m;
    let heading = match p.integration {
        Integration::Midpoint => pose.theta_rad + dth / 2.0,
        Integration::NewHeading => pose.theta_rad + dth,
    };
    let out = Pose2 {
        x_m: pose.x_m + d * heading.cos(),
        y_m: pose.y_m + d * heading.sin(),
        theta_rad: pose.theta_rad + dth,
    };
    out.check()?;
    Ok(out)
}

impl Pose2 {
    /// Every coordinate finite.
    fn check(&self) -> Result<(), HwError> {
        for v in [self.x_m, self.y_m, self.theta_rad] {
            if !v.is_finite() {
                return Err(HwError::OutOfRange {
                    what: "pose",
                    value: v as i64,
                });
            }
        }
        Ok(())
    }
}

/// Result of one [`Odometry::update`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct OdometryStep {
    /// Pose after the update.
    pub pose: Pose2,
    /// Distance travelled by the robot center, meters.
    pub distance_m: f64,
    /// Heading change, radians.
    pub dtheta_rad: f64,
    /// Forward speed d/Δt, m/s (0 on the first sample).
    pub v_mps: f64,
    /// Turn rate dθ/Δt, rad/s (0 on the first sample).
    pub omega_rad_s: f64,
}

/// Odometry state: the last counter readings and the pose.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Odometry {
    /// Parameters.
    pub params: WheelOdometryParams,
    /// Current pose.
    pub pose: Pose2,
    last: Option<(i32, i32)>,
}

impl Odometry {
    /// Starts at `pose`; the first update only records the counters.
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] when the parameters fail [`WheelOdometryParams::validate`] or the
    /// pose is not finite.
    pub fn new(params: WheelOdometryParams, pose: Pose2) -> Result<Self, HwError> {
        params.validate()?;
        pose.check()?;
        Ok(Self {
            params,
            pose,
            last: None,
        })
    }

    /// Feeds the absolute counter readings (as the board reports them) taken `dt_s` seconds
    /// after the previous ones (`dt_s` is ignored on the first sample, which only records the
    /// counters). On an error the state is left as it was.
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] when `dt_s` is not finite and positive (`"dt (µs)"`; a rate
    /// over no time has no value), or from [`integrate`] (parameters changed to invalid
    /// values, pose no longer finite).
    ///
    /// # Example
    /// ```
    /// use beobot_hw::odometry::{Odometry, WheelOdometryParams, Pose2};
    /// let mut o = Odometry::new(WheelOdometryParams::default(), Pose2::default())?;
    /// o.update(i32::MAX - 10, i32::MAX - 10, 0.0)?;
    /// let s = o.update(i32::MIN + 105_257, i32::MIN + 105_257, 0.5)?; // wrapped: +105 268 each
    /// assert!((s.distance_m - 1.0).abs() < 1e-5 && (s.v_mps - 2.0).abs() < 1e-4);
    /// assert!(o.update(0, 0, f64::NAN).is_err());
    /// # Ok::<(), beobot_hw::HwError>(())
    /// ```
    pub fn update(&mut self, left: i32, right: i32, dt_s: f64) -> Result<OdometryStep, HwError> {
        let (l, r) = if self.params.swap_sides {
            (right, left)
        } else {
            (left, right)
        };
        let Some((pl, pr)) = self.last else {
            self.params.validate()?;
            self.pose.check()?;
            self.last = Some((l, r));
            return Ok(OdometryStep {
                pose: self.pose,
                distance_m: 0.0,
                dtheta_rad: 0.0,
                v_mps: 0.0,
                omega_rad_s: 0.0,
            });
        };
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(HwError::OutOfRange {
                what: "dt (µs)",
                value: (dt_s * 1e6) as i64,
            });
        }
        let dl = f64::from(l.wrapping_sub(pl)) * self.params.left_sign;
        let dr = f64::from(r.wrapping_sub(pr)) * self.params.right_sign;
        let before = self.pose;
        let pose = integrate(before, dl, dr, &self.params)?;
        self.pose = pose;
        self.last = Some((l, r));
        let distance_m = (dl + dr) / 2.0 / self.params.ticks_per_meter;
        let dtheta_rad = pose.theta_rad - before.theta_rad;
        Ok(OdometryStep {
            pose,
            distance_m,
            dtheta_rad,
            v_mps: distance_m / dt_s,
            omega_rad_s: dtheta_rad / dt_s,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn doc_vectors() {
        let p = WheelOdometryParams::default();
        let s = integrate(Pose2::default(), 105_268.0, 105_268.0, &p).unwrap();
        assert!((s.x_m - 105_268.0 / 105_267.836).abs() < 1e-12);
        let q = integrate(Pose2::default(), -42_165.35, 42_165.35, &p).unwrap();
        assert!((q.theta_rad - FRAC_PI_2).abs() < 1e-5, "{q:?}");
        assert!(q.x_m.abs() < 1e-12 && q.y_m.abs() < 1e-12);
        // Quarter circle of radius W/2 on the left wheel pivot: midpoint vs new-heading.
        let arc = integrate(Pose2::default(), 0.0, 84_330.7, &p).unwrap();
        let new = integrate(
            Pose2::default(),
            0.0,
            84_330.7,
            &WheelOdometryParams {
                integration: Integration::NewHeading,
                ..p
            },
        )
        .unwrap();
        assert!((arc.theta_rad - new.theta_rad).abs() < 1e-15);
        assert!((arc.x_m - 0.4006 * (FRAC_PI_4).cos()).abs() < 1e-3 && new.x_m.abs() < 1e-4);
        assert!(
            Odometry::new(
                WheelOdometryParams {
                    wheel_base_m: 0.0,
                    ..p
                },
                Pose2::default()
            )
            .is_err()
        );
    }
    use std::f64::consts::FRAC_PI_4;

    proptest! {
        #[test]
        fn straight_and_spin_are_exact(t in -1_000_000i32..1_000_000) {
            let p = WheelOdometryParams::default();
            let s = integrate(Pose2::default(), f64::from(t), f64::from(t), &p).unwrap();
            prop_assert!((s.x_m - f64::from(t) / p.ticks_per_meter).abs() < 1e-9);
            prop_assert_eq!(s.theta_rad, 0.0);
            let r = integrate(Pose2::default(), f64::from(-t), f64::from(t), &p).unwrap();
            prop_assert!(r.x_m.abs() < 1e-12 && r.y_m.abs() < 1e-12);
        }

        #[test]
        fn wrapping_is_harmless(start_l in any::<i32>(), start_r in any::<i32>(), dl in -50_000i32..50_000, dr in -50_000i32..50_000) {
            let mut a = Odometry::new(WheelOdometryParams::default(), Pose2::default()).unwrap();
            a.update(start_l, start_r, 0.1).unwrap();
            let s = a.update(start_l.wrapping_add(dl), start_r.wrapping_add(dr), 0.1).unwrap();
            let e = integrate(Pose2::default(), f64::from(dl), f64::from(dr), &WheelOdometryParams::default()).unwrap();
            prop_assert!((s.pose.x_m - e.x_m).abs() < 1e-12 && (s.pose.theta_rad - e.theta_rad).abs() < 1e-12);
        }
    }
}
