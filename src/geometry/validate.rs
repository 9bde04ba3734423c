//! A validation report for meshes and point clouds: what is wrong or unusual in the input,
//! counted, so that a user knows what an estimator will meet.

use super::{Point3, PointCloud, Topology, TriMesh};
use std::fmt;

/// Triangle shape statistics over the faces with three distinct, finite corners and non-zero
/// area.
///
/// * Angles: each corner's angle `atan2(|e1 x e2|, e1 . e2)` (accurate near 0 and 180 degrees),
///   in degrees.
/// * Aspect ratio: `l_max (l_a + l_b + l_c) / (4 sqrt(3) A)`, with `l_max` the longest edge,
///   `l_a + l_b + l_c` the perimeter and `A` the area. It is `l_max / (2 sqrt(3) r)` with `r` the
///   inradius (`r = 2A / perimeter`): 1 for an equilateral triangle, growing without bound as a
///   triangle degenerates into a needle or a cap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleQuality {
    /// Faces measured.
    pub faces: usize,
    /// Smallest corner angle over all measured faces, degrees.
    pub min_angle_deg: f64,
    /// Largest corner angle, degrees.
    pub max_angle_deg: f64,
    /// Largest aspect ratio.
    pub max_aspect_ratio: f64,
    /// Mean aspect ratio.
    pub mean_aspect_ratio: f64,
}

/// Counts of the defects and features of a triangle mesh. Computed by [`validate_mesh`].
#[derive(Clone, Debug, PartialEq)]
pub struct ValidationReport {
    /// Number of vertices.
    pub vertices: usize,
    /// Number of faces.
    pub faces: usize,
    /// Faces with a repeated vertex index (`(a, a, b)`).
    pub repeated_index_faces: usize,
    /// Faces with distinct indices but zero area up to rounding:
    /// `|e1 x e2| <= 8 eps l_max^2`, `eps` the machine epsilon and `l_max` the longest edge
    /// (a cross product of vectors of length `l` carries a rounding error of a few `eps l^2`).
    pub zero_area_faces: usize,
    /// Vertices whose position (bit pattern, with `-0.0 = 0.0`) equals that of a vertex with a
    /// smaller index.
    pub duplicate_positions: usize,
    /// Vertices that no face uses.
    pub unreferenced_vertices: usize,
    /// Vertices with a NaN or infinite coordinate.
    pub non_finite_vertices: usize,
    /// Edges shared by more than two faces.
    pub non_manifold_edges: usize,
    /// Used vertices whose faces do not form one fan (disc or half-disc), or that lie on a
    /// non-manifold edge ([`super::fans::non_manifold_vertices`]: whatever the winding; the
    /// faces' winding is counted in [`ValidationReport::inconsistent_edges`]).
    pub non_manifold_vertices: usize,
    /// Edges shared by two faces that traverse it in the same direction (neighbouring faces
    /// with inconsistent orientation).
    pub inconsistent_edges: usize,
    /// Edges in exactly one face.
    pub boundary_edges: usize,
    /// Connected components of the graph of boundary edges (each a loop where the boundary is
    /// manifold).
    pub boundary_loops: usize,
    /// Connected components of the faces (edge-connected; isolated vertices not counted).
    pub components: usize,
    /// Triangle shape statistics; `None` if no face can be measured.
    pub quality: Option<TriangleQuality>,
    /// Axis-aligned bounding box of the finite positions (`None` if there is none).
    pub bounds: Option<(Point3, Point3)>,
    /// Median edge length over measured faces (each face's three edges); 0 if none.
    pub median_edge_length: f64,
}

impl ValidationReport {
    /// Whether the mesh has none of the defects counted (degenerate faces, duplicates,
    /// unreferenced or non-finite vertices, non-manifold or inconsistent elements).
    pub fn is_clean(&self) -> bool {
        self.repeated_index_faces == 0
            && self.zero_area_faces == 0
            && self.duplicate_positions == 0
            && self.unreferenced_vertices == 0
            && self.non_finite_vertices == 0
            && self.non_manifold_edges == 0
            && self.non_manifold_vertices == 0
            && self.inconsistent_edges == 0
    }
}

/// Counts vertices whose bit pattern equals an earlier one's (`-0.0` and `0.0` equal), by
/// sorting indices by position bits: `O(n log n)`, `8 n` bytes of scratch.
fn duplicate_positions(positions: &[Point3]) -> usize {
    let key = |p: &Point3| {
        // Adding 0.0 turns -0.0 into +0.0 and leaves every other value as is.
        [
            (p.x + 0.0).to_bits(),
            (p.y + 0.0).to_bits(),
            (p.z + 0.0).to_bits(),
        ]
    };
    let mut order: Vec<u32> = (0..positions.len() as u32).collect();
    order.sort_unstable_by_key(|&i| key(&positions[i as usize]));
    order
        .windows(2)
        .filter(|w| key(&positions[w[0] as usize]) == key(&positions[w[1] as usize]))
        .count()
}

fn bounds(positions: &[Point3]) -> Option<(Point3, Point3)> {
    let mut it = positions.iter().filter(|p| p.iter().all(|x| x.is_finite()));
    let first = *it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p))))
}

/// Validates a mesh with its (already computed) topology.
///
/// ```
/// use curvest::geometry::{validate::validate_mesh, Point3, Topology, TriMesh};
/// let m = TriMesh::new(
///     vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.), Point3::new(9., 9., 9.)],
///     vec![[0, 1, 2]],
/// ).unwrap();
/// let r = validate_mesh(&m, &Topology::new(&m));
/// assert_eq!(r.unreferenced_vertices, 1);
/// assert_eq!(r.boundary_loops, 1);
/// println!("{r}");
/// ```
pub fn validate_mesh(mesh: &TriMesh, topology: &Topology) -> ValidationReport {
    let nv = mesh.vertex_count();
    let mut repeated = 0;
    let mut zero_area = 0;
    let mut used = vec![false; nv];
    let mut q = TriangleQuality {
        faces: 0,
        min_angle_deg: f64::INFINITY,
        max_angle_deg: 0.0,
        max_aspect_ratio: 0.0,
        mean_aspect_ratio: 0.0,
    };
    let mut aspect_sum = 0.0;
    let mut lengths: Vec<f64> = Vec::with_capacity(3 * mesh.face_count());
    for (f, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            used[v as usize] = true;
        }
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            repeated += 1;
            continue;
        }
        let c = mesh.corners(f);
        if !c.iter().all(|p| p.iter().all(|x| x.is_finite())) {
            continue;
        }
        let e = [c[1] - c[0], c[2] - c[1], c[0] - c[2]];
        let l = [e[0].norm(), e[1].norm(), e[2].norm()];
        let lmax = l[0].max(l[1]).max(l[2]);
        let cross = e[0].cross(&e[1]).norm();
        if cross <= 8.0 * f64::EPSILON * lmax * lmax {
            zero_area += 1;
            continue;
        }
        lengths.extend(l);
        let area = 0.5 * cross;
        let aspect = lmax * (l[0] + l[1] + l[2]) / (4.0 * 3f64.sqrt() * area);
        for k in 0..3 {
            // angle at corner k between the edges to the next and previous corners
            let a = c[(k + 1) % 3] - c[k];
            let b = c[(k + 2) % 3] - c[k];
            let ang = a.cross(&b).norm().atan2(a.dot(&b)).to_degrees();
            q.min_angle_deg = q.min_angle_deg.min(ang);
            q.max_angle_deg = q.max_angle_deg.max(ang);
        }
        q.max_aspect_ratio = q.max_aspect_ratio.max(aspect);
        aspect_sum += aspect;
        q.faces += 1;
    }
    let quality = (q.faces > 0).then(|| TriangleQuality {
        mean_aspect_ratio: aspect_sum / q.faces as f64,
        ..q
    });
    let unreferenced = used.iter().filter(|&&u| !u).count();
    // The rule of `estimate` ([`super::fans`]): whatever the winding, so that an inconsistently
    // wound manifold mesh is not reported as non-manifold (its inconsistent edges are counted
    // below).
    let non_manifold_vertices = super::fans::non_manifold_vertices(mesh, topology)
        .iter()
        .zip(&used)
        .filter(|&(&bad, &u)| bad && u)
        .count();

    // Boundary loops: components of the boundary-edge graph (union-find over its vertices).
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let mut boundary_edges = 0;
    let mut on_boundary = vec![false; nv];
    for e in topology.boundary_edges() {
        boundary_edges += 1;
        on_boundary[e.lo as usize] = true;
        on_boundary[e.hi as usize] = true;
        let (a, b) = (find(&mut parent, e.lo), find(&mut parent, e.hi));
        if a != b {
            parent[a.max(b) as usize] = a.min(b);
        }
    }
    let boundary_loops = (0..nv as u32)
        .filter(|&v| on_boundary[v as usize] && find(&mut parent, v) == v)
        .count();

    // Face components: topology components minus vertices in no proper face.
    let isolated = (0..nv)
        .filter(|&v| topology.vertex_faces.row(v).is_empty())
        .count();
    ValidationReport {
        vertices: nv,
        faces: mesh.face_count(),
        repeated_index_faces: repeated,
        zero_area_faces: zero_area,
        duplicate_positions: duplicate_positions(&mesh.positions),
        unreferenced_vertices: unreferenced,
        non_finite_vertices: mesh
            .positions
            .iter()
            .filter(|p| !p.iter().all(|x| x.is_finite()))
            .count(),
        non_manifold_edges: topology.non_manifold_edge_count(),
        non_manifold_vertices,
        inconsistent_edges: topology.inconsistent_edges,
        boundary_edges,
        boundary_loops,
        components: topology.component_count - isolated,
        quality,
        bounds: bounds(&mesh.positions),
        median_edge_length: super::median_in_place(&mut lengths).unwrap_or(0.0),
    }
}

fn fmt_bounds(f: &mut fmt::Formatter<'_>, b: &Option<(Point3, Point3)>) -> fmt::Result {
    match b {
        Some((lo, hi)) => writeln!(
            f,
            "  bounding box           [{}, {}] x [{}, {}] x [{}, {}]",
            lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
        ),
        None => writeln!(f, "  bounding box           none (no finite position)"),
    }
}

impl fmt::Display for ValidationReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let flag = |n: usize| if n > 0 { "  <-" } else { "" };
        writeln!(f, "mesh")?;
        writeln!(f, "  vertices               {}", self.vertices)?;
        writeln!(f, "  faces                  {}", self.faces)?;
        writeln!(f, "  components             {}", self.components)?;
        writeln!(
            f,
            "  boundary edges         {} in {} loops",
            self.boundary_edges, self.boundary_loops
        )?;
        fmt_bounds(f, &self.bounds)?;
        writeln!(f, "  median edge length     {}", self.median_edge_length)?;
        writeln!(f, "defects")?;
        let rows = [
            ("faces with a repeated index", self.repeated_index_faces),
            ("zero-area faces", self.zero_area_faces),
            ("duplicate positions", self.duplicate_positions),
            ("unreferenced vertices", self.unreferenced_vertices),
            ("non-finite vertices", self.non_finite_vertices),
            ("non-manifold edges", self.non_manifold_edges),
            ("non-manifold vertices", self.non_manifold_vertices),
            ("inconsistently oriented edges", self.inconsistent_edges),
        ];
        for (name, n) in rows {
            writeln!(f, "  {name:<30} {n}{}", flag(n))?;
        }
        writeln!(f, "triangle quality")?;
        match &self.quality {
            Some(q) => {
                writeln!(f, "  faces measured         {}", q.faces)?;
                writeln!(
                    f,
                    "  angles                 {:.3} to {:.3} degrees",
                    q.min_angle_deg, q.max_angle_deg
                )?;
                writeln!(
                    f,
                    "  aspect ratio           mean {:.4}, max {:.4} (1 = equilateral)",
                    q.mean_aspect_ratio, q.max_aspect_ratio
                )?;
            }
            None => writeln!(f, "  no measurable face")?,
        }
        Ok(())
    }
}

/// Counts for a point cloud. Computed by [`validate_cloud`].
#[derive(Clone, Debug, PartialEq)]
pub struct CloudReport {
    /// Number of points.
    pub points: usize,
    /// Whether the cloud has normals.
    pub has_normals: bool,
    /// Normals that are zero or not finite (0 without normals).
    pub bad_normals: usize,
    /// Points whose position equals that of a point with a smaller index.
    pub duplicate_positions: usize,
    /// Points with a NaN or infinite coordinate.
    pub non_finite_points: usize,
    /// Bounding box of the finite positions.
    pub bounds: Option<(Point3, Point3)>,
}

/// Validates a point cloud.
pub fn validate_cloud(cloud: &PointCloud) -> CloudReport {
    CloudReport {
        points: cloud.len(),
        has_normals: cloud.normals.is_some(),
        bad_normals: cloud.normals.as_ref().map_or(0, |n| {
            n.iter()
                .filter(|v| !(v.iter().all(|x| x.is_finite()) && v.norm() > 0.0))
                .count()
        }),
        duplicate_positions: duplicate_positions(&cloud.positions),
        non_finite_points: cloud
            .positions
            .iter()
            .filter(|p| !p.iter().all(|x| x.is_finite()))
            .count(),
        bounds: bounds(&cloud.positions),
    }
}

impl fmt::Display for CloudReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "point cloud")?;
        writeln!(f, "  points                 {}", self.points)?;
        writeln!(
            f,
            "  normals                {}",
            if self.has_normals { "yes" } else { "no" }
        )?;
        fmt_bounds(f, &self.bounds)?;
        writeln!(f, "defects")?;
        writeln!(f, "  zero or non-finite normals     {}", self.bad_normals)?;
        writeln!(
            f,
            "  duplicate positions            {}",
            self.duplicate_positions
        )?;
        writeln!(
            f,
            "  non-finite points              {}",
            self.non_finite_points
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64, z: f64) -> Point3 {
        Point3::new(x, y, z)
    }

    fn report(positions: Vec<Point3>, triangles: Vec<[u32; 3]>) -> ValidationReport {
        let m = TriMesh::new(positions, triangles).unwrap();
        validate_mesh(&m, &Topology::new(&m))
    }

    /// A closed octahedron with one face reversed is manifold: its winding shows in the
    /// inconsistent edges (the reversed face's three), not in the non-manifold vertices.
    #[test]
    fn a_reversed_face_is_an_inconsistency_not_a_non_manifold_vertex() {
        let p = |x, y, z| Point3::new(x, y, z);
        let v = vec![
            p(1., 0., 0.),
            p(-1., 0., 0.),
            p(0., 1., 0.),
            p(0., -1., 0.),
            p(0., 0., 1.),
            p(0., 0., -1.),
        ];
        let mut t = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        assert_eq!(report(v.clone(), t.clone()).inconsistent_edges, 0);
        t[0] = [0, 4, 2];
        let r = report(v, t);
        assert_eq!(r.inconsistent_edges, 3);
        assert_eq!(r.non_manifold_vertices, 0);
        assert_eq!(r.non_manifold_edges, 0);
    }

    /// A closed tetrahedron, outward oriented.
    fn tetra() -> (Vec<Point3>, Vec<[u32; 3]>) {
        (
            vec![p(0., 0., 0.), p(1., 0., 0.), p(0., 1., 0.), p(0., 0., 1.)],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
    }

    #[test]
    fn closed_tetrahedron_is_clean() {
        let (v, t) = tetra();
        let r = report(v, t);
        assert!(r.is_clean(), "{r}");
        assert_eq!((r.vertices, r.faces, r.components), (4, 4, 1));
        assert_eq!((r.boundary_edges, r.boundary_loops), (0, 0));
        let q = r.quality.unwrap();
        // Three right isosceles faces (angles 45, 45, 90) and one equilateral (60).
        assert!((q.min_angle_deg - 45.0).abs() < 1e-12);
        assert!((q.max_angle_deg - 90.0).abs() < 1e-12);
        // Right isosceles with legs 1: l_max = sqrt 2, perimeter 2 + sqrt 2, A = 1/2:
        // aspect = sqrt2 (2 + sqrt2) / (2 sqrt3) = (2 sqrt2 + 2) / (2 sqrt3) = (1 + sqrt2) / sqrt3.
        let right = (1.0 + 2f64.sqrt()) / 3f64.sqrt();
        assert!((q.max_aspect_ratio - right).abs() < 1e-12);
        assert!((q.mean_aspect_ratio - (3.0 * right + 1.0) / 4.0).abs() < 1e-12);
    }

    #[test]
    fn equilateral_aspect_is_one() {
        let r = report(
            vec![p(0., 0., 0.), p(1., 0., 0.), p(0.5, 3f64.sqrt() / 2.0, 0.)],
            vec![[0, 1, 2]],
        );
        let q = r.quality.unwrap();
        assert!((q.max_aspect_ratio - 1.0).abs() < 1e-12);
        assert!((q.min_angle_deg - 60.0).abs() < 1e-12);
        assert_eq!((r.boundary_edges, r.boundary_loops), (3, 1));
    }

    #[test]
    fn degenerate_duplicate_unreferenced_nonfinite() {
        let v = vec![
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(0., 1., 0.),
            p(2., 0., 0.),       // collinear with 0, 1
            p(-0.0, 1., 0.),     // duplicate of 2 (signed zero)
            p(5., 5., 5.),       // unreferenced
            p(f64::NAN, 0., 0.), // non-finite, unreferenced
        ];
        let t = vec![[0, 1, 2], [0, 0, 1], [0, 1, 3]];
        let r = report(v, t);
        assert_eq!(r.repeated_index_faces, 1);
        assert_eq!(r.zero_area_faces, 1);
        assert_eq!(r.duplicate_positions, 1);
        assert_eq!(r.unreferenced_vertices, 3); // 4, 5 and 6
        assert_eq!(r.non_finite_vertices, 1);
        assert_eq!(r.quality.unwrap().faces, 1);
        assert!(!r.is_clean());
        let (lo, hi) = r.bounds.unwrap();
        assert_eq!((lo, hi), (p(0., 0., 0.), p(5., 5., 5.)));
    }

    #[test]
    fn non_manifold_edge_and_vertex() {
        // Three triangles on edge (0, 1), and a bow-tie at vertex 0 with a fourth face.
        let v = vec![
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(0., 1., 0.),
            p(0., -1., 0.),
            p(0., 0., 1.),
            p(-1., -1., -1.),
            p(-1., -2., -1.),
        ];
        let t = vec![[0, 1, 2], [1, 0, 3], [0, 1, 4], [0, 5, 6]];
        let r = report(v, t);
        assert_eq!(r.non_manifold_edges, 1);
        // 0 and 1 lie on the non-manifold edge; 0 is also a bow-tie; others are manifold.
        assert_eq!(r.non_manifold_vertices, 2);
        // One component: the bow-tie face is joined to the rest through vertex 0.
        assert_eq!(r.components, 1);
    }

    #[test]
    fn inconsistent_orientation_counted_and_components() {
        let v = vec![
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(0., 1., 0.),
            p(1., 1., 0.),
            p(5., 0., 0.),
            p(6., 0., 0.),
            p(5., 1., 0.),
        ];
        // faces 0 and 1 both traverse 1 -> 2; a separate triangle forms a second component
        let r = report(v, vec![[0, 1, 2], [1, 2, 3], [4, 5, 6]]);
        assert_eq!(r.inconsistent_edges, 1);
        assert_eq!(r.components, 2);
        assert_eq!(r.boundary_loops, 2);
        assert_eq!(r.boundary_edges, 4 + 3);
    }

    #[test]
    fn two_boundary_loops_of_an_annulus() {
        // A square annulus: outer square 0..4, inner square 4..8, 8 faces.
        let v = vec![
            p(0., 0., 0.),
            p(3., 0., 0.),
            p(3., 3., 0.),
            p(0., 3., 0.),
            p(1., 1., 0.),
            p(2., 1., 0.),
            p(2., 2., 0.),
            p(1., 2., 0.),
        ];
        let mut t = Vec::new();
        for k in 0..4u32 {
            let (o0, o1, i0, i1) = (k, (k + 1) % 4, 4 + k, 4 + (k + 1) % 4);
            t.push([o0, o1, i1]);
            t.push([o0, i1, i0]);
        }
        let r = report(v, t);
        assert!(r.is_clean(), "{r}");
        assert_eq!(
            (r.boundary_edges, r.boundary_loops, r.components),
            (8, 2, 1)
        );
    }

    #[test]
    fn display_names_every_count() {
        let (v, t) = tetra();
        let s = report(v, t).to_string();
        for key in [
            "vertices",
            "faces",
            "components",
            "boundary edges",
            "zero-area faces",
            "duplicate positions",
            "unreferenced vertices",
            "non-finite vertices",
            "non-manifold edges",
            "non-manifold vertices",
            "inconsistently oriented edges",
            "aspect ratio",
            "angles",
        ] {
            assert!(s.contains(key), "missing {key} in\n{s}");
        }
    }

    #[test]
    fn cloud_report() {
        let c = PointCloud::new(
            vec![p(0., 0., 0.), p(0., 0., 0.), p(f64::INFINITY, 0., 0.)],
            Some(vec![
                super::super::Vec3::z(),
                super::super::Vec3::zeros(),
                super::super::Vec3::z(),
            ]),
        )
        .unwrap();
        let r = validate_cloud(&c);
        assert_eq!(
            (
                r.points,
                r.duplicate_positions,
                r.non_finite_points,
                r.bad_normals
            ),
            (3, 1, 1, 1)
        );
        assert!(r.to_string().contains("points"));
    }
}
