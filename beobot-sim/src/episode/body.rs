//! The body's motion and the world's geometric helpers of a step.

use beobot_nav::dwa::{Velocity, arc_pose};
use beobot_nav::robot::MotorCommand;
use nalgebra::{Isometry2, Point2};

use super::BODY_HALF_EXTENTS_M;
use super::route::{Projection, RoutePath};
use crate::geometry::{Contact, Scene, wrap};
use crate::world::World;

/// Moves the body from `pose` at `velocity` for `dt_s` in two sub-steps, each checked for a
/// footprint contact and for the center crossing a wall; the body stops before the first
/// sub-step that would touch something, and the contact is returned. The simulated robot
/// therefore never passes through a wall.
#[must_use]
pub fn move_body(
    scene: &Scene,
    pose: &Isometry2<f32>,
    velocity: Velocity,
    dt_s: f32,
    pedestrians: &[Point2<f32>],
) -> (Isometry2<f32>, Option<Contact>) {
    let mut moved = *pose;
    for _ in 0..2 {
        let next = moved * arc_pose(velocity, dt_s / 2.0);
        let a = Point2::from(moved.translation.vector);
        let b = Point2::from(next.translation.vector);
        let contact = scene.footprint_contact(&next, BODY_HALF_EXTENTS_M, pedestrians);
        if contact.is_some() || scene.crosses_wall(a, b) {
            return (moved, contact.or(Some(Contact::Wall)));
        }
        moved = next;
    }
    (moved, None)
}

/// The nearest pedestrian in the robot frame, `[x, y, vx, vy]`, from the crowd's positions
/// before and after a step.
pub(super) fn nearest_pedestrian(
    pose: &Isometry2<f32>,
    before: &[Point2<f32>],
    after: &[Point2<f32>],
    dt: f64,
) -> Option<[f32; 4]> {
    let inv = pose.inverse();
    let (b, a) = before.iter().zip(after).min_by(|(p, _), (q, _)| {
        (inv * **p)
            .coords
            .norm()
            .total_cmp(&(inv * **q).coords.norm())
    })?;
    let local = inv * *b;
    let v = inv.rotation * ((a - b) / dt as f32);
    Some([local.x, local.y, v.x, v.y])
}

pub(super) fn motor_pair(m: MotorCommand) -> [f32; 2] {
    [m.translation, m.rotation]
}

/// The road the camera sees at an intersection: of the nearest leg and the next, the one
/// whose direction is nearest the robot's heading among those within 2 m of the nearest
/// (after turning at a corner the robot faces the next road while it is still nearer the
/// last one).
pub(super) fn facing_projection(
    route: &RoutePath,
    nearest: &Projection,
    here: Point2<f32>,
    heading: f32,
) -> Projection {
    let d0 = (here - nearest.point).norm();
    let mut best = *nearest;
    let mut best_turn = wrap(nearest.heading - heading).abs();
    for leg in nearest.leg..=(nearest.leg + 1).min(route.leg_count() - 1) {
        let p = route.project(here, leg, leg);
        let turn = wrap(p.heading - heading).abs();
        if (here - p.point).norm() <= d0 + 2.0 && turn < best_turn {
            (best, best_turn) = (p, turn);
        }
    }
    best
}

/// The map edge under a projection.
pub(super) fn edge_of(world: &World, route: &RoutePath, p: &Projection) -> Option<usize> {
    let seg = route.leg_segment(p.leg);
    world.map.segments().get(seg)?.get(p.piece).copied()
}
