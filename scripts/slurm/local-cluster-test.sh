#!/usr/bin/env bash
# A real Slurm on this machine: installs Slurm and munge from Debian's packages, starts a
# one-node cluster (slurmctld and slurmd on localhost, 2 CPUs), and
#  1. submits the cart-pole quick grid (1 and 4 trajectories, 16 runs) as an array of 4 shards
#     plus the dependent report job, waits for both, and checks the merged summary against a
#     single-process sweep of the same grid (equal but for the fields a rerun may change,
#     scripts/timing_fields.py);
#  2. submits the grid again with 4 seeds (32 runs) into another folder, cancels the array's
#     last task before it starts (a failed Slurm array task: its shard holds every learner's
#     seed 3, the top of the range), runs the report job after the array however it ended
#     (afterany), and checks that the report lists exactly that shard's runs as missing;
#  3. submits that grid again as a work queue (QUEUE=1) with the last task cancelled, and
#     checks that the other tasks trained every run once between them, none missing;
# prints the jobs' ids, states and times, and stops the daemons it started. Needs root
# (apt-get, daemons); not part of CI.
#
#   scripts/slurm/local-cluster-test.sh            # the release build
#   PROFILE=dev scripts/slurm/local-cluster-test.sh  # the (optimised) dev build
set -euo pipefail
cd "$(dirname "$0")/../.."
root="$PWD"
work="$(mktemp -d /tmp/ebgail-slurm.XXXX)"
echo "== installing slurm-wlm and munge"
DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge > "$work/apt.log" 2>&1 \
  || { apt-get update -q > /dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge > "$work/apt.log" 2>&1; }
dpkg-query -W -f 'slurm-wlm ${Version}\n' slurm-wlm
profile="${PROFILE:-release}"
cargo build --profile "$profile" -p compare
compare="$root/target/$([ "$profile" = dev ] && echo debug || echo "$profile")/compare"
flags=(--task cartpole --trajectories 1,4 --quick)

echo "== starting a one-node cluster"
host="$(hostname -s)"
mkdir -p "$work"/{spool,state,log} /etc/slurm /run/munge /var/log/munge /var/lib/munge
[ -f /etc/munge/munge.key ] || { mkdir -p /etc/munge; dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none; }
chown -R munge:munge /etc/munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
chmod 400 /etc/munge/munge.key
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=ebgail-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
JobCompType=jobcomp/filetxt
JobCompLoc=$work/log/jobcomp.txt
MpiDefault=none
NodeName=$host CPUs=2 State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
started=()
cleanup() {
  echo "== stopping the daemons this script started"
  for pidfile in "$work/slurmd.pid" "$work/slurmctld.pid"; do
    [ -f "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null || true
  done
  for pid in "${started[@]}"; do kill "$pid" 2>/dev/null || true; done
}
trap cleanup EXIT
if ! pgrep -x munged > /dev/null; then
  munged --force
  # munged forks into the background and writes its pid once it answers; a pgrep taken at
  # once may find the parent, already gone, and the daemon would outlive the test.
  for _ in $(seq 50); do munge -n > /dev/null 2>&1 && break; sleep 0.1; done
  started+=("$(cat /run/munge/munged.pid)")
fi
slurmctld
slurmd
for _ in $(seq 60); do sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed)' && break; sleep 1; done
sinfo

echo "== the reference: one process"
"$compare" "${flags[@]}" --threads 2 --out "$work/single" > "$work/single.log"

# Waits until none of the jobs given is queued or running.
wait_for() {
  for _ in $(seq 1800); do
    squeue -h -j "$1" 2>/dev/null | grep -q . || return 0
    sleep 2
  done
  echo "jobs $1 still queued after an hour" >&2
  return 1
}
# The job completion records of the jobs whose ids (or array job ids) are given, trimmed.
jobs_of() {
  grep -E "JobId=($1) |ArrayJobId=($1) " "$work/log/jobcomp.txt" | sed -E 's/ (UserId|GroupId|NodeList|NodeCnt|ProcCnt|WorkDir|ReservationName|Tres|Account|QOS|WcKey|Cluster|SubmitTime|EligibleTime|DerivedExitCode|ExitCode)=[^ ]*//g'
}

echo "== the array of 4 shards and the report job"
out="$work/sharded"
mkdir -p "$out"
cd "$work"
array=$(sbatch --parsable --array=0-3 --cpus-per-task=1 --export=ALL,COMPARE="$compare" \
  "$root/scripts/slurm/array.sbatch" "${flags[@]}" --experts "$root/experts" --out "$out")
report=$(sbatch --parsable --dependency="afterok:$array" --export=ALL,COMPARE="$compare" \
  "$root/scripts/slurm/report.sbatch" "$out" --experts "$root/experts")
echo "array job $array, report job $report"
wait_for "$array,$report"
jobs_of "$array|$report"
cd "$root"

echo "== the merged summary against the single process"
python3 - "$work/single/summary.json" "$out/summary.json" <<'PY'
import json, sys
sys.path.insert(0, "scripts")
import timing_fields
a, b = (timing_fields.without(json.load(open(p)), timing_fields.SUMMARY) for p in sys.argv[1:])
assert a == b, "the merged summary differs from the single process's"
print("equal (what a rerun may change aside):", len(a["tasks"][0]["sizes"]), "comparisons,",
      sum(len(l["scores"]) for s in a["tasks"][0]["sizes"] for l in s["learners"]), "runs")
PY

echo "== the grid with 4 seeds, the array's last task cancelled, and the report after it"
failed="$work/failed"
flags+=(--seeds 4)
mkdir -p "$failed"
cd "$work"
array=$(sbatch --parsable --array=0-3 --cpus-per-task=1 --export=ALL,COMPARE="$compare" \
  "$root/scripts/slurm/array.sbatch" "${flags[@]}" --experts "$root/experts" --out "$failed")
# Two tasks run at a time on the node's 2 CPUs: task 3 is still pending, and never runs.
scancel "${array}_3"
# A task cancelled while pending never runs, so the completion log will have no record of it:
# the queue's own view of the array, right after the cancel.
squeue -h -t all -j "$array" -o '%i %T %r' || true
report=$(sbatch --parsable --dependency="afterany:$array" --export=ALL,COMPARE="$compare" \
  "$root/scripts/slurm/report.sbatch" "$failed" --experts "$root/experts")
echo "array job $array (task 3 cancelled), report job $report (after the array, however it ended)"
wait_for "$array,$report"
jobs_of "$array|$report"
cd "$root"
sed -n '/runs missing/,$p' "$work/slurm-report-$report.out"

echo "== the runs the report lists as missing against the plan's unfinished runs"
"$compare" plan "${flags[@]}" --experts "$root/experts" --out "$failed" > "$work/failed-plan.jsonl"
python3 - "$work/slurm-report-$report.out" "$work/failed-plan.jsonl" <<'PY'
import json, re, sys
report, plan = open(sys.argv[1]).read(), [json.loads(l) for l in open(sys.argv[2])][:-1]
listed = set()
for task, size, learner, seeds in re.findall(r"^  (\S+) \((\d+) traj\.\) (\S+) seeds? (.+)$", report, re.M):
    for part in seeds.split(", "):
        lo, _, hi = part.partition("-")
        listed |= {(task, int(size), learner, s) for s in range(int(lo), int(hi or lo) + 1)}
unfinished = {(r["task"], r["trajectories"], r["learner"], r["seed"]) for r in plan if not r["finished"]}
shard = {(r["task"], r["trajectories"], r["learner"], r["seed"]) for r in plan if r["index"] % 4 == 3}
assert f"{len(shard)} runs missing:" in report, "the report does not count the shard's runs"
assert listed == unfinished == shard, (listed, unfinished, shard)
assert {seed for *_, seed in shard} == {3}, "shard 3/4 holds the top seed of every learner"
print(f"the report lists the {len(listed)} runs of the cancelled task (shard 3/4, every learner's seed 3)",
      "as missing, and no other")
PY
echo "== the same grid as a work queue (QUEUE=1), the array's last task cancelled again"
queued="$work/queued"
mkdir -p "$queued"
cd "$work"
array=$(sbatch --parsable --array=0-3 --cpus-per-task=1 --export=ALL,QUEUE=1,COMPARE="$compare" \
  "$root/scripts/slurm/array.sbatch" "${flags[@]}" --experts "$root/experts" --out "$queued")
scancel "${array}_3"
report=$(sbatch --parsable --dependency="afterany:$array" --export=ALL,COMPARE="$compare" \
  "$root/scripts/slurm/report.sbatch" "$queued" --experts "$root/experts")
echo "array job $array (task 3 cancelled), report job $report"
wait_for "$array,$report"
jobs_of "$array|$report"
cd "$root"
python3 - "$work" "$array" "$report" "$queued" <<'PY'
import glob, json, sys
work, array, report, out = sys.argv[1:]
trained = sum(open(f).read().count(": scaled score")
              for f in glob.glob(f"{work}/slurm-{array}_*.out"))
runs = glob.glob(f"{out}/*/runs/*.json")
said = open(f"{work}/slurm-report-{report}.out").read()
assert "no runs missing" in said, "the queue left runs missing"
assert trained == len(runs) == 32, (trained, len(runs))
assert not glob.glob(f"{out}/*/runs/*.lock"), "a claim outlived its run"
print(f"the three tasks that ran trained each of the {len(runs)} runs once; none missing")
PY
echo "local Slurm test passed; logs in $work"
