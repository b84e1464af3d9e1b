//! Beobot 2.0's own microcontroller boards (Propeller), from the iLab BeoPilot/BeoSonar
//! sources: the "motorboard" (RC override, motor commands, wheel encoders, battery) and the
//! "coolingboard" sonar frame.
//!
//! Reply frame: `<start = command number> <length n> <n payload bytes> [0xFF]`; no checksum,
//! so a frame is accepted when its start byte is known and its length is the one that command
//! has; the optional end byte is consumed when present. Numbers are big-endian.

use crate::error::{HwError, malformed};
use crate::stream::{Framer, Step};

/// Optional end byte of motor-board frames.
pub const END_BYTE: u8 = 0xFF;

/// Host → board commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum BoardCommand {
    /// 0: identify (the board answers its name, e.g. `motorboard`).
    Identify,
    /// 100: motor 1 (rotational), −100..=100.
    SetMotor1(i8),
    /// 101: motor 2 (translational), −100..=100.
    SetMotor2(i8),
    /// 103: RC status.
    RcStatus,
    /// 104: one RC channel's value.
    RcChannel(u8),
    /// 105: RC enabled.
    RcEnabled,
    /// 106: RC speed.
    RcSpeed,
    /// 107: full status (RC, modes, motor commands, encoders, battery).
    FullStatus,
    /// 108: reset encoders (no reply).
    ResetEncoders,
    /// 109: battery voltage.
    Battery,
}

impl BoardCommand {
    /// The command bytes.
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] for a motor value outside −100..=100.
    ///
    /// # Example
    /// ```
    /// use beobot_hw::beopilot::BoardCommand;
    /// assert_eq!(BoardCommand::SetMotor2(-50).encode()?, [101, 0xCE]);
    /// assert_eq!(BoardCommand::FullStatus.encode()?, [107]);
    /// # Ok::<(), beobot_hw::HwError>(())
    /// ```
    pub fn encode(&self) -> Result<Vec<u8>, HwError> {
        Ok(match *self {
            Self::Identify => vec![0],
            Self::SetMotor1(v) | Self::SetMotor2(v) => {
                if !(-100..=100).contains(&v) {
                    return Err(HwError::OutOfRange {
                        what: "motor command",
                        value: v.into(),
                    });
                }
                vec![
                    if matches!(self, Self::SetMotor1(_)) {
                        100
                    } else {
                        101
                    },
                    v as u8,
                ]
            }
            Self::RcStatus => vec![103],
            Self::RcChannel(c) => vec![104, c],
            Self::RcEnabled => vec![105],
            Self::RcSpeed => vec![106],
            Self::FullStatus => vec![107],
            Self::ResetEncoders => vec![108],
            Self::Battery => vec![109],
        })
    }

    /// Motor command from a normalized speed −1..=1 (s × 100, rounded; finite speeds beyond ±1
    /// are clamped to full speed).
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] for a NaN or infinite speed (a controller fault, not a speed).
    pub fn motor_value(s: f32) -> Result<i8, HwError> {
        if !s.is_finite() {
            return Err(HwError::OutOfRange {
                what: "motor speed",
                value: if s.is_nan() { 0 } else { s as i64 },
            });
        }
        Ok((s.clamp(-1.0, 1.0) * 100.0).round() as i8)
    }
}

/// The 107 full-status payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MotorStatus {
    /// RC channel pulse widths, µs (≈ 900..2100).
    pub rc_pulse_us: [u16; 7],
    /// Emergency mode byte.
    pub emergency: u8,
    /// Remote mode byte (1 and 3 forward software commands, 2 RC-driven; otherwise undocumented).
    pub remote_mode: u8,
    /// Motor 1 command as sent to the Sabertooth, 0..=127 (64 stop).
    pub motor1: u8,
    /// Motor 2 command, 0..=127.
    pub motor2: u8,
    /// Left wheel encoder count.
    pub left_ticks: i32,
    /// Right wheel encoder count.
    pub right_ticks: i32,
    /// Battery voltage, µV (30-byte form only).
    pub battery_uv: Option<u32>,
}

impl MotorStatus {
    /// Motor commands normalized to −1..1: (v − 64) / 64.
    #[must_use]
    pub fn motor_commands(&self) -> [f32; 2] {
        [self.motor1, self.motor2].map(|v| (f32::from(v) - 64.0) / 64.0)
    }
}

/// Parameters of the sonar time-of-flight conversion (BeoSonar.C).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SonarParams {
    /// Board clock, Hz (Propeller at 80 MHz).
    pub clock_hz: f64,
    /// Speed of sound, m/s (343 at about 20 °C).
    pub speed_of_sound_mps: f64,
}

impl Default for SonarParams {
    fn default() -> Self {
        Self {
            clock_hz: 80e6,
            speed_of_sound_mps: 343.0,
        }
    }
}

/// A board reply.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "type"))]
pub enum BoardReply {
    /// 0: the board's name.
    Identity {
        /// e.g. `motorboard`, `coolingboard`, `sensorboard`.
        name: String,
    },
    /// 103, 105: one status byte.
    Byte {
        /// Command it answers.
        command: u8,
        /// Value.
        value: u8,
    },
    /// 104, 106: one u32.
    Word {
        /// Command it answers.
        command: u8,
        /// Value.
        value: u32,
    },
    /// 107.
    Status(MotorStatus),
    /// 109: battery, µV.
    Battery {
        /// Microvolts.
        microvolts: u32,
    },
    /// 97: sonar round-trip times, board clock ticks, one per sonar (−60°, −30°, 0°, 30°, 60°
    /// on the 5-sonar board).
    Sonar {
        /// Ticks per sonar.
        ticks: Vec<u32>,
    },
}

impl BoardReply {
    /// The start byte of the frame.
    #[must_use]
    pub fn start(&self) -> u8 {
        match self {
            Self::Identity { .. } => 0,
            Self::Byte { command, .. } | Self::Word { command, .. } => *command,
            Self::Status(_) => 107,
            Self::Battery { .. } => 109,
            Self::Sonar { .. } => 97,
        }
    }
}

/// Sonar distances, meters: ticks / clock × c / 2.
///
/// # Errors
/// [`HwError::OutOfRange`] when the clock or the speed of sound is not finite and positive.
///
/// # Example
/// ```
/// use beobot_hw::beopilot::{sonar_distances_m, SonarParams};
/// let d = sonar_distances_m(&[466_472], &SonarParams::default())?;
/// assert!((d[0] - 1.0).abs() < 1e-5); // 5.8309 ms round trip ≈ 1 m
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn sonar_distances_m(ticks: &[u32], p: &SonarParams) -> Result<Vec<f64>, HwError> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if !pos(p.clock_hz) {
        return Err(HwError::OutOfRange {
            what: "sonar clock (Hz)",
            value: p.clock_hz as i64,
        });
    }
    if !pos(p.speed_of_sound_mps) {
        return Err(HwError::OutOfRange {
            what: "speed of sound (m/s)",
            value: p.speed_of_sound_mps as i64,
        });
    }
    // A tiny positive clock (say 1e-300 Hz) still overflows to infinity: check the results.
    let d: Vec<f64> = ticks
        .iter()
        .map(|&t| f64::from(t) / p.clock_hz * p.speed_of_sound_mps / 2.0)
        .collect();
    if let Some(&bad) = d.iter().find(|v| !v.is_finite()) {
        return Err(HwError::OutOfRange {
            what: "sonar distance (m)",
            value: bad as i64,
        });
    }
    Ok(d)
}

fn length_ok(start: u8, n: usize) -> bool {
    match start {
        0 => (1..=32).contains(&n),
        103 | 105 => n == 1,
        104 | 106 | 109 => n == 4,
        107 => n == 26 || n == 30,
        97 => n > 0 && n.is_multiple_of(4) && n <= 64,
        _ => false,
    }
}

/// Parses a payload for a start byte.
///
/// # Errors
/// [`HwError::Unknown`] for an unknown start byte, [`HwError::Malformed`] for a payload length
/// that command does not have.
pub fn parse_payload(start: u8, p: &[u8]) -> Result<BoardReply, HwError> {
    if !matches!(start, 0 | 97 | 103..=107 | 109) {
        return Err(HwError::Unknown { id: start.into() });
    }
    if !length_ok(start, p.len()) {
        return Err(malformed("board frame length"));
    }
    let u32_at = |i: usize| u32::from_be_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]]);
    Ok(match start {
        0 => BoardReply::Identity {
            name: String::from_utf8_lossy(p).into_owned(),
        },
        103 | 105 => BoardReply::Byte {
            command: start,
            value: p[0],
        },
        104 | 106 => BoardReply::Word {
            command: start,
            value: u32_at(0),
        },
        109 => BoardReply::Battery {
            microvolts: u32_at(0),
        },
        97 => BoardReply::Sonar {
            ticks: (0..p.len() / 4).map(|i| u32_at(4 * i)).collect(),
        },
        _ => BoardReply::Status(MotorStatus {
            rc_pulse_us: std::array::from_fn(|i| u16::from_be_bytes([p[2 * i], p[2 * i + 1]])),
            emergency: p[14],
            remote_mode: p[15],
            motor1: p[16],
            motor2: p[17],
            left_ticks: u32_at(18) as i32,
            right_ticks: u32_at(22) as i32,
            battery_uv: (p.len() == 30).then(|| u32_at(26)),
        }),
    })
}

/// Writes a reply frame (with the end byte when `end_byte` is true).
#[must_use]
pub fn encode_reply(r: &BoardReply, end_byte: bool) -> Vec<u8> {
    let mut p = Vec::new();
    match r {
        BoardReply::Identity { name } => p.extend(name.as_bytes()),
        BoardReply::Byte { value, .. } => p.push(*value),
        BoardReply::Word { value, .. } | BoardReply::Battery { microvolts: value } => {
            p.extend(value.to_be_bytes())
        }
        BoardReply::Sonar { ticks } => ticks.iter().for_each(|t| p.extend(t.to_be_bytes())),
        BoardReply::Status(s) => {
            s.rc_pulse_us.iter().for_each(|v| p.extend(v.to_be_bytes()));
            p.extend([s.emergency, s.remote_mode, s.motor1, s.motor2]);
            p.extend(s.left_ticks.to_be_bytes());
            p.extend(s.right_ticks.to_be_bytes());
            if let Some(b) = s.battery_uv {
                p.extend(b.to_be_bytes());
            }
        }
    }
    let mut v = vec![r.start(), p.len() as u8];
    v.extend(p);
    if end_byte {
        v.push(END_BYTE);
    }
    v
}

/// Stream framer for board replies (motor board and sonar board share the layout).
#[derive(Debug, Clone, Copy, Default)]
pub struct BoardFramer;

impl Framer for BoardFramer {
    type Message = BoardReply;

    fn step(&mut self, buf: &[u8], eof: bool) -> Step<BoardReply> {
        let start = buf[0];
        if !matches!(start, 0 | 97 | 103..=107 | 109) {
            return Step::Skip(1);
        }
        let Some(&n) = buf.get(1) else {
            return if eof {
                Step::Truncated(1)
            } else {
                Step::NeedMore
            };
        };
        let n = usize::from(n);
        if !length_ok(start, n) {
            return Step::Skip(1);
        }
        if buf.len() < 2 + n {
            return if eof {
                Step::Truncated(1)
            } else {
                Step::NeedMore
            };
        }
        let used = match buf.get(2 + n) {
            Some(&END_BYTE) => 3 + n,
            Some(_) => 2 + n,
            None if eof => 2 + n,
            None => return Step::NeedMore,
        };
        match parse_payload(start, &buf[2..2 + n]) {
            Ok(r) => Step::Message(r, used),
            Err(_) => Step::Malformed(1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::{decode_all, decode_chunked};
    use proptest::prelude::*;

    #[test]
    fn status_frame_by_hand() {
        // 7 RC channels of 1500 µs, emergency 0, mode 1, motors 64/96, encoders -2 and 70000.
        let mut f = vec![107, 26];
        for _ in 0..7 {
            f.extend(1500u16.to_be_bytes());
        }
        f.extend([0, 1, 64, 96]);
        f.extend((-2i32).to_be_bytes());
        f.extend(70_000i32.to_be_bytes());
        f.push(END_BYTE);
        let (m, s) = decode_all(BoardFramer, &f);
        assert_eq!(s.skipped_bytes, 0);
        let BoardReply::Status(st) = &m[0] else {
            panic!()
        };
        assert_eq!(st.rc_pulse_us, [1500; 7]);
        assert_eq!(
            (st.left_ticks, st.right_ticks, st.battery_uv),
            (-2, 70_000, None)
        );
        assert_eq!(st.motor_commands(), [0.0, 0.5]);
        assert_eq!(encode_reply(&m[0], true), f);
        // identity and sonar
        let id = encode_reply(
            &BoardReply::Identity {
                name: "motorboard".into(),
            },
            false,
        );
        assert_eq!(&id[..2], &[0, 10]);
        let sonar = BoardReply::Sonar {
            ticks: vec![466_472, 0, 1, 2, 3],
        };
        let (m, _) = decode_all(BoardFramer, &[id, encode_reply(&sonar, false)].concat());
        assert_eq!(m[1], sonar);
        assert_eq!(
            BoardCommand::SetMotor1(101).encode(),
            Err(HwError::OutOfRange {
                what: "motor command",
                value: 101
            })
        );
        assert_eq!(BoardCommand::motor_value(-0.5), Ok(-50));
        assert_eq!(BoardCommand::motor_value(1e30), Ok(100));
        for s in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert!(BoardCommand::motor_value(s).is_err());
        }
        let bad = |clock_hz, speed_of_sound_mps| SonarParams {
            clock_hz,
            speed_of_sound_mps,
        };
        for p in [
            bad(0.0, 343.0),
            bad(f64::NAN, 343.0),
            bad(80e6, -1.0),
            bad(80e6, f64::INFINITY),
            bad(1e-300, 343.0),
        ] {
            assert!(sonar_distances_m(&[u32::MAX], &p).is_err(), "{p:?}");
        }
        assert_eq!(sonar_distances_m(&[], &SonarParams::default()), Ok(vec![]));
    }

    fn arb_reply() -> impl Strategy<Value = BoardReply> {
        prop_oneof![
            "[a-z]{1,20}".prop_map(|name| BoardReply::Identity { name }),
            (prop::sample::select(vec![103u8, 105]), any::<u8>())
                .prop_map(|(command, value)| BoardReply::Byte { command, value }),
            (prop::sample::select(vec![104u8, 106]), any::<u32>())
                .prop_map(|(command, value)| BoardReply::Word { command, value }),
            any::<u32>().prop_map(|microvolts| BoardReply::Battery { microvolts }),
            proptest::collection::vec(any::<u32>(), 1..8)
                .prop_map(|ticks| BoardReply::Sonar { ticks }),
            (
                any::<[u16; 7]>(),
                any::<[u8; 4]>(),
                any::<i32>(),
                any::<i32>(),
                proptest::option::of(any::<u32>())
            )
                .prop_map(|(rc, b, l, r, bat)| {
                    BoardReply::Status(MotorStatus {
                        rc_pulse_us: rc,
                        emergency: b[0],
                        remote_mode: b[1],
                        motor1: b[2],
                        motor2: b[3],
                        left_ticks: l,
                        right_ticks: r,
                        battery_uv: bat,
                    })
                }),
        ]
    }

    proptest! {
        #[test]
        fn round_trip(r in arb_reply(), end in any::<bool>()) {
            let f = encode_reply(&r, end);
            let (m, s) = decode_all(BoardFramer, &f);
            prop_assert_eq!(m, vec![r]);
            prop_assert_eq!(s.skipped_bytes, 0);
        }

        #[test]
        fn stream_any_bytes_any_chunks(data in proptest::collection::vec(prop_oneof![any::<u8>(), Just(107u8), Just(26), Just(97), Just(20)], 0..300), chunk in 1usize..30) {
            let w = decode_all(BoardFramer, &data);
            prop_assert_eq!(&w, &decode_chunked(BoardFramer, &data, &[chunk, 1]));
            prop_assert_eq!(w.1.message_bytes + w.1.skipped_bytes, data.len() as u64);
        }
    }
}
