//! No public function of the crate panics on extreme but representable values (0, negative,
//! NaN, ±∞, 1e30, the integer limits) or on arbitrary bytes: each returns a value or the
//! crate's [`HwError`], and what it returns is finite where the function promises numbers.

use beobot_hw::HwError;
use beobot_hw::beopilot::{self, BoardCommand, SonarParams, sonar_distances_m};
use beobot_hw::gx2::{self, Gx2Command};
use beobot_hw::io::MessageReader;
use beobot_hw::nmea::{self, NmeaFramer};
use beobot_hw::odometry::{Integration, Odometry, Pose2, WheelOdometryParams, integrate};
use beobot_hw::pni::{self, PniFrame};
use beobot_hw::sabertooth::{self, SabertoothCommand};
use beobot_hw::scip::{
    self, Command, Reply, ReplyBody, Scan, ScanGeometry, ScanKind, ScanRequest, ScipFramer, Status,
    TimeSync,
};
use proptest::prelude::*;

fn f64x() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(-1.0),
        Just(1.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e30),
        Just(-1e30),
        Just(f64::MAX),
        Just(f64::MIN),
        Just(f64::MIN_POSITIVE),
        Just(4_294_967_295.0),
        any::<f64>(),
        -1e6..1e6,
    ]
}

fn f32x() -> impl Strategy<Value = f32> {
    f64x().prop_map(|v| v as f32)
}

fn u32x() -> impl Strategy<Value = u32> {
    prop_oneof![
        Just(0),
        Just(1),
        Just(u32::MAX),
        Just(u32::MAX - 1),
        any::<u32>()
    ]
}

fn u16x() -> impl Strategy<Value = u16> {
    prop_oneof![
        Just(0),
        Just(9999),
        Just(10_000),
        Just(u16::MAX),
        any::<u16>()
    ]
}

fn usizex() -> impl Strategy<Value = usize> {
    prop_oneof![
        Just(0),
        Just(1),
        Just(usize::MAX),
        Just(u32::MAX as usize),
        0..100usize
    ]
}

fn bytes() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(any::<u8>(), 0..200)
}

fn request() -> impl Strategy<Value = ScanRequest> {
    (u16x(), u16x(), any::<u8>(), any::<u8>(), any::<u8>()).prop_map(
        |(start_step, end_step, cluster, interval, scans)| ScanRequest {
            start_step,
            end_step,
            cluster,
            interval,
            scans,
        },
    )
}

fn geometry() -> impl Strategy<Value = ScanGeometry> {
    (u32x(), u32x(), u32x(), u32x(), u32x(), u32x()).prop_map(
        |(dmin_mm, dmax_mm, ares, amin, amax, afrt)| ScanGeometry {
            dmin_mm,
            dmax_mm,
            ares,
            amin,
            amax,
            afrt,
        },
    )
}

fn scan_kind() -> impl Strategy<Value = ScanKind> {
    prop::sample::select(vec![
        ScanKind::Md,
        ScanKind::Ms,
        ScanKind::Gd,
        ScanKind::Gs,
        ScanKind::Me,
    ])
}

fn params() -> impl Strategy<Value = WheelOdometryParams> {
    (f64x(), f64x(), f64x(), f64x(), any::<bool>(), any::<bool>()).prop_map(
        |(ticks_per_meter, wheel_base_m, left_sign, right_sign, swap_sides, mid)| {
            WheelOdometryParams {
                ticks_per_meter,
                wheel_base_m,
                left_sign,
                right_sign,
                swap_sides,
                integration: if mid {
                    Integration::Midpoint
                } else {
                    Integration::NewHeading
                },
            }
        },
    )
}

fn pose() -> impl Strategy<Value = Pose2> {
    (f64x(), f64x(), f64x()).prop_map(|(x_m, y_m, theta_rad)| Pose2 {
        x_m,
        y_m,
        theta_rad,
    })
}

fn finite_pose(p: &Pose2) -> bool {
    p.x_m.is_finite() && p.y_m.is_finite() && p.theta_rad.is_finite()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn parsers_take_any_bytes(b in bytes(), start in any::<u8>(), width in usizex()) {
        let _ = scip::parse_reply(&b);
        let mut out = Vec::new();
        let _ = scip::decode_values(&b, width, &mut out);
        let _ = gx2::parse_reply(&b);
        let _ = gx2::parse_reply_body(&b);
        let _ = gx2::parse_aspp_reply(&b);
        let _ = nmea::parse_sentence(&b);
        let _ = nmea::parse_decimal(&b);
        let _ = pni::parse_tcm2(&b);
        if let Ok(f) = pni::parse_frame(&b) {
            let _ = pni::parse_message(&f);
        }
        let _ = pni::parse_message(&PniFrame { id: start, payload: b.clone() });
        let _ = beopilot::parse_payload(start, &b);
        if let Some(p) = b.first_chunk::<4>() {
            let _ = sabertooth::parse_packet(p);
        }
        let _ = SabertoothCommand::from_code(start, b.first().copied().unwrap_or(0));
        if let Ok(r) = scip::parse_reply(&b) {
            let _ = scip::encode_reply(&r);
        }
        if let Ok(r) = gx2::parse_reply(&b) {
            let _ = gx2::encode_reply(&r);
            let _ = r.timer_s();
        }
    }

    #[test]
    fn scip_builders_take_extremes(r in request(), kind in scan_kind(), v in u32x(), motor in any::<u8>(), tag in ".{0,20}", values in proptest::collection::vec(u32x(), 0..20), width in usizex()) {
        let _ = r.value_count();
        for cmd in [Command::Scan(kind, r), Command::MotorSpeed(motor), Command::BitRate(v), Command::Time(TimeSync::Query), Command::Scip20] {
            let _ = scip::encode_command(&cmd, Some(&tag));
        }
        let _ = scip::encode_values(&values, width);
        let scan = Scan { kind, request: r, timestamp_ms: v, distances_mm: values.clone(), intensities: values.clone() };
        let reply = Reply { echo: tag.clone(), status: Status([motor, motor]), body: ReplyBody::Scan(scan) };
        let _ = scip::encode_reply(&reply);
        let _ = scip::encode_reply(&Reply { echo: tag, status: Status(*b"00"), body: ReplyBody::Time(v) });
    }

    #[test]
    fn scan_geometry_takes_extremes(g in geometry(), r in request(), kind in scan_kind(), values in proptest::collection::vec(u32x(), 0..20), step in f64x()) {
        let _ = g.angle_rad(step);
        let scan = Scan { kind, request: r, timestamp_ms: 0, distances_mm: values, intensities: vec![] };
        match (g.validate(), scan.readings(&g)) {
            (Err(e), Err(f)) => prop_assert_eq!(e, f),
            (Err(_), Ok(_)) => prop_assert!(false, "readings on an invalid geometry"),
            (Ok(()), Ok(rd)) => {
                // Valid geometry: every bearing within one revolution of straight ahead.
                for x in rd {
                    prop_assert!(x.angle_rad.is_finite() && x.angle_rad.abs() <= std::f32::consts::TAU);
                }
            }
            (Ok(()), Err(_)) => {}
        }
    }

    #[test]
    fn framer_limits_take_extremes(n in usizex()) {
        if let Ok(f) = ScipFramer::with_max_block(n) {
            prop_assert!(f.max_block() == n && n <= scip::MAX_BLOCK_LIMIT);
        }
        if let Ok(f) = NmeaFramer::with_max_len(n) {
            prop_assert!(f.max_len() == n && n <= nmea::MAX_SENTENCE_LIMIT);
        }
        // A buffer size from a parameter: clamped, never an allocation failure.
        let _ = MessageReader::new(std::io::empty(), ScipFramer::default(), n);
        let _ = pni::encode_frame(0, &vec![0; n.min(5000)]);
    }

    #[test]
    fn odometry_takes_extremes(p in params(), start in pose(), dl in f64x(), dr in f64x(), l in any::<i32>(), r in any::<i32>(), dt in f64x()) {
        match integrate(start, dl, dr, &p) {
            Ok(q) => prop_assert!(finite_pose(&q)),
            Err(e) => {
                let range = matches!(e, HwError::OutOfRange { .. });
                prop_assert!(range, "{:?}", e);
            }
        }
        if let Ok(mut o) = Odometry::new(p, start) {
            prop_assert!(o.update(0, 0, dt).is_ok());
            let before = o;
            match o.update(l, r, dt) {
                Ok(s) => {
                    prop_assert!(finite_pose(&s.pose));
                    prop_assert!(s.v_mps.is_finite() && s.omega_rad_s.is_finite());
                }
                Err(_) => prop_assert_eq!(o, before),
            }
        }
    }

    #[test]
    fn motor_commands_take_extremes(s in f32x(), v in any::<i8>(), c in any::<u8>(), addr in any::<u8>(), clock in f64x(), sound in f64x(), ticks in proptest::collection::vec(u32x(), 0..8)) {
        for m in [SabertoothCommand::motor1_speed(s), SabertoothCommand::motor2_speed(s)] {
            prop_assert_eq!(m.is_ok(), s.is_finite());
            if let Ok(m) = m {
                prop_assert!(sabertooth::encode_packet(128, m).is_ok());
            }
        }
        let _ = SabertoothCommand::min_voltage(s);
        prop_assert_eq!(BoardCommand::motor_value(s).is_ok(), s.is_finite());
        for cmd in [BoardCommand::SetMotor1(v), BoardCommand::SetMotor2(v), BoardCommand::RcChannel(c)] {
            let _ = cmd.encode();
        }
        for cmd in [SabertoothCommand::Motor1(c), SabertoothCommand::Deadband(c), SabertoothCommand::SerialTimeout(c)] {
            let _ = sabertooth::encode_packet(addr, cmd);
        }
        let p = SonarParams { clock_hz: clock, speed_of_sound_mps: sound };
        if let Ok(d) = sonar_distances_m(&ticks, &p) {
            prop_assert!(d.iter().all(|x| x.is_finite()));
        }
    }

    #[test]
    fn gx2_and_pni_builders_take_extremes(a in f32x(), b in f32x(), w in any::<u16>(), n in any::<u8>(), node in any::<u16>(), m in proptest::collection::vec(f32x(), 9)) {
        for cmd in [Gx2Command::WriteAccelBias([a, b, a]), Gx2Command::CaptureGyroBias(w), Gx2Command::SetContinuous(n), Gx2Command::WriteEeprom { address: w, value: w }, Gx2Command::DeviceId(n)] {
            let _ = cmd.encode();
            let _ = gx2::encode_aspp_command(node, &cmd);
        }
        let mut mat = [0f32; 9];
        mat.copy_from_slice(&m);
        let _ = gx2::euler_from_matrix(&mat);
        let reading = pni::Tcm2Reading { heading_deg: Some(f64::from(a)), pitch_deg: Some(f64::from(b)), ..Default::default() };
        let _ = pni::parse_tcm2(pni::encode_tcm2(&reading).trim_end().as_bytes());
    }
}
