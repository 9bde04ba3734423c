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
    /// The residuals of [`CurvatureModel::residual`] in one pass (the same arithmetic, in the
    /// same order, so the same values), with `x` held in registers.
    fn residuals_into(&self, x: &[f64], out: &mut [f64]) -> bool {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { residuals_avx2(self.0, x, out) };
        }
        residuals(self.0, x, out)
    }
    fn accumulate_weighted(&self, weights: &[f64], ne: &mut NormalEquations) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { accumulate_avx2(self.0, weights, ne) };
        }
        accumulate(self.0, weights, ne)
    }
}

// The batched passes are compiled twice, for the baseline target and with AVX2 enabled,
// and picked at run time. Both perform the same IEEE operations in the same order (Rust never
// contracts a * b + c into a fused multiply-add on its own), so they give the same values.

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn residuals_avx2(s: &[NormalVariationSample], x: &[f64], out: &mut [f64]) -> bool {
    residuals(s, x, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn accumulate_avx2(s: &[NormalVariationSample], weights: &[f64], ne: &mut NormalEquations) {
    accumulate(s, weights, ne)
}

/// The residuals of [`CurvatureModel::residual`] in one pass (the same arithmetic, in the same
/// order, so the same values), with `x` held in registers.
#[inline(always)]
fn residuals(samples: &[NormalVariationSample], x: &[f64], out: &mut [f64]) -> bool {
    {
        let [x0, x1, x2, x3, x4]: [f64; 5] = x[..5].try_into().expect("5 parameters");
        assert_eq!(out.len(), samples.len(), "one residual per sample");
        let mut finite = true;
        for (s, o) in samples.iter().zip(out.iter_mut()) {
            let (a, b) = (&s.a, &s.b);
            let r0 = x0 * a.x + x1 * a.y + x2 * a.z - b.x;
            let r1 = x1 * a.x + x3 * a.y + x4 * a.z - b.y;
            let r = (r0 * r0 + r1 * r1).sqrt();
            finite &= r.is_finite();
            *o = r;
        }
        finite
    }
}

/// The sums of [`CurvatureModel::accumulate`] over a batch, kept in registers: 16 running sums
/// (the 11 non-zero entries of the upper triangle and the 5 right-hand sides), each receiving
/// the same products in the same order as the per-sample [`NormalEquations::add_sparse_row`]
/// calls, so the result is the same up to the sign of a zero. A sample with a weight that is
/// not positive adds zeros (its weight is replaced by 0), which leaves every sum unchanged.
#[inline(always)]
fn accumulate(samples: &[NormalVariationSample], weights: &[f64], ne: &mut NormalEquations) {
    {
        assert_eq!(weights.len(), samples.len(), "one weight per sample");
        // Entries (i, j) of row 0 = (ax, ay, az, 0, 0) and row 1 = (0, ax, 0, ay, az).
        let mut n00 = *ne.upper_mut(0, 0);
        let mut n01 = *ne.upper_mut(0, 1);
        let mut n11 = *ne.upper_mut(1, 1);
        let mut n02 = *ne.upper_mut(0, 2);
        let mut n12 = *ne.upper_mut(1, 2);
        let mut n22 = *ne.upper_mut(2, 2);
        let mut n13 = *ne.upper_mut(1, 3);
        let mut n33 = *ne.upper_mut(3, 3);
        let mut n14 = *ne.upper_mut(1, 4);
        let mut n34 = *ne.upper_mut(3, 4);
        let mut n44 = *ne.upper_mut(4, 4);
        let c = ne.rhs_mut();
        let [mut c0, mut c1, mut c2, mut c3, mut c4]: [f64; 5] =
            c[..5].try_into().expect("5 parameters");
        for (s, &w) in samples.iter().zip(weights) {
            let w = if w > 0.0 { w } else { 0.0 };
            let (ax, ay, az, bx, by) = (s.a.x, s.a.y, s.a.z, s.b.x, s.b.y);
            let (wx, wy, wz) = (w * ax, w * ay, w * az);
            // Row 0, in add_sparse_row's order.
            n00 += wx * ax;
            c0 += wx * bx;
            n01 += wy * ax;
            n11 += wy * ay;
            c1 += wy * bx;
            n02 += wz * ax;
            n12 += wz * ay;
            n22 += wz * az;
            c2 += wz * bx;
            // Row 1.
            n11 += wx * ax;
            c1 += wx * by;
            n13 += wy * ax;
            n33 += wy * ay;
            c3 += wy * by;
            n14 += wz * ax;
            n34 += wz * ay;
            n44 += wz * az;
            c4 += wz * by;
        }
        c[..5].copy_from_slice(&[c0, c1, c2, c3, c4]);
        for (i, j, v) in [
            (0, 0, n00),
            (0, 1, n01),
            (1, 1, n11),
            (0, 2, n02),
            (1, 2, n12),
            (2, 2, n22),
            (1, 3, n13),
            (3, 3, n33),
            (1, 4, n14),
            (3, 4, n34),
            (4, 4, n44),
        ] {
            *ne.upper_mut(i, j) = v;
        }
    }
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

    /// The batched passes must give exactly (bit for bit, up to the sign of zero) what the
    /// per-sample methods give: they perform the same floating-point operations in the same
    /// order, so no rounding tolerance applies.
    #[test]
    fn batched_passes_match_per_sample_methods() {
        let s = samples();
        let m = CurvatureModel(&s);
        let x = [0.5, -0.25, 0.125, 1.5, -0.75];
        let mut r = vec![0.0; s.len()];
        assert!(m.residuals_into(&x, &mut r));
        for (i, &ri) in r.iter().enumerate() {
            assert_eq!(ri, m.residual(i, &x));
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
        a.add_row(0.5, &[1.0, 2.0, 3.0, 4.0, 5.0], 1.0); // a non-zero start
        b.add_row(0.5, &[1.0, 2.0, 3.0, 4.0, 5.0], 1.0);
        for (i, &wi) in w.iter().enumerate() {
            if wi > 0.0 {
                m.accumulate(i, wi, &mut a);
            }
        }
        m.accumulate_weighted(&w, &mut b);
        for i in 0..5 {
            for j in i..5 {
                assert_eq!(a.matrix(i, j), b.matrix(i, j), "({i}, {j})");
            }
        }
        assert_eq!(a.rhs(), b.rhs());
    }
}
