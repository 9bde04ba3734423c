//! Non-manifold vertices by their fans, whatever the winding.
//!
//! A vertex's incident faces fall into *fans*: two faces are in one fan when they share an
//! edge `(v, w)` contained in exactly two faces. A vertex is manifold when its faces form one
//! fan (a disc, or a half-disc on the boundary) and it lies on no edge of more than two faces.
//! Unlike [`super::Topology::manifold_vertex`], which also needs the fan's faces wound
//! coherently to order the one-ring, this is a property of the faces alone: the seam of a
//! Möbius strip is manifold here.

use super::{Topology, TriMesh};

/// Per vertex: its faces form more than one fan, or it lies on an edge contained in more than
/// two faces. Isolated vertices are manifold. `O(#F log d)` time with `d` the largest
/// valence, `O(#F)` memory (a union-find over the face corners).
///
/// ```
/// use curvest::geometry::{fans::non_manifold_vertices, Point3, Topology, TriMesh};
/// // Two triangles touching at vertex 0 only (a bow tie).
/// let p = vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(1., 1., 0.),
///              Point3::new(-1., 0., 0.), Point3::new(-1., -1., 0.)];
/// let m = TriMesh::new(p, vec![[0, 1, 2], [0, 3, 4]]).unwrap();
/// assert_eq!(non_manifold_vertices(&m, &Topology::new(&m)), vec![true, false, false, false, false]);
/// ```
pub fn non_manifold_vertices(mesh: &TriMesh, topology: &Topology) -> Vec<bool> {
    let nv = mesh.vertex_count();
    let vf = &topology.vertex_faces;
    let mut offsets = Vec::with_capacity(nv + 1);
    let mut total = 0usize;
    for v in 0..nv {
        offsets.push(total);
        total += vf.row(v).len();
    }
    offsets.push(total);
    // Union-find over the corners (v, f), indexed by position in the vertex -> face table.
    let mut parent: Vec<usize> = (0..total).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let mut merges = vec![0usize; nv];
    let mut bad = vec![false; nv];
    let corner = |v: usize, f: u32| -> Option<usize> {
        vf.row(v).binary_search(&f).ok().map(|i| offsets[v] + i)
    };
    for e in &topology.edges {
        if e.face_count > 2 {
            bad[e.lo as usize] = true;
            bad[e.hi as usize] = true;
            continue;
        }
        if e.face_count != 2 {
            continue;
        }
        for v in [e.lo as usize, e.hi as usize] {
            if let (Some(a), Some(b)) = (corner(v, e.faces[0]), corner(v, e.faces[1])) {
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                if ra != rb {
                    parent[ra] = rb;
                    merges[v] += 1;
                }
            }
        }
    }
    (0..nv)
        .map(|v| {
            let d = vf.row(v).len();
            bad[v] || (d > 0 && d - merges[v] > 1)
        })
        .collect()
}
