//! Generalised advantage estimation (Schulman et al. 2016, "High-dimensional continuous control
//! using generalized advantage estimation", eq. 16).

/// How the trajectory goes on after a step: what its TD target bootstraps from. A cut
/// episode carries `C`: while collecting, the index of the state it was cut in among the
/// batch's cut observations (`Boundary<usize>`, as [`crate::Rollouts`] records it); for
/// [`gae`], that state's value estimate `V(s_{t+1})` (`Boundary<f32>`, by
/// [`Boundary::map_cut`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Boundary<C = usize> {
    /// The next step of the batch is the next step of the same episode.
    Continues,
    /// The episode ended inside the MDP: the value after it is 0, no bootstrap.
    Terminated,
    /// The episode was cut (time limit, or the end of the sampling window) in a non-terminal
    /// state: bootstrap from it.
    Cut(C),
}

impl<C> Boundary<C> {
    /// The same boundary with a cut's payload mapped by `f`.
    pub fn map_cut<D>(self, f: impl FnOnce(C) -> D) -> Boundary<D> {
        match self {
            Boundary::Continues => Boundary::Continues,
            Boundary::Terminated => Boundary::Terminated,
            Boundary::Cut(c) => Boundary::Cut(f(c)),
        }
    }
}

/// Advantages `A_t` and value targets `A_t + V(s_t)` for one batch.
#[derive(Clone, Debug, PartialEq)]
pub struct Advantages {
    /// `A_t = sum_k (gamma lambda)^k delta_{t+k}` within the episode.
    pub advantages: Vec<f32>,
    /// TD(lambda) returns `A_t + V(s_t)`: the regression targets of the value function.
    pub returns: Vec<f32>,
}

/// Computes GAE over a batch of consecutive steps.
///
/// `rewards[t]`, `values[t] = V(s_t)` and `ends[t]` describe step `t`; steps of one episode are
/// consecutive, and an episode boundary is any `ends[t]` other than [`Boundary::Continues`].
/// With `delta_t = r_t + gamma V(s_{t+1}) - V(s_t)` (`V(s_{t+1})` being `values[t + 1]`, 0 after
/// a termination, or the given `next_value` after a cut):
/// `A_t = delta_t + gamma lambda A_{t+1}` inside an episode, `A_t = delta_t` at its last step.
/// Sums run in f64 so that 1000-step episodes lose no precision.
///
/// # Panics
/// If the slices differ in length, or the last step says [`Boundary::Continues`] (the batch must
/// end on an episode boundary or a cut).
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    ends: &[Boundary<f32>],
    gamma: f64,
    lambda: f64,
) -> Advantages {
    let n = rewards.len();
    assert_eq!(values.len(), n, "gae: values and rewards differ in length");
    assert_eq!(ends.len(), n, "gae: ends and rewards differ in length");
    assert!(
        n == 0 || ends[n - 1] != Boundary::Continues,
        "gae: the last step of a batch must end its episode or be a cut"
    );
    let mut advantages = vec![0.0f32; n];
    let mut returns = vec![0.0f32; n];
    let mut next_advantage = 0.0f64;
    for t in (0..n).rev() {
        let (next_value, continues) = match ends[t] {
            Boundary::Continues => (f64::from(values[t + 1]), true),
            Boundary::Terminated => (0.0, false),
            Boundary::Cut(next_value) => (f64::from(next_value), false),
        };
        let delta = f64::from(rewards[t]) + gamma * next_value - f64::from(values[t]);
        let a = if continues {
            delta + gamma * lambda * next_advantage
        } else {
            delta
        };
        advantages[t] = a as f32;
        returns[t] = (a + f64::from(values[t])) as f32;
        next_advantage = a;
    }
    Advantages {
        advantages,
        returns,
    }
}

/// Shifts and scales `x` in place to mean 0 and standard deviation 1 (TRPO's standardised
/// advantages); a constant batch becomes all zeros.
pub fn standardize(x: &mut [f32]) {
    if x.is_empty() {
        return;
    }
    let n = x.len() as f64;
    let mean = x.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = x
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / n;
    let scale = 1.0 / (var.sqrt() + 1e-8);
    for v in x {
        *v = ((f64::from(*v) - mean) * scale) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f32], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (i, (&x, &y)) in a.iter().zip(b).enumerate() {
            assert!((f64::from(x) - y).abs() < 1e-6, "index {i}: {x} vs {y}");
        }
    }

    /// Two episodes in one batch, worked by hand with gamma = 0.9, lambda = 0.5 (gamma lambda =
    /// 0.45):
    ///
    /// Episode 1 terminates after 3 steps: r = (1, 2, 3), V = (0.5, 1.0, 1.5).
    ///   delta_2 = 3 + 0.9 * 0   - 1.5 = 1.5                 A_2 = 1.5
    ///   delta_1 = 2 + 0.9 * 1.5 - 1.0 = 2.35                A_1 = 2.35 + 0.45 * 1.5   = 3.025
    ///   delta_0 = 1 + 0.9 * 1.0 - 0.5 = 1.4                 A_0 = 1.4  + 0.45 * 3.025 = 2.76125
    /// Episode 2 is truncated after 2 steps in a state with V = 10: r = (0, 1), V = (2, 4).
    ///   delta_4 = 1 + 0.9 * 10  - 4   = 6                   A_4 = 6
    ///   delta_3 = 0 + 0.9 * 4   - 2   = 1.6                 A_3 = 1.6 + 0.45 * 6 = 4.3
    /// Returns are A + V. Had episode 2 been treated as terminated, A_4 would be -3 instead: the
    /// bootstrap is what distinguishes a time limit from a failure.
    #[test]
    fn matches_a_hand_computed_batch_with_a_terminated_and_a_truncated_episode() {
        let rewards = [1.0, 2.0, 3.0, 0.0, 1.0];
        let values = [0.5, 1.0, 1.5, 2.0, 4.0];
        let ends = [
            Boundary::Continues,
            Boundary::Continues,
            Boundary::Terminated,
            Boundary::Continues,
            Boundary::Cut(10.0),
        ];
        let out = gae(&rewards, &values, &ends, 0.9, 0.5);
        close(&out.advantages, &[2.76125, 3.025, 1.5, 4.3, 6.0]);
        close(&out.returns, &[3.26125, 4.025, 3.0, 6.3, 10.0]);
    }

    #[test]
    fn lambda_one_gives_discounted_returns_minus_values() {
        // With lambda = 1 and a terminated episode, A_t + V_t is the discounted return.
        let rewards = [1.0, 1.0, 1.0];
        let values = [0.3, -2.0, 7.0];
        let ends = [
            Boundary::Continues,
            Boundary::Continues,
            Boundary::Terminated,
        ];
        let out = gae(&rewards, &values, &ends, 0.5, 1.0);
        close(&out.returns, &[1.75, 1.5, 1.0]);
    }

    #[test]
    fn an_empty_batch_has_no_advantages() {
        let out = gae(&[], &[], &[], 0.9, 0.5);
        assert!(out.advantages.is_empty() && out.returns.is_empty());
    }

    #[test]
    #[should_panic(expected = "must end its episode or be a cut")]
    fn a_batch_must_not_end_in_the_middle_of_an_episode() {
        gae(
            &[1.0, 1.0],
            &[0.0, 0.0],
            &[Boundary::Terminated, Boundary::Continues],
            0.9,
            0.5,
        );
    }

    #[test]
    fn standardize_gives_zero_mean_unit_std() {
        let mut x = [1.0, 2.0, 3.0, 4.0];
        standardize(&mut x);
        let mean: f32 = x.iter().sum::<f32>() / 4.0;
        let var: f32 = x.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / 4.0;
        assert!(mean.abs() < 1e-6 && (var - 1.0).abs() < 1e-5);
        let mut c = [5.0; 3];
        standardize(&mut c);
        assert_eq!(c, [0.0; 3]);
        // A spread below the guard is shrunk, not blown up: std 1e-8 over std + 1e-8 = 1/2.
        let mut tiny = [0.0, 2e-8];
        standardize(&mut tiny);
        assert!(
            (tiny[0] + 0.5).abs() < 1e-6 && (tiny[1] - 0.5).abs() < 1e-6,
            "{tiny:?}"
        );
        let mut empty: [f32; 0] = [];
        standardize(&mut empty);
    }
}
