//! The backtracking line search that keeps TRPO inside its trust region.

/// What the line search did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSearchOutcome {
    /// A step was taken. When `false` the parameters are exactly the old ones.
    pub accepted: bool,
    /// Candidate steps evaluated (1 means the full step was tried only).
    pub candidates: usize,
    /// Fraction of the full step taken (0 when rejected).
    pub step_fraction: f64,
    /// Surrogate objective gain of the accepted step (0 when rejected).
    pub surrogate_gain: f64,
    /// Mean KL(old || new) of the accepted step (0 when rejected).
    pub kl: f64,
}

/// Tries `params + f * full_step` for `f = 1, shrink, shrink^2, ...` (at most `max_candidates`),
/// accepting the first candidate whose mean KL is at most `max_kl` **and** whose surrogate is
/// strictly better than `surrogate_before` (Schulman et al. 2015, App. C: shrink until the KL
/// bound holds and the surrogate improves). The references accept a step that leaves the
/// surrogate unchanged: spinningup's TRPO takes `kl <= delta and pi_l_new <= pi_l_old` (its
/// loss is minus the surrogate), OpenAI baselines' `kl <= 1.5 max_kl` and `improve >= 0`; here
/// a zero gain is refused. [`crate::TrpoConfig::kl_slack`] scales `max_kl` as baselines does.
/// `evaluate(candidate)` returns `(surrogate, kl)` of a candidate.
///
/// On success `params` holds the accepted candidate; otherwise it is restored bit for bit.
pub fn backtracking_line_search(
    params: &mut [f32],
    full_step: &[f32],
    surrogate_before: f64,
    max_kl: f64,
    shrink: f64,
    max_candidates: usize,
    mut evaluate: impl FnMut(&[f32]) -> (f64, f64),
) -> LineSearchOutcome {
    assert_eq!(
        params.len(),
        full_step.len(),
        "line search: step and params differ in length"
    );
    let old = params.to_vec();
    let mut fraction = 1.0;
    for candidate in 1..=max_candidates {
        for ((p, &o), &s) in params.iter_mut().zip(&old).zip(full_step) {
            *p = (f64::from(o) + fraction * f64::from(s)) as f32;
        }
        let (surrogate, kl) = evaluate(params);
        let gain = surrogate - surrogate_before;
        if kl.is_finite() && kl <= max_kl && gain > 0.0 {
            return LineSearchOutcome {
                accepted: true,
                candidates: candidate,
                step_fraction: fraction,
                surrogate_gain: gain,
                kl,
            };
        }
        fraction *= shrink;
    }
    params.copy_from_slice(&old);
    LineSearchOutcome {
        accepted: false,
        candidates: max_candidates,
        step_fraction: 0.0,
        surrogate_gain: 0.0,
        kl: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_old_parameters_when_no_step_improves_the_surrogate() {
        let mut params = vec![0.1f32, -0.3, 7.0];
        let before = params.clone();
        // The surrogate only gets worse along the step.
        let out =
            backtracking_line_search(&mut params, &[1.0, 1.0, 1.0], 0.0, 0.01, 0.5, 10, |p| {
                (-f64::from(p[0] - 0.1).abs(), 0.0)
            });
        assert!(!out.accepted);
        assert_eq!(out.candidates, 10);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&params), bits(&before));
    }

    #[test]
    fn shrinks_until_the_kl_bound_holds() {
        // KL grows quadratically with the step: f^2; the bound 0.01 first holds at f = 1/16.
        let mut params = vec![0.0f32];
        let out = backtracking_line_search(&mut params, &[1.0], 0.0, 0.01, 0.5, 10, |p| {
            let f = f64::from(p[0]);
            (f, f * f)
        });
        assert!(out.accepted);
        assert_eq!(out.candidates, 5);
        assert_eq!(out.step_fraction, 0.0625);
        assert_eq!(params, vec![0.0625]);
        assert_eq!((out.kl, out.surrogate_gain), (0.0625 * 0.0625, 0.0625));
    }

    /// The gain is measured from `surrogate_before`, and the bounds are as documented: a KL
    /// equal to `max_kl` is accepted, a gain of exactly 0 is not.
    #[test]
    fn accepts_a_kl_at_the_bound_and_refuses_a_zero_gain() {
        let mut params = vec![2.0f32];
        // The full step (by 2, to 4) leaves the surrogate at its old value 1.5; half of it (to
        // 3) gains 0.25 with a KL of exactly the bound.
        let out = backtracking_line_search(&mut params, &[2.0], 1.5, 0.25, 0.5, 4, |p| {
            let d = (f64::from(p[0]) - 2.0) / 4.0;
            if d == 0.5 {
                (1.5, 0.0)
            } else {
                (1.5 + d, d * d * 4.0)
            }
        });
        assert!(out.accepted, "{out:?}");
        assert_eq!((out.candidates, out.step_fraction), (2, 0.5));
        assert_eq!((out.surrogate_gain, out.kl), (0.25, 0.25));
        assert_eq!(params, vec![3.0]);
    }

    /// A rejected search reports nothing taken.
    #[test]
    fn a_rejected_search_reports_no_step() {
        let mut params = vec![0.0f32];
        let out = backtracking_line_search(&mut params, &[1.0], 0.0, 0.01, 0.5, 3, |_| (-1.0, 0.0));
        assert_eq!(
            out,
            LineSearchOutcome {
                accepted: false,
                candidates: 3,
                step_fraction: 0.0,
                surrogate_gain: 0.0,
                kl: 0.0,
            }
        );
    }

    /// A KL that is not a number (NaN, or an infinity of either sign from a broken policy) is
    /// never accepted, however good the surrogate looks.
    #[test]
    fn a_non_finite_kl_is_never_accepted() {
        for kl in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut params = vec![1.0f32];
            let out =
                backtracking_line_search(&mut params, &[1.0], 0.0, 0.01, 0.5, 3, |_| (1.0, kl));
            assert!(!out.accepted, "{kl}");
            assert_eq!(params, vec![1.0]);
        }
    }
}
