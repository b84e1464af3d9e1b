//! One module per subcommand, each with an `Args` (clap) and a `run`.

pub(crate) mod decode;
pub(crate) mod demo;
pub(crate) mod gist;
pub(crate) mod keypoints;
pub(crate) mod match_;
pub(crate) mod params;
pub(crate) mod pipeline;
pub(crate) mod plan;
pub(crate) mod road;
pub(crate) mod saliency;
pub(crate) mod segment;
pub(crate) mod simulate;
