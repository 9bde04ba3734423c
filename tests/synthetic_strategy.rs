//! The `similarity3()` strategy is usable from integration tests (through the crate's
//! dev-dependency on itself with the `proptest-support` feature).

use curvest::synthetic::{icosphere, testing::similarity3};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// A transformed icosphere of radius 1 is a sphere of radius s about t: every vertex is at
    /// distance s from t, the normal is (p - t) / s, and k1 = k2 = 1 / s (exact up to rounding,
    /// relative 1e-12).
    #[test]
    fn transformed_icosphere_is_a_sphere(t in similarity3()) {
        let m = t.apply_mesh(&icosphere(1, 1.0).unwrap());
        let s = t.scale;
        for i in 0..m.vertex_count() {
            let r = m.mesh.positions[i].coords - t.translation;
            prop_assert!((r.norm() - s).abs() < 1e-12 * (s + t.translation.norm()));
            prop_assert!((m.normals[i] - r / s).norm() < 1e-9);
            let k = m.curvature[i].unwrap();
            prop_assert!((k.k1 * s - 1.0).abs() < 1e-12 && (k.k2 * s - 1.0).abs() < 1e-12);
        }
    }
}
