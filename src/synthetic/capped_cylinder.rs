//! A cylinder closed by two flat caps: a smooth part (the side), two planar parts (the caps) and
//! two circular 90-degree creases (the rims), for tests of crease-preserving tools (issue 25).
//!
//! The side `x^2 + y^2 = r^2, 0 <= z <= h` is a regular grid of `around` vertices per row and
//! `rows` rows of quads split along a diagonal. Each cap is a fan of `cap_rings` concentric rings
//! (ring `j` at radius `r j / cap_rings` with `round(around j / cap_rings)` vertices, at least 6;
//! the outermost is the rim, shared with the side) around a centre vertex; neighbouring rings are
//! joined by walking both in order of angle. The mesh is closed, manifold and wound
//! counter-clockwise seen from outside (DESIGN.md §1).
//!
//! Ground truth: on the side, the outward radial normal, `k1 = 1/r` along the circle and
//! `k2 = 0` along the axis; on a cap, the normal `+-z` and `k1 = k2 = 0`; on a rim, none (`None`
//! and a zero normal, as on the creases of [`super::ChamferedBox`]).
//!
//! ```
//! use curvest::synthetic::capped_cylinder::{CappedCylinder, CylinderPart};
//! let m = CappedCylinder::default().mesh()?;
//! let rims = m.part.iter().filter(|p| **p == CylinderPart::Rim).count();
//! assert_eq!(rims, 2 * CappedCylinder::default().around);
//! # Ok::<(), curvest::Error>(())
//! ```

use super::mesh::{ring_distance, SyntheticMesh};
use super::noise::Noise;
use crate::field::{CurvatureDerivative, PrincipalCurvatures};
use crate::geometry::{Point3, Topology, TriMesh, Vec3};
use crate::{Error, Result};
use std::f64::consts::TAU;

/// The capped cylinder of the module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CappedCylinder {
    /// Radius `r`.
    pub radius: f64,
    /// Height `h`.
    pub height: f64,
    /// Vertices around the side (and the rims), at least 6.
    pub around: usize,
    /// Rows of quads along the side, at least 1.
    pub rows: usize,
    /// Concentric rings of each cap, the rim included, at least 1.
    pub cap_rings: usize,
}

impl Default for CappedCylinder {
    /// `r = 48 / (2 pi)` (side edges of length 1 around), `h = 16` in 16 rows, 8 cap rings:
    /// edges close to 1 everywhere (1,634 vertices).
    fn default() -> Self {
        Self {
            radius: 48.0 / TAU,
            height: 16.0,
            around: 48,
            rows: 16,
            cap_rings: 8,
        }
    }
}

/// Where a vertex of a [`CappedCylinderMesh`] lies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CylinderPart {
    /// On the side, off the rims.
    Side,
    /// On the bottom cap (`z = 0`, normal `-z`), off the rim.
    Bottom,
    /// On the top cap (`z = h`, normal `+z`), off the rim.
    Top,
    /// On a rim (a crease).
    Rim,
}

/// A capped cylinder with its truth; every vector has one entry per vertex.
#[derive(Clone, Debug)]
pub struct CappedCylinderMesh {
    /// The mesh and the per-vertex truth (`params` are `(angle, z)` on the side and `(angle,
    /// radius)` on the caps).
    pub synthetic: SyntheticMesh,
    /// The part each vertex lies on.
    pub part: Vec<CylinderPart>,
    /// Graph distance (in edges) to the nearest rim vertex, 0 on a rim.
    pub ring: Vec<usize>,
    /// The radius `r` and height `h`.
    pub shape: CappedCylinder,
}

impl CappedCylinderMesh {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.synthetic.vertex_count()
    }

    /// A copy with noise applied ([`SyntheticMesh::with_noise`]); the truth and rings are those
    /// of the unperturbed mesh. Returns the mesh and `sigma`.
    pub fn with_noise(&self, noise: &Noise) -> Result<(CappedCylinderMesh, f64)> {
        let (synthetic, sigma) = self.synthetic.with_noise(noise)?;
        Ok((
            CappedCylinderMesh {
                synthetic,
                ..self.clone()
            },
            sigma,
        ))
    }

    /// The signed distance of `p` from the clean surface part `part` (its plane for a cap, its
    /// cylinder for the side), positive outside; `None` on a rim.
    pub fn distance_to_part(&self, part: CylinderPart, p: &Point3) -> Option<f64> {
        match part {
            CylinderPart::Side => Some((p.x * p.x + p.y * p.y).sqrt() - self.shape.radius),
            CylinderPart::Bottom => Some(-p.z),
            CylinderPart::Top => Some(p.z - self.shape.height),
            CylinderPart::Rim => None,
        }
    }
}

impl CappedCylinder {
    /// Validates the sizes ([`Error::InvalidParameter`] otherwise).
    pub fn new(
        radius: f64,
        height: f64,
        around: usize,
        rows: usize,
        cap_rings: usize,
    ) -> Result<Self> {
        let bad = |name, reason: &str| {
            Err(Error::InvalidParameter {
                name,
                reason: reason.into(),
            })
        };
        if !(radius.is_finite() && radius > 0.0) {
            return bad("radius", "must be finite and positive");
        }
        if !(height.is_finite() && height > 0.0) {
            return bad("height", "must be finite and positive");
        }
        if around < 6 {
            return bad("around", "must be at least 6");
        }
        if rows < 1 || cap_rings < 1 {
            return bad("rows", "rows and cap rings must be at least 1");
        }
        Ok(Self {
            radius,
            height,
            around,
            rows,
            cap_rings,
        })
    }

    /// Vertices on cap ring `j` (`j = cap_rings` is the rim).
    fn ring_count(&self, j: usize) -> usize {
        if j == self.cap_rings {
            self.around
        } else {
            ((self.around * j) as f64 / self.cap_rings as f64)
                .round()
                .max(6.0) as usize
        }
    }

    /// Builds the mesh and its truth (see the module docs).
    pub fn mesh(&self) -> Result<CappedCylinderMesh> {
        let (r, h, n) = (self.radius, self.height, self.around);
        let mut pos: Vec<Point3> = Vec::new();
        let mut params: Vec<[f64; 2]> = Vec::new();
        let mut part: Vec<CylinderPart> = Vec::new();
        let mut tris: Vec<[u32; 3]> = Vec::new();
        // The side: rows + 1 rows of n vertices; the first and last are the rims.
        for k in 0..=self.rows {
            let z = h * k as f64 / self.rows as f64;
            for i in 0..n {
                let a = TAU * i as f64 / n as f64;
                pos.push(Point3::new(r * a.cos(), r * a.sin(), z));
                params.push([a, z]);
                part.push(if k == 0 || k == self.rows {
                    CylinderPart::Rim
                } else {
                    CylinderPart::Side
                });
            }
        }
        let side = |i: usize, k: usize| (k * n + i % n) as u32;
        for k in 0..self.rows {
            for i in 0..n {
                let (a, b, c, d) = (
                    side(i, k),
                    side(i + 1, k),
                    side(i + 1, k + 1),
                    side(i, k + 1),
                );
                tris.push([a, b, c]);
                tris.push([a, c, d]);
            }
        }
        // The caps: rings 0 (the centre) to cap_rings (the rim, the side's end row).
        for (top, z, rim_row) in [(false, 0.0, 0), (true, h, self.rows)] {
            let label = if top {
                CylinderPart::Top
            } else {
                CylinderPart::Bottom
            };
            let mut rings: Vec<Vec<u32>> = Vec::new();
            for j in 0..self.cap_rings {
                let count = if j == 0 { 1 } else { self.ring_count(j) };
                let rad = r * j as f64 / self.cap_rings as f64;
                let ids = (0..count)
                    .map(|i| {
                        let a = TAU * i as f64 / count as f64;
                        pos.push(Point3::new(rad * a.cos(), rad * a.sin(), z));
                        params.push([a, rad]);
                        part.push(label);
                        (pos.len() - 1) as u32
                    })
                    .collect();
                rings.push(ids);
            }
            rings.push((0..n).map(|i| side(i, rim_row)).collect());
            for j in 1..rings.len() {
                let (inner, outer) = (&rings[j - 1], &rings[j]);
                for t in join_rings(inner, outer) {
                    // Counter-clockwise seen from +z; the bottom cap faces -z.
                    tris.push(if top { t } else { [t[0], t[2], t[1]] });
                }
            }
        }
        let mesh = TriMesh::new(pos, tris)?;
        let mut normals = Vec::with_capacity(part.len());
        let mut curvature = Vec::with_capacity(part.len());
        let mut derivatives = Vec::with_capacity(part.len());
        for (v, p) in part.iter().enumerate() {
            let a = params[v][0];
            let (n, k) = match p {
                CylinderPart::Side => {
                    let n = Vec3::new(a.cos(), a.sin(), 0.0);
                    let d1 = Vec3::new(-a.sin(), a.cos(), 0.0);
                    (n, Some((1.0 / r, d1, Vec3::z())))
                }
                CylinderPart::Top => (Vec3::z(), Some((0.0, Vec3::x(), Vec3::y()))),
                CylinderPart::Bottom => (-Vec3::z(), Some((0.0, Vec3::x(), -Vec3::y()))),
                CylinderPart::Rim => (Vec3::zeros(), None),
            };
            normals.push(n);
            curvature.push(k.map(|(k1, d1, d2)| PrincipalCurvatures {
                k1,
                k2: 0.0,
                d1,
                d2,
            }));
            derivatives.push(k.map(|_| CurvatureDerivative { c: [0.0; 4] }));
        }
        let seeds: Vec<bool> = part.iter().map(|p| *p == CylinderPart::Rim).collect();
        let ring = ring_distance(&Topology::new(&mesh), &seeds);
        Ok(CappedCylinderMesh {
            synthetic: SyntheticMesh {
                mesh,
                params,
                normals,
                curvature,
                derivatives,
            },
            part,
            ring,
            shape: *self,
        })
    }
}

/// Triangles joining two concentric rings of vertices (each in counter-clockwise order from
/// angle 0, seen from +z), counter-clockwise seen from +z: both rings are walked in order of
/// angle, each step advancing the ring whose next vertex comes first. An inner ring of one
/// vertex (the centre) gives a fan.
fn join_rings(inner: &[u32], outer: &[u32]) -> Vec<[u32; 3]> {
    let (a, b) = (inner.len(), outer.len());
    let mut out = Vec::with_capacity(a + b);
    if a == 1 {
        for i in 0..b {
            out.push([inner[0], outer[i], outer[(i + 1) % b]]);
        }
        return out;
    }
    let (mut ia, mut ib) = (0, 0);
    while ia < a || ib < b {
        // Next angles as fractions of a turn; advance the outer ring on ties.
        let next_a = (ia + 1) as f64 / a as f64;
        let next_b = (ib + 1) as f64 / b as f64;
        if ib < b && (ia == a || next_b <= next_a) {
            out.push([inner[ia % a], outer[ib], outer[(ib + 1) % b]]);
            ib += 1;
        } else {
            out.push([inner[ia], outer[ib % b], inner[(ia + 1) % a]]);
            ia += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_manifold_and_outward() {
        let m = CappedCylinder::new(2.0, 3.0, 12, 4, 3)
            .unwrap()
            .mesh()
            .unwrap();
        let t = Topology::new(&m.synthetic.mesh);
        assert_eq!(t.boundary_edges().count(), 0);
        assert_eq!(t.non_manifold_edge_count(), 0);
        assert_eq!(t.inconsistent_edges, 0);
        // Closed and outward: the enclosed volume is positive and, the caps being regular
        // polygons of 12 sides, equals the prism's (12 / 2) r^2 sin(2 pi / 12) h exactly.
        let v = crate::smoothing::enclosed_volume(&m.synthetic.mesh);
        let want = 6.0 * 4.0 * (TAU / 12.0).sin() * 3.0;
        assert!((v - want).abs() < 1e-12 * want, "{v} {want}");
        // Euler characteristic of a sphere.
        let (nv, nf) = (
            m.vertex_count() as i64,
            m.synthetic.mesh.face_count() as i64,
        );
        assert_eq!(nv - t.edges.len() as i64 + nf, 2);
    }
}
