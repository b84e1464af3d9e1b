//! The streaming-decoder skeleton shared by every protocol: push byte chunks, pull messages.
//!
//! Each protocol supplies a [`Framer`]: given the bytes buffered so far it says whether they
//! start with a complete message, with garbage to skip, with a frame that failed its checksum,
//! with a frame cut short, or whether more bytes are needed. [`StreamDecoder`] owns the buffer,
//! applies the decision and keeps the counters ([`StreamStats`]), so resynchronisation and
//! accounting are written once for all protocols.
//!
//! Accounting rule: every byte pushed ends up either in a delivered message
//! ([`StreamStats::message_bytes`]) or in [`StreamStats::skipped_bytes`] (garbage, and the bytes
//! of rejected frames), so nothing is silently lost. A framer decides only from the bytes it is
//! shown, and asks for more whenever the decision could change with more bytes; that is what
//! makes the result independent of how the input was chunked.
//!
//! Time: the decoder itself does O(1) work per step plus amortised O(1) per byte pushed; every
//! framer of this crate examines a bounded number of bytes per byte consumed (at most its
//! largest fixed-length frame, e.g. 79 for the wired 3DM-GX2), so decoding any input, garbage
//! included, is linear. A framer that must search ahead (SCIP's closing empty line, PNI's CRC)
//! keeps what it learnt between calls, as the [`Framer`] contract allows. The NMEA and TCM2
//! framers rescan an incomplete sentence (at most `max_len`, 128 bytes for TCM2) on each push.

/// What a [`Framer`] found at the start of the buffered bytes.
#[derive(Debug, Clone, PartialEq)]
pub enum Step<M> {
    /// The bytes so far are the beginning of a possible frame: push more.
    NeedMore,
    /// This many leading bytes are not the start of any frame (garbage); at least 1 is skipped.
    Skip(usize),
    /// A complete, checked message occupying this many leading bytes.
    Message(M, usize),
    /// A complete frame whose checksum failed; this many bytes are dropped (often 1, to rescan
    /// the rest of the frame for a real start).
    BadChecksum(usize),
    /// A frame that was cut short (the stream ended, or the next frame began first); this many
    /// bytes are dropped.
    Truncated(usize),
    /// A frame with a valid checksum whose fields do not parse; this many bytes are dropped.
    Malformed(usize),
}

impl<M> Step<M> {
    /// How many leading bytes of a `len`-byte buffer [`StreamDecoder`] consumes for this step:
    /// 0 for [`Step::NeedMore`] before the end of the stream (all `len` after it), otherwise
    /// the step's count clamped to `1..=len`.
    #[must_use]
    pub fn consumed(&self, len: usize, eof: bool) -> usize {
        match self {
            Self::NeedMore if eof => len,
            Self::NeedMore => 0,
            Self::Skip(n)
            | Self::Message(_, n)
            | Self::BadChecksum(n)
            | Self::Truncated(n)
            | Self::Malformed(n) => (*n).clamp(1, len.max(1)),
        }
    }
}

/// A protocol's framing rule, used by [`StreamDecoder`].
///
/// Calling contract (what [`StreamDecoder`] guarantees, so a framer may keep state about bytes
/// it has already examined, e.g. how far it has searched for a terminator): the bytes of one
/// stream are shown in order; after a step the decoder removes exactly
/// [`Step::consumed`] leading bytes, so the next `buf` starts right after them, and after
/// [`Step::NeedMore`] the next `buf` starts at the same byte, extended by what was pushed since.
/// A framer's decisions must depend only on the bytes (and `eof`), never on how they were
/// chunked; a framer keeping state must give the same decisions it would give without it.
pub trait Framer {
    /// The decoded message type.
    type Message;
    /// Examines `buf` (the unconsumed bytes, never empty). `eof` is true once the stream has
    /// ended: then [`Step::NeedMore`] is not an option and an incomplete frame is
    /// [`Step::Truncated`].
    fn step(&mut self, buf: &[u8], eof: bool) -> Step<Self::Message>;
}

/// Counters of a stream decoder.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StreamStats {
    /// Messages delivered.
    pub messages: u64,
    /// Bytes that belonged to delivered messages.
    pub message_bytes: u64,
    /// Bytes discarded: garbage between frames and the bytes of rejected frames.
    pub skipped_bytes: u64,
    /// Frames rejected because their checksum did not match.
    pub bad_checksum: u64,
    /// Frames that were cut short.
    pub truncated: u64,
    /// Frames with a valid checksum whose content did not parse.
    pub malformed: u64,
}

/// A push/pull decoder: [`push`](Self::push) byte chunks of any size, then call
/// [`next_message`](Self::next_message) until it returns `None`; call
/// [`finish`](Self::finish) when the stream has ended to flush a cut-off last frame.
///
/// # Example
/// ```
/// use beobot_hw::nmea::NmeaFramer;
/// use beobot_hw::stream::StreamDecoder;
///
/// let mut dec = StreamDecoder::new(NmeaFramer::default());
/// dec.push(b"junk$GPZDA,010203.05,06,07,2008,-08,30\r\n$GPGGA,1");
/// assert!(dec.next_message().is_some());
/// assert!(dec.next_message().is_none()); // the GGA is not complete yet
/// dec.finish();
/// assert!(dec.next_message().is_none());
/// assert_eq!(dec.stats().skipped_bytes, 4 + 8);
/// assert_eq!(dec.stats().truncated, 1);
/// ```
#[derive(Debug, Clone)]
pub struct StreamDecoder<F: Framer> {
    framer: F,
    buf: Vec<u8>,
    start: usize,
    eof: bool,
    stats: StreamStats,
}

impl<F: Framer> StreamDecoder<F> {
    /// A decoder with an empty buffer.
    #[must_use]
    pub fn new(framer: F) -> Self {
        Self {
            framer,
            buf: Vec::new(),
            start: 0,
            eof: false,
            stats: StreamStats::default(),
        }
    }

    /// Appends received bytes. Bytes pushed after [`finish`](Self::finish) start a new stream.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.start > 0 && self.start * 2 >= self.buf.len() {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        self.eof = false;
        self.buf.extend_from_slice(bytes);
    }

    /// Marks the end of the stream: a frame still incomplete is counted as truncated by the
    /// following calls of [`next_message`](Self::next_message).
    pub fn finish(&mut self) {
        self.eof = true;
    }

    /// The next complete message, or `None` when more bytes are needed (or, after
    /// [`finish`](Self::finish), when everything has been consumed).
    pub fn next_message(&mut self) -> Option<F::Message> {
        loop {
            let rest = &self.buf[self.start..];
            if rest.is_empty() {
                return None;
            }
            let step = self.framer.step(rest, self.eof);
            if matches!(step, Step::NeedMore) && !self.eof {
                return None;
            }
            // Step::consumed is the one definition of how far a step moves (framers that keep
            // state rely on it); here it is at least one byte, so this cannot loop forever.
            let n = step.consumed(rest.len(), self.eof);
            let s = &mut self.stats;
            let msg = match step {
                Step::Message(m, _) => {
                    s.messages += 1;
                    s.message_bytes += n as u64;
                    Some(m)
                }
                Step::NeedMore | Step::Truncated(_) => {
                    s.truncated += 1;
                    None
                }
                Step::BadChecksum(_) => {
                    s.bad_checksum += 1;
                    None
                }
                Step::Malformed(_) => {
                    s.malformed += 1;
                    None
                }
                Step::Skip(_) => None,
            };
            if msg.is_none() {
                s.skipped_bytes += n as u64;
            }
            self.start += n;
            if msg.is_some() {
                return msg;
            }
        }
    }

    /// The counters so far.
    #[must_use]
    pub fn stats(&self) -> StreamStats {
        self.stats
    }

    /// Bytes buffered but not yet consumed.
    #[must_use]
    pub fn pending(&self) -> usize {
        self.buf.len() - self.start
    }

    /// The framer (for framers that keep state, e.g. learned sensor geometry).
    #[must_use]
    pub fn framer(&self) -> &F {
        &self.framer
    }
}

/// Decodes a whole byte string at once: every message, then the counters (the stream is
/// treated as ended, so a cut-off last frame counts as truncated).
pub fn decode_all<F: Framer>(framer: F, bytes: &[u8]) -> (Vec<F::Message>, StreamStats) {
    let mut dec = StreamDecoder::new(framer);
    dec.push(bytes);
    dec.finish();
    let mut out = Vec::new();
    while let Some(m) = dec.next_message() {
        out.push(m);
    }
    (out, dec.stats())
}

/// Decodes `bytes` pushed in the given chunk sizes (cycled), for chunking-invariance tests.
#[cfg(test)]
pub(crate) fn decode_chunked<F: Framer>(
    framer: F,
    bytes: &[u8],
    chunks: &[usize],
) -> (Vec<F::Message>, StreamStats) {
    let mut dec = StreamDecoder::new(framer);
    let mut out = Vec::new();
    let mut i = 0;
    let mut k = 0;
    while i < bytes.len() {
        let c = chunks
            .get(k % chunks.len().max(1))
            .copied()
            .unwrap_or(1)
            .max(1);
        let end = (i + c).min(bytes.len());
        dec.push(&bytes[i..end]);
        while let Some(m) = dec.next_message() {
            out.push(m);
        }
        i = end;
        k += 1;
    }
    dec.finish();
    while let Some(m) = dec.next_message() {
        out.push(m);
    }
    (out, dec.stats())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A toy framer: frames are `<` + one byte + `>`; `<x?` is a bad checksum.
    #[derive(Debug, Default)]
    struct Toy;
    impl Framer for Toy {
        type Message = u8;
        fn step(&mut self, buf: &[u8], eof: bool) -> Step<u8> {
            if buf[0] != b'<' {
                return Step::Skip(1);
            }
            if buf.len() < 3 {
                return if eof {
                    Step::Truncated(buf.len())
                } else {
                    Step::NeedMore
                };
            }
            if buf[2] == b'>' {
                Step::Message(buf[1], 3)
            } else {
                Step::BadChecksum(1)
            }
        }
    }

    #[test]
    fn counts_every_byte() {
        let (m, s) = decode_all(Toy, b"ab<x>c<y?<z>d<");
        assert_eq!(m, vec![b'x', b'z']);
        assert_eq!(s.messages, 2);
        assert_eq!(s.message_bytes, 6);
        assert_eq!(s.bad_checksum, 1);
        assert_eq!(s.truncated, 1);
        // a b c <(bad) y ? d <(truncated)
        assert_eq!(s.skipped_bytes, 8);
        assert_eq!(s.message_bytes + s.skipped_bytes, 14);
    }

    #[test]
    fn chunking_invariant_toy() {
        let data = b"ab<x>c<y?<z>d<";
        let whole = decode_all(Toy, data);
        for c in 1..6 {
            assert_eq!(decode_chunked(Toy, data, &[c]), whole);
        }
    }
}
