#!/usr/bin/env python3
"""Reference numbers for crates/stats/tests/rliable.rs, computed by rliable itself.

    python3 -m venv /tmp/rliable-venv && /tmp/rliable-venv/bin/pip install rliable 'pandas<3'  # arch 7.2 breaks on pandas 3
    /tmp/rliable-venv/bin/python scripts/rliable-reference.py

The tests do not run this script: they hold its output as constants. Scores are (runs x tasks),
the layout rliable requires; ties between X and Y (0.88 on task 0, 1.00 on task 2) exercise the
Mann-Whitney half counts. The last block prints how far the CI endpoints move between numpy
seeds, which is the Monte Carlo noise the Rust test's tolerance must cover.
"""
import importlib.metadata

import numpy as np
from rliable import library, metrics

X = np.array([
    [0.95, 0.80, 1.02],
    [0.88, 0.75, 0.97],
    [0.91, 0.40, 1.05],
    [0.99, 0.83, 0.93],
    [0.72, 0.79, 1.00],
])
Y = np.array([
    [0.90, 0.60, 0.98],
    [0.88, 0.81, 0.70],
    [0.60, 0.55, 0.95],
    [0.93, 0.62, 1.01],
    [0.80, 0.58, 1.00],
])
REPS = 10_000


def intervals(seed):
    # rliable's bootstraps draw indices with the global np.random, not `random_state`.
    np.random.seed(seed)
    _, iqm = library.get_interval_estimates({"x": X, "y": Y}, metrics.aggregate_iqm, reps=REPS)
    _, poi = library.get_interval_estimates(
        {"x,y": [X, Y]}, metrics.probability_of_improvement, reps=REPS)
    # Each CI is a (2, 1) array: lower bounds, then upper bounds.
    return np.array([iqm["x"], iqm["y"], poi["x,y"]])[:, :, 0]  # 3 x 2: (lo, hi) per estimate


print(f"rliable {importlib.metadata.version('rliable')}, arch {importlib.metadata.version('arch')}, "
      f"numpy {np.__version__}, scipy {importlib.metadata.version('scipy')}")
print(f"aggregate_iqm(X) = {float(metrics.aggregate_iqm(X))!r}")
print(f"aggregate_iqm(Y) = {float(metrics.aggregate_iqm(Y))!r}")
print(f"probability_of_improvement(X, Y) = {float(metrics.probability_of_improvement(X, Y))!r}")
ci = intervals(0)
for name, (lo, hi) in zip(["iqm(X)", "iqm(Y)", "P(X > Y)"], ci):
    print(f"95% CI {name}, reps={REPS}, np.random.seed(0): [{float(lo)!r}, {float(hi)!r}]")
spread = np.ptp([intervals(seed) for seed in range(1, 6)], axis=0)
print(f"max endpoint spread over seeds 1..5: iqm {spread[:2].max():.4f}, P {spread[2].max():.4f}")
