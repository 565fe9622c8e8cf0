//! A vector env's copies in contiguous parts, one per thread, stepped together by threads that
//! stay awake between steps.
//!
//! Why not rayon, as the Rust learners use: a rayon pool entered from a Python thread hands
//! every step to a pool thread and back, and its threads sleep between steps. On this
//! project's 2-vCPU virtual machine each wake costs about 100 us, so 16 Hopper copies (about
//! 240 us of physics a step) ran only 1.08x faster on two threads than on one. Here the calling
//! thread takes parts itself and the other threads wait for [`SPIN`] after each step before
//! they sleep, so a Python loop that steps again within that time never waits for a wake.
//! The wait spins for 20 us and then yields the core at every turn, so it occupies an idle core
//! and gives a busy one away; and every thread, the caller's included, takes whatever part is
//! left, so a worker the OS has not scheduled yet delays nothing (the caller steps that part
//! too). Measured with 16 Hopper copies on two threads: on an idle machine as fast as pure
//! spinning (61-64k against 57-61k steps/s), on a loaded one 18k against 7.7k (one thread:
//! 21k); see docs/python.md.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use envs::{BoxedEnv, EnvError, VecEnv};

/// How long a thread waits, spinning, for the next step before it sleeps.
pub(crate) const SPIN: Duration = Duration::from_millis(2);

/// One thread's share of the copies and what its last step did.
pub(crate) struct Part {
    pub(crate) envs: VecEnv<BoxedEnv>,
    /// This part's rows of the actions of the step under way.
    pub(crate) actions: Vec<f32>,
    pub(crate) outcome: Outcome,
}

/// How a part's last step ended.
pub(crate) enum Outcome {
    Stepped,
    Failed(EnvError),
    Panicked(String),
}

impl Part {
    pub(crate) fn new(envs: VecEnv<BoxedEnv>) -> Self {
        let actions = vec![0.0; envs.num_envs() * envs.spec().act_dim];
        Self {
            envs,
            actions,
            outcome: Outcome::Stepped,
        }
    }

    fn step(&mut self) {
        let Part {
            envs,
            actions,
            outcome,
        } = self;
        *outcome = match catch_unwind(AssertUnwindSafe(|| envs.step(actions).map(|_| ()))) {
            Ok(Ok(())) => Outcome::Stepped,
            Ok(Err(e)) => Outcome::Failed(e),
            Err(panic) => Outcome::Panicked(
                panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "a panic without a message".into()),
            ),
        };
    }
}

struct Shared {
    parts: Vec<Mutex<Part>>,
    /// Steps posted so far: a change wakes the workers.
    posted: AtomicU64,
    /// The next part of the step under way that nobody has taken.
    next: AtomicUsize,
    /// Parts of the step under way that are done.
    done: AtomicUsize,
    stop: AtomicBool,
}

/// The parts and the threads that help step them.
pub(crate) struct Team {
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
}

fn lock(part: &Mutex<Part>) -> MutexGuard<'_, Part> {
    // A panic inside a step is caught before it can poison the lock; a poisoned lock still
    // holds a consistent batch (VecEnv validates before it moves anything).
    part.lock().unwrap_or_else(|e| e.into_inner())
}

/// Spins for a few microseconds, then yields the core to whoever else wants it: on a busy
/// machine a thread that only spun would hold the core the awaited thread needs.
fn pause(since: Instant) {
    if since.elapsed() < Duration::from_micros(20) {
        std::hint::spin_loop();
    } else {
        std::thread::yield_now();
    }
}

impl Shared {
    /// Takes untaken parts of the step under way, one at a time, until none is left. The
    /// caller takes parts too, so a worker that the OS has not scheduled delays nothing: the
    /// caller steps its part as well (never slower than one thread by more than the checks).
    fn take_parts(&self) {
        loop {
            let k = self.next.fetch_add(1, Ordering::AcqRel);
            let Some(part) = self.parts.get(k) else {
                return;
            };
            lock(part).step();
            self.done.fetch_add(1, Ordering::Release);
        }
    }
}

impl Team {
    /// Starts one thread per part after the first.
    pub(crate) fn new(parts: Vec<Part>) -> std::io::Result<Self> {
        let count = parts.len();
        let shared = Arc::new(Shared {
            next: AtomicUsize::new(count),
            parts: parts.into_iter().map(Mutex::new).collect(),
            posted: AtomicU64::new(0),
            done: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
        });
        let workers = (1..count)
            .map(|k| {
                let shared = Arc::clone(&shared);
                std::thread::Builder::new()
                    .name(format!("ebgail-rs vector part {k}"))
                    .spawn(move || work(&shared))
            })
            .collect::<std::io::Result<Vec<_>>>()?;
        Ok(Self { shared, workers })
    }

    /// Number of parts (threads, the caller's included).
    pub(crate) fn len(&self) -> usize {
        self.shared.parts.len()
    }

    /// Part `k`, e.g. to write its actions before a step or read its outputs after one.
    pub(crate) fn part(&self, k: usize) -> MutexGuard<'_, Part> {
        lock(&self.shared.parts[k])
    }

    /// Steps every part once with the actions it holds, on this thread and the workers;
    /// returns when all are done. Callers serialise their steps (`&mut self` would forbid the
    /// Python object's shared access, so the binding holds a lock around this).
    pub(crate) fn step(&self) {
        let shared = &*self.shared;
        // `done` is reset before `next` is released: whoever takes a part of this step (a
        // worker still looking at the previous one included) counts it after the reset.
        shared.done.store(0, Ordering::Relaxed);
        shared.next.store(0, Ordering::Release);
        shared.posted.fetch_add(1, Ordering::Release);
        for worker in &self.workers {
            // Sets the thread's wake token; a syscall only if it is asleep.
            worker.thread().unpark();
        }
        shared.take_parts();
        let since = Instant::now();
        while shared.done.load(Ordering::Acquire) < shared.parts.len() {
            pause(since);
        }
    }
}

fn work(shared: &Shared) {
    let mut seen = 0;
    loop {
        let since = Instant::now();
        loop {
            if shared.stop.load(Ordering::Acquire) {
                return;
            }
            let posted = shared.posted.load(Ordering::Acquire);
            if posted != seen {
                seen = posted;
                break;
            }
            if since.elapsed() < SPIN {
                pause(since);
            } else {
                // An unpark between the check above and here leaves a token: no lost wake.
                std::thread::park();
            }
        }
        shared.take_parts();
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        for worker in self.workers.drain(..) {
            worker.thread().unpark();
            // A worker only ends by seeing `stop`; a panic in it was caught per step.
            let _ = worker.join();
        }
    }
}
