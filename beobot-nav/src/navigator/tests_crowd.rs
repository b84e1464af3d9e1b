//! The crowd behaviors: people are waited for and backed off from, a still dead end is
//! spun out of, and an approaching pedestrian is never touched.
use super::*;
use crate::dwa::DwaParams;
use nalgebra::Point2;

/// One 40 m segment east.
fn line_map() -> TopologicalMap {
    TopologicalMap::new(
        vec![Point2::new(0.0, 0.0), Point2::new(40.0, 0.0)],
        vec![[0, 1]],
        vec![vec![0]],
    )
    .unwrap()
}

/// The world of these tests: walls at `y = ±half_width`, an optional end wall at `x = end`
/// and pedestrians (circles of 0.25 m).
struct Scene {
    half_width: f32,
    end: Option<f32>,
    people: Vec<Point2<f32>>,
}

const PERSON_M: f32 = 0.25;

impl Scene {
    /// The UTM-30LX's 1081 beams over 270° from the robot at `(x, y, heading)`.
    fn scan(&self, x: f32, y: f32, heading: f32) -> LaserScan {
        let n = 1081;
        let step = 0.25f32.to_radians();
        let first = -135f32.to_radians();
        let ranges = (0..n)
            .map(|i| {
                let a = heading + first + step * i as f32;
                let (c, s) = (a.cos(), a.sin());
                let mut best = 30.0f32;
                if s > 1e-6 {
                    best = best.min((self.half_width - y) / s);
                } else if s < -1e-6 {
                    best = best.min((-self.half_width - y) / s);
                }
                if let Some(e) = self.end
                    && c > 1e-6
                {
                    best = best.min((e - x) / c);
                }
                for p in &self.people {
                    let (dx, dy) = (p.x - x, p.y - y);
                    let along = dx * c + dy * s;
                    let off2 = dx * dx + dy * dy - along * along;
                    if along > 0.0 && off2 < PERSON_M * PERSON_M {
                        best = best.min(along - (PERSON_M * PERSON_M - off2).sqrt());
                    }
                }
                if best >= 30.0 { f32::INFINITY } else { best }
            })
            .collect();
        LaserScan::evenly_spaced(ranges, first, step, 0.03, 30.0)
    }
}

fn nav_input(t: f64, x: f32, heading: f32, v: Velocity, dt: f32, scan: &LaserScan) -> NavInput<'_> {
    NavInput {
        time_s: t,
        pose: PoseEstimate {
            segment: 0,
            fraction: f64::from(x / 40.0).clamp(0.0, 1.0),
            heading_rad: heading,
        },
        road: Some(RoadObservation {
            heading_rad: -heading,
            lateral_m: 0.0,
        }),
        scan,
        odometry: Odometry {
            velocity: v,
            travelled_m: v.v_mps * dt,
            turned_rad: v.w_radps * dt,
        },
        since_match_s: None,
    }
}

fn params() -> NavigatorParams {
    NavigatorParams {
        lateral_target: LateralTarget::Offset(0.0),
        ..NavigatorParams::default()
    }
}

/// Distance between a person's circle and the robot's 0.6 m square at `(x, y, heading)`
/// (negative: overlap).
fn gap_to_body(p: Point2<f32>, x: f32, y: f32, heading: f32) -> f32 {
    let (c, s) = (heading.cos(), heading.sin());
    let (dx, dy) = (p.x - x, p.y - y);
    let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
    let ex = (lx.abs() - 0.3).max(0.0);
    let ey = (ly.abs() - 0.3).max(0.0);
    ex.hypot(ey) - PERSON_M
}

/// Drives the robot in closed loop through `scene` for `steps` 10 Hz steps from `(x, 0, 0)`:
/// the motor model (the commanded velocity reached within the acceleration limits), and
/// the pedestrian, who walks west at 1.4 m/s, never steps aside, but, like people and the
/// simulator's crowd, stops short of the robot (5 cm plus half a second of its speed from
/// the circle it sweeps turning). `leave_at` removes the pedestrian. Returns the modes and
/// the smallest gap between the pedestrian and the body.
fn drive(
    scene: &mut Scene,
    x0: f32,
    steps: u32,
    leave_at: Option<u32>,
) -> (Vec<(NavMode, Velocity)>, f32) {
    let p = params();
    let dwa: DwaParams = p.plan.dwa;
    let caps = p.caps;
    let mut nav = Navigator::new(&line_map(), &[0], p).unwrap();
    let (mut x, mut y, mut heading) = (x0, 0.0f32, 0.0f32);
    let mut vel = Velocity::default();
    let mut min_gap = f32::INFINITY;
    let mut modes = Vec::new();
    let dt = 0.1f32;
    for k in 0..steps {
        if leave_at == Some(k) {
            scene.people.clear();
        }
        let t = f64::from(k) * 0.1;
        let reach = 0.3f32.hypot(0.3) + PERSON_M + 0.05 + 0.5 * vel.v_mps.abs();
        for ped in &mut scene.people {
            let next = Point2::new(ped.x - 1.4 * dt, ped.y);
            if (next - Point2::new(x, y)).norm() >= reach {
                *ped = next;
            }
        }
        let scan = scene.scan(x, y, heading);
        let out = nav.step(&nav_input(t, x, heading, vel, dt, &scan)).unwrap();
        modes.push((out.mode, out.velocity));
        let target = crate::robot::motor_to_velocity(out.motor, &caps);
        let dv = dwa.accel_mps2 * dt;
        let dw = dwa.yaw_accel_radps2 * dt;
        vel = Velocity::new(
            vel.v_mps + (target.v_mps - vel.v_mps).clamp(-dv, dv),
            vel.w_radps + (target.w_radps - vel.w_radps).clamp(-dw, dw),
        );
        let mid = heading + vel.w_radps * dt / 2.0;
        x += vel.v_mps * dt * mid.cos();
        y += vel.v_mps * dt * mid.sin();
        heading += vel.w_radps * dt;
        for ped in &scene.people {
            let gap = gap_to_body(*ped, x, y, heading);
            min_gap = min_gap.min(gap);
            assert!(
                gap > 0.0,
                "contact at step {k}: robot ({x}, {y}) person {ped:?}"
            );
        }
    }
    (modes, min_gap)
}

#[test]
fn a_person_stopping_ahead_is_waited_for_and_the_robot_goes_on_when_they_leave() {
    // A 1.6 m wide passage: a person in its middle leaves no room to pass. They walk
    // towards the robot, stop in front of it and stand there for 3 s (less than the
    // people memory: a blocker still for longer is taken for a dead end), then step away.
    let mut scene = Scene {
        half_width: 0.8,
        end: None,
        people: vec![Point2::new(9.0, 0.0)],
    };
    let (modes, min_gap) = drive(&mut scene, 2.0, 90, Some(65));
    assert!(min_gap > 0.05, "{min_gap}");
    let standing = &modes[35..65];
    assert!(
        standing
            .iter()
            .all(|(m, v)| matches!(m, NavMode::Waiting | NavMode::BackingOff)
                && v.v_mps <= 0.0
                && v.w_radps == 0.0),
        "{standing:?}"
    );
    assert!(standing.iter().any(|(m, _)| *m == NavMode::Waiting));
    // Once the person has gone the robot drives on within a second.
    assert!(
        modes[65..75]
            .iter()
            .any(|(m, v)| *m == NavMode::Following && v.v_mps > 0.0),
        "{:?}",
        &modes[65..75]
    );
}

#[test]
fn a_still_dead_end_is_spun_out_of() {
    let mut nav = Navigator::new(&line_map(), &[0], params()).unwrap();
    // The passage ends 0.58 m ahead of the robot's center; nothing moves.
    let scene = Scene {
        half_width: 0.8,
        end: Some(0.58),
        people: Vec::new(),
    };
    let scan = scene.scan(0.0, 0.0, 0.0);
    let still = Velocity::default();
    let mut spun_at = None;
    for k in 0..40 {
        let t = f64::from(k) * 0.1;
        let out = nav
            .step(&nav_input(t, 5.0, 0.0, still, 0.1, &scan))
            .unwrap();
        assert_ne!(out.mode, NavMode::Waiting, "nothing moved: no people");
        if out.mode == NavMode::Spinning(SpinReason::DeadEnd) {
            spun_at = Some(t);
            break;
        }
    }
    let t = spun_at.expect("spins");
    assert!((1.9..=2.2).contains(&t), "{t}");
}

#[test]
fn an_approaching_pedestrian_is_never_touched() {
    // The robot drives east at the motor model's limits towards a pedestrian who does not
    // yield; it stops short and waits. It does not back off: the lane behind it lies in
    // the 270° laser's blind sector.
    let mut scene = Scene {
        half_width: 0.8,
        end: None,
        people: vec![Point2::new(12.0, 0.05)],
    };
    let (modes, min_gap) = drive(&mut scene, 2.0, 150, None);
    assert!(min_gap > 0.05, "{min_gap}");
    assert!(
        modes[..30]
            .iter()
            .any(|(m, v)| *m == NavMode::Following && v.v_mps > 0.5)
    );
    assert!(
        modes.iter().any(|(m, _)| *m == NavMode::Waiting),
        "{modes:?}"
    );
    assert!(
        modes
            .iter()
            .all(|(m, v)| *m != NavMode::BackingOff && v.v_mps >= 0.0),
        "{modes:?}"
    );
}

#[test]
fn the_dwa_turns_no_faster_than_the_motor_commands_drive() {
    let p = NavigatorParams::default();
    let full = crate::robot::motor_to_velocity(
        MotorCommand {
            translation: 0.0,
            rotation: 1.0,
        },
        &p.caps,
    );
    assert!(p.plan.dwa.max_yaw_rate_radps <= full.w_radps.abs() + 1e-6);
    assert!((p.plan.dwa.max_yaw_rate_radps - 0.98).abs() < 0.01);
}

#[test]
fn the_no_match_spin_waits_while_people_are_about() {
    let mut nav = Navigator::new(&line_map(), &[0], params()).unwrap();
    let mut scene = Scene {
        half_width: 3.0,
        end: None,
        people: vec![Point2::new(2.0, 1.0)],
    };
    let still = Velocity::default();
    for k in 0..10 {
        scene.people[0].x -= 0.14;
        let scan = scene.scan(0.0, 0.0, 0.0);
        let mut i = nav_input(f64::from(k) * 0.1, 5.0, 0.0, still, 0.1, &scan);
        // A match a moment ago, then none for longer than the 5 s.
        i.since_match_s = Some(if k < 3 { 1.0 } else { 6.0 });
        let out = nav.step(&i).unwrap();
        assert!(!matches!(out.mode, NavMode::Spinning(_)), "step {k}");
    }
    // Nobody about for longer than the memory: the spin comes.
    scene.people.clear();
    let scan = scene.scan(0.0, 0.0, 0.0);
    let mut spun = false;
    for k in 10..60 {
        let mut i = nav_input(f64::from(k) * 0.1, 5.0, 0.0, still, 0.1, &scan);
        i.since_match_s = Some(6.0);
        spun |= nav.step(&i).unwrap().mode == NavMode::Spinning(SpinReason::NoMatch);
    }
    assert!(spun);
}

#[test]
fn a_pedestrian_in_the_blind_sector_behind_is_never_backed_into() {
    // A person stands close in front (they moved there: people), another stands 0.75 m
    // behind the robot's center, in the 90° the UTM-30LX does not see. The local grid
    // remembers the rear as free from before; the robot must not back off into it.
    let mut nav = Navigator::new(&line_map(), &[0], params()).unwrap();
    let mut scene = Scene {
        half_width: 0.8,
        end: None,
        people: vec![Point2::new(1.6, 0.0)],
    };
    let still = Velocity::default();
    for k in 0..60 {
        if k < 8 {
            scene.people[0].x -= 0.1;
        }
        let scan = scene.scan(5.0, 0.0, 0.0);
        // The person behind is invisible to the 270° scan: it is not drawn at all.
        let mut s = Scene {
            half_width: 0.8,
            end: None,
            people: scene
                .people
                .iter()
                .map(|p| p + nalgebra::Vector2::new(5.0, 0.0))
                .collect(),
        };
        s.people.push(Point2::new(5.0 - 0.75, 0.0));
        let seen = s.scan(5.0, 0.0, 0.0);
        assert_eq!(seen.ranges.len(), scan.ranges.len());
        let out = nav
            .step(&nav_input(f64::from(k) * 0.1, 5.0, 0.0, still, 0.1, &seen))
            .unwrap();
        assert!(out.velocity.v_mps >= 0.0, "step {k}: {:?}", out.mode);
        assert_ne!(out.mode, NavMode::BackingOff, "step {k}");
    }
}

#[test]
fn a_robot_with_a_full_circle_scanner_backs_off_into_a_rear_it_sees_free() {
    // The same stand-off with a 360° scan (0.25° beams all round) and nothing behind: the
    // rear is seen free, and the robot backs off from the person close in front.
    let mut nav = Navigator::new(&line_map(), &[0], params()).unwrap();
    let mut person = Point2::new(6.6, 0.0);
    let still = Velocity::default();
    let mut backed = false;
    for k in 0..40 {
        if k < 8 {
            person.x -= 0.1;
        }
        let step = 0.25f32.to_radians();
        let ranges: Vec<f32> = (0..1440)
            .map(|i| {
                let a = -std::f32::consts::PI + step * i as f32;
                let (c, s) = (a.cos(), a.sin());
                let mut best = if s.abs() > 1e-6 { 0.8 / s.abs() } else { 30.0 };
                let (dx, dy) = (person.x - 5.0, person.y);
                let along = dx * c + dy * s;
                let off2 = dx * dx + dy * dy - along * along;
                if along > 0.0 && off2 < PERSON_M * PERSON_M {
                    best = best.min(along - (PERSON_M * PERSON_M - off2).sqrt());
                }
                if best >= 30.0 { f32::INFINITY } else { best }
            })
            .collect();
        let scan = LaserScan::evenly_spaced(ranges, -std::f32::consts::PI, step, 0.03, 30.0);
        let out = nav
            .step(&nav_input(f64::from(k) * 0.1, 5.0, 0.0, still, 0.1, &scan))
            .unwrap();
        backed |= out.mode == NavMode::BackingOff && out.velocity.v_mps < 0.0;
    }
    assert!(backed, "a rear seen free is backed into");
}

#[test]
fn walls_seen_while_rotating_in_place_are_not_people() {
    // A corridor end: the robot turns in place at 1 rad/s by a wall 1.2 m ahead and the
    // side walls, which the beams hit at grazing angles; nothing moves, so nothing may be
    // taken for people, and the still blockage is met with the dead-end measures.
    let mut nav = Navigator::new(&line_map(), &[0], params()).unwrap();
    let scene = Scene {
        half_width: 1.0,
        end: Some(6.2),
        people: Vec::new(),
    };
    let w = 0.98f32;
    let mut heading = 0.0f32;
    for k in 0..60 {
        let scan = scene.scan(5.0, 0.0, heading);
        let v = Velocity::new(0.0, if k == 0 { 0.0 } else { w });
        nav.people.update(
            f64::from(k) * 0.1,
            &scan,
            nav_input(0.0, 5.0, heading, v, 0.1, &scan).odometry,
            &nav.params,
        );
        assert!(
            !nav.people.recent(f64::from(k) * 0.1, 0.0),
            "step {k}: heading {heading}: a wall read as people"
        );
        heading += w * 0.1;
    }
}
