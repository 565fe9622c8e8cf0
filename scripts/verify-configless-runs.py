#!/usr/bin/env python3
"""Backs `compare migrate --assume-current-config` with measurements.

The oldest committed run files recorded no learner config. For every (results directory, task,
dataset size, learner) group of such files, this reruns seed 0 with today's code and defaults
for a short budget and checks that its learning curve is, bit for bit, the prefix of the
committed run's curve (the curve at step s depends only on training up to s), and for BC, which
takes no environment steps, that the final return is the same. Prints one line per group and
exits non-zero if any group differs.

    scripts/verify-configless-runs.py [--budget 200000] [--bin path/to/compare]
"""
import argparse
import collections
import glob
import json
import os
import subprocess
import sys
import tempfile

parser = argparse.ArgumentParser()
parser.add_argument("--budget", type=int, default=200_000)
parser.add_argument("--bin", default=None)
parser.add_argument("--only", default="", help="only groups whose line contains this text")
args = parser.parse_args()
root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
os.chdir(root)
binary = args.bin
if binary is None:
    subprocess.run(["cargo", "build", "--release", "-p", "compare"], check=True)
    binary = "target/release/compare"

groups = collections.OrderedDict()
for path in sorted(glob.glob("docs/results/**/runs/*.json", recursive=True)):
    run = json.load(open(path))
    if "config" in run:
        continue
    s = run["settings"]
    key = (path.split("/trajectories-")[0], s["task"], s["trajectories"], run["learner"])
    if run["seed"] == 0:
        groups[key] = (path, run)

failures = 0
for (where, task, trajectories, learner), (path, old) in groups.items():
    s = old["settings"]
    if args.only not in f"{where} {task} ({trajectories} traj.) {learner}":
        continue
    out = tempfile.mkdtemp(prefix=f"verify-{task}-{learner}-")
    # At least two curve points, however far apart the run's points are.
    points = old["curve"][:2]
    budget = min(max(args.budget, points[-1][0] if points else 0), s["budget"])
    command = [binary, "--threads", "1", "--task", task, "--learners", learner, "--seeds", "1",
               "--trajectories", str(trajectories), "--budget", str(budget),
               "--warm-start", s.get("warm_start", "none"), "--out", out]
    for o in s.get("overrides", []):
        if o.split(".")[0] in (learner, "bc"):
            command += ["--set", o]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    new = json.load(open(f"{out}/trajectories-{trajectories}/runs/{learner}-seed0.json"))
    if learner == "bc":
        same = new["final_return"] == old["final_return"]
        what = f"final return {new['final_return']!r} vs {old['final_return']!r}"
    else:
        prefix = [p for p in old["curve"] if p[0] <= budget]
        got = new["curve"][: len(prefix)]
        same = len(prefix) > 0 and got == prefix
        what = f"{len(prefix)} curve points up to {budget} steps"
    failures += not same
    print(f"{'same' if same else 'DIFFERENT'}: {where} {task} ({trajectories} traj.) {learner} "
          f"seed 0: {what}", flush=True)
sys.exit(1 if failures else 0)
