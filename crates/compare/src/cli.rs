//! The `compare` command line: its flags, subcommands and the dispatch to the modules.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use envs::Env;

use crate::{
    energy, grid, inspect, learners, migrate, plan, report, run, run_file, settings, summary,
};

pub mod comparison;

#[derive(Parser, Debug)]
#[command(
    version,
    about = "Reproduce the EB-GAIL paper's comparison on rapier tasks"
)]
struct Cli {
    /// Worker threads for rollouts (default: all cores), 1 to 1024. Results do not depend on it.
    #[arg(long, global = true, allow_negative_numbers = true, value_parser = threads_flag)]
    threads: Option<u16>,
    #[command(flatten)]
    sweep: SweepArgs,
    #[command(subcommand)]
    command: Option<Command>,
}

/// The comparison: every learner, same demonstrations, same budget, several seeds.
#[derive(clap::Args, Debug)]
struct SweepArgs {
    /// A task name, a comma-separated list, or `all` (every task with an expert).
    #[arg(long)]
    task: Option<String>,
    /// Comma-separated learners (default: bc,gcl,gail,ebgail; also ebgail-paper, gail-logit).
    #[arg(long, value_enum, value_delimiter = ',')]
    learners: Option<Vec<learners::LearnerName>>,
    /// Seeds per learner, `0..N` (the paper ran 10; at most 100,000).
    #[arg(long, allow_negative_numbers = true, value_parser = seeds_flag)]
    seeds: Option<u64>,
    /// Expert trajectories given to every learner: one count or a comma-separated grid, each
    /// its own comparison in `OUT/trajectories-N/` (default: 10 basic, 25 locomotion, 80 on
    /// the humanoids; with `--task all`, the protocol's 1,4,7,10 / 4,11,18,25 / 80,160,240).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = trajectories_flag)]
    trajectories: Option<Vec<usize>>,
    /// Environment steps per learner run, the same for every learner (default: each task's
    /// protocol, listed by `compare tasks`: 300,000 basic, 1,000,000 cart-pole swing-up,
    /// 1,500,000 double pendulum, 3,000,000 acrobot, 5,000,000 locomotion, 10,000,000 Ant,
    /// 15,000,000 Simple Humanoid); at most 2^53.
    #[arg(long, allow_negative_numbers = true, value_parser = budget_flag)]
    budget: Option<u64>,
    /// Output directory (default: results/TASK).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Starting policy of the adversarial learners: `bc` (behavioural cloning's policy on the
    /// same demonstrations) or `none` (random). Default: `bc` on the cart-pole swing-up, else `none`.
    #[arg(long, value_enum)]
    warm_start: Option<settings::WarmStart>,
    /// Change one hyperparameter of one learner: `LEARNER.FIELD=VALUE`, repeatable, e.g.
    /// `--set gail.adversarial.reward_updates=2` or `--set ebgail.margin=10` (fields as in
    /// the learner's config struct; the value is JSON). Recorded with every run.
    #[arg(long = "set", value_name = "LEARNER.FIELD=VALUE")]
    overrides: Vec<String>,
    /// Run only shard K of N of the grid (the runs whose index in `compare plan` is K mod N),
    /// writing run files alone; `compare report OUT` merges the shards afterwards.
    #[arg(long, value_name = "K/N")]
    shard: Option<plan::Shard>,
    /// Start no run that would still be running at this time, by its estimated CPU time: a
    /// duration from now (`2h30m`) or a UTC time (`2026-12-24T17:00:00Z`). The runs passed
    /// over are listed, and a later sweep runs them. For a job with a wall-time limit.
    #[arg(long, value_name = "WHEN")]
    stop_by: Option<run::StopBy>,
    /// Save each run in flight this often (`5min`, `30s`; `0s` after every iteration) or
    /// `off`, beside its run file (`runs/LEARNER-seedK.checkpoint`): a killed sweep's next
    /// start resumes the run from there, with the numbers it would have had unstopped.
    /// Default 5min. BC's runs (seconds each) are not saved.
    #[arg(long, value_name = "EVERY")]
    checkpoint_every: Option<run::CheckpointEvery>,
    /// A minutes-long smoke run: 2 seeds, 50,000 steps, short curves.
    #[arg(long)]
    quick: bool,
    /// Directory holding one folder per expert.
    #[arg(long, default_value_os_t = experts::default_experts_dir())]
    experts: std::path::PathBuf,
    /// More finished runs to estimate costs from, for the plan and the ETA (e.g. the short
    /// calibration runs of tasks the grid has not run yet), as result directories; repeatable.
    #[arg(long = "costs-from")]
    costs_from: Vec<std::path::PathBuf>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The runs a comparison would make, without running anything: one JSON line per run
    /// (task, learner, seed, trajectories, budget, config fingerprint, finished, estimated CPU
    /// seconds) and a line of totals. Takes the comparison's own flags.
    Plan {
        #[command(flatten)]
        sweep: SweepArgs,
        /// `json` (every run) or `count` (just their number).
        #[arg(long, value_enum, default_value = "json")]
        format: plan::PlanFormat,
    },
    /// Summaries, tables and figures of finished runs, merged from result directories (the
    /// shards or blocks of a grid); lists missing runs and refuses conflicting ones.
    Report {
        /// Result directories: a task's (`DIR/trajectories-N/`) or a grid's
        /// (`DIR/TASK/trajectories-N/`).
        #[arg(required = true)]
        dirs: Vec<std::path::PathBuf>,
        /// Where to write (default: the one directory given; required with several).
        #[arg(long = "to")]
        to: Option<std::path::PathBuf>,
        /// Write only the combined files at the top of `--to` (table, claims, verdict,
        /// summary, figures), not each comparison's and task's again: for reading reports
        /// that already exist together.
        #[arg(long)]
        combined_only: bool,
        /// Let only each task's protocol budget (`compare tasks`) stand: every run at another
        /// is left out and listed as an older budget. For a grid that stands for the protocol,
        /// such as Figure 2's, once a task's budget has changed and before its runs are rerun.
        #[arg(long)]
        protocol_budgets: bool,
        /// Directory holding one folder per expert.
        #[arg(long, default_value_os_t = experts::default_experts_dir())]
        experts: std::path::PathBuf,
    },
    /// Draw what each iteration of some runs reported (the reward model's loss and scores on
    /// both sides, the relabelled reward, TRPO's step) under their evaluation curves, one
    /// column per run, one figure per learner: `OUT.svg` and `OUT.png`.
    Inspect {
        /// Run files, or folders of them (a comparison's `trajectories-N/` or its `runs/`).
        #[arg(required = true)]
        runs: Vec<std::path::PathBuf>,
        /// The figure's path without extension (default: beside the comparison, one figure
        /// per learner, `trajectories-N/inspect-LEARNER`; for one run file,
        /// `trajectories-N/inspect-LEARNER-seedK`); with several learners, one figure each,
        /// `OUT-LEARNER`.
        #[arg(long)]
        out: Option<std::path::PathBuf>,
    },
    /// Draw the learned reward (EB-GAIL's energy, GAIL's discriminator) over a plane of the
    /// task's states at some iterations of committed runs, with the expert's and the policy's
    /// states and the level line between them: each run is trained again from its file
    /// (checked to be the recorded run, bit for bit) and its model read off. Mountain car and
    /// the cart-pole swing-up.
    Energy {
        /// Run files of one task, a row each.
        #[arg(required = true)]
        runs: Vec<std::path::PathBuf>,
        /// Iterations to draw, 1-based, comma-separated (a column each).
        #[arg(long, value_delimiter = ',', required = true)]
        iterations: Vec<usize>,
        /// The figure's path without extension.
        #[arg(long)]
        out: std::path::PathBuf,
        /// Directory holding one folder per expert.
        #[arg(long, default_value_os_t = experts::default_experts_dir())]
        experts: std::path::PathBuf,
    },
    /// Rewrite run files of the first run-file format (before runs recorded their expert) in
    /// the current one, where their scores check out against the current expert; lists the
    /// files it leaves alone (a sweep reruns them).
    Migrate {
        /// Result directories, as `compare report` takes them.
        #[arg(required = true)]
        dirs: Vec<std::path::PathBuf>,
        /// Give files that recorded no learner config the one today's defaults (and their own
        /// `--set` flags) make: only where reruns have shown the defaults unchanged since.
        #[arg(long)]
        assume_current_config: bool,
        /// Directory holding one folder per expert.
        #[arg(long, default_value_os_t = experts::default_experts_dir())]
        experts: std::path::PathBuf,
    },
    /// List every task with its dimensions, horizon and control step, and its protocol: the
    /// budget of a run (ours and GAIL's pipeline's), the demonstration step and the dataset
    /// sizes of Figure 2.
    Tasks,
    /// Mean return of the uniform-random policy (the 0 of the scaled score).
    Random {
        /// A task name, or `all`.
        #[arg(long, default_value = "all")]
        task: String,
        /// Episodes per task.
        #[arg(long, default_value_t = 50, allow_negative_numbers = true, value_parser = count_flag)]
        episodes: usize,
        /// Seed of the first episode; episode `i` uses `seed + i`.
        #[arg(long, default_value_t = imitation::EVALUATION_SEED, allow_negative_numbers = true, value_parser = seed_flag)]
        seed: u64,
    },
    /// Train an expert with TRPO on the true reward and write `experts/TASK/` (policy,
    /// demonstrations, measured expert and random returns). Resumes from a checkpoint.
    Expert(ExpertArgs),
}

/// `compare expert`'s flags.
#[derive(clap::Args, Debug)]
struct ExpertArgs {
    /// A task name, or `all`.
    #[arg(long)]
    task: String,
    /// Master seed of the training run.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = seed_flag)]
    seed: u64,
    /// Upper bound on TRPO iterations (default: the task family's recipe).
    #[arg(long, allow_negative_numbers = true, value_parser = count_flag)]
    iterations: Option<usize>,
    /// Weight of the entropy bonus in TRPO's objective (default: the task's recipe).
    #[arg(long, allow_negative_numbers = true)]
    entropy_coef: Option<f64>,
    /// Environment steps per TRPO iteration (default: the task's recipe), at most 1,000,000.
    #[arg(long, allow_negative_numbers = true, value_parser = count_flag)]
    batch: Option<usize>,
    /// Train with TRPO even where the task has a model-based teacher to distil (the
    /// acrobot, whose expert is otherwise distilled by DAgger).
    #[arg(long)]
    trpo: bool,
    /// Directory holding one folder per expert.
    #[arg(long, default_value_os_t = experts::default_experts_dir())]
    experts: std::path::PathBuf,
}

/// A whole number in `lo..=hi` (`hi` written as `hi_name`), for a flag's value parser: clap
/// names the flag and the value, this says what the flag takes. The flags that use it take
/// negative numbers as values (`allow_negative_numbers`), so that `--budget -5` is told it
/// must be positive rather than that `-5` is an unknown flag.
fn whole_number(text: &str, lo: u64, hi: u64, hi_name: &str, what: &str) -> Result<u64, String> {
    match text.trim().parse::<i128>() {
        Ok(n) if n >= i128::from(lo) && n <= i128::from(hi) => Ok(n as u64),
        Ok(n) => Err(format!("{n} is not in {lo}..={hi_name}: {what}")),
        Err(_) => Err(format!("not a whole number: {what}")),
    }
}

/// `--budget`: environment steps, at most 2^53, the largest count a run file records exactly
/// (a JSON number is a double); compare's own reader refuses files above it.
fn budget_flag(text: &str) -> Result<u64, String> {
    whole_number(
        text,
        1,
        run_file::MAX_STEPS,
        "2^53",
        "a budget is a positive number of environment steps, at most 2^53 (the most a run \
         file records exactly)",
    )
}

/// `--seeds`: at most [`run_file::MAX_SEEDS`].
fn seeds_flag(text: &str) -> Result<u64, String> {
    let max = run_file::MAX_SEEDS;
    whole_number(text, 1, max, &max.to_string(), "a positive number of seeds")
}

/// `--threads`: 1 to 1,024 workers.
fn threads_flag(text: &str) -> Result<u16, String> {
    whole_number(text, 1, 1024, "1024", "a positive number of worker threads").map(|n| n as u16)
}

/// One count of `--trajectories`; 0 passes here, for the grid's own message.
fn trajectories_flag(text: &str) -> Result<usize, String> {
    let max = usize::MAX as u64;
    whole_number(text, 0, max, &max.to_string(), "")
        .map_err(|_| {
            format!("`{text}`: --trajectories takes positive counts, e.g. --trajectories 1,4,7,10")
        })
        .map(|n| n as usize)
}

/// A count (`--episodes`, `--iterations`, `--batch`): a negative one is refused here, 0 by the
/// command's own check, which says what the least count is.
fn count_flag(text: &str) -> Result<usize, String> {
    match text.trim().parse::<i128>() {
        Ok(n) if n < 0 => Err(format!("{n} is negative: a count must be positive")),
        Ok(n) => usize::try_from(n).map_err(|_| format!("{n} is more than this machine can count")),
        Err(_) => Err("not a whole number: a count must be positive".to_owned()),
    }
}

/// A seed: any whole number from 0 to 2^64 - 1.
fn seed_flag(text: &str) -> Result<u64, String> {
    whole_number(
        text,
        0,
        u64::MAX,
        "2^64-1",
        "a seed is a whole number from 0",
    )
}

/// The command line as an expert's `meta.json` records it, free of this machine's paths: the
/// program by its file name (`compare`, wherever the build put it) and every argument that is
/// an absolute path under `cwd` relative to it.
fn recorded_invocation(args: &[std::ffi::OsString], cwd: &std::path::Path) -> String {
    args.iter()
        .enumerate()
        .map(|(i, a)| {
            let path = std::path::Path::new(a);
            if i == 0 {
                return path.file_name().unwrap_or(a).to_string_lossy().into_owned();
            }
            match path.strip_prefix(cwd) {
                Ok(inside) if path.is_absolute() && !cwd.as_os_str().is_empty() => {
                    inside.to_string_lossy().into_owned()
                }
                _ => a.to_string_lossy().into_owned(),
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Runs `compare` with these arguments (the first is the program's name), as the binary does.
/// Rollouts run in a thread pool of `--threads` workers made for this call, so a process (the
/// Python binding, a test) may call it many times with different thread counts.
pub fn run<I, T>(args: I) -> Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
    // Recorded in an expert's meta.json as the command that made it.
    let invocation = recorded_invocation(&args, &std::env::current_dir().unwrap_or_default());
    let cli = Cli::try_parse_from(&args)?;
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = cli.threads {
        pool = pool.num_threads(usize::from(threads));
    }
    let pool = pool
        .build()
        .context("setting up the thread pool for --threads")?;
    pool.install(|| run_parsed(cli, &invocation))
}

fn run_parsed(cli: Cli, invocation: &str) -> Result<()> {
    let Some(command) = cli.command else {
        return run_sweeps(&cli.sweep).map(drop);
    };
    refuse_comparison_flags(&cli.sweep)?;
    match command {
        Command::Tasks => tasks_command(),
        Command::Random {
            task,
            episodes,
            seed,
        } => random_command(&task, episodes, seed),
        Command::Plan { sweep, format } => plan_command(&sweep, format),
        Command::Migrate {
            dirs,
            experts,
            assume_current_config,
        } => migrate_command(&dirs, &experts, assume_current_config),
        Command::Report {
            dirs,
            to,
            combined_only,
            protocol_budgets,
            experts,
        } => {
            let written = if combined_only {
                report::Written::CombinedOnly
            } else {
                report::Written::Everything
            };
            let budgets = if protocol_budgets {
                report::Budgets::Protocol
            } else {
                report::Budgets::AsRun
            };
            report_command(&dirs, to, written, budgets, &experts)
        }
        Command::Inspect { runs, out } => inspect_command(&runs, out),
        Command::Energy {
            runs,
            iterations,
            out,
            experts,
        } => energy_command(&runs, &iterations, &out, &experts),
        Command::Expert(args) => expert_command(&args, invocation),
    }
}

/// A subcommand given a comparison flag before its name, which only the comparison takes.
fn refuse_comparison_flags(s: &SweepArgs) -> Result<()> {
    let sweep_flags = [
        ("--task", s.task.is_some()),
        ("--learners", s.learners.is_some()),
        ("--seeds", s.seeds.is_some()),
        ("--trajectories", s.trajectories.is_some()),
        ("--budget", s.budget.is_some()),
        ("--out", s.out.is_some()),
        ("--warm-start", s.warm_start.is_some()),
        ("--set", !s.overrides.is_empty()),
        ("--shard", s.shard.is_some()),
        ("--stop-by", s.stop_by.is_some()),
        ("--checkpoint-every", s.checkpoint_every.is_some()),
        ("--quick", s.quick),
    ];
    if let Some((flag, _)) = sweep_flags.iter().find(|(_, given)| *given) {
        anyhow::bail!(
            "{flag} is a comparison option and goes without a subcommand; a subcommand takes \
             its own after its name: `compare expert --task NAME`"
        );
    }
    Ok(())
}

/// `compare tasks`: every task's dimensions and protocol, one line each.
fn tasks_command() -> Result<()> {
    println!(
        "{:<18} {:<10} {:>4} {:>4} {:>8} {:>8} {:>11} {:>12} {:>5}  trajectories",
        "task", "family", "obs", "act", "horizon", "dt (s)", "budget", "paper budget", "step"
    );
    for name in envs::task_names() {
        let env = envs::make(name)?;
        let s = env.spec();
        let protocol = envs::protocol(name)?;
        let sizes: Vec<String> = protocol
            .dataset_sizes
            .iter()
            .map(usize::to_string)
            .collect();
        println!(
            "{:<18} {:<10} {:>4} {:>4} {:>8} {:>8} {:>11} {:>12} {:>5}  {}",
            s.name,
            format!("{:?}", s.family),
            s.obs_dim,
            s.act_dim,
            s.horizon,
            s.control_dt,
            protocol.budget,
            protocol.paper_budget,
            protocol.demonstration_step,
            sizes.join(",")
        );
    }
    Ok(())
}

/// `compare random`: the uniform-random policy's mean return on `task` (or every task) over
/// `episodes` episodes seeded from `seed`.
fn random_command(task: &str, episodes: usize, seed: u64) -> Result<()> {
    anyhow::ensure!(episodes > 0, "--episodes must be at least 1");
    let end = u64::try_from(episodes)
        .ok()
        .and_then(|n| seed.checked_add(n))
        .with_context(|| {
            format!("--seed {seed} with --episodes {episodes}: episode seeds pass 2^64")
        })?;
    let names = resolve_tasks(task)?;
    println!("uniform-random policy, {episodes} episodes per task, seeds {seed}..{end}");
    println!(
        "{:<18} {:>12} {:>10} {:>10}",
        "task", "mean return", "std", "mean len"
    );
    for name in names {
        let stats =
            imitation::evaluate_random(|| envs::make(name).expect("registered"), episodes, seed)?;
        let mean_len = stats.lengths.iter().sum::<usize>() as f64 / episodes as f64;
        println!(
            "{:<18} {:>12.2} {:>10.2} {:>10.1}",
            name, stats.mean_return, stats.std_return, mean_len
        );
    }
    Ok(())
}

/// `compare plan`: the runs of the grid the comparison flags `sweep` describe.
fn plan_command(sweep: &SweepArgs, format: plan::PlanFormat) -> Result<()> {
    anyhow::ensure!(
        sweep.shard.is_none(),
        "plan: --shard is the sweep's: the plan lists every run of the grid with its index, and \
         `compare --shard K/N` runs the runs whose index is K mod N"
    );
    anyhow::ensure!(
        sweep.stop_by.is_none(),
        "plan: --stop-by is the sweep's: the plan lists every run, with its estimated CPU seconds"
    );
    anyhow::ensure!(
        sweep.checkpoint_every.is_none(),
        "plan: --checkpoint-every is the sweep's: the plan runs nothing"
    );
    let grid = grid_cells(sweep)?;
    plan::print_runs(&grid.cells, &sweep.experts, format, &sweep.costs_from)
}

/// `compare migrate`: the run files under `dirs` brought to the current format where they
/// check out against the experts in `experts`, and a line on each file left as it is.
fn migrate_command(
    dirs: &[std::path::PathBuf],
    experts: &std::path::Path,
    assume_current_config: bool,
) -> Result<()> {
    let done = migrate::migrate(dirs, experts, assume_current_config)?;
    for (path, why) in &done.refused {
        println!("left as it is: {}: {why}", path.display());
    }
    println!(
        "{} run files migrated to format {}, {} already current, {} left as they are",
        done.stamped.len(),
        run_file::FIRST_SCORED_FORMAT,
        done.current,
        done.refused.len()
    );
    Ok(())
}

/// `compare energy`: the runs' reward models drawn at some iterations.
fn energy_command(
    paths: &[std::path::PathBuf],
    iterations: &[usize],
    out: &std::path::Path,
    experts: &std::path::Path,
) -> Result<()> {
    let runs = paths
        .iter()
        .map(|path| {
            let bytes =
                std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
            let run = run_file::RunResult::from_json(&bytes)
                .with_context(|| path.display().to_string())?;
            Ok((path.display().to_string(), run))
        })
        .collect::<Result<Vec<_>>>()?;
    energy::draw_energy(&runs, iterations, experts, out)?;
    println!("wrote {}.svg and .png", out.display());
    Ok(())
}

/// `compare inspect`: the runs' diagnostics drawn, by default beside the first of them.
fn inspect_command(paths: &[std::path::PathBuf], out: Option<std::path::PathBuf>) -> Result<()> {
    let runs = inspect::read_runs(paths)?;
    let one_file = paths.len() == 1 && paths[0].is_file();
    let name_each = out.is_none() && !one_file;
    let out = out.unwrap_or_else(|| {
        let first = &paths[0];
        let cell = match first.is_dir() {
            true if first.ends_with("runs") => first.parent().unwrap_or(first).to_path_buf(),
            true => first.clone(),
            false => {
                let runs = first.parent().unwrap_or(std::path::Path::new("."));
                runs.parent().unwrap_or(runs).to_path_buf()
            }
        };
        // A single run's figure is named after it; a folder's after each learner.
        let name = match one_file {
            true => format!(
                "inspect-{}",
                first.file_stem().and_then(|s| s.to_str()).unwrap_or("run")
            ),
            false => "inspect".to_owned(),
        };
        cell.join(name)
    });
    let done = inspect::inspect(&runs, &out, name_each)?;
    for written in &done.written {
        println!("wrote {}.svg and .png", written.display());
    }
    if !done.left_out.is_empty() {
        println!(
            "left out {} run(s) written before run files kept diagnostics (format 3), e.g. {}",
            done.left_out.len(),
            done.left_out[0].display()
        );
    }
    Ok(())
}

/// `compare report`: the results merged from `dirs`, written to `to` (which may be left out
/// with one directory, the one written to).
fn report_command(
    dirs: &[std::path::PathBuf],
    to: Option<std::path::PathBuf>,
    written: report::Written,
    budgets: report::Budgets,
    experts: &std::path::Path,
) -> Result<()> {
    let to = match (to, dirs) {
        (Some(to), _) => to,
        (None, [one]) => one.clone(),
        (None, _) => anyhow::bail!(
            "report: with several directories, say where to write the merged results: --to DIR"
        ),
    };
    report::report(dirs, experts, &to, written, budgets)?;
    println!("results: {}", to.display());
    Ok(())
}

/// `compare expert`: an expert trained for `args.task` (or every task), recording
/// `invocation` as the command that made it.
fn expert_command(args: &ExpertArgs, invocation: &str) -> Result<()> {
    let ExpertArgs {
        task,
        seed,
        iterations,
        entropy_coef,
        batch,
        trpo,
        experts,
    } = args;
    for name in resolve_tasks(task)? {
        let spec = envs::make(name)?.spec().clone();
        let recipe = expert_recipe(&spec, *iterations, *entropy_coef, *batch)?;
        let options = experts::TrainOptions {
            seed: *seed,
            force_trpo: *trpo,
            experts_dir: experts.clone(),
            command: invocation.to_owned(),
        };
        let meta = experts::train_expert(name, &recipe, &options)?;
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
    Ok(())
}

/// The most environment steps `compare expert --batch` takes per TRPO iteration, 20 times the
/// locomotion protocol's 50,000: an iteration's observations, actions, returns and advantages
/// are held at once (some 300 bytes a step on Humanoid, so a million steps are some 300 MB).
const MAX_BATCH: usize = 1_000_000;

/// The expert recipe of `spec`'s task with `compare expert`'s `--iterations`, `--entropy-coef`
/// and `--batch`, each checked under its flag's name.
fn expert_recipe(
    spec: &envs::EnvSpec,
    iterations: Option<usize>,
    entropy_coef: Option<f64>,
    batch: Option<usize>,
) -> Result<experts::Recipe> {
    let mut recipe = experts::recipe(spec)?;
    if let Some(n) = iterations {
        anyhow::ensure!(n > 0, "--iterations must be at least 1");
        recipe.max_iterations = n;
    }
    if let Some(c) = entropy_coef {
        anyhow::ensure!(
            c.is_finite() && c >= 0.0,
            "--entropy-coef must be a non-negative number"
        );
        recipe.trpo.entropy_coef = c;
    }
    if let Some(n) = batch {
        anyhow::ensure!(
            n >= recipe.num_envs,
            "--batch must be at least {} (one step per environment copy)",
            recipe.num_envs
        );
        anyhow::ensure!(
            n <= MAX_BATCH,
            "--batch must be at most {MAX_BATCH} steps per iteration (20 times the locomotion \
             protocol's 50,000): an iteration's steps are held in memory at once"
        );
        recipe.steps_per_iteration = n;
    }
    Ok(recipe)
}

/// `all` or one registered name; an unknown name lists the valid ones.
fn resolve_tasks(task: &str) -> Result<Vec<&'static str>> {
    if task == "all" {
        return Ok(envs::task_names());
    }
    let env = envs::make(task).with_context(|| format!("--task {task}"))?;
    Ok(vec![env.spec().name])
}

/// `all`, one registered name, or a comma-separated list of names (each once), in the paper's
/// order. `all` stands alone: inside a list it would either repeat the tasks named beside it
/// or, read as one name, stand for the first task only.
fn resolve_task_list(task: &str) -> Result<Vec<&'static str>> {
    if task.trim() == "all" {
        return resolve_tasks("all");
    }
    let mut names = Vec::new();
    for t in task.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        anyhow::ensure!(
            t != "all",
            "--task {task}: `all` stands alone (every task with an expert); to run some tasks, \
             name each of them"
        );
        let name = resolve_tasks(t)?[0];
        anyhow::ensure!(!names.contains(&name), "--task names `{name}` twice");
        names.push(name);
    }
    anyhow::ensure!(
        !names.is_empty(),
        "--task is empty; `compare tasks` lists the tasks"
    );
    // The registry's order is the paper's: results and sheets follow it whatever the order given.
    let order = envs::task_names();
    names.sort_by_key(|n| order.iter().position(|o| o == n));
    Ok(names)
}

/// A comparison's grid: its cells, each task's directory, and the directory of the whole.
struct Grid {
    cells: Vec<settings::Cell>,
    task_dirs: Vec<(&'static str, std::path::PathBuf)>,
    root: std::path::PathBuf,
    several: bool,
}

/// The comparison itself: the grid the flags describe, run (or one shard of it), and its
/// results written task by task and as a whole; returns the combined summary, or nothing for a
/// shard (which writes run files alone).
fn run_sweeps(args: &SweepArgs) -> Result<Option<summary::GridSummary>> {
    let grid = grid_cells(args)?;
    let pacing = run::Pacing {
        stop_by: args.stop_by,
        checkpoint_every: args
            .checkpoint_every
            .map_or(run::Pacing::default().checkpoint_every, |every| every.0),
    };
    if let Some(shard) = args.shard {
        run::run_shard(&grid.cells, &args.experts, shard, &args.costs_from, pacing)?;
        return Ok(None);
    }
    let summaries = run::run_grid(&grid.cells, &args.experts, &args.costs_from, pacing)?;
    let tasks = write_task_grids(&grid, &summaries)?;
    let combined = grid::write_grid(&grid.root, tasks, Vec::new())?;
    grid::print_aggregate(&combined.aggregate);
    println!(
        "results: {} (summary.json, table.md, claims.md, figure2.png, aggregate.png; one folder per dataset size)",
        grid.root.display()
    );
    Ok(Some(combined))
}

/// Each task's comparisons, smallest dataset first, printed and (for a grid of several tasks)
/// written to the task's own directory.
fn write_task_grids(grid: &Grid, summaries: &[summary::Summary]) -> Result<Vec<summary::TaskGrid>> {
    let mut tasks = Vec::new();
    for (name, task_out) in &grid.task_dirs {
        let mut sizes: Vec<summary::Summary> = summaries
            .iter()
            .filter(|s| s.task == *name)
            .cloned()
            .collect();
        sizes.sort_by_key(|s| s.trajectories);
        for summary in &sizes {
            summary::print_table(summary);
        }
        let task = summary::TaskGrid {
            task: (*name).to_owned(),
            sizes,
        };
        if grid.several {
            grid::write_grid(task_out, vec![task.clone()], Vec::new())?;
        }
        tasks.push(task);
    }
    Ok(tasks)
}

/// The grid the comparison flags describe, checked (flags, task names, dataset sizes): one
/// cell per task and dataset size, each task in its own directory when there are several.
fn grid_cells(args: &SweepArgs) -> Result<Grid> {
    let Some(task) = &args.task else {
        anyhow::bail!(
            "say which task to compare: --task NAME (or a list, or --task all); `compare tasks` lists them"
        );
    };
    let learners = match &args.learners {
        Some(list) => Some(settings::learner_list(list)?),
        None => None,
    };
    check_dataset_sizes(args.trajectories.as_deref())?;
    let all = task.trim() == "all";
    let names = resolve_task_list(task)?;
    let several = names.len() > 1;
    let root = match (&args.out, several) {
        (Some(out), _) => out.clone(),
        (None, true) => "results".into(),
        (None, false) => settings::default_out(names[0]),
    };
    let mut grid = Grid {
        cells: Vec::new(),
        task_dirs: Vec::new(),
        root,
        several,
    };
    for name in names {
        // `--task all` compares every task that has an expert and says which it skipped; a
        // named task without one is an error (naming the file) before anything runs.
        if all && !imitation::Expert::is_present(&args.experts.join(name)) {
            println!(
                "{name}: skipped, no expert in {} (train one: compare expert --task {name})",
                args.experts.join(name).display()
            );
            continue;
        }
        let spec = envs::make(name)?.spec().clone();
        let settings = task_settings(&spec, args, learners.as_deref())?;
        let sizes = match &args.trajectories {
            Some(sizes) => sizes.clone(),
            None if all => envs::protocol(spec.name)?.dataset_sizes.to_vec(),
            None => vec![settings.trajectories],
        };
        let task_out = if several {
            grid.root.join(name)
        } else {
            grid.root.clone()
        };
        for trajectories in sizes {
            grid.cells.push(settings::Cell {
                settings: settings::SweepSettings {
                    trajectories,
                    ..settings.clone()
                },
                out: settings::cell_dir(&task_out, trajectories),
            });
        }
        grid.task_dirs.push((name, task_out));
    }
    anyhow::ensure!(
        !grid.cells.is_empty(),
        "--task all: no task has an expert in {}",
        args.experts.display()
    );
    Ok(grid)
}

/// `--trajectories`, if given: positive counts, each once.
fn check_dataset_sizes(sizes: Option<&[usize]>) -> Result<()> {
    let Some(sizes) = sizes else {
        return Ok(());
    };
    anyhow::ensure!(
        !sizes.is_empty() && !sizes.contains(&0),
        "--trajectories takes positive counts, e.g. --trajectories 1,4,7,10"
    );
    let mut sorted = sizes.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    anyhow::ensure!(
        sorted.len() == sizes.len(),
        "--trajectories names a count twice: {sizes:?}"
    );
    Ok(())
}

/// One task's settings: its protocol's defaults, `--quick`'s smoke-run sizes, then each flag
/// given (the learners already checked).
fn task_settings(
    spec: &envs::EnvSpec,
    args: &SweepArgs,
    learners: Option<&[learners::LearnerName]>,
) -> Result<settings::SweepSettings> {
    let mut settings = settings::SweepSettings::defaults(spec)?;
    if args.quick {
        settings.seeds = 2;
        settings.budget = if spec.family == envs::TaskFamily::Basic {
            50_000
        } else {
            200_000
        };
        settings.eval_every = 2;
        settings.curve_episodes = 5;
    }
    if let Some(l) = learners {
        settings.learners = l.to_vec();
    }
    if let Some(n) = args.seeds {
        settings.seeds = n;
    }
    if let Some(b) = args.budget {
        settings.budget = b;
    }
    if let Some(w) = args.warm_start {
        settings.warm_start = w;
    }
    settings.overrides = args.overrides.clone();
    Ok(settings)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_expert_records_its_command_without_this_machine_s_paths() {
        // An absolute checkout somewhere on this machine, built at run time.
        let cwd = std::env::temp_dir().join("ebgail-rs");
        let args: Vec<std::ffi::OsString> = vec![
            cwd.join("target/release/compare").into(),
            "expert".into(),
            "--task".into(),
            "hopper".into(),
            "--experts".into(),
            cwd.join("experts").into(),
        ];
        let cwd = cwd.as_path();
        assert_eq!(
            recorded_invocation(&args, cwd),
            "compare expert --task hopper --experts experts"
        );
    }
}
