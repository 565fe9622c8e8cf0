"""Rust and Python give bitwise the same trajectories for the same seeds and actions.

`ebgail_rs._core.rollout` and `vec_rollout` step `envs::make(task)` and `envs::VecEnv` in a
loop with no Python inside; here the same trajectories are stepped one call at a time from
Python (directly, through `gymnasium.make`'s wrappers, and through the vector env), and
every observation and reward must agree to the bit.
"""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import ebgail_rs
from ebgail_rs import _core

from conftest import bits, random_actions


def python_rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    trajectory, rewards, terminated, truncated = [obs], [], [], []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        trajectory.append(obs)
        rewards.append(r)
        terminated.append(term)
        truncated.append(trunc)
        if term or trunc:
            break
    return np.array(trajectory), np.array(rewards), terminated, truncated


@pytest.mark.parametrize("wrapped", [False, True], ids=["make", "gymnasium.make"])
def test_single_env_steps_are_rusts_bit_for_bit(task, wrapped):
    actions = random_actions(task, 300, seed=7)
    reference = _core.rollout(task, 123, actions)
    env = gym.make(ebgail_rs.gym_id(task)) if wrapped else ebgail_rs.make(task)
    obs, rewards, terminated, truncated = python_rollout(env, 123, actions)
    assert len(rewards) == len(reference["rewards"]) > 0
    assert np.array_equal(bits(obs), bits(reference["obs"]))
    # Python floats carry the f32 reward exactly.
    assert np.array_equal(bits(rewards), bits(reference["rewards"]))
    assert terminated == list(reference["terminated"])
    assert truncated == list(reference["truncated"])


def test_a_full_horizon_episode_matches_to_the_truncating_step():
    actions = np.zeros((600, 1), np.float32)
    reference = _core.rollout("mountain-car", 9, actions)
    obs, rewards, _, truncated = python_rollout(ebgail_rs.make("mountain-car"), 9, actions)
    assert len(rewards) == 500 and truncated[-1]
    assert np.array_equal(bits(obs), bits(reference["obs"]))


def fnv1a(data: bytes, h: int = 0xCBF29CE484222325) -> int:
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def test_python_stepping_reproduces_the_pinned_fingerprint(task):
    """The fingerprint the registry pins for each task (envs/registry/src/pinned.rs, the row
    its Gymnasium id is made from), recomputed from Python: the spec, then the fingerprint's
    actions stepped through `ebgail_rs.make`, resetting with seeds 0, 1, 2, ... after each
    episode end. So the id's version names the dynamics a Python user steps."""
    pinned = {t: fp for t, _, _, _, fp in _core.TASKS}[task]
    spec = _core.Task(task)
    u64 = lambda n: int(n).to_bytes(8, "little")  # noqa: E731
    f32 = lambda xs: np.asarray(xs, dtype="<f4").tobytes()  # noqa: E731
    h = fnv1a(
        spec.name.encode()
        + spec.family.capitalize().encode()  # Rust's `{:?}` of the family
        + u64(spec.obs_dim)
        + u64(spec.act_dim)
        + f32(spec.action_scale)
        + u64(spec.horizon)
        + f32([spec.control_dt])
    )
    env = ebgail_rs.make(task)
    episodes = 0
    obs, _ = env.reset(seed=episodes)
    h = fnv1a(f32(obs), h)
    actions = _core.fingerprint_actions(task)
    assert actions.shape == (_core.FINGERPRINT_STEPS, spec.act_dim)
    for action in actions:
        obs, r, term, trunc, info = env.step(action)
        flags = bytes([term, trunc, info.get("diverged", False)])
        h = fnv1a(f32(obs) + f32([r]) + flags, h)
        if term or trunc:
            episodes += 1
            obs, _ = env.reset(seed=episodes)
            h = fnv1a(f32(obs), h)
    assert episodes >= 2
    assert h == pinned == _core.fingerprint(task), f"{task}: {h:#x} != pinned {pinned:#x}"


@pytest.mark.parametrize("task", ["cartpole", "hopper"])
@pytest.mark.parametrize("threads", [1, 2])
def test_vector_env_steps_are_vecenvs_bit_for_bit(task, threads):
    n, steps = 5, 120
    actions = random_actions(task, steps, seed=3, batch=n)
    ref = _core.vec_rollout(task, n, 77, actions)
    envs = ebgail_rs.make_vec(task, n, threads=threads, autoreset_mode=AutoresetMode.SAME_STEP)
    obs, _ = envs.reset(seed=77)
    assert np.array_equal(bits(obs), bits(ref["obs"][0]))
    ended = 0
    for t in range(steps):
        obs, rewards, terminated, truncated, infos = envs.step(actions[t])
        assert np.array_equal(bits(obs), bits(ref["obs"][t + 1]))
        assert np.array_equal(bits(rewards.astype(np.float32)), bits(ref["rewards"][t]))
        assert np.array_equal(terminated, ref["terminated"][t])
        assert np.array_equal(truncated, ref["truncated"][t])
        for i in np.flatnonzero(terminated | truncated):
            assert np.array_equal(bits(infos["final_obs"][i]), bits(ref["final_obs"][t, i]))
            ended += 1
    if task == "cartpole":
        assert ended > 0, "no episode ended: the autoreset path went untested"


def test_each_copy_is_the_single_env_with_its_derived_seeds():
    """Copy i's k-th episode is the single env reset with derive_seed(derive_seed(s, i), k):
    the vector env and the single env agree, through two different Rust paths."""
    n, master, steps = 3, 11, 400
    actions = random_actions("cartpole", steps, seed=5, batch=n)
    envs = ebgail_rs.make_vec("cartpole", n, threads=1, autoreset_mode=AutoresetMode.SAME_STEP)
    first, _ = envs.reset(seed=master)
    episodes = [[[first[i]]] for i in range(n)]
    for t in range(steps):
        obs, _, terminated, truncated, infos = envs.step(actions[t])
        for i in range(n):
            if terminated[i] or truncated[i]:
                episodes[i][-1].append(infos["final_obs"][i])
                episodes[i].append([obs[i]])
            else:
                episodes[i][-1].append(obs[i])
    single = ebgail_rs.make("cartpole")
    checked = 0
    for i in range(n):
        stream = ebgail_rs.derive_seed(master, i)
        t0 = 0
        for k, episode in enumerate(episodes[i][:-1]):  # the last one is unfinished
            seed = ebgail_rs.derive_seed(stream, k)
            obs, _, _, _ = python_rollout(single, seed, actions[t0:, i])
            assert np.array_equal(bits(obs), bits(np.array(episode)))
            t0 += len(episode) - 1
            checked += 1
    assert checked >= n
