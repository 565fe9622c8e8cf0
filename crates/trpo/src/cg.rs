//! Conjugate gradient for `F x = g` with `F` given only as a matrix-vector product.

/// What conjugate gradient reached.
#[derive(Clone, Debug, PartialEq)]
pub struct CgSolution {
    /// The approximate solution.
    pub x: Vec<f32>,
    /// `||b - A x||` of the returned `x`, as tracked by the recurrence.
    pub residual_norm: f64,
    /// Matrix-vector products spent.
    pub iterations: usize,
}

/// Solves `A x = b` for symmetric positive-definite `A`, starting from `x = 0`.
///
/// `apply(v, out)` writes `A v` into `out`. Stops after `max_iterations` products or once the
/// squared residual falls below `residual_tol` (the classic TRPO settings are 10 and 1e-10).
/// Dot products accumulate in f64: the Fisher matrix is badly conditioned and f32 sums over
/// 10^4 parameters lose the small directions CG is after.
pub fn conjugate_gradient(
    mut apply: impl FnMut(&[f32], &mut [f32]),
    b: &[f32],
    max_iterations: usize,
    residual_tol: f64,
) -> CgSolution {
    let n = b.len();
    let mut x = vec![0.0f32; n];
    let mut r = b.to_vec();
    let mut p = b.to_vec();
    let mut ap = vec![0.0f32; n];
    let mut r_dot = dot(&r, &r);
    let mut iterations = 0;
    while iterations < max_iterations && r_dot > residual_tol {
        apply(&p, &mut ap);
        iterations += 1;
        let p_ap = dot(&p, &ap);
        if p_ap <= 0.0 {
            // Not positive definite along p (numerically): stop with what we have.
            break;
        }
        let alpha = r_dot / p_ap;
        axpy(&mut x, alpha, &p);
        axpy(&mut r, -alpha, &ap);
        let r_dot_new = dot(&r, &r);
        let beta = r_dot_new / r_dot;
        for (pi, &ri) in p.iter_mut().zip(&r) {
            *pi = (f64::from(ri) + beta * f64::from(*pi)) as f32;
        }
        r_dot = r_dot_new;
    }
    CgSolution {
        x,
        residual_norm: r_dot.sqrt(),
        iterations,
    }
}

/// `sum_i a_i b_i` accumulated in f64.
pub fn dot(a: &[f32], b: &[f32]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(&x, &y)| f64::from(x) * f64::from(y))
        .sum()
}

fn axpy(y: &mut [f32], alpha: f64, x: &[f32]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi = (f64::from(*yi) + alpha * f64::from(xi)) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A = M^T M + I for a fixed M: symmetric positive definite with condition number ~30.
    fn spd(n: usize) -> Vec<f64> {
        let m: Vec<f64> = (0..n * n)
            .map(|k| ((k * 7 + 3) % 11) as f64 / 11.0 - 0.5)
            .collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n).map(|k| m[k * n + i] * m[k * n + j]).sum::<f64>()
                    + if i == j { 1.0 } else { 0.0 };
            }
        }
        a
    }

    #[test]
    fn solves_a_small_spd_system_to_its_tolerance() {
        let n = 6;
        let a = spd(n);
        let b: Vec<f32> = (0..n).map(|i| i as f32 - 2.5).collect();
        let apply = |v: &[f32], out: &mut [f32]| {
            for i in 0..n {
                out[i] = (0..n).map(|j| a[i * n + j] * f64::from(v[j])).sum::<f64>() as f32;
            }
        };
        let sol = conjugate_gradient(apply, &b, 50, 1e-10);
        // Exact arithmetic converges in n steps; f32 storage needs a few more.
        assert!(
            sol.iterations <= 2 * n,
            "took {} iterations",
            sol.iterations
        );
        assert!(
            sol.residual_norm <= 1e-5,
            "recurrence residual {}",
            sol.residual_norm
        );
        // The true residual, recomputed, agrees with the tracked one.
        let mut ax = vec![0.0f32; n];
        apply(&sol.x, &mut ax);
        let true_res = ax
            .iter()
            .zip(&b)
            .map(|(p, q)| f64::from(p - q).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(true_res < 1e-5, "true residual {true_res}");
    }

    /// A 2x2 system worked by hand: A = [[4, 1], [1, 3]], b = (1, 2). The first step is along
    /// b with alpha = |b|^2 / b^T A b = 5 / 20 = 1/4, so x_1 = (1/4, 1/2) with residual
    /// r_1 = b - A x_1 = (-1/2, 1/4); CG then ends at the exact solution A^-1 b = (1, 7) / 11
    /// after 2 products.
    #[test]
    fn matches_a_two_by_two_system_worked_by_hand() {
        let apply = |v: &[f32], out: &mut [f32]| {
            out[0] = 4.0 * v[0] + v[1];
            out[1] = v[0] + 3.0 * v[1];
        };
        let one = conjugate_gradient(apply, &[1.0, 2.0], 1, 0.0);
        assert_eq!(one.x, vec![0.25, 0.5]);
        assert!((one.residual_norm - (0.25f64 + 0.0625).sqrt()).abs() < 1e-7);
        assert_eq!(one.iterations, 1);
        let two = conjugate_gradient(apply, &[1.0, 2.0], 10, 1e-12);
        assert!((two.x[0] - 1.0 / 11.0).abs() < 1e-6 && (two.x[1] - 7.0 / 11.0).abs() < 1e-6);
        assert!(two.residual_norm < 1e-6 && two.iterations == 2, "{two:?}");
    }

    /// The tolerance bounds the squared residual, inclusively: a right-hand side whose squared
    /// norm is the tolerance is already solved by x = 0, with no product spent.
    #[test]
    fn a_residual_at_the_tolerance_needs_no_iteration() {
        let sol = conjugate_gradient(|v, out| out.copy_from_slice(v), &[0.5, 0.5], 10, 0.5);
        assert_eq!((sol.x, sol.iterations), (vec![0.0, 0.0], 0));
        assert!((sol.residual_norm - 0.5f64.sqrt()).abs() < 1e-12);
    }

    /// An operator that is not positive definite along the search direction (here 0) stops the
    /// solve at once, with the last finite iterate (x = 0), not a division by zero.
    #[test]
    fn a_direction_without_curvature_stops_the_solve() {
        let sol = conjugate_gradient(|_, out| out.fill(0.0), &[1.0, -1.0], 10, 0.0);
        assert_eq!((sol.x, sol.iterations), (vec![0.0, 0.0], 1));
        assert!((sol.residual_norm - 2.0f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn dot_accumulates_the_products() {
        assert_eq!(dot(&[1.0, -2.0, 0.5], &[3.0, 4.0, 8.0]), -1.0);
    }

    #[test]
    fn stops_at_the_iteration_limit_and_reports_the_residual() {
        let n = 6;
        let a = spd(n);
        let b = vec![1.0f32; n];
        let apply = |v: &[f32], out: &mut [f32]| {
            for i in 0..n {
                out[i] = (0..n).map(|j| a[i * n + j] * f64::from(v[j])).sum::<f64>() as f32;
            }
        };
        let sol = conjugate_gradient(apply, &b, 2, 0.0);
        assert_eq!(sol.iterations, 2);
        assert!(sol.residual_norm > 1e-6);
    }
}
