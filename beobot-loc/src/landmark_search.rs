//! Prioritized landmark database search (dissertation 2.5.2.3, Table 2.11; 5.2.1;
//! Siagian & Itti 2009).
//!
//! The database holds salient regions recorded during training, each with where on the map
//! it was recorded and its training order. [`prioritize`] orders the entries from most to
//! least likely to match: by the gist likelihood φ of the entry's segment (descending),
//! then the along-graph distance to the current belief (ascending), then training order
//! (ascending), then index — a total order, so the queue is reproducible.
//!
//! [`search`] walks the queue: each entry is compared with every query region that has no
//! match yet (the *first* match ends a region's search), and the whole query stops by the
//! early-exit rules of 2.5.2.3: 3 regions matched; 2 matched and 5 % of the queue
//! processed since the last match; 1 matched and 10 % since the last match; none matched
//! and 30 % processed (or every query region matched, or the queue is exhausted).
//!
//! [`search_parallel`] runs the comparisons on rayon workers in blocks, then replays each
//! block's outcomes in queue order with the same rules. Comparisons are pure, so its
//! answer equals [`search`]'s for any number of threads — unlike the dissertation's
//! master/worker scheme, whose results changed with the worker count (Table 2.13); the
//! only cost of more threads is some comparisons past the exit point that are discarded.
//!
//! ```
//! use beobot_loc::landmark_search::{DatabaseEntry, LandmarkDatabase, SearchParams, prioritize, search};
//! use beobot_map::topological::{Location, TopologicalMap};
//! use nalgebra::Point2;
//!
//! let map = TopologicalMap::new(
//!     vec![Point2::new(0.0, 0.0), Point2::new(10.0, 0.0), Point2::new(20.0, 0.0)],
//!     vec![[0, 1], [1, 2]], vec![vec![0], vec![1]],
//! ).unwrap();
//! // Region "signatures" are plain integers here; a match is equality.
//! let db = LandmarkDatabase::new(&map, (0..10).map(|i| DatabaseEntry {
//!     data: i,
//!     location: Location::new(i as usize % 2, 0.5),
//!     training_order: i as u64,
//! }).collect()).unwrap();
//! let queue = prioritize(&map, &db, &[0.2, 0.8], Location::new(1, 0.5)).unwrap();
//! assert_eq!(&queue[..3], &[1, 3, 5]); // segment 1 first (φ = 0.8), in training order
//! let result = search(&db, &queue, &[5, 1, 3], |q, d| q == d, &SearchParams::default());
//! assert_eq!(result.matches.len(), 3);
//! assert_eq!(result.processed, 3); // stopped by the 3-match rule
//! ```

use beobot_map::topological::{EdgeLocation, Location, TopologicalMap};
use rayon::prelude::*;

use crate::LocError;
use crate::mcl::LandmarkObservation;

/// One database region: its data (signatures), where it was recorded, and when.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DatabaseEntry<D> {
    /// Region data compared by the caller's match function (SIFT keys, salient features).
    pub data: D,
    /// Where on the map the region was recorded.
    pub location: Location,
    /// Training order (earlier training runs / discovery order first on ties).
    pub training_order: u64,
}

/// A validated landmark database with the entries' edge locations cached.
#[derive(Debug, Clone, PartialEq)]
pub struct LandmarkDatabase<D> {
    entries: Vec<DatabaseEntry<D>>,
    edge_locations: Vec<EdgeLocation>,
}

impl<D> LandmarkDatabase<D> {
    /// Validates every entry's location against `map`.
    ///
    /// # Errors
    /// Map errors for an entry with an invalid location; [`LocError::InvalidParameter`]
    /// for more than 2³² entries.
    pub fn new(map: &TopologicalMap, entries: Vec<DatabaseEntry<D>>) -> Result<Self, LocError> {
        if entries.len() > u32::MAX as usize {
            return Err(LocError::InvalidParameter {
                name: "database entries",
                value: entries.len() as f64,
            });
        }
        let edge_locations = entries
            .iter()
            .map(|e| map.edge_location(e.location))
            .collect::<Result<_, _>>()?;
        Ok(Self {
            entries,
            edge_locations,
        })
    }

    /// The entries.
    #[must_use]
    pub fn entries(&self) -> &[DatabaseEntry<D>] {
        &self.entries
    }

    /// Number of entries.
    #[must_use]
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when there are no entries.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

/// Largest [`SearchParams::block`] used; larger values are used as this (the answer does
/// not depend on the block, only the memory of one block's outcomes does).
pub const MAX_BLOCK: usize = 1 << 16;

/// Early-exit rules of 2.5.2.3 (defaults from the dissertation). [`SearchParams::validate`]
/// checks them; the searches themselves accept any values: a NaN fraction never fires its
/// rule and a negative one fires at once.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SearchParams {
    /// Stop after this many matched regions (3).
    pub max_matches: usize,
    /// With 2 matches, stop after this fraction of the queue since the last match (0.05).
    pub after_two: f64,
    /// With 1 match, stop after this fraction of the queue since the last match (0.10).
    pub after_one: f64,
    /// With no match, stop after this fraction of the queue (0.30).
    pub after_none: f64,
    /// Entries per parallel block in [`search_parallel`] (a throughput knob only; the
    /// answer does not depend on it). 0 picks 8 per rayon thread; at most [`MAX_BLOCK`]
    /// is used.
    pub block: usize,
}

impl SearchParams {
    /// Checks that the three fractions are in [0, 1] (`max_matches` and `block` take any
    /// value).
    ///
    /// # Errors
    /// [`LocError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), LocError> {
        for (name, value) in [
            ("after_two", self.after_two),
            ("after_one", self.after_one),
            ("after_none", self.after_none),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(LocError::InvalidParameter { name, value });
            }
        }
        Ok(())
    }
}

impl Default for SearchParams {
    fn default() -> Self {
        Self {
            max_matches: 3,
            after_two: 0.05,
            after_one: 0.10,
            after_none: 0.30,
            block: 0,
        }
    }
}

/// Why a search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum StopReason {
    /// `max_matches` regions matched.
    EnoughMatches,
    /// Every query region matched (fewer regions than `max_matches`).
    AllQueriesMatched,
    /// One of the queue-fraction rules fired.
    EarlyExit,
    /// The whole queue was processed.
    QueueExhausted,
}

/// A matched query region.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RegionMatch {
    /// Index of the query region.
    pub query: usize,
    /// Index of the matched database entry.
    pub entry: usize,
    /// Where the entry was recorded.
    pub location: Location,
    /// Position in the queue where the match was found.
    pub queue_position: usize,
}

/// Result of a landmark search.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SearchResult {
    /// Matches in the order found.
    pub matches: Vec<RegionMatch>,
    /// Queue entries processed (in the sequential semantics) before stopping.
    pub processed: usize,
    /// Queue length.
    pub queue_len: usize,
    /// Comparisons counted in the sequential semantics.
    pub comparisons: usize,
    /// Why it stopped.
    pub stop: StopReason,
}

impl SearchResult {
    /// The matches as observations for [`crate::mcl::MonteCarloLocalizer::update_landmarks`].
    #[must_use]
    pub fn observations(&self, frame_time_s: f64) -> Vec<LandmarkObservation> {
        self.matches
            .iter()
            .map(|m| LandmarkObservation {
                frame_time_s,
                location: m.location,
            })
            .collect()
    }
}

/// Orders the database (indices) from most to least likely to match, given the gist
/// likelihood `phi` per segment and the current belief `belief` (see the module docs).
/// Distances are compared at f32 precision and training orders clamped to u32; the
/// database may hold up to 2³² entries.
///
/// # Errors
/// [`LocError::LikelihoodLength`], [`LocError::BadLikelihood`] (NaN), map errors for an
/// invalid belief or a database built on another map.
pub fn prioritize<D>(
    map: &TopologicalMap,
    db: &LandmarkDatabase<D>,
    phi: &[f64],
    belief: Location,
) -> Result<Vec<usize>, LocError> {
    if phi.len() != map.segment_count() {
        return Err(LocError::LikelihoodLength {
            got: phi.len(),
            segments: map.segment_count(),
        });
    }
    if let Some((index, &value)) = phi.iter().enumerate().find(|(_, v)| v.is_nan()) {
        return Err(LocError::BadLikelihood { index, value });
    }
    let field = map.distance_field(belief)?;
    // Dense rank of each segment by φ descending (equal φ, equal rank).
    let mut by_phi: Vec<usize> = (0..phi.len()).collect();
    by_phi.sort_by(|&a, &b| phi[b].total_cmp(&phi[a]));
    let mut rank = vec![0u32; phi.len()];
    let mut r = 0u32;
    for (k, &s) in by_phi.iter().enumerate() {
        if k > 0 && phi[s] != phi[by_phi[k - 1]] {
            r += 1;
        }
        rank[s] = r;
    }
    // 8-byte integer keys, distance as f32 bits (non-negative floats order like their
    // bits; ∞ last) in the high half and the index in the low half, written in index
    // order. A stable LSD radix sort on the four distance bytes, then a stable counting
    // pass by rank, gives (rank, distance, index) order. Runs of equal distance (regions
    // recorded at the same place are common) are then ordered by training order.
    let n = db.entries.len();
    let entry_rank: Vec<u32> = db
        .entries
        .iter()
        .map(|e| rank[e.location.segment])
        .collect();
    let mut keys: Vec<u64> = db
        .edge_locations
        .iter()
        .enumerate()
        .map(|(i, el)| {
            let d = field.to_edge_location(map, *el)? as f32;
            Ok((u64::from(d.to_bits()) << 32) | i as u64)
        })
        .collect::<Result<_, LocError>>()?;
    let mut buf = vec![0u64; n];
    for byte in 4..8 {
        let digit = |k: u64| ((k >> (8 * byte)) & 0xff) as usize;
        let mut count = [0usize; 257];
        for &k in &keys {
            count[digit(k) + 1] += 1;
        }
        if count.contains(&n) {
            continue; // all keys share this byte
        }
        for b in 0..256 {
            count[b + 1] += count[b];
        }
        for &k in &keys {
            let d = digit(k);
            buf[count[d]] = k;
            count[d] += 1;
        }
        std::mem::swap(&mut keys, &mut buf);
    }
    let n_ranks = rank.iter().max().map_or(0, |&r| r as usize + 1);
    if n_ranks > 1 {
        let mut start = vec![0usize; n_ranks + 1];
        for &r in &entry_rank {
            start[r as usize + 1] += 1;
        }
        for r in 0..n_ranks {
            start[r + 1] += start[r];
        }
        for &k in &keys {
            let r = entry_rank[(k & 0xffff_ffff) as usize] as usize;
            buf[start[r]] = k;
            start[r] += 1;
        }
        std::mem::swap(&mut keys, &mut buf);
    }
    let order = |k: u64| db.entries[(k & 0xffff_ffff) as usize].training_order;
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && keys[j] >> 32 == keys[i] >> 32 {
            j += 1;
        }
        // A run may straddle two buckets; sorting by rank first keeps them apart.
        if j - i > 1 {
            keys[i..j].sort_by_key(|&k| {
                (
                    entry_rank[(k & 0xffff_ffff) as usize],
                    order(k),
                    k & 0xffff_ffff,
                )
            });
        }
        i = j;
    }
    Ok(keys
        .into_iter()
        .map(|k| (k & 0xffff_ffff) as usize)
        .collect())
}

/// Search state replayed in queue order; shared by the sequential and parallel paths.
#[derive(Debug)]
struct Walker {
    matched: Vec<bool>,
    matches: Vec<RegionMatch>,
    last_match: usize,
    comparisons: usize,
    queue_len: usize,
}

impl Walker {
    fn new(n_queries: usize, queue_len: usize) -> Self {
        Self {
            matched: vec![false; n_queries],
            matches: Vec::new(),
            last_match: 0,
            comparisons: 0,
            queue_len,
        }
    }

    /// Whether the exit rules stop the search after `processed` entries.
    fn stop(&self, processed: usize, p: &SearchParams) -> Option<StopReason> {
        let n = self.matches.len();
        let since = (processed - self.last_match) as f64;
        let total = processed as f64;
        let q = self.queue_len as f64;
        if n >= p.max_matches {
            Some(StopReason::EnoughMatches)
        } else if n == self.matched.len() {
            Some(StopReason::AllQueriesMatched)
        } else if processed >= self.queue_len {
            Some(StopReason::QueueExhausted)
        } else if (n == 2 && since >= p.after_two * q)
            || (n == 1 && since >= p.after_one * q)
            || (n == 0 && total >= p.after_none * q)
        {
            Some(StopReason::EarlyExit)
        } else {
            None
        }
    }

    /// Applies the outcome of comparing queue position `pos` (entry `entry`) with the
    /// queries; `is_match(q)` is consulted only for still unmatched queries, in order.
    fn visit(
        &mut self,
        pos: usize,
        entry: usize,
        location: Location,
        mut is_match: impl FnMut(usize) -> bool,
        p: &SearchParams,
    ) {
        for q in 0..self.matched.len() {
            if self.matched[q] || self.matches.len() >= p.max_matches {
                continue;
            }
            self.comparisons += 1;
            if is_match(q) {
                self.matched[q] = true;
                self.matches.push(RegionMatch {
                    query: q,
                    entry,
                    location,
                    queue_position: pos,
                });
                self.last_match = pos + 1;
            }
        }
    }

    fn finish(self, processed: usize, stop: StopReason) -> SearchResult {
        SearchResult {
            matches: self.matches,
            processed,
            queue_len: self.queue_len,
            comparisons: self.comparisons,
            stop,
        }
    }
}

/// Sequential reference search over `queue` (from [`prioritize`]) with the caller's
/// `is_match(query, entry_data)`. Queue indices out of range are skipped.
#[must_use]
pub fn search<Q, D, F>(
    db: &LandmarkDatabase<D>,
    queue: &[usize],
    queries: &[Q],
    is_match: F,
    params: &SearchParams,
) -> SearchResult
where
    F: Fn(&Q, &D) -> bool,
{
    let mut w = Walker::new(queries.len(), queue.len());
    if let Some(stop) = w.stop(0, params) {
        return w.finish(0, stop);
    }
    for (pos, &entry) in queue.iter().enumerate() {
        if let Some(e) = db.entries.get(entry) {
            w.visit(
                pos,
                entry,
                e.location,
                |q| is_match(&queries[q], &e.data),
                params,
            );
        }
        if let Some(stop) = w.stop(pos + 1, params) {
            return w.finish(pos + 1, stop);
        }
    }
    w.finish(queue.len(), StopReason::QueueExhausted)
}

/// Parallel search on the current rayon pool (install a `ThreadPool` to choose the
/// thread count); returns exactly what [`search`] returns.
#[must_use]
pub fn search_parallel<Q, D, F>(
    db: &LandmarkDatabase<D>,
    queue: &[usize],
    queries: &[Q],
    is_match: F,
    params: &SearchParams,
) -> SearchResult
where
    Q: Sync,
    D: Sync,
    F: Fn(&Q, &D) -> bool + Sync,
{
    let block = if params.block == 0 {
        8 * rayon::current_num_threads()
    } else {
        params.block
    };
    let nq = queries.len();
    let compare = |entries: &[usize], open: &[bool]| -> Result<Vec<Vec<bool>>, ()> {
        Ok(entries
            .par_iter()
            .map(|&entry| match db.entries.get(entry) {
                Some(e) => (0..nq)
                    .map(|q| open[q] && is_match(&queries[q], &e.data))
                    .collect(),
                None => vec![false; nq],
            })
            .collect())
    };
    match search_by_blocks(db, queue, nq, block, compare, params) {
        Ok(r) => r,
        // Not reached: the comparison above never fails and answers in shape. The
        // sequential search gives the same answer.
        Err(_) => search(db, queue, queries, is_match, params),
    }
}

/// Why [`search_by_blocks`] could not finish.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BlockSearchError<E> {
    /// The caller's comparison failed (e.g. a remote worker did not answer).
    Compare(E),
    /// The comparison answered with the wrong shape: not one outcome per entry of the
    /// block, or not one flag per query.
    Shape {
        /// Entries in the block.
        entries: usize,
        /// Outcomes returned.
        outcomes: usize,
    },
}

impl<E: std::fmt::Display> std::fmt::Display for BlockSearchError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Compare(e) => write!(f, "landmark comparison failed: {e}"),
            Self::Shape { entries, outcomes } => write!(
                f,
                "landmark comparison answered {outcomes} outcomes for {entries} entries \
                 (or the wrong number of queries)"
            ),
        }
    }
}

impl<E: std::fmt::Debug + std::fmt::Display> std::error::Error for BlockSearchError<E> {}

/// The search of [`search`], with the comparisons done elsewhere a block at a time: for each
/// block of up to `block` queue positions (at least 1, at most [`MAX_BLOCK`]),
/// `compare(entries, open)` must say, for every entry of the block (database indices, in
/// queue order; indices out of range included) and every query `q` with `open[q]`, whether
/// they match (`outcomes[k][q]`; flags of closed queries are ignored). The outcomes are then
/// replayed in queue order with the sequential rules, so the answer equals [`search`]'s
/// whatever the block size and however the comparisons were computed — in rayon workers
/// ([`search_parallel`]) or in other processes holding shards of the database.
///
/// `db` supplies only the entries' locations: a caller that keeps the data elsewhere may
/// pass a `LandmarkDatabase<()>` of the same locations.
///
/// # Errors
/// [`BlockSearchError::Compare`] with the comparison's own error (the search stops there:
/// no partial answer), [`BlockSearchError::Shape`] for an answer of the wrong shape.
pub fn search_by_blocks<D, E>(
    db: &LandmarkDatabase<D>,
    queue: &[usize],
    n_queries: usize,
    block: usize,
    mut compare: impl FnMut(&[usize], &[bool]) -> Result<Vec<Vec<bool>>, E>,
    params: &SearchParams,
) -> Result<SearchResult, BlockSearchError<E>> {
    let mut w = Walker::new(n_queries, queue.len());
    if let Some(stop) = w.stop(0, params) {
        return Ok(w.finish(0, stop));
    }
    let block = block.clamp(1, MAX_BLOCK);
    let mut start = 0;
    while start < queue.len() {
        let end = start.saturating_add(block).min(queue.len());
        let open: Vec<bool> = w.matched.iter().map(|m| !m).collect();
        let entries = &queue[start..end];
        let outcomes = compare(entries, &open).map_err(BlockSearchError::Compare)?;
        if outcomes.len() != entries.len() || outcomes.iter().any(|o| o.len() != n_queries) {
            return Err(BlockSearchError::Shape {
                entries: entries.len(),
                outcomes: outcomes.len(),
            });
        }
        for (k, outcome) in outcomes.iter().enumerate() {
            let pos = start + k;
            let entry = queue[pos];
            if let Some(e) = db.entries.get(entry) {
                w.visit(pos, entry, e.location, |q| open[q] && outcome[q], params);
            }
            if let Some(stop) = w.stop(pos + 1, params) {
                return Ok(w.finish(pos + 1, stop));
            }
        }
        start = end;
    }
    Ok(w.finish(queue.len(), StopReason::QueueExhausted))
}

#[cfg(test)]
mod tests;
