//! `beobot params SUBCOMMAND`: the defaults that subcommand's `--params FILE.json` reads,
//! as pretty JSON, ready to edit.

use std::process::ExitCode;

use crate::cmd::road::Method;
use crate::cmd::{
    decode, demo, gist, keypoints, match_, pipeline, plan, road, saliency, segment, simulate,
};
use crate::common::CliError;
use crate::params::to_pretty;

/// A subcommand with parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Subcommand {
    /// A* (`AstarParams`).
    Plan,
    /// The front end: saliency, salient points and regions (`FrontEndParams`).
    Saliency,
    /// The gist's pyramids (`SaliencyParams`).
    Gist,
    /// The road recognizer of `--method` and the camera.
    Road,
    /// Graph segmentation (`SegmentationParams`).
    Segment,
    /// SIFT (`SiftParams`).
    Keypoints,
    /// SIFT, Lowe's ratio and the RANSAC homography.
    Match,
    /// The chapter-5 per-frame perception (`PipelineParams`).
    Pipeline,
    /// A simulated episode: control period, sensor noise, the navigator, localization.
    Simulate,
    /// The device decoders' message-length limits.
    Decode,
    /// The demo's sections: `pipeline`, `plan` and `simulate` as above.
    Demo,
    /// A bus node of `--role` (feature `distributed`).
    #[cfg(feature = "distributed")]
    Node,
}

/// Arguments of `beobot params`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Save the output, edit it (or keep only the fields to change: a partial file sets only what it names) and pass it back with `--params FILE.json`. `beobot params node --role ROLE` (feature `distributed`) prints a node's (frontend, road, localizer, navigator), and a launch file names a params file per node."
)]
pub(crate) struct Args {
    /// The subcommand whose parameters to print.
    #[arg(value_enum)]
    subcommand: Subcommand,
    /// road: the recognizer whose parameters to print.
    #[arg(long, value_enum, default_value_t = Method::Hough)]
    method: Method,
    /// road: print every field as derived for this work width (a file of it then pins the
    /// camera-derived fields at this size); without it those fields are left out and
    /// `road --params` derives them for each frame size and the file's camera.
    #[arg(long = "work-width", requires = "work_height", value_parser = clap::value_parser!(u32).range(16..=4096))]
    work_width: Option<u32>,
    /// road: the work height for `--work-width`.
    #[arg(long = "work-height", requires = "work_width", value_parser = clap::value_parser!(u32).range(1..=4096))]
    work_height: Option<u32>,
    /// node: the role whose parameters to print.
    #[cfg(feature = "distributed")]
    #[arg(long, value_enum, default_value_t = crate::distributed::node_params::ParamsRole::Frontend)]
    role: crate::distributed::node_params::ParamsRole,
}

/// Prints the defaults.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    let text = match args.subcommand {
        Subcommand::Plan => to_pretty(&plan::Params::default())?,
        Subcommand::Saliency => to_pretty(&saliency::Params::default())?,
        Subcommand::Gist => to_pretty(&gist::Params::default())?,
        Subcommand::Road => to_pretty(
            &road::params_dump(args.method, args.work_width.zip(args.work_height))
                .map_err(CliError::plain)?,
        )?,
        Subcommand::Segment => to_pretty(&segment::Params::default())?,
        Subcommand::Keypoints => to_pretty(&keypoints::Params::default())?,
        Subcommand::Match => to_pretty(&match_::Params::default())?,
        Subcommand::Pipeline => to_pretty(&pipeline::Params::default())?,
        Subcommand::Simulate => to_pretty(&simulate::Params::default())?,
        Subcommand::Decode => to_pretty(&decode::Params::default())?,
        Subcommand::Demo => to_pretty(&demo::Params::default())?,
        #[cfg(feature = "distributed")]
        Subcommand::Node => crate::distributed::node_params::defaults_json(args.role)?,
    };
    println!("{text}");
    Ok(ExitCode::SUCCESS)
}
