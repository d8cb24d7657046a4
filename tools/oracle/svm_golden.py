#!/usr/bin/env python3
"""Golden values of scikit-learn's SVC (LIBSVM) for the skillseg-svm oracle tests.

    pip install scikit-learn numpy
    python3 tools/oracle/svm_golden.py

Writes crates/skillseg-svm/tests/golden/<name>.json: fixed inputs (deterministic generators,
values rounded so the JSON holds them exactly) and sklearn's support-vector counts, offsets,
labels and decision values. Decision values use LIBSVM's sign convention: positive favours the
first class of a pair; for two classes that is the negation of sklearn's decision_function.
The ovr scores are sklearn's `_ovr_decision_function`, as decision_function(shape='ovr') for k>2.
Three cases also hold sklearn's Platt sigmoids (probA_, probB_) and predict_proba.
"""
import json
import pathlib
import warnings

import numpy as np
import sklearn
from sklearn.svm import SVC
from sklearn.utils.multiclass import _ovr_decision_function

# sklearn 1.9 deprecates SVC(probability=True); it still is LIBSVM's -b 1, which we reproduce.
warnings.filterwarnings("ignore", category=FutureWarning)

OUT = pathlib.Path(__file__).resolve().parents[2] / "crates/skillseg-svm/tests/golden"


def blobs(rng, n, n_classes, n_features, spread, noise, labels=None):
    """Gaussian classes around random centres, samples in shuffled class order."""
    centres = rng.normal(0.0, spread, size=(n_classes, n_features))
    y = rng.integers(0, n_classes, size=n)
    x = centres[y] + rng.normal(0.0, noise, size=(n, n_features))
    if labels is not None:
        y = np.asarray(labels)[y]
    return x, y


def rings(rng, n, n_classes):
    """Concentric noisy rings in 2-D: not linearly separable."""
    y = rng.integers(0, n_classes, size=n)
    angle = rng.uniform(0, 2 * np.pi, size=n)
    radius = 1.0 + y + rng.normal(0, 0.35, size=n)
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle)]), y


def duplicated(rng, n):
    """Coarsely rounded overlapping classes: many exact duplicates, some with conflicting labels,
    so the solver meets zero curvature (K_ij = 1)."""
    x, y = blobs(rng, n, 3, 2, 0.5, 1.0)
    return np.round(x, 0), y


def case(name, seed, c, gamma, make, n_train, n_test, probability=False, class_weight=None):
    rng = np.random.default_rng(seed)
    x, y = make(rng, n_train + n_test)
    x = np.round(x, 4)
    x_train, y_train, x_test = x[:n_train], y[:n_train], x[n_train:]
    clf = SVC(kernel="rbf", C=c, gamma=gamma, tol=1e-3, shrinking=True, cache_size=200,
              class_weight=class_weight, decision_function_shape="ovo").fit(x_train, y_train)
    k = len(clf.classes_)
    ovo = clf.decision_function(x_test).reshape(len(x_test), -1)
    if k == 2:
        ovo = -ovo
    ovr = _ovr_decision_function(ovo < 0, -ovo, k)
    if k > 2:
        clf.decision_function_shape = "ovr"
        assert np.allclose(ovr, clf.decision_function(x_test))
    rho = -clf._intercept_
    data = {
        "name": name,
        "generator": f"sklearn {sklearn.__version__}, numpy {np.__version__}",
        "c": c,
        "gamma": gamma,
        "tolerance": 1e-3,
        "class_weight": sorted((class_weight or {}).items()),
        "n_features": x.shape[1],
        "x_train": x_train.ravel().tolist(),
        "y_train": [int(v) for v in y_train],
        "x_test": x_test.ravel().tolist(),
        "classes": [int(v) for v in clf.classes_],
        "n_support": [int(v) for v in clf.n_support_],
        "rho": rho.tolist(),
        "labels": [int(v) for v in clf.predict(x_test)],
        "ovo": ovo.ravel().tolist(),
        "ovr": ovr.ravel().tolist(),
    }
    if probability:
        # Platt scaling with sklearn's own CV shuffle: our test injects these sigmoids to check
        # the probability path exactly, and compares its own fit loosely.
        clf_p = SVC(kernel="rbf", C=c, gamma=gamma, tol=1e-3, shrinking=True, cache_size=200,
                    probability=True, random_state=0).fit(x_train, y_train)
        data["prob_a"] = clf_p.probA_.tolist()
        data["prob_b"] = clf_p.probB_.tolist()
        data["proba"] = clf_p.predict_proba(x_test).ravel().tolist()
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / f"{name}.json").write_text(json.dumps(data, separators=(",", ":")) + "\n")
    print(f"{name}: {n_train} train, {k} classes, {clf.n_support_.sum()} SVs")


case("binary_blobs", 1, 100.0, 0.01,
     lambda r, n: blobs(r, n, 2, 5, 1.0, 1.0, labels=[7, 3]), 160, 80, probability=True)
case("three_rings", 2, 1.0, 0.5, lambda r, n: rings(r, n, 3), 240, 80, probability=True)
case("three_overlap_hard", 3, 100.0, 0.01,
     lambda r, n: blobs(r, n, 3, 8, 0.3, 1.0), 300, 80)
case("six_classes_35", 4, 100.0, 0.01,
     lambda r, n: blobs(r, n, 6, 35, 0.5, 1.0), 300, 60, probability=True)
case("six_overlap_hard_35", 5, 100.0, 0.05,
     lambda r, n: blobs(r, n, 6, 35, 0.25, 1.0, labels=[10, 11, 12, 20, 21, 30]), 360, 60)
case("duplicates_conflicting", 6, 1000.0, 5.0, duplicated, 200, 40)
case("weighted_three", 7, 10.0, 0.1, lambda r, n: blobs(r, n, 3, 4, 0.5, 1.0), 240, 60,
     class_weight={0: 5.0, 2: 0.5})
