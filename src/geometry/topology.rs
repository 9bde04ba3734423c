//! Mesh connectivity in flat arrays: incident faces, ordered one-rings, edges, boundary,
//! components and k-rings.

use super::{Csr, TriMesh};

/// An undirected edge `(lo, hi)` with `lo < hi` and the faces that contain it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// Smaller vertex index.
    pub lo: u32,
    /// Larger vertex index.
    pub hi: u32,
    /// Number of faces containing the edge: 1 on the boundary, 2 inside a manifold, more where
    /// the edge is non-manifold.
    pub face_count: u32,
    /// The first (up to) two faces containing the edge; `u32::MAX` where absent.
    pub faces: [u32; 2],
}

impl Edge {
    /// Whether exactly one face contains the edge.
    pub fn is_boundary(&self) -> bool {
        self.face_count == 1
    }
}

/// Connectivity of a [`TriMesh`], computed once from its triangles.
///
/// Faces with a repeated vertex index are left out of every adjacency (they have no area and no
/// well-defined edges); faces with distinct indices but zero area stay, so that connectivity
/// does not depend on a tolerance. Everything is stored in flat CSR arrays.
#[derive(Clone, Debug)]
pub struct Topology {
    /// Vertex -> incident faces.
    pub vertex_faces: Csr,
    /// Vertex -> one-ring neighbours. Where the vertex is manifold ([`Topology::is_manifold_vertex`])
    /// they are in counter-clockwise order around the vertex's normal, starting, on the boundary,
    /// at the neighbour from which the fan opens; elsewhere they are sorted by index.
    pub one_ring: Csr,
    /// Unique undirected edges, sorted by `(lo, hi)`.
    pub edges: Vec<Edge>,
    /// Per vertex: lies on a boundary edge.
    pub boundary_vertex: Vec<bool>,
    /// Per vertex: its incident faces form a single fan (disc or half-disc) whose edges are each
    /// shared by at most two faces.
    pub manifold_vertex: Vec<bool>,
    /// Number of edges shared by two faces that traverse it in the same direction (inconsistent
    /// orientation).
    pub inconsistent_edges: usize,
    /// Connected component id of each vertex; isolated vertices get a component of their own.
    pub component: Vec<u32>,
    /// Number of connected components (isolated vertices included).
    pub component_count: usize,
}

fn is_proper(t: &[u32; 3]) -> bool {
    t[0] != t[1] && t[1] != t[2] && t[0] != t[2]
}

impl Topology {
    /// Computes the connectivity of `mesh` in `O(#F log #F)`.
    pub fn new(mesh: &TriMesh) -> Self {
        let nv = mesh.vertex_count();
        let tris = &mesh.triangles;
        let proper = |f: usize| is_proper(&tris[f]);
        let vertex_faces = Csr::from_pairs(
            nv,
            (0..tris.len())
                .filter(move |&f| proper(f))
                .flat_map(move |f| tris[f].iter().map(move |&v| (v, f as u32))),
        );

        // Edges: (lo, hi, face, forward) sorted.
        let mut half: Vec<(u32, u32, u32, bool)> = Vec::with_capacity(3 * tris.len());
        for (f, t) in tris.iter().enumerate() {
            if !is_proper(t) {
                continue;
            }
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                half.push((a.min(b), a.max(b), f as u32, a < b));
            }
        }
        half.sort_unstable();
        let mut edges = Vec::new();
        let mut inconsistent_edges = 0;
        let mut bad_edge_vertex = vec![false; nv];
        let mut i = 0;
        while i < half.len() {
            let mut j = i;
            while j < half.len() && half[j].0 == half[i].0 && half[j].1 == half[i].1 {
                j += 1;
            }
            let count = (j - i) as u32;
            let mut faces = [u32::MAX; 2];
            for (s, h) in half[i..j].iter().take(2).enumerate() {
                faces[s] = h.2;
            }
            if count == 2 && half[i].3 == half[i + 1].3 {
                inconsistent_edges += 1;
            }
            if count > 2 {
                bad_edge_vertex[half[i].0 as usize] = true;
                bad_edge_vertex[half[i].1 as usize] = true;
            }
            edges.push(Edge {
                lo: half[i].0,
                hi: half[i].1,
                face_count: count,
                faces,
            });
            i = j;
        }
        let mut boundary_vertex = vec![false; nv];
        for e in &edges {
            if e.is_boundary() {
                boundary_vertex[e.lo as usize] = true;
                boundary_vertex[e.hi as usize] = true;
            }
        }

        // Ordered one-rings from the wedges (from -> to) of each incident face.
        let mut manifold_vertex = vec![true; nv];
        let mut rows: Vec<Vec<u32>> = Vec::with_capacity(nv);
        let mut wedges: Vec<(u32, u32)> = Vec::new();
        for v in 0..nv {
            wedges.clear();
            for &f in vertex_faces.row(v) {
                let t = tris[f as usize];
                let k = t.iter().position(|&x| x as usize == v).unwrap_or(0);
                wedges.push((t[(k + 1) % 3], t[(k + 2) % 3]));
            }
            match order_fan(&wedges) {
                Some(ring) if !bad_edge_vertex[v] => rows.push(ring),
                _ => {
                    manifold_vertex[v] = wedges.is_empty();
                    let mut ring: Vec<u32> = wedges.iter().flat_map(|&(a, b)| [a, b]).collect();
                    ring.sort_unstable();
                    ring.dedup();
                    rows.push(ring);
                }
            }
        }
        let one_ring = Csr::from_rows(rows);

        // Components by union-find over edges.
        let mut parent: Vec<u32> = (0..nv as u32).collect();
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                p[x as usize] = p[p[x as usize] as usize];
                x = p[x as usize];
            }
            x
        }
        for e in &edges {
            let (a, b) = (find(&mut parent, e.lo), find(&mut parent, e.hi));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
        let mut component = vec![u32::MAX; nv];
        let mut root_id = vec![u32::MAX; nv];
        let mut component_count = 0usize;
        for (v, c) in component.iter_mut().enumerate() {
            let r = find(&mut parent, v as u32) as usize;
            if root_id[r] == u32::MAX {
                root_id[r] = component_count as u32;
                component_count += 1;
            }
            *c = root_id[r];
        }

        Self {
            vertex_faces,
            one_ring,
            edges,
            boundary_vertex,
            manifold_vertex,
            inconsistent_edges,
            component,
            component_count,
        }
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.boundary_vertex.len()
    }

    /// Whether vertex `v` has a single fan of faces (see [`Topology::manifold_vertex`]).
    pub fn is_manifold_vertex(&self, v: usize) -> bool {
        self.manifold_vertex[v]
    }

    /// Number of edges contained in more than two faces.
    pub fn non_manifold_edge_count(&self) -> usize {
        self.edges.iter().filter(|e| e.face_count > 2).count()
    }

    /// Boundary edges (contained in exactly one face).
    pub fn boundary_edges(&self) -> impl Iterator<Item = &Edge> + '_ {
        self.edges.iter().filter(|e| e.is_boundary())
    }

    /// The vertices within `k` edges of `v`, `v` first, then by ring (breadth-first order).
    ///
    /// `mark` is a scratch buffer of one `u32` per vertex that must hold no value equal to
    /// `stamp`; passing a fresh `stamp` per call avoids clearing it (a per-thread scratch).
    pub fn k_ring_into(&self, v: u32, k: usize, mark: &mut [u32], stamp: u32, out: &mut Vec<u32>) {
        out.clear();
        out.push(v);
        mark[v as usize] = stamp;
        let mut start = 0;
        for _ in 0..k {
            let end = out.len();
            for i in start..end {
                let x = out[i] as usize;
                for &y in self.one_ring.row(x) {
                    if mark[y as usize] != stamp {
                        mark[y as usize] = stamp;
                        out.push(y);
                    }
                }
            }
            start = end;
        }
    }

    /// Convenience form of [`Topology::k_ring_into`] that allocates.
    ///
    /// ```
    /// use curvest::geometry::{Point3, TriMesh, Topology};
    /// let m = TriMesh::new(
    ///     vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.), Point3::new(1., 1., 0.)],
    ///     vec![[0, 1, 2], [1, 3, 2]],
    /// ).unwrap();
    /// let t = Topology::new(&m);
    /// assert_eq!(t.k_ring(0, 1).len(), 3);
    /// assert_eq!(t.k_ring(0, 2).len(), 4);
    /// ```
    pub fn k_ring(&self, v: u32, k: usize) -> Vec<u32> {
        let mut mark = vec![u32::MAX; self.vertex_count()];
        let mut out = Vec::new();
        self.k_ring_into(v, k, &mut mark, 0, &mut out);
        out
    }
}

/// Chains wedges `(from, to)` (counter-clockwise around the centre) into one fan. Returns the
/// neighbours in order, or `None` if they do not form a single fan.
fn order_fan(wedges: &[(u32, u32)]) -> Option<Vec<u32>> {
    if wedges.is_empty() {
        return Some(Vec::new());
    }
    let n = wedges.len();
    // Each vertex may appear at most once as `from` and once as `to`.
    let find_from = |x: u32| wedges.iter().position(|w| w.0 == x);
    for (i, w) in wedges.iter().enumerate() {
        if wedges[i + 1..].iter().any(|o| o.0 == w.0 || o.1 == w.1) {
            return None;
        }
    }
    // A boundary fan starts at a `from` that is no wedge's `to`.
    let start = (0..n)
        .find(|&i| !wedges.iter().any(|w| w.1 == wedges[i].0))
        .unwrap_or(0);
    let open = wedges.iter().all(|w| w.1 != wedges[start].0);
    let mut ring = Vec::with_capacity(n + 1);
    let mut cur = start;
    for step in 0..n {
        ring.push(wedges[cur].0);
        let to = wedges[cur].1;
        if step + 1 == n {
            if open {
                ring.push(to);
            } else if to != wedges[start].0 {
                return None;
            }
            break;
        }
        cur = find_from(to)?;
        if cur == start {
            // closed a loop before using every wedge: several fans meet here
            return None;
        }
    }
    Some(ring)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point3;

    fn hexagon_fan(open: bool) -> TriMesh {
        let mut p = vec![Point3::origin()];
        for k in 0..6 {
            let a = k as f64 * std::f64::consts::PI / 3.0;
            p.push(Point3::new(a.cos(), a.sin(), 0.0));
        }
        let mut t: Vec<[u32; 3]> = (0..6).map(|k| [0, 1 + k, 1 + (k + 1) % 6]).collect();
        if open {
            t.remove(2);
        }
        TriMesh::new(p, t).unwrap()
    }

    #[test]
    fn closed_fan_is_ordered_ccw() {
        let t = Topology::new(&hexagon_fan(false));
        let ring = t.one_ring.row(0);
        assert_eq!(ring.len(), 6);
        for k in 0..6 {
            // successive neighbours differ by one step counter-clockwise
            assert_eq!((ring[(k + 1) % 6] - 1) % 6, (ring[k] - 1 + 1) % 6);
        }
        assert!(!t.boundary_vertex[0]);
        assert!(t.is_manifold_vertex(0));
        assert_eq!(t.component_count, 1);
        assert_eq!(t.boundary_edges().count(), 6);
    }

    #[test]
    fn open_fan_starts_at_boundary() {
        let t = Topology::new(&hexagon_fan(true));
        let ring = t.one_ring.row(0);
        // face [0, 3, 4] removed: the fan opens at 4 and closes at 3
        assert_eq!(ring, &[4, 5, 6, 1, 2, 3]);
        assert!(t.boundary_vertex[0]);
    }

    #[test]
    fn bowtie_vertex_is_not_manifold() {
        let p = vec![
            Point3::origin(),
            Point3::new(1., 0., 0.),
            Point3::new(1., 1., 0.),
            Point3::new(-1., 0., 0.),
            Point3::new(-1., -1., 0.),
        ];
        let m = TriMesh::new(p, vec![[0, 1, 2], [0, 3, 4]]).unwrap();
        let t = Topology::new(&m);
        assert!(!t.is_manifold_vertex(0));
        assert_eq!(t.one_ring.row(0), &[1, 2, 3, 4]);
    }

    #[test]
    fn inconsistent_orientation_and_components() {
        let p = vec![
            Point3::new(0., 0., 0.),
            Point3::new(1., 0., 0.),
            Point3::new(0., 1., 0.),
            Point3::new(1., 1., 0.),
            Point3::new(5., 5., 5.),
        ];
        let m = TriMesh::new(p, vec![[0, 1, 2], [1, 2, 3]]).unwrap();
        let t = Topology::new(&m);
        assert_eq!(t.inconsistent_edges, 1);
        assert_eq!(t.component_count, 2);
        assert_eq!(t.k_ring(4, 3), vec![4]);
    }
}
