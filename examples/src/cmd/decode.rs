//! `beobot decode nmea|scip|gx2|pni FILE [--out FILE.jsonl] [--laser-scan] [--params FILE.json]`: stream-decodes a device capture
//! with the beobot-hw codecs and prints one JSON object per message (its `type` and fields,
//! SI units where the protocol allows), then a summary of what was skipped or rejected.
//!
//! Exit status: 0 when the file was read, even if it held no message of that protocol (the
//! summary says so: zero messages, every byte skipped); 1 when the file cannot be read or the
//! output cannot be written.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use beobot_hw::gx2::{AsppFramer, Gx2Framer, Gx2Reply, STANDARD_GRAVITY};
use beobot_hw::nmea::{Checksum, NmeaFramer, Sentence, Talker};
use beobot_hw::pni::{Component, PniFramer, PniMessage, Tcm2Framer, Tcm2Reading};
use beobot_hw::scip::{Range, Reply, ReplyBody, ScanGeometry, ScipFramer};
use beobot_hw::stream::{Framer, StreamDecoder, StreamStats};
use serde_json::{Map, Value, json};

use crate::common::{CliError, JsonLines};
use crate::params::ParamsArg;

/// Which protocol the capture holds.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(crate) enum Protocol {
    /// NMEA 0183 GPS sentences.
    Nmea,
    /// Hokuyo SCIP 2.0, the sensor-to-host byte stream.
    Scip,
    /// MicroStrain 3DM-GX2 (wireless ASPP packets; `--wired` for the plain serial link).
    Gx2,
    /// PNI compass binary protocol (`--tcm2` for TCM2 ASCII words).
    Pni,
}

/// Arguments of `beobot decode`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Input limits: the capture is streamed in 64 KiB chunks, in linear time and constant memory whatever it holds; garbage between messages is skipped and counted (skipped_bytes)."
)]
pub(crate) struct Args {
    /// Protocol of the capture.
    #[arg(value_enum)]
    protocol: Protocol,
    /// The capture file (raw bytes as received).
    file: PathBuf,
    /// Write the JSON Lines here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
    /// gx2: the capture is the wired serial link, not wireless ASPP packets.
    #[arg(long)]
    wired: bool,
    /// pni: the capture holds TCM2 ASCII words, not binary frames.
    #[arg(long)]
    tcm2: bool,
    /// scip: print each scan as beobot-map's `LaserScan` (`ranges` and `angles` in meters
    /// and radians, `min_range`/`max_range` from DMIN/DMAX; error codes as -1, ignored by the
    /// grids; values beyond DMAX as `max_range`, a no-return) instead of the raw form.
    #[arg(long)]
    laser_scan: bool,
    #[command(flatten)]
    params: ParamsArg,
}

/// The decoders' limits (`beobot params decode`). The protocols themselves are fixed by the
/// device manuals; what a user may need to change is how long a message the decoder waits
/// for before it gives up on it (a receiver that sends longer NMEA sentences than the
/// standard's 82 bytes, a Hokuyo model with more steps per scan).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct Params {
    /// Longest NMEA sentence accepted, bytes (the framer's default, 256).
    pub(crate) nmea_max_sentence_bytes: usize,
    /// Longest SCIP reply block accepted, bytes (the framer's default, 32 KiB).
    pub(crate) scip_max_block_bytes: usize,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            nmea_max_sentence_bytes: NmeaFramer::default().max_len(),
            scip_max_block_bytes: ScipFramer::default().max_block(),
        }
    }
}

impl Params {
    fn nmea(&self) -> Result<NmeaFramer, CliError> {
        NmeaFramer::with_max_len(self.nmea_max_sentence_bytes)
            .map_err(|e| CliError::plain(format!("nmea_max_sentence_bytes: {e}")))
    }

    fn scip(&self) -> Result<ScipFramer, CliError> {
        ScipFramer::with_max_block(self.scip_max_block_bytes)
            .map_err(|e| CliError::plain(format!("scip_max_block_bytes: {e}")))
    }
}

/// Decodes the file and prints records and the summary.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    let params = args.params.load(Params::default())?;
    // Checked before the capture is opened, so a bad limit is reported as such.
    let (nmea, scip) = (params.nmea()?, params.scip()?);
    let mut file = File::open(&args.file).map_err(|e| CliError::at(&args.file, e))?;
    let mut out = JsonLines::open(args.out.as_deref())?;
    let stats = match args.protocol {
        Protocol::Nmea => pump(&mut file, &args.file, nmea, &mut out, |s| Ok(nmea_json(&s)))?,
        Protocol::Scip => {
            let mut geometry = None;
            pump(&mut file, &args.file, scip, &mut out, |r| {
                Ok(scip_json(&r, &mut geometry, args.laser_scan))
            })?
        }
        Protocol::Gx2 if args.wired => pump(&mut file, &args.file, Gx2Framer, &mut out, |r| {
            gx2_json(&r, None)
        })?,
        Protocol::Gx2 => pump(&mut file, &args.file, AsppFramer, &mut out, |p| {
            let mut v = gx2_json(&p.reply, Some(p.node))?;
            v["lqi"] = json!(p.lqi);
            v["rssi"] = json!(p.rssi);
            Ok(v)
        })?,
        Protocol::Pni if args.tcm2 => pump(&mut file, &args.file, Tcm2Framer, &mut out, |r| {
            Ok(tcm2_json(&r))
        })?,
        Protocol::Pni => pump(&mut file, &args.file, PniFramer::new(), &mut out, |m| {
            Ok(pni_json(&m))
        })?,
    };
    out.write(&json!({"summary": {
        "messages": stats.messages,
        "bad_checksum": stats.bad_checksum,
        "truncated": stats.truncated,
        "skipped_bytes": stats.skipped_bytes,
        "malformed": stats.malformed,
    }}))?;
    out.finish()?;
    Ok(ExitCode::SUCCESS)
}

/// Reads the file in chunks through a stream decoder, writing each message as JSON.
fn pump<F: Framer>(
    file: &mut File,
    path: &Path,
    framer: F,
    out: &mut JsonLines,
    mut to_json: impl FnMut(F::Message) -> Result<Value, CliError>,
) -> Result<StreamStats, CliError> {
    let mut dec = StreamDecoder::new(framer);
    let mut buf = vec![0u8; 64 * 1024];
    loop {
        let n = file.read(&mut buf).map_err(|e| CliError::at(path, e))?;
        if n == 0 {
            dec.finish();
        } else {
            dec.push(&buf[..n]);
        }
        while let Some(m) = dec.next_message() {
            out.write(&to_json(m)?)?;
        }
        if n == 0 {
            return Ok(dec.stats());
        }
    }
}

fn nmea_json(s: &Sentence) -> Value {
    let mut v = serde_json::to_value(&s.body).unwrap_or(Value::Null);
    let talker = match s.talker {
        Talker::Proprietary => "P".to_owned(),
        t => t.code().iter().collect(),
    };
    if let Value::Object(m) = &mut v {
        m.insert("talker".into(), json!(talker));
        m.insert("checksum".into(), json!(s.checksum == Checksum::Valid));
    }
    v
}

fn scip_json(r: &Reply, geometry: &mut Option<ScanGeometry>, as_laser_scan: bool) -> Value {
    let base = |ty: &str| json!({"type": ty, "echo": r.echo, "status": r.status.as_str()});
    match &r.body {
        ReplyBody::Empty => base("status"),
        ReplyBody::Params(ps) => {
            let mut v = base("params");
            if r.echo == "PP" {
                // Scans after a PP reply whose geometry is refused carry no angles or ranges;
                // the reason is given here rather than dropped.
                match ScanGeometry::from_reply(r) {
                    Ok(g) => *geometry = Some(g),
                    Err(e) => {
                        *geometry = None;
                        v["geometry_error"] = json!(e.to_string());
                    }
                }
            }
            let map: Map<String, Value> =
                ps.iter().map(|p| (p.key.clone(), json!(p.value))).collect();
            v["params"] = Value::Object(map);
            v["bad_param_checksums"] = json!(ps.iter().filter(|p| !p.checksum_ok).count());
            v
        }
        ReplyBody::Time(t) => {
            let mut v = base("time");
            v["time_s"] = json!(f64::from(*t) / 1000.0);
            v
        }
        ReplyBody::Scan(s) if as_laser_scan => {
            let mut v = base("laser_scan");
            v["timestamp_s"] = json!(f64::from(s.timestamp_ms) / 1000.0);
            let Some(g) = geometry else {
                v["geometry_error"] = json!("no valid PP reply before this scan");
                return v;
            };
            match crate::laser::laser_scan(s, g) {
                Ok(scan) => {
                    if let (Value::Object(m), Ok(Value::Object(fields))) =
                        (&mut v, serde_json::to_value(&scan))
                    {
                        m.extend(fields);
                    }
                }
                Err(e) => v["geometry_error"] = json!(e.to_string()),
            }
            v
        }
        ReplyBody::Scan(s) => {
            let mut v = base("scan");
            v["timestamp_s"] = json!(f64::from(s.timestamp_ms) / 1000.0);
            v["start_step"] = json!(s.request.start_step);
            v["end_step"] = json!(s.request.end_step);
            v["cluster"] = json!(s.request.cluster);
            v["distances_mm"] = json!(s.distances_mm);
            if !s.intensities.is_empty() {
                v["intensities"] = json!(s.intensities);
            }
            // Meters and radians need the geometry of a PP reply earlier in the stream.
            // A scan that does not fit that geometry says why instead.
            if let Some(g) = geometry {
                let rd = match s.readings(g) {
                    Ok(rd) => rd,
                    Err(e) => {
                        v["geometry_error"] = json!(e.to_string());
                        return v;
                    }
                };
                v["angles_rad"] = json!(rd.iter().map(|x| x.angle_rad).collect::<Vec<_>>());
                v["ranges_m"] = json!(
                    rd.iter()
                        .map(|x| if let Range::Meters(m) = x.range {
                            Some(m)
                        } else {
                            None
                        })
                        .collect::<Vec<_>>()
                );
                v["error_codes"] = json!(
                    rd.iter()
                        .map(|x| if let Range::Error(c) = x.range {
                            Some(c)
                        } else {
                            None
                        })
                        .collect::<Vec<_>>()
                );
            }
            v
        }
    }
}

/// Renames wire units to SI: g → m/s², gauss → tesla, g·s → m/s, timer ticks → seconds.
fn gx2_json(r: &Gx2Reply, node: Option<u16>) -> Result<Value, CliError> {
    let v = serde_json::to_value(r).map_err(CliError::plain)?;
    let Value::Object(m) = v else { return Ok(v) };
    let mut o = Map::new();
    let scale = |x: &Value, k: f64| match x {
        Value::Array(a) => Value::Array(
            a.iter()
                .map(|e| e.as_f64().map_or(Value::Null, |f| json!(f * k)))
                .collect(),
        ),
        _ => Value::Null,
    };
    for (k, x) in m {
        match k.as_str() {
            "accel_g" => o.insert("accel_mps2".into(), scale(&x, STANDARD_GRAVITY)),
            "mag_gauss" => o.insert("mag_tesla".into(), scale(&x, 1e-4)),
            "delta_velocity_g_s" => {
                o.insert("delta_velocity_mps".into(), scale(&x, STANDARD_GRAVITY))
            }
            "bias" if matches!(r, Gx2Reply::Bias { command: 0xC9, .. }) => {
                o.insert("bias_mps2".into(), scale(&x, STANDARD_GRAVITY))
            }
            "timer" => o.insert("timer_s".into(), json!(r.timer_s())),
            _ => o.insert(k, x),
        };
    }
    o.insert("header".into(), json!(r.command()));
    if let Some(n) = node {
        o.insert("node".into(), json!(n));
    }
    Ok(Value::Object(o))
}

fn pni_json(m: &PniMessage) -> Value {
    match m {
        PniMessage::Data { components } => {
            let mut o = Map::new();
            o.insert("type".into(), json!("Data"));
            for c in components {
                let axis = ["x", "y", "z"];
                let (k, v) = match *c {
                    Component::HeadingDeg(d) => {
                        ("heading_rad".to_owned(), json!(f64::from(d).to_radians()))
                    }
                    Component::PitchDeg(d) => {
                        ("pitch_rad".to_owned(), json!(f64::from(d).to_radians()))
                    }
                    Component::RollDeg(d) => {
                        ("roll_rad".to_owned(), json!(f64::from(d).to_radians()))
                    }
                    Component::TemperatureC(t) => ("temperature_c".to_owned(), json!(t)),
                    Component::Distortion(b) => ("distortion".to_owned(), json!(b)),
                    Component::CalStatus(b) => ("calibrated".to_owned(), json!(b)),
                    Component::AccelG(a, g) => (
                        format!("accel_{}_mps2", axis[usize::from(a)]),
                        json!(f64::from(g) * STANDARD_GRAVITY),
                    ),
                    Component::MagMicroTesla(a, t) => (
                        format!("mag_{}_tesla", axis[usize::from(a)]),
                        json!(f64::from(t) * 1e-6),
                    ),
                };
                o.insert(k, v);
            }
            Value::Object(o)
        }
        other => serde_json::to_value(other).unwrap_or(Value::Null),
    }
}

fn tcm2_json(r: &Tcm2Reading) -> Value {
    json!({
        "type": "TCM2",
        "heading_rad": r.heading_deg.map(f64::to_radians),
        "pitch_rad": r.pitch_deg.map(f64::to_radians),
        "roll_rad": r.roll_deg.map(f64::to_radians),
        "mag_tesla": r.mag_micro_tesla.map(|v| v.map(|t| t * 1e-6)),
        "temperature_c": r.temperature_c,
        "error": r.error,
    })
}
