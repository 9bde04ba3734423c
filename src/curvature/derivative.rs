//! The curvature-derivative tensor by a one-ring least-squares fit (thesis §4.4).

use crate::field::{CurvatureDerivative, ShapeOperator};
use crate::fit::ring::{for_each_ring_face, ring_edge, solve_spd};
use crate::geometry::{Frame, MeshGeometry};
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

/// Normal equations of the 7-unknown model of thesis §4.4.
///
/// The derivative of the second fundamental form is the symmetric trilinear form `C` with four
/// distinct entries `C_uuu = a`, `C_uuv = b`, `C_uvv = c`, `C_vvv = d` in the frame `(u, v)`. As in
/// the curvature fit, derivatives along the normal are extra unknowns `e, f, h`. An edge with local
/// coordinates `(eu, ev, ew)` and difference `(dA, dB, dD)` of the end points' shape operators
/// (both re-expressed in the centre's frame) gives three rows:
/// * `a eu + b ev + e ew = dA` (the `uu` entry),
/// * `b eu + c ev + f ew = dB` (the `uv` entry, counted twice since `II` has two `uv` entries),
/// * `c eu + d ev + h ew = dD` (the `vv` entry).
///
/// Unknown order: `x = (a, b, c, d, e, f, h)`.
#[derive(Clone, Copy, Debug, Default)]
pub struct DerivativeSystem {
    m: SMatrix<f64, 7, 7>,
    rhs: SVector<f64, 7>,
    samples: usize,
}

impl DerivativeSystem {
    #[inline]
    fn row(&mut self, cols: [(usize, f64); 3], y: f64, w: f64) {
        for &(i, vi) in &cols {
            self.rhs[i] += w * vi * y;
            for &(j, vj) in &cols {
                self.m[(i, j)] += w * vi * vj;
            }
        }
    }

    /// Adds an edge sample with weight `w` (see the type's documentation).
    #[inline]
    pub fn add(&mut self, e: [f64; 3], d_ii: [f64; 3], w: f64) {
        let [u, v, n] = e;
        self.row([(0, u), (1, v), (4, n)], d_ii[0], w);
        self.row([(1, u), (2, v), (5, n)], d_ii[1], 2.0 * w);
        self.row([(2, u), (3, v), (6, n)], d_ii[2], w);
        self.samples += 1;
    }

    /// Solves for `(a, b, c, d)`; falls back to the tangential 4-unknown system when the normal
    /// components are undetermined (all edges in the tangent plane). `None` if singular.
    pub fn solve(&self) -> Option<[f64; 4]> {
        if self.samples < 2 {
            return None;
        }
        if let Some(x) = solve_spd(self.m, self.rhs) {
            return Some([x[0], x[1], x[2], x[3]]);
        }
        let r = SMatrix::<f64, 4, 4>::from_fn(|i, j| self.m[(i, j)]);
        let b = SVector::<f64, 4>::from_fn(|i, _| self.rhs[i]);
        solve_spd(r, b).map(|y| [y[0], y[1], y[2], y[3]])
    }
}

/// Evaluates the symmetric trilinear form with entries `c = [C111, C112, C122, C222]` (in some
/// orthonormal tangent basis) on three vectors given by their coordinates in that basis.
pub fn trilinear(c: &[f64; 4], x: [f64; 2], y: [f64; 2], z: [f64; 2]) -> f64 {
    c[0] * x[0] * y[0] * z[0]
        + c[1] * (x[0] * y[0] * z[1] + x[0] * y[1] * z[0] + x[1] * y[0] * z[0])
        + c[2] * (x[0] * y[1] * z[1] + x[1] * y[0] * z[1] + x[1] * y[1] * z[0])
        + c[3] * x[1] * y[1] * z[1]
}

/// Re-expresses `C` given in the basis `(u, v)` of `frame` in the principal basis `(d1, d2)` of the
/// shape operator `s` (written in the same frame): `C'_ijk = C(d_i, d_j, d_k)`.
pub fn to_principal_frame(c_uv: &[f64; 4], s: &ShapeOperator) -> CurvatureDerivative {
    let p = s.principal();
    let d1 = [p.d1.dot(&s.frame.u), p.d1.dot(&s.frame.v)];
    let d2 = [p.d2.dot(&s.frame.u), p.d2.dot(&s.frame.v)];
    CurvatureDerivative {
        c: [
            trilinear(c_uv, d1, d1, d1),
            trilinear(c_uv, d1, d1, d2),
            trilinear(c_uv, d1, d2, d2),
            trilinear(c_uv, d2, d2, d2),
        ],
    }
}

/// Fits the curvature-derivative tensor at every vertex from per-vertex shape operators
/// (thesis §4.4), returning it in each vertex's principal frame.
///
/// Samples are the one-ring edges of [`super::one_ring::fit_vertex`] with the same weights
/// (mixed Voronoi area over squared length); for an edge `(p, q)` the difference `II_q - II_p` of
/// the two shape operators, both re-expressed in the centre's frame
/// ([`ShapeOperator::reexpress`]), is regressed on the edge vector. Works on the output of any
/// estimator. A vertex without a shape operator, or whose system is singular, gets `None`; edges
/// touching a vertex without a shape operator are skipped.
pub fn fit_derivatives(
    geom: &MeshGeometry<'_>,
    ops: &[Option<ShapeOperator>],
) -> Vec<Option<CurvatureDerivative>> {
    (0..geom.vertex_count())
        .into_par_iter()
        .with_min_len(256)
        .map(|v| {
            let s = ops[v]?;
            let c = fit_vertex_derivative(geom, ops, v, &s.frame)?;
            let r = to_principal_frame(&c, &s);
            r.c.iter().all(|x| x.is_finite()).then_some(r)
        })
        .collect()
}

/// The derivative fit at one vertex, in the basis `(u, v)` of `frame`.
fn fit_vertex_derivative(
    geom: &MeshGeometry<'_>,
    ops: &[Option<ShapeOperator>],
    v: usize,
    frame: &Frame,
) -> Option<[f64; 4]> {
    let mut sys = DerivativeSystem::default();
    let local = |x: usize| ops[x].map(|s| s.reexpress(frame));
    for_each_ring_face(geom, v, |j, l, va| {
        let (sv, sj, sl) = (local(v), local(j), local(l));
        for (p, q, sp, sq) in [(v, j, sv, sj), (v, l, sv, sl), (j, l, sj, sl)] {
            let (Some(sp), Some(sq)) = (sp, sq) else {
                continue;
            };
            let Some((e, w)) = ring_edge(geom, p, q, va) else {
                continue;
            };
            let el = frame.local(&e);
            sys.add(
                [el.x, el.y, el.z],
                [sq.a - sp.a, sq.b - sp.b, sq.d - sp.d],
                w,
            );
        }
    });
    sys.solve()
}

/// [`fit_derivatives`] on the output of any estimator: each vertex's principal curvatures are
/// turned back into a shape operator in the vertex's frame ([`ShapeOperator::from_principal`]);
/// vertices without an estimate or a normal take no part.
pub fn fit_derivatives_from_field(
    geom: &MeshGeometry<'_>,
    field: &crate::field::CurvatureField,
) -> Vec<Option<CurvatureDerivative>> {
    let ops: Vec<Option<ShapeOperator>> = field
        .values
        .iter()
        .enumerate()
        .map(|(v, p)| Some(ShapeOperator::from_principal(geom.frame(v)?, p.as_ref()?)))
        .collect();
    fit_derivatives(geom, &ops)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trilinear_rotation_consistent() {
        // C = x^3 (only C111 = 1) in (u, v); in a basis rotated by 90 degrees it becomes C222 = -1
        // or +1 depending on orientation: d1 = v, d2 = -u gives C(d2,d2,d2) = (-1)^3 = -1.
        let c = [1.0, 0.0, 0.0, 0.0];
        assert_eq!(trilinear(&c, [0.0, 1.0], [0.0, 1.0], [0.0, 1.0]), 0.0);
        assert_eq!(trilinear(&c, [-1.0, 0.0], [-1.0, 0.0], [-1.0, 0.0]), -1.0);
        // symmetric in its arguments
        let c = [0.3, -0.7, 1.1, 0.2];
        let (x, y, z) = ([0.6, 0.8], [-0.8, 0.6], [0.1, 0.9]);
        let a = trilinear(&c, x, y, z);
        assert!((a - trilinear(&c, z, x, y)).abs() < 1e-15);
        assert!((a - trilinear(&c, y, z, x)).abs() < 1e-15);
    }
}
