//! Pooled bias of the adaptive support: a second look at each vertex's chosen radius, with the
//! bias estimated from the neighbouring vertices' sequences of fits (beyond the thesis; issue 8).
//!
//! The ICI rule of [`super::Adaptive`] stops growing the support when the confidence intervals
//! of the fits stop intersecting. With `Γ = 4` (which the heavy tails of the small fits' errors
//! require) the intervals are wide at 1-10% noise, and a bias of several standard errors passes:
//! on the 2,000-face torus at 5% noise most vertices took the `5.06 h` fit, whose bias in `H`
//! (0.03-0.05) exceeds its noise (0.01), and the RMS of H was 1.5x that of the thesis's fixed
//! `3.0 h` support. A single vertex cannot see that bias: the difference of its two largest
//! fits is as noisy as the fits. But the bias is a smooth function on the surface (it comes
//! from the curvature's variation across the support), while the noise of neighbouring
//! vertices' differences partly cancels, so the mean over a few rings estimates it.
//!
//! The model, per vertex, for the mean curvature `H_k = (a_k + d_k) / 2` of the fit at radius
//! `r_k` (frame-invariant, so it can be pooled across vertices), and likewise for the deviator
//! `D_k = sqrt(((a_k - d_k) / 2)^2 + b_k^2) = (k1 - k2) / 2` ([`Part`]):
//! `E[H_k] = H + beta r_k^2` (the leading bias of the quadratic fit on a support symmetric
//! about the centre). From the two largest IRLS fits `K - 1`, `K` of the vertex's sequence:
//! - the slope `beta_v = (H_K - H_{K-1}) / (r_K^2 - r_{K-1}^2)`;
//! - its variance `(s_{K-1}^2 - s_K^2) / (r_K^2 - r_{K-1}^2)^2`, with `s_k` the standard error
//!   of `H_k`, `s_k = sqrt(se_a^2 + se_d^2) / 2`: for nested fits the variance of the difference
//!   is about the difference of the variances (the larger fit holds the smaller one's data);
//!   it is floored at `s_{K-1}^2 / 4`, so that two fits of nearly equal precision do not give a
//!   slope of zero variance.
//!
//! Pooled over the vertex and its neighbours up to [`BiasPooling::rings`] rings (the mesh's
//! edges; on clouds the `K` nearest), with each neighbour's slope signed by the agreement of
//! its normal with the centre's (so that `H` means the same on both): the median slope `m`,
//! the mean variance `V`, and the squared bias slope `b^2 = max(0, m^2 - c V)`, `c` =
//! [`BiasPooling::shrink`]. `V` is one slope's variance, not divided by the number pooled:
//! neighbouring supports overlap, so their slopes' noise does not average out, and `V` is kept
//! whole. With `c = 2` the pooled slope must exceed its noise by `sqrt 2` before any bias is
//! counted. The median, not the mean: beside a crease, the vertices whose two largest supports
//! reach the crease have slopes of the order of the normal jump, which is no curvature bias;
//! they are a minority of the 2-ring of a vertex two rings from the crease, and the median
//! leaves them out (with the mean, the chamfered box's ring-2 mean `|k1|` at 2% noise was
//! 0.0071 against 0.0022 with the median, and the fixed fit's 0.0025).
//!
//! The choice: among the chosen fit `c` and the IRLS fits below it (at most
//! [`BiasPooling::max_down`] = 2 steps) that agree with it in the guard's sense
//! ([`super::Adaptive::agree`]), the one of least estimated mean squared error,
//! `(b_H^2 + b_D^2) r_k^4 + s_H,k^2 + s_D,k^2`: half the squared error of `(k1, k2)`, since
//! `k1 = H + D`, `k2 = H - D` ([`BiasPooling::deviator`]; without it, of `H` alone). The
//! initial one-ring candidate is never chosen by this rule, and a guarded (fallback) choice is
//! kept.
//!
//! The correction ([`BiasPooling::correct_deviator`], on by default): the chosen fit's deviator,
//! `D_k`, has its estimated bias removed, `D' = max(0, D_k - m_D' r_k^2)`, where `m_D' = m_D max(0,
//! 1 - c V_D / m_D^2)` is the pooled median slope shrunk by its noise as `b^2` is
//! ([`Pooled::shrunk`]), and the principal directions are kept ([`corrected`]). It is the plug-in
//! bias correction of a local polynomial estimate (Richardson's extrapolation to `r = 0`, with the
//! slope taken from the neighbourhood instead of the vertex's own two fits, whose difference is too
//! noisy to extrapolate with). Measured on the `AD_MID` cells against the pass without it: RMS of
//! k1 geometric mean 0.951 (29 cells better by more than 2%, 3 worse: the clean 2,000-face torus
//! 0.0064 -> 0.0082, the clean aspect-3 sphere 1.07x and torus 1.06x), cells won in RMS of k1 20 ->
//! 24 of 36 (noise) and 14 -> 15 of 48; the RMS of H is unchanged (the correction keeps `a + d`);
//! on the chamfered box the rings' mean `|k1|` within 2.5% at 1-5% noise (ring 1 at 2% 0.111 ->
//! 0.112), and clean ring 1 0.262 -> 0.270, ring 2 0.088 -> 0.094. The same correction of `H` is
//! measured mixed and is not made: RMS of H geometric mean 0.990, 18 cells better and 9 worse by up
//! to 1.6x (the clean aspect-3 torus of 5,000 faces 0.0011 -> 0.0017: on anisotropic tessellations
//! the bias is not `beta r^2`), cells won in RMS of H 16 / 13 -> 16 / 11.
//!
//! The mean's own radius ([`BiasPooling::mean_lift`], 1 by default): the choice
//! above weighs the bias of `D` with that of `H`, and where `D` has a bias and `H` has almost
//! none (the helicoid, a minimal surface: `H = 0` everywhere, so a support symmetric about the
//! centre sees little bias in it, while `k1 - k2` varies across the support) it picks a radius
//! too small for `H`. So `H` alone may come from a larger kept fit: among the chosen fit `k`
//! and the fit one radius above it (kept up to the ICI rule's choice) that agrees with it, the
//! one of least `b_up^2 r^4 + s_H^2`, with the pessimistic squared slope
//! `b_up^2 = m^2 + max(c V, spread^2)` ([`Pooled::squared_bias_upper`]); `D`, the directions and
//! the deviator's correction stay `k`'s, and `H` is replaced ([`least_mean_error_above`]).
//! Pessimistic because this move goes up, where the bias grows: the slopes' own spread over
//! the rings (`1.4826 MAD`) enters because on noise-free meshes the standard errors do not see
//! how the bias varies (measured, median of `spread / sqrt V` over the vertices: 5.4 on the
//! clean aspect-3 torus of 5,000 faces, 7.3 on the clean regular torus of 2,000, 2.4 on the
//! clean helicoid of 2,000; at 2,000 faces with noise 1.8 on the helicoid at 2%, 2.0 on the
//! monkey saddle at 2%, 1.9 on the torus at 5% but 4.2 at 1%, 1.0 on the sphere at 1%); with
//! `m^2 + c V` alone (and two steps) the clean aspect-3 torus's RMS of H was 2.6x worse and
//! its p99 of `|dH|` 6.6x. One step: allowing two made the clean helicoid of 2,000 faces 1.49x
//! worse in RMS of H (5,000 faces: p99 of `|dH|` 0.0005 to 0.0028), one step 1.12x (5,000
//! faces: p99 unchanged). Measured against `with_mean_lift(0)`, `AD_MID` cells: RMS of H geometric mean
//! 0.993 (6 cells better by more than 2%: the helicoid at 2% 0.72x and at 1% 0.81x, the monkey
//! saddle at 2% 0.90x, the clean aspect-3 helicoid of 1,000 faces 0.90x; 3 worse: the clean
//! helicoid of 2,000 faces 1.12x, the clean mixed helicoid of 5,000 faces 1.03x, the clean
//! non-uniform monkey saddle of 1,000 faces 1.02x), p99 0.991 (none worse), k1 0.994 (one
//! worse, 1.022x); over 5 seeds on the noise suite, RMS of H 0.985 (only the clean helicoid
//! worse, 1.12x), k1 0.988 and p99 0.980 (none worse); the chamfered box's crease table and
//! the 20%-noise tail unchanged.
//!
//! Reaching up ([`BiasPooling::reach_up`], 1 by default): where the ICI rule
//! stopped because the next radius's fit disagreed, that fit has been computed, and the pass
//! may take it, whole, instead of the chosen one (when the downward choice kept the chosen
//! one): the least `(b_up,H^2 + b_up,D^2) r^4 + s_H^2 + s_D^2` of the two, with both parts'
//! pessimistic slopes ([`Pooled::squared_bias_upper`]), if they agree in the guard's sense
//! ([`least_error_above`]). Why: the ICI rule reads a disagreement between a small and a
//! larger fit as the larger fit's bias; on clean irregular tessellations it is often the
//! small fits that are off, sharing a neighbour whose area-weighted normal is wrong by 13-26
//! degrees (traced on the mixed cylinder of 5,000 faces: `|dH|` 2.9-3.7 for the chosen fit,
//! 0.01-0.02 at 6.75 h), while the neighbours' pooled slopes show no bias that would explain
//! the difference. Pessimistic, as for the mean's own radius, because the move goes up. It
//! differs from an unconditional reach-up that was measured worse (docs/accuracy.md): that one
//! fitted radii beyond the sequence's end and trusted the shrunk slope `b^2`; this one takes
//! only the radius already fitted and needs even `b_up` to allow it. Measured against
//! `with_reach_up(0)`: `AD_MID` cells RMS of H geometric mean 0.980 (7 better by more than 2%,
//! none worse: the mixed cylinder of 5,000 faces 0.40 -> 0.14, the mixed sphere of 5,000
//! 0.84x, the non-uniform torus of 5,000 0.86x), p99 0.995 (one worse, the elliptic cone's
//! polar tessellation of 5,000 faces, 1.10x, its RMS 0.95x), k1 0.992 (none worse); 5 seeds
//! on the noise suite: RMS of H 0.998, k1 0.999, p99 0.998, no cell worse by 2%; the
//! 20%-noise tail at seed 1 equal or lower on every surface; the chamfered box's ring 1 lower
//! at 1-5% noise (mean `|k1|` at 5% 0.077 -> 0.072), ring 2 up to the fixed fit's level (1%:
//! 0.0008 -> 0.0013, the fixed fit 0.0013; 2%: 0.0022 -> 0.0026, fixed 0.0025; 5%: 0.0044 ->
//! 0.0047, fixed 0.0084). Not taking an upper fit past a scale jump
//! ([`super::Adaptive::scale_jump`]) kept ring 2 as it was but lost the mixed cylinder's gain.
//!
//! Measured (examples/adaptive_compare.rs of commit cc2b691, `AD_MID=1 AD_ONLY=1 ... bench quick` against
//! `AD_NOPOOL=1`; regular 2,000-face meshes, without -> with the pass, the fixed `3.0 h` fit in
//! brackets): on the torus at 2% noise RMS of H 0.0251 -> 0.0167 (0.0171) and of k1 0.0357 ->
//! 0.0171 (0.0228); on the monkey saddle at 2% k1 0.129 -> 0.074 (0.077) but H 0.0705 -> 0.0539
//! (0.0481); the sphere within 2% and the cylinder within 10%. Over the bench's 84 noise and
//! tessellation cells the geometric mean ratio of the RMS of H is 0.881 (45 cells better by
//! more than 2%, 12 worse, the most the clean aspect-3 sphere of 1,000 faces, 1.37x, and the
//! helicoid at 1-10% noise, up to 1.35x) and of k1 0.832 (51 better, 4 worse);
//! docs/accuracy.md has the cells.

use super::radius_fit::RadiusFit;
use crate::{Error, Result};

/// The parameters of the pooled-bias choice (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasPooling {
    /// How many rings of neighbours the slopes are averaged over: 2 (about 19 vertices on a
    /// regular mesh).
    pub rings: usize,
    /// The multiple `c` of the pooled variance subtracted from the squared median slope: 2.
    pub shrink: f64,
    /// How many radii below the chosen one the rule may move to: 2 (each is kept until the
    /// pass, about 220 bytes per radius and vertex; 3 gave the same cells won).
    pub max_down: usize,
    /// Whether the deviator `D` ([`Part::Deviator`]) is pooled and weighed too, besides `H`:
    /// true (the error of the principal curvatures, not of `H` alone, is minimised).
    pub deviator: bool,
    /// Whether the chosen fit's `D` has its pooled bias removed (needs [`BiasPooling::deviator`]):
    /// true.
    pub correct_deviator: bool,
    /// How many radii above the fit chosen for `(k1, k2)` the mean curvature `H` may be taken
    /// from (module docs, "The mean's own radius"; needs [`BiasPooling::deviator`]): 1. 0 turns
    /// it off.
    pub mean_lift: usize,
    /// How many already fitted radii above the chosen one the whole fit may move up to
    /// (module docs, "Reaching up"; needs [`BiasPooling::deviator`]): 1. 0 turns it off.
    pub reach_up: usize,
}

impl BiasPooling {
    /// The defaults: 2 rings, `c = 2`, at most 2 radii down, the deviator on and its bias
    /// removed, `H` from at most 1 radius up, the whole fit at most 1 fitted radius up. Measured on the
    /// bench cells of the module docs (cells where adaptive is at or below every other method,
    /// RMS of H, noise suite of 36 / tessellations of 48; with `H` alone and 3 radii down): `c =
    /// 2` 18 / 12, `c = 1` 18 / 12 and `c = 4` 16 / 11; 1 ring 20 / 13 (but the noise suite's
    /// geometric mean ratio to the fixed fit 0.60 against 0.56) and 3 rings 15 / 10; 1 radius
    /// down 17 / 11 and 2 down 18 / 12; without the pass 13 / 8. With the deviator (the
    /// defaults): 16 / 13 in RMS of H, 20 / 14 in RMS of k1 (14 / 12 with `H` alone).
    pub const DEFAULT: Self = Self {
        rings: 2,
        shrink: 2.0,
        max_down: 2,
        deviator: true,
        correct_deviator: true,
        mean_lift: 1,
        reach_up: 1,
    };

    /// Validated constructor: `rings >= 1`, `shrink >= 0` and finite.
    pub fn new(rings: usize, shrink: f64, max_down: usize) -> Result<Self> {
        if rings == 0 {
            return Err(Error::InvalidParameter {
                name: "rings",
                reason: "must be at least 1".into(),
            });
        }
        if !(shrink.is_finite() && shrink >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "shrink",
                reason: format!("must be finite and >= 0, got {shrink}"),
            });
        }
        Ok(Self {
            rings,
            shrink,
            max_down,
            ..Self::DEFAULT
        })
    }
}

impl BiasPooling {
    /// Sets whether the deviator is pooled too ([`BiasPooling::deviator`]).
    pub fn with_deviator(mut self, on: bool) -> Self {
        self.deviator = on;
        self
    }

    /// Sets how many fitted radii up the whole fit may move ([`BiasPooling::reach_up`]; 0:
    /// off).
    pub fn with_reach_up(mut self, steps: usize) -> Self {
        self.reach_up = steps;
        self
    }

    /// Sets how many radii up `H` may be taken from ([`BiasPooling::mean_lift`]; 0: off).
    pub fn with_mean_lift(mut self, steps: usize) -> Self {
        self.mean_lift = steps;
        self
    }

    /// Sets whether the chosen fit's `D` has its pooled bias removed
    /// ([`BiasPooling::correct_deviator`]).
    pub fn with_deviator_correction(mut self, on: bool) -> Self {
        self.correct_deviator = on;
        self
    }
}

impl Default for BiasPooling {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The frame-invariant part of a fit's shape operator a bias slope is taken of: the mean
/// curvature `H = (a + d) / 2`, or the deviator `D = sqrt(((a - d) / 2)^2 + b^2)` (half the
/// difference of the principal curvatures, `k1 = H + D`, `k2 = H - D`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// `H`, with the standard error `sqrt(se_a^2 + se_d^2) / 2` (the covariance of `a` and `d`
    /// neglected).
    Mean,
    /// `D`, with the standard error of its linearisation,
    /// `s_D^2 = (u / D)^2 (se_a^2 + se_d^2) / 4 + (b / D)^2 se_b^2`, `u = (a - d) / 2`, and at an
    /// umbilic (`D = 0`) the larger of `(se_a^2 + se_d^2) / 4` and `se_b^2`.
    Deviator,
}

impl Part {
    /// The part's value for a fit.
    pub fn value(self, f: &RadiusFit) -> f64 {
        match self {
            Part::Mean => 0.5 * (f.x[0] + f.x[3]),
            Part::Deviator => (0.5 * (f.x[0] - f.x[3])).hypot(f.x[1]),
        }
    }

    /// The part's standard error for a fit; `None` without standard errors.
    pub fn std_err(self, f: &RadiusFit) -> Option<f64> {
        match self {
            Part::Mean => f
                .std_err
                .map(|s| 0.5 * (s[0] * s[0] + s[2] * s[2]).sqrt())
                .filter(|s| s.is_finite()),
            Part::Deviator => {
                let s = f.std_err?;
                let (u, b) = (0.5 * (f.x[0] - f.x[3]), f.x[1]);
                let d = u.hypot(b);
                let (ad, bb) = (0.25 * (s[0] * s[0] + s[2] * s[2]), s[1] * s[1]);
                let var = if d > 0.0 {
                    (u / d).powi(2) * ad + (b / d).powi(2) * bb
                } else {
                    ad.max(bb)
                };
                Some(var.sqrt()).filter(|x| x.is_finite())
            }
        }
    }
}

/// A vertex's bias slope of `H` in `r^2` and its variance (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slope {
    /// `beta_v = (H_K - H_{K-1}) / (r_K^2 - r_{K-1}^2)`.
    pub value: f64,
    /// Its variance.
    pub variance: f64,
}

/// The slope of a [`Part`] over the two largest IRLS fits of a vertex's sequence (module
/// docs); `None` with fewer than two IRLS fits with standard errors, equal radii or a value that
/// is not finite.
pub fn slope_of(fits: &[RadiusFit], part: Part) -> Option<Slope> {
    let mut irls = fits
        .iter()
        .rev()
        .filter(|f| !f.initial && f.std_err.is_some());
    let (large, small) = (irls.next()?, irls.next()?);
    let dr = large.radius * large.radius - small.radius * small.radius;
    let (ss, sl) = (part.std_err(small)?, part.std_err(large)?);
    let variance = (ss * ss - sl * sl).max(0.25 * ss * ss) / (dr * dr);
    let value = (part.value(large) - part.value(small)) / dr;
    (dr > 0.0 && value.is_finite() && variance.is_finite()).then_some(Slope { value, variance })
}

/// The slopes of a vertex and its neighbours pooled (each given with the sign that makes its
/// `H` the centre's): `median` their median `m`, `variance` the mean `V` of their variances,
/// `spread` their own spread about `m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pooled {
    /// The median slope `m`.
    pub median: f64,
    /// The mean of the slopes' variances `V`.
    pub variance: f64,
    /// The spread of the slopes about their median, `1.4826 median |beta_u - m|` (the MAD,
    /// scaled to a normal law's standard deviation).
    pub spread: f64,
}

impl Pooled {
    /// Pools `slopes`; `values` is scratch (its contents are replaced). `None` without any
    /// slope.
    pub fn of(slopes: &[Slope], values: &mut Vec<f64>) -> Option<Self> {
        values.clear();
        values.extend(slopes.iter().map(|s| s.value));
        let median = crate::geometry::median_in_place(values)?;
        let variance = slopes.iter().map(|s| s.variance).sum::<f64>() / slopes.len() as f64;
        values.clear();
        values.extend(slopes.iter().map(|s| (s.value - median).abs()));
        let spread = 1.4826 * crate::geometry::median_in_place(values)?;
        Some(Self {
            median,
            variance,
            spread,
        })
    }

    /// A pessimistic squared bias slope, `m^2 + max(c V, spread^2)`, `c = shrink`: the slope
    /// the pooled median could hide within its noise or within the slopes' own variation over
    /// the rings, for a choice that moves to a larger radius and so must not take more bias
    /// than it can see.
    pub fn squared_bias_upper(&self, shrink: f64) -> f64 {
        self.median * self.median + (shrink * self.variance).max(self.spread * self.spread)
    }

    /// The squared bias slope `b^2 = max(0, m^2 - c V)`, `c = shrink`.
    pub fn squared_bias(&self, shrink: f64) -> f64 {
        (self.median * self.median - shrink * self.variance).max(0.0)
    }

    /// The bias slope for the correction: `m` shrunk by the noise, `m max(0, 1 - c V / m^2)`
    /// (its square is at most [`Pooled::squared_bias`]); 0 when `m = 0`.
    pub fn shrunk(&self, shrink: f64) -> f64 {
        let m = self.median;
        if m == 0.0 {
            return 0.0;
        }
        m * (1.0 - shrink * self.variance / (m * m)).max(0.0)
    }
}

/// The shape-operator entries `(a, b, d)` of fit `f` at radius `r` with the bias slopes
/// `mean` (of `H`) and `deviator` (of `D`) removed: `H' = H - mean r^2`,
/// `D' = max(0, D - deviator r^2)`, and the same principal directions, i.e.
/// `(a', b', d') = (H' + t u, t b, H' - t u)` with `u = (a - d) / 2`, `t = D' / D` (`t = 0` at
/// an umbilic).
pub fn corrected(f: &RadiusFit, mean: f64, deviator: f64) -> [f64; 3] {
    let r2 = f.radius * f.radius;
    let (a, b, d) = (f.x[0], f.x[1], f.x[3]);
    let h = 0.5 * (a + d) - mean * r2;
    let u = 0.5 * (a - d);
    let dev = u.hypot(b);
    let t = if dev > 0.0 {
        (dev - deviator * r2).max(0.0) / dev
    } else {
        0.0
    };
    [h + t * u, t * b, h - t * u]
}

/// The fit of least estimated mean squared error among `chosen` and the IRLS fits below it (at
/// most `max_down` steps) that agree with it by `agree`: the sum over `parts` `(part, b2)` of
/// `b2 r_k^4 + s_k^2` (the part's squared bias slope and its standard error at the fit);
/// `chosen` itself when it has no standard error or is the initial candidate.
pub fn least_error(
    fits: &[RadiusFit],
    chosen: usize,
    parts: &[(Part, f64)],
    max_down: usize,
    agree: impl Fn(&RadiusFit, &RadiusFit) -> bool,
) -> usize {
    if fits[chosen].initial {
        return chosen;
    }
    least_in(
        fits,
        chosen,
        chosen.saturating_sub(max_down)..chosen,
        estimated_mse(parts),
        agree,
    )
}

/// A fit's estimated mean squared error over `parts` `(part, b2)`: the sum of
/// `b2 r^4 + s^2`, the part's squared bias slope at the fit's radius and its standard error;
/// `None` without a standard error.
fn estimated_mse(parts: &[(Part, f64)]) -> impl Fn(&RadiusFit) -> Option<f64> + '_ {
    move |f| {
        parts.iter().try_fold(0.0, |acc, &(part, b2)| {
            part.std_err(f).map(|s| acc + b2 * f.radius.powi(4) + s * s)
        })
    }
}

/// The fit of least `mse` among `base` and the IRLS fits of `range` that agree with
/// `fits[base]`; `base` when `mse(fits[base])` is `None` or none is smaller.
fn least_in(
    fits: &[RadiusFit],
    base: usize,
    range: std::ops::Range<usize>,
    mse: impl Fn(&RadiusFit) -> Option<f64>,
    agree: impl Fn(&RadiusFit, &RadiusFit) -> bool,
) -> usize {
    let b = &fits[base];
    let Some(mut best_mse) = mse(b) else {
        return base;
    };
    let mut best = base;
    for k in range.filter(|&k| k < fits.len()) {
        let f = &fits[k];
        if f.initial || !agree(b, f) {
            continue;
        }
        if let Some(m) = mse(f).filter(|&m| m < best_mse) {
            best_mse = m;
            best = k;
        }
    }
    best
}

/// The fit the pass reaches up to ("Reaching up"): among `from` and the IRLS fits after it in
/// `fits` (the fitted radii above the chosen one) that agree with `fits[from]` by `agree`, the
/// one of least `sum over parts (b2_upper r_k^4 + s_k^2)`, with the pessimistic squared bias
/// slopes `b2_upper` of [`Pooled::squared_bias_upper`]; `from` when none is better or
/// `fits[from]` lacks a standard error.
pub fn least_error_above(
    fits: &[RadiusFit],
    from: usize,
    parts_upper: &[(Part, f64)],
    agree: impl Fn(&RadiusFit, &RadiusFit) -> bool,
) -> usize {
    least_in(
        fits,
        from,
        from + 1..fits.len(),
        estimated_mse(parts_upper),
        agree,
    )
}

/// The fit `H` is taken from ("The mean's own radius"): among `from` and the IRLS fits at
/// most `max_up` steps above it that agree with `fits[from]` by `agree`, the one of least
/// `b2_upper r_k^4 + s_H,k^2` ([`Pooled::squared_bias_upper`], [`Part::Mean`]'s standard
/// error); `from` itself when none is better or `fits[from]` has no standard error.
pub fn least_mean_error_above(
    fits: &[RadiusFit],
    from: usize,
    max_up: usize,
    b2_upper: f64,
    agree: impl Fn(&RadiusFit, &RadiusFit) -> bool,
) -> usize {
    let mse = |f: &RadiusFit| {
        Part::Mean
            .std_err(f)
            .map(|s| b2_upper * f.radius.powi(4) + s * s)
    };
    least_in(fits, from, from + 1..from + 1 + max_up, mse, agree)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`Pooled::squared_bias`] of [`Pooled::of`] the slopes.
    fn pooled_squared_slope(slopes: &[Slope], shrink: f64, v: &mut Vec<f64>) -> Option<f64> {
        Pooled::of(slopes, v).map(|p| p.squared_bias(shrink))
    }

    /// [`Pooled::shrunk`] of [`Pooled::of`] the slopes.
    fn pooled_slope(slopes: &[Slope], shrink: f64, v: &mut Vec<f64>) -> Option<f64> {
        Pooled::of(slopes, v).map(|p| p.shrunk(shrink))
    }

    fn fit(radius: f64, h: f64, se: f64, initial: bool) -> RadiusFit {
        RadiusFit {
            factor: radius,
            radius,
            x: [h, 0.0, 0.0, h, 0.0],
            std_err: Some([se, se, se]),
            sigma: 0.1,
            samples: 100,
            initial,
        }
    }

    #[test]
    fn the_slope_of_a_quadratic_bias_is_recovered() {
        // H(r) = 1 + 0.01 r^2 at r = 1.5, 2.25, 3.375, 5.0625: the slope is 0.01 exactly
        let fits: Vec<_> = [1.5f64, 2.25, 3.375, 5.0625]
            .iter()
            .map(|&r| fit(r, 1.0 + 0.01 * r * r, 0.1 / r, false))
            .collect();
        let s = slope_of(&fits, Part::Mean).unwrap();
        assert!((s.value - 0.01).abs() < 1e-12, "{s:?}");
        // se of H: sqrt(2) se / 2; variance (s3^2 - s4^2) / dr^2
        let sh = |r: f64| 0.5 * 2f64.sqrt() * 0.1 / r;
        let dr = 5.0625f64.powi(2) - 3.375f64.powi(2);
        let want = (sh(3.375).powi(2) - sh(5.0625).powi(2)) / (dr * dr);
        assert!((s.variance - want).abs() < 1e-15 * want.max(1.0));
        // the initial candidate is not an IRLS fit and is skipped
        let mut with_init = vec![fit(1.0, 5.0, 0.01, true)];
        with_init.extend(fits.iter().copied());
        assert_eq!(slope_of(&with_init, Part::Mean), Some(s));
        assert_eq!(slope_of(&fits[..1], Part::Mean), None);
    }

    #[test]
    fn the_deviator_is_half_the_principal_difference_with_its_linearised_error() {
        // a = 3, b = 0, d = 1: k1 = 3, k2 = 1, D = 1; se (0.2, 0.1, 0.2): s_D^2 = (se_a^2 +
        // se_d^2) / 4 = 0.02
        let mut f = fit(1.0, 0.0, 0.0, false);
        f.x = [3.0, 0.0, 0.0, 1.0, 0.0];
        f.std_err = Some([0.2, 0.1, 0.2]);
        assert!((Part::Deviator.value(&f) - 1.0).abs() < 1e-15);
        assert!((Part::Deviator.std_err(&f).unwrap() - 0.02f64.sqrt()).abs() < 1e-15);
        assert!((Part::Mean.value(&f) - 2.0).abs() < 1e-15);
        // a pure twist b = 1: D = 1 and only se_b enters
        f.x = [0.0, 1.0, 0.0, 0.0, 0.0];
        assert!((Part::Deviator.std_err(&f).unwrap() - 0.1).abs() < 1e-15);
        // an umbilic: the larger of the two error terms
        f.x = [1.0, 0.0, 0.0, 1.0, 0.0];
        assert_eq!(Part::Deviator.value(&f), 0.0);
        assert!((Part::Deviator.std_err(&f).unwrap() - 0.02f64.sqrt()).abs() < 1e-15);
        // a deviator bias moves the choice where H alone would not: fits of equal H and
        // errors 0.04, 0.02 (per part) at r = 2, 3; b_D = 0.005 per r^2
        let fits: Vec<_> = [(2.0, 0.04), (3.0, 0.02)]
            .iter()
            .map(|&(r, se)| fit(r, 1.0, se * 2f64.sqrt(), false))
            .collect();
        let all = |_: &RadiusFit, _: &RadiusFit| true;
        assert_eq!(least_error(&fits, 1, &[(Part::Mean, 0.0)], 2, all), 1);
        // b_D = 0.005: MSE at r = 3 0.002025 (D's bias) + 0.0004 + 0.0008 (the errors of H and
        // of D; these fits are umbilics, where D's error is sqrt(2) times H's), at r = 2 0.0004
        // + 0.0016 + 0.0032: r = 3 stays; b_D = 0.01: 0.0081 + 0.0012 against 0.0016 + 0.0048
        let parts = [(Part::Mean, 0.0), (Part::Deviator, 0.005f64.powi(2))];
        assert_eq!(least_error(&fits, 1, &parts, 2, all), 1);
        let parts = [(Part::Mean, 0.0), (Part::Deviator, 0.01f64.powi(2))];
        assert_eq!(least_error(&fits, 1, &parts, 2, all), 0);
    }

    #[test]
    fn pooling_subtracts_the_noise_before_counting_a_bias() {
        let s = |value, variance| Slope { value, variance };
        let mut scratch = Vec::new();
        let mut pool = |v: &[Slope]| pooled_squared_slope(v, 2.0, &mut scratch);
        // a median slope of 0.1 with variance 0.001: b^2 = 0.01 - 2 * 0.001
        let b2 = pool(&[s(0.05, 0.001), s(0.1, 0.001), s(0.15, 0.001)]).unwrap();
        assert!((b2 - 0.008).abs() < 1e-15);
        // slopes of opposite signs cancel: no bias
        assert_eq!(pool(&[s(0.1, 0.001), s(-0.1, 0.001)]).unwrap(), 0.0);
        // a slope within its noise counts for nothing
        assert_eq!(pool(&[s(0.03, 0.001)]).unwrap(), 0.0);
        // a minority of wild slopes (neighbours whose support holds a crease) does not move the
        // median: three at 0.1 and two wild ones give 0.1, where the mean would be 1.3
        let wild = [
            s(5.0, 0.001),
            s(0.1, 0.001),
            s(0.1, 0.001),
            s(0.1, 0.001),
            s(1.2, 0.001),
        ];
        assert!((pool(&wild).unwrap() - 0.008).abs() < 1e-15);
        assert_eq!(pool(&[]), None);
    }

    #[test]
    fn the_upper_bias_counts_the_noise_or_the_slopes_own_spread() {
        let s = |value, variance| Slope { value, variance };
        let mut v = Vec::new();
        // slopes 0.1 +- 0.005 with variance 0.0001: spread 1.4826 * 0.005, below sqrt(2 V)
        let p = Pooled::of(&[s(0.095, 1e-4), s(0.1, 1e-4), s(0.105, 1e-4)], &mut v).unwrap();
        assert!((p.spread - 1.4826 * 0.005).abs() < 1e-12, "{p:?}");
        assert!((p.squared_bias_upper(2.0) - (0.01 + 2e-4)).abs() < 1e-15);
        // the same median with the slopes spread by 0.5 (a bias that varies over the rings,
        // as on noise-free meshes, where the standard errors do not see it): the spread counts
        let p = Pooled::of(&[s(-0.4, 1e-4), s(0.1, 1e-4), s(0.6, 1e-4)], &mut v).unwrap();
        assert!((p.median - 0.1).abs() < 1e-15);
        let want = 0.01 + (1.4826f64 * 0.5).powi(2);
        assert!((p.squared_bias_upper(2.0) - want).abs() < 1e-12);
        // never below the shrunk bias the downward choice uses
        assert!(p.squared_bias_upper(2.0) >= p.squared_bias(2.0));
    }

    #[test]
    fn the_mean_moves_up_only_where_the_upper_bias_allows_and_one_step_at_most() {
        // H errors 0.04, 0.02, 0.01 at r = 1, 2, 3 (per entry sqrt(2) times that)
        let fits: Vec<_> = [(1.0, 0.04), (2.0, 0.02), (3.0, 0.01)]
            .iter()
            .map(|&(r, se)| fit(r, 1.0, se * 2f64.sqrt(), false))
            .collect();
        let all = |_: &RadiusFit, _: &RadiusFit| true;
        // no bias: one step up, not two
        assert_eq!(least_mean_error_above(&fits, 0, 1, 0.0, all), 1);
        assert_eq!(least_mean_error_above(&fits, 0, 2, 0.0, all), 2);
        assert_eq!(least_mean_error_above(&fits, 0, 0, 0.0, all), 0);
        // MSE b^2 r^4 + s^2: b^2 = 5e-5 gives 5e-5 + 1.6e-3 at r = 1 and 8e-4 + 4e-4 at r = 2:
        // up; b^2 = 1e-4 gives 1.7e-3 against 1.6e-3 + 4e-4: stays
        assert_eq!(least_mean_error_above(&fits, 0, 1, 5e-5, all), 1);
        assert_eq!(least_mean_error_above(&fits, 0, 1, 1e-4, all), 0);
        // a fit that does not agree, the initial candidate, or a base without errors: stays
        let none = |_: &RadiusFit, _: &RadiusFit| false;
        assert_eq!(least_mean_error_above(&fits, 0, 1, 0.0, none), 0);
        let mut with_init = fits.clone();
        with_init[1].initial = true;
        assert_eq!(least_mean_error_above(&with_init, 0, 1, 0.0, all), 0);
        let mut no_se = fits.clone();
        no_se[0].std_err = None;
        assert_eq!(least_mean_error_above(&no_se, 0, 1, 0.0, all), 0);
        // from the top there is nothing above
        assert_eq!(least_mean_error_above(&fits, 2, 1, 0.0, all), 2);
    }

    #[test]
    fn reaching_up_takes_the_larger_fit_only_where_the_upper_bias_allows() {
        // errors per part 0.08 and 0.01 at r = 1, 2 (the chosen one and the fitted one above)
        let fits: Vec<_> = [(1.0, 0.08), (2.0, 0.01)]
            .iter()
            .map(|&(r, se)| fit(r, 1.0, se * 2f64.sqrt(), false))
            .collect();
        let all = |_: &RadiusFit, _: &RadiusFit| true;
        // these fits are umbilics, where D's error is sqrt(2) times H's: the errors sum to
        // 3 x 0.0064 = 0.0192 at r = 1 and 3 x 0.0001 = 0.0003 at r = 2
        let none = [(Part::Mean, 0.0), (Part::Deviator, 0.0)];
        assert_eq!(least_error_above(&fits, 0, &none, all), 1);
        // H's b^2 = 1e-3: 0.0202 against 0.0163, up; 2e-3: 0.0212 against 0.0323, stays
        let biased = |b2| [(Part::Mean, b2), (Part::Deviator, 0.0)];
        assert_eq!(least_error_above(&fits, 0, &biased(1e-3), all), 1);
        assert_eq!(least_error_above(&fits, 0, &biased(2e-3), all), 0);
        // the deviator's bias counts alike
        let biased_d = [(Part::Mean, 0.0), (Part::Deviator, 2e-3)];
        assert_eq!(least_error_above(&fits, 0, &biased_d, all), 0);
        // a fit that disagrees, or nothing above: stays
        let never = |_: &RadiusFit, _: &RadiusFit| false;
        assert_eq!(least_error_above(&fits, 0, &none, never), 0);
        assert_eq!(least_error_above(&fits[..1], 0, &none, all), 0);
    }

    #[test]
    fn the_choice_trades_the_pooled_bias_against_the_standard_error() {
        // errors 0.08, 0.04, 0.02, 0.01 at r = 1, 2, 3, 4
        let fits: Vec<_> = [(1.0, 0.08), (2.0, 0.04), (3.0, 0.02), (4.0, 0.01)]
            .iter()
            .map(|&(r, se)| fit(r, 1.0, se * 2f64.sqrt(), false))
            .collect();
        let all = |_: &RadiusFit, _: &RadiusFit| true;
        // no bias: the largest stays
        assert_eq!(least_error(&fits, 3, &[(Part::Mean, 0.0)], 3, all), 3);
        // b = 0.002 per r^2: MSE 0.001024 + 0.0001 at r = 4, 0.000324 + 0.0004 at r = 3,
        // 0.000064 + 0.0016 at r = 2
        assert_eq!(
            least_error(&fits, 3, &[(Part::Mean, 0.002f64.powi(2))], 3, all),
            2
        );
        // a large bias, b = 0.01: down to r = 2 (MSE 0.0016 + 0.0016, against 0.0001 + 0.0064
        // at r = 1 and 0.0081 + 0.0004 at r = 3), only as far as max_down allows
        assert_eq!(
            least_error(&fits, 3, &[(Part::Mean, 0.01f64.powi(2))], 3, all),
            1
        );
        assert_eq!(
            least_error(&fits, 3, &[(Part::Mean, 0.01f64.powi(2))], 1, all),
            2
        );
        // fits that disagree with the chosen one are not candidates
        let none = |_: &RadiusFit, _: &RadiusFit| false;
        assert_eq!(
            least_error(&fits, 3, &[(Part::Mean, 0.01f64.powi(2))], 3, none),
            3
        );
        // nor is the initial candidate (r = 2 here: the next best is r = 1), and a chosen
        // initial candidate stays
        let mut with_init = fits.clone();
        with_init[1].initial = true;
        assert_eq!(
            least_error(&with_init, 3, &[(Part::Mean, 0.01f64.powi(2))], 3, all),
            0
        );
        assert_eq!(least_error(&with_init, 1, &[(Part::Mean, 1.0)], 3, all), 1);
    }

    /// The correction on a known bias: a fit whose `D` is `D0 + s r^2` and whose `H` is
    /// `H0 + m r^2` comes back to `(H0, D0)` with its principal directions kept; a slope larger
    /// than `D / r^2` clamps `D` at 0 (an umbilic, `b = 0`), and a zero slope changes nothing.
    #[test]
    fn the_correction_removes_a_known_bias_and_keeps_the_directions() {
        let (h0, d0, m, sd, r) = (0.7, 0.3, 0.01, 0.02, 2.5);
        let (h, d) = (h0 + m * r * r, d0 + sd * r * r);
        // principal direction at 30 degrees: u = D cos 60, b = D sin 60
        let (c, s) = (60f64.to_radians().cos(), 60f64.to_radians().sin());
        let mut f = fit(r, 0.0, 0.01, false);
        f.x = [h + d * c, d * s, 0.0, h - d * c, 0.0];
        let [a, b, dd] = corrected(&f, m, sd);
        assert!((0.5 * (a + dd) - h0).abs() < 1e-12);
        assert!(((0.5 * (a - dd)).hypot(b) - d0).abs() < 1e-12);
        assert!(
            (b / (0.5 * (a - dd)) - s / c).abs() < 1e-12,
            "direction kept"
        );
        let [a, b, dd] = corrected(&f, 0.0, 1.0);
        assert!((a - h).abs() < 1e-12 && (dd - h).abs() < 1e-12 && b == 0.0);
        let same = corrected(&f, 0.0, 0.0);
        assert_eq!(same, [f.x[0], f.x[1], f.x[3]]);
    }

    /// The pooled slope is the median shrunk by the noise: `m (1 - c V / m^2)`, 0 once the
    /// noise reaches `m^2 / c`, and its square never above `pooled_squared_slope`'s `b^2`.
    #[test]
    fn the_pooled_slope_is_the_shrunk_median() {
        let sl = |value: f64, variance: f64| Slope { value, variance };
        let slopes = [
            sl(0.010, 1e-5),
            sl(0.012, 1e-5),
            sl(0.5, 1e-5),
            sl(0.011, 1e-5),
        ];
        let mut v = Vec::new();
        let m: f64 = 0.0115; // the median of 0.010, 0.011, 0.012, 0.5
        let got = pooled_slope(&slopes, 0.5, &mut v).unwrap();
        assert!(
            (got - m * (1.0 - 0.5 * 1e-5 / (m * m))).abs() < 1e-15,
            "{got}"
        );
        let b2 = pooled_squared_slope(&slopes, 0.5, &mut v).unwrap();
        assert!(got * got <= b2);
        assert_eq!(pooled_slope(&slopes, 1e3, &mut v), Some(0.0));
        assert_eq!(pooled_slope(&[], 2.0, &mut v), None);
    }
}
