//! The nearness-diagram test of dissertation 2.5.1 and Table 2.6: a 20 × 24 ft (6.1 × 7.3 m)
//! indoor area, nine obstacle configurations with their starting positions, the robot driving
//! from one side to the other and back at each of ten speeds between 0.3 and 2.5 m/s, with
//! `beobot_nav::nearness_diagram` in the loop at the laser's 40 Hz. A run succeeds when the
//! robot reaches within 0.4 m of the far goal and then of its start within 90 s without
//! touching anything.
//!
//! The dissertation shows the configurations only in photographs (Fig. 2.6, 2.7); the nine
//! here are built from that text: an empty area, single and staggered boxes, walls with a
//! central or a side gap, a row of pillars, a narrow passage, a diagonal wall and a cluttered
//! field, all leaving passages at least 1.2 m wide (twice the robot).
//!
//! ```
//! use beobot_sim::nd_test;
//!
//! // The nine configurations, each with obstacles (but the empty area) and its start.
//! for k in 0..9 {
//!     let (obstacles, _start) = nd_test::configuration(k);
//!     assert_eq!(obstacles.is_empty(), k == 0);
//! }
//! ```
//!
//! One run, and the whole table (about a second per run in a release build):
//!
//! ```no_run
//! # fn main() -> Result<(), beobot_sim::SimError> {
//! let run = beobot_sim::nd_test::run(3, 1.0)?;
//! println!("success {} in {:.1} s", run.success, run.time_s);
//! let all = beobot_sim::nd_test::run_all()?;
//! assert_eq!(all.len(), 90);
//! # Ok(())
//! # }
//! ```

use beobot_nav::dwa::{Velocity, arc_pose};
use beobot_nav::nearness_diagram::{NearnessParams, nearness_diagram};
use beobot_nav::robot::motor_accel;
use nalgebra::{Isometry2, Point2};
use serde::{Deserialize, Serialize};
use std::f32::consts::FRAC_PI_2;

use crate::SimError;
use crate::episode::BODY_HALF_EXTENTS_M;
use crate::geometry::Scene;
use crate::sensors::SensorParams;
use crate::world::Obstacle;

/// Width (y) and length (x) of the test area, meters (20 × 24 ft).
pub const AREA_M: [f32; 2] = [6.096, 7.315];
/// The ten speeds, m/s.
pub const SPEEDS_MPS: [f32; 10] = [0.3, 0.54, 0.79, 1.03, 1.28, 1.52, 1.77, 2.01, 2.26, 2.5];
/// Control rate, Hz (the UTM-30LX's 25 ms scans).
pub const RATE_HZ: f32 = 40.0;
/// Robot radius for the nearness diagram, meters: the disc enclosing the 60 × 57 cm body, so
/// that a sharp turn cannot swing the rear into an obstacle (Table 2.6's "scraping").
pub const ROBOT_RADIUS_M: f32 = 0.42;

/// One run's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NdRun {
    /// Configuration index, 0..9.
    pub config: usize,
    /// Top speed, m/s.
    pub speed_mps: f32,
    /// Reached the far side and came back without touching anything.
    pub success: bool,
    /// Collisions (0 or 1: a run stops at the first).
    pub collisions: u32,
    /// Simulated seconds the run took.
    pub time_s: f32,
}

fn bx(x: f32, y: f32, hx: f32, hy: f32) -> Obstacle {
    Obstacle::Box {
        center: Point2::new(x, y),
        half_extents_m: [hx, hy],
        angle_rad: 0.0,
    }
}

fn disc(x: f32, y: f32, r: f32) -> Obstacle {
    Obstacle::Circle {
        center: Point2::new(x, y),
        radius_m: r,
    }
}

/// Obstacles and start y of configuration `k` (0..9); the start is at x = 0.8 m, the goal at
/// x = 6.5 m, both at the start's y.
#[must_use]
pub fn configuration(k: usize) -> (Vec<Obstacle>, f32) {
    let mid = AREA_M[0] / 2.0;
    match k {
        0 => (vec![], mid),
        1 => (vec![bx(3.6, mid, 0.4, 0.4)], mid),
        2 => (
            vec![bx(2.6, mid + 0.6, 0.3, 0.9), bx(4.6, mid - 0.6, 0.3, 0.9)],
            mid,
        ),
        // Wall across with a 1.4 m gap in the middle.
        3 => (
            vec![
                bx(3.6, (mid - 0.7) / 2.0, 0.15, (mid - 0.7) / 2.0),
                bx(3.6, AREA_M[0] - (mid - 0.7) / 2.0, 0.15, (mid - 0.7) / 2.0),
            ],
            mid,
        ),
        // Wall across with a 1.4 m gap near one side.
        4 => (
            vec![bx(
                3.6,
                (AREA_M[0] - 1.4) / 2.0 + 1.4,
                0.15,
                (AREA_M[0] - 1.4) / 2.0,
            )],
            1.5,
        ),
        // A row of pillars with 1.3 m gaps.
        5 => (
            (0..4)
                .map(|i| disc(3.6, 0.9 + 1.55 * i as f32, 0.25))
                .collect(),
            mid - 0.4,
        ),
        // A 1.4 m passage between two long boxes.
        6 => (
            vec![
                bx(3.6, mid + 0.7 + 0.6, 1.2, 0.6),
                bx(3.6, mid - 0.7 - 0.6, 1.2, 0.6),
            ],
            mid + 1.5,
        ),
        // A diagonal wall from one side.
        7 => (
            vec![Obstacle::Box {
                center: Point2::new(3.4, 2.0),
                half_extents_m: [1.5, 0.12],
                angle_rad: 0.6,
            }],
            1.2,
        ),
        // A cluttered field.
        _ => (
            vec![
                disc(2.2, 2.0, 0.3),
                disc(2.6, 4.3, 0.3),
                bx(3.7, 3.1, 0.3, 0.3),
                disc(4.9, 1.6, 0.3),
                disc(5.0, 4.6, 0.3),
            ],
            mid,
        ),
    }
}

/// Runs configuration `k` at `speed_mps`.
///
/// # Errors
/// [`SimError::InvalidParameter`] for `k >= 9` or a speed outside (0, 10] m/s; nearness
/// diagram errors other than "no navigable region" (which stops the robot for that scan).
pub fn run(k: usize, speed_mps: f32) -> Result<NdRun, SimError> {
    if k >= 9 {
        return Err(SimError::InvalidParameter {
            name: "config",
            reason: "must be 0..=8",
        });
    }
    if !(speed_mps > 0.0 && speed_mps <= 10.0) {
        return Err(SimError::InvalidParameter {
            name: "speed_mps",
            reason: "must lie in (0, 10]",
        });
    }
    let (obstacles, y0) = configuration(k);
    let [w, l] = AREA_M;
    let walls = vec![vec![
        Point2::new(0.0, 0.0),
        Point2::new(l, 0.0),
        Point2::new(l, w),
        Point2::new(0.0, w),
        Point2::new(0.0, 0.0),
    ]];
    let scene = Scene::from_parts(&walls, &obstacles);
    let sensors = SensorParams::default();
    let angles = sensors.laser_angles();
    let base = NearnessParams::default();
    // The rotation rate scales with the top speed so that turning radii stay those of the
    // Beobot at its default 0.894 m/s; the command is full power at 2.5 m/s.
    let params = NearnessParams {
        max_speed_mps: speed_mps,
        max_yaw_rate_radps: base.max_yaw_rate_radps * (speed_mps / 0.894).max(1.0),
        ..base
    };
    let accel = motor_accel(1.0);
    let yaw_accel = accel * 4.0 / beobot_nav::robot::WHEEL_SEPARATION_M;
    let goals = [Point2::new(6.5, y0), Point2::new(0.8, y0)];
    let mut pose = Isometry2::new(Point2::new(0.8, y0).coords, 0.0);
    let mut vel = Velocity::default();
    let dt = 1.0 / RATE_HZ;
    let mut t = 0.0f32;
    let mut leg = 0;
    let mut turn_sign = 0.0f32;
    while t < 90.0 {
        let ranges = scene.scan(&pose, &angles, sensors.laser_max_m, &[]);
        let here = Point2::from(pose.translation.vector);
        let goal_local = pose.inverse_transform_point(&goals[leg]);
        if (goals[leg] - here).norm() < 0.4 {
            leg += 1;
            if leg == 2 {
                return Ok(NdRun {
                    config: k,
                    speed_mps,
                    success: true,
                    collisions: 0,
                    time_s: t,
                });
            }
            continue;
        }
        let target = match nearness_diagram(&ranges, &angles, goal_local, ROBOT_RADIUS_M, &params) {
            // A direction behind the robot (it turns in place) can flip side from scan to scan:
            // the robot "kept alternating between left and right" (2.5.1). The driver keeps
            // turning the way it started until the direction is in front again.
            Ok(cmd) if cmd.direction_rad.abs() > FRAC_PI_2 && turn_sign != 0.0 => {
                Velocity::new(cmd.velocity.v_mps, turn_sign * cmd.velocity.w_radps.abs())
            }
            Ok(cmd) => {
                turn_sign = if cmd.direction_rad.abs() > FRAC_PI_2 {
                    cmd.velocity.w_radps.signum()
                } else {
                    0.0
                };
                cmd.velocity
            }
            Err(beobot_nav::NavError::NoNavigableRegion { .. }) => {
                Velocity::new(0.0, params.max_yaw_rate_radps * 0.5)
            }
            Err(e) => return Err(e.into()),
        };
        let (dv, dw) = (accel * dt, yaw_accel * dt);
        vel = Velocity::new(
            vel.v_mps + (target.v_mps - vel.v_mps).clamp(-dv, dv),
            vel.w_radps + (target.w_radps - vel.w_radps).clamp(-dw, dw),
        );
        let next = pose * arc_pose(vel, dt);
        let a = Point2::from(pose.translation.vector);
        let b = Point2::from(next.translation.vector);
        if scene
            .footprint_contact(&next, BODY_HALF_EXTENTS_M, &[])
            .is_some()
            || scene.crosses_wall(a, b)
        {
            return Ok(NdRun {
                config: k,
                speed_mps,
                success: false,
                collisions: 1,
                time_s: t,
            });
        }
        pose = next;
        t += dt;
    }
    Ok(NdRun {
        config: k,
        speed_mps,
        success: false,
        collisions: 0,
        time_s: t,
    })
}

/// All nine configurations at all ten speeds, configuration-major.
///
/// # Errors
/// As [`run`].
pub fn run_all() -> Result<Vec<NdRun>, SimError> {
    use rayon::prelude::*;
    let jobs: Vec<(usize, f32)> = (0..9)
        .flat_map(|k| SPEEDS_MPS.iter().map(move |&s| (k, s)))
        .collect();
    jobs.par_iter().map(|&(k, s)| run(k, s)).collect()
}
