//! Real data: an occupancy grid built from the Intel Research Lab CARMEN log (poses already
//! corrected), checked on hand-picked wall and corridor cells.

use std::io::BufReader;

use beobot_map::carmen::{CarmenReader, CarmenRecord};
use beobot_map::grid::{FREE, LaserScan, OCCUPIED, OccupancyGrid};
use nalgebra::{Isometry2, Point2};

const LOG: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../testdata/laser/intel-corrected.log.gz"
);

/// `(pose, scan)` of every FLASER line, by the library's CARMEN reader.
fn read_scans() -> Vec<(Isometry2<f32>, LaserScan)> {
    let file = std::fs::File::open(LOG).expect("fixture");
    let mut reader = CarmenReader::new(BufReader::new(flate2::read::GzDecoder::new(file)));
    let scans: Vec<_> = reader
        .by_ref()
        .filter_map(|r| match r.expect("well-formed log") {
            // 81.83 m = no return; no-return beams are traced 10 m as free.
            CarmenRecord::Laser(l) => Some((
                l.laser_pose.isometry(),
                l.to_scan(0.03, 50.0).unwrap().with_no_return_distance(10.0),
            )),
            _ => None,
        })
        .collect();
    assert_eq!(reader.stats().malformed, 0);
    scans
}

/// Integrates every scan and merges the observations by vote: a cell is occupied when at
/// least a quarter of the beams that observed it ended there (walls seen at grazing angles are
/// also crossed by beams), free when observed otherwise, unknown when never observed.
fn build_grid() -> OccupancyGrid {
    let scans = read_scans();
    assert_eq!(scans.len(), 910);
    let mut grid = OccupancyGrid::new(320, 340, 0.1, Point2::new(-14.0, -27.0)).unwrap();
    let mut hits = vec![0u32; grid.cells().len()];
    let mut passes = vec![0u32; grid.cells().len()];
    for (pose, scan) in &scans {
        grid.visit_scan(scan, pose, |i, v| {
            if v == OCCUPIED {
                hits[i] += 1;
            } else {
                passes[i] += 1;
            }
        })
        .unwrap();
    }
    for (i, c) in grid.cells_mut().iter_mut().enumerate() {
        let (h, p) = (hits[i], passes[i]);
        if h > 0 && 4 * h >= h + p {
            *c = OCCUPIED;
        } else if h + p > 0 {
            *c = FREE;
        }
    }
    grid
}

#[test]
fn intel_lab_walls_are_occupied_and_corridors_free() {
    let grid = build_grid();
    if std::env::var_os("BEOBOT_DUMP_GRID").is_some() {
        let mut pgm = format!("P2\n{} {}\n255\n", grid.width(), grid.height());
        for row in (0..grid.height()).rev() {
            for col in 0..grid.width() {
                let v = grid.get(col, row).unwrap();
                let g = if v < 0.0 {
                    128
                } else {
                    (255.0 * (1.0 - v)) as u8
                };
                pgm.push_str(&format!("{g} "));
            }
            pgm.push('\n');
        }
        std::fs::write("/tmp/intel_grid.pgm", pgm).unwrap();
    }
    // Hand-picked from a rendering of this grid (0.1 m cells, origin (-14, -27) m): runs of
    // wall cells on four walls of the building, and blocks of corridor.
    let walls: Vec<(usize, usize)> = (95..=105)
        .map(|c| (c, 39)) // south outer wall
        .chain((134..=139).map(|r| (41, r))) // west outer wall
        .chain((144..=150).map(|r| (261, r))) // curved east wall of the central hall
        .chain((145..=150).map(|c| (c, 324))) // north wall
        .collect();
    for &(c, r) in &walls {
        assert_eq!(grid.get(c, r), Some(OCCUPIED), "wall cell ({c}, {r})");
    }
    let corridors = [
        ((55, 134), (65, 141)),
        ((97, 42), (105, 52)),
        ((145, 319), (152, 323)),
    ];
    for ((c0, r0), (c1, r1)) in corridors {
        for r in r0..=r1 {
            for c in c0..=c1 {
                assert_eq!(grid.get(c, r), Some(FREE), "corridor cell ({c}, {r})");
            }
        }
    }
    // Wall cell in meters: the center of (41, 137) is x = -14 + 4.15, y = -27 + 13.75.
    assert_eq!(grid.cell_of(Point2::new(-9.85, -13.25)), Some((41, 137)));
}
