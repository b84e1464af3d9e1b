//! The Dynamic Window Approach (Fox, Burgard & Thrun 1997) as the Beobot runs it to turn the
//! smoothed path's first step into a motor command (dissertation 5.2.2.3 and the Beobot 2.0 code).
//!
//! The search space is circular arcs `(v, w)`. The dynamic window keeps the velocities
//! reachable within `sim_time_s` from the current ones under the acceleration limits,
//! intersected with the velocity limits, sampled in steps of 0.1. During the command delay
//! the robot keeps its current velocity, so every candidate arc starts at the pose reached
//! after the delay. Each arc is checked exactly against the laser points with the robot's
//! rectangular footprint: for constant `(v, w)` an obstacle moves, in the robot's frame, on a
//! circle about the instantaneous center of rotation, so the first contact is the first
//! crossing of that circle with the rectangle's edges. A command is admissible when its arc
//! stays free for `sim_time_s` and the free distance along the arc exceeds the braking
//! distance `v^2 / (2a)`. The cheapest admissible command wins, with the Beobot cost
//!
//! `0.97 |goal heading - heading after dt| / pi + 0.02 (1 - clearance) + 0.01 |v_des - v| / v_max`,
//!
//! `clearance = (dist - brake) / (d_max - brake)`, `d_max` = the local map's width (9.6 m).
//!
//! Frame: robot frame at the time of the call, x forward, y left, meters, radians,
//! counter-clockwise positive.

use nalgebra::{Isometry2, Point2, Vector2};
use std::f64::consts::{PI, TAU};

use crate::NavError;
use crate::error::{check_len, check_points, check_range};
use crate::footprint::Footprint;

/// Largest speed, m/s, any speed parameter or current speed may have (far above any mobile
/// robot; it keeps every arc's geometry finite).
pub const MAX_SPEED_MPS: f32 = 100.0;
/// Largest rotation speed, rad/s, any parameter or current rotation speed may have.
pub const MAX_YAW_RATE_RADPS: f32 = 100.0;
/// Largest acceleration, m/s² or rad/s².
pub const MAX_ACCEL: f32 = 1000.0;
/// Longest simulation interval or command delay, seconds.
pub const MAX_TIME_S: f32 = 100.0;
/// Largest look-ahead [`DwaParams::max_clearance_m`], meters.
pub const MAX_CLEARANCE_M: f32 = 10_000.0;
/// Largest cost weight (the terms are normalized to [0, 1], so only ratios matter).
pub const MAX_WEIGHT: f64 = 1e6;
/// Most samples of either axis of the dynamic window: a finer step is an error, so a call
/// simulates at most `MAX_WINDOW_SAMPLES²` arcs (the default window has 6 × 40).
pub const MAX_WINDOW_SAMPLES: usize = 128;
/// Most `arcs × laser points within reach` per call (2²⁸, about a second): the window's
/// sample counts times the obstacles within `max_clearance_m` plus the footprint. The default
/// window (8 × 42 arcs) takes 2¹⁶ points with room to spare.
pub const MAX_WORK: u64 = 1 << 28;
/// Most intervals of the returned arc, [`DwaParams::arc_samples`].
pub const MAX_ARC_SAMPLES: usize = 1024;

/// Parameters of [`dwa_command`]. `Default` is the Beobot 2.0 implementation
/// with the motor caps of [`DwaParams::from_motor_caps`]`(0.33, 0.1)`.
///
/// Limits ([`DwaParams::validate`]): speeds in `[0, MAX_SPEED_MPS]` (the largest > 0),
/// rotation speeds in `[0, MAX_YAW_RATE_RADPS]`, accelerations up to [`MAX_ACCEL`] (the
/// translational one > 0), times up to [`MAX_TIME_S`] (`sim_time_s` > 0), steps > 0 and
/// fine enough for at most [`MAX_WINDOW_SAMPLES`] samples per window axis (checked per call),
/// weights in `[0, MAX_WEIGHT]`, `desired_speed_fraction` in `[0, 1]`, `max_clearance_m` in
/// `(0, MAX_CLEARANCE_M]`, `arc_samples` in `1..=MAX_ARC_SAMPLES`. NaN fails every check.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct DwaParams {
    /// Largest forward speed, m/s.
    pub max_speed_mps: f32,
    /// Smallest forward speed searched, m/s (Beobot: 0.3; the window never goes below it).
    pub min_speed_mps: f32,
    /// Largest rotation speed either way, rad/s.
    pub max_yaw_rate_radps: f32,
    /// Translational acceleration and braking limit, m/s^2.
    pub accel_mps2: f32,
    /// Rotational acceleration limit, rad/s^2.
    pub yaw_accel_radps2: f32,
    /// Window and simulation interval `dt`, seconds (Beobot: 0.8).
    pub sim_time_s: f32,
    /// Time between the sensor reading and the command taking effect, seconds; the robot
    /// keeps its current velocity meanwhile. Default 0.05, the Beobot's 50 ms command period.
    pub command_delay_s: f32,
    /// Speed sampling step, m/s (Beobot: 0.1).
    pub speed_step_mps: f32,
    /// Rotation-speed sampling step, rad/s (Beobot: 0.1).
    pub yaw_rate_step_radps: f32,
    /// Weight of the heading term (Beobot: 0.97).
    pub heading_weight: f64,
    /// Weight of the clearance term (Beobot: 0.02).
    pub clearance_weight: f64,
    /// Weight of the speed term (Beobot: 0.01).
    pub speed_weight: f64,
    /// Desired speed as a fraction of `max_speed_mps` (Beobot: 0.8; 0.6 near a dead end,
    /// 0.4 at one).
    pub desired_speed_fraction: f32,
    /// `d_max`: obstacle look-ahead along each arc and clearance normalizer, meters (Beobot:
    /// the local map's width, 64 x 0.15 = 9.6).
    pub max_clearance_m: f32,
    /// Number of intervals the returned arc is sampled into (after the delay pose);
    /// `1..=MAX_ARC_SAMPLES`.
    pub arc_samples: usize,
}

impl Default for DwaParams {
    fn default() -> Self {
        Self::from_motor_caps(0.33, 0.1)
    }
}

use crate::robot::{WHEEL_SEPARATION_M as WHEEL_DISTANCE_M, motor_accel, motor_speed};

impl DwaParams {
    /// Limits from the Beobot motor model for the remote control's translation and rotation
    /// caps (0..1): `v_max = 2.8 cap - 0.02964`, `a = 8.9197 cap + 2.375`, and
    /// `w_max = v(rot_cap) 4 / 0.51` (wheel distance 0.51 m); the rotational acceleration
    /// follows the same scaling, `a(rot_cap) 4 / 0.51`. The default caps, 0.33 and 0.1, give
    /// 0.894 m/s (the top speed of 5.3) and 1.96 rad/s (turns done in under 2 s, 5.2.2.3).
    #[must_use]
    pub fn from_motor_caps(trans_cap: f32, rot_cap: f32) -> Self {
        let rot_scale = 4.0 / WHEEL_DISTANCE_M;
        Self {
            max_speed_mps: motor_speed(trans_cap),
            min_speed_mps: 0.3,
            max_yaw_rate_radps: motor_speed(rot_cap) * rot_scale,
            accel_mps2: motor_accel(trans_cap),
            yaw_accel_radps2: motor_accel(rot_cap) * rot_scale,
            sim_time_s: 0.8,
            command_delay_s: 0.05,
            speed_step_mps: 0.1,
            yaw_rate_step_radps: 0.1,
            heading_weight: 0.97,
            clearance_weight: 0.02,
            speed_weight: 0.01,
            desired_speed_fraction: 0.8,
            max_clearance_m: 9.6,
            arc_samples: 8,
        }
    }

    /// Checks the limits listed on [`DwaParams`] (all but the per-call window sample count).
    ///
    /// # Errors
    /// [`NavError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), NavError> {
        const POS: f32 = f32::MIN_POSITIVE;
        let checks: [(&'static str, f32, f32, f32, &'static str); 11] = [
            (
                "max_speed_mps",
                self.max_speed_mps,
                POS,
                MAX_SPEED_MPS,
                "must be > 0 and <= MAX_SPEED_MPS (100)",
            ),
            (
                "min_speed_mps",
                self.min_speed_mps,
                0.0,
                MAX_SPEED_MPS,
                "must be >= 0 and <= MAX_SPEED_MPS (100)",
            ),
            (
                "max_yaw_rate_radps",
                self.max_yaw_rate_radps,
                0.0,
                MAX_YAW_RATE_RADPS,
                "must be >= 0 and <= MAX_YAW_RATE_RADPS (100)",
            ),
            (
                "accel_mps2",
                self.accel_mps2,
                POS,
                MAX_ACCEL,
                "must be > 0 and <= MAX_ACCEL (1000)",
            ),
            (
                "yaw_accel_radps2",
                self.yaw_accel_radps2,
                0.0,
                MAX_ACCEL,
                "must be >= 0 and <= MAX_ACCEL (1000)",
            ),
            (
                "sim_time_s",
                self.sim_time_s,
                POS,
                MAX_TIME_S,
                "must be > 0 and <= MAX_TIME_S (100)",
            ),
            (
                "command_delay_s",
                self.command_delay_s,
                0.0,
                MAX_TIME_S,
                "must be >= 0 and <= MAX_TIME_S (100)",
            ),
            (
                "speed_step_mps",
                self.speed_step_mps,
                POS,
                f32::MAX,
                "must be finite and > 0",
            ),
            (
                "yaw_rate_step_radps",
                self.yaw_rate_step_radps,
                POS,
                f32::MAX,
                "must be finite and > 0",
            ),
            (
                "desired_speed_fraction",
                self.desired_speed_fraction,
                0.0,
                1.0,
                "must lie in [0, 1]",
            ),
            (
                "max_clearance_m",
                self.max_clearance_m,
                POS,
                MAX_CLEARANCE_M,
                "must be > 0 and <= MAX_CLEARANCE_M (10 km)",
            ),
        ];
        for (name, v, lo, hi, reason) in checks {
            check_range(name, v, lo, hi, reason)?;
        }
        for (name, w) in [
            ("heading_weight", self.heading_weight),
            ("clearance_weight", self.clearance_weight),
            ("speed_weight", self.speed_weight),
        ] {
            if !(0.0..=MAX_WEIGHT).contains(&w) {
                return Err(NavError::InvalidParameter {
                    name,
                    reason: "must be >= 0 and <= MAX_WEIGHT (1e6)",
                });
            }
        }
        if !(1..=MAX_ARC_SAMPLES).contains(&self.arc_samples) {
            return Err(NavError::InvalidParameter {
                name: "arc_samples",
                reason: "must be >= 1 and <= MAX_ARC_SAMPLES (1024)",
            });
        }
        Ok(())
    }
}

/// A forward and rotation speed pair.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Velocity {
    /// Forward speed, m/s.
    pub v_mps: f32,
    /// Rotation speed, rad/s, counter-clockwise positive.
    pub w_radps: f32,
}

impl Velocity {
    /// `(v, w)`.
    #[must_use]
    pub fn new(v_mps: f32, w_radps: f32) -> Self {
        Self { v_mps, w_radps }
    }
}

/// What the heading term of the cost aims at.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum DwaGoal {
    /// A heading in the robot frame, radians (the Beobot: the smoothed path's first-step
    /// heading plus the lateral correction); compared with the heading after `dt`.
    Heading(f32),
    /// A point in the robot frame, meters (Fox et al.): compared with the direction from the
    /// predicted pose to the point.
    Point(Point2<f32>),
}

/// The command chosen by [`dwa_command`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DwaCommand {
    /// The chosen velocity.
    pub velocity: Velocity,
    /// Its cost (lower is better), in [0, 1] for the default weights.
    pub cost: f64,
    /// Free distance along the arc before the footprint meets a laser point, meters, capped
    /// at `max_clearance_m`.
    pub obstacle_distance_m: f32,
    /// Pose after the delay and `sim_time_s`, robot frame.
    pub end_pose: Isometry2<f32>,
    /// The predicted arc: the current pose, the pose after the delay, then `arc_samples`
    /// evenly spaced poses up to `end_pose`; robot frame.
    pub arc: Vec<Isometry2<f32>>,
    /// Number of `(v, w)` pairs simulated.
    pub evaluated: usize,
    /// Number of them that were admissible.
    pub admissible: usize,
}

/// The pose reached from the origin after driving `(v, w)` for `t` seconds:
/// `(v t, 0, 0)` if `w = 0`, else `(r sin(w t), r - r cos(w t), w t)` with `r = v / w`
/// (Fox, Burgard & Thrun 1997). A plain formula: non-finite inputs give a non-finite pose
/// ([`dwa_command`] checks its inputs before using it).
///
/// # Example
/// ```
/// use beobot_nav::dwa::{arc_pose, Velocity};
/// let p = arc_pose(Velocity::new(1.0, std::f32::consts::FRAC_PI_2), 1.0);
/// // r = 2/pi; a quarter turn ends at (r, r) facing left.
/// assert!((p.translation.x - 0.63662).abs() < 1e-5 && (p.translation.y - 0.63662).abs() < 1e-5);
/// ```
#[must_use]
pub fn arc_pose(velocity: Velocity, t: f32) -> Isometry2<f32> {
    let (x, y, th) = arc_pose_f64(velocity.v_mps as f64, velocity.w_radps as f64, t as f64);
    Isometry2::new(Vector2::new(x as f32, y as f32), th as f32)
}

/// Below this rotation speed, rad/s, an arc is treated as straight (at 1 m/s its radius
/// would exceed 1000 km).
const STRAIGHT_W: f64 = 1e-6;

fn arc_pose_f64(v: f64, w: f64, t: f64) -> (f64, f64, f64) {
    if w.abs() < STRAIGHT_W {
        (v * t, 0.0, w * t)
    } else {
        let r = v / w;
        let th = w * t;
        (r * th.sin(), r - r * th.cos(), th)
    }
}

/// Chooses the motor command by the Dynamic Window Approach.
///
/// * `current`: the velocity the robot is executing now (estimated from the last command).
/// * `goal`: what the heading term aims at.
/// * `obstacles`: laser end points, robot frame, meters; may be empty.
/// * `footprint`: the robot body.
///
/// Time: at most `MAX_WINDOW_SAMPLES²` arcs, each checked against the obstacles within
/// reach, and at most [`MAX_WORK`] such checks.
///
/// # Errors
/// [`NavError::TooLarge`] for more than [`crate::MAX_OBSTACLES`] obstacles, or more than
/// [`MAX_WORK`] arcs × obstacles within reach,
/// [`NavError::NonFinite`] for a NaN or infinite input, [`NavError::InvalidParameter`] for
/// parameters or footprint out of their limits (see [`DwaParams`]) or a current velocity
/// beyond [`MAX_SPEED_MPS`] / [`MAX_YAW_RATE_RADPS`], [`NavError::NoAdmissibleCommand`]
/// when every arc collides or cannot brake in time (the Beobot then rotates in place).
///
/// # Example
/// ```
/// use beobot_nav::dwa::{dwa_command, DwaGoal, DwaParams, Velocity};
/// use beobot_nav::footprint::Footprint;
/// use nalgebra::Point2;
/// // Free space, goal straight ahead: no turn, and the sampled speed closest to
/// // 0.8 v_max = 0.7155 m/s.
/// let cmd = dwa_command(Velocity::new(0.5, 0.0), DwaGoal::Heading(0.0), &[],
///     &Footprint::default(), &DwaParams::default()).unwrap();
/// assert_eq!(cmd.velocity.w_radps, 0.0);
/// assert!((cmd.velocity.v_mps - 0.7).abs() < 1e-6);
/// // A wall 0.8 m ahead rules out that command.
/// let wall: Vec<_> = (-6..=6).map(|i| Point2::new(0.8, i as f32 * 0.05)).collect();
/// let cmd = dwa_command(Velocity::new(0.5, 0.0), DwaGoal::Heading(0.0), &wall,
///     &Footprint::default(), &DwaParams::default()).unwrap();
/// assert_ne!(cmd.velocity, Velocity::new(0.7, 0.0));
/// ```
pub fn dwa_command(
    current: Velocity,
    goal: DwaGoal,
    obstacles: &[Point2<f32>],
    footprint: &Footprint,
    params: &DwaParams,
) -> Result<DwaCommand, NavError> {
    check_len("obstacles", obstacles.len(), crate::MAX_OBSTACLES)?;
    check_points("obstacles", obstacles)?;
    check_velocity("current", current)?;
    match goal {
        DwaGoal::Heading(h) if !h.is_finite() => {
            return Err(NavError::NonFinite {
                what: "goal",
                index: 0,
            });
        }
        DwaGoal::Point(p) => check_points("goal", &[p])?,
        DwaGoal::Heading(_) => {}
    }
    params.validate()?;
    footprint.validate()?;

    let dt = params.sim_time_s as f64;
    // Pose after the command delay, during which the current velocity is kept.
    let delay = arc_pose(current, params.command_delay_s);
    let inv = delay.inverse();
    let look = params.max_clearance_m as f64 + footprint.circumradius() as f64;
    // Obstacles in the delay pose's frame, nearest first, so that each arc can stop at the
    // first one farther than its best contact so far.
    let mut local: Vec<[f64; 3]> = obstacles
        .iter()
        .map(|o| inv * o)
        .map(|o| [o.x as f64, o.y as f64, (o.x as f64).hypot(o.y as f64)])
        .filter(|o| o[2] <= look)
        .collect();
    local.sort_unstable_by(|a, b| a[2].total_cmp(&b[2]));
    let local = Sorted::new(local);
    // A millimeter of margin keeps the exact sweep on the safe side of rounding.
    let body = Body {
        hx: footprint.half_length_m as f64 + 1e-3,
        hy: footprint.half_width_m as f64 + 1e-3,
    };

    let vs = checked_window(
        current.v_mps,
        params.accel_mps2 * params.sim_time_s,
        params.min_speed_mps,
        params.max_speed_mps,
        params.speed_step_mps,
        "speed_step_mps",
    )?;
    let ws = checked_window(
        current.w_radps,
        params.yaw_accel_radps2 * params.sim_time_s,
        -params.max_yaw_rate_radps,
        params.max_yaw_rate_radps,
        params.yaw_rate_step_radps,
        "yaw_rate_step_radps",
    )?;
    // Both factors are at most 2^16 after the checks above: no overflow in u64.
    let arcs = (vs.len() * ws.len()) as u64;
    if arcs * (local.points_len() as u64).max(1) > MAX_WORK {
        return Err(NavError::TooLarge {
            what: "obstacles",
            len: local.points_len(),
            max: (MAX_WORK / arcs) as usize,
        });
    }
    let v_max = params.max_speed_mps as f64;
    let v_des = params.desired_speed_fraction as f64 * v_max;
    let d_max = params.max_clearance_m as f64;
    let (dx, dy, dth) = (
        delay.translation.x as f64,
        delay.translation.y as f64,
        delay.rotation.angle() as f64,
    );

    let mut best: Option<(f64, f64, f64, f64)> = None; // (cost, v, w, dist)
    let mut admissible = 0;
    for &v in &vs {
        let brake = v * v / (2.0 * params.accel_mps2 as f64);
        for &w in &ws {
            let t_hit = first_contact(&local, &body, v, w, d_max);
            if t_hit <= dt {
                continue;
            }
            let dist = if t_hit.is_finite() {
                (v * t_hit).min(d_max)
            } else {
                d_max
            };
            if dist < brake {
                continue;
            }
            admissible += 1;
            // Heading after the delay and dt, and the end point, in the call's robot frame.
            let (ex, ey, eth) = arc_pose_f64(v, w, dt);
            let (s, c) = dth.sin_cos();
            let (px, py, th) = (dx + c * ex - s * ey, dy + s * ex + c * ey, dth + eth);
            let err = match goal {
                DwaGoal::Heading(g) => wrap(g as f64 - th),
                DwaGoal::Point(g) => {
                    let (gx, gy) = (g.x as f64 - px, g.y as f64 - py);
                    if gx == 0.0 && gy == 0.0 {
                        0.0
                    } else {
                        wrap(gy.atan2(gx) - th)
                    }
                }
            };
            let clearance = if d_max > brake {
                ((dist - brake) / (d_max - brake)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let cost = params.heading_weight * err.abs() / PI
                + params.clearance_weight * (1.0 - clearance)
                + params.speed_weight * (v_des - v).abs() / v_max;
            if best.is_none_or(|(b, ..)| cost < b) {
                best = Some((cost, v, w, dist));
            }
        }
    }
    let evaluated = vs.len() * ws.len();
    let Some((cost, v, w, dist)) = best else {
        return Err(NavError::NoAdmissibleCommand { evaluated });
    };
    let velocity = Velocity::new(v as f32, w as f32);
    let mut arc = Vec::with_capacity(params.arc_samples + 2);
    arc.push(Isometry2::identity());
    arc.push(delay);
    for i in 1..=params.arc_samples {
        let t = params.sim_time_s * i as f32 / params.arc_samples as f32;
        arc.push(delay * arc_pose(velocity, t));
    }
    Ok(DwaCommand {
        velocity,
        cost,
        obstacle_distance_m: dist as f32,
        end_pose: *arc.last().unwrap_or(&delay),
        arc,
        evaluated,
        admissible,
    })
}

/// The ends `[max(now - reach, lo), min(now + reach, hi)]` of a window axis. A window left
/// empty by the limits collapses to the nearer limit.
fn window_ends(now: f64, reach: f64, lo: f64, hi: f64) -> (f64, f64) {
    let a = (now - reach).max(lo);
    let b = (now + reach).min(hi);
    if a > b {
        let only = if now < lo { a.min(hi) } else { b };
        (only, only)
    } else {
        (a, b)
    }
}

/// Samples a window axis ([`window_ends`]): its ends plus every multiple of `step` strictly
/// inside, or [`NavError::InvalidParameter`] for `step_name` when that takes more than
/// [`MAX_WINDOW_SAMPLES`] samples (checked first, so that a tiny step fails at once).
fn checked_window(
    now: f32,
    reach: f32,
    lo: f32,
    hi: f32,
    step: f32,
    step_name: &'static str,
) -> Result<Vec<f64>, NavError> {
    let (a, b) = window_ends(now as f64, reach as f64, lo as f64, hi as f64);
    // The ends plus at most (b - a) / step + 1 interior multiples.
    if (b - a) / step as f64 + 3.0 > MAX_WINDOW_SAMPLES as f64 {
        return Err(NavError::InvalidParameter {
            name: step_name,
            reason: "samples the window into more than MAX_WINDOW_SAMPLES (128) values",
        });
    }
    Ok(window(now, reach, lo, hi, step))
}

/// Samples `[max(now - reach, lo), min(now + reach, hi)]`: its ends plus every multiple of
/// `step` strictly inside. A window left empty by the limits collapses to the nearer limit.
/// Callers check the sample count first ([`checked_window`]); the loop also stops at
/// [`MAX_WINDOW_SAMPLES`].
fn window(now: f32, reach: f32, lo: f32, hi: f32, step: f32) -> Vec<f64> {
    let (now, reach, lo, hi, step) = (now as f64, reach as f64, lo as f64, hi as f64, step as f64);
    let (a, b) = window_ends(now, reach, lo, hi);
    let mut out = vec![a];
    let mut k = (a / step).floor() + 1.0;
    while k * step < b - 1e-9 && out.len() < MAX_WINDOW_SAMPLES - 1 {
        out.push(k * step);
        k += 1.0;
    }
    if b > a {
        out.push(b);
    }
    out
}

/// [`NavError::NonFinite`] for a non-finite `velocity`, [`NavError::InvalidParameter`] when
/// its speed exceeds [`MAX_SPEED_MPS`] or its rotation speed [`MAX_YAW_RATE_RADPS`].
pub(crate) fn check_velocity(what: &'static str, velocity: Velocity) -> Result<(), NavError> {
    if !(velocity.v_mps.is_finite() && velocity.w_radps.is_finite()) {
        return Err(NavError::NonFinite { what, index: 0 });
    }
    if velocity.v_mps.abs() > MAX_SPEED_MPS || velocity.w_radps.abs() > MAX_YAW_RATE_RADPS {
        return Err(NavError::InvalidParameter {
            name: what,
            reason: "speed beyond MAX_SPEED_MPS or rotation beyond MAX_YAW_RATE_RADPS (100)",
        });
    }
    Ok(())
}

/// Wraps an angle into (-pi, pi].
fn wrap(a: f64) -> f64 {
    let r = a.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

mod contact;
use contact::{Body, Sorted, first_contact};

#[cfg(test)]
mod tests;
