//! Combined recognition of one region between gripper skills (§2.4, steps 2-4 of Fig. 3),
//! shared by the offline and the online recogniser so that they cannot disagree.

use crate::classifier::{ClassifierWorkspace, ScoreKind, SkillClassifier};
use crate::model::{RecognizerModel, SearchMode};
use crate::pool::build_region_pool;
use crate::postprocess::fold_short_runs;
use crate::scoring::{CLASSES, SegmentScorer, score_candidates};
use crate::search::{ExactSearch, GreedySearch, Search};
use crate::task::LabelScore;
use skillseg_core::{LabelRun, Skill};
use skillseg_features::{DerivedSample, FEATURE_COUNT, segment_features};
use std::ops::Range;

/// Derived samples of a stretch of a demonstration, addressed by absolute sample index.
#[derive(Clone, Copy)]
pub struct Stretch<'a> {
    /// Absolute index of `derived[0]`.
    pub base: usize,
    /// The derived samples.
    pub derived: &'a [DerivedSample],
    /// Time just after the last derived sample (the next sample's time, or the last time
    /// plus one step at the end of the data).
    pub end_time: f64,
}

impl Stretch<'_> {
    /// The samples of an absolute range.
    pub fn slice(&self, range: Range<usize>) -> &[DerivedSample] {
        &self.derived[range.start - self.base..range.end - self.base]
    }

    /// Time of an absolute sample index; one past the last is [`Stretch::end_time`].
    pub fn time(&self, index: usize) -> f64 {
        self.derived
            .get(index - self.base)
            .map_or(self.end_time, |sample| sample.time)
    }

    /// Length of an absolute range in seconds.
    pub fn duration(&self, range: Range<usize>) -> f64 {
        self.time(range.end) - self.time(range.start)
    }
}

/// Scores candidate segments with the segment classifier on their features.
pub struct ClassifierScorer<'a> {
    /// The classifier.
    pub classifier: &'a SkillClassifier,
    /// Its scratch memory.
    pub workspace: &'a mut ClassifierWorkspace,
    /// The samples the ranges refer to.
    pub stretch: Stretch<'a>,
    /// Decision values or probabilities.
    pub kind: ScoreKind,
}

impl SegmentScorer for ClassifierScorer<'_> {
    fn class_scores(&mut self, range: Range<usize>, out: &mut [f64; CLASSES]) {
        let mut features = [0.0; FEATURE_COUNT];
        segment_features(self.stretch.slice(range), &mut features);
        let floor = match self.kind {
            ScoreKind::Decision => -1.0,
            ScoreKind::Probability => 0.0,
        };
        if self
            .classifier
            .scores(self.workspace, &features, self.kind, out)
            .is_err()
        {
            out.fill(floor);
        }
        // A non-finite feature gives NaN scores: no evidence for any class.
        for score in out.iter_mut().filter(|s| !s.is_finite()) {
            *score = floor;
        }
    }
}

/// The best few labels of a range with their scores, best first.
pub fn top_scores(
    scorer: &mut ClassifierScorer<'_>,
    range: Range<usize>,
    count: usize,
) -> Vec<LabelScore> {
    let mut scores = [0.0; CLASSES];
    scorer.class_scores(range, &mut scores);
    let mut ranked: Vec<LabelScore> = Skill::CLASSIFIED
        .iter()
        .zip(scores)
        .map(|(&label, score)| LabelScore { label, score })
        .collect();
    ranked.sort_by(|a, b| b.score.total_cmp(&a.score));
    ranked.truncate(count);
    ranked
}

/// Seconds of symbolic contact in any range of a region, from prefix sums.
struct SymbolicContactTime {
    start: usize,
    cumulative: Vec<f64>,
}

impl SymbolicContactTime {
    fn new(stretch: Stretch<'_>, region: Range<usize>, symbolic: &[LabelRun]) -> Self {
        let mut in_contact = vec![false; region.len()];
        for run in symbolic.iter().filter(|run| run.label == Skill::Contact) {
            let start = run.range.start.max(region.start);
            let end = run.range.end.min(region.end);
            if start < end {
                in_contact[start - region.start..end - region.start].fill(true);
            }
        }
        let mut cumulative = Vec::with_capacity(region.len() + 1);
        let mut total = 0.0;
        cumulative.push(total);
        for (offset, contact) in in_contact.into_iter().enumerate() {
            if contact {
                let index = region.start + offset;
                total += stretch.time(index + 1) - stretch.time(index);
            }
            cumulative.push(total);
        }
        SymbolicContactTime {
            start: region.start,
            cumulative,
        }
    }

    fn seconds(&self, range: Range<usize>) -> f64 {
        self.cumulative[range.end - self.start] - self.cumulative[range.start - self.start]
    }
}

/// Recognises the classified skills of one region free of gripper skills from the symbolic
/// and window runs that cover it: builds the pool, scores it, searches it, and folds segments
/// shorter than the minimum length. The result tiles the region.
pub fn combine_region(
    model: &RecognizerModel,
    workspace: &mut ClassifierWorkspace,
    stretch: Stretch<'_>,
    region: Range<usize>,
    symbolic: &[LabelRun],
    window: &[LabelRun],
) -> Vec<LabelRun> {
    if region.is_empty() {
        return Vec::new();
    }
    let mode = model.params.mode;
    let pool = build_region_pool(region.clone(), symbolic, window, &mode.pool());
    let (kind, value) = mode.value();
    let duration = |range: Range<usize>| stretch.duration(range);
    let mut scorer = ClassifierScorer {
        classifier: &model.segment,
        workspace,
        stretch,
        kind,
    };
    let symbolic_contact = SymbolicContactTime::new(stretch, region.clone(), symbolic);
    let disagreement = match mode {
        SearchMode::Exact {
            symbolic_disagreement,
            ..
        } => symbolic_disagreement,
        SearchMode::Paper => 0.0,
    };
    let log_prior = |range: Range<usize>| {
        let contact = symbolic_contact.seconds(range.clone());
        let free = duration(range) - contact;
        std::array::from_fn(|k| {
            let against = if Skill::CLASSIFIED[k] == Skill::Move {
                contact
            } else {
                free
            };
            -disagreement * against
        })
    };
    let scored = score_candidates(&pool, &mut scorer, &value, &duration, &log_prior);
    let chosen = match mode {
        SearchMode::Paper => GreedySearch.select(region.clone(), &scored),
        SearchMode::Exact { .. } => ExactSearch.select(region.clone(), &scored),
    };
    let mut runs: Vec<LabelRun> = chosen
        .into_iter()
        .map(|index| LabelRun {
            label: scored[index].label,
            range: scored[index].range.clone(),
        })
        .collect();
    fold_short_runs(&mut runs, model.params.min_skill_s, &duration);
    runs
}
