//! Saliency one sub-channel at a time, for the distributed computation of dissertation
//! 2.5.2.2 (Table 2.9): each worker computes the conspicuity maps of its sub-channels from
//! the frame, and the master combines them. [`saliency_maps`](super::saliency_maps) runs the
//! same two pieces in one process — the per-sub-channel maps and [`combine_channels`] — so
//! the distributed map is bit for bit the single-process one.

use image::RgbImage;

use super::maps::{channel_maps, refs};
use super::pyramids::raw_pyramids;
use super::{
    ChannelMaps, OrientationFilter, RawPyramids, SaliencyParams, SubChannel, check_input,
    orientation_maps, post_process, weights,
};
use crate::VisionError;
use crate::pool::Pool;
use crate::pyramid::{FloatImage, normalized_kernel};

/// The sub-channels of `params` in the order of [`super::SaliencyMaps::channels`]: red-green,
/// blue-yellow, intensity, then one per orientation.
///
/// ```
/// use beobot_vision::saliency::{sub_channels, SaliencyParams, SubChannel};
/// let c = sub_channels(&SaliencyParams::default());
/// assert_eq!(c.len(), 7);
/// assert_eq!(c[3], SubChannel::Orientation(0));
/// ```
#[must_use]
pub fn sub_channels(params: &SaliencyParams) -> Vec<SubChannel> {
    let mut out = vec![
        SubChannel::RedGreen,
        SubChannel::BlueYellow,
        SubChannel::Intensity,
    ];
    out.extend((0..params.gabor.orientations).map(SubChannel::Orientation));
    out
}

/// The maps of the sub-channels `channels` of one frame, each exactly as
/// [`saliency_maps`](super::saliency_maps) computes it (the frame's color and intensity
/// pyramids are built once for all of them; only the orientations asked for are filtered).
///
/// # Errors
/// As [`saliency_maps`](super::saliency_maps); [`VisionError::InvalidParameter`] for an
/// orientation index beyond `gabor.orientations` or for [`SubChannel::Flicker`] (which
/// needs the previous frame: [`saliency_maps_with_flicker`](super::saliency_maps_with_flicker)).
///
/// ```
/// use beobot_vision::saliency::{saliency_maps, sub_channel_maps, SaliencyParams, SubChannel};
/// let img = image::RgbImage::from_fn(96, 96, |x, y| image::Rgb([(x * 2) as u8, (y * 2) as u8, 90]));
/// let p = SaliencyParams::default();
/// let one = sub_channel_maps(&img, &[SubChannel::Orientation(2)], &p).unwrap();
/// let all = saliency_maps(&img, &p).unwrap();
/// assert_eq!(one[0], all.channels[5]);
/// ```
pub fn sub_channel_maps(
    img: &RgbImage,
    channels: &[SubChannel],
    params: &SaliencyParams,
) -> Result<Vec<ChannelMaps>, VisionError> {
    check_input(img, params)?;
    let n_or = params.gabor.orientations;
    for c in channels {
        match c {
            SubChannel::Orientation(k) if *k >= n_or => {
                return Err(VisionError::InvalidParameter {
                    name: "channel",
                    reason: format!("orientation {k} of {n_or}"),
                });
            }
            SubChannel::Flicker => {
                return Err(VisionError::InvalidParameter {
                    name: "channel",
                    reason: "flicker needs the previous frame (saliency_maps_with_flicker)".into(),
                });
            }
            _ => {}
        }
    }
    let kernel = normalized_kernel(&params.pyramid_kernel)?;
    let mut pool = Pool::default();
    let pyr = raw_pyramids(img, params, &kernel, false, &mut pool);
    let wanted: Vec<usize> = channels
        .iter()
        .filter_map(|c| match c {
            SubChannel::Orientation(k) => Some(*k),
            _ => None,
        })
        .collect();
    let orient =
        (!wanted.is_empty()).then(|| orientations_of(img, &pyr, params, &wanted, &mut pool));
    let map_size = pyr.intensity[params.map_level].dimensions();
    let (wc, wi, wo) = weights(params);
    let (rg, by, it) = (refs(&pyr.rg), refs(&pyr.by), refs(&pyr.intensity));
    Ok(channels
        .iter()
        .map(|&c| match c {
            SubChannel::RedGreen => channel_maps(c, &rg, params, map_size, wc, &mut pool),
            SubChannel::BlueYellow => channel_maps(c, &by, params, map_size, wc, &mut pool),
            SubChannel::Intensity => channel_maps(c, &it, params, map_size, wi, &mut pool),
            SubChannel::Orientation(k) => {
                let j = wanted.iter().position(|&w| w == k).unwrap_or(0);
                let levels: Vec<&FloatImage> = orient
                    .as_ref()
                    .map(|o| {
                        o.iter()
                            .enumerate()
                            .map(|(l, maps)| match maps {
                                Some(v) => &v[j],
                                None => &pyr.intensity[l], // never read: below every center level
                            })
                            .collect()
                    })
                    .unwrap_or_default();
                channel_maps(c, &levels, params, map_size, wo, &mut pool)
            }
            SubChannel::Flicker => unreachable!("refused above"),
        })
        .collect())
}

/// Orientation maps of the orientations `wanted` only, `[level][index in wanted]`.
fn orientations_of(
    img: &RgbImage,
    pyr: &RawPyramids,
    params: &SaliencyParams,
    wanted: &[usize],
    pool: &mut Pool,
) -> Vec<Option<Vec<FloatImage>>> {
    match &params.orientation_filter {
        OrientationFilter::OrientedPyramid(o) => {
            // Each angle is filtered on its own, so a subset gives the same maps.
            let all = params.gabor.angles_rad();
            let angles: Vec<f32> = wanted.iter().map(|&k| all[k]).collect();
            super::oriented_maps(img, pyr, params, o, &angles, false, pool)
        }
        OrientationFilter::Gabor => orientation_maps(img, pyr, params, false, pool)
            .into_iter()
            .map(|level| level.map(|v| wanted.iter().map(|&k| v[k].clone()).collect()))
            .collect(),
    }
}

/// The saliency map from every sub-channel's maps, `sum_j w_j CM_j` over `channels` in the
/// order of [`sub_channels`] (a flicker channel may follow), then the optional smoothing and
/// center-bias prior. Only each entry's `channel`, `conspicuity` and `weight` are read, so
/// a master that received only those from its workers can fill the other fields empty.
///
/// # Errors
/// [`VisionError::InvalidParameter`] when `channels` are not the sub-channels of `params`
/// in order; [`VisionError::SizeMismatch`] when the conspicuity maps differ in size.
pub fn combine_channels(
    channels: &[ChannelMaps],
    params: &SaliencyParams,
) -> Result<FloatImage, VisionError> {
    let want = sub_channels(params);
    let got: Vec<SubChannel> = channels.iter().map(|c| c.channel).collect();
    let flicker_last = got.len() == want.len() + 1 && got.last() == Some(&SubChannel::Flicker);
    if got[..got.len().min(want.len())] != want[..] || !(got.len() == want.len() || flicker_last) {
        return Err(VisionError::InvalidParameter {
            name: "channels",
            reason: format!("expected the sub-channels {want:?} in order, got {got:?}"),
        });
    }
    let size = channels[0].conspicuity.dimensions();
    if let Some(c) = channels.iter().find(|c| c.conspicuity.dimensions() != size) {
        return Err(VisionError::SizeMismatch {
            expected: size,
            actual: c.conspicuity.dimensions(),
        });
    }
    Ok(combine_unchecked(
        channels,
        size,
        params,
        &mut Pool::default(),
    ))
}

/// [`combine_channels`] on channels known to be complete and of size `map_size`.
pub(super) fn combine_unchecked(
    channels: &[ChannelMaps],
    map_size: (u32, u32),
    params: &SaliencyParams,
    pool: &mut Pool,
) -> FloatImage {
    let mut saliency = super::maps::combine(channels, map_size, pool);
    post_process(&mut saliency, params);
    saliency
}
