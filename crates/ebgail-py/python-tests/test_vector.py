"""The vector env against Gymnasium's own VectorEnv API and its two autoreset modes."""

import bisect
import threading
import time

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
    for threads in (1, 2, 3):  # 3: parts of 3, 3 and 2 copies
        envs = ebgail_rs.make_vec("hopper", 8, threads=threads)
        assert envs.threads == threads
        trace = [envs.reset(seed=9)[0]]
        trace += [envs.step(a)[0] for a in actions]
        runs.append(np.array(trace))
    for run in runs[1:]:
        assert np.array_equal(runs[0].view(np.uint32), run.view(np.uint32))


def per_copy_trace(envs, n, steps, next_step):
    """Per copy: (reward, terminated, truncated, observation after the transition) of every
    transition, the action of a copy's k-th transition depending only on (copy, k); with
    next-step autoreset the reset steps are checked and left out, and the observation they
    return is recorded as the episode's first."""
    rng = np.random.default_rng(5)
    table = rng.uniform(-1, 1, size=(n, 4 * steps, 1)).astype(np.float32)
    taken = [0] * n
    pending = [False] * n
    trace = [[] for _ in range(n)]
    firsts = [[] for _ in range(n)]
    envs.reset(seed=3)
    for _ in range(steps):
        actions = np.stack([table[i, taken[i]] for i in range(n)])
        obs, rewards, terminated, truncated, infos = envs.step(actions)
        for i in range(n):
            if pending[i]:
                assert (rewards[i], terminated[i], truncated[i]) == (0.0, False, False)
                firsts[i].append(obs[i].copy())
                pending[i] = False
                continue
            done = terminated[i] or truncated[i]
            after = infos["final_obs"][i] if (done and not next_step) else obs[i]
            trace[i].append((rewards[i], terminated[i], truncated[i], after.tobytes()))
            if done and not next_step:
                firsts[i].append(obs[i].copy())
            taken[i] += 1
            pending[i] = done and next_step
    return trace, firsts


def test_next_step_autoreset_has_the_same_transitions_with_the_reset_a_step_later():
    n = 4
    same = ebgail_rs.make_vec("cartpole-swingup", n, threads=2)
    next_ = ebgail_rs.make_vec(
        "cartpole-swingup", n, threads=2, autoreset_mode=AutoresetMode.NEXT_STEP
    )
    assert next_.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    # Swing-up episodes last 500 steps: 1,600 steps see at least two ends per copy.
    t_same, f_same = per_copy_trace(same, n, 1600, next_step=False)
    t_next, f_next = per_copy_trace(next_, n, 1600, next_step=True)
    for i in range(n):
        common = min(len(t_same[i]), len(t_next[i]))
        assert common >= 1500 and len(f_next[i]) >= 2
        assert t_same[i][:common] == t_next[i][:common], f"copy {i}"
        for a, b in zip(f_same[i], f_next[i]):
            assert a.tobytes() == b.tobytes()


def test_next_step_autoreset_reports_what_gymnasiums_sync_vector_env_reports():
    n = 4
    actions = random_actions("cartpole", 200, seed=1, batch=n)
    ours = ebgail_rs.make_vec("cartpole", n, threads=1, autoreset_mode="NextStep")
    ours.reset(seed=2)
    sync = SyncVectorEnv(
        [lambda: ebgail_rs.make("cartpole")] * n, autoreset_mode=AutoresetMode.NEXT_STEP
    )
    sync.reset(seed=2)
    for envs in (ours, sync):
        o, r, te, tr, infos = first_step_with_an_end(envs, actions)
        assert infos == {}
        ended = te | tr
        o2, r2, te2, tr2, infos2 = envs.step(actions[0])
        assert np.all(r2[ended] == 0.0) and not (te2[ended] | tr2[ended]).any()
        assert not np.array_equal(o[ended], o2[ended])


def test_disabled_autoreset_and_unknown_modes_are_refused():
    with pytest.raises(ValueError, match="DISABLED"):
        ebgail_rs.make_vec("cartpole", 2, autoreset_mode=AutoresetMode.DISABLED)
    with pytest.raises(ValueError, match="autoreset_mode='sometimes'"):
        ebgail_rs.make_vec("cartpole", 2, autoreset_mode="sometimes")


def test_a_step_releases_the_gil():
    """Another Python thread runs while a vectorised step is under way: with the GIL held it
    could not execute a single bytecode until the step returned."""
    envs = ebgail_rs.make_vec("humanoid", 16, threads=1)
    envs.reset(seed=0)
    actions = np.zeros((16, envs.single_action_space.shape[0]), np.float32)
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())

    ticker = threading.Thread(target=tick)
    ticker.start()
    try:
        inside = []
        for _ in range(5):
            started = time.perf_counter()
            envs.step(actions)
            ended = time.perf_counter()
            times = list(ticks)  # increasing: the ticker appends the clock
            inside.append(bisect.bisect_left(times, ended) - bisect.bisect_right(times, started))
    finally:
        stop.set()
        ticker.join()
    # 16 humanoids are about 3 ms of physics a step; the ticker records a time every few us.
    assert sum(inside) > 100, f"the other thread ran {inside} times during 5 steps"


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
