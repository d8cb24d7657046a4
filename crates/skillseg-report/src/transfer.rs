//! The report's "Transfer" section: does what the model learns on the simulator carry over to
//! setups, teachers and robots it never saw? Leave-one-group-out (setup family) with per-skill
//! recall, the feature ablation in-domain and under shift, the real HIRO trials with sim-only
//! models from several training seeds, shift robustness of every mode, and how the
//! `uncertain` mark behaves.

use crate::cv::{assign_folds, cross_validate};
use crate::evaluation::{EvalSettings, FileEvaluation, Recogniser, Totals, UncertaintyCounts};
use crate::report::{Progress, evaluate_all, train};
use crate::tables::markdown;
use crate::{ModelChoice, ReportError};
use skillseg_core::{Demonstration, Skill};
use skillseg_recognize::{FeatureGroup, FeatureSet, RecognizerParams};
use std::fmt::Write as _;

/// A labelled recording with the group it belongs to (its setup family, teacher, ...).
pub struct GroupedDemo<'a> {
    /// Name in tables.
    pub name: String,
    /// The recording.
    pub demo: &'a Demonstration,
    /// The group value, e.g. the setup family.
    pub group: String,
}

/// What the section needs from the rest of the report.
pub struct TransferInputs<'a> {
    /// Simulated training recordings (in-domain).
    pub training: &'a [Demonstration],
    /// Held-out simulated users (in-domain test).
    pub test: &'a [(String, &'a Demonstration)],
    /// Every simulated recording with its group, for leave-one-group-out.
    pub grouped: &'a [GroupedDemo<'a>],
    /// What the groups are called, e.g. "setup family".
    pub group_name: &'a str,
    /// Real recordings (shift), may be empty.
    pub real: &'a [(String, &'a Demonstration)],
    /// Training sets from other simulation seeds: (seed, recordings).
    pub seeds: &'a [(u64, Vec<Demonstration>)],
    /// Scoring.
    pub eval: &'a EvalSettings,
    /// Feature sets of the ablation (the first is the reference).
    pub ablation: Vec<FeatureSet>,
}

fn recall_cell(totals: &Totals, skill: Skill) -> String {
    totals
        .confusion
        .recall(skill)
        .map_or_else(|| "–".to_owned(), |r| format!("{r:.2}"))
}

/// C and F1 of the combined recogniser, as two cells.
fn headline(files: &[FileEvaluation]) -> [String; 2] {
    if files.is_empty() {
        return ["–".to_owned(), "–".to_owned()];
    }
    let totals = Totals::of(files, Recogniser::Combined);
    [
        format!("{:.3}", totals.accuracy()),
        format!("{:.3}", totals.f1()),
    ]
}

/// The section's measured figures, for the report's targets.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TransferOutcome {
    /// Leave-one-group-out: the lowest contact-skill recall over groups and skills, and the
    /// lowest C over groups.
    pub worst_recall: Option<f64>,
    /// The lowest C of a held-out group.
    pub worst_group_accuracy: Option<f64>,
    /// Real data per training seed: (seed, share of contact samples called by their label,
    /// exact sequences, files).
    pub real_by_seed: Vec<(u64, Option<f64>, usize, usize)>,
    /// Share of held-out simulated segments marked uncertain.
    pub in_domain_flagged: f64,
}

/// Writes the section; returns its Markdown and the measured figures.
pub fn transfer_section(
    inputs: &TransferInputs<'_>,
    params: &RecognizerParams,
    progress: Progress<'_>,
) -> Result<(String, TransferOutcome), ReportError> {
    let mut md = String::new();
    let mut outcome = TransferOutcome::default();
    let _ = writeln!(
        md,
        "## Transfer: setups, teachers and robots the model never saw\n\nEvery model here is \
         trained on simulated recordings only. *Leave one {0} out* trains on every other \
         {0} and tests on the one left out; the real recordings come from another robot \
         and sensor altogether.\n",
        inputs.group_name
    );

    // Leave one group out, with per-skill recall.
    let mut values: Vec<&str> = inputs.grouped.iter().map(|g| g.group.as_str()).collect();
    values.sort_unstable();
    values.dedup();
    if values.len() >= 2 {
        progress("transfer: leave one group out", 0, values.len());
        let groups: Vec<u32> = inputs
            .grouped
            .iter()
            .map(|g| values.iter().position(|v| *v == g.group).unwrap_or(0) as u32)
            .collect();
        let folds = assign_folds(groups.len(), Some(&groups), values.len())?;
        let named: Vec<(String, &Demonstration)> = inputs
            .grouped
            .iter()
            .map(|g| (g.name.clone(), g.demo))
            .collect();
        let results = cross_validate(params, &named, &folds, inputs.eval, &|done, total| {
            progress("transfer: leave one group out", done, total)
        })?;
        let mut rows = Vec::new();
        let mut pooled = Vec::new();
        for (fold, result) in results.into_iter().enumerate() {
            let held_out = groups
                .iter()
                .zip(&folds)
                .find(|(_, f)| **f == fold)
                .map_or("–", |(g, _)| values[*g as usize]);
            let totals = Totals::of(&result.results, Recogniser::Combined);
            let mut row = vec![held_out.to_owned(), result.results.len().to_string()];
            row.extend(headline(&result.results));
            row.extend(
                Skill::CONTACT_CLASSIFIED
                    .iter()
                    .map(|&s| recall_cell(&totals, s)),
            );
            for skill in Skill::CONTACT_CLASSIFIED {
                if let Some(recall) = totals.confusion.recall(skill) {
                    outcome.worst_recall =
                        Some(outcome.worst_recall.map_or(recall, |w: f64| w.min(recall)));
                }
            }
            let accuracy = totals.accuracy();
            outcome.worst_group_accuracy = Some(
                outcome
                    .worst_group_accuracy
                    .map_or(accuracy, |w: f64| w.min(accuracy)),
            );
            rows.push(row);
            pooled.extend(result.results);
        }
        let uncertainty = UncertaintyCounts::total(&pooled);
        let held_out_header = format!("held-out {}", inputs.group_name);
        let mut header = vec![held_out_header.as_str(), "test files", "C", "line F1"];
        let recall_headers: Vec<String> = Skill::CONTACT_CLASSIFIED
            .iter()
            .map(|s| format!("{s} recall"))
            .collect();
        header.extend(recall_headers.iter().map(String::as_str));
        let _ = writeln!(
            md,
            "### Leave one {} out (combined recogniser)\n\n{}\nOn the held-out data, \
             combined: {}.\n",
            inputs.group_name,
            markdown(&header, &rows),
            uncertainty.summary()
        );
    } else {
        let _ = writeln!(
            md,
            "### Leave one {} out\n\nOnly one {0} in the data: nothing to leave out.\n",
            inputs.group_name
        );
    }

    // The feature ablation: every set trained on the same data, tested in-domain and under
    // shift (the real recordings).
    let _ = writeln!(
        md,
        "### Feature ablation (paper §3.3)\n\nThe exact recogniser trained with each feature \
         set on the same simulated users; *in-domain* is the held-out simulated users, *shift* \
         the real recordings. Groups: kinematics (`|v|`, `|ω|` statistics), wrench (`|f|`, \
         `|τ|` statistics), sums, table1 (powers, slopes, `R²`), extent (raw duration and \
         distance), log_scale, direction, path_shape (straightness, lateral reversals: not in \
         the transfer set), force_profile (see the `skillseg-features` docs).\n"
    );
    let mut rows = Vec::new();
    for (done, features) in inputs.ablation.iter().enumerate() {
        progress("transfer: feature ablation", done, inputs.ablation.len());
        let set_params = RecognizerParams {
            features: features.clone(),
            ..params.clone()
        };
        let name = format!("transfer: ablation {features}");
        let (model, _) = train(&name, &set_params, inputs.training, progress)?;
        let in_domain = evaluate_all(&model, inputs.test, inputs.eval, &name, progress)?;
        let shifted = evaluate_all(&model, inputs.real, inputs.eval, &name, progress)?;
        let mut row = vec![features.to_string(), features.columns().len().to_string()];
        row.extend(headline(&in_domain));
        row.extend(headline(&shifted));
        row.push(format!(
            "{:.1} %",
            100.0 * UncertaintyCounts::total(&in_domain).flagged_share()
        ));
        if done == 0 {
            outcome.in_domain_flagged = UncertaintyCounts::total(&in_domain).flagged_share();
        }
        rows.push(row);
    }
    let _ = writeln!(
        md,
        "{}",
        markdown(
            &[
                "features",
                "count",
                "C in-domain",
                "F1 in-domain",
                "C shift",
                "F1 shift",
                "uncertain in-domain"
            ],
            &rows
        )
    );

    // The real recordings with models from several simulation seeds: the label must not
    // depend on the seed.
    if !inputs.real.is_empty() && !inputs.seeds.is_empty() {
        let mut rows = Vec::new();
        for (done, (seed, demos)) in inputs.seeds.iter().enumerate() {
            progress("transfer: training seeds", done, inputs.seeds.len());
            for choice in ModelChoice::ALL {
                let choice_params = match choice {
                    ModelChoice::Exact => params.clone(),
                    ModelChoice::Paper => choice.params(),
                };
                let name = format!("transfer: seed {seed} {}", choice.name());
                let (model, _) = train(&name, &choice_params, demos, progress)?;
                let files = evaluate_all(&model, inputs.real, inputs.eval, &name, progress)?;
                let totals = Totals::of(&files, Recogniser::Combined);
                let contact: Vec<(&[Skill], &[Skill])> = files
                    .iter()
                    .map(|f| (f.truth.as_slice(), f.predicted(Recogniser::Combined)))
                    .collect();
                let peg = contact_recall(&contact);
                let uncertainty = UncertaintyCounts::total(&files);
                if choice == ModelChoice::Exact {
                    outcome
                        .real_by_seed
                        .push((*seed, peg, totals.exact_sequences, files.len()));
                }
                let [c, f1] = headline(&files);
                rows.push(vec![
                    seed.to_string(),
                    choice.name().to_owned(),
                    c,
                    f1,
                    peg.map_or_else(|| "–".to_owned(), |p| format!("{:.1} %", 100.0 * p)),
                    format!("{} / {}", totals.exact_sequences, files.len()),
                    format!("{:.0} %", 100.0 * uncertainty.flagged_share()),
                ]);
            }
        }
        let _ = writeln!(
            md,
            "### Real recordings, sim-only models from {} training seeds\n\nEach seed \
             simulates other teachers and objects; a model that learned the physics of an \
             insertion names it the same whatever the seed.\n\n{}",
            inputs.seeds.len(),
            markdown(
                &[
                    "training seed",
                    "recogniser",
                    "C",
                    "line F1",
                    "contact samples right",
                    "exact sequences",
                    "segments uncertain"
                ],
                &rows
            )
        );
    }
    Ok((md, outcome))
}

/// Share of labelled contact-skill samples called by their own label, pooled (for the HIRO
/// trials: the share of the insertion called `peg_in_hole`).
fn contact_recall(files: &[(&[Skill], &[Skill])]) -> Option<f64> {
    let (mut contact, mut right) = (0usize, 0usize);
    for (truth, predicted) in files {
        for (t, p) in truth.iter().zip(predicted.iter()) {
            if Skill::CONTACT_CLASSIFIED.contains(t) {
                contact += 1;
                right += usize::from(p == t);
            }
        }
    }
    (contact > 0).then(|| right as f64 / contact as f64)
}

/// The ablation's feature sets: the transfer set, the paper's, the transfer set without each
/// of its groups in turn, and with the path shape it leaves out.
pub fn ablation_sets(quick: bool) -> Vec<FeatureSet> {
    let mut sets = vec![FeatureSet::Transfer, FeatureSet::Paper];
    if !quick {
        sets.extend(
            FeatureGroup::TRANSFER
                .into_iter()
                .map(FeatureSet::transfer_without),
        );
        let with_path_shape = FeatureGroup::TRANSFER
            .into_iter()
            .chain([FeatureGroup::PathShape])
            .collect();
        sets.push(FeatureSet::Groups(with_path_shape));
    }
    sets
}
