//! Small numeric helpers shared by the pixel loops, and the checks every entry point uses
//! for sizes and float parameters taken from its input.

use crate::VisionError;

/// Element count `width × height × per_pixel` of a buffer of `elem_bytes`-byte values,
/// checked: [`VisionError::TooLarge`] when the count overflows `usize` or the buffer would
/// exceed `isize::MAX` bytes (the most a `Vec` can hold), instead of a panic or an abort.
pub(crate) fn checked_len(
    width: u32,
    height: u32,
    per_pixel: usize,
    elem_bytes: usize,
    what: &'static str,
) -> Result<usize, VisionError> {
    let n = (width as usize)
        .checked_mul(height as usize)
        .and_then(|n| n.checked_mul(per_pixel));
    match n {
        Some(n)
            if n.checked_mul(elem_bytes.max(1))
                .is_some_and(|b| b <= isize::MAX as usize) =>
        {
            Ok(n)
        }
        _ => Err(VisionError::TooLarge {
            width,
            height,
            reason: what,
        }),
    }
}

/// Most pixels a resampling function creates beyond its input's own count (2^28: 1 GiB of
/// f32). Shrinking, or growing up to the input's size, is always allowed; a larger target
/// from a tiny input (1×1 to `u32::MAX`×1) is refused instead of allocated.
pub(crate) const MAX_UPSAMPLED_PIXELS: usize = 1 << 28;

/// [`VisionError::TooLarge`] when a `dw × dh` target from a `sw × sh` source has more pixels
/// than both the source and [`MAX_UPSAMPLED_PIXELS`].
pub(crate) fn check_target(sw: u32, sh: u32, dw: u32, dh: u32) -> Result<(), VisionError> {
    let src = sw as usize * sh as usize;
    let dst = dw as usize * dh as usize;
    if dst > src.max(MAX_UPSAMPLED_PIXELS) {
        return Err(VisionError::TooLarge {
            width: dw,
            height: dh,
            reason: "resampling target above 2^28 pixels and larger than its input",
        });
    }
    Ok(())
}

/// `Ok(v)` when `v` (an `f32` or `f64`) is finite and in `[lo, hi]`, else
/// [`VisionError::InvalidParameter`] naming the field and its range.
pub(crate) fn in_range<T>(name: &'static str, v: T, lo: T, hi: T) -> Result<T, VisionError>
where
    T: Copy + PartialOrd + std::fmt::Display + Into<f64>,
{
    if v.into().is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(VisionError::InvalidParameter {
            name,
            reason: format!("must be finite and in [{lo}, {hi}], got {v}"),
        })
    }
}

/// `Ok(v)` when `lo <= v <= hi`, else [`VisionError::InvalidParameter`]: the bound on a count
/// that sizes memory or a loop.
pub(crate) fn count_in(
    name: &'static str,
    v: usize,
    lo: usize,
    hi: usize,
) -> Result<usize, VisionError> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(VisionError::InvalidParameter {
            name,
            reason: format!("must be in {lo}..={hi}, got {v}"),
        })
    }
}

/// `v.round() as i32`, bit for bit, without the libm call (`roundf` is not inlined on
/// baseline x86-64: it was a fifth of the road tracker's time).
#[inline]
#[cfg_attr(not(any(feature = "road", feature = "sift")), allow(dead_code))]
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

/// Largest argument of [`atan_small`] (0.4375, where fdlibm's argument reduction starts).
#[cfg_attr(not(feature = "road"), allow(dead_code))]
pub(crate) const ATAN_SMALL_MAX: f32 = 0.4375;

/// `x.atan()` for `|x| <` [`ATAN_SMALL_MAX`] without a libm call: the fdlibm `atanf`
/// polynomial (eleven odd terms; the reduction-free branch), inlined so that a loop calling it
/// keeps its values in registers. On that range it equals glibc's `atanf` (the same fdlibm
/// code) to the bit, every `f32` checked; other C libraries may round some arguments the other
/// way. Larger arguments go to `f32::atan`.
///
/// The polynomial and its coefficients are fdlibm's: Copyright (C) 1993 by Sun Microsystems,
/// Inc. All rights reserved. Developed at SunPro, a Sun Microsystems, Inc. business.
/// Permission to use, copy, modify, and distribute this software is freely granted, provided
/// that this notice is preserved.
#[inline]
#[cfg_attr(not(feature = "road"), allow(dead_code))]
pub(crate) fn atan_small(x: f32) -> f32 {
    const AT: [f32; 11] = [
        3.333_333_4e-1,
        -2.0e-1,
        1.428_571_5e-1,
        -1.111_111_04e-1,
        9.090_887e-2,
        -7.691_876e-2,
        6.661_073e-2,
        -5.833_570_3e-2,
        4.976_878e-2,
        -3.653_157e-2,
        1.628_582e-2,
    ];
    let ix = x.to_bits() & 0x7fff_ffff;
    if ix >= ATAN_SMALL_MAX.to_bits() {
        return x.atan();
    }
    if ix < 0x3100_0000 {
        // |x| < 2^-29: atan(x) rounds to x.
        return x;
    }
    let z = x * x;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    x - x * (s1 + s2)
}

/// Defines `fn $name` that runs the pixel loop `$body` (an `#[inline(always)]` function of
/// the same arguments) compiled for AVX2 when the CPU has it (detected at run time), as it
/// is otherwise: the same operations in the same order, so the same result either way (Rust
/// never fuses a multiply and an add on its own), with 8-lane vectors instead of SSE's 4.
/// Generic parameters go in the first brackets, the body's arguments for them in the second.
macro_rules! avx2_dispatch {
    (
        $(#[$attr:meta])*
        $vis:vis fn $name:ident [$($gen:tt)*] ($($arg:ident: $ty:ty),* $(,)?)
            => $body:ident [$($garg:tt)*];
    ) => {
        $(#[$attr])*
        $vis fn $name<$($gen)*>($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                #[target_feature(enable = "avx2")]
                #[allow(clippy::too_many_arguments)]
                fn avx2<$($gen)*>($($arg: $ty),*) {
                    $body::<$($garg)*>($($arg),*);
                }
                // SAFETY: the CPU supports AVX2, checked just above.
                #[allow(unsafe_code)]
                unsafe {
                    avx2::<$($garg)*>($($arg),*);
                }
                return;
            }
            $body::<$($garg)*>($($arg),*);
        }
    };
}
pub(crate) use avx2_dispatch;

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

    #[test]
    fn atan_small_is_atan_within_an_ulp() {
        // Every 61st f32 of [0, 0.4375) and a few beyond, both signs. On glibc the two agree
        // to the bit (the same fdlibm polynomial); the bound keeps the test portable.
        let ulps = |a: f32, b: f32| (a.to_bits() as i64 - b.to_bits() as i64).abs();
        let mut worst = 0;
        for b in (0..ATAN_SMALL_MAX.to_bits() + 1000).step_by(61) {
            for x in [f32::from_bits(b), -f32::from_bits(b)] {
                worst = worst.max(ulps(atan_small(x), x.atan()));
            }
        }
        assert!(worst <= 1, "{worst} ulps");
        assert_eq!(atan_small(0.0).to_bits(), 0.0f32.to_bits());
        assert_eq!(atan_small(-0.0).to_bits(), (-0.0f32).to_bits());
        assert!(atan_small(f32::NAN).is_nan());
        assert_eq!(atan_small(1.0), 1.0f32.atan());
    }
}
