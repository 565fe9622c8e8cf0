"""`pip install ./crates/ebgail-py` without Rust stops and says so, instead of downloading a
Rust toolchain: the build backend pip runs is the one pyproject.toml names, run here as pip
runs it (a process of its own in the package's folder) with no cargo on the PATH."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python 3.11+

PACKAGE = Path(__file__).resolve().parents[1]


def test_the_build_backend_without_cargo_asks_for_rust_instead_of_downloading_it(tmp_path):
    pytest.importorskip("maturin")
    with open(PACKAGE / "pyproject.toml", "rb") as f:
        build = tomllib.load(f)["build-system"]
    no_cargo = os.pathsep.join(
        d for d in os.environ.get("PATH", "").split(os.pathsep)
        if d and shutil.which("cargo", path=d) is None
    )
    env = {k: v for k, v in os.environ.items() if k != "MATURIN_NO_INSTALL_RUST"}
    env["PATH"] = no_cargo
    env["PYTHONPATH"] = os.pathsep.join(str(PACKAGE / p) for p in build.get("backend-path", []))
    hooks = (
        f"import {build['build-backend']} as backend\n"
        "print(backend.get_requires_for_build_wheel())\n"
        f"backend.prepare_metadata_for_build_wheel({str(tmp_path)!r})\n"
    )
    run = subprocess.run(
        [sys.executable, "-c", hooks], cwd=PACKAGE, env=env, capture_output=True, text=True,
        timeout=60,
    )
    # No helper that would download a toolchain is asked for, and the build stops at once.
    assert "puccinialin" not in run.stdout, run.stdout
    assert run.returncode != 0
    assert "Cargo, the Rust package manager, is not installed" in run.stderr, run.stderr
