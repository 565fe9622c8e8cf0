"""Software nobody here wrote judges the environments: Gymnasium's own env checker."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ebgail_rs



def unbounded(message: str) -> bool:
    """What check_env says about any unbounded Box observation space ("A Box observation
    space minimum value is -infinity...", and the same of the maximum; Gymnasium's MuJoCo
    tasks get both). Every other warning fails the tests."""
    return "A Box observation space m" in message and "infinity" in message


def checked(env) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    return [str(w.message) for w in caught if not unbounded(str(w.message))]


def test_gymnasium_check_env_passes(task):
    assert checked(ebgail_rs.make(task)) == []


def test_gymnasium_make_finds_the_versioned_id_and_its_env_passes(task):
    gid = ebgail_rs.gym_id(task)
    assert gid.startswith("ebgail_rs/") and gid.endswith("-v1")
    env = gym.make(gid)
    assert isinstance(env.unwrapped, ebgail_rs.RustEnv) and env.unwrapped.task == task
    assert env.spec.id == gid
    assert checked(env.unwrapped) == []


def test_spaces_are_the_tasks():
    env = ebgail_rs.make("hopper")
    assert env.observation_space == gym.spaces.Box(-np.inf, np.inf, (11,), np.float32)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    assert env.render_mode is None and env.horizon == 1000
    with pytest.raises(ValueError, match="render_mode"):
        ebgail_rs.make("hopper", render_mode="human")


def test_the_horizon_truncates_and_termination_is_separate():
    env = ebgail_rs.make("mountain-car")
    env.reset(seed=1)
    for t in range(1, env.horizon + 1):
        _, _, terminated, truncated, _ = env.step(np.zeros(1, np.float32))
        if terminated:
            pytest.fail("mountain car with no push should not reach the goal")
        assert truncated == (t == env.horizon)
    # Cart-pole pushed one way falls over: terminated, not truncated.
    env = ebgail_rs.make("cartpole")
    env.reset(seed=1)
    for _ in range(100):
        _, reward, terminated, truncated, _ = env.step(np.ones(1, np.float32))
        if terminated:
            break
    assert terminated and not truncated and reward == 0.0


def test_bad_actions_are_errors_naming_the_task():
    env = ebgail_rs.make("hopper")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="hopper.*3"):
        env.step(np.zeros(2, np.float32))
    with pytest.raises(ValueError, match="hopper.*finite"):
        env.step(np.array([0.0, np.nan, 0.0], np.float32))
    with pytest.raises(ValueError, match="hopper"):
        env.step("forward")
    # The episode is untouched and goes on; lists and float64 are converted.
    env.step([0.1, 0.2, 0.3])
    env.step(np.array([0.1, 0.2, 0.3]))
    with pytest.raises(ValueError, match="unknown task `hoper`"):
        ebgail_rs.make("hoper")


def test_stepping_after_the_end_needs_a_reset():
    env = ebgail_rs.make("cartpole")
    env.reset(seed=0)
    terminated = False
    while not terminated:
        _, _, terminated, _, _ = env.step(np.ones(1, np.float32))
    with pytest.raises(gym.error.ResetNeeded, match="cartpole"):
        env.step(np.ones(1, np.float32))


def test_unseeded_resets_follow_the_seeded_generator():
    env = ebgail_rs.make("hopper")
    first, _ = env.reset(seed=5)
    second, _ = env.reset()
    again, _ = env.reset(seed=5)
    second_again, _ = env.reset()
    assert np.array_equal(first, again) and np.array_equal(second, second_again)
    assert not np.array_equal(first, second)
    with pytest.raises(ValueError, match="2\\*\\*64"):
        env.reset(seed=2**64)
