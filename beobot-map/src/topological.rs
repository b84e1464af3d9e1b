//! Topological map of dissertation 5.2.1 (Siagian & Itti 2009, section III).
//!
//! The map is a graph G = {V, E}: nodes carry metric coordinates (meters), each edge costs
//! its Euclidean length, and a **segment** is an ordered list of connected edges, the unit
//! that gist classifies. A robot [`Location`] is `(segment, fraction)`, the fraction being
//! the travelled length along the segment normalized by the segment length (0 at its first
//! node, 1 at its last). Locations convert to an [`EdgeLocation`] (edge, meters from the
//! edge's `from` node) and to a metric point.
//!
//! Segments are directed by their edge order: a positive distance moves a location towards
//! fraction 1. Past a segment end, motion continues on a segment that *starts* at the end
//! node (moving backwards past a segment start, on one that *ends* there); when several do,
//! the caller's chooser or RNG picks one, and when none does the location stays at the end
//! (the intersection rule of 5.2.1). Routing ([`TopologicalMap::shortest_route`]) treats
//! edges as undirected, since the robot may drive a road either way.
//!
//! Construction validates the graph once ([`TopologicalMap::new`]); everything downstream
//! trusts it. JSON load/save (feature `serde`) goes through the same validation.
//!
//! Limits: at most [`MAX_MAP_ELEMENTS`] nodes, edges and segments, [`MAX_SEGMENT_EDGES`]
//! edge references in all segments, [`MAX_JSON_BYTES`] of JSON text; node coordinates are finite and within ±[`MAX_COORDINATE_M`] (10⁷ m), every edge
//! is longer than 0 and at most [`MAX_EDGE_LENGTH_M`] (10⁷ m). A move accepts any finite
//! distance and costs time independent of it: the remaining distance around a loop without
//! choices is reduced arithmetically, and a single move may pass at most
//! [`MAX_BRANCH_CHOICES`] intersections where it has to choose (more is an error).
//!
//! ```
//! use beobot_map::topological::{Location, TopologicalMap};
//! use nalgebra::Point2;
//!
//! // An L-shaped segment: 3 m east, then 4 m north.
//! let nodes = vec![Point2::new(0.0, 0.0), Point2::new(3.0, 0.0), Point2::new(3.0, 4.0)];
//! let map = TopologicalMap::new(nodes, vec![[0, 1], [1, 2]], vec![vec![0, 1]]).unwrap();
//! assert_eq!(map.segment_length_m(0), Some(7.0));
//! let loc = Location::new(0, 5.0 / 7.0);
//! let p = map.point(loc).unwrap();
//! assert!((p.x - 3.0).abs() < 1e-6 && (p.y - 2.0).abs() < 1e-6);
//! ```

use nalgebra::Point2;

#[cfg(feature = "serde")]
mod json;
mod motion;
mod route;
#[cfg(test)]
mod tests;

pub use motion::{Advance, Walk};
pub use route::{DistanceField, Route, RouteStep, RouteTurn};

/// Largest accepted absolute node coordinate, meters (10 000 km).
pub const MAX_COORDINATE_M: f32 = 1e7;
/// Largest accepted edge length, meters (10 000 km).
pub const MAX_EDGE_LENGTH_M: f64 = 1e7;
/// Most nodes, edges or segments a map may have (2²⁰ each).
pub const MAX_MAP_ELEMENTS: usize = 1 << 20;
/// Most edge references all segments together may list (2²²).
pub const MAX_SEGMENT_EDGES: usize = 1 << 22;
/// Longest JSON text [`TopologicalMap::from_json_str`] and
/// [`TopologicalMap::from_json_reader`] accept (16 MiB): the decoded map takes several times
/// its text, so the text is bounded before decoding.
pub const MAX_JSON_BYTES: usize = 16 << 20;

/// Most intersections with several continuing segments one move may pass (each one a
/// random or chooser pick); a move that would pass more is
/// [`TopologicalMapError::TooManyBranches`]. Bounds the time of a move on maps with
/// branching loops shorter than the distance.
pub const MAX_BRANCH_CHOICES: usize = 1024;

/// Errors of topological-map construction, loading and queries.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TopologicalMapError {
    /// A node coordinate is NaN or infinite; fix the map data.
    #[error("node {node} has a non-finite coordinate")]
    NonFiniteNode {
        /// Index of the offending node.
        node: usize,
    },
    /// A node coordinate is farther than [`MAX_COORDINATE_M`] from 0.
    #[error("node {node} has a coordinate beyond ±1e7 m")]
    NodeOutOfRange {
        /// Index of the offending node.
        node: usize,
    },
    /// An edge is longer than [`MAX_EDGE_LENGTH_M`].
    #[error("edge {edge} is {length_m} m long, more than the 1e7 m limit")]
    EdgeTooLong {
        /// Index of the offending edge.
        edge: usize,
        /// Its length.
        length_m: f64,
    },
    /// A move would pass more than [`MAX_BRANCH_CHOICES`] intersections where it has to
    /// choose (a distance far longer than the branching loops it runs around).
    #[error("the move passes more than {limit} intersections with a choice")]
    TooManyBranches {
        /// The limit.
        limit: usize,
    },
    /// The map has more elements than its documented limit ([`MAX_MAP_ELEMENTS`],
    /// [`MAX_SEGMENT_EDGES`], [`MAX_JSON_BYTES`]).
    #[error("map has {count} {what}, more than the limit of {max}")]
    TooLarge {
        /// What was counted: "nodes", "edges", "segments", "segment edges" or "JSON bytes".
        what: &'static str,
        /// How many there are (for a reader, at least this many).
        count: usize,
        /// The limit.
        max: usize,
    },
    /// An edge names a node that does not exist.
    #[error("edge {edge} refers to node {node}, but the map has {nodes} nodes")]
    DanglingEdge {
        /// Index of the offending edge.
        edge: usize,
        /// The missing node index.
        node: usize,
        /// Number of nodes in the map.
        nodes: usize,
    },
    /// An edge joins two nodes at the same position (or a node to itself): its cost would
    /// be zero and fractions along it undefined.
    #[error("edge {edge} has zero length")]
    ZeroLengthEdge {
        /// Index of the offending edge.
        edge: usize,
    },
    /// A segment has no edges.
    #[error("segment {segment} has no edges")]
    EmptySegment {
        /// Index of the offending segment.
        segment: usize,
    },
    /// A segment lists an edge index that does not exist.
    #[error("segment {segment} refers to edge {edge}, but the map has {edges} edges")]
    UnknownEdge {
        /// Index of the offending segment.
        segment: usize,
        /// The missing edge index.
        edge: usize,
        /// Number of edges in the map.
        edges: usize,
    },
    /// Two consecutive edges of a segment share no node, so the segment is not a
    /// continuous path.
    #[error("segment {segment} is disconnected between its edges {position} and {}", position + 1)]
    DisconnectedSegment {
        /// Index of the offending segment.
        segment: usize,
        /// Position (within the segment) of the edge after which the path breaks.
        position: usize,
    },
    /// A location names a segment that does not exist, or its fraction is not in [0, 1].
    #[error("invalid location: segment {segment} (map has {segments}), fraction {fraction}")]
    InvalidLocation {
        /// Segment index of the location.
        segment: usize,
        /// Fraction of the location.
        fraction: f64,
        /// Number of segments in the map.
        segments: usize,
    },
    /// An edge location names an edge that does not exist or an offset outside the edge.
    #[error("invalid edge location: edge {edge}, offset {offset_m} m")]
    InvalidEdgeLocation {
        /// Edge index.
        edge: usize,
        /// Offset in meters.
        offset_m: f64,
    },
    /// The edge of an edge location is not part of the requested segment.
    #[error("edge {edge} is not part of segment {segment}")]
    EdgeNotInSegment {
        /// Edge index.
        edge: usize,
        /// Segment index.
        segment: usize,
    },
    /// A move distance is NaN or infinite (or, for [`TopologicalMap::walk`], negative).
    #[error("move distance {distance_m} m is not finite")]
    NonFiniteDistance {
        /// The distance passed in.
        distance_m: f64,
    },
    /// A chooser returned an index outside the candidate list it was given.
    #[error("chooser returned {choice} for {candidates} candidates")]
    BadChoice {
        /// The returned index.
        choice: usize,
        /// Number of candidates offered.
        candidates: usize,
    },
    /// No path joins the two locations.
    #[error("no route between the two locations")]
    Unreachable,
    /// The JSON text is malformed or does not describe a map.
    #[cfg(feature = "serde")]
    #[error("map JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// An undirected edge between two nodes; its cost is its length (5.2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Edge {
    /// Index of the first node; edge offsets are measured from here.
    pub from: usize,
    /// Index of the second node.
    pub to: usize,
}

/// A robot location on the map: segment index and normalized length along it (5.2.1,
/// x = (k, l)).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Location {
    /// Segment index k.
    pub segment: usize,
    /// Travelled length along the segment over the segment length, l in [0, 1].
    pub fraction: f64,
}

impl Location {
    /// A location on `segment` at `fraction` (not validated until used with a map).
    #[must_use]
    pub const fn new(segment: usize, fraction: f64) -> Self {
        Self { segment, fraction }
    }
}

/// A point on an edge: edge index and distance in meters from the edge's `from` node.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EdgeLocation {
    /// Edge index.
    pub edge: usize,
    /// Meters from the edge's `from` node, in [0, edge length].
    pub offset_m: f64,
}

/// Validated topological map (5.2.1). Build with [`TopologicalMap::new`] or load from JSON.
#[derive(Debug, Clone, PartialEq)]
pub struct TopologicalMap {
    nodes: Vec<Point2<f32>>,
    edges: Vec<Edge>,
    segments: Vec<Vec<usize>>,
    // Derived once at construction.
    edge_len: Vec<f64>,
    /// Per segment: node sequence n_0..n_k traversed in segment order.
    seg_nodes: Vec<Vec<usize>>,
    /// Per segment: cumulative length at each node of `seg_nodes` (first 0, last = length).
    seg_cum: Vec<Vec<f64>>,
    /// Per node: segments whose first node it is.
    starts_at: Vec<Vec<usize>>,
    /// Per node: segments whose last node it is.
    ends_at: Vec<Vec<usize>>,
    /// Per node: incident (edge, other node).
    adjacency: Vec<Vec<(usize, usize)>>,
    /// Per edge: segments containing it.
    edge_segments: Vec<Vec<usize>>,
}

impl TopologicalMap {
    /// Builds and validates a map.
    ///
    /// * `nodes`: metric coordinates in meters (finite).
    /// * `edges`: `[from, to]` node index pairs; each must have positive length.
    /// * `segments`: per segment the ordered edge indices; consecutive edges must share a
    ///   node. The first edge is traversed away from the node it does not share with the
    ///   second (a one-edge segment runs `from` → `to`).
    ///
    /// # Errors
    /// [`TopologicalMapError::NonFiniteNode`], [`DanglingEdge`](TopologicalMapError::DanglingEdge),
    /// [`ZeroLengthEdge`](TopologicalMapError::ZeroLengthEdge),
    /// [`EmptySegment`](TopologicalMapError::EmptySegment),
    /// [`UnknownEdge`](TopologicalMapError::UnknownEdge) and
    /// [`DisconnectedSegment`](TopologicalMapError::DisconnectedSegment).
    ///
    /// ```
    /// use beobot_map::topological::{TopologicalMap, TopologicalMapError};
    /// use nalgebra::Point2;
    /// let nodes = vec![Point2::new(0.0, 0.0), Point2::new(1.0, 0.0)];
    /// let err = TopologicalMap::new(nodes, vec![[0, 2]], vec![vec![0]]).unwrap_err();
    /// assert!(matches!(err, TopologicalMapError::DanglingEdge { edge: 0, node: 2, .. }));
    /// ```
    pub fn new(
        nodes: Vec<Point2<f32>>,
        edges: Vec<[usize; 2]>,
        segments: Vec<Vec<usize>>,
    ) -> Result<Self, TopologicalMapError> {
        let edges = edges
            .into_iter()
            .map(|[from, to]| Edge { from, to })
            .collect();
        Self::from_parts(nodes, edges, segments)
    }

    fn from_parts(
        nodes: Vec<Point2<f32>>,
        edges: Vec<Edge>,
        segments: Vec<Vec<usize>>,
    ) -> Result<Self, TopologicalMapError> {
        let refs = segments
            .iter()
            .map(Vec::len)
            .fold(0usize, usize::saturating_add);
        for (what, count, max) in [
            ("nodes", nodes.len(), MAX_MAP_ELEMENTS),
            ("edges", edges.len(), MAX_MAP_ELEMENTS),
            ("segments", segments.len(), MAX_MAP_ELEMENTS),
            ("segment edges", refs, MAX_SEGMENT_EDGES),
        ] {
            if count > max {
                return Err(TopologicalMapError::TooLarge { what, count, max });
            }
        }
        if let Some(node) = nodes
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(TopologicalMapError::NonFiniteNode { node });
        }
        let max = MAX_COORDINATE_M;
        if let Some(node) = nodes
            .iter()
            .position(|p| p.x.abs() > max || p.y.abs() > max)
        {
            return Err(TopologicalMapError::NodeOutOfRange { node });
        }
        let mut edge_len = Vec::with_capacity(edges.len());
        let mut adjacency = vec![Vec::new(); nodes.len()];
        for (i, e) in edges.iter().enumerate() {
            for node in [e.from, e.to] {
                if node >= nodes.len() {
                    return Err(TopologicalMapError::DanglingEdge {
                        edge: i,
                        node,
                        nodes: nodes.len(),
                    });
                }
            }
            let (a, b) = (nodes[e.from], nodes[e.to]);
            let len = f64::from(b.x - a.x).hypot(f64::from(b.y - a.y));
            if e.from == e.to || len <= 0.0 {
                return Err(TopologicalMapError::ZeroLengthEdge { edge: i });
            }
            if len > MAX_EDGE_LENGTH_M {
                return Err(TopologicalMapError::EdgeTooLong {
                    edge: i,
                    length_m: len,
                });
            }
            edge_len.push(len);
            adjacency[e.from].push((i, e.to));
            adjacency[e.to].push((i, e.from));
        }
        let mut seg_nodes = Vec::with_capacity(segments.len());
        let mut seg_cum = Vec::with_capacity(segments.len());
        let mut starts_at = vec![Vec::new(); nodes.len()];
        let mut ends_at = vec![Vec::new(); nodes.len()];
        let mut edge_segments = vec![Vec::new(); edges.len()];
        for (s, seg) in segments.iter().enumerate() {
            if seg.is_empty() {
                return Err(TopologicalMapError::EmptySegment { segment: s });
            }
            if let Some(&edge) = seg.iter().find(|&&e| e >= edges.len()) {
                return Err(TopologicalMapError::UnknownEdge {
                    segment: s,
                    edge,
                    edges: edges.len(),
                });
            }
            let seq = segment_node_sequence(&edges, seg).map_err(|position| {
                TopologicalMapError::DisconnectedSegment {
                    segment: s,
                    position,
                }
            })?;
            let mut cum = Vec::with_capacity(seq.len());
            cum.push(0.0);
            for &e in seg {
                cum.push(cum.last().copied().unwrap_or(0.0) + edge_len[e]);
            }
            starts_at[seq[0]].push(s);
            ends_at[seq[seq.len() - 1]].push(s);
            for &e in seg {
                // Segments come in order, so only the last entry can be `s`: O(1), not a
                // scan (a segment may repeat an edge many times).
                if edge_segments[e].last() != Some(&s) {
                    edge_segments[e].push(s);
                }
            }
            seg_nodes.push(seq);
            seg_cum.push(cum);
        }
        Ok(Self {
            nodes,
            edges,
            segments,
            edge_len,
            seg_nodes,
            seg_cum,
            starts_at,
            ends_at,
            adjacency,
            edge_segments,
        })
    }

    /// Node coordinates in meters.
    #[must_use]
    pub fn nodes(&self) -> &[Point2<f32>] {
        &self.nodes
    }

    /// The edges.
    #[must_use]
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// Per segment, its ordered edge indices.
    #[must_use]
    pub fn segments(&self) -> &[Vec<usize>] {
        &self.segments
    }

    /// Number of segments N_segment.
    #[must_use]
    pub fn segment_count(&self) -> usize {
        self.segments.len()
    }

    /// Length (= cost W_e) of edge `edge` in meters; `None` for an unknown edge.
    #[must_use]
    pub fn edge_length_m(&self, edge: usize) -> Option<f64> {
        self.edge_len.get(edge).copied()
    }

    /// Length of segment `segment` in meters (sum of its edge lengths); `None` for an
    /// unknown segment.
    #[must_use]
    pub fn segment_length_m(&self, segment: usize) -> Option<f64> {
        self.seg_cum.get(segment).and_then(|c| c.last()).copied()
    }

    /// Length of a segment known to exist (validated by the caller).
    fn seg_len(&self, segment: usize) -> f64 {
        let cum = &self.seg_cum[segment];
        cum[cum.len() - 1]
    }

    /// Node sequence of a segment in traversal order (one more than its edge count);
    /// `None` for an unknown segment.
    #[must_use]
    pub fn segment_nodes(&self, segment: usize) -> Option<&[usize]> {
        self.seg_nodes.get(segment).map(Vec::as_slice)
    }

    /// Segments that contain `edge` (possibly none); `None` for an unknown edge.
    #[must_use]
    pub fn segments_of_edge(&self, edge: usize) -> Option<&[usize]> {
        self.edge_segments.get(edge).map(Vec::as_slice)
    }

    /// Segments whose first node is `node`: where motion continues past a segment ending
    /// there; `None` for an unknown node.
    #[must_use]
    pub fn segments_starting_at(&self, node: usize) -> Option<&[usize]> {
        self.starts_at.get(node).map(Vec::as_slice)
    }

    /// Segments whose last node is `node`; `None` for an unknown node.
    #[must_use]
    pub fn segments_ending_at(&self, node: usize) -> Option<&[usize]> {
        self.ends_at.get(node).map(Vec::as_slice)
    }

    /// Diagonal of the nodes' bounding box in meters (0 for an empty map); eq. 5.4 uses 5 %
    /// of it as the landmark σ.
    #[must_use]
    pub fn diagonal_m(&self) -> f64 {
        let Some(first) = self.nodes.first() else {
            return 0.0;
        };
        let (mut lo, mut hi) = (*first, *first);
        for p in &self.nodes {
            lo.x = lo.x.min(p.x);
            lo.y = lo.y.min(p.y);
            hi.x = hi.x.max(p.x);
            hi.y = hi.y.max(p.y);
        }
        f64::from(hi.x - lo.x).hypot(f64::from(hi.y - lo.y))
    }

    /// Checks that `loc` names an existing segment and a fraction in [0, 1].
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidLocation`].
    pub fn validate(&self, loc: Location) -> Result<(), TopologicalMapError> {
        if loc.segment < self.segments.len() && (0.0..=1.0).contains(&loc.fraction) {
            Ok(())
        } else {
            Err(TopologicalMapError::InvalidLocation {
                segment: loc.segment,
                fraction: loc.fraction,
                segments: self.segments.len(),
            })
        }
    }

    /// Meters travelled from the segment start to `loc`.
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidLocation`].
    pub fn along_m(&self, loc: Location) -> Result<f64, TopologicalMapError> {
        self.validate(loc)?;
        Ok(loc.fraction * self.seg_len(loc.segment))
    }

    /// Converts a location to (edge, meters from that edge's `from` node). At an interior
    /// node the later edge of the segment is returned.
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidLocation`].
    pub fn edge_location(&self, loc: Location) -> Result<EdgeLocation, TopologicalMapError> {
        let along = self.along_m(loc)?;
        let (pos, within) = self.segment_position(loc.segment, along);
        let edge = self.segments[loc.segment][pos];
        let forward = self.edges[edge].from == self.seg_nodes[loc.segment][pos];
        let offset_m = if forward {
            within
        } else {
            self.edge_len[edge] - within
        };
        Ok(EdgeLocation { edge, offset_m })
    }

    /// Position in the segment's edge list and meters along that edge (in segment order).
    fn segment_position(&self, segment: usize, along_m: f64) -> (usize, f64) {
        let cum = &self.seg_cum[segment];
        let n_edges = cum.len() - 1;
        // Index of the last cumulative value <= along, clamped to a valid edge.
        let pos = cum
            .partition_point(|&c| c <= along_m)
            .saturating_sub(1)
            .min(n_edges - 1);
        let within = (along_m - cum[pos]).clamp(0.0, self.edge_len[self.segments[segment][pos]]);
        (pos, within)
    }

    /// Metric coordinates (meters) of a location.
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidLocation`].
    pub fn point(&self, loc: Location) -> Result<Point2<f32>, TopologicalMapError> {
        let el = self.edge_location(loc)?;
        Ok(self.edge_point(el))
    }

    /// Metric coordinates (meters) of an edge location.
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidEdgeLocation`].
    pub fn point_on_edge(&self, el: EdgeLocation) -> Result<Point2<f32>, TopologicalMapError> {
        self.validate_edge_location(el)?;
        Ok(self.edge_point(el))
    }

    /// Metric coordinates of a valid edge location (callers inside the crate validated it).
    fn edge_point(&self, el: EdgeLocation) -> Point2<f32> {
        let e = self.edges[el.edge];
        let (a, b) = (self.nodes[e.from], self.nodes[e.to]);
        let t = (el.offset_m / self.edge_len[el.edge]) as f32;
        a + (b - a) * t
    }

    /// Converts an edge location to a location on `segment` (which must contain the edge).
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidEdgeLocation`] or
    /// [`TopologicalMapError::EdgeNotInSegment`].
    pub fn location_on_segment(
        &self,
        segment: usize,
        el: EdgeLocation,
    ) -> Result<Location, TopologicalMapError> {
        self.validate_edge_location(el)?;
        let not_in = TopologicalMapError::EdgeNotInSegment {
            edge: el.edge,
            segment,
        };
        let seg = self.segments.get(segment).ok_or(not_in)?;
        let pos = seg.iter().position(|&e| e == el.edge).ok_or(
            TopologicalMapError::EdgeNotInSegment {
                edge: el.edge,
                segment,
            },
        )?;
        let forward = self.edges[el.edge].from == self.seg_nodes[segment][pos];
        let within = if forward {
            el.offset_m
        } else {
            self.edge_len[el.edge] - el.offset_m
        };
        let fraction =
            ((self.seg_cum[segment][pos] + within) / self.seg_len(segment)).clamp(0.0, 1.0);
        Ok(Location { segment, fraction })
    }

    pub(crate) fn validate_edge_location(
        &self,
        el: EdgeLocation,
    ) -> Result<(), TopologicalMapError> {
        if el.edge < self.edges.len() && (0.0..=self.edge_len[el.edge]).contains(&el.offset_m) {
            Ok(())
        } else {
            Err(TopologicalMapError::InvalidEdgeLocation {
                edge: el.edge,
                offset_m: el.offset_m,
            })
        }
    }
}

/// Node sequence of a segment, or the position after which it breaks.
fn segment_node_sequence(edges: &[Edge], seg: &[usize]) -> Result<Vec<usize>, usize> {
    let first = edges[seg[0]];
    let mut seq = Vec::with_capacity(seg.len() + 1);
    // Orient the first edge so that its last node is shared with the second edge.
    let start = match seg.get(1).map(|&e| edges[e]) {
        Some(next) if first.to != next.from && first.to != next.to => first.to,
        _ => first.from,
    };
    seq.push(start);
    let mut at = start;
    for (position, &e) in seg.iter().enumerate() {
        let edge = edges[e];
        at = if edge.from == at {
            edge.to
        } else if edge.to == at {
            edge.from
        } else {
            return Err(position.saturating_sub(1));
        };
        seq.push(at);
    }
    Ok(seq)
}
