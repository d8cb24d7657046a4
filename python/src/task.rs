//! The task program (TASK_FORMAT.md) and its segments as Python objects.

use crate::message;
use pyo3::prelude::*;
use pyo3::types::IntoPyDict;
use skillseg_recognize::{Stage, TaskSegment};

/// A JSON value as Python objects (dicts, lists, floats, ...), through Python's own parser so
/// that numbers come out as `json.loads` gives them.
pub(crate) fn json_to_python<'py>(
    py: Python<'py>,
    value: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|err| message(err.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The columns of [`TaskProgram::to_dataframe`], in order.
const COLUMNS: [&str; 31] = [
    "label",
    "start",
    "end",
    "start_index",
    "end_index",
    "stage",
    "score",
    "novelty",
    "uncertain",
    "duration",
    "start_position_x",
    "start_position_y",
    "start_position_z",
    "end_position_x",
    "end_position_y",
    "end_position_z",
    "start_orientation_w",
    "start_orientation_x",
    "start_orientation_y",
    "start_orientation_z",
    "end_orientation_w",
    "end_orientation_x",
    "end_orientation_y",
    "end_orientation_z",
    "peak_force",
    "mean_force",
    "peak_torque",
    "path_length",
    "start_gripper_width",
    "end_gripper_width",
    "scores",
];

/// One row of [`TaskProgram::to_dataframe`]: the segment's fields with the parameters' vectors
/// spread over columns. NaN has no JSON form, so a missing score or novelty is `None`, which
/// pandas reads as NaN in a float column.
fn row(segment: &TaskSegment) -> serde_json::Value {
    let p = &segment.parameters;
    let mut row = serde_json::json!({
        "label": segment.label.name(),
        "start": segment.start,
        "end": segment.end,
        "start_index": segment.start_index,
        "end_index": segment.end_index,
        "stage": stage_name(segment.stage),
        "score": segment.scores.first().map(|s| s.score),
        "novelty": segment.novelty,
        "uncertain": segment.uncertain,
        "duration": p.duration,
        "peak_force": p.peak_force,
        "mean_force": p.mean_force,
        "peak_torque": p.peak_torque,
        "path_length": p.path_length,
        "start_gripper_width": p.start_gripper_width,
        "end_gripper_width": p.end_gripper_width,
        "scores": segment.scores.iter().map(|s| (s.label.name(), s.score)).collect::<Vec<_>>(),
    });
    let vectors: [(&str, &[f64], &[&str]); 4] = [
        ("start_position", &p.start_position, &["x", "y", "z"]),
        ("end_position", &p.end_position, &["x", "y", "z"]),
        (
            "start_orientation",
            &p.start_orientation,
            &["w", "x", "y", "z"],
        ),
        ("end_orientation", &p.end_orientation, &["w", "x", "y", "z"]),
    ];
    for (name, values, axes) in vectors {
        for (value, axis) in values.iter().zip(axes) {
            row[format!("{name}_{axis}")] = (*value).into();
        }
    }
    row
}

fn stage_name(stage: Stage) -> &'static str {
    match stage {
        Stage::Predicting => "predicting",
        Stage::Preliminary => "preliminary",
        Stage::Final => "final",
    }
}

/// The recognised task: its skills in time order, tiling the demonstration
/// (`skillseg segment --json` prints the same program as `to_json()`).
#[pyclass(frozen, module = "skillseg")]
pub struct TaskProgram {
    pub(crate) inner: skillseg_recognize::TaskProgram,
}

#[pymethods]
impl TaskProgram {
    /// Reads a program from the JSON of `to_json()` or `skillseg segment --json`.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<TaskProgram> {
        serde_json::from_str(text)
            .map(|inner| TaskProgram { inner })
            .map_err(|err| message(format!("not a task program: {err}")))
    }

    /// The segments, in time order.
    #[getter]
    fn segments(&self) -> Vec<Segment> {
        self.inner
            .segments
            .iter()
            .map(|segment| Segment {
                inner: segment.clone(),
            })
            .collect()
    }

    /// The recognised skill sequence, one label per segment.
    #[getter]
    fn sequence(&self) -> Vec<&'static str> {
        self.inner.sequence().iter().map(|s| s.name()).collect()
    }

    /// The JSON of TASK_FORMAT.md, as `skillseg segment --json` prints it.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.inner).map_err(|err| message(err.to_string()))
    }

    /// The program as a plain dict (the parsed JSON).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &self.inner)
    }

    /// A pandas data frame, one row per segment: label, times, indices, stage, the best score,
    /// novelty (NaN where there is none), uncertain, every parameter (positions and
    /// orientations as `_x`, `_y`, ... columns) and the `(label, score)` pairs.
    fn to_dataframe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let rows: Vec<_> = self.inner.segments.iter().map(row).collect();
        let columns: Vec<&str> = COLUMNS.to_vec();
        py.import("pandas")?.getattr("DataFrame")?.call(
            (json_to_python(py, &rows)?,),
            Some(&[("columns", columns)].into_py_dict(py)?),
        )
    }

    fn __len__(&self) -> usize {
        self.inner.segments.len()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<TaskProgram>()
            .is_ok_and(|other| other.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        format!("TaskProgram({})", self.sequence().join(", "))
    }
}

/// One recognised skill of a task program.
#[pyclass(frozen, module = "skillseg")]
pub struct Segment {
    pub(crate) inner: TaskSegment,
}

#[pymethods]
impl Segment {
    /// The skill: move, press, slide, contour, peg_in_hole, user, pick, place, open_gripper,
    /// close_gripper (and contact in symbolic-only programs).
    #[getter]
    fn label(&self) -> &'static str {
        self.inner.label.name()
    }

    /// Time of the first sample, seconds.
    #[getter]
    fn start(&self) -> f64 {
        self.inner.start
    }

    /// Time of the first sample after the segment, seconds.
    #[getter]
    fn end(&self) -> f64 {
        self.inner.end
    }

    /// Index of the first sample.
    #[getter]
    fn start_index(&self) -> usize {
        self.inner.start_index
    }

    /// Index one past the last sample.
    #[getter]
    fn end_index(&self) -> usize {
        self.inner.end_index
    }

    /// `predicting`, `preliminary` or `final` (the paper's Fig. 4).
    #[getter]
    fn stage(&self) -> &'static str {
        stage_name(self.inner.stage)
    }

    /// Up to three `(label, score)` pairs, best first; empty for gripper skills.
    #[getter]
    fn scores(&self) -> Vec<(&'static str, f64)> {
        self.inner
            .scores
            .iter()
            .map(|score| (score.label.name(), score.score))
            .collect()
    }

    /// Distance of the segment's features from the training data, in units of the bound
    /// held-out training data stays within; None where the model has no measure.
    #[getter]
    fn novelty(&self) -> Option<f64> {
        self.inner.novelty
    }

    /// Whether the novelty is beyond 1: the label is a guess on unfamiliar data.
    #[getter]
    fn uncertain(&self) -> bool {
        self.inner.uncertain
    }

    /// The skill's parameters for a robot program (duration, positions, orientations, peak
    /// and mean force, peak torque, path length, gripper widths) as a dict.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &self.inner.parameters)
    }

    /// The segment as a dict, as in the program's JSON.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &self.inner)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Segment>()
            .is_ok_and(|other| other.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "Segment({}, {:.3}..{:.3} s, {})",
            self.label(),
            self.inner.start,
            self.inner.end,
            self.stage()
        )
    }
}
