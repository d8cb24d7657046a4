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
    /// The symbolic recogniser's contact level at each sample (units of the thresholds).
    pub contact_levels: &'a [f32],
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
        let features = self.features(range);
        self.scores_of(&features, out);
    }
}

impl ClassifierScorer<'_> {
    fn features(&self, range: Range<usize>) -> [f64; FEATURE_COUNT] {
        let mut features = [0.0; FEATURE_COUNT];
        segment_features(self.stretch.slice(range), &mut features);
        features
    }

    fn scores_of(&mut self, features: &[f64; FEATURE_COUNT], out: &mut [f64; CLASSES]) {
        let floor = match self.kind {
            ScoreKind::Decision => -1.0,
            ScoreKind::Probability => 0.0,
        };
        if self
            .classifier
            .scores(self.workspace, features, self.kind, out)
            .is_err()
        {
            out.fill(floor);
        }
        // A non-finite feature gives NaN scores: no evidence for any class.
        for score in out.iter_mut().filter(|s| !s.is_finite()) {
            *score = floor;
        }
    }

    /// The best `count` labels of a range with their scores, best first, and how far its
    /// features lie from the training data (see [`SkillClassifier::novelty`]; `None` if the
    /// classifier has no novelty measure), from one computation of the features.
    pub fn assess(&mut self, range: Range<usize>, count: usize) -> (Vec<LabelScore>, Option<f64>) {
        let features = self.features(range);
        let mut scores = [0.0; CLASSES];
        self.scores_of(&features, &mut scores);
        let mut ranked: Vec<LabelScore> = Skill::CLASSIFIED
            .iter()
            .zip(scores)
            .map(|(&label, score)| LabelScore { label, score })
            .collect();
        ranked.sort_by(|a, b| b.score.total_cmp(&a.score));
        ranked.truncate(count);
        let novelty = self.classifier.novelty(self.workspace, &features);
        (ranked, novelty)
    }
}

/// Seconds of symbolic contact, weighed by its strength, and of quiet free motion, in any
/// range of a region, from prefix sums. A contact sample counts its contact level (the wrench's
/// deviation in units of the threshold) clamped to `1..=max_strength`. A free sample counts as
/// quiet in full while its contact level is below `quiet_level` (the onset band), not at all
/// from the contact threshold (level 1) on, and in proportion between. A contact that a `place`
/// ends counts as neither: the wrench cannot tell an object set down before its release (free
/// motion) from a press onto it (paper §4.2.2), so there the classifier decides alone.
struct SymbolicEvidence {
    start: usize,
    /// Cumulative `[strength-weighted contact, quiet free, contact]` seconds (the last
    /// unweighted, a contact a `place` ends included).
    cumulative: Vec<[f64; 3]>,
    /// Whether each sample of the region is in symbolic contact.
    in_contact: Vec<bool>,
}

impl SymbolicEvidence {
    fn new(
        stretch: Stretch<'_>,
        region: Range<usize>,
        symbolic: &[LabelRun],
        quiet_level: f64,
        max_strength: f64,
    ) -> Self {
        let mut in_contact = vec![false; region.len()];
        let mut released = vec![false; region.len()];
        let ended_by_place = |run: &LabelRun| {
            symbolic
                .iter()
                .any(|next| next.label == Skill::Place && next.range.start == run.range.end)
        };
        for run in symbolic.iter().filter(|run| run.label == Skill::Contact) {
            let start = run.range.start.max(region.start);
            let end = run.range.end.min(region.end);
            if start < end {
                let samples = start - region.start..end - region.start;
                in_contact[samples.clone()].fill(true);
                if ended_by_place(run) {
                    released[samples].fill(true);
                }
            }
        }
        let mut cumulative = Vec::with_capacity(region.len() + 1);
        let mut total = [0.0; 3];
        cumulative.push(total);
        for (offset, (&contact, &released)) in in_contact.iter().zip(&released).enumerate() {
            let index = region.start + offset;
            let step = stretch.time(index + 1) - stretch.time(index);
            let level = f64::from(stretch.contact_levels[index - stretch.base]);
            if contact {
                total[2] += step;
                if !released {
                    total[0] += step * level.clamp(1.0, max_strength);
                }
            } else {
                total[1] += step * ((1.0 - level) / (1.0 - quiet_level)).clamp(0.0, 1.0);
            }
            cumulative.push(total);
        }
        SymbolicEvidence {
            start: region.start,
            cumulative,
            in_contact,
        }
    }

    /// Whether the samples on both sides of `boundary` are in one unbroken symbolic contact;
    /// the region's own ends never are.
    fn inside_contact(&self, boundary: usize) -> bool {
        let offset = boundary - self.start;
        offset > 0
            && offset < self.in_contact.len()
            && self.in_contact[offset - 1]
            && self.in_contact[offset]
    }

    /// Seconds of `[strength-weighted contact, quiet free motion]` in `range`.
    fn seconds(&self, range: Range<usize>) -> [f64; 2] {
        let [weighted, quiet, _] = self.difference(range);
        [weighted, quiet]
    }

    /// Seconds of symbolic contact in `range`, unweighted.
    fn contact_seconds(&self, range: Range<usize>) -> f64 {
        self.difference(range)[2]
    }

    fn difference(&self, range: Range<usize>) -> [f64; 3] {
        let (end, start) = (
            self.cumulative[range.end - self.start],
            self.cumulative[range.start - self.start],
        );
        std::array::from_fn(|k| end[k] - start[k])
    }
}

/// What a boundary between segments labelled `from` and `to` costs the exact search: nothing
/// unless both are contact skills and the boundary lies `inside` one unbroken symbolic
/// contact; there, `change` if the skill changes without a release of contact, and `split` if
/// it does not (the output would join the two pieces into one segment anyway).
fn contact_boundary_cost(from: Skill, to: Skill, inside: bool, change: f64, split: f64) -> f64 {
    let both_contact = from != Skill::Move && to != Skill::Move;
    if !both_contact || !inside {
        0.0
    } else if from != to {
        change
    } else {
        split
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
    let (disagreement, contact_change, contact_split, keep_touches, max_strength) = match mode {
        SearchMode::Exact {
            symbolic_disagreement,
            contact_change_penalty,
            contact_split_penalty,
            keep_witnessed_touches,
            max_contact_strength,
            ..
        } => (
            symbolic_disagreement,
            contact_change_penalty,
            contact_split_penalty,
            keep_witnessed_touches,
            max_contact_strength,
        ),
        SearchMode::Paper => (0.0, 0.0, 0.0, false, 1.0),
    };
    let evidence = SymbolicEvidence::new(
        stretch,
        region.clone(),
        symbolic,
        model.params.symbolic.onset_level,
        max_strength,
    );
    // Free motion counts against a contact skill as far as the wrench sat at its baseline: a
    // wrench between the onset band and the threshold may be a light contact.
    let log_prior = |range: Range<usize>| {
        let [contact, quiet_free] = evidence.seconds(range);
        std::array::from_fn(|k| {
            let against = if Skill::CLASSIFIED[k] == Skill::Move {
                contact
            } else {
                quiet_free
            };
            -disagreement * against
        })
    };
    let transition = |from: Skill, to: Skill, boundary: usize| {
        let inside = evidence.inside_contact(boundary);
        contact_boundary_cost(from, to, inside, contact_change, contact_split)
    };
    let scored = score_candidates(&pool, &mut scorer, &value, &duration, &log_prior);
    let chosen = match mode {
        SearchMode::Paper => GreedySearch.select(region.clone(), &scored),
        SearchMode::Exact { .. } => {
            ExactSearch.select_with_transitions(region.clone(), &scored, &transition)
        }
    };
    let mut runs: Vec<LabelRun> = chosen
        .into_iter()
        .map(|index| LabelRun {
            label: scored[index].label,
            range: scored[index].range.clone(),
        })
        .collect();
    let witnessed_touch = |run: &LabelRun| {
        keep_touches
            && run.label == Skill::User
            && 2.0 * evidence.contact_seconds(run.range.clone()) >= duration(run.range.clone())
    };
    fold_short_runs(
        &mut runs,
        model.params.min_skill_s,
        &duration,
        &witnessed_touch,
    );
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::runs;
    use skillseg_core::nalgebra::Vector3;

    fn derived_at(time: f64) -> DerivedSample {
        DerivedSample {
            time,
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            force_base: Vector3::zeros(),
            torque_base: Vector3::zeros(),
            speed: 0.0,
            angular_speed: 0.0,
            force_norm: 0.0,
            torque_norm: 0.0,
            translation_power: 0.0,
            rotation_power: 0.0,
            on_grid: true,
        }
    }

    /// `count` samples 0.1 s apart from time 0.
    fn tenths(count: usize) -> Vec<DerivedSample> {
        (0..count).map(|k| derived_at(k as f64 * 0.1)).collect()
    }

    /// The evidence over samples 0.1 s apart from index `base`, one per level, onset band 0.2.
    fn evidence_over_tenths(
        base: usize,
        levels: &[f32],
        symbolic: &[LabelRun],
        max_strength: f64,
    ) -> SymbolicEvidence {
        let derived = tenths(levels.len());
        let stretch = Stretch {
            base,
            derived: &derived,
            contact_levels: levels,
            end_time: levels.len() as f64 * 0.1,
        };
        SymbolicEvidence::new(
            stretch,
            base..base + levels.len(),
            symbolic,
            0.2,
            max_strength,
        )
    }

    #[test]
    fn free_motion_counts_as_quiet_by_how_close_the_wrench_is_to_its_baseline() {
        // Ten samples 0.1 s apart from index 100: free at the baseline, free with a light
        // wrench (half-way to the threshold from the 0.2 band), free past the threshold (not
        // yet confirmed), then a symbolic contact.
        let levels = [0.0, 0.1, 0.6, 0.6, 1.3, 1.3, 2.0, 2.0, 2.0, 2.0];
        let symbolic = runs(&[(Skill::Move, 100, 106), (Skill::Contact, 106, 110)]);
        let evidence = evidence_over_tenths(100, &levels, &symbolic, 1.0);
        let close =
            |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6;
        assert!(close(evidence.seconds(100..102), [0.0, 0.2]));
        assert!(close(evidence.seconds(102..104), [0.0, 0.1]));
        assert!(close(evidence.seconds(104..106), [0.0, 0.0]));
        assert!(close(evidence.seconds(106..110), [0.4, 0.0]));
        assert!(close(evidence.seconds(100..110), [0.4, 0.3]));
    }

    #[test]
    fn contact_weighs_by_its_strength_up_to_the_cap_and_touches_by_their_time() {
        // Ten samples 0.1 s apart: free, then contact at 0.9, 2 and 6 thresholds.
        let levels = [0.0, 0.0, 0.0, 0.0, 0.9, 0.9, 2.0, 2.0, 6.0, 6.0];
        let symbolic = runs(&[(Skill::Move, 0, 4), (Skill::Contact, 4, 10)]);
        let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
        let capped = evidence_over_tenths(0, &levels, &symbolic, 4.0);
        // Never below one threshold's worth, 2 as it is, 6 capped at 4.
        assert!(near(capped.seconds(4..6)[0], 0.2));
        assert!(near(capped.seconds(6..8)[0], 0.4));
        assert!(near(capped.seconds(8..10)[0], 0.8));
        assert!(near(capped.contact_seconds(0..10), 0.6));
        let alike = evidence_over_tenths(0, &levels, &symbolic, 1.0);
        assert!(near(alike.seconds(4..10)[0], 0.6));
    }

    #[test]
    fn inside_a_contact_a_split_costs_like_a_change_so_the_whole_is_judged_as_a_whole() {
        use crate::search::{ExactSearch, ScoredCandidate};
        use Skill::{Move, PegInHole, Slide};
        let cost = |from, to, inside| contact_boundary_cost(from, to, inside, 50.0, 40.0);
        assert_eq!(cost(Slide, PegInHole, true), 50.0);
        assert_eq!(cost(Slide, Slide, true), 40.0);
        assert_eq!(
            cost(Slide, Slide, false),
            0.0,
            "a release of contact between them"
        );
        assert_eq!(cost(Move, Slide, true), 0.0);
        // Two halves that each look like a slide, a whole that looks like an insertion.
        let scored = |start, end, label, value| ScoredCandidate {
            range: start..end,
            label,
            value,
        };
        let pool = [
            scored(0, 10, PegInHole, -21.0),
            scored(0, 5, Slide, -1.0),
            scored(5, 10, Slide, -1.0),
        ];
        let free = ExactSearch.select_with_transitions(0..10, &pool, &|_, _, _| 0.0);
        assert_eq!(
            free,
            vec![1, 2],
            "the halves win, and the output joins them as a slide"
        );
        let judged =
            ExactSearch.select_with_transitions(0..10, &pool, &|from, to, _| cost(from, to, true));
        assert_eq!(judged, vec![0]);
    }

    #[test]
    fn a_contact_a_place_ends_is_no_evidence_against_free_motion() {
        // A contact, free motion, then a contact that runs into a place (the object set down
        // before its release) and one that runs into closing the empty fingers.
        let derived = tenths(16);
        let levels = [0.0; 16];
        let stretch = Stretch {
            base: 100,
            derived: &derived,
            contact_levels: &levels,
            end_time: 1.6,
        };
        let symbolic = runs(&[
            (Skill::Contact, 100, 103),
            (Skill::Move, 103, 105),
            (Skill::Contact, 105, 108),
            (Skill::Place, 108, 110),
            (Skill::Contact, 110, 113),
            (Skill::CloseGripper, 113, 116),
        ]);
        let released = SymbolicEvidence::new(stretch, 100..108, &symbolic, 0.2, 1.0);
        let contact = |evidence: &SymbolicEvidence, range| evidence.seconds(range)[0];
        assert!((contact(&released, 100..103) - 0.3).abs() < 1e-9);
        assert_eq!(released.seconds(105..108), [0.0, 0.0]);
        // Still one unbroken contact for the boundary costs.
        assert!(released.inside_contact(106));
        let closed = SymbolicEvidence::new(stretch, 110..113, &symbolic, 0.2, 1.0);
        assert!((contact(&closed, 110..113) - 0.3).abs() < 1e-9);
    }

    #[test]
    fn only_boundaries_within_one_unbroken_contact_are_inside_it() {
        let derived = tenths(12);
        let levels = [0.0; 12];
        let stretch = Stretch {
            base: 100,
            derived: &derived,
            contact_levels: &levels,
            end_time: 1.2,
        };
        let symbolic = runs(&[(Skill::Move, 100, 103), (Skill::Contact, 103, 112)]);
        let evidence = SymbolicEvidence::new(stretch, 100..112, &symbolic, 0.2, 1.0);
        // In free motion, at the onset and at the region's ends: not inside.
        assert!(!evidence.inside_contact(100));
        assert!(!evidence.inside_contact(102));
        assert!(!evidence.inside_contact(103));
        assert!(!evidence.inside_contact(112));
        assert!(evidence.inside_contact(104));
        assert!(evidence.inside_contact(111));
    }
}
