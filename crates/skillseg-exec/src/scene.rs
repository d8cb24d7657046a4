//! The scene a simulated demonstration was recorded in, from the `manifest.json` that
//! `skillseg simulate` writes beside its files: the world a program of that demonstration is
//! executed in.

use skillseg_io::JsonReadError;
use skillseg_sim::{Manifest, Scene, SceneLookupError, SetupParams};
use std::fmt;
use std::path::{Path, PathBuf};

/// The file beside a demonstration that holds its scene.
pub const MANIFEST_FILE: &str = "manifest.json";

/// Why a demonstration's scene cannot be found.
#[derive(Debug)]
pub enum SceneError {
    /// The manifest beside the demonstration is missing or not a manifest.
    Manifest {
        /// The demonstration.
        demo: PathBuf,
        /// Why the manifest could not be read.
        source: JsonReadError,
    },
    /// The manifest has no scene for the demonstration.
    Lookup {
        /// The manifest read.
        manifest: PathBuf,
        /// What is missing.
        source: SceneLookupError,
    },
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::Manifest { demo, source } => write!(
                f,
                "{}: its scene comes from the {MANIFEST_FILE} that `skillseg simulate` writes \
                 beside its demonstrations: {source}",
                demo.display()
            ),
            SceneError::Lookup { manifest, source } => {
                write!(f, "{}: {source}", manifest.display())
            }
        }
    }
}

impl std::error::Error for SceneError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SceneError::Manifest { source, .. } => Some(source),
            SceneError::Lookup { source, .. } => Some(source),
        }
    }
}

/// Where the [`MANIFEST_FILE`] that gives `demo`'s scene is: in its directory.
pub fn manifest_beside(demo: &Path) -> PathBuf {
    demo.parent()
        .unwrap_or_else(|| Path::new("."))
        .join(MANIFEST_FILE)
}

/// The scene and setup `demo` was recorded in, from the [`MANIFEST_FILE`] in its directory
/// (its entry found by file name).
pub fn scene_of(demo: &Path) -> Result<(Scene, SetupParams), SceneError> {
    let manifest_path = manifest_beside(demo);
    let manifest: Manifest =
        skillseg_io::read_json(&manifest_path).map_err(|source| SceneError::Manifest {
            demo: demo.to_owned(),
            source,
        })?;
    let name = demo
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    manifest
        .scene_of(&name)
        .map(|(scene, setup)| (scene.clone(), setup.clone()))
        .map_err(|source| SceneError::Lookup {
            manifest: manifest_path,
            source,
        })
}
