//! The segments pool of the paper (§2.4.1): candidate segments built from the segmentation
//! lines of the symbolic and the data-driven recognisers.
//!
//! Gripper skills are fixed segmentation points (§2.5): no candidate crosses one (rule 3), so
//! the pool is built independently for each *region* between gripper skills. This is also what
//! makes the online recogniser's final result equal the offline one.

use skillseg_core::LabelRun;
use std::collections::BTreeSet;
use std::ops::Range;

/// Where a candidate came from; kept for explanations and for tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Origin {
    /// A segment of the symbolic recogniser (`move` or abstract `contact`).
    Symbolic,
    /// A segment of the sliding-window classifier.
    DataDriven,
    /// Rule 1: one part of a segment cut by a line of the other source.
    Split,
    /// Rule 2: consecutive segments of one source joined.
    Concatenated,
    /// A piece between two neighbouring lines of either source, so the region can always be
    /// covered exactly.
    Atomic,
}

/// A candidate segment: a half-open range of sample indices.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Candidate {
    /// Samples covered by the candidate.
    pub range: Range<usize>,
    /// The first rule that produced this range.
    pub origin: Origin,
}

/// How the pool is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PoolParams {
    /// Longest run of consecutive same-source segments joined into one candidate (rule 2).
    /// The paper joins pairs: 2. Larger values let long composite skills such as a
    /// peg-in-hole made of several window predictions be seen whole.
    pub max_concatenated: usize,
}

impl Default for PoolParams {
    fn default() -> Self {
        PoolParams {
            max_concatenated: 2,
        }
    }
}

/// Clips a segmentation to a region and returns its runs inside it, in order.
fn runs_in(runs: &[LabelRun], region: &Range<usize>) -> Vec<Range<usize>> {
    runs.iter()
        .filter_map(|run| {
            let start = run.range.start.max(region.start);
            let end = run.range.end.min(region.end);
            (start < end).then_some(start..end)
        })
        .collect()
}

/// Builds the candidates of one region (a range of samples free of gripper skills) from the
/// runs of the symbolic recogniser (only its non-gripper runs matter here) and of the window
/// classifier. Runs are clipped to the region. The result is free of duplicates, ordered by
/// start then end, and always contains a tiling of the region by atomic pieces.
pub fn build_region_pool(
    region: Range<usize>,
    symbolic: &[LabelRun],
    data_driven: &[LabelRun],
    params: &PoolParams,
) -> Vec<Candidate> {
    if region.is_empty() {
        return Vec::new();
    }
    let symbolic = runs_in(symbolic, &region);
    let data_driven = runs_in(data_driven, &region);
    let mut found: std::collections::BTreeMap<(usize, usize), Origin> = Default::default();
    let mut add = |range: Range<usize>, origin: Origin| {
        if !range.is_empty() {
            found.entry((range.start, range.end)).or_insert(origin);
        }
    };

    for (own, other, origin) in [
        (&symbolic, &data_driven, Origin::Symbolic),
        (&data_driven, &symbolic, Origin::DataDriven),
    ] {
        for segment in own.iter() {
            add(segment.clone(), origin);
            // Rule 1: a line of the other source strictly inside the segment splits it.
            for line in other
                .iter()
                .map(|r| r.start)
                .filter(|&line| line > segment.start && line < segment.end)
            {
                add(segment.start..line, Origin::Split);
                add(line..segment.end, Origin::Split);
            }
        }
        // Rule 2: consecutive segments of the same source, joined.
        for first in 0..own.len() {
            for last in first + 1..own.len().min(first + params.max_concatenated) {
                add(own[first].start..own[last].end, Origin::Concatenated);
            }
        }
    }

    let lines: BTreeSet<usize> = symbolic
        .iter()
        .chain(data_driven.iter())
        .flat_map(|r| [r.start, r.end])
        .chain([region.start, region.end])
        .collect();
    let lines: Vec<usize> = lines.into_iter().collect();
    for pair in lines.windows(2) {
        add(pair[0]..pair[1], Origin::Atomic);
    }

    found
        .into_iter()
        .map(|((start, end), origin)| Candidate {
            range: start..end,
            origin,
        })
        .collect()
}

/// The regions between gripper skills: maximal ranges of `0..len` not covered by a gripper run.
pub fn free_regions(symbolic: &[LabelRun], len: usize) -> Vec<Range<usize>> {
    let mut regions = Vec::new();
    let mut cursor = 0;
    for run in symbolic.iter().filter(|run| run.label.is_gripper()) {
        if run.range.start > cursor {
            regions.push(cursor..run.range.start);
        }
        cursor = cursor.max(run.range.end);
    }
    if cursor < len {
        regions.push(cursor..len);
    }
    regions
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::runs;
    use skillseg_core::Skill::*;

    fn ranges(pool: &[Candidate]) -> Vec<(usize, usize)> {
        pool.iter().map(|c| (c.range.start, c.range.end)).collect()
    }

    #[test]
    fn rule_one_splits_a_segment_at_a_line_of_the_other_source() {
        // Symbolic: move 0..10, contact 10..30. Window: move 0..12, press 12..20, slide 20..30.
        let symbolic = runs(&[(Move, 0, 10), (Contact, 10, 30)]);
        let window = runs(&[(Move, 0, 12), (Press, 12, 20), (Slide, 20, 30)]);
        let pool = build_region_pool(0..30, &symbolic, &window, &PoolParams::default());
        let got = ranges(&pool);
        // The contact 10..30 is cut by the window lines at 12 and 20.
        for expected in [(10, 12), (12, 30), (10, 20), (20, 30)] {
            assert!(got.contains(&expected), "{expected:?} missing from {got:?}");
        }
        // The window's move 0..12 is cut by the symbolic line at 10.
        assert!(got.contains(&(0, 10)) && got.contains(&(10, 12)));
    }

    #[test]
    fn rule_two_joins_consecutive_segments_of_one_source() {
        let window = runs(&[(Press, 0, 5), (Slide, 5, 9), (Contour, 9, 14)]);
        let pairs = build_region_pool(0..14, &[], &window, &PoolParams::default());
        assert!(ranges(&pairs).contains(&(0, 9)));
        assert!(ranges(&pairs).contains(&(5, 14)));
        assert!(!ranges(&pairs).contains(&(0, 14)), "paper joins pairs only");
        let triples = build_region_pool(
            0..14,
            &[],
            &window,
            &PoolParams {
                max_concatenated: 3,
            },
        );
        assert!(ranges(&triples).contains(&(0, 14)));
    }

    #[test]
    fn atomic_pieces_tile_the_region_and_runs_are_clipped_to_it() {
        let symbolic = runs(&[(Move, 0, 8), (Contact, 8, 20)]);
        let window = runs(&[(Move, 0, 6), (Press, 6, 20)]);
        let pool = build_region_pool(4..16, &symbolic, &window, &PoolParams::default());
        // Lines at 6 and 8 (region edges 4 and 16): the pieces between them are candidates,
        // whichever rule produced them first.
        for piece in [(4, 6), (6, 8), (8, 16)] {
            assert!(ranges(&pool).contains(&piece), "{piece:?} missing");
        }
        assert!(pool.iter().all(|c| c.range.start >= 4 && c.range.end <= 16));
        let mut sorted = ranges(&pool);
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), pool.len(), "no duplicates");
    }

    #[test]
    fn gripper_skills_cut_the_demonstration_into_regions() {
        let symbolic = runs(&[
            (Move, 0, 10),
            (Pick, 10, 30),
            (Move, 30, 40),
            (Place, 40, 50),
        ]);
        assert_eq!(free_regions(&symbolic, 50), vec![0..10, 30..40]);
        assert_eq!(free_regions(&symbolic, 60), vec![0..10, 30..40, 50..60]);
        assert_eq!(free_regions(&[], 5), vec![0..5]);
    }
}
