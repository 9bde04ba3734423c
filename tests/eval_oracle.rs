//! The bench scores the analytic values as exactly zero error, and a known bias as exactly that
//! error: the metrics can both pass and fail.

use curvest::curvature::{CurvatureEstimator, Surface};
use curvest::eval::{evaluate_mesh, BenchMesh, Oracle};
use curvest::field::{CurvatureField, PrincipalCurvatures};
use curvest::geometry::NormalWeighting;
use curvest::synthetic::{regular_grid, Noise, SurfaceKind};
use curvest::Result;

/// The oracle's values plus a constant `bias` on `k1` (so `k1 >= k2` still holds for
/// `bias >= 0`).
struct BiasedK1 {
    oracle: Oracle,
    bias: f64,
}

impl CurvatureEstimator for BiasedK1 {
    fn name(&self) -> &str {
        "biased-k1"
    }
    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        let mut f = self.oracle.estimate(surface)?;
        for p in f.values.iter_mut().flatten() {
            p.k1 += self.bias;
        }
        Ok(f)
    }
}

fn noisy(kind: SurfaceKind, seed: u64) -> BenchMesh {
    let s = kind.surface();
    let m = regular_grid(s.as_ref(), 24, 16).unwrap();
    let (m, _) = m.with_noise(&Noise::new(0.02, seed).unwrap()).unwrap();
    BenchMesh::from_synthetic(m, 2)
}

#[test]
fn oracle_scores_zero_on_every_surface() {
    for kind in SurfaceKind::ALL {
        let bm = noisy(kind, 3);
        let out = evaluate_mesh(&bm, &[], NormalWeighting::Area, true).unwrap();
        assert_eq!(out.len(), 1);
        let m = out[0].as_ref().unwrap().metrics;
        assert!(m.evaluated > 0, "{kind}");
        assert_eq!(m.unestimated, 0, "{kind}");
        // identical values: every difference is exactly 0.0, and atan2(0, |d1 . d1|) = 0
        for v in [
            m.rms_k1,
            m.rms_k2,
            m.rms_h,
            m.rms_k,
            m.median_abs_dh,
            m.p99_abs_dh,
        ] {
            assert_eq!(v, Some(0.0), "{kind}");
        }
        // the helicoid, torus, saddle, cone and cylinder have |k1 - k2| > 0.1 max|k| somewhere
        if kind != SurfaceKind::Sphere {
            assert!(m.angle_vertices > 0, "{kind}");
            assert_eq!(m.angle_d1_deg, Some(0.0), "{kind}");
        }
    }
}

#[test]
fn a_constant_bias_on_k1_scores_exactly_that_rms() {
    let bias = 0.125;
    for kind in [
        SurfaceKind::Torus,
        SurfaceKind::MonkeySaddle,
        SurfaceKind::EllipticCone,
    ] {
        let bm = noisy(kind, 5);
        let method = BiasedK1 {
            oracle: Oracle::new(bm.truth.clone()),
            bias,
        };
        let out = evaluate_mesh(&bm, &[&method], NormalWeighting::Area, false).unwrap();
        let m = out[0].as_ref().unwrap().metrics;
        // Each k1 error is (k1 + b) - k1 = b up to one rounding of the sum, |err| <= ulp(|k1| +
        // b) <= 2.3e-16 (max|k1| + b); for these surfaces max|k1| < 20 (the cone's k1 grows as
        // 1/(h - v) but the 2-ring of the apex is excluded), so 1e-13 bounds the RMS deviation.
        let rms = m.rms_k1.unwrap();
        assert!((rms - bias).abs() < 1e-13, "{kind}: {rms}");
        assert_eq!(m.rms_k2, Some(0.0), "{kind}");
        // dH = b / 2 up to the same rounding
        assert!((m.rms_h.unwrap() - bias / 2.0).abs() < 1e-13, "{kind}");
        assert!(
            (m.median_abs_dh.unwrap() - bias / 2.0).abs() < 1e-13,
            "{kind}"
        );
        assert!((m.p99_abs_dh.unwrap() - bias / 2.0).abs() < 1e-13, "{kind}");
        // dK = b k2: the RMS of b k2 over the evaluated vertices, computed independently
        let k2: Vec<f64> = bm
            .truth
            .iter()
            .zip(&bm.exclude)
            .filter(|(_, &x)| !x)
            .filter_map(|(t, _)| t.map(|t: PrincipalCurvatures| t.k2))
            .collect();
        let expect = (k2.iter().map(|k| (bias * k).powi(2)).sum::<f64>() / k2.len() as f64).sqrt();
        assert_eq!(k2.len(), m.evaluated);
        assert!(
            (m.rms_k.unwrap() - expect).abs() < 1e-12 * (1.0 + expect),
            "{kind}"
        );
        // directions are untouched
        assert_eq!(m.angle_d1_deg, Some(0.0));
        // and the bench must not score it as zero
        assert!(rms > 0.1);
    }
}

#[test]
fn oracle_rejects_a_mesh_of_another_size() {
    let a = noisy(SurfaceKind::Torus, 1);
    let s = SurfaceKind::Sphere.surface();
    let b = BenchMesh::from_synthetic(regular_grid(s.as_ref(), 8, 6).unwrap(), 2);
    let wrong = Oracle::new(a.truth.clone());
    let out = evaluate_mesh(&b, &[&wrong], NormalWeighting::Area, false).unwrap();
    assert!(out[0].is_err());
}
