//! Heading control: the PID of dissertation 4.2.3 and the lateral-deviation correction of
//! eq. 5.7 (as in the Beobot 2.0 code). The road-heading histogram filter of 5.2.2.1 that produces
//! `theta_psi` lives with the vanishing-point code in `beobot_vision::road::heading`.
//!
//! Angles are radians, counter-clockwise positive, distances meters.

use crate::NavError;
use crate::error::{check_finite, check_non_negative, check_positive};

/// Gains and limits of a [`Pid`] controller. The dissertation (4.2.3) feeds the road-center
/// offset to "a PID robot heading control" but gives no gains, so there is no `Default`;
/// [`PidParams::new`] leaves the limits open.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PidParams {
    /// Proportional gain (output units per error unit).
    pub kp: f32,
    /// Integral gain (output units per error unit-second).
    pub ki: f32,
    /// Derivative gain (output units per error unit per second).
    pub kd: f32,
    /// Bound on the integral term's accumulated error, error unit-seconds (anti-windup);
    /// >= 0, and `+inf` acts as `f32::MAX` (the integral stays finite).
    pub integral_limit: f32,
    /// Bound on the output magnitude (e.g. 1 for a normalized rotation command); >= 0, and
    /// `+inf` acts as `f32::MAX` (the output is always finite).
    pub output_limit: f32,
}

impl PidParams {
    /// The gains with unbounded integral and output.
    #[must_use]
    pub fn new(kp: f32, ki: f32, kd: f32) -> Self {
        Self {
            kp,
            ki,
            kd,
            integral_limit: f32::MAX,
            output_limit: f32::MAX,
        }
    }

    /// The same gains with the output clamped to `[-limit, limit]`.
    #[must_use]
    pub fn with_output_limit(mut self, limit: f32) -> Self {
        self.output_limit = limit;
        self
    }

    /// The same gains with the accumulated error clamped to `[-limit, limit]`.
    #[must_use]
    pub fn with_integral_limit(mut self, limit: f32) -> Self {
        self.integral_limit = limit;
        self
    }
}

/// A PID controller: `u = kp e + ki sum(e dt) + kd de/dt`, the derivative taken between
/// successive calls (zero on the first).
///
/// # Example
/// ```
/// use beobot_nav::heading::{Pid, PidParams};
/// let mut pid = Pid::new(PidParams::new(2.0, 0.5, 0.1)).unwrap();
/// // 2 * 1 + 0.5 * (1 * 0.1) = 2.05, no derivative on the first call.
/// assert!((pid.update(1.0, 0.1).unwrap() - 2.05).abs() < 1e-6);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    params: PidParams,
    integral: f32,
    previous: Option<f32>,
}

impl Pid {
    /// A controller at rest.
    ///
    /// # Errors
    /// [`NavError::NonFinite`] for a non-finite gain, [`NavError::InvalidParameter`] for a
    /// negative limit.
    pub fn new(params: PidParams) -> Result<Self, NavError> {
        check_finite("kp", params.kp)?;
        check_finite("ki", params.ki)?;
        check_finite("kd", params.kd)?;
        if params.integral_limit.is_nan() || params.integral_limit < 0.0 {
            return Err(NavError::InvalidParameter {
                name: "integral_limit",
                reason: "must be >= 0",
            });
        }
        if params.output_limit.is_nan() || params.output_limit < 0.0 {
            return Err(NavError::InvalidParameter {
                name: "output_limit",
                reason: "must be >= 0",
            });
        }
        Ok(Self {
            params,
            integral: 0.0,
            previous: None,
        })
    }

    /// Feeds the error `error` measured `dt_s` seconds after the previous one and returns the
    /// control output, always finite: terms that overflow `f32` (huge gains, errors or a tiny
    /// `dt_s`) saturate at the output limit instead of giving infinity or NaN.
    ///
    /// # Errors
    /// [`NavError::NonFinite`] for a non-finite error, [`NavError::InvalidParameter`] for
    /// `dt_s <= 0` or non-finite; the state is left unchanged.
    pub fn update(&mut self, error: f32, dt_s: f32) -> Result<f32, NavError> {
        check_finite("error", error)?;
        check_positive("dt_s", dt_s)?;
        let p = &self.params;
        // Finite limits keep the integral finite, so `ki * integral` is never `0 * inf`.
        let lim = p.integral_limit.min(f32::MAX);
        let out_lim = p.output_limit.min(f32::MAX);
        self.integral = (self.integral + error * dt_s).clamp(-lim, lim);
        let previous = self.previous.replace(error);
        let derivative = previous.map_or(0.0, |e| (error - e) / dt_s);
        let u = p.kp * error + p.ki * self.integral + p.kd * derivative;
        if u.is_finite() {
            return Ok(u.clamp(-out_lim, out_lim));
        }
        // An f32 overflow (inf, or NaN from inf - inf): f64 holds every product of f32
        // values and the difference quotient, so the sum is finite there.
        let e = f64::from(error);
        let d = previous.map_or(0.0, |prev| (e - f64::from(prev)) / f64::from(dt_s));
        let u =
            f64::from(p.kp) * e + f64::from(p.ki) * f64::from(self.integral) + f64::from(p.kd) * d;
        Ok(u.clamp(-f64::from(out_lim), f64::from(out_lim)) as f32)
    }

    /// Clears the integral and the derivative memory.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.previous = None;
    }

    /// The accumulated error, error unit-seconds.
    #[must_use]
    pub fn integral(&self) -> f32 {
        self.integral
    }
}

/// Constants of the lateral-deviation correction (eq. 5.7 of the dissertation, 4.2.3).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct LateralParams {
    /// Lateral meters per pixel of road-line shift at the image bottom (5.2.2.1: 9.525 mm).
    pub meters_per_pixel: f32,
    /// `long(g)`, the longitudinal distance to the goal, meters (5.2.2.1: 7.2 m, the top of
    /// the local map).
    pub goal_longitudinal_m: f32,
    /// Largest change of the filtered deviation per update, meters (Beobot code: 5 mm).
    pub max_step_m: f32,
    /// Largest deviation magnitude, meters (Beobot code: the local map's half-width, 4.8 m).
    pub max_deviation_m: f32,
}

impl Default for LateralParams {
    fn default() -> Self {
        Self {
            meters_per_pixel: 0.009_525,
            goal_longitudinal_m: 7.2,
            max_step_m: 0.005,
            max_deviation_m: 4.8,
        }
    }
}

/// Eq. 5.7: the road heading sent to the navigation, `theta_road = theta_psi +
/// atan(delta / long(g))`.
///
/// * `theta_psi_rad`: the filtered absolute road heading.
/// * `deviation_m`: `delta`, where the locked lateral position lies relative to the robot,
///   meters, positive to the robot's left (so a positive correction turns back towards it).
/// * `goal_longitudinal_m`: `long(g)`, > 0.
///
/// # Errors
/// [`NavError::NonFinite`] for a non-finite input, [`NavError::InvalidParameter`] for
/// `goal_longitudinal_m <= 0`.
///
/// # Example
/// ```
/// use beobot_nav::heading::road_heading;
/// // Fig. 5.8: 22.8 px x 9.525 mm over 7.2 m adds 1.73 deg.
/// let h = road_heading(0.0, 22.8 * 0.009525, 7.2).unwrap();
/// assert!((h.to_degrees() - 1.73).abs() < 0.005);
/// ```
pub fn road_heading(
    theta_psi_rad: f32,
    deviation_m: f32,
    goal_longitudinal_m: f32,
) -> Result<f32, NavError> {
    check_finite("theta_psi_rad", theta_psi_rad)?;
    check_finite("deviation_m", deviation_m)?;
    check_positive("goal_longitudinal_m", goal_longitudinal_m)?;
    Ok(theta_psi_rad + (deviation_m / goal_longitudinal_m).atan())
}

/// The lateral deviation as the Beobot code feeds it to eq. 5.7: pixel shifts converted to
/// meters, the change per update limited to `max_step_m`, the value clamped to
/// `max_deviation_m`.
///
/// # Example
/// ```
/// use beobot_nav::heading::{LateralFilter, LateralParams};
/// let mut f = LateralFilter::new(LateralParams::default()).unwrap();
/// // 22.8 px = 0.217 m, but one update moves the estimate by at most 5 mm.
/// assert!((f.update_pixels(22.8).unwrap() - 0.005).abs() < 1e-7);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LateralFilter {
    params: LateralParams,
    deviation_m: f32,
}

impl LateralFilter {
    /// A filter at zero deviation (the robot on its locked lateral position).
    ///
    /// # Errors
    /// [`NavError::InvalidParameter`] for a non-positive scale, distance or step, or a
    /// negative bound.
    pub fn new(params: LateralParams) -> Result<Self, NavError> {
        check_positive("meters_per_pixel", params.meters_per_pixel)?;
        check_positive("goal_longitudinal_m", params.goal_longitudinal_m)?;
        check_positive("max_step_m", params.max_step_m)?;
        check_non_negative("max_deviation_m", params.max_deviation_m)?;
        Ok(Self {
            params,
            deviation_m: 0.0,
        })
    }

    /// Feeds a measured deviation in meters and returns the filtered one.
    ///
    /// # Errors
    /// [`NavError::NonFinite`] for a non-finite measurement (the state is kept).
    pub fn update(&mut self, measured_m: f32) -> Result<f32, NavError> {
        check_finite("measured_m", measured_m)?;
        let step =
            (measured_m - self.deviation_m).clamp(-self.params.max_step_m, self.params.max_step_m);
        let m = self.params.max_deviation_m;
        self.deviation_m = (self.deviation_m + step).clamp(-m, m);
        Ok(self.deviation_m)
    }

    /// Feeds a deviation in image pixels (converted with `meters_per_pixel`).
    ///
    /// # Errors
    /// As [`LateralFilter::update`].
    pub fn update_pixels(&mut self, measured_px: f32) -> Result<f32, NavError> {
        self.update(measured_px * self.params.meters_per_pixel)
    }

    /// The current filtered deviation, meters.
    #[must_use]
    pub fn deviation_m(&self) -> f32 {
        self.deviation_m
    }

    /// Eq. 5.7 for the current deviation and `long(g)` from the parameters.
    #[must_use]
    pub fn road_heading(&self, theta_psi_rad: f32) -> f32 {
        theta_psi_rad + (self.deviation_m / self.params.goal_longitudinal_m).atan()
    }

    /// Re-locks onto the current lateral position (e.g. after a long avoidance manoeuvre).
    pub fn reset(&mut self) {
        self.deviation_m = 0.0;
    }
}

#[cfg(test)]
mod tests;
