//! Gist segment recognition on real driving frames (dissertation 5.2.1; Siagian & Itti 2007):
//! the 367 CamVid training frames of testdata/gist (three sequences, 160x120), each sequence
//! split into contiguous chunks of about 25 frames as segments (14 in all), trained on
//! alternate frames and tested on the others. The classifier (PCA + ICA to 80 dimensions, then
//! the 80-200-100-14 network) is reported beside a nearest-neighbor classifier on the raw
//! 544-value gist and on the PCA + ICA output. The network's training rate and margin (the
//! `ClassifierParams` defaults) were chosen on a validation split of the training frames
//! (`camvid_classifier_selection`, ignored by default: nine trainings); the test frames are
//! only scored.
//!
//! The segments below 80 % (8 and 10 with seed 0; 3 with other seeds) are chunks whose frames
//! show a neighbor's place: segment 8 spans a gap in sequence 0016E5 (frames 01920-02400, then
//! 04350-04590, about a minute later on the street where segment 9 starts), segment 10 opens
//! with the car waiting at segment 9's junction and ends on segment 11's street, and segment
//! 3 (a petrol station, then the car park that segment 4 continues) shares its last frames
//! with segment 4. Chunks of equal frame count are not always distinct places.
//!
//! `cargo test -p beobot-vision --test gist_camvid -- --nocapture` prints the table;
//! `-- --ignored --nocapture` reruns the selection.

use std::path::Path;

use beobot_vision::gist::{IcaParams, PcaIca, gist};
use beobot_vision::gist_classifier::{ClassifierParams, SegmentClassifier};
use beobot_vision::saliency::SaliencyParams;

const DATA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../testdata/gist/camvid_train_160x120"
);

/// Frames per segment (about).
const CHUNK: f64 = 25.0;

/// Reduced gist size (Siagian & Itti 2007).
const REDUCED: usize = 80;

/// Candidate training rates and margins of the network, chosen on a validation split of the
/// training frames (alternate training frames: the frames at positions 0 mod 4 fit, 2 mod 4
/// validate). The toolkit's 0.002 with updates on misclassified samples only stalls at a
/// training error of 0.5 after 1000 epochs on these frames, so the grid starts at 0.02; a
/// margin keeps training past the decision boundary. Margins 0, 0.1 and 0.2 validated at
/// 0.61-0.65, 0.66-0.69 and 0.74-0.77 for these rates (seed 0) and are left out of the grid
/// to keep the test short.
const LEARNING_RATES: [f32; 3] = [0.02, 0.05, 0.1];
const MARGINS: [f32; 3] = [0.3, 0.4, 0.5];

/// Training seed of the network (the selection used it too). Held-out rate with the
/// defaults: 0.896 (seeds 0, 1, 2 gave 0.891, 0.896, 0.902 before the center-surround
/// repeated the surround pixels as the toolkit does).
const SEED: u64 = 0;

struct Frame {
    gist: Vec<f32>,
    segment: usize,
    train: bool,
}

/// (sequence, frame number) of a file name such as `0006R0_f00930.jpg`.
fn key(name: &str) -> (String, u64) {
    let (seq, rest) = name.split_once('_').expect("sequence_frame.jpg");
    let digits: String = rest.chars().filter(char::is_ascii_digit).collect();
    (seq.to_string(), digits.parse().expect("frame number"))
}

fn frames() -> (Vec<Frame>, usize) {
    let mut names: Vec<String> = std::fs::read_dir(DATA)
        .expect("fixtures present")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".jpg"))
        .collect();
    names.sort_by_key(|n| key(n));
    assert_eq!(names.len(), 367, "expected the 367 CamVid training frames");
    let mut seqs: Vec<(String, Vec<String>)> = Vec::new();
    for n in names {
        let s = key(&n).0;
        match seqs.last_mut() {
            Some((k, v)) if *k == s => v.push(n),
            _ => seqs.push((s, vec![n])),
        }
    }
    let params = SaliencyParams::default();
    let mut out = Vec::new();
    let mut segment0 = 0;
    for (_, files) in &seqs {
        let len = files.len();
        let chunks = ((len as f64 / CHUNK).round() as usize).max(1);
        for (i, f) in files.iter().enumerate() {
            let img = image::open(Path::new(DATA).join(f)).unwrap().to_rgb8();
            assert_eq!(img.dimensions(), (160, 120), "{f}");
            out.push(Frame {
                gist: gist(&img, &params).unwrap(),
                segment: segment0 + i * chunks / len,
                train: i % 2 == 0,
            });
        }
        segment0 += chunks;
    }
    (out, segment0)
}

fn dist2(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Label of the nearest training vector.
fn nearest(train: &[(Vec<f32>, usize)], v: &[f32]) -> usize {
    train
        .iter()
        .map(|(t, l)| (dist2(t, v), *l))
        .fold((f32::INFINITY, 0), |b, x| if x.0 < b.0 { x } else { b })
        .1
}

/// Per-segment and overall recognition rate of `predict` on the test frames.
fn rates(
    test: &[&Frame],
    n_seg: usize,
    mut predict: impl FnMut(&Frame) -> usize,
) -> (Vec<f64>, f64) {
    let (mut hit, mut all) = (vec![0usize; n_seg], vec![0usize; n_seg]);
    for f in test {
        all[f.segment] += 1;
        if predict(f) == f.segment {
            hit[f.segment] += 1;
        }
    }
    let per = hit
        .iter()
        .zip(&all)
        .map(|(&h, &a)| h as f64 / a as f64)
        .collect();
    (per, hit.iter().sum::<usize>() as f64 / test.len() as f64)
}

fn classifier_params(learning_rate: f32, margin: f32) -> ClassifierParams {
    ClassifierParams {
        learning_rate,
        margin,
        ..ClassifierParams::default()
    }
}

/// PCA + ICA and the network fitted on `fit`, and the fraction of `eval` recognized.
fn fit_and_score(
    fit: &[&Frame],
    eval: &[&Frame],
    n_seg: usize,
    p: &ClassifierParams,
    seed: u64,
) -> (f64, Vec<f64>) {
    let samples: Vec<Vec<f32>> = fit.iter().map(|f| f.gist.clone()).collect();
    let labels: Vec<usize> = fit.iter().map(|f| f.segment).collect();
    let ica = PcaIca::fit(&samples, REDUCED, &IcaParams::default()).unwrap();
    let reduced: Vec<Vec<f32>> = samples.iter().map(|s| ica.transform(s).unwrap()).collect();
    let (net, _) = SegmentClassifier::train(&reduced, &labels, n_seg, p, seed).unwrap();
    let (per, all) = rates(eval, n_seg, |f| {
        net.classify(&ica.transform(&f.gist).unwrap()).unwrap()
    });
    (all, per)
}

#[test]
fn camvid_segments_are_recognized_from_gist() {
    let (frames, n_seg) = frames();
    assert_eq!(n_seg, 14);
    let train: Vec<&Frame> = frames.iter().filter(|f| f.train).collect();
    let test: Vec<&Frame> = frames.iter().filter(|f| !f.train).collect();
    let params = ClassifierParams::default();

    let samples: Vec<Vec<f32>> = train.iter().map(|f| f.gist.clone()).collect();
    let labels: Vec<usize> = train.iter().map(|f| f.segment).collect();
    let ica = PcaIca::fit(&samples, REDUCED, &IcaParams::default()).unwrap();
    let reduced: Vec<Vec<f32>> = samples.iter().map(|s| ica.transform(s).unwrap()).collect();
    let (net_all, net_per) = fit_and_score(&train, &test, n_seg, &params, SEED);

    let raw_db: Vec<(Vec<f32>, usize)> = samples.iter().cloned().zip(labels.clone()).collect();
    let red_db: Vec<(Vec<f32>, usize)> = reduced.iter().cloned().zip(labels.clone()).collect();
    let (raw_per, raw_all) = rates(&test, n_seg, |f| nearest(&raw_db, &f.gist));
    let (red_per, red_all) = rates(&test, n_seg, |f| {
        nearest(&red_db, &ica.transform(&f.gist).unwrap())
    });
    eprintln!(
        "rate {}, margin {}; train {} frames, test {}, {n_seg} segments; ICA {} iterations (converged {})",
        params.learning_rate,
        params.margin,
        train.len(),
        test.len(),
        ica.iterations,
        ica.converged,
    );
    eprintln!("segment | network | NN raw gist | NN PCA+ICA");
    for s in 0..n_seg {
        eprintln!(
            "{s:>7} | {:>7.3} | {:>11.3} | {:>10.3}",
            net_per[s], raw_per[s], red_per[s]
        );
    }
    eprintln!("overall | {net_all:>7.3} | {raw_all:>11.3} | {red_all:>10.3}");
    // Target: 80 % overall (the dissertation's campus figure); measured 0.891.
    assert!(net_all >= 0.80, "overall {net_all:.3}");
    // Every segment is recognized well above chance (1/14).
    assert!(net_per.iter().all(|&r| r >= 0.4), "per segment {net_per:?}");
    // The baselines: nearest neighbor on the raw gist 0.891, on the PCA + ICA output 0.858.
    assert!(raw_all >= 0.8 && red_all >= 0.8, "{raw_all} {red_all}");
}

/// How the `ClassifierParams` defaults were chosen: every rate and margin of the grid trained
/// on half the training frames and scored on the other half (first best in grid order).
#[test]
#[ignore = "the selection behind the classifier defaults: nine trainings, minutes"]
fn camvid_classifier_selection() {
    let (frames, n_seg) = frames();
    let train: Vec<&Frame> = frames.iter().filter(|f| f.train).collect();
    let fit: Vec<&Frame> = train.iter().copied().step_by(2).collect();
    let val: Vec<&Frame> = train.iter().copied().skip(1).step_by(2).collect();
    let mut best = (f64::NEG_INFINITY, 0.0, 0.0);
    eprintln!(
        "validation ({} fit, {} validate): rate margin -> recognized",
        fit.len(),
        val.len()
    );
    for &lr in &LEARNING_RATES {
        for &m in &MARGINS {
            let (v, _) = fit_and_score(&fit, &val, n_seg, &classifier_params(lr, m), SEED);
            eprintln!("  {lr:<5} {m:<4} -> {v:.3}");
            if v > best.0 {
                best = (v, lr, m);
            }
        }
    }
    let d = ClassifierParams::default();
    assert_eq!((best.1, best.2), (d.learning_rate, d.margin), "{best:?}");
}
