//! Beobot 2.0's body and motor model, written once for this crate: the wheel separation, the
//! footprint, the motor-power-to-speed model the dynamic window uses, and the conversion of a
//! velocity `(v, w)` into the two BeoPilot motor commands with the low-speed rotation
//! compensation of dissertation 5.2.2.3 (and back, for simulators and tests).
//!
//! The BeoPilot takes a translational and a rotational motor command, each in `[-1, 1]`
//! (sent as −100..=100); a negative rotation turns counter-clockwise (dissertation Fig. 2.5).
//! Velocities in this crate are counter-clockwise positive, so the rotation command has the
//! opposite sign of `w`.

use crate::NavError;
use crate::dwa::{MAX_SPEED_MPS, MAX_YAW_RATE_RADPS, Velocity};
use crate::error::check_range;

/// Distance between the two drive wheels, meters (Beobot 2.0 code).
pub const WHEEL_SEPARATION_M: f32 = 0.51;
/// Robot length along its heading, meters (Table 3.1: 57 cm x 60 cm; the planners use the
/// larger side, see [`crate::footprint::Footprint::default`]).
pub const ROBOT_LENGTH_M: f32 = 0.60;
/// Robot width, meters.
pub const ROBOT_WIDTH_M: f32 = 0.60;
/// Slope of the motor model `v = 2.8 p - 0.02964` (m/s per unit power, Beobot 2.0 code).
pub const MOTOR_SPEED_SLOPE: f32 = 2.8;
/// Offset of the motor model, m/s: the speed lost to friction at any power.
pub const MOTOR_SPEED_OFFSET: f32 = 0.029_64;
/// The remote control's default translation cap (top speed 0.894 m/s, dissertation 5.3).
pub const DEFAULT_TRANS_CAP: f32 = 0.33;
/// The remote control's default rotation cap (1.96 rad/s, turns in under 2 s, 5.2.2.3).
pub const DEFAULT_ROT_CAP: f32 = 0.1;

/// Forward speed at a motor power in `0..=1`, m/s (Beobot 2.0 motor model).
#[must_use]
pub fn motor_speed(power: f32) -> f32 {
    MOTOR_SPEED_SLOPE * power - MOTOR_SPEED_OFFSET
}

/// Acceleration at a motor power, m/s² (Beobot 2.0 motor model: `8.9197 p + 2.375`).
#[must_use]
pub fn motor_accel(power: f32) -> f32 {
    8.9197 * power + 2.375
}

/// The remote control's caps, each in `(0, 1]`: full command = this fraction of full power.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct MotorCaps {
    /// Translation cap (default 0.33).
    pub trans_cap: f32,
    /// Rotation cap (default 0.1).
    pub rot_cap: f32,
}

impl Default for MotorCaps {
    fn default() -> Self {
        Self {
            trans_cap: DEFAULT_TRANS_CAP,
            rot_cap: DEFAULT_ROT_CAP,
        }
    }
}

impl MotorCaps {
    /// Checks both caps lie in `(0, 1]`.
    ///
    /// # Errors
    /// [`NavError::InvalidParameter`] naming the bad cap (NaN fails).
    pub fn validate(&self) -> Result<(), NavError> {
        check_range(
            "trans_cap",
            self.trans_cap,
            f32::MIN_POSITIVE,
            1.0,
            "must lie in (0, 1]",
        )?;
        check_range(
            "rot_cap",
            self.rot_cap,
            f32::MIN_POSITIVE,
            1.0,
            "must lie in (0, 1]",
        )
    }
}

/// The two BeoPilot motor commands, each in `[-1, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MotorCommand {
    /// Translational command (BeoPilot motor 2), positive forward.
    pub translation: f32,
    /// Rotational command (BeoPilot motor 1), negative counter-clockwise.
    pub rotation: f32,
}

impl MotorCommand {
    /// The BeoPilot's −100..=100 values `(motor 1 = rotation, motor 2 = translation)`, as
    /// `beobot_hw::beopilot::BoardCommand::SetMotor1/SetMotor2` send them.
    #[must_use]
    pub fn board_values(&self) -> (i8, i8) {
        let q = |c: f32| (c.clamp(-1.0, 1.0) * 100.0).round() as i8;
        (q(self.rotation), q(self.translation))
    }
}

/// Knots of the low-speed rotation compensation, `(|command| before, after)`: the wheelchair
/// motors barely turn the robot at small powers, so small rotation commands are raised
/// piecewise linearly (5.2.2.3; the knots are the Beobot 2.0 code's).
const COMPENSATION: [(f32, f32); 5] = [
    (0.0, 0.0),
    (0.05, 0.15),
    (0.1, 0.25),
    (0.2, 0.4),
    (1.0, 1.0),
];

/// The low-speed rotation compensation: `|r|` in 0–0.05 maps to 0–0.15, 0.05–0.1 to
/// 0.15–0.25, 0.1–0.2 to 0.25–0.4 and 0.2–1 to 0.4–1, odd-symmetric; beyond ±1 it clamps.
/// A NaN stays NaN.
///
/// ```
/// use beobot_nav::robot::compensate_rotation;
/// assert!((compensate_rotation(0.075) - 0.2).abs() < 1e-6);
/// assert!((compensate_rotation(-0.6) + 0.7).abs() < 1e-6);
/// ```
#[must_use]
pub fn compensate_rotation(r: f32) -> f32 {
    piecewise(r, |(a, b)| (a, b))
}

/// The inverse of [`compensate_rotation`] on `[-1, 1]`: what rotation a compensated
/// command stood for (a simulator's motor model).
#[must_use]
pub fn uncompensate_rotation(r: f32) -> f32 {
    piecewise(r, |(a, b)| (b, a))
}

fn piecewise(r: f32, knot: impl Fn((f32, f32)) -> (f32, f32)) -> f32 {
    if r.is_nan() {
        return r;
    }
    let x = r.abs().min(1.0);
    let mut out = 1.0;
    for w in COMPENSATION.windows(2) {
        let (x0, y0) = knot(w[0]);
        let (x1, y1) = knot(w[1]);
        if x <= x1 {
            out = y0 + (x - x0) / (x1 - x0) * (y1 - y0);
            break;
        }
    }
    out.copysign(r)
}

/// Converts a velocity into the two motor commands (5.2.2.3, Beobot 2.0 code):
/// `translation = (v + 0.02964) / 2.8 / trans_cap`, `rotation = -(|w| 0.51/2 + 0.02964) /
/// 2.8 / rot_cap` signed as `w` turns (negative counter-clockwise), then the low-speed
/// rotation compensation; a zero speed gives a zero command, and both are clamped to
/// `[-1, 1]`.
///
/// # Errors
/// [`NavError::NonFinite`] for a non-finite velocity, [`NavError::InvalidParameter`] for a
/// velocity beyond [`MAX_SPEED_MPS`]/[`MAX_YAW_RATE_RADPS`] or caps out of `(0, 1]`.
///
/// ```
/// use beobot_nav::dwa::Velocity;
/// use beobot_nav::robot::{velocity_to_motor, MotorCaps};
/// let m = velocity_to_motor(Velocity::new(0.894, 0.0), &MotorCaps::default()).unwrap();
/// assert!((m.translation - 1.0).abs() < 1e-3 && m.rotation == 0.0);
/// ```
pub fn velocity_to_motor(velocity: Velocity, caps: &MotorCaps) -> Result<MotorCommand, NavError> {
    crate::dwa::check_velocity("velocity", velocity)?;
    caps.validate()?;
    let power = |speed: f32, cap: f32| {
        if speed == 0.0 {
            0.0
        } else {
            ((speed.abs() + MOTOR_SPEED_OFFSET) / MOTOR_SPEED_SLOPE / cap).copysign(speed)
        }
    };
    let translation = power(velocity.v_mps, caps.trans_cap).clamp(-1.0, 1.0);
    let wheel = velocity.w_radps * WHEEL_SEPARATION_M / 2.0;
    let rotation = compensate_rotation(-power(wheel, caps.rot_cap).clamp(-1.0, 1.0));
    Ok(MotorCommand {
        translation,
        rotation,
    })
}

/// The velocity a motor command drives at steady state: the inverse of
/// [`velocity_to_motor`] (compensation undone, then the motor model), for simulators.
/// Non-finite commands give a zero velocity.
#[must_use]
pub fn motor_to_velocity(cmd: MotorCommand, caps: &MotorCaps) -> Velocity {
    let speed = |c: f32, cap: f32| {
        if !c.is_finite() || c == 0.0 {
            0.0
        } else {
            (MOTOR_SPEED_SLOPE * c.abs().min(1.0) * cap - MOTOR_SPEED_OFFSET)
                .max(0.0)
                .copysign(c)
        }
    };
    let v = speed(cmd.translation, caps.trans_cap);
    let wheel = speed(-uncompensate_rotation(cmd.rotation), caps.rot_cap);
    let w = wheel * 2.0 / WHEEL_SEPARATION_M;
    Velocity::new(
        v.clamp(-MAX_SPEED_MPS, MAX_SPEED_MPS),
        w.clamp(-MAX_YAW_RATE_RADPS, MAX_YAW_RATE_RADPS),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A partial navigator file sets only what it names, down to the motor caps and the
    /// footprint; a misspelt field there is an error naming it.
    #[cfg(feature = "serde")]
    #[test]
    fn partial_caps_and_footprint_files_are_read() {
        use crate::navigator::NavigatorParams;
        let p: NavigatorParams = serde_json::from_str(
            r#"{"caps": {"rot_cap": 0.2}, "plan": {"footprint": {"half_width_m": 0.4}}}"#,
        )
        .unwrap();
        assert_eq!(p.caps.rot_cap, 0.2);
        assert_eq!(p.caps.trans_cap, MotorCaps::default().trans_cap);
        assert_eq!(p.plan.footprint.half_width_m, 0.4);
        let e = serde_json::from_str::<MotorCaps>(r#"{"rot": 0.2}"#).unwrap_err();
        assert!(e.to_string().contains("rot"), "{e}");
    }

    #[test]
    fn compensation_knots() {
        for (a, b) in COMPENSATION {
            assert!((compensate_rotation(a) - b).abs() < 1e-6);
            assert!((compensate_rotation(-a) + b).abs() < 1e-6);
            assert!((uncompensate_rotation(b) - a).abs() < 1e-6);
        }
        assert_eq!(compensate_rotation(3.0), 1.0);
        assert!(compensate_rotation(f32::NAN).is_nan());
    }

    #[test]
    fn hand_worked_commands() {
        let caps = MotorCaps::default();
        // w = 1 rad/s: wheel speed 0.255 m/s; (0.255 + 0.02964) / 2.8 / 0.1 = 1.01657 -> 1,
        // counter-clockwise so negative.
        let m = velocity_to_motor(Velocity::new(0.0, 1.0), &caps).unwrap();
        assert_eq!(
            m,
            MotorCommand {
                translation: 0.0,
                rotation: -1.0
            }
        );
        // w = -0.1 rad/s: (0.0255 + 0.02964) / 0.28 = 0.19693 -> 0.25 + 0.9693 * 0.15.
        let m = velocity_to_motor(Velocity::new(0.5, -0.1), &caps).unwrap();
        assert!((m.rotation - (0.25 + 0.96929 * 0.15)).abs() < 1e-4, "{m:?}");
        assert!((m.translation - (0.52964 / 2.8 / 0.33)).abs() < 1e-6);
        assert_eq!(m.board_values(), (40, 57));
        assert!(velocity_to_motor(Velocity::new(f32::NAN, 0.0), &caps).is_err());
        let bad = MotorCaps {
            trans_cap: 0.0,
            rot_cap: 0.1,
        };
        assert!(velocity_to_motor(Velocity::new(0.1, 0.0), &bad).is_err());
    }

    #[test]
    fn dwa_default_limits_are_the_motor_model() {
        let d = crate::dwa::DwaParams::default();
        assert!((d.max_speed_mps - motor_speed(DEFAULT_TRANS_CAP)).abs() < 1e-6);
        let w = motor_speed(DEFAULT_ROT_CAP) * 4.0 / WHEEL_SEPARATION_M;
        assert!((d.max_yaw_rate_radps - w).abs() < 1e-6);
    }

    proptest! {
        #[test]
        fn motor_round_trip(v in 0.0f32..0.85, w in -1.9f32..1.9) {
            let caps = MotorCaps::default();
            let m = velocity_to_motor(Velocity::new(v, w), &caps).unwrap();
            prop_assert!(m.translation.abs() <= 1.0 && m.rotation.abs() <= 1.0);
            // Counter-clockwise is a negative rotation command.
            prop_assert!(w == 0.0 || m.rotation.signum() == -w.signum());
            let back = motor_to_velocity(m, &caps);
            prop_assert!((back.v_mps - v).abs() < 1e-4);
            // Within the caps the round trip is exact up to rounding.
            if (w.abs() * WHEEL_SEPARATION_M / 2.0 + MOTOR_SPEED_OFFSET) / 0.28 < 1.0 {
                prop_assert!((back.w_radps - w).abs() < 1e-3, "{w} -> {back:?}");
            }
        }
    }
}
