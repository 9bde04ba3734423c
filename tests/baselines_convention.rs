//! The shared output convention (DESIGN.md §1, §2) and the invariances, checked for every
//! baseline of `curvest::curvature::baselines::all()`.

mod common;

use common::*;
use curvest::curvature::baselines;
use curvest::curvature::Surface;
use curvest::field::Status;
use curvest::geometry::CloudGeometry;
use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, PointCloud, TriMesh};
use curvest::synthetic::testing::similarity3;
use curvest::synthetic::{icosphere, regular_grid, MonkeySaddle, Torus};
use proptest::prelude::*;

#[test]
fn every_baseline_is_send_sync_and_named() {
    fn assert_send_sync<T: Send + Sync + ?Sized>(_: &T) {}
    let all = baselines::all();
    let names: Vec<&str> = all.iter().map(|e| e.name()).collect();
    assert_eq!(
        names,
        [
            "rusinkiewicz",
            "meyer",
            "normal-cycle",
            "cubic-fit",
            "integral-invariant",
            "normal-sections"
        ]
    );
    for e in &all {
        assert_send_sync(e.as_ref());
        assert!(!e.supports_clouds());
    }
}

/// Sign, ordering and frame on a sphere of radius 2 with outward normals (area-weighted vertex
/// normals, the default), and on the same sphere with every face flipped.
///
/// * every vertex has an estimate, `k1 >= k2`, and `H > 0`; `H` within 30% of 1/R (the
///   worst baseline here is the normal-section method, whose chord bias is at most
///   l_max^2 / (6 l_min^2) ~ 0.25 on this icosphere, see its accuracy test);
/// * `d1`, `d2` unit, orthogonal, and `d1 x d2 = n` (the vertex normal) to 1e-12;
/// * flipped: the normals are exactly negated (the cross products change sign exactly), every
///   method's computation is the same with negated signs, so `k1' = -k2` and `k2' = -k1` up
///   to rounding, 1e-9 relative (the per-face frames and orderings change, so the sums are
///   formed in a different order; 1e-9 covers the conditioning of the small solves).
#[test]
fn sign_ordering_and_frame_on_sphere_and_flipped_sphere() {
    let r = 2.0;
    let m = icosphere(3, r).unwrap();
    let flipped = m.mesh.flipped();
    let g = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    let gf = MeshGeometry::new(&flipped, NormalWeighting::Area);
    for e in baselines::all() {
        let a = e.estimate(Surface::Mesh(&g)).unwrap();
        let b = e.estimate(Surface::Mesh(&gf)).unwrap();
        assert_eq!(a.len(), m.vertex_count());
        for v in 0..m.vertex_count() {
            let p = a.values[v].unwrap_or_else(|| panic!("{}: vertex {v} missing", e.name()));
            let q = b.values[v].unwrap();
            let n = g.vertex_normals[v];
            assert!(p.k1 >= p.k2 && q.k1 >= q.k2, "{}", e.name());
            assert!(
                p.mean() > 0.7 / r && p.mean() < 1.3 / r,
                "{}: H = {}",
                e.name(),
                p.mean()
            );
            assert!((p.d1.norm() - 1.0).abs() < 1e-12 && (p.d2.norm() - 1.0).abs() < 1e-12);
            assert!(p.d1.dot(&p.d2).abs() < 1e-12);
            assert!((p.d1.cross(&p.d2) - n).norm() < 1e-12, "{}", e.name());
            assert!((q.d1.cross(&q.d2) + n).norm() < 1e-12, "{}", e.name());
            let tol = 1e-9 / r;
            assert!(
                (q.k1 + p.k2).abs() < tol && (q.k2 + p.k1).abs() < tol,
                "{}: ({}, {}) flipped to ({}, {})",
                e.name(),
                p.k1,
                p.k2,
                q.k1,
                q.k2
            );
        }
    }
}

/// A saddle's `k1 > 0 > k2` whatever the orientation (DESIGN.md §1): on the monkey saddle away
/// from its flat centre and from the boundary, `K < 0` for every method and both orientations.
#[test]
fn saddle_keeps_its_sign_pattern_when_flipped() {
    let m = regular_grid(&MonkeySaddle::default(), 24, 24).unwrap();
    let ex = m.exclusion_mask();
    let flipped = m.mesh.flipped();
    for mesh in [&m.mesh, &flipped] {
        let g = MeshGeometry::new(mesh, NormalWeighting::Area);
        for e in baselines::all() {
            let f = e.estimate(Surface::Mesh(&g)).unwrap();
            for (v, p) in m.mesh.positions.iter().enumerate() {
                // in 0.3 <= rho <= 0.9, |K| = 36 rho^2 / (1 + 9 rho^4)^2 >= 0.6 and
                // max |k_i| <= 3.1, so min |k_i| = |K| / max |k_i| >= 0.19, above every
                // baseline's error at this resolution (their accuracy tests)
                let rho = (p.x * p.x + p.y * p.y).sqrt();
                if ex[v] || !(0.3..=0.9).contains(&rho) {
                    continue;
                }
                let q = f.values[v].unwrap();
                assert!(q.k1 > 0.0 && q.k2 < 0.0, "{} at {v}: {q:?}", e.name());
            }
        }
    }
}

/// An isolated vertex (in no face) and a vertex whose only face is degenerate get `None` with
/// a status, never NaN; the rest of the mesh is unaffected; every value is finite.
#[test]
fn isolated_and_degenerate_vertices_are_empty_not_nan() {
    let m = regular_grid(&Torus::default(), 16, 8).unwrap();
    let mut mesh = m.mesh.clone();
    let iso = mesh.positions.len() as u32;
    mesh.positions.push(Point3::new(10.0, 0.0, 0.0));
    // a collinear (zero-area) face on three new vertices
    let d = iso + 1;
    mesh.positions.extend([
        Point3::new(20.0, 0.0, 0.0),
        Point3::new(21.0, 0.0, 0.0),
        Point3::new(22.0, 0.0, 0.0),
    ]);
    mesh.triangles.push([d, d + 1, d + 2]);
    let mesh = TriMesh::new(mesh.positions, mesh.triangles).unwrap();
    let g = MeshGeometry::new(&mesh, NormalWeighting::Area);
    let g0 = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    for e in baselines::all() {
        let f = e.estimate(Surface::Mesh(&g)).unwrap();
        let f0 = e.estimate(Surface::Mesh(&g0)).unwrap();
        assert_eq!(f.len(), mesh.vertex_count());
        for v in [iso, d, d + 1, d + 2] {
            assert!(f.values[v as usize].is_none(), "{}: vertex {v}", e.name());
            assert!(!f.status[v as usize].has_estimate());
        }
        assert_eq!(f.status[iso as usize], Status::NoNormal);
        assert!(f.missing_counts().iter().map(|c| c.1).sum::<usize>() == 4);
        for p in f.values.iter().flatten() {
            assert!(p.is_finite());
        }
        // the torus part is the same computation on the same data (except for the integral
        // invariant, whose default radius is relative to the mean edge length, which the extra
        // face changes)
        if e.name() != "integral-invariant" {
            let (b, b0) = (bits(&f), bits(&f0));
            assert!(b[..b0.len()] == b0[..], "{}: torus part changed", e.name());
        }
    }
}

/// Point clouds are not supported: a typed error, no panic.
#[test]
fn clouds_are_rejected_with_a_typed_error() {
    let cloud = PointCloud::new(vec![Point3::origin(); 3], None).unwrap();
    let cg = CloudGeometry {
        cloud: &cloud,
        normals: vec![curvest::geometry::Vec3::z(); 3],
    };
    for e in baselines::all() {
        let r = e.estimate(Surface::Cloud(&cg));
        assert!(
            matches!(r, Err(curvest::Error::Unsupported(_))),
            "{}",
            e.name()
        );
    }
}

/// Bitwise identical output for 1 and 2 threads (gathering, per-thread scratch that does not
/// influence results).
#[test]
fn deterministic_across_thread_counts() {
    let m = regular_grid(&Torus::default(), 32, 16).unwrap();
    let (m, _) = m
        .with_noise(&curvest::synthetic::Noise::new(0.02, 7).unwrap())
        .unwrap();
    let g = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    let mut all = baselines::all();
    all.push(Box::new(
        baselines::Rusinkiewicz::default().with_derivatives(true),
    ));
    for e in all {
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| e.estimate(Surface::Mesh(&g)).unwrap())
        };
        assert_eq!(bits(&run(1)), bits(&run(2)), "{}", e.name());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Rotation and translation leave k1, k2 unchanged and rotate d1, d2; a uniform scale s
    /// divides k by s (every baseline's radius is relative to the mean edge length by default,
    /// so it scales with the mesh). Both runs are the same computation in different
    /// coordinates, so they agree up to rounding: coordinates carry a relative error of about
    /// 1e-16 (|t| + s diam) / (s h) <= 1e-16 * 10 / (0.01 * 0.4) ~ 3e-13 of an edge for the
    /// strategy's extremes, curvatures (second differences) about that over h k ~ 0.4, and the
    /// small solves amplify it by their condition numbers (below 1e3 here): 1e-8 relative has a
    /// margin of 10 over that. Directions are compared where |k1 - k2| is not tiny.
    #[test]
    fn similarity_invariance(t in similarity3()) {
        let m = regular_grid(&Torus::default(), 20, 10).unwrap();
        let tm = t.apply_mesh(&m);
        let ga = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
        let gb = MeshGeometry::new(&tm.mesh, NormalWeighting::Area);
        let mut all = baselines::all();
        all.push(Box::new(baselines::Rusinkiewicz::default().with_derivatives(true)));
        for e in all {
            let a = e.estimate(Surface::Mesh(&ga)).unwrap();
            let b = e.estimate(Surface::Mesh(&gb)).unwrap();
            check_similarity(&a, &b, &t, 1e-8)
                .map_err(|err| TestCaseError::fail(format!("{}: {err}", e.name())))?;
        }
    }
}

/// `d1` is the direction of the larger curvature, for every method (the normal cycle's and
/// the integral invariant's eigenvectors swap, so this is where a wrong mapping would show).
/// On the torus (c = 2, a = 1, 48 x 24, analytic normals) k1 = 1 along the tube and
/// k2 = cos v / (2 + cos v) <= 1/3, a gap of at least 2/3. A tensor error e turns the
/// eigenvectors by about e / gap; every baseline's tensor error here is below about 0.1 (their
/// accuracy tests), so the angle error is below 0.15 rad: we require it below 0.25 rad at 90% of
/// the vertices (a swapped mapping gives pi/2 everywhere).
#[test]
fn d1_is_the_direction_of_the_larger_curvature() {
    let m = regular_grid(&Torus::default(), 48, 24).unwrap();
    let g = MeshGeometry::with_normals(&m.mesh, m.normals.clone()).unwrap();
    for e in baselines::all() {
        let f = e.estimate(Surface::Mesh(&g)).unwrap();
        let angles: Vec<f64> = f
            .values
            .iter()
            .zip(&m.curvature)
            .map(|(p, t)| p.unwrap().d1.dot(&t.unwrap().d1).abs().min(1.0).acos())
            .collect();
        let q90 = quantile(angles, 0.9);
        assert!(
            q90 < 0.25,
            "{}: 90% quantile of the d1 angle error {q90}",
            e.name()
        );
    }
}

/// Every baseline on every test surface and every irregular tessellation of the accuracy
/// protocol (thesis §6.2–6.3; about 1000 faces each): no panic, every evaluated vertex (outside
/// the exclusion mask) estimated, every value finite.
#[test]
fn every_tessellation_is_estimated() {
    use curvest::synthetic::{tessellate, SurfaceKind, Tessellation};
    let mut kinds = Tessellation::IRREGULAR.to_vec();
    kinds.push(Tessellation::Reduced(0.7));
    for s in SurfaceKind::ALL {
        let surface = s.surface();
        for t in &kinds {
            let m = tessellate(surface.as_ref(), *t, 1000, 3).unwrap();
            let g = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
            let ex = m.exclusion_mask();
            for e in baselines::all() {
                let f = e.estimate(Surface::Mesh(&g)).unwrap();
                for v in (0..m.vertex_count()).filter(|&v| !ex[v]) {
                    let p = f.values[v];
                    assert!(
                        p.is_some_and(|p| p.is_finite()),
                        "{} on {} {}: vertex {v} {:?}",
                        e.name(),
                        s.name(),
                        t.name(),
                        f.status[v]
                    );
                }
            }
        }
    }
}
