//! The no-path fallback of dissertation 5.2.2.3: when A* finds no path (usually a dead end
//! with the goal behind a wall), drive straight ahead until within two robot lengths of the
//! wall in front; if already that close, the robot is truly stuck and spins 360° to explore.

use beobot_map::grid::OCCUPIED;
use beobot_map::local_grid::LocalGrid;

use crate::NavError;
use crate::error::check_range;
use crate::footprint::MAX_HALF_EXTENT_M;

/// What to do when no path exists.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Fallback {
    /// Drive straight ahead; `free_meters` is the free distance before stopping two robot
    /// lengths short of the obstacle in front.
    Straight {
        /// Meters that may be driven.
        free_meters: f32,
    },
    /// Truly stuck: spin in place 360° (5.2.2.3).
    Spin,
}

/// Chooses the 5.2.2.3 fallback from the discrete local map: the free distance straight ahead
/// is measured along the robot's lane (`robot_width_m` wide) up to the first occupied cell (or
/// the map edge) and the robot keeps two `robot_length_m` from it. Time is linear in the
/// cells of the lane.
///
/// # Errors
/// [`NavError::InvalidParameter`] unless both sizes lie in `[0, 2 MAX_HALF_EXTENT_M]`
/// ([`MAX_HALF_EXTENT_M`]; NaN fails).
///
/// ```
/// use beobot_map::grid::OCCUPIED;
/// use beobot_map::local_grid::{LocalGrid, LocalGridParams};
/// use beobot_nav::fallback::{straight_ahead, Fallback};
/// let mut g = LocalGrid::new(&LocalGridParams::default())?;
/// for c in 0..64 { g.discrete_mut().set(c, 28, OCCUPIED); } // wall 3 m ahead (20 rows)
/// match straight_ahead(&g, 0.6, 0.6)? {
///     // 19 free rows = 2.85 m, minus 2 x 0.6 m.
///     Fallback::Straight { free_meters } => assert!((free_meters - 1.65).abs() < 1e-5),
///     Fallback::Spin => unreachable!(),
/// }
/// assert_eq!(straight_ahead(&g, 0.6, 1.5)?, Fallback::Spin);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn straight_ahead(
    grid: &LocalGrid,
    robot_width_m: f32,
    robot_length_m: f32,
) -> Result<Fallback, NavError> {
    const REASON: &str = "must lie in [0, 2 MAX_HALF_EXTENT_M] (200 m)";
    let max = 2.0 * MAX_HALF_EXTENT_M;
    check_range("robot_width_m", robot_width_m, 0.0, max, REASON)?;
    check_range("robot_length_m", robot_length_m, 0.0, max, REASON)?;
    let (rc, rr) = grid.robot_cell();
    let res = grid.resolution();
    // Saturating float-to-int cast: a lane wider than the map is the whole map.
    let half = ((robot_width_m / 2.0) / res).ceil() as usize;
    let c0 = rc.saturating_sub(half);
    let c1 = rc.saturating_add(half).min(grid.width().saturating_sub(1));
    let mut free_rows = 0usize;
    for row in (0..rr).rev() {
        let blocked = (c0..=c1).any(|c| grid.discrete().get(c, row).is_some_and(|v| v >= OCCUPIED));
        if blocked {
            break;
        }
        free_rows += 1;
    }
    let free = free_rows as f32 * res - 2.0 * robot_length_m;
    Ok(if free > 0.0 {
        Fallback::Straight { free_meters: free }
    } else {
        Fallback::Spin
    })
}
