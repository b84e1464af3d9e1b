//! Hokuyo SCIP 2.0: the text protocol of the URG-04LX, UTM-30LX and UXM-30LX-E laser range
//! finders (Beobot 2.0's LRF, dissertation Table 2.1).
//!
//! Host → sensor: a 2-letter command, fixed-width decimal parameters, an optional `;tag`
//! (echoed back), LF. Sensor → host: a block of LF-terminated lines ending with an empty line:
//! the echo of the command, a status line (2 chars + checksum char), then command-specific
//! lines. Every line's last char is `((sum of the other bytes) & 0x3F) + 0x30`; parameter
//! lines (`KEY:VALUE;c`) exclude the `;` from the sum. Scan data lines carry 64 chars each; the
//! values (2, 3 or 4 chars of 6 bits, big-endian, char − 0x30) straddle line breaks, so they
//! are decoded after concatenating the lines.
//!
//! Geometry: `angle(step) = (step − AFRT) · 2π / ARES`, counter-clockwise positive seen from
//! above; distances in millimeters on the wire, meters in [`Reading`]. Distances below DMIN
//! are the sensor's error codes ([`Range::Error`]), never ranges.

mod reply;

pub use reply::{
    MAX_BLOCK_LIMIT, MAX_ECHO, ScipFramer, decode_values, encode_reply, encode_values, parse_reply,
};

use crate::error::HwError;

/// SCIP line checksum: `(sum of bytes & 0x3F) + 0x30`.
///
/// # Example
/// ```
/// assert_eq!(beobot_hw::scip::line_checksum(b"Hokuyo"), b'o'); // spec example
/// assert_eq!(beobot_hw::scip::line_checksum(b"00"), b'P');
/// ```
#[must_use]
pub fn line_checksum(content: &[u8]) -> u8 {
    let s = content.iter().fold(0u32, |a, &b| a + u32::from(b));
    (s & 0x3F) as u8 + 0x30
}

/// The scan request of MD/MS/GD/GS/ME (steps, clustering, and for the M commands the
/// interval and scan count).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ScanRequest {
    /// First step (0..=9999).
    pub start_step: u16,
    /// Last step, inclusive (start..=9999).
    pub end_step: u16,
    /// Steps merged per value, 0..=99 (0 and 1 both mean none).
    pub cluster: u8,
    /// M commands: scans skipped between outputs (0..=9).
    pub interval: u8,
    /// M commands: number of scans, 0 = until QT (0..=99). In a data block's echo this is the
    /// number of scans still to come.
    pub scans: u8,
}

impl ScanRequest {
    /// A full-resolution request of `start..=end`, one scan.
    #[must_use]
    pub fn steps(start_step: u16, end_step: u16) -> Self {
        Self {
            start_step,
            end_step,
            cluster: 0,
            interval: 0,
            scans: 1,
        }
    }

    /// Number of values a reply carries: ceil((end − start + 1) / max(cluster, 1)).
    #[must_use]
    pub fn value_count(&self) -> usize {
        let n = usize::from(self.end_step.saturating_sub(self.start_step)) + 1;
        n.div_ceil(usize::from(self.cluster.max(1)))
    }
}

/// What a scan reply's data encodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ScanKind {
    /// `MD`: continuous, 3-char distances.
    Md,
    /// `MS`: continuous, 2-char distances.
    Ms,
    /// `GD`: single, 3-char distances.
    Gd,
    /// `GS`: single, 2-char distances.
    Gs,
    /// `ME`: continuous, 3-char distance then 3-char intensity per step.
    Me,
}

impl ScanKind {
    /// Characters per encoded value.
    #[must_use]
    pub fn width(self) -> usize {
        match self {
            Self::Ms | Self::Gs => 2,
            _ => 3,
        }
    }

    /// Whether the command has interval and scan-count fields (MD/MS/ME).
    #[must_use]
    pub fn continuous(self) -> bool {
        matches!(self, Self::Md | Self::Ms | Self::Me)
    }

    fn symbol(self) -> &'static str {
        match self {
            Self::Md => "MD",
            Self::Ms => "MS",
            Self::Gd => "GD",
            Self::Gs => "GS",
            Self::Me => "ME",
        }
    }

    fn from_symbol(s: &[u8]) -> Option<Self> {
        Some(match s {
            b"MD" => Self::Md,
            b"MS" => Self::Ms,
            b"GD" => Self::Gd,
            b"GS" => Self::Gs,
            b"ME" => Self::Me,
            _ => return None,
        })
    }
}

/// Time-synchronisation sub-command of `TM`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TimeSync {
    /// `TM0`: enter time-adjust mode.
    Enter,
    /// `TM1`: query the sensor time.
    Query,
    /// `TM2`: leave time-adjust mode.
    Leave,
}

/// A host → sensor command.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Command {
    /// `VV`: version.
    Version,
    /// `PP`: sensor parameters (geometry).
    Parameters,
    /// `II`: status.
    Status,
    /// `BM`: laser on.
    LaserOn,
    /// `QT`: laser off, stop MD/MS.
    Quit,
    /// `RS`: reset settings.
    Reset,
    /// `TMc`: time synchronisation.
    Time(TimeSync),
    /// `CRnn`: motor speed, 0 default, 1..=10 levels, 99 reset.
    MotorSpeed(u8),
    /// `SSbbbbbb`: bit rate (RS-232 models), e.g. 115200.
    BitRate(u32),
    /// `HSn`: high sensitivity on/off.
    HighSensitivity(bool),
    /// `SCIP2.0`: switch a SCIP 1.1 sensor to SCIP 2.0.
    Scip20,
    /// A scan command (MD/MS/GD/GS/ME).
    Scan(ScanKind, ScanRequest),
}

/// Builds a command's bytes, with an optional tag (≤ 16 chars of letters, digits, space,
/// `. _ + @`) that the sensor echoes back, and a final LF.
///
/// # Errors
/// [`HwError::OutOfRange`] for a parameter outside its field (step > 9999, end < start,
/// cluster > 99, interval > 9, motor speed not 0..=10 or 99, bit rate > 999999), or a bad tag
/// ([`HwError::Malformed`]).
///
/// # Example
/// ```
/// use beobot_hw::scip::{encode_command, Command, ScanKind, ScanRequest};
/// let gd = Command::Scan(ScanKind::Gd, ScanRequest { start_step: 44, end_step: 725, cluster: 1, interval: 0, scans: 0 });
/// assert_eq!(encode_command(&gd, None)?, b"GD0044072501\n");
/// let me = Command::Scan(ScanKind::Me, ScanRequest { start_step: 0, end_step: 1080, cluster: 1, interval: 0, scans: 1 });
/// assert_eq!(encode_command(&me, Some("a1"))?, b"ME0000108001001;a1\n");
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn encode_command(cmd: &Command, tag: Option<&str>) -> Result<Vec<u8>, HwError> {
    let range = |what, v: i64, max: i64| {
        if (0..=max).contains(&v) {
            Ok(())
        } else {
            Err(HwError::OutOfRange { what, value: v })
        }
    };
    let mut s = match cmd {
        Command::Version => "VV".to_owned(),
        Command::Parameters => "PP".to_owned(),
        Command::Status => "II".to_owned(),
        Command::LaserOn => "BM".to_owned(),
        Command::Quit => "QT".to_owned(),
        Command::Reset => "RS".to_owned(),
        Command::Time(t) => format!("TM{}", *t as u8),
        Command::MotorSpeed(v) => {
            if *v > 10 && *v != 99 {
                return Err(HwError::OutOfRange {
                    what: "motor speed",
                    value: (*v).into(),
                });
            }
            format!("CR{v:02}")
        }
        Command::BitRate(b) => {
            range("bit rate", (*b).into(), 999_999)?;
            format!("SS{b:06}")
        }
        Command::HighSensitivity(on) => format!("HS{}", u8::from(*on)),
        Command::Scip20 => "SCIP2.0".to_owned(),
        Command::Scan(kind, r) => {
            range("start step", r.start_step.into(), 9999)?;
            range("end step", r.end_step.into(), 9999)?;
            if r.end_step < r.start_step {
                return Err(HwError::OutOfRange {
                    what: "end step",
                    value: r.end_step.into(),
                });
            }
            range("cluster", r.cluster.into(), 99)?;
            let mut s = format!(
                "{}{:04}{:04}{:02}",
                kind.symbol(),
                r.start_step,
                r.end_step,
                r.cluster
            );
            if kind.continuous() {
                range("interval", r.interval.into(), 9)?;
                range("scans", r.scans.into(), 99)?;
                s.push_str(&format!("{}{:02}", r.interval, r.scans));
            }
            s
        }
    };
    if let Some(t) = tag {
        let ok = t.len() <= 16
            && t.bytes()
                .all(|b| b.is_ascii_alphanumeric() || b" ._+@".contains(&b));
        if !ok {
            return Err(HwError::Malformed { what: "tag" });
        }
        s.push(';');
        s.push_str(t);
    }
    s.push('\n');
    Ok(s.into_bytes())
}

/// A status line's two characters (`00` ok, `99` data follows, others are errors; see
/// [`Status::is_error_for`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Status(pub [u8; 2]);

impl Status {
    /// The two characters as text.
    #[must_use]
    pub fn as_str(&self) -> &str {
        std::str::from_utf8(&self.0).unwrap_or("??")
    }

    /// Whether this status means failure for a reply whose echo starts with `symbol`: anything
    /// but `00`/`99`, except the benign `02` of BM (laser already on) and `03` of CR (already
    /// at that speed).
    #[must_use]
    pub fn is_error_for(&self, symbol: &[u8]) -> bool {
        !matches!(
            (&self.0, symbol.get(..2)),
            (b"00" | b"99", _) | (b"02", Some(b"BM")) | (b"03", Some(b"CR"))
        )
    }
}

/// One `KEY:VALUE` line of a VV/PP/II reply.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Param {
    /// Key, e.g. `DMAX`.
    pub key: String,
    /// Value, e.g. `60000` (a `<-` comment is kept).
    pub value: String,
    /// Whether the line checksum matched (some firmware is said to exclude `<-` comments; a
    /// mismatch is reported here instead of rejecting the reply).
    pub checksum_ok: bool,
}

/// A decoded scan.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Scan {
    /// Which command produced it.
    pub kind: ScanKind,
    /// The request as echoed (for M commands `scans` is the remaining count).
    pub request: ScanRequest,
    /// Sensor time at step 0 of the scan, milliseconds (24-bit counter, wraps every 16 777.216 s).
    pub timestamp_ms: u32,
    /// Raw distances, millimeters (below DMIN: error codes), one per cluster of steps.
    pub distances_mm: Vec<u32>,
    /// Raw intensities (`ME` only, else empty).
    pub intensities: Vec<u32>,
}

/// What a reply carries besides its echo and status.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ReplyBody {
    /// Nothing (BM, QT, RS, CR, TM0/TM2, the acknowledgement of MD/MS/ME, error replies).
    Empty,
    /// VV/PP/II parameter lines.
    Params(Vec<Param>),
    /// TM1: the sensor time, milliseconds.
    Time(u32),
    /// Scan data.
    Scan(Scan),
}

/// A complete sensor reply block.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Reply {
    /// The command as echoed (without terminator, tag included).
    pub echo: String,
    /// The status.
    pub status: Status,
    /// The rest.
    pub body: ReplyBody,
}

impl Reply {
    /// The value of a parameter line, if this is a VV/PP/II reply that has `key`.
    #[must_use]
    pub fn param(&self, key: &str) -> Option<&str> {
        match &self.body {
            ReplyBody::Params(p) => p.iter().find(|p| p.key == key).map(|p| p.value.as_str()),
            _ => None,
        }
    }
}

/// A sensor's angular geometry and range limits (from `PP`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ScanGeometry {
    /// Smallest valid distance, mm (below: error codes).
    pub dmin_mm: u32,
    /// Largest valid distance, mm.
    pub dmax_mm: u32,
    /// Steps per full revolution.
    pub ares: u32,
    /// First step of the detection range.
    pub amin: u32,
    /// Last step of the detection range.
    pub amax: u32,
    /// Step pointing straight ahead.
    pub afrt: u32,
}

impl ScanGeometry {
    /// URG-04LX (from its PP reply in the fixture).
    pub const URG_04LX: Self = Self {
        dmin_mm: 20,
        dmax_mm: 5600,
        ares: 1024,
        amin: 44,
        amax: 725,
        afrt: 384,
    };
    /// UTM-30LX (PP of FIRM P.1.05).
    pub const UTM_30LX: Self = Self {
        dmin_mm: 23,
        dmax_mm: 60000,
        ares: 1440,
        amin: 0,
        amax: 1080,
        afrt: 540,
    };
    /// UXM-30LX-E (PP of FIRM 0.3.01).
    pub const UXM_30LX_E: Self = Self {
        dmin_mm: 100,
        dmax_mm: 100_000,
        ares: 1440,
        amin: 0,
        amax: 760,
        afrt: 380,
    };

    /// Reads DMIN, DMAX, ARES, AMIN, AMAX, AFRT from a PP reply and checks them with
    /// [`validate`](Self::validate).
    ///
    /// # Errors
    /// [`HwError::Malformed`] when a key is missing or not a number, [`HwError::OutOfRange`]
    /// when the values are not a geometry a sensor can have (e.g. AFRT 4294967295).
    pub fn from_reply(pp: &Reply) -> Result<Self, HwError> {
        let get = |k: &'static str| -> Result<u32, HwError> {
            pp.param(k)
                .and_then(|v| v.parse().ok())
                .ok_or(HwError::Malformed { what: k })
        };
        let g = Self {
            dmin_mm: get("DMIN")?,
            dmax_mm: get("DMAX")?,
            ares: get("ARES")?,
            amin: get("AMIN")?,
            amax: get("AMAX")?,
            afrt: get("AFRT")?,
        };
        g.validate()?;
        Ok(g)
    }

    /// Checks that the values can describe a sensor, so that every bearing computed from
    /// them lies within one revolution of straight ahead: `1 <= ARES <= MAX_ARES`,
    /// `AMIN <= AMAX <= MAX_STEP`, `AMAX < ARES`, `AFRT < ARES`, `DMIN <= DMAX <=
    /// MAX_DISTANCE_MM`.
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] naming the first field that breaks a rule.
    pub fn validate(&self) -> Result<(), HwError> {
        let fail = |what: &'static str, v: u32| {
            Err(HwError::OutOfRange {
                what,
                value: v.into(),
            })
        };
        if !(1..=MAX_ARES).contains(&self.ares) {
            return fail("ARES", self.ares);
        }
        if self.amax > MAX_STEP || self.amax >= self.ares {
            return fail("AMAX", self.amax);
        }
        if self.amin > self.amax {
            return fail("AMIN", self.amin);
        }
        if self.afrt >= self.ares {
            return fail("AFRT", self.afrt);
        }
        if self.dmax_mm > MAX_DISTANCE_MM {
            return fail("DMAX", self.dmax_mm);
        }
        if self.dmin_mm > self.dmax_mm {
            return fail("DMIN", self.dmin_mm);
        }
        Ok(())
    }

    /// Angle of a step, radians, counter-clockwise positive, 0 straight ahead (for a
    /// geometry that passes [`validate`](Self::validate); ARES 0 is read as 1).
    #[must_use]
    pub fn angle_rad(&self, step: f64) -> f64 {
        (step - f64::from(self.afrt)) * std::f64::consts::TAU / f64::from(self.ares.max(1))
    }
}

/// Largest step a scan command can name (four decimal digits).
pub const MAX_STEP: u32 = 9999;
/// Largest ARES (steps per revolution) [`ScanGeometry::validate`] accepts.
pub const MAX_ARES: u32 = 65_536;
/// Largest distance a 3-character value can carry, mm (18 bits).
pub const MAX_DISTANCE_MM: u32 = (1 << 18) - 1;

/// One value of a scan, classified against the geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Range {
    /// A valid range, meters.
    Meters(f32),
    /// An error code (the raw value was below DMIN; meaning per model, see the module docs).
    Error(u32),
    /// A raw value above DMAX, millimeters (not a trustworthy range).
    BeyondMax(u32),
}

/// A classified scan value with its bearing.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Reading {
    /// Bearing of the (center of the) step cluster, radians.
    pub angle_rad: f32,
    /// The range or error code.
    pub range: Range,
}

impl Scan {
    /// Each value with its bearing and classification. With clustering, the bearing is the
    /// center of the merged steps.
    ///
    /// # Example
    /// ```
    /// use beobot_hw::scip::*;
    /// let scan = Scan {
    ///     kind: ScanKind::Gd,
    ///     request: ScanRequest::steps(540, 541),
    ///     timestamp_ms: 0,
    ///     distances_mm: vec![1500, 1],
    ///     intensities: vec![],
    /// };
    /// let r = scan.readings(&ScanGeometry::UTM_30LX)?;
    /// assert_eq!(r[0], Reading { angle_rad: 0.0, range: Range::Meters(1.5) });
    /// assert_eq!(r[1].range, Range::Error(1)); // UTM-30LX code 1: no object in range
    /// assert!((r[1].angle_rad - 0.25f32.to_radians()).abs() < 1e-7);
    /// # Ok::<(), beobot_hw::HwError>(())
    /// ```
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] when the geometry fails [`ScanGeometry::validate`] or the
    /// scan's steps lie outside AMIN..=AMAX, [`HwError::Malformed`] when the number of values
    /// does not match the request.
    pub fn readings(&self, g: &ScanGeometry) -> Result<Vec<Reading>, HwError> {
        g.validate()?;
        let (start, end) = (self.request.start_step, self.request.end_step);
        for step in [start, end] {
            if !(g.amin..=g.amax).contains(&u32::from(step)) || end < start {
                return Err(HwError::OutOfRange {
                    what: "scan step",
                    value: step.into(),
                });
            }
        }
        if self.distances_mm.len() != self.request.value_count() {
            return Err(HwError::Malformed {
                what: "scan value count",
            });
        }
        let c = usize::from(self.request.cluster.max(1));
        Ok(self
            .distances_mm
            .iter()
            .enumerate()
            .map(|(i, &d)| {
                // Center of the merged steps; the last cluster may be cut short by end_step.
                let lo = usize::from(start) + i * c;
                let hi = (lo + c - 1).min(usize::from(end));
                Reading {
                    angle_rad: g.angle_rad((lo + hi) as f64 / 2.0) as f32,
                    range: if d < g.dmin_mm {
                        Range::Error(d)
                    } else if d > g.dmax_mm {
                        Range::BeyondMax(d)
                    } else {
                        Range::Meters(d as f32 / 1000.0)
                    },
                }
            })
            .collect())
    }
}

#[cfg(test)]
mod tests;
