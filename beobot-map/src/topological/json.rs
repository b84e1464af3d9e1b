//! JSON load/save of the topological map (serde, serde_json), validated on load.
//!
//! Format: `{"nodes":[[x,y],...],"edges":[{"from":i,"to":j},...],"segments":[[e,...],...]}`
//! with coordinates in meters. Unknown fields are rejected.

use std::io::{Read, Write};

use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use super::{Edge, MAX_JSON_BYTES, TopologicalMap, TopologicalMapError};

fn too_long(count: usize) -> TopologicalMapError {
    TopologicalMapError::TooLarge {
        what: "JSON bytes",
        count,
        max: MAX_JSON_BYTES,
    }
}

#[derive(Serialize)]
struct MapDataRef<'a> {
    nodes: &'a [Point2<f32>],
    edges: &'a [Edge],
    segments: &'a [Vec<usize>],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapData {
    nodes: Vec<Point2<f32>>,
    edges: Vec<Edge>,
    segments: Vec<Vec<usize>>,
}

impl Serialize for TopologicalMap {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        MapDataRef {
            nodes: &self.nodes,
            edges: &self.edges,
            segments: &self.segments,
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for TopologicalMap {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let d = MapData::deserialize(deserializer)?;
        Self::from_parts(d.nodes, d.edges, d.segments).map_err(serde::de::Error::custom)
    }
}

impl TopologicalMap {
    /// Loads and validates a map from JSON text.
    ///
    /// # Errors
    /// [`TopologicalMapError::Json`] for malformed JSON or a wrong shape;
    /// [`TopologicalMapError::TooLarge`] for text longer than [`MAX_JSON_BYTES`]; the
    /// validation errors of [`TopologicalMap::new`] (dangling or zero-length edges,
    /// disconnected segments, too many elements, ...) as their own variants.
    ///
    /// ```
    /// use beobot_map::topological::{TopologicalMap, TopologicalMapError};
    /// let json = r#"{"nodes":[[0,0],[4,3]],"edges":[{"from":0,"to":1}],"segments":[[0]]}"#;
    /// let map = TopologicalMap::from_json_str(json).unwrap();
    /// assert_eq!(map.segment_length_m(0), Some(5.0));
    /// let bad = r#"{"nodes":[[0,0],[0,0]],"edges":[{"from":0,"to":1}],"segments":[[0]]}"#;
    /// assert!(matches!(
    ///     TopologicalMap::from_json_str(bad),
    ///     Err(TopologicalMapError::ZeroLengthEdge { edge: 0 })
    /// ));
    /// ```
    pub fn from_json_str(json: &str) -> Result<Self, TopologicalMapError> {
        if json.len() > MAX_JSON_BYTES {
            return Err(too_long(json.len()));
        }
        let d: MapData = serde_json::from_str(json)?;
        Self::from_parts(d.nodes, d.edges, d.segments)
    }

    /// Loads and validates a map from a JSON reader (see [`from_json_str`](Self::from_json_str)).
    ///
    /// # Errors
    /// As [`from_json_str`](Self::from_json_str) (at most [`MAX_JSON_BYTES`] are read);
    /// I/O errors arrive as `Json`.
    pub fn from_json_reader<R: Read>(reader: R) -> Result<Self, TopologicalMapError> {
        let mut bytes = Vec::new();
        reader
            .take(MAX_JSON_BYTES as u64 + 1)
            .read_to_end(&mut bytes)
            .map_err(serde_json::Error::io)?;
        if bytes.len() > MAX_JSON_BYTES {
            return Err(too_long(bytes.len()));
        }
        let d: MapData = serde_json::from_slice(&bytes)?;
        Self::from_parts(d.nodes, d.edges, d.segments)
    }

    /// The map as compact JSON text.
    ///
    /// # Errors
    /// [`TopologicalMapError::Json`] (not expected for a valid map).
    pub fn to_json_string(&self) -> Result<String, TopologicalMapError> {
        Ok(serde_json::to_string(self)?)
    }

    /// Writes the map as compact JSON.
    ///
    /// # Errors
    /// [`TopologicalMapError::Json`] wrapping write failures.
    pub fn to_json_writer<W: Write>(&self, writer: W) -> Result<(), TopologicalMapError> {
        Ok(serde_json::to_writer(writer, self)?)
    }
}
