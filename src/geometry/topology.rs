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

        // Edges, sorted by (lo, hi), straight from the vertex -> face table: for each vertex
        // `lo`, the edges (lo, hi), hi > lo, of its faces, sorted by (hi, face) (the faces of a
        // row are in increasing order already), then grouped. The same edges and face order as
        // sorting all half-edges (lo, hi, face) globally, in O(#F) with small local sorts.
        let mut edges = Vec::with_capacity(3 * tris.len() / 2 + 16);
        let mut inconsistent_edges = 0;
        let mut bad_edge_vertex = vec![false; nv];
        let mut local: Vec<(u32, u32, bool)> = Vec::new();
        for lo in 0..nv {
            local.clear();
            for &f in vertex_faces.row(lo) {
                let t = tris[f as usize];
                let k = t.iter().position(|&x| x as usize == lo).unwrap_or(0);
                // Half-edges of the face touching `lo`: lo -> next (forward, lo < next) and
                // prev -> lo (forward when prev < lo, so never here since hi = prev > lo).
                let (next, prev) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                if next as usize > lo {
                    local.push((next, f, true));
                }
                if prev as usize > lo {
                    local.push((prev, f, false));
                }
            }
            if local.len() > 1 {
                local.sort_unstable();
            }
            let mut i = 0;
            while i < local.len() {
                let hi = local[i].0;
                let mut j = i + 1;
                while j < local.len() && local[j].0 == hi {
                    j += 1;
                }
                let count = (j - i) as u32;
                let mut faces = [u32::MAX; 2];
                for (s, h) in local[i..j].iter().take(2).enumerate() {
                    faces[s] = h.1;
                }
                if count == 2 && local[i].2 == local[i + 1].2 {
                    inconsistent_edges += 1;
                }
                if count > 2 {
                    bad_edge_vertex[lo] = true;
                    bad_edge_vertex[hi as usize] = true;
                }
                edges.push(Edge {
                    lo: lo as u32,
                    hi,
                    face_count: count,
                    faces,
                });
                i = j;
            }
        }
        let mut boundary_vertex = vec![false; nv];
        for e in &edges {
            if e.is_boundary() {
                boundary_vertex[e.lo as usize] = true;
                boundary_vertex[e.hi as usize] = true;
            }
        }

        // Ordered one-rings from the wedges (from -> to) of each incident face, written
        // straight into one flat array (no per-vertex allocation).
        let mut manifold_vertex = vec![true; nv];
        let mut ring_offsets = Vec::with_capacity(nv + 1);
        ring_offsets.push(0usize);
        let mut ring_items: Vec<u32> = Vec::with_capacity(vertex_faces.total() + nv);
        let mut wedges: Vec<(u32, u32)> = Vec::new();
        let mut fan = FanScratch::default();
        for v in 0..nv {
            wedges.clear();
            for &f in vertex_faces.row(v) {
                let t = tris[f as usize];
                let k = t.iter().position(|&x| x as usize == v).unwrap_or(0);
                wedges.push((t[(k + 1) % 3], t[(k + 2) % 3]));
            }
            let at = ring_items.len();
            if bad_edge_vertex[v] || !order_fan_into(&wedges, &mut fan, &mut ring_items) {
                ring_items.truncate(at);
                manifold_vertex[v] = wedges.is_empty();
                ring_items.extend(wedges.iter().flat_map(|&(a, b)| [a, b]));
                ring_items[at..].sort_unstable();
                let mut len = at;
                for k in at..ring_items.len() {
                    if k == at || ring_items[k] != ring_items[len - 1] {
                        ring_items[len] = ring_items[k];
                        len += 1;
                    }
                }
                ring_items.truncate(len);
            }
            ring_offsets.push(ring_items.len());
        }
        let one_ring = Csr::from_rows(
            ring_offsets
                .windows(2)
                .map(|w| ring_items[w[0]..w[1]].iter().copied()),
        );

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

/// Scratch of [`order_fan_into`].
#[derive(Default)]
struct FanScratch {
    by_from: Vec<(u32, u32)>,
    tos: Vec<u32>,
}

/// Chains wedges `(from, to)` (counter-clockwise around the centre) into one fan, appending
/// the neighbours in order to `out`. Returns `false` (with `out` possibly extended, for the
/// caller to truncate) if they do not form a single fan.
///
/// The fan starts at the `from` that is no wedge's `to` (a boundary fan opens there), or, for a
/// closed fan, at the first wedge's `from`. Lookups go through the wedges sorted by `from`
/// (binary search), `O(n log n)` for `n` wedges.
fn order_fan_into(wedges: &[(u32, u32)], s: &mut FanScratch, out: &mut Vec<u32>) -> bool {
    let n = wedges.len();
    if n == 0 {
        return true;
    }
    s.by_from.clear();
    s.by_from.extend_from_slice(wedges);
    s.by_from.sort_unstable();
    s.tos.clear();
    s.tos.extend(wedges.iter().map(|w| w.1));
    s.tos.sort_unstable();
    // Each vertex may appear at most once as `from` and once as `to`.
    if s.by_from.windows(2).any(|w| w[0].0 == w[1].0) || s.tos.windows(2).any(|w| w[0] == w[1]) {
        return false;
    }
    let is_to = |x: u32| s.tos.binary_search(&x).is_ok();
    // A boundary fan starts at a `from` that is no wedge's `to` (the first such in wedge order).
    let start = wedges.iter().position(|w| !is_to(w.0)).unwrap_or(0);
    let first = wedges[start].0;
    let open = !is_to(first);
    let find_from = |x: u32| s.by_from.binary_search_by_key(&x, |w| w.0).ok();
    let mut cur = s.by_from[find_from(first).expect("the start is a from")];
    for step in 0..n {
        out.push(cur.0);
        let to = cur.1;
        if step + 1 == n {
            if open {
                out.push(to);
            } else if to != first {
                return false;
            }
            break;
        }
        let Some(k) = find_from(to) else {
            return false;
        };
        cur = s.by_from[k];
        if cur.0 == first {
            // closed a loop before using every wedge: several fans meet here
            return false;
        }
    }
    true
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

    /// A fan of `n` triangles around vertex 0 whose faces are listed in a scrambled order
    /// (so the wedges reach `order_fan_into` unsorted); with `open`, face 0 is left out.
    fn big_fan(n: u32, open: bool) -> TriMesh {
        let mut p = vec![Point3::origin()];
        for k in 0..n {
            let a = k as f64 * std::f64::consts::TAU / n as f64;
            p.push(Point3::new(a.cos(), a.sin(), 0.0));
        }
        let mut t: Vec<[u32; 3]> = (0..n)
            .map(|k| (k * 17) % n) // 17 is prime to n below: a permutation
            .filter(|&k| !(open && k == 0))
            .map(|k| [0, 1 + k, 1 + (k + 1) % n])
            .collect();
        t.rotate_left(3);
        TriMesh::new(p, t).unwrap()
    }

    #[test]
    fn large_scrambled_fans_are_ordered() {
        let n = 40;
        let t = Topology::new(&big_fan(n, false));
        let ring = t.one_ring.row(0);
        assert_eq!(ring.len(), n as usize);
        assert!(t.is_manifold_vertex(0) && !t.boundary_vertex[0]);
        for k in 0..n as usize {
            // each neighbour is followed by the next one counter-clockwise
            assert_eq!(ring[(k + 1) % n as usize] - 1, ring[k] % n, "{ring:?}");
        }
        // Open: face [0, 1, 2] missing, so the fan opens at 2 and closes at 1.
        let t = Topology::new(&big_fan(n, true));
        let ring = t.one_ring.row(0);
        let expected: Vec<u32> = (2..=n).chain([1]).collect();
        assert_eq!(ring, &expected[..]);
        assert!(t.boundary_vertex[0] && t.is_manifold_vertex(0));
        assert_eq!(t.edges.len(), 2 * n as usize - 1);
        // Edges come sorted by (lo, hi).
        assert!(t
            .edges
            .windows(2)
            .all(|w| (w[0].lo, w[0].hi) < (w[1].lo, w[1].hi)));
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
