//! An estimator that returns the analytic values: the bench's own zero-error reference.

use crate::curvature::{CurvatureEstimator, Surface};
use crate::field::{CurvatureField, PrincipalCurvatures, Status};
use crate::{Error, Result};

/// Returns given per-vertex values (the analytic truth of a synthetic mesh) whatever the
/// surface, so that the bench's metrics on it must be exactly zero: a test of the bench, not a
/// method. Its name is `oracle`. Where the truth is undefined (`None`, the cone's apex) it gives
/// no estimate, with [`Status::NoNormal`] (the analytic normal is undefined there).
///
/// The truth belongs to one mesh; [`crate::eval::BenchConfig::with_oracle`] makes the runner
/// build one per mesh.
///
/// ```
/// use curvest::curvature::CurvatureEstimator;
/// use curvest::eval::Oracle;
/// let o = Oracle::new(Vec::new());
/// assert_eq!(o.name(), "oracle");
/// ```
#[derive(Clone, Debug, Default)]
pub struct Oracle {
    truth: Vec<Option<PrincipalCurvatures>>,
}

impl Oracle {
    /// The method name.
    pub const NAME: &'static str = "oracle";

    /// An oracle returning `truth[i]` at vertex `i` (no estimate where it is `None`).
    pub fn new(truth: Vec<Option<PrincipalCurvatures>>) -> Self {
        Self { truth }
    }

    /// The values it returns.
    pub fn truth(&self) -> &[Option<PrincipalCurvatures>] {
        &self.truth
    }
}

impl CurvatureEstimator for Oracle {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn supports_clouds(&self) -> bool {
        true
    }

    /// Errors: [`Error::InvalidParameter`] if the surface's vertex count differs from the
    /// truth's.
    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        if surface.len() != self.truth.len() {
            return Err(Error::InvalidParameter {
                name: "oracle",
                reason: format!(
                    "the oracle holds {} values but the surface has {} vertices",
                    self.truth.len(),
                    surface.len()
                ),
            });
        }
        Ok(CurvatureField::from_results(
            self.truth
                .iter()
                .map(|t| t.ok_or(Status::NoNormal))
                .collect(),
        ))
    }
}
