//! The Python package `skillseg` (its compiled part, `skillseg._skillseg`): demonstrations
//! as NumPy arrays and data frames, models, offline and online recognition, simulation and
//! evaluation, on the same library code as the `skillseg` binary, with the same messages.
//!
//! Long work (reading, training, recognising, simulating, evaluating) runs with the GIL
//! released, so other Python threads go on meanwhile.

mod demo;
mod model;
mod online;
mod task;

use pyo3::prelude::*;

pyo3::create_exception!(
    skillseg,
    SkillsegError,
    pyo3::exceptions::PyValueError,
    "Invalid input or a failed operation; the message is the one the `skillseg` binary prints \
     (file, line or sample, column and problem)."
);

/// The exception of an error, with its whole chain as the CLI prints it after `error: `.
fn error(err: anyhow::Error) -> PyErr {
    SkillsegError::new_err(format!("{err:#}"))
}

/// The exception of a plain message.
fn message(text: impl Into<String>) -> PyErr {
    SkillsegError::new_err(text.into())
}

/// The compiled part of the `skillseg` package; import `skillseg` instead.
#[pymodule]
mod _skillseg {
    #[pymodule_export]
    use super::SkillsegError;
    #[pymodule_export]
    use super::demo::{Demonstration, read};
    #[pymodule_export]
    use super::model::{Model, evaluate_json, simulate_json, train_model};
    #[pymodule_export]
    use super::online::{Event, OnlineRecognizer};
    #[pymodule_export]
    use super::task::{Segment, TaskProgram};
}
