//! Helpers shared by every subcommand: input discovery, JSON Lines output, per-file errors.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde::Serialize;

/// Image file extensions the image subcommands pick up when walking a folder.
pub(crate) const IMAGE_EXTENSIONS: &[&str] = &["png", "jpg", "jpeg", "pgm", "ppm", "pnm", "pbm"];

/// An error a user can act on: what failed and on which path.
#[derive(Debug)]
pub(crate) struct CliError {
    pub(crate) path: Option<PathBuf>,
    pub(crate) message: String,
}

impl CliError {
    /// An error about one file.
    pub(crate) fn at(path: &Path, message: impl std::fmt::Display) -> Self {
        Self {
            path: Some(path.to_path_buf()),
            message: message.to_string(),
        }
    }

    /// An error not tied to a file (bad flags, output trouble).
    pub(crate) fn plain(message: impl std::fmt::Display) -> Self {
        Self {
            path: None,
            message: message.to_string(),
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

/// Expands INPUT arguments: files are kept as given, folders are walked recursively in sorted
/// order and contribute the files whose extension is in `extensions` (case-insensitive).
/// A path that does not exist is returned as an error for the caller to report.
pub(crate) fn collect_inputs(
    inputs: &[PathBuf],
    extensions: &[&str],
) -> (Vec<PathBuf>, Vec<CliError>) {
    let mut files = Vec::new();
    let mut errors = Vec::new();
    for input in inputs {
        if input.is_dir() {
            walk(input, extensions, &mut files, &mut errors);
        } else if input.exists() {
            files.push(input.clone());
        } else {
            errors.push(CliError::at(input, "no such file or folder"));
        }
    }
    (files, errors)
}

fn walk(dir: &Path, extensions: &[&str], files: &mut Vec<PathBuf>, errors: &mut Vec<CliError>) {
    let mut entries: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(rd) => rd.filter_map(|e| e.ok().map(|e| e.path())).collect(),
        Err(e) => {
            errors.push(CliError::at(dir, e));
            return;
        }
    };
    entries.sort();
    for path in entries {
        if path.is_dir() {
            walk(&path, extensions, files, errors);
        } else if has_extension(&path, extensions) {
            files.push(path);
        }
    }
}

fn has_extension(path: &Path, extensions: &[&str]) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| extensions.iter().any(|x| x.eq_ignore_ascii_case(e)))
}

/// Reads an image, naming the path in the error.
pub(crate) fn load_image(path: &Path) -> Result<image::DynamicImage, CliError> {
    image::ImageReader::open(path)
        .map_err(|e| CliError::at(path, e))?
        .with_guessed_format()
        .map_err(|e| CliError::at(path, e))?
        .decode()
        .map_err(|e| CliError::at(path, e))
}

/// JSON Lines sink: stdout, or the file given with `--out`.
pub(crate) struct JsonLines {
    out: Box<dyn Write>,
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
        Ok(Self { out })
    }

    /// Writes one record as a line of JSON.
    pub(crate) fn write<T: Serialize>(&mut self, record: &T) -> Result<(), CliError> {
        serde_json::to_writer(&mut self.out, record).map_err(CliError::plain)?;
        self.out.write_all(b"\n")?;
        Ok(())
    }

    /// Flushes buffered output.
    pub(crate) fn finish(mut self) -> Result<(), CliError> {
        self.out.flush()?;
        Ok(())
    }
}

/// Runs `each` on every file, reporting failures on stderr and carrying on; returns the exit
/// code (failure when any file, or any input argument, failed). Runs over more than one file
/// show a progress bar on stderr, which indicatif hides when stderr is not a terminal.
pub(crate) fn for_each_file(
    files: &[PathBuf],
    mut input_errors: Vec<CliError>,
    mut each: impl FnMut(&Path) -> Result<(), CliError>,
) -> ExitCode {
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
            bar.suspend(|| eprintln!("error: {e}"));
            input_errors.push(e);
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if input_errors.is_empty() {
        ExitCode::SUCCESS
    } else {
        eprintln!("{} input(s) failed", input_errors.len());
        ExitCode::FAILURE
    }
}

/// Milliseconds since `start`.
pub(crate) fn millis_since(start: std::time::Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// `image` resized to `w`×`h` for a working resolution: a copy when the size already matches,
/// an area average when shrinking (the 2×2 mean for the common 320×240 → 160×120; several
/// times cheaper than a triangle filter and as free of aliasing), a triangle filter when
/// enlarging.
pub(crate) fn fit_rgb(image: &image::RgbImage, w: u32, h: u32) -> image::RgbImage {
    let (iw, ih) = image.dimensions();
    if (iw, ih) == (w, h) {
        image.clone()
    } else if w <= iw && h <= ih && w > 0 && h > 0 {
        beobot_vision::road_region::downsample_rgb(image, w, h)
            .unwrap_or_else(|_| image::RgbImage::new(w, h))
    } else {
        image::imageops::resize(image, w, h, image::imageops::FilterType::Triangle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_copies_shrinks_by_area_and_enlarges() {
        let img = image::RgbImage::from_fn(64, 48, |x, y| {
            image::Rgb([(x * 4) as u8, (y * 5) as u8, ((x * y) % 251) as u8])
        });
        assert_eq!(fit_rgb(&img, 64, 48), img);
        let half = fit_rgb(&img, 32, 24);
        // Pixel (3, 2) averages input (6..8, 4..6): red 24, 28 → 26; green 20, 25 → 22.5 → 23.
        assert_eq!(half.get_pixel(3, 2)[0], 26);
        assert_eq!(half.get_pixel(3, 2)[1], 23);
        assert_eq!(fit_rgb(&img, 128, 96).dimensions(), (128, 96));
    }
}
