//! The one-ring least-squares fit of the shape operator (thesis ch. 4).

use super::{CurvatureEstimator, Surface};
use crate::field::{CurvatureField, PrincipalCurvatures, ShapeOperator, Status};
use crate::geometry::{Frame, MeshGeometry, Vec3};
use crate::{Error, Result};
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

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

/// Failure or degraded outcome of a per-vertex fit.
pub(crate) type VertexFit = std::result::Result<(ShapeOperator, Status), Status>;

/// The one-ring fit at vertex `v` (thesis §4.2-4.3).
///
/// Samples: every edge of every non-degenerate face incident to `v` — the two edges touching `v`
/// and the opposite edge — with `e = p_b - p_a` and `dn = n_b - n_a` written in the frame of `v`
/// (`(u, v, n)`, `n` the vertex normal). Weight of an edge: `W_i = (sum over the faces of the ring
/// sharing edge i of the mixed Voronoi area of that face with respect to v) / l_i^2` (eq. 4.6; an
/// edge touching `v` is shared by two faces inside the ring, an opposite edge or a boundary edge
/// by one). Since two faces sharing an edge give the same sample, the sum of weights is obtained by
/// adding the edge once per face with that face's area. (The thesis's pseudocode divides the
/// *average* of the areas; eq. 4.6 and this code use the sum. The two differ by a factor 2 on
/// interior edges only, which changes the relative weight of opposite and incident edges.)
///
/// Returns the tensor `[[a, b], [b, d]]` in the vertex frame, with `Status::Fallback` when the
/// reduced tensor-only system had to be used.
pub fn fit_vertex(
    geom: &MeshGeometry<'_>,
    v: usize,
) -> std::result::Result<(ShapeOperator, Status), Status> {
    let frame = geom.frame(v).ok_or(Status::NoNormal)?;
    let mut sys = TensorSystem::default();
    accumulate_one_ring(geom, v, &frame, &mut sys);
    solve_system(&sys, frame)
}

/// Solves a [`TensorSystem`] into a shape operator in `frame` (see [`TensorSystem::solve`]).
pub(crate) fn solve_system(sys: &TensorSystem, frame: Frame) -> VertexFit {
    if sys.samples < 3 {
        return Err(Status::InsufficientNeighbours);
    }
    let (x, reduced) = sys.solve().ok_or(Status::InsufficientNeighbours)?;
    let s = ShapeOperator::new(frame, x[0], x[1], x[3]);
    Ok((
        s,
        if reduced {
            Status::Fallback
        } else {
            Status::Ok
        },
    ))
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

/// Adds the one-ring samples of vertex `v` (see [`fit_vertex`]) to `sys`.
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

/// The one-ring estimator of thesis ch. 4: per-vertex 5x5 weighted least squares over the edges of
/// the one-ring (see [`fit_vertex`]), principal values and directions from `[[a, b], [b, d]]`.
///
/// Boundary vertices use their one-sided ring. Vertices whose system is singular get
/// `Status::InsufficientNeighbours` (no estimate); where only the tensor part is determined the
/// 3-unknown fit is used and the status is `Fallback`. With `derivatives`, the curvature-derivative
/// tensor of thesis §4.4 is fitted from the resulting shape operators
/// ([`super::derivative::fit_derivatives`]).
///
/// ```
/// use curvest::curvature::{CurvatureEstimator, OneRing, Surface};
/// use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, TriMesh};
/// // an octahedron inscribed in the unit sphere, with exact (radial) normals
/// let p = [[1., 0., 0.], [-1., 0., 0.], [0., 1., 0.], [0., -1., 0.], [0., 0., 1.], [0., 0., -1.]];
/// let positions: Vec<Point3> = p.iter().map(|c| Point3::new(c[0], c[1], c[2])).collect();
/// let faces = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
/// let mesh = TriMesh::new(positions, faces).unwrap();
/// let geom = MeshGeometry::new(&mesh, NormalWeighting::Max);
/// let field = OneRing::default().estimate(Surface::Mesh(&geom)).unwrap();
/// let k = field.values[0].unwrap();
/// // normals of an inscribed polyhedron vary exactly as on the sphere: n_j - n_i = p_j - p_i
/// assert!((k.k1 - 1.0).abs() < 1e-12 && (k.k2 - 1.0).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OneRing {
    /// Also fit the curvature-derivative tensor (thesis §4.4).
    pub derivatives: bool,
}

impl OneRing {
    /// Sets [`OneRing::derivatives`].
    pub fn with_derivatives(mut self, on: bool) -> Self {
        self.derivatives = on;
        self
    }

    /// The per-vertex shape operators (with status), in parallel.
    pub fn shape_operators(&self, geom: &MeshGeometry<'_>) -> Vec<VertexFit> {
        (0..geom.vertex_count())
            .into_par_iter()
            .with_min_len(256)
            .map(|v| fit_vertex(geom, v))
            .collect()
    }
}

/// Turns per-vertex shape-operator fits into a [`CurvatureField`] (principal decomposition,
/// statuses, non-finite values caught).
pub(crate) fn field_from_fits(fits: &[VertexFit]) -> CurvatureField {
    let mut field = CurvatureField::from_results(
        fits.iter()
            .map(|r| r.map(|(s, _)| s.principal()))
            .collect::<Vec<std::result::Result<PrincipalCurvatures, Status>>>(),
    );
    for (st, fit) in field.status.iter_mut().zip(fits) {
        if let (Status::Ok, Ok((_, s))) = (*st, fit) {
            *st = *s;
        }
    }
    field
}

impl CurvatureEstimator for OneRing {
    fn name(&self) -> &str {
        "one-ring"
    }

    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        let Surface::Mesh(geom) = surface else {
            return Err(Error::Unsupported(
                "the one-ring fit needs a mesh; use m-estimation for point clouds".into(),
            ));
        };
        let fits = self.shape_operators(geom);
        let mut field = field_from_fits(&fits);
        if self.derivatives {
            let ops: Vec<Option<ShapeOperator>> = field
                .values
                .iter()
                .zip(&fits)
                .map(|(v, f)| v.and(f.as_ref().ok().map(|(s, _)| *s)))
                .collect();
            field.derivatives = Some(super::derivative::fit_derivatives(geom, &ops));
        }
        Ok(field)
    }
}
