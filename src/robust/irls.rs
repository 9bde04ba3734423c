//! Iteratively reweighted least squares (IRLS) for M-estimation of any [`LinearModel`]
//! (thesis §5.2-5.3.1; DESIGN.md §4).
//!
//! # The algorithm
//! Given an initial estimate `x_0` (iterate 0; for the curvature fit, the one-ring fit), with
//! `r_i(x)` the residual of sample `i`, `p_i` its prior weight, `rho` and `w` the loss and its
//! IRLS weight, `S` the scale estimator:
//!
//! 1. `sigma_0 = S(r(x_0))` (`Irls::initial_iterate`, after the input checks of
//!    `Irls::prepare`). When [`Irls::floor_at_initial`] is on (the default, thesis §5.2),
//!    `sigma_0` is a floor for every later scale.
//! 2. For iterate `k = 0, 1, ...` with residuals `r_i = r_i(x_k)` and scale `sigma_k`
//!    (`sigma_k = max(S(r(x_k)), sigma_0)` for `k >= 1`; `Irls::evaluate_at`):
//!    * its cost (`Irls::cost_and_weights`) is `C_k = sum_i p_i rho(r_i / sigma_k)` over
//!      **all** samples (leverage-cut ones included; [`CostScale::Initial`] uses `sigma_0`
//!      instead of `sigma_k`), and the iterate with the lowest cost so far is kept (ties keep
//!      the earlier one, so `x_0` is returned if no IRLS iterate beats it; `Irls::score`);
//!    * for `k >= 1`, convergence is tested (below; `converged`, in `Irls::accelerate`); on
//!      convergence, stop;
//!    * if `k` equals [`Irls::max_iter`], stop;
//!    * the weights (computed with the cost, in the same pass) are
//!      `W_i = p_i w(r_i / sigma_k)`, except that with a [`LeverageCut`] a sample for which
//!      [`LinearModel::leverage_candidate`] holds and `r_i > multiple * sigma_k` gets `W_i = 0`
//!      for this step;
//!    * `x_{k+1}` solves the weighted normal equations `sum_i W_i A_i^T A_i x = sum_i W_i
//!      A_i^T b_i` ([`LinearSolver`]; `Irls::plain_step`).
//! 3. The lowest-cost iterate is written back into `x` (`Irls::finish`).
//!
//! With [`Irls::acceleration`] set to [`Acceleration::Anderson`], step 2's next iterate is an
//! extrapolation from the last plain steps instead of `x_{k+1}` itself (`Irls::accelerate`),
//! kept only while the plain steps do not grow (`Irls::reject_extrapolation`); convergence is
//! still tested on the plain step from the current iterate, and the iterate after a converged
//! test is that plain step. Only `x_0` and the
//! result (that plain step, or the last iterate of a run that did not converge) compete for
//! the lowest cost, not the intermediate extrapolated points (see
//! [`crate::robust::acceleration`] for why). The default is the plain iteration above.
//!
//! The thesis's step list (§5.3.1) recomputes sigma after computing the weights, so its weights
//! lag the residuals by one scale update; here each iterate's weights, cost and scale come from
//! the same residuals, as DESIGN.md §4 states for the cost ("with that iterate's sigma").
//!
//! **The cost.** `sum_i p_i rho(r_i / sigma)` is non-increasing in sigma for every loss (rho
//! is non-decreasing in `|t|`), so with each iterate costed at its own scale
//! ([`CostScale::Iterate`], DESIGN.md §4) an iterate with a larger sigma is favoured. With the
//! `sigma_0` floor and a good initial estimate (the thesis's setting) the MAD of later iterates
//! usually falls below `sigma_0`, every `sigma_k` equals `sigma_0`, and the comparison is fair.
//! Without the floor, or from a poor initial estimate whose MAD is large, the rule can return
//! `x_0` although IRLS found a far better fit (`tests/robust_irls.rs` shows such a case);
//! [`CostScale::Initial`] compares all iterates at `sigma_0` and avoids this.
//!
//! **Convergence** (thesis §5.3: "the relative difference of the Frobenius norm of x"): the
//! parameters are a vector, whose Frobenius norm is its Euclidean norm `|x|`. With
//! [`Convergence::StepNorm`] (the default) the test is `|x_k - x_{k-1}| <= tol |x_{k-1}|`; with
//! [`Convergence::NormChange`] (the literal reading) `| |x_k| - |x_{k-1}| | <= tol |x_{k-1}|`.
//! The first implies the second (triangle inequality); the second alone can stop on an iterate
//! that merely rotates (a turning principal direction keeps the norm). For `x_{k-1} = 0` both
//! hold only when `x_k = 0` too.
//!
//! # Terminations
//! [`Termination`] says why the loop stopped; every termination still returns the lowest-cost
//! iterate found so far (at worst `x_0`):
//! * `Converged`, `MaxIterations`: the normal ends;
//! * `DegenerateSystem`: a weighted system was singular (for instance every weight zero, or too
//!   few samples with non-zero weight to fix `p` parameters);
//! * `ZeroScale`: a scale of exactly 0 (see [`crate::robust::scale`]): the iterate that produced
//!   it fits at least half the samples exactly (for MAD), and it is returned, with `cost = None`;
//! * `NonFinite`: an iterate's residuals, scale or cost were not finite.
//!
//! Bad input (wrong length of `x`, a non-finite `x_0` or residual at `x_0`, a negative or
//! non-finite prior weight, an invalid option) is an [`Error::InvalidParameter`].

use super::acceleration::{Acceleration, AndersonState};
use super::defaults;
use super::linalg::{Backend, LinearSolver, NormalEquations, Singular, SolveMethod};
use super::loss::{GemanMcClure, Loss};
use super::model::LinearModel;
use super::scale::{square_threshold, Mad, ScaleEstimator};
use crate::error::{Error, Result};
use crate::simd::{Kernel, Simd};

/// The leverage cut (thesis §5.2): a sample for which [`LinearModel::leverage_candidate`] holds
/// and whose residual exceeds `multiple * sigma` gets weight 0 for that iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeverageCut {
    /// The multiple of sigma (finite, positive).
    pub multiple: f64,
}

impl LeverageCut {
    /// `multiple = 2.0` (thesis §5.2; [`defaults::LEVERAGE_MULTIPLE`]).
    pub const DEFAULT: Self = Self {
        multiple: defaults::LEVERAGE_MULTIPLE,
    };

    /// A cut at `multiple * sigma` (finite, positive), else [`Error::InvalidParameter`].
    pub fn new(multiple: f64) -> Result<Self> {
        let c = Self { multiple };
        c.validate()?;
        Ok(c)
    }

    fn validate(&self) -> Result<()> {
        if self.multiple.is_finite() && self.multiple > 0.0 {
            Ok(())
        } else {
            Err(Error::InvalidParameter {
                name: "leverage multiple",
                reason: format!("must be finite and positive, got {}", self.multiple),
            })
        }
    }
}

impl Default for LeverageCut {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Which scale the cost of an iterate is computed with (see the module docs, "The cost").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CostScale {
    /// `C_k = sum_i p_i rho(r_i / sigma_k)`, each iterate with its own scale (DESIGN.md §4).
    #[default]
    Iterate,
    /// `C_k = sum_i p_i rho(r_i / sigma_0)`: every iterate at the initial scale, a common
    /// yardstick.
    Initial,
}

/// The convergence test (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Convergence {
    /// `|x_k - x_{k-1}| <= tol |x_{k-1}|`.
    #[default]
    StepNorm,
    /// `| |x_k| - |x_{k-1}| | <= tol |x_{k-1}|` (the thesis's literal wording).
    NormChange,
}

/// Why IRLS stopped (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Termination {
    /// The relative change of the parameters fell to the tolerance.
    Converged,
    /// The iteration cap was reached.
    MaxIterations,
    /// A weighted system was singular or too ill-conditioned.
    DegenerateSystem,
    /// The scale estimate was exactly 0.
    ZeroScale,
    /// An iterate's residuals, scale or cost were not finite.
    NonFinite,
}

impl Termination {
    /// A short name for reports and CSV columns (`"converged"`, `"max-iterations"`,
    /// `"degenerate-system"`, `"zero-scale"`, `"non-finite"`).
    pub fn as_str(&self) -> &'static str {
        match self {
            Termination::Converged => "converged",
            Termination::MaxIterations => "max-iterations",
            Termination::DegenerateSystem => "degenerate-system",
            Termination::ZeroScale => "zero-scale",
            Termination::NonFinite => "non-finite",
        }
    }
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One iterate's scale and cost, recorded when [`Irls::record_history`] is on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterateRecord {
    /// The iterate's scale `sigma_k`.
    pub sigma: f64,
    /// Its cost `C_k` (at the scale [`Irls::cost_scale`] says); `None` when `sigma_k = 0`.
    pub cost: Option<f64>,
}

/// The outcome of [`Irls::solve`]; the estimate itself is written into the caller's `x`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IrlsReport {
    /// Why the loop stopped.
    pub termination: Termination,
    /// The number of weighted solves that succeeded (0: only `x_0` was evaluated).
    pub iterations: usize,
    /// The index of the returned (lowest-cost) iterate; 0 means `x_0`.
    pub best_iteration: usize,
    /// The scale of the returned iterate (finite, `>= 0`).
    pub sigma: f64,
    /// The scale at `x_0`, `sigma_0` (the floor when [`Irls::floor_at_initial`] is on).
    pub initial_sigma: f64,
    /// The cost of the returned iterate; `None` when its scale is 0.
    pub cost: Option<f64>,
    /// How many solves used the pivoted-LU fallback.
    pub fallback_solves: usize,
    /// How many accelerated steps the safeguard rejected (always 0 without
    /// [`Irls::acceleration`]).
    pub rejected_extrapolations: usize,
}

/// Reusable scratch for [`Irls::solve`], one per thread: after the first few calls (once its
/// buffers have grown to the largest problem), a solve allocates nothing. It also holds the
/// optional outputs of the last solve ([`IrlsWorkspace::history`],
/// [`IrlsWorkspace::final_weights`]).
#[derive(Clone, Debug, Default)]
pub struct IrlsWorkspace {
    /// Squared residuals of the current iterate ([`LinearModel::squared_residuals_into`]).
    r2: Vec<f64>,
    /// Their square roots, when a scale estimator needs them.
    roots: Vec<f64>,
    prior: Vec<f64>,
    candidate: Vec<bool>,
    scratch: Vec<f64>,
    x_prev: Vec<f64>,
    x_new: Vec<f64>,
    x_best: Vec<f64>,
    /// The accelerated candidate iterate.
    x_acc: Vec<f64>,
    x_back: Vec<f64>,
    anderson: AndersonState,
    ne: NormalEquations,
    solver: LinearSolver,
    history: Vec<IterateRecord>,
    weights: Vec<f64>,
    /// The weights of the next weighted solve, from the current iterate's residuals.
    step_weights: Vec<f64>,
    /// `p_i rho(r_i / sigma)` of the current iterate (0 where `p_i = 0`).
    cost_terms: Vec<f64>,
}

impl IrlsWorkspace {
    /// An empty workspace.
    pub fn new() -> Self {
        Self::default()
    }

    /// Scale and cost of every iterate of the last solve (index = iterate, 0 = `x_0`), when
    /// [`Irls::record_history`] was on; empty otherwise.
    pub fn history(&self) -> &[IterateRecord] {
        &self.history
    }

    /// The final weight of every sample of the last solve, when [`Irls::record_weights`] was
    /// on (empty otherwise): `p_i w(r_i / sigma)` at the returned iterate with its scale, with
    /// the leverage cut applied, computed exactly as the weights of an IRLS step
    /// ([`Loss::rho_weight_from_squares`]; for a zero scale, `t = 0` for `r_i = 0` and `t = inf`
    /// otherwise).
    pub fn final_weights(&self) -> &[f64] {
        &self.weights
    }

    /// The weighted least-squares fit with the model's prior weights only (no loss, no
    /// scale): `x` solves `sum_i p_i A_i^T A_i x = sum_i p_i A_i^T b_i`, with the solver and
    /// normal equations of this workspace (no allocation once warmed up). For an initial
    /// estimate such as the one-ring fit. On `Err`, `x` is unchanged. Panics if `x.len()` is
    /// not `model.parameters()`.
    ///
    /// ```
    /// use curvest::robust::{IrlsWorkspace, LinearSample, SampleSlice};
    /// struct P(f64, f64);
    /// impl LinearSample<2, 1> for P {
    ///     fn rows(&self) -> ([[f64; 2]; 1], [f64; 1]) { ([[1.0, self.0]], [self.1]) }
    /// }
    /// let pts = [P(0.0, 1.0), P(1.0, 3.0), P(2.0, 5.0)];
    /// let mut x = [0.0; 2];
    /// IrlsWorkspace::new().least_squares(&SampleSlice::new(&pts), &mut x).unwrap();
    /// assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 2.0).abs() < 1e-12);
    /// ```
    pub fn least_squares<M: LinearModel + ?Sized>(
        &mut self,
        model: &M,
        x: &mut [f64],
    ) -> std::result::Result<SolveMethod, Singular> {
        self.ne.reset(model.parameters());
        for i in 0..model.samples() {
            let w = model.prior_weight(i);
            if !(w.is_finite() && w >= 0.0) {
                return Err(Singular);
            }
            if w > 0.0 {
                model.accumulate(i, w, &mut self.ne);
            }
        }
        self.solver.solve(&self.ne, x)
    }

    /// The weighted least-squares fit of `model` with the last fit's final weights
    /// ([`IrlsWorkspace::final_weights`]: prior x loss weight, 0 for cut samples): `x` solves
    /// `sum_i w_i A_i^T A_i x = sum_i w_i A_i^T b_i`. For a one-step refit of a larger model on
    /// the samples of a robust fit, with that fit's classification of inliers and outliers
    /// (the weights are kept, not recomputed). `model` must have the fit's samples in the same
    /// order; `Err` when the counts differ or the system is singular (`x` then unchanged).
    pub fn weighted_least_squares<M: LinearModel + ?Sized>(
        &mut self,
        model: &M,
        x: &mut [f64],
    ) -> std::result::Result<SolveMethod, Singular> {
        solve_weighted(&mut self.ne, &mut self.solver, model, &self.weights, x)
    }

    /// [`IrlsWorkspace::weighted_least_squares`] with the weights `weights` (one per sample)
    /// instead of the last fit's.
    pub fn least_squares_with<M: LinearModel + ?Sized>(
        &mut self,
        model: &M,
        weights: &[f64],
        x: &mut [f64],
    ) -> std::result::Result<SolveMethod, Singular> {
        solve_weighted(&mut self.ne, &mut self.solver, model, weights, x)
    }

    /// The normal equations the last [`IrlsWorkspace::least_squares`] or
    /// [`IrlsWorkspace::weighted_least_squares`] call assembled (after an IRLS solve: those of
    /// its last weighted step).
    pub fn normal_equations(&self) -> &NormalEquations {
        &self.ne
    }

    /// The share (in `[0, 1]`) of samples whose final weight exceeds `fraction` times the
    /// largest final weight; `None` without recorded weights or when every weight is 0.
    pub fn weight_share_above(&self, fraction: f64) -> Option<f64> {
        let max = self.weights.iter().copied().fold(0.0f64, f64::max);
        if self.weights.is_empty() || max <= 0.0 {
            return None;
        }
        let above = self.weights.iter().filter(|&&w| w > fraction * max).count();
        Some(above as f64 / self.weights.len() as f64)
    }
}

/// `x` solves `sum_i w_i A_i^T A_i x = sum_i w_i A_i^T b_i`, assembled in `ne` with the model's
/// batched pass ([`LinearModel::accumulate_weighted`]); `Err` when `weights` has another
/// length than the model's samples or the system is singular (`x` then unchanged).
fn solve_weighted<M: LinearModel + ?Sized>(
    ne: &mut NormalEquations,
    solver: &mut LinearSolver,
    model: &M,
    weights: &[f64],
    x: &mut [f64],
) -> std::result::Result<SolveMethod, Singular> {
    if weights.len() != model.samples() {
        return Err(Singular);
    }
    ne.reset(model.parameters());
    model.accumulate_weighted(weights, ne);
    solver.solve(ne, x)
}

/// IRLS M-estimation of a [`LinearModel`] (see the module docs for the algorithm).
///
/// Configuration is a plain struct with public fields and thesis defaults (`Default`:
/// Geman-McClure, MAD, 50 iterations, tolerance 1e-10, the `sigma_0` floor, the 2-sigma leverage
/// cut); the builder setters validate. Swapping the loss is one line: `.with_loss(..)`
/// changes the loss's type and keeps every other option. (Struct-update syntax
/// `Irls { loss: Huber::DEFAULT, ..Default::default() }` works too when the type is named,
/// `Irls<Huber>`, since Rust does not infer a default type parameter.)
///
/// ```
/// use curvest::robust::{GemanMcClure, Huber, Irls, IrlsWorkspace, LinearSample, Mad, SampleSlice};
///
/// struct P { t: f64, y: f64 }
/// impl LinearSample<2, 1> for P {
///     fn rows(&self) -> ([[f64; 2]; 1], [f64; 1]) { ([[1.0, self.t]], [self.y]) }
/// }
/// // y = 1 + 2 t plus small deterministic noise (|noise| <= 0.005); every fifth y is off by +40.
/// let pts: Vec<P> = (0..50)
///     .map(|k| {
///         let t = k as f64 / 5.0;
///         let noise = 0.01 * ((k * 7919) % 13) as f64 / 13.0 - 0.005;
///         P { t, y: 1.0 + 2.0 * t + noise + if k % 5 == 0 { 40.0 } else { 0.0 } }
///     })
///     .collect();
/// let model = SampleSlice::new(&pts);
/// let mut ws = IrlsWorkspace::new();
/// let x0 = [1.2, 1.9]; // a rough initial estimate (iterate 0)
///
/// let gm = Irls::<GemanMcClure, Mad>::default();
/// let mut x = x0;
/// let report = gm.solve(&model, &mut x, &mut ws)?;
/// assert!((x[0] - 1.0).abs() < 0.02 && (x[1] - 2.0).abs() < 0.005, "{x:?} {report:?}");
///
/// // The swap, in one line (equivalently `Irls::<Huber>::default()`, or
/// // `let huber: Irls<Huber> = Irls { loss: Huber::DEFAULT, ..Default::default() };`):
/// let huber = gm.clone().with_loss(Huber::DEFAULT);
/// let mut x = x0;
/// huber.solve(&model, &mut x, &mut ws)?;
/// // Huber's bounded but non-redescending psi lets the outliers pull the intercept up a little.
/// assert!((x[0] - 1.0).abs() < 0.5, "{x:?}");
/// # Ok::<(), curvest::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Irls<L = GemanMcClure, S = Mad> {
    /// The loss rho.
    pub loss: L,
    /// The scale estimator.
    pub scale: S,
    /// The cap on weighted solves (thesis: 50). 0 evaluates `x_0` only.
    pub max_iter: usize,
    /// The convergence tolerance (thesis: 1e-10; finite, `>= 0`).
    pub tol: f64,
    /// The convergence test.
    pub convergence: Convergence,
    /// The scale the cost is computed with (default [`CostScale::Iterate`], DESIGN.md §4).
    pub cost_scale: CostScale,
    /// Never let sigma fall below `sigma_0`, its value at `x_0` (thesis §5.2). Default on.
    pub floor_at_initial: bool,
    /// The leverage cut (default `Some(LeverageCut::DEFAULT)`, 2 sigma; it only acts on samples
    /// the model marks with [`LinearModel::leverage_candidate`]).
    pub leverage: Option<LeverageCut>,
    /// The acceleration of the fixed-point iteration (default [`Acceleration::None`], the
    /// thesis's plain iteration; see [`crate::robust::acceleration`]).
    pub acceleration: Acceleration,
    /// The linear-algebra backend.
    pub backend: Backend,
    /// The pivot threshold of the solves ([`defaults::RCOND_MIN`]).
    pub rcond_min: f64,
    /// Record every iterate's scale and cost ([`IrlsWorkspace::history`]). Default off.
    pub record_history: bool,
    /// Record the final weights ([`IrlsWorkspace::final_weights`]). Default off.
    pub record_weights: bool,
}

impl<L: Loss + Default, S: ScaleEstimator + Default> Default for Irls<L, S> {
    fn default() -> Self {
        Self::new(L::default(), S::default())
    }
}

impl<L: Loss, S: ScaleEstimator> Irls<L, S> {
    /// A solver with `loss` and `scale` and the thesis's defaults for everything else.
    pub fn new(loss: L, scale: S) -> Self {
        Self {
            loss,
            scale,
            max_iter: defaults::MAX_ITER,
            tol: defaults::TOL,
            convergence: Convergence::StepNorm,
            cost_scale: CostScale::Iterate,
            floor_at_initial: true,
            leverage: Some(LeverageCut::DEFAULT),
            acceleration: Acceleration::None,
            backend: Backend::Auto,
            rcond_min: defaults::RCOND_MIN,
            record_history: false,
            record_weights: false,
        }
    }

    /// Replace the loss.
    pub fn with_loss<L2: Loss>(self, loss: L2) -> Irls<L2, S> {
        self.map_strategies(|_, scale| (loss, scale))
    }

    /// Replace the scale estimator.
    pub fn with_scale<S2: ScaleEstimator>(self, scale: S2) -> Irls<L, S2> {
        self.map_strategies(|loss, _| (loss, scale))
    }

    /// Rebuilds the solver with its loss and scale mapped by `f`, every option kept: the one
    /// place the typed setters above go through.
    fn map_strategies<L2, S2>(self, f: impl FnOnce(L, S) -> (L2, S2)) -> Irls<L2, S2> {
        let (loss, scale) = f(self.loss, self.scale);
        Irls {
            loss,
            scale,
            max_iter: self.max_iter,
            tol: self.tol,
            convergence: self.convergence,
            cost_scale: self.cost_scale,
            floor_at_initial: self.floor_at_initial,
            leverage: self.leverage,
            acceleration: self.acceleration,
            backend: self.backend,
            rcond_min: self.rcond_min,
            record_history: self.record_history,
            record_weights: self.record_weights,
        }
    }

    /// Set the iteration cap.
    pub fn with_max_iter(mut self, max_iter: usize) -> Self {
        self.max_iter = max_iter;
        self
    }

    /// Set the tolerance (finite, `>= 0`), else [`Error::InvalidParameter`].
    pub fn with_tol(mut self, tol: f64) -> Result<Self> {
        self.tol = tol;
        self.validate()?;
        Ok(self)
    }

    /// Set the convergence test.
    pub fn with_convergence(mut self, convergence: Convergence) -> Self {
        self.convergence = convergence;
        self
    }

    /// Set the scale the cost is computed with.
    pub fn with_cost_scale(mut self, cost_scale: CostScale) -> Self {
        self.cost_scale = cost_scale;
        self
    }

    /// Turn the `sigma_0` floor on or off.
    pub fn with_floor_at_initial(mut self, on: bool) -> Self {
        self.floor_at_initial = on;
        self
    }

    /// Set (or remove, with `None`) the leverage cut; validates its multiple.
    pub fn with_leverage(mut self, leverage: Option<LeverageCut>) -> Result<Self> {
        self.leverage = leverage;
        self.validate()?;
        Ok(self)
    }

    /// Set the acceleration (validates an Anderson depth).
    pub fn with_acceleration(mut self, acceleration: Acceleration) -> Result<Self> {
        self.acceleration = acceleration;
        self.validate()?;
        Ok(self)
    }

    /// Set the linear-algebra backend.
    pub fn with_backend(mut self, backend: Backend) -> Self {
        self.backend = backend;
        self
    }

    /// Record (or not) the history of scales and costs.
    pub fn with_history(mut self, on: bool) -> Self {
        self.record_history = on;
        self
    }

    /// Record (or not) the final weights.
    pub fn with_final_weights(mut self, on: bool) -> Self {
        self.record_weights = on;
        self
    }

    /// Check the options (called by [`Irls::solve`]).
    pub fn validate(&self) -> Result<()> {
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "tol",
                reason: format!("must be finite and non-negative, got {}", self.tol),
            });
        }
        if !(self.rcond_min.is_finite() && self.rcond_min > 0.0 && self.rcond_min < 1.0) {
            return Err(Error::InvalidParameter {
                name: "rcond_min",
                reason: format!("must be in (0, 1), got {}", self.rcond_min),
            });
        }
        if let Some(l) = &self.leverage {
            l.validate()?;
        }
        self.acceleration.validate()
    }

    /// Run IRLS on `model` from the initial estimate in `x` (length `model.parameters()`),
    /// writing the lowest-cost iterate back into `x`. `ws` is reusable scratch (one per thread).
    ///
    /// The steps of the module docs ("The algorithm"), one function each: the input checks
    /// (`prepare`), iterate 0 and its scale (`initial_iterate`), then per iteration the plain
    /// step (`plain_step`), the next iterate with the convergence test and the acceleration
    /// (`next_iterate`), its scale, cost and weights (`evaluate_at`, `cost_and_weights`) and
    /// the lowest-cost bookkeeping (`score`), and at the end the returned iterate and its
    /// weights (`finish`).
    ///
    /// Errors ([`Error::InvalidParameter`]) on bad input: see the module docs. Every other
    /// outcome is an `Ok` report whose [`IrlsReport::termination`] says how it ended.
    pub fn solve<M: LinearModel + ?Sized>(
        &self,
        model: &M,
        x: &mut [f64],
        ws: &mut IrlsWorkspace,
    ) -> Result<IrlsReport> {
        self.prepare(model, x, ws)?;
        let mut report = IrlsReport {
            termination: Termination::MaxIterations,
            iterations: 0,
            best_iteration: 0,
            sigma: 0.0,
            initial_sigma: 0.0,
            cost: None,
            fallback_solves: 0,
            rejected_extrapolations: 0,
        };
        let Some(mut run) = self.initial_iterate(model, x, &mut report, ws)? else {
            return Ok(report);
        };
        loop {
            if report.iterations >= self.max_iter {
                report.termination = Termination::MaxIterations;
                break;
            }
            let Some(step) = self.plain_step(model, &run, &mut report, ws) else {
                report.termination = Termination::DegenerateSystem;
                break;
            };
            run.weights_of = usize::MAX;
            let next = self.next_iterate(model, step, &mut run, &mut report, ws);
            if !self.score(next, &mut run, &mut report, ws) {
                break;
            }
            std::mem::swap(&mut ws.x_prev, &mut ws.x_new);
            if next.converged {
                report.termination = Termination::Converged;
                break;
            }
        }
        self.finish(model, x, &run, &mut report, ws);
        Ok(report)
    }

    /// The input checks and the workspace's reset: the options, `x_0` (length, finiteness),
    /// the backend, and every sample's prior weight (finite, `>= 0`) and leverage-cut
    /// eligibility into `ws.prior` and `ws.candidate`.
    fn prepare<M: LinearModel + ?Sized>(
        &self,
        model: &M,
        x: &[f64],
        ws: &mut IrlsWorkspace,
    ) -> Result<()> {
        self.validate()?;
        let p = model.parameters();
        let n = model.samples();
        if x.len() != p {
            return Err(Error::InvalidParameter {
                name: "x0",
                reason: format!("has {} entries, the model has {p} parameters", x.len()),
            });
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "x0",
                reason: "the initial estimate is not finite".into(),
            });
        }
        if ws.solver.backend() != self.backend {
            ws.solver = LinearSolver::new(self.backend);
        }
        ws.solver.set_rcond_min(self.rcond_min);
        ws.prior.clear();
        ws.candidate.clear();
        for i in 0..n {
            let w = model.prior_weight(i);
            if !(w.is_finite() && w >= 0.0) {
                return Err(Error::InvalidParameter {
                    name: "prior weight",
                    reason: format!("sample {i} has prior weight {w}; must be finite, >= 0"),
                });
            }
            ws.prior.push(w);
            ws.candidate
                .push(self.leverage.is_some() && model.leverage_candidate(i));
        }
        ws.history.clear();
        if self.record_history {
            // Grow once to the cap, so later solves never reallocate the history.
            ws.history
                .reserve(self.max_iter.saturating_add(1).min(4096));
        }
        ws.weights.clear();
        ws.x_prev.clear();
        ws.x_prev.extend_from_slice(x);
        ws.x_best.clear();
        ws.x_best.extend_from_slice(x);
        ws.x_new.clear();
        ws.x_new.resize(p, 0.0);
        ws.x_acc.clear();
        ws.x_acc.resize(p, 0.0);
        Ok(())
    }

    /// Step 1, iterate 0: its residuals, the scale `sigma_0` (the floor of every later scale
    /// with [`Irls::floor_at_initial`]), its cost and the weights of the first step. `Ok(None)`
    /// where the run ends there (`report` says why: a scale of 0 or a non-finite scale or
    /// cost); `Err` where a residual at `x_0` is not finite.
    fn initial_iterate<M: LinearModel + ?Sized>(
        &self,
        model: &M,
        x: &[f64],
        report: &mut IrlsReport,
        ws: &mut IrlsWorkspace,
    ) -> Result<Option<Run>> {
        if !squared_residuals_into(model, x, &mut ws.r2) {
            return Err(Error::InvalidParameter {
                name: "x0",
                reason: "a residual at the initial estimate is not finite".into(),
            });
        }
        ws.roots.clear();
        ws.roots.extend(ws.r2.iter().map(|v| v.sqrt()));
        let sigma0 = self.scale.scale(&ws.roots, &mut ws.scratch);
        let floor = if self.floor_at_initial { sigma0 } else { 0.0 };
        if !(sigma0.is_finite() && sigma0 >= 0.0) {
            report.termination = Termination::NonFinite;
            return Ok(None);
        }
        report.initial_sigma = sigma0;
        report.sigma = sigma0;
        if sigma0 == 0.0 {
            report.termination = Termination::ZeroScale;
            if self.record_history {
                ws.history.push(IterateRecord {
                    sigma: 0.0,
                    cost: None,
                });
            }
            self.final_weights(0.0, ws);
            return Ok(None);
        }
        let cost0 = self.cost_and_weights(sigma0, sigma0, ws);
        if !cost0.is_finite() {
            report.termination = Termination::NonFinite;
            return Ok(None);
        }
        report.cost = Some(cost0);
        if self.record_history {
            ws.history.push(IterateRecord {
                sigma: sigma0,
                cost: Some(cost0),
            });
        }
        let p = model.parameters();
        ws.anderson.reset(p, self.acceleration.depth());
        ws.x_back.clear();
        ws.x_back.resize(p, 0.0);
        Ok(Some(Run {
            parameters: p,
            sigma0,
            floor,
            best_cost: cost0,
            weights_of: 0,
            pending: None,
            accelerated: self.acceleration.depth() > 0,
            last: None,
            cut_prev: [0; 3],
        }))
    }

    /// Step 2, the plain step `G(x_k)` into `ws.x_new`: the weighted normal equations at the
    /// current iterate, whose weights (at its scale, with the leverage cut) were computed in
    /// the same pass as its cost. Returns the step's length `|G(x_k) - x_k|`; `None` where the
    /// system is singular.
    #[inline]
    fn plain_step<M: LinearModel + ?Sized>(
        &self,
        model: &M,
        run: &Run,
        report: &mut IrlsReport,
        ws: &mut IrlsWorkspace,
    ) -> Option<f64> {
        ws.ne.reset(run.parameters);
        model.accumulate_weighted(&ws.step_weights, &mut ws.ne);
        match ws.solver.solve(&ws.ne, &mut ws.x_new) {
            Err(_) => return None,
            Ok(SolveMethod::PivotedLu) => report.fallback_solves += 1,
            Ok(SolveMethod::Cholesky) => {}
        }
        report.iterations += 1;
        Some(distance(&ws.x_new, &ws.x_prev))
    }

    /// Step 2, the next iterate `x_{k+1}` into `ws.x_new`, evaluated (`evaluate_at`): the
    /// plain step, or with [`Irls::acceleration`] an extrapolation from the last plain steps
    /// (`accelerate`), unless the current iterate is an extrapolation whose plain step is
    /// longer than the one it came from (`reject_extrapolation`).
    #[inline]
    fn next_iterate<M: LinearModel + ?Sized>(
        &self,
        model: &M,
        step: f64,
        run: &mut Run,
        report: &mut IrlsReport,
        ws: &mut IrlsWorkspace,
    ) -> Next {
        match run.pending.take() {
            Some(before) if step.is_nan() || step > before => {
                self.reject_extrapolation(model, run, report, ws)
            }
            _ => self.accelerate(model, step, run, report, ws),
        }
    }

    /// The safeguard of the acceleration: the extrapolated `x_k` has a longer plain step than
    /// the iterate it came from, so the next iterate is the plain step it replaced (kept in
    /// `ws.x_back`) and the extrapolation history restarts.
    fn reject_extrapolation<M: LinearModel + ?Sized>(
        &self,
        model: &M,
        run: &Run,
        report: &mut IrlsReport,
        ws: &mut IrlsWorkspace,
    ) -> Next {
        report.rejected_extrapolations += 1;
        ws.anderson.forget();
        ws.x_new.copy_from_slice(&ws.x_back);
        Next {
            eval: self.evaluate_at(model, Slot::Plain, ws, run.floor, run.sigma0),
            converged: false,
            eligible: !run.accelerated,
        }
    }

    /// The convergence test on the plain step `|G(x_k) - x_k|` (`converged`); after a
    /// converged test the next (and last) iterate is `G(x_k)`, with or without acceleration.
    /// Otherwise, with [`Irls::acceleration`], the Anderson extrapolation
    /// ([`crate::robust::acceleration`]) where it exists and its residuals are finite (the
    /// plain step kept in `ws.x_back` for the safeguard), else the plain step. Plain IRLS:
    /// every iterate competes for the lowest cost; accelerated: only `x_0` and the result (the
    /// plain step after a converged test; the last iterate otherwise, `finish`).
    fn accelerate<M: LinearModel + ?Sized>(
        &self,
        model: &M,
        step: f64,
        run: &mut Run,
        report: &mut IrlsReport,
        ws: &mut IrlsWorkspace,
    ) -> Next {
        let converged = converged(self.convergence, self.tol, &ws.x_new, &ws.x_prev);
        let mut extrapolated = !converged
            && ws
                .anderson
                .extrapolate(&ws.x_prev, &ws.x_new, &mut ws.x_acc);
        let mut eval = if extrapolated {
            self.evaluate_at(model, Slot::Extrapolated, ws, run.floor, run.sigma0)
        } else {
            self.evaluate_at(model, Slot::Plain, ws, run.floor, run.sigma0)
        };
        if extrapolated && matches!(eval, Eval::NonFinite) {
            report.rejected_extrapolations += 1;
            ws.anderson.forget();
            extrapolated = false;
            eval = self.evaluate_at(model, Slot::Plain, ws, run.floor, run.sigma0);
        }
        if extrapolated {
            ws.x_back.copy_from_slice(&ws.x_new);
            std::mem::swap(&mut ws.x_new, &mut ws.x_acc);
            run.pending = Some(step);
        }
        Next {
            eval,
            converged,
            eligible: !run.accelerated || converged,
        }
    }

    /// Step 2, the bookkeeping of iterate `k = report.iterations` (in `ws.x_new`): a zero
    /// scale ends the run and returns that iterate, a non-finite one ends it; a scored iterate
    /// is recorded, restarts the extrapolation history where its leverage-cut set changed
    /// (differences across the change mix two reweighting maps), and becomes the best where it
    /// is eligible and its cost is the lowest so far. Returns whether the run goes on.
    #[inline]
    fn score(
        &self,
        next: Next,
        run: &mut Run,
        report: &mut IrlsReport,
        ws: &mut IrlsWorkspace,
    ) -> bool {
        let k = report.iterations;
        match next.eval {
            Eval::NonFinite => {
                report.termination = Termination::NonFinite;
                false
            }
            Eval::ZeroScale => {
                if self.record_history {
                    ws.history.push(IterateRecord {
                        sigma: 0.0,
                        cost: None,
                    });
                }
                ws.x_best.copy_from_slice(&ws.x_new);
                report.best_iteration = k;
                report.sigma = 0.0;
                report.cost = None;
                report.termination = Termination::ZeroScale;
                false
            }
            Eval::Scored {
                sigma: s,
                cost,
                cut,
            } => {
                run.weights_of = k;
                run.last = Some((k, s, cost));
                if cut != run.cut_prev {
                    ws.anderson.forget();
                    run.cut_prev = cut;
                }
                if self.record_history {
                    ws.history.push(IterateRecord {
                        sigma: s,
                        cost: Some(cost),
                    });
                }
                if next.eligible && cost < run.best_cost {
                    run.best_cost = cost;
                    ws.x_best.copy_from_slice(&ws.x_new);
                    report.best_iteration = k;
                    report.sigma = s;
                    report.cost = Some(cost);
                }
                true
            }
        }
    }

    /// Step 3, the returned iterate: the lowest-cost one (for an accelerated run that did not
    /// converge, its last iterate competes too) written into `x`, and with
    /// [`Irls::record_weights`] its final weights (the last step's weights where they are that
    /// iterate's at its scale, recomputed otherwise).
    fn finish<M: LinearModel + ?Sized>(
        &self,
        model: &M,
        x: &mut [f64],
        run: &Run,
        report: &mut IrlsReport,
        ws: &mut IrlsWorkspace,
    ) {
        if run.accelerated && report.termination != Termination::Converged {
            if let Some((k, s, cost)) = run.last {
                if cost < run.best_cost {
                    ws.x_best.copy_from_slice(&ws.x_prev);
                    report.best_iteration = k;
                    report.sigma = s;
                    report.cost = Some(cost);
                }
            }
        }
        x.copy_from_slice(&ws.x_best);
        if self.record_weights {
            if run.weights_of == report.best_iteration && report.sigma > 0.0 {
                ws.weights.clear();
                ws.weights.extend_from_slice(&ws.step_weights);
            } else {
                // Residuals at the returned iterate (finite: it passed the checks above).
                squared_residuals_into(model, x, &mut ws.r2);
                self.final_weights(report.sigma, ws);
            }
        }
    }

    /// Residuals, scale, cost and next weights of the iterate in `slot` (`ws.x_new` or
    /// `ws.x_acc`): `sigma = max(S(r), floor)`, the cost at the scale [`Irls::cost_scale`] says
    /// (`sigma0` for [`CostScale::Initial`]), and `ws.step_weights` filled for the next solve.
    fn evaluate_at<M: LinearModel + ?Sized>(
        &self,
        model: &M,
        slot: Slot,
        ws: &mut IrlsWorkspace,
        floor: f64,
        sigma0: f64,
    ) -> Eval {
        let x = match slot {
            Slot::Plain => &ws.x_new,
            Slot::Extrapolated => &ws.x_acc,
        };
        if !squared_residuals_into(model, x, &mut ws.r2) {
            return Eval::NonFinite;
        }
        let s =
            self.scale
                .scale_at_least_from_squares(&ws.r2, &mut ws.roots, &mut ws.scratch, floor);
        if !s.is_finite() {
            return Eval::NonFinite;
        }
        if s == 0.0 {
            return Eval::ZeroScale;
        }
        let cost_sigma = match self.cost_scale {
            CostScale::Iterate => s,
            CostScale::Initial => sigma0,
        };
        let cost = self.cost_and_weights(cost_sigma, s, ws);
        if !cost.is_finite() {
            return Eval::NonFinite;
        }
        let cut = match (self.acceleration, self.leverage) {
            (Acceleration::Anderson { .. }, Some(l)) => {
                cut_signature(&ws.r2, &ws.candidate, square_threshold(l.multiple * s))
            }
            _ => [0; 3],
        };
        Eval::Scored {
            sigma: s,
            cost,
            cut,
        }
    }

    /// One pass over the current (squared) residuals `ws.r2`: returns the cost
    /// `C = sum_i p_i rho(r_i / cost_sigma)` (`cost_sigma > 0`; samples with `p_i = 0`
    /// contribute 0) and fills `ws.step_weights` with the weights of the next solve at scale
    /// `sigma > 0`, `W_i = p_i w(r_i / sigma)`, or 0 for a leverage-cut sample.
    ///
    /// The loss is evaluated by [`Loss::rho_weight_from_squares`] (standardised residuals
    /// `t_i = r_i * (1 / sigma)`), then prior weights and the cut (`r_i > cut` tested exactly
    /// as `r_i^2 > T`, [`square_threshold`]) are applied in a second loop
    /// without carried dependencies, and the cost is summed in four interleaved partial sums
    /// (sample `i` into sum `i mod 4`, the four added pairwise at the end): loops the compiler
    /// vectorises (with AVX2 where the CPU has it, [`Simd::run`]). The sum's rounding differs
    /// from a sequential sum by at most about `n eps sum_i |term_i|`.
    fn cost_and_weights(&self, cost_sigma: f64, sigma: f64, ws: &mut IrlsWorkspace) -> f64 {
        let n = ws.r2.len();
        ws.step_weights.resize(n, 0.0);
        ws.cost_terms.resize(n, 0.0);
        let cut = self.leverage.map_or(f64::INFINITY, |l| l.multiple * sigma);
        if cost_sigma != sigma {
            ws.scratch.resize(n, 0.0);
        }
        Simd::detect().run(Pass {
            loss: &self.loss,
            cost_sigma,
            sigma,
            cut2: square_threshold(cut),
            r2: &ws.r2,
            prior: &ws.prior,
            candidate: &ws.candidate,
            weights: &mut ws.step_weights,
            terms: &mut ws.cost_terms,
            spare: &mut ws.scratch,
        })
    }

    /// Fill `ws.weights` from `ws.r2` at scale `sigma` (when recording), with the same
    /// arithmetic as the weights of a step ([`Irls::cost_and_weights`]).
    fn final_weights(&self, sigma: f64, ws: &mut IrlsWorkspace) {
        ws.weights.clear();
        if !self.record_weights {
            return;
        }
        if sigma > 0.0 {
            self.cost_and_weights(sigma, sigma, ws);
            ws.weights.extend_from_slice(&ws.step_weights);
            return;
        }
        // sigma = 0: t = 0 for r = 0 and t = inf otherwise; every r > 0 is past a cut at 0.
        for i in 0..ws.r2.len() {
            let r = ws.r2[i];
            let w = if ws.candidate[i] && r > 0.0 {
                0.0
            } else {
                let t = if r == 0.0 { 0.0 } else { f64::INFINITY };
                ws.prior[i] * self.loss.weight(t)
            };
            ws.weights.push(w);
        }
    }
}

/// The state of one IRLS run carried between its iterations ([`Irls::solve`]).
struct Run {
    /// The model's parameter count `p`.
    parameters: usize,
    /// The scale of `x_0`.
    sigma0: f64,
    /// The scale floor: `sigma_0` with [`Irls::floor_at_initial`], else 0.
    floor: f64,
    /// The lowest cost so far.
    best_cost: f64,
    /// The iterate whose weights `ws.step_weights` holds (`usize::MAX`: none).
    weights_of: usize,
    /// When the current iterate `x_k` is an accepted extrapolation: the plain step length
    /// `|G(x_{k-1}) - x_{k-1}|` of the iterate it was extrapolated from (`ws.x_back` holds
    /// that plain step `G(x_{k-1})`).
    pending: Option<f64>,
    /// Whether the run is accelerated ([`Irls::acceleration`] of depth > 0).
    accelerated: bool,
    /// The last scored iterate (index, scale, cost); after the loop it is in `ws.x_prev`.
    last: Option<(usize, f64, f64)>,
    /// The leverage-cut set of the current iterate (`x_0`'s is not needed: the history is
    /// empty until the first plain step).
    cut_prev: [u64; 3],
}

/// The next iterate of an IRLS run ([`Irls::solve`], step 2), evaluated.
#[derive(Clone, Copy)]
struct Next {
    eval: Eval,
    /// Whether the convergence test on the plain step passed.
    converged: bool,
    /// Whether the iterate competes for the lowest cost.
    eligible: bool,
}

/// Which of the workspace's candidate vectors [`Irls::evaluate_at`] reads.
#[derive(Clone, Copy)]
enum Slot {
    /// `x_new`, the plain step `G(x_k)`.
    Plain,
    /// `x_acc`, the accelerated step.
    Extrapolated,
}

/// The outcome of [`Irls::evaluate_at`].
#[derive(Clone, Copy)]
enum Eval {
    /// A positive finite scale and a finite cost; `cut` identifies the set of leverage-cut
    /// samples (see [`cut_signature`]; 0 when no acceleration needs it).
    Scored {
        sigma: f64,
        cost: f64,
        cut: [u64; 3],
    },
    /// The scale was exactly 0.
    ZeroScale,
    /// Residuals, scale or cost not finite.
    NonFinite,
}

/// Squared residuals of every sample at `x` into `out`
/// ([`LinearModel::squared_residuals_into`]); `false` if one is not finite.
fn squared_residuals_into<M: LinearModel + ?Sized>(
    model: &M,
    x: &[f64],
    out: &mut Vec<f64>,
) -> bool {
    out.resize(model.samples(), 0.0);
    model.squared_residuals_into(x, out)
}

/// The element-wise part of [`Irls::cost_and_weights`] over parallel slices: fills
/// `terms[i] = p_i rho(r_i / cost_sigma)` (0 where `p_i` is not positive) and
/// `weights[i] = p_i w(r_i / sigma)` (0 for a leverage-cut sample, `r_i^2 > cut2`), and returns
/// the sum of the terms. `spare` is scratch of length `n` when `cost_sigma != sigma`. A
/// [`Kernel`], compiled for the [`Simd`] path it runs on (the same values on every path).
struct Pass<'a, L> {
    loss: &'a L,
    cost_sigma: f64,
    sigma: f64,
    cut2: f64,
    r2: &'a [f64],
    prior: &'a [f64],
    candidate: &'a [bool],
    weights: &'a mut [f64],
    terms: &'a mut [f64],
    spare: &'a mut [f64],
}

impl<L: Loss> Kernel for Pass<'_, L> {
    type Output = f64;
    #[inline(always)]
    fn run(self) -> f64 {
        let (loss, cost_sigma, sigma, cut2) = (self.loss, self.cost_sigma, self.sigma, self.cut2);
        let n = self.r2.len();
        let (r2, prior, cand) = (&self.r2[..n], &self.prior[..n], &self.candidate[..n]);
        let (weights, terms) = (&mut self.weights[..n], &mut self.terms[..n]);
        loss.rho_weight_from_squares(r2, 1.0 / sigma, terms, weights);
        if cost_sigma != sigma {
            // rho at the cost's own scale (the weights stay at `sigma`).
            loss.rho_weight_from_squares(r2, 1.0 / cost_sigma, terms, &mut self.spare[..n]);
        }
        for i in 0..n {
            let p = prior[i];
            terms[i] = if p > 0.0 { p * terms[i] } else { 0.0 };
            weights[i] = if cand[i] && r2[i] > cut2 {
                0.0
            } else {
                p * weights[i]
            };
        }
        lane_sum(terms)
    }
}

/// `sum_i v_i` in four interleaved partial sums (`v_i` into sum `i mod 4`), added as
/// `(s0 + s1) + (s2 + s3)`: the same value on every machine and thread count, and a loop
/// without a carried dependency per lane, which vectorises.
#[inline(always)]
pub(crate) fn lane_sum(v: &[f64]) -> f64 {
    let mut s = [0.0f64; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for l in 0..4 {
            s[l] += c[l];
        }
    }
    for (l, &x) in chunks.remainder().iter().enumerate() {
        s[l] += x;
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// A signature of the set `C` of leverage-cut samples (candidates with `r_i^2 > cut2`):
/// `(|C|, sum_{i in C} i, sum_{i in C} i^2)`, equal for equal sets (and, in practice, different
/// for different ones).
fn cut_signature(r2: &[f64], candidate: &[bool], cut2: f64) -> [u64; 3] {
    let mut s = [0u64; 3];
    for (i, (&r, &c)) in r2.iter().zip(candidate).enumerate() {
        if c && r > cut2 {
            let i = i as u64;
            s[0] += 1;
            s[1] = s[1].wrapping_add(i);
            s[2] = s[2].wrapping_add(i.wrapping_mul(i));
        }
    }
    s
}

/// `|a - b|`, the Euclidean distance.
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(u, v)| (u - v) * (u - v))
        .sum::<f64>()
        .sqrt()
}

fn converged(test: Convergence, tol: f64, x: &[f64], prev: &[f64]) -> bool {
    let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
    let n_prev = norm(prev);
    let change = match test {
        Convergence::StepNorm => distance(x, prev),
        Convergence::NormChange => (norm(x) - n_prev).abs(),
    };
    change <= tol * n_prev
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convergence_tests_handle_zero_and_rotation() {
        for c in [Convergence::StepNorm, Convergence::NormChange] {
            assert!(
                converged(c, 1e-10, &[0.0, 0.0], &[0.0, 0.0]),
                "0 -> 0 has converged"
            );
            assert!(
                !converged(c, 1e-10, &[1e-100, 0.0], &[0.0, 0.0]),
                "0 -> non-zero has not"
            );
            assert!(converged(c, 1e-10, &[1.0, 2.0], &[1.0, 2.0]));
            assert!(
                converged(c, 0.0, &[1.0, 2.0], &[1.0, 2.0]),
                "tol 0: only exact repeats"
            );
            // Relative change 1e-11 < 1e-10 of the norm sqrt(5).
            assert!(converged(c, 1e-10, &[1.0 + 1e-11, 2.0], &[1.0, 2.0]));
            assert!(!converged(c, 1e-10, &[1.0 + 1e-9, 2.0], &[1.0, 2.0]));
        }
        // A rotation keeps the norm: only the step-norm test sees it move.
        assert!(converged(
            Convergence::NormChange,
            1e-10,
            &[0.0, 1.0],
            &[1.0, 0.0]
        ));
        assert!(!converged(
            Convergence::StepNorm,
            1e-10,
            &[0.0, 1.0],
            &[1.0, 0.0]
        ));
    }

    /// `Pass` on `simd` over `(r2, prior, candidate)`; the cost, weights and terms as bits.
    fn pass_bits<L: Loss>(
        simd: Simd,
        loss: &L,
        (cost_sigma, sigma, cut2): (f64, f64, f64),
        (r2, prior, candidate): (&[f64], &[f64], &[bool]),
    ) -> (u64, Vec<u64>, Vec<u64>) {
        let n = r2.len();
        let (mut weights, mut terms, mut spare) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let cost = simd.run(Pass {
            loss,
            cost_sigma,
            sigma,
            cut2,
            r2,
            prior,
            candidate,
            weights: &mut weights,
            terms: &mut terms,
            spare: &mut spare,
        });
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect();
        (cost.to_bits(), bits(&weights), bits(&terms))
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

        /// The cost-and-weights pass compiled for the detected path (AVX2/FMA where the CPU
        /// has them) gives the scalar compilation's cost, weights and terms bit for bit, for
        /// every loss, with and without a separate cost scale and a leverage cut.
        #[test]
        fn pass_equals_the_scalar_path(
            rows in proptest::collection::vec(
                (0.0f64..4.0, proptest::prop_oneof![proptest::prelude::Just(0.0), 0.0f64..2.0],
                 proptest::prelude::any::<bool>()),
                0..40,
            ),
            sigma in 0.05f64..2.0,
            cost_factor in proptest::prop_oneof![proptest::prelude::Just(1.0), 0.5f64..2.0],
            cut2 in proptest::prop_oneof![proptest::prelude::Just(f64::INFINITY), 0.1f64..4.0],
        ) {
            let r2: Vec<f64> = rows.iter().map(|r| r.0 * r.0).collect();
            let prior: Vec<f64> = rows.iter().map(|r| r.1).collect();
            let cand: Vec<bool> = rows.iter().map(|r| r.2).collect();
            let scales = (sigma * cost_factor, sigma, cut2);
            let data = (&r2[..], &prior[..], &cand[..]);
            let c = |name| crate::robust::LossKind::from_name(name, None).unwrap().parameter();
            macro_rules! check {
                ($loss:expr) => {{
                    let loss = $loss;
                    proptest::prop_assert_eq!(
                        pass_bits(Simd::scalar(), &loss, scales, data),
                        pass_bits(Simd::detect(), &loss, scales, data),
                        "{}", loss.name()
                    );
                }};
            }
            use crate::robust::loss::{Cauchy, Huber, LeastSquares, Tukey, Welsch};
            check!(LeastSquares);
            check!(GemanMcClure::DEFAULT);
            check!(Huber::new(c("huber").unwrap()).unwrap());
            check!(Tukey::new(c("tukey").unwrap()).unwrap());
            check!(Cauchy::new(c("cauchy").unwrap()).unwrap());
            check!(Welsch::new(c("welsch").unwrap()).unwrap());
        }
    }
}
