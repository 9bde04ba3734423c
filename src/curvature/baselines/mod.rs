//! The comparison methods of the thesis (ch. 3 and 6), each a [`CurvatureEstimator`].
//!
//! | method (`--method`) | type | one line | paper |
//! |---|---|---|---|
//! | `rusinkiewicz` | [`Rusinkiewicz`] | per-face least-squares fit of the second fundamental form from edges and normal differences, rotated to the vertices and averaged with mixed Voronoi weights; optional curvature derivatives | S. Rusinkiewicz, "Estimating curvatures and their derivatives on triangle meshes", 3DPVT 2004 |
//! | `meyer` | [`Meyer`] | cotangent mean-curvature normal and angle-defect Gaussian curvature over the mixed area; directions from a least-squares fit of the edges' normal curvatures | M. Meyer, M. Desbrun, P. Schröder, A. Barr, "Discrete differential-geometry operators for triangulated 2-manifolds", VisMath 2003 |
//! | `normal-cycle` | [`NormalCycle`] | edge tensor `sum beta(e) abs(e ∩ B) e e^T / abs(B)` over the one-ring or a ball | D. Cohen-Steiner, J.-M. Morvan, "Restricted Delaunay triangulations and normal cycle", SoCG 2003 |
//! | `cubic-fit` | [`CubicFit`] | cubic height-field fit to the 2-ring's positions and normals in the vertex frame | J. Goldfeather, V. Interrante, "A novel cubic-order algorithm for approximating principal direction vectors", ACM TOG 2004 |
//! | `integral-invariant` | [`IntegralInvariant`] | PCA of the surface patch inside a ball: centroid offset and covariance give `k1`, `k2` | H. Pottmann, J. Wallner, Y.-L. Yang, Y.-K. Lai, S.-M. Hu, "Principal curvatures from the integral invariant viewpoint", CAGD 2007; H. Pottmann, J. Wallner, Q.-X. Huang, Y.-L. Yang, "Integral invariants for robust geometry processing", CAGD 2009 |
//! | `normal-sections` | [`NormalSections`] | eight normal sections grown as polylines while a quadratic fits, then a weighted Euler-formula fit | E. Kalogerakis, thesis §3.2 (after Hameiri and Shimshoni 2003; Simari et al. 2006) |
//!
//! All of them run on meshes only (a point cloud gets [`crate::Error::Unsupported`]), use the
//! vertex normals of the [`Surface`] (so that a comparison uses the same normals for every
//! method, thesis ch. 6), follow DESIGN.md §1 (`k1 >= k2` signed, positive on a sphere with
//! outward normals, `d1 x d2 = n`), and report vertices they cannot estimate with a
//! [`crate::field::Status`] and `None`, never NaN. Per-vertex work runs under rayon by
//! gathering with per-thread scratch, so results are identical for any thread count.
//!
//! [`all`] returns every method at its default for the registry.

mod common;
mod cubic_fit;
mod integral_invariant;
mod meyer;
mod normal_cycle;
mod normal_sections;
mod patch;
mod rusinkiewicz;

pub use common::Radius;
pub use cubic_fit::CubicFit;
pub use integral_invariant::IntegralInvariant;
pub use meyer::Meyer;
pub use normal_cycle::{NormalCycle, Region};
pub use normal_sections::NormalSections;
pub use rusinkiewicz::Rusinkiewicz;

use super::CurvatureEstimator;
#[cfg(doc)]
use super::Surface;

/// Every baseline at its default configuration, in the order of the table above.
///
/// ```
/// let names: Vec<String> = curvest::curvature::baselines::all()
///     .iter()
///     .map(|e| e.name().to_string())
///     .collect();
/// assert_eq!(names[0], "rusinkiewicz");
/// assert_eq!(names.len(), 6);
/// ```
pub fn all() -> Vec<Box<dyn CurvatureEstimator>> {
    vec![
        Box::new(Rusinkiewicz::default()),
        Box::new(Meyer::default()),
        Box::new(NormalCycle::default()),
        Box::new(CubicFit::default()),
        Box::new(IntegralInvariant::default()),
        Box::new(NormalSections::default()),
    ]
}
