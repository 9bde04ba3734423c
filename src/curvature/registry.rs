//! Every estimator by name, so that the CLI, the benches and the accuracy suite build methods
//! the same way.

use super::{CurvatureEstimator, MEstimation, OneRing, SamplerKind};
use crate::neighborhood::SupportOptions;
use crate::robust::{LossKind, ScaleKind};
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
            "robust M-estimation over an adaptive support (Kalogerakis thesis ch. 5; the default)",
    },
    MethodInfo {
        name: "one-ring",
        description:
            "least-squares fit of normal variations over the one-ring (Kalogerakis thesis ch. 4)",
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
    /// IRLS iteration cap.
    pub max_iter: usize,
    /// IRLS tolerance.
    pub tol: f64,
    /// Fit curvature derivatives too (methods that support it).
    pub derivatives: bool,
    /// Ball radius for ball-based baselines, in units of the mean edge length (`None`: the
    /// method's default).
    pub radius: Option<f64>,
}

impl Default for MethodOptions {
    fn default() -> Self {
        Self {
            sampler: SamplerKind::Dense,
            loss: LossKind::default(),
            scale: ScaleKind::default(),
            support: SupportOptions::default(),
            max_iter: 50,
            tol: 1e-10,
            derivatives: false,
            radius: None,
        }
    }
}

/// Builds the method `name` with `opts`. Unknown names are an [`Error::InvalidParameter`] that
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
        "m-estimation" => Box::new(
            MEstimation::default()
                .with_loss(opts.loss)
                .with_scale(opts.scale)
                .with_sampler(opts.sampler)
                .with_support(opts.support)
                .with_max_iter(opts.max_iter)
                .with_tol(opts.tol)?,
        ),
        "one-ring" => Box::new(OneRing::default().with_derivatives(opts.derivatives)),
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
