//! A scaler and an SVM that classify feature vectors into the classified skills (Fig. 2,
//! bottom). The recogniser has two: one for sliding windows and one for whole segments.

use crate::scoring::CLASSES;
use serde::{Deserialize, Serialize};
use skillseg_core::Skill;
use skillseg_features::{FEATURE_COUNT, Scaler, StandardScaler};
use skillseg_svm::{Features, SvmError, SvmModel, SvmParams, Workspace};
use std::fmt;

/// Why a classifier could not be trained.
#[derive(Debug)]
pub enum ClassifierError {
    /// No training examples, or a label that is not a classified skill.
    Data(String),
    /// The scaler could not be fitted.
    Scaler(skillseg_features::ScalerError),
    /// The SVM could not be trained.
    Svm(SvmError),
}

impl fmt::Display for ClassifierError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ClassifierError::Data(why) => f.write_str(why),
            ClassifierError::Scaler(err) => write!(f, "feature scaling: {err}"),
            ClassifierError::Svm(err) => write!(f, "SVM: {err}"),
        }
    }
}

impl std::error::Error for ClassifierError {}

/// Which kind of per-class score to produce.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScoreKind {
    /// scikit-learn's `decision_function` in its one-vs-rest shape: votes plus a confidence
    /// term, in `[-1, k]`.
    Decision,
    /// Calibrated class probabilities (Platt scaling and pairwise coupling).
    Probability,
}

/// The SVM class of training examples that span more than one skill ("mixed"). A segment
/// classifier that has seen such examples can tell a candidate crossing a skill boundary from
/// a whole skill, instead of forcing it into one of the skills.
pub const MIXED_CLASS: usize = CLASSES;

/// Standardisation and an RBF SVM over the 35 features, for the classified skills (and,
/// optionally, the mixed class).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkillClassifier {
    scaler: Scaler,
    svm: SvmModel,
}

/// Scratch memory for [`SkillClassifier`]; reuse it so classification does not allocate.
#[derive(Clone, Debug)]
pub struct ClassifierWorkspace {
    svm: Workspace,
    scaled: [f64; FEATURE_COUNT],
    scores: Vec<f64>,
}

/// The index of a classified skill in [`Skill::CLASSIFIED`], which is also its SVM class id.
pub fn class_index(skill: Skill) -> Option<usize> {
    Skill::CLASSIFIED.iter().position(|&s| s == skill)
}

impl SkillClassifier {
    /// Fits the scaler and the SVM on feature rows and their skills; `None` marks an example
    /// spanning several skills ([`MIXED_CLASS`]).
    pub fn fit(
        rows: &[[f64; FEATURE_COUNT]],
        labels: &[Option<Skill>],
        params: &SvmParams,
    ) -> Result<SkillClassifier, ClassifierError> {
        if rows.is_empty() {
            return Err(ClassifierError::Data("no training examples".into()));
        }
        let classes = labels
            .iter()
            .map(|&label| match label {
                None => Ok(MIXED_CLASS),
                Some(skill) => class_index(skill).ok_or_else(|| {
                    ClassifierError::Data(format!("{skill} is not a classified skill"))
                }),
            })
            .collect::<Result<Vec<usize>, _>>()?;
        let scaler = StandardScaler.fit(rows).map_err(ClassifierError::Scaler)?;
        let mut scaled = Vec::with_capacity(rows.len() * FEATURE_COUNT);
        for row in rows {
            let mut row = *row;
            scaler
                .transform(&mut row)
                .map_err(ClassifierError::Scaler)?;
            scaled.extend_from_slice(&row);
        }
        let features = Features::new(scaled, FEATURE_COUNT).map_err(ClassifierError::Svm)?;
        let svm = params
            .fit(&features, &classes)
            .map_err(ClassifierError::Svm)?;
        Ok(SkillClassifier { scaler, svm })
    }

    /// A workspace for this classifier.
    pub fn workspace(&self) -> ClassifierWorkspace {
        ClassifierWorkspace {
            svm: self.svm.workspace(),
            scaled: [0.0; FEATURE_COUNT],
            scores: vec![0.0; self.svm.n_classes()],
        }
    }

    /// Number of support vectors, a measure of prediction cost.
    pub fn support_vectors(&self) -> usize {
        self.svm.n_support()
    }

    /// Whether [`ScoreKind::Probability`] is available.
    pub fn has_probability(&self) -> bool {
        self.svm.has_probability()
    }

    fn scale(&self, ws: &mut ClassifierWorkspace, features: &[f64; FEATURE_COUNT]) {
        ws.scaled = *features;
        // The width is fixed by the type, so transform cannot fail on it; a non-finite
        // feature propagates as NaN scores, which the callers treat as "no evidence".
        let _ = self.scaler.transform(&mut ws.scaled);
    }

    /// Per-class scores in [`Skill::CLASSIFIED`] order. A class absent from training gets the
    /// lowest possible score (−1 for decision values, 0 for probabilities); the mixed class is
    /// left out, so probabilities sum to one minus its share. No allocation.
    pub fn scores(
        &self,
        ws: &mut ClassifierWorkspace,
        features: &[f64; FEATURE_COUNT],
        kind: ScoreKind,
        out: &mut [f64; CLASSES],
    ) -> Result<(), SvmError> {
        self.scale(ws, features);
        match kind {
            ScoreKind::Decision => {
                self.svm
                    .decision_function_ovr_with(&mut ws.svm, &ws.scaled, &mut ws.scores)?;
                out.fill(-1.0);
            }
            ScoreKind::Probability => {
                self.svm
                    .predict_proba_with(&mut ws.svm, &ws.scaled, &mut ws.scores)?;
                out.fill(0.0);
            }
        }
        for (&class, &score) in self.svm.classes().iter().zip(&ws.scores) {
            if let Some(slot) = out.get_mut(class) {
                *slot = score;
            }
        }
        Ok(())
    }

    /// The SVM's predicted skill (one-vs-one vote, as LIBSVM); `None` for the mixed class.
    /// No allocation.
    pub fn predict(
        &self,
        ws: &mut ClassifierWorkspace,
        features: &[f64; FEATURE_COUNT],
    ) -> Result<Option<Skill>, SvmError> {
        self.scale(ws, features);
        let class = self.svm.predict_with(&mut ws.svm, &ws.scaled)?;
        Ok(Skill::CLASSIFIED.get(class).copied())
    }
}
