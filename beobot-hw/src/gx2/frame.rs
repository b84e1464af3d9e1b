//! Stream framing for the wired link and the wireless ASPP wrapper.

use super::{
    Gx2Command, Gx2Reply, encode_reply_body, parse_reply, parse_reply_body, reply_len, sum16,
};
use crate::error::HwError;
use crate::stream::{Framer, Step};

/// Wired-link framer: a known header byte, its fixed length, a matching checksum; otherwise
/// advance one byte (the manual's resync rule).
#[derive(Debug, Clone, Copy, Default)]
pub struct Gx2Framer;

impl Framer for Gx2Framer {
    type Message = Gx2Reply;

    fn step(&mut self, buf: &[u8], eof: bool) -> Step<Gx2Reply> {
        let Some(len) = reply_len(buf[0]) else {
            return Step::Skip(1);
        };
        if buf.len() < len {
            // Without a sync byte the rest of the stream is that one cut-off frame.
            return if eof {
                Step::Truncated(buf.len())
            } else {
                Step::NeedMore
            };
        }
        match parse_reply(&buf[..len]) {
            Ok(r) => Step::Message(r, len),
            Err(HwError::BadChecksum { .. }) => Step::BadChecksum(1),
            Err(_) => Step::Malformed(1),
        }
    }
}

/// A reply received through the wireless base station.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AsppReply {
    /// Node address of the sending unit.
    pub node: u16,
    /// Link quality indicator.
    pub lqi: u8,
    /// Received signal strength (raw byte).
    pub rssi: u8,
    /// The IMU reply.
    pub reply: Gx2Reply,
}

const SOP: u8 = 0xAA;
const REPLY_FLAGS: u8 = 0x07;
const COMMAND_FLAGS: u8 = 0x0B;

fn known_reply_payload_len(len: u8) -> bool {
    // len = wired reply length − 1 for some command
    matches!(len, 30 | 7 | 42 | 18 | 66 | 78 | 8 | 14 | 4 | 6 | 19)
}

/// Builds a wireless command packet for `node`.
///
/// # Example
/// ```
/// use beobot_hw::gx2::{encode_aspp_command, Gx2Command};
/// let p = encode_aspp_command(0x005F, &Gx2Command::Euler);
/// assert_eq!(p, [0xAA, 0x0B, 0x00, 0x00, 0x5F, 0x02, 0x00, 0xCE, 0x01, 0x3A]);
/// ```
#[must_use]
pub fn encode_aspp_command(node: u16, cmd: &Gx2Command) -> Vec<u8> {
    let c = cmd.encode();
    let mut v = vec![SOP, COMMAND_FLAGS, 0x00];
    v.extend(node.to_be_bytes());
    v.push((c.len() + 1) as u8);
    v.push(0x00);
    v.extend(&c);
    let s = sum16(&v[1..]);
    v.extend(s.to_be_bytes());
    v
}

/// Builds a wireless reply packet as the base station delivers it.
#[must_use]
pub fn encode_aspp_reply(r: &AsppReply) -> Vec<u8> {
    let body = encode_reply_body(&r.reply);
    let mut v = vec![SOP, REPLY_FLAGS, 0x00];
    v.extend(r.node.to_be_bytes());
    v.push((body.len() + 1) as u8);
    v.push(0x00);
    v.extend(&body);
    let s = sum16(&v[1..]);
    v.push(r.lqi);
    v.push(r.rssi);
    v.extend(s.to_be_bytes());
    v
}

/// Parses one complete ASPP reply packet.
///
/// # Errors
/// [`HwError::Malformed`] for a wrong start, flags or length byte, [`HwError::Truncated`] when
/// `bytes` is shorter than the packet, [`HwError::BadChecksum`] when the outer sum fails, and
/// the errors of [`parse_reply_body`](super::parse_reply_body) for the payload.
///
/// # Example
/// ```
/// // Offset 12 of the real wireless capture (doc §2.4).
/// let p = [0xaa, 0x07, 0x00, 0x00, 0x5f, 0x07, 0x00, 0xc4, 0xcc, 0x5e, 0xd6, 0xae, 0xb9, 0x26, 0xd4, 0x04, 0x98];
/// let r = beobot_hw::gx2::parse_aspp_reply(&p)?;
/// assert_eq!((r.node, r.lqi, r.rssi), (95, 0x26, 0xD4));
/// assert_eq!(r.reply.timer_s().map(|t| (t * 1000.0).round()), Some(80929.0));
/// # Ok::<(), beobot_hw::HwError>(())
/// ```
pub fn parse_aspp_reply(bytes: &[u8]) -> Result<AsppReply, HwError> {
    if bytes.len() < 6 {
        return Err(HwError::Truncated {
            needed: 6,
            got: bytes.len(),
        });
    }
    if bytes[0] != SOP || bytes[1] != REPLY_FLAGS || bytes[2] != 0x00 {
        return Err(HwError::Malformed {
            what: "ASPP header",
        });
    }
    let len = usize::from(bytes[5]);
    let total = 10 + len;
    if bytes.len() < total {
        return Err(HwError::Truncated {
            needed: total,
            got: bytes.len(),
        });
    }
    let computed = sum16(&bytes[1..6 + len]);
    let received = u16::from_be_bytes([bytes[8 + len], bytes[9 + len]]);
    if computed != received {
        return Err(HwError::BadChecksum {
            computed: computed.into(),
            received: received.into(),
        });
    }
    if len < 2 || bytes[6] != 0x00 {
        return Err(HwError::Malformed {
            what: "ASPP payload",
        });
    }
    Ok(AsppReply {
        node: u16::from_be_bytes([bytes[3], bytes[4]]),
        lqi: bytes[6 + len],
        rssi: bytes[7 + len],
        reply: parse_reply_body(&bytes[7..6 + len])?,
    })
}

/// Wireless framer: `AA 07 00` with a length byte that some reply has, then the outer sum.
/// A frame that fails its sum is counted and rescanned from the next byte (so a real packet
/// inside a corrupt one is not lost); a packet cut off by the end of the stream is truncated.
#[derive(Debug, Clone, Copy, Default)]
pub struct AsppFramer;

impl Framer for AsppFramer {
    type Message = AsppReply;

    fn step(&mut self, buf: &[u8], eof: bool) -> Step<AsppReply> {
        if buf[0] != SOP {
            let n = buf.iter().position(|&b| b == SOP).unwrap_or(buf.len());
            return Step::Skip(n);
        }
        let need_more = |eof: bool| {
            if eof {
                Step::Truncated(1)
            } else {
                Step::NeedMore
            }
        };
        match buf.get(1..6) {
            None => {
                // Not enough to judge the header: check what there is.
                let ok = buf.get(1).is_none_or(|&b| b == REPLY_FLAGS)
                    && buf.get(2).is_none_or(|&b| b == 0);
                return if ok { need_more(eof) } else { Step::Skip(1) };
            }
            Some(h) if h[0] != REPLY_FLAGS || h[1] != 0 || !known_reply_payload_len(h[4]) => {
                return Step::Skip(1);
            }
            Some(_) => {}
        }
        let total = 10 + usize::from(buf[5]);
        if buf.len() < total {
            return if eof {
                Step::Truncated(1)
            } else {
                Step::NeedMore
            };
        }
        match parse_aspp_reply(&buf[..total]) {
            Ok(r) => Step::Message(r, total),
            Err(HwError::BadChecksum { .. }) => Step::BadChecksum(1),
            Err(_) => Step::Malformed(1),
        }
    }
}
