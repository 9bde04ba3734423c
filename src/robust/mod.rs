//! The robust-estimation framework, free of geometry: losses, scale estimators, linear models
//! and the IRLS M-estimator (thesis ch. 5; DESIGN.md §3, §4).
//!
//! * [`Loss`]: `rho`, `psi = rho'` and the IRLS weight `psi(t) / t` of a standardised residual
//!   `t = r / sigma`: [`LeastSquares`], [`GemanMcClure`] (the thesis's choice), [`Huber`],
//!   [`Tukey`], [`Cauchy`], [`Welsch`], and the run-time [`LossKind`] (`"huber:2.0"`).
//! * [`ScaleEstimator`]: sigma from residuals, one signature for all: [`Mad`] (with an optional
//!   floor), [`FixedScale`], the run-time [`ScaleKind`].
//! * [`LinearModel`]: samples with a residual and a contribution to weighted
//!   [`NormalEquations`]; [`LinearSample`] + [`SampleSlice`] for samples stored in a slice.
//! * [`Irls`]: the solver (lowest-cost iterate, sigma floor, leverage cut, convergence on the
//!   relative change of the parameters, a [`Termination`] reason), with a per-thread
//!   [`IrlsWorkspace`] so a hot loop does not allocate, and an optional safeguarded
//!   [`Acceleration`] (Anderson) of its fixed-point iteration.
//! * [`LinearSolver`]: the dense normal-equation solve (faer, or nalgebra's fixed-size path for
//!   the small per-vertex systems), the only code that touches faer.
//!
//! All tuning defaults and their sources are in one table: [`defaults`].

pub mod acceleration;
pub mod defaults;
pub mod irls;
pub mod linalg;
pub mod loss;
pub mod model;
pub mod scale;

pub use acceleration::{Acceleration, AndersonState};
pub use irls::{
    Convergence, CostScale, Irls, IrlsReport, IrlsWorkspace, IterateRecord, LeverageCut,
    Termination,
};
pub use linalg::{Backend, LinearSolver, NormalEquations, Singular, SolveMethod, FIXED_MAX};
pub use loss::{Cauchy, GemanMcClure, Huber, LeastSquares, Loss, LossKind, Tukey, Welsch};
pub use model::{LinearModel, LinearSample, SampleSlice};
pub use scale::{median_in_place, FixedScale, Mad, ScaleEstimator, ScaleKind};
