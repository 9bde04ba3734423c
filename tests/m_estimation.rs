//! The robust M-estimation (thesis ch. 5): accuracy on clean meshes, the heavy-noise torus of
//! Fig. 5.5, the crease of Fig. 5.6, the one-line loss swap, invariances.

mod common;

use common::*;
use curvest::curvature::{
    Adaptive, CurvatureEstimator, MEstimation, OneRing, SupportKind, Surface,
};
use curvest::field::CurvatureField;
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
            let b = errors(m, &run(&MEstimation::thesis(), &m.mesh, w));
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
        &run(&MEstimation::thesis(), &m.mesh, NormalWeighting::Area),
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
    let robust = run(&MEstimation::thesis(), &noisy, NormalWeighting::Area);
    let fixed = MEstimation::thesis()
        .with_loss(LeastSquares)
        .with_leverage(None);
    let fixed = run(&fixed, &noisy, NormalWeighting::Area);
    // The adaptive support (issue 8) is held to the same bound as the robust fit below (the
    // bound is about what keeping the crease out means at this noise, not about the method).
    // Before its scale-jump stop (`Adaptive::scale_jump`) it smeared row 1 (measured |k2| 0.29
    // against 0.04 for the fixed robust fit); docs/accuracy.md, adaptive section.
    let adaptive = run(
        &MEstimation::thesis().with_support_selector(SupportKind::Adaptive),
        &noisy,
        NormalWeighting::Area,
    );
    // The one-step refit ([`FitModel::JointRefit`]), fixed and adaptive, is held to the same
    // bound. It smears more than the plain model beside this curved crease, which its trust
    // region (relative to |S|, here about 1) does not catch: measured row 1 |k2| 0.079 against
    // 0.041 (fixed) and 0.12 against 0.032 (adaptive), row 0 |dk1| 0.53 against 0.16 and 1.38
    // against 0.19 (docs/accuracy.md, "The refit's trust region"); why it is not the default.
    let refit = |sel: SupportKind| {
        let est = MEstimation::thesis()
            .with_support_selector(sel)
            .with_fit_model(curvest::fit::FitModel::JointRefit);
        run(&est, &noisy, NormalWeighting::Area)
    };
    let (refit, adaptive_refit) = (refit(SupportKind::Fixed), refit(SupportKind::Adaptive));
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
        let (j1, j2) = stat(&refit);
        let (b1, b2) = stat(&adaptive_refit);
        eprintln!(
            "row {k}: robust |dk1| {r1:.4} |k2| {r2:.4}; fixed {f1:.4} {f2:.4}; \
             adaptive {a1:.4} {a2:.4}; refit {j1:.4} {j2:.4}; adaptive refit {b1:.4} {b2:.4}"
        );
        if k == 0 {
            // The first ring below the crease shares edges with the rim, whose (area-weighted)
            // normal averages the cylinder's and the cone's: 22.5 degrees off both. Its one-ring
            // is then a third wrong, a failure of the normals, not of the fit; printed only.
            continue;
        }
        assert!(r1 < 0.15 && r2 < 0.15, "row {k}: robust ({r1}, {r2})");
        assert!(a1 < 0.15 && a2 < 0.15, "row {k}: adaptive ({a1}, {a2})");
        assert!(j1 < 0.15 && j2 < 0.15, "row {k}: refit ({j1}, {j2})");
        assert!(
            b1 < 0.15 && b2 < 0.15,
            "row {k}: adaptive refit ({b1}, {b2})"
        );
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
    let huber = MEstimation::thesis().with_loss(Huber::DEFAULT);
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
    let est = MEstimation::thesis();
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
        let a = run(&MEstimation::thesis(), &m.mesh, NormalWeighting::Area);
        let b = run(&MEstimation::thesis(), &tm.mesh, NormalWeighting::Area);
        check_similarity(&a, &b, &t, 1e-7)?;
    }

    /// Permuting vertices and faces permutes the output (same tolerance reasoning).
    #[test]
    fn permutation_permutes_output(seed in any::<u64>()) {
        let m = regular_grid(&Torus::default(), 16, 8).unwrap();
        let (pm, perm) = permuted(&m.mesh, seed);
        let a = run(&MEstimation::thesis(), &m.mesh, NormalWeighting::Area);
        let b = run(&MEstimation::thesis(), &pm, NormalWeighting::Area);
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
    let fast = run(&MEstimation::thesis(), &m.mesh, NormalWeighting::Area);
    let plain_est = MEstimation::thesis()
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

/// The four estimators of the crease comparison: the fixed robust fit (the default), the
/// adaptive support, the one-ring fit, and the fixed support fitted by least squares (no
/// leverage cut).
fn crease_methods() -> Vec<(&'static str, Box<dyn CurvatureEstimator>)> {
    vec![
        ("fixed robust", Box::new(MEstimation::thesis())),
        (
            "adaptive",
            Box::new(MEstimation::thesis().with_support_selector(SupportKind::Adaptive)),
        ),
        ("one-ring", Box::new(OneRing::default())),
        (
            "fixed least-squares",
            Box::new(
                MEstimation::thesis()
                    .with_loss(LeastSquares)
                    .with_leverage(None),
            ),
        ),
    ]
}

/// `h_local` (the mean distance to the 6 nearest points) of a vertex of a unit lattice face with
/// all 8 lattice neighbours: 4 at distance 1 and 2 of the 4 at `sqrt 2`.
const LATTICE_KNN: f64 = (4.0 + 2.0 * std::f64::consts::SQRT_2) / 6.0;

/// The clean chamfered box (planar faces, creases at 90 and 135 degrees): a vertex whose support
/// lies inside one face gets exactly zero curvature from every method. Why: inside a face every
/// vertex's incident triangles are coplanar, so its area-weighted normal is the face normal up to
/// rounding; the support of a vertex at Euclidean distance `d` from every crease, with
/// `d > radius`, holds only such vertices (no point of another face is nearer than a crease,
/// `CreaseMesh::distance`); so every sample's normal variation is at rounding level (1e-16) and
/// any of the fits (linear in those variations, or returning the exact initial fit when the
/// scale is zero) is zero up to rounding times the conditioning of a 5x5 system with entries of
/// order 1: 1e-9 is a millionfold margin and far below any crease effect (measured 1e-2 and
/// more inside the support). Radii: the one-ring fit sees the one-ring only (exact from ring 2);
/// the fixed support is `3.0 h_local` and the adaptive one at most `5.0625 h_local`
/// (`Adaptive::DEFAULT`'s largest factor, `1.5^4`), with `h_local = LATTICE_KNN` on the
/// axis-aligned faces (the chamfer face has a coarser lattice and is left out).
#[test]
fn chamfered_box_clean_faces_are_exact_beyond_the_support() {
    let m = curvest::synthetic::ChamferedBox::default().mesh().unwrap();
    let geom = MeshGeometry::new(&m.synthetic.mesh, NormalWeighting::Area);
    let lattice_face = |i: usize| {
        m.face[i].is_some_and(|f| {
            m.face_normals[f]
                .iter()
                .any(|c| (c.abs() - 1.0).abs() < 1e-15)
        })
    };
    let reach = Adaptive::DEFAULT.factor_of(Adaptive::DEFAULT.steps - 1);
    assert!((reach - 1.5f64.powi(4)).abs() < 1e-12);
    for (name, est) in crease_methods() {
        let f = est.estimate(Surface::Mesh(&geom)).unwrap();
        let outside = |i: usize| match name {
            "one-ring" => m.ring[i] >= 2,
            "adaptive" => lattice_face(i) && m.distance[i] > reach * LATTICE_KNN,
            _ => lattice_face(i) && m.distance[i] > 3.0 * LATTICE_KNN,
        };
        let mut count = 0;
        for i in (0..m.vertex_count()).filter(|&i| outside(i)) {
            let p = f.values[i].unwrap();
            assert!(
                p.k1.abs() <= 1e-9 && p.k2.abs() <= 1e-9,
                "{name}: vertex {i} (ring {}, distance {}): {p:?}",
                m.ring[i],
                m.distance[i]
            );
            count += 1;
        }
        assert!(count > 500, "{name}: only {count} vertices checked");
    }
}

/// Statistics of a field `f` over the vertices `keep` of the chamfered box, against a field `g`
/// computed with twice the noise: the mean of `|k1| + |k2|` under `f`, the homogeneity defect
/// `median_i D_i / median_i T_i` with `D_i = |k1(g) - 2 k1(f)| + |k2(g) - 2 k2(f)|` and
/// `T_i = |k1(g)| + |k2(g)|` at vertex `i`, the same with means (printed), and the vertex count.
fn homogeneity(
    f: &CurvatureField,
    g: &CurvatureField,
    keep: impl Iterator<Item = usize>,
) -> (f64, f64, f64, usize) {
    let (mut s, mut d, mut t) = (0.0, Vec::new(), Vec::new());
    for i in keep {
        let (a, b) = (f.values[i].unwrap(), g.values[i].unwrap());
        s += a.k1.abs() + a.k2.abs();
        d.push((b.k1 - 2.0 * a.k1).abs() + (b.k2 - 2.0 * a.k2).abs());
        t.push(b.k1.abs() + b.k2.abs());
    }
    let n = d.len();
    let mean_defect = d.iter().sum::<f64>() / t.iter().sum::<f64>();
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let defect = med(&mut d) / med(&mut t);
    (s / n.max(1) as f64, defect, mean_defect, n)
}

/// The share of the fixed support's points (the clean mesh's vertices within `3.0 h_local` of
/// vertex `i`, itself included, with `h_local` the mean distance to its 6 nearest vertices as in
/// DESIGN.md §4) that are not inside `i`'s own face: crease vertices and points of other faces,
/// whose normals are off by 22.5 to 90 degrees. Brute force.
fn contamination(m: &curvest::synthetic::CreaseMesh, i: usize) -> f64 {
    let p = &m.synthetic.mesh.positions;
    let mut d: Vec<f64> = (0..m.vertex_count())
        .map(|j| (p[j] - p[i]).norm())
        .collect();
    let mut sorted = d.clone();
    sorted.sort_by(f64::total_cmp);
    let r = 3.0 * sorted[1..7].iter().sum::<f64>() / 6.0;
    let (mut all, mut out) = (0usize, 0usize);
    for (j, dj) in d.iter_mut().enumerate() {
        if *dj <= r {
            all += 1;
            out += (m.face[j].is_none() || m.face[j] != m.face[i]) as usize;
        }
    }
    out as f64 / all as f64
}

/// The fixed refit ([`FitModel::JointRefit`]) beside the chamfered box's creases, 2% normal
/// noise: every vertex's shape operator is within the refit's trust region of the plain fit's
/// ([`curvest::fit::joint::REFIT_MAX_CHANGE`] = 0.5), so by the triangle inequality its
/// Frobenius norm `sqrt(k1^2 + k2^2)` is at most 1.5 times the plain fit's (rounding aside: the
/// principal curvatures are the eigenvalues of the same entries). The refit runs the plain fit's
/// IRLS unchanged, so the bound holds vertex by vertex; it is asserted on rings 1 and 2, where
/// without the trust region the refit's derivative unknowns absorbed the crease (measured:
/// ring-1 mean `|k1|` 0.129 median edges against the plain fit's 0.061; with it 0.063; ring 2
/// 0.0043 against 0.0025, with it 0.0025; docs/accuracy.md).
#[test]
fn the_refit_keeps_to_its_trust_region_beside_a_crease() {
    use curvest::fit::FitModel;
    let clean = curvest::synthetic::ChamferedBox::default().mesh().unwrap();
    let n = Noise::new(0.02, 17)
        .unwrap()
        .with_direction(NoiseDirection::Normal);
    let m = clean.with_noise(&n).unwrap().0;
    let g = MeshGeometry::new(&m.synthetic.mesh, NormalWeighting::Area);
    let plain = MEstimation::thesis().estimate(Surface::Mesh(&g)).unwrap();
    let refit = MEstimation::thesis()
        .with_fit_model(FitModel::JointRefit)
        .estimate(Surface::Mesh(&g))
        .unwrap();
    let mut checked = 0;
    let mut changed = 0;
    for i in (0..clean.vertex_count()).filter(|&i| (1..=2).contains(&clean.ring[i])) {
        let (Some(p), Some(r)) = (plain.values[i], refit.values[i]) else {
            continue;
        };
        let (np, nr) = (p.k1.hypot(p.k2), r.k1.hypot(r.k2));
        assert!(
            nr <= 1.5 * np * (1.0 + 1e-9) + 1e-12,
            "vertex {i} (ring {}): refit |S| {nr} against plain {np}",
            clean.ring[i]
        );
        checked += 1;
        changed += usize::from((r.k1 - p.k1).abs() + (r.k2 - p.k2).abs() > 1e-9 * np);
    }
    eprintln!("rings 1-2: {checked} vertices, the refit kept at {changed}");
    assert!(checked > 1000, "{checked} vertices checked");
    // the refit is kept somewhere (else the bound would hold for want of a refit)
    assert!(changed > 0, "the refit was kept nowhere on rings 1-2");
}

/// The chamfered box with normal noise of 1% and 2% of the median edge (the same seed, so the
/// displacements exactly double): the robust fixed fit keeps the creases out where they are a
/// minority of its support, the least-squares fit over the same support smears them.
///
/// The law tested, homogeneity: on a plane, a fit whose support holds only inliers responds to
/// the noise linearly to first order, `k(p) = p Z + O(p^2)` with `Z` fixed by the seed (the
/// samples' normal variations are `O(p)`; the robust fit's weights depend on `r / sigma`, and
/// both scale with `p`; the offsets move by `O(p h)`, a relative `O(p)` change of the design).
/// So the defect `|k(2p) - 2 k(p)| / |k(2p)|` is `O(p)`: the second-order terms are products of
/// two first-order relative perturbations, a normal tilt and an offset change, each about
/// `p = 0.01-0.02`, times constants of order 1-3: below 0.1, and 0.25 leaves a margin of more
/// than 2 (the discontinuities, the leverage cut and the pruning, flip a handful of samples out
/// of hundreds). It is taken as a ratio of medians over the vertices, because a redescending
/// loss has several local minima (thesis 5.3) and a few vertices land in another one at one of
/// the two levels (a handful of the 34 ring-2 vertices beside the 135-degree creases, which
/// dominate a ratio of means there; printed too). A fit that lets a crease into a vertex's
/// estimate adds a bias `B` that does not depend on `p` (the crease normals are off by 22.5-90
/// degrees whatever the noise), so `k(2p) - 2 k(p) = -B + O(p^2)` and, where `B` dominates the
/// noise response (`k(2p)` about `B`), the defect tends to 1.
///
/// Where it applies. A robust fit rejects outliers only while they are a minority: the MAD scale
/// (thesis 5.2) is a median, whose breakdown point is 1/2, and the dense sampler's pairs are
/// contaminated when either point is, so with a share `c` of contaminated points the share of
/// contaminated pairs is `1 - (1 - c)^2`, below 1/2 for `c < 0.29`. The robust assertion is
/// therefore made on the vertices of rings 2 to 5 with `c < 0.25` (pairs below 44%, and the
/// distance weights favour the nearer, inlier pairs) and on the far field. Ring 1 is left out:
/// its one-ring holds the crease vertex, whose area-weighted normal averages the two faces, so
/// the initial estimate and the initial scale of the robust fit are the smeared ones (printed;
/// the note on the capped cylinder of Fig. 5.6 above says the same of the rim).
///
/// The least-squares fit lets every contaminated point in that the pruning keeps (DESIGN.md §4:
/// a point with an incident face more than 90 degrees from the centre normal is dropped). Beside
/// a 135-degree crease the other face is 45 degrees off and nothing is pruned; beside a 90-degree
/// crease the other face's triangles are at 90 degrees plus noise, so the noise prunes most of
/// the crease's points, and how many is a coin toss per triangle: no bias can be derived there.
/// So the least-squares assertion is made on ring 2 with `0.1 <= c < 0.25`, which on this box
/// are the vertices beside the 135-degree creases (at distance 2 h, with 3 or more of the ~35
/// points of the support on the crease or beyond it): normal variations there are 0.4-0.7 over
/// distances 2-3.4 h, a bias of order `c x 0.5 / 3 h >= 0.015 / h` that does not depend on the
/// noise, against a noise response of order 1e-3 / h at 1% noise (the far field); so its defect
/// must exceed 0.25 and its mean `|k|` must exceed twice the robust fit's (about 15 times on this
/// estimate; 2 leaves a margin of 7). The adaptive support is printed, not asserted (issue 8,
/// docs/accuracy.md).
#[test]
fn chamfered_box_robust_fit_keeps_noise_and_creases_apart() {
    let clean = curvest::synthetic::ChamferedBox::default().mesh().unwrap();
    let noisy = |p: f64| {
        let n = Noise::new(p, 17)
            .unwrap()
            .with_direction(NoiseDirection::Normal);
        clean.with_noise(&n).unwrap().0
    };
    let (m1, m2) = (noisy(0.01), noisy(0.02));
    for i in 0..clean.vertex_count() {
        let (a, b, c) = (
            clean.synthetic.mesh.positions[i],
            m1.synthetic.mesh.positions[i],
            m2.synthetic.mesh.positions[i],
        );
        assert!(
            ((c - a) - (b - a) * 2.0).norm() < 1e-14,
            "displacements double"
        );
    }
    let c: Vec<f64> = (0..clean.vertex_count())
        .map(|i| contamination(&clean, i))
        .collect();
    let reach = Adaptive::DEFAULT.factor_of(Adaptive::DEFAULT.steps - 1) * LATTICE_KNN;
    let far: Vec<usize> = (0..clean.vertex_count())
        .filter(|&i| clean.distance[i] > reach)
        .collect();
    let ring = |r: usize, lo: f64, hi: f64| -> Vec<usize> {
        (0..clean.vertex_count())
            .filter(|&i| clean.ring[i] == r && c[i] >= lo && c[i] < hi)
            .collect()
    };
    let g1 = MeshGeometry::new(&m1.synthetic.mesh, NormalWeighting::Area);
    let g2 = MeshGeometry::new(&m2.synthetic.mesh, NormalWeighting::Area);
    let mut robust = None;
    for (name, est) in crease_methods() {
        let f1 = est.estimate(Surface::Mesh(&g1)).unwrap();
        let f2 = est.estimate(Surface::Mesh(&g2)).unwrap();
        let show = |label: &str, v: &[usize]| {
            let (mean, defect, mean_defect, n) = homogeneity(&f1, &f2, v.iter().copied());
            eprintln!(
                "{name:>20} {label:<26} n {n:4}: mean |k1|+|k2| at 1% {mean:.4}, \
                 defect {defect:.3} (of means {mean_defect:.3})"
            );
            (mean, defect, n)
        };
        show("far", &far);
        for r in 1..=5 {
            show(&format!("ring {r}, all"), &ring(r, 0.0, 1.0));
            show(&format!("ring {r}, c < 0.25"), &ring(r, 0.0, 0.25));
        }
        match name {
            "fixed robust" => {
                let (_, d, n) = show("far", &far);
                assert!(
                    n > 500 && d < 0.25,
                    "robust far field: defect {d}, {n} vertices"
                );
                for r in 2..=5 {
                    let (_, d, n) = show(&format!("ring {r}, c < 0.25"), &ring(r, 0.0, 0.25));
                    assert!(
                        n >= 20 && d < 0.25,
                        "robust ring {r}: defect {d}, {n} vertices"
                    );
                }
                robust = Some((f1, f2));
            }
            "fixed least-squares" => {
                let (rf1, rf2) = robust.as_ref().unwrap();
                {
                    let r = 2;
                    let v = ring(r, 0.1, 0.25);
                    let (mean, d, n) = show(&format!("ring {r}, 0.1 <= c < 0.25"), &v);
                    let (rmean, _, _, _) = homogeneity(rf1, rf2, v.iter().copied());
                    assert!(
                        n >= 20 && d > 0.25,
                        "least squares ring {r}: defect {d}, {n} vertices"
                    );
                    assert!(
                        mean > 2.0 * rmean,
                        "ring {r}: least squares mean {mean} vs robust {rmean}"
                    );
                }
            }
            _ => {}
        }
    }
}
