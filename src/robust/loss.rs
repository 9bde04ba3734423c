//! Robust loss functions rho, their derivative psi and the IRLS weight psi(t) / t.
//!
//! Every loss is a function of the standardised residual `t = r / sigma`. Except where noted,
//! the losses are normalised as in Huber (1981) and Holland & Welsch (1977):
//! `rho(t) = t^2 / 2 + O(t^4)` near 0, so `psi(0) = 0`, `psi'(0) = 1` and `weight(0) = 1`, and a
//! robust loss agrees with least squares for small residuals.
//!
//! | loss | rho(t) | psi(t) = rho'(t) | weight(t) = psi(t) / t |
//! |---|---|---|---|
//! | [`LeastSquares`] | t^2 / 2 | t | 1 |
//! | [`GemanMcClure`] | u^2 / (1 + u^2), u = t / c | 2 t / (c^2 (1 + u^2)^2) | 2 / (c^2 (1 + u^2)^2) |
//! | [`Huber`] | t^2 / 2 if \|t\| <= c, else c \|t\| - c^2 / 2 | clamp(t, -c, c) | min(1, c / \|t\|) |
//! | [`Tukey`] | c^2 / 6 (1 - (1 - u^2)^3) if \|u\| <= 1, else c^2 / 6 | t (1 - u^2)^2 if \|u\| <= 1, else 0 | (1 - u^2)^2 if \|u\| <= 1, else 0 |
//! | [`Cauchy`] | c^2 / 2 ln(1 + u^2) | t / (1 + u^2) | 1 / (1 + u^2) |
//! | [`Welsch`] | c^2 / 2 (1 - exp(-u^2)) | t exp(-u^2) | exp(-u^2) |
//!
//! **Geman-McClure normalisation.** The thesis (§5.2) writes `rho(t) = t^2 / (1 + t^2)` and
//! `w(t) = 2 / (1 + t^2)^2`; with `psi = rho' = 2 t / (1 + t^2)^2`, `w = psi / t` holds exactly, so
//! [`GemanMcClure`] keeps the thesis's form unchanged (`c = 1`): `rho(t) ~ t^2` (not `t^2 / 2`)
//! near 0 and `weight(0) = 2`. IRLS is unaffected (multiplying every weight by the same constant
//! does not change a weighted least-squares solution); only the cost's absolute value differs
//! from the other losses by this factor. `rho` is bounded by 1.
//!
//! The tuning constants and their sources are in [`crate::robust::defaults`].
//!
//! The contract of a [`Loss`] (checked for every loss here by the law tests in
//! `tests/robust_laws.rs`, after statsmodels' `test_norms_consistent`): `rho(0) = 0`; rho is
//! even and non-decreasing in `|t|`; `psi = d rho / dt`; `weight(t) = psi(t) / t` with its limit
//! `psi'(0)` at `t = 0`; `weight` is finite and non-negative for every `t`, including `+-inf`.

use std::fmt;
use std::str::FromStr;

use super::defaults;
use crate::error::{Error, Result};

/// A robust loss of the standardised residual `t = r / sigma` (see the module docs for the
/// contract and the formulas).
pub trait Loss: Send + Sync {
    /// The cost `rho(t)`.
    fn rho(&self, t: f64) -> f64;
    /// The influence function `psi(t) = d rho / dt`.
    fn psi(&self, t: f64) -> f64;
    /// The IRLS weight `psi(t) / t`, with its limit `psi'(0)` at `t = 0`; finite and
    /// non-negative for every `t`, including infinities.
    ///
    /// The default divides, and at `t = 0` (where the quotient is `0 / 0`) uses `psi(h) / h`
    /// with `h = 2^-26` (about `sqrt(eps)`), which is `psi'(0)` up to `O(h^2)` for a smooth
    /// odd psi. Every loss of this module overrides it with a closed form.
    #[inline]
    fn weight(&self, t: f64) -> f64 {
        if t == 0.0 {
            let h = f64::EPSILON.sqrt();
            self.psi(h) / h
        } else {
            self.psi(t) / t
        }
    }
    /// A short name, as the command line spells it (`"huber"`).
    fn name(&self) -> &'static str;

    /// `(rho(t), weight(t))` in one call. The default calls both; a loss whose two share work
    /// (Geman-McClure: one division for both) may override it, with results within a few
    /// units in the last place of the separate calls.
    #[inline]
    fn rho_weight(&self, t: f64) -> (f64, f64) {
        (self.rho(t), self.weight(t))
    }

    /// The batched form IRLS calls once per iteration, on squared residuals: for every `i`,
    /// `rho[i] = rho(t_i)` and `weight[i] = weight(t_i)` at the standardised residual
    /// `t_i = sqrt(r2[i]) * inv_sigma` (`r2[i] = r_i^2 >= 0`, `inv_sigma = 1 / sigma`: one
    /// multiplication per sample instead of a division; `t_i` is within one rounding of
    /// `r_i / sigma`). `rho` and `weight` must be at least as long as `r2`.
    ///
    /// The default takes the square root and loops over [`Loss::rho_weight`] (one loop without
    /// carried dependencies, which the compiler vectorises when the loss's arithmetic allows); a
    /// loss that needs only `t^2` overrides it without the root (Geman-McClure), and a run-time
    /// choice of loss ([`LossKind`]) dispatches once per batch here instead of once per sample.
    ///
    /// ```
    /// use curvest::robust::{GemanMcClure, Loss};
    /// let (mut rho, mut w) = ([0.0; 3], [0.0; 3]);
    /// // r = 0, 2, 4 (given squared) at sigma = 2.
    /// GemanMcClure::DEFAULT.rho_weight_from_squares(&[0.0, 4.0, 16.0], 0.5, &mut rho, &mut w);
    /// // t = 0, 1, 2: rho = t^2 / (1 + t^2), weight = 2 / (1 + t^2)^2 (up to rounding).
    /// for (got, want) in rho.iter().chain(&w).zip([0.0, 0.5, 0.8, 2.0, 0.5, 0.08]) {
    ///     assert!((got - want).abs() <= 1e-15, "{got} {want}");
    /// }
    /// ```
    #[inline]
    fn rho_weight_from_squares(
        &self,
        r2: &[f64],
        inv_sigma: f64,
        rho: &mut [f64],
        weight: &mut [f64],
    ) {
        let n = r2.len();
        let (rho, weight) = (&mut rho[..n], &mut weight[..n]);
        for i in 0..n {
            let (a, b) = self.rho_weight(r2[i].sqrt() * inv_sigma);
            rho[i] = a;
            weight[i] = b;
        }
    }
}

fn check_c(name: &'static str, c: f64) -> Result<f64> {
    if c.is_finite() && c > 0.0 {
        Ok(c)
    } else {
        Err(Error::InvalidParameter {
            name,
            reason: format!("tuning constant must be finite and positive, got {c}"),
        })
    }
}

/// Ordinary least squares: `rho = t^2 / 2`, `psi = t`, `weight = 1`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LeastSquares;

impl Loss for LeastSquares {
    #[inline]
    fn rho(&self, t: f64) -> f64 {
        0.5 * t * t
    }
    #[inline]
    fn psi(&self, t: f64) -> f64 {
        t
    }
    #[inline]
    fn weight(&self, _t: f64) -> f64 {
        1.0
    }
    fn name(&self) -> &'static str {
        "least-squares"
    }
}

macro_rules! tuned_loss {
    ($(#[$doc:meta])* $ty:ident, $default:expr, $name:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $ty {
            c: f64,
        }
        impl $ty {
            #[doc = concat!("The default, `c = ", stringify!($default), "` ([`crate::robust::defaults`]).")]
            pub const DEFAULT: Self = Self { c: $default };
            /// A loss with tuning constant `c` (finite, positive), else
            /// [`Error::InvalidParameter`].
            pub fn new(c: f64) -> Result<Self> {
                Ok(Self { c: check_c($name, c)? })
            }
            /// The tuning constant `c`.
            pub fn c(&self) -> f64 {
                self.c
            }
        }
        impl Default for $ty {
            fn default() -> Self {
                Self::DEFAULT
            }
        }
    };
}

tuned_loss!(
    /// Geman-McClure (Geman & McClure 1987; Black & Rangarajan 1996), in the thesis's form
    /// (§5.2): `rho = u^2 / (1 + u^2)`, `weight = 2 / (c^2 (1 + u^2)^2)`, `u = t / c`. Bounded and
    /// redescending. The default `c = 1` is exactly the thesis's function; see the module docs
    /// for the normalisation (`weight(0) = 2 / c^2`).
    GemanMcClure,
    defaults::GEMAN_MCCLURE_C,
    "geman-mcclure"
);
tuned_loss!(
    /// Huber (1964): quadratic for `|t| <= c`, linear beyond; convex, monotone psi.
    Huber,
    defaults::HUBER_C,
    "huber"
);
tuned_loss!(
    /// Tukey's biweight (bisquare; Beaton & Tukey 1974): bounded, redescending, zero weight for
    /// `|t| > c`.
    Tukey,
    defaults::TUKEY_C,
    "tukey"
);
tuned_loss!(
    /// Cauchy (Lorentzian): `rho = c^2 / 2 ln(1 + (t / c)^2)`; unbounded but redescending psi.
    Cauchy,
    defaults::CAUCHY_C,
    "cauchy"
);
tuned_loss!(
    /// Welsch (Leclerc; Dennis & Welsch 1978): `rho = c^2 / 2 (1 - exp(-(t / c)^2))`; bounded,
    /// redescending.
    Welsch,
    defaults::WELSCH_C,
    "welsch"
);

impl Loss for GemanMcClure {
    #[inline]
    fn rho(&self, t: f64) -> f64 {
        let u = t / self.c;
        let u2 = u * u;
        if u2.is_infinite() {
            // The limit at |t| -> inf (also when u^2 overflows).
            1.0
        } else {
            u2 / (1.0 + u2)
        }
    }
    #[inline]
    fn psi(&self, t: f64) -> f64 {
        let u = t / self.c;
        if u.is_infinite() {
            return 0.0;
        }
        let d = 1.0 + u * u;
        2.0 * u / (self.c * d * d)
    }
    #[inline]
    fn weight(&self, t: f64) -> f64 {
        let u = t / self.c;
        if u.is_infinite() {
            return 0.0;
        }
        let d = 1.0 + u * u;
        2.0 / (self.c * self.c * d * d)
    }
    fn name(&self) -> &'static str {
        "geman-mcclure"
    }
    /// With `q = 1 / (1 + u^2)`: `rho = u^2 q` and `weight = (2 / c^2) q^2`, one division for
    /// both (the limits at `|u| -> inf`, 1 and 0, are kept).
    #[inline]
    fn rho_weight(&self, t: f64) -> (f64, f64) {
        let u = t / self.c;
        gm_rho_weight(u * u, 2.0 / (self.c * self.c))
    }
    /// `u^2 = r^2 (inv_sigma / c)^2`: no square root.
    #[inline]
    fn rho_weight_from_squares(
        &self,
        r2: &[f64],
        inv_sigma: f64,
        rho: &mut [f64],
        weight: &mut [f64],
    ) {
        let n = r2.len();
        let (rho, weight) = (&mut rho[..n], &mut weight[..n]);
        let a = inv_sigma / self.c;
        let s = a * a;
        let k = 2.0 / (self.c * self.c);
        for i in 0..n {
            let (p, q) = gm_rho_weight(r2[i] * s, k);
            rho[i] = p;
            weight[i] = q;
        }
    }
}

/// Geman-McClure's `(rho, weight)` from `u^2` and `k = 2 / c^2` (see [`GemanMcClure`]).
#[inline(always)]
fn gm_rho_weight(u2: f64, k: f64) -> (f64, f64) {
    let q = 1.0 / (1.0 + u2);
    // For u^2 = inf, q = 0 and u^2 q would be NaN: rho's limit is 1.
    let rho = if u2 == f64::INFINITY { 1.0 } else { u2 * q };
    (rho, k * q * q)
}

impl Loss for Huber {
    #[inline]
    fn rho(&self, t: f64) -> f64 {
        let a = t.abs();
        if a <= self.c {
            0.5 * t * t
        } else {
            self.c * a - 0.5 * self.c * self.c
        }
    }
    #[inline]
    fn psi(&self, t: f64) -> f64 {
        t.clamp(-self.c, self.c)
    }
    #[inline]
    fn weight(&self, t: f64) -> f64 {
        let a = t.abs();
        if a <= self.c {
            1.0
        } else {
            self.c / a
        }
    }
    fn name(&self) -> &'static str {
        "huber"
    }
}

impl Loss for Tukey {
    #[inline]
    fn rho(&self, t: f64) -> f64 {
        let u = t / self.c;
        let k = self.c * self.c / 6.0;
        if u.abs() <= 1.0 {
            let v = 1.0 - u * u;
            k * (1.0 - v * v * v)
        } else {
            k
        }
    }
    #[inline]
    fn psi(&self, t: f64) -> f64 {
        let u = t / self.c;
        if u.abs() <= 1.0 {
            let v = 1.0 - u * u;
            t * v * v
        } else {
            0.0
        }
    }
    #[inline]
    fn weight(&self, t: f64) -> f64 {
        let u = t / self.c;
        if u.abs() <= 1.0 {
            let v = 1.0 - u * u;
            v * v
        } else {
            0.0
        }
    }
    fn name(&self) -> &'static str {
        "tukey"
    }
}

impl Loss for Cauchy {
    #[inline]
    fn rho(&self, t: f64) -> f64 {
        let u = t / self.c;
        0.5 * self.c * self.c * (u * u).ln_1p()
    }
    #[inline]
    fn psi(&self, t: f64) -> f64 {
        let u = t / self.c;
        if u.is_infinite() {
            return 0.0;
        }
        t / (1.0 + u * u)
    }
    #[inline]
    fn weight(&self, t: f64) -> f64 {
        let u = t / self.c;
        1.0 / (1.0 + u * u)
    }
    fn name(&self) -> &'static str {
        "cauchy"
    }
}

impl Loss for Welsch {
    #[inline]
    fn rho(&self, t: f64) -> f64 {
        let u = t / self.c;
        // -expm1(-u^2) = 1 - exp(-u^2) without cancellation for small u.
        -0.5 * self.c * self.c * (-(u * u)).exp_m1()
    }
    #[inline]
    fn psi(&self, t: f64) -> f64 {
        let u = t / self.c;
        if u.is_infinite() {
            return 0.0;
        }
        t * (-(u * u)).exp()
    }
    #[inline]
    fn weight(&self, t: f64) -> f64 {
        let u = t / self.c;
        (-(u * u)).exp()
    }
    fn name(&self) -> &'static str {
        "welsch"
    }
}

/// A loss chosen at run time (command line, configuration files), dispatching to the typed
/// losses. Parsed from `"name"` or `"name:c"`, e.g. `"huber"`, `"huber:2.0"`, `"geman-mcclure"`.
///
/// Accepted names (case-insensitive): `least-squares` (`ls`, `l2`), `geman-mcclure` (`gm`),
/// `huber`, `tukey` (`biweight`, `bisquare`), `cauchy` (`lorentzian`), `welsch` (`leclerc`).
/// `least-squares` takes no parameter. [`fmt::Display`] writes the canonical `name:c` form,
/// which parses back to the same value.
///
/// ```
/// use curvest::robust::{Huber, Loss, LossKind};
/// let k: LossKind = "huber:2.0".parse()?;
/// assert_eq!(k, LossKind::Huber(Huber::new(2.0)?));
/// assert_eq!(k.weight(4.0), 0.5);
/// assert_eq!("geman-mcclure".parse::<LossKind>()?, LossKind::default());
/// # Ok::<(), curvest::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LossKind {
    /// [`LeastSquares`].
    LeastSquares,
    /// [`GemanMcClure`] (the default: the thesis's choice).
    GemanMcClure(GemanMcClure),
    /// [`Huber`].
    Huber(Huber),
    /// [`Tukey`].
    Tukey(Tukey),
    /// [`Cauchy`].
    Cauchy(Cauchy),
    /// [`Welsch`].
    Welsch(Welsch),
}

impl Default for LossKind {
    fn default() -> Self {
        LossKind::GemanMcClure(GemanMcClure::DEFAULT)
    }
}

impl LossKind {
    /// Every canonical loss name, as [`Loss::name`] returns it.
    pub const NAMES: [&'static str; 6] = [
        "least-squares",
        "geman-mcclure",
        "huber",
        "tukey",
        "cauchy",
        "welsch",
    ];

    /// The loss `name` (see the type's docs for the accepted names) with tuning constant `c`, or
    /// its default when `c` is `None`.
    pub fn from_name(name: &str, c: Option<f64>) -> Result<Self> {
        let n = name.trim().to_ascii_lowercase();
        let pick = |d: f64| c.unwrap_or(d);
        Ok(match n.as_str() {
            "least-squares" | "ls" | "l2" => {
                if let Some(c) = c {
                    return Err(Error::InvalidParameter {
                        name: "loss",
                        reason: format!("least-squares takes no parameter, got {c}"),
                    });
                }
                LossKind::LeastSquares
            }
            "geman-mcclure" | "gm" => {
                LossKind::GemanMcClure(GemanMcClure::new(pick(defaults::GEMAN_MCCLURE_C))?)
            }
            "huber" => LossKind::Huber(Huber::new(pick(defaults::HUBER_C))?),
            "tukey" | "biweight" | "bisquare" => {
                LossKind::Tukey(Tukey::new(pick(defaults::TUKEY_C))?)
            }
            "cauchy" | "lorentzian" => LossKind::Cauchy(Cauchy::new(pick(defaults::CAUCHY_C))?),
            "welsch" | "leclerc" => LossKind::Welsch(Welsch::new(pick(defaults::WELSCH_C))?),
            _ => {
                return Err(Error::InvalidParameter {
                    name: "loss",
                    reason: format!(
                        "unknown loss `{name}`; expected one of {}",
                        Self::NAMES.join(", ")
                    ),
                })
            }
        })
    }

    /// The tuning constant, `None` for least squares.
    pub fn parameter(&self) -> Option<f64> {
        match self {
            LossKind::LeastSquares => None,
            LossKind::GemanMcClure(l) => Some(l.c()),
            LossKind::Huber(l) => Some(l.c()),
            LossKind::Tukey(l) => Some(l.c()),
            LossKind::Cauchy(l) => Some(l.c()),
            LossKind::Welsch(l) => Some(l.c()),
        }
    }

    fn as_dyn(&self) -> &dyn Loss {
        match self {
            LossKind::LeastSquares => &LeastSquares,
            LossKind::GemanMcClure(l) => l,
            LossKind::Huber(l) => l,
            LossKind::Tukey(l) => l,
            LossKind::Cauchy(l) => l,
            LossKind::Welsch(l) => l,
        }
    }
}

impl FromStr for LossKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.split_once(':') {
            None => Self::from_name(s, None),
            Some((name, p)) => {
                let c: f64 = p.trim().parse().map_err(|_| Error::InvalidParameter {
                    name: "loss",
                    reason: format!("cannot parse the parameter `{p}` of `{s}` as a number"),
                })?;
                Self::from_name(name, Some(c))
            }
        }
    }
}

impl fmt::Display for LossKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.parameter() {
            None => f.write_str(self.name()),
            Some(c) => write!(f, "{}:{c}", self.name()),
        }
    }
}

impl Loss for LossKind {
    #[inline]
    fn rho(&self, t: f64) -> f64 {
        self.as_dyn().rho(t)
    }
    #[inline]
    fn psi(&self, t: f64) -> f64 {
        self.as_dyn().psi(t)
    }
    #[inline]
    fn weight(&self, t: f64) -> f64 {
        self.as_dyn().weight(t)
    }
    fn name(&self) -> &'static str {
        self.as_dyn().name()
    }
    #[inline]
    fn rho_weight(&self, t: f64) -> (f64, f64) {
        self.as_dyn().rho_weight(t)
    }
    /// Dispatches once per batch to the typed loss's (vectorised) loop. A `match`, not
    /// `as_dyn()`: a static call lets the typed loop inline into the solver's AVX2-compiled pass,
    /// where a dynamic call would run the loop compiled for the baseline target.
    #[inline]
    fn rho_weight_from_squares(
        &self,
        r2: &[f64],
        inv_sigma: f64,
        rho: &mut [f64],
        weight: &mut [f64],
    ) {
        match self {
            LossKind::LeastSquares => {
                LeastSquares.rho_weight_from_squares(r2, inv_sigma, rho, weight)
            }
            LossKind::GemanMcClure(l) => l.rho_weight_from_squares(r2, inv_sigma, rho, weight),
            LossKind::Huber(l) => l.rho_weight_from_squares(r2, inv_sigma, rho, weight),
            LossKind::Tukey(l) => l.rho_weight_from_squares(r2, inv_sigma, rho, weight),
            LossKind::Cauchy(l) => l.rho_weight_from_squares(r2, inv_sigma, rho, weight),
            LossKind::Welsch(l) => l.rho_weight_from_squares(r2, inv_sigma, rho, weight),
        }
    }
}

impl From<LeastSquares> for LossKind {
    fn from(_: LeastSquares) -> Self {
        LossKind::LeastSquares
    }
}
impl From<GemanMcClure> for LossKind {
    fn from(l: GemanMcClure) -> Self {
        LossKind::GemanMcClure(l)
    }
}
impl From<Huber> for LossKind {
    fn from(l: Huber) -> Self {
        LossKind::Huber(l)
    }
}
impl From<Tukey> for LossKind {
    fn from(l: Tukey) -> Self {
        LossKind::Tukey(l)
    }
}
impl From<Cauchy> for LossKind {
    fn from(l: Cauchy) -> Self {
        LossKind::Cauchy(l)
    }
}
impl From<Welsch> for LossKind {
    fn from(l: Welsch) -> Self {
        LossKind::Welsch(l)
    }
}

impl<L: Loss + ?Sized> Loss for &L {
    #[inline]
    fn rho(&self, t: f64) -> f64 {
        (**self).rho(t)
    }
    #[inline]
    fn psi(&self, t: f64) -> f64 {
        (**self).psi(t)
    }
    #[inline]
    fn weight(&self, t: f64) -> f64 {
        (**self).weight(t)
    }
    fn name(&self) -> &'static str {
        (**self).name()
    }
}

impl<L: Loss + ?Sized> Loss for Box<L> {
    #[inline]
    fn rho(&self, t: f64) -> f64 {
        (**self).rho(t)
    }
    #[inline]
    fn psi(&self, t: f64) -> f64 {
        (**self).psi(t)
    }
    #[inline]
    fn weight(&self, t: f64) -> f64 {
        (**self).weight(t)
    }
    fn name(&self) -> &'static str {
        (**self).name()
    }
}
