#!/usr/bin/env bash
# Our locomotion physics against MuJoCo's, control steps per second of one core, side by side
# and our MuJoCo backend (scripts/physics-vs-mujoco.py says how each side is measured). Installs
# what it needs: the release builds of the two step_profile examples and the pinned virtual
# environment of scripts/mujoco-setup.sh (Gymnasium 1.4.0, MuJoCo 4.2.0). Pins everything to one core (CORE, default 0); stop other work on
# the machine first for absolute rates.
#
#   scripts/physics-vs-mujoco.sh                       # the six tasks Gymnasium has
#   scripts/physics-vs-mujoco.sh --tasks hopper,ant --steps 20000 --rounds 5
set -euo pipefail
cd "$(dirname "$0")/.."
python="$(scripts/mujoco-setup.sh)"
cargo build --release -q -p envs-locomotion --example step_profile
cargo build --release -q -p envs-mujoco --features mujoco --example mujoco_step_profile
# From a scratch folder: MuJoCo writes MUJOCO_LOG.TXT into the working directory.
root="$(pwd)"
cd "$(mktemp -d)"
taskset -c "${CORE:-0}" "$python" "$root/scripts/physics-vs-mujoco.py" \
    "$root/target/release/examples/step_profile" \
    "$root/target/release/examples/mujoco_step_profile" "$@"
