//! Itti-Koch-Niebur saliency as Beobot's localisation front end computes it (dissertation
//! 5.2.1, 3.2.1.1; Itti, Koch & Niebur 1998; INVT `BeobotBrainMT`).
//!
//! Sub-channels, in this order: red-green, blue-yellow, intensity (dyadic Gaussian pyramids,
//! 5-tap binomial) and one orientation per angle. Orientation comes from the toolkit's
//! oriented pyramid ([`crate::oriented`]: Laplacian levels demodulated at the carrier
//! frequency, with its gain) by default, or from a separable Gabor bank on the Gaussian
//! intensity levels ([`OrientationFilter::Gabor`], the SaliencyToolbox construction). For each
//! center level `c` and delta `d` the center-surround feature map is `|C(c) - S(c + d)|`, each
//! surround pixel repeated over the center pixels it covers as the toolkit's
//! `centerSurround` does ([`SurroundResampling`]; toolkit practice for the color maps too:
//! `|RG(c) - RG(s)|`). Pyramid sides stop at 1 pixel, so the coarsest surrounds of a small
//! frame are 1x1. Each map is brought to the map level by bilinear interpolation (the
//! toolkit's `rescale`, pixel centers aligned; a shrink by 4 averages the middle 2x2 of each
//! 4x4 block), its borders attenuated,
//! normalized with N(.) in `[0, 10]`, and summed into the sub-channel's conspicuity map; the
//! toolkit's background noise is added (a uniform value in `[0, 1e-5 * range)` on every map
//! pixel away from a border of `min(w, h) / 10`, drawn from a seeded generator so results are
//! reproducible) and the conspicuity map gets N(.) again: rescaled to `[0, 10]` first for the
//! local-max form, kept as it is for the iterative one (the toolkit's ranges). The saliency
//! map is `sum_j w_j N(CM_j)`; by default every sub-channel carries its channel's full weight
//! (the toolkit's per-channel weights: intensity 0.7, color 1, orientation 1).
//!
//! Default N(.) is the local-maxima form of Itti, Koch & Niebur 1998 (the toolkit's
//! `VCXNORM_MAXNORM`), the type Beobot's front end is compiled with (INVT
//! `BeobotBrainMT`); the iterative difference-of-Gaussians of Itti & Koch 2001 is
//! [`SaliencyParams::iterative`]. An optional multiplicative center-bias prior
//! ([`SaliencyParams::center_bias`], off by default) is what saliency benchmarks allow
//! models (Judd et al. 2009; Bylinskii et al. 2019).
//!
//! Measured on the 100 MIT1003 images of `testdata/saliency` (fixture size, 256 px on the
//! longer side; held-out half, figures in `tests/mit1003_saliency.rs`): the default map
//! scores AUC-Judd 0.779 / NSS 1.026 / CC 0.304 (spectral residual 0.726 / 0.855 / 0.249),
//! with the center-bias prior 0.848 / 1.484 / 0.447 (a centered Gaussian alone:
//! 0.835 / 1.318 / 0.405); the iterative N(.) 0.750 / 0.884 / 0.252; the surround
//! interpolated instead of repeated 0.775 / 1.008 / 0.298. Smoothed for fixation
//! prediction ([`SaliencyParams::fixation_prediction`]) it scores 0.809 / 1.106 / 0.334.
//! See also [`SaliencyParams::gabor_local_max`] and [`SaliencyParams::brain_mt_levels`].
//!
//! Over a sequence of frames, [`SaliencyWorkspace`] gives the same maps as [`saliency_maps`]
//! and keeps their buffers from one frame to the next.
//!
//! For the distributed computation of dissertation 2.5.2.2 (Table 2.9), [`sub_channel_maps`]
//! computes the maps of chosen sub-channels alone and [`combine_channels`] makes the saliency
//! map of them; [`saliency_maps`] is built of the same pieces, so the results are identical.

use image::RgbImage;

mod channels;
mod maps;
mod parallel;
mod params;
mod pyramids;

pub use channels::{combine_channels, sub_channel_maps, sub_channels};
pub use parallel::saliency_maps_parallel;
pub use params::{ChannelWeighting, OrientationFilter, SaliencyParams, SurroundResampling};

use maps::{channel_maps, refs};
use pyramids::{build_pyramid, orientation_levels, raw_pyramids};

use crate::VisionError;
use crate::oriented::OrientedParams;
use crate::pool::Pool;
use crate::pyramid::{FloatImage, normalized_kernel};

/// One sub-channel of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum SubChannel {
    /// Red-green opponency.
    RedGreen,
    /// Blue-yellow opponency.
    BlueYellow,
    /// Intensity.
    Intensity,
    /// Gabor orientation with this index (angle `k * pi / n`).
    Orientation(usize),
    /// Flicker: absolute difference of consecutive intensity frames
    /// ([`saliency_maps_with_flicker`]).
    Flicker,
}

/// The maps of one sub-channel.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelMaps {
    /// Which sub-channel.
    pub channel: SubChannel,
    /// Raw center-surround maps `|C(c) - S(c + d)|` at the center level's size, ordered
    /// center-major (`c` in `center_levels`, then `d` in `deltas`).
    pub raw_cs: Vec<FloatImage>,
    /// The raw maps resampled to the map level.
    pub cs_at_map: Vec<FloatImage>,
    /// N(.) of `cs_at_map` (range `[0, 10]` before the competition).
    pub normalized_cs: Vec<FloatImage>,
    /// Conspicuity map: N(sum of `normalized_cs`), at the map level.
    pub conspicuity: FloatImage,
    /// Weight of this sub-channel in the saliency map.
    pub weight: f32,
}

/// Everything the saliency computation produces for one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SaliencyMaps {
    /// Input size (pixels).
    pub input_size: (u32, u32),
    /// Sub-channels in the order RG, BY, intensity, orientations.
    pub channels: Vec<ChannelMaps>,
    /// Orientation energy maps (per `orientation_filter`) of the four levels from
    /// [`SaliencyParams::gist_orientation_from`] (`gist_orientation[level][orientation]`),
    /// used by the gist.
    pub gist_orientation: Vec<Vec<FloatImage>>,
    /// Saliency map at the map level: `sum_j weight_j * conspicuity_j`.
    pub saliency: FloatImage,
}

impl SaliencyMaps {
    /// Input pixels per map pixel along x and y.
    #[must_use]
    pub fn map_scale(&self) -> (f32, f32) {
        (
            self.input_size.0 as f32 / self.saliency.width() as f32,
            self.input_size.1 as f32 / self.saliency.height() as f32,
        )
    }
}

/// Pyramids of one frame, built once and shared by saliency and gist.
pub(crate) struct RawPyramids {
    pub(crate) rg: Vec<FloatImage>,
    pub(crate) by: Vec<FloatImage>,
    pub(crate) intensity: Vec<FloatImage>,
}

pub(crate) fn check_input(img: &RgbImage, params: &SaliencyParams) -> Result<(), VisionError> {
    params.validate()?;
    let (w, h) = img.dimensions();
    if w == 0 || h == 0 {
        return Err(VisionError::EmptyImage {
            width: w,
            height: h,
        });
    }
    let m = params.min_size();
    if w < m || h < m {
        return Err(VisionError::TooSmall {
            width: w,
            height: h,
            min_width: m,
            min_height: m,
        });
    }
    Ok(())
}

pub(crate) fn weights(params: &SaliencyParams) -> (f32, f32, f32) {
    match params.channel_weighting {
        ChannelWeighting::PerSubChannel => (
            params.color_weight,
            params.intensity_weight,
            params.orientation_weight,
        ),
        ChannelWeighting::SplitAmongSubChannels => (
            params.color_weight / 2.0,
            params.intensity_weight,
            params.orientation_weight / params.gabor.orientations as f32,
        ),
    }
}

/// Orientation maps of levels `from..levels` (`None` below `from`, which is
/// [`SaliencyParams::orientation_from`]) with the configured filter; `parallel` spreads the
/// levels over rayon's pool (same results).
pub(crate) fn orientation_maps(
    img: &RgbImage,
    pyr: &RawPyramids,
    params: &SaliencyParams,
    parallel: bool,
    pool: &mut Pool,
) -> Vec<Option<Vec<FloatImage>>> {
    let from = params.orientation_from();
    match &params.orientation_filter {
        OrientationFilter::Gabor => orientation_levels(&pyr.intensity, from, &params.gabor),
        OrientationFilter::OrientedPyramid(o) => oriented_maps(
            img,
            pyr,
            params,
            o,
            &params.gabor.angles_rad(),
            parallel,
            pool,
        ),
    }
}

/// The oriented pyramid's maps of levels `from..levels` (`None` below `from`) for `angles`
/// (radians), each angle filtered on its own, on the full-size intensity (the pyramid's
/// level 0 when it is the input's size).
pub(crate) fn oriented_maps(
    img: &RgbImage,
    pyr: &RawPyramids,
    params: &SaliencyParams,
    o: &OrientedParams,
    angles: &[f32],
    parallel: bool,
    pool: &mut Pool,
) -> Vec<Option<Vec<FloatImage>>> {
    let from = params.orientation_from();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let full;
    let base = if pyr.intensity[0].width() as usize == w {
        pyr.intensity[0].as_raw()
    } else {
        full = crate::channels::intensity(img).expect("checked non-empty");
        full.as_raw()
    };
    let levels = params.pyramid_levels();
    if parallel {
        crate::oriented::oriented_levels_par(base, w, h, from, levels, angles, o)
    } else {
        crate::oriented::oriented_levels_raw(base, (w, h), from..levels, angles, o, pool)
    }
}

/// The optional post-processing of the combined map: smoothing, then the center-bias prior.
pub(crate) fn post_process(map: &mut FloatImage, params: &SaliencyParams) {
    if let Some(frac) = params.smoothing {
        let (w, h) = (map.width() as usize, map.height() as usize);
        let sigma = frac * w.max(h) as f32;
        let mut out = vec![0.0f32; w * h];
        // The iterative N(.)'s half-width cap keeps the kernel inside the map.
        let limit = (w.min(h) / 2).saturating_sub(1);
        crate::normalize::gaussian_blur_raw(map.as_raw(), w, h, sigma, limit, &mut out);
        map.as_mut().copy_from_slice(&out);
    }
    if let Some(sigma) = params.center_bias {
        apply_center_bias(map, sigma);
    }
}

/// Multiplies `map` by the center-bias Gaussian of width `sigma` (fraction of each side).
pub(crate) fn apply_center_bias(map: &mut FloatImage, sigma: f32) {
    let (w, h) = (map.width() as usize, map.height() as usize);
    let (cx, cy) = ((w as f32 - 1.0) / 2.0, (h as f32 - 1.0) / 2.0);
    let (sx, sy) = (sigma * w as f32, sigma * h as f32);
    let gx: Vec<f32> = (0..w)
        .map(|x| (-0.5 * ((x as f32 - cx) / sx).powi(2)).exp())
        .collect();
    for (y, row) in map.as_mut().chunks_exact_mut(w.max(1)).enumerate() {
        let gy = (-0.5 * ((y as f32 - cy) / sy).powi(2)).exp();
        for (v, g) in row.iter_mut().zip(&gx) {
            *v *= g * gy;
        }
    }
}

/// Computes all saliency maps of one RGB frame (serial).
///
/// # Errors
/// [`VisionError::EmptyImage`]; [`VisionError::TooSmall`] below
/// [`SaliencyParams::min_size`] (32 px per side by default); [`VisionError::InvalidParameter`].
///
/// # Example
/// ```
/// use beobot_vision::saliency::{saliency_maps, SaliencyParams};
/// let mut img = image::RgbImage::from_pixel(160, 120, image::Rgb([40, 40, 40]));
/// for y in 50..70 { for x in 100..120 { img.put_pixel(x, y, image::Rgb([250, 20, 20])); } }
/// let maps = saliency_maps(&img, &SaliencyParams::default()).unwrap();
/// assert_eq!(maps.saliency.dimensions(), (40, 30));
/// // The most salient map cell lies on the red square (x 25..30, y 12..17 at map level).
/// let (mut best, mut at) = (0.0, (0, 0));
/// for (x, y, p) in maps.saliency.enumerate_pixels() { if p[0] > best { best = p[0]; at = (x, y); } }
/// assert!((23..32).contains(&at.0) && (10..19).contains(&at.1), "{at:?}");
/// ```
pub fn saliency_maps(img: &RgbImage, params: &SaliencyParams) -> Result<SaliencyMaps, VisionError> {
    SaliencyWorkspace::new().saliency_maps(img, params)
}

/// Buffers kept from one frame to the next, for a loop over frames of one size.
///
/// [`SaliencyWorkspace::saliency_maps`] computes exactly what [`saliency_maps`] does; once
/// [`SaliencyWorkspace::recycle`] has taken a frame's maps back, the next frame reuses their
/// memory and that of the pyramids instead of allocating it afresh (2.9 MB for a 160x120
/// frame). With glibc's allocator, freed maps that large at the top of the heap can be
/// handed back to the kernel and faulted in again on the next frame, which cost up to a
/// third of the frame's time before the workspace existed. A frame of another size starts
/// the workspace afresh; a clone starts without buffers.
///
/// # Example
/// ```
/// use beobot_vision::saliency::{saliency_maps, SaliencyParams, SaliencyWorkspace};
/// let p = SaliencyParams::default();
/// let mut ws = SaliencyWorkspace::new();
/// for shade in [40u8, 90, 140] {
///     let mut img = image::RgbImage::from_pixel(160, 120, image::Rgb([shade, 60, 60]));
///     for y in 40..60 { for x in 70..90 { img.put_pixel(x, y, image::Rgb([240, 200, 20])); } }
///     let maps = ws.saliency_maps(&img, &p).unwrap();
///     assert_eq!(maps, saliency_maps(&img, &p).unwrap());
///     ws.recycle(maps);
/// }
/// assert!(ws.held_bytes() > 1_000_000);
/// ```
#[derive(Debug, Default)]
pub struct SaliencyWorkspace {
    pool: Pool,
    size: Option<(u32, u32)>,
}

/// A clone starts without buffers (they are a cache, not state).
impl Clone for SaliencyWorkspace {
    fn clone(&self) -> Self {
        Self::new()
    }
}

impl SaliencyWorkspace {
    /// An empty workspace.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// [`saliency_maps`] with the buffers of earlier frames.
    ///
    /// # Errors
    /// As [`saliency_maps`].
    pub fn saliency_maps(
        &mut self,
        img: &RgbImage,
        params: &SaliencyParams,
    ) -> Result<SaliencyMaps, VisionError> {
        check_input(img, params)?;
        let kernel = normalized_kernel(&params.pyramid_kernel)?;
        if self.size != Some(img.dimensions()) {
            self.pool.clear();
            self.size = Some(img.dimensions());
        }
        let pool = &mut self.pool;
        let pyr = raw_pyramids(img, params, &kernel, false, pool);
        let orient = orientation_maps(img, &pyr, params, false, pool);
        let maps = assemble(
            img.dimensions(),
            &pyr,
            orient,
            params,
            pool,
            |jobs, pool| jobs.into_iter().map(|j| j(pool)).collect(),
        );
        let RawPyramids { rg, by, intensity } = pyr;
        pool.give_images(rg.into_iter().chain(by).chain(intensity));
        Ok(maps)
    }

    /// Takes a frame's maps back for the next frame's use.
    pub fn recycle(&mut self, maps: SaliencyMaps) {
        let pool = &mut self.pool;
        for c in maps.channels {
            pool.give_images(
                c.raw_cs
                    .into_iter()
                    .chain(c.cs_at_map)
                    .chain(c.normalized_cs),
            );
            pool.give_image(c.conspicuity);
        }
        pool.give_images(maps.gist_orientation.into_iter().flatten());
        pool.give_image(maps.saliency);
    }

    /// Bytes of the buffers held for the next frame.
    #[must_use]
    pub fn held_bytes(&self) -> usize {
        self.pool.held_bytes()
    }
}

/// One sub-channel's center-surround and conspicuity maps, its buffers from the pool given.
pub(crate) type ChannelJob<'a> = Box<dyn FnOnce(&mut Pool) -> ChannelMaps + Send + Sync + 'a>;

/// Runs the per-sub-channel jobs (serially or in parallel via `run`) and combines them.
pub(crate) fn assemble(
    input_size: (u32, u32),
    pyr: &RawPyramids,
    orient: Vec<Option<Vec<FloatImage>>>,
    params: &SaliencyParams,
    pool: &mut Pool,
    run: impl for<'a> FnOnce(Vec<ChannelJob<'a>>, &mut Pool) -> Vec<ChannelMaps>,
) -> SaliencyMaps {
    let map_size = pyr.intensity[params.map_level].dimensions();
    let (wc, wi, wo) = weights(params);
    let n_or = params.gabor.orientations;
    let per_orientation: Vec<Vec<&FloatImage>> = (0..n_or)
        .map(|k| {
            orient
                .iter()
                .enumerate()
                .map(|(l, o)| match o {
                    Some(v) => &v[k],
                    None => &pyr.intensity[l], // never read: below every center level
                })
                .collect()
        })
        .collect();
    let (rg, by, it) = (refs(&pyr.rg), refs(&pyr.by), refs(&pyr.intensity));
    let mut jobs: Vec<ChannelJob<'_>> = vec![
        Box::new(move |p| channel_maps(SubChannel::RedGreen, &rg, params, map_size, wc, p)),
        Box::new(move |p| channel_maps(SubChannel::BlueYellow, &by, params, map_size, wc, p)),
        Box::new(move |p| channel_maps(SubChannel::Intensity, &it, params, map_size, wi, p)),
    ];
    for (k, lv) in per_orientation.into_iter().enumerate() {
        jobs.push(Box::new(move |p| {
            channel_maps(SubChannel::Orientation(k), &lv, params, map_size, wo, p)
        }));
    }
    let channels = run(jobs, pool);
    // The combination a distributed master makes too (`combine_channels`).
    let saliency = channels::combine_unchecked(&channels, map_size, params, pool);
    // The gist's four levels are kept; the other levels' maps go back to the pool.
    let gist_levels = params.gist_orientation_from..params.gist_orientation_from + 4;
    let mut gist_orientation = Vec::with_capacity(4);
    for (l, o) in orient.into_iter().enumerate() {
        if gist_levels.contains(&l) {
            gist_orientation.push(o.expect("computed from orientation_from"));
        } else if let Some(maps) = o {
            pool.give_images(maps);
        }
    }
    SaliencyMaps {
        input_size,
        channels,
        gist_orientation,
        saliency,
    }
}

/// [`saliency_maps`] plus the flicker sub-channel from the previous frame (INVT flicker
/// channel; the 16th job of the distributed benchmark, dissertation 2.5.2.2): the pyramid of
/// `|I_t - I_{t-1}|` goes through the same center-surround and N(.) and enters the saliency
/// map with `flicker_weight`. The flicker maps are the last entry of `channels`.
///
/// # Errors
/// As [`saliency_maps`]; [`VisionError::SizeMismatch`] when the frames differ in size.
///
/// # Example
/// ```
/// use beobot_vision::saliency::{saliency_maps_with_flicker, SaliencyParams, SubChannel};
/// let prev = image::RgbImage::from_pixel(96, 96, image::Rgb([80, 80, 80]));
/// let mut cur = prev.clone();
/// for y in 60..76 { for x in 10..26 { cur.put_pixel(x, y, image::Rgb([160, 160, 160])); } }
/// let maps = saliency_maps_with_flicker(&cur, &prev, &SaliencyParams::default()).unwrap();
/// let f = maps.channels.last().unwrap();
/// assert_eq!(f.channel, SubChannel::Flicker);
/// // The change at map cells x 2..6, y 15..19 (map level 2) is where flicker peaks.
/// let (mut best, mut at) = (0.0, (0, 0));
/// for (x, y, p) in f.conspicuity.enumerate_pixels() { if p[0] > best { best = p[0]; at = (x, y); } }
/// assert!((1..8).contains(&at.0) && (13..21).contains(&at.1), "{at:?}");
/// ```
pub fn saliency_maps_with_flicker(
    img: &RgbImage,
    previous: &RgbImage,
    params: &SaliencyParams,
) -> Result<SaliencyMaps, VisionError> {
    if img.dimensions() != previous.dimensions() {
        return Err(VisionError::SizeMismatch {
            expected: img.dimensions(),
            actual: previous.dimensions(),
        });
    }
    let mut maps = saliency_maps(img, params)?;
    let kernel = normalized_kernel(&params.pyramid_kernel)?;
    let lum = |p: &image::Rgb<u8>| (f32::from(p[0]) + f32::from(p[1]) + f32::from(p[2])) / 3.0;
    let diff: Vec<f32> = img
        .pixels()
        .zip(previous.pixels())
        .map(|(a, b)| (lum(a) - lum(b)).abs())
        .collect();
    let base = FloatImage::from_raw(img.width(), img.height(), diff).expect("size");
    let pyr = build_pyramid(base, &kernel, params.pyramid_levels());
    let map_size = maps.saliency.dimensions();
    let mut pool = Pool::default();
    let ch = channel_maps(
        SubChannel::Flicker,
        &refs(&pyr),
        params,
        map_size,
        params.flicker_weight,
        &mut pool,
    );
    maps.channels.push(ch);
    maps.saliency = channels::combine_unchecked(&maps.channels, map_size, params, &mut pool);
    Ok(maps)
}

#[cfg(test)]
mod tests;
