//! Running per-dimension mean and variance, used to normalise observations.

use faer::{Mat, MatMut, MatRef};
use serde::{Deserialize, Serialize};

use crate::io::{self, NnError, Persist};

/// How a [`Normalizer`] maps raw values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NormalizerConfig {
    /// Normalised values are clipped to `[-clip, clip]`. Default 10, as in OpenAI baselines'
    /// `VecNormalize` and Gymnasium's wrappers.
    pub clip: f32,
    /// Floor on the standard deviation used to divide. Default 1e-4: a dimension that was
    /// constant in the data (std 0) would otherwise turn the smallest later deviation into
    /// ±clip, or 0/0 at the start.
    pub min_std: f64,
}

impl Default for NormalizerConfig {
    fn default() -> Self {
        Self {
            clip: 10.0,
            min_std: 1e-4,
        }
    }
}

/// Running statistics per dimension, with f64 accumulators, merged with Chan et al.'s parallel
/// algorithm (1979), so statistics computed on separate workers combine exactly.
///
/// [`Normalizer::normalize`] maps `x ↦ clip((x - mean) / max(std, min_std))` with the
/// population standard deviation. Before any data the mapping is the identity (then clipped).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normalizer {
    config: NormalizerConfig,
    count: f64,
    mean: Vec<f64>,
    /// Sum of squared deviations from the mean.
    m2: Vec<f64>,
    frozen: bool,
}

impl Normalizer {
    /// Empty statistics for `dim` dimensions.
    pub fn new(dim: usize, config: NormalizerConfig) -> Self {
        Self {
            config,
            count: 0.0,
            mean: vec![0.0; dim],
            m2: vec![0.0; dim],
            frozen: false,
        }
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Number of samples seen.
    pub fn count(&self) -> f64 {
        self.count
    }

    /// The configuration.
    pub fn config(&self) -> &NormalizerConfig {
        &self.config
    }

    /// Running mean per dimension.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Population variance per dimension (0 before any data).
    pub fn var(&self) -> Vec<f64> {
        let c = self.count;
        self.m2
            .iter()
            .map(|&m2| if c > 0.0 { m2 / c } else { 0.0 })
            .collect()
    }

    /// The standard deviation actually divided by: `max(sqrt(var), min_std)`, or 1 before any
    /// data.
    pub fn std(&self) -> Vec<f64> {
        if self.count == 0.0 {
            return vec![1.0; self.dim()];
        }
        self.var()
            .iter()
            .map(|v| v.sqrt().max(self.config.min_std))
            .collect()
    }

    /// Stops updating: [`Normalizer::update`] and [`Normalizer::merge`] become no-ops (e.g.
    /// statistics fixed from expert data, or at evaluation time).
    pub fn freeze(&mut self) {
        self.frozen = true;
    }

    /// Resumes updating.
    pub fn unfreeze(&mut self) {
        self.frozen = false;
    }

    /// Whether updates are ignored.
    pub fn is_frozen(&self) -> bool {
        self.frozen
    }

    /// Adds the rows of `data` (one sample per row) to the statistics; a no-op when frozen.
    ///
    /// # Panics
    /// If `data.ncols() != self.dim()`.
    pub fn update(&mut self, data: MatRef<'_, f32>) {
        assert_eq!(data.ncols(), self.dim(), "Normalizer::update: wrong width");
        if self.frozen || data.nrows() == 0 {
            return;
        }
        // Two-pass statistics of the batch, then one exact merge.
        let n = data.nrows();
        let mut batch = Normalizer::new(self.dim(), self.config);
        batch.count = n as f64;
        for j in 0..self.dim() {
            let col = data.col(j);
            let mean = col.iter().map(|&x| x as f64).sum::<f64>() / n as f64;
            batch.mean[j] = mean;
            batch.m2[j] = col.iter().map(|&x| (x as f64 - mean).powi(2)).sum();
        }
        self.merge_stats(&batch);
    }

    /// Adds another partial statistic (same dimension), as if its data had been passed to
    /// [`Normalizer::update`]; a no-op when `self` is frozen. `other`'s config is ignored.
    ///
    /// Chan et al.: with `δ = mean_b - mean_a` and `n = n_a + n_b`,
    /// `mean = mean_a + δ n_b / n`, `M2 = M2_a + M2_b + δ² n_a n_b / n`.
    ///
    /// # Panics
    /// If the dimensions differ.
    pub fn merge(&mut self, other: &Normalizer) {
        assert_eq!(
            other.dim(),
            self.dim(),
            "Normalizer::merge: dimensions differ"
        );
        if !self.frozen {
            self.merge_stats(other);
        }
    }

    fn merge_stats(&mut self, other: &Normalizer) {
        if other.count == 0.0 {
            return;
        }
        if self.count == 0.0 {
            // Exact copy (the general formula would round `mean * n / n`).
            self.count = other.count;
            self.mean.copy_from_slice(&other.mean);
            self.m2.copy_from_slice(&other.m2);
            return;
        }
        let (na, nb) = (self.count, other.count);
        let n = na + nb;
        for j in 0..self.dim() {
            let delta = other.mean[j] - self.mean[j];
            self.mean[j] += delta * nb / n;
            self.m2[j] += other.m2[j] + delta * delta * na * nb / n;
        }
        self.count = n;
    }

    /// Normalises the rows of `x` in place (see the type docs); works when frozen.
    ///
    /// # Panics
    /// If `x.ncols() != self.dim()`.
    pub fn normalize(&self, mut x: MatMut<'_, f32>) {
        assert_eq!(x.ncols(), self.dim(), "Normalizer::normalize: wrong width");
        let std = self.std();
        let clip = self.config.clip;
        for (j, (&mean, &std)) in self.mean.iter().zip(&std).enumerate() {
            let mean = mean as f32;
            let inv = (1.0 / std) as f32;
            for v in x.as_mut().col_mut(j).iter_mut() {
                *v = ((*v - mean) * inv).clamp(-clip, clip);
            }
        }
    }

    /// Normalises one sample in place.
    ///
    /// # Panics
    /// If `x.len() != self.dim()`.
    pub fn normalize_row(&self, x: &mut [f32]) {
        let n = x.len();
        self.normalize(MatMut::from_row_major_slice_mut(x, 1, n));
    }

    /// Saves the statistics to `path` (versioned JSON envelope, kind `"normalizer"`).
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<(), NnError> {
        io::save(self, path)
    }

    /// Loads statistics saved by [`Normalizer::save`].
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self, NnError> {
        io::load(path)
    }
}

impl Persist for Normalizer {
    const KIND: &'static str = "normalizer";

    fn validate(&self) -> Result<(), String> {
        if self.mean.len() != self.m2.len() {
            return Err(format!(
                "{} means but {} variances",
                self.mean.len(),
                self.m2.len()
            ));
        }
        let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
        if !(self.count >= 0.0 && self.count.is_finite() && finite(&self.mean) && finite(&self.m2))
        {
            return Err("count, mean or M2 is negative or not finite".into());
        }
        if self.m2.iter().any(|&m| m < 0.0) {
            return Err("negative sum of squared deviations".into());
        }
        // `normalize` clamps to [-clip, clip] (which panics if they cross) and multiplies by
        // 1 / std in f32: a mean beyond f32's range, or a 1 / std that is 0 or infinite in f32,
        // would turn a finite observation into inf * 0 = NaN.
        let NormalizerConfig { clip, min_std } = self.config;
        if clip.is_nan() || clip < 0.0 {
            return Err(format!("clip is {clip}, must be at least 0"));
        }
        if !(min_std > 0.0 && min_std.is_finite()) {
            return Err(format!("min_std is {min_std}, must be positive"));
        }
        if let Some(j) = self.mean.iter().position(|m| !(*m as f32).is_finite()) {
            return Err(format!(
                "mean[{j}] = {} is beyond the f32 range",
                self.mean[j]
            ));
        }
        let std = self.std();
        if let Some(j) = std.iter().position(|s| {
            let inv = (1.0 / s) as f32;
            !(inv.is_finite() && inv > 0.0)
        }) {
            return Err(format!(
                "the standard deviation of dimension {j}, {}, is beyond the f32 range of 1 / std",
                std[j]
            ));
        }
        Ok(())
    }
}
/// Copies row-major data into a (column-major) faer matrix, normalising each row if asked.
pub fn rows_to_mat(rows: &[f32], dim: usize, normalizer: Option<&Normalizer>) -> Mat<f32> {
    let n = rows.len() / dim.max(1);
    let mut m = Mat::from_fn(n, dim, |i, j| rows[i * dim + j]);
    if let Some(norm) = normalizer {
        norm.normalize(m.as_mut());
    }
    m
}
