//! Support selection for the robust fit: which support radius (or radii) the M-estimation fits
//! at each vertex, and which of those fits it returns.
//!
//! The thesis (ch. 5) fits one support of `3.0 x h` (`h` the mean distance to the `K = 6`
//! nearest points): [`Fixed`]. A fixed radius is a fixed trade between bias (curvature varies
//! across the support; the normals' discretisation error grows with distance) and variance
//! (noise averages down with the number of points). [`Adaptive`] makes that trade per vertex
//! from the fit's own statistics, with the intersection of confidence intervals (ICI) rule of
//! Katkovnik (a form of Lepski's method):
//!
//! * candidate 0 is the initial estimate itself (the one-ring least-squares fit of thesis ch. 4
//!   on meshes, the `K`-nearest fit on clouds; [`SupportSelector::uses_initial`]), so that where
//!   nothing larger is consistent with it (clean meshes) the rule can keep it. It is a
//!   candidate only where it is the smallest support: not where its ring reaches beyond the
//!   first radius `f_0 h` (sliver rings of polar tessellations, whose long edges make the ring
//!   wider than the ball), and not where the spacing is noise-anchored (below). Its standard
//!   errors use the larger of the vertex's noise scale and its own residual scale: a sliver
//!   ring's normals are noisier than the supports' median sample. A ring wider than the first
//!   radius stays a candidate where the mesh shows no noise at all (the noise anchor's mesh
//!   noise is 0, [`crate::neighborhood::AnchoredSpacing::mesh_noise`]; it is also 0, not
//!   estimated, on a mesh with no vertex denser than half the median spacing, where the anchor
//!   has nothing to do and the rule does not apply either): on a clean UV sphere
//!   its fit is the most accurate at the sliver rings by the poles (RMS of H 0.0150, against
//!   0.0358 without it). Measured on the density suite (5,000 faces, one seed, RMS of H, with
//!   the noise anchor): the own scale takes the polar sphere at 0.5% noise from 0.113 to
//!   0.011; the order rule takes the polar cylinder at 1% from 0.379 to 0.019 and the polar
//!   monkey saddle at 0.5% from 0.294 to 0.046;
//! * then fit robustly on a geometric sequence of radii `r_k = f_0 q^k h`, `k = 0..m` (defaults
//!   `f_0 = 1.5`, about the one-ring on regular meshes; `q = 1.5`; `m + 1 = 4` radii, cap
//!   `5.06 h`), each radius starting IRLS from the previous radius's solution;
//! * for each fit, a confidence interval `[θ_k - Γ s_k(θ), θ_k + Γ s_k(θ)]` for each entry `θ`
//!   of the shape operator `(a, b, d)`, with `s_k` the standard error of the fit
//!   ([`fit_standard_errors`]) at one noise scale per vertex (below);
//! * keep the largest `k` for which the intervals of radii `0..=k` still have a common point for
//!   every entry; stop fitting at the first radius where they do not.
//!
//! Why it works: while the bias is below the standard error the estimates of successive radii
//! agree within their (shrinking) intervals; when the bias of a larger radius exceeds its
//! interval, the intersection empties. Katkovnik, "A new method for varying adaptive bandwidth
//! selection", IEEE Trans. Signal Processing 47(9), 1999, and Katkovnik, Egiazarian, Astola,
//! "Local Approximation Techniques in Signal and Image Processing", SPIE 2006, ch. 6; Lepski,
//! Mammen, Spokoiny, Ann. Statist. 25(3), 1997.
//!
//! # The selection, in steps
//!
//! [`Adaptive`]'s [`SupportSelector::decide`] runs after every radius from the noise
//! step on ([`crate::curvature::m_estimation`], "The algorithm", step 6), on the candidates so
//! far (the initial candidate and the IRLS fits, in increasing radius):
//!
//! 1. **ICI** ([`Adaptive::ici`]): the largest `k` whose intervals `θ ± Γ s` of the fits
//!    `0..=k` intersect for every entry of `(a, b, d)`, with `Γ` = [`Adaptive::DEFAULT_GAMMA`]
//!    = 4 ("Γ" below: at 20% noise the torus's p99 of `|dH|` is 1.13 / 0.50 at `Γ` = 2.5 / 3,
//!    0.18 at 4; examples/adaptive_compare.rs of commit cc2b691).
//! 2. **Scale jump** ([`Adaptive::scale_jump`]): the ICI also stops before a radius whose IRLS
//!    scale exceeds [`Adaptive::JUMP`] = 3 times the previous fit's, from
//!    [`Adaptive::JUMP_MIN_SAMPLES`] = 200 samples (941b07b: the capped cylinder's row-1
//!    `|k2|` 0.29 -> 0.049).
//! 3. **Consensus** ([`Adaptive::consensus`]): where the ICI keeps the initial candidate and it
//!    is the smallest support, IRLS radii that agree with each other and fit better overrule
//!    it, within [`Adaptive::CONSENSUS_MIN_RATIO`] and [`Adaptive::CONSENSUS_MAX_RATIO`]
//!    (941b07b: chamfered box ring-1 mean `|k1|` at 2% noise 0.324 -> 0.139; c83b17a: with the
//!    smallest-support condition the clean polar helicoid of 800 faces has RMS of H 0.183,
//!    without it 0.273).
//! 4. **Guard** ([`Adaptive::guard`]): an IRLS choice that agrees with no other fitted radius
//!    is replaced by the other fit of the smallest largest standard error, flagged
//!    [`crate::field::Status::Fallback`] (4b08449; `git log` holds no figure of its own).
//! 5. **Top-down consensus** ([`Adaptive::top_consensus`], in `decide_with_top`): where the
//!    rule stopped at a small fit but the largest fits agree with each other, are more precise
//!    and fit better, the largest wins; while the largest fit so far has the smaller residual
//!    scale, the next radius is fitted so that two large fits can be compared (559fd0f:
//!    chamfered box at 2% ring-1 mean `|k1|` 0.139 -> 0.110; a65b613: noisy 2,000-face
//!    cylinder RMS of H 2.8x lower at 1-10% noise; a42e716: for the initial candidate also
//!    where it agrees with the largest fit).
//! 6. **Stop or continue**: the choice is returned ([`Decision::Select`], or
//!    [`Decision::Fallback`] from the guard) unless it is the largest fit so far and radii
//!    remain ([`Decision::Continue`]).
//!
//! After the decision the M-estimation runs the local checks ([`Adaptive::recheck_rule`],
//! [`Adaptive::recheck_down_rule`]; "Creases" below) and, once every vertex is fitted, the
//! pooled-bias pass ([`super::bias_pool`]; "The pooled bias" below).
//!
//! **Γ.** The ICI literature takes `Γ` as a normal-quantile-like threshold between about 1 and 3
//! (larger `Γ` smooths more) when the standard errors are exact. Ours are a model (per-point
//! Gaussian normal noise, [`fit_standard_errors`]) that underestimates the spread at high noise,
//! where position noise also moves the distance vectors and neighbouring normals share faces.
//! [`Adaptive::DEFAULT_GAMMA`] = 4.0 was chosen by measurement (examples/adaptive_compare.rs of commit cc2b691, regular
//! meshes of the six surfaces with about 5,000 faces at 20% noise): with `Γ = 2.5` and 3 too many
//! vertices stop at the small radii (torus p99 of `|dH|` 1.13 / 0.50 against 0.18 at `Γ = 4`).
//!
//! **The pooled bias.** With `Γ = 4` the intervals are wide at 1-10% noise and a bias of
//! several standard errors passes. After every vertex is fitted, [`super::bias_pool`] estimates
//! each vertex's bias from the slope of `H` across its two largest fits, pooled (by the median)
//! over its 2-ring, and moves the choice down to the radius of least estimated mean squared
//! error ([`SupportSelector::bias_pooling`], on in [`Adaptive::DEFAULT`]).
//!
//! **The noise scale.** Each fit's own IRLS scale is noise plus the quadratic model's misfit,
//! which grows as `r^2`; on a clean mesh it is all misfit, so it made large radii look
//! uncertain where they are merely biased and the rule chose them (clean meshes 4-27x worse than
//! the one-ring fit). The standard errors of every candidate now use one scale per vertex:
//! [`noise_scale`] (the residual scale of a model two orders higher, 14 unknowns) on the samples
//! of steps 1 and 2 (`2.25 h` and `3.375 h`, enough points for 14 unknowns), combined by
//! [`extrapolated_noise`], which removes the remaining `O(r^3)` misfit where the two disagree as
//! misfit does and keeps the outer scale where they agree as noise does. Measured (regular
//! meshes of 5,000 faces, one seed; RMS of H, adaptive / one-ring / fixed): clean sphere 0.0150
//! / 0.0151 / 0.0150, cylinder exact, torus 0.0038 / 0.0033 / 0.0059, monkey saddle 0.0069 /
//! 0.0024 / 0.015, elliptic cone 0.16 / 0.041 / 0.50, helicoid 0.0029 / 0.0004 / 0.0023; at 20%
//! noise p99 of `|dH|` torus 0.18, cylinder 0.27, saddle 0.67, helicoid 0.33, each below every
//! other method (the best other: 0.26, 0.65, 1.02, 0.34; with [`Adaptive::MIN_SAMPLES`]). The scale from step 2 alone gives the
//! same 20%-noise figures with clean meshes 1.2-11x the one-ring fit; from the first radius
//! alone (about 10 points for the unknowns) it is underestimated at 20% noise (torus p99 1.39).
//! [`SupportKind::Adaptive`] is the estimator's default; [`SupportKind::Fixed`] keeps the
//! thesis's rule one option away (docs/accuracy.md).
//!
//! **The noise-anchored spacing** ([`SupportSelector::noise_anchor`],
//! [`crate::neighborhood::anchor`]): where a vertex is much denser than the mesh and the local
//! noise exceeds a tenth of its spacing (the poles of polar tessellations under noise sized by
//! the median edge), the spacing `h` of the ladder is raised to ten times the noise (at most
//! the median spacing) and the vertex normal is replaced by a robust jet's at twice the median
//! spacing. Measured on the density suite (5,000 faces, one seed, RMS of H, before / after):
//! polar sphere at 5% noise 0.909 -> 0.048, torus at 2% 0.294 -> 0.031, cylinder at 5% 3.45
//! -> 0.123, monkey saddle at 2% 1.995 -> 0.061, elliptic cone at 1% 1.158 -> 0.349, helicoid
//! at 2% 1.319 -> 0.041 (docs/accuracy.md, density suite); on the clean tessellation suite no
//! cell moves by more than 10% (the cap by the mesh's own noise keeps a clean cone's apex out).
//!
//! **The gross-error guard** (issue 8 item 2), part of [`Adaptive`]: see [`Adaptive::guard`].
//!
//! **Outlier normals** (issue 8 item 2): the thesis prunes every point whose normal,
//! or one of whose incident face normals, is more than 90 degrees from the centre's (§5.1). At
//! 20% noise on the UV sphere's polar rows (sliver faces) noise flips faces and tilts vertex
//! normals, and that rule removed nearly every point of those vertices' regions: no radius had
//! the 28 samples a fit needs, the one-ring fit was returned, and its `|dH|` reached 25 (p99
//! 2.0-7.3 over five seeds, against 0.9-1.2 for the best other method). [`Adaptive`] gathers
//! with [`crate::neighborhood::SupportOptions::robust_normals`] ([`Adaptive::robust_normals`],
//! on): a face counts only when it agrees with its own vertex's normal, and a centre normal
//! more than 45 degrees from its core's mean is replaced by that mean (the initial estimate
//! then comes from the centre's pairs with its core, since the one-ring fit would use the
//! outlier). Measured in docs/accuracy.md (adaptive section, "Outlier normals").
//!
//! **Creases** (issue 8 item 3): six rules keep a crease out of the chosen fit. The robust
//! consensus ([`Adaptive::consensus`]): where the ICI rule would keep the one-ring candidate but
//! the IRLS radii agree with each other and the one-ring fit's own residuals are the larger, the
//! one-ring holds an outlier (a crease vertex) and the IRLS radii win. The scale jump
//! ([`Adaptive::scale_jump`]): the sequence stops before a radius whose IRLS scale jumps by more
//! than a smooth surface's misfit can grow, the sign of a crease entering the support. The
//! top-down consensus ([`Adaptive::top_consensus`]): where the rule stops at a small fit but the
//! largest fits agree with each other, are more precise and fit their samples better, the small
//! fit holds the crease vertex as too large a share of its points, and the largest wins. And the
//! noise scale no longer collapses to 0 when a crease enters its outer support
//! ([`MISFIT_EXPONENT_MAX`]). And the local check ([`Adaptive::recheck_rule`]):
//! once the choice is made, a larger, at least as precise fit replaces it when it explains the
//! chosen fit's own centre pairs at less than half the chosen fit's median residual, as where
//! the small fits bent to a crease vertex and no two large fits agreed; its downward half
//! ([`Adaptive::recheck_down_rule`]) returns a smaller fit where the chosen one's IRLS scale
//! has grown tenfold and the smallest fit explains its own pairs over three times better, as
//! where a noise-free crease entered the large supports. Measured
//! on the chamfered box of [`crate::synthetic::ChamferedBox`] and the capped cylinder of thesis
//! Fig. 5.6 (docs/accuracy.md, adaptive section).

pub use super::radius_fit::RadiusFit;
use crate::error::{Error, Result};
use crate::simd::Simd;

/// What a [`SupportSelector`] decides after a radius has been fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decision {
    /// Fit the next radius.
    Continue,
    /// Return fit `index` (an index into the fits seen so far).
    Select(usize),
    /// Return fit `index`, flagged as a fallback ([`crate::field::Status::Fallback`]): the guard
    /// rejected the estimate the rule would have chosen.
    Fallback(usize),
}

/// Which support radii the robust fit uses and which fit it returns (see the module docs).
///
/// The M-estimation gathers one neighbourhood at the largest factor, takes the subset for each
/// smaller radius, fits the radii in increasing order (each starting from the previous
/// solution), and calls [`SupportSelector::decide`] after each fit.
pub trait SupportSelector: Send + Sync {
    /// The number of radii (at least 1).
    fn steps(&self) -> usize;

    /// The support factor (radius / `h`) of step `k < steps()`, increasing in `k`; `base` is the
    /// estimator's own factor ([`crate::neighborhood::SupportOptions::factor`]).
    fn factor(&self, k: usize, base: f64) -> f64;

    /// Whether [`RadiusFit::std_err`] is needed (costs one pass over the samples per radius).
    fn needs_statistics(&self) -> bool {
        false
    }

    /// Whether the initial estimate (the one-ring fit of thesis ch. 4 on meshes, the `K`-nearest
    /// fit on clouds) enters the sequence as candidate 0, before the first radius, with standard
    /// errors from its own least-squares residuals ([`initial_standard_errors`]). Default false.
    fn uses_initial(&self) -> bool {
        false
    }

    /// The step `k` whose samples (with those of step `k - 1`, when `k > 0`) estimate the
    /// misfit-free noise scale of [`noise_scale`] and [`extrapolated_noise`], used for the
    /// standard errors of every fit (and of the initial candidate) instead of each fit's own
    /// IRLS scale. The fits before step `k` are rescaled once it is known (the errors are linear
    /// in the scale) and [`SupportSelector::decide`] is called from step `k` on. `None` (the
    /// default): each fit's own scale.
    fn noise_step(&self) -> Option<usize> {
        None
    }

    /// The fewest samples a candidate needs (radii with fewer are skipped, so that on coarse
    /// or distorted regions the sequence grows until enough points are in the support). Default
    /// 3 (6 equations for the 5 unknowns).
    fn min_samples(&self) -> usize {
        3
    }

    /// The fewest samples the initial candidate needs ([`SupportSelector::uses_initial`]).
    /// Default 3.
    fn min_initial_samples(&self) -> usize {
        3
    }

    /// The most samples a fit may use: when a radius's sampler gives more, they are thinned
    /// deterministically to about this many ([`thin_samples`](crate::fit::thin_samples)). Default `None` (no limit).
    fn sample_budget(&self) -> Option<usize> {
        None
    }

    /// A spacing floor, as a fraction `c` of the median spacing `h` over the mesh or cloud:
    /// every centre's region is gathered out to at least `factor(steps - 1) c median(h)`, and
    /// its sequence of radii `factor(k) h` continues past [`SupportSelector::steps`] until it
    /// reaches that radius (by at most 4 more). `None` (the default): no floor.
    fn spacing_floor(&self) -> Option<f64> {
        None
    }

    /// The pooled-bias second look at the chosen radius ([`super::bias_pool`]): after every
    /// vertex has been fitted, the choice may move down to a smaller radius where the bias
    /// pooled over the neighbouring vertices outweighs the variance saved. `None` (the
    /// default): the decision stands.
    fn bias_pooling(&self) -> Option<super::bias_pool::BiasPooling> {
        None
    }

    /// The noise-anchored spacing ([`crate::neighborhood::anchor`]): where the local noise
    /// exceeds the local spacing, the support is sized from the noise and the normals are the
    /// jets' at the mesh's scale. `None` (the default): the spacing alone.
    fn noise_anchor(&self) -> Option<crate::neighborhood::NoiseAnchor> {
        None
    }

    /// The IRLS tolerance for this selector's fits, when looser than the estimator's own
    /// ([`crate::curvature::MEstimation::with_tol`]): the fits use `max(tol, this)`. `None`
    /// (the default): the estimator's tolerance.
    fn tolerance(&self) -> Option<f64> {
        None
    }

    /// Whether this selector needs the regions gathered with the pruning's normals guarded
    /// against outliers ([`crate::neighborhood::SupportOptions::robust_normals`]). The
    /// M-estimation guards when either this or its support options ask for it (the options
    /// do by default). Default: false (the selector leaves it to the options).
    fn robust_normals(&self) -> bool {
        false
    }

    /// Whether the pooled-bias rule may replace fit `chosen` by fit `other`
    /// ([`SupportSelector::bias_pooling`]). Default: always.
    fn compatible(&self, chosen: &RadiusFit, other: &RadiusFit) -> bool {
        let _ = (chosen, other);
        true
    }

    /// Whether the choice is checked on its own support's centre pairs once it is made
    /// ([`SupportSelector::recheck`]). Default false.
    fn local_check(&self) -> bool {
        false
    }

    /// The local check: given the fits, the chosen one (the decision's, a guarded fallback
    /// included, with larger fits after it) and `medians[j]`, the median over the chosen fit's
    /// centre pairs of fit `j`'s shape-operator residual ([`shape_residual_medians`]; NaN where
    /// not evaluated), the fit to return. Called only when [`SupportSelector::local_check`] is
    /// true. A choice the check changes is final: the pooled-bias pass
    /// ([`SupportSelector::bias_pooling`]) neither moves nor corrects it. Default: `chosen`.
    fn recheck(&self, fits: &[RadiusFit], chosen: usize, medians: &[f64]) -> usize {
        let _ = (fits, medians);
        chosen
    }

    /// The local check's downward half: for the fit `chosen` that [`SupportSelector::recheck`]
    /// left in place, the smaller fit whose own centre pairs are to be examined, or `None` (no
    /// downward check). Called only when [`SupportSelector::local_check`] is true. Default:
    /// `None`.
    fn recheck_down_support(&self, fits: &[RadiusFit], chosen: usize) -> Option<usize> {
        let _ = (fits, chosen);
        None
    }

    /// The downward half: given `medians[j]`, the median over the centre pairs of fit `small`
    /// ([`SupportSelector::recheck_down_support`]) of fit `j`'s shape-operator residual, for
    /// `j` in `0..=chosen`, the fit to return. Default: `chosen`.
    fn recheck_down(
        &self,
        fits: &[RadiusFit],
        chosen: usize,
        small: usize,
        medians: &[f64],
    ) -> usize {
        let _ = (fits, small, medians);
        chosen
    }

    /// Given the fits so far (`fits`, at least one; radii whose fit failed are left out) and
    /// whether the last radius has been fitted, decides. Default: continue, and select the
    /// largest radius at the end. A `Continue` after the last radius counts as selecting it.
    fn decide(&self, fits: &[RadiusFit], last: bool) -> Decision {
        if last {
            Decision::Select(fits.len() - 1)
        } else {
            Decision::Continue
        }
    }
}

/// The thesis's support: one radius, `base x h` (the estimator's factor, default 3.0).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fixed;

impl SupportSelector for Fixed {
    fn steps(&self) -> usize {
        1
    }
    fn factor(&self, _k: usize, base: f64) -> f64 {
        base
    }
}

/// Adaptive support by the intersection of confidence intervals (see the module docs), with a
/// gross-error guard.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive {
    /// The smallest factor `f_0` (radius / `h`).
    pub min_factor: f64,
    /// The ratio `q > 1` between successive radii.
    pub ratio: f64,
    /// The number of radii.
    pub steps: usize,
    /// The ICI threshold `Γ`.
    pub gamma: f64,
    /// The sample budget per radius ([`SupportSelector::sample_budget`]).
    pub budget: Option<usize>,
    /// Whether the initial (one-ring) fit is candidate 0 ([`SupportSelector::uses_initial`]).
    pub initial: bool,
    /// The step of the noise scale ([`SupportSelector::noise_step`]).
    pub noise: Option<usize>,
    /// Whether the robust radii may overrule the initial candidate ([`Adaptive::consensus`]).
    pub consensus: bool,
    /// Whether a jump of the IRLS scale stops the sequence ([`Adaptive::scale_jump`]).
    pub jump: bool,
    /// The spacing floor ([`SupportSelector::spacing_floor`]).
    pub floor: Option<f64>,
    /// The noise-anchored spacing ([`SupportSelector::noise_anchor`]).
    pub anchor: Option<crate::neighborhood::NoiseAnchor>,
    /// The pooled-bias second look ([`SupportSelector::bias_pooling`], [`super::bias_pool`]).
    pub pooling: Option<super::bias_pool::BiasPooling>,
    /// The IRLS tolerance of the fits ([`SupportSelector::tolerance`]; `None`: the
    /// estimator's).
    pub tol: Option<f64>,
    /// The outlier guard of the pruning's normals ([`SupportSelector::robust_normals`]; on, see
    /// the module docs, "Outlier normals"): on, the guard holds whatever the support options
    /// say; off, the support options decide (their default is the guard too).
    pub robust_normals: bool,
    /// The local check's ratio `λ` ([`Adaptive::recheck_rule`]); `None`: off.
    pub local_check: Option<f64>,
    /// The ratio `μ` of the local check's downward half ([`Adaptive::recheck_down_rule`]);
    /// `None`: off.
    pub local_check_down: Option<f64>,
}

impl Adaptive {
    /// `f_0 = 1.5`: on a regular mesh with spacing `h` the ball of `1.5 h` holds the one-ring.
    pub const DEFAULT_MIN_FACTOR: f64 = 1.5;
    /// `q = 1.5` (issue 8).
    pub const DEFAULT_RATIO: f64 = 1.5;
    /// 4 radii: 1.5, 2.25, 3.375 and 5.06 `h`.
    pub const DEFAULT_STEPS: usize = 4;
    /// 28 samples per radius (8 points for the dense sampler): below that the per-point
    /// standard errors rest on a handful of points and a fit can agree with the noise scale
    /// while being far off. Measured (5,000 faces): on the mixed tessellation of the sphere,
    /// 1.5 h radii of 6 samples at a distorted pole gave |dH| up to 18 (RMS H 0.47; 0.11 with a
    /// minimum of 15 or 28); at 20% noise the sphere's RMS H is 12.4 / 6.9 / 2.2 with no
    /// minimum / 15 / 28, and no other surface's figure changes.
    pub const MIN_SAMPLES: usize = 28;
    /// 15 samples for the initial candidate: the one-ring's rows (3 per face, about 18 on a
    /// valence-6 vertex, 7 points) would fall below [`Adaptive::MIN_SAMPLES`], which counts the
    /// dense sampler's pairs; 15 keeps rings of at least 5 faces.
    pub const MIN_INITIAL_SAMPLES: usize = 15;
    /// The noise scale from steps 1 and 2 (`2.25 h` and `3.375 h`; [`extrapolated_noise`]).
    pub const DEFAULT_NOISE_STEP: usize = 2;
    /// `Γ = 4.0` (module docs: measured).
    pub const DEFAULT_GAMMA: f64 = 4.0;
    /// 600 samples per radius: about 1.5 times the dense sampler's pairs at the thesis's
    /// `3.0 h` on a regular mesh (about 28 points, 400 pairs), so that the largest radii cost
    /// about as much as the thesis's fit (issue 8 item 4: within 3x its time).
    pub const DEFAULT_BUDGET: usize = 600;
    /// The robust consensus ([`Adaptive::consensus`]) overrules the initial candidate only when
    /// the initial fit's residual scale exceeds the chosen IRLS fit's: a one-ring fit that fits
    /// its own samples worse than the robust fit fits a larger support holds something the
    /// quadratic model cannot explain at the one-ring. Measured (examples/adaptive_compare.rs of commit cc2b691
    /// `crease` and `tail`): with 0 the clean elliptic cone's RMS of H rose 6%; with 2 most of the
    /// crease gain was lost (ring 1 mean `|k1|` at 2% noise 0.149 against 0.139 with 1 and 0.324
    /// without the consensus).
    pub const CONSENSUS_MIN_RATIO: f64 = 1.0;
    /// ... and only when the chosen IRLS fit's scale is above `1e-3` of the initial fit's: below,
    /// the IRLS has interpolated its samples (noise-free data; measured 1e-10 of the initial
    /// scale near the clean UV sphere's poles, where every radius shares the normals' bias and
    /// the one-ring fit is the most accurate: without this bound the clean sphere's RMS of H
    /// rose from 0.0150 to 0.0358).
    pub const CONSENSUS_MAX_RATIO: f64 = 1e3;
    /// The scale jump that stops the sequence ([`Adaptive::scale_jump`]): 3, below the `q^3 = 3.4`
    /// a smooth surface's misfit can grow by per step. Measured with 3 (examples/adaptive_compare.rs of commit cc2b691,
    /// `tail` on the six 5,000-face surfaces at 0-20% noise): only the elliptic cone's p99 of
    /// `|dH|` changed, clean 0.671 to 0.695 and at 1% 2.20 to 2.37 (RMS unchanged). Without the
    /// minimum sample count, the chamfered box's far-field error at 2% noise tripled (jumps
    /// between the 1.5 h and 2.25 h fits on the plane).
    pub const JUMP: f64 = 3.0;
    /// The fewest samples of the smaller fit for [`Adaptive::scale_jump`] to apply: 200.
    pub const JUMP_MIN_SAMPLES: usize = 200;
    /// The spacing floor ([`SupportSelector::spacing_floor`]): 1, the median spacing. Every
    /// vertex's sequence reaches `5.06 x` the median spacing of the mesh, not only `5.06 x` its
    /// own: where a vertex is far denser than the mesh (the poles of a UV sphere, a cone's apex,
    /// the dense half of a non-uniform tessellation), the bench's noise, which scales with the
    /// mean edge, is large against its local spacing and the largest local radius holds too few
    /// points to average it. The sequence is extended, not rescaled: the small radii stay for
    /// the ICI rule to keep where the curvature varies fast (rescaling them, `h = max(h, 0.75
    /// median)`, doubled the elliptic cone's RMS of H on the non-uniform and aspect-3
    /// tessellations). Measured (examples/adaptive_compare.rs of commit cc2b691, against no floor, with the
    /// initial-candidate agreement of [`Adaptive::top_consensus`]): `AD_MID` cells, RMS of H
    /// geometric mean 0.843 on the noise suite (8 cells better by more than 2%, 4 worse, by at
    /// most 12%: the elliptic cone at 10%) and 0.940 on the tessellations (18 better, 2
    /// worse); at 20% noise on the 5,000-face surfaces the sphere's p99 of `|dH|` 8.2 to 2.0
    /// and RMS 1.91 to 1.09, the monkey saddle's RMS 0.319 to 0.192, the helicoid's 0.166 to
    /// 0.111, the elliptic cone's p99 18.5 to 13.0; clean meshes unchanged. With 1.5 the noise
    /// suite gained more (0.759) but 12 cells lost up to 26% (torus at 20%).
    pub const SPACING_FLOOR: f64 = 1.0;
    /// The IRLS tolerance of the fits ([`SupportSelector::tolerance`]): `1e-6`, against the
    /// thesis's `1e-10` ([`crate::robust::defaults::TOL`]) that the fixed fit keeps.
    ///
    /// Why: IRLS converges about linearly, a decade per iteration or two, so each decade of
    /// tolerance costs about one iteration at each of the 4 or more radii. The tolerance bounds
    /// the relative step of `x = (a, b, c, d, e)`; the error it leaves in the curvature is
    /// of that order, while the smallest errors the bench measures are `1e-3` of the curvature
    /// (clean meshes, discretisation) and the standard errors at 1% noise `1e-2`: `1e-6` leaves
    /// three decades of margin. Measured (examples/adaptive_compare.rs of commit cc2b691; 2%-noise torus of
    /// 100K faces): 14.2 -> 10.0 iterations per radius on average, IRLS work (samples x
    /// iterations) 924M -> 643M (the fixed fit: 365M); `AD_MID` cells: 1e-7 and 1e-6 within 3.1%
    /// and 4.6% of 1e-10 in every cell's RMS of H, p99 of `|dH|` and RMS of `k1` (1e-5, tried
    /// at a sample budget of 400 only, within 0.1% of 1e-6 at that budget), once a fit
    /// whose weighted system became singular is no candidate (before that rule, 1e-6 and 1e-7
    /// let one clean polar-cylinder vertex drift to `|H| = 1.6e5`, see
    /// [`crate::curvature::MEstimation`], "Degenerate fits in a sequence").
    pub const DEFAULT_TOL: f64 = 1e-6;
    /// The local check's ratio ([`Adaptive::recheck_rule`]): a larger fit replaces the chosen
    /// one only when its median residual on the chosen fit's own centre pairs is below half
    /// the chosen fit's. Why a half: where the chosen fit explains its support, a fit of
    /// another support cannot do much better on it. Over `n` pairs a fit of `p` unknowns
    /// lowers its residuals below the noise by a factor of about `sqrt(1 - p / n)` (at least
    /// 0.8 for the `n >= 15` pairs of a candidate), so a ratio of 0.5 is far outside what noise
    /// gives, while a fit pulled by a crease vertex has all its other residuals off by the
    /// curvature it invented (measured on the chamfered box at 2% noise: 0.14 against 0.03-0.05,
    /// a ratio of 0.2-0.35). Measured with 0.3: the crease's ring-1 mean `|k1|` 0.049 against
    /// 0.037 with 0.5 (docs/accuracy.md, adaptive section, "The local check").
    pub const LOCAL_CHECK_RATIO: f64 = 0.5;
    /// The downward half's ratio ([`Adaptive::recheck_down_rule`]): the smallest fit must
    /// explain its own centre pairs at under 0.3 times the chosen fit's median residual there.
    /// Stricter than the upward 0.5 because the smallest fit has the fewest pairs (about 7 to
    /// 20), so it fits their noise the most. Measured: with 0.5 the clean polar helicoid of
    /// 1,000 faces was 3.1% worse (docs/accuracy.md, "The local check").
    pub const LOCAL_CHECK_DOWN_RATIO: f64 = 0.3;
    /// The downward half acts only where the chosen fit's IRLS scale exceeds 10 times the
    /// smallest fit's ([`Adaptive::recheck_down_rule`]). Noise gives both about the same scale;
    /// a crease inside the chosen support adds its crossing pairs to the chosen fit's
    /// residuals. Measured: with 3, seven noisy regular cells were up to 1.10x worse (the
    /// smallest fit fitting its pairs' noise). A smooth clean surface's misfit can grow by
    /// that much too (about `1.5^3` per step), and there the ratio condition decides.
    pub const LOCAL_CHECK_SCALE_GROWTH: f64 = 10.0;
    /// The defaults above.
    pub const DEFAULT: Self = Self {
        min_factor: Self::DEFAULT_MIN_FACTOR,
        ratio: Self::DEFAULT_RATIO,
        steps: Self::DEFAULT_STEPS,
        gamma: Self::DEFAULT_GAMMA,
        budget: Some(Self::DEFAULT_BUDGET),
        initial: true,
        noise: Some(Self::DEFAULT_NOISE_STEP),
        consensus: true,
        jump: true,
        floor: Some(Self::SPACING_FLOOR),
        anchor: Some(crate::neighborhood::NoiseAnchor::DEFAULT),
        pooling: Some(super::bias_pool::BiasPooling::DEFAULT),
        tol: Some(Self::DEFAULT_TOL),
        robust_normals: true,
        local_check: Some(Self::LOCAL_CHECK_RATIO),
        local_check_down: Some(Self::LOCAL_CHECK_DOWN_RATIO),
    };

    /// Validated constructor: `min_factor > 0`, `ratio > 1`, `steps >= 1`, `gamma > 0`, all
    /// finite, and the largest factor `min_factor ratio^(steps - 1)` at most 50.
    pub fn new(min_factor: f64, ratio: f64, steps: usize, gamma: f64) -> Result<Self> {
        let bad =
            |name: &'static str, reason: String| Err(Error::InvalidParameter { name, reason });
        if !(min_factor.is_finite() && min_factor > 0.0) {
            return bad(
                "min_factor",
                format!("must be finite and > 0, got {min_factor}"),
            );
        }
        if !(ratio.is_finite() && ratio > 1.0) {
            return bad("ratio", format!("must be finite and > 1, got {ratio}"));
        }
        if steps == 0 {
            return bad("steps", "must be at least 1".into());
        }
        if !(gamma.is_finite() && gamma > 0.0) {
            return bad("gamma", format!("must be finite and > 0, got {gamma}"));
        }
        let cap = min_factor * ratio.powi(steps as i32 - 1);
        if cap.is_nan() || cap > 50.0 {
            return bad(
                "steps",
                format!("the largest factor {cap} exceeds 50 mean spacings"),
            );
        }
        Ok(Self {
            min_factor,
            ratio,
            steps,
            gamma,
            ..Self::DEFAULT
        })
    }

    /// Sets `Γ` (finite, `> 0`).
    pub fn with_gamma(mut self, gamma: f64) -> Result<Self> {
        if !(gamma.is_finite() && gamma > 0.0) {
            return Err(Error::InvalidParameter {
                name: "gamma",
                reason: format!("must be finite and > 0, got {gamma}"),
            });
        }
        self.gamma = gamma;
        Ok(self)
    }

    /// Sets the sample budget per radius (`None`: no limit; `Some(0)` is taken as 1).
    pub fn with_budget(mut self, budget: Option<usize>) -> Self {
        self.budget = budget;
        self
    }

    /// Whether the initial (one-ring) fit is candidate 0 of the sequence.
    pub fn with_initial(mut self, on: bool) -> Self {
        self.initial = on;
        self
    }

    /// Sets the step of the noise scale (`None`: each fit's own scale).
    pub fn with_noise_step(mut self, step: Option<usize>) -> Self {
        self.noise = step;
        self
    }

    /// Turns the robust consensus over the initial candidate ([`Adaptive::consensus`]) on or off.
    pub fn with_consensus(mut self, on: bool) -> Self {
        self.consensus = on;
        self
    }

    /// Turns the scale-jump stop ([`Adaptive::scale_jump`]) on or off.
    pub fn with_scale_jump(mut self, on: bool) -> Self {
        self.jump = on;
        self
    }

    /// Sets the spacing floor, a fraction of the median spacing (`None`: no floor); it must be
    /// finite and `> 0`.
    pub fn with_spacing_floor(mut self, floor: Option<f64>) -> Result<Self> {
        if let Some(c) = floor.filter(|c| !(c.is_finite() && *c > 0.0)) {
            return Err(Error::InvalidParameter {
                name: "spacing_floor",
                reason: format!("must be finite and > 0, got {c}"),
            });
        }
        self.floor = floor;
        Ok(self)
    }

    /// Sets (or with `None` removes) the pooled-bias second look ([`super::bias_pool`]).
    pub fn with_bias_pooling(mut self, pooling: Option<super::bias_pool::BiasPooling>) -> Self {
        self.pooling = pooling;
        self
    }

    /// Sets the IRLS tolerance of the fits (`None`: the estimator's; see
    /// [`Adaptive::DEFAULT_TOL`]); it must be finite and `> 0`.
    pub fn with_tolerance(mut self, tol: Option<f64>) -> Result<Self> {
        if let Some(t) = tol.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(Error::InvalidParameter {
                name: "tol",
                reason: format!("must be finite and > 0, got {t}"),
            });
        }
        self.tol = tol;
        Ok(self)
    }

    /// Sets the outlier guard of the pruning's normals ([`Adaptive::robust_normals`]).
    pub fn with_robust_normals(mut self, on: bool) -> Self {
        self.robust_normals = on;
        self
    }

    /// Sets the local check's ratio `λ` ([`Adaptive::recheck_rule`]; `None`: off); `λ` must
    /// be in `(0, 1]`, else [`Error::InvalidParameter`].
    pub fn with_local_check(mut self, ratio: Option<f64>) -> Result<Self> {
        self.local_check = unit_ratio("local check ratio", ratio)?;
        Ok(self)
    }

    /// Sets the downward half's ratio `μ` ([`Adaptive::recheck_down_rule`]; `None`: off); `μ`
    /// must be in `(0, 1]`, else [`Error::InvalidParameter`].
    pub fn with_local_check_down(mut self, ratio: Option<f64>) -> Result<Self> {
        self.local_check_down = unit_ratio("local check downward ratio", ratio)?;
        Ok(self)
    }

    /// The support factor of step `k`: `min_factor ratio^k`.
    pub fn factor_of(&self, k: usize) -> f64 {
        self.min_factor * self.ratio.powi(k as i32)
    }

    /// The ICI rule: the largest `k` such that the intervals `θ_j ± Γ s_j` of the fits
    /// `0..=k` intersect for every entry `θ` of `(a, b, d)`, and no IRLS scale jumps between
    /// two successive fits of `0..=k` ([`Adaptive::scale_jump`]). Fits without standard errors
    /// are treated as intervals of infinite width.
    pub fn ici(&self, fits: &[RadiusFit]) -> usize {
        let mut common = Intersection::default();
        let mut chosen = 0;
        for (k, f) in fits.iter().enumerate() {
            if k > 0 && self.scale_jump(&fits[k - 1], f) {
                break;
            }
            if f.std_err.is_some() && !common.narrow(f, self.gamma) {
                break;
            }
            chosen = k;
        }
        chosen
    }

    /// Whether the IRLS scale jumps from fit `prev` to the next radius's fit `next`: both IRLS
    /// fits (not the initial candidate), `prev` with at least [`Adaptive::JUMP_MIN_SAMPLES`]
    /// samples and a positive scale, and `σ_next > JUMP σ_prev` ([`Adaptive::JUMP`]); always
    /// false when [`Adaptive::jump`] is off.
    ///
    /// Why: the IRLS scale of a fit is noise plus the quadratic model's misfit. Noise does not
    /// depend on the radius, and the misfit of a smooth surface grows as `r^p`, `p` about 3
    /// ([`MISFIT_EXPONENT`]), so from one radius to the next (`q = 1.5`) the scale grows by at
    /// most about `q^3 = 3.4`, and by much less where noise dominates. A crease entering the
    /// larger support adds a population of residuals of the order of the crease's normal jump
    /// (0.4-0.7 for 45-90 degrees), which moves the median itself once the crease's pairs are
    /// a large share: measured jumps of 3.0-4.9x from 3.375 h to 5.06 h on the second ring below
    /// the capped cylinder's rim (thesis Fig. 5.6, 2% noise), where the ICI intervals, wide at
    /// that noise, still intersected and let the smeared 5.06 h fit through (mean `|k2|` 0.29).
    /// The sequence stops before the jump. The minimum sample count: the MAD scale of `n` points'
    /// noise has a relative spread of about `1.17 / sqrt n`; the first radius (1.5 h, about 9
    /// points) varies by 40% and was measured to jump by up to 2.6x on a noisy plane; from 200
    /// samples (about 20 points of the dense sampler, spread 26%) a ratio of 3 is more than 3
    /// spreads of the log-ratio away from 1.
    pub fn scale_jump(&self, prev: &RadiusFit, next: &RadiusFit) -> bool {
        self.jump
            && !prev.initial
            && !next.initial
            && prev.samples >= Self::JUMP_MIN_SAMPLES
            && prev.sigma > 0.0
            && next.sigma > Self::JUMP * prev.sigma
    }

    /// The robust consensus over the initial candidate: when the ICI rule stops at the initial
    /// (least-squares, one-ring) candidate, whether the IRLS fits that follow it agree among
    /// themselves, and if so the fit to return instead.
    ///
    /// Rule: run the ICI rule on the IRLS fits alone (`fits[1..]`, in order, stopping at a scale
    /// jump as [`Adaptive::ici`] does); if its intervals
    /// `θ_j ± Γ s_j` intersect for at least two of them (with standard errors), and the largest
    /// such fit `k` has a support factor at least the initial candidate's and an IRLS scale `σ_k`
    /// with `σ_k < σ_0 < 1000 σ_k` (`σ_0` the initial fit's own residual scale;
    /// [`Adaptive::CONSENSUS_MIN_RATIO`], [`Adaptive::CONSENSUS_MAX_RATIO`]), return `k`;
    /// otherwise `None` (keep the initial candidate).
    ///
    /// Why: the ICI rule stops at candidate 0 when the first IRLS fit's interval misses the
    /// initial one's. Two causes can be told apart by the IRLS fits themselves. Bias (a clean
    /// mesh, where the noise scale is tiny and the curvature varies across the support) grows
    /// with the radius, `O(r^2)` for the quadratic model, so successive radii disagree *with each
    /// other* too, and the rule keeps the initial fit, as before. An outlier in the one-ring (a
    /// crease vertex, whose averaged normal is off by half the crease angle) enters the
    /// least-squares initial fit with full weight, but the redescending loss of the IRLS fits
    /// rejects it: they agree with each other, at the noise level, and the initial fit is the
    /// odd one out, and its own residuals show it (`σ_0 > σ_k`). The chosen fit agrees with at
    /// least one other radius, so the guard ([`Adaptive::guard`]) accepts it. Where the data are
    /// noise-free the radii can agree on a shared bias (the normals' error near the UV sphere's
    /// poles), and the IRLS then interpolates its samples (`σ_k` near 0): the upper bound keeps
    /// the initial fit there. The bias argument needs the initial candidate to be the smallest
    /// support of the sequence; where the one-ring reaches beyond the chosen radius (the
    /// high-valence centre of a polar tessellation: one-rings of 4-6.5 `h_local`), it is not, and
    /// the rule does not apply (measured: without that condition the clean polar helicoid of 800
    /// faces went from RMS H 0.183 to 0.273, and the clean UV sphere from 0.0150 to 0.0153).
    pub fn consensus(&self, fits: &[RadiusFit]) -> Option<usize> {
        if !fits.first().is_some_and(|f| f.initial) {
            return None;
        }
        let mut common = Intersection::default();
        let (mut agreeing, mut chosen) = (0, None);
        for (k, f) in fits.iter().enumerate().skip(1) {
            if self.scale_jump(&fits[k - 1], f) {
                break;
            }
            if f.std_err.is_none() {
                continue;
            }
            if !common.narrow(f, self.gamma) {
                break;
            }
            agreeing += 1;
            chosen = Some(k);
        }
        let k = chosen.filter(|&k| agreeing >= 2 && fits[0].factor <= fits[k].factor)?;
        let (s0, sk) = (fits[0].sigma, fits[k].sigma);
        (s0 > Self::CONSENSUS_MIN_RATIO * sk && s0 < Self::CONSENSUS_MAX_RATIO * sk).then_some(k)
    }

    /// The top-down consensus: when the ICI rule (and [`Adaptive::consensus`]) stop at fit `c`
    /// before the largest fit `k`, whether the largest fits agree among themselves and outweigh
    /// `c`; if so, `k`.
    ///
    /// Rule: intersect the intervals `θ_j ± Γ s_j` of the IRLS fits from `k` down, stopping at
    /// the first that leaves the intersection empty or at the initial candidate. Return `k` when
    /// at least two agree, `c`'s support is not wider than `k`'s (as for
    /// [`Adaptive::consensus`]), `k`'s standard errors are at most `c`'s in every entry, and
    /// `σ_c < 1000 σ_k` ([`Adaptive::CONSENSUS_MAX_RATIO`]: the large fits did not interpolate
    /// noise-free samples); when `c` is the initial candidate, also either `σ_c` above the IRLS
    /// scale of each agreeing fit ([`Adaptive::CONSENSUS_MIN_RATIO`]) or `c` and `k` agreeing in
    /// the guard's sense ([`Adaptive::agree`]: within twice the ICI threshold of their combined
    /// errors, so that the one-ring's difference is within its own noise). Otherwise `None`. On with the
    /// consensus rules ([`Adaptive::consensus`] field). While there is no consensus and the
    /// latest fit's scale is below `σ_c`, the selector fits the next radius before deciding.
    ///
    /// Why: the ICI rule takes a disagreement between a small and a larger fit as the larger
    /// fit's bias, which grows with the radius. Two kinds of vertex break that premise; in both
    /// the small fit is the one that is off, and the larger fits agree with each other at the
    /// noise level, which a bias growing with the radius would not let them do.
    /// - Beside a crease, the crease vertex (whose normal averages the two faces) is one of about
    ///   7 points of the smallest supports, too large a share for the redescending loss to
    ///   reject, and one of about 80 at 5 h, where it is rejected. Traced on the chamfered box's
    ///   ring 1 at 2% noise: one-ring and 1.5 h fits at `|a|` 0.32-0.38 with standard errors of
    ///   0.002-0.005, the 3.375 h and 5.06 h fits at 0.00-0.03, the ICI stopping at the one-ring.
    /// - A gross error of the noise at the smallest robust support, which shares most of its
    ///   points with the one-ring and so agrees with it. Traced on the 2,000-face cylinder at 5%
    ///   noise: the 1.5 h fit at `a = 1.61 ± 0.21` chosen, the 2.25 h and 3.375 h fits at
    ///   `0.48 ± 0.056` and `0.38 ± 0.026` (`a + d` 2.33 at 1.5 h, 0.99 at 3.375 h; truth `2H = 1`):
    ///   one vertex with `|dH| = 0.67`, which made the RMS of H 0.026 instead of 0.009.
    ///
    /// The precision condition: a larger support that is less precise than a smaller one is
    /// not the noise-level fit the rule looks for (measured on the clean polar helicoid of 800
    /// faces: a 3.375 h fit at `a = -1.2 ± 0.24` agreeing only with an equally vague 2.25 h
    /// fit, against `0.16 ± 0.016` for the one-ring). The scale condition for the initial
    /// candidate: near the clean UV sphere's poles the large fits share the normals' bias and
    /// agree; there the one-ring fit is the most accurate and its residuals are the smaller
    /// (without the condition the clean 5,000-face sphere's RMS of H rose from 0.0150 to
    /// 0.0184); there the one-ring's errors are as small as the large fits' and the difference
    /// is many of them. The agreement alternative: with a spacing floor, a near-pole vertex of
    /// the 2,000-face sphere at 1% noise kept its one-ring fit at `H = -0.18` (truth 1,
    /// `a, b, d = 0.59 ± 0.19, -0.87 ± 0.23, -0.96 ± 0.42`, scale 0.039) against large fits at
    /// `H = 1.05 ± 0.01` with the larger scales 0.05-0.06: the one-ring fit its 15 samples well
    /// and was wrong, which its wide intervals allow. Measured (examples/adaptive_compare.rs of commit cc2b691,
    /// against the selector without this rule):
    /// the chamfered box's ring-1 mean `|k1|` at 2% noise 0.139 to 0.110; the bench's noise and
    /// tessellation suites at 2,000 / 1,000 / 5,000 faces (`AD_MID`, 81 cells), RMS of H better
    /// by more than 2% in 15 cells (the cylinder at 1-10% noise 2.8x), worse in 2 (by at most
    /// 4.8%: torus aspect-3 5,000 faces); at 20% noise on the six 5,000-face surfaces every p99
    /// of `|dH|` equal or lower.
    pub fn top_consensus(&self, fits: &[RadiusFit], c: usize) -> Option<usize> {
        let k = fits.len() - 1;
        let mut common = Intersection::default();
        let (mut agreeing, mut smax) = (0, 0.0f64);
        for j in (c + 1..=k).rev() {
            let f = &fits[j];
            if f.initial || f.std_err.is_none() || !common.narrow(f, self.gamma) {
                break;
            }
            agreeing += 1;
            smax = smax.max(f.sigma);
        }
        let s0 = fits[c].sigma;
        let precise = match (fits[c].std_err, fits[k].std_err) {
            (Some(sc), Some(sk)) => (0..3).all(|i| sk[i] <= sc[i]),
            _ => false,
        };
        (agreeing >= 2
            && precise
            && fits[c].factor <= fits[k].factor
            && (!fits[c].initial
                || s0 > Self::CONSENSUS_MIN_RATIO * smax
                || self.agree(&fits[c], &fits[k]))
            && s0 < Self::CONSENSUS_MAX_RATIO * fits[k].sigma)
            .then_some(k)
    }

    /// The gross-error guard: whether fit `chosen` is acceptable.
    ///
    /// Rule: fits `i` and `j` *agree* when `|θ_i - θ_j| <= 2 Γ (s_i + s_j)` for every entry `θ`
    /// of `(a, b, d)` (twice the ICI threshold of their combined intervals). Fit `chosen` is
    /// rejected when at least one other radius was fitted with standard errors and it agrees
    /// with none of them: an IRLS run that ended far from every other radius's answer. (The
    /// ICI choice always agrees with the smaller radii it intersected, so in practice the guard
    /// acts when the ICI stops at the smallest radius.) On rejection the selector falls back
    /// (with [`crate::field::Status::Fallback`]) to the other fit with the smallest largest standard
    /// error. The initial estimate is not an IRLS run and is never rejected: where the rule
    /// keeps it, the radii disagree with it because of their bias (clean meshes, where the
    /// noise scale is tiny), not because it failed.
    pub fn guard(&self, fits: &[RadiusFit], chosen: usize) -> bool {
        if fits[chosen].initial {
            return true;
        }
        if fits[chosen].std_err.is_none() {
            return true;
        }
        let mut others = false;
        for (j, f) in fits.iter().enumerate() {
            if j == chosen || f.std_err.is_none() {
                continue;
            }
            others = true;
            if self.agree(&fits[chosen], f) {
                return true;
            }
        }
        !others
    }

    /// Whether two fits *agree* in the sense of the guard ([`Adaptive::guard`]):
    /// `|θ_i - θ_j| <= 2 Γ (s_i + s_j)` for every entry `θ` of `(a, b, d)`; false when either
    /// has no standard errors.
    pub fn agree(&self, fi: &RadiusFit, fj: &RadiusFit) -> bool {
        let (Some(si), Some(sj)) = (fi.std_err, fj.std_err) else {
            return false;
        };
        let (ti, tj) = (fi.shape_entries(), fj.shape_entries());
        (0..3).all(|c| (ti[c] - tj[c]).abs() <= 2.0 * self.gamma * (si[c] + sj[c]))
    }
}

impl Adaptive {
    /// The local check (issue 8 item 3, creases): after the decision, whether a larger fit
    /// explains the chosen fit's own data much better than the chosen fit does; if so, the
    /// larger fit that explains them best.
    ///
    /// Rule: with `m_j` the median over the chosen fit `c`'s centre pairs (the pairs `(centre,
    /// p)` for every point `p` within `c`'s radius) of fit `j`'s residual
    /// `|(n_p - n_centre) - S_j (p - centre)|` (tangent components; [`shape_residual_medians`]),
    /// return the `j > c` of least `m_j` among those with `m_j < λ m_c` (`λ` =
    /// [`Adaptive::LOCAL_CHECK_RATIO`]) whose standard errors are at most `c`'s in every entry
    /// of `(a, b, d)` (when `c` has them); `c` when there is none, when the check is off, or
    /// when `c` is the initial candidate and its support is not the smallest of the sequence
    /// (the high-valence centre of a polar tessellation, whose one-ring reaches several `h`:
    /// the centre pairs within it are not the data it was fitted to).
    ///
    /// Why: the ICI rule, and the consensus rules after it, read a disagreement between a small
    /// and a larger fit as the larger fit's bias. Beside a crease the small fits are the biased
    /// ones: the crease vertex, whose normal averages the two faces, is too large a share of
    /// their few points for the redescending loss to reject, and the fit bends to it, so that
    /// its residuals on the other points of its own support are of the order of the curvature
    /// it invented. A larger fit, which rejects the crease, leaves those points with residuals
    /// at the noise level. The consensus rules need two agreeing large fits and a residual scale
    /// condition that the crease's many crossing pairs defeat (traced on the chamfered box at 2%
    /// noise: the one-ring and 1.5 h fits at `|a|` 0.31-0.35, the 3.375 h fit at 0.03, no
    /// 5.06 h fit); this check compares the fits on the one set of data where the choice must
    /// be right. The median makes it blind to the crease pairs themselves, a minority. The
    /// precision condition keeps an IRLS fit that ended in a wrong local minimum at a large
    /// radius (wide standard errors) from replacing a small one (traced on the clean polar
    /// helicoid of 5,000 faces: without it one vertex went from `|dH|` 0.007 to 0.76). Measured
    /// in docs/accuracy.md (adaptive section, "The local check").
    pub fn recheck_rule(&self, fits: &[RadiusFit], chosen: usize, medians: &[f64]) -> usize {
        let Some(lambda) = self.local_check else {
            return chosen;
        };
        let Some(c) = fits.get(chosen) else {
            return chosen;
        };
        if c.initial && fits.iter().any(|f| !f.initial && f.factor < c.factor) {
            return chosen;
        }
        let mc = medians.get(chosen).copied().unwrap_or(f64::NAN);
        if !(mc.is_finite() && mc > 0.0) {
            return chosen;
        }
        let mut best = (chosen, lambda * mc);
        for (j, f) in fits.iter().enumerate().skip(chosen + 1) {
            let precise = match (c.std_err, f.std_err) {
                (Some(sc), Some(sj)) => (0..3).all(|i| sj[i] <= sc[i]),
                (Some(_), None) => false,
                (None, _) => true,
            };
            let mj = medians.get(j).copied().unwrap_or(f64::NAN);
            if precise && mj < best.1 {
                best = (j, mj);
            }
        }
        best.0
    }

    /// The downward half of the local check: for the IRLS fit `chosen` (left in place by
    /// [`Adaptive::recheck_rule`]), the smallest IRLS fit `s` of the sequence whose pairs it
    /// examines, when the chosen fit's IRLS scale exceeds
    /// [`Adaptive::LOCAL_CHECK_SCALE_GROWTH`] times `s`'s; else `None`.
    pub fn recheck_down_support_rule(&self, fits: &[RadiusFit], chosen: usize) -> Option<usize> {
        self.local_check_down?;
        let c = fits.get(chosen)?;
        if c.initial {
            return None;
        }
        let s = fits.iter().position(|f| !f.initial)?;
        (s < chosen && c.sigma > Self::LOCAL_CHECK_SCALE_GROWTH * fits[s].sigma).then_some(s)
    }

    /// The downward half's decision (issue 8 item 3, creases; measured on the noise-free
    /// chamfered box and CGAL's fandisk, docs/accuracy.md, "The local check"): with `m_j` the
    /// median over the centre pairs of the smallest IRLS fit `s` of fit `j`'s residual
    /// ([`shape_residual_medians`]), when `m_s < μ m_c` (`μ` =
    /// [`Adaptive::LOCAL_CHECK_DOWN_RATIO`]) return the largest `j` in `s..c` with
    /// `μ m_j <= m_s` (at worst `s` itself); else `c`.
    ///
    /// Why: the ICI rule lets a large support through where its intervals are wide or the
    /// noise scale is small; where that support holds a crease at a share the loss does not
    /// reject, the chosen fit is bent, and its IRLS scale, swollen by the crossing pairs, is
    /// many times the small fits'. The smallest fit, whose support misses the crease, then
    /// explains its own pairs far better than the chosen fit does. The largest fit that still
    /// explains them nearly as well keeps as much of the variance reduction as the crease
    /// allows.
    pub fn recheck_down_rule(
        &self,
        fits: &[RadiusFit],
        chosen: usize,
        small: usize,
        medians: &[f64],
    ) -> usize {
        let Some(mu) = self.local_check_down else {
            return chosen;
        };
        let (Some(&ms), Some(&mc)) = (medians.get(small), medians.get(chosen)) else {
            return chosen;
        };
        if !(small < chosen && chosen < fits.len() && ms.is_finite() && ms < mu * mc) {
            return chosen;
        }
        (small..chosen)
            .rev()
            .find(|&j| medians.get(j).is_some_and(|&mj| mu * mj <= ms))
            .unwrap_or(small)
    }
}

/// `ratio` when it is `None` or in `(0, 1]`, else [`Error::InvalidParameter`] for `name`.
fn unit_ratio(name: &'static str, ratio: Option<f64>) -> Result<Option<f64>> {
    match ratio {
        Some(r) if !(r.is_finite() && r > 0.0 && r <= 1.0) => Err(Error::InvalidParameter {
            name,
            reason: format!("must be in (0, 1], got {r}"),
        }),
        _ => Ok(ratio),
    }
}

/// For each fit `j`, the median over `samples` of the shape-operator residual
/// `|b - S_j a_t|`, with `a_t = (a_u, a_v)` the tangent part of the sample's distance vector,
/// `b` its normal difference and `S_j = [[a, b], [b, d]]` the fit's shape operator; the tilt
/// unknowns `c, e` are left out, so that fits of the plain and the joint models (which carry
/// `c = e = 0`, [`RadiusFit::x`]) are compared alike. `out` gets one value per fit, NaN where
/// there are no samples and for the fits outside `wanted` (not evaluated). For
/// [`Adaptive::recheck_rule`] and [`Adaptive::recheck_down_rule`].
pub fn shape_residual_medians(
    samples: &[crate::fit::NormalVariationSample],
    fits: &[RadiusFit],
    wanted: std::ops::Range<usize>,
    scratch: &mut Vec<f64>,
    out: &mut Vec<f64>,
) {
    out.clear();
    for (j, f) in fits.iter().enumerate() {
        if !wanted.contains(&j) {
            out.push(f64::NAN);
            continue;
        }
        let [a, b, d] = f.shape_entries();
        scratch.clear();
        scratch.extend(samples.iter().map(|s| {
            let ru = a * s.a.x + b * s.a.y - s.b.x;
            let rv = b * s.a.x + d * s.a.y - s.b.y;
            (ru * ru + rv * rv).sqrt()
        }));
        out.push(crate::geometry::median_in_place(scratch).unwrap_or(f64::NAN));
    }
}

impl Default for Adaptive {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl SupportSelector for Adaptive {
    fn steps(&self) -> usize {
        self.steps
    }
    fn factor(&self, k: usize, _base: f64) -> f64 {
        self.factor_of(k)
    }
    fn needs_statistics(&self) -> bool {
        true
    }
    fn sample_budget(&self) -> Option<usize> {
        self.budget
    }
    fn uses_initial(&self) -> bool {
        self.initial
    }
    fn min_samples(&self) -> usize {
        Self::MIN_SAMPLES
    }
    fn min_initial_samples(&self) -> usize {
        Self::MIN_INITIAL_SAMPLES
    }
    fn noise_step(&self) -> Option<usize> {
        self.noise.filter(|&k| k < self.steps)
    }
    fn spacing_floor(&self) -> Option<f64> {
        self.floor
    }
    fn noise_anchor(&self) -> Option<crate::neighborhood::NoiseAnchor> {
        self.anchor
    }
    fn bias_pooling(&self) -> Option<super::bias_pool::BiasPooling> {
        self.pooling
    }
    fn compatible(&self, chosen: &RadiusFit, other: &RadiusFit) -> bool {
        self.agree(chosen, other)
    }
    fn tolerance(&self) -> Option<f64> {
        self.tol
    }
    fn robust_normals(&self) -> bool {
        self.robust_normals
    }
    fn decide(&self, fits: &[RadiusFit], last: bool) -> Decision {
        self.decide_with_top(fits, last)
    }
    fn local_check(&self) -> bool {
        self.local_check.is_some() || self.local_check_down.is_some()
    }
    fn recheck(&self, fits: &[RadiusFit], chosen: usize, medians: &[f64]) -> usize {
        self.recheck_rule(fits, chosen, medians)
    }
    fn recheck_down_support(&self, fits: &[RadiusFit], chosen: usize) -> Option<usize> {
        self.recheck_down_support_rule(fits, chosen)
    }
    fn recheck_down(
        &self,
        fits: &[RadiusFit],
        chosen: usize,
        small: usize,
        medians: &[f64],
    ) -> usize {
        self.recheck_down_rule(fits, chosen, small, medians)
    }
}

impl Adaptive {
    /// [`Adaptive::rule`] as the sequence would have stopped at it, then the top-down consensus
    /// ([`Adaptive::top_consensus`]) over the fits beyond.
    fn decide_with_top(&self, fits: &[RadiusFit], last: bool) -> Decision {
        if !self.consensus {
            return self.rule(fits, last);
        }
        // the decision without the top-down consensus, where its sequence stopped
        let first = fits
            .iter()
            .filter(|f| f.initial || self.step_of(f) <= self.noise.unwrap_or(0))
            .count()
            .max(1);
        let stop = (first..=fits.len()).find_map(|p| {
            match self.rule(&fits[..p], last && p == fits.len()) {
                Decision::Continue => None,
                d => Some((p, d)),
            }
        });
        let Some((p, d)) = stop else {
            return Decision::Continue;
        };
        let (Decision::Select(c) | Decision::Fallback(c)) = d else {
            return d;
        };
        let k = fits.len() - 1;
        // the top-down consensus over every longer sequence, the longest that holds
        if let Some(j) = (p.max(c + 2)..=fits.len())
            .rev()
            .find_map(|q| self.top_consensus(&fits[..q], c))
        {
            return if j == k && !last {
                Decision::Continue
            } else {
                Decision::Select(j)
            };
        }
        if !last && !fits[k].initial && fits[c].sigma > fits[k].sigma {
            // the largest fit so far has the smaller residual scale: fit the next radius, so
            // that the top-down consensus can see two of them
            return Decision::Continue;
        }
        d
    }

    /// The step `k` of a fit (`factor = min_factor ratio^k`).
    fn step_of(&self, f: &RadiusFit) -> usize {
        let k = ((f.factor / self.min_factor).ln() / self.ratio.ln()).round();
        if k.is_finite() && k > 0.0 {
            k as usize
        } else {
            0
        }
    }

    /// The decision of the ICI rule, the consensus over the initial candidate and the guard,
    /// on the fits so far ([`SupportSelector::decide`] without [`Adaptive::top_consensus`]).
    fn rule(&self, fits: &[RadiusFit], last: bool) -> Decision {
        let k = fits.len() - 1;
        let mut chosen = self.ici(fits);
        if chosen == 0 && self.consensus {
            chosen = self.consensus(fits).unwrap_or(0);
        }
        if chosen == k && !last {
            return Decision::Continue;
        }
        if self.guard(fits, chosen) {
            return Decision::Select(chosen);
        }
        let mut best: Option<(usize, f64)> = None;
        for (j, f) in fits.iter().enumerate() {
            if let (true, Some(se)) = (j != chosen, f.std_err) {
                let w = se[0].max(se[1]).max(se[2]);
                if best.is_none_or(|(_, b)| w < b) {
                    best = Some((j, w));
                }
            }
        }
        Decision::Fallback(best.map_or(k, |(j, _)| j))
    }
}

/// The runtime choice of a support selector, for the command line (`--support fixed|adaptive`)
/// and config files; dispatches to [`Fixed`] and [`Adaptive::DEFAULT`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SupportKind {
    /// [`Fixed`], the thesis's rule: one radius of `3.0 h`.
    Fixed,
    /// [`Adaptive::DEFAULT`], the default.
    #[default]
    Adaptive,
}

impl SupportKind {
    /// Parses `fixed` or `adaptive`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "fixed" => Ok(Self::Fixed),
            "adaptive" => Ok(Self::Adaptive),
            _ => Err(Error::InvalidParameter {
                name: "support",
                reason: format!("unknown support selector `{name}` (known: fixed, adaptive)"),
            }),
        }
    }

    /// The name (`fixed`, `adaptive`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Adaptive => "adaptive",
        }
    }
}

impl std::str::FromStr for SupportKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Self::from_name(s)
    }
}

impl SupportSelector for SupportKind {
    fn steps(&self) -> usize {
        match self {
            Self::Fixed => Fixed.steps(),
            Self::Adaptive => Adaptive::DEFAULT.steps(),
        }
    }
    fn factor(&self, k: usize, base: f64) -> f64 {
        match self {
            Self::Fixed => Fixed.factor(k, base),
            Self::Adaptive => Adaptive::DEFAULT.factor(k, base),
        }
    }
    fn needs_statistics(&self) -> bool {
        match self {
            Self::Fixed => Fixed.needs_statistics(),
            Self::Adaptive => Adaptive::DEFAULT.needs_statistics(),
        }
    }
    fn sample_budget(&self) -> Option<usize> {
        match self {
            Self::Fixed => Fixed.sample_budget(),
            Self::Adaptive => Adaptive::DEFAULT.sample_budget(),
        }
    }
    fn uses_initial(&self) -> bool {
        match self {
            Self::Fixed => Fixed.uses_initial(),
            Self::Adaptive => Adaptive::DEFAULT.uses_initial(),
        }
    }
    fn min_samples(&self) -> usize {
        match self {
            Self::Fixed => Fixed.min_samples(),
            Self::Adaptive => Adaptive::DEFAULT.min_samples(),
        }
    }
    fn min_initial_samples(&self) -> usize {
        match self {
            Self::Fixed => Fixed.min_initial_samples(),
            Self::Adaptive => Adaptive::DEFAULT.min_initial_samples(),
        }
    }
    fn noise_step(&self) -> Option<usize> {
        match self {
            Self::Fixed => Fixed.noise_step(),
            Self::Adaptive => Adaptive::DEFAULT.noise_step(),
        }
    }
    fn decide(&self, fits: &[RadiusFit], last: bool) -> Decision {
        match self {
            Self::Fixed => Fixed.decide(fits, last),
            Self::Adaptive => Adaptive::DEFAULT.decide(fits, last),
        }
    }
    fn spacing_floor(&self) -> Option<f64> {
        match self {
            Self::Fixed => Fixed.spacing_floor(),
            Self::Adaptive => Adaptive::DEFAULT.spacing_floor(),
        }
    }
    fn noise_anchor(&self) -> Option<crate::neighborhood::NoiseAnchor> {
        match self {
            Self::Fixed => Fixed.noise_anchor(),
            Self::Adaptive => Adaptive::DEFAULT.noise_anchor(),
        }
    }
    fn bias_pooling(&self) -> Option<super::bias_pool::BiasPooling> {
        match self {
            Self::Fixed => Fixed.bias_pooling(),
            Self::Adaptive => Adaptive::DEFAULT.bias_pooling(),
        }
    }
    fn compatible(&self, chosen: &RadiusFit, other: &RadiusFit) -> bool {
        match self {
            Self::Fixed => Fixed.compatible(chosen, other),
            Self::Adaptive => Adaptive::DEFAULT.compatible(chosen, other),
        }
    }
    fn tolerance(&self) -> Option<f64> {
        match self {
            Self::Fixed => Fixed.tolerance(),
            Self::Adaptive => Adaptive::DEFAULT.tolerance(),
        }
    }
    fn robust_normals(&self) -> bool {
        match self {
            Self::Fixed => Fixed.robust_normals(),
            Self::Adaptive => Adaptive::DEFAULT.robust_normals(),
        }
    }
    fn local_check(&self) -> bool {
        match self {
            Self::Fixed => Fixed.local_check(),
            Self::Adaptive => Adaptive::DEFAULT.local_check(),
        }
    }
    fn recheck(&self, fits: &[RadiusFit], chosen: usize, medians: &[f64]) -> usize {
        match self {
            Self::Fixed => Fixed.recheck(fits, chosen, medians),
            Self::Adaptive => Adaptive::DEFAULT.recheck(fits, chosen, medians),
        }
    }
    fn recheck_down_support(&self, fits: &[RadiusFit], chosen: usize) -> Option<usize> {
        match self {
            Self::Fixed => Fixed.recheck_down_support(fits, chosen),
            Self::Adaptive => Adaptive::DEFAULT.recheck_down_support(fits, chosen),
        }
    }
    fn recheck_down(
        &self,
        fits: &[RadiusFit],
        chosen: usize,
        small: usize,
        medians: &[f64],
    ) -> usize {
        match self {
            Self::Fixed => Fixed.recheck_down(fits, chosen, small, medians),
            Self::Adaptive => Adaptive::DEFAULT.recheck_down(fits, chosen, small, medians),
        }
    }
}

/// The running intersection of the confidence intervals `t_c +- gamma se_c` of the shape
/// entries `(a, b, d)` (Katkovnik's ICI), shared by [`Adaptive::ici`] and
/// [`Adaptive::consensus`].
#[derive(Clone, Copy, Debug)]
struct Intersection {
    lo: [f64; 3],
    hi: [f64; 3],
}

impl Default for Intersection {
    fn default() -> Self {
        Self {
            lo: [f64::NEG_INFINITY; 3],
            hi: [f64::INFINITY; 3],
        }
    }
}

impl Intersection {
    /// Intersects with the intervals of `f` (a fit with standard errors; one without leaves
    /// the intersection as it is); `false` once the intersection is empty in some entry.
    fn narrow(&mut self, f: &RadiusFit, gamma: f64) -> bool {
        let Some(se) = f.std_err else { return true };
        let t = f.shape_entries();
        for c in 0..3 {
            self.lo[c] = self.lo[c].max(t[c] - gamma * se[c]);
            self.hi[c] = self.hi[c].min(t[c] + gamma * se[c]);
        }
        (0..3).all(|c| self.lo[c] <= self.hi[c])
    }
}

/// Per-thread scratch of [`fit_standard_errors`].
#[derive(Clone, Debug, Default)]
pub struct StatsScratch {
    /// The per-point `c_p` of [`fit_standard_errors`].
    g: Vec<[f64; 3]>,
    r: Vec<f64>,
    /// [`noise_scale`]'s 10 values of every entry.
    point_values: Vec<[f64; 10]>,
    /// [`noise_scale`]'s per-entry sums (the weighted values of the entries paired with it, and
    /// the weight), then its per-entry products with the solution.
    point_sums: Vec<([f64; 10], f64)>,
}

/// Standard errors of the shape-operator entries `(a, b, d)` of a robust fit, from its final
/// weights: a sandwich (linearisation) estimate that treats the noise as belonging to the
/// *points*, not to the pairs.
///
/// With `A_i` the 2x5 design of sample `i` (rows of thesis eq. 4.5), `w_i` its final IRLS
/// weight and `M = sum_i w_i A_i^T A_i`, the estimating equation `sum_i w_i A_i^T r_i(x) = 0`
/// gives, for a perturbation `eps_p` of the (tangential) normal of point `p`, which enters the
/// sample `(i, j)` as `r -= eps_j`, `r += eps_i`:
/// `dx = M^-1 sum_p G_p eps_p`, `G_p = sum_{samples (p, j)} w A^T - sum_{samples (i, p)} w A^T`.
/// With `eps_p` i.i.d. of variance `tau^2` per component,
/// `Cov(x) = tau^2 M^-1 (sum_p G_p G_p^T) M^-1`. A pair's residual carries two points' noise, so
/// its per-component variance is `2 tau^2`; the MAD scale `sigma` of `|r|` estimates
/// `1.7456 sqrt(2) tau` for Gaussian noise, hence `tau = sigma / (1.7456 sqrt 2)`.
///
/// Treating the noise per point matters: the dense sampler's `n (n - 1) / 2` pairs of `n`
/// points carry only `n` points' worth of noise, and a per-pair count would make large supports
/// look `n / 2` times more certain than they are. Position noise and the dependence of the
/// weights on the residuals are ignored (absorbed in `Γ`).
///
/// `samples[i].points` must index `0..points` (a [`crate::neighborhood::Neighborhood`]'s entry
/// indices); `weights` are the final weights ([`crate::robust::IrlsWorkspace::final_weights`]).
/// Returns `None` when `M` is singular or a result is not finite.
pub fn fit_standard_errors(
    samples: &[crate::fit::NormalVariationSample],
    weights: &[f64],
    points: usize,
    sigma: f64,
    scratch: &mut StatsScratch,
) -> Option<[f64; 3]> {
    fit_covariance(samples, weights, points, sigma, scratch).map(|c| c.std_err())
}

/// The covariance of `(a, b, d)` whose diagonal [`fit_standard_errors`] gives
/// ([`super::uncertainty::shape_covariance`]).
pub fn fit_covariance(
    samples: &[crate::fit::NormalVariationSample],
    weights: &[f64],
    points: usize,
    sigma: f64,
    scratch: &mut StatsScratch,
) -> Option<super::uncertainty::ShapeCovariance> {
    if samples.len() != weights.len() {
        return None;
    }
    super::uncertainty::shape_covariance(
        samples,
        weights.iter().copied(),
        points,
        sigma,
        &mut scratch.g,
    )
}

/// The scale and standard errors of a weighted least-squares fit `x` of `samples` with their
/// prior weights (the initial estimate: the one-ring fit on meshes, thesis eq. 4.6; the
/// `K`-nearest fit on clouds), for [`SupportSelector::uses_initial`].
///
/// Scale: `sigma = 1.4826 median_i |r_i(x)| sqrt(m / (m - p))`, the MAD scale of the residual
/// norms as in the IRLS ([`crate::robust::Mad`]), inflated by the usual degrees-of-freedom
/// factor for `m = 2 n` equations of `n` samples and `p` fitted unknowns (5, or 3 for a
/// `reduced` fit): the residuals of a least-squares fit are smaller than the errors by about
/// `(m - p) / m` in variance. Standard errors: the per-point sandwich of
/// [`fit_standard_errors`] with the prior weights as the final weights. Returns `None` when
/// `m <= p`, or as [`fit_standard_errors`] does.
pub fn initial_standard_errors(
    samples: &[crate::fit::NormalVariationSample],
    x: &[f64; 5],
    reduced: bool,
    points: usize,
    scratch: &mut StatsScratch,
) -> Option<(f64, [f64; 3])> {
    initial_covariance(samples, x, reduced, points, scratch).map(|(s, c)| (s, c.std_err()))
}

/// The scale and covariance of `(a, b, d)` of [`initial_standard_errors`].
pub fn initial_covariance(
    samples: &[crate::fit::NormalVariationSample],
    x: &[f64; 5],
    reduced: bool,
    points: usize,
    scratch: &mut StatsScratch,
) -> Option<(f64, super::uncertainty::ShapeCovariance)> {
    let p = if reduced { 3 } else { 5 };
    let m = 2 * samples.len();
    if m <= p {
        return None;
    }
    let mut r = std::mem::take(&mut scratch.r);
    r.clear();
    r.extend(samples.iter().map(|s| s.residual(x)));
    let med = crate::geometry::median_in_place(&mut r);
    scratch.r = r;
    let sigma = 1.4826 * med? * (m as f64 / (m - p) as f64).sqrt();
    if !sigma.is_finite() {
        return None;
    }
    let cov = super::uncertainty::shape_covariance(
        samples,
        samples.iter().map(|s| s.weight),
        points,
        sigma,
        &mut scratch.g,
    )?;
    Some((sigma, cov))
}

/// The standard errors of [`fit_standard_errors`] for a least-squares fit with the samples'
/// prior weights (the initial estimate) at scale `sigma`.
pub fn prior_standard_errors(
    samples: &[crate::fit::NormalVariationSample],
    points: usize,
    sigma: f64,
    scratch: &mut StatsScratch,
) -> Option<[f64; 3]> {
    sandwich(
        samples,
        samples.iter().map(|s| s.weight),
        points,
        sigma,
        scratch,
    )
}

/// The standard errors of the covariance of [`super::uncertainty::shape_covariance`].
fn sandwich(
    samples: &[crate::fit::NormalVariationSample],
    weights: impl Iterator<Item = f64>,
    points: usize,
    sigma: f64,
    scratch: &mut StatsScratch,
) -> Option<[f64; 3]> {
    super::uncertainty::shape_covariance(samples, weights, points, sigma, &mut scratch.g)
        .map(|c| c.std_err())
}

/// The number of unknowns of the model of [`noise_scale`].
const NOISE_UNKNOWNS: usize = 14;

/// The scale of the *noise* in the normal variations of `samples`, free of the quadratic
/// model's misfit: the MAD scale of the residuals of a least-squares fit of a model two orders
/// higher than thesis eq. 4.5.
///
/// Why: the residual scale of the quadratic fit at radius `r` is noise plus misfit; on a clean
/// mesh it is misfit only (the curvature varies across the support, `O(r^2)` in `dn`), and a
/// standard error computed from it says the fit is uncertain when it is merely biased, so the
/// ICI rule cannot tell bias from noise. With a point's tangential position `x = (x_u, x_v)`
/// relative to the centre, the normal varies as
/// `n(x) - n(0) = S x + (1/2) C[x, x] + (1/6) Q[x, x, x] + O(|x|^4)`, `C` and `Q` the totally
/// symmetric first and second derivative tensors of the shape operator (Codazzi symmetry, as
/// in thesis §4.4; 4 entries `C_uuu, C_uuv, C_uvv, C_vvv` and 5 entries `Q_uuuu .. Q_vvvv`).
/// For a sample of points `i, j`, with `t = x / h` and the monomials
/// `m(t) = (t_u^2, 2 t_u t_v, t_v^2, t_u^3, 3 t_u^2 t_v, 3 t_u t_v^2, t_v^3)`,
/// `D = m(t_j) - m(t_i)`, the two rows of the fit are
/// `[A/h, 0, 0 | D_0 D_1 D_2 0 | D_3 D_4 D_5 D_6 0]` for `dn_u` and
/// `[0, A_u/h, 0, A_v/h, A_n/h | 0 D_0 D_1 D_2 | 0 D_3 D_4 D_5 D_6]` for `dn_v` (14 unknowns;
/// the factorials and powers of `h` are absorbed in the unknowns; dividing by `h` balances the
/// columns). The model is exact to third order, so the residual is noise plus an `O(r^3)`
/// remainder. The returned scale is `1.4826 median |r_i| sqrt(m / (m - 14))` with
/// `m = 2 min(n, P)` for `n` samples of `P` points (the noise enters per point, see
/// [`fit_standard_errors`]; the degrees-of-freedom factor as in [`initial_standard_errors`]).
///
/// `offsets` are the entries' `p - p_centre` (a [`crate::neighborhood::Neighborhood`]'s),
/// `samples[i].points = [i, j]` index them, and each sample's `A` must be
/// `local(offsets[j]) - local(offsets[i])` in `frame` (as every sampler of this crate forms it:
/// the fit takes `A` from the offsets, see [`SampleBuffer`](crate::fit::SampleBuffer)); the prior
/// weights weigh the fit. `None` when `m <= 28` (too
/// few equations to estimate a scale), the system is singular, or a value is not finite.
pub fn noise_scale(
    samples: &[crate::fit::NormalVariationSample],
    offsets: &[crate::geometry::Vec3],
    frame: &crate::geometry::Frame,
    h: f64,
    scratch: &mut StatsScratch,
) -> Option<f64> {
    // the noise enters per point (see `fit_standard_errors`): 2 components per point
    let m_eq = 2 * samples.len().min(offsets.len());
    if m_eq <= 2 * NOISE_UNKNOWNS || h.is_nan() || h <= 0.0 {
        return None;
    }
    // Each entry's 10 values `P = (local(o) / h, m(t))` once: a sample's values are
    // `P_j - P_i` (the first 3 are `A / h`, as the samplers form `A`).
    let inv_h = 1.0 / h;
    scratch.point_values.clear();
    scratch.point_values.extend(offsets.iter().map(|o| {
        let p = frame.local(o);
        let (u, v) = (p.x * inv_h, p.y * inv_h);
        [
            u,
            v,
            p.z * inv_h,
            u * u,
            2.0 * u * v,
            v * v,
            u * u * u,
            3.0 * u * u * v,
            3.0 * u * v * v,
            v * v * v,
        ]
    }));
    quartic_residual_scale(
        Simd::detect(),
        samples,
        &scratch.point_values,
        m_eq,
        &mut scratch.r,
        &mut scratch.point_sums,
    )
}

/// [`quartic_residual_scale_portable`] on the [`Simd`] path `simd`: on the vector path the
/// portable function compiled with AVX2 enabled, so that its fixed-length row updates use
/// 4-wide vectors (the same operations in the same order on every path, so the same result).
///
/// This kernel keeps a wrapper of its own with the arguments passed directly, instead of a
/// [`crate::simd::Kernel`] struct: measured with cachegrind on the bench
/// `m_estimation_support_2threads/adaptive/10000` (commit f197b3f, 2026-12-24), the struct form
/// leaves the per-sample updates of the entries' sums unvectorised (about 1.4 G instead of
/// 0.45 G instructions in the kernel, 9.82 G instead of 8.70 G in the whole run), most likely
/// because the references it reads from the struct lose their no-alias information.
fn quartic_residual_scale(
    simd: Simd,
    samples: &[crate::fit::NormalVariationSample],
    values: &[[f64; 10]],
    m_eq: usize,
    r: &mut Vec<f64>,
    sums: &mut Vec<([f64; 10], f64)>,
) -> Option<f64> {
    #[cfg(target_arch = "x86_64")]
    if simd.is_vector() {
        // SAFETY: a vector `Simd` token on x86-64 is only made after detecting AVX2 and FMA.
        return unsafe { quartic_residual_scale_avx2(samples, values, m_eq, r, sums) };
    }
    let _ = simd;
    quartic_residual_scale_portable(samples, values, m_eq, r, sums)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn quartic_residual_scale_avx2(
    samples: &[crate::fit::NormalVariationSample],
    values: &[[f64; 10]],
    m_eq: usize,
    r: &mut Vec<f64>,
    sums: &mut Vec<([f64; 10], f64)>,
) -> Option<f64> {
    quartic_residual_scale_portable(samples, values, m_eq, r, sums)
}

/// The fit of [`noise_scale`] from the entries' values `P_i` (`values`): a sample `(i, j)`'s
/// values are `v = P_j - P_i`, so the normal equations' Gram matrix
/// `G = sum_s w_s v_s v_s^T` is the graph-Laplacian form
/// `G = sum_i P_i (d_i P_i - Y_i)^T` (symmetrised), with `d_i = sum w_s` and
/// `Y_i = sum w_s P_other` over the samples `s` that contain entry `i`. That costs 20
/// multiply-adds per sample and 100 per entry instead of 100 per sample (a 5.06 h support
/// holds about 80 entries and up to 600 samples). The residuals likewise come from per-entry
/// products `P_i . x`.
#[inline(always)]
fn quartic_residual_scale_portable(
    samples: &[crate::fit::NormalVariationSample],
    values: &[[f64; 10]],
    m_eq: usize,
    r: &mut Vec<f64>,
    sums: &mut Vec<([f64; 10], f64)>,
) -> Option<f64> {
    use nalgebra::{SMatrix, SVector};
    const N: usize = NOISE_UNKNOWNS;
    // Both rows of a sample carry the same 10 values, at different unknowns: the u-row at
    // (a, b, c | C_uuu, C_uuv, C_uvv | Q_uuuu .. Q_uvvv), the v-row at
    // (b, d, e | C_uuv, C_uvv, C_vvv | Q_uuuv .. Q_vvvv). So the normal equations are
    // `G` (10x10) scattered twice.
    const U: [usize; 10] = [0, 1, 2, 5, 6, 7, 9, 10, 11, 12];
    const V: [usize; 10] = [1, 3, 4, 6, 7, 8, 10, 11, 12, 13];
    sums.clear();
    sums.resize(values.len(), ([0.0; 10], 0.0));
    // the right-hand sides `sum_s w_s v_s b_s` (u and v components)
    let mut gu = [0.0f64; 10];
    let mut gv = [0.0f64; 10];
    for s in samples {
        let [i, j] = s.points.map(|k| k as usize);
        let (pi, pj) = (*values.get(i)?, *values.get(j)?);
        let w = s.weight;
        let (wu, wv) = (w * s.b.x, w * s.b.y);
        sums[i].1 += w;
        sums[j].1 += w;
        for k in 0..10 {
            sums[i].0[k] += w * pj[k];
            sums[j].0[k] += w * pi[k];
            let d = pj[k] - pi[k];
            gu[k] += wu * d;
            gv[k] += wv * d;
        }
    }
    let mut g = [[0.0f64; 10]; 10];
    for (p, (y, d)) in values.iter().zip(sums.iter()) {
        if *d == 0.0 {
            continue;
        }
        let z: [f64; 10] = std::array::from_fn(|k| d * p[k] - y[k]);
        for (row, &pa) in g.iter_mut().zip(p) {
            for (x, &zb) in row.iter_mut().zip(&z) {
                *x += pa * zb;
            }
        }
    }
    let mut mat = SMatrix::<f64, N, N>::zeros();
    let mut rhs = SVector::<f64, N>::zeros();
    for p in 0..10 {
        for q in p..10 {
            let gpq = 0.5 * (g[p][q] + g[q][p]);
            for idx in [&U, &V] {
                let (i, j) = (idx[p], idx[q]);
                mat[(i, j)] += gpq;
                if i != j {
                    mat[(j, i)] += gpq;
                }
            }
        }
        rhs[U[p]] += gu[p];
        rhs[V[p]] += gv[p];
    }
    let x = mat.cholesky()?.solve(&rhs);
    let (xu, xv): ([f64; 10], [f64; 10]) = (
        std::array::from_fn(|k| x[U[k]]),
        std::array::from_fn(|k| x[V[k]]),
    );
    // `P_i . x_u` and `P_i . x_v` per entry, in the first two slots of `sums`
    for (p, (y, _)) in values.iter().zip(sums.iter_mut()) {
        let dot = |c: &[f64; 10]| p.iter().zip(c).map(|(a, b)| a * b).sum::<f64>();
        y[0] = dot(&xu);
        y[1] = dot(&xv);
    }
    r.clear();
    for s in samples {
        let [i, j] = s.points.map(|k| k as usize);
        let (pi, pj) = (&sums[i].0, &sums[j].0);
        let (ru, rv) = (pj[0] - pi[0] - s.b.x, pj[1] - pi[1] - s.b.y);
        r.push(ru * ru + rv * rv);
    }
    // the median of the roots, taking two roots instead of one per sample
    let med = crate::geometry::median_in_place_mapped(r, f64::sqrt)?;
    let sigma = 1.4826 * med * (m_eq as f64 / (m_eq - N) as f64).sqrt();
    sigma.is_finite().then_some(sigma)
}

/// The exponent `p` of the misfit remainder of [`noise_scale`]'s model, `sigma(r)^2 = tau^2 +
/// (beta r^p)^2`: measured `p` = 2.9-3.6 on clean regular meshes (torus, monkey saddle; ratios
/// of the scales at successive radii `1.5^p` = 3.2-4.4).
pub const MISFIT_EXPONENT: f64 = 3.0;

/// The fastest growth of the misfit with the radius that [`extrapolated_noise`] attributes to a
/// smooth surface: `sigma(q r) <= q^4 sigma(r)`. The exponents measured on clean regular meshes
/// are 2.9-3.6 ([`MISFIT_EXPONENT`]); 4 leaves a margin above them. Faster growth is not misfit
/// but a feature entering the outer support (a crease, whose residuals are of the order of the
/// normal jump whatever the radius), where the extrapolation would return a noise of 0 and
/// make every interval a point. Measured (examples/adaptive_compare.rs of commit cc2b691): on the chamfered box
/// at 2% noise, ring 3's mean `|k1|` 0.0052 to 0.0029 and ring 1's 0.119 to 0.110; on the quick
/// bench's 130 adaptive cells no RMS of H worse by more than 2%. With 3 (the extrapolation's own
/// exponent) the crease gains were larger (ring 1 0.082) but the clean 800-face monkey saddle's
/// RMS of H rose 19%, where the misfit grows as `r^3.6`.
pub const MISFIT_EXPONENT_MAX: f64 = 4.0;

/// The factor on the extrapolated scale of [`extrapolated_noise`] before it is capped at the
/// outer scale: with 2 the extrapolation takes effect only where it falls below half the outer
/// scale, i.e. where `inner / outer < 0.56` (for `q = 1.5`, `p = 3`). Measured `inner / outer`
/// (examples/adaptive_compare.rs of commit cc2b691 `scales`, regular 5,000-face torus and monkey saddle): with 1-20%
/// noise 5% quantile 0.60-0.72, median 0.81-0.97; clean, median 0.31. With 1.5 the 20%-noise
/// cylinder's p99 of `|dH|` rose from 0.27 to 0.35 and with 1.0 to 0.88; with 2 no 20%-noise
/// figure changed against the outer scale alone.
pub const EXTRAPOLATION_SLACK: f64 = 2.0;

/// The noise scale at a vertex from the [`noise_scale`]s of two nested supports, `inner` at
/// radius `r` and `outer` at `q r` (`q > 1`): with `sigma(r)^2 = tau^2 + (beta r^p)^2` (noise
/// plus the model's remainder, `p` = [`MISFIT_EXPONENT`]), the two give
/// `tau^2 = (q^(2p) inner^2 - outer^2) / (q^(2p) - 1)`, the scale with the remainder
/// extrapolated away. Returned: `min(outer, EXTRAPOLATION_SLACK x tau)` (`tau = 0` when the
/// difference is negative), `outer` when `inner` is `None` or not finite, and `inner` when
/// `outer > q^4 inner` ([`MISFIT_EXPONENT_MAX`]: growth no smooth misfit shows). On noisy meshes
/// `inner` and `outer` agree (the ratio is 0.93 in the median) and the result is `outer`; on
/// clean meshes `inner / outer` is about 0.3 and the result is a tenth of `outer`.
pub fn extrapolated_noise(inner: Option<f64>, outer: f64, q: f64) -> f64 {
    let Some(inner) = inner.filter(|x| x.is_finite()) else {
        return outer;
    };
    let g = q.powf(2.0 * MISFIT_EXPONENT);
    if !(g > 1.0 && g.is_finite()) {
        return outer;
    }
    if outer > q.powf(MISFIT_EXPONENT_MAX) * inner {
        // faster growth than a smooth surface's misfit: not misfit but a feature (a crease)
        // in the outer support, so the inner scale (noise plus the smaller misfit) bounds the
        // noise
        return inner;
    }
    let tau2 = ((g * inner * inner - outer * outer) / (g - 1.0)).max(0.0);
    outer.min(EXTRAPOLATION_SLACK * tau2.sqrt())
}

/// The whole-surface statistics of the adaptive support: the two inputs of a vertex's fit that
/// are not local to it, so that a caller can compute them once and hand them to every piece of
/// the surface ([`crate::tile`]). A whole-surface run computes them itself, the same way.
///
/// * `median_spacing`: `median(h)` over every vertex or point, `h_v` the mean distance to the
///   `K` nearest ([`crate::neighborhood::SupportRegion::spacing`]); the spacing floor
///   ([`SupportSelector::spacing_floor`]) is `c median(h)`, and the noise anchor's dense test
///   and radii are in its units. An exact order statistic: [`SurfaceStats::from_spacings`]
///   takes every `h_v` (gathered from pieces, in any order), not a mergeable summary.
/// * `mesh_noise`: the mesh's noise `σ_M` ([`crate::neighborhood::AnchoredSpacing::mesh_noise`],
///   step 0 of the noise anchor: the median noise of up to 1,000 fits at vertices as dense as
///   the mesh, picked by their rank among those vertices, so it is computed on the whole mesh);
///   0 on clouds (no noise anchor) and where the mesh shows no noise.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurfaceStats {
    /// `median(h)` over the whole surface (`None` for no vertex).
    pub median_spacing: Option<f64>,
    /// The mesh's noise `σ_M` (0 for none, and on clouds).
    pub mesh_noise: f64,
}

impl SurfaceStats {
    /// The statistics from every vertex's spacing `h_v` (reordered) and the mesh's noise: the
    /// median as [`crate::geometry::median_in_place`] takes it (the middle value, or the mean
    /// of the two middle ones), so that the same values in any order give the same bits.
    pub fn from_spacings(h: &mut [f64], mesh_noise: f64) -> Self {
        Self {
            median_spacing: crate::geometry::median_in_place(h),
            mesh_noise,
        }
    }
}

#[cfg(test)]
mod quartic_kernel_tests {
    use super::*;
    use crate::fit::NormalVariationSample;
    use crate::geometry::Vec3;
    use nalgebra::Vector2;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        /// The quartic fit's scale and residuals on the detected path (AVX2/FMA where the CPU
        /// has them) equal the scalar path's bit for bit, on random entry values and samples
        /// (16 entries: 32 equations for the 14 unknowns).
        #[test]
        fn quartic_residual_scale_equals_the_scalar_path(
            values in prop::collection::vec(prop::array::uniform10(-1.0f64..1.0), 16),
            pairs in prop::collection::vec((0u32..16, 0u32..16, 0.1f64..2.0, -1.0f64..1.0, -1.0f64..1.0), 20..80),
        ) {
            let samples: Vec<NormalVariationSample> = pairs
                .iter()
                .map(|&(i, j, weight, bu, bv)| NormalVariationSample {
                    a: Vec3::zeros(),
                    b: Vector2::new(bu, bv),
                    points: [i, j],
                    leverage_candidate: false,
                    weight,
                })
                .collect();
            let m_eq = 2 * values.len();
            let run = |simd: Simd| {
                let (mut r, mut sums) = (Vec::new(), Vec::new());
                let sigma = quartic_residual_scale(simd, &samples, &values, m_eq, &mut r, &mut sums);
                (sigma.map(f64::to_bits), r.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
            };
            prop_assert_eq!(run(Simd::scalar()), run(Simd::detect()));
        }
    }
}
