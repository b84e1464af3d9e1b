use super::*;
use crate::stream::{decode_all, decode_chunked};
use proptest::prelude::*;

fn p(s: &str) -> Result<Sentence, crate::HwError> {
    parse_sentence(s.as_bytes())
}

#[test]
fn checksum_example() {
    // Spec example of the doc (§3.1).
    let s =
        p("$GPGGA,030719.000,3747.0873,S,17518.8938,E,1,08,1.1,59.9,M,23.7,M,,0000*7D").unwrap();
    assert_eq!(s.checksum, Checksum::Valid);
    let Body::Gga(g) = s.body else { panic!() };
    assert_eq!(
        g.time,
        Some(UtcTime {
            hour: 3,
            minute: 7,
            second: 19.0
        })
    );
    assert_eq!(g.lat_deg, Some(-(37.0 + 47.0873 / 60.0)));
    assert_eq!(g.lon_deg, Some(175.0 + 18.8938 / 60.0));
    assert_eq!(g.quality, Some(1));
    assert_eq!(g.hdop, Some(1.1));
    assert_eq!(g.altitude_m, Some(59.9));
    assert_eq!(g.geoid_separation_m, Some(23.7));
    assert_eq!(g.dgps_age_s, None);
    assert_eq!(g.dgps_station, Some(0));
    assert!(matches!(
        p("$GPGGA,030719.000,3747.0873,S,17518.8938,E,1,08,1.1,59.9,M,23.7,M,,0000*7E"),
        Err(crate::HwError::BadChecksum {
            computed: 0x7D,
            received: 0x7E
        })
    ));
    // lower-case hex accepted; three-digit junk is malformed
    assert!(p("$GPGSA,A,1,,,,,,,,,,,,,,,*1e").is_ok());
    assert!(matches!(
        p("$GPGSA,A,1,,,,,,,,,,,,,,,*1E4"),
        Err(crate::HwError::Malformed { .. })
    ));
}

/// Regression: fuzz target `nmea` found a u64 overflow (a panic with overflow checks) on a
/// coordinate with 20+ digits.
#[test]
fn long_number_is_malformed_not_a_panic() {
    assert!(p("$GPRMC,000344.03,A,480800000000000000000000008.9992,N,,,,,,,,").is_err());
    assert_eq!(
        parse::decimal(b"123456789012345"),
        Some(123_456_789_012_345.0)
    );
    assert_eq!(parse::decimal(b"1234567890123456"), None);
}

#[test]
fn coordinates_by_decimal_point() {
    let s = p("$GPGLL,00207.2822,W,4134.49821229,N,,,").unwrap();
    let _ = s; // lon/lat order of GLL is lat first: check explicitly below
    let s = p("$GPGLL,4134.49821229,N,00207.2822,W,123519,A").unwrap();
    let Body::Gll(g) = s.body else { panic!() };
    assert_eq!(s.checksum, Checksum::Missing);
    assert!((g.lat_deg.unwrap() - (41.0 + 34.49821229 / 60.0)).abs() < 1e-12);
    assert!((g.lon_deg.unwrap() + 2.12137).abs() < 1e-7);
    assert_eq!(g.valid, Some(true));
    // Decimal degrees sent instead of ddmm: minutes >= 60 → malformed.
    assert!(p("$GPGLL,37.352387,N,121.953086,W,,A").is_err());
}

#[test]
fn rmc_variants() {
    // 11 fields (pre-2.3), 12 (mode), 13 (nav status); empty course.
    let old = p("$GPRMC,225446,A,4916.45,N,12311.12,W,000.5,054.7,191194,020.3,E*68").unwrap();
    let Body::Rmc(r) = old.body else { panic!() };
    assert_eq!(
        r.date,
        Some(Date {
            year: 1994,
            month: 11,
            day: 19
        })
    );
    assert_eq!(r.mode, None);
    assert!((r.speed_mps.unwrap() - 0.5 * 1852.0 / 3600.0).abs() < 1e-12);
    assert!((r.magnetic_variation_rad.unwrap() - 20.3f64.to_radians()).abs() < 1e-12);
    let s = p("$GPRMC,081836,A,3751.65,S,14507.36,E,000.0,360.0,130998,011.3,E,A,S").unwrap();
    let Body::Rmc(r) = s.body else { panic!() };
    assert_eq!((r.mode, r.nav_status), (Some('A'), Some('S')));
    let lost = p("$GNRMC,081420.000,V,,,,,0.00,340.16,260514,,,N*58").unwrap();
    assert_eq!(lost.talker, Talker::Gnss);
    let Body::Rmc(r) = lost.body else { panic!() };
    assert_eq!(
        (r.valid, r.lat_deg, r.lon_deg, r.mode),
        (Some(false), None, None, Some('N'))
    );
}

#[test]
fn gsv_short_and_vtg_forms() {
    let s = p("$GPGSV,3,3,09,24,03,046,*47").unwrap();
    let Body::Gsv(g) = s.body else { panic!() };
    assert_eq!((g.total, g.number, g.in_view), (3, 3, Some(9)));
    assert_eq!(g.satellites.len(), 1);
    assert_eq!(g.satellites[0].prn, 24);
    assert_eq!(g.satellites[0].snr_db, None);
    assert!((g.satellites[0].azimuth_rad.unwrap() - 46f64.to_radians()).abs() < 1e-12);
    let v = p("$GPVTG,87.21,T,,M,0.12,N,0.2,K*5D").unwrap();
    let Body::Vtg(v) = v.body else { panic!() };
    assert!((v.course_true_rad.unwrap() - 87.21f64.to_radians()).abs() < 1e-12);
    assert_eq!(v.course_magnetic_rad, None);
    assert!((v.speed_mps.unwrap() - 0.12 * MPS_PER_KNOT).abs() < 1e-12);
    let short = p("$GPVTG,,T,,M,0.00,N*1B").unwrap();
    let Body::Vtg(v) = short.body else { panic!() };
    assert_eq!(v.speed_mps, Some(0.0));
    // Old 4-field form.
    let old = p("$GPVTG,054.7,034.4,005.5,010.2").unwrap();
    let Body::Vtg(v) = old.body else { panic!() };
    assert!((v.speed_mps.unwrap() - 5.5 * MPS_PER_KNOT).abs() < 1e-12);
    // Malformed GSV with a valid checksum (gp-320fw header): 2-field group.
    assert!(p("$GPGSV,3,3,12,2,40,16,00,090,*72").is_err());
}

#[test]
fn zda_and_other() {
    let s = p("$GPZDA,010203.05,06,07,2008,-08,30").unwrap();
    let Body::Zda(z) = s.body else { panic!() };
    assert_eq!(
        z.date,
        Some(Date {
            year: 2008,
            month: 7,
            day: 6
        })
    );
    assert_eq!((z.zone_hours, z.zone_minutes), (Some(-8), Some(30)));
    assert!((z.time.unwrap().second - 3.05).abs() < 1e-12);
    let t = p("$GNTXT,01,01,02,u-blox AG - www.u-blox.com*4E").unwrap();
    assert_eq!(
        t.body,
        Body::Other {
            kind: "TXT".into(),
            fields: 4
        }
    );
    let pm = p("$PMGNST,02.12,3,T,534,05.0,+03327,00*40").unwrap();
    assert_eq!(pm.talker, Talker::Proprietary);
}

#[test]
fn framer_splits_glued_sentences_and_counts() {
    let data = b"$GPGSA,A,1,,,,,,,,,,,,,,,*1E$GPGSA,A,1,,,,,,,,,,,,,,,*1E\r\n$GPGSV,3,1,11,23,87,270,$GPGSA,A,1,,,,,,,,,,,,,,,*1F\r\nfoo\n";
    let (m, s) = decode_all(NmeaFramer::default(), data);
    assert_eq!(m.len(), 2);
    assert_eq!(s.truncated, 1);
    assert_eq!(s.bad_checksum, 1);
    assert_eq!(s.skipped_bytes + s.message_bytes, data.len() as u64);
}

fn root() -> &'static str {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/hw/gps_nmea/")
}

/// gpsd's `.chk`: each sentence line followed by the JSON it produced.
fn gpsd_oracle(name: &str) -> Vec<(String, Vec<serde_json::Value>)> {
    let text = std::fs::read(format!("{}{name}.chk", root())).unwrap();
    let text = String::from_utf8_lossy(&text);
    let mut out: Vec<(String, Vec<serde_json::Value>)> = Vec::new();
    for line in text.lines() {
        if line.starts_with('{') {
            if let Some(last) = out.last_mut() {
                last.1.push(serde_json::from_str(line).unwrap());
            }
        } else if line.starts_with('$') {
            out.push((line.to_owned(), Vec::new()));
        }
    }
    out
}

const LOGS: [&str; 6] = [
    "bu353-glonass.log",
    "bu353s4.log",
    "et-332.log",
    "gp-320fw-2019-04-07-coldboot.log",
    "nd-1005.log",
    "nmea-fuzzy-cases.log",
];

#[test]
fn real_logs_match_gpsd() {
    let mut compared = 0;
    for name in LOGS {
        let bytes = std::fs::read(format!("{}{name}", root())).unwrap();
        let (sentences, stats) = decode_all(NmeaFramer::default(), &bytes);
        assert!(!sentences.is_empty(), "{name}");
        assert_eq!(
            stats.message_bytes + stats.skipped_bytes,
            bytes.len() as u64
        );
        for (line, json) in gpsd_oracle(name) {
            let Ok(s) = parse_sentence(line.trim_end().as_bytes()) else {
                continue;
            };
            let (lat, lon, time, fix) = match &s.body {
                Body::Gga(g) => (g.lat_deg, g.lon_deg, g.time, g.quality.unwrap_or(0) > 0),
                Body::Rmc(r) => (r.lat_deg, r.lon_deg, r.time, r.valid == Some(true)),
                Body::Gll(g) => (g.lat_deg, g.lon_deg, g.time, g.valid == Some(true)),
                _ => continue,
            };
            if !fix {
                continue;
            }
            let Some(tpv) = json.iter().find(|j| j["class"] == "TPV") else {
                continue;
            };
            let (la, lo) = (tpv["lat"].as_f64().unwrap(), tpv["lon"].as_f64().unwrap());
            assert!(
                (lat.unwrap() - la).abs() < 1e-8,
                "{name}: {line}: lat {lat:?} vs {la}"
            );
            assert!(
                (lon.unwrap() - lo).abs() < 1e-8,
                "{name}: {line}: lon {lon:?} vs {lo}"
            );
            if let (Some(t), Some(ts)) = (time, tpv["time"].as_str()) {
                // "YYYY-MM-DDThh:mm:ss.sssZ"
                let h: u8 = ts[11..13].parse().unwrap();
                let m: u8 = ts[14..16].parse().unwrap();
                let sec: f64 = ts[17..ts.len() - 1].parse().unwrap();
                assert_eq!((t.hour, t.minute), (h, m), "{name}: {line}");
                assert!((t.second - sec).abs() < 1e-6, "{name}: {line}");
                if let Body::Rmc(Rmc { date: Some(d), .. }) = &s.body {
                    assert_eq!(
                        format!("{:04}-{:02}-{:02}", d.year, d.month, d.day),
                        ts[..10]
                    );
                }
            }
            compared += 1;
        }
    }
    assert!(compared >= 80, "compared {compared}");
    // Every sentence gpsd accepted, we accept too.
    for name in LOGS {
        for (line, _) in gpsd_oracle(name) {
            if line == "$GPGSV,3,3,12,2,40,16,00,090,*72" {
                // The header's "malformed sentence with good checksum": gpsd takes it, we
                // reject a satellite group of 6 fields.
                assert!(parse_sentence(line.as_bytes()).is_err());
                continue;
            }
            assert!(
                parse_sentence(line.trim_end().as_bytes()).is_ok(),
                "{name}: {line}"
            );
        }
    }
}

#[test]
fn real_log_counters() {
    let count = |name: &str| {
        let bytes = std::fs::read(format!("{}{name}", root())).unwrap();
        decode_all(NmeaFramer::default(), &bytes).1
    };
    for name in [
        "bu353-glonass.log",
        "bu353s4.log",
        "nd-1005.log",
        "nmea-fuzzy-cases.log",
    ] {
        let s = count(name);
        assert_eq!(
            (s.bad_checksum, s.truncated, s.malformed),
            (0, 0, 0),
            "{name}"
        );
    }
    // The log's header says "35 sentences with wrong checksums, 11 with missing/odd checksum"
    // (46 broken). Sentences are glued and cut mid-line there, so the split between the
    // counters depends on where a sentence is taken to end; we reject 45 frames: 32 whose
    // `*hh` is wrong, 4 cut off by the next `$` without a checksum, 9 malformed (`*` followed
    // by junk, or a valid checksum over fields that do not parse, like the GSV of the header).
    let s = count("gp-320fw-2019-04-07-coldboot.log");
    assert_eq!(
        (s.bad_checksum, s.truncated, s.malformed),
        (32, 4, 9),
        "{s:?}"
    );
    assert_eq!(s.messages, 94);
    // et-332 interleaves non-NMEA text lines (skipped, not counted as frames) and has one GSA
    // cut by terminal escape codes inside its checksum (`*3<ESC>[H...3`): truncated.
    let s = count("et-332.log");
    assert_eq!(
        (s.bad_checksum, s.truncated, s.malformed),
        (0, 1, 0),
        "{s:?}"
    );
    assert!(s.skipped_bytes > 0);
}

fn arb_time() -> impl Strategy<Value = Option<UtcTime>> {
    proptest::option::of(
        (0u8..24, 0u8..60, 0u32..60000).prop_map(|(h, m, ms)| UtcTime {
            hour: h,
            minute: m,
            second: f64::from(ms) / 1000.0,
        }),
    )
}

fn arb_coord(max: u32) -> impl Strategy<Value = Option<f64>> {
    proptest::option::of(
        (0..max, 0u32..60_000_000, any::<bool>()).prop_map(|(d, um, neg)| {
            let v = f64::from(d) + f64::from(um) / 1e6 / 60.0;
            if neg { -v } else { v }
        }),
    )
}

fn dec2(max: u32) -> impl Strategy<Value = Option<f64>> {
    proptest::option::of((0..max).prop_map(|c| f64::from(c) / 100.0))
}

fn arb_body() -> impl Strategy<Value = Body> {
    let gga = (
        arb_time(),
        arb_coord(90),
        arb_coord(180),
        proptest::option::of(0u8..9),
        proptest::option::of(0u8..40),
        dec2(9999),
        dec2(900_000),
    )
        .prop_map(
            |(time, lat_deg, lon_deg, quality, satellites, hdop, altitude_m)| {
                Body::Gga(Gga {
                    time,
                    lat_deg,
                    lon_deg,
                    quality,
                    satellites,
                    hdop: hdop.map(|v| v as f32),
                    altitude_m,
                    ..Gga::default()
                })
            },
        );
    let rmc = (
        arb_time(),
        proptest::option::of(any::<bool>()),
        arb_coord(90),
        arb_coord(180),
        dec2(36000),
        proptest::option::of(prop::sample::select(vec!['A', 'D', 'N'])),
    )
        .prop_map(|(time, valid, lat_deg, lon_deg, course, mode)| {
            Body::Rmc(Rmc {
                time,
                valid,
                lat_deg,
                lon_deg,
                course_rad: course.map(f64::to_radians),
                date: Some(Date {
                    year: 2014,
                    month: 12,
                    day: 31,
                }),
                mode,
                ..Rmc::default()
            })
        });
    let gsa = (
        proptest::collection::vec(1u16..200, 0..12),
        proptest::option::of(1u8..4),
    )
        .prop_map(|(prns, fix_type)| {
            Body::Gsa(Gsa {
                selection: Some('A'),
                fix_type,
                prns,
                pdop: Some(1.5),
                ..Gsa::default()
            })
        });
    let gsv = proptest::collection::vec(
        (1u16..200, 0u8..91, 0u16..360, proptest::option::of(0u8..99)),
        0..5,
    )
    .prop_map(|sats| {
        Body::Gsv(Gsv {
            total: 3,
            number: 2,
            in_view: Some(12),
            satellites: sats
                .into_iter()
                .map(|(prn, e, a, snr_db)| SatInView {
                    prn,
                    elevation_rad: Some(f64::from(e).to_radians()),
                    azimuth_rad: Some(f64::from(a).to_radians()),
                    snr_db,
                })
                .collect(),
            signal_id: None,
        })
    });
    let zda = (arb_time(), 1u8..29, 1u8..13, 1990u16..2100).prop_map(|(time, day, month, year)| {
        Body::Zda(Zda {
            time,
            date: Some(Date { year, month, day }),
            zone_hours: Some(0),
            zone_minutes: Some(0),
        })
    });
    let gll = (arb_coord(90), arb_coord(180), arb_time()).prop_map(|(lat_deg, lon_deg, time)| {
        Body::Gll(Gll {
            lat_deg,
            lon_deg,
            time,
            valid: Some(true),
            mode: Some('A'),
        })
    });
    prop_oneof![gga, rmc, gsa, gsv, zda, gll]
}

fn close(a: &Body, b: &Body) -> bool {
    // Encoding rounds floats to the printed decimals: compare the text of both.
    let s = |body: &Body| {
        encode_sentence(&Sentence {
            talker: Talker::Gps,
            checksum: Checksum::Valid,
            body: body.clone(),
        })
        .unwrap()
    };
    s(a) == s(b)
}

proptest! {
    #[test]
    fn encode_decode_round_trip(body in arb_body()) {
        let s = Sentence { talker: Talker::Gnss, checksum: Checksum::Valid, body };
        let text = encode_sentence(&s).unwrap();
        let back = parse_sentence(text.trim_end().as_bytes()).unwrap();
        prop_assert_eq!(back.talker, s.talker);
        prop_assert!(close(&back.body, &s.body), "{} vs {:?}", text, back);
        // coordinates survive to 1e-8 degrees
        if let (Body::Gga(a), Body::Gga(b)) = (&back.body, &s.body) {
            prop_assert_eq!(a.lat_deg.is_some(), b.lat_deg.is_some());
            if let (Some(x), Some(y)) = (a.lat_deg, b.lat_deg) { prop_assert!((x - y).abs() < 1e-8); }
        }
    }

    #[test]
    fn stream_any_bytes_any_chunks(data in proptest::collection::vec(prop_oneof![any::<u8>(), Just(b'$'), Just(b','), Just(b'*'), Just(b'\n')], 0..400), chunk in 1usize..40) {
        let whole = decode_all(NmeaFramer::default(), &data);
        let chunked = decode_chunked(NmeaFramer::default(), &data, &[chunk, 1, 7]);
        prop_assert_eq!(&whole, &chunked);
        prop_assert_eq!(whole.1.message_bytes + whole.1.skipped_bytes, data.len() as u64);
    }

    #[test]
    fn real_log_any_chunks(chunk in 1usize..200) {
        let bytes = std::fs::read(format!("{}{}", root(), "gp-320fw-2019-04-07-coldboot.log")).unwrap();
        prop_assert_eq!(decode_all(NmeaFramer::default(), &bytes), decode_chunked(NmeaFramer::default(), &bytes, &[chunk]));
    }
}

#[test]
fn max_len_is_bounded() {
    assert!(NmeaFramer::with_max_len(0).is_err());
    assert!(NmeaFramer::with_max_len(usize::MAX).is_err());
    // 65 536 used to wrap the u16 comma offsets of the line scan.
    assert!(NmeaFramer::with_max_len(65_536).is_err());
    let f = NmeaFramer::with_max_len(MAX_SENTENCE_LIMIT).unwrap();
    assert_eq!(f.max_len(), MAX_SENTENCE_LIMIT);
    let line = b"$GPZDA,010203.05,06,07,2008,-08,30\r\n";
    let (m, s) = decode_all(NmeaFramer::with_max_len(20).unwrap(), line);
    assert!(m.is_empty());
    assert_eq!((s.malformed, s.skipped_bytes), (1, line.len() as u64));
}

#[test]
fn unencodable_sentences_are_refused() {
    let other = |fields| Sentence {
        talker: Talker::Gps,
        checksum: Checksum::Valid,
        body: Body::Other {
            kind: "TXT".into(),
            fields,
        },
    };
    assert_eq!(encode_sentence(&other(2)).unwrap(), "$GPTXT,,*4F\r\n");
    // usize::MAX fields used to loop until memory ran out.
    assert!(matches!(
        encode_sentence(&other(usize::MAX)),
        Err(crate::HwError::OutOfRange { .. })
    ));
    let bad_kind = Sentence {
        body: Body::Other {
            kind: "T*X".into(),
            fields: 1,
        },
        ..other(0)
    };
    assert!(encode_sentence(&bad_kind).is_err());
    let bad_talker = Sentence {
        talker: Talker::Other('$', '\n'),
        ..other(1)
    };
    assert!(encode_sentence(&bad_talker).is_err());
}
