//! The `compare` binary end to end: a tiny sweep writes a valid summary, a rerun skips finished
//! runs, a grid of dataset sizes and tasks writes its combined summary and figures, and bad
//! input gets a clear error.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn compare(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_compare"))
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("the compare binary runs")
}

/// A command line of the binary: `flags` (separated by spaces), then `--out out`.
fn args_into<'a>(flags: &'a str, out: &'a Path) -> Vec<&'a str> {
    let mut args: Vec<&str> = flags.split(' ').collect();
    args.extend(["--out", out.to_str().unwrap()]);
    args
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

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// Field `key` of every element of the JSON array `array`.
fn each<'a>(array: &'a serde_json::Value, key: &str) -> Vec<&'a serde_json::Value> {
    array.as_array().unwrap().iter().map(|x| &x[key]).collect()
}

#[test]
fn a_tiny_sweep_writes_a_valid_summary_and_a_rerun_skips_finished_runs() {
    let out = scratch("sweep");
    let args = args_into(
        "--task cartpole --learners ebgail --seeds 2 --budget 10000",
        &out,
    );
    let first = compare(&args);
    assert!(first.status.success(), "{}", text(&first));
    // One dataset size: its comparison in its own folder.
    let size = out.join("trajectories-10");
    let summary = json(&size.join("summary.json"));
    assert_eq!(summary["task"], "cartpole");
    assert_eq!(summary["budget"], 10000);
    assert_eq!(summary["trajectories"], 10);
    let learner = &summary["learners"][0];
    assert_eq!(learner["name"], "ebgail");
    assert_eq!(learner["scores"].as_array().unwrap().len(), 2);
    assert_eq!(learner["returns"].as_array().unwrap().len(), 2);
    assert!(learner["mean"].as_f64().unwrap().is_finite());
    for figure in ["scores.svg", "curves.svg"] {
        let svg = std::fs::read_to_string(size.join(figure)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{figure}"
        );
        assert!(svg.contains("ebgail"), "{figure} names the learner");
    }
    for figure in ["scores.png", "curves.png"] {
        let png = std::fs::read(size.join(figure)).unwrap();
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{figure} is a PNG");
    }
    let csv = std::fs::read_to_string(size.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    for seed in 0..2 {
        assert!(size.join(format!("runs/ebgail-seed{seed}.json")).exists());
    }
    assert!(
        text(&first).contains("seed 1: scaled score"),
        "{}",
        text(&first)
    );
    assert!(
        text(&first).contains("plan: 2 runs over 1 comparisons (cartpole), 0 finished, 2 to run"),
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
    let again = json(&size.join("summary.json"));
    assert_eq!(again, summary);
    assert!(
        text(&second).contains("2 finished, 0 to run"),
        "{}",
        text(&second)
    );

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
    let run = json(&size.join("runs/ebgail-seed0.json"));
    assert_eq!(run["settings"]["overrides"][0], "ebgail.margin=10");
    assert!(run["cpu_seconds"].as_f64().unwrap() > 0.0, "{run}");
    // Where the time went: every part of an adversarial iteration, and the evaluations, took
    // some; together they are the run's wall time up to the learner's construction.
    let spent = &run["time_spent"];
    let parts = [
        "physics",
        "policy",
        "reward_model",
        "relabel",
        "trpo",
        "evaluation",
    ];
    for part in parts {
        assert!(spent[part].as_f64().unwrap() > 0.0, "{part}: {run}");
    }
    let sum: f64 = parts.iter().map(|p| spent[*p].as_f64().unwrap()).sum();
    let wall = run["wall_seconds"].as_f64().unwrap();
    assert!(
        sum <= wall && sum > 0.5 * wall,
        "parts {sum} s of {wall} s: {run}"
    );
    // What every iteration reported (run-file format 3): two iterations of 5,000 steps, each
    // with the energy model's loss and scores and TRPO's step.
    assert_eq!(run["format"], 3);
    let diagnostics = &run["diagnostics"];
    assert_eq!(diagnostics["env_steps"], serde_json::json!([5000, 10000]));
    let column = |name: &str| -> Vec<f64> {
        let values = diagnostics["columns"][name].as_array();
        let values = values.unwrap_or_else(|| panic!("no column {name}: {diagnostics}"));
        values.iter().map(|v| v.as_f64().expect(name)).collect()
    };
    for name in [
        "reward_model.loss",
        "reward_model.mean_reward",
        "policy.kl",
        "policy.entropy",
        "policy.surrogate_gain",
        "policy.line_search_steps",
        "policy.value_loss",
    ] {
        assert_eq!(column(name).len(), 2, "{name}");
    }
    // Energies are norms, and the policy's batch of thousands of pairs has a spread.
    for side in ["expert", "policy"] {
        let (mean, std) = (
            column(&format!("reward_model.{side}_score")),
            column(&format!("reward_model.{side}_score_std")),
        );
        assert!(
            mean.iter().chain(&std).all(|&v| v > 0.0),
            "{side}: {diagnostics}"
        );
    }
    // BC's iterations are epochs: its columns are the supervised losses, with no steps taken.
    let bc = json(&size.join("runs/bc-seed0.json"));
    let epochs = bc["iterations"].as_u64().unwrap() as usize;
    let bc_columns = bc["diagnostics"]["columns"].as_object().unwrap();
    assert!(
        bc_columns.contains_key("supervised.validation_loss"),
        "{bc}"
    );
    assert!(
        bc_columns.keys().all(|k| k.starts_with("supervised.")),
        "{bc}"
    );
    assert_eq!(
        bc["diagnostics"]["env_steps"],
        serde_json::json!(vec![0; epochs])
    );

    // `compare inspect` draws them: one figure per learner beside the comparison, each run a
    // column under its file's name.
    let inspected = compare(&["inspect", size.to_str().unwrap()]);
    assert!(inspected.status.success(), "{}", text(&inspected));
    for (learner, row) in [("ebgail", "energy D"), ("bc", "validation loss")] {
        let svg = std::fs::read_to_string(size.join(format!("inspect-{learner}.svg"))).unwrap();
        assert!(
            svg.contains(row) && svg.contains(&format!("{learner}-seed0")),
            "{learner}"
        );
        let png = std::fs::read(size.join(format!("inspect-{learner}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{learner}");
    }
    // A run from before the diagnostics has nothing to draw, and says so.
    let mut old = json(&size.join("runs/ebgail-seed0.json"));
    old["format"] = 2.into();
    old.as_object_mut().unwrap().remove("diagnostics");
    let old_path = out.join("ebgail-seed0.json");
    std::fs::write(&old_path, old.to_string()).unwrap();
    let refused = compare(&["inspect", old_path.to_str().unwrap()]);
    assert!(!refused.status.success());
    assert!(
        text(&refused).contains("ebgail-seed0.json: a run of format 2 recorded no diagnostics"),
        "{}",
        text(&refused)
    );
}

/// The grid: `--trajectories 1,4 --quick` on cart-pole writes one comparison per size,
/// the combined summary with IQMs and intervals, the Figure-2 sheet and the aggregate plot; the
/// same grid run as three concurrent shards and merged by `compare report` gives the same.
#[test]
fn a_grid_of_dataset_sizes_writes_every_comparison_and_the_combined_statistics() {
    let out = scratch("grid");
    let run = compare(&args_into(
        "--task cartpole --trajectories 1,4 --quick",
        &out,
    ));
    let log = text(&run);
    assert!(run.status.success(), "{log}");
    assert!(
        log.contains("plan: 16 runs over 2 comparisons (cartpole), 0 finished, 16 to run"),
        "{log}"
    );
    for n in [1, 4] {
        let size = out.join(format!("trajectories-{n}"));
        for file in ["summary.json", "summary.csv", "scores.png", "curves.svg"] {
            assert!(size.join(file).exists(), "{n}: {file}");
        }
        assert_eq!(std::fs::read_dir(size.join("runs")).unwrap().count(), 8);
    }
    let summary = json(&out.join("summary.json"));
    let sizes = summary["tasks"][0]["sizes"].as_array().unwrap();
    assert_eq!(summary["tasks"][0]["task"], "cartpole");
    assert_eq!(sizes.len(), 2);
    for (size, n) in sizes.iter().zip([1, 4]) {
        // The per-size schema, unchanged inside the combined summary.
        let alone = json(&out.join(format!("trajectories-{n}/summary.json")));
        assert_eq!(size, &alone);
        assert_eq!(size["trajectories"], n);
        for l in size["learners"].as_array().unwrap() {
            let iqm = &l["iqm"];
            let (lo, point, hi) = (
                iqm["lo"].as_f64().unwrap(),
                iqm["point"].as_f64().unwrap(),
                iqm["hi"].as_f64().unwrap(),
            );
            assert!(lo <= point && point <= hi, "{l}");
            let scores: Vec<f64> = l["scores"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s.as_f64().unwrap())
                .collect();
            // Two seeds: the IQM is their mean and the interval spans exactly the two.
            assert!((point - (scores[0] + scores[1]) / 2.0).abs() < 1e-12, "{l}");
            assert_eq!(lo, scores[0].min(scores[1]), "{l}");
            assert_eq!(hi, scores[0].max(scores[1]), "{l}");
        }
    }
    let aggregate = &summary["aggregate"];
    assert_eq!(aggregate["comparisons"], 2);
    assert_eq!(aggregate["resamples"], 10000);
    assert_eq!(
        each(&aggregate["learners"], "name"),
        ["bc", "gcl", "gail", "ebgail"]
    );
    for l in aggregate["learners"].as_array().unwrap() {
        assert_eq!(l["runs"], 4, "{l}");
    }
    assert_eq!(
        each(&aggregate["improvement"], "over"),
        ["bc", "gcl", "gail"]
    );
    for i in aggregate["improvement"].as_array().unwrap() {
        let p = &i["probability"];
        let (lo, hi) = (p["lo"].as_f64().unwrap(), p["hi"].as_f64().unwrap());
        assert!((0.0..=1.0).contains(&lo) && lo <= hi && hi <= 1.0, "{i}");
    }
    for figure in ["figure2", "aggregate"] {
        let svg = std::fs::read_to_string(out.join(format!("{figure}.svg"))).unwrap();
        assert!(svg.contains("EB-GAIL"), "{figure} names the learners");
        let png = std::fs::read(out.join(format!("{figure}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{figure}.png");
    }
    let sheet = std::fs::read_to_string(out.join("figure2.svg")).unwrap();
    assert!(sheet.contains("cartpole (50k steps)"), "{sheet}");
    // `compare plan` on the finished grid: 16 runs, all finished, one JSON line each.
    let plan = compare(&args_into(
        "plan --task cartpole --trajectories 1,4 --quick",
        &out,
    ));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&plan.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 17, "{}", text(&plan));
    assert!(
        lines[..16].iter().all(|r| r["finished"] == true),
        "{}",
        text(&plan)
    );
    assert_eq!(lines[16]["runs"], 16);
    assert_eq!(lines[16]["estimated_cpu_hours_to_run"], 0.0);
    let count = compare(&[
        "plan",
        "--task",
        "cartpole",
        "--trajectories",
        "1,4,7",
        "--quick",
        "--format",
        "count",
    ]);
    assert_eq!(String::from_utf8_lossy(&count.stdout).trim(), "24");
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(
        table.contains("| `cartpole` | 4 | 50k of 1.5M | 2 |"),
        "{table}"
    );
    assert!(table.contains("| ebgail |"), "{table}");
    // The paper's claim, read from the same scores.
    let claims = std::fs::read_to_string(out.join("claims.md")).unwrap();
    assert!(
        claims.contains("| `cartpole` | ") && claims.contains("P(EB-GAIL > BC)"),
        "{claims}"
    );
    // Beside the final scores, the speed and the verdict on both.
    assert!(
        claims.contains("P(EB-GAIL reaches 0.9 sooner than GAIL)")
            && claims.contains("- **Learning speed**")
            && claims.contains(
                "- **Budgets**: each comparison's budget was 3% of GAIL's for its task, and"
            ),
        "{claims}"
    );

    // The same grid as 3 shards in 3 processes at once into one directory, one of them killed
    // after its first run and restarted, then merged: the single-process sweep's summary.
    let sharded = scratch("grid-shards");
    let shard_args = |k: usize| -> Vec<String> {
        let flags = "--task cartpole --trajectories 1,4 --quick --threads 1";
        let mut args: Vec<String> = args_into(flags, &sharded)
            .iter()
            .map(|s| s.to_string())
            .collect();
        args.extend(["--shard".to_owned(), format!("{k}/3")]);
        args
    };
    let spawn = |k: usize| {
        Command::new(env!("CARGO_BIN_EXE_compare"))
            .args(shard_args(k))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    let mut victim = spawn(0);
    let others: Vec<_> = (1..3).map(spawn).collect();
    // Shard 0's runs are plan indices 0, 3, 6, ...: BC's seed 0 of 1 trajectory first, then
    // GCL's seed 1; kill it once its first run file exists, mid-way through the second.
    let first = sharded.join("trajectories-1/runs/bc-seed0.json");
    let started = std::time::Instant::now();
    while !first.exists() {
        assert!(started.elapsed().as_secs() < 600, "shard 0 wrote no run");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    victim.kill().unwrap();
    victim.wait().unwrap();
    let restarted = compare(&shard_args(0).iter().map(String::as_str).collect::<Vec<_>>());
    assert!(restarted.status.success(), "{}", text(&restarted));
    assert!(
        text(&restarted).contains("1 finished"),
        "the restart skips the finished run: {}",
        text(&restarted)
    );
    for mut shard in others {
        assert!(shard.wait().unwrap().success());
    }
    let merged = compare(&["report", sharded.to_str().unwrap()]);
    assert!(merged.status.success(), "{}", text(&merged));
    let without_times = |mut v: serde_json::Value| {
        fn strip(v: &mut serde_json::Value) {
            match v {
                serde_json::Value::Object(m) => {
                    for measured in compare::summary::MEASURED_FIELDS {
                        m.remove(measured);
                    }
                    m.values_mut().for_each(strip);
                }
                serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
                _ => {}
            }
        }
        strip(&mut v);
        v
    };
    let merged_summary = json(&sharded.join("summary.json"));
    assert_eq!(
        without_times(merged_summary),
        without_times(summary.clone()),
        "shards merged = one process (wall times aside)"
    );
    assert!(sheet.contains("expert trajectories"), "{sheet}");
}

#[test]
fn several_tasks_share_one_sheet_and_each_keeps_its_own_folder() {
    let out = scratch("tasks");
    let flags = "--task cartpole,mountain-car --trajectories 1 --learners bc,ebgail --seeds 2";
    let run = compare(&args_into(&format!("{flags} --budget 5000"), &out));
    assert!(run.status.success(), "{}", text(&run));
    for task in ["cartpole", "mountain-car"] {
        assert!(out.join(task).join("trajectories-1/summary.json").exists());
        assert!(out.join(task).join("figure2.svg").exists());
    }
    let summary = json(&out.join("summary.json"));
    assert_eq!(
        each(&summary["tasks"], "task"),
        ["cartpole", "mountain-car"]
    );
    assert_eq!(summary["aggregate"]["comparisons"], 2);
    let sheet = std::fs::read_to_string(out.join("figure2.svg")).unwrap();
    assert!(
        sheet.contains("cartpole (5k steps)") && sheet.contains("mountain-car (5k steps)"),
        "{sheet}"
    );
    // Two panels side by side under the legend.
    assert!(sheet.contains("width=\"680\" height=\"334\""), "{sheet}");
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
    let results = out.join("results");
    let mut args = args_into("--task all --learners bc --seeds 1 --budget 5000", &results);
    args.extend(["--experts", experts.to_str().unwrap()]);
    let run = compare(&args);
    assert!(run.status.success(), "{}", text(&run));
    assert!(
        text(&run).contains("acrobot: skipped, no expert"),
        "{}",
        text(&run)
    );
    let all = json(&out.join("results/summary.json"));
    assert_eq!(each(&all["tasks"], "task"), ["cartpole"]);
    // Without --trajectories, `--task all` runs the protocol's dataset sizes.
    let sizes: Vec<u64> = each(&all["tasks"][0]["sizes"], "trajectories")
        .iter()
        .map(|s| s.as_u64().unwrap())
        .collect();
    assert_eq!(sizes, [1, 4, 7, 10]);
    for n in [1, 4, 7, 10] {
        assert!(
            out.join(format!("results/cartpole/trajectories-{n}/summary.json"))
                .exists()
        );
    }
    let sheet = std::fs::read_to_string(out.join("results/figure2.svg")).unwrap();
    assert!(sheet.contains("cartpole (5k steps)"), "{sheet}");
    assert!(
        std::fs::read(out.join("results/figure2.png"))
            .unwrap()
            .starts_with(b"\x89PNG")
    );
}

#[test]
fn bad_input_names_the_problem_and_the_fix() {
    // Flags of a sweep on cart-pole, after `--task cartpole`.
    let sweep: [(&[&str], &str); 18] = [
        (&["--shard", "3/3"], "expected K/N with 0 <= K < N"),
        (&["--learners", "bc,bc"], "names `bc` twice"),
        (&["--trajectories", "1,4,1"], "names a count twice"),
        (
            &["--trajectories", "0"],
            "--trajectories takes positive counts",
        ),
        (
            &["--learners", "ebgail,dagger"],
            "invalid value 'dagger' for '--learners",
        ),
        (&["--budget=0"], "invalid value '0' for '--budget"),
        (
            &["--set", "ebgail.hidden=[100,0]"],
            "ebgail.hidden must be a list of positive layer widths, got [100, 0]",
        ),
        (
            &["--set", "gail.adversarial.trpo.value.hidden=[0]"],
            "gail.adversarial.trpo.value.hidden must be a list of positive layer widths",
        ),
        (
            &["--set", "gcl.adversarial.trpo.max_kl=0"],
            "gcl.adversarial.trpo.max_kl must be positive and finite, got 0",
        ),
        (
            &["--set", "ebgail.adversarial.trpo.gamma=1.5"],
            "ebgail.adversarial.trpo.gamma must be in [0, 1], got 1.5",
        ),
        (
            &["--set", "bc.lr=-1"],
            "bc.lr must be positive and at most 1, got -1",
        ),
        (&["--seeds", "0"], "invalid value '0' for '--seeds"),
        (
            &["--quick", "--out", "Cargo.toml"],
            "creating the output directory Cargo.toml",
        ),
        (&["--trajectories", "1,99"], "--trajectories 99"),
        (
            &["--experts", "/nonexistent"],
            "compare -- expert --task cartpole",
        ),
        (
            &["--set", "gail.adversarial.reward_update=2"],
            "no field `reward_update`",
        ),
        (
            &["--learners", "bc", "--set", "gail.lr=0.1"],
            "`gail` is not one of this sweep's learners",
        ),
        (&["--warm-start", "dagger"], "--warm-start"),
    ];
    let whole: [(&[&str], &str); 8] = [
        (&["--task", "cartpole,cartpole"], "names `cartpole` twice"),
        (
            &["plan", "--task", "all,hopper", "--format", "count"],
            "--task all,hopper: `all` stands alone",
        ),
        (
            &["plan", "--task", "cartpole, all", "--format", "count"],
            "`all` stands alone",
        ),
        (
            &[
                "plan",
                "--task",
                "humanoid",
                "--trajectories",
                "241",
                "--format",
                "count",
            ],
            "humanoid: --trajectories 241: choose 1..=240: demos.npz holds 25, and up to 240",
        ),
        (
            &["--seeds", "3", "random"],
            "--seeds is a comparison option",
        ),
        (&["--task", "cartpol"], "valid tasks: cartpole"),
        (
            &["--threads", "100000", "--task", "cartpole"],
            "100000 is not in 1..=1024",
        ),
        (
            &[
                "random",
                "--task",
                "cartpole",
                "--seed",
                "18446744073709551615",
            ],
            "episode seeds pass 2^64",
        ),
    ];
    let sweep =
        sweep.map(|(flags, expected)| ([&["--task", "cartpole"], flags].concat(), expected));
    for (args, expected) in whole
        .map(|(args, expected)| (args.to_vec(), expected))
        .into_iter()
        .chain(sweep)
    {
        let out = compare(&args);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(text(&out).contains(expected), "{args:?}: {}", text(&out));
    }
    assert!(!Path::new("results/cartpol").exists());
}

/// `compare expert`'s overrides of the recipe are checked under their flags' names before
/// anything is trained or written (the pipeline itself is tested in the experts crate).
#[test]
fn expert_flags_are_checked_before_anything_is_trained() {
    let experts = scratch("expert-flags");
    std::fs::create_dir_all(&experts).unwrap();
    let dir = experts.to_str().unwrap();
    let cases: [(&[&str], &str); 5] = [
        (&["--iterations", "0"], "--iterations must be at least 1"),
        (
            &["--entropy-coef=-0.5"],
            "--entropy-coef must be a non-negative number",
        ),
        (&["--entropy-coef", "NaN"], "--entropy-coef must be"),
        (
            &["--batch", "9"],
            "--batch must be at least 10 (one step per environment copy)",
        ),
        // Held in memory at once: refused before anything is allocated.
        (
            &["--batch", "100000000000000"],
            "--batch must be at most 1000000 steps per iteration",
        ),
    ];
    for (flags, expected) in cases {
        let mut args = vec!["expert", "--task", "cartpole", "--experts", dir];
        args.extend_from_slice(flags);
        let out = compare(&args);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(text(&out).contains(expected), "{args:?}: {}", text(&out));
    }
    assert_eq!(std::fs::read_dir(&experts).unwrap().count(), 0);
}

/// `compare report` rebuilds a sweep's summary from its run files alone, merges directories,
/// lists missing runs, and refuses two different runs under one identity, naming both files.
#[test]
fn report_merges_run_files_and_refuses_a_conflicting_duplicate() {
    let out = scratch("report");
    let sweep = out.join("sweep");
    let flags = "--task cartpole --trajectories 1,4 --learners bc,gail --seeds 2 --budget 5000";
    let run = compare(&args_into(flags, &sweep));
    assert!(run.status.success(), "{}", text(&run));
    let swept = json(&sweep.join("summary.json"));

    // Split the runs into two directories, one seed missing, and merge them again.
    let (a, b) = (out.join("a"), out.join("b"));
    for n in [1, 4] {
        let runs = sweep.join(format!("trajectories-{n}/runs"));
        for (dir, files) in [
            (&a, &["bc-seed0.json", "gail-seed0.json"][..]),
            (
                &b,
                &["bc-seed1.json", "gail-seed1.json", "gail-seed0.json"][..],
            ),
        ] {
            let to = dir.join(format!("trajectories-{n}/runs"));
            std::fs::create_dir_all(&to).unwrap();
            for f in files {
                std::fs::copy(runs.join(f), to.join(f)).unwrap();
            }
        }
    }
    let merged = out.join("merged");
    let merge = || {
        compare(&[
            "report",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--to",
            merged.to_str().unwrap(),
        ])
    };
    let report = merge();
    assert!(report.status.success(), "{}", text(&report));
    assert!(
        text(&report).contains("no runs missing"),
        "{}",
        text(&report)
    );
    assert_eq!(
        json(&merged.join("summary.json")),
        swept,
        "the sweep's own summary"
    );

    // The combined files alone: the same summary, no comparison's folder written again.
    let combined = out.join("combined");
    let only = report_into(&[&a, &b], &combined);
    assert!(only.status.success(), "{}", text(&only));
    let only = compare(&[
        "report",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--to",
        out.join("combined-only").to_str().unwrap(),
        "--combined-only",
    ]);
    assert!(only.status.success(), "{}", text(&only));
    assert_eq!(json(&out.join("combined-only/summary.json")), swept);
    for file in ["table.md", "claims.md", "verdict.md", "aggregate.md"] {
        assert_eq!(
            std::fs::read(out.join("combined-only").join(file)).unwrap(),
            std::fs::read(combined.join(file)).unwrap(),
            "{file}"
        );
    }
    assert!(!out.join("combined-only/trajectories-1").exists());
    assert!(combined.join("trajectories-1/summary.json").exists());

    // A missing seed is listed.
    std::fs::remove_file(b.join("trajectories-4/runs/bc-seed1.json")).unwrap();
    let gap = merge();
    assert!(gap.status.success(), "{}", text(&gap));
    assert!(
        text(&gap).contains("1 runs missing")
            && text(&gap).contains("cartpole (4 traj.) bc seed 1"),
        "{}",
        text(&gap)
    );
    // And the table says that BC is short of the comparison's seeds there.
    let table = std::fs::read_to_string(merged.join("table.md")).unwrap();
    let row = table
        .lines()
        .find(|l| l.starts_with("| `cartpole` | 4 |"))
        .unwrap();
    assert!(
        row.contains("(1 of 2 seeds)") && row.matches("seeds)").count() == 1,
        "{table}"
    );

    // The same run with another result: refused, naming both files.
    let dup = b.join("trajectories-1/runs/gail-seed0.json");
    let mut changed = json(&dup);
    changed["final_score"] = serde_json::json!(0.123);
    std::fs::write(&dup, serde_json::to_vec(&changed).unwrap()).unwrap();
    let conflict = merge();
    let log = text(&conflict);
    assert!(!conflict.status.success(), "{log}");
    assert!(
        log.contains("a/trajectories-1/runs/gail-seed0.json")
            && log.contains("b/trajectories-1/runs/gail-seed0.json")
            && log.contains("different settings, configs or results"),
        "{log}"
    );
}

/// BC takes no environment steps, so a sweep under another budget reuses its runs and reruns
/// only the others, and the report takes the comparison's budget from those; two runs of a
/// learner that does take steps under different budgets are still refused.
#[test]
fn bc_runs_are_kept_under_another_budget_and_the_others_are_not() {
    let out = scratch("bc-budget");
    let flags = |budget: u32| {
        format!("--task cartpole --trajectories 1 --learners bc,gail --seeds 1 --budget {budget}")
    };
    let first = compare(&args_into(&flags(5000), &out));
    assert!(first.status.success(), "{}", text(&first));
    let again = compare(&args_into(&flags(6000), &out));
    let log = text(&again);
    assert!(again.status.success(), "{log}");
    assert!(log.contains("1 finished, 1 to run"), "{log}");
    let runs = out.join("trajectories-1/runs");
    assert_eq!(
        json(&runs.join("bc-seed0.json"))["settings"]["budget"],
        5000
    );
    assert_eq!(
        json(&runs.join("gail-seed0.json"))["settings"]["budget"],
        6000
    );
    let merged = out.join("merged");
    let report = compare(&[
        "report",
        out.to_str().unwrap(),
        "--to",
        merged.to_str().unwrap(),
    ]);
    assert!(report.status.success(), "{}", text(&report));
    assert_eq!(
        json(&merged.join("trajectories-1/summary.json"))["budget"],
        6000
    );

    let mut other = json(&runs.join("gail-seed0.json"));
    other["seed"] = serde_json::json!(1);
    other["settings"]["budget"] = serde_json::json!(5000);
    other["settings"]["seeds"] = serde_json::json!(2);
    std::fs::write(
        runs.join("gail-seed1.json"),
        serde_json::to_vec(&other).unwrap(),
    )
    .unwrap();
    let refused = compare(&[
        "report",
        out.to_str().unwrap(),
        "--to",
        merged.to_str().unwrap(),
    ]);
    let log = text(&refused);
    assert!(!refused.status.success(), "{log}");
    assert!(log.contains("different budgets"), "{log}");
}

/// A run file is reused and reported only with the fingerprint of the expert it was scored
/// against, in a format that records it; `compare migrate` brings an old file whose score checks
/// out back, and a sweep says what it will replace before it runs.
#[test]
fn runs_are_reported_only_against_the_expert_they_were_scored_with() {
    let out = scratch("identity");
    let dir = out.to_str().unwrap();
    let sweep = |extra: &[&str]| {
        let flags = "--task cartpole --trajectories 1 --learners bc --seeds 2 --budget 5000";
        let mut args = args_into(flags, &out);
        args.extend_from_slice(extra);
        compare(&args)
    };
    let run = sweep(&[]);
    assert!(run.status.success(), "{}", text(&run));
    let path = out.join("trajectories-1/runs/bc-seed0.json");
    let original = std::fs::read(&path).unwrap();
    let other_seed = out.join("trajectories-1/runs/bc-seed1.json");
    let other_original = std::fs::read(&other_seed).unwrap();
    let mut file: serde_json::Value = serde_json::from_slice(&original).unwrap();
    assert_eq!(file["format"], 3);
    assert_eq!(file["expert"].as_str().unwrap().len(), 16);

    // As written before formats were numbered: the report refuses it, naming the file.
    let object = file.as_object_mut().unwrap();
    object.remove("format");
    let expert = object.remove("expert").unwrap();
    std::fs::write(&path, file.to_string()).unwrap();
    let report = compare(&["report", dir]);
    assert!(!report.status.success());
    assert!(
        text(&report).contains("bc-seed0.json: a run file of format 1"),
        "{}",
        text(&report)
    );
    let plan = sweep(&["--quick"]);
    let plan_text = text(&plan);
    assert!(
        plan_text.contains("1 run file(s) will be run again and replaced: written by an older"),
        "{plan_text}"
    );
    // --quick changed the budget, so the other seed is replaced too, and says why.
    assert!(
        plan_text.contains("will be run again and replaced: made with another budget"),
        "{plan_text}"
    );
    std::fs::write(&path, file.to_string()).unwrap();
    std::fs::write(&other_seed, &other_original).unwrap();

    // Its score is the current expert's score of its return, so migrate stamps it back.
    let migrate = compare(&["migrate", dir]);
    assert!(migrate.status.success(), "{}", text(&migrate));
    assert!(
        text(&migrate).contains("1 run files migrated to format 2, 1 already current"),
        "{}",
        text(&migrate)
    );
    let migrated = json(&path);
    assert_eq!(migrated["expert"], expert);
    assert_eq!(migrated["format"], 2);
    assert!(compare(&["report", dir]).status.success());

    // A score that is not the expert's score of the return was made against another expert.
    let mut tampered = migrated.clone();
    tampered["format"] = 1.into();
    tampered["final_score"] = (migrated["final_score"].as_f64().unwrap() + 1e-9).into();
    std::fs::write(&path, tampered.to_string()).unwrap();
    let migrate = compare(&["migrate", dir]);
    assert!(
        text(&migrate).contains("it was scored against another expert"),
        "{}",
        text(&migrate)
    );

    // And a run stamped with another expert's fingerprint is refused by the report.
    let mut other = migrated.clone();
    other["expert"] = "0123456789abcdef".into();
    std::fs::write(&path, other.to_string()).unwrap();
    let report = compare(&["report", dir]);
    assert!(!report.status.success());
    assert!(
        text(&report).contains("scored against another expert (fingerprint 0123456789abcdef)"),
        "{}",
        text(&report)
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// `--costs-from` lends the cost of finished runs elsewhere to a grid that has none of its own:
/// `plan` then estimates every run, and so does the sweep's own plan line.
#[test]
fn costs_from_other_results_estimate_a_grid_with_no_finished_runs() {
    let committed =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/results/figure2/cartpole");
    let out = scratch("costs-from");
    let flags = "plan --task cartpole --learners gail --seeds 1 --trajectories 1";
    let totals = |extra: &[&str]| -> serde_json::Value {
        let mut args = args_into(flags, &out);
        args.extend(extra);
        let o = compare(&args);
        assert!(o.status.success(), "{}", text(&o));
        let last = String::from_utf8_lossy(&o.stdout)
            .lines()
            .last()
            .unwrap()
            .to_owned();
        serde_json::from_str(&last).unwrap()
    };
    let alone = totals(&[]);
    assert_eq!(alone["runs_without_an_estimate"], 1);
    assert_eq!(alone["estimated_cpu_hours_to_run"], 0.0);
    let lent = totals(&["--costs-from", committed.to_str().unwrap()]);
    assert_eq!(lent["runs_without_an_estimate"], 0);
    // One GAIL run of 300,000 cart-pole steps: seconds of CPU, not hours.
    let hours = lent["estimated_cpu_hours_to_run"].as_f64().unwrap();
    assert!(hours > 1.0 / 3600.0 && hours < 0.1, "{lent}");

    let sweep = compare(&[
        "--task",
        "cartpole",
        "--learners",
        "bc",
        "--seeds",
        "1",
        "--trajectories",
        "1",
        "--quick",
        "--out",
        out.to_str().unwrap(),
        "--costs-from",
        committed.to_str().unwrap(),
    ]);
    assert!(sweep.status.success(), "{}", text(&sweep));
    let said = text(&sweep);
    let plan = said.lines().find(|l| l.starts_with("plan:")).unwrap();
    assert!(!plan.contains("not yet measured"), "{plan}");
    assert!(plan.contains("estimated"), "{plan}");
}

/// `--stop-by` starts only the runs whose estimate ends in time and lists the others, which a
/// later sweep runs: BC's run (measured, well under a second) starts, EB-GAIL's (10,000 steps
/// at the unmeasured millisecond a step: 10 s) does not start 5 s before the deadline.
#[test]
fn stop_by_starts_only_the_runs_that_end_in_time() {
    let out = scratch("stop-by");
    let sweep = |flags: &str| {
        let o = compare(&args_into(flags, &out));
        assert!(o.status.success(), "{flags}: {}", text(&o));
        text(&o)
    };
    let runs = out.join("trajectories-10/runs");
    let now = sweep("--task cartpole --learners bc,ebgail --seeds 1 --budget 10000 --stop-by 0s");
    assert!(now.contains("passed over 2 run(s)"), "{now}");
    assert!(!runs.join("bc-seed0.json").exists() && !runs.join("ebgail-seed0.json").exists());
    sweep("--task cartpole --learners bc --seeds 1 --budget 10000");
    let soon = sweep("--task cartpole --learners bc,ebgail --seeds 2 --budget 10000 --stop-by 5s");
    assert!(runs.join("bc-seed1.json").exists(), "{soon}");
    assert!(!runs.join("ebgail-seed0.json").exists() && !runs.join("ebgail-seed1.json").exists());
    assert!(
        soon.contains("passed over 2 run(s)")
            && soon.contains("cartpole (10 traj.) ebgail seed 0 (about 10 s)"),
        "{soon}"
    );
    // A time already past passes everything over; so does a shard.
    let past = sweep(
        "--task cartpole --learners bc --seeds 3 --budget 10000 --shard 0/1 \
         --stop-by 2020-01-01T00:00:00Z",
    );
    assert!(past.contains("passed over 1 run(s)"), "{past}");
    assert!(!runs.join("bc-seed2.json").exists());

    for (flags, said) in [
        ("--task cartpole --stop-by yesterday", "neither a duration"),
        (
            "--task cartpole --stop-by 2026-13-01T00:00:00Z",
            "neither a duration",
        ),
        (
            "plan --task cartpole --stop-by 1h",
            "--stop-by is the sweep's",
        ),
    ] {
        let o = compare(&args_into(flags, &out));
        assert!(!o.status.success(), "{flags}");
        let t = text(&o);
        assert!(t.contains(said) && t.contains("stop-by"), "{flags}: {t}");
    }
}

/// `compare tasks` lists each task's protocol beside its dimensions: Ant's 10M-step budget
/// (raised from the locomotion tasks' 5M) beside GAIL's 25M, cart-pole's demonstration step of
/// 10, and the humanoids' dataset sizes.
#[test]
fn tasks_lists_each_protocols_budget_and_dataset_sizes() {
    let o = compare(&["tasks"]);
    assert!(o.status.success(), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    let row = |task: &str| -> Vec<String> {
        let line = stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(task))
            .unwrap_or_else(|| panic!("no row for {task} in:\n{stdout}"));
        line.split_whitespace().map(str::to_owned).collect()
    };
    // Our budget, GAIL's pipeline's, the demonstration step, the dataset sizes.
    assert_eq!(
        row("ant")[6..],
        ["10000000", "25000000", "20", "4,11,18,25"]
    );
    assert_eq!(
        row("hopper")[6..],
        ["5000000", "25000000", "20", "4,11,18,25"]
    );
    assert_eq!(
        row("humanoid")[6..],
        ["15000000", "75000000", "20", "80,160,240"]
    );
    assert_eq!(
        row("cartpole")[6..],
        ["300000", "1500000", "10", "1,4,7,10"]
    );
    assert_eq!(
        row("mountain-car")[6..],
        ["300000", "1500000", "5", "1,4,7,10"]
    );
    assert_eq!(
        row("double-pendulum")[6..],
        ["1500000", "1500000", "5", "1,4,7,10"]
    );
}

/// Runs `compare report DIRS... --to TO`.
fn report_into(dirs: &[&Path], to: &Path) -> Output {
    let mut args = vec!["report"];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    args.extend(["--to", to.to_str().unwrap()]);
    compare(&args)
}

/// A merge counts missing runs against the plan its run files record, not against the seeds it
/// happened to find: shards 0/3 and 1/3 of a 3-seed grid ran and 2/3 never did, so every
/// learner's seed 2 is missing, and a run of a sweep with more seeds says so.
#[test]
fn a_merge_counts_missing_runs_against_the_plan_its_runs_record() {
    let out = scratch("merge-missing");
    let grid = out.join("grid");
    let flags = "--task cartpole --trajectories 1 --learners bc,gail --seeds 3 --budget 5000";
    for k in 0..2 {
        let mut args = args_into(flags, &grid);
        let shard = format!("{k}/3");
        args.extend(["--shard", &shard]);
        let ran = compare(&args);
        assert!(ran.status.success(), "{}", text(&ran));
    }
    let merged = out.join("merged");
    let report = report_into(&[&grid], &merged);
    let log = text(&report);
    assert!(report.status.success(), "{log}");
    assert!(
        log.contains("2 runs missing")
            && log.contains("cartpole (1 traj.) bc seed 2")
            && log.contains("cartpole (1 traj.) gail seed 2"),
        "{log}"
    );

    // A run of a sweep of 5 seeds (the same run otherwise): the plan is the larger one, and the
    // report says that the runs disagree on it.
    let path = grid.join("trajectories-1/runs/bc-seed0.json");
    let mut wider = json(&path);
    wider["settings"]["seeds"] = 5.into();
    std::fs::write(&path, wider.to_string()).unwrap();
    let report = report_into(&[&grid], &merged);
    let log = text(&report);
    assert!(report.status.success(), "{log}");
    assert!(
        log.contains("6 runs missing")
            && log.contains("cartpole (1 traj.) bc seeds 2-4")
            && log.contains("cartpole (1 traj.) gail seeds 2-4")
            && log.contains("sweeps with different --seeds")
            && log.contains("cartpole (1 traj.): --seeds 3 in ")
            && log.contains(", 5 in "),
        "{log}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// Runs of one learner in one comparison must share its config: the last shard run with
/// `--set gail.adversarial.reward_updates=2` is refused, naming both files and the field, and
/// so is a run file in a folder of another task or dataset size, or named for another run.
#[test]
fn a_merge_refuses_runs_that_disagree_with_each_other_or_with_their_folder() {
    let out = scratch("merge-refuses");
    let grid = out.join("grid");
    let flags = "--task cartpole --trajectories 1 --learners bc,gail --seeds 3 --budget 5000";
    for (k, extra) in [
        (0, ""),
        (1, ""),
        (2, " --set gail.adversarial.reward_updates=2"),
    ] {
        let flags = format!("{flags}{extra}");
        let mut args = args_into(&flags, &grid);
        let shard = format!("{k}/3");
        args.extend(["--shard", &shard]);
        let ran = compare(&args);
        assert!(ran.status.success(), "{}", text(&ran));
    }
    let merged = out.join("merged");
    let report = report_into(&[&grid], &merged);
    let log = text(&report);
    assert!(!report.status.success(), "{log}");
    assert!(
        log.contains("gail-seed0.json")
            && log.contains("gail-seed2.json")
            && log.contains("adversarial.reward_updates")
            && log.contains("one config per learner"),
        "{log}"
    );
    let runs = grid.join("trajectories-1/runs");
    std::fs::remove_file(runs.join("gail-seed2.json")).unwrap();
    let report = report_into(&[&grid], &merged);
    assert!(report.status.success(), "{}", text(&report));

    // A run file in the folder of another dataset size.
    let misplaced = out.join("misplaced/trajectories-4/runs");
    std::fs::create_dir_all(&misplaced).unwrap();
    std::fs::copy(runs.join("bc-seed0.json"), misplaced.join("bc-seed0.json")).unwrap();
    let report = report_into(&[&out.join("misplaced")], &merged);
    let log = text(&report);
    assert!(!report.status.success(), "{log}");
    assert!(
        log.contains("trajectories-4") && log.contains("holds a run with 1 trajectories"),
        "{log}"
    );

    // A cart-pole run in a folder named for Hopper.
    let hopper = out.join("tasks/hopper/trajectories-1/runs");
    std::fs::create_dir_all(&hopper).unwrap();
    std::fs::copy(runs.join("bc-seed0.json"), hopper.join("bc-seed0.json")).unwrap();
    let report = report_into(&[&out.join("tasks")], &merged);
    let log = text(&report);
    assert!(!report.status.success(), "{log}");
    assert!(
        log.contains("a cartpole run in a folder named for hopper"),
        "{log}"
    );

    // Two tasks' runs in one task's folder (not named for a task).
    let mixed = out.join("mixed/trajectories-1/runs");
    std::fs::create_dir_all(&mixed).unwrap();
    std::fs::copy(runs.join("bc-seed0.json"), mixed.join("bc-seed0.json")).unwrap();
    let mut other_task = json(&runs.join("bc-seed1.json"));
    other_task["settings"]["task"] = "mountain-car".into();
    std::fs::write(mixed.join("bc-seed1.json"), other_task.to_string()).unwrap();
    let report = report_into(&[&out.join("mixed")], &merged);
    let log = text(&report);
    assert!(!report.status.success(), "{log}");
    assert!(
        log.contains("bc-seed1.json: a mountain-car run")
            && log.contains("holds cartpole runs")
            && log.contains("one task per folder"),
        "{log}"
    );

    // Seed 0's file copied over seed 1's: the same run twice under two names.
    std::fs::copy(runs.join("gail-seed0.json"), runs.join("gail-seed1.json")).unwrap();
    let report = report_into(&[&grid], &merged);
    let log = text(&report);
    assert!(!report.status.success(), "{log}");
    assert!(log.contains("gail-seed1.json: holds gail seed 0"), "{log}");

    // And the report's own files never go among run files: every later report would read them.
    std::fs::remove_file(runs.join("gail-seed1.json")).unwrap();
    let report = report_into(&[&grid], &runs);
    let log = text(&report);
    assert!(!report.status.success(), "{log}");
    assert!(log.contains("--to") && log.contains("runs/"), "{log}");
    assert!(!runs.join("summary.json").exists());
    std::fs::remove_dir_all(&out).unwrap();
}

/// A resumed sweep reuses a run file only if it holds the planned run: seed 0's file copied
/// over seed 1's is replaced (and the plan says why) rather than counted as seed 1. A file of a
/// newer run-file format is never overwritten: the sweep stops, naming it.
#[test]
fn a_resumed_sweep_replaces_a_file_of_another_run_and_never_overwrites_a_newer_format() {
    let out = scratch("resume-identity");
    let args = args_into(
        "--task cartpole --trajectories 1 --learners bc --seeds 2 --budget 5000",
        &out,
    );
    let first = compare(&args);
    assert!(first.status.success(), "{}", text(&first));
    let runs = out.join("trajectories-1/runs");
    std::fs::copy(runs.join("bc-seed0.json"), runs.join("bc-seed1.json")).unwrap();
    let resumed = compare(&args);
    let log = text(&resumed);
    assert!(resumed.status.success(), "{log}");
    assert!(
        log.contains("1 finished, 1 to run")
            && log.contains("1 run file(s) will be run again and replaced: holds another run")
            && log.contains("bc seed 1: scaled score"),
        "{log}"
    );
    assert_eq!(json(&runs.join("bc-seed1.json"))["seed"], 1);

    let path = runs.join("bc-seed0.json");
    let mut newer = json(&path);
    newer["format"] = 4.into();
    let bytes = serde_json::to_vec_pretty(&newer).unwrap();
    std::fs::write(&path, &bytes).unwrap();
    for (what, mut command) in [("sweep", args.clone()), ("plan", args.clone())] {
        if what == "plan" {
            command.insert(0, "plan");
        }
        let refused = compare(&command);
        let log = text(&refused);
        assert!(!refused.status.success(), "{what}: {log}");
        assert!(
            log.contains("bc-seed0.json") && log.contains("format 4, newer than"),
            "{what}: {log}"
        );
        assert_eq!(std::fs::read(&path).unwrap(), bytes, "{what} left it alone");
    }
    let report = compare(&["report", out.to_str().unwrap()]);
    let log = text(&report);
    assert!(!report.status.success(), "{log}");
    assert!(
        log.contains("format 4, newer than") && !log.contains("older"),
        "{log}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// Numeric flags refuse what they cannot take with their range, naming the flag: a negative
/// value is a value (not another flag), a budget beyond 2^53 (which no run file records
/// exactly) is refused at the flag; `--costs-from` must name a folder of readable run files;
/// `compare plan` lists the whole grid and takes no `--shard`.
#[test]
fn flags_refuse_what_they_cannot_take_and_name_the_bound() {
    let out = scratch("flag-bounds");
    std::fs::create_dir_all(&out).unwrap();
    let broken = out.join("broken/trajectories-1/runs");
    std::fs::create_dir_all(&broken).unwrap();
    std::fs::write(broken.join("bc-seed0.json"), "{\"learner\": \"bc\"").unwrap();
    let empty = out.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let plan = ["plan", "--task", "cartpole", "--format", "count"];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--budget", "9007199254740993"],
            "9007199254740993 is not in 1..=2^53",
        ),
        (vec!["--budget", "-5"], "-5 is not in 1..=2^53"),
        (vec!["--seeds", "-1"], "-1 is not in 1..=100000"),
        (vec!["--trajectories", "-1"], "takes positive counts"),
        (vec!["--trajectories", "1,-4"], "takes positive counts"),
        (vec!["--threads", "-1"], "-1 is not in 1..=1024"),
        (
            vec!["--costs-from", "/nonexistent"],
            "--costs-from /nonexistent: no such folder",
        ),
        (
            vec!["--costs-from", "Cargo.toml"],
            "--costs-from Cargo.toml: a file",
        ),
        (
            vec![
                "--costs-from",
                broken.parent().unwrap().parent().unwrap().to_str().unwrap(),
            ],
            "bc-seed0.json",
        ),
        (
            vec!["--costs-from", empty.to_str().unwrap()],
            "no run files",
        ),
        (vec!["--shard", "1/3"], "--shard is the sweep's"),
    ];
    for (flags, expected) in cases {
        let args = [&plan[..], &flags].concat();
        let o = compare(&args);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(text(&o).contains(expected), "{args:?}: {}", text(&o));
    }
    let others: [(&[&str], &str); 6] = [
        (
            &["random", "--task", "cartpole", "--episodes", "-1"],
            "-1 is negative: a count must be positive",
        ),
        (
            &["random", "--task", "cartpole", "--seed", "-1"],
            "-1 is not in 0..=",
        ),
        (
            &["expert", "--task", "cartpole", "--batch", "-1"],
            "-1 is negative: a count must be positive",
        ),
        (
            &["expert", "--task", "cartpole", "--iterations", "-1"],
            "-1 is negative: a count must be positive",
        ),
        (
            &["expert", "--task", "cartpole", "--seed", "-1"],
            "-1 is not in 0..=",
        ),
        (
            &["expert", "--task", "cartpole", "--entropy-coef", "-0.5"],
            "--entropy-coef must be a non-negative number",
        ),
    ];
    for (args, expected) in others {
        let mut args = args.to_vec();
        if args[0] == "expert" {
            args.extend(["--experts", out.to_str().unwrap()]);
        }
        let o = compare(&args);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(text(&o).contains(expected), "{args:?}: {}", text(&o));
    }
    // The sweep checks --costs-from before it runs anything.
    let sweep = out.join("sweep");
    let mut args = args_into(
        "--task cartpole --learners bc --seeds 1 --trajectories 1 --quick",
        &sweep,
    );
    args.extend(["--costs-from", "/nonexistent"]);
    let o = compare(&args);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("--costs-from /nonexistent: no such folder"),
        "{}",
        text(&o)
    );
    assert!(!sweep.join("trajectories-1/runs/bc-seed0.json").exists());
    std::fs::remove_dir_all(&out).unwrap();
}

/// Sizes that would exhaust memory are checked before anything is allocated and named: a plan
/// counts a grid of 18.4M runs without listing it, and refuses to list (or a sweep to run) more
/// than it holds; a hidden layer of 10^12 units and a step size of 1e30 are refused at `--set`.
#[test]
fn sizes_are_checked_before_anything_is_allocated() {
    let count = compare(&[
        "plan", "--task", "all", "--seeds", "100000", "--format", "count",
    ]);
    assert!(count.status.success(), "{}", text(&count));
    // 46 comparisons (12 tasks at the protocol's dataset sizes), 4 learners, 100,000 seeds.
    assert_eq!(String::from_utf8_lossy(&count.stdout).trim(), "18400000");
    let cases: [(&[&str], &str); 4] = [
        (
            &["plan", "--task", "cartpole", "--seeds", "100000"],
            "the grid has 400000 runs (1 comparisons, their learners times --seeds 100000), \
             more than the 100000",
        ),
        (
            &[
                "--task",
                "cartpole",
                "--seeds",
                "100000",
                "--out",
                "/nonexistent/never",
            ],
            "more than the 100000 one sweep or plan lists",
        ),
        (
            &[
                "plan",
                "--task",
                "cartpole",
                "--set",
                "gail.hidden=[1000000000000]",
                "--format",
                "count",
            ],
            "--set gail.hidden=[1000000000000]: gail.hidden must be at most 8 layer widths of at \
             most 4096 each",
        ),
        (
            &[
                "plan",
                "--task",
                "cartpole",
                "--set",
                "ebgail.lr=1e30",
                "--format",
                "count",
            ],
            "--set ebgail.lr=1e30: ebgail.lr must be positive and at most 1",
        ),
    ];
    for (args, expected) in cases {
        let o = compare(args);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(text(&o).contains(expected), "{args:?}: {}", text(&o));
    }
}

/// The fields a rerun may change are named once for the scripts (`scripts/timing_fields.py`,
/// which every equality check of runs and summaries imports) and once for the harness: the
/// two lists must be the same.
#[test]
fn the_timing_fields_are_named_once() {
    let module = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/timing_fields.py");
    let text = std::fs::read_to_string(&module).unwrap();
    let named = |list: &str| -> Vec<String> {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{list} = frozenset(")))
            .unwrap_or_else(|| panic!("{list} in {}", module.display()));
        let mut names: Vec<String> = line
            .split('"')
            .skip(1)
            .step_by(2)
            .map(str::to_owned)
            .collect();
        names.sort();
        names
    };
    let sorted = |fields: &[&str]| {
        let mut v: Vec<String> = fields.iter().map(|f| (*f).to_owned()).collect();
        v.sort();
        v
    };
    assert_eq!(named("RUN"), sorted(&compare::run_file::MEASURED_FIELDS));
    assert_eq!(named("SUMMARY"), sorted(&compare::summary::MEASURED_FIELDS));
}

/// `compare energy` trains a run again from its file, checks that it is the recorded run, and
/// draws its reward model over mountain car's state plane; a file whose numbers the retrained
/// run does not give, or a task without a plane, is refused, naming why.
#[test]
fn energy_redraws_a_recorded_run_and_refuses_one_it_cannot_reproduce() {
    let out = scratch("energy");
    let args = args_into(
        "--task mountain-car --learners ebgail --seeds 1 --trajectories 4 --budget 10000",
        &out,
    );
    let sweep = compare(&args);
    assert!(sweep.status.success(), "{}", text(&sweep));
    let run = out.join("trajectories-4/runs/ebgail-seed0.json");
    let figure = out.join("energy");
    let (run_arg, figure_arg) = (run.to_str().unwrap(), figure.to_str().unwrap());
    let drawn = compare(&[
        "energy",
        run_arg,
        "--iterations",
        "1,2",
        "--out",
        figure_arg,
    ]);
    assert!(drawn.status.success(), "{}", text(&drawn));
    let svg = std::fs::read_to_string(out.join("energy.svg")).unwrap();
    assert!(
        svg.contains("iteration 2") && svg.contains("D = m = 5"),
        "{svg:.400}"
    );
    assert!(
        std::fs::read(out.join("energy.png"))
            .unwrap()
            .starts_with(b"\x89PNG")
    );

    let past = compare(&["energy", run_arg, "--iterations", "3", "--out", figure_arg]);
    assert!(text(&past).contains("--iterations 3") && text(&past).contains("1 to 2"));
    let mut tampered = json(&run);
    tampered["final_return"] = (tampered["final_return"].as_f64().unwrap() + 1e-9).into();
    std::fs::write(&run, tampered.to_string()).unwrap();
    let refused = compare(&["energy", run_arg, "--iterations", "1", "--out", figure_arg]);
    assert!(!refused.status.success());
    assert!(
        text(&refused).contains("it is not the recorded run"),
        "{}",
        text(&refused)
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// A run killed in flight resumes from its last checkpoint and ends with the run file an
/// unstopped run writes, bit for bit but for what the machine measured; its checkpoint is
/// removed once the run file is written. A broken checkpoint is reported and the run starts
/// afresh, with the same numbers again.
#[test]
fn a_killed_run_resumes_from_its_checkpoint_with_the_numbers_of_an_unstopped_run() {
    let flags = "--task cartpole --learners gail --seeds 1 --trajectories 10 --budget 60000";
    let run_file = |out: &Path| out.join("trajectories-10/runs/gail-seed0.json");
    let checkpoint = |out: &Path| out.join("trajectories-10/runs/gail-seed0.checkpoint");
    let unstopped = scratch("resume-unstopped");
    let o = compare(&args_into(
        &format!("{flags} --checkpoint-every off"),
        &unstopped,
    ));
    assert!(o.status.success(), "{}", text(&o));
    assert!(!checkpoint(&unstopped).exists());

    let killed = scratch("resume-killed");
    let every_iteration = format!("{flags} --checkpoint-every 0s");
    let args = args_into(&every_iteration, &killed);
    let mut victim = Command::new(env!("CARGO_BIN_EXE_compare"))
        .args(&args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once a checkpoint a few iterations in exists (written atomically, so whole).
    let started = std::time::Instant::now();
    let saved_at = loop {
        let iterations = std::fs::read(checkpoint(&killed))
            .ok()
            .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
            .and_then(|v| v["progress"]["iterations"].as_u64());
        if let Some(k) = iterations.filter(|&k| k >= 3) {
            victim.kill().unwrap();
            victim.wait().unwrap();
            break k;
        }
        assert!(
            victim.try_wait().unwrap().is_none(),
            "the run ended before it could be killed: raise the budget"
        );
        assert!(
            started.elapsed().as_secs() < 300,
            "no checkpoint after 5 minutes"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert!(
        !run_file(&killed).exists(),
        "killed after its run file was written"
    );
    // The plan shows how far the checkpoint got.
    let planned = compare(&args_into(&format!("plan {flags}"), &killed));
    let saved_steps = json(&checkpoint(&killed))["progress"]["env_steps"]
        .as_u64()
        .unwrap();
    assert!(
        text(&planned).contains(&format!("\"checkpoint_steps\":{saved_steps},")),
        "{}",
        text(&planned)
    );
    let o = compare(&args);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("1 of them left a checkpoint"),
        "{}",
        text(&o)
    );
    assert!(
        text(&o).contains("gail seed 0: resumed at iteration"),
        "{}",
        text(&o)
    );
    assert!(
        !checkpoint(&killed).exists(),
        "the checkpoint outlived its run"
    );
    let resumed = json(&run_file(&killed));
    let resumed_at = resumed["resumed_at"]
        .as_array()
        .expect("resumed_at recorded");
    assert!(resumed_at.len() == 1 && resumed_at[0].as_u64().unwrap() >= saved_at);
    assert_eq!(
        without_measured(&run_file(&killed)),
        without_measured(&run_file(&unstopped))
    );

    // A checkpoint that is not one: reported, and the run starts afresh.
    let broken = scratch("resume-broken");
    std::fs::create_dir_all(checkpoint(&broken).parent().unwrap()).unwrap();
    std::fs::write(checkpoint(&broken), b"{\"format\": 1, \"iden").unwrap();
    let o = compare(&args_into(
        &format!("{flags} --checkpoint-every 10min"),
        &broken,
    ));
    assert!(o.status.success(), "{}", text(&o));
    let said = text(&o);
    assert!(
        said.contains("gail-seed0.checkpoint: not a checkpoint") && said.contains("afresh"),
        "{said}"
    );
    assert!(json(&run_file(&broken)).get("resumed_at").is_none());
    assert_eq!(
        without_measured(&run_file(&broken)),
        without_measured(&run_file(&unstopped))
    );
    assert!(!checkpoint(&broken).exists());

    let o = compare(&args_into(
        "--task cartpole --checkpoint-every sometimes",
        &broken,
    ));
    assert!(
        !o.status.success() && text(&o).contains("nor `off`"),
        "{}",
        text(&o)
    );
    for dir in [unstopped, killed, broken] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn a_run_another_live_sweep_holds_is_left_to_it_and_two_sweeps_share_one_folder() {
    let flags = "--task cartpole --learners gail --seeds 4 --trajectories 10 --budget 20000";
    let runs = |out: &Path| out.join("trajectories-10/runs");
    // A claim by a live process (this test's) on seed 1: the sweep trains the other three.
    let out = scratch("claimed");
    std::fs::create_dir_all(runs(&out)).unwrap();
    let claim = runs(&out).join("gail-seed1.lock");
    let holder = serde_json::json!({
        "pid": std::process::id(),
        "host": hostname(),
        "since": "2026-12-24T15:00:00Z",
    });
    std::fs::write(&claim, holder.to_string()).unwrap();
    let planned = text(&compare(&args_into(&format!("plan {flags}"), &out)));
    let claimed_by = format!(
        "\"claimed_by\":\"process {} on {} since 2026-12-24T15:00:00Z\"",
        std::process::id(),
        hostname()
    );
    assert_eq!(planned.matches(&claimed_by).count(), 1, "{planned}");
    assert_eq!(
        planned.matches("\"claimed_by\":null").count(),
        3,
        "{planned}"
    );
    let o = compare(&args_into(flags, &out));
    assert!(o.status.success(), "{}", text(&o));
    let said = text(&o);
    assert!(
        said.contains("1 of them are being trained by other sweeps now"),
        "{said}"
    );
    assert!(
        said.contains("left 1 run(s) that other sweeps are training (`compare report` merges them once they end): cartpole (10 traj.) gail seed 1 (process"),
        "{said}"
    );
    assert!(!runs(&out).join("gail-seed1.json").exists());
    assert!(claim.exists(), "another process's claim was removed");
    for seed in [0, 2, 3] {
        assert!(runs(&out).join(format!("gail-seed{seed}.json")).exists());
        assert!(!runs(&out).join(format!("gail-seed{seed}.lock")).exists());
    }

    // Two sweeps started together over one folder train each run once between them.
    let shared = scratch("shared");
    let args = args_into(flags, &shared);
    let sweeps: Vec<_> = (0..2)
        .map(|_| {
            Command::new(env!("CARGO_BIN_EXE_compare"))
                .args(&args)
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let said: Vec<String> = sweeps
        .into_iter()
        .map(|s| {
            let o = s.wait_with_output().unwrap();
            assert!(o.status.success(), "{}", text(&o));
            text(&o)
        })
        .collect();
    let trained: usize = said
        .iter()
        .map(|s| s.matches(": scaled score").count())
        .sum();
    assert_eq!(trained, 4, "{said:?}");
    for seed in 0..4 {
        assert!(runs(&shared).join(format!("gail-seed{seed}.json")).exists());
        assert!(!runs(&shared).join(format!("gail-seed{seed}.lock")).exists());
    }
    // The same numbers as the one sweep's (timing apart).
    let one = runs(&out).join("gail-seed0.json");
    assert_eq!(
        without_measured(&runs(&shared).join("gail-seed0.json")),
        without_measured(&one)
    );
}

/// A run file without the fields that measure rather than compute (times, the CPU, resumes).
fn without_measured(path: &Path) -> serde_json::Value {
    let mut v = json(path);
    for field in compare::run_file::MEASURED_FIELDS {
        v.as_object_mut().unwrap().remove(field);
    }
    v
}

/// This machine's name, as `compare` records it in a claim.
fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .expect("a Linux host")
        .trim()
        .to_owned()
}
