//! How segments are searched: choosing candidates of the pool that tile a region.
//!
//! A search knows nothing of how a candidate was scored; it sees a label and a scalar value
//! per candidate ([`ScoredCandidate`]). Scoring lives in [`crate::scoring`].

use skillseg_core::Skill;
use std::ops::Range;

/// A pool candidate with the label its scorer chose and the value a search maximises.
#[derive(Clone, Debug, PartialEq)]
pub struct ScoredCandidate {
    /// Samples covered.
    pub range: Range<usize>,
    /// The best label for the candidate.
    pub label: Skill,
    /// How good the candidate is; larger is better. Its meaning depends on the scoring.
    pub value: f64,
}

/// Picks candidates that cover a region exactly once.
pub trait Search {
    /// Returns indices into `candidates` of the chosen ones, ordered by start, tiling `region`.
    ///
    /// `candidates` must contain a tiling of `region` (the pool's atomic pieces guarantee it).
    fn select(&self, region: Range<usize>, candidates: &[ScoredCandidate]) -> Vec<usize>;
}

/// The paper's greedy search (§2.4.2): take the candidate with the highest value, drop every
/// candidate overlapping it, repeat until the region is covered.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GreedySearch;

/// Exact search: the tiling whose summed value is largest (dynamic programming over the
/// candidates' boundaries). Needs additive values, such as duration-weighted log-probabilities.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExactSearch;

/// Orders candidates best first; ties go to the longer, then the earlier one, so the result is
/// deterministic whatever order the pool lists them in.
fn greedy_order(candidates: &[ScoredCandidate]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by(|&a, &b| {
        let (ca, cb) = (&candidates[a], &candidates[b]);
        cb.value
            .total_cmp(&ca.value)
            .then_with(|| cb.range.len().cmp(&ca.range.len()))
            .then_with(|| ca.range.start.cmp(&cb.range.start))
    });
    order
}

impl Search for GreedySearch {
    fn select(&self, region: Range<usize>, candidates: &[ScoredCandidate]) -> Vec<usize> {
        // Chosen intervals keyed by start; an interval overlaps a chosen one iff the chosen
        // interval starting last before its end ends after its start.
        let mut chosen: std::collections::BTreeMap<usize, (usize, usize)> = Default::default();
        let mut covered = 0;
        for index in greedy_order(candidates) {
            let range = &candidates[index].range;
            if range.start < region.start || range.end > region.end || range.is_empty() {
                continue;
            }
            let overlaps = chosen
                .range(..range.end)
                .next_back()
                .is_some_and(|(_, &(end, _))| end > range.start);
            if overlaps {
                continue;
            }
            chosen.insert(range.start, (range.end, index));
            covered += range.len();
            if covered == region.len() {
                break;
            }
        }
        chosen.into_values().map(|(_, index)| index).collect()
    }
}

impl Search for ExactSearch {
    fn select(&self, region: Range<usize>, candidates: &[ScoredCandidate]) -> Vec<usize> {
        self.select_with_transitions(region, candidates, &|_, _, _| 0.0)
    }
}

/// One way of tiling `region.start..position` whose last candidate has a given label.
#[derive(Clone, Copy)]
struct Tiling {
    /// Label of the last candidate; `None` for the empty tiling at the region's start.
    last: Option<Skill>,
    total: f64,
    /// The last candidate and the label of the one before it.
    step: Option<(usize, Option<Skill>)>,
}

impl ExactSearch {
    /// The tiling whose summed value, less `transition(from, to, boundary)` for each pair of
    /// neighbours (labels `from` then `to`, meeting at sample `boundary`), is largest. With a
    /// cost of 0 this is [`Search::select`]; a cost makes the best tiling depend on which
    /// labels meet where (dynamic programming over boundary and last label).
    pub fn select_with_transitions(
        &self,
        region: Range<usize>,
        candidates: &[ScoredCandidate],
        transition: &dyn Fn(Skill, Skill, usize) -> f64,
    ) -> Vec<usize> {
        let mut order: Vec<usize> = (0..candidates.len())
            .filter(|&i| {
                let r = &candidates[i].range;
                r.start >= region.start && r.end <= region.end && !r.is_empty()
            })
            .collect();
        order.sort_by_key(|&i| (candidates[i].range.end, candidates[i].range.start));
        // best[p]: per label of the last candidate, the best tiling of region.start..p.
        let mut best: std::collections::HashMap<usize, Vec<Tiling>> = Default::default();
        best.insert(
            region.start,
            vec![Tiling {
                last: None,
                total: 0.0,
                step: None,
            }],
        );
        for &index in &order {
            let candidate = &candidates[index];
            let Some(before) = best.get(&candidate.range.start) else {
                continue;
            };
            let Some((total, previous)) = before
                .iter()
                .map(|tiling| {
                    let cost = tiling.last.map_or(0.0, |from| {
                        transition(from, candidate.label, candidate.range.start)
                    });
                    (tiling.total + candidate.value - cost, tiling.last)
                })
                .max_by(|a, b| a.0.total_cmp(&b.0))
            else {
                continue;
            };
            let at_end = best.entry(candidate.range.end).or_default();
            let step = Some((index, previous));
            match at_end.iter_mut().find(|t| t.last == Some(candidate.label)) {
                Some(tiling) if total > tiling.total => {
                    tiling.total = total;
                    tiling.step = step;
                }
                Some(_) => {}
                None => at_end.push(Tiling {
                    last: Some(candidate.label),
                    total,
                    step,
                }),
            }
        }
        let mut selected = Vec::new();
        let mut position = region.end;
        let mut label = best.get(&position).and_then(|tilings| {
            tilings
                .iter()
                .max_by(|a, b| a.total.total_cmp(&b.total))
                .and_then(|t| t.last)
        });
        while position > region.start {
            let Some((index, previous)) = best
                .get(&position)
                .and_then(|tilings| tilings.iter().find(|t| t.last == label))
                .and_then(|t| t.step)
            else {
                // No tiling reaches here: the pool broke its contract. Return what we have
                // rather than loop; the caller's coverage check reports it.
                break;
            };
            selected.push(index);
            position = candidates[index].range.start;
            label = previous;
        }
        selected.reverse();
        selected
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Skill::*;

    fn candidate(start: usize, end: usize, label: Skill, value: f64) -> ScoredCandidate {
        ScoredCandidate {
            range: start..end,
            label,
            value,
        }
    }

    fn chosen(
        search: &dyn Search,
        region: Range<usize>,
        pool: &[ScoredCandidate],
    ) -> Vec<(usize, usize, Skill)> {
        search
            .select(region, pool)
            .into_iter()
            .map(|i| (pool[i].range.start, pool[i].range.end, pool[i].label))
            .collect()
    }

    #[test]
    fn greedy_takes_the_best_and_drops_overlaps() {
        let pool = [
            candidate(0, 10, PegInHole, 2.0),
            candidate(0, 4, Slide, 3.0),
            candidate(4, 10, Press, 1.0),
        ];
        // The short, high-scoring piece wins: the paper's weak spot.
        assert_eq!(
            chosen(&GreedySearch, 0..10, &pool),
            vec![(0, 4, Slide), (4, 10, Press)]
        );
    }

    #[test]
    fn exact_search_maximises_the_summed_value() {
        let pool = [
            candidate(0, 10, PegInHole, -1.0),
            candidate(0, 4, Slide, -0.2),
            candidate(4, 10, Press, -3.0),
        ];
        assert_eq!(chosen(&ExactSearch, 0..10, &pool), vec![(0, 10, PegInHole)]);
        let pool = [
            candidate(0, 10, PegInHole, -5.0),
            candidate(0, 4, Slide, -0.2),
            candidate(4, 10, Press, -3.0),
        ];
        assert_eq!(
            chosen(&ExactSearch, 0..10, &pool),
            vec![(0, 4, Slide), (4, 10, Press)]
        );
    }

    #[test]
    fn a_transition_cost_keeps_one_label_unless_the_evidence_pays_for_the_change() {
        let pool = [
            candidate(0, 10, PegInHole, -4.0),
            candidate(0, 4, Slide, -0.2),
            candidate(4, 10, PegInHole, -0.5),
            candidate(0, 4, Move, -1.0),
        ];
        let free = ExactSearch.select_with_transitions(0..10, &pool, &|_, _, _| 0.0);
        assert_eq!(free, vec![1, 2], "without a cost: slide then peg_in_hole");
        // Slide to peg_in_hole at sample 4 costs 5: the single peg_in_hole (-4) beats the
        // split (-0.7 - 5), and the move then peg_in_hole (-1.5, free) beats both.
        let contact_change = |from: Skill, to: Skill, _| {
            if from != Move && to != Move && from != to {
                5.0
            } else {
                0.0
            }
        };
        let costly = ExactSearch.select_with_transitions(0..10, &pool, &contact_change);
        assert_eq!(costly, vec![3, 2]);
        let without_move = &pool[..3];
        let costly = ExactSearch.select_with_transitions(0..10, without_move, &contact_change);
        assert_eq!(costly, vec![0]);
    }

    #[test]
    fn both_searches_tile_the_region_whatever_the_order() {
        let mut pool = vec![
            candidate(2, 6, Move, 0.5),
            candidate(0, 2, Move, 0.1),
            candidate(2, 4, Press, 0.3),
            candidate(4, 6, Press, 0.3),
            candidate(6, 9, Move, 0.2),
            candidate(0, 9, User, 0.05),
        ];
        for search in [&GreedySearch as &dyn Search, &ExactSearch] {
            for _ in 0..3 {
                let picked = chosen(search, 0..9, &pool);
                let mut cursor = 0;
                for (start, end, _) in &picked {
                    assert_eq!(*start, cursor);
                    cursor = *end;
                }
                assert_eq!(cursor, 9);
                pool.rotate_left(1);
            }
        }
    }
}
