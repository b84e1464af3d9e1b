//! The road node's use of the beobot-vision road recogniser, in one place.

use beobot_vision::channels::intensity_u8;
use beobot_vision::road_tracker::{HoughRoadParams, HoughRoadTracker};
use image::RgbImage;

use super::msg::{Header, Road};
use crate::common::{CliError, fit_rgb};

/// The Hough road recogniser with its line tracker on a 320-wide copy of each frame.
#[derive(Default)]
pub(crate) struct RoadNode {
    tracker: Option<(u32, u32, HoughRoadTracker)>,
}

impl RoadNode {
    /// The road of one frame: heading counter-clockwise positive (the recogniser reports
    /// degrees positive to the right), no lateral offset (it needs the camera's height and
    /// tilt, which the recogniser does not know).
    pub(crate) fn frame(&mut self, rgb: &RgbImage) -> Result<Road, CliError> {
        let (w, h) = rgb.dimensions();
        if w < 64 || h < 48 {
            return Err(CliError::plain(format!(
                "road: frame {w}x{h} is smaller than 64x48"
            )));
        }
        let (rw, rh) = (
            320,
            ((320.0 * f64::from(h) / f64::from(w)).round() as u32).max(1),
        );
        if self.tracker.as_ref().is_none_or(|t| (t.0, t.1) != (rw, rh)) {
            self.tracker = Some((
                rw,
                rh,
                HoughRoadTracker::new(HoughRoadParams::for_size(rw, rh)),
            ));
        }
        let small = fit_rgb(rgb, rw, rh).map_err(CliError::plain)?;
        let gray = intensity_u8(&small);
        let Some((_, _, tracker)) = self.tracker.as_mut() else {
            return Err(CliError::plain("road: no tracker"));
        };
        let r = tracker.update(&gray).map_err(CliError::plain)?;
        let sx = w as f32 / rw as f32;
        Ok(Road {
            header: Header::default(),
            heading_rad: r.heading_deg.map(|d| -f64::from(d).to_radians()),
            lateral_m: None,
            vp: r.vp.map(|v| [v.x * sx, v.y * h as f32 / rh as f32]),
            confidence: if r.vp.is_some() { 1.0 } else { 0.0 },
        })
    }
}
