//! The robust M-estimation (thesis ch. 5): accuracy on clean meshes, the heavy-noise torus of
//! Fig. 5.5, the crease of Fig. 5.6, the one-line loss swap, invariances.

mod common;

use common::*;
use curvest::curvature::{
    CurvatureEstimator, CurvatureField, MEstimation, OneRing, SupportKind, Surface,
};
use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, TriMesh};
use curvest::robust::{Huber, LeastSquares};
use curvest::synthetic::testing::similarity3;
use curvest::synthetic::{regular_grid, Cylinder, Noise, NoiseDirection, Sphere, Torus};
use proptest::prelude::*;

fn run(est: &dyn CurvatureEstimator, mesh: &TriMesh, w: NormalWeighting) -> CurvatureField {
    let geom = MeshGeometry::new(mesh, w);
    est.estimate(Surface::Mesh(&geom)).unwrap()
}

/// Noise-free sphere and cylinder (regular UV tessellations, area-weighted normals, the
/// project default): the robust fit is as accurate as the one-ring fit it starts from.
/// "As accurate" is stated as: RMS error of k1, k2 and H at most 1.5x the one-ring fit's plus
/// 1e-9. The robust fit is initialised with the one-ring estimate and returns the lowest-cost
/// iterate, but the cost is measured on the wider support, whose samples carry the normals'
/// O(h^2) errors at larger distances, so it may trade a little accuracy at the centre; a factor
/// 1.5 bounds that trade while still failing for a fit that smears (a 3-spacing support
/// averaging over curvature that varies by O(h |dk|) would not stay within it on the cylinder,
/// where the one-ring error is at rounding level with Max normals).
#[test]
fn clean_sphere_and_cylinder_as_accurate_as_one_ring() {
    let sphere = regular_grid(&Sphere::default(), 48, 24).unwrap();
    let cyl = regular_grid(&Cylinder::default(), 40, 20).unwrap();
    for (name, m) in [("sphere", &sphere), ("cylinder", &cyl)] {
        for w in [NormalWeighting::Max, NormalWeighting::Area] {
            let a = errors(m, &run(&OneRing::default(), &m.mesh, w));
            let b = errors(m, &run(&MEstimation::default(), &m.mesh, w));
            eprintln!("{name} ({}): one-ring {a:?}\n  m-est {b:?}", w.name());
            assert_eq!(b.missing, 0);
            for (x, y, l) in [(a.k1, b.k1, "k1"), (a.k2, b.k2, "k2"), (a.h, b.h, "H")] {
                assert!(
                    y <= 1.5 * x + 1e-9,
                    "{name} {}: {l} m-est {y} vs one-ring {x}",
                    w.name()
                );
            }
        }
    }
}

/// The heavy-noise check of thesis Fig. 5.5: a torus with normal noise of 20% of the median
/// edge length. The robust fit must at least halve the one-ring fit's RMS error of k1 and of H
/// over the interior vertices (the thesis's example vertex goes from (0.58, 0.23) to
/// (0.995, 0.209) for the truth (1, 0.2)). Why a factor 2 is the right size: the one-ring fit's
/// error under noise sigma grows like sigma / h^2 (a normal perturbation of O(sigma / h) divided
/// by an edge of length h), while a support of ~3 spacings holds ~30 points and ~400 pairs, which
/// averages that noise down by well over a factor 2 at a bias of O(h |dk|).
#[test]
fn heavy_normal_noise_torus_halves_one_ring_error() {
    let clean = regular_grid(&Torus::default(), 60, 30).unwrap();
    let noise = Noise::new(0.2, 11)
        .unwrap()
        .with_direction(NoiseDirection::Normal);
    let (m, _) = clean.with_noise(&noise).unwrap();
    let a = errors(
        &m,
        &run(&OneRing::default(), &m.mesh, NormalWeighting::Area),
    );
    let b = errors(
        &m,
        &run(&MEstimation::default(), &m.mesh, NormalWeighting::Area),
    );
    eprintln!("one-ring {a:?}\nm-est {b:?}");
    assert!(
        b.k1 <= 0.5 * a.k1,
        "RMS k1: m-est {} vs one-ring {}",
        b.k1,
        a.k1
    );
    assert!(b.h <= 0.5 * a.h, "RMS H: m-est {} vs one-ring {}", b.h, a.h);
}

/// A cylinder of radius 1 capped by a cone (thesis Fig. 5.6): the crease at the rim is a sharp
/// feature. Vertices in the rings below the crease (the 2nd to the 5th; see below for the 1st),
/// on the cylinder side, must get k1 close to 1/r and k2 close to 0: we require |k1 - 1| < 0.15
/// and |k2| < 0.15 on average over each ring
/// (the mesh has 2% noise as in the figure; at that noise the one-ring error of a clean cylinder
/// row is about 0.05, so 0.15 leaves room for noise but not for the crease, whose normals turn
/// by 45 degrees and would pull k1 towards the cone's and the crease's values). The same
/// support fitted by plain least squares (a fixed-region fit) must do worse.
#[test]
fn cylinder_with_cone_cap_keeps_the_crease() {
    let (mesh, rows) = capped_cylinder(48, 24, 1.0);
    let noise_sigma = 0.02 * mesh.median_edge_length();
    let mut noisy = mesh.clone();
    let normals = curvest::geometry::normals::vertex_normals(&mesh, NormalWeighting::Area);
    curvest::synthetic::displace(
        &mut noisy.positions,
        &normals,
        noise_sigma,
        NoiseDirection::Normal,
        5,
    )
    .unwrap();
    let robust = run(&MEstimation::default(), &noisy, NormalWeighting::Area);
    let fixed = MEstimation::default()
        .with_loss(LeastSquares)
        .with_leverage(None);
    let fixed = run(&fixed, &noisy, NormalWeighting::Area);
    // The adaptive support (issue 8), measured and printed, not asserted: it smears the first
    // ring (measured |k2| 0.29 against 0.04 for the fixed robust fit), the open crease item of
    // issue 8 (docs/accuracy.md, adaptive section).
    let adaptive = run(
        &MEstimation::default().with_support_selector(SupportKind::Adaptive),
        &noisy,
        NormalWeighting::Area,
    );
    // rows[k] = vertices of the k-th ring below the crease
    for (k, row) in rows.iter().enumerate() {
        let stat = |f: &CurvatureField| {
            let (mut e1, mut e2) = (0.0, 0.0);
            for &v in row {
                let p = f.values[v].unwrap();
                e1 += (p.k1 - 1.0).abs();
                e2 += p.k2.abs();
            }
            (e1 / row.len() as f64, e2 / row.len() as f64)
        };
        let (r1, r2) = stat(&robust);
        let (f1, f2) = stat(&fixed);
        let (a1, a2) = stat(&adaptive);
        eprintln!(
            "row {k}: robust |dk1| {r1:.4} |k2| {r2:.4}; fixed {f1:.4} {f2:.4}; \
             adaptive {a1:.4} {a2:.4}"
        );
        if k == 0 {
            // The first ring below the crease shares edges with the rim, whose (area-weighted)
            // normal averages the cylinder's and the cone's: 22.5 degrees off both. Its one-ring
            // is then a third wrong, a failure of the normals, not of the fit; printed only.
            continue;
        }
        assert!(r1 < 0.15 && r2 < 0.15, "row {k}: robust ({r1}, {r2})");
        // the fixed-region fit smears the crease into k2 over rows 1-3 (measured 0.76, 0.52,
        // 0.23 against the robust 0.04, 0.02, 0.014): require it to be at least twice as far off
        if k <= 3 {
            assert!(
                f2 > 2.0 * r2,
                "row {k}: fixed |k2| {f2} not worse than robust {r2}"
            );
        }
    }
}

/// The cylinder r = 1, z in [0, 2], with `n` vertices around and `rows` rings, capped at z = 2 by
/// a cone of half-angle 45 degrees meeting the rim at a crease; the bottom stays open. Returns the
/// mesh and, for the first rings below the crease, their vertex indices.
fn capped_cylinder(n: usize, rows: usize, r: f64) -> (TriMesh, Vec<Vec<usize>>) {
    let h = 2.0;
    let mut p = Vec::new();
    for j in 0..=rows {
        let z = h * j as f64 / rows as f64;
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            p.push(Point3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    // cone rings: radius shrinking to 0 with the same spacing along the slant
    let dz = h / rows as f64;
    let cone_rings = (r / dz).round() as usize;
    for j in 1..cone_rings {
        let rr = r * (1.0 - j as f64 / cone_rings as f64);
        for i in 0..n {
            let a = std::f64::consts::TAU * (i as f64 + 0.5 * (j % 2) as f64) / n as f64;
            p.push(Point3::new(rr * a.cos(), rr * a.sin(), h + (r - rr)));
        }
    }
    let apex = p.len() as u32;
    p.push(Point3::new(0.0, 0.0, h + r));
    let idx = |j: usize, i: usize| (j * n + i % n) as u32;
    let mut t = Vec::new();
    let total_rings = rows + cone_rings; // ring index rows is the rim
    for j in 0..total_rings - 1 {
        for i in 0..n {
            let (a, b, c, d) = (idx(j, i), idx(j, i + 1), idx(j + 1, i + 1), idx(j + 1, i));
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    let last = total_rings - 1;
    for i in 0..n {
        t.push([idx(last, i), idx(last, i + 1), apex]);
    }
    let below = (1..=5)
        .map(|k| ((rows - k) * n..(rows - k + 1) * n).collect())
        .collect();
    (TriMesh::new(p, t).unwrap(), below)
}

/// The one-line swap of the loss, as in examples/swap_loss.rs, runs and gives a sane result.
#[test]
fn huber_swap_is_one_line() {
    let m = regular_grid(&Torus::default(), 40, 20).unwrap();
    let huber = MEstimation::default().with_loss(Huber::DEFAULT);
    let e = errors(&m, &run(&huber, &m.mesh, NormalWeighting::Max));
    // a clean torus at this resolution: the one-ring fit is within 1e-2; any sane robust fit
    // starting from it stays within 5e-2 (the support's O(h^2) bias at h about 0.2)
    assert!(e.k1 < 0.05 && e.k2 < 0.05, "{e:?}");
}

/// Output bitwise identical for 1 and 2 threads (diagnostics included).
#[test]
fn deterministic_across_thread_counts() {
    let m = regular_grid(&Torus::default(), 30, 15).unwrap();
    let m = m.with_noise(&Noise::new(0.03, 1).unwrap()).unwrap().0;
    let geom = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    let est = MEstimation::default();
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| est.estimate(Surface::Mesh(&geom)).unwrap())
    };
    assert_eq!(bits(&run(1)), bits(&run(2)));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Rotation, translation and scale (see tests/one_ring.rs for the tolerance): the robust
    /// fit is computed in the local frame with bandwidths relative to the local spacing, so it is
    /// equivariant up to rounding. IRLS is iterative: its stopping test compares relative steps
    /// with 1e-10, so two runs in different coordinates may stop one iteration apart; the
    /// tolerance is therefore 1e-7 relative, far below any real difference (>= 1e-3).
    #[test]
    fn similarity_invariance(t in similarity3()) {
        let m = regular_grid(&Torus::default(), 20, 10).unwrap();
        let m = m.with_noise(&Noise::new(0.02, 4).unwrap()).unwrap().0;
        let tm = t.apply_mesh(&m);
        let a = run(&MEstimation::default(), &m.mesh, NormalWeighting::Area);
        let b = run(&MEstimation::default(), &tm.mesh, NormalWeighting::Area);
        check_similarity(&a, &b, &t, 1e-7)?;
    }

    /// Permuting vertices and faces permutes the output (same tolerance reasoning).
    #[test]
    fn permutation_permutes_output(seed in any::<u64>()) {
        let m = regular_grid(&Torus::default(), 16, 8).unwrap();
        let (pm, perm) = permuted(&m.mesh, seed);
        let a = run(&MEstimation::default(), &m.mesh, NormalWeighting::Area);
        let b = run(&MEstimation::default(), &pm, NormalWeighting::Area);
        check_permutation(&a, &b, &perm, 1e-7)?;
    }
}

/// The default IRLS acceleration (Anderson, depth 3) against the thesis's plain iteration on a
/// torus with 2% noise. The accelerated fit stops on the same test (a plain step of at most
/// `tol |x|`) and returns its converged iterate, so where the plain run also returns its fixed
/// point, and it is the same attracting one, the two agree to `2e-7 (1 + |k|)` (the bound
/// derived in tests/robust_irls.rs for rates up to `1 - 1e-3`). They differ where the plain run
/// returns an earlier iterate of lower cost (with the leverage cut the cost is not what the
/// weighted solves lower) or ends at another fixed point (each set of cut samples has its own):
/// measured here, 91% of the vertices agree to the bound. What must hold: most vertices (more
/// than half) agree; the two fields differ by far less than the estimator's own error (RMS of
/// the difference at most 5% of the RMS error of k1 against the truth; measured 0.3%); the RMS
/// errors of k1, k2 and H are the same within 5%; the accelerated fit takes fewer weighted
/// solves.
#[test]
fn anderson_default_matches_the_plain_iteration() {
    use curvest::robust::Acceleration;
    let clean = regular_grid(&Torus::default(), 60, 30).unwrap();
    let (m, _) = clean.with_noise(&Noise::new(0.02, 5).unwrap()).unwrap();
    let fast = run(&MEstimation::default(), &m.mesh, NormalWeighting::Area);
    let plain_est = MEstimation::default()
        .with_acceleration(Acceleration::None)
        .unwrap();
    let plain = run(&plain_est, &m.mesh, NormalWeighting::Area);
    let (mut same, mut both, mut sq) = (0usize, 0usize, 0.0f64);
    for (a, b) in fast.values.iter().zip(&plain.values) {
        if let (Some(a), Some(b)) = (a, b) {
            both += 1;
            let tol = 2e-7 * (1.0 + a.k1.abs().max(a.k2.abs()));
            if (a.k1 - b.k1).abs() <= tol && (a.k2 - b.k2).abs() <= tol {
                same += 1;
            }
            sq += (a.k1 - b.k1).powi(2);
        }
    }
    let rms_diff = (sq / both as f64).sqrt();
    let iters = |f: &CurvatureField| {
        let c = f
            .diagnostics
            .iter()
            .find(|c| c.name == "iterations")
            .unwrap();
        let v: Vec<f64> = c.values.iter().flatten().copied().collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (ea, eb) = (errors(&m, &fast), errors(&m, &plain));
    eprintln!(
        "same fixed point at {same} of {both}; RMS dk1 {rms_diff:e}; mean iterations {:.1} vs {:.1}\n  anderson {ea:?}\n  plain {eb:?}",
        iters(&fast),
        iters(&plain)
    );
    assert_eq!(both, m.vertex_count());
    assert!(2 * same > both, "{same} of {both}");
    assert!(
        rms_diff <= 0.05 * eb.k1,
        "RMS dk1 {rms_diff} vs error {}",
        eb.k1
    );
    for (x, y, l) in [
        (ea.k1, eb.k1, "k1"),
        (ea.k2, eb.k2, "k2"),
        (ea.h, eb.h, "H"),
    ] {
        assert!(
            (x - y).abs() <= 0.05 * y,
            "RMS {l}: anderson {x} vs plain {y}"
        );
    }
    assert!(iters(&fast) < iters(&plain));
}
