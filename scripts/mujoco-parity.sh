#!/usr/bin/env bash
# Records Gymnasium's MuJoCo tasks from shared states and controls into
# envs/mujoco/tests/data/gymnasium-parity.json (scripts/mujoco-parity.py says what), in the pinned
# virtual environment of scripts/mujoco-setup.sh, then replays it against our MuJoCo tasks:
# `cargo test -p envs-mujoco --features mujoco --test gymnasium_parity`.
#
#   scripts/mujoco-parity.sh [--steps 300] [--seed 0]
set -euo pipefail
cd "$(dirname "$0")/.."
python="$(scripts/mujoco-setup.sh)"
root="$(pwd)"
# From a scratch folder: MuJoCo may write MUJOCO_LOG.TXT into the working directory.
(cd "$(mktemp -d)" && "$python" "$root/scripts/mujoco-parity.py" \
    "$root/envs/mujoco/tests/data/gymnasium-parity.json" "$@")
cargo test -q -p envs-mujoco --features mujoco --test gymnasium_parity
