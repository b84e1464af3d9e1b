//! Helpers shared by every subcommand: input discovery, JSON Lines output, per-file errors.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde::Serialize;

/// An error a user can act on: what failed and on which path.
#[derive(Debug)]
pub(crate) struct CliError {
    pub(crate) path: Option<PathBuf>,
    pub(crate) message: String,
    /// An output could not be written (a full disk, a closed pipe): the run stops here
    /// instead of counting it against the input and going on.
    pub(crate) fatal: bool,
}

impl CliError {
    /// An error about one file.
    pub(crate) fn at(path: &Path, message: impl std::fmt::Display) -> Self {
        Self {
            path: Some(path.to_path_buf()),
            message: message.to_string(),
            fatal: false,
        }
    }

    /// An output (JSON Lines, overlay, map or label file) could not be written.
    pub(crate) fn output(path: Option<&Path>, e: impl std::fmt::Display) -> Self {
        Self {
            path: path.map(Path::to_path_buf),
            message: format!("cannot write output: {e}"),
            fatal: true,
        }
    }

    /// An error not tied to a file (bad flags, a failed library call).
    pub(crate) fn plain(message: impl std::fmt::Display) -> Self {
        Self {
            path: None,
            message: message.to_string(),
            fatal: false,
        }
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.path {
            Some(p) => write!(f, "{}: {}", p.display(), self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl From<io::Error> for CliError {
    fn from(e: io::Error) -> Self {
        Self::plain(e)
    }
}

/// JSON Lines sink: stdout, or the file given with `--out`.
pub(crate) struct JsonLines {
    out: Box<dyn Write>,
    path: Option<PathBuf>,
}

impl JsonLines {
    /// Opens `path` for writing, or stdout when `None`.
    pub(crate) fn open(path: Option<&Path>) -> Result<Self, CliError> {
        let out: Box<dyn Write> = match path {
            Some(p) => Box::new(BufWriter::new(
                File::create(p).map_err(|e| CliError::at(p, e))?,
            )),
            None => Box::new(BufWriter::new(io::stdout().lock())),
        };
        Ok(Self {
            out,
            path: path.map(Path::to_path_buf),
        })
    }

    /// Writes one record as a line of JSON.
    pub(crate) fn write<T: Serialize>(&mut self, record: &T) -> Result<(), CliError> {
        serde_json::to_writer(&mut self.out, record)
            .map_err(|e| CliError::output(self.path.as_deref(), e))?;
        self.out
            .write_all(b"\n")
            .map_err(|e| CliError::output(self.path.as_deref(), e))
    }

    /// Flushes buffered output now (for long-running nodes, one record at a time).
    #[cfg_attr(not(feature = "distributed"), allow(dead_code))]
    pub(crate) fn flush(&mut self) -> Result<(), CliError> {
        self.out
            .flush()
            .map_err(|e| CliError::output(self.path.as_deref(), e))
    }

    /// Flushes buffered output.
    pub(crate) fn finish(mut self) -> Result<(), CliError> {
        self.out
            .flush()
            .map_err(|e| CliError::output(self.path.as_deref(), e))
    }
}

/// Runs `each` on every file, reporting failures on stderr and carrying on; returns the exit
/// code (failure when any file, or any input argument, failed). An output error
/// ([`CliError::output`]) stops the run at once: it is returned as the error. Runs over more than one file
/// show a progress bar on stderr, which indicatif hides when stderr is not a terminal.
pub(crate) fn for_each_file(
    files: &[PathBuf],
    mut input_errors: Vec<CliError>,
    mut each: impl FnMut(&Path) -> Result<(), CliError>,
) -> Result<ExitCode, CliError> {
    for e in &input_errors {
        eprintln!("error: {e}");
    }
    let bar = if files.len() > 1 {
        indicatif::ProgressBar::new(files.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed} {wide_msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    for path in files {
        bar.set_message(path.display().to_string());
        if let Err(e) = each(path) {
            if e.fatal {
                bar.finish_and_clear();
                return Err(e);
            }
            bar.suspend(|| eprintln!("error: {e}"));
            input_errors.push(e);
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if input_errors.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("{} input(s) failed", input_errors.len());
        Ok(ExitCode::FAILURE)
    }
}

/// Milliseconds since `start`.
pub(crate) fn millis_since(start: std::time::Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}
