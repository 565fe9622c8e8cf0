//! `compare`: the one command of ebgail-rs.
//!
//! `compare --task NAME` runs the paper's comparison on a task (see [`sweep`]); the subcommands
//! train experts, list the tasks and measure the uniform-random policy.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use envs::Env;

mod distill;
mod expert;
mod figure;
mod overrides;
mod sweep;

#[derive(Parser, Debug)]
#[command(
    version,
    about = "Reproduce the EB-GAIL paper's comparison on rapier tasks"
)]
struct Cli {
    /// Worker threads for rollouts (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(flatten)]
    sweep: SweepArgs,
    #[command(subcommand)]
    command: Option<Command>,
}

/// The comparison: every learner, same demonstrations, same budget, several seeds.
#[derive(clap::Args, Debug)]
struct SweepArgs {
    /// A task name, or `all`.
    #[arg(long)]
    task: Option<String>,
    /// Comma-separated learners (default: bc,gcl,gail,ebgail; also ebgail-paper, gail-logit).
    #[arg(long)]
    learners: Option<String>,
    /// Seeds per learner, `0..N` (the paper ran 10).
    #[arg(long)]
    seeds: Option<u64>,
    /// Expert trajectories given to every learner (default: 10 basic, 25 locomotion).
    #[arg(long)]
    trajectories: Option<usize>,
    /// Environment steps per learner run, the same for every learner (default: 300,000 basic,
    /// 1,000,000 cart-pole swing-up, 3,000,000 acrobot, 5,000,000 locomotion).
    #[arg(long)]
    budget: Option<i64>,
    /// Output directory (default: results/TASK).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Starting policy of the adversarial learners: `bc` (behavioural cloning's policy on the
    /// same demonstrations) or `none` (random). Default: `bc` on the cart-pole swing-up, else `none`.
    #[arg(long, value_enum)]
    warm_start: Option<sweep::WarmStart>,
    /// Change one hyperparameter of one learner: `LEARNER.FIELD=VALUE`, repeatable, e.g.
    /// `--set gail.adversarial.reward_updates=2` or `--set ebgail.margin=10` (fields as in
    /// the learner's config struct; the value is JSON). Recorded with every run.
    #[arg(long = "set", value_name = "LEARNER.FIELD=VALUE")]
    overrides: Vec<String>,
    /// A minutes-long smoke run: 2 seeds, 50,000 steps, short curves.
    #[arg(long)]
    quick: bool,
    /// Directory holding one folder per expert.
    #[arg(long, default_value_os_t = expert::default_experts_dir())]
    experts: std::path::PathBuf,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// List every task with its dimensions, horizon and control step.
    Tasks,
    /// Mean return of the uniform-random policy (the 0 of the scaled score).
    Random {
        /// A task name, or `all`.
        #[arg(long, default_value = "all")]
        task: String,
        /// Episodes per task.
        #[arg(long, default_value_t = 50)]
        episodes: usize,
        /// Seed of the first episode; episode `i` uses `seed + i`.
        #[arg(long, default_value_t = imitation::EVALUATION_SEED)]
        seed: u64,
    },
    /// Train an expert with TRPO on the true reward and write `experts/TASK/` (policy,
    /// demonstrations, measured expert and random returns). Resumes from a checkpoint.
    Expert {
        /// A task name, or `all`.
        #[arg(long)]
        task: String,
        /// Master seed of the training run.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Upper bound on TRPO iterations (default: the task family's recipe).
        #[arg(long)]
        iterations: Option<usize>,
        /// Weight of the entropy bonus in TRPO's objective (default: the task's recipe).
        #[arg(long)]
        entropy_coef: Option<f64>,
        /// Environment steps per TRPO iteration (default: the task's recipe).
        #[arg(long)]
        batch: Option<usize>,
        /// Train with TRPO even where the task has a model-based teacher to distil (the
        /// swing-ups, whose experts are otherwise distilled by DAgger).
        #[arg(long)]
        trpo: bool,
        /// Directory holding one folder per expert.
        #[arg(long, default_value_os_t = expert::default_experts_dir())]
        experts: std::path::PathBuf,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    if let Some(threads) = cli.threads {
        anyhow::ensure!(threads > 0, "--threads must be at least 1");
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .context("setting up the thread pool for --threads")?;
    }
    let Some(command) = cli.command else {
        return run_sweeps(&cli.sweep);
    };
    anyhow::ensure!(
        cli.sweep.task.is_none() && cli.sweep.learners.is_none() && !cli.sweep.quick,
        "comparison options (--task, --learners, --quick) go without a subcommand; \
         a subcommand takes its own: `compare expert --task NAME`"
    );
    match command {
        Command::Tasks => {
            println!(
                "{:<18} {:<10} {:>4} {:>4} {:>8} {:>8}",
                "task", "family", "obs", "act", "horizon", "dt (s)"
            );
            for name in envs::task_names() {
                let env = envs::make(name)?;
                let s = env.spec();
                println!(
                    "{:<18} {:<10} {:>4} {:>4} {:>8} {:>8}",
                    s.name,
                    format!("{:?}", s.family),
                    s.obs_dim,
                    s.act_dim,
                    s.horizon,
                    s.control_dt
                );
            }
        }
        Command::Random {
            task,
            episodes,
            seed,
        } => {
            anyhow::ensure!(episodes > 0, "--episodes must be at least 1");
            let names = resolve_tasks(&task)?;
            println!(
                "uniform-random policy, {episodes} episodes per task, seeds {seed}..{}",
                seed + episodes as u64
            );
            println!(
                "{:<18} {:>12} {:>10} {:>10}",
                "task", "mean return", "std", "mean len"
            );
            for name in names {
                let stats = imitation::evaluate_random(
                    || envs::make(name).expect("registered"),
                    episodes,
                    seed,
                )?;
                let mean_len = stats.lengths.iter().sum::<usize>() as f64 / episodes as f64;
                println!(
                    "{:<18} {:>12.2} {:>10.2} {:>10.1}",
                    name, stats.mean_return, stats.std_return, mean_len
                );
            }
        }
        Command::Expert {
            task,
            seed,
            iterations,
            entropy_coef,
            batch,
            trpo,
            experts,
        } => {
            let command = std::env::args().collect::<Vec<_>>().join(" ");
            for name in resolve_tasks(&task)? {
                let meta = expert::train_expert(&expert::ExpertArgs {
                    task: name.to_owned(),
                    seed,
                    max_iterations: iterations,
                    entropy_coef,
                    steps_per_iteration: batch,
                    force_trpo: trpo,
                    experts_dir: experts.clone(),
                    command: command.clone(),
                })?;
                println!(
                    "{name}: expert {:.2} +- {:.2}, random {:.2} +- {:.2}, {} ({}), {} env steps, {:.0} s",
                    meta.expert.mean,
                    meta.expert.std,
                    meta.random.mean,
                    meta.random.std,
                    if meta.solved { "solved" } else { "NOT solved" },
                    meta.criterion,
                    meta.training.env_steps,
                    meta.training.wall_seconds
                );
            }
        }
    }
    Ok(())
}

/// `all` or one registered name; an unknown name lists the valid ones.
fn resolve_tasks(task: &str) -> Result<Vec<&'static str>> {
    if task == "all" {
        return Ok(envs::task_names());
    }
    let env = envs::make(task).with_context(|| format!("--task {task}"))?;
    Ok(vec![env.spec().name])
}

fn run_sweeps(args: &SweepArgs) -> Result<()> {
    let Some(task) = &args.task else {
        anyhow::bail!(
            "say which task to compare: --task NAME (or --task all); `compare tasks` lists them"
        );
    };
    let learners = match &args.learners {
        Some(list) => Some(sweep::parse_learners(list)?),
        None => None,
    };
    if let Some(b) = args.budget {
        anyhow::ensure!(
            b > 0,
            "--budget must be a positive number of environment steps, got {b}"
        );
    }
    let all = task == "all";
    let mut summaries = Vec::new();
    for name in resolve_tasks(task)? {
        let spec = envs::make(name)?.spec().clone();
        // `--task all` compares every task that has an expert and says which it skipped; a
        // named task without one is an error (from `run_sweep`, naming the file).
        if all && !imitation::Expert::is_present(&args.experts.join(name)) {
            println!(
                "{name}: skipped, no expert in {} (train one: compare expert --task {name})",
                args.experts.join(name).display()
            );
            continue;
        }
        let mut settings = sweep::SweepSettings::defaults(&spec);
        if args.quick {
            settings.seeds = 2;
            settings.budget = 50_000.max(if spec.family == envs::TaskFamily::Basic {
                50_000
            } else {
                200_000
            });
            settings.eval_every = 2;
            settings.curve_episodes = 5;
        }
        if let Some(l) = &learners {
            settings.learners = l.clone();
        }
        if let Some(n) = args.seeds {
            anyhow::ensure!(n > 0, "--seeds must be at least 1");
            settings.seeds = n;
        }
        if let Some(n) = args.trajectories {
            settings.trajectories = n;
        }
        if let Some(b) = args.budget {
            settings.budget = b as u64;
        }
        if let Some(w) = args.warm_start {
            settings.warm_start = w;
        }
        settings.overrides = args.overrides.clone();
        let out = args
            .out
            .clone()
            .map(|o| if all { o.join(name) } else { o })
            .unwrap_or_else(|| sweep::default_out(name));
        let summary = sweep::run_sweep(&settings, &args.experts, &out)?;
        sweep::print_table(&summary);
        println!("results: {}", out.display());
        summaries.push(summary);
    }
    if all {
        anyhow::ensure!(
            !summaries.is_empty(),
            "--task all: no task has an expert in {}",
            args.experts.display()
        );
        let root = args.out.clone().unwrap_or_else(|| "results".into());
        imitation::write_atomically(
            &root.join("summary-all.json"),
            serde_json::to_string_pretty(&summaries)?.as_bytes(),
        )?;
        sweep::write_figure(&root, "scores-all", &figure::sheet_svg(&summaries))?;
        println!(
            "every task on one sheet: {}",
            root.join("scores-all.png").display()
        );
    }
    Ok(())
}
