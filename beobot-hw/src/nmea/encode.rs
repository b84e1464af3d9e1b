//! NMEA sentence building (the inverse of parsing, used for simulators and round-trip tests).

use std::fmt::Write;

use super::{
    Body, Checksum, Date, MAX_SENTENCE_LIMIT, MPS_PER_KNOT, Sentence, Talker, UtcTime, checksum,
};
use crate::error::{HwError, malformed};

/// Writes a sentence as text with `$`, `*hh` (when [`Sentence::checksum`] is
/// [`Checksum::Valid`]) and CR LF. Times get 3 decimals, coordinates 6 decimals of minutes,
/// speeds 3 decimals of knots, angles 2 decimals of degrees, DOPs 2 decimals.
///
/// # Example
/// ```
/// use beobot_hw::nmea::{encode_sentence, parse_sentence, Body, Checksum, Sentence, Talker, Zda, UtcTime, Date};
/// let s = Sentence {
///     talker: Talker::Gps,
///     checksum: Checksum::Valid,
///     body: Body::Zda(Zda {
///         time: Some(UtcTime { hour: 1, minute: 2, second: 3.05 }),
///         date: Some(Date { year: 2008, month: 7, day: 6 }),
///         zone_hours: Some(-8),
///         zone_minutes: Some(30),
///     }),
/// };
/// let text = encode_sentence(&s)?;
/// assert_eq!(text, "$GPZDA,010203.050,06,07,2008,-8,30*4E\r\n");
/// assert_eq!(parse_sentence(text.trim_end().as_bytes()).unwrap(), s);
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
///
/// # Errors
/// [`HwError::OutOfRange`] for an `Other` sentence of more than [`MAX_SENTENCE_LIMIT`] fields,
/// [`HwError::Malformed`] when the text written would not parse back as a sentence (NaN or
/// infinite numbers, a talker or type that is not printable ASCII, a value out of its range).
pub fn encode_sentence(s: &Sentence) -> Result<String, HwError> {
    if let Body::Other { fields, .. } = &s.body
        && *fields > MAX_SENTENCE_LIMIT
    {
        return Err(HwError::OutOfRange {
            what: "NMEA field count",
            value: i64::try_from(*fields).unwrap_or(i64::MAX),
        });
    }
    let mut b = String::with_capacity(96);
    let [t0, t1] = s.talker.code();
    if s.talker != Talker::Proprietary {
        b.push(t0);
        b.push(t1);
    } else {
        b.push('P');
    }
    match &s.body {
        Body::Gga(g) => {
            b.push_str("GGA,");
            time(&mut b, g.time);
            b.push(',');
            coord(&mut b, g.lat_deg, 2, 'N', 'S');
            b.push(',');
            coord(&mut b, g.lon_deg, 3, 'E', 'W');
            let _ = write!(
                b,
                ",{},{},{},{},M,{},M,{},{}",
                opt(g.quality),
                opt(g.satellites.map(|s| format!("{s:02}"))),
                opt(g.hdop.map(|v| format!("{v:.2}"))),
                opt(g.altitude_m.map(|v| format!("{v:.2}"))),
                opt(g.geoid_separation_m.map(|v| format!("{v:.2}"))),
                opt(g.dgps_age_s.map(|v| format!("{v:.1}"))),
                opt(g.dgps_station.map(|v| format!("{v:04}"))),
            );
        }
        Body::Rmc(r) => {
            b.push_str("RMC,");
            time(&mut b, r.time);
            b.push(',');
            b.push_str(status(r.valid));
            b.push(',');
            coord(&mut b, r.lat_deg, 2, 'N', 'S');
            b.push(',');
            coord(&mut b, r.lon_deg, 3, 'E', 'W');
            let _ = write!(
                b,
                ",{},{},{},",
                opt(r.speed_mps.map(|v| format!("{:.3}", v / MPS_PER_KNOT))),
                opt(r.course_rad.map(deg)),
                opt(r.date.map(ddmmyy)),
            );
            match r.magnetic_variation_rad {
                Some(v) => {
                    let _ = write!(b, "{},{}", deg(v.abs()), if v < 0.0 { 'W' } else { 'E' });
                }
                None => b.push(','),
            }
            if r.mode.is_some() || r.nav_status.is_some() {
                let _ = write!(b, ",{}", opt(r.mode));
            }
            if let Some(n) = r.nav_status {
                let _ = write!(b, ",{n}");
            }
        }
        Body::Gsa(g) => {
            let _ = write!(b, "GSA,{},{}", opt(g.selection), opt(g.fix_type));
            for i in 0..12 {
                let _ = write!(b, ",{}", opt(g.prns.get(i).map(|p| format!("{p:02}"))));
            }
            let _ = write!(
                b,
                ",{},{},{}",
                opt(g.pdop.map(|v| format!("{v:.2}"))),
                opt(g.hdop.map(|v| format!("{v:.2}"))),
                opt(g.vdop.map(|v| format!("{v:.2}"))),
            );
            if let Some(id) = g.system_id {
                let _ = write!(b, ",{id}");
            }
        }
        Body::Gsv(g) => {
            let _ = write!(
                b,
                "GSV,{},{},{}",
                g.total,
                g.number,
                opt(g.in_view.map(|v| format!("{v:02}")))
            );
            for s in &g.satellites {
                let _ = write!(
                    b,
                    ",{:02},{},{},{}",
                    s.prn,
                    opt(s
                        .elevation_rad
                        .map(|v| format!("{:02}", v.to_degrees().round() as i64))),
                    opt(s
                        .azimuth_rad
                        .map(|v| format!("{:03}", v.to_degrees().round() as i64))),
                    opt(s.snr_db.map(|v| format!("{v:02}"))),
                );
            }
            if let Some(id) = g.signal_id {
                let _ = write!(b, ",{id}");
            }
        }
        Body::Vtg(v) => {
            let _ = write!(
                b,
                "VTG,{},T,{},M,{},N,{},K",
                opt(v.course_true_rad.map(deg)),
                opt(v.course_magnetic_rad.map(deg)),
                opt(v.speed_mps.map(|s| format!("{:.3}", s / MPS_PER_KNOT))),
                opt(v.speed_mps.map(|s| format!("{:.3}", s * 3.6))),
            );
            if let Some(m) = v.mode {
                let _ = write!(b, ",{m}");
            }
        }
        Body::Gll(g) => {
            b.push_str("GLL,");
            coord(&mut b, g.lat_deg, 2, 'N', 'S');
            b.push(',');
            coord(&mut b, g.lon_deg, 3, 'E', 'W');
            b.push(',');
            time(&mut b, g.time);
            let _ = write!(b, ",{}", status(g.valid));
            if let Some(m) = g.mode {
                let _ = write!(b, ",{m}");
            }
        }
        Body::Zda(z) => {
            b.push_str("ZDA,");
            time(&mut b, z.time);
            match z.date {
                Some(d) => {
                    let _ = write!(b, ",{:02},{:02},{:04}", d.day, d.month, d.year);
                }
                None => b.push_str(",,,"),
            }
            let _ = write!(
                b,
                ",{},{}",
                opt(z.zone_hours),
                opt(z.zone_minutes.map(|m| format!("{m:02}")))
            );
        }
        Body::Other { kind, fields } => {
            b.push_str(kind);
            for _ in 0..*fields {
                b.push(',');
            }
        }
    }
    let sum = checksum(b.as_bytes());
    let mut out = String::with_capacity(b.len() + 6);
    out.push('$');
    out.push_str(&b);
    if s.checksum == Checksum::Valid {
        let _ = write!(out, "*{sum:02X}");
    }
    out.push_str("\r\n");
    // Whatever cannot be read back is not a sentence (e.g. `NaN` in a number field).
    if super::parse_sentence(out.trim_end().as_bytes()).is_err() {
        return Err(malformed("sentence not encodable"));
    }
    Ok(out)
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or_else(String::new, |v| v.to_string())
}

fn deg(rad: f64) -> String {
    format!("{:.2}", rad.to_degrees())
}

fn status(v: Option<bool>) -> &'static str {
    match v {
        Some(true) => "A",
        Some(false) => "V",
        None => "",
    }
}

fn ddmmyy(d: Date) -> String {
    format!("{:02}{:02}{:02}", d.day, d.month, d.year % 100)
}

fn time(b: &mut String, t: Option<UtcTime>) {
    if let Some(t) = t {
        let _ = write!(b, "{:02}{:02}{:06.3}", t.hour, t.minute, t.second);
    }
}

fn coord(b: &mut String, v: Option<f64>, deg_digits: usize, pos: char, neg: char) {
    let Some(v) = v else {
        b.push(',');
        return;
    };
    let a = v.abs();
    let mut d = a.trunc() as u32;
    let mut m = format!("{:09.6}", (a - f64::from(d)) * 60.0);
    if m.starts_with("60") {
        d += 1;
        m = "00.000000".to_owned();
    }
    let _ = write!(b, "{d:0deg_digits$}{m},{}", if v < 0.0 { neg } else { pos });
}
