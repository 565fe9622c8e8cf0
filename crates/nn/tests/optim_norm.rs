//! Adam against hand-computed steps, and the running normaliser.

use faer::Mat;
use nn::{Adam, AdamConfig, Normalizer, NormalizerConfig};

/// Hand computation, lr = 0.1, β1 = 0.9, β2 = 0.999, eps = 1e-8, one parameter p0 = 1:
///
/// step 1, g = 2:   m = 0.1·2 = 0.2            v = 0.001·4 = 0.004
///                  m̂ = 0.2/0.1 = 2            v̂ = 0.004/0.001 = 4
///                  p = 1 - 0.1·2/(2 + 1e-8) = 0.9 (+5e-10)
/// step 2, g = -1:  m = 0.9·0.2 - 0.1 = 0.08   v = 0.999·0.004 + 0.001·1 = 0.004996
///                  m̂ = 0.08/0.19 = 0.421052631...
///                  v̂ = 0.004996/0.001999 = 2.499249624...,  sqrt = 1.580901522...
///                  p = 0.9 - 0.1·0.421052631/1.580901522 = 0.9 - 0.026633699 = 0.873366301
/// A second parameter with g = 0 on both steps stays put (m = v = 0, update 0/(0 + eps)).
#[test]
fn adam_first_steps_match_hand_computation() {
    let mut adam = Adam::new(
        AdamConfig {
            lr: 0.1,
            ..Default::default()
        },
        2,
    );
    let mut p = vec![1.0f32, 3.0];
    adam.step(&mut p, &[2.0, 0.0]);
    assert!((p[0] - 0.9).abs() < 1e-7, "{}", p[0]);
    assert_eq!(p[1], 3.0);
    adam.step(&mut p, &[-1.0, 0.0]);
    assert!((p[0] - 0.873_366_3).abs() < 1e-6, "{}", p[0]);
    assert_eq!(p[1], 3.0);
    assert_eq!(adam.step_count(), 2);
    let d = AdamConfig::default();
    assert_eq!((d.lr, d.beta1, d.beta2, d.eps), (1e-3, 0.9, 0.999, 1e-8));
}

fn data(n: usize, offset: f32) -> Mat<f32> {
    Mat::from_fn(n, 3, |i, j| {
        offset + ((i * 7 + j * 3) % 11) as f32 * 0.5 - j as f32 * 100.0
    })
}

/// Direct two-pass mean and population variance of the concatenation.
fn direct(parts: &[&Mat<f32>]) -> (Vec<f64>, Vec<f64>) {
    let mut cols = vec![vec![]; 3];
    for m in parts {
        for (j, col) in cols.iter_mut().enumerate() {
            col.extend(m.col(j).iter().map(|&x| x as f64));
        }
    }
    let mean: Vec<f64> = cols
        .iter()
        .map(|c| c.iter().sum::<f64>() / c.len() as f64)
        .collect();
    let var = cols
        .iter()
        .zip(&mean)
        .map(|(c, m)| c.iter().map(|x| (x - m).powi(2)).sum::<f64>() / c.len() as f64)
        .collect();
    (mean, var)
}

#[test]
fn merge_equals_statistics_of_concatenation() {
    let (a, b, c) = (data(13, 1.0), data(1, -50.0), data(40, 1e3));
    let (mean, var) = direct(&[&a, &b, &c]);
    let mut x = Normalizer::new(3, NormalizerConfig::default());
    x.update(a.as_ref());
    let mut y = Normalizer::new(3, NormalizerConfig::default());
    y.update(b.as_ref());
    y.update(c.as_ref());
    x.merge(&y);
    assert_eq!(x.count(), 54.0);
    for j in 0..3 {
        assert!((x.mean()[j] - mean[j]).abs() < 1e-9 * mean[j].abs().max(1.0));
        assert!((x.var()[j] - var[j]).abs() < 1e-9 * var[j]);
    }
    // Merging into an empty one copies.
    let mut e = Normalizer::new(3, NormalizerConfig::default());
    e.merge(&x);
    assert_eq!(e.mean(), x.mean());
}

#[test]
fn normalize_clip_floor_and_frozen() {
    let mut n = Normalizer::new(2, NormalizerConfig::default());
    // Before data: identity, clipped.
    let mut row = [3.0f32, 50.0];
    n.normalize_row(&mut row);
    assert_eq!(row, [3.0, 10.0]);
    // Column 0: values 0..10 (mean 4.5); column 1 constant 7 (std 0, floored at 1e-4).
    n.update(Mat::from_fn(10, 2, |i, j| if j == 0 { i as f32 } else { 7.0 }).as_ref());
    let mut x = Mat::from_fn(2, 2, |i, _| 7.0 + i as f32 * 1e-5);
    n.normalize(x.as_mut());
    let std0 = (8.25f64).sqrt();
    assert!((x[(0, 0)] as f64 - 2.5 / std0).abs() < 1e-6);
    assert_eq!(x[(0, 1)], 0.0);
    assert!((x[(1, 1)] - 0.1).abs() < 1e-3, "{}", x[(1, 1)]);
    let mut far = [1e6f32, -1e6];
    n.normalize_row(&mut far);
    assert_eq!(far, [10.0, -10.0]);

    n.freeze();
    let before = n.clone();
    n.update(data(5, 3.0).subcols(0, 2));
    n.merge(&before);
    assert_eq!(n, before);
    assert!(n.is_frozen());
    n.unfreeze();
    n.update(Mat::from_fn(1, 2, |_, _| 0.0f32).as_ref());
    assert_eq!(n.count(), 11.0);
}
