//! Unit tests and properties of the occupancy grid and ray tracer.

mod unit {
    use super::super::*;

    #[test]
    fn rejects_bad_sizes() {
        assert_eq!(
            OccupancyGrid::new(0, 3, 1.0, Point2::origin()),
            Err(GridError::ZeroSize {
                width: 0,
                height: 3
            })
        );
        assert_eq!(
            OccupancyGrid::new(2, 2, 0.0, Point2::origin()),
            Err(GridError::BadResolution(0.0))
        );
        assert!(matches!(
            OccupancyGrid::new(2, 2, f32::NAN, Point2::origin()),
            Err(GridError::BadResolution(_))
        ));
        assert!(matches!(
            OccupancyGrid::from_cells(2, 2, 1.0, Point2::origin(), vec![0.0; 3]),
            Err(GridError::CellCount {
                expected: 4,
                actual: 3
            })
        ));
    }

    #[test]
    fn cell_meter_round_trip() {
        let g = OccupancyGrid::new(8, 6, 0.25, Point2::new(1.0, 2.0)).unwrap();
        for row in 0..6 {
            for col in 0..8 {
                let c = g.cell_center(col, row);
                assert_eq!(g.cell_of(c), Some((col as usize, row as usize)));
            }
        }
        assert_eq!(g.cell_center(0, 0), Point2::new(1.125, 2.125));
    }

    #[test]
    fn diagonal_ray_marks_hand_worked_cells() {
        // From the center of (0,0) to the center of (3,3): a perfect diagonal passes through
        // corners; with ties broken toward y the walk is (0,0) (0,1) (1,1) (1,2) (2,2) (2,3) (3,3).
        let mut g = OccupancyGrid::new(5, 5, 1.0, Point2::origin()).unwrap();
        let mut cells = g.cells.clone();
        trace_ray(
            5,
            5,
            Point2::new(0.5, 0.5),
            Point2::new(3.5, 3.5),
            true,
            &mut |i, v| cells[i] = v,
        );
        g.cells = cells;
        let marked: Vec<(usize, usize, f32)> = (0..5)
            .flat_map(|r| (0..5).map(move |c| (c, r)))
            .filter_map(|(c, r)| {
                let v = g.get(c, r).unwrap();
                (v != UNKNOWN).then_some((c, r, v))
            })
            .collect();
        assert_eq!(
            marked,
            vec![
                (0, 0, FREE),
                (0, 1, FREE),
                (1, 1, FREE),
                (1, 2, FREE),
                (2, 2, FREE),
                (2, 3, FREE),
                (3, 3, OCCUPIED)
            ]
        );
    }

    #[test]
    fn ray_from_outside_enters_and_no_return_marks_only_free() {
        let mut g = OccupancyGrid::new(4, 1, 1.0, Point2::origin()).unwrap();
        // Sensor 2 m left of the grid looking right, no return (max range 4.5 m: ends at 2.5).
        let scan = LaserScan::evenly_spaced(vec![f32::INFINITY], 0.0, 0.0, 0.0, 4.5);
        g.integrate_scan(&scan, &Isometry2::translation(-2.0, 0.5))
            .unwrap();
        assert_eq!(g.cells(), &[FREE, FREE, FREE, UNKNOWN]);
    }

    #[test]
    fn short_readings_are_ignored_and_nan_pose_is_an_error() {
        let mut g = OccupancyGrid::new(4, 1, 1.0, Point2::origin()).unwrap();
        let scan = LaserScan::evenly_spaced(vec![0.01], 0.0, 0.0, 0.03, 5.0);
        g.integrate_scan(&scan, &Isometry2::translation(0.5, 0.5))
            .unwrap();
        assert!(g.cells().iter().all(|&v| v == UNKNOWN));
        assert_eq!(
            g.integrate_scan(&scan, &Isometry2::translation(f32::NAN, 0.5)),
            Err(GridError::NonFinite("sensor pose"))
        );
        let bad = LaserScan {
            ranges: vec![1.0],
            angles: vec![],
            min_range: 0.0,
            max_range: 1.0,
            no_return_distance: 1.0,
        };
        assert!(matches!(
            g.integrate_scan(&bad, &Isometry2::identity()),
            Err(GridError::ScanLength { .. })
        ));
    }
}

mod proptests {
    use super::super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn the_floor_helpers_agree_with_floor_on_every_float(
            bits in any::<u32>(),
            n in prop_oneof![0usize..100, (1usize << 24) - 2..(1usize << 24) + 3, any::<usize>()],
        ) {
            let v = f32::from_bits(bits);
            prop_assert_eq!(floor_i64(v), v.floor() as i64);
            let f = v.floor();
            let old = (f >= 0.0 && (f as usize) < n).then_some(f as usize);
            prop_assert_eq!(cell_index(v, n), old);
        }

        #[test]
        fn ray_marks_end_cell_and_never_panics(
            w in 1usize..20, h in 1usize..20,
            fx in -30.0f32..30.0, fy in -30.0f32..30.0,
            tx in -30.0f32..30.0, ty in -30.0f32..30.0,
        ) {
            let mut cells = vec![UNKNOWN; w * h];
            trace_ray(w, h, Point2::new(fx, fy), Point2::new(tx, ty), true, &mut |i, v| cells[i] = v);
            let (ex, ey) = (tx.floor() as i64, ty.floor() as i64);
            let end_inside = ex >= 0 && ey >= 0 && (ex as usize) < w && (ey as usize) < h;
            let occupied = cells.iter().filter(|&&v| v == OCCUPIED).count();
            prop_assert_eq!(occupied, usize::from(end_inside));
            if end_inside {
                prop_assert_eq!(cells[ey as usize * w + ex as usize], OCCUPIED);
            }
        }

        #[test]
        fn scan_integration_never_panics(
            ranges in proptest::collection::vec(prop_oneof![Just(f32::NAN), Just(f32::INFINITY), -1.0f32..40.0], 0..50),
            x in -5.0f32..15.0, y in -5.0f32..15.0, th in -7.0f32..7.0,
        ) {
            let mut g = OccupancyGrid::new(12, 9, 0.5, Point2::origin()).unwrap();
            let n = ranges.len();
            let scan = LaserScan::evenly_spaced(ranges, -1.5, 3.0 / n.max(1) as f32, 0.03, 30.0);
            g.integrate_scan(&scan, &Isometry2::new(nalgebra::Vector2::new(x, y), th)).unwrap();
            prop_assert!(g.cells().iter().all(|&v| v == UNKNOWN || v == FREE || v == OCCUPIED));
        }
    }
}

mod floor_helpers {
    use super::super::*;

    #[test]
    fn the_floor_helpers_at_their_edges() {
        for v in [
            0.0f32,
            -0.0,
            -0.5,
            0.5,
            -1.0,
            1.0 - f32::EPSILON / 2.0,
            -1e-45,
            16_777_215.0,
            16_777_216.0,
            16_777_218.0,
            3.999_999_8,
            1e30,
            -1e30,
            9.223_372e18,
            -9.223_372e18,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MAX,
            f32::MIN,
        ] {
            assert_eq!(floor_i64(v), v.floor() as i64, "{v}");
            for n in [0, 1, 4, 1 << 24, (1 << 24) + 1, usize::MAX] {
                let f = v.floor();
                let old = (f >= 0.0 && (f as usize) < n).then_some(f as usize);
                assert_eq!(cell_index(v, n), old, "{v} {n}");
            }
        }
    }
}
