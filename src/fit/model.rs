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
/// These 12 sums (the middle right-hand side in two halves) are each kept as four interleaved
/// partial sums (sample `i` into lane `i mod 4`, lanes added pairwise at the end), which the
/// compiler turns into 4-wide vector arithmetic (AVX2 where the CPU has it, picked at run time).
/// The result is deterministic (independent of threads and machine) and differs from the
/// sequential per-sample sums by reassociation only: at most about `n eps sum |terms|` per
/// entry.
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
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { residuals_avx2(self, x, out) };
        }
        residuals(self, x, out)
    }
    /// `r0^2 + r1^2` (the residual before its square root), vectorised.
    fn squared_residuals_into(&self, x: &[f64], out: &mut [f64]) -> bool {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { squared_residuals_avx2(self, x, out) };
        }
        squared_residuals(self, x, out)
    }
    /// The normal equations in lane-wise sums (see the type's docs).
    fn accumulate_weighted(&self, weights: &[f64], ne: &mut NormalEquations) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports AVX2 and FMA (checked just above).
            return unsafe { accumulate_avx2(self, weights, ne) };
        }
        accumulate(self, weights, ne)
    }
}

// The batched passes are compiled twice, for the baseline target and with AVX2 enabled, and
// picked at run time. Both perform the same IEEE operations in the same order (Rust never
// contracts a * b + c into a fused multiply-add on its own; where a fused multiply-add is wanted
// the scalar code calls `mul_add`), so they give the same values.

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn residuals_avx2(m: &CurvatureBatch, x: &[f64], out: &mut [f64]) -> bool {
    residuals(m, x, out)
}

/// [`accumulate`] with explicit 4-wide AVX2 arithmetic: lane `l` of each vector performs
/// exactly the scalar loop's operations on sample `4 k + l` (products of the weighted
/// coordinates added by fused multiply-adds, which round once, as `f64::mul_add` does), so the
/// two give the same sums bit for bit (the unit test checks it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn accumulate_avx2(m: &CurvatureBatch, weights: &[f64], ne: &mut NormalEquations) {
    use std::arch::x86_64::*;
    let n = m.check_lengths(weights);
    let full = n - n % 4;
    let zero = _mm256_setzero_pd();
    let mut acc = [zero; 12];
    let mut i = 0;
    while i < full {
        // SAFETY: i + 4 <= full <= n, the length of every slice read (check_lengths).
        let ld = |v: &[f64]| unsafe { _mm256_loadu_pd(v.as_ptr().add(i)) };
        let w = ld(weights);
        // w if w > 0, else +0 (NaN compares false).
        let w = _mm256_and_pd(w, _mm256_cmp_pd::<_CMP_GT_OQ>(w, zero));
        let (x, y, z, u, v) = (ld(&m.x), ld(&m.y), ld(&m.z), ld(&m.bu), ld(&m.bv));
        let (wx, wy, wz) = (
            _mm256_mul_pd(w, x),
            _mm256_mul_pd(w, y),
            _mm256_mul_pd(w, z),
        );
        for (a, (p, q)) in acc.iter_mut().zip([
            (wx, x),
            (wx, y),
            (wy, y),
            (wx, z),
            (wy, z),
            (wz, z),
            (wx, u),
            (wy, u),
            (wx, v),
            (wz, u),
            (wy, v),
            (wz, v),
        ]) {
            *a = _mm256_fmadd_pd(p, q, *a);
        }
        i += 4;
    }
    let mut s = [[0.0f64; 4]; 12];
    for (lanes, a) in s.iter_mut().zip(acc) {
        // SAFETY: `lanes` holds 4 f64.
        unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), a) };
    }
    accumulate_tail(m, weights, full, &mut s);
    finish_sums(&s, ne);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn squared_residuals_avx2(m: &CurvatureBatch, x: &[f64], out: &mut [f64]) -> bool {
    squared_residuals(m, x, out)
}

#[inline(always)]
fn residuals(m: &CurvatureBatch, x: &[f64], out: &mut [f64]) -> bool {
    let finite = squared_residuals(m, x, out);
    for v in out.iter_mut() {
        *v = v.sqrt();
    }
    finite
}

/// `out[i] = r0^2 + r1^2` for every sample; whether all are finite.
#[inline(always)]
fn squared_residuals(m: &CurvatureBatch, x: &[f64], out: &mut [f64]) -> bool {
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
    bad == 0
}

/// The 12 lane-wise sums, in the order S_xx, S_xy, S_yy, S_xz, S_yz, S_zz, then the
/// right-hand sides x B_u, y B_u, x B_v, z B_u, y B_v, z B_v (see [`CurvatureBatch`]).
#[inline(always)]
fn accumulate(m: &CurvatureBatch, weights: &[f64], ne: &mut NormalEquations) {
    let n = m.check_lengths(weights);
    let (ax, ay, az, bu, bv) = (&m.x[..n], &m.y[..n], &m.z[..n], &m.bu[..n], &m.bv[..n]);
    let mut s = [[0.0f64; 4]; 12];
    let full = n - n % 4;
    for i in (0..full).step_by(4) {
        let q = |v: &[f64]| -> [f64; 4] { v[i..i + 4].try_into().expect("4 lanes") };
        let (w, x, y, z, u, v) = (q(weights), q(ax), q(ay), q(az), q(bu), q(bv));
        for l in 0..4 {
            add_sample(&mut s, l, w[l], x[l], y[l], z[l], u[l], v[l]);
        }
    }
    accumulate_tail(m, weights, full, &mut s);
    finish_sums(&s, ne);
}

/// Sample `(w, x, y, z, u, v)` into lane `l` of the 12 sums.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn add_sample(s: &mut [[f64; 4]; 12], l: usize, w: f64, x: f64, y: f64, z: f64, u: f64, v: f64) {
    // Weights that are not positive (0, negative, NaN) add nothing.
    let w = if w > 0.0 { w } else { 0.0 };
    let (wx, wy, wz) = (w * x, w * y, w * z);
    for (k, (p, q)) in [
        (wx, x),
        (wx, y),
        (wy, y),
        (wx, z),
        (wy, z),
        (wz, z),
        (wx, u),
        (wy, u),
        (wx, v),
        (wz, u),
        (wy, v),
        (wz, v),
    ]
    .into_iter()
    .enumerate()
    {
        // One rounding per term, as the vector path's fused multiply-add.
        s[k][l] = p.mul_add(q, s[k][l]);
    }
}

/// The samples from `full` on (fewer than 4), sample `full + l` into lane `l`.
#[inline(always)]
fn accumulate_tail(m: &CurvatureBatch, weights: &[f64], full: usize, s: &mut [[f64; 4]; 12]) {
    for (l, i) in (full..weights.len()).enumerate() {
        add_sample(s, l, weights[i], m.x[i], m.y[i], m.z[i], m.bu[i], m.bv[i]);
    }
}

/// Adds the lanes pairwise, `(l0 + l1) + (l2 + l3)`, and the sums into `ne`.
#[inline(always)]
fn finish_sums(s: &[[f64; 4]; 12], ne: &mut NormalEquations) {
    let t = s.map(|v| (v[0] + v[1]) + (v[2] + v[3]));
    let [sxx, sxy, syy, sxz, syz, szz, xbu, ybu, xbv, zbu, ybv, zbv] = t;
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
        // The AVX2 and baseline passes give the same values bit for bit.
        let mut c = NormalEquations::new(5);
        c.add_row(0.5, &[1.0, 2.0, 3.0, 4.0, 5.0], 1.0);
        accumulate(&batch, &w, &mut c);
        let mut r3 = vec![0.0; s.len()];
        assert!(residuals(&batch, &x, &mut r3));
        assert_eq!(r, r3);
        assert!(squared_residuals(&batch, &x, &mut r3));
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
}
