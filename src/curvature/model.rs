//! The curvature model of thesis eq. 4.5 as a linear model for the robust framework.

use super::NormalVariationSample;
use crate::robust::{LinearModel, LinearSample, NormalEquations};

impl LinearSample<5, 2> for NormalVariationSample {
    /// The two rows of thesis eq. 4.5 for `x = (a, b, c, d, e)`:
    /// `[e.u, e.v, e.n, 0, 0] . x = dn.u` and `[0, e.u, 0, e.v, e.n] . x = dn.v`.
    #[inline]
    fn rows(&self) -> ([[f64; 5]; 2], [f64; 2]) {
        let a = &self.a;
        (
            [[a.x, a.y, a.z, 0.0, 0.0], [0.0, a.x, 0.0, a.y, a.z]],
            [self.b.x, self.b.y],
        )
    }
    #[inline]
    fn prior_weight(&self) -> f64 {
        self.weight
    }
    #[inline]
    fn leverage_candidate(&self) -> bool {
        self.leverage_candidate
    }
}

/// The curvature model of thesis eq. 4.5 over a slice of samples, for the IRLS solver: the same
/// rows as the [`LinearSample`] impl above, with the two rows accumulated sparsely (3 non-zeros
/// each), which is where the per-vertex time goes.
#[derive(Clone, Copy, Debug)]
pub struct CurvatureModel<'a>(pub &'a [NormalVariationSample]);

impl LinearModel for CurvatureModel<'_> {
    fn parameters(&self) -> usize {
        5
    }
    fn samples(&self) -> usize {
        self.0.len()
    }
    #[inline]
    fn residual(&self, i: usize, x: &[f64]) -> f64 {
        let s = &self.0[i];
        let (a, b) = (&s.a, &s.b);
        let r0 = x[0] * a.x + x[1] * a.y + x[2] * a.z - b.x;
        let r1 = x[1] * a.x + x[3] * a.y + x[4] * a.z - b.y;
        (r0 * r0 + r1 * r1).sqrt()
    }
    #[inline]
    fn accumulate(&self, i: usize, weight: f64, ne: &mut NormalEquations) {
        let s = &self.0[i];
        let a = &s.a;
        ne.add_sparse_row(weight, [0, 1, 2], [a.x, a.y, a.z], s.b.x);
        ne.add_sparse_row(weight, [1, 3, 4], [a.x, a.y, a.z], s.b.y);
    }
    fn prior_weight(&self, i: usize) -> f64 {
        self.0[i].weight
    }
    fn leverage_candidate(&self, i: usize) -> bool {
        self.0[i].leverage_candidate
    }
}
