//! Input discovery and image loading with bounded time and memory.
//!
//! - Folders are walked once per real folder: symbolic links are followed, but a folder (or
//!   file) reached a second time, through a link cycle such as `l -> .` or an `up -> ..` link,
//!   is skipped. Anything that is not a regular file (FIFOs, sockets, devices, broken links) is
//!   skipped with a note on stderr instead of being opened, so a walk never blocks on a reader.
//! - Images are checked before decoding: the file must be a regular file no larger than the
//!   pixel budget can need, its header's width × height must be within the subcommand's
//!   `--max-pixels` budget, and a JPEG must end its last scan with an end-of-image marker
//!   (a JPEG cut short otherwise decodes "successfully" with its missing part grey).

use std::collections::HashSet;
use std::io::{BufRead, Cursor, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use image::{DynamicImage, ImageFormat, ImageReader};

use crate::common::CliError;

/// Image file extensions the image subcommands pick up when walking a folder.
pub(crate) const IMAGE_EXTENSIONS: &[&str] = &["png", "jpg", "jpeg", "pgm", "ppm", "pnm", "pbm"];

/// Pixel budget of the subcommands that shrink their input to a small working size first
/// (`saliency`, `gist`, `road`, `pipeline`): decoding 100 Mpx of RGB takes about 600 MB.
pub(crate) const SHRINKING_MAX_PIXELS: u64 = 100_000_000;

/// Pixel budget of `segment`, which works at the input resolution (about 100 bytes a pixel).
pub(crate) const SEGMENT_MAX_PIXELS: u64 = 8_000_000;

/// Pixel budget of `keypoints` and `match` (SIFT doubles the image first: about 170 bytes a
/// pixel of input, so 5 Mpx stays under 1 GB).
pub(crate) const SIFT_MAX_PIXELS: u64 = 5_000_000;

/// Expands INPUT arguments: files are kept as given, folders are walked recursively in sorted
/// order and contribute the regular files whose extension is in `extensions`
/// (case-insensitive). Every real file is listed once, however many links lead to it. A path
/// that does not exist, or that names something other than a regular file or folder, is
/// returned as an error for the caller to report.
pub(crate) fn collect_inputs(
    inputs: &[PathBuf],
    extensions: &[&str],
) -> (Vec<PathBuf>, Vec<CliError>) {
    let mut walk = Walk {
        extensions,
        seen: HashSet::new(),
        files: Vec::new(),
        errors: Vec::new(),
    };
    for input in inputs {
        match std::fs::metadata(input) {
            Ok(m) if m.is_dir() => walk.dir(input, &m),
            Ok(m) if m.is_file() => {
                if walk.first_visit(&m) {
                    walk.files.push(input.clone());
                }
            }
            Ok(m) => walk
                .errors
                .push(CliError::at(input, not_regular(&m.file_type()))),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let msg = if std::fs::symlink_metadata(input).is_ok() {
                    "broken symbolic link"
                } else {
                    "no such file or folder"
                };
                walk.errors.push(CliError::at(input, msg));
            }
            Err(e) => walk.errors.push(CliError::at(input, e)),
        }
    }
    (walk.files, walk.errors)
}

struct Walk<'a> {
    extensions: &'a [&'a str],
    /// Device and inode of every folder and file visited.
    seen: HashSet<(u64, u64)>,
    files: Vec<PathBuf>,
    errors: Vec<CliError>,
}

impl Walk<'_> {
    fn first_visit(&mut self, m: &std::fs::Metadata) -> bool {
        self.seen.insert(file_id(m))
    }

    /// Depth-first in sorted order, with an explicit stack (no recursion limit on deep trees).
    fn dir(&mut self, root: &Path, meta: &std::fs::Metadata) {
        if !self.first_visit(meta) {
            return;
        }
        let mut stack = vec![root.to_path_buf()];
        while let Some(dir) = stack.pop() {
            let mut entries: Vec<PathBuf> = match std::fs::read_dir(&dir) {
                Ok(rd) => rd.filter_map(|e| e.ok().map(|e| e.path())).collect(),
                Err(e) => {
                    self.errors.push(CliError::at(&dir, e));
                    continue;
                }
            };
            entries.sort();
            let mut subdirs = Vec::new();
            for path in entries {
                // `metadata` follows links: a link to a folder is walked, a link to a file
                // is that file.
                let m = match std::fs::metadata(&path) {
                    Ok(m) => m,
                    Err(_) => {
                        if has_extension(&path, self.extensions) {
                            note(&path, "broken symbolic link or unreadable entry");
                        }
                        continue;
                    }
                };
                if m.is_dir() {
                    if self.first_visit(&m) {
                        subdirs.push(path);
                    }
                } else if has_extension(&path, self.extensions) {
                    if !m.is_file() {
                        note(&path, not_regular(&m.file_type()));
                    } else if self.first_visit(&m) {
                        self.files.push(path);
                    }
                }
            }
            // Reversed so that the stack pops them in sorted order.
            stack.extend(subdirs.into_iter().rev());
        }
    }
}

fn note(path: &Path, why: &str) {
    eprintln!("note: skipping {}: {why}", path.display());
}

#[cfg(unix)]
fn file_id(m: &std::fs::Metadata) -> (u64, u64) {
    use std::os::unix::fs::MetadataExt;
    (m.dev(), m.ino())
}

/// Without inode numbers no identity is known; every path counts as new (cycles through
/// links cannot be told apart there, but such platforms lack `l -> .` links too).
#[cfg(not(unix))]
fn file_id(_m: &std::fs::Metadata) -> (u64, u64) {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    (
        u64::MAX,
        NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
    )
}

fn not_regular(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "not a regular file (a FIFO)";
        }
        if t.is_socket() {
            return "not a regular file (a socket)";
        }
        if t.is_block_device() || t.is_char_device() {
            return "not a regular file (a device)";
        }
    }
    let _ = t;
    "not a regular file"
}

fn has_extension(path: &Path, extensions: &[&str]) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| extensions.iter().any(|x| x.eq_ignore_ascii_case(e)))
}

/// The largest text input (`plan`'s map and scenario files) read into memory.
pub(crate) const MAX_TEXT_BYTES: u64 = 256 << 20;

/// Reads a regular text file of at most [`MAX_TEXT_BYTES`], naming the path in every error.
pub(crate) fn read_text(path: &Path) -> Result<String, CliError> {
    let file = std::fs::File::open(path).map_err(|e| CliError::at(path, e))?;
    let meta = file.metadata().map_err(|e| CliError::at(path, e))?;
    if !meta.is_file() {
        return Err(CliError::at(path, not_regular(&meta.file_type())));
    }
    if meta.len() > MAX_TEXT_BYTES {
        return Err(CliError::at(
            path,
            format!(
                "file of {} bytes is over the {MAX_TEXT_BYTES}-byte limit for text inputs",
                meta.len()
            ),
        ));
    }
    let mut text = String::new();
    file.take(MAX_TEXT_BYTES)
        .read_to_string(&mut text)
        .map_err(|e| CliError::at(path, e))?;
    Ok(text)
}

/// The most bytes an image file within `max_pixels` can sensibly take: plain (ASCII) PNM is
/// the largest form (up to 18 bytes a pixel for 16-bit RGB), plus room for metadata.
fn max_file_bytes(max_pixels: u64) -> u64 {
    max_pixels.saturating_mul(24).saturating_add(64 << 20)
}

/// Reads and decodes an image of at most `max_pixels` pixels (width × height, from the header,
/// before any pixel is decoded), naming the path in every error. PNG and PNM are decoded
/// from the file as a stream; a JPEG (compressed, so small next to its pixels) is read into
/// memory first, to check that it is complete.
pub(crate) fn load_image(path: &Path, max_pixels: u64) -> Result<DynamicImage, CliError> {
    let at = |e: &dyn std::fmt::Display| CliError::at(path, e);
    let mut file = std::fs::File::open(path).map_err(|e| at(&e))?;
    let meta = file.metadata().map_err(|e| at(&e))?;
    if !meta.is_file() {
        return Err(at(&not_regular(&meta.file_type())));
    }
    let cap = max_file_bytes(max_pixels);
    if meta.len() > cap {
        return Err(at(&format!(
            "file of {} bytes is larger than an image within the pixel budget of \
             {max_pixels} can be ({cap} bytes; raise --max-pixels)",
            meta.len()
        )));
    }
    let mut head = Vec::with_capacity(16);
    (&mut file)
        .take(16)
        .read_to_end(&mut head)
        .map_err(|e| at(&e))?;
    let format = image::guess_format(&head).map_err(|_| at(&NOT_AN_IMAGE))?;
    if format == ImageFormat::Jpeg {
        let mut bytes = head;
        file.take(cap).read_to_end(&mut bytes).map_err(|e| at(&e))?;
        return decode_image(&bytes, max_pixels).map_err(|m| at(&m));
    }
    file.seek(SeekFrom::Start(0)).map_err(|e| at(&e))?;
    decode_with(std::io::BufReader::new(file), format, max_pixels).map_err(|m| at(&m))
}

const NOT_AN_IMAGE: &str = "not a PNG, JPEG or PNM image";

/// Decodes an in-memory image within the pixel budget; the error is the message for the user.
pub(crate) fn decode_image(bytes: &[u8], max_pixels: u64) -> Result<DynamicImage, String> {
    let format = image::guess_format(bytes).map_err(|_| NOT_AN_IMAGE.to_string())?;
    if format == ImageFormat::Jpeg && !jpeg_is_complete(bytes) {
        return Err("JPEG is truncated (no end-of-image marker after its last scan)".into());
    }
    decode_with(Cursor::new(bytes), format, max_pixels)
}

/// Width × height within the budget, else the message for the user.
fn check_budget(w: u32, h: u32, max_pixels: u64) -> Result<u64, String> {
    let pixels = u64::from(w) * u64::from(h);
    if pixels == 0 {
        return Err(format!("image is {w}x{h}: no pixels"));
    }
    if pixels > max_pixels {
        return Err(format!(
            "image is {w}x{h} = {pixels} pixels, over this subcommand's budget of \
             {max_pixels} (raise --max-pixels)"
        ));
    }
    Ok(pixels)
}

/// Reads the header's size, checks the budget, then decodes from the start again with the
/// decoder's allocations limited to what that size needs.
fn decode_with<R: BufRead + Seek>(
    mut r: R,
    format: ImageFormat,
    max_pixels: u64,
) -> Result<DynamicImage, String> {
    let (w, h) = ImageReader::with_format(&mut r, format)
        .into_dimensions()
        .map_err(|e| e.to_string())?;
    let pixels = check_budget(w, h, max_pixels)?;
    r.seek(SeekFrom::Start(0)).map_err(|e| e.to_string())?;
    let mut reader = ImageReader::with_format(r, format);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(w);
    limits.max_image_height = Some(h);
    // The decoded image (at most 16 bytes a pixel) plus the decoders' own buffers.
    limits.max_alloc = Some(pixels.saturating_mul(16).saturating_add(64 << 20));
    reader.limits(limits);
    reader.decode().map_err(|e| e.to_string())
}

/// Whether a JPEG stream's last start-of-scan marker (FF DA) is followed by an end-of-image
/// marker (FF D9). Entropy-coded data escapes every FF byte (FF 00, or a restart marker
/// FF D0–D7), so neither marker can appear inside a scan.
fn jpeg_is_complete(bytes: &[u8]) -> bool {
    let Some(sos) = bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]) else {
        return false;
    };
    bytes[sos..].windows(2).any(|w| w == [0xFF, 0xD9])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png_bytes(w: u32, h: u32) -> Vec<u8> {
        let img = image::RgbImage::from_fn(w, h, |x, y| image::Rgb([x as u8, y as u8, 7]));
        let mut out = Vec::new();
        img.write_to(&mut Cursor::new(&mut out), ImageFormat::Png)
            .unwrap();
        out
    }

    fn jpeg_bytes(w: u32, h: u32) -> Vec<u8> {
        let img = image::RgbImage::from_fn(w, h, |x, y| {
            image::Rgb([(x * 3) as u8, (y * 5) as u8, (x ^ y) as u8])
        });
        let mut out = Vec::new();
        img.write_to(&mut Cursor::new(&mut out), ImageFormat::Jpeg)
            .unwrap();
        out
    }

    #[test]
    fn decodes_within_budget() {
        let img = decode_image(&png_bytes(40, 30), 1200).unwrap();
        assert_eq!((img.width(), img.height()), (40, 30));
        assert!(decode_image(&jpeg_bytes(40, 30), 1200).is_ok());
    }

    #[test]
    fn refuses_over_budget_from_the_header() {
        let e = decode_image(&png_bytes(40, 30), 1199).unwrap_err();
        assert!(e.contains("40x30 = 1200 pixels"), "{e}");
        assert!(e.contains("--max-pixels"), "{e}");
    }

    /// CRC-32 (ISO-HDLC) of a PNG chunk's type and data, bit by bit.
    fn crc32(data: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in data {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 == 1 {
                    (c >> 1) ^ 0xEDB8_8320
                } else {
                    c >> 1
                };
            }
        }
        !c
    }

    /// Small files declaring huge images are refused from their header, before any pixel
    /// buffer is allocated (the decoder would otherwise be asked for 30 GB).
    #[test]
    fn refuses_a_tiny_file_declaring_a_huge_image() {
        let mut png = png_bytes(1, 1);
        png[16..20].copy_from_slice(&100_000u32.to_be_bytes());
        png[20..24].copy_from_slice(&100_000u32.to_be_bytes());
        let crc = crc32(&png[12..29]);
        png[29..33].copy_from_slice(&crc.to_be_bytes());
        let e = decode_image(&png, SHRINKING_MAX_PIXELS).unwrap_err();
        assert!(e.contains("100000x100000 = 10000000000 pixels"), "{e}");
        let e = decode_image(b"P6\n100000 100000\n255\n", SHRINKING_MAX_PIXELS).unwrap_err();
        assert!(e.contains("10000000000 pixels"), "{e}");
    }

    #[test]
    fn refuses_a_truncated_jpeg() {
        // Large enough that the cuts fall inside the entropy-coded scan, where the decoder
        // itself reports nothing and fills the rest grey.
        let full = jpeg_bytes(320, 240);
        assert!(jpeg_is_complete(&full));
        for cut in [full.len() / 2, full.len() - 2, full.len() * 3 / 4] {
            let e = decode_image(&full[..cut], 1 << 20).unwrap_err();
            assert!(e.contains("truncated"), "cut at {cut}: {e}");
        }
    }

    #[test]
    fn refuses_a_truncated_png() {
        let full = png_bytes(200, 100);
        for cut in [8, 33, full.len() / 2, full.len() - 13] {
            assert!(decode_image(&full[..cut], 1 << 20).is_err(), "cut at {cut}");
        }
    }

    #[test]
    fn refuses_unknown_and_empty_input() {
        assert!(decode_image(b"", 100).is_err());
        assert!(decode_image(b"hello world", 100).is_err());
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]

        /// Arbitrary bytes, and valid images with arbitrary bytes overwritten, never panic and
        /// never decode more pixels than the budget.
        #[test]
        fn any_bytes_decode_or_fail_within_budget(
            bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..256),
            which in 0usize..3,
            edits in proptest::collection::vec((0usize..4096, proptest::num::u8::ANY), 0..8),
        ) {
            let mut data = match which {
                0 => bytes,
                1 => png_bytes(17, 9),
                _ => jpeg_bytes(17, 9),
            };
            for (at, v) in edits {
                if !data.is_empty() {
                    let i = at % data.len();
                    data[i] = v;
                }
            }
            if let Ok(img) = decode_image(&data, 4096) {
                proptest::prop_assert!(u64::from(img.width()) * u64::from(img.height()) <= 4096);
            }
        }
    }
}
