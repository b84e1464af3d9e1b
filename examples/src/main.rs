//! The `beobot` command-line tool: runs the beobot crates on files and folders and prints JSON
//! Lines. Each subcommand lives in its own module under `cmd/`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;
mod common;
#[cfg(feature = "distributed")]
mod distributed;
mod input;
mod laser;
mod memory;
mod params;
mod report;

/// Beobot 2.0 perception, planning and device decoding on files.
#[derive(Debug, Parser)]
#[command(name = "beobot", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run A* on a MovingAI map and its scenarios.
    Plan(cmd::plan::Args),
    /// Saliency map, salient points and regions of images.
    Saliency(cmd::saliency::Args),
    /// The 544-value gist vector of images.
    Gist(cmd::gist::Args),
    /// Road vanishing point, road lines and heading of images.
    Road(cmd::road::Args),
    /// Felzenszwalb-Huttenlocher graph segmentation of images.
    Segment(cmd::segment::Args),
    /// SIFT keypoints of images.
    Keypoints(cmd::keypoints::Args),
    /// Match SIFT keypoints between two images and fit a homography.
    Match(cmd::match_::Args),
    /// Decode a device capture (NMEA, Hokuyo SCIP, 3DM-GX2, PNI).
    Decode(cmd::decode::Args),
    /// The per-frame perception of chapter 5 on a frame sequence.
    Pipeline(cmd::pipeline::Args),
    /// The default run: perception, planning and decoding on bundled data, with a report.
    Demo(cmd::demo::Args),
    /// Drive the simulated robot along a route (beobot-sim), or run the nearness-diagram test.
    Simulate(cmd::simulate::Args),
    /// Print a subcommand's default parameters as JSON (for `--params FILE.json`).
    Params(cmd::params::Args),
    /// Run one of the robot's modules as a node on a Zenoh bus (feature `distributed`).
    #[cfg(feature = "distributed")]
    Node(distributed::NodeArgs),
    /// Start the nodes of a launch description as separate processes (feature `distributed`).
    #[cfg(feature = "distributed")]
    Launch(distributed::launch::LaunchArgs),
}

fn main() -> ExitCode {
    memory::retain_freed_memory();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Plan(a) => cmd::plan::run(a),
        Command::Saliency(a) => cmd::saliency::run(a),
        Command::Gist(a) => cmd::gist::run(a),
        Command::Road(a) => cmd::road::run(a),
        Command::Segment(a) => cmd::segment::run(a),
        Command::Keypoints(a) => cmd::keypoints::run(a),
        Command::Match(a) => cmd::match_::run(a),
        Command::Decode(a) => cmd::decode::run(a),
        Command::Pipeline(a) => cmd::pipeline::run(a),
        Command::Demo(a) => cmd::demo::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Params(a) => cmd::params::run(a),
        #[cfg(feature = "distributed")]
        Command::Node(a) => distributed::run_node(a),
        #[cfg(feature = "distributed")]
        Command::Launch(a) => distributed::launch::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
