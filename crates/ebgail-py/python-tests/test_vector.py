"""The vector env against Gymnasium's own VectorEnv API and its same-step autoreset."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import ebgail_rs

from conftest import random_actions


def info_structure(infos):
    """Keys, and each value's type and dtype (recursively): what a user's code relies on."""
    out = {}
    for k, v in infos.items():
        if isinstance(v, dict):
            out[k] = info_structure(v)
        else:
            out[k] = (type(v).__name__, getattr(v, "dtype", None), getattr(v, "shape", None))
    return out


def first_step_with_an_end(envs, actions):
    for a in actions:
        out = envs.step(a)
        if (out[2] | out[3]).any():
            return out
    pytest.fail("no episode ended")


def test_spaces_metadata_and_make_vec():
    envs = gym.make_vec("ebgail_rs/Hopper-v1", num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(envs, ebgail_rs.RustVectorEnv) and envs.num_envs == 4
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert envs.single_action_space == gym.spaces.Box(-1, 1, (3,), np.float32)
    assert envs.action_space.shape == (4, 3) and envs.observation_space.shape == (4, 11)
    obs, infos = envs.reset(seed=0)
    assert obs.shape == (4, 11) and obs.dtype == np.float32 and infos == {}
    obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())
    assert rewards.dtype == np.float64 and rewards.shape == (4,)
    assert terminated.dtype == np.bool_ and truncated.dtype == np.bool_
    envs.close()
    assert envs.closed
    with pytest.raises(gym.error.ClosedEnvironmentError, match="closed"):
        envs.step(envs.action_space.sample())


def test_same_step_autoreset_reports_what_gymnasiums_sync_vector_env_reports():
    n = 4
    actions = random_actions("cartpole", 200, seed=1, batch=n)
    ours = ebgail_rs.make_vec("cartpole", n, threads=1)
    ours.reset(seed=2)
    sync = SyncVectorEnv(
        [lambda: ebgail_rs.make("cartpole")] * n, autoreset_mode=AutoresetMode.SAME_STEP
    )
    sync.reset(seed=2)
    o1, r1, te1, tr1, i1 = first_step_with_an_end(ours, actions)
    o2, r2, te2, tr2, i2 = first_step_with_an_end(sync, actions)
    assert info_structure(i1) == info_structure(i2)
    assert (o1.dtype, o1.shape, r1.dtype, te1.dtype) == (o2.dtype, o2.shape, r2.dtype, te2.dtype)
    # The copy that ended is already in its next episode; its last observation is in the info.
    i = int(np.flatnonzero(te1 | tr1)[0])
    assert i1["_final_obs"][i] and i1["final_obs"][i].shape == (4,)
    assert not np.array_equal(i1["final_obs"][i], o1[i])
    assert all(i1["final_obs"][j] is None for j in np.flatnonzero(~(te1 | tr1)))


def test_results_do_not_depend_on_the_thread_count():
    actions = random_actions("hopper", 50, seed=4, batch=8)
    runs = []
    for threads in (1, 2):
        envs = ebgail_rs.make_vec("hopper", 8, threads=threads)
        assert envs.threads == threads
        trace = [envs.reset(seed=9)[0]]
        trace += [envs.step(a)[0] for a in actions]
        runs.append(np.array(trace))
    assert np.array_equal(runs[0].view(np.uint32), runs[1].view(np.uint32))


def test_seeding():
    envs = ebgail_rs.make_vec("hopper", 3)
    a, _ = envs.reset(seed=1)
    b, _ = envs.reset()
    assert np.array_equal(a, envs.reset(seed=1)[0]) and np.array_equal(b, envs.reset()[0])
    assert not np.array_equal(a, b)
    with pytest.raises(ValueError, match="one master seed"):
        envs.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="2\\*\\*64"):
        envs.reset(seed=-1)


def test_bad_actions_move_no_copy():
    envs = ebgail_rs.make_vec("hopper", 2)
    obs, _ = envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"hopper.*\(2, 3\)"):
        envs.step(np.zeros((3, 3)))
    bad = np.zeros((2, 3), np.float32)
    bad[1, 2] = np.inf
    with pytest.raises(ValueError, match="hopper.*finite"):
        envs.step(bad)
    # A float64, non-contiguous batch is converted, and the copies had not moved.
    step = envs.step(np.zeros((3, 2)).T)
    ref = ebgail_rs.make_vec("hopper", 2)
    ref.reset(seed=0)
    assert np.array_equal(step[0], ref.step(np.zeros((2, 3), np.float32))[0])
    with pytest.raises(ValueError, match="num_envs"):
        ebgail_rs.make_vec("hopper", 0)
