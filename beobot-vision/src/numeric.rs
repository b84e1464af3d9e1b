//! Small numeric helpers shared by the pixel loops.

/// `v.round() as i32`, bit for bit, without the libm call (`roundf` is not inlined on
/// baseline x86-64: it was a fifth of the road tracker's time).
#[inline]
pub(crate) fn round_i32(v: f32) -> i32 {
    if v.abs() < 8_388_608.0 {
        // Below 2^23 the truncation and the fraction v − trunc(v) are exact. Branch-free:
        // the fraction's sign is a coin flip along a line.
        let t = v as i32;
        let frac = v - t as f32;
        t + i32::from(frac >= 0.5) - i32::from(frac <= -0.5)
    } else {
        v.round() as i32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_i32_matches_round() {
        let cases = [
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            0.499_999_97,
            -0.499_999_97,
            239.5,
            8_388_607.5,
            8_388_608.0,
            -8_388_609.0,
            3e9,
            -3e9,
            f32::NAN,
            f32::INFINITY,
        ];
        for v in cases {
            assert_eq!(round_i32(v), v.round() as i32, "{v}");
        }
        let mut s = 1u32;
        for _ in 0..100_000 {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let v = f32::from_bits(s);
            assert_eq!(round_i32(v), v.round() as i32, "{v}");
        }
    }

    #[test]
    fn round_i32_on_the_descriptor_ranges() {
        // Orientation bins and quantised descriptor entries (non-negative, small).
        let mut x = 0.0f32;
        while x < 40.0 {
            for v in [x, f32::from_bits(x.to_bits() + 1), (x - 1e-6).max(0.0)] {
                assert_eq!(round_i32(v) as f32, v.round(), "{v}");
            }
            x += 0.125;
        }
        assert_eq!(round_i32(2.5), 3);
        assert_eq!(round_i32(0.499_999_97), 0);
    }
}
