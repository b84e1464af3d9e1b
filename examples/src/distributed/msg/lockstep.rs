//! The messages of the closed loop with the simulator (`sim/…`) and of the distributed
//! saliency (`saliency/…`).

use serde::{Deserialize, Serialize};

use super::{Header, Image, Kind, Message};

/// One step's sensor frame from the `sim` node; `None` when the episode is over (the robot
/// nodes then stop).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct SimFrame {
    pub(crate) header: Header,
    pub(crate) frame: Option<beobot_sim::episode::SensorFrame>,
}

impl Message for SimFrame {
    const KIND: Kind = Kind::SimFrame;
    const TOPIC: &'static str = "sim/frame";
}

/// The localizer's answer to a [`SimFrame`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct SimPose {
    pub(crate) header: Header,
    pub(crate) localization: beobot_sim::episode::Localization,
}

impl Message for SimPose {
    const KIND: Kind = Kind::SimPose;
    const TOPIC: &'static str = "sim/pose";
}

/// The road observation completing a [`SimFrame`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct SimRoad {
    pub(crate) header: Header,
    pub(crate) road: beobot_sim::episode::RoadFrame,
}

impl Message for SimRoad {
    const KIND: Kind = Kind::SimRoad;
    const TOPIC: &'static str = "sim/road";
}

/// The navigator's answer to a step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct SimCommand {
    pub(crate) header: Header,
    pub(crate) command: beobot_sim::episode::RobotCommand,
}

impl Message for SimCommand {
    const KIND: Kind = Kind::SimCommand;
    const TOPIC: &'static str = "sim/cmd";
}

/// A frame for the distributed saliency of dissertation 2.5.2.2, numbered.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct SalFrame {
    pub(crate) id: u64,
    pub(crate) image: Image,
}

impl Message for SalFrame {
    const KIND: Kind = Kind::SalFrame;
    const TOPIC: &'static str = "saliency/frame";
}

/// One sub-channel's conspicuity map (map level) and weight; `index` in the order of
/// `beobot_vision::saliency::sub_channels`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct SalChannel {
    pub(crate) index: u32,
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) conspicuity: Vec<f32>,
    pub(crate) weight: f32,
}

/// A worker's sub-channels of one frame, or the error it met.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct SalPart {
    pub(crate) id: u64,
    pub(crate) worker: String,
    pub(crate) channels: Result<Vec<SalChannel>, String>,
    /// Time the worker spent computing, milliseconds.
    pub(crate) compute_ms: f64,
}

impl Message for SalPart {
    const KIND: Kind = Kind::SalPart;
    const TOPIC: &'static str = "saliency/part";
}
