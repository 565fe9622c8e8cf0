//! `GaussianPolicy`: closed forms, gradients against finite differences, and the exact
//! Fisher-vector product against a finite-difference Hessian-vector product of the mean KL.

use faer::Mat;
use nn::{GaussianPolicy, GaussianPolicyConfig, MlpCache, Rng, fisher_vector_product};
use rand::{Rng as _, SeedableRng};

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// A small policy with non-trivial mean and log-std (scale_last 1 so the mean is not ~0).
fn policy(seed: u64) -> GaussianPolicy {
    let mut cfg = GaussianPolicyConfig::new(4, 3);
    cfg.hidden = vec![16, 16];
    cfg.scale_last = 1.0;
    cfg.init_log_std = -0.3;
    let mut rng = Rng::seed_from_u64(seed);
    let mut p = GaussianPolicy::new(&cfg, &mut rng);
    for (j, l) in p.log_std_mut().iter_mut().enumerate() {
        *l += 0.2 * j as f32;
    }
    p
}

fn obs(n: usize, seed: u64) -> Mat<f32> {
    let mut rng = Rng::seed_from_u64(seed);
    Mat::from_fn(n, 4, |_, _| rng.random_range(-1.0f32..1.0))
}

#[test]
fn log_prob_entropy_kl_match_closed_forms() {
    let p = policy(0);
    let o = obs(5, 1);
    let mu = p.mean_action(o.as_ref());
    let acts = Mat::<f32>::from_fn(5, 3, |i, j| mu[(i, j)] + 0.3 * (i as f32 - j as f32));
    let lp = p.log_prob(o.as_ref(), acts.as_ref());
    for i in 0..5 {
        // Product of 1-D normal densities, each written out.
        let mut expected = 0.0f64;
        for j in 0..3 {
            let s = (p.log_std()[j] as f64).exp();
            let z = (acts[(i, j)] as f64 - mu[(i, j)] as f64) / s;
            expected += (-(0.5 * z * z)).exp().ln() - s.ln() - 0.5 * LN_2PI;
        }
        assert!(
            (lp[i] as f64 - expected).abs() < 1e-5,
            "row {i}: {} vs {expected}",
            lp[i]
        );
    }
    let h: f64 = p
        .log_std()
        .iter()
        .map(|&l| 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln() + l as f64)
        .sum();
    assert!((p.entropy() as f64 - h).abs() < 1e-6);

    // KL(p || q) per row: sum_j ln(s2/s1) + (s1^2 + (m1-m2)^2) / (2 s2^2) - 1/2.
    let q = policy(9);
    let mq = q.mean_action(o.as_ref());
    let mut expected = 0.0f64;
    for i in 0..5 {
        for j in 0..3 {
            let (s1, s2) = ((p.log_std()[j] as f64).exp(), (q.log_std()[j] as f64).exp());
            let d = mu[(i, j)] as f64 - mq[(i, j)] as f64;
            expected += (s2 / s1).ln() + (s1 * s1 + d * d) / (2.0 * s2 * s2) - 0.5;
        }
    }
    expected /= 5.0;
    let kl = p.kl(&q, o.as_ref()) as f64;
    assert!(
        (kl - expected).abs() < 1e-5 * expected.max(1.0),
        "{kl} vs {expected}"
    );
    assert_eq!(p.kl(&p, o.as_ref()), 0.0);
    assert!(q.kl(&p, o.as_ref()) > 0.0);
}

/// Monte-Carlo sanity check that `sample` draws from the density `log_prob` describes.
#[test]
fn samples_have_the_policy_mean_and_std() {
    let p = policy(2);
    let o = Mat::<f32>::from_fn(20_000, 4, |_, j| 0.1 * j as f32);
    let a = p.sample(o.as_ref(), &mut Rng::seed_from_u64(5));
    let mu = p.mean_action(o.subrows(0, 1));
    for j in 0..3 {
        let col: Vec<f64> = (0..20_000).map(|i| a[(i, j)] as f64).collect();
        let m = col.iter().sum::<f64>() / 20_000.0;
        let s = (col.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 20_000.0).sqrt();
        let s_true = (p.log_std()[j] as f64).exp();
        assert!((m - mu[(0, j)] as f64).abs() < 4.0 * s_true / 141.0);
        assert!((s / s_true - 1.0).abs() < 0.03);
    }
}

#[test]
fn same_seed_same_samples() {
    let cfg = GaussianPolicyConfig::new(4, 3);
    let a = GaussianPolicy::new(&cfg, &mut Rng::seed_from_u64(11));
    let b = GaussianPolicy::new(&cfg, &mut Rng::seed_from_u64(11));
    assert_eq!(a.params(), b.params());
    let o = obs(7, 3);
    let sa = a.sample(o.as_ref(), &mut Rng::seed_from_u64(1));
    let sb = b.sample(o.as_ref(), &mut Rng::seed_from_u64(1));
    assert_eq!(sa, sb);
    let sc = b.sample(o.as_ref(), &mut Rng::seed_from_u64(2));
    assert_ne!(sa, sc);
    // Defaults: log-std 0, initial mean near 0 (scale_last 0.01).
    assert!(a.log_std().iter().all(|&l| l == 0.0));
    assert!(
        a.mean_action(o.as_ref())
            .col_iter()
            .all(|c| c.iter().all(|m| m.abs() < 0.1))
    );
    assert_eq!(a.num_params(), a.mean_net().num_params() + 3);
}

/// d/dθ Σ_i w_i log π(a_i|s_i), every parameter including the log-std, against central
/// differences of `log_prob` (f32 forward, accumulated in f64; step 1e-2 chosen so the f32
/// rounding of the log-probs, ~1e-7 relative, stays well below the tolerance).
/// Relative tolerance: 2e-3 of the largest gradient entry.
#[test]
fn weighted_log_prob_gradient_matches_finite_differences() {
    let p = policy(3);
    let o = obs(6, 4);
    let acts = p.sample(o.as_ref(), &mut Rng::seed_from_u64(8));
    let w = [0.5f32, -1.0, 2.0, 0.25, -0.7, 1.3];
    let mut grad = vec![0.0f32; p.num_params()];
    let mut cache = MlpCache::new();
    let obj = p.grad_weighted_log_prob(o.as_ref(), acts.as_ref(), &w, &mut grad, &mut cache);
    let objective = |q: &GaussianPolicy| -> f64 {
        let lp = q.log_prob(o.as_ref(), acts.as_ref());
        lp.iter().zip(&w).map(|(&l, &w)| l as f64 * w as f64).sum()
    };
    assert!((obj - objective(&p)).abs() < 1e-4 * obj.abs().max(1.0));
    let scale = grad.iter().fold(0.0f32, |m, g| m.max(g.abs())) as f64;
    let h = 1e-2f32;
    let params = p.params();
    for k in 0..p.num_params() {
        let mut q = p.clone();
        let mut pp = params.clone();
        pp[k] += h;
        q.set_params(&pp);
        let up = objective(&q);
        pp[k] -= 2.0 * h;
        q.set_params(&pp);
        let down = objective(&q);
        let fd = (up - down) / (2.0 * h as f64);
        assert!(
            (fd - grad[k] as f64).abs() < 2e-3 * scale,
            "param {k}: fd {fd} vs {}",
            grad[k]
        );
    }
}

/// The log-std is a trained parameter: a gradient-ascent step on the log-likelihood of
/// actions wider than the policy's noise increases it.
#[test]
fn log_std_is_trained() {
    let mut p = policy(4);
    let o = obs(50, 5);
    let mu = p.mean_action(o.as_ref());
    let acts = Mat::<f32>::from_fn(50, 3, |i, j| {
        mu[(i, j)] + if i % 2 == 0 { 3.0 } else { -3.0 }
    });
    let before = p.log_std().to_vec();
    let mut grad = vec![0.0f32; p.num_params()];
    p.grad_weighted_log_prob(
        o.as_ref(),
        acts.as_ref(),
        &[1.0 / 50.0; 50],
        &mut grad,
        &mut MlpCache::new(),
    );
    p.add_scaled(&grad, 0.1);
    for (a, b) in p.log_std().iter().zip(&before) {
        assert!(a > b, "log-std did not grow: {b} -> {a}");
    }
}

/// ∇_θ KL(p_old || p_θ) vanishes at θ = θ_old, and matches finite differences elsewhere.
#[test]
fn kl_gradient() {
    let old = policy(5);
    let o = obs(8, 6);
    let mut grad = vec![0.0f32; old.num_params()];
    let kl = old.grad_kl_from(&old, o.as_ref(), &mut grad, &mut MlpCache::new());
    assert_eq!(kl, 0.0);
    assert!(
        grad.iter().all(|&g| g.abs() < 1e-7),
        "{:?}",
        grad.iter().fold(0.0f32, |m, g| m.max(g.abs()))
    );

    let mut new = old.clone();
    let dir: Vec<f32> = (0..old.num_params())
        .map(|k| ((k * 37 % 11) as f32 - 5.0) * 0.02)
        .collect();
    new.add_scaled(&dir, 1.0);
    let mut grad = vec![0.0f32; old.num_params()];
    let kl = new.grad_kl_from(&old, o.as_ref(), &mut grad, &mut MlpCache::new());
    assert!((kl - old.kl(&new, o.as_ref())).abs() < 1e-5);
    let scale = grad.iter().fold(0.0f32, |m, g| m.max(g.abs())) as f64;
    let h = 1e-2f32;
    let params = new.params();
    for k in (0..new.num_params())
        .step_by(7)
        .chain(new.num_params() - 3..new.num_params())
    {
        let mut q = new.clone();
        let mut pp = params.clone();
        pp[k] += h;
        q.set_params(&pp);
        let up = old.kl(&q, o.as_ref()) as f64;
        pp[k] -= 2.0 * h;
        q.set_params(&pp);
        let down = old.kl(&q, o.as_ref()) as f64;
        let fd = (up - down) / (2.0 * h as f64);
        assert!(
            (fd - grad[k] as f64).abs() < 5e-3 * scale,
            "param {k}: fd {fd} vs {}",
            grad[k]
        );
    }
}

/// The exact Fisher-vector product (one JVP + one VJP) equals the Hessian-vector product of the
/// mean KL(p_old || p) at p = p_old, by central differences of the analytic KL gradient:
/// `H v ≈ (∇KL(θ + h v) - ∇KL(θ - h v)) / 2h`, h = 1e-2 (the KL is quadratic in the mean
/// and smooth in θ, so truncation error is O(h²); f32 rounding in the gradients is ~1e-7 / h).
/// Relative tolerance: 1e-3 of the largest entry.
#[test]
fn fisher_vector_product_equals_kl_hessian() {
    let old = policy(6);
    let o = obs(10, 7);
    let n = old.num_params();
    let mut rng = Rng::seed_from_u64(3);
    let v: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect();
    let fv = fisher_vector_product(&old, o.as_ref(), &v, 0.0);
    let h = 1e-2f32;
    let grad_at = |alpha: f32| {
        let mut p = old.clone();
        p.add_scaled(&v, alpha);
        let mut g = vec![0.0f32; n];
        p.grad_kl_from(&old, o.as_ref(), &mut g, &mut MlpCache::new());
        g
    };
    let (gp, gm) = (grad_at(h), grad_at(-h));
    let hv: Vec<f64> = gp
        .iter()
        .zip(&gm)
        .map(|(a, b)| (*a as f64 - *b as f64) / (2.0 * h as f64))
        .collect();
    let scale = hv.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for k in 0..n {
        assert!(
            (fv[k] as f64 - hv[k]).abs() < 1e-3 * scale,
            "entry {k}: Fv {} vs Hv {}",
            fv[k],
            hv[k]
        );
    }
    // The log-std block is exactly 2 v; damping adds damping * v.
    for k in n - 3..n {
        assert!((fv[k] - 2.0 * v[k]).abs() < 1e-6);
    }
    let damped = fisher_vector_product(&old, o.as_ref(), &v, 0.1);
    for k in 0..n {
        assert!((damped[k] - fv[k] - 0.1 * v[k]).abs() < 1e-5);
    }
    // F is positive semi-definite: vᵀ F v >= 0.
    let vfv: f64 = v.iter().zip(&fv).map(|(a, b)| *a as f64 * *b as f64).sum();
    assert!(vfv > 0.0);
}

/// TRPO's step computes each policy's means once and passes them to `log_prob_of_means` and
/// `kl_of_means`; its results stay those of `log_prob` and `kl` only while these are the same
/// arithmetic, on one row block and on a row-blocked batch alike.
#[test]
fn log_prob_and_kl_of_given_means_are_the_same_bits() {
    let (p, q) = (policy(1), policy(2));
    for n in [7, 5_000] {
        let x = obs(n, 3);
        let mut rng = Rng::seed_from_u64(4);
        let acts = p.sample(x.as_ref(), &mut rng);
        let (mu_p, mu_q) = (
            p.mean_net().predict(x.as_ref()),
            q.mean_net().predict(x.as_ref()),
        );
        let bits = |v: Vec<f32>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(p.log_prob(x.as_ref(), acts.as_ref())),
            bits(p.log_prob_of_means(mu_p.as_ref(), acts.as_ref())),
            "{n} rows"
        );
        let (kl, kl_means) = (
            p.kl(&q, x.as_ref()),
            p.kl_of_means(&q, mu_p.as_ref(), mu_q.as_ref()),
        );
        assert!(kl > 0.0, "{n} rows");
        assert_eq!(kl.to_bits(), kl_means.to_bits(), "{n} rows");
    }
}

#[test]
#[should_panic(expected = "kl: means differ in shape")]
fn kl_of_means_of_different_batches_is_refused() {
    let (p, q) = (policy(1), policy(2));
    let (a, b) = (obs(5, 3), obs(6, 3));
    let (mu_a, mu_b) = (
        p.mean_net().predict(a.as_ref()),
        q.mean_net().predict(b.as_ref()),
    );
    p.kl_of_means(&q, mu_a.as_ref(), mu_b.as_ref());
}
