//! The parameters of the saliency front end and their named configurations.

use crate::VisionError;
use crate::channels::BEOBOT_LUMINANCE_THRESHOLD;
use crate::gabor::GaborParams;
use crate::normalize::Normalization;
use crate::oriented::OrientedParams;
use crate::pyramid::{binomial5, min_size_for_levels, normalized_kernel};

/// Where the orientation sub-channels come from.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum OrientationFilter {
    /// The toolkit's oriented pyramid (INVT `buildPyrOriented`, what Beobot ran): see
    /// [`crate::oriented`]. The number of orientations is `gabor.orientations`.
    OrientedPyramid(OrientedParams),
    /// Separable Gabor bank (`gabor`) on each level of the 5-tap intensity pyramid
    /// (SaliencyToolbox `gaborFilterMap`).
    Gabor,
}

impl Default for OrientationFilter {
    fn default() -> Self {
        Self::OrientedPyramid(OrientedParams::default())
    }
}

/// How the surround level is brought to the center level's size in `|C(c) - S(s)|`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum SurroundResampling {
    /// Each surround pixel is repeated over the `2^delta x 2^delta` block of center pixels it
    /// covers (the toolkit's `centerSurround`, what Beobot ran).
    #[default]
    Replicate,
    /// Bilinear interpolation with pixel-center alignment (SaliencyToolbox practice).
    Bilinear,
}

/// How channel weights are shared among sub-channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ChannelWeighting {
    /// Every sub-channel carries its channel's weight (BeobotBrainMT: RG and BY each
    /// `color_weight`, every orientation `orientation_weight`).
    #[default]
    PerSubChannel,
    /// A channel's weight is split among its sub-channels: color `w / 2` each, orientation
    /// `w / n` each (Itti et al. 1998's equal channel contributions).
    SplitAmongSubChannels,
}

/// Parameters of the saliency front end.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SaliencyParams {
    /// Pyramid kernel. Default 5-tap binomial (INVT `Gaussian5`).
    pub pyramid_kernel: Vec<f32>,
    /// Number of orientations (`gabor.orientations`, 4 by default) and the Gabor bank used by
    /// [`OrientationFilter::Gabor`].
    pub gabor: GaborParams,
    /// Orientation filter. Default the toolkit's oriented pyramid.
    #[cfg_attr(feature = "serde", serde(default))]
    pub orientation_filter: OrientationFilter,
    /// Center levels. Default `[0, 1, 2]` for 160x120 frames. INVT's `BeobotBrainMT` uses
    /// `[1, 2, 3]` ([`SaliencyParams::brain_mt_levels`]): on a real sequence its coarser maps
    /// lose the salient regions the tracker follows, so the default keeps the finer levels.
    /// Itti 1998 uses `[2, 3, 4]` for 640x480 and larger ([`SaliencyParams::itti`]).
    pub center_levels: Vec<usize>,
    /// Surround deltas `s = c + delta`. Default `[3, 4]`. Surround levels may be as small as
    /// 1x1: a pyramid side never shrinks below 1 pixel (the toolkit's rule).
    pub deltas: Vec<usize>,
    /// How the surround is brought to the center's size. Default
    /// [`SurroundResampling::Replicate`] (the toolkit's).
    #[cfg_attr(feature = "serde", serde(default))]
    pub surround_resampling: SurroundResampling,
    /// First of the four orientation levels the gist reads
    /// ([`SaliencyMaps::gist_orientation`](super::SaliencyMaps::gist_orientation)). Default 0
    /// (INVT `BeobotBrainMT`: oriented levels 0 to 3, whatever the center levels); at most 20.
    #[cfg_attr(feature = "serde", serde(default))]
    pub gist_orientation_from: usize,
    /// Level of conspicuity and saliency maps. Default 2 (40x30 for 160x120, as BeobotBrainMT).
    pub map_level: usize,
    /// N(.) for feature and conspicuity maps. Default the local-maxima form (Itti, Koch &
    /// Niebur 1998; INVT `VCXNORM_MAXNORM`, the type of Beobot's `BeobotBrainMT`).
    pub normalization: Normalization,
    /// Range of the background noise added to every conspicuity map before its N(.), as the
    /// toolkit's `inplaceAddBGnoise` (amplitude `1e-5 * range`). Default 25 (BeobotBrainMT);
    /// 0 turns it off. Finite, in `[0, 1e6]`.
    #[cfg_attr(feature = "serde", serde(default = "default_noise"))]
    pub background_noise: f32,
    /// Seed of the background noise (each sub-channel draws its own stream from it).
    #[cfg_attr(feature = "serde", serde(default))]
    pub noise_seed: u64,
    /// Luminance threshold of the color opponency. Default 25.5 (INVT `getRGBY`: 10 % of 255).
    pub luminance_threshold: f32,
    /// Intensity channel weight. Default 0.7 (INVT `IWEIGHT` in BeobotBrainMT).
    pub intensity_weight: f32,
    /// Color channel weight, shared by RG and BY. Default 1.
    pub color_weight: f32,
    /// Orientation channel weight. Default 1.
    pub orientation_weight: f32,
    /// How the weights are shared by sub-channels. Default per sub-channel (the toolkit's).
    #[cfg_attr(feature = "serde", serde(default))]
    pub channel_weighting: ChannelWeighting,
    /// Optional center-bias prior: the saliency map is multiplied by
    /// `exp(-((x - cx) / (s w))^2 / 2 - ((y - cy) / (s h))^2 / 2)` with `s` this value (a
    /// fraction of each side, finite and > 0; `cx, cy` the map center). Default `None` (off).
    /// Benchmarks of fixation prediction allow it (Judd et al. 2009); for place recognition
    /// it would hide landmarks near the image border, so the front end leaves it off.
    #[cfg_attr(feature = "serde", serde(default))]
    pub center_bias: Option<f32>,
    /// Optional Gaussian smoothing of the saliency map, its sigma as a fraction of the
    /// map's larger side (finite, in `[1e-3, 1]`), applied before the center-bias prior.
    /// Default `None` (off). Fixation benchmarks blur every model's map before scoring
    /// (Judd et al. 2012; Bylinskii et al. 2019): the raw map follows object outlines at the
    /// scale of its finest center level, human fixations land on the objects within a
    /// degree or so.
    #[cfg_attr(feature = "serde", serde(default))]
    pub smoothing: Option<f32>,
    /// Linearly attenuate a border of `round(max(w, h) / 20)` map pixels of every feature map
    /// before N(.) (SaliencyToolbox `attenuateBorders`): the `k`-th row or
    /// column from the edge (k = 1..b) is multiplied by `k / (b + 1)`. Default true.
    /// INVT's `BeobotBrainMT` attenuates the oriented levels (`OrientedParams::border`) and,
    /// in the toolkit's `centerSurround`, a border of `max(w, h) / 20` pixels of every
    /// center-surround map at the center level's resolution; attenuating at the map level
    /// instead predicts fixations a little better (MIT1003 tune half NSS 0.965 against
    /// 0.962), and without any attenuation the map predicts them worse (0.915), as people
    /// rarely look at the frame's edge.
    pub attenuate_borders: bool,
    /// Weight of the flicker sub-channel when a previous frame is given
    /// ([`saliency_maps_with_flicker`](super::saliency_maps_with_flicker)). Default 1.
    pub flicker_weight: f32,
}

impl Default for SaliencyParams {
    fn default() -> Self {
        Self {
            pyramid_kernel: binomial5().to_vec(),
            gabor: GaborParams::default(),
            orientation_filter: OrientationFilter::default(),
            center_levels: vec![0, 1, 2],
            deltas: vec![3, 4],
            surround_resampling: SurroundResampling::Replicate,
            gist_orientation_from: 0,
            map_level: 2,
            normalization: Normalization::LocalMax,
            background_noise: default_noise(),
            noise_seed: 0,
            luminance_threshold: BEOBOT_LUMINANCE_THRESHOLD,
            intensity_weight: 0.7,
            color_weight: 1.0,
            orientation_weight: 1.0,
            channel_weighting: ChannelWeighting::PerSubChannel,
            center_bias: None,
            smoothing: None,
            attenuate_borders: true,
            flicker_weight: 1.0,
        }
    }
}

fn default_noise() -> f32 {
    25.0
}

impl SaliencyParams {
    /// Beobot's front end for 160x120 frames (the default).
    #[must_use]
    pub fn beobot() -> Self {
        Self::default()
    }

    /// The configuration this crate used before the toolkit's was restored: Gabor bank on
    /// the Gaussian levels, local-maxima N(.), weights split among sub-channels, no
    /// background noise (Beobot's levels).
    #[must_use]
    pub fn gabor_local_max() -> Self {
        Self {
            orientation_filter: OrientationFilter::Gabor,
            normalization: Normalization::LocalMax,
            channel_weighting: ChannelWeighting::SplitAmongSubChannels,
            background_noise: 0.0,
            ..Self::default()
        }
    }

    /// Beobot's configuration with one iteration of the iterative difference-of-Gaussians
    /// N(.) of Itti & Koch 2001 (INVT `maxNormalizeFancy`) instead of the local-maxima one.
    /// It keeps more of the textured background and predicts fixations worse (MIT1003
    /// held-out half: AUC-Judd 0.750 / NSS 0.884 against 0.779 / 1.026 for the default).
    #[must_use]
    pub fn iterative() -> Self {
        Self {
            normalization: Normalization::Iterative { iterations: 1 },
            ..Self::default()
        }
    }

    /// Beobot's front end with the saliency map smoothed for fixation prediction
    /// (`smoothing` 0.05 of the map's larger side, chosen on the tune half of the MIT1003
    /// fixtures among 0.03, 0.05, 0.07 and 0.09): the maps people's fixations are scored against, not the ones the attention
    /// and the localizer use (smoothing merges nearby peaks).
    #[must_use]
    pub fn fixation_prediction() -> Self {
        Self::default().with_smoothing(0.05)
    }

    /// This configuration with the saliency map smoothed by a Gaussian of `sigma` (fraction
    /// of the map's larger side), as fixation benchmarks do.
    #[must_use]
    pub fn with_smoothing(mut self, sigma: f32) -> Self {
        self.smoothing = Some(sigma);
        self
    }

    /// This configuration with the center-bias prior of width `sigma` (fraction of each side).
    #[must_use]
    pub fn with_center_bias(mut self, sigma: f32) -> Self {
        self.center_bias = Some(sigma);
        self
    }

    /// The center levels of INVT's `BeobotBrainMT`, `[1, 2, 3]` (surrounds 4 to 7, which
    /// shrink to 1x1 on a 160x120 frame), the rest as the default. Its maps are coarser:
    /// MIT1003 tune half NSS 0.972 against 0.965 for the default, but on the tracker's real
    /// sequence (`tests/tracker_sequence.rs`) the most salient region is lost after one frame
    /// instead of followed through all eight.
    #[must_use]
    pub fn brain_mt_levels() -> Self {
        Self {
            center_levels: vec![1, 2, 3],
            ..Self::default()
        }
    }

    /// Itti et al. 1998 levels for large images: centers `[2, 3, 4]`, deltas `[3, 4]`, maps
    /// at level 4 (needs at least 256x256).
    #[must_use]
    pub fn itti() -> Self {
        Self {
            center_levels: vec![2, 3, 4],
            map_level: 4,
            gist_orientation_from: 2,
            ..Self::default()
        }
    }

    /// Number of pyramid levels needed: `max(c) + max(delta) + 1` (at least the map level's
    /// and the gist's orientation levels).
    #[must_use]
    pub fn pyramid_levels(&self) -> usize {
        let c = self.center_levels.iter().copied().max().unwrap_or(0);
        let d = self.deltas.iter().copied().max().unwrap_or(0);
        // Saturating: unchecked levels from a params file must not overflow before
        // `validate` refuses them.
        c.saturating_add(d)
            .saturating_add(1)
            .max(self.map_level.saturating_add(1))
            .max(self.gist_orientation_from.saturating_add(4))
    }

    /// Smallest image side accepted: `2^(l + 2)` with `l` the finest level that must hold a
    /// map of its own (the highest center level, the map level and the gist's last
    /// orientation level), so each of those is at least 4x4 pixels (the gist's grid);
    /// surround levels may shrink to 1x1. 32 by default.
    #[must_use]
    pub fn min_size(&self) -> u32 {
        let c = self.center_levels.iter().copied().max().unwrap_or(0);
        let l = c
            .max(self.map_level)
            .max(self.gist_orientation_from.saturating_add(3));
        min_size_for_levels(l.saturating_add(3))
    }

    /// First pyramid level with orientation maps: the lowest center level or the gist's
    /// first orientation level.
    pub(crate) fn orientation_from(&self) -> usize {
        let c = self.center_levels.iter().copied().min().unwrap_or(0);
        c.min(self.gist_orientation_from)
    }

    /// Number of sub-channels: RG, BY, intensity and one per orientation.
    #[must_use]
    pub fn sub_channel_count(&self) -> usize {
        self.gabor.orientations.saturating_add(3)
    }

    pub(crate) fn validate(&self) -> Result<(), VisionError> {
        let bad = |name, reason: &str| {
            Err(VisionError::InvalidParameter {
                name,
                reason: reason.into(),
            })
        };
        normalized_kernel(&self.pyramid_kernel)?;
        if self.center_levels.is_empty() || self.deltas.is_empty() {
            return bad(
                "center_levels",
                "need at least one center level and one delta",
            );
        }
        if self.deltas.contains(&0) {
            return bad("deltas", "deltas must be >= 1");
        }
        if self.gabor.orientations == 0 {
            return bad("gabor.orientations", "must be >= 1");
        }
        self.gabor.validate()?;
        if let OrientationFilter::OrientedPyramid(o) = &self.orientation_filter {
            o.validate()?;
        }
        crate::numeric::in_range("background_noise", self.background_noise, 0.0, 1e6)?;
        if let Some(s) = self.center_bias {
            crate::numeric::in_range("center_bias", s, 1e-3, 1e3)?;
        }
        if let Some(s) = self.smoothing {
            crate::numeric::in_range("smoothing", s, 1e-3, 1.0)?;
        }
        if let Normalization::Iterative { iterations } = self.normalization {
            crate::numeric::count_in(
                "normalization.iterations",
                iterations,
                0,
                crate::normalize::MAX_ITERATIONS,
            )?;
        }
        crate::numeric::count_in("gist_orientation_from", self.gist_orientation_from, 0, 20)?;
        if self.pyramid_levels() > 24 {
            return bad("center_levels", "levels beyond 24 are not supported");
        }
        for (n, v) in [
            ("intensity_weight", self.intensity_weight),
            ("color_weight", self.color_weight),
            ("orientation_weight", self.orientation_weight),
            ("flicker_weight", self.flicker_weight),
            ("luminance_threshold", self.luminance_threshold),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(n, "must be finite and >= 0");
            }
        }
        Ok(())
    }
}
