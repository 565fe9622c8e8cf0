//! Theorem 1 of the paper on the committed cart-pole swing-up demonstrations: with the expert's
//! pairs on both sides of the margin loss (the policy at the expert's occupancy measure), the
//! default energy model's loss settles at the margin `m` and no lower, and its energy comes
//! down under the margin; with random actions on the policy side it settles far below `m`
//! (`docs/energy.md`).
//!
//! Measured when written, over seeds 0-9 of this experiment (4,000 steps, 1,000 expert pairs):
//! - the minibatch loss over the last 300 steps was 4.994-5.013 (at most 0.3% from `m = 5`);
//! - the loss on all pairs at once, averaged over the measurements of the last 1,000 steps,
//!   5.0017-5.0047, against about 5.2 at the start, when 7-9% of the pairs have `D > m`;
//! - the share of pairs above the margin, averaged over the same measurements, 0.5-1.4% (a
//!   single measurement reached 8%: the energy keeps moving, and parts of it cross the margin
//!   and are pulled back);
//! - the control's minibatch loss over its last 300 steps 0.55-0.74.
//!
//! The checks need each other: with the hinge dropped from the gradient the minibatch loss
//! still averages `m`, but the energy drifts above the margin (the loss on all pairs reached
//! 25); with the policy side's gradient dropped the first three hold, and the control's loss
//! stays at 4.99.
//!
//! Whether `D` flattens (Theorem 2's constant `D*`) is printed, not asserted: the spread falls
//! from a standard deviation of 1.6-1.8 to 0.5-1.2, but only because the tail the untrained
//! network puts above the margin is pulled under it; below the margin `D` wanders (its mean
//! between 2 and 4, its standard deviation back up to 1.5 at times), and on mountain car, where
//! no pair starts above the margin, the spread does not fall at all.

use std::path::PathBuf;

use ebgail::equilibrium::{EnergySpread, EquilibriumConfig, experiment};
use envs::Env;
use imitation::Demonstrations;

const TASK: &str = "cartpole-swingup";

/// The steps whose measurements stand for where a run has settled.
const TAIL: usize = 1000;

fn mean(spreads: &[EnergySpread], f: impl Fn(&EnergySpread) -> f64) -> f64 {
    spreads.iter().map(f).sum::<f64>() / spreads.len() as f64
}

#[test]
fn with_the_expert_on_both_sides_the_margin_loss_settles_at_the_margin() {
    let spec = envs::make(TASK).unwrap().spec().clone();
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../experts")
        .join(TASK)
        .join("demos.npz");
    let demos = Demonstrations::load(&path, &spec).unwrap();
    let step = envs::protocol(TASK).unwrap().demonstration_step;
    let config = EquilibriumConfig::new(spec.family, step);
    assert_eq!(config.model.margin, 5.0);
    let m = f64::from(config.model.margin);
    let result = experiment(&demos, &config);
    let (same, control) = (&result.expert, &result.control);
    eprintln!("{} expert pairs", result.pairs);
    let tail = same.tail_spreads(TAIL);
    assert_eq!(tail.len(), TAIL / config.measure_every);

    let (start, end) = (same.first(), same.last());
    eprintln!(
        "D on the expert pairs: std {:.3} -> {:.3}, 5-95% {:.2}-{:.2} -> {:.2}-{:.2}, mean {:.2} -> {:.2}; std over the last {TAIL} steps {:.3}",
        start.std,
        end.std,
        start.p05,
        start.p95,
        end.p05,
        end.p95,
        start.mean,
        end.mean,
        mean(tail, |s| s.std)
    );

    // The untrained network puts a tail of pairs above the margin; without it the checks on
    // the value and on that share below would hold from the first step and prove nothing.
    assert!(
        start.above_margin > 0.05 && start.value > m + 0.1,
        "at the start {:.1}% of the pairs are above the margin, loss {:.4}",
        100.0 * start.above_margin,
        start.value
    );
    let loss = same.tail_loss(300);
    assert!(
        (loss - m).abs() < 0.01 * m,
        "minibatch loss over the last 300 steps {loss:.4}, margin {m}"
    );
    let value = mean(tail, |s| s.value);
    assert!(
        value - m < 0.02,
        "loss on all pairs over the last {TAIL} steps {value:.4}, margin {m}"
    );
    let above = mean(tail, |s| s.above_margin);
    assert!(
        above < 0.03,
        "{:.2}% of the pairs above the margin over the last {TAIL} steps",
        100.0 * above
    );

    let control_loss = control.tail_loss(300);
    assert!(
        control_loss < 0.3 * m,
        "with random actions on the policy side the loss settles at {control_loss:.3}, margin {m}"
    );
}
