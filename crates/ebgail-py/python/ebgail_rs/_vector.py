"""N copies of a task as a ``gymnasium.vector.VectorEnv``, stepped on Rust threads."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from . import _core
from ._checks import whole

try:  # Gymnasium 1.1+
    from gymnasium.vector import AutoresetMode, VectorEnv
    from gymnasium.vector.utils import batch_space
except ImportError:  # Gymnasium 0.29 (what `imitation` 1.0 pins): the single envs still work
    AutoresetMode = None
    VectorEnv = object


class RustVectorEnv(VectorEnv):
    """``num_envs`` copies of a task in one Rust ``VecEnv``: each ``step`` moves every copy
    with the GIL released, on ``threads`` Rust threads (default: every core), reading the
    actions and writing the observations as whole arrays.

    Autoreset (``autoreset_mode``, recorded in ``metadata["autoreset_mode"]``) is one of
    Gymnasium's two automatic modes, reported exactly as Gymnasium's ``SyncVectorEnv`` with
    that mode reports them:

    - ``AutoresetMode.NEXT_STEP`` (the default, as for Gymnasium's own vector envs): the step
      that ends an episode returns its last observation; the copy's next ``step`` ignores its
      action and only resets it, returning the first observation with reward 0 and neither
      flag set. A blow-up is ``infos["diverged"]`` (masked by ``infos["_diverged"]``) in the
      step it happens.
    - ``AutoresetMode.SAME_STEP`` (what the Rust learners use): a copy whose episode ends is
      reset within the same ``step``; the returned observation is the new episode's first, and
      the last one of the episode that ended is in ``infos["final_obs"][i]`` (masked by
      ``infos["_final_obs"]``) with its info in ``infos["final_info"]``.

    ``AutoresetMode.DISABLED`` (resets left to the caller) is refused.

    The copies are split into one contiguous part per thread; the threads other than the
    caller's wait for the next step for up to 2 ms (spinning briefly, then yielding the core)
    before they sleep, so a loop that steps again within that time does not pay for waking
    them (about 100 us on a virtual machine).

    Seeding: ``reset(seed=s)`` starts copy ``i``'s ``k``-th episode with
    ``derive_seed(derive_seed(s, i), k)`` (``ebgail_rs.derive_seed``), so results never depend
    on the thread count; ``reset()`` draws ``s`` from ``self.np_random``. Stepping before the
    first ``reset`` is Gymnasium's ``ResetNeeded``, as for ``SyncVectorEnv`` and the single env.
    """

    def __init__(
        self,
        task: str,
        num_envs: int,
        threads: int | None = None,
        render_mode: str | None = None,
        autoreset_mode: Any = None,
    ):
        if AutoresetMode is None:
            raise ImportError(
                "RustVectorEnv follows Gymnasium 1.1+'s VectorEnv API (its autoreset modes); "
                f"this is gymnasium {gym.__version__}: pip install 'gymnasium>=1.1'"
            )
        if render_mode is not None:
            raise ValueError(
                f"task `{task}`: render_mode={render_mode!r}; the tasks have no renderer"
            )
        mode = AutoresetMode.NEXT_STEP if autoreset_mode is None else autoreset_mode
        try:
            mode = AutoresetMode(mode)
        except ValueError:
            raise ValueError(
                f"task `{task}`: autoreset_mode={autoreset_mode!r}: AutoresetMode.NEXT_STEP "
                "(the default) or AutoresetMode.SAME_STEP"
            ) from None
        if mode == AutoresetMode.DISABLED:
            raise ValueError(
                f"task `{task}`: AutoresetMode.DISABLED is not supported (it needs resets of "
                "single copies); use NEXT_STEP or SAME_STEP"
            )
        self._next_step = mode == AutoresetMode.NEXT_STEP
        single = _core.Task(task)
        self.task = single.name
        num_envs = whole(num_envs, "num_envs", self.task)
        if threads is not None:
            threads = whole(threads, "threads", self.task)
        # Seeded properly by the first `reset`, before which `step` is refused.
        self._vec = _core.VecTask(
            self.task, num_envs, 0, threads, "next-step" if self._next_step else "same-step"
        )
        self._reset_needed = True
        self._threads = self._vec.threads
        self.num_envs = num_envs
        self.single_observation_space = gym.spaces.Box(
            -np.inf, np.inf, shape=(single.obs_dim,), dtype=np.float32
        )
        self.single_action_space = gym.spaces.Box(
            -1.0, 1.0, shape=(single.act_dim,), dtype=np.float32
        )
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.metadata = {
            "render_modes": [],
            "render_fps": round(1.0 / single.control_dt),
            "autoreset_mode": mode,
        }
        self.render_mode = None
        self.horizon = single.horizon

    @property
    def threads(self) -> int:
        """Rust threads the copies are stepped on."""
        return self._threads

    def reset(
        self,
        *,
        seed: int | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None and not isinstance(seed, (int, np.integer)):
            raise ValueError(
                f"seed={seed!r}: RustVectorEnv takes one master seed (an int); copy i's "
                "episodes are seeded from it by derive_seed, not one seed per copy"
            )
        if seed is not None and not 0 <= seed < 2**64:
            raise ValueError(f"seed={seed}: master seeds are in [0, 2**64)")
        if options:
            raise ValueError(f"task `{self.task}`: reset takes no options, got {sorted(options)}")
        super().reset(seed=None if seed is None else int(seed))
        if seed is None:
            seed = int(self.np_random.integers(0, 2**64, dtype=np.uint64))
        obs = self._open().reset(int(seed))
        self._reset_needed = False
        return obs, {}

    def _open(self):
        if self._vec is None:
            raise gym.error.ClosedEnvironmentError(f"RustVectorEnv({self.task!r}) is closed")
        return self._vec

    def step(self, actions):
        vec = self._open()
        if self._reset_needed:
            raise gym.error.ResetNeeded(
                f"task `{self.task}`: call reset before step (the copies have no episode yet)"
            )
        actions = self._batch(actions)
        obs, rewards, terminated, truncated, final_obs, diverged = vec.step(actions)
        infos: dict[str, Any] = {}
        done = terminated | truncated
        if self._next_step:
            if diverged.any():
                infos = {"diverged": diverged.copy(), "_diverged": diverged.copy()}
        elif done.any():
            finished = np.flatnonzero(done)
            last = np.full(self.num_envs, None, dtype=object)
            for i in finished:
                last[i] = final_obs[i]
            final_info: dict[str, Any] = {}
            if diverged.any():
                final_info = {"diverged": diverged.copy(), "_diverged": diverged.copy()}
            infos = {
                "final_obs": last,
                "_final_obs": done.copy(),
                "final_info": final_info,
                "_final_info": done,
            }
        return obs, rewards, terminated, truncated, infos

    def _batch(self, actions) -> np.ndarray:
        """``actions`` as the ``(num_envs, act_dim)`` float32 array the copies take."""
        expected = (self.num_envs, self.single_action_space.shape[0])
        try:
            batch = np.asarray(actions, dtype=np.float32)
        except (TypeError, ValueError) as e:
            raise ValueError(
                f"task `{self.task}`: actions must be a {expected} array of floats ({e})"
            ) from None
        if batch.shape != expected:
            raise ValueError(
                f"task `{self.task}`: actions have shape {batch.shape}, the vector env takes "
                f"{expected} (one row per copy)"
            )
        return batch

    def close_extras(self, **kwargs: Any) -> None:
        self._vec = None

    def __repr__(self) -> str:
        mode = self.metadata["autoreset_mode"]
        return (
            f"RustVectorEnv({self.task!r}, num_envs={self.num_envs}, threads={self.threads}, "
            f"autoreset_mode={mode})"
        )
