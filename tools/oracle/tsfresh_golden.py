#!/usr/bin/env python3
"""Golden values of tsfresh's seven minimal features, for skillseg-features' oracle test.

Runs the real tsfresh `extract_features` with the seven calculators the paper uses
(standard_deviation, sum_values, maximum, median, minimum, variance, mean) on fixed series
and writes series and values to crates/skillseg-features/tests/golden/tsfresh.json.
The Rust test reads that file only, so CI does not need tsfresh. Re-run after changing the
series:

    pip install tsfresh pandas numpy
    python3 tools/oracle/tsfresh_golden.py
"""

import json
import pathlib

import numpy as np
import pandas as pd
import tsfresh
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

OUTPUT = (
    pathlib.Path(__file__).resolve().parents[2]
    / "crates/skillseg-features/tests/golden/tsfresh.json"
)


def series():
    """Fixed inputs: lengths 1..5, 20 (one 0.4 s window at 50 Hz), 21, 200; constants, spikes,
    ties, a large offset with tiny noise, values spanning magnitudes."""
    rng = np.random.default_rng(20240517)
    cases = {
        "single": [3.25],
        "pair": [0.5, 2.0],
        "three": [2.0, -1.0, 7.5],
        "four_even_median": [4.0, 1.0, 3.0, 2.0],
        "five_with_ties": [1.0, 2.0, 2.0, 2.0, 9.0],
        "constant_tenth": [0.1] * 7,
        "constant_five_window": [5.0] * 20,
        "zeros": [0.0] * 20,
        "spike_middle": [0.0] * 10 + [50.0] + [0.0] * 9,
        "spike_first": [80.0] + [0.01] * 19,
        "spike_last": [0.01] * 20 + [80.0],
        "ramp_21": [0.05 * i for i in range(21)],
        "uniform_window": rng.uniform(0.0, 1.0, 20).tolist(),
        "uniform_odd_21": rng.uniform(0.0, 30.0, 21).tolist(),
        "offset_tiny_noise": (1000.0 + 1e-4 * rng.standard_normal(20)).tolist(),
        "normal_signed_200": rng.normal(0.3, 2.0, 200).tolist(),
        "lognormal_200": rng.lognormal(0.0, 3.0, 200).tolist(),
        "force_like_200": np.abs(
            20.0 * np.sin(np.linspace(0.0, 3.0, 200)) + rng.normal(0.0, 0.3, 200)
        ).tolist(),
    }
    return cases


def main():
    cases = series()
    frames = [
        pd.DataFrame({"id": name, "time": np.arange(len(values)), "value": values})
        for name, values in cases.items()
    ]
    data = pd.concat(frames, ignore_index=True)
    features = extract_features(
        data,
        column_id="id",
        column_sort="time",
        default_fc_parameters={name: None for name in CALCULATORS},
        disable_progressbar=True,
        n_jobs=0,
    )
    golden = {
        "tsfresh_version": tsfresh.__version__,
        "numpy_version": np.__version__,
        "calculators": CALCULATORS,
        "cases": [
            {
                "name": name,
                "values": [float(v) for v in values],
                "features": {
                    calc: float(features.loc[name, f"value__{calc}"])
                    for calc in CALCULATORS
                },
            }
            for name, values in cases.items()
        ],
    }
    OUTPUT.parent.mkdir(parents=True, exist_ok=True)
    OUTPUT.write_text(json.dumps(golden, indent=1) + "\n")
    print(f"wrote {len(cases)} cases to {OUTPUT}")


if __name__ == "__main__":
    main()
