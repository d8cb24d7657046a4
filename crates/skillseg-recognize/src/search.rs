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
        let mut order: Vec<usize> = (0..candidates.len())
            .filter(|&i| {
                let r = &candidates[i].range;
                r.start >= region.start && r.end <= region.end && !r.is_empty()
            })
            .collect();
        order.sort_by_key(|&i| (candidates[i].range.end, candidates[i].range.start));
        // best[p]: the largest total value of a tiling of region.start..p, with the index of
        // its last candidate. Keyed by boundary position.
        let mut best: std::collections::HashMap<usize, (f64, Option<usize>)> = Default::default();
        best.insert(region.start, (0.0, None));
        for &index in &order {
            let candidate = &candidates[index];
            let Some(&(before, _)) = best.get(&candidate.range.start) else {
                continue;
            };
            let total = before + candidate.value;
            let entry = best
                .entry(candidate.range.end)
                .or_insert((f64::NEG_INFINITY, None));
            if total > entry.0 {
                *entry = (total, Some(index));
            }
        }
        let mut selected = Vec::new();
        let mut position = region.end;
        while position > region.start {
            let Some(&(_, Some(index))) = best.get(&position) else {
                // No tiling reaches here: the pool broke its contract. Return what we have
                // rather than loop; the caller's coverage check reports it.
                break;
            };
            selected.push(index);
            position = candidates[index].range.start;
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
