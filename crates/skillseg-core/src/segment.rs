use crate::Skill;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// A labelled half-open time interval `[start, end)` in seconds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// The skill performed in this interval.
    pub label: Skill,
    /// Time of the first sample of the segment, seconds.
    pub start: f64,
    /// Time of the first sample after the segment, seconds (for the last segment of a
    /// demonstration: the last sample's time plus one nominal sample period).
    pub end: f64,
}

impl Segment {
    /// Length of the interval in seconds.
    pub fn duration(&self) -> f64 {
        self.end - self.start
    }
}

/// A maximal run of samples carrying the same label, as a half-open range of sample indices.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LabelRun {
    /// The label shared by every sample of the run.
    pub label: Skill,
    /// Indices of the samples of the run.
    pub range: Range<usize>,
}

/// Collapses per-sample labels into maximal runs of equal labels, in order.
pub fn label_runs(labels: &[Skill]) -> Vec<LabelRun> {
    let mut runs: Vec<LabelRun> = Vec::new();
    for (index, &label) in labels.iter().enumerate() {
        match runs.last_mut() {
            Some(run) if run.label == label => run.range.end = index + 1,
            _ => runs.push(LabelRun {
                label,
                range: index..index + 1,
            }),
        }
    }
    runs
}

/// Converts runs over sample indices into time segments.
///
/// `times` are the sample timestamps; `end_time` is the end of the last segment (usually the
/// last timestamp plus one sample period), so that segments tile `[times[0], end_time)`.
pub fn runs_to_segments(runs: &[LabelRun], times: &[f64], end_time: f64) -> Vec<Segment> {
    runs.iter()
        .map(|run| Segment {
            label: run.label,
            start: times[run.range.start],
            end: times.get(run.range.end).copied().unwrap_or(end_time),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use Skill::*;

    #[test]
    fn runs_collapse_equal_neighbours_and_cover_every_sample() {
        let labels = [Move, Move, Press, Press, Press, Move, Pick];
        let runs = label_runs(&labels);
        let ranges: Vec<_> = runs.iter().map(|r| (r.label, r.range.clone())).collect();
        assert_eq!(
            ranges,
            vec![(Move, 0..2), (Press, 2..5), (Move, 5..6), (Pick, 6..7)]
        );
        assert!(label_runs(&[]).is_empty());
    }

    #[test]
    fn segments_tile_the_time_axis() {
        let labels = [Move, Press, Press, Move];
        let times = [0.0, 0.02, 0.04, 0.06];
        let segments = runs_to_segments(&label_runs(&labels), &times, 0.08);
        assert_eq!(segments.len(), 3);
        assert_eq!(segments[1].start, 0.02);
        assert_eq!(segments[1].end, 0.06);
        assert_eq!(segments[2].end, 0.08);
        for pair in segments.windows(2) {
            assert_eq!(pair[0].end, pair[1].start);
        }
    }
}
