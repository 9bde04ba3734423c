//! Laws of the robust building blocks: every loss (after statsmodels' `test_norms_consistent`),
//! the MAD scale (equivariance, breakdown), LossKind parsing, and Send + Sync.

use curvest::robust::{
    Cauchy, FixedScale, GemanMcClure, Huber, Irls, IrlsWorkspace, LeastSquares, LinearSolver, Loss,
    LossKind, Mad, ScaleEstimator, ScaleKind, Tukey, Welsch,
};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

const EPS: f64 = f64::EPSILON;

/// Every loss under test, with `L = sup |psi'|` (the Lipschitz constant of psi, used by the
/// finite-difference bound) and `K = sup |psi'''| near 0` bound (for the weight limit).
fn losses() -> Vec<(Box<dyn Loss>, f64)> {
    // sup |psi'|: least squares, Huber: 1; Tukey: psi' = (1 - u^2)(1 - 5u^2) in [-0.8, 1];
    // Cauchy: psi' = (1 - u^2) / (1 + u^2)^2 in [-1/8, 1]; Welsch: psi' = e^-u^2 (1 - 2u^2) in
    // [-0.45, 1]; Geman-McClure with scale c: psi' = 2 (1 - 3u^2) / (c^2 (1 + u^2)^3), so
    // |psi'| <= 2 / c^2.
    let gm = |c: f64| 2.0 / (c * c);
    vec![
        (Box::new(LeastSquares), 1.0),
        (Box::new(GemanMcClure::DEFAULT), gm(1.0)),
        (Box::new(GemanMcClure::new(0.5).unwrap()), gm(0.5)),
        (Box::new(GemanMcClure::new(3.0).unwrap()), gm(3.0)),
        (Box::new(Huber::DEFAULT), 1.0),
        (Box::new(Huber::new(0.5).unwrap()), 1.0),
        (Box::new(Tukey::DEFAULT), 1.0),
        (Box::new(Tukey::new(1.0).unwrap()), 1.0),
        (Box::new(Cauchy::DEFAULT), 1.0),
        (Box::new(Cauchy::new(0.7).unwrap()), 1.0),
        (Box::new(Welsch::DEFAULT), 1.0),
        (Box::new(Welsch::new(0.8).unwrap()), 1.0),
        (Box::new("huber:2.0".parse::<LossKind>().unwrap()), 1.0),
        (Box::new("tukey".parse::<LossKind>().unwrap()), 1.0),
        (Box::new(LossKind::default()), gm(1.0)),
        (Box::new("ls".parse::<LossKind>().unwrap()), 1.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The fused and batched forms agree with `rho` and `weight`. The batch gets `r^2` and
    /// standardises with one multiplication, `t' = sqrt(r^2) * (1 / sigma)` (or, for GM,
    /// `u^2 = r^2 (1 / (sigma c))^2`), within `2 eps |t|` of `t = r / sigma`; every
    /// loss here has `|t rho'(t)| <= 2 rho(t)` and `|t w'(t)| <= w(0)` (GM: 8u^2 / (c^2 (1 +
    /// u^2)^3) <= 0.6 w(0); Tukey 4u^2 (1 - u^2) <= 1; Welsch 2u^2 e^-u^2 <= 0.74; Cauchy
    /// 2u^2 / (1 + u^2)^2 <= 0.5; Huber c / |t| <= 1), so the change of t moves rho by at most
    /// `4 eps rho` and w by `2 eps w(0)`; with a few roundings of the formulas themselves, the
    /// bounds are `16 eps rho` and `16 eps (w + w(0))`. A bounded loss (Tukey, Welsch, GM)
    /// writes rho as `sup rho x (1 - something)` in some form, which cancels near 0: its rho
    /// may also be off by a few roundings of `sup rho` in absolute terms (`8 eps sup rho`).
    #[test]
    fn fused_and_batched_losses_agree(r in proptest::collection::vec(-30.0f64..30.0, 0..40), sigma in 0.05f64..20.0) {
        for (loss, _) in losses() {
            let name = loss.name();
            let w0 = loss.weight(0.0);
            let sup = loss.rho(1e300);
            let sup = if sup.is_finite() { sup } else { 0.0 };
            let tol_rho = |v: f64| 16.0 * EPS * v + 8.0 * EPS * sup;
            let n = r.len();
            let (mut rho, mut w) = (vec![f64::NAN; n + 1], vec![f64::NAN; n + 1]);
            let r2: Vec<f64> = r.iter().map(|v| v * v).collect();
            loss.rho_weight_from_squares(&r2, 1.0 / sigma, &mut rho, &mut w);
            prop_assert!(rho[n].is_nan() && w[n].is_nan(), "{}: wrote past the input", name);
            for i in 0..n {
                let t = r[i] / sigma;
                let (fr, fw) = loss.rho_weight(t);
                prop_assert!((fr - loss.rho(t)).abs() <= tol_rho(loss.rho(t)), "{} fused rho t={}", name, t);
                prop_assert!((fw - loss.weight(t)).abs() <= 16.0 * EPS * (loss.weight(t) + w0), "{} fused w t={}", name, t);
                prop_assert!((rho[i] - loss.rho(t)).abs() <= tol_rho(loss.rho(t)), "{} batch rho t={}: {} {}", name, t, rho[i], loss.rho(t));
                prop_assert!((w[i] - loss.weight(t)).abs() <= 16.0 * EPS * (loss.weight(t) + w0), "{} batch w t={}", name, t);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn loss_laws(t in -20.0f64..20.0, s in 0.0f64..1.0) {
        for (loss, lip) in losses() {
            let name = loss.name();
            // rho(0) = 0, psi(0) = 0.
            prop_assert_eq!(loss.rho(0.0), 0.0, "{}", name);
            prop_assert_eq!(loss.psi(0.0), 0.0, "{}", name);
            // Even rho, odd psi, even weight: every formula uses |t| or t^2, and (-t)^2 = t^2
            // exactly in floating point, so these hold bit for bit.
            prop_assert_eq!(loss.rho(t), loss.rho(-t), "{} t={}", name, t);
            prop_assert_eq!(loss.psi(t), -loss.psi(-t), "{} t={}", name, t);
            prop_assert_eq!(loss.weight(t), loss.weight(-t), "{} t={}", name, t);
            // Non-decreasing in |t|: |t1| = s |t| <= |t|. Each rho is evaluated to a few
            // ulps, so allow 8 eps relative.
            let (r1, r2) = (loss.rho(s * t), loss.rho(t));
            prop_assert!(r1 <= r2 + 8.0 * EPS * r2.abs(), "{} rho({}) = {} > rho({}) = {}", name, s * t, r1, t, r2);
            prop_assert!(r2 >= 0.0);
            // weight = psi / t, away from 0 (both sides are a few ulps from exact).
            let w = loss.weight(t);
            prop_assert!(w.is_finite() && w >= 0.0, "{} w({}) = {}", name, t, w);
            if t.abs() > 1e-3 {
                let q = loss.psi(t) / t;
                prop_assert!((w - q).abs() <= 16.0 * EPS * w.abs().max(q.abs()), "{} t={}: w={} psi/t={}", name, t, w, q);
            }
            // psi = d rho / dt by central differences with step h. The central difference is the
            // mean of psi over [t - h, t + h], so it differs from psi(t) by at most h/2 * sup|psi'|
            // (valid across Huber's and Tukey's kinks too); rounding of the two rho values adds at
            // most 2 * 4 eps * max|rho| / (2h).
            let h = 1e-6;
            let (rp, rm) = (loss.rho(t + h), loss.rho(t - h));
            let fd = (rp - rm) / (2.0 * h);
            let tol = 0.5 * h * lip + 4.0 * EPS * rp.abs().max(rm.abs()) / h;
            prop_assert!((fd - loss.psi(t)).abs() <= tol, "{} t={}: fd={} psi={} tol={}", name, t, fd, loss.psi(t), tol);
        }
    }
}

#[test]
fn weight_at_zero_is_the_limit_and_infinities_are_finite() {
    for (loss, _) in losses() {
        let name = loss.name();
        // psi(h) / h = psi'(0) + psi'''(0) h^2 / 6 + ...; |psi'''(0)| <= 24 / c^4 for every loss
        // here (Geman-McClure: psi = 2t/c^2 - 4t^3/c^4 + ..., psi'''(0) = -24/c^4, and c >= 0.5 so
        // <= 384); with h = 1e-5, the gap is below 384 * 1e-10 / 6 < 1e-8, plus rounding ~eps.
        let h = 1e-5;
        let w0 = loss.weight(0.0);
        assert!((w0 - loss.psi(h) / h).abs() < 1e-8, "{name}: w(0) = {w0}");
        for t in [f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300, 1e-300] {
            let w = loss.weight(t);
            assert!(w.is_finite() && w >= 0.0, "{name}: w({t}) = {w}");
            assert!(!loss.psi(t).is_nan(), "{name}: psi({t})");
            assert!(!loss.rho(t).is_nan(), "{name}: rho({t})");
        }
    }
}

#[test]
fn geman_mcclure_is_the_thesis_form() {
    // Thesis §5.2: rho = t^2 / (1 + t^2), w = 2 / (1 + t^2)^2.
    let gm = GemanMcClure::DEFAULT;
    for t in [0.0, 0.3, 1.0, 2.5, 10.0] {
        let t2: f64 = t * t;
        assert!((gm.rho(t) - t2 / (1.0 + t2)).abs() <= 2.0 * EPS);
        assert!((gm.weight(t) - 2.0 / ((1.0 + t2) * (1.0 + t2))).abs() <= 4.0 * EPS);
    }
    assert_eq!(gm.weight(0.0), 2.0);
    assert_eq!(gm.rho(f64::INFINITY), 1.0);
    // The normalised losses have weight(0) = 1 and rho ~ t^2 / 2.
    for l in [
        &Huber::DEFAULT as &dyn Loss,
        &Tukey::DEFAULT,
        &Cauchy::DEFAULT,
        &Welsch::DEFAULT,
    ] {
        assert_eq!(l.weight(0.0), 1.0, "{}", l.name());
        assert!((l.rho(1e-4) - 0.5e-8).abs() < 1e-14, "{}", l.name());
    }
}

#[test]
fn defaults_are_the_cited_constants() {
    assert_eq!(Huber::DEFAULT.c(), 1.345);
    assert_eq!(Tukey::DEFAULT.c(), 4.685);
    assert_eq!(Cauchy::DEFAULT.c(), 2.3849);
    assert_eq!(Welsch::DEFAULT.c(), 2.9846);
    assert_eq!(GemanMcClure::DEFAULT.c(), 1.0);
    assert!(Huber::new(0.0).is_err() && Huber::new(f64::NAN).is_err() && Tukey::new(-1.0).is_err());
}

#[test]
fn loss_kind_parses_and_round_trips() {
    for name in LossKind::NAMES {
        let k: LossKind = name.parse().unwrap();
        assert_eq!(k.name(), name);
        let back: LossKind = k.to_string().parse().unwrap();
        assert_eq!(back, k);
    }
    assert_eq!(
        "Huber:2.5".parse::<LossKind>().unwrap(),
        LossKind::Huber(Huber::new(2.5).unwrap())
    );
    assert_eq!(
        "gm".parse::<LossKind>().unwrap(),
        LossKind::GemanMcClure(GemanMcClure::DEFAULT)
    );
    assert_eq!(
        "bisquare".parse::<LossKind>().unwrap(),
        LossKind::Tukey(Tukey::DEFAULT)
    );
    for bad in [
        "hubr",
        "huber:",
        "huber:abc",
        "huber:-1",
        "huber:inf",
        "least-squares:1",
        "",
    ] {
        assert!(bad.parse::<LossKind>().is_err(), "{bad:?} should not parse");
    }
    // Dispatch: LossKind computes exactly what the typed loss does.
    let k = LossKind::Welsch(Welsch::new(1.5).unwrap());
    let w = Welsch::new(1.5).unwrap();
    for t in [0.0, 0.7, -3.0] {
        assert_eq!(k.rho(t), w.rho(t));
        assert_eq!(k.psi(t), w.psi(t));
        assert_eq!(k.weight(t), w.weight(t));
    }
}

fn mad(r: &[f64]) -> f64 {
    Mad::DEFAULT.scale(r, &mut Vec::new())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn mad_is_scale_equivariant(r in prop::collection::vec(-1e3f64..1e3, 1..60), c in -1e3f64..1e3) {
        // |c r_i| is |c| |r_i| rounded (eps/2 relative, and rounding is monotone so the order
        // is kept); the median of two adds eps/2; the factor 1.4826 eps/2 on each side: at most
        // 3 eps relative in all.
        let a = mad(&r.iter().map(|x| c * x).collect::<Vec<_>>());
        let b = c.abs() * mad(&r);
        prop_assert!((a - b).abs() <= 3.0 * EPS * b.abs() + f64::MIN_POSITIVE, "{} vs {}", a, b);
    }

    #[test]
    fn mad_resists_just_under_half_contamination(
        clean in prop::collection::vec(-10.0f64..10.0, 2..120),
        pick in prop::collection::vec(any::<prop::sample::Index>(), 0..120),
    ) {
        // Replace m = ceil(n/2) - 1 (< n/2) entries by 1e12. Each replaced value only grows, so
        // every order statistic of |r| grows: mad >= the clean mad. And the contaminated median
        // (the ranks n/2 and n/2 + 1, 1-based, for even n; (n+1)/2 for odd n) is at most the
        // clean order statistic m ranks higher, which exists since rank + m <= n: the estimate
        // stays at most 1.4826 max|clean|, whatever the outliers' size.
        let n = clean.len();
        let m = n.div_ceil(2) - 1;
        let mut dirty = clean.clone();
        let mut chosen = 0;
        // Random positions first, then the first clean ones, until m are replaced.
        for ix in &pick {
            if chosen == m {
                break;
            }
            let i = ix.index(n);
            if dirty[i] != 1e12 {
                dirty[i] = 1e12;
                chosen += 1;
            }
        }
        for v in dirty.iter_mut() {
            if chosen == m {
                break;
            }
            if *v != 1e12 {
                *v = 1e12;
                chosen += 1;
            }
        }
        prop_assert_eq!(chosen, m);
        let max_clean = clean.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let (sc, sd) = (mad(&clean), mad(&dirty));
        prop_assert!(sd >= sc, "{} < {}", sd, sc);
        prop_assert!(sd <= 1.4826 * max_clean * (1.0 + 2.0 * EPS), "{} > 1.4826 * {}", sd, max_clean);
    }
}

#[test]
fn mad_breaks_down_at_half_and_not_before_on_gaussian_residuals() {
    // n = 1001 standard normal residuals; 490 (49%) replaced by 1e6, the smallest ones first
    // (the worst case for the median). The contaminated median of |r| is then the clean order
    // statistic of rank 501 + 490 = 991 of 1001, the 0.99 quantile of |Z| = 2.576, with standard
    // error sqrt(p (1 - p) / n) / (2 phi(2.576)) = 0.0031 / 0.029 = 0.11: below 3.0 at 4 standard
    // errors, so sigma < 1.4826 * 3.0 = 4.45, where the outliers are at 1e6.
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let normal = Normal::new(0.0, 1.0).unwrap();
    let mut r: Vec<f64> = (0..1001).map(|_| normal.sample(&mut rng)).collect();
    // The clean MAD estimates sigma = 1 with standard error ~ 1.166 / sqrt(n) = 0.037.
    let clean = mad(&r);
    assert!((clean - 1.0).abs() < 0.15, "clean {clean}");
    r.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    for v in r.iter_mut().take(490) {
        *v = 1e6;
    }
    let s = mad(&r);
    assert!(s < 1.4826 * 3.0, "contaminated {s}");
    // 501 of 1001 (more than half) breaks it: the median is an outlier.
    r.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    for v in r.iter_mut().take(501) {
        *v = 1e6;
    }
    assert_eq!(mad(&r), 1.4826 * 1e6);
}

#[test]
fn mad_zero_floor_and_scratch() {
    assert_eq!(mad(&[]), 0.0);
    assert_eq!(
        mad(&[0.0, 0.0, 5.0]),
        0.0,
        "more than half exact zeros: zero scale"
    );
    let floored = Mad::with_floor(2.0).unwrap();
    assert_eq!(floored.scale(&[0.1, 0.1, 0.1], &mut Vec::new()), 2.0);
    assert_eq!(floored.scale(&[10.0], &mut Vec::new()), 1.4826 * 10.0);
    assert!(Mad::with_floor(-1.0).is_err() && Mad::with_floor(f64::NAN).is_err());
    // Even count: mean of the two middle |r|.
    assert_eq!(mad(&[1.0, -3.0, 2.0, 4.0]), 1.4826 * 2.5);
    // The scratch is not reallocated when it has the capacity.
    let mut scratch = Vec::with_capacity(64);
    let ptr = scratch.as_ptr();
    Mad::DEFAULT.scale(&[1.0; 64], &mut scratch);
    assert_eq!(scratch.as_ptr(), ptr);
    assert_eq!(scratch.capacity(), 64);
    // FixedScale.
    assert_eq!(
        FixedScale::new(3.0).unwrap().scale(&[1e9], &mut scratch),
        3.0
    );
    assert!(FixedScale::new(0.0).is_err() && FixedScale::new(f64::INFINITY).is_err());
    assert_eq!(
        ScaleKind::default().scale(&[2.0], &mut scratch),
        1.4826 * 2.0
    );
}

#[test]
fn everything_is_send_and_sync() {
    fn both<T: Send + Sync>() {}
    both::<LeastSquares>();
    both::<GemanMcClure>();
    both::<Huber>();
    both::<Tukey>();
    both::<Cauchy>();
    both::<Welsch>();
    both::<LossKind>();
    both::<Box<dyn Loss>>();
    both::<Mad>();
    both::<FixedScale>();
    both::<ScaleKind>();
    both::<Box<dyn ScaleEstimator>>();
    both::<Irls>();
    both::<Irls<LossKind, ScaleKind>>();
    both::<Irls<Box<dyn Loss>, Box<dyn ScaleEstimator>>>();
    both::<IrlsWorkspace>();
    both::<LinearSolver>();
}
