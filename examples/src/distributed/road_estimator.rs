//! The road node's use of the beobot-vision road recognizer, in one place.

use beobot_vision::road::{Camera, RoadEstimator, RoadParams};
use image::RgbImage;

use super::msg::{Header, Road};
use crate::cmd::road::Method;
use crate::common::CliError;

/// The Hough road recognizer with its line tracker, restarted when the frame size changes.
pub(crate) struct RoadNode {
    /// The `--params` file (`beobot params road`), laid over the defaults of each frame size.
    user: Option<serde_json::Value>,
    estimator: Option<((u32, u32), RoadEstimator)>,
}

impl RoadNode {
    /// A recognizer with the `--params` file's fields over the defaults; the file is checked
    /// here, at the Beobot's 320x240, so a bad one is refused before any frame arrives.
    pub(crate) fn new(user: Option<serde_json::Value>) -> Result<Self, CliError> {
        let (params, camera) = Self::params_at(user.as_ref(), 320, 240)?;
        RoadEstimator::with_params(params, camera).map_err(CliError::plain)?;
        Ok(Self {
            user,
            estimator: None,
        })
    }

    fn params_at(
        user: Option<&serde_json::Value>,
        width: u32,
        height: u32,
    ) -> Result<(RoadParams, Camera), CliError> {
        let (camera, params) = crate::cmd::road::params_at(user, Method::Hough, width, height)
            .map_err(|e| CliError::plain(format!("road params: {e}")))?;
        Ok((params, camera))
    }

    /// The road of one frame. The recognizer follows the workspace conventions, as the
    /// message does: the heading is counter-clockwise positive (the road heads left) and the
    /// lateral offset is the robot's position from the road center, positive to the left, so
    /// both pass through unchanged.
    pub(crate) fn frame(&mut self, rgb: &RgbImage) -> Result<Road, CliError> {
        let size = rgb.dimensions();
        if self.estimator.as_ref().is_none_or(|(s, _)| *s != size) {
            let (params, camera) = Self::params_at(self.user.as_ref(), size.0, size.1)?;
            let e = RoadEstimator::with_params(params, camera).map_err(CliError::plain)?;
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
