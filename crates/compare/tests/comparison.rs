//! The comparison as a typed call (`compare::run_comparison`) is the `compare` command: for the
//! same flags it returns the summary the command writes, with the same numbers to the bit.

use std::path::{Path, PathBuf};
use std::process::Command;

use compare::learners::LearnerName;
use compare::settings::WarmStart;
use compare::{Comparison, Tasks, run_comparison};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ebgail-comparison-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// `value` without the fields that time a run: the only ones two identical runs differ in.
fn without_timing(mut value: serde_json::Value) -> serde_json::Value {
    match &mut value {
        serde_json::Value::Object(map) => {
            map.retain(|key, _| !["mean_wall_seconds", "mean_time_spent"].contains(&key.as_str()));
            for v in map.values_mut() {
                *v = without_timing(v.take());
            }
        }
        serde_json::Value::Array(items) => {
            for v in items {
                *v = without_timing(v.take());
            }
        }
        _ => {}
    }
    value
}

#[test]
fn the_typed_call_returns_the_commands_summary_bit_for_bit() {
    let by_command = scratch("command");
    let status = Command::new(env!("CARGO_BIN_EXE_compare"))
        .args([
            "--task",
            "cartpole",
            "--learners",
            "bc,gail",
            "--seeds",
            "2",
            "--budget",
            "6000",
            "--trajectories",
            "1",
            "--warm-start",
            "bc",
            "--set",
            "gail.adversarial.reward_updates=2",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&by_command)
        .status()
        .expect("the compare binary runs");
    assert!(status.success());

    let by_call = scratch("call");
    let summary = run_comparison(&Comparison {
        learners: Some(vec![LearnerName::Bc, LearnerName::Gail]),
        seeds: Some(2),
        budget: Some(6000),
        trajectories: Some(vec![1]),
        warm_start: Some(WarmStart::Bc),
        overrides: vec!["gail.adversarial.reward_updates=2".to_owned()],
        threads: Some(2),
        out: Some(by_call.clone()),
        ..Comparison::new(Tasks::Named(vec!["cartpole".to_owned()]))
    })
    .unwrap();

    // What the call returns is what it wrote, and what it wrote is what the command wrote.
    let returned = serde_json::to_value(&summary).unwrap();
    assert_eq!(returned, json(&by_call.join("summary.json")));
    let command = without_timing(json(&by_command.join("summary.json")));
    assert_eq!(without_timing(returned), command);
    let scores = &command["tasks"][0]["sizes"][0]["learners"][1]["scores"];
    assert_eq!(scores.as_array().unwrap().len(), 2, "{command}");
    for file in ["trajectories-1/summary.csv", "table.md"] {
        assert!(by_call.join(file).is_file(), "{file}");
    }
    for dir in [by_command, by_call] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn values_the_command_line_refuses_are_refused_naming_the_field() {
    let cartpole = || Comparison::new(Tasks::Named(vec!["cartpole".to_owned()]));
    let refused = [
        (
            Comparison {
                seeds: Some(0),
                ..cartpole()
            },
            "seeds=0",
        ),
        (
            Comparison {
                budget: Some(0),
                ..cartpole()
            },
            "budget=0",
        ),
        (
            Comparison {
                trajectories: Some(vec![0]),
                ..cartpole()
            },
            "trajectories=[0]",
        ),
        (
            Comparison {
                threads: Some(2000),
                ..cartpole()
            },
            "threads=2000",
        ),
        (
            Comparison::new(Tasks::Named(vec!["cartpol".to_owned()])),
            "unknown task `cartpol`",
        ),
        (
            Comparison::new(Tasks::Named(vec!["cartpole,hopper".to_owned()])),
            "not a task name",
        ),
    ];
    for (comparison, message) in refused {
        let e = format!("{:#}", comparison.check().unwrap_err());
        assert!(e.contains(message), "{e} should say {message}");
    }
    assert!(cartpole().check().is_ok());
}
