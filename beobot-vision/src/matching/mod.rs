//! Nearest-neighbor matching of SIFT descriptors and Lowe's ratio test (Lowe 2004 section
//! 7.1; Muja & Lowe 2009 for the kd-forest): exact brute force over u8 descriptors, and an approximate
//! randomised kd-forest searched best-bin-first ([`KdForest`]) for databases too large to scan,
//! like the 905,968-keypoint database of the dissertation's Table 2.8.
//!
//! Distances are squared Euclidean distances between the byte vectors, as u32 (the largest
//! possible is 128 x 255^2 < 2^24, so they are exact).

mod kdtree;

pub use kdtree::{KdForest, KdForestParams, MAX_TREES};

use crate::par::prelude::*;

use crate::VisionError;
use crate::sift::{DESCRIPTOR_LEN, Descriptor};

/// Squared Euclidean distance between two descriptors.
///
/// Written as a fixed-length widening loop so the compiler turns it into packed
/// multiply-adds (`pmaddwd`) without hand-written intrinsics.
///
/// # Example
/// ```
/// use beobot_vision::matching::distance2;
/// let mut a = [0u8; 128];
/// let mut b = [0u8; 128];
/// a[0] = 3;
/// b[127] = 4;
/// assert_eq!(distance2(&a, &b), 25);
/// ```
#[inline]
#[must_use]
pub fn distance2(a: &Descriptor, b: &Descriptor) -> u32 {
    // Differences as i16 and products widened to i32 in pairs: the shape of SSE2's
    // `pmaddwd` (and AVX2's `vpmaddwd`), so this compiles to packed code on baseline x86-64.
    let mut acc = [0i32; 8];
    for (ca, cb) in a.chunks_exact(16).zip(b.chunks_exact(16)) {
        let mut d = [0i16; 16];
        for i in 0..16 {
            d[i] = i16::from(ca[i]) - i16::from(cb[i]);
        }
        for i in 0..8 {
            acc[i] += i32::from(d[2 * i]) * i32::from(d[2 * i])
                + i32::from(d[2 * i + 1]) * i32::from(d[2 * i + 1]);
        }
    }
    acc.iter().sum::<i32>() as u32
}

/// The two nearest database descriptors of a query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Neighbors {
    /// Index of the nearest database descriptor.
    pub best: usize,
    /// Its squared distance.
    pub best_distance2: u32,
    /// Index of the second nearest, if the database has two or more entries.
    pub second: Option<usize>,
    /// Its squared distance (`u32::MAX` when there is no second).
    pub second_distance2: u32,
}

impl Neighbors {
    fn offer(&mut self, index: usize, d: u32) {
        if d < self.best_distance2 || (d == self.best_distance2 && index < self.best) {
            if self.best != usize::MAX {
                self.second = Some(self.best);
                self.second_distance2 = self.best_distance2;
            }
            self.best = index;
            self.best_distance2 = d;
        } else if d < self.second_distance2 {
            self.second = Some(index);
            self.second_distance2 = d;
        }
    }

    fn empty() -> Self {
        Self {
            best: usize::MAX,
            best_distance2: u32::MAX,
            second: None,
            second_distance2: u32::MAX,
        }
    }

    fn finish(self) -> Option<Self> {
        (self.best != usize::MAX).then_some(self)
    }
}

/// Exact two nearest neighbors of one query by scanning the whole database; `None` for an
/// empty database. Ties go to the lower index.
#[must_use]
pub fn nearest2(query: &Descriptor, database: &[Descriptor]) -> Option<Neighbors> {
    let mut n = Neighbors::empty();
    for (i, d) in database.iter().enumerate() {
        let dist = distance2(query, d);
        // Cheap reject first: most candidates are farther than the current second.
        if dist < n.second_distance2 {
            n.offer(i, dist);
        }
    }
    n.finish()
}

/// Exact two nearest neighbors of every query (brute force), on the calling thread.
///
/// # Example
/// ```
/// use beobot_vision::matching::brute_force_knn2;
/// let db = vec![[0u8; 128], [10u8; 128], [20u8; 128]];
/// let nn = brute_force_knn2(&[[9u8; 128]], &db);
/// let n = nn[0].unwrap();
/// assert_eq!((n.best, n.best_distance2), (1, 128));
/// assert_eq!((n.second, n.second_distance2), (Some(0), 128 * 81));
/// ```
#[must_use]
pub fn brute_force_knn2(queries: &[Descriptor], database: &[Descriptor]) -> Vec<Option<Neighbors>> {
    queries.iter().map(|q| nearest2(q, database)).collect()
}

/// [`brute_force_knn2`] with the queries spread over rayon's thread pool.
#[must_use]
pub fn brute_force_knn2_parallel(
    queries: &[Descriptor],
    database: &[Descriptor],
) -> Vec<Option<Neighbors>> {
    queries.par_iter().map(|q| nearest2(q, database)).collect()
}

/// A putative correspondence that passed the ratio test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Match {
    /// Index into the query set.
    pub query: usize,
    /// Index into the database.
    pub database: usize,
    /// Squared descriptor distance.
    pub distance2: u32,
}

/// Lowe's ratio test: keeps query `i` when its nearest distance is below `ratio` times the
/// second nearest (both as Euclidean distances; Lowe's 0.8 rejects 90 % of false matches).
/// A query whose database had only one entry is kept (nothing to compare against).
///
/// # Errors
/// [`VisionError::InvalidParameter`] unless `ratio` is finite and in `(0, 1]`: above 1 the
/// nearest neighbor always passes (the test would keep every query), and 0, negative or NaN
/// ratios keep none.
///
/// # Example
/// ```
/// use beobot_vision::matching::{brute_force_knn2, ratio_test};
/// let db = vec![[0u8; 128], [10u8; 128], [12u8; 128]];
/// // Query 0 sits on db[0] (distance 0 vs 12800): kept. Query 1 is as close to db[1] as
/// // to db[2] (128 each, ratio 1): rejected.
/// let nn = brute_force_knn2(&[[0u8; 128], [11u8; 128]], &db);
/// let m = ratio_test(&nn, 0.8).unwrap();
/// assert_eq!(m.len(), 1);
/// assert_eq!((m[0].query, m[0].database), (0, 0));
/// assert!(ratio_test(&nn, 2.0).is_err());
/// ```
pub fn ratio_test(neighbors: &[Option<Neighbors>], ratio: f32) -> Result<Vec<Match>, VisionError> {
    check_ratio(ratio)?;
    let r2 = f64::from(ratio) * f64::from(ratio);
    Ok(neighbors
        .iter()
        .enumerate()
        .filter_map(|(i, n)| {
            let n = n.as_ref()?;
            let keep = n.second.is_none()
                || f64::from(n.best_distance2) < r2 * f64::from(n.second_distance2);
            keep.then_some(Match {
                query: i,
                database: n.best,
                distance2: n.best_distance2,
            })
        })
        .collect())
}

/// Lowe's ratio must be finite and in `(0, 1]` (see [`ratio_test`]).
pub(crate) fn check_ratio(ratio: f32) -> Result<(), VisionError> {
    if ratio.is_finite() && ratio > 0.0 && ratio <= 1.0 {
        Ok(())
    } else {
        Err(VisionError::InvalidParameter {
            name: "ratio",
            reason: format!("Lowe's ratio must be in (0, 1], got {ratio}"),
        })
    }
}

/// Lowe's ratio for the recognizer (Lowe 2004, section 7.1).
pub const LOWE_RATIO: f32 = 0.8;

/// True when every byte is zero: the descriptor of a flat patch, useless for matching, which
/// callers building databases may want to drop.
#[must_use]
pub fn is_blank(d: &Descriptor) -> bool {
    d.iter().all(|&v| v == 0)
}

const _: () = assert!(DESCRIPTOR_LEN.is_multiple_of(16));

#[cfg(test)]
mod tests;
