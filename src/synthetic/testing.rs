//! proptest strategies for tests (compiled for the crate's unit tests and with the cargo
//! feature `proptest-support`, which the crate's own dev-dependency on itself turns on for
//! `tests/` and `benches/`; other crates enable the feature to use it).

use super::similarity::Similarity;
use crate::geometry::{Point3, TriMesh, Vec3};
use nalgebra::{Quaternion, UnitQuaternion};
use proptest::prelude::*;

/// Random similarity transforms: a rotation from a normalised quaternion with components in
/// `[-1, 1]` (near-zero draws replaced by the identity), a translation in `[-10, 10]^3`, and a
/// scale `exp(x)` with `x` in `[ln 0.01, ln 100]`.
///
/// ```
/// # #[cfg(feature = "proptest-support")] {
/// use proptest::prelude::*;
/// use curvest::synthetic::testing::similarity3;
/// proptest!(|(t in similarity3())| { prop_assert!(t.scale > 0.0); });
/// # }
/// ```
pub fn similarity3() -> impl Strategy<Value = Similarity> {
    let l = 100f64.ln();
    (
        prop::array::uniform4(-1.0f64..1.0),
        prop::array::uniform3(-10.0f64..10.0),
        -l..l,
    )
        .prop_map(|(q, t, ls)| {
            let q = Quaternion::new(q[0], q[1], q[2], q[3]);
            let rotation = if q.norm() > 1e-3 {
                UnitQuaternion::from_quaternion(q)
            } else {
                UnitQuaternion::identity()
            };
            Similarity {
                rotation,
                translation: Vec3::new(t[0], t[1], t[2]),
                scale: ls.exp(),
            }
        })
}

/// An `nx x ny` grid of vertices at `pos(i, j)` (row-major, `i` fastest), two triangles per
/// cell wound counter-clockwise in `(i, j)`: a small mesh for tests.
///
/// ```
/// # #[cfg(feature = "proptest-support")] {
/// use curvest::geometry::Point3;
/// use curvest::synthetic::testing::grid_mesh;
/// let m = grid_mesh(3, 2, |i, j| Point3::new(i as f64, j as f64, 0.0));
/// assert_eq!((m.vertex_count(), m.face_count()), (6, 4));
/// # }
/// ```
pub fn grid_mesh(nx: usize, ny: usize, pos: impl Fn(usize, usize) -> Point3) -> TriMesh {
    let mut p = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            p.push(pos(i, j));
        }
    }
    let mut t = Vec::new();
    for j in 0..ny.saturating_sub(1) {
        for i in 0..nx.saturating_sub(1) {
            let a = (j * nx + i) as u32;
            let (b, c, d) = (a + 1, a + nx as u32 + 1, a + nx as u32);
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    TriMesh::new(p, t).expect("a grid of at least 2 x 2 vertices is a valid mesh")
}
