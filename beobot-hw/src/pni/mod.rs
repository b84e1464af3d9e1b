//! PNI compass protocols (Beobot 2.0's compass, dissertation Table 2.1; model not named, so
//! both families are here): the binary protocol of the TCM 3/5/6/XB, Prime and TRAX with
//! CRC-16, and the TCM2 ASCII output word.
//!
//! Binary frame: `ByteCount (u16 BE, whole frame) | FrameID | payload | CRC-16 (u16 BE)`; the
//! CRC is the XMODEM variant (polynomial 0x1021, initial 0, no reflection, no final XOR) over
//! everything before it. Payload numbers are big-endian (the default `kBigEndian` setting).
//!
//! TCM2 ASCII: `$C<heading>P<pitch>R<roll>X<Bx>Y<By>Z<Bz>T<temp>E<err>*hh` CR LF, fields
//! optional, checksum as NMEA (XOR between `$` and `*`).

use crate::error::{HwError, malformed};

mod framer;
mod tcm2;

pub use framer::PniFramer;
pub use tcm2::{Tcm2Framer, Tcm2Reading, encode_tcm2, parse_tcm2};

/// CRC-16/XMODEM: polynomial 0x1021, initial value 0, MSB first, no final XOR.
///
/// # Example
/// ```
/// assert_eq!(beobot_hw::pni::crc16_xmodem(&[0x00, 0x05, 0x01]), 0xEFD4); // kGetModInfo
/// assert_eq!(beobot_hw::pni::crc16_xmodem(b"123456789"), 0x31C3); // the standard check value
/// ```
#[must_use]
pub fn crc16_xmodem(bytes: &[u8]) -> u16 {
    let mut crc = 0u16;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                crc << 1 ^ 0x1021
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// Frame ids (TCM XB numbering; TCM3/5 names in the docs where they differ).
pub mod frame_id {
    /// Request module type and revision.
    pub const GET_MOD_INFO: u8 = 1;
    /// Module type (4 chars) and revision (4 chars).
    pub const GET_MOD_INFO_RESP: u8 = 2;
    /// Select the data components of kGetData.
    pub const SET_DATA_COMPONENTS: u8 = 3;
    /// Request one data record.
    pub const GET_DATA: u8 = 4;
    /// Data record (kDataResp on TCM3/5).
    pub const GET_DATA_RESP: u8 = 5;
    /// Set a configuration item.
    pub const SET_CONFIG: u8 = 6;
    /// Get a configuration item.
    pub const GET_CONFIG: u8 = 7;
    /// Configuration item value.
    pub const GET_CONFIG_RESP: u8 = 8;
    /// Save settings.
    pub const SAVE: u8 = 9;
    /// Start user calibration (u32 option).
    pub const START_CAL: u8 = 10;
    /// Stop calibration.
    pub const STOP_CAL: u8 = 11;
    /// Start continuous (interval) mode.
    pub const START_CONTINUOUS: u8 = 21;
    /// Stop continuous mode.
    pub const STOP_CONTINUOUS: u8 = 22;
    /// The largest id this codec frames (kSyncRead).
    pub const MAX_KNOWN: u8 = 49;
}

fn known_id(id: u8) -> bool {
    matches!(id, 1..=31 | 36 | 37 | 46 | 47 | 49)
}

/// A raw binary frame.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PniFrame {
    /// Frame id.
    pub id: u8,
    /// Payload bytes.
    pub payload: Vec<u8>,
}

/// Largest frame the protocol allows (ByteCount), bytes.
pub const MAX_FRAME: usize = 4096;

/// Builds a frame: count, id, payload, CRC.
///
/// # Errors
/// [`HwError::OutOfRange`] when the payload makes the frame longer than [`MAX_FRAME`].
///
/// # Example
/// ```
/// use beobot_hw::pni::{encode_frame, frame_id};
/// assert_eq!(encode_frame(frame_id::GET_DATA, &[])?, [0x00, 0x05, 0x04, 0xBF, 0x71]);
/// // kStartCal with option 20 (2-D calibration)
/// assert_eq!(encode_frame(frame_id::START_CAL, &20u32.to_be_bytes())?, [0x00, 0x09, 0x0A, 0x00, 0x00, 0x00, 0x14, 0x5C, 0xF9]);
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn encode_frame(id: u8, payload: &[u8]) -> Result<Vec<u8>, HwError> {
    let n = payload.len() + 5;
    if n > MAX_FRAME {
        return Err(HwError::OutOfRange {
            what: "PNI frame length",
            value: n as i64,
        });
    }
    let mut v = Vec::with_capacity(n);
    v.extend((n as u16).to_be_bytes());
    v.push(id);
    v.extend_from_slice(payload);
    let crc = crc16_xmodem(&v);
    v.extend(crc.to_be_bytes());
    Ok(v)
}

/// Parses one complete frame (exactly ByteCount bytes).
///
/// # Errors
/// [`HwError::Truncated`] / [`HwError::Malformed`] when the length disagrees with ByteCount,
/// [`HwError::BadChecksum`] when the CRC fails.
pub fn parse_frame(bytes: &[u8]) -> Result<PniFrame, HwError> {
    if bytes.len() < 5 {
        return Err(HwError::Truncated {
            needed: 5,
            got: bytes.len(),
        });
    }
    let n = usize::from(u16::from_be_bytes([bytes[0], bytes[1]]));
    if !(5..=MAX_FRAME).contains(&n) {
        return Err(malformed("PNI byte count"));
    }
    if bytes.len() < n {
        return Err(HwError::Truncated {
            needed: n,
            got: bytes.len(),
        });
    }
    if bytes.len() > n {
        return Err(malformed("PNI frame length"));
    }
    let computed = crc16_xmodem(&bytes[..n - 2]);
    let received = u16::from_be_bytes([bytes[n - 2], bytes[n - 1]]);
    if computed != received {
        return Err(HwError::BadChecksum {
            computed: computed.into(),
            received: received.into(),
        });
    }
    Ok(PniFrame {
        id: bytes[2],
        payload: bytes[3..n - 2].to_vec(),
    })
}

/// A data component value (kGetDataResp). Units as sent: degrees, °C, g, µT.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Component {
    /// 5: heading, degrees 0..359.9.
    HeadingDeg(f32),
    /// 7: temperature, °C.
    TemperatureC(f32),
    /// 8: magnetic distortion flag.
    Distortion(bool),
    /// 9: calibrated flag.
    CalStatus(bool),
    /// 21/22/23: acceleration X/Y/Z (axis 0..2), g.
    AccelG(u8, f32),
    /// 24: pitch, degrees.
    PitchDeg(f32),
    /// 25: roll, degrees.
    RollDeg(f32),
    /// 27/28/29: magnetic field X/Y/Z (axis 0..2), µT.
    MagMicroTesla(u8, f32),
}

impl Component {
    /// The component id.
    #[must_use]
    pub fn id(&self) -> u8 {
        match self {
            Self::HeadingDeg(_) => 5,
            Self::TemperatureC(_) => 7,
            Self::Distortion(_) => 8,
            Self::CalStatus(_) => 9,
            Self::AccelG(a, _) => 21 + a,
            Self::PitchDeg(_) => 24,
            Self::RollDeg(_) => 25,
            Self::MagMicroTesla(a, _) => 27 + a,
        }
    }
}

/// A decoded frame.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "type"))]
pub enum PniMessage {
    /// kGetModInfoResp: module type (e.g. `TCM5`) and firmware revision.
    ModInfo {
        /// Module type, 4 chars.
        module: String,
        /// Revision, 4 chars.
        revision: String,
    },
    /// kSetDataComponents: the ids requested.
    SetDataComponents {
        /// Component ids in order.
        ids: Vec<u8>,
    },
    /// kGetDataResp: the components in the order set.
    Data {
        /// Values.
        components: Vec<Component>,
    },
    /// kStartCal with its option word.
    StartCal {
        /// Calibration option (e.g. 20 = 2-D).
        option: u32,
    },
    /// Any other frame, kept raw.
    Other {
        /// Frame id.
        id: u8,
        /// Payload.
        payload: Vec<u8>,
    },
}

/// Headings the compasses report, degrees (binary and TCM2 alike).
pub const HEADING_DEG: std::ops::RangeInclusive<f64> = 0.0..=360.0;
/// Pitch range, degrees.
pub const PITCH_DEG: std::ops::RangeInclusive<f64> = -90.0..=90.0;
/// Roll range, degrees.
pub const ROLL_DEG: std::ops::RangeInclusive<f64> = -180.0..=180.0;

/// Interprets a frame's payload.
///
/// # Errors
/// [`HwError::Malformed`] when a known frame's payload has the wrong size or an unknown
/// component id (whose size is therefore unknown), a value is NaN or infinite, or a heading,
/// pitch or roll lies outside [`HEADING_DEG`], [`PITCH_DEG`], [`ROLL_DEG`].
///
/// # Example
/// ```
/// use beobot_hw::pni::{parse_frame, parse_message, PniMessage};
/// let f = parse_frame(&[0x00, 0x0D, 0x02, 0x54, 0x43, 0x4D, 0x35, 0x31, 0x32, 0x30, 0x38, 0xC7, 0x87])?;
/// assert_eq!(parse_message(&f)?, PniMessage::ModInfo { module: "TCM5".into(), revision: "1208".into() });
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn parse_message(f: &PniFrame) -> Result<PniMessage, HwError> {
    let p = &f.payload;
    Ok(match f.id {
        frame_id::GET_MOD_INFO_RESP => {
            if p.len() != 8 {
                return Err(malformed("kModInfoResp payload"));
            }
            PniMessage::ModInfo {
                module: String::from_utf8_lossy(&p[..4]).into_owned(),
                revision: String::from_utf8_lossy(&p[4..]).into_owned(),
            }
        }
        frame_id::SET_DATA_COMPONENTS => {
            let (&n, ids) = p
                .split_first()
                .ok_or(malformed("kSetDataComponents payload"))?;
            if ids.len() != usize::from(n) {
                return Err(malformed("kSetDataComponents count"));
            }
            PniMessage::SetDataComponents { ids: ids.to_vec() }
        }
        frame_id::GET_DATA_RESP => {
            let (&n, mut rest) = p.split_first().ok_or(malformed("kDataResp payload"))?;
            let mut components = Vec::with_capacity(usize::from(n));
            for _ in 0..n {
                let (&id, r) = rest.split_first().ok_or(malformed("kDataResp payload"))?;
                let f32_at = |r: &[u8]| -> Result<f32, HwError> {
                    let v = r
                        .get(..4)
                        .map(|b| f32::from_be_bytes([b[0], b[1], b[2], b[3]]))
                        .ok_or(malformed("kDataResp payload"))?;
                    if !v.is_finite() {
                        return Err(malformed("non-finite component"));
                    }
                    Ok(v)
                };
                let angle = |v: f32, lim: std::ops::RangeInclusive<f64>, what| {
                    if lim.contains(&f64::from(v)) {
                        Ok(v)
                    } else {
                        Err(malformed(what))
                    }
                };
                let (c, used) = match id {
                    8 | 9 => {
                        let b = *r.first().ok_or(malformed("kDataResp payload"))?;
                        if b > 1 {
                            return Err(malformed("boolean component"));
                        }
                        (
                            if id == 8 {
                                Component::Distortion(b == 1)
                            } else {
                                Component::CalStatus(b == 1)
                            },
                            1,
                        )
                    }
                    5 => (
                        Component::HeadingDeg(angle(f32_at(r)?, HEADING_DEG, "heading")?),
                        4,
                    ),
                    7 => (Component::TemperatureC(f32_at(r)?), 4),
                    21..=23 => (Component::AccelG(id - 21, f32_at(r)?), 4),
                    24 => (
                        Component::PitchDeg(angle(f32_at(r)?, PITCH_DEG, "pitch")?),
                        4,
                    ),
                    25 => (Component::RollDeg(angle(f32_at(r)?, ROLL_DEG, "roll")?), 4),
                    27..=29 => (Component::MagMicroTesla(id - 27, f32_at(r)?), 4),
                    _ => return Err(malformed("component id")),
                };
                components.push(c);
                rest = &r[used..];
            }
            if !rest.is_empty() {
                return Err(malformed("kDataResp payload"));
            }
            PniMessage::Data { components }
        }
        frame_id::START_CAL if p.len() == 4 => PniMessage::StartCal {
            option: u32::from_be_bytes([p[0], p[1], p[2], p[3]]),
        },
        id => PniMessage::Other {
            id,
            payload: p.clone(),
        },
    })
}

/// The frame for a message (inverse of [`parse_message`]). Module type and revision shorter
/// than 4 bytes are padded with spaces.
///
/// # Errors
/// [`HwError::OutOfRange`] when a module type or revision is longer than 4 bytes, or a list
/// has more than 255 entries (the count is one byte).
pub fn message_frame(m: &PniMessage) -> Result<PniFrame, HwError> {
    let count = |what, n: usize| {
        u8::try_from(n).map_err(|_| HwError::OutOfRange {
            what,
            value: i64::try_from(n).unwrap_or(i64::MAX),
        })
    };
    let (id, payload) = match m {
        PniMessage::ModInfo { module, revision } => {
            let mut p = module.as_bytes().to_vec();
            let mut r = revision.as_bytes().to_vec();
            for (what, v) in [("module type length", &p), ("revision length", &r)] {
                if v.len() > 4 {
                    return Err(HwError::OutOfRange {
                        what,
                        value: v.len() as i64,
                    });
                }
            }
            p.resize(4, b' ');
            r.resize(4, b' ');
            p.extend(&r);
            (frame_id::GET_MOD_INFO_RESP, p)
        }
        PniMessage::SetDataComponents { ids } => {
            let mut p = vec![count("component count", ids.len())?];
            p.extend(ids);
            (frame_id::SET_DATA_COMPONENTS, p)
        }
        PniMessage::Data { components } => {
            let mut p = vec![count("component count", components.len())?];
            for c in components {
                p.push(c.id());
                match *c {
                    Component::Distortion(b) | Component::CalStatus(b) => p.push(u8::from(b)),
                    Component::HeadingDeg(v)
                    | Component::TemperatureC(v)
                    | Component::AccelG(_, v)
                    | Component::PitchDeg(v)
                    | Component::RollDeg(v)
                    | Component::MagMicroTesla(_, v) => p.extend(v.to_be_bytes()),
                }
            }
            (frame_id::GET_DATA_RESP, p)
        }
        PniMessage::StartCal { option } => (frame_id::START_CAL, option.to_be_bytes().to_vec()),
        PniMessage::Other { id, payload } => (*id, payload.clone()),
    };
    Ok(PniFrame { id, payload })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::{decode_all, decode_chunked};
    use proptest::prelude::*;

    #[test]
    fn manual_crc_examples() {
        // Every verified vector of the doc (§4.1), as complete frames.
        let frames: [&[u8]; 6] = [
            &[0x00, 0x05, 0x01, 0xEF, 0xD4],
            &[0x00, 0x05, 0x04, 0xBF, 0x71],
            &[0x00, 0x09, 0x0A, 0x00, 0x00, 0x00, 0x14, 0x5C, 0xF9],
            &[
                0x00, 0x0D, 0x02, 0x54, 0x43, 0x4D, 0x35, 0x31, 0x32, 0x30, 0x38, 0xC7, 0x87,
            ],
            &[
                0x00, 0x0C, 0x03, 0x06, 0x1B, 0x1C, 0x1D, 0x15, 0x16, 0x17, 0xCB, 0xA6,
            ],
            &[
                0x00, 0x0D, 0x03, 0x07, 0x4D, 0x15, 0x16, 0x17, 0x4A, 0x4B, 0x4C, 0x0D, 0x43,
            ],
        ];
        for f in frames {
            let n = f.len();
            assert_eq!(crc16_xmodem(&f[..n - 2]).to_be_bytes(), f[n - 2..]);
            let p = parse_frame(f).unwrap();
            assert_eq!(encode_frame(p.id, &p.payload).unwrap(), f);
        }
        let set = parse_message(&parse_frame(frames[4]).unwrap()).unwrap();
        assert_eq!(
            set,
            PniMessage::SetDataComponents {
                ids: vec![0x1B, 0x1C, 0x1D, 0x15, 0x16, 0x17]
            }
        );
        assert_eq!(
            parse_message(&parse_frame(frames[2]).unwrap()).unwrap(),
            PniMessage::StartCal { option: 20 }
        );
        let mut bad = frames[3].to_vec();
        bad[5] ^= 1;
        assert!(matches!(
            parse_frame(&bad),
            Err(HwError::BadChecksum { .. })
        ));
    }

    #[test]
    fn manual_data_example() {
        // heading 359.9 and pitch 10.5: payload 02 05 <f32> 18 <f32>
        let mut p = vec![2, 5];
        p.extend(359.9f32.to_be_bytes());
        p.push(0x18);
        p.extend(10.5f32.to_be_bytes());
        let m = parse_message(&PniFrame { id: 5, payload: p }).unwrap();
        assert_eq!(
            m,
            PniMessage::Data {
                components: vec![Component::HeadingDeg(359.9), Component::PitchDeg(10.5)]
            }
        );
    }

    #[test]
    fn nonsense_values_are_malformed() {
        let data = |id: u8, v: f32| {
            let mut p = vec![1, id];
            p.extend(v.to_be_bytes());
            parse_message(&PniFrame { id: 5, payload: p })
        };
        assert!(data(5, 360.0).is_ok());
        for (id, v) in [
            (5, f32::NAN),
            (5, -0.5),
            (5, 1e30),
            (7, f32::INFINITY),
            (24, 90.5),
            (25, -181.0),
            (27, f32::NEG_INFINITY),
        ] {
            assert!(
                matches!(data(id, v), Err(HwError::Malformed { .. })),
                "{id} {v}"
            );
        }
        let word = |body: &str| format!("${body}*{:02X}", crate::nmea::checksum(body.as_bytes()));
        assert!(parse_tcm2(word("C359.9P-90.0R180.0").as_bytes()).is_ok());
        for body in ["C999.0", "C-1.0", "C1.0P91.0", "C1.0R-180.5"] {
            assert!(
                matches!(
                    parse_tcm2(word(body).as_bytes()),
                    Err(HwError::Malformed { .. })
                ),
                "{body}"
            );
        }
    }

    #[test]
    fn unframeable_messages_are_refused() {
        // 256 ids used to be written with a count byte of 0.
        let many = PniMessage::SetDataComponents { ids: vec![5; 256] };
        assert!(matches!(
            message_frame(&many),
            Err(HwError::OutOfRange { .. })
        ));
        let long = PniMessage::ModInfo {
            module: "TCM5000".into(),
            revision: "1".into(),
        };
        assert!(message_frame(&long).is_err());
        let short = PniMessage::ModInfo {
            module: "TCM".into(),
            revision: "1".into(),
        };
        assert_eq!(message_frame(&short).unwrap().payload, b"TCM 1   ");
    }

    #[test]
    fn nmea_text_is_skipped() {
        let text =
            b"$GPGGA,030719.000,3747.0873,S,17518.8938,E,1,08,1.1,59.9,M,23.7,M,,0000*7D\r\n";
        let (m, s) = decode_all(PniFramer::new(), text);
        assert!(m.is_empty());
        assert_eq!(s.skipped_bytes, text.len() as u64);
    }

    #[test]
    fn tcm2_words() {
        let w = Tcm2Reading {
            heading_deg: Some(328.3),
            pitch_deg: Some(-1.2),
            roll_deg: Some(10.0),
            mag_micro_tesla: [Some(12.34), Some(-5.0), Some(40.1)],
            temperature_c: Some(22.3),
            error: Some("001".into()),
        };
        let text = encode_tcm2(&w);
        assert_eq!(parse_tcm2(text.trim_end().as_bytes()).unwrap(), w);
        let mut stream = b"$GPGGA,1*00\r\n".to_vec();
        stream.extend(text.as_bytes());
        let (m, s) = decode_all(Tcm2Framer, &stream);
        assert_eq!((m, s.messages), (vec![w], 1));
        assert!(parse_tcm2(b"$C328.3Q1*00").is_err());
    }

    fn arb_component() -> impl Strategy<Value = Component> {
        prop_oneof![
            (0f32..360.0).prop_map(Component::HeadingDeg),
            (-40f32..85.0).prop_map(Component::TemperatureC),
            any::<bool>().prop_map(Component::Distortion),
            any::<bool>().prop_map(Component::CalStatus),
            (0u8..3, -2f32..2.0).prop_map(|(a, v)| Component::AccelG(a, v)),
            (-90f32..90.0).prop_map(Component::PitchDeg),
            (-180f32..180.0).prop_map(Component::RollDeg),
            (0u8..3, -100f32..100.0).prop_map(|(a, v)| Component::MagMicroTesla(a, v)),
        ]
    }

    fn arb_message() -> impl Strategy<Value = PniMessage> {
        prop_oneof![
            ("[A-Z0-9]{4}", "[0-9]{4}")
                .prop_map(|(module, revision)| PniMessage::ModInfo { module, revision }),
            proptest::collection::vec(1u8..30, 0..10)
                .prop_map(|ids| PniMessage::SetDataComponents { ids }),
            proptest::collection::vec(arb_component(), 0..12)
                .prop_map(|components| PniMessage::Data { components }),
            any::<u32>().prop_map(|option| PniMessage::StartCal { option }),
            (
                prop::sample::select(vec![1u8, 4, 6, 7, 8, 9, 11, 21, 22, 49]),
                proptest::collection::vec(any::<u8>(), 0..40)
            )
                .prop_map(|(id, payload)| PniMessage::Other { id, payload }),
        ]
    }

    proptest! {
        #[test]
        fn round_trip(m in arb_message(), junk in proptest::collection::vec(0x20u8..0x7f, 0..20)) {
            let f = message_frame(&m).unwrap();
            let bytes = encode_frame(f.id, &f.payload).unwrap();
            prop_assert_eq!(parse_message(&parse_frame(&bytes).unwrap()).unwrap(), m.clone());
            let mut stream = junk.clone();
            stream.extend(&bytes);
            let (ms, s) = decode_all(PniFramer::new(), &stream);
            prop_assert_eq!(ms, vec![m]);
            prop_assert_eq!(s.skipped_bytes, junk.len() as u64);
        }

        #[test]
        fn tcm2_round_trip(h in 0u32..3600, t in -400i32..850, p in proptest::option::of(-900i32..900)) {
            let w = Tcm2Reading {
                heading_deg: Some(f64::from(h) / 10.0),
                pitch_deg: p.map(|p| f64::from(p) / 10.0),
                temperature_c: Some(f64::from(t) / 10.0),
                ..Tcm2Reading::default()
            };
            let text = encode_tcm2(&w);
            prop_assert_eq!(parse_tcm2(text.trim_end().as_bytes()).unwrap(), w);
        }

        #[test]
        fn streams_any_bytes_any_chunks(data in proptest::collection::vec(prop_oneof![any::<u8>(), Just(0u8), Just(5), Just(b'$'), Just(b'C')], 0..300), chunk in 1usize..40) {
            let w = decode_all(PniFramer::new(), &data);
            prop_assert_eq!(&w, &decode_chunked(PniFramer::new(), &data, &[chunk, 1]));
            prop_assert_eq!(w.1.message_bytes + w.1.skipped_bytes, data.len() as u64);
            let t = decode_all(Tcm2Framer, &data);
            prop_assert_eq!(&t, &decode_chunked(Tcm2Framer, &data, &[chunk, 3]));
        }
    }
}
