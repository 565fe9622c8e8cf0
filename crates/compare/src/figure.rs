//! Figures: the paper's Figure 2 (scaled score per learner, mean and spread over seeds) for one
//! task or for every task on one sheet, and the learning curves of a task.
//!
//! Each figure is written as SVG by hand (readable, diffable, no plotting dependency) and
//! rendered to PNG from that same SVG with resvg, so the two never disagree. Text in the PNG
//! uses the machine's sans-serif font; on a machine without fonts the PNG has no labels but is
//! otherwise the same.

use std::fmt::Write as _;

use anyhow::{Context, Result};

use crate::sweep::{RunResult, Summary};

/// Size of a one-task figure, and of each panel of a sheet.
const WIDTH: f64 = 640.0;
const HEIGHT: f64 = 400.0;
/// Margins of a plot inside its panel (room for the title, axis labels and learner names).
const LEFT: f64 = 70.0;
const RIGHT: f64 = 60.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;
/// Panels per row of a sheet.
const SHEET_COLUMNS: usize = 3;
/// Pixels per SVG unit in the PNGs (sharp on high-density screens and in papers).
const PNG_SCALE: f32 = 2.0;
/// One colour per learner, in the order of `sweep::LEARNERS`-ordered results.
const COLORS: &[&str] = &[
    "#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860",
];

/// Where a panel sits on its page.
#[derive(Clone, Copy)]
struct Panel {
    x: f64,
    y: f64,
}

impl Panel {
    const ORIGIN: Panel = Panel { x: 0.0, y: 0.0 };

    fn plot_width(&self) -> f64 {
        WIDTH - LEFT - RIGHT
    }

    fn plot_height(&self) -> f64 {
        HEIGHT - TOP - BOTTOM
    }

    /// Page y of the value `v` on a y axis spanning `[lo, hi]`.
    fn y(&self, v: f64, (lo, hi): (f64, f64)) -> f64 {
        self.y + TOP + (hi - v) / (hi - lo) * self.plot_height()
    }

    fn title(&self, out: &mut String, title: &str) {
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"15\">{}</text>",
            self.x + WIDTH / 2.0,
            self.y + 22.0,
            escape(title)
        );
    }

    /// Horizontal grid lines with labels, and the expert (1) and random (0) reference lines.
    fn y_axis(&self, out: &mut String, range: (f64, f64)) {
        let (lo, hi) = range;
        let (x0, x1) = (self.x + LEFT, self.x + WIDTH - RIGHT);
        let step = if hi - lo > 3.0 { 0.5 } else { 0.2 };
        let mut v = (lo / step).ceil() * step;
        while v <= hi + 1e-9 {
            // Avoid a "-0.0" label from accumulated rounding.
            let label = if v.abs() < 1e-9 { 0.0 } else { v };
            let y = self.y(v, range);
            let _ = writeln!(
                out,
                "<line x1=\"{x0:.1}\" x2=\"{x1:.1}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{label:.1}</text>",
                x0 - 6.0,
                y + 4.0
            );
            v += step;
        }
        for (value, label) in [(1.0, "expert"), (0.0, "random")] {
            let y = self.y(value, range);
            let _ = writeln!(
                out,
                "<line x1=\"{x0:.1}\" x2=\"{x1:.1}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"#888\" stroke-dasharray=\"4 3\"/><text x=\"{:.1}\" y=\"{:.1}\" fill=\"#666\">{label}</text>",
                x1 + 4.0,
                y + 4.0
            );
        }
        let _ = writeln!(
            out,
            "<text transform=\"translate({:.1} {:.1}) rotate(-90)\" text-anchor=\"middle\">scaled score</text>",
            self.x + 18.0,
            self.y + TOP + self.plot_height() / 2.0
        );
    }
}

/// The y range shown: at least [0, 1.1], widened to every score and whisker.
fn y_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((0.0f64, 1.1f64), |(lo, hi), v| {
            (lo.min(v - 0.05), hi.max(v + 0.05))
        })
}

fn page(width: f64, height: f64, body: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\" font-family=\"sans-serif\" font-size=\"12\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n{body}</svg>\n"
    )
}

/// The paper's Figure 2 for one task.
pub fn scores_svg(summary: &Summary) -> String {
    let mut body = String::new();
    scores_panel(
        &mut body,
        Panel::ORIGIN,
        summary,
        &format!(
            "{}: scaled score, {} trajectories, {} env steps",
            summary.task,
            summary.trajectories,
            steps_label(summary.budget)
        ),
    );
    page(WIDTH, HEIGHT, &body)
}

/// Every task's scores on one sheet, `SHEET_COLUMNS` panels per row, in the order given.
pub fn sheet_svg(summaries: &[Summary]) -> String {
    let mut body = String::new();
    for (k, summary) in summaries.iter().enumerate() {
        let panel = Panel {
            x: (k % SHEET_COLUMNS) as f64 * WIDTH,
            y: (k / SHEET_COLUMNS) as f64 * HEIGHT,
        };
        scores_panel(
            &mut body,
            panel,
            summary,
            &format!(
                "{} ({} traj., {} steps)",
                summary.task,
                summary.trajectories,
                steps_label(summary.budget)
            ),
        );
    }
    let columns = summaries.len().clamp(1, SHEET_COLUMNS);
    let rows = summaries.len().div_ceil(SHEET_COLUMNS).max(1);
    page(columns as f64 * WIDTH, rows as f64 * HEIGHT, &body)
}

/// Bars of the mean scaled score per learner with whiskers of one standard deviation, and each
/// seed's score as a dot.
fn scores_panel(out: &mut String, panel: Panel, summary: &Summary, title: &str) {
    let range = y_range(summary.learners.iter().flat_map(|l| {
        l.scores
            .iter()
            .copied()
            .chain([l.mean + l.std, l.mean - l.std])
    }));
    let y = |v: f64| panel.y(v, range);
    panel.title(out, title);
    panel.y_axis(out, range);
    let slot = panel.plot_width() / summary.learners.len().max(1) as f64;
    let names_y = panel.y + HEIGHT - BOTTOM;
    for (k, l) in summary.learners.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let cx = panel.x + LEFT + slot * (k as f64 + 0.5);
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
            names_y + 18.0,
            escape(&l.name),
            names_y + 34.0,
            l.mean,
            l.std
        );
    }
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
    let range = y_range(series.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)));
    let panel = Panel::ORIGIN;
    let y = |v: f64| panel.y(v, range);
    let x = |s: u64| LEFT + s as f64 / budget.max(1) as f64 * panel.plot_width();
    let mut out = String::new();
    panel.title(
        &mut out,
        &format!("{task}: learning curves (mean over seeds)"),
    );
    panel.y_axis(&mut out, range);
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
        LEFT + panel.plot_width() / 2.0,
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
    page(WIDTH, HEIGHT, &out)
}

/// Renders one of this module's SVGs to PNG bytes at `PNG_SCALE` pixels per unit.
pub fn png(svg: &str) -> Result<Vec<u8>> {
    use resvg::{tiny_skia, usvg};
    use std::sync::{Arc, OnceLock};
    // Scanning the system's fonts takes milliseconds; a sweep renders a few figures.
    static FONTS: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    let fonts = FONTS.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_system_fonts();
        // fontdb maps `sans-serif` to Arial, which Linux machines rarely have: use the first
        // common sans family that is installed, else any family at all.
        let families: Vec<String> = db
            .faces()
            .filter_map(|f| f.families.first().map(|(name, _)| name.clone()))
            .collect();
        let sans = [
            "DejaVu Sans",
            "Liberation Sans",
            "Noto Sans",
            "Arial",
            "Helvetica",
        ]
        .iter()
        .find(|want| families.iter().any(|f| f == *want))
        .map(|s| s.to_string())
        .or_else(|| families.first().cloned());
        if let Some(family) = sans {
            db.set_sans_serif_family(family);
        }
        Arc::new(db)
    });
    let options = usvg::Options {
        fontdb: fonts.clone(),
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).context("parsing the figure's SVG")?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * PNG_SCALE).ceil() as u32,
        (size.height() * PNG_SCALE).ceil() as u32,
    );
    let mut pixmap = tiny_skia::Pixmap::new(w, h)
        .with_context(|| format!("a {w}x{h} pixel figure is too large to render"))?;
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(PNG_SCALE, PNG_SCALE),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().context("encoding the figure as PNG")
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::LearnerSummary;

    fn summary(task: &str, means: &[f64]) -> Summary {
        Summary {
            task: task.to_owned(),
            budget: 300_000,
            trajectories: 10,
            expert_return: 500.0,
            random_return: 10.0,
            learners: means
                .iter()
                .enumerate()
                .map(|(k, &m)| LearnerSummary {
                    name: format!("learner{k}"),
                    scores: vec![m - 0.05, m + 0.05],
                    mean: m,
                    std: 0.05,
                    returns: vec![0.0, 0.0],
                    mean_wall_seconds: 1.0,
                })
                .collect(),
        }
    }

    /// The RGBA pixel at SVG coordinates `(x, y)` of a decoded PNG.
    fn pixel(png: &[u8], x: f64, y: f64) -> [u8; 4] {
        let pixmap = resvg::tiny_skia::Pixmap::decode_png(png).expect("valid PNG");
        let (px, py) = (
            (x * f64::from(PNG_SCALE)) as u32,
            (y * f64::from(PNG_SCALE)) as u32,
        );
        let c = pixmap.pixel(px, py).expect("inside the image").demultiply();
        [c.red(), c.green(), c.blue(), c.alpha()]
    }

    #[test]
    fn png_draws_the_bars_where_the_svg_puts_them() {
        let s = summary("cartpole", &[1.0, 0.5]);
        let bytes = png(&scores_svg(&s)).unwrap();
        let pixmap = resvg::tiny_skia::Pixmap::decode_png(&bytes).unwrap();
        assert_eq!(
            (pixmap.width(), pixmap.height()),
            (1280, 800),
            "2 pixels per unit"
        );
        let panel = Panel::ORIGIN;
        let range = y_range([0.95, 1.05, 0.45, 0.55].into_iter());
        let slot = panel.plot_width() / 2.0;
        // Inside the first bar, a quarter of the way up: its colour (#4c72b0 at 0.8 on white).
        let bar_x = LEFT + slot * 0.5 - slot * 0.2;
        let inside = pixel(&bytes, bar_x, panel.y(0.25, range));
        assert!(
            (i32::from(inside[0]) - 112).abs() < 6 && (i32::from(inside[2]) - 192).abs() < 6,
            "first bar colour, got {inside:?}"
        );
        // Above the second bar (mean 0.5), at 0.7 (between grid lines): white background.
        let above = pixel(&bytes, LEFT + slot * 1.5 - slot * 0.2, panel.y(0.7, range));
        assert_eq!(above, [255, 255, 255, 255], "no bar above the mean");
    }

    #[test]
    fn sheet_lays_out_three_panels_per_row() {
        let summaries: Vec<Summary> = (0..5)
            .map(|k| summary(&format!("task{k}"), &[0.9]))
            .collect();
        let svg = sheet_svg(&summaries);
        assert!(
            svg.contains("width=\"1920\" height=\"800\""),
            "3 x 2 panels"
        );
        for k in 0..5 {
            assert!(svg.contains(&format!("task{k} (10 traj., 300k steps)")));
        }
        let bytes = png(&svg).unwrap();
        let pixmap = resvg::tiny_skia::Pixmap::decode_png(&bytes).unwrap();
        assert_eq!((pixmap.width(), pixmap.height()), (3840, 1600));
        // The fifth panel (row 2, column 2) has its bar; the sixth slot is empty.
        let range = y_range([0.85, 0.95].into_iter());
        let fifth = Panel {
            x: WIDTH,
            y: HEIGHT,
        };
        let c = pixel(
            &bytes,
            fifth.x + LEFT + 10.0 + (WIDTH - LEFT - RIGHT) * 0.3,
            fifth.y(0.3, range),
        );
        assert_ne!(c, [255, 255, 255, 255], "fifth panel's bar");
        let empty = pixel(&bytes, 2.0 * WIDTH + WIDTH / 2.0, HEIGHT + HEIGHT / 2.0);
        assert_eq!(empty, [255, 255, 255, 255], "no sixth panel");
    }
}
