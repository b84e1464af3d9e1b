//! Readers for the MovingAI grid benchmark formats (Sturtevant 2012): `.map` files and
//! `.scen` scenario files.
//!
//! Terrain rules of the format: `.` and `G` are ground, `@` and `O` are out of bounds, `T` is a
//! tree (blocked), `S` is swamp (passable from ground), `W` is water (traversable, but not
//! passable from ground: a move may not cross between water and land). Scenario coordinates are
//! 0-based with `x` = column, `y` = row.

use crate::grid::{FREE, GridError, OCCUPIED, OccupancyGrid};
use nalgebra::Point2;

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
    /// A scenario line does not have nine tab-separated fields, or one does not parse.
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

/// A MovingAI map: `width × height` tiles, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MovingAiMap {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Row-major tiles.
    pub tiles: Vec<Tile>,
}

impl MovingAiMap {
    /// Parses a `.map` file's text.
    ///
    /// # Errors
    /// [`MovingAiError`] naming the line: bad header, unknown tile, wrong row length or count.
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
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim_end()));
        let mut header = |key: &'static str| -> Result<(usize, String), MovingAiError> {
            let (n, l) = lines
                .next()
                .ok_or_else(|| err(0, MovingAiErrorKind::Header(key)))?;
            let mut parts = l.split_whitespace();
            if parts.next() != Some(key) {
                return Err(err(n, MovingAiErrorKind::Header(key)));
            }
            Ok((n, parts.next().unwrap_or("").to_string()))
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
        header("map")?;
        if width == 0 || height == 0 {
            return Err(err(
                hl,
                MovingAiErrorKind::Header("non-zero height and width"),
            ));
        }
        let mut tiles = Vec::with_capacity(width * height);
        let mut rows = 0;
        let mut last_line = wl;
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
            let before = tiles.len();
            for c in l.chars() {
                tiles.push(Tile::from_char(c).ok_or_else(|| err(n, MovingAiErrorKind::Tile(c)))?);
            }
            if tiles.len() - before != width {
                return Err(err(
                    n,
                    MovingAiErrorKind::RowLength {
                        expected: width,
                        actual: tiles.len() - before,
                    },
                ));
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

    /// The tile at column `x`, row `y`.
    #[must_use]
    pub fn tile(&self, x: usize, y: usize) -> Option<Tile> {
        (x < self.width && y < self.height).then(|| self.tiles[y * self.width + x])
    }

    /// An occupancy grid with passable tiles [`FREE`] and blocked ones [`OCCUPIED`]
    /// (the water/land rule is not representable there; planners that need it use the map).
    ///
    /// # Errors
    /// [`GridError::BadResolution`].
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

/// Parses a `.scen` file (`version 1` header optional, then tab-separated lines).
///
/// # Errors
/// [`MovingAiError`] naming the line of the first malformed scenario.
///
/// ```
/// use beobot_map::movingai::parse_scenarios;
/// let s = parse_scenarios("version 1\n0\tm.map\t4\t4\t0\t1\t2\t3\t2.82842712\n")?;
/// assert_eq!(s[0].start, (0, 1));
/// assert_eq!(s[0].goal, (2, 3));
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
        let f: Vec<&str> = line.split('\t').collect();
        if f.len() != 9 {
            return Err(err(
                n,
                MovingAiErrorKind::Field("expected 9 tab-separated fields"),
            ));
        }
        let num = |s: &str, what: &'static str| -> Result<usize, MovingAiError> {
            s.trim()
                .parse()
                .map_err(|_| err(n, MovingAiErrorKind::Field(what)))
        };
        let sc = Scenario {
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
        assert_eq!(e.line, 1);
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
