//! Laws of the bench's metrics: invariance under a permutation of the vertices, homogeneity
//! under a uniform scaling of every curvature, and thread safety of the oracle.

use curvest::eval::{mesh_metrics, Oracle};
use curvest::field::{CurvatureField, PrincipalCurvatures};
use curvest::geometry::Vec3;
use proptest::prelude::*;

fn pc(k1: f64, k2: f64, angle: f64) -> PrincipalCurvatures {
    PrincipalCurvatures::from_values(k1, k2, Vec3::new(angle.cos(), angle.sin(), 0.0), Vec3::z())
}

/// `(k1, k2, angle of d1)` of one vertex.
type Values = (f64, f64, f64);
/// (truth, estimate, excluded) per vertex.
type Case = Vec<(Values, Values, bool)>;

fn case() -> impl Strategy<Value = Case> {
    let v = (-5.0..5.0f64, -5.0..5.0f64, 0.0..std::f64::consts::PI);
    proptest::collection::vec((v.clone(), v, proptest::bool::weighted(0.2)), 5..60)
}

fn build(
    data: &[(Values, Values, bool)],
    scale: f64,
) -> (Vec<Option<PrincipalCurvatures>>, CurvatureField, Vec<bool>) {
    let truth = data
        .iter()
        .map(|(t, _, _)| Some(pc(t.0 * scale, t.1 * scale, t.2)))
        .collect();
    let est = data
        .iter()
        .map(|(_, e, _)| Ok(pc(e.0 * scale, e.1 * scale, e.2)))
        .collect();
    let excl = data.iter().map(|x| x.2).collect();
    (truth, CurvatureField::from_results(est), excl)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Reversing the vertex order changes no metric beyond summation rounding (sums of at most
    /// 60 terms: relative error below 60 ulp, 1e-13 is a safe bound).
    #[test]
    fn permutation_invariant(data in case()) {
        let (t, f, x) = build(&data, 1.0);
        let mut rev = data.clone();
        rev.reverse();
        let (tr, fr, xr) = build(&rev, 1.0);
        let a = mesh_metrics(&t, &x, &f).unwrap();
        let b = mesh_metrics(&tr, &xr, &fr).unwrap();
        prop_assert_eq!(a.evaluated, b.evaluated);
        prop_assert_eq!(a.angle_vertices, b.angle_vertices);
        let close = |p: Option<f64>, q: Option<f64>| match (p, q) {
            (Some(p), Some(q)) => (p - q).abs() <= 1e-13 * (1.0 + p.abs()),
            (None, None) => true,
            _ => false,
        };
        prop_assert!(close(a.rms_k1, b.rms_k1) && close(a.rms_h, b.rms_h) && close(a.rms_k, b.rms_k));
        // order statistics do not depend on the order at all
        prop_assert_eq!(a.median_abs_dh, b.median_abs_dh);
        prop_assert_eq!(a.p99_abs_dh, b.p99_abs_dh);
        prop_assert!(close(a.angle_d1_deg, b.angle_d1_deg));
    }

    /// Scaling every curvature by s = 2 (exact in binary) scales the errors of k1, k2, H and
    /// the |dH| quantiles by exactly 2, that of K by exactly 4, and leaves the direction
    /// threshold's vertex set and the angles unchanged.
    #[test]
    fn homogeneous_in_curvature(data in case()) {
        let (t, f, x) = build(&data, 1.0);
        let (t2, f2, x2) = build(&data, 2.0);
        let a = mesh_metrics(&t, &x, &f).unwrap();
        let b = mesh_metrics(&t2, &x2, &f2).unwrap();
        let times = |p: Option<f64>, k: f64| p.map(|v| v * k);
        prop_assert_eq!(times(a.rms_k1, 2.0), b.rms_k1);
        prop_assert_eq!(times(a.rms_k2, 2.0), b.rms_k2);
        prop_assert_eq!(times(a.rms_h, 2.0), b.rms_h);
        prop_assert_eq!(times(a.rms_k, 4.0), b.rms_k);
        prop_assert_eq!(times(a.median_abs_dh, 2.0), b.median_abs_dh);
        prop_assert_eq!(times(a.p99_abs_dh, 2.0), b.p99_abs_dh);
        prop_assert_eq!(a.angle_vertices, b.angle_vertices);
        prop_assert_eq!(a.angle_d1_deg, b.angle_d1_deg);
    }
}

#[test]
fn oracle_is_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Oracle>();
}
