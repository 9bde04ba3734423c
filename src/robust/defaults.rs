//! The tuning defaults of the robust framework, in one table with their sources.
//!
//! Every default used by [`crate::robust`] is a constant of this module; the typed values
//! (`Huber::DEFAULT`, `Tukey::DEFAULT`, ..., [`Irls::default`](crate::robust::Irls)) are built
//! from these constants and nothing else, so this table is the single place to read (or change)
//! them.
//!
//! | constant | value | meaning | source |
//! |---|---|---|---|
//! | [`GEMAN_MCCLURE_C`] | 1.0 | scale of rho(t) = (t/c)^2 / (1 + (t/c)^2); c = 1 is the thesis's form | Geman & McClure 1987; Black & Rangarajan 1996; thesis §5.2 |
//! | [`HUBER_C`] | 1.345 | 95% asymptotic efficiency at the Gaussian | Huber 1964, 1981; Holland & Welsch 1977 |
//! | [`TUKEY_C`] | 4.685 | biweight, 95% efficiency at the Gaussian | Beaton & Tukey 1974; Holland & Welsch 1977 |
//! | [`CAUCHY_C`] | 2.3849 | Cauchy (Lorentzian), 95% efficiency at the Gaussian | Holland & Welsch 1977 |
//! | [`WELSCH_C`] | 2.9846 | Welsch (Leclerc), 95% efficiency at the Gaussian | Dennis & Welsch 1978; Holland & Welsch 1977 |
//! | [`MAD_CONSISTENCY`] | 1.4826 | 1 / Phi^-1(3/4): makes 1.4826 median\|r\| consistent for the standard deviation of Gaussian residuals | Hampel 1974; Rousseeuw & Croux 1993; thesis §5.2 |
//! | [`MAX_ITER`] | 50 | IRLS iteration cap | thesis §5.3 |
//! | [`TOL`] | 1e-10 | relative change of the parameters' Frobenius norm that stops IRLS | thesis §5.3 |
//! | [`LEVERAGE_MULTIPLE`] | 2.0 | leverage cut: a candidate sample whose residual exceeds 2 sigma gets weight 0 | thesis §5.2, after Rousseeuw & Leroy 1987 and Sharf et al. 2007 |
//! | [`RCOND_MIN`] | 1e-12 | smallest accepted pivot ratio of the equilibrated normal equations; below it the system is reported degenerate | this crate (about 4 of 16 digits left) |
//!
//! References:
//! * P. J. Huber, "Robust estimation of a location parameter", Ann. Math. Statist. 35 (1964);
//!   *Robust Statistics*, Wiley (1981).
//! * P. W. Holland, R. E. Welsch, "Robust regression using iteratively reweighted
//!   least-squares", Commun. Statist. Theory Methods 6 (1977): the 95%-efficiency constants.
//! * A. E. Beaton, J. W. Tukey, "The fitting of power series, meaning polynomials, illustrated on
//!   band-spectroscopic data", Technometrics 16 (1974).
//! * J. E. Dennis, R. E. Welsch, "Techniques for nonlinear least squares and robust regression",
//!   Commun. Statist. Simul. Comput. 7 (1978).
//! * S. Geman, D. E. McClure, "Statistical methods for tomographic image reconstruction",
//!   Bull. Int. Statist. Inst. 52 (1987).
//! * M. J. Black, A. Rangarajan, "On the unification of line processes, outlier rejection, and
//!   robust statistics with applications in early vision", IJCV 19 (1996).
//! * F. R. Hampel, "The influence curve and its role in robust estimation", JASA 69 (1974);
//!   P. J. Rousseeuw, C. Croux, "Alternatives to the median absolute deviation", JASA 88 (1993).
//! * E. Kalogerakis, *A robust statistical approach for curvature estimation in discretized
//!   surfaces* (thesis), §5.2-5.3.

/// Geman-McClure scale `c` (thesis §5.2 uses `c = 1`).
pub const GEMAN_MCCLURE_C: f64 = 1.0;
/// Huber threshold `c` for 95% Gaussian efficiency.
pub const HUBER_C: f64 = 1.345;
/// Tukey biweight threshold `c` for 95% Gaussian efficiency.
pub const TUKEY_C: f64 = 4.685;
/// Cauchy scale `c` for 95% Gaussian efficiency.
pub const CAUCHY_C: f64 = 2.3849;
/// Welsch scale `c` for 95% Gaussian efficiency.
pub const WELSCH_C: f64 = 2.9846;
/// Consistency factor of the median absolute deviation at the Gaussian (`1 / 0.6745`).
pub const MAD_CONSISTENCY: f64 = 1.4826;
/// IRLS iteration cap.
pub const MAX_ITER: usize = 50;
/// IRLS convergence tolerance on the relative change of the parameters.
pub const TOL: f64 = 1e-10;
/// Multiple of sigma beyond which a leverage candidate gets weight 0.
pub const LEVERAGE_MULTIPLE: f64 = 2.0;
/// Smallest accepted pivot ratio of the equilibrated normal equations.
pub const RCOND_MIN: f64 = 1e-12;
