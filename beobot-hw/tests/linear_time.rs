//! Every framer decodes garbage in linear time: its throughput on hostile or noisy input
//! (one byte repeated, every byte value repeated, random bytes, a sync pattern declaring the
//! largest frame, valid frames interleaved with garbage, frames cut at every position) stays
//! within a small factor of its throughput on valid data of the same size.
//!
//! Timing is by wall clock, so the bound is generous: garbage may take 10× the time per byte
//! of valid data, or 100 ns per byte (10 MB/s), whichever is larger. The quadratic resynchronisation this
//! guards against cost 10⁴–10⁶ ns per byte on these sizes.

use std::time::{Duration, Instant};

use beobot_hw::beopilot::{BoardFramer, BoardReply, MotorStatus};
use beobot_hw::gx2::{AsppFramer, Gx2Framer, encode_reply};
use beobot_hw::nmea::NmeaFramer;
use beobot_hw::pni::{Component, PniFramer, PniMessage, Tcm2Framer, Tcm2Reading, encode_tcm2};
use beobot_hw::sabertooth::{SabertoothCommand, SabertoothFramer, encode_packet};
use beobot_hw::scip::ScipFramer;
use beobot_hw::stream::{Framer, decode_all};

/// Bytes per timed input.
const N: usize = 256 * 1024;
/// Bytes per input of the every-byte-value case (256 of them).
const PER_VALUE: usize = 4 * 1024;

fn fixture(path: &str) -> Vec<u8> {
    std::fs::read(format!(
        "{}/../testdata/hw/{path}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// `unit` repeated to exactly `n` bytes.
fn repeat_to(unit: &[u8], n: usize) -> Vec<u8> {
    unit.iter().copied().cycle().take(n).collect()
}

/// Deterministic pseudo-random bytes (xorshift64).
fn random(n: usize, mut s: u64) -> Vec<u8> {
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 24) as u8
        })
        .collect()
}

/// Fastest of five decodes (the others absorb scheduling noise on a shared machine).
fn time<F: Framer + Clone>(f: &F, inputs: &[Vec<u8>]) -> Duration {
    (0..5)
        .map(|_| {
            let t = Instant::now();
            for d in inputs {
                let (_, s) = decode_all(f.clone(), d);
                assert_eq!(s.message_bytes + s.skipped_bytes, d.len() as u64);
            }
            t.elapsed()
        })
        .min()
        .unwrap_or_default()
}

fn ns_per_byte(t: Duration, bytes: usize) -> f64 {
    t.as_secs_f64() * 1e9 / bytes.max(1) as f64
}

/// The garbage cases every framer gets, plus the framer's own hostile `patterns`.
fn check<F: Framer + Clone>(name: &str, f: F, valid_unit: &[u8], patterns: &[&[u8]]) {
    let valid = repeat_to(valid_unit, N);
    let (m, _) = decode_all(f.clone(), &valid);
    assert!(!m.is_empty(), "{name}: the valid input decodes");
    let mut cases: Vec<(String, Vec<Vec<u8>>)> = vec![
        (
            "every byte value repeated".into(),
            (0..=255u8).map(|b| vec![b; PER_VALUE]).collect(),
        ),
        (
            "random bytes".into(),
            vec![random(N, 0x9E37_79B9_7F4A_7C15)],
        ),
    ];
    // Valid frames cut at every length, back to back.
    let mut cut = Vec::new();
    'outer: for k in 0..valid_unit.len() {
        for &b in &valid_unit[..k] {
            cut.push(b);
            if cut.len() == N {
                break 'outer;
            }
        }
    }
    cases.push(("frames cut at every position".into(), vec![cut]));
    // Valid frames with random junk between them.
    let mut mixed = Vec::new();
    let junk = random(N, 7);
    let mut j = 0;
    while mixed.len() < N {
        mixed.extend_from_slice(valid_unit);
        let k = usize::from(junk[j % N]) % 40;
        mixed.extend_from_slice(&junk[j % N..(j % N + k).min(N)]);
        j += 97;
    }
    mixed.truncate(N);
    cases.push(("valid frames and garbage".into(), vec![mixed]));
    for p in patterns {
        cases.push((
            format!("pattern {:?}", &p[..p.len().min(8)]),
            vec![repeat_to(p, N)],
        ));
    }
    for (what, inputs) in cases {
        let bytes: usize = inputs.iter().map(Vec::len).sum();
        // A load burst on a shared machine can slow one measurement: measure valid and garbage
        // again, up to three times, before calling it a failure (a quadratic decoder fails
        // every time, by orders of magnitude).
        let mut last = (0.0, 0.0);
        let ok = (0..3).any(|_| {
            let base = ns_per_byte(time(&f, std::slice::from_ref(&valid)), N);
            let ns = ns_per_byte(time(&f, &inputs), bytes);
            last = (base, ns);
            ns <= (10.0 * base).max(100.0)
        });
        let (base, ns) = last;
        eprintln!(
            "{name}: valid {:.0} MB/s, {what}: {:.0} MB/s",
            1e3 / base,
            1e3 / ns
        );
        assert!(
            ok,
            "{name}, {what}: {ns:.1} ns/byte against {base:.1} ns/byte on valid data"
        );
    }
}

#[test]
fn scip_is_linear() {
    let valid = fixture("hokuyo/example_utm_30lx.rx.bin");
    let long_lines: Vec<u8> = [b"GD".as_slice(), &[b'0'; 62], b"\n"].concat();
    check(
        "scip",
        ScipFramer::default(),
        &valid,
        &[b"A", b"AB\n", b"MD0000108001000\n00P\n", &long_lines, b"\n"],
    );
}

#[test]
fn pni_is_linear() {
    let mut valid = Vec::new();
    for k in 0..20u8 {
        let m = PniMessage::Data {
            components: vec![
                Component::HeadingDeg(f32::from(k) * 10.0),
                Component::PitchDeg(1.5),
                Component::Distortion(k % 2 == 0),
            ],
        };
        let f = beobot_hw::pni::message_frame(&m).unwrap();
        valid.extend(beobot_hw::pni::encode_frame(f.id, &f.payload).unwrap());
    }
    check(
        "pni",
        PniFramer::new(),
        &valid,
        &[&[0x05], &[0x0F, 0xFF, 0x01], &[0x10, 0x00, 0x05], &[0x01]],
    );
}

#[test]
fn tcm2_is_linear() {
    let w = Tcm2Reading {
        heading_deg: Some(328.3),
        pitch_deg: Some(-1.2),
        temperature_c: Some(22.3),
        ..Tcm2Reading::default()
    };
    let valid = encode_tcm2(&w).into_bytes();
    let long: Vec<u8> = [b"$C".as_slice(), &[b'1'; 200]].concat();
    check("tcm2", Tcm2Framer, &valid, &[b"$", b"$C", &long]);
}

#[test]
fn nmea_is_linear() {
    let valid = fixture("gps_nmea/bu353s4.log");
    let long: Vec<u8> = [b"$GPGGA,".as_slice(), &[b'1'; 300]].concat();
    check(
        "nmea",
        NmeaFramer::default(),
        &valid,
        &[b"$", b"$GP", &long, b"$GPGGA,1*00\r"],
    );
}

#[test]
fn gx2_is_linear() {
    let cap = fixture("microstrain_3dmgx2/gx2_wireless_capture.bin");
    let (packets, _) = decode_all(AsppFramer, &cap);
    let aspp: Vec<u8> = packets
        .iter()
        .flat_map(beobot_hw::gx2::encode_aspp_reply)
        .collect();
    let wired: Vec<u8> = packets
        .iter()
        .flat_map(|p| encode_reply(&p.reply))
        .collect();
    check("gx2 wired", Gx2Framer, &wired, &[&[0xCC], &[0xC8, 0]]);
    let aspp_sync = [0xAA, 0x07, 0x00, 0x00, 0x5F, 78];
    check("gx2 aspp", AsppFramer, &aspp, &[&[0xAA], &aspp_sync]);
}

#[test]
fn boards_are_linear() {
    let st = MotorStatus {
        rc_pulse_us: [1500; 7],
        emergency: 0,
        remote_mode: 1,
        motor1: 64,
        motor2: 96,
        left_ticks: -2,
        right_ticks: 70_000,
        battery_uv: None,
    };
    let mut valid = beobot_hw::beopilot::encode_reply(&BoardReply::Status(st), true);
    valid.extend(beobot_hw::beopilot::encode_reply(
        &BoardReply::Sonar {
            ticks: vec![1000, 2000, 3000, 4000, 5000],
        },
        false,
    ));
    check(
        "boards",
        BoardFramer,
        &valid,
        &[&[107, 26], &[97, 64], &[0, 32]],
    );
    let mut sab = Vec::new();
    for s in [0u8, 64, 127] {
        sab.extend(encode_packet(128, SabertoothCommand::Motor1(s)).unwrap());
    }
    check(
        "sabertooth",
        SabertoothFramer,
        &sab,
        &[&[128], &[130, 0, 0]],
    );
}
