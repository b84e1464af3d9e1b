//! One module per subcommand, each with an `Args` (clap) and a `run`.

pub(crate) mod demo;
pub(crate) mod plan;
