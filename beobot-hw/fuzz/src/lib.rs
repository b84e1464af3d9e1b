//! Shared check of the fuzz targets: a framer never panics or loops, accounts for every byte,
//! and gives the same messages and counters whatever the chunk boundaries.

use beobot_hw::stream::{Framer, StreamDecoder, decode_all};

/// Decodes `data` whole and in chunks whose sizes come from the first byte, and compares.
pub fn check<F: Framer + Clone>(framer: F, data: &[u8])
where
    F::Message: std::fmt::Debug,
{
    let (chunk, data) = match data.split_first() {
        Some((c, rest)) => (usize::from(*c % 64) + 1, rest),
        None => return,
    };
    let (whole, stats) = decode_all(framer.clone(), data);
    assert_eq!(stats.message_bytes + stats.skipped_bytes, data.len() as u64);
    let mut dec = StreamDecoder::new(framer);
    let mut chunked = Vec::new();
    for part in data.chunks(chunk) {
        dec.push(part);
        while let Some(m) = dec.next_message() {
            chunked.push(m);
        }
    }
    dec.finish();
    while let Some(m) = dec.next_message() {
        chunked.push(m);
    }
    // Debug text, so that NaN floats compare equal to themselves.
    assert_eq!(format!("{whole:?}"), format!("{chunked:?}"));
    assert_eq!(stats, dec.stats());
}

/// Decodes `data` in one piece and checks only the accounting (for the linear-time target).
pub fn decode_whole<F: Framer>(framer: F, data: &[u8]) {
    let (_, stats) = decode_all(framer, data);
    assert_eq!(stats.message_bytes + stats.skipped_bytes, data.len() as u64);
}
