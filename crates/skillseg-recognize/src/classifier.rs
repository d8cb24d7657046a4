//! A scaler and an SVM that classify feature vectors into the classified skills (Fig. 2,
//! bottom). The recogniser has two: one for sliding windows and one for whole segments.

use crate::novelty::{NoveltyModel, NoveltyParams};
use crate::scoring::CLASSES;
use serde::{Deserialize, Serialize};
use skillseg_core::Skill;
use skillseg_features::{FEATURE_COUNT, FeatureSet, PAPER_FEATURE_COUNT, Scaler, StandardScaler};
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

/// Standardisation and an RBF SVM over a subset of the features (its [`FeatureSet`]'s
/// columns), for the classified skills (and, optionally, the mixed class), with an optional
/// measure of how far a row lies from the training data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ClassifierFields")]
pub struct SkillClassifier {
    columns: Vec<usize>,
    scaler: Scaler,
    svm: SvmModel,
    #[serde(skip_serializing_if = "Option::is_none")]
    novelty: Option<NoveltyModel>,
}

/// The serialised form, validated into a [`SkillClassifier`] on load. Files written before
/// feature sets existed have no `columns` and used the paper's 35 features.
#[derive(Deserialize)]
struct ClassifierFields {
    #[serde(default = "paper_columns")]
    columns: Vec<usize>,
    scaler: Scaler,
    svm: SvmModel,
    #[serde(default)]
    novelty: Option<NoveltyModel>,
}

fn paper_columns() -> Vec<usize> {
    (0..PAPER_FEATURE_COUNT).collect()
}

impl TryFrom<ClassifierFields> for SkillClassifier {
    type Error = String;

    fn try_from(fields: ClassifierFields) -> Result<Self, Self::Error> {
        let width = fields.columns.len();
        if width == 0 {
            return Err("classifier: no feature columns".into());
        }
        if let Some(&column) = fields.columns.iter().find(|&&c| c >= FEATURE_COUNT) {
            return Err(format!(
                "classifier: feature column {column} does not exist (this build computes \
                 {FEATURE_COUNT}); the model needs a newer skillseg"
            ));
        }
        if fields.scaler.width() != width || fields.svm.n_features() != width {
            return Err(format!(
                "classifier: {width} feature columns, but the scaler has {} and the SVM {}",
                fields.scaler.width(),
                fields.svm.n_features()
            ));
        }
        if let Some(novelty) = &fields.novelty
            && novelty.width() != width
        {
            return Err(format!(
                "classifier: {width} feature columns, but the novelty measure has {}",
                novelty.width()
            ));
        }
        Ok(SkillClassifier {
            columns: fields.columns,
            scaler: fields.scaler,
            svm: fields.svm,
            novelty: fields.novelty,
        })
    }
}

/// Scratch memory for [`SkillClassifier`]; reuse it so classification does not allocate.
#[derive(Clone, Debug)]
pub struct ClassifierWorkspace {
    svm: Workspace,
    /// The selected columns, standardised (the first `columns.len()` values).
    scaled: [f64; FEATURE_COUNT],
    scores: Vec<f64>,
    nearest: Vec<f64>,
}

/// The index of a classified skill in [`Skill::CLASSIFIED`], which is also its SVM class id.
pub fn class_index(skill: Skill) -> Option<usize> {
    Skill::CLASSIFIED.iter().position(|&s| s == skill)
}

impl SkillClassifier {
    /// Fits the scaler and the SVM on the `features` columns of feature rows and their
    /// skills; `None` marks an example spanning several skills ([`MIXED_CLASS`]). With
    /// `novelty`, also fits the novelty measure, calibrated by holding out the rows of each
    /// demonstration in turn (`groups[i]` is row `i`'s demonstration).
    pub fn fit(
        rows: &[[f64; FEATURE_COUNT]],
        labels: &[Option<Skill>],
        params: &SvmParams,
        features: &FeatureSet,
        novelty: Option<(&NoveltyParams, &[u32])>,
    ) -> Result<SkillClassifier, ClassifierError> {
        if rows.is_empty() {
            return Err(ClassifierError::Data("no training examples".into()));
        }
        features.check().map_err(ClassifierError::Data)?;
        let columns = features.columns();
        let classes = labels
            .iter()
            .map(|&label| match label {
                None => Ok(MIXED_CLASS),
                Some(skill) => class_index(skill).ok_or_else(|| {
                    ClassifierError::Data(format!("{skill} is not a classified skill"))
                }),
            })
            .collect::<Result<Vec<usize>, _>>()?;
        let selected: Vec<Vec<f64>> = rows
            .iter()
            .map(|row| columns.iter().map(|&c| row[c]).collect())
            .collect();
        let scaler = StandardScaler
            .fit(&selected)
            .map_err(ClassifierError::Scaler)?;
        let mut scaled = Vec::with_capacity(rows.len() * columns.len());
        for mut row in selected {
            scaler
                .transform(&mut row)
                .map_err(ClassifierError::Scaler)?;
            scaled.extend_from_slice(&row);
        }
        let novelty =
            novelty.and_then(|(params, groups)| params.fit(&scaled, columns.len(), groups));
        let features = Features::new(scaled, columns.len()).map_err(ClassifierError::Svm)?;
        let svm = params
            .fit(&features, &classes)
            .map_err(ClassifierError::Svm)?;
        Ok(SkillClassifier {
            columns,
            scaler,
            svm,
            novelty,
        })
    }

    /// A workspace for this classifier.
    pub fn workspace(&self) -> ClassifierWorkspace {
        ClassifierWorkspace {
            svm: self.svm.workspace(),
            scaled: [0.0; FEATURE_COUNT],
            scores: vec![0.0; self.svm.n_classes()],
            nearest: vec![0.0; self.novelty.as_ref().map_or(0, NoveltyModel::neighbours)],
        }
    }

    /// The names of the features it uses.
    pub fn feature_names(&self) -> Vec<&'static str> {
        self.columns
            .iter()
            .map(|&c| skillseg_features::FEATURE_NAMES[c])
            .collect()
    }

    /// The novelty measure, if the classifier was fitted with one.
    pub fn novelty_model(&self) -> Option<&NoveltyModel> {
        self.novelty.as_ref()
    }

    /// How far `features` lie from the training data: above 1 is beyond the calibrated bound
    /// (see [`crate::novelty`]). `None` without a novelty measure or for non-finite features.
    /// No allocation.
    pub fn novelty(
        &self,
        ws: &mut ClassifierWorkspace,
        features: &[f64; FEATURE_COUNT],
    ) -> Option<f64> {
        let model = self.novelty.as_ref()?;
        let width = self.scale(ws, features);
        let novelty = model.novelty(&ws.scaled[..width], &mut ws.nearest);
        novelty.is_finite().then_some(novelty)
    }

    /// Number of support vectors, a measure of prediction cost.
    pub fn support_vectors(&self) -> usize {
        self.svm.n_support()
    }

    /// Whether [`ScoreKind::Probability`] is available.
    pub fn has_probability(&self) -> bool {
        self.svm.has_probability()
    }

    /// Gathers and standardises the classifier's columns into the workspace; returns how
    /// many there are.
    fn scale(&self, ws: &mut ClassifierWorkspace, features: &[f64; FEATURE_COUNT]) -> usize {
        let width = self.columns.len();
        for (slot, &column) in ws.scaled.iter_mut().zip(&self.columns) {
            *slot = features[column];
        }
        // The width was checked on construction, so transform cannot fail on it; a
        // non-finite feature propagates as NaN scores, which the callers treat as "no
        // evidence".
        let _ = self.scaler.transform(&mut ws.scaled[..width]);
        width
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
        let width = self.scale(ws, features);
        let scaled = &ws.scaled[..width];
        match kind {
            ScoreKind::Decision => {
                self.svm
                    .decision_function_ovr_with(&mut ws.svm, scaled, &mut ws.scores)?;
                out.fill(-1.0);
            }
            ScoreKind::Probability => {
                self.svm
                    .predict_proba_with(&mut ws.svm, scaled, &mut ws.scores)?;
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
        let width = self.scale(ws, features);
        let class = self.svm.predict_with(&mut ws.svm, &ws.scaled[..width])?;
        Ok(Skill::CLASSIFIED.get(class).copied())
    }

    /// Starts [`SkillClassifier::predict`] of `features` in steps of bounded work, for
    /// [`SkillClassifier::advance_prediction`] to go on with. No allocation.
    pub fn start_prediction(
        &self,
        ws: &mut ClassifierWorkspace,
        features: &[f64; FEATURE_COUNT],
    ) -> Result<(), SvmError> {
        let width = self.scale(ws, features);
        self.svm.start_prediction(&mut ws.svm, &ws.scaled[..width])
    }

    /// Goes on with the prediction started with [`SkillClassifier::start_prediction`], up to
    /// `support_vectors` more support vectors of the SVM ([`SkillClassifier::support_vectors`]
    /// in all): `Some` with the skill [`SkillClassifier::predict`] gives (`None` for the mixed
    /// class) once it is finished, `None` before and when no prediction is under way. No
    /// allocation.
    pub fn advance_prediction(
        &self,
        ws: &mut ClassifierWorkspace,
        support_vectors: usize,
    ) -> Option<Option<Skill>> {
        let class = self.svm.advance_prediction(&mut ws.svm, support_vectors)?;
        Some(Skill::CLASSIFIED.get(class).copied())
    }
}
