//! Linear models for IRLS: samples that give a residual and a contribution to weighted normal
//! equations.
//!
//! A sample `i` of a linear model with parameters `x` (length `p`) is `R_i >= 1` rows
//! `A_i x ~ b_i` (`A_i` is `R_i x p`). Its residual is the Euclidean norm
//! `r_i(x) = |A_i x - b_i|` (DESIGN.md §4: for the curvature model the 2-vector of thesis
//! eq. 4.5), and with weight `w_i` it adds `w_i A_i^T A_i` and `w_i A_i^T b_i` to the normal
//! equations. Minimising `sum_i w_i r_i^2` is then the ordinary weighted least squares that
//! each IRLS step solves.
//!
//! Two ways to plug a model in:
//! * implement [`LinearModel`] directly (four required methods);
//! * for samples stored in a slice of structs with `R` rows of `P` coefficients each, implement
//!   [`LinearSample`] for the struct (one required method, [`LinearSample::rows`]) and pass
//!   [`SampleSlice::new(&samples)`](SampleSlice::new) to the solver: residuals and accumulation
//!   are then written for you, with fixed-size arrays the compiler unrolls.

use super::linalg::NormalEquations;

/// A linear least-squares model whose samples IRLS re-weights (see the module docs).
///
/// The solver calls [`LinearModel::prior_weight`] and [`LinearModel::leverage_candidate`]
/// once per sample and solve, and [`LinearModel::residual`] and [`LinearModel::accumulate`]
/// once per sample and iteration.
pub trait LinearModel {
    /// The number of parameters `p`.
    fn parameters(&self) -> usize;
    /// The number of samples.
    fn samples(&self) -> usize;
    /// The residual `r_i(x) = |A_i x - b_i|` of sample `i` (non-negative; for a single row, its
    /// absolute value) at the parameters `x` (length `p`).
    fn residual(&self, i: usize, x: &[f64]) -> f64;
    /// Add `weight * A_i^T A_i` and `weight * A_i^T b_i` to `ne` (dimension `p`), usually by
    /// calling [`NormalEquations::add_row`] once per row of the sample.
    fn accumulate(&self, i: usize, weight: f64, ne: &mut NormalEquations);
    /// The prior (geometric) weight of sample `i`: finite, non-negative. Default 1.
    fn prior_weight(&self, i: usize) -> f64 {
        let _ = i;
        1.0
    }
    /// Whether sample `i` is subject to the leverage cut ([`LeverageCut`](crate::robust::LeverageCut)):
    /// for the curvature model, a sample with a point outside the core (one-ring or K nearest).
    /// Default `false`.
    fn leverage_candidate(&self, i: usize) -> bool {
        let _ = i;
        false
    }
    /// Batched [`LinearModel::residual`]: `out[i] = r_i(x)` for every sample (`out.len()` must
    /// be [`LinearModel::samples`]); returns whether every residual is finite. The default
    /// loops over `residual`; a model overrides it when a whole pass is cheaper (the values must
    /// be those `residual` gives).
    fn residuals_into(&self, x: &[f64], out: &mut [f64]) -> bool {
        let mut finite = true;
        for (i, o) in out.iter_mut().enumerate() {
            let r = self.residual(i, x);
            finite &= r.is_finite();
            *o = r;
        }
        finite
    }
    /// The squared residuals `out[i] = r_i(x)^2`, which the IRLS solver works on (the
    /// Geman-McClure loss and the MAD's counting shortcut need no square root); returns whether
    /// every value is finite. The solver's residuals are then `sqrt(out[i])`. The default
    /// squares [`LinearModel::residuals_into`] (so its roots may differ from `residual` in the
    /// last bit); a model whose residual is a root of a sum of squares should override it with
    /// that sum (as the curvature model does; then the roots are exactly its residuals).
    fn squared_residuals_into(&self, x: &[f64], out: &mut [f64]) -> bool {
        let finite = self.residuals_into(x, out);
        for v in out.iter_mut() {
            *v *= *v;
        }
        finite && out.iter().all(|v| v.is_finite())
    }
    /// Batched [`LinearModel::accumulate`]: for every sample `i` with `weights[i] > 0`, in
    /// increasing `i`, add `weights[i] A_i^T A_i` and `weights[i] A_i^T b_i` to `ne`; samples
    /// with a weight that is not positive (0, negative, NaN) are skipped. `weights.len()` must
    /// be [`LinearModel::samples`]. The default loops over `accumulate`; an override must give
    /// the same normal equations up to rounding.
    fn accumulate_weighted(&self, weights: &[f64], ne: &mut NormalEquations) {
        for (i, &w) in weights.iter().enumerate() {
            if w > 0.0 {
                self.accumulate(i, w, ne);
            }
        }
    }
}

/// One sample of `R` rows with `P` coefficients each: `A x ~ b`, `A` an `R x P` matrix (as `R`
/// rows) and `b` an `R`-vector. Implement it for the struct stored in a slice and use
/// [`SampleSlice`].
///
/// ```
/// use curvest::robust::{Irls, LinearSample, SampleSlice, IrlsWorkspace, LeastSquares, Mad};
/// /// y = x0 + x1 t, one row per sample.
/// struct Point { t: f64, y: f64 }
/// impl LinearSample<2, 1> for Point {
///     fn rows(&self) -> ([[f64; 2]; 1], [f64; 1]) {
///         ([[1.0, self.t]], [self.y])
///     }
/// }
/// let pts: Vec<Point> = (0..10).map(|k| Point { t: k as f64, y: 1.0 + 2.0 * k as f64 }).collect();
/// let model = SampleSlice::new(&pts);
/// let mut x = [0.0, 0.0];
/// let irls = Irls { loss: LeastSquares, scale: Mad::DEFAULT, ..Default::default() };
/// irls.solve(&model, &mut x, &mut IrlsWorkspace::new())?;
/// assert!((x[0] - 1.0).abs() < 1e-9 && (x[1] - 2.0).abs() < 1e-9);
/// # Ok::<(), curvest::Error>(())
/// ```
pub trait LinearSample<const P: usize, const R: usize> {
    /// The rows `A` (`R` rows of `P` coefficients) and the targets `b`.
    fn rows(&self) -> ([[f64; P]; R], [f64; R]);
    /// The prior weight (finite, non-negative). Default 1.
    fn prior_weight(&self) -> f64 {
        1.0
    }
    /// Whether the sample is subject to the leverage cut. Default `false`.
    fn leverage_candidate(&self) -> bool {
        false
    }
}

/// A [`LinearModel`] over a slice of [`LinearSample`]s.
#[derive(Debug)]
pub struct SampleSlice<'a, T, const P: usize, const R: usize> {
    samples: &'a [T],
    priors: Option<&'a [f64]>,
}

impl<T, const P: usize, const R: usize> Clone for SampleSlice<'_, T, P, R> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T, const P: usize, const R: usize> Copy for SampleSlice<'_, T, P, R> {}

impl<'a, T: LinearSample<P, R>, const P: usize, const R: usize> SampleSlice<'a, T, P, R> {
    /// The model whose samples are `samples`.
    pub fn new(samples: &'a [T]) -> Self {
        Self {
            samples,
            priors: None,
        }
    }

    /// Take the prior weights from `priors` (one per sample, finite, non-negative) instead of
    /// [`LinearSample::prior_weight`], so that one slice of samples can be fitted under several
    /// weightings (the one-ring fit's area / length^2, the robust fit's 2 / (d_i^2 + d_j^2)).
    /// Errors with [`Error::InvalidParameter`](crate::Error::InvalidParameter) if the lengths
    /// differ; the values are checked by the solver.
    pub fn with_priors(mut self, priors: &'a [f64]) -> crate::Result<Self> {
        if priors.len() != self.samples.len() {
            return Err(crate::Error::InvalidParameter {
                name: "priors",
                reason: format!(
                    "{} prior weights for {} samples",
                    priors.len(),
                    self.samples.len()
                ),
            });
        }
        self.priors = Some(priors);
        Ok(self)
    }
    /// The samples.
    pub fn samples(&self) -> &'a [T] {
        self.samples
    }
}

impl<T: LinearSample<P, R>, const P: usize, const R: usize> LinearModel
    for SampleSlice<'_, T, P, R>
{
    fn parameters(&self) -> usize {
        P
    }
    fn samples(&self) -> usize {
        self.samples.len()
    }
    #[inline]
    fn residual(&self, i: usize, x: &[f64]) -> f64 {
        let (a, b) = self.samples[i].rows();
        let x: &[f64; P] = x.try_into().expect("x has P parameters");
        let mut s2 = 0.0;
        for (row, bk) in a.iter().zip(b) {
            let mut v = -bk;
            for (aj, xj) in row.iter().zip(x) {
                v += aj * xj;
            }
            if R == 1 {
                return v.abs();
            }
            s2 += v * v;
        }
        s2.sqrt()
    }
    #[inline]
    fn accumulate(&self, i: usize, weight: f64, ne: &mut NormalEquations) {
        let (a, b) = self.samples[i].rows();
        for (row, bk) in a.iter().zip(b) {
            ne.add_row_fixed(weight, row, bk);
        }
    }
    fn prior_weight(&self, i: usize) -> f64 {
        match self.priors {
            Some(p) => p[i],
            None => self.samples[i].prior_weight(),
        }
    }
    fn leverage_candidate(&self, i: usize) -> bool {
        self.samples[i].leverage_candidate()
    }
}

impl<M: LinearModel + ?Sized> LinearModel for &M {
    fn parameters(&self) -> usize {
        (**self).parameters()
    }
    fn samples(&self) -> usize {
        (**self).samples()
    }
    fn residual(&self, i: usize, x: &[f64]) -> f64 {
        (**self).residual(i, x)
    }
    fn accumulate(&self, i: usize, weight: f64, ne: &mut NormalEquations) {
        (**self).accumulate(i, weight, ne)
    }
    fn prior_weight(&self, i: usize) -> f64 {
        (**self).prior_weight(i)
    }
    fn leverage_candidate(&self, i: usize) -> bool {
        (**self).leverage_candidate(i)
    }
    fn residuals_into(&self, x: &[f64], out: &mut [f64]) -> bool {
        (**self).residuals_into(x, out)
    }
    fn accumulate_weighted(&self, weights: &[f64], ne: &mut NormalEquations) {
        (**self).accumulate_weighted(weights, ne)
    }
}
