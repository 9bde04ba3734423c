//! Face and vertex normals, face areas.

use super::{TriMesh, Vec3};

/// How incident face normals are weighted into a vertex normal.
///
/// With `e1`, `e2` the two edges of a face leaving the vertex and `f = e1 x e2` (twice the area
/// times the unit face normal), the vertex normal is the normalised sum over incident faces of:
/// * `Area`: `f` (area weighting; the default, stable under noise, DESIGN.md §1);
/// * `Max`: `f / (|e1|^2 |e2|^2)` (N. Max, "Weights for computing vertex normals from facet
///   normals", JGT 1999; exact for meshes inscribed in a sphere, used by the thesis §4.1 and by
///   Rusinkiewicz 2004);
/// * `Angle`: `theta * f / |f|` with `theta` the face's angle at the vertex (Thürmer and
///   Wüthrich 1998);
/// * `Uniform`: `f / |f|`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum NormalWeighting {
    /// Area weighting (default).
    #[default]
    Area,
    /// Max's 1999 weighting.
    Max,
    /// Incident-angle weighting.
    Angle,
    /// Every face counts the same.
    Uniform,
}

impl NormalWeighting {
    /// All weightings, for tests and option parsing.
    pub const ALL: [NormalWeighting; 4] = [Self::Area, Self::Max, Self::Angle, Self::Uniform];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Area => "area",
            Self::Max => "max",
            Self::Angle => "angle",
            Self::Uniform => "uniform",
        }
    }
}

/// Unit face normals (`(b - a) x (c - a)` normalised); a zero vector for a degenerate face.
pub fn face_normals(mesh: &TriMesh) -> Vec<Vec3> {
    (0..mesh.face_count())
        .map(|f| {
            let c = mesh.face_cross(f);
            let n = c.norm();
            if n > 0.0 && n.is_finite() {
                c / n
            } else {
                Vec3::zeros()
            }
        })
        .collect()
}

/// Face areas `|(b - a) x (c - a)| / 2`.
pub fn face_areas(mesh: &TriMesh) -> Vec<f64> {
    (0..mesh.face_count())
        .map(|f| 0.5 * mesh.face_cross(f).norm())
        .collect()
}

/// Per-vertex unit normals with the given weighting.
///
/// A vertex with no non-degenerate incident face, or whose weighted sum vanishes, gets the zero
/// vector; callers treat it as "no normal" (such a vertex cannot be estimated).
///
/// ```
/// use curvest::geometry::{normals::{vertex_normals, NormalWeighting}, Point3, TriMesh};
/// let m = TriMesh::new(
///     vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.)],
///     vec![[0, 1, 2]],
/// ).unwrap();
/// let n = vertex_normals(&m, NormalWeighting::Area);
/// assert!((n[0].z - 1.0).abs() < 1e-15);
/// ```
pub fn vertex_normals(mesh: &TriMesh, weighting: NormalWeighting) -> Vec<Vec3> {
    let mut acc = vec![Vec3::zeros(); mesh.vertex_count()];
    for f in 0..mesh.face_count() {
        let t = mesh.triangles[f];
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            continue;
        }
        let p = mesh.corners(f);
        let cross = (p[1] - p[0]).cross(&(p[2] - p[0]));
        let len = cross.norm();
        if !(len > 0.0 && len.is_finite()) {
            continue;
        }
        for k in 0..3 {
            let e1 = p[(k + 1) % 3] - p[k];
            let e2 = p[(k + 2) % 3] - p[k];
            let w = match weighting {
                NormalWeighting::Area => 1.0,
                NormalWeighting::Max => 1.0 / (e1.norm_squared() * e2.norm_squared()),
                NormalWeighting::Angle => {
                    let c = e1.dot(&e2);
                    let s = e1.cross(&e2).norm();
                    s.atan2(c) / len
                }
                NormalWeighting::Uniform => 1.0 / len,
            };
            if w.is_finite() {
                acc[t[k] as usize] += cross * w;
            }
        }
    }
    for n in &mut acc {
        let l = n.norm();
        *n = if l > 0.0 && l.is_finite() {
            *n / l
        } else {
            Vec3::zeros()
        };
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point3;

    /// A random-ish irregular triangulation of points on a sphere: Max's weighting must give the
    /// exact radial normal up to rounding (Max 1999 proves exactness for inscribed meshes).
    #[test]
    fn max_normals_exact_on_inscribed_fan() {
        let r = 2.5;
        let centre = Point3::new(0.3, -0.2, 0.1);
        let dir = |th: f64, ph: f64| Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
        let mut p = vec![centre + dir(0.4, 0.3) * r];
        let ang: [f64; 7] = [0.0, 0.9, 1.7, 2.2, 3.6, 4.4, 5.5];
        let tilt: [f64; 7] = [0.2, 0.35, 0.15, 0.3, 0.25, 0.4, 0.18];
        let top = dir(0.4, 0.3);
        // build a fan around the apex with irregular angular steps and distances
        let (a, b) = {
            let t = if top.x.abs() < 0.9 {
                Vec3::x()
            } else {
                Vec3::y()
            };
            let a = top.cross(&t).normalize();
            (a, top.cross(&a))
        };
        for (k, &phi) in ang.iter().enumerate() {
            let d =
                (top * tilt[k].cos() + (a * phi.cos() + b * phi.sin()) * tilt[k].sin()).normalize();
            p.push(centre + d * r);
        }
        let n = ang.len() as u32;
        let t: Vec<[u32; 3]> = (0..n).map(|k| [0, 1 + k, 1 + (k + 1) % n]).collect();
        let m = TriMesh::new(p.clone(), t).unwrap();
        let normals = vertex_normals(&m, NormalWeighting::Max);
        let exact = (p[0] - centre).normalize();
        assert!((normals[0] - exact).norm() < 1e-12, "{:?}", normals[0]);
        // area weighting is not exact on this irregular fan
        let area = vertex_normals(&m, NormalWeighting::Area);
        assert!((area[0] - exact).norm() > 1e-6);
    }

    #[test]
    fn degenerate_faces_are_skipped() {
        let p = vec![
            Point3::new(0., 0., 0.),
            Point3::new(1., 0., 0.),
            Point3::new(0., 1., 0.),
            Point3::new(2., 0., 0.),
        ];
        // the second face is collinear (zero area), the third has a repeated index
        let m = TriMesh::new(p, vec![[0, 1, 2], [0, 1, 3], [1, 1, 2]]).unwrap();
        for w in NormalWeighting::ALL {
            let n = vertex_normals(&m, w);
            assert!((n[0] - Vec3::z()).norm() < 1e-15, "{}", w.name());
            assert_eq!(n[3], Vec3::zeros());
        }
    }
}
