//! Center-surround differences, their normalization and the conspicuity maps (Itti, Koch &
//! Niebur 1998; Itti & Koch 2001 for N(.)).

use super::{ChannelMaps, SaliencyParams, SubChannel, SurroundResampling};
use crate::normalize::{IterativeKernels, MAXNORM_MAX, Normalization, normalize_raw_with};
use crate::pool::Pool;
use crate::pyramid::{FloatImage, axis_taps, resize_bilinear_raw};

/// Resamples a map to `(dw, dh)`: exact block averaging for integer shrink factors,
/// bilinear otherwise.
pub(crate) fn resample(src: &FloatImage, dw: u32, dh: u32) -> FloatImage {
    let (w, h) = src.dimensions();
    let (w_, h_, dw_, dh_) = (w as usize, h as usize, dw as usize, dh as usize);
    let mut out = vec![0.0f32; dw_ * dh_];
    if w >= dw && h >= dh && w % dw == 0 && h % dh == 0 && (w > dw || h > dh) {
        let (fx, fy) = (w_ / dw_, h_ / dh_);
        let s = src.as_raw();
        let inv = 1.0 / (fx * fy) as f32;
        // Sum the `fy` rows of a block row first (whole-row adds vectorise), then the `fx`
        // columns once per output row.
        let mut acc = vec![0.0f32; w_];
        for (oy, orow) in out.chunks_exact_mut(dw_).enumerate() {
            acc.copy_from_slice(&s[oy * fy * w_..(oy * fy + 1) * w_]);
            for y in oy * fy + 1..(oy + 1) * fy {
                for (a, &v) in acc.iter_mut().zip(&s[y * w_..(y + 1) * w_]) {
                    *a += v;
                }
            }
            for (o, chunk) in orow.iter_mut().zip(acc.chunks_exact(fx)) {
                *o = chunk.iter().sum::<f32>() * inv;
            }
        }
    } else {
        resize_bilinear_raw(src.as_raw(), w_, h_, dw_, dh_, &mut out);
    }
    FloatImage::from_raw(dw, dh, out).expect("size")
}

/// A center-surround map brought to the map level as `BeobotBrainMT` does (INVT `rescale`,
/// bilinear with pixel-center alignment, `src = (x + 0.5) * w / dw - 0.5`): shrinking by 4
/// averages the middle 2x2 of each 4x4 block rather than all 16 pixels, by 2 it averages
/// each 2x2 block, and a coarser center level is interpolated up.
pub(crate) fn rescale_bilinear(src: &FloatImage, dw: u32, dh: u32, pool: &mut Pool) -> FloatImage {
    let (w, h) = (src.width() as usize, src.height() as usize);
    // The resize writes every sample.
    let mut out = pool.overwritten(dw as usize * dh as usize);
    resize_bilinear_raw(src.as_raw(), w, h, dw as usize, dh as usize, &mut out);
    FloatImage::from_raw(dw, dh, out).expect("size")
}

/// `|center - upsample(surround)|`, the surround brought to the center's size as `mode` says.
pub(crate) fn center_surround(
    center: &FloatImage,
    surround: &FloatImage,
    mode: SurroundResampling,
    pool: &mut Pool,
) -> FloatImage {
    let (w, h) = center.dimensions();
    let (sw, sh) = surround.dimensions();
    if sw <= w && sh <= h && (sw, sh) != (w, h) {
        if mode == SurroundResampling::Replicate {
            return center_surround_replicate(center, surround, pool);
        }
        return center_surround_up(center, surround, pool);
    }
    let up = resample(surround, w, h);
    let mut data = pool.empty(w as usize * h as usize);
    data.extend(
        center
            .as_raw()
            .iter()
            .zip(up.as_raw())
            .map(|(c, s)| (c - s).abs()),
    );
    FloatImage::from_raw(w, h, data).expect("size")
}

/// [`center_surround`] with the surround pixel `(x / fx, y / fy)` (clamped to the surround)
/// under center pixel `(x, y)`, `fx = w / sw` and `fy = h / sh` in whole pixels: the
/// toolkit's `centerSurround`, which walks the center and steps to the next surround pixel
/// every `fx` columns and `fy` rows, the last surround column and row covering what is left.
pub(super) fn center_surround_replicate(
    center: &FloatImage,
    surround: &FloatImage,
    pool: &mut Pool,
) -> FloatImage {
    let (w, h) = (center.width() as usize, center.height() as usize);
    let (sw, sh) = (surround.width() as usize, surround.height() as usize);
    let (fx, fy) = (w / sw, h / sh);
    let s = surround.as_raw();
    let mut out = pool.empty(w * h);
    // The surround row repeated to the center's width, built once per surround row (every
    // `fy` center rows); each center row is then one whole-row difference, which vectorises
    // (runs of `fx` = 8 or 16 pixels did not).
    let (mut up, mut built) = (Vec::with_capacity(w), usize::MAX);
    for (y, crow) in center.as_raw().chunks_exact(w).enumerate() {
        let sy = (y / fy).min(sh - 1);
        if sy != built {
            let srow = &s[sy * sw..][..sw];
            up.clear();
            for (i, &sv) in srow.iter().enumerate() {
                // The last surround pixel takes the rest of the row.
                let end = if i + 1 == sw { w } else { (i + 1) * fx };
                up.resize(end, sv);
            }
            built = sy;
        }
        out.extend(crow.iter().zip(&up).map(|(&c, &u)| (c - u).abs()));
    }
    FloatImage::from_raw(w as u32, h as u32, out).expect("size")
}

/// [`center_surround`] for a smaller surround, fused with its bilinear upsampling: the
/// surround rows are interpolated along x once each (`sh x w` samples instead of `h x w`),
/// then every center row is a vectorisable lerp of two of them, minus the center, in
/// absolute value. Same bilinear weights as [`resize_bilinear_raw`], only the x/y order of
/// the two lerps differs (float rounding).
pub(super) fn center_surround_up(
    center: &FloatImage,
    surround: &FloatImage,
    pool: &mut Pool,
) -> FloatImage {
    let (w, h) = (center.width() as usize, center.height() as usize);
    let (sw, sh) = (surround.width() as usize, surround.height() as usize);
    let xt = axis_taps(sw, w);
    let yt = axis_taps(sh, h);
    let s = surround.as_raw();
    let mut hr = pool.overwritten(sh * w);
    for (sy, hrow) in hr.chunks_exact_mut(w).enumerate() {
        let row = &s[sy * sw..(sy + 1) * sw];
        for (o, &(x0, x1, fx)) in hrow.iter_mut().zip(&xt) {
            *o = row[x0] + fx * (row[x1] - row[x0]);
        }
    }
    let c = center.as_raw();
    // Filled row by row without zeroing first: these full-resolution maps are the largest
    // allocations of a frame.
    let mut out = pool.empty(w * h);
    for (crow, &(y0, y1, fy)) in c.chunks_exact(w).zip(&yt) {
        let (a, b) = (&hr[y0 * w..(y0 + 1) * w], &hr[y1 * w..(y1 + 1) * w]);
        out.extend(
            crow.iter()
                .zip(a)
                .zip(b)
                .map(|((&cv, &av), &bv)| (cv - (av + fy * (bv - av))).abs()),
        );
    }
    pool.give(hr);
    FloatImage::from_raw(w as u32, h as u32, out).expect("size")
}

/// SaliencyToolbox `attenuateBorders`: ramps the outer `round(max(w, h)/20)` rows and columns.
pub(crate) fn attenuate_borders(m: &mut [f32], w: usize, h: usize) {
    let b = ((w.max(h) as f32 / 20.0).round() as usize)
        .min(w / 2)
        .min(h / 2);
    for k in 0..b {
        let f = (k + 1) as f32 / (b + 1) as f32;
        for x in 0..w {
            m[k * w + x] *= f;
            m[(h - 1 - k) * w + x] *= f;
        }
        for y in 0..h {
            m[y * w + k] *= f;
            m[y * w + w - 1 - k] *= f;
        }
    }
}

/// Center-surround, normalization and conspicuity for one sub-channel's pyramid.
pub(crate) fn channel_maps(
    channel: SubChannel,
    levels: &[&FloatImage],
    params: &SaliencyParams,
    map_size: (u32, u32),
    weight: f32,
    pool: &mut Pool,
) -> ChannelMaps {
    let n_maps = params.center_levels.len() * params.deltas.len();
    let mut raw_cs = Vec::with_capacity(n_maps);
    let mut cs_at_map = Vec::with_capacity(n_maps);
    let mut normalized_cs = Vec::with_capacity(n_maps);
    let (mw, mh) = (map_size.0 as usize, map_size.1 as usize);
    let mut sum = pool.zeroed(mw * mh);
    let kernels = matches!(params.normalization, Normalization::Iterative { .. })
        .then(|| IterativeKernels::new(mw, mh));
    let k = kernels.as_ref();
    for &c in &params.center_levels {
        for &d in &params.deltas {
            let cs = center_surround(levels[c], levels[c + d], params.surround_resampling, pool);
            let at_map = rescale_bilinear(&cs, map_size.0, map_size.1, pool);
            let mut n = pool.copy_of(at_map.as_raw());
            if params.attenuate_borders {
                attenuate_borders(&mut n, mw, mh);
            }
            normalize_raw_with(&mut n, mw, mh, params.normalization, Some(MAXNORM_MAX), k);
            sum.iter_mut().zip(&n).for_each(|(s, v)| *s += v);
            raw_cs.push(cs);
            cs_at_map.push(at_map);
            normalized_cs.push(FloatImage::from_raw(map_size.0, map_size.1, n).expect("size"));
        }
    }
    // The noise breaks ties between equal maxima; a map without signal stays zero, so a flat
    // frame still has no salient point.
    if params.background_noise > 0.0 && sum.iter().any(|&v| v > 0.0) {
        add_background_noise(
            &mut sum,
            mw,
            mh,
            params.background_noise,
            params.noise_seed ^ channel_code(channel),
        );
    }
    // BeobotBrainMT rescales the conspicuity map to [0, 10] before the local-max N(.)
    // (INVT range MAXNORMMIN..MAXNORMMAX) and keeps its values for the iterative one (range
    // [0, 0]): without the rescale the local-max factor `(max - mean)^2` grows with the
    // channel's raw range, and the channel with the largest sums drowns the others.
    let cm_range = matches!(params.normalization, Normalization::LocalMax).then_some(MAXNORM_MAX);
    normalize_raw_with(&mut sum, mw, mh, params.normalization, cm_range, k);
    ChannelMaps {
        channel,
        raw_cs,
        cs_at_map,
        normalized_cs,
        conspicuity: FloatImage::from_raw(map_size.0, map_size.1, sum).expect("size"),
        weight,
    }
}

/// A distinct noise stream per sub-channel.
fn channel_code(channel: SubChannel) -> u64 {
    match channel {
        SubChannel::RedGreen => 0x52_47,
        SubChannel::BlueYellow => 0x42_59,
        SubChannel::Intensity => 0x49,
        SubChannel::Flicker => 0x46,
        SubChannel::Orientation(k) => 0x4f_00 + k as u64,
    }
    .wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// The toolkit's `inplaceAddBGnoise`: `range * 1e-5 * u`, `u` uniform in `[0, 1)`, added to
/// every pixel except a border of `min(w, h) / 10` (splitmix64 stream from `seed`).
pub(crate) fn add_background_noise(m: &mut [f32], w: usize, h: usize, range: f32, seed: u64) {
    const BG_NOISE_LEVEL: f32 = 1e-5;
    let amp = range * BG_NOISE_LEVEL;
    let b = w.min(h) / 10;
    let mut state = seed;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    };
    for y in b..h.saturating_sub(b) {
        for v in &mut m[y * w + b..(y + 1) * w - b] {
            *v += amp * next();
        }
    }
}

pub(super) fn refs(v: &[FloatImage]) -> Vec<&FloatImage> {
    v.iter().collect()
}

pub(crate) fn combine(
    channels: &[ChannelMaps],
    map_size: (u32, u32),
    pool: &mut Pool,
) -> FloatImage {
    let mut sm = pool.zeroed(map_size.0 as usize * map_size.1 as usize);
    for ch in channels {
        for (s, v) in sm.iter_mut().zip(ch.conspicuity.as_raw()) {
            *s += ch.weight * v;
        }
    }
    FloatImage::from_raw(map_size.0, map_size.1, sm).expect("size")
}
