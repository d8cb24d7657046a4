//! The built-in default model: trained on simulated demonstrations of 21 teachers (users 1-24
//! but the held-out 4-6) and cached, so that `skillseg demo`, `skillseg segment` and
//! `skillseg.Model.default()` work on a fresh machine without downloads, and share one cache.

use crate::{Progress, load_model_file, save_model_file, simulate_users, train};
use skillseg_recognize::{
    HeldOutSimulation, Lineage, ModelFile, RecognizerModel, RecognizerParams, WeightedTrainingSet,
};
/// The simulated users held out from the default model (the same as the report's).
pub use skillseg_report::HELD_OUT_USERS;
use skillseg_report::{DEFAULT_MODEL_SIMULATED_USERS, default_model_training_users};
use skillseg_sim::{SetupFamily, SimParams, TaskKind};
use std::path::PathBuf;

/// The name lineage gives the default model.
pub const NAME: &str = "built-in default";

/// The simulation behind the default model: every setup family, so that it has seen light
/// clearance pegs, long snap fits, wipes, rotated and filtered sensors, and slow, fast,
/// hesitant and restless teachers. At 50 Hz: trained on random rates (50 Hz-1 kHz) the
/// paper's features took the demo's light open-finger press of user 4 for a peg_in_hole.
pub fn training_simulation() -> SimParams {
    SimParams {
        users: DEFAULT_MODEL_SIMULATED_USERS,
        seed: 42,
        rate_hz: 50.0,
        kinds: TaskKind::ALL.to_vec(),
        families: SetupFamily::ALL.to_vec(),
        rate_range: None,
    }
}

/// FNV-1a, enough to tell cached models of different settings apart.
fn fingerprint(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |hash, byte| {
        (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Where the default model is cached: `$SKILLSEG_CACHE`, else `$XDG_CACHE_HOME/skillseg`, else
/// `~/.cache/skillseg`, else the system's temporary directory. The file name carries the
/// version and a fingerprint of every setting, so a stale model is never reused.
pub fn cache_path(params: &RecognizerParams) -> PathBuf {
    let directory = std::env::var_os("SKILLSEG_CACHE")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("XDG_CACHE_HOME").map(|d| PathBuf::from(d).join("skillseg")))
        .or_else(|| std::env::var_os("HOME").map(|d| PathBuf::from(d).join(".cache/skillseg")))
        .unwrap_or_else(|| std::env::temp_dir().join("skillseg"));
    let settings = serde_json::json!({
        "version": env!("CARGO_PKG_VERSION"),
        "simulation": training_simulation(),
        "simulator_revision": skillseg_sim::SIMULATOR_REVISION,
        "training_users": default_model_training_users(),
        "params": params,
        // A feature added to a named set changes what the set means, not its name.
        "feature_columns": params.features.names(),
        // Cached files from before model files kept their training set cannot be adapted.
        "contents": "training set and lineage",
    });
    directory.join(format!(
        "default-model-{}-{:016x}.json",
        env!("CARGO_PKG_VERSION"),
        fingerprint(&settings.to_string())
    ))
}

/// The held-out simulation recorded in the default model's lineage: users 4-6 of the same seed,
/// every task kind and setup family.
pub fn held_out_simulation() -> HeldOutSimulation {
    let simulation = training_simulation();
    HeldOutSimulation {
        seed: simulation.seed,
        rate_hz: simulation.rate_hz,
        users: HELD_OUT_USERS.to_vec(),
        kinds: simulation
            .kinds
            .iter()
            .map(|k| k.name().to_owned())
            .collect(),
        families: simulation
            .families
            .iter()
            .map(|f| f.name().to_owned())
            .collect(),
    }
}

/// The default model: loaded from the cache, or simulated, trained and cached.
pub fn default_model(use_cache: bool, progress: &dyn Progress) -> anyhow::Result<RecognizerModel> {
    Ok(default_model_file(use_cache, progress)?.0.model)
}

/// The default model's whole file (with its training set and lineage) and where it is cached.
/// Which model is used and where it is cached go to `progress` as notes.
pub fn default_model_file(
    use_cache: bool,
    progress: &dyn Progress,
) -> anyhow::Result<(ModelFile, PathBuf)> {
    let params = RecognizerParams::default();
    let path = cache_path(&params);
    if use_cache && path.exists() {
        match load_model_file(&path) {
            Ok(file) => {
                progress.note(&format!(
                    "using the cached default model {}",
                    path.display()
                ));
                return Ok((file, path));
            }
            Err(err) => progress.note(&format!("warning: {err:#}; training a new default model")),
        }
    }
    progress.note(&format!(
        "training the default model on {} simulated teachers (once; cached in {})",
        default_model_training_users().len(),
        path.display()
    ));
    let simulation = training_simulation();
    let users = default_model_training_users();
    let demos: Vec<_> = simulate_users(&simulation, |user| users.contains(&user), progress)?
        .into_iter()
        .map(|demo| demo.demonstration)
        .collect();
    let (model, set) = train(&params, &demos, progress)?;
    let trained_on = format!(
        "{NAME}: {} simulated demonstrations of users {users:?}, seed {}",
        demos.len(),
        simulation.seed
    );
    let lineage = Lineage {
        held_out: Some(held_out_simulation()),
        adaptations: Vec::new(),
    };
    let file =
        ModelFile::with_training(model, trained_on, &WeightedTrainingSet::new(&set), lineage);
    if let Err(err) = save_model_file(&path, &file) {
        progress.note(&format!(
            "warning: could not cache the default model: {err:#}"
        ));
    }
    Ok((file, path))
}
