//! The camera mode: the rendered view read by the beobot-vision Hough road recognizer gives
//! the true road heading and lateral offset with the conventions' signs, the renderer takes
//! any pose without panicking, and one short route is driven to its goal by the camera.

use beobot_map::topological::TopologicalMap;
use beobot_sim::builtin;
use beobot_sim::camera::{RenderParams, render_view, road_observation};
use beobot_sim::episode::{EpisodeConfig, run_episode};
use beobot_sim::world::{Corridor, Crowd, CrowdLevel, RouteSpec, World};
use beobot_vision::road::{RoadEstimator, RoadMethod};
use nalgebra::{Isometry2, Point2};
use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;

/// A straight road 80 m east, 6 m wide between two building faces, no crowd.
fn corridor() -> World {
    let map = TopologicalMap::new(
        vec![Point2::new(0.0, 0.0), Point2::new(80.0, 0.0)],
        vec![[0, 1]],
        vec![vec![0]],
    )
    .unwrap();
    let none = CrowdLevel {
        density_per_m: 0.0,
        speed_mps: 1.4,
    };
    World {
        name: "corridor".into(),
        map,
        corridors: vec![Corridor {
            edge: 0,
            width_m: 6.0,
            open: false,
        }],
        walls: vec![
            vec![Point2::new(-3.0, -3.0), Point2::new(83.0, -3.0)],
            vec![Point2::new(-3.0, 3.0), Point2::new(83.0, 3.0)],
        ],
        obstacles: vec![],
        landmarks: vec![],
        gist_confusion: None,
        crowd: Crowd {
            low: none,
            high: none,
        },
        routes: vec![RouteSpec {
            name: "east".into(),
            nodes: vec![0, 1],
        }],
    }
}

/// The recognizer's median (heading °, navigator lateral m) over four frames of one tracker
/// while the robot drives 0.3 m along the road at offset `y` and yaw `yaw`, as in an
/// episode; every frame must give both. (Later frames of one tracker lose a boundary that
/// leaves through the image side; the episode test covers long sequences.)
fn observe(world: &World, y: f32, yaw: f32) -> (f32, f32) {
    let p = RenderParams::default();
    let camera = p.camera().unwrap();
    let mut est = RoadEstimator::new(RoadMethod::Hough, camera).unwrap();
    let mut rng = StdRng::seed_from_u64(7);
    let (mut headings, mut laterals) = (Vec::new(), Vec::new());
    for k in 0..4 {
        let pose = Isometry2::new([9.0 + 0.1 * k as f32, y].into(), yaw);
        let frame = render_view(world, &pose, &[], &p, &mut rng).unwrap();
        let e = est.step(&frame).unwrap();
        if let Some(obs) = road_observation(&e, &camera, p.forward_m) {
            let h = e.heading_deg.unwrap();
            assert!((obs.heading_rad.to_degrees() - h).abs() < 1e-4);
            headings.push(h);
            laterals.push(obs.lateral_m);
        }
    }
    assert!(
        headings.len() == 4,
        "offset {y} m, yaw {yaw} rad: {} of 4 frames with a road",
        headings.len()
    );
    let median = |v: &mut Vec<f32>| {
        v.sort_by(f32::total_cmp);
        v[v.len() / 2]
    };
    (median(&mut headings), median(&mut laterals))
}

#[test]
fn a_corridor_seen_head_on_gives_the_true_heading_and_offset() {
    let w = corridor();
    let (h, lat) = observe(&w, 0.0, 0.0);
    assert!(h.abs() < 1.5, "heading {h}°");
    assert!(lat.abs() < 0.15, "lateral {lat} m");
}

#[test]
fn yawing_the_robot_moves_the_road_heading_the_other_way() {
    let w = corridor();
    // Robot turned left by 6°: the road heads 6° to its right, a negative heading.
    for yaw_deg in [6.0f32, -6.0] {
        let (h, lat) = observe(&w, 0.0, yaw_deg.to_radians());
        assert!(
            (h + yaw_deg).abs() < 1.5,
            "robot yawed {yaw_deg}°: road heading {h}°"
        );
        // The offset is carried back from the look-ahead row to the robot: still centered.
        assert!(lat.abs() < 0.25, "robot yawed {yaw_deg}°: lateral {lat} m");
    }
}

#[test]
fn shifting_the_robot_gives_an_offset_of_the_right_sign() {
    let w = corridor();
    // Left of the center line is a positive offset.
    for y in [0.8f32, -0.8] {
        let (h, lat) = observe(&w, y, 0.0);
        assert!(h.abs() < 1.5, "shifted {y} m: heading {h}°");
        assert!((lat - y).abs() < 0.2, "shifted {y} m: lateral {lat} m");
    }
    // Shifted and yawed at once.
    let (_, lat) = observe(&w, 0.6, 4f32.to_radians());
    assert!(
        (lat - 0.6).abs() < 0.25,
        "shifted 0.6 m, yawed 4°: lateral {lat} m"
    );
}

#[test]
fn a_frame_is_a_function_of_the_seed() {
    let w = builtin::short_world();
    let pose = Isometry2::new([4.0, 0.3].into(), 0.05);
    let peds = [Point2::new(9.0, 0.5), Point2::new(14.0, -1.0)];
    let p = RenderParams::default();
    let a = render_view(&w, &pose, &peds, &p, &mut StdRng::seed_from_u64(3)).unwrap();
    let b = render_view(&w, &pose, &peds, &p, &mut StdRng::seed_from_u64(3)).unwrap();
    let c = render_view(&w, &pose, &peds, &p, &mut StdRng::seed_from_u64(4)).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(a.dimensions(), (320, 240));
    // A pedestrian in front covers the road: the view with one differs from the view without.
    let d = render_view(&w, &pose, &[], &p, &mut StdRng::seed_from_u64(3)).unwrap();
    assert_ne!(a, d);
}

#[test]
fn bad_parameters_and_poses_are_errors() {
    let w = builtin::short_world();
    let mut rng = StdRng::seed_from_u64(0);
    let pose = Isometry2::new([1.0, 0.0].into(), 0.0);
    for p in [
        RenderParams {
            width: 0,
            ..RenderParams::default()
        },
        RenderParams {
            hfov_deg: f32::NAN,
            ..RenderParams::default()
        },
        RenderParams {
            height_m: -1.0,
            ..RenderParams::default()
        },
        RenderParams {
            max_range_m: f32::INFINITY,
            ..RenderParams::default()
        },
    ] {
        assert!(render_view(&w, &pose, &[], &p, &mut rng).is_err(), "{p:?}");
    }
    let nan = Isometry2::new([f32::NAN, 0.0].into(), 0.0);
    assert!(render_view(&w, &nan, &[], &RenderParams::default(), &mut rng).is_err());
}

#[test]
fn the_camera_drives_the_short_route_to_its_goal() {
    let world = builtin::short_world();
    let mut cfg = EpisodeConfig::new("short", 0, "low");
    cfg.camera = Some(RenderParams::default());
    // The navigator's defaults, as with the abstract road sensor.
    let ep = run_episode(&world, &cfg).unwrap();
    let s = &ep.summary;
    assert!(s.reached, "{s:?}");
    assert_eq!(s.collisions, 0, "{s:?}");
    assert!(s.interventions <= 1, "{s:?}");
    assert!(s.lateral_median_m.unwrap() <= 0.5, "{s:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn the_renderer_takes_any_pose(
        x in -1e4f32..1e4,
        y in -1e4f32..1e4,
        yaw in -10.0f32..10.0,
        near in prop::bool::ANY,
        peds in prop::collection::vec((-40.0f32..40.0, -40.0f32..40.0), 0..20),
        seed in 0u64..1000,
    ) {
        let w = builtin::short_world();
        // Half the cases on the route, where there is something to draw.
        let (x, y) = if near { (x * 3e-3, y * 3e-3) } else { (x, y) };
        let peds: Vec<Point2<f32>> = peds.iter().map(|&(a, b)| Point2::new(a, b)).collect();
        let p = RenderParams { width: 80, height: 60, ..RenderParams::default() };
        let img = render_view(&w, &Isometry2::new([x, y].into(), yaw), &peds, &p,
            &mut StdRng::seed_from_u64(seed)).unwrap();
        prop_assert_eq!(img.dimensions(), (80, 60));
    }
}
