//! `Demonstration`: a recording as the library holds it, to and from NumPy arrays and pandas
//! data frames with the CSV v1 column names, checked as the CSV reader checks a file.

use crate::{error, message};
use numpy::ndarray::{Array2, ArrayView1, ArrayView2, Ix1, Ix2};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use skillseg_core::nalgebra::{Quaternion, Vector3};
use skillseg_core::{DemoMeta, GripperState, Sample, Skill};
use skillseg_frontend::{DemoReader, Quiet};
use skillseg_io::{COLUMNS, LABEL_COLUMN, QUATERNION_TOLERANCE, ReadErrorKind};
use std::borrow::Cow;
use std::path::PathBuf;

/// A kinesthetic demonstration: samples in strictly increasing time (pose of the sensor
/// frame, wrench in the sensor frame, gripper), with ground-truth labels or without.
///
/// Make one with `skillseg.read(path)`, `Demonstration.from_arrays(...)` or
/// `Demonstration.from_dataframe(df)`; every value is checked as the CSV reader checks a file,
/// and a bad one raises `SkillsegError` naming the sample and column.
#[pyclass(frozen, module = "skillseg")]
pub struct Demonstration {
    pub(crate) inner: skillseg_core::Demonstration,
}

/// Reads a demonstration: a CSV v1 file (`.csv`, `.csv.gz`) or a rosbag2 bag (directory with
/// `metadata.yaml`, `.mcap`, `.db3`), whose topics are found with `topics`: a preset
/// (`default`, `franka`, `ur-robotiq`) or a TOML topic map file.
#[pyfunction]
#[pyo3(signature = (path, topics = None))]
pub fn read(py: Python<'_>, path: PathBuf, topics: Option<String>) -> PyResult<Demonstration> {
    py.detach(|| {
        let reader = match &topics {
            Some(topics) => DemoReader::with_topics(topics)?,
            None => DemoReader::default(),
        };
        reader.read(&path, &Quiet)
    })
    .map(|inner| Demonstration { inner })
    .map_err(error)
}

/// The numeric columns of CSV v1 without `gripper_state`, in file order.
const NUMBER_COLUMNS: usize = COLUMNS.len() - 1;

/// One demonstration's columns as views (no copies), checked and turned into samples.
struct Columns<'a> {
    source: &'a str,
    /// `time` .. `gripper_width`, in file order.
    numbers: [ArrayView1<'a, f64>; NUMBER_COLUMNS],
    gripper_state: ArrayView1<'a, f64>,
    labels: Option<Vec<Option<String>>>,
}

impl Columns<'_> {
    fn sample_error(&self, index: usize, column: &str, problem: impl std::fmt::Display) -> PyErr {
        message(format!(
            "{}: sample {index}: column {column}: {problem}",
            self.source
        ))
    }

    /// Checks every value as the CSV reader does (finite numbers, strictly increasing time,
    /// unit quaternions, gripper states, labels all present or all absent) and builds the
    /// demonstration.
    fn demonstration(&self) -> PyResult<skillseg_core::Demonstration> {
        let count = self.numbers[0].len();
        for (name, column) in COLUMNS.iter().zip(&self.numbers).skip(1) {
            if column.len() != count {
                return Err(message(format!(
                    "{}: column {name} has {} values for {count} times",
                    self.source,
                    column.len()
                )));
            }
        }
        if self.gripper_state.len() != count {
            return Err(message(format!(
                "{}: column gripper_state has {} values for {count} times",
                self.source,
                self.gripper_state.len()
            )));
        }
        if count == 0 {
            return Err(message(format!("{}: no samples", self.source)));
        }
        let mut samples = Vec::with_capacity(count);
        for index in 0..count {
            let mut values = [0.0; NUMBER_COLUMNS];
            for ((value, column), name) in values.iter_mut().zip(&self.numbers).zip(COLUMNS) {
                *value = column[index];
                if !value.is_finite() {
                    return Err(self.sample_error(
                        index,
                        name,
                        ReadErrorKind::NonFinite(value.to_string()),
                    ));
                }
            }
            let [
                time,
                px,
                py,
                pz,
                qw,
                qx,
                qy,
                qz,
                fx,
                fy,
                fz,
                tx,
                ty,
                tz,
                gripper_width,
            ] = values;
            if let Some(previous) = samples.last().map(|s: &Sample| s.time)
                && time <= previous
            {
                return Err(self.sample_error(
                    index,
                    "time",
                    format!(
                        "time {time} is not after the previous sample's time {previous} \
                         (sample {})",
                        index - 1
                    ),
                ));
            }
            let orientation = Quaternion::new(qw, qx, qy, qz);
            let norm = orientation.norm();
            if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
                return Err(self.sample_error(
                    index,
                    "quat_w..quat_z",
                    ReadErrorKind::QuaternionNorm {
                        norm,
                        tolerance: QUATERNION_TOLERANCE,
                    },
                ));
            }
            let state = self.gripper_state[index];
            let gripper_state = (state.fract() == 0.0 && state.abs() <= 1.0)
                .then(|| GripperState::from_code(state as i64).ok())
                .flatten()
                .ok_or_else(|| {
                    self.sample_error(
                        index,
                        "gripper_state",
                        ReadErrorKind::GripperState(state.to_string()),
                    )
                })?;
            samples.push(Sample {
                time,
                position: Vector3::new(px, py, pz),
                orientation,
                force: Vector3::new(fx, fy, fz),
                torque: Vector3::new(tx, ty, tz),
                gripper_width,
                gripper_state,
            });
        }
        let labels = self.labels.as_deref().map(|l| self.skills(l)).transpose()?;
        let meta = DemoMeta {
            source: self.source.to_owned(),
            nominal_rate_hz: None,
        };
        skillseg_core::Demonstration::new(meta, samples, labels.flatten())
            .map_err(|err| message(format!("{}: {err}", self.source)))
    }

    /// The labels as skills: `None` when every cell is empty (an unlabelled demonstration).
    fn skills(&self, labels: &[Option<String>]) -> PyResult<Option<Vec<Skill>>> {
        let count = self.numbers[0].len();
        if labels.len() != count {
            return Err(message(format!(
                "{}: {} labels for {count} samples",
                self.source,
                labels.len()
            )));
        }
        let first_filled = labels[0].is_some();
        if !first_filled {
            return match labels.iter().position(Option::is_some) {
                None => Ok(None),
                Some(index) => Err(self.mixed_labels(index, false)),
            };
        }
        let mut skills = Vec::with_capacity(count);
        for (index, label) in labels.iter().enumerate() {
            let Some(label) = label else {
                return Err(self.mixed_labels(index, true));
            };
            match label.parse::<Skill>() {
                // `contact` is internal to the symbolic layer and never ground truth.
                Ok(Skill::Contact) | Err(_) => {
                    return Err(self.sample_error(
                        index,
                        LABEL_COLUMN,
                        ReadErrorKind::UnknownLabel {
                            found: label.clone(),
                        },
                    ));
                }
                Ok(skill) => skills.push(skill),
            }
        }
        Ok(Some(skills))
    }

    fn mixed_labels(&self, index: usize, this_empty: bool) -> PyErr {
        let (this, first) = if this_empty {
            ("empty", "filled")
        } else {
            ("filled", "empty")
        };
        self.sample_error(
            index,
            LABEL_COLUMN,
            format!(
                "label cells must be all empty (unlabelled) or all filled; this one is {this}, \
                 the first sample's is {first}"
            ),
        )
    }
}

/// A float64 view of an array-like: the array itself when it already is float64 (any
/// strides), else a converted copy.
fn float_array<'py>(value: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(array) = value.extract::<PyReadonlyArrayDyn<'py, f64>>() {
        return Ok(array);
    }
    let numpy = value.py().import("numpy")?;
    let converted = numpy.call_method1("asarray", (value, "float64"))?;
    converted.extract::<PyReadonlyArrayDyn<'py, f64>>()
}

/// The shape of an array for a message, as NumPy writes it.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A one-dimensional view of `array`, or an error giving the shape it must have.
fn vector<'a>(
    source: &str,
    name: &str,
    count: usize,
    array: &'a PyReadonlyArrayDyn<'_, f64>,
) -> PyResult<ArrayView1<'a, f64>> {
    array.as_array().into_dimensionality::<Ix1>().map_err(|_| {
        message(format!(
            "{source}: {name} must have shape ({count},), not {}",
            shape_text(array.shape())
        ))
    })
}

/// A view of `array` with `width` columns, or an error giving the shape it must have.
fn matrix<'a>(
    source: &str,
    name: &str,
    count: usize,
    width: usize,
    array: &'a PyReadonlyArrayDyn<'_, f64>,
) -> PyResult<ArrayView2<'a, f64>> {
    array
        .as_array()
        .into_dimensionality::<Ix2>()
        .ok()
        .filter(|m| m.ncols() == width)
        .ok_or_else(|| {
            message(format!(
                "{source}: {name} must have shape ({count}, {width}), not {}",
                shape_text(array.shape())
            ))
        })
}

/// Label cells: strings, with `None`, NaN and `""` empty.
fn label_cells(labels: &Bound<'_, PyAny>) -> PyResult<Vec<Option<String>>> {
    let mut cells = Vec::new();
    for item in labels.try_iter()? {
        let item = item?;
        if item.is_none() {
            cells.push(None);
        } else if let Ok(text) = item.extract::<String>() {
            let text = text.trim().to_owned();
            cells.push((!text.is_empty()).then_some(text));
        } else if item.extract::<f64>().is_ok_and(f64::is_nan) {
            cells.push(None);
        } else {
            cells.push(Some(item.str()?.to_string()));
        }
    }
    Ok(cells)
}

impl Demonstration {
    /// A demonstration given as a `Demonstration`, a pandas data frame or a path to read.
    pub(crate) fn of<'a>(
        value: &'a Bound<'_, PyAny>,
    ) -> PyResult<Cow<'a, skillseg_core::Demonstration>> {
        if let Ok(demo) = value.cast::<Demonstration>() {
            return Ok(Cow::Borrowed(&demo.get().inner));
        }
        if value.hasattr("columns")? {
            return Ok(Cow::Owned(
                Demonstration::from_dataframe(value, "DataFrame")?.inner,
            ));
        }
        if let Ok(path) = value.extract::<PathBuf>() {
            return Ok(Cow::Owned(read(value.py(), path, None)?.inner));
        }
        Err(pyo3::exceptions::PyTypeError::new_err(
            "expected a Demonstration, a pandas DataFrame with the CSV v1 columns or a path",
        ))
    }
}

#[pymethods]
impl Demonstration {
    /// A demonstration from arrays: `time` (n,), `position` (n, 3) metres, `orientation`
    /// (n, 4) unit quaternions `[w, x, y, z]`, `force` and `torque` (n, 3) in the sensor frame,
    /// `gripper_width` (n,) metres, `gripper_state` (n,) of -1 (no object), 0 (fingers moving),
    /// 1 (object held), and optionally `labels` (n strings). float64 arrays are read in place,
    /// whatever their strides; other array-likes are converted first. `source` names the
    /// demonstration in messages.
    #[staticmethod]
    #[pyo3(signature = (time, position, orientation, force, torque, gripper_width, gripper_state, labels = None, source = "arrays".to_owned()))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        time: &Bound<'_, PyAny>,
        position: &Bound<'_, PyAny>,
        orientation: &Bound<'_, PyAny>,
        force: &Bound<'_, PyAny>,
        torque: &Bound<'_, PyAny>,
        gripper_width: &Bound<'_, PyAny>,
        gripper_state: &Bound<'_, PyAny>,
        labels: Option<&Bound<'_, PyAny>>,
        source: String,
    ) -> PyResult<Demonstration> {
        let time = float_array(time)?;
        let position = float_array(position)?;
        let orientation = float_array(orientation)?;
        let force = float_array(force)?;
        let torque = float_array(torque)?;
        let gripper_width = float_array(gripper_width)?;
        let gripper_state = float_array(gripper_state)?;
        let count = time.shape().first().copied().unwrap_or(0);
        let time = vector(&source, "time", count, &time)?;
        let position = matrix(&source, "position", count, 3, &position)?;
        let orientation = matrix(&source, "orientation", count, 4, &orientation)?;
        let force = matrix(&source, "force", count, 3, &force)?;
        let torque = matrix(&source, "torque", count, 3, &torque)?;
        let columns = Columns {
            source: &source,
            numbers: [
                time,
                position.column(0),
                position.column(1),
                position.column(2),
                orientation.column(0),
                orientation.column(1),
                orientation.column(2),
                orientation.column(3),
                force.column(0),
                force.column(1),
                force.column(2),
                torque.column(0),
                torque.column(1),
                torque.column(2),
                vector(&source, "gripper_width", count, &gripper_width)?,
            ],
            gripper_state: vector(&source, "gripper_state", count, &gripper_state)?,
            labels: labels.map(label_cells).transpose()?,
        };
        Ok(Demonstration {
            inner: columns.demonstration()?,
        })
    }

    /// A demonstration from a pandas data frame with the CSV v1 columns (`time`, `pos_x`, ...,
    /// `gripper_state`, optionally `label`), checked as a file's header and lines are.
    #[staticmethod]
    #[pyo3(signature = (frame, source = "DataFrame"))]
    fn from_dataframe(frame: &Bound<'_, PyAny>, source: &str) -> PyResult<Demonstration> {
        let names: Vec<String> = frame
            .getattr("columns")?
            .try_iter()?
            .map(|name| name.and_then(|n| n.str().map(|s| s.to_string())))
            .collect::<PyResult<_>>()?;
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let labelled =
            skillseg_io::check_columns(&names).map_err(|(column, kind)| match column {
                Some(column) => message(format!("{source}: column {column}: {kind}")),
                None => message(format!("{source}: {kind}")),
            })?;
        let arrays = COLUMNS
            .iter()
            .map(|name| {
                let column = frame.get_item(name)?;
                float_array(&column.call_method1("to_numpy", ("float64",))?)
            })
            .collect::<PyResult<Vec<_>>>()?;
        let views = arrays
            .iter()
            .zip(COLUMNS)
            .map(|(array, name)| {
                array
                    .as_array()
                    .into_dimensionality::<Ix1>()
                    .map_err(|_| message(format!("{source}: column {name} is not one-dimensional")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let (gripper_state, numbers) = views.split_last().expect("COLUMNS is not empty");
        let labels = if labelled {
            Some(label_cells(&frame.get_item(LABEL_COLUMN)?)?)
        } else {
            None
        };
        let columns = Columns {
            source,
            numbers: numbers
                .to_vec()
                .try_into()
                .expect("one view per numeric column"),
            gripper_state: *gripper_state,
            labels,
        };
        Ok(Demonstration {
            inner: columns.demonstration()?,
        })
    }

    /// The columns as NumPy arrays: `time`, `position`, `orientation`, `force`, `torque`,
    /// `gripper_width`, `gripper_state` (int8), and `labels` (a list of str, or None).
    fn to_arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let samples = self.inner.samples();
        let rows = samples.len();
        let matrix = |width: usize, values: Vec<f64>| {
            Array2::from_shape_vec((rows, width), values)
                .expect("one row per sample")
                .into_pyarray(py)
        };
        let dict = PyDict::new(py);
        dict.set_item("time", PyArray1::from_vec(py, self.inner.times()))?;
        dict.set_item(
            "position",
            matrix(
                3,
                samples
                    .iter()
                    .flat_map(|s| s.position.iter().copied())
                    .collect(),
            ),
        )?;
        dict.set_item(
            "orientation",
            matrix(
                4,
                samples
                    .iter()
                    .flat_map(|s| {
                        let q = s.orientation;
                        [q.w, q.i, q.j, q.k]
                    })
                    .collect(),
            ),
        )?;
        dict.set_item(
            "force",
            matrix(
                3,
                samples
                    .iter()
                    .flat_map(|s| s.force.iter().copied())
                    .collect(),
            ),
        )?;
        dict.set_item(
            "torque",
            matrix(
                3,
                samples
                    .iter()
                    .flat_map(|s| s.torque.iter().copied())
                    .collect(),
            ),
        )?;
        dict.set_item(
            "gripper_width",
            PyArray1::from_iter(py, samples.iter().map(|s| s.gripper_width)),
        )?;
        dict.set_item(
            "gripper_state",
            PyArray1::from_iter(py, samples.iter().map(|s| s.gripper_state.code())),
        )?;
        dict.set_item("labels", self.labels(py)?)?;
        Ok(dict)
    }

    /// A pandas data frame with the CSV v1 columns, in file order (`label` when labelled).
    fn to_dataframe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let samples = self.inner.samples();
        let columns = PyDict::new(py);
        let values = |value: fn(&Sample) -> f64| PyArray1::from_iter(py, samples.iter().map(value));
        let getters: [fn(&Sample) -> f64; NUMBER_COLUMNS] = [
            |s| s.time,
            |s| s.position.x,
            |s| s.position.y,
            |s| s.position.z,
            |s| s.orientation.w,
            |s| s.orientation.i,
            |s| s.orientation.j,
            |s| s.orientation.k,
            |s| s.force.x,
            |s| s.force.y,
            |s| s.force.z,
            |s| s.torque.x,
            |s| s.torque.y,
            |s| s.torque.z,
            |s| s.gripper_width,
        ];
        for (name, getter) in COLUMNS.iter().zip(getters) {
            columns.set_item(name, values(getter))?;
        }
        columns.set_item(
            "gripper_state",
            PyArray1::from_iter(
                py,
                samples.iter().map(|s| i64::from(s.gripper_state.code())),
            ),
        )?;
        if let Some(labels) = self.labels(py)? {
            columns.set_item(LABEL_COLUMN, labels)?;
        }
        py.import("pandas")?.call_method1("DataFrame", (columns,))
    }

    /// The samples as tuples `(time, position, orientation, force, torque, gripper_width,
    /// gripper_state)`, the arguments of `OnlineRecognizer.push`: `rec.push(*sample)`.
    #[allow(clippy::type_complexity)]
    fn samples(&self) -> Vec<(f64, [f64; 3], [f64; 4], [f64; 3], [f64; 3], f64, i8)> {
        self.inner
            .samples()
            .iter()
            .map(|s| {
                let q = s.orientation;
                (
                    s.time,
                    s.position.into(),
                    [q.w, q.i, q.j, q.k],
                    s.force.into(),
                    s.torque.into(),
                    s.gripper_width,
                    s.gripper_state.code(),
                )
            })
            .collect()
    }

    /// Writes the demonstration as CSV v1 (gzip-compressed when the name ends in `.gz`),
    /// atomically.
    fn write(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| skillseg_io::write_demonstration(&path, &self.inner))
            .map_err(|err| error(err.into()))
    }

    /// The ground-truth labels, one per sample, or None for an unlabelled demonstration.
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyList>>> {
        self.inner
            .labels()
            .map(|labels| PyList::new(py, labels.iter().map(|skill| skill.name())))
            .transpose()
    }

    /// Where the demonstration came from: a file path, or the `source` it was given.
    #[getter]
    fn source(&self) -> &str {
        &self.inner.meta.source
    }

    /// The length in seconds: last sample minus first plus one sample period.
    #[getter]
    fn duration(&self) -> f64 {
        let first = self.inner.samples().first().map_or(0.0, |s| s.time);
        self.inner.end_time() - first
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Demonstration({:?}, {} samples, {:.2} s, {})",
            self.inner.meta.source,
            self.inner.len(),
            self.duration(),
            if self.inner.labels().is_some() {
                "labelled"
            } else {
                "unlabelled"
            }
        )
    }
}
