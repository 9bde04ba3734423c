//! The one-ring system of thesis ch. 4: the 5-unknown normal equations of eq. 4.5, the walk
//! over a vertex's usable ring faces with their mixed Voronoi areas, the edge weights of eq. 4.6,
//! and the small Cholesky solve they share. The one-ring estimator, the curvature-derivative fit
//! and the robust fit's initial estimate are all built from these pieces.

use crate::geometry::{Frame, MeshGeometry, Vec3};
use nalgebra::{SMatrix, SVector};

/// Relative pivot threshold below which a normal-equation system counts as singular: a pivot
/// `L_jj^2` of the Cholesky factor smaller than `PIVOT_TOL * M_jj` means that unknown `j` is (up to
/// rounding) a combination of the previous ones. `1e-10` leaves five orders of magnitude between
/// it and double-precision rounding of sums of O(10^2) terms, and is far below the smallest
/// legitimate ratio (`(h/R)^2`, the ratio of the `w` and `u` columns' scales, which is `1e-6` for
/// an edge length of a thousandth of the radius of curvature).
pub(crate) const PIVOT_TOL: f64 = 1e-10;

/// Solves the symmetric positive definite system `M x = b` by Cholesky, returning `None` if a
/// pivot falls below [`PIVOT_TOL`] relative to its diagonal entry (singular or nearly so) or the
/// solution is not finite.
pub(crate) fn solve_spd<const N: usize>(
    m: SMatrix<f64, N, N>,
    b: SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    let diag: [f64; N] = std::array::from_fn(|j| m[(j, j)]);
    if diag.iter().any(|d| !d.is_finite() || *d <= 0.0) {
        return None;
    }
    let chol = m.cholesky()?;
    let l = chol.l_dirty();
    for (j, d) in diag.iter().enumerate() {
        if l[(j, j)] * l[(j, j)] < PIVOT_TOL * d {
            return None;
        }
    }
    let x = chol.solve(&b);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Normal equations of the 5-unknown model of thesis eq. 4.5.
///
/// Unknowns `x = (a, b, c, d, e)` with `X = [[a, b, c], [b, d, e]]`; a sample with local edge
/// coordinates `(u, w, n)` written `(eu, ev, ew)` and tangential normal difference `(k, l)` gives
/// two rows, `[eu, ev, ew, 0, 0] . x = k` and `[0, eu, 0, ev, ew] . x = l`, each with the sample's
/// weight `W`. Only the tensor part `[[a, b], [b, d]]` is the shape operator; `c` and `e` are the
/// extra degrees of freedom of thesis §4.2 (derivatives along the normal).
#[derive(Clone, Copy, Debug, Default)]
pub struct TensorSystem {
    /// `sum W r r^T` over the rows.
    pub m: SMatrix<f64, 5, 5>,
    /// `sum W r y` over the rows.
    pub rhs: SVector<f64, 5>,
    /// Number of samples added.
    pub samples: usize,
}

impl TensorSystem {
    /// Adds one sample: edge `e = (eu, ev, ew)` in the local frame, tangential normal difference
    /// `dn = (k, l)`, weight `w`.
    #[inline]
    pub fn add(&mut self, e: [f64; 3], dn: [f64; 2], w: f64) {
        let [u, v, n] = e;
        let [k, l] = dn;
        let m = &mut self.m;
        // row 1 = (u, v, n, 0, 0), row 2 = (0, u, 0, v, n); upper triangle of r1 r1^T + r2 r2^T
        m[(0, 0)] += w * u * u;
        m[(0, 1)] += w * u * v;
        m[(0, 2)] += w * u * n;
        m[(1, 1)] += w * (v * v + u * u);
        m[(1, 2)] += w * v * n;
        m[(1, 3)] += w * u * v;
        m[(1, 4)] += w * u * n;
        m[(2, 2)] += w * n * n;
        m[(3, 3)] += w * v * v;
        m[(3, 4)] += w * v * n;
        m[(4, 4)] += w * n * n;
        self.rhs[0] += w * u * k;
        self.rhs[1] += w * (v * k + u * l);
        self.rhs[2] += w * n * k;
        self.rhs[3] += w * v * l;
        self.rhs[4] += w * n * l;
        self.samples += 1;
    }

    /// Solves for `(a, b, c, d, e)`. If the full system is singular (for example every edge lies
    /// in the tangent plane, so that `c` and `e` are undetermined, as on a plane), the 3-unknown
    /// tensor-only system `(a, b, d)` of Rusinkiewicz 2004 is solved instead and `reduced` is
    /// `true`. `None` if that is singular too.
    pub fn solve(&self) -> Option<(SVector<f64, 5>, bool)> {
        let mut m = self.m;
        for i in 0..5 {
            for j in 0..i {
                m[(i, j)] = m[(j, i)];
            }
        }
        if let Some(x) = solve_spd(m, self.rhs) {
            return Some((x, false));
        }
        // drop c (index 2) and e (index 4)
        let idx = [0usize, 1, 3];
        let r = SMatrix::<f64, 3, 3>::from_fn(|i, j| m[(idx[i], idx[j])]);
        let b = SVector::<f64, 3>::from_fn(|i, _| self.rhs[idx[i]]);
        let y = solve_spd(r, b)?;
        Some((SVector::<f64, 5>::from([y[0], y[1], 0.0, y[2], 0.0]), true))
    }
}

/// Visits the usable faces around `v` (distinct indices, positive area, positive corner area at
/// `v`) as `(j, l, va)`: the face's other two corners in counter-clockwise order after `v`, and
/// its mixed Voronoi area at `v`. The one-ring fit and the derivative fit both walk the ring so.
pub(crate) fn for_each_ring_face(
    geom: &MeshGeometry<'_>,
    v: usize,
    mut visit: impl FnMut(usize, usize, f64),
) {
    for &f in geom.topology.vertex_faces.row(v) {
        let f = f as usize;
        if !geom.face_ok(f) {
            continue;
        }
        let t = geom.mesh.triangles[f];
        let k = t.iter().position(|&x| x as usize == v).unwrap_or(0);
        let va = geom.corner_areas[f][k];
        if va.is_nan() || va <= 0.0 {
            continue;
        }
        visit(t[(k + 1) % 3] as usize, t[(k + 2) % 3] as usize, va);
    }
}

/// The edge vector `e = p_q - p_p` of a ring face's edge and its weight `va / |e|^2` (thesis
/// eq. 4.6, one face's share); `None` for a zero-length edge.
#[inline]
pub(crate) fn ring_edge(
    geom: &MeshGeometry<'_>,
    p: usize,
    q: usize,
    va: f64,
) -> Option<(Vec3, f64)> {
    let e = geom.mesh.positions[q] - geom.mesh.positions[p];
    let l2 = e.norm_squared();
    (l2 > 0.0).then(|| (e, va / l2))
}

/// Adds the one-ring samples of vertex `v` (see [`crate::curvature::one_ring::fit_vertex`]) to `sys`.
pub fn accumulate_one_ring(
    geom: &MeshGeometry<'_>,
    v: usize,
    frame: &Frame,
    sys: &mut TensorSystem,
) {
    let nor = &geom.vertex_normals;
    for_each_ring_face(geom, v, |j, l, va| {
        for (p, q) in [(v, j), (v, l), (j, l)] {
            let (nq, np) = (nor[q], nor[p]);
            if nq == Vec3::zeros() || np == Vec3::zeros() {
                continue;
            }
            let Some((e, w)) = ring_edge(geom, p, q, va) else {
                continue;
            };
            let dn = nq - np;
            let el = frame.local(&e);
            sys.add([el.x, el.y, el.z], [dn.dot(&frame.u), dn.dot(&frame.v)], w);
        }
    });
}
