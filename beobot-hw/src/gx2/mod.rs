//! MicroStrain 3DM-GX2 (and Inertia-Link) IMU protocol, the IMU of Beobot 2.0 (dissertation
//! Table 2.1; DCP manual v1.19).
//!
//! Commands are one byte, some followed by fixed data bytes. Every reply has a fixed length per
//! command, starts with the command byte and ends with a 16-bit big-endian sum of all
//! preceding bytes. Values are big-endian IEEE-754 `f32`; the timer counts 19 660 800 ticks
//! per second. There is no sync byte: [`Gx2Framer`] takes a known header byte, its fixed
//! length and accepts only a matching checksum, else advances one byte. The wireless units
//! wrap replies in ASPP packets ([`AsppFramer`], see "Wireless" below).
//!
//! # Wireless (ASPP)
//! Reply packet: `AA 07 00 node(2) len 00 <reply without its checksum> LQI RSSI sum(2)` with
//! `len` = wired reply length − 1 and `sum` the 16-bit sum from the `07` through the last reply
//! byte. Commands: `AA 0B 00 node(2) len 00 <command bytes> sum(2)`, len = command length + 1.
//!
//! Units: accelerations in g (1 g = [`STANDARD_GRAVITY`] m/s²), angular rates in rad/s,
//! angles in rad, magnetic field in gauss (NaN from units without a magnetometer is a value,
//! not an error), delta velocity in g·s; [`Gx2Reply::timer_s`] converts the timer.

mod encode;
mod frame;

pub use encode::{encode_reply, encode_reply_body};

pub use frame::{
    AsppFramer, AsppReply, Gx2Framer, encode_aspp_command, encode_aspp_reply, parse_aspp_reply,
};

use crate::error::{HwError, malformed};

/// Timer ticks per second on the 3DM-GX2 (manual; the GX3's 62 500 is a different device).
pub const TICKS_PER_SECOND: f64 = 19_660_800.0;
/// Standard gravity, m/s² per g.
pub const STANDARD_GRAVITY: f64 = 9.806_65;

/// A host → IMU command.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Gx2Command {
    /// `0xC1` raw accelerometer and angular-rate A/D values.
    RawAccelAngRate,
    /// `0xC2` acceleration and angular rate.
    AccelAngRate,
    /// `0xC3` delta angle and delta velocity.
    DeltaAngleVelocity,
    /// `0xC4 C1 29 cmd`: continuous mode for `cmd` (0 stops).
    SetContinuous(u8),
    /// `0xC5` orientation matrix.
    Orientation,
    /// `0xC6` orientation update matrix.
    OrientationUpdate,
    /// `0xC7` magnetometer vector.
    Magnetometer,
    /// `0xC8` acceleration, angular rate and orientation matrix.
    AccelAngRateOrientation,
    /// `0xC9 B7 44 x y z`: write accelerometer bias (g).
    WriteAccelBias([f32; 3]),
    /// `0xCA 12 A5 x y z`: write gyro bias (rad/s).
    WriteGyroBias([f32; 3]),
    /// `0xCB` acceleration, angular rate and magnetometer.
    AccelAngRateMag,
    /// `0xCC` acceleration, angular rate, magnetometer and orientation matrix.
    AccelAngRateMagOrientation,
    /// `0xCD C1 29 ms(2)`: capture gyro bias over `ms` milliseconds.
    CaptureGyroBias(u16),
    /// `0xCE` Euler angles.
    Euler,
    /// `0xCF` Euler angles and angular rate.
    EulerAngRate,
    /// `0xD0 C1 29 q(2)`: transfer quantity `q` (1 accel bias, 2 gyro bias) to non-volatile memory.
    TransferNonVolatile(u16),
    /// `0xD1` temperatures.
    Temperatures,
    /// `0xD2` gyro-stabilised acceleration, angular rate and magnetometer.
    StabilisedAccelAngRateMag,
    /// `0xD3` delta angle, delta velocity and magnetometer.
    DeltaAngleVelocityMag,
    /// `0xE4 C1 29 00 addr(2) value(2)`: write an EEPROM word.
    WriteEeprom {
        /// Address.
        address: u16,
        /// Value.
        value: u16,
    },
    /// `0xE5 00 addr(2)`: read an EEPROM word.
    ReadEeprom(u16),
    /// `0xE9` firmware version.
    FirmwareVersion,
    /// `0xEA sel`: device id string (0 model number, 1 serial, 2 model name, 3 options).
    DeviceId(u8),
    /// `0xFA` stop continuous mode (no reply).
    StopContinuous,
}

impl Gx2Command {
    /// The command byte.
    #[must_use]
    pub fn byte(&self) -> u8 {
        match self {
            Self::RawAccelAngRate => 0xC1,
            Self::AccelAngRate => 0xC2,
            Self::DeltaAngleVelocity => 0xC3,
            Self::SetContinuous(_) => 0xC4,
            Self::Orientation => 0xC5,
            Self::OrientationUpdate => 0xC6,
            Self::Magnetometer => 0xC7,
            Self::AccelAngRateOrientation => 0xC8,
            Self::WriteAccelBias(_) => 0xC9,
            Self::WriteGyroBias(_) => 0xCA,
            Self::AccelAngRateMag => 0xCB,
            Self::AccelAngRateMagOrientation => 0xCC,
            Self::CaptureGyroBias(_) => 0xCD,
            Self::Euler => 0xCE,
            Self::EulerAngRate => 0xCF,
            Self::TransferNonVolatile(_) => 0xD0,
            Self::Temperatures => 0xD1,
            Self::StabilisedAccelAngRateMag => 0xD2,
            Self::DeltaAngleVelocityMag => 0xD3,
            Self::WriteEeprom { .. } => 0xE4,
            Self::ReadEeprom(_) => 0xE5,
            Self::FirmwareVersion => 0xE9,
            Self::DeviceId(_) => 0xEA,
            Self::StopContinuous => 0xFA,
        }
    }

    /// The command's bytes (wired link).
    ///
    /// # Example
    /// ```
    /// use beobot_hw::gx2::Gx2Command;
    /// assert_eq!(Gx2Command::Euler.encode(), [0xCE]);
    /// assert_eq!(Gx2Command::SetContinuous(0xCC).encode(), [0xC4, 0xC1, 0x29, 0xCC]);
    /// assert_eq!(Gx2Command::CaptureGyroBias(10_000).encode(), [0xCD, 0xC1, 0x29, 0x27, 0x10]);
    /// ```
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let mut v = vec![self.byte()];
        match *self {
            Self::SetContinuous(c) => v.extend([0xC1, 0x29, c]),
            Self::WriteAccelBias(b) | Self::WriteGyroBias(b) => {
                v.extend(if self.byte() == 0xC9 {
                    [0xB7, 0x44]
                } else {
                    [0x12, 0xA5]
                });
                for x in b {
                    v.extend(x.to_be_bytes());
                }
            }
            Self::CaptureGyroBias(x) | Self::TransferNonVolatile(x) => {
                v.extend([0xC1, 0x29]);
                v.extend(x.to_be_bytes());
            }
            Self::WriteEeprom { address, value } => {
                v.extend([0xC1, 0x29, 0x00]);
                v.extend(address.to_be_bytes());
                v.extend(value.to_be_bytes());
            }
            Self::ReadEeprom(a) => {
                v.push(0x00);
                v.extend(a.to_be_bytes());
            }
            Self::DeviceId(s) => v.push(s),
            _ => {}
        }
        v
    }
}

/// Reply length in bytes (header and checksum included) for a command byte, `None` for
/// commands without a fixed reply (0xFA has none; 0xFB's length is inconsistent in the manual).
///
/// # Example
/// ```
/// assert_eq!(beobot_hw::gx2::reply_len(0xCC), Some(79));
/// assert_eq!(beobot_hw::gx2::reply_len(0xFA), None);
/// ```
#[must_use]
pub fn reply_len(cmd: u8) -> Option<usize> {
    Some(match cmd {
        0xC1 | 0xC2 | 0xC3 | 0xCF => 31,
        0xC4 => 8,
        0xC5 | 0xC6 | 0xCB | 0xD2 | 0xD3 => 43,
        0xC7 | 0xC9 | 0xCA | 0xCD | 0xCE => 19,
        0xC8 => 67,
        0xCC => 79,
        0xD0 => 9,
        0xD1 => 15,
        0xE4 | 0xE5 => 5,
        0xE9 => 7,
        0xEA => 20,
        _ => return None,
    })
}

/// A decoded IMU reply. Every variant except the EEPROM, firmware and id replies carries the
/// `timer` (ticks at [`TICKS_PER_SECOND`]).
///
/// Float fields are passed on as sent, NaN included: NaN is the device's flag for a quantity
/// it does not measure (the Inertia-Link sends NaN magnetometer fields), so check
/// `is_finite` before using a field.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "type"))]
pub enum Gx2Reply {
    /// 0xC1: raw A/D codes as floats (0..65535 = 0..5 V).
    RawAccelAngRate {
        /// Raw accelerometer A/D codes X, Y, Z.
        accel: [f32; 3],
        /// Raw angular-rate A/D codes X, Y, Z.
        ang_rate: [f32; 3],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xC2.
    AccelAngRate {
        /// Acceleration X, Y, Z, g.
        accel_g: [f32; 3],
        /// Angular rate X, Y, Z, rad/s.
        ang_rate_rad_s: [f32; 3],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xC3.
    DeltaAngleVelocity {
        /// Delta angle X, Y, Z, rad.
        delta_angle_rad: [f32; 3],
        /// Delta velocity X, Y, Z, g·s.
        delta_velocity_g_s: [f32; 3],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xC4: continuous mode now emits `command` (0 = stopped).
    ContinuousSet {
        /// Command byte.
        command: u8,
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xC5 (`update` false) or 0xC6 (`update` true): row-major matrix, V_local = M · V_earth.
    Orientation {
        /// True for the update matrix C (0xC6).
        update: bool,
        /// Matrix, row-major.
        m: [f32; 9],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xC7.
    Magnetometer {
        /// Magnetic field X, Y, Z, gauss.
        mag_gauss: [f32; 3],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xC8.
    AccelAngRateOrientation {
        /// Acceleration X, Y, Z, g.
        accel_g: [f32; 3],
        /// Angular rate X, Y, Z, rad/s.
        ang_rate_rad_s: [f32; 3],
        /// Matrix, row-major.
        m: [f32; 9],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xC9 accel bias (g), 0xCA gyro bias (rad/s), 0xCD captured gyro bias (rad/s): `command` says which.
    Bias {
        /// Command byte.
        command: u8,
        /// Bias X, Y, Z.
        bias: [f32; 3],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xCB (`stabilised` false) or 0xD2 (`stabilised` true: gyro-stabilised accel and mag).
    AccelAngRateMag {
        /// True for 0xD2.
        stabilised: bool,
        /// Acceleration X, Y, Z, g.
        accel_g: [f32; 3],
        /// Angular rate X, Y, Z, rad/s.
        ang_rate_rad_s: [f32; 3],
        /// Magnetic field X, Y, Z, gauss.
        mag_gauss: [f32; 3],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xCC.
    AccelAngRateMagOrientation {
        /// Acceleration X, Y, Z, g.
        accel_g: [f32; 3],
        /// Angular rate X, Y, Z, rad/s.
        ang_rate_rad_s: [f32; 3],
        /// Magnetic field X, Y, Z, gauss.
        mag_gauss: [f32; 3],
        /// Matrix, row-major.
        m: [f32; 9],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xCE: roll, pitch, yaw (rad).
    Euler {
        /// Roll, rad.
        roll_rad: f32,
        /// Pitch, rad.
        pitch_rad: f32,
        /// Yaw, rad.
        yaw_rad: f32,
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xCF.
    EulerAngRate {
        /// Roll, rad.
        roll_rad: f32,
        /// Pitch, rad.
        pitch_rad: f32,
        /// Yaw, rad.
        yaw_rad: f32,
        /// Angular rate X, Y, Z, rad/s.
        ang_rate_rad_s: [f32; 3],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xD0: quantity stored (0xFFFF = rejected).
    NonVolatile {
        /// Quantity (0xFFFF = rejected).
        quantity: u16,
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xD1: raw A/D of the accel and gyro X/Y/Z temperature sensors.
    Temperatures {
        /// A/D codes: accel, gyro X, Y, Z.
        raw: [u16; 4],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xD3.
    DeltaAngleVelocityMag {
        /// Delta angle X, Y, Z, rad.
        delta_angle_rad: [f32; 3],
        /// Delta velocity X, Y, Z, g·s.
        delta_velocity_g_s: [f32; 3],
        /// Magnetic field X, Y, Z, gauss.
        mag_gauss: [f32; 3],
        /// Timer, ticks.
        timer: u32,
    },
    /// 0xE4 (write) or 0xE5 (read): the EEPROM word.
    EepromWord {
        /// True for a write (0xE4).
        write: bool,
        /// The word.
        value: u16,
    },
    /// 0xE9.
    FirmwareVersion {
        /// Version number.
        version: u32,
    },
    /// 0xEA: selector and the 16-character text (trailing spaces kept).
    DeviceId {
        /// Selector.
        selector: u8,
        /// Text.
        text: String,
    },
}

impl Gx2Reply {
    /// The reply's command byte.
    #[must_use]
    pub fn command(&self) -> u8 {
        match self {
            Self::RawAccelAngRate { .. } => 0xC1,
            Self::AccelAngRate { .. } => 0xC2,
            Self::DeltaAngleVelocity { .. } => 0xC3,
            Self::ContinuousSet { .. } => 0xC4,
            Self::Orientation { update, .. } => {
                if *update {
                    0xC6
                } else {
                    0xC5
                }
            }
            Self::Magnetometer { .. } => 0xC7,
            Self::AccelAngRateOrientation { .. } => 0xC8,
            Self::Bias { command, .. } => *command,
            Self::AccelAngRateMag { stabilised, .. } => {
                if *stabilised {
                    0xD2
                } else {
                    0xCB
                }
            }
            Self::AccelAngRateMagOrientation { .. } => 0xCC,
            Self::Euler { .. } => 0xCE,
            Self::EulerAngRate { .. } => 0xCF,
            Self::NonVolatile { .. } => 0xD0,
            Self::Temperatures { .. } => 0xD1,
            Self::DeltaAngleVelocityMag { .. } => 0xD3,
            Self::EepromWord { write, .. } => {
                if *write {
                    0xE4
                } else {
                    0xE5
                }
            }
            Self::FirmwareVersion { .. } => 0xE9,
            Self::DeviceId { .. } => 0xEA,
        }
    }

    /// The timer in seconds since power-up (wraps every ≈ 218.45 s), if the reply has one.
    #[must_use]
    pub fn timer_s(&self) -> Option<f64> {
        let t = match self {
            Self::RawAccelAngRate { timer, .. }
            | Self::AccelAngRate { timer, .. }
            | Self::DeltaAngleVelocity { timer, .. }
            | Self::ContinuousSet { timer, .. }
            | Self::Orientation { timer, .. }
            | Self::Magnetometer { timer, .. }
            | Self::AccelAngRateOrientation { timer, .. }
            | Self::Bias { timer, .. }
            | Self::AccelAngRateMag { timer, .. }
            | Self::AccelAngRateMagOrientation { timer, .. }
            | Self::Euler { timer, .. }
            | Self::EulerAngRate { timer, .. }
            | Self::NonVolatile { timer, .. }
            | Self::Temperatures { timer, .. }
            | Self::DeltaAngleVelocityMag { timer, .. } => *timer,
            _ => return None,
        };
        Some(f64::from(t) / TICKS_PER_SECOND)
    }
}

/// The 16-bit sum of `bytes` (the GX2 and ASPP checksum).
#[must_use]
pub fn sum16(bytes: &[u8]) -> u16 {
    bytes
        .iter()
        .fold(0u16, |a, &b| a.wrapping_add(u16::from(b)))
}

struct Rd<'a>(&'a [u8], usize);

impl Rd<'_> {
    fn u8(&mut self) -> u8 {
        let v = self.0[self.1];
        self.1 += 1;
        v
    }
    fn u16(&mut self) -> u16 {
        let v = u16::from_be_bytes([self.0[self.1], self.0[self.1 + 1]]);
        self.1 += 2;
        v
    }
    fn u32(&mut self) -> u32 {
        let b = &self.0[self.1..self.1 + 4];
        self.1 += 4;
        u32::from_be_bytes([b[0], b[1], b[2], b[3]])
    }
    fn f3(&mut self) -> [f32; 3] {
        [0; 3].map(|_| f32::from_bits(self.u32()))
    }
    fn f9(&mut self) -> [f32; 9] {
        [0; 9].map(|_| f32::from_bits(self.u32()))
    }
}

/// Parses a reply whose checksum has already been checked or stripped: `body` is the reply
/// without its 2 checksum bytes (as carried inside an ASPP packet).
///
/// # Errors
/// [`HwError::Unknown`] for a header byte without a fixed reply, [`HwError::Truncated`] /
/// [`HwError::Malformed`] when the length is not the command's.
pub fn parse_reply_body(body: &[u8]) -> Result<Gx2Reply, HwError> {
    let cmd = *body
        .first()
        .ok_or(HwError::Truncated { needed: 1, got: 0 })?;
    let len = reply_len(cmd).ok_or(HwError::Unknown { id: cmd.into() })?;
    if body.len() != len - 2 {
        return Err(if body.len() < len - 2 {
            HwError::Truncated {
                needed: len - 2,
                got: body.len(),
            }
        } else {
            malformed("reply length")
        });
    }
    let mut r = Rd(body, 1);
    Ok(match cmd {
        0xC1 => Gx2Reply::RawAccelAngRate {
            accel: r.f3(),
            ang_rate: r.f3(),
            timer: r.u32(),
        },
        0xC2 => Gx2Reply::AccelAngRate {
            accel_g: r.f3(),
            ang_rate_rad_s: r.f3(),
            timer: r.u32(),
        },
        0xC3 => Gx2Reply::DeltaAngleVelocity {
            delta_angle_rad: r.f3(),
            delta_velocity_g_s: r.f3(),
            timer: r.u32(),
        },
        0xC4 => Gx2Reply::ContinuousSet {
            command: r.u8(),
            timer: r.u32(),
        },
        0xC5 | 0xC6 => Gx2Reply::Orientation {
            update: cmd == 0xC6,
            m: r.f9(),
            timer: r.u32(),
        },
        0xC7 => Gx2Reply::Magnetometer {
            mag_gauss: r.f3(),
            timer: r.u32(),
        },
        0xC8 => Gx2Reply::AccelAngRateOrientation {
            accel_g: r.f3(),
            ang_rate_rad_s: r.f3(),
            m: r.f9(),
            timer: r.u32(),
        },
        0xC9 | 0xCA | 0xCD => Gx2Reply::Bias {
            command: cmd,
            bias: r.f3(),
            timer: r.u32(),
        },
        0xCB | 0xD2 => Gx2Reply::AccelAngRateMag {
            stabilised: cmd == 0xD2,
            accel_g: r.f3(),
            ang_rate_rad_s: r.f3(),
            mag_gauss: r.f3(),
            timer: r.u32(),
        },
        0xCC => Gx2Reply::AccelAngRateMagOrientation {
            accel_g: r.f3(),
            ang_rate_rad_s: r.f3(),
            mag_gauss: r.f3(),
            m: r.f9(),
            timer: r.u32(),
        },
        0xCE => {
            let [roll_rad, pitch_rad, yaw_rad] = r.f3();
            Gx2Reply::Euler {
                roll_rad,
                pitch_rad,
                yaw_rad,
                timer: r.u32(),
            }
        }
        0xCF => {
            let [roll_rad, pitch_rad, yaw_rad] = r.f3();
            Gx2Reply::EulerAngRate {
                roll_rad,
                pitch_rad,
                yaw_rad,
                ang_rate_rad_s: r.f3(),
                timer: r.u32(),
            }
        }
        0xD0 => Gx2Reply::NonVolatile {
            quantity: r.u16(),
            timer: r.u32(),
        },
        0xD1 => Gx2Reply::Temperatures {
            raw: [r.u16(), r.u16(), r.u16(), r.u16()],
            timer: r.u32(),
        },
        0xD3 => Gx2Reply::DeltaAngleVelocityMag {
            delta_angle_rad: r.f3(),
            delta_velocity_g_s: r.f3(),
            mag_gauss: r.f3(),
            timer: r.u32(),
        },
        0xE4 | 0xE5 => Gx2Reply::EepromWord {
            write: cmd == 0xE4,
            value: r.u16(),
        },
        0xE9 => Gx2Reply::FirmwareVersion { version: r.u32() },
        0xEA => Gx2Reply::DeviceId {
            selector: r.u8(),
            text: String::from_utf8_lossy(&body[2..18]).into_owned(),
        },
        _ => return Err(HwError::Unknown { id: cmd.into() }),
    })
}

/// Parses a complete wired reply (header, fields, 16-bit checksum).
///
/// # Errors
/// [`HwError::BadChecksum`] when the sum does not match, else as [`parse_reply_body`].
///
/// # Example
/// ```
/// use beobot_hw::gx2::{parse_reply, Gx2Reply};
/// // The wired equivalent of the capture's 0xC4 reply (doc §2.4).
/// let r = parse_reply(&[0xC4, 0xCC, 0x5E, 0xD6, 0xAE, 0xB9, 0x04, 0x2B])?;
/// assert_eq!(r, Gx2Reply::ContinuousSet { command: 0xCC, timer: 1_591_127_737 });
/// assert!((r.timer_s().unwrap() - 80.929).abs() < 1e-3);
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn parse_reply(bytes: &[u8]) -> Result<Gx2Reply, HwError> {
    if bytes.len() < 3 {
        return Err(HwError::Truncated {
            needed: 3,
            got: bytes.len(),
        });
    }
    let (body, sum) = bytes.split_at(bytes.len() - 2);
    let received = u16::from_be_bytes([sum[0], sum[1]]);
    let computed = sum16(body);
    if received != computed {
        return Err(HwError::BadChecksum {
            computed: computed.into(),
            received: received.into(),
        });
    }
    parse_reply_body(body)
}

/// Euler angles (roll, pitch, yaw; rad, ZYX aircraft convention) of an orientation matrix M:
/// pitch = asin(−M13), roll = atan2(M23, M33), yaw = atan2(M12, M11).
#[must_use]
pub fn euler_from_matrix(m: &[f32; 9]) -> [f32; 3] {
    [
        m[5].atan2(m[8]),
        (-m[2]).clamp(-1.0, 1.0).asin(),
        m[1].atan2(m[0]),
    ]
}

#[cfg(test)]
mod tests;
