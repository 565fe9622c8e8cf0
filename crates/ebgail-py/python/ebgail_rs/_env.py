"""One task as a ``gymnasium.Env``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from . import _core


class RustEnv(gym.Env):
    """A task of ebgail-rs, stepped in Rust exactly as the Rust learners step it.

    The observation space is an unbounded ``Box`` of float32 (the tasks bound no observation,
    as Gymnasium's MuJoCo tasks do not); the action space is ``Box(-1, 1)`` of float32, the
    tasks' own action range: actions outside it are clipped, a NaN or a wrong length is a
    ``ValueError`` naming the task. The time limit is the task's horizon: the step that reaches
    it returns ``truncated=True`` (``terminated`` is failure or success inside the MDP). After
    a physics blow-up the step returns ``terminated=True`` and ``info == {"diverged": True}``.

    ``reset(seed=s)`` starts from the Rust reset seed ``s`` itself, so a trajectory here is bit
    for bit the one ``envs::make(task)`` gives in Rust for the same seed and actions;
    ``reset()`` without a seed draws the next seed from ``self.np_random``.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, task: str, render_mode: str | None = None):
        if render_mode is not None:
            raise ValueError(
                f"task `{task}`: render_mode={render_mode!r}; the tasks have no renderer, "
                "only render_mode=None"
            )
        self._task = _core.Task(task)
        self.task = self._task.name
        self.horizon = self._task.horizon
        self.control_dt = self._task.control_dt
        self.observation_space = gym.spaces.Box(
            -np.inf, np.inf, shape=(self._task.obs_dim,), dtype=np.float32
        )
        self.action_space = gym.spaces.Box(
            -1.0, 1.0, shape=(self._task.act_dim,), dtype=np.float32
        )
        self.metadata = {
            "render_modes": [],
            "render_fps": round(1.0 / self.control_dt),
        }
        self.render_mode = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None and not 0 <= seed < 2**64:
            raise ValueError(f"seed={seed}: reset seeds are in [0, 2**64)")
        super().reset(seed=seed)
        if options:
            raise ValueError(
                f"task `{self.task}`: reset takes no options, got {sorted(options)}"
            )
        if seed is None:
            seed = int(self.np_random.integers(0, 2**64, dtype=np.uint64))
        return self._task.reset(seed), {}

    def step(self, action):
        return self._task.step(action)

    def render(self) -> None:
        return None

    @property
    def divergences(self) -> int:
        """Episodes that ended in a physics blow-up since this env was made."""
        return self._task.divergences

    def __repr__(self) -> str:
        return f"RustEnv({self.task!r})"
