//! The noise the bench applies has the requested standard deviation (DESIGN.md §1: per axis
//! `p x median edge length`), through the bench's own mesh-building path.

use curvest::eval::{bench_mesh, BenchConfig, Condition, SuiteKind};
use curvest::synthetic::{tessellate, SurfaceKind, Tessellation};

fn condition(surface: SurfaceKind, noise: f64) -> Condition {
    Condition {
        suite: SuiteKind::Noise,
        surface: surface.name().into(),
        tessellation: "regular".into(),
        target_faces: 3200,
        noise,
        reduction: 0.0,
    }
}

#[test]
fn displacement_has_the_requested_sigma() {
    let config = BenchConfig::quick();
    for (kind, p, seed) in [
        (SurfaceKind::Torus, 0.02, 11u64),
        (SurfaceKind::Helicoid, 0.05, 12),
        (SurfaceKind::Sphere, 0.2, 13),
    ] {
        let clean = bench_mesh(&config, &condition(kind, 0.0), seed).unwrap();
        let noisy = bench_mesh(&config, &condition(kind, p), seed).unwrap();
        let sigma = p * clean.mesh.median_edge_length();
        let n = clean.mesh.vertex_count();
        // the analytic normals, for the normal component
        let s = kind.surface();
        let synth = tessellate(s.as_ref(), Tessellation::Regular, 3200, 0).unwrap();
        assert_eq!(synth.mesh.positions, clean.mesh.positions);
        let (mut ss, mut sn, mut count_n) = (0.0, 0.0, 0usize);
        for i in 0..n {
            let d = noisy.mesh.positions[i] - clean.mesh.positions[i];
            ss += d.norm_squared();
            let nrm = synth.normals[i];
            if nrm.norm() > 0.5 {
                sn += d.dot(&nrm).powi(2);
                count_n += 1;
            }
        }
        // 3n independent N(0, sigma^2) components: the estimate s^2 = sum / 3n has relative
        // standard deviation sqrt(2 / 3n), so s / sigma has about sqrt(1 / 6n); n >= 1500 gives
        // 0.011: allow 5 standard deviations (0.055) for the three cases together.
        let s_all = (ss / (3 * n) as f64).sqrt();
        let tol_all = 5.0 * (1.0 / (6.0 * n as f64)).sqrt();
        assert!(n >= 1500, "{kind}: {n}");
        assert!(
            (s_all / sigma - 1.0).abs() < tol_all,
            "{kind}: {s_all} vs {sigma}"
        );
        // the normal component alone: n samples, relative sd of s about sqrt(1 / 2n)
        let s_n = (sn / count_n as f64).sqrt();
        let tol_n = 5.0 * (1.0 / (2.0 * count_n as f64)).sqrt();
        assert!(
            (s_n / sigma - 1.0).abs() < tol_n,
            "{kind}: {s_n} vs {sigma}"
        );
        // the truth and the mask do not move with the noise
        assert_eq!(clean.truth, noisy.truth);
        assert_eq!(clean.exclude, noisy.exclude);
    }
}

#[test]
fn noise_is_seeded_and_reproducible() {
    let config = BenchConfig::quick();
    let c = condition(SurfaceKind::Cylinder, 0.01);
    let a = bench_mesh(&config, &c, 1).unwrap();
    let b = bench_mesh(&config, &c, 1).unwrap();
    let d = bench_mesh(&config, &c, 2).unwrap();
    assert_eq!(a.mesh.positions, b.mesh.positions);
    assert_ne!(a.mesh.positions, d.mesh.positions);
}
