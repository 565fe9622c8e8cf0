//! Figures as plain SVG (no font or plotting dependency): the paper's Figure 2 for one task
//! (scaled score per learner, mean and spread over seeds) and the learning curves.

use std::fmt::Write as _;

use crate::sweep::{RunResult, Summary};

const WIDTH: f64 = 640.0;
const HEIGHT: f64 = 400.0;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;
const COLORS: &[&str] = &[
    "#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860",
];

/// The y range shown: at least [0, 1.1], widened to every score and whisker.
fn y_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((0.0f64, 1.1f64), |(lo, hi), v| {
            (lo.min(v - 0.05), hi.max(v + 0.05))
        })
}

fn header(title: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{HEIGHT}\" viewBox=\"0 0 {WIDTH} {HEIGHT}\" font-family=\"sans-serif\" font-size=\"12\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">{}</text>\n",
        WIDTH / 2.0,
        escape(title)
    )
}

/// Horizontal grid lines with labels, and the expert (1) and random (0) reference lines.
fn y_axis(out: &mut String, lo: f64, hi: f64, y: impl Fn(f64) -> f64) {
    let step = if hi - lo > 3.0 { 0.5 } else { 0.2 };
    let mut v = (lo / step).ceil() * step;
    while v <= hi + 1e-9 {
        // Avoid a "-0.0" label from accumulated rounding.
        let v_label = if v.abs() < 1e-9 { 0.0 } else { v };
        let _ = writeln!(
            out,
            "<line x1=\"{LEFT}\" x2=\"{}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{v_label:.1}</text>",
            WIDTH - RIGHT,
            y(v),
            y(v),
            LEFT - 6.0,
            y(v) + 4.0
        );
        v += step;
    }
    for (value, label) in [(1.0, "expert"), (0.0, "random")] {
        let _ = writeln!(
            out,
            "<line x1=\"{LEFT}\" x2=\"{}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#888\" stroke-dasharray=\"4 3\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\" fill=\"#666\">{label}</text>",
            WIDTH - RIGHT,
            y(value),
            y(value),
            WIDTH - RIGHT - 4.0,
            y(value) - 4.0
        );
    }
    let _ = writeln!(
        out,
        "<text transform=\"translate(18 {:.1}) rotate(-90)\" text-anchor=\"middle\">scaled score</text>",
        TOP + (HEIGHT - TOP - BOTTOM) / 2.0
    );
}

/// Bars of the mean scaled score per learner with whiskers of one standard deviation, and each
/// seed's score as a dot.
pub fn scores_svg(summary: &Summary) -> String {
    let (lo, hi) = y_range(summary.learners.iter().flat_map(|l| {
        l.scores
            .iter()
            .copied()
            .chain([l.mean + l.std, l.mean - l.std])
    }));
    let plot_h = HEIGHT - TOP - BOTTOM;
    let y = |v: f64| TOP + (hi - v) / (hi - lo) * plot_h;
    let mut out = header(&format!(
        "{}: scaled score, {} trajectories, {} env steps",
        summary.task, summary.trajectories, summary.budget
    ));
    y_axis(&mut out, lo, hi, y);
    let n = summary.learners.len().max(1) as f64;
    let slot = (WIDTH - LEFT - RIGHT) / n;
    for (k, l) in summary.learners.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let cx = LEFT + slot * (k as f64 + 0.5);
        let (top, base) = (y(l.mean.max(0.0)), y(l.mean.min(0.0)));
        let _ = writeln!(
            out,
            "<rect x=\"{:.1}\" y=\"{top:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{color}\" opacity=\"0.8\"/>",
            cx - slot * 0.3,
            slot * 0.6,
            (base - top).max(0.5)
        );
        let _ = writeln!(
            out,
            "<line x1=\"{cx:.1}\" x2=\"{cx:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\"/>",
            y(l.mean - l.std),
            y(l.mean + l.std)
        );
        for s in &l.scores {
            let _ = writeln!(
                out,
                "<circle cx=\"{cx:.1}\" cy=\"{:.1}\" r=\"2.5\" fill=\"black\"/>",
                y(*s)
            );
        }
        let _ = writeln!(
            out,
            "<text x=\"{cx:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text><text x=\"{cx:.1}\" y=\"{:.1}\" text-anchor=\"middle\" fill=\"#444\">{:.2} ± {:.2}</text>",
            HEIGHT - BOTTOM + 18.0,
            escape(&l.name),
            HEIGHT - BOTTOM + 34.0,
            l.mean,
            l.std
        );
    }
    out.push_str("</svg>\n");
    out
}

/// Mean scaled score over seeds against environment steps, one line per learner (learners that
/// use no environment steps, like BC, are drawn flat at their final mean).
pub fn curves_svg(task: &str, budget: u64, learners: &[String], runs: &[RunResult]) -> String {
    let mut series = Vec::new();
    for name in learners {
        let mine: Vec<&RunResult> = runs.iter().filter(|r| &r.learner == name).collect();
        let longest = mine.iter().map(|r| r.curve.len()).max().unwrap_or(0);
        let mut points = Vec::new();
        for i in 0..longest {
            let at: Vec<(u64, f64)> = mine
                .iter()
                .filter_map(|r| r.curve.get(i).copied())
                .collect();
            let steps = at.iter().map(|p| p.0).max().unwrap_or(0);
            points.push((steps, at.iter().map(|p| p.1).sum::<f64>() / at.len() as f64));
        }
        if points.iter().all(|p| p.0 == 0) {
            let final_mean =
                mine.iter().map(|r| r.final_score).sum::<f64>() / mine.len().max(1) as f64;
            points = vec![(0, final_mean), (budget, final_mean)];
        }
        series.push((name.clone(), points));
    }
    let (lo, hi) = y_range(series.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)));
    let plot_h = HEIGHT - TOP - BOTTOM;
    let plot_w = WIDTH - LEFT - RIGHT;
    let y = |v: f64| TOP + (hi - v) / (hi - lo) * plot_h;
    let x = |s: u64| LEFT + s as f64 / budget.max(1) as f64 * plot_w;
    let mut out = header(&format!("{task}: learning curves (mean over seeds)"));
    y_axis(&mut out, lo, hi, y);
    for k in 0..=4 {
        let s = budget * k / 4;
        let anchor = if k == 4 { "end" } else { "middle" };
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"{anchor}\">{}</text>",
            x(s),
            HEIGHT - BOTTOM + 16.0,
            steps_label(s)
        );
    }
    let _ = writeln!(
        out,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">environment steps</text>",
        LEFT + plot_w / 2.0,
        HEIGHT - 16.0
    );
    for (k, (name, points)) in series.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let path: Vec<String> = points
            .iter()
            .map(|&(s, v)| format!("{:.1},{:.1}", x(s), y(v)))
            .collect();
        let _ = writeln!(
            out,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"2\"/>",
            path.join(" ")
        );
        let _ = writeln!(
            out,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"12\" height=\"3\" fill=\"{color}\"/><text x=\"{:.1}\" y=\"{:.1}\">{}</text>",
            LEFT + 10.0,
            TOP + 8.0 + 16.0 * k as f64,
            LEFT + 26.0,
            TOP + 12.0 + 16.0 * k as f64,
            escape(name)
        );
    }
    out.push_str("</svg>\n");
    out
}

/// `75k`, `1.5M`: axis labels that fit.
fn steps_label(s: u64) -> String {
    match s {
        0 => "0".to_owned(),
        s if s >= 1_000_000 => format!("{}M", s as f64 / 1e6),
        s => format!("{}k", s as f64 / 1e3),
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
