//! Cohen-Steiner and Morvan 2003: the curvature tensor of the normal cycle.

use nalgebra::Matrix3;

use super::common::{field, gather, mesh_of, EdgeTable, Marks, Radius};
use super::patch::{ball_patch, segment_length_in_ball, PatchScratch};
use crate::curvature::{CurvatureEstimator, Surface};
use crate::field::{CurvatureField, ShapeOperator, Status};
use crate::geometry::MeshGeometry;
use crate::Result;

/// The region `B` the normal-cycle tensor is integrated over.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Region {
    /// The star of the vertex (the union of its faces), `|B|` its area. The edges from the
    /// vertex to its neighbours lie inside `B` and count with their whole length; the edges
    /// opposite the vertex lie on `B`'s boundary, shared with the neighbouring stars, and count
    /// with half their length. (With `E` edges and `F` faces per region, `E / F` is then 3/2 as
    /// on the whole mesh, so the estimate is consistent.)
    OneRing,
    /// The ball of the given radius around the vertex: every edge counts with the length of
    /// its part inside the ball, and `|B|` is the area of the surface patch inside it (faces
    /// clipped to the ball).
    Ball(Radius),
}

/// D. Cohen-Steiner, J.-M. Morvan, "Restricted Delaunay triangulations and normal cycle",
/// SoCG 2003 (thesis §3.1.3 and §3.1.5).
///
/// ```text
///   T(B) = (1 / |B|) sum_edges beta(e) |e ∩ B| ebar ebar^T
/// ```
///
/// with `beta(e)` the signed angle between the normals of the edge's two faces (positive where
/// the surface is convex, bending away from its normals), `|e ∩ B|` the length of the edge
/// inside the region `B` ([`Region`]) and `ebar` the edge's unit vector.
///
/// **Directions swap** (as the paper says): an edge along `ebar` bends the surface *across*
/// `ebar`, so `T ~ k_max d_min d_min^T + k_min d_max d_max^T`: the eigenvector of the larger
/// eigenvalue is the direction of *minimal* curvature. Here `T` is restricted to the tangent
/// plane of the vertex normal (the normals shared by every method; the paper takes the
/// eigenvector of the eigenvalue of smallest magnitude as the normal), written
/// `[[t_uu, t_uv], [t_uv, t_vv]]` in the vertex frame, and rotated by 90 degrees, which swaps
/// the directions and keeps the values: the shape operator is
/// `S = [[t_vv, -t_uv], [-t_uv, t_uu]]`.
///
/// **Signs.** `beta > 0` on convex edges of a mesh with outward normals, so a sphere gives
/// `+1/R` (DESIGN.md §1); flipping the faces flips every `beta`, hence every sign.
///
/// Edges with one face (boundary) have `beta = 0`; edges in more than two faces or between
/// faces of inconsistent orientation are given `beta = 0` too. A vertex without normal or with
/// zero region area has no estimate.
///
/// ```
/// use curvest::curvature::baselines::{NormalCycle, Radius, Region};
/// let nc = NormalCycle::default().with_radius(Radius::MeanEdge(2.0)).unwrap();
/// assert_eq!(nc.region, Region::Ball(Radius::MeanEdge(2.0)));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalCycle {
    /// The region; default [`Region::OneRing`].
    pub region: Region,
}

impl Default for NormalCycle {
    fn default() -> Self {
        Self {
            region: Region::OneRing,
        }
    }
}

impl NormalCycle {
    /// The default (one-ring).
    pub fn new() -> Self {
        Self::default()
    }

    /// Integrates over the ball of the given radius instead of the one-ring.
    pub fn with_radius(mut self, radius: Radius) -> Result<Self> {
        radius.validate("radius")?;
        self.region = Region::Ball(radius);
        Ok(self)
    }
}

struct Scratch {
    edges: Marks,
    patch: PatchScratch,
}

fn tensor_one_ring(
    g: &MeshGeometry<'_>,
    et: &EdgeTable,
    v: usize,
    marks: &mut Marks,
) -> Option<(Matrix3<f64>, f64)> {
    let mut t = Matrix3::zeros();
    let mut area = 0.0;
    marks.next();
    for &f in g.topology.vertex_faces.row(v) {
        let f = f as usize;
        if !g.face_ok(f) {
            continue;
        }
        area += g.face_areas[f];
        let tri = g.mesh.triangles[f];
        for (k, &e) in et.face_edges[f].iter().enumerate() {
            if e == u32::MAX || !marks.insert(e as usize) {
                continue;
            }
            let factor = if tri[k] as usize == v { 0.5 } else { 1.0 };
            let edge = &g.topology.edges[e as usize];
            let d = g.mesh.positions[edge.hi as usize] - g.mesh.positions[edge.lo as usize];
            // beta |e| ebar ebar^T = beta d d^T / |d|
            let len = d.norm();
            if len > 0.0 {
                t += d * d.transpose() * (factor * et.beta[e as usize] / len);
            }
        }
    }
    (area > 0.0).then_some((t, area))
}

fn tensor_ball(
    g: &MeshGeometry<'_>,
    et: &EdgeTable,
    v: usize,
    r: f64,
    s: &mut Scratch,
) -> Option<(Matrix3<f64>, f64)> {
    let moments = ball_patch(g, v, r, &mut s.patch);
    let p = g.mesh.positions[v];
    let mut t = Matrix3::zeros();
    s.edges.next();
    for &f in &s.patch.faces {
        for &e in &et.face_edges[f as usize] {
            if e == u32::MAX || !s.edges.insert(e as usize) {
                continue;
            }
            let edge = &g.topology.edges[e as usize];
            let a = g.mesh.positions[edge.lo as usize] - p;
            let b = g.mesh.positions[edge.hi as usize] - p;
            let inside = segment_length_in_ball(&a, &b, r);
            let d = b - a;
            let len = d.norm();
            if inside > 0.0 && len > 0.0 {
                t += d * d.transpose() * (et.beta[e as usize] * inside / (len * len));
            }
        }
    }
    (moments.m0 > 0.0).then_some((t, moments.m0))
}

impl CurvatureEstimator for NormalCycle {
    fn name(&self) -> &str {
        "normal-cycle"
    }

    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        let g = mesh_of(&surface, self.name())?;
        let radius = match self.region {
            Region::OneRing => None,
            Region::Ball(r) => {
                r.validate("radius")?;
                Some(r.resolve(g))
            }
        };
        let et = EdgeTable::new(g);
        let ne = g.topology.edges.len();
        let nf = g.mesh.face_count();
        let res = gather(
            g.vertex_count(),
            || Scratch {
                edges: Marks::new(ne),
                patch: PatchScratch::new(if radius.is_some() { nf } else { 0 }),
            },
            |s, v| {
                let fr = g.frame(v).ok_or(Status::NoNormal)?;
                let (t, area) = match radius {
                    None => tensor_one_ring(g, &et, v, &mut s.edges),
                    Some(r) => tensor_ball(g, &et, v, r, s),
                }
                .ok_or(Status::InsufficientNeighbours)?;
                let t = t / area;
                let tuu = fr.u.dot(&(t * fr.u));
                let tuv = fr.u.dot(&(t * fr.v));
                let tvv = fr.v.dot(&(t * fr.v));
                Ok(ShapeOperator::new(fr, tvv, -tuv, tuu).principal())
            },
        );
        Ok(field(res))
    }
}
