//! `skillseg adapt`: a new model from a base model's training set plus the teacher's labelled
//! (corrected) demonstrations, checked on held-out demonstrations before and after.

use crate::commands::train::step_name;
use crate::progress::StageBars;
use crate::{data, default_model};
use anyhow::Context;
use skillseg_core::Demonstration;
use skillseg_recognize::adapt::check_teaching_labels;
use skillseg_recognize::{
    Adaptation, AddedDemonstration, ExampleWeights, HeldOutCheck, ModelFile, ModelReference,
    RecognizerModel,
};
use skillseg_report::EvalSettings;
use skillseg_report::adaptation::{
    DEFAULT_WEIGHTS, held_out_check, held_out_description, simulate_held_out,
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

/// A labelled demonstration to learn from and how the lineage names it.
struct Teaching {
    demonstration: Demonstration,
    added: AddedDemonstration,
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
            let demos = skillseg_server::teach::labelled_demonstrations(path, model)
                .with_context(|| format!("reading the session {}", path.display()))?;
            if demos.is_empty() {
                anyhow::bail!(
                    "{}: the session has no final segments, so nothing is labelled",
                    path.display()
                );
            }
            for demonstration in demos {
                let csv = skillseg_io::write_csv(Vec::new(), &demonstration)?;
                teaching.push(Teaching {
                    added: AddedDemonstration {
                        file: demonstration.meta.source.clone(),
                        samples: demonstration.len(),
                        sha256: data::sha256_hex(&csv),
                    },
                    demonstration,
                });
            }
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

/// C before and after on the held-out demonstrations: the files given, else the base model's
/// held-out simulation; `None` (with a warning) if there are neither.
fn check_held_out(
    args: &Args,
    base_file: &ModelFile,
    base: &Arc<RecognizerModel>,
    adapted: &Arc<RecognizerModel>,
) -> anyhow::Result<Option<HeldOutCheck>> {
    let bars = StageBars::default();
    let progress = |stage: &str, done, total| bars.update(stage, done, total);
    let (description, demos): (String, Vec<(String, Demonstration)>) = if !args.held_out.is_empty()
    {
        let files = data::demonstration_files(&args.held_out, None)?;
        let demos = data::read_demonstrations(&files)?;
        (
            format!(
                "{} files from {}",
                files.len(),
                data::display_paths(&args.held_out)
            ),
            files.iter().map(|f| file_name(f)).zip(demos).collect(),
        )
    } else if let Some(spec) = &base_file.lineage.held_out {
        let demos = simulate_held_out(spec, &progress)?;
        (
            held_out_description(spec),
            demos
                .into_iter()
                .map(|demo| (demo.name, demo.demonstration))
                .collect(),
        )
    } else {
        eprintln!(
            "warning: no held-out demonstrations (the base model records none; give \
             --held-out FILES), so nothing checks that the adaptation does no harm"
        );
        return Ok(None);
    };
    let named: Vec<(String, &Demonstration)> = demos
        .iter()
        .map(|(name, demo)| (name.clone(), demo))
        .collect();
    let check = held_out_check(
        description,
        base,
        adapted,
        &named,
        &EvalSettings::default(),
        &progress,
    );
    bars.finish();
    Ok(Some(check?))
}

/// Seconds since the Unix epoch as RFC 3339 in UTC, e.g. `2026-12-17T20:05:23Z`.
pub fn rfc3339_utc(seconds: u64) -> String {
    let days = (seconds / 86_400) as i64;
    let time = seconds % 86_400;
    // Civil date of a day number (H. Hinnant's `civil_from_days`).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let day_of_era = z.rem_euclid(146_097);
    let year_of_era =
        (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let month_index = (5 * day_of_year + 2) / 153;
    let day = day_of_year - (153 * month_index + 2) / 5 + 1;
    let month = if month_index < 10 {
        month_index + 3
    } else {
        month_index - 9
    };
    let year = year_of_era + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        time / 3600,
        time / 60 % 60,
        time % 60
    )
}

fn now_rfc3339() -> String {
    let seconds = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |elapsed| elapsed.as_secs());
    rfc3339_utc(seconds)
}

/// Runs `skillseg adapt`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let (base_file, base_reference) = match &args.model {
        Some(path) => (
            data::load_model_file(path)?,
            ModelReference {
                name: file_name(path),
                sha256: data::file_sha256(path)?,
            },
        ),
        None => {
            let (file, path) = default_model::default_model_file(true)?;
            let reference = ModelReference {
                name: default_model::NAME.to_owned(),
                sha256: data::file_sha256(&path)?,
            };
            (file, reference)
        }
    };
    let base_set = base_file
        .training_set()
        .map_err(|err| anyhow::anyhow!("{}: {err}", base_reference.name))?;
    let base = Arc::new(base_file.model.clone());
    let teaching = teaching_demonstrations(&args.data, &base)?;
    // Refused before any training, naming the file.
    for taught in &teaching {
        check_teaching_labels(&taught.demonstration)?;
    }
    let demos: Vec<Demonstration> = teaching.iter().map(|t| t.demonstration.clone()).collect();
    let params = base.params.clone();
    let bars = StageBars::default();
    let weights = args.weights();
    let adapted = params.adapt(&base_set, &demos, weights, &|step, done, total| {
        bars.update(step_name(step), done, total)
    });
    bars.finish();
    let adapted = adapted?;
    let trained_seconds = started.elapsed().as_secs_f64();
    for (taught, (windows, segments)) in teaching.iter().zip(&adapted.added) {
        println!(
            "  {}: {} samples, {windows} window and {segments} segment examples",
            taught.added.file, taught.added.samples
        );
    }
    let model = Arc::new(adapted.model);
    let check = check_held_out(&args, &base_file, &base, &model)?;
    if let Some(check) = &check {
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
    let mut lineage = base_file.lineage.clone();
    lineage.adaptations.push(Adaptation {
        base: base_reference,
        demonstrations: teaching.into_iter().map(|t| t.added).collect(),
        weights,
        created: now_rfc3339(),
        held_out: check,
    });
    let added = demos.len();
    let trained_on = format!(
        "{}; adapted with {added} demonstration{} (weights: {})",
        base_file.trained_on,
        if added == 1 { "" } else { "s" },
        weights
    );
    let window_sv = model.window.support_vectors();
    let segment_sv = model.segment.support_vectors();
    let model = Arc::try_unwrap(model).unwrap_or_else(|shared| (*shared).clone());
    let file = ModelFile::with_training(model, trained_on, &adapted.training, lineage);
    data::save_model_file(&args.out, &file)?;
    println!(
        "adapted with {added} demonstrations (weights: {weights}) in {trained_seconds:.1} s: window SVM {window_sv} \
         support vectors, segment SVM {segment_sv}; wrote {}",
        args.out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::rfc3339_utc;

    #[test]
    fn timestamps_are_rfc3339_utc() {
        assert_eq!(rfc3339_utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(rfc3339_utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(rfc3339_utc(1_797_537_923), "2026-12-17T20:05:23Z");
    }
}
