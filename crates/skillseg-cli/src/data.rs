//! Loading demonstrations and models from disk for the commands.

use crate::progress;
use anyhow::Context;
use rayon::prelude::*;
use skillseg_core::Demonstration;
use skillseg_recognize::{ModelFile, ModelHeader, RecognizerModel, RecognizerParams};
use skillseg_sim::Manifest;
use std::path::{Path, PathBuf};

/// The demonstration files named by `paths`: files as given, directories expanded to their
/// CSV files. With `users`, a directory's `manifest.json` restricts it to those users' files.
pub fn demonstration_files(
    paths: &[PathBuf],
    users: Option<&[u32]>,
) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for path in paths {
        if !path.is_dir() {
            files.push(path.clone());
            continue;
        }
        let listed = skillseg_io::list_demonstrations(path)?;
        match users {
            None => files.extend(listed),
            Some(users) => {
                let manifest_path = path.join("manifest.json");
                let manifest: Manifest =
                    skillseg_io::read_json(&manifest_path).with_context(|| {
                        format!(
                            "--users needs {} to list each file's user",
                            manifest_path.display()
                        )
                    })?;
                files.extend(
                    manifest
                        .files
                        .iter()
                        .filter(|entry| users.contains(&entry.user))
                        .map(|entry| path.join(&entry.file)),
                );
            }
        }
    }
    if files.is_empty() {
        anyhow::bail!("no demonstration files found in {}", display_paths(paths));
    }
    Ok(files)
}

/// Paths for a message, comma-separated.
pub fn display_paths(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Reads demonstration files in parallel with a progress bar; the first bad file is an error
/// naming it.
pub fn read_demonstrations(files: &[PathBuf]) -> anyhow::Result<Vec<Demonstration>> {
    let bar = progress::bar("reading", files.len());
    let demos = files
        .par_iter()
        .map(|file| {
            let demo = skillseg_io::read_demonstration(file)?;
            bar.inc(1);
            anyhow::Ok(demo)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    bar.finish_and_clear();
    Ok(demos)
}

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

/// SHA-256 of `bytes`, hexadecimal: how lineage names files.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest as _;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|byte| format!("{byte:02x}"))
        .collect()
}

/// SHA-256 of a file's bytes, hexadecimal.
pub fn file_sha256(path: &Path) -> anyhow::Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(sha256_hex(&bytes))
}

/// `base` with the settings of a JSON file laid over it: any subset of [`RecognizerParams`],
/// nested as in a model file's `params` object (e.g. `{"symbolic": {"force_threshold_n": 8}}`).
/// A key the parameters do not have is an error naming it, so a typo cannot pass silently; a
/// search mode of another `kind` replaces the default whole. Values are checked as training
/// checks them.
pub fn params_with_overrides(
    base: &RecognizerParams,
    path: &Path,
) -> anyhow::Result<RecognizerParams> {
    let overrides: serde_json::Value = skillseg_io::read_json(path)?;
    let mut merged = serde_json::to_value(base)?;
    overlay(&mut merged, overrides, "")
        .map_err(|why| anyhow::anyhow!("{}: {why}", path.display()))?;
    let params: RecognizerParams = serde_json::from_value(merged)
        .map_err(|err| anyhow::anyhow!("{}: {err}", path.display()))?;
    params
        .check()
        .map_err(|err| anyhow::anyhow!("{}: {err}", path.display()))?;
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
