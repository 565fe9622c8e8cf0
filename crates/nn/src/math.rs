//! The scalar functions the reward models share, in one place so that each has one definition.

/// `ln(1 + e^x)` without overflow: `max(x, 0) + ln(1 + e^-|x|)`, exact to the last bit in both
/// tails (GAIL's rewards and losses).
pub fn softplus(x: f32) -> f32 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

/// `ln(1 + e^x)` computed as `ln_1p(e^x)` below 20 and as `x` above, the form EB-GAIL's
/// smooth-hinge reward has used since its first committed result.
///
/// It is kept beside [`softplus`], not replaced by it, because the two differ in the last bit
/// for some positive `x` (by up to 2 ulps on a grid over [-40, 40]), and every committed EB-GAIL
/// run must reproduce bit for bit. Above 20 it returns `x`, which `ln(1 + e^x)` rounds to in
/// `f32` from `x` = 17 on.
pub fn softplus_cut_at_20(x: f32) -> f32 {
    if x > 20.0 { x } else { x.exp().ln_1p() }
}

/// The logistic function `1 / (1 + e^-x)`, without overflow for large `|x|`.
pub fn sigmoid(x: f32) -> f32 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// The mean in `f64`; 0 for no values (a reward model's statistics on an empty side).
pub fn mean(x: &[f32]) -> f64 {
    x.iter().map(|&v| f64::from(v)).sum::<f64>() / x.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn softplus_and_sigmoid_golden_values() {
        // softplus(0) = ln 2; softplus(x) -> x for large x, -> e^x for very negative x.
        assert!((softplus(0.0) - std::f32::consts::LN_2).abs() < 1e-7);
        assert_eq!(softplus(100.0), 100.0);
        assert!((softplus(-30.0) - (-30.0f32).exp()).abs() < 1e-18);
        assert!((sigmoid(0.0) - 0.5).abs() < 1e-7);
        assert!((sigmoid(2.0) - 0.880_797_1).abs() < 1e-7);
        // Far out in either tail: exactly 1 and 0, never inf / inf (NaN) or a log of 0.
        assert_eq!((sigmoid(200.0), sigmoid(-200.0)), (1.0, 0.0));
        assert!((sigmoid(-30.0) - (-30.0f32).exp()).abs() < 1e-6 * (-30.0f32).exp());
        // -log sigmoid(z) = softplus(-z) and log(1 - sigmoid(z)) = -softplus(z).
        for z in [-3.0f32, -0.5, 0.0, 0.7, 4.0] {
            assert!((-sigmoid(z).ln() - softplus(-z)).abs() < 1e-5);
            assert!(((1.0 - sigmoid(z)).ln() + softplus(z)).abs() < 1e-5);
        }
    }

    /// The two softplus forms against `ln(1 + e^x)` in f64 on a grid over [-40, 40]: each
    /// within 2 ulps of it, identical for `x <= 0`, and apart by 1 or 2 ulps somewhere above; the
    /// cut at 20 returns `x` exactly, as `ln(1 + e^x)` rounded to f32 does there.
    #[test]
    fn both_softplus_forms_agree_with_the_f64_value_to_a_few_ulps() {
        let ulps = |a: f32, b: f32| (a.to_bits() as i64 - b.to_bits() as i64).abs();
        let mut most_apart = 0;
        for k in -4000..=4000 {
            let x = k as f32 * 0.01;
            let exact = (f64::from(x).exp().ln_1p()) as f32;
            let (stable, cut) = (softplus(x), softplus_cut_at_20(x));
            assert!(
                ulps(stable, exact) <= 2,
                "softplus({x}) = {stable}, exact {exact}"
            );
            assert!(ulps(cut, exact) <= 2, "cut({x}) = {cut}, exact {exact}");
            if x <= 0.0 {
                assert_eq!(stable.to_bits(), cut.to_bits(), "x = {x}");
            }
            most_apart = most_apart.max(ulps(stable, cut));
        }
        // Measured: 2. Were it 0, one form would do.
        assert!((1..=2).contains(&most_apart), "{most_apart} ulps apart");
        assert_eq!(softplus_cut_at_20(25.0), 25.0);
        assert_eq!(((25.0f64).exp().ln_1p()) as f32, 25.0);
    }

    #[test]
    fn the_mean_of_no_values_is_zero() {
        assert_eq!(mean(&[]), 0.0);
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
    }
}
