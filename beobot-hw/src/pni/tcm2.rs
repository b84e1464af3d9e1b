//! TCM2 / TCM2.5 / TCM2.6 ASCII output words.

use crate::error::{HwError, malformed};
use crate::nmea::checksum as xor_checksum;
use crate::stream::{Framer, Step};

/// A TCM2 ASCII output word; absent fields are `None`. Units as sent (degrees, µT, °C).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Tcm2Reading {
    /// `C`: compass heading, degrees.
    pub heading_deg: Option<f64>,
    /// `P`: pitch, degrees.
    pub pitch_deg: Option<f64>,
    /// `R`: roll, degrees.
    pub roll_deg: Option<f64>,
    /// `X`, `Y`, `Z`: magnetic field, µT.
    pub mag_micro_tesla: [Option<f64>; 3],
    /// `T`: temperature, °C.
    pub temperature_c: Option<f64>,
    /// `E`: error flags as sent (hex digits, e.g. `001` = magnetic distortion).
    pub error: Option<String>,
}

/// Parses a TCM2 word (`$C328.3T22.3*hh`, without CR LF).
///
/// # Errors
/// [`HwError::BadChecksum`] for a wrong `*hh`, [`HwError::Malformed`] for a missing `$C`
/// start, a missing checksum, unknown field letters, bad numbers, or a heading, pitch or roll
/// outside [`super::HEADING_DEG`], [`super::PITCH_DEG`], [`super::ROLL_DEG`].
///
/// # Example
/// ```
/// let r = beobot_hw::pni::parse_tcm2(b"$C328.3T22.3*2E")?;
/// assert_eq!((r.heading_deg, r.temperature_c), (Some(328.3), Some(22.3)));
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn parse_tcm2(line: &[u8]) -> Result<Tcm2Reading, HwError> {
    let body = line.strip_prefix(b"$").ok_or(malformed("TCM2 start"))?;
    let star = body
        .iter()
        .position(|&b| b == b'*')
        .ok_or(malformed("TCM2 checksum"))?;
    let (body, tail) = (&body[..star], &body[star + 1..]);
    let hex = std::str::from_utf8(tail)
        .ok()
        .filter(|t| t.len() == 2)
        .and_then(|t| u8::from_str_radix(t, 16).ok());
    let received = hex.ok_or(malformed("TCM2 checksum"))?;
    let computed = xor_checksum(body);
    if computed != received {
        return Err(HwError::BadChecksum {
            computed: computed.into(),
            received: received.into(),
        });
    }
    if body.first() != Some(&b'C') {
        return Err(malformed("TCM2 start"));
    }
    let mut r = Tcm2Reading::default();
    let mut i = 0;
    while i < body.len() {
        let letter = body[i];
        let end = body[i + 1..]
            .iter()
            .position(u8::is_ascii_uppercase)
            .map_or(body.len(), |p| p + i + 1);
        let field = &body[i + 1..end];
        if letter == b'E' {
            r.error = Some(String::from_utf8_lossy(field).into_owned());
        } else {
            let v = crate::nmea::parse_decimal(field).ok_or(malformed("TCM2 number"))?;
            let angle = |lim: &std::ops::RangeInclusive<f64>, what| {
                if lim.contains(&v) {
                    Ok(Some(v))
                } else {
                    Err(malformed(what))
                }
            };
            match letter {
                b'C' => r.heading_deg = angle(&super::HEADING_DEG, "TCM2 heading")?,
                b'P' => r.pitch_deg = angle(&super::PITCH_DEG, "TCM2 pitch")?,
                b'R' => r.roll_deg = angle(&super::ROLL_DEG, "TCM2 roll")?,
                b'X' => r.mag_micro_tesla[0] = Some(v),
                b'Y' => r.mag_micro_tesla[1] = Some(v),
                b'Z' => r.mag_micro_tesla[2] = Some(v),
                b'T' => r.temperature_c = Some(v),
                _ => return Err(malformed("TCM2 field letter")),
            }
        }
        i = end;
    }
    Ok(r)
}

/// Writes a TCM2 word with checksum and CR LF (heading, pitch, roll, temperature with one
/// decimal, field with two).
#[must_use]
pub fn encode_tcm2(r: &Tcm2Reading) -> String {
    let mut b = String::new();
    let mut put = |c: char, v: Option<f64>, d: usize| {
        if let Some(v) = v {
            b.push_str(&format!("{c}{v:.d$}"));
        }
    };
    put('C', Some(r.heading_deg.unwrap_or(0.0)), 1);
    put('P', r.pitch_deg, 1);
    put('R', r.roll_deg, 1);
    put('X', r.mag_micro_tesla[0], 2);
    put('Y', r.mag_micro_tesla[1], 2);
    put('Z', r.mag_micro_tesla[2], 2);
    put('T', r.temperature_c, 1);
    if let Some(e) = &r.error {
        b.push('E');
        b.push_str(e);
    }
    let sum = xor_checksum(b.as_bytes());
    format!("${b}*{sum:02X}\r\n")
}

/// Stream framer for TCM2 ASCII words: `$C` … `*hh` then CR/LF; other bytes are skipped.
#[derive(Debug, Clone, Copy, Default)]
pub struct Tcm2Framer;

impl Framer for Tcm2Framer {
    type Message = Tcm2Reading;

    fn step(&mut self, buf: &[u8], eof: bool) -> Step<Tcm2Reading> {
        if buf[0] != b'$' {
            return Step::Skip(buf.iter().position(|&b| b == b'$').unwrap_or(buf.len()));
        }
        let Some(end) = buf[1..buf.len().min(128)]
            .iter()
            .position(|&b| !(0x20..0x7f).contains(&b) || b == b'$')
        else {
            if buf.len() >= 128 {
                return Step::Malformed(1);
            }
            return if eof {
                Step::Truncated(buf.len())
            } else {
                Step::NeedMore
            };
        };
        let end = end + 1;
        if buf.get(1) != Some(&b'C') {
            return Step::Skip(end); // an NMEA sentence or junk, not a TCM2 word
        }
        let n = if buf[end] == b'\r' && buf.get(end + 1) == Some(&b'\n') {
            end + 2
        } else {
            end + 1
        };
        if buf[end] == b'\r' && buf.len() == end + 1 && !eof {
            return Step::NeedMore;
        }
        let n = if buf[end] == b'$' { end } else { n };
        match parse_tcm2(&buf[..end]) {
            Ok(r) => Step::Message(r, n),
            Err(HwError::BadChecksum { .. }) => Step::BadChecksum(n),
            Err(_) if buf[end] == b'$' => Step::Truncated(n),
            Err(_) => Step::Malformed(n),
        }
    }
}
