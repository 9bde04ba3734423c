//! Non-manifold vertices by their fans, whatever the winding.
//!
//! A vertex's incident faces fall into *fans*: two faces are in one fan when they share an
//! edge `(v, w)` contained in exactly two faces. A vertex is manifold when its faces form one
//! fan (a disc, or a half-disc on the boundary) and it lies on no edge of more than two faces.
//! Unlike [`super::Topology::manifold_vertex`], which also needs the fan's faces wound
//! coherently to order the one-ring, this is a property of the faces alone: the seam of a
//! Möbius strip is manifold here.
//!
//! [`split_fans`] gives each fan of a non-manifold vertex a vertex of its own, so that an
//! estimator sees each sheet that meets there as a surface of its own.

use super::{Topology, TriMesh};

/// The fans of every vertex: a union-find over the face corners `(v, f)`, indexed by the
/// corner's position in the vertex -> face table, with two corners of `v` merged when their
/// faces share an edge of `v` contained in exactly two faces; and per vertex whether it lies on
/// an edge of more than two faces.
struct Fans {
    /// Start of each vertex's corners in the vertex -> face table (`#V + 1` entries).
    offsets: Vec<usize>,
    /// Union-find parents of the corners.
    parent: Vec<usize>,
    /// Per vertex: on an edge contained in more than two faces.
    on_crowded_edge: Vec<bool>,
    /// Per vertex: its number of fans.
    count: Vec<usize>,
}

fn find(p: &mut [usize], mut x: usize) -> usize {
    while p[x] != x {
        p[x] = p[p[x]];
        x = p[x];
    }
    x
}

impl Fans {
    fn new(mesh: &TriMesh, topology: &Topology) -> Self {
        let nv = mesh.vertex_count();
        let vf = &topology.vertex_faces;
        let mut offsets = Vec::with_capacity(nv + 1);
        let mut total = 0usize;
        for v in 0..nv {
            offsets.push(total);
            total += vf.row(v).len();
        }
        offsets.push(total);
        let mut parent: Vec<usize> = (0..total).collect();
        let mut merges = vec![0usize; nv];
        let mut on_crowded_edge = vec![false; nv];
        let corner = |v: usize, f: u32| -> Option<usize> {
            vf.row(v).binary_search(&f).ok().map(|i| offsets[v] + i)
        };
        for e in &topology.edges {
            if e.face_count > 2 {
                on_crowded_edge[e.lo as usize] = true;
                on_crowded_edge[e.hi as usize] = true;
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
        let count = (0..nv).map(|v| vf.row(v).len() - merges[v]).collect();
        Self {
            offsets,
            parent,
            on_crowded_edge,
            count,
        }
    }

    fn non_manifold(&self) -> Vec<bool> {
        self.count
            .iter()
            .zip(&self.on_crowded_edge)
            .map(|(&c, &e)| e || c > 1)
            .collect()
    }
}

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
    Fans::new(mesh, topology).non_manifold()
}

/// A mesh whose vertices of several fans are split, one vertex per fan, so that every sheet
/// meeting at a vertex is a surface of its own ([`split_fans`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FanSplit {
    /// The split mesh: the input's vertices at their indices, each keeping its largest fan,
    /// then one copy per further fan; faces in the input's order, each corner pointing at the
    /// vertex of its fan.
    pub mesh: TriMesh,
    /// Per vertex of the split mesh: the input vertex it is a copy of (`origin[v] = v` for
    /// the input's own indices).
    pub origin: Vec<u32>,
    /// Per input vertex: it is non-manifold ([`non_manifold_vertices`]).
    pub non_manifold: Vec<bool>,
}

impl FanSplit {
    /// The number of input vertices (the split mesh's first vertices).
    pub fn input_vertices(&self) -> usize {
        self.non_manifold.len()
    }
}

/// Splits every vertex whose faces form several fans into one vertex per fan; `None` when no
/// vertex has more than one fan (the mesh is its own split).
///
/// The rule: two faces of a vertex are in one fan when they share an edge of the vertex that
/// is contained in exactly two faces, so the sheets that meet at a vertex (two cones at their
/// apex) or on an edge of more than two faces (pages of a book on its spine) fall into separate
/// fans. The fan of the largest area keeps the vertex's index (ties: the fan of the
/// lowest-numbered face), the others get new vertices at the same position, numbered after the
/// input's in the order of the vertices and then of their fans' lowest face. The split mesh
/// then has at most two faces on every edge whose endpoints were split, and each copy's
/// neighbourhood is its own sheet. A vertex on an edge of more than two faces whose faces are
/// still one fan (joined round the vertex by other edges) is not split and stays non-manifold
/// ([`FanSplit::non_manifold`]).
///
/// ```
/// use curvest::geometry::{fans::split_fans, Point3, Topology, TriMesh};
/// // A bow tie: the larger triangle keeps vertex 0, the smaller gets vertex 5.
/// let p = vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(1., 1., 0.),
///              Point3::new(-2., 0., 0.), Point3::new(-2., -2., 0.)];
/// let m = TriMesh::new(p, vec![[0, 1, 2], [0, 3, 4]]).unwrap();
/// let s = split_fans(&m, &Topology::new(&m)).unwrap();
/// assert_eq!(s.mesh.triangles, vec![[5, 1, 2], [0, 3, 4]]);
/// assert_eq!(s.origin, vec![0, 1, 2, 3, 4, 0]);
/// ```
pub fn split_fans(mesh: &TriMesh, topology: &Topology) -> Option<FanSplit> {
    let mut fans = Fans::new(mesh, topology);
    if fans.count.iter().all(|&c| c <= 1) {
        return None;
    }
    let nv = mesh.vertex_count();
    let vf = &topology.vertex_faces;
    let area = |f: u32| {
        let [a, b, c] = mesh.triangles[f as usize].map(|i| mesh.positions[i as usize]);
        (b - a).cross(&(c - a)).norm()
    };
    let mut positions = mesh.positions.clone();
    let mut origin: Vec<u32> = (0..nv as u32).collect();
    // The corners whose fan does not keep its vertex's index: (face, input vertex, new vertex).
    let mut moved: Vec<(u32, u32, u32)> = Vec::new();
    // Per vertex of several fans: its corners as (fan root, face), grouped by root into
    // (root, area, lowest face, index).
    let mut corners: Vec<(usize, u32)> = Vec::new();
    let mut groups: Vec<(usize, f64, u32, u32)> = Vec::new();
    for v in 0..nv {
        if fans.count[v] <= 1 {
            continue;
        }
        let lo = fans.offsets[v];
        corners.clear();
        for (c, &f) in (lo..).zip(vf.row(v)) {
            corners.push((find(&mut fans.parent, c), f));
        }
        corners.sort_unstable();
        groups.clear();
        for &(r, f) in &corners {
            match groups.last_mut() {
                Some(g) if g.0 == r => {
                    g.1 += area(f);
                    g.2 = g.2.min(f);
                }
                _ => groups.push((r, area(f), f, 0)),
            }
        }
        // The largest area keeps `v` (ties: the lowest face); the others are numbered by
        // their lowest face.
        let keep = groups.iter().enumerate().fold(0, |best, (i, g)| {
            let b = &groups[best];
            if g.1 > b.1 || (g.1 == b.1 && g.2 < b.2) {
                i
            } else {
                best
            }
        });
        let mut order: Vec<usize> = (0..groups.len()).filter(|&i| i != keep).collect();
        order.sort_unstable_by_key(|&i| groups[i].2);
        groups[keep].3 = v as u32;
        for i in order {
            groups[i].3 = positions.len() as u32;
            positions.push(mesh.positions[v]);
            origin.push(v as u32);
        }
        for &(r, f) in &corners {
            let g = &groups[groups.partition_point(|g| g.0 < r)];
            if g.3 != v as u32 {
                moved.push((f, v as u32, g.3));
            }
        }
    }
    let mut triangles = mesh.triangles.clone();
    for (f, v, w) in moved {
        for corner in triangles[f as usize].iter_mut() {
            if *corner == v {
                *corner = w;
            }
        }
    }
    let non_manifold = fans.non_manifold();
    Some(FanSplit {
        mesh: TriMesh {
            positions,
            triangles,
        },
        origin,
        non_manifold,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point3;

    /// A square pyramid without its base (4 faces round `apex`), its base corners at distance
    /// `size` and height `size`, opening up (`up`) or down, appended to `p` and `t`.
    fn pyramid(apex: u32, up: bool, size: f64, p: &mut Vec<Point3>, t: &mut Vec<[u32; 3]>) {
        let first = p.len() as u32;
        let z = if up { 1.0 } else { -1.0 };
        for (x, y) in [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)] {
            p.push(Point3::new(size * x, size * y, size * z));
        }
        for i in 0..4 {
            let (a, b) = (first + i, first + (i + 1) % 4);
            t.push(if up { [apex, a, b] } else { [apex, b, a] });
        }
    }

    #[test]
    fn a_manifold_mesh_is_not_split() {
        let (mut p, mut t) = (vec![Point3::origin()], Vec::new());
        pyramid(0, true, 1.0, &mut p, &mut t);
        let m = TriMesh::new(p, t).unwrap();
        assert!(split_fans(&m, &Topology::new(&m)).is_none());
    }

    #[test]
    fn the_largest_fan_keeps_the_vertex_and_the_split_is_manifold() {
        // Three pyramids on one apex: sizes 1, 3, 2; the second keeps vertex 0.
        let (mut p, mut t) = (vec![Point3::origin()], Vec::new());
        pyramid(0, true, 1.0, &mut p, &mut t);
        pyramid(0, false, 3.0, &mut p, &mut t);
        pyramid(0, true, 2.0, &mut p, &mut t);
        let m = TriMesh::new(p, t).unwrap();
        let topology = Topology::new(&m);
        let s = split_fans(&m, &topology).unwrap();
        assert_eq!(s.non_manifold, non_manifold_vertices(&m, &topology));
        assert!(s.non_manifold[0] && s.non_manifold[1..].iter().all(|&b| !b));
        // Copies in the order of their fans' lowest face: the first pyramid's, then the third's.
        assert_eq!(s.mesh.vertex_count(), m.vertex_count() + 2);
        assert_eq!(&s.origin[m.vertex_count()..], &[0, 0]);
        for (f, tri) in s.mesh.triangles.iter().enumerate() {
            let want = match f / 4 {
                0 => 13,
                1 => 0,
                _ => 14,
            };
            assert_eq!(tri[0], want, "face {f}");
            assert_eq!(tri[1..], m.triangles[f][1..], "face {f}");
        }
        assert_eq!(s.mesh.positions[13], m.positions[0]);
        let split_topology = Topology::new(&s.mesh);
        assert!(non_manifold_vertices(&s.mesh, &split_topology)
            .iter()
            .all(|&b| !b));
        assert_eq!(split_topology.component_count, 3);
    }
}
