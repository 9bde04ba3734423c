//! The one-ring least-squares fit of the shape operator (thesis ch. 4).

use super::{CurvatureEstimator, Surface};
use crate::field::{CurvatureField, PrincipalCurvatures, ShapeOperator, Status};
use crate::fit::ring::{accumulate_one_ring, TensorSystem};
use crate::geometry::{Frame, MeshGeometry};
use crate::{Error, Result};
use rayon::prelude::*;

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

/// One vertex's row of the field: the principal decomposition of its fit with the fit's
/// status, or no value with the reason (`not-finite` for a decomposition that is not finite).
fn row_of(fit: VertexFit) -> (Option<PrincipalCurvatures>, Status) {
    match fit {
        Ok((op, status)) => {
            let p = op.principal();
            if p.is_finite() {
                (Some(p), status)
            } else {
                (None, Status::NotFinite)
            }
        }
        Err(status) => (None, status),
    }
}

/// Turns per-vertex shape-operator fits into a [`CurvatureField`] (principal decomposition,
/// statuses, non-finite values caught).
pub(crate) fn field_from_fits(fits: &[VertexFit]) -> CurvatureField {
    let (values, status) = fits.iter().map(|f| row_of(*f)).unzip();
    CurvatureField {
        values,
        status,
        derivatives: None,
        diagnostics: Vec::new(),
        uncertainty: None,
    }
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
        if !self.derivatives {
            // one pass: each vertex's fit goes straight to its row, so no per-vertex shape
            // operators are kept beside the field (about 150 bytes a vertex)
            let (values, status) = (0..geom.vertex_count())
                .into_par_iter()
                .with_min_len(256)
                .map(|v| row_of(fit_vertex(geom, v)))
                .unzip();
            return Ok(CurvatureField {
                values,
                status,
                derivatives: None,
                diagnostics: Vec::new(),
                uncertainty: None,
            });
        }
        let fits = self.shape_operators(geom);
        let mut field = field_from_fits(&fits);
        {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{NormalWeighting, Point3};
    use crate::synthetic::{icosphere, Noise};

    /// The one-pass rows (no derivatives) are, value for value and status for status, the
    /// principal decompositions of the per-vertex fits as `CurvatureField::from_results` makes
    /// them (non-finite ones `not-finite`), with each fit's own status where it has an
    /// estimate, and the rows of the path with derivatives; on a noisy sphere with an isolated
    /// vertex (no normal).
    #[test]
    fn one_pass_rows_equal_the_fits_field() {
        let (noisy, _) = icosphere(3, 1.0)
            .unwrap()
            .with_noise(&Noise::new(0.05, 3).unwrap())
            .unwrap();
        let mut mesh = noisy.mesh;
        mesh.positions.push(Point3::new(5.0, 0.0, 0.0));
        let g = MeshGeometry::new(&mesh, NormalWeighting::Area);
        let fast = OneRing::default().estimate(Surface::Mesh(&g)).unwrap();
        let fits = OneRing::default().shape_operators(&g);
        let mut reference = CurvatureField::from_results(
            fits.iter().map(|r| r.map(|(s, _)| s.principal())).collect(),
        );
        for (st, fit) in reference.status.iter_mut().zip(&fits) {
            if let (Status::Ok, Ok((_, s))) = (*st, fit) {
                *st = *s;
            }
        }
        assert_eq!(fast.status, reference.status);
        assert_eq!(fast.values, reference.values);
        let with = OneRing::default()
            .with_derivatives(true)
            .estimate(Surface::Mesh(&g))
            .unwrap();
        assert_eq!(with.status, fast.status);
        assert_eq!(with.values, fast.values);
        assert_ne!(*fast.status.last().unwrap(), Status::Ok);
    }
}
