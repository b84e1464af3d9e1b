//! The binary protocol's stream framer, with an O(1) CRC check per candidate offset.

use super::{MAX_FRAME, PniMessage, known_id, parse_frame, parse_message};
use crate::error::HwError;
use crate::stream::{Framer, Step};

/// Stream framer for the binary protocol: a ByteCount of 5..=[`MAX_FRAME`] and a known frame
/// id, then the CRC. The protocol has no sync byte, so every offset is a candidate: on a failed
/// CRC the scan resumes one byte later; a frame whose CRC holds but whose payload does not
/// parse is dropped whole (it is a real frame of a kind this codec does not read).
///
/// Decoding takes linear time on any input: the framer keeps the running CRC of the bytes it
/// has seen (a ring of [`MAX_FRAME`] + 1 prefix values), so checking a candidate frame of any
/// length costs a constant number of operations instead of a CRC over the frame.
#[derive(Debug, Clone, Default)]
pub struct PniFramer {
    crc: PrefixCrc,
}

impl PniFramer {
    /// A framer at the start of a stream.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    fn decide(&mut self, buf: &[u8], eof: bool) -> Step<PniMessage> {
        let plausible_count = |n: usize| (5..=MAX_FRAME).contains(&n);
        let wait = || {
            if eof {
                Step::Truncated(1)
            } else {
                Step::NeedMore
            }
        };
        match buf {
            [a] if usize::from(*a) << 8 <= MAX_FRAME => return wait(),
            [_] => return Step::Skip(1),
            [a, b] if plausible_count(usize::from(u16::from_be_bytes([*a, *b]))) => {
                return wait();
            }
            [_, _] => return Step::Skip(1),
            _ => {}
        }
        let n = usize::from(u16::from_be_bytes([buf[0], buf[1]]));
        if !plausible_count(n) || !known_id(buf[2]) {
            return Step::Skip(1);
        }
        if buf.len() < n {
            return wait();
        }
        let received = u16::from_be_bytes([buf[n - 2], buf[n - 1]]);
        if self.crc.of(buf, n - 2) != received {
            return Step::BadChecksum(1);
        }
        match parse_frame(&buf[..n]).and_then(|f| parse_message(&f)) {
            Ok(m) => Step::Message(m, n),
            Err(HwError::BadChecksum { .. }) => Step::BadChecksum(1),
            Err(_) => Step::Malformed(n),
        }
    }
}

impl Framer for PniFramer {
    type Message = PniMessage;

    fn step(&mut self, buf: &[u8], eof: bool) -> Step<PniMessage> {
        let step = self.decide(buf, eof);
        self.crc.advance(step.consumed(buf.len(), eof));
        step
    }
}

/// Ring size of [`PrefixCrc`]: a power of two above [`MAX_FRAME`].
const RING: usize = 8192;

/// CRC-16/XMODEM register values after every prefix of the stream seen so far (relative to an
/// origin), so that the CRC of any slice follows in O(1): for the register `R`,
/// `R(A‖B) = R(A)·x^(8|B|) ⊕ R(B)` (mod the polynomial), hence
/// `R(B) = R(A‖B) ⊕ R(A)·x^(8|B|)`.
#[derive(Debug, Clone, Default)]
struct PrefixCrc {
    /// Register values, indexed by stream offset mod [`RING`]; allocated on first use.
    ring: Vec<u16>,
    /// Stream offset of the next unconsumed byte (buf\[0\]).
    pos: u64,
    /// Offsets `pos..=known` have their register value in the ring.
    known: u64,
}

impl PrefixCrc {
    /// CRC of `buf[..len]`, where `buf` starts at the unconsumed offset and `len < RING`.
    fn of(&mut self, buf: &[u8], len: usize) -> u16 {
        if self.ring.is_empty() {
            self.ring = vec![0; RING];
        }
        let mask = RING as u64 - 1;
        let end = self.pos + len as u64;
        while self.known < end {
            let i = usize::try_from(self.known - self.pos).unwrap_or(usize::MAX);
            let r = self.ring[(self.known & mask) as usize];
            let byte = buf.get(i).copied().unwrap_or(0);
            self.known += 1;
            self.ring[(self.known & mask) as usize] = crc_byte(r, byte);
        }
        let at_end = self.ring[(end & mask) as usize];
        let at_start = self.ring[(self.pos & mask) as usize];
        at_end ^ mul_mod(at_start, X8[len])
    }

    /// Forgets the first `n` unconsumed bytes.
    fn advance(&mut self, n: usize) {
        self.pos += n as u64;
        if self.known < self.pos {
            // Nothing known past the new start: restart the origin there.
            self.known = self.pos;
            if let Some(r) = self.ring.get_mut((self.pos & (RING as u64 - 1)) as usize) {
                *r = 0;
            }
        }
    }
}

/// One byte through the CRC-16/XMODEM register.
fn crc_byte(crc: u16, b: u8) -> u16 {
    CRC_TABLE[usize::from((crc >> 8) as u8 ^ b)] ^ (crc << 8)
}

/// `crc` multiplied by x (one zero bit through the register).
const fn times_x(crc: u16) -> u16 {
    if crc & 0x8000 != 0 {
        crc << 1 ^ 0x1021
    } else {
        crc << 1
    }
}

/// Product of two residues modulo the CRC polynomial.
fn mul_mod(a: u16, b: u16) -> u16 {
    let mut r = 0u16;
    for bit in (0..16).rev() {
        r = times_x(r);
        if b >> bit & 1 != 0 {
            r ^= a;
        }
    }
    r
}

/// The byte-at-a-time CRC table.
const CRC_TABLE: [u16; 256] = {
    let mut t = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = (i as u16) << 8;
        let mut k = 0;
        while k < 8 {
            c = times_x(c);
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// `X8[m]` = x^(8m) mod the CRC polynomial, for shifting a register past m bytes.
const X8: [u16; RING] = {
    let mut t = [0u16; RING];
    t[0] = 1;
    let mut m = 1;
    while m < RING {
        let mut c = t[m - 1];
        let mut k = 0;
        while k < 8 {
            c = times_x(c);
            k += 1;
        }
        t[m] = c;
        m += 1;
    }
    t
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pni::crc16_xmodem;
    use crate::stream::decode_all;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// The prefix-register CRC of any slice equals the direct CRC, also after consuming.
        #[test]
        fn prefix_crc_matches(data in proptest::collection::vec(any::<u8>(), 1..600), skips in proptest::collection::vec(0usize..50, 1..10)) {
            let mut p = PrefixCrc::default();
            let mut at = 0;
            for s in skips {
                let rest = &data[at.min(data.len())..];
                for len in [0, rest.len() / 3, rest.len()] {
                    prop_assert_eq!(p.of(rest, len), crc16_xmodem(&rest[..len]));
                }
                let s = s.min(rest.len());
                p.advance(s);
                at += s;
            }
        }
    }

    #[test]
    fn repeated_byte_megabytes_in_linear_time() {
        // Issue 18: 0x05 repeated declares a 1285-byte kDataResp at every offset, and each
        // offset used to pay a CRC over it.
        let data = vec![0x05; 4 << 20];
        let t = std::time::Instant::now();
        let (m, s) = decode_all(PniFramer::new(), &data);
        assert!(m.is_empty());
        assert_eq!(s.skipped_bytes, data.len() as u64);
        assert!(t.elapsed().as_secs_f64() < 5.0, "{:?}", t.elapsed());
    }

    #[test]
    fn good_crc_bad_payload_is_dropped_whole() {
        // kDataResp with an unknown component id 99, correct CRC; then a real frame.
        let mut data = crate::pni::encode_frame(5, &[1, 99, 0, 0, 0, 0]).unwrap();
        data.extend(crate::pni::encode_frame(1, &[]).unwrap());
        let (m, s) = decode_all(PniFramer::new(), &data);
        assert_eq!(m.len(), 1);
        assert_eq!((s.malformed, s.skipped_bytes), (1, 11));
    }
}
