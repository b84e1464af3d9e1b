//! The `--params FILE.json` of the node roles that run an algorithm, and what
//! `beobot params node --role ROLE` prints. As for the subcommands, a file may be partial and
//! an unknown field is refused with its dotted path.

use beobot_loc::landmark_search::SearchParams;
use beobot_loc::mcl::MclParams;
use beobot_loc::odometry::OdometryParams;
use serde::{Deserialize, Serialize};

use crate::cmd::road::Method;
use crate::common::CliError;
use crate::params::to_pretty;

/// The roles with parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum ParamsRole {
    /// `PipelineParams`: the front end's work size and its saliency and attention
    /// parameters (the same file as `beobot params pipeline`).
    Frontend,
    /// The camera and the Hough recognizer's `RoadParams` (the same file as
    /// `beobot params road`).
    Road,
    /// Monte-Carlo localization and the odometry Kalman filter.
    Localizer,
    /// The chapter-5 navigator (local grid, planner, lateral lock, behaviors).
    Navigator,
    /// `SearchParams`: the early-exit rules of the landmark search (dissertation 2.5.2.3),
    /// the same file for the `search` node and its `landmarks` workers.
    Search,
    /// The same file as `search` (a launch file names one file for the whole search).
    Landmarks,
    /// The motor node's conversion from velocity to the two Sabertooth motor commands.
    Motor,
    /// `SaliencyParams` of the distributed saliency (the same file for the master and its
    /// workers).
    Saliency,
    /// The same file as `saliency`.
    SaliencyWorker,
}

/// `beobot node localizer --params`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct LocalizerParams {
    /// Monte-Carlo localization (dissertation 3.2.3, 5.2.1).
    pub(crate) mcl: MclParams,
    /// The fusion of wheel odometry and IMU yaw.
    pub(crate) odometry: OdometryParams,
    /// The early-exit rules of the landmark search over the workers (`--landmark-shards`).
    pub(crate) search: SearchParams,
}

/// `beobot node navigator --params`: the chapter-5 navigator's parameters (its local grid,
/// planner, lateral lock, heading PID, motor caps and behaviors).
pub(crate) type NavigatorParams = beobot_nav::navigator::NavigatorParams;

/// `beobot node motor --params`: how a velocity command becomes the Sabertooth 2x25's two
/// motor speeds (differential drive, each wheel's speed as a fraction of the top speed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct MotorParams {
    /// What the node writes: `beopilot` (the motor board's motor 2 = translation and motor 1
    /// = rotation commands, which it passes to the Sabertooth) or `sabertooth` (packet-serial
    /// packets for the two wheels, to a Sabertooth driven directly).
    pub(crate) protocol: MotorProtocol,
    /// The BeoPilot conversion's caps (dissertation 5.2.2.3, the navigator's own).
    pub(crate) caps: beobot_nav::robot::MotorCaps,
    /// Sabertooth: wheel speed at full command, m/s (the DWA's top speed, 5.2.2.3).
    pub(crate) max_speed_mps: f64,
    /// Sabertooth: distance between the wheels, meters (Beobot 2.0's, Table 3.1).
    pub(crate) wheel_base_m: f64,
    /// The Sabertooth's packet-serial address, 128..=135 (its DIP switches; 128 on the
    /// BeoPilot).
    pub(crate) address: u8,
}

/// The motor node's output protocol.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum MotorProtocol {
    /// The BeoPilot motor board's commands 101 (translation) and 100 (rotation).
    #[default]
    Beopilot,
    /// Sabertooth 2x25 packet serial, one packet per wheel.
    Sabertooth,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            protocol: MotorProtocol::default(),
            caps: beobot_nav::robot::MotorCaps::default(),
            max_speed_mps: f64::from(beobot_nav::dwa::DwaParams::default().max_speed_mps),
            wheel_base_m: beobot_hw::odometry::WheelOdometryParams::default().wheel_base_m,
            address: 128,
        }
    }
}

impl MotorParams {
    /// Checks the speed and wheel base are positive and finite and the address is a
    /// Sabertooth's.
    pub(crate) fn validate(&self) -> Result<(), CliError> {
        for (name, v) in [
            ("max_speed_mps", self.max_speed_mps),
            ("wheel_base_m", self.wheel_base_m),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 100.0) {
                return Err(CliError::plain(format!(
                    "motor params: {name} = {v}: must lie in (0, 100]"
                )));
            }
        }
        self.caps
            .validate()
            .map_err(|e| CliError::plain(format!("motor params: caps: {e}")))?;
        if !(128..=135).contains(&self.address) {
            return Err(CliError::plain(format!(
                "motor params: address = {}: a Sabertooth address is 128..=135",
                self.address
            )));
        }
        Ok(())
    }

    /// The bytes of one velocity command (`v` forward m/s, `w` counter-clockwise rad/s) and
    /// the two motor commands in `[-1, 1]` they carry: for the BeoPilot `[translation,
    /// rotation]` from the navigator's conversion (`velocity_to_motor`, 5.2.2.3: the board
    /// takes the rotation negative counter-clockwise), sent as command 101 then 100; for the
    /// Sabertooth `[left, right]` wheel speeds, one packet each. A non-finite command stops
    /// the motors.
    pub(crate) fn frames(&self, v: f64, w: f64) -> Result<(Vec<u8>, [f64; 2]), CliError> {
        use beobot_hw::beopilot::BoardCommand;
        use beobot_hw::sabertooth::{SabertoothCommand, encode_packet};
        use beobot_nav::dwa::{MAX_SPEED_MPS, MAX_YAW_RATE_RADPS, Velocity};
        let hw = |e: beobot_hw::HwError| CliError::plain(format!("motor: {e}"));
        match self.protocol {
            MotorProtocol::Beopilot => {
                let vel = if v.is_finite() && w.is_finite() {
                    Velocity::new(
                        (v as f32).clamp(-MAX_SPEED_MPS, MAX_SPEED_MPS),
                        (w as f32).clamp(-MAX_YAW_RATE_RADPS, MAX_YAW_RATE_RADPS),
                    )
                } else {
                    Velocity::default()
                };
                let m = beobot_nav::robot::velocity_to_motor(vel, &self.caps)
                    .map_err(|e| CliError::plain(format!("motor: {e}")))?;
                let t = BoardCommand::motor_value(m.translation).map_err(hw)?;
                let r = BoardCommand::motor_value(m.rotation).map_err(hw)?;
                let mut bytes = BoardCommand::SetMotor2(t).encode().map_err(hw)?;
                bytes.extend(BoardCommand::SetMotor1(r).encode().map_err(hw)?);
                Ok((bytes, [f64::from(m.translation), f64::from(m.rotation)]))
            }
            MotorProtocol::Sabertooth => {
                let (left, right) = self.wheel_commands(v, w);
                let mut bytes = Vec::with_capacity(8);
                for c in [
                    SabertoothCommand::motor1_speed(left as f32),
                    SabertoothCommand::motor2_speed(right as f32),
                ] {
                    bytes.extend(
                        encode_packet(self.address, c.map_err(CliError::plain)?)
                            .map_err(CliError::plain)?,
                    );
                }
                Ok((bytes, [left, right]))
            }
        }
    }

    /// The `(left, right)` wheel commands in `[-1, 1]` for a forward speed `v` (m/s) and a
    /// yaw rate `w` (rad/s, counter-clockwise positive).
    pub(crate) fn wheel_commands(&self, v: f64, w: f64) -> (f64, f64) {
        let half = 0.5 * self.wheel_base_m;
        let fraction = |s: f64| {
            if s.is_finite() {
                (s / self.max_speed_mps).clamp(-1.0, 1.0)
            } else {
                0.0
            }
        };
        (fraction(v - w * half), fraction(v + w * half))
    }
}

/// `SearchParams` from a `--params` file (or the defaults), checked.
pub(crate) fn search_params(arg: &crate::params::ParamsArg) -> Result<SearchParams, CliError> {
    let p = arg.load(SearchParams::default())?;
    p.validate()
        .map_err(|e| CliError::plain(format!("search params: {e}")))?;
    Ok(p)
}

/// `SaliencyParams` from a `--params` file (or the defaults).
pub(crate) fn saliency_params(
    arg: &crate::params::ParamsArg,
) -> Result<beobot_vision::saliency::SaliencyParams, CliError> {
    arg.load(beobot_vision::saliency::SaliencyParams::default())
}

/// The defaults of `role` as pretty JSON.
pub(crate) fn defaults_json(role: ParamsRole) -> Result<String, CliError> {
    match role {
        ParamsRole::Frontend => to_pretty(&beobot_vision::pipeline::PipelineParams::default()),
        ParamsRole::Road => {
            to_pretty(&crate::cmd::road::params_dump(Method::Hough, None).map_err(CliError::plain)?)
        }
        ParamsRole::Localizer => to_pretty(&LocalizerParams::default()),
        ParamsRole::Navigator => to_pretty(&NavigatorParams::default()),
        ParamsRole::Search | ParamsRole::Landmarks => to_pretty(&SearchParams::default()),
        ParamsRole::Motor => to_pretty(&MotorParams::default()),
        ParamsRole::Saliency | ParamsRole::SaliencyWorker => {
            to_pretty(&beobot_vision::saliency::SaliencyParams::default())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motor_wheel_commands_are_the_differential_drive_fractions() {
        let p = MotorParams {
            max_speed_mps: 1.0,
            wheel_base_m: 0.5,
            address: 128,
            ..MotorParams::default()
        };
        assert_eq!(p.wheel_commands(0.5, 0.0), (0.5, 0.5));
        // Turning left (counter-clockwise): the right wheel runs faster.
        assert_eq!(p.wheel_commands(0.0, 1.0), (-0.25, 0.25));
        assert_eq!(p.wheel_commands(3.0, 0.0), (1.0, 1.0));
        assert_eq!(p.wheel_commands(f64::NAN, 0.0), (0.0, 0.0));
        assert!(p.validate().is_ok());
        assert!(MotorParams::default().validate().is_ok());
        for bad in [
            MotorParams { address: 127, ..p },
            MotorParams {
                wheel_base_m: 0.0,
                ..p
            },
            MotorParams {
                max_speed_mps: f64::NAN,
                ..p
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }

    /// The BeoPilot frames: full forward at the translation cap is command 101 with 100
    /// ((0.894 + 0.02964) / 2.8 / 0.33 = 0.9996), no rotation is 100 with 0; a left turn is
    /// a negative rotation; a NaN command stops both motors.
    #[test]
    fn motor_beopilot_frames_are_the_navigators_conversion() {
        let p = MotorParams::default();
        assert_eq!(p.protocol, MotorProtocol::Beopilot);
        let (bytes, m) = p.frames(0.894, 0.0).unwrap();
        assert_eq!(bytes, [101, 100, 100, 0]);
        assert!((m[0] - 1.0).abs() < 1e-3 && m[1] == 0.0, "{m:?}");
        let (bytes, m) = p.frames(0.0, 0.5).unwrap();
        assert!(m[1] < 0.0 && (bytes[3] as i8) < 0, "{m:?} {bytes:?}");
        assert_eq!(p.frames(f64::NAN, 1.0).unwrap().0, [101, 0, 100, 0]);
        let s = MotorParams {
            protocol: MotorProtocol::Sabertooth,
            ..p
        };
        assert_eq!(s.frames(0.5, 0.0).unwrap().0.len(), 8);
        assert!(
            MotorParams {
                caps: beobot_nav::robot::MotorCaps {
                    rot_cap: 0.0,
                    ..p.caps
                },
                ..p
            }
            .validate()
            .is_err()
        );
    }
}
