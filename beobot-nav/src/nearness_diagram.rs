//! Nearness Diagram navigation (Minguez & Montano 2004) as tested on Beobot 2.0
//! (dissertation 2.5.1, Table 2.5).
//!
//! The scan is reduced to `n` angular sectors (180 over 360 deg, as in Minguez's driver)
//! holding the nearest reading; sectors without a reading count as free. A *gap*
//! (discontinuity) separates adjacent sectors when one is free and the other not, or when
//! their distances differ by at least the robot's width. Runs of sectors between gaps are
//! *regions*; a region entered through a rising gap (its side is the farther one) is a
//! *valley*, and it is navigable when the robot fits through it: it spans at least half the
//! circle, or the obstacle points flanking it are at least a robot width apart. The valley
//! nearest the goal sector is chosen, unless the goal itself lies in free space (nothing
//! nearer than the goal across a robot-wide corridor towards it): then its region is, even
//! without a rising gap (a closed room seen whole). The security zone is a circle of twice the robot's
//! radius (2.5.1); only obstacles in it within +-60 deg of the heading count, split into left
//! and right of the heading. Table 2.5's five situations and their actions, with the angle
//! formulas of Minguez's code:
//!
//! | situation | when | direction |
//! |---|---|---|
//! | LS1 | obstacles in the zone on one side | `theta_p` turned away from the obstacle by `1 - c` of the way to its opposite |
//! | LS2 | obstacles on both sides | `theta_p` shifted towards the more open side by `(c_l - c_r)/(c_l + c_r)` |
//! | HSGR | zone clear, goal in the valley | the goal |
//! | HSWR | zone clear, wide valley (> 90 deg) | past the gap nearest the goal by `atan(2 r / d_gap)` |
//! | HSNR | zone clear, narrow valley | the valley's bisector |
//!
//! `theta_p` is the HSGR/HSWR/HSNR direction and `c = (d - r) / r` the nearness of an
//! obstacle at distance `d` across the zone's ring (1 = at the zone's edge, 0 = touching).
//! Speeds: `v = v_max k cos(theta)` (0 when `theta` points backwards),
//! `w = w_max k sin(theta)` (full rate beyond +-90 deg), `k = max(0.2, min(c_l, c_r))`.
//!
//! Frame: robot frame, angles in radians counter-clockwise from the heading (x forward).

use nalgebra::Point2;
use std::f32::consts::{FRAC_PI_2, PI, TAU};

use crate::NavError;
use crate::dwa::{MAX_SPEED_MPS, MAX_YAW_RATE_RADPS, Velocity};
use crate::error::{check_non_negative, check_points, check_positive, check_range};
use crate::footprint::MAX_HALF_EXTENT_M;

/// Most sectors, [`NearnessParams::sectors`] (2¹⁶, about 0.0055 deg each; Minguez's driver
/// uses 180): the diagram takes memory and time linear in them.
pub const MAX_SECTORS: usize = 1 << 16;
/// Largest scan angle magnitude, radians: beyond it an `f32` angle is too coarse to place a
/// reading in a sector of [`MAX_SECTORS`].
pub const MAX_ANGLE_RAD: f32 = 256.0;
/// Largest [`NearnessParams::security_factor`].
pub const MAX_SECURITY_FACTOR: f32 = 100.0;

/// Parameters of [`nearness_diagram`].
///
/// Limits (checked by [`NearnessParams::validate`]; NaN fails each): `sectors` in
/// `4..=MAX_SECTORS`, `security_factor` in `(1, MAX_SECURITY_FACTOR]`, `obstacle_cone_rad`
/// finite and >= 0, `max_range_m` finite and > 0, `max_speed_mps` in `[0, MAX_SPEED_MPS]`,
/// `max_yaw_rate_radps` in `[0, MAX_YAW_RATE_RADPS]`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct NearnessParams {
    /// Number of sectors over 360 deg (Minguez's driver: 180, i.e. 2 deg each); >= 4 and at
    /// most [`MAX_SECTORS`].
    pub sectors: usize,
    /// Security-zone radius as a multiple of the robot radius (2.5.1: twice).
    pub security_factor: f32,
    /// Half-angle of the cone around the heading in which zone obstacles count, radians
    /// (2.5.1: 60 deg).
    pub obstacle_cone_rad: f32,
    /// Readings at or beyond this range are "no return" (Beobot code: invalid = 10 m).
    pub max_range_m: f32,
    /// Forward speed at full command, m/s (as the DWA default: 0.894).
    pub max_speed_mps: f32,
    /// Rotation speed at full command, rad/s (as the DWA default: 1.96).
    pub max_yaw_rate_radps: f32,
}

impl NearnessParams {
    /// Checks the limits listed on [`NearnessParams`].
    ///
    /// # Errors
    /// [`NavError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), NavError> {
        if self.sectors < 4 {
            return Err(NavError::InvalidParameter {
                name: "sectors",
                reason: "must be >= 4",
            });
        }
        if self.sectors > MAX_SECTORS {
            return Err(NavError::InvalidParameter {
                name: "sectors",
                reason: "must be <= MAX_SECTORS (65536)",
            });
        }
        if !(self.security_factor > 1.0 && self.security_factor <= MAX_SECURITY_FACTOR) {
            return Err(NavError::InvalidParameter {
                name: "security_factor",
                reason: "must be > 1 and <= MAX_SECURITY_FACTOR (100)",
            });
        }
        check_non_negative("obstacle_cone_rad", self.obstacle_cone_rad)?;
        check_positive("max_range_m", self.max_range_m)?;
        check_range(
            "max_speed_mps",
            self.max_speed_mps,
            0.0,
            MAX_SPEED_MPS,
            "must be >= 0 and <= MAX_SPEED_MPS (100)",
        )?;
        check_range(
            "max_yaw_rate_radps",
            self.max_yaw_rate_radps,
            0.0,
            MAX_YAW_RATE_RADPS,
            "must be >= 0 and <= MAX_YAW_RATE_RADPS (100)",
        )
    }
}

impl Default for NearnessParams {
    fn default() -> Self {
        let dwa = crate::dwa::DwaParams::default();
        Self {
            sectors: 180,
            security_factor: 2.0,
            obstacle_cone_rad: 60f32.to_radians(),
            max_range_m: 10.0,
            max_speed_mps: dwa.max_speed_mps,
            max_yaw_rate_radps: dwa.max_yaw_rate_radps,
        }
    }
}

/// The five situations of Table 2.5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NdSituation {
    /// Low Safety 1: obstacles in the security zone on one side only.
    LowSafety1,
    /// Low Safety 2: obstacles in the security zone on both sides.
    LowSafety2,
    /// High Safety Goal in Region: zone clear, the goal lies in the chosen valley.
    HighSafetyGoalInRegion,
    /// High Safety Wide Region: zone clear, goal outside a valley wider than 90 deg.
    HighSafetyWideRegion,
    /// High Safety Narrow Region: zone clear, goal outside a narrower valley.
    HighSafetyNarrowRegion,
}

/// The result of [`nearness_diagram`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NdCommand {
    /// Which rule of Table 2.5 applied.
    pub situation: NdSituation,
    /// The motion direction, radians, robot frame.
    pub direction_rad: f32,
    /// The command derived from it.
    pub velocity: Velocity,
    /// First and last sector of the chosen valley (counter-clockwise, may wrap).
    pub valley: (usize, usize),
    /// Nearest zone obstacle on the left, meters, if any.
    pub closest_left_m: Option<f32>,
    /// Nearest zone obstacle on the right, meters, if any.
    pub closest_right_m: Option<f32>,
}

/// Runs one step of Nearness Diagram navigation.
///
/// * `ranges_m`, `angles_rad`: the scan, robot frame; a range `<= 0` is an invalid reading
///   and skipped, `+inf` or `>= max_range_m` is "no return"; a NaN range is an error (a
///   driver's "no reading" should be mapped to `+inf` or 0 explicitly). Angles must lie
///   within +-[`MAX_ANGLE_RAD`].
/// * `goal`: the goal, robot frame, meters.
/// * `robot_radius_m`: the robot as a disc (Beobot 2.0: 0.3 m), > 0 and at most
///   [`MAX_HALF_EXTENT_M`].
///
/// Time and memory are linear in the scan's length plus [`NearnessParams::sectors`].
///
/// # Errors
/// [`NavError::EmptyInput`] for an empty scan, [`NavError::LengthMismatch`] when the slices
/// differ in length, [`NavError::NonFinite`] for a NaN or `-inf` range, a non-finite angle
/// or goal, [`NavError::InvalidParameter`] for an angle beyond [`MAX_ANGLE_RAD`], a robot
/// radius or parameter out of its limits (see [`NearnessParams`]),
/// [`NavError::NoNavigableRegion`] when no valley is wide enough for the robot.
///
/// # Example
/// ```
/// use beobot_nav::nearness_diagram::{nearness_diagram, NdSituation, NearnessParams};
/// use nalgebra::Point2;
/// // Nothing in range: drive straight at the goal (HSGR).
/// let angles: Vec<f32> = (0..181).map(|i| (i as f32 - 90.0).to_radians()).collect();
/// let ranges = vec![f32::INFINITY; 181];
/// let nd = nearness_diagram(&ranges, &angles, Point2::new(3.0, 0.0), 0.3,
///     &NearnessParams::default()).unwrap();
/// assert_eq!(nd.situation, NdSituation::HighSafetyGoalInRegion);
/// assert_eq!(nd.direction_rad, 0.0);
/// ```
pub fn nearness_diagram(
    ranges_m: &[f32],
    angles_rad: &[f32],
    goal: Point2<f32>,
    robot_radius_m: f32,
    params: &NearnessParams,
) -> Result<NdCommand, NavError> {
    if ranges_m.is_empty() {
        return Err(NavError::EmptyInput { what: "ranges_m" });
    }
    if ranges_m.len() != angles_rad.len() {
        return Err(NavError::LengthMismatch {
            expected: ranges_m.len(),
            actual: angles_rad.len(),
        });
    }
    if let Some(index) = ranges_m
        .iter()
        .position(|r| r.is_nan() || *r == f32::NEG_INFINITY)
    {
        return Err(NavError::NonFinite {
            what: "ranges_m",
            index,
        });
    }
    if let Some(index) = angles_rad.iter().position(|a| !a.is_finite()) {
        return Err(NavError::NonFinite {
            what: "angles_rad",
            index,
        });
    }
    if angles_rad.iter().any(|a| a.abs() > MAX_ANGLE_RAD) {
        return Err(NavError::InvalidParameter {
            name: "angles_rad",
            reason: "must lie within +-MAX_ANGLE_RAD (256 rad)",
        });
    }
    check_points("goal", &[goal])?;
    check_range(
        "robot_radius_m",
        robot_radius_m,
        f32::MIN_POSITIVE,
        MAX_HALF_EXTENT_M,
        "must be > 0 and <= MAX_HALF_EXTENT_M (100 m)",
    )?;
    params.validate()?;

    let n = params.sectors;
    let r = robot_radius_m;
    let diagram = Diagram::new(ranges_m, angles_rad, n, params.max_range_m);
    let goal_sector = diagram.sector_of(goal.y.atan2(goal.x));
    let goal_angle = if goal.x == 0.0 && goal.y == 0.0 {
        0.0
    } else {
        goal.y.atan2(goal.x)
    };

    // Gaps: gap[i] separates sectors i and i + 1.
    let width = 2.0 * r;
    let gaps: Vec<usize> = (0..n)
        .filter(|&i| {
            let (a, b) = (diagram.d[i], diagram.d[(i + 1) % n]);
            a.is_finite() != b.is_finite() || (a.is_finite() && (a - b).abs() >= width)
        })
        .collect();
    let regions: Vec<(usize, usize)> = if gaps.is_empty() {
        vec![(0, n - 1)]
    } else {
        (0..gaps.len())
            .map(|k| ((gaps[k] + 1) % n, gaps[(k + 1) % gaps.len()]))
            .collect()
    };
    let span = |(a, b): (usize, usize)| (b + n - a) % n + 1;
    let contains = |(a, _): (usize, usize), s: usize, len: usize| (s + n - a) % n < len;
    let mut best: Option<((usize, usize), usize)> = None;
    for &reg in &regions {
        let len = span(reg);
        let navigable = if gaps.is_empty() {
            true
        } else {
            let (a, b) = reg;
            let (before, after) = ((a + n - 1) % n, (b + 1) % n);
            let rise_start = diagram.d[a] > diagram.d[before];
            let rise_end = diagram.d[b] > diagram.d[after];
            let fits = len >= n / 2
                || !(rise_start && rise_end)
                || (diagram.point(before) - diagram.point(after)).norm() >= width;
            (rise_start || rise_end) && fits
        };
        if !navigable {
            continue;
        }
        let dist = if contains(reg, goal_sector, len) {
            0
        } else {
            let to_a = circ(goal_sector, reg.0, n);
            let to_b = circ(goal_sector, reg.1, n);
            to_a.min(to_b)
        };
        if best.is_none_or(|(_, bd)| dist < bd) {
            best = Some((reg, dist));
        }
    }
    // The goal in free space (Minguez & Montano's "goal inside the region"): nothing nearer
    // than the goal across a robot-wide corridor towards it. The region holding it is then
    // the free walking area even when no gap rises into it, as in a closed room.
    let goal_range = goal.coords.norm();
    if goal_range > 0.0 {
        let half = ((r / goal_range).min(1.0).asin() / (TAU / n as f32)).ceil() as usize + 1;
        let clear = (0..=2 * half).all(|k| {
            let i = (goal_sector + n * (half / n + 1) + k - half) % n;
            !diagram.d[i].is_finite() || diagram.d[i] > goal_range
        });
        if clear
            && let Some(&reg) = regions
                .iter()
                .find(|&&reg| contains(reg, goal_sector, span(reg)))
        {
            best = Some((reg, 0));
        }
    }
    let Some((valley, goal_dist)) = best else {
        return Err(NavError::NoNavigableRegion {
            regions: regions.len(),
        });
    };

    let zone = params.security_factor * r;
    let (theta_p, high) = if goal_dist == 0 {
        (goal_angle, NdSituation::HighSafetyGoalInRegion)
    } else if span(valley) * 4 > n {
        // The valley side nearest the goal, and the obstacle just outside it.
        let (a, b) = valley;
        let (outside, into) = if circ(goal_sector, a, n) <= circ(goal_sector, b, n) {
            ((a + n - 1) % n, 1.0)
        } else {
            ((b + 1) % n, -1.0)
        };
        let d = diagram.d[outside];
        let alpha = if d.is_finite() { zone.atan2(d) } else { 0.0 };
        (
            wrap(diagram.angle(outside) + into * alpha),
            NdSituation::HighSafetyWideRegion,
        )
    } else {
        let (a, _) = valley;
        let half = (span(valley) - 1) as f32 / 2.0;
        (
            wrap(diagram.angle(a) + half * TAU / n as f32),
            NdSituation::HighSafetyNarrowRegion,
        )
    };

    // Security zone, left (angle >= 0) and right of the heading.
    // (distance, angle) of the nearest zone obstacle per side.
    let mut left: Option<(f32, f32)> = None;
    let mut right: Option<(f32, f32)> = None;
    for i in 0..n {
        let (d, phi) = (diagram.d[i], diagram.angle(i));
        if d <= zone && phi.abs() <= params.obstacle_cone_rad {
            let side = if phi >= 0.0 { &mut left } else { &mut right };
            if side.is_none_or(|(bd, _)| d < bd) {
                *side = Some((d, phi));
            }
        }
    }
    let nearness = |d: f32| ((d - r) / (zone - r)).clamp(0.0, 1.0);
    let (situation, theta) = match (left, right) {
        (None, None) => (high, theta_p),
        (Some((d, phi)), None) | (None, Some((d, phi))) => {
            let c = nearness(d);
            let away = wrap(phi + PI);
            (
                NdSituation::LowSafety1,
                wrap(theta_p + (1.0 - c) * wrap(away - theta_p)),
            )
        }
        (Some((dl, _)), Some((dr, _))) => {
            let (cl, cr) = (nearness(dl), nearness(dr));
            let tp = theta_p.clamp(-FRAC_PI_2, FRAC_PI_2);
            let theta = if cl + cr <= 0.0 {
                tp
            } else if cl <= cr {
                tp + (cl - cr) / (cl + cr) * (tp + FRAC_PI_2)
            } else {
                tp + (cl - cr) / (cl + cr) * (FRAC_PI_2 - tp)
            };
            (NdSituation::LowSafety2, theta)
        }
    };
    let cl = left.map_or(1.0, |(d, _)| nearness(d));
    let cr = right.map_or(1.0, |(d, _)| nearness(d));
    let k = cl.min(cr).max(0.2);
    let (v, w) = if theta.abs() <= FRAC_PI_2 {
        (
            (params.max_speed_mps * k * theta.cos()).max(0.0),
            params.max_yaw_rate_radps * k * theta.sin(),
        )
    } else {
        (0.0, params.max_yaw_rate_radps * k * theta.signum())
    };
    Ok(NdCommand {
        situation,
        direction_rad: theta,
        velocity: Velocity::new(v, w),
        valley,
        closest_left_m: left.map(|(d, _)| d),
        closest_right_m: right.map(|(d, _)| d),
    })
}

/// The nearness diagram's sectors: `d[i]` is the nearest reading in sector `i` (infinity if
/// none); sector `i` is centerd on `-pi + i 2 pi / n`, so sector `n / 2` looks straight ahead.
#[derive(Debug)]
struct Diagram {
    d: Vec<f32>,
    n: usize,
}

impl Diagram {
    fn new(ranges: &[f32], angles: &[f32], n: usize, max_range: f32) -> Self {
        let mut d = vec![f32::INFINITY; n];
        let mut this = Self { d: Vec::new(), n };
        for (&r, &a) in ranges.iter().zip(angles) {
            if r > 0.0 && r < max_range {
                let s = this.sector_of(a);
                d[s] = d[s].min(r);
            }
        }
        this.d = d;
        this
    }

    fn sector_of(&self, angle: f32) -> usize {
        let step = TAU / self.n as f32;
        (((angle + PI) / step).round() as i64).rem_euclid(self.n as i64) as usize
    }

    fn angle(&self, i: usize) -> f32 {
        wrap(-PI + i as f32 * TAU / self.n as f32)
    }

    fn point(&self, i: usize) -> Point2<f32> {
        let a = self.angle(i);
        Point2::new(self.d[i] * a.cos(), self.d[i] * a.sin())
    }
}

/// Circular distance between sectors `a` and `b` of `n`.
fn circ(a: usize, b: usize, n: usize) -> usize {
    let d = (a + n - b) % n;
    d.min(n - d)
}

/// Wraps an angle into [-pi, pi).
fn wrap(a: f32) -> f32 {
    (a + PI).rem_euclid(TAU) - PI
}

#[cfg(test)]
mod tests;
