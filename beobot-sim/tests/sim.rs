//! beobot-sim: world files, geometry properties, one short route driven to its goal,
//! determinism across thread counts, and a reduced nearness-diagram test.

use beobot_map::topological::TopologicalMap;
use beobot_nav::dwa::Velocity;
use beobot_sim::builtin;
use beobot_sim::episode::{
    EpisodeConfig, RobotStepper, StepOutcome, WorldStepper, move_body, run_episode,
};
use beobot_sim::geometry::Scene;
use beobot_sim::world::{Corridor, Crowd, CrowdLevel, Obstacle, RouteSpec, World};
use beobot_sim::{SimError, run_episodes};
use nalgebra::{Isometry2, Point2, Vector2};
use proptest::prelude::*;

fn level(d: f32) -> CrowdLevel {
    CrowdLevel {
        density_per_m: d,
        speed_mps: 1.4,
    }
}

/// A chain of `lens.len()` edges turning by `turns` (degrees), one segment per edge.
fn chain_world(lens: &[f32], turns: &[f32], width: f32, obstacles: Vec<Obstacle>) -> World {
    let mut nodes = vec![Point2::new(0.0f32, 0.0)];
    let mut heading = 0.0f32;
    for (i, l) in lens.iter().enumerate() {
        heading += turns.get(i).copied().unwrap_or(0.0).to_radians();
        let last = *nodes.last().unwrap();
        nodes.push(last + Vector2::new(heading.cos(), heading.sin()) * *l);
    }
    let n = lens.len();
    let edges: Vec<[usize; 2]> = (0..n).map(|i| [i, i + 1]).collect();
    let segments: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
    let map = TopologicalMap::new(nodes.clone(), edges, segments).unwrap();
    World {
        name: "chain".into(),
        map,
        corridors: (0..n)
            .map(|edge| Corridor {
                edge,
                width_m: width,
                open: edge % 2 == 1,
            })
            .collect(),
        walls: vec![
            nodes
                .iter()
                .map(|p| p + Vector2::new(0.0, width / 2.0))
                .collect(),
        ],
        obstacles,
        landmarks: nodes.clone(),
        gist_confusion: None,
        crowd: Crowd {
            low: level(0.1),
            high: level(0.5),
        },
        routes: vec![RouteSpec {
            name: "all".into(),
            nodes: (0..=n).collect(),
        }],
    }
}

#[test]
fn world_errors_name_the_field() {
    let mut w = builtin::short_world();
    w.corridors[1].width_m = 0.0;
    let err = World::from_json_str(&w.to_json_string().unwrap()).unwrap_err();
    assert!(err.to_string().contains("corridors[1].width_m"), "{err}");

    let mut w = builtin::short_world();
    w.routes[0].nodes = vec![0, 2];
    let err = w.validate().unwrap_err();
    assert!(err.to_string().contains("routes[0].nodes"), "{err}");

    let mut w = builtin::short_world();
    w.obstacles.push(Obstacle::Circle {
        center: Point2::new(f32::NAN, 0.0),
        radius_m: 1.0,
    });
    let n = w.obstacles.len() - 1;
    assert!(
        w.validate()
            .unwrap_err()
            .to_string()
            .contains(&format!("obstacles[{n}].center"))
    );

    let mut w = builtin::short_world();
    w.crowd.high.density_per_m = -1.0;
    assert!(
        w.validate()
            .unwrap_err()
            .to_string()
            .contains("crowd.high.density_per_m")
    );

    // Malformed JSON and unknown fields come from serde with their position.
    assert!(matches!(
        World::from_json_str("{\"name\": 3}"),
        Err(SimError::Json(_))
    ));
    let text = builtin::short_world().to_json_string().unwrap();
    let extra = text.replacen("{", "{\"color\": 1,", 1);
    assert!(
        World::from_json_str(&extra)
            .unwrap_err()
            .to_string()
            .contains("color")
    );
    // An unknown route lists the known ones.
    let w = builtin::short_world();
    let err = w.route("nowhere").unwrap_err().to_string();
    assert!(err.contains("short"), "{err}");
}

#[test]
fn the_readme_world_loads() {
    let readme = include_str!("../README.md");
    let start = readme.find("```json").expect("README has a JSON example") + 7;
    let end = start + readme[start..].find("```").unwrap();
    let w = World::from_json_str(&readme[start..end]).unwrap();
    assert_eq!(w.routes[0].name, "corner");
    let ep = run_episode(&w, &EpisodeConfig::new("corner", 3, "low")).unwrap();
    assert!(ep.summary.reached, "{:?}", ep.summary);
}

#[test]
fn laser_reads_the_first_surface_of_a_box() {
    // A unit box centerd 5 m ahead: the beam straight at it stops at its face, 4.5 m.
    let scene = Scene::from_parts(
        &[],
        &[Obstacle::Box {
            center: Point2::new(5.0, 0.0),
            half_extents_m: [0.5, 0.5],
            angle_rad: 0.0,
        }],
    );
    let d = scene.cast(Point2::origin(), 0.0, 30.0).unwrap();
    assert!((d - 4.5).abs() < 1e-4, "{d}");
    assert!(scene.cast(Point2::origin(), 1.0, 30.0).is_none());
    // A pedestrian in front of it is seen first.
    let r = scene.scan(
        &Isometry2::identity(),
        &[0.0],
        30.0,
        &[Point2::new(2.0, 0.0)],
    );
    assert!((r[0] - 1.75).abs() < 1e-4, "{r:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn a_world_round_trips_through_json(
        lens in prop::collection::vec(5.0f32..200.0, 1..6),
        turns in prop::collection::vec(-170.0f32..170.0, 6),
        width in 1.0f32..20.0,
        r in 0.1f32..3.0,
        hx in 0.1f32..3.0,
        angle in -3.0f32..3.0,
    ) {
        let obstacles = vec![
            Obstacle::Circle { center: Point2::new(1.0, 2.0), radius_m: r },
            Obstacle::Box { center: Point2::new(-3.0, 1.5), half_extents_m: [hx, r], angle_rad: angle },
        ];
        let w = chain_world(&lens, &turns, width, obstacles);
        w.validate().unwrap();
        let back = World::from_json_str(&w.to_json_string().unwrap()).unwrap();
        prop_assert_eq!(back, w);
    }

    #[test]
    fn the_laser_never_reads_beyond_the_first_surface(
        x in -5.0f32..35.0, y in -2.5f32..22.0, a in -3.2f32..3.2,
    ) {
        let w = builtin::short_world();
        let scene = Scene::new(&w);
        let o = Point2::new(x, y);
        if let Some(d) = scene.cast(o, a, 30.0) {
            let dir = Vector2::new(a.cos(), a.sin());
            // Nothing is crossed before the reading; the reading lies on a surface.
            prop_assert!((0.0..=30.0).contains(&d));
            if d > 0.02 {
                prop_assert!(scene.cast(o, a, d - 0.01).is_none());
                prop_assert!(!scene.crosses_wall(o, o + dir * (d - 0.01)));
            }
            prop_assert!(scene.cast(o, a, d + 0.01).is_some());
        } else {
            prop_assert!(!scene.crosses_wall(o, o + Vector2::new(a.cos(), a.sin()) * 30.0));
        }
    }

    #[test]
    fn the_scene_near_the_robot_casts_as_the_whole_scene(
        cx in 0.0f32..300.0, cy in -10.0f32..110.0,
        off in 0.0f32..3.0, off_dir in -3.2f32..3.2,
        peds in prop::collection::vec((-20.0f32..20.0, -20.0f32..20.0), 0..12),
        heading in -3.2f32..3.2,
    ) {
        // The library world; a scan from within 3 m of the cut-out's center with 30 m
        // beams sees the same surfaces in the cut-out of radius 33 m as in the whole
        // scene, pedestrians included (`Scene::near`'s contract). The offset is drawn in a
        // disc: a square of side 6 m reaches 4.2 m out, where a surface 30 m away can lie
        // outside the cut-out.
        let w = builtin::world("library").unwrap();
        let scene = Scene::new(&w);
        let center = Point2::new(cx, cy);
        let near = scene.near(center, 33.0);
        let o = center + Vector2::new(off_dir.cos(), off_dir.sin()) * off;
        let peds: Vec<Point2<f32>> = peds.iter().map(|(x, y)| o + Vector2::new(*x, *y)).collect();
        let angles = beobot_sim::sensors::SensorParams::default().laser_angles();
        let pose = Isometry2::new(o.coords, heading);
        let whole = scene.scan(&pose, &angles, 30.0, &peds);
        let part = near.scan(&pose, &angles, 30.0, &peds);
        // Beams in descending order take the plain loop over every beam for pedestrians,
        // which the binary-searched windows must agree with.
        let reversed: Vec<f32> = angles.iter().rev().copied().collect();
        let mut plain = scene.scan(&pose, &reversed, 30.0, &peds);
        plain.reverse();
        for ((a, b), c) in whole.iter().zip(&part).zip(&plain) {
            prop_assert!(a == b || (a - b).abs() < 1e-4, "{a} vs {b}");
            prop_assert!(a == c || (a - c).abs() < 1e-4, "{a} vs {c}");
        }
    }

    #[test]
    fn the_robot_never_passes_through_a_wall(
        x in 1.0f32..28.0, h in -3.2f32..3.2,
        cmds in prop::collection::vec((-0.5f32..3.0, -3.0f32..3.0), 1..80),
    ) {
        let w = builtin::short_world();
        let scene = Scene::new(&w);
        let mut pose = Isometry2::new(Vector2::new(x, 0.0), h);
        for (v, om) in cmds {
            let before = Point2::from(pose.translation.vector);
            let (next, _) = move_body(&scene, &pose, Velocity::new(v, om), 0.1, &[]);
            let after = Point2::from(next.translation.vector);
            prop_assert!(!scene.crosses_wall(before, after));
            prop_assert!(scene
                .footprint_contact(&next, beobot_sim::episode::BODY_HALF_EXTENTS_M, &[])
                .is_none() || next == pose);
            pose = next;
        }
    }
}

#[test]
fn drives_the_short_route_to_its_goal() {
    let w = builtin::short_world();
    for seed in [1, 2] {
        let ep = run_episode(&w, &EpisodeConfig::new("short", seed, "low")).unwrap();
        let s = &ep.summary;
        assert!(s.reached, "{s:?}");
        assert_eq!(s.collisions, 0, "{s:?}");
        assert!(s.interventions <= 1, "{s:?}");
        assert!(s.loc_error_median_m.unwrap() <= 0.5, "{s:?}");
        assert!(s.lateral_median_m.unwrap() <= 0.3, "{s:?}");
        assert!(s.distance_m > 45.0 && s.distance_m < 80.0, "{s:?}");
    }
}

/// A planner outside the episode drives by velocity alone (`apply_velocity`): given the
/// navigator's own velocities it drives the very trajectory the navigator's full commands do,
/// and the world, not the planner, decides the arrival.
#[test]
fn a_velocity_command_drives_as_the_navigators_full_command() {
    let w = builtin::short_world();
    let mut config = EpisodeConfig::new("short", 1, "low");
    config.record_steps = true;
    let full = run_episode(&w, &config).unwrap();
    assert!(full.summary.reached, "{:?}", full.summary);
    let mut sim = WorldStepper::new(&w, &config).unwrap();
    let mut robot = RobotStepper::new(&w, &config).unwrap();
    let mut outcome = StepOutcome::Running;
    while let Some(frame) = sim.sense().unwrap() {
        let truth = sim.ground_truth().unwrap();
        assert!(truth.lateral_m.abs() < 3.0 && (0.0..=1.0).contains(&truth.location.fraction));
        let localization = robot.localize(&frame).unwrap();
        let road = sim.observe_road(&localization).unwrap();
        let command = robot.navigate(&frame, &localization, &road).unwrap();
        outcome = sim.apply_velocity(command.nav.velocity).unwrap();
        if outcome == StepOutcome::Arrived {
            break;
        }
    }
    assert_eq!(outcome, StepOutcome::Arrived);
    assert!(!sim.steps().is_empty() && sim.steps().iter().all(|r| r.mode == "External"));
    let by_velocity = sim.finish();
    assert!(by_velocity.summary.reached, "{:?}", by_velocity.summary);
    let n = by_velocity.trajectory.len();
    assert!(
        n + 20 >= full.trajectory.len(),
        "{n} of {}",
        full.trajectory.len()
    );
    assert_eq!(by_velocity.trajectory[..], full.trajectory[..n]);
}

/// A velocity command is checked: a non-finite one is an error, one beyond the motors' top
/// speed drives at it; without a localization the step has no estimate.
#[test]
fn velocity_commands_are_checked_and_capped() {
    let w = builtin::short_world();
    let mut c = EpisodeConfig::new("short", 3, "low");
    c.record_steps = true;
    let mut sim = WorldStepper::new(&w, &c).unwrap();
    sim.sense().unwrap().unwrap();
    sim.observe_road_unlocalized().unwrap();
    let err = sim
        .apply_velocity(Velocity::new(f32::NAN, 0.0))
        .unwrap_err();
    assert!(
        matches!(
            err,
            SimError::InvalidParameter {
                name: "cmd_vel",
                ..
            }
        ),
        "{err}"
    );
    for _ in 0..40 {
        sim.apply_velocity(Velocity::new(50.0, 0.0)).unwrap();
        sim.sense().unwrap().unwrap();
        sim.observe_road_unlocalized().unwrap();
    }
    let top = sim
        .steps()
        .iter()
        .map(|r| r.velocity[0])
        .fold(0.0f32, f32::max);
    assert!(top > 0.8 && top < 1.0, "{top}");
    assert!(sim.steps().iter().all(|r| r.loc_error_m.is_nan()));
    sim.apply_velocity(Velocity::default()).unwrap();
    assert_eq!(sim.finish().summary.loc_error_median_m, None);
}

#[test]
fn the_same_seed_gives_the_same_trajectory_on_any_thread_count() {
    let w = builtin::short_world();
    let configs: Vec<EpisodeConfig> = (5..7)
        .map(|s| {
            let mut c = EpisodeConfig::new("short", s, "high");
            c.max_time_s = Some(30.0);
            c
        })
        .collect();
    let alone: Vec<_> = configs
        .iter()
        .map(|c| run_episode(&w, c).unwrap().trajectory)
        .collect();
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let eps = pool.install(|| run_episodes(&w, &configs)).unwrap();
        for (e, a) in eps.iter().zip(&alone) {
            assert_eq!(&e.trajectory, a);
        }
    }
    assert_ne!(alone[0], alone[1]);
}

#[test]
fn nearness_diagram_passes_a_gap_and_comes_back() {
    for (k, v) in [(0, 0.3), (3, 1.03), (5, 2.5)] {
        let r = beobot_sim::nd_test::run(k, v).unwrap();
        assert!(r.success && r.collisions == 0, "{r:?}");
    }
    assert!(beobot_sim::nd_test::run(9, 1.0).is_err());
}

#[test]
fn the_grid_tracer_agrees_with_parry_within_a_cell() {
    let w = builtin::short_world();
    let scene = Scene::new(&w);
    let tracer = beobot_sim::geometry::GridTracer::new(
        &w,
        Point2::new(-10.0, -10.0),
        Point2::new(50.0, 40.0),
        0.05,
    );
    let o = Point2::new(12.0, 0.3);
    for k in 0..360 {
        let a = (k as f32).to_radians();
        match (scene.cast(o, a, 30.0), tracer.cast(o, a, 30.0)) {
            // Within a cell, stretched at grazing incidence (cell / sin of the angle): 2 % of
            // the range covers incidences down to about 10 degrees here.
            (Some(p), Some(g)) => assert!((p - g).abs() <= 0.08 + 0.02 * p, "{k}: {p} vs {g}"),
            (None, None) => {}
            (p, g) => {
                // One may graze a surface the other misses only within a cell of a wall's
                // end (the raster overhangs it) or at the very end of the range.
                let d = p.or(g).unwrap();
                let hit = o + Vector2::new(a.cos(), a.sin()) * d;
                let near_end = scene
                    .wall_segments()
                    .iter()
                    .flatten()
                    .any(|e| (e - hit).norm() <= 0.1);
                assert!(d > 29.9 || near_end, "{k}: {p:?} vs {g:?}");
            }
        }
    }
}
