//! NMEA 0183 sentences (GPS receivers such as the US GlobalSat units of Beobot 2.0, Table 2.1).
//!
//! Framing: `$` + comma-separated fields + optional `*hh` XOR checksum + CR LF. The checksum is
//! the XOR of every byte strictly between `$` and `*`; a sentence without one is accepted as
//! [`Checksum::Missing`], a wrong one is rejected, `*` followed by anything but two hex digits
//! is malformed. The type (GGA, RMC, ...) is parsed independently of the talker (GP, GN, GL,
//! GA, GB/BD, ...). Coordinates are split at the decimal point: the two digits left of it are
//! whole minutes, everything before them degrees, so 4 to 8 decimals all work.
//!
//! Units: latitude/longitude in decimal degrees (WGS-84, north and east positive), speeds in
//! m/s, angles (course, magnetic variation, satellite elevation/azimuth) in radians, altitudes
//! in meters, SNR in dB-Hz, time as UTC hour/minute/second.
//!
//! ```
//! use beobot_hw::nmea::{Body, Checksum, NmeaFramer, parse_sentence};
//! use beobot_hw::stream::decode_all;
//!
//! let line = b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47";
//! let s = parse_sentence(line)?;
//! assert_eq!(s.checksum, Checksum::Valid);
//! let Body::Gga(fix) = s.body else { panic!("a GGA sentence") };
//! assert!((fix.lat_deg.unwrap() - (48.0 + 7.038 / 60.0)).abs() < 1e-9);
//! assert_eq!(fix.satellites, Some(8));
//!
//! // A byte stream: garbage between sentences is skipped and counted.
//! let mut bytes = b"noise".to_vec();
//! bytes.extend_from_slice(line);
//! bytes.extend_from_slice(b"\r\n");
//! let (sentences, stats) = decode_all(NmeaFramer::default(), &bytes);
//! assert_eq!(sentences.len(), 1);
//! assert_eq!(stats.skipped_bytes, 5);
//! # Ok::<(), beobot_hw::HwError>(())
//! ```

mod encode;
mod parse;

pub use encode::encode_sentence;
pub use parse::{checksum, parse_sentence};

/// A decimal number `[-+]ddd[.ddd]` (up to 15 significant digits), correctly rounded.
#[must_use]
pub fn parse_decimal(field: &[u8]) -> Option<f64> {
    parse::decimal(field)
}

use crate::error::HwError;
use crate::stream::{Framer, Step};

/// Meters per second in one knot (1852 m / 3600 s).
pub const MPS_PER_KNOT: f64 = 1852.0 / 3600.0;

/// Who sent the sentence (the two-letter talker id).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Talker {
    /// `GP`: GPS.
    Gps,
    /// `GL`: GLONASS.
    Glonass,
    /// `GN`: combined GNSS.
    Gnss,
    /// `GA`: Galileo.
    Galileo,
    /// `GB` or `BD`: BeiDou.
    Beidou,
    /// `GQ` or `QZ`: QZSS.
    Qzss,
    /// `HC`: magnetic compass (e.g. a PNI TCM2 in NMEA mode).
    Compass,
    /// `P...`: a proprietary sentence (the type holds the rest of the tag).
    Proprietary,
    /// Any other two-character talker.
    Other(char, char),
}

impl Talker {
    fn from_bytes(a: u8, b: u8) -> Self {
        match (a, b) {
            (b'G', b'P') => Self::Gps,
            (b'G', b'L') => Self::Glonass,
            (b'G', b'N') => Self::Gnss,
            (b'G', b'A') => Self::Galileo,
            (b'G', b'B') | (b'B', b'D') => Self::Beidou,
            (b'G', b'Q') | (b'Q', b'Z') => Self::Qzss,
            (b'H', b'C') => Self::Compass,
            _ => Self::Other(a as char, b as char),
        }
    }

    /// The two-letter id written by [`encode_sentence`] (`BD`/`QZ` are written as `GB`/`GQ`).
    #[must_use]
    pub fn code(self) -> [char; 2] {
        match self {
            Self::Gps => ['G', 'P'],
            Self::Glonass => ['G', 'L'],
            Self::Gnss => ['G', 'N'],
            Self::Galileo => ['G', 'A'],
            Self::Beidou => ['G', 'B'],
            Self::Qzss => ['G', 'Q'],
            Self::Compass => ['H', 'C'],
            Self::Proprietary => ['P', ' '],
            Self::Other(a, b) => [a, b],
        }
    }
}

/// Whether the sentence carried a checksum (a wrong one is never returned as a sentence).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Checksum {
    /// `*hh` present and correct.
    Valid,
    /// No `*hh`: the sentence is unchecked.
    Missing,
}

/// UTC time of day.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct UtcTime {
    /// Hour 0..23.
    pub hour: u8,
    /// Minute 0..59.
    pub minute: u8,
    /// Second 0..<61 (leap second allowed), with the fraction the receiver sent.
    pub second: f64,
}

impl UtcTime {
    /// Seconds since midnight.
    #[must_use]
    pub fn seconds_of_day(&self) -> f64 {
        f64::from(self.hour) * 3600.0 + f64::from(self.minute) * 60.0 + self.second
    }
}

/// A calendar date (RMC `ddmmyy`, years 80..99 → 19xx, 00..79 → 20xx).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Date {
    /// Full year.
    pub year: u16,
    /// Month 1..12.
    pub month: u8,
    /// Day 1..31.
    pub day: u8,
}

/// GGA: time, position and fix data.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gga {
    /// UTC of the fix.
    pub time: Option<UtcTime>,
    /// Latitude, degrees (north positive).
    pub lat_deg: Option<f64>,
    /// Longitude, degrees (east positive).
    pub lon_deg: Option<f64>,
    /// Fix quality: 0 none, 1 GPS, 2 DGPS, 3 PPS, 4 RTK, 5 float RTK, 6 dead reckoning,
    /// 7 manual, 8 simulation.
    pub quality: Option<u8>,
    /// Satellites used.
    pub satellites: Option<u8>,
    /// Horizontal dilution of precision.
    pub hdop: Option<f32>,
    /// Altitude above mean sea level, meters.
    pub altitude_m: Option<f64>,
    /// Geoid separation, meters.
    pub geoid_separation_m: Option<f64>,
    /// Age of the DGPS correction, seconds.
    pub dgps_age_s: Option<f32>,
    /// DGPS station id.
    pub dgps_station: Option<u16>,
}

/// RMC: recommended minimum data (11, 12 or 13 fields: pre-2.3, 2.3 mode, 4.1 nav status).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Rmc {
    /// UTC of the fix.
    pub time: Option<UtcTime>,
    /// Status `A` (true) or `V` warning (false); `None` when empty.
    pub valid: Option<bool>,
    /// Latitude, degrees.
    pub lat_deg: Option<f64>,
    /// Longitude, degrees.
    pub lon_deg: Option<f64>,
    /// Speed over ground, m/s.
    pub speed_mps: Option<f64>,
    /// Course over ground (true), radians.
    pub course_rad: Option<f64>,
    /// Date.
    pub date: Option<Date>,
    /// Magnetic variation, radians (east positive).
    pub magnetic_variation_rad: Option<f64>,
    /// FAA mode indicator (NMEA 2.3+): A, D, E, F, M, N, P, R, S.
    pub mode: Option<char>,
    /// Navigational status (NMEA 4.1+).
    pub nav_status: Option<char>,
}

/// GSA: DOP and active satellites.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gsa {
    /// Selection mode `M` manual or `A` automatic.
    pub selection: Option<char>,
    /// Fix type: 1 none, 2 2-D, 3 3-D.
    pub fix_type: Option<u8>,
    /// PRNs of the satellites used (empty slots dropped, order kept).
    pub prns: Vec<u16>,
    /// Position DOP.
    pub pdop: Option<f32>,
    /// Horizontal DOP.
    pub hdop: Option<f32>,
    /// Vertical DOP.
    pub vdop: Option<f32>,
    /// GNSS system id (NMEA 4.11).
    pub system_id: Option<u8>,
}

/// One satellite of a GSV sentence.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SatInView {
    /// Satellite PRN.
    pub prn: u16,
    /// Elevation, radians.
    pub elevation_rad: Option<f64>,
    /// Azimuth (true), radians.
    pub azimuth_rad: Option<f64>,
    /// Signal to noise ratio, dB-Hz (`None` when not tracked).
    pub snr_db: Option<u8>,
}

/// GSV: satellites in view (one of several sentences).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gsv {
    /// Number of GSV sentences in this group.
    pub total: u8,
    /// This sentence's number, 1-based.
    pub number: u8,
    /// Satellites in view.
    pub in_view: Option<u16>,
    /// Up to four satellites.
    pub satellites: Vec<SatInView>,
    /// Signal id (NMEA 4.11), when the field count says one is present.
    pub signal_id: Option<u8>,
}

/// VTG: course and speed over ground (new form with unit letters, or the old 4-field form).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Vtg {
    /// Course (true), radians.
    pub course_true_rad: Option<f64>,
    /// Course (magnetic), radians.
    pub course_magnetic_rad: Option<f64>,
    /// Speed, m/s (from the knots field, else from km/h).
    pub speed_mps: Option<f64>,
    /// FAA mode indicator.
    pub mode: Option<char>,
}

/// GLL: geographic position.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gll {
    /// Latitude, degrees.
    pub lat_deg: Option<f64>,
    /// Longitude, degrees.
    pub lon_deg: Option<f64>,
    /// UTC of the position.
    pub time: Option<UtcTime>,
    /// Status `A` (true) / `V` (false).
    pub valid: Option<bool>,
    /// FAA mode indicator.
    pub mode: Option<char>,
}

/// ZDA: time and date.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Zda {
    /// UTC time.
    pub time: Option<UtcTime>,
    /// Date (`None` when any of day/month/year is empty).
    pub date: Option<Date>,
    /// Local zone hours (−13..13).
    pub zone_hours: Option<i8>,
    /// Local zone minutes.
    pub zone_minutes: Option<u8>,
}

/// The decoded content of a sentence.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "type", rename_all = "UPPERCASE"))]
pub enum Body {
    /// Fix data.
    Gga(Gga),
    /// Recommended minimum.
    Rmc(Rmc),
    /// DOP and active satellites.
    Gsa(Gsa),
    /// Satellites in view.
    Gsv(Gsv),
    /// Course and speed.
    Vtg(Vtg),
    /// Geographic position.
    Gll(Gll),
    /// Time and date.
    Zda(Zda),
    /// A well-formed sentence of a type this codec does not decode (kept, not dropped).
    Other {
        /// The type part of the tag (e.g. `TXT`, `MGNST` for `$PMGNST`).
        kind: String,
        /// Number of data fields.
        fields: usize,
    },
}

/// A checked NMEA sentence.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Sentence {
    /// The talker.
    pub talker: Talker,
    /// Whether a checksum was present.
    pub checksum: Checksum,
    /// The content.
    pub body: Body,
}

/// Largest [`NmeaFramer`] sentence limit accepted by [`NmeaFramer::with_max_len`], bytes.
pub const MAX_SENTENCE_LIMIT: usize = 4096;

/// Stream framer for NMEA (see [`crate::stream`]).
///
/// Resynchronises on `$`; a sentence ends at CR/LF, or at the next `$` or a non-printable byte
/// (then it must end with a checksum, else it is counted as truncated). A candidate longer than
/// [`max_len`](Self::max_len) bytes without an end is dropped as malformed (its `$` only; the
/// rest is skipped up to the next `$`). Each step examines at most `max_len` bytes, and bytes
/// after a rejected `$` are skipped in one step, so decoding is linear in the input.
#[derive(Debug, Clone, Copy)]
pub struct NmeaFramer {
    max_len: usize,
}

impl Default for NmeaFramer {
    /// A 256-byte limit (the standard says 82; real receivers exceed it).
    fn default() -> Self {
        Self { max_len: 256 }
    }
}

impl NmeaFramer {
    /// A framer accepting sentences of up to `max_len` bytes.
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] unless `8 <= max_len <= MAX_SENTENCE_LIMIT`.
    pub fn with_max_len(max_len: usize) -> Result<Self, HwError> {
        if !(8..=MAX_SENTENCE_LIMIT).contains(&max_len) {
            return Err(HwError::OutOfRange {
                what: "NMEA max sentence length",
                value: i64::try_from(max_len).unwrap_or(i64::MAX),
            });
        }
        Ok(Self { max_len })
    }

    /// Longest sentence accepted, bytes.
    #[must_use]
    pub fn max_len(&self) -> usize {
        self.max_len
    }
}

impl Framer for NmeaFramer {
    type Message = Sentence;

    fn step(&mut self, buf: &[u8], eof: bool) -> Step<Sentence> {
        if buf[0] != b'$' {
            let n = buf.iter().position(|&b| b == b'$').unwrap_or(buf.len());
            return Step::Skip(n);
        }
        let lim = buf.len().min(self.max_len);
        let sc = parse::scan_line(buf, lim);
        let Some(end) = sc.end else {
            if buf.len() >= self.max_len {
                return Step::Malformed(1);
            }
            return if eof {
                Step::Truncated(buf.len())
            } else {
                Step::NeedMore
            };
        };
        let term = buf[end];
        let line_end = term == b'\r' || term == b'\n';
        let consumed = if term == b'\r' {
            match buf.get(end + 1) {
                Some(b'\n') => end + 2,
                Some(_) => end + 1,
                None if eof => end + 1,
                None => return Step::NeedMore,
            }
        } else if line_end {
            end + 1
        } else {
            end // the `$` or junk byte is left for the next step
        };
        let line = &buf[..end];
        if !line_end && !parse::has_star(&sc) {
            return Step::Truncated(consumed);
        }
        match parse::parse_scanned(line, &sc) {
            Ok(s) => Step::Message(s, consumed),
            Err(crate::HwError::BadChecksum { .. }) => Step::BadChecksum(consumed),
            Err(_) if !line_end => Step::Truncated(consumed),
            Err(_) => Step::Malformed(consumed),
        }
    }
}

#[cfg(test)]
mod tests;
