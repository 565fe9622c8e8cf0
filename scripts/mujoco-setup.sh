#!/usr/bin/env bash
# The pinned MuJoCo and Gymnasium for the optional MuJoCo backend (`--features mujoco`): a
# virtual environment in $EBGAIL_MUJOCO_VENV (default .venvs/mujoco in the repository) with
# MuJoCo 4.2.0, whose pip package holds the C library and its headers, and Gymnasium 1.4.0,
# whose v5 model files the tasks compile in. envs/mujoco/build.rs finds this environment by
# itself; elsewhere, set MUJOCO_PYTHON to its python. Prints the python's path.
#
#   scripts/mujoco-setup.sh && cargo run --release -p compare --features mujoco -- --task hopper-mujoco
set -euo pipefail
cd "$(dirname "$0")/.."
dir="${EBGAIL_MUJOCO_VENV:-$PWD/.venvs/mujoco}"
# imageio: Gymnasium's MuJoCo module imports it (its `mujoco` extra).
pins=(mujoco==4.2.0 gymnasium==1.4.0 numpy==2.4.6 imageio==2.39.0)
if ! "$dir/bin/python" -c 'import mujoco, gymnasium, imageio, sys
sys.exit(mujoco.__version__ != "4.2.0" or gymnasium.__version__ != "1.4.0")' 2> /dev/null; then
    mkdir -p "$(dirname "$dir")"
    python3 -m venv "$dir"
    PIP_DISABLE_PIP_VERSION_CHECK=1 "$dir/bin/pip" install -q "${pins[@]}"
fi
echo "$dir/bin/python"
