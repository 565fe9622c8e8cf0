"""Stable-Baselines3's env checker on all twelve tasks (scripts/python-checks.sh runs it)."""

import warnings

import gymnasium as gym
from stable_baselines3.common.env_checker import check_env

import ebgail_rs

failed = []
for task in ebgail_rs.task_names():
    for how, env in (("make", ebgail_rs.make(task)), ("gymnasium.make", gym.make(ebgail_rs.gym_id(task)))):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                check_env(env, warn=True)
            except Exception as e:  # noqa: BLE001 (report every task, then fail)
                failed.append(f"{task} ({how}): {type(e).__name__}: {e}")
                continue
        notes = sorted({str(w.message).splitlines()[0][:100] for w in caught})
        print(f"{task:16} {how:15} passed; warnings: {notes if notes else 'none'}")
if failed:
    raise SystemExit("SB3 check_env failed:\n" + "\n".join(failed))
print(f"SB3 check_env: {len(ebgail_rs.task_names())} tasks passed")
