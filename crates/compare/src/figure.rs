//! Figures: the scores of one comparison (scaled score per learner, mean and spread over
//! seeds), its learning curves, the paper's Figure 2 as one sheet (a panel per task, scaled
//! score against the number of expert trajectories, IQM with its 95% interval), and the
//! aggregate plot (each learner's IQM across the grid, and EB-GAIL's probability of
//! improvement over the others). A learner has one colour in every figure.
//!
//! Each figure is written as SVG by hand (readable, diffable, no plotting dependency) and
//! rendered to PNG from that same SVG with resvg, so the two never disagree. Text in the PNG
//! uses the machine's sans-serif font; on a machine without fonts the PNG has no labels but is
//! otherwise the same.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use imitation::write_atomically;

use crate::learners::LearnerName;
use crate::run_file::RunResult;
use crate::summary::{Aggregate, Summary, TaskGrid};

/// Size of a one-task figure, and of each panel of a sheet.
const WIDTH: f64 = 640.0;
const HEIGHT: f64 = 400.0;
/// Margins of a plot inside its panel (room for the title, axis labels and learner names).
const LEFT: f64 = 70.0;
const RIGHT: f64 = 60.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;
/// Pixels per SVG unit in the PNGs (sharp on high-density screens and in papers).
const PNG_SCALE: f32 = 2.0;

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
        let step = tick_step(if hi - lo > 3.0 { 0.5 } else { 0.2 }, range);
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

/// The spacing of a y axis's grid lines: `base`, widened tenfold until at most 40 lines span
/// `[lo, hi]`, so that scores of any size draw a bounded number of lines (the loop over them
/// never ended on a score of 1e300).
fn tick_step(base: f64, (lo, hi): (f64, f64)) -> f64 {
    let mut step = base;
    while step.is_finite() && (hi - lo) / step > 40.0 {
        step *= 10.0;
    }
    step
}

/// The y range shown: at least [0, 1.1], widened to every score and whisker.
fn y_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((0.0f64, 1.1f64), |(lo, hi), v| {
            (lo.min(v - 0.05), hi.max(v + 0.05))
        })
}

/// A white `width x height` SVG page around `body`, in the figures' font (12-unit sans-serif
/// unless an element says otherwise).
pub fn page(width: f64, height: f64, body: &str) -> String {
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
        let color = l.name.color();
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
            escape(l.name.as_str()),
            names_y + 34.0,
            l.mean,
            l.std
        );
    }
}

/// Mean scaled score over seeds against environment steps, one line per learner (learners that
/// use no environment steps, like BC, are drawn flat at their final mean).
pub fn curves_svg(task: &str, budget: u64, learners: &[LearnerName], runs: &[RunResult]) -> String {
    let mut series = Vec::new();
    for &name in learners {
        let mine: Vec<&RunResult> = runs.iter().filter(|r| r.learner == name).collect();
        let mut points = crate::summary::mean_curve(&mine);
        if points.iter().all(|p| p.0 == 0) {
            let final_mean =
                mine.iter().map(|r| r.final_score).sum::<f64>() / mine.len().max(1) as f64;
            points = vec![(0, final_mean), (budget, final_mean)];
        }
        series.push((name, points));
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
        let color = name.color();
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
            escape(name.as_str())
        );
    }
    page(WIDTH, HEIGHT, &out)
}

/// Layout of the Figure-2 sheet: small panels with large type, so that the sheet stays
/// readable when shown at about 1,000 pixels wide (a README column).
mod sheet {
    /// Size of one panel.
    pub const W: f64 = 340.0;
    pub const H: f64 = 290.0;
    /// Plot margins inside a panel.
    pub const LEFT: f64 = 58.0;
    pub const RIGHT: f64 = 14.0;
    pub const TOP: f64 = 38.0;
    pub const BOTTOM: f64 = 52.0;
    /// Panels per row.
    pub const COLUMNS: usize = 4;
    /// Height of the legend band above the panels.
    pub const LEGEND: f64 = 44.0;
    /// Type sizes: titles, tick labels, axis names.
    pub const TITLE: f64 = 19.0;
    pub const TICK: f64 = 15.0;
    pub const LABEL: f64 = 15.0;
}

/// The paper's Figure 2 as one sheet: a panel per task (in the order given, which the harness
/// keeps as the paper's), x = expert trajectories, y = scaled score with the expert (1) and
/// random (0) levels drawn, one line per learner through its IQM over seeds with its 95%
/// bootstrap interval as a band.
pub fn figure2_svg(tasks: &[TaskGrid]) -> String {
    use sheet::*;
    let mut body = String::new();
    let learners = crate::summary::learners_in(tasks.iter().flat_map(|t| &t.sizes));
    // The legend, once for the sheet.
    let mut x = LEFT;
    for name in learners {
        let _ = writeln!(
            body,
            "<rect x=\"{x:.1}\" y=\"16\" width=\"26\" height=\"5\" fill=\"{}\"/><text x=\"{:.1}\" y=\"24\" font-size=\"{TITLE}\">{}</text>",
            name.color(),
            x + 32.0,
            escape(name.display_name())
        );
        x += 44.0 + 11.0 * name.display_name().len() as f64;
    }
    for (k, task) in tasks.iter().enumerate() {
        let (px, py) = ((k % COLUMNS) as f64 * W, LEGEND + (k / COLUMNS) as f64 * H);
        figure2_panel(&mut body, px, py, task);
    }
    let columns = tasks.len().clamp(1, COLUMNS);
    let rows = tasks.len().div_ceil(COLUMNS).max(1);
    // A sheet of one or two panels is narrower than the legend of four learners: the page
    // widens to hold it.
    let width = (columns as f64 * W).max(x);
    page(width, LEGEND + rows as f64 * H, &body)
}

fn figure2_panel(out: &mut String, px: f64, py: f64, task: &TaskGrid) {
    use sheet::*;
    let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
    let point = |l: &crate::summary::LearnerSummary| {
        l.iqm
            .map_or((l.mean, l.mean, l.mean), |i| (i.point, i.lo, i.hi))
    };
    let range = y_range(task.sizes.iter().flat_map(|s| &s.learners).flat_map(|l| {
        let (p, lo, hi) = point(l);
        [p, lo, hi]
    }));
    let (lo, hi) = range;
    let y = |v: f64| py + TOP + (hi - v) / (hi - lo) * ph;
    let sizes: Vec<usize> = task.sizes.iter().map(|s| s.trajectories).collect();
    let (first, last) = (
        *sizes.first().unwrap_or(&0) as f64,
        *sizes.last().unwrap_or(&0) as f64,
    );
    // Linear in the number of trajectories; a single size sits in the middle.
    let x = |n: usize| {
        if last > first {
            px + LEFT + 12.0 + (n as f64 - first) / (last - first) * (pw - 24.0)
        } else {
            px + LEFT + pw / 2.0
        }
    };
    let budget = task.sizes.first().map_or(0, |s| s.budget);
    let _ = writeln!(
        out,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"{TITLE}\">{} ({} steps)</text>",
        px + LEFT + pw / 2.0,
        py + 24.0,
        escape(&task.task),
        steps_label(budget)
    );
    // Grid lines every 0.5 (every 0.2 on narrow ranges), then expert and random.
    let step = tick_step(if hi - lo > 2.0 { 0.5 } else { 0.2 }, range);
    let (x0, x1) = (px + LEFT, px + W - RIGHT);
    let mut v = (lo / step).ceil() * step;
    while v <= hi + 1e-9 {
        let label = if v.abs() < 1e-9 { 0.0 } else { v };
        let yv = y(v);
        let _ = writeln!(
            out,
            "<line x1=\"{x0:.1}\" x2=\"{x1:.1}\" y1=\"{yv:.1}\" y2=\"{yv:.1}\" stroke=\"#e4e4e4\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" font-size=\"{TICK}\">{label:.1}</text>",
            x0 - 5.0,
            yv + 5.0
        );
        v += step;
    }
    for level in [1.0, 0.0] {
        let _ = writeln!(
            out,
            "<line x1=\"{x0:.1}\" x2=\"{x1:.1}\" y1=\"{yv:.1}\" y2=\"{yv:.1}\" stroke=\"#777\" stroke-dasharray=\"5 4\"/>",
            yv = y(level)
        );
    }
    for &n in &sizes {
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"{TICK}\">{n}</text>",
            x(n),
            py + H - BOTTOM + 19.0
        );
    }
    let _ = writeln!(
        out,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"{LABEL}\">expert trajectories</text>",
        px + LEFT + pw / 2.0,
        py + H - 12.0
    );
    let _ = writeln!(
        out,
        "<text transform=\"translate({:.1} {:.1}) rotate(-90)\" text-anchor=\"middle\" font-size=\"{LABEL}\">scaled score</text>",
        px + 15.0,
        py + TOP + ph / 2.0
    );
    for name in crate::summary::learners_in(&task.sizes) {
        let color = name.color();
        let series: Vec<(usize, (f64, f64, f64))> = task
            .sizes
            .iter()
            .filter_map(|s| {
                let l = s.learners.iter().find(|l| l.name == name)?;
                (!l.scores.is_empty()).then(|| (s.trajectories, point(l)))
            })
            .collect();
        if series.len() > 1 {
            let upper = series
                .iter()
                .map(|(n, p)| format!("{:.1},{:.1}", x(*n), y(p.2)));
            let lower = series
                .iter()
                .rev()
                .map(|(n, p)| format!("{:.1},{:.1}", x(*n), y(p.1)));
            let band: Vec<String> = upper.chain(lower).collect();
            let _ = writeln!(
                out,
                "<polygon points=\"{}\" fill=\"{color}\" fill-opacity=\"0.18\" stroke=\"none\"/>",
                band.join(" ")
            );
            let line: Vec<String> = series
                .iter()
                .map(|(n, p)| format!("{:.1},{:.1}", x(*n), y(p.0)))
                .collect();
            let _ = writeln!(
                out,
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"2.5\"/>",
                line.join(" ")
            );
        }
        for (n, (p, lo, hi)) in &series {
            let cx = x(*n);
            // The interval as a whisker too, so that a single size still shows it.
            let _ = writeln!(
                out,
                "<line x1=\"{cx:.1}\" x2=\"{cx:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"{color}\" stroke-width=\"1.5\"/><circle cx=\"{cx:.1}\" cy=\"{:.1}\" r=\"3.5\" fill=\"{color}\"/>",
                y(*lo),
                y(*hi),
                y(*p)
            );
        }
    }
}

/// The aggregate plot: each learner's IQM across the grid with its interval (left), and the
/// probability that EB-GAIL beats each other learner with its interval (right; 0.5 is a tie).
pub fn aggregate_svg(a: &Aggregate) -> String {
    const ROW: f64 = 44.0;
    const PANEL: f64 = 520.0;
    const NAMES: f64 = 150.0;
    const TOP: f64 = 72.0;
    const PAD: f64 = 30.0;
    let rows = a.learners.len().max(a.improvement.len()).max(1);
    let height = TOP + rows as f64 * ROW + 60.0;
    let mut body = String::new();
    let pct = 100.0 * a.confidence;
    let headings = [
        format!("IQM of scaled scores ({pct:.0}% CI)"),
        format!("P(EB-GAIL > X) ({pct:.0}% CI)"),
    ];
    for (k, heading) in headings.iter().enumerate() {
        let _ = writeln!(
            body,
            "<text x=\"{:.1}\" y=\"30\" text-anchor=\"middle\" font-size=\"20\">{}</text>",
            k as f64 * PANEL + NAMES + (PANEL - NAMES - PAD) / 2.0,
            escape(heading)
        );
    }
    let _ = writeln!(
        body,
        "<text x=\"{:.1}\" y=\"54\" text-anchor=\"middle\" font-size=\"15\" fill=\"#555\">across {} comparisons (task x dataset size), stratified bootstrap, {} resamples</text>",
        PANEL, a.comparisons, a.resamples
    );
    // One interval row: a name, a bar from lo to hi and a dot at the point.
    let mut interval_rows = |panel: usize,
                             lo_hi: (f64, f64),
                             items: Vec<(String, &'static str, stats::Interval)>,
                             marks: &[f64]| {
        let x0 = panel as f64 * PANEL + NAMES;
        let w = PANEL - NAMES - PAD;
        let (lo, hi) = lo_hi;
        let x = |v: f64| x0 + (v - lo) / (hi - lo) * w;
        let bottom = TOP + rows as f64 * ROW;
        for &m in marks {
            let _ = writeln!(
                body,
                "<line x1=\"{xm:.1}\" x2=\"{xm:.1}\" y1=\"{TOP:.1}\" y2=\"{bottom:.1}\" stroke=\"#888\" stroke-dasharray=\"5 4\"/>",
                xm = x(m)
            );
        }
        let ticks = 5;
        for t in 0..=ticks {
            let v = lo + (hi - lo) * t as f64 / ticks as f64;
            let _ = writeln!(
                body,
                "<line x1=\"{xv:.1}\" x2=\"{xv:.1}\" y1=\"{bottom:.1}\" y2=\"{:.1}\" stroke=\"#444\"/><text x=\"{xv:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"15\">{v:.2}</text>",
                bottom + 5.0,
                bottom + 24.0,
                xv = x(v)
            );
        }
        for (row, (name, color, i)) in items.iter().enumerate() {
            let cy = TOP + (row as f64 + 0.5) * ROW;
            let _ = writeln!(
                body,
                "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" font-size=\"17\">{}</text><rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"16\" fill=\"{color}\" fill-opacity=\"0.55\"/><line x1=\"{xp:.1}\" x2=\"{xp:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\" stroke-width=\"2.5\"/>",
                x0 - 10.0,
                cy + 6.0,
                escape(name),
                x(i.lo),
                cy - 8.0,
                (x(i.hi) - x(i.lo)).max(1.5),
                cy - 11.0,
                cy + 11.0,
                xp = x(i.point)
            );
        }
    };
    let lo = a
        .learners
        .iter()
        .map(|l| l.iqm.lo)
        .fold(0.0f64, f64::min)
        .floor();
    let hi = a
        .learners
        .iter()
        .map(|l| l.iqm.hi)
        .fold(1.0f64, f64::max)
        .max(1.0);
    let hi = (hi * 5.0).ceil() / 5.0;
    interval_rows(
        0,
        (lo, hi),
        a.learners
            .iter()
            .map(|l| (l.name.display_name().to_owned(), l.name.color(), l.iqm))
            .collect(),
        &[0.0, 1.0],
    );
    interval_rows(
        1,
        (0.0, 1.0),
        a.improvement
            .iter()
            .map(|i| {
                (
                    format!("X = {}", i.over.display_name()),
                    i.over.color(),
                    i.probability,
                )
            })
            .collect(),
        &[0.5],
    );
    page(2.0 * PANEL, height, &body)
}

/// Writes `DIR/NAME.svg` and `DIR/NAME.png`, each atomically.
pub fn write_figure(dir: &Path, name: &str, svg: &str) -> Result<()> {
    write_figure_at(dir, name, svg, PNG_SCALE)
}

/// [`write_figure`] with the PNG at `scale` pixels per SVG unit (a figure of many fine
/// cells, whose PNG at the usual scale would be megabytes, is clear enough at 1).
pub fn write_figure_at(dir: &Path, name: &str, svg: &str, scale: f32) -> Result<()> {
    let path = dir.join(format!("{name}.svg"));
    write_atomically(&path, svg.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    let path = dir.join(format!("{name}.png"));
    let png = png_at(svg, scale).with_context(|| format!("rendering {}", path.display()))?;
    write_atomically(&path, &png).with_context(|| format!("writing {}", path.display()))
}

/// Renders one of this module's SVGs to PNG bytes at `PNG_SCALE` pixels per unit.
pub fn png(svg: &str) -> Result<Vec<u8>> {
    png_at(svg, PNG_SCALE)
}

/// Renders an SVG to PNG bytes at `scale` pixels per unit.
pub fn png_at(svg: &str, scale: f32) -> Result<Vec<u8>> {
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
        (size.width() * scale).ceil() as u32,
        (size.height() * scale).ceil() as u32,
    );
    let mut pixmap = tiny_skia::Pixmap::new(w, h)
        .with_context(|| format!("a {w}x{h} pixel figure is too large to render"))?;
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().context("encoding the figure as PNG")
}

/// `75k`, `1.5M`: axis labels that fit.
pub fn steps_label(s: u64) -> String {
    match s {
        0 => "0".to_owned(),
        s if s >= 1_000_000 => format!("{}M", s as f64 / 1e6),
        s => format!("{}k", s as f64 / 1e3),
    }
}

/// `s` with the characters SVG text cannot hold as they are (`&`, `<`, `>`) escaped.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::summary::LearnerSummary;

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
                    name: LearnerName::ALL[k],
                    scores: vec![m - 0.05, m + 0.05],
                    mean: m,
                    std: 0.05,
                    returns: vec![0.0, 0.0],
                    mean_wall_seconds: 1.0,
                    iqm: None,
                    last_fifth_change: None,
                    speed: None,
                    mean_time_spent: None,
                })
                .collect(),
            improvements: Vec::new(),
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

    fn grid(task: &str, points: &[(usize, f64)]) -> TaskGrid {
        TaskGrid {
            task: task.to_owned(),
            sizes: points
                .iter()
                .map(|&(n, m)| {
                    let mut s = summary(task, &[m]);
                    s.trajectories = n;
                    s.learners[0].name = LearnerName::Ebgail;
                    s.learners[0].iqm = Some(stats::Interval {
                        point: m,
                        lo: m - 0.1,
                        hi: m + 0.1,
                    });
                    s
                })
                .collect(),
        }
    }

    /// One task's sheet is one panel wide, narrower than four learners' names: the page
    /// widens to the legend's end, so that no name is cut off.
    #[test]
    fn a_one_task_sheet_is_as_wide_as_its_legend() {
        let mut one = grid("hopper-mujoco", &[(4, 0.5), (25, 0.9)]);
        for size in &mut one.sizes {
            let ours = size.learners[0].clone();
            size.learners = [
                LearnerName::Bc,
                LearnerName::Gcl,
                LearnerName::Gail,
                LearnerName::Ebgail,
            ]
            .map(|name| crate::summary::LearnerSummary {
                name,
                ..ours.clone()
            })
            .to_vec();
        }
        let svg = figure2_svg(&[one]);
        let width: f64 = svg
            .split("width=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .and_then(|w| w.parse().ok())
            .unwrap();
        assert!(width > sheet::W, "{width}");
        // The last name starts inside the page with room for its letters.
        let last = svg.find(">EB-GAIL</text>").unwrap();
        let x: f64 = svg[..last]
            .rsplit("<text x=\"")
            .next()
            .and_then(|s| s.split('"').next())
            .and_then(|x| x.parse().ok())
            .unwrap();
        assert!(
            x + 11.0 * 7.0 <= width,
            "EB-GAIL at {x} on a page {width} wide"
        );
    }

    #[test]
    fn figure2_lays_out_twelve_tasks_four_to_a_row_with_the_interval_as_a_band() {
        let tasks: Vec<TaskGrid> = (0..12)
            .map(|k| grid(&format!("task{k}"), &[(1, 0.2), (10, 0.8)]))
            .collect();
        let svg = figure2_svg(&tasks);
        let (w, h) = (4.0 * sheet::W, sheet::LEGEND + 3.0 * sheet::H);
        assert!(
            svg.contains(&format!("width=\"{w}\" height=\"{h}\"")),
            "4 x 3 panels"
        );
        for k in 0..12 {
            assert!(svg.contains(&format!("task{k} (300k steps)")));
        }
        let bytes = png(&svg).unwrap();
        // Panel 0, halfway between the two sizes: the line is at 0.5 and the band spans
        // 0.4-0.6, so 0.45 is inside the band (EB-GAIL's colour, light) and 0.7 outside it.
        let (pw, ph) = (
            sheet::W - sheet::LEFT - sheet::RIGHT,
            sheet::H - sheet::TOP - sheet::BOTTOM,
        );
        let range = y_range([0.1, 0.2, 0.3, 0.7, 0.8, 0.9].into_iter());
        let y = |v: f64| sheet::LEGEND + sheet::TOP + (range.1 - v) / (range.1 - range.0) * ph;
        let mid = sheet::LEFT + pw / 2.0;
        let inside = pixel(&bytes, mid, y(0.45));
        let ours = [0xc4, 0x4e, 0x52];
        for c in 0..3 {
            // 18% of the colour over white.
            let want = 255.0 - 0.18 * (255.0 - f64::from(ours[c]));
            assert!(
                (f64::from(inside[c]) - want).abs() < 8.0,
                "band, got {inside:?}"
            );
        }
        assert_eq!(
            pixel(&bytes, mid, y(0.7)),
            [255, 255, 255, 255],
            "outside the band"
        );
    }

    #[test]
    fn a_learner_keeps_its_colour_whatever_the_order_of_learners() {
        let mut two = summary("t", &[0.5, 0.9]);
        two.learners[0].name = LearnerName::Ebgail;
        two.learners[1].name = LearnerName::Gail;
        let svg = scores_svg(&two);
        let first_bar = svg.find("<rect x=").unwrap();
        let ebgail_colour = svg[first_bar..].find("#c44e52").unwrap();
        let gail_colour = svg[first_bar..].find("#55a868").unwrap();
        assert!(
            ebgail_colour < gail_colour,
            "EB-GAIL's bar comes first, in its own colour"
        );
    }

    #[test]
    fn the_aggregate_plot_draws_every_learner_and_every_probability() {
        let a = Aggregate {
            comparisons: 3,
            resamples: 10_000,
            confidence: 0.95,
            seed: 0,
            learners: [LearnerName::Bc, LearnerName::Gail, LearnerName::Ebgail]
                .into_iter()
                .map(|name| crate::summary::AggregateLearner {
                    name,
                    comparisons: 3,
                    runs: 15,
                    iqm: stats::Interval {
                        point: 0.8,
                        lo: 0.7,
                        hi: 0.9,
                    },
                })
                .collect(),
            improvement: [LearnerName::Bc, LearnerName::Gail]
                .into_iter()
                .map(|over| crate::summary::Improvement {
                    learner: LearnerName::Ebgail,
                    over,
                    comparisons: 3,
                    probability: stats::Interval {
                        point: 0.6,
                        lo: 0.4,
                        hi: 0.8,
                    },
                })
                .collect(),
            speed: Vec::new(),
            sooner: Vec::new(),
        };
        let svg = aggregate_svg(&a);
        for label in [
            "BC",
            "GAIL",
            "EB-GAIL",
            "X = BC",
            "X = GAIL",
            "across 3 comparisons",
        ] {
            assert!(svg.contains(label), "{label}");
        }
        assert!(png(&svg).unwrap().starts_with(b"\x89PNG"));
    }
}
