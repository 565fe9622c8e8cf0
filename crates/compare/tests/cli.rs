//! The `compare` binary end to end: a tiny sweep writes a valid summary, a rerun skips finished
//! runs, and bad input gets a clear error.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn compare(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_compare"))
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("the compare binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ebgail-compare-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn a_tiny_sweep_writes_a_valid_summary_and_a_rerun_skips_finished_runs() {
    let out = scratch("sweep");
    let args = [
        "--task",
        "cartpole",
        "--learners",
        "ebgail",
        "--seeds",
        "2",
        "--budget",
        "10000",
        "--out",
        out.to_str().unwrap(),
    ];
    let first = compare(&args);
    assert!(first.status.success(), "{}", text(&first));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["task"], "cartpole");
    assert_eq!(summary["budget"], 10000);
    assert_eq!(summary["trajectories"], 10);
    let learner = &summary["learners"][0];
    assert_eq!(learner["name"], "ebgail");
    assert_eq!(learner["scores"].as_array().unwrap().len(), 2);
    assert_eq!(learner["returns"].as_array().unwrap().len(), 2);
    assert!(learner["mean"].as_f64().unwrap().is_finite());
    for figure in ["scores.svg", "curves.svg"] {
        let svg = std::fs::read_to_string(out.join(figure)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{figure}"
        );
        assert!(svg.contains("ebgail"), "{figure} names the learner");
    }
    for figure in ["scores.png", "curves.png"] {
        let png = std::fs::read(out.join(figure)).unwrap();
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{figure} is a PNG");
    }
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    for seed in 0..2 {
        assert!(out.join(format!("runs/ebgail-seed{seed}.json")).exists());
    }
    assert!(
        text(&first).contains("seed 1: scaled score"),
        "{}",
        text(&first)
    );

    // The rerun trains nothing: no "seed K: scaled score" line, same summary.
    let second = compare(&args);
    assert!(second.status.success(), "{}", text(&second));
    assert!(
        !text(&second).contains(": scaled score"),
        "{}",
        text(&second)
    );
    let again: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(again, summary);

    // A wider sweep reuses the finished runs: the learner list and seed count do not shape a
    // run, so only the new seed and the new learner train.
    let mut wider = args.to_vec();
    wider[3] = "bc,ebgail";
    wider[5] = "3";
    let third = compare(&wider);
    let log = text(&third);
    assert!(third.status.success(), "{log}");
    assert!(log.contains("ebgail seed 2: scaled score"), "{log}");
    assert!(log.contains("bc seed 0: scaled score"), "{log}");
    assert!(!log.contains("ebgail seed 0: scaled score"), "{log}");
    assert!(!log.contains("ebgail seed 1: scaled score"), "{log}");

    // A changed hyperparameter is a different run: it retrains and is recorded with the run.
    let mut changed = args.to_vec();
    changed[5] = "1";
    changed.extend(["--set", "ebgail.margin=10"]);
    let fourth = compare(&changed);
    let log = text(&fourth);
    assert!(fourth.status.success(), "{log}");
    assert!(log.contains("ebgail seed 0: scaled score"), "{log}");
    let run: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("runs/ebgail-seed0.json")).unwrap())
            .unwrap();
    assert_eq!(run["settings"]["overrides"][0], "ebgail.margin=10");
}

#[test]
fn task_all_skips_tasks_without_experts_and_draws_one_sheet() {
    let out = scratch("all");
    let experts = out.join("experts");
    std::fs::create_dir_all(experts.join("cartpole")).unwrap();
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experts/cartpole");
    for file in ["meta.json", "policy.json", "demos.npz"] {
        std::fs::copy(committed.join(file), experts.join("cartpole").join(file)).unwrap();
    }
    let run = compare(&[
        "--task",
        "all",
        "--learners",
        "bc",
        "--seeds",
        "1",
        "--budget",
        "5000",
        "--experts",
        experts.to_str().unwrap(),
        "--out",
        out.join("results").to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", text(&run));
    assert!(
        text(&run).contains("acrobot: skipped, no expert"),
        "{}",
        text(&run)
    );
    let all: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results/summary-all.json")).unwrap())
            .unwrap();
    let tasks: Vec<&str> = all
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["task"].as_str().unwrap())
        .collect();
    assert_eq!(tasks, ["cartpole"]);
    assert!(out.join("results/cartpole/summary.json").exists());
    let sheet = std::fs::read_to_string(out.join("results/scores-all.svg")).unwrap();
    assert!(sheet.contains("cartpole (10 traj., 5k steps)"), "{sheet}");
    assert!(
        std::fs::read(out.join("results/scores-all.png"))
            .unwrap()
            .starts_with(b"\x89PNG")
    );
}

#[test]
fn bad_input_names_the_problem_and_the_fix() {
    let cases: [(&[&str], &str); 8] = [
        (&["--task", "cartpol"], "valid tasks: cartpole"),
        (
            &["--task", "cartpole", "--learners", "ebgail,dagger"],
            "unknown learner `dagger`",
        ),
        (
            &["--task", "cartpole", "--budget=0"],
            "--budget must be a positive",
        ),
        (
            &["--task", "cartpole", "--trajectories", "99"],
            "--trajectories 99",
        ),
        (
            &["--task", "cartpole", "--experts", "/nonexistent"],
            "compare -- expert --task cartpole",
        ),
        (
            &[
                "--task",
                "cartpole",
                "--set",
                "gail.adversarial.reward_update=2",
            ],
            "no field `reward_update`",
        ),
        (
            &[
                "--task",
                "cartpole",
                "--learners",
                "bc",
                "--set",
                "gail.lr=0.1",
            ],
            "`gail` is not one of this sweep's learners",
        ),
        (
            &["--task", "cartpole", "--warm-start", "dagger"],
            "--warm-start",
        ),
    ];
    for (args, expected) in cases {
        let out = compare(args);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(text(&out).contains(expected), "{args:?}: {}", text(&out));
    }
    assert!(!Path::new("results/cartpol").exists());
}
