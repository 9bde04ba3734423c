//! Standard errors of the robust fit's curvature: the covariance of the fitted shape-operator
//! entries `(a, b, d)` and its propagation through the principal decomposition.
//!
//! **The covariance.** The robust fit solves the estimating equation
//! `sum_i w_i A_i^T r_i(x) = 0` (thesis eq. 4.5; `A_i` the 2x5 design of sample `i`, `r_i` its
//! residual 2-vector, `w_i` the final IRLS weight, prior weight times `psi(t_i) / t_i`). The
//! M-estimator's covariance is the sandwich `B^-1 V B^-1` (Huber 1981, *Robust Statistics*,
//! ch. 7), `B` the derivative of the estimating function and `V` the covariance of the sum of
//! the scores `s_i = w_i A_i^T r_i`. The dense sampler's samples are the pairs of the support's
//! `n` points, and the noise belongs to the points, not to the pairs: a pair `(i, j)` carries
//! `eps_j - eps_i`, the noise of its two points' normals, so every point enters about `n - 1`
//! samples and the scores are not independent. [`shape_covariance`] writes each score as a sum
//! of per-point terms (the points are the clusters of a cluster-robust sandwich, with the
//! pairs' two-way membership resolved by the noise model): with
//! `G_p = sum_{samples (p, j)} w A^T - sum_{samples (i, p)} w A^T` (5x2) and i.i.d. point noise
//! of variance `tau^2` per tangential component,
//!
//! `Cov(x) = tau^2 M^-1 (sum_p G_p G_p^T) M^-1`,  `M = sum_i w_i A_i^T A_i`.
//!
//! The count of independent noise terms is the number of points (less those whose pairs all
//! carry zero weight), not the `n (n - 1) / 2` pairs: a per-pair count would make a support of
//! `n` points look `n / 2` times more certain. The scale `tau` comes from the MAD scale `sigma`
//! of the residual norms: for a pair's residual with Gaussian components of variance
//! `2 tau^2`, `1.4826 median |r| = 1.7456 sqrt(2) tau`. The estimator passes the vertex's noise
//! scale ([`super::adaptive::noise_scale`], the residual scale of a model two orders higher,
//! free of the quadratic model's misfit) where it has one, the fit's own IRLS scale elsewhere.
//!
//! **Propagation.** With `S = [[a, b], [b, d]]`, `H = (a + d) / 2`, `q = (a - d) / 2`,
//! `D = sqrt(q^2 + b^2)`, `k1,2 = H +- D` and the angle of `d1`
//! `theta = atan2(2 b, a - d) / 2`, `c = cos theta`, `s = sin theta`, the gradients with
//! respect to `(a, b, d)` are
//!
//! * `grad k1 = (c^2, 2 c s, s^2)`, `grad k2 = (s^2, -2 c s, c^2)`, `grad H = (1/2, 0, 1/2)`;
//! * `grad K = (d, -2 b, a)` for `K = a d - b^2`;
//! * `grad theta = (-b, a - d, b) / (k1 - k2)^2`;
//!
//! and `se(f)^2 = grad f^T C grad f` for the covariance `C` of `(a, b, d)` (the delta method).
//! `K` is a quadratic form, `K = x^T Q x` with `Q = [[0, 0, 1/2], [0, -1, 0], [1/2, 0, 0]]`, and
//! for Gaussian `x` its variance is exactly `4 mu^T Q C Q mu + 2 tr((Q C)^2)`: the first term is
//! the delta method's, the second keeps `se_gauss` from vanishing where `grad K = 0` (a plane).
//! The angle's gradient is unbounded as `k1 - k2 -> 0` (at an umbilic every direction is
//! principal): `se_angle` is reported only where the gap `k1 - k2` exceeds twice its standard
//! error `se(gap)` ([`ANGLE_GAP_SIGNIFICANCE`];
//! `grad (k1 - k2) = (cos 2 theta, 2 sin 2 theta, -cos 2 theta)`), and is `None` elsewhere.
//!
//! **The bias-aware interval.** With a bound `B` on the bias ([`bias_bound`]), the error of an
//! estimate is `e = beta + se Z`, `|beta| <= B`, `Z` standard normal. The interval
//! `estimate +- se cv_gamma(B / se)`, with `cv_gamma(t)` the `gamma` quantile of `|N(t, 1)|`,
//! i.e. the root `c` of
//!
//! `Phi(c - t) - Phi(-c - t) = gamma`,
//!
//! covers the truth with probability at least `gamma` for every bias within the bound, and
//! exactly `gamma` for `|beta| = B` (the critical value of Armstrong and Kolesar 2020, "Simple
//! and honest confidence intervals in nonparametric regression", *Quantitative Economics* 11).
//! Its half-width lies between `z_gamma se` (no bias) and the sum `z_gamma se + B`, which
//! over-covers for every `B > 0`; for `B >> se` it tends to `B + Phi^-1(gamma) se` (one tail
//! only), 0.32 se narrower than the sum at 95% ([`bias_aware_half_width`]).

use super::bias_pool::Pooled;
use crate::field::CurvatureUncertainty;
use crate::fit::NormalVariationSample;

/// The MAD scale of the residual norm `|r|` of a 2-vector with i.i.d. Gaussian components of
/// standard deviation `s` is `1.4826 median |r| = 1.4826 s sqrt(2 ln 2) = 1.7456 s`.
pub const MAD_OF_NORM_PER_COMPONENT: f64 = 1.745_6;

/// The gap `k1 - k2`, in its own standard errors, below which the principal directions count
/// as undetermined and `se_angle` is `None`: 2, a two-sided test of `gap = 0` at about the 5%
/// level (the gap is non-negative by construction, so this is conservative).
pub const ANGLE_GAP_SIGNIFICANCE: f64 = 2.0;

/// The symmetric 3x3 covariance of the shape-operator entries `(a, b, d)`, stored by its six
/// distinct entries `[aa, ab, ad, bb, bd, dd]` (units 1/length^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeCovariance(pub [f64; 6]);

impl ShapeCovariance {
    /// A covariance with the given standard errors and no correlation (for fits that give
    /// standard errors only, as the joint model's [`crate::fit::joint::joint_standard_errors`]).
    pub fn from_std_err(se: [f64; 3]) -> Self {
        Self([se[0] * se[0], 0.0, 0.0, se[1] * se[1], 0.0, se[2] * se[2]])
    }

    /// The full matrix.
    pub fn matrix(&self) -> nalgebra::Matrix3<f64> {
        let [aa, ab, ad, bb, bd, dd] = self.0;
        nalgebra::Matrix3::new(aa, ab, ad, ab, bb, bd, ad, bd, dd)
    }

    /// The standard errors of `(a, b, d)`: the square roots of the diagonal.
    pub fn std_err(&self) -> [f64; 3] {
        [self.0[0], self.0[3], self.0[5]].map(|v| v.max(0.0).sqrt())
    }

    /// The covariance times `f` (a change of the noise scale by `sqrt(f)`).
    pub fn scaled(&self, f: f64) -> Self {
        Self(self.0.map(|x| x * f))
    }

    /// `g^T C g`.
    fn quadratic(&self, g: [f64; 3]) -> f64 {
        let m = self.matrix();
        let g = nalgebra::Vector3::from(g);
        (g.transpose() * m * g)[(0, 0)]
    }

    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|x| x.is_finite())
    }
}

/// The covariance of `(a, b, d)` of a fit of `samples` with final weights `weights`, at the MAD
/// scale `sigma` of its residual norms (module docs, "The covariance").
///
/// `samples[i].points` index `0..points` (a [`crate::neighborhood::Neighborhood`]'s entries);
/// `g` is scratch (one 3-vector per point). `None` when `M` is singular, an index is out of
/// range, or a result is not finite.
pub fn shape_covariance(
    samples: &[NormalVariationSample],
    weights: impl Iterator<Item = f64>,
    points: usize,
    sigma: f64,
    g: &mut Vec<[f64; 3]>,
) -> Option<ShapeCovariance> {
    use nalgebra::Matrix5;
    // The rows of a sample are [a0 a1 a2 0 0] and [0 a0 0 a1 a2], so A^T A has the 6 distinct
    // products a_i a_k, each at fixed entries (`structured` below), and w A^T (5x2) is fixed by
    // the 3-vector `w a`: column 0 is [c0 c1 c2 0 0], column 1 is [0 c0 0 c1 c2]. So each
    // point's G_p is fixed by `c_p = sum_{(p, j)} w a - sum_{(i, p)} w a`, and
    // `sum_p G_p G_p^T` is `structured` of the 6 distinct entries of `sum_p c_p c_p^T`.
    #[rustfmt::skip]
    let structured = |t: &[f64; 6]| Matrix5::new(
        t[0], t[1], t[2], 0.0,  0.0,
        t[1], t[3] + t[0], t[4], t[1], t[2],
        t[2], t[4], t[5], 0.0,  0.0,
        0.0,  t[1], 0.0,  t[3], t[4],
        0.0,  t[2], 0.0,  t[4], t[5],
    );
    let outer = |t: &mut [f64; 6], u: [f64; 3], a: [f64; 3]| {
        t[0] += u[0] * a[0];
        t[1] += u[0] * a[1];
        t[2] += u[0] * a[2];
        t[3] += u[1] * a[1];
        t[4] += u[1] * a[2];
        t[5] += u[2] * a[2];
    };
    g.clear();
    g.resize(points, [0.0; 3]);
    let mut t = [0.0f64; 6];
    for (s, w) in samples.iter().zip(weights) {
        if w == 0.0 {
            continue;
        }
        let a = [s.a.x, s.a.y, s.a.z];
        let wa = a.map(|x| w * x);
        outer(&mut t, wa, a);
        let [i, j] = s.points.map(|k| k as usize);
        if i >= points || j >= points {
            return None;
        }
        for (k, &x) in wa.iter().enumerate() {
            g[i][k] += x;
            g[j][k] -= x;
        }
    }
    let m = structured(&t);
    let mut c = [0.0f64; 6];
    for p in g.iter() {
        outer(&mut c, *p, *p);
    }
    let meat = structured(&c);
    let tau = sigma / (MAD_OF_NORM_PER_COMPONENT * std::f64::consts::SQRT_2);
    // (a, b, d) are the unknowns 0, 1, 3
    const SHAPE: [usize; 3] = [0, 1, 3];
    let out = match m.try_inverse() {
        Some(minv) => {
            let cov = minv * meat * minv * (tau * tau);
            let e = |i: usize, j: usize| cov[(i, j)];
            ShapeCovariance([e(0, 0), e(0, 1), e(0, 3), e(1, 1), e(1, 3), e(3, 3)])
        }
        None => {
            // the reduced model of the fit's own fallback (`TensorSystem::solve`): where the
            // normal components of the distance vectors vanish (a planar support), `c` and `e`
            // are undetermined and the fit keeps `(a, b, d)` alone
            let sub = |x: &nalgebra::Matrix5<f64>| {
                nalgebra::Matrix3::from_fn(|i, j| x[(SHAPE[i], SHAPE[j])])
            };
            let minv = sub(&m).try_inverse()?;
            let cov = minv * sub(&meat) * minv * (tau * tau);
            let e = |i: usize, j: usize| cov[(i, j)];
            ShapeCovariance([e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2)])
        }
    };
    out.is_finite().then_some(out)
}

/// The standard errors of `k1`, `k2`, `H`, `K` and the angle of `d1` for the shape operator
/// with entries `(a, b, d)` and their covariance `cov`, by the gradients of the module docs
/// ("Propagation"; frame-invariant: the entries and `cov` must be in the same tangent frame,
/// any one). `None` when a result is not finite.
///
/// ```
/// use curvest::curvature::uncertainty::{propagate, ShapeCovariance};
/// // a cylinder of radius 1 (k1 = 1 along u, k2 = 0), independent errors 0.1 on a, b, d
/// let u = propagate([1.0, 0.0, 0.0], &ShapeCovariance::from_std_err([0.1; 3])).unwrap();
/// assert!((u.se_k1 - 0.1).abs() < 1e-12 && (u.se_k2 - 0.1).abs() < 1e-12);
/// assert!((u.se_mean - 0.1 / 2f64.sqrt()).abs() < 1e-12);
/// // the angle: grad theta = (0, 1, 0) / 1^2
/// assert!((u.se_angle.unwrap() - 0.1).abs() < 1e-12);
/// ```
pub fn propagate(entries: [f64; 3], cov: &ShapeCovariance) -> Option<CurvatureUncertainty> {
    let [a, b, d] = entries;
    let q = 0.5 * (a - d);
    let gap = 2.0 * q.hypot(b);
    let theta = 0.5 * b.atan2(q);
    let (s, c) = theta.sin_cos();
    let (s2, c2) = (2.0 * theta).sin_cos();
    let var_k1 = cov.quadratic([c * c, 2.0 * c * s, s * s]);
    let var_k2 = cov.quadratic([s * s, -2.0 * c * s, c * c]);
    let var_h = cov.quadratic([0.5, 0.0, 0.5]);
    // K = x^T Q x: exact variance for Gaussian x (module docs)
    let qm = nalgebra::Matrix3::new(0.0, 0.0, 0.5, 0.0, -1.0, 0.0, 0.5, 0.0, 0.0);
    let qc = qm * cov.matrix();
    let var_k = cov.quadratic([d, -2.0 * b, a]) + 2.0 * (qc * qc).trace();
    // the gap k1 - k2 = 2 D: grad = (cos 2theta, 2 sin 2theta, -cos 2theta)
    let var_gap = cov.quadratic([c2, 2.0 * s2, -c2]);
    let resolved = gap > ANGLE_GAP_SIGNIFICANCE * var_gap.max(0.0).sqrt() && gap > 0.0;
    let se_angle = resolved
        .then(|| cov.quadratic([-b, a - d, b]).max(0.0).sqrt() / (gap * gap))
        .filter(|x| x.is_finite());
    let out = CurvatureUncertainty {
        se_k1: var_k1.max(0.0).sqrt(),
        se_k2: var_k2.max(0.0).sqrt(),
        se_mean: var_h.max(0.0).sqrt(),
        se_gauss: var_k.max(0.0).sqrt(),
        se_angle,
        bias_mean: None,
        bias_k: None,
        umbilic_bias: if resolved { 0.0 } else { 0.5 * gap },
    };
    [out.se_k1, out.se_k2, out.se_mean, out.se_gauss]
        .iter()
        .all(|x| x.is_finite())
        .then_some(out)
}

/// Bounds on the bias of `H` and of the deviator `D = (k1 - k2) / 2` of a fit at `radius`, from
/// the pooled bias slopes of the vertex's rings ([`super::bias_pool`]): with the bias model
/// `E[H_r] = H + beta r^2` of that module, `B_H = b_H r^2` and `B_D = b_D r^2`, `b` the
/// pessimistic slope `sqrt(m^2 + max(c V, spread^2))` of [`Pooled::squared_bias_upper`] (`c` =
/// `shrink`): the pooled median slope `m` plus what its noise `V` or its variation over the
/// rings could hide, the bound the pooled-bias pass moves to larger radii by. (The shrunk
/// estimate `sqrt(max(0, m^2 - c V))` of [`Pooled::squared_bias`], which the pass chooses
/// smaller radii by, was measured too small for intervals: with it the 95% intervals of `H`
/// covered 0.44-0.93 on the regular torus at 1-10% noise, against 0.88-0.93 with the bound;
/// docs/uncertainty.md.) `B_D` is 0 without deviator slopes. The model sees the bias that
/// grows with the support (the curvature's variation across it); it does not see the error of
/// the vertex normals on a clean irregular mesh, which does not shrink with the radius.
pub fn bias_bound(mean: &Pooled, deviator: Option<&Pooled>, shrink: f64, radius: f64) -> [f64; 2] {
    let r2 = radius * radius;
    let b = |p: &Pooled| p.squared_bias_upper(shrink).max(0.0).sqrt() * r2;
    [b(mean), deviator.map_or(0.0, b)]
}

/// The standard normal distribution function `Phi(x) = erfc(-x / sqrt 2) / 2`, with the
/// complementary error function of Press et al., *Numerical Recipes in C* (2nd ed., 1992,
/// §6.2, `erfcc`): a Chebyshev fit of `erfc(z) = t exp(-z^2 + P(t))`, `t = 1 / (1 + z / 2)`,
/// fractional error below `1.2e-7` everywhere.
pub fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * z);
    let p = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * p.exp();
    if x >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
    }
}

/// The `level` quantile of `|N(t, 1)|` (module docs, "The bias-aware interval"): the root `c`
/// of `Phi(c - |t|) - Phi(-c - |t|) = level`, for `0 < level < 1`, by Newton's method kept
/// inside a bisection bracket (`f(c)` increases in `c`, `f'(c) = phi(c - t) + phi(c + t)`;
/// `[0, |t| + 9]` holds the root for every level below `1 - 1e-18`). `cv(0)` is the two-sided
/// normal quantile (1.96 at 95%); for large `t`, `cv(t) -> t + Phi^-1(level)`. `NaN` for a
/// level outside `(0, 1)` or a `t` that is not finite.
pub fn bias_aware_critical_value(t: f64, level: f64) -> f64 {
    if !(level > 0.0 && level < 1.0 && t.is_finite()) {
        return f64::NAN;
    }
    let t = t.abs();
    let f = |c: f64| normal_cdf(c - t) - normal_cdf(-c - t) - level;
    let density = |x: f64| (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let (mut lo, mut hi) = (0.0, t + 9.0);
    let mut c = t + 1.0;
    for _ in 0..100 {
        let v = f(c);
        if v < 0.0 {
            lo = c;
        } else {
            hi = c;
        }
        let d = density(c - t) + density(c + t);
        let next = c - v / d;
        let next = if next > lo && next < hi && d > 0.0 {
            next
        } else {
            0.5 * (lo + hi)
        };
        if (next - c).abs() <= 1e-12 * (1.0 + c) {
            return next;
        }
        c = next;
    }
    c
}

/// The half-width `se cv_level(bias / se)` of the bias-aware interval of an estimate with
/// standard error `se` and bias bound `bias` at nominal `level` (module docs, "The bias-aware
/// interval"; [`bias_aware_critical_value`]): `z se` without bias, about `bias + Phi^-1(level)
/// se` when the bias dominates, `bias` when `se = 0`.
///
/// ```
/// use curvest::curvature::uncertainty::bias_aware_half_width;
/// // no bias: the two-sided normal quantile, 1.96 se at 95%
/// assert!((bias_aware_half_width(0.1, 0.0, 0.95) - 0.196).abs() < 1e-4);
/// // a bias of one standard error: 2.646 se, less than the sum 1.96 se + bias = 2.96 se
/// assert!((bias_aware_half_width(0.1, 0.1, 0.95) - 0.2646).abs() < 1e-4);
/// ```
pub fn bias_aware_half_width(se: f64, bias: f64, level: f64) -> f64 {
    let bias = bias.abs();
    let t = bias / se;
    if se > 0.0 && t.is_finite() {
        se * bias_aware_critical_value(t, level)
    } else {
        bias
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The normal distribution function against values of `Phi` to 10 decimals (Abramowitz
    /// and Stegun 1964, table 26.1), within the `1.2e-7` fractional error of the `erfc` fit.
    #[test]
    fn normal_cdf_matches_tables() {
        for (x, p) in [
            (0.0, 0.5),
            (1.0, 0.841_344_746_1),
            (1.96, 0.975_002_104_9),
            (-2.5, 0.006_209_665_3),
            (3.0, 0.998_650_101_97),
        ] {
            let got = normal_cdf(x);
            assert!(
                (got - p).abs() < 1.2e-7 * p.min(1.0 - p).max(1e-3),
                "{x}: {got} vs {p}"
            );
        }
    }

    /// The bias-aware critical value: without bias the two-sided normal quantiles (to 4
    /// decimals, Abramowitz and Stegun 1964, table 26.5); with a bias of 1 and 2 standard errors the
    /// roots of `Phi(c - t) - Phi(-c - t) = gamma` computed independently (bisection with the
    /// library `erfc` of Python's `math`, 1e-12), within the `erfc` fit's error over the
    /// density (about 1e-6); for `t = 10` the one-sided limit `t + Phi^-1(gamma)`; and always
    /// between `z` and `z + t`.
    #[test]
    fn bias_aware_critical_value_matches_independent_roots() {
        let levels = [0.5, 0.68, 0.8, 0.9, 0.95, 0.98, 0.99];
        let quantiles = [0.6745, 0.9945, 1.2816, 1.6449, 1.9600, 2.3263, 2.5758];
        for (g, z) in levels.iter().zip(quantiles) {
            assert!(
                (bias_aware_critical_value(0.0, *g) - z).abs() < 1e-4,
                "level {g}"
            );
            for t in [0.3, 1.0, 4.0] {
                let c = bias_aware_critical_value(t, *g);
                assert!(c > z && c < z + t, "level {g}, t {t}: {c}");
            }
        }
        for (t, g, c) in [
            (1.0, 0.95, 2.646_145_548_2),
            (2.0, 0.95, 3.644_853_707_1),
            (1.0, 0.5, 1.050_544_292_9),
            (2.0, 0.99, 4.326_347_878_8),
            (10.0, 0.95, 11.644_853_627),
        ] {
            let got = bias_aware_critical_value(t, g);
            assert!((got - c).abs() < 1e-5, "t {t}, level {g}: {got} vs {c}");
        }
        assert!(bias_aware_critical_value(1.0, 1.0).is_nan());
        assert_eq!(bias_aware_half_width(0.0, 0.3, 0.95), 0.3);
    }

    /// The bias-aware interval's coverage is the nominal level for a bias at the bound: draws
    /// of `e = B + se Z` with `B = 1.5 se` lie within `se cv(1.5)` in 95% of cases, within 3
    /// binomial standard deviations (`3 sqrt(0.95 0.05 / R)` = 0.010 for `R = 4000`); the sum
    /// `1.96 se + B` covers `Phi(1.96) - Phi(-4.96)`, 0.975, outside that band.
    #[test]
    fn bias_aware_interval_covers_nominally_at_the_bound() {
        let (se, bias, reps) = (0.2, 0.3, 4000);
        let half = bias_aware_half_width(se, bias, 0.95);
        let mut rng = crate::synthetic::GaussianStream::new(11);
        let (mut inside, mut inside_sum) = (0usize, 0usize);
        for _ in 0..reps {
            let e = bias + se * rng.normal();
            inside += usize::from(e.abs() <= half);
            inside_sum += usize::from(e.abs() <= 1.96 * se + bias);
        }
        let tol = 3.0 * (0.95 * 0.05 / reps as f64).sqrt();
        let share = inside as f64 / reps as f64;
        assert!((share - 0.95).abs() < tol, "coverage {share}");
        assert!(inside_sum as f64 / reps as f64 > 0.95 + tol);
    }

    /// Finite differences of the principal decomposition agree with the gradients of the
    /// module docs, at a generic shape operator.
    #[test]
    fn gradients_match_finite_differences() {
        let x0 = [0.7, -0.3, 0.2];
        let f = |x: [f64; 3]| {
            let s = crate::field::ShapeOperator::new(
                crate::geometry::Frame::from_normal(crate::geometry::Vec3::z()),
                x[0],
                x[1],
                x[2],
            );
            let p = s.principal();
            let q = 0.5 * (x[0] - x[2]);
            [p.k1, p.k2, s.mean(), s.gauss(), 0.5 * x[1].atan2(q)]
        };
        let h = 1e-6;
        // one entry at a time: a covariance with variance e^2 in entry `k` only gives
        // se = |df/dx_k| e
        for k in 0..3 {
            let mut hi = x0;
            let mut lo = x0;
            hi[k] += h;
            lo[k] -= h;
            let (fh, fl) = (f(hi), f(lo));
            // a small error (1e-4), so that the gap is significant and the Gaussian's
            // second-order term (2 e^4 for `b`) is below the comparison's resolution
            let e = 1e-4;
            let mut cv = [0.0; 6];
            cv[[0, 3, 5][k]] = e * e;
            let u = propagate(x0, &ShapeCovariance(cv)).unwrap();
            let got = [u.se_k1, u.se_k2, u.se_mean, u.se_gauss, u.se_angle.unwrap()];
            for (m, g) in got.iter().enumerate() {
                let fd = ((fh[m] - fl[m]) / (2.0 * h)).abs();
                assert!(
                    (g / e - fd).abs() < 1e-6,
                    "entry {k}, quantity {m}: {g} vs {fd}"
                );
            }
        }
    }

    /// At an umbilic the angle is undetermined (`None`), and at a plane `se_gauss` is the
    /// second-order term `sqrt(2 tr((Q C)^2))`: with independent errors `e` on a, b, d,
    /// `tr((Q C)^2) = e^4 (1/4 + 1 + 1/4)`, so `se_gauss = e^2 sqrt(3)`.
    #[test]
    fn umbilics_and_planes() {
        let e = 0.1;
        let cov = ShapeCovariance::from_std_err([e; 3]);
        let u = propagate([1.0, 0.0, 1.0], &cov).unwrap();
        assert_eq!(u.se_angle, None);
        let p = propagate([0.0, 0.0, 0.0], &cov).unwrap();
        assert!((p.se_gauss - e * e * 3f64.sqrt()).abs() < 1e-15);
        assert_eq!(p.se_angle, None);
    }

    /// Dense pairs of the points `offsets` (already in the local frame), with normal
    /// variations `dn(p_j) - dn(p_i)` of the true shape operator `s` plus i.i.d. Gaussian
    /// tangential noise of `tau` per point and component, and unit weights.
    fn noisy_pairs(
        offsets: &[[f64; 3]],
        s: [f64; 3],
        tau: f64,
        rng: &mut crate::synthetic::GaussianStream,
        out: &mut Vec<NormalVariationSample>,
    ) {
        let eps: Vec<[f64; 2]> = offsets
            .iter()
            .map(|_| [tau * rng.normal(), tau * rng.normal()])
            .collect();
        let dn = |o: &[f64; 3], e: &[f64; 2]| {
            [
                s[0] * o[0] + s[1] * o[1] + e[0],
                s[1] * o[0] + s[2] * o[1] + e[1],
            ]
        };
        out.clear();
        for i in 0..offsets.len() {
            for j in i + 1..offsets.len() {
                let (oi, oj) = (offsets[i], offsets[j]);
                let (ni, nj) = (dn(&oi, &eps[i]), dn(&oj, &eps[j]));
                out.push(NormalVariationSample {
                    a: crate::geometry::Vec3::new(oj[0] - oi[0], oj[1] - oi[1], oj[2] - oi[2]),
                    b: nalgebra::Vector2::new(nj[0] - ni[0], nj[1] - ni[1]),
                    points: [i as u32, j as u32],
                    leverage_candidate: false,
                    weight: 1.0,
                });
            }
        }
    }

    /// `n` points of a regular spiral (Vogel's) in the disc of radius `radius`, on the plane
    /// (`curvature = 0`) or on the sphere of curvature `curvature` tangent to it at the origin.
    fn disc(n: usize, radius: f64, curvature: f64) -> Vec<[f64; 3]> {
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        (0..n)
            .map(|k| {
                let r = radius * ((k as f64 + 0.5) / n as f64).sqrt();
                let t = k as f64 * golden;
                let (x, y) = (r * t.cos(), r * t.sin());
                // the sphere's height below its tangent plane (z along the outward normal)
                let z = if curvature > 0.0 {
                    -(1.0 / curvature - (1.0 / (curvature * curvature) - r * r).sqrt())
                } else {
                    0.0
                };
                [x, y, z]
            })
            .collect()
    }

    /// Least squares of the samples with their weights: `(a, b, d)`.
    fn least_squares(samples: &[NormalVariationSample]) -> [f64; 3] {
        let mut sys = crate::fit::ring::TensorSystem::default();
        for smp in samples {
            sys.add([smp.a.x, smp.a.y, smp.a.z], [smp.b.x, smp.b.y], smp.weight);
        }
        let (x, _) = sys.solve().unwrap();
        [x[0], x[1], x[3]]
    }

    /// Replicates of the fit on one point set: the predicted standard errors (at the true
    /// noise, `sigma = 1.7456 sqrt 2 tau`), the replicates' standard deviations of `(a, b, d)`,
    /// and the share of replicates whose `a +- 1.96 se_a` holds the truth.
    fn replicate(
        offsets: &[[f64; 3]],
        s: [f64; 3],
        tau: f64,
        reps: usize,
    ) -> ([f64; 3], [f64; 3], f64) {
        let mut rng = crate::synthetic::GaussianStream::new(7);
        let mut samples = Vec::new();
        let sigma = tau * MAD_OF_NORM_PER_COMPONENT * std::f64::consts::SQRT_2;
        let mut g = Vec::new();
        let mut predicted = None;
        let (mut sum, mut sum2, mut inside) = ([0.0; 3], [0.0; 3], 0usize);
        for _ in 0..reps {
            noisy_pairs(offsets, s, tau, &mut rng, &mut samples);
            let x = least_squares(&samples);
            let cov = shape_covariance(
                &samples,
                samples.iter().map(|q| q.weight),
                offsets.len(),
                sigma,
                &mut g,
            )
            .unwrap();
            let se = cov.std_err();
            predicted = Some(se);
            for c in 0..3 {
                let e = x[c] - s[c];
                sum[c] += e;
                sum2[c] += e * e;
            }
            inside += usize::from((x[0] - s[0]).abs() <= 1.96 * se[0]);
        }
        let n = reps as f64;
        let sd = [0, 1, 2].map(|c| ((sum2[c] - sum[c] * sum[c] / n) / (n - 1.0)).sqrt());
        (predicted.unwrap(), sd, inside as f64 / n)
    }

    /// The per-point sandwich is the exact covariance of the least-squares fit of dense pairs
    /// under i.i.d. per-point noise: the replicates' standard deviation matches it, on a plane
    /// and on a sphere, at two sizes; and the standard error scales as `sigma / sqrt(n)` (4
    /// times the points in the same disc halve it) and linearly in `sigma`.
    ///
    /// Tolerances: the standard deviation of `R` Gaussian replicates has a relative standard
    /// error of `1 / sqrt(2 (R - 1))`, 5.0% for `R = 200`; 4 of those, 20%. The ratio of
    /// the standard errors at `n` and `4 n` points is `1/2` up to the spiral's discretisation of
    /// the disc's second moments, `O(1 / sqrt n)` in relative terms: 0.5 +- 10% at `n = 40`.
    #[test]
    fn standard_errors_match_replicates_and_scale_as_sigma_over_root_n() {
        let reps = 200;
        let tol = 4.0 / (2.0 * (reps as f64 - 1.0)).sqrt();
        for (curvature, s) in [(0.0, [0.0; 3]), (0.5, [0.5, 0.0, 0.5])] {
            let mut se_by_n = Vec::new();
            for n in [40, 160] {
                let pts = disc(n, 1.0, curvature);
                let (se, sd, _) = replicate(&pts, s, 0.01, reps);
                for c in 0..3 {
                    let rel = sd[c] / se[c] - 1.0;
                    assert!(
                        rel.abs() < tol,
                        "curvature {curvature}, n {n}, entry {c}: sd {} se {}",
                        sd[c],
                        se[c]
                    );
                }
                se_by_n.push(se[0]);
                // linear in sigma
                let (se2, _, _) = replicate(&pts, s, 0.02, 1);
                assert!((se2[0] / se[0] - 2.0).abs() < 1e-9);
            }
            let ratio = se_by_n[1] / se_by_n[0];
            assert!(
                (ratio - 0.5).abs() < 0.05,
                "curvature {curvature}: ratio {ratio}"
            );
        }
    }

    /// Coverage of `a +- 1.96 se_a` over independent replicates of a generated case (the
    /// sphere of curvature 0.5, 60 points): binomial, so within 3 binomial standard deviations,
    /// `3 sqrt(0.95 0.05 / R)` = 0.034 for `R = 400`, of 0.95.
    #[test]
    fn coverage_of_generated_replicates_is_nominal() {
        let reps = 400;
        let pts = disc(60, 1.0, 0.5);
        let (_, _, share) = replicate(&pts, [0.5, 0.0, 0.5], 0.01, reps);
        let tol = 3.0 * (0.95 * 0.05 / reps as f64).sqrt();
        assert!((share - 0.95).abs() < tol, "coverage {share}");
    }
}
