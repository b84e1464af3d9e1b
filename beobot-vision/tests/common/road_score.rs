//! The scoring of the road fixtures (testdata/road, see its SOURCES.md), shared by the
//! real-data tests (`tests/road_real.rs`) and the evaluation example
//! (`examples/examples/road_eval.rs`), which include this file by path.
//!
//! - York Urban: the angle between the camera ray through the estimated VP and the nearer of
//!   the two ground-truth horizontal vanishing directions, with the data set's focal length
//!   and principal point at 320×240.
//! - CamVid and KITTI: the road center on a row is the middle of the labelled road there,
//!   from its leftmost to its rightmost labelled pixel, as the dissertation's annotators
//!   marked the left and right road boundaries (4.3.1): a car or a lane marking standing on
//!   the road occludes it but does not narrow it. The error is |estimate − center| divided
//!   by that width.
#![allow(dead_code)]

use nalgebra::{Point2, Vector3};

/// York Urban focal length at 320×240 (pixels).
pub(crate) const YUD_F: f32 = 337.459;
/// York Urban principal point at 320×240 (pixels).
pub(crate) const YUD_PP: (f32, f32) = (153.776, 125.727);

/// The fixture folder.
pub(crate) const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/road");

/// The YUD images (name order) with their two horizontal ground-truth directions in the
/// pixel frame (x right, y down, z forward).
pub(crate) fn yud_truth() -> Vec<(String, Vec<Vector3<f32>>)> {
    let csv = std::fs::read_to_string(format!("{DIR}/yud/gt_vps_320x240.csv")).expect("gt csv");
    let mut gt: std::collections::BTreeMap<String, Vec<Vector3<f32>>> = Default::default();
    for line in csv
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("image"))
    {
        let c: Vec<&str> = line.split(',').collect();
        let d = |i: usize| c[i].parse::<f32>().expect("number");
        // Pixel frame direction (x − ppx, y − ppy, f) ∝ (dx, −dy, dz).
        gt.entry(c[0].to_string())
            .or_default()
            .push(Vector3::new(d(2), -d(3), d(4)).normalize());
    }
    gt.into_iter()
        .map(|(id, mut vps)| {
            // Drop the vertical VP (largest |dy|); keep the two horizontal ones.
            vps.sort_by(|a, b| a.y.abs().total_cmp(&b.y.abs()));
            vps.truncate(2);
            (id, vps)
        })
        .collect()
}

/// Angle (degrees) between the ray through `p` and the nearer ground-truth direction; 90
/// without a VP.
pub(crate) fn vp_error_deg(p: Option<Point2<f32>>, truth: &[Vector3<f32>]) -> f32 {
    p.map_or(90.0, |p| {
        let r = Vector3::new(p.x - YUD_PP.0, p.y - YUD_PP.1, YUD_F).normalize();
        truth
            .iter()
            .map(|g| r.dot(g).abs().min(1.0).acos().to_degrees())
            .fold(90.0, f32::min)
    })
}

/// Labelled road center and width on row `y` of `mask` (white = road): the middle of the
/// span from the leftmost to the rightmost road pixel. `None` on a row without road.
pub(crate) fn label_center(mask: &image::GrayImage, y: u32) -> Option<(f32, f32)> {
    if y >= mask.height() {
        return None;
    }
    let on: Vec<u32> = (0..mask.width())
        .filter(|&x| mask.get_pixel(x, y)[0] > 127)
        .collect();
    let (&a, &b) = (on.first()?, on.last()?);
    Some((0.5 * (a + b) as f32, (b - a + 1) as f32))
}

/// The median (upper one for an even count); NaN when empty.
pub(crate) fn median(v: &[f32]) -> f32 {
    let mut v = v.to_vec();
    v.sort_by(f32::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f32::NAN)
}
