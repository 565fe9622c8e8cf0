#!/usr/bin/env bash
# The Python binding against software nobody here wrote, the slow and heavy part (torch,
# MuJoCo) that stays out of .ci/run. Results go in docs/python.md.
#
#   scripts/python-checks.sh [all|sb3|ppo|imitation|speed]   (default: all)
#
# Builds the release wheel once (maturin), then two virtual environments under
# $EBGAIL_PY_VENVS (default /tmp/ebgail-py-checks), each with the versions tested:
#   checks:    gymnasium[mujoco] 1.4.0, stable-baselines3 2.9.2 (and the torch it pulls in)
#              -> SB3's check_env on all tasks, SB3 PPO on cart-pole, the speed comparison
#   imitation: imitation 1.0.1, which pins gymnasium 0.29 and stable-baselines3 2.2.1
#              -> BC on our cart-pole demonstrations through Demonstrations.to_imitation
# Takes about 30 minutes on a fresh machine, most of it the release build and torch's download.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
what="${1:-all}"
venvs="${EBGAIL_PY_VENVS:-/tmp/ebgail-py-checks}"
checks="$root/crates/ebgail-py/checks"
export PIP_DISABLE_PIP_VERSION_CHECK=1
mkdir -p "$venvs"

venv() { # NAME PACKAGES...: a virtual environment with these packages and the wheel
    local dir="$venvs/$1"
    shift
    [[ -x "$dir/bin/python" ]] || python3 -m venv "$dir"
    # Output to stderr: what goes to stdout is the interpreter's path.
    "$dir/bin/pip" install -q "$@" >&2
    # --no-deps: the wheel needs numpy and gymnasium, which each venv pins itself.
    "$dir/bin/pip" install -q --no-deps --force-reinstall "$venvs"/wheels/ebgail_rs-*.whl >&2
    echo "$dir/bin/python"
}

echo "== release wheel"
[[ -x "$venvs/build/bin/maturin" ]] || { python3 -m venv "$venvs/build" && "$venvs/build/bin/pip" install -q maturin==1.16.0; }
rm -rf "$venvs/wheels"
"$venvs/build/bin/maturin" build --release -m crates/ebgail-py/Cargo.toml -i python3 -o "$venvs/wheels"

if [[ "$what" != imitation ]]; then
    py=$(venv checks "gymnasium[mujoco]==1.4.0" stable-baselines3==2.9.2 pytest==9.2.0)
    if [[ "$what" == all || "$what" == sb3 ]]; then
        echo "== Stable-Baselines3's check_env on every task"
        "$py" "$checks/sb3_check_env.py"
    fi
    if [[ "$what" == all || "$what" == ppo ]]; then
        echo "== Stable-Baselines3 PPO (defaults) on ebgail_rs/CartPole-v1, 100k steps"
        "$py" "$checks/ppo_cartpole.py" 100000 0
    fi
    if [[ "$what" == all || "$what" == speed ]]; then
        echo "== speed: one env on one core"
        taskset -c 0 "$py" "$checks/speed.py" single
        echo "== speed: 16 copies, both cores"
        "$py" "$checks/speed.py" vector
    fi
fi
if [[ "$what" == all || "$what" == imitation ]]; then
    py=$(venv imitation imitation==1.0.1 gymnasium==0.29.1 stable-baselines3==2.2.1 "numpy<2" pytest)
    echo "== imitation's BC on our cart-pole demonstrations"
    "$py" "$checks/imitation_bc.py" 10
    echo "== the quick tests of the single envs and demonstrations under gymnasium 0.29, imitation installed"
    (cd crates/ebgail-py && "$py" -m pytest -q -p no:cacheprovider python-tests/test_demos.py \
        python-tests/test_checkers.py python-tests/test_bitwise.py -k "not vector and not each_copy")
fi
