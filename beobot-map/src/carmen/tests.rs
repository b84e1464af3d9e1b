use super::*;
use proptest::prelude::*;

fn read_all(text: &str) -> (Vec<Result<CarmenRecord, CarmenError>>, CarmenStats) {
    let mut r = CarmenReader::new(text.as_bytes());
    let v: Vec<_> = r.by_ref().collect();
    (v, r.stats())
}

#[test]
fn old_laser_line_fields() {
    let line = "FLASER 4 1.5 2 nan 81.83 0.1 0.2 0.3 1.1 1.2 1.3 32.9 pippo 33.0\n";
    let (v, s) = read_all(line);
    let Ok(CarmenRecord::Laser(l)) = &v[0] else {
        panic!("{v:?}")
    };
    assert_eq!(l.laser, LaserId::Front);
    assert_eq!(l.ranges.len(), 4);
    assert_eq!(&l.ranges[..2], &[1.5, 2.0]);
    assert!(l.ranges[2].is_nan());
    assert_eq!(
        l.laser_pose,
        CarmenPose {
            x: 0.1,
            y: 0.2,
            theta: 0.3
        }
    );
    assert_eq!(l.robot_pose.theta, 1.3);
    assert_eq!(
        (l.timestamp, l.host.as_str(), l.logger_timestamp),
        (32.9, "pippo", 33.0)
    );
    // 4 beams: 180° evenly, first at -90°, step 60°.
    assert!((l.start_angle + PI / 2.0).abs() < 1e-12);
    assert!((l.angular_resolution - PI / 3.0).abs() < 1e-12);
    assert_eq!(l.max_range, None);
    assert_eq!(
        s,
        CarmenStats {
            lines: 1,
            records: 1,
            ..Default::default()
        }
    );
}

#[test]
fn carmen_beam_geometry() {
    let d = PI / 180.0;
    for (n, start, step) in [
        (181, -90.0, 1.0),
        (180, -90.0, 1.0),
        (361, -90.0, 0.5),
        (360, -90.0, 0.5),
        (401, -50.0, 0.25),
        (400, -50.0, 0.25),
        (3, -90.0, 90.0),
    ] {
        let (a, s) = old_format_geometry(n);
        assert!(
            (a - start * d).abs() < 1e-12 && (s - step * d).abs() < 1e-12,
            "{n}"
        );
    }
    // Odd counts are symmetric about the forward axis.
    for n in [181, 361, 401, 5] {
        let (a, s) = old_format_geometry(n);
        assert!((a + (n - 1) as f64 * s / 2.0).abs() < 1e-9, "{n}");
    }
    let l = match &read_all("RLASER 180 ".to_string().as_str()).0.first() {
        Some(Err(e)) => e.clone(),
        other => panic!("{other:?}"),
    };
    assert_eq!(l.kind, CarmenErrorKind::MissingField("range"));
}

#[test]
fn robot_laser_odometry_and_params() {
    let text = "PARAM robot_frontlaser_offset -0.04 nohost 0\n\
                ROBOTLASER1 0 -1.5 3.0 0.0175 81.9 0.01 0 3 1 2 3 2 7 8 \
                0.1 0.2 0.3 1 2 3 0.5 0.1 1 1 0 100.5 b21 100.6\n\
                ODOM 1 2 0.5 0.3 0.1 0 10.0 host 10.1\n";
    let (v, s) = read_all(text);
    let v: Vec<CarmenRecord> = v.into_iter().map(Result::unwrap).collect();
    assert_eq!(
        v[0],
        CarmenRecord::Param {
            name: "robot_frontlaser_offset".into(),
            value: "-0.04".into()
        }
    );
    let CarmenRecord::Laser(l) = &v[1] else {
        panic!()
    };
    assert_eq!(l.ranges, vec![1.0, 2.0, 3.0]);
    assert_eq!((l.start_angle, l.angular_resolution), (-1.5, 0.0175));
    assert_eq!(l.max_range, Some(81.9));
    assert_eq!(l.laser_pose.x, 0.1);
    assert_eq!(l.robot_pose.theta, 3.0);
    assert_eq!(l.timestamp, 100.5);
    let CarmenRecord::Odometry(o) = &v[2] else {
        panic!()
    };
    assert_eq!((o.pose.x, o.pose.y, o.pose.theta), (1.0, 2.0, 0.5));
    assert_eq!((o.tv, o.rv, o.accel), (0.3, 0.1, 0.0));
    assert_eq!(s.records, 3);
    let scan = l.to_scan(0.03, 30.0).unwrap();
    assert_eq!(scan.angles.len(), 3);
    assert!((scan.angles[2] - (-1.5 + 2.0 * 0.0175) as f32).abs() < 1e-6);
    assert!(l.to_scan(-1.0, 30.0).is_err());
}

#[test]
fn malformed_lines_are_reported_and_skipped() {
    let text = "# header\n\nODOM 1 2\nFLASER 2 1 x 0 0 0 0 0 0 1 h 1\n\
                FLASER 99999999 1\nODOM 1 2 inf 0 0 0 1 h 1\nSYNC 1 2\n\
                ODOM 1 2 3 0 0 0 1 h 1\n";
    let (v, s) = read_all(text);
    let errors: Vec<(usize, CarmenErrorKind)> = v
        .iter()
        .filter_map(|r| r.as_ref().err().map(|e| (e.line, e.kind.clone())))
        .collect();
    assert_eq!(
        errors,
        vec![
            (3, CarmenErrorKind::MissingField("theta")),
            (4, CarmenErrorKind::BadNumber("range")),
            (5, CarmenErrorKind::TooManyBeams(99_999_999)),
            (6, CarmenErrorKind::BadNumber("theta")),
        ]
    );
    assert!(matches!(v.last(), Some(Ok(CarmenRecord::Odometry(_)))));
    assert_eq!(
        s,
        CarmenStats {
            lines: 8,
            records: 1,
            comments: 2,
            skipped: 1,
            malformed: 4
        }
    );
    // A message of the error names the line.
    assert_eq!(
        v[0].as_ref().unwrap_err().to_string(),
        "CARMEN log line 3: missing field theta"
    );
}

#[test]
fn over_long_and_binary_lines() {
    let mut text = vec![b'A'; MAX_LINE_BYTES + 10];
    text.extend(b"\n\xff\xfe\nODOM 1 2 3 0 0 0 1 h 1");
    let mut r = CarmenReader::new(&text[..]);
    let v: Vec<_> = r.by_ref().collect();
    assert_eq!(
        v[0].as_ref().unwrap_err().kind,
        CarmenErrorKind::LineTooLong
    );
    assert_eq!(v[1].as_ref().unwrap_err().kind, CarmenErrorKind::NotText);
    // The last line has no newline and is still read.
    assert!(matches!(v[2], Ok(CarmenRecord::Odometry(_))));
    assert_eq!(r.stats().lines, 3);
}

fn read_gz(name: &str) -> (Vec<CarmenRecord>, CarmenStats) {
    let path = format!("{}/../testdata/laser/{name}", env!("CARGO_MANIFEST_DIR"));
    let file = std::fs::File::open(path).unwrap();
    let gz = std::io::BufReader::new(flate2::read::GzDecoder::new(file));
    let mut r = CarmenReader::new(gz);
    let v = r.by_ref().collect::<Result<Vec<_>, _>>().unwrap();
    (v, r.stats())
}

#[test]
fn real_logs_read_completely() {
    // Counts of each message type, from the logs themselves (zcat | awk '{print $1}' | uniq -c).
    for (name, lasers, beams, odom, params, neff) in [
        ("intel-corrected.log.gz", 910, 180, 14_541, 2, 910),
        ("csail-corrected.log.gz", 406, 361, 2_394, 119, 406),
    ] {
        let (v, s) = read_gz(name);
        let count = |f: fn(&CarmenRecord) -> bool| v.iter().filter(|r| f(r)).count();
        assert_eq!(
            count(|r| matches!(r, CarmenRecord::Laser(_))),
            lasers,
            "{name}"
        );
        assert_eq!(
            count(|r| matches!(r, CarmenRecord::Odometry(_))),
            odom,
            "{name}"
        );
        assert_eq!(
            count(|r| matches!(r, CarmenRecord::Param { .. })),
            params,
            "{name}"
        );
        assert_eq!((s.skipped, s.comments, s.malformed), (neff, 2, 0), "{name}");
        for r in &v {
            if let CarmenRecord::Laser(l) = r {
                assert_eq!(l.ranges.len(), beams);
                assert!(l.ranges.iter().all(|r| (0.0..=81.92).contains(r)), "{name}");
            }
        }
    }
    // The first intel scan, checked against the log's text: 1.09 m first beam, pose
    // (0.600266, -0.0320327, -0.354665), time 32.9068.
    let (v, _) = read_gz("intel-corrected.log.gz");
    let first = v
        .iter()
        .find_map(|r| match r {
            CarmenRecord::Laser(l) => Some(l),
            _ => None,
        })
        .unwrap();
    assert_eq!(first.ranges[0], 1.09);
    assert_eq!(first.laser_pose.x, 0.600266);
    assert_eq!(first.laser_pose.theta, -0.354665);
    assert_eq!(first.timestamp, 32.9068);
}

proptest! {
    #[test]
    fn any_bytes_read_without_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let mut r = CarmenReader::new(&bytes[..]);
        let n = r.by_ref().count();
        let s = r.stats();
        prop_assert_eq!(n, s.records + s.malformed);
        prop_assert_eq!(s.lines, s.records + s.malformed + s.comments + s.skipped);
    }

    #[test]
    fn written_scans_read_back(
        ranges in prop::collection::vec(0.0f32..80.0, 1..400),
        pose in (-1e3f64..1e3, -1e3f64..1e3, -3.0f64..3.0),
        t in 0.0f64..1e9,
    ) {
        let mut line = format!("FLASER {}", ranges.len());
        for r in &ranges {
            line.push_str(&format!(" {r}"));
        }
        let (x, y, th) = pose;
        line.push_str(&format!(" {x} {y} {th} {x} {y} {th} {t} host {t}\n"));
        let (v, _) = read_all(&line);
        let Ok(CarmenRecord::Laser(l)) = &v[0] else { panic!("{v:?}") };
        prop_assert_eq!(&l.ranges, &ranges);
        prop_assert_eq!(l.laser_pose, CarmenPose { x, y, theta: th });
        prop_assert_eq!(l.timestamp, t);
    }
}
