//! The distributed saliency of dissertation 2.5.2.2 (Table 2.9): `saliency-worker` nodes each
//! compute the conspicuity maps of their sub-channels (`--channels`, indices in the order
//! red-green, blue-yellow, intensity, orientations) from every frame on `saliency/frame` and
//! publish them on `saliency/part`; the `saliency` master sends each frame, waits until every
//! sub-channel has come, combines them (`beobot_vision::saliency::combine_channels`) and
//! checks the map against the single-process one.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use beobot_vision::pyramid::FloatImage;
use beobot_vision::saliency::{
    ChannelMaps, SaliencyParams, combine_channels, saliency_maps, sub_channel_maps, sub_channels,
};
use serde_json::json;

use super::super::bus::{Bus, BusArgs, Mode};
use super::super::msg::{Header, Image, SalChannel, SalFrame, SalPart};
use super::{POLL, print};
use crate::common::{CliError, JsonLines};
use crate::input::{IMAGE_EXTENSIONS, SHRINKING_MAX_PIXELS, collect_inputs, load_image};

/// Parses `--channels 0,3,5` against the sub-channels of `params`.
pub(crate) fn parse_channels(list: &str, params: &SaliencyParams) -> Result<Vec<usize>, CliError> {
    let n = sub_channels(params).len();
    let mut out = Vec::new();
    for part in list.split(',') {
        let k: usize = part
            .trim()
            .parse()
            .map_err(|_| CliError::plain(format!("--channels: {part:?} is not an index")))?;
        if k >= n {
            return Err(CliError::plain(format!(
                "--channels: {k} is not one of the {n} sub-channels (0..{n})"
            )));
        }
        if !out.contains(&k) {
            out.push(k);
        }
    }
    Ok(out)
}

/// `saliency-worker`: computes its sub-channels of every frame.
pub(crate) fn worker(
    bus: &BusArgs,
    params: &SaliencyParams,
    channels: &[usize],
    name: &str,
    count: Option<u64>,
) -> Result<(), CliError> {
    let names = sub_channels(params);
    let mine: Vec<_> = channels.iter().map(|&k| names[k]).collect();
    let b = Bus::open(bus, Mode::Client)?;
    let frames = b.subscriber::<SalFrame>()?;
    let parts = b.publisher::<SalPart>()?;
    let mut out = JsonLines::open(None)?;
    let mut last: Option<SalPart> = None;
    let mut done = 0u64;
    while count.is_none_or(|c| done < c) {
        let Some(Ok(f)) = frames.recv_timeout(POLL) else {
            continue;
        };
        if let Some(p) = last.as_ref().filter(|p| p.id == f.id) {
            // The master asked again: the same answer, not a second computation.
            parts.put(p)?;
            continue;
        }
        let start = Instant::now();
        let result = match f.image.to_rgb() {
            None => Err("the frame is not consistent rgb8".to_string()),
            Some(rgb) => sub_channel_maps(&rgb, &mine, params)
                .map(|maps| {
                    maps.into_iter()
                        .zip(channels)
                        .map(|(m, &k)| SalChannel {
                            index: k as u32,
                            width: m.conspicuity.width(),
                            height: m.conspicuity.height(),
                            conspicuity: m.conspicuity.into_raw(),
                            weight: m.weight,
                        })
                        .collect()
                })
                .map_err(|e| e.to_string()),
        };
        let p = SalPart {
            id: f.id,
            worker: name.to_string(),
            channels: result,
            compute_ms: start.elapsed().as_secs_f64() * 1e3,
        };
        parts.put(&p)?;
        done += 1;
        print(
            &mut out,
            json!({"node": "saliency-worker", "name": name, "frame": f.id,
                   "channels": channels, "compute_ms": p.compute_ms}),
        )?;
        last = Some(p);
    }
    b.close();
    Ok(())
}

/// `saliency`: sends `frames` (`repeat` times each) to the workers, combines their
/// sub-channels and compares the map with the single-process one. Returns whether every map
/// was equal.
pub(crate) fn master(
    bus: &BusArgs,
    params: &SaliencyParams,
    frames: &[PathBuf],
    repeat: u64,
    retry: Duration,
    timeout: Duration,
) -> Result<bool, CliError> {
    let (files, errors) = collect_inputs(frames, IMAGE_EXTENSIONS);
    if let Some(e) = errors.into_iter().next() {
        return Err(e);
    }
    if files.is_empty() {
        return Err(CliError::plain(
            "saliency: no image files in the given paths",
        ));
    }
    let images = files
        .iter()
        .map(|f| load_image(f, SHRINKING_MAX_PIXELS).map(|i| i.to_rgb8()))
        .collect::<Result<Vec<_>, _>>()?;
    let names = sub_channels(params);
    let b = Bus::open(bus, Mode::Client)?;
    let out_frames = b.publisher::<SalFrame>()?;
    let parts = b.subscriber::<SalPart>()?;
    let mut out = JsonLines::open(None)?;
    let (mut equal, mut total, mut times) = (0u64, 0u64, Vec::new());
    let mut id = 0u64;
    for (file, img) in files.iter().zip(&images) {
        let t_local = Instant::now();
        let local = saliency_maps(img, params).map_err(CliError::plain)?;
        let local_ms = t_local.elapsed().as_secs_f64() * 1e3;
        for _ in 0..repeat.max(1) {
            id += 1;
            let msg = SalFrame {
                id,
                image: Image::from_rgb(Header::now("camera"), img),
            };
            let start = Instant::now();
            out_frames.put(&msg)?;
            let mut got: BTreeMap<usize, ChannelMaps> = BTreeMap::new();
            let mut workers = BTreeMap::new();
            let mut last_put = Instant::now();
            while got.len() < names.len() {
                if start.elapsed() >= timeout {
                    let missing: Vec<usize> =
                        (0..names.len()).filter(|k| !got.contains_key(k)).collect();
                    return Err(CliError::plain(format!(
                        "saliency: frame {id}: no worker answered for sub-channels {missing:?} \
                         within {} ms",
                        timeout.as_millis()
                    )));
                }
                if last_put.elapsed() >= retry {
                    out_frames.put(&msg)?;
                    last_put = Instant::now();
                }
                let Some(p) = parts.recv_timeout(Duration::from_millis(5)) else {
                    continue;
                };
                let p = p.map_err(|e| CliError::plain(format!("saliency: {e}")))?;
                if p.id != id {
                    continue;
                }
                let chans = p
                    .channels
                    .map_err(|e| CliError::plain(format!("saliency worker {}: {e}", p.worker)))?;
                workers.insert(p.worker.clone(), p.compute_ms);
                for c in chans {
                    let k = c.index as usize;
                    let conspicuity = FloatImage::from_raw(c.width, c.height, c.conspicuity)
                        .filter(|_| k < names.len())
                        .ok_or_else(|| {
                            CliError::plain(format!(
                                "saliency worker {}: a malformed map",
                                p.worker
                            ))
                        })?;
                    got.insert(
                        k,
                        ChannelMaps {
                            channel: names[k],
                            raw_cs: vec![],
                            cs_at_map: vec![],
                            normalized_cs: vec![],
                            conspicuity,
                            weight: c.weight,
                        },
                    );
                }
            }
            let channels: Vec<ChannelMaps> = got.into_values().collect();
            let map = combine_channels(&channels, params).map_err(CliError::plain)?;
            let ms = start.elapsed().as_secs_f64() * 1e3;
            let same = map.as_raw().iter().map(|v| v.to_bits()).eq(local
                .saliency
                .as_raw()
                .iter()
                .map(|v| v.to_bits()));
            equal += u64::from(same);
            total += 1;
            times.push(ms);
            print(
                &mut out,
                json!({"node": "saliency", "frame": id, "image": file.display().to_string(),
                       "millis": ms, "local_ms": local_ms, "workers": workers,
                       "equal_to_local": same}),
            )?;
        }
    }
    times.sort_by(f64::total_cmp);
    print(
        &mut out,
        json!({"summary": {"frames": total, "equal_to_local": equal,
                           "median_ms": times.get(times.len() / 2)}}),
    )?;
    b.close();
    Ok(equal == total)
}
