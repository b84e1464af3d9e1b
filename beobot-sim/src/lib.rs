//! A deterministic 2-D campus simulator for the Beobot 2.0 robot, and the episode runner that
//! closes the loop from sensors to motor commands through beobot-loc, beobot-map and
//! beobot-nav (dissertation ch. 5), plus the nearness-diagram test of Table 2.6.
//!
//! * [`world`]: the JSON world file (topological map, corridors, walls, obstacles, landmarks,
//!   gist confusion, crowd levels, routes), validated on load.
//! * [`builtin`]: three campus routes modelled on Table 5.1.
//! * [`geometry`]: parry2d laser ray casts and footprint collisions.
//! * [`crowd`], [`sensors`]: pedestrians and the noisy sensors, all drawn from the seed.
//! * [`episode`]: one route driven end to end, its summary and per-step records.
//! * [`nd_test`]: the nine obstacle configurations of 2.5.1 × 10 speeds with
//!   `beobot_nav::nearness_diagram` in the loop.
//! * [`plot`]: the trajectory colored by localization error (Fig. 5.18) as SVG.
//!
//! Frames: the world's map frame, meters, x east, y north, angles counter-clockwise from x;
//! the robot frame has x forward and y left. An episode uses one RNG seeded from its seed and
//! no threads, so a seed gives the same trajectory on any machine and thread count;
//! [`run_episodes`] runs several in parallel with rayon.
//!
//! ```
//! use beobot_sim::{builtin, episode::{run_episode, EpisodeConfig}};
//! let world = builtin::short_world();
//! let ep = run_episode(&world, &EpisodeConfig::new("short", 1, "low")).unwrap();
//! assert!(ep.summary.reached && ep.summary.collisions == 0);
//! ```
#![deny(missing_docs)]

pub mod builtin;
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
