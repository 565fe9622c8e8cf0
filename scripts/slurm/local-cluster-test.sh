#!/usr/bin/env bash
# A real Slurm on this machine: installs Slurm and munge from Debian's packages, starts a
# one-node cluster (slurmctld and slurmd on localhost, 2 CPUs), submits the cart-pole quick grid
# (1 and 4 trajectories, 16 runs) as an array of 4 shards plus the dependent report job, waits
# for both, checks the merged summary against a single-process sweep of the same grid (equal
# but for wall times), prints the jobs' ids, states and wall times, and stops the daemons it
# started. Needs root (apt-get, daemons); not part of CI.
#
#   scripts/slurm/local-cluster-test.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
root="$PWD"
work="$(mktemp -d /tmp/ebgail-slurm.XXXX)"
echo "== installing slurm-wlm and munge"
DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge > "$work/apt.log" 2>&1 \
  || { apt-get update -q > /dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge > "$work/apt.log" 2>&1; }
dpkg-query -W -f 'slurm-wlm ${Version}\n' slurm-wlm
cargo build --release -p compare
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
  munged --force && started+=("$(pgrep -x munged)")
fi
slurmctld
slurmd
for _ in $(seq 60); do sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed)' && break; sleep 1; done
sinfo

echo "== the reference: one process"
target/release/compare "${flags[@]}" --threads 2 --out "$work/single" > "$work/single.log"

echo "== the array of 4 shards and the report job"
out="$work/sharded"
mkdir -p "$out"
cd "$work"
array=$(sbatch --parsable --array=0-3 --cpus-per-task=1 --export=ALL,COMPARE="$root/target/release/compare" \
  "$root/scripts/slurm/array.sbatch" "${flags[@]}" --experts "$root/experts" --out "$out")
report=$(sbatch --parsable --dependency="afterok:$array" --export=ALL,COMPARE="$root/target/release/compare" \
  "$root/scripts/slurm/report.sbatch" "$out" --experts "$root/experts")
echo "array job $array, report job $report"
for _ in $(seq 1800); do
  squeue -h -j "$array,$report" 2>/dev/null | grep -q . || break
  sleep 2
done
cat "$work/log/jobcomp.txt" | sed -E 's/ (UserId|GroupId|NodeList|NodeCnt|ProcCnt|WorkDir|ReservationName|Tres|Account|QOS|WcKey|Cluster|SubmitTime|EligibleTime|DerivedExitCode|ExitCode)=[^ ]*//g'
cd "$root"

echo "== the merged summary against the single process"
python3 - "$work/single/summary.json" "$out/summary.json" <<'PY'
import json, sys
def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k != "mean_wall_seconds"}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v
a, b = (strip(json.load(open(p))) for p in sys.argv[1:])
assert a == b, "the merged summary differs from the single process's"
print("equal (wall times aside):", len(a["tasks"][0]["sizes"]), "comparisons,",
      sum(len(l["scores"]) for s in a["tasks"][0]["sizes"] for l in s["learners"]), "runs")
PY
echo "local Slurm test passed; logs in $work"
