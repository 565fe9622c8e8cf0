"""`ebgail_rs.compare` is the `compare` command: same files, its summary as a dict."""

import json

import pytest

import ebgail_rs


def test_a_small_comparison_returns_the_summary_and_writes_the_run_files(tmp_path):
    out = tmp_path / "cartpole"
    summary = ebgail_rs.compare(
        task="cartpole", learners=["bc"], seeds=1, budget=2000, trajectories=1, out=out,
        threads=1,
    )
    assert summary == json.loads((out / "summary.json").read_text())
    for name in ("summary.json", "table.md", "figure2.png", "aggregate.png"):
        assert (out / name).is_file(), name
    runs = list((out / "trajectories-1" / "runs").glob("*.json"))
    assert [r.name for r in runs] == ["bc-seed0.json"]
    for name in ("summary.json", "summary.csv", "scores.png", "curves.png"):
        assert (out / "trajectories-1" / name).is_file(), name
    text = json.dumps(summary)
    assert "cartpole" in text and "bc" in text


def test_bad_arguments_are_value_errors_with_the_commands_message(tmp_path):
    with pytest.raises(ValueError, match="--trajectories"):
        ebgail_rs.compare(task="cartpole", trajectories="one", out=tmp_path)
    with pytest.raises(ValueError, match="unknown task `cartpol`"):
        ebgail_rs.compare(task="cartpol", out=tmp_path)
    with pytest.raises(ValueError, match="unknown learner `gial`"):
        ebgail_rs.compare(task="cartpole", learners=["gial"], out=tmp_path)
    with pytest.raises(ValueError, match="invalid value '-5' for '--budget"):
        ebgail_rs.compare(task="cartpole", budget=-5, out=tmp_path)
