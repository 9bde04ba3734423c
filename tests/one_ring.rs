//! Accuracy, convergence and invariance of the one-ring fit (thesis ch. 4) and of the
//! curvature-derivative fit (thesis §4.4).

mod common;

use common::*;
use curvest::curvature::{CurvatureEstimator, OneRing, Surface};
use curvest::geometry::{MeshGeometry, NormalWeighting};
use curvest::synthetic::testing::similarity3;
use curvest::synthetic::{
    icosphere, regular_grid, Cylinder, Helicoid, MonkeySaddle, Sphere, Torus,
};
use proptest::prelude::*;

fn one_ring_errors(m: &curvest::synthetic::SyntheticMesh, w: NormalWeighting) -> Errors {
    let geom = MeshGeometry::new(&m.mesh, w);
    let field = OneRing::default().estimate(Surface::Mesh(&geom)).unwrap();
    errors(m, &field)
}

/// Convergence: the RMS error of k1 and k2 over the evaluated vertices falls at least linearly
/// with the edge length.
///
/// Why linear: the fit regresses normal differences on edge vectors. With normals that carry an
/// error of O(h^2) (Max's weighting, the thesis's choice, is O(h^2) on smooth surfaces and exact
/// on spheres; area weighting is O(h^2) only at vertices with centrally symmetric rings and O(h)
/// elsewhere, e.g. at the icosphere's irregular vertices, where no normal-difference method can
/// converge: an O(h) normal error over an edge of length h is an O(1) curvature error) and true normal
/// differences dn = S e + O(h^2), the tensor is recovered with an error O(h^2) / O(h) = O(h)
/// in general (thesis §4.2; Rusinkiewicz 2004 reports the same order for his per-face fit); on
/// symmetric regular stencils the O(h) terms cancel and the order is 2. So over a halving of h the
/// error must fall by at least a factor 2: we require the least-squares slope of log(error)
/// against log(h) over three resolutions to be at least 0.9 (10% allowance for the higher-order
/// terms at the coarsest level, where h/R is about 0.2) and each step to decrease the error.
#[test]
fn error_falls_at_least_linearly_with_edge_length() {
    let torus = Torus::default();
    let cyl = Cylinder::default();
    let hel = Helicoid::default();
    let sad = MonkeySaddle::default();
    let uv = Sphere::default();
    type Build<'a> = Box<dyn Fn(usize) -> curvest::synthetic::SyntheticMesh + 'a>;
    let cases: Vec<(&str, Build)> = vec![
        (
            "icosphere",
            Box::new(|k| icosphere(k as u32 + 2, 1.0).unwrap()),
        ),
        (
            "uv-sphere",
            Box::new(|k| regular_grid(&uv, 24 << k, 12 << k).unwrap()),
        ),
        (
            "torus",
            Box::new(|k| regular_grid(&torus, 30 << k, 15 << k).unwrap()),
        ),
        (
            "cylinder",
            Box::new(|k| regular_grid(&cyl, 20 << k, 10 << k).unwrap()),
        ),
        (
            "helicoid",
            Box::new(|k| regular_grid(&hel, 12 << k, 24 << k).unwrap()),
        ),
        (
            "monkey-saddle",
            Box::new(|k| regular_grid(&sad, 12 << k, 12 << k).unwrap()),
        ),
    ];
    for (name, build) in &cases {
        // Max's normals (the thesis's choice, O(h^2)). Area-weighted normals, the project's
        // default for noisy data, are O(h) at uneven rings (the icosphere's, the UV sphere's
        // polar fans): measured slopes there are about 0.5 and 0, a property of the normals that
        // no normal-difference fit can undo, so they are not used for the order test.
        for &w in &[NormalWeighting::Max] {
            let mut hs = Vec::new();
            let mut e1 = Vec::new();
            let mut e2 = Vec::new();
            for k in 0..3 {
                let m = build(k);
                let e = one_ring_errors(&m, w);
                assert_eq!(e.missing, 0, "{name}: unestimated vertices");
                hs.push(m.mesh.mean_edge_length());
                e1.push(e.k1);
                e2.push(e.k2);
            }
            let w = w.name();
            for (label, err) in [("k1", &e1), ("k2", &e2)] {
                // An exact method on this surface (error at rounding level) trivially converges.
                if err.iter().all(|&x| x < 1e-10) {
                    eprintln!("{name} ({w} normals) {label}: exact ({err:?})");
                    continue;
                }
                let s = loglog_slope(&hs, err);
                eprintln!("{name} ({w} normals) {label}: errors {err:?}, slope {s:.2}");
                assert!(
                    err[1] < err[0] && err[2] < err[1],
                    "{name} ({w}) {label}: errors {err:?} not decreasing (h = {hs:?})"
                );
                assert!(
                    s >= 0.9,
                    "{name} ({w}) {label}: slope {s:.3}, errors {err:?}"
                );
            }
        }
    }
}

/// A regular torus of about 10K vertices: the RMS error of k1 and k2 is below 1% of max|k|
/// (max|k| = 1/a = 1 for the default torus c = 2, a = 1). The bound follows from the second-order
/// behaviour on a regular stencil: with h about 0.09 along the tube and 0.19 around the ring at
/// the outer equator, the leading error term c h^2 |k'| stays below 1e-2 for the O(1) constants
/// of this surface; the convergence test above checks the order itself.
#[test]
fn regular_torus_10k_within_one_percent() {
    let m = regular_grid(&Torus::default(), 140, 70).unwrap();
    assert!((9000..11000).contains(&m.vertex_count()));
    let e = one_ring_errors(&m, NormalWeighting::Area);
    let max_k = 1.0;
    assert!(e.k1 < 0.01 * max_k, "RMS k1 = {}", e.k1);
    assert!(e.k2 < 0.01 * max_k, "RMS k2 = {}", e.k2);
}

/// On a sphere every derivative of curvature vanishes. With Max's normals, exact on meshes
/// inscribed in a sphere, every one-ring tensor is (1/R) I up to rounding, in frames that differ
/// from vertex to vertex; the derivative fit re-expresses the neighbours' tensors in the centre's
/// frame and differences them, so C must vanish up to rounding amplified by the 7x7 solve
/// (condition about (R/h)^2 = 1e3 at level 3): we require RMS |C| below 1e-9 / R^2, on the
/// icosphere and on a UV sphere (whose frames turn fastest near the poles).
#[test]
fn derivative_of_sphere_is_about_zero() {
    let uv = Sphere::default();
    for m in [
        icosphere(3, 1.0).unwrap(),
        regular_grid(&uv, 48, 24).unwrap(),
    ] {
        let geom = MeshGeometry::new(&m.mesh, NormalWeighting::Max);
        let f = OneRing::default()
            .with_derivatives(true)
            .estimate(Surface::Mesh(&geom))
            .unwrap();
        let d = f.derivatives.as_ref().unwrap();
        let mut s = 0.0;
        for c in d.iter() {
            let c = c.expect("every icosphere vertex has a derivative");
            s += c.c.iter().map(|x| x * x).sum::<f64>();
        }
        let rms = (s / d.len() as f64).sqrt();
        assert!(rms < 1e-9, "RMS |C| on a sphere = {rms}");
    }
}

/// On a torus the fit matches the analytic derivative of curvature: the error, relative to the
/// largest analytic entry, falls with the resolution and is below 15% at the finest of two
/// resolutions. (C is the derivative of estimated curvatures: an O(h) method differentiated over
/// edges of length h, so only O(1) accuracy is guaranteed in general and O(h) on regular
/// stencils, where the curvature error is a smooth O(h^2) field; the 15% bound is the O(h)
/// bound with h about 0.1 and the constant of the torus's third derivatives, which are below
/// 1.5 in these units.)
#[test]
fn derivative_of_torus_matches_analytic() {
    let mut prev = f64::INFINITY;
    for (nu, nv) in [(80, 40), (160, 80)] {
        let m = regular_grid(&Torus::default(), nu, nv).unwrap();
        let geom = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
        let f = OneRing::default()
            .with_derivatives(true)
            .estimate(Surface::Mesh(&geom))
            .unwrap();
        let rel = derivative_error(&m, &f);
        assert!(
            rel < prev,
            "{nu}x{nv}: relative error {rel} not below {prev}"
        );
        prev = rel;
    }
    assert!(prev < 0.15, "relative derivative error {prev}");
}

/// The output is bitwise identical for 1 and 2 threads.
#[test]
fn deterministic_across_thread_counts() {
    let m = regular_grid(&Torus::default(), 60, 30).unwrap();
    let m = m
        .with_noise(&curvest::synthetic::Noise::new(0.02, 3).unwrap())
        .unwrap()
        .0;
    let geom = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    let est = OneRing::default().with_derivatives(true);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| est.estimate(Surface::Mesh(&geom)).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(bits(&a), bits(&b));
}

/// Flipping every face negates the normals, so k1 becomes -k2 and k2 becomes -k1 (DESIGN.md §1).
#[test]
fn flipping_faces_negates_and_swaps() {
    let m = regular_grid(&MonkeySaddle::default(), 20, 20).unwrap();
    let geom = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    let flipped = m.mesh.flipped();
    let geom_f = MeshGeometry::new(&flipped, NormalWeighting::Area);
    let a = OneRing::default().estimate(Surface::Mesh(&geom)).unwrap();
    let b = OneRing::default().estimate(Surface::Mesh(&geom_f)).unwrap();
    for (p, q) in a.values.iter().zip(&b.values) {
        let (p, q) = (p.unwrap(), q.unwrap());
        // rounding: the same sums with negated terms, relative 1e-12 of |k| + 1
        let tol = 1e-12 * (1.0 + p.k1.abs() + p.k2.abs());
        assert!((p.k1 + q.k2).abs() < tol && (p.k2 + q.k1).abs() < tol);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Rotation and translation leave k1, k2 unchanged and rotate d1, d2; a uniform scale s
    /// divides k by s and C by s^2. Compared against the estimate on the untransformed mesh:
    /// both are the same computation in different coordinates, so they agree up to rounding
    /// (relative 1e-9 covers the condition number of the 5x5 systems, about 1e4 here, times
    /// 1e-16, with margin). Directions are compared only where |k1 - k2| is not tiny.
    #[test]
    fn similarity_invariance(t in similarity3()) {
        let m = regular_grid(&Torus::default(), 24, 12).unwrap();
        let tm = t.apply_mesh(&m);
        let est = OneRing::default().with_derivatives(true);
        let ga = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
        let gb = MeshGeometry::new(&tm.mesh, NormalWeighting::Area);
        let a = est.estimate(Surface::Mesh(&ga)).unwrap();
        let b = est.estimate(Surface::Mesh(&gb)).unwrap();
        check_similarity(&a, &b, &t, 1e-9)?;
    }

    /// Permuting the vertex and face order permutes the output.
    #[test]
    fn permutation_permutes_output(seed in any::<u64>()) {
        let m = regular_grid(&Torus::default(), 20, 10).unwrap();
        let (pm, perm) = permuted(&m.mesh, seed);
        let ga = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
        let gb = MeshGeometry::new(&pm, NormalWeighting::Area);
        let a = OneRing::default().estimate(Surface::Mesh(&ga)).unwrap();
        let b = OneRing::default().estimate(Surface::Mesh(&gb)).unwrap();
        check_permutation(&a, &b, &perm, 1e-10)?;
    }
}
