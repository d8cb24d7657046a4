use crate::commands::evaluate::{DataArgs, RecogniserArgs, ScoringArgs, print_summary, read_named};
use crate::commands::train::SearchChoice;
use crate::progress;
use anyhow::Context;
use skillseg_core::{Demonstration, Skill};
use skillseg_report::tables::markdown;
use skillseg_report::{
    FileEvaluation, ModelChoice, Recogniser, Totals, assign_folds, cross_validate,
};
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
    #[arg(long, conflicts_with = "leave_out")]
    pub group_by_user: bool,
    /// Leave out each value of this manifest field in turn: one fold per value, trained on
    /// the files with every other value and tested on that one, e.g. `family` (setups the
    /// model never saw), `teacher` (teaching styles), `user` or `kind`. Ignores --folds.
    #[arg(long, value_name = "FIELD")]
    pub leave_out: Option<String>,
    /// The recogniser trained in each fold: the paper's as written, or the default.
    #[arg(long, value_enum, default_value_t = SearchChoice::Exact)]
    pub search: SearchChoice,
    /// The features the folds' models see (default: the recogniser's own, see `skillseg help
    /// train`), e.g. to run one row of the feature ablation.
    #[arg(long)]
    pub features: Option<skillseg_recognize::FeatureSet>,
    #[command(flatten)]
    pub recognisers: RecogniserArgs,
    #[command(flatten)]
    pub scoring: ScoringArgs,
}

/// The value of a manifest field (`user`, `family`, `teacher`, `kind`, ...) for each file, from
/// the manifests of the directories in `paths`.
fn manifest_values(
    paths: &[PathBuf],
    files: &[PathBuf],
    field: &str,
) -> anyhow::Result<Vec<String>> {
    let mut known: Vec<(PathBuf, String)> = Vec::new();
    for directory in paths.iter().filter(|p| p.is_dir()) {
        let manifest_path = directory.join("manifest.json");
        let manifest: serde_json::Value =
            skillseg_io::read_json(&manifest_path).with_context(|| {
                format!(
                    "grouping by {field} needs {} to list each file's {field}",
                    manifest_path.display()
                )
            })?;
        let entries = manifest["files"].as_array().cloned().unwrap_or_default();
        for entry in entries {
            let (Some(file), Some(value)) = (entry["file"].as_str(), entry.get(field)) else {
                continue;
            };
            let value = match value {
                serde_json::Value::String(text) => text.clone(),
                other => other.to_string(),
            };
            known.push((directory.join(file), value));
        }
    }
    files
        .iter()
        .map(|file| {
            known
                .iter()
                .find(|(path, _)| path == file)
                .map(|(_, value)| value.clone())
                .ok_or_else(|| {
                    anyhow::anyhow!(
                        "grouping by {field}: {} is in no manifest.json that gives its {field}",
                        file.display()
                    )
                })
        })
        .collect()
}

/// How files are grouped into folds: the grouping's name, each file's group id, each group's
/// value, and the number of folds.
struct Grouping {
    by: String,
    groups: Option<Vec<u32>>,
    values: Vec<String>,
    folds: usize,
}

impl Grouping {
    fn of(args: &Args, files: &[PathBuf]) -> anyhow::Result<Grouping> {
        let field = match (&args.leave_out, args.group_by_user) {
            (Some(field), _) => field.as_str(),
            (None, true) => "user",
            (None, false) => {
                return Ok(Grouping {
                    by: "file".into(),
                    groups: None,
                    values: Vec::new(),
                    folds: args.folds,
                });
            }
        };
        let per_file = manifest_values(&args.files.data, files, field)?;
        let mut values: Vec<String> = per_file.clone();
        values.sort();
        values.dedup();
        let groups = per_file
            .iter()
            .map(|value| values.iter().position(|v| v == value).unwrap_or(0) as u32)
            .collect();
        // Leaving a field out means one fold per value; grouping by user keeps --folds.
        let folds = if args.leave_out.is_some() {
            values.len()
        } else {
            args.folds
        };
        Ok(Grouping {
            by: field.to_owned(),
            groups: Some(groups),
            values,
            folds,
        })
    }

    /// The values of the files in `fold`, joined.
    fn held_out(&self, folds: &[usize], fold: usize) -> String {
        let Some(groups) = &self.groups else {
            return "–".to_owned();
        };
        let mut held: Vec<&str> = groups
            .iter()
            .zip(folds)
            .filter(|(_, f)| **f == fold)
            .map(|(g, _)| self.values[*g as usize].as_str())
            .collect();
        held.sort_unstable();
        held.dedup();
        held.join(", ")
    }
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
    let grouping = Grouping::of(&args, &files)?;
    let folds = assign_folds(files.len(), grouping.groups.as_deref(), grouping.folds)?;
    let demos = read_named(&files)?;
    let choice = model_choice(args.search);
    let mut params = choice.params();
    if let Some(features) = &args.features {
        params.features = features.clone();
    }
    let named: Vec<(String, &Demonstration)> = demos
        .iter()
        .map(|(name, demo)| (name.clone(), demo))
        .collect();
    let bar = progress::bar("folds", grouping.folds);
    let fold_results = cross_validate(&params, &named, &folds, &settings, &|done, _| {
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();

    let mut pooled: Vec<FileEvaluation> = Vec::new();
    let mut rows = Vec::new();
    for (fold, result) in fold_results?.into_iter().enumerate() {
        let results = result.results;
        let combined = Totals::of(&results, Recogniser::Combined);
        let recall = |skill| {
            combined
                .confusion
                .recall(skill)
                .map_or_else(|| "–".to_owned(), |r| format!("{r:.2}"))
        };
        let mut row = vec![
            (fold + 1).to_string(),
            result.training_files.to_string(),
            results.len().to_string(),
            grouping.held_out(&folds, fold),
            format!("{:.3}", combined.accuracy()),
            format!("{:.3}", combined.f1()),
        ];
        row.extend(Skill::CONTACT_CLASSIFIED.iter().map(|&skill| recall(skill)));
        rows.push(row);
        pooled.extend(results);
    }
    println!(
        "{}-fold cross-validation by {}, {} recogniser\n",
        grouping.folds,
        grouping.by,
        choice.name()
    );
    let held_out = format!("test {}", grouping.by);
    let mut header = vec![
        "fold",
        "training files",
        "test files",
        held_out.as_str(),
        "C combined",
        "F1 combined",
    ];
    let recall_headers: Vec<String> = Skill::CONTACT_CLASSIFIED
        .iter()
        .map(|skill| format!("{skill} recall"))
        .collect();
    header.extend(recall_headers.iter().map(String::as_str));
    println!("{}", markdown(&header, &rows));
    println!("pooled over the folds' test files:\n");
    print_summary(
        &pooled,
        &args.recognisers.recognisers(),
        &settings,
        choice.name(),
    );
    Ok(())
}
