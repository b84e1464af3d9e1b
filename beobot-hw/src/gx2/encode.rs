//! Reply encoding (the IMU side), for simulators and round-trip tests.

use super::{Gx2Reply, sum16};

/// Writes a reply as the IMU would (wired, checksum appended).
#[must_use]
pub fn encode_reply(r: &Gx2Reply) -> Vec<u8> {
    let mut v = encode_reply_body(r);
    let s = sum16(&v);
    v.extend(s.to_be_bytes());
    v
}

/// A reply without its checksum (as carried in ASPP packets).
#[must_use]
pub fn encode_reply_body(r: &Gx2Reply) -> Vec<u8> {
    let mut v = vec![r.command()];
    let f = |v: &mut Vec<u8>, xs: &[f32]| xs.iter().for_each(|x| v.extend(x.to_be_bytes()));
    let t = |v: &mut Vec<u8>, t: u32| v.extend(t.to_be_bytes());
    match r {
        Gx2Reply::RawAccelAngRate {
            accel: a,
            ang_rate: b,
            timer,
        }
        | Gx2Reply::AccelAngRate {
            accel_g: a,
            ang_rate_rad_s: b,
            timer,
        }
        | Gx2Reply::DeltaAngleVelocity {
            delta_angle_rad: a,
            delta_velocity_g_s: b,
            timer,
        } => {
            f(&mut v, a);
            f(&mut v, b);
            t(&mut v, *timer);
        }
        Gx2Reply::ContinuousSet { command, timer } => {
            v.push(*command);
            t(&mut v, *timer);
        }
        Gx2Reply::Orientation { m, timer, .. } => {
            f(&mut v, m);
            t(&mut v, *timer);
        }
        Gx2Reply::Magnetometer {
            mag_gauss: a,
            timer,
        }
        | Gx2Reply::Bias { bias: a, timer, .. } => {
            f(&mut v, a);
            t(&mut v, *timer);
        }
        Gx2Reply::AccelAngRateOrientation {
            accel_g,
            ang_rate_rad_s,
            m,
            timer,
        } => {
            f(&mut v, accel_g);
            f(&mut v, ang_rate_rad_s);
            f(&mut v, m);
            t(&mut v, *timer);
        }
        Gx2Reply::AccelAngRateMag {
            accel_g: a,
            ang_rate_rad_s: b,
            mag_gauss: c,
            timer,
            ..
        }
        | Gx2Reply::DeltaAngleVelocityMag {
            delta_angle_rad: a,
            delta_velocity_g_s: b,
            mag_gauss: c,
            timer,
        } => {
            f(&mut v, a);
            f(&mut v, b);
            f(&mut v, c);
            t(&mut v, *timer);
        }
        Gx2Reply::AccelAngRateMagOrientation {
            accel_g,
            ang_rate_rad_s,
            mag_gauss,
            m,
            timer,
        } => {
            f(&mut v, accel_g);
            f(&mut v, ang_rate_rad_s);
            f(&mut v, mag_gauss);
            f(&mut v, m);
            t(&mut v, *timer);
        }
        Gx2Reply::Euler {
            roll_rad,
            pitch_rad,
            yaw_rad,
            timer,
        } => {
            f(&mut v, &[*roll_rad, *pitch_rad, *yaw_rad]);
            t(&mut v, *timer);
        }
        Gx2Reply::EulerAngRate {
            roll_rad,
            pitch_rad,
            yaw_rad,
            ang_rate_rad_s,
            timer,
        } => {
            f(&mut v, &[*roll_rad, *pitch_rad, *yaw_rad]);
            f(&mut v, ang_rate_rad_s);
            t(&mut v, *timer);
        }
        Gx2Reply::NonVolatile { quantity, timer } => {
            v.extend(quantity.to_be_bytes());
            t(&mut v, *timer);
        }
        Gx2Reply::Temperatures { raw, timer } => {
            raw.iter().for_each(|x| v.extend(x.to_be_bytes()));
            t(&mut v, *timer);
        }
        Gx2Reply::EepromWord { value, .. } => v.extend(value.to_be_bytes()),
        Gx2Reply::FirmwareVersion { version } => v.extend(version.to_be_bytes()),
        Gx2Reply::DeviceId { selector, text } => {
            v.push(*selector);
            let mut b = text.as_bytes().to_vec();
            b.resize(16, b' ');
            v.extend(&b[..16]);
        }
    }
    v
}
