//! The `--params FILE.json` of the node roles that run an algorithm, and what
//! `beobot params node --role ROLE` prints. As for the subcommands, a file may be partial and
//! an unknown field is refused with its dotted path.

use beobot_loc::mcl::MclParams;
use beobot_loc::odometry::OdometryParams;
use beobot_map::local_grid::LocalGridParams;
use beobot_nav::local_planning::LocalPlanParams;
use serde::{Deserialize, Serialize};

use crate::cmd::road::Method;
use crate::common::CliError;
use crate::params::to_pretty;

/// The roles with parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum ParamsRole {
    /// `PipelineParams`: the front end's work size and its saliency and attention
    /// parameters (the same file as `beobot params pipeline`).
    Frontend,
    /// The camera and the Hough recognizer's `RoadParams` (the same file as
    /// `beobot params road`).
    Road,
    /// Monte-Carlo localization and the odometry Kalman filter.
    Localizer,
    /// The local grid and the local planner.
    Navigator,
}

/// `beobot node localizer --params`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct LocalizerParams {
    /// Monte-Carlo localization (dissertation 3.2.3, 5.2.1).
    pub(crate) mcl: MclParams,
    /// The fusion of wheel odometry and IMU yaw.
    pub(crate) odometry: OdometryParams,
}

/// `beobot node navigator --params`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct NavigatorParams {
    /// The robot-centered local grid (dissertation 5.2.2.2).
    pub(crate) grid: LocalGridParams,
    /// A*, the elastic band and the DWA on it (5.2.2.2–5.2.2.3).
    pub(crate) plan: LocalPlanParams,
}

/// The defaults of `role` as pretty JSON.
pub(crate) fn defaults_json(role: ParamsRole) -> Result<String, CliError> {
    match role {
        ParamsRole::Frontend => to_pretty(&beobot_vision::pipeline::PipelineParams::default()),
        ParamsRole::Road => {
            to_pretty(&crate::cmd::road::params_dump(Method::Hough, None).map_err(CliError::plain)?)
        }
        ParamsRole::Localizer => to_pretty(&LocalizerParams::default()),
        ParamsRole::Navigator => to_pretty(&NavigatorParams::default()),
    }
}
