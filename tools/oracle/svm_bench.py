#!/usr/bin/env python3
"""Times scikit-learn's SVC (LIBSVM) on the data of skillseg-svm's train_bench example.

    cargo run --release -p skillseg-svm --example train_bench   # writes /tmp/skillseg-svm-bench
    pip install scikit-learn numpy
    python3 tools/oracle/svm_bench.py
"""
import time

import numpy as np
from sklearn.svm import SVC

DIR = "/tmp/skillseg-svm-bench"
n, d = map(int, open(f"{DIR}/shape.txt").read().split())
x = np.fromfile(f"{DIR}/x_f64le.bin", dtype="<f8").reshape(n, d)
y = np.fromfile(f"{DIR}/y_u64le.bin", dtype="<u8").astype(np.int64)
print(f"data: {n} samples x {d} features, {len(np.unique(y))} classes")

clf = SVC(kernel="rbf", C=100.0, gamma=0.01, tol=1e-3, shrinking=True, cache_size=200)
start = time.perf_counter()
clf.fit(x, y)
train_s = time.perf_counter() - start
print(f"train: {train_s:.2f} s, {clf.n_support_.sum()} support vectors {clf.n_support_.tolist()}")

n_eval = min(n, 5000)
start = time.perf_counter()
for i in range(min(n_eval, 1000)):
    clf.predict(x[i : i + 1])
one_s = (time.perf_counter() - start) / min(n_eval, 1000)
start = time.perf_counter()
labels = clf.predict(x)
batch_s = time.perf_counter() - start
print(f"predict (one sample per call): {1e6 * one_s:.1f} µs/sample; "
      f"batch: {n / batch_s:.0f} samples/s; training accuracy {np.mean(labels == y):.4f}")
