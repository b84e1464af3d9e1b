//! The frame's color-opponent and intensity pyramids (Itti, Koch & Niebur 1998) and the Gabor
//! orientation maps built on the intensity pyramid.

use image::RgbImage;

use super::{RawPyramids, SaliencyParams};
use crate::channels::rgby_pixel;
use crate::gabor::{GaborParams, Scratch, SeparableBank, gabor_magnitude};
use crate::pool::Pool;
use crate::pyramid::{
    FloatImage, blur_decimate_band, blur_decimate_parallel, blur_decimate_pooled,
    blur_decimate_unchecked,
};

/// Level-0 channels in one pass over the pixels.
pub(crate) fn base_channels(img: &RgbImage, threshold: f32, pool: &mut Pool) -> [FloatImage; 3] {
    let n = img.width() as usize * img.height() as usize;
    // `base_row` writes every sample.
    let (mut rg, mut by, mut it) = (
        pool.overwritten(n),
        pool.overwritten(n),
        pool.overwritten(n),
    );
    base_row(img.as_raw(), threshold, &mut rg, &mut by, &mut it);
    let mk = |d| FloatImage::from_raw(img.width(), img.height(), d).expect("size");
    [mk(rg), mk(by), mk(it)]
}

/// Base-channel values of one RGB row into the three output rows (same arithmetic as
/// [`base_channels`]).
#[inline]
pub(super) fn base_row(src: &[u8], threshold: f32, rg: &mut [f32], by: &mut [f32], it: &mut [f32]) {
    for (((p, a), b), c) in src.chunks_exact(3).zip(rg).zip(by).zip(it) {
        let (r, g, bl) = (f32::from(p[0]), f32::from(p[1]), f32::from(p[2]));
        let (x, y) = rgby_pixel(r, g, bl, threshold);
        *a = x;
        *b = y;
        *c = (r + g + bl) * (1.0 / 3.0);
    }
}

/// Rows per band of the fused level-0 -> level-1 step.
const FUSED_BAND: usize = 16;

/// Level 1 of the RG, BY and intensity pyramids straight from the RGB frame, for when no
/// center, surround or map uses level 0 ([`SaliencyParams::itti`]): each band of level-1
/// rows computes only the level-0 rows its taps reach, so the three full-resolution planes
/// (192 MB at 4000x4000) are never allocated. Bitwise equal to `blur_decimate` of
/// [`base_channels`]; `parallel` spreads the bands over rayon's pool.
pub(super) fn fused_level1(
    img: &RgbImage,
    threshold: f32,
    kernel: &[f32],
    parallel: bool,
    pool: &mut Pool,
) -> [FloatImage; 3] {
    use crate::par::prelude::*;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let (w2, h2) = (w / 2, h / 2);
    let r = kernel.len() / 2;
    let raw = img.as_raw();
    let band = |b: usize, outs: [&mut [f32]; 3], bufs: &mut (Vec<f32>, Vec<f32>)| {
        let a = b * FUSED_BAND;
        let rows = outs[0].len() / w2;
        let lo = (2 * a).saturating_sub(r);
        let hi = (2 * (a + rows - 1) + r).min(h - 1);
        let n = (hi - lo + 1) * w;
        let planes = &mut bufs.0;
        planes.resize(3 * n, 0.0);
        let (prg, rest) = planes.split_at_mut(n);
        let (pby, pit) = rest.split_at_mut(n);
        for y in lo..=hi {
            let o = (y - lo) * w;
            base_row(
                &raw[y * w * 3..(y + 1) * w * 3],
                threshold,
                &mut prg[o..o + w],
                &mut pby[o..o + w],
                &mut pit[o..o + w],
            );
        }
        for (src, out) in [&*prg, &*pby, &*pit].into_iter().zip(outs) {
            blur_decimate_band(src, lo, w, h, kernel, a..a + rows, out, &mut bufs.1);
        }
    };
    // Every band writes all its rows.
    let (mut rg, mut by, mut it) = (
        pool.overwritten(w2 * h2),
        pool.overwritten(w2 * h2),
        pool.overwritten(w2 * h2),
    );
    let chunk = FUSED_BAND * w2;
    if parallel {
        rg.par_chunks_mut(chunk)
            .zip(by.par_chunks_mut(chunk))
            .zip(it.par_chunks_mut(chunk))
            .enumerate()
            .for_each_init(
                || (Vec::new(), Vec::new()),
                |bufs, (b, ((x, y), z))| band(b, [x, y, z], bufs),
            );
    } else {
        let mut bufs = (Vec::new(), Vec::new());
        for (b, ((x, y), z)) in rg
            .chunks_mut(chunk)
            .zip(by.chunks_mut(chunk))
            .zip(it.chunks_mut(chunk))
            .enumerate()
        {
            band(b, [x, y, z], &mut bufs);
        }
    }
    let mk = |d| FloatImage::from_raw(w2 as u32, h2 as u32, d).expect("size");
    [mk(rg), mk(by), mk(it)]
}

/// The three pyramids of a frame. Level 0 is skipped (left as a 0x0 placeholder, never
/// read) when no center level, not the map level and no Gabor orientation level is 0.
pub(super) fn raw_pyramids(
    img: &RgbImage,
    params: &SaliencyParams,
    kernel: &[f32],
    parallel: bool,
    pool: &mut Pool,
) -> RawPyramids {
    let levels = params.pyramid_levels();
    let mut from = params.center_levels.iter().copied().min().unwrap_or(0);
    // The Gabor bank filters the intensity levels; the oriented pyramid builds its own from
    // the full-size intensity.
    if params.orientation_filter == super::OrientationFilter::Gabor {
        from = from.min(params.orientation_from());
    }
    let (w, h) = (img.width() as usize, img.height() as usize);
    // The band scratch of `blur_decimate_pooled`: the kept rows plus one split row.
    let mut tmp = pool.empty(w * (h / 2) + w);
    let mut build = |base: FloatImage, start: Vec<FloatImage>, pool: &mut Pool| {
        let mut out = start;
        out.reserve(levels);
        out.push(base);
        while out.len() < levels {
            let last = out.last().expect("non-empty");
            let next = if parallel {
                blur_decimate_parallel(last, kernel)
            } else {
                blur_decimate_pooled(last, kernel, pool, &mut tmp)
            };
            out.push(next);
        }
        out
    };
    let pyr = if from >= 1 && params.map_level >= 1 && levels >= 2 {
        let [rg, by, it] = fused_level1(img, params.luminance_threshold, kernel, parallel, pool);
        let empty = || vec![FloatImage::new(0, 0)];
        RawPyramids {
            rg: build(rg, empty(), pool),
            by: build(by, empty(), pool),
            intensity: build(it, empty(), pool),
        }
    } else {
        let [rg, by, it] = if parallel {
            base_channels_parallel(img, params.luminance_threshold)
        } else {
            base_channels(img, params.luminance_threshold, pool)
        };
        RawPyramids {
            rg: build(rg, Vec::new(), pool),
            by: build(by, Vec::new(), pool),
            intensity: build(it, Vec::new(), pool),
        }
    };
    pool.give(tmp);
    pyr
}

pub(crate) fn build_pyramid(base: FloatImage, kernel: &[f32], levels: usize) -> Vec<FloatImage> {
    let mut out = Vec::with_capacity(levels);
    out.push(base);
    for _ in 1..levels {
        let next = blur_decimate_unchecked(out.last().expect("non-empty"), kernel);
        out.push(next);
    }
    out
}

/// Gabor maps of intensity levels `from..levels` for every orientation (`None` for levels
/// below `from`, which no center or surround uses).
pub(crate) fn orientation_levels(
    intensity: &[FloatImage],
    from: usize,
    gabor: &GaborParams,
) -> Vec<Option<Vec<FloatImage>>> {
    let angles = gabor.angles_rad();
    let mut s = Scratch::default();
    let bank = (gabor.elongation == 1.0).then(|| SeparableBank::new(gabor));
    intensity
        .iter()
        .enumerate()
        .map(|(l, img)| {
            if l < from {
                return None;
            }
            let (w, h) = (img.width(), img.height());
            Some(match &bank {
                Some(b) => b
                    .magnitudes(img.as_raw(), w as usize, h as usize, angles.len(), &mut s)
                    .into_iter()
                    .map(|m| FloatImage::from_raw(w, h, m).expect("size"))
                    .collect(),
                None => angles
                    .iter()
                    .map(|&t| gabor_magnitude(img, t, gabor).expect("validated"))
                    .collect(),
            })
        })
        .collect()
}

pub(super) fn base_channels_parallel(img: &RgbImage, threshold: f32) -> [FloatImage; 3] {
    use crate::par::prelude::*;
    let (w, h) = img.dimensions();
    let n = w as usize * h as usize;
    let (mut rg, mut by, mut it) = (vec![0.0f32; n], vec![0.0f32; n], vec![0.0f32; n]);
    let row = w as usize;
    img.as_raw()
        .par_chunks(row * 3)
        .zip(rg.par_chunks_mut(row))
        .zip(by.par_chunks_mut(row))
        .zip(it.par_chunks_mut(row))
        .for_each(|(((src, a), b), c)| base_row(src, threshold, a, b, c));
    let mk = |d| FloatImage::from_raw(w, h, d).expect("size");
    [mk(rg), mk(by), mk(it)]
}
