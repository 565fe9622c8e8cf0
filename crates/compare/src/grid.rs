//! A grid's combined results: every dataset size of every task in one `summary.json`, the
//! statistics across them, and the paper's Figure 2 as one sheet.
//!
//! Mean ± std over a handful of seeds cannot carry a claim that one learner beats another
//! (on the double pendulum GAIL scored 0.988 on seeds 0-4 and 0.30 on seed 5). So each
//! comparison reports the interquartile mean (IQM) with a 95% bootstrap interval over seeds,
//! and across all comparisons each learner gets the IQM of its scaled scores with a stratified
//! bootstrap interval and EB-GAIL the probability of improvement over every other learner,
//! as Agarwal et al. (2021) recommend and `rliable` computes (see the `stats` crate).

use std::path::Path;

use anyhow::{Context, Result};

use crate::figure::write_figure;
use crate::learners::{self, LearnerName};
use crate::run_file::RunResult;
use crate::settings::Cell;
use crate::summary::{
    Aggregate, AggregateLearner, AggregateSpeed, GridSummary, Improvement, LearnerSummary, LeftOut,
    Summary, TaskGrid, learners_in, summary_csv,
};
use imitation::write_atomically;

/// How far a mean learning curve may move over the last fifth of the budget for the learner to
/// count as having reached its plateau (the Figure-2 issue's criterion).
const PLATEAU_TOLERANCE: f64 = 0.03;

/// The learner whose improvement over the others the aggregate reports: the paper's.
const OURS: LearnerName = LearnerName::Ebgail;

/// An IQM at or above this counts as expert level in the claims table (the scale puts the
/// expert at 1 and the random policy at 0).
const EXPERT_LEVEL: f64 = 0.9;

/// The smallest IQM difference the claims table calls ahead or behind: a probability of
/// improvement counts every difference, and on tasks where every learner scores 1.00 the
/// fourth decimal (a cart-pole return of 499.95 against 500) would otherwise decide.
const SMALLEST_GAP: f64 = 0.01;

/// The aggregate statistics of `tasks`' comparisons.
///
/// # Errors
/// If a learner's scores hold a NaN (the `stats` crate refuses them).
pub fn aggregate(tasks: &[TaskGrid]) -> Result<Aggregate> {
    let bootstrap = stats::Bootstrap::default();
    let comparisons: Vec<&Summary> = tasks.iter().flat_map(|t| &t.sizes).collect();
    let names = learners_in(comparisons.iter().copied());
    // One stratum per comparison the learner has scores in.
    let strata = |name: LearnerName| -> Vec<Vec<f64>> {
        comparisons
            .iter()
            .filter_map(|s| s.learners.iter().find(|l| l.name == name))
            .filter(|l| !l.scores.is_empty())
            .map(|l| l.scores.clone())
            .collect()
    };
    let mut learners = Vec::new();
    for &name in &names {
        let mine = strata(name);
        if mine.is_empty() {
            continue;
        }
        learners.push(AggregateLearner {
            name,
            comparisons: mine.len(),
            runs: mine.iter().map(Vec::len).sum(),
            iqm: bootstrap
                .iqm(&mine)
                .with_context(|| format!("the IQM of {name}'s scaled scores"))?,
        });
    }
    let improvement = improvements(&comparisons, &names, &bootstrap, ">", |s, name| {
        Some(scored(s, name)?.scores.clone())
    })?;
    let (speed, sooner) = aggregate_speed(&comparisons, &names, &bootstrap)?;
    Ok(Aggregate {
        comparisons: comparisons.len(),
        resamples: bootstrap.resamples,
        confidence: bootstrap.confidence,
        seed: bootstrap.seed,
        learners,
        improvement,
        speed,
        sooner,
    })
}

/// Each learner's speed across `comparisons`, and the probability that EB-GAIL reaches expert
/// level sooner than each other learner, over the comparisons where both have curves.
fn aggregate_speed(
    comparisons: &[&Summary],
    names: &[LearnerName],
    bootstrap: &stats::Bootstrap,
) -> Result<(Vec<AggregateSpeed>, Vec<Improvement>)> {
    let speeds = |name: LearnerName| -> Vec<(u64, &crate::speed::Speed)> {
        comparisons
            .iter()
            .filter_map(|s| Some((s.budget, timed(s, name)?)))
            .collect()
    };
    let mut out = Vec::new();
    for &name in names {
        let mine = speeds(name);
        if mine.is_empty() {
            continue;
        }
        let auc: Vec<Vec<f64>> = mine.iter().map(|(_, s)| s.auc.clone()).collect();
        let fractions: Vec<Vec<f64>> = mine.iter().map(|(b, s)| s.budget_fractions(*b)).collect();
        out.push(AggregateSpeed {
            name,
            runs: auc.iter().map(Vec::len).sum(),
            reached: mine.iter().map(|(_, s)| s.reached()).sum(),
            auc: bootstrap
                .iqm(&auc)
                .with_context(|| format!("the IQM of {name}'s curve areas"))?,
            budget_to_expert: bootstrap
                .iqm(&fractions)
                .with_context(|| format!("the IQM of {name}'s steps to expert level"))?,
        });
    }
    let sooner = improvements(comparisons, names, bootstrap, "sooner than", |s, name| {
        Some(timed(s, name)?.sooner_keys(s.budget))
    })?;
    Ok((out, sooner))
}

/// `P(EB-GAIL > X)` for every other learner X of `names`, over the comparisons where both
/// have per-seed `values` (larger is better); `relation` names it in errors.
fn improvements(
    comparisons: &[&Summary],
    names: &[LearnerName],
    bootstrap: &stats::Bootstrap,
    relation: &str,
    values: impl Fn(&Summary, LearnerName) -> Option<Vec<f64>>,
) -> Result<Vec<Improvement>> {
    let mut out = Vec::new();
    if !names.contains(&OURS) {
        return Ok(out);
    }
    for &other in names.iter().filter(|&&n| n != OURS) {
        // Only the comparisons where both learners have runs.
        let (ours, theirs): (Vec<Vec<f64>>, Vec<Vec<f64>>) = comparisons
            .iter()
            .filter_map(|s| Some((values(s, OURS)?, values(s, other)?)))
            .unzip();
        if ours.is_empty() {
            continue;
        }
        out.push(Improvement {
            learner: OURS,
            over: other,
            comparisons: ours.len(),
            probability: bootstrap
                .probability_of_improvement(&ours, &theirs)
                .with_context(|| format!("P({OURS} {relation} {other})"))?,
        });
    }
    Ok(out)
}

/// `name`'s speed in a comparison, if it has runs with curves there.
fn timed(s: &Summary, name: LearnerName) -> Option<&crate::speed::Speed> {
    scored(s, name)?.speed.as_ref()
}

/// A comparison's budget beside GAIL's pipeline's for the task: `5M of 25M` (the budget alone
/// for a task the registry does not know).
fn budget_cell(task: &str, budget: u64) -> String {
    let ours = crate::figure::steps_label(budget);
    match envs::protocol(task) {
        Ok(p) => format!("{ours} of {}", crate::figure::steps_label(p.paper_budget)),
        Err(_) => ours,
    }
}

/// `summary.json`, `summary.csv` and the two figures of one cell.
pub fn write_cell(cell: &Cell, summary: &Summary, results: &[RunResult]) -> Result<()> {
    let out = &cell.out;
    let path = out.join("summary.json");
    write_atomically(&path, serde_json::to_string_pretty(summary)?.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    let path = out.join("summary.csv");
    write_atomically(&path, summary_csv(summary).as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    let settings = &cell.settings;
    let curves =
        crate::figure::curves_svg(&settings.task, settings.budget, &settings.learners, results);
    write_figure(out, "scores", &crate::figure::scores_svg(summary))?;
    write_figure(out, "curves", &curves)
}

/// Writes `root/summary.json`, the tables as Markdown `root/table.md`, the paper's claim task
/// by task as `root/claims.md` ([`claims_markdown`]), the aggregate and the verdict alone as
/// `root/aggregate.md` and `root/verdict.md` (the README's headline), the Figure-2 sheet `root/figure2.svg`/`.png` and the aggregate
/// plot `root/aggregate.svg`/`.png`, and returns the summary.
pub fn write_grid(
    root: &Path,
    tasks: Vec<TaskGrid>,
    left_out: Vec<LeftOut>,
) -> Result<GridSummary> {
    let summary = GridSummary {
        aggregate: aggregate(&tasks)?,
        tasks,
        left_out,
    };
    let path = root.join("summary.json");
    write_atomically(&path, serde_json::to_string_pretty(&summary)?.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    let path = root.join("table.md");
    write_atomically(&path, markdown_table(&summary).as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    let path = root.join("claims.md");
    write_atomically(&path, claims_markdown(&summary)?.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    for (name, text) in [
        ("aggregate.md", aggregate_markdown(&summary.aggregate)),
        ("verdict.md", verdict(&summary)),
    ] {
        let path = root.join(name);
        write_atomically(&path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    write_figure(root, "figure2", &crate::figure::figure2_svg(&summary.tasks))?;
    write_figure(
        root,
        "aggregate",
        &crate::figure::aggregate_svg(&summary.aggregate),
    )?;
    Ok(summary)
}

/// The aggregate table printed at the end of a grid.
pub fn print_aggregate(a: &Aggregate) {
    let pct = 100.0 * a.confidence;
    println!(
        "across {} comparisons: IQM of scaled scores [{pct:.0}% stratified-bootstrap interval, {} resamples]",
        match a.comparisons {
            1 => "1 comparison".to_owned(),
            n => format!("all {n} comparisons"),
        },
        a.resamples
    );
    for l in &a.learners {
        println!(
            "  {:<8} {:>7.3} [{:.3}, {:.3}]  ({} runs in {} comparisons)",
            l.name, l.iqm.point, l.iqm.lo, l.iqm.hi, l.runs, l.comparisons
        );
    }
    for i in &a.improvement {
        println!(
            "  P({} > {}) = {:.3} [{:.3}, {:.3}]  ({} comparisons)",
            i.learner,
            i.over,
            i.probability.point,
            i.probability.lo,
            i.probability.hi,
            i.comparisons
        );
    }
    for i in &a.sooner {
        println!(
            "  P({} reaches {} sooner than {}) = {:.3} [{:.3}, {:.3}]  ({} comparisons)",
            i.learner,
            crate::speed::EXPERT_LEVEL,
            i.over,
            i.probability.point,
            i.probability.lo,
            i.probability.hi,
            i.comparisons
        );
    }
}

/// The grid as Markdown: per task and dataset size each learner's IQM over seeds with its 95%
/// interval, then the aggregate rows (what the README shows).
pub fn markdown_table(g: &GridSummary) -> String {
    let names = learners_in(g.tasks.iter().flat_map(|t| &t.sizes));
    let pct = 100.0 * g.aggregate.confidence;
    let mut out = format!(
        "Scaled score (expert 1, random 0): IQM over seeds [{pct:.0}% bootstrap interval].\n\n\
         | task | trajectories | budget of GAIL's | seeds | {} |\n|---|---|---|---|{}\n",
        learners::joined(&names, " | "),
        "---|".repeat(names.len())
    );
    for t in &g.tasks {
        for s in &t.sizes {
            let seeds = s.learners.iter().map(|l| l.scores.len()).max().unwrap_or(0);
            let cells: Vec<String> = names
                .iter()
                .map(|&n| match s.learners.iter().find(|l| l.name == n) {
                    Some(l) => {
                        let score = match l.iqm {
                            Some(i) => interval_cell(i),
                            None => format!("{:.2}", l.mean),
                        };
                        // A learner still short of the comparison's seeds says so.
                        match l.scores.len() {
                            n if n < seeds => format!("{score} ({n} of {seeds} seeds)"),
                            _ => score,
                        }
                    }
                    None => "-".to_owned(),
                })
                .collect();
            out += &format!(
                "| `{}` | {} | {} | {seeds} | {} |\n",
                t.task,
                s.trajectories,
                budget_cell(&t.task, s.budget),
                cells.join(" | ")
            );
        }
    }
    out += &improvements_markdown(g, &names);
    out += "\nPlateau check: an adversarial learner whose seeds' mean learning curve moved by 0.03 \
            or more over the last fifth of the budget was still changing when the budget ran out.\n\n";
    let mut moving = Vec::new();
    for t in &g.tasks {
        for s in &t.sizes {
            for l in &s.learners {
                if let Some(c) = l.last_fifth_change.filter(|c| c.abs() >= PLATEAU_TOLERANCE) {
                    moving.push(format!(
                        "`{}` ({} traj.) {}: {c:+.3}",
                        t.task, s.trajectories, l.name
                    ));
                }
            }
        }
    }
    if moving.is_empty() {
        out += "Every adversarial learner's curve had flattened (moved less than 0.03).\n";
    } else {
        out += &format!("Still moving: {}.\n", moving.join("; "));
    }
    out += &left_out_markdown(&g.left_out);
    out += "\n";
    out += &aggregate_markdown(&g.aggregate);
    out
}

/// P(EB-GAIL > X) on every comparison, X each other learner of `names`, with `claims.md`'s
/// reading of it: the per-size view of what the claims table states at the largest size.
fn improvements_markdown(g: &GridSummary, names: &[LearnerName]) -> String {
    let others: Vec<LearnerName> = names.iter().copied().filter(|&n| n != OURS).collect();
    let rows: Vec<String> = g
        .tasks
        .iter()
        .flat_map(|t| t.sizes.iter().map(move |s| (t, s)))
        .filter(|(_, s)| !s.improvements.is_empty())
        .map(|(t, s)| {
            let cells: Vec<String> = others
                .iter()
                .map(|&other| {
                    let found = s.improvements.iter().find(|i| i.over == other);
                    match (found, scored(s, OURS), scored(s, other)) {
                        (Some(i), Some(mine), Some(theirs)) => {
                            let verdict = Verdict::of(i.probability, iqm_of(mine) - iqm_of(theirs));
                            format!("{} {}", interval_cell(i.probability), verdict.as_str())
                        }
                        _ => "-".to_owned(),
                    }
                })
                .collect();
            format!(
                "| `{}` | {} | {} |\n",
                t.task,
                s.trajectories,
                cells.join(" | ")
            )
        })
        .collect();
    if rows.is_empty() || others.is_empty() {
        return String::new();
    }
    format!(
        "\nP({OURS} > X) on each comparison's final scores [95% bootstrap interval over seeds], \
         read as in `claims.md` (ahead: the interval above 1/2 and the IQMs at least {SMALLEST_GAP} \
         apart; behind: the mirror; else level):\n\n\
         | task | trajectories | {} |\n|---|---|{}\n{}",
        others
            .iter()
            .map(|n| format!("P({OURS} > {n})"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(others.len()),
        rows.concat()
    )
}

/// The runs a report left out, one line per task and learner: which sizes, how many runs, why.
fn left_out_markdown(left_out: &[LeftOut]) -> String {
    if left_out.is_empty() {
        return String::new();
    }
    let mut groups: Vec<(&str, LearnerName, &str, Vec<usize>, usize)> = Vec::new();
    for l in left_out {
        match groups
            .iter_mut()
            .find(|g| g.0 == l.task && g.1 == l.learner && g.2 == l.why)
        {
            Some(g) => {
                g.3.push(l.trajectories);
                g.4 += l.runs;
            }
            None => groups.push((&l.task, l.learner, &l.why, vec![l.trajectories], l.runs)),
        }
    }
    let lines: Vec<String> = groups
        .iter()
        .map(|(task, learner, why, sizes, runs)| {
            let sizes: Vec<String> = sizes.iter().map(usize::to_string).collect();
            format!(
                "`{task}` {learner} at {} ({runs} runs, {why})",
                sizes.join(", ")
            )
        })
        .collect();
    format!(
        "\nLeft out until rerun ({} runs; an *older config* is a learner config that today's \
         defaults no longer give, an *older budget* one the task's protocol no longer sets): {}.\n",
        left_out.iter().map(|l| l.runs).sum::<usize>(),
        lines.join("; ")
    )
}

/// The aggregate as Markdown: each learner's IQM across the grid with P(EB-GAIL > learner),
/// then the learning speed ([`speed_table`]). The README shows it as `aggregate.md`.
pub fn aggregate_markdown(a: &Aggregate) -> String {
    let pct = 100.0 * a.confidence;
    let mut out = format!(
        "Across {} (stratified bootstrap, {} resamples). Each learner's IQM is \
         over the comparisons it ran in, P(EB-GAIL > learner) over those both ran in (their \
         number in parentheses), so learners with fewer comparisons are not directly \
         comparable by IQM:\n\n| learner | comparisons | IQM [{pct:.0}% CI] | runs | P(EB-GAIL > learner) [{pct:.0}% CI] |\n|---|---|---|---|---|\n",
        match a.comparisons {
            1 => "1 comparison".to_owned(),
            n => format!("all {n} comparisons"),
        },
        a.resamples
    );
    for l in &a.learners {
        let p = a
            .improvement
            .iter()
            .find(|i| i.over == l.name)
            .map_or("-".to_owned(), |i| {
                format!("{} ({})", interval_cell(i.probability), i.comparisons)
            });
        out += &format!(
            "| {} | {} | {:.3} [{:.3}, {:.3}] | {} | {p} |\n",
            l.name, l.comparisons, l.iqm.point, l.iqm.lo, l.iqm.hi, l.runs
        );
    }
    out += &speed_table(a);
    out
}

/// The aggregate's speed as Markdown: per learner with a curve, the IQM of its curve areas and
/// of its steps to expert level (a fraction of the budget), and P(EB-GAIL sooner than it).
fn speed_table(a: &Aggregate) -> String {
    if a.speed.is_empty() {
        return String::new();
    }
    let pct = 100.0 * a.confidence;
    let level = crate::speed::EXPERT_LEVEL;
    let mut out = format!(
        "\nLearning speed across the comparisons with curves (every learner but BC, which takes no \
         environment steps): the area under the curve is the mean scaled score over a run's \
         evaluation points; steps to {level} are those from which the score stays at or above \
         {level}, as a fraction of the budget, a run that never gets there counted at the budget \
         (so the IQM is a lower bound for slow learners).\n\n\
         | learner | area under the curve, IQM [{pct:.0}% CI] | steps to {level} / budget, IQM [{pct:.0}% CI] | runs reaching {level} | P(EB-GAIL sooner) [{pct:.0}% CI] |\n|---|---|---|---|---|\n"
    );
    for l in &a.speed {
        let p = a
            .sooner
            .iter()
            .find(|i| i.over == l.name)
            .map_or("-".to_owned(), |i| {
                format!("{} ({})", interval_cell(i.probability), i.comparisons)
            });
        out += &format!(
            "| {} | {} | {} | {} of {} | {p} |\n",
            l.name,
            interval_cell(l.auc),
            interval_cell(l.budget_to_expert),
            l.reached,
            l.runs
        );
    }
    out
}

/// An interval as the tables print it: `0.95 [0.94, 0.97]`.
fn interval_cell(i: stats::Interval) -> String {
    format!("{:.2} [{:.2}, {:.2}]", i.point, i.lo, i.hi)
}

/// `name`'s entry in a comparison, if it has scores there.
fn scored(s: &Summary, name: LearnerName) -> Option<&LearnerSummary> {
    s.learners
        .iter()
        .find(|l| l.name == name && !l.scores.is_empty())
}

/// A learner's IQM over seeds: the summary's own, or computed for summaries written without it.
fn iqm_of(l: &LearnerSummary) -> f64 {
    l.iqm.map_or_else(|| stats::iqm(&l.scores), |i| i.point)
}

/// Where EB-GAIL stands against another learner in the claims table.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Verdict {
    Ahead,
    Behind,
    Level,
}

impl Verdict {
    /// From `P(EB-GAIL > X)` and the IQM gap `EB-GAIL - X` (see [`claims_table`]).
    fn of(p: stats::Interval, gap: f64) -> Self {
        if p.lo > 0.5 && gap >= SMALLEST_GAP {
            Verdict::Ahead
        } else if p.hi < 0.5 && -gap >= SMALLEST_GAP {
            Verdict::Behind
        } else {
            Verdict::Level
        }
    }

    /// From `P(EB-GAIL > X)` alone, for the aggregate: across tasks the IQMs of saturated
    /// scores say little, the probability's interval says which way the pairs of runs lean.
    fn of_probability(p: stats::Interval) -> Self {
        Self::of(p, if p.point >= 0.5 { 1.0 } else { -1.0 })
    }

    fn as_str(self) -> &'static str {
        match self {
            Verdict::Ahead => "ahead",
            Verdict::Behind => "behind",
            Verdict::Level => "level",
        }
    }
}

/// The paper's claim, task by task: "EB-GAIL reaches expert level on every task and beats the
/// others", read from the numbers alone so that no sentence about it is written by hand.
///
/// Per task: the dataset sizes at which EB-GAIL's IQM is at expert level, and at the largest
/// size it ran, the probability that an EB-GAIL run outscores a run of each other learner
/// (`P(EB-GAIL > X)`, the Mann-Whitney statistic `rliable` reports) with its bootstrap interval
/// over seeds. EB-GAIL is *ahead* of X when that interval lies above 1/2 and its IQM exceeds X's
/// by at least [`SMALLEST_GAP`], *behind* in the mirror case, and *level* otherwise.
///
/// # Errors
/// If a learner's scores hold a NaN (the `stats` crate refuses them).
pub fn claims_table(tasks: &[TaskGrid]) -> Result<String> {
    let pct = 100.0 * stats::Bootstrap::default().confidence;
    let others: Vec<LearnerName> = learners_in(tasks.iter().flat_map(|t| &t.sizes))
        .into_iter()
        .filter(|&n| n != OURS)
        .collect();
    let mut out = format!(
        "| task | EB-GAIL at expert level (IQM >= {EXPERT_LEVEL}) | trajectories | budget of GAIL's | EB-GAIL | {} | ahead of all? |\n|---|---|---|---|---|{}---|\n",
        others
            .iter()
            .map(|n| format!("P(EB-GAIL > {})", n.display_name()))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(others.len())
    );
    let mut rows = 0;
    for t in tasks {
        let sizes: Vec<(&Summary, &LearnerSummary)> = t
            .sizes
            .iter()
            .filter_map(|s| Some((s, scored(s, OURS)?)))
            .collect();
        let Some(&(largest, mine)) = sizes.last() else {
            continue;
        };
        rows += 1;
        let at_expert: Vec<String> = sizes
            .iter()
            .filter(|(_, l)| iqm_of(l) >= EXPERT_LEVEL)
            .map(|(s, _)| s.trajectories.to_string())
            .collect();
        let all: Vec<String> = sizes
            .iter()
            .map(|(s, _)| s.trajectories.to_string())
            .collect();
        let expert = match at_expert.len() {
            0 => format!("no (at {})", all.join(", ")),
            n if n == all.len() && n == 1 => "yes".to_owned(),
            n if n == all.len() => format!("yes, at every size ({})", all.join(", ")),
            _ => format!("at {} of {}", at_expert.join(", "), all.join(", ")),
        };
        let own = mine
            .iqm
            .map_or_else(|| format!("{:.2}", iqm_of(mine)), interval_cell);
        let mut ahead_of_all = true;
        let mut cells = Vec::new();
        for &other in &others {
            let Some(theirs) = scored(largest, other) else {
                cells.push("-".to_owned());
                ahead_of_all = false;
                continue;
            };
            let p = largest.improvement_of_ebgail_over(other).with_context(|| {
                format!(
                    "{} at {} trajectories: P({OURS} > {other}) has no bootstrap interval",
                    t.task, largest.trajectories
                )
            })?;
            let verdict = Verdict::of(p, iqm_of(mine) - iqm_of(theirs));
            ahead_of_all &= verdict == Verdict::Ahead;
            let seeds = match theirs.scores.len() {
                n if n < mine.scores.len() => format!(", {n} seeds"),
                _ => String::new(),
            };
            cells.push(format!(
                "{} {} ({:.2}{seeds})",
                interval_cell(p),
                verdict.as_str(),
                iqm_of(theirs)
            ));
        }
        out += &format!(
            "| `{}` | {expert} | {} | {} | {own} ({} seeds) | {} | {} |\n",
            t.task,
            largest.trajectories,
            budget_cell(&t.task, largest.budget),
            mine.scores.len(),
            cells.join(" | "),
            if ahead_of_all { "yes" } else { "no" }
        );
    }
    if rows == 0 {
        return Ok("No comparison with EB-GAIL yet.\n".to_owned());
    }
    out += &format!(
        "\nP(EB-GAIL > X) at the largest dataset size EB-GAIL ran: the chance that one of its runs \
         outscores one of X's (ties count half), with its {pct:.0}% bootstrap interval over seeds; \
         X's IQM in parentheses. *Ahead* means the interval lies above 1/2 and the IQMs differ by \
         at least {SMALLEST_GAP}; *behind* the mirror; *level* otherwise.\n"
    );
    Ok(out)
}

/// `claims.md`: the final-score claims ([`claims_table`]), the same comparisons by learning
/// speed ([`speed_claims_table`]), and the verdict on both across the grid ([`verdict`]).
///
/// # Errors
/// As [`claims_table`].
pub fn claims_markdown(g: &GridSummary) -> Result<String> {
    Ok(format!(
        "## Final scores\n\n{}\n## Learning speed\n\n{}\n## Verdict\n\n{}",
        claims_table(&g.tasks)?,
        speed_claims_table(&g.tasks)?,
        verdict(g)
    ))
}

/// The claims by learning speed, task by task at the largest size EB-GAIL ran: EB-GAIL's
/// area under the curve, and for every other learner with a curve the probability that an
/// EB-GAIL run reaches expert level sooner (censored runs tie), with its interval over seeds
/// and how many runs of each reached it. *Ahead* and *behind* as in [`claims_table`], the gap
/// being that of the curve areas' IQMs.
///
/// # Errors
/// If a learner's curve areas hold a NaN.
pub fn speed_claims_table(tasks: &[TaskGrid]) -> Result<String> {
    let bootstrap = stats::Bootstrap::default();
    let pct = 100.0 * bootstrap.confidence;
    let level = crate::speed::EXPERT_LEVEL;
    let others: Vec<LearnerName> = learners_in(tasks.iter().flat_map(|t| &t.sizes))
        .into_iter()
        .filter(|&n| n != OURS && n != LearnerName::Bc)
        .collect();
    let mut out = format!(
        "| task | trajectories | budget of GAIL's | EB-GAIL: area under the curve | {} |\n|---|---|---|---|{}\n",
        others
            .iter()
            .map(|n| format!(
                "P(EB-GAIL reaches {level} sooner than {})",
                n.display_name()
            ))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(others.len())
    );
    let mut rows = 0;
    for t in tasks {
        let Some(largest) = t.sizes.iter().rev().find(|s| timed(s, OURS).is_some()) else {
            continue;
        };
        let Some(mine) = timed(largest, OURS) else {
            continue;
        };
        rows += 1;
        let own_auc = bootstrap
            .iqm(std::slice::from_ref(&mine.auc))
            .with_context(|| format!("{}: EB-GAIL's curve areas", t.task))?;
        let mut cells = Vec::new();
        for &other in &others {
            let Some(theirs) = timed(largest, other) else {
                cells.push("-".to_owned());
                continue;
            };
            let p = bootstrap
                .probability_of_improvement(
                    &[mine.sooner_keys(largest.budget)],
                    &[theirs.sooner_keys(largest.budget)],
                )
                .with_context(|| format!("{}: P({OURS} sooner than {other})", t.task))?;
            let gap = own_auc.point - stats::iqm(&theirs.auc);
            cells.push(format!(
                "{} {} (area {:.2}; reached {} of {} against {} of {})",
                interval_cell(p),
                Verdict::of(p, gap).as_str(),
                stats::iqm(&theirs.auc),
                mine.reached(),
                mine.auc.len(),
                theirs.reached(),
                theirs.auc.len()
            ));
        }
        out += &format!(
            "| `{}` | {} | {} | {} | {} |\n",
            t.task,
            largest.trajectories,
            budget_cell(&t.task, largest.budget),
            interval_cell(own_auc),
            cells.join(" | ")
        );
    }
    if rows == 0 {
        return Ok("No comparison with EB-GAIL's learning curves yet.\n".to_owned());
    }
    out += &format!(
        "\nA run reaches {level} where its scaled score gets there to stay until the end of its \
         budget; one that never does is censored at the budget, and two censored runs tie. The \
         area under the curve is the mean scaled score over the run's evaluation points (IQM \
         over seeds, {pct:.0}% bootstrap interval); the other learner's in parentheses. BC takes \
         no environment steps and has no curve.\n"
    );
    Ok(out)
}

/// `1 comparison`, `2 comparisons`.
fn comparisons(n: usize) -> String {
    match n {
        1 => "1 comparison".to_owned(),
        n => format!("{n} comparisons"),
    }
}

/// The verdict across the grid, read from the aggregate: the final scores, the learning
/// speed, and what the budgets let either say.
pub fn verdict(g: &GridSummary) -> String {
    let a = &g.aggregate;
    let level = crate::speed::EXPERT_LEVEL;
    let read = |i: &Improvement| {
        format!(
            "{} {} ({}, {})",
            interval_cell(i.probability),
            Verdict::of_probability(i.probability).as_str(),
            i.over.display_name(),
            comparisons(i.comparisons)
        )
    };
    let finals: Vec<String> = a.improvement.iter().map(read).collect();
    let speeds: Vec<String> = a.sooner.iter().map(read).collect();
    let mut out = String::new();
    if finals.is_empty() {
        return "No comparison with EB-GAIL yet.\n".to_owned();
    }
    out += &format!(
        "- **Final score**: P(EB-GAIL > X) = {}.\n",
        finals.join("; ")
    );
    if !speeds.is_empty() {
        out += &format!(
            "- **Learning speed**: P(EB-GAIL reaches {level} sooner than X) = {}.\n",
            speeds.join("; ")
        );
    }
    // How much of GAIL's budget the comparisons used, and how many curves were still moving.
    let mut fractions: Vec<f64> = g
        .tasks
        .iter()
        .flat_map(|t| &t.sizes)
        .filter_map(|s| {
            let paper = envs::protocol(&s.task).ok()?.paper_budget;
            Some(s.budget as f64 / paper as f64)
        })
        .collect();
    fractions.sort_by(f64::total_cmp);
    let curves: Vec<f64> = g
        .tasks
        .iter()
        .flat_map(|t| &t.sizes)
        .flat_map(|s| &s.learners)
        .filter_map(|l| l.last_fifth_change)
        .collect();
    let moving = curves
        .iter()
        .filter(|c| c.abs() >= PLATEAU_TOLERANCE)
        .count();
    if let (Some(lo), Some(hi)) = (fractions.first(), fractions.last()) {
        let median = fractions[fractions.len() / 2];
        let (lo, hi, median) = (
            fraction_label(*lo),
            fraction_label(*hi),
            fraction_label(median),
        );
        let budgets = if lo == hi {
            format!("{lo} of GAIL's for its task")
        } else {
            format!("{lo} to {hi} of GAIL's for its task (median {median})")
        };
        out += &format!(
            "- **Budgets**: each comparison's budget was {budgets}, and {moving} of {} learner \
             curves still moved by {PLATEAU_TOLERANCE} or more over their last fifth. Where a \
             budget is a fraction of GAIL's, the final scores compare what each learner reaches \
             by then, which is a statement about speed as much as about where it ends; a learner \
             behind at our budget may catch up at GAIL's.\n",
            curves.len()
        );
    }
    out
}

/// A budget fraction as a percentage: `0.0667` as `7%`.
fn fraction_label(f: f64) -> String {
    format!("{:.0}%", 100.0 * f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn learner(name: LearnerName, scores: &[f64]) -> LearnerSummary {
        LearnerSummary::scored(name, scores)
    }

    fn size(trajectories: usize, learners: Vec<LearnerSummary>) -> Summary {
        Summary {
            task: "t".to_owned(),
            budget: 1_000_000,
            trajectories,
            expert_return: 1.0,
            random_return: 0.0,
            learners,
            improvements: Vec::new(),
        }
    }

    fn row<'a>(table: &'a str, task: &str) -> &'a str {
        table
            .lines()
            .find(|l| l.starts_with(&format!("| `{task}` ")))
            .unwrap_or_else(|| panic!("no row for {task} in\n{table}"))
    }

    #[test]
    fn the_claims_table_reads_ahead_behind_and_level_from_the_scores() {
        let high = [0.97, 0.98, 0.99, 1.0, 1.01];
        let low = [0.40, 0.45, 0.50, 0.55, 0.60];
        let tasks = vec![
            TaskGrid {
                task: "beats".to_owned(),
                sizes: vec![
                    size(
                        1,
                        vec![learner(LearnerName::Gail, &low), learner(OURS, &low)],
                    ),
                    size(
                        4,
                        vec![learner(LearnerName::Gail, &low), learner(OURS, &high)],
                    ),
                ],
            },
            TaskGrid {
                task: "loses".to_owned(),
                sizes: vec![size(
                    4,
                    vec![learner(LearnerName::Gail, &high), learner(OURS, &low)],
                )],
            },
            TaskGrid {
                // Every run within 1e-4 of the expert: a clean sweep of pairs, but no gap.
                task: "ties".to_owned(),
                sizes: vec![size(
                    4,
                    vec![
                        learner(LearnerName::Gail, &[0.9999; 5]),
                        learner(OURS, &[1.0; 5]),
                    ],
                )],
            },
        ];
        let table = claims_table(&tasks).unwrap();
        let beats = row(&table, "beats");
        assert!(beats.contains("| at 4 of 1, 4 |"), "{beats}");
        assert!(beats.contains("1.00 [1.00, 1.00] ahead (0.50)"), "{beats}");
        assert!(beats.ends_with("| yes |"), "{beats}");
        let loses = row(&table, "loses");
        assert!(loses.contains("| no (at 4) |"), "{loses}");
        assert!(loses.contains("0.00 [0.00, 0.00] behind"), "{loses}");
        assert!(loses.ends_with("| no |"), "{loses}");
        let ties = row(&table, "ties");
        assert!(
            ties.contains("| yes |"),
            "EB-GAIL's 1.0 is expert level: {ties}"
        );
        assert!(ties.contains("1.00 [1.00, 1.00] level"), "{ties}");
        assert!(ties.ends_with("| no |"), "{ties}");
    }

    #[test]
    fn the_table_reads_p_of_improvement_on_every_comparison() {
        let high = [0.97, 0.98, 0.99, 1.0, 1.01];
        let low = [0.40, 0.45, 0.50, 0.55, 0.60];
        let with_improvements = |trajectories, learners: Vec<LearnerSummary>| Summary {
            improvements: crate::summary::improvements_of_ebgail(&learners),
            ..size(trajectories, learners)
        };
        let tasks = vec![TaskGrid {
            task: "t".to_owned(),
            sizes: vec![
                with_improvements(
                    1,
                    vec![learner(LearnerName::Gail, &high), learner(OURS, &low)],
                ),
                with_improvements(
                    4,
                    vec![learner(LearnerName::Gail, &low), learner(OURS, &high)],
                ),
                // Without EB-GAIL, no row.
                with_improvements(7, vec![learner(LearnerName::Gail, &low)]),
            ],
        }];
        let table = markdown_table(&GridSummary {
            aggregate: aggregate(&tasks).unwrap(),
            tasks,
            left_out: Vec::new(),
        });
        let (_, improvements) = table.split_once("P(ebgail > X)").expect("the second table");
        let improvements = improvements.split("Plateau check").next().unwrap();
        for row in [
            "| task | trajectories | P(ebgail > gail) |",
            "| `t` | 1 | 0.00 [0.00, 0.00] behind |",
            "| `t` | 4 | 1.00 [1.00, 1.00] ahead |",
        ] {
            assert!(improvements.contains(row), "{row} not in {table}");
        }
        assert!(!improvements.contains("| `t` | 7 | "), "{table}");
    }

    #[test]
    fn the_claims_table_reads_the_summarys_p_of_improvement_and_computes_it_for_old_summaries() {
        let gail = [0.5, 0.85, 0.7, 0.6, 0.9];
        let ours = [0.9, 0.8, 1.0, 0.95, 0.99];
        let learners = vec![learner(LearnerName::Gail, &gail), learner(OURS, &ours)];
        let written_before_the_field = vec![TaskGrid {
            task: "t".to_owned(),
            sizes: vec![size(25, learners.clone())],
        }];
        let mut recorded = written_before_the_field.clone();
        recorded[0].sizes[0].improvements = crate::summary::improvements_of_ebgail(&learners);
        let table = claims_table(&recorded).unwrap();
        assert_eq!(table, claims_table(&written_before_the_field).unwrap());
        // 22 of the 25 pairs and a tie (0.9 against 0.9): 22.5 / 25.
        assert!(row(&table, "t").contains("| 0.90 ["), "{table}");
        // The recorded number is the one shown: the table does not bootstrap it again.
        recorded[0].sizes[0].improvements[0].probability = stats::Interval {
            point: 0.25,
            lo: 0.2,
            hi: 0.3,
        };
        let shown = claims_table(&recorded).unwrap();
        assert!(
            row(&shown, "t").contains("0.25 [0.20, 0.30] level"),
            "{shown}"
        );
    }

    #[test]
    fn the_claims_table_skips_tasks_without_eb_gail_and_says_when_a_rival_is_missing() {
        let tasks = vec![
            TaskGrid {
                task: "without".to_owned(),
                sizes: vec![size(1, vec![learner(LearnerName::Bc, &[0.5])])],
            },
            TaskGrid {
                task: "with".to_owned(),
                sizes: vec![size(1, vec![learner(OURS, &[0.95, 0.96])])],
            },
        ];
        let table = claims_table(&tasks).unwrap();
        assert!(!table.contains("`without`"), "{table}");
        let with = row(&table, "with");
        assert!(with.contains("| - |"), "BC did not run on it: {with}");
        assert!(with.ends_with("| no |"), "{with}");
        assert_eq!(
            claims_table(&tasks[..1]).unwrap(),
            "No comparison with EB-GAIL yet.\n"
        );
    }
}
