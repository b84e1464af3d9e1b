//! The built-in worlds: three campus routes modelled on Table 5.1 of the dissertation (the
//! library, professional-schools and athletic-complex routes: 511.25 m, 615.48 m and
//! 401.16 m, with the table's low and high pedestrian densities), generated from a leg list.
//!
//! Each route has five or four straight legs joined by 90° turns; every turn is an
//! intersection (a 12 m side road leaves it, so the localizer's particles can take the wrong
//! branch); one leg of each route crosses an open plaza (no walls, a 10 m wide walkway) where
//! the road boundary is weak. Roads are 6 m wide between building faces, with trees and
//! benches along their sides and a landmark every 4 m on alternating faces.
//!
//! ```
//! use beobot_sim::builtin;
//!
//! assert_eq!(builtin::names().len(), 3);
//! let world = builtin::world("library").expect("a built-in world");
//! let route = world.route("library")?;
//! assert!(route.nodes.len() >= 5, "four or more segments");
//! # Ok::<(), beobot_sim::SimError>(())
//! ```

use beobot_map::topological::TopologicalMap;
use nalgebra::{Point2, Vector2};

use crate::world::{Corridor, Crowd, CrowdLevel, Obstacle, RouteSpec, World};

/// Walking speed of the simulated pedestrians, m/s.
pub const PEDESTRIAN_SPEED_MPS: f32 = 1.4;
/// Road width between building faces, meters.
pub const ROAD_WIDTH_M: f32 = 6.0;
/// Walkway width across an open plaza, meters.
pub const PLAZA_WIDTH_M: f32 = 10.0;
/// Length of the side road at each intersection, meters.
const SPUR_M: f32 = 12.0;

/// A leg: heading in degrees (0 east, 90 north), length, and the open stretch `(start, end)`
/// in meters from the leg's start, if any.
type LegSpec = (f32, f32, Option<(f32, f32)>);

struct Spec {
    name: &'static str,
    route: &'static str,
    legs: &'static [LegSpec],
    low: f32,
    high: f32,
}

const SPECS: [Spec; 3] = [
    // Table 5.1: library route 511.25 m, 0.19 / 0.97 persons per meter.
    Spec {
        name: "library",
        route: "library",
        legs: &[
            (0.0, 140.0, None),
            (90.0, 95.0, None),
            (0.0, 130.0, Some((45.0, 85.0))),
            (-90.0, 70.0, None),
            (0.0, 76.25, None),
        ],
        low: 0.19,
        high: 0.97,
    },
    // Professional schools: 615.48 m, 0.06 / 0.36.
    Spec {
        name: "professional",
        route: "professional",
        legs: &[
            (90.0, 160.0, None),
            (180.0, 120.0, None),
            (90.0, 110.0, Some((30.0, 75.0))),
            (0.0, 125.0, None),
            (90.0, 100.48, None),
        ],
        low: 0.06,
        high: 0.36,
    },
    // Athletic complex: 401.16 m, 0.04 / 0.43.
    Spec {
        name: "athletic",
        route: "athletic",
        legs: &[
            (0.0, 90.0, None),
            (90.0, 110.0, Some((20.0, 60.0))),
            (180.0, 81.16, None),
            (90.0, 120.0, None),
        ],
        low: 0.04,
        high: 0.43,
    },
];

/// Names of the built-in worlds.
#[must_use]
pub fn names() -> Vec<&'static str> {
    SPECS.iter().map(|s| s.name).collect()
}

/// The built-in world `name`, if there is one.
#[must_use]
pub fn world(name: &str) -> Option<World> {
    SPECS.iter().find(|s| s.name == name).map(build)
}

/// A short test world: two legs (30 m east, 20 m north) with one intersection, low crowd
/// 0.1 persons per meter. For quick tests and the README.
#[must_use]
pub fn short_world() -> World {
    const LEGS: [LegSpec; 2] = [(0.0, 30.0, None), (90.0, 20.0, None)];
    build(&Spec {
        name: "short",
        route: "short",
        legs: &LEGS,
        low: 0.1,
        high: 0.3,
    })
}

fn dir(deg: f32) -> Vector2<f32> {
    let a = deg.to_radians();
    // Rounded so that axis-aligned legs stay exactly axis-aligned.
    let r = |x: f32| (x * 1e6).round() / 1e6;
    Vector2::new(r(a.cos()), r(a.sin()))
}

fn build(spec: &Spec) -> World {
    let mut nodes: Vec<Point2<f32>> = vec![Point2::origin()];
    let mut edges: Vec<[usize; 2]> = Vec::new();
    let mut segments: Vec<Vec<usize>> = Vec::new();
    let mut corridors: Vec<Corridor> = Vec::new();
    let mut route_nodes = vec![0usize];
    // Per edge: (a, b, width, open).
    let mut edge_geo: Vec<(Point2<f32>, Point2<f32>, f32, bool)> = Vec::new();
    let mut add_edge = |nodes: &mut Vec<Point2<f32>>,
                        edges: &mut Vec<[usize; 2]>,
                        from: usize,
                        to: Point2<f32>,
                        width: f32,
                        open: bool| {
        nodes.push(to);
        let id = nodes.len() - 1;
        edges.push([from, id]);
        edge_geo.push((nodes[from], to, width, open));
        id
    };
    let mut at = 0usize;
    for &(deg, len, open) in spec.legs {
        let d = dir(deg);
        let start = nodes[at];
        let mut seg = Vec::new();
        let mut cuts = vec![(0.0, false)];
        if let Some((a, b)) = open {
            cuts.push((a, true));
            cuts.push((b, false));
        }
        cuts.push((len, false));
        for w in cuts.windows(2) {
            let (s0, is_open) = w[0];
            let s1 = w[1].0;
            let _ = s0;
            let width = if is_open { PLAZA_WIDTH_M } else { ROAD_WIDTH_M };
            let to = start + d * s1;
            let id = add_edge(&mut nodes, &mut edges, at, to, width, is_open);
            seg.push(edges.len() - 1);
            at = id;
        }
        segments.push(seg);
        route_nodes.push(at);
    }
    // Side roads at each intersection, continuing the incoming leg's direction.
    let n_legs = spec.legs.len();
    for k in 0..n_legs - 1 {
        let node = route_nodes[k + 1];
        let d = dir(spec.legs[k].0);
        let to = nodes[node] + d * SPUR_M;
        add_edge(&mut nodes, &mut edges, node, to, ROAD_WIDTH_M, false);
        segments.push(vec![edges.len() - 1]);
    }
    for (i, &(_, _, width, open)) in edge_geo.iter().enumerate() {
        corridors.push(Corridor {
            edge: i,
            width_m: width,
            open,
        });
    }
    // Intersection nodes: those where two corridors meet at an angle.
    let walls = walls(&edge_geo, &route_nodes, &nodes);
    let (obstacles, landmarks) = furniture(&edge_geo);
    let map = TopologicalMap::new(nodes, edges, segments).expect("built-in map is valid");
    World {
        name: spec.name.to_string(),
        map,
        corridors,
        walls,
        obstacles,
        landmarks,
        gist_confusion: None,
        crowd: Crowd {
            low: CrowdLevel {
                density_per_m: spec.low,
                speed_mps: PEDESTRIAN_SPEED_MPS,
            },
            high: CrowdLevel {
                density_per_m: spec.high,
                speed_mps: PEDESTRIAN_SPEED_MPS,
            },
        },
        routes: vec![RouteSpec {
            name: spec.route.to_string(),
            nodes: route_nodes,
        }],
    }
}

/// Building faces along both sides of every walled corridor, stopped at intersections by the
/// crossing road's half width, so that junctions stay open and building corners closed, and a cap
/// across each dead end 3 m beyond the node.
fn walls(
    edges: &[(Point2<f32>, Point2<f32>, f32, bool)],
    route_nodes: &[usize],
    nodes: &[Point2<f32>],
) -> Vec<Vec<Point2<f32>>> {
    let near = |p: Point2<f32>, q: Point2<f32>| (p - q).norm() < 1e-3;
    // How many corridors end at a point.
    let degree = |p: Point2<f32>| {
        edges
            .iter()
            .filter(|(a, b, _, _)| near(*a, p) || near(*b, p))
            .count()
    };
    let mut out = Vec::new();
    for &(a, b, width, open) in edges {
        let u = (b - a).normalize();
        let n = Vector2::new(-u.y, u.x);
        if !open {
            let trim = |p: Point2<f32>| {
                // A straight continuation into a plaza or another leg of the same segment
                // keeps the wall running; a junction with a crossing road is left open.
                let crossing = edges.iter().any(|(c, d, w2, _)| {
                    (near(*c, p) || near(*d, p)) && {
                        let v = (*d - *c).normalize();
                        (u.dot(&v)).abs() < 0.5 && *w2 > 0.0
                    }
                });
                if crossing {
                    // To the crossing road's edge: the two faces meet at the building's
                    // corner (with a meter more, a 1.4 m gap at each corner let a robot
                    // that turned late slip behind the next road's wall).
                    ROAD_WIDTH_M / 2.0
                } else {
                    0.0
                }
            };
            let (ta, tb) = (trim(a), trim(b));
            let len = (b - a).norm();
            if len > ta + tb + 0.5 {
                for side in [-1.0f32, 1.0] {
                    let off = n * (side * width / 2.0);
                    out.push(vec![a + u * ta + off, b - u * tb + off]);
                }
            }
        }
        for (p, outward) in [(a, -u), (b, u)] {
            if degree(p) == 1 {
                let c = p + outward * 3.0;
                let half = n * (width / 2.0 + 0.5);
                out.push(vec![c - half, c + half]);
                // Close the gap between the cap and the side walls.
                for side in [-1.0f32, 1.0] {
                    let off = n * (side * width / 2.0);
                    out.push(vec![p + off, c + off]);
                }
            }
        }
    }
    let _ = (route_nodes, nodes);
    out
}

/// Trees and benches along the road sides (every 35 m, alternating sides, 0.6 m inside the
/// kerb) and landmarks every 4 m on alternating building faces (10 cm in front of them).
fn furniture(edges: &[(Point2<f32>, Point2<f32>, f32, bool)]) -> (Vec<Obstacle>, Vec<Point2<f32>>) {
    let mut obstacles = Vec::new();
    let mut landmarks = Vec::new();
    let (mut k_obs, mut k_lm) = (0usize, 0usize);
    for &(a, b, width, _) in edges {
        let len = (b - a).norm();
        let u = (b - a) / len;
        let n = Vector2::new(-u.y, u.x);
        let mut s = 15.0;
        while s < len - 15.0 {
            let side = if k_obs % 2 == 0 { 1.0 } else { -1.0 };
            let c = a + u * s + n * (side * (width / 2.0 - 0.6));
            obstacles.push(if k_obs % 3 == 2 {
                Obstacle::Box {
                    center: c,
                    half_extents_m: [0.8, 0.25],
                    angle_rad: u.y.atan2(u.x),
                }
            } else {
                Obstacle::Circle {
                    center: c,
                    radius_m: 0.3,
                }
            });
            k_obs += 1;
            s += 35.0;
        }
        let mut s = 2.0;
        while s < len {
            let side = if k_lm % 2 == 0 { 1.0 } else { -1.0 };
            landmarks.push(a + u * s + n * (side * (width / 2.0 - 0.1)));
            k_lm += 1;
            s += 4.0;
        }
    }
    (obstacles, landmarks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn route_lengths_are_table_5_1s() {
        for (name, want) in [
            ("library", 511.25),
            ("professional", 615.48),
            ("athletic", 401.16),
        ] {
            let w = world(name).unwrap();
            w.validate().unwrap();
            let legs = w.route_legs(&w.routes[0]).unwrap();
            assert!(legs.len() >= 4);
            let total: f64 = legs
                .iter()
                .map(|&s| w.map.segment_length_m(s).unwrap())
                .sum();
            assert!((total - want).abs() < 0.01, "{name}: {total}");
        }
        assert!(world("nowhere").is_none());
        short_world().validate().unwrap();
    }
}
