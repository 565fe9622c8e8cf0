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


def test_spaces_metadata_and_make_vec():
    envs = gym.make_vec("ebgail_rs/Hopper-v1", num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(envs, ebgail_rs.RustVectorEnv) and envs.num_envs == 4
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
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


class DerivedSeeds(gym.Wrapper):
    """Copy `i` of a vector env reset with master seed `master`: its `k`-th episode starts from
    `derive_seed(derive_seed(master, i), k)`, as RustVectorEnv's copies do, whatever seed
    SyncVectorEnv asks for."""

    def __init__(self, env, master, i):
        super().__init__(env)
        self.stream = ebgail_rs.derive_seed(master, i)
        self.episodes = 0

    def reset(self, *, seed=None, options=None):
        seed = ebgail_rs.derive_seed(self.stream, self.episodes)
        self.episodes += 1
        return self.env.reset(seed=seed, options=options)


def assert_same(a, b, where):
    """Equal values of the same types, dtypes and shapes, floats to the bit, recursively."""
    assert type(a) is type(b), f"{where}: {type(a)} != {type(b)}"
    if isinstance(a, dict):
        assert a.keys() == b.keys(), f"{where}: {sorted(a)} != {sorted(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        assert (a.dtype, a.shape) == (b.dtype, b.shape), f"{where}: {a.dtype} {b.dtype}"
        if a.dtype == object:
            for i, (x, y) in enumerate(zip(a, b)):
                assert_same(x, y, f"{where}[{i}]")
        else:
            assert a.tobytes() == b.tobytes(), f"{where}: {a} != {b}"
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


@pytest.mark.parametrize("mode", [None, AutoresetMode.SAME_STEP], ids=["default", "same-step"])
def test_autoreset_is_gymnasiums_sync_vector_env_step_for_step(mode):
    """The default (Gymnasium's next-step mode) and same-step mode against SyncVectorEnv of
    the same task in the same mode: every step's observations, rewards, flags and infos, the
    steps after an episode's end included, and the metadata."""
    n, master = 4, 2
    actions = random_actions("cartpole", 300, seed=1, batch=n)
    ours = ebgail_rs.make_vec("cartpole", n, threads=2, autoreset_mode=mode)
    sync = SyncVectorEnv(
        [lambda i=i: DerivedSeeds(ebgail_rs.make("cartpole"), master, i) for i in range(n)],
        **({} if mode is None else {"autoreset_mode": mode}),
    )
    assert_same(ours.metadata, sync.metadata, "metadata")
    assert_same(ours.reset(seed=master), sync.reset(), "reset")
    ends = 0
    for t, a in enumerate(actions):
        step = ours.step(a)
        assert_same(step, sync.step(a), f"step {t}")
        ends += int((step[2] | step[3]).sum())
    assert ends >= 2 * n, "too few episode ends to test the autoreset"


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
    same = ebgail_rs.make_vec(
        "cartpole-swingup", n, threads=2, autoreset_mode=AutoresetMode.SAME_STEP
    )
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


def test_stepping_before_reset_is_reset_needed():
    envs = ebgail_rs.make_vec("hopper", 2)
    with pytest.raises(gym.error.ResetNeeded, match="hopper.*reset"):
        envs.step(np.zeros((2, 3), np.float32))
    envs.reset(seed=0)
    envs.step(np.zeros((2, 3), np.float32))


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
    # A flat action (one copy's) for the whole batch.
    with pytest.raises(ValueError, match=r"hopper.*actions have shape \(3,\).*\(2, 3\)"):
        envs.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="hopper.*actions must be"):
        envs.step([["a", "b", "c"]] * 2)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(num_envs=-1), "num_envs=-1"),
        (dict(num_envs=2.5), "num_envs=2.5"),
        (dict(num_envs="4"), "num_envs='4'"),
        (dict(num_envs=2, threads=-2), "threads=-2"),
        (dict(num_envs=2, threads=1.5), "threads=1.5"),
        (dict(num_envs=2, threads=0), "threads=0"),
        (dict(num_envs=2, threads=5000), "threads=5000"),
    ],
)
def test_bad_counts_are_value_errors_naming_the_argument_and_the_task(kwargs, message):
    with pytest.raises(ValueError, match=f"task `hopper`: {message}"):
        ebgail_rs.make_vec("hopper", **kwargs)
