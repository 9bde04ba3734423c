//! The PCA normal of a neighbourhood of points (H. Hoppe, T. DeRose, T. Duchamp, J. McDonald,
//! W. Stuetzle, "Surface reconstruction from unorganized points", SIGGRAPH 1992, §3.2): the
//! eigenvector of the smallest eigenvalue of the neighbourhood's covariance. Used by the PCA
//! normals and as the jet normals' first frame.

use nalgebra::{Matrix3, SymmetricEigen};

use crate::geometry::{Point3, Vec3};

/// Relative size of the middle covariance eigenvalue below which a neighbourhood counts as
/// collinear (`l1 <= 1e-10 * l2`). Collinear points give `l1 = 0` exactly; in floating point
/// the computed `l1` is of the order of `k * eps * l2 ~ 1e-14 l2`, so 1e-10 separates them from
/// any genuinely two-dimensional neighbourhood with four orders of magnitude to spare.
pub const DEGENERATE_RATIO: f64 = 1e-10;

/// The PCA normal of a neighbourhood, `None` if degenerate. Coordinates are taken relative to
/// the first point, so the result does not lose digits to a large translation.
pub(crate) fn pca_normal(points: &[Point3], nbrs: &[u32]) -> Option<Vec3> {
    let origin = points[nbrs[0] as usize];
    let inv = 1.0 / nbrs.len() as f64;
    let mean = nbrs
        .iter()
        .fold(Vec3::zeros(), |s, &j| s + (points[j as usize] - origin))
        * inv;
    let mut c = Matrix3::zeros();
    for &j in nbrs {
        let d = points[j as usize] - origin - mean;
        c += d * d.transpose();
    }
    if !c.iter().all(|x| x.is_finite()) {
        return None;
    }
    let eig = SymmetricEigen::new(c);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let (l1, l2) = (eig.eigenvalues[order[1]], eig.eigenvalues[order[2]]);
    if l2 <= 0.0 || l1 <= DEGENERATE_RATIO * l2 {
        return None;
    }
    let n: Vec3 = eig.eigenvectors.column(order[0]).into_owned();
    let len = n.norm();
    (len > 0.0 && len.is_finite()).then(|| n / len)
}
