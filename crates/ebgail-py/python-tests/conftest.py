"""Shared helpers of the binding's quick tests (run by .ci/run on the wheel it builds)."""

import numpy as np
import pytest

import ebgail_rs


def bits(a) -> np.ndarray:
    """The raw bits of a float32 array, so that equality means bitwise equality (NaN == NaN,
    0.0 != -0.0)."""
    a = np.ascontiguousarray(a, dtype=np.float32)
    return a.view(np.uint32)


def random_actions(task: str, steps: int, seed: int, batch: int | None = None) -> np.ndarray:
    """Uniform actions in [-1.2, 1.2] (some outside the range, to exercise the clipping)."""
    act_dim = ebgail_rs.make(task).action_space.shape[0]
    shape = (steps, act_dim) if batch is None else (steps, batch, act_dim)
    return np.random.default_rng(seed).uniform(-1.2, 1.2, size=shape).astype(np.float32)


@pytest.fixture(params=ebgail_rs.task_names())
def task(request) -> str:
    return request.param
