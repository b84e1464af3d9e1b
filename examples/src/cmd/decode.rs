//! `beobot decode` (being built by issue work; reports that it is not available yet).

use std::process::ExitCode;

use crate::common::CliError;

/// Arguments of `beobot decode`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {}

/// Not available yet: says so instead of pretending.
pub(crate) fn run(_args: Args) -> Result<ExitCode, CliError> {
    Err(CliError::plain("`decode` is not built yet"))
}
