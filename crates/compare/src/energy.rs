//! `compare energy`: the learned reward drawn over the state plane, the paper's central object.
//!
//! EB-GAIL's energy D(s, a) is trained to be low on the expert's pairs and pushed up to the
//! margin on the policy's; GAIL's discriminator is trained to tell the two apart. Each panel
//! draws one model at one iteration of one run over a plane of states, at the policy's own
//! (mean) action in each state, with the expert's and the policy's states on top and the
//! level line that separates "expert-like" from "policy-like": the margin m for EB-GAIL, the
//! logit 0 (D = 1/2) for GAIL. Low is expert-like in both.
//!
//! The models are not saved with the runs. The run is trained again from its run file
//! ([`crate::run::retrain`]), which checks that the retrained run is the recorded one bit for
//! bit, and the models are read off it at the iterations asked for: a committed run file is
//! then all it takes to draw its model at any iteration, at the cost of rerunning it (seconds
//! on mountain car, a few minutes on the swing-up).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result, bail};
use envs::Env;
use imitation::{EVALUATION_SEED, Learner, run_episode};
use nn::ActionMode;

use crate::figure::{escape, page, write_figure_at};
use crate::learners::LearnerName;
use crate::run_file::RunResult;

/// A plane through a task's states: two coordinates to draw, and a state for each point.
pub struct Plane {
    /// The task.
    pub task: &'static str,
    /// The coordinates' names.
    pub axes: [&'static str; 2],
    /// An observation's coordinates on the plane.
    pub project: fn(&[f32]) -> [f64; 2],
    /// The observation at a point of the plane.
    pub lift: fn([f64; 2], &mut [f32]),
    /// The range drawn of the first coordinate, when it is fixed (an angle); else the data's.
    pub x_range: Option<[f64; 2]>,
}

/// The tasks whose states have a plane worth drawing.
pub const PLANES: [Plane; 2] = [
    Plane {
        task: "mountain-car",
        axes: ["position", "velocity"],
        project: |o| [f64::from(o[0]), f64::from(o[1])],
        lift: |[x, v], o| {
            o[0] = x as f32;
            o[1] = v as f32;
        },
        x_range: None,
    },
    // The observation is (x, x', cos theta, sin theta, theta'); the slice holds the cart at
    // rest at the centre, and the states drawn on it are projected onto (theta, theta').
    Plane {
        task: "cartpole-swingup",
        axes: ["pole angle (0 upright)", "angular velocity"],
        project: |o| [f64::from(o[3]).atan2(f64::from(o[2])), f64::from(o[4])],
        lift: |[theta, omega], o| {
            o[0] = 0.0;
            o[1] = 0.0;
            o[2] = theta.cos() as f32;
            o[3] = theta.sin() as f32;
            o[4] = omega as f32;
        },
        x_range: Some([-std::f64::consts::PI, std::f64::consts::PI]),
    },
];

/// Cells per side of each panel's grid.
const GRID: usize = 48;
/// Episodes of the policy whose states are drawn, and the most points drawn per side.
const POLICY_EPISODES: u64 = 5;
const MAX_POINTS: usize = 300;

/// One model at one iteration.
struct Snapshot {
    iteration: usize,
    /// `GRID * GRID` scores, row by row from the plane's lowest second coordinate.
    scores: Vec<f64>,
    /// The policy's states on the plane.
    policy: Vec<[f64; 2]>,
}

/// One run's snapshots.
struct Drawn {
    learner: LearnerName,
    seed: u64,
    level: f64,
    level_name: String,
    snapshots: Vec<Snapshot>,
}

/// Retrains each run, reads its reward model off at `iterations` (1-based, at most the run's)
/// and writes the panels as `OUT.svg` and `OUT.png`: a row per run, a column per iteration.
///
/// # Errors
/// Runs of different tasks or of a task without a [`Plane`], a learner without a reward
/// model, an iteration past a run's last, or a retrained run that is not the recorded one.
pub fn draw_energy(
    runs: &[(String, RunResult)],
    iterations: &[usize],
    experts_dir: &Path,
    out: &Path,
) -> Result<()> {
    let task = &runs[0].1.settings.task;
    if let Some((name, _)) = runs.iter().find(|(_, r)| &r.settings.task != task) {
        bail!("{name}: another task than {task}; one figure draws one task");
    }
    let plane = PLANES.iter().find(|p| p.task == task).with_context(|| {
        let tasks: Vec<&str> = PLANES.iter().map(|p| p.task).collect();
        format!(
            "{task} has no plane to draw on (tasks with one: {})",
            tasks.join(", ")
        )
    })?;
    for (name, run) in runs {
        if !run.learner.takes_env_steps() {
            bail!("{name}: {} learns no reward to draw", run.learner);
        }
        if let Some(&k) = iterations.iter().find(|&&k| k == 0 || k > run.iterations) {
            bail!(
                "--iterations {k}: {name} ran iterations 1 to {}",
                run.iterations
            );
        }
    }
    let demos = expert_states(experts_dir, task, runs[0].1.settings.trajectories, plane)?;
    // The plane's extent: the expert's states and the retrained policies' would each do;
    // the expert's are known before any retraining, so every panel shares them.
    let bounds = extent(&demos, plane);
    let mut drawn = Vec::new();
    for (name, run) in runs {
        eprintln!("retraining {name} ({} iterations)", run.iterations);
        let mut snapshots = Vec::new();
        let mut observe = |iteration: usize, learner: &dyn Learner| -> Result<()> {
            if iterations.contains(&iteration) {
                snapshots.push(snapshot(iteration, learner, plane, &bounds, task)?);
            }
            Ok(())
        };
        crate::run::retrain(run, experts_dir, &mut observe)
            .with_context(|| format!("retraining {name}"))?;
        let (level, level_name) = match run.learner {
            LearnerName::Ebgail | LearnerName::EbgailPaper => {
                let m = run
                    .config
                    .as_ref()
                    .and_then(|c| c.get("margin")?.as_f64())
                    .context("an EB-GAIL run records its margin")?;
                (m, format!("D = m = {m}"))
            }
            LearnerName::Gcl => (f64::NAN, String::new()),
            _ => (0.0, "D = 1/2".to_owned()),
        };
        drawn.push(Drawn {
            learner: run.learner,
            seed: run.seed,
            level,
            level_name,
            snapshots,
        });
    }
    let svg = energy_svg(plane, &bounds, &demos, &drawn, &runs[0].1);
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty());
    let name = out
        .file_name()
        .and_then(|s| s.to_str())
        .context("--out names no file")?
        .trim_end_matches(".svg");
    write_figure_at(dir.unwrap_or(Path::new(".")), name, &svg, 1.25)
}

/// The expert's states on the plane, from the demonstrations a run of `trajectories` sees.
fn expert_states(
    experts_dir: &Path,
    task: &str,
    trajectories: usize,
    plane: &Plane,
) -> Result<Vec<[f64; 2]>> {
    let spec = envs::make(task)?.spec().clone();
    let expert = imitation::Expert::load(&experts_dir.join(task), &spec)?;
    // The committed demonstrations, or as many of them as the run saw.
    let committed = expert.demos.num_episodes();
    let demos = expert.demos.first_episodes(trajectories.min(committed))?;
    let od = demos.obs_dim;
    Ok(thin(
        demos.obs.chunks(od).map(|o| (plane.project)(o)).collect(),
    ))
}

/// At most [`MAX_POINTS`] of `points`, evenly spaced.
fn thin(points: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    let stride = points.len().div_ceil(MAX_POINTS).max(1);
    points.into_iter().step_by(stride).collect()
}

/// The drawn ranges: the expert's states padded by a third of their spread each way (the
/// policy strays), the plane's own range where it has one.
fn extent(points: &[[f64; 2]], plane: &Plane) -> [[f64; 2]; 2] {
    let mut out = [[0.0; 2]; 2];
    for (k, range) in out.iter_mut().enumerate() {
        let (lo, hi) = points
            .iter()
            .map(|p| p[k])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        let pad = ((hi - lo) / 3.0).max(1e-3);
        *range = [lo - pad, hi + pad];
    }
    if let Some(x) = plane.x_range {
        out[0] = x;
    }
    out
}

/// The model's scores over the grid and the policy's states, now.
fn snapshot(
    iteration: usize,
    learner: &dyn Learner,
    plane: &Plane,
    bounds: &[[f64; 2]; 2],
    task: &str,
) -> Result<Snapshot> {
    let policy = learner.snapshot();
    let (od, ad) = (policy.policy.obs_dim(), policy.policy.act_dim());
    let mut obs = vec![0.0f32; GRID * GRID * od];
    for (cell, o) in obs.chunks_mut(od).enumerate() {
        let (i, j) = (cell % GRID, cell / GRID);
        (plane.lift)(centre(bounds, i, j), o);
    }
    let normalized = nn::rows_to_mat(&obs, od, Some(&policy.obs_normalizer));
    let mean = policy.policy.mean_action(normalized.as_ref());
    // The environment clips actions to [-1, 1] before it steps, and so would the pairs the
    // reward model sees.
    let acts: Vec<f32> = (0..GRID * GRID)
        .flat_map(|r| (0..ad).map(move |c| (r, c)))
        .map(|(r, c)| mean[(r, c)].clamp(-1.0, 1.0))
        .collect();
    let scores = learner
        .reward_scores(&obs, &acts)
        .context("the learner has no reward model")?;
    let mut env = envs::make(task)?;
    let mut states = Vec::new();
    for k in 0..POLICY_EPISODES {
        run_episode(
            &policy,
            &mut env,
            EVALUATION_SEED + 1_000 + k,
            ActionMode::Stochastic,
            |o, _, _| states.push((plane.project)(o)),
        )?;
    }
    Ok(Snapshot {
        iteration,
        scores: scores.iter().map(|&v| f64::from(v)).collect(),
        policy: thin(states),
    })
}

/// An axis end's label: 3 significant digits.
fn tick(v: f64) -> String {
    let digits = (2 - v.abs().max(1e-12).log10().floor() as i32).clamp(0, 6) as usize;
    format!("{v:.digits$}")
}

/// The centre of grid cell `(i, j)`: `i` along the first coordinate, `j` the second.
fn centre(bounds: &[[f64; 2]; 2], i: usize, j: usize) -> [f64; 2] {
    let at = |[lo, hi]: [f64; 2], k: usize| lo + (k as f64 + 0.5) / GRID as f64 * (hi - lo);
    [at(bounds[0], i), at(bounds[1], j)]
}

const PANEL: f64 = 250.0;
const GAP: f64 = 26.0;
const LEFT: f64 = 210.0;
const TOP: f64 = 70.0;
const BAR: f64 = 70.0;

fn energy_svg(
    plane: &Plane,
    bounds: &[[f64; 2]; 2],
    demos: &[[f64; 2]],
    drawn: &[Drawn],
    first: &RunResult,
) -> String {
    let columns = drawn.iter().map(|d| d.snapshots.len()).max().unwrap_or(1);
    let width = LEFT + columns as f64 * (PANEL + GAP) + BAR + 40.0;
    let height = TOP + drawn.len() as f64 * (PANEL + GAP + 30.0) + 30.0;
    let mut body = String::new();
    let _ = writeln!(
        body,
        "<text x=\"{LEFT}\" y=\"22\" font-size=\"15\">The learned reward on {} ({} trajectories), at the policy's own action: low is expert-like</text>",
        escape(plane.task),
        first.settings.trajectories
    );
    let _ = writeln!(
        body,
        "<text x=\"{LEFT}\" y=\"42\" fill=\"#444\"><tspan fill=\"black\">● expert's states</tspan>   <tspan fill=\"#e7298a\">● policy's states (5 episodes)</tspan>   white line: the level between expert-like and policy-like (beside each colour bar)</text>"
    );
    for (r, d) in drawn.iter().enumerate() {
        let y = TOP + r as f64 * (PANEL + GAP + 30.0);
        // One colour scale per run, shared by its iterations, from the 2nd to the 98th
        // percentile: a single outlying cell must not wash out the rest.
        let mut all: Vec<f64> = d.snapshots.iter().flat_map(|s| s.scores.clone()).collect();
        all.retain(|v| v.is_finite());
        all.sort_by(f64::total_cmp);
        let pick = |q: f64| all.get(((all.len() as f64 - 1.0) * q) as usize).copied();
        let (lo, hi) = (pick(0.02).unwrap_or(0.0), pick(0.98).unwrap_or(1.0));
        let hi = if hi > lo { hi } else { lo + 1.0 };
        let label = match d.learner {
            LearnerName::Ebgail | LearnerName::EbgailPaper => "EB-GAIL: energy D",
            LearnerName::Gcl => "GCL: cost",
            _ => "GAIL: logit of D",
        };
        let _ = writeln!(
            body,
            "<text x=\"8\" y=\"{:.1}\" font-size=\"13\" font-weight=\"bold\">{}</text><text x=\"8\" y=\"{:.1}\" fill=\"#555\">seed {}</text>",
            y + PANEL / 2.0,
            escape(label),
            y + PANEL / 2.0 + 16.0,
            d.seed
        );
        for (c, s) in d.snapshots.iter().enumerate() {
            let x = LEFT + c as f64 * (PANEL + GAP);
            heat_panel(&mut body, x, y, s, (lo, hi), d, bounds, demos);
            let _ = writeln!(
                body,
                "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">iteration {} ({} steps)</text>",
                x + PANEL / 2.0,
                y - 6.0,
                s.iteration,
                crate::figure::steps_label(
                    s.iteration as u64 * first.env_steps / first.iterations.max(1) as u64
                )
            );
            let _ = writeln!(
                body,
                "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" fill=\"#555\">{}</text>\
                 <text x=\"{x:.1}\" y=\"{:.1}\" fill=\"#555\">{}</text>\
                 <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" fill=\"#555\">{}</text>",
                x + PANEL / 2.0,
                y + PANEL + 16.0,
                escape(plane.axes[0]),
                y + PANEL + 16.0,
                tick(bounds[0][0]),
                x + PANEL,
                y + PANEL + 16.0,
                tick(bounds[0][1]),
            );
            if c == 0 {
                let _ = writeln!(
                    body,
                    "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" fill=\"#555\" transform=\"rotate(-90 {:.1} {:.1})\">{}</text>\
                     <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" fill=\"#555\">{}</text>\
                     <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" fill=\"#555\">{}</text>",
                    x - 10.0,
                    y + PANEL / 2.0,
                    x - 10.0,
                    y + PANEL / 2.0,
                    escape(plane.axes[1]),
                    x - 4.0,
                    y + 10.0,
                    tick(bounds[1][1]),
                    x - 4.0,
                    y + PANEL,
                    tick(bounds[1][0]),
                );
            }
        }
        colour_bar(
            &mut body,
            LEFT + columns as f64 * (PANEL + GAP),
            y,
            (lo, hi),
            d,
        );
    }
    page(width, height, &body)
}

#[allow(clippy::too_many_arguments)]
fn heat_panel(
    out: &mut String,
    x: f64,
    y: f64,
    s: &Snapshot,
    range: (f64, f64),
    d: &Drawn,
    bounds: &[[f64; 2]; 2],
    demos: &[[f64; 2]],
) {
    let cell = PANEL / GRID as f64;
    // One path per colour level, each row's runs of one level merged into one rectangle: a
    // tenth of the bytes of a rectangle per cell, and a PNG that compresses.
    let mut paths = vec![String::new(); LEVELS];
    for j in 0..GRID {
        let mut i = 0;
        while i < GRID {
            let level = level_of(s.scores[j * GRID + i], range);
            let start = i;
            while i < GRID && level_of(s.scores[j * GRID + i], range) == level {
                i += 1;
            }
            let _ = write!(
                paths[level],
                "M{:.1},{:.1}h{:.1}v{:.1}h{:.1}z",
                x + start as f64 * cell,
                y + PANEL - (j + 1) as f64 * cell,
                (i - start) as f64 * cell + 0.1,
                cell + 0.1,
                -((i - start) as f64 * cell + 0.1)
            );
        }
    }
    for (level, path) in paths.iter().enumerate().filter(|(_, p)| !p.is_empty()) {
        let _ = writeln!(
            out,
            "<path d=\"{path}\" fill=\"{}\" shape-rendering=\"crispEdges\"/>",
            level_colour(level)
        );
    }
    if d.level.is_finite() {
        let segments = level_line(&s.scores, d.level);
        let mut path = String::new();
        for [(ax, ay), (bx, by)] in segments {
            let _ = write!(
                path,
                "M{:.1},{:.1}L{:.1},{:.1}",
                x + ax * cell,
                y + PANEL - ay * cell,
                x + bx * cell,
                y + PANEL - by * cell
            );
        }
        let _ = writeln!(
            out,
            "<path d=\"{path}\" fill=\"none\" stroke=\"white\" stroke-width=\"1.6\"><title>{}</title></path>",
            escape(&d.level_name)
        );
    }
    let to_page = |p: &[f64; 2]| {
        let fx = (p[0] - bounds[0][0]) / (bounds[0][1] - bounds[0][0]);
        let fy = (p[1] - bounds[1][0]) / (bounds[1][1] - bounds[1][0]);
        ((0.0..=1.0).contains(&fx) && (0.0..=1.0).contains(&fy))
            .then_some((x + fx * PANEL, y + PANEL - fy * PANEL))
    };
    // Each side's dots as one path of zero-length round-capped strokes: a dot in a dozen bytes.
    for (points, colour) in [(demos, "black"), (&s.policy[..], "#e7298a")] {
        let mut path = String::new();
        for (px, py) in points.iter().filter_map(to_page) {
            let _ = write!(path, "M{px:.1},{py:.1}h0");
        }
        let _ = writeln!(
            out,
            "<path d=\"{path}\" stroke=\"{colour}\" stroke-width=\"2.6\" stroke-linecap=\"round\" fill=\"none\"/>"
        );
    }
    let _ = writeln!(
        out,
        "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{PANEL}\" height=\"{PANEL}\" fill=\"none\" stroke=\"#333\"/>"
    );
}

fn colour_bar(out: &mut String, x: f64, y: f64, (lo, hi): (f64, f64), d: &Drawn) {
    let steps = 40;
    let h = PANEL / steps as f64;
    for k in 0..steps {
        let v = lo + (k as f64 + 0.5) / steps as f64 * (hi - lo);
        let _ = write!(
            out,
            "<rect x=\"{x:.1}\" y=\"{:.2}\" width=\"14\" height=\"{:.2}\" fill=\"{}\"/>",
            y + PANEL - (k + 1) as f64 * h,
            h + 0.05,
            level_colour(level_of(v, (lo, hi)))
        );
    }
    for (v, yy) in [(hi, y + 10.0), (lo, y + PANEL)] {
        let _ = write!(
            out,
            "<text x=\"{:.1}\" y=\"{yy:.1}\" fill=\"#333\">{v:.2}</text>",
            x + 18.0
        );
    }
    if d.level.is_finite() && d.level > lo && d.level < hi {
        let ly = y + PANEL - (d.level - lo) / (hi - lo) * PANEL;
        let _ = write!(
            out,
            "<line x1=\"{x:.1}\" x2=\"{:.1}\" y1=\"{ly:.1}\" y2=\"{ly:.1}\" stroke=\"white\" stroke-width=\"2\"/><text x=\"{:.1}\" y=\"{:.1}\" fill=\"#333\">{}</text>",
            x + 14.0,
            x + 18.0,
            ly + 4.0,
            escape(&d.level_name)
        );
    }
    out.push('\n');
}

/// Colour levels of a panel.
const LEVELS: usize = 48;

/// The colour level of `v` in `[lo, hi]` (clipped).
fn level_of(v: f64, (lo, hi): (f64, f64)) -> usize {
    let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
    ((t * LEVELS as f64) as usize).min(LEVELS - 1)
}

/// The colour of a level: its centre's.
fn level_colour(level: usize) -> String {
    colour((level as f64 + 0.5) / LEVELS as f64, (0.0, 1.0))
}

/// A colour for `v` on a perceptually ordered scale (viridis's ends and middle): dark blue
/// low, yellow high.
fn colour(v: f64, (lo, hi): (f64, f64)) -> String {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let (k, f) = (
        (t.floor() as usize).min(STOPS.len() - 2),
        t - t.floor().min(3.0),
    );
    let c: Vec<u8> = (0..3)
        .map(|i| (STOPS[k][i] + f * (STOPS[k + 1][i] - STOPS[k][i])).round() as u8)
        .collect();
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// The level line `level` of a grid of values at cell centres, as segments in cell units
/// (x along the first coordinate, y up), by marching squares.
fn level_line(values: &[f64], level: f64) -> Vec<[(f64, f64); 2]> {
    let at = |i: usize, j: usize| values[j * GRID + i] - level;
    let mut segments = Vec::new();
    for j in 0..GRID - 1 {
        for i in 0..GRID - 1 {
            // Corners counter-clockwise from the bottom left, at cell centres.
            let corners = [
                (i as f64 + 0.5, j as f64 + 0.5, at(i, j)),
                (i as f64 + 1.5, j as f64 + 0.5, at(i + 1, j)),
                (i as f64 + 1.5, j as f64 + 1.5, at(i + 1, j + 1)),
                (i as f64 + 0.5, j as f64 + 1.5, at(i, j + 1)),
            ];
            let mut crossings = Vec::new();
            for k in 0..4 {
                let (ax, ay, a) = corners[k];
                let (bx, by, b) = corners[(k + 1) % 4];
                if (a < 0.0) != (b < 0.0) {
                    let t = a / (a - b);
                    crossings.push((ax + t * (bx - ax), ay + t * (by - ay)));
                }
            }
            // Two crossings: one segment; four (a saddle): pair them in order.
            for pair in crossings.chunks_exact(2) {
                segments.push([pair[0], pair[1]]);
            }
        }
    }
    segments
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_level_line_of_a_plane_crosses_where_the_plane_does() {
        // v = i - 10.2: the line x = 10.2 in cell-index units, x = 10.7 in cell units.
        let values: Vec<f64> = (0..GRID * GRID).map(|k| (k % GRID) as f64 - 10.2).collect();
        let segments = level_line(&values, 0.0);
        assert_eq!(segments.len(), GRID - 1);
        for [(ax, _), (bx, _)] in segments {
            assert!((ax - 10.7).abs() < 1e-9 && (bx - 10.7).abs() < 1e-9);
        }
    }

    #[test]
    fn colours_run_from_dark_blue_to_yellow_and_clip() {
        assert_eq!(colour(0.0, (0.0, 1.0)), "#440154");
        assert_eq!(colour(1.0, (0.0, 1.0)), "#fde725");
        assert_eq!(colour(5.0, (0.0, 1.0)), "#fde725");
        assert_eq!(colour(0.5, (0.0, 1.0)), "#21918c");
    }

    #[test]
    fn a_plane_lifts_its_points_to_states_that_project_back() {
        for plane in &PLANES {
            let od = envs::make(plane.task).unwrap().spec().obs_dim;
            let mut o = vec![0.0f32; od];
            (plane.lift)([0.3, -0.02], &mut o);
            let [a, b] = (plane.project)(&o);
            assert!(
                (a - 0.3).abs() < 1e-6 && (b + 0.02).abs() < 1e-6,
                "{}",
                plane.task
            );
        }
    }
}
