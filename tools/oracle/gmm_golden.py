#!/usr/bin/env python3
"""Golden values of scikit-learn's GaussianMixture (full covariance) for the skillseg-gmm
oracle tests.

    pip install scikit-learn numpy
    python3 tools/oracle/gmm_golden.py

Writes crates/skillseg-gmm/tests/golden/<name>.json: fixed inputs (deterministic generators,
values rounded so the JSON holds them exactly), an initial mixture, and what sklearn's EM makes
of it when started there (weights_init, means_init, precisions_init): weights, means,
covariances, iterations and the mean log-likelihood (score). With its own k-means init sklearn
finds the same optimum on these well-separated data; that fit is stored too ("kmeans").
"""
import json
import pathlib

import numpy as np
import sklearn
from sklearn.mixture import GaussianMixture

OUT = pathlib.Path(__file__).resolve().parents[2] / "crates/skillseg-gmm/tests/golden"


def blobs(rng, n, dim, k):
    centres = rng.normal(0.0, 10.0, size=(k, dim))
    y = rng.integers(0, k, size=n)
    scales = rng.uniform(0.2, 0.7, size=(k, dim, dim))
    x = centres[y] + np.einsum("nij,nj->ni", scales[y], rng.normal(size=(n, dim)))
    return x


def trajectory(rng, n, dim, k):
    """(time, x, y, z) of a minimum-jerk free motion with a bend, as a demonstration."""
    t = np.linspace(0.0, 2.0, n)
    s = t / 2.0
    smooth = s**3 * (10 - 15 * s + 6 * s * s)
    x = np.column_stack([
        t,
        0.4 + 0.2 * smooth,
        0.1 * np.sin(np.pi * s),
        0.3 - 0.1 * smooth + rng.normal(0, 0.0005, n),
    ])
    return x


def case(name, seed, make, n, dim, k, tol=1e-3, max_iter=100):
    rng = np.random.default_rng(seed)
    x = np.round(make(rng, n, dim, k), 4)
    # The initial mixture: components on k data points, shared sample covariance.
    picks = rng.choice(n, size=k, replace=False)
    means0 = x[picks]
    cov0 = np.cov(x.T, bias=True) + 1e-6 * np.eye(dim)
    weights0 = np.full(k, 1.0 / k)
    gm = GaussianMixture(n_components=k, covariance_type="full", tol=tol, max_iter=max_iter,
                         reg_covar=1e-6, weights_init=weights0, means_init=means0,
                         precisions_init=np.array([np.linalg.inv(cov0)] * k)).fit(x)
    km = GaussianMixture(n_components=k, covariance_type="full", tol=tol, max_iter=max_iter,
                         reg_covar=1e-6, random_state=0).fit(x)
    order = np.argsort(km.means_[:, 0])
    out = {
        "sklearn": sklearn.__version__,
        "tol": tol,
        "max_iter": max_iter,
        "x": x.tolist(),
        "init": {"weights": weights0.tolist(), "means": means0.tolist(),
                 "covariances": [cov0.tolist()] * k},
        "from_init": {"weights": gm.weights_.tolist(), "means": gm.means_.tolist(),
                      "covariances": gm.covariances_.tolist(), "n_iter": int(gm.n_iter_),
                      "score": float(gm.score(x))},
        "kmeans": {"weights": km.weights_[order].tolist(), "means": km.means_[order].tolist(),
                   "score": float(km.score(x))},
    }
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / f"{name}.json").write_text(json.dumps(out))


case("blobs_2d_k3", 1, blobs, 240, 2, 3)
case("blobs_3d_k4", 2, blobs, 400, 3, 4, tol=1e-6)
case("trajectory_4d_k5", 3, trajectory, 200, 4, 5, tol=1e-6, max_iter=300)
