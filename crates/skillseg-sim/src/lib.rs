//! Physically based, deterministic simulator of kinesthetic demonstrations.
mod geometry;
mod motion;
mod params;
mod sim;
mod style;

pub use params::{MAX_USERS, SimError, SimParams, TaskKind, parse_kinds};
pub use style::UserStyle;
