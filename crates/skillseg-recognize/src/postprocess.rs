//! Final clean-up of a segmentation (§2.4.3): merge equal neighbours and fold segments shorter
//! than the minimum skill length into their neighbours. Gripper skills are never changed, and
//! a caller may keep other short runs too (see [`fold_short_runs`]).

use skillseg_core::LabelRun;
use std::ops::Range;

/// Joins neighbouring runs that carry the same label.
pub fn merge_equal_neighbours(runs: &mut Vec<LabelRun>) {
    let mut merged: Vec<LabelRun> = Vec::with_capacity(runs.len());
    for run in runs.drain(..) {
        match merged.last_mut() {
            Some(last) if last.label == run.label && last.range.end == run.range.start => {
                last.range.end = run.range.end;
            }
            _ => merged.push(run),
        }
    }
    *runs = merged;
}

/// Folds every non-gripper run shorter than `min_duration` seconds into its neighbours, as the
/// paper does: the run is split in the middle, its first half joins the run before and its
/// second half the run after. A gripper neighbour takes nothing (gripper skills are exact), so
/// the other neighbour takes the whole run; a run with no mergeable neighbour stays.
///
/// `duration` gives the length in seconds of a range of samples; a run for which `keep` is true
/// is never folded, though it takes its share of a folded neighbour. The shortest offending run
/// is folded first, so the outcome does not depend on the order of the runs.
pub fn fold_short_runs(
    runs: &mut Vec<LabelRun>,
    min_duration: f64,
    duration: &dyn Fn(Range<usize>) -> f64,
    keep: &dyn Fn(&LabelRun) -> bool,
) {
    merge_equal_neighbours(runs);
    loop {
        let foldable = |i: usize| {
            let mergeable = |j: Option<usize>| j.is_some_and(|j| !runs[j].label.is_gripper());
            !runs[i].label.is_gripper()
                && !keep(&runs[i])
                && duration(runs[i].range.clone()) < min_duration
                && (mergeable(i.checked_sub(1))
                    || mergeable(Some(i + 1).filter(|&j| j < runs.len())))
        };
        let Some(shortest) = (0..runs.len()).filter(|&i| foldable(i)).min_by(|&a, &b| {
            duration(runs[a].range.clone())
                .total_cmp(&duration(runs[b].range.clone()))
                .then(a.cmp(&b))
        }) else {
            break;
        };
        let left = shortest
            .checked_sub(1)
            .filter(|&j| !runs[j].label.is_gripper());
        let right = Some(shortest + 1).filter(|&j| j < runs.len() && !runs[j].label.is_gripper());
        let range = runs[shortest].range.clone();
        let middle = match (left, right) {
            (Some(_), Some(_)) => range.start + range.len() / 2,
            (Some(_), None) => range.end,
            _ => range.start,
        };
        if let Some(left) = left {
            runs[left].range.end = middle;
        }
        if let Some(right) = right {
            runs[right].range.start = middle;
        }
        runs.remove(shortest);
        merge_equal_neighbours(runs);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::runs;
    use skillseg_core::Skill::*;

    fn at_50_hz(range: Range<usize>) -> f64 {
        range.len() as f64 / 50.0
    }

    #[test]
    fn short_run_is_split_in_the_middle_into_its_neighbours() {
        let mut segmentation = runs(&[(Move, 0, 50), (Slide, 50, 60), (Press, 60, 120)]);
        fold_short_runs(&mut segmentation, 0.4, &at_50_hz, &|_| false);
        assert_eq!(segmentation, runs(&[(Move, 0, 55), (Press, 55, 120)]));
    }

    #[test]
    fn gripper_skills_keep_their_lines_and_equal_neighbours_merge() {
        let mut segmentation = runs(&[
            (Move, 0, 50),
            (Press, 50, 55),
            (Move, 55, 100),
            (Pick, 100, 104),
            (User, 104, 110),
            (Move, 110, 200),
        ]);
        fold_short_runs(&mut segmentation, 0.4, &at_50_hz, &|_| false);
        assert_eq!(
            segmentation,
            runs(&[(Move, 0, 100), (Pick, 100, 104), (Move, 104, 200)])
        );
    }

    #[test]
    fn a_run_between_two_gripper_skills_stays() {
        let mut segmentation = runs(&[(Pick, 0, 30), (Move, 30, 35), (Place, 35, 60)]);
        let before = segmentation.clone();
        fold_short_runs(&mut segmentation, 0.4, &at_50_hz, &|_| false);
        assert_eq!(segmentation, before);
    }

    #[test]
    fn a_kept_run_stays_however_short_and_takes_its_share_of_a_folded_neighbour() {
        let mut segmentation = runs(&[
            (Move, 0, 50),
            (User, 50, 53),
            (Move, 53, 60),
            (Press, 60, 120),
        ]);
        let touch = |run: &LabelRun| run.label == User;
        fold_short_runs(&mut segmentation, 0.4, &at_50_hz, &touch);
        assert_eq!(
            segmentation,
            runs(&[(Move, 0, 50), (User, 50, 56), (Press, 56, 120)])
        );
    }
}
