//! The IRLS solver: recovery under gross outliers, the lowest-cost rule, terminations, the
//! leverage cut, options and errors.

use curvest::robust::{
    Backend, Convergence, CostScale, FixedScale, GemanMcClure, Irls, IrlsReport, IrlsWorkspace,
    LeastSquares, LeverageCut, LinearModel, LinearSample, Loss, Mad, NormalEquations, SampleSlice,
    Termination, Tukey,
};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};

/// y = x0 + x1 t, one row per sample.
#[derive(Clone, Copy, Debug)]
struct Obs {
    t: f64,
    y: f64,
    prior: f64,
    candidate: bool,
}

impl LinearSample<2, 1> for Obs {
    fn rows(&self) -> ([[f64; 2]; 1], [f64; 1]) {
        ([[1.0, self.t]], [self.y])
    }
    fn prior_weight(&self) -> f64 {
        self.prior
    }
    fn leverage_candidate(&self) -> bool {
        self.candidate
    }
}

fn obs(t: f64, y: f64) -> Obs {
    Obs {
        t,
        y,
        prior: 1.0,
        candidate: false,
    }
}

/// y = 1 + 2 t + N(0, 0.1^2), t ~ U(0, 10), n = 200; 30% (every sample with index % 10 < 3)
/// shifted up by U(20, 50). Returns the samples and the outlier mask.
fn line_with_outliers(seed: u64) -> (Vec<Obs>, Vec<bool>) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.1).unwrap();
    let mut v = Vec::new();
    let mut mask = Vec::new();
    for k in 0..200 {
        let t: f64 = rng.random_range(0.0..10.0);
        let mut y = 1.0 + 2.0 * t + noise.sample(&mut rng);
        let out = k % 10 < 3;
        if out {
            y += rng.random_range(20.0..50.0);
        }
        v.push(obs(t, y));
        mask.push(out);
    }
    (v, mask)
}

/// Ordinary least squares through the same solver: one IRLS step with unit weights.
fn least_squares(samples: &[Obs]) -> [f64; 2] {
    let mut ne = NormalEquations::new(2);
    for s in samples {
        ne.add_row(1.0, &[1.0, s.t], s.y);
    }
    let mut x = [0.0; 2];
    curvest::robust::LinearSolver::default()
        .solve(&ne, &mut x)
        .unwrap();
    x
}

/// The least-squares line of the first 6 inliers: the clean-core initial estimate (standing in
/// for the one-ring fit).
fn clean_core_start(samples: &[Obs], mask: &[bool]) -> [f64; 2] {
    let core: Vec<Obs> = samples
        .iter()
        .zip(mask)
        .filter(|(_, &o)| !o)
        .map(|(s, _)| *s)
        .take(6)
        .collect();
    least_squares(&core)
}

fn cost_at<L: Loss>(loss: &L, model: &impl LinearModel, x: &[f64], sigma: f64) -> f64 {
    (0..model.samples())
        .map(|i| model.prior_weight(i) * loss.rho(model.residual(i, x) / sigma))
        .sum()
}

#[test]
fn recovers_a_line_from_30_percent_gross_outliers_where_least_squares_fails() {
    let (samples, mask) = line_with_outliers(42);
    let model = SampleSlice::new(&samples);
    let ls = least_squares(&samples);
    // Least squares: the 30% outliers shift the intercept by about 0.3 * E[U(20, 50)] = 10.5
    // (t is independent of the shift, so the slope is unbiased in expectation but noisy); its
    // intercept error must exceed 5.
    let ls_err = ((ls[0] - 1.0).abs(), (ls[1] - 2.0).abs());
    assert!(ls_err.0 > 5.0, "least squares error {ls_err:?}");

    // (1) The thesis's setting: Geman-McClure, MAD with the sigma_0 floor, each iterate costed
    // at its own scale, from an initial estimate fitted on a small clean core (here: the first 6
    // inliers, standing in for the one-ring fit; its error is ~0.1 / sqrt(6) in the mean).
    // At convergence the outliers sit at t = r / sigma > 50, weight 2 / t^4 < 1e-6, so the fit
    // is the least-squares line of the ~140 inliers: standard errors sigma sqrt(1/n + mean(t)^2
    // / Sxx) = 0.1 * sqrt(1/140 + 25 / (140 * 8.33)) = 0.017 for the intercept and
    // 0.1 / sqrt(140 * 8.33) = 0.003 for the slope. Bounds at 6 standard errors: 0.1 and 0.02.
    let x_core = clean_core_start(&samples, &mask);
    let mut ws = IrlsWorkspace::new();
    let thesis = Irls::<GemanMcClure, Mad>::default().with_history(true);
    let mut x = x_core;
    let rep = thesis.solve(&model, &mut x, &mut ws).unwrap();
    let err = ((x[0] - 1.0).abs(), (x[1] - 2.0).abs());
    eprintln!("LS error {ls_err:?}; GM error {err:?}; {rep:?}");
    assert!(err.0 < 0.1 && err.1 < 0.02, "GM error {err:?} ({rep:?})");
    assert_eq!(rep.termination, Termination::Converged);
    assert!(rep.iterations < 50);
    check_lowest_cost(&ws, &rep, &model, &x, rep.sigma);

    // (2) From the contaminated least-squares estimate (sigma_0 ~ 17), without the floor:
    // IRLS finds the inlier line, but costed at each iterate's shrinking scale every later
    // iterate looks worse than x_0 (sum rho(r / sigma) is non-increasing in sigma), so the
    // DESIGN.md §4 rule returns x_0 itself: the documented caveat of CostScale::Iterate.
    let no_floor = Irls::<GemanMcClure, Mad>::default()
        .with_floor_at_initial(false)
        .with_history(true);
    let mut x = ls;
    let rep = no_floor.solve(&model, &mut x, &mut ws).unwrap();
    assert_eq!((rep.best_iteration, x), (0, ls), "{rep:?}");
    // Costing every iterate at sigma_0 (CostScale::Initial) compares them on one yardstick
    // and picks an IRLS iterate. sigma_0 ~ 17 is the contaminated scale, so this cost cannot
    // rank lines within a small fraction of sigma_0 of the inlier line: assert only that the
    // pick beats least squares by an order of magnitude (error < 1 against 12.6).
    let fair = no_floor.clone().with_cost_scale(CostScale::Initial);
    let mut x = ls;
    let rep = fair.solve(&model, &mut x, &mut ws).unwrap();
    let err = ((x[0] - 1.0).abs(), (x[1] - 2.0).abs());
    eprintln!("GM from LS, CostScale::Initial: error {err:?}; {rep:?}");
    assert!(err.0 < 1.0 && err.1 < 0.1, "GM error {err:?} ({rep:?})");
    assert!(rep.best_iteration > 0);
    check_lowest_cost(&ws, &rep, &model, &x, rep.initial_sigma);
}

/// The lowest-cost rule, checked on the history: the report's cost is the minimum over the
/// iterates, its index is the first minimiser, and `x` is that iterate (its cost recomputed
/// from `x` at `cost_sigma` agrees to rounding).
fn check_lowest_cost(
    ws: &IrlsWorkspace,
    rep: &IrlsReport,
    model: &impl LinearModel,
    x: &[f64],
    cost_sigma: f64,
) {
    let h = ws.history();
    assert_eq!(h.len(), rep.iterations + 1);
    let costs: Vec<f64> = h.iter().map(|r| r.cost.unwrap()).collect();
    let min = costs.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(rep.cost, Some(min));
    assert_eq!(
        rep.best_iteration,
        costs.iter().position(|&c| c == min).unwrap()
    );
    assert_eq!(h[rep.best_iteration].sigma, rep.sigma);
    let again = cost_at(&GemanMcClure::DEFAULT, model, x, cost_sigma);
    assert!((again - min).abs() <= 1e-12 * min, "{again} vs {min}");
    assert_eq!(h[0].sigma, rep.initial_sigma);
}

/// A deliberately inconsistent loss: the cost is least squares, but the IRLS weights are
/// Cauchy-like, so the iterates leave the cost's minimiser.
struct Inconsistent;
impl Loss for Inconsistent {
    fn rho(&self, t: f64) -> f64 {
        0.5 * t * t
    }
    fn psi(&self, t: f64) -> f64 {
        t
    }
    fn weight(&self, t: f64) -> f64 {
        1.0 / (1.0 + t * t)
    }
    fn name(&self) -> &'static str {
        "inconsistent"
    }
}

#[test]
fn lowest_cost_iterate_is_returned_even_when_it_is_x0() {
    // With a fixed scale, the cost sum rho(r / s) = |r|^2 / (2 s^2) is minimised exactly by
    // the least-squares line, which we pass as x0. Every IRLS iterate minimises a differently
    // weighted problem, so its cost is higher (strictly, since the outliers get smaller weights
    // and the solution moves); the solver must return x0 itself, bit for bit.
    let (samples, _) = line_with_outliers(3);
    let model = SampleSlice::new(&samples);
    let x0 = least_squares(&samples);
    let irls = Irls::new(Inconsistent, FixedScale::new(1.0).unwrap()).with_history(true);
    let mut x = x0;
    let mut ws = IrlsWorkspace::new();
    let rep = irls.solve(&model, &mut x, &mut ws).unwrap();
    assert_eq!(rep.best_iteration, 0);
    assert_eq!(x, x0);
    let h = ws.history();
    assert!(h.len() >= 2);
    let c0 = h[0].cost.unwrap();
    assert!(h[1..].iter().all(|r| r.cost.unwrap() > c0), "{h:?}");
    assert_eq!(rep.cost, Some(c0));
}

#[test]
fn zero_scale_at_x0_returns_x0() {
    // Exact data and an exact x0: every residual is 0 (1 + 2t is exact in binary for these t),
    // so MAD = 0.
    let samples: Vec<Obs> = (0..20)
        .map(|k| obs(k as f64 * 0.5, 1.0 + k as f64))
        .collect();
    let model = SampleSlice::new(&samples);
    let mut ws = IrlsWorkspace::new();
    let mut x = [1.0, 2.0];
    let rep = Irls::<GemanMcClure, Mad>::default()
        .with_final_weights(true)
        .solve(&model, &mut x, &mut ws)
        .unwrap();
    assert_eq!(rep.termination, Termination::ZeroScale);
    assert_eq!(
        (rep.iterations, rep.best_iteration, rep.sigma, rep.cost),
        (0, 0, 0.0, None)
    );
    assert_eq!(x, [1.0, 2.0]);
    // Zero-scale weights: t = 0 for r = 0, so every weight is w(0) = 2 (Geman-McClure).
    assert!(ws.final_weights().iter().all(|&w| w == 2.0));

    // A user-built FixedScale(0) is reported the same way.
    let (noisy, _) = line_with_outliers(1);
    let mut x = [0.0, 0.0];
    let rep = Irls::new(GemanMcClure::DEFAULT, FixedScale(0.0))
        .solve(&SampleSlice::new(&noisy), &mut x, &mut ws)
        .unwrap();
    assert_eq!(rep.termination, Termination::ZeroScale);
    assert_eq!(x, [0.0, 0.0]);
}

/// Location model: x is a single number, residual |y_i - x|.
struct Location(Vec<f64>);
impl LinearModel for Location {
    fn parameters(&self) -> usize {
        1
    }
    fn samples(&self) -> usize {
        self.0.len()
    }
    fn residual(&self, i: usize, x: &[f64]) -> f64 {
        (self.0[i] - x[0]).abs()
    }
    fn accumulate(&self, i: usize, weight: f64, ne: &mut NormalEquations) {
        ne.add_row(weight, &[1.0], self.0[i]);
    }
}

#[test]
fn zero_scale_reached_by_iterating_returns_that_iterate() {
    // Six samples at 0, four at 100, x0 = 1, Geman-McClure, MAD without floor. Each step gives
    // x' = 400 w_out / (6 w_in + 4 w_out) with w_out = 2 / (1 + (99/sigma)^2)^2 ~ 2 sigma^4 /
    // 99^4 and sigma = 1.4826 x (the median residual is the inliers' |x|): x shrinks like x^4
    // (1 -> ~1e-6 -> ~1e-23 -> ~1e-90 -> underflow to exactly 0). At x = 0 the inliers' residuals
    // are exactly 0, MAD = 0: ZeroScale, and that iterate (the exact fit of the majority) is
    // returned. The convergence test cannot fire first: |x_k - x_{k-1}| ~ |x_{k-1}|.
    let model = Location(vec![
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 100.0, 100.0, 100.0, 100.0,
    ]);
    let mut ws = IrlsWorkspace::new();
    let mut x = [1.0];
    let rep = Irls::<GemanMcClure, Mad>::default()
        .with_floor_at_initial(false)
        .with_final_weights(true)
        .with_history(true)
        .solve(&model, &mut x, &mut ws)
        .unwrap();
    assert_eq!(rep.termination, Termination::ZeroScale, "{rep:?}");
    assert_eq!(x, [0.0]);
    assert!(rep.iterations >= 2 && rep.iterations < 10, "{rep:?}");
    assert_eq!(rep.best_iteration, rep.iterations);
    assert_eq!((rep.sigma, rep.cost), (0.0, None));
    assert_eq!(ws.history().last().unwrap().cost, None);
    // Weights at zero scale: w(0) = 2 for exact samples, w(inf) = 0 for the others.
    assert_eq!(
        ws.final_weights(),
        &[2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 0.0, 0.0, 0.0, 0.0]
    );
    assert_eq!(ws.weight_share_above(0.5), Some(0.6));
}

#[test]
fn degenerate_systems_are_reported_and_x0_kept() {
    let mut ws = IrlsWorkspace::new();
    // Every sample at the same t: the columns (1, t) are parallel, rank 1.
    let same: Vec<Obs> = (0..10).map(|k| obs(3.0, k as f64)).collect();
    let mut x = [0.5, 0.5];
    let rep = Irls::<GemanMcClure, Mad>::default()
        .solve(&SampleSlice::new(&same), &mut x, &mut ws)
        .unwrap();
    assert_eq!(rep.termination, Termination::DegenerateSystem);
    assert_eq!((rep.iterations, rep.best_iteration), (0, 0));
    assert_eq!(x, [0.5, 0.5]);
    // Every prior weight 0: nothing to fit.
    let (mut zero, _) = line_with_outliers(5);
    zero.iter_mut().for_each(|s| s.prior = 0.0);
    let mut x = [0.5, 0.5];
    let rep = Irls::<GemanMcClure, Mad>::default()
        .solve(&SampleSlice::new(&zero), &mut x, &mut ws)
        .unwrap();
    assert_eq!(rep.termination, Termination::DegenerateSystem);
    assert_eq!(rep.cost, Some(0.0));
    assert_eq!(x, [0.5, 0.5]);
}

#[test]
fn leverage_cut_zeroes_candidates_beyond_the_multiple_only() {
    // Least-squares loss (weight 1) with a fixed scale 1, so any zero weight comes from the
    // cut at 2. The cost sum r^2 / 2 is minimised by the least-squares line x0, so x0 is the
    // returned iterate. There the inliers' residuals are ~10.5 (the outliers pull the line up)
    // and the outliers' ~ U(20, 50) - 10.5 >= 9: all exceed 2. So: every candidate (the
    // outliers with even index, k % 10 in {0, 2}: 40 of 200) gets weight 0, every other sample 1, however large its residual.
    let (mut samples, mask) = line_with_outliers(11);
    for (k, s) in samples.iter_mut().enumerate() {
        s.candidate = mask[k] && k % 2 == 0;
    }
    let model = SampleSlice::new(&samples);
    let x0 = least_squares(&samples);
    let mut x = x0;
    let mut ws = IrlsWorkspace::new();
    let rep = Irls::new(LeastSquares, FixedScale::new(1.0).unwrap())
        .with_final_weights(true)
        .solve(&model, &mut x, &mut ws)
        .unwrap();
    assert_eq!((rep.best_iteration, x), (0, x0));
    let w = ws.final_weights();
    assert_eq!(w.len(), samples.len());
    for (k, s) in samples.iter().enumerate() {
        assert!(model.residual(k, &x) > 2.0, "sample {k}");
        assert_eq!(w[k], if s.candidate { 0.0 } else { 1.0 }, "sample {k}");
    }
    assert_eq!(ws.weight_share_above(0.5), Some(1.0 - 40.0 / 200.0));
    // Without the cut, least squares keeps every weight at 1.
    let mut x = least_squares(&samples);
    Irls::new(LeastSquares, Mad::DEFAULT)
        .with_leverage(None)
        .unwrap()
        .with_final_weights(true)
        .solve(&model, &mut x, &mut ws)
        .unwrap();
    assert!(ws.final_weights().iter().all(|&w| w == 1.0));
}

#[test]
fn iteration_cap_backends_and_convergence_variants() {
    let (samples, _) = line_with_outliers(8);
    let model = SampleSlice::new(&samples);
    let x0 = least_squares(&samples);
    let mut ws = IrlsWorkspace::new();
    let base = Irls::<Tukey, Mad>::default().with_floor_at_initial(false);

    let mut x = x0;
    let rep = base
        .clone()
        .with_max_iter(0)
        .solve(&model, &mut x, &mut ws)
        .unwrap();
    assert_eq!(
        (rep.termination, rep.iterations, rep.best_iteration),
        (Termination::MaxIterations, 0, 0)
    );
    assert_eq!(x, x0);

    let mut x = x0;
    let rep = base
        .clone()
        .with_max_iter(1)
        .solve(&model, &mut x, &mut ws)
        .unwrap();
    assert_eq!(
        (rep.termination, rep.iterations),
        (Termination::MaxIterations, 1)
    );

    // faer and the fixed-size path run the same algorithm: same iterations, same answer to
    // rounding (the solves differ only in operation order: ~1e-15 relative per step, and IRLS
    // is a contraction near its fixed point, so 1e-10 is safe).
    let mut xa = x0;
    let ra = base
        .clone()
        .with_backend(Backend::Faer)
        .solve(&model, &mut xa, &mut ws)
        .unwrap();
    let mut xb = x0;
    let rb = base
        .clone()
        .with_backend(Backend::Fixed)
        .solve(&model, &mut xb, &mut ws)
        .unwrap();
    assert_eq!(ra.termination, Termination::Converged);
    assert_eq!(ra.iterations, rb.iterations);
    for j in 0..2 {
        assert!(
            (xa[j] - xb[j]).abs() <= 1e-10 * xa[j].abs(),
            "{xa:?} {xb:?}"
        );
    }
    // The literal "change of the norm" test stops no later than the step-norm test (it is
    // implied by it).
    let mut xc = x0;
    let rc = base
        .clone()
        .with_convergence(Convergence::NormChange)
        .solve(&model, &mut xc, &mut ws)
        .unwrap();
    assert!(rc.iterations <= ra.iterations);
    // Tolerance 0 never converges on a contraction that keeps moving by rounding... unless the
    // iterates repeat exactly; either way it stops by the cap or by exact repetition.
    let rep = base
        .clone()
        .with_tol(0.0)
        .unwrap()
        .with_max_iter(30)
        .solve(&model, &mut xc, &mut ws)
        .unwrap();
    assert!(matches!(
        rep.termination,
        Termination::Converged | Termination::MaxIterations
    ));
}

/// A model whose residuals turn NaN once x[0] leaves [-1, 1].
struct Fragile;
impl LinearModel for Fragile {
    fn parameters(&self) -> usize {
        1
    }
    fn samples(&self) -> usize {
        3
    }
    fn residual(&self, i: usize, x: &[f64]) -> f64 {
        if x[0].abs() > 1.0 {
            f64::NAN
        } else {
            (x[0] - [5.0, 6.0, 7.0][i]).abs()
        }
    }
    fn accumulate(&self, i: usize, weight: f64, ne: &mut NormalEquations) {
        ne.add_row(weight, &[1.0], [5.0, 6.0, 7.0][i]);
    }
}

#[test]
fn non_finite_iterates_and_bad_input() {
    let mut ws = IrlsWorkspace::new();
    let irls = Irls::new(LeastSquares, Mad::DEFAULT);
    let mut x = [0.0];
    let rep = irls.solve(&Fragile, &mut x, &mut ws).unwrap();
    assert_eq!(rep.termination, Termination::NonFinite);
    assert_eq!((x, rep.best_iteration), ([0.0], 0));

    let (samples, _) = line_with_outliers(2);
    let model = SampleSlice::new(&samples);
    assert!(
        irls.solve(&model, &mut [0.0; 3], &mut ws).is_err(),
        "wrong length"
    );
    assert!(
        irls.solve(&model, &mut [f64::NAN, 0.0], &mut ws).is_err(),
        "non-finite x0"
    );
    assert!(
        irls.solve(&Fragile, &mut [2.0], &mut ws).is_err(),
        "non-finite residual at x0"
    );
    let mut bad = samples.clone();
    bad[3].prior = -1.0;
    assert!(
        irls.solve(&SampleSlice::new(&bad), &mut [0.0; 2], &mut ws)
            .is_err(),
        "negative prior"
    );
    assert!(irls.clone().with_tol(-1.0).is_err());
    assert!(irls.clone().with_tol(f64::NAN).is_err());
    assert!(irls
        .clone()
        .with_leverage(Some(LeverageCut { multiple: 0.0 }))
        .is_err());
    assert!(LeverageCut::new(2.0).is_ok());
}

#[test]
fn separate_prior_slice_and_plain_least_squares() {
    // Priors from a separate slice act exactly as priors stored in the samples.
    let (mut samples, _) = line_with_outliers(21);
    let priors: Vec<f64> = (0..samples.len()).map(|k| 0.5 + (k % 3) as f64).collect();
    let from_slice = SampleSlice::new(&samples).with_priors(&priors).unwrap();
    let mut ws = IrlsWorkspace::new();
    let irls = Irls::<GemanMcClure, Mad>::default();
    let mut xa = [0.9, 2.1];
    let ra = irls.solve(&from_slice, &mut xa, &mut ws).unwrap();
    for (s, &p) in samples.iter_mut().zip(&priors) {
        s.prior = p;
    }
    let mut xb = [0.9, 2.1];
    let rb = irls
        .solve(&SampleSlice::new(&samples), &mut xb, &mut ws)
        .unwrap();
    assert_eq!((xa, ra), (xb, rb));
    assert!(SampleSlice::new(&samples)
        .with_priors(&priors[1..])
        .is_err());
    // The plain weighted fit equals the normal equations built by hand (same operations in the
    // same order, so bit for bit).
    let mut x = [0.0; 2];
    ws.least_squares(&SampleSlice::new(&samples), &mut x)
        .unwrap();
    let mut ne = NormalEquations::new(2);
    for s in &samples {
        ne.add_row(s.prior, &[1.0, s.t], s.y);
    }
    let mut y = [0.0; 2];
    curvest::robust::LinearSolver::default()
        .solve(&ne, &mut y)
        .unwrap();
    assert_eq!(x, y);
}

/// Anderson acceleration (depth 3) against the thesis's plain iteration on the line with 30%
/// gross outliers, from the clean-core start of the first test. Both must end `Converged`, the
/// accelerated run in fewer weighted solves, and at the same fixed point:
/// * each run stops when a plain step `|G(x_k) - x_k|` is at most `tol |x_k|` (tol = 1e-10)
///   and returns the lowest-cost of its iterates, here `x_k` or `G(x_k)` (a cost tie keeps
///   the earlier). Near an attracting fixed point `x*` with rate `q < 1`,
///   `|x_k - x*| <= |G(x_k) - x_k| / (1 - q)`; for any rate `q <= 1 - 1e-3` both candidates are
///   within `1e-7 |x|` of `x*`, so the two results are within `2e-7 |x|` of each other;
/// * the returned `x` is itself a fixed point to the tolerance: one more plain step `G(x)`
///   (computed here independently: least squares with the priors `w(r_i(x) / sigma)`, sigma
///   the reported scale) moves it by at most `tol |x_k|` (from `x_k`) or `q tol |x_k|` (from
///   `G(x_k)`), under `2 tol |x|` either way.
#[test]
fn anderson_acceleration_reaches_the_plain_fixed_point_in_fewer_solves() {
    use curvest::robust::Acceleration;
    let (samples, mask) = line_with_outliers(42);
    let model = SampleSlice::new(&samples);
    let x0 = clean_core_start(&samples, &mask);
    let mut ws = IrlsWorkspace::new();
    let plain = Irls::<GemanMcClure, Mad>::default();
    let fast = plain
        .clone()
        .with_acceleration(Acceleration::ANDERSON)
        .unwrap();
    let (mut xp, mut xa) = (x0, x0);
    let rp = plain.solve(&model, &mut xp, &mut ws).unwrap();
    let ra = fast.solve(&model, &mut xa, &mut ws).unwrap();
    eprintln!("plain {xp:?} {rp:?}\nanderson {xa:?} {ra:?}");
    assert_eq!(rp.termination, Termination::Converged);
    assert_eq!(ra.termination, Termination::Converged);
    assert_eq!(
        rp.rejected_extrapolations, 0,
        "plain IRLS never extrapolates"
    );
    assert!(
        ra.iterations < rp.iterations,
        "{} vs {}",
        ra.iterations,
        rp.iterations
    );
    assert!(ra.best_iteration + 1 >= ra.iterations, "{ra:?}");
    let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
    let d = norm(&[xa[0] - xp[0], xa[1] - xp[1]]);
    assert!(d <= 2e-7 * norm(&xp), "|x_a - x_p| = {d:e}");
    // One plain step from the accelerated result.
    let gm = GemanMcClure::default();
    let reweighted: Vec<Obs> = samples
        .iter()
        .map(|s| Obs {
            prior: gm.weight((s.y - xa[0] - xa[1] * s.t) / ra.sigma),
            ..*s
        })
        .collect();
    let mut g = [0.0; 2];
    ws.least_squares(&SampleSlice::new(&reweighted), &mut g)
        .unwrap();
    let step = norm(&[g[0] - xa[0], g[1] - xa[1]]);
    assert!(step <= 2e-10 * norm(&xa), "plain step {step:e} from x_a");
}

/// Invalid Anderson depths are rejected by the builder and by `solve`'s validation.
#[test]
fn anderson_depth_is_validated() {
    use curvest::robust::Acceleration;
    let irls = Irls::<GemanMcClure, Mad>::default();
    assert!(irls
        .clone()
        .with_acceleration(Acceleration::Anderson { depth: 0 })
        .is_err());
    assert!(irls
        .clone()
        .with_acceleration(Acceleration::Anderson { depth: 9 })
        .is_err());
    let mut bad = irls;
    bad.acceleration = Acceleration::Anderson { depth: 0 };
    let pts = [obs(0.0, 1.0), obs(1.0, 2.0), obs(2.0, 3.1)];
    let mut x = [1.0, 1.0];
    assert!(bad
        .solve(&SampleSlice::new(&pts), &mut x, &mut IrlsWorkspace::new())
        .is_err());
}

/// `IrlsWorkspace::weighted_least_squares` solves with the last solve's final weights, which
/// are the weights at the returned iterate: so after a converged solve it performs one more
/// IRLS step from the solution, which moves it by about the last step or less (IRLS
/// contracts), below the relative tolerance 1e-10 times a small factor; asserted at 1e-8
/// relative. A model with another sample count is rejected.
#[test]
fn weighted_least_squares_reproduces_the_irls_fixed_point() {
    let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
    let (samples, mask) = line_with_outliers(7);
    let model = SampleSlice::new(&samples);
    let irls = Irls::<GemanMcClure, Mad>::default().with_final_weights(true);
    let mut ws = IrlsWorkspace::new();
    let mut x = clean_core_start(&samples, &mask);
    let rep = irls.solve(&model, &mut x, &mut ws).unwrap();
    assert_eq!(rep.termination, Termination::Converged);
    // from a start far off: the solve does not depend on it
    let mut y = [100.0, -50.0];
    ws.weighted_least_squares(&model, &mut y).unwrap();
    let d = norm(&[y[0] - x[0], y[1] - x[1]]);
    assert!(d <= 1e-8 * norm(&x), "refit moved {d:e} from {x:?}");
    // the outliers carry (almost) no weight in it: the refit is not least squares
    let ls = least_squares(&samples);
    assert!(norm(&[ls[0] - y[0], ls[1] - y[1]]) > 5.0);
    let fewer = SampleSlice::new(&samples[..10]);
    let mut z = [0.0, 0.0];
    assert!(ws.weighted_least_squares(&fewer, &mut z).is_err());
    assert_eq!(z, [0.0, 0.0]);
}
