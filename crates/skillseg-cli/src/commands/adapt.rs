//! `skillseg adapt`: a new model from a base model's training set plus the teacher's labelled
//! (corrected) demonstrations, checked on held-out demonstrations before and after.

use crate::progress::StageBars;
use crate::{data, progress};
use anyhow::Context;
use skillseg_frontend::default_model;
use skillseg_recognize::adapt::check_teaching_labels;
use skillseg_recognize::{
    AddedDemonstration, ExampleWeights, HeldOutCheck, ModelFile, ModelReference, RecognizerModel,
};
use skillseg_report::adaptation::{
    DEFAULT_WEIGHTS, HeldOutSet, Teaching, adapt_model_file, now_rfc3339,
};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Arguments of `skillseg adapt`.
#[derive(clap::Args)]
pub struct Args {
    /// The model to adapt (a file of `skillseg train` or `adapt`); without it, the built-in
    /// default model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// The teacher's labelled demonstrations: CSV v1 files with a `label` column, directories
    /// of them, or session directories of `skillseg serve` (holding `session.json`), whose
    /// corrected program labels the recordings.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Where to write the adapted model (atomically).
    #[arg(long, short)]
    pub out: PathBuf,
    /// How many times each example of the added demonstrations counts against one of the base
    /// training set, for both SVMs. Without it (or the two below) the measured default: window
    /// examples 0 (kept in the file, not trained on), segment examples 30.
    #[arg(long)]
    pub weight: Option<u32>,
    /// The weight of the added window examples (overrides --weight for the window SVM); 1 helps
    /// when the base model misses the robot's skill boundaries.
    #[arg(long)]
    pub window_weight: Option<u32>,
    /// The weight of the added segment examples (overrides --weight for the segment SVM).
    #[arg(long)]
    pub segment_weight: Option<u32>,
    /// Labelled demonstrations to check C on before and after, instead of the held-out
    /// simulated users recorded in the base model's lineage.
    #[arg(long, num_args = 1..)]
    pub held_out: Vec<PathBuf>,
}

impl Args {
    /// The weights asked for, defaults filled in.
    fn weights(&self) -> ExampleWeights {
        ExampleWeights {
            windows: self
                .window_weight
                .or(self.weight)
                .unwrap_or(DEFAULT_WEIGHTS.windows),
            segments: self
                .segment_weight
                .or(self.weight)
                .unwrap_or(DEFAULT_WEIGHTS.segments),
        }
    }
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |name| name.to_string_lossy().into_owned(),
    )
}

/// The demonstrations named by `paths`: CSV files, directories of them, and live-page session
/// directories. A session's takes are hashed as the labelled CSV they amount to.
fn teaching_demonstrations(
    paths: &[PathBuf],
    model: &Arc<RecognizerModel>,
) -> anyhow::Result<Vec<Teaching>> {
    let mut teaching = Vec::new();
    let mut files = Vec::new();
    for path in paths {
        if path.is_dir() && skillseg_server::teach::is_session_directory(path) {
            let taught = skillseg_server::teach::teaching(path, model)
                .with_context(|| format!("reading the session {}", path.display()))?;
            if taught.is_empty() {
                anyhow::bail!(
                    "{}: the session has no final segments, so nothing is labelled",
                    path.display()
                );
            }
            teaching.extend(taught);
        } else {
            files.extend(data::demonstration_files(std::slice::from_ref(path), None)?);
        }
    }
    for (file, demonstration) in files.iter().zip(data::read_demonstrations(&files)?) {
        teaching.push(Teaching {
            added: AddedDemonstration {
                file: file_name(file),
                samples: demonstration.len(),
                sha256: data::file_sha256(file)?,
            },
            demonstration,
        });
    }
    Ok(teaching)
}

/// The held-out demonstrations: the files given, else the base model's held-out simulation;
/// `None` (with a warning) if there are neither.
fn held_out_set(
    args: &Args,
    base_file: &ModelFile,
    bars: &StageBars,
) -> anyhow::Result<Option<HeldOutSet>> {
    if !args.held_out.is_empty() {
        let files = data::demonstration_files(&args.held_out, None)?;
        let demos = data::read_demonstrations(&files)?;
        return Ok(Some(HeldOutSet {
            description: format!(
                "{} files from {}",
                files.len(),
                data::display_paths(&args.held_out)
            ),
            demos: files.iter().map(|f| file_name(f)).zip(demos).collect(),
        }));
    }
    let Some(spec) = &base_file.lineage.held_out else {
        eprintln!(
            "warning: no held-out demonstrations (the base model records none; give \
             --held-out FILES), so nothing checks that the adaptation does no harm"
        );
        return Ok(None);
    };
    let progress = |stage: &str, done, total| bars.update(stage, done, total);
    Ok(Some(HeldOutSet::simulated(spec, None, &progress)?))
}

/// The model file at `path`, else the built-in default model's, with how a lineage names it
/// (file name and SHA-256 of its bytes).
pub fn base_model_file(path: Option<&Path>) -> anyhow::Result<(ModelFile, ModelReference)> {
    Ok(match path {
        Some(path) => (
            data::load_model_file(path)?,
            ModelReference {
                name: file_name(path),
                sha256: data::file_sha256(path)?,
            },
        ),
        None => {
            let (file, path) =
                progress::with_bars(|bars| default_model::default_model_file(true, bars))?;
            let reference = ModelReference {
                name: default_model::NAME.to_owned(),
                sha256: data::file_sha256(&path)?,
            };
            (file, reference)
        }
    })
}

/// Runs `skillseg adapt`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let (base_file, base_reference) = base_model_file(args.model.as_deref())?;
    // A base model that cannot be adapted fails before anything else is read.
    base_file
        .training_set()
        .map_err(|err| anyhow::anyhow!("{}: {err}", base_reference.name))?;
    let base = Arc::new(base_file.model.clone());
    let teaching = teaching_demonstrations(&args.data, &base)?;
    // Refused before any training or simulation, naming the file.
    for taught in &teaching {
        check_teaching_labels(&taught.demonstration)?;
    }
    let bars = StageBars::default();
    let held_out = held_out_set(&args, &base_file, &bars)?;
    let weights = args.weights();
    let progress = |stage: &str, done, total| bars.update(stage, done, total);
    let adapted = adapt_model_file(
        &base_file,
        base_reference,
        teaching,
        weights,
        held_out.as_ref(),
        now_rfc3339(),
        &progress,
    );
    bars.finish();
    let adapted = adapted?;
    let seconds = started.elapsed().as_secs_f64();
    let lineage = &adapted.file.lineage.adaptations;
    let demonstrations = lineage.last().map_or(&[][..], |a| &a.demonstrations[..]);
    for (taught, (windows, segments)) in demonstrations.iter().zip(&adapted.added) {
        println!(
            "  {}: {} samples, {windows} window and {segments} segment examples",
            taught.file, taught.samples
        );
    }
    if let Some(check) = &adapted.check {
        println!(
            "held-out C ({}; {} files): before {:.4}, after {:.4} ({:+.4})",
            check.held_out,
            check.files,
            check.before,
            check.after,
            check.after - check.before
        );
        if check.harmful() {
            eprintln!(
                "warning: the adaptation lowers C on the held-out demonstrations by {:.4} \
                 (more than {}): it may break what worked; try smaller weights or check the \
                 labels",
                check.before - check.after,
                HeldOutCheck::TOLERATED_DROP
            );
        }
    }
    let model = &adapted.file.model;
    let (window_sv, segment_sv) = (
        model.window.support_vectors(),
        model.segment.support_vectors(),
    );
    data::save_model_file(&args.out, &adapted.file)?;
    println!(
        "adapted with {} demonstrations (weights: {weights}) in {seconds:.1} s: window SVM \
         {window_sv} support vectors, segment SVM {segment_sv}; wrote {}",
        demonstrations.len(),
        args.out.display()
    );
    Ok(())
}
