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
start, cpu = time.perf_counter(), time.process_time()
clf.fit(x, y)
train_s, train_cpu = time.perf_counter() - start, time.process_time() - cpu
print(f"train: {train_s:.2f} s ({train_cpu:.2f} s CPU, single-threaded), "
      f"{clf.n_support_.sum()} support vectors {clf.n_support_.tolist()}")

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

# Compare with the decision values train_bench wrote for its first samples.
ours_ovo = np.fromfile(f"{DIR}/ours_ovo_f64le.bin", dtype="<f8")
ours_labels = np.fromfile(f"{DIR}/ours_labels_u64le.bin", dtype="<u8").astype(np.int64)
m = len(ours_labels)
clf.decision_function_shape = "ovo"
theirs = clf.decision_function(x[:m]).reshape(m, -1)
if theirs.shape[1] == 1:
    theirs = -theirs  # LIBSVM's sign, as our ovo output
diff = np.abs(ours_ovo.reshape(m, -1) - theirs).max()
agree = int(np.sum(ours_labels == labels[:m]))
print(f"vs skillseg-svm on the first {m} samples: labels {agree}/{m} agree, "
      f"max |decision difference| = {diff:.2e}")
