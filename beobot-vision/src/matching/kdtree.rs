//! Randomised kd-forest with best-bin-first search (Beis & Lowe 1997; Silpa-Anan & Hartley
//! 2008; the FLANN `KDTreeIndex` design that Lowe's recognizer and OpenCV's `FlannBasedMatcher`
//! use).
//!
//! Why our own and not a crate: the kd-tree crates on crates.io (kiddo, kdtree) are exact
//! searches over float coordinates with a fixed dimension and store copies of the points;
//! for 128 byte-valued dimensions an exact kd-tree degenerates to a scan, and what SIFT
//! matching needs is FLANN's approximate search with a bounded number of distance checks,
//! several randomised trees sharing one priority queue, and u8 distances. That is ~200 lines.
//!
//! Each tree splits on a dimension drawn at random among the 5 of highest variance (estimated
//! from 100 points of the node) at that dimension's mean; leaves hold up to `leaf_size`
//! points. A query descends every tree once, queueing the far side of every split with the
//! squared distance to the split plane added to the node's bound, then keeps popping the
//! closest queued node until `max_checks` database descriptors have been compared.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::par::prelude::*;
use rand::RngExt;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;

use super::{Neighbors, distance2};
use crate::VisionError;
use crate::sift::{DESCRIPTOR_LEN, Descriptor};

/// Parameters of [`KdForest`]. `Default` is FLANN's usual SIFT setting (4 trees) with
/// 8-point leaves and 1024 checks, which finds >= 90 % of exact nearest neighbors on our
/// benchmark database (see benches/benches/sift.rs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct KdForestParams {
    /// Number of randomised trees, `1..=`[`MAX_TREES`] (each is a full index of the
    /// database).
    pub trees: usize,
    /// Most points in a leaf (>= 1).
    pub leaf_size: usize,
    /// Database descriptors compared per query before the search stops (>= 1). More checks,
    /// more exact and slower; `usize::MAX` makes the search exact.
    pub max_checks: usize,
    /// Seed of the generator that shuffles points and picks split dimensions.
    pub seed: u64,
}

/// Largest accepted [`KdForestParams::trees`] (FLANN's SIFT settings use 4 to 16).
pub const MAX_TREES: usize = 64;

impl Default for KdForestParams {
    fn default() -> Self {
        Self {
            trees: 4,
            leaf_size: 8,
            max_checks: 1024,
            seed: 0,
        }
    }
}

/// Node of a tree: a split on `dim` at `value` with children `a` (below) and `b`, or a leaf
/// holding `indices[a..b]`.
#[derive(Debug, Clone, Copy)]
struct Node {
    dim: u8,
    leaf: bool,
    value: f32,
    a: u32,
    b: u32,
}

#[derive(Debug, Clone)]
struct Tree {
    nodes: Vec<Node>,
    indices: Vec<u32>,
}

/// An approximate nearest-neighbor index over SIFT descriptors. It owns the database.
#[derive(Debug, Clone)]
pub struct KdForest {
    database: Vec<Descriptor>,
    trees: Vec<Tree>,
    params: KdForestParams,
}

const SAMPLE: usize = 100;
const RAND_DIMS: usize = 5;

/// Per-thread search state, reused across queries.
struct Scratch {
    heap: BinaryHeap<Reverse<(u32, u32, u32)>>,
    stamp: Vec<u32>,
    epoch: u32,
}

impl KdForest {
    /// Builds the forest over `database` (which it keeps).
    ///
    /// Errors: [`VisionError::InvalidParameter`] for zero or more than [`MAX_TREES`] trees,
    /// zero leaf size or checks, or a database of more than `u32::MAX` descriptors. An empty database is accepted (every
    /// search then returns `None`).
    ///
    /// # Example
    /// ```
    /// use beobot_vision::matching::{KdForest, KdForestParams};
    /// let db: Vec<[u8; 128]> = (0..200u32).map(|i| [(i % 251) as u8; 128]).collect();
    /// let index = KdForest::build(db, KdForestParams::default()).unwrap();
    /// let n = index.knn2(&[37u8; 128]).unwrap();
    /// assert_eq!((n.best, n.best_distance2), (37, 0));
    /// ```
    pub fn build(database: Vec<Descriptor>, params: KdForestParams) -> Result<Self, VisionError> {
        let seeds = Self::tree_seeds(&params, database.len())?;
        let trees = seeds
            .into_iter()
            .map(|s| build_tree(&database, params.leaf_size, s))
            .collect();
        Ok(Self {
            database,
            trees,
            params,
        })
    }

    /// [`KdForest::build`] with one tree per rayon task; the same trees.
    ///
    /// Errors: as [`KdForest::build`].
    pub fn build_parallel(
        database: Vec<Descriptor>,
        params: KdForestParams,
    ) -> Result<Self, VisionError> {
        let seeds = Self::tree_seeds(&params, database.len())?;
        let trees = seeds
            .into_par_iter()
            .map(|s| build_tree(&database, params.leaf_size, s))
            .collect();
        Ok(Self {
            database,
            trees,
            params,
        })
    }

    /// Checks the parameters and the database size, then draws one seed per tree, so the
    /// serial and parallel builds make identical trees.
    fn tree_seeds(params: &KdForestParams, len: usize) -> Result<Vec<u64>, VisionError> {
        let bad = |name, reason: &str| VisionError::InvalidParameter {
            name,
            reason: reason.to_string(),
        };
        if params.trees == 0 || params.trees > MAX_TREES {
            return Err(bad("trees", "must be in 1..=64"));
        }
        if params.leaf_size == 0 {
            return Err(bad("leaf_size", "must be >= 1"));
        }
        if params.max_checks == 0 {
            return Err(bad("max_checks", "must be >= 1"));
        }
        if u32::try_from(len).is_err() {
            return Err(bad("database", "more than u32::MAX descriptors"));
        }
        let mut rng = StdRng::seed_from_u64(params.seed);
        Ok((0..params.trees).map(|_| rng.random()).collect())
    }

    /// The indexed descriptors.
    #[must_use]
    pub fn database(&self) -> &[Descriptor] {
        &self.database
    }

    /// The parameters it was built with.
    #[must_use]
    pub fn params(&self) -> &KdForestParams {
        &self.params
    }

    /// Approximate two nearest neighbors of one query; `None` for an empty database.
    #[must_use]
    pub fn knn2(&self, query: &Descriptor) -> Option<Neighbors> {
        let mut s = self.scratch();
        self.search(query, self.params.max_checks, &mut s)
    }

    /// Approximate two nearest neighbors of every query, with `max_checks` overriding the
    /// built-in budget.
    #[must_use]
    pub fn knn2_batch(&self, queries: &[Descriptor], max_checks: usize) -> Vec<Option<Neighbors>> {
        let mut s = self.scratch();
        queries
            .iter()
            .map(|q| self.search(q, max_checks.max(1), &mut s))
            .collect()
    }

    /// [`KdForest::knn2_batch`] with the queries spread over rayon's thread pool.
    #[must_use]
    pub fn knn2_batch_parallel(
        &self,
        queries: &[Descriptor],
        max_checks: usize,
    ) -> Vec<Option<Neighbors>> {
        queries
            .par_iter()
            .map_init(
                || self.scratch(),
                |s, q| self.search(q, max_checks.max(1), s),
            )
            .collect()
    }

    fn scratch(&self) -> Scratch {
        Scratch {
            heap: BinaryHeap::new(),
            stamp: vec![0; self.database.len()],
            epoch: 0,
        }
    }

    fn search(&self, q: &Descriptor, max_checks: usize, s: &mut Scratch) -> Option<Neighbors> {
        if self.database.is_empty() {
            return None;
        }
        s.epoch = s.epoch.wrapping_add(1);
        if s.epoch == 0 {
            s.stamp.fill(0);
            s.epoch = 1;
        }
        s.heap.clear();
        let mut best = Neighbors::empty();
        let mut checks = 0usize;
        for t in 0..self.trees.len() {
            self.descend(q, t, 0, 0, &mut best, &mut checks, s);
        }
        while checks < max_checks {
            let Some(Reverse((bound, t, node))) = s.heap.pop() else {
                break;
            };
            // The bound is a true lower bound, so nothing in this branch can beat the second.
            if bound >= best.second_distance2 {
                break;
            }
            self.descend(q, t as usize, node, bound, &mut best, &mut checks, s);
        }
        best.finish()
    }

    #[allow(clippy::too_many_arguments)]
    fn descend(
        &self,
        q: &Descriptor,
        t: usize,
        mut node: u32,
        bound: u32,
        best: &mut Neighbors,
        checks: &mut usize,
        s: &mut Scratch,
    ) {
        let tree = &self.trees[t];
        loop {
            let n = tree.nodes[node as usize];
            if n.leaf {
                for &i in &tree.indices[n.a as usize..n.b as usize] {
                    let iu = i as usize;
                    if s.stamp[iu] == s.epoch {
                        continue;
                    }
                    s.stamp[iu] = s.epoch;
                    *checks += 1;
                    let d = distance2(q, &self.database[iu]);
                    if d < best.second_distance2 {
                        best.offer(iu, d);
                    }
                }
                return;
            }
            let diff = f32::from(q[n.dim as usize]) - n.value;
            let (near, far) = if diff < 0.0 { (n.a, n.b) } else { (n.b, n.a) };
            // Squared distance to the plane, rounded down so the bound stays a lower bound.
            let far_bound = bound.saturating_add((diff * diff).floor() as u32);
            if far_bound < best.second_distance2 {
                s.heap.push(Reverse((far_bound, t as u32, far)));
            }
            node = near;
        }
    }
}

fn build_tree(db: &[Descriptor], leaf_size: usize, seed: u64) -> Tree {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut indices: Vec<u32> = (0..db.len() as u32).collect();
    indices.shuffle(&mut rng);
    let mut nodes = vec![Node {
        dim: 0,
        leaf: true,
        value: 0.0,
        a: 0,
        b: indices.len() as u32,
    }];
    // Explicit stack of nodes to split: (node id, start, end).
    let mut stack = vec![(0usize, 0usize, indices.len())];
    while let Some((id, start, end)) = stack.pop() {
        if end - start <= leaf_size {
            nodes[id] = Node {
                dim: 0,
                leaf: true,
                value: 0.0,
                a: start as u32,
                b: end as u32,
            };
            continue;
        }
        let slice = &mut indices[start..end];
        // Mean and variance per dimension from up to SAMPLE points (the slice is shuffled).
        let m = slice.len().min(SAMPLE);
        let mut sum = [0u32; DESCRIPTOR_LEN];
        let mut sum2 = [0u64; DESCRIPTOR_LEN];
        for &i in &slice[..m] {
            for (k, &v) in db[i as usize].iter().enumerate() {
                sum[k] += u32::from(v);
                sum2[k] += u64::from(v) * u64::from(v);
            }
        }
        let mut var: Vec<(f64, usize)> = (0..DESCRIPTOR_LEN)
            .map(|k| {
                let mean = f64::from(sum[k]) / m as f64;
                (sum2[k] as f64 / m as f64 - mean * mean, k)
            })
            .collect();
        var.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let dim = var[rng.random_range(0..RAND_DIMS)].1;
        let value = sum[dim] as f32 / m as f32;
        // Partition: left holds values below the mean.
        let mut lim = 0;
        for j in 0..slice.len() {
            if f32::from(db[slice[j] as usize][dim]) < value {
                slice.swap(lim, j);
                lim += 1;
            }
        }
        if lim == 0 || lim == slice.len() {
            // Everything sampled agrees in this dimension: split in halves. The plane bound
            // stays valid because the points on both sides then sit on (or beyond) it.
            let pivot = slice.len() / 2;
            slice.select_nth_unstable_by_key(pivot, |&i| db[i as usize][dim]);
            let v = f32::from(db[slice[pivot] as usize][dim]);
            let (left, right) = (nodes.len(), nodes.len() + 1);
            nodes.push(nodes[id]);
            nodes.push(nodes[id]);
            nodes[id] = Node {
                dim: dim as u8,
                leaf: false,
                value: v,
                a: left as u32,
                b: right as u32,
            };
            stack.push((left, start, start + pivot));
            stack.push((right, start + pivot, end));
            continue;
        }
        let (left, right) = (nodes.len(), nodes.len() + 1);
        nodes.push(nodes[id]);
        nodes.push(nodes[id]);
        nodes[id] = Node {
            dim: dim as u8,
            leaf: false,
            value,
            a: left as u32,
            b: right as u32,
        };
        stack.push((left, start, start + lim));
        stack.push((right, start + lim, end));
    }
    Tree { nodes, indices }
}
