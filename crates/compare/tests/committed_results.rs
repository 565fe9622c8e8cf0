//! The committed results are what the committed run files give: `compare report` over a results
//! folder into a scratch folder writes every table, summary and claim the repository holds
//! there, byte for byte. Checked: Figure 2 (`docs/results/figure2`, reported at the tasks'
//! protocol budgets alone, `--protocol-budgets`, and the README's aggregate
//! and verdict blocks, which must be its `aggregate.md` and `verdict.md`, and the MuJoCo
//! verdict block, `docs/results/mujoco/verdict.md`), the queue's 25M-step
//! budget studies (`docs/results/experiments/*-25m`), and, built with `--features mujoco`, the
//! MuJoCo panels (`docs/results/mujoco/*`, those at the protocol's budget, `*-mujoco`, reported
//! with `--protocol-budgets` as Figure 2 is) and their combined report (`docs/results/mujoco`,
//! over the `*-mujoco` panels). A run file committed without its tables being
//! regenerated, a hand-edited table or a stale README fails here, naming the file. (The other
//! experiments ran under configs or formats that today's report leaves out, by design.)
//!
//! Figures are left out: their SVG and PNG bytes depend on the fonts a machine has.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// Every file below `dir` whose extension is one of `extensions`, as paths relative to `dir`.
fn files_below(dir: &Path, extensions: &[&str]) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                // The run files are the input, not an output.
                if !path.ends_with("runs") {
                    stack.push(path);
                }
            } else if path
                .extension()
                .is_some_and(|e| extensions.iter().any(|x| e == *x))
            {
                found.push(path.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    found.sort();
    found
}

/// The README's block between `<!-- NAME -->` and `<!-- /NAME -->`.
fn readme_block<'a>(readme: &'a str, name: &str) -> &'a str {
    let open = format!("<!-- {name} -->\n");
    let start = readme
        .find(&open)
        .unwrap_or_else(|| panic!("README.md has no {open:?} marker"))
        + open.len();
    let end = readme[start..]
        .find(&format!("\n<!-- /{name} -->"))
        .unwrap_or_else(|| panic!("README.md has no closing marker for {name}"));
    &readme[start..start + end]
}

/// Reports `committed` into a scratch folder and fails, naming the files, unless every table,
/// summary and CSV it writes is the committed one and nothing else is committed there.
fn holds_what_its_runs_give(committed: &Path) {
    holds_the_report_of(&[committed.to_path_buf()], committed, Extras::Anywhere, &[]);
}

/// Where a committed output that the report no longer writes counts as stale.
#[derive(Clone, Copy, PartialEq)]
enum Extras {
    /// Anywhere below the folder (a report's own folder).
    Anywhere,
    /// Directly in it (a combined report over some of the folders in it, which hold other
    /// reports' files too): the MuJoCo panels', built only with MuJoCo.
    #[cfg_attr(not(feature = "mujoco"), allow(dead_code))]
    AtTheTop,
}

/// Reports `inputs` together (with the report's `flags`) into a scratch folder and fails,
/// naming the files, unless every table, summary and CSV it writes is the one committed in
/// `committed`, and no output is committed there (as `extras` says) that the report no longer
/// writes.
fn holds_the_report_of(inputs: &[PathBuf], committed: &Path, extras: Extras, flags: &[&str]) {
    let scratch = std::env::temp_dir().join(format!(
        "ebgail-committed-report-{}-{}",
        std::process::id(),
        committed.file_name().unwrap().to_string_lossy()
    ));
    let _ = std::fs::remove_dir_all(&scratch);
    let report = Command::new(env!("CARGO_BIN_EXE_compare"))
        .arg("report")
        .args(inputs)
        .arg("--to")
        .arg(&scratch)
        .args(flags)
        .output()
        .expect("the compare binary runs");
    assert!(
        report.status.success(),
        "{}: {}",
        committed.display(),
        String::from_utf8_lossy(&report.stderr)
    );

    let outputs = ["md", "json", "csv"];
    let written = files_below(&scratch, &outputs);
    assert!(written.len() >= 4, "{} files written", written.len());
    let mut stale = Vec::new();
    for file in &written {
        let ours = std::fs::read(committed.join(file)).ok();
        if ours.as_deref() != Some(std::fs::read(scratch.join(file)).unwrap().as_slice()) {
            stale.push(file.display().to_string());
        }
    }
    // And nothing committed that the report no longer writes (a size or task given up).
    let extra: Vec<String> = files_below(committed, &outputs)
        .into_iter()
        .filter(|f| extras == Extras::Anywhere || f.parent() == Some(Path::new("")))
        .filter(|f| !written.contains(f))
        .map(|f| f.display().to_string())
        .collect();
    let _ = std::fs::remove_dir_all(&scratch);
    let name = committed
        .strip_prefix(root())
        .unwrap_or(committed)
        .display();
    assert!(
        stale.is_empty() && extra.is_empty(),
        "{name} differs from `compare report` of its runs in {stale:?} and holds files it no \
         longer writes {extra:?}: run the report (scripts/refresh-results.sh, and \
         scripts/update-readme-table.py for Figure 2), and commit what it writes"
    );
}

/// The folders directly in `dir` whose name ends with `suffix` and that hold a run file (a
/// study whose first runs are still going holds none yet).
fn folders_in(dir: &Path, suffix: &str) -> Vec<PathBuf> {
    let holds_runs = |p: &Path| {
        std::fs::read_dir(p).unwrap().flatten().any(|size| {
            std::fs::read_dir(size.path().join("runs")).is_ok_and(|mut runs| {
                runs.any(|r| r.is_ok_and(|r| r.path().extension().is_some_and(|e| e == "json")))
            })
        })
    };
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir() && p.to_string_lossy().ends_with(suffix) && holds_runs(p))
        .collect();
    found.sort();
    found
}

#[test]
fn the_committed_figure2_tables_and_the_readme_are_what_the_runs_give() {
    // The grid stands for the protocol: a run at a budget its task no longer sets does not count.
    let committed = root().join("docs/results/figure2");
    holds_the_report_of(
        std::slice::from_ref(&committed),
        &committed,
        Extras::Anywhere,
        &["--protocol-budgets"],
    );
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    // The MuJoCo panels' combined verdict is checked against its runs where MuJoCo is built
    // (below); the README holds the committed file, whichever build runs this.
    for (name, file) in [
        ("aggregate.md", "docs/results/figure2/aggregate.md"),
        ("verdict.md", "docs/results/figure2/verdict.md"),
        ("mujoco/verdict.md", "docs/results/mujoco/verdict.md"),
    ] {
        let text = std::fs::read_to_string(root().join(file)).unwrap();
        assert_eq!(
            readme_block(&readme, name),
            text.trim(),
            "README.md's {name} block is not {file}: run scripts/update-readme-table.py"
        );
    }
}

#[test]
fn the_committed_budget_studies_are_what_their_runs_give() {
    let studies = folders_in(&root().join("docs/results/experiments"), "-25m");
    assert!(!studies.is_empty());
    for study in studies {
        holds_what_its_runs_give(&study);
    }
}

#[cfg(feature = "mujoco")]
#[test]
fn the_committed_mujoco_panels_are_what_their_runs_give() {
    let mujoco = root().join("docs/results/mujoco");
    let panels = folders_in(&mujoco, "");
    assert!(panels.len() >= 3, "{panels:?}");
    for panel in &panels {
        // A panel at the protocol's budget is reported as Figure 2 is; a budget study at its own.
        let at_the_protocol = panel.to_string_lossy().ends_with("-mujoco");
        let flags: &[&str] = if at_the_protocol {
            &["--protocol-budgets"]
        } else {
            &[]
        };
        holds_the_report_of(std::slice::from_ref(panel), panel, Extras::Anywhere, flags);
    }
    // The panels at the protocol's budget (`TASK-mujoco`, not their budget studies), reported
    // together in the folder above them: the tasks' combined table, claims and verdict.
    let at_the_protocol: Vec<PathBuf> = folders_in(&mujoco, "-mujoco");
    assert!(at_the_protocol.len() >= 2, "{at_the_protocol:?}");
    holds_the_report_of(
        &at_the_protocol,
        &mujoco,
        Extras::AtTheTop,
        &["--protocol-budgets"],
    );
    // The 25M-step budget studies (`TASK-mujoco-25m`), read together at GAIL's budget.
    let at_gails_budget: Vec<PathBuf> = folders_in(&mujoco, "-mujoco-25m");
    assert!(!at_gails_budget.is_empty(), "{at_gails_budget:?}");
    holds_the_report_of(
        &at_gails_budget,
        &mujoco.join("at-gails-budget"),
        Extras::Anywhere,
        &["--combined-only"],
    );
}
