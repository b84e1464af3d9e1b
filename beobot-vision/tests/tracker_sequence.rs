//! Tracker on a real image sequence with known motion: 160x120 windows cut from a MIT1003
//! street scene (testdata/saliency), the window moving 4 px right and 4 px down per frame
//! (one conspicuity-map cell, so scene content moves one cell up-left) while the frame gets
//! 5% brighter each step.

use beobot_vision::frontend::{FrontEndParams, front_end};
use beobot_vision::tracker::{RegionTrack, TrackStatus, TrackerParams};
use image::{Rgb, RgbImage};

const IMG: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../testdata/saliency/stimuli/i05june05_static_street_boston_p1010764.jpg"
);

fn frame(src: &RgbImage, k: u32) -> RgbImage {
    let gain = 1.0 + 0.05 * k as f32;
    RgbImage::from_fn(160, 120, |x, y| {
        let p = src.get_pixel(x + 4 * k, y + 4 * k);
        Rgb(p.0.map(|c| (f32::from(c) * gain).min(255.0) as u8))
    })
}

#[test]
fn tracks_shifted_brightened_sequence() {
    let src = image::open(IMG).unwrap().to_rgb8();
    assert!(src.width() >= 160 + 4 * 8 && src.height() >= 120 + 4 * 8);
    let params = FrontEndParams::default();
    let tp = TrackerParams::default();
    let first = front_end(&frame(&src, 0), &params).unwrap();
    assert!(!first.regions.is_empty());
    let mut tracks: Vec<(RegionTrack, (i64, i64))> = first
        .regions
        .iter()
        .take(3)
        .map(|r| {
            let (x, y) = (r.point.map_x, r.point.map_y);
            (
                RegionTrack::new(&first.conspicuity, x, y, &tp).unwrap(),
                (i64::from(x), i64::from(y)),
            )
        })
        .collect();
    let mut good = vec![0usize; tracks.len()];
    let frames = 8;
    for k in 1..=frames {
        let f = front_end(&frame(&src, k), &params).unwrap();
        for (i, (t, start)) in tracks.iter_mut().enumerate() {
            let st = t.update(&f.conspicuity, &tp).unwrap();
            let want = (start.0 - i64::from(k), start.1 - i64::from(k));
            // Content that moved off the map cannot be found; only score visible targets.
            if want.0 < 0 || want.1 < 0 {
                continue;
            }
            let err = (i64::from(t.x) - want.0)
                .abs()
                .max((i64::from(t.y) - want.1).abs());
            eprintln!(
                "track {i} frame {k}: at ({}, {}) want {want:?} err {err} {st:?}",
                t.x, t.y
            );
            if st != TrackStatus::Lost && err <= 1 {
                good[i] += 1;
            }
        }
    }
    eprintln!("frames tracked within 1 cell per track: {good:?}");
    // The most salient region is followed through every frame within one map cell.
    assert_eq!(good[0], frames as usize, "{good:?}");
}
