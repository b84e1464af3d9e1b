//! Synthetic road renderer for the road-recognition tests: a pinhole camera at height H above a
//! flat ground plane (no pitch, so the horizon is the row `cy`), a road of known width,
//! lateral offset and heading, optional curvature, textured road and verge, world-anchored
//! shadows and clutter. The image pixel (x, y) shows the ground point
//! Z = f·H / (y − cy), X = (x − cx)·Z / f, so for a straight road the VP and the boundaries
//! are exact:
//!   VP = (cx + f·tan ψ, cy);  boundary x(y) = VP.x + (offset ± W/2)·(y − cy)/H.
#![allow(dead_code, unreachable_pub)]

use image::{Rgb, RgbImage};

/// Scene description (meters, radians, pixels).
#[derive(Debug, Clone, Copy)]
pub struct RoadScene {
    pub width: u32,
    pub height: u32,
    /// Focal length (pixels).
    pub f: f32,
    pub cx: f32,
    /// Horizon row.
    pub cy: f32,
    /// Camera height above the ground (m).
    pub cam_height: f32,
    /// Road width (m).
    pub road_width: f32,
    /// Lateral offset of the road center from the camera (m, + = right).
    pub offset: f32,
    /// Road heading relative to the optical axis (rad, + = right).
    pub heading: f32,
    /// Curvature term: center X += curve·Z² (1/m).
    pub curve: f32,
    pub shadows: bool,
    pub clutter: bool,
    pub seed: u32,
}

impl Default for RoadScene {
    fn default() -> Self {
        Self {
            width: 320,
            height: 240,
            f: 300.0,
            cx: 160.0,
            cy: 130.0,
            cam_height: 1.17,
            road_width: 3.0,
            offset: 0.0,
            heading: 0.0,
            curve: 0.0,
            shadows: true,
            clutter: true,
            seed: 1,
        }
    }
}

fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

fn noise(x: u32, y: u32, seed: u32, amp: f32) -> f32 {
    let h = hash(
        x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ seed.wrapping_mul(83_492_791),
    );
    ((h & 0xFFFF) as f32 / 65535.0 - 0.5) * 2.0 * amp
}

impl RoadScene {
    /// The scene's pinhole camera, as the road estimators take it.
    pub fn camera(&self) -> beobot_vision::road::Camera {
        beobot_vision::road::Camera::new(
            self.width,
            self.height,
            self.f,
            nalgebra::Point2::new(self.cx, self.cy),
            self.cam_height,
        )
        .unwrap()
    }

    /// Exact VP of a straight road (pixels).
    pub fn vp(&self) -> (f32, f32) {
        (self.cx + self.f * self.heading.tan(), self.cy)
    }

    /// Exact boundary x at row y (straight road), left (−) or right (+).
    pub fn boundary_x(&self, y: f32, right: bool) -> f32 {
        let s = if right { 0.5 } else { -0.5 };
        self.vp().0 + (self.offset + s * self.road_width) * (y - self.cy) / self.cam_height
    }

    /// Exact road center x at row y (straight road).
    pub fn center_x(&self, y: f32) -> f32 {
        self.vp().0 + self.offset * (y - self.cy) / self.cam_height
    }

    /// Road width in pixels at row y.
    pub fn width_px(&self, y: f32) -> f32 {
        self.road_width * (y - self.cy) / self.cam_height
    }

    pub fn render(&self) -> RgbImage {
        let s = self.seed;
        RgbImage::from_fn(self.width, self.height, |x, y| {
            let (xf, yf) = (x as f32, y as f32);
            if yf <= self.cy {
                // Sky with buildings as clutter.
                let mut c = [170.0, 190.0, 225.0];
                if self.clutter {
                    let b = x / 23;
                    let top = self.cy - 10.0 - (hash(b ^ s) % 50) as f32;
                    if yf > top && !hash(b.wrapping_add(7) ^ s).is_multiple_of(3) {
                        let g = 90.0 + (hash(b ^ 99 ^ s) % 80) as f32;
                        c = [g, g * 0.95, g * 0.9];
                        if (x % 7 < 3) && (y % 9 < 4) {
                            c = [c[0] * 0.6, c[1] * 0.6, c[2] * 0.7];
                        }
                    }
                }
                let n = noise(x, y, s, 4.0);
                return Rgb(c.map(|v| (v + n).clamp(0.0, 255.0) as u8));
            }
            let z = self.f * self.cam_height / (yf - self.cy);
            let gx = (xf - self.cx) * z / self.f;
            let center = self.offset + z * self.heading.tan() + self.curve * z * z;
            let on_road = (gx - center).abs() < 0.5 * self.road_width;
            let mut c = if on_road {
                let n = noise(x, y, s, 14.0);
                [130.0 + n, 130.0 + n, 136.0 + n]
            } else {
                let n = noise(x, y, s ^ 5, 18.0);
                [60.0 + n, 100.0 + n, 40.0 + n * 0.5]
            };
            if self.clutter && !on_road {
                // Bushes: world-anchored blobs on the verge.
                let cell = ((gx / 1.5).floor() as i32, (z / 3.0).floor() as i32);
                let h =
                    hash((cell.0 as u32).wrapping_mul(31) ^ (cell.1 as u32).wrapping_mul(131) ^ s);
                if h.is_multiple_of(5) {
                    let (u, v) = (
                        gx / 1.5 - cell.0 as f32 - 0.5,
                        z / 3.0 - cell.1 as f32 - 0.5,
                    );
                    if u * u + v * v < 0.09 {
                        c = [30.0, 70.0, 25.0];
                    }
                }
            }
            if self.shadows {
                // Tree shadows: soft-edged world-anchored ellipses crossing the road.
                for k in 0..4u32 {
                    let zc = 6.0 + 7.0 * k as f32 + (hash(k ^ s) % 100) as f32 / 50.0;
                    let xc = -2.0 + (hash(k ^ s ^ 77) % 400) as f32 / 100.0;
                    let (u, v) = ((gx - xc) / 1.2, (z - zc) / 0.8);
                    if u * u + v * v < 1.0 {
                        c = c.map(|v| v * 0.6);
                    }
                }
            }
            Rgb(c.map(|v| v.clamp(0.0, 255.0) as u8))
        })
    }
}
