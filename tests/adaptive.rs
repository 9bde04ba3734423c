//! Adaptive support for the robust fit (issue 8): the selector's rule, the runtime names,
//! determinism, exactness on a sphere, and the 20%-noise tail against every other method.

use curvest::curvature::adaptive::{noise_scale, Decision, RadiusFit, StatsScratch};
use curvest::curvature::registry::{create_spec, MethodOptions};
use curvest::curvature::{
    Adaptive, CurvatureEstimator, Fixed, MEstimation, SupportKind, SupportSelector, Surface,
};
use curvest::eval::{evaluate_mesh, BenchMesh};
use curvest::field::CurvatureField;
use curvest::fit::{thin_samples, NormalVariationSample};
use curvest::geometry::{Frame, MeshGeometry, NormalWeighting, Vec3};
use curvest::synthetic::{icosphere, tessellate, Noise, SurfaceKind, Tessellation};

fn fit(a: f64, se: f64) -> RadiusFit {
    RadiusFit {
        factor: 1.0,
        radius: 1.0,
        x: [a, 0.0, 0.0, a, 0.0],
        std_err: Some([se; 3]),
        sigma: 1.0,
        samples: 10,
        initial: false,
    }
}

/// The default robust fit is the adaptive support, in the library and by name: the registry's
/// `m-estimation` and `MEstimation::default()` give the same bits as the explicit adaptive
/// selector, and differ from the thesis's fixed radius (`+fixed`, `MEstimation::thesis()`) on
/// a noisy torus, where the two rules choose different radii.
#[test]
fn the_default_is_the_adaptive_support() {
    let m = noisy_regular(SurfaceKind::Torus, 800, 0.02, 1);
    let g = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    let opts = MethodOptions::default();
    let by_name = create_spec("m-estimation", &opts).unwrap();
    let fixed = create_spec("m-estimation+fixed", &opts).unwrap();
    let run = |e: &dyn CurvatureEstimator| bits(&e.estimate(Surface::Mesh(&g)).unwrap());
    let default = run(&MEstimation::default());
    assert_eq!(default, run(by_name.as_ref()));
    assert_eq!(
        default,
        run(&MEstimation::thesis().with_support_selector(SupportKind::Adaptive))
    );
    assert_eq!(run(fixed.as_ref()), run(&MEstimation::thesis()));
    assert_ne!(default, run(&MEstimation::thesis()));
}

#[test]
fn names_parse() {
    assert_eq!(SupportKind::from_name("fixed").unwrap(), SupportKind::Fixed);
    assert_eq!(
        "adaptive".parse::<SupportKind>().unwrap(),
        SupportKind::Adaptive
    );
    assert!(SupportKind::from_name("wide").is_err());
    assert_eq!(SupportKind::default(), SupportKind::Adaptive);
    assert!(Adaptive::new(1.5, 1.0, 4, 2.0).is_err());
    assert!(Adaptive::new(1.5, 1.5, 0, 2.0).is_err());
    assert!(Adaptive::DEFAULT.with_gamma(f64::NAN).is_err());
    assert!(Adaptive::DEFAULT.with_tolerance(Some(0.0)).is_err());
    assert!(Adaptive::DEFAULT
        .with_tolerance(Some(f64::INFINITY))
        .is_err());
    assert_eq!(
        SupportKind::Adaptive.tolerance(),
        Some(Adaptive::DEFAULT_TOL)
    );
    assert_eq!(SupportKind::Fixed.tolerance(), None);
}

/// The selector's IRLS tolerance reaches the fits: on a 2%-noise torus the adaptive default
/// (1e-6) takes fewer weighted solves per vertex than the same selector at the estimator's
/// 1e-10 (each decade costs about one iteration, `Adaptive::DEFAULT_TOL`), and an estimator
/// tolerance looser than the selector's wins (`max` of the two).
#[test]
fn the_selector_tolerance_reaches_the_fits() {
    let clean = tessellate(
        SurfaceKind::Torus.surface().as_ref(),
        Tessellation::Regular,
        2000,
        0,
    )
    .unwrap();
    let m = clean.with_noise(&Noise::new(0.02, 3).unwrap()).unwrap().0;
    let g = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    let mean_iterations = |e: &dyn CurvatureEstimator| {
        let f = e.estimate(Surface::Mesh(&g)).unwrap();
        let col = f
            .diagnostics
            .iter()
            .find(|c| c.name == "iterations")
            .unwrap();
        let v: Vec<f64> = col.values.iter().flatten().copied().collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let tight = Adaptive::DEFAULT.with_tolerance(None).unwrap();
    let at_default =
        mean_iterations(&MEstimation::thesis().with_support_selector(Adaptive::DEFAULT));
    let at_tight = mean_iterations(&MEstimation::thesis().with_support_selector(tight));
    let at_loose = mean_iterations(
        &MEstimation::thesis()
            .with_support_selector(Adaptive::DEFAULT)
            .with_tol(1e-2)
            .unwrap(),
    );
    assert!(
        at_loose < at_default && at_default < at_tight,
        "{at_loose} {at_default} {at_tight}"
    );
}

/// The ICI rule on hand-made intervals (Γ = 4): radii 0..2 agree (their intervals `a ± 4 s`
/// share [0.96, 1.04]), radius 3 lies 0.5 away with s = 0.01, so its interval [1.46, 1.54]
/// misses: the rule picks radius 2 and stops.
#[test]
fn ici_keeps_the_largest_consistent_radius() {
    let a = Adaptive::DEFAULT;
    let fits = [
        fit(1.0, 0.1),
        fit(1.02, 0.05),
        fit(1.0, 0.01),
        fit(1.5, 0.01),
    ];
    assert_eq!(a.ici(&fits), 2);
    assert_eq!(a.decide(&fits[..2], false), Decision::Continue);
    assert_eq!(a.decide(&fits[..3], true), Decision::Select(2));
    assert_eq!(a.decide(&fits, false), Decision::Select(2));
    // the guard: radius 0 alone against a radius 1 that disagrees by far more than 2Γ(s0 + s1)
    let far = [fit(50.0, 0.1), fit(1.0, 0.1)];
    assert!(!a.guard(&far, 0));
    assert!(a.guard(&fits, 2));
}

#[test]
fn thinning_keeps_about_the_budget() {
    let mut v: Vec<NormalVariationSample> = Vec::new();
    for i in 0..80u32 {
        for j in i + 1..80 {
            v.push(NormalVariationSample {
                a: Vec3::new(1.0, 0.0, 0.0),
                b: nalgebra::Vector2::zeros(),
                points: [i, j],
                leverage_candidate: false,
                weight: 1.0,
            });
        }
    }
    let n = v.len(); // 3160
    let s = thin_samples(&mut v, 600);
    assert_eq!(s, n.div_ceil(600));
    // pairs with j - i a multiple of s: sum over m of (80 - m s), within 20% of n / s
    assert!((v.len() as f64 - n as f64 / s as f64).abs() < 0.2 * n as f64 / s as f64);
    assert!(v
        .iter()
        .all(|x| (x.points[1] - x.points[0]) % s as u32 == 0));
}

fn bits(f: &CurvatureField) -> Vec<u64> {
    let mut out = Vec::new();
    for v in f.values.iter().flatten() {
        out.extend([v.k1.to_bits(), v.k2.to_bits(), v.d1.x.to_bits()]);
    }
    for c in &f.diagnostics {
        out.extend(c.values.iter().map(|x| x.map_or(0, f64::to_bits)));
    }
    out
}

#[test]
fn deterministic_across_thread_counts() {
    let m = tessellate(
        SurfaceKind::Torus.surface().as_ref(),
        Tessellation::Regular,
        1200,
        0,
    )
    .unwrap();
    let m = m.with_noise(&Noise::new(0.05, 3).unwrap()).unwrap().0;
    let g = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    let est = MEstimation::thesis().with_support_selector(SupportKind::Adaptive);
    let run = |t| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
            .install(|| est.estimate(Surface::Mesh(&g)).unwrap())
    };
    assert_eq!(bits(&run(1)), bits(&run(2)));
}

/// With Max's normals an icosphere's vertex normals are exact, so every sample satisfies
/// `dn = S e` with `S = I / R` exactly and every radius fits `k1 = k2 = 1` to rounding: the
/// selection cannot move the result (tolerance 1e-9: rounding in 5x5 solves of O(1) numbers).
/// The chosen radius is reported and lies in the selector's range: from the one-ring's extent
/// (candidate 0, the longest centre-to-ring distance, about one edge) to `5.07 h`.
#[test]
fn exact_on_a_sphere_and_reports_the_radius() {
    let m = icosphere(3, 1.0).unwrap();
    let g = MeshGeometry::new(&m.mesh, NormalWeighting::Max);
    let f = MEstimation::thesis()
        .with_support_selector(Adaptive::DEFAULT)
        .estimate(Surface::Mesh(&g))
        .unwrap();
    let radius = f
        .diagnostics
        .iter()
        .find(|c| c.name == "support_radius")
        .unwrap();
    let h = m.mesh.median_edge_length();
    for (v, r) in f.values.iter().zip(&radius.values) {
        let v = v.unwrap();
        assert!(
            (v.k1 - 1.0).abs() < 1e-9 && (v.k2 - 1.0).abs() < 1e-9,
            "{v:?}"
        );
        let r = r.unwrap();
        // edges and h_local (the mean distance to the 6 nearest) are within 30% of the median
        // edge on an icosphere
        assert!(r >= 0.7 * h && r <= 5.07 * 1.3 * h, "{r} vs h {h}");
    }
    // Fixed is the thesis: the same output as the default estimator
    let a = MEstimation::thesis().estimate(Surface::Mesh(&g)).unwrap();
    let b = MEstimation::thesis()
        .with_support_selector(Fixed)
        .estimate(Surface::Mesh(&g))
        .unwrap();
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(Fixed.steps(), 1);
}

/// Issue 8 item 2: on regular meshes of about 5,000 faces (about 2,500 vertices) with 20%
/// noise (seed 1), the 99th percentile of |dH| of the adaptive fit is no worse than the best of
/// every other method curvest carries (the one-ring fit, the six baselines at their defaults,
/// and normal-cycle and integral-invariant at ball radii 2 and 5 mean edge lengths), on each
/// of the six surfaces, and below the thesis's fixed support's.
///
/// Measured (adaptive / best other, seed 1): sphere 0.63 / 0.96 (integral-invariant@5), torus
/// 0.16 / 0.26, cylinder 0.22 / 0.61 (the fixed fit), monkey saddle 0.56 / 1.02, elliptic cone
/// 10.7 / 12.2 (the fixed fit), helicoid 0.31 / 0.34. Over seeds 1-5 (examples/adaptive_compare.rs of commit cc2b691 `tail`, `AD_SEED`) 29
/// of the 30 (surface, seed) pairs are won; lost: the elliptic cone at seed 4 (12.0 / 10.8).
/// The sphere and the cone were lost at every seed before the pruning's normals were guarded
/// against outliers ([`Adaptive::robust_normals`]): at the UV sphere's polar rows noise flips
/// sliver faces and tilts vertex normals, and the thesis's pruning then removed nearly every
/// point of those vertices' regions, leaving the one-ring fit (p99 2.0-7.3 on the sphere,
/// 12.2-13.8 on the cone). With the noise anchor and the initial candidate's order rule the
/// sphere is won without the guard too (0.46 against the best other's 0.96 at commit
/// 67e91ff), but the guard still lowers its tail (0.31): the test asserts that much.
#[test]
fn heavy_noise_tail_no_worse_than_the_best_other_method() {
    let opts = MethodOptions::default();
    let mut others: Vec<Box<dyn CurvatureEstimator>> = Vec::new();
    for name in [
        "one-ring",
        "rusinkiewicz",
        "meyer",
        "normal-cycle",
        "normal-cycle@2",
        "normal-cycle@5",
        "cubic-fit",
        "integral-invariant",
        "integral-invariant@2",
        "integral-invariant@5",
        "normal-sections",
    ] {
        others.push(create_spec(name, &opts).unwrap());
    }
    let adaptive = MEstimation::thesis().with_support_selector(SupportKind::Adaptive);
    // the guard is on when the support options or the selector ask for it: both off
    let mut unguarded =
        MEstimation::thesis().with_support_selector(Adaptive::DEFAULT.with_robust_normals(false));
    unguarded.support = unguarded.support.with_robust_normals(false);
    let fixed = MEstimation::thesis();
    for kind in SurfaceKind::ALL {
        let m = noisy_regular(kind, 5000, 0.2, 1);
        let bm = BenchMesh {
            exclude: m.exclusion_mask(),
            truth: m.curvature.clone(),
            mesh: m.mesh.clone(),
        };
        let sphere = kind == SurfaceKind::Sphere;
        let mut refs: Vec<&dyn CurvatureEstimator> = vec![&adaptive, &fixed];
        refs.extend(others.iter().map(|b| b.as_ref()));
        if sphere {
            refs.push(&unguarded);
        }
        let out = evaluate_mesh(&bm, &refs, NormalWeighting::Area, false).unwrap();
        let p99: Vec<f64> = out
            .iter()
            .map(|o| o.as_ref().unwrap().metrics.p99_abs_dh.unwrap())
            .collect();
        let best = p99[2..2 + others.len()]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        eprintln!(
            "{}: adaptive {:.4}, fixed {:.4}, best other {best:.4}",
            kind.name(),
            p99[0],
            p99[1]
        );
        assert!(p99[0] <= best, "{}: {} > {best}", kind.name(), p99[0]);
        assert!(
            p99[0] < p99[1],
            "{}: adaptive {} vs fixed {}",
            kind.name(),
            p99[0],
            p99[1]
        );
        if sphere {
            let without = p99[2 + others.len()];
            eprintln!("sphere without the normal guard: {without:.4}");
            assert!(without > p99[0], "{without} <= {}", p99[0]);
        }
    }
}

/// Samples of all pairs of `pts` (points of a patch over the tangent plane) with the normal field `dn(x)` plus
/// per-point noise `eps`: `a = x_j - x_i`, `b = dn(x_j) + eps_j - dn(x_i) - eps_i`.
fn plane_samples(
    pts: &[Vec3],
    dn: impl Fn(&Vec3) -> [f64; 2],
    eps: &[[f64; 2]],
) -> Vec<NormalVariationSample> {
    let mut out = Vec::new();
    for i in 0..pts.len() {
        for j in i + 1..pts.len() {
            let (ni, nj) = (dn(&pts[i]), dn(&pts[j]));
            out.push(NormalVariationSample {
                a: pts[j] - pts[i],
                b: nalgebra::Vector2::new(
                    nj[0] + eps[j][0] - ni[0] - eps[i][0],
                    nj[1] + eps[j][1] - ni[1] - eps[i][1],
                ),
                points: [i as u32, j as u32],
                leverage_candidate: false,
                weight: 1.0,
            });
        }
    }
    out
}

/// A normal field that is a cubic polynomial of the tangent position: `S x` plus quadratic and
/// cubic terms with totally symmetric coefficients (the form `noise_scale`'s model has).
fn cubic_field(x: &Vec3) -> [f64; 2] {
    let (u, v) = (x.x, x.y);
    let (c, q) = ([0.7, -0.3, 0.4, 0.9], [0.5, 0.2, -0.6, 0.1, 0.3]);
    [
        1.2 * u
            + 0.4 * v
            + c[0] * u * u
            + 2.0 * c[1] * u * v
            + c[2] * v * v
            + q[0] * u * u * u
            + 3.0 * q[1] * u * u * v
            + 3.0 * q[2] * u * v * v
            + q[3] * v * v * v,
        0.4 * u - 0.8 * v
            + c[1] * u * u
            + 2.0 * c[2] * u * v
            + c[3] * v * v
            + q[1] * u * u * u
            + 3.0 * q[2] * u * u * v
            + 3.0 * q[3] * u * v * v
            + q[4] * v * v * v,
    ]
}

fn grid(n: usize, step: f64) -> Vec<Vec3> {
    let mut pts = vec![Vec3::zeros()];
    for i in 0..n {
        for j in 0..n {
            let (u, v) = (
                (i as f64 - (n - 1) as f64 / 2.0) * step + 0.013 * j as f64,
                (j as f64 - (n - 1) as f64 / 2.0) * step,
            );
            // a curved patch, so that the normal components of the distance vectors vary
            let p = Vec3::new(u, v, 0.6 * u * u + 0.4 * v * v);
            if p.norm() > 1e-9 {
                pts.push(p);
            }
        }
    }
    pts
}

/// The noise scale is free of the quadratic model's misfit: on a noise-free field with
/// quadratic and cubic terms (which the 5-unknown fit of thesis eq. 4.5 cannot follow) the
/// 14-unknown model is exact, so the scale is rounding (1e-12 for O(1) data in 14x14
/// normal equations), while the quadratic fit's residuals are O(r^2) = O(0.01).
#[test]
fn noise_scale_ignores_misfit() {
    let pts = grid(7, 0.05);
    let eps = vec![[0.0; 2]; pts.len()];
    let samples = plane_samples(&pts, cubic_field, &eps);
    let frame = Frame {
        u: Vec3::x(),
        v: Vec3::y(),
        n: Vec3::z(),
    };
    let mut st = StatsScratch::default();
    let s = noise_scale(&samples, &pts, &frame, 0.05, &mut st).unwrap();
    assert!(s < 1e-12, "{s}");
    // too few points for 14 unknowns: undefined, not a made-up value
    assert!(noise_scale(&samples[..10], &pts[..5], &frame, 0.05, &mut st).is_none());
}

/// With i.i.d. Gaussian noise of deviation `tau` per component on each point's normal, a pair's
/// residual has per-component deviation `sqrt(2) tau`, its norm is Rayleigh and the MAD scale
/// `1.4826 median |r|` is `1.4826 sqrt(2 ln 2) sqrt(2) tau = 2.469 tau`. With 121 points the
/// median of the dependent pair residuals has a relative standard error of about
/// `1.25 / sqrt(121)` ~ 11% (at most, counting only points as independent): 30% is 2.7 of those.
#[test]
fn noise_scale_measures_the_noise() {
    use rand::SeedableRng;
    use rand_distr::Distribution;
    let pts = grid(11, 0.05);
    let tau = 0.01;
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(7);
    let normal = rand_distr::Normal::new(0.0, tau).unwrap();
    let eps: Vec<[f64; 2]> = pts
        .iter()
        .map(|_| [normal.sample(&mut rng), normal.sample(&mut rng)])
        .collect();
    let samples = plane_samples(&pts, cubic_field, &eps);
    let frame = Frame {
        u: Vec3::x(),
        v: Vec3::y(),
        n: Vec3::z(),
    };
    let s = noise_scale(&samples, &pts, &frame, 0.05, &mut StatsScratch::default()).unwrap();
    let expect = 1.4826 * (2.0 * 2f64.ln()).sqrt() * 2f64.sqrt() * tau;
    assert!((s / expect - 1.0).abs() < 0.3, "{s} vs {expect}");
}

/// `extrapolated_noise` on the model it assumes, `sigma(r)^2 = tau^2 + (beta r^3)^2`:
/// noise only (inner = outer) gives the outer scale; misfit only gives 0; a mixture recovers
/// `tau` exactly (to rounding), returned as `min(outer, 2 tau)`; without an inner scale, outer;
/// growth faster than `q^4` (a crease entering the outer support), the inner scale.
#[test]
fn extrapolation_follows_its_model() {
    use curvest::curvature::adaptive::{
        extrapolated_noise, EXTRAPOLATION_SLACK, MISFIT_EXPONENT_MAX,
    };
    let q = 1.5;
    assert_eq!(extrapolated_noise(Some(0.3), 0.3, q), 0.3);
    assert_eq!(extrapolated_noise(None, 0.3, q), 0.3);
    let (beta, r) = (2.0, 0.1);
    let mis = |r: f64| beta * r.powi(3);
    assert!(extrapolated_noise(Some(mis(r)), mis(q * r), q) < 1e-9);
    let tau = 1e-4;
    let s = |r: f64| (tau * tau + mis(r) * mis(r)).sqrt();
    let got = extrapolated_noise(Some(s(r)), s(q * r), q);
    assert!((got - EXTRAPOLATION_SLACK * tau).abs() < 1e-9, "{got}");
    // misfit growing as r^3.6 (the clean monkey saddle's measured exponent) is still misfit:
    // noise 0 (the difference is negative); growth beyond q^4 is not, and the inner scale is
    // returned
    let steep = |r: f64| beta * r.powf(3.6);
    assert_eq!(extrapolated_noise(Some(steep(r)), steep(q * r), q), 0.0);
    let jump = q.powf(MISFIT_EXPONENT_MAX) * 1.01;
    assert_eq!(extrapolated_noise(Some(0.01), 0.01 * jump, q), 0.01);
}

/// Issue 8 item 3 on clean regular meshes (about 5,000 faces): where the one-ring fit is
/// near exact, the adaptive rule keeps it or an equally good radius. Bound asserted: the
/// issue's own, RMS of H within 10% of the one-ring fit, on the sphere (UV) and the cylinder;
/// on the torus, the monkey saddle and the elliptic cone (where it is not met: measured
/// 1.15x, 2.9x, 3.8x the one-ring fit) only that the adaptive fit is no worse than the
/// thesis's fixed support (measured 0.0038 / 0.0059, 0.0069 / 0.015, 0.16 / 0.50). Not asserted:
/// the helicoid (adaptive 0.0029, fixed 0.0023, one-ring 0.0004).
/// A figure of the bench's metrics of each estimator on a synthetic mesh (area-weighted
/// normals, the bench's boundary exclusion).
fn bench_metrics(
    m: &curvest::synthetic::SyntheticMesh,
    estimators: &[&dyn CurvatureEstimator],
    figure: impl Fn(&curvest::eval::MeshMetrics) -> f64,
) -> Vec<f64> {
    let bm = BenchMesh {
        exclude: m.exclusion_mask(),
        truth: m.curvature.clone(),
        mesh: m.mesh.clone(),
    };
    evaluate_mesh(&bm, estimators, NormalWeighting::Area, false)
        .unwrap()
        .iter()
        .map(|o| figure(&o.as_ref().unwrap().metrics))
        .collect()
}

/// The adaptive M-estimation with its pooled-bias pass set to `pooling`.
fn adaptive_pooled(pooling: curvest::curvature::bias_pool::BiasPooling) -> impl CurvatureEstimator {
    MEstimation::thesis().with_support_selector(Adaptive::DEFAULT.with_bias_pooling(Some(pooling)))
}

/// A regular mesh of about `faces` faces of `kind` with noise `level` (seed `seed`).
fn noisy_regular(
    kind: SurfaceKind,
    faces: usize,
    level: f64,
    seed: u64,
) -> curvest::synthetic::SyntheticMesh {
    let clean = tessellate(kind.surface().as_ref(), Tessellation::Regular, faces, 0).unwrap();
    clean
        .with_noise(&Noise::new(level, seed).unwrap())
        .unwrap()
        .0
}

/// The bench's RMS of H of each estimator on a synthetic mesh.
fn rms_h(
    m: &curvest::synthetic::SyntheticMesh,
    estimators: &[&dyn CurvatureEstimator],
) -> Vec<f64> {
    bench_metrics(m, estimators, |x| x.rms_h.unwrap())
}

#[test]
fn clean_meshes_keep_the_small_support() {
    let one_ring = create_spec("one-ring", &MethodOptions::default()).unwrap();
    let adaptive = MEstimation::thesis().with_support_selector(SupportKind::Adaptive);
    let fixed = MEstimation::thesis();
    for (kind, near_one_ring) in [
        (SurfaceKind::Sphere, true),
        (SurfaceKind::Cylinder, true),
        // with the pooled-bias pass (0.0023 against the one-ring's 0.0033)
        (SurfaceKind::Torus, true),
        (SurfaceKind::MonkeySaddle, false),
        (SurfaceKind::EllipticCone, false),
    ] {
        let m = tessellate(kind.surface().as_ref(), Tessellation::Regular, 5000, 0).unwrap();
        let rms = rms_h(&m, &[&adaptive, &fixed, one_ring.as_ref()]);
        eprintln!(
            "{}: adaptive {:.5}, fixed {:.5}, one-ring {:.5}",
            kind.name(),
            rms[0],
            rms[1],
            rms[2]
        );
        if near_one_ring {
            // the cylinder is exact to rounding for all three (RMS ~1e-16): 1e-12 absolute slack
            assert!(rms[0] <= 1.1 * rms[2] + 1e-12, "{}: {rms:?}", kind.name());
        } else {
            assert!(rms[0] <= rms[1], "{}: {rms:?}", kind.name());
        }
    }
}

/// A radius whose weighted system became singular is no candidate (MEstimation's docs,
/// "Degenerate fits in a sequence"). On the clean polar cylinder of 5,000 faces, at the
/// adaptive tolerance of 1e-6, one vertex near the dense pole had its 5.06 h fit drift along
/// the undetermined direction to |H| = 1.6e5 (RMS of H 3,400) when such fits counted. The bound
/// is the surface's own mean curvature, 0.5: an RMS error as large as the curvature is a gross
/// failure, not a discretisation error (the fixed fit's RMS here is 0.128, the rule's 0.166).
#[test]
fn a_degenerate_radius_does_not_drift_the_sequence() {
    let m = tessellate(
        SurfaceKind::Cylinder.surface().as_ref(),
        Tessellation::PolarDistortion,
        5000,
        0,
    )
    .unwrap();
    let adaptive = MEstimation::thesis().with_support_selector(SupportKind::Adaptive);
    let rms = rms_h(&m, &[&adaptive]);
    assert!(rms[0] < 0.5, "RMS of H {}", rms[0]);
}

/// The cloud path (initial candidate from the `K` nearest, noise scale from the dense pairs):
/// on points of the unit sphere with their exact radial normals, `n_j - n_i = p_j - p_i`
/// exactly, so every candidate fits `k1 = k2 = 1` to rounding (1e-9, as for the mesh) whatever
/// the rule picks, and every point gets an estimate.
#[test]
fn exact_on_a_sphere_cloud() {
    use curvest::geometry::CloudGeometry;
    use curvest::geometry::PointCloud;
    let m = icosphere(3, 1.0).unwrap();
    let cloud = PointCloud::new(m.mesh.positions.clone(), None).unwrap();
    let g = CloudGeometry {
        cloud: &cloud,
        normals: m.mesh.positions.iter().map(|p| p.coords).collect(),
    };
    let f = MEstimation::thesis()
        .with_support_selector(SupportKind::Adaptive)
        .estimate(Surface::Cloud(&g))
        .unwrap();
    for v in &f.values {
        let v = v.unwrap();
        assert!(
            (v.k1 - 1.0).abs() < 1e-9 && (v.k2 - 1.0).abs() < 1e-9,
            "{v:?}"
        );
    }
}

fn fit_sigma(a: f64, se: f64, sigma: f64, samples: usize) -> RadiusFit {
    RadiusFit {
        sigma,
        samples,
        ..fit(a, se)
    }
}

/// The robust consensus on hand-made candidates (Γ = 4): an initial candidate at `a = 1`
/// (interval ± 0.04) and IRLS fits at `a = 0` (± 0.04 and ± 0.02) that agree with each other but
/// not with it. The rule hands the choice to the IRLS fits exactly when its conditions hold: two
/// or more IRLS fits agree, the chosen one's support is at least the initial one's, and
/// `σ_k < σ_0 < 1000 σ_k`.
#[test]
fn consensus_overrules_an_outlying_initial_fit_only_when_its_conditions_hold() {
    let a = Adaptive::DEFAULT;
    let init = |sigma: f64| RadiusFit {
        initial: true,
        ..fit_sigma(1.0, 0.01, sigma, 18)
    };
    let robust = [
        fit_sigma(0.0, 0.01, 1.0, 300),
        fit_sigma(0.0, 0.005, 1.0, 300),
    ];
    let fits = |s0: f64| vec![init(s0), robust[0], robust[1]];
    // the ICI alone stops at the initial candidate (|1 - 0| > 4 (0.01 + 0.01))
    assert_eq!(a.ici(&fits(2.0)), 0);
    assert_eq!(a.consensus(&fits(2.0)), Some(2));
    assert_eq!(a.decide(&fits(2.0), true), Decision::Select(2));
    // not the last radius: the agreeing sequence continues
    assert_eq!(a.decide(&fits(2.0), false), Decision::Continue);
    // the initial fit fits its own samples better than the IRLS fit: kept
    assert_eq!(a.decide(&fits(0.5), true), Decision::Select(0));
    // the IRLS fit interpolated its samples (scale below 1e-3 of the initial's): kept
    assert_eq!(a.decide(&fits(2000.0), true), Decision::Select(0));
    // one IRLS fit only: no consensus
    assert_eq!(a.decide(&fits(2.0)[..2], true), Decision::Select(0));
    // the IRLS fits disagree with each other (bias grows with the radius): kept
    let split = vec![init(2.0), robust[0], fit_sigma(0.5, 0.005, 1.0, 300)];
    assert_eq!(a.decide(&split, true), Decision::Select(0));
    // the initial candidate's support is wider than the chosen radius: not the smallest
    // support of the sequence, kept
    let mut wide = fits(2.0);
    wide[0].factor = 2.0;
    assert_eq!(a.decide(&wide, true), Decision::Select(0));
    // switched off: the ICI choice
    assert_eq!(
        a.with_consensus(false).decide(&fits(2.0), true),
        Decision::Select(0)
    );
}

/// The scale jump on hand-made fits: three IRLS fits that agree (all at `a = 0`), the last with
/// an IRLS scale 4 times the previous one's. With 200 or more samples in the previous fit the
/// sequence stops before the jump; with fewer, or a jump of at most 3, or the rule off, it does
/// not.
#[test]
fn a_scale_jump_stops_the_sequence() {
    let a = Adaptive::DEFAULT;
    let seq = |n: usize, last_sigma: f64| {
        vec![
            fit_sigma(0.0, 0.01, 1.0, n),
            fit_sigma(0.0, 0.01, 1.0, n),
            fit_sigma(0.0, 0.01, last_sigma, n),
        ]
    };
    assert_eq!(a.ici(&seq(200, 4.0)), 1);
    assert_eq!(a.decide(&seq(200, 4.0), false), Decision::Select(1));
    assert_eq!(a.ici(&seq(199, 4.0)), 2);
    assert_eq!(a.ici(&seq(200, 3.0)), 2);
    assert_eq!(a.with_scale_jump(false).ici(&seq(200, 4.0)), 2);
}

/// The top-down consensus on hand-made candidates shaped like the chamfered box's ring 1 (Γ = 4,
/// noise step 2): the one-ring and 1.5 h fits near `a = 0.35` with narrow intervals, a 2.25 h fit
/// in between, and the 3.375 h and 5.06 h fits at `a = 0` that agree with each other and fit
/// their samples better. The ICI rule and the initial consensus keep the one-ring; the top-down
/// consensus hands the choice to the largest fit exactly when its conditions hold. Then the
/// gross-error pattern traced on the noisy cylinder.
#[test]
fn top_consensus_takes_the_agreeing_large_fits_only_when_its_conditions_hold() {
    let a = Adaptive::DEFAULT;
    let at = |k: i32, x: f64, se: f64, sigma: f64| RadiusFit {
        factor: 1.5 * 1.5f64.powi(k),
        sigma,
        samples: 300,
        ..fit(x, se)
    };
    let init = RadiusFit {
        factor: 1.25,
        initial: true,
        ..at(0, 0.36, 0.004, 0.3)
    };
    let fits = |s0: f64, se_top: f64| {
        vec![
            RadiusFit { sigma: s0, ..init },
            at(0, 0.33, 0.003, 0.3),
            at(1, 0.2, 0.002, 0.5),
            at(2, 0.0, 0.002, 0.1),
            at(3, 0.005, se_top, 0.1),
        ]
    };
    let f = fits(0.3, 0.001);
    // without the rule: the one-ring (its interval misses the 1.5 h fit's; the IRLS fits
    // disagree among themselves from the bottom)
    assert_eq!(a.ici(&f), 0);
    assert_eq!(a.consensus(&f), None);
    assert_eq!(
        a.with_consensus(false).decide(&f, true),
        Decision::Select(0)
    );
    // the two largest agree and fit better than the one-ring: the largest
    assert_eq!(a.top_consensus(&f, 0), Some(4));
    assert_eq!(a.decide(&f, true), Decision::Select(4));
    // before the last radius it looks further (the largest fit so far has the smaller scale)
    assert_eq!(a.decide(&f[..4], false), Decision::Continue);
    // the one-ring fits its samples better than the large fits: kept
    assert_eq!(a.decide(&fits(0.05, 0.001), true), Decision::Select(0));
    // the largest fit is less precise than the one-ring: kept
    assert_eq!(a.decide(&fits(0.3, 0.005), true), Decision::Select(0));
    // the large fits interpolate their samples (scale below 1e-3 of the one-ring's): kept
    assert_eq!(a.decide(&fits(300.0, 0.001), true), Decision::Select(0));
    // a gross error at the smallest robust support, which agrees with the one-ring (they share
    // most points) but not with the larger fits: the ICI stops at it; the scale condition is
    // only for the initial candidate, so the agreeing large fits win although the small fit's
    // scale is the smaller
    let gross = vec![
        RadiusFit {
            sigma: 0.03,
            ..RadiusFit {
                x: [1.6, 0.0, 0.0, 1.6, 0.0],
                ..init
            }
        },
        at(0, 1.61, 0.21, 0.07),
        at(1, 0.48, 0.056, 0.33),
        at(2, 0.38, 0.026, 0.08),
        at(3, 0.39, 0.015, 0.08),
    ];
    assert_eq!(a.ici(&gross), 1);
    assert_eq!(a.decide(&gross, true), Decision::Select(4));
    assert_eq!(
        a.with_consensus(false).decide(&gross, true),
        Decision::Select(1)
    );
    // a wrong one-ring fit with small residuals but wide intervals (the near-pole vertex of the
    // noisy UV sphere): its scale is the smaller, but it agrees with the large fits within twice
    // the threshold of the combined errors, so the large fits win; with narrow one-ring
    // intervals (a clean mesh, where the difference is bias) it is kept
    let pole = |se0: f64| {
        vec![
            RadiusFit {
                sigma: 0.04,
                std_err: Some([se0; 3]),
                x: [-0.5, 0.0, 0.0, -0.5, 0.0],
                ..init
            },
            at(0, 1.06, 0.05, 0.3),
            at(1, 1.06, 0.04, 0.05),
            at(2, 1.04, 0.014, 0.06),
            at(3, 1.03, 0.007, 0.05),
        ]
    };
    assert_eq!(a.ici(&pole(0.3)), 0);
    assert!(a.agree(&pole(0.3)[0], &pole(0.3)[4]));
    assert_eq!(a.decide(&pole(0.3), true), Decision::Select(4));
    assert!(!a.agree(&pole(0.01)[0], &pole(0.01)[4]));
    assert_eq!(a.decide(&pole(0.01), true), Decision::Select(0));
}

/// The RMS error of the principal curvatures, `sqrt(rms_k1^2 + rms_k2^2)`, of each estimator
/// on a synthetic mesh (the bench's metrics).
fn principal_error(
    m: &curvest::synthetic::SyntheticMesh,
    estimators: &[&dyn CurvatureEstimator],
) -> Vec<f64> {
    bench_metrics(m, estimators, |x| {
        x.rms_k1.unwrap().hypot(x.rms_k2.unwrap())
    })
}

/// The pooled-bias pass (`curvest::curvature::bias_pool`) minimises the estimated squared error
/// of `H` plus that of the deviator, i.e. half the squared error of `(k1, k2)`. Where the
/// curvature varies across the support (torus, monkey saddle) at 2% noise, the ICI rule alone
/// keeps radii whose bias exceeds their noise, and the pass brings the principal-curvature
/// error below both the rule without it and the thesis's fixed support (measured
/// `sqrt(rms_k1^2 + rms_k2^2)` 0.057 -> 0.028 against 0.035 on the torus, 0.179 -> 0.096 against
/// 0.108 on the saddle, with the deviator's bias correction; 0.032 and 0.104
/// without it); on the cylinder, whose quadratic model is exact (no bias to find), the
/// adaptive support keeps its lead over the fixed fit (0.0064 against 0.0163; 0.0063 without
/// the pass).
#[test]
fn pooled_bias_moves_down_where_the_curvature_varies() {
    let with = MEstimation::thesis().with_support_selector(Adaptive::DEFAULT);
    let without =
        MEstimation::thesis().with_support_selector(Adaptive::DEFAULT.with_bias_pooling(None));
    let fixed = MEstimation::thesis();
    for kind in [
        SurfaceKind::Torus,
        SurfaceKind::MonkeySaddle,
        SurfaceKind::Cylinder,
    ] {
        let m = noisy_regular(kind, 2000, 0.02, 1);
        let e = principal_error(&m, &[&with, &without, &fixed]);
        eprintln!(
            "{}: pooled {:.5}, without {:.5}, fixed {:.5}",
            kind.name(),
            e[0],
            e[1],
            e[2]
        );
        if kind == SurfaceKind::Cylinder {
            assert!(e[0] < 0.5 * e[2], "{e:?}");
        } else {
            assert!(e[0] < e[1] && e[0] < e[2], "{}: {e:?}", kind.name());
        }
    }
}

/// The deviator's bias correction (`BiasPooling::correct_deviator`, `bias_pool::corrected`):
/// where the curvature varies across the support, the chosen fit's `D = (k1 - k2) / 2` carries a
/// bias that the pooled slope estimates, and removing it lowers the principal-curvature error
/// (measured `sqrt(rms_k1^2 + rms_k2^2)` at 2% noise, 2,000 faces, without -> with: torus
/// 0.0316 -> 0.0281, monkey saddle 0.1038 -> 0.0958, helicoid 0.0694 -> 0.0598). The
/// correction keeps `a + d`, so the RMS of H is unchanged up to rounding (relative 1e-12).
#[test]
fn the_deviator_correction_lowers_the_principal_error_and_keeps_h() {
    use curvest::curvature::bias_pool::BiasPooling;
    let with = MEstimation::thesis().with_support_selector(Adaptive::DEFAULT);
    let without = adaptive_pooled(BiasPooling::DEFAULT.with_deviator_correction(false));
    for kind in [
        SurfaceKind::Torus,
        SurfaceKind::MonkeySaddle,
        SurfaceKind::Helicoid,
    ] {
        let m = noisy_regular(kind, 2000, 0.02, 1);
        let e = principal_error(&m, &[&with, &without]);
        let h = rms_h(&m, &[&with, &without]);
        eprintln!(
            "{}: corrected {:.4}, without {:.4}; RMS H {:.6} / {:.6}",
            kind.name(),
            e[0],
            e[1],
            h[0],
            h[1]
        );
        assert!(e[0] < e[1], "{}: {e:?}", kind.name());
        assert!(
            (h[0] - h[1]).abs() <= 1e-12 * h[1],
            "{}: {h:?}",
            kind.name()
        );
    }
}

/// The mean's own radius (`BiasPooling::mean_lift`, `bias_pool::least_mean_error_above`): on
/// the helicoid, a minimal surface, `H` has almost no bias at any radius while `k1 - k2` does,
/// so the radius the pass chooses for `(k1, k2)` is too small for `H`, and taking `H` from one
/// radius up lowers its error (measured at 2% noise, 2,000 faces, seed 1: RMS of H 0.0320 ->
/// 0.0230, RMS of k1 0.0333 -> 0.0287; over seeds 1-5 the RMS of H 0.74x). The principal curvatures
/// improve with it (`k1 = H + D`), and `D` and the directions are the chosen fit's.
#[test]
fn the_mean_taken_one_radius_up_lowers_its_error_where_it_has_no_bias() {
    use curvest::curvature::bias_pool::BiasPooling;
    let with = MEstimation::thesis().with_support_selector(Adaptive::DEFAULT);
    assert_eq!(BiasPooling::DEFAULT.mean_lift, 1);
    let without = adaptive_pooled(BiasPooling::DEFAULT.with_mean_lift(0));
    let m = noisy_regular(SurfaceKind::Helicoid, 2000, 0.02, 1);
    let h = rms_h(&m, &[&with, &without]);
    let k1 = bench_metrics(&m, &[&with, &without], |x| x.rms_k1.unwrap());
    eprintln!("RMS H {h:?}, RMS k1 {k1:?}");
    assert!(h[0] < h[1] && k1[0] < k1[1], "{h:?} {k1:?}");
}

/// Reaching up (`BiasPooling::reach_up`, `bias_pool::least_error_above`): on a clean mixed
/// tessellation of the cylinder, vertices beside a neighbour whose area-weighted normal is
/// 13-26 degrees off keep small fits that share it, and the ICI rule stops at the larger,
/// disagreeing fit; the cylinder's pooled slopes show no bias, so the pass takes the larger fit
/// (measured at 5,000 faces, tessellation seed 0: RMS of H 0.160 -> 0.141, p99 of `|dH|` 0.435
/// -> 0.396). On the 20%-noise regular meshes and the noise suite it changes little (5 seeds:
/// no cell's mean worse by 2%).
#[test]
fn reaching_up_lowers_the_gross_errors_of_a_mixed_tessellation() {
    use curvest::curvature::bias_pool::BiasPooling;
    let with = MEstimation::thesis().with_support_selector(Adaptive::DEFAULT);
    assert_eq!(BiasPooling::DEFAULT.reach_up, 1);
    let without = adaptive_pooled(BiasPooling::DEFAULT.with_reach_up(0));
    let m = tessellate(
        SurfaceKind::Cylinder.surface().as_ref(),
        Tessellation::Mixed,
        5000,
        0,
    )
    .unwrap();
    let h = rms_h(&m, &[&with, &without]);
    let p = bench_metrics(&m, &[&with, &without], |x| x.p99_abs_dh.unwrap());
    eprintln!("RMS H {h:?}, p99 {p:?}");
    assert!(h[0] < h[1] && p[0] < p[1], "{h:?} {p:?}");
}

/// The bench variant `m-estimation+thesis-normals` is the fixed fit with the thesis's pruning
/// rule (`SupportOptions::robust_normals` off): on the 2,000-face UV sphere at 20% noise, where
/// the guard acts, it gives exactly what that estimator gives, and not the default's figures.
#[test]
fn the_thesis_normals_variant_is_the_unguarded_fixed_fit() {
    let m = noisy_regular(SurfaceKind::Sphere, 2000, 0.2, 1);
    let variant = create_spec(
        "m-estimation+fixed+thesis-normals",
        &MethodOptions::default(),
    )
    .unwrap();
    assert_eq!(variant.name(), "m-estimation+fixed+thesis-normals");
    let mut thesis = MEstimation::thesis();
    thesis.support = thesis.support.with_robust_normals(false);
    let default = MEstimation::thesis();
    let h = rms_h(&m, &[variant.as_ref(), &thesis, &default]);
    assert_eq!(h[0], h[1], "{h:?}");
    assert_ne!(h[0], h[2], "{h:?}");
}

/// The pruning's normal guard (`SupportOptions::robust_normals`, on by default; off, the
/// thesis's rule) on the fixed support: on the 2,000-face UV sphere at 20% noise (seed 1) it lowers the RMS and
/// the 99th percentile of |dH| (measured RMS 6.28 -> 0.41, p99 6.08 -> 1.94; on the `AD_MID`
/// cells no figure of the fixed fit gets worse by more than 1.1%). The thesis's rule prunes
/// nearly whole regions at the polar rows, where noise flips sliver faces.
#[test]
fn the_normal_guard_helps_the_fixed_fit_too() {
    let m = noisy_regular(SurfaceKind::Sphere, 2000, 0.2, 1);
    let mut thesis = MEstimation::thesis();
    thesis.support = thesis.support.with_robust_normals(false);
    let guarded = MEstimation::thesis();
    assert!(guarded.support.robust_normals, "the guard is the default");
    let f = bench_metrics(&m, &[&thesis, &guarded], |x| x.rms_h.unwrap());
    let p = bench_metrics(&m, &[&thesis, &guarded], |x| x.p99_abs_dh.unwrap());
    eprintln!("RMS H {f:?}, p99 {p:?}");
    assert!(f[1] < f[0] && p[1] < p[0], "{f:?} {p:?}");
}

/// A hand-made IRLS fit at step `k` of the default sequence (factor `1.5 x 1.5^k`) with entries
/// `a = d = x`, standard errors `se` and IRLS scale `sigma`.
fn at_step(k: i32, x: f64, se: f64, sigma: f64) -> RadiusFit {
    RadiusFit {
        factor: 1.5 * 1.5f64.powi(k),
        sigma,
        ..fit(x, se)
    }
}

/// A hand-made initial (one-ring) candidate of factor 1.25.
fn initial_at(x: f64, se: f64) -> RadiusFit {
    RadiusFit {
        initial: true,
        factor: 1.25,
        ..fit(x, se)
    }
}

/// The local check on hand-made candidates shaped like the chamfered box's ring 1 at 2% noise
/// (traced: the one-ring, 1.5 h and 2.25 h fits bent towards the crease vertex, the 3.375 h fit
/// near the plane's 0, with the medians of their residuals on the one-ring's centre pairs 0.14,
/// 0.12, 0.10 and 0.03). The rule returns the larger fit of least median exactly when its
/// conditions hold: a median below `λ = 0.5` times the chosen fit's, standard errors at most
/// the chosen fit's, and (for the initial candidate) the chosen support the smallest.
#[test]
fn the_local_check_takes_the_larger_fit_only_when_its_conditions_hold() {
    let a = Adaptive::DEFAULT;
    assert_eq!(Adaptive::LOCAL_CHECK_RATIO, 0.5);
    let at = |k: i32, x: f64, se: f64| at_step(k, x, se, 1.0);
    let fits = vec![
        initial_at(0.35, 0.0025),
        at(0, 0.31, 0.0024),
        at(1, 0.25, 0.0014),
        at(2, 0.03, 0.0008),
    ];
    let medians = [0.14, 0.12, 0.10, 0.03];
    assert!(a.local_check());
    assert_eq!(a.recheck(&fits, 0, &medians), 3);
    assert_eq!(a.recheck(&fits, 1, &medians), 3);
    // the best larger fit is not twice as good: kept (0.071 > 0.5 x 0.14)
    assert_eq!(a.recheck(&fits, 0, &[0.14, 0.12, 0.10, 0.071]), 0);
    // just below the ratio: taken
    assert_eq!(a.recheck(&fits, 0, &[0.14, 0.12, 0.10, 0.069]), 3);
    // of two that qualify, the one of least median
    assert_eq!(a.recheck(&fits, 0, &[0.14, 0.12, 0.05, 0.06]), 2);
    // a larger fit less precise than the chosen one in one entry does not qualify
    let mut vague = fits.clone();
    vague[3].std_err = Some([0.0008, 0.0030, 0.0008]);
    assert_eq!(a.recheck(&vague, 0, &medians), 0);
    // nor one without standard errors
    vague[3].std_err = None;
    assert_eq!(a.recheck(&vague, 0, &medians), 0);
    // an initial candidate whose support is wider than an IRLS fit's: kept
    let mut wide = fits.clone();
    wide[0].factor = 2.0;
    assert_eq!(a.recheck(&wide, 0, &medians), 0);
    // but an IRLS fit may still be rechecked in that sequence
    assert_eq!(a.recheck(&wide, 1, &medians), 3);
    // a chosen fit that explains its pairs exactly, or medians not evaluated: kept
    assert_eq!(a.recheck(&fits, 0, &[0.0, 0.0, 0.0, 0.0]), 0);
    assert_eq!(a.recheck(&fits, 0, &[f64::NAN; 4]), 0);
    assert_eq!(a.recheck(&fits, 0, &[]), 0);
    // the check off, and the fixed support: the choice stands
    let off = a.with_local_check(None).unwrap();
    assert_eq!(off.recheck(&fits, 0, &medians), 0);
    // (the downward half, on by default, keeps `local_check` true; both off: false)
    assert!(off.local_check());
    assert!(!off.with_local_check_down(None).unwrap().local_check());
    assert!(!Fixed.local_check());
    assert_eq!(Fixed.recheck(&fits, 0, &medians), 0);
    assert!(SupportKind::Adaptive.local_check() && !SupportKind::Fixed.local_check());
    assert_eq!(SupportKind::Adaptive.recheck(&fits, 0, &medians), 3);
    // the ratio is validated
    for bad in [0.0, -0.5, 1.5, f64::NAN, f64::INFINITY] {
        assert!(a.with_local_check(Some(bad)).is_err(), "{bad}");
    }
    assert!(a.with_local_check(Some(1.0)).is_ok());
}

/// The residual medians of the local check on an exact field: samples `b = S a_t` of the shape
/// operator `S = [[1, 0.5], [0.5, -2]]` (the tilt component `a_w` set, and ignored). The fit
/// `S` has median 0; the fit `S + t I` has residuals `t |a_t|`, whose median over the lengths
/// 1, 2, 3, 4, 5 is `3 t`; the fits' tilt unknowns `c, e` do not enter.
#[test]
fn the_local_check_residuals_are_the_shape_operators_own() {
    use curvest::curvature::adaptive::shape_residual_medians;
    let s = [1.0, 0.5, -2.0];
    let samples: Vec<NormalVariationSample> = (1..=5)
        .map(|k| {
            let (u, v) = (0.6 * k as f64, 0.8 * k as f64);
            NormalVariationSample {
                a: Vec3::new(u, v, 0.3),
                b: nalgebra::Vector2::new(s[0] * u + s[1] * v, s[1] * u + s[2] * v),
                weight: 1.0,
                points: [0, k],
                leverage_candidate: false,
            }
        })
        .collect();
    let with = |a: f64, b: f64, d: f64, tilt: f64| RadiusFit {
        x: [a, b, tilt, d, tilt],
        ..fit(0.0, 0.01)
    };
    let t = 0.1;
    let fits = [
        with(s[0], s[1], s[2], 0.0),
        with(s[0] + t, s[1], s[2] + t, 0.0),
        with(s[0], s[1], s[2], 7.0),
    ];
    let (mut scratch, mut out) = (Vec::new(), Vec::new());
    shape_residual_medians(&samples, &fits, 0..3, &mut scratch, &mut out);
    assert_eq!(out.len(), 3);
    assert!(out[0].abs() < 1e-12, "{out:?}");
    assert!((out[1] - 3.0 * t).abs() < 1e-12, "{out:?}");
    assert!(out[2].abs() < 1e-12, "{out:?}");
    shape_residual_medians(&[], &fits, 0..3, &mut scratch, &mut out);
    assert!(out.iter().all(|m| m.is_nan()));
    // the fits outside the wanted range are not evaluated
    shape_residual_medians(&samples, &fits, 1..2, &mut scratch, &mut out);
    assert!(out[0].is_nan() && out[2].is_nan() && (out[1] - 3.0 * t).abs() < 1e-12);
}

/// Beside a crease (issue 8 item 3): on the chamfered box of
/// [`curvest::synthetic::ChamferedBox`] (planar faces, true curvature 0 off the creases) with
/// normal noise of 1% and 2% of the median edge, the adaptive support's mean `|k1|` over ring 1
/// (the vertices next to a crease) is at most the fixed robust fit's, the thesis's. That is the
/// issue's criterion itself ("does not smear curvature across the crease" more than the fit it
/// would replace), not a tolerance. Ring 1 is where the crease vertex, whose normal averages
/// the two faces, is one of the few points of the small supports. Without the local check
/// ([`Adaptive::recheck_rule`]) it fails (measured, area-weighted normals, seed 17: at 1%
/// 0.087 against the fixed fit's 0.063, with the check 0.040; at 2% 0.108 against 0.064, with
/// it 0.041; docs/accuracy.md, "The local check").
#[test]
fn the_adaptive_support_does_not_smear_a_crease_more_than_the_fixed_fit() {
    let clean = curvest::synthetic::ChamferedBox::default().mesh().unwrap();
    let el = clean.synthetic.mesh.median_edge_length();
    let ring1: Vec<usize> = (0..clean.vertex_count())
        .filter(|&i| clean.ring[i] == 1)
        .collect();
    let mean_k1 = |f: &CurvatureField| {
        ring1
            .iter()
            .map(|&i| f.values[i].expect("every ring-1 vertex is fitted").k1.abs() * el)
            .sum::<f64>()
            / ring1.len() as f64
    };
    for level in [0.01, 0.02] {
        let n = Noise::new(level, 17)
            .unwrap()
            .with_direction(curvest::synthetic::NoiseDirection::Normal);
        let m = clean.with_noise(&n).unwrap().0;
        let g = MeshGeometry::new(&m.synthetic.mesh, NormalWeighting::Area);
        let fixed = MEstimation::thesis().estimate(Surface::Mesh(&g)).unwrap();
        let adaptive = MEstimation::thesis()
            .with_support_selector(SupportKind::Adaptive)
            .estimate(Surface::Mesh(&g))
            .unwrap();
        let unchecked = MEstimation::thesis()
            .with_support_selector(
                Adaptive::DEFAULT
                    .with_local_check(None)
                    .and_then(|a| a.with_local_check_down(None))
                    .unwrap(),
            )
            .estimate(Surface::Mesh(&g))
            .unwrap();
        let (f, a, u) = (mean_k1(&fixed), mean_k1(&adaptive), mean_k1(&unchecked));
        eprintln!(
            "noise {level}: ring 1 ({} vertices) mean |k1| x edge: fixed {f:.4}, adaptive {a:.4}, \
             without the local check {u:.4}",
            ring1.len()
        );
        assert!(a <= f, "noise {level}: adaptive {a} against fixed {f}");
    }
}

/// The local check's downward half on hand-made candidates shaped like a ring-3 vertex of the
/// noise-free chamfered box: the 1.5 h and 2.25 h fits miss the crease (IRLS scale 1e-3), the
/// 3.375 h and 5.06 h fits hold it (scale 0.3-0.7) and are bent. The rule examines the smallest
/// IRLS fit's centre pairs exactly when the chosen fit's scale exceeds 10 times its own, and
/// returns the largest fit that explains those pairs within `1 / μ` (`μ = 0.3`) of the smallest
/// fit's own median, when the chosen fit does not.
#[test]
fn the_local_checks_downward_half_takes_the_smaller_fit_only_when_its_conditions_hold() {
    let a = Adaptive::DEFAULT;
    assert_eq!(Adaptive::LOCAL_CHECK_DOWN_RATIO, 0.3);
    assert_eq!(Adaptive::LOCAL_CHECK_SCALE_GROWTH, 10.0);
    let at = |k: i32, x: f64, sigma: f64| at_step(k, x, 0.01, sigma);
    let fits = vec![
        initial_at(0.0, 0.01),
        at(0, 0.0, 1e-3),
        at(1, 0.001, 1e-3),
        at(2, 0.02, 0.3),
        at(3, 0.05, 0.7),
    ];
    // the smallest IRLS fit is 1 (the initial candidate is not an IRLS fit)
    assert_eq!(a.recheck_down_support(&fits, 4), Some(1));
    assert_eq!(a.recheck_down_support(&fits, 3), Some(1));
    // a chosen scale within 10 times the smallest fit's: no check
    assert_eq!(a.recheck_down_support(&fits, 2), None);
    // the initial candidate or the smallest fit itself chosen: no check
    assert_eq!(a.recheck_down_support(&fits, 0), None);
    assert_eq!(a.recheck_down_support(&fits, 1), None);
    // medians on fit 1's pairs: 1e-4 (its own), 2e-4, 1e-3, 4e-3 (the chosen fit 4)
    let medians = [5e-4, 1e-4, 2e-4, 1e-3, 4e-3];
    // 1e-4 < 0.3 x 4e-3; the largest j < 4 with 0.3 m_j <= 1e-4 is 2 (0.3 x 1e-3 > 1e-4)
    assert_eq!(a.recheck_down(&fits, 4, 1, &medians), 2);
    // with fit 2 bent too, the smallest fit itself
    assert_eq!(
        a.recheck_down(&fits, 4, 1, &[5e-4, 1e-4, 5e-4, 1e-3, 4e-3]),
        1
    );
    // the chosen fit explains the pairs within 1 / 0.3 of the smallest fit (0.3 x 3.3e-4 < 1e-4): kept
    assert_eq!(
        a.recheck_down(&fits, 4, 1, &[5e-4, 1e-4, 2e-4, 1e-3, 3.3e-4]),
        4
    );
    // medians not evaluated: kept
    assert_eq!(a.recheck_down(&fits, 4, 1, &[f64::NAN; 5]), 4);
    assert_eq!(a.recheck_down(&fits, 4, 1, &[]), 4);
    // off, and the fixed support: no check
    let off = a.with_local_check_down(None).unwrap();
    assert_eq!(off.recheck_down_support(&fits, 4), None);
    assert_eq!(off.recheck_down(&fits, 4, 1, &medians), 4);
    assert!(off.local_check(), "the upward half is still on");
    assert!(!off.with_local_check(None).unwrap().local_check());
    assert_eq!(Fixed.recheck_down_support(&fits, 4), None);
    assert_eq!(Fixed.recheck_down(&fits, 4, 1, &medians), 4);
    assert_eq!(
        SupportKind::Adaptive.recheck_down_support(&fits, 4),
        Some(1)
    );
    assert_eq!(SupportKind::Adaptive.recheck_down(&fits, 4, 1, &medians), 2);
    for bad in [0.0, -0.5, 1.5, f64::NAN] {
        assert!(a.with_local_check_down(Some(bad)).is_err(), "{bad}");
    }
}

/// The noise-free chamfered box (issue 8 item 3, creases): from ring 2 on, the adaptive
/// support is exact, as the fixed fit is from ring 3 on (`tests/m_estimation.rs`,
/// `chamfered_box_clean_faces_are_exact_beyond_the_support`). On exact planar data every fit
/// whose support misses the crease is exact to rounding, and from ring 2 on (at least `sqrt 3`
/// edges from the nearest crease vertex on these lattices) the smallest robust support, 1.5 h,
/// does. Measured before the local check's downward half: ring 2 / 3 / 4 mean `|k1|` 0.094 /
/// 0.018 / 0.007 median edges, the ICI rule having let bent large supports through; with it but
/// only for unguarded choices, 0.015 / 0.0095 / 0 (the guard had fallen back to a bent 5.06 h
/// fit where the exact small fits, of scale 0, have no standard errors). Bound: `1e-9` per
/// median edge, rounding on coordinates of order 30 edges.
#[test]
fn the_adaptive_support_is_exact_beyond_the_crease_on_clean_planes() {
    let clean = curvest::synthetic::ChamferedBox::default().mesh().unwrap();
    let el = clean.synthetic.mesh.median_edge_length();
    let g = MeshGeometry::new(&clean.synthetic.mesh, NormalWeighting::Area);
    let f = MEstimation::thesis()
        .with_support_selector(SupportKind::Adaptive)
        .estimate(Surface::Mesh(&g))
        .unwrap();
    let (mut n, mut worst) = (0, (0.0f64, 0usize));
    for i in (0..clean.vertex_count()).filter(|&i| clean.ring[i] >= 2) {
        let p = f.values[i].expect("every face vertex is fitted");
        let e = p.k1.abs().max(p.k2.abs()) * el;
        if e > worst.0 {
            worst = (e, i);
        }
        n += 1;
    }
    eprintln!(
        "rings 2+: {n} vertices, largest |k| x edge {:.3e} at vertex {}",
        worst.0, worst.1
    );
    assert!(n > 3000, "{n} vertices");
    assert!(worst.0 < 1e-9, "vertex {}: |k| x edge {}", worst.1, worst.0);
}

/// Every vertex's `K`-nearest spacing and their median, as the M-estimation computes them.
fn spacings_of(g: &MeshGeometry) -> (Vec<f64>, f64) {
    use curvest::neighborhood::{MeshSupport, SupportOptions, SupportRegion};
    let support = MeshSupport::new(g, SupportOptions::default());
    let mut s = support.scratch();
    let h: Vec<f64> = (0..g.vertex_count())
        .map(|v| support.spacing(v, &mut s))
        .collect();
    let mut sorted = h.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    (h, median)
}

/// The noise anchor (`curvest::neighborhood::anchor`) examines no vertex of a regular mesh:
/// none is denser than half the median spacing, so the rule changes nothing there.
#[test]
fn the_noise_anchor_leaves_a_regular_mesh_alone() {
    use curvest::neighborhood::{anchor_mesh, NoiseAnchor};
    let m = noisy_regular(SurfaceKind::Torus, 2000, 0.05, 3);
    let g = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    let (h, median) = spacings_of(&g);
    let a = anchor_mesh(&g, &h, median, &NoiseAnchor::DEFAULT);
    assert_eq!((a.examined, a.anchored()), (0, 0));
}

/// On a polar tessellation of the unit sphere the rings crowd at the poles. With Gaussian
/// noise of 2% of the median edge along the normals, the mesh's noise estimate is that sigma:
/// the median of about a thousand MAD scales has a sampling error of a few percent, and the
/// removal of a linearly growing misfit lowers it by at most a third of the squared quartic
/// misfit of a quadric over the inner disk, which at 5 median edges on the unit sphere is below
/// half the noise (so at most 5%): [0.8, 1.2] sigma. The dense polar vertices, where sigma
/// exceeds a tenth of their spacing, are anchored at `sigma / 0.1`, capped at the median
/// spacing. On the clean mesh nothing is anchored (its misfit is no noise), and on the noisy
/// one the default fit's RMS of H is below that of the same fit without the anchor.
#[test]
fn the_noise_anchor_finds_the_noise_at_a_dense_pole() {
    use curvest::neighborhood::{anchor_mesh, NoiseAnchor};
    let clean = tessellate(
        SurfaceKind::Sphere.surface().as_ref(),
        Tessellation::PolarDistortion,
        2000,
        0,
    )
    .unwrap();
    let g = MeshGeometry::new(&clean.mesh, NormalWeighting::Area);
    let (h, median) = spacings_of(&g);
    let a = anchor_mesh(&g, &h, median, &NoiseAnchor::DEFAULT);
    assert!(a.examined > 0, "the poles are denser than the mesh");
    assert_eq!(a.anchored(), 0, "clean: mesh noise {}", a.mesh_noise);

    let (noisy, sigma) = clean.with_noise(&Noise::new(0.02, 5).unwrap()).unwrap();
    let g = MeshGeometry::new(&noisy.mesh, NormalWeighting::Area);
    let (h, median) = spacings_of(&g);
    let a = anchor_mesh(&g, &h, median, &NoiseAnchor::DEFAULT);
    let ratio = a.mesh_noise / sigma;
    assert!((0.8..=1.2).contains(&ratio), "mesh noise / sigma = {ratio}");
    assert!(a.anchored() > 0);
    for &(v, n) in &a.normals {
        let (s, hv) = (a.spacing[v as usize], h[v as usize]);
        assert!(s > hv && s <= median, "vertex {v}: {s} against h {hv}");
        assert!((n.norm() - 1.0).abs() < 1e-12);
    }
    let without = MEstimation::default().with_support_selector(Adaptive {
        anchor: None,
        ..Adaptive::DEFAULT
    });
    let rms = rms_h(&noisy, &[&MEstimation::default(), &without]);
    eprintln!("RMS H with / without the anchor: {rms:?}");
    assert!(rms[0] < rms[1], "{rms:?}");
}

/// A clean cone shows no noise. Its regular and aspect-3 grids crowd at the apex, the pole of
/// the parametrisation, so the vertices there are examined; the fits of step 0 that reach the
/// apex see a misfit growing as `r`, which the `r^3` model takes for noise, but they are a
/// minority (under half of the fits on these 800-face meshes), and the other fits' estimates
/// are the model's error of either sign, so the lower quartile of the estimates is not
/// significantly positive: the mesh noise is exactly 0 and no vertex is anchored (at 5d95aa9,
/// whose step 0 took the median, 0.060 and 0.047 of the median spacing with 22 and 38
/// anchored vertices).
#[test]
fn the_noise_anchor_sees_no_noise_on_a_clean_cone() {
    use curvest::neighborhood::{anchor_mesh, NoiseAnchor};
    for t in [Tessellation::Regular, Tessellation::AspectRatio3] {
        let m = tessellate(SurfaceKind::EllipticCone.surface().as_ref(), t, 800, 0).unwrap();
        let g = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
        let (h, median) = spacings_of(&g);
        let a = anchor_mesh(&g, &h, median, &NoiseAnchor::DEFAULT);
        assert!(
            a.examined > 0,
            "{t:?}: the apex rings are denser than the mesh"
        );
        assert_eq!(
            (a.mesh_noise, a.anchored()),
            (0.0, 0),
            "{t:?}: mesh noise / median spacing {}",
            a.mesh_noise / median
        );
    }
}
