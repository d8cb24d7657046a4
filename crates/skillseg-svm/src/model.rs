//! The fitted one-vs-one model and allocation-free prediction.

use serde::{Deserialize, Serialize};

use crate::kernel::{dot, rbf_range};
use crate::probability::{PairSigmoids, couple, pair_probability};
use crate::{Features, SvmError, SvmParams};

/// Solver statistics of one binary (pair) problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairStats {
    /// SMO iterations used.
    pub iterations: usize,
    /// Final value of the dual objective.
    pub objective: f64,
    /// True if the iteration limit stopped the solver before the tolerance was met.
    pub reached_max_iterations: bool,
    /// Support vectors of this pair alone.
    pub n_support: usize,
}

/// What is persisted of a model; checked on deserialisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ModelParts {
    pub params: SvmParams,
    /// Sorted distinct training labels; class `k` in every per-class output is `classes[k]`.
    pub classes: Vec<usize>,
    pub n_features: usize,
    /// Support vectors grouped by class, row-major.
    pub support_vectors: Vec<f64>,
    /// Support vectors per class.
    pub sv_counts: Vec<usize>,
    /// `(k−1) × n_sv` dual coefficients in LIBSVM's `sv_coef` layout.
    pub coefficients: Vec<f64>,
    /// Offset of each pair's decision function, pairs in order (0,1), (0,2), …, (k−2,k−1).
    pub rho: Vec<f64>,
    pub pair_stats: Vec<PairStats>,
    /// Present if trained with [`SvmParams::probability`].
    pub probability: Option<PairSigmoids>,
}

/// A fitted multi-class RBF C-SVC (one-vs-one, LIBSVM layout).
///
/// Classes are the sorted distinct training labels ([`Self::classes`]); per-class outputs are in
/// that order and pairwise outputs in the order (0,1), (0,2), …, (0,k−1), (1,2), …, like
/// LIBSVM and scikit-learn. Pairwise decision values are positive in favour of the first class
/// of the pair (LIBSVM's sign; scikit-learn negates the binary case).
///
/// Prediction computes the kernel against every support vector once per sample and reuses it for
/// all pairs. The `*_with` methods take a [`Workspace`] and do not allocate.
///
/// Serialisable with serde; deserialisation validates the model and fails with
/// [`SvmError::CorruptModel`]. Predictions survive a round trip exactly only through a lossless
/// float format (for `serde_json`, enable its `float_roundtrip` feature).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ModelParts", into = "ModelParts")]
pub struct SvmModel {
    parts: ModelParts,
    /// Index of the first support vector of each class.
    sv_start: Vec<usize>,
    /// Support vectors feature-major (`[f * n_sv + s]`), the layout fast prediction needs.
    sv_by_feature: Vec<f64>,
    /// Class index pairs `(i, j)`, `i < j`, in pair order.
    pairs: Vec<(usize, usize)>,
}

impl From<SvmModel> for ModelParts {
    fn from(model: SvmModel) -> Self {
        model.parts
    }
}

impl TryFrom<ModelParts> for SvmModel {
    type Error = SvmError;

    fn try_from(parts: ModelParts) -> Result<Self, SvmError> {
        Self::from_parts(parts)
    }
}

/// Reusable scratch memory for prediction with one model (see [`SvmModel::workspace`]).
#[derive(Debug, Clone)]
pub struct Workspace {
    kernel: Vec<f64>,
    /// The sample of a prediction computed in steps ([`SvmModel::start_prediction`]).
    input: Vec<f64>,
    /// How many kernel values of that prediction are computed; `None` when none is under way.
    computed: Option<usize>,
    decision: Vec<f64>,
    votes: Vec<u32>,
    /// Pairwise probabilities and coupling scratch (k·k, k·k, k); empty without probabilities.
    pairwise: Vec<f64>,
    coupling: Vec<f64>,
    coupling_qp: Vec<f64>,
}

impl SvmModel {
    /// Validates the invariants that prediction relies on (a corrupt file must not panic later).
    pub(crate) fn from_parts(parts: ModelParts) -> Result<Self, SvmError> {
        let corrupt = |what: String| Err(SvmError::CorruptModel(what));
        let k = parts.classes.len();
        if k < 2 {
            return corrupt(format!("{k} classes, need at least 2"));
        }
        if parts.classes.windows(2).any(|w| w[0] >= w[1]) {
            return corrupt("class labels are not strictly increasing".into());
        }
        if parts.n_features == 0 {
            return corrupt("zero features".into());
        }
        if let Err(e) = parts.params.check() {
            return corrupt(e.to_string());
        }
        if parts.sv_counts.len() != k {
            return corrupt(format!(
                "{} support-vector counts for {k} classes",
                parts.sv_counts.len()
            ));
        }
        let n_sv: usize = parts.sv_counts.iter().sum();
        if parts.support_vectors.len() != n_sv * parts.n_features {
            return corrupt(format!(
                "{} support-vector values for {n_sv} vectors of {} features",
                parts.support_vectors.len(),
                parts.n_features
            ));
        }
        if parts.coefficients.len() != (k - 1) * n_sv {
            return corrupt(format!(
                "{} coefficients for {n_sv} support vectors",
                parts.coefficients.len()
            ));
        }
        let n_pairs = k * (k - 1) / 2;
        if parts.rho.len() != n_pairs || parts.pair_stats.len() != n_pairs {
            return corrupt(format!(
                "{} offsets for {n_pairs} class pairs",
                parts.rho.len()
            ));
        }
        if let Some(sig) = &parts.probability {
            if sig.a.len() != n_pairs || sig.b.len() != n_pairs {
                return corrupt(format!(
                    "{} sigmoids for {n_pairs} class pairs",
                    sig.a.len()
                ));
            }
            if sig.a.iter().chain(&sig.b).any(|v| !v.is_finite()) {
                return corrupt("non-finite probability sigmoid".into());
            }
        }
        let values = parts
            .support_vectors
            .iter()
            .chain(&parts.coefficients)
            .chain(&parts.rho);
        if values.into_iter().any(|v| !v.is_finite()) {
            return corrupt("non-finite support vector, coefficient or offset".into());
        }
        let sv_start = parts
            .sv_counts
            .iter()
            .scan(0, |start, &count| {
                let s = *start;
                *start += count;
                Some(s)
            })
            .collect();
        let d = parts.n_features;
        let sv_by_feature = (0..d)
            .flat_map(|f| parts.support_vectors.iter().skip(f).step_by(d).copied())
            .collect();
        let pairs = (0..k)
            .flat_map(|i| (i + 1..k).map(move |j| (i, j)))
            .collect();
        Ok(Self {
            parts,
            sv_start,
            sv_by_feature,
            pairs,
        })
    }

    /// The sorted distinct training labels; index `k` of per-class outputs refers to `classes()[k]`.
    pub fn classes(&self) -> &[usize] {
        &self.parts.classes
    }

    /// Number of classes `k`.
    pub fn n_classes(&self) -> usize {
        self.parts.classes.len()
    }

    /// Number of class pairs `k(k−1)/2`, the length of [`Self::decision_function_ovo`] output.
    pub fn n_pairs(&self) -> usize {
        self.parts.rho.len()
    }

    /// Features per sample.
    pub fn n_features(&self) -> usize {
        self.parts.n_features
    }

    /// Support vectors in total (each stored once even if several pairs use it).
    pub fn n_support(&self) -> usize {
        self.parts.sv_counts.iter().sum()
    }

    /// Support vectors per class, in [`Self::classes`] order (scikit-learn's `n_support_`).
    pub fn n_support_per_class(&self) -> &[usize] {
        &self.parts.sv_counts
    }

    /// Offsets `rho` of the pairwise decision functions (scikit-learn's `intercept_` is `-rho`).
    pub fn rho(&self) -> &[f64] {
        &self.parts.rho
    }

    /// The hyper-parameters the model was trained with.
    pub fn params(&self) -> &SvmParams {
        &self.parts.params
    }

    /// Solver statistics per class pair, in pair order.
    pub fn pair_stats(&self) -> &[PairStats] {
        &self.parts.pair_stats
    }

    /// Scratch memory sized for this model, for the allocation-free `*_with` methods.
    pub fn workspace(&self) -> Workspace {
        let k2 = if self.has_probability() {
            self.n_classes() * self.n_classes()
        } else {
            0
        };
        Workspace {
            kernel: vec![0.0; self.n_support()],
            input: vec![0.0; self.n_features()],
            computed: None,
            decision: vec![0.0; self.n_pairs()],
            votes: vec![0; self.n_classes()],
            pairwise: vec![0.0; k2],
            coupling: vec![0.0; k2],
            coupling_qp: vec![0.0; if k2 > 0 { self.n_classes() } else { 0 }],
        }
    }

    fn check_sample(&self, ws: &Workspace, x: &[f64]) -> Result<(), SvmError> {
        if x.len() != self.parts.n_features {
            return Err(SvmError::DimensionMismatch {
                expected: self.parts.n_features,
                actual: x.len(),
            });
        }
        if let Some(feature) = x.iter().position(|v| !v.is_finite()) {
            return Err(SvmError::NonFinite {
                sample: 0,
                feature,
                value: x[feature],
            });
        }
        if ws.kernel.len() != self.n_support()
            || ws.input.len() != self.n_features()
            || ws.decision.len() != self.n_pairs()
            || ws.votes.len() != self.n_classes()
            || ws.pairwise.len()
                != if self.has_probability() {
                    self.n_classes().pow(2)
                } else {
                    0
                }
        {
            return Err(SvmError::ForeignWorkspace);
        }
        Ok(())
    }

    /// Checks `x`, the workspace and an output length (`None`: no output buffer), then fills
    /// `ws.decision` with the pairwise decision values of `x`.
    fn evaluate(
        &self,
        ws: &mut Workspace,
        x: &[f64],
        out: Option<(usize, usize)>,
    ) -> Result<(), SvmError> {
        self.check_sample(ws, x)?;
        if let Some((expected, actual)) = out {
            check_buffer("out", expected, actual)?;
        }
        self.fill_decision(ws, x);
        Ok(())
    }

    /// `ws.decision` for a checked `x` (the kernel row and the coefficient sums are the whole
    /// cost of prediction).
    fn fill_decision(&self, ws: &mut Workspace, x: &[f64]) {
        self.fill_kernel(x, 0, &mut ws.kernel);
        self.fill_pairs(ws);
    }

    /// The kernel values of `x` for the support vectors from `first` on, into `out`, on the
    /// widest vectors the CPU has.
    fn fill_kernel(&self, x: &[f64], first: usize, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, the only feature `fill_kernel_avx2` is built for.
            return unsafe { self.fill_kernel_avx2(x, first, out) };
        }
        self.fill_kernel_portable(x, first, out);
    }

    /// `ws.decision` from the complete kernel row in `ws.kernel`, on the widest vectors the CPU
    /// has.
    fn fill_pairs(&self, ws: &mut Workspace) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, the only feature `fill_pairs_avx2` is built for.
            return unsafe { self.fill_pairs_avx2(ws) };
        }
        self.fill_pairs_portable(ws);
    }

    /// [`Self::fill_kernel_portable`] compiled for 256-bit vectors. Rust never fuses
    /// multiply-adds on its own, so the results are bit-identical to the portable build.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_kernel_avx2(&self, x: &[f64], first: usize, out: &mut [f64]) {
        self.fill_kernel_portable(x, first, out);
    }

    /// [`Self::fill_pairs_portable`] compiled for 256-bit vectors (bit-identical, as above).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_pairs_avx2(&self, ws: &mut Workspace) {
        self.fill_pairs_portable(ws);
    }

    #[inline(always)]
    fn fill_kernel_portable(&self, x: &[f64], first: usize, out: &mut [f64]) {
        let (n_sv, gamma) = (self.n_support(), self.parts.params.gamma);
        rbf_range(x, &self.sv_by_feature, n_sv, gamma, first, out);
    }

    #[inline(always)]
    fn fill_pairs_portable(&self, ws: &mut Workspace) {
        let p = &self.parts;
        let n_sv = ws.kernel.len();
        let weighted = |kernel: &[f64], row: usize, class: usize| -> f64 {
            let range = self.sv_start[class]..self.sv_start[class] + p.sv_counts[class];
            let coef = &p.coefficients[row * n_sv..(row + 1) * n_sv];
            dot(&coef[range.clone()], &kernel[range])
        };
        for (pair, &(i, j)) in self.pairs.iter().enumerate() {
            ws.decision[pair] =
                weighted(&ws.kernel, j - 1, i) + weighted(&ws.kernel, i, j) - p.rho[pair];
        }
    }

    /// The one-vs-one vote over `ws.decision` (a pair votes for its first class when its
    /// decision value is > 0; equal votes go to the lower class index).
    fn vote(&self, ws: &mut Workspace) -> usize {
        ws.votes.fill(0);
        for (&(i, j), &dec) in self.pairs.iter().zip(&ws.decision) {
            ws.votes[if dec > 0.0 { i } else { j }] += 1;
        }
        let mut best = 0;
        for c in 1..self.n_classes() {
            if ws.votes[c] > ws.votes[best] {
                best = c;
            }
        }
        self.parts.classes[best]
    }

    /// Pairwise decision values of `x` into `out` (length [`Self::n_pairs`]); no allocation.
    pub fn decision_function_ovo_with(
        &self,
        ws: &mut Workspace,
        x: &[f64],
        out: &mut [f64],
    ) -> Result<(), SvmError> {
        self.evaluate(ws, x, Some((self.n_pairs(), out.len())))?;
        out.copy_from_slice(&ws.decision);
        Ok(())
    }

    /// Per-class scores of `x` into `out` (length [`Self::n_classes`]) exactly like
    /// scikit-learn's `decision_function` with `decision_function_shape='ovr'`: the number of
    /// pairwise votes plus the summed pairwise confidences mapped monotonically into (−⅓, ⅓), so
    /// the argmax agrees with the vote and ties are broken by confidence. Also defined for two
    /// classes (where scikit-learn returns a single value instead). No allocation.
    pub fn decision_function_ovr_with(
        &self,
        ws: &mut Workspace,
        x: &[f64],
        out: &mut [f64],
    ) -> Result<(), SvmError> {
        self.evaluate(ws, x, Some((self.n_classes(), out.len())))?;
        let (votes, confidence) = (&mut ws.votes, out);
        votes.fill(0);
        confidence.fill(0.0);
        for (&(i, j), &dec) in self.pairs.iter().zip(&ws.decision) {
            confidence[i] += dec;
            confidence[j] -= dec;
            // scikit-learn counts a vote for j only when dec < 0 (LIBSVM's predict differs at 0).
            votes[if dec < 0.0 { j } else { i }] += 1;
        }
        for (score, &v) in confidence.iter_mut().zip(votes.iter()) {
            *score = f64::from(v) + *score / (3.0 * (score.abs() + 1.0));
        }
        Ok(())
    }

    /// Predicted label of `x` by LIBSVM's one-vs-one vote (a pair votes for its first class when
    /// its decision value is > 0; equal votes go to the lower class index). No allocation.
    pub fn predict_with(&self, ws: &mut Workspace, x: &[f64]) -> Result<usize, SvmError> {
        self.evaluate(ws, x, None)?;
        Ok(self.vote(ws))
    }

    /// Starts the prediction of `x` in steps, for a caller that must bound the work of each
    /// call (a control loop): [`Self::advance_prediction`] computes it a slice of support
    /// vectors at a time. Checks `x` and the workspace like [`Self::predict_with`]; a
    /// prediction still under way in `ws` is abandoned. No allocation.
    pub fn start_prediction(&self, ws: &mut Workspace, x: &[f64]) -> Result<(), SvmError> {
        self.check_sample(ws, x)?;
        ws.input.copy_from_slice(x);
        ws.computed = Some(0);
        Ok(())
    }

    /// Goes on with the prediction started with [`Self::start_prediction`]: computes the kernel
    /// values of up to `support_vectors` (at least one) more support vectors or, in the call
    /// after the last of them, the decision values and the vote (`n_classes − 1` multiply-adds
    /// per support vector, a call of their own). Returns the label then,
    /// exactly the one [`Self::predict_with`] gives (the same operations in the same order),
    /// and `None` while the prediction is unfinished or when none is under way. No allocation.
    pub fn advance_prediction(&self, ws: &mut Workspace, support_vectors: usize) -> Option<usize> {
        let first = ws.computed?;
        if first == ws.kernel.len() {
            ws.computed = None;
            self.fill_pairs(ws);
            return Some(self.vote(ws));
        }
        let end = first
            .saturating_add(support_vectors.max(1))
            .min(ws.kernel.len());
        self.fill_kernel(&ws.input, first, &mut ws.kernel[first..end]);
        ws.computed = Some(end);
        None
    }

    /// Whether the model was trained with [`SvmParams::probability`].
    pub fn has_probability(&self) -> bool {
        self.parts.probability.is_some()
    }

    /// Class probabilities of `x` into `out` (length [`Self::n_classes`], summing to 1) like
    /// LIBSVM `-b 1` / scikit-learn's `predict_proba`. Their argmax may differ from
    /// [`Self::predict_with`]'s vote, as in LIBSVM. Fails with [`SvmError::NoProbability`] for a
    /// model trained without probabilities. No allocation.
    pub fn predict_proba_with(
        &self,
        ws: &mut Workspace,
        x: &[f64],
        out: &mut [f64],
    ) -> Result<(), SvmError> {
        let sigmoids = self
            .parts
            .probability
            .as_ref()
            .ok_or(SvmError::NoProbability)?;
        self.evaluate(ws, x, Some((self.n_classes(), out.len())))?;
        let k = self.n_classes();
        for (pair, &(i, j)) in self.pairs.iter().enumerate() {
            let r = pair_probability(ws.decision[pair], sigmoids.a[pair], sigmoids.b[pair]);
            ws.pairwise[i * k + j] = r;
            ws.pairwise[j * k + i] = 1.0 - r;
        }
        // Coupling also for two classes, as the LIBSVM inside scikit-learn does (LIBSVM ≥ 3.3 uses
        // the pairwise value directly there; the two differ by up to the coupling tolerance).
        couple(k, &ws.pairwise, &mut ws.coupling, &mut ws.coupling_qp, out);
        Ok(())
    }

    /// Class probabilities of `x` into `out`; allocates a workspace.
    pub fn predict_proba(&self, x: &[f64], out: &mut [f64]) -> Result<(), SvmError> {
        self.predict_proba_with(&mut self.workspace(), x, out)
    }

    /// Predicted label of `x`; allocates a workspace (use [`Self::predict_with`] in loops).
    pub fn predict(&self, x: &[f64]) -> Result<usize, SvmError> {
        self.predict_with(&mut self.workspace(), x)
    }

    /// Pairwise decision values of `x` into `out`; allocates a workspace.
    pub fn decision_function_ovo(&self, x: &[f64], out: &mut [f64]) -> Result<(), SvmError> {
        self.decision_function_ovo_with(&mut self.workspace(), x, out)
    }

    /// Per-class (ovr-shaped) scores of `x` into `out`; allocates a workspace.
    pub fn decision_function_ovr(&self, x: &[f64], out: &mut [f64]) -> Result<(), SvmError> {
        self.decision_function_ovr_with(&mut self.workspace(), x, out)
    }

    /// Labels of all rows of `x`, computed in parallel.
    pub fn predict_all(&self, x: &Features) -> Result<Vec<usize>, SvmError> {
        use rayon::prelude::*;
        if x.n_features() != self.parts.n_features {
            return Err(SvmError::DimensionMismatch {
                expected: self.parts.n_features,
                actual: x.n_features(),
            });
        }
        // Checked here so that the error names the sample.
        x.check_finite()?;
        (0..x.n_samples())
            .into_par_iter()
            .map_init(|| self.workspace(), |ws, i| self.predict_with(ws, x.row(i)))
            .collect()
    }
}

/// Class index pairs `(i, j)`, `i < j`, in LIBSVM's order (0,1), (0,2), …, (1,2), ….
pub(crate) fn class_pairs(k: usize) -> Vec<(usize, usize)> {
    (0..k)
        .flat_map(|i| (i + 1..k).map(move |j| (i, j)))
        .collect()
}

fn check_buffer(name: &'static str, expected: usize, actual: usize) -> Result<(), SvmError> {
    if expected == actual {
        Ok(())
    } else {
        Err(SvmError::BufferLength {
            name,
            expected,
            actual,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_paths_agree_bit_for_bit() {
        let rows: Vec<[f64; 7]> = (0..90)
            .map(|i| {
                std::array::from_fn(|f| ((i * 31 + f * 17) % 23) as f64 / 7.0 + (i % 3) as f64)
            })
            .collect();
        let y: Vec<usize> = (0..90).map(|i| i % 3).collect();
        let model = SvmParams::new(10.0, 0.3)
            .fit(&Features::from_rows(&rows).unwrap(), &y)
            .unwrap();
        let (mut portable, mut dispatched) = (model.workspace(), model.workspace());
        for row in &rows {
            model.fill_kernel_portable(row, 0, &mut portable.kernel);
            model.fill_pairs_portable(&mut portable);
            model.fill_decision(&mut dispatched, row);
            assert_eq!(portable.decision, dispatched.decision);
        }
    }

    #[test]
    fn prediction_in_steps_equals_whole() {
        let rows: Vec<[f64; 5]> = (0..120)
            .map(|i| {
                std::array::from_fn(|f| ((i * 13 + f * 29) % 31) as f64 / 9.0 + (i % 4) as f64)
            })
            .collect();
        let y: Vec<usize> = (0..120).map(|i| i % 4).collect();
        let model = SvmParams::new(3.0, 0.5)
            .fit(&Features::from_rows(&rows).unwrap(), &y)
            .unwrap();
        let (mut whole, mut staged) = (model.workspace(), model.workspace());
        assert_eq!(
            model.advance_prediction(&mut staged, 10),
            None,
            "nothing started"
        );
        for (k, row) in rows.iter().enumerate() {
            let label = model.predict_with(&mut whole, row).unwrap();
            model.start_prediction(&mut staged, row).unwrap();
            let slice = 1 + k % 17;
            // The kernel row in slices, then the decision values and the vote.
            let steps = model.n_support().div_ceil(slice) + 1;
            for _ in 1..steps {
                assert_eq!(model.advance_prediction(&mut staged, slice), None);
            }
            assert_eq!(model.advance_prediction(&mut staged, slice), Some(label));
            assert_eq!(staged.decision, whole.decision);
            assert_eq!(
                model.advance_prediction(&mut staged, slice),
                None,
                "finished"
            );
        }
        assert!(matches!(
            model.start_prediction(&mut staged, &[f64::NAN; 5]),
            Err(SvmError::NonFinite { .. })
        ));
    }
}
