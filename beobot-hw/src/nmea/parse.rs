//! NMEA sentence parsing (one line, no terminator).

use super::{
    Body, Checksum, Date, Gga, Gll, Gsa, Gsv, MPS_PER_KNOT, Rmc, SatInView, Sentence, Talker,
    UtcTime, Vtg, Zda,
};
use crate::error::{HwError, malformed};

const MAX_FIELDS: usize = 48;

/// XOR of the bytes between `$` and `*` (pass exactly those bytes).
///
/// # Example
/// ```
/// // $GPGSA,A,1,,,,,,,,,,,,,,,*1E
/// assert_eq!(beobot_hw::nmea::checksum(b"GPGSA,A,1,,,,,,,,,,,,,,,"), 0x1E);
/// ```
#[must_use]
pub fn checksum(body: &[u8]) -> u8 {
    body.iter().fold(0, |a, &b| a ^ b)
}

fn hex(b: u8) -> Option<u8> {
    match b {
        b'0'..=b'9' => Some(b - b'0'),
        b'A'..=b'F' => Some(b - b'A' + 10),
        b'a'..=b'f' => Some(b - b'a' + 10),
        _ => None,
    }
}

/// Parses one sentence: `$`, the fields, an optional `*hh`, no CR/LF.
///
/// # Errors
/// [`HwError::BadChecksum`] when `*hh` does not match, [`HwError::Malformed`] for a line that is
/// not a sentence or whose fields are not in the format of its type (e.g. a 3-digit checksum,
/// letters in a number, a latitude over 90°).
///
/// # Example
/// ```
/// use beobot_hw::nmea::{parse_sentence, Body, Talker};
/// let s = parse_sentence(b"$GPGGA,030719.000,3747.0873,S,17518.8938,E,1,08,1.1,59.9,M,23.7,M,,0000*7D")?;
/// assert_eq!(s.talker, Talker::Gps);
/// let Body::Gga(g) = s.body else { panic!() };
/// assert!((g.lat_deg.unwrap() + 37.7847883).abs() < 1e-7);
/// assert!((g.lon_deg.unwrap() - 175.3148967).abs() < 1e-7);
/// assert_eq!(g.satellites, Some(8));
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn parse_sentence(line: &[u8]) -> Result<Sentence, HwError> {
    if line.first() != Some(&b'$') {
        return Err(malformed("start of sentence"));
    }
    let sc = scan_line(line, line.len());
    if sc.end.is_some() {
        return Err(malformed("character in sentence"));
    }
    parse_scanned(line, &sc)
}

/// One pass over a candidate sentence: where it ends, where `*` is, the XOR up to it and the
/// comma positions, so framing, checksum and field splitting read each byte once.
#[derive(Debug)]
pub(super) struct Scanned {
    /// Index of the first byte that ends the sentence (CR, LF, `$`, non-printable), if seen.
    pub(super) end: Option<usize>,
    star: Option<usize>,
    xor: u8,
    commas: [u16; MAX_FIELDS],
    ncommas: usize,
}

/// Byte classes for [`scan_line`]: 0 plain, 1 comma, 2 star, 3 end of sentence.
const CLASS: [u8; 256] = {
    let mut t = [3u8; 256];
    let mut b = 0x20;
    while b < 0x7f {
        t[b] = 0;
        b += 1;
    }
    t[b',' as usize] = 1;
    t[b'*' as usize] = 2;
    t[b'$' as usize] = 3;
    t
};

/// Scans `buf[1..lim]` (`buf[0]` is `$`). One table lookup per byte; the common case (a
/// plain field character) takes a single predictable branch.
pub(super) fn scan_line(buf: &[u8], lim: usize) -> Scanned {
    // Locals, not struct fields, in the loop: a read-modify-write of a stack field per byte
    // would chain every iteration through memory.
    let mut commas = [0u16; MAX_FIELDS];
    let (mut xor, mut ncommas, mut star, mut end) = (0u8, 0usize, None, None);
    let bytes = &buf[..lim];
    let mut i = 1;
    while i < bytes.len() {
        let b = bytes[i];
        match CLASS[usize::from(b)] {
            0 => xor ^= b,
            1 => {
                xor ^= b;
                if ncommas < MAX_FIELDS {
                    commas[ncommas] = i as u16;
                }
                ncommas += 1;
            }
            2 => {
                star = Some(i);
                i += 1;
                break;
            }
            _ => {
                end = Some(i);
                break;
            }
        }
        i += 1;
    }
    if end.is_none() {
        // After the star only the end matters.
        end = bytes[i.min(bytes.len())..]
            .iter()
            .position(|&b| CLASS[usize::from(b)] == 3)
            .map(|p| p + i);
    }
    Scanned {
        end,
        star,
        xor,
        commas,
        ncommas,
    }
}

/// Checks and parses `line` (`$` through the last byte before the terminator) using its scan.
pub(super) fn parse_scanned(line: &[u8], sc: &Scanned) -> Result<Sentence, HwError> {
    let (body_end, checksum_state) = match sc.star {
        Some(star) => {
            let [h, l] = &line[star + 1..] else {
                return Err(malformed("checksum field"));
            };
            let (Some(h), Some(l)) = (hex(*h), hex(*l)) else {
                return Err(malformed("checksum field"));
            };
            let received = h << 4 | l;
            if sc.xor != received {
                return Err(HwError::BadChecksum {
                    computed: sc.xor.into(),
                    received: received.into(),
                });
            }
            (star, Checksum::Valid)
        }
        None => (line.len(), Checksum::Missing),
    };
    if sc.ncommas >= MAX_FIELDS {
        return Err(malformed("field count"));
    }
    let mut f: [&[u8]; MAX_FIELDS] = [&[]; MAX_FIELDS];
    let mut from = 1;
    for (k, &c) in sc.commas[..sc.ncommas].iter().enumerate() {
        f[k] = &line[from..usize::from(c)];
        from = usize::from(c) + 1;
    }
    f[sc.ncommas] = &line[from..body_end];
    let n = sc.ncommas + 1;
    let tag = f[0];
    let (talker, kind) = if tag.first() == Some(&b'P') && tag.len() >= 2 {
        (Talker::Proprietary, &tag[1..])
    } else if tag.len() >= 3 && tag.iter().all(u8::is_ascii_alphanumeric) {
        (Talker::from_bytes(tag[0], tag[1]), &tag[2..])
    } else {
        return Err(malformed("tag"));
    };
    let d = Fields(&f[1..n]);
    let body = match (talker, kind) {
        (Talker::Proprietary, _) => other(kind, d.len())?,
        (_, b"GGA") => Body::Gga(gga(&d)?),
        (_, b"RMC") => Body::Rmc(rmc(&d)?),
        (_, b"GSA") => Body::Gsa(gsa(&d)?),
        (_, b"GSV") => Body::Gsv(gsv(&d)?),
        (_, b"VTG") => Body::Vtg(vtg(&d)?),
        (_, b"GLL") => Body::Gll(gll(&d)?),
        (_, b"ZDA") => Body::Zda(zda(&d)?),
        _ => other(kind, d.len())?,
    };
    Ok(Sentence {
        talker,
        checksum: checksum_state,
        body,
    })
}

fn other(kind: &[u8], fields: usize) -> Result<Body, HwError> {
    let kind = std::str::from_utf8(kind).map_err(|_| malformed("tag"))?;
    Ok(Body::Other {
        kind: kind.to_owned(),
        fields,
    })
}

/// The data fields of a sentence; a missing trailing field reads as empty.
struct Fields<'a>(&'a [&'a [u8]]);

impl Fields<'_> {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn get(&self, i: usize) -> &[u8] {
        self.0.get(i).copied().unwrap_or(&[])
    }
    fn need(&self, n: usize) -> Result<(), HwError> {
        if self.len() < n {
            Err(malformed("field count"))
        } else {
            Ok(())
        }
    }
}

/// Unsigned decimal integer (digits only), at most 9 digits.
fn uint(f: &[u8]) -> Option<u32> {
    if f.is_empty() || f.len() > 9 {
        return None;
    }
    let mut v = 0u32;
    for &b in f {
        if !b.is_ascii_digit() {
            return None;
        }
        v = v * 10 + u32::from(b - b'0');
    }
    Some(v)
}

fn opt_uint<T: TryFrom<u32>>(f: &[u8], what: &'static str) -> Result<Option<T>, HwError> {
    if f.is_empty() {
        return Ok(None);
    }
    let v = uint(f).ok_or(malformed(what))?;
    T::try_from(v).map(Some).map_err(|_| malformed(what))
}

const POW10: [f64; 16] = [
    1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

/// Decimal number `[-+]ddd[.ddd]`: mantissa and decimal exponent are exact, so the one
/// division gives the correctly rounded f64 (up to 15 significant digits).
pub(super) fn decimal(f: &[u8]) -> Option<f64> {
    let (neg, digits) = match f.first()? {
        b'-' => (true, &f[1..]),
        b'+' => (false, &f[1..]),
        _ => (false, f),
    };
    let mut mant = 0u64;
    let mut ndig = 0usize;
    let mut frac = None::<usize>;
    for (i, &b) in digits.iter().enumerate() {
        match b {
            b'0'..=b'9' => {
                // Stop before the mantissa can overflow (found by the `nmea` fuzz target).
                if ndig == 15 {
                    return None;
                }
                mant = mant * 10 + u64::from(b - b'0');
                ndig += 1;
            }
            b'.' if frac.is_none() => frac = Some(i + 1),
            _ => return None,
        }
    }
    let scale = frac.map_or(0, |p| digits.len() - p);
    if ndig == 0 {
        return None;
    }
    let v = mant as f64 / POW10[scale];
    Some(if neg { -v } else { v })
}

fn opt_dec(f: &[u8], what: &'static str) -> Result<Option<f64>, HwError> {
    if f.is_empty() {
        Ok(None)
    } else {
        decimal(f).map(Some).ok_or(malformed(what))
    }
}

fn opt_f32(f: &[u8], what: &'static str) -> Result<Option<f32>, HwError> {
    Ok(opt_dec(f, what)?.map(|v| v as f32))
}

fn opt_char(f: &[u8], what: &'static str) -> Result<Option<char>, HwError> {
    match f {
        [] => Ok(None),
        [c] if c.is_ascii_alphanumeric() => Ok(Some(*c as char)),
        _ => Err(malformed(what)),
    }
}

fn opt_status(f: &[u8]) -> Result<Option<bool>, HwError> {
    match f {
        [] => Ok(None),
        b"A" => Ok(Some(true)),
        b"V" => Ok(Some(false)),
        _ => Err(malformed("status")),
    }
}

fn opt_deg_as_rad(f: &[u8], what: &'static str) -> Result<Option<f64>, HwError> {
    Ok(opt_dec(f, what)?.map(f64::to_radians))
}

/// `hhmmss[.sss]`.
fn opt_time(f: &[u8]) -> Result<Option<UtcTime>, HwError> {
    if f.is_empty() {
        return Ok(None);
    }
    if f.len() < 6 || !f[..6].iter().all(u8::is_ascii_digit) || (f.len() > 6 && f[6] != b'.') {
        return Err(malformed("time"));
    }
    let d2 = |i: usize| (f[i] - b'0') * 10 + (f[i + 1] - b'0');
    let (hour, minute) = (d2(0), d2(2));
    let second = decimal(&f[4..]).ok_or(malformed("time"))?;
    if hour > 23 || minute > 59 || second >= 61.0 {
        return Err(malformed("time"));
    }
    Ok(Some(UtcTime {
        hour,
        minute,
        second,
    }))
}

/// `ddmmyy`.
fn opt_date(f: &[u8]) -> Result<Option<Date>, HwError> {
    if f.is_empty() {
        return Ok(None);
    }
    if f.len() != 6 || !f.iter().all(u8::is_ascii_digit) {
        return Err(malformed("date"));
    }
    let d2 = |i: usize| (f[i] - b'0') * 10 + (f[i + 1] - b'0');
    let (day, month, yy) = (d2(0), d2(2), d2(4));
    let year = if yy >= 80 { 1900 } else { 2000 } + u16::from(yy);
    checked_date(year, month, day).map(Some)
}

fn checked_date(year: u16, month: u8, day: u8) -> Result<Date, HwError> {
    if !(1..=12).contains(&month) || !(1..=31).contains(&day) {
        return Err(malformed("date"));
    }
    Ok(Date { year, month, day })
}

/// `(d)ddmm.mmmm` + hemisphere: the two digits left of the decimal point are whole minutes.
fn opt_coord(value: &[u8], hemi: &[u8], max_deg: f64) -> Result<Option<f64>, HwError> {
    if value.is_empty() && hemi.is_empty() {
        return Ok(None);
    }
    let sign = match hemi {
        b"N" | b"E" => 1.0,
        b"S" | b"W" => -1.0,
        _ => return Err(malformed("hemisphere")),
    };
    let point = value.iter().position(|&b| b == b'.').unwrap_or(value.len());
    if point < 3 {
        return Err(malformed("coordinate"));
    }
    let deg = uint(&value[..point - 2]).ok_or(malformed("coordinate"))?;
    let min = decimal(&value[point - 2..]).ok_or(malformed("coordinate"))?;
    let v = f64::from(deg) + min / 60.0;
    if min >= 60.0 || v > max_deg {
        return Err(malformed("coordinate"));
    }
    Ok(Some(sign * v))
}

fn gga(d: &Fields<'_>) -> Result<Gga, HwError> {
    d.need(9)?;
    Ok(Gga {
        time: opt_time(d.get(0))?,
        lat_deg: opt_coord(d.get(1), d.get(2), 90.0)?,
        lon_deg: opt_coord(d.get(3), d.get(4), 180.0)?,
        quality: opt_uint(d.get(5), "fix quality")?,
        satellites: opt_uint(d.get(6), "satellite count")?,
        hdop: opt_f32(d.get(7), "HDOP")?,
        altitude_m: opt_dec(d.get(8), "altitude")?,
        geoid_separation_m: opt_dec(d.get(10), "geoid separation")?,
        dgps_age_s: opt_f32(d.get(12), "DGPS age")?,
        dgps_station: opt_uint(d.get(13), "DGPS station")?,
    })
}

fn rmc(d: &Fields<'_>) -> Result<Rmc, HwError> {
    d.need(9)?;
    let magvar = opt_deg_as_rad(d.get(9), "magnetic variation")?;
    let magnetic_variation_rad = match (magvar, d.get(10)) {
        (None, _) => None,
        (Some(v), b"E" | b"") => Some(v),
        (Some(v), b"W") => Some(-v),
        _ => return Err(malformed("magnetic variation")),
    };
    Ok(Rmc {
        time: opt_time(d.get(0))?,
        valid: opt_status(d.get(1))?,
        lat_deg: opt_coord(d.get(2), d.get(3), 90.0)?,
        lon_deg: opt_coord(d.get(4), d.get(5), 180.0)?,
        speed_mps: opt_dec(d.get(6), "speed")?.map(|k| k * MPS_PER_KNOT),
        course_rad: opt_deg_as_rad(d.get(7), "course")?,
        date: opt_date(d.get(8))?,
        magnetic_variation_rad,
        mode: opt_char(d.get(11), "mode")?,
        nav_status: opt_char(d.get(12), "nav status")?,
    })
}

fn gsa(d: &Fields<'_>) -> Result<Gsa, HwError> {
    d.need(17)?;
    let mut prns = Vec::new();
    for i in 2..14 {
        if let Some(p) = opt_uint(d.get(i), "PRN")? {
            prns.push(p);
        }
    }
    Ok(Gsa {
        selection: opt_char(d.get(0), "selection mode")?,
        fix_type: opt_uint(d.get(1), "fix type")?,
        prns,
        pdop: opt_f32(d.get(14), "PDOP")?,
        hdop: opt_f32(d.get(15), "HDOP")?,
        vdop: opt_f32(d.get(16), "VDOP")?,
        system_id: opt_uint(d.get(17), "system id")?,
    })
}

fn gsv(d: &Fields<'_>) -> Result<Gsv, HwError> {
    d.need(3)?;
    let groups = (d.len() - 3) / 4;
    let extra = (d.len() - 3) % 4;
    if groups > 4 || extra > 1 {
        return Err(malformed("GSV field count"));
    }
    let total = opt_uint(d.get(0), "sentence count")?.ok_or(malformed("sentence count"))?;
    let number = opt_uint(d.get(1), "sentence number")?.ok_or(malformed("sentence number"))?;
    if number == 0 || number > total {
        return Err(malformed("sentence number"));
    }
    let mut satellites = Vec::with_capacity(groups);
    for g in 0..groups {
        let b = 3 + 4 * g;
        let Some(prn) = opt_uint(d.get(b), "PRN")? else {
            continue; // an all-empty slot
        };
        let elevation: Option<u8> = opt_uint(d.get(b + 1), "elevation")?;
        let azimuth: Option<u16> = opt_uint(d.get(b + 2), "azimuth")?;
        if elevation.is_some_and(|e| e > 90) || azimuth.is_some_and(|a| a > 360) {
            return Err(malformed("elevation/azimuth"));
        }
        satellites.push(SatInView {
            prn,
            elevation_rad: elevation.map(|e| f64::from(e).to_radians()),
            azimuth_rad: azimuth.map(|a| f64::from(a).to_radians()),
            snr_db: opt_uint(d.get(b + 3), "SNR")?,
        });
    }
    let signal_id = if extra == 1 {
        opt_uint(d.get(d.len() - 1), "signal id")?
    } else {
        None
    };
    Ok(Gsv {
        total,
        number,
        in_view: opt_uint(d.get(2), "satellites in view")?,
        satellites,
        signal_id,
    })
}

fn vtg(d: &Fields<'_>) -> Result<Vtg, HwError> {
    if d.get(1) == b"T" || d.len() > 4 {
        // New form: value,T,value,M,value,N,value,K[,mode]
        d.need(6)?;
        let knots = opt_dec(d.get(4), "speed")?;
        let kmh = opt_dec(d.get(6), "speed")?;
        Ok(Vtg {
            course_true_rad: opt_deg_as_rad(d.get(0), "course")?,
            course_magnetic_rad: opt_deg_as_rad(d.get(2), "course")?,
            speed_mps: knots.map(|k| k * MPS_PER_KNOT).or(kmh.map(|k| k / 3.6)),
            mode: opt_char(d.get(8), "mode")?,
        })
    } else {
        d.need(4)?;
        let knots = opt_dec(d.get(2), "speed")?;
        let kmh = opt_dec(d.get(3), "speed")?;
        Ok(Vtg {
            course_true_rad: opt_deg_as_rad(d.get(0), "course")?,
            course_magnetic_rad: opt_deg_as_rad(d.get(1), "course")?,
            speed_mps: knots.map(|k| k * MPS_PER_KNOT).or(kmh.map(|k| k / 3.6)),
            mode: None,
        })
    }
}

fn gll(d: &Fields<'_>) -> Result<Gll, HwError> {
    d.need(4)?;
    Ok(Gll {
        lat_deg: opt_coord(d.get(0), d.get(1), 90.0)?,
        lon_deg: opt_coord(d.get(2), d.get(3), 180.0)?,
        time: opt_time(d.get(4))?,
        valid: opt_status(d.get(5))?,
        mode: opt_char(d.get(6), "mode")?,
    })
}

fn zda(d: &Fields<'_>) -> Result<Zda, HwError> {
    d.need(4)?;
    let day: Option<u8> = opt_uint(d.get(1), "day")?;
    let month: Option<u8> = opt_uint(d.get(2), "month")?;
    let year: Option<u16> = opt_uint(d.get(3), "year")?;
    let date = match (year, month, day) {
        (Some(y), Some(m), Some(dd)) => Some(checked_date(y, m, dd)?),
        _ => None,
    };
    let zone_hours = match d.get(4) {
        [] => None,
        f => {
            let v = decimal(f).ok_or(malformed("zone hours"))?;
            if v.fract() != 0.0 || v.abs() > 13.0 {
                return Err(malformed("zone hours"));
            }
            Some(v as i8)
        }
    };
    Ok(Zda {
        time: opt_time(d.get(0))?,
        date,
        zone_hours,
        zone_minutes: opt_uint(d.get(5), "zone minutes")?,
    })
}

/// Whether the scan saw a `*`.
pub(super) fn has_star(sc: &Scanned) -> bool {
    sc.star.is_some()
}
