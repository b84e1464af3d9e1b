//! The road node's use of the beobot-vision road recognizer, in one place.

use beobot_vision::road::{Camera, RoadEstimator, RoadMethod};
use image::RgbImage;

use super::msg::{Header, Road};
use crate::common::CliError;

/// The Hough road recognizer with its line tracker, restarted when the frame size changes.
#[derive(Default)]
pub(crate) struct RoadNode {
    estimator: Option<((u32, u32), RoadEstimator)>,
}

impl RoadNode {
    /// The road of one frame. The recognizer follows the workspace conventions, as the
    /// message does: the heading is counter-clockwise positive (the road heads left) and the
    /// lateral offset is the robot's position from the road center, positive to the left, so
    /// both pass through unchanged.
    pub(crate) fn frame(&mut self, rgb: &RgbImage) -> Result<Road, CliError> {
        let size = rgb.dimensions();
        if self.estimator.as_ref().is_none_or(|(s, _)| *s != size) {
            let camera = Camera::beobot(size.0, size.1);
            let e = RoadEstimator::new(RoadMethod::Hough, camera).map_err(CliError::plain)?;
            self.estimator = Some((size, e));
        }
        let Some((_, estimator)) = self.estimator.as_mut() else {
            return Err(CliError::plain("road: no estimator"));
        };
        let r = estimator.step(rgb).map_err(CliError::plain)?;
        Ok(Road {
            header: Header::default(),
            heading_rad: r.heading_deg.map(|d| f64::from(d).to_radians()),
            lateral_m: r.lateral_offset_m.map(f64::from),
            vp: r.vp.map(|v| [v.x, v.y]),
            confidence: r.confidence,
        })
    }
}
