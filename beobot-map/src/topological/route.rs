//! Shortest routes (Dijkstra over undirected edges of cost = length) and along-graph
//! distance fields on the topological map.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::{EdgeLocation, Location, TopologicalMap, TopologicalMapError};

/// One edge of a route, traversed `from` → `to` when `forward`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RouteStep {
    /// Edge index.
    pub edge: usize,
    /// True when the edge is driven from its `from` node to its `to` node.
    pub forward: bool,
}

/// The turn made at a node between two consecutive route steps.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RouteTurn {
    /// The node where the turn happens.
    pub node: usize,
    /// Signed heading change in radians, in (−π, π]; positive = left (counter-clockwise).
    pub angle_rad: f32,
}

/// A shortest route between two locations.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Route {
    /// Total length in meters (partial first and last edges included).
    pub length_m: f64,
    /// Where the route starts.
    pub start: EdgeLocation,
    /// Where the route ends.
    pub goal: EdgeLocation,
    /// Edges in driving order. The first and last may be driven only in part; a part of
    /// zero length (start or goal exactly on a node) is left out.
    pub steps: Vec<RouteStep>,
    /// The turn at each node between consecutive steps (`steps.len() - 1` entries).
    pub turns: Vec<RouteTurn>,
}

/// Along-graph distances from one source location to every node, for fast repeated
/// distance queries (eq. 5.4 evaluates one per particle and landmark match).
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceField {
    source: EdgeLocation,
    node_dist: Vec<f64>,
}

impl DistanceField {
    /// The source location as an edge location.
    #[must_use]
    pub fn source(&self) -> EdgeLocation {
        self.source
    }

    /// Along-graph distance in meters from the source to each node (∞ if unreachable).
    #[must_use]
    pub fn node_distances_m(&self) -> &[f64] {
        &self.node_dist
    }

    /// Along-graph distance in meters from the source to `el` (∞ if unreachable).
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidEdgeLocation`] when `el` is not valid on `map`, or
    /// `map` is not the map the field was built on (a different node count).
    pub fn to_edge_location(
        &self,
        map: &TopologicalMap,
        el: EdgeLocation,
    ) -> Result<f64, TopologicalMapError> {
        map.validate_edge_location(el)?;
        let e = map.edges[el.edge];
        let (Some(&df), Some(&dt)) = (self.node_dist.get(e.from), self.node_dist.get(e.to)) else {
            return Err(TopologicalMapError::InvalidEdgeLocation {
                edge: el.edge,
                offset_m: el.offset_m,
            });
        };
        let len = map.edge_len[el.edge];
        let via_nodes = (df + el.offset_m).min(dt + (len - el.offset_m));
        Ok(if el.edge == self.source.edge {
            via_nodes.min((el.offset_m - self.source.offset_m).abs())
        } else {
            via_nodes
        })
    }

    /// Along-graph distance in meters from the source to `loc` (∞ if unreachable).
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidLocation`].
    pub fn to_location(
        &self,
        map: &TopologicalMap,
        loc: Location,
    ) -> Result<f64, TopologicalMapError> {
        self.to_edge_location(map, map.edge_location(loc)?)
    }
}

/// Min-heap entry (BinaryHeap is a max-heap; order reversed, ties by node for determinism).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    cost: f64,
    node: usize,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .cost
            .total_cmp(&self.cost)
            .then_with(|| other.node.cmp(&self.node))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Dijkstra from the two end nodes of `source`; returns node distances and, per node, the
/// (edge, previous node) it was reached by (`None` for the two seeds and unreached nodes).
fn dijkstra(map: &TopologicalMap, source: EdgeLocation) -> (Vec<f64>, Vec<Option<(usize, usize)>>) {
    let n = map.nodes.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut prev = vec![None; n];
    let e = map.edges[source.edge];
    let len = map.edge_len[source.edge];
    let mut heap = BinaryHeap::new();
    for (node, cost) in [(e.from, source.offset_m), (e.to, len - source.offset_m)] {
        if cost < dist[node] {
            dist[node] = cost;
            heap.push(Entry { cost, node });
        }
    }
    while let Some(Entry { cost, node }) = heap.pop() {
        if cost > dist[node] {
            continue;
        }
        for &(edge, other) in &map.adjacency[node] {
            let c = cost + map.edge_len[edge];
            if c < dist[other] {
                dist[other] = c;
                prev[other] = Some((edge, node));
                heap.push(Entry {
                    cost: c,
                    node: other,
                });
            }
        }
    }
    (dist, prev)
}

impl TopologicalMap {
    /// Along-graph distances from `loc` to every node (Dijkstra, edges undirected).
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidLocation`].
    ///
    /// ```
    /// use beobot_map::topological::{Location, TopologicalMap};
    /// use nalgebra::Point2;
    /// let nodes = vec![Point2::new(0.0, 0.0), Point2::new(10.0, 0.0), Point2::new(10.0, 5.0)];
    /// let map = TopologicalMap::new(nodes, vec![[0, 1], [1, 2]], vec![vec![0], vec![1]]).unwrap();
    /// let field = map.distance_field(Location::new(0, 0.3)).unwrap();
    /// assert_eq!(field.node_distances_m(), &[3.0, 7.0, 12.0]);
    /// let d = field.to_location(&map, Location::new(1, 0.5)).unwrap();
    /// assert_eq!(d, 9.5);
    /// ```
    pub fn distance_field(&self, loc: Location) -> Result<DistanceField, TopologicalMapError> {
        let source = self.edge_location(loc)?;
        let (node_dist, _) = dijkstra(self, source);
        Ok(DistanceField { source, node_dist })
    }

    /// Along-graph (shortest-route) distance in meters between two locations.
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidLocation`], [`TopologicalMapError::Unreachable`].
    pub fn distance_m(&self, a: Location, b: Location) -> Result<f64, TopologicalMapError> {
        let d = self.distance_field(a)?.to_location(self, b)?;
        if d.is_finite() {
            Ok(d)
        } else {
            Err(TopologicalMapError::Unreachable)
        }
    }

    /// Shortest route from `start` to `goal` (Dijkstra over edges of cost = length, driven
    /// either way), as edges in order plus the turn angle at each node.
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidLocation`], [`TopologicalMapError::Unreachable`].
    ///
    /// ```
    /// use beobot_map::topological::{Location, TopologicalMap};
    /// use nalgebra::Point2;
    /// // 0 ─ 1 going east, then north to 2: a left turn of 90° at node 1.
    /// let nodes = vec![Point2::new(0.0, 0.0), Point2::new(10.0, 0.0), Point2::new(10.0, 5.0)];
    /// let map = TopologicalMap::new(nodes, vec![[0, 1], [1, 2]], vec![vec![0, 1]]).unwrap();
    /// let route = map.shortest_route(Location::new(0, 0.2), Location::new(0, 0.8)).unwrap();
    /// assert!((route.length_m - 9.0).abs() < 1e-9);
    /// assert_eq!(route.steps.len(), 2);
    /// assert_eq!(route.turns[0].node, 1);
    /// assert!((route.turns[0].angle_rad - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    /// ```
    pub fn shortest_route(
        &self,
        start: Location,
        goal: Location,
    ) -> Result<Route, TopologicalMapError> {
        let s = self.edge_location(start)?;
        let g = self.edge_location(goal)?;
        let (dist, prev) = dijkstra(self, s);
        let ge = self.edges[g.edge];
        let glen = self.edge_len[g.edge];
        // Arrive on the goal edge from its `from` node (driving forward) or its `to` node.
        let via_from = dist[ge.from] + g.offset_m;
        let via_to = dist[ge.to] + (glen - g.offset_m);
        let direct = (s.edge == g.edge).then(|| (g.offset_m - s.offset_m).abs());
        let best_via = via_from.min(via_to);
        if let Some(d) = direct.filter(|&d| d <= best_via) {
            let steps = if d > 0.0 {
                vec![RouteStep {
                    edge: s.edge,
                    forward: g.offset_m > s.offset_m,
                }]
            } else {
                Vec::new()
            };
            return Ok(Route {
                length_m: d,
                start: s,
                goal: g,
                steps,
                turns: Vec::new(),
            });
        }
        if !best_via.is_finite() {
            return Err(TopologicalMapError::Unreachable);
        }
        let (entry_node, goal_forward, goal_part) = if via_from <= via_to {
            (ge.from, true, g.offset_m)
        } else {
            (ge.to, false, glen - g.offset_m)
        };
        // Walk back from the entry node to a seed (an end node of the start edge).
        let mut rev = Vec::new();
        let mut at = entry_node;
        while let Some((edge, from)) = prev[at] {
            rev.push(RouteStep {
                edge,
                forward: self.edges[edge].from == from,
            });
            at = from;
        }
        let se = self.edges[s.edge];
        let (start_forward, start_part) = if at == se.to {
            (true, self.edge_len[s.edge] - s.offset_m)
        } else {
            (false, s.offset_m)
        };
        let mut steps = Vec::with_capacity(rev.len() + 2);
        if start_part > 0.0 {
            steps.push(RouteStep {
                edge: s.edge,
                forward: start_forward,
            });
        }
        steps.extend(rev.into_iter().rev());
        if goal_part > 0.0 {
            steps.push(RouteStep {
                edge: g.edge,
                forward: goal_forward,
            });
        }
        let turns = steps.windows(2).map(|w| self.turn(w[0], w[1])).collect();
        Ok(Route {
            length_m: best_via,
            start: s,
            goal: g,
            steps,
            turns,
        })
    }

    /// Heading change between two consecutive steps at their shared node.
    fn turn(&self, a: RouteStep, b: RouteStep) -> RouteTurn {
        let ends = |st: RouteStep| {
            let e = self.edges[st.edge];
            if st.forward {
                (e.from, e.to)
            } else {
                (e.to, e.from)
            }
        };
        let (a0, node) = ends(a);
        let (_, b1) = ends(b);
        let (p0, p1, p2) = (self.nodes[a0], self.nodes[node], self.nodes[b1]);
        let (din, dout) = (p1 - p0, p2 - p1);
        let cross = din.x * dout.y - din.y * dout.x;
        let dot = din.dot(&dout);
        let mut angle_rad = cross.atan2(dot);
        if angle_rad <= -std::f32::consts::PI {
            angle_rad = std::f32::consts::PI;
        }
        RouteTurn { node, angle_rad }
    }
}
