//! Saliency one sub-channel at a time (the distributed computation of dissertation 2.5.2.2)
//! equals the single-process saliency, bit for bit, on a real 320x240 CamVid frame.

use beobot_vision::saliency::{
    ChannelMaps, SaliencyParams, SubChannel, combine_channels, saliency_maps, sub_channel_maps,
    sub_channels,
};

fn frame() -> image::RgbImage {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../testdata/road/camvid/0001TP_008550.jpg"
    );
    image::open(path).unwrap().to_rgb8()
}

fn bits(m: &beobot_vision::pyramid::FloatImage) -> Vec<u32> {
    m.as_raw().iter().map(|v| v.to_bits()).collect()
}

#[test]
fn channels_computed_apart_and_combined_are_the_single_process_map() {
    let img = frame();
    assert_eq!(img.dimensions(), (320, 240));
    for params in [
        SaliencyParams::default(),
        SaliencyParams::gabor_local_max(),
        SaliencyParams::iterative(),
        SaliencyParams::default()
            .with_center_bias(0.25)
            .with_smoothing(0.05),
    ] {
        let whole = saliency_maps(&img, &params).unwrap();
        let names = sub_channels(&params);
        assert_eq!(
            names,
            whole.channels.iter().map(|c| c.channel).collect::<Vec<_>>()
        );
        // Each channel alone, as a worker serving one sub-channel computes it, in reverse
        // order (the order the answers come in does not matter once sorted).
        let mut parts: Vec<ChannelMaps> = names
            .iter()
            .rev()
            .map(|&c| sub_channel_maps(&img, &[c], &params).unwrap().remove(0))
            .collect();
        parts.reverse();
        for (p, w) in parts.iter().zip(&whole.channels) {
            assert_eq!(
                bits(&p.conspicuity),
                bits(&w.conspicuity),
                "{:?}",
                p.channel
            );
            assert_eq!(p, w);
        }
        // A master receives only the conspicuity maps and weights.
        let received: Vec<ChannelMaps> = parts
            .into_iter()
            .map(|c| ChannelMaps {
                raw_cs: vec![],
                cs_at_map: vec![],
                normalized_cs: vec![],
                ..c
            })
            .collect();
        let combined = combine_channels(&received, &params).unwrap();
        assert_eq!(bits(&combined), bits(&whole.saliency));
        // Several channels in one call (a worker serving a share).
        let share = sub_channel_maps(&img, &names[2..5], &params).unwrap();
        assert_eq!(share[..], whole.channels[2..5]);
    }
}

#[test]
fn bad_channel_sets_are_errors() {
    let img = frame();
    let p = SaliencyParams::default();
    assert!(sub_channel_maps(&img, &[SubChannel::Orientation(4)], &p).is_err());
    assert!(sub_channel_maps(&img, &[SubChannel::Flicker], &p).is_err());
    let all = saliency_maps(&img, &p).unwrap().channels;
    assert!(
        combine_channels(&all[1..], &p).is_err(),
        "a channel missing"
    );
    let mut swapped = all.clone();
    swapped.swap(0, 1);
    assert!(combine_channels(&swapped, &p).is_err(), "out of order");
    assert!(combine_channels(&[], &p).is_err());
    let mut small = all.clone();
    small[3].conspicuity = beobot_vision::pyramid::FloatImage::new(2, 2);
    assert!(combine_channels(&small, &p).is_err(), "sizes differ");
    assert!(combine_channels(&all, &p).is_ok());
}
