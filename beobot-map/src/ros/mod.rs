//! ROS maps: the `map_server` file pair (a PGM image and its YAML description, as written by
//! `map_saver`) and the cell values of `nav_msgs/OccupancyGrid`.
//!
//! **Reading** follows `map_server`: a pixel of shade `p` (0 black … 1 white) has occupancy
//! `occ = 1 − p` (or `p` with `negate: 1`); in the default `trinary` mode `occ >
//! occupied_thresh` is occupied, `occ < free_thresh` free and anything between unknown. `scale`
//! mode keeps the in-between values as partial occupancies (`(occ − free) / (occupied − free)`),
//! and `raw` mode takes pixel values 0–100 as percentages and 255 as unknown. The image's top
//! row is the map's far edge: PGM row 0 becomes grid row `height − 1`, and `origin` is the
//! pose of the lower-left pixel's corner, as in ROS.
//!
//! **Writing** follows `map_saver` (trinary): cells at most 25 % occupied are written 254,
//! cells at least 65 % occupied 0, everything else (unknown and the uncertain middle) 205, with
//! `occupied_thresh: 0.65` and `free_thresh: 0.196`. A grid of free, occupied and unknown cells
//! therefore reads back exactly.
//!
//! Our [`OccupancyGrid`] is axis-aligned, so a map whose origin yaw is not zero is refused
//! ([`RosMapErrorKind::Rotated`]) rather than silently mis-placed.
//!
//! No file access: the caller reads the YAML text and the image bytes (the YAML's `image` is a
//! path relative to the YAML file, see [`MapYaml::image_path`]).
//!
//! ```
//! use beobot_map::grid::{FREE, OCCUPIED, OccupancyGrid, UNKNOWN};
//! use beobot_map::ros::{decode_map, encode_map, MapYaml};
//! use nalgebra::Point2;
//!
//! let grid = OccupancyGrid::from_cells(3, 1, 0.05, Point2::new(-1.0, 2.0),
//!                                      vec![FREE, OCCUPIED, UNKNOWN])?;
//! let (yaml, pgm) = encode_map(&grid, "map.pgm")?;
//! let text = yaml.to_yaml();                  // what map_saver would write
//! let back = decode_map(&MapYaml::parse(&text)?, &pgm)?;
//! assert_eq!(back, grid);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::Point2;

use crate::grid::{FREE, GridError, MAX_CELLS, OCCUPIED, OccupancyGrid, UNKNOWN};

/// Largest YAML description accepted, bytes (real ones are a few hundred).
pub const MAX_YAML_BYTES: usize = 64 * 1024;

/// How pixel shades become occupancy (`mode:` in the YAML; `trinary` when absent).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum MapMode {
    /// Occupied, free or unknown by the two thresholds.
    #[default]
    Trinary,
    /// As trinary, but values between the thresholds are kept as partial occupancy.
    Scale,
    /// Pixel value = occupancy percentage (0–100); 255 = unknown.
    Raw,
}

impl MapMode {
    fn name(self) -> &'static str {
        match self {
            Self::Trinary => "trinary",
            Self::Scale => "scale",
            Self::Raw => "raw",
        }
    }
}

/// The YAML description of a `map_server` map.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MapYaml {
    /// The image file, relative to the YAML file unless absolute.
    pub image: String,
    /// Meters per pixel.
    pub resolution: f32,
    /// Pose `[x, y, yaw]` of the lower-left pixel's corner, meters and radians.
    pub origin: [f64; 3],
    /// Whether white means occupied.
    pub negate: bool,
    /// Occupancy above which a pixel is occupied, in [0, 1].
    pub occupied_thresh: f64,
    /// Occupancy below which a pixel is free, in [0, 1].
    pub free_thresh: f64,
    /// Interpretation of the shades.
    pub mode: MapMode,
}

/// What went wrong reading or writing a ROS map.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RosMapErrorKind {
    /// The YAML text is longer than [`MAX_YAML_BYTES`].
    YamlTooLarge(usize),
    /// A YAML line is not `key: value`.
    YamlSyntax {
        /// 1-based line.
        line: usize,
    },
    /// A key this format does not define.
    UnknownKey {
        /// 1-based line.
        line: usize,
        /// The key.
        key: String,
    },
    /// A required key is absent.
    MissingKey(&'static str),
    /// A key's value cannot be used.
    BadValue {
        /// The key.
        key: &'static str,
        /// The value as written.
        value: String,
        /// Why it is refused.
        reason: &'static str,
    },
    /// The origin yaw is not zero; [`OccupancyGrid`] has no rotation.
    Rotated(f64),
    /// The image is not a PGM (`P5` binary or `P2` text), or its header is malformed.
    BadImage(&'static str),
    /// The image ends before `width × height` pixels.
    Truncated {
        /// Pixels the header declares.
        expected: usize,
        /// Pixels present.
        actual: usize,
    },
    /// The image has data after its last pixel (other than whitespace).
    TrailingData(usize),
    /// A pixel value the mode cannot interpret (raw mode: 101–254).
    BadPixel {
        /// Column in the image (0 = left).
        col: usize,
        /// Row in the image (0 = top).
        row: usize,
        /// The value.
        value: u16,
    },
    /// A `nav_msgs/OccupancyGrid` cell value outside −1 and 0–100.
    BadCell {
        /// Row-major index.
        index: usize,
        /// The value.
        value: i8,
    },
    /// The map's size or geometry is refused by [`OccupancyGrid`].
    Grid(GridError),
}

/// A ROS map error.
#[derive(Debug, Clone, PartialEq)]
pub struct RosMapError {
    /// What went wrong.
    pub kind: RosMapErrorKind,
}

impl From<RosMapErrorKind> for RosMapError {
    fn from(kind: RosMapErrorKind) -> Self {
        Self { kind }
    }
}

impl From<GridError> for RosMapError {
    fn from(e: GridError) -> Self {
        RosMapErrorKind::Grid(e).into()
    }
}

impl fmt::Display for RosMapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use RosMapErrorKind as K;
        match &self.kind {
            K::YamlTooLarge(n) => {
                write!(f, "map YAML is {n} bytes, more than {MAX_YAML_BYTES}")
            }
            K::YamlSyntax { line } => write!(f, "map YAML line {line}: expected `key: value`"),
            K::UnknownKey { line, key } => write!(f, "map YAML line {line}: unknown key `{key}`"),
            K::MissingKey(k) => write!(f, "map YAML: missing key `{k}`"),
            K::BadValue { key, value, reason } => {
                write!(f, "map YAML: {key} = `{value}`: {reason}")
            }
            K::Rotated(yaw) => write!(
                f,
                "map origin yaw {yaw} rad is not 0; rotated maps are not supported"
            ),
            K::BadImage(why) => write!(f, "map image: {why}"),
            K::Truncated { expected, actual } => write!(
                f,
                "map image has {actual} of its {expected} pixels (truncated)"
            ),
            K::TrailingData(n) => write!(f, "map image has {n} bytes after its last pixel"),
            K::BadPixel { col, row, value } => {
                write!(
                    f,
                    "map image pixel ({col}, {row}) = {value}: not 0-100 or 255"
                )
            }
            K::BadCell { index, value } => {
                write!(f, "occupancy cell {index} = {value}: not -1 or 0-100")
            }
            K::Grid(e) => write!(f, "map geometry: {e}"),
        }
    }
}

impl std::error::Error for RosMapError {}

fn bad(key: &'static str, value: &str, reason: &'static str) -> RosMapError {
    RosMapErrorKind::BadValue {
        key,
        value: value.to_string(),
        reason,
    }
    .into()
}

fn unquote(v: &str) -> &str {
    let v = v.trim();
    for q in ['"', '\''] {
        if let Some(inner) = v.strip_prefix(q).and_then(|s| s.strip_suffix(q)) {
            return inner;
        }
    }
    v
}

/// Strips a `#` comment that is not inside quotes.
fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '#') => return &line[..i],
            _ => {}
        }
    }
    line
}

fn parse_f64(key: &'static str, v: &str) -> Result<f64, RosMapError> {
    let x: f64 = v.trim().parse().map_err(|_| bad(key, v, "not a number"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(bad(key, v, "not finite"))
    }
}

impl MapYaml {
    /// Parses the YAML description (the flat subset `map_server` writes and reads: one
    /// `key: value` per line, `#` comments, `origin` as a `[x, y, yaw]` list).
    ///
    /// Required keys: `image`, `resolution`, `origin`, `negate`, `occupied_thresh`,
    /// `free_thresh`; optional: `mode` (`trinary`, `scale`, `raw`). Unknown keys are refused by
    /// name.
    ///
    /// # Errors
    /// [`RosMapErrorKind::YamlTooLarge`], `YamlSyntax`, `UnknownKey`, `MissingKey`,
    /// `BadValue` (resolution not in the grid's range, thresholds outside [0, 1] or free above
    /// occupied, non-finite origin, negate not 0/1) and `Rotated`.
    pub fn parse(text: &str) -> Result<Self, RosMapError> {
        if text.len() > MAX_YAML_BYTES {
            return Err(RosMapErrorKind::YamlTooLarge(text.len()).into());
        }
        let mut image = None;
        let mut resolution = None;
        let mut origin = None;
        let mut negate = None;
        let mut occupied = None;
        let mut free = None;
        let mut mode = None;
        for (i, raw) in text.lines().enumerate() {
            let line = strip_comment(raw).trim();
            if line.is_empty() || line == "---" {
                continue;
            }
            let Some((key, value)) = line.split_once(':') else {
                return Err(RosMapErrorKind::YamlSyntax { line: i + 1 }.into());
            };
            let value = value.trim();
            match key.trim() {
                "image" => image = Some(unquote(value).to_string()),
                "resolution" => resolution = Some(parse_f64("resolution", value)?),
                "origin" => {
                    let inner = value
                        .strip_prefix('[')
                        .and_then(|s| s.strip_suffix(']'))
                        .ok_or_else(|| bad("origin", value, "expected [x, y, yaw]"))?;
                    let parts: Vec<&str> = inner.split(',').collect();
                    if parts.len() != 3 {
                        return Err(bad("origin", value, "expected three numbers [x, y, yaw]"));
                    }
                    let mut o = [0.0; 3];
                    for (slot, p) in o.iter_mut().zip(parts) {
                        *slot = parse_f64("origin", p)?;
                    }
                    origin = Some(o);
                }
                "negate" => {
                    negate = Some(match unquote(value) {
                        "0" | "false" => false,
                        "1" | "true" => true,
                        _ => return Err(bad("negate", value, "expected 0 or 1")),
                    });
                }
                "occupied_thresh" => occupied = Some(parse_f64("occupied_thresh", value)?),
                "free_thresh" => free = Some(parse_f64("free_thresh", value)?),
                "mode" => {
                    mode = Some(match unquote(value) {
                        "trinary" => MapMode::Trinary,
                        "scale" => MapMode::Scale,
                        "raw" => MapMode::Raw,
                        _ => return Err(bad("mode", value, "expected trinary, scale or raw")),
                    });
                }
                other => {
                    return Err(RosMapErrorKind::UnknownKey {
                        line: i + 1,
                        key: other.to_string(),
                    }
                    .into());
                }
            }
        }
        let yaml = Self {
            image: image.ok_or(RosMapErrorKind::MissingKey("image"))?,
            resolution: resolution.ok_or(RosMapErrorKind::MissingKey("resolution"))? as f32,
            origin: origin.ok_or(RosMapErrorKind::MissingKey("origin"))?,
            negate: negate.ok_or(RosMapErrorKind::MissingKey("negate"))?,
            occupied_thresh: occupied.ok_or(RosMapErrorKind::MissingKey("occupied_thresh"))?,
            free_thresh: free.ok_or(RosMapErrorKind::MissingKey("free_thresh"))?,
            mode: mode.unwrap_or_default(),
        };
        yaml.validate()?;
        Ok(yaml)
    }

    /// Checks the values [`MapYaml::parse`] checks (for a hand-built description).
    ///
    /// # Errors
    /// As [`MapYaml::parse`].
    pub fn validate(&self) -> Result<(), RosMapError> {
        if self.image.is_empty() {
            return Err(bad("image", "", "empty"));
        }
        let r = self.resolution;
        if !(r.is_finite()
            && (crate::grid::MIN_RESOLUTION_M..=crate::grid::MAX_RESOLUTION_M).contains(&r))
        {
            return Err(bad(
                "resolution",
                &r.to_string(),
                "not within [1e-6, 1e6] m",
            ));
        }
        for (key, t) in [
            ("occupied_thresh", self.occupied_thresh),
            ("free_thresh", self.free_thresh),
        ] {
            if !(0.0..=1.0).contains(&t) {
                return Err(bad(key, &t.to_string(), "not within [0, 1]"));
            }
        }
        if self.free_thresh > self.occupied_thresh {
            return Err(bad(
                "free_thresh",
                &self.free_thresh.to_string(),
                "above occupied_thresh",
            ));
        }
        let max = f64::from(crate::grid::MAX_COORDINATE_M);
        for v in &self.origin[..2] {
            if !(v.is_finite() && v.abs() <= max) {
                return Err(bad("origin", &v.to_string(), "not finite within ±1e7 m"));
            }
        }
        if self.origin[2] != 0.0 {
            return Err(RosMapErrorKind::Rotated(self.origin[2]).into());
        }
        Ok(())
    }

    /// The description as `map_saver` writes it.
    #[must_use]
    pub fn to_yaml(&self) -> String {
        let mut s = format!(
            "image: {}\nresolution: {:.6}\norigin: [{:.6}, {:.6}, {:.6}]\nnegate: {}\n\
             occupied_thresh: {}\nfree_thresh: {}\n",
            self.image,
            self.resolution,
            self.origin[0],
            self.origin[1],
            self.origin[2],
            u8::from(self.negate),
            self.occupied_thresh,
            self.free_thresh,
        );
        if self.mode != MapMode::Trinary {
            s.push_str(&format!("mode: {}\n", self.mode.name()));
        }
        s
    }

    /// Where the image is: [`MapYaml::image`] relative to the folder of the YAML file at
    /// `yaml_path` (absolute image paths are kept).
    #[must_use]
    pub fn image_path(&self, yaml_path: &Path) -> PathBuf {
        let image = Path::new(&self.image);
        if image.is_absolute() {
            image.to_path_buf()
        } else {
            yaml_path
                .parent()
                .unwrap_or_else(|| Path::new(""))
                .join(image)
        }
    }
}

/// Decodes a `map_server` map: the parsed YAML and the PGM file's bytes (`P5` with 8- or
/// 16-bit pixels, or `P2`). At most [`MAX_CELLS`] pixels, checked before allocating.
///
/// # Errors
/// [`RosMapErrorKind::BadImage`], `Truncated`, `TrailingData`, `BadPixel` (raw mode) and
/// `Grid`.
pub fn decode_map(yaml: &MapYaml, pgm: &[u8]) -> Result<OccupancyGrid, RosMapError> {
    decode_map_with_limit(yaml, pgm, MAX_CELLS)
}

/// [`decode_map`] with another bound on the pixel count.
///
/// # Errors
/// As [`decode_map`]; a larger image gets `Grid(GridError::TooLarge)`.
pub fn decode_map_with_limit(
    yaml: &MapYaml,
    pgm: &[u8],
    max_cells: usize,
) -> Result<OccupancyGrid, RosMapError> {
    yaml.validate()?;
    let img = decode_pgm(pgm, max_cells.min(MAX_CELLS))?;
    let (w, h) = (img.width, img.height);
    let maxval = f64::from(img.maxval);
    let span = yaml.occupied_thresh - yaml.free_thresh;
    let mut cells = vec![UNKNOWN; w * h];
    for row in 0..h {
        let grid_row = h - 1 - row;
        for col in 0..w {
            let p = img.pixels[row * w + col];
            let value = if yaml.mode == MapMode::Raw {
                match p {
                    0..=100 => f32::from(p) / 100.0,
                    255 => UNKNOWN,
                    _ => return Err(RosMapErrorKind::BadPixel { col, row, value: p }.into()),
                }
            } else {
                let shade = f64::from(p) / maxval;
                let occ = if yaml.negate { shade } else { 1.0 - shade };
                if occ > yaml.occupied_thresh {
                    OCCUPIED
                } else if occ < yaml.free_thresh {
                    FREE
                } else if yaml.mode == MapMode::Scale && span > 0.0 {
                    ((occ - yaml.free_thresh) / span) as f32
                } else {
                    UNKNOWN
                }
            };
            cells[grid_row * w + col] = value;
        }
    }
    let origin = Point2::new(yaml.origin[0] as f32, yaml.origin[1] as f32);
    Ok(OccupancyGrid::from_cells(
        w,
        h,
        yaml.resolution,
        origin,
        cells,
    )?)
}

/// Shade `map_saver` writes for a free cell.
pub const PGM_FREE: u8 = 254;
/// Shade `map_saver` writes for an occupied cell.
pub const PGM_OCCUPIED: u8 = 0;
/// Shade `map_saver` writes for an unknown (or uncertain) cell.
pub const PGM_UNKNOWN: u8 = 205;

/// Encodes a grid as `map_saver` does: a binary `P5` image and its description (trinary,
/// `occupied_thresh: 0.65`, `free_thresh: 0.196`, `image` set to `image_name`). Cells ≤ 0.25
/// are free, ≥ 0.65 occupied, the rest (unknown included) unknown.
///
/// # Errors
/// [`RosMapErrorKind::BadValue`] for an empty `image_name`.
pub fn encode_map(
    grid: &OccupancyGrid,
    image_name: &str,
) -> Result<(MapYaml, Vec<u8>), RosMapError> {
    let yaml = MapYaml {
        image: image_name.to_string(),
        resolution: grid.resolution(),
        origin: [f64::from(grid.origin().x), f64::from(grid.origin().y), 0.0],
        negate: false,
        occupied_thresh: 0.65,
        free_thresh: 0.196,
        mode: MapMode::Trinary,
    };
    yaml.validate()?;
    let (w, h) = (grid.width(), grid.height());
    let mut out = format!("P5\n# CREATOR: beobot-map {w} x {h}\n{w} {h}\n255\n").into_bytes();
    out.reserve(w * h);
    let cells = grid.cells();
    for row in (0..h).rev() {
        out.extend(cells[row * w..(row + 1) * w].iter().map(|&v| {
            let pct = (v * 100.0).round();
            if v < 0.0 {
                PGM_UNKNOWN
            } else if pct <= 25.0 {
                PGM_FREE
            } else if pct >= 65.0 {
                PGM_OCCUPIED
            } else {
                PGM_UNKNOWN
            }
        }));
    }
    Ok((yaml, out))
}

mod messages;
mod pgm;

pub use messages::{RosMapMetaData, RosOccupancyGrid, RosPoint, RosPose, RosQuaternion};
use pgm::decode_pgm;

#[cfg(test)]
mod tests;
