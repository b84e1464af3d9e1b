//! Road recognisers on real data (testdata/road, see its SOURCES.md): YUD vanishing points
//! within 5° of a ground-truth horizontal VP (f = 337.459 px at 320×240), and the road-centre
//! error against CamVid road labels and KITTI ego-lane labels as a fraction of the labelled
//! width. The asserted figures are regression guards just below what the code reaches; the
//! measured values are printed (run with --nocapture).

use beobot_vision::road::fusion::FusedRoadEstimator;
use beobot_vision::road::gabor_boundary::{BoundaryParams, detect_gabor_road};
use beobot_vision::road::gabor_vp::GaborVpParams;
use beobot_vision::road::hough::{HoughRoadParams, recognize_road};
use beobot_vision::road::region::{RoadRegionEstimator, RoadRegionParams};
use nalgebra::{Point2, Vector3};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/road");
const F: f32 = 337.459;
const PP: (f32, f32) = (153.776, 125.727);

fn yud() -> Vec<(String, image::RgbImage, Vec<Vector3<f32>>)> {
    let csv = std::fs::read_to_string(format!("{DIR}/yud/gt_vps_320x240.csv")).unwrap();
    let mut gt: std::collections::BTreeMap<String, Vec<Vector3<f32>>> = Default::default();
    for line in csv
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("image"))
    {
        let c: Vec<&str> = line.split(',').collect();
        let d = |i: usize| c[i].parse::<f32>().unwrap();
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
            let img = image::open(format!("{DIR}/yud/{id}.jpg"))
                .unwrap()
                .to_rgb8();
            (id, img, vps)
        })
        .collect()
}

fn angle_deg(p: Point2<f32>, gt: &Vector3<f32>) -> f32 {
    let r = Vector3::new(p.x - PP.0, p.y - PP.1, F).normalize();
    r.dot(gt).abs().min(1.0).acos().to_degrees()
}

fn gray(img: &image::RgbImage) -> image::GrayImage {
    image::DynamicImage::ImageRgb8(img.clone()).to_luma8()
}

#[test]
fn yud_vp_within_5_degrees() {
    let data = yud();
    assert_eq!(data.len(), 51);
    let (mut hough_ok, mut gabor_ok, mut hough_found) = (0usize, 0usize, 0usize);
    for (_, img, vps) in &data {
        let h = recognize_road(&gray(img), &HoughRoadParams::default()).unwrap();
        if let Some(vp) = h.vp {
            hough_found += 1;
            if vps.iter().any(|g| angle_deg(vp, g) <= 5.0) {
                hough_ok += 1;
            }
        }
        let g =
            detect_gabor_road(img, &GaborVpParams::default(), &BoundaryParams::default()).unwrap();
        if let Some(vp) = g.vp
            && vps.iter().any(|gt| angle_deg(vp, gt) <= 5.0)
        {
            gabor_ok += 1;
        }
    }
    let n = data.len() as f32;
    eprintln!(
        "YUD (51): Hough VP within 5°: {hough_ok} ({:.1} %), found {hough_found}; Gabor VP within 5°: {gabor_ok} ({:.1} %)",
        100.0 * hough_ok as f32 / n,
        100.0 * gabor_ok as f32 / n
    );
    assert!(hough_ok >= HOUGH_YUD_GUARD, "Hough {hough_ok}");
    assert!(gabor_ok >= GABOR_YUD_GUARD, "Gabor {gabor_ok}");
}

/// Reached: 13 of 51 (25.5 %); only 25 images have a horizontal VP the horizon-row vote can
/// reach (within 35 px of row 130, x in −90..410).
const HOUGH_YUD_GUARD: usize = 13;
/// Reached: 3 of 51 (5.9 %); 21 images have a horizontal VP near the candidate box.
const GABOR_YUD_GUARD: usize = 3;

/// Labelled road centre and width on row `y`: the longest run of labelled pixels.
fn label_centre(mask: &image::GrayImage, y: u32) -> Option<(f32, f32)> {
    let (mut best, mut start) = ((0u32, 0u32), None);
    for x in 0..=mask.width() {
        let on = x < mask.width() && mask.get_pixel(x, y)[0] > 127;
        match (on, start) {
            (true, None) => start = Some(x),
            (false, Some(s)) => {
                if x - s > best.1 - best.0 {
                    best = (s, x);
                }
                start = None;
            }
            _ => {}
        }
    }
    (best.1 > best.0).then(|| (0.5 * (best.0 + best.1 - 1) as f32, (best.1 - best.0) as f32))
}

struct CentreStats {
    errors: Vec<f32>,
    missing: usize,
}

impl CentreStats {
    fn mean(&self) -> f32 {
        self.errors.iter().sum::<f32>() / self.errors.len().max(1) as f32
    }
    fn median(&self) -> f32 {
        let mut e = self.errors.clone();
        e.sort_by(f32::total_cmp);
        e.get(e.len() / 2).copied().unwrap_or(f32::NAN)
    }
}

/// Runs the four recognisers on (image, mask) pairs and returns their centre errors as
/// fractions of the labelled width, on the region estimator's centre row.
fn centre_errors(pairs: &[(image::RgbImage, image::GrayImage)]) -> [CentreStats; 4] {
    let mut out: [CentreStats; 4] = std::array::from_fn(|_| CentreStats {
        errors: Vec::new(),
        missing: 0,
    });
    for (img, mask) in pairs {
        let (w, h) = img.dimensions();
        let rp = RoadRegionParams::default();
        let sy = h as f32 / rp.work_height as f32;
        let row = ((rp.work_height as f32 - 1.0 - rp.centre_row as f32) + 0.5) * sy - 0.5;
        let Some((truth, width)) = label_centre(mask, row.round() as u32) else {
            continue;
        };
        let hough = recognize_road(&gray(img), &HoughRoadParams::for_size(w, h)).unwrap();
        let hc = match (hough.left, hough.right) {
            (Some(l), Some(r)) => Some(0.5 * (l.x_at(row) + r.x_at(row))),
            _ => None,
        };
        let gabor =
            detect_gabor_road(img, &GaborVpParams::default(), &BoundaryParams::default()).unwrap();
        let region = RoadRegionEstimator::new(rp).update(img).unwrap();
        let fused = FusedRoadEstimator::with_defaults()
            .unwrap()
            .update(img)
            .unwrap();
        let found = [
            hc,
            gabor.center_at(row),
            region.center_x,
            fused.fused.map(|f| f.center_x),
        ];
        for (s, c) in out.iter_mut().zip(found) {
            match c {
                Some(c) => s.errors.push((c - truth).abs() / width),
                None => s.missing += 1,
            }
        }
    }
    out
}

fn report(name: &str, s: &[CentreStats; 4]) {
    for (m, st) in ["hough", "gabor", "region", "fused"].iter().zip(s) {
        eprintln!(
            "{name} {m:6}: centre error / road width: mean {:.3}, median {:.3} over {} images, {} without a centre",
            st.mean(),
            st.median(),
            st.errors.len(),
            st.missing
        );
    }
}

fn load_pairs(sub: &str, suffix: &str) -> Vec<(image::RgbImage, image::GrayImage)> {
    let mut names: Vec<_> = std::fs::read_dir(format!("{DIR}/{sub}"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "jpg"))
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|p| {
            let stem = p.file_stem().unwrap().to_string_lossy().to_string();
            let img = image::open(&p).unwrap().to_rgb8();
            let mask = image::open(format!("{DIR}/{sub}/{stem}{suffix}"))
                .unwrap()
                .to_luma8();
            (img, mask)
        })
        .collect()
}

#[test]
fn camvid_road_centre_error() {
    let pairs = load_pairs("camvid", "_road.png");
    assert_eq!(pairs.len(), 15);
    let s = centre_errors(&pairs);
    report("CamVid", &s);
    // Reached: hough 0.218 (2 of 15 with both boundaries), gabor 0.281, region 0.354,
    // fused 0.275 (means; medians 0.302, 0.132, 0.140, 0.123).
    assert!(s[0].errors.len() >= 2);
    for (st, guard) in s[1..].iter().zip([0.29, 0.36, 0.28]) {
        assert_eq!(st.errors.len(), 15);
        assert!(st.mean() <= guard, "{} > {guard}", st.mean());
    }
}

#[test]
fn kitti_lane_centre_error() {
    let pairs = load_pairs("kitti", "_lane.png");
    assert_eq!(pairs.len(), 5);
    let s = centre_errors(&pairs);
    report("KITTI", &s);
    // Reached (ego-lane labels, narrower than the road): gabor 0.377, region 0.339,
    // fused 0.370 (means over 5).
    for (st, guard) in s[1..].iter().zip([0.38, 0.35, 0.38]) {
        assert_eq!(st.errors.len(), 5);
        assert!(st.mean() <= guard, "{} > {guard}", st.mean());
    }
}
