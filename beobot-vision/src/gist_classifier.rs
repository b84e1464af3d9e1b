//! Segment classifier on (reduced) gist vectors: the 3-layer feed-forward network of INVT
//! `Gist/train-FFN.C` (Siagian & Itti 2007): sigmoid units, two hidden layers
//! (default 200 and 100), one output per segment, trained by online back-propagation of the
//! squared error against one-hot targets, applied only to misclassified samples, samples
//! shuffled each epoch, stopping below 1% misclassification or after 1000 epochs. The output
//! activations are the per-segment likelihoods `phi_{t,j}` of dissertation eq. 5.1.
//!
//! Training draws from an RNG seeded by the caller, so a seed reproduces the network exactly.

use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};

use crate::VisionError;
use crate::gist::check_samples;

/// Training parameters.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ClassifierParams {
    /// Hidden layer sizes, each `1..=`[`MAX_LAYER`]. Default `[200, 100]` (INVT `Gist/train-FFN.C`).
    pub hidden: [usize; 2],
    /// Learning rate (finite, > 0). Default 0.02: the toolkit's 0.002 (train-FFN) with
    /// updates on misclassified samples only stalls at a training error of 0.5 after 1000
    /// epochs on the CamVid segments of `tests/gist_camvid.rs`; 0.02 with a margin of 0.5 was
    /// chosen there on a validation split of the training frames (rates 0.02, 0.05, 0.1 and
    /// margins 0.3, 0.4, 0.5).
    pub learning_rate: f32,
    /// Epoch limit, at most [`MAX_EPOCHS`]. Default 1000.
    pub max_epochs: usize,
    /// Stop once the fraction of misclassified training samples is below this (in
    /// `[0, 1]`). Default 0.01.
    pub target_error: f64,
    /// A training sample counts as right (no update, not an error) only when its segment's
    /// output exceeds every other output by more than this (finite, in `[0, 1)`). Default 0.5
    /// (see `learning_rate`); 0 is the toolkit's rule (right means arg-max). A margin keeps
    /// training after the arg-max is right, which generalises better with few samples per
    /// segment.
    #[cfg_attr(feature = "serde", serde(default))]
    pub margin: f32,
}

/// Largest accepted layer width: hidden sizes, the segment count and the input dimension
/// (the gist vector has 544 entries). A layer's weights are `width × (fan_in + 1)` floats.
pub const MAX_LAYER: usize = 4096;

/// Largest accepted [`ClassifierParams::max_epochs`].
pub const MAX_EPOCHS: usize = 1_000_000;

impl Default for ClassifierParams {
    fn default() -> Self {
        Self {
            hidden: [200, 100],
            learning_rate: 0.02,
            max_epochs: 1000,
            target_error: 0.01,
            margin: 0.5,
        }
    }
}

/// How training ended.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TrainReport {
    /// Epochs run.
    pub epochs: usize,
    /// Fraction of training samples misclassified in the last epoch.
    pub training_error: f64,
}

/// A trained segment classifier (plain weights; serialise it with serde).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SegmentClassifier {
    /// Input length.
    pub inputs: usize,
    /// Layer sizes after the input: hidden 1, hidden 2, segments.
    pub sizes: [usize; 3],
    /// Weights per layer, row-major `(out, in + 1)` with the bias last.
    pub weights: [Vec<f32>; 3],
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

fn layer(w: &[f32], input: &[f32], out: &mut Vec<f32>, n_out: usize) {
    let n_in = input.len();
    out.clear();
    for o in 0..n_out {
        let row = &w[o * (n_in + 1)..(o + 1) * (n_in + 1)];
        let s: f32 = row[..n_in]
            .iter()
            .zip(input)
            .map(|(a, b)| a * b)
            .sum::<f32>()
            + row[n_in];
        out.push(sigmoid(s));
    }
}

impl SegmentClassifier {
    /// Trains a network on `samples` (equal-length vectors) with `labels` in
    /// `0..n_segments`, drawing initial weights and shuffles from `seed`.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] for no samples, `n_segments == 0`, a label out of
    /// range, zero-sized layers, layers or an input above [`MAX_LAYER`], more than
    /// [`MAX_EPOCHS`] epochs, a target error outside [0, 1] or a non-positive learning rate;
    /// [`VisionError::SizeMismatch`]
    /// for ragged samples or a label count that differs; [`VisionError::NonFinite`].
    ///
    /// # Example
    /// ```
    /// use beobot_vision::gist_classifier::{ClassifierParams, SegmentClassifier};
    /// let x = vec![vec![0.0, 0.0], vec![0.1, 0.0], vec![1.0, 1.0], vec![0.9, 1.0]];
    /// let y = vec![0, 0, 1, 1];
    /// let p = ClassifierParams { hidden: [8, 8], learning_rate: 0.5, margin: 0.0, ..Default::default() };
    /// let (net, report) = SegmentClassifier::train(&x, &y, 2, &p, 7).unwrap();
    /// assert!(report.training_error < 0.01);
    /// // Training stops once every sample is right (updates only touch misclassified ones).
    /// assert_eq!(net.classify(&x[2]).unwrap(), 1);
    /// assert_eq!(net.likelihoods(&x[0]).unwrap().len(), 2);
    /// ```
    pub fn train(
        samples: &[Vec<f32>],
        labels: &[usize],
        n_segments: usize,
        params: &ClassifierParams,
        seed: u64,
    ) -> Result<(Self, TrainReport), VisionError> {
        let bad = |name, reason: String| VisionError::InvalidParameter { name, reason };
        if samples.is_empty() {
            return Err(bad("samples", "need at least one sample".into()));
        }
        if labels.len() != samples.len() {
            return Err(VisionError::SizeMismatch {
                expected: (samples.len() as u32, 1),
                actual: (labels.len() as u32, 1),
            });
        }
        if n_segments == 0 || params.hidden.contains(&0) {
            return Err(bad(
                "hidden",
                "layer sizes and n_segments must be >= 1".into(),
            ));
        }
        if n_segments > MAX_LAYER || params.hidden.iter().any(|&n| n > MAX_LAYER) {
            return Err(bad(
                "hidden",
                format!("layer sizes and n_segments must be <= {MAX_LAYER}"),
            ));
        }
        if samples[0].len() > MAX_LAYER {
            return Err(bad(
                "samples",
                format!("input dimension must be <= {MAX_LAYER}"),
            ));
        }
        if params.max_epochs > MAX_EPOCHS {
            return Err(bad(
                "max_epochs",
                format!("must be <= {MAX_EPOCHS}, got {}", params.max_epochs),
            ));
        }
        crate::numeric::in_range("target_error", params.target_error, 0.0, 1.0)?;
        crate::numeric::in_range("margin", params.margin, 0.0, 0.999)?;
        if !(params.learning_rate.is_finite() && params.learning_rate > 0.0) {
            return Err(bad("learning_rate", "must be finite and > 0".into()));
        }
        let d = samples[0].len();
        check_samples(samples, d)?;
        for &l in labels {
            if l >= n_segments {
                return Err(bad(
                    "labels",
                    format!("label {l} >= n_segments {n_segments}"),
                ));
            }
        }
        let mut rng = StdRng::seed_from_u64(seed);
        let sizes = [params.hidden[0], params.hidden[1], n_segments];
        let fan_in = [d, sizes[0], sizes[1]];
        let weights = [0, 1, 2].map(|l| {
            let a = 1.0 / ((fan_in[l] + 1) as f32).sqrt();
            (0..sizes[l] * (fan_in[l] + 1))
                .map(|_| rng.random_range(-a..a))
                .collect::<Vec<f32>>()
        });
        let mut net = Self {
            inputs: d,
            sizes,
            weights,
        };
        let mut order: Vec<usize> = (0..samples.len()).collect();
        let mut acts = [Vec::new(), Vec::new(), Vec::new()];
        let mut report = TrainReport {
            epochs: 0,
            training_error: 1.0,
        };
        let lr = params.learning_rate;
        for epoch in 0..params.max_epochs {
            order.shuffle(&mut rng);
            let mut wrong = 0usize;
            for &i in &order {
                net.forward(&samples[i], &mut acts);
                if right(&acts[2], labels[i], params.margin) {
                    continue;
                }
                wrong += 1;
                net.backprop(&samples[i], labels[i], &acts, lr);
            }
            report = TrainReport {
                epochs: epoch + 1,
                training_error: wrong as f64 / samples.len() as f64,
            };
            if report.training_error < params.target_error {
                break;
            }
        }
        Ok((net, report))
    }

    fn forward(&self, x: &[f32], acts: &mut [Vec<f32>; 3]) {
        let [a0, a1, a2] = acts;
        layer(&self.weights[0], x, a0, self.sizes[0]);
        layer(&self.weights[1], a0, a1, self.sizes[1]);
        layer(&self.weights[2], a1, a2, self.sizes[2]);
    }

    fn backprop(&mut self, x: &[f32], label: usize, acts: &[Vec<f32>; 3], lr: f32) {
        // Squared error with sigmoid units: delta = (y - t) y (1 - y).
        let d2: Vec<f32> = acts[2]
            .iter()
            .enumerate()
            .map(|(j, &y)| (y - if j == label { 1.0 } else { 0.0 }) * y * (1.0 - y))
            .collect();
        // Whole weight rows times each output's delta (contiguous, vectorises); each input's
        // sum still runs over the outputs in order, as a column walk would.
        let back = |w: &[f32], n_in: usize, delta: &[f32], act: &[f32]| -> Vec<f32> {
            let mut s = vec![0.0f32; n_in];
            for (o, &d) in delta.iter().enumerate() {
                let row = &w[o * (n_in + 1)..o * (n_in + 1) + n_in];
                for (si, &wv) in s.iter_mut().zip(row) {
                    *si += d * wv;
                }
            }
            s.iter()
                .zip(act)
                .map(|(&si, &a)| si * a * (1.0 - a))
                .collect()
        };
        let d1 = back(&self.weights[2], self.sizes[1], &d2, &acts[1]);
        let d0 = back(&self.weights[1], self.sizes[0], &d1, &acts[0]);
        let step = |w: &mut [f32], delta: &[f32], input: &[f32]| {
            let n_in = input.len();
            for (o, &d) in delta.iter().enumerate() {
                let row = &mut w[o * (n_in + 1)..(o + 1) * (n_in + 1)];
                for (wv, &a) in row[..n_in].iter_mut().zip(input) {
                    *wv -= lr * d * a;
                }
                row[n_in] -= lr * d;
            }
        };
        step(&mut self.weights[2], &d2, &acts[1]);
        step(&mut self.weights[1], &d1, &acts[0]);
        step(&mut self.weights[0], &d0, x);
    }

    /// Output activation per segment, each in `(0, 1)` (eq. 5.1's `phi`).
    ///
    /// # Errors
    /// [`VisionError::SizeMismatch`] for a wrong input length, [`VisionError::NonFinite`].
    pub fn likelihoods(&self, x: &[f32]) -> Result<Vec<f64>, VisionError> {
        if x.len() != self.inputs {
            return Err(VisionError::SizeMismatch {
                expected: (self.inputs as u32, 1),
                actual: (x.len() as u32, 1),
            });
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(VisionError::NonFinite);
        }
        let mut acts = [Vec::new(), Vec::new(), Vec::new()];
        self.forward(x, &mut acts);
        Ok(acts[2].iter().map(|&v| f64::from(v)).collect())
    }

    /// The most likely segment.
    ///
    /// # Errors
    /// As [`SegmentClassifier::likelihoods`].
    pub fn classify(&self, x: &[f32]) -> Result<usize, VisionError> {
        let l = self.likelihoods(x)?;
        Ok(argmax_f64(&l))
    }
}

/// The label's output is the arg-max (margin 0) or beats every other output by `margin`.
fn right(out: &[f32], label: usize, margin: f32) -> bool {
    let other = out
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != label)
        .fold(f32::NEG_INFINITY, |m, (_, &v)| m.max(v));
    if margin == 0.0 {
        // Ties go to the lowest index, as in `classify`.
        out.iter()
            .enumerate()
            .all(|(j, &v)| j == label || v < out[label] || (v == out[label] && j > label))
    } else {
        out[label] - other > margin
    }
}

fn argmax_f64(v: &[f64]) -> usize {
    v.iter()
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |b, (i, &x)| if x > b.1 { (i, x) } else { b },
        )
        .0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three clusters in 80-D (the reduced gist size), 20 samples each.
    fn clusters(seed: u64) -> (Vec<Vec<f32>>, Vec<usize>) {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut x = Vec::new();
        let mut y = Vec::new();
        for c in 0..3 {
            for _ in 0..20 {
                x.push(
                    (0..80)
                        .map(|i| if i % 3 == c { 1.0 } else { 0.0 } + rng.random_range(-0.3..0.3))
                        .collect(),
                );
                y.push(c);
            }
        }
        (x, y)
    }

    #[test]
    fn learns_clusters_deterministically() {
        let (x, y) = clusters(1);
        let p = ClassifierParams {
            learning_rate: 0.1,
            margin: 0.0,
            ..ClassifierParams::default()
        };
        let (a, ra) = SegmentClassifier::train(&x, &y, 3, &p, 42).unwrap();
        let (b, _) = SegmentClassifier::train(&x, &y, 3, &p, 42).unwrap();
        assert_eq!(a, b, "same seed, same network");
        assert!(ra.training_error < 0.01, "{ra:?}");
        let (xt, yt) = clusters(2);
        let correct = xt
            .iter()
            .zip(&yt)
            .filter(|(v, l)| a.classify(v).unwrap() == **l)
            .count();
        assert!(correct >= 57, "{correct}/60 on held-out samples");
        for v in &xt {
            assert!(
                a.likelihoods(v)
                    .unwrap()
                    .iter()
                    .all(|&p| p > 0.0 && p < 1.0)
            );
        }
        #[cfg(feature = "serde")]
        {
            let j = serde_json::to_string(&a).unwrap();
            assert_eq!(serde_json::from_str::<SegmentClassifier>(&j).unwrap(), a);
        }
    }

    #[test]
    fn errors() {
        let p = ClassifierParams::default();
        assert!(SegmentClassifier::train(&[], &[], 2, &p, 0).is_err());
        assert!(SegmentClassifier::train(&[vec![0.0]], &[2], 2, &p, 0).is_err());
        assert!(SegmentClassifier::train(&[vec![0.0], vec![0.0, 1.0]], &[0, 1], 2, &p, 0).is_err());
        assert!(SegmentClassifier::train(&[vec![f32::NAN]], &[0], 1, &p, 0).is_err());
        let q = ClassifierParams {
            max_epochs: 1,
            hidden: [2, 2],
            ..p
        };
        let (n, _) = SegmentClassifier::train(&[vec![0.0, 1.0]], &[0], 1, &q, 0).unwrap();
        assert!(n.likelihoods(&[1.0]).is_err());
    }
}
