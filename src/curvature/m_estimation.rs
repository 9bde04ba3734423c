//! The robust M-estimation of the shape operator (thesis ch. 5): [`MEstimation`].
//!
//! # The algorithm
//!
//! The steps below are those of the default, the adaptive support ([`SupportKind::Adaptive`],
//! [`super::Adaptive::DEFAULT`]); the thesis's rule ([`SupportKind::Fixed`],
//! [`MEstimation::thesis`]) runs steps 1, 2 and 4 to 6 with one radius of `3.0 h`, the
//! thesis's IRLS tolerance `1e-10`, and nothing marked *adaptive*. Each step names the function
//! that does it (private ones in `code`) and, for its rules and constants, the measurement that
//! keeps them, by commit. Steps 1 to 9 run per vertex in `fit_one`, on the thread's scratch
//! (`Scratch`: no allocation per vertex once its buffers have grown; the per-vertex state
//! `Ladder`, `Sequence`, `Solved` and `Chosen` lives on the stack).
//!
//! 0. **Per mesh or cloud** (`fits_mesh`, `fits_cloud_with`): the regions are gathered out to
//!    the selector's largest factor (`gather_options`). *Adaptive*: every centre's spacing `h`
//!    (`spacings`) and their median give the spacing floor (`spacing_floor`,
//!    [`super::Adaptive::SPACING_FLOOR`]: a vertex denser than the mesh has its ladder
//!    continued to `5.06` median spacings; a42e716: `AD_MID` RMS of H geometric mean 0.843 on
//!    the noise suite and 0.940 on the tessellations, the 20%-noise sphere's p99 of `|dH|` 8.2
//!    -> 2.0) and, on meshes, the noise anchor ([`crate::neighborhood::anchor`]: where the
//!    local noise exceeds a tenth of a dense vertex's spacing, `h` is raised to ten times the
//!    noise and the vertex normal becomes a robust jet's; bd4f804: density suite RMS of H,
//!    polar sphere 5% 0.909 -> 0.048, cylinder 5% 3.45 -> 0.123, cone 1% 1.158 -> 0.349,
//!    helicoid 2% 1.319 -> 0.041).
//! 1. **Support region** (`gather_support`): the points within `factor x h` of the centre plus
//!    the core (one-ring / `K` nearest), with the outlier guard of the normals
//!    ([`SupportOptions::robust_normals`], on: a flipped face does not count against the
//!    centre, a centre normal more than 45 degrees from its core's mean is replaced by that
//!    mean, and the initial estimate is then the `K`-nearest fit; cbfd19f: 5,000-face sphere
//!    at 20% noise p99 of `|dH|` 2.04 -> 0.71; cefd67d: 45 degrees wins the sphere at all five
//!    seeds, 29 of 30 (surface, seed) pairs, against 27 at 60 degrees).
//! 2. **Initial estimate** (`initial_estimate`): the one-ring fit of ch. 4 on meshes, the
//!    `K`-nearest centre pairs' fit on clouds, with the softened prior weight
//!    ([`crate::fit::SoftenedInverseSquaredDistance`]; 971356a: noise-free sphere cloud with
//!    PCA normals RMS of `k1` 0.648 -> 0.169, meshes within 0.98-1.02 in geometric mean).
//!    *Adaptive*: the frame is turned onto the estimate's principal directions
//!    (`principal_basis`; bdc3446: without it a rotation of the mesh moved a torus vertex's
//!    `k1` by 1.3e-4).
//!    Then the thin-part test: where the gathered region holds a point of the surface's other
//!    side ([`Neighborhood::other_side_distance`]: its normal more than 90 degrees from the
//!    centre's, behind the centre's tangent plane) nearer than the smallest radius
//!    (`factor(0) h`, 1.5 h adaptive, 3 h fixed), the estimate gets the status
//!    [`Status::Thin`] (docs/robustness.md, "Continuity"); the fit runs as elsewhere.
//! 3. **Candidate 0**, *adaptive* (`enter_initial_candidate`, `initial_candidate`): the initial
//!    fit with its own standard errors, from [`super::Adaptive::MIN_INITIAL_SAMPLES`] = 15
//!    rows (6c947b1); not where the spacing is noise-anchored, and a ring wider than the first
//!    radius only on a noise-free mesh (bd4f804: polar cylinder at 1% RMS of H 0.379 -> 0.019;
//!    67e91ff: clean UV sphere 0.0150, 0.0358 without the exception).
//! 4. **Pruning and ladder** (`Pruning::apply`, `ladder`, `vertex_steps`): points past 90
//!    degrees from the centre normal go (§5.1.1); the radii are `1.5, 2.25, 3.375, 5.06 h`
//!    ([`super::Adaptive::DEFAULT_MIN_FACTOR`], `DEFAULT_RATIO`, `DEFAULT_STEPS`), continued by
//!    up to [`MAX_EXTRA_STEPS`] radii to the spacing floor (step 0).
//! 5. **Per radius** (`fit_radius`), in increasing order:
//!    1. support and samples (`radius_samples`, `subset_within`): the dense pairs, thinned to
//!       [`super::Adaptive::DEFAULT_BUDGET`] = 600 at the source (3671ab5: adaptive / fixed
//!       time 3.83, from 4.8-4.9), or to [`MAX_SUPPORT_PAIRS`] without a budget;
//!    2. *adaptive*, the vertex's noise scale (`update_noise_scale`): the misfit-free
//!       [`super::adaptive::noise_scale`] of steps 1 and 2 combined by
//!       [`super::adaptive::extrapolated_noise`], every candidate's errors rescaled to it
//!       (cb75867: clean regular meshes 1.2-11x the one-ring fit, 4-27x with each fit's own
//!       scale; 1c9b2c5, 78ffbfb);
//!    3. the robust fit (`solve_radius`: `solve_plain`, or `solve_joint` / `joint_refit` for
//!       [`FitModel::Joint`] / [`FitModel::JointRefit`]): [`Irls::solve`] (its steps in
//!       [`crate::robust::irls`]) from the last candidate's solution, from
//!       [`super::Adaptive::MIN_SAMPLES`] = 28 samples (6c947b1: 20%-noise sphere RMS of H 6.9
//!       -> 2.2; dd7db67: mixed sphere 0.47 -> 0.11), Anderson-accelerated (a7a105c: 13.5
//!       instead of 33.7 weighted solves per point on a 100K-point torus cloud, accuracy
//!       geometric mean 0.998), at tolerance [`super::Adaptive::DEFAULT_TOL`] = `1e-6`
//!       (1a71447: 14.2 -> 10.0 iterations per radius, `AD_MID` cells within 4.6% of `1e-10`);
//!       standard errors by [`super::adaptive::fit_covariance`];
//!    4. the candidate test (`is_candidate`): a fit whose system became singular, or whose
//!       inlying samples give fewer equations than unknowns, is no candidate ([`MEstimation`]'s
//!       docs, "Degenerate fits in a sequence"; 1a71447: a clean polar cylinder's RMS of H
//!       3,400 without it).
//! 6. **Decision**, *adaptive* (`decide_at`, [`SupportSelector::decide`]): after every radius
//!    from the noise step on, the selection of [`super::adaptive`] ("The selection, in
//!    steps": ICI, scale jump, consensus, guard, top-down consensus) stops the ladder or fits
//!    the next radius; `chosen_index` reads the decision (a ladder that never stopped returns
//!    its last candidate, one without candidates the initial estimate, `initial_fallback`).
//! 7. **Local checks**, *adaptive* (`local_checks`, `centre_pair_medians`): the upward check
//!    ([`super::Adaptive::recheck_rule`], ratio 0.5; e655e79: chamfered box ring-1 mean `|k1|`
//!    at 1/2/5% noise 0.089/0.109/0.073 -> 0.040/0.037/0.039) and, where it kept the choice,
//!    the downward one ([`super::Adaptive::recheck_down_rule`], ratio 0.3 and scale growth 10;
//!    3067042: clean chamfered box rings 2/3/4 0.094/0.018/0.007 -> 0.015/0.0095/0), guarded
//!    fallbacks included (6c7b66a: the clean box exact from ring 2).
//! 8. **Result and record** (`Chosen::candidate`, `pool_record`): the chosen fit as a
//!    [`RobustFit`] (a fallback status where guarded, or where a reduced initial system was
//!    not moved), and, *adaptive*, the vertex's record for step 9: its slopes and the fits
//!    below and above the choice (none where the choice is guarded, the initial candidate, or
//!    the local checks' own).
//! 9. **Pooled bias**, *adaptive*, once the vertex's 2-ring is fitted (`fit_pooled`,
//!    `pooled_choice`, [`super::bias_pool`]): the 2-ring's median slope of `H` and of
//!    `D = (k1 - k2) / 2` moves the choice to the fit of least estimated error (492c340, ce1f798, c32a08f: `AD_MID` RMS
//!    of H geometric mean 0.881 against no pass), corrects `D`'s bias (8c741f3: RMS of `k1`
//!    0.951), takes `H` from one radius up (6fd2bb9: RMS of H 0.993) or the whole fit one
//!    radius up (75a68ed: 0.980) where a pessimistic bias allows; `pooled_bias_bound` turns
//!    the pooled slopes into bias bounds beside the standard errors.
//! 10. **Output** (`FieldRows`, a row as each vertex's fit is final): principal curvatures and
//!     directions of `[[a, b], [b, d]]` and the diagnostics columns ([`MEstimation`]'s docs).

use super::adaptive::{
    extrapolated_noise, fit_covariance, initial_covariance, noise_scale, Decision, RadiusFit,
    StatsScratch, SupportKind, SupportSelector,
};
use super::uncertainty::ShapeCovariance;
use super::{CurvatureEstimator, Surface};
use crate::field::{Column, CurvatureField, ShapeOperator, Status};
use crate::fit::joint::{
    as_plain, joint_matrix_of, joint_normal_matrix, joint_standard_errors, midpoints_into,
    refit_inflation, refit_within_trust, shape_block, start_from_plain, variance_inflation,
    FitModel, JointBatch, JointScratch, RefitWeights, JOINT_MAX_INFLATION, JOINT_UNKNOWNS,
};
use crate::fit::model::CurvatureBatch;
use crate::fit::ring::{accumulate_one_ring, for_each_ring_face, ring_edge, TensorSystem};
use crate::fit::{
    CentrePairSampler, GeometricWeight, NormalVariationSample, SampleBuffer, Sampler, SamplerKind,
    WeightKind,
};
use crate::geometry::Vec3;
use crate::neighborhood::{Neighborhood, Pruning, SupportOptions, SupportRegion};
use crate::robust::{
    Acceleration, GemanMcClure, Irls, IrlsReport, IrlsWorkspace, LeverageCut, Loss, Mad,
    ScaleEstimator, Termination,
};
use crate::{Error, Result};
use rayon::prelude::*;

/// Per-vertex outcome of the robust fit, kept for the diagnostics columns.
#[derive(Clone, Copy, Debug)]
pub struct RobustFit {
    /// The fitted shape operator.
    pub shape: ShapeOperator,
    /// The solver's report; `None` when IRLS did not run (too few samples: the initial estimate
    /// is returned with `Status::Fallback`).
    pub report: Option<IrlsReport>,
    /// Number of samples in the fit.
    pub samples: usize,
    /// Share of samples whose final weight exceeds half the largest final weight.
    pub inlier_share: Option<f64>,
    /// Radius of the support ball.
    pub radius: f64,
    /// The covariance of the fitted `(a, b, d)` in the frame of `shape`
    /// ([`super::uncertainty`]); `None` where the selector computes no statistics
    /// ([`SupportSelector::needs_statistics`]) or they are undefined.
    pub cov: Option<ShapeCovariance>,
    /// Bounds on the bias of `H` and of `D = (k1 - k2) / 2` at the fit's radius, from the
    /// pooled bias slopes ([`super::uncertainty::bias_bound`]); `None` without the pooled-bias
    /// pass or without slopes.
    pub bias: Option<[f64; 2]>,
}

/// The most pairs a support gives the fit when the support selector sets no budget of its own
/// ([`crate::curvature::SupportSelector::sample_budget`]): past it the pairs are thinned deterministically to
/// about this many (the rule of [`crate::fit::thin_samples`]). A regular mesh's support at
/// the default factor holds 40 to 100 points (800 to 5,000 pairs), so this only applies where
/// a support holds more than 362 points, as the hub of a fan of thousands of triangles does;
/// without it such a vertex would form `n^2 / 2` samples (5e9 bytes at `n` = 10,000).
pub const MAX_SUPPORT_PAIRS: usize = 1 << 16;

/// Robust curvature by M-estimation (E. Kalogerakis, thesis ch. 5; §5.3.1 lists the steps).
///
/// For every vertex (or point) `i`:
/// 1. initial estimate `x_0 = (a, b, c, d, e)`: the one-ring fit of ch. 4 on meshes
///    ([`super::OneRing`]); on point clouds the least-squares fit of the pairs `(i, j)` for the
///    `K` nearest `j`, weighted by the [`GeometricWeight`] (§5.1.4 weights by
///    `1 / |p_j - p_i|^2`, which [`crate::fit::InverseSquaredDistance`] gives up to a factor 2; the
///    default softens it, see step 4);
/// 2. support region: every point within `factor x h` of `p_i` (`h` the mean distance to the
///    `K = 6` nearest points, `factor = 3.0`), plus the one-ring on meshes (§5.1.3;
///    [`crate::neighborhood`]), with geodesic distances on meshes and Euclidean on clouds;
/// 3. pruning of points whose normal, or on meshes an incident face normal, is more than 90
///    degrees from `n_i` (§5.1.1), with the normals guarded against outliers by default (beyond
///    the thesis, [`SupportOptions::robust_normals`]: a face normal flipped against its own
///    vertex's normal does not count, and an `n_i` more than 45 degrees from its one-ring's
///    mean normal is replaced by that mean, the initial estimate then coming from `i`'s pairs
///    with its one-ring; off, the thesis's rule on the raw normals);
/// 4. normal-variation samples from the [`Sampler`] (dense: all pairs, the default; or edges),
///    each with the prior weight of the [`GeometricWeight`]: the thesis's `2 / (d_a^2 + d_b^2)`
///    (§5.1.2, [`crate::fit::InverseSquaredDistance`]) softened by default to
///    `2 / (d_a^2 + d_b^2 + 2 (0.25 h)^2)` ([`crate::fit::SoftenedInverseSquaredDistance`]: a point
///    nearly coincident with the centre no longer dominates the fit; on meshes the change is
///    within a few percent either way, on clouds with estimated normals it removes the gross
///    errors);
/// 5. IRLS ([`Irls`]) with the [`Loss`] (default Geman-McClure, §5.2) on the residuals
///    `r = |X A - B|`, scale from the [`ScaleEstimator`] (default MAD, `1.4826 median |r|`)
///    floored at its value at `x_0`, the 2-sigma leverage cut for samples with a point outside
///    the core (one-ring / `K` nearest), at most 50 iterations, relative tolerance 1e-10, and the
///    lowest-cost iterate returned; the iteration is accelerated by default (safeguarded
///    Anderson acceleration, [`crate::robust::acceleration`]: the same convergence test on the
///    plain IRLS step, about 13 instead of 34 weighted solves per point on a 100K-point torus
///    cloud; [`MEstimation::with_acceleration`] with [`Acceleration::None`] runs the thesis's
///    plain iteration);
/// 6. principal curvatures and directions from `[[a, b], [b, d]]`.
///
/// The model of step 5 is thesis eq. 4.5 by default; [`MEstimation::with_fit_model`] with
/// [`FitModel::Joint`] fits the curvature's first derivative along with it
/// ([`crate::fit::joint`]). With a selector that compares fits
/// ([`SupportSelector::needs_statistics`]), every fit of a vertex is written in the initial
/// estimate's principal basis, not the frame's arbitrary one, so that the selector's
/// entry-by-entry comparisons turn with the mesh.
///
/// Swapping the loss is one line:
/// ```
/// use curvest::curvature::{CurvatureEstimator, MEstimation, Surface};
/// use curvest::geometry::{MeshGeometry, NormalWeighting};
/// use curvest::robust::Huber;
/// use curvest::synthetic::icosphere;
/// let m = icosphere(2, 1.0).unwrap();
/// let geom = MeshGeometry::new(&m.mesh, NormalWeighting::Max);
/// let huber = MEstimation::default().with_loss(Huber::DEFAULT);
/// let field = huber.estimate(Surface::Mesh(&geom)).unwrap();
/// let k = field.values[0].unwrap();
/// assert!((k.k1 - 1.0).abs() < 1e-9 && (k.k2 - 1.0).abs() < 1e-9);
/// ```
///
/// Diagnostics columns (after the contract's ten): `iterations` (weighted solves), `termination`
/// (0 converged, 1 max-iterations, 2 degenerate-system, 3 zero-scale, 4 non-finite; empty when
/// IRLS did not run), `sigma` (the returned iterate's scale), `inlier_share` (share of samples
/// whose final weight exceeds half the largest), `samples`, `support_radius` (the radius of the
/// returned fit: with [`super::Adaptive`] the radius it chose for the principal curvatures;
/// the mean curvature may come from the next radius up, [`super::bias_pool`], "The mean's own
/// radius").
///
/// The support selector ([`MEstimation::with_support_selector`], [`super::adaptive`]): the
/// default [`SupportKind::Adaptive`] fits 4 radii from `1.5 h` to `5.06 h` (more where the
/// vertex is denser than the mesh; on meshes, `h` raised to ten times the local noise where
/// that exceeds a tenth of the spacing, [`crate::neighborhood::anchor`]) and picks one per
/// vertex by the ICI rule;
/// `MEstimation::default().with_support_selector(SupportKind::Fixed)` is the thesis's single
/// `factor x h` support.
///
/// Degenerate fits in a sequence: when a selector fits several radii, a radius whose IRLS
/// stopped with [`Termination::DegenerateSystem`] is not a candidate, and the next radius
/// starts from the last candidate's solution. Such a stop means the robust weights left fewer
/// well-placed samples than the 5 unknowns need (on clean meshes, where the scale is tiny,
/// most samples can fall beyond the leverage cut), so the returned iterate is not determined
/// by that radius's samples: it is the warm start unchanged, or it has drifted along the
/// undetermined direction. Measured (examples/adaptive_compare.rs of commit cc2b691, clean polar cylinder of
/// 5,000 faces): at one vertex near the dense pole the 2.25 h and 3.375 h fits stopped
/// degenerate at the warm start and still counted as candidates that agreed with it; at the
/// tolerance `1e-6` the 5.06 h fit drifted to `|x|` about 3e6 over 25 iterations and the next
/// radius started there (`|H| = 1.6e5`, the cell's RMS of H 3,400). With the rule that cell's
/// RMS of H is 0.157 at `1e-10` and 0.166 at `1e-6` (0.159 at `1e-10` before it); at `1e-10`
/// no `AD_MID` cell is worse by more than 2%, and the p99 of `|dH|` of 2 cells is better, by
/// up to 11%. The single fit of [`SupportKind::Fixed`] has no other candidate and keeps its
/// lowest-cost iterate. For the same reason a fit in a sequence is no candidate when its
/// inlying samples (final weight above half the largest) give fewer equations (two each) than
/// the model has unknowns: the weights are not exactly zero, so the system is not singular,
/// but the solution is fixed by a handful of samples. Measured: with
/// [`FitModel::Joint`] on the clean polar monkey saddle of 5,000 faces, IRLS at the vertices
/// beside the pole's fan ended after 50 iterations with 3 of 435 samples inlying, at `|dH|` up
/// to 6.3.
#[derive(Clone, Debug)]
pub struct MEstimation<
    L = GemanMcClure,
    S = Mad,
    Sm = SamplerKind,
    W = WeightKind,
    Sel = SupportKind,
> {
    /// The robust loss.
    pub loss: L,
    /// The scale estimator.
    pub scale: S,
    /// How samples are drawn from the support.
    pub sampler: Sm,
    /// The prior weight of each sample.
    pub weight: W,
    /// Support-region size (`factor`, `knn`).
    pub support: SupportOptions,
    /// Normal-angle pruning.
    pub pruning: Pruning,
    /// IRLS iteration cap (thesis: 50).
    pub max_iter: usize,
    /// IRLS relative tolerance (thesis: 1e-10).
    pub tol: f64,
    /// Leverage cut for non-core samples (thesis: 2 sigma).
    pub leverage: Option<LeverageCut>,
    /// Floor sigma at its initial value (thesis §5.2).
    pub floor_at_initial: bool,
    /// The acceleration of the IRLS iteration ([`crate::robust::acceleration`]; default
    /// [`Acceleration::ANDERSON`], safeguarded Anderson acceleration of depth 3, which reaches
    /// the thesis's convergence test in about 40% of the plain iteration's solves;
    /// [`Acceleration::None`] is the thesis's plain iteration).
    pub acceleration: Acceleration,
    /// Which support radii are fitted and which fit is returned (default
    /// [`SupportKind::Adaptive`]; [`SupportKind::Fixed`] is the thesis's single radius,
    /// [`MEstimation::thesis`]; [`super::adaptive`]).
    pub selector: Sel,
    /// The normal-variation model of every IRLS fit (default [`FitModel::Plain`], thesis
    /// eq. 4.5; [`FitModel::Joint`] adds the curvature's derivative as unknowns,
    /// [`FitModel::JointRefit`] solves that larger model once with the plain robust fit's final
    /// weights; [`crate::fit::joint`]). The initial estimate (the one-ring or `K`-nearest fit) is
    /// always the plain model's.
    pub model: FitModel,
    /// The whole surface's statistics ([`super::SurfaceStats`]: the median spacing and the
    /// mesh's noise) when the caller gives them, for a piece of a larger surface
    /// ([`crate::tile`]); `None` (the default): computed from the surface estimated on.
    pub stats: Option<super::SurfaceStats>,
}

impl Default for MEstimation {
    fn default() -> Self {
        Self {
            loss: GemanMcClure::DEFAULT,
            scale: Mad::DEFAULT,
            sampler: SamplerKind::Dense,
            weight: WeightKind::default(),
            support: SupportOptions::default(),
            pruning: Pruning::default(),
            max_iter: 50,
            tol: 1e-10,
            leverage: Some(LeverageCut::DEFAULT),
            floor_at_initial: true,
            acceleration: Acceleration::ANDERSON,
            selector: SupportKind::Adaptive,
            model: FitModel::Plain,
            stats: None,
        }
    }
}

impl MEstimation {
    /// The thesis's fit (ch. 5): the default configuration with the single support radius
    /// `3.0 h` of [`SupportKind::Fixed`] instead of the adaptive selection.
    ///
    /// ```
    /// use curvest::curvature::{MEstimation, SupportKind};
    /// assert_eq!(MEstimation::thesis().selector, SupportKind::Fixed);
    /// assert_eq!(MEstimation::default().selector, SupportKind::Adaptive);
    /// ```
    pub fn thesis() -> Self {
        Self {
            selector: SupportKind::Fixed,
            ..Self::default()
        }
    }
}

impl<L, S, Sm, W, Sel> MEstimation<L, S, Sm, W, Sel> {
    /// Rebuilds the estimator with its five strategy values mapped by `f` (the other options
    /// kept): the one place the typed `with_*` setters below go through.
    fn map_strategies<L2, S2, Sm2, W2, Sel2>(
        self,
        f: impl FnOnce(L, S, Sm, W, Sel) -> (L2, S2, Sm2, W2, Sel2),
    ) -> MEstimation<L2, S2, Sm2, W2, Sel2> {
        let (loss, scale, sampler, weight, selector) = f(
            self.loss,
            self.scale,
            self.sampler,
            self.weight,
            self.selector,
        );
        MEstimation {
            loss,
            scale,
            sampler,
            weight,
            support: self.support,
            pruning: self.pruning,
            max_iter: self.max_iter,
            tol: self.tol,
            leverage: self.leverage,
            floor_at_initial: self.floor_at_initial,
            acceleration: self.acceleration,
            selector,
            model: self.model,
            stats: self.stats,
        }
    }

    /// Replaces the loss (e.g. `Huber::DEFAULT`, `LossKind::parse("tukey")?`).
    pub fn with_loss<L2: Loss>(self, loss: L2) -> MEstimation<L2, S, Sm, W, Sel> {
        self.map_strategies(|_, s, sm, w, sel| (loss, s, sm, w, sel))
    }

    /// Replaces the scale estimator.
    pub fn with_scale<S2: ScaleEstimator>(self, scale: S2) -> MEstimation<L, S2, Sm, W, Sel> {
        self.map_strategies(|l, _, sm, w, sel| (l, scale, sm, w, sel))
    }

    /// Replaces the sampler (dense or edge).
    pub fn with_sampler<Sm2: Sampler>(self, sampler: Sm2) -> MEstimation<L, S, Sm2, W, Sel> {
        self.map_strategies(|l, s, _, w, sel| (l, s, sampler, w, sel))
    }

    /// Replaces the geometric weight.
    pub fn with_weight<W2: GeometricWeight>(self, weight: W2) -> MEstimation<L, S, Sm, W2, Sel> {
        self.map_strategies(|l, s, sm, _, sel| (l, s, sm, weight, sel))
    }

    /// Replaces the support selector ([`super::adaptive::Fixed`], [`super::Adaptive`], or the runtime
    /// [`SupportKind`]).
    pub fn with_support_selector<Sel2: SupportSelector>(
        self,
        selector: Sel2,
    ) -> MEstimation<L, S, Sm, W, Sel2> {
        self.map_strategies(|l, s, sm, w, _| (l, s, sm, w, selector))
    }

    /// Sets the support options (factor and `K`).
    pub fn with_support(mut self, support: SupportOptions) -> Self {
        self.support = support;
        self
    }

    /// Sets the whole surface's statistics ([`MEstimation::stats`]).
    pub fn with_surface_stats(mut self, stats: Option<super::SurfaceStats>) -> Self {
        self.stats = stats;
        self
    }

    /// Sets the IRLS iteration cap.
    pub fn with_max_iter(mut self, n: usize) -> Self {
        self.max_iter = n;
        self
    }

    /// Sets the IRLS tolerance (finite, `>= 0`).
    pub fn with_tol(mut self, tol: f64) -> Result<Self> {
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "tol",
                reason: format!("must be finite and >= 0, got {tol}"),
            });
        }
        self.tol = tol;
        Ok(self)
    }

    /// Sets the acceleration of the IRLS iteration (validates an Anderson depth).
    pub fn with_acceleration(mut self, acceleration: Acceleration) -> Result<Self> {
        acceleration.validate()?;
        self.acceleration = acceleration;
        Ok(self)
    }

    /// Sets (or with `None` removes) the leverage cut.
    pub fn with_leverage(mut self, cut: Option<LeverageCut>) -> Self {
        self.leverage = cut;
        self
    }

    /// Sets the normal-variation model of the IRLS fits ([`MEstimation::model`]).
    pub fn with_fit_model(mut self, model: FitModel) -> Self {
        self.model = model;
        self
    }

    /// Sets the pruning angle.
    pub fn with_pruning(mut self, pruning: Pruning) -> Self {
        self.pruning = pruning;
        self
    }
}

/// Whether `order` holds every index of `0..n` exactly once.
fn is_permutation(order: &[u32], n: usize) -> bool {
    let mut seen = vec![false; n];
    order.len() == n
        && order
            .iter()
            .all(|&v| (v as usize) < n && !std::mem::replace(&mut seen[v as usize], true))
}

/// What the fit on a mesh prepares before the per-vertex fits
/// ([`MEstimation::with_mesh_support`]).
#[derive(Clone, Debug)]
pub struct MeshPrep {
    /// Every vertex's spacing `h_v` (empty where the selector reads no statistic).
    pub h: Vec<f64>,
    /// The whole surface's statistics the fit uses (given, or computed from this mesh).
    pub stats: super::SurfaceStats,
    /// The spacing floor `c median(h)` (0 for none).
    pub floor: f64,
    /// Where vertices can be noise-anchored (the anchor on and the mesh's noise above 0):
    /// `(τ median(h), c median(h))`, the spacing below which a vertex is examined and the
    /// radius of its noise fit ([`crate::neighborhood::NoiseAnchor`]).
    pub noise_fits: Option<(f64, f64)>,
    /// The rings the pooled-bias pass reads ([`MEstimation::pooled_rings`]).
    pub pool_rings: usize,
}

/// Per-thread scratch of the robust fit.
struct Scratch<T> {
    region: T,
    nb: Neighborhood,
    sub: Neighborhood,
    samples: SampleBuffer,
    /// The samples of the current radius, laid out for IRLS.
    batch: CurvatureBatch,
    init: SampleBuffer,
    irls: IrlsWorkspace,
    stats: StatsScratch,
    /// The samples' midpoints and the standard errors' scratch of [`FitModel::Joint`].
    mid: Vec<[f64; 2]>,
    joint_batch: JointBatch,
    joint: JointScratch,
    /// The refit's sample weights ([`FitModel::JointRefit`]).
    refit: RefitWeights,
    fits: Vec<RadiusFit>,
    /// The local check's residuals and per-fit medians ([`SupportSelector::recheck`]).
    residuals: Vec<f64>,
    medians: Vec<f64>,
    shares: Vec<Option<f64>>,
    /// The covariance of each fit's `(a, b, d)`, beside `fits` ([`super::uncertainty`]).
    covs: Vec<Option<ShapeCovariance>>,
    reports: Vec<IrlsReport>,
    /// The region's spacing floor ([`SupportOptions::min_spacing`]; 0 for none).
    spacing_floor: f64,
    /// The mesh's noise ([`crate::neighborhood::AnchoredSpacing::mesh_noise`]; 0 for none).
    mesh_noise: f64,
    /// The last vertex's record for the pooled-bias pass (with [`SupportSelector::bias_pooling`]).
    pool: Option<PoolRecord>,
}

/// A vertex's result: its robust fit and status, or why it has none.
type VertexFit = std::result::Result<(RobustFit, Status), Status>;

/// A vertex's share of the pooled-bias pass ([`super::bias_pool`]): its bias slopes and the
/// fits the pass may choose from: the chosen one (`None` when the choice is fixed: guarded, or
/// the initial candidate), the IRLS fits below it, up to
/// [`super::bias_pool::BiasPooling::max_down`] of them, in order, and the fitted ones above
/// it, up to [`super::bias_pool::BiasPooling::reach_up`]. A vertex with a record has a fit
/// (`Ok`), whose shape operator's frame is the one the candidates are written in (its normal
/// signs the neighbours' slopes of `H`); the pass keeps that frame, so the record holds no
/// copy of it.
struct PoolRecord {
    slope: Option<super::bias_pool::Slope>,
    /// The deviator's slope (with [`super::bias_pool::BiasPooling::deviator`]).
    deviator_slope: Option<super::bias_pool::Slope>,
    chosen: Option<RadiusFit>,
    /// The candidates below the chosen fit, then those above it, in one slice of exactly their
    /// number (one allocation a vertex, none where the choice is fixed).
    candidates: Box<[Candidate]>,
    /// How many of `candidates` are below the chosen fit.
    below: usize,
}

/// A vertex's bias slopes, from its [`PoolRecord`], and the normal of its fit's frame (which
/// signs its slope of `H` against a neighbour's), kept for every vertex until the fitting ends:
/// what the pooled-bias pass and the bias bounds read of a neighbour. All `None` for a vertex
/// without a record.
#[derive(Clone, Copy, Default)]
struct VertexSlopes {
    mean: Option<super::bias_pool::Slope>,
    deviator: Option<super::bias_pool::Slope>,
    normal: Option<crate::geometry::Vec3>,
}

/// The candidates of a vertex whose choice the pooled-bias pass may change: the rest of its
/// [`PoolRecord`].
struct Pending {
    chosen: RadiusFit,
    /// As [`PoolRecord::candidates`].
    candidates: Box<[Candidate]>,
    below: usize,
}

impl Pending {
    /// The candidates below the chosen fit, in order.
    fn lower(&self) -> &[Candidate] {
        &self.candidates[..self.below]
    }

    /// The candidates above the chosen fit, in order.
    fn upper(&self) -> &[Candidate] {
        &self.candidates[self.below..]
    }
}

/// A vertex with a record, waiting in [`MEstimation::fit_pooled`] for the fits of its rings:
/// its fit and, where the pass may change the choice, the candidates.
struct Waiting {
    vertex: u32,
    fit: VertexFit,
    pending: Option<Pending>,
}

/// A vertex's outcome of the pooled-bias pass: the candidate that replaces the choice (an
/// index into the lower candidates, the chosen fit and the upper candidates, in order), and
/// the bias-corrected shape-operator entries `(a, b, d)` of the final fit.
struct Choice {
    replacement: Option<usize>,
    shape: Option<[f64; 3]>,
}

impl Choice {
    /// The fit in `slot` with the choice made: the replacing candidate's fit in the slot's
    /// frame (a `thin` status kept), then the corrected entries.
    fn apply(self, slot: &mut VertexFit, p: &Pending) {
        let Ok((fit, _)) = slot.as_ref() else {
            return;
        };
        let frame = fit.shape.frame;
        if let Some(k) = self.replacement {
            let c = if k < p.below {
                &p.candidates[k]
            } else {
                &p.candidates[k - 1]
            };
            let thin = matches!(slot, Ok((_, Status::Thin)));
            *slot = Ok(c.robust_fit(frame));
            if let (true, Ok((_, status))) = (thin, slot.as_mut()) {
                *status = Status::Thin;
            }
        }
        if let (Some([a, b, d]), Ok((fit, _))) = (self.shape, slot.as_mut()) {
            fit.shape = ShapeOperator::new(frame, a, b, d);
        }
    }
}

/// The pooled-bias pass's per-thread scratch: a vertex's rings, their slopes, the candidate
/// fits in order, and the values [`super::bias_pool::Pooled::of`] sorts.
struct PassScratch {
    seen: Vec<u32>,
    slopes: Vec<super::bias_pool::Slope>,
    fits: Vec<RadiusFit>,
    values: Vec<f64>,
}

/// How many centres [`MEstimation::fit_all`] fits before it hands their fits on (and, with the
/// pooled-bias pass, decides the vertices whose rings are complete): 16,384 (31 blocks at 1M
/// faces). What is held is the fits of one block and of the vertices whose rings cross its
/// border. A block ends on a thread waiting for the last task's fits, a few dozen vertices
/// (rayon's tasks hold at least 64), well below 1% of a block's time.
const FIT_BLOCK: usize = 1 << 14;

/// The blocks [`MEstimation::fit_all`] fits in: how many centres each, and the visiting order
/// they cut (`None`: the index order).
#[derive(Clone, Copy)]
struct Blocks<'a> {
    size: usize,
    order: Option<&'a [u32]>,
}

impl Blocks<'_> {
    /// The positions in visiting order of each block of `n` centres.
    fn ranges(self, n: usize) -> impl ExactSizeIterator<Item = std::ops::Range<usize>> {
        let size = self.size.max(1);
        (0..n.div_ceil(size)).map(move |b| b * size..n.min((b + 1) * size))
    }

    /// The centre at position `i` of the visiting order.
    fn vertex(self, i: usize) -> usize {
        self.order.map_or(i, |o| o[i] as usize)
    }

    /// The block of position `i`.
    fn of(self, i: usize) -> usize {
        i / self.size.max(1)
    }
}

/// A fit the pooled-bias pass may return instead of the chosen one, with what its
/// [`RobustFit`] needs.
struct Candidate {
    fit: RadiusFit,
    report: Option<IrlsReport>,
    share: Option<f64>,
    cov: Option<ShapeCovariance>,
    status: Status,
}

impl Candidate {
    fn robust_fit(&self, frame: crate::geometry::Frame) -> (RobustFit, Status) {
        let f = &self.fit;
        (
            RobustFit {
                shape: ShapeOperator::new(frame, f.x[0], f.x[1], f.x[3]),
                report: self.report,
                samples: f.samples,
                inlier_share: self.share,
                radius: f.radius,
                cov: self.cov,
                bias: None,
            },
            self.status,
        )
    }
}

/// The most radii a vertex's sequence is continued by beyond [`SupportSelector::steps`] to
/// reach the spacing floor ([`SupportSelector::spacing_floor`]): 4 (a factor `q^4 = 5` for the
/// default ratio).
pub const MAX_EXTRA_STEPS: usize = 4;

/// How the initial estimate of a vertex is made.
#[derive(Clone, Copy)]
enum Initial<'a> {
    OneRing(&'a crate::geometry::MeshGeometry<'a>),
    KNearest,
}

/// Step 1, the support region: gathers `v`'s region into `s.nb` ([`SupportRegion::gather`])
/// and returns its centre frame with the kind of initial estimate: the `K`-nearest fit where
/// the centre normal was replaced by its core's mean ([`SupportOptions::robust_normals`]),
/// since the one-ring fit would use the outlier normal while the centre's pairs with its core
/// see the replaced one.
fn gather_support<'a, R: SupportRegion>(
    region: &R,
    initial: Initial<'a>,
    v: usize,
    s: &mut Scratch<R::Scratch>,
) -> std::result::Result<(crate::geometry::Frame, Initial<'a>), Status> {
    region.gather(v, &mut s.region, &mut s.nb);
    let frame = s.nb.centre_frame().ok_or(Status::NoNormal)?;
    let initial = if s.nb.centre_normal_replaced {
        Initial::KNearest
    } else {
        initial
    };
    Ok((frame, initial))
}

/// The ladder of one vertex (step 4): the radii `factor(k, base) h`, `k < steps`.
#[derive(Clone, Copy)]
struct Ladder {
    /// The estimator's support factor ([`SupportOptions::factor`]).
    base: f64,
    /// The vertex's spacing (mean distance to the `K` nearest of the pruned support).
    h: f64,
    /// The number of radii (`vertex_steps`).
    steps: usize,
    /// Whether the fits get standard errors ([`SupportSelector::needs_statistics`]).
    stats: bool,
    /// The step of the noise scale ([`SupportSelector::noise_step`], with statistics and
    /// more than one radius only).
    noise_step: Option<usize>,
}

impl Ladder {
    /// The support of the current radius: the gathered region `nb` for a single radius, its
    /// subset `sub` ([`subset_within`]) otherwise.
    #[inline]
    fn support<'a>(&self, nb: &'a Neighborhood, sub: &'a Neighborhood) -> &'a Neighborhood {
        if self.steps == 1 {
            nb
        } else {
            sub
        }
    }
}

/// What the sequence of radii carries from one radius to the next (step 5).
struct Sequence {
    /// The plain model's warm start: the last candidate's solution (first `x_0`).
    start: [f64; 5],
    /// The joint model's warm start: its last finite solution (first `x_0`, no derivative).
    joint_start: [f64; JOINT_UNKNOWNS],
    /// The noise scale of the samples of the step before the noise step.
    inner_scale: Option<f64>,
    /// The vertex's noise scale, once the noise step is reached.
    noise: Option<f64>,
    /// The number of samples of the last radius.
    last_samples: usize,
}

impl Sequence {
    fn new(x0: &[f64; 5]) -> Self {
        Self {
            start: *x0,
            joint_start: start_from_plain(x0),
            inner_scale: None,
            noise: None,
            last_samples: 0,
        }
    }
}

/// One radius's robust fit (step 5.3), as the plain model's `(a, b, c, d, e)`.
struct Solved {
    report: IrlsReport,
    x: [f64; 5],
    std_err: Option<[f64; 3]>,
    cov: Option<ShapeCovariance>,
    /// The unknowns of the model fitted (5 plain, [`JOINT_UNKNOWNS`] joint).
    unknowns: f64,
}

/// Step 5.4, whether a radius's fit is a candidate. In a sequence, a fit whose weighted system
/// became singular, or that rests on fewer samples than its unknowns need (its inlying samples
/// give two equations each; [`effective_samples`] of the final weights), is not
/// ([`MEstimation`]'s docs, "Degenerate fits in a sequence"); the single fit of a one-radius
/// ladder has no other candidate and is kept.
#[inline]
fn is_candidate(ladder: &Ladder, solved: &Solved, final_weights: &[f64]) -> bool {
    let carried = 2.0 * effective_samples(final_weights);
    !(ladder.steps > 1
        && (solved.report.termination == Termination::DegenerateSystem
            || carried < solved.unknowns))
}

/// The decision as the chosen candidate's index (at most the last one) and whether the guard
/// chose it as a fallback; a sequence that did not stop returns its last candidate; `None`
/// without candidates.
#[inline]
fn chosen_index(decision: Decision, candidates: usize) -> Option<(usize, bool)> {
    let (index, guarded) = match decision {
        Decision::Select(i) => (i, false),
        Decision::Fallback(i) => (i, true),
        Decision::Continue if candidates > 0 => (candidates - 1, false),
        Decision::Continue => return None,
    };
    Some((index.min(candidates - 1), guarded))
}

/// The result where no radius could be fitted: the initial estimate, [`Status::Fallback`].
fn initial_fallback(
    frame: crate::geometry::Frame,
    x0: &[f64; 5],
    samples: usize,
    radius: f64,
) -> (RobustFit, Status) {
    (
        RobustFit {
            shape: ShapeOperator::new(frame, x0[0], x0[1], x0[3]),
            report: None,
            samples,
            inlier_share: None,
            radius,
            cov: None,
            bias: None,
        },
        Status::Fallback,
    )
}

/// A vertex's choice after the local checks (step 7): what its result and its record for the
/// pooled-bias pass are made from.
struct Chosen {
    /// The candidate returned (before the pooled-bias pass).
    index: usize,
    /// The candidate the selector decided on, before the local checks.
    decided: usize,
    /// Whether the guard chose it as a fallback ([`Decision::Fallback`]).
    guarded: bool,
    /// The number of candidates before the IRLS fits (1 with the initial candidate).
    offset: usize,
    /// Whether the initial estimate's system dropped unknowns.
    reduced: bool,
}

impl Chosen {
    /// Candidate `k` of the sequence with what its [`RobustFit`] needs: the initial candidate
    /// has no IRLS report; a fit is a fallback where `guarded`, or where the initial estimate
    /// was reduced and the fit did not move from it.
    fn candidate<T>(&self, s: &Scratch<T>, k: usize, guarded: bool) -> Candidate {
        let report = k.checked_sub(self.offset).map(|i| s.reports[i]);
        let unmoved = report.is_none_or(|r| k == self.offset && r.best_iteration == 0);
        Candidate {
            fit: s.fits[k],
            report,
            share: s.shares[k],
            cov: s.covs[k],
            status: if guarded || (self.reduced && unmoved) {
                Status::Fallback
            } else {
                Status::Ok
            },
        }
    }
}

impl<L, S, Sm, W, Sel> MEstimation<L, S, Sm, W, Sel>
where
    L: Loss + Clone,
    S: ScaleEstimator + Clone,
    Sm: Sampler,
    W: GeometricWeight,
    Sel: SupportSelector,
{
    fn irls(&self) -> Irls<L, S> {
        let mut irls = Irls::new(self.loss.clone(), self.scale.clone());
        irls.max_iter = self.max_iter;
        irls.tol = self
            .selector
            .tolerance()
            .map_or(self.tol, |t| t.max(self.tol));
        irls.leverage = self.leverage;
        irls.floor_at_initial = self.floor_at_initial;
        irls.acceleration = self.acceleration;
        irls.record_weights = true;
        irls
    }

    /// The support options the neighbourhoods are gathered with: the largest factor the
    /// selector asks for.
    fn gather_options(&self) -> Result<SupportOptions> {
        let steps = self.selector.steps();
        if steps == 0 {
            return Err(Error::InvalidParameter {
                name: "support",
                reason: "the support selector has no radius".into(),
            });
        }
        let base = self.support.factor;
        let max = (0..steps)
            .map(|k| self.selector.factor(k, base))
            .fold(0.0f64, f64::max);
        Ok(self
            .support
            .with_factor(max)?
            .with_robust_normals(self.support.robust_normals || self.selector.robust_normals()))
    }

    /// The number of radii fitted at a vertex of spacing `h`: the selector's
    /// [`SupportSelector::steps`], continued (by at most [`MAX_EXTRA_STEPS`]) while the next
    /// radius is within the region gathered with the spacing floor `floor`
    /// ([`SupportSelector::spacing_floor`]): `factor(k) h <= factor(steps - 1) floor`.
    fn vertex_steps(&self, h: f64, base: f64, floor: f64) -> usize {
        let steps = self.selector.steps();
        if steps < 2 || floor.is_nan() || floor <= h {
            return steps;
        }
        let reach = self.selector.factor(steps - 1, base) * floor;
        let mut n = steps;
        while n < steps + MAX_EXTRA_STEPS && self.selector.factor(n, base) * h <= reach {
            n += 1;
        }
        n
    }

    /// The spacing floor of the selector ([`SupportSelector::spacing_floor`]) given the
    /// median spacing over the centres: its fraction of that median; `None` without a floor
    /// (or for a single radius, or a median of 0).
    fn spacing_floor(&self, median: Option<f64>) -> Option<f64> {
        let c = self
            .selector
            .spacing_floor()
            .filter(|_| self.selector.steps() > 1)?;
        let median = median?;
        (median > 0.0 && median.is_finite()).then_some(c * median)
    }

    /// Whether the fit needs every centre's spacing before it starts (for the spacing floor or
    /// the noise anchor).
    fn needs_spacings(&self) -> bool {
        (self.selector.spacing_floor().is_some() && self.selector.steps() > 1)
            || self.selector.noise_anchor().is_some()
    }

    /// The robust fit at every vertex of a region provider, in parallel, each vertex's final
    /// fit handed to `sink` (in no particular order) as soon as it is final, so that the caller
    /// need not hold every fit: the output field's rows take them ([`FieldRows`]).
    ///
    /// The centres run in blocks of `block` in the region's locality order when it has one (each
    /// fit is independent of the others, so only the order of the work changes). With
    /// [`SupportSelector::bias_pooling`], `neighbours` (the mesh's edges or the cloud's `K`
    /// nearest; built by the caller only when asked: `neighbours()` is called once) give the
    /// rings the bias slopes are pooled over ([`super::bias_pool`], [`MEstimation::fit_pooled`]).
    #[allow(clippy::too_many_arguments)]
    fn fit_all<'g, R: SupportRegion>(
        &self,
        region: &R,
        initial: Initial<'_>,
        floor: f64,
        mesh_noise: f64,
        neighbours: impl FnOnce() -> std::borrow::Cow<'g, crate::geometry::Csr>,
        block: usize,
        sink: &mut dyn FnMut(usize, VertexFit),
    ) {
        let irls = self.irls();
        let scratch = || Scratch {
            region: region.scratch(),
            nb: Neighborhood::new(),
            sub: Neighborhood::new(),
            samples: SampleBuffer::new(),
            batch: CurvatureBatch::new(),
            init: SampleBuffer::new(),
            irls: IrlsWorkspace::new(),
            stats: StatsScratch::default(),
            mid: Vec::new(),
            joint_batch: JointBatch::new(),
            joint: JointScratch::default(),
            refit: RefitWeights::default(),
            fits: Vec::new(),
            residuals: Vec::new(),
            medians: Vec::new(),
            shares: Vec::new(),
            covs: Vec::new(),
            reports: Vec::new(),
            spacing_floor: floor,
            mesh_noise,
            pool: None,
        };
        let order = region
            .visit_order()
            .filter(|o| is_permutation(o, region.len()));
        let blocks = Blocks { size: block, order };
        let Some(pool) = self.selector.bias_pooling() else {
            for range in blocks.ranges(region.len()) {
                let fits: Vec<(u32, VertexFit)> = range
                    .into_par_iter()
                    .with_min_len(64)
                    .map_init(scratch, |s, i| {
                        let v = blocks.vertex(i);
                        (v as u32, self.fit_one(region, initial, &irls, v, s))
                    })
                    .collect();
                for (v, fit) in fits {
                    sink(v as usize, fit);
                }
            }
            return;
        };
        let graph = neighbours();
        self.fit_pooled(region, initial, &irls, blocks, scratch, &graph, pool, sink);
    }

    /// [`MEstimation::fit_all`] with the pooled-bias pass (steps 1-9), streamed: the centres
    /// are fitted in blocks (of [`FIT_BLOCK`] by default) in visiting order, and a vertex with
    /// a record waits, with its fit and the candidates the pass may move to, only until every
    /// vertex of its rings has been fitted (the block of the last of them). Then the pass
    /// decides it ([`MEstimation::pooled_choice`]), its bias bounds are computed
    /// ([`pooled_bias_bound`]), and its fit goes to the sink. A decision reads only the rings'
    /// slopes and the normals of their fits, which the pass never changes, so the result is
    /// the same in any order and for any block size. What is held at a time is every vertex's
    /// slopes and normal ([`VertexSlopes`], 80 bytes) and the fits and candidates of one block
    /// and of the vertices waiting across its border, not every vertex's fit (300 bytes),
    /// record and candidates (about 735).
    #[allow(clippy::too_many_arguments)]
    fn fit_pooled<R: SupportRegion>(
        &self,
        region: &R,
        initial: Initial<'_>,
        irls: &Irls<L, S>,
        blocks: Blocks<'_>,
        scratch: impl Fn() -> Scratch<R::Scratch> + Sync + Send,
        graph: &crate::geometry::Csr,
        pool: super::bias_pool::BiasPooling,
        sink: &mut dyn FnMut(usize, VertexFit),
    ) {
        use super::bias_pool::Slope;
        let n = region.len();
        let correcting = pool.deviator && pool.correct_deviator;
        // each vertex's position in the visiting order
        let rank: Option<Vec<u32>> = blocks.order.map(|o| {
            let mut r = vec![0u32; n];
            for (i, &v) in o.iter().enumerate() {
                r[v as usize] = i as u32;
            }
            r
        });
        let rank_of = |u: u32| rank.as_ref().map_or(u, |r| r[u as usize]);
        let latest = latest_in_rings(graph, &rank_of, n, pool.rings);
        drop(rank);
        let mut slopes: Vec<VertexSlopes> = vec![VertexSlopes::default(); n];
        let ranges = blocks.ranges(n);
        let mut waiting: Vec<Vec<Waiting>> = (0..ranges.len()).map(|_| Vec::new()).collect();
        for (block, range) in ranges.enumerate() {
            // a vertex without a record is final at once; one with a record waits until the
            // block in which the last vertex of its rings is fitted
            type Fitted = (
                u32,
                std::result::Result<(VertexSlopes, usize, Waiting), VertexFit>,
            );
            let fitted: Vec<Fitted> = range
                .into_par_iter()
                .with_min_len(64)
                .map_init(&scratch, |s, i| {
                    let v = blocks.vertex(i);
                    s.pool = None;
                    let fit = self.fit_one(region, initial, irls, v, s);
                    let Some(r) = s.pool.take() else {
                        return (v as u32, Err(fit));
                    };
                    let own = VertexSlopes {
                        mean: r.slope,
                        deviator: r.deviator_slope,
                        normal: fit.as_ref().ok().map(|(f, _)| f.shape.frame.n),
                    };
                    let decided = r.candidates.is_empty() && !correcting;
                    let pending = r.chosen.filter(|_| !decided).map(|chosen| Pending {
                        chosen,
                        candidates: r.candidates,
                        below: r.below,
                    });
                    let w = Waiting {
                        vertex: v as u32,
                        fit,
                        pending,
                    };
                    (v as u32, Ok((own, blocks.of(latest[v] as usize), w)))
                })
                .collect();
            for (v, r) in fitted {
                match r {
                    Err(fit) => sink(v as usize, fit),
                    Ok((own, b, w)) => {
                        slopes[v as usize] = own;
                        waiting[b].push(w);
                    }
                }
            }
            let ready = std::mem::take(&mut waiting[block]);
            let slopes: &[VertexSlopes] = &slopes;
            let done: Vec<(u32, VertexFit)> = ready
                .into_par_iter()
                .with_min_len(256)
                .map_init(
                    || PassScratch {
                        seen: Vec::new(),
                        slopes: Vec::<Slope>::new(),
                        fits: Vec::new(),
                        values: Vec::new(),
                    },
                    |ps, mut w| {
                        let v = w.vertex;
                        graph.rings_into(v, pool.rings, &mut ps.seen);
                        if let Some(p) = &w.pending {
                            if let Some(choice) = self.pooled_choice(p, v, slopes, pool, ps) {
                                choice.apply(&mut w.fit, p);
                            }
                        }
                        if let Ok((fit, _)) = w.fit.as_mut() {
                            let n = fit.shape.frame.n;
                            fit.bias = pooled_bias_bound(slopes, n, fit.radius, pool, ps);
                        }
                        (v, w.fit)
                    },
                )
                .collect();
            for (v, fit) in done {
                sink(v as usize, fit);
            }
        }
    }

    /// Step 9, the pooled-bias pass ([`super::bias_pool`]) at vertex `v` with its pending
    /// choice `p`: the slopes of the vertex and its neighbours up to `pool.rings` rings (in
    /// `ps.seen`), each signed by the agreement of its normal with the vertex's, give the
    /// squared bias slope; the candidate of least estimated error replaces the chosen fit, and
    /// the parts [`super::BiasPooling`] corrects have their pooled bias removed from it
    /// ([`super::bias_pool::corrected`]). `None` where the choice stays as it is.
    fn pooled_choice(
        &self,
        p: &Pending,
        v: u32,
        records: &[VertexSlopes],
        pool: super::bias_pool::BiasPooling,
        ps: &mut PassScratch,
    ) -> Option<Choice> {
        use super::bias_pool::{
            corrected, least_error, least_error_above, least_mean_error_above, Part, Pooled,
        };
        let PassScratch {
            seen,
            slopes,
            fits,
            values,
        } = ps;
        let chosen = p.chosen;
        let normal = records[v as usize].normal?;
        ring_mean_slopes(records, normal, seen, slopes);
        let mean = Pooled::of(slopes, values)?;
        // the pessimistic slope of `H`, for the moves up ("Reaching up", "The mean's own
        // radius")
        let mean_upper = mean.squared_bias_upper(pool.shrink);
        let mut parts = [
            (Part::Mean, mean.squared_bias(pool.shrink)),
            (Part::Deviator, 0.0),
        ];
        let mut n_parts = 1;
        let mut deviator_slope = None;
        let mut deviator_upper = None;
        if pool.deviator {
            // the deviator is frame-invariant and non-negative: no sign to match
            ring_deviator_slopes(records, seen, slopes);
            if let Some(dev) = Pooled::of(slopes, values) {
                deviator_upper = Some(dev.squared_bias_upper(pool.shrink));
                parts[1].1 = dev.squared_bias(pool.shrink);
                n_parts = 2;
                deviator_slope = pool.correct_deviator.then(|| dev.shrunk(pool.shrink));
            }
        }
        fits.clear();
        fits.extend(p.lower().iter().map(|c| c.fit));
        fits.push(chosen);
        let last = fits.len() - 1;
        let mut k = least_error(fits, last, &parts[..n_parts], pool.max_down, |a, b| {
            self.selector.compatible(a, b)
        });
        fits.extend(p.upper().iter().map(|c| c.fit));
        if let Some(dev_up) = deviator_upper.filter(|_| k == last && fits.len() > last + 1) {
            // reaching up to the fitted radius that stopped the ICI rule, where even the
            // pessimistic bias allows it ("Reaching up")
            let up = [(Part::Mean, mean_upper), (Part::Deviator, dev_up)];
            k = least_error_above(fits, last, &up, |a, b| self.selector.compatible(a, b));
        }
        // `D`'s pooled bias removed (`H`'s is not: measured mixed, bias_pool docs)
        let mut shape = deviator_slope.map(|dev| corrected(&fits[k], 0.0, dev));
        if pool.mean_lift > 0 && n_parts == 2 {
            // `H` from a kept fit above `k` where even a pessimistic bias allows it ("The
            // mean's own radius"); `D` and the directions stay `k`'s (up to the chosen fit: the
            // upper ones are for "Reaching up" only)
            let below = &fits[..=last.max(k)];
            let j = least_mean_error_above(below, k, pool.mean_lift, mean_upper, |a, b| {
                self.selector.compatible(a, b)
            });
            if j != k {
                let [a, b, d] = shape.unwrap_or_else(|| corrected(&fits[k], 0.0, 0.0));
                let shift = Part::Mean.value(&fits[j]) - 0.5 * (a + d);
                shape = Some([a + shift, b, d + shift]);
            }
        }
        (k != last || shape.is_some()).then_some(Choice {
            replacement: (k != last).then_some(k),
            shape,
        })
    }

    /// The robust fit of vertex `v`: the steps of the module docs ("The algorithm"), one
    /// function each, on the thread's scratch `s` (no allocation once it has grown).
    fn fit_one<R: SupportRegion>(
        &self,
        region: &R,
        initial: Initial<'_>,
        irls: &Irls<L, S>,
        v: usize,
        s: &mut Scratch<R::Scratch>,
    ) -> std::result::Result<(RobustFit, Status), Status> {
        // 1-3: support region, initial estimate, candidate 0
        let (frame, initial) = gather_support(region, initial, v, s)?;
        let (frame, x0, reduced) = self.initial_estimate(initial, v, frame, s)?;
        // the surface's other side within the smallest support: the status `thin`
        let thin = s.nb.other_side_distance()
            < self.selector.factor(0, self.support.factor) * s.nb.mean_knn_distance;
        let offset = self.enter_initial_candidate(initial, v, &frame, &x0, reduced, s);
        // 4: pruning and the ladder of radii
        self.pruning.apply(&mut s.nb);
        let ladder = self.ladder(s);
        let mut seq = Sequence::new(&x0);
        let mut decision = Decision::Continue;
        for k in 0..ladder.steps {
            // 5: the robust fit of radius k; 6: the decision after it
            self.fit_radius(irls, &frame, &ladder, k, &mut seq, s)?;
            if let Some(d) = self.decide_at(&ladder, k, s) {
                decision = d;
                if decision != Decision::Continue {
                    break;
                }
            }
        }
        let Some((decided, guarded)) = chosen_index(decision, s.fits.len()) else {
            let (fit, status) = initial_fallback(frame, &x0, seq.last_samples, s.nb.radius);
            return Ok((fit, if thin { Status::Thin } else { status }));
        };
        // 7: the local checks; 8: the result and the record for the pooled-bias pass (9)
        let chosen = Chosen {
            index: self.local_checks(&frame, decided, s),
            decided,
            guarded,
            offset,
            reduced,
        };
        if let Some(pool) = self.selector.bias_pooling() {
            s.pool = Some(self.pool_record(pool, &chosen, s));
        }
        let (fit, status) = chosen.candidate(s, chosen.index, guarded).robust_fit(frame);
        Ok((fit, if thin { Status::Thin } else { status }))
    }

    /// Step 2, the initial estimate `x_0 = (a, b, c, d, e)`: the one-ring fit (thesis ch. 4) on
    /// meshes, the `K`-nearest centre pairs' fit on clouds (into `s.init`), both by
    /// [`TensorSystem::solve`]; `reduced` where that solve dropped unknowns. With a selector
    /// that compares fits ([`SupportSelector::needs_statistics`]) the frame is turned onto
    /// `x_0`'s principal directions and `x_0` written in it (`principal_basis`): the frame's
    /// tangent basis is arbitrary (a rotated mesh gets another one), the principal one turns
    /// with the mesh, and so do the selector's entry-by-entry decisions.
    fn initial_estimate<T>(
        &self,
        initial: Initial<'_>,
        v: usize,
        frame: crate::geometry::Frame,
        s: &mut Scratch<T>,
    ) -> std::result::Result<(crate::geometry::Frame, [f64; 5], bool), Status> {
        let x0 = match initial {
            Initial::OneRing(geom) => {
                let mut sys = TensorSystem::default();
                accumulate_one_ring(geom, v, &frame, &mut sys);
                sys.solve()
            }
            Initial::KNearest => {
                CentrePairSampler { core_only: true }.sample(
                    &s.nb,
                    &frame,
                    &self.weight,
                    &mut s.init,
                );
                let mut sys = TensorSystem::default();
                for smp in &s.init.samples {
                    sys.add([smp.a.x, smp.a.y, smp.a.z], [smp.b.x, smp.b.y], smp.weight);
                }
                sys.solve()
            }
        };
        let (x0, reduced) = x0.ok_or(Status::InsufficientNeighbours)?;
        let x0: [f64; 5] = x0.into();
        let (frame, x0) = if self.selector.needs_statistics() {
            principal_basis(&frame, &x0)
        } else {
            (frame, x0)
        };
        Ok((frame, x0, reduced))
    }

    /// Step 3, candidate 0: clears the vertex's sequence and, where the selector uses it
    /// ([`SupportSelector::uses_initial`]), enters the initial fit with its own standard errors
    /// (`initial_candidate`, on the unpruned ring the initial fit sees). Not where the spacing is
    /// noise-anchored (the one-ring is then far smaller than the scale at which the noise
    /// averages out), and only in the order of support sizes: a ring wider than the first
    /// radius (slivers, long edges) is kept only where the mesh shows no noise at all (on a
    /// clean mesh its fit is there the most accurate). Returns the number of candidates before
    /// the IRLS fits (0 or 1).
    fn enter_initial_candidate<T>(
        &self,
        initial: Initial<'_>,
        v: usize,
        frame: &crate::geometry::Frame,
        x0: &[f64; 5],
        reduced: bool,
        s: &mut Scratch<T>,
    ) -> usize {
        s.fits.clear();
        s.shares.clear();
        s.covs.clear();
        s.reports.clear();
        let offset = usize::from(
            self.selector.uses_initial()
                && !s.nb.noise_anchored
                && initial_candidate(
                    initial,
                    v,
                    frame,
                    x0,
                    reduced,
                    self.selector.min_initial_samples(),
                    s,
                )
                .filter(|(f, _)| {
                    f.factor <= self.selector.factor(0, self.support.factor) || s.mesh_noise == 0.0
                })
                .map(|(f, cov)| {
                    s.fits.push(f);
                    s.covs.push(Some(cov));
                })
                .is_some(),
        );
        s.shares.extend((0..offset).map(|_| None));
        offset
    }

    /// Step 4, the ladder of radii `factor(k) h` of the pruned support `s.nb`: `h` its mean
    /// distance to the `K` nearest, the selector's steps continued to the spacing floor
    /// (`vertex_steps`), and the step of the noise scale.
    fn ladder<T>(&self, s: &Scratch<T>) -> Ladder {
        let base = self.support.factor;
        let h = s.nb.mean_knn_distance;
        let steps = self.vertex_steps(h, base, s.spacing_floor);
        let stats = self.selector.needs_statistics();
        Ladder {
            base,
            h,
            steps,
            stats,
            noise_step: self.selector.noise_step().filter(|_| stats && steps > 1),
        }
    }

    /// Step 5, radius `k` of the ladder: its support and samples (`radius_samples`), the noise
    /// scale where `k` is one of its steps (`update_noise_scale`), the robust fit where there
    /// are enough samples (`solve_radius`), and that fit entered in the sequence where it is a
    /// candidate (`is_candidate`), the next radius then starting from it. `Err` where the
    /// single radius of a one-radius ladder gives no finite fit, or a joint fit's samples are
    /// not finite.
    fn fit_radius<T>(
        &self,
        irls: &Irls<L, S>,
        frame: &crate::geometry::Frame,
        ladder: &Ladder,
        k: usize,
        seq: &mut Sequence,
        s: &mut Scratch<T>,
    ) -> std::result::Result<(), Status> {
        let factor = self.selector.factor(k, ladder.base);
        let radius = self.radius_samples(frame, ladder, factor, s);
        self.update_noise_scale(frame, ladder, k, factor, seq, s);
        let n = s.samples.samples.len();
        seq.last_samples = n;
        // With fewer than 3 samples (6 equations) the 5 unknowns are not determined (4
        // samples for the joint model's 7; the refit corrects the plain fit and keeps it
        // where the 7 are not determined, so it fits from 3 samples as the plain model does).
        let min_n = match self.model {
            FitModel::Plain | FitModel::JointRefit => 3,
            FitModel::Joint => 4,
        };
        if n < self.selector.min_samples().max(min_n) {
            return Ok(());
        }
        let Some(solved) = self.solve_radius(irls, frame, ladder, seq, s)? else {
            return Ok(());
        };
        let x = solved.x;
        if is_candidate(ladder, &solved, s.irls.final_weights()) && x.iter().all(|c| c.is_finite())
        {
            s.fits.push(RadiusFit {
                factor,
                radius,
                x,
                std_err: solved.std_err,
                sigma: solved.report.sigma,
                samples: n,
                initial: false,
            });
            s.shares.push(s.irls.weight_share_above(0.5));
            s.covs.push(solved.cov);
            s.reports.push(solved.report);
            seq.start = x;
        } else if ladder.steps == 1 {
            return Err(Status::NotFinite);
        }
        Ok(())
    }

    /// Step 5.1: the support of radius `factor h` (into `s.sub`, the points of the gathered
    /// region within it, `subset_within`; the gathered region itself for a single radius) and
    /// its samples into `s.samples`, thinned to the selector's budget
    /// ([`SupportSelector::sample_budget`]; without one, to [`MAX_SUPPORT_PAIRS`] where the
    /// dense pairs exceed it, as at a fan's hub of high valence). Returns the radius.
    fn radius_samples<T>(
        &self,
        frame: &crate::geometry::Frame,
        ladder: &Ladder,
        factor: f64,
        s: &mut Scratch<T>,
    ) -> f64 {
        let nb = if ladder.steps == 1 {
            &s.nb
        } else {
            subset_within(&s.nb, factor * ladder.h, &mut s.sub);
            &s.sub
        };
        let radius = if ladder.steps == 1 {
            nb.radius
        } else {
            factor * ladder.h
        };
        let budget = self.selector.sample_budget().or_else(|| {
            let n = nb.len();
            (n * n.saturating_sub(1) / 2 > MAX_SUPPORT_PAIRS).then_some(MAX_SUPPORT_PAIRS)
        });
        match budget {
            Some(budget) => {
                self.sampler
                    .sample_thinned(nb, frame, &self.weight, &mut s.samples, budget);
            }
            None => self.sampler.sample(nb, frame, &self.weight, &mut s.samples),
        }
        radius
    }

    /// Step 5.2, the vertex's noise scale ([`SupportSelector::noise_step`] `ks`): the
    /// misfit-free [`noise_scale`] of the samples of steps `ks - 1` and `ks`, combined by
    /// [`extrapolated_noise`] as the ladder reaches them. The fits before it got their errors
    /// at their own scale; they are rescaled to it here (the errors are linear in the scale),
    /// and the selector decides from then on (`decide_at`).
    fn update_noise_scale<T>(
        &self,
        frame: &crate::geometry::Frame,
        ladder: &Ladder,
        k: usize,
        factor: f64,
        seq: &mut Sequence,
        s: &mut Scratch<T>,
    ) {
        let Some(ks) = ladder.noise_step.filter(|&ks| k + 1 == ks || k == ks) else {
            return;
        };
        let nb = ladder.support(&s.nb, &s.sub);
        let scale = noise_scale(
            &s.samples.samples,
            &nb.offsets,
            frame,
            ladder.h,
            &mut s.stats,
        );
        if k + 1 == ks {
            seq.inner_scale = scale;
        } else if let Some(outer) = scale {
            let q = factor / self.selector.factor(k.saturating_sub(1), ladder.base);
            let sigma = extrapolated_noise(seq.inner_scale, outer, q);
            seq.noise = Some(sigma);
            for (f, cov) in s.fits.iter_mut().zip(&mut s.covs) {
                if f.sigma > 0.0 {
                    // the initial candidate keeps its own scale where that is the
                    // larger (its ring noisier than the supports' median sample)
                    let target = if f.initial { sigma.max(f.sigma) } else { sigma };
                    let ratio = target / f.sigma;
                    f.std_err = f.std_err.map(|se| se.map(|x| x * ratio));
                    *cov = cov.map(|c| c.scaled(ratio * ratio));
                }
            }
        }
    }

    /// Step 5.3, the robust fit of the radius's samples by the model [`MEstimation::model`]:
    /// [`FitModel::Joint`] where its derivative unknowns leave the shape operator well
    /// determined (`solve_joint`), the plain model eq. 4.5 elsewhere, with the one-step joint
    /// refit of [`FitModel::JointRefit`] where it is determined (`solve_plain`). `None` where
    /// IRLS reports an error.
    fn solve_radius<T>(
        &self,
        irls: &Irls<L, S>,
        frame: &crate::geometry::Frame,
        ladder: &Ladder,
        seq: &mut Sequence,
        s: &mut Scratch<T>,
    ) -> std::result::Result<Option<Solved>, Status> {
        if self.model == FitModel::Joint {
            if let Some(solved) = self.solve_joint(irls, frame, ladder, seq, s)? {
                return Ok(Some(solved));
            }
        }
        Ok(self.solve_plain(irls, frame, ladder, seq, s))
    }

    /// The joint model's IRLS fit ([`FitModel::Joint`], [`crate::fit::joint`]) from the last
    /// joint solution, kept where its variance inflation is at most [`JOINT_MAX_INFLATION`];
    /// `Ok(None)` elsewhere (the plain model then fits the radius).
    fn solve_joint<T>(
        &self,
        irls: &Irls<L, S>,
        frame: &crate::geometry::Frame,
        ladder: &Ladder,
        seq: &mut Sequence,
        s: &mut Scratch<T>,
    ) -> std::result::Result<Option<Solved>, Status> {
        let nb = ladder.support(&s.nb, &s.sub);
        midpoints_into(&s.samples.samples, &nb.offsets, frame, ladder.h, &mut s.mid);
        s.joint_batch
            .load(&s.samples.samples, &s.mid)
            .map_err(|_| Status::NotFinite)?;
        let model = &s.joint_batch;
        let mut y = seq.joint_start;
        let Ok(report) = irls.solve(model, &mut y, &mut s.irls) else {
            return Ok(None);
        };
        let w = s.irls.final_weights();
        let m = joint_normal_matrix(model, w, &mut s.joint);
        let Some(m) = m.filter(|m| variance_inflation(m).is_some_and(|f| f <= JOINT_MAX_INFLATION))
        else {
            return Ok(None);
        };
        let se = ladder
            .stats
            .then(|| {
                joint_standard_errors(
                    model,
                    w,
                    &m,
                    nb.len(),
                    seq.noise.unwrap_or(report.sigma),
                    &mut s.joint,
                )
            })
            .flatten();
        if y.iter().all(|c| c.is_finite()) {
            seq.joint_start = y;
        }
        Ok(Some(Solved {
            report,
            x: as_plain(&y),
            std_err: se,
            cov: se.map(ShapeCovariance::from_std_err),
            unknowns: JOINT_UNKNOWNS as f64,
        }))
    }

    /// The plain model's IRLS fit (thesis eq. 4.5) from the last candidate's solution, with
    /// its standard errors ([`fit_covariance`]) where it is the fit kept; with
    /// [`FitModel::JointRefit`] the refit (`joint_refit`) replaces it where that is determined.
    fn solve_plain<T>(
        &self,
        irls: &Irls<L, S>,
        frame: &crate::geometry::Frame,
        ladder: &Ladder,
        seq: &Sequence,
        s: &mut Scratch<T>,
    ) -> Option<Solved> {
        s.batch.load(&s.samples.samples);
        let mut x = seq.start;
        let plain = irls.solve(&s.batch, &mut x, &mut s.irls).ok();
        let refit = plain
            .filter(|_| self.model == FitModel::JointRefit)
            .and_then(|report| self.joint_refit(frame, ladder, seq.noise, &x, report, s));
        refit.or_else(|| {
            plain.map(|report| {
                let nb = ladder.support(&s.nb, &s.sub);
                let cov = ladder
                    .stats
                    .then(|| {
                        fit_covariance(
                            &s.samples.samples,
                            s.irls.final_weights(),
                            nb.len(),
                            seq.noise.unwrap_or(report.sigma),
                            &mut s.stats,
                        )
                    })
                    .flatten();
                Solved {
                    report,
                    x,
                    std_err: cov.map(|c| c.std_err()),
                    cov,
                    unknowns: 5.0,
                }
            })
        })
    }

    /// The one-step joint refit ([`FitModel::JointRefit`]) of the plain fit `x`: one weighted
    /// least-squares solve of the joint model with the plain fit's final weights, the points
    /// it does not explain left out ([`RefitWeights`]). Kept only where it rests on enough
    /// samples, the derivative unknowns and the points left out widen the shape operator's
    /// variances at most [`JOINT_MAX_INFLATION`] times against the S-only fit
    /// ([`refit_inflation`]), and it corrects the plain fit's shape operator rather than
    /// replacing it ([`refit_within_trust`]: beside a crease it would).
    fn joint_refit<T>(
        &self,
        frame: &crate::geometry::Frame,
        ladder: &Ladder,
        noise: Option<f64>,
        x: &[f64; 5],
        report: IrlsReport,
        s: &mut Scratch<T>,
    ) -> Option<Solved> {
        let nb = ladder.support(&s.nb, &s.sub);
        midpoints_into(&s.samples.samples, &nb.offsets, frame, ladder.h, &mut s.mid);
        s.joint_batch.load(&s.samples.samples, &s.mid).ok()?;
        let model = &s.joint_batch;
        let mut y = start_from_plain(x);
        let w = s.refit.compute(
            &s.samples.samples,
            &nb.offsets,
            &nb.normals,
            frame,
            x,
            s.irls.final_weights(),
        );
        if 2.0 * effective_samples(w) < JOINT_UNKNOWNS as f64 {
            return None;
        }
        s.irls.least_squares_with(model, w, &mut y).ok()?;
        let m = joint_matrix_of(s.irls.normal_equations())?;
        let fs = shape_block(model, s.irls.final_weights())?;
        if !(refit_inflation(&m, &fs).is_some_and(|f| f <= JOINT_MAX_INFLATION)
            && y.iter().all(|c| c.is_finite())
            && refit_within_trust([x[0], x[1], x[3]], [y[0], y[1], y[2]]))
        {
            return None;
        }
        let se = ladder
            .stats
            .then(|| {
                joint_standard_errors(
                    model,
                    s.refit.weights(),
                    &m,
                    nb.len(),
                    noise.unwrap_or(report.sigma),
                    &mut s.joint,
                )
            })
            .flatten();
        Some(Solved {
            report,
            x: as_plain(&y),
            std_err: se,
            cov: se.map(ShapeCovariance::from_std_err),
            unknowns: JOINT_UNKNOWNS as f64,
        })
    }

    /// Step 6, after radius `k`: the selector's decision on the candidates so far
    /// ([`SupportSelector::decide`]), asked from the noise step on (before it the candidates'
    /// errors wait for the vertex's noise scale) and at the last radius; `None` where it is
    /// not asked.
    #[inline]
    fn decide_at<T>(&self, ladder: &Ladder, k: usize, s: &Scratch<T>) -> Option<Decision> {
        let last = k + 1 == ladder.steps;
        (!s.fits.is_empty() && (last || ladder.noise_step.is_none_or(|ks| k >= ks)))
            .then(|| self.selector.decide(&s.fits, last))
    }

    /// Step 7, the local checks on fit `index` (the decision, a guarded fallback too: where
    /// the small fits are exact, their scale is 0 and they have no standard errors, the guard
    /// sees only the large fits and may fall back to a bent one): the upward check
    /// ([`SupportSelector::recheck`]) on the fits' residuals on the centre pairs within the
    /// chosen fit's radius (`centre_pair_medians`), then, where it left the choice in place,
    /// the downward one ([`SupportSelector::recheck_down`]). Returns the fit they keep.
    fn local_checks<T>(
        &self,
        frame: &crate::geometry::Frame,
        index: usize,
        s: &mut Scratch<T>,
    ) -> usize {
        let local = self.selector.local_check();
        let checked = if local && index + 1 < s.fits.len() {
            self.centre_pair_medians(frame, index, index..s.fits.len(), s);
            self.selector.recheck(&s.fits, index, &s.medians)
        } else {
            index
        };
        match self.selector.recheck_down_support(&s.fits, index) {
            Some(small) if local && checked == index => {
                self.centre_pair_medians(frame, small, small..index + 1, s);
                self.selector
                    .recheck_down(&s.fits, index, small, &s.medians)
            }
            _ => checked,
        }
    }

    /// Step 8, the vertex's record for the pooled-bias pass ([`super::bias_pool`]): its slopes
    /// of `H` (and of the deviator), its frame, and the fits the pass may move the choice to:
    /// up to `pool.max_down` IRLS fits below it and `pool.reach_up` fits above. None where the
    /// choice is fixed: guarded, the initial candidate, or made by a local check (the pass's
    /// slopes come from the 2-ring, which beside a crease holds the crease, while the check
    /// read the vertex's own data).
    fn pool_record<T>(
        &self,
        pool: super::bias_pool::BiasPooling,
        chosen: &Chosen,
        s: &Scratch<T>,
    ) -> PoolRecord {
        let index = chosen.index;
        let fixed = chosen.guarded || s.fits[index].initial || index != chosen.decided;
        let lower = index.saturating_sub(pool.max_down).max(chosen.offset)..index;
        let upper = index + 1..s.fits.len().min(index + 1 + pool.reach_up);
        let (candidates, below) = if fixed {
            (Box::default(), 0)
        } else {
            let below = lower.len();
            let all: Box<[Candidate]> = lower
                .chain(upper)
                .map(|k| chosen.candidate(s, k, false))
                .collect();
            (all, below)
        };
        PoolRecord {
            slope: super::bias_pool::slope_of(&s.fits, super::bias_pool::Part::Mean),
            deviator_slope: pool
                .deviator
                .then(|| super::bias_pool::slope_of(&s.fits, super::bias_pool::Part::Deviator))
                .flatten(),
            chosen: (!fixed).then_some(s.fits[index]),
            candidates,
            below,
        }
    }

    /// The local check's statistic ([`SupportSelector::recheck`]): into `s.medians`, for the
    /// fits `wanted` (NaN for the others), the median shape-operator residual over the centre
    /// pairs of the points within fit `of`'s radius
    /// ([`super::adaptive::shape_residual_medians`]).
    fn centre_pair_medians<T>(
        &self,
        frame: &crate::geometry::Frame,
        of: usize,
        wanted: std::ops::Range<usize>,
        s: &mut Scratch<T>,
    ) {
        subset_within(&s.nb, s.fits[of].radius, &mut s.sub);
        CentrePairSampler { core_only: false }.sample(&s.sub, frame, &self.weight, &mut s.samples);
        super::adaptive::shape_residual_medians(
            &s.samples.samples,
            &s.fits,
            wanted,
            &mut s.residuals,
            &mut s.medians,
        );
    }

    /// The per-vertex robust fits (shape operator and solver report) on a mesh.
    pub fn fits_mesh(
        &self,
        geom: &crate::geometry::MeshGeometry<'_>,
    ) -> Result<Vec<std::result::Result<(RobustFit, Status), Status>>> {
        self.fits_mesh_in_blocks(geom, FIT_BLOCK)
    }

    /// [`MEstimation::fits_mesh`] in blocks of `block` centres ([`MEstimation::fit_all`]).
    fn fits_mesh_in_blocks(
        &self,
        geom: &crate::geometry::MeshGeometry<'_>,
        block: usize,
    ) -> Result<Vec<VertexFit>> {
        let mut fits = placeholders(geom.mesh.positions.len());
        self.mesh_fits_into(geom, block, &mut |v, fit| fits[v] = fit)?;
        Ok(fits)
    }

    /// The robust fits on the mesh `geom`, each handed to `sink` as it is final
    /// ([`MEstimation::fit_all`], in blocks of `block` centres).
    fn mesh_fits_into(
        &self,
        geom: &crate::geometry::MeshGeometry<'_>,
        block: usize,
        sink: &mut dyn FnMut(usize, VertexFit),
    ) -> Result<()> {
        self.sampler.check_weight(&self.weight)?;
        let edges = || std::borrow::Cow::Borrowed(&geom.topology.one_ring);
        self.with_mesh_support(geom, |support, g, prep| {
            self.fit_all(
                support,
                Initial::OneRing(g),
                prep.floor,
                prep.stats.mesh_noise,
                edges,
                block,
                sink,
            )
        })
    }

    /// The whole-surface statistics of the fit on the mesh `geom` ([`super::SurfaceStats`]):
    /// every vertex's spacing and their median, and the mesh's noise (step 0 of
    /// [`crate::neighborhood::anchor`]), as [`MEstimation::fits_mesh`] computes them when none
    /// are given; the default (none) for a selector that reads neither. A pass over the
    /// vertices' spacing rings plus at most 1,000 noise fits: far less than the fits.
    pub fn surface_stats_mesh(
        &self,
        geom: &crate::geometry::MeshGeometry<'_>,
    ) -> Result<super::SurfaceStats> {
        let options = self.gather_options()?;
        if !self.needs_spacings() {
            return Ok(super::SurfaceStats::default());
        }
        let h = spacings(&crate::neighborhood::MeshSupport::new(geom, options));
        Ok(self.mesh_stats(geom, &h))
    }

    /// The statistics of `geom` from its spacings `h`.
    fn mesh_stats(
        &self,
        geom: &crate::geometry::MeshGeometry<'_>,
        h: &[f64],
    ) -> super::SurfaceStats {
        let median = crate::geometry::median_in_place(&mut h.to_vec());
        let noise = self
            .selector
            .noise_anchor()
            .zip(median)
            .map_or(0.0, |(a, m)| {
                crate::neighborhood::mesh_noise_of(geom, h, m, &a)
            });
        super::SurfaceStats {
            median_spacing: median,
            mesh_noise: noise,
        }
    }

    /// Calls `f` with the support regions the fit gathers on `geom` (the spacing floor and the
    /// noise-anchored spacing applied), the geometry they are over (a copy with the anchored
    /// vertices' jet normals, where some vertex is anchored) and the fit's preparation
    /// ([`MeshPrep`]); the statistics are [`MEstimation::stats`] when given, else `geom`'s.
    /// [`MEstimation::fits_mesh`] fits inside it, and the tiles' halo check ([`crate::tile`])
    /// gathers the same regions.
    pub fn with_mesh_support<T>(
        &self,
        geom: &crate::geometry::MeshGeometry<'_>,
        f: impl FnOnce(
            &crate::neighborhood::MeshSupport<'_>,
            &crate::geometry::MeshGeometry<'_>,
            &MeshPrep,
        ) -> T,
    ) -> Result<T> {
        let options = self.gather_options()?;
        let support = crate::neighborhood::MeshSupport::new(geom, options);
        let pool_rings = self.selector.bias_pooling().map_or(0, |p| p.rings);
        if !self.needs_spacings() {
            let prep = MeshPrep {
                h: Vec::new(),
                stats: super::SurfaceStats::default(),
                floor: 0.0,
                noise_fits: None,
                pool_rings,
            };
            return Ok(f(&support, geom, &prep));
        }
        let h = spacings(&support);
        let stats = self.stats.unwrap_or_else(|| self.mesh_stats(geom, &h));
        let median = stats.median_spacing;
        let floor = self.spacing_floor(median).unwrap_or(0.0);
        // the noise anchor (`crate::neighborhood::anchor`): the anchored vertices' spacing and
        // their normals, in a copy of the geometry made only where some vertex is anchored
        let noise_anchor = self.selector.noise_anchor().zip(median);
        let anchored = noise_anchor.map(|(a, m)| {
            crate::neighborhood::anchor_mesh_with_noise(geom, &h, m, &a, stats.mesh_noise)
        });
        let anchored = anchored.filter(|a| a.anchored() > 0);
        let renormed;
        let g = match &anchored {
            Some(a) => {
                let mut g = geom.clone();
                for &(v, n) in &a.normals {
                    g.vertex_normals[v as usize] = n;
                }
                renormed = g;
                &renormed
            }
            None => geom,
        };
        let mut support =
            crate::neighborhood::MeshSupport::new(g, options.with_min_spacing(floor)?);
        if let Some(a) = &anchored {
            support = support.with_anchored_spacing(&a.spacing);
        }
        let prep = MeshPrep {
            noise_fits: noise_anchor
                .filter(|_| stats.mesh_noise > 0.0)
                .map(|(a, m)| (a.dense_ratio * m, a.reach * m)),
            h,
            stats,
            floor,
            pool_rings,
        };
        Ok(f(&support, g, &prep))
    }

    /// The per-point robust fits on a point cloud (thesis §5.1): core = the `K` nearest, support
    /// by a kd-tree ([`crate::cloud::KdTree`]) with Euclidean distances, initial estimate from the
    /// `K` nearest.
    pub fn fits_cloud(
        &self,
        cloud: &crate::geometry::CloudGeometry<'_>,
    ) -> Result<Vec<std::result::Result<(RobustFit, Status), Status>>> {
        if cloud.cloud.is_empty() {
            // No tree for no points; the checks are those of `fits_cloud_with`.
            return self.fits_cloud_with(
                cloud,
                &crate::neighborhood::BruteForceIndex::new(&cloud.cloud.positions),
            );
        }
        let tree = crate::cloud::KdTree::new(&cloud.cloud.positions)?;
        self.fits_cloud_with(cloud, &tree)
    }

    /// [`MEstimation::fits_cloud`] with a spatial index of the caller's (one already built, or
    /// another [`crate::neighborhood::SpatialIndex`]); the results do not depend on which index
    /// answers the queries, nor on its [`crate::neighborhood::SpatialIndex::locality_order`].
    pub fn fits_cloud_with<I: crate::neighborhood::SpatialIndex>(
        &self,
        cloud: &crate::geometry::CloudGeometry<'_>,
        index: &I,
    ) -> Result<Vec<std::result::Result<(RobustFit, Status), Status>>> {
        self.fits_cloud_in_blocks(cloud, index, FIT_BLOCK)
    }

    /// [`MEstimation::fits_cloud_with`] in blocks of `block` centres ([`MEstimation::fit_all`]).
    fn fits_cloud_in_blocks<I: crate::neighborhood::SpatialIndex>(
        &self,
        cloud: &crate::geometry::CloudGeometry<'_>,
        index: &I,
        block: usize,
    ) -> Result<Vec<VertexFit>> {
        let mut fits = placeholders(cloud.cloud.len());
        self.cloud_fits_into(cloud, index, block, &mut |v, fit| fits[v] = fit)?;
        Ok(fits)
    }

    /// The field of the robust fits on the cloud `cloud` with the spatial index `index`, its
    /// rows filled as the fits are final ([`FieldRows`]).
    fn cloud_field<I: crate::neighborhood::SpatialIndex>(
        &self,
        cloud: &crate::geometry::CloudGeometry<'_>,
        index: &I,
    ) -> Result<CurvatureField> {
        let mut rows = FieldRows::new(cloud.cloud.len(), self.selector.needs_statistics());
        self.cloud_fits_into(cloud, index, FIT_BLOCK, &mut |v, fit| rows.put(v, &fit))?;
        Ok(rows.finish())
    }

    /// The robust fits on the cloud `cloud` with the spatial index `index`, each handed to
    /// `sink` as it is final ([`MEstimation::fit_all`], in blocks of `block` centres).
    fn cloud_fits_into<I: crate::neighborhood::SpatialIndex>(
        &self,
        cloud: &crate::geometry::CloudGeometry<'_>,
        index: &I,
        block: usize,
        sink: &mut dyn FnMut(usize, VertexFit),
    ) -> Result<()> {
        self.sampler.check_weight(&self.weight)?;
        if cloud.cloud.is_empty() {
            return Ok(());
        }
        let options = self.gather_options()?;
        let support = crate::neighborhood::CloudSupport::from_geometry(cloud, index, options)?;
        let knn =
            || std::borrow::Cow::Owned(nearest_graph(&cloud.cloud.positions, index, options.knn));
        let floor = self
            .spacing_floor(
                self.needs_spacings()
                    .then(|| match self.stats {
                        Some(s) => s.median_spacing,
                        None => crate::geometry::median_in_place(&mut spacings(&support)),
                    })
                    .flatten(),
            )
            .unwrap_or(0.0);
        if floor == 0.0 {
            self.fit_all(&support, Initial::KNearest, 0.0, 0.0, knn, block, sink);
            return Ok(());
        }
        let support = crate::neighborhood::CloudSupport::from_geometry(
            cloud,
            index,
            options.with_min_spacing(floor)?,
        )?;
        self.fit_all(&support, Initial::KNearest, floor, 0.0, knn, block, sink);
        Ok(())
    }

    /// The spacing `h` ([`SupportRegion::spacing`], the mean distance to the `K` nearest) of
    /// the points `which` of the cloud `positions` (indexed by `index`), in that order: the
    /// parts [`super::SurfaceStats::from_spacings`] takes the median of, gathered from pieces
    /// of a cloud.
    pub fn cloud_spacings<I: crate::neighborhood::SpatialIndex>(
        &self,
        positions: &[crate::geometry::Point3],
        index: &I,
        which: &[u32],
    ) -> Result<Vec<f64>> {
        // the spacing reads positions only
        let normals = vec![crate::geometry::Vec3::zeros(); positions.len()];
        let support = crate::neighborhood::CloudSupport::new(
            positions,
            &normals,
            index,
            self.gather_options()?,
        )?;
        Ok(which
            .par_iter()
            .with_min_len(256)
            .map_init(|| support.scratch(), |s, &v| support.spacing(v as usize, s))
            .collect())
    }

    /// The whole-surface statistics of the fit on the cloud `positions` (indexed by `index`;
    /// [`super::SurfaceStats`]: the median spacing; clouds have no noise anchor), as
    /// [`MEstimation::fits_cloud_with`] computes them when none are given; the default for a
    /// selector that reads none.
    pub fn surface_stats_cloud<I: crate::neighborhood::SpatialIndex>(
        &self,
        positions: &[crate::geometry::Point3],
        index: &I,
    ) -> Result<super::SurfaceStats> {
        if !self.needs_spacings() || positions.is_empty() {
            return Ok(super::SurfaceStats::default());
        }
        let all: Vec<u32> = (0..positions.len() as u32).collect();
        let mut h = self.cloud_spacings(positions, index, &all)?;
        Ok(super::SurfaceStats::from_spacings(&mut h, 0.0))
    }

    /// The support options the fit gathers a cloud's regions with, given the whole surface's
    /// statistics [`MEstimation::stats`]: the largest factor of the selector and the spacing
    /// floor ([`SupportOptions::min_spacing`]). [`Error::InvalidParameter`] (`stats`) where the
    /// selector needs statistics and none are given.
    pub fn cloud_gather_options(&self) -> Result<SupportOptions> {
        let options = self.gather_options()?;
        if !self.needs_spacings() {
            return Ok(options);
        }
        let Some(stats) = self.stats else {
            return Err(Error::InvalidParameter {
                name: "stats",
                reason: "the support reads the whole surface's median spacing, and none is \
                         given (compute the surface statistics first)"
                    .into(),
            });
        };
        options.with_min_spacing(self.spacing_floor(stats.median_spacing).unwrap_or(0.0))
    }

    /// The rings of neighbours the pooled-bias pass reads ([`super::bias_pool::BiasPooling::rings`]; 0
    /// without the pass): the mesh's edges, or on a cloud the graph of each point's `K`
    /// nearest.
    pub fn pooled_rings(&self) -> usize {
        self.selector.bias_pooling().map_or(0, |p| p.rings)
    }
}

/// Every centre's spacing `h` ([`SupportRegion::spacing`]), in parallel.
fn spacings<R: SupportRegion>(region: &R) -> Vec<f64> {
    (0..region.len())
        .into_par_iter()
        .with_min_len(256)
        .map_init(|| region.scratch(), |s, v| region.spacing(v, s))
        .collect()
}

/// The `k` nearest other points of every point (rows of a [`crate::geometry::Csr`]), the
/// cloud's neighbour graph for the pooled-bias pass.
pub(crate) fn nearest_graph<I: crate::neighborhood::SpatialIndex>(
    positions: &[crate::geometry::Point3],
    index: &I,
    k: usize,
) -> crate::geometry::Csr {
    // One flat table of `k` entries a point (u32::MAX pads a row with fewer, on a cloud of at
    // most `k` points), compacted in place: no vector per row.
    const PAD: u32 = u32::MAX;
    if k == 0 {
        return crate::geometry::Csr::from_rows((0..positions.len()).map(|_| []));
    }
    let mut table = vec![PAD; positions.len() * k];
    table
        .par_chunks_mut(k)
        .enumerate()
        .with_min_len(256)
        .for_each_init(Vec::new, |hits, (i, row)| {
            index.k_nearest(&positions[i], k + 1, hits);
            let others = hits.iter().map(|h| h.index).filter(|&j| j as usize != i);
            for (slot, j) in row.iter_mut().zip(others) {
                *slot = j;
            }
        });
    crate::geometry::Csr::from_padded(table, k, PAD)
}

/// Per vertex `v`, the latest visiting position `rank(u)` among `v` and the vertices `u` within
/// `rings` steps of it in `graph` (the set [`crate::geometry::Csr::rings_into`] gathers): the
/// position after which the pooled-bias pass can decide `v` ([`MEstimation::fit_pooled`]). One
/// pass over the graph per ring: the latest within `k + 1` steps of `v` is the latest within
/// `k` steps of `v` or of one of its neighbours.
fn latest_in_rings(
    graph: &crate::geometry::Csr,
    rank: &(dyn Fn(u32) -> u32 + Sync),
    n: usize,
    rings: usize,
) -> Vec<u32> {
    let mut latest: Vec<u32> = (0..n as u32).into_par_iter().map(rank).collect();
    let mut next = latest.clone();
    for _ in 0..rings {
        next.par_iter_mut().enumerate().for_each(|(v, x)| {
            let row = if v < graph.rows() { graph.row(v) } else { &[] };
            *x = row
                .iter()
                .filter_map(|&u| {
                    latest
                        .get(u as usize)
                        .filter(|_| (u as usize) < graph.rows())
                })
                .fold(latest[v], |m, &r| m.max(r));
        });
        std::mem::swap(&mut latest, &mut next);
    }
    latest
}

/// The bias bounds of a vertex's returned fit ([`RobustFit::bias`]), of normal `normal` and
/// radius `radius`: the slopes of `H` and `D` of the vertex and its rings (in `ps.seen`),
/// pooled as the pooled-bias pass pools them (each neighbour's slope of `H` signed by the
/// agreement of its normal with the vertex's), turned into bounds at the radius by
/// [`super::uncertainty::bias_bound`]; `None` without slopes of `H`.
fn pooled_bias_bound(
    records: &[VertexSlopes],
    normal: crate::geometry::Vec3,
    radius: f64,
    pool: super::bias_pool::BiasPooling,
    ps: &mut PassScratch,
) -> Option<[f64; 2]> {
    use super::bias_pool::Pooled;
    ring_mean_slopes(records, normal, &ps.seen, &mut ps.slopes);
    let mean = Pooled::of(&ps.slopes, &mut ps.values)?;
    ring_deviator_slopes(records, &ps.seen, &mut ps.slopes);
    let dev = Pooled::of(&ps.slopes, &mut ps.values);
    Some(super::uncertainty::bias_bound(
        &mean,
        dev.as_ref(),
        pool.shrink,
        radius,
    ))
}

/// Into `out`, the slopes of `H` of the vertices `ring` (with records), each signed by the
/// agreement of its normal ([`VertexSlopes::normal`]) with `normal`, the centre's (the
/// pooled-bias pass and the bias bounds, which pool them alike; a neighbour whose normal is
/// perpendicular is left out).
fn ring_mean_slopes(
    records: &[VertexSlopes],
    normal: crate::geometry::Vec3,
    ring: &[u32],
    out: &mut Vec<super::bias_pool::Slope>,
) {
    out.clear();
    out.extend(ring.iter().filter_map(|&u| {
        let r = &records[u as usize];
        let s = r.mean?;
        let agree = normal.dot(&r.normal?);
        (agree != 0.0).then(|| super::bias_pool::Slope {
            value: s.value * agree.signum(),
            variance: s.variance,
        })
    }));
}

/// Into `out`, the deviator slopes of the vertices `ring` (frame-invariant and non-negative:
/// no sign to match).
fn ring_deviator_slopes(
    records: &[VertexSlopes],
    ring: &[u32],
    out: &mut Vec<super::bias_pool::Slope>,
) {
    out.clear();
    out.extend(ring.iter().filter_map(|&u| records[u as usize].deviator));
}

/// The effective number of samples of a weighted fit, `(sum w)^2 / sum w^2` (Kish): `n` for
/// equal weights, 1 when one weight dominates; 0 without weights.
fn effective_samples(weights: &[f64]) -> f64 {
    let (s1, s2) = weights
        .iter()
        .fold((0.0, 0.0), |(a, b), &w| (a + w, b + w * w));
    if s2 > 0.0 {
        s1 * s1 / s2
    } else {
        0.0
    }
}

/// The frame turned in its tangent plane onto the principal directions of the plain fit `x`
/// (`x = (a, b, c, d, e)` in `frame`), and `x` written in it.
///
/// With `phi = atan2(2 b, a - d) / 2` and `R` the rotation by `phi`, the new tangents are
/// `u' = cos phi u + sin phi v`, `v' = n x u'`; the shape operator becomes `R^T S R` (so
/// `b' = 0`) and the normal-component column `(c, e)` becomes `R^T (c, e)`. The principal
/// basis is fixed by the geometry, so entry-by-entry comparisons in it are equivariant under
/// rotations of the mesh, up to rounding, except near umbilics (`a - d` and `b` both near
/// rounding), where no basis is distinguished.
fn principal_basis(
    frame: &crate::geometry::Frame,
    x: &[f64; 5],
) -> (crate::geometry::Frame, [f64; 5]) {
    let [a, b, c, d, e] = *x;
    let phi = 0.5 * (2.0 * b).atan2(a - d);
    let (sn, cs) = phi.sin_cos();
    let u = frame.u * cs + frame.v * sn;
    let v = frame.v * cs - frame.u * sn;
    let turned = [
        cs * cs * a + 2.0 * cs * sn * b + sn * sn * d,
        (d - a) * cs * sn + b * (cs * cs - sn * sn),
        cs * c + sn * e,
        sn * sn * a - 2.0 * cs * sn * b + cs * cs * d,
        -sn * c + cs * e,
    ];
    (crate::geometry::Frame { u, v, n: frame.n }, turned)
}

/// The initial fit as candidate 0 of the support sequence ([`SupportSelector::uses_initial`]):
/// its samples with entry indices into `s.nb` (on meshes the one-ring's edges of thesis eq. 4.6,
/// exactly the rows [`accumulate_one_ring`] adds; on clouds the centre pairs already in
/// `s.init`), its scale and covariance ([`initial_covariance`]), and as radius the largest
/// distance from the centre to a core point. `None` when the errors are undefined.
fn initial_candidate<T>(
    initial: Initial<'_>,
    v: usize,
    frame: &crate::geometry::Frame,
    x0: &[f64; 5],
    reduced: bool,
    min_samples: usize,
    s: &mut Scratch<T>,
) -> Option<(RadiusFit, ShapeCovariance)> {
    let nb = &s.nb;
    if let Initial::OneRing(geom) = initial {
        let out = &mut s.init.samples;
        out.clear();
        let nor = &geom.vertex_normals;
        let entry = |q: usize| nb.points.iter().position(|&p| p as usize == q);
        for_each_ring_face(geom, v, |j, l, va| {
            for (p, q) in [(v, j), (v, l), (j, l)] {
                let (nq, np) = (nor[q], nor[p]);
                if nq == Vec3::zeros() || np == Vec3::zeros() {
                    continue;
                }
                let Some((e, w)) = ring_edge(geom, p, q, va) else {
                    continue;
                };
                let (Some(ip), Some(iq)) = (entry(p), entry(q)) else {
                    continue;
                };
                let dn = nq - np;
                out.push(NormalVariationSample {
                    a: frame.local(&e),
                    b: nalgebra::Vector2::new(dn.dot(&frame.u), dn.dot(&frame.v)),
                    points: [ip as u32, iq as u32],
                    leverage_candidate: false,
                    weight: w,
                });
            }
        });
    }
    if s.init.samples.len() < min_samples {
        return None;
    }
    let (sigma, cov) = initial_covariance(&s.init.samples, x0, reduced, nb.len(), &mut s.stats)?;
    let radius = nb
        .offsets
        .iter()
        .zip(&nb.core)
        .filter(|(_, &c)| c)
        .map(|(o, _)| o.norm())
        .fold(0.0, f64::max);
    let h = nb.mean_knn_distance;
    let fit = RadiusFit {
        factor: if h > 0.0 { radius / h } else { 0.0 },
        radius,
        x: *x0,
        std_err: Some(cov.std_err()),
        sigma,
        samples: s.init.samples.len(),
        initial: true,
    };
    Some((fit, cov))
}

/// The part of `nb` (gathered at a larger radius) within radius `r`: the core (the one-ring /
/// the `K` nearest, always kept, as in the gathered support) and every point `p` with
/// `|p - p_centre| <= r` (the ball of the support definition) whose distance along the support
/// (geodesic on meshes) is at most `2 r`, which keeps out points that are close in space but
/// reached only around the far side of the larger region. Written into `out`, reusing its
/// allocations.
fn subset_within(nb: &Neighborhood, r: f64, out: &mut Neighborhood) {
    let r2 = r * r;
    out.subset_of(nb, |n, k| {
        n.core[k] || (n.offsets[k].norm_squared() <= r2 && n.distances[k] <= 2.0 * r)
    });
    out.radius = r;
}

fn termination_code(t: Termination) -> f64 {
    match t {
        Termination::Converged => 0.0,
        Termination::MaxIterations => 1.0,
        Termination::DegenerateSystem => 2.0,
        Termination::ZeroScale => 3.0,
        Termination::NonFinite => 4.0,
    }
}

/// `n` fits to be overwritten, for the sinks that collect a vector of fits.
fn placeholders(n: usize) -> Vec<VertexFit> {
    let mut fits = Vec::with_capacity(n);
    fits.resize_with(n, || Err(Status::NotFinite));
    fits
}

/// Step 10, the output field built a vertex at a time ([`FieldRows::put`]) from each vertex's
/// final fit, so that the fits need not be held all at once: principal curvatures and
/// directions, the status, the diagnostics columns of [`MEstimation`] and, where the fit
/// computes statistics, the standard errors ([`super::uncertainty::propagate`], with the bias
/// bounds).
struct FieldRows {
    values: Vec<Option<crate::field::PrincipalCurvatures>>,
    status: Vec<Status>,
    /// `iterations`, `termination`, `sigma`, `inlier_share`, `samples`, `support_radius`.
    columns: [Vec<Option<f64>>; 6],
    /// `None` where the selector computes no statistics.
    uncertainty: Option<Vec<Option<crate::field::CurvatureUncertainty>>>,
    /// Whether some fit has a covariance (the standard errors are then part of the field).
    any_cov: bool,
}

impl FieldRows {
    /// The diagnostics columns' names and length powers ([`Column`]).
    const COLUMNS: [(&'static str, i32); 6] = [
        ("iterations", 0),
        ("termination", 0),
        ("sigma", 0),
        ("inlier_share", 0),
        ("samples", 0),
        ("support_radius", 1),
    ];

    /// Rows for `n` vertices; `statistics`: whether the fits may carry covariances
    /// ([`SupportSelector::needs_statistics`]).
    fn new(n: usize, statistics: bool) -> Self {
        Self {
            values: vec![None; n],
            status: vec![Status::Ok; n],
            columns: std::array::from_fn(|_| vec![None; n]),
            uncertainty: statistics.then(|| vec![None; n]),
            any_cov: false,
        }
    }

    /// Row `v` from its final fit: a value where the fit succeeded with finite principal
    /// curvatures (else the status `not-finite`, or the fit's own status where it failed), the
    /// diagnostics where there is a value and they are finite, and the standard errors.
    fn put(&mut self, v: usize, fit: &VertexFit) {
        let (f, status) = match fit {
            Ok((f, s)) => (f, *s),
            Err(s) => {
                self.status[v] = *s;
                return;
            }
        };
        self.any_cov |= f.cov.is_some();
        let p = f.shape.principal();
        if !p.is_finite() {
            self.status[v] = Status::NotFinite;
            return;
        }
        self.values[v] = Some(p);
        self.status[v] = status;
        let cells = [
            f.report.map(|r| r.iterations as f64),
            f.report.map(|r| termination_code(r.termination)),
            f.report.map(|r| r.sigma),
            f.inlier_share,
            Some(f.samples as f64),
            Some(f.radius),
        ];
        for (column, x) in self.columns.iter_mut().zip(cells) {
            column[v] = x.filter(|y| y.is_finite());
        }
        if let (Some(u), Some(cov)) = (self.uncertainty.as_mut(), f.cov.as_ref()) {
            let s = &f.shape;
            u[v] = super::uncertainty::propagate([s.a, s.b, s.d], cov).map(|e| match f.bias {
                Some([bh, bd]) => e.with_bias(bh, bd),
                None => e,
            });
        }
    }

    /// The field of the rows put.
    fn finish(self) -> CurvatureField {
        CurvatureField {
            values: self.values,
            status: self.status,
            derivatives: None,
            diagnostics: Self::COLUMNS
                .iter()
                .zip(self.columns)
                .map(|(&(name, power), values)| Column {
                    name: name.to_string(),
                    length_power: power,
                    values,
                })
                .collect(),
            uncertainty: self.uncertainty.filter(|_| self.any_cov),
        }
    }
}

impl<L, S, Sm, W, Sel> CurvatureEstimator for MEstimation<L, S, Sm, W, Sel>
where
    L: Loss + Clone,
    S: ScaleEstimator + Clone,
    Sm: Sampler,
    W: GeometricWeight,
    Sel: SupportSelector,
{
    fn name(&self) -> &str {
        "m-estimation"
    }

    fn supports_clouds(&self) -> bool {
        true
    }

    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        match surface {
            Surface::Mesh(geom) => {
                let n = geom.mesh.positions.len();
                let mut rows = FieldRows::new(n, self.selector.needs_statistics());
                self.mesh_fits_into(geom, FIT_BLOCK, &mut |v, fit| rows.put(v, &fit))?;
                Ok(rows.finish())
            }
            // no tree for no points; the checks are those of any other cloud
            Surface::Cloud(cloud) if cloud.cloud.is_empty() => self.cloud_field(
                cloud,
                &crate::neighborhood::BruteForceIndex::new(&cloud.cloud.positions),
            ),
            Surface::Cloud(cloud) => {
                let tree = crate::cloud::KdTree::new(&cloud.cloud.positions)?;
                self.cloud_field(cloud, &tree)
            }
        }
    }

    fn estimate_cloud_with_tree(
        &self,
        cloud: &crate::geometry::CloudGeometry<'_>,
        tree: &crate::cloud::KdTree,
    ) -> Result<CurvatureField> {
        if tree.len() != cloud.cloud.len() {
            return Err(Error::InvalidParameter {
                name: "tree",
                reason: format!("has {} points, the cloud {}", tree.len(), cloud.cloud.len()),
            });
        }
        self.cloud_field(cloud, tree)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curvature::Adaptive;

    /// The field of a vector of fits, a row per fit in index order ([`FieldRows`]).
    fn field_from_robust(fits: &[VertexFit], statistics: bool) -> CurvatureField {
        let mut rows = FieldRows::new(fits.len(), statistics);
        for (v, fit) in fits.iter().enumerate() {
            rows.put(v, fit);
        }
        rows.finish()
    }

    /// `latest_in_rings` is the largest rank over the rings `Csr::rings_into` gathers, at every
    /// vertex of a torus's one-ring graph (a shuffled rank, 0 to 3 rings) and of a directed
    /// graph with rows that point past the last row (left out by both).
    #[test]
    fn latest_in_rings_is_the_rings_largest_rank() {
        use rand::seq::SliceRandom;
        use rand::SeedableRng;
        let torus =
            crate::synthetic::regular_grid(&crate::synthetic::Torus::default(), 12, 6).unwrap();
        let topo = crate::geometry::Topology::new(&torus.mesh);
        let directed =
            crate::geometry::Csr::from_rows(vec![vec![1, 9], vec![2], vec![0, 3], vec![]]);
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for graph in [&topo.one_ring, &directed] {
            let n = graph.rows();
            let mut rank: Vec<u32> = (0..n as u32).collect();
            rank.shuffle(&mut rng);
            for rings in 0..4 {
                let latest = latest_in_rings(graph, &|u| rank[u as usize], n, rings);
                let mut seen = Vec::new();
                for (v, &got) in latest.iter().enumerate() {
                    graph.rings_into(v as u32, rings, &mut seen);
                    let want = seen.iter().map(|&u| rank[u as usize]).max().unwrap();
                    assert_eq!(got, want, "vertex {v}, {rings} rings");
                }
            }
        }
    }

    /// The pooled-bias pass streamed in blocks ([`MEstimation::fit_pooled`]) gives the same
    /// bits as the pass over the whole surface at once (one block): a decision reads only its
    /// rings' slopes and normals, which are final once those vertices are fitted. On a noisy
    /// torus (index order, blocks of 7 vertices: the rings cross block borders everywhere, and
    /// the torus's first rows wait for its last) and a noisy scan-like cloud (the kd-tree's
    /// locality order, blocks of 13 points), where the pass changes the choice at some
    /// vertices (checked, so that the comparison covers the replacements). The field that
    /// `estimate` fills row by row from the sink is the field of the collected fits.
    #[test]
    fn the_streamed_pooled_pass_is_the_whole_pass() {
        let est = MEstimation::default();
        let bits = |fits: &[VertexFit]| format!("{fits:?}");
        let torus =
            crate::synthetic::regular_grid(&crate::synthetic::Torus::default(), 40, 20).unwrap();
        let torus = torus
            .with_noise(&crate::synthetic::Noise::new(0.02, 3).unwrap())
            .unwrap()
            .0;
        let geom =
            crate::geometry::MeshGeometry::new(&torus.mesh, crate::geometry::NormalWeighting::Area);
        let n = geom.mesh.positions.len();
        let whole = est.fits_mesh_in_blocks(&geom, n).unwrap();
        assert_eq!(
            bits(&whole),
            bits(&est.fits_mesh_in_blocks(&geom, 7).unwrap())
        );
        let unpooled = MEstimation::default()
            .with_support_selector(Adaptive::default().with_bias_pooling(None))
            .fits_mesh(&geom)
            .unwrap();
        let radius = |f: &VertexFit| f.as_ref().ok().map(|(r, _)| r.radius);
        let moved = whole
            .iter()
            .zip(&unpooled)
            .filter(|(a, b)| radius(a) != radius(b))
            .count();
        assert!(moved > 0, "the pass moved no choice");
        let field = |f: &CurvatureField| format!("{f:?}");
        assert_eq!(
            field(&est.estimate(Surface::Mesh(&geom)).unwrap()),
            field(&field_from_robust(&whole, true))
        );

        let scan = crate::synthetic::scan_cloud(
            &crate::synthetic::Sphere::default(),
            &crate::synthetic::ScanOptions {
                points: 1500,
                noise: 0.01,
                ..Default::default()
            },
        )
        .unwrap();
        let cloud = crate::geometry::PointCloud::new(scan.points.clone(), None).unwrap();
        let geometry = crate::geometry::CloudGeometry {
            cloud: &cloud,
            normals: scan.normals.clone(),
        };
        let tree = crate::cloud::KdTree::new(&cloud.positions).unwrap();
        assert!(crate::neighborhood::SpatialIndex::locality_order(&tree).is_some());
        let whole = est.fits_cloud_in_blocks(&geometry, &tree, 1500).unwrap();
        let blocked = est.fits_cloud_in_blocks(&geometry, &tree, 13).unwrap();
        assert_eq!(bits(&whole), bits(&blocked));
        assert_eq!(
            field(&est.estimate_cloud_with_tree(&geometry, &tree).unwrap()),
            field(&field_from_robust(&whole, true))
        );
    }

    /// The sequence of radii continues past the selector's steps only where the spacing floor
    /// exceeds the vertex's spacing, until it reaches `factor(steps - 1) floor`, by at most
    /// `MAX_EXTRA_STEPS`; a single-radius selector never changes.
    #[test]
    fn the_sequence_extends_to_the_spacing_floor() {
        let adaptive = MEstimation::default().with_support_selector(Adaptive::DEFAULT);
        let base = adaptive.support.factor;
        assert_eq!(adaptive.vertex_steps(1.0, base, 0.0), 4);
        assert_eq!(adaptive.vertex_steps(1.0, base, 1.0), 4);
        // reach 5.0625 x 2: 7.59 h fits, 11.39 h does not
        assert_eq!(adaptive.vertex_steps(1.0, base, 2.0), 5);
        assert_eq!(adaptive.vertex_steps(1.0, base, 100.0), 4 + MAX_EXTRA_STEPS);
        let fixed = MEstimation::thesis();
        assert_eq!(fixed.vertex_steps(1.0, base, 100.0), 1);
    }
}
