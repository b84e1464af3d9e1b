//! The PGM images of `map_server` maps (`P5` with 8- or 16-bit pixels, `P2`), decoded
//! with the cell limit checked before allocating.

use super::{RosMapError, RosMapErrorKind};
use crate::grid::checked_cells;

/// A decoded grey image: `width × height` values of at most `maxval`, row 0 at the top.
pub(super) struct Pgm {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) maxval: u16,
    pub(super) pixels: Vec<u16>,
}

/// Reads one whitespace-separated header token, skipping `#` comments.
fn header_token<'a>(data: &'a [u8], pos: &mut usize) -> Option<&'a [u8]> {
    loop {
        while *pos < data.len() && data[*pos].is_ascii_whitespace() {
            *pos += 1;
        }
        if *pos < data.len() && data[*pos] == b'#' {
            while *pos < data.len() && data[*pos] != b'\n' {
                *pos += 1;
            }
            continue;
        }
        break;
    }
    let start = *pos;
    while *pos < data.len() && !data[*pos].is_ascii_whitespace() && data[*pos] != b'#' {
        *pos += 1;
    }
    (*pos > start).then(|| &data[start..*pos])
}

fn header_number(data: &[u8], pos: &mut usize, what: &'static str) -> Result<usize, RosMapError> {
    let tok = header_token(data, pos).ok_or(RosMapErrorKind::BadImage(what))?;
    std::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| RosMapErrorKind::BadImage(what).into())
}

pub(super) fn decode_pgm(data: &[u8], max_cells: usize) -> Result<Pgm, RosMapError> {
    let binary = match data.get(..2) {
        Some(b"P5") => true,
        Some(b"P2") => false,
        _ => return Err(RosMapErrorKind::BadImage("not a PGM (P5 or P2)").into()),
    };
    let mut pos = 2;
    let width = header_number(data, &mut pos, "bad width")?;
    let height = header_number(data, &mut pos, "bad height")?;
    let maxval = header_number(data, &mut pos, "bad maxval")?;
    if !(1..=65535).contains(&maxval) {
        return Err(RosMapErrorKind::BadImage("maxval not within 1-65535").into());
    }
    let n = checked_cells(width, height, max_cells)?;
    let maxval = maxval as u16;
    let mut pixels = Vec::new();
    if binary {
        // Exactly one whitespace byte separates the header from the raster.
        if pos >= data.len() || !data[pos].is_ascii_whitespace() {
            return Err(RosMapErrorKind::BadImage("no raster after the header").into());
        }
        pos += 1;
        let bytes = if maxval < 256 { 1 } else { 2 };
        let raster = &data[pos..];
        let available = raster.len() / bytes;
        if available < n {
            return Err(RosMapErrorKind::Truncated {
                expected: n,
                actual: available,
            }
            .into());
        }
        pixels.reserve_exact(n);
        if bytes == 1 {
            pixels.extend(raster[..n].iter().map(|&b| u16::from(b)));
        } else {
            pixels.extend(
                raster[..2 * n]
                    .chunks_exact(2)
                    .map(|c| u16::from_be_bytes([c[0], c[1]])),
            );
        }
        let rest = &raster[n * bytes..];
        let extra = rest.iter().filter(|b| !b.is_ascii_whitespace()).count();
        if extra > 0 {
            return Err(RosMapErrorKind::TrailingData(rest.len()).into());
        }
    } else {
        for _ in 0..n {
            let Some(tok) = header_token(data, &mut pos) else {
                return Err(RosMapErrorKind::Truncated {
                    expected: n,
                    actual: pixels.len(),
                }
                .into());
            };
            let v: u16 = std::str::from_utf8(tok)
                .ok()
                .and_then(|s| s.parse().ok())
                .filter(|&v| v <= maxval)
                .ok_or(RosMapErrorKind::BadImage("pixel value not within 0-maxval"))?;
            pixels.push(v);
        }
        if header_token(data, &mut pos).is_some() {
            return Err(RosMapErrorKind::TrailingData(data.len() - pos).into());
        }
    }
    Ok(Pgm {
        width,
        height,
        maxval,
        pixels,
    })
}
