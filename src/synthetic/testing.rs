//! proptest strategies for tests (compiled for the crate's unit tests and with the cargo
//! feature `proptest-support`, which the crate's own dev-dependency on itself turns on for
//! `tests/` and `benches/`; other crates enable the feature to use it).

use super::similarity::Similarity;
use crate::geometry::Vec3;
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
