//! Synthetic meshes with per-vertex analytic ground truth: regular triangulations of a
//! parameter rectangle, the icosphere, and the exclusion mask of the accuracy protocol.

use super::surface::{AnalyticSurface, Domain, Sphere};
use crate::field::{CurvatureDerivative, PrincipalCurvatures};
use crate::geometry::{Point3, Topology, TriMesh, Vec3};
use crate::{Error, Result};
use rayon::prelude::*;
use std::collections::HashMap;
use std::collections::VecDeque;

/// A mesh sampled from an [`AnalyticSurface`], with the analytic values at every vertex.
///
/// All vectors have one entry per vertex, in the mesh's vertex order. The ground truth is that
/// of the vertex's parameters `params[i]`, so it stays the reference after noise moves the
/// positions (the thesis compares against the analytic value of the unperturbed point).
#[derive(Clone, Debug)]
pub struct SyntheticMesh {
    /// The mesh, wound counter-clockwise around the outward normal (DESIGN.md §1).
    pub mesh: TriMesh,
    /// Surface parameters `(u, v)` of each vertex.
    pub params: Vec<[f64; 2]>,
    /// Analytic unit normals; zero where undefined (the cone's apex).
    pub normals: Vec<Vec3>,
    /// Analytic principal curvatures and directions; `None` where undefined (the cone's apex).
    pub curvature: Vec<Option<PrincipalCurvatures>>,
    /// Analytic curvature derivatives in the principal frame of `curvature`; `None` where
    /// undefined.
    pub derivatives: Vec<Option<CurvatureDerivative>>,
}

impl SyntheticMesh {
    /// Builds the mesh from vertex parameters and triangles, evaluating the surface (position
    /// and ground truth) at every vertex, in parallel (each vertex computes its own values;
    /// the result does not depend on the thread count).
    ///
    /// Errors if an index is out of range or a position is not finite.
    pub fn from_params(
        surface: &dyn AnalyticSurface,
        params: Vec<[f64; 2]>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<Self> {
        let eval: Vec<_> = params
            .par_iter()
            .map(|&[u, v]| {
                let p = surface.position(u, v);
                let n = surface.normal(u, v).unwrap_or_else(Vec3::zeros);
                let k = surface.principal(u, v).filter(|k| k.is_finite());
                let d = surface
                    .curvature_derivative(u, v)
                    .filter(|d| d.c.iter().all(|x| x.is_finite()));
                (p, n, k, d)
            })
            .collect();
        let mut positions = Vec::with_capacity(eval.len());
        let mut normals = Vec::with_capacity(eval.len());
        let mut curvature = Vec::with_capacity(eval.len());
        let mut derivatives = Vec::with_capacity(eval.len());
        for (i, (p, n, k, d)) in eval.into_iter().enumerate() {
            if !p.iter().all(|x| x.is_finite()) {
                return Err(Error::InvalidParameter {
                    name: "params",
                    reason: format!("vertex {i} maps to a non-finite position"),
                });
            }
            positions.push(p);
            normals.push(if n.iter().all(|x| x.is_finite()) {
                n
            } else {
                Vec3::zeros()
            });
            curvature.push(k);
            derivatives.push(k.and(d));
        }
        Ok(Self {
            mesh: TriMesh::new(positions, triangles)?,
            params,
            normals,
            curvature,
            derivatives,
        })
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.mesh.vertex_count()
    }

    /// The accuracy protocol's mask (thesis ch. 6, DESIGN.md §5): `true` for vertices to
    /// exclude from error statistics, namely those within `rings` edges (graph distance, the
    /// vertex itself at distance 0) of a boundary vertex or of a vertex without ground truth
    /// (the cone's apex). The thesis uses `rings = 2`; see [`SyntheticMesh::exclusion_mask`].
    pub fn exclusion_mask_rings(&self, rings: usize) -> Vec<bool> {
        let topo = Topology::new(&self.mesh);
        let seeds: Vec<bool> = (0..self.vertex_count())
            .map(|i| topo.boundary_vertex[i] || self.curvature[i].is_none())
            .collect();
        within_rings(&topo, &seeds, rings)
    }

    /// [`SyntheticMesh::exclusion_mask_rings`] with the thesis's 2 rings.
    pub fn exclusion_mask(&self) -> Vec<bool> {
        self.exclusion_mask_rings(2)
    }
}

/// `true` for every vertex within `rings` edges of a vertex marked in `seeds`
/// ([`ring_distance`] at most `rings`).
pub fn within_rings(topology: &Topology, seeds: &[bool], rings: usize) -> Vec<bool> {
    ring_distance(topology, seeds)
        .into_iter()
        .map(|d| d <= rings)
        .collect()
}

/// Multi-source breadth-first search on the one-ring graph: the number of edges from each vertex
/// to the nearest vertex marked in `seeds` (0 for a seed, `usize::MAX` where none is reachable).
pub fn ring_distance(topology: &Topology, seeds: &[bool]) -> Vec<usize> {
    let n = topology.vertex_count();
    let mut dist = vec![usize::MAX; n];
    let mut queue = VecDeque::new();
    for (i, &s) in seeds.iter().enumerate().take(n) {
        if s {
            dist[i] = 0;
            queue.push_back(i);
        }
    }
    while let Some(x) = queue.pop_front() {
        for &y in topology.one_ring.row(x) {
            let y = y as usize;
            if dist[y] == usize::MAX {
                dist[y] = dist[x] + 1;
                queue.push_back(y);
            }
        }
    }
    dist
}

/// Connectivity of a structured grid over the unit square of normalised parameters `(s, t)`,
/// before it is mapped onto a surface's [`Domain`].
///
/// `nu x nv` cells; along an open direction there are `n + 1` vertex columns (rows), along a
/// closed one `n` (the seam `s = 1` is the column `s = 0`, not a duplicate). A pole row is one
/// vertex. Vertex `(i, j)` sits at `(i / nu, j / nv)`.
#[derive(Clone, Debug)]
pub struct Grid {
    /// Cells along `u`.
    pub nu: usize,
    /// Cells along `v`.
    pub nv: usize,
    /// The gluing of the domain.
    pub domain: Domain,
    /// Normalised coordinates `(s, t)` of each vertex.
    pub st: Vec<[f64; 2]>,
    /// Vertex index of grid node `(i, j)`, `index[j][i]`, with `i` in `0..=nu`, `j` in
    /// `0..=nv` (closed directions wrap: `index[j][nu] == index[j][0]`).
    pub index: Vec<Vec<u32>>,
}

impl Grid {
    /// Lays out the vertices. Errors if the counts are too small (`nu >= 3` when closed in
    /// `u`, `nv >= 3` when closed in `v`, `nv >= 2` with two poles, else `>= 1`) or too large
    /// for `u32` indices, or if a pole is asked for without `closed_u`.
    pub fn new(domain: Domain, nu: usize, nv: usize) -> Result<Self> {
        let bad =
            |name: &'static str, reason: String| Err(Error::InvalidParameter { name, reason });
        if (domain.pole_v_min || domain.pole_v_max) && !domain.closed_u {
            return bad("domain", "a pole needs a domain closed in u".into());
        }
        let min_u = if domain.closed_u { 3 } else { 1 };
        let min_v = if domain.closed_v {
            3
        } else if domain.pole_v_min && domain.pole_v_max {
            2
        } else {
            1
        };
        if nu < min_u {
            return bad("nu", format!("{nu} cells, at least {min_u} needed"));
        }
        if nv < min_v {
            return bad("nv", format!("{nv} cells, at least {min_v} needed"));
        }
        if (nu + 1).saturating_mul(nv + 1) >= (u32::MAX / 2) as usize {
            return bad("nu x nv", format!("{nu} x {nv} is too large"));
        }
        let cols = if domain.closed_u { nu } else { nu + 1 };
        let rows = if domain.closed_v { nv } else { nv + 1 };
        let mut st = Vec::with_capacity(cols * rows);
        let mut index = vec![vec![0u32; nu + 1]; nv + 1];
        for (j, row) in index.iter_mut().enumerate().take(rows) {
            let t = j as f64 / nv as f64;
            let pole = (j == 0 && domain.pole_v_min) || (j == nv && domain.pole_v_max);
            if pole {
                let id = st.len() as u32;
                st.push([0.0, t]);
                row.iter_mut().for_each(|x| *x = id);
                continue;
            }
            for (i, x) in row.iter_mut().enumerate().take(cols) {
                *x = st.len() as u32;
                st.push([i as f64 / nu as f64, t]);
            }
            if domain.closed_u {
                row[nu] = row[0];
            }
        }
        if domain.closed_v {
            index[nv] = index[0].clone();
        }
        Ok(Self {
            nu,
            nv,
            domain,
            st,
            index,
        })
    }

    /// Triangles of the regular pattern: cell `(i, j)` with corners `a = (i, j)`,
    /// `b = (i+1, j)`, `c = (i+1, j+1)`, `d = (i, j+1)` is split along `a-c` into `(a, b, c)`
    /// and `(a, c, d)`, both counter-clockwise in `(s, t)`; triangles that collapse at a pole
    /// are left out. Every interior vertex has valence 6.
    pub fn regular_triangles(&self) -> Vec<[u32; 3]> {
        let mut tris = Vec::with_capacity(2 * self.nu * self.nv);
        for j in 0..self.nv {
            for i in 0..self.nu {
                self.push_cell(i, j, false, &mut tris);
            }
        }
        tris
    }

    /// Pushes the two triangles of cell `(i, j)`, split along `a-c` or (if `flip`) along
    /// `b-d`, skipping triangles with a repeated vertex (poles).
    pub fn push_cell(&self, i: usize, j: usize, flip: bool, out: &mut Vec<[u32; 3]>) {
        let a = self.index[j][i];
        let b = self.index[j][i + 1];
        let c = self.index[j + 1][i + 1];
        let d = self.index[j + 1][i];
        let pair = if flip {
            [[a, b, d], [b, c, d]]
        } else {
            [[a, b, c], [a, c, d]]
        };
        for t in pair {
            if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                out.push(t);
            }
        }
    }

    /// Surface parameters of the vertices: `domain.at(s, t)`.
    pub fn params(&self) -> Vec<[f64; 2]> {
        self.st.iter().map(|&[s, t]| self.domain.at(s, t)).collect()
    }
}

/// The regular triangulation of `surface`'s parameter rectangle with `nu x nv` cells (see
/// [`Grid`]): no duplicate vertices on the seams of closed directions, one vertex per pole,
/// counter-clockwise around the outward normal. It has `2 nu nv` triangles minus `nu` per pole.
///
/// ```
/// use curvest::synthetic::{regular_grid, Torus};
/// let m = regular_grid(&Torus::default(), 24, 12).unwrap();
/// assert_eq!(m.vertex_count(), 24 * 12);
/// assert_eq!(m.mesh.face_count(), 2 * 24 * 12);
/// ```
pub fn regular_grid(surface: &dyn AnalyticSurface, nu: usize, nv: usize) -> Result<SyntheticMesh> {
    let grid = Grid::new(surface.domain(), nu, nv)?;
    let tris = grid.regular_triangles();
    SyntheticMesh::from_params(surface, grid.params(), tris)
}

/// An icosphere: the regular icosahedron, each triangle split into four `level` times, the
/// vertices projected onto the sphere of radius `radius` centred at the origin. It has
/// `10 * 4^level + 2` vertices and `20 * 4^level` faces, is closed and wound counter-clockwise
/// seen from outside. The ground truth is that of [`Sphere`] at each vertex's longitude and
/// latitude. Errors if `radius` is not positive and finite or `level > 9`.
///
/// ```
/// use curvest::synthetic::icosphere;
/// let m = icosphere(2, 1.0).unwrap();
/// assert_eq!(m.mesh.face_count(), 320);
/// assert_eq!(m.vertex_count(), 162);
/// ```
pub fn icosphere(level: u32, radius: f64) -> Result<SyntheticMesh> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(Error::InvalidParameter {
            name: "radius",
            reason: format!("{radius} is not a positive finite number"),
        });
    }
    if level > 9 {
        return Err(Error::InvalidParameter {
            name: "level",
            reason: format!("{level} would give {} faces", 20u64 << (2 * level)),
        });
    }
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pts: Vec<Vec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vec3::new(p[0], p[1], p[2]).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        let mut midpoint = |a: u32, b: u32, pts: &mut Vec<Vec3>| -> u32 {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                pts.push(((pts[a as usize] + pts[b as usize]) * 0.5).normalize());
                (pts.len() - 1) as u32
            })
        };
        for &[a, b, c] in &tris {
            let ab = midpoint(a, b, &mut pts);
            let bc = midpoint(b, c, &mut pts);
            let ca = midpoint(c, a, &mut pts);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    let sphere = Sphere { radius };
    let params: Vec<[f64; 2]> = pts
        .iter()
        .map(|p| {
            let lon = p.y.atan2(p.x).rem_euclid(std::f64::consts::TAU);
            [lon, p.z.clamp(-1.0, 1.0).asin()]
        })
        .collect();
    let mut m = SyntheticMesh::from_params(&sphere, params, tris)?;
    // Exact positions and normals from the unit vectors (the round trip through the angles
    // loses a few ulps near the poles).
    for (i, p) in pts.iter().enumerate() {
        m.mesh.positions[i] = Point3::from(p * radius);
        m.normals[i] = *p;
    }
    Ok(m)
}
