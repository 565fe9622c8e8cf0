use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{Env, EnvError, EnvSpec, Step, derive_seed};

/// `num_envs` copies of one task stepped together, with automatic reset.
///
/// Copy `i` starts its `k`-th episode with seed `derive_seed(derive_seed(master, i), k)`, so every
/// trajectory is a function of the master seed alone: stepping on 1 or 16 threads, in any order,
/// gives bitwise the same numbers. Work is spread over the current rayon pool (install a pool of
/// the size you want with `rayon::ThreadPool::install`); each thread takes a contiguous block of
/// copies, because one step of a basic task (a few microseconds) is too short to schedule alone,
/// and when a whole vectorised step is too short to be worth waking threads for (cart-pole's
/// ten copies), it runs on the calling thread.
pub struct VecEnv<E> {
    slots: Vec<Slot<E>>,
    spec: EnvSpec,
    obs: Vec<f32>,
    out: VecStep,
    /// Steps taken so far.
    calls: u64,
    /// Whether the last timed step was worth spreading over the pool.
    parallel: bool,
    /// Whether steps may use the rayon pool at all (see [`VecEnv::on_calling_thread`]).
    may_spread: bool,
    autoreset: Autoreset,
    /// Whether each copy keeps the actions of its current episode, so that [`VecEnv::state`]
    /// can save the copies (see [`VecEnv::resumable`]).
    resumable: bool,
}

/// When a copy whose episode ended starts its next one: the two modes of Gymnasium 1.x's
/// vector environments that need no call from the user (its third, "disabled", leaves resets
/// to the caller). The trajectories are the same in both; only when the first observation of
/// the next episode is reported differs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Autoreset {
    /// Reset within the step that ended the episode: the observation returned is the next
    /// episode's first, the last one of the ended episode is in [`VecStep::final_obs`]. What
    /// the learners use.
    #[default]
    SameStep,
    /// The step that ends an episode returns its last observation; the copy's next step
    /// ignores its action and only resets, returning the first observation with reward 0 and
    /// no end flag (Gymnasium's default mode).
    NextStep,
}

struct Slot<E> {
    env: E,
    seed_stream: u64,
    episodes: u64,
    episode_return: f64,
    episode_len: usize,
    /// Return and length of the episode that ended last, kept for [`EpisodeSummary`].
    last_return: f64,
    last_len: usize,
    /// Next-step autoreset: the episode ended in the last step and the next step resets it.
    reset_pending: bool,
    /// The actions of the current episode, in order, when the batch is resumable.
    actions: Vec<f32>,
}

/// Everything a [`VecEnv`] built with [`VecEnv::resumable`] needs to continue in another
/// process, from [`VecEnv::state`].
///
/// A copy is saved as the number of its episode and the actions taken in it, not as its
/// physics state: every task is a deterministic function of its reset seed and the actions
/// since, so replaying them rebuilds the copy bit for bit, the physics engine's caches
/// included, which no serialisation of a rapier world restores exactly. It costs one
/// episode's worth of steps per copy at most, once.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VecEnvState {
    /// Vectorised steps taken so far.
    pub calls: u64,
    /// Each copy, in order.
    pub copies: Vec<CopyState>,
}

/// One copy of a [`VecEnvState`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CopyState {
    /// Episodes started so far, the current one included.
    pub episodes: u64,
    /// The current episode's actions as they were passed in (before clipping), row after row.
    pub actions: Vec<f32>,
    /// Return of the episode that ended last.
    pub last_return: f64,
    /// Length of the episode that ended last.
    pub last_len: usize,
    /// The current episode ended in the last step and the next step resets it (next-step
    /// autoreset only).
    pub reset_pending: bool,
}

/// What one vectorised step produced, for every copy (index `i` is copy `i`).
#[derive(Clone, Debug, Default)]
pub struct VecStep {
    /// Rewards of the transitions just taken.
    pub rewards: Vec<f32>,
    /// Per-copy step flags (`terminated`, `truncated`, `diverged`).
    pub steps: Vec<Step>,
    /// For a copy whose episode just ended, the observation it ended in (row `i`, `obs_dim`
    /// values), which is what a truncated episode bootstraps from; the observation returned by
    /// [`VecEnv::observations`] is already the first of the next episode. Rows of copies that did
    /// not finish hold stale values.
    pub final_obs: Vec<f32>,
    /// Episodes that ended in this step, in copy order.
    pub finished: Vec<EpisodeSummary>,
}

/// The return and length of one finished episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeSummary {
    /// Which copy it ran in.
    pub env_index: usize,
    /// Undiscounted sum of rewards, accumulated in f64.
    pub episode_return: f64,
    /// Number of control steps.
    pub length: usize,
    /// It ended in a physics blow-up.
    pub diverged: bool,
}

impl<E: Env> VecEnv<E> {
    /// Builds `num_envs` copies with `make` and resets them all from `master_seed`.
    ///
    /// # Panics
    /// If `num_envs` is zero.
    pub fn new(num_envs: usize, master_seed: u64, make: impl FnMut() -> E) -> Self {
        Self::copies(0..num_envs, master_seed, make)
    }

    /// Builds copies `indices` (a contiguous part) of the batch that [`VecEnv::new`] would
    /// build from `master_seed`: copy `i` here is bitwise copy `i` there, so a batch split into
    /// parts stepped on separate threads gives the numbers of the whole. Index `j` of this
    /// `VecEnv` is copy `indices.start + j`.
    ///
    /// # Panics
    /// If `indices` is empty.
    pub fn copies(
        indices: std::ops::Range<usize>,
        master_seed: u64,
        mut make: impl FnMut() -> E,
    ) -> Self {
        assert!(!indices.is_empty(), "VecEnv needs at least one environment");
        let num_envs = indices.len();
        let slots: Vec<Slot<E>> = indices
            .map(|i| Slot {
                env: make(),
                seed_stream: derive_seed(master_seed, i as u64),
                episodes: 0,
                episode_return: 0.0,
                episode_len: 0,
                last_return: 0.0,
                last_len: 0,
                reset_pending: false,
                actions: Vec::new(),
            })
            .collect();
        let spec = slots[0].env.spec().clone();
        let mut this = Self {
            obs: vec![0.0; num_envs * spec.obs_dim],
            out: VecStep {
                rewards: vec![0.0; num_envs],
                steps: vec![Step::default(); num_envs],
                final_obs: vec![0.0; num_envs * spec.obs_dim],
                finished: Vec::new(),
            },
            slots,
            spec,
            calls: 0,
            parallel: false,
            may_spread: true,
            autoreset: Autoreset::SameStep,
            resumable: false,
        };
        let obs_dim = this.spec.obs_dim;
        for (slot, obs) in this.slots.iter_mut().zip(this.obs.chunks_mut(obs_dim)) {
            slot.start_episode(obs);
        }
        this
    }

    /// The same copies with another [`Autoreset`] mode (build it so, before the first step).
    pub fn with_autoreset(mut self, autoreset: Autoreset) -> Self {
        self.autoreset = autoreset;
        self
    }

    /// The same copies, always stepped on the calling thread, never spread over the rayon
    /// pool: for a caller that runs several parts of a batch on threads of its own (the
    /// Python binding), where a part spreading over the pool as well would oversubscribe
    /// the cores.
    pub fn on_calling_thread(mut self) -> Self {
        self.may_spread = false;
        self
    }

    /// The same copies, keeping each episode's actions so that [`VecEnv::state`] can save
    /// them: a learner whose runs are checkpointed builds its batch so. The log is as long as
    /// an episode at most (the horizon times the action length, per copy).
    pub fn resumable(mut self) -> Self {
        self.resumable = true;
        self
    }

    /// What another process needs to continue these copies exactly where they are
    /// ([`VecEnv::restore`]); None unless the batch was built [`VecEnv::resumable`].
    pub fn state(&self) -> Option<VecEnvState> {
        self.resumable.then(|| VecEnvState {
            calls: self.calls,
            copies: self
                .slots
                .iter()
                .map(|slot| CopyState {
                    episodes: slot.episodes,
                    actions: slot.actions.clone(),
                    last_return: slot.last_return,
                    last_len: slot.last_len,
                    reset_pending: slot.reset_pending,
                })
                .collect(),
        })
    }

    /// Puts every copy where `state` says, by resetting it with its current episode's seed and
    /// replaying that episode's actions: afterwards the copies step exactly as the batch that
    /// saved `state` does (their observations are its; [`VecEnv::last_step`] starts empty).
    ///
    /// # Errors
    /// [`EnvError::BadState`] if `state` has another number of copies, a copy with no episode
    /// or a partial action row, or a replay that ends its episode before the last action (or
    /// not at it, when a reset is pending): the state was saved from another task or build.
    /// An action the task refuses is that error. On error the copies are left mid-replay:
    /// build the batch anew.
    pub fn restore(&mut self, state: &VecEnvState) -> Result<(), EnvError> {
        let (task, obs_dim, act_dim) = (self.spec.name, self.spec.obs_dim, self.spec.act_dim);
        let bad = |reason: String| EnvError::BadState { task, reason };
        if state.copies.len() != self.slots.len() {
            return Err(bad(format!(
                "{} copies saved, {} built",
                state.copies.len(),
                self.slots.len()
            )));
        }
        for (i, (slot, copy)) in self.slots.iter_mut().zip(&state.copies).enumerate() {
            if copy.episodes == 0 {
                return Err(bad(format!("copy {i} has no episode")));
            }
            if !copy.actions.len().is_multiple_of(act_dim) {
                return Err(bad(format!(
                    "copy {i} has {} action values, not rows of {act_dim}",
                    copy.actions.len()
                )));
            }
            let obs = &mut self.obs[i * obs_dim..(i + 1) * obs_dim];
            slot.episodes = copy.episodes - 1;
            slot.start_episode(obs);
            let rows = copy.actions.len() / act_dim;
            for (t, action) in copy.actions.chunks(act_dim).enumerate() {
                let step = slot.env.step(action, obs)?;
                slot.episode_return += f64::from(step.reward);
                slot.episode_len += 1;
                let last = t + 1 == rows;
                if step.done() && !(last && copy.reset_pending) {
                    return Err(bad(format!(
                        "copy {i}'s episode ends at step {} of the {rows} saved",
                        t + 1
                    )));
                }
                if last && copy.reset_pending && !step.done() {
                    return Err(bad(format!(
                        "copy {i} waits for a reset, but its episode does not end"
                    )));
                }
            }
            if copy.reset_pending && rows == 0 {
                return Err(bad(format!("copy {i} waits for a reset after no step")));
            }
            slot.actions.clone_from(&copy.actions);
            slot.last_return = copy.last_return;
            slot.last_len = copy.last_len;
            slot.reset_pending = copy.reset_pending;
        }
        self.calls = state.calls;
        self.out = VecStep {
            rewards: vec![0.0; self.slots.len()],
            steps: vec![Step::default(); self.slots.len()],
            final_obs: vec![0.0; self.slots.len() * obs_dim],
            finished: Vec::new(),
        };
        Ok(())
    }

    /// The task's spec.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// Number of copies.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Current observations, row-major (`num_envs` rows of `obs_dim`).
    pub fn observations(&self) -> &[f32] {
        &self.obs
    }

    /// What the last [`VecEnv::step`] produced (all zeros before the first).
    pub fn last_step(&self) -> &VecStep {
        &self.out
    }

    /// Whether the copies are currently spread over the rayon pool (decided by timing, see
    /// [`VecEnv::step`]); for diagnostics.
    pub fn spreads_over_threads(&self) -> bool {
        self.parallel
    }

    /// The copies, e.g. to read a counter of the underlying wrapper.
    pub fn envs(&self) -> impl Iterator<Item = &E> {
        self.slots.iter().map(|s| &s.env)
    }

    /// Steps every copy with its row of `actions` (row-major, `num_envs` rows of `act_dim`),
    /// resetting the copies whose episode ended.
    ///
    /// # Errors
    /// A wrong-sized slice or a non-finite action is rejected before any copy moves, so the
    /// batch stays consistent.
    pub fn step(&mut self, actions: &[f32]) -> Result<&VecStep, EnvError> {
        let (n, act_dim, obs_dim) = (self.slots.len(), self.spec.act_dim, self.spec.obs_dim);
        if actions.len() != n * act_dim {
            return Err(EnvError::VecActionLength {
                task: self.spec.name,
                expected: n * act_dim,
                got: actions.len(),
                num_envs: n,
                act_dim,
            });
        }
        for row in actions.chunks(act_dim) {
            self.spec.validate_action(row)?;
        }

        let threads = if self.may_spread {
            rayon::current_num_threads().max(1)
        } else {
            1
        };
        // Every `RETIME_EVERY` steps, one step runs on this thread alone and is timed; the
        // copies are spread over the pool only when that step's work is worth waking threads
        // for. Which thread steps a copy never changes what it computes, so the choice is
        // free to depend on timing.
        let retime = threads > 1 && self.calls.is_multiple_of(RETIME_EVERY);
        if threads > 1 && self.parallel && !retime {
            let block = n.div_ceil(threads);
            let out = &mut self.out;
            let (spec, autoreset, resumable) = (&self.spec, self.autoreset, self.resumable);
            self.slots
                .par_chunks_mut(block)
                .zip(self.obs.par_chunks_mut(block * obs_dim))
                .zip(actions.par_chunks(block * act_dim))
                .zip(out.rewards.par_chunks_mut(block))
                .zip(out.steps.par_chunks_mut(block))
                .zip(out.final_obs.par_chunks_mut(block * obs_dim))
                .try_for_each(|(((((slots, obs), acts), rewards), steps), finals)| {
                    let rows = (rewards, steps, finals);
                    step_slots(slots, obs, acts, rows, spec, autoreset, resumable)
                })?;
        } else {
            let started = std::time::Instant::now();
            let out = &mut self.out;
            step_slots(
                &mut self.slots,
                &mut self.obs,
                actions,
                (&mut out.rewards, &mut out.steps, &mut out.final_obs),
                &self.spec,
                self.autoreset,
                self.resumable,
            )?;
            if retime {
                self.parallel = started.elapsed() >= MIN_PARALLEL_STEP;
            }
        }
        self.calls += 1;

        let out = &mut self.out;
        out.finished.clear();
        for (i, step) in out.steps.iter().enumerate() {
            if step.done() {
                let slot = &self.slots[i];
                out.finished.push(EpisodeSummary {
                    env_index: i,
                    episode_return: slot.last_return,
                    length: slot.last_len,
                    diverged: step.diverged,
                });
            }
        }
        Ok(&self.out)
    }
}

/// Work per vectorised step below which the copies run on one thread: waking a second one costs
/// more than it saves. Measured on cart-pole (ten copies, about 60 us of physics per step):
/// spread over two threads they made 95.6k steps/s, on one 151.5k.
const MIN_PARALLEL_STEP: std::time::Duration = std::time::Duration::from_micros(200);

/// Steps between two timings of a vectorised step.
const RETIME_EVERY: u64 = 1024;

/// Steps a contiguous block of copies with their rows of the batch's buffers (the output's
/// rewards, step flags and final observations), logging the actions when `resumable`.
fn step_slots<E: Env>(
    slots: &mut [Slot<E>],
    obs: &mut [f32],
    acts: &[f32],
    (rewards, steps, finals): (&mut [f32], &mut [Step], &mut [f32]),
    spec: &EnvSpec,
    autoreset: Autoreset,
    resumable: bool,
) -> Result<(), EnvError> {
    let (obs_dim, act_dim) = (spec.obs_dim, spec.act_dim);
    for (i, slot) in slots.iter_mut().enumerate() {
        let o = &mut obs[i * obs_dim..(i + 1) * obs_dim];
        if slot.reset_pending {
            slot.reset_pending = false;
            slot.start_episode(o);
            rewards[i] = 0.0;
            steps[i] = Step::default();
            continue;
        }
        let action = &acts[i * act_dim..(i + 1) * act_dim];
        let step = slot.env.step(action, o)?;
        if resumable {
            slot.actions.extend_from_slice(action);
        }
        slot.episode_return += f64::from(step.reward);
        slot.episode_len += 1;
        rewards[i] = step.reward;
        steps[i] = step;
        if step.done() {
            finals[i * obs_dim..(i + 1) * obs_dim].copy_from_slice(o);
            slot.end_episode();
            match autoreset {
                Autoreset::SameStep => slot.start_episode(o),
                Autoreset::NextStep => slot.reset_pending = true,
            }
        }
    }
    Ok(())
}

impl<E: Env> Slot<E> {
    fn end_episode(&mut self) {
        self.last_return = self.episode_return;
        self.last_len = self.episode_len;
    }

    fn start_episode(&mut self, obs: &mut [f32]) {
        self.env
            .reset(derive_seed(self.seed_stream, self.episodes), obs);
        self.episodes += 1;
        self.episode_return = 0.0;
        self.episode_len = 0;
        self.actions.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Checked, EnvRng, TaskFamily};
    use rand::{Rng, SeedableRng};

    /// A noisy random walk that terminates when it leaves [-1, 1]: random reset, so seeds matter.
    struct Walk {
        spec: EnvSpec,
        x: f32,
        rng: EnvRng,
        /// Busy time per step, to make a vectorised step worth spreading over threads.
        work: std::time::Duration,
    }

    impl Walk {
        fn new() -> Self {
            Self::busy(std::time::Duration::ZERO)
        }

        fn busy(work: std::time::Duration) -> Self {
            Self {
                spec: EnvSpec {
                    name: "walk",
                    family: TaskFamily::Basic,
                    obs_dim: 2,
                    act_dim: 1,
                    action_scale: vec![0.1],
                    horizon: 20,
                    control_dt: 1.0,
                },
                x: 0.0,
                rng: EnvRng::seed_from_u64(0),
                work,
            }
        }
    }

    impl Env for Walk {
        fn spec(&self) -> &EnvSpec {
            &self.spec
        }
        fn reset(&mut self, seed: u64, obs: &mut [f32]) {
            self.rng = EnvRng::seed_from_u64(seed);
            self.x = self.rng.random_range(-0.5..0.5);
            obs.copy_from_slice(&[self.x, 0.0]);
        }
        fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
            let started = std::time::Instant::now();
            while started.elapsed() < self.work {
                std::hint::spin_loop();
            }
            let noise: f32 = self.rng.random_range(-0.2..0.2);
            self.x += 0.1 * action[0] + noise;
            obs.copy_from_slice(&[self.x, noise]);
            Ok(Step {
                reward: -self.x.abs(),
                terminated: self.x.abs() > 1.0,
                ..Step::default()
            })
        }
    }

    fn run(threads: usize) -> (Vec<f32>, Vec<EpisodeSummary>) {
        run_with(threads, std::time::Duration::ZERO).0
    }

    /// The trace of 100 steps of 7 copies, and whether the last step was spread over the pool.
    fn run_with(
        threads: usize,
        work: std::time::Duration,
    ) -> ((Vec<f32>, Vec<EpisodeSummary>), bool) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut envs = VecEnv::new(7, 42, || Checked::new(Walk::busy(work)));
            let mut trace = envs.observations().to_vec();
            let mut finished = Vec::new();
            for t in 0..100 {
                let actions: Vec<f32> = (0..7).map(|i| ((i + t) % 3) as f32 - 1.0).collect();
                let out = envs.step(&actions).unwrap();
                trace.extend_from_slice(&out.rewards);
                trace.extend_from_slice(&out.final_obs);
                finished.extend_from_slice(&out.finished);
                trace.extend_from_slice(envs.observations());
            }
            ((trace, finished), envs.parallel)
        })
    }

    /// Copies worth 7 x 50 us per step are spread over two threads, and give the same numbers
    /// as on one.
    #[test]
    fn expensive_steps_run_in_parallel_with_the_same_results() {
        let work = std::time::Duration::from_micros(50);
        let ((one, finished_one), parallel_one) = run_with(1, work);
        let ((two, finished_two), parallel_two) = run_with(2, work);
        assert!(!parallel_one && parallel_two);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&one), bits(&two));
        assert_eq!(finished_one, finished_two);
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let (one, finished_one) = run(1);
        let (two, finished_two) = run(2);
        let (three, _) = run(3);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&one), bits(&two));
        assert_eq!(bits(&one), bits(&three));
        assert_eq!(finished_one, finished_two);
        // Both kinds of episode end happened, so autoreset was exercised.
        assert!(finished_one.iter().any(|e| e.length == 20));
        assert!(finished_one.iter().any(|e| e.length < 20));
    }

    #[test]
    fn copies_get_different_seeds_and_episode_returns_add_up() {
        let mut envs = VecEnv::new(3, 7, || Checked::new(Walk::new()));
        let first = envs.observations().to_vec();
        assert!(first[0] != first[2] && first[2] != first[4]);
        let mut sums = [0.0f64; 3];
        for _ in 0..60 {
            let out = envs.step(&[0.0, 0.0, 0.0]).unwrap().clone();
            for (sum, &r) in sums.iter_mut().zip(&out.rewards) {
                *sum += f64::from(r);
            }
            for e in &out.finished {
                assert!((e.episode_return - sums[e.env_index]).abs() < 1e-9);
                sums[e.env_index] = 0.0;
            }
        }
    }

    #[test]
    fn a_bad_action_moves_no_copy() {
        let mut envs = VecEnv::new(2, 1, || Checked::new(Walk::new()));
        let before = envs.observations().to_vec();
        let e = envs.step(&[0.0, f32::INFINITY]).unwrap_err();
        assert!(matches!(e, EnvError::ActionNotFinite { task: "walk", .. }));
        let e = envs.step(&[0.0]).unwrap_err();
        assert!(e.to_string().contains("2 envs x 1"), "{e}");
        assert_eq!(envs.observations(), &before[..]);
    }

    /// Copies 0..3 and 3..7 built as two parts step exactly as copies 0..7 of one batch.
    #[test]
    fn parts_of_a_batch_are_bitwise_its_copies() {
        let mut whole = VecEnv::new(7, 42, || Checked::new(Walk::new()));
        let mut low = VecEnv::copies(0..3, 42, || Checked::new(Walk::new()));
        let mut high = VecEnv::copies(3..7, 42, || Checked::new(Walk::new()));
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let joined = |a: &[f32], b: &[f32]| [a, b].concat();
        for t in 0..60 {
            let actions: Vec<f32> = (0..7).map(|i| ((i + t) % 3) as f32 - 1.0).collect();
            let w = whole.step(&actions).unwrap().clone();
            let l = low.step(&actions[..3]).unwrap().clone();
            let h = high.step(&actions[3..]).unwrap().clone();
            assert_eq!(bits(&w.rewards), bits(&joined(&l.rewards, &h.rewards)));
            assert_eq!(
                bits(&w.final_obs),
                bits(&joined(&l.final_obs, &h.final_obs))
            );
            let parts = joined(low.observations(), high.observations());
            assert_eq!(bits(whole.observations()), bits(&parts));
        }
    }

    /// Per copy, next-step autoreset reports the same transitions as same-step autoreset, each
    /// episode followed by one step that only resets (reward 0, no end flag) and returns the
    /// first observation that same-step autoreset returned with the end.
    #[test]
    fn next_step_autoreset_is_same_step_with_the_reset_one_step_later() {
        // (reward, done, observation after the transition), per copy, as same-step reports it.
        type Trace = Vec<Vec<(u32, bool, Vec<u32>)>>;
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let action = |copy: usize, k: usize| ((copy * 7 + k * 3) % 5) as f32 * 0.5 - 1.0;
        let n = 3;
        let (mut same_trace, mut first_obs): (Trace, Vec<Vec<Vec<u32>>>) =
            (vec![Vec::new(); n], vec![Vec::new(); n]);
        let mut same = VecEnv::new(n, 9, || Checked::new(Walk::new()));
        for k in 0..150 {
            let actions: Vec<f32> = (0..n).map(|i| action(i, k)).collect();
            let out = same.step(&actions).unwrap().clone();
            for i in 0..n {
                let done = out.steps[i].done();
                let row = |v: &[f32]| bits(&v[i * 2..i * 2 + 2]);
                let after = if done {
                    row(&out.final_obs)
                } else {
                    row(same.observations())
                };
                same_trace[i].push((out.rewards[i].to_bits(), done, after));
                if done {
                    first_obs[i].push(row(same.observations()));
                }
            }
        }
        let mut next =
            VecEnv::new(n, 9, || Checked::new(Walk::new())).with_autoreset(Autoreset::NextStep);
        let mut next_trace: Trace = vec![Vec::new(); n];
        let mut resets = vec![0usize; n];
        let mut pending = vec![false; n];
        let mut taken = vec![0usize; n];
        for _ in 0..120 {
            let actions: Vec<f32> = (0..n).map(|i| action(i, taken[i])).collect();
            let out = next.step(&actions).unwrap().clone();
            for i in 0..n {
                let obs = bits(&next.observations()[i * 2..i * 2 + 2]);
                if pending[i] {
                    assert_eq!((out.rewards[i], out.steps[i].done()), (0.0, false));
                    assert_eq!(
                        obs, first_obs[i][resets[i]],
                        "copy {i}, reset {}",
                        resets[i]
                    );
                    resets[i] += 1;
                    pending[i] = false;
                    continue;
                }
                let done = out.steps[i].done();
                next_trace[i].push((out.rewards[i].to_bits(), done, obs));
                taken[i] += 1;
                pending[i] = done;
            }
        }
        for i in 0..n {
            let common = same_trace[i].len().min(next_trace[i].len());
            assert!(
                common >= 60 && resets[i] >= 2,
                "copy {i}: {common} steps, {} resets",
                resets[i]
            );
            assert_eq!(same_trace[i][..common], next_trace[i][..common], "copy {i}");
        }
    }

    /// Steps `envs` `steps` times with actions drawn from the step count, tracing every
    /// reward, flag, final and current observation and finished episode, bit for bit.
    fn trace_steps<E: Env>(envs: &mut VecEnv<E>, from: usize, steps: usize) -> Vec<u64> {
        let n = envs.num_envs();
        let mut trace = Vec::new();
        for t in from..from + steps {
            let actions: Vec<f32> = (0..n)
                .map(|i| ((i * 5 + t * 3) % 7) as f32 / 3.0 - 1.0)
                .collect();
            let out = envs.step(&actions).unwrap();
            trace.extend(out.rewards.iter().map(|r| u64::from(r.to_bits())));
            trace.extend(out.steps.iter().map(|s| u64::from(s.done())));
            for (i, step) in out.steps.iter().enumerate() {
                if step.done() {
                    let row = &out.final_obs[i * 2..i * 2 + 2];
                    trace.extend(row.iter().map(|x| u64::from(x.to_bits())));
                }
            }
            for e in &out.finished {
                trace.extend([
                    e.env_index as u64,
                    e.episode_return.to_bits(),
                    e.length as u64,
                ]);
            }
            trace.extend(envs.observations().iter().map(|x| u64::from(x.to_bits())));
        }
        trace
    }

    /// A batch restored from another's state (through JSON, as a checkpoint stores it) steps
    /// exactly as the batch that saved it, in both autoreset modes, whether the state was
    /// taken mid-episode or with a reset pending.
    #[test]
    fn a_restored_batch_steps_exactly_as_the_one_it_was_saved_from() {
        for autoreset in [Autoreset::SameStep, Autoreset::NextStep] {
            for saved_at in [0, 1, 17, 33, 57] {
                let make = || {
                    VecEnv::new(4, 11, || Checked::new(Walk::new()))
                        .with_autoreset(autoreset)
                        .resumable()
                };
                let mut original = make();
                trace_steps(&mut original, 0, saved_at);
                let json = serde_json::to_string(&original.state().unwrap()).unwrap();
                let mut restored = make();
                restored
                    .restore(&serde_json::from_str(&json).unwrap())
                    .unwrap();
                assert_eq!(restored.observations(), original.observations());
                let ahead = trace_steps(&mut original, saved_at, 80);
                let after = trace_steps(&mut restored, saved_at, 80);
                assert_eq!(ahead, after, "{autoreset:?}, saved after {saved_at} steps");
                assert_eq!(restored.state(), original.state());
            }
        }
    }

    #[test]
    fn only_a_resumable_batch_has_a_state_and_a_state_that_does_not_fit_is_refused() {
        let plain = VecEnv::new(2, 3, || Checked::new(Walk::new()));
        assert!(plain.state().is_none());
        let make = || VecEnv::new(2, 3, || Checked::new(Walk::new())).resumable();
        let mut saved = make();
        trace_steps(&mut saved, 0, 5);
        let state = saved.state().unwrap();
        let refused = |edit: &dyn Fn(&mut VecEnvState), what: &str| {
            let mut bad = state.clone();
            edit(&mut bad);
            let e = make().restore(&bad).unwrap_err();
            assert!(matches!(e, EnvError::BadState { task: "walk", .. }), "{e}");
            assert!(e.to_string().contains(what), "{e} lacks {what:?}");
        };
        refused(&|s| s.copies.truncate(1), "1 copies saved, 2 built");
        refused(&|s| s.copies[0].episodes = 0, "copy 0 has no episode");
        // A reset pending after steps that did not end the episode.
        refused(&|s| s.copies[0].reset_pending = true, "does not end");
        // An episode that the replay ends early: the walk leaves [-1, 1] under full pushes.
        refused(&|s| s.copies[0].actions = vec![1.0; 25], "ends at step");
        let e = make()
            .restore(&VecEnvState {
                copies: vec![
                    CopyState {
                        actions: vec![f32::NAN],
                        ..state.copies[0].clone()
                    },
                    state.copies[1].clone(),
                ],
                ..state.clone()
            })
            .unwrap_err();
        assert!(matches!(e, EnvError::ActionNotFinite { .. }), "{e}");
    }
}
