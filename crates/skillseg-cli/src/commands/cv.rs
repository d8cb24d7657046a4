use crate::commands::evaluate::{DataArgs, RecogniserArgs, ScoringArgs, print_summary, read_named};
use crate::commands::train::SearchChoice;
use crate::progress;
use anyhow::Context;
use skillseg_core::Demonstration;
use skillseg_report::tables::markdown;
use skillseg_report::{
    FileEvaluation, ModelChoice, Recogniser, Totals, assign_folds, cross_validate,
};
use skillseg_sim::Manifest;
use std::path::PathBuf;

/// Arguments of `skillseg cv`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub files: DataArgs,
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
    #[command(flatten)]
    pub recognisers: RecogniserArgs,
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
    let files = args.files.files()?;
    let groups = if args.group_by_user {
        Some(users_of(&args.files.data, &files)?)
    } else {
        None
    };
    let folds = assign_folds(files.len(), groups.as_deref(), args.folds)?;
    let demos = read_named(&files)?;
    let choice = model_choice(args.search);
    let params = choice.params();
    let named: Vec<(String, &Demonstration)> = demos
        .iter()
        .map(|(name, demo)| (name.clone(), demo))
        .collect();
    let bar = progress::bar("folds", args.folds);
    let fold_results = cross_validate(&params, &named, &folds, &settings, &|done, _| {
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();

    let mut pooled: Vec<FileEvaluation> = Vec::new();
    let mut rows = Vec::new();
    for (fold, result) in fold_results?.into_iter().enumerate() {
        let results = result.results;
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
            result.training_files.to_string(),
            results.len().to_string(),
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
    print_summary(
        &pooled,
        &args.recognisers.recognisers(),
        &settings,
        choice.name(),
    );
    Ok(())
}
