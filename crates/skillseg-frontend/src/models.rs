//! Model files on disk, the settings a model is trained with, and training with progress.

use crate::Progress;
use anyhow::Context;
use skillseg_core::Demonstration;
use skillseg_recognize::{
    FeatureSet, ModelFile, ModelHeader, RecognizerModel, RecognizerParams, SearchMode,
    SymbolicParams, TrainingSet,
};
use std::path::Path;

/// Loads a model file, checking its format and version before the rest.
pub fn load_model(path: &Path) -> anyhow::Result<RecognizerModel> {
    Ok(load_model_file(path)?.model)
}

/// Loads a whole model file (with its training set and lineage, if any), checking its format
/// and version before the rest.
pub fn load_model_file(path: &Path) -> anyhow::Result<ModelFile> {
    let value: serde_json::Value = skillseg_io::read_json(path)?;
    let header: ModelHeader = serde_json::from_value(value.clone())
        .map_err(|err| anyhow::anyhow!("{}: not a skillseg model file: {err}", path.display()))?;
    header
        .check()
        .map_err(|why| anyhow::anyhow!("{}: {why}", path.display()))?;
    let file: ModelFile = serde_json::from_value(value)
        .map_err(|err| anyhow::anyhow!("{}: corrupt model file: {err}", path.display()))?;
    file.check()
        .map_err(|why| anyhow::anyhow!("{}: {why}", path.display()))?;
    Ok(file)
}

/// Saves a model file atomically, creating its directory.
pub fn save_model_file(path: &Path, file: &ModelFile) -> anyhow::Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    skillseg_io::write_json(path, file)?;
    Ok(())
}

/// SHA-256 of a file's bytes, hexadecimal.
pub fn file_sha256(path: &Path) -> anyhow::Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(skillseg_io::sha256_hex(&bytes))
}

/// The settings `skillseg train` starts from for a search mode: the paper's recogniser trains
/// its segment SVM on whole skills only and on the paper's features, the exact search on
/// augmented segments (halves, mixed spans, contacts at other wrench scales), centred window
/// labels and the transfer features. `features` replaces the feature set.
pub fn params_for_search(mode: SearchMode, features: Option<FeatureSet>) -> RecognizerParams {
    let exact = matches!(mode, SearchMode::Exact { .. });
    RecognizerParams {
        mode,
        augment_segments: exact,
        wrench_scale_augmentation: if exact {
            RecognizerParams::default().wrench_scale_augmentation
        } else {
            Vec::new()
        },
        centre_window_labels: exact,
        features: features.unwrap_or(if exact {
            FeatureSet::Transfer
        } else {
            FeatureSet::Paper
        }),
        // The paper's own 5 N threshold with its search, the light-contact one with ours.
        symbolic: if exact {
            SymbolicParams::light_contact()
        } else {
            SymbolicParams::default()
        },
        ..RecognizerParams::default()
    }
}

/// `base` with the settings of a JSON file laid over it: see [`params_with_settings`].
pub fn params_with_overrides(
    base: &RecognizerParams,
    path: &Path,
) -> anyhow::Result<RecognizerParams> {
    let overrides: serde_json::Value = skillseg_io::read_json(path)?;
    params_with_settings(base, overrides)
        .map_err(|why| anyhow::anyhow!("{}: {why}", path.display()))
}

/// `base` with `overrides` laid over it: any subset of [`RecognizerParams`], nested as in a
/// model file's `params` object (e.g. `{"symbolic": {"force_threshold_n": 8}}`). A key the
/// parameters do not have is an error naming it, so a typo cannot pass silently; a search mode
/// of another `kind` replaces the default whole. Values are checked as training checks them.
pub fn params_with_settings(
    base: &RecognizerParams,
    overrides: serde_json::Value,
) -> Result<RecognizerParams, String> {
    let mut merged = serde_json::to_value(base).map_err(|err| err.to_string())?;
    overlay(&mut merged, overrides, "")?;
    let params: RecognizerParams = serde_json::from_value(merged).map_err(|err| err.to_string())?;
    params.check().map_err(|err| err.to_string())?;
    Ok(params)
}

/// Lays `overrides` over `target` key by key; `at` is the dotted path so far.
fn overlay(
    target: &mut serde_json::Value,
    overrides: serde_json::Value,
    at: &str,
) -> Result<(), String> {
    use serde_json::Value;
    match (target, overrides) {
        (Value::Object(fields), Value::Object(new))
            if new
                .get("kind")
                .is_none_or(|kind| fields.get("kind") == Some(kind)) =>
        {
            for (key, value) in new {
                let name = if at.is_empty() {
                    key.clone()
                } else {
                    format!("{at}.{key}")
                };
                let Some(field) = fields.get_mut(&key) else {
                    let known: Vec<&str> = fields.keys().map(String::as_str).collect();
                    return Err(format!(
                        "unknown setting `{name}` (known here: {})",
                        known.join(", ")
                    ));
                };
                overlay(field, value, &name)?;
            }
            Ok(())
        }
        (Value::Object(_), value) if !value.is_object() && !at.is_empty() => Err(format!(
            "setting `{at}` is a group of settings, not {value}"
        )),
        (target, value) => {
            *target = value;
            Ok(())
        }
    }
}

/// Trains a recogniser, reporting each step; returns the model and the training set it was
/// fitted on, which the model file keeps so the model can be adapted.
pub fn train(
    params: &RecognizerParams,
    demos: &[Demonstration],
    progress: &dyn Progress,
) -> anyhow::Result<(RecognizerModel, TrainingSet)> {
    let report = |step, done, total| {
        progress.update(
            skillseg_report::adaptation::train_step_name(step),
            done,
            total,
        )
    };
    let set = params.training_set(demos, &report)?;
    let model = params.fit_set(&set, &report)?;
    Ok((model, set))
}
