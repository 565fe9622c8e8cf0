//! The training state written after every TRPO iteration (`experts/TASK/checkpoint.json`,
//! not committed), so that a killed run resumes where it stopped, and its loader, which checks
//! it as `nn::io::load` checks its files.

use std::path::Path;

use anyhow::{Context, Result};
use envs::EnvSpec;
use imitation::PolicySnapshot;
use serde::{Deserialize, Serialize};
use trpo::Agent;

/// Everything training needs to continue, and what it has to report at the end.
#[derive(Serialize, Deserialize)]
pub(crate) struct Checkpoint {
    /// TRPO iterations run.
    pub(crate) iteration: usize,
    /// Environment steps sampled, DAgger's included.
    pub(crate) env_steps: u64,
    /// Wall-clock seconds of training, over every process that trained.
    pub(crate) wall_seconds: f64,
    /// The policy, its observation normaliser and the value function, as training left them.
    pub(crate) agent: Agent,
    /// The best selection evaluation so far: (met the criterion, mean return, policy).
    pub(crate) best: Option<(bool, f64, PolicySnapshot)>,
    /// Consecutive selection evaluations that met the criterion.
    pub(crate) solved_streak: usize,
    /// How the agent was initialised when not from scratch ([`imitation::TrainingRecord::method`]).
    #[serde(default)]
    pub(crate) method: Option<String>,
    /// Iterations at which training resumed from this file ([`imitation::TrainingRecord::resumed_at`]).
    #[serde(default)]
    pub(crate) resumed_at: Vec<usize>,
}

impl Checkpoint {
    /// Records that training continues from this checkpoint. Finishing without training
    /// (`--iterations` at or below the checkpoint's) changes no number, so it does not count.
    pub(crate) fn note_resumption(&mut self, max_iterations: usize) {
        if self.iteration < max_iterations {
            self.resumed_at.push(self.iteration);
        }
    }
}

/// Reads the checkpoint at `path`, if there is one, and checks it as `nn::io::load` checks its
/// files: every network's weights fit its layer sizes, every value is finite and in its domain,
/// and the networks fit `spec`'s task. Without this a corrupted checkpoint loads and then panics
/// in nn's shape asserts at the first forward pass.
///
/// # Errors
/// If the file exists but cannot be read, is not a checkpoint, or is inconsistent; the message
/// names the file.
pub(crate) fn read_checkpoint(path: &Path, spec: &EnvSpec) -> Result<Option<Checkpoint>> {
    let bytes = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(e)
                .with_context(|| format!("{}: cannot read the checkpoint", path.display()));
        }
    };
    let c: Checkpoint = serde_json::from_slice(&bytes).with_context(|| {
        format!(
            "{}: unreadable checkpoint; delete it to start over",
            path.display()
        )
    })?;
    c.validate(spec).map_err(|what| {
        anyhow::anyhow!(
            "{}: inconsistent checkpoint: {what}; delete it to start over",
            path.display()
        )
    })?;
    Ok(Some(c))
}

/// More steps than any run takes (a million a second for 285 years); a larger count is
/// corruption, and would overflow as training adds to it.
const MAX_ENV_STEPS: u64 = 1 << 53;

impl Checkpoint {
    fn validate(&self, spec: &EnvSpec) -> Result<(), String> {
        if self.wall_seconds.is_nan() || self.wall_seconds < 0.0 {
            return Err(format!(
                "wall_seconds is {}, expected a non-negative number of seconds",
                self.wall_seconds
            ));
        }
        if self.env_steps > MAX_ENV_STEPS {
            return Err(format!(
                "env_steps is {}, more than any run takes (2^53)",
                self.env_steps
            ));
        }
        if self.solved_streak > self.iteration {
            return Err(format!(
                "solved_streak {} is longer than the {} iterations run",
                self.solved_streak, self.iteration
            ));
        }
        let snapshot = PolicySnapshot {
            policy: self.agent.policy.clone(),
            obs_normalizer: self.agent.obs_normalizer.clone(),
        };
        check_snapshot(&snapshot, spec).map_err(|e| format!("agent: {e}"))?;
        (self.agent.value)
            .check(spec.obs_dim)
            .map_err(|e| format!("agent: {e}"))?;
        if let Some((_, _, best)) = &self.best {
            check_snapshot(best, spec).map_err(|e| format!("selection-best policy: {e}"))?;
        }
        Ok(())
    }
}

/// Checks a policy with its normaliser as `PolicySnapshot`'s file loader does, and its sizes
/// against the task's.
fn check_snapshot(s: &PolicySnapshot, spec: &EnvSpec) -> Result<(), String> {
    trpo::check_policy(&s.policy, &s.obs_normalizer, spec.obs_dim, spec.act_dim)
        .map_err(|e| format!("{e} (task `{}`)", spec.name))
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use envs::Env;
    use trpo::TrpoConfig;

    use super::*;
    use crate::train::snapshot_of;

    fn cartpole_spec() -> EnvSpec {
        envs::make("cartpole").unwrap().spec().clone()
    }

    /// A cart-pole checkpoint of `agent` at iteration 3, whose selection-best snapshot is the
    /// agent's own.
    pub(super) fn checkpoint_of(
        agent: Agent,
        method: Option<String>,
        resumed_at: Vec<usize>,
    ) -> Checkpoint {
        let best = Some((true, 12.5, snapshot_of(&agent)));
        Checkpoint {
            iteration: 3,
            env_steps: 15_000,
            wall_seconds: 2.5,
            agent,
            best,
            solved_streak: 1,
            method,
            resumed_at,
        }
    }

    /// A fresh cart-pole checkpoint as JSON.
    fn checkpoint_json() -> serde_json::Value {
        let agent = Agent::new(4, 1, &TrpoConfig::default(), 0);
        serde_json::to_value(checkpoint_of(agent, None, Vec::new())).unwrap()
    }

    /// Writes `json` under `name` and reads it back as a checkpoint for the cart-pole.
    fn read_back(name: &str, json: &serde_json::Value) -> (PathBuf, Result<Option<Checkpoint>>) {
        let dir = std::env::temp_dir().join(format!("experts-checkpoint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, serde_json::to_vec(json).unwrap()).unwrap();
        let read = read_checkpoint(&path, &cartpole_spec());
        (path, read)
    }

    /// Asserts that reading the checkpoint edited by `edit` fails naming the file and `what`.
    fn assert_refused(name: &str, what: &str, edit: impl FnOnce(&mut serde_json::Value)) {
        let mut json = checkpoint_json();
        edit(&mut json);
        let (path, read) = read_back(name, &json);
        let e = format!(
            "{:#}",
            read.err().expect("the checkpoint should be refused")
        );
        assert!(e.contains(&path.display().to_string()), "{e}");
        assert!(e.contains(what), "expected {what:?} in: {e}");
    }

    fn drop_last(v: &mut serde_json::Value) {
        v.as_array_mut().unwrap().pop();
    }

    #[test]
    fn a_valid_checkpoint_reads_back() {
        let (_, read) = read_back("valid.json", &checkpoint_json());
        let c = read.unwrap().unwrap();
        assert_eq!((c.iteration, c.env_steps, c.solved_streak), (3, 15_000, 1));
        assert_eq!(c.wall_seconds, 2.5);
    }

    #[test]
    fn a_checkpoint_whose_weights_do_not_fit_is_refused_when_read() {
        // Each of these used to load and then panic in nn's shape asserts at the first forward
        // pass or optimiser step.
        assert_refused("policy-params.json", "policy: mean network", |j| {
            drop_last(&mut j["agent"]["policy"]["mean"]["params"])
        });
        assert_refused("policy-log-std.json", "policy: 0 log-std entries", |j| {
            drop_last(&mut j["agent"]["policy"]["log_std"])
        });
        assert_refused("normaliser.json", "observation normaliser", |j| {
            drop_last(&mut j["agent"]["obs_normalizer"]["m2"])
        });
        assert_refused("value-net.json", "value network", |j| {
            drop_last(&mut j["agent"]["value"]["net"]["params"])
        });
        assert_refused("value-optimiser.json", "value optimiser", |j| {
            drop_last(&mut j["agent"]["value"]["optimizer"]["m"]);
            drop_last(&mut j["agent"]["value"]["optimizer"]["v"]);
        });
        assert_refused("best.json", "selection-best policy", |j| {
            drop_last(&mut j["best"][2]["policy"]["mean"]["params"])
        });
    }

    #[test]
    fn a_checkpoint_of_another_task_is_refused() {
        let other = Agent::new(3, 1, &TrpoConfig::default(), 0);
        assert_refused("other-task.json", "3 observations", |j| {
            j["agent"] = serde_json::to_value(&other).unwrap()
        });
    }

    #[test]
    fn a_negative_wall_time_is_refused() {
        assert_refused("negative-wall.json", "wall_seconds", |j| {
            j["wall_seconds"] = (-5.0).into()
        });
    }

    #[test]
    fn counters_that_cannot_be_are_refused() {
        // Adding an iteration's steps to this overflowed (a panic in debug builds).
        assert_refused("env-steps.json", "env_steps", |j| {
            j["env_steps"] = u64::MAX.into()
        });
        assert_refused("streak.json", "solved_streak 4", |j| {
            j["solved_streak"] = 4.into()
        });
    }

    #[test]
    fn a_checkpoint_that_exists_but_cannot_be_read_is_an_error() {
        // A directory in its place used to be taken for "no checkpoint": training restarted
        // from scratch and then failed to write its own checkpoint.
        let path = std::env::temp_dir()
            .join(format!("experts-checkpoint-dir-{}", std::process::id()))
            .join("checkpoint.json");
        std::fs::create_dir_all(&path).unwrap();
        let e = format!(
            "{:#}",
            read_checkpoint(&path, &cartpole_spec()).err().unwrap()
        );
        assert!(e.contains(&path.display().to_string()), "{e}");
        let absent = path.with_file_name("absent.json");
        assert!(
            read_checkpoint(&absent, &cartpole_spec())
                .unwrap()
                .is_none()
        );
    }

    #[test]
    fn only_a_resumption_that_trains_on_is_recorded() {
        let mut c = Checkpoint {
            iteration: 195,
            env_steps: 9_750_000,
            wall_seconds: 1.0,
            agent: Agent::new(4, 1, &TrpoConfig::default(), 0),
            best: None,
            solved_streak: 0,
            method: None,
            resumed_at: vec![22],
        };
        c.note_resumption(1000);
        assert_eq!(c.resumed_at, vec![22, 195]);
        c.note_resumption(195);
        assert_eq!(
            c.resumed_at,
            vec![22, 195],
            "finishing at the checkpoint trains nothing"
        );
        // Checkpoints written before the field existed read as never resumed.
        let mut old = serde_json::to_value(&c).unwrap();
        old.as_object_mut().unwrap().remove("resumed_at");
        let read: Checkpoint = serde_json::from_value(old).unwrap();
        assert!(read.resumed_at.is_empty());
    }
}

/// Property tests of [`read_checkpoint`]: arbitrary bytes, and mutations of a valid checkpoint,
/// give an error naming the file or a checkpoint that the training loop can use. Cases:
/// `PROPTEST_CASES` (see `crates/imitation/tests/common/mutations.rs`).
#[cfg(test)]
mod proptests {
    use std::path::PathBuf;
    use std::sync::OnceLock;

    use envs::Env;
    use faer::Mat;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use trpo::TrpoConfig;

    use super::*;
    use crate::mutations::*;
    use crate::train::snapshot_of;

    /// The value function's parts as `trpo::ValueFunction` serialises them; its fields are
    /// private to trpo, so the checkpoint's JSON is read a second time into this to use them
    /// as training does.
    #[derive(Deserialize)]
    struct ValueParts {
        net: nn::Mlp,
        optimizer: nn::Adam,
    }

    fn spec() -> EnvSpec {
        envs::make("cartpole").unwrap().spec().clone()
    }

    /// A small cart-pole checkpoint (narrow networks keep each case fast), as written.
    fn valid_bytes() -> &'static [u8] {
        static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
        BYTES.get_or_init(|| {
            let config = TrpoConfig {
                policy_hidden: vec![4],
                value: trpo::ValueConfig {
                    hidden: vec![3],
                    ..trpo::ValueConfig::default()
                },
                ..TrpoConfig::default()
            };
            let mut agent = Agent::new(4, 1, &config, 0);
            // Statistics and optimiser state as after some training.
            let obs = Mat::from_fn(8, 4, |i, j| ((i * 4 + j) as f32 * 0.3).sin());
            agent.obs_normalizer.update(obs.as_ref());
            let targets: Vec<f32> = (0..8).map(|i| i as f32 - 2.0).collect();
            agent
                .value
                .fit(obs.as_ref(), &targets, &mut nn::Rng::seed_from_u64(0));
            let c = super::tests::checkpoint_of(agent, Some("DAgger".into()), vec![2]);
            serde_json::to_vec(&c).unwrap()
        })
    }

    fn path(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "experts-checkpoint-proptest-{}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    /// Uses a loaded checkpoint as training does: acts, predicts values, takes an optimiser
    /// step; every stored number must be finite and every shape must fit.
    fn check(c: &Checkpoint) {
        let spec = spec();
        assert!(c.wall_seconds >= 0.0 && c.solved_streak <= c.iteration);
        let snapshots =
            std::iter::once(snapshot_of(&c.agent)).chain(c.best.iter().map(|b| b.2.clone()));
        for s in snapshots {
            assert_eq!((s.policy.obs_dim(), s.policy.act_dim()), (4, 1));
            assert!(s.policy.params().iter().all(|x| x.is_finite()));
            let mut x = Mat::from_fn(2, 4, |i, j| [0.0, 1e30, -3.5, 7.0][(i + j) % 4]);
            s.obs_normalizer.normalize(x.as_mut());
            assert!((0..2).all(|i| (0..4).all(|j| x[(i, j)].is_finite())));
            let mu = s.policy.mean_action(x.as_ref());
            assert_eq!((mu.nrows(), mu.ncols()), (2, spec.act_dim));
            let values = c.agent.value.predict(x.as_ref());
            assert_eq!(values.len(), 2);
        }
        let value = serde_json::to_value(&c.agent.value).unwrap();
        let ValueParts {
            mut net,
            mut optimizer,
            ..
        } = serde_json::from_value(value.clone()).unwrap();
        let grads = vec![0.5f32; net.num_params()];
        optimizer.step(net.params_mut(), &grads);
        // With every number of the value network and its optimiser state 0 or between 1e-10
        // and 1e10 in magnitude, one Adam step cannot overflow f32, so a non-finite weight
        // after it is a defect; with extremes such as lr = 1e38 it is the arithmetic the file
        // asks for, which the loader does not refuse (docs/testing.md).
        if moderate(&value["net"], &[]) && moderate(&value["optimizer"], &[]) {
            assert!(net.params_slice().iter().all(|p| p.is_finite()));
        }
    }

    fn read(path: &Path, bytes: &[u8]) {
        std::fs::write(path, bytes).unwrap();
        match read_checkpoint(path, &spec()) {
            Ok(Some(c)) => check(&c),
            Ok(None) => panic!("an existing file read as no checkpoint"),
            Err(e) => {
                let msg = format!("{e:#}");
                assert!(msg.contains(&path.display().to_string()), "{msg}");
            }
        }
    }

    #[test]
    fn the_valid_checkpoint_reads_back_and_is_usable() {
        let p = path("valid.json");
        std::fs::write(&p, valid_bytes()).unwrap();
        let c = read_checkpoint(&p, &spec()).unwrap().unwrap();
        assert_eq!(serde_json::to_vec(&c).unwrap(), valid_bytes());
        // Else `check` would never assert the weights finite after the step.
        let value = serde_json::to_value(&c.agent.value).unwrap();
        assert!(moderate(&value["net"], &[]) && moderate(&value["optimizer"], &[]));
        check(&c);
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn arbitrary_bytes_are_no_checkpoint(
            bytes in proptest::collection::vec(any::<u8>(), 0..1024),
        ) {
            read(&path("arbitrary.json"), &bytes);
        }

        /// Bytes damaged, numbers swapped for hostile ones (huge, negative, out of range, not
        /// numbers), arrays (weights, moments, statistics) lengthened or shortened.
        #[test]
        fn damaged_checkpoints_are_refused_or_usable(mutations in json_file_mutations()) {
            read(&path("damaged.json"), &apply_all(valid_bytes(), &mutations));
        }
    }
}
