"""The paper's comparison, one call: what ``cargo run -p compare -- --task ...`` does."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from typing import Any

from . import _core
from ._checks import whole


def _names(value: str | Iterable[str]) -> list[str]:
    """A name, a comma-separated list, or an iterable of names, as a list."""
    if isinstance(value, str):
        return [v.strip() for v in value.split(",") if v.strip()]
    return [str(v) for v in value]


def compare(
    task: str | Iterable[str],
    learners: Iterable[str] | None = None,
    seeds: int | None = None,
    budget: int | None = None,
    trajectories: int | Iterable[int] | None = None,
    out: str | os.PathLike | None = None,
    threads: int | None = None,
    quick: bool = False,
    warm_start: str | None = None,
    set: Mapping[str, Any] | Iterable[str] | None = None,  # noqa: A002 (the CLI's flag)
    stop_by: str | None = None,
    experts_dir: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """Runs the comparison and returns its combined summary (what it writes to
    ``OUT/summary.json``) as a dict.

    Each argument is the ``compare`` flag of the same name (``--task``, ``--learners``,
    ``--seeds``, ``--budget``, ``--trajectories``, ``--out``, ``--threads``, ``--quick``,
    ``--warm-start``, ``--set``, ``--stop-by``, ``--experts``); what is not given keeps the
    command's default. ``stop_by`` (``"2h30m"``, or a UTC time ``"2026-12-24T17:00:00Z"``)
    starts no run that its estimated CPU time says would not end by then; the runs passed
    over are missing from the summary, and a later call with the same ``out`` runs them. Lists may be given as Python lists. ``set`` is a mapping
    ``{"gail.adversarial.reward_updates": 2}`` (values are written as JSON) or a list of
    ``"LEARNER.FIELD=VALUE"`` strings. The run writes the same files as the command: one JSON
    file per run under ``OUT/trajectories-N/runs/``, each size's ``summary.json``,
    ``summary.csv``, ``scores.png``, ``curves.png``, and the combined ``summary.json``,
    ``table.md``, ``figure2.png``, ``aggregate.png`` in ``OUT`` (default ``results/TASK``, or
    ``results`` for several tasks, relative to the working directory). Finished runs in
    ``OUT`` are reused, as the command does.

    It calls the Rust function the command runs (``compare::run_comparison``) with typed
    arguments, with the GIL released (other Python threads go on; Ctrl-C is seen when it
    returns). A bad argument is a ``ValueError`` naming it; a failure while running a
    ``RuntimeError``.
    """
    tasks = _names(task)
    label = ",".join(tasks)
    if learners is not None:
        learners = _names(learners)
    if seeds is not None:
        seeds = whole(seeds, "seeds", label)
    if budget is not None:
        budget = whole(budget, "budget", label)
    if threads is not None:
        threads = whole(threads, "threads", label)
    if trajectories is not None:
        if isinstance(trajectories, str):  # "1,4,7,10", as the flag takes it
            sizes = [int(n) if n.strip().isdigit() else n for n in trajectories.split(",")]
        elif isinstance(trajectories, Iterable):
            sizes = list(trajectories)
        else:
            sizes = [trajectories]
        trajectories = [whole(n, "trajectories", label) for n in sizes]
    if set is None:
        overrides = []
    elif isinstance(set, Mapping):
        overrides = [f"{k}={json.dumps(v)}" for k, v in set.items()]
    elif isinstance(set, str):
        overrides = [set]
    else:
        overrides = list(set)
    summary = _core.compare(
        tasks,
        learners=learners,
        seeds=seeds,
        budget=budget,
        trajectories=trajectories,
        out=None if out is None else os.fspath(out),
        threads=threads,
        quick=bool(quick),
        warm_start=warm_start,
        overrides=overrides,
        stop_by=None if stop_by is None else str(stop_by),
        experts_dir=None if experts_dir is None else os.fspath(experts_dir),
    )
    return json.loads(summary)
