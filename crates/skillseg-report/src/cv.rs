//! Cross-validation by whole files (paper §3.1: five folds, 80 % training, 20 % test).

use crate::{EvalSettings, FileEvaluation, ReportError};
use rayon::prelude::*;
use skillseg_core::Demonstration;
use skillseg_recognize::RecognizerParams;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Assigns each file to one of `folds` folds. Without groups, files are dealt round-robin in
/// the given order, so folds differ in size by at most one. With groups (e.g. the user of each
/// file), all files of a group share a fold, and groups are dealt largest first to the fold
/// with the fewest files so far, which keeps the folds balanced. Deterministic.
pub fn assign_folds(
    file_count: usize,
    groups: Option<&[u32]>,
    folds: usize,
) -> Result<Vec<usize>, ReportError> {
    if folds < 2 {
        return Err(ReportError::Folds(format!(
            "cross-validation needs at least 2 folds, not {folds}"
        )));
    }
    let Some(groups) = groups else {
        if file_count < folds {
            return Err(ReportError::Folds(format!(
                "{file_count} files cannot fill {folds} folds"
            )));
        }
        return Ok((0..file_count).map(|i| i % folds).collect());
    };
    if groups.len() != file_count {
        return Err(ReportError::Folds(format!(
            "{} groups for {file_count} files",
            groups.len()
        )));
    }
    let mut distinct: Vec<(u32, usize)> = Vec::new();
    for &group in groups {
        match distinct.iter_mut().find(|(g, _)| *g == group) {
            Some((_, count)) => *count += 1,
            None => distinct.push((group, 1)),
        }
    }
    if distinct.len() < folds {
        return Err(ReportError::Folds(format!(
            "{} groups cannot fill {folds} folds when groups stay together",
            distinct.len()
        )));
    }
    // Largest groups first, ties by group id, so the result does not depend on file order.
    distinct.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut sizes = vec![0usize; folds];
    let mut fold_of_group = Vec::with_capacity(distinct.len());
    for (group, count) in distinct {
        let fold = (0..folds).min_by_key(|&f| (sizes[f], f)).unwrap_or(0);
        sizes[fold] += count;
        fold_of_group.push((group, fold));
    }
    Ok(groups
        .iter()
        .map(|group| {
            fold_of_group
                .iter()
                .find(|(g, _)| g == group)
                .map_or(0, |&(_, fold)| fold)
        })
        .collect())
}

/// One fold of a cross-validation.
#[derive(Clone, Debug)]
pub struct FoldResult {
    /// Number of files the fold's model was trained on.
    pub training_files: usize,
    /// The fold's test files, evaluated with that model.
    pub results: Vec<FileEvaluation>,
}

/// Trains a model on all folds but one and tests it on that one, for every fold; `folds[i]` is
/// the fold of `demos[i]` (see [`assign_folds`]). Folds run in parallel (each fit is parallel
/// inside too; rayon shares the cores). `progress(done, total)` counts finished folds.
pub fn cross_validate(
    params: &RecognizerParams,
    demos: &[(String, &Demonstration)],
    folds: &[usize],
    settings: &EvalSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<FoldResult>, ReportError> {
    if folds.len() != demos.len() {
        return Err(ReportError::Folds(format!(
            "{} fold numbers for {} files",
            folds.len(),
            demos.len()
        )));
    }
    let fold_count = folds.iter().max().map_or(0, |&f| f + 1);
    let done = AtomicUsize::new(0);
    (0..fold_count)
        .into_par_iter()
        .map(|fold| {
            let training: Vec<Demonstration> = demos
                .iter()
                .zip(folds)
                .filter(|(_, f)| **f != fold)
                .map(|((_, demo), _)| (*demo).clone())
                .collect();
            let model = Arc::new(params.fit(&training, &|_, _, _| {})?);
            let results = demos
                .par_iter()
                .zip(folds)
                .filter(|(_, f)| **f == fold)
                .map(|((name, demo), _)| FileEvaluation::compute(&model, name, demo, settings))
                .collect::<Result<Vec<_>, _>>()?;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, fold_count);
            Ok(FoldResult {
                training_files: training.len(),
                results,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_are_dealt_round_robin() {
        let folds = assign_folds(12, None, 5).unwrap();
        assert_eq!(folds, vec![0, 1, 2, 3, 4, 0, 1, 2, 3, 4, 0, 1]);
    }

    #[test]
    fn a_users_files_stay_in_one_fold_and_folds_balance() {
        // Users 1-6 with 13 files each, user 7 with 2.
        let groups: Vec<u32> = (1..=6)
            .flat_map(|u| std::iter::repeat_n(u, 13))
            .chain([7, 7])
            .collect();
        let folds = assign_folds(groups.len(), Some(&groups), 5).unwrap();
        for user in 1..=7 {
            let mine: Vec<usize> = groups
                .iter()
                .zip(&folds)
                .filter(|(g, _)| **g == user)
                .map(|(_, f)| *f)
                .collect();
            assert!(mine.windows(2).all(|w| w[0] == w[1]), "user {user}");
        }
        let mut sizes = [0; 5];
        for &f in &folds {
            sizes[f] += 1;
        }
        assert!(sizes.iter().all(|&s| s > 0), "{sizes:?}");
        assert_eq!(sizes.iter().max(), Some(&26));
    }

    #[test]
    fn too_few_files_or_groups_is_an_error() {
        assert!(assign_folds(3, None, 5).is_err());
        assert!(assign_folds(4, Some(&[1, 1, 2, 2]), 3).is_err());
        assert!(assign_folds(4, Some(&[1, 2]), 2).is_err());
        assert!(assign_folds(10, None, 1).is_err());
    }
}
