//! The distributed landmark-database search of dissertation 2.5.2.1 and 2.5.2.3 (Table 2.8):
//! the database is split over `N` worker nodes, each a Zenoh queryable for its shard, and the
//! localizer walks the priority queue a block at a time, asking every shard for the outcomes
//! of its entries in the block. The outcomes are replayed in queue order by
//! `beobot_loc::landmark_search::search_by_blocks`, so the answer is the single-process
//! search's for any `N` and any worker order — unlike the dissertation's master/worker
//! scheme, whose answers changed with the number of workers (Table 2.13).
//!
//! Shard `k` of `N` holds the entries whose index is `k` modulo `N`, so every block spreads
//! over all shards. A worker may serve several shards (`--serve 0,1`); when one that serves a
//! shard dies, its queries are answered by another that serves the same shard, and when none
//! is left the search fails with the shard named: nothing hangs (each query has a timeout)
//! and no answer is silently partial.
//!
//! The database here is synthetic and the same on every node for a seed (`--entries`,
//! `--seed`): each entry a feature vector of `--dims` values on a 400 m loop of four segments;
//! two vectors match when their Euclidean distance is below `--match-distance`. This stands
//! in for the salient-region + SIFT comparison of the real robot, whose cost per comparison
//! (milliseconds on the Beobot's cores) `--work-us` emulates.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use beobot_loc::landmark_search::{
    BlockSearchError, DatabaseEntry, LandmarkDatabase, SearchParams, SearchResult, prioritize,
    search,
};
use beobot_map::topological::{Location, TopologicalMap};
use nalgebra::Point2;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use zenoh::Wait;

use super::bus::Bus;
use super::msg::{self, ShardQuery, ShardReply};
use crate::common::CliError;

/// The synthetic database's shape, shared by the workers and the searcher.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct DbArgs {
    /// Database entries.
    #[arg(long, default_value_t = 100_000)]
    pub(crate) entries: usize,
    /// Seed of the database (and of the searches).
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Values per feature vector.
    #[arg(long, default_value_t = 16)]
    pub(crate) dims: usize,
    /// Two vectors match below this Euclidean distance.
    #[arg(long, default_value_t = 0.1)]
    pub(crate) match_distance: f32,
    /// Emulated cost of one comparison, microseconds (0: the plain distance).
    #[arg(long, default_value_t = 0)]
    pub(crate) work_us: u64,
}

/// Most entries a synthetic database may have.
const MAX_ENTRIES: usize = 10_000_000;
/// Most values per vector.
const MAX_DIMS: usize = 4096;

/// The synthetic map and database.
pub(crate) struct SyntheticDb {
    pub(crate) map: TopologicalMap,
    pub(crate) db: LandmarkDatabase<Vec<f32>>,
    pub(crate) args: DbArgs,
}

impl SyntheticDb {
    /// Builds the database of `args` (the same for the same arguments on any machine).
    pub(crate) fn new(args: &DbArgs) -> Result<Self, CliError> {
        if args.entries == 0 || args.entries > MAX_ENTRIES {
            return Err(CliError::plain(format!(
                "--entries {}: 1..={MAX_ENTRIES}",
                args.entries
            )));
        }
        if args.dims == 0 || args.dims > MAX_DIMS {
            return Err(CliError::plain(format!(
                "--dims {}: 1..={MAX_DIMS}",
                args.dims
            )));
        }
        if !(args.match_distance.is_finite() && args.match_distance >= 0.0) {
            return Err(CliError::plain("--match-distance: a finite value >= 0"));
        }
        let corners = [(0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0)];
        let map = TopologicalMap::new(
            corners.iter().map(|&(x, y)| Point2::new(x, y)).collect(),
            vec![[0, 1], [1, 2], [2, 3], [3, 0]],
            vec![vec![0], vec![1], vec![2], vec![3]],
        )
        .map_err(CliError::plain)?;
        let mut rng = StdRng::seed_from_u64(args.seed);
        let entries = (0..args.entries)
            .map(|i| DatabaseEntry {
                data: (0..args.dims).map(|_| rng.random::<f32>()).collect(),
                location: Location::new(rng.random_range(0..4), rng.random::<f64>()),
                training_order: i as u64,
            })
            .collect();
        let db = LandmarkDatabase::new(&map, entries).map_err(CliError::plain)?;
        Ok(Self {
            map,
            db,
            args: args.clone(),
        })
    }

    /// The locations only, for the searcher's queue and replay.
    pub(crate) fn meta(&self) -> Result<LandmarkDatabase<()>, CliError> {
        let entries = self
            .db
            .entries()
            .iter()
            .map(|e| DatabaseEntry {
                data: (),
                location: e.location,
                training_order: e.training_order,
            })
            .collect();
        LandmarkDatabase::new(&self.map, entries).map_err(CliError::plain)
    }

    /// Whether a query vector matches an entry's (with the emulated work).
    pub(crate) fn is_match(&self, q: &[f32], d: &[f32]) -> bool {
        if self.args.work_us > 0 {
            let until = Instant::now() + Duration::from_micros(self.args.work_us);
            while Instant::now() < until {
                std::hint::spin_loop();
            }
        }
        let d2: f32 = q.iter().zip(d).map(|(a, b)| (a - b) * (a - b)).sum();
        q.len() == d.len() && d2 < self.args.match_distance * self.args.match_distance
    }

    /// Search number `i`: the gist likelihoods, the belief and three query regions, two of
    /// them noisy copies of database entries (so they match) and one random (it does not).
    pub(crate) fn search_case(&self, i: u64) -> (Vec<f64>, Location, Vec<Vec<f32>>) {
        let mut rng = StdRng::seed_from_u64(self.args.seed ^ (i.wrapping_mul(0x9e37_79b9)));
        let phi: Vec<f64> = (0..4).map(|_| rng.random::<f64>() + 0.01).collect();
        let belief = Location::new(rng.random_range(0..4), rng.random::<f64>());
        let n = self.db.len();
        let noise = self.args.match_distance / (4.0 * (self.args.dims as f32).sqrt());
        let mut queries: Vec<Vec<f32>> = (0..2)
            .map(|_| {
                let src = &self.db.entries()[rng.random_range(0..n)].data;
                src.iter()
                    .map(|v| v + noise * (rng.random::<f32>() - 0.5))
                    .collect()
            })
            .collect();
        queries.push((0..self.args.dims).map(|_| rng.random::<f32>()).collect());
        (phi, belief, queries)
    }

    /// The single-process answer, for comparison.
    pub(crate) fn local_search(
        &self,
        i: u64,
        params: &SearchParams,
    ) -> Result<SearchResult, CliError> {
        let (phi, belief, queries) = self.search_case(i);
        let queue = prioritize(&self.map, &self.db, &phi, belief).map_err(CliError::plain)?;
        Ok(search(
            &self.db,
            &queue,
            &queries,
            |q, d| self.is_match(q, d),
            params,
        ))
    }
}

/// Parses `--serve 0,2` (or the single `--shard k`) into the shards a worker serves.
pub(crate) fn served_shards(serve: &str, shards: usize) -> Result<BTreeSet<usize>, CliError> {
    if shards == 0 || shards > 4096 {
        return Err(CliError::plain(format!("--shards {shards}: 1..=4096")));
    }
    let set: BTreeSet<usize> = serve
        .split(',')
        .map(|s| s.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| CliError::plain(format!("--serve {serve:?}: shard numbers like 0,2")))?;
    if let Some(bad) = set.iter().find(|&&k| k >= shards) {
        return Err(CliError::plain(format!(
            "--serve: shard {bad} does not exist (shards 0..{shards})"
        )));
    }
    Ok(set)
}

/// Serves `shards` of the database until the process is stopped.
pub(crate) fn run_worker(
    bus: &Bus,
    db: &SyntheticDb,
    served: &BTreeSet<usize>,
    n_shards: usize,
    name: &str,
) -> Result<(), CliError> {
    let mut queryables = Vec::new();
    for &k in served {
        let key = msg::shard_key(&bus.robot, k);
        let q = bus
            .session
            .declare_queryable(key.clone())
            .complete(true)
            .wait()
            .map_err(|e| CliError::plain(format!("zenoh: queryable {key}: {e}")))?;
        queryables.push((k, q));
    }
    eprintln!(
        "landmarks worker {name}: serving shards {served:?} of {n_shards} ({} entries in all)",
        db.db.len()
    );
    loop {
        let mut idle = true;
        for (k, q) in &queryables {
            while let Ok(Some(query)) = q.try_recv() {
                idle = false;
                let bytes = query
                    .payload()
                    .map(|p| p.to_bytes().into_owned())
                    .unwrap_or_default();
                let reply = match msg::decode::<ShardQuery>(&bytes) {
                    Ok(sq) => ShardReply {
                        search_id: sq.search_id,
                        worker: name.to_string(),
                        outcomes: answer(db, &sq, *k, n_shards),
                    },
                    Err(e) => ShardReply {
                        search_id: 0,
                        worker: name.to_string(),
                        outcomes: Err(e.to_string()),
                    },
                };
                let payload = msg::encode(&reply).map_err(CliError::plain)?;
                if let Err(e) = query.reply(query.key_expr().clone(), payload).wait() {
                    eprintln!("landmarks worker {name}: reply failed: {e}");
                }
            }
        }
        if idle {
            std::thread::sleep(Duration::from_micros(200));
        }
    }
}

/// Outcomes for the entries of one query, all of which must lie in shard `k`.
fn answer(
    db: &SyntheticDb,
    sq: &ShardQuery,
    k: usize,
    n_shards: usize,
) -> Result<Vec<Vec<bool>>, String> {
    if sq.open.len() != sq.queries.len() {
        return Err(format!(
            "{} open flags for {} queries",
            sq.open.len(),
            sq.queries.len()
        ));
    }
    sq.entries
        .iter()
        .map(|&e| {
            let e = e as usize;
            if e % n_shards != k {
                return Err(format!("entry {e} is not in shard {k} of {n_shards}"));
            }
            let entry = db
                .db
                .entries()
                .get(e)
                .ok_or_else(|| format!("entry {e} is beyond the database ({})", db.db.len()))?;
            Ok(sq
                .queries
                .iter()
                .zip(&sq.open)
                .map(|(q, &open)| open && db.is_match(q, &entry.data))
                .collect())
        })
        .collect()
}

/// Asks the shard workers over the bus.
pub(crate) struct DistributedSearch<'a> {
    pub(crate) bus: &'a Bus,
    pub(crate) shards: usize,
    pub(crate) timeout: Duration,
    pub(crate) block: usize,
}

impl DistributedSearch<'_> {
    /// The search of `search` with every comparison done by the workers.
    ///
    /// # Errors
    /// `BlockSearchError::Compare` naming the shard that no worker answered for within the
    /// timeout (after one retry), or a worker's own error.
    pub(crate) fn search(
        &self,
        meta: &LandmarkDatabase<()>,
        queue: &[usize],
        queries: &[Vec<f32>],
        params: &SearchParams,
        search_id: u64,
    ) -> Result<SearchResult, BlockSearchError<String>> {
        let n = self.shards;
        beobot_loc::landmark_search::search_by_blocks(
            meta,
            queue,
            queries.len(),
            self.block,
            |entries, open| {
                let mut per_shard: Vec<Vec<(usize, u32)>> = vec![Vec::new(); n];
                for (pos, &e) in entries.iter().enumerate() {
                    per_shard[e % n].push((pos, e as u32));
                }
                let mut outcomes = vec![vec![false; queries.len()]; entries.len()];
                let asks: Vec<(usize, ShardQuery)> = per_shard
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| !v.is_empty())
                    .map(|(k, v)| {
                        (
                            k,
                            ShardQuery {
                                search_id,
                                entries: v.iter().map(|&(_, e)| e).collect(),
                                open: open.to_vec(),
                                queries: queries.to_vec(),
                            },
                        )
                    })
                    .collect();
                let answers = self.ask_all(&asks)?;
                for ((k, _), answer) in asks.iter().zip(answers) {
                    if answer.len() != per_shard[*k].len() {
                        return Err(format!(
                            "shard {k} answered {} outcomes for {} entries",
                            answer.len(),
                            per_shard[*k].len()
                        ));
                    }
                    for (&(pos, _), o) in per_shard[*k].iter().zip(answer) {
                        outcomes[pos] = o;
                    }
                }
                Ok(outcomes)
            },
            params,
        )
    }

    /// Sends every query at once, then collects the answers; a shard without an answer is
    /// asked once more before the search fails.
    fn ask_all(&self, asks: &[(usize, ShardQuery)]) -> Result<Vec<Vec<Vec<bool>>>, String> {
        let mut pending = Vec::with_capacity(asks.len());
        for (k, q) in asks {
            pending.push(self.send(*k, q)?);
        }
        let mut answers = Vec::with_capacity(asks.len());
        for ((k, q), replies) in asks.iter().zip(pending) {
            let answer = match Self::collect(replies, q.search_id)? {
                Some(a) => a,
                None => {
                    // The worker may have died mid-query; its shard may be served elsewhere.
                    std::thread::sleep(Duration::from_millis(20));
                    Self::collect(self.send(*k, q)?, q.search_id)?.ok_or_else(|| {
                        format!(
                            "landmark shard {k} did not answer within {} ms (no worker serves it)",
                            self.timeout.as_millis()
                        )
                    })?
                }
            };
            answers.push(answer);
        }
        Ok(answers)
    }

    fn send(
        &self,
        k: usize,
        q: &ShardQuery,
    ) -> Result<zenoh::handlers::FifoChannelHandler<zenoh::query::Reply>, String> {
        let payload = msg::encode(q).map_err(|e| e.to_string())?;
        self.bus
            .session
            .get(msg::shard_key(&self.bus.robot, k))
            .payload(payload)
            .timeout(self.timeout)
            .wait()
            .map_err(|e| format!("zenoh: query to shard {k}: {e}"))
    }

    /// The first valid answer, `None` when the query ended without one.
    fn collect(
        replies: zenoh::handlers::FifoChannelHandler<zenoh::query::Reply>,
        search_id: u64,
    ) -> Result<Option<Vec<Vec<bool>>>, String> {
        while let Ok(reply) = replies.recv() {
            let Ok(sample) = reply.result() else { continue };
            match msg::decode::<ShardReply>(&sample.payload().to_bytes()) {
                Ok(r) if r.search_id == search_id => {
                    return r
                        .outcomes
                        .map(Some)
                        .map_err(|e| format!("worker {}: {e}", r.worker));
                }
                Ok(_) => continue,
                Err(e) => return Err(format!("shard reply: {e}")),
            }
        }
        Ok(None)
    }
}
