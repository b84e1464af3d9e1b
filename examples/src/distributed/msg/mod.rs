//! The messages the nodes exchange, their key expressions and their wire encoding.
//!
//! **Key expressions** (`<robot>` is `--robot`, `beobot` by default):
//!
//! | key | message | from → to |
//! |---|---|---|
//! | `beobot/<robot>/camera/frame` | [`Image`] (sensor_msgs/Image, `rgb8`) | camera → frontend, road |
//! | `beobot/<robot>/scan` | [`LaserScan`] (sensor_msgs/LaserScan) | sim / laser → navigator |
//! | `beobot/<robot>/odometry` | [`WheelOdometry`] (wheel distances + IMU yaw) | sim / motor board → localizer |
//! | `beobot/<robot>/gist` | [`Gist`] (the 544-value gist vector) | frontend → localizer |
//! | `beobot/<robot>/landmarks` | [`Landmarks`] (salient-region feature vectors) | frontend → localizer |
//! | `beobot/<robot>/landmarks/shard/<k>` | query [`ShardQuery`] → reply [`ShardReply`] | localizer → landmark workers |
//! | `beobot/<robot>/road` | [`Road`] (road heading, lateral offset, VP) | road → navigator |
//! | `beobot/<robot>/pose` | [`LocPose`] (segment, fraction and geometry_msgs/Pose2D) | localizer → navigator |
//! | `beobot/<robot>/grid` | [`OccupancyGrid`] (nav_msgs/OccupancyGrid) | navigator → viewers |
//! | `beobot/<robot>/path` | [`Path`] (nav_msgs/Path) | navigator → viewers |
//! | `beobot/<robot>/cmd_vel` | [`Twist`] (geometry_msgs/Twist) | navigator → motor |
//! | `beobot/<robot>/sim/frame` | [`SimFrame`] (beobot-sim's sensor frame of one step) | sim → localizer, navigator |
//! | `beobot/<robot>/sim/pose` | [`SimPose`] (the localization of a frame) | localizer → sim, navigator |
//! | `beobot/<robot>/sim/road` | [`SimRoad`] (the road observation of a frame) | sim → navigator |
//! | `beobot/<robot>/sim/cmd` | [`SimCommand`] (the navigator's whole output for a frame) | navigator → sim |
//!
//! | `beobot/<robot>/saliency/frame` | [`SalFrame`] (a frame for the saliency workers) | saliency master → saliency workers |
//! | `beobot/<robot>/saliency/part` | [`SalPart`] (conspicuity maps of a worker's sub-channels) | saliency workers → saliency master |
//!
//! The `sim/…` keys carry the lockstep loop between the `sim` node and the robot nodes
//! (beobot-sim's `WorldStepper` and `RobotStepper`): exact values, step-numbered, so the loop
//! over the bus is the in-process episode. A `sim` node publishes the same readings on
//! `scan`, `odometry` and `road` too, and the robot nodes their answers on `pose` and
//! `cmd_vel`, for the nodes and viewers that speak the ROS-shaped messages.
//!
//! Scan, grid, path, pose and velocity carry the fields of their ROS 2 counterparts, with
//! the same names and units, so a bridge to ROS is a renaming.
//!
//! **Encoding**: an 8-byte envelope — the magic `BEOB`, the wire version
//! ([`WIRE_VERSION`], little-endian `u16`), the message kind (one byte, [`Kind`]) and a zero
//! byte — then the message in postcard (a compact serde binary format: varint integers,
//! length-prefixed sequences, little-endian floats). A node refuses a payload of another
//! version or kind with an error naming both, so nodes built from different beobot versions
//! fail clearly instead of misreading each other. The version changes whenever any message
//! changes shape.

use serde::{Deserialize, Serialize, de::DeserializeOwned};

/// Version of the message set; see the module docs.
pub(crate) const WIRE_VERSION: u16 = 3;
/// First four bytes of every payload.
pub(crate) const MAGIC: &[u8; 4] = b"BEOB";
/// Length of the envelope before the postcard body.
pub(crate) const ENVELOPE_LEN: usize = 8;
/// Largest payload a node decodes (a 4096 × 4096 RGB frame is 48 MiB).
pub(crate) const MAX_PAYLOAD: usize = 64 << 20;

/// Which message a payload holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Kind {
    Image = 1,
    LaserScan = 2,
    WheelOdometry = 3,
    Gist = 4,
    Landmarks = 5,
    ShardQuery = 6,
    ShardReply = 7,
    Road = 8,
    LocPose = 9,
    OccupancyGrid = 10,
    Path = 11,
    Twist = 12,
    SimFrame = 13,
    SimPose = 14,
    SimRoad = 15,
    SimCommand = 16,
    SalFrame = 17,
    SalPart = 18,
}

/// A message type with its kind byte and key suffix.
pub(crate) trait Message: Serialize + DeserializeOwned {
    /// Kind byte in the envelope.
    const KIND: Kind;
    /// Key after `beobot/<robot>/` (the shard queries add `/<k>`).
    const TOPIC: &'static str;
}

/// The full key of a topic for a robot.
pub(crate) fn key(robot: &str, topic: &str) -> String {
    format!("beobot/{robot}/{topic}")
}

/// The key of landmark shard `k`.
pub(crate) fn shard_key(robot: &str, k: usize) -> String {
    format!("beobot/{robot}/landmarks/shard/{k}")
}

/// Why a payload was refused.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum WireError {
    /// Shorter than the envelope or not starting with the magic.
    NotBeobot,
    /// Another wire version.
    Version { got: u16, expected: u16 },
    /// Another message kind than the key carries.
    Kind { got: u8, expected: u8 },
    /// Larger than [`MAX_PAYLOAD`].
    TooLarge(usize),
    /// The body does not decode as the message.
    Body(String),
}

impl std::fmt::Display for WireError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NotBeobot => write!(f, "not a beobot message (no BEOB envelope)"),
            Self::Version { got, expected } => write!(
                f,
                "message of wire version {got}, but this node speaks version {expected}: \
                 the nodes were built from different beobot versions"
            ),
            Self::Kind { got, expected } => {
                write!(
                    f,
                    "message of kind {got} where kind {expected} was expected"
                )
            }
            Self::TooLarge(n) => write!(f, "message of {n} bytes exceeds {MAX_PAYLOAD}"),
            Self::Body(e) => write!(f, "malformed message body: {e}"),
        }
    }
}

impl std::error::Error for WireError {}

/// Envelope + postcard body.
pub(crate) fn encode<M: Message>(m: &M) -> Result<Vec<u8>, WireError> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&WIRE_VERSION.to_le_bytes());
    out.push(M::KIND as u8);
    out.push(0);
    postcard::to_extend(m, out).map_err(|e| WireError::Body(e.to_string()))
}

/// Checks the envelope and decodes the body.
pub(crate) fn decode<M: Message>(bytes: &[u8]) -> Result<M, WireError> {
    if bytes.len() > MAX_PAYLOAD {
        return Err(WireError::TooLarge(bytes.len()));
    }
    if bytes.len() < ENVELOPE_LEN || &bytes[..4] != MAGIC {
        return Err(WireError::NotBeobot);
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != WIRE_VERSION {
        return Err(WireError::Version {
            got: version,
            expected: WIRE_VERSION,
        });
    }
    if bytes[6] != M::KIND as u8 {
        return Err(WireError::Kind {
            got: bytes[6],
            expected: M::KIND as u8,
        });
    }
    postcard::from_bytes(&bytes[ENVELOPE_LEN..]).map_err(|e| WireError::Body(e.to_string()))
}

/// builtin_interfaces/Time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub(crate) struct Time {
    pub(crate) sec: i32,
    pub(crate) nanosec: u32,
}

impl Time {
    /// From seconds (clamped to the `i32` range).
    pub(crate) fn from_secs(s: f64) -> Self {
        let s = s.clamp(f64::from(i32::MIN), f64::from(i32::MAX));
        let sec = s.floor();
        Self {
            sec: sec as i32,
            nanosec: (((s - sec) * 1e9) as u32).min(999_999_999),
        }
    }

    /// Seconds.
    pub(crate) fn secs(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    /// Now, on the system clock (seconds since the Unix epoch).
    pub(crate) fn now() -> Self {
        let d = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Self {
            sec: d.as_secs().min(i32::MAX as u64) as i32,
            nanosec: d.subsec_nanos(),
        }
    }
}

/// std_msgs/Header.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct Header {
    pub(crate) stamp: Time,
    pub(crate) frame_id: String,
}

impl Header {
    pub(crate) fn now(frame_id: &str) -> Self {
        Self {
            stamp: Time::now(),
            frame_id: frame_id.to_string(),
        }
    }
}

/// sensor_msgs/Image (only `rgb8` is produced).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Image {
    pub(crate) header: Header,
    pub(crate) height: u32,
    pub(crate) width: u32,
    pub(crate) encoding: String,
    pub(crate) is_bigendian: u8,
    pub(crate) step: u32,
    pub(crate) data: Vec<u8>,
}

impl Image {
    pub(crate) fn from_rgb(header: Header, img: &image::RgbImage) -> Self {
        Self {
            header,
            height: img.height(),
            width: img.width(),
            encoding: "rgb8".into(),
            is_bigendian: 0,
            step: img.width() * 3,
            data: img.as_raw().clone(),
        }
    }

    /// The frame, if it is a consistent `rgb8` image.
    pub(crate) fn to_rgb(&self) -> Option<image::RgbImage> {
        if self.encoding != "rgb8" || self.step != self.width.checked_mul(3)? {
            return None;
        }
        image::RgbImage::from_raw(self.width, self.height, self.data.clone())
    }
}

impl Message for Image {
    const KIND: Kind = Kind::Image;
    const TOPIC: &'static str = "camera/frame";
}

/// sensor_msgs/LaserScan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct LaserScan {
    pub(crate) header: Header,
    pub(crate) angle_min: f32,
    pub(crate) angle_max: f32,
    pub(crate) angle_increment: f32,
    pub(crate) time_increment: f32,
    pub(crate) scan_time: f32,
    pub(crate) range_min: f32,
    pub(crate) range_max: f32,
    pub(crate) ranges: Vec<f32>,
    pub(crate) intensities: Vec<f32>,
}

impl LaserScan {
    /// beobot-map's scan (evenly spaced beams from `angle_min`).
    pub(crate) fn to_grid_scan(&self) -> beobot_map::grid::LaserScan {
        beobot_map::grid::LaserScan::evenly_spaced(
            self.ranges.clone(),
            self.angle_min,
            self.angle_increment,
            self.range_min,
            self.range_max,
        )
    }
}

impl Message for LaserScan {
    const KIND: Kind = Kind::LaserScan;
    const TOPIC: &'static str = "scan";
}

/// Wheel distances since the last message and the IMU yaw (no ROS counterpart: the
/// Beobot's localizer fuses these raw readings itself, dissertation 5.2.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct WheelOdometry {
    pub(crate) header: Header,
    pub(crate) left_m: f64,
    pub(crate) right_m: f64,
    pub(crate) imu_yaw_rad: Option<f64>,
}

impl Message for WheelOdometry {
    const KIND: Kind = Kind::WheelOdometry;
    const TOPIC: &'static str = "odometry";
}

/// The gist vector of a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Gist {
    pub(crate) header: Header,
    pub(crate) values: Vec<f32>,
}

impl Message for Gist {
    const KIND: Kind = Kind::Gist;
    const TOPIC: &'static str = "gist";
}

/// The salient regions of a frame: box `[x0, y0, x1, y1]` (end-exclusive, in the pixels of
/// the camera frame they were found in, whatever the front end's work size) and feature
/// vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Landmarks {
    pub(crate) header: Header,
    pub(crate) boxes: Vec<[f32; 4]>,
    pub(crate) features: Vec<Vec<f32>>,
}

impl Message for Landmarks {
    const KIND: Kind = Kind::Landmarks;
    const TOPIC: &'static str = "landmarks";
}

/// One block of the landmark search for one shard: the database entries (global indices,
/// all in the shard), which queries are still open, and the query feature vectors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ShardQuery {
    pub(crate) search_id: u64,
    pub(crate) entries: Vec<u32>,
    pub(crate) open: Vec<bool>,
    pub(crate) queries: Vec<Vec<f32>>,
}

impl Message for ShardQuery {
    const KIND: Kind = Kind::ShardQuery;
    const TOPIC: &'static str = "landmarks/shard";
}

/// A worker's answer: `outcomes[k][q]` for entry `entries[k]` and query `q`, or why it could
/// not answer (an entry outside its shard, say).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ShardReply {
    pub(crate) search_id: u64,
    pub(crate) worker: String,
    pub(crate) outcomes: Result<Vec<Vec<bool>>, String>,
}

impl Message for ShardReply {
    const KIND: Kind = Kind::ShardReply;
    const TOPIC: &'static str = "landmarks/shard";
}

/// The road as the road recognizer reports it: heading of the road relative to the robot
/// (radians, counter-clockwise positive), lateral offset of the robot from the road center
/// (meters, positive to the left), vanishing point in pixels, confidence 0–1; `None` when
/// the frame gave no road.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Road {
    pub(crate) header: Header,
    pub(crate) heading_rad: Option<f64>,
    pub(crate) lateral_m: Option<f64>,
    pub(crate) vp: Option<[f32; 2]>,
    pub(crate) confidence: f32,
}

impl Message for Road {
    const KIND: Kind = Kind::Road;
    const TOPIC: &'static str = "road";
}

/// geometry_msgs/Pose2D.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct Pose2D {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) theta: f64,
}

/// The localizer's estimate: topological location and metric pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct LocPose {
    pub(crate) header: Header,
    pub(crate) segment: u32,
    pub(crate) fraction: f64,
    pub(crate) pose: Pose2D,
    pub(crate) landmark_matches: u32,
}

impl Message for LocPose {
    const KIND: Kind = Kind::LocPose;
    const TOPIC: &'static str = "pose";
}

/// nav_msgs/OccupancyGrid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct OccupancyGrid {
    pub(crate) header: Header,
    pub(crate) info: beobot_map::ros::RosMapMetaData,
    pub(crate) data: Vec<i8>,
}

impl Message for OccupancyGrid {
    const KIND: Kind = Kind::OccupancyGrid;
    const TOPIC: &'static str = "grid";
}

/// geometry_msgs/PoseStamped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct PoseStamped {
    pub(crate) header: Header,
    pub(crate) pose: beobot_map::ros::RosPose,
}

/// nav_msgs/Path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Path {
    pub(crate) header: Header,
    pub(crate) poses: Vec<PoseStamped>,
}

impl Message for Path {
    const KIND: Kind = Kind::Path;
    const TOPIC: &'static str = "path";
}

/// geometry_msgs/Vector3.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct Vector3 {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) z: f64,
}

/// geometry_msgs/Twist: `linear.x` forward m/s, `angular.z` counter-clockwise rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct Twist {
    pub(crate) linear: Vector3,
    pub(crate) angular: Vector3,
}

impl Twist {
    /// The planar velocity `v` (forward, m/s) and `w` (counter-clockwise, rad/s).
    pub(crate) fn planar(v: beobot_nav::dwa::Velocity) -> Self {
        Self {
            linear: Vector3 {
                x: f64::from(v.v_mps),
                ..Default::default()
            },
            angular: Vector3 {
                z: f64::from(v.w_radps),
                ..Default::default()
            },
        }
    }
}

impl Message for Twist {
    const KIND: Kind = Kind::Twist;
    const TOPIC: &'static str = "cmd_vel";
}

mod lockstep;
pub(crate) use lockstep::{SalChannel, SalFrame, SalPart, SimCommand, SimFrame, SimPose, SimRoad};

#[cfg(test)]
mod tests {
    use super::*;

    fn scan() -> LaserScan {
        LaserScan {
            header: Header {
                stamp: Time::from_secs(12.5),
                frame_id: "laser".into(),
            },
            angle_min: -2.356,
            angle_max: 2.356,
            angle_increment: 0.004_363,
            time_increment: 0.0,
            scan_time: 0.025,
            range_min: 0.023,
            range_max: 30.0,
            ranges: (0..1081).map(|i| i as f32 * 0.01).collect(),
            intensities: vec![],
        }
    }

    #[test]
    fn messages_round_trip_and_the_envelope_is_checked() {
        let s = scan();
        let bytes = encode(&s).unwrap();
        assert_eq!(&bytes[..4], b"BEOB");
        assert_eq!(u16::from_le_bytes([bytes[4], bytes[5]]), WIRE_VERSION);
        assert_eq!(bytes[6], Kind::LaserScan as u8);
        assert_eq!(decode::<LaserScan>(&bytes).unwrap(), s);
        // 1081 floats of 4 bytes plus a few dozen bytes of header and envelope.
        assert!(bytes.len() < 1081 * 4 + 64, "{}", bytes.len());

        let mut other = bytes.clone();
        let older = WIRE_VERSION - 1;
        other[4..6].copy_from_slice(&older.to_le_bytes());
        let e = decode::<LaserScan>(&other).unwrap_err();
        assert_eq!(
            e,
            WireError::Version {
                got: older,
                expected: WIRE_VERSION
            }
        );
        assert!(e.to_string().contains("different beobot versions"));
        assert_eq!(
            decode::<Twist>(&bytes).unwrap_err(),
            WireError::Kind {
                got: Kind::LaserScan as u8,
                expected: Kind::Twist as u8
            }
        );
        assert_eq!(
            decode::<LaserScan>(b"BEO").unwrap_err(),
            WireError::NotBeobot
        );
        assert_eq!(
            decode::<LaserScan>(b"XXXXXXXXXXXX").unwrap_err(),
            WireError::NotBeobot
        );
        assert!(matches!(
            decode::<LaserScan>(&bytes[..bytes.len() - 10]),
            Err(WireError::Body(_))
        ));
    }

    #[test]
    fn every_message_round_trips() {
        let h = Header::now("base_link");
        let t = Twist {
            linear: Vector3 {
                x: 0.8,
                ..Default::default()
            },
            angular: Vector3 {
                z: -0.2,
                ..Default::default()
            },
        };
        assert_eq!(decode::<Twist>(&encode(&t).unwrap()).unwrap(), t);
        let q = ShardQuery {
            search_id: 7,
            entries: vec![3, 9],
            open: vec![true, false],
            queries: vec![vec![0.5; 4], vec![1.0; 4]],
        };
        assert_eq!(decode::<ShardQuery>(&encode(&q).unwrap()).unwrap(), q);
        let r = ShardReply {
            search_id: 7,
            worker: "w1".into(),
            outcomes: Err("entry 9 is not in shard 1".into()),
        };
        assert_eq!(decode::<ShardReply>(&encode(&r).unwrap()).unwrap(), r);
        let img = image::RgbImage::from_fn(4, 3, |x, y| image::Rgb([x as u8, y as u8, 7]));
        let m = Image::from_rgb(h.clone(), &img);
        let back = decode::<Image>(&encode(&m).unwrap()).unwrap();
        assert_eq!(back.to_rgb().unwrap(), img);
        let p = LocPose {
            header: h.clone(),
            segment: 2,
            fraction: 0.25,
            pose: Pose2D {
                x: 1.0,
                y: 2.0,
                theta: 0.5,
            },
            landmark_matches: 1,
        };
        assert_eq!(decode::<LocPose>(&encode(&p).unwrap()).unwrap(), p);
        let g = OccupancyGrid {
            header: h,
            info: beobot_map::ros::RosMapMetaData {
                resolution: 0.15,
                width: 2,
                height: 1,
                origin: Default::default(),
            },
            data: vec![-1, 100],
        };
        assert_eq!(decode::<OccupancyGrid>(&encode(&g).unwrap()).unwrap(), g);
    }

    #[test]
    fn a_sim_frame_round_trips_exactly() {
        use beobot_sim::episode::{EpisodeConfig, WorldStepper};
        let w = beobot_sim::builtin::short_world();
        let mut sim = WorldStepper::new(&w, &EpisodeConfig::new("short", 1, "low")).unwrap();
        let frame = sim.sense().unwrap();
        let m = SimFrame {
            header: Header::now("sim"),
            frame,
        };
        let back = decode::<SimFrame>(&encode(&m).unwrap()).unwrap();
        // Bit for bit, the infinite no-return beams included (PartialEq would miss -0.0).
        let bits = |f: &SimFrame| {
            let s = &f.frame.as_ref().unwrap().scan;
            s.ranges.iter().map(|r| r.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(bits(&back), bits(&m));
        assert_eq!(back, m);
    }

    #[test]
    fn time_conversions() {
        let t = Time::from_secs(12.25);
        assert_eq!((t.sec, t.nanosec), (12, 250_000_000));
        assert!((t.secs() - 12.25).abs() < 1e-9);
        assert_eq!(Time::from_secs(-0.5).sec, -1);
        assert_eq!(Time::from_secs(1e30).sec, i32::MAX);
    }

    #[test]
    fn grid_scan_conversion_keeps_the_beams() {
        let s = scan().to_grid_scan();
        assert_eq!(s.ranges.len(), 1081);
        assert!((s.angles[1080] - (-2.356 + 1080.0 * 0.004_363)).abs() < 1e-4);
        s.validate().unwrap();
    }
}
