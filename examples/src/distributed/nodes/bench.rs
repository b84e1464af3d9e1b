//! The bus benchmark nodes: `pong` echoes, `ping` times the round trips.

use std::time::{Duration, Instant};

use serde_json::json;

use super::super::bus::{Bus, BusArgs, Mode};
use super::super::msg::{self, Header, Image, LaserScan};
use super::print;
use crate::common::{CliError, JsonLines};

/// What `ping` sends.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(crate) enum PingPayload {
    /// A 320×240 RGB frame (230 kB).
    Frame,
    /// A 1081-beam laser scan (4.4 kB).
    Scan,
    /// A 64×64 occupancy grid (4.2 kB).
    Grid,
}

fn bench_key(robot: &str, which: &str) -> String {
    format!("beobot/{robot}/bench/{which}")
}

/// `pong`: echoes every `bench/ping` payload to `bench/pong` after decoding it.
pub(crate) fn pong(bus: &BusArgs) -> Result<(), CliError> {
    use zenoh::Wait;
    let b = Bus::open(bus, Mode::Client)?;
    let sub = b
        .session
        .declare_subscriber(bench_key(&b.robot, "ping"))
        .wait()
        .map_err(CliError::plain)?;
    let publ = b
        .session
        .declare_publisher(bench_key(&b.robot, "pong"))
        .wait()
        .map_err(CliError::plain)?;
    loop {
        let Ok(s) = sub.recv() else { break };
        let bytes = s.payload().to_bytes().into_owned();
        // A node decodes what it receives; the echo pays for it like any hop.
        let ok = msg::decode::<Image>(&bytes).is_ok()
            || msg::decode::<LaserScan>(&bytes).is_ok()
            || msg::decode::<msg::OccupancyGrid>(&bytes).is_ok();
        if ok {
            publ.put(bytes).wait().map_err(CliError::plain)?;
        }
    }
    Ok(())
}

/// `ping`: sends `count` payloads at `rate` Hz to `pong` and reports the round trips.
pub(crate) fn ping(
    bus: &BusArgs,
    payload: PingPayload,
    count: u64,
    rate: f64,
) -> Result<(), CliError> {
    use zenoh::Wait;
    let b = Bus::open(bus, Mode::Client)?;
    let sub = b
        .session
        .declare_subscriber(bench_key(&b.robot, "pong"))
        .wait()
        .map_err(CliError::plain)?;
    let publ = b
        .session
        .declare_publisher(bench_key(&b.robot, "ping"))
        .wait()
        .map_err(CliError::plain)?;
    std::thread::sleep(Duration::from_millis(300));
    let bytes = match payload {
        PingPayload::Frame => {
            let img = image::RgbImage::from_fn(320, 240, |x, y| image::Rgb([x as u8, y as u8, 9]));
            msg::encode(&Image::from_rgb(Header::now("camera"), &img))
        }
        PingPayload::Scan => msg::encode(&LaserScan {
            header: Header::now("laser"),
            angle_min: -2.356,
            angle_max: 2.356,
            angle_increment: 0.004_363,
            time_increment: 0.0,
            scan_time: 0.025,
            range_min: 0.023,
            range_max: 30.0,
            ranges: (0..1081).map(|i| 1.0 + (i % 97) as f32 * 0.1).collect(),
            intensities: vec![],
        }),
        PingPayload::Grid => {
            let g = beobot_map::grid::OccupancyGrid::new(64, 64, 0.15, nalgebra::Point2::origin())
                .map_err(CliError::plain)?;
            let r = beobot_map::ros::RosOccupancyGrid::from_grid(&g).map_err(CliError::plain)?;
            msg::encode(&msg::OccupancyGrid {
                header: Header::now("base_link"),
                info: r.info,
                data: r.data,
            })
        }
    }
    .map_err(CliError::plain)?;
    let period = Duration::from_secs_f64(1.0 / rate.clamp(0.01, 100_000.0));
    let mut rtts = Vec::new();
    let mut lost = 0u64;
    let total = Instant::now();
    for _ in 0..count {
        let t0 = Instant::now();
        publ.put(bytes.clone()).wait().map_err(CliError::plain)?;
        match sub.recv_timeout(Duration::from_secs(2)) {
            Ok(Some(_)) => rtts.push(t0.elapsed().as_secs_f64() * 1e3),
            _ => lost += 1,
        }
        std::thread::sleep(period.saturating_sub(t0.elapsed()));
    }
    let elapsed = total.elapsed().as_secs_f64();
    rtts.sort_by(f64::total_cmp);
    let pct = |p: f64| {
        rtts.get(((rtts.len() as f64 - 1.0) * p).round() as usize)
            .copied()
    };
    let mut out = JsonLines::open(None)?;
    print(
        &mut out,
        json!({"summary": {"payload": format!("{payload:?}").to_lowercase(), "bytes": bytes.len(),
               "count": count, "lost": lost,
               "rtt_p50_ms": pct(0.5), "rtt_p99_ms": pct(0.99),
               "hop_p50_ms": pct(0.5).map(|x| x / 2.0), "hop_p99_ms": pct(0.99).map(|x| x / 2.0),
               "throughput_mb_s": (rtts.len() as f64 * bytes.len() as f64 * 2.0) / elapsed / 1e6}}),
    )?;
    b.close();
    Ok(())
}
