"""The committed demonstrations from Python: numpy's own reader agrees, and the replayed final
observations continue the stored episodes."""

import json
from pathlib import Path

import numpy as np
import pytest

import ebgail_rs
from ebgail_rs import _core

EXPERTS = Path(_core.default_experts_dir())


@pytest.mark.parametrize("task", ["cartpole", "hopper"])
def test_arrays_are_the_npz_files(task):
    demos = ebgail_rs.demonstrations(task)
    with np.load(EXPERTS / task / "demos.npz") as f:
        for name in ("obs", "acts", "rews", "episode_starts", "episode_terminated"):
            assert np.array_equal(getattr(demos, name), f[name]), name
    assert demos.final_obs.shape == (len(demos), demos.obs.shape[1])
    meta = json.loads((EXPERTS / task / "meta.json").read_text())
    assert np.allclose(demos.episode_returns(), meta["demo_returns"], rtol=1e-9, atol=1e-9)


def test_final_observations_continue_the_episodes_stepped_from_python():
    """The demonstration episodes re-stepped from Python (each from the recording's seed, the
    first of DEMO_SEED + k whose reset gives the stored first observation) reproduce every
    stored row and end in the replayed final observation, bit for bit."""
    demos = ebgail_rs.demonstrations("cartpole", trajectories=3)
    assert len(demos) == 3
    env = ebgail_rs.make("cartpole")
    seed = _core.DEMO_SEED
    for e in range(3):
        rows = demos.episode_rows(e)
        while not np.array_equal(env.reset(seed=seed)[0], demos.obs[rows.start]):
            seed += 1
        for t in range(rows.start, rows.stop):
            if t > rows.start:
                assert np.array_equal(obs, demos.obs[t])
            obs, reward, terminated, truncated, _ = env.step(demos.acts[t])
            assert np.float32(reward) == demos.rews[t]
        assert truncated and not terminated
        assert np.array_equal(obs, demos.final_obs[e])
        seed += 1


def test_missing_experts_are_an_error_naming_the_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match=str(tmp_path / "cartpole")):
        ebgail_rs.demonstrations("cartpole", experts_dir=tmp_path)
    with pytest.raises(ValueError, match="unknown task"):
        ebgail_rs.demonstrations("cartpol")


@pytest.mark.parametrize("trajectories", [0, -1, 2.5, "3"])
def test_bad_counts_are_value_errors_naming_the_argument_and_the_task(trajectories):
    with pytest.raises(ValueError, match=f"task `cartpole`: trajectories={trajectories!r}"):
        ebgail_rs.demonstrations("cartpole", trajectories=trajectories)
    with pytest.raises(ValueError, match="task `cartpole`: trajectories=0"):
        _core.demonstrations("cartpole", 0)  # the Rust half says so too


def test_imitation_trajectories():
    pytest.importorskip("imitation")
    trajectories = ebgail_rs.demonstrations("cartpole", trajectories=2).to_imitation()
    assert len(trajectories) == 2
    t = trajectories[0]
    assert t.obs.shape == (501, 4) and t.acts.shape == (500, 1) and t.rews.shape == (500,)
    assert not t.terminal
