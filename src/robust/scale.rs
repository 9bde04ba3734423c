//! Scale estimators: the sigma that standardises residuals, `t = r / sigma`.
//!
//! Every estimator has the same call signature, [`ScaleEstimator::scale`], taking the residuals
//! and a scratch vector (no allocation when the scratch has the capacity).
//!
//! **Zero scale.** A scale of exactly `0` means the residuals carry no spread (at least half of
//! them are exactly zero for [`Mad`]); `t = r / 0` is then undefined. The estimators return
//! `0.0` in that case rather than inventing a value, and the IRLS solver stops with
//! [`Termination::ZeroScale`](crate::robust::Termination::ZeroScale), keeping the iterate that
//! produced it (it fits at least half the samples exactly). A [`Mad::floor`] avoids this when a
//! natural noise level is known.

use super::defaults;
use crate::error::{Error, Result};

/// An estimator of the residuals' scale sigma.
pub trait ScaleEstimator: Send + Sync {
    /// The scale of `residuals` (finite, non-negative; `0.0` for no spread, see the module
    /// docs). `scratch` is working memory: its contents on entry are ignored and on exit
    /// unspecified; it is not reallocated when its capacity is at least `residuals.len()`.
    /// Non-finite residuals give a non-finite result, which the solver reports.
    fn scale(&self, residuals: &[f64], scratch: &mut Vec<f64>) -> f64;
    /// A short name, as the command line spells it (`"mad"`).
    fn name(&self) -> &'static str;
    /// `max(scale(residuals), floor)`, the floored scale the IRLS solver uses (thesis §5.2).
    /// Implementations may override it with a faster path that must return the same value, bit
    /// for bit (MAD does: see [`Mad`]).
    fn scale_at_least(&self, residuals: &[f64], scratch: &mut Vec<f64>, floor: f64) -> f64 {
        self.scale(residuals, scratch).max(floor)
    }
    /// [`ScaleEstimator::scale_at_least`] of the residuals `r_i = sqrt(r2[i])` (rounded square
    /// roots) given by their squares `r2[i] >= 0`, as the IRLS solver holds them. The default
    /// writes the roots into `roots` and calls `scale_at_least`; an override must return the
    /// same value, bit for bit (MAD counts on the squares without the roots when it can).
    fn scale_at_least_from_squares(
        &self,
        r2: &[f64],
        roots: &mut Vec<f64>,
        scratch: &mut Vec<f64>,
        floor: f64,
    ) -> f64 {
        roots_into(r2, roots);
        self.scale_at_least(roots, scratch, floor)
    }
}

/// `roots[i] = sqrt(r2[i])` (rounded), reusing `roots`'s allocation.
fn roots_into(r2: &[f64], roots: &mut Vec<f64>) {
    roots.clear();
    roots.extend(r2.iter().map(|v| v.sqrt()));
}

/// The largest `T >= 0` with `sqrt(T) <= t` in floating point (the rounded square root), for a
/// finite `t >= 0`; `+inf` when every finite square qualifies. Since the rounded square root is
/// non-decreasing, `sqrt(s) <= t` holds exactly when `s <= T`, so a comparison of a residual
/// with `t` can be made on its square. (`t * t` is within a rounding or two of `T`; the loops
/// take at most a few steps.)
pub(crate) fn square_threshold(t: f64) -> f64 {
    let mut x = t * t;
    if !x.is_finite() {
        return f64::INFINITY;
    }
    while x > 0.0 && x.sqrt() > t {
        x = x.next_down();
    }
    while x.next_up().is_finite() && x.next_up().sqrt() <= t {
        x = x.next_up();
    }
    x
}

/// The median absolute deviation about zero: `sigma = 1.4826 * median_i |r_i|`, never below
/// `floor` (thesis §5.2; Hampel 1974). Centred at 0, not at the residuals' median, because the
/// residuals of a correct model are centred at 0 (and the curvature model's residuals are
/// norms, all non-negative). With fewer than half the residuals contaminated, the estimate stays
/// within the range of the clean residuals: its breakdown point is 50%.
///
/// For an even count the median is the mean of the two middle values. No residuals give `0`
/// (or the floor).
///
/// ```
/// use curvest::robust::{Mad, ScaleEstimator};
/// let mut scratch = Vec::new();
/// // Two of five residuals are gross outliers; the median of |r| is 1.5.
/// let s = Mad::DEFAULT.scale(&[0.5, -1.0, 1.5, 1e9, -1e9], &mut scratch);
/// assert_eq!(s, 1.4826 * 1.5);
/// # Ok::<(), curvest::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mad {
    /// A lower bound on the estimate (`None`: no bound).
    pub floor: Option<f64>,
}

impl Mad {
    /// No floor.
    pub const DEFAULT: Self = Self { floor: None };

    /// A MAD never below `floor` (finite, non-negative), else [`Error::InvalidParameter`].
    pub fn with_floor(floor: f64) -> Result<Self> {
        if floor.is_finite() && floor >= 0.0 {
            Ok(Self { floor: Some(floor) })
        } else {
            Err(Error::InvalidParameter {
                name: "scale floor",
                reason: format!("must be finite and non-negative, got {floor}"),
            })
        }
    }
}

impl Default for Mad {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The median of `x` (the mean of the two middle values for an even count), reordering `x`;
/// `None` when empty. Non-finite values order by `f64::total_cmp`.
pub fn median_in_place(x: &mut [f64]) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let mid = x.len() / 2;
    let odd = x.len() % 2 == 1;
    let (lower, m, _) = x.select_nth_unstable_by(mid, f64::total_cmp);
    let m = *m;
    if odd {
        Some(m)
    } else {
        let below = lower.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(0.5 * (below + m))
    }
}

impl ScaleEstimator for Mad {
    fn scale(&self, residuals: &[f64], scratch: &mut Vec<f64>) -> f64 {
        scratch.clear();
        scratch.extend(residuals.iter().map(|r| r.abs()));
        let s = median_in_place(scratch).map_or(0.0, |m| defaults::MAD_CONSISTENCY * m);
        match self.floor {
            Some(f) if s < f => f,
            _ => s,
        }
    }
    fn name(&self) -> &'static str {
        "mad"
    }
    /// A counting shortcut, exact: with `C = 1.4826` and `T` the largest double such that the
    /// rounded product `C * T <= floor`, the median `m` satisfies `m <= T` as soon as at least
    /// `n / 2 + 1` of the `|r_i|` are `<= T` (for odd `n` the median is the `(n/2)`-th smallest,
    /// 0-based; for even `n` it is the mean of two values of which the larger is that one, and
    /// the rounded mean never exceeds the larger). Then `C * m <= floor` by monotone rounding,
    /// and the result is the floor (or this estimator's own floor if larger), without copying
    /// or selecting. Otherwise the median is computed as in [`ScaleEstimator::scale`].
    fn scale_at_least(&self, residuals: &[f64], scratch: &mut Vec<f64>, floor: f64) -> f64 {
        if let Some(t) = floor_threshold(floor) {
            if !residuals.is_empty() {
                let below = residuals.iter().filter(|r| r.abs() <= t).count();
                if below > residuals.len() / 2 {
                    return self.floored(floor);
                }
            }
        }
        self.scale(residuals, scratch).max(floor)
    }
    /// The counting shortcut of [`ScaleEstimator::scale_at_least`] on the squares: `|r_i| <= T`
    /// is `r2[i] <= square_threshold(T)` for `r_i = sqrt(r2[i])`; otherwise the default (roots,
    /// then the median).
    fn scale_at_least_from_squares(
        &self,
        r2: &[f64],
        roots: &mut Vec<f64>,
        scratch: &mut Vec<f64>,
        floor: f64,
    ) -> f64 {
        if let Some(t) = floor_threshold(floor) {
            if !r2.is_empty() {
                let t2 = square_threshold(t);
                let below = r2.iter().filter(|&&v| v <= t2).count();
                if below > r2.len() / 2 {
                    return self.floored(floor);
                }
            }
        }
        roots_into(r2, roots);
        self.scale(roots, scratch).max(floor)
    }
}

impl Mad {
    /// `floor`, or this estimator's own floor if larger.
    fn floored(&self, floor: f64) -> f64 {
        self.floor
            .map_or(floor, |f| if floor < f { f } else { floor })
    }
}

/// For a finite `floor > 0`: the largest double `T` with the rounded product `C * T <= floor`
/// (`C` = [`defaults::MAD_CONSISTENCY`]).
fn floor_threshold(floor: f64) -> Option<f64> {
    if !(floor.is_finite() && floor > 0.0) {
        return None;
    }
    let c = defaults::MAD_CONSISTENCY;
    let mut t = floor / c;
    while c * t > floor {
        t = t.next_down();
    }
    while c * t.next_up() <= floor {
        t = t.next_up();
    }
    Some(t)
}

/// A fixed, known scale: `sigma = s` whatever the residuals.
///
/// The field is public for convenience; [`FixedScale::new`] validates it. A `FixedScale(0.0)`
/// makes the solver stop with [`Termination::ZeroScale`](crate::robust::Termination::ZeroScale).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedScale(pub f64);

impl FixedScale {
    /// A fixed scale `s` (finite, positive), else [`Error::InvalidParameter`].
    pub fn new(s: f64) -> Result<Self> {
        if s.is_finite() && s > 0.0 {
            Ok(Self(s))
        } else {
            Err(Error::InvalidParameter {
                name: "scale",
                reason: format!("a fixed scale must be finite and positive, got {s}"),
            })
        }
    }
}

impl ScaleEstimator for FixedScale {
    fn scale(&self, _residuals: &[f64], _scratch: &mut Vec<f64>) -> f64 {
        self.0
    }
    fn scale_at_least_from_squares(
        &self,
        _r2: &[f64],
        _roots: &mut Vec<f64>,
        _scratch: &mut Vec<f64>,
        floor: f64,
    ) -> f64 {
        self.0.max(floor)
    }
    fn name(&self) -> &'static str {
        "fixed"
    }
}

/// A scale estimator chosen at run time (`--scale mad|fixed`): [`Mad`] or [`FixedScale`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScaleKind {
    /// [`Mad`].
    Mad(Mad),
    /// [`FixedScale`].
    Fixed(FixedScale),
}

impl Default for ScaleKind {
    fn default() -> Self {
        ScaleKind::Mad(Mad::DEFAULT)
    }
}

impl ScaleEstimator for ScaleKind {
    fn scale(&self, residuals: &[f64], scratch: &mut Vec<f64>) -> f64 {
        match self {
            ScaleKind::Mad(s) => s.scale(residuals, scratch),
            ScaleKind::Fixed(s) => s.scale(residuals, scratch),
        }
    }
    fn scale_at_least(&self, residuals: &[f64], scratch: &mut Vec<f64>, floor: f64) -> f64 {
        match self {
            ScaleKind::Mad(s) => s.scale_at_least(residuals, scratch, floor),
            ScaleKind::Fixed(s) => s.scale_at_least(residuals, scratch, floor),
        }
    }
    fn scale_at_least_from_squares(
        &self,
        r2: &[f64],
        roots: &mut Vec<f64>,
        scratch: &mut Vec<f64>,
        floor: f64,
    ) -> f64 {
        match self {
            ScaleKind::Mad(s) => s.scale_at_least_from_squares(r2, roots, scratch, floor),
            ScaleKind::Fixed(s) => s.scale_at_least_from_squares(r2, roots, scratch, floor),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            ScaleKind::Mad(s) => s.name(),
            ScaleKind::Fixed(s) => s.name(),
        }
    }
}

impl<S: ScaleEstimator + ?Sized> ScaleEstimator for &S {
    fn scale(&self, residuals: &[f64], scratch: &mut Vec<f64>) -> f64 {
        (**self).scale(residuals, scratch)
    }
    fn scale_at_least(&self, residuals: &[f64], scratch: &mut Vec<f64>, floor: f64) -> f64 {
        (**self).scale_at_least(residuals, scratch, floor)
    }
    fn name(&self) -> &'static str {
        (**self).name()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn reference(m: &Mad, r: &[f64], floor: f64) -> f64 {
        m.scale(r, &mut Vec::new()).max(floor)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// The counting shortcut of `Mad::scale_at_least` returns exactly (bit for bit) what
        /// `scale(..).max(floor)` returns: random residuals, odd and even counts, floors drawn
        /// around the median (so both branches run) and placed exactly at 1.4826 times a
        /// residual (the rounding edge), with and without the estimator's own floor.
        #[test]
        fn shortcut_is_bitwise_exact(
            r in prop::collection::vec(0.0f64..10.0, 1..40),
            pick in any::<prop::sample::Index>(),
            scale in 0.5f64..2.0,
            own in prop::option::of(0.0f64..20.0),
            exact in any::<bool>(),
        ) {
            let m = Mad { floor: own };
            let base = r[pick.index(r.len())];
            let floor = if exact {
                defaults::MAD_CONSISTENCY * base
            } else {
                defaults::MAD_CONSISTENCY * base * scale
            };
            let fast = m.scale_at_least(&r, &mut Vec::new(), floor);
            prop_assert_eq!(fast.to_bits(), reference(&m, &r, floor).to_bits());
            // On the squares: the residuals are then the rounded roots of the squares, and the
            // result must be that of `scale_at_least` on those roots, bit for bit (for every
            // estimator kind).
            let r2: Vec<f64> = r.iter().map(|v| v * v).collect();
            let roots: Vec<f64> = r2.iter().map(|v| v.sqrt()).collect();
            let want = reference(&m, &roots, floor).to_bits();
            let (mut a, mut b) = (Vec::new(), Vec::new());
            let got = m.scale_at_least_from_squares(&r2, &mut a, &mut b, floor);
            prop_assert_eq!(got.to_bits(), want);
            let kind = ScaleKind::Mad(m);
            let got = kind.scale_at_least_from_squares(&r2, &mut a, &mut b, floor);
            prop_assert_eq!(got.to_bits(), want);
            let fixed = FixedScale(1.5);
            let got = fixed.scale_at_least_from_squares(&r2, &mut a, &mut b, floor);
            prop_assert_eq!(got.to_bits(), 1.5f64.max(floor).to_bits());
        }

        /// `square_threshold(t)` is the largest double whose rounded root is at most `t`.
        #[test]
        fn square_threshold_is_the_exact_boundary(t in 0.0f64..1e6, tiny in 0.0f64..1e-300) {
            for t in [t, tiny, t * 1e-150] {
                let x = square_threshold(t);
                prop_assert!(x.sqrt() <= t, "{} {}", t, x);
                prop_assert!(x.next_up().sqrt() > t, "{} {}", t, x);
            }
        }
    }

    #[test]
    fn square_threshold_edges() {
        assert_eq!(square_threshold(0.0), 0.0);
        assert_eq!(square_threshold(f64::INFINITY), f64::INFINITY);
        assert_eq!(square_threshold(1e200), f64::INFINITY);
        assert_eq!(square_threshold(2.0).sqrt(), 2.0);
    }

    #[test]
    fn shortcut_handles_empty_zero_and_nan() {
        let m = Mad::DEFAULT;
        for (r, floor) in [
            (vec![], 1.0),
            (vec![0.0, 0.0, 0.0], 0.0),
            (vec![1.0, f64::NAN, 2.0, f64::NAN, f64::NAN], 5.0),
            (vec![1.0, 2.0, f64::NAN], 5.0),
        ] {
            let fast = m.scale_at_least(&r, &mut Vec::new(), floor);
            assert_eq!(
                fast.to_bits(),
                reference(&m, &r, floor).to_bits(),
                "{r:?} {floor}"
            );
        }
    }
}
