//! The static part of a whole laser scan, beam by beam against only the segments that lie
//! in the beam's direction and within range, nearest first.
//!
//! Each beam's answer is the smallest time of impact that parry2d's [`Segment`] ray cast
//! gives over the segments it can hit, as [`Scene::cast`](super::Scene::cast) takes it from
//! the polyline's bounding-volume hierarchy (whose leaves are the same segment casts); the
//! hierarchy is walked once per beam, whereas the segments' angular extents, seen from the
//! sensor, are binned once per scan. Sorted by their distance from the sensor, a beam's
//! segments stop being tested as soon as the nearest remaining one lies beyond its best hit.

use nalgebra::Point2;
use parry2d::math::Vec2;
use parry2d::query::{Ray, RayCast};
use parry2d::shape::Segment;

use super::{beams_within, seg_distance, v, wrap};

/// Slack of the culling tests, meters and radians: far above the rounding of the distances
/// and angles they compare (a few 1e-6), far below a segment's size.
const SLACK: f32 = 1e-3;
/// A sensor this close to a segment may see it on any beam, meters.
const ON_SEGMENT_M: f32 = 1e-4;

/// The range to the first segment of `segments` along each beam from `origin` in the
/// directions `heading + angles[i]`, `f32::INFINITY` where none lies within `max_m`.
pub(super) fn static_ranges(
    segments: &[[Point2<f32>; 2]],
    origin: Point2<f32>,
    heading: f32,
    angles: &[f32],
    max_m: f32,
) -> Vec<f32> {
    let sorted = angles.windows(2).all(|w| w[0] <= w[1]);
    // The segments within reach, nearest first, with the window of bearings they cover.
    let mut near: Vec<(f32, f32, f32, usize)> = segments
        .iter()
        .enumerate()
        .filter_map(|(k, s)| {
            let d = seg_distance(origin, s[0], s[1]);
            if d.is_nan() || d > max_m + SLACK {
                return None;
            }
            if d <= ON_SEGMENT_M {
                return Some((d, 0.0, std::f32::consts::PI, k));
            }
            let (a, b) = (s[0] - origin, s[1] - origin);
            let ta = a.y.atan2(a.x);
            let span = wrap(b.y.atan2(b.x) - ta);
            Some((d, ta + span / 2.0 - heading, span.abs() / 2.0 + SLACK, k))
        })
        .collect();
    near.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.3.cmp(&y.3)));
    // Sorted beams come as the index ranges of the window (to rounding, which the slack
    // covers); others are all offered and tested one by one.
    let covers = |i: usize, bearing: f32, half: f32| {
        sorted || half >= std::f32::consts::PI || wrap(angles[i] - bearing).abs() <= half
    };
    // Compressed rows: `start[i]..start[i + 1]` of `lists` are beam i's segments, in the
    // order of `near`.
    let mut start = vec![0u32; angles.len() + 1];
    for &(_, bearing, half, _) in &near {
        for i in beams_within(angles, sorted, bearing, half) {
            if covers(i, bearing, half) {
                start[i + 1] += 1;
            }
        }
    }
    for i in 0..angles.len() {
        start[i + 1] += start[i];
    }
    let mut fill: Vec<u32> = start[..angles.len()].to_vec();
    let mut lists = vec![0u32; start[angles.len()] as usize];
    for (j, &(_, bearing, half, _)) in near.iter().enumerate() {
        for i in beams_within(angles, sorted, bearing, half) {
            if covers(i, bearing, half) {
                lists[fill[i] as usize] = j as u32;
                fill[i] += 1;
            }
        }
    }
    let parts: Vec<Segment> = near
        .iter()
        .map(|&(.., k)| Segment::new(v(segments[k][0]), v(segments[k][1])))
        .collect();
    angles
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let candidates = &lists[start[i] as usize..start[i + 1] as usize];
            if candidates.is_empty() {
                return f32::INFINITY;
            }
            let dir = heading + a;
            let ray = Ray::new(v(origin), Vec2::new(dir.cos(), dir.sin()));
            let mut best = max_m;
            let mut hit = false;
            for &j in candidates {
                let j = j as usize;
                if near[j].0 > best + SLACK {
                    break;
                }
                if let Some(t) = parts[j].cast_local_ray(&ray, best, true) {
                    best = t;
                    hit = true;
                }
            }
            if hit && best < max_m {
                best
            } else {
                f32::INFINITY
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::Scene;
    use crate::world::Obstacle;
    use nalgebra::{Isometry2, Point2};
    use proptest::prelude::*;

    /// The scan beam by beam through the polyline's hierarchy ([`Scene::cast`]).
    fn per_beam(scene: &Scene, pose: &Isometry2<f32>, angles: &[f32], max_m: f32) -> Vec<u32> {
        let origin = Point2::from(pose.translation.vector);
        let heading = pose.rotation.angle();
        angles
            .iter()
            .map(|a| {
                scene
                    .cast(origin, heading + a, max_m)
                    .unwrap_or(f32::INFINITY)
                    .to_bits()
            })
            .collect()
    }

    fn bits(v: Vec<f32>) -> Vec<u32> {
        v.into_iter().map(f32::to_bits).collect()
    }

    #[test]
    fn the_built_in_worlds_scans_equal_the_hierarchys_casts_bit_for_bit() {
        let angles = crate::sensors::SensorParams::default().laser_angles();
        for name in crate::builtin::names() {
            let world = crate::builtin::world(name).unwrap();
            let scene = Scene::new(&world);
            let nodes = world.map.nodes();
            for route in &world.routes {
                for pair in route.nodes.windows(2) {
                    let (a, b) = (nodes[pair[0]], nodes[pair[1]]);
                    for k in 0..12 {
                        let p = a + (b - a) * (k as f32 / 12.0);
                        let pose = Isometry2::new(p.coords, 0.37 * k as f32);
                        let near = scene.near(p, 40.0);
                        let got = bits(near.scan(&pose, &angles, 30.0, &[]));
                        assert_eq_bits(&got, &per_beam(&scene, &pose, &angles, 30.0));
                    }
                }
            }
        }
    }

    fn assert_eq_bits(got: &[u32], want: &[u32]) {
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert_eq!(
                g,
                w,
                "beam {i}: {} vs {}",
                f32::from_bits(*g),
                f32::from_bits(*w)
            );
        }
    }

    proptest! {
        #[test]
        fn scans_equal_the_hierarchys_casts_bit_for_bit(
            walls in proptest::collection::vec(
                proptest::collection::vec((-20.0f32..20.0, -20.0f32..20.0), 2..6), 0..6),
            boxes in proptest::collection::vec((-15.0f32..15.0, -15.0f32..15.0, 0.1f32..3.0, -3.0f32..3.0), 0..4),
            circles in proptest::collection::vec((-15.0f32..15.0, -15.0f32..15.0, 0.1f32..2.0), 0..3),
            x in -10.0f32..10.0, y in -10.0f32..10.0, heading in -7.0f32..7.0,
            beams in 1usize..300, max_m in 0.5f32..40.0,
        ) {
            let walls: Vec<Vec<Point2<f32>>> = walls
                .iter()
                .map(|w| w.iter().map(|&(x, y)| Point2::new(x, y)).collect())
                .collect();
            let mut obstacles: Vec<Obstacle> = boxes
                .iter()
                .map(|&(x, y, h, a)| Obstacle::Box {
                    center: Point2::new(x, y),
                    half_extents_m: [h, h / 2.0],
                    angle_rad: a,
                })
                .collect();
            obstacles.extend(circles.iter().map(|&(x, y, r)| Obstacle::Circle {
                center: Point2::new(x, y),
                radius_m: r,
            }));
            let scene = Scene::from_parts(&walls, &obstacles);
            let angles = crate::sensors::SensorParams {
                laser_beams: beams,
                ..crate::sensors::SensorParams::default()
            }
            .laser_angles();
            let pose = Isometry2::new([x, y].into(), heading);
            let got = bits(scene.scan(&pose, &angles, max_m, &[]));
            prop_assert_eq!(got, per_beam(&scene, &pose, &angles, max_m));
        }
    }
}
