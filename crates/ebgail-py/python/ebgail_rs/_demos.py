"""The experts' demonstrations as numpy arrays, and as ``imitation``'s trajectories."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from . import _core
from ._checks import whole


@dataclass(frozen=True)
class Demonstrations:
    """Whole expert episodes of one task, row-major as ``experts/TASK/demos.npz`` stores them.

    ``obs[t]`` is the observation before action ``acts[t]`` (in the task's ``[-1, 1]``
    units) and ``rews[t]`` its true reward; episode ``e`` is rows
    ``episode_starts[e] : episode_starts[e + 1]`` (or to the end), ended by termination if
    ``episode_terminated[e]`` (else by the time limit), and its last observation, after its
    last action, is ``final_obs[e]`` (replayed in Rust from the recording's seed, and checked
    to re-create every stored row bit for bit).
    """

    task: str
    obs: np.ndarray
    acts: np.ndarray
    rews: np.ndarray
    episode_starts: np.ndarray
    episode_terminated: np.ndarray
    final_obs: np.ndarray

    def __len__(self) -> int:
        return len(self.episode_starts)

    def episode_rows(self, e: int) -> slice:
        """Rows of episode ``e``."""
        if not 0 <= e < len(self):
            raise IndexError(f"episode {e}: there are {len(self)}")
        end = self.episode_starts[e + 1] if e + 1 < len(self) else len(self.rews)
        return slice(int(self.episode_starts[e]), int(end))

    def episode_returns(self) -> np.ndarray:
        """Undiscounted return of every episode (summed in float64)."""
        return np.array(
            [self.rews[self.episode_rows(e)].sum(dtype=np.float64) for e in range(len(self))]
        )

    def to_imitation(self) -> list:
        """The episodes as ``imitation.data.types.TrajectoryWithRew`` (observations
        ``(T + 1, obs_dim)``, the final one included), for ``imitation``'s BC, GAIL, AIRL...

        Needs the optional ``imitation`` package (``pip install imitation``).
        """
        try:
            from imitation.data.types import TrajectoryWithRew
        except ImportError as e:
            raise ImportError(
                "Demonstrations.to_imitation needs HumanCompatibleAI's `imitation` "
                "(pip install imitation); the numpy arrays need nothing more"
            ) from e
        out = []
        for e in range(len(self)):
            rows = self.episode_rows(e)
            out.append(
                TrajectoryWithRew(
                    obs=np.concatenate([self.obs[rows], self.final_obs[e : e + 1]]),
                    acts=self.acts[rows].copy(),
                    infos=None,
                    terminal=bool(self.episode_terminated[e]),
                    rews=self.rews[rows].copy(),
                )
            )
        return out


def demonstrations(
    task: str,
    trajectories: int | None = None,
    experts_dir: str | os.PathLike | None = None,
) -> Demonstrations:
    """The committed expert demonstrations of ``task``.

    ``trajectories`` takes the first N episodes (default: every committed one); past the
    committed count more are recorded from the committed expert, as ``compare`` does.
    ``experts_dir`` is the folder of one folder per task (default: the ``experts/`` of the
    repository this package was built from).
    """
    name = _core.Task(task).name
    if trajectories is not None:
        trajectories = whole(trajectories, "trajectories", name)
    arrays = _core.demonstrations(
        name, trajectories, None if experts_dir is None else os.fspath(experts_dir)
    )
    return Demonstrations(task=name, **arrays)
