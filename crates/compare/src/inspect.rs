//! `compare inspect`: one figure of what a run's iterations reported, so that a failed seed is
//! read instead of rerun. Each run is a column: its evaluation curve on top, then the reward
//! model's loss, its scores on the expert's and on the policy's pairs (mean and one standard
//! deviation), the relabelled reward, and TRPO's step (KL, entropy, value loss, line-search
//! steps), against environment steps; BC's columns are its losses against epochs. Every row
//! shares one y range across the columns, so a seed that went its own way stands out.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::diagnostics::Diagnostics;
use crate::figure::{escape, page, steps_label, write_figure_at};
use crate::learners::LearnerName;
use crate::run_file::RunResult;

/// Size of one run's panel in a row, and the room around it.
const PANEL_WIDTH: f64 = 250.0;
const PANEL_HEIGHT: f64 = 105.0;
const LEFT: f64 = 200.0;
const GAP: f64 = 18.0;
const TOP: f64 = 56.0;
const BOTTOM: f64 = 40.0;

/// The colours of the two sides and of a single series.
const EXPERT: &str = "#1b9e77";
const POLICY: &str = "#d95f02";
const LINE: &str = "#3b4cc0";
/// Where one side's band (a standard deviation either way) is drawn, its opacity.
const BAND_OPACITY: f64 = 0.18;

/// One row of the figure: a label and the series drawn in it.
struct Row {
    label: &'static str,
    series: Vec<Series>,
    /// A horizontal reference line and its label (the margin m, the expert's score 1).
    reference: Option<(f64, String)>,
    /// Drawn on a log10 axis (values spanning decades; non-positive ones left out).
    log: bool,
    /// Values the y axis always spans (the scaled score's 0 and 1).
    spans: &'static [f64],
}

/// Where one series' values come from.
struct Series {
    name: &'static str,
    colour: &'static str,
    column: &'static str,
    /// The column of a standard deviation to shade either side.
    spread: Option<&'static str>,
}

const fn series(name: &'static str, colour: &'static str, column: &'static str) -> Series {
    Series {
        name,
        colour,
        column,
        spread: None,
    }
}

/// The rows for a learner's runs: what it reports.
fn rows(learner: LearnerName, margin: Option<f64>) -> Vec<Row> {
    if !learner.takes_env_steps() {
        let loss = |label, column| Row {
            label,
            series: vec![series("loss", LINE, column)],
            reference: None,
            log: false,
            spans: &[],
        };
        return vec![
            loss("training loss", "supervised.train_loss"),
            loss("validation loss", "supervised.validation_loss"),
        ];
    }
    let score = match learner {
        LearnerName::Ebgail | LearnerName::EbgailPaper => "energy D",
        LearnerName::Gcl => "cost",
        _ => "logit of D",
    };
    let side = |name, colour, side: &str| Series {
        name,
        colour,
        column: if side == "expert" {
            "reward_model.expert_score"
        } else {
            "reward_model.policy_score"
        },
        spread: Some(if side == "expert" {
            "reward_model.expert_score_std"
        } else {
            "reward_model.policy_score_std"
        }),
    };
    let single = |label, column, log| Row {
        label,
        series: vec![series(label, LINE, column)],
        reference: None,
        log,
        spans: &[],
    };
    vec![
        Row {
            label: "reward-model loss",
            series: vec![series("loss", LINE, "reward_model.loss")],
            reference: margin.map(|m| (m, format!("margin m = {m}"))),
            log: false,
            spans: &[],
        },
        Row {
            label: score,
            series: vec![
                side("expert pairs", EXPERT, "expert"),
                side("policy pairs", POLICY, "policy"),
            ],
            reference: margin.map(|m| (m, "m".to_owned())),
            log: false,
            spans: &[],
        },
        single("relabelled reward", "reward_model.mean_reward", false),
        single("true return (train)", "train_return", false),
        single("KL of the step", "policy.kl", false),
        single("entropy", "policy.entropy", false),
        single("value loss", "policy.value_loss", true),
        single("line-search steps", "policy.line_search_steps", false),
    ]
}

/// A run to draw, with the name its column is titled by.
pub struct Inspected {
    /// The file it came from (its stem titles the column).
    pub path: PathBuf,
    /// The run.
    pub run: RunResult,
}

/// The run files `paths` name: a file itself, or every run file of a folder (a comparison's
/// `runs/`, or the `trajectories-N/` folder above it), in name order.
///
/// # Errors
/// A path that is neither, or a run file that does not read (naming it).
pub fn read_runs(paths: &[PathBuf]) -> Result<Vec<Inspected>> {
    let mut files = Vec::new();
    for path in paths {
        if path.is_dir() {
            let runs = if path.join("runs").is_dir() {
                path.join("runs")
            } else {
                path.clone()
            };
            files.extend(crate::report::json_files_in(&runs)?);
        } else if path.is_file() {
            files.push(path.clone());
        } else {
            bail!(
                "{}: neither a run file nor a folder of them",
                path.display()
            );
        }
    }
    if files.is_empty() {
        bail!("no run files in {}", display_list(paths));
    }
    files
        .into_iter()
        .map(|path| {
            let bytes =
                std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            let run = RunResult::from_json(&bytes).with_context(|| path.display().to_string())?;
            Ok(Inspected { path, run })
        })
        .collect()
}

fn display_list(paths: &[PathBuf]) -> String {
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    names.join(", ")
}

/// What [`inspect`] wrote and left out.
pub struct Inspection {
    /// The figures' paths without extension.
    pub written: Vec<PathBuf>,
    /// Runs that recorded no diagnostics (written before run-file format 3).
    pub left_out: Vec<PathBuf>,
}

/// Draws the runs' diagnostics, one figure per learner among them, and writes each as
/// `OUT.svg` and `OUT.png` (`OUT-LEARNER` when there are several learners, or always with
/// `name_each`, so that a folder's figures keep their names as learners come). Runs written
/// before the diagnostics (a comparison's older runs beside its new ones) are left out and
/// listed.
///
/// # Errors
/// No run with diagnostics, naming the first one given.
pub fn inspect(runs: &[Inspected], out: &Path, name_each: bool) -> Result<Inspection> {
    let (runs, old): (Vec<&Inspected>, Vec<&Inspected>) =
        runs.iter().partition(|r| r.run.diagnostics.is_some());
    if let (true, Some(first)) = (runs.is_empty(), old.first()) {
        bail!(
            "{}: a run of format {} recorded no diagnostics (they came with format 3); \
             rerun it to see inside it",
            first.path.display(),
            first.run.format
        );
    }
    let mut learners: Vec<LearnerName> = runs.iter().map(|r| r.run.learner).collect();
    learners.sort_by_key(|l| l.to_string());
    learners.dedup();
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty());
    let dir = dir.unwrap_or(Path::new("."));
    let stem = out
        .file_name()
        .and_then(|s| s.to_str())
        .context("--out names no file")?
        .trim_end_matches(".svg");
    let mut written = Vec::new();
    for &learner in &learners {
        let mine: Vec<&Inspected> = runs
            .iter()
            .copied()
            .filter(|r| r.run.learner == learner)
            .collect();
        let name = match (learners.len(), name_each) {
            (1, false) => stem.to_owned(),
            _ => format!("{stem}-{learner}"),
        };
        // Ten seeds of nine rows are a wide page: at the sheets' scale the PNG would be
        // megabytes.
        write_figure_at(dir, &name, &inspect_svg(&mine), 1.0)?;
        written.push(dir.join(name));
    }
    Ok(Inspection {
        written,
        left_out: old.iter().map(|r| r.path.clone()).collect(),
    })
}

/// One learner's runs side by side.
pub fn inspect_svg(runs: &[&Inspected]) -> String {
    let first = &runs[0].run;
    let learner = first.learner;
    let margin = first
        .config
        .as_ref()
        .and_then(|c| c.get("margin"))
        .and_then(|m| m.as_f64())
        .filter(|_| matches!(learner, LearnerName::Ebgail | LearnerName::EbgailPaper));
    let mut rows = rows(learner, margin);
    let by_steps = learner.takes_env_steps();
    if by_steps {
        rows.insert(
            0,
            Row {
                label: "scaled score",
                series: vec![series("evaluation", LINE, CURVE)],
                reference: Some((1.0, "expert".to_owned())),
                log: false,
                spans: &[0.0, 1.0],
            },
        );
    }
    let x_max = runs
        .iter()
        .map(|r| match by_steps {
            true => r.run.settings.budget.max(r.run.env_steps) as f64,
            false => r.run.iterations as f64,
        })
        .fold(1.0, f64::max);
    let width = LEFT + runs.len() as f64 * (PANEL_WIDTH + GAP) + 20.0;
    let height = TOP + rows.len() as f64 * (PANEL_HEIGHT + GAP) + BOTTOM;
    let mut body = String::new();
    let title = format!(
        "{} on {} ({} trajectories): what each iteration reported",
        learner.display_name(),
        first.settings.task,
        first.settings.trajectories
    );
    let _ = writeln!(
        body,
        "<text x=\"{:.1}\" y=\"22\" font-size=\"15\">{}</text>",
        LEFT,
        escape(&title)
    );
    for (c, r) in runs.iter().enumerate() {
        let x = LEFT + c as f64 * (PANEL_WIDTH + GAP);
        let stem = r.path.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
        let _ = writeln!(
            body,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"13\">{} · score {:.2}</text>",
            x + PANEL_WIDTH / 2.0,
            TOP - 10.0,
            escape(stem),
            r.run.final_score
        );
    }
    for (k, row) in rows.iter().enumerate() {
        let y = TOP + k as f64 * (PANEL_HEIGHT + GAP);
        let data: Vec<Vec<Drawn>> = runs.iter().map(|r| drawn(&r.run, row, by_steps)).collect();
        let range = y_range(&data, row);
        row_labels(&mut body, row, y, range);
        for (c, series) in data.iter().enumerate() {
            let x = LEFT + c as f64 * (PANEL_WIDTH + GAP);
            panel(&mut body, x, y, series, row, range, x_max);
        }
    }
    // The x axis under the last row.
    let y = TOP + rows.len() as f64 * (PANEL_HEIGHT + GAP) - GAP;
    for c in 0..runs.len() {
        let x = LEFT + c as f64 * (PANEL_WIDTH + GAP);
        for (frac, anchor) in [(0.0, "start"), (0.5, "middle"), (1.0, "end")] {
            let v = frac * x_max;
            let label = match by_steps {
                true => steps_label(v as u64),
                false => format!("{v:.0}"),
            };
            let _ = writeln!(
                body,
                "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"{anchor}\" fill=\"#555\">{label}</text>",
                x + frac * PANEL_WIDTH,
                y + 15.0
            );
        }
        let _ = writeln!(
            body,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            x + PANEL_WIDTH / 2.0,
            y + 32.0,
            if by_steps {
                "environment steps"
            } else {
                "epochs"
            }
        );
    }
    page(width, height, &body)
}

/// The pseudo-column of the evaluation curve.
const CURVE: &str = "(curve)";

/// One series as points `(x, y, spread)`, `None` where the run did not report it.
struct Drawn {
    colour: &'static str,
    name: &'static str,
    points: Vec<(f64, Option<f64>, Option<f64>)>,
}

fn drawn(run: &RunResult, row: &Row, by_steps: bool) -> Vec<Drawn> {
    let empty = Diagnostics::default();
    let d = run.diagnostics.as_ref().unwrap_or(&empty);
    let xs: Vec<f64> = match by_steps {
        true => d.env_steps.iter().map(|&s| s as f64).collect(),
        false => (1..=d.len()).map(|k| k as f64).collect(),
    };
    row.series
        .iter()
        .map(|s| {
            let points = if s.column == CURVE {
                run.curve
                    .iter()
                    .map(|&(x, y)| (x as f64, Some(y), None))
                    .collect()
            } else {
                let values = d.column(s.column).unwrap_or(&[]);
                let spread = s.spread.and_then(|c| d.column(c));
                xs.iter()
                    .enumerate()
                    .map(|(k, &x)| {
                        let v = values.get(k).copied().flatten();
                        let e = spread.and_then(|sp| sp.get(k).copied().flatten());
                        (x, v, e)
                    })
                    .collect()
            };
            Drawn {
                colour: s.colour,
                name: s.name,
                points,
            }
        })
        .collect()
}

/// The row's y range over every run: its values and bands, its reference line, padded; in
/// log10 units on a log row.
fn y_range(data: &[Vec<Drawn>], row: &Row) -> (f64, f64) {
    let mut values = Vec::new();
    for d in data.iter().flatten() {
        for &(_, v, e) in &d.points {
            if let Some(v) = v {
                let e = e.unwrap_or(0.0);
                values.extend([v - e, v + e]);
            }
        }
    }
    values.extend(row.reference.as_ref().map(|r| r.0));
    values.extend(row.spans);
    let values: Vec<f64> = match row.log {
        true => values
            .into_iter()
            .filter(|&v| v > 0.0)
            .map(f64::log10)
            .collect(),
        false => values,
    };
    let finite = values.into_iter().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.06 * (hi - lo)
    } else {
        0.5_f64.max(lo.abs() * 0.1)
    };
    (lo - pad, hi + pad)
}

/// The row's name, its axis labels (low and high end) and its legend, left of the first panel.
fn row_labels(out: &mut String, row: &Row, y: f64, (lo, hi): (f64, f64)) {
    let label = |v: f64| short(if row.log { 10f64.powf(v) } else { v });
    let _ = writeln!(
        out,
        "<text x=\"8\" y=\"{:.1}\" font-size=\"13\" font-weight=\"bold\">{}</text>",
        y + 16.0,
        escape(row.label)
    );
    if row.log {
        let _ = writeln!(
            out,
            "<text x=\"8\" y=\"{:.1}\" fill=\"#555\">(log scale)</text>",
            y + 32.0
        );
    }
    if row.series.len() > 1 {
        for (k, s) in row.series.iter().enumerate() {
            let ly = y + 36.0 + 16.0 * k as f64;
            let _ = writeln!(
                out,
                "<rect x=\"8\" y=\"{:.1}\" width=\"12\" height=\"10\" fill=\"{}\"/><text x=\"24\" y=\"{:.1}\">{}</text>",
                ly - 9.0,
                s.colour,
                ly,
                escape(s.name)
            );
        }
    }
    for (v, dy) in [(hi, 10.0), (lo, PANEL_HEIGHT)] {
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" fill=\"#555\">{}</text>",
            LEFT - 6.0,
            y + dy,
            label(v)
        );
    }
}

fn panel(
    out: &mut String,
    x: f64,
    y: f64,
    data: &[Drawn],
    row: &Row,
    (lo, hi): (f64, f64),
    x_max: f64,
) {
    let px = |v: f64| x + v / x_max * PANEL_WIDTH;
    let py = |v: f64| {
        let v = if row.log { v.log10() } else { v };
        y + (hi - v) / (hi - lo) * PANEL_HEIGHT
    };
    let shown = |v: f64| v.is_finite() && (!row.log || v > 0.0);
    let _ = writeln!(
        out,
        "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{PANEL_WIDTH}\" height=\"{PANEL_HEIGHT}\" fill=\"#fafafa\" stroke=\"#ccc\"/>"
    );
    if let Some((v, name)) = &row.reference {
        let ry = py(*v);
        let _ = writeln!(
            out,
            "<line x1=\"{x:.1}\" x2=\"{:.1}\" y1=\"{ry:.1}\" y2=\"{ry:.1}\" stroke=\"#888\" stroke-dasharray=\"4 3\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" fill=\"#666\" font-size=\"10\">{}</text>",
            x + PANEL_WIDTH,
            x + PANEL_WIDTH - 3.0,
            ry - 3.0,
            escape(name)
        );
    }
    for d in data {
        // The band: the mean plus one spread along the top, minus one back along the bottom.
        let band: Vec<(f64, f64, f64)> = d
            .points
            .iter()
            .filter_map(|&(px_, v, e)| Some((px_, v?, e?)))
            .filter(|&(_, v, e)| shown(v + e) && shown(v - e))
            .collect();
        if band.len() > 1 {
            let mut path = String::new();
            for (k, &(sx, v, e)) in band.iter().enumerate() {
                let _ = write!(
                    path,
                    "{}{:.1},{:.1} ",
                    if k == 0 { "M" } else { "L" },
                    px(sx),
                    py(v + e)
                );
            }
            for &(sx, v, e) in band.iter().rev() {
                let _ = write!(path, "L{:.1},{:.1} ", px(sx), py(v - e));
            }
            let _ = writeln!(
                out,
                "<path d=\"{}Z\" fill=\"{}\" fill-opacity=\"{BAND_OPACITY}\" stroke=\"none\"/>",
                path, d.colour
            );
        }
        // The line, broken where the run reported nothing.
        let mut path = String::new();
        let mut pen_down = false;
        for &(sx, v, _) in &d.points {
            match v.filter(|&v| shown(v)) {
                Some(v) => {
                    let _ = write!(
                        path,
                        "{}{:.1},{:.1} ",
                        if pen_down { "L" } else { "M" },
                        px(sx),
                        py(v)
                    );
                    pen_down = true;
                }
                None => pen_down = false,
            }
        }
        if !path.is_empty() {
            let _ = writeln!(
                out,
                "<path d=\"{path}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"><title>{}</title></path>",
                d.colour,
                escape(d.name)
            );
        }
    }
}

/// A value as an axis label: 3 significant digits, in scientific notation far from 1.
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.1e}");
    }
    let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    match s.contains('.') {
        true => s.trim_end_matches('0').trim_end_matches('.').to_owned(),
        false => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_labels_keep_three_digits() {
        assert_eq!(short(0.009988), "0.00999");
        assert_eq!(short(4.5), "4.5");
        assert_eq!(short(1234.0), "1234");
        assert_eq!(short(-0.25), "-0.25");
        assert_eq!(short(2.5e6), "2.5e6");
        assert_eq!(short(1e-5), "1.0e-5");
    }
}
