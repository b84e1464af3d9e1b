//! A Hokuyo SCIP scan (beobot-hw) as a planar laser scan for the grids (beobot-map): the one
//! call between the two crates, which stay independent of each other.
//!
//! ```text
//! let geometry = ScanGeometry::from_reply(&pp_reply)?;   // or ScanGeometry::UTM_30LX
//! let scan: beobot_map::grid::LaserScan = laser_scan(&md_scan, &geometry)?;
//! grid.integrate_scan(&scan, &robot_pose)?;
//! ```

use beobot_hw::HwError;
use beobot_hw::scip::{Range, ScanGeometry};
use beobot_map::grid::LaserScan;

/// Range written for a beam whose value is an error code. Below `min_range`, so the grid
/// ignores the beam: the codes' meaning is per model (UTM-30LX code 1 is "no object in
/// range", others are dazzle or near-object errors), and none of them says where free space
/// ends.
pub(crate) const ERROR_CODE_RANGE_M: f32 = -1.0;

/// The scan's beams with their bearings (counter-clockwise from straight ahead, radians, as
/// both crates measure them), `min_range` = DMIN and `max_range` = DMAX of the geometry.
/// A valid distance becomes its meters; a value beyond DMAX becomes `max_range`, a no-return
/// that marks free cells up to `max_range`; an error code becomes [`ERROR_CODE_RANGE_M`].
///
/// # Errors
/// [`beobot_hw::scip::Scan::readings`]' errors: a geometry that fails validation, steps
/// outside AMIN..=AMAX, a value count that does not match the request.
pub(crate) fn laser_scan(
    scan: &beobot_hw::scip::Scan,
    geometry: &ScanGeometry,
) -> Result<LaserScan, HwError> {
    let readings = scan.readings(geometry)?;
    let min_range = geometry.dmin_mm as f32 / 1000.0;
    let max_range = geometry.dmax_mm as f32 / 1000.0;
    let (ranges, angles) = readings
        .iter()
        .map(|r| {
            let range = match r.range {
                Range::Meters(m) => m,
                Range::BeyondMax(_) => max_range,
                Range::Error(_) => ERROR_CODE_RANGE_M,
            };
            (range, r.angle_rad)
        })
        .unzip();
    Ok(LaserScan {
        ranges,
        angles,
        min_range,
        max_range,
        no_return_distance: max_range,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use beobot_hw::scip::{Scan, ScanKind, ScanRequest};
    use beobot_map::grid::{FREE, OCCUPIED, OccupancyGrid, UNKNOWN};
    use nalgebra::{Isometry2, Point2};

    fn scan(distances_mm: Vec<u32>, start: u16) -> Scan {
        let end = start + distances_mm.len() as u16 - 1;
        Scan {
            kind: ScanKind::Gd,
            request: ScanRequest::steps(start, end),
            timestamp_ms: 0,
            distances_mm,
            intensities: vec![],
        }
    }

    #[test]
    fn values_become_ranges_and_bearings() {
        // UTM-30LX: step 540 straight ahead, 0.25 degrees a step, DMIN 23 mm, DMAX 60 m.
        let s = laser_scan(&scan(vec![1500, 1, 70_000], 540), &ScanGeometry::UTM_30LX).unwrap();
        assert_eq!(s.ranges, vec![1.5, ERROR_CODE_RANGE_M, 60.0]);
        assert_eq!(s.angles[0], 0.0);
        assert!((s.angles[2] - 0.5f32.to_radians()).abs() < 1e-6);
        assert_eq!(
            (s.min_range, s.max_range, s.no_return_distance),
            (0.023, 60.0, 60.0)
        );
        s.validate().unwrap();
        assert!(s.is_return(1.5) && !s.is_return(60.0) && !s.is_return(-1.0));
    }

    #[test]
    fn each_kind_of_value_marks_the_grid_as_documented() {
        // Three beams 45 degrees apart: a return at 1 m, an error code, a value beyond DMAX.
        let g = ScanGeometry {
            dmin_mm: 20,
            dmax_mm: 2000,
            ares: 8,
            amin: 0,
            amax: 7,
            afrt: 1,
        };
        let s = laser_scan(&scan(vec![1000, 5, 9000], 1), &g).unwrap();
        let mut grid = OccupancyGrid::new(60, 60, 0.1, Point2::new(-3.0, -3.0)).unwrap();
        grid.integrate_scan(&s, &Isometry2::identity()).unwrap();
        let at = |x: f32, y: f32| {
            let (c, r) = grid.cell_of(Point2::new(x, y)).unwrap();
            grid.get(c, r).unwrap()
        };
        assert_eq!(at(1.05, 0.05), OCCUPIED); // the return, straight ahead
        assert_eq!(at(0.5, 0.05), FREE);
        assert_eq!(at(0.5, 0.5), UNKNOWN); // the error-code beam at 45 degrees: ignored
        assert_eq!(at(0.05, 1.5), FREE); // beyond DMAX at 90 degrees: free out to 2 m
        assert_eq!(at(0.05, 2.5), UNKNOWN);
    }

    #[test]
    fn bad_geometry_is_an_error() {
        let mut g = ScanGeometry::UTM_30LX;
        g.afrt = 99_999;
        assert!(laser_scan(&scan(vec![1000], 540), &g).is_err());
        assert!(laser_scan(&scan(vec![1000], 2000), &ScanGeometry::UTM_30LX).is_err());
    }
}
