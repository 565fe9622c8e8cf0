//! The committed Figure-2 results are what the committed run files give: `compare report` over
//! `docs/results/figure2` into a scratch folder writes every table, summary and claim the
//! repository holds, byte for byte, and the README's aggregate and verdict blocks are the
//! committed `aggregate.md` and `verdict.md`. A run file committed without its tables being
//! regenerated, a hand-edited table or a stale README fails here, naming the file.
//!
//! Figures are left out: their SVG and PNG bytes depend on the fonts a machine has.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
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

#[test]
fn the_committed_tables_are_what_the_committed_runs_give() {
    let committed = root().join("docs/results/figure2");
    let scratch =
        std::env::temp_dir().join(format!("ebgail-committed-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    let report = Command::new(env!("CARGO_BIN_EXE_compare"))
        .arg("report")
        .arg(&committed)
        .arg("--to")
        .arg(&scratch)
        .output()
        .expect("the compare binary runs");
    assert!(
        report.status.success(),
        "{}",
        String::from_utf8_lossy(&report.stderr)
    );

    let outputs = ["md", "json", "csv"];
    let written = files_below(&scratch, &outputs);
    assert!(written.len() > 100, "{} files written", written.len());
    let mut stale = Vec::new();
    for file in &written {
        let ours = std::fs::read(committed.join(file)).ok();
        if ours.as_deref() != Some(std::fs::read(scratch.join(file)).unwrap().as_slice()) {
            stale.push(file.display().to_string());
        }
    }
    // And nothing committed that the report no longer writes (a size or task given up).
    let extra: Vec<String> = files_below(&committed, &outputs)
        .into_iter()
        .filter(|f| !written.contains(f))
        .map(|f| f.display().to_string())
        .collect();
    let _ = std::fs::remove_dir_all(&scratch);
    assert!(
        stale.is_empty() && extra.is_empty(),
        "docs/results/figure2 differs from `compare report docs/results/figure2` in {stale:?} \
         and holds files it no longer writes {extra:?}: run the report and \
         scripts/update-readme-table.py, and commit what they write"
    );

    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    for name in ["aggregate.md", "verdict.md"] {
        let file = std::fs::read_to_string(committed.join(name)).unwrap();
        assert_eq!(
            readme_block(&readme, name),
            file.trim(),
            "README.md's {name} block is not docs/results/figure2/{name}: run \
             scripts/update-readme-table.py"
        );
    }
}
