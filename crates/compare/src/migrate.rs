//! `compare migrate DIR...`: brings run files written before run-file formats were numbered
//! (format 1) to format 2 ([`FIRST_SCORED_FORMAT`], which adds the expert's fingerprint and
//! nothing else a format-1 file lacks: such a file has no diagnostics to give format 3), so that finished results survive the new rule that a run is
//! reused or reported only with the fingerprint of the expert it was scored against.
//!
//! A format-1 file recorded no expert, so a migration can check only what the file itself
//! shows: that it recorded its learner config, and that its final scaled score is, bit for
//! bit, the current expert's scaled score of its final return (so `meta.json`'s expert and
//! random returns are the ones it was scored with). It cannot see whether the demonstrations or
//! the policy changed: migrate only files made since the expert's files last changed (`git log
//! experts/TASK`). A file that fails a check is left as it is and listed; the sweep then reruns
//! it.
//!
//! The oldest files recorded no learner config either. With `assume_current_config` they are
//! given the config the current defaults (and the file's own `--set` flags) make, which is an
//! assumption the caller states; `docs/lab-notes.md` gives the reruns that back it for the
//! committed results (the same final return, bit for bit, from the current code).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use envs::Env;
use imitation::write_atomically;

use crate::run_file::{FIRST_SCORED_FORMAT, RunResult, expert_fingerprint};

/// What a migration did.
#[derive(Debug, Default)]
pub struct Migrated {
    /// Format-1 files that passed the checks and were rewritten in [`FIRST_SCORED_FORMAT`].
    pub stamped: Vec<PathBuf>,
    /// Files already in [`RUN_FORMAT`], left alone.
    pub current: usize,
    /// Files left as they are, with the reason.
    pub refused: Vec<(PathBuf, String)>,
}

/// Migrates every run file under `dirs` (laid out as `compare report` reads them) against the
/// experts in `experts_dir`.
///
/// # Errors
/// An unreadable directory, an expert that cannot be loaded, or a failed write (naming it).
pub fn migrate(
    dirs: &[PathBuf],
    experts_dir: &Path,
    assume_current_config: bool,
) -> Result<Migrated> {
    let mut experts: BTreeMap<String, (imitation::Expert, String, envs::TaskFamily)> =
        BTreeMap::new();
    let mut done = Migrated::default();
    for dir in dirs {
        for path in crate::report::run_files(dir)? {
            let bytes =
                std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            let mut run = match RunResult::from_json(&bytes) {
                Ok(run) => run,
                Err(e) => {
                    done.refused.push((path, format!("{e:#}")));
                    continue;
                }
            };
            if run.records_its_expert() {
                done.current += 1;
                continue;
            }
            let task = run.settings.task.clone();
            if !experts.contains_key(&task) {
                let spec = envs::make(&task)
                    .with_context(|| format!("{}: task {task}", path.display()))?
                    .spec()
                    .clone();
                let expert_dir = experts_dir.join(&task);
                let expert = imitation::Expert::load(&expert_dir, &spec)?;
                let id = expert_fingerprint(&expert_dir)?;
                experts.insert(task.clone(), (expert, id, spec.family));
            }
            let (expert, id, family) = &experts[&task];
            if run.config.is_none() && assume_current_config {
                run.config = Some(crate::learner_config::config_json(
                    run.learner,
                    crate::learner_config::TaskDefaults {
                        family: *family,
                        demonstration_step: envs::protocol(&task)?.demonstration_step,
                    },
                    &run.settings.overrides,
                )?);
            }
            if let Some(why) = why_not(&run, expert) {
                done.refused.push((path, why));
                continue;
            }
            run.format = FIRST_SCORED_FORMAT;
            run.expert = id.clone();
            write_atomically(&path, &run.to_json()?)
                .with_context(|| format!("writing {}", path.display()))?;
            done.stamped.push(path);
        }
    }
    Ok(done)
}

/// Why a format-1 run cannot be migrated, if it cannot.
fn why_not(run: &RunResult, expert: &imitation::Expert) -> Option<String> {
    if run.format != 1 {
        return Some(format!(
            "format {} is not 1, and not one this compare reports: written by a newer compare?",
            run.format
        ));
    }
    if run.config.is_none() {
        return Some(
            "it recorded no learner config, so it cannot be matched to one (see \
             --assume-current-config)"
                .into(),
        );
    }
    let rescored = expert.scaled_score(run.final_return);
    if rescored.to_bits() != run.final_score.to_bits() {
        return Some(format!(
            "its score {} is not the current expert's score of its return {} ({rescored}): \
             it was scored against another expert",
            run.final_score, run.final_return
        ));
    }
    None
}
