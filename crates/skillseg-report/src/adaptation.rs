//! Adapting a model to a teacher's demonstrations (issue 11): the guard that checks held-out
//! demonstrations before and after, and the k-shot curve: adapt with k labelled real
//! recordings, test on the others, for every choice of the k (or a fixed sample of them).

use crate::ReportError;
use crate::evaluation::{EvalSettings, FileEvaluation, Recogniser, Totals};
use crate::report::{Progress, TargetResult, evaluate_all, simulate_some_users};
use crate::tables::markdown;
use plotters::prelude::*;
use rayon::prelude::*;
use skillseg_core::Demonstration;
use skillseg_recognize::adapt::check_teaching_labels;
use skillseg_recognize::{
    Adaptation, AddedDemonstration, ExampleWeights, HeldOutCheck, HeldOutSimulation, ModelFile,
    ModelReference, RecognizerModel, RecognizerParams, TrainStep, WeightedTrainingSet,
};
use skillseg_sim::{SetupFamily, SimulatedDemo, TaskKind};
use std::fmt::Write as _;
use std::sync::Arc;

/// The default weights of added examples, chosen on the k-shot curve of the real HIRO
/// recordings (the `k_shot` example; numbers in the README). One trial gives the segment SVM
/// only 8 of its 3 400 examples, so the segment examples need weight: at 30, k = 1 reaches
/// C ≥ 0.995 on every split with either feature set. The window examples are left out of
/// training by default (weight 0, kept on record): with the transfer features the base model
/// already finds the real insertion's lines (k = 0: line F1 1.000, 10/10 exact), and adding one
/// trial's windows once over-segments the others (line F1 0.84, 55/90 exact); only a base that
/// does not transfer (the paper's features: line F1 0.87) gains from them (0.995), which
/// `--window-weight 1` offers.
pub const DEFAULT_WEIGHTS: ExampleWeights = ExampleWeights {
    windows: 0,
    segments: 30,
};

/// Regenerates the held-out simulated demonstrations a lineage names.
pub fn simulate_held_out(
    spec: &HeldOutSimulation,
    progress: Progress<'_>,
) -> Result<Vec<SimulatedDemo>, ReportError> {
    let kinds = spec
        .kinds
        .iter()
        .map(|name| name.parse::<TaskKind>())
        .collect::<Result<Vec<_>, _>>()?;
    let families = spec
        .families
        .iter()
        .map(|name| name.parse::<SetupFamily>())
        .collect::<Result<Vec<_>, _>>()?;
    simulate_some_users(
        spec.seed,
        spec.rate_hz,
        &spec.users,
        kinds,
        families,
        "simulating held-out users",
        progress,
    )
}

/// How a held-out simulation is named in messages and the lineage.
pub fn held_out_description(spec: &HeldOutSimulation) -> String {
    format!(
        "simulated users {:?} (seed {}, {} Hz, {}; families {})",
        spec.users,
        spec.seed,
        spec.rate_hz,
        spec.kinds.join(", "),
        spec.families.join(", ")
    )
}

/// C of the combined recogniser, pooled over the samples of `demos`.
pub fn combined_accuracy(
    model: &Arc<RecognizerModel>,
    demos: &[(String, &Demonstration)],
    settings: &EvalSettings,
    stage: &str,
    progress: Progress<'_>,
) -> Result<f64, ReportError> {
    let files = evaluate_all(model, demos, settings, stage, progress)?;
    Ok(Totals::of(&files, Recogniser::Combined).accuracy())
}

/// C on held-out demonstrations under the base and the adapted model.
pub fn held_out_check(
    held_out: String,
    base: &Arc<RecognizerModel>,
    adapted: &Arc<RecognizerModel>,
    demos: &[(String, &Demonstration)],
    settings: &EvalSettings,
    progress: Progress<'_>,
) -> Result<HeldOutCheck, ReportError> {
    Ok(HeldOutCheck {
        held_out,
        files: demos.len(),
        before: combined_accuracy(base, demos, settings, "held out, before", progress)?,
        after: combined_accuracy(adapted, demos, settings, "held out, after", progress)?,
    })
}

/// A labelled demonstration to learn from and how the lineage names it.
#[derive(Clone, Debug)]
pub struct Teaching {
    /// The demonstration, labelled (checked by [`adapt_model_file`]).
    pub demonstration: Demonstration,
    /// Its entry in the lineage.
    pub added: AddedDemonstration,
}

/// Held-out demonstrations an adaptation is checked on, and how the lineage names them.
#[derive(Clone, Debug)]
pub struct HeldOutSet {
    /// E.g. `simulated users [4, 5, 6] (seed 42, ...)`.
    pub description: String,
    /// The demonstrations, named.
    pub demos: Vec<(String, Demonstration)>,
}

impl HeldOutSet {
    /// The held-out simulation a lineage names, regenerated; `users` keeps only the first
    /// that many of its users (a quicker, weaker check), `None` all of them.
    pub fn simulated(
        spec: &HeldOutSimulation,
        users: Option<usize>,
        progress: Progress<'_>,
    ) -> Result<HeldOutSet, ReportError> {
        let mut spec = spec.clone();
        if let Some(users) = users {
            spec.users.truncate(users.max(1));
        }
        let demos = simulate_held_out(&spec, progress)?;
        Ok(HeldOutSet {
            description: held_out_description(&spec),
            demos: demos
                .into_iter()
                .map(|demo| (demo.name, demo.demonstration))
                .collect(),
        })
    }
}

/// An adapted model file and what went into it.
#[derive(Clone, Debug)]
pub struct AdaptedFile {
    /// The new model file: the adapted model, its training set and the lineage with this
    /// adaptation appended.
    pub file: ModelFile,
    /// The examples each demonstration gave: (windows, segments).
    pub added: Vec<(usize, usize)>,
    /// C before and after on the held-out set, if one was given.
    pub check: Option<HeldOutCheck>,
}

/// Adapts the model of `base_file` (named `base` in the lineage) with `teaching` and `weights`:
/// the stored training set plus the demonstrations' examples, the base model's parameters;
/// then checks C on `held_out` before and after, and appends the adaptation, stamped `created`
/// (RFC 3339), to the lineage. Shared by `skillseg adapt` and the live page. Refuses
/// demonstrations without labels or with labels outside the skill set before training.
pub fn adapt_model_file(
    base_file: &ModelFile,
    base: ModelReference,
    teaching: Vec<Teaching>,
    weights: ExampleWeights,
    held_out: Option<&HeldOutSet>,
    created: String,
    progress: Progress<'_>,
) -> Result<AdaptedFile, ReportError> {
    let base_set = base_file
        .training_set()
        .map_err(|err| ReportError::Adapt(format!("{}: {err}", base.name)))?;
    for taught in &teaching {
        check_teaching_labels(&taught.demonstration)
            .map_err(|err| ReportError::Adapt(err.to_string()))?;
    }
    let demos: Vec<Demonstration> = teaching.iter().map(|t| t.demonstration.clone()).collect();
    let params = &base_file.model.params;
    let adapted = params
        .adapt(&base_set, &demos, weights, &|step, done, total| {
            progress(train_step_name(step), done, total)
        })
        .map_err(|err| ReportError::Adapt(err.to_string()))?;
    let model = Arc::new(adapted.model);
    let check = match held_out {
        Some(set) => {
            let named: Vec<(String, &Demonstration)> = set
                .demos
                .iter()
                .map(|(name, demo)| (name.clone(), demo))
                .collect();
            let base_model = Arc::new(base_file.model.clone());
            Some(held_out_check(
                set.description.clone(),
                &base_model,
                &model,
                &named,
                &EvalSettings::default(),
                progress,
            )?)
        }
        None => None,
    };
    let mut lineage = base_file.lineage.clone();
    lineage.adaptations.push(Adaptation {
        base,
        demonstrations: teaching.into_iter().map(|t| t.added).collect(),
        weights,
        created,
        held_out: check.clone(),
    });
    let count = demos.len();
    let trained_on = format!(
        "{}; adapted with {count} demonstration{} (weights: {weights})",
        base_file.trained_on,
        if count == 1 { "" } else { "s" },
    );
    let model = Arc::try_unwrap(model).unwrap_or_else(|shared| (*shared).clone());
    Ok(AdaptedFile {
        file: ModelFile::with_training(model, trained_on, &adapted.training, lineage),
        added: adapted.added,
        check,
    })
}

/// How progress names a training step.
pub fn train_step_name(step: TrainStep) -> &'static str {
    match step {
        TrainStep::Features => "features",
        TrainStep::Svms => "SVMs",
    }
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

/// Now as RFC 3339 in UTC.
pub fn now_rfc3339() -> String {
    let seconds = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |elapsed| elapsed.as_secs());
    rfc3339_utc(seconds)
}

/// What the k-shot curve runs.
#[derive(Clone, Debug, PartialEq)]
pub struct KShotSettings {
    /// The numbers of recordings adapted with, e.g. 0, 1, 2, 3.
    pub ks: Vec<usize>,
    /// At most this many choices of the k recordings per k: all if there are fewer, else an
    /// evenly spread fixed sample of them in lexicographic order.
    pub max_splits: usize,
    /// The weights of the added examples.
    pub weights: ExampleWeights,
    /// The ks whose adapted models are also scored on the held-out simulated demonstrations
    /// (each costs a run over all of them per split).
    pub held_out_ks: Vec<usize>,
    /// Scoring.
    pub eval: EvalSettings,
}

impl Default for KShotSettings {
    fn default() -> Self {
        KShotSettings {
            ks: vec![0, 1, 2, 3],
            max_splits: 10,
            weights: DEFAULT_WEIGHTS,
            held_out_ks: vec![1],
            eval: EvalSettings::default(),
        }
    }
}

impl KShotSettings {
    /// The default curve for `n` recordings: k up to 3, always leaving one to test on.
    pub fn for_recordings(n: usize) -> KShotSettings {
        let defaults = KShotSettings::default();
        KShotSettings {
            ks: defaults.ks.iter().copied().filter(|&k| k < n).collect(),
            ..defaults
        }
    }
}

/// One split of the k-shot curve: adapted with `trained_on`, tested on the other recordings.
#[derive(Clone, Debug, PartialEq)]
pub struct KShotSplit {
    /// Number of recordings adapted with.
    pub k: usize,
    /// Their names.
    pub trained_on: Vec<String>,
    /// Number of test recordings.
    pub files: usize,
    /// C of the combined recogniser, pooled over the test recordings.
    pub accuracy: f64,
    /// Line F1, pooled over the test recordings.
    pub f1: f64,
    /// Test recordings whose skill sequence is recognised exactly.
    pub exact: usize,
    /// C on the held-out simulated demonstrations under the adapted model, if asked for.
    pub held_out: Option<f64>,
}

/// Every choice of `k` of `n` items in lexicographic order, thinned evenly to at most `limit`.
pub fn choices(n: usize, k: usize, limit: usize) -> Vec<Vec<usize>> {
    let mut all = Vec::new();
    let mut current: Vec<usize> = (0..k).collect();
    if k > n {
        return all;
    }
    loop {
        all.push(current.clone());
        // The rightmost position that can still move right.
        let Some(position) = (0..k).rev().find(|&i| current[i] < n - k + i) else {
            break;
        };
        current[position] += 1;
        for i in position + 1..k {
            current[i] = current[i - 1] + 1;
        }
    }
    if all.len() <= limit.max(1) {
        return all;
    }
    let count = all.len();
    (0..limit).map(|i| all[i * count / limit].clone()).collect()
}

/// The k-shot curve: for each k and each chosen split, adapts `base` (trained with `params`)
/// with k of `recordings` and scores the others; with `held_out`, also the adapted model's C
/// on those demonstrations (for k ≥ 1). k = 0 is the base model on every recording.
pub fn k_shot_curve(
    params: &RecognizerParams,
    base_model: &Arc<RecognizerModel>,
    base: &WeightedTrainingSet,
    recordings: &[(String, Demonstration)],
    held_out: Option<&[(String, &Demonstration)]>,
    settings: &KShotSettings,
    progress: Progress<'_>,
) -> Result<Vec<KShotSplit>, ReportError> {
    let mut splits = Vec::new();
    for &k in &settings.ks {
        let chosen = choices(recordings.len(), k, settings.max_splits);
        let stage = format!("{k}-shot");
        for (done, training) in chosen.iter().enumerate() {
            let model = if k == 0 {
                Arc::clone(base_model)
            } else {
                let demos: Vec<Demonstration> =
                    training.iter().map(|&i| recordings[i].1.clone()).collect();
                let adapted = params
                    .adapt(base, &demos, settings.weights, &|_, _, _| {})
                    .map_err(|err| ReportError::Recognition(format!("adapting: {err}")))?;
                Arc::new(adapted.model)
            };
            let test: Vec<(String, &Demonstration)> = recordings
                .iter()
                .enumerate()
                .filter(|(i, _)| !training.contains(i))
                .map(|(_, (name, demo))| (name.clone(), demo))
                .collect();
            let files = test
                .par_iter()
                .map(|(name, demo)| FileEvaluation::compute(&model, name, demo, &settings.eval))
                .collect::<Result<Vec<_>, _>>()?;
            let totals = Totals::of(&files, Recogniser::Combined);
            let held_out = match held_out {
                Some(demos) if k > 0 && settings.held_out_ks.contains(&k) => Some(
                    combined_accuracy(&model, demos, &settings.eval, "held out", &|_, _, _| {})?,
                ),
                _ => None,
            };
            splits.push(KShotSplit {
                k,
                trained_on: training.iter().map(|&i| recordings[i].0.clone()).collect(),
                files: files.len(),
                accuracy: totals.accuracy(),
                f1: totals.f1(),
                exact: totals.exact_sequences,
                held_out,
            });
            progress(&stage, done + 1, chosen.len());
        }
    }
    Ok(splits)
}

/// C of every split against k, with the mean per k joined by a line (the k-shot curve), for a
/// base model and a contrasting one.
pub fn k_shot_svg(
    splits: &[KShotSplit],
    contrast: &[KShotSplit],
    name: &str,
    contrast_name: &str,
    title: &str,
) -> Result<String, ReportError> {
    let figure_error = |err: String| ReportError::Figure(err);
    let max_k = splits.iter().map(|s| s.k).max().unwrap_or(0);
    let lowest = splits
        .iter()
        .chain(contrast)
        .map(|s| s.accuracy)
        .fold(1.0_f64, f64::min)
        .min(0.9);
    let floor = (lowest * 10.0).floor() / 10.0;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 420)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|err| figure_error(err.to_string()))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(-0.3..max_k as f64 + 0.3, floor..1.0)
            .map_err(|err| figure_error(err.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("k (labelled real recordings adapted with)")
            .y_desc("C on the other recordings")
            .x_labels(max_k + 1)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .draw()
            .map_err(|err| figure_error(err.to_string()))?;
        let target = K1_TARGET;
        chart
            .draw_series(LineSeries::new(
                [(-0.3, target), (max_k as f64 + 0.3, target)],
                RGBColor(200, 60, 60).stroke_width(1),
            ))
            .map_err(|err| figure_error(err.to_string()))?
            .label(format!("target C {target} (k = 1)"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], RGBColor(200, 60, 60)));
        let series = [
            (name, splits, RGBColor(90, 120, 200)),
            (contrast_name, contrast, RGBColor(230, 140, 40)),
        ];
        for (label, curve, color) in series {
            chart
                .draw_series(
                    curve
                        .iter()
                        .map(|s| Circle::new((s.k as f64, s.accuracy), 3, color.filled())),
                )
                .map_err(|err| figure_error(err.to_string()))?;
            chart
                .draw_series(LineSeries::new(means(curve, max_k), color.stroke_width(2)))
                .map_err(|err| figure_error(err.to_string()))?
                .label(format!("{label}: splits and their mean"))
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|err| figure_error(err.to_string()))?;
        root.present()
            .map_err(|err| figure_error(err.to_string()))?;
    }
    Ok(svg)
}

/// The mean C per k of a curve.
fn means(splits: &[KShotSplit], max_k: usize) -> Vec<(f64, f64)> {
    (0..=max_k)
        .filter_map(|k| {
            mean(splits.iter().filter(|s| s.k == k).map(|s| s.accuracy)).map(|c| (k as f64, c))
        })
        .collect()
}

/// Issue 11's target: with one labelled real recording, C on the others at least this.
pub const K1_TARGET: f64 = 0.95;

/// The report's k-shot section: its Markdown, figure and targets.
pub(crate) struct KShotSection {
    pub markdown: String,
    pub svg: String,
    pub targets: Vec<TargetResult>,
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, count) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (count > 0).then(|| sum / count as f64)
}

fn minimum(values: impl Iterator<Item = f64>) -> Option<f64> {
    values.reduce(f64::min)
}

fn number(value: Option<f64>) -> String {
    value.map_or_else(|| "–".to_owned(), |v| format!("{v:.3}"))
}

/// Runs the k-shot curve of the default recogniser on the real recordings and writes the
/// report's section: a table per k, the k = 1 splits one by one, and the targets.
/// A base model of the k-shot curve and its training set.
pub(crate) struct KShotBase<'a> {
    /// How the tables name it.
    pub name: &'a str,
    /// The model.
    pub model: &'a Arc<RecognizerModel>,
    /// Its training set.
    pub training: &'a WeightedTrainingSet,
}

/// Runs the k-shot curve of the default recogniser (`base`, with the held-out check) and of a
/// contrasting base model (without it) on the real recordings and writes the report's
/// section: a table per k, the k = 1 splits of the default one by one, and the targets.
pub(crate) fn k_shot_section(
    settings: &KShotSettings,
    base: &KShotBase<'_>,
    contrast: &KShotBase<'_>,
    recordings: &[(String, Demonstration)],
    held_out: &[(String, &Demonstration)],
    progress: Progress<'_>,
) -> Result<KShotSection, ReportError> {
    let base_model = base.model;
    let splits = k_shot_curve(
        &base_model.params,
        base_model,
        base.training,
        recordings,
        Some(held_out),
        settings,
        progress,
    )?;
    let contrast_splits = k_shot_curve(
        &contrast.model.params,
        contrast.model,
        contrast.training,
        recordings,
        None,
        settings,
        progress,
    )?;
    let held_out_before =
        combined_accuracy(base_model, held_out, &settings.eval, "held out", progress)?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Adapting to the robot: k-shot on real HIRO (issue 11)\n\nTwo base models trained on \
         the simulated users only: the default (exact recogniser, {}) and, as a base that does \
         not transfer to the robot by itself, the same recogniser on the {}; each adapted as `skillseg adapt` does with k labelled \
         real recordings (added examples weighted: {}) and tested on the other {} − k. At most {} \
         choices of the k recordings per k: all of them where there are no more, else an evenly \
         spread fixed sample in lexicographic order. C and line F1 are pooled over a split's \
         test recordings; the held-out column is C on the held-out simulated users ({} \
         recordings; {:.4} before adapting).\n",
        base.name,
        contrast.name,
        settings.weights,
        recordings.len(),
        settings.max_splits,
        held_out.len(),
        held_out_before,
    );
    let mut rows = Vec::new();
    for (name, curve) in [(base.name, &splits), (contrast.name, &contrast_splits)] {
        for &k in &settings.ks {
            let of_k: Vec<&KShotSplit> = curve.iter().filter(|s| s.k == k).collect();
            let exact: usize = of_k.iter().map(|s| s.exact).sum();
            let files: usize = of_k.iter().map(|s| s.files).sum();
            rows.push(vec![
                name.to_owned(),
                k.to_string(),
                of_k.len().to_string(),
                number(mean(of_k.iter().map(|s| s.accuracy))),
                number(minimum(of_k.iter().map(|s| s.accuracy))),
                number(mean(of_k.iter().map(|s| s.f1))),
                format!("{exact} / {files}"),
                number(minimum(of_k.iter().filter_map(|s| s.held_out))),
            ]);
        }
    }
    let _ = writeln!(
        md,
        "{}",
        markdown(
            &[
                "base",
                "k",
                "splits",
                "C mean",
                "C worst split",
                "line F1 mean",
                "exact sequences",
                "held-out sim C (worst split)",
            ],
            &rows
        )
    );
    let one_shot: Vec<&KShotSplit> = splits.iter().filter(|s| s.k == 1).collect();
    if !one_shot.is_empty() {
        let _ = writeln!(md, "k = 1 with the default base, split by split:\n");
        let rows: Vec<Vec<String>> = one_shot
            .iter()
            .map(|s| {
                vec![
                    s.trained_on.join(", "),
                    format!("{:.3}", s.accuracy),
                    format!("{:.3}", s.f1),
                    format!("{} / {}", s.exact, s.files),
                    number(s.held_out),
                ]
            })
            .collect();
        let _ = writeln!(
            md,
            "{}",
            markdown(
                &["adapted with", "C", "line F1", "exact", "held-out sim C"],
                &rows
            )
        );
    }
    let worst_one_shot = minimum(one_shot.iter().map(|s| s.accuracy));
    let worst_held_out = minimum(one_shot.iter().filter_map(|s| s.held_out));
    let targets = vec![
        TargetResult {
            target: format!("adapt, real HIRO k = 1: C ≥ {K1_TARGET} on the others, every split"),
            measured: worst_one_shot.map_or_else(
                || "not measured".to_owned(),
                |c| format!("worst split C {c:.3}"),
            ),
            met: worst_one_shot.map(|c| c >= K1_TARGET),
        },
        TargetResult {
            target: format!(
                "adapt: held-out simulated users lose ≤ {} C",
                HeldOutCheck::TOLERATED_DROP
            ),
            measured: worst_held_out.map_or_else(
                || "not measured".to_owned(),
                |c| format!("{held_out_before:.4} → worst {c:.4}"),
            ),
            met: worst_held_out.map(|c| held_out_before - c <= HeldOutCheck::TOLERATED_DROP),
        },
    ];
    let svg = k_shot_svg(
        &splits,
        &contrast_splits,
        base.name,
        contrast.name,
        &format!(
            "adapting the sim-trained model with k real recordings ({})",
            settings.weights
        ),
    )?;
    Ok(KShotSection {
        markdown: md,
        svg,
        targets,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn timestamps_are_rfc3339_utc() {
        use super::rfc3339_utc;
        assert_eq!(rfc3339_utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(rfc3339_utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(rfc3339_utc(1_797_537_923), "2026-12-17T20:05:23Z");
    }

    use super::*;

    #[test]
    fn choices_are_all_combinations_or_an_even_sample() {
        assert_eq!(choices(3, 2, 10), vec![vec![0, 1], vec![0, 2], vec![1, 2]]);
        assert_eq!(choices(4, 0, 10), vec![Vec::<usize>::new()]);
        assert_eq!(choices(10, 1, 10).len(), 10);
        let sample = choices(10, 3, 10);
        assert_eq!(sample.len(), 10);
        assert_eq!(sample[0], vec![0, 1, 2]);
        assert!(sample.windows(2).all(|pair| pair[0] < pair[1]));
        assert!(choices(2, 3, 10).is_empty());
    }
}
