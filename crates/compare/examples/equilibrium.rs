//! Theorem 1 of the paper as a figure: the default EB-GAIL energy model trained with the
//! expert's pairs on both sides of its margin loss, against a control with random actions on
//! the policy side. A few seconds in release.
//!
//! ```text
//! cargo run --release -p compare --example equilibrium -- --out docs/figures
//! ```
//!
//! Writes `equilibrium.svg` and `equilibrium.png` into the `--out` folder: on the left the
//! minibatch loss, its mean and 5-95% band over each window of 100 steps, with the margin `m`
//! drawn; on the right the energy `D` on every expert pair, its mean and 5-95% band, for both
//! runs. The experiment is `ebgail::equilibrium::experiment` on the committed
//! cart-pole swing-up demonstrations, the one `crates/ebgail/tests/equilibrium.rs` checks; the
//! same seed gives the same bytes.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use compare::figure::{escape, page, write_figure};
use ebgail::equilibrium::{EquilibriumConfig, Trace, experiment};
use envs::Env;
use imitation::Demonstrations;

const TASK: &str = "cartpole-swingup";

const USAGE: &str = "\
usage: cargo run --release -p compare --example equilibrium -- --out DIR [--seed N]

Trains the default EB-GAIL energy model (margin 5) on the committed cartpole-swingup
demonstrations with the expert's pairs on both sides of the margin loss, and a control with
random actions on the policy side, then writes DIR/equilibrium.svg and DIR/equilibrium.png.

  --out DIR   folder for the figure (created if missing); required
  --seed N    seed of the experiment (default 0, the one the test checks)
  -h, --help  this text";

/// The steps of each window of the loss's running mean.
const WINDOW: usize = 100;

struct Args {
    out: PathBuf,
    seed: u64,
}

/// `Ok(None)` for `--help`.
fn parse(mut args: impl Iterator<Item = String>) -> Result<Option<Args>, String> {
    let (mut out, mut seed) = (None, 0);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "-h" | "--help" => return Ok(None),
            "--out" => out = Some(PathBuf::from(value()?)),
            "--seed" => {
                let v = value()?;
                seed = v
                    .parse()
                    .map_err(|_| format!("--seed takes a whole number, not `{v}`"))?;
            }
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    let out = out.ok_or("--out DIR is required")?;
    Ok(Some(Args { out, seed }))
}

fn main() -> ExitCode {
    match parse(std::env::args().skip(1)) {
        Ok(Some(args)) => match draw(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("equilibrium: {e:#}");
                ExitCode::FAILURE
            }
        },
        Ok(None) => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("equilibrium: {e}\n\n{USAGE}");
            ExitCode::from(2)
        }
    }
}

fn draw(args: &Args) -> Result<()> {
    let spec = envs::make(TASK)?.spec().clone();
    let path = experts::default_experts_dir().join(TASK).join("demos.npz");
    let demos = Demonstrations::load(&path, &spec)?;
    let step = envs::protocol(TASK)?.demonstration_step;
    let config = EquilibriumConfig {
        seed: args.seed,
        ..EquilibriumConfig::new(spec.family, step)
    };
    let result = experiment(&demos, &config);
    for trace in [&result.expert, &result.control] {
        let (first, last) = (trace.first(), trace.last());
        println!(
            "{:?}: loss over the last 300 steps {:.4} (margin {}); on all pairs {:.4} -> {:.4}; \
             D on the expert pairs: mean {:.2} -> {:.2}, std {:.3} -> {:.3}, 5-95% {:.2}-{:.2} -> {:.2}-{:.2}, above the margin {:.1}% -> {:.1}%",
            trace.side,
            trace.tail_loss(300),
            trace.margin,
            first.value,
            last.value,
            first.mean,
            last.mean,
            first.std,
            last.std,
            first.p05,
            first.p95,
            last.p05,
            last.p95,
            100.0 * first.above_margin,
            100.0 * last.above_margin,
        );
    }
    let svg = figure(&result.expert, &result.control, result.pairs, args.seed);
    write_figure(&args.out, "equilibrium", &svg)?;
    println!("wrote {}", args.out.join("equilibrium.{svg,png}").display());
    Ok(())
}

/// Colours of the two runs (the expert's on both sides, the control).
const SAME: &str = "#4c72b0";
const CONTROL: &str = "#dd8452";

const PANEL_W: f64 = 600.0;
const PANEL_H: f64 = 420.0;
const LEFT: f64 = 62.0;
/// Wide enough for the margin's label outside the plot.
const RIGHT: f64 = 64.0;
const TOP: f64 = 44.0;
const BOTTOM: f64 = 56.0;
/// Height of the legend band under the title.
const LEGEND: f64 = 60.0;

/// One plot: where it sits and the ranges of its axes.
struct Plot {
    x: f64,
    y: f64,
    steps: f64,
    range: (f64, f64),
}

impl Plot {
    fn width(&self) -> f64 {
        PANEL_W - LEFT - RIGHT
    }

    fn height(&self) -> f64 {
        PANEL_H - TOP - BOTTOM
    }

    fn px(&self, step: f64) -> f64 {
        self.x + LEFT + step / self.steps * self.width()
    }

    fn py(&self, v: f64) -> f64 {
        let (lo, hi) = self.range;
        self.y + TOP + (hi - v.clamp(lo, hi)) / (hi - lo) * self.height()
    }

    /// Title, grid lines every unit with their labels, step ticks, axis names.
    fn frame(&self, out: &mut String, title: &str, y_name: &str) {
        let (x0, x1) = (self.x + LEFT, self.x + PANEL_W - RIGHT);
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"16\">{}</text>",
            self.x + LEFT + self.width() / 2.0,
            self.y + 26.0,
            escape(title)
        );
        let (lo, hi) = self.range;
        let mut v = lo.ceil();
        while v <= hi + 1e-9 {
            let y = self.py(v);
            let _ = writeln!(
                out,
                "<line x1=\"{x0:.1}\" x2=\"{x1:.1}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"#e4e4e4\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" font-size=\"13\">{v:.0}</text>",
                x0 - 6.0,
                y + 4.5
            );
            v += 1.0;
        }
        let bottom = self.y + TOP + self.height();
        let _ = writeln!(
            out,
            "<rect x=\"{x0:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#999\"/>",
            self.y + TOP,
            self.width(),
            self.height()
        );
        let ticks = 4;
        for k in 0..=ticks {
            let s = self.steps * k as f64 / ticks as f64;
            let x = self.px(s);
            let _ = writeln!(
                out,
                "<line x1=\"{x:.1}\" x2=\"{x:.1}\" y1=\"{bottom:.1}\" y2=\"{:.1}\" stroke=\"#666\"/><text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"13\">{}</text>",
                bottom + 5.0,
                bottom + 20.0,
                thousands(s as usize)
            );
        }
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"14\">update (Adam step)</text>",
            self.x + LEFT + self.width() / 2.0,
            bottom + 42.0
        );
        let _ = writeln!(
            out,
            "<text transform=\"translate({:.1} {:.1}) rotate(-90)\" text-anchor=\"middle\" font-size=\"14\">{}</text>",
            self.x + 18.0,
            self.y + TOP + self.height() / 2.0,
            escape(y_name)
        );
    }

    /// The margin as a dashed line, labelled beyond the plot's right edge (inside, the data
    /// around `m` would cover the label).
    fn margin(&self, out: &mut String, m: f64) {
        let y = self.py(m);
        let x1 = self.x + PANEL_W - RIGHT;
        let _ = writeln!(
            out,
            "<line x1=\"{:.1}\" x2=\"{x1:.1}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"black\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"14\">m = {m}</text>",
            self.x + LEFT,
            x1 + 5.0,
            y + 5.0
        );
    }

    fn line(&self, out: &mut String, points: &[(f64, f64)], color: &str, width: f64) {
        let path: Vec<String> = points
            .iter()
            .map(|&(s, v)| format!("{:.1},{:.1}", self.px(s), self.py(v)))
            .collect();
        let _ = writeln!(
            out,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"{width}\" stroke-linejoin=\"round\"/>",
            path.join(" ")
        );
    }

    /// The area between `lower` and `upper`, at the same steps.
    fn band(&self, out: &mut String, lower: &[(f64, f64)], upper: &[(f64, f64)], color: &str) {
        let path: Vec<String> = upper
            .iter()
            .chain(lower.iter().rev())
            .map(|&(s, v)| format!("{:.1},{:.1}", self.px(s), self.py(v)))
            .collect();
        let _ = writeln!(
            out,
            "<polygon points=\"{}\" fill=\"{color}\" fill-opacity=\"0.2\" stroke=\"none\"/>",
            path.join(" ")
        );
    }
}

/// `4000` as `4,000`.
fn thousands(n: usize) -> String {
    if n >= 1000 {
        format!("{},{:03}", n / 1000, n % 1000)
    } else {
        n.to_string()
    }
}

/// The mean, 5th and 95th percentiles of the losses of each window of `WINDOW` steps, placed
/// at the window's middle step; the first point is the first step's loss, so that the curve
/// starts where training does.
fn windows(losses: &[f64]) -> [Vec<(f64, f64)>; 3] {
    let mut out: [Vec<(f64, f64)>; 3] = Default::default();
    if let Some(&first) = losses.first() {
        for series in &mut out {
            series.push((1.0, first));
        }
    }
    for (k, w) in losses.chunks(WINDOW).enumerate() {
        let step = (k * WINDOW) as f64 + (w.len() as f64 + 1.0) / 2.0;
        let mut sorted = w.to_vec();
        sorted.sort_by(f64::total_cmp);
        let at = |q: f64| sorted[(q * (sorted.len() - 1) as f64).round() as usize];
        out[0].push((step, w.iter().sum::<f64>() / w.len() as f64));
        out[1].push((step, at(0.05)));
        out[2].push((step, at(0.95)));
    }
    out
}

fn figure(same: &Trace, control: &Trace, pairs: usize, seed: u64) -> String {
    let m = same.margin;
    let steps = same.losses.len() as f64;
    let mut body = String::new();
    let _ = writeln!(
        body,
        "<text x=\"{:.1}\" y=\"26\" text-anchor=\"middle\" font-size=\"18\">EB-GAIL's energy model at the equilibrium of Theorem 1: {TASK}, {} expert pairs, seed {seed}</text>",
        PANEL_W,
        thousands(pairs)
    );
    let legend = [
        (SAME, "policy side = the expert's pairs (ρ_π = ρ_E)"),
        (
            CONTROL,
            "control: policy side = the expert's states, random actions",
        ),
    ];
    for (k, (color, label)) in legend.iter().enumerate() {
        let x = LEFT + k as f64 * PANEL_W;
        let _ = writeln!(
            body,
            "<rect x=\"{x:.1}\" y=\"44\" width=\"26\" height=\"5\" fill=\"{color}\"/><text x=\"{:.1}\" y=\"51\" font-size=\"14\">{}</text>",
            x + 32.0,
            escape(label)
        );
    }
    let _ = writeln!(
        body,
        "<text x=\"{LEFT:.1}\" y=\"72\" font-size=\"13\" fill=\"#444\">left: the loss of each step on its minibatch (64 rows a side), mean and 5-95% over each {WINDOW} steps; right: D over all expert pairs, mean and 5-95%, every 50 steps</text>"
    );

    let loss_windows = [windows(&same.losses), windows(&control.losses)];
    let loss_top = loss_windows
        .iter()
        .flat_map(|[_, _, p95]| p95)
        .fold(m, |a, &(_, v)| a.max(v));
    let loss = Plot {
        x: 0.0,
        y: LEGEND + 20.0,
        steps,
        range: (0.0, (loss_top + 0.5).ceil()),
    };
    loss.frame(&mut body, "margin loss L_D", "L_D");
    for ([mean, p05, p95], color) in loss_windows.iter().zip([SAME, CONTROL]) {
        loss.band(&mut body, p05, p95, color);
        loss.line(&mut body, mean, color, 2.5);
    }
    loss.margin(&mut body, m);

    let d_top = same
        .spreads
        .iter()
        .chain(&control.spreads)
        .fold(m, |a, s| a.max(s.p95));
    let energy = Plot {
        x: PANEL_W,
        y: LEGEND + 20.0,
        steps,
        range: (0.0, (d_top + 0.5).ceil()),
    };
    energy.frame(
        &mut body,
        &format!("energy D on the {} expert pairs", thousands(pairs)),
        "D = ||Dec(Enc(x)) - x||",
    );
    for (trace, color) in [(same, SAME), (control, CONTROL)] {
        let at = |f: fn(&ebgail::equilibrium::EnergySpread) -> f64| -> Vec<(f64, f64)> {
            trace
                .spreads
                .iter()
                .map(|s| (s.update as f64, f(s)))
                .collect()
        };
        energy.band(&mut body, &at(|s| s.p05), &at(|s| s.p95), color);
        energy.line(&mut body, &at(|s| s.mean), color, 2.5);
    }
    energy.margin(&mut body, m);
    page(2.0 * PANEL_W, LEGEND + 20.0 + PANEL_H, &body)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(list: &[&str]) -> Result<Option<Args>, String> {
        parse(list.iter().map(|s| s.to_string()))
    }

    #[test]
    fn flags_parse_and_bad_ones_are_named() {
        let a = args(&["--out", "x", "--seed", "3"]).unwrap().unwrap();
        assert_eq!((a.out, a.seed), (PathBuf::from("x"), 3));
        assert!(args(&["--help"]).unwrap().is_none());
        assert_eq!(args(&[]).err().unwrap(), "--out DIR is required");
        assert!(
            args(&["--outdir", "x"])
                .err()
                .unwrap()
                .contains("`--outdir`")
        );
        assert!(args(&["--seed", "a"]).err().unwrap().contains("`a`"));
        assert!(args(&["--out"]).err().unwrap().contains("needs a value"));
    }
}
