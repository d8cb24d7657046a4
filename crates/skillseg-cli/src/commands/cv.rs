use crate::commands::evaluate::{
    ScoringArgs, evaluate_demos, print_summary, read_named, recogniser,
};
use crate::commands::segment::Output;
use crate::commands::train::SearchChoice;
use crate::{data, progress};
use anyhow::Context;
use rayon::prelude::*;
use skillseg_core::Demonstration;
use skillseg_report::tables::markdown;
use skillseg_report::{FileEvaluation, ModelChoice, Recogniser, Totals, assign_folds};
use skillseg_sim::Manifest;
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `skillseg cv`.
#[derive(clap::Args)]
pub struct Args {
    /// Labelled demonstration files or directories of them.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Only the files of these users (needs the directory's manifest.json).
    #[arg(long, value_delimiter = ',')]
    pub users: Option<Vec<u32>>,
    /// Number of folds (paper: 5).
    #[arg(long, default_value_t = 5)]
    pub folds: usize,
    /// Keep each user's files in one fold (needs the directories' manifest.json), so that
    /// every fold tests on teachers it was not trained on.
    #[arg(long)]
    pub group_by_user: bool,
    /// The recogniser trained in each fold: the paper's as written, or the default.
    #[arg(long, value_enum, default_value_t = SearchChoice::Exact)]
    pub search: SearchChoice,
    /// The recognisers to report; the last one's confusion matrix is printed.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "symbolic,window,combined"
    )]
    pub mode: Vec<Output>,
    #[command(flatten)]
    pub scoring: ScoringArgs,
}

/// The user of each file, from the manifests of the directories in `paths`.
fn users_of(paths: &[PathBuf], files: &[PathBuf]) -> anyhow::Result<Vec<u32>> {
    let mut known: Vec<(PathBuf, u32)> = Vec::new();
    for directory in paths.iter().filter(|p| p.is_dir()) {
        let manifest_path = directory.join("manifest.json");
        let manifest: Manifest = skillseg_io::read_json(&manifest_path).with_context(|| {
            format!(
                "--group-by-user needs {} to list each file's user",
                manifest_path.display()
            )
        })?;
        known.extend(
            manifest
                .files
                .into_iter()
                .map(|entry| (directory.join(entry.file), entry.user)),
        );
    }
    files
        .iter()
        .map(|file| {
            known
                .iter()
                .find(|(path, _)| path == file)
                .map(|&(_, user)| user)
                .ok_or_else(|| {
                    anyhow::anyhow!(
                        "--group-by-user: {} is in no manifest.json, so its user is unknown",
                        file.display()
                    )
                })
        })
        .collect()
}

/// The report's recogniser a `--search` value names.
pub fn model_choice(search: SearchChoice) -> ModelChoice {
    match search {
        SearchChoice::Paper => ModelChoice::Paper,
        SearchChoice::Exact => ModelChoice::Exact,
    }
}

/// Runs `skillseg cv`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let settings = args.scoring.settings()?;
    let files = data::demonstration_files(&args.data, args.users.as_deref())?;
    let groups = if args.group_by_user {
        Some(users_of(&args.data, &files)?)
    } else {
        None
    };
    let folds = assign_folds(files.len(), groups.as_deref(), args.folds)?;
    let demos = read_named(&files)?;
    let choice = model_choice(args.search);
    let params = choice.params();
    let bar = progress::bar("training folds", args.folds);
    // Folds train in parallel; each fit is parallel inside too, and rayon shares the cores.
    let models = (0..args.folds)
        .into_par_iter()
        .map(|fold| {
            let training: Vec<Demonstration> = demos
                .iter()
                .zip(&folds)
                .filter(|(_, f)| **f != fold)
                .map(|((_, demo), _)| demo.clone())
                .collect();
            let model = params
                .fit(&training, &|_, _, _| {})
                .with_context(|| format!("training fold {}", fold + 1))?;
            bar.inc(1);
            anyhow::Ok(Arc::new(model))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    bar.finish_and_clear();

    let mut pooled: Vec<FileEvaluation> = Vec::new();
    let mut rows = Vec::new();
    for (fold, model) in models.iter().enumerate() {
        let test: Vec<(String, Demonstration)> = demos
            .iter()
            .zip(&folds)
            .filter(|(_, f)| **f == fold)
            .map(|(named, _)| named.clone())
            .collect();
        let results = evaluate_demos(
            model,
            &test,
            &settings,
            &format!("testing fold {}", fold + 1),
        )?;
        let combined = Totals::of(&results, Recogniser::Combined);
        let mut users: Vec<u32> = groups
            .iter()
            .flat_map(|g| {
                g.iter()
                    .zip(&folds)
                    .filter(|(_, f)| **f == fold)
                    .map(|(u, _)| *u)
            })
            .collect();
        users.sort_unstable();
        users.dedup();
        rows.push(vec![
            (fold + 1).to_string(),
            (demos.len() - test.len()).to_string(),
            test.len().to_string(),
            if users.is_empty() {
                "–".to_owned()
            } else {
                format!("{users:?}")
            },
            format!("{:.3}", combined.accuracy()),
            format!("{:.3}", combined.f1()),
        ]);
        pooled.extend(results);
    }
    println!(
        "{}-fold cross-validation by {}, {} recogniser\n",
        args.folds,
        if args.group_by_user { "user" } else { "file" },
        choice.name()
    );
    println!(
        "{}",
        markdown(
            &[
                "fold",
                "training files",
                "test files",
                "test users",
                "C combined",
                "F1 combined"
            ],
            &rows
        )
    );
    println!("pooled over the folds' test files:\n");
    let recognisers: Vec<Recogniser> = args.mode.iter().map(|&m| recogniser(m)).collect();
    print_summary(&pooled, &recognisers, &settings, choice.name());
    Ok(())
}
