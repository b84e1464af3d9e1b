//! Sabertooth packetized serial (Dimension Engineering), the motor driver behind Beobot 2.0's
//! motor board (a dual 25 A Sabertooth, dissertation §2.3.1).
//!
//! Packet: `address | command | data | checksum`, address 128..=135 (DIP switches), command
//! and data 0..=127, checksum = (address + command + data) & 0x7F. The link is one-way
//! (host → driver), so this is mostly a builder; [`SabertoothFramer`] decodes sniffed traffic
//! and resynchronises on the address byte (the only byte ≥ 128).

use crate::error::HwError;
use crate::stream::{Framer, Step};

/// Autobaud byte the v1 drivers (2x5/2x10/2x25) expect first after power-up.
pub const AUTOBAUD: u8 = 0xAA;

/// Baud rates of command 15.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Baud {
    /// 2400 bps (data 1).
    B2400 = 1,
    /// 9600 bps (data 2).
    B9600 = 2,
    /// 19200 bps (data 3).
    B19200 = 3,
    /// 38400 bps (data 4).
    B38400 = 4,
    /// 115200 bps (data 5, newer units).
    B115200 = 5,
}

/// A Sabertooth command with its data byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum SabertoothCommand {
    /// 0: motor 1 forward, 0..=127.
    Motor1Forward(u8),
    /// 1: motor 1 backward, 0..=127.
    Motor1Backward(u8),
    /// 2: minimum battery voltage, (V − 6) × 5, 0..=120.
    MinVoltage(u8),
    /// 3: maximum battery voltage (raw data byte).
    MaxVoltage(u8),
    /// 4: motor 2 forward.
    Motor2Forward(u8),
    /// 5: motor 2 backward.
    Motor2Backward(u8),
    /// 6: motor 1 7-bit (0 full reverse, 64 stop, 127 full forward).
    Motor1(u8),
    /// 7: motor 2 7-bit.
    Motor2(u8),
    /// 8: mixed mode forward.
    MixedForward(u8),
    /// 9: mixed mode backward.
    MixedBackward(u8),
    /// 10: mixed mode turn right.
    TurnRight(u8),
    /// 11: mixed mode turn left.
    TurnLeft(u8),
    /// 12: mixed drive 7-bit (64 stop).
    MixedDrive(u8),
    /// 13: mixed turn 7-bit (64 straight).
    MixedTurn(u8),
    /// 14: serial timeout, units of 100 ms (0 off).
    SerialTimeout(u8),
    /// 15: baud rate.
    Baud(Baud),
    /// 16: ramping (1-10 fast, 11-20 slow, 21-80 intermediate; 0 default).
    Ramping(u8),
    /// 17: deadband 0..=127.
    Deadband(u8),
}

impl SabertoothCommand {
    /// Command number and data byte.
    #[must_use]
    pub fn code(&self) -> (u8, u8) {
        use SabertoothCommand as C;
        match *self {
            C::Motor1Forward(d) => (0, d),
            C::Motor1Backward(d) => (1, d),
            C::MinVoltage(d) => (2, d),
            C::MaxVoltage(d) => (3, d),
            C::Motor2Forward(d) => (4, d),
            C::Motor2Backward(d) => (5, d),
            C::Motor1(d) => (6, d),
            C::Motor2(d) => (7, d),
            C::MixedForward(d) => (8, d),
            C::MixedBackward(d) => (9, d),
            C::TurnRight(d) => (10, d),
            C::TurnLeft(d) => (11, d),
            C::MixedDrive(d) => (12, d),
            C::MixedTurn(d) => (13, d),
            C::SerialTimeout(d) => (14, d),
            C::Baud(b) => (15, b as u8),
            C::Ramping(d) => (16, d),
            C::Deadband(d) => (17, d),
        }
    }

    /// The command of a (command, data) pair.
    ///
    /// # Errors
    /// [`HwError::Unknown`] for a command above 17, [`HwError::OutOfRange`] for data outside
    /// the command's range.
    pub fn from_code(command: u8, data: u8) -> Result<Self, HwError> {
        use SabertoothCommand as C;
        if data > 127 {
            return Err(HwError::OutOfRange {
                what: "Sabertooth data",
                value: data.into(),
            });
        }
        Ok(match command {
            0 => C::Motor1Forward(data),
            1 => C::Motor1Backward(data),
            2 if data <= 120 => C::MinVoltage(data),
            3 => C::MaxVoltage(data),
            4 => C::Motor2Forward(data),
            5 => C::Motor2Backward(data),
            6 => C::Motor1(data),
            7 => C::Motor2(data),
            8 => C::MixedForward(data),
            9 => C::MixedBackward(data),
            10 => C::TurnRight(data),
            11 => C::TurnLeft(data),
            12 => C::MixedDrive(data),
            13 => C::MixedTurn(data),
            14 => C::SerialTimeout(data),
            15 => C::Baud(match data {
                1 => Baud::B2400,
                2 => Baud::B9600,
                3 => Baud::B19200,
                4 => Baud::B38400,
                5 => Baud::B115200,
                _ => {
                    return Err(HwError::OutOfRange {
                        what: "baud code",
                        value: data.into(),
                    });
                }
            }),
            16 if data <= 80 => C::Ramping(data),
            17 => C::Deadband(data),
            2 | 16 => {
                return Err(HwError::OutOfRange {
                    what: "Sabertooth data",
                    value: data.into(),
                });
            }
            _ => return Err(HwError::Unknown { id: command.into() }),
        })
    }

    /// Motor 1 7-bit command from a normalized speed −1..=1 (64 + 64·s, rounded; finite
    /// speeds beyond ±1 are clamped to full speed).
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] for a NaN or infinite speed (a controller fault, not a speed).
    pub fn motor1_speed(s: f32) -> Result<Self, HwError> {
        Ok(Self::Motor1(seven_bit(s)?))
    }

    /// Motor 2 7-bit command from a normalized speed −1..=1 (as [`Self::motor1_speed`]).
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] for a NaN or infinite speed.
    pub fn motor2_speed(s: f32) -> Result<Self, HwError> {
        Ok(Self::Motor2(seven_bit(s)?))
    }

    /// Minimum-voltage command for `volts` (6..=30 V): data = (V − 6) × 5.
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] outside 6..=30 V.
    pub fn min_voltage(volts: f32) -> Result<Self, HwError> {
        if !(6.0..=30.0).contains(&volts) {
            return Err(HwError::OutOfRange {
                what: "minimum voltage (dV)",
                value: (volts * 10.0) as i64,
            });
        }
        Ok(Self::MinVoltage(((volts - 6.0) * 5.0).round() as u8))
    }
}

fn seven_bit(s: f32) -> Result<u8, HwError> {
    if !s.is_finite() {
        return Err(HwError::OutOfRange {
            what: "motor speed",
            value: if s.is_nan() { 0 } else { s as i64 },
        });
    }
    Ok((64.0 + 64.0 * s.clamp(-1.0, 1.0)).round().clamp(0.0, 127.0) as u8)
}

/// A decoded packet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SabertoothPacket {
    /// Driver address, 128..=135.
    pub address: u8,
    /// The command.
    pub command: SabertoothCommand,
}

/// Builds the 4-byte packet.
///
/// # Errors
/// [`HwError::OutOfRange`] for an address outside 128..=135 or data outside the command's range.
///
/// # Example
/// ```
/// use beobot_hw::sabertooth::{encode_packet, SabertoothCommand};
/// // The datasheet's example: address 130, motor 1 forward at half speed.
/// assert_eq!(encode_packet(130, SabertoothCommand::Motor1Forward(64))?, [0x82, 0x00, 0x40, 0x42]);
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn encode_packet(address: u8, command: SabertoothCommand) -> Result<[u8; 4], HwError> {
    if !(128..=135).contains(&address) {
        return Err(HwError::OutOfRange {
            what: "Sabertooth address",
            value: address.into(),
        });
    }
    let (c, d) = command.code();
    SabertoothCommand::from_code(c, d)?;
    Ok([
        address,
        c,
        d,
        address.wrapping_add(c).wrapping_add(d) & 0x7F,
    ])
}

/// Parses a 4-byte packet.
///
/// # Errors
/// [`HwError::BadChecksum`] when the checksum fails, else as [`SabertoothCommand::from_code`]
/// or an address outside 128..=135 ([`HwError::OutOfRange`]).
pub fn parse_packet(p: &[u8; 4]) -> Result<SabertoothPacket, HwError> {
    if !(128..=135).contains(&p[0]) {
        return Err(HwError::OutOfRange {
            what: "Sabertooth address",
            value: p[0].into(),
        });
    }
    let sum = p[0].wrapping_add(p[1]).wrapping_add(p[2]) & 0x7F;
    if sum != p[3] {
        return Err(HwError::BadChecksum {
            computed: sum.into(),
            received: p[3].into(),
        });
    }
    Ok(SabertoothPacket {
        address: p[0],
        command: SabertoothCommand::from_code(p[1], p[2])?,
    })
}

/// Stream framer for sniffed Sabertooth traffic: a packet starts at an address byte.
#[derive(Debug, Clone, Copy, Default)]
pub struct SabertoothFramer;

impl Framer for SabertoothFramer {
    type Message = SabertoothPacket;

    fn step(&mut self, buf: &[u8], eof: bool) -> Step<SabertoothPacket> {
        if !(128..=135).contains(&buf[0]) {
            return Step::Skip(1);
        }
        // A byte ≥ 128 inside the packet means the packet was cut and a new one began.
        if let Some(p) = buf.iter().take(4).skip(1).position(|&b| b >= 128) {
            return Step::Truncated(p + 1);
        }
        let Some(p) = buf.first_chunk::<4>() else {
            return if eof {
                Step::Truncated(buf.len())
            } else {
                Step::NeedMore
            };
        };
        match parse_packet(p) {
            Ok(m) => Step::Message(m, 4),
            Err(HwError::BadChecksum { .. }) => Step::BadChecksum(4),
            Err(_) => Step::Malformed(4),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::{decode_all, decode_chunked};
    use proptest::prelude::*;

    #[test]
    fn datasheet_examples() {
        assert_eq!(
            encode_packet(130, SabertoothCommand::Motor1Forward(64)).unwrap(),
            [0x82, 0x00, 0x40, 0x42]
        );
        assert_eq!(
            encode_packet(128, SabertoothCommand::Motor1(64)).unwrap(),
            [0x80, 0x06, 0x40, 0x46]
        );
        assert_eq!(
            encode_packet(128, SabertoothCommand::Motor1Forward(127)).unwrap(),
            [0x80, 0x00, 0x7F, 0x7F]
        );
        assert_eq!(
            SabertoothCommand::motor1_speed(0.0),
            Ok(SabertoothCommand::Motor1(64))
        );
        assert_eq!(
            SabertoothCommand::motor1_speed(1.0),
            Ok(SabertoothCommand::Motor1(127))
        );
        assert_eq!(
            SabertoothCommand::motor2_speed(-1.0),
            Ok(SabertoothCommand::Motor2(0))
        );
        assert_eq!(
            SabertoothCommand::motor2_speed(-1e30),
            Ok(SabertoothCommand::Motor2(0))
        );
        for s in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert!(SabertoothCommand::motor1_speed(s).is_err());
            assert!(SabertoothCommand::motor2_speed(s).is_err());
        }
        assert!(SabertoothCommand::min_voltage(f32::NAN).is_err());
        assert_eq!(
            SabertoothCommand::min_voltage(12.0).unwrap(),
            SabertoothCommand::MinVoltage(30)
        );
        assert!(encode_packet(127, SabertoothCommand::Motor1(0)).is_err());
        assert!(encode_packet(128, SabertoothCommand::Motor1(128)).is_err());
        assert!(matches!(
            parse_packet(&[0x82, 0x00, 0x40, 0x43]),
            Err(HwError::BadChecksum { .. })
        ));
    }

    fn arb_command() -> impl Strategy<Value = SabertoothCommand> {
        (0u8..18, 0u8..128)
            .prop_filter_map("valid", |(c, d)| SabertoothCommand::from_code(c, d).ok())
    }

    proptest! {
        #[test]
        fn round_trip(addr in 128u8..136, cmd in arb_command()) {
            let p = encode_packet(addr, cmd).unwrap();
            prop_assert_eq!(parse_packet(&p).unwrap(), SabertoothPacket { address: addr, command: cmd });
            let (m, s) = decode_all(SabertoothFramer, &[&[0x05, 0x81, 0x01][..], &p].concat());
            prop_assert_eq!(m, vec![SabertoothPacket { address: addr, command: cmd }]);
            prop_assert_eq!((s.skipped_bytes, s.truncated), (3, 1));
        }

        #[test]
        fn stream_any_bytes_any_chunks(data in proptest::collection::vec(any::<u8>(), 0..200), chunk in 1usize..20) {
            let w = decode_all(SabertoothFramer, &data);
            prop_assert_eq!(&w, &decode_chunked(SabertoothFramer, &data, &[chunk]));
            prop_assert_eq!(w.1.message_bytes + w.1.skipped_bytes, data.len() as u64);
        }
    }
}
