//! Mixed Voronoi areas of face corners (Meyer, Desbrun, Schröder, Barr 2003).

use super::TriMesh;

/// The mixed Voronoi area of each corner of each face, `#F` rows of three (thesis §2.2.3;
/// M. Meyer, M. Desbrun, P. Schröder, A. Barr, "Discrete differential-geometry operators for
/// triangulated 2-manifolds", VisMath 2003, Fig. 4).
///
/// For a face with corners `P, Q, R` and area `A`:
/// * if no angle is obtuse, corner `P` gets its Voronoi region inside the face,
///   `(|PR|^2 cot Q + |PQ|^2 cot R) / 8`;
/// * if the angle at `P` is obtuse, `P` gets `A / 2`;
/// * if another angle is obtuse, `P` gets `A / 4`.
///
/// The three corners of a face always sum to its area, so the corner areas of a mesh sum to its
/// total area. Degenerate faces (zero area or repeated index) get zeros.
///
/// ```
/// use curvest::geometry::{areas::mixed_voronoi_areas, Point3, TriMesh};
/// // a right isosceles triangle: the right angle is not obtuse, every corner gets Voronoi area
/// let m = TriMesh::new(
///     vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.)],
///     vec![[0, 1, 2]],
/// ).unwrap();
/// let a = mixed_voronoi_areas(&m)[0];
/// assert!((a[0] - 0.25).abs() < 1e-15 && (a[1] - 0.125).abs() < 1e-15);
/// ```
pub fn mixed_voronoi_areas(mesh: &TriMesh) -> Vec<[f64; 3]> {
    (0..mesh.face_count())
        .map(|f| {
            let t = mesh.triangles[f];
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                return [0.0; 3];
            }
            corner_areas(mesh.corners(f))
        })
        .collect()
}

/// Mixed Voronoi areas of the three corners of one triangle (see [`mixed_voronoi_areas`]).
pub fn corner_areas(p: [super::Point3; 3]) -> [f64; 3] {
    let e = [p[1] - p[0], p[2] - p[1], p[0] - p[2]];
    let area = 0.5 * e[0].cross(&e[2]).norm();
    if !(area > 0.0 && area.is_finite()) {
        return [0.0; 3];
    }
    // dot products at each corner: corner k is between edges -e[k+2] and e[k]
    let dots = [
        -e[2].dot(&e[0]), // at p0, between p0->p1 and p0->p2
        -e[0].dot(&e[1]), // at p1
        -e[1].dot(&e[2]), // at p2
    ];
    if let Some(obtuse) = dots.iter().position(|&d| d < 0.0) {
        let mut a = [area / 4.0; 3];
        a[obtuse] = area / 2.0;
        return a;
    }
    // cot of the angle at corner k = dot / (2 area)
    let cot = dots.map(|d| d / (2.0 * area));
    let l2 = [
        e[0].norm_squared(),
        e[1].norm_squared(),
        e[2].norm_squared(),
    ];
    // corner 0: |p0p2|^2 cot(p1) + |p0p1|^2 cot(p2)
    [
        (l2[2] * cot[1] + l2[0] * cot[2]) / 8.0,
        (l2[0] * cot[2] + l2[1] * cot[0]) / 8.0,
        (l2[1] * cot[0] + l2[2] * cot[1]) / 8.0,
    ]
}

/// Per-vertex mixed area: the sum of the corner areas of the vertex's faces.
pub fn vertex_areas(mesh: &TriMesh, corner: &[[f64; 3]]) -> Vec<f64> {
    let mut a = vec![0.0; mesh.vertex_count()];
    for (t, c) in mesh.triangles.iter().zip(corner) {
        for k in 0..3 {
            a[t[k] as usize] += c[k];
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point3;

    #[test]
    fn acute_corners_sum_to_area_and_match_circumcentre_split() {
        let p = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.1, 0.0),
            Point3::new(0.4, 0.9, 0.0),
        ];
        let a = corner_areas(p);
        let area = 0.5 * (p[1] - p[0]).cross(&(p[2] - p[0])).norm();
        assert!((a.iter().sum::<f64>() - area).abs() < 1e-15);
        // independent check: the Voronoi region of p0 is the quadrilateral p0, mid01, circumcentre,
        // mid02
        let (ax, ay, bx, by) = (p[1].x, p[1].y, p[2].x, p[2].y);
        let d = 2.0 * (ax * by - ay * bx);
        let ux = (by * (ax * ax + ay * ay) - ay * (bx * bx + by * by)) / d;
        let uy = (ax * (bx * bx + by * by) - bx * (ax * ax + ay * ay)) / d;
        let quad = [
            (0.0, 0.0),
            (ax / 2.0, ay / 2.0),
            (ux, uy),
            (bx / 2.0, by / 2.0),
        ];
        let mut shoelace = 0.0;
        for k in 0..4 {
            let (x0, y0) = quad[k];
            let (x1, y1) = quad[(k + 1) % 4];
            shoelace += x0 * y1 - x1 * y0;
        }
        assert!((a[0] - shoelace.abs() / 2.0).abs() < 1e-14);
    }

    /// On closed meshes (an icosphere, a noisy torus with many obtuse triangles) the per-vertex
    /// mixed areas sum to the total area: each face's three corners sum to its area, whatever
    /// rule (Voronoi or obtuse split) applied. Tolerance: relative 1e-12, the rounding of summing
    /// O(10^4) positive terms.
    #[test]
    fn mixed_areas_of_closed_meshes_sum_to_total_area() {
        use crate::synthetic::{icosphere, regular_grid, Noise, Torus};
        let ico = icosphere(3, 1.5).unwrap().mesh;
        let torus = regular_grid(&Torus::default(), 40, 20).unwrap();
        let torus = torus
            .with_noise(&Noise::new(0.3, 2).unwrap())
            .unwrap()
            .0
            .mesh;
        for m in [ico, torus] {
            let corner = mixed_voronoi_areas(&m);
            let total: f64 = crate::geometry::normals::face_areas(&m).iter().sum();
            let sum: f64 = vertex_areas(&m, &corner).iter().sum();
            assert!((sum - total).abs() <= 1e-12 * total, "{sum} vs {total}");
            let obtuse = (0..m.face_count())
                .filter(|&f| {
                    let p = m.corners(f);
                    (0..3).any(|k| (p[(k + 1) % 3] - p[k]).dot(&(p[(k + 2) % 3] - p[k])) < 0.0)
                })
                .count();
            // the noisy torus must exercise the obtuse rule for the test to mean something
            if m.vertex_count() == 800 {
                assert!(obtuse > 100, "only {obtuse} obtuse faces");
            }
        }
    }

    #[test]
    fn obtuse_triangle_follows_meyers_rule() {
        let p = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(2.0, 0.0, 0.0),
            Point3::new(1.0, 0.2, 0.0),
        ];
        let a = corner_areas(p);
        let area = 0.2;
        assert!((a[2] - area / 2.0).abs() < 1e-15);
        assert!((a[0] - area / 4.0).abs() < 1e-15);
        assert!((a[1] - area / 4.0).abs() < 1e-15);
    }
}
