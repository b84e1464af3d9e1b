#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

pub mod builtin;
pub mod camera;
pub mod crowd;
pub mod episode;
pub mod geometry;
pub mod nd_test;
pub mod plot;
pub mod sensors;
pub mod world;

use rayon::prelude::*;

/// Errors of the simulator.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A world-file field out of its limits.
    #[error("world: {field}: {reason}")]
    World {
        /// The field, as a JSON path (`corridors[2].width_m`).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Malformed world JSON.
    #[error("world JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// An input over its size limit.
    #[error("{what}: {len} is more than {max}")]
    TooLarge {
        /// What.
        what: &'static str,
        /// Its size.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// A route the world does not have.
    #[error("unknown route {route:?}; the world has {known:?}")]
    UnknownRoute {
        /// The name asked for.
        route: String,
        /// The world's routes.
        known: Vec<String>,
    },
    /// A bad parameter.
    #[error("{name}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The localizer failed.
    #[error("localization: {0}")]
    Loc(#[from] beobot_loc::LocError),
    /// The navigator failed.
    #[error("navigation: {0}")]
    Nav(#[from] beobot_nav::NavError),
    /// The camera mode's road recognizer failed on a rendered frame.
    #[error("camera: {0}")]
    Camera(String),
}

/// Runs several episodes in parallel (rayon); the results are in `configs` order and each
/// is the same as [`episode::run_episode`] gives alone.
///
/// # Errors
/// The first episode's error, in `configs` order.
pub fn run_episodes(
    world: &world::World,
    configs: &[episode::EpisodeConfig],
) -> Result<Vec<episode::Episode>, SimError> {
    configs
        .par_iter()
        .map(|c| episode::run_episode(world, c))
        .collect()
}
