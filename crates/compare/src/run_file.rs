//! The run file, `runs/LEARNER-seedK.json`: one (learner, seed) run as [`RunResult`], its
//! format ([`RUN_FORMAT`]) and the checks every reader applies ([`RunResult::from_json`]),
//! the fingerprint of the expert a run is scored against ([`expert_fingerprint`]), and what a
//! run measures of the machine it ran on ([`process_cpu_seconds`], [`cpu_model`]).

use std::path::Path;

use anyhow::{Context, Result, bail};
use envs::Fnv;
use serde::{Deserialize, Serialize};

use crate::diagnostics::Diagnostics;
use crate::learners::LearnerName;
use crate::settings::SweepSettings;

/// The format of the run files this version writes. Format 2 added [`RunResult::expert`],
/// format 3 [`RunResult::diagnostics`]; a file of format 1 is neither reused nor reported
/// (`compare migrate` brings format-1 files whose scores check out against the current expert
/// to the current format).
pub const RUN_FORMAT: u32 = 3;

/// The first format that records the expert a run was scored against: files of this format
/// and later ones are reused and reported (a format-2 file is a format-3 one without
/// diagnostics).
pub const FIRST_SCORED_FORMAT: u32 = 2;

/// One (learner, seed) run, as written to `runs/LEARNER-seedK.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunResult {
    /// The file's format, [`RUN_FORMAT`] when written by this version; files written before
    /// formats were numbered are format 1.
    #[serde(default = "first_format")]
    pub format: u32,
    /// What the run was scored against: [`expert_fingerprint`] of the expert's files. Empty in
    /// format 1.
    #[serde(default)]
    pub expert: String,
    /// Learner name.
    pub learner: LearnerName,
    /// Seed.
    pub seed: u64,
    /// The settings it ran under (a rerun with other settings does not reuse it).
    pub settings: SweepSettings,
    /// Mean true return of the final policy over 50 deterministic evaluation episodes.
    pub final_return: f64,
    /// Its scaled score.
    pub final_score: f64,
    /// Environment steps used.
    pub env_steps: u64,
    /// Iterations run.
    pub iterations: usize,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// CPU seconds of the process over the run, all threads (training, curve points and the
    /// final evaluation). Runs written before it was recorded have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu_seconds: Option<f64>,
    /// Threads of the run's pool (results do not depend on it; costs do).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
    /// The build of the physics that stepped it ([`envs::PHYSICS_BUILD`]; results do not depend
    /// on it, costs do). Runs written before it was recorded have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics_build: Option<u32>,
    /// The physics engine and its version when it is not rapier (`mujoco 4.2.0`, from
    /// [`envs::physics_engine`]); rapier runs have none, and their build is `physics_build`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics: Option<String>,
    /// The CPU model of the machine that ran it ([`cpu_model`]; results do not depend on it,
    /// CPU seconds do). Runs written before it was recorded have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu: Option<String>,
    /// Wall seconds by part: the learner's own split of training (for learners that measure
    /// it) and the evaluations (learning-curve points and the final 50 episodes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_spent: Option<RunTime>,
    /// Learning curve: (environment steps, scaled score over `curve_episodes` episodes).
    pub curve: Vec<(u64, f64)>,
    /// The learner's whole config (its defaults with the overrides applied), so that a rerun
    /// after a default has changed does not reuse the run. Runs written before this field
    /// existed have none and are reused as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<serde_json::Value>,
    /// What every iteration reported (format 3; runs of earlier formats have none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diagnostics: Option<Diagnostics>,
    /// BC's config, for an adversarial run whose policy started from BC's (`--warm-start bc`):
    /// BC's defaults and data shape such a run as much as its own config does. Runs written
    /// before it was recorded have none, and are not reused by a warm-started sweep.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start_config: Option<serde_json::Value>,
    /// The iterations at which the run resumed from a checkpoint (`crate::checkpoint`), in
    /// order; none for a run trained in one process. Its numbers are those of an unstopped
    /// run; its times add up the processes that trained it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub resumed_at: Vec<usize>,
}

fn first_format() -> u32 {
    1
}

/// The run-file format `bytes` declare (1 for a file written before formats were numbered), if
/// they are a JSON object with a readable `format`: read before the rest, so that a file of a
/// newer format is told apart from a broken one.
pub fn declared_format(bytes: &[u8]) -> Option<u32> {
    #[derive(Deserialize)]
    struct Declared {
        #[serde(default = "first_format")]
        format: u32,
    }
    serde_json::from_slice::<Declared>(bytes)
        .ok()
        .map(|d| d.format)
}

/// The fields of a run file that two runs of the same run may differ in: what the machine
/// measured (wall and CPU seconds, where the time went) and what it ran on (threads, physics
/// build, CPU model), none of which a run's results depend on. A report merges two files of
/// one run that differ only in these; `scripts/timing_fields.py` names the same for the
/// scripts that compare runs (a test keeps the two lists equal).
pub const MEASURED_FIELDS: [&str; 7] = [
    "wall_seconds",
    "cpu_seconds",
    "time_spent",
    "threads",
    "physics_build",
    "cpu",
    "resumed_at",
];

/// The most seeds a sweep runs (`--seeds`), and so the bound on a run file's seed count: a
/// report lists the missing seeds of every learner, so a corrupt count must not ask for 2^64.
pub const MAX_SEEDS: u64 = 100_000;

pub use crate::diagnostics::MAX_MAGNITUDE;

/// The largest step count a run file may record (budget, steps used, curve points): exact in an
/// f64, and far from overflowing the products the summaries and figures take (`5 * steps`).
pub const MAX_STEPS: u64 = 1 << 53;

impl RunResult {
    /// Whether the file records the expert it was scored against ([`FIRST_SCORED_FORMAT`]), so
    /// that it can be reused and reported.
    pub fn records_its_expert(&self) -> bool {
        self.format >= FIRST_SCORED_FORMAT
    }

    /// The run as its file holds it: objects indented, arrays on one line (a curve point, a
    /// config's layer sizes, a diagnostics column), so that a run of hundreds of iterations
    /// stays a file to read and to diff.
    pub fn to_json(&self) -> Result<Vec<u8>> {
        let mut bytes = Vec::new();
        let mut writer =
            serde_json::Serializer::with_formatter(&mut bytes, ArraysOnOneLine::default());
        self.serialize(&mut writer).context("serialising a run")?;
        Ok(bytes)
    }

    /// The budget that shaped this run: none for BC, which takes no environment steps, so that
    /// its runs are the same under any budget.
    pub fn shaping_budget(&self) -> Option<u64> {
        self.learner
            .takes_env_steps()
            .then_some(self.settings.budget)
    }

    /// Parses a run file's bytes and checks what they hold: a sweep resuming, `compare report`,
    /// `compare migrate` and the cost estimate all read run files through it.
    ///
    /// # Errors
    /// A newer format than [`RUN_FORMAT`]; not JSON of a run, or a field outside its range
    /// (naming it): an unknown task or learner,
    /// a seed outside `0..settings.seeds`, a count of 0 where a run needs one, a step count
    /// above 2^53 or a curve point past the steps used, a return, score or time that is not a
    /// finite number of magnitude at most 1e100, a negative time.
    pub fn from_json(bytes: &[u8]) -> Result<RunResult> {
        // A newer format may mean other things by the same fields: it is not this version's
        // to read, whether or not its fields happen to parse.
        if let Some(format) = declared_format(bytes).filter(|&f| f > RUN_FORMAT) {
            bail!(
                "a run file of format {format}, newer than the format {RUN_FORMAT} this compare \
                 reads: written by a newer compare, which is the one to read it with"
            );
        }
        let run: RunResult = serde_json::from_slice(bytes).context("not JSON of a run")?;
        run.check()?;
        Ok(run)
    }

    fn check(&self) -> Result<()> {
        let s = &self.settings;
        if !envs::task_names().contains(&s.task.as_str()) {
            if envs::MUJOCO_TASKS.contains(&s.task.as_str()) {
                bail!(
                    "settings.task {:?} runs on MuJoCo, which this compare was built without \
                     (`--features mujoco`)",
                    s.task
                );
            }
            bail!("settings.task {:?} is not a task of this compare", s.task);
        }
        if !(1..=MAX_SEEDS).contains(&s.seeds) {
            bail!("settings.seeds is {}, outside 1..={MAX_SEEDS}", s.seeds);
        }
        if self.seed >= s.seeds {
            bail!(
                "seed {} is not below settings.seeds = {}",
                self.seed,
                s.seeds
            );
        }
        for (name, count) in [
            ("settings.trajectories", s.trajectories),
            ("settings.eval_every", s.eval_every),
            ("settings.curve_episodes", s.curve_episodes),
        ] {
            if count == 0 {
                bail!("{name} is 0");
            }
        }
        for (name, steps) in [("settings.budget", s.budget), ("env_steps", self.env_steps)] {
            if steps > MAX_STEPS {
                bail!("{name} is {steps}, above 2^53");
            }
        }
        if s.budget == 0 {
            bail!("settings.budget is 0");
        }
        if self.curve.len() > self.iterations {
            bail!(
                "{} curve points from {} iterations (at most one per iteration)",
                self.curve.len(),
                self.iterations
            );
        }
        let mut previous = 0;
        for (k, &(steps, score)) in self.curve.iter().enumerate() {
            if steps < previous || steps > self.env_steps {
                bail!(
                    "curve[{k}] is at step {steps}: the points must be in order, at most \
                     env_steps = {}",
                    self.env_steps
                );
            }
            previous = steps;
            number(&format!("curve[{k}]'s score"), score)?;
        }
        number("final_return", self.final_return)?;
        number("final_score", self.final_score)?;
        let mut times = vec![("wall_seconds", self.wall_seconds)];
        times.extend(self.cpu_seconds.map(|c| ("cpu_seconds", c)));
        if let Some(t) = &self.time_spent {
            let (u, p) = (&t.training, &t.training.trpo_parts);
            times.extend([
                ("time_spent.physics", u.physics),
                ("time_spent.policy", u.policy),
                ("time_spent.reward_model", u.reward_model),
                ("time_spent.relabel", u.relabel),
                ("time_spent.trpo", u.trpo),
                ("time_spent.trpo_parts.advantages", p.advantages),
                ("time_spent.trpo_parts.natural_gradient", p.natural_gradient),
                ("time_spent.trpo_parts.line_search", p.line_search),
                ("time_spent.trpo_parts.value_fit", p.value_fit),
                ("time_spent.evaluation", t.evaluation),
            ]);
        }
        for (name, seconds) in times {
            number(name, seconds)?;
            if seconds < 0.0 {
                bail!("{name} is {seconds}, a negative time");
            }
        }
        if self.threads == Some(0) {
            bail!("threads is 0");
        }
        if let Some(d) = &self.diagnostics {
            d.check(self.iterations, self.env_steps)?;
        }
        Ok(())
    }
}

/// serde_json's pretty layout outside arrays and its compact one inside them.
#[derive(Default)]
struct ArraysOnOneLine {
    pretty: serde_json::ser::PrettyFormatter<'static>,
    /// Arrays open around the value being written.
    depth: usize,
}

impl serde_json::ser::Formatter for ArraysOnOneLine {
    fn begin_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.depth += 1;
        w.write_all(b"[")
    }

    fn end_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.depth -= 1;
        w.write_all(b"]")
    }

    fn begin_array_value<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        if first { Ok(()) } else { w.write_all(b",") }
    }

    fn end_array_value<W: ?Sized + std::io::Write>(&mut self, _: &mut W) -> std::io::Result<()> {
        Ok(())
    }

    fn begin_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        match self.depth {
            0 => self.pretty.begin_object(w),
            _ => w.write_all(b"{"),
        }
    }

    fn end_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        match self.depth {
            0 => self.pretty.end_object(w),
            _ => w.write_all(b"}"),
        }
    }

    fn begin_object_key<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        match (self.depth, first) {
            (0, _) => self.pretty.begin_object_key(w, first),
            (_, true) => Ok(()),
            (_, false) => w.write_all(b","),
        }
    }

    fn begin_object_value<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        match self.depth {
            0 => self.pretty.begin_object_value(w),
            _ => w.write_all(b":"),
        }
    }

    fn end_object_value<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        match self.depth {
            0 => self.pretty.end_object_value(w),
            _ => Ok(()),
        }
    }
}

/// A run file's real number: finite, of magnitude at most [`MAX_MAGNITUDE`].
fn number(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v.abs() <= MAX_MAGNITUDE {
        Ok(())
    } else {
        bail!("{name} is {v:e}, not a number of magnitude at most {MAX_MAGNITUDE:e}")
    }
}

/// Where a run's wall time went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunTime {
    /// Training, by part (zero for learners that do not measure it, such as BC).
    #[serde(flatten)]
    pub training: imitation::TimeSpent,
    /// The learning-curve points and the final evaluation.
    pub evaluation: f64,
}

impl RunTime {
    pub(crate) fn add(&mut self, o: &RunTime, weight: f64) {
        let (t, u) = (&mut self.training, &o.training);
        t.physics += weight * u.physics;
        t.policy += weight * u.policy;
        t.reward_model += weight * u.reward_model;
        t.relabel += weight * u.relabel;
        t.trpo += weight * u.trpo;
        let (p, q) = (&mut t.trpo_parts, &u.trpo_parts);
        p.advantages += weight * q.advantages;
        p.natural_gradient += weight * q.natural_gradient;
        p.line_search += weight * q.line_search;
        p.value_fit += weight * q.value_fit;
        self.evaluation += weight * o.evaluation;
    }
}

/// The files that make an expert what its runs are scored against: `meta.json` holds the
/// expert's and the random policy's returns (the 1 and the 0 of every score), `demos.npz` the
/// demonstrations, `policy.json` the policy that records any beyond them.
const EXPERT_FILES: [&str; 3] = ["meta.json", "policy.json", "demos.npz"];

/// Identifies the expert in `dir` by its files, byte for byte: FNV-1a (64 bits) over each of
/// [`EXPERT_FILES`]' name, length and contents, as 16 hex digits. A run records it, and a run
/// scored against other files is never reused or reported.
///
/// # Errors
/// A file that cannot be read, naming it.
pub fn expert_fingerprint(dir: &Path) -> Result<String> {
    let mut hash = Fnv::default();
    for name in EXPERT_FILES {
        let path = dir.join(name);
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        hash.bytes(name.as_bytes());
        hash.bytes(&(bytes.len() as u64).to_le_bytes());
        hash.bytes(&bytes);
    }
    Ok(format!("{:016x}", hash.finish()))
}

/// This machine's CPU model as the kernel names it (`model name` in `/proc/cpuinfo`), so that a
/// later reader can tell which runs' CPU seconds compare; None where there is no such file.
pub fn cpu_model() -> Option<String> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    info.lines()
        .find_map(|l| l.strip_prefix("model name")?.split_once(':'))
        .map(|(_, name)| name.trim().to_owned())
}

/// CPU seconds this process has used so far, on every thread (user and system time).
pub fn process_cpu_seconds() -> f64 {
    // SAFETY: `getrusage` only writes the struct it is given, which is zeroed and ours.
    let usage = unsafe {
        let mut usage: libc::rusage = std::mem::zeroed();
        if libc::getrusage(libc::RUSAGE_SELF, &mut usage) != 0 {
            return f64::NAN;
        }
        usage
    };
    let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    seconds(usage.ru_utime) + seconds(usage.ru_stime)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_records_the_cpu_model_where_the_kernel_names_it() {
        if std::path::Path::new("/proc/cpuinfo").exists() {
            let name = cpu_model().expect("a model name in /proc/cpuinfo");
            assert!(!name.is_empty() && !name.contains('\n'), "{name:?}");
        }
    }

    #[test]
    fn an_expert_s_fingerprint_changes_with_any_of_its_files() {
        let dir = std::env::temp_dir().join(format!("compare-expert-id-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for name in EXPERT_FILES {
            std::fs::write(dir.join(name), name).unwrap();
        }
        let first = expert_fingerprint(&dir).unwrap();
        assert_eq!(expert_fingerprint(&dir).unwrap(), first);
        for name in EXPERT_FILES {
            std::fs::write(dir.join(name), format!("{name} changed")).unwrap();
            assert_ne!(expert_fingerprint(&dir).unwrap(), first, "{name}");
            std::fs::write(dir.join(name), name).unwrap();
        }
        assert_eq!(expert_fingerprint(&dir).unwrap(), first);
        std::fs::remove_file(dir.join("demos.npz")).unwrap();
        let err = format!("{:#}", expert_fingerprint(&dir).unwrap_err());
        assert!(err.contains("demos.npz"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
