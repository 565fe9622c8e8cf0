"""ebgail-rs from Python: the paper's twelve tasks as Gymnasium environments, a vectorised
runner on Rust threads, the experts' demonstrations, and the EB-GAIL comparison.

>>> import gymnasium, ebgail_rs
>>> env = ebgail_rs.make("hopper")              # or gymnasium.make("ebgail_rs/Hopper-v1")
>>> obs, info = env.reset(seed=0)
>>> envs = ebgail_rs.make_vec("hopper", 16)     # a gymnasium.vector.VectorEnv

Every task is registered with Gymnasium as ``ebgail_rs/NAME-vN`` (``ebgail_rs.ids()``); the
version changes whenever the task's dynamics do. ``ebgail_rs/CartPole-v1``,
``ebgail_rs/MountainCar-v1`` and ``ebgail_rs/Acrobot-v1`` share their names with Gymnasium's
classic-control tasks but are the paper's continuous-action tasks, with other rewards on other
scales (cart-pole's expert returns 5,000 over 500 steps): Gymnasium's returns and
hyperparameters do not carry over.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from . import _core
from ._compare import compare
from ._demos import Demonstrations, demonstrations
from ._env import RustEnv
from ._vector import RustVectorEnv

__version__ = _core.VERSION
derive_seed = _core.derive_seed

#: (task, Gymnasium id) for every task, in the paper's order.
TASKS = [(task, gym_id) for task, _, _, gym_id, _ in _core.TASKS]
_ID_OF = dict(TASKS)

__all__ = [
    "Demonstrations",
    "RustEnv",
    "RustVectorEnv",
    "TASKS",
    "compare",
    "demonstrations",
    "derive_seed",
    "gym_id",
    "ids",
    "make",
    "make_vec",
    "task_names",
]


def task_names() -> list[str]:
    """Every task's registry name (``cartpole``, ..., ``humanoid``)."""
    return [t for t, _ in TASKS]


def ids() -> list[str]:
    """Every task's Gymnasium id (``ebgail_rs/CartPole-v1``, ...)."""
    return [i for _, i in TASKS]


def gym_id(task: str) -> str:
    """The Gymnasium id of a registry name."""
    if task not in _ID_OF:
        raise ValueError(f"unknown task `{task}`; valid tasks: {', '.join(task_names())}")
    return _ID_OF[task]


def make(task: str, render_mode: str | None = None) -> RustEnv:
    """The task as a ``gymnasium.Env`` without Gymnasium's wrappers (what
    ``gymnasium.make(gym_id(task)).unwrapped`` is); its ``spec`` is the registered one."""
    env = RustEnv(task, render_mode=render_mode)
    env.spec = gym.spec(gym_id(env.task))
    return env


def make_vec(
    task: str, num_envs: int, threads: int | None = None, autoreset_mode: Any = None
) -> RustVectorEnv:
    """``num_envs`` copies of the task as one ``gymnasium.vector.VectorEnv`` stepped on
    ``threads`` Rust threads (default: every core), with Gymnasium's default next-step
    autoreset unless ``autoreset_mode`` says otherwise (``AutoresetMode.SAME_STEP``, what the
    Rust learners use; see ``RustVectorEnv``); what
    ``gymnasium.make_vec(gym_id(task), num_envs, vectorization_mode="vector_entry_point")``
    returns."""
    envs = RustVectorEnv(task, num_envs, threads=threads, autoreset_mode=autoreset_mode)
    envs.spec = gym.spec(gym_id(envs.task))
    return envs


def _register() -> None:
    for task, gid in TASKS:
        if gid in gym.registry:
            continue
        kwargs = {"task": task}
        try:
            gym.register(
                id=gid,
                entry_point="ebgail_rs._env:RustEnv",
                vector_entry_point="ebgail_rs._vector:RustVectorEnv",
                kwargs=kwargs,
            )
        except TypeError:  # Gymnasium 0.29 has no vector entry points
            gym.register(id=gid, entry_point="ebgail_rs._env:RustEnv", kwargs=kwargs)


_register()
