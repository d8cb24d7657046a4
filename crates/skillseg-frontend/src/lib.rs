//! What skillseg's front ends share: the `skillseg` binary and the Python package read
//! demonstrations and models from the same paths, with the same messages, and use the same
//! built-in default model (simulated, trained and cached on first use).
//!
//! Long work reports through a [`Progress`]: the CLI draws bars, the Python package stays
//! quiet but for notes. Errors are [`anyhow::Error`]s whose `{:#}` form is the message both
//! front ends show (file, line, column and problem).

pub mod default_model;
mod demos;
mod models;
mod progress;
mod simulation;

pub use demos::{
    DemoReader, LoadedDemo, NO_GRIPPER, demonstration_files, display_paths, is_bag,
    is_layout_error, plain_program,
};
pub use models::{
    file_sha256, load_model, load_model_file, params_for_search, params_with_overrides,
    params_with_settings, save_model_file, train,
};
pub use progress::{Progress, Quiet};
pub use simulation::{parse_rate, simulate, simulate_to_directory, simulate_users};
