//! `Model` (load, save, the built-in default, recognise), and training, simulation and
//! evaluation, as the `skillseg` binary does them.

use crate::demo::Demonstration;
use crate::online::OnlineRecognizer;
use crate::task::{TaskProgram, json_to_python};
use crate::{error, message};
use pyo3::prelude::*;
use rayon::prelude::*;
use skillseg_frontend::{DemoReader, Quiet, default_model, plain_program};
use skillseg_recognize::{
    FeatureSet, Lineage, ModelFile, RecognizerModel, SearchMode, WeightedTrainingSet,
};
use skillseg_report::{EvalSettings, FileEvaluation, Recogniser, Totals, UncertaintyCounts};
use skillseg_sim::{SimParams, parse_families, parse_kinds};
use std::path::PathBuf;
use std::sync::Arc;

/// A trained recogniser: the symbolic recogniser's settings, the window and segment SVMs,
/// and (for adaptation) its training set and lineage, as a model file holds them.
#[pyclass(frozen, module = "skillseg")]
pub struct Model {
    file: ModelFile,
    /// The file's model, shared with the recognisers made from it.
    model: Arc<RecognizerModel>,
}

impl Model {
    fn new(file: ModelFile) -> Model {
        Model {
            model: Arc::new(file.model.clone()),
            file,
        }
    }
}

/// Which recogniser's result a program shows, as `skillseg segment --mode` takes it.
fn recogniser(mode: &str) -> PyResult<Recogniser> {
    Recogniser::ALL
        .into_iter()
        .find(|r| r.name() == mode)
        .ok_or_else(|| {
            message(format!(
                "mode must be symbolic, window or combined, not {mode:?}"
            ))
        })
}

/// The search mode `--search exact|paper` names.
fn search_mode(search: &str) -> PyResult<SearchMode> {
    match search {
        "exact" => Ok(SearchMode::DEFAULT_EXACT),
        "paper" => Ok(SearchMode::Paper),
        other => Err(message(format!(
            "search must be exact or paper, not {other:?}"
        ))),
    }
}

/// Demonstrations given as objects, and the paths (files, bags, directories) among them.
struct Inputs {
    demos: Vec<(String, skillseg_core::Demonstration)>,
    paths: Vec<PathBuf>,
}

impl Inputs {
    fn of(items: &Bound<'_, PyAny>) -> PyResult<Inputs> {
        let mut inputs = Inputs {
            demos: Vec::new(),
            paths: Vec::new(),
        };
        // One path or demonstration alone is a list of one.
        let items: Vec<Bound<'_, PyAny>> = if items.is_instance_of::<pyo3::types::PyString>()
            || items.cast::<Demonstration>().is_ok()
            || items.hasattr("__fspath__")?
        {
            vec![items.clone()]
        } else {
            items.try_iter()?.collect::<PyResult<_>>()?
        };
        for item in items {
            if let Ok(demo) = item.cast::<Demonstration>() {
                let demo = demo.get().inner.clone();
                inputs.demos.push((demo.meta.source.clone(), demo));
            } else {
                inputs.paths.push(item.extract::<PathBuf>().map_err(|_| {
                    pyo3::exceptions::PyTypeError::new_err(
                        "expected paths (files, bags, directories) or Demonstration objects",
                    )
                })?);
            }
        }
        Ok(inputs)
    }

    /// Every demonstration, named (files by their file name, as `skillseg evaluate` names
    /// them); directories restricted to `users` by their manifest.
    fn read(
        mut self,
        users: Option<&[u32]>,
    ) -> anyhow::Result<(Vec<(String, skillseg_core::Demonstration)>, String)> {
        let given = self.demos.len();
        let mut described = Vec::new();
        if given > 0 {
            described.push(format!("{given} demonstrations given"));
        }
        if !self.paths.is_empty() {
            let files = skillseg_frontend::demonstration_files(&self.paths, users)?;
            let demos = DemoReader::default().read_all(&files, &Quiet)?;
            described.push(format!(
                "{} files from {}",
                files.len(),
                skillseg_frontend::display_paths(&self.paths)
            ));
            let names = files.iter().map(|file| {
                file.file_name().map_or_else(
                    || file.display().to_string(),
                    |name| name.to_string_lossy().into_owned(),
                )
            });
            self.demos.extend(names.zip(demos));
        }
        if self.demos.is_empty() {
            anyhow::bail!("no demonstrations given");
        }
        Ok((self.demos, described.join(", ")))
    }
}

#[pymethods]
impl Model {
    /// The built-in default model: trained once on 21 simulated teachers (every task
    /// and setup family, about a minute) and cached where `skillseg` caches it
    /// (`$SKILLSEG_CACHE`, else `$XDG_CACHE_HOME/skillseg`, else `~/.cache/skillseg`), so the
    /// CLI and Python share it. `retrain=True` ignores the cache.
    #[staticmethod]
    #[pyo3(signature = (retrain = false))]
    fn default(py: Python<'_>, retrain: bool) -> PyResult<Model> {
        py.detach(|| default_model::default_model_file(!retrain, &Quiet))
            .map(|(file, _)| Model::new(file))
            .map_err(error)
    }

    /// Loads a model file written by `skillseg train`, `skillseg adapt` or `Model.save`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Model> {
        py.detach(|| skillseg_frontend::load_model_file(&path))
            .map(Model::new)
            .map_err(error)
    }

    /// Writes the model file (atomically), with its training set and lineage.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| skillseg_frontend::save_model_file(&path, &self.file))
            .map_err(error)
    }

    /// Recognises the skills of a demonstration (a `Demonstration`, a pandas data frame with
    /// the CSV v1 columns, or a path) and returns the task program. `mode`: `combined` (the
    /// paper's stage 4, default), `symbolic` (stage 1a) or `window` (stage 1b), as
    /// `skillseg segment --mode`.
    #[pyo3(signature = (demonstration, mode = "combined"))]
    fn recognize(
        &self,
        py: Python<'_>,
        demonstration: &Bound<'_, PyAny>,
        mode: &str,
    ) -> PyResult<TaskProgram> {
        let recogniser = recogniser(mode)?;
        let demo = Demonstration::of(demonstration)?;
        let demo: &skillseg_core::Demonstration = &demo;
        let program = py.detach(|| -> anyhow::Result<_> {
            let recognition = self
                .model
                .recognize(demo.samples())
                .map_err(|err| anyhow::anyhow!("{}: {err}", demo.meta.source))?;
            Ok(match recogniser {
                Recogniser::Combined => recognition.task,
                other => plain_program(&other.runs(&recognition), demo),
            })
        });
        program.map(|inner| TaskProgram { inner }).map_err(error)
    }

    /// An online recogniser on this model: push samples one at a time as they arrive.
    fn online(&self) -> OnlineRecognizer {
        OnlineRecognizer::new(Arc::clone(&self.model))
    }

    /// The same model searching the segments pool another way: `exact` or `paper` (as
    /// `--search`).
    fn with_search(&self, search: &str) -> PyResult<Model> {
        let mode = search_mode(search)?;
        let mut file = self.file.clone();
        file.model = file
            .model
            .with_mode(mode)
            .map_err(|err| message(err.to_string()))?;
        Ok(Model::new(file))
    }

    /// What the model was trained on.
    #[getter]
    fn trained_on(&self) -> &str {
        &self.file.trained_on
    }

    /// Every setting of the recogniser, as the `params` object of a model file.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &self.file.model.params)
    }

    fn __repr__(&self) -> String {
        format!("Model(trained on {})", self.file.trained_on)
    }
}

/// `skillseg.train`: see its docstring in `skillseg/__init__.py`.
#[pyfunction]
#[pyo3(signature = (data, users = None, search = "exact", features = None, settings = None))]
pub fn train_model(
    py: Python<'_>,
    data: &Bound<'_, PyAny>,
    users: Option<Vec<u32>>,
    search: &str,
    features: Option<String>,
    settings: Option<String>,
) -> PyResult<Model> {
    let features = features
        .map(|text| text.parse::<FeatureSet>())
        .transpose()
        .map_err(|err| message(format!("features: {err}")))?;
    let mut params = skillseg_frontend::params_for_search(search_mode(search)?, features);
    // Settings are checked before the data are read.
    if let Some(settings) = settings {
        let value = serde_json::from_str(&settings).map_err(|err| message(err.to_string()))?;
        params = skillseg_frontend::params_with_settings(&params, value).map_err(message)?;
    }
    let inputs = Inputs::of(data)?;
    py.detach(|| -> anyhow::Result<_> {
        let (demos, trained_on) = inputs.read(users.as_deref())?;
        let demos: Vec<_> = demos.into_iter().map(|(_, demo)| demo).collect();
        let (model, set) = skillseg_frontend::train(&params, &demos, &Quiet)?;
        Ok(ModelFile::with_training(
            model,
            trained_on,
            &WeightedTrainingSet::new(&set),
            Lineage::default(),
        ))
    })
    .map(Model::new)
    .map_err(error)
}

/// `skillseg.simulate`: writes the demonstrations and `manifest.json`, returns the manifest
/// as JSON.
#[pyfunction]
#[pyo3(signature = (out_dir, users, kinds, families, rate, seed, gzip))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_json(
    py: Python<'_>,
    out_dir: PathBuf,
    users: u32,
    kinds: String,
    families: String,
    rate: String,
    seed: u64,
    gzip: bool,
) -> PyResult<String> {
    py.detach(|| -> anyhow::Result<_> {
        let (rate_hz, rate_range) = skillseg_frontend::parse_rate(&rate)?;
        let params = SimParams {
            users,
            seed,
            rate_hz,
            kinds: parse_kinds(&kinds)?,
            families: parse_families(&families)?,
            rate_range,
        };
        params.check()?;
        let manifest = skillseg_frontend::simulate_to_directory(&params, &out_dir, gzip, &Quiet)?;
        Ok(serde_json::to_string(&manifest)?)
    })
    .map_err(error)
}

/// The metrics of one recogniser over many files, as `skillseg evaluate` prints them.
fn totals_json(totals: &Totals) -> serde_json::Value {
    let per_skill: serde_json::Map<String, serde_json::Value> = skillseg_core::Skill::CONCRETE
        .iter()
        .map(|&skill| {
            (
                skill.name().to_owned(),
                serde_json::json!({
                    "recall": totals.confusion.recall(skill),
                    "precision": totals.confusion.precision(skill),
                }),
            )
        })
        .collect();
    serde_json::json!({
        "C": totals.accuracy(),
        "C_time_weighted": totals.time_weighted_accuracy(),
        "line_f1": totals.f1(),
        "lines": {
            "true_positives": totals.lines.true_positives,
            "false_positives": totals.lines.false_positives,
            "false_negatives": totals.lines.false_negatives,
        },
        "predicted_segments": totals.predicted_segments,
        "true_segments": totals.true_segments,
        "edit_distance": totals.edit_distance,
        "exact_sequences": totals.exact_sequences,
        "per_skill": per_skill,
    })
}

/// `skillseg.evaluate`: every metric as JSON.
#[pyfunction]
#[pyo3(signature = (data, model, users, modes, tolerance, timeline_epsilon))]
pub fn evaluate_json(
    py: Python<'_>,
    data: &Bound<'_, PyAny>,
    model: Option<&Model>,
    users: Option<Vec<u32>>,
    modes: Vec<String>,
    tolerance: f64,
    timeline_epsilon: f64,
) -> PyResult<String> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(message(
            "tolerance must be a non-negative number of seconds",
        ));
    }
    if !(timeline_epsilon.is_finite() && timeline_epsilon > 0.0) {
        return Err(message(
            "timeline_epsilon must be a positive number of metres",
        ));
    }
    let recognisers = modes
        .iter()
        .map(|mode| recogniser(mode))
        .collect::<PyResult<Vec<_>>>()?;
    let inputs = Inputs::of(data)?;
    let model = model.map(|model| Arc::clone(&model.model));
    let settings = EvalSettings {
        tolerance,
        timeline_epsilon,
    };
    py.detach(|| -> anyhow::Result<_> {
        let model = match model {
            Some(model) => model,
            None => Arc::new(default_model::default_model(true, &Quiet)?),
        };
        let (demos, _) = inputs.read(users.as_deref())?;
        let results = demos
            .par_iter()
            .map(|(name, demo)| FileEvaluation::compute(&model, name, demo, &settings))
            .collect::<Result<Vec<_>, _>>()?;
        let by_recogniser: serde_json::Map<_, _> = recognisers
            .iter()
            .map(|&r| (r.name().to_owned(), totals_json(&Totals::of(&results, r))))
            .collect();
        let per_file: Vec<_> = results
            .iter()
            .map(|result| {
                let mut file = serde_json::Map::new();
                file.insert("file".into(), result.name.clone().into());
                for &r in &recognisers {
                    let metrics = result.metrics(r);
                    file.insert(
                        r.name().to_owned(),
                        serde_json::json!({
                            "C": metrics.accuracy,
                            "line_f1": metrics.lines.f1(),
                            "predicted_segments": metrics.predicted_segments,
                            "true_segments": metrics.true_segments,
                            "edit_distance": metrics.sequence_edit_distance,
                            "exact_sequence": result.sequence_exact(r),
                        }),
                    );
                }
                serde_json::Value::Object(file)
            })
            .collect();
        let uncertainty = UncertaintyCounts::total(&results);
        let timeline = Totals::timeline(&results);
        Ok(serde_json::to_string(&serde_json::json!({
            "files": results.len(),
            "tolerance": tolerance,
            "recognisers": by_recogniser,
            "timeline": {"line_f1": timeline.f1()},
            "uncertainty": {
                "segments": uncertainty.segments,
                "uncertain": uncertainty.uncertain,
                "wrong": uncertainty.wrong,
                "wrong_uncertain": uncertainty.wrong_uncertain,
            },
            "per_file": per_file,
        }))?)
    })
    .map_err(error)
}
