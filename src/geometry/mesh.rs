//! Indexed triangle meshes.

use super::{Point3, Vec3};
use crate::error::{Error, Result};

/// An indexed triangle mesh in double precision.
///
/// * `positions`: `#V` points, in the input's coordinates and order (row `i` of every per-vertex
///   output is `positions[i]`).
/// * `triangles`: `#F` index triples `(a, b, c)`, wound counter-clockwise when seen from the side
///   the face normal points to (DESIGN.md §1).
///
/// The fields are public plain data. Every derived quantity (topology, normals, areas) is computed
/// from them by a function, never cached inside the mesh, so nothing can go stale when a user edits
/// the positions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions, `#V`.
    pub positions: Vec<Point3>,
    /// Triangles as vertex index triples, `#F`.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Builds a mesh, checking that every index is in range and that there are fewer than
    /// `u32::MAX` vertices.
    ///
    /// ```
    /// use curvest::geometry::{Point3, TriMesh};
    /// let m = TriMesh::new(
    ///     vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.)],
    ///     vec![[0, 1, 2]],
    /// ).unwrap();
    /// assert_eq!(m.face_count(), 1);
    /// assert!(TriMesh::new(vec![Point3::origin()], vec![[0, 1, 2]]).is_err());
    /// ```
    pub fn new(positions: Vec<Point3>, triangles: Vec<[u32; 3]>) -> Result<Self> {
        if positions.len() >= u32::MAX as usize {
            return Err(Error::InvalidMesh(format!(
                "{} vertices exceed the limit of {}",
                positions.len(),
                u32::MAX - 1
            )));
        }
        let n = positions.len() as u32;
        for (f, t) in triangles.iter().enumerate() {
            if let Some(&bad) = t.iter().find(|&&i| i >= n) {
                return Err(Error::InvalidMesh(format!(
                    "face {f} refers to vertex {bad}, but the mesh has {n} vertices"
                )));
            }
        }
        Ok(Self {
            positions,
            triangles,
        })
    }

    /// Number of vertices `#V`.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles `#F`.
    pub fn face_count(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of face `f`.
    #[inline]
    pub fn corners(&self, f: usize) -> [Point3; 3] {
        let [a, b, c] = self.triangles[f];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// The unnormalised face normal `(b - a) x (c - a)` of face `f`: its length is twice the face's
    /// area and it points to the side from which the face winds counter-clockwise.
    #[inline]
    pub fn face_cross(&self, f: usize) -> Vec3 {
        let [a, b, c] = self.corners(f);
        (b - a).cross(&(c - a))
    }

    /// Returns the mesh with every face's winding reversed (`(a, b, c) -> (a, c, b)`), which flips
    /// every normal and so the sign of every curvature (DESIGN.md §1).
    pub fn flipped(&self) -> Self {
        Self {
            positions: self.positions.clone(),
            triangles: self.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect(),
        }
    }

    /// Mean length of the mesh's edges, counting each face's three edges (interior edges twice).
    /// Zero for a mesh without faces.
    pub fn mean_edge_length(&self) -> f64 {
        if self.triangles.is_empty() {
            return 0.0;
        }
        let mut sum = 0.0;
        for f in 0..self.triangles.len() {
            let [a, b, c] = self.corners(f);
            sum += (b - a).norm() + (c - b).norm() + (a - c).norm();
        }
        sum / (3 * self.triangles.len()) as f64
    }

    /// Median length of the mesh's edges (each face's three edges), the length unit of the noise
    /// model of DESIGN.md §1. Zero for a mesh without faces.
    pub fn median_edge_length(&self) -> f64 {
        let mut lengths: Vec<f64> = Vec::with_capacity(3 * self.triangles.len());
        for f in 0..self.triangles.len() {
            let [a, b, c] = self.corners(f);
            lengths.extend([(b - a).norm(), (c - b).norm(), (a - c).norm()]);
        }
        crate::geometry::median_in_place(&mut lengths).unwrap_or(0.0)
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
