//! Readers for the MovingAI grid benchmark formats (Sturtevant 2012): `.map` files and
//! `.scen` scenario files.
//!
//! Terrain rules of the format: `.` and `G` are ground, `@` and `O` are out of bounds, `T` is a
//! tree (blocked), `S` is swamp (passable from ground), `W` is water (traversable, but not
//! passable from ground: a move may not cross between water and land). Scenario coordinates are
//! 0-based with `x` = column, `y` = row.
//!
//! Limits: a map may have at most [`DEFAULT_MAX_CELLS`] tiles ([`MovingAiMap::parse_with_limit`]
//! sets another bound). The header's size is checked (overflow included) before anything is
//! allocated, and storage grows with the rows actually read, so a short file declaring a huge
//! map costs no more than its own length. Every error names its 1-based line.

use crate::grid::{FREE, GridError, MAX_CELLS, OCCUPIED, OccupancyGrid};
use nalgebra::Point2;

/// Most tiles [`MovingAiMap::parse`] accepts: [`MAX_CELLS`]
/// (2²⁷), the most an [`OccupancyGrid`] may hold.
pub const DEFAULT_MAX_CELLS: usize = MAX_CELLS;

/// One map tile.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Tile {
    /// `.` or `G`: passable ground.
    Ground,
    /// `S`: swamp, passable and reachable from ground.
    Swamp,
    /// `W`: water, traversable only from other water.
    Water,
    /// `T`: tree, blocked.
    Tree,
    /// `@` or `O`: out of bounds, blocked.
    OutOfBounds,
}

impl Tile {
    /// The tile for a map character, `None` if the format does not define it.
    #[must_use]
    pub fn from_char(c: char) -> Option<Self> {
        Some(match c {
            '.' | 'G' => Self::Ground,
            'S' => Self::Swamp,
            'W' => Self::Water,
            'T' => Self::Tree,
            '@' | 'O' => Self::OutOfBounds,
            _ => return None,
        })
    }

    /// Whether an agent may stand on the tile.
    #[must_use]
    pub fn is_passable(self) -> bool {
        !matches!(self, Self::Tree | Self::OutOfBounds)
    }

    /// Whether a move from `self` to `other` is allowed by the terrain rules (both passable,
    /// and not between water and land).
    #[must_use]
    pub fn can_move_to(self, other: Self) -> bool {
        self.is_passable() && other.is_passable() && (self == Self::Water) == (other == Self::Water)
    }
}

/// What went wrong reading a MovingAI file, with the 1-based line number.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {kind}")]
pub struct MovingAiError {
    /// 1-based line of the input where the problem was found.
    pub line: usize,
    /// The problem.
    pub kind: MovingAiErrorKind,
}

/// The kinds of MovingAI parse failure.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum MovingAiErrorKind {
    /// A header line (`type`, `height`, `width`, `map`, `version`) is missing or malformed.
    #[error("bad header: expected {0}")]
    Header(&'static str),
    /// The header declares more than the allowed number of tiles (or `width × height`
    /// overflows).
    #[error("map {width}x{height} exceeds the limit of {max_cells} tiles")]
    TooLarge {
        /// Declared width.
        width: usize,
        /// Declared height.
        height: usize,
        /// The limit.
        max_cells: usize,
    },
    /// A map row has the wrong length.
    #[error("row has {actual} tiles, expected {expected}")]
    RowLength {
        /// The declared width.
        expected: usize,
        /// Tiles found.
        actual: usize,
    },
    /// The file ends before all declared rows.
    #[error("map has {actual} rows, expected {expected}")]
    RowCount {
        /// The declared height.
        expected: usize,
        /// Rows found.
        actual: usize,
    },
    /// A character the format does not define.
    #[error("unknown tile character {0:?}")]
    Tile(char),
    /// A scenario line does not have nine tab-separated fields.
    #[error("expected 9 tab-separated fields, found {found}")]
    FieldCount {
        /// Fields found on the line.
        found: usize,
    },
    /// A scenario field does not parse; names the field.
    #[error("bad scenario field: {0}")]
    Field(&'static str),
    /// A scenario point lies outside its map.
    #[error("point ({x}, {y}) outside the {width}x{height} map")]
    OutOfMap {
        /// Column.
        x: usize,
        /// Row.
        y: usize,
        /// Map width.
        width: usize,
        /// Map height.
        height: usize,
    },
}

fn err(line: usize, kind: MovingAiErrorKind) -> MovingAiError {
    MovingAiError { line, kind }
}

/// A MovingAI map: `width × height` tiles, row-major. The fields are public; code that builds
/// one by hand keeps `tiles.len() == width * height` ([`MovingAiMap::tile`] returns `None`
/// where it does not hold). Deserialisation (feature `serde`) checks it.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "MapData"))]
pub struct MovingAiMap {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Row-major tiles.
    pub tiles: Vec<Tile>,
}

/// The serialised fields of a [`MovingAiMap`], checked on load.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct MapData {
    width: usize,
    height: usize,
    tiles: Vec<Tile>,
}

#[cfg(feature = "serde")]
impl TryFrom<MapData> for MovingAiMap {
    type Error = GridError;

    fn try_from(d: MapData) -> Result<Self, GridError> {
        let n = crate::grid::checked_cells(d.width, d.height, DEFAULT_MAX_CELLS)?;
        if d.tiles.len() != n {
            return Err(GridError::CellCount {
                expected: n,
                actual: d.tiles.len(),
            });
        }
        Ok(Self {
            width: d.width,
            height: d.height,
            tiles: d.tiles,
        })
    }
}

impl MovingAiMap {
    /// Parses a `.map` file's text, with at most [`DEFAULT_MAX_CELLS`] tiles.
    ///
    /// # Errors
    /// [`MovingAiError`] naming the 1-based line: bad header, too large, unknown tile, wrong
    /// row length or count.
    ///
    /// ```
    /// use beobot_map::movingai::{MovingAiMap, Tile};
    /// let m = MovingAiMap::parse("type octile\nheight 2\nwidth 3\nmap\n..@\nTSW\n")?;
    /// assert_eq!((m.width, m.height), (3, 2));
    /// assert_eq!(m.tile(2, 0), Some(Tile::OutOfBounds));
    /// assert_eq!(m.tile(2, 1), Some(Tile::Water));
    /// # Ok::<(), beobot_map::movingai::MovingAiError>(())
    /// ```
    pub fn parse(text: &str) -> Result<Self, MovingAiError> {
        Self::parse_with_limit(text, DEFAULT_MAX_CELLS)
    }

    /// [`parse`](Self::parse) with another bound on `width × height`.
    ///
    /// # Errors
    /// As [`parse`](Self::parse); [`MovingAiErrorKind::TooLarge`] names the height line.
    pub fn parse_with_limit(text: &str, max_cells: usize) -> Result<Self, MovingAiError> {
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim_end()));
        // A header missing at the end of the file is reported on the line after the last.
        let mut next_line = 1;
        let mut header = |key: &'static str| -> Result<(usize, String), MovingAiError> {
            let (n, l) = lines
                .next()
                .ok_or_else(|| err(next_line, MovingAiErrorKind::Header(key)))?;
            next_line = n + 1;
            let mut parts = l.split_whitespace();
            if parts.next() != Some(key) {
                return Err(err(n, MovingAiErrorKind::Header(key)));
            }
            let value = parts.next().unwrap_or("").to_string();
            if parts.next().is_some() {
                return Err(err(n, MovingAiErrorKind::Header(key)));
            }
            Ok((n, value))
        };
        header("type")?;
        let (hl, h) = header("height")?;
        let height: usize = h
            .parse()
            .map_err(|_| err(hl, MovingAiErrorKind::Header("height N")))?;
        let (wl, w) = header("width")?;
        let width: usize = w
            .parse()
            .map_err(|_| err(wl, MovingAiErrorKind::Header("width N")))?;
        let (ml, _) = header("map")?;
        if width == 0 || height == 0 {
            return Err(err(
                if height == 0 { hl } else { wl },
                MovingAiErrorKind::Header("non-zero height and width"),
            ));
        }
        let total = width
            .checked_mul(height)
            .filter(|&n| n <= max_cells)
            .ok_or_else(|| {
                err(
                    hl,
                    MovingAiErrorKind::TooLarge {
                        width,
                        height,
                        max_cells,
                    },
                )
            })?;
        // Grow with the rows that arrive, never from the header alone.
        let mut tiles = Vec::with_capacity(total.min(1 << 16));
        let mut rows = 0;
        let mut last_line = ml;
        for (n, l) in lines {
            last_line = n;
            if rows == height {
                if l.trim().is_empty() {
                    continue;
                }
                return Err(err(
                    n,
                    MovingAiErrorKind::RowCount {
                        expected: height,
                        actual: rows + 1,
                    },
                ));
            }
            let actual = l.chars().count();
            if actual != width {
                return Err(err(
                    n,
                    MovingAiErrorKind::RowLength {
                        expected: width,
                        actual,
                    },
                ));
            }
            for c in l.chars() {
                tiles.push(Tile::from_char(c).ok_or_else(|| err(n, MovingAiErrorKind::Tile(c)))?);
            }
            rows += 1;
        }
        if rows != height {
            return Err(err(
                last_line,
                MovingAiErrorKind::RowCount {
                    expected: height,
                    actual: rows,
                },
            ));
        }
        Ok(Self {
            width,
            height,
            tiles,
        })
    }

    /// The tile at column `x`, row `y` (`None` outside the map).
    #[must_use]
    pub fn tile(&self, x: usize, y: usize) -> Option<Tile> {
        if x >= self.width || y >= self.height {
            return None;
        }
        // Checked: the fields are public and may disagree with each other.
        let i = y.checked_mul(self.width)?.checked_add(x)?;
        self.tiles.get(i).copied()
    }

    /// An occupancy grid with passable tiles [`FREE`] and blocked ones [`OCCUPIED`]
    /// (the water/land rule is not representable there; planners that need it use the map).
    ///
    /// # Errors
    /// [`GridError::BadResolution`], and the size errors of [`OccupancyGrid::from_cells`]
    /// (for a hand-built map whose fields disagree).
    pub fn to_occupancy_grid(&self, resolution: f32) -> Result<OccupancyGrid, GridError> {
        let cells = self
            .tiles
            .iter()
            .map(|t| if t.is_passable() { FREE } else { OCCUPIED })
            .collect();
        OccupancyGrid::from_cells(self.width, self.height, resolution, Point2::origin(), cells)
    }
}

/// One benchmark problem of a `.scen` file.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Scenario {
    /// 1-based line of the `.scen` text the scenario was read from (for messages about it:
    /// not its index, since the `version` line and blank lines take lines too).
    pub line: usize,
    /// Difficulty bucket.
    pub bucket: u32,
    /// Map file name as written in the scenario.
    pub map: String,
    /// Map width declared by the scenario.
    pub map_width: usize,
    /// Map height declared by the scenario.
    pub map_height: usize,
    /// Start `(x = column, y = row)`.
    pub start: (usize, usize),
    /// Goal `(x = column, y = row)`.
    pub goal: (usize, usize),
    /// Optimal octile length without corner cutting, in cells.
    pub optimal_length: f64,
}

/// Parses a `.scen` file (`version 1` header optional, then tab-separated lines; blank lines
/// are skipped). Each [`Scenario`] records its own line.
///
/// # Errors
/// [`MovingAiError`] naming the 1-based line of the first malformed scenario and, for a
/// field that does not parse, the field.
///
/// ```
/// use beobot_map::movingai::parse_scenarios;
/// let s = parse_scenarios("version 1\n0\tm.map\t4\t4\t0\t1\t2\t3\t2.82842712\n")?;
/// assert_eq!(s[0].start, (0, 1));
/// assert_eq!(s[0].goal, (2, 3));
/// assert_eq!(s[0].line, 2);
/// # Ok::<(), beobot_map::movingai::MovingAiError>(())
/// ```
pub fn parse_scenarios(text: &str) -> Result<Vec<Scenario>, MovingAiError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let line = line.trim_end_matches(['\r', '\n']);
        if line.trim().is_empty() || (n == 1 && line.starts_with("version")) {
            continue;
        }
        // At most 10 pieces: a line of a million tabs costs no more than ten fields.
        let f: Vec<&str> = line.splitn(10, '\t').collect();
        if f.len() != 9 {
            let found = if f.len() == 10 {
                line.split('\t').count()
            } else {
                f.len()
            };
            return Err(err(n, MovingAiErrorKind::FieldCount { found }));
        }
        let num = |s: &str, what: &'static str| -> Result<usize, MovingAiError> {
            s.trim()
                .parse()
                .map_err(|_| err(n, MovingAiErrorKind::Field(what)))
        };
        let sc = Scenario {
            line: n,
            bucket: f[0]
                .trim()
                .parse()
                .map_err(|_| err(n, MovingAiErrorKind::Field("bucket")))?,
            map: f[1].to_string(),
            map_width: num(f[2], "map width")?,
            map_height: num(f[3], "map height")?,
            start: (num(f[4], "start x")?, num(f[5], "start y")?),
            goal: (num(f[6], "goal x")?, num(f[7], "goal y")?),
            optimal_length: f[8]
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| err(n, MovingAiErrorKind::Field("optimal length")))?,
        };
        for (x, y) in [sc.start, sc.goal] {
            if x >= sc.map_width || y >= sc.map_height {
                return Err(err(
                    n,
                    MovingAiErrorKind::OutOfMap {
                        x,
                        y,
                        width: sc.map_width,
                        height: sc.map_height,
                    },
                ));
            }
        }
        out.push(sc);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_line() {
        let e = MovingAiMap::parse("type octile\nheight 2\nwidth 3\nmap\n...\n..\n").unwrap_err();
        assert_eq!(
            e,
            err(
                6,
                MovingAiErrorKind::RowLength {
                    expected: 3,
                    actual: 2
                }
            )
        );
        let e = MovingAiMap::parse("type octile\nheight 2\nwidth 3\nmap\n.x.\n").unwrap_err();
        assert_eq!(e, err(5, MovingAiErrorKind::Tile('x')));
        let e = MovingAiMap::parse("type octile\nheight 3\nwidth 1\nmap\n.\n").unwrap_err();
        assert_eq!(
            e.kind,
            MovingAiErrorKind::RowCount {
                expected: 3,
                actual: 1
            }
        );
        let e = MovingAiMap::parse("type octile\nwidth 3\n").unwrap_err();
        assert_eq!(e, err(2, MovingAiErrorKind::Header("height")));
        let e = parse_scenarios("version 1\n0\tm\t4\t4\t0\t1\t9\t3\t2.8\n").unwrap_err();
        assert_eq!(e.line, 2);
        let e = parse_scenarios("0\tm\t4\t4\t0\t1\n").unwrap_err();
        assert_eq!(e, err(1, MovingAiErrorKind::FieldCount { found: 6 }));
    }

    #[test]
    fn terrain_rules() {
        use Tile::*;
        assert!(Ground.can_move_to(Swamp));
        assert!(Water.can_move_to(Water));
        assert!(!Ground.can_move_to(Water));
        assert!(!Ground.can_move_to(Tree));
        assert!(!OutOfBounds.can_move_to(OutOfBounds));
    }

    #[test]
    fn grid_conversion() {
        let m = MovingAiMap::parse("type octile\nheight 1\nwidth 4\nmap\n.@TG\n").unwrap();
        let g = m.to_occupancy_grid(1.0).unwrap();
        assert_eq!(g.cells(), &[FREE, OCCUPIED, OCCUPIED, FREE]);
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn parsers_never_panic(text in "(?s).{0,300}") {
            let _ = MovingAiMap::parse(&text);
            let _ = parse_scenarios(&text);
        }

        #[test]
        fn written_maps_parse_back(w in 1usize..12, h in 1usize..12, seed in proptest::collection::vec(0u8..6, 144)) {
            let chars = ['.', 'G', '@', 'O', 'T', 'S'];
            let rows: Vec<String> = (0..h).map(|y| (0..w).map(|x| chars[seed[y * 12 + x] as usize]).collect()).collect();
            let text = format!("type octile\nheight {h}\nwidth {w}\nmap\n{}\n", rows.join("\n"));
            let m = MovingAiMap::parse(&text).unwrap();
            for (y, row) in rows.iter().enumerate() {
                for (x, &b) in row.as_bytes().iter().enumerate() {
                    let c = b as char;
                    prop_assert_eq!(m.tile(x, y), Tile::from_char(c));
                }
            }
        }
    }
}
