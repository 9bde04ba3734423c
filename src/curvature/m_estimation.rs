//! The robust M-estimation of the shape operator (thesis ch. 5).

use super::one_ring::{accumulate_one_ring, TensorSystem};
use super::{
    CentrePairSampler, Column, CurvatureEstimator, CurvatureField, GeometricWeight,
    InverseSquaredDistance, NormalVariationSample, SampleBuffer, Sampler, SamplerKind,
    ShapeOperator, Status, Surface, WeightKind,
};
use crate::neighborhood::{Neighborhood, Pruning, SupportOptions, SupportRegion};
use crate::robust::{
    GemanMcClure, Irls, IrlsReport, IrlsWorkspace, LeverageCut, LinearSample, Loss, Mad,
    SampleSlice, ScaleEstimator, Termination,
};
use crate::{Error, Result};
use rayon::prelude::*;

impl LinearSample<5, 2> for NormalVariationSample {
    /// The two rows of thesis eq. 4.5 for `x = (a, b, c, d, e)`:
    /// `[e.u, e.v, e.n, 0, 0] . x = dn.u` and `[0, e.u, 0, e.v, e.n] . x = dn.v`.
    #[inline]
    fn rows(&self) -> ([[f64; 5]; 2], [f64; 2]) {
        let a = &self.a;
        (
            [[a.x, a.y, a.z, 0.0, 0.0], [0.0, a.x, 0.0, a.y, a.z]],
            [self.b.x, self.b.y],
        )
    }
    #[inline]
    fn prior_weight(&self) -> f64 {
        self.weight
    }
    #[inline]
    fn leverage_candidate(&self) -> bool {
        self.leverage_candidate
    }
}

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
}

/// Robust curvature by M-estimation (E. Kalogerakis, thesis ch. 5; §5.3.1 lists the steps).
///
/// For every vertex (or point) `i`:
/// 1. initial estimate `x_0 = (a, b, c, d, e)`: the one-ring fit of ch. 4 on meshes
///    ([`super::OneRing`]); on point clouds the least-squares fit of the pairs `(i, j)` for the
///    `K` nearest `j`, weighted by `1 / |p_j - p_i|^2` (§5.1.4);
/// 2. support region: every point within `factor x h` of `p_i` (`h` the mean distance to the
///    `K = 6` nearest points, `factor = 3.0`), plus the one-ring on meshes (§5.1.3;
///    [`crate::neighborhood`]), with geodesic distances on meshes and Euclidean on clouds;
/// 3. pruning of points whose normal, or on meshes an incident face normal, is more than 90
///    degrees from `n_i` (§5.1.1);
/// 4. normal-variation samples from the [`Sampler`] (dense: all pairs, the default; or edges),
///    each with the prior weight of the [`GeometricWeight`] (default `2 / (d_a^2 + d_b^2)`,
///    §5.1.2);
/// 5. IRLS ([`Irls`]) with the [`Loss`] (default Geman-McClure, §5.2) on the residuals
///    `r = |X A - B|`, scale from the [`ScaleEstimator`] (default MAD, `1.4826 median |r|`)
///    floored at its value at `x_0`, the 2-sigma leverage cut for samples with a point outside
///    the core (one-ring / `K` nearest), at most 50 iterations, relative tolerance 1e-10, and the
///    lowest-cost iterate returned;
/// 6. principal curvatures and directions from `[[a, b], [b, d]]`.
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
/// whose final weight exceeds half the largest), `samples`, `support_radius`.
#[derive(Clone, Debug)]
pub struct MEstimation<L = GemanMcClure, S = Mad, Sm = SamplerKind, W = WeightKind> {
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
}

impl Default for MEstimation {
    fn default() -> Self {
        Self {
            loss: GemanMcClure::DEFAULT,
            scale: Mad::DEFAULT,
            sampler: SamplerKind::Dense,
            weight: WeightKind::InverseSquaredDistance,
            support: SupportOptions::default(),
            pruning: Pruning::default(),
            max_iter: 50,
            tol: 1e-10,
            leverage: Some(LeverageCut::DEFAULT),
            floor_at_initial: true,
        }
    }
}

impl<L, S, Sm, W> MEstimation<L, S, Sm, W> {
    /// Replaces the loss (e.g. `Huber::DEFAULT`, `LossKind::parse("tukey")?`).
    pub fn with_loss<L2: Loss>(self, loss: L2) -> MEstimation<L2, S, Sm, W> {
        MEstimation {
            loss,
            scale: self.scale,
            sampler: self.sampler,
            weight: self.weight,
            support: self.support,
            pruning: self.pruning,
            max_iter: self.max_iter,
            tol: self.tol,
            leverage: self.leverage,
            floor_at_initial: self.floor_at_initial,
        }
    }

    /// Replaces the scale estimator.
    pub fn with_scale<S2: ScaleEstimator>(self, scale: S2) -> MEstimation<L, S2, Sm, W> {
        MEstimation {
            loss: self.loss,
            scale,
            sampler: self.sampler,
            weight: self.weight,
            support: self.support,
            pruning: self.pruning,
            max_iter: self.max_iter,
            tol: self.tol,
            leverage: self.leverage,
            floor_at_initial: self.floor_at_initial,
        }
    }

    /// Replaces the sampler (dense or edge).
    pub fn with_sampler<Sm2: Sampler>(self, sampler: Sm2) -> MEstimation<L, S, Sm2, W> {
        MEstimation {
            loss: self.loss,
            scale: self.scale,
            sampler,
            weight: self.weight,
            support: self.support,
            pruning: self.pruning,
            max_iter: self.max_iter,
            tol: self.tol,
            leverage: self.leverage,
            floor_at_initial: self.floor_at_initial,
        }
    }

    /// Replaces the geometric weight.
    pub fn with_weight<W2: GeometricWeight>(self, weight: W2) -> MEstimation<L, S, Sm, W2> {
        MEstimation {
            loss: self.loss,
            scale: self.scale,
            sampler: self.sampler,
            weight,
            support: self.support,
            pruning: self.pruning,
            max_iter: self.max_iter,
            tol: self.tol,
            leverage: self.leverage,
            floor_at_initial: self.floor_at_initial,
        }
    }

    /// Sets the support options (factor and `K`).
    pub fn with_support(mut self, support: SupportOptions) -> Self {
        self.support = support;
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

    /// Sets (or with `None` removes) the leverage cut.
    pub fn with_leverage(mut self, cut: Option<LeverageCut>) -> Self {
        self.leverage = cut;
        self
    }

    /// Sets the pruning angle.
    pub fn with_pruning(mut self, pruning: Pruning) -> Self {
        self.pruning = pruning;
        self
    }
}

/// Per-thread scratch of the robust fit.
struct Scratch<T> {
    region: T,
    nb: Neighborhood,
    samples: SampleBuffer,
    init: SampleBuffer,
    irls: IrlsWorkspace,
}

/// How the initial estimate of a vertex is made.
#[derive(Clone, Copy)]
#[allow(dead_code)] // KNearest is used by the point-cloud path (being wired)
enum Initial<'a> {
    OneRing(&'a crate::geometry::MeshGeometry<'a>),
    KNearest,
}

impl<L, S, Sm, W> MEstimation<L, S, Sm, W>
where
    L: Loss + Clone,
    S: ScaleEstimator + Clone,
    Sm: Sampler,
    W: GeometricWeight,
{
    fn irls(&self) -> Irls<L, S> {
        let mut irls = Irls::new(self.loss.clone(), self.scale.clone());
        irls.max_iter = self.max_iter;
        irls.tol = self.tol;
        irls.leverage = self.leverage;
        irls.floor_at_initial = self.floor_at_initial;
        irls.record_weights = true;
        irls
    }

    /// The robust fit at every vertex of a region provider, in parallel.
    fn fit_all<R: SupportRegion>(
        &self,
        region: &R,
        initial: Initial<'_>,
    ) -> Vec<std::result::Result<(RobustFit, Status), Status>> {
        let irls = self.irls();
        (0..region.len())
            .into_par_iter()
            .with_min_len(64)
            .map_init(
                || Scratch {
                    region: region.scratch(),
                    nb: Neighborhood::new(),
                    samples: SampleBuffer::new(),
                    init: SampleBuffer::new(),
                    irls: IrlsWorkspace::new(),
                },
                |s, v| self.fit_one(region, initial, &irls, v, s),
            )
            .collect()
    }

    fn fit_one<R: SupportRegion>(
        &self,
        region: &R,
        initial: Initial<'_>,
        irls: &Irls<L, S>,
        v: usize,
        s: &mut Scratch<R::Scratch>,
    ) -> std::result::Result<(RobustFit, Status), Status> {
        region.gather(v, &mut s.region, &mut s.nb);
        let frame = s.nb.centre_frame().ok_or(Status::NoNormal)?;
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
                    &InverseSquaredDistance,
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
        let mut x: [f64; 5] = x0.into();
        let radius = s.nb.radius;
        self.pruning.apply(&mut s.nb);
        self.sampler
            .sample(&s.nb, &frame, &self.weight, &mut s.samples);
        let n = s.samples.samples.len();
        let initial_only = |x: &[f64; 5]| {
            let shape = ShapeOperator::new(frame, x[0], x[1], x[3]);
            Ok((
                RobustFit {
                    shape,
                    report: None,
                    samples: n,
                    inlier_share: None,
                    radius,
                },
                Status::Fallback,
            ))
        };
        // With fewer than 3 samples (6 equations) the 5 unknowns are not determined.
        if n < 3 {
            return initial_only(&x);
        }
        let model = SampleSlice::new(&s.samples.samples);
        let report = match irls.solve(&model, &mut x, &mut s.irls) {
            Ok(r) => r,
            // invalid input to the solver (a non-finite initial residual): keep x_0
            Err(_) => return initial_only(&x0.into()),
        };
        if !x.iter().all(|c| c.is_finite()) {
            return Err(Status::NotFinite);
        }
        let shape = ShapeOperator::new(frame, x[0], x[1], x[3]);
        let status = if reduced && report.best_iteration == 0 {
            Status::Fallback
        } else {
            Status::Ok
        };
        Ok((
            RobustFit {
                shape,
                report: Some(report),
                samples: n,
                inlier_share: s.irls.weight_share_above(0.5),
                radius,
            },
            status,
        ))
    }

    /// The per-vertex robust fits (shape operator and solver report) on a mesh.
    pub fn fits_mesh(
        &self,
        geom: &crate::geometry::MeshGeometry<'_>,
    ) -> Result<Vec<std::result::Result<(RobustFit, Status), Status>>> {
        self.sampler.check_weight(&self.weight)?;
        let support = crate::neighborhood::MeshSupport::new(geom, self.support);
        Ok(self.fit_all(&support, Initial::OneRing(geom)))
    }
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

/// Builds the output field and the diagnostics columns from robust fits.
pub(crate) fn field_from_robust(
    fits: &[std::result::Result<(RobustFit, Status), Status>],
) -> CurvatureField {
    let mut field = CurvatureField::from_results(
        fits.iter()
            .map(|r| r.map(|(f, _)| f.shape.principal()))
            .collect(),
    );
    for (st, fit) in field.status.iter_mut().zip(fits) {
        if let (Status::Ok, Ok((_, s))) = (*st, fit) {
            *st = *s;
        }
    }
    let col = |name: &str, f: &dyn Fn(&RobustFit) -> Option<f64>| Column {
        name: name.to_string(),
        values: fits
            .iter()
            .zip(&field.values)
            .map(|(r, v)| v.and(r.as_ref().ok().and_then(|(x, _)| f(x))))
            .map(|x| x.filter(|y| y.is_finite()))
            .collect(),
    };
    field.diagnostics = vec![
        col("iterations", &|f| f.report.map(|r| r.iterations as f64)),
        col("termination", &|f| {
            f.report.map(|r| termination_code(r.termination))
        }),
        col("sigma", &|f| f.report.map(|r| r.sigma)),
        col("inlier_share", &|f| f.inlier_share),
        col("samples", &|f| Some(f.samples as f64)),
        col("support_radius", &|f| Some(f.radius)),
    ];
    field
}

impl<L, S, Sm, W> CurvatureEstimator for MEstimation<L, S, Sm, W>
where
    L: Loss + Clone,
    S: ScaleEstimator + Clone,
    Sm: Sampler,
    W: GeometricWeight,
{
    fn name(&self) -> &str {
        "m-estimation"
    }

    fn supports_clouds(&self) -> bool {
        true
    }

    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        let fits = match surface {
            Surface::Mesh(geom) => self.fits_mesh(geom)?,
            Surface::Cloud(_) => {
                return Err(Error::Unsupported(
                    "m-estimation on point clouds needs the cloud support (not yet wired)".into(),
                ))
            }
        };
        Ok(field_from_robust(&fits))
    }
}
