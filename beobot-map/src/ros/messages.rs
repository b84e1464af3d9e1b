//! The ROS message types a grid converts to: `nav_msgs/OccupancyGrid` and the geometry it
//! carries.

use nalgebra::Point2;

use super::{RosMapError, RosMapErrorKind};
use crate::grid::{GridError, OccupancyGrid, UNKNOWN};

/// `geometry_msgs/Point`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RosPoint {
    /// Meters.
    pub x: f64,
    /// Meters.
    pub y: f64,
    /// Meters.
    pub z: f64,
}

/// `geometry_msgs/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RosQuaternion {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
    /// w component.
    pub w: f64,
}

impl Default for RosQuaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RosPose {
    /// Position.
    pub position: RosPoint,
    /// Orientation.
    pub orientation: RosQuaternion,
}

/// `nav_msgs/MapMetaData` (without `map_load_time`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RosMapMetaData {
    /// Meters per cell.
    pub resolution: f32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Pose of cell (0, 0)'s corner in the map frame.
    pub origin: RosPose,
}

/// `nav_msgs/OccupancyGrid` (without the header): row-major cells starting at (0, 0), each
/// −1 (unknown) or an occupancy percentage 0–100.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RosOccupancyGrid {
    /// Geometry.
    pub info: RosMapMetaData,
    /// Cell values.
    pub data: Vec<i8>,
}

impl RosOccupancyGrid {
    /// The ROS form of a grid: unknown (< 0) → −1, occupancy `v` → `round(100 v)`.
    ///
    /// # Errors
    /// [`RosMapErrorKind::Grid`] (`TooLarge`) if a side exceeds `u32`.
    pub fn from_grid(grid: &OccupancyGrid) -> Result<Self, RosMapError> {
        let side = |n: usize| {
            u32::try_from(n).map_err(|_| GridError::TooLarge {
                width: grid.width(),
                height: grid.height(),
                max_cells: u32::MAX as usize,
            })
        };
        let data = grid
            .cells()
            .iter()
            .map(|&v| {
                if v < 0.0 {
                    -1
                } else {
                    (v.min(1.0) * 100.0).round() as i8
                }
            })
            .collect();
        Ok(Self {
            info: RosMapMetaData {
                resolution: grid.resolution(),
                width: side(grid.width())?,
                height: side(grid.height())?,
                origin: RosPose {
                    position: RosPoint {
                        x: f64::from(grid.origin().x),
                        y: f64::from(grid.origin().y),
                        z: 0.0,
                    },
                    orientation: RosQuaternion::default(),
                },
            },
            data,
        })
    }

    /// The grid: −1 → unknown, `p` in 0–100 → `p / 100`.
    ///
    /// # Errors
    /// [`RosMapErrorKind::BadCell`] for another value, `Rotated` for an origin turned about
    /// z (or tilted), and `Grid` for a size or geometry the grid refuses (wrong cell count
    /// included).
    pub fn to_grid(&self) -> Result<OccupancyGrid, RosMapError> {
        let q = self.info.origin.orientation;
        if q.x != 0.0 || q.y != 0.0 || q.z != 0.0 {
            let yaw = 2.0 * q.z.atan2(q.w);
            return Err(RosMapErrorKind::Rotated(yaw).into());
        }
        let cells = self
            .data
            .iter()
            .enumerate()
            .map(|(index, &value)| match value {
                -1 => Ok(UNKNOWN),
                0..=100 => Ok(f32::from(value) / 100.0),
                _ => Err(RosMapErrorKind::BadCell { index, value }),
            })
            .collect::<Result<Vec<f32>, _>>()?;
        let p = self.info.origin.position;
        Ok(OccupancyGrid::from_cells(
            self.info.width as usize,
            self.info.height as usize,
            self.info.resolution,
            Point2::new(p.x as f32, p.y as f32),
            cells,
        )?)
    }
}
