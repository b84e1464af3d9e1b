use super::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;

fn p(x: f32, y: f32) -> Point2<f32> {
    Point2::new(x, y)
}

/// A T junction: segment 0 runs west (-10,0) → center (0,0); segment 1 center → north
/// (0,5); segment 2 center → south (0,-5).
fn t_map() -> TopologicalMap {
    TopologicalMap::new(
        vec![p(-10.0, 0.0), p(0.0, 0.0), p(0.0, 5.0), p(0.0, -5.0)],
        vec![[0, 1], [1, 2], [1, 3]],
        vec![vec![0], vec![1], vec![2]],
    )
    .unwrap()
}

#[test]
fn l_shape_lengths_and_conversions() {
    // Edge 1 stored backwards (2 → 1) but driven 1 → 2 in the segment.
    let map = TopologicalMap::new(
        vec![p(0.0, 0.0), p(3.0, 0.0), p(3.0, 4.0)],
        vec![[0, 1], [2, 1]],
        vec![vec![0, 1]],
    )
    .unwrap();
    assert_eq!(map.edge_length_m(0), Some(3.0));
    assert_eq!(map.edge_length_m(1), Some(4.0));
    assert_eq!(map.segment_length_m(0), Some(7.0));
    assert_eq!(map.segment_nodes(0), Some(&[0, 1, 2][..]));
    assert_eq!(map.diagonal_m(), 5.0);
    // 2 m along: edge 0, 2 m from node 0.
    let el = map.edge_location(Location::new(0, 2.0 / 7.0)).unwrap();
    assert_eq!(el.edge, 0);
    assert!((el.offset_m - 2.0).abs() < 1e-12);
    // 4 m along: 1 m onto edge 1 driven 1 → 2, i.e. 3 m from its `from` node (2).
    let el = map.edge_location(Location::new(0, 4.0 / 7.0)).unwrap();
    assert_eq!(el.edge, 1);
    assert!((el.offset_m - 3.0).abs() < 1e-12);
    let pt = map.point(Location::new(0, 4.0 / 7.0)).unwrap();
    assert!((pt.x - 3.0).abs() < 1e-6 && (pt.y - 1.0).abs() < 1e-6);
    let pe = map
        .point_on_edge(EdgeLocation {
            edge: 1,
            offset_m: 3.0,
        })
        .unwrap();
    assert!((pe.x - 3.0).abs() < 1e-6 && (pe.y - 1.0).abs() < 1e-6);
    assert!(
        map.point_on_edge(EdgeLocation {
            edge: 1,
            offset_m: 4.5
        })
        .is_err()
    );
    assert!(
        map.point_on_edge(EdgeLocation {
            edge: 2,
            offset_m: 0.0
        })
        .is_err()
    );
    // Exactly at the interior node: the later edge, at its far end from `from`.
    let el = map.edge_location(Location::new(0, 3.0 / 7.0)).unwrap();
    assert_eq!(el.edge, 1);
    assert!((el.offset_m - 4.0).abs() < 1e-12);
    // Ends.
    assert_eq!(map.point(Location::new(0, 0.0)).unwrap(), p(0.0, 0.0));
    assert_eq!(map.point(Location::new(0, 1.0)).unwrap(), p(3.0, 4.0));
    // Back from edge location.
    let back = map
        .location_on_segment(
            0,
            EdgeLocation {
                edge: 1,
                offset_m: 3.0,
            },
        )
        .unwrap();
    assert!((back.fraction - 4.0 / 7.0).abs() < 1e-12);
}

#[test]
fn first_edge_orientation_from_shared_node() {
    // First edge stored 1 → 0 but the second edge continues from 0: drive 1 → 0 → 2.
    let map = TopologicalMap::new(
        vec![p(0.0, 0.0), p(-2.0, 0.0), p(0.0, 2.0)],
        vec![[1, 0], [0, 2]],
        vec![vec![0, 1]],
    )
    .unwrap();
    assert_eq!(map.segment_nodes(0), Some(&[1, 0, 2][..]));
    assert_eq!(map.segments_starting_at(1), Some(&[0][..]));
    assert_eq!(map.segments_ending_at(2), Some(&[0][..]));
}

#[test]
fn validation_errors_are_typed() {
    use TopologicalMapError as E;
    let two = || vec![p(0.0, 0.0), p(1.0, 0.0)];
    assert!(matches!(
        TopologicalMap::new(vec![p(f32::NAN, 0.0)], vec![], vec![]),
        Err(E::NonFiniteNode { node: 0 })
    ));
    assert!(matches!(
        TopologicalMap::new(two(), vec![[0, 5]], vec![]),
        Err(E::DanglingEdge {
            edge: 0,
            node: 5,
            nodes: 2
        })
    ));
    assert!(matches!(
        TopologicalMap::new(vec![p(1.0, 1.0), p(1.0, 1.0)], vec![[0, 1]], vec![]),
        Err(E::ZeroLengthEdge { edge: 0 })
    ));
    assert!(matches!(
        TopologicalMap::new(two(), vec![[1, 1]], vec![]),
        Err(E::ZeroLengthEdge { edge: 0 })
    ));
    assert!(matches!(
        TopologicalMap::new(two(), vec![[0, 1]], vec![vec![]]),
        Err(E::EmptySegment { segment: 0 })
    ));
    assert!(matches!(
        TopologicalMap::new(two(), vec![[0, 1]], vec![vec![0, 3]]),
        Err(E::UnknownEdge {
            segment: 0,
            edge: 3,
            edges: 1
        })
    ));
    // Edges 0-1, 2-3, 1-2: segment [0, 2, 1] is fine, [0, 1] breaks after position 0,
    // [0, 2, 1, 0] breaks after position 2 (edge 0 does not touch node 3).
    let four = vec![p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0), p(3.0, 0.0)];
    let edges = vec![[0, 1], [2, 3], [1, 2]];
    assert!(TopologicalMap::new(four.clone(), edges.clone(), vec![vec![0, 2, 1]]).is_ok());
    assert!(matches!(
        TopologicalMap::new(four.clone(), edges.clone(), vec![vec![0, 1]]),
        Err(E::DisconnectedSegment {
            segment: 0,
            position: 0
        })
    ));
    assert!(matches!(
        TopologicalMap::new(four, edges, vec![vec![0, 2, 1, 0]]),
        Err(E::DisconnectedSegment {
            segment: 0,
            position: 2
        })
    ));
}

#[test]
fn invalid_locations_are_errors() {
    let map = t_map();
    for loc in [
        Location::new(3, 0.5),
        Location::new(0, -0.1),
        Location::new(0, 1.1),
        Location::new(0, f64::NAN),
    ] {
        assert!(matches!(
            map.point(loc),
            Err(TopologicalMapError::InvalidLocation { .. })
        ));
    }
    assert!(matches!(
        map.advance_with(Location::new(0, 0.5), f64::INFINITY, |_| 0),
        Err(TopologicalMapError::NonFiniteDistance { .. })
    ));
    assert!(matches!(
        map.location_on_segment(
            1,
            EdgeLocation {
                edge: 0,
                offset_m: 1.0
            }
        ),
        Err(TopologicalMapError::EdgeNotInSegment {
            edge: 0,
            segment: 1
        })
    ));
    assert!(matches!(
        map.location_on_segment(
            0,
            EdgeLocation {
                edge: 0,
                offset_m: 11.0
            }
        ),
        Err(TopologicalMapError::InvalidEdgeLocation { .. })
    ));
}

#[test]
fn advance_follows_the_intersection_rule() {
    let map = t_map();
    // Within the segment: 5 m + 2.5 m on a 10 m segment.
    assert_eq!(
        map.advance_with(Location::new(0, 0.5), 2.5, |_| unreachable!())
            .unwrap(),
        Location::new(0, 0.75)
    );
    // Past the junction, 3 m excess: the chooser sees both branches in map order.
    let mut seen = Vec::new();
    let got = map
        .advance_with(Location::new(0, 0.5), 8.0, |c| {
            seen = c.to_vec();
            0
        })
        .unwrap();
    assert_eq!(seen, vec![1, 2]);
    assert_eq!(got, Location::new(1, 0.6));
    // Dead ends: the north branch ends nowhere → stay at 1; backwards past the west start.
    assert_eq!(
        map.advance_with(Location::new(1, 0.5), 100.0, |_| 0)
            .unwrap(),
        Location::new(1, 1.0)
    );
    assert_eq!(
        map.advance_with(Location::new(0, 0.5), -100.0, |_| 0)
            .unwrap(),
        Location::new(0, 0.0)
    );
    // Backwards from the south branch past the junction: onto segment 0 (ends there),
    // 2 m before its end.
    assert_eq!(
        map.advance_with(Location::new(2, 0.2), -3.0, |_| unreachable!())
            .unwrap(),
        Location::new(0, 0.8)
    );
    assert!(matches!(
        map.advance_with(Location::new(0, 0.5), 8.0, |_| 7),
        Err(TopologicalMapError::BadChoice {
            choice: 7,
            candidates: 2
        })
    ));
}

#[test]
fn advance_reports_the_meters_a_dead_end_stopped() {
    let map = t_map();
    // The north branch (segment 1, 5 m) ends nowhere: from 2.5 m along, 100 m forward
    // stops after 2.5 m, 97.5 m blocked.
    let a = map
        .advance_blocked_with(Location::new(1, 0.5), 100.0, |_| 0)
        .unwrap();
    assert_eq!(a.location, Location::new(1, 1.0));
    assert!((a.blocked_m - 97.5).abs() < 1e-9, "{a:?}");
    // Backwards past the west start (5 m behind): 1 m blocked.
    let a = map
        .advance_blocked_with(Location::new(0, 0.5), -6.0, |_| 0)
        .unwrap();
    assert_eq!(a.location, Location::new(0, 0.0));
    assert!((a.blocked_m - 1.0).abs() < 1e-9, "{a:?}");
    // Through the junction onto a branch, or inside a segment: nothing blocked.
    let a = map
        .advance_blocked_with(Location::new(0, 0.5), 8.0, |_| 1)
        .unwrap();
    assert_eq!((a.location, a.blocked_m), (Location::new(2, 0.6), 0.0));
    // Exactly to the dead end: arrived, nothing blocked.
    let a = map
        .advance_blocked_with(Location::new(1, 0.5), 2.5, |_| 0)
        .unwrap();
    assert_eq!((a.location, a.blocked_m), (Location::new(1, 1.0), 0.0));
}

#[test]
fn advance_random_takes_every_branch() {
    let map = t_map();
    let mut rng = StdRng::seed_from_u64(7);
    let mut counts = [0usize; 3];
    for _ in 0..200 {
        let l = map.advance(Location::new(0, 0.9), 2.0, &mut rng).unwrap();
        assert!((l.fraction - 0.2).abs() < 1e-12);
        counts[l.segment] += 1;
    }
    assert_eq!(counts[0], 0);
    // Binomial(200, 0.5): far inside [60, 140] for a fair choice.
    assert!((60..=140).contains(&counts[1]), "{counts:?}");
}

#[test]
fn advance_crosses_several_segments() {
    // A chain of three 2 m segments; 5 m from the start lands 1 m into the third.
    let map = TopologicalMap::new(
        vec![p(0.0, 0.0), p(2.0, 0.0), p(4.0, 0.0), p(6.0, 0.0)],
        vec![[0, 1], [1, 2], [2, 3]],
        vec![vec![0], vec![1], vec![2]],
    )
    .unwrap();
    let got = map.advance_with(Location::new(0, 0.0), 5.0, |_| 0).unwrap();
    assert_eq!(got, Location::new(2, 0.5));
    let back = map.advance_with(got, -5.0, |_| 0).unwrap();
    assert_eq!(back, Location::new(0, 0.0));
}

#[test]
fn routes_and_turns_on_the_t() {
    let map = t_map();
    // From 5 m along the west road to 2 m down the south branch: 5 + 2 = 7 m, a right turn.
    let r = map
        .shortest_route(Location::new(0, 0.5), Location::new(2, 0.4))
        .unwrap();
    assert!((r.length_m - 7.0).abs() < 1e-12);
    assert_eq!(
        r.steps,
        vec![
            RouteStep {
                edge: 0,
                forward: true
            },
            RouteStep {
                edge: 2,
                forward: true
            }
        ]
    );
    assert_eq!(r.turns.len(), 1);
    assert_eq!(r.turns[0].node, 1);
    assert!((r.turns[0].angle_rad + std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    // North to south through the junction: straight on (angle 0), edge 1 driven backwards.
    let r = map
        .shortest_route(Location::new(1, 0.2), Location::new(2, 0.2))
        .unwrap();
    assert!((r.length_m - 2.0).abs() < 1e-12);
    assert_eq!(
        r.steps[0],
        RouteStep {
            edge: 1,
            forward: false
        }
    );
    assert!(r.turns[0].angle_rad.abs() < 1e-6);
    // Same edge, backwards.
    let r = map
        .shortest_route(Location::new(0, 0.7), Location::new(0, 0.2))
        .unwrap();
    assert!((r.length_m - 5.0).abs() < 1e-12);
    assert_eq!(
        r.steps,
        vec![RouteStep {
            edge: 0,
            forward: false
        }]
    );
    assert!(r.turns.is_empty());
    // Start on a node: the zero-length part is dropped.
    let r = map
        .shortest_route(Location::new(1, 0.0), Location::new(0, 0.0))
        .unwrap();
    assert_eq!(
        r.steps,
        vec![RouteStep {
            edge: 0,
            forward: false
        }]
    );
    assert!((r.length_m - 10.0).abs() < 1e-12);
}

#[test]
fn route_prefers_shorter_way_round_a_loop() {
    // Square loop 0-1-2-3 of 10 m sides as one segment; from near node 0 on edge 0 to
    // near node 0 on edge 3 the short way passes node 0 (2 m), not the long way (38 m).
    let map = TopologicalMap::new(
        vec![p(0.0, 0.0), p(10.0, 0.0), p(10.0, 10.0), p(0.0, 10.0)],
        vec![[0, 1], [1, 2], [2, 3], [3, 0]],
        vec![vec![0, 1, 2, 3]],
    )
    .unwrap();
    let r = map
        .shortest_route(Location::new(0, 0.025), Location::new(0, 0.975))
        .unwrap();
    assert!((r.length_m - 2.0).abs() < 1e-9);
    assert_eq!(r.turns.len(), 1);
    assert_eq!(r.turns[0].node, 0);
    // West along edge 0 then north along edge 3 reversed: a right turn.
    assert!((r.turns[0].angle_rad + std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    assert!(
        (map.distance_m(Location::new(0, 0.025), Location::new(0, 0.975))
            .unwrap()
            - 2.0)
            .abs()
            < 1e-9
    );
}

#[test]
fn unreachable_route_is_an_error() {
    let map = TopologicalMap::new(
        vec![p(0.0, 0.0), p(1.0, 0.0), p(5.0, 0.0), p(6.0, 0.0)],
        vec![[0, 1], [2, 3]],
        vec![vec![0], vec![1]],
    )
    .unwrap();
    assert!(matches!(
        map.shortest_route(Location::new(0, 0.5), Location::new(1, 0.5)),
        Err(TopologicalMapError::Unreachable)
    ));
    assert!(matches!(
        map.distance_m(Location::new(0, 0.5), Location::new(1, 0.5)),
        Err(TopologicalMapError::Unreachable)
    ));
}

#[cfg(feature = "serde")]
mod json_tests {
    use super::*;

    #[test]
    fn json_format_and_round_trip() {
        let map = t_map();
        let json = map.to_json_string().unwrap();
        assert_eq!(
            json,
            r#"{"nodes":[[-10.0,0.0],[0.0,0.0],[0.0,5.0],[0.0,-5.0]],"edges":[{"from":0,"to":1},{"from":1,"to":2},{"from":1,"to":3}],"segments":[[0],[1],[2]]}"#
        );
        assert_eq!(TopologicalMap::from_json_str(&json).unwrap(), map);
        let mut buf = Vec::new();
        map.to_json_writer(&mut buf).unwrap();
        assert_eq!(
            TopologicalMap::from_json_reader(buf.as_slice()).unwrap(),
            map
        );
        // Through serde directly (embedding in other documents) validation still runs.
        let via: TopologicalMap = serde_json::from_str(&json).unwrap();
        assert_eq!(via, map);
    }

    #[test]
    fn json_errors_are_typed() {
        use TopologicalMapError as E;
        assert!(matches!(
            TopologicalMap::from_json_str("{"),
            Err(E::Json(_))
        ));
        assert!(matches!(
            TopologicalMap::from_json_str(r#"{"nodes":[],"edges":[],"segments":[],"x":1}"#),
            Err(E::Json(_))
        ));
        assert!(matches!(
            TopologicalMap::from_json_str(
                r#"{"nodes":[[0,0]],"edges":[{"from":0,"to":1}],"segments":[]}"#
            ),
            Err(E::DanglingEdge {
                edge: 0,
                node: 1,
                nodes: 1
            })
        ));
        assert!(matches!(
            TopologicalMap::from_json_str(
                r#"{"nodes":[[0,0],[1,0],[2,0],[3,0]],"edges":[{"from":0,"to":1},{"from":2,"to":3}],"segments":[[0,1]]}"#
            ),
            Err(E::DisconnectedSegment {
                segment: 0,
                position: 0
            })
        ));
        let r: Result<TopologicalMap, _> = serde_json::from_str(
            r#"{"nodes":[[0,0],[0,0]],"edges":[{"from":0,"to":1}],"segments":[]}"#,
        );
        assert!(r.unwrap_err().to_string().contains("zero length"));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn json_round_trip_is_exact(map in arb_map()) {
            let json = map.to_json_string().unwrap();
            let back = TopologicalMap::from_json_str(&json).unwrap();
            for (a, b) in map.nodes().iter().zip(back.nodes()) {
                prop_assert_eq!(a.x.to_bits(), b.x.to_bits());
                prop_assert_eq!(a.y.to_bits(), b.y.to_bits());
            }
            prop_assert_eq!(&back, &map);
            prop_assert_eq!(back.to_json_string().unwrap(), json);
        }
    }
}

/// Random valid maps: a chain of nodes split into segments, plus random chords as
/// extra one-edge segments (zero-length chords skipped).
fn arb_map() -> impl Strategy<Value = TopologicalMap> {
    (2usize..12)
        .prop_flat_map(|n| {
            (
                prop::collection::vec((-1.0e3f32..1.0e3, -1.0e3f32..1.0e3), n),
                prop::collection::vec(1usize..4, 1..6),
                prop::collection::vec((0..n, 0..n), 0..6),
            )
        })
        .prop_filter_map("degenerate map", |(pts, cuts, chords)| {
            let nodes: Vec<_> = pts.iter().map(|&(x, y)| p(x, y)).collect();
            let mut edges: Vec<[usize; 2]> = (1..nodes.len()).map(|i| [i - 1, i]).collect();
            let mut segments = Vec::new();
            let mut at = 0;
            for c in cuts.iter().cycle() {
                if at >= edges.len() {
                    break;
                }
                let end = (at + c).min(edges.len());
                segments.push((at..end).collect::<Vec<_>>());
                at = end;
            }
            for (a, b) in chords {
                if nodes[a] != nodes[b] {
                    segments.push(vec![edges.len()]);
                    edges.push([a, b]);
                }
            }
            TopologicalMap::new(nodes, edges, segments).ok()
        })
}

fn arb_map_and_locations() -> impl Strategy<Value = (TopologicalMap, Location, Location)> {
    arb_map().prop_flat_map(|m| {
        let n = m.segment_count();
        (Just(m), (0..n, 0.0f64..=1.0), (0..n, 0.0f64..=1.0))
            .prop_map(|(m, (s1, f1), (s2, f2))| (m, Location::new(s1, f1), Location::new(s2, f2)))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn advance_stays_on_map_and_is_exact_inside_a_segment(
        (map, a, _b) in arb_map_and_locations(),
        d in -3.0e3f64..3.0e3,
        seed in any::<u64>(),
    ) {
        let mut rng = StdRng::seed_from_u64(seed);
        let moved = map.advance(a, d, &mut rng).unwrap();
        prop_assert!(map.validate(moved).is_ok());
        let len = map.segment_length_m(a.segment).unwrap();
        let target = a.fraction * len + d;
        if (0.0..=len).contains(&target) {
            prop_assert_eq!(moved.segment, a.segment);
            prop_assert!((moved.fraction * len - target).abs() < 1e-9 * len.max(1.0));
        }
    }

    #[test]
    fn blocked_advance_agrees_with_advance(
        (map, a, _b) in arb_map_and_locations(),
        d in -3.0e3f64..3.0e3,
        seed in any::<u64>(),
    ) {
        let moved = map.advance(a, d, &mut StdRng::seed_from_u64(seed)).unwrap();
        let b = map.advance_blocked(a, d, &mut StdRng::seed_from_u64(seed)).unwrap();
        prop_assert_eq!(b.location, moved);
        prop_assert!(b.blocked_m >= 0.0 && b.blocked_m <= d.abs() + 1e-9);
        // Something blocked only at a segment's end.
        if b.blocked_m > 0.0 {
            prop_assert!(moved.fraction == 0.0 || moved.fraction == 1.0);
        }
    }

    #[test]
    fn edge_location_round_trips((map, a, _b) in arb_map_and_locations()) {
        let el = map.edge_location(a).unwrap();
        let back = map.location_on_segment(a.segment, el).unwrap();
        prop_assert!((back.fraction - a.fraction).abs() < 1e-9);
        let pa = map.point(a).unwrap();
        let pb = map.point(back).unwrap();
        prop_assert!((pa - pb).norm() < 1e-2);
    }

    #[test]
    fn route_is_consistent((map, a, b) in arb_map_and_locations()) {
        // Chain maps are connected, so a route always exists.
        let r = map.shortest_route(a, b).unwrap();
        let (pa, pb) = (map.point(a).unwrap(), map.point(b).unwrap());
        let straight = f64::from((pb - pa).norm());
        prop_assert!(r.length_m + 1e-3 >= straight, "{} < {}", r.length_m, straight);
        let field = map.distance_field(a).unwrap();
        let d = field.to_location(&map, b).unwrap();
        prop_assert!((d - r.length_m).abs() < 1e-6 * r.length_m.max(1.0));
        // Symmetric, and the steps chain node to node.
        let back = map.shortest_route(b, a).unwrap();
        prop_assert!((back.length_m - r.length_m).abs() < 1e-6 * r.length_m.max(1.0));
        prop_assert_eq!(r.turns.len(), r.steps.len().saturating_sub(1));
        for w in r.steps.windows(2) {
            let e0 = map.edges()[w[0].edge];
            let e1 = map.edges()[w[1].edge];
            let end0 = if w[0].forward { e0.to } else { e0.from };
            let start1 = if w[1].forward { e1.from } else { e1.to };
            prop_assert_eq!(end0, start1);
        }
        // Interior steps are whole edges; the total is bounded by their sum plus the ends.
        let interior: f64 = r.steps.iter().skip(1).take(r.steps.len().saturating_sub(2))
            .map(|s| map.edge_length_m(s.edge).unwrap()).sum();
        prop_assert!(interior <= r.length_m + 1e-6);
        for t in &r.turns {
            prop_assert!(t.angle_rad > -std::f32::consts::PI - 1e-6);
            prop_assert!(t.angle_rad <= std::f32::consts::PI + 1e-6);
        }
    }
}
