//! SCIP reply blocks: parsing, encoding (for simulators and round-trip tests), stream framing.

use super::{Param, Reply, ReplyBody, Scan, ScanKind, ScanRequest, Status, line_checksum};
use crate::error::{HwError, malformed};
use crate::stream::{Framer, Step};

/// Decodes `chars` as big-endian values of `width` 6-bit characters (char − 0x30), appending
/// to `out`.
///
/// # Errors
/// [`HwError::Malformed`] when the length is not a multiple of `width` (1..=4) or a byte is
/// outside 0x30..=0x6F.
///
/// # Example
/// ```
/// let mut v = Vec::new();
/// beobot_hw::scip::decode_values(b"CB", 2, &mut v)?;
/// beobot_hw::scip::decode_values(b"1Dh", 3, &mut v)?;
/// beobot_hw::scip::decode_values(b"m2@0", 4, &mut v)?;
/// assert_eq!(v, [1234, 5432, 16_000_000]); // the spec examples
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn decode_values(chars: &[u8], width: usize, out: &mut Vec<u32>) -> Result<(), HwError> {
    if !(1..=4).contains(&width) || !chars.len().is_multiple_of(width) {
        return Err(malformed("encoded value length"));
    }
    check_chars(chars)?;
    out.reserve(chars.len() / width);
    let d = |x: u8| u32::from(x - 0x30);
    match width {
        3 => out.extend(
            chars
                .chunks_exact(3)
                .map(|c| d(c[0]) << 12 | d(c[1]) << 6 | d(c[2])),
        ),
        2 => out.extend(chars.chunks_exact(2).map(|c| d(c[0]) << 6 | d(c[1]))),
        _ => out.extend(
            chars
                .chunks_exact(width)
                .map(|c| c.iter().fold(0, |v, &x| v << 6 | d(x))),
        ),
    }
    Ok(())
}

/// Any byte outside 0x30..0x70 leaves bits 6-7 set after the subtraction: OR them all in one
/// branch-free (vectorisable) pass, so the decoding loops need no per-value check.
fn check_chars(chars: &[u8]) -> Result<(), HwError> {
    let bad = chars.iter().fold(0u8, |a, &b| a | b.wrapping_sub(0x30));
    if bad & 0xC0 != 0 {
        Err(malformed("encoded character"))
    } else {
        Ok(())
    }
}

/// Encodes values as `width` characters each (the inverse of [`decode_values`]).
///
/// # Errors
/// [`HwError::OutOfRange`] when a value needs more than `6·width` bits or `width` is not 1..=4.
pub fn encode_values(values: &[u32], width: usize) -> Result<Vec<u8>, HwError> {
    if !(1..=4).contains(&width) {
        return Err(HwError::OutOfRange {
            what: "encoding width",
            value: width as i64,
        });
    }
    let mut out = Vec::with_capacity(values.len() * width);
    for &v in values {
        if u64::from(v) >> (6 * width) != 0 {
            return Err(HwError::OutOfRange {
                what: "encoded value",
                value: v.into(),
            });
        }
        for k in (0..width).rev() {
            out.push(((v >> (6 * k)) & 0x3F) as u8 + 0x30);
        }
    }
    Ok(out)
}

fn digits(s: &[u8], what: &'static str) -> Result<u32, HwError> {
    if s.is_empty() || !s.iter().all(u8::is_ascii_digit) {
        return Err(malformed(what));
    }
    Ok(s.iter().fold(0, |a, &b| a * 10 + u32::from(b - b'0')))
}

/// The scan request encoded in an echo line (`GD0044072501`, `ME0000108001100;tag`).
fn parse_request(kind: ScanKind, echo: &[u8]) -> Result<ScanRequest, HwError> {
    let cmd = echo.split(|&b| b == b';').next().unwrap_or(&[]);
    let need = if kind.continuous() { 15 } else { 12 };
    if cmd.len() != need {
        return Err(malformed("scan echo"));
    }
    let r = ScanRequest {
        start_step: digits(&cmd[2..6], "start step")? as u16,
        end_step: digits(&cmd[6..10], "end step")? as u16,
        cluster: digits(&cmd[10..12], "cluster")? as u8,
        interval: if kind.continuous() {
            digits(&cmd[12..13], "interval")? as u8
        } else {
            0
        },
        scans: if kind.continuous() {
            digits(&cmd[13..15], "scans")? as u8
        } else {
            0
        },
    };
    if r.end_step < r.start_step {
        return Err(malformed("scan echo"));
    }
    Ok(r)
}

/// Splits a line into content and checksum char, verifying it.
fn checked(line: &[u8]) -> Result<&[u8], HwError> {
    let Some((&sum, content)) = line.split_last() else {
        return Err(malformed("empty line"));
    };
    let computed = line_checksum(content);
    if computed != sum {
        return Err(HwError::BadChecksum {
            computed: computed.into(),
            received: sum.into(),
        });
    }
    Ok(content)
}

/// Parses one reply block: the echo line, the status line, the command's lines and the
/// closing empty line (`block` may end in `\n\n` or omit the final empty line).
///
/// # Errors
/// [`HwError::BadChecksum`] for a status, timestamp or data line whose checksum fails (a
/// parameter line's mismatch is reported in [`Param::checksum_ok`] instead),
/// [`HwError::Malformed`] for a block that does not follow the layout of its command.
///
/// # Example
/// ```
/// use beobot_hw::scip::{parse_reply, ReplyBody};
/// let r = parse_reply(b"BM\n02R\n\n")?;
/// assert_eq!((r.echo.as_str(), r.status.as_str()), ("BM", "02"));
/// assert!(!r.status.is_error_for(b"BM")); // already on: benign
/// let pp = parse_reply(b"PP\n00P\nDMIN:23;7\nAFRT:540;0\n\n")?;
/// assert_eq!(pp.param("AFRT"), Some("540"));
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn parse_reply(block: &[u8]) -> Result<Reply, HwError> {
    let block = block.strip_suffix(b"\n").unwrap_or(block);
    let block = block.strip_suffix(b"\n").unwrap_or(block);
    let mut lines = block.split(|&b| b == b'\n');
    let echo = lines.next().unwrap_or(&[]);
    if echo.len() < 2 || !echo.iter().all(|b| (0x20..0x7f).contains(b)) {
        return Err(malformed("echo line"));
    }
    let status_line = lines.next().ok_or(malformed("status line"))?;
    if status_line.len() != 3 {
        return Err(malformed("status line"));
    }
    let status = checked(status_line)?;
    let status = Status([status[0], status[1]]);
    let echo_s = String::from_utf8_lossy(echo).into_owned();
    let symbol = &echo[..2];
    let body = match (symbol, &status.0) {
        (b"VV" | b"PP" | b"II", b"00") => {
            let mut params = Vec::new();
            for line in lines {
                let (content, ok) = match line {
                    [content @ .., b';', sum] => (content, line_checksum(content) == *sum),
                    _ => return Err(malformed("parameter line")),
                };
                let colon = content
                    .iter()
                    .position(|&b| b == b':')
                    .ok_or(malformed("parameter line"))?;
                params.push(Param {
                    key: String::from_utf8_lossy(&content[..colon]).into_owned(),
                    value: String::from_utf8_lossy(&content[colon + 1..]).into_owned(),
                    checksum_ok: ok,
                });
            }
            ReplyBody::Params(params)
        }
        (b"TM", b"00") if echo.get(2) == Some(&b'1') => {
            let t = checked(lines.next().ok_or(malformed("time line"))?)?;
            if t.len() != 4 || lines.next().is_some() {
                return Err(malformed("time line"));
            }
            let mut v = Vec::with_capacity(1);
            decode_values(t, 4, &mut v)?;
            ReplyBody::Time(v[0])
        }
        _ => match ScanKind::from_symbol(symbol) {
            Some(kind)
                if (kind.continuous() && &status.0 == b"99")
                    || (!kind.continuous() && &status.0 == b"00") =>
            {
                ReplyBody::Scan(parse_scan(
                    kind,
                    echo,
                    block.get(echo.len() + 5..).unwrap_or(&[]),
                )?)
            }
            _ => {
                if lines.next().is_some() {
                    return Err(malformed("unexpected lines"));
                }
                ReplyBody::Empty
            }
        },
    };
    Ok(Reply {
        echo: echo_s,
        status,
        body,
    })
}

/// `rest`: the timestamp line and the data lines, LF-separated, without the closing empty line.
fn parse_scan(kind: ScanKind, echo: &[u8], rest: &[u8]) -> Result<Scan, HwError> {
    let request = parse_request(kind, echo)?;
    let (ts, mut rest) = match rest.iter().position(|&b| b == b'\n') {
        Some(p) => (&rest[..p], &rest[p + 1..]),
        None => (rest, &[][..]),
    };
    let ts = checked(ts)?;
    if ts.len() != 4 {
        return Err(malformed("timestamp line"));
    }
    let mut t = Vec::with_capacity(1);
    decode_values(ts, 4, &mut t)?;
    let per = if kind == ScanKind::Me { 2 } else { 1 };
    let n = request.value_count() * per;
    let width = kind.width();
    let mut chars = Vec::with_capacity(n * width);
    while !rest.is_empty() {
        // Fast path: a full line is 64 data chars, the checksum char and LF.
        let (line, next) = if rest.len() > 66 && rest[65] == b'\n' {
            (&rest[..65], &rest[66..])
        } else {
            match rest.iter().position(|&b| b == b'\n') {
                Some(p) => (&rest[..p], &rest[p + 1..]),
                None => (rest, &[][..]),
            }
        };
        if line.len() > 65 {
            return Err(malformed("data line length"));
        }
        chars.extend_from_slice(checked(line)?);
        rest = next;
    }
    if chars.len() != n * width {
        return Err(malformed("scan value count"));
    }
    let (distances_mm, intensities) = if kind == ScanKind::Me {
        (decode_strided::<0>(&chars)?, decode_strided::<3>(&chars)?)
    } else {
        let mut values = Vec::with_capacity(n);
        decode_values(&chars, width, &mut values)?;
        (values, Vec::new())
    };
    Ok(Scan {
        kind,
        request,
        timestamp_ms: t[0],
        distances_mm,
        intensities,
    })
}

/// The 3-char values at `offset` of each 6-char group (ME: distance at 0, intensity at 3).
fn decode_strided<const OFFSET: usize>(chars: &[u8]) -> Result<Vec<u32>, HwError> {
    check_chars(chars)?;
    let d = |x: u8| u32::from(x - 0x30);
    // A const offset lets the compiler drop the bounds checks inside each 6-byte group.
    Ok(chars
        .chunks_exact(6)
        .map(|c| {
            let c: &[u8; 6] = c.try_into().unwrap_or(&[0x30; 6]);
            d(c[OFFSET]) << 12 | d(c[OFFSET + 1]) << 6 | d(c[OFFSET + 2])
        })
        .collect())
}

fn push_line(out: &mut Vec<u8>, content: &[u8]) {
    out.extend_from_slice(content);
    out.push(line_checksum(content));
    out.push(b'\n');
}

/// Writes a reply block as a sensor would (lines with checksums, 64 data chars per line,
/// closing empty line). Parameter checksums are written correct whatever
/// [`Param::checksum_ok`] says.
///
/// # Errors
/// [`HwError::OutOfRange`] when a value does not fit its encoding, [`HwError::Malformed`] when
/// a scan's value count does not match its request.
pub fn encode_reply(r: &Reply) -> Result<Vec<u8>, HwError> {
    let mut out = Vec::new();
    out.extend_from_slice(r.echo.as_bytes());
    out.push(b'\n');
    push_line(&mut out, &r.status.0);
    match &r.body {
        ReplyBody::Empty => {}
        ReplyBody::Params(ps) => {
            for p in ps {
                let content = format!("{}:{}", p.key, p.value);
                out.extend_from_slice(content.as_bytes());
                out.push(b';');
                out.push(line_checksum(content.as_bytes()));
                out.push(b'\n');
            }
        }
        ReplyBody::Time(t) => push_line(&mut out, &encode_values(&[*t], 4)?),
        ReplyBody::Scan(s) => {
            push_line(&mut out, &encode_values(&[s.timestamp_ms], 4)?);
            let chars = if s.kind == ScanKind::Me {
                if s.intensities.len() != s.distances_mm.len() {
                    return Err(malformed("intensity count"));
                }
                let v: Vec<u32> = s
                    .distances_mm
                    .iter()
                    .zip(&s.intensities)
                    .flat_map(|(&d, &i)| [d, i])
                    .collect();
                encode_values(&v, 3)?
            } else {
                encode_values(&s.distances_mm, s.kind.width())?
            };
            if s.distances_mm.len() != s.request.value_count() {
                return Err(malformed("scan value count"));
            }
            for line in chars.chunks(64) {
                push_line(&mut out, line);
            }
        }
    }
    out.push(b'\n');
    Ok(out)
}

/// Longest echo line accepted by [`ScipFramer`], bytes before its LF: the longest command a
/// host sends (a 15-char scan command, `;` and a 16-char tag) is 32, so anything longer is not
/// an echo and is skipped as garbage.
pub const MAX_ECHO: usize = 64;

/// Largest [`ScipFramer`] block limit accepted by [`ScipFramer::with_max_block`], bytes.
pub const MAX_BLOCK_LIMIT: usize = 1 << 20;

/// Stream framer for the sensor → host byte stream (see [`crate::stream`]).
///
/// A reply block starts at the beginning of a line with two upper-case letters, has an echo
/// line of at most [`MAX_ECHO`] bytes, and ends at the first empty line (`\n\n`), at most
/// [`max_block`](Self::max_block) bytes after its start. Resynchronisation: a line that cannot
/// start a reply is skipped through its LF; a block that parses badly is dropped whole; a
/// block with no end within `max_block` loses its echo line and the next line is tried.
///
/// Decoding takes linear time on any input, whatever the chunking: the framer remembers how far
/// it has already searched for the closing empty line (across [`Step::NeedMore`] and across
/// dropped echo lines), so no byte is searched twice, and a line being skipped is consumed as
/// it arrives.
#[derive(Debug, Clone, Copy)]
pub struct ScipFramer {
    max_block: usize,
    /// Whether the next unconsumed byte starts a line.
    line_start: bool,
    /// Stream offset of the next unconsumed byte.
    pos: u64,
    /// No `\n\n` starts at a stream offset below this (from an earlier search).
    clear_until: u64,
}

impl Default for ScipFramer {
    /// A 32 KiB block limit (an MD of 1440 steps is about 4.5 KiB, ME about 9 KiB).
    fn default() -> Self {
        Self {
            max_block: 32 * 1024,
            line_start: true,
            pos: 0,
            clear_until: 0,
        }
    }
}

impl ScipFramer {
    /// A framer accepting blocks of up to `max_block` bytes (the decoder buffers at most about
    /// that much while waiting for a block's end).
    ///
    /// # Errors
    /// [`HwError::OutOfRange`] unless `MAX_ECHO + 2 <= max_block <= MAX_BLOCK_LIMIT`.
    pub fn with_max_block(max_block: usize) -> Result<Self, HwError> {
        if !(MAX_ECHO + 2..=MAX_BLOCK_LIMIT).contains(&max_block) {
            return Err(HwError::OutOfRange {
                what: "SCIP max block",
                value: i64::try_from(max_block).unwrap_or(i64::MAX),
            });
        }
        Ok(Self {
            max_block,
            ..Self::default()
        })
    }

    /// Longest block accepted, bytes.
    #[must_use]
    pub fn max_block(&self) -> usize {
        self.max_block
    }

    /// Skips the rest of a line that cannot start a reply: through its LF, or all of `buf`
    /// when the LF has not arrived (consuming it now or later is the same).
    fn skip_line(buf: &[u8]) -> Step<Reply> {
        match buf.iter().position(|&b| b == b'\n') {
            Some(p) => Step::Skip(p + 1),
            None => Step::Skip(buf.len()),
        }
    }

    fn decide(&mut self, buf: &[u8], eof: bool) -> Step<Reply> {
        if !self.line_start {
            return Self::skip_line(buf);
        }
        let [a, b, ..] = buf else {
            return if eof {
                Step::Skip(buf.len())
            } else {
                Step::NeedMore
            };
        };
        if !(a.is_ascii_uppercase() && b.is_ascii_uppercase()) {
            return Self::skip_line(buf);
        }
        let Some(echo_end) = buf[..buf.len().min(MAX_ECHO + 1)]
            .iter()
            .position(|&b| b == b'\n')
        else {
            return if buf.len() > MAX_ECHO {
                Self::skip_line(buf)
            } else if eof {
                Step::Truncated(buf.len())
            } else {
                Step::NeedMore
            };
        };
        // Search for the closing `\n\n` only where no earlier search has looked.
        let lim = buf.len().min(self.max_block);
        let already = usize::try_from(self.clear_until.saturating_sub(self.pos)).unwrap_or(lim);
        let from = echo_end.max(already).min(lim);
        let found = buf[from..lim]
            .windows(2)
            .position(|w| w == b"\n\n")
            .map(|p| p + from);
        match found {
            Some(p) => {
                let n = p + 2;
                match parse_reply(&buf[..n]) {
                    Ok(r) => Step::Message(r, n),
                    Err(HwError::BadChecksum { .. }) => Step::BadChecksum(n),
                    Err(_) => Step::Malformed(n),
                }
            }
            None => {
                // Window starts below lim − 1 have all been looked at now.
                self.clear_until = self.clear_until.max(self.pos + (lim.max(1) - 1) as u64);
                if buf.len() >= self.max_block {
                    Step::Malformed(echo_end + 1)
                } else if eof {
                    Step::Truncated(buf.len())
                } else {
                    Step::NeedMore
                }
            }
        }
    }
}

impl Framer for ScipFramer {
    type Message = Reply;

    fn step(&mut self, buf: &[u8], eof: bool) -> Step<Reply> {
        let step = self.decide(buf, eof);
        let n = step.consumed(buf.len(), eof);
        if n > 0 {
            self.pos += n as u64;
            // A new stream (bytes pushed after the end) starts at a line start.
            self.line_start = buf[n - 1] == b'\n' || (eof && n == buf.len());
        }
        step
    }
}
