//! The `beobot` command-line tool: runs the beobot crates on files and folders and prints JSON
//! Lines. Each subcommand lives in its own module under `cmd/`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;
mod common;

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
    /// The default run: a planning demo on a bundled map.
    Demo(cmd::demo::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Plan(a) => cmd::plan::run(a),
        Command::Demo(a) => cmd::demo::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
