//! The simulated sensors. Every noise is drawn from the episode's seeded RNG, so a seed gives
//! the same readings on any machine. `Default` values and what they model:
//!
//! | sensor | model |
//! |---|---|
//! | Hokuyo UTM-30LX laser | 1081 beams over 270° (0.25°), 30 m; range noise N(0, 1 cm); each beam drops out (no echo: reported as `+inf`) with probability 0.5 % |
//! | wheel encoders | each wheel's travel × (1 + N(0, 2 %)) per step (slip) |
//! | IMU yaw | true yaw + a bias doing a random walk of 0.05°/√s + N(0, 0.3°) per reading |
//! | road recognizer | road heading relative to the robot + N(0, 1.5°), lateral offset + N(0, 5 cm); no output with probability 5 % (40 % in open areas, where the noise is also 3× larger); a wrong line with probability 1 %: heading off by U(±15°), offset by U(±1 m) |
//! | gist classifier | once a second the reported segment is drawn from the confusion-matrix row of the true segment; the likelihood vector is the matrix column of the reported segment |
//! | landmark matcher | once a second, if a landmark lies 3–15 m away within ±60° of the heading and in line of sight, a match succeeds with probability 0.7; it arrives 1–3 s (uniform) after its frame, recorded at the robot's location then + N(0, 0.3 m) along the road; 5 % of matches are for the wrong landmark (a neighbour up to 3 landmarks away along the route) |
//!
//! ```
//! use beobot_sim::sensors::SensorParams;
//!
//! let laser = SensorParams::default().laser_angles();
//! assert_eq!(laser.len(), 1081, "270° at 0.25°");
//! assert!((laser[540]).abs() < 1e-6, "the middle beam looks ahead");
//! ```

use serde::{Deserialize, Serialize};

/// Noise of the simulated sensors; `Default` is the table in the module docs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorParams {
    /// Laser beams.
    pub laser_beams: usize,
    /// Laser field of view, radians.
    pub laser_fov_rad: f32,
    /// Laser maximum range, meters.
    pub laser_max_m: f32,
    /// Laser range noise σ, meters.
    pub laser_sigma_m: f32,
    /// Laser drop-out probability per beam.
    pub laser_dropout: f64,
    /// Wheel slip σ as a fraction of each wheel's travel.
    pub wheel_slip_sigma: f64,
    /// IMU bias random walk, radians per √s.
    pub imu_bias_walk_rad: f64,
    /// IMU reading noise σ, radians.
    pub imu_sigma_rad: f64,
    /// Road heading noise σ, radians.
    pub road_heading_sigma_rad: f32,
    /// Road lateral-offset noise σ, meters.
    pub road_lateral_sigma_m: f32,
    /// Road drop-out probability per frame (walled roads).
    pub road_dropout: f64,
    /// Road drop-out probability per frame in open areas.
    pub road_dropout_open: f64,
    /// Noise multiplier in open areas.
    pub road_open_noise_factor: f32,
    /// Probability of a wrong road line per frame.
    pub road_wrong: f64,
    /// Seconds between gist classifications.
    pub gist_period_s: f64,
    /// Seconds between landmark queries.
    pub landmark_period_s: f64,
    /// Nearest and farthest landmark distance that can match, meters.
    pub landmark_range_m: [f32; 2],
    /// Landmark match success probability.
    pub landmark_success: f64,
    /// Landmark result latency range, seconds.
    pub landmark_latency_s: [f64; 2],
    /// σ of the recorded landmark location along the road, meters.
    pub landmark_sigma_m: f64,
    /// Probability that a match is for the wrong landmark.
    pub landmark_wrong: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            laser_beams: 1081,
            laser_fov_rad: 270f32.to_radians(),
            laser_max_m: 30.0,
            laser_sigma_m: 0.01,
            laser_dropout: 0.005,
            wheel_slip_sigma: 0.02,
            imu_bias_walk_rad: 0.05f64.to_radians(),
            imu_sigma_rad: 0.3f64.to_radians(),
            road_heading_sigma_rad: 1.5f32.to_radians(),
            road_lateral_sigma_m: 0.05,
            road_dropout: 0.05,
            road_dropout_open: 0.4,
            road_open_noise_factor: 3.0,
            road_wrong: 0.01,
            gist_period_s: 1.0,
            landmark_period_s: 1.0,
            landmark_range_m: [3.0, 15.0],
            landmark_success: 0.7,
            landmark_latency_s: [1.0, 3.0],
            landmark_sigma_m: 0.3,
            landmark_wrong: 0.05,
        }
    }
}

impl SensorParams {
    /// The laser's beam angles, sensor frame, radians.
    #[must_use]
    pub fn laser_angles(&self) -> Vec<f32> {
        let n = self.laser_beams.max(1);
        let step = if n > 1 {
            self.laser_fov_rad / (n - 1) as f32
        } else {
            0.0
        };
        (0..n)
            .map(|i| -self.laser_fov_rad / 2.0 + step * i as f32)
            .collect()
    }
}
