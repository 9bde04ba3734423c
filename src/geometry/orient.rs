//! Coherent orientation of a triangle mesh's faces.
//!
//! Files in the wild often wind some faces one way and some the other (CGAL's
//! `blobby-shuffled.off` reverses about half of `blobby.off`'s faces). Every estimator reads the
//! vertex normal from the winding, so an incoherent winding flips the sign of the curvature from
//! face to face. [`orient`] repairs it before estimation:
//!
//! 1. The faces are grouped into *components*, connected through *manifold edges* (edges shared
//!    by exactly two faces); faces with a repeated vertex index take no part.
//! 2. Each component is traversed breadth-first from its first face, which keeps its winding.
//!    Across a manifold edge `(a, b)` two coherent faces traverse the edge in opposite
//!    directions (one has `a -> b`, the other `b -> a`); a neighbour that traverses it in the
//!    same direction is reversed. The traversal's tree fixes every face's winding; an edge
//!    outside the tree whose two faces still disagree closes a cycle with an odd number of
//!    reversals, which only a non-orientable surface has (a Möbius strip, a Klein bottle). Such
//!    an edge is a *seam* edge and the component is non-orientable.
//! 3. An orientable *closed* component (every face has three manifold neighbours) is turned
//!    outward: its signed volume `V = 1/6 sum_f (a - o) . ((b - o) x (c - o))` (divergence
//!    theorem; `o` any point, here a vertex of the component) is positive exactly when the
//!    faces wind counter-clockwise seen from outside (DESIGN.md §1), so the component is
//!    reversed where `V < 0`. Where `|V|` is within the rounding bound of the sum (a surface
//!    folded onto itself encloses no volume), the rule of open components applies.
//! 4. Any other component (open, or non-orientable) follows the majority of the input's
//!    winding: it is reversed as a whole when that keeps more of its faces as the file wound
//!    them (ties keep the first face's winding).
//!
//! On a non-orientable component no global orientation exists. Away from the seam every
//! vertex's neighbourhood is coherent after step 2; at a seam vertex its own fan is oriented
//! locally ([`local_fan_normal`]). The curvature's sign there has no global meaning, and the
//! command line flags every vertex of such a component
//! ([`crate::field::Status::NonOrientable`]).
//!
//! Cost: `O(#F)` time and memory past the [`Topology`].

use super::{Point3, Topology, TriMesh, Vec3};
use std::borrow::Cow;
use std::collections::VecDeque;
use std::fmt;

/// What [`orient`] did, counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OrientationReport {
    /// Components of faces connected through manifold edges.
    pub components: usize,
    /// Of those, closed ones (every face has three manifold neighbours).
    pub closed_components: usize,
    /// Non-orientable components (with at least one seam edge).
    pub non_orientable_components: usize,
    /// Edges whose two faces cannot be made coherent (on non-orientable components).
    pub seam_edges: usize,
    /// Faces whose winding was reversed.
    pub faces_flipped: usize,
}

impl fmt::Display for OrientationReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} face{} flipped over {} component{} ({} closed, turned outward; the others follow \
             the majority of the file's winding); {} non-orientable",
            self.faces_flipped,
            if self.faces_flipped == 1 { "" } else { "s" },
            self.components,
            if self.components == 1 { "" } else { "s" },
            self.closed_components,
            self.non_orientable_components,
        )
    }
}

/// The result of [`orient`]: the coherently wound mesh and what was done.
#[derive(Clone, Debug)]
pub struct Oriented<'m> {
    /// The input mesh with some faces reversed (`(a, b, c) -> (a, c, b)`); positions, vertex
    /// order and face order are unchanged. Borrowed from the input when no face is reversed
    /// (a coherent input is not copied).
    pub mesh: Cow<'m, TriMesh>,
    /// The counts.
    pub report: OrientationReport,
    /// Per vertex: it belongs to a face of a non-orientable component.
    pub non_orientable_vertex: Vec<bool>,
    /// Per vertex: it lies on a seam edge (its fan is oriented locally, see
    /// [`local_fan_normal`]).
    pub seam_vertex: Vec<bool>,
}

/// Whether face `t` traverses the directed edge `a -> b`.
fn traverses(t: [u32; 3], a: u32, b: u32) -> bool {
    (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b)
}

fn is_proper(t: [u32; 3]) -> bool {
    t[0] != t[1] && t[1] != t[2] && t[0] != t[2]
}

/// Face adjacency through manifold edges, in CSR form: for face `f`, the entries
/// `items[offsets[f]..offsets[f + 1]]` are `(g, same)`, `g` a face sharing a manifold edge with
/// `f` and `same` whether the two traverse it in the same direction in the input.
struct FaceAdjacency {
    offsets: Vec<usize>,
    items: Vec<(u32, bool)>,
}

impl FaceAdjacency {
    fn new(mesh: &TriMesh, topology: &Topology) -> Self {
        let nf = mesh.face_count();
        let manifold = || topology.edges.iter().filter(|e| e.face_count == 2);
        let mut degree = vec![0usize; nf + 1];
        for e in manifold() {
            degree[e.faces[0] as usize] += 1;
            degree[e.faces[1] as usize] += 1;
        }
        let mut offsets = Vec::with_capacity(nf + 1);
        let mut acc = 0;
        for d in &degree[..nf] {
            offsets.push(acc);
            acc += d;
        }
        offsets.push(acc);
        let mut fill = offsets.clone();
        let mut items = vec![(0u32, false); acc];
        for e in manifold() {
            let [f, g] = e.faces;
            let tf = mesh.triangles[f as usize];
            let tg = mesh.triangles[g as usize];
            let same = traverses(tf, e.lo, e.hi) == traverses(tg, e.lo, e.hi);
            items[fill[f as usize]] = (g, same);
            fill[f as usize] += 1;
            items[fill[g as usize]] = (f, same);
            fill[g as usize] += 1;
        }
        Self { offsets, items }
    }

    fn row(&self, f: usize) -> &[(u32, bool)] {
        &self.items[self.offsets[f]..self.offsets[f + 1]]
    }
}

/// Orients `mesh` coherently (see the module documentation for the rule); `topology` must be
/// `Topology::new(mesh)`.
///
/// ```
/// use curvest::geometry::{orient::orient, Point3, Topology, TriMesh};
/// // A tetrahedron wound outward, then with one face reversed.
/// let p = vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.),
///              Point3::new(0., 0., 1.)];
/// let good = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
/// let mut bad = good.clone();
/// bad[2] = [1, 3, 2];
/// let m = TriMesh::new(p, bad).unwrap();
/// let o = orient(&m, &Topology::new(&m));
/// assert_eq!(o.mesh.triangles, good);
/// assert_eq!(o.report.faces_flipped, 1);
/// assert_eq!(o.report.closed_components, 1);
/// ```
pub fn orient<'m>(mesh: &'m TriMesh, topology: &Topology) -> Oriented<'m> {
    let nf = mesh.face_count();
    let nv = mesh.vertex_count();
    let adjacency = FaceAdjacency::new(mesh, topology);
    // Per face: None (not reached yet) or Some(reverse it).
    let mut reverse: Vec<Option<bool>> = vec![None; nf];
    let mut report = OrientationReport::default();
    let mut non_orientable_vertex = vec![false; nv];
    let mut seam_vertex = vec![false; nv];
    let mut queue = VecDeque::new();
    let mut members: Vec<u32> = Vec::new();
    for seed in 0..nf {
        if reverse[seed].is_some() || !is_proper(mesh.triangles[seed]) {
            continue;
        }
        members.clear();
        reverse[seed] = Some(false);
        queue.push_back(seed as u32);
        let mut closed = true;
        let mut seams = 0;
        while let Some(f) = queue.pop_front() {
            let f = f as usize;
            members.push(f as u32);
            let rf = reverse[f] == Some(true);
            let row = adjacency.row(f);
            if row.len() < 3 {
                closed = false;
            }
            for &(g, same) in row {
                // Coherent across the edge when the two traverse it in opposite directions
                // after reversal: rf xor rg must equal `same`.
                let want = rf ^ same;
                match reverse[g as usize] {
                    None => {
                        reverse[g as usize] = Some(want);
                        queue.push_back(g);
                    }
                    Some(rg) if rg != want && (f as u32) < g => {
                        seams += 1;
                        let (tf, tg) = (mesh.triangles[f], mesh.triangles[g as usize]);
                        for v in tf.iter().filter(|v| tg.contains(v)) {
                            seam_vertex[*v as usize] = true;
                        }
                    }
                    Some(_) => {}
                }
            }
        }
        report.components += 1;
        let reversed = members
            .iter()
            .filter(|&&f| reverse[f as usize] == Some(true))
            .count();
        let mut flip_all = None;
        if seams > 0 {
            report.non_orientable_components += 1;
            report.seam_edges += seams;
            for &f in &members {
                for v in mesh.triangles[f as usize] {
                    non_orientable_vertex[v as usize] = true;
                }
            }
        } else if closed {
            report.closed_components += 1;
            flip_all = outward(mesh, &members, &reverse);
        }
        // Majority of the input's winding: reverse the whole component when that leaves more
        // faces as the file wound them.
        let flip_all = flip_all.unwrap_or(2 * reversed > members.len());
        if flip_all {
            for &f in &members {
                let r = &mut reverse[f as usize];
                *r = r.map(|b| !b);
            }
        }
    }
    let flips = reverse.iter().filter(|r| **r == Some(true)).count();
    report.faces_flipped = flips;
    let mesh = if flips == 0 {
        Cow::Borrowed(mesh)
    } else {
        let mut triangles = mesh.triangles.clone();
        for (t, r) in triangles.iter_mut().zip(&reverse) {
            if *r == Some(true) {
                t.swap(1, 2);
            }
        }
        Cow::Owned(TriMesh {
            positions: mesh.positions.clone(),
            triangles,
        })
    };
    Oriented {
        mesh,
        report,
        non_orientable_vertex,
        seam_vertex,
    }
}

/// For a coherent closed component: `Some(true)` where its signed volume (with the faces as
/// `reverse` leaves them) is negative, `Some(false)` where positive, `None` where `|V|` is
/// within rounding of zero or not finite.
///
/// Rounding bound: each triple product carries a relative error of a few `eps` and the sum of
/// `m` terms adds `m eps` of `sum |term|`; `|V| <= 4 (m + 3) eps sum |term|` is treated as zero.
fn outward(mesh: &TriMesh, members: &[u32], reverse: &[Option<bool>]) -> Option<bool> {
    let o: Point3 = mesh.positions[mesh.triangles[members[0] as usize][0] as usize];
    let (mut v, mut abs) = (0.0f64, 0.0f64);
    for &f in members {
        let [a, b, c] = mesh.corners(f as usize);
        let mut t = (a - o).dot(&(b - o).cross(&(c - o)));
        if reverse[f as usize] == Some(true) {
            t = -t;
        }
        v += t;
        abs += t.abs();
    }
    let bound = 4.0 * (members.len() as f64 + 3.0) * f64::EPSILON * abs;
    (v.is_finite() && abs.is_finite() && v.abs() > bound).then_some(v < 0.0)
}

/// The area-weighted normal of vertex `v` with its own fan of faces oriented locally: the
/// first incident face keeps its winding and the others follow it across the edges `(v, w)`
/// that two of them share. This is the orientation a surface has near `v` even where no global
/// one exists (beside the seam of a Möbius strip). Zero where the fan has no area. Its sign is
/// that of the first incident face; callers that hold another normal align it by sign.
pub fn local_fan_normal(mesh: &TriMesh, topology: &Topology, v: usize) -> Vec3 {
    let faces = topology.vertex_faces.row(v);
    if faces.is_empty() {
        return Vec3::zeros();
    }
    let mut sign: Vec<Option<f64>> = vec![None; faces.len()];
    sign[0] = Some(1.0);
    let mut stack = vec![0usize];
    let v = v as u32;
    while let Some(i) = stack.pop() {
        let ti = mesh.triangles[faces[i] as usize];
        let si = sign[i].unwrap_or(1.0);
        for j in 0..faces.len() {
            if sign[j].is_some() {
                continue;
            }
            let tj = mesh.triangles[faces[j] as usize];
            let Some(&w) = ti.iter().find(|&&w| w != v && tj.contains(&w)) else {
                continue;
            };
            let same = traverses(ti, v, w) == traverses(tj, v, w);
            sign[j] = Some(if same { -si } else { si });
            stack.push(j);
        }
    }
    let n: Vec3 = faces
        .iter()
        .zip(&sign)
        .map(|(&f, s)| mesh.face_cross(f as usize) * s.unwrap_or(0.0))
        .sum();
    let len = n.norm();
    if len > 0.0 && len.is_finite() {
        n / len
    } else {
        Vec3::zeros()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An open strip of `n` quads (two triangles each) along x, wound +z.
    fn strip(n: u32) -> TriMesh {
        let mut p = Vec::new();
        for i in 0..=n {
            p.push(Point3::new(i as f64, 0.0, 0.0));
            p.push(Point3::new(i as f64, 1.0, 0.0));
        }
        let mut t = Vec::new();
        for i in 0..n {
            let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
        TriMesh::new(p, t).unwrap()
    }

    #[test]
    fn coherent_input_is_left_alone() {
        let m = strip(4);
        let o = orient(&m, &Topology::new(&m));
        assert_eq!(*o.mesh, m);
        assert!(matches!(o.mesh, std::borrow::Cow::Borrowed(_)), "no copy");
        assert_eq!(o.report.faces_flipped, 0);
        assert_eq!(o.report.components, 1);
        assert_eq!(o.report.closed_components, 0);
    }

    #[test]
    fn open_component_follows_the_majority() {
        let m = strip(4);
        // Reverse the first three of eight faces: the traversal starts at face 0, so it keeps
        // their winding and reverses the other five; the majority rule turns that around.
        let mut t = m.triangles.clone();
        for x in t.iter_mut().take(3) {
            x.swap(1, 2);
        }
        let bad = TriMesh::new(m.positions.clone(), t).unwrap();
        let o = orient(&bad, &Topology::new(&bad));
        assert_eq!(*o.mesh, m);
        assert_eq!(o.report.faces_flipped, 3);
    }

    #[test]
    fn lone_degenerate_faces_take_no_part() {
        let mut m = strip(1);
        m.triangles.push([0, 0, 1]);
        let o = orient(&m, &Topology::new(&m));
        assert_eq!(o.report.components, 1);
        assert_eq!(o.mesh.triangles[2], [0, 0, 1]);
    }

    #[test]
    fn local_fan_normal_ignores_the_fans_winding() {
        let m = strip(2);
        let topo = Topology::new(&m);
        // Vertex 2 (x = 1, y = 0) has three faces; reverse one of them.
        let mut bad = m.clone();
        bad.triangles[1].swap(1, 2);
        let n = local_fan_normal(&bad, &Topology::new(&bad), 2);
        let good = local_fan_normal(&m, &topo, 2);
        assert!((n.dot(&good).abs() - 1.0).abs() < 1e-15, "{n} {good}");
    }
}
