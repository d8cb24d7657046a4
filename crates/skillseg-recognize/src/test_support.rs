//! Helpers shared by the unit tests.

use skillseg_core::{LabelRun, Skill};

/// Runs from `(label, start, end)` triples.
pub fn runs(spec: &[(Skill, usize, usize)]) -> Vec<LabelRun> {
    spec.iter()
        .map(|&(label, start, end)| LabelRun {
            label,
            range: start..end,
        })
        .collect()
}
