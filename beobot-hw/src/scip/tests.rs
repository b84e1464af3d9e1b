use super::*;
use crate::stream::{decode_all, decode_chunked};
use proptest::prelude::*;

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/hw/hokuyo/").to_owned() + name)
        .unwrap()
}

#[test]
fn checksum_and_encodings() {
    assert_eq!(line_checksum(b"Hokuyo"), b'o');
    assert_eq!(line_checksum(b"99"), b'b');
    assert_eq!(line_checksum(b"PROT:SCIP 2.0"), b'N');
    assert_eq!(
        line_checksum(b"SCSP:Initial(600[rpm])<-Default setting by user"),
        b'A'
    );
    let mut v = Vec::new();
    decode_values(b"JUGn", 4, &mut v).unwrap();
    assert_eq!(v, [6_968_830]);
    assert!(decode_values(b"0~0", 3, &mut v).is_err());
    assert!(decode_values(b"00", 3, &mut v).is_err());
    assert_eq!(v.len(), 1);
    assert_eq!(encode_values(&[1234], 2).unwrap(), b"CB");
    assert!(encode_values(&[4096], 2).is_err());
}

#[test]
fn command_builders() {
    let e = |c: Command| String::from_utf8(encode_command(&c, None).unwrap()).unwrap();
    assert_eq!(e(Command::Version), "VV\n");
    assert_eq!(e(Command::Parameters), "PP\n");
    assert_eq!(e(Command::Status), "II\n");
    assert_eq!(e(Command::LaserOn), "BM\n");
    assert_eq!(e(Command::Quit), "QT\n");
    assert_eq!(e(Command::Reset), "RS\n");
    assert_eq!(e(Command::Time(TimeSync::Enter)), "TM0\n");
    assert_eq!(e(Command::Time(TimeSync::Query)), "TM1\n");
    assert_eq!(e(Command::Time(TimeSync::Leave)), "TM2\n");
    assert_eq!(e(Command::MotorSpeed(0)), "CR00\n");
    assert_eq!(e(Command::BitRate(115_200)), "SS115200\n");
    assert_eq!(e(Command::HighSensitivity(true)), "HS1\n");
    let r = ScanRequest {
        start_step: 0,
        end_step: 1080,
        cluster: 1,
        interval: 0,
        scans: 1,
    };
    assert_eq!(e(Command::Scan(ScanKind::Me, r)), "ME0000108001001\n");
    assert_eq!(e(Command::Scan(ScanKind::Ms, r)), "MS0000108001001\n");
    assert_eq!(e(Command::Scan(ScanKind::Gs, r)), "GS0000108001\n");
    assert!(encode_command(&Command::MotorSpeed(11), None).is_err());
    assert!(
        encode_command(
            &Command::Scan(ScanKind::Gd, ScanRequest::steps(10, 5)),
            None
        )
        .is_err()
    );
    assert!(encode_command(&Command::Version, Some("bad;tag")).is_err());
    assert!(encode_command(&Command::Version, Some("12345678901234567")).is_err());
}

/// Replies of a whole `.rx.bin` session, checking every block decoded cleanly.
fn session(name: &str) -> Vec<Reply> {
    let bytes = fixture(name);
    let (replies, s) = decode_all(ScipFramer::default(), &bytes);
    assert_eq!(s.skipped_bytes, 0, "{name}: {s:?}");
    assert_eq!(
        (s.bad_checksum, s.truncated, s.malformed),
        (0, 0, 0),
        "{name}"
    );
    assert_eq!(s.message_bytes, bytes.len() as u64);
    for r in &replies {
        if let ReplyBody::Params(ps) = &r.body {
            assert!(ps.iter().all(|p| p.checksum_ok), "{name}: {r:?}");
        }
    }
    replies
}

fn scan(replies: &[Reply]) -> &Scan {
    replies
        .iter()
        .find_map(|r| {
            if let ReplyBody::Scan(s) = &r.body {
                Some(s)
            } else {
                None
            }
        })
        .unwrap()
}

#[test]
fn urg_04lx_session() {
    let r = session("example_urg_04lx.rx.bin");
    let echoes: Vec<&str> = r.iter().map(|r| r.echo.as_str()).collect();
    assert_eq!(
        echoes,
        [
            "VV",
            "VV",
            "PP",
            "II",
            "BM",
            "CR00",
            "VV",
            "PP",
            "II",
            "GD0044072501"
        ]
    );
    assert_eq!(r[4].status.as_str(), "02");
    assert_eq!(r[5].status.as_str(), "03");
    assert_eq!(r[3].param("TIME"), Some("6A5404"));
    assert_eq!(r[8].param("TIME"), Some("6A55F8")); // the II just before the GD
    assert_eq!(
        ScanGeometry::from_reply(&r[2]).unwrap(),
        ScanGeometry::URG_04LX
    );
    let s = scan(&r);
    assert_eq!(s.distances_mm.len(), 682);
    assert_eq!(s.timestamp_ms, 6_968_830);
    assert_eq!(u32::from_str_radix("6A55F8", 16).unwrap(), 6_968_824);
    assert_eq!(s.distances_mm[..4], [392, 392, 391, 385]);
    assert_eq!(s.distances_mm.iter().min(), Some(&0));
    assert_eq!(s.distances_mm.iter().max(), Some(&4166));
    let rd = s.readings(&ScanGeometry::URG_04LX).unwrap();
    assert_eq!(rd[0].range, Range::Meters(0.392));
    assert!(
        (f64::from(rd[0].angle_rad) - (44.0f64 - 384.0) * std::f64::consts::TAU / 1024.0).abs()
            < 1e-6
    );
    assert!(rd.iter().any(|x| x.range == Range::Error(0)));
}

#[test]
fn utm_30lx_session() {
    let r = session("example_utm_30lx.rx.bin");
    assert_eq!(r.len(), 11);
    assert_eq!(r[9].echo, "ME0000108001101");
    assert_eq!(
        (r[9].status.as_str(), &r[9].body),
        ("00", &ReplyBody::Empty)
    );
    assert_eq!(r[10].echo, "ME0000108001100");
    assert_eq!(r[10].status.as_str(), "99");
    assert_eq!(r[5].status.as_str(), "04");
    assert_eq!(
        ScanGeometry::from_reply(&r[2]).unwrap(),
        ScanGeometry::UTM_30LX
    );
    let s = scan(&r);
    assert_eq!(s.kind, ScanKind::Me);
    assert_eq!(s.request.scans, 0);
    assert_eq!(s.timestamp_ms, 4_821_609);
    assert_eq!((s.distances_mm.len(), s.intensities.len()), (1081, 1081));
    assert_eq!((s.distances_mm[0], s.intensities[0]), (45, 1809));
    assert_eq!((s.distances_mm[1], s.intensities[1]), (48, 1780));
    let rd = s.readings(&ScanGeometry::UTM_30LX).unwrap();
    assert!((rd[0].angle_rad + 135f32.to_radians()).abs() < 1e-6);
    assert!((rd[1080].angle_rad - 135f32.to_radians()).abs() < 1e-6);
    assert_eq!(rd[0].range, Range::Meters(0.045));
}

#[test]
fn uxm_30lx_e_session() {
    let r = session("example_uxm_30lx_e.rx.bin");
    let times: Vec<u32> = r
        .iter()
        .filter_map(|r| {
            if let ReplyBody::Time(t) = r.body {
                Some(t)
            } else {
                None
            }
        })
        .collect();
    assert_eq!(times.len(), 10);
    // "+1 ms per request" is approximate: the sensor answered two queries in the same ms.
    assert_eq!(
        times,
        [
            3_292_603, 3_292_604, 3_292_605, 3_292_606, 3_292_607, 3_292_607, 3_292_608, 3_292_609,
            3_292_610, 3_292_611
        ]
    );
    assert_eq!(
        ScanGeometry::from_reply(r.iter().find(|r| r.echo == "PP").unwrap()).unwrap(),
        ScanGeometry::UXM_30LX_E
    );
    let bm = r.iter().find(|r| r.echo == "BM").unwrap();
    assert_eq!(bm.status.as_str(), "00");
    let s = scan(&r);
    assert_eq!(s.distances_mm.len(), 761);
    assert_eq!(s.timestamp_ms, 3_293_169);
    assert_eq!(s.distances_mm[..4], [353, 353, 588, 1311]);
}

#[test]
fn corrupt_data_line_is_a_bad_checksum() {
    let mut bytes = fixture("example_urg_04lx.rx.bin");
    let n = bytes.len();
    bytes[n - 40] ^= 0x01; // inside the last data line of the GD block
    let (replies, s) = decode_all(ScipFramer::default(), &bytes);
    assert_eq!(replies.len(), 9);
    assert_eq!(s.bad_checksum, 1);
    // cut the stream: the last block is truncated
    let (replies, s) = decode_all(
        ScipFramer::default(),
        &fixture("example_urg_04lx.rx.bin")[..n - 100],
    );
    assert_eq!((replies.len(), s.truncated), (9, 1));
}

fn arb_scan() -> impl Strategy<Value = Reply> {
    (
        prop::sample::select(vec![
            ScanKind::Md,
            ScanKind::Ms,
            ScanKind::Gd,
            ScanKind::Gs,
            ScanKind::Me,
        ]),
        0u16..1200,
        0u16..300,
        0u8..4,
        0u32..16_777_216,
        any::<u64>(),
    )
        .prop_map(|(kind, start, len, cluster, ts, seed)| {
            let mut request = ScanRequest {
                start_step: start,
                end_step: start + len,
                cluster,
                interval: 0,
                scans: 0,
            };
            if kind.continuous() {
                request.interval = (seed % 10) as u8;
                request.scans = (seed % 100) as u8;
            }
            let max = if kind.width() == 2 { 4096 } else { 262_144 };
            let n = request.value_count();
            let vals = |k: u64| {
                (0..n)
                    .map(|i| ((seed.wrapping_mul(k + i as u64 * 2_654_435_761)) >> 20) as u32 % max)
                    .collect::<Vec<_>>()
            };
            let cmd =
                String::from_utf8(encode_command(&Command::Scan(kind, request), None).unwrap())
                    .unwrap();
            Reply {
                echo: cmd.trim_end().to_owned(),
                status: Status(if kind.continuous() { *b"99" } else { *b"00" }),
                body: ReplyBody::Scan(Scan {
                    kind,
                    request,
                    timestamp_ms: ts,
                    distances_mm: vals(1),
                    intensities: if kind == ScanKind::Me {
                        vals(7)
                    } else {
                        vec![]
                    },
                }),
            }
        })
}

fn arb_reply() -> impl Strategy<Value = Reply> {
    let params =
        proptest::collection::vec(("[A-Z]{4}", "[ -9;-~]{0,30}"), 0..6).prop_map(|kv| Reply {
            echo: "II".into(),
            status: Status(*b"00"),
            body: ReplyBody::Params(
                kv.into_iter()
                    .map(|(key, value)| Param {
                        key,
                        value,
                        checksum_ok: true,
                    })
                    .collect(),
            ),
        });
    let time = (0u32..16_777_216).prop_map(|t| Reply {
        echo: "TM1".into(),
        status: Status(*b"00"),
        body: ReplyBody::Time(t),
    });
    let status = "[0-9A-Z]{2}".prop_map(|s| Reply {
        echo: "BM".into(),
        status: Status([s.as_bytes()[0], s.as_bytes()[1]]),
        body: ReplyBody::Empty,
    });
    prop_oneof![arb_scan(), params, time, status]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn reply_round_trip(r in arb_reply()) {
        let bytes = encode_reply(&r).unwrap();
        prop_assert_eq!(parse_reply(&bytes).unwrap(), r.clone());
        let (m, s) = decode_all(ScipFramer::default(), &bytes);
        prop_assert_eq!(m, vec![r]);
        prop_assert_eq!(s.skipped_bytes, 0);
    }

    #[test]
    fn stream_any_bytes_any_chunks(data in proptest::collection::vec(prop_oneof![any::<u8>(), Just(b'\n'), Just(b'G'), Just(b'0')], 0..400), chunk in 1usize..50) {
        let whole = decode_all(ScipFramer::default(), &data);
        prop_assert_eq!(&whole, &decode_chunked(ScipFramer::default(), &data, &[chunk, 3]));
        prop_assert_eq!(whole.1.message_bytes + whole.1.skipped_bytes, data.len() as u64);
    }

    #[test]
    fn real_session_any_chunks(chunk in 1usize..300, cut in 0usize..7814, flip in 0usize..7814) {
        let mut bytes = fixture("example_utm_30lx.rx.bin");
        bytes[flip] ^= 0x04;
        bytes.truncate(cut.max(1));
        prop_assert_eq!(decode_all(ScipFramer::default(), &bytes), decode_chunked(ScipFramer::default(), &bytes, &[chunk]));
    }
}

#[test]
fn garbage_megabyte_in_linear_time() {
    // Issue 18: 1 MB of `A` rescanned up to 32 KiB at every byte; lines of `AB` without an
    // empty line did the same once per line.
    for unit in [&b"A"[..], b"AB\n", b"GD0000076801\n00P\n"] {
        let data: Vec<u8> = unit.iter().copied().cycle().take(1 << 20).collect();
        let t = std::time::Instant::now();
        let (m, s) = decode_all(ScipFramer::default(), &data);
        assert!(m.is_empty());
        assert_eq!(s.skipped_bytes, data.len() as u64);
        assert!(
            t.elapsed().as_secs_f64() < 5.0,
            "{unit:?}: {:?}",
            t.elapsed()
        );
        // Chunked pushes must not rescan either.
        let t = std::time::Instant::now();
        assert_eq!(
            decode_chunked(ScipFramer::default(), &data, &[7, 1, 100]).1,
            s
        );
        assert!(
            t.elapsed().as_secs_f64() < 5.0,
            "{unit:?} chunked: {:?}",
            t.elapsed()
        );
    }
}

#[test]
fn max_block_bounds() {
    assert!(ScipFramer::with_max_block(0).is_err());
    assert!(ScipFramer::with_max_block(usize::MAX).is_err());
    let f = ScipFramer::with_max_block(100).unwrap();
    assert_eq!(f.max_block(), 100);
    // A block longer than the limit loses its echo line; the next block decodes.
    let mut data = b"PP\n00P\n".to_vec();
    data.extend(std::iter::repeat_n(b"ARES:1440;O\n".as_slice(), 10).flatten());
    data.extend(b"\nBM\n00P\n\n");
    let (m, s) = decode_all(f, &data);
    assert_eq!(m.len(), 1, "{m:?}");
    assert_eq!(m[0].echo, "BM");
    assert_eq!(s.message_bytes + s.skipped_bytes, data.len() as u64);
}

/// A PP reply with the UTM-30LX values, one of them replaced.
fn pp_with(key: &str, value: &str) -> Reply {
    let mut params: Vec<Param> = [
        ("DMIN", "23"),
        ("DMAX", "60000"),
        ("ARES", "1440"),
        ("AMIN", "0"),
        ("AMAX", "1080"),
        ("AFRT", "540"),
    ]
    .iter()
    .map(|(k, v)| Param {
        key: (*k).into(),
        value: (*v).into(),
        checksum_ok: true,
    })
    .collect();
    for p in &mut params {
        if p.key == key {
            p.value = value.into();
        }
    }
    let bytes = encode_reply(&Reply {
        echo: "PP".into(),
        status: Status(*b"00"),
        body: ReplyBody::Params(params),
    })
    .unwrap();
    parse_reply(&bytes).unwrap()
}

#[test]
fn nonsense_geometry_is_refused() {
    assert_eq!(
        ScanGeometry::from_reply(&pp_with("AFRT", "540")).unwrap(),
        ScanGeometry::UTM_30LX
    );
    // Issue 18: AFRT 4294967295 gave bearings of -2.7e10 rad.
    let bad = [
        ("AFRT", "4294967295", "AFRT"),
        ("AFRT", "1440", "AFRT"),
        ("ARES", "0", "ARES"),
        ("ARES", "4294967295", "ARES"),
        ("ARES", "1000", "AMAX"),
        ("AMAX", "10000", "AMAX"),
        ("AMIN", "1081", "AMIN"),
        ("DMIN", "60001", "DMIN"),
        ("DMAX", "4294967295", "DMAX"),
    ];
    for (key, value, what) in bad {
        assert!(
            matches!(ScanGeometry::from_reply(&pp_with(key, value)), Err(HwError::OutOfRange { what: w, .. }) if w == what),
            "{key}={value}"
        );
    }
    for (key, value) in [
        ("AFRT", "-1"),
        ("ARES", "1e3"),
        ("DMAX", "99999999999"),
        ("AMIN", ""),
    ] {
        assert!(
            matches!(
                ScanGeometry::from_reply(&pp_with(key, value)),
                Err(HwError::Malformed { .. })
            ),
            "{key}={value}"
        );
    }
}

#[test]
fn readings_check_geometry_and_steps() {
    let scan = |start, end, cluster, n| Scan {
        kind: ScanKind::Gd,
        request: ScanRequest {
            start_step: start,
            end_step: end,
            cluster,
            interval: 0,
            scans: 0,
        },
        timestamp_ms: 0,
        distances_mm: vec![1000; n],
        intensities: vec![],
    };
    let g = ScanGeometry::UTM_30LX;
    let mut hand = g;
    hand.afrt = u32::MAX;
    assert!(scan(0, 10, 1, 11).readings(&hand).is_err());
    assert!(scan(0, 1081, 1, 1082).readings(&g).is_err());
    assert!(scan(0, 10, 1, 12).readings(&g).is_err());
    // Steps 538..=542 in clusters of 2: centers 538.5, 540.5 and the lone 542.
    let r = scan(538, 542, 2, 3).readings(&g).unwrap();
    let step = |s: f64| ((s - 540.0) * std::f64::consts::TAU / 1440.0) as f32;
    assert_eq!(
        r.iter().map(|x| x.angle_rad).collect::<Vec<_>>(),
        [step(538.5), step(540.5), step(542.0)]
    );
}
