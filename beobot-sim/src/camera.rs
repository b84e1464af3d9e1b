//! The robot's camera view, rendered: a level pinhole camera with the Beobot 2.0 camera's
//! field of view and height (the geometry beobot-vision's
//! [`Camera::beobot`](beobot_vision::road::Camera::beobot) assumes, so the road recognizer's
//! heading and lateral offset are in the simulator's units), looking along the robot's
//! heading from [`RenderParams::forward_m`] in front of its center.
//!
//! What it draws, per image column (a ray cast in the ground plane, like a 2.5-D ray caster;
//! a level camera keeps vertical edges vertical):
//! - the sky above the horizon, brighter towards it;
//! - the ground plane below it, found by back-projecting each row to its forward depth
//!   `f·h / (y − c_y)`: the walkable corridor of every map edge as a road surface (extended by
//!   its half width past both nodes so that junctions are paved, inside a grass verge
//!   [`RenderParams::verge_m`] wide along the building faces; open areas' road is closer
//!   in shade to the surroundings: the weak boundary of a plaza) and grass elsewhere, with a
//!   mild texture fixed to the world so that it moves with the view; the building faces
//!   along a corridor stand on its edges, darker than the road;
//! - walls and building faces as vertical faces [`RenderParams::wall_height_m`] tall, shaded
//!   by their orientation;
//! - static obstacles (cylinders and boxes) and pedestrians (cylinders
//!   [`RenderParams::pedestrian_height_m`] tall), nearest last;
//! - a frame brightness drawn from the caller's RNG and per-pixel noise seeded from it, so a
//!   seed gives the same frames.
//!
//! [`render_view`] is a pure function of the world, the pose, the pedestrians, the
//! parameters and the RNG; it does no I/O.
//!
//! ```
//! use beobot_sim::{builtin, camera::{render_view, RenderParams}};
//! use nalgebra::Isometry2;
//! use rand::SeedableRng;
//! let world = builtin::short_world();
//! let mut rng = rand::rngs::StdRng::seed_from_u64(1);
//! let frame = render_view(&world, &Isometry2::new([2.0, 0.0].into(), 0.0), &[],
//!     &RenderParams::default(), &mut rng).unwrap();
//! assert_eq!(frame.dimensions(), (320, 240));
//! ```

//!
//! Without the `camera` feature only [`RenderParams`] is compiled (so that episode configs
//! keep one shape); an episode asked for camera mode then fails with
//! [`SimError::InvalidParameter`].

#[cfg(feature = "camera")]
mod render;
#[cfg(feature = "camera")]
pub use render::{CameraSensor, render_view, road_observation};

use serde::{Deserialize, Serialize};

use crate::SimError;

/// Half the horizontal field of view, degrees: beobot-vision's `BEOBOT_HALF_HFOV_DEG`
/// (INVT BeoRoadFinder's 0.16875°/px over 320 px, dissertation 5.2.2.1).
const HALF_HFOV_DEG: f32 = 27.0;
/// Camera height, meters: beobot-vision's `BEOBOT_CAMERA_HEIGHT_M`.
const CAMERA_HEIGHT_M: f32 = 1.13;

/// Largest image side rendered, pixels.
pub const MAX_SIDE_PX: u32 = 4096;

/// The rendered camera: image size, optics and mounting, object heights and image noise.
/// `Default` is the Beobot 2.0 camera of dissertation 5.2.2.1 at 320×240 (a 54° horizontal
/// field, INVT BeoRoadFinder's 0.16875°/px, level, 1.13 m above the ground).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderParams {
    /// Image width, pixels; 1 ..= [`MAX_SIDE_PX`].
    pub width: u32,
    /// Image height, pixels; 1 ..= [`MAX_SIDE_PX`].
    pub height: u32,
    /// Horizontal field of view, degrees; (0, 170).
    pub hfov_deg: f32,
    /// Height of the optical center above the ground, meters; (0, 10].
    pub height_m: f32,
    /// The camera's distance in front of the robot's center, meters; [0, 5].
    pub forward_m: f32,
    /// Grass verge along each side of a corridor, between its edge (where the building faces
    /// stand) and the paved road, meters; at most a quarter of the corridor's width is kept
    /// paved. The whole corridor stays walkable; the road recognizer sees the paved road.
    /// Default 0: the road runs up to the building faces, whose base is then its only
    /// boundary line on each side (with a verge the Hough recognizer finds two lines a side
    /// and its pick between them varies from frame to frame).
    pub verge_m: f32,
    /// Farthest surface drawn, meters; beyond it the ground fades into the horizon; (1, 1000].
    pub max_range_m: f32,
    /// Height of walls and building faces, meters.
    pub wall_height_m: f32,
    /// Height of pedestrians, meters.
    pub pedestrian_height_m: f32,
    /// Height of static obstacles (trees' trunks, benches, kiosks), meters.
    pub obstacle_height_m: f32,
    /// Amplitude of the world-fixed ground texture, gray levels.
    pub texture: f32,
    /// σ-like amplitude of the per-pixel image noise, gray levels (uniform, ±√3·σ).
    pub noise: f32,
    /// Frame brightness varies by a factor in `1 ± brightness_jitter`.
    pub brightness_jitter: f32,
}

impl Default for RenderParams {
    fn default() -> Self {
        Self {
            width: 320,
            height: 240,
            hfov_deg: 2.0 * HALF_HFOV_DEG,
            height_m: CAMERA_HEIGHT_M,
            forward_m: 0.0,
            verge_m: 0.0,
            max_range_m: 120.0,
            wall_height_m: 6.0,
            pedestrian_height_m: 1.7,
            obstacle_height_m: 1.0,
            texture: 6.0,
            noise: 3.0,
            brightness_jitter: 0.1,
        }
    }
}

impl RenderParams {
    /// Checks every field against its documented range.
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |name: &'static str, reason: &'static str| {
            Err(SimError::InvalidParameter { name, reason })
        };
        let within = |v: f32, lo: f32, hi: f32| v.is_finite() && v > lo && v <= hi;
        if !(1..=MAX_SIDE_PX).contains(&self.width) || !(1..=MAX_SIDE_PX).contains(&self.height) {
            return bad("camera.width/height", "must lie in 1..=4096");
        }
        if !(within(self.hfov_deg, 0.0, 170.0) && self.hfov_deg < 170.0) {
            return bad("camera.hfov_deg", "must lie in (0, 170)");
        }
        if !within(self.height_m, 0.0, 10.0) {
            return bad("camera.height_m", "must lie in (0, 10]");
        }
        if !(self.forward_m.is_finite() && (0.0..=5.0).contains(&self.forward_m)) {
            return bad("camera.forward_m", "must lie in [0, 5]");
        }
        if !(self.verge_m.is_finite() && (0.0..=50.0).contains(&self.verge_m)) {
            return bad("camera.verge_m", "must lie in [0, 50]");
        }
        if !within(self.max_range_m, 1.0, 1000.0) {
            return bad("camera.max_range_m", "must lie in (1, 1000]");
        }
        for (v, name) in [
            (self.wall_height_m, "camera.wall_height_m"),
            (self.pedestrian_height_m, "camera.pedestrian_height_m"),
            (self.obstacle_height_m, "camera.obstacle_height_m"),
        ] {
            if !within(v, 0.0, 100.0) {
                return bad(name, "must lie in (0, 100]");
            }
        }
        for (v, name) in [
            (self.texture, "camera.texture"),
            (self.noise, "camera.noise"),
        ] {
            if !(v.is_finite() && (0.0..=100.0).contains(&v)) {
                return bad(name, "must lie in [0, 100]");
            }
        }
        if !(self.brightness_jitter.is_finite() && (0.0..=0.9).contains(&self.brightness_jitter)) {
            return bad("camera.brightness_jitter", "must lie in [0, 0.9]");
        }
        Ok(())
    }

    /// Focal length, pixels.
    #[must_use]
    pub fn focal_px(&self) -> f32 {
        0.5 * self.width as f32 / (0.5 * self.hfov_deg).to_radians().tan()
    }
}
