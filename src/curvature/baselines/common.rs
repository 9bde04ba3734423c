//! Shared pieces of the baselines: radii, the mesh check, the parallel gather, stamp marks and
//! the per-edge table (face edges and signed dihedral angles).

use rayon::prelude::*;

use crate::curvature::Surface;
use crate::field::{CurvatureField, PrincipalCurvatures, Status};
use crate::geometry::{MeshGeometry, Vec3};
use crate::{Error, Result};

/// A ball radius, absolute or relative to the mesh's sampling (so that it scales with the mesh
/// and the estimate is scale invariant).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Radius {
    /// A radius in the input's length unit.
    Absolute(f64),
    /// A multiple of the mesh's mean edge length ([`crate::geometry::TriMesh::mean_edge_length`]).
    MeanEdge(f64),
}

impl Radius {
    /// The radius in the mesh's length unit.
    pub fn resolve(&self, mesh: &MeshGeometry<'_>) -> f64 {
        match *self {
            Radius::Absolute(r) => r,
            Radius::MeanEdge(f) => f * mesh.mesh.mean_edge_length(),
        }
    }

    /// Checks that the value is positive and finite.
    pub fn validate(&self, name: &'static str) -> Result<()> {
        let v = match *self {
            Radius::Absolute(r) | Radius::MeanEdge(r) => r,
        };
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(Error::InvalidParameter {
                name,
                reason: format!("must be positive and finite, got {v}"),
            })
        }
    }
}

/// The mesh of a surface, or `Unsupported` for a point cloud.
pub(crate) fn mesh_of<'a>(surface: &Surface<'a>, method: &str) -> Result<&'a MeshGeometry<'a>> {
    match *surface {
        Surface::Mesh(m) => Ok(m),
        Surface::Cloud(_) => Err(Error::Unsupported(format!(
            "`{method}` runs on triangle meshes only, not on point clouds"
        ))),
    }
}

/// Runs `f` for every vertex in parallel, collecting in vertex order (gathering: each vertex
/// computes only its own result). The vertices are cut into about eight chunks per thread and
/// each chunk makes one scratch with `init` (so per-vertex work allocates nothing, and an
/// O(#V) scratch is made a bounded number of times, unlike `map_init`, which may call `init`
/// once per work split). The results do not depend on the chunking.
pub(crate) fn gather<S, T, I, F>(n: usize, init: I, f: F) -> Vec<T>
where
    T: Send,
    I: Fn() -> S + Sync + Send,
    F: Fn(&mut S, usize) -> T + Sync + Send,
{
    let chunk = (n / (8 * rayon::current_num_threads()).max(1)).max(64);
    let chunks = n.div_ceil(chunk);
    let (init, f) = (&init, &f);
    (0..chunks)
        .into_par_iter()
        .flat_map_iter(|c| {
            let mut s = init();
            (c * chunk..((c + 1) * chunk).min(n)).map(move |v| f(&mut s, v))
        })
        .collect()
}

/// A field from per-vertex results (see [`CurvatureField::from_results`]).
pub(crate) fn field(
    results: Vec<std::result::Result<PrincipalCurvatures, Status>>,
) -> CurvatureField {
    CurvatureField::from_results(results)
}

/// Stamp marks over `n` items: `mark(i)` is true once per stamp, without clearing between
/// queries (a per-thread scratch).
#[derive(Clone, Debug)]
pub(crate) struct Marks {
    mark: Vec<u32>,
    stamp: u32,
}

impl Marks {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            mark: vec![0; n],
            stamp: 0,
        }
    }

    /// Starts a new query; every item is unmarked afterwards.
    pub(crate) fn next(&mut self) {
        if self.stamp == u32::MAX {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.stamp = 0;
        }
        self.stamp += 1;
    }

    /// The current stamp (for [`crate::geometry::Topology::k_ring_into`]).
    pub(crate) fn stamp(&self) -> u32 {
        self.stamp
    }

    /// The raw buffer (for [`crate::geometry::Topology::k_ring_into`]).
    pub(crate) fn buffer(&mut self) -> &mut [u32] {
        &mut self.mark
    }

    /// Marks `i`; returns whether it was unmarked before.
    #[inline]
    pub(crate) fn insert(&mut self, i: usize) -> bool {
        if self.mark[i] == self.stamp {
            false
        } else {
            self.mark[i] = self.stamp;
            true
        }
    }

    /// Whether `i` is marked in the current query.
    #[inline]
    pub(crate) fn contains(&self, i: usize) -> bool {
        self.mark[i] == self.stamp
    }
}

/// Per-face edge indices into `Topology::edges` and per-edge signed dihedral angles.
#[derive(Clone, Debug)]
pub(crate) struct EdgeTable {
    /// `face_edges[f][k]` is the edge opposite corner `k` of face `f` (between corners `k + 1`
    /// and `k + 2`); `u32::MAX` for a face with a repeated index.
    pub(crate) face_edges: Vec<[u32; 3]>,
    /// Signed angle between the normals of the two faces of each edge: positive where the
    /// surface is convex (bends away from its normals), zero on boundary and non-manifold edges.
    pub(crate) beta: Vec<f64>,
}

impl EdgeTable {
    pub(crate) fn new(g: &MeshGeometry<'_>) -> Self {
        let edges = &g.topology.edges;
        let tris = &g.mesh.triangles;
        let face_edges: Vec<[u32; 3]> = tris
            .par_iter()
            .map(|t| {
                if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                    return [u32::MAX; 3];
                }
                let mut out = [u32::MAX; 3];
                for k in 0..3 {
                    let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                    let key = (a.min(b), a.max(b));
                    if let Ok(i) = edges.binary_search_by(|e| (e.lo, e.hi).cmp(&key)) {
                        out[k] = i as u32;
                    }
                }
                out
            })
            .collect();
        // edges in more than two faces or whose faces disagree in orientation get angle zero
        // (they are counted by `Topology::non_manifold_edge_count` and
        // `Topology::inconsistent_edges`)
        let beta: Vec<f64> = edges
            .par_iter()
            .map(|e| {
                if e.face_count != 2 {
                    return 0.0;
                }
                let (f1, f2) = (e.faces[0] as usize, e.faces[1] as usize);
                let (n1, n2) = (g.face_normals[f1], g.face_normals[f2]);
                if n1 == Vec3::zeros() || n2 == Vec3::zeros() {
                    return 0.0;
                }
                // orientation of the edge in f1: does f1 traverse lo -> hi?
                let fwd = |f: usize| {
                    let t = tris[f];
                    (0..3).any(|k| t[k] == e.lo && t[(k + 1) % 3] == e.hi)
                };
                let (d1, d2) = (fwd(f1), fwd(f2));
                if d1 == d2 {
                    return 0.0;
                }
                // with p -> q the direction in which f1 traverses the edge, the edge is convex
                // where (n1 x n2) . (q - p) > 0
                let (p, q) = if d1 { (e.lo, e.hi) } else { (e.hi, e.lo) };
                let dir = g.mesh.positions[q as usize] - g.mesh.positions[p as usize];
                let c = n1.cross(&n2);
                let angle = c.norm().atan2(n1.dot(&n2));
                angle.copysign(c.dot(&dir))
            })
            .collect();
        Self { face_edges, beta }
    }
}

/// Solves the symmetric positive definite system `m x = r` of size `N` by Cholesky `m = L L^T`;
/// `None` if the factorisation fails or the system is ill-conditioned: the smallest squared
/// pivot `L_ii^2` (an estimate of the smallest eigenvalue, from above) must exceed `rcond`
/// times the largest diagonal entry of `m` (an estimate of the largest eigenvalue, from below).
pub(crate) fn solve_spd<const N: usize>(
    m: &nalgebra::SMatrix<f64, N, N>,
    r: &nalgebra::SVector<f64, N>,
    rcond: f64,
) -> Option<nalgebra::SVector<f64, N>> {
    if !m.iter().all(|x| x.is_finite()) || !r.iter().all(|x| x.is_finite()) {
        return None;
    }
    let dmax = (0..N).map(|i| m[(i, i)]).fold(0.0f64, f64::max);
    if !pos(dmax) {
        return None;
    }
    let ch = m.cholesky()?;
    let l = ch.l_dirty();
    let pmin = (0..N)
        .map(|i| l[(i, i)] * l[(i, i)])
        .fold(f64::INFINITY, f64::min);
    if !pos(pmin - rcond * dmax) {
        return None;
    }
    let x = ch.solve(r);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Whether `x > 0` (false for NaN): the test every weight and area passes before use.
#[inline]
pub(crate) fn pos(x: f64) -> bool {
    x > 0.0
}
