//! Meyer, Desbrun, Schröder, Barr 2003: discrete mean and Gaussian curvature over mixed areas.

use nalgebra::{Matrix2, Vector2};

use super::common::{field, gather, mesh_of, pos};
use crate::curvature::{CurvatureEstimator, Surface};
use crate::field::{CurvatureField, PrincipalCurvatures, ShapeOperator, Status};
use crate::geometry::{MeshGeometry, Vec3};
use crate::Result;

/// M. Meyer, M. Desbrun, P. Schröder, A. H. Barr, "Discrete differential-geometry operators for
/// triangulated 2-manifolds", VisMath 2003.
///
/// At vertex `i` with mixed Voronoi area `A` (the sum of its corner areas, their Fig. 4):
///
/// * mean-curvature normal (the cotangent formula): `K = (1 / (2A)) sum_j (cot a_ij + cot b_ij) (x_i - x_j)`,
///   over the one-ring neighbours `j`, with `a_ij`, `b_ij` the angles opposite the edge `ij`;
///   `|H| = |K| / 2`, and the sign of `H` is that of `K . n` (for a sphere with outward
///   normals `K` points outward, so `H = +1/R`, DESIGN.md §1);
/// * Gaussian curvature by the angle defect: `K_G = (2 pi - sum_f theta_f) / A`
///   with `theta_f` the angle of face `f` at `i`; on a boundary vertex `pi` replaces `2 pi`
///   (the paper covers interior vertices only; both formulas are biased on the boundary);
/// * `k1,2 = H +- sqrt(max(H^2 - K_G, 0))` (with the clamp for `H^2 < K_G`);
/// * principal directions (their §5): with the edge normal curvatures
///   `kn_j = 2 (x_i - x_j) . n / |x_i - x_j|^2` and `d_j` the unit projection of `x_j - x_i` on
///   the tangent plane at angle `phi_j` in the vertex frame, the symmetric
///   `B = [[H + q, b], [b, H - q]]` (trace fixed at `2H`, as in the paper) minimises
///   `sum_j w_j (d_j^T B d_j - kn_j)^2 = sum_j w_j (H + q cos 2phi_j + b sin 2phi_j - kn_j)^2`
///   with `w_j = (cot a_ij + cot b_ij) |x_i - x_j|^2` (the mean-curvature weights, clamped at
///   zero where an obtuse pair makes them negative); `d1` is the eigenvector of `B`'s larger
///   eigenvalue and `d2 = n x d1`.
///
/// The direction fit is solved in the minimum-norm least-squares sense (pseudo-inverse), so that
/// a rank-deficient system still gives the directions its edges determine: on a grid of right
/// triangles the diagonals' weights vanish (their opposite angles are right) and the remaining
/// edges sample only two orthogonal directions, which then are the principal directions. Where
/// no edge has a positive weight, `d1` is the frame's first tangent and the status is
/// [`Status::Fallback`]. A vertex without normal, faces
/// or area has no estimate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Meyer {}

impl Meyer {
    /// The method (it has no parameters).
    pub fn new() -> Self {
        Self {}
    }
}

/// Cotangent of the angle at `o` in the triangle `(o, a, b)`.
#[inline]
fn cot(o: &Vec3, a: &Vec3, b: &Vec3) -> f64 {
    let (e1, e2) = (a - o, b - o);
    e1.dot(&e2) / e1.cross(&e2).norm()
}

/// The minimum-norm least-squares solution of the 2x2 symmetric positive semi-definite system
/// `m x = r` (the pseudo-inverse: eigenvalues below `1e-12` of the largest are dropped); `None`
/// if `m` vanishes.
fn min_norm_solve(m: &Matrix2<f64>, r: &Vector2<f64>) -> Option<Vector2<f64>> {
    if !(m.iter().all(|x| x.is_finite()) && r.iter().all(|x| x.is_finite())) {
        return None;
    }
    let eig = nalgebra::SymmetricEigen::new(*m);
    let top = eig.eigenvalues.iter().fold(0.0f64, |a, &l| a.max(l));
    if !pos(top) {
        return None;
    }
    let mut x = Vector2::zeros();
    for k in 0..2 {
        let l = eig.eigenvalues[k];
        if l > 1e-12 * top {
            let e = eig.eigenvectors.column(k);
            x += e * (e.dot(r) / l);
        }
    }
    Some(x)
}

/// Per-vertex result with its status.
type Estimate = std::result::Result<(PrincipalCurvatures, bool), Status>;

fn vertex(g: &MeshGeometry<'_>, v: usize, nbr: &mut Vec<(Vec3, f64)>) -> Estimate {
    let fr = g.frame(v).ok_or(Status::NoNormal)?;
    let n = fr.n;
    let pi = g.mesh.positions[v].coords;
    let mut kvec = Vec3::zeros();
    let mut area = 0.0;
    let mut angles = 0.0;
    // (x_j - x_i, weight) per (face, neighbour) wedge side; interior edges appear twice, each
    // time with the cotangent of the angle opposite in that face
    nbr.clear();
    for &f in g.topology.vertex_faces.row(v) {
        let f = f as usize;
        if !g.face_ok(f) {
            continue;
        }
        let t = g.mesh.triangles[f];
        let k = (0..3).find(|&k| t[k] as usize == v).unwrap_or(0);
        let pj = g.mesh.positions[t[(k + 1) % 3] as usize].coords;
        let pk = g.mesh.positions[t[(k + 2) % 3] as usize].coords;
        let cot_j = cot(&pj, &pk, &pi); // angle at j, opposite the edge (i, k)
        let cot_k = cot(&pk, &pi, &pj); // angle at k, opposite the edge (i, j)
        if !(cot_j.is_finite() && cot_k.is_finite()) {
            continue;
        }
        kvec += (pi - pj) * cot_k + (pi - pk) * cot_j;
        nbr.push((pj - pi, cot_k));
        nbr.push((pk - pi, cot_j));
        let (e1, e2) = (pj - pi, pk - pi);
        angles += e1.cross(&e2).norm().atan2(e1.dot(&e2));
        area += g.corner_areas[f][k];
    }
    if nbr.is_empty() || !pos(area) {
        return Err(Status::InsufficientNeighbours);
    }
    kvec /= 2.0 * area;
    let full = if g.topology.boundary_vertex[v] {
        std::f64::consts::PI
    } else {
        std::f64::consts::TAU
    };
    let kg = (full - angles) / area;
    let h = (0.5 * kvec.norm()).copysign(if kvec.dot(&n) < 0.0 { -1.0 } else { 1.0 });
    let delta = (h * h - kg).max(0.0).sqrt();

    // direction fit: two unknowns (q, b) with the trace fixed at 2H
    let mut m = Matrix2::zeros();
    let mut r = Vector2::zeros();
    for &(e, w) in nbr.iter() {
        let l2 = e.norm_squared();
        let (x, y) = (e.dot(&fr.u), e.dot(&fr.v));
        let t2 = x * x + y * y;
        if !(l2 > 0.0 && t2 > 0.0) {
            continue;
        }
        let kn = -2.0 * e.dot(&n) / l2;
        let (c2, s2) = ((x * x - y * y) / t2, 2.0 * x * y / t2);
        let w = (w * l2).max(0.0);
        let row = Vector2::new(c2, s2);
        m += row * row.transpose() * w;
        r += row * (w * (kn - h));
    }
    let (d1, ok) = match min_norm_solve(&m, &r) {
        Some(x) => (
            ShapeOperator::new(fr, h + x[0], x[1], h - x[0])
                .principal()
                .d1,
            true,
        ),
        None => (fr.u, false),
    };
    Ok((
        PrincipalCurvatures {
            k1: h + delta,
            k2: h - delta,
            d1,
            d2: n.cross(&d1),
        },
        ok,
    ))
}

impl CurvatureEstimator for Meyer {
    fn name(&self) -> &str {
        "meyer"
    }

    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        let g = mesh_of(&surface, self.name())?;
        let res: Vec<Estimate> = gather(g.vertex_count(), Vec::new, |s, v| vertex(g, v, s));
        let mut out = field(res.iter().map(|r| r.map(|x| x.0)).collect());
        for (st, r) in out.status.iter_mut().zip(&res) {
            if *st == Status::Ok && matches!(r, Ok((_, false))) {
                *st = Status::Fallback;
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Point3, TriMesh};

    /// A regular hexagonal fan lifted onto a sphere of radius `r` (apex on top).
    fn cap(r: f64, ring: f64) -> TriMesh {
        let mut p = vec![Point3::new(0.0, 0.0, r)];
        let th = ring / r;
        for k in 0..6 {
            let a = k as f64 * std::f64::consts::PI / 3.0;
            p.push(Point3::new(
                r * th.sin() * a.cos(),
                r * th.sin() * a.sin(),
                r * th.cos(),
            ));
        }
        let t = (0..6u32).map(|k| [0, 1 + k, 1 + (k + 1) % 6]).collect();
        TriMesh::new(p, t).unwrap()
    }

    #[test]
    fn regular_fan_on_sphere_gives_umbilic_with_sign() {
        // For a symmetric fan the cotangent normal is exactly radial; its length converges to
        // 2/R with error O(h^2). h/R = 0.05 gives a relative error well below 1e-2.
        let r = 2.0;
        let m = cap(r, 0.1);
        let g = MeshGeometry::new(&m, crate::geometry::NormalWeighting::Area);
        let out = Meyer::default().estimate(Surface::Mesh(&g)).unwrap();
        let p = out.values[0].unwrap();
        assert!((p.mean() - 1.0 / r).abs() < 1e-2 / r, "{}", p.mean());
        let mf = m.flipped();
        let gf = MeshGeometry::new(&mf, crate::geometry::NormalWeighting::Area);
        let q = Meyer::default()
            .estimate(Surface::Mesh(&gf))
            .unwrap()
            .values[0]
            .unwrap();
        assert!((q.mean() + p.mean()).abs() < 1e-12);
    }
}
