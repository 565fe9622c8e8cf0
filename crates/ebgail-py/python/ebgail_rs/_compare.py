"""The paper's comparison, one call: what ``cargo run -p compare -- --task ...`` does."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from . import _core


def _csv(value: Any) -> str:
    if isinstance(value, (str, int)):
        return str(value)
    return ",".join(str(v) for v in value)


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
    experts_dir: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """Runs the comparison and returns its combined summary (``OUT/summary.json``) as a dict.

    Each argument is the ``compare`` flag of the same name (``--task``, ``--learners``,
    ``--seeds``, ``--budget``, ``--trajectories``, ``--out``, ``--threads``, ``--quick``,
    ``--warm-start``, ``--set``, ``--experts``); what is not given keeps the command's
    default. Lists may be given as Python lists. ``set`` is a mapping
    ``{"gail.adversarial.reward_updates": 2}`` (values are written as JSON) or a list of
    ``"LEARNER.FIELD=VALUE"`` strings. The run writes the same files as the command: one JSON
    file per run under ``OUT/trajectories-N/runs/``, each size's ``summary.json``,
    ``summary.csv``, ``scores.png``, ``curves.png``, and the combined ``summary.json``,
    ``table.md``, ``figure2.png``, ``aggregate.png`` in ``OUT`` (default ``results/TASK``, or
    ``results`` for several tasks, relative to the working directory). Finished runs in
    ``OUT`` are reused, as the command does.

    It runs in Rust with the GIL released (other Python threads go on; Ctrl-C is seen when it
    returns). A bad argument is a ``ValueError``; a failure while running a ``RuntimeError``.
    """
    task = _csv(task)
    # `--flag=value` throughout, so that a value starting with `-` is not read as a flag.
    # Names are checked here so that a typo is a ValueError like any other bad argument (the
    # command reports it too, but as a failure of the run).
    valid = [t for t, *_ in _core.TASKS]
    for name in task.split(","):
        if name.strip() not in valid + ["all", ""]:
            raise ValueError(f"task: unknown task `{name}`; valid tasks: {', '.join(valid)}")
    args = [f"--task={task}"]
    if learners is not None:
        if isinstance(learners, str):
            learners = [learners]
        for name in learners:
            if name not in _core.learners():
                raise ValueError(
                    f"learners: unknown learner `{name}`; valid: {', '.join(_core.learners())}"
                )
        args.append(f"--learners={_csv(learners)}")
    if seeds is not None:
        args.append(f"--seeds={seeds}")
    if budget is not None:
        args.append(f"--budget={budget}")
    if trajectories is not None:
        args.append(f"--trajectories={_csv(trajectories)}")
    if out is None:
        several = task == "all" or "," in task
        out = "results" if several else _core.default_out(_core.Task(task).name)
    args.append(f"--out={os.fspath(out)}")
    if threads is not None:
        args.append(f"--threads={threads}")
    if quick:
        args.append("--quick")
    if warm_start is not None:
        args.append(f"--warm-start={warm_start}")
    if set is not None:
        items = (
            [f"{k}={json.dumps(v)}" for k, v in set.items()]
            if isinstance(set, Mapping)
            else [set] if isinstance(set, str) else list(set)
        )
        for item in items:
            args.append(f"--set={item}")
    if experts_dir is not None:
        args.append(f"--experts={os.fspath(experts_dir)}")
    _core.run_compare(args)
    with open(Path(out) / "summary.json", encoding="utf-8") as f:
        return json.load(f)
