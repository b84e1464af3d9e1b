//! Real-data check of the saliency map against human fixation density on 100 MIT1003 images
//! (Judd et al. 2009), downscaled to at most 256 px (testdata/saliency/SOURCES.md).
//!
//! Metrics (Bylinskii et al., "What do different evaluation metrics tell us about saliency
//! models?"), computed at the fixture size with our map bilinearly upsampled to it:
//! CC (Pearson correlation), KL (human || ours, both normalised to sum 1, eps 1e-12 — lower is
//! better) and SIM (sum of pixel-wise minima of the two distributions).

use std::path::{Path, PathBuf};

use beobot_vision::pyramid::{FloatImage, resize_bilinear};
use beobot_vision::saliency::{SaliencyParams, saliency_maps};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/saliency");

/// Mean CC of our maps measured when the guard was set (see the report in SOURCES.md).
const MEASURED_MEAN_CC: f64 = 0.2240;

fn names() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(Path::new(DATA).join("stimuli"))
        .expect("fixtures present")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".jpg"))
        .collect();
    v.sort();
    v
}

fn to_dist(v: &[f64]) -> Vec<f64> {
    let s: f64 = v.iter().sum();
    if s > 0.0 {
        v.iter().map(|x| x / s).collect()
    } else {
        vec![1.0 / v.len() as f64; v.len()]
    }
}

fn cc(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa == 0.0 || sbb == 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

fn kl(human: &[f64], ours: &[f64]) -> f64 {
    let (p, q) = (to_dist(human), to_dist(ours));
    p.iter()
        .zip(&q)
        .map(|(p, q)| p * (1e-12 + p / (q + 1e-12)).ln())
        .sum()
}

fn sim(a: &[f64], b: &[f64]) -> f64 {
    let (p, q) = (to_dist(a), to_dist(b));
    p.iter().zip(&q).map(|(x, y)| x.min(*y)).sum()
}

fn gaussian_baseline(w: u32, h: u32) -> Vec<f64> {
    // Centred Gaussian, sigma = 1/4 of each side (a common centre-bias baseline).
    let (sx, sy) = (w as f64 / 4.0, h as f64 / 4.0);
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    (0..h)
        .flat_map(|y| {
            (0..w).map(move |x| {
                let dx = (x as f64 - cx) / sx;
                let dy = (y as f64 - cy) / sy;
                (-(dx * dx + dy * dy) / 2.0).exp()
            })
        })
        .collect()
}

/// Stimulus `n` and its human fixation density (same size) as f64.
fn stimulus(n: &str) -> (image::RgbImage, Vec<f64>) {
    let img = image::open(Path::new(DATA).join("stimuli").join(n))
        .unwrap()
        .to_rgb8();
    let fix = image::open(Path::new(DATA).join("fixation_maps").join(n))
        .unwrap()
        .to_luma8();
    assert_eq!(img.dimensions(), fix.dimensions(), "{n}");
    let human = fix.as_raw().iter().map(|&v| f64::from(v)).collect();
    (img, human)
}

/// The model's saliency map of `img`, bilinearly resized to the image size.
fn model_map(img: &image::RgbImage, params: &SaliencyParams) -> FloatImage {
    let maps = saliency_maps(img, params).unwrap();
    let (w, h) = img.dimensions();
    resize_bilinear(&maps.saliency, w, h).unwrap()
}

struct Scores {
    cc: f64,
    kl: f64,
    sim: f64,
}

fn score(human: &[f64], map: &[f64]) -> Scores {
    Scores {
        cc: cc(human, map),
        kl: kl(human, map),
        sim: sim(human, map),
    }
}

#[test]
fn mit1003_saliency_beats_uniform_and_is_stable() {
    let names = names();
    assert_eq!(names.len(), 100, "expected the 100 MIT1003 fixtures");
    let params = SaliencyParams::default();
    let (mut ours, mut uni, mut gau) = (Vec::new(), Vec::new(), Vec::new());
    let mut beats_uniform = 0;
    for n in &names {
        let (img, human) = stimulus(n);
        let (w, h) = img.dimensions();
        let up = model_map(&img, &params);
        let m: Vec<f64> = up.as_raw().iter().map(|&v| f64::from(v)).collect();
        let s = score(&human, &m);
        // A uniform map has zero variance: CC 0 by definition.
        let u = score(&human, &vec![1.0; m.len()]);
        if s.cc > u.cc {
            beats_uniform += 1;
        }
        ours.push(s);
        uni.push(u);
        gau.push(score(&human, &gaussian_baseline(w, h)));
    }
    let mean = |v: &[Scores], f: fn(&Scores) -> f64| v.iter().map(f).sum::<f64>() / v.len() as f64;
    for (name, v) in [
        ("ours", &ours),
        ("uniform", &uni),
        ("centre gaussian", &gau),
    ] {
        eprintln!(
            "{name:>16}: CC {:.4}  KL {:.4}  SIM {:.4}",
            mean(v, |s| s.cc),
            mean(v, |s| s.kl),
            mean(v, |s| s.sim)
        );
    }
    eprintln!("ours beats uniform CC on {beats_uniform}/100");
    assert!(
        beats_uniform >= 90,
        "only {beats_uniform}/100 beat the uniform map"
    );
    let m = mean(&ours, |s| s.cc);
    assert!(
        (m - MEASURED_MEAN_CC).abs() <= 0.02,
        "mean CC {m:.4} drifted from the measured {MEASURED_MEAN_CC:.4}"
    );
}

/// Rebuilds testdata/saliency from the full-size MIT1003 subset:
/// `BEOBOT_MIT1003_SRC=/work/shared/data/saliency/mit1003_subset100 cargo test -p beobot-vision
/// --test mit1003_saliency -- --ignored regenerate`.
#[test]
#[ignore = "regenerates fixtures from the original data"]
fn regenerate_fixtures() {
    use image::codecs::jpeg::JpegEncoder;
    use image::imageops::FilterType;
    let src = PathBuf::from(std::env::var("BEOBOT_MIT1003_SRC").expect("set BEOBOT_MIT1003_SRC"));
    for sub in ["stimuli", "fixation_maps"] {
        std::fs::create_dir_all(Path::new(DATA).join(sub)).unwrap();
    }
    let mut names: Vec<_> = std::fs::read_dir(src.join("stimuli"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    for n in names {
        let img = image::open(src.join("stimuli").join(&n)).unwrap().to_rgb8();
        let fix = image::open(src.join("fixation_maps").join(&n))
            .unwrap()
            .to_luma8();
        let (w, h) = img.dimensions();
        let s = 256.0 / w.max(h) as f64;
        let (nw, nh) = (
            ((w as f64 * s).round() as u32).max(1),
            ((h as f64 * s).round() as u32).max(1),
        );
        let img = image::imageops::resize(&img, nw, nh, FilterType::Triangle);
        let fix = image::imageops::resize(&fix, nw, nh, FilterType::Triangle);
        let mut f = std::fs::File::create(Path::new(DATA).join("stimuli").join(&n)).unwrap();
        JpegEncoder::new_with_quality(&mut f, 85)
            .encode_image(&img)
            .unwrap();
        let mut f = std::fs::File::create(Path::new(DATA).join("fixation_maps").join(&n)).unwrap();
        JpegEncoder::new_with_quality(&mut f, 90)
            .encode_image(&fix)
            .unwrap();
    }
}

#[test]
#[ignore = "parameter exploration"]
fn explore() {
    use beobot_vision::normalize::Normalization;
    let names = names();
    let variants: Vec<(&str, SaliencyParams)> = vec![
        (
            "localmax",
            SaliencyParams {
                normalization: Normalization::LocalMax,
                ..SaliencyParams::default()
            },
        ),
        (
            "lm d234",
            SaliencyParams {
                normalization: Normalization::LocalMax,
                deltas: vec![2, 3, 4],
                ..SaliencyParams::default()
            },
        ),
        ("iter", SaliencyParams::default()),
        (
            "lm noatt",
            SaliencyParams {
                normalization: Normalization::LocalMax,
                attenuate_borders: false,
                ..SaliencyParams::default()
            },
        ),
    ];
    for (name, p) in variants {
        let (mut c, mut cb) = (0.0, 0.0);
        let mut beat = 0;
        let mut beatb = 0;
        for n in &names {
            let (img, human) = stimulus(n);
            let (w, h) = img.dimensions();
            let maps = saliency_maps(&img, &p).unwrap();
            let up = resize_bilinear(&maps.saliency, w, h).unwrap();
            let m: Vec<f64> = up.as_raw().iter().map(|&v| f64::from(v)).collect();
            let s = cc(&human, &m);
            c += s;
            if s > 0.0 {
                beat += 1;
            }
            let sm = beobot_vision::pyramid::separable_filter(
                &maps.saliency,
                &[1.0, 4.0, 6.0, 4.0, 1.0],
            )
            .unwrap();
            let sm =
                beobot_vision::pyramid::separable_filter(&sm, &[1.0, 4.0, 6.0, 4.0, 1.0]).unwrap();
            let up = resize_bilinear(&sm, w, h).unwrap();
            let m: Vec<f64> = up.as_raw().iter().map(|&v| f64::from(v)).collect();
            let sb = cc(&human, &m);
            cb += sb;
            if sb > 0.0 {
                beatb += 1;
            }
        }
        eprintln!(
            "{name:>14}: CC {:.4} blurred {:.4} beat {beat} {beatb}",
            c / 100.0,
            cb / 100.0
        );
    }
}
