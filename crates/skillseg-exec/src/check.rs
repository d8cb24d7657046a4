//! The closed loop: recognise the execution again and compare it with the program.

use crate::{ExecError, Execution};
use serde::Serialize;
use skillseg_core::Skill;
use skillseg_recognize::{RecognizerModel, TaskProgram, expand};
use std::sync::Arc;

/// How the re-recognised execution compares with the program.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// The program's skill sequence.
    pub program: Vec<Skill>,
    /// The sequence recognised in the execution.
    pub recognised: Vec<Skill>,
    /// Whether the two are equal.
    pub sequence_equal: bool,
    /// The paper's accuracy C: the share of the execution's samples whose recognised skill is
    /// the one being executed.
    pub accuracy: f64,
}

/// Recognises `execution` with `model` (offline, as `skillseg segment`) and compares it
/// with `program`.
pub fn check(
    model: &Arc<RecognizerModel>,
    program: &TaskProgram,
    execution: &Execution,
) -> Result<Check, ExecError> {
    let recognition = model
        .recognize(&execution.samples)
        .map_err(|e| ExecError::Recognition(e.to_string()))?;
    let recognised = recognition.task.sequence();
    let labels = expand(&recognition.combined);
    // One recognised label per sample, as the recogniser tiles the recording.
    let accuracy = if labels.len() == execution.labels.len() {
        skillseg_eval::accuracy(&execution.labels, &labels).unwrap_or(0.0)
    } else {
        0.0
    };
    let program = program.sequence();
    Ok(Check {
        sequence_equal: recognised == program,
        program,
        recognised,
        accuracy,
    })
}
