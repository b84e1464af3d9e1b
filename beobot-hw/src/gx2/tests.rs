use super::*;
use crate::stream::{decode_all, decode_chunked};
use proptest::prelude::*;

fn capture() -> Vec<u8> {
    std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../testdata/hw/microstrain_3dmgx2/gx2_wireless_capture.bin"
    ))
    .unwrap()
}

#[test]
fn wireless_capture() {
    let bytes = capture();
    assert_eq!(bytes.len(), 255);
    let (m, s) = decode_all(AsppFramer, &bytes);
    assert_eq!(m.len(), 2, "{m:?}");
    assert_eq!(
        (s.bad_checksum, s.truncated, s.malformed),
        (1, 1, 0),
        "{s:?}"
    );
    assert_eq!(s.message_bytes, 17 + 88);
    assert_eq!(s.skipped_bytes, 255 - 17 - 88);
    assert_eq!(
        m[0].reply,
        Gx2Reply::ContinuousSet {
            command: 0xCC,
            timer: 1_591_127_737
        }
    );
    let r = &m[1];
    assert_eq!((r.node, r.lqi, r.rssi), (95, 0x26, 0xD4));
    let Gx2Reply::AccelAngRateMagOrientation {
        accel_g,
        ang_rate_rad_s,
        mag_gauss,
        m: mat,
        timer,
    } = &r.reply
    else {
        panic!("{r:?}")
    };
    let close = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 6e-6);
    assert!(close(accel_g, &[0.98420, 0.03649, -0.07558]), "{accel_g:?}");
    assert!(
        close(ang_rate_rad_s, &[-0.009153, -0.028526, -0.006695]),
        "{ang_rate_rad_s:?}"
    );
    assert!(mag_gauss.iter().all(|x| x.is_nan()));
    assert!(close(
        mat,
        &[
            0.25420, 0.13190, -0.95811, -0.69071, 0.71820, -0.08439, 0.67698, 0.68323, 0.27367
        ]
    ));
    assert_eq!(*timer, 1_591_520_953);
    assert!((r.reply.timer_s().unwrap() - 80.949).abs() < 1e-3);
    // The wired equivalent computed in the doc: same payload, checksum 26 C0.
    let wired = encode_reply(&r.reply);
    assert_eq!(wired.len(), 79);
    assert_eq!(wired[77..], [0x26, 0xC0]);
    assert_eq!(
        encode_reply(&m[0].reply),
        [0xC4, 0xCC, 0x5E, 0xD6, 0xAE, 0xB9, 0x04, 0x2B]
    );
    // Re-encoding the packet gives the captured bytes back.
    assert_eq!(encode_aspp_reply(&m[0]), bytes[12..29]);
    assert_eq!(encode_aspp_reply(r)[..], bytes[117..205]);
}

#[test]
fn command_bytes() {
    assert_eq!(Gx2Command::AccelAngRate.encode(), [0xC2]);
    assert_eq!(Gx2Command::AccelAngRateOrientation.encode(), [0xC8]);
    assert_eq!(Gx2Command::AccelAngRateMagOrientation.encode(), [0xCC]);
    assert_eq!(Gx2Command::EulerAngRate.encode(), [0xCF]);
    assert_eq!(Gx2Command::StabilisedAccelAngRateMag.encode(), [0xD2]);
    assert_eq!(
        Gx2Command::SetContinuous(0).encode(),
        [0xC4, 0xC1, 0x29, 0x00]
    );
    assert_eq!(Gx2Command::StopContinuous.encode(), [0xFA]);
    assert_eq!(
        Gx2Command::ReadEeprom(0xFCA2).encode(),
        [0xE5, 0x00, 0xFC, 0xA2]
    );
    assert_eq!(
        Gx2Command::WriteEeprom {
            address: 0xFCA2,
            value: 512
        }
        .encode(),
        [0xE4, 0xC1, 0x29, 0x00, 0xFC, 0xA2, 0x02, 0x00]
    );
    assert_eq!(Gx2Command::WriteAccelBias([0.0; 3]).encode().len(), 15);
    assert_eq!(Gx2Command::DeviceId(2).encode(), [0xEA, 0x02]);
    // reply length rule: 1 + 4 floats·n + 4 + 2
    assert_eq!(reply_len(0xC2), Some(1 + 24 + 6));
    assert_eq!(reply_len(0xC8), Some(1 + 60 + 6));
    assert_eq!(reply_len(0xCE), Some(1 + 12 + 6));
}

#[test]
fn euler_of_identity_and_yaw() {
    assert_eq!(
        euler_from_matrix(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
        [0.0, 0.0, 0.0]
    );
    let (s, c) = 0.5f32.sin_cos();
    let e = euler_from_matrix(&[c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0]);
    assert!((e[2] - 0.5).abs() < 1e-6 && e[0].abs() < 1e-7 && e[1].abs() < 1e-7);
}

fn f3() -> impl Strategy<Value = [f32; 3]> {
    [-100f32..100.0, -100f32..100.0, -100f32..100.0]
}

fn f9() -> impl Strategy<Value = [f32; 9]> {
    proptest::collection::vec(-1f32..1.0, 9).prop_map(|v| std::array::from_fn(|i| v[i]))
}

fn arb_reply() -> impl Strategy<Value = Gx2Reply> {
    prop_oneof![
        (f3(), f3(), any::<u32>()).prop_map(|(a, b, timer)| Gx2Reply::RawAccelAngRate {
            accel: a,
            ang_rate: b,
            timer
        }),
        (f3(), f3(), any::<u32>()).prop_map(|(a, b, timer)| Gx2Reply::AccelAngRate {
            accel_g: a,
            ang_rate_rad_s: b,
            timer
        }),
        (f3(), f3(), any::<u32>()).prop_map(|(a, b, timer)| Gx2Reply::DeltaAngleVelocity {
            delta_angle_rad: a,
            delta_velocity_g_s: b,
            timer
        }),
        (any::<u8>(), any::<u32>())
            .prop_map(|(command, timer)| Gx2Reply::ContinuousSet { command, timer }),
        (any::<bool>(), f9(), any::<u32>()).prop_map(|(update, m, timer)| Gx2Reply::Orientation {
            update,
            m,
            timer
        }),
        (f3(), any::<u32>()).prop_map(|(a, timer)| Gx2Reply::Magnetometer {
            mag_gauss: a,
            timer
        }),
        (f3(), f3(), f9(), any::<u32>()).prop_map(|(a, b, m, timer)| {
            Gx2Reply::AccelAngRateOrientation {
                accel_g: a,
                ang_rate_rad_s: b,
                m,
                timer,
            }
        }),
        (
            prop::sample::select(vec![0xC9u8, 0xCA, 0xCD]),
            f3(),
            any::<u32>()
        )
            .prop_map(|(command, bias, timer)| Gx2Reply::Bias {
                command,
                bias,
                timer
            }),
        (any::<bool>(), f3(), f3(), f3(), any::<u32>()).prop_map(|(stabilised, a, b, c, timer)| {
            Gx2Reply::AccelAngRateMag {
                stabilised,
                accel_g: a,
                ang_rate_rad_s: b,
                mag_gauss: c,
                timer,
            }
        }),
        (f3(), f3(), f3(), f9(), any::<u32>()).prop_map(|(a, b, c, m, timer)| {
            Gx2Reply::AccelAngRateMagOrientation {
                accel_g: a,
                ang_rate_rad_s: b,
                mag_gauss: c,
                m,
                timer,
            }
        }),
        (f3(), any::<u32>()).prop_map(|(e, timer)| Gx2Reply::Euler {
            roll_rad: e[0],
            pitch_rad: e[1],
            yaw_rad: e[2],
            timer
        }),
        (f3(), f3(), any::<u32>()).prop_map(|(e, b, timer)| Gx2Reply::EulerAngRate {
            roll_rad: e[0],
            pitch_rad: e[1],
            yaw_rad: e[2],
            ang_rate_rad_s: b,
            timer
        }),
        (any::<u16>(), any::<u32>())
            .prop_map(|(quantity, timer)| Gx2Reply::NonVolatile { quantity, timer }),
        (any::<[u16; 4]>(), any::<u32>())
            .prop_map(|(raw, timer)| Gx2Reply::Temperatures { raw, timer }),
        (f3(), f3(), f3(), any::<u32>()).prop_map(|(a, b, c, timer)| {
            Gx2Reply::DeltaAngleVelocityMag {
                delta_angle_rad: a,
                delta_velocity_g_s: b,
                mag_gauss: c,
                timer,
            }
        }),
        (any::<bool>(), any::<u16>())
            .prop_map(|(write, value)| Gx2Reply::EepromWord { write, value }),
        any::<u32>().prop_map(|version| Gx2Reply::FirmwareVersion { version }),
        (0u8..4, "[ -~]{16}").prop_map(|(selector, text)| Gx2Reply::DeviceId { selector, text }),
    ]
}

proptest! {
    #[test]
    fn wired_round_trip(r in arb_reply()) {
        let bytes = encode_reply(&r);
        prop_assert_eq!(Some(bytes.len()), reply_len(r.command()));
        prop_assert_eq!(parse_reply(&bytes).unwrap(), r.clone());
        let (m, s) = decode_all(Gx2Framer, &bytes);
        prop_assert_eq!((m, s.skipped_bytes), (vec![r], 0));
    }

    #[test]
    fn aspp_round_trip(r in arb_reply(), node in any::<u16>(), lqi in any::<u8>(), rssi in any::<u8>()) {
        let p = AsppReply { node, lqi, rssi, reply: r };
        let bytes = encode_aspp_reply(&p);
        prop_assert_eq!(parse_aspp_reply(&bytes).unwrap(), p.clone());
        let mut stream = vec![0xAA, 0x21, 0x13];
        stream.extend(&bytes);
        let (m, s) = decode_all(AsppFramer, &stream);
        prop_assert_eq!((m, s.skipped_bytes), (vec![p], 3));
    }

    #[test]
    fn streams_any_bytes_any_chunks(data in proptest::collection::vec(prop_oneof![any::<u8>(), Just(0xAAu8), Just(0x07), Just(0x00), Just(0xCE)], 0..300), chunk in 1usize..40) {
        // Random bytes can decode to NaN floats (NaN != NaN): compare the debug text.
        let w = decode_all(Gx2Framer, &data);
        prop_assert_eq!(format!("{w:?}"), format!("{:?}", decode_chunked(Gx2Framer, &data, &[chunk, 1])));
        prop_assert_eq!(w.1.message_bytes + w.1.skipped_bytes, data.len() as u64);
        let a = decode_all(AsppFramer, &data);
        prop_assert_eq!(format!("{a:?}"), format!("{:?}", decode_chunked(AsppFramer, &data, &[chunk, 2])));
        prop_assert_eq!(a.1.message_bytes + a.1.skipped_bytes, data.len() as u64);
    }

    #[test]
    fn capture_any_chunks(chunk in 1usize..64) {
        let bytes = capture();
        // NaN magnetometer values: compare the debug text (NaN != NaN).
        prop_assert_eq!(format!("{:?}", decode_all(AsppFramer, &bytes)), format!("{:?}", decode_chunked(AsppFramer, &bytes, &[chunk])));
    }
}
