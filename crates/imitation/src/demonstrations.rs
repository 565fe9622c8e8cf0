//! Expert demonstrations: whole trajectories of (observation, action, reward), stored as a
//! numpy-readable `.npz`.
//!
//! File layout (`np.load("demos.npz")`):
//!
//! | array | shape | type | meaning |
//! |---|---|---|---|
//! | `obs` | (N, obs_dim) | float32 | observation before each action (at most [`VALUE_LIMIT`] in magnitude) |
//! | `acts` | (N, act_dim) | float32 | the expert's action, in the task's `[-1, 1]` units, as sampled (before the task clips it; at most [`ACTION_LIMIT`] in magnitude) |
//! | `rews` | (N,) | float32 | the true reward of each step (at most [`VALUE_LIMIT`] in magnitude) |
//! | `episode_starts` | (E,) | int64 | index of each episode's first step |
//! | `episode_terminated` | (E,) | bool | the episode ended inside the MDP (not by the time limit) |
//!
//! Episode `e` is rows `episode_starts[e] .. episode_starts[e + 1]` (or `N` for the last).

use std::path::{Path, PathBuf};

use envs_core::EnvSpec;
use rand::Rng;
use rand::seq::SliceRandom;

use crate::npz::{Array, ArrayData, read_npz, write_npz};

/// Largest action magnitude a demonstrations file may hold: ten times the action space's bound.
///
/// Actions are stored in the task's `[-1, 1]` units as the expert sampled them, before the task
/// clips them, so a Gaussian expert's actions step outside `[-1, 1]` (by a few of its standard
/// deviations at most). An action beyond ten times the bound is no sample of a policy acting in
/// that space: the file holds other units (e.g. the task's own, before scaling), or is corrupt.
pub const ACTION_LIMIT: f32 = 10.0;

/// Largest observation or reward magnitude a demonstrations file may hold: 25,000 times the
/// largest any expert here records (39, a Humanoid observation). A value of 1e30 is no
/// observation of any task: the file holds other units, or is corrupt. Loaded, it would make
/// the normalisers' standard deviation some 1e28, so that every other observation normalises
/// to zero and the learners see nothing; and a reward of that size swamps any return.
pub const VALUE_LIMIT: f32 = 1e6;

/// Why demonstrations could not be read, written or used.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The file is not a valid demonstrations archive.
    #[error("{path}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the array.
        reason: String,
    },
    /// The demonstrations do not fit the task they are used for.
    #[error(
        "{path}: {reason}; re-create them with `cargo run --release -p compare -- expert --task {task}`"
    )]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// The task they were loaded for.
        task: String,
        /// What does not match.
        reason: String,
    },
    /// A request the demonstrations cannot satisfy (e.g. more trajectories than stored).
    #[error("{0}")]
    Request(String),
}

/// Whole expert trajectories, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Demonstrations {
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub act_dim: usize,
    /// `len() x obs_dim` observations.
    pub obs: Vec<f32>,
    /// `len() x act_dim` actions.
    pub acts: Vec<f32>,
    /// True rewards, one per step.
    pub rews: Vec<f32>,
    /// First step of each episode, increasing, starting at 0.
    pub episode_starts: Vec<usize>,
    /// Whether each episode ended by termination (rather than by the time limit).
    pub episode_terminated: Vec<bool>,
}

/// State-action pairs without episode structure: what a discriminator or BC trains on.
#[derive(Clone, Debug, PartialEq)]
pub struct Pairs {
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub act_dim: usize,
    /// `len() x obs_dim`.
    pub obs: Vec<f32>,
    /// `len() x act_dim`.
    pub acts: Vec<f32>,
}

impl Pairs {
    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.obs.len() / self.obs_dim.max(1)
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends row `i` of `from`.
    pub fn push_row(&mut self, from: &Pairs, i: usize) {
        self.obs
            .extend_from_slice(&from.obs[i * from.obs_dim..(i + 1) * from.obs_dim]);
        self.acts
            .extend_from_slice(&from.acts[i * from.act_dim..(i + 1) * from.act_dim]);
    }

    fn empty_like(&self) -> Pairs {
        Pairs {
            obs_dim: self.obs_dim,
            act_dim: self.act_dim,
            obs: Vec::new(),
            acts: Vec::new(),
        }
    }

    /// Shuffles the pairs with `rng` and splits them into a training share of
    /// `train_fraction` and the rest (BC's 70/30 split).
    pub fn split(&self, train_fraction: f64, rng: &mut impl Rng) -> (Pairs, Pairs) {
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.shuffle(rng);
        let cut = ((self.len() as f64) * train_fraction).round() as usize;
        let (mut train, mut valid) = (self.empty_like(), self.empty_like());
        for (k, &i) in order.iter().enumerate() {
            if k < cut {
                train.push_row(self, i)
            } else {
                valid.push_row(self, i)
            }
        }
        (train, valid)
    }
}

impl Demonstrations {
    /// No episodes yet, for the given widths.
    pub fn empty(obs_dim: usize, act_dim: usize) -> Self {
        Self {
            obs_dim,
            act_dim,
            obs: Vec::new(),
            acts: Vec::new(),
            rews: Vec::new(),
            episode_starts: Vec::new(),
            episode_terminated: Vec::new(),
        }
    }

    /// Number of steps over all episodes.
    pub fn len(&self) -> usize {
        self.rews.len()
    }

    /// Whether there are no steps.
    pub fn is_empty(&self) -> bool {
        self.rews.is_empty()
    }

    /// Number of episodes.
    pub fn num_episodes(&self) -> usize {
        self.episode_starts.len()
    }

    /// Row range of episode `e`.
    pub fn episode(&self, e: usize) -> std::ops::Range<usize> {
        let end = self
            .episode_starts
            .get(e + 1)
            .copied()
            .unwrap_or(self.len());
        self.episode_starts[e]..end
    }

    /// Whether most episodes end by termination rather than the time limit: then ending the
    /// episode is what the expert does (mountain car's flag), and a learned reward must not pay
    /// the policy for staying alive. Adversarial learners pick their reward's sign from this.
    pub fn mostly_terminated(&self) -> bool {
        2 * self.episode_terminated.iter().filter(|&&t| t).count() > self.num_episodes()
    }

    /// Undiscounted return of every episode, in f64.
    pub fn episode_returns(&self) -> Vec<f64> {
        (0..self.num_episodes())
            .map(|e| {
                self.rews[self.episode(e)]
                    .iter()
                    .map(|&r| f64::from(r))
                    .sum()
            })
            .collect()
    }

    /// The first `n` episodes (the paper's protocol varies n: 1, 4, 7, 10 on basic tasks).
    ///
    /// # Errors
    /// [`DemoError::Request`] if fewer than `n` (or zero) episodes are asked for or stored.
    pub fn first_episodes(&self, n: usize) -> Result<Demonstrations, DemoError> {
        if n == 0 || n > self.num_episodes() {
            return Err(DemoError::Request(format!(
                "asked for {n} expert trajectories, the demonstrations hold {} (choose 1..={})",
                self.num_episodes(),
                self.num_episodes()
            )));
        }
        let end = self.episode(n - 1).end;
        Ok(Demonstrations {
            obs_dim: self.obs_dim,
            act_dim: self.act_dim,
            obs: self.obs[..end * self.obs_dim].to_vec(),
            acts: self.acts[..end * self.act_dim].to_vec(),
            rews: self.rews[..end].to_vec(),
            episode_starts: self.episode_starts[..n].to_vec(),
            episode_terminated: self.episode_terminated[..n].to_vec(),
        })
    }

    /// Every step as a state-action pair.
    pub fn pairs(&self) -> Pairs {
        Pairs {
            obs_dim: self.obs_dim,
            act_dim: self.act_dim,
            obs: self.obs.clone(),
            acts: self.acts.clone(),
        }
    }

    /// Every `k`-th step of each episode, starting at a random offset in `0..k` per episode
    /// (GAIL's protocol: consecutive expert steps are nearly duplicates, and a discriminator fed
    /// all of them overfits; GAIL's code thinned by 20 on MuJoCo tasks).
    ///
    /// # Panics
    /// If `k` is zero.
    /// A step of 1 keeps every pair and draws nothing (so BC's `subsample = 1` is BC as it was
    /// before the protocol subsampled its data).
    pub fn thinned_pairs(&self, k: usize, rng: &mut impl Rng) -> Pairs {
        assert!(k > 0, "thinning step must be at least 1");
        let all = self.pairs();
        if k == 1 {
            return all;
        }
        let mut out = all.empty_like();
        for e in 0..self.num_episodes() {
            let range = self.episode(e);
            let offset = rng.random_range(0..k.min(range.len()).max(1));
            for i in range.skip(offset).step_by(k) {
                out.push_row(&all, i);
            }
        }
        out
    }

    /// Writes the archive atomically (to `path.tmp`, then renamed), so a killed run never leaves
    /// a half-written file under the real name.
    ///
    /// # Errors
    /// [`DemoError::Io`] naming the file.
    pub fn save(&self, path: &Path) -> Result<(), DemoError> {
        let n = self.len();
        let arr = |shape: Vec<usize>, data| Array { shape, data };
        let obs = arr(vec![n, self.obs_dim], ArrayData::F32(self.obs.clone()));
        let acts = arr(vec![n, self.act_dim], ArrayData::F32(self.acts.clone()));
        let rews = arr(vec![n], ArrayData::F32(self.rews.clone()));
        let starts = arr(
            vec![self.num_episodes()],
            ArrayData::I64(self.episode_starts.iter().map(|&s| s as i64).collect()),
        );
        let terminated = arr(
            vec![self.num_episodes()],
            ArrayData::Bool(self.episode_terminated.clone()),
        );
        let bytes = write_npz(&[
            ("obs", &obs),
            ("acts", &acts),
            ("rews", &rews),
            ("episode_starts", &starts),
            ("episode_terminated", &terminated),
        ]);
        crate::write_atomically(path, &bytes).map_err(|source| DemoError::Io {
            path: path.to_owned(),
            source,
        })
    }

    /// Reads an archive written by [`Demonstrations::save`] (or by `np.savez` with the same
    /// arrays) and checks it against `spec`.
    ///
    /// # Errors
    /// [`DemoError::Io`] if unreadable; [`DemoError::Format`] if an array is missing, of the
    /// wrong type or inconsistent, holds a non-finite value, an observation or reward beyond
    /// [`VALUE_LIMIT`] or an action beyond [`ACTION_LIMIT`] (the message names the array, row
    /// and column);
    /// [`DemoError::Mismatch`] if its dimensions are not the task's.
    pub fn load(path: &Path, spec: &EnvSpec) -> Result<Demonstrations, DemoError> {
        let bytes = std::fs::read(path).map_err(|source| DemoError::Io {
            path: path.to_owned(),
            source,
        })?;
        let format = |reason: String| DemoError::Format {
            path: path.to_owned(),
            reason,
        };
        let mut arrays = read_npz(&bytes).map_err(format)?;
        let mut take = |name: &str| {
            arrays
                .remove(name)
                .ok_or_else(|| format(format!("has no `{name}` array (expected obs, acts, rews, episode_starts, episode_terminated)")))
        };
        let (obs, acts, rews, starts, terminated) = (
            take("obs")?,
            take("acts")?,
            take("rews")?,
            take("episode_starts")?,
            take("episode_terminated")?,
        );
        let wrong_type = |name: &str, want: &str, got: &ArrayData| {
            format(format!("`{name}` is {}, expected {want}", got.type_name()))
        };
        let f32s = |name: &str, a: Array| match a.data {
            ArrayData::F32(v) => Ok((a.shape, v)),
            other => Err(wrong_type(name, "float32", &other)),
        };
        let (obs_shape, obs) = f32s("obs", obs)?;
        let (acts_shape, acts) = f32s("acts", acts)?;
        let (rews_shape, rews) = f32s("rews", rews)?;
        let episode_starts: Vec<usize> = match starts.data {
            ArrayData::I64(v) => v
                .iter()
                .enumerate()
                .map(|(e, &s)| {
                    usize::try_from(s).map_err(|_| {
                        format(format!("`episode_starts`[{e}] is {s}, a negative row"))
                    })
                })
                .collect::<Result<_, _>>()?,
            other => return Err(wrong_type("episode_starts", "int64", &other)),
        };
        let episode_terminated = match terminated.data {
            ArrayData::Bool(v) => v,
            other => return Err(wrong_type("episode_terminated", "bool", &other)),
        };

        let n = rews.len();
        if rews_shape.len() != 1 || obs_shape.len() != 2 || acts_shape.len() != 2 {
            return Err(format(format!(
                "expected obs (N, obs_dim), acts (N, act_dim), rews (N,); found obs {obs_shape:?}, acts {acts_shape:?}, rews {rews_shape:?}"
            )));
        }
        if obs_shape[0] != n || acts_shape[0] != n {
            return Err(format(format!(
                "obs has {} rows, acts {}, rews {}: they must agree",
                obs_shape[0], acts_shape[0], n
            )));
        }
        let mismatch = |reason: String| DemoError::Mismatch {
            path: path.to_owned(),
            task: spec.name.to_owned(),
            reason,
        };
        if obs_shape[1] != spec.obs_dim {
            return Err(mismatch(format!(
                "`obs` has {} columns but task `{}` observes {}",
                obs_shape[1], spec.name, spec.obs_dim
            )));
        }
        if acts_shape[1] != spec.act_dim {
            return Err(mismatch(format!(
                "`acts` has {} columns but task `{}` acts in {}",
                acts_shape[1], spec.name, spec.act_dim
            )));
        }
        let increasing = episode_starts.windows(2).all(|w| w[0] < w[1]);
        if episode_starts.first() != Some(&0)
            || !increasing
            || episode_starts.last().is_some_and(|&s| s >= n)
        {
            return Err(format(format!(
                "`episode_starts` must start at 0 and increase strictly below {n} (the number of steps)"
            )));
        }
        if episode_terminated.len() != episode_starts.len() {
            return Err(format(format!(
                "`episode_terminated` has {} entries for {} episodes",
                episode_terminated.len(),
                episode_starts.len()
            )));
        }
        for (name, values, width) in [
            ("obs", &obs, Some(spec.obs_dim)),
            ("acts", &acts, Some(spec.act_dim)),
            ("rews", &rews, None),
        ] {
            if let Some(i) = values.iter().position(|x| !x.is_finite()) {
                return Err(format(format!(
                    "{} is {}: demonstrations must be finite",
                    element(name, i, width),
                    values[i]
                )));
            }
        }
        for (name, values, width) in [("obs", &obs, Some(spec.obs_dim)), ("rews", &rews, None)] {
            if let Some(i) = values.iter().position(|x| x.abs() > VALUE_LIMIT) {
                return Err(format(format!(
                    "{} is {:e}, beyond ±{VALUE_LIMIT:e} (VALUE_LIMIT, far beyond any task's \
                     observations and rewards): the file holds other units, or is corrupt",
                    element(name, i, width),
                    values[i]
                )));
            }
        }
        if let Some(i) = acts.iter().position(|a| a.abs() > ACTION_LIMIT) {
            return Err(format(format!(
                "{} is {}, beyond ±{ACTION_LIMIT} (ten times the action space's bound of 1): \
                 actions must be in the task's [-1, 1] units",
                element("acts", i, Some(spec.act_dim)),
                acts[i]
            )));
        }
        Ok(Demonstrations {
            obs_dim: spec.obs_dim,
            act_dim: spec.act_dim,
            obs,
            acts,
            rews,
            episode_starts,
            episode_terminated,
        })
    }
}

/// Names element `i` of a row-major array, of `columns` columns or one-dimensional (`None`).
fn element(name: &str, i: usize, columns: Option<usize>) -> String {
    match columns {
        Some(width) => format!("`{name}` row {}, column {}", i / width, i % width),
        None => format!("`{name}` row {i}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use envs_core::TaskFamily;
    use rand::SeedableRng;

    fn spec() -> EnvSpec {
        EnvSpec {
            name: "toy",
            family: TaskFamily::Basic,
            obs_dim: 2,
            act_dim: 1,
            action_scale: vec![1.0],
            horizon: 10,
            control_dt: 0.1,
        }
    }

    /// Three episodes of lengths 4, 3, 5; step i has obs (i, -i), act i/10, reward 1.
    fn demos() -> Demonstrations {
        let n = 12;
        Demonstrations {
            obs_dim: 2,
            act_dim: 1,
            obs: (0..n).flat_map(|i| [i as f32, -(i as f32)]).collect(),
            acts: (0..n).map(|i| i as f32 / 10.0).collect(),
            rews: vec![1.0; n],
            episode_starts: vec![0, 4, 7],
            episode_terminated: vec![false, true, false],
        }
    }

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("ebgail-demos-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    /// Archives written by numpy itself load, so users can hand-make or edit demonstrations.
    /// `tests/data/numpy_savez.npz` was written by numpy 2 with:
    /// `np.savez(f, obs=np.ones((3, 2), np.float32), acts=np.zeros((3, 1), np.float32),
    ///  rews=np.ones(3, np.float32), episode_starts=np.array([0, 2]),
    ///  episode_terminated=np.array([True, False]))`
    #[test]
    fn an_archive_written_by_numpy_savez_loads() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/numpy_savez.npz");
        let d = Demonstrations::load(&path, &spec()).unwrap();
        assert_eq!(d.obs, vec![1.0; 6]);
        assert_eq!(d.acts, vec![0.0; 3]);
        assert_eq!(d.episode_starts, vec![0, 2]);
        assert_eq!(d.episode_terminated, vec![true, false]);
        assert_eq!(d.episode_returns(), vec![2.0, 1.0]);
    }

    #[test]
    fn save_and_load_round_trip() {
        let path = temp("round.npz");
        demos().save(&path).unwrap();
        let back = Demonstrations::load(&path, &spec()).unwrap();
        assert_eq!(back, demos());
        assert_eq!(back.episode_returns(), vec![4.0, 3.0, 5.0]);
        assert!(!path.with_extension("npz.tmp").exists());
    }

    #[test]
    fn a_mismatched_task_is_named_with_the_fix() {
        let path = temp("mismatch.npz");
        demos().save(&path).unwrap();
        let other = EnvSpec {
            obs_dim: 3,
            ..spec()
        };
        let e = Demonstrations::load(&path, &other).unwrap_err().to_string();
        assert!(e.contains("mismatch.npz"), "{e}");
        assert!(
            e.contains("`obs` has 2 columns but task `toy` observes 3"),
            "{e}"
        );
        assert!(e.contains("compare -- expert --task toy"), "{e}");
    }

    #[test]
    fn missing_and_truncated_files_name_the_file() {
        let e = Demonstrations::load(&temp("nope.npz"), &spec())
            .unwrap_err()
            .to_string();
        assert!(e.contains("nope.npz"), "{e}");
        let path = temp("cut.npz");
        demos().save(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 40]).unwrap();
        let e = Demonstrations::load(&path, &spec())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cut.npz") && (e.contains("truncated") || e.contains("zip")),
            "{e}"
        );
    }

    /// Saves `d` under `name` and returns the loader's error message.
    fn load_error(name: &str, d: &Demonstrations) -> String {
        let path = temp(name);
        d.save(&path).unwrap();
        Demonstrations::load(&path, &spec())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_non_finite_value_is_named_by_file_array_row_and_column() {
        let mut d = demos();
        d.obs[2 * 5 + 1] = f32::NAN;
        let e = load_error("nan-obs.npz", &d);
        assert!(e.contains("nan-obs.npz"), "{e}");
        assert!(e.contains("`obs` row 5, column 1 is NaN"), "{e}");
        let mut d = demos();
        d.acts[7] = f32::NEG_INFINITY;
        let e = load_error("inf-acts.npz", &d);
        assert!(e.contains("`acts` row 7, column 0 is -inf"), "{e}");
        let mut d = demos();
        d.rews[11] = f32::INFINITY;
        let e = load_error("inf-rews.npz", &d);
        assert!(e.contains("`rews` row 11 is inf"), "{e}");
    }

    #[test]
    fn observations_and_rewards_of_an_absurd_magnitude_are_refused() {
        let mut d = demos();
        d.obs[2 * 5 + 1] = 1e30;
        let e = load_error("huge-obs.npz", &d);
        assert!(
            e.contains("huge-obs.npz")
                && e.contains("`obs` row 5, column 1 is 1e30, beyond ±1e6 (VALUE_LIMIT"),
            "{e}"
        );
        let mut d = demos();
        d.rews[3] = -2e6;
        let e = load_error("huge-rews.npz", &d);
        assert!(e.contains("`rews` row 3 is -2e6, beyond ±1e6"), "{e}");
        // At the limit, a file loads.
        let mut d = demos();
        d.obs[0] = VALUE_LIMIT;
        d.rews[0] = -VALUE_LIMIT;
        let path = temp("at-the-limit.npz");
        d.save(&path).unwrap();
        assert_eq!(Demonstrations::load(&path, &spec()).unwrap(), d);
    }

    #[test]
    fn actions_far_outside_the_action_space_are_refused() {
        // A Gaussian expert's samples step slightly outside [-1, 1] (the task clips them);
        // those load.
        let mut d = demos();
        d.acts[3] = -4.0;
        d.acts[4] = ACTION_LIMIT;
        let path = temp("slightly-outside.npz");
        d.save(&path).unwrap();
        assert_eq!(Demonstrations::load(&path, &spec()).unwrap(), d);
        // Ten times the bound is no sample of a policy acting in [-1, 1].
        let mut d = demos();
        d.acts[6] = 10.5;
        let e = load_error("far-outside.npz", &d);
        assert!(e.contains("far-outside.npz"), "{e}");
        assert!(
            e.contains("`acts` row 6, column 0 is 10.5") && e.contains("beyond ±10"),
            "{e}"
        );
    }

    #[test]
    fn a_negative_episode_start_is_refused() {
        // It used to be read as 0, silently merging or moving episodes.
        let path = temp("negative-start.npz");
        demos().save(&path).unwrap();
        let mut arrays = read_npz(&std::fs::read(&path).unwrap()).unwrap();
        arrays.get_mut("episode_starts").unwrap().data = ArrayData::I64(vec![-4, 4, 7]);
        let order = [
            "obs",
            "acts",
            "rews",
            "episode_starts",
            "episode_terminated",
        ];
        let named: Vec<(&str, &Array)> = order.iter().map(|&n| (n, &arrays[n])).collect();
        std::fs::write(&path, write_npz(&named)).unwrap();
        let e = Demonstrations::load(&path, &spec())
            .unwrap_err()
            .to_string();
        assert!(e.contains("negative-start.npz"), "{e}");
        assert!(e.contains("`episode_starts`[0] is -4"), "{e}");
    }

    #[test]
    fn first_episodes_and_thinning_follow_the_protocol() {
        let d = demos();
        let two = d.first_episodes(2).unwrap();
        assert_eq!((two.len(), two.num_episodes()), (7, 2));
        assert!(
            d.first_episodes(4)
                .unwrap_err()
                .to_string()
                .contains("hold 3")
        );
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let thin = d.thinned_pairs(2, &mut rng);
        // Episodes of 4, 3, 5 steps keep 2, 1 or 2, and 2 or 3 steps.
        assert!((5..=7).contains(&thin.len()), "{}", thin.len());
        // Kept steps within an episode are 2 apart.
        let firsts: Vec<f32> = thin.obs.chunks(2).map(|r| r[0]).collect();
        assert!(firsts.windows(2).all(|w| w[1] > w[0]));
        let (train, valid) = d.pairs().split(0.7, &mut rng);
        assert_eq!((train.len(), valid.len()), (8, 4));
    }
}
