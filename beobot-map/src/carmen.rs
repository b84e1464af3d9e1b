//! A streaming reader of CARMEN log files (the text format of the CARMEN robot navigation
//! toolkit, Montemerlo, Roy & Thrun 2003, in which the classic Radish laser data sets are
//! distributed): laser scans with their poses, odometry and parameters, one record per line.
//!
//! Records read: `FLASER` / `RLASER` (old front/rear laser format), `ROBOTLASER1` /
//! `ROBOTLASER2` (new format with explicit angles), `ODOM` and `PARAM`. Other message types
//! (`NEFF`, `SYNC`, `TRUEPOS`, `RAWLASER*`, …) and `#` comments are skipped and counted in
//! [`CarmenStats`]; a malformed line is reported as an error naming its line and the reader
//! goes on with the next line, so a caller may count and skip errors.
//!
//! The old laser format carries no angles. They are inferred from the beam count as CARMEN
//! does for the step (1° for 180/181 beams, 0.5° for 360/361, 0.25° for 400/401, else 180°
//! spread evenly), with the first beam at −90° (−50° for 400/401). An odd count thus spans a
//! symmetric 180° (100°), and an even count is that sweep without its last beam. CARMEN itself
//! centers even counts (first beam at −89.5° for 180 beams); the Radish logs disagree with it:
//! integrating every scan of the corrected Intel (180 beams) and Freiburg 079 (360) logs, the
//! share of beam end points landing in cells that most beams call occupied is 81.6 % and 72.0 %
//! with the first beam at −90°, against 78.8 % and 71.4 % centerd.
//!
//! ```
//! use beobot_map::carmen::{CarmenReader, CarmenRecord};
//! let log = "# a log\nODOM 1 2 0.5 0 0 0 10.0 host 10.0\n\
//!            FLASER 3 1.0 2.0 3.0 0 0 0 0 0 0 10.1 host 10.1\nNEFF 3.2\n";
//! let mut reader = CarmenReader::new(log.as_bytes());
//! let records: Vec<CarmenRecord> = reader.by_ref().collect::<Result<_, _>>()?;
//! assert_eq!(records.len(), 2);
//! let CarmenRecord::Laser(scan) = &records[1] else { panic!() };
//! assert_eq!(scan.ranges, vec![1.0, 2.0, 3.0]);
//! assert_eq!(reader.stats().skipped, 1); // NEFF
//! # Ok::<(), beobot_map::carmen::CarmenError>(())
//! ```

use std::f64::consts::PI;
use std::fmt;
use std::io::BufRead;

use nalgebra::{Isometry2, Vector2};

use crate::grid::{GridError, LaserScan};

/// Longest line accepted, bytes (a 1081-beam scan with remissions is about 20 kB).
pub const MAX_LINE_BYTES: usize = 1 << 20;
/// Most beams accepted in one scan.
pub const MAX_BEAMS: usize = 65_536;

/// A 2-D pose, meters and radians (counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CarmenPose {
    /// Meters.
    pub x: f64,
    /// Meters.
    pub y: f64,
    /// Radians.
    pub theta: f64,
}

impl CarmenPose {
    /// The pose as an isometry (single precision, as [`OccupancyGrid`](crate::grid::OccupancyGrid)
    /// uses).
    #[must_use]
    pub fn isometry(&self) -> Isometry2<f32> {
        Isometry2::new(
            Vector2::new(self.x as f32, self.y as f32),
            self.theta as f32,
        )
    }
}

/// Which laser a scan came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LaserId {
    /// `FLASER` or `ROBOTLASER1`.
    Front,
    /// `RLASER` or `ROBOTLASER2`.
    Rear,
}

/// One laser scan with the poses logged beside it.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CarmenLaser {
    /// Which laser.
    pub laser: LaserId,
    /// Ranges, meters.
    pub ranges: Vec<f32>,
    /// Direction of the first beam in the sensor frame, radians.
    pub start_angle: f64,
    /// Angle between beams, radians.
    pub angular_resolution: f64,
    /// The sensor's maximum range, meters, when the record gives it (`ROBOTLASER`); `None`
    /// for the old format.
    pub max_range: Option<f32>,
    /// Pose of the laser (old format: the logged pose, in corrected logs the corrected one).
    pub laser_pose: CarmenPose,
    /// Pose of the robot by odometry.
    pub robot_pose: CarmenPose,
    /// The message's own time stamp, seconds.
    pub timestamp: f64,
    /// Host that produced the message.
    pub host: String,
    /// Time the logger received it, seconds.
    pub logger_timestamp: f64,
}

impl CarmenLaser {
    /// The scan as a [`LaserScan`] for grid updates, with the given limits (CARMEN's old
    /// format has none; SICK lasers of the era reported 81.83 m for no return).
    ///
    /// # Errors
    /// [`LaserScan::validate`]'s errors for bad limits.
    pub fn to_scan(&self, min_range: f32, max_range: f32) -> Result<LaserScan, GridError> {
        let scan = LaserScan::evenly_spaced(
            self.ranges.clone(),
            self.start_angle as f32,
            self.angular_resolution as f32,
            min_range,
            max_range,
        );
        scan.validate()?;
        Ok(scan)
    }
}

/// One odometry record.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CarmenOdometry {
    /// Pose by odometry.
    pub pose: CarmenPose,
    /// Translational velocity, m/s.
    pub tv: f64,
    /// Rotational velocity, rad/s.
    pub rv: f64,
    /// Acceleration, m/s².
    pub accel: f64,
    /// Time stamp, seconds.
    pub timestamp: f64,
    /// Host.
    pub host: String,
    /// Logger time stamp, seconds.
    pub logger_timestamp: f64,
}

/// One record of a log.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum CarmenRecord {
    /// A laser scan.
    Laser(CarmenLaser),
    /// An odometry reading.
    Odometry(CarmenOdometry),
    /// A `PARAM name value` line.
    Param {
        /// Parameter name.
        name: String,
        /// Its value, as written.
        value: String,
    },
}

/// What is wrong with a line.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum CarmenErrorKind {
    /// Reading the underlying stream failed (the message of the I/O error).
    Io(String),
    /// The line is longer than [`MAX_LINE_BYTES`].
    LineTooLong,
    /// The line is not UTF-8.
    NotText,
    /// The record has fewer fields than its type needs.
    MissingField(&'static str),
    /// A field is not a number, or not finite where it must be.
    BadNumber(&'static str),
    /// A beam count above [`MAX_BEAMS`].
    TooManyBeams(usize),
}

/// An error on one line of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct CarmenError {
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub kind: CarmenErrorKind,
}

impl fmt::Display for CarmenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use CarmenErrorKind as K;
        write!(f, "CARMEN log line {}: ", self.line)?;
        match &self.kind {
            K::Io(e) => write!(f, "read error: {e}"),
            K::LineTooLong => write!(f, "longer than {MAX_LINE_BYTES} bytes"),
            K::NotText => write!(f, "not UTF-8 text"),
            K::MissingField(name) => write!(f, "missing field {name}"),
            K::BadNumber(name) => write!(f, "field {name} is not a valid number"),
            K::TooManyBeams(n) => write!(f, "{n} beams, more than {MAX_BEAMS}"),
        }
    }
}

impl std::error::Error for CarmenError {}

/// Counts of what a reader has seen so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CarmenStats {
    /// Lines read.
    pub lines: usize,
    /// Records returned.
    pub records: usize,
    /// Comment and blank lines.
    pub comments: usize,
    /// Lines of message types this reader does not decode.
    pub skipped: usize,
    /// Lines returned as errors.
    pub malformed: usize,
}

/// Iterator over the records of a CARMEN log, reading one line at a time.
#[derive(Debug)]
pub struct CarmenReader<R> {
    input: R,
    buf: Vec<u8>,
    stats: CarmenStats,
    done: bool,
}

impl<R: BufRead> CarmenReader<R> {
    /// A reader over `input` (e.g. a `BufReader` of a file, or a gzip decoder around one).
    pub fn new(input: R) -> Self {
        Self {
            input,
            buf: Vec::new(),
            stats: CarmenStats::default(),
            done: false,
        }
    }

    /// What has been read so far.
    #[must_use]
    pub fn stats(&self) -> CarmenStats {
        self.stats
    }

    /// Reads the next line into `buf` without letting it grow past the limit.
    /// `Ok(false)` at the end of input.
    fn next_line(&mut self) -> Result<bool, CarmenErrorKind> {
        self.buf.clear();
        let mut too_long = false;
        loop {
            let chunk = match self.input.fill_buf() {
                Ok(c) => c,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(CarmenErrorKind::Io(e.to_string())),
            };
            if chunk.is_empty() {
                if self.buf.is_empty() && !too_long {
                    return Ok(false);
                }
                break;
            }
            let (take, end) = match chunk.iter().position(|&b| b == b'\n') {
                Some(i) => (i + 1, true),
                None => (chunk.len(), false),
            };
            if !too_long {
                if self.buf.len() + take > MAX_LINE_BYTES {
                    too_long = true;
                    self.buf.clear();
                } else {
                    self.buf.extend_from_slice(&chunk[..take]);
                }
            }
            self.input.consume(take);
            if end {
                break;
            }
        }
        if too_long {
            Err(CarmenErrorKind::LineTooLong)
        } else {
            Ok(true)
        }
    }
}

/// Fields of one line, with names for errors.
struct Fields<'a> {
    it: std::str::SplitWhitespace<'a>,
}

impl<'a> Fields<'a> {
    fn text(&mut self, name: &'static str) -> Result<&'a str, CarmenErrorKind> {
        self.it.next().ok_or(CarmenErrorKind::MissingField(name))
    }

    fn num(&mut self, name: &'static str) -> Result<f64, CarmenErrorKind> {
        let v: f64 = self
            .text(name)?
            .parse()
            .map_err(|_| CarmenErrorKind::BadNumber(name))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(CarmenErrorKind::BadNumber(name))
        }
    }

    /// A range: any number, NaN and ±∞ included (they become no-returns).
    fn range(&mut self) -> Result<f32, CarmenErrorKind> {
        self.text("range")?
            .parse()
            .map_err(|_| CarmenErrorKind::BadNumber("range"))
    }

    fn count(&mut self, name: &'static str) -> Result<usize, CarmenErrorKind> {
        let n: usize = self
            .text(name)?
            .parse()
            .map_err(|_| CarmenErrorKind::BadNumber(name))?;
        if n > MAX_BEAMS {
            Err(CarmenErrorKind::TooManyBeams(n))
        } else {
            Ok(n)
        }
    }

    fn pose(&mut self) -> Result<CarmenPose, CarmenErrorKind> {
        Ok(CarmenPose {
            x: self.num("x")?,
            y: self.num("y")?,
            theta: self.num("theta")?,
        })
    }

    fn ranges(&mut self, n: usize) -> Result<Vec<f32>, CarmenErrorKind> {
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push(self.range()?);
        }
        Ok(v)
    }

    fn stamps(&mut self) -> Result<(f64, String, f64), CarmenErrorKind> {
        Ok((
            self.num("timestamp")?,
            self.text("host")?.to_string(),
            self.num("logger_timestamp")?,
        ))
    }
}

/// Direction of the first beam and the angle between beams, radians, of an old-format scan
/// of `n` beams (module docs).
///
/// ```
/// use beobot_map::carmen::old_format_geometry;
/// let (start, step) = old_format_geometry(361);
/// assert!((start.to_degrees() + 90.0).abs() < 1e-9 && (step.to_degrees() - 0.5).abs() < 1e-9);
/// ```
#[must_use]
pub fn old_format_geometry(n: usize) -> (f64, f64) {
    let deg = PI / 180.0;
    match n {
        180 | 181 => (-90.0 * deg, deg),
        360 | 361 => (-90.0 * deg, 0.5 * deg),
        400 | 401 => (-50.0 * deg, 0.25 * deg),
        0 | 1 => (-0.5 * PI, PI),
        _ => (-0.5 * PI, PI / (n - 1) as f64),
    }
}

fn parse_old_laser(f: &mut Fields<'_>, laser: LaserId) -> Result<CarmenLaser, CarmenErrorKind> {
    let n = f.count("num_readings")?;
    let ranges = f.ranges(n)?;
    let laser_pose = f.pose()?;
    let robot_pose = f.pose()?;
    let (timestamp, host, logger_timestamp) = f.stamps()?;
    let (start_angle, step) = old_format_geometry(n);
    Ok(CarmenLaser {
        laser,
        ranges,
        start_angle,
        angular_resolution: step,
        max_range: None,
        laser_pose,
        robot_pose,
        timestamp,
        host,
        logger_timestamp,
    })
}

fn parse_robot_laser(f: &mut Fields<'_>, laser: LaserId) -> Result<CarmenLaser, CarmenErrorKind> {
    f.text("laser_type")?;
    let start_angle = f.num("start_angle")?;
    f.num("field_of_view")?;
    let angular_resolution = f.num("angular_resolution")?;
    let max_range = f.num("maximum_range")? as f32;
    f.num("accuracy")?;
    f.text("remission_mode")?;
    let n = f.count("num_readings")?;
    let ranges = f.ranges(n)?;
    let m = f.count("num_remissions")?;
    for _ in 0..m {
        f.text("remission")?;
    }
    let laser_pose = f.pose()?;
    let robot_pose = f.pose()?;
    for name in [
        "tv",
        "rv",
        "forward_safety_dist",
        "side_safety_dist",
        "turn_axis",
    ] {
        f.num(name)?;
    }
    let (timestamp, host, logger_timestamp) = f.stamps()?;
    Ok(CarmenLaser {
        laser,
        ranges,
        start_angle,
        angular_resolution,
        max_range: Some(max_range),
        laser_pose,
        robot_pose,
        timestamp,
        host,
        logger_timestamp,
    })
}

/// Decodes one line; `Ok(None)` for a comment or a type that is skipped (the flag says which).
fn parse_line(line: &str) -> Result<Option<CarmenRecord>, (bool, CarmenErrorKind)> {
    let mut f = Fields {
        it: line.split_whitespace(),
    };
    let Some(tag) = f.it.next() else {
        return Err((true, CarmenErrorKind::NotText)); // blank: counted as a comment
    };
    let record = match tag {
        t if t.starts_with('#') => return Err((true, CarmenErrorKind::NotText)),
        "FLASER" => parse_old_laser(&mut f, LaserId::Front).map(CarmenRecord::Laser),
        "RLASER" => parse_old_laser(&mut f, LaserId::Rear).map(CarmenRecord::Laser),
        "ROBOTLASER1" => parse_robot_laser(&mut f, LaserId::Front).map(CarmenRecord::Laser),
        "ROBOTLASER2" => parse_robot_laser(&mut f, LaserId::Rear).map(CarmenRecord::Laser),
        "ODOM" => (|| {
            let pose = f.pose()?;
            let tv = f.num("tv")?;
            let rv = f.num("rv")?;
            let accel = f.num("accel")?;
            let (timestamp, host, logger_timestamp) = f.stamps()?;
            Ok(CarmenRecord::Odometry(CarmenOdometry {
                pose,
                tv,
                rv,
                accel,
                timestamp,
                host,
                logger_timestamp,
            }))
        })(),
        "PARAM" => (|| {
            let name = f.text("param_name")?.to_string();
            let value = f.text("param_value")?.to_string();
            Ok(CarmenRecord::Param { name, value })
        })(),
        _ => return Ok(None),
    };
    record.map(Some).map_err(|e| (false, e))
}

impl<R: BufRead> Iterator for CarmenReader<R> {
    type Item = Result<CarmenRecord, CarmenError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            let read = self.next_line();
            if matches!(read, Ok(false)) {
                self.done = true;
                break;
            }
            self.stats.lines += 1;
            let line_no = self.stats.lines;
            let fail = |stats: &mut CarmenStats, kind| {
                stats.malformed += 1;
                Some(Err(CarmenError {
                    line: line_no,
                    kind,
                }))
            };
            if let Err(kind) = read {
                if matches!(kind, CarmenErrorKind::Io(_)) {
                    self.done = true;
                }
                return fail(&mut self.stats, kind);
            }
            let Ok(text) = std::str::from_utf8(&self.buf) else {
                return fail(&mut self.stats, CarmenErrorKind::NotText);
            };
            match parse_line(text) {
                Ok(Some(r)) => {
                    self.stats.records += 1;
                    return Some(Ok(r));
                }
                Ok(None) => self.stats.skipped += 1,
                Err((true, _)) => self.stats.comments += 1,
                Err((false, kind)) => return fail(&mut self.stats, kind),
            }
        }
        None
    }
}

#[cfg(test)]
mod tests;
