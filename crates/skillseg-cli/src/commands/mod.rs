//! One module per subcommand: its clap arguments and its `run` function.

pub mod adapt;
pub mod compare;
pub mod convert;
pub mod cv;
pub mod demo;
pub mod evaluate;
pub mod execute;
pub mod inspect;
pub mod inspect_model;
pub mod plot;
pub mod report;
pub mod segment;
#[cfg(feature = "parquet")]
pub mod segment_dataset;
pub mod serve;
pub mod simulate;
pub mod train;
