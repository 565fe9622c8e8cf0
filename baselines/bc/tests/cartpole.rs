//! BC on cart-pole from the committed expert: it must beat a random policy within a few
//! epochs, without any environment interaction.

use bc::{BcConfig, bc};
use imitation::Learner;
use testkit::{committed_expert_context, deterministic_score};

#[test]
fn bc_beats_random_on_cartpole_within_a_few_epochs() {
    let (ctx, expert) = committed_expert_context("cartpole", 4, 7);
    let config = BcConfig::for_family(ctx.spec.family);
    let mut learner = bc(&config, &ctx).unwrap();
    let mut score = f64::NAN;
    for epoch in 0..EPOCHS {
        let report = learner.train_iteration().unwrap();
        assert_eq!(report.env_steps, 0);
        let sup = report.supervised.unwrap();
        let mean_return;
        (score, mean_return) = deterministic_score(&learner, &expert);
        eprintln!(
            "epoch {epoch}: train {:.5} valid {:.5} best {:.5} eval {:.1} score {:.3} finished {}",
            sup.train_loss,
            sup.validation_loss,
            sup.best_validation_loss,
            mean_return,
            score,
            report.finished
        );
        if report.finished {
            break;
        }
    }
    assert!(
        learner.train_iteration().unwrap().finished,
        "early stopping within {EPOCHS} epochs"
    );
    assert!(score > THRESHOLD, "scaled score {score}");
}

// Measured (seed 7, 4 trajectories; `cargo test -p bc
// --test cartpole -- --nocapture`): scaled score 0.13, 0.18, then 1.00 from epoch 3; the best
// validation MSE (0.414, mostly the stochastic expert's own action noise) came at epoch 6 and
// early stopping (patience 10) ended training after epoch 16, in 0.8 s with evaluations.
const EPOCHS: usize = 30;
const THRESHOLD: f64 = 0.8;
