//! The saliency maps with rayon (for large images; the results equal the serial ones).

use image::RgbImage;

use super::pyramids::raw_pyramids;
use super::{
    ChannelJob, ChannelMaps, OrientationFilter, RawPyramids, SaliencyMaps, SaliencyParams,
    assemble, check_input, orientation_maps,
};
use crate::VisionError;
use crate::gabor::{SeparableBank, carrier_groups, gabor_magnitude};
use crate::pool::Pool;
use crate::pyramid::{FloatImage, normalized_kernel};

/// [`saliency_maps`](super::saliency_maps) with the pyramids, Gabor levels and sub-channels spread over rayon's
/// pool (for large images; the results equal the serial ones).
///
/// # Errors
/// As [`saliency_maps`](super::saliency_maps).
pub fn saliency_maps_parallel(
    img: &RgbImage,
    params: &SaliencyParams,
) -> Result<SaliencyMaps, VisionError> {
    check_input(img, params)?;
    let kernel = normalized_kernel(&params.pyramid_kernel)?;
    let mut pool = Pool::default();
    let pyr = raw_pyramids(img, params, &kernel, true, &mut pool);
    let orient = match params.orientation_filter {
        OrientationFilter::OrientedPyramid(_) => {
            orientation_maps(img, &pyr, params, true, &mut pool)
        }
        OrientationFilter::Gabor => gabor_levels_par(&pyr, params),
    };
    Ok(assemble(
        img.dimensions(),
        &pyr,
        orient,
        params,
        &mut pool,
        par_run,
    ))
}

/// The Gabor bank's orientation levels, one rayon job per (level, shared carrier).
fn gabor_levels_par(pyr: &RawPyramids, params: &SaliencyParams) -> Vec<Option<Vec<FloatImage>>> {
    use crate::par::prelude::*;
    let levels = params.pyramid_levels();
    let from = params.orientation_from();
    // One job per (level, shared carrier): the finest level dominates, so split it by
    // carrier (theta = 0, pi/2, and each mirrored pair).
    let angles = params.gabor.angles_rad();
    let n = angles.len();
    let bank = (params.gabor.elongation == 1.0).then(|| SeparableBank::new(&params.gabor));
    let groups = carrier_groups(n);
    let jobs: Vec<(usize, &(usize, Vec<usize>))> = (from..levels)
        .flat_map(|l| groups.iter().map(move |g| (l, g)))
        .collect();
    let maps: Vec<Vec<FloatImage>> = jobs
        .par_iter()
        .map(|&(l, (base, targets))| {
            let img = &pyr.intensity[l];
            let (w, h) = img.dimensions();
            match &bank {
                Some(b) => b
                    .group_magnitudes(img.as_raw(), (w as usize, h as usize), (*base, targets), n)
                    .into_iter()
                    .map(|m| FloatImage::from_raw(w, h, m).expect("size"))
                    .collect(),
                None => targets
                    .iter()
                    .map(|&k| gabor_magnitude(img, angles[k], &params.gabor).expect("validated"))
                    .collect(),
            }
        })
        .collect();
    let mut orient: Vec<Option<Vec<FloatImage>>> = (0..levels).map(|_| None).collect();
    for ((l, (_, targets)), ms) in jobs.into_iter().zip(maps) {
        let level = orient[l].get_or_insert_with(|| vec![FloatImage::new(0, 0); n]);
        for (&k, m) in targets.iter().zip(ms) {
            level[k] = m;
        }
    }
    orient
}

/// Each sub-channel's job on rayon's pool, with buffers of its own.
fn par_run(jobs: Vec<ChannelJob<'_>>, _: &mut Pool) -> Vec<ChannelMaps> {
    use crate::par::prelude::*;
    jobs.into_par_iter()
        .map(|j| j(&mut Pool::default()))
        .collect()
}
