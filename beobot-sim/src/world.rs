//! The world file: a topological map with the physical campus around it, as JSON (the format
//! is documented with a complete example in this crate's README).
//!
//! Loading validates everything once and names the bad field in the error
//! (`corridors[2].width_m: must be > 0 and at most 100`); a [`World`] is then trusted by the
//! simulator. Frame: the map frame of the topological map, meters, x east, y north, angles
//! counter-clockwise from x.
//!
//! ```
//! use beobot_sim::{builtin, world::World};
//!
//! // A world written as JSON reads back the same; a bad field is refused by name.
//! let world = builtin::short_world();
//! let text = world.to_json_string()?;
//! assert_eq!(World::from_json_str(&text)?, world);
//! let mut json: serde_json::Value = serde_json::from_str(&text)?;
//! json["corridors"][0]["width_m"] = (-1.0).into();
//! let err = World::from_json_str(&json.to_string()).unwrap_err();
//! assert!(err.to_string().contains("corridors[0].width_m"), "{err}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use beobot_map::topological::TopologicalMap;
use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use crate::SimError;

/// Largest world file accepted, bytes (64 MiB).
pub const MAX_WORLD_BYTES: usize = 64 << 20;
/// Largest coordinate magnitude anywhere in a world, meters.
pub const MAX_COORD_M: f32 = 1e5;
/// Most walls, obstacles, landmarks or routes (each).
pub const MAX_ITEMS: usize = 1 << 16;
/// Most pedestrians per meter a crowd may have.
pub const MAX_DENSITY_PER_M: f32 = 5.0;

/// A walkable corridor along one map edge.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Corridor {
    /// Index of the map edge it runs along.
    pub edge: usize,
    /// Walkable width, meters, centerd on the edge; (0, 100].
    pub width_m: f32,
    /// An open area (a plaza): the road boundary is weak, so the road recognizer drops out
    /// more often and reports noisier lines there.
    #[serde(default)]
    pub open: bool,
}

/// A static obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum Obstacle {
    /// A disc (a tree, a bollard).
    Circle {
        /// Center, meters.
        center: Point2<f32>,
        /// Radius, meters; (0, 100].
        radius_m: f32,
    },
    /// A rotated rectangle (a bench, a kiosk).
    Box {
        /// Center, meters.
        center: Point2<f32>,
        /// Half length and half width, meters; each (0, 100].
        half_extents_m: [f32; 2],
        /// Rotation, radians.
        #[serde(default)]
        angle_rad: f32,
    },
}

/// One crowd level: pedestrians per meter of corridor and their walking speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrowdLevel {
    /// Pedestrians per meter of corridor, both directions together; [0, 5].
    pub density_per_m: f32,
    /// Mean walking speed, m/s; [0, 5] (people: about 1.4).
    pub speed_mps: f32,
}

/// The two crowd levels of Table 5.1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Crowd {
    /// Low crowd.
    pub low: CrowdLevel,
    /// High crowd.
    pub high: CrowdLevel,
}

/// A named route: the node sequence the robot drives. Each consecutive node pair must be the
/// first and last node of one map segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RouteSpec {
    /// Route name (unique in the world).
    pub name: String,
    /// Node indices, at least two.
    pub nodes: Vec<usize>,
}

/// A simulated world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    /// World name.
    pub name: String,
    /// The topological map (beobot-map's JSON: `nodes`, `edges`, `segments`).
    pub map: TopologicalMap,
    /// Walkable corridors, at most one per edge; edges without one get no pedestrians and no
    /// road observations.
    pub corridors: Vec<Corridor>,
    /// Walls and building faces, each a polyline of at least two points, meters.
    #[serde(default)]
    pub walls: Vec<Vec<Point2<f32>>>,
    /// Static obstacles.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Landmark positions (salient objects the landmark matcher recognizes), meters.
    #[serde(default)]
    pub landmarks: Vec<Point2<f32>>,
    /// The gist classifier's confusion matrix over the map's segments: row = true segment,
    /// column = reported segment, rows summing to 1. `None`: 0.8 on the diagonal, the rest
    /// spread evenly.
    #[serde(default)]
    pub gist_confusion: Option<Vec<Vec<f64>>>,
    /// Crowd levels.
    pub crowd: Crowd,
    /// Named routes.
    pub routes: Vec<RouteSpec>,
}

fn bad(field: String, reason: &str) -> SimError {
    SimError::World {
        field,
        reason: reason.to_string(),
    }
}

fn check_point(field: String, p: Point2<f32>) -> Result<(), SimError> {
    if p.x.is_finite() && p.y.is_finite() && p.x.abs() <= MAX_COORD_M && p.y.abs() <= MAX_COORD_M {
        Ok(())
    } else {
        Err(bad(field, "must be finite and within 100 km of the origin"))
    }
}

fn check_len(field: String, v: f32, max: f32) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(())
    } else {
        Err(bad(field, &format!("must be > 0 and at most {max}")))
    }
}

impl World {
    /// Parses and validates a world from JSON text.
    ///
    /// # Errors
    /// [`SimError::Json`] for malformed JSON or a missing/unknown field (serde names it),
    /// [`SimError::World`] naming the first field out of its limits, [`SimError::TooLarge`]
    /// for text over [`MAX_WORLD_BYTES`].
    pub fn from_json_str(text: &str) -> Result<Self, SimError> {
        if text.len() > MAX_WORLD_BYTES {
            return Err(SimError::TooLarge {
                what: "world file bytes",
                len: text.len(),
                max: MAX_WORLD_BYTES,
            });
        }
        let w: World = serde_json::from_str(text)?;
        w.validate()?;
        Ok(w)
    }

    /// The world as pretty JSON (loads back with [`World::from_json_str`]).
    ///
    /// # Errors
    /// [`SimError::Json`] (not expected for a valid world).
    pub fn to_json_string(&self) -> Result<String, SimError> {
        Ok(serde_json::to_string_pretty(self)?)
    }

    /// Checks every field; [`World::from_json_str`] calls it.
    ///
    /// # Errors
    /// [`SimError::World`] naming the first bad field.
    pub fn validate(&self) -> Result<(), SimError> {
        let map = &self.map;
        for (i, p) in map.nodes().iter().enumerate() {
            check_point(format!("map.nodes[{i}]"), *p)?;
        }
        for (name, n) in [
            ("walls", self.walls.len()),
            ("obstacles", self.obstacles.len()),
            ("landmarks", self.landmarks.len()),
            ("routes", self.routes.len()),
            ("corridors", self.corridors.len()),
        ] {
            if n > MAX_ITEMS {
                return Err(bad(name.to_string(), "more than 65536 items"));
            }
        }
        let mut seen = vec![false; map.edges().len()];
        for (i, c) in self.corridors.iter().enumerate() {
            if c.edge >= map.edges().len() {
                return Err(bad(
                    format!("corridors[{i}].edge"),
                    "names an edge the map does not have",
                ));
            }
            if std::mem::replace(&mut seen[c.edge], true) {
                return Err(bad(
                    format!("corridors[{i}].edge"),
                    "a second corridor on the same edge",
                ));
            }
            check_len(format!("corridors[{i}].width_m"), c.width_m, 100.0)?;
        }
        for (i, w) in self.walls.iter().enumerate() {
            if w.len() < 2 {
                return Err(bad(format!("walls[{i}]"), "needs at least two points"));
            }
            if w.len() > MAX_ITEMS {
                return Err(bad(format!("walls[{i}]"), "more than 65536 points"));
            }
            for (j, p) in w.iter().enumerate() {
                check_point(format!("walls[{i}][{j}]"), *p)?;
            }
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            match *o {
                Obstacle::Circle { center, radius_m } => {
                    check_point(format!("obstacles[{i}].center"), center)?;
                    check_len(format!("obstacles[{i}].radius_m"), radius_m, 100.0)?;
                }
                Obstacle::Box {
                    center,
                    half_extents_m,
                    angle_rad,
                } => {
                    check_point(format!("obstacles[{i}].center"), center)?;
                    check_len(
                        format!("obstacles[{i}].half_extents_m[0]"),
                        half_extents_m[0],
                        100.0,
                    )?;
                    check_len(
                        format!("obstacles[{i}].half_extents_m[1]"),
                        half_extents_m[1],
                        100.0,
                    )?;
                    if !angle_rad.is_finite() {
                        return Err(bad(format!("obstacles[{i}].angle_rad"), "must be finite"));
                    }
                }
            }
        }
        for (i, p) in self.landmarks.iter().enumerate() {
            check_point(format!("landmarks[{i}]"), *p)?;
        }
        if let Some(m) = &self.gist_confusion {
            let n = map.segment_count();
            if m.len() != n {
                return Err(bad(
                    "gist_confusion".into(),
                    "needs one row per map segment",
                ));
            }
            for (i, row) in m.iter().enumerate() {
                if row.len() != n {
                    return Err(bad(
                        format!("gist_confusion[{i}]"),
                        "needs one column per map segment",
                    ));
                }
                let sum: f64 = row.iter().sum();
                if row.iter().any(|v| !(v.is_finite() && *v >= 0.0)) || (sum - 1.0).abs() > 1e-6 {
                    return Err(bad(
                        format!("gist_confusion[{i}]"),
                        "entries must be >= 0 and sum to 1",
                    ));
                }
            }
        }
        for (name, c) in [
            ("crowd.low", self.crowd.low),
            ("crowd.high", self.crowd.high),
        ] {
            if !(c.density_per_m.is_finite()
                && (0.0..=MAX_DENSITY_PER_M).contains(&c.density_per_m))
            {
                return Err(bad(format!("{name}.density_per_m"), "must lie in [0, 5]"));
            }
            if !(c.speed_mps.is_finite() && (0.0..=5.0).contains(&c.speed_mps)) {
                return Err(bad(format!("{name}.speed_mps"), "must lie in [0, 5]"));
            }
        }
        if self.routes.is_empty() {
            return Err(bad("routes".into(), "needs at least one route"));
        }
        for (i, r) in self.routes.iter().enumerate() {
            if self.routes[..i].iter().any(|q| q.name == r.name) {
                return Err(bad(format!("routes[{i}].name"), "duplicate route name"));
            }
            self.route_legs(r)
                .map_err(|reason| bad(format!("routes[{i}].nodes"), &reason))?;
        }
        Ok(())
    }

    /// The route named `name`.
    ///
    /// # Errors
    /// [`SimError::UnknownRoute`] listing the world's routes.
    pub fn route(&self, name: &str) -> Result<&RouteSpec, SimError> {
        self.routes
            .iter()
            .find(|r| r.name == name)
            .ok_or_else(|| SimError::UnknownRoute {
                route: name.to_string(),
                known: self.routes.iter().map(|r| r.name.clone()).collect(),
            })
    }

    /// The segments a route drives, in order.
    ///
    /// # Errors
    /// A message for nodes that are not consecutive segment ends.
    pub fn route_legs(&self, r: &RouteSpec) -> Result<Vec<usize>, String> {
        if r.nodes.len() < 2 {
            return Err("needs at least two nodes".into());
        }
        let map = &self.map;
        let mut legs = Vec::with_capacity(r.nodes.len() - 1);
        for w in r.nodes.windows(2) {
            let (a, b) = (w[0], w[1]);
            let seg = (0..map.segment_count()).find(|&s| {
                map.segment_nodes(s)
                    .is_some_and(|n| n.first() == Some(&a) && n.last() == Some(&b))
            });
            match seg {
                Some(s) => legs.push(s),
                None => return Err(format!("no segment runs from node {a} to node {b}")),
            }
        }
        Ok(legs)
    }

    /// The corridor on `edge`, if any.
    #[must_use]
    pub fn corridor(&self, edge: usize) -> Option<&Corridor> {
        self.corridors.iter().find(|c| c.edge == edge)
    }

    /// The crowd level by name (`"low"` or `"high"`).
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] for another name.
    pub fn crowd_level(&self, name: &str) -> Result<CrowdLevel, SimError> {
        match name {
            "low" => Ok(self.crowd.low),
            "high" => Ok(self.crowd.high),
            _ => Err(SimError::InvalidParameter {
                name: "crowd",
                reason: "must be \"low\" or \"high\"",
            }),
        }
    }

    /// Row `segment` of the gist confusion matrix (the default when none is given).
    #[must_use]
    pub fn gist_row(&self, segment: usize) -> Vec<f64> {
        let n = self.map.segment_count();
        if let Some(m) = &self.gist_confusion
            && let Some(row) = m.get(segment)
        {
            return row.clone();
        }
        if n == 1 {
            return vec![1.0];
        }
        (0..n)
            .map(|j| {
                if j == segment {
                    0.8
                } else {
                    0.2 / (n - 1) as f64
                }
            })
            .collect()
    }
}
