//! Rusinkiewicz 2004: per-face second fundamental form, averaged at the vertices.

use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

use super::common::{field, gather, mesh_of, pos};
use crate::curvature::{CurvatureEstimator, Surface};
use crate::field::{
    rotate_tangents_onto, CurvatureDerivative, CurvatureField, PrincipalCurvatures, ShapeOperator,
    Status,
};
use crate::geometry::{Frame, MeshGeometry, Vec3};
use crate::Result;

/// S. Rusinkiewicz, "Estimating curvatures and their derivatives on triangle meshes", 3DPVT 2004.
///
/// **Per face** (§3). With the face's frame `(u, v)` (`u` along its first edge, `v = n_f x u`)
/// and its three edges `e_i` (opposite corner `i`: `e_0 = p2 - p1`, `e_1 = p0 - p2`,
/// `e_2 = p1 - p0`) with the differences `dn_i` of the vertex normals at their ends, the
/// symmetric `II = [[a, b], [b, c]]` solves in the least-squares sense the six equations
///
/// ```text
///   II (e_i . u, e_i . v)^T = (dn_i . u, dn_i . v)^T,   i = 0, 1, 2
/// ```
///
/// (3 unknowns, a 3x3 normal system solved by Cholesky in double precision).
///
/// **Per vertex**. Each face tensor is re-expressed in the vertex frame (the face frame is first
/// rotated about `n_f x n` onto the vertex normal `n`, [`ShapeOperator::reexpress`]) and the
/// vertex tensor is the average weighted by the mixed Voronoi area of the vertex's corner in the
/// face (Meyer et al. 2003). Its eigen-decomposition gives `k1 >= k2` and `d1`, `d2`.
///
/// **Derivatives** (§4, when [`Rusinkiewicz::derivatives`] is set). The vertex tensors are
/// re-expressed in each face's frame; the derivative tensor `C` (entries `C111, C112, C122, C222`)
/// solves in the least-squares sense, for each edge `e_i` with the difference `dII_i` of the
/// tensors at its ends,
///
/// ```text
///   dII_i = [[C111 eu + C112 ev, C112 eu + C122 ev], [C112 eu + C122 ev, C122 eu + C222 ev]]
/// ```
///
/// (four equations per edge, the off-diagonal counted twice as in the Frobenius norm; 4
/// unknowns). It is then rotated into each vertex frame, averaged with the same weights, and
/// written in the vertex's principal frame `(d1, d2)` ([`CurvatureDerivative`]).
///
/// **Conventions.** With `dn` the derivative of the normal field, `II(e) = dn(e)` in the
/// tangent plane, which is DESIGN.md §1's shape operator: a sphere with outward normals gives
/// `+1/R`. Values are ordered by value (`k1 >= k2`), not by magnitude as trimesh2 does.
/// trimesh2 2.13 also computes in single precision and its `ldltdc` special case for `N <= 3`
/// reads `A[2][0]`, `A[2][1]` before filling them, which biases the per-face fit (a regular
/// cylinder of radius `r` gives `1.857/r`); this implementation solves the system as the paper
/// states it (a regular cylinder gives `1/r` exactly, up to rounding).
///
/// Vertices without a normal get [`Status::NoNormal`]; vertices whose faces are all degenerate
/// (zero total weight) get [`Status::InsufficientNeighbours`].
///
/// ```
/// use curvest::curvature::baselines::Rusinkiewicz;
/// let r = Rusinkiewicz::default().with_derivatives(true);
/// assert!(r.derivatives);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rusinkiewicz {
    /// Also estimate the curvature derivative tensor (fills [`CurvatureField::derivatives`]).
    /// Default: false.
    pub derivatives: bool,
}

impl Rusinkiewicz {
    /// The default (no derivatives).
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets whether the curvature derivatives are estimated.
    pub fn with_derivatives(mut self, on: bool) -> Self {
        self.derivatives = on;
        self
    }
}

/// The frame of face `f`: `u` along `p1 - p0`, `n` the face normal, `v = n x u`.
fn face_frame(g: &MeshGeometry<'_>, f: usize) -> Option<Frame> {
    if !g.face_ok(f) {
        return None;
    }
    let n = g.face_normals[f];
    let [p0, p1, _] = g.mesh.corners(f);
    let u = (p1 - p0).normalize();
    let fr = Frame {
        u,
        v: n.cross(&u),
        n,
    };
    fr.u.iter().all(|x| x.is_finite()).then_some(fr)
}

/// The least-squares per-face tensor (paper §3).
fn face_tensor(g: &MeshGeometry<'_>, f: usize) -> Option<ShapeOperator> {
    let fr = face_frame(g, f)?;
    let t = g.mesh.triangles[f];
    let p = g.mesh.corners(f);
    let nrm = t.map(|i| g.vertex_normals[i as usize]);
    if nrm.iter().any(|n| *n == Vec3::zeros()) {
        return None;
    }
    let mut m = Matrix3::zeros();
    let mut r = Vector3::zeros();
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let e = p[j] - p[i];
        let dn = nrm[j] - nrm[i];
        let (eu, ev) = (e.dot(&fr.u), e.dot(&fr.v));
        let (nu, nv) = (dn.dot(&fr.u), dn.dot(&fr.v));
        // rows [eu, ev, 0] . (a, b, c) = nu and [0, eu, ev] . (a, b, c) = nv
        let rows = [
            (Vector3::new(eu, ev, 0.0), nu),
            (Vector3::new(0.0, eu, ev), nv),
        ];
        for (row, rhs) in rows {
            m += row * row.transpose();
            r += row * rhs;
        }
    }
    let x = m.cholesky()?.solve(&r);
    x.iter()
        .all(|v| v.is_finite())
        .then(|| ShapeOperator::new(fr, x[0], x[1], x[2]))
}

/// A symmetric 2x2x2 tensor by its four distinct entries `[C111, C112, C122, C222]` in a frame.
type Dcurv = [f64; 4];

/// `C[i][j][k]` from the four distinct entries (full symmetry).
fn full(c: &Dcurv) -> [[[f64; 2]; 2]; 2] {
    let mut t = [[[0.0; 2]; 2]; 2];
    for (i, ti) in t.iter_mut().enumerate() {
        for (j, tij) in ti.iter_mut().enumerate() {
            for (k, x) in tij.iter_mut().enumerate() {
                *x = c[i + j + k];
            }
        }
    }
    t
}

/// Re-expresses the derivative tensor `c` given in tangent basis `(ua, va)` (already rotated
/// into the target tangent plane) in the basis `(ub, vb)`: `C'_ijk = P_ia P_jb P_kc C_abc` with
/// `P = [[ub . ua, ub . va], [vb . ua, vb . va]]`.
fn reexpress_dcurv(c: &Dcurv, ua: &Vec3, va: &Vec3, ub: &Vec3, vb: &Vec3) -> Dcurv {
    let p = [[ub.dot(ua), ub.dot(va)], [vb.dot(ua), vb.dot(va)]];
    let t = full(c);
    let entry = |i: usize, j: usize, k: usize| {
        let mut s = 0.0;
        for (a, ta) in t.iter().enumerate() {
            for (b, tab) in ta.iter().enumerate() {
                for (cc, x) in tab.iter().enumerate() {
                    s += p[i][a] * p[j][b] * p[k][cc] * x;
                }
            }
        }
        s
    };
    [
        entry(0, 0, 0),
        entry(0, 0, 1),
        entry(0, 1, 1),
        entry(1, 1, 1),
    ]
}

/// The per-face derivative fit (paper §4) from the vertex tensors `s` (in vertex frames).
fn face_dcurv(
    g: &MeshGeometry<'_>,
    f: usize,
    s: &[Option<ShapeOperator>],
) -> Option<(Frame, Dcurv)> {
    let fr = face_frame(g, f)?;
    let t = g.mesh.triangles[f];
    let p = g.mesh.corners(f);
    let mut local = [(0.0, 0.0, 0.0); 3];
    for k in 0..3 {
        let sv = s[t[k] as usize]?;
        let q = sv.reexpress(&fr);
        local[k] = (q.a, q.b, q.d);
    }
    let mut m = Matrix4::zeros();
    let mut r = Vector4::zeros();
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let e = p[j] - p[i];
        let (eu, ev) = (e.dot(&fr.u), e.dot(&fr.v));
        let d = (
            local[j].0 - local[i].0,
            local[j].1 - local[i].1,
            local[j].2 - local[i].2,
        );
        let rows = [
            (Vector4::new(eu, ev, 0.0, 0.0), d.0),
            (Vector4::new(0.0, eu, ev, 0.0), d.1),
            (Vector4::new(0.0, eu, ev, 0.0), d.1),
            (Vector4::new(0.0, 0.0, eu, ev), d.2),
        ];
        for (row, rhs) in rows {
            m += row * row.transpose();
            r += row * rhs;
        }
    }
    let x = m.cholesky()?.solve(&r);
    x.iter()
        .all(|v| v.is_finite())
        .then(|| (fr, [x[0], x[1], x[2], x[3]]))
}

impl CurvatureEstimator for Rusinkiewicz {
    fn name(&self) -> &str {
        "rusinkiewicz"
    }

    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        let g = mesh_of(&surface, self.name())?;
        let nf = g.mesh.face_count();
        let faces: Vec<Option<ShapeOperator>> = gather(nf, || (), |_, f| face_tensor(g, f));
        let tensors: Vec<std::result::Result<ShapeOperator, Status>> = gather(
            g.vertex_count(),
            || (),
            |_, v| {
                let fr = g.frame(v).ok_or(Status::NoNormal)?;
                let (mut a, mut b, mut d, mut w) = (0.0, 0.0, 0.0, 0.0);
                for &f in g.topology.vertex_faces.row(v) {
                    let f = f as usize;
                    let Some(sf) = faces[f] else { continue };
                    let k = corner_of(g, f, v);
                    let wt = g.corner_areas[f][k];
                    if !pos(wt) {
                        continue;
                    }
                    let q = sf.reexpress(&fr);
                    a += wt * q.a;
                    b += wt * q.b;
                    d += wt * q.d;
                    w += wt;
                }
                if !pos(w) {
                    return Err(Status::InsufficientNeighbours);
                }
                Ok(ShapeOperator::new(fr, a / w, b / w, d / w))
            },
        );
        let principal: Vec<std::result::Result<PrincipalCurvatures, Status>> =
            tensors.iter().map(|t| t.map(|s| s.principal())).collect();
        let mut out = field(principal);
        if self.derivatives {
            let s: Vec<Option<ShapeOperator>> = tensors
                .iter()
                .zip(&out.values)
                .map(|(t, v)| v.and(t.ok()))
                .collect();
            let fd: Vec<Option<(Frame, Dcurv)>> = gather(nf, || (), |_, f| face_dcurv(g, f, &s));
            let derivs = gather(
                g.vertex_count(),
                || (),
                |_, v| {
                    let p = out.values[v]?;
                    let n = g.vertex_normals[v];
                    let mut acc = [0.0; 4];
                    let mut w = 0.0;
                    for &f in g.topology.vertex_faces.row(v) {
                        let f = f as usize;
                        let Some((fr, c)) = fd[f] else { continue };
                        let wt = g.corner_areas[f][corner_of(g, f, v)];
                        if !pos(wt) {
                            continue;
                        }
                        let (ur, vr) = rotate_tangents_onto(&fr, &n);
                        let q = reexpress_dcurv(&c, &ur, &vr, &p.d1, &p.d2);
                        for (a, x) in acc.iter_mut().zip(q) {
                            *a += wt * x;
                        }
                        w += wt;
                    }
                    if !pos(w) {
                        return None;
                    }
                    let c = acc.map(|x| x / w);
                    c.iter()
                        .all(|x| x.is_finite())
                        .then_some(CurvatureDerivative { c })
                },
            );
            out.derivatives = Some(derivs);
        }
        Ok(out)
    }
}

/// The corner of face `f` at vertex `v`.
#[inline]
pub(crate) fn corner_of(g: &MeshGeometry<'_>, f: usize, v: usize) -> usize {
    let t = g.mesh.triangles[f];
    (0..3).find(|&k| t[k] as usize == v).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{NormalWeighting, Point3, TriMesh};

    /// A regular cylinder band of radius `r`: `n` vertices around, `m` rows of height `h`.
    fn cylinder(r: f64, n: usize, m: usize, h: f64) -> (TriMesh, Vec<Vec3>) {
        let mut p = Vec::new();
        let mut nrm = Vec::new();
        for j in 0..m {
            for i in 0..n {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                p.push(Point3::new(r * a.cos(), r * a.sin(), h * j as f64));
                nrm.push(Vec3::new(a.cos(), a.sin(), 0.0));
            }
        }
        let id = |i: usize, j: usize| (j * n + i % n) as u32;
        let mut t = Vec::new();
        for j in 0..m - 1 {
            for i in 0..n {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (TriMesh::new(p, t).unwrap(), nrm)
    }

    #[test]
    fn face_fit_on_regular_cylinder_is_exact() {
        // On a regular cylinder with radial normals, every face's edges e and normal
        // differences dn satisfy dn = (1/r) P e exactly, with P the projection onto the
        // horizontal plane; the face plane contains the horizontal chord and the axis, so the
        // least-squares system is consistent and its solution is exact: 1/r along the chord, 0
        // along the axis. Rotating to the vertex frame is about the axis and keeps this.
        for &(r, n) in &[(1.0, 12usize), (2.5, 7), (0.3, 40)] {
            let (m, nrm) = cylinder(r, n, 5, 0.4 * r);
            let g = MeshGeometry::with_normals(&m, nrm).unwrap();
            let out = Rusinkiewicz::default().estimate(Surface::Mesh(&g)).unwrap();
            for p in out.values.iter().flatten() {
                assert!(
                    (p.k1 - 1.0 / r).abs() < 1e-12 / r,
                    "{} vs {}",
                    p.k1,
                    1.0 / r
                );
                assert!(p.k2.abs() < 1e-12 / r);
                assert!(p.d2.z.abs() > 1.0 - 1e-12);
            }
        }
        let _ = NormalWeighting::Area;
    }

    #[test]
    fn derivatives_vanish_on_cylinder() {
        let (m, nrm) = cylinder(1.0, 16, 6, 0.3);
        let g = MeshGeometry::with_normals(&m, nrm).unwrap();
        let out = Rusinkiewicz::default()
            .with_derivatives(true)
            .estimate(Surface::Mesh(&g))
            .unwrap();
        for d in out.derivatives.unwrap().iter().flatten() {
            assert!(d.c.iter().all(|x| x.abs() < 1e-10), "{:?}", d.c);
        }
    }

    #[test]
    fn dcurv_reexpression_rotates_a_cubic_form() {
        // C(t, t, t) for a unit tangent t is a cubic form: rotating the basis by an angle
        // must keep C(t, t, t) for the same world vector.
        let c = [0.3, -0.7, 1.1, 0.25];
        let (ua, va) = (Vec3::x(), Vec3::y());
        let th: f64 = 0.4;
        let ub = Vec3::new(th.cos(), th.sin(), 0.0);
        let vb = Vec3::new(-th.sin(), th.cos(), 0.0);
        let q = reexpress_dcurv(&c, &ua, &va, &ub, &vb);
        let cubic = |c: &Dcurv, x: f64, y: f64| {
            c[0] * x * x * x + 3.0 * c[1] * x * x * y + 3.0 * c[2] * x * y * y + c[3] * y * y * y
        };
        let w = Vec3::new(0.6, 0.8, 0.0);
        let a = cubic(&c, w.dot(&ua), w.dot(&va));
        let b = cubic(&q, w.dot(&ub), w.dot(&vb));
        assert!((a - b).abs() < 1e-14);
    }
}
