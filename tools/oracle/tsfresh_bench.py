#!/usr/bin/env python3
"""Time tsfresh's seven minimal features on 0.4 s windows at 50 Hz (20 samples) of the four
channels |v|, |w|, |f|, |tau|: the reference for
`cargo run --release -p skillseg-features --example bench_features`.

    pip install tsfresh pandas numpy
    python3 tools/oracle/tsfresh_bench.py [WINDOWS] [N_JOBS]

N_JOBS defaults to 0 (tsfresh computes in the calling process, one core, like our benchmark).
"""

import sys
import time

import numpy as np
import pandas as pd
from tsfresh import extract_features

CALCULATORS = [
    "standard_deviation",
    "sum_values",
    "maximum",
    "median",
    "minimum",
    "variance",
    "mean",
]
WINDOW_SAMPLES = 20


def main():
    windows = int(sys.argv[1]) if len(sys.argv) > 1 else 10_000
    n_jobs = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    rng = np.random.default_rng(1)
    rows = windows * WINDOW_SAMPLES
    data = pd.DataFrame(
        {
            "id": np.repeat(np.arange(windows), WINDOW_SAMPLES),
            "time": np.tile(np.arange(WINDOW_SAMPLES), windows),
            "speed": rng.uniform(0.0, 0.3, rows),
            "angular_speed": rng.uniform(0.0, 1.0, rows),
            "force": rng.uniform(0.0, 20.0, rows),
            "torque": rng.uniform(0.0, 2.0, rows),
        }
    )
    start = time.perf_counter()
    features = extract_features(
        data,
        column_id="id",
        column_sort="time",
        default_fc_parameters={name: None for name in CALCULATORS},
        disable_progressbar=True,
        n_jobs=n_jobs,
    )
    seconds = time.perf_counter() - start
    assert features.shape == (windows, 28), features.shape
    print(
        f"tsfresh: {windows} windows of {WINDOW_SAMPLES} samples, 28 features each, "
        f"n_jobs={n_jobs}: {seconds:.2f} s, {windows / seconds:.0f} windows/s "
        f"({seconds * 1e6 / windows:.1f} µs each)"
    )


if __name__ == "__main__":
    main()
