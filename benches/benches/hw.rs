//! beobot-hw codecs on the real captures in testdata/hw: NMEA stream decoding against the
//! `nmea` crate on the same bytes, Hokuyo scan blocks (UTM-30LX ME 1081 steps, URG-04LX GD
//! 682 steps, and a 1081-step GD block built from the UTM distances), the 3DM-GX2 capture.

use std::hint::black_box;

use beobot_hw::gx2::AsppFramer;
use beobot_hw::nmea::NmeaFramer;
use beobot_hw::scip::{
    Reply, ReplyBody, Scan, ScanKind, ScanRequest, ScipFramer, Status, encode_reply, parse_reply,
};
use beobot_hw::stream::{StreamDecoder, decode_all};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/hw/");

const NMEA_LOGS: [&str; 6] = [
    "bu353-glonass.log",
    "bu353s4.log",
    "et-332.log",
    "gp-320fw-2019-04-07-coldboot.log",
    "nd-1005.log",
    "nmea-fuzzy-cases.log",
];

fn read(path: &str) -> Vec<u8> {
    std::fs::read(format!("{DIR}{path}")).unwrap()
}

fn nmea(c: &mut Criterion) {
    let mut all = Vec::new();
    for f in NMEA_LOGS {
        all.extend(read(&format!("gps_nmea/{f}")));
    }
    // The nmea crate parses one &str sentence at a time: give it the lines (split outside the
    // timed loop would favour it further; here it pays only for `lines()`, we pay for framing).
    let text = String::from_utf8_lossy(&all).into_owned();
    let mut g = c.benchmark_group("nmea_gpsd_logs");
    g.throughput(Throughput::Bytes(all.len() as u64));
    // Both sides count the sentences they accept and drop them (no result vector).
    g.bench_function(BenchmarkId::new("beobot_stream", all.len()), |b| {
        b.iter(|| {
            let mut d = StreamDecoder::new(NmeaFramer::default());
            d.push(black_box(&all));
            d.finish();
            let mut n = 0;
            while let Some(s) = d.next_message() {
                black_box(&s);
                n += 1;
            }
            n
        })
    });
    g.bench_function(BenchmarkId::new("nmea_crate_parse_str", all.len()), |b| {
        b.iter(|| {
            black_box(&text)
                .lines()
                .filter(|l| l.starts_with('$'))
                .filter(|l| nmea::parse_str(l).is_ok())
                .count()
        })
    });
    g.finish();
}

fn last_scan_block(bytes: &[u8]) -> &[u8] {
    // Blocks end in "\n\n"; the scan is the last block of each session.
    let end = bytes.len();
    let start = bytes[..end - 2]
        .windows(2)
        .rposition(|w| w == b"\n\n")
        .map_or(0, |p| p + 2);
    &bytes[start..end]
}

fn scip(c: &mut Criterion) {
    let utm = read("hokuyo/example_utm_30lx.rx.bin");
    let urg = read("hokuyo/example_urg_04lx.rx.bin");
    let me = last_scan_block(&utm).to_vec();
    let gd682 = last_scan_block(&urg).to_vec();
    let ReplyBody::Scan(s) = parse_reply(&me).unwrap().body else {
        panic!()
    };
    assert_eq!(s.distances_mm.len(), 1081);
    let gd1081 = encode_reply(&Reply {
        echo: "GD0000108001".into(),
        status: Status(*b"00"),
        body: ReplyBody::Scan(Scan {
            kind: ScanKind::Gd,
            request: ScanRequest {
                cluster: 1,
                ..ScanRequest::steps(0, 1080)
            },
            timestamp_ms: s.timestamp_ms,
            distances_mm: s.distances_mm.clone(),
            intensities: vec![],
        }),
    })
    .unwrap();
    let mut g = c.benchmark_group("scip_scan_block");
    for (name, block) in [
        ("utm30lx_me_1081_real", &me),
        ("utm30lx_gd_1081", &gd1081),
        ("urg04lx_gd_682_real", &gd682),
    ] {
        g.throughput(Throughput::Bytes(block.len() as u64));
        g.bench_function(BenchmarkId::new(name, block.len()), |b| {
            b.iter(|| parse_reply(black_box(block)).unwrap())
        });
    }
    g.throughput(Throughput::Bytes(utm.len() as u64));
    g.bench_function(BenchmarkId::new("utm30lx_session_stream", utm.len()), |b| {
        b.iter(|| decode_all(ScipFramer::default(), black_box(&utm)).0.len())
    });
    g.finish();
}

fn gx2(c: &mut Criterion) {
    let cap = read("microstrain_3dmgx2/gx2_wireless_capture.bin");
    let mut g = c.benchmark_group("gx2_wireless_capture");
    g.throughput(Throughput::Bytes(cap.len() as u64));
    g.bench_function(BenchmarkId::new("aspp_stream", cap.len()), |b| {
        b.iter(|| decode_all(AsppFramer, black_box(&cap)).0.len())
    });
    g.finish();
}

criterion_group!(benches, nmea, scip, gx2);
criterion_main!(benches);
