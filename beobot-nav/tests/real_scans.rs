//! Real-data checks: the elastic band, the DWA and the nearness diagram on 21 laser scans of
//! the Intel Research Lab log (testdata/nav/SOURCES.md), each taken as the robot saw it.

use beobot_nav::dwa::{DwaGoal, DwaParams, Velocity, arc_pose, dwa_command};
use beobot_nav::elastic_band::{ElasticBandParams, elastic_band};
use beobot_nav::footprint::Footprint;
use beobot_nav::nearness_diagram::{NearnessParams, nearness_diagram};
use nalgebra::Point2;

const LOG: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../testdata/nav/intel-flaser-every45.log"
);

/// Laser returns beyond this are "no return" (the log writes 81.83 m).
const MAX_RANGE_M: f32 = 40.0;

struct Scan {
    ranges: Vec<f32>,
    angles: Vec<f32>,
}

impl Scan {
    fn points(&self) -> Vec<Point2<f32>> {
        self.ranges
            .iter()
            .zip(&self.angles)
            .filter(|(r, _)| **r < MAX_RANGE_M)
            .map(|(r, a)| Point2::new(r * a.cos(), r * a.sin()))
            .collect()
    }
}

fn scans() -> Vec<Scan> {
    let text = std::fs::read_to_string(LOG).expect("testdata/nav log");
    text.lines()
        .map(|line| {
            let f: Vec<&str> = line.split_whitespace().collect();
            assert_eq!(f[0], "FLASER");
            let n: usize = f[1].parse().unwrap();
            let ranges: Vec<f32> = f[2..2 + n].iter().map(|v| v.parse().unwrap()).collect();
            // CARMEN: n beams over 180 deg starting at -90 deg.
            let angles = (0..n)
                .map(|i| (-90.0 + 180.0 * i as f32 / n as f32).to_radians())
                .collect();
            Scan { ranges, angles }
        })
        .collect()
}

/// The footprint's distance to the nearest laser point when centerd at `p`.
fn clearance(fp: &Footprint, obstacles: &[Point2<f32>], p: Point2<f32>) -> f32 {
    obstacles
        .iter()
        .map(|o| fp.distance_to(Point2::from(o - p)))
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn the_log_subset_has_21_scans_of_180_beams() {
    let s = scans();
    assert_eq!(s.len(), 21);
    assert!(s.iter().all(|x| x.ranges.len() == 180));
}

#[test]
fn dwa_commands_on_real_scans_are_collision_free() {
    let fp = Footprint::default();
    let params = DwaParams::default();
    let mut ok = 0;
    let mut turning = 0;
    for (k, scan) in scans().iter().enumerate() {
        let pts = scan.points();
        for goal in [0.0, 0.8, -0.8] {
            let r = dwa_command(
                Velocity::new(0.5, 0.0),
                DwaGoal::Heading(goal),
                &pts,
                &fp,
                &params,
            );
            let Ok(cmd) = r else {
                println!("scan {k} goal {goal}: {r:?}");
                continue;
            };
            ok += 1;
            turning += usize::from(cmd.velocity.w_radps != 0.0);
            // Dense re-simulation with the exact footprint.
            let local: Vec<_> = pts.iter().map(|o| cmd.arc[1].inverse() * o).collect();
            for i in 0..=400 {
                let pose = arc_pose(cmd.velocity, params.sim_time_s * i as f32 / 400.0);
                assert!(
                    local.iter().all(|o| !fp.contains_at(&pose, *o)),
                    "scan {k}: {cmd:?}"
                );
            }
        }
    }
    // Every scan of the corridor log leaves some admissible arc, for each goal.
    assert_eq!(ok, 63);
    assert!(turning >= 42, "{turning}");
}

#[test]
fn elastic_band_on_real_scans_keeps_ends_and_gains_clearance() {
    let fp = Footprint::default();
    for (k, scan) in scans().iter().enumerate() {
        let pts = scan.points();
        // A straight 3 m path towards the longest reading within +-60 deg.
        let (_, a) = scan
            .ranges
            .iter()
            .zip(&scan.angles)
            .filter(|(_, a)| a.abs() <= 60f32.to_radians())
            .map(|(r, a)| (r.min(MAX_RANGE_M), *a))
            .fold((0.0f32, 0.0f32), |b, c| if c.0 > b.0 { c } else { b });
        let path: Vec<_> = (0..=20)
            .map(|i| Point2::new(a.cos(), a.sin()) * (0.15 * i as f32))
            .collect();
        let band = elastic_band(&path, &pts, &fp, &ElasticBandParams::default()).unwrap();
        assert_eq!(band.path[0], path[0]);
        assert_eq!(band.path[20], path[20]);
        let before: f32 = path[1..20]
            .iter()
            .map(|p| clearance(&fp, &pts, *p).min(0.75))
            .sum();
        let after: f32 = band.path[1..20]
            .iter()
            .map(|p| clearance(&fp, &pts, *p).min(0.75))
            .sum();
        for (p, q) in path.iter().zip(&band.path) {
            if clearance(&fp, &pts, *p) > 0.0 {
                assert!(clearance(&fp, &pts, *q) > 0.0, "scan {k}");
            }
        }
        assert!(after >= before - 1e-4, "scan {k}: {before} -> {after}");
    }
}

#[test]
fn nearness_diagram_on_real_scans_heads_into_open_space() {
    let params = NearnessParams::default();
    let r = 0.3;
    let mut ok = 0;
    for (k, scan) in scans().iter().enumerate() {
        let res = nearness_diagram(
            &scan.ranges,
            &scan.angles,
            Point2::new(5.0, 0.0),
            r,
            &params,
        );
        let Ok(nd) = res else {
            println!("scan {k}: {res:?}");
            continue;
        };
        ok += 1;
        // The nearest reading within 5 deg of the chosen direction.
        let near = scan
            .ranges
            .iter()
            .zip(&scan.angles)
            .filter(|(_, a)| (*a - nd.direction_rad).abs() <= 5f32.to_radians())
            .map(|(r, _)| *r)
            .fold(f32::INFINITY, f32::min);
        // It never heads at an obstacle inside the security zone.
        assert!(near > 2.0 * r, "scan {k}: {nd:?}, range {near}");
    }
    assert_eq!(ok, 21);
}
