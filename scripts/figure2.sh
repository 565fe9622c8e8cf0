#!/usr/bin/env bash
# The paper's Figure 2 from our own runs, into docs/results/figure2/TASK/ (one folder per dataset
# size), then merged into docs/results/figure2/summary.json, figure2.png and aggregate.png by
# `compare report`. Resumable: kill it at any time and rerun; finished runs are skipped, and
# the runs in flight resume from their checkpoints (saved every 5 minutes, `compare
# --checkpoint-every`) with the numbers of an unstopped run.
#
#   scripts/figure2.sh next     # the grid's queue, most information per CPU-hour first: each
#                               # step runs what it lacks and passes on, so a rerun picks up at
#                               # the first unfinished step by itself (the steps: `queue` below)
#   scripts/figure2.sh 1        # Walker, Half-Cheetah, Swimmer (25 traj.), Simple Humanoid and
#                               # Humanoid (80 traj.), 5 seeds, the protocol's budget
#   scripts/figure2.sh 2        # the five basic tasks over 1, 4, 7, 10 trajectories, 10 seeds
#   scripts/figure2.sh 3        # Hopper and Ant over 4, 11, 18, 25 trajectories, 5 seeds
#   scripts/figure2.sh all      # every task at the protocol's sizes, 10 seeds (the whole figure)
#   scripts/figure2.sh report   # only merge what is finished
#   scripts/figure2.sh steps    # print the queue's steps, one a line, and run nothing
#                               # (`scripts/progress.py` reads them)
#
# STOP_BY=TIME starts no run that would still be running at TIME (any time GNU `date -d` reads:
# `17:00`, `now + 2 hours 30 minutes`), by the run's estimated CPU time, so that a job with a
# wall-time limit loses no run in flight; what it passes over, the next invocation runs. The
# estimate is of an idle core: leave a margin. STUDIES=0 makes `next` pass over the budget
# studies altogether (each runs for hours without a break), MUJOCO=0 the MuJoCo panels.
#
# TASKS=cartpole,acrobot runs only those tasks of a numbered block; JOBS=2 (the default) runs
# in two processes of one thread each (results do not depend on threads): a numbered block's
# tasks split between them; in `next` each walks the whole queue, taking each step's next run
# that no other process has claimed (so a second `next` started beside one joins it).
set -euo pipefail
cd "$(dirname "$0")/.."
block="${1:?usage: scripts/figure2.sh next|1|2|3|all|report|steps}"
out=docs/results/figure2
case "$block" in
  1) tasks=walker,half-cheetah,swimmer,simple-humanoid,humanoid; grid=(--seeds 5) ;;
  2) tasks=cartpole,cartpole-swingup,mountain-car,acrobot,double-pendulum
     grid=(--trajectories 1,4,7,10 --seeds 10) ;;
  3) tasks=hopper,ant; grid=(--trajectories 4,11,18,25 --seeds 5) ;;
  all) tasks=cartpole,cartpole-swingup,mountain-car,acrobot,double-pendulum,swimmer,hopper,walker,half-cheetah,ant,simple-humanoid,humanoid
     grid=(--seeds 10) ;;
  report|next|steps) tasks="" ;;
  *) echo "unknown block $block: next, 1, 2, 3, all, report or steps" >&2; exit 2 ;;
esac
tasks="${TASKS:-$tasks}"
# BIN=path uses an already built compare instead of building one.
source scripts/compare-binary.sh
if [ "$block" != steps ]; then
  bin="$(compare_binary)"
fi
# One deadline for every step, fixed now (`--stop-by` takes a UTC time).
stop_by=()
if [ -n "${STOP_BY:-}" ]; then
  stop_by=(--stop-by "$(date -u -d "$STOP_BY" +%Y-%m-%dT%H:%M:%SZ)")
fi
if [ -n "$tasks" ]; then
  IFS=, read -r -a list <<< "$tasks"
  jobs="${JOBS:-2}"
  for ((j = 0; j < jobs; j++)); do
    (
      for ((k = j; k < ${#list[@]}; k += jobs)); do
        t="${list[$k]}"
        # `all` uses each task's protocol sizes; `--task all` is not used so that each task
        # keeps its own folder even when run alone.
        extra=()
        if [ "$block" = all ]; then
          case "$t" in
            cartpole|cartpole-swingup|mountain-car|acrobot|double-pendulum) extra=(--trajectories 1,4,7,10) ;;
            simple-humanoid|humanoid) extra=(--trajectories 80,160,240) ;;
            *) extra=(--trajectories 4,11,18,25) ;;
          esac
        fi
        # The calibration runs price the runs of tasks the grid has not run yet (plan, ETA).
        "$bin" --threads 1 --task "$t" "${grid[@]}" "${extra[@]}" --out "$out/$t" \
          --costs-from docs/results/calibration "${stop_by[@]}" \
          > "$out/.log-$t.txt" 2>&1 || echo "$t failed: see $out/.log-$t.txt" >&2
      done
    ) &
  done
  wait
fi

basic=cartpole,cartpole-swingup,mountain-car,acrobot,double-pendulum
locomotion=swimmer,hopper,walker,half-cheetah,ant
humanoids=simple-humanoid,humanoid
# One step of the queue: `step NAME TASKS TRAJECTORIES SEEDS LEARNERS`, run by each of the
# queue's JOBS workers at once: every run is claimed by the worker that trains it (a lock file
# beside its run file), so the workers share the step's runs, and one that finds nothing left
# to claim goes on to the next step while the other ends its last run. A step of several tasks
# is one sweep over all of them (each task in its own folder).
step() {
  local name="$1" tasks="$2" sizes="$3" seeds="$4" learners="$5"
  if [ "$block" = steps ]; then
    echo "step $name $tasks $sizes $seeds $learners"
    return
  fi
  say "== $name: $tasks at $sizes trajectories, $seeds seeds, $learners"
  # One task's sweep writes into its --out itself, several tasks' into --out/TASK.
  local into="$out" log="$out/.log-$name.txt"
  if [[ "$tasks" != *,* ]]; then
    into="$out/$tasks"
    log="$out/.log-$tasks.txt"
  fi
  "$bin" --threads 1 --task "$tasks" --trajectories "$sizes" --seeds "$seeds" \
    --learners "$learners" --out "$into" --costs-from docs/results/calibration \
    --shard 0/1 "${stop_by[@]}" >> "$log" 2>&1 \
    || echo "$tasks ($name, worker $worker) failed: see $log" >&2
}
# A budget study: `study TASK TRAJECTORIES SEEDS LEARNERS` runs them at the locomotion protocol's
# 25M steps into docs/results/experiments/TASK-25m, to see where their curves flatten before the
# grid's cells of the task are run at a budget. The first 5M steps of each run repeat the 5M-step
# grid run of the same seed (`scripts/budget-prefix.py` checks it).
study() {
  local task="$1" sizes="$2" seeds="$3" learners="$4"
  if [ "$block" = steps ]; then
    echo "study $task-25m $task $sizes $seeds $learners"
    return
  fi
  if [ "${STUDIES:-1}" = 0 ]; then
    say "== budget study of $task passed over (STUDIES=0)"
    return
  fi
  say "== budget study: $task at $sizes trajectories, $seeds seeds, $learners, 25M steps"
  "$bin" --threads 1 --task "$task" --trajectories "$sizes" --seeds "$seeds" \
    --learners "$learners" --budget 25000000 --out "docs/results/experiments/$task-25m" \
    --costs-from "$out/$task" --shard 0/1 "${stop_by[@]}" \
    >> "$out/.log-$task-25m.txt" 2>&1 \
    || echo "$task budget study (worker $worker) failed: see $out/.log-$task-25m.txt" >&2
  "$bin" report "docs/results/experiments/$task-25m" > /dev/null || true
}
# A panel on the paper's physics: `panel TASK TRAJECTORIES SEEDS` runs every learner on the
# MuJoCo twin of a locomotion task (`TASK-mujoco`, the rapier task's protocol) into
# docs/results/mujoco/TASK-mujoco, with a compare built with `--features mujoco` ($BIN_MUJOCO, or
# built here once; docs/mujoco.md); `panel TASK TRAJECTORIES SEEDS LEARNERS BUDGET` runs those
# learners at BUDGET steps instead, into docs/results/mujoco/TASK-mujoco-NNm (a budget study,
# priced from the panel's own runs). Without MuJoCo (scripts/mujoco-setup.sh not run) or with
# MUJOCO=0, `next` passes over the panels and goes on with the grid.
mujoco_bin=none
if [ "$block" = next ] && [ "${MUJOCO:-1}" != 0 ]; then
  if [ -n "${BIN_MUJOCO:-}" ]; then
    mujoco_bin="$BIN_MUJOCO"
  elif cargo build --release -p compare --features mujoco > "$out/.log-mujoco-build.txt" 2>&1; then
    mujoco_bin="$(mktemp -d)/compare"
    cp target/release/compare "$mujoco_bin"
    # Back to the build without MuJoCo at target/release/compare (cargo keeps both, so this
    # only copies it back): scripts/progress.py's grid plan must not count the MuJoCo tasks.
    cargo build --release -p compare >> "$out/.log-mujoco-build.txt" 2>&1 || true
  fi
fi
panel() {
  local task="$1-mujoco" sizes="$2" seeds="$3" learners="${4:-bc,gcl,gail,ebgail}" budget="${5:-}"
  local name="$task" at=()
  if [ -n "$budget" ]; then
    name="$task-$((budget / 1000000))m"
    at=(--budget "$budget")
    # Priced per step from the panel's runs at the protocol's budget, once there are some.
    if compgen -G "docs/results/mujoco/$task/trajectories-*/runs/*.json" > /dev/null; then
      at+=(--costs-from "docs/results/mujoco/$task")
    fi
  fi
  if [ "$block" = steps ]; then
    echo "panel $name $task $sizes $seeds $learners ${budget:-protocol}"
    return
  fi
  if [ "$mujoco_bin" = none ]; then
    say "== panel $name passed over: no MuJoCo build (MUJOCO=0, or see $out/.log-mujoco-build.txt)"
    return
  fi
  say "== panel: $name at $sizes trajectories, $seeds seeds, $learners${budget:+, $budget steps}"
  local into="docs/results/mujoco/$name"
  mkdir -p "$into"
  "$mujoco_bin" --threads 1 --task "$task" --trajectories "$sizes" --seeds "$seeds" \
    --learners "$learners" "${at[@]}" --out "$into" --shard 0/1 "${stop_by[@]}" >> "$into/.log.txt" 2>&1 \
    || echo "$name panel (worker $worker) failed: see $into/.log.txt" >&2
  scripts/mujoco-report.sh "$mujoco_bin" || true
}
# A MuJoCo expert the panels still lack: `expert TASK` trains the expert of `TASK-mujoco` with
# TRPO (`compare expert`, the recipe of the task's family: 25M steps for a locomotion task,
# checkpointed every iteration, so a stopped queue resumes it) into experts/TASK-mujoco, on
# worker 0 alone while the other workers go on with the queue. A task with an expert (its
# meta.json, written whether or not the expert met its criterion, which it records) is passed
# over, so one that missed it is not trained again here.
expert() {
  local task="$1-mujoco"
  if [ "$block" = steps ]; then
    echo "expert $task"
    return
  fi
  if [ "$mujoco_bin" = none ] || [ -f "experts/$task/meta.json" ] || [ "$worker" != 0 ]; then
    return
  fi
  say "== expert: $task, TRPO on the true reward"
  "$mujoco_bin" expert --task "$task" --threads 1 >> "$out/.log-expert-$task.txt" 2>&1 \
    || echo "the $task expert failed: see $out/.log-expert-$task.txt" >&2
}
# The order of the remaining grid. First what the protocol's subsampling changed: BC everywhere
# (seconds a run), the adversarial learners where their data changed (cart-pole's step, the
# swing-up's BC start), the double pendulum at its new budget, and GCL, whose demonstration
# density is fitted to the subsampled pairs; then the MuJoCo panels not yet run, seeds 5-9
# where 5 exist, and the sizes not yet run. The humanoids run at the 15M steps their 25M-step
# studies chose (docs/results/experiments/simple-humanoid-25m and humanoid-25m, the latter a
# step of this queue), each Humanoid step beside Simple Humanoid's, the first of them before the
# panels' late seeds.
queue() {
  step protocol-bc "$basic" 1,4,7,10 10 bc
  step protocol-bc "$locomotion" 4,11,18,25 10 bc
  step protocol-bc "$humanoids" 80,160,240 10 bc
  step protocol-data cartpole 1,4,7,10 10 gcl,gail,ebgail
  step protocol-gcl mountain-car 1,4,7,10 10 gcl
  step protocol-data cartpole-swingup 1,4,7,10 10 gcl,gail,ebgail
  step double-pendulum-budget double-pendulum 1,4,7,10 10 gcl,gail,ebgail
  step protocol-gcl acrobot 1,4,7,10 10 gcl
  study humanoid 80 2 gail,ebgail
  step protocol-gcl hopper 4,11,25 5 gcl
  step protocol-gcl swimmer,walker,half-cheetah,ant 25 5 gcl
  # The paper's physics next to ours, cheapest first (of the three the Ant's physics is the
  # dearest on MuJoCo, docs/performance.md), beside the Hopper and Half-Cheetah panels already run. The
  # Walker's adversarial curves all still rise at 5M steps, so GAIL and EB-GAIL run on to
  # GAIL's 25M there, as on Half-Cheetah (docs/results/progress.md prices each step).
  panel walker 4,25 5
  panel swimmer 4,25 5
  panel walker 25 5 gail,ebgail 25000000
  # The one MuJoCo task without an expert yet, for a Humanoid panel to come.
  expert humanoid
  # Seeds 5-9 of the panels run, cheapest first: on the four tasks run on both engines the
  # verdict between GAIL and EB-GAIL is the engine's (docs/mujoco.md, "The same comparison on
  # both engines"), so the MuJoCo cells come before the rapier ones' late seeds.
  panel half-cheetah 4,25 10
  # The humanoids' cells at their new budget, GAIL and EB-GAIL on the first five seeds: the
  # grid is reported at the protocol's budgets, so until these run neither humanoid counts in
  # the verdict against GAIL (their 5M-step runs are left out, docs/results.md).
  step humanoid-budget "$humanoids" 80 5 gail,ebgail
  panel hopper 4,25 10
  panel swimmer 4,25 10
  panel walker 4,25 10
  panel ant 4,25 5
  step ten-seeds hopper 4,25 10 gcl,gail,ebgail
  step ten-seeds swimmer,walker,half-cheetah 25 10 gcl,gail,ebgail
  step ten-seeds simple-humanoid 80 10 gcl,gail,ebgail
  step ten-seeds humanoid 80 10 gcl,gail,ebgail
  step ten-seeds hopper 11,18 10 gcl,gail,ebgail
  step ten-seeds ant 25 10 gcl,gail,ebgail
  # The sizes not yet run: each task's smallest (and the humanoids' largest) first, as they
  # bound its axis; then the middle sizes. Within each, cheapest comparison first (docs/
  # results.md, "What the middle sizes and the late seeds add").
  step smallest swimmer,walker,half-cheetah 4 10 gcl,gail,ebgail
  step largest simple-humanoid 240 10 gcl,gail,ebgail
  step largest humanoid 240 10 gcl,gail,ebgail
  step smallest ant 4 10 gcl,gail,ebgail
  step middle swimmer,walker,half-cheetah 11,18 10 gcl,gail,ebgail
  step middle simple-humanoid 160 10 gcl,gail,ebgail
  step middle humanoid 160 10 gcl,gail,ebgail
  step middle ant 11,18 10 gcl,gail,ebgail
}
# `next`: JOBS workers walk the queue side by side (each step's runs shared between them, see
# `step`); worker 0 says which step it is at.
worker=0
say() {
  if [ "$worker" = 0 ]; then echo "$@"; fi
}
if [ "$block" = steps ]; then
  queue
elif [ "$block" = next ]; then
  for ((w = 0; w < ${JOBS:-2}; w++)); do
    (worker=$w; queue) &
    # Each worker claims the next free run of a step; a moment apart, they do not race for the
    # first one.
    sleep 2
  done
  wait
fi
if [ "$block" = steps ]; then
  exit 0
fi
# A grid in the middle of a change (a cell whose runs are partly at a new budget) cannot be
# merged yet; the runs stay, and the next report merges them.
"$bin" report "$out" --protocol-budgets || echo "the report could not merge $out yet (see above)" >&2
