//! One Gabor road frame's stages, for instruction counts (`valgrind --tool=callgrind`):
//! `gabor_vote_count FRAME [N]` runs the orientation field and the single-image VP vote of
//! the road estimator's Gabor variant N times (default 1) on FRAME at 320×240.

use beobot_vision::road::Camera;
use beobot_vision::road::gabor_vp::{GaborVpParams, detect_vanishing_point, orientation_field};

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("usage: gabor_vote_count FRAME [N]");
    let n: usize = args.next().map_or(1, |v| v.parse().expect("N"));
    let rgb = image::open(path).expect("frame").to_rgb8();
    let rgb = image::imageops::resize(&rgb, 320, 240, image::imageops::FilterType::Triangle);
    let small = image::imageops::resize(&rgb, 160, 120, image::imageops::FilterType::Triangle);
    let gray = image::DynamicImage::ImageRgb8(small).to_luma8();
    let p = GaborVpParams::steerable(&Camera::beobot(320, 240));
    let field = orientation_field(&gray, &p).expect("field");
    let mut last = None;
    for _ in 0..n {
        last = detect_vanishing_point(std::hint::black_box(&field), &p);
    }
    println!("{last:?}");
}
