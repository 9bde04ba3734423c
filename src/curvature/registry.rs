//! Every estimator by name, so that the CLI, the benches and the accuracy suite build methods
//! the same way.

use super::baselines::{
    CubicFit, IntegralInvariant, Meyer, NormalCycle, NormalSections, Radius, Rusinkiewicz,
};
use super::{CurvatureEstimator, MEstimation, OneRing, SupportKind};
use crate::fit::{FitModel, SamplerKind, WeightKind};
use crate::neighborhood::SupportOptions;
use crate::robust::{Acceleration, LossKind, ScaleKind};
use crate::{Error, Result};

/// A method's name on the command line, with a one-line description and its source.
#[derive(Clone, Copy, Debug)]
pub struct MethodInfo {
    /// Name (`--method`).
    pub name: &'static str,
    /// One line: what it does and where it comes from.
    pub description: &'static str,
}

/// Every method curvest carries, in the order the README lists them.
pub const METHODS: &[MethodInfo] = &[
    MethodInfo {
        name: "m-estimation",
        description:
            "robust IRLS fit (Geman-McClure, MAD scale, leverage cut; Kalogerakis thesis ch. 5) over a support radius chosen per vertex by intersecting confidence intervals (the default; `+fixed`: the thesis's 3x the local spacing)",
    },
    MethodInfo {
        name: "one-ring",
        description:
            "least-squares fit of normal variations over the one-ring (Kalogerakis thesis ch. 4)",
    },
    MethodInfo {
        name: "rusinkiewicz",
        description: "per-face fit of the second fundamental form, averaged at vertices (Rusinkiewicz, 3DPVT 2004)",
    },
    MethodInfo {
        name: "meyer",
        description: "cotangent mean curvature and angle defect over mixed areas (Meyer, Desbrun, Schroeder, Barr 2003)",
    },
    MethodInfo {
        name: "normal-cycle",
        description: "edge dihedral-angle tensor over the one-ring or a ball (Cohen-Steiner and Morvan, SoCG 2003)",
    },
    MethodInfo {
        name: "cubic-fit",
        description: "cubic height-field fit of positions and normals over the 2-ring (Goldfeather and Interrante, TOG 2004)",
    },
    MethodInfo {
        name: "integral-invariant",
        description: "PCA of the surface patch inside a ball (Pottmann, Wallner, Huang, Yang, CAGD 2007/2009)",
    },
    MethodInfo {
        name: "normal-sections",
        description: "eight grown normal sections and a weighted Euler fit (Kalogerakis thesis 3.2)",
    },
];

/// Options shared by the methods; each method reads the ones it has.
#[derive(Clone, Debug)]
pub struct MethodOptions {
    /// Sampler of the robust fit.
    pub sampler: SamplerKind,
    /// Loss of the robust fit.
    pub loss: LossKind,
    /// Scale estimator of the robust fit.
    pub scale: ScaleKind,
    /// Support factor and K.
    pub support: SupportOptions,
    /// Fixed (thesis) or adaptive support radius for the robust fit.
    pub support_kind: SupportKind,
    /// The robust fit's normal-variation model (default: thesis eq. 4.5, [`FitModel::Plain`]).
    pub fit_model: FitModel,
    /// Prior (geometric) weight of the robust fit's samples (default: the softened inverse
    /// squared distance; `InverseSquaredDistance` is the thesis's form).
    pub weight: WeightKind,
    /// IRLS iteration cap.
    pub max_iter: usize,
    /// IRLS tolerance.
    pub tol: f64,
    /// Acceleration of the IRLS iteration (default: Anderson, depth 3).
    pub acceleration: Acceleration,
    /// Fit curvature derivatives too (methods that support it).
    pub derivatives: bool,
    /// Ball radius for ball-based baselines, in units of the mean edge length (`None`: the
    /// method's default).
    pub radius: Option<f64>,
    /// The whole surface's statistics of the robust fit's adaptive support, for a piece of a
    /// larger surface ([`crate::curvature::SurfaceStats`], [`crate::tile`]; `None`: computed
    /// from the surface estimated on).
    pub surface_stats: Option<crate::curvature::SurfaceStats>,
}

impl Default for MethodOptions {
    fn default() -> Self {
        Self {
            sampler: SamplerKind::Dense,
            loss: LossKind::default(),
            scale: ScaleKind::default(),
            support: SupportOptions::default(),
            support_kind: SupportKind::Adaptive,
            fit_model: FitModel::Plain,
            weight: WeightKind::default(),
            max_iter: 50,
            tol: 1e-10,
            acceleration: Acceleration::ANDERSON,
            derivatives: false,
            radius: None,
            surface_stats: None,
        }
    }
}

/// The robust fit (`m-estimation`) with every strategy chosen at run time, as [`create`]
/// builds it.
pub type ConfiguredFit = MEstimation<LossKind, ScaleKind, SamplerKind, WeightKind, SupportKind>;

/// The robust fit `m-estimation` with `opts`, as a concrete type ([`create`] boxes it).
pub fn robust_fit(opts: &MethodOptions) -> Result<ConfiguredFit> {
    MEstimation::default()
        .with_loss(opts.loss)
        .with_scale(opts.scale)
        .with_sampler(opts.sampler)
        .with_support(opts.support)
        .with_support_selector(opts.support_kind)
        .with_fit_model(opts.fit_model)
        .with_weight(opts.weight)
        .with_max_iter(opts.max_iter)
        .with_surface_stats(opts.surface_stats)
        .with_tol(opts.tol)?
        .with_acceleration(opts.acceleration)
}

/// Builds the method `name` (one of [`METHODS`]) with `opts`. Unknown names are an [`Error::InvalidParameter`] that
/// lists the known ones.
///
/// ```
/// use curvest::curvature::registry::{create, MethodOptions};
/// let m = create("one-ring", &MethodOptions::default()).unwrap();
/// assert_eq!(m.name(), "one-ring");
/// assert!(create("nope", &MethodOptions::default()).is_err());
/// ```
pub fn create(name: &str, opts: &MethodOptions) -> Result<Box<dyn CurvatureEstimator>> {
    Ok(match name {
        "m-estimation" => Box::new(robust_fit(opts)?),
        "one-ring" => Box::new(OneRing::default().with_derivatives(opts.derivatives)),
        "rusinkiewicz" => Box::new(Rusinkiewicz::default().with_derivatives(opts.derivatives)),
        "meyer" => Box::new(Meyer::default()),
        "normal-cycle" => match opts.radius {
            None => Box::new(NormalCycle::default()),
            Some(r) => Box::new(NormalCycle::default().with_radius(Radius::MeanEdge(r))?),
        },
        "cubic-fit" => Box::new(CubicFit::default()),
        "integral-invariant" => match opts.radius {
            None => Box::new(IntegralInvariant::default()),
            Some(r) => Box::new(IntegralInvariant::default().with_radius(Radius::MeanEdge(r))?),
        },
        "normal-sections" => Box::new(NormalSections::default()),
        _ => {
            return Err(Error::InvalidParameter {
                name: "method",
                reason: format!(
                    "unknown method `{name}` (known: {})",
                    METHODS
                        .iter()
                        .map(|m| m.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
        }
    })
}

/// Builds a method from a specification `name`, `name@R` or `m-estimation+OPT[+OPT...]`:
/// `R` is a ball radius in mean edge lengths for the ball-based baselines (`normal-cycle@2`,
/// `integral-invariant@5`); an `OPT` of the robust fit is `adaptive` (adaptive support),
/// `fixed`, `fF` (support factor `F`, radius `F x h`: `m-estimation+f2.25`), `joint`,
/// `joint-refit` or `plain` (the fit's model, [`FitModel`]), `thesis-normals`
/// (the thesis's pruning on the raw normals, without the default outlier guard,
/// [`crate::neighborhood::SupportOptions::robust_normals`]), `none` (plain
/// IRLS), `anderson` or `anderson:M` (IRLS acceleration), so that one
/// bench run can compare variants under their own names. The other options come from `opts`.
///
/// ```
/// use curvest::curvature::registry::{create_spec, MethodOptions};
/// let o = MethodOptions::default();
/// assert!(create_spec("normal-cycle@2", &o).is_ok());
/// assert!(create_spec("normal-cycle@x", &o).is_err());
/// assert_eq!(create_spec("m-estimation+anderson", &o).unwrap().name(), "m-estimation+anderson");
/// assert!(create_spec("m-estimation+fast", &o).is_err());
/// assert!(create_spec("m-estimation+f2.25", &o).is_ok());
/// assert!(create_spec("m-estimation+thesis-normals", &o).is_ok());
/// assert!(create_spec("m-estimation+adaptive+joint", &o).is_ok());
/// assert!(create_spec("m-estimation+f-1", &o).is_err());
/// assert!(create_spec("one-ring+anderson", &o).is_err());
/// ```
pub fn create_spec(spec: &str, opts: &MethodOptions) -> Result<Box<dyn CurvatureEstimator>> {
    if let Some((name, rest)) = spec.split_once('+') {
        if name != "m-estimation" {
            return Err(Error::InvalidParameter {
                name: "method",
                reason: format!("`{spec}`: only m-estimation takes +options"),
            });
        }
        let mut o = opts.clone();
        for opt in rest.split('+') {
            if let Some(f) = opt.strip_prefix('f').and_then(|f| f.parse::<f64>().ok()) {
                o.support = o.support.with_factor(f)?;
                continue;
            }
            match opt {
                "adaptive" | "fixed" => o.support_kind = SupportKind::from_name(opt)?,
                "plain" | "joint" | "joint-refit" => o.fit_model = FitModel::from_name(opt)?,
                "thesis-normals" => o.support = o.support.with_robust_normals(false),
                _ => {
                    o.acceleration =
                        Acceleration::from_name(opt).map_err(|_| Error::InvalidParameter {
                            name: "method",
                            reason: format!(
                                "`{spec}`: unknown option `{opt}` (known: adaptive, fixed, \
                                 fF, thesis-normals, plain, joint, joint-refit, none, anderson, \
                                 anderson:M)"
                            ),
                        })?
                }
            }
        }
        return Ok(Box::new(Labelled {
            label: spec.to_string(),
            inner: create(name, &o)?,
        }));
    }
    match spec.split_once('@') {
        None => create(spec, opts),
        Some((name, r)) => {
            let r: f64 = r.parse().map_err(|_| Error::InvalidParameter {
                name: "method",
                reason: format!("`{spec}`: the radius after `@` must be a number"),
            })?;
            if !matches!(name, "normal-cycle" | "integral-invariant") {
                return Err(Error::InvalidParameter {
                    name: "method",
                    reason: format!(
                        "`{spec}`: only normal-cycle and integral-invariant take a radius"
                    ),
                });
            }
            let mut o = opts.clone();
            o.radius = Some(r);
            Ok(Box::new(Labelled {
                label: spec.to_string(),
                inner: create(name, &o)?,
            }))
        }
    }
}

/// An estimator reported under another name (the `name@R` specification), so that a method at
/// two radii shows as two methods in reports.
struct Labelled {
    label: String,
    inner: Box<dyn CurvatureEstimator>,
}

impl CurvatureEstimator for Labelled {
    fn name(&self) -> &str {
        &self.label
    }
    fn supports_clouds(&self) -> bool {
        self.inner.supports_clouds()
    }
    fn estimate(&self, surface: super::Surface<'_>) -> Result<crate::field::CurvatureField> {
        self.inner.estimate(surface)
    }
    fn estimate_cloud_with_tree(
        &self,
        cloud: &crate::geometry::CloudGeometry<'_>,
        tree: &crate::cloud::KdTree,
    ) -> Result<crate::field::CurvatureField> {
        self.inner.estimate_cloud_with_tree(cloud, tree)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every listed method can be built, reports its own name, and nothing unlisted is built.
    #[test]
    fn listed_methods_and_create_agree() {
        for m in METHODS {
            let e = create(m.name, &MethodOptions::default()).unwrap();
            assert_eq!(e.name(), m.name);
        }
        let e = create_spec("integral-invariant@5", &MethodOptions::default()).unwrap();
        assert_eq!(e.name(), "integral-invariant@5");
        assert!(create_spec("meyer@2", &MethodOptions::default()).is_err());
    }
}
