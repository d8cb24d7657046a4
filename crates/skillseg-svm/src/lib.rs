//! Our own C-SVC with an RBF kernel, checked against LIBSVM / scikit-learn.
//!
//! - [`SvmParams`] holds the hyper-parameters (checked once); [`SvmParams::fit`] returns a
//!   separate [`SvmModel`].
//! - Binary problems are solved by SMO with second-order working-set selection, shrinking and an
//!   LRU kernel-column cache bounded in MiB, exactly as LIBSVM's `Solver`.
//! - Multi-class is one-vs-one in LIBSVM's pair order; support vectors are shared across pairs
//!   and prediction computes one kernel row per sample for all pairs. A [`Workspace`] makes
//!   prediction allocation-free.
//! - Optional class probabilities as LIBSVM `-b 1` (Platt scaling per pair, pairwise coupling).
//! - [`GridSearch`] picks `C` and `γ` by stratified k-fold cross-validation in parallel.
//!
//! The crate knows nothing about the data it classifies; labels are arbitrary `usize` values.
//!
//! ```
//! use skillseg_svm::{Features, SvmParams};
//! let x = Features::new(vec![0.0, 0.0, 0.1, 0.0, 5.0, 5.0, 5.1, 5.0, 0.0, 5.0, 0.1, 5.1], 2)?;
//! let model = SvmParams::new(100.0, 0.1).fit(&x, &[3, 3, 8, 8, 4, 4])?;
//! assert_eq!(model.predict(&[4.9, 5.2])?, 8);
//!
//! // Online use: one workspace and one score buffer, reused for every sample (no allocation).
//! let mut ws = model.workspace();
//! let mut scores = vec![0.0; model.n_classes()];
//! model.decision_function_ovr_with(&mut ws, &[0.2, 4.8], &mut scores)?;
//! let best = (0..scores.len()).max_by(|&a, &b| scores[a].total_cmp(&scores[b])).unwrap();
//! assert_eq!(model.classes()[best], 4); // classes() is sorted: [3, 4, 8]
//! # Ok::<(), skillseg_svm::SvmError>(())
//! ```

#![warn(missing_docs)]

mod error;
mod features;
mod grid;
mod kernel;
mod model;
mod params;
mod probability;
mod solver;

pub use error::SvmError;
pub use features::Features;
pub use grid::{GridCell, GridSearch, GridSearchResult};
pub use model::{PairStats, SvmModel, Workspace};
pub use params::SvmParams;
