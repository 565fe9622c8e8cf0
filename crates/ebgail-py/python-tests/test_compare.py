"""`ebgail_rs.compare` runs what the `compare` command runs, through the typed Rust call
(`compare::run_comparison`; its own test holds it to the command bit for bit): same files,
its summary as a dict."""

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


def test_bad_arguments_are_value_errors_naming_the_argument(tmp_path):
    bad = [
        (dict(trajectories="one"), "trajectories='one'"),
        (dict(trajectories=[1, 0]), "trajectories=0"),
        (dict(budget=-5), "budget=-5"),
        (dict(seeds=2.5), "seeds=2.5"),
        (dict(threads=0), "threads=0"),
        (dict(learners=["gial"]), "unknown learner `gial`"),
        (dict(warm_start="sometimes"), 'warm_start="sometimes"'),
        (dict(stop_by="tomorrow"), "stop_by: \"tomorrow\" is neither a duration"),
    ]
    for kwargs, message in bad:
        with pytest.raises(ValueError, match=message):
            ebgail_rs.compare(task="cartpole", out=tmp_path, **kwargs)
    with pytest.raises(ValueError, match="task: unknown task `cartpol`"):
        ebgail_rs.compare(task="cartpol", out=tmp_path)
    assert not any(tmp_path.iterdir()), "nothing ran"


def test_stop_by_passes_over_the_runs_that_would_not_end_in_time(tmp_path):
    out = tmp_path / "cartpole"
    args = dict(task="cartpole", learners=["bc"], seeds=2, budget=2000, trajectories=1, out=out)
    summary = ebgail_rs.compare(**args, stop_by="0s")
    runs = out / "trajectories-1" / "runs"
    assert not runs.is_dir() or not any(runs.iterdir()), "no run started"
    assert summary == json.loads((out / "summary.json").read_text())
    ebgail_rs.compare(**args, stop_by="1h")
    assert sorted(r.name for r in runs.glob("*.json")) == ["bc-seed0.json", "bc-seed1.json"]

