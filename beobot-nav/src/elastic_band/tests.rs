use super::*;
use proptest::prelude::*;

fn p(x: f32, y: f32) -> Point2<f32> {
    Point2::new(x, y)
}

#[test]
fn attraction_only_one_round_matches_eq_5_10_and_5_12() {
    let path = [p(0.0, 0.0), p(1.0, 0.3), p(2.0, 0.0)];
    let params = ElasticBandParams::default().with_iterations(1);
    let band = elastic_band(&path, &[], &Footprint::default(), &params).unwrap();
    // A = (1, 0) - (1, 0.3) = (0, -0.3); P' = P + 0.2 * A / 3.
    assert!((band.path[1].x - 1.0).abs() < 1e-6);
    assert!((band.path[1].y - 0.28).abs() < 1e-6);
    assert_eq!(band.rejected_moves, 0);
}

#[test]
fn repulsion_two_rounds_match_eq_5_11_and_decaying_weight() {
    // Straight path, a 0.1 m square robot, one obstacle 0.5 m left of the middle point.
    let path = [p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0)];
    let fp = Footprint::square(0.1).unwrap();
    let obstacles = [p(1.0, 0.5)];
    // Round 0: |C| = 0.45 m = 3 cells, |R| = (5 - 3) / 3 cells = 0.1 m pointing at -y;
    // A = 0, W_0 = 0.2: y = -0.2 * 2/3 * 0.1 = -0.0133333.
    let one = elastic_band(
        &path,
        &obstacles,
        &fp,
        &ElasticBandParams::default().with_iterations(1),
    )
    .unwrap();
    assert!((one.path[1].y + 0.013_333_3).abs() < 1e-6, "{:?}", one.path);
    // With t_max = 2, round 0 has W = 0.2 and round 1 has W = 0.1:
    // A = (0, 0.0133333); |C| = 0.4633333 m = 3.088889 cells,
    // |R| = (5 - 3.088889) / 3.088889 = 0.618705 cells = 0.0928058 m;
    // y = -0.0133333 + 0.1 * (0.0133333 / 3 - 2/3 * 0.0928058) = -0.0190759.
    let two = elastic_band(
        &path,
        &obstacles,
        &fp,
        &ElasticBandParams::default().with_iterations(2),
    )
    .unwrap();
    assert!((two.path[1].y + 0.019_075_9).abs() < 1e-6, "{:?}", two.path);
    assert_eq!(two.path[1].x, 1.0);
}

#[test]
fn repulsion_vanishes_beyond_m_cells_and_is_capped() {
    let path = [p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0)];
    let fp = Footprint::square(0.1).unwrap();
    let params = ElasticBandParams::default().with_iterations(1);
    // 0.05 + 0.76 m: more than 5 cells (0.75 m) from the square: no force at all.
    let far = elastic_band(&path, &[p(1.0, 0.81)], &fp, &params).unwrap();
    assert_eq!(far.path[1], p(1.0, 0.0));
    // |C| = 0.15 m = 1 cell gives (5-1)/1 = 4 cells, capped at 2 cells = 0.3 m:
    // y = -0.2 * 2/3 * 0.3 = -0.04.
    let near = elastic_band(&path, &[p(1.0, 0.2)], &fp, &params).unwrap();
    assert!((near.path[1].y + 0.04).abs() < 1e-6, "{:?}", near.path);
}

#[test]
fn obstacle_inside_square_pushes_center_away_with_cap() {
    let path = [p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0)];
    let fp = Footprint::square(0.6).unwrap();
    let params = ElasticBandParams::default().with_iterations(1);
    // Obstacle at (1, 0.1) is inside the square: R = 2 cells = 0.3 m along -y, but the point
    // was already in collision so the move is allowed: y = -0.04.
    let band = elastic_band(&path, &[p(1.0, 0.1)], &fp, &params).unwrap();
    assert!((band.path[1].y + 0.04).abs() < 1e-6);
    assert_eq!(band.rejected_moves, 0);
}

#[test]
fn a_move_into_an_obstacle_is_refused() {
    // The kinked middle point is pulled down by 0.2 * 0.6 / 3 = 0.04 m; an obstacle just below
    // the square's lower edge would end up inside, so the point must stay.
    let path = [p(0.0, 0.0), p(1.0, 0.6), p(2.0, 0.0)];
    let fp = Footprint::square(0.2).unwrap();
    let params = ElasticBandParams {
        repulsion_share: 0.0,
        ..ElasticBandParams::default().with_iterations(1)
    };
    let band = elastic_band(&path, &[p(1.0, 0.48)], &fp, &params).unwrap();
    assert_eq!(band.path[1], p(1.0, 0.6));
    assert_eq!(band.rejected_moves, 1);
}

#[test]
fn short_paths_and_zero_iterations_come_back_unchanged() {
    let fp = Footprint::default();
    let params = ElasticBandParams::default();
    let two = [p(0.0, 0.0), p(1.0, 1.0)];
    assert_eq!(
        elastic_band(&two, &[p(0.5, 0.5)], &fp, &params)
            .unwrap()
            .path,
        two
    );
    let three = [p(0.0, 0.0), p(1.0, 1.0), p(2.0, 0.0)];
    let zero = ElasticBandParams::default().with_iterations(0);
    assert_eq!(elastic_band(&three, &[], &fp, &zero).unwrap().path, three);
}

#[test]
fn bad_input_is_a_typed_error() {
    let fp = Footprint::default();
    let params = ElasticBandParams::default();
    assert_eq!(
        elastic_band(&[], &[], &fp, &params),
        Err(NavError::EmptyInput { what: "path" })
    );
    assert_eq!(
        elastic_band(&[p(0.0, 0.0), p(f32::NAN, 1.0)], &[], &fp, &params),
        Err(NavError::NonFinite {
            what: "path",
            index: 1
        })
    );
    assert_eq!(
        elastic_band(
            &[p(0.0, 0.0)],
            &[p(1.0, 1.0), p(0.0, f32::INFINITY)],
            &fp,
            &params
        ),
        Err(NavError::NonFinite {
            what: "obstacles",
            index: 1
        })
    );
    let bad = ElasticBandParams {
        cell_size_m: 0.0,
        ..params
    };
    assert!(matches!(
        elastic_band(&[p(0.0, 0.0)], &[], &fp, &bad),
        Err(NavError::InvalidParameter {
            name: "cell_size_m",
            ..
        })
    ));
}

#[test]
fn buckets_find_the_same_closest_point_as_brute_force() {
    // A wide scatter forces buckets larger than asked for (MAX_PER_AXIS clamp).
    let pts: Vec<_> = (0..400)
        .map(|i| {
            let a = i as f32 * 0.731;
            p(a.sin() * 40.0 * (i % 7) as f32 / 7.0, a.cos() * 30.0)
        })
        .collect();
    let fp = Footprint::rectangle(0.6, 0.4).unwrap();
    let idx = Buckets::new(&pts, p(-41.0, -31.0), p(41.0, 31.0), 0.15);
    for q in [p(0.0, 0.0), p(10.0, -5.0), p(-39.0, 29.5), p(100.0, 0.0)] {
        let brute = pts
            .iter()
            .map(|o| fp.distance_to(Point2::from(o - q)))
            .fold(f32::INFINITY, f32::min);
        // Within the reach (0.75 m beyond the footprint) the buckets must see the true
        // closest point; beyond it they may see nothing.
        if brute <= 0.75 {
            let (c, _) = idx.closest(&fp, q, 0.75).unwrap();
            assert!((c.norm() - brute).abs() < 1e-5);
        }
        assert_eq!(idx.any_inside(&fp, q), brute == 0.0);
    }
}

/// The band computed without any index: every query scans every laser point.
fn reference_band(
    path: &[Point2<f32>],
    obstacles: &[Point2<f32>],
    fp: &Footprint,
    params: &ElasticBandParams,
) -> Vec<Point2<f32>> {
    let inside = |q: Point2<f32>| obstacles.iter().any(|o| fp.contains(Point2::from(o - q)));
    let mut cur = path.to_vec();
    if cur.len() < 3 {
        return cur;
    }
    let mut colliding: Vec<bool> = cur.iter().map(|q| inside(*q)).collect();
    for t in 0..params.iterations {
        let w = params.initial_weight * (1.0 - t as f32 / params.iterations as f32);
        let mut next = cur.clone();
        for k in 1..cur.len() - 1 {
            let q = cur[k];
            let a = (cur[k + 1].coords + cur[k - 1].coords) / 2.0 - q.coords;
            let mut r = Vector2::zeros();
            let best = obstacles
                .iter()
                .map(|o| (fp.offset_to(Point2::from(o - q)), *o))
                .min_by(|x, y| {
                    let kx = (x.0.norm_squared(), (x.1 - q).norm_squared());
                    let ky = (y.0.norm_squared(), (y.1 - q).norm_squared());
                    kx.partial_cmp(&ky).unwrap()
                });
            if let Some((off, o)) = best {
                let d = off.norm() / params.cell_size_m;
                if d <= 0.0 {
                    let away = q - o;
                    if away.norm() > 0.0 {
                        r = away / away.norm() * params.max_repulsion_cells;
                    }
                } else if d <= params.influence_cells {
                    let m = ((params.influence_cells - d) / d).min(params.max_repulsion_cells);
                    r = -off / off.norm() * m;
                }
            }
            let cand = q + w
                * (params.attraction_share * a + params.repulsion_share * r * params.cell_size_m);
            let hits = inside(cand);
            if !hits || colliding[k] {
                next[k] = cand;
                colliding[k] = hits;
            }
        }
        cur = next;
    }
    cur
}

fn arb_point(r: f32) -> impl Strategy<Value = Point2<f32>> {
    (-r..r, -r..r).prop_map(|(x, y)| Point2::new(x, y))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn keeps_end_points_and_never_moves_a_free_point_into_an_obstacle(
        path in prop::collection::vec(arb_point(4.0), 1..40),
        obstacles in prop::collection::vec(arb_point(4.5), 0..120),
        side in 0.1f32..0.8,
    ) {
        let fp = Footprint::square(side).unwrap();
        let band = elastic_band(&path, &obstacles, &fp, &ElasticBandParams::default()).unwrap();
        prop_assert_eq!(band.path.len(), path.len());
        prop_assert_eq!(band.path[0], path[0]);
        prop_assert_eq!(band.path[path.len() - 1], path[path.len() - 1]);
        for (before, after) in path.iter().zip(&band.path) {
            let was_free = obstacles.iter().all(|o| !fp.contains(Point2::from(o - before)));
            if was_free {
                prop_assert!(
                    obstacles.iter().all(|o| !fp.contains(Point2::from(o - after))),
                    "{:?} -> {:?}", before, after
                );
            }
            prop_assert!(after.x.is_finite() && after.y.is_finite());
        }
    }

    #[test]
    fn matches_the_unindexed_reference(
        path in prop::collection::vec(arb_point(3.0), 3..30),
        obstacles in prop::collection::vec(arb_point(6.0), 0..150),
        side in 0.1f32..0.8,
    ) {
        let fp = Footprint::square(side).unwrap();
        let params = ElasticBandParams::default();
        let band = elastic_band(&path, &obstacles, &fp, &params).unwrap();
        let reference = reference_band(&path, &obstacles, &fp, &params);
        for (a, b) in band.path.iter().zip(&reference) {
            prop_assert!((a - b).norm() < 1e-4, "{:?} vs {:?}", a, b);
        }
    }

    #[test]
    fn any_non_finite_coordinate_is_an_error_not_a_panic(
        path in prop::collection::vec(arb_point(4.0), 1..10),
        at in 0usize..10,
        bad in prop::sample::select(vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY]),
    ) {
        let mut path = path;
        let at = at % path.len();
        path[at].y = bad;
        let r = elastic_band(&path, &[], &Footprint::default(), &ElasticBandParams::default());
        prop_assert_eq!(r, Err(NavError::NonFinite { what: "path", index: at }));
    }
}
