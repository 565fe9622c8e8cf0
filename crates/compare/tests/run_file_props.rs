//! Property tests of the run-file loader, [`RunResult::from_json`], which a resuming sweep,
//! `compare report`, `compare migrate` and the cost estimate read `runs/LEARNER-seedK.json`
//! through: arbitrary bytes, byte-level and number-level damage to a valid run file, and fields
//! removed or replaced by values of the wrong type or out of range, give an error, or a run
//! whose summary, figures and cost estimate hold only finite numbers and are made in bounded
//! time. A format-3 file's per-iteration diagnostics get the same damage, and what survives it
//! must draw as a finite `compare inspect` figure. The case count is `PROPTEST_CASES` (default 48; `scripts/proptest-long.sh` runs many).

#[path = "../../imitation/tests/common/mutations.rs"]
mod mutations;

use std::path::{Path, PathBuf};

use compare::cost::CostModel;
use compare::run_file::{self, RunResult};
use compare::settings::SweepSettings;
use compare::summary::{Summary, summarize};
use compare::{figure, inspect};
use imitation::ExpertMeta;
use mutations::*;
use proptest::prelude::*;
use proptest::sample::Index;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A committed run file with every optional field (CPU time, threads, the time split, the
/// learner config) and a learning curve.
fn valid_bytes() -> Vec<u8> {
    std::fs::read(root().join("docs/results/figure2/walker/trajectories-25/runs/gail-seed1.json"))
        .unwrap()
}

fn valid() -> RunResult {
    RunResult::from_json(&valid_bytes()).unwrap()
}

/// A committed format-3 run file: its diagnostics hold 300 iterations of EB-GAIL's statistics.
fn valid_with_diagnostics_bytes() -> Vec<u8> {
    std::fs::read(
        root().join("docs/results/figure2/double-pendulum/trajectories-4/runs/ebgail-seed8.json"),
    )
    .unwrap()
}

fn meta(task: &str) -> ExpertMeta {
    let text = std::fs::read_to_string(root().join(format!("experts/{task}/meta.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn walker_meta() -> ExpertMeta {
    meta("walker")
}

fn finite(what: &str, v: f64) {
    assert!(v.is_finite(), "{what} is {v}");
}

/// What every consumer of a loaded run computes from it, checked: the run's own numbers, its
/// summary beside a valid run of the same comparison, both figures, and the cost estimate.
fn reported(run: &RunResult) {
    reported_beside(run, valid(), &walker_meta());
}

/// [`reported`] for a run of the format-3 file's comparison, and its diagnostics drawn as
/// `compare inspect` draws them.
fn reported_with_diagnostics(run: &RunResult) {
    let companion = RunResult::from_json(&valid_with_diagnostics_bytes()).unwrap();
    reported_beside(run, companion, &meta("double-pendulum"));
    if run.diagnostics.is_some() {
        let inspected = inspect::Inspected {
            path: PathBuf::from("ebgail-seed8.json"),
            run: run.clone(),
        };
        let svg = inspect::inspect_svg(&[&inspected]);
        // Eight rows of 300 points is about 150 kB; an axis gone wild makes megabytes.
        assert!(svg.len() < 1_000_000, "a figure of {} bytes", svg.len());
        assert!(
            !svg.contains("NaN") && !svg.contains("inf"),
            "a non-finite coordinate"
        );
    }
}

fn reported_beside(run: &RunResult, companion: RunResult, meta: &ExpertMeta) {
    finite("final_return", run.final_return);
    finite("final_score", run.final_score);
    for &(_, score) in &run.curve {
        finite("a curve score", score);
    }
    let settings = SweepSettings {
        learners: vec![run.learner, companion.learner],
        ..run.settings.clone()
    };
    let runs = [run.clone(), companion];
    let summary = summarize(&settings, meta, &runs);
    summary_is_finite(&summary);
    for svg in [
        figure::scores_svg(&summary),
        figure::curves_svg(
            &settings.task,
            settings.budget,
            &settings.learners,
            &runs[..],
        ),
    ] {
        // A figure has a few hundred elements; a tick loop gone wild makes megabytes.
        assert!(svg.len() < 200_000, "a figure of {} bytes", svg.len());
        assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
    }
    let costs = CostModel::from_runs(runs.iter().cloned());
    for learner in [run.learner, runs[1].learner] {
        if let Some(s) = costs.run_seconds(&run.settings.task, learner, run.settings.budget) {
            finite("estimated seconds", s);
        }
    }
}

fn summary_is_finite(summary: &Summary) {
    for l in &summary.learners {
        finite("mean", l.mean);
        finite("std", l.std);
        finite("mean_wall_seconds", l.mean_wall_seconds);
        l.scores.iter().for_each(|&s| finite("a score", s));
        l.returns.iter().for_each(|&r| finite("a return", r));
        if let Some(i) = l.iqm {
            for v in [i.point, i.lo, i.hi] {
                finite("the IQM interval", v);
            }
        }
        if let Some(c) = l.last_fifth_change {
            finite("last_fifth_change", c);
        }
        if let Some(t) = &l.mean_time_spent {
            finite("mean evaluation seconds", t.evaluation);
            finite("mean training seconds", t.training.trpo);
        }
    }
}

/// Loads `bytes` as a run file: an error (never a panic), or a run that can be reported.
fn load(bytes: &[u8]) {
    if let Ok(run) = RunResult::from_json(bytes) {
        reported(&run);
    }
}

/// JSON values a hand-edited or corrupted run file may hold where another value belongs, as
/// raw text (JSON itself cannot spell `NaN` or `Infinity`; a loader must refuse them as text).
const HOSTILE_VALUES: &[&str] = &[
    "\"\"",
    "\"gail\"",
    "\"bc\"",
    "\"none\"",
    "\"walker\"",
    "\"no-such-task\"",
    "\"1e400\"",
    "[]",
    "[0]",
    "[[0, 1.5]]",
    "[[9007199254740993, 0.5]]",
    "[[100, 1e300]]",
    "[1, 2, 3]",
    "{}",
    "{\"evaluation\": 1}",
    "false",
    "1e100",
    "-1e100",
    "1e101",
    "1.7976931348623157e308",
    "-1.7976931348623157e308",
    "9007199254740992",
    "9007199254740993",
    "100001",
];

/// A change to one field of a run file, found by walking its JSON tree.
#[derive(Clone, Debug)]
enum FieldMutation {
    /// Drop the field (or array element).
    Remove(Index),
    /// Put this text where its value was.
    Replace(Index, &'static str),
}

fn field_mutation() -> impl Strategy<Value = FieldMutation> {
    let hostile: Vec<&'static str> = HOSTILE_NUMBERS
        .iter()
        .chain(HOSTILE_VALUES)
        .copied()
        .collect();
    prop_oneof![
        1 => any::<Index>().prop_map(FieldMutation::Remove),
        4 => (any::<Index>(), proptest::sample::select(hostile))
            .prop_map(|(i, t)| FieldMutation::Replace(i, t)),
    ]
}

/// Every value's path in `v`, parents before children.
fn paths(v: &serde_json::Value, here: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    out.push(here.clone());
    let children: Vec<(String, &serde_json::Value)> = match v {
        serde_json::Value::Object(o) => o.iter().map(|(k, c)| (k.clone(), c)).collect(),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, c)| (i.to_string(), c))
            .collect(),
        _ => Vec::new(),
    };
    for (key, child) in children {
        here.push(key);
        paths(child, here, out);
        here.pop();
    }
}

fn at<'a>(v: &'a mut serde_json::Value, path: &[String]) -> &'a mut serde_json::Value {
    path.iter().fold(v, |v, key| match v {
        serde_json::Value::Array(a) => &mut a[key.parse::<usize>().unwrap()],
        other => &mut other[key.as_str()],
    })
}

/// A placeholder no run file holds, replaced by the raw text after serialising.
const HOLE: &str = "\u{1}hostile\u{1}";

/// Every path of `v` but the root's, parents before children.
fn field_paths(v: &serde_json::Value) -> Vec<Vec<String>> {
    let mut all = Vec::new();
    paths(v, &mut Vec::new(), &mut all);
    all.remove(0);
    all
}

/// A field to change, picked among the fields (their paths) a run file has at the time of the
/// change.
type Pick<'a> = &'a dyn Fn(&[Vec<String>]) -> usize;

/// An owned [`Pick`].
type BoxedPick<'a> = Box<dyn Fn(&[Vec<String>]) -> usize + 'a>;

/// Applies changes to the fields of a run file, each a field and its new text (`None` removes
/// it).
fn change_fields(bytes: &[u8], changes: &[(Pick<'_>, Option<&'static str>)]) -> Vec<u8> {
    let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
    let mut raw = Vec::new();
    for &(pick, text) in changes {
        let all = field_paths(&v);
        let path = &all[pick(&all)];
        match text {
            None => {
                let (last, parent) = path.split_last().unwrap();
                match at(&mut v, parent) {
                    serde_json::Value::Array(a) => {
                        a.remove(last.parse::<usize>().unwrap());
                    }
                    serde_json::Value::Object(o) => {
                        o.remove(last);
                    }
                    _ => unreachable!("a parent holds its children"),
                }
            }
            Some(text) => {
                *at(&mut v, path) = serde_json::Value::String(format!("{HOLE}{}", raw.len()));
                raw.push(text);
            }
        }
    }
    let mut text = serde_json::to_string_pretty(&v).unwrap();
    for (k, t) in raw.iter().enumerate() {
        let quoted = serde_json::to_string(&format!("{HOLE}{k}")).unwrap();
        text = text.replace(&quoted, t);
    }
    text.into_bytes()
}

fn apply_fields(bytes: &[u8], mutations: &[FieldMutation]) -> Vec<u8> {
    apply_fields_under(bytes, &[], mutations)
}

/// [`apply_fields`] with every change made to a field below the path `under` (each picked
/// among the fields there at the time of its change).
fn apply_fields_under(bytes: &[u8], under: &[&str], mutations: &[FieldMutation]) -> Vec<u8> {
    let below = |path: &Vec<String>| {
        path.len() > under.len() && path.iter().zip(under).all(|(a, b)| a == b)
    };
    let picks: Vec<BoxedPick<'_>> = mutations
        .iter()
        .map(|m| {
            let i = match m {
                FieldMutation::Remove(i) | FieldMutation::Replace(i, _) => i,
            };
            Box::new(move |all: &[Vec<String>]| {
                let candidates: Vec<usize> = (0..all.len()).filter(|&k| below(&all[k])).collect();
                candidates[i.index(candidates.len())]
            }) as BoxedPick<'_>
        })
        .collect();
    let changes: Vec<(Pick<'_>, Option<&'static str>)> = mutations
        .iter()
        .zip(&picks)
        .map(|(m, pick)| {
            let text = match m {
                FieldMutation::Remove(_) => None,
                FieldMutation::Replace(_, text) => Some(*text),
            };
            (pick.as_ref(), text)
        })
        .collect();
    change_fields(bytes, &changes)
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes_are_refused_or_reportable(
        bytes in proptest::collection::vec(any::<u8>(), 0..2048),
    ) {
        load(&bytes);
    }

    #[test]
    fn damaged_run_files_are_refused_or_reportable(mutations in json_file_mutations()) {
        load(&apply_all(&valid_bytes(), &mutations));
    }

    #[test]
    fn run_files_with_fields_removed_or_replaced_are_refused_or_reportable(
        mutations in proptest::collection::vec(field_mutation(), 1..4),
    ) {
        load(&apply_fields(&valid_bytes(), &mutations));
    }

    #[test]
    fn damaged_diagnostics_are_refused_or_reportable(
        mutations in proptest::collection::vec(field_mutation(), 1..4),
        bytes in json_file_mutations(),
    ) {
        let fields = apply_fields_under(&valid_with_diagnostics_bytes(), &["diagnostics"], &mutations);
        if let Ok(run) = RunResult::from_json(&fields) {
            reported_with_diagnostics(&run);
        }
        if let Ok(run) = RunResult::from_json(&apply_all(&valid_with_diagnostics_bytes(), &bytes)) {
            reported_with_diagnostics(&run);
        }
    }
}

#[test]
fn the_valid_run_file_is_reportable_and_its_mutations_change_it() {
    let run = valid();
    assert_eq!((run.learner.as_str(), run.seed), ("gail", 1));
    assert!(run.time_spent.is_some() && run.config.is_some() && run.curve.len() > 10);
    reported(&run);
    // A field change reaches the value it names: a replaced score is the hostile text.
    let v: serde_json::Value = serde_json::from_slice(&valid_bytes()).unwrap();
    let k = field_paths(&v)
        .iter()
        .position(|p| p == &["final_score".to_owned()])
        .unwrap();
    let text = String::from_utf8(change_fields(
        &valid_bytes(),
        &[(&|_: &[Vec<String>]| k, Some("1e101"))],
    ))
    .unwrap();
    assert!(text.contains("\"final_score\": 1e101"), "{text}");
    let err = format!("{:#}", RunResult::from_json(text.as_bytes()).unwrap_err());
    assert!(
        err.contains("final_score") && err.contains("1e101"),
        "{err}"
    );
}

/// Every run file in `docs/results` loads: the checks refuse nothing a sweep wrote. The MuJoCo
/// tasks' files need a build with that backend; without it they are refused with that reason.
#[test]
fn every_committed_run_file_loads() {
    let mut count = 0;
    // A MuJoCo run by what it records, not by where it sits (a budget study's folder is named
    // for the study, not the task).
    let mujoco = |bytes: &[u8]| {
        let run: Option<serde_json::Value> = serde_json::from_slice(bytes).ok();
        run.and_then(|v| v["settings"]["task"].as_str().map(str::to_owned))
            .is_some_and(|task| envs::MUJOCO_TASKS.contains(&task.as_str()))
    };
    let mut stack = vec![root().join("docs/results")];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.parent().is_some_and(|p| p.ends_with("runs"))
                && path.extension().is_some_and(|e| e == "json")
            {
                let bytes = std::fs::read(&path).unwrap();
                match RunResult::from_json(&bytes) {
                    Err(e) if mujoco(&bytes) && !envs::task_names().contains(&"hopper-mujoco") => {
                        assert!(format!("{e:#}").contains("--features mujoco"), "{e:#}");
                    }
                    Err(e) => panic!("{}: {e:#}", path.display()),
                    Ok(_) => count += 1,
                }
            }
        }
    }
    assert!(count > 800, "{count} run files");
}

/// The bounds are where the summaries stop being finite: scores of magnitude 1e100 (the
/// largest a run file may hold) still give a finite summary and a figure of a few grid lines,
/// and 1e101, NaN spelled as text or a score that overflowed are refused, naming the field.
#[test]
fn the_largest_numbers_a_run_file_may_hold_are_reportable_and_larger_ones_refused() {
    let mut big = valid();
    big.final_score = -1e100;
    big.final_return = 1e100;
    for point in &mut big.curve {
        point.1 = 1e100;
    }
    big.wall_seconds = 1e100;
    let bytes = serde_json::to_vec(&big).unwrap();
    reported(&RunResult::from_json(&bytes).unwrap());
    let text = String::from_utf8(valid_bytes()).unwrap();
    let score = format!("\"final_score\": {}", valid().final_score);
    assert!(text.contains(&score));
    for (value, named) in [
        ("1e101", "final_score"),
        ("-1e101", "final_score"),
        ("1e400", "final_score"),
        ("NaN", "final_score"),
        ("-Infinity", "final_score"),
        ("\"0.5\"", "final_score"),
        ("null", "final_score"),
    ] {
        let bad = text.replace(&score, &format!("\"final_score\": {value}"));
        let err = format!("{:#}", RunResult::from_json(bad.as_bytes()).unwrap_err());
        assert!(
            err.contains(named) || err.contains("line"),
            "{value}: {err}"
        );
    }
}

/// Each range check, with the field it names.
#[test]
fn a_run_file_outside_its_ranges_is_refused_naming_the_field() {
    type Edit = fn(&mut RunResult);
    let cases: Vec<(&str, Edit)> = vec![
        ("settings.task", |r| r.settings.task = "walker2".into()),
        ("settings.seeds", |r| r.settings.seeds = 0),
        ("settings.seeds", |r| {
            r.settings.seeds = run_file::MAX_SEEDS + 1
        }),
        ("seed", |r| r.seed = r.settings.seeds),
        ("settings.trajectories", |r| r.settings.trajectories = 0),
        ("settings.eval_every", |r| r.settings.eval_every = 0),
        ("settings.curve_episodes", |r| r.settings.curve_episodes = 0),
        ("settings.budget", |r| r.settings.budget = 0),
        ("settings.budget", |r| r.settings.budget = (1 << 53) + 1),
        ("env_steps", |r| r.env_steps = (1 << 53) + 1),
        ("curve points from", |r| r.iterations = r.curve.len() - 1),
        ("curve[0]", |r| r.curve[0].0 = r.env_steps + 1),
        ("curve[1]", |r| r.curve[1].0 = r.curve[0].0 - 1),
        ("curve[2]'s score", |r| r.curve[2].1 = 2e100),
        ("final_return", |r| r.final_return = -1e101),
        ("wall_seconds", |r| r.wall_seconds = -1.0),
        ("cpu_seconds", |r| r.cpu_seconds = Some(-0.5)),
        ("threads", |r| r.threads = Some(0)),
        ("time_spent.trpo_parts.line_search", |r| {
            r.time_spent
                .as_mut()
                .unwrap()
                .training
                .trpo_parts
                .line_search = -1.0;
        }),
        ("time_spent.evaluation", |r| {
            r.time_spent.as_mut().unwrap().evaluation = 1e200;
        }),
    ];
    for (field, change) in cases {
        let mut run = valid();
        change(&mut run);
        let bytes = serde_json::to_vec(&run).unwrap();
        let err = format!("{:#}", RunResult::from_json(&bytes).unwrap_err());
        assert!(err.contains(field), "{field}: {err}");
    }
    // A learner the harness does not know cannot even be held by a run: the file is refused
    // as it is read, naming the name and the valid ones, whether it is the run's learner or
    // one of its sweep's.
    let text = String::from_utf8(valid_bytes()).unwrap();
    for (name, unknown) in [
        ("\"learner\": \"gail\"", "\"learner\": \"dagger\""),
        ("\"gcl\",", "\"dagger\","),
    ] {
        assert_eq!(text.matches(name).count(), 1, "{name}");
        let bad = text.replace(name, unknown);
        let err = format!("{:#}", RunResult::from_json(bad.as_bytes()).unwrap_err());
        assert!(
            err.contains("`dagger`") && err.contains("`ebgail-paper`"),
            "{unknown}: {err}"
        );
    }
}
