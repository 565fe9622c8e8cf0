#!/usr/bin/env bash
# Our locomotion physics against MuJoCo's, control steps per second of one core, side by side
# (scripts/physics-vs-mujoco.py says how each side is measured). Installs what it needs: the
# release build of the step_profile example and a virtual environment with Gymnasium 1.4.0 and
# its MuJoCo (in $EBGAIL_PY_VENVS, default /tmp/ebgail-py-checks, shared with
# scripts/python-checks.sh). Pins everything to one core (CORE, default 0); stop other work on
# the machine first for absolute rates.
#
#   scripts/physics-vs-mujoco.sh                       # the six tasks Gymnasium has
#   scripts/physics-vs-mujoco.sh --tasks hopper,ant --steps 20000 --rounds 5
set -euo pipefail
cd "$(dirname "$0")/.."
venvs="${EBGAIL_PY_VENVS:-/tmp/ebgail-py-checks}"
dir="$venvs/mujoco"
if [[ ! -x "$dir/bin/python" ]]; then
    mkdir -p "$venvs"
    python3 -m venv "$dir"
    "$dir/bin/pip" install -q "gymnasium[mujoco]==1.4.0"
fi
cargo build --release -q -p envs-locomotion --example step_profile
# From a scratch folder: MuJoCo writes MUJOCO_LOG.TXT into the working directory.
root="$(pwd)"
cd "$(mktemp -d)"
taskset -c "${CORE:-0}" "$dir/bin/python" "$root/scripts/physics-vs-mujoco.py" \
    "$root/target/release/examples/step_profile" "$@"
