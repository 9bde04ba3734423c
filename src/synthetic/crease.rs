//! A synthetic CAD-like shape: planar faces meeting at sharp creases (issue 8, "near creases it
//! does not smear curvature across the crease").
//!
//! [`ChamferedBox`] is the box `[0, nx h] x [0, ny h] x [0, nz h]` with the vertical edge at
//! `x = nx h, y = ny h` cut off by a 45-degree chamfer plane `x + y = (nx + ny - c) h`. Its creases
//! have two dihedral (interior) angles: 90 degrees (the box's edges, where the normal turns by 90
//! degrees) and 135 degrees (the two vertical edges of the chamfer, where it turns by 45 degrees).
//! Every face is triangulated regularly on the integer lattice of spacing `h`, so all vertices are
//! lattice points (the chamfer face's too, with spacing `h sqrt 2` across and `h` up), vertices on
//! shared edges are shared and the mesh is closed, manifold and wound counter-clockwise seen from
//! outside (DESIGN.md §1).
//!
//! Ground truth: a vertex inside a face (on no crease) has `k1 = k2 = 0`, zero curvature
//! derivative and the face's unit normal, exactly. A vertex on a crease (or a corner) has none:
//! its curvature is a Dirac measure along the crease, not a number, and [`SyntheticMesh`] carries
//! `None` and a zero normal there, so the accuracy protocol's mask
//! ([`SyntheticMesh::exclusion_mask`]) leaves out the creases and their 2-ring. For errors as a
//! function of the distance from the creases, [`CreaseMesh`] also has each vertex's ring index
//! (graph distance to the nearest crease vertex) and its Euclidean distance to the nearest crease.
//!
//! ```
//! use curvest::synthetic::ChamferedBox;
//! let m = ChamferedBox::new(8, 6, 5, 2, 1.0).unwrap().mesh().unwrap();
//! let inside = (0..m.vertex_count()).filter(|&i| m.ring[i] > 0).count();
//! assert!(inside > 0);
//! // on a face, the truth is flat; on a crease, there is none
//! for i in 0..m.vertex_count() {
//!     assert_eq!(m.synthetic.curvature[i].is_some(), m.ring[i] > 0);
//! }
//! ```

use super::mesh::{ring_distance, SyntheticMesh};
use super::noise::Noise;
use crate::field::{CurvatureDerivative, PrincipalCurvatures};
use crate::geometry::{Point3, Topology, TriMesh, Vec3};
use crate::{Error, Result};
use std::collections::HashMap;

/// The chamfered box of the module docs: `nx x ny x nz` cells of size `spacing`, the vertical
/// edge at `(nx, ny)` chamfered by `chamfer` cells (0: a plain box, all creases at 90 degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChamferedBox {
    /// Cells along `x`.
    pub nx: usize,
    /// Cells along `y`.
    pub ny: usize,
    /// Cells along `z`.
    pub nz: usize,
    /// Chamfer size `c` in cells: the chamfer face meets the faces `x = nx h` and `y = ny h` at
    /// `y = (ny - c) h` and `x = (nx - c) h`.
    pub chamfer: usize,
    /// The lattice spacing `h` (the length of the axis-aligned edges).
    pub spacing: f64,
}

impl Default for ChamferedBox {
    /// 32 x 28 x 24 cells, chamfer 10, spacing 1: every face at least 10 cells wide, so that rings
    /// 1 to 5 around each crease exist away from the corners (4,334 vertices, 8,664 faces; the
    /// median edge is `h`, the mean `1.15 h`).
    fn default() -> Self {
        Self {
            nx: 32,
            ny: 28,
            nz: 24,
            chamfer: 10,
            spacing: 1.0,
        }
    }
}

/// One crease of a [`ChamferedBox`]: a straight edge of the polyhedron.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crease {
    /// One end.
    pub a: Point3,
    /// The other end.
    pub b: Point3,
    /// The dihedral (interior) angle between the two faces, in radians (`pi / 2` or `3 pi / 4`);
    /// the normal turns by `pi` minus it across the crease.
    pub dihedral: f64,
}

impl Crease {
    /// Euclidean distance from `p` to the segment `a b`.
    pub fn distance(&self, p: &Point3) -> f64 {
        let ab = self.b - self.a;
        let t = ((p - self.a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        (p - (self.a + ab * t)).norm()
    }
}

/// A mesh with creases and its ground truth (see the module docs). All vectors have one entry
/// per vertex, in the mesh's vertex order.
#[derive(Clone, Debug)]
pub struct CreaseMesh {
    /// The mesh with the truth: zero curvature and the face normal inside faces, `None` (and a
    /// zero normal) on creases. `params` holds each vertex's in-face coordinates `(s, t)` (in
    /// units of length, along the face's two lattice directions from the face's origin; for a
    /// crease vertex, on the first face that has it).
    pub synthetic: SyntheticMesh,
    /// The face a vertex lies inside (an index into [`CreaseMesh::face_normals`]), `None` on a
    /// crease.
    pub face: Vec<Option<usize>>,
    /// The ring index: graph distance (in edges) to the nearest crease vertex, 0 on a crease.
    pub ring: Vec<usize>,
    /// Euclidean distance of the *unperturbed* vertex to the nearest crease (in units of length;
    /// divide by [`ChamferedBox::spacing`] for lattice spacings). On this convex shape, whose
    /// dihedral angles are all at least 90 degrees, no point of another face is closer to a
    /// face's vertex than the nearest crease, provided the box is more than twice that distance
    /// thick (the faces' opposite faces are at least `min(nx, ny, nz) h` away).
    pub distance: Vec<f64>,
    /// The creases (edges of the polyhedron).
    pub creases: Vec<Crease>,
    /// The faces' outward unit normals.
    pub face_normals: Vec<Vec3>,
}

impl CreaseMesh {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.synthetic.vertex_count()
    }

    /// A copy with noise applied ([`SyntheticMesh::with_noise`]: per-axis `sigma = level x median
    /// edge length`, along the face normals inside faces and the area-weighted mesh normal on
    /// creases); the truth, rings and distances are those of the unperturbed mesh. Returns the
    /// mesh and `sigma`.
    pub fn with_noise(&self, noise: &Noise) -> Result<(CreaseMesh, f64)> {
        let (synthetic, sigma) = self.synthetic.with_noise(noise)?;
        Ok((
            CreaseMesh {
                synthetic,
                ..self.clone()
            },
            sigma,
        ))
    }
}

/// A planar patch on the integer lattice: vertices `o + i e1 + j e2`, `0 <= i <= n1`,
/// `0 <= j <= n2`, `e1 x e2` along the outward normal.
struct Patch {
    o: [i64; 3],
    e1: [i64; 3],
    e2: [i64; 3],
    n1: usize,
    n2: usize,
    /// Split cells along `b-d` (`o + e1` to `o + e2`) instead of `a-c`.
    flip: bool,
}

fn add(a: [i64; 3], b: [i64; 3], s: i64) -> [i64; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

fn cross(a: [i64; 3], b: [i64; 3]) -> [i64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl Patch {
    /// A patch whose orientation is fixed up so that `e1 x e2` points along `outward`.
    fn new(
        o: [i64; 3],
        e1: [i64; 3],
        n1: usize,
        e2: [i64; 3],
        n2: usize,
        outward: [i64; 3],
        flip: bool,
    ) -> Self {
        let c = cross(e1, e2);
        let dot: i64 = (0..3).map(|k| c[k] * outward[k]).sum();
        if dot > 0 {
            Self {
                o,
                e1,
                e2,
                n1,
                n2,
                flip,
            }
        } else {
            Self {
                o,
                e1: e2,
                e2: e1,
                n1: n2,
                n2: n1,
                flip,
            }
        }
    }

    fn at(&self, i: usize, j: usize) -> [i64; 3] {
        add(add(self.o, self.e1, i as i64), self.e2, j as i64)
    }
}

impl ChamferedBox {
    /// Validated constructor: `nx, ny, nz >= 2`, `chamfer < min(nx, ny)`, `spacing` finite and
    /// positive, and at most about `2^31` vertices.
    pub fn new(nx: usize, ny: usize, nz: usize, chamfer: usize, spacing: f64) -> Result<Self> {
        let bad =
            |name: &'static str, reason: String| Err(Error::InvalidParameter { name, reason });
        if nx < 2 || ny < 2 || nz < 2 {
            return bad(
                "cells",
                format!("{nx} x {ny} x {nz}: at least 2 each needed"),
            );
        }
        if chamfer >= nx.min(ny) {
            return bad(
                "chamfer",
                format!(
                    "{chamfer} cells, must be below min(nx, ny) = {}",
                    nx.min(ny)
                ),
            );
        }
        if !(spacing.is_finite() && spacing > 0.0) {
            return bad(
                "spacing",
                format!("{spacing} is not a positive finite number"),
            );
        }
        let area = nx.saturating_mul(ny) + nx.saturating_mul(nz) + ny.saturating_mul(nz);
        if area.saturating_mul(2) >= (u32::MAX / 2) as usize {
            return bad("cells", format!("{nx} x {ny} x {nz} is too large"));
        }
        Ok(Self {
            nx,
            ny,
            nz,
            chamfer,
            spacing,
        })
    }

    /// The corners of the cross-section polygon (counter-clockwise in `(x, y)`, in cells) and
    /// the polygon's interior angle at each.
    fn section(&self) -> Vec<([i64; 2], f64)> {
        use std::f64::consts::FRAC_PI_2;
        let (x, y, c) = (self.nx as i64, self.ny as i64, self.chamfer as i64);
        if c == 0 {
            return vec![
                ([0, 0], FRAC_PI_2),
                ([x, 0], FRAC_PI_2),
                ([x, y], FRAC_PI_2),
                ([0, y], FRAC_PI_2),
            ];
        }
        let obtuse = 0.75 * std::f64::consts::PI;
        vec![
            ([0, 0], FRAC_PI_2),
            ([x, 0], FRAC_PI_2),
            ([x, y - c], obtuse),
            ([x - c, y], obtuse),
            ([0, y], FRAC_PI_2),
        ]
    }

    /// The creases: the section polygon's edges at `z = 0` and `z = nz h` (90 degrees) and the
    /// vertical edges at its corners (the polygon's interior angle).
    pub fn creases(&self) -> Vec<Crease> {
        let h = self.spacing;
        let top = self.nz as f64 * h;
        let sec = self.section();
        let p = |c: [i64; 2], z: f64| Point3::new(c[0] as f64 * h, c[1] as f64 * h, z);
        let mut out = Vec::new();
        for (k, &(c, angle)) in sec.iter().enumerate() {
            let next = sec[(k + 1) % sec.len()].0;
            for z in [0.0, top] {
                out.push(Crease {
                    a: p(c, z),
                    b: p(next, z),
                    dihedral: std::f64::consts::FRAC_PI_2,
                });
            }
            out.push(Crease {
                a: p(c, 0.0),
                b: p(c, top),
                dihedral: angle,
            });
        }
        out
    }

    /// The faces as lattice patches: bottom, top, `x = 0`, `x = nx`, `y = 0`, `y = ny`, and the
    /// chamfer (if any). The caps are split along the chamfer's direction so that the cells cut
    /// by the chamfer line keep a whole triangle (the cut itself is done in [`Self::mesh`]).
    fn patches(&self) -> Vec<Patch> {
        let (x, y, z, c) = (
            self.nx as i64,
            self.ny as i64,
            self.nz as i64,
            self.chamfer as i64,
        );
        let (nx, ny, nz, nc) = (self.nx, self.ny, self.nz, self.chamfer);
        let (ex, ey, ez) = ([1, 0, 0], [0, 1, 0], [0, 0, 1]);
        let mut v = vec![
            Patch::new([0, 0, 0], ex, nx, ey, ny, [0, 0, -1], true),
            Patch::new([0, 0, z], ex, nx, ey, ny, [0, 0, 1], true),
            Patch::new([0, 0, 0], ey, ny, ez, nz, [-1, 0, 0], false),
            Patch::new([x, 0, 0], ey, ny - nc, ez, nz, [1, 0, 0], false),
            Patch::new([0, 0, 0], ex, nx, ez, nz, [0, -1, 0], false),
            Patch::new([0, y, 0], ex, nx - nc, ez, nz, [0, 1, 0], false),
        ];
        if c > 0 {
            v.push(Patch::new(
                [x - c, y, 0],
                [1, -1, 0],
                nc,
                ez,
                nz,
                [1, 1, 0],
                false,
            ));
        }
        v
    }

    /// Builds the mesh and its truth (see the module docs): every cell of every face is split
    /// into two triangles (the caps' cells along the chamfer direction, the others along
    /// `(i, j)-(i+1, j+1)`), triangles of the caps beyond the chamfer line are dropped, and
    /// vertices at the same lattice point are one vertex. Vertices are numbered in order of
    /// first use, face by face.
    pub fn mesh(&self) -> Result<CreaseMesh> {
        let cut = (self.nx + self.ny - self.chamfer) as i64;
        let patches = self.patches();
        let mut index: HashMap<[i64; 3], u32> = HashMap::new();
        let mut lattice: Vec<[i64; 3]> = Vec::new();
        let mut faces_of: Vec<Vec<usize>> = Vec::new();
        let mut params: Vec<[f64; 2]> = Vec::new();
        let mut tris: Vec<[u32; 3]> = Vec::new();
        let h = self.spacing;
        for (f, p) in patches.iter().enumerate() {
            let len = |e: [i64; 3]| ((e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) as f64).sqrt();
            let (l1, l2) = (len(p.e1) * h, len(p.e2) * h);
            let mut id = |i: usize, j: usize| -> u32 {
                let q = p.at(i, j);
                let n = lattice.len() as u32;
                let v = *index.entry(q).or_insert_with(|| {
                    lattice.push(q);
                    faces_of.push(Vec::new());
                    params.push([i as f64 * l1, j as f64 * l2]);
                    n
                });
                if !faces_of[v as usize].contains(&f) {
                    faces_of[v as usize].push(f);
                }
                v
            };
            for j in 0..p.n2 {
                for i in 0..p.n1 {
                    let (a, b, c, d) = ((i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1));
                    let pair = if p.flip {
                        [[a, b, d], [b, c, d]]
                    } else {
                        [[a, b, c], [a, c, d]]
                    };
                    for t in pair {
                        let inside = t.iter().all(|&(i, j)| {
                            let q = p.at(i, j);
                            q[0] + q[1] <= cut
                        });
                        if inside {
                            tris.push(t.map(|(i, j)| id(i, j)));
                        }
                    }
                }
            }
        }
        let normals_of: Vec<Vec3> = patches
            .iter()
            .map(|p| {
                let c = cross(p.e1, p.e2);
                Vec3::new(c[0] as f64, c[1] as f64, c[2] as f64).normalize()
            })
            .collect();
        let positions: Vec<Point3> = lattice
            .iter()
            .map(|q| Point3::new(q[0] as f64 * h, q[1] as f64 * h, q[2] as f64 * h))
            .collect();
        let face: Vec<Option<usize>> = faces_of
            .iter()
            .map(|fs| (fs.len() == 1).then(|| fs[0]))
            .collect();
        let mut normals = Vec::with_capacity(face.len());
        let mut curvature = Vec::with_capacity(face.len());
        let mut derivatives = Vec::with_capacity(face.len());
        for f in &face {
            match f {
                Some(f) => {
                    let n = normals_of[*f];
                    let p = &patches[*f];
                    let d1 = Vec3::new(p.e1[0] as f64, p.e1[1] as f64, p.e1[2] as f64).normalize();
                    normals.push(n);
                    curvature.push(Some(PrincipalCurvatures {
                        k1: 0.0,
                        k2: 0.0,
                        d1,
                        d2: n.cross(&d1),
                    }));
                    derivatives.push(Some(CurvatureDerivative { c: [0.0; 4] }));
                }
                None => {
                    normals.push(Vec3::zeros());
                    curvature.push(None);
                    derivatives.push(None);
                }
            }
        }
        let creases = self.creases();
        let distance: Vec<f64> = positions
            .iter()
            .map(|p| {
                creases
                    .iter()
                    .map(|c| c.distance(p))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let mesh = TriMesh::new(positions, tris)?;
        let seeds: Vec<bool> = face.iter().map(Option::is_none).collect();
        let ring = ring_distance(&Topology::new(&mesh), &seeds);
        Ok(CreaseMesh {
            synthetic: SyntheticMesh {
                mesh,
                params,
                normals,
                curvature,
                derivatives,
            },
            face,
            ring,
            distance,
            creases,
            face_normals: normals_of,
        })
    }
}
