//! The episode's one random stream, shared by the world's sensors and the localizer's
//! particle filter, with a position that can travel between processes.

use chacha20::ChaCha12Rng;
use rand::SeedableRng;

/// The generator: ChaCha12, the algorithm behind rand's `StdRng` (seeded the same way, it
/// draws the same numbers), named so that its position can be read and set.
pub(crate) type Stream = ChaCha12Rng;

/// Position and seeding of a [`Stream`].
pub(crate) trait StreamPosition {
    /// The stream of an episode seed.
    fn seeded(seed: u64) -> Self;
    /// How many 32-bit words have been drawn.
    fn position(&self) -> u64;
    /// Goes on from `words` drawn.
    fn set_position(&mut self, words: u64);
}

impl StreamPosition for Stream {
    fn seeded(seed: u64) -> Self {
        Self::seed_from_u64(seed)
    }

    fn position(&self) -> u64 {
        // 2^64 words is far beyond any episode.
        self.get_word_pos() as u64
    }

    fn set_position(&mut self, words: u64) {
        if self.position() != words {
            self.set_word_pos(u128::from(words));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, RngExt};

    #[test]
    fn the_stream_draws_what_std_rng_draws_and_resumes_at_a_position() {
        let mut a = Stream::seeded(42);
        let mut b = StdRng::seed_from_u64(42);
        for _ in 0..1000 {
            assert_eq!(a.next_u32(), b.next_u32());
            assert_eq!(a.random::<f64>().to_bits(), b.random::<f64>().to_bits());
        }
        // An odd position: a u64 draw then straddles a block of the cipher.
        for skip in [0usize, 1, 15, 16, 17, 63] {
            let mut x = Stream::seeded(7);
            for _ in 0..skip {
                x.next_u32();
            }
            let at = x.position();
            let want: Vec<u64> = (0..40).map(|_| x.next_u64()).collect();
            let mut y = Stream::seeded(7);
            y.set_position(at);
            let got: Vec<u64> = (0..40).map(|_| y.next_u64()).collect();
            assert_eq!(got, want, "skip {skip}");
        }
    }
}
