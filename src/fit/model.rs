//! The curvature model of thesis eq. 4.5 as a linear model for the robust framework.

use super::NormalVariationSample;
use crate::robust::{LinearModel, LinearSample, NormalEquations};
use crate::simd::{Kernel, PairTable, Simd};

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
/// each). This is the plain, per-sample form (a reference, and the model for one-off solves);
/// [`CurvatureBatch`] is the same model laid out for the hot loop.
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

/// The curvature model of thesis eq. 4.5 stored by columns (a structure of arrays: `e.u`,
/// `e.v`, `e.n`, `dn.u`, `dn.v`, prior weight, leverage flag), for the IRLS hot loop. Reusable:
/// [`CurvatureBatch::load`] refills it from a slice of samples without allocating once its
/// buffers have grown. It gives the residuals of [`CurvatureModel`] exactly and its normal
/// equations up to rounding.
///
/// **The normal equations.** With `A = (e.u, e.v, e.n) = (x, y, z)` and `B = (dn.u, dn.v)`, the
/// two rows of a sample are `(x, y, z, 0, 0)` and `(0, x, 0, y, z)`, so `sum w A^T A` has only
/// six distinct sums, `S_xx, S_xy, S_yy, S_xz, S_yz, S_zz` (`S_xy = sum w x y`):
///
/// ```text
/// N = | S_xx  S_xy         S_xz  0     0    |      c = ( sum w x B_u,
///     |       S_xx + S_yy  S_yz  S_xy  S_xz |            sum w (y B_u + x B_v),
///     |                    S_zz  0     0    |            sum w z B_u,
///     |                          S_yy  S_yz |            sum w y B_v,
///     |                                S_zz |            sum w z B_v )
/// ```
///
/// These 12 sums (the middle right-hand side in two halves) are formed by
/// [`Simd::pair_sums`]: four interleaved partial sums each (sample `i` into lane `i mod 4`,
/// every term added by a fused multiply-add, lanes added pairwise at the end), with AVX2/FMA
/// instructions where the CPU has them and the same operations in scalar code otherwise. The
/// result is deterministic (independent of threads and machine) and differs from the
/// sequential per-sample sums by reassociation and fusion only: at most about
/// `(n / 4 + n) eps / 2 sum |terms|` per entry (the bound of [`crate::simd`]).
#[derive(Clone, Debug, Default)]
pub struct CurvatureBatch {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    bu: Vec<f64>,
    bv: Vec<f64>,
    prior: Vec<f64>,
    candidate: Vec<bool>,
}

impl CurvatureBatch {
    /// An empty batch.
    pub fn new() -> Self {
        Self::default()
    }

    /// Refill the batch with `samples` (in order).
    pub fn load(&mut self, samples: &[NormalVariationSample]) {
        self.x.clear();
        self.y.clear();
        self.z.clear();
        self.bu.clear();
        self.bv.clear();
        self.prior.clear();
        self.candidate.clear();
        for s in samples {
            self.x.push(s.a.x);
            self.y.push(s.a.y);
            self.z.push(s.a.z);
            self.bu.push(s.b.x);
            self.bv.push(s.b.y);
            self.prior.push(s.weight);
            self.candidate.push(s.leverage_candidate);
        }
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether the batch holds no sample.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The sample count, after checking that `weights` and every column have it.
    fn check_lengths(&self, weights: &[f64]) -> usize {
        let n = self.x.len();
        assert_eq!(weights.len(), n, "one weight per sample");
        for c in [&self.y, &self.z, &self.bu, &self.bv] {
            assert_eq!(c.len(), n, "columns of equal length");
        }
        n
    }
}

impl LinearModel for CurvatureBatch {
    fn parameters(&self) -> usize {
        5
    }
    fn samples(&self) -> usize {
        self.x.len()
    }
    #[inline]
    fn residual(&self, i: usize, x: &[f64]) -> f64 {
        let r0 = x[0] * self.x[i] + x[1] * self.y[i] + x[2] * self.z[i] - self.bu[i];
        let r1 = x[1] * self.x[i] + x[3] * self.y[i] + x[4] * self.z[i] - self.bv[i];
        (r0 * r0 + r1 * r1).sqrt()
    }
    #[inline]
    fn accumulate(&self, i: usize, weight: f64, ne: &mut NormalEquations) {
        let v = [self.x[i], self.y[i], self.z[i]];
        ne.add_sparse_row(weight, [0, 1, 2], v, self.bu[i]);
        ne.add_sparse_row(weight, [1, 3, 4], v, self.bv[i]);
    }
    fn prior_weight(&self, i: usize) -> f64 {
        self.prior[i]
    }
    fn leverage_candidate(&self, i: usize) -> bool {
        self.candidate[i]
    }
    /// The residuals of [`CurvatureBatch::residual`] in one vectorised pass (the same
    /// arithmetic, so the same values).
    fn residuals_into(&self, x: &[f64], out: &mut [f64]) -> bool {
        residuals(Simd::detect(), self, x, out)
    }
    /// `r0^2 + r1^2` (the residual before its square root), vectorised.
    fn squared_residuals_into(&self, x: &[f64], out: &mut [f64]) -> bool {
        squared_residuals(Simd::detect(), self, x, out)
    }
    /// The normal equations in lane-wise sums (see the type's docs).
    fn accumulate_weighted(&self, weights: &[f64], ne: &mut NormalEquations) {
        accumulate(Simd::detect(), self, weights, ne)
    }
}

/// `out[i] = r0^2 + r1^2` for every sample (or its square root, with `ROOT`), in one pass
/// compiled for the [`Simd`] path; whether all are finite.
struct SquaredResiduals<'a, const ROOT: bool> {
    m: &'a CurvatureBatch,
    x: &'a [f64],
    out: &'a mut [f64],
}

impl<const ROOT: bool> Kernel for SquaredResiduals<'_, ROOT> {
    type Output = bool;
    #[inline(always)]
    fn run(self) -> bool {
        let Self { m, x, out } = self;
        let [x0, x1, x2, x3, x4]: [f64; 5] = x[..5].try_into().expect("5 parameters");
        let n = m.x.len();
        assert_eq!(out.len(), n, "one residual per sample");
        let (ax, ay, az, bu, bv) = (&m.x[..n], &m.y[..n], &m.z[..n], &m.bu[..n], &m.bv[..n]);
        let mut bad = 0usize;
        for i in 0..n {
            let r0 = x0 * ax[i] + x1 * ay[i] + x2 * az[i] - bu[i];
            let r1 = x1 * ax[i] + x3 * ay[i] + x4 * az[i] - bv[i];
            let s = r0 * r0 + r1 * r1;
            bad += usize::from(!s.is_finite());
            out[i] = s;
        }
        if ROOT {
            for v in out.iter_mut() {
                *v = v.sqrt();
            }
        }
        bad == 0
    }
}

fn residuals(simd: Simd, m: &CurvatureBatch, x: &[f64], out: &mut [f64]) -> bool {
    simd.run(SquaredResiduals::<true> { m, x, out })
}

fn squared_residuals(simd: Simd, m: &CurvatureBatch, x: &[f64], out: &mut [f64]) -> bool {
    simd.run(SquaredResiduals::<false> { m, x, out })
}

/// The 12 column pairs of the batch's sums over the columns `(x, y, z, B_u, B_v)`, in the
/// order S_xx, S_xy, S_yy, S_xz, S_yz, S_zz, then the right-hand sides x B_u, y B_u, x B_v,
/// z B_u, y B_v, z B_v (see [`CurvatureBatch`]).
struct CurvaturePairs;

impl PairTable<12> for CurvaturePairs {
    const PAIRS: [(usize, usize); 12] = [
        (0, 0),
        (0, 1),
        (1, 1),
        (0, 2),
        (1, 2),
        (2, 2),
        (0, 3),
        (1, 3),
        (0, 4),
        (2, 3),
        (1, 4),
        (2, 4),
    ];
}

/// The 12 sums of [`CurvaturePairs`] on the [`Simd`] path, added into `ne`.
fn accumulate(simd: Simd, m: &CurvatureBatch, weights: &[f64], ne: &mut NormalEquations) {
    let n = m.check_lengths(weights);
    let cols = [&m.x[..n], &m.y[..n], &m.z[..n], &m.bu[..n], &m.bv[..n]];
    finish_sums(&simd.pair_sums(CurvaturePairs, weights, cols), ne);
}

/// The 12 sums into `ne`, at their entries (see [`CurvatureBatch`]).
#[inline(always)]
fn finish_sums(t: &[f64; 12], ne: &mut NormalEquations) {
    let [sxx, sxy, syy, sxz, syz, szz, xbu, ybu, xbv, zbu, ybv, zbv] = *t;
    for (i, j, v) in [
        (0, 0, sxx),
        (0, 1, sxy),
        (1, 1, sxx + syy),
        (0, 2, sxz),
        (1, 2, syz),
        (2, 2, szz),
        (1, 3, sxy),
        (3, 3, syy),
        (1, 4, sxz),
        (3, 4, syz),
        (4, 4, szz),
    ] {
        *ne.upper_mut(i, j) += v;
    }
    let c = ne.rhs_mut();
    c[0] += xbu;
    c[1] += ybu + xbv;
    c[2] += zbu;
    c[3] += ybv;
    c[4] += zbv;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec3;
    use nalgebra::Vector2;
    use proptest::prelude::*;

    fn samples() -> Vec<NormalVariationSample> {
        (0..37)
            .map(|k| {
                let f = k as f64;
                NormalVariationSample {
                    a: Vec3::new((0.3 * f).sin(), (0.7 * f).cos(), 0.1 * (1.3 * f).sin()),
                    b: Vector2::new(0.2 * (0.5 * f).cos(), -0.3 * (0.9 * f).sin()),
                    points: [0, k],
                    leverage_candidate: k % 3 == 0,
                    weight: 1.0 + 0.1 * f,
                }
            })
            .collect()
    }

    /// The batch's residuals must be exactly the per-sample model's (same arithmetic), and its
    /// normal equations equal up to reassociation of the sums: each entry within
    /// `n eps sum_i |w_i a_i a_j|` (the standard bound for a sum of n terms in any order,
    /// with the absolute terms summed by the same per-sample code).
    #[test]
    fn batch_matches_per_sample_model() {
        let s = samples();
        let m = CurvatureModel(&s);
        let mut batch = CurvatureBatch::new();
        batch.load(&s);
        assert_eq!(batch.len(), s.len());
        let x = [0.5, -0.25, 0.125, 1.5, -0.75];
        let mut r = vec![0.0; s.len()];
        assert!(batch.residuals_into(&x, &mut r));
        let mut r2 = vec![0.0; s.len()];
        assert!(batch.squared_residuals_into(&x, &mut r2));
        for (i, &ri) in r.iter().enumerate() {
            assert_eq!(ri, m.residual(i, &x));
            // The roots of the squared residuals are the residuals, exactly.
            assert_eq!(r2[i].sqrt(), ri);
            assert_eq!(ri, batch.residual(i, &x));
            assert_eq!(batch.prior_weight(i), m.prior_weight(i));
            assert_eq!(batch.leverage_candidate(i), m.leverage_candidate(i));
        }
        // Weights with zeros, a negative value and a NaN, which must all be skipped.
        let w: Vec<f64> = (0..s.len())
            .map(|k| match k % 7 {
                0 => 0.0,
                1 => -1.0,
                2 => f64::NAN,
                _ => 0.3 + 0.01 * k as f64,
            })
            .collect();
        let mut a = NormalEquations::new(5);
        let mut b = NormalEquations::new(5);
        let mut abs = NormalEquations::new(5);
        a.add_row(0.5, &[1.0, 2.0, 3.0, 4.0, 5.0], 1.0); // a non-zero start
        b.add_row(0.5, &[1.0, 2.0, 3.0, 4.0, 5.0], 1.0);
        abs.add_row(0.5, &[1.0, 2.0, 3.0, 4.0, 5.0], 1.0);
        let abs_samples: Vec<NormalVariationSample> = s
            .iter()
            .map(|p| NormalVariationSample {
                a: p.a.abs(),
                b: p.b.abs(),
                ..*p
            })
            .collect();
        let abs_model = CurvatureModel(&abs_samples);
        for (i, &wi) in w.iter().enumerate() {
            if wi > 0.0 {
                m.accumulate(i, wi, &mut a);
                abs_model.accumulate(i, wi, &mut abs);
            }
        }
        batch.accumulate_weighted(&w, &mut b);
        let bound = |v: f64| (s.len() + 2) as f64 * f64::EPSILON * v;
        for i in 0..5 {
            for j in i..5 {
                let (p, q) = (a.matrix(i, j), b.matrix(i, j));
                assert!(
                    (p - q).abs() <= bound(abs.matrix(i, j)),
                    "({i}, {j}): {p} {q}"
                );
            }
            let (p, q) = (a.rhs()[i], b.rhs()[i]);
            assert!((p - q).abs() <= bound(abs.rhs()[i]), "rhs {i}: {p} {q}");
        }
        // The detected (vector) and the scalar paths give the same values bit for bit.
        let mut c = NormalEquations::new(5);
        c.add_row(0.5, &[1.0, 2.0, 3.0, 4.0, 5.0], 1.0);
        accumulate(Simd::scalar(), &batch, &w, &mut c);
        let mut r3 = vec![0.0; s.len()];
        assert!(residuals(Simd::scalar(), &batch, &x, &mut r3));
        assert_eq!(r, r3);
        assert!(squared_residuals(Simd::scalar(), &batch, &x, &mut r3));
        assert_eq!(r2, r3);
        for i in 0..5 {
            for j in i..5 {
                assert_eq!(b.matrix(i, j), c.matrix(i, j));
            }
        }
        assert_eq!(b.rhs(), c.rhs());
        // A non-finite residual is reported.
        let mut bad = s.clone();
        bad[5].b.x = f64::INFINITY;
        batch.load(&bad);
        assert!(!batch.residuals_into(&x, &mut r));
    }

    /// A random batch of `n` samples (coordinates and normal differences in -1 .. 1, as the
    /// samplers' scaled values), with weights that include the skipped ones (0, negative, NaN).
    fn random_batch() -> impl Strategy<Value = (Vec<NormalVariationSample>, Vec<f64>)> {
        (0usize..30).prop_flat_map(|n| {
            (
                prop::collection::vec((prop::array::uniform5(-1.0f64..1.0), any::<bool>()), n),
                prop::collection::vec(
                    prop_oneof![Just(0.0), Just(-1.0), Just(f64::NAN), 0.0f64..3.0],
                    n,
                ),
            )
                .prop_map(|(v, w)| {
                    let samples = v
                        .into_iter()
                        .enumerate()
                        .map(|(k, ([x, y, z, u, b], lev))| NormalVariationSample {
                            a: Vec3::new(x, y, z),
                            b: Vector2::new(u, b),
                            points: [0, k as u32],
                            leverage_candidate: lev,
                            weight: 1.0,
                        })
                        .collect();
                    (samples, w)
                })
        })
    }

    /// [`residuals`] or [`squared_residuals`].
    type ResidualPass = fn(Simd, &CurvatureBatch, &[f64], &mut [f64]) -> bool;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// On random batches the detected path's residuals, squared residuals and normal
        /// equations equal the scalar path's bit for bit (the same operations: `crate::simd`).
        #[test]
        fn batch_passes_equal_the_scalar_path(
            (s, w) in random_batch(),
            x in prop::array::uniform5(-10.0f64..10.0),
        ) {
            let mut batch = CurvatureBatch::new();
            batch.load(&s);
            let n = s.len();
            let passes: [(ResidualPass, bool); 2] = [(residuals, true), (squared_residuals, false)];
            for (f, root) in passes {
                let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
                prop_assert_eq!(f(Simd::scalar(), &batch, &x, &mut a), f(Simd::detect(), &batch, &x, &mut b));
                let bits = |v: &[f64]| v.iter().map(|r| r.to_bits()).collect::<Vec<_>>();
                prop_assert_eq!(bits(&a), bits(&b), "root {}", root);
            }
            let (mut a, mut b) = (NormalEquations::new(5), NormalEquations::new(5));
            accumulate(Simd::scalar(), &batch, &w, &mut a);
            accumulate(Simd::detect(), &batch, &w, &mut b);
            for i in 0..5 {
                for j in i..5 {
                    prop_assert_eq!(a.matrix(i, j).to_bits(), b.matrix(i, j).to_bits());
                }
                prop_assert_eq!(a.rhs()[i].to_bits(), b.rhs()[i].to_bits());
            }
        }
    }
}
