//! The models a server recognises with: the one it was started with (the *base*, named
//! [`BASE_MODEL`]) and the adapted ones in its models directory, one `NAME.json` model file
//! each, with their lineage. Files are written atomically and never overwritten, so a model a
//! session uses cannot change under it; a loaded model stays in memory.

use serde::Serialize;
use skillseg_recognize::{Lineage, ModelFile, ModelReference, RecognizerModel};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The name the API gives the model the server was started with.
pub const BASE_MODEL: &str = "base";
/// Longest model name accepted.
const MAX_NAME_LENGTH: usize = 64;

/// A model and its file's training set and lineage.
#[derive(Debug)]
pub struct LoadedModel {
    /// Its name in the API: [`BASE_MODEL`] or the file name without `.json`.
    pub name: String,
    /// How the lineage of a model adapted from it names it.
    pub reference: ModelReference,
    /// What recognises.
    pub model: Arc<RecognizerModel>,
    /// The whole file: what it was trained on, its training set and lineage.
    pub file: ModelFile,
}

/// A model as the page lists it.
#[derive(Clone, Debug, Serialize)]
pub struct ModelSummary {
    /// Its name in the API.
    pub name: String,
    /// Whether it is the model the server was started with.
    pub base: bool,
    /// What it was trained on.
    pub trained_on: String,
    /// Its history: the held-out simulation and every adaptation.
    pub lineage: Lineage,
    /// Whether it can be adapted (it keeps its training set).
    pub adaptable: bool,
}

impl LoadedModel {
    /// A model the server was started with: `reference` names it in lineages.
    pub fn base(file: ModelFile, reference: ModelReference) -> LoadedModel {
        LoadedModel {
            name: BASE_MODEL.to_owned(),
            reference,
            model: Arc::new(file.model.clone()),
            file,
        }
    }

    /// A base model without a file (no training set, no lineage): it recognises but cannot be
    /// adapted.
    pub fn untracked(model: Arc<RecognizerModel>) -> LoadedModel {
        LoadedModel {
            name: BASE_MODEL.to_owned(),
            reference: ModelReference {
                name: "untracked model".to_owned(),
                sha256: String::new(),
            },
            file: ModelFile::new(
                (*model).clone(),
                "a model given without its file".to_owned(),
            ),
            model,
        }
    }

    /// Its summary for the page.
    pub fn summary(&self) -> ModelSummary {
        ModelSummary {
            name: self.name.clone(),
            base: self.name == BASE_MODEL,
            trained_on: self.file.trained_on.clone(),
            lineage: self.file.lineage.clone(),
            adaptable: self.file.training.is_some(),
        }
    }
}

/// Why a model cannot be had.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// Not a plain name.
    #[error("invalid model name {0:?}: use lowercase letters, digits, - and _")]
    InvalidName(String),
    /// No such file in the models directory.
    #[error("no model {0:?} in the models directory")]
    NotFound(String),
    /// A model of that name exists; models are never overwritten.
    #[error("a model named {0:?} exists already; models are never overwritten")]
    Exists(String),
    /// Reading or writing failed.
    #[error("{0}")]
    Storage(String),
}

/// Checks that `name` names a file directly inside the models directory, as session ids do.
pub fn validate_name(name: &str) -> Result<(), ModelError> {
    let valid = !name.is_empty()
        && name.len() <= MAX_NAME_LENGTH
        && name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-' || b == b'_');
    if valid {
        Ok(())
    } else {
        Err(ModelError::InvalidName(name.to_owned()))
    }
}

/// The base model and the models directory.
#[derive(Debug)]
pub struct Models {
    directory: PathBuf,
    base: Arc<LoadedModel>,
    loaded: Mutex<HashMap<String, Arc<LoadedModel>>>,
    /// Held while a new model file is being named and written, so two adaptations cannot
    /// take the same name.
    writing: Mutex<()>,
}

impl Models {
    /// The models of `directory` (created when the first model is written) over `base`.
    pub fn new(directory: PathBuf, base: LoadedModel) -> Models {
        Models {
            directory,
            base: Arc::new(base),
            loaded: Mutex::new(HashMap::new()),
            writing: Mutex::new(()),
        }
    }

    /// The models directory.
    pub fn directory(&self) -> &Path {
        &self.directory
    }

    /// The model the server was started with.
    pub fn base(&self) -> &Arc<LoadedModel> {
        &self.base
    }

    fn path(&self, name: &str) -> PathBuf {
        self.directory.join(format!("{name}.json"))
    }

    /// The model `name` ([`BASE_MODEL`] or a file of the models directory), loaded on first
    /// use. Blocking: it may read a model file of several MB.
    pub fn get(&self, name: &str) -> Result<Arc<LoadedModel>, ModelError> {
        if name == BASE_MODEL {
            return Ok(Arc::clone(&self.base));
        }
        validate_name(name)?;
        if let Some(model) = self.loaded().get(name) {
            return Ok(Arc::clone(model));
        }
        let path = self.path(name);
        if !path.is_file() {
            return Err(ModelError::NotFound(name.to_owned()));
        }
        let bytes = std::fs::read(&path)
            .map_err(|err| ModelError::Storage(format!("{}: {err}", path.display())))?;
        let file: ModelFile = serde_json::from_slice(&bytes).map_err(|err| {
            ModelError::Storage(format!("{}: not a model file: {err}", path.display()))
        })?;
        file.check()
            .map_err(|why| ModelError::Storage(format!("{}: {why}", path.display())))?;
        let loaded = Arc::new(LoadedModel {
            name: name.to_owned(),
            reference: ModelReference {
                name: format!("{name}.json"),
                sha256: skillseg_io::sha256_hex(&bytes),
            },
            model: Arc::new(file.model.clone()),
            file,
        });
        Ok(Arc::clone(
            self.loaded().entry(name.to_owned()).or_insert(loaded),
        ))
    }

    fn loaded(&self) -> std::sync::MutexGuard<'_, HashMap<String, Arc<LoadedModel>>> {
        self.loaded.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The base model, then every model of the directory by name; files that fail to load are
    /// left out. Blocking.
    pub fn list(&self) -> Vec<ModelSummary> {
        let mut names: Vec<String> = std::fs::read_dir(&self.directory)
            .map(|entries| {
                entries
                    .filter_map(Result::ok)
                    .filter_map(|entry| entry.file_name().into_string().ok())
                    .filter_map(|file| file.strip_suffix(".json").map(str::to_owned))
                    .filter(|name| validate_name(name).is_ok() && name != BASE_MODEL)
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        std::iter::once(self.base.summary())
            .chain(
                names
                    .iter()
                    .filter_map(|name| self.get(name).ok().map(|m| m.summary())),
            )
            .collect()
    }

    /// Whether `name` is the base model's or a file's in the models directory.
    pub fn taken(&self, name: &str) -> bool {
        name == BASE_MODEL || self.path(name).exists()
    }

    /// Writes `file` atomically as a new model: `name` if given (refused if it exists), else
    /// the first free `PREFIX-N`. Never overwrites. Returns it loaded.
    pub fn add(
        &self,
        name: Option<&str>,
        prefix: &str,
        file: ModelFile,
    ) -> Result<Arc<LoadedModel>, ModelError> {
        let _writing = self.writing.lock().unwrap_or_else(|p| p.into_inner());
        let taken = |name: &str| self.taken(name);
        let name = match name {
            Some(name) => {
                validate_name(name)?;
                if taken(name) {
                    return Err(ModelError::Exists(name.to_owned()));
                }
                name.to_owned()
            }
            None => (1..)
                .map(|n| format!("{prefix}-{n}"))
                .find(|name| !taken(name))
                .unwrap_or_else(|| prefix.to_owned()),
        };
        validate_name(&name)?;
        std::fs::create_dir_all(&self.directory)
            .map_err(|err| ModelError::Storage(format!("{}: {err}", self.directory.display())))?;
        let bytes =
            serde_json::to_vec(&file).map_err(|err| ModelError::Storage(err.to_string()))?;
        let path = self.path(&name);
        skillseg_io::write_atomic(&path, |output| output.write_all(&bytes))
            .map_err(|err| ModelError::Storage(err.to_string()))?;
        let loaded = Arc::new(LoadedModel {
            name: name.clone(),
            reference: ModelReference {
                name: format!("{name}.json"),
                sha256: skillseg_io::sha256_hex(&bytes),
            },
            model: Arc::new(file.model.clone()),
            file,
        });
        self.loaded().insert(name, Arc::clone(&loaded));
        Ok(loaded)
    }
}
