//! Pottmann et al. 2007/2009: principal curvatures from the PCA of the surface patch in a ball.

use nalgebra::Matrix2;

use super::common::{field, gather, mesh_of, pos, Radius};
use super::patch::{ball_patch, PatchScratch};
use crate::curvature::{CurvatureEstimator, Surface};
use crate::field::{CurvatureField, PrincipalCurvatures, Status};
use crate::Result;

/// Integral invariants of the surface patch: H. Pottmann, J. Wallner, Y.-L. Yang, Y.-K. Lai,
/// S.-M. Hu, "Principal curvatures from the integral invariant viewpoint", CAGD 24, 2007; H.
/// Pottmann, J. Wallner, Q.-X. Huang, Y.-L. Yang, "Integral invariants for robust geometry
/// processing", CAGD 26, 2009 (thesis §3.1.5).
///
/// **The patch.** `P = S ∩ B_r(p)`: the faces connected to the vertex `p` that meet the ball of
/// radius `r`, each clipped to the ball (crossing faces are subdivided and clipped with exact
/// crossing points). Its area moments about `p` give the area `A`, the centroid offset
/// `c - p`, and the covariance `J = int (x - c)(x - c)^T dA` (a patch PCA).
///
/// **The formulas.** For a smooth surface with principal curvatures `k1`, `k2` at `p` and
/// normal `n`, the second-order expansion in `r` of these integrals (the patch-covariance
/// analysis of Pottmann et al. 2007; derived again here and checked exactly on a spherical
/// cap, where every relation below holds with no remainder) is, in the principal frame
/// `(e1, e2, n)`:
///
/// ```text
///   (c - p) . n = -(r^2 / 8) (k1 + k2)                          + O(r^4)
///   J_nn        =  (pi r^6 / 48) (3 H^2 - 2 K)                  + O(r^7)
///   J_11        =  pi r^4 / 4 + (pi r^6 / 192) (k2^2 - 6 k1 k2 - 3 k1^2) + O(r^7)
///   J_22        =  pi r^4 / 4 + (pi r^6 / 192) (k1^2 - 6 k1 k2 - 3 k2^2) + O(r^7)
/// ```
///
/// (`H = (k1 + k2) / 2`, `K = k1 k2`, signs as DESIGN.md §1: the patch lies on the side
/// opposite the normal where the surface bends away from it). The covariance alone fixes the
/// curvatures only up to a common sign; the centroid gives the sign and `H`. Hence
///
/// ```text
///   H     = -4 ((c - p) . n) / r^2
///   delta = sqrt(max((48 J_nn / (pi r^6) - H^2) / 2, 0))      (delta = (k1 - k2) / 2)
///   k1,2  = H +- delta
/// ```
///
/// using `3 H^2 - 2 K = H^2 + 2 delta^2`. Directions: `J_11 - J_22 = -(pi r^6 / 48)(k1^2 - k2^2)`,
/// so the tangential eigenvector of `J` with the larger eigenvalue is the direction of the
/// principal curvature of smaller magnitude; `d1` is the eigenvector of the smaller
/// tangential eigenvalue where `H >= 0` (then `|k1| >= |k2|`) and of the larger where `H < 0`.
/// `J` is restricted to the tangent plane of the vertex normal (the normals shared by every
/// method; the paper takes the eigenvector of the smallest eigenvalue).
///
/// **Radius.** The paper leaves it to the user and the thesis searched it by hand; the default
/// is 3 mean edge lengths ([`Radius::MeanEdge`]), which scales with the mesh. The remainder
/// terms are relative errors `O((k r)^2)` and the polyhedral patch adds `O((h / r)^2)` (`h`
/// the edge length), so larger radii trade the second for the first. A ball that reaches the
/// mesh boundary sees a truncated patch and gives a biased estimate.
///
/// ```
/// use curvest::curvature::baselines::{IntegralInvariant, Radius};
/// let ii = IntegralInvariant::default().with_radius(Radius::Absolute(0.1)).unwrap();
/// assert_eq!(ii.radius, Radius::Absolute(0.1));
/// assert!(IntegralInvariant::default().with_radius(Radius::MeanEdge(-1.0)).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegralInvariant {
    /// Ball radius; default `Radius::MeanEdge(3.0)`.
    pub radius: Radius,
}

impl Default for IntegralInvariant {
    fn default() -> Self {
        Self {
            radius: Radius::MeanEdge(3.0),
        }
    }
}

impl IntegralInvariant {
    /// The default (3 mean edge lengths).
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the ball radius.
    pub fn with_radius(mut self, radius: Radius) -> Result<Self> {
        radius.validate("radius")?;
        self.radius = radius;
        Ok(self)
    }
}

impl CurvatureEstimator for IntegralInvariant {
    fn name(&self) -> &str {
        "integral-invariant"
    }

    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        let g = mesh_of(&surface, self.name())?;
        self.radius.validate("radius")?;
        let r = self.radius.resolve(g);
        let nf = g.mesh.face_count();
        let pi = std::f64::consts::PI;
        let res = gather(
            g.vertex_count(),
            || PatchScratch::new(nf),
            |s, v| {
                let fr = g.frame(v).ok_or(Status::NoNormal)?;
                if !(r > 0.0 && r.is_finite()) {
                    return Err(Status::InsufficientNeighbours);
                }
                let m = ball_patch(g, v, r, s);
                if !pos(m.m0) {
                    return Err(Status::InsufficientNeighbours);
                }
                let c = m.m1 / m.m0;
                let j = m.m2 - c * c.transpose() * m.m0;
                let n = fr.n;
                let h = -4.0 * c.dot(&n) / (r * r);
                let jnn = n.dot(&(j * n));
                let delta = ((48.0 * jnn / (pi * r.powi(6)) - h * h) / 2.0)
                    .max(0.0)
                    .sqrt();
                let (ju, jv) = (j * fr.u, j * fr.v);
                let t = Matrix2::new(fr.u.dot(&ju), fr.u.dot(&jv), fr.v.dot(&ju), fr.v.dot(&jv));
                let eig = nalgebra::SymmetricEigen::new(t);
                let (imax, imin) = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
                    (0, 1)
                } else {
                    (1, 0)
                };
                let pick = if h >= 0.0 { imin } else { imax };
                let e = eig.eigenvectors.column(pick);
                let d1 = fr.tangent(e[0], e[1]);
                Ok(PrincipalCurvatures::from_values(
                    h + delta,
                    h - delta,
                    d1,
                    n,
                ))
            },
        );
        Ok(field(res))
    }
}
