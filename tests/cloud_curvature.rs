//! Robust curvature on point clouds (thesis §5.1; issue 4 item 5): accuracy on sampled
//! sphere, torus, cylinder and monkey-saddle clouds, uniform and with a 4x density gradient,
//! noise 0 to 5% of the mean spacing, with analytic normals (to isolate the fit) and with the
//! normals of `prepare_cloud` (the whole pipeline); orientation through the curvature path on a
//! noisy torus; invariance under similarities and permutations.

mod common;

use common::{check_permutation, check_similarity};
use curvest::cloud::{prepare_cloud, CloudNormalOptions, NormalMethod, DEFAULT_NORMAL_K};
use curvest::curvature::{CurvatureEstimator, MEstimation, Surface};
use curvest::field::{CurvatureField, PrincipalCurvatures};
use curvest::fit::InverseSquaredDistance;
use curvest::geometry::CloudGeometry;
use curvest::geometry::{Point3, PointCloud, Vec3};
use curvest::synthetic::testing::similarity3;
use curvest::synthetic::{
    displace, AnalyticSurface, Cylinder, GaussianStream, MonkeySaddle, NoiseDirection, Sphere,
    Torus,
};
use proptest::prelude::*;

/// The options of these tests: PCA normals (their tolerances are PCA's; the jet, the default
/// method, has its own tests in tests/cloud_jet.rs).
fn pca() -> CloudNormalOptions {
    CloudNormalOptions::default().with_method(NormalMethod::Pca)
}

/// A cloud sampled from an analytic surface, with its ground truth.
struct Sampled {
    points: Vec<Point3>,
    /// True unit normals (outward) at the sampled parameters.
    normals: Vec<Vec3>,
    truth: Vec<PrincipalCurvatures>,
    /// Points within 2 local spacings of the boundary of an open patch.
    excluded: Vec<bool>,
    /// Mean spacing `sqrt(area / n)`.
    h_mean: f64,
    /// Smallest and largest local spacing `1 / sqrt(density)` (equal without a gradient).
    h_dense: f64,
    h_sparse: f64,
    /// Largest `|k1|, |k2|` and largest `|grad S|` (Frobenius norm of the curvature derivative
    /// tensor, `sqrt(C111^2 + 3 C112^2 + 3 C122^2 + C222^2)`) over the sampled points.
    kappa_max: f64,
    grad_max: f64,
}

/// Grid resolution for the numerical bounds and integrals over the parameter domain.
const GRID: usize = 400;

/// `n` points of `s`, uniform by area (rejection sampling on the parameter rectangle with
/// acceptance `|x_u x x_v| / max |x_u x x_v|`) or, with `gradient`, with a density that grows
/// linearly from 1 to 4 along `x` across the shape (acceptance multiplied by `w(p) / 4`,
/// `w = 1 + 3 (x - x_min) / (x_max - x_min)`). Seeded (ChaCha8 through [`GaussianStream`]).
///
/// The local density is `rho(p) = n w(p) / W`, `W = integral of w dA` (midpoint rule on a
/// 400 x 400 grid), so the local spacing is `h(p) = 1 / sqrt(rho(p))`.
fn sample(s: &dyn AnalyticSurface, n: usize, gradient: bool, seed: u64) -> Sampled {
    let dom = s.domain();
    let [du, dv] = dom.extent();
    let jac = |u: f64, v: f64| {
        let d = s.derivatives(u, v);
        d.xu.cross(&d.xv).norm()
    };
    let (mut jmax, mut xmin, mut xmax, mut area) = (0f64, f64::MAX, f64::MIN, 0.0);
    let cell = du * dv / (GRID * GRID) as f64;
    for i in 0..=GRID {
        for j in 0..=GRID {
            let [u, v] = dom.at(i as f64 / GRID as f64, j as f64 / GRID as f64);
            jmax = jmax.max(jac(u, v));
            let x = s.position(u, v).x;
            xmin = xmin.min(x);
            xmax = xmax.max(x);
        }
    }
    // 1% margin: the grid maximum of a smooth function is within O(1/GRID^2) of the maximum.
    jmax *= 1.01;
    let w = |p: &Point3| {
        if gradient {
            1.0 + 3.0 * (p.x - xmin) / (xmax - xmin)
        } else {
            1.0
        }
    };
    let mut wint = 0.0;
    for i in 0..GRID {
        for j in 0..GRID {
            let [u, v] = dom.at(
                (i as f64 + 0.5) / GRID as f64,
                (j as f64 + 0.5) / GRID as f64,
            );
            let a = jac(u, v) * cell;
            area += a;
            wint += w(&s.position(u, v)) * a;
        }
    }
    let wmax = if gradient { 4.0 } else { 1.0 };
    let mut g = GaussianStream::new(seed);
    let (mut points, mut normals, mut truth, mut params) = (vec![], vec![], vec![], vec![]);
    while points.len() < n {
        let [u, v] = dom.at(g.uniform(), g.uniform());
        let p = s.position(u, v);
        if g.uniform() * jmax * wmax > jac(u, v) * w(&p) {
            continue;
        }
        let (Some(nrm), Some(k)) = (s.normal(u, v), s.principal(u, v)) else {
            continue;
        };
        points.push(p);
        normals.push(nrm);
        truth.push(k);
        params.push([u, v]);
    }
    let h_at = |p: &Point3| (wint / (n as f64 * w(p))).sqrt();
    // Distance to the boundary of an open patch, in parameter units; on the cylinder
    // (|x_v| = 1) and the monkey saddle (|x_u|, |x_v| >= 1) it is at most the distance on the
    // surface, so excluding a parameter distance below 2 h excludes every point within 2
    // spacings of the boundary.
    let excluded = params
        .iter()
        .zip(&points)
        .map(|([u, v], p)| {
            let mut d = f64::INFINITY;
            if !dom.closed_u {
                d = d.min(u - dom.u[0]).min(dom.u[1] - u);
            }
            if !dom.closed_v && !dom.pole_v_min {
                d = d.min(v - dom.v[0]);
            }
            if !dom.closed_v && !dom.pole_v_max {
                d = d.min(dom.v[1] - v);
            }
            d < 2.0 * h_at(p)
        })
        .collect();
    let kappa_max = truth
        .iter()
        .map(|k| k.k1.abs().max(k.k2.abs()))
        .fold(0.0, f64::max);
    let grad_max = params
        .iter()
        .map(|&[u, v]| {
            s.curvature_derivative(u, v).map_or(0.0, |c| {
                let c = c.c;
                (c[0] * c[0] + 3.0 * c[1] * c[1] + 3.0 * c[2] * c[2] + c[3] * c[3]).sqrt()
            })
        })
        .fold(0.0, f64::max);
    Sampled {
        points,
        normals,
        truth,
        excluded,
        h_mean: (area / n as f64).sqrt(),
        h_dense: (wint / (n as f64 * wmax)).sqrt(),
        h_sparse: (wint / n as f64).sqrt(),
        kappa_max,
        grad_max,
    }
}

/// Which normals the estimator gets.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Normals {
    /// The analytic normals at the sampled parameters (isolates the fit).
    Analytic,
    /// `prepare_cloud` with the defaults: PCA of the 12 nearest, oriented outward.
    Computed,
}

/// RMS errors of k1, k2, H over the evaluated points, and the evaluated points without an
/// estimate.
#[derive(Clone, Copy, Debug)]
struct Rms {
    k1: f64,
    k2: f64,
    h: f64,
    missing: usize,
    evaluated: usize,
}

fn rms(s: &Sampled, f: &CurvatureField) -> Rms {
    let (mut e1, mut e2, mut eh, mut n, mut missing, mut evaluated) = (0., 0., 0., 0, 0, 0);
    for i in 0..s.points.len() {
        if s.excluded[i] {
            continue;
        }
        evaluated += 1;
        let Some(e) = f.values[i] else {
            missing += 1;
            continue;
        };
        let t = s.truth[i];
        e1 += (e.k1 - t.k1).powi(2);
        e2 += (e.k2 - t.k2).powi(2);
        eh += (e.mean() - t.mean()).powi(2);
        n += 1;
    }
    let r = |x: f64| (x / n.max(1) as f64).sqrt();
    Rms {
        k1: r(e1),
        k2: r(e2),
        h: r(eh),
        missing,
        evaluated,
    }
}

/// The noisy positions: Gaussian, per-axis deviation `level x h_mean`, along the true normal
/// and in the tangent plane (DESIGN.md §1), seeded.
fn noisy(s: &Sampled, level: f64, seed: u64) -> Vec<Point3> {
    let mut p = s.points.clone();
    displace(
        &mut p,
        &s.normals,
        level * s.h_mean,
        NoiseDirection::Full,
        seed,
    )
    .unwrap();
    p
}

fn estimate(points: Vec<Point3>, normals: Normals, truth_normals: &[Vec3]) -> CurvatureField {
    let cloud = PointCloud::new(points, None).unwrap();
    let est = MEstimation::thesis();
    match normals {
        Normals::Analytic => {
            let g = CloudGeometry {
                cloud: &cloud,
                normals: truth_normals.to_vec(),
            };
            est.estimate(Surface::Cloud(&g)).unwrap()
        }
        Normals::Computed => {
            let p = prepare_cloud(&cloud, &pca()).unwrap();
            est.estimate(Surface::Cloud(&p.geometry)).unwrap()
        }
    }
}

/// The tolerances of an accuracy test, derived from the surface's constants and the sampling.
///
/// Notation: `h` the local spacing (`h_dense` to `h_sparse`), `sigma = level x h_mean` the
/// per-axis noise, `kappa` = [`Sampled::kappa_max`], `L` = [`Sampled::grad_max`].
/// * Support: `R = 3 x` (mean distance to the 6 nearest) `~ 2.9 h` for uniform random points
///   (the mean of `E r_j = Gamma(j + 1/2) / Gamma(j) h / sqrt(pi)`, `j = 1..6`, is `0.98 h`),
///   holding `n = pi R^2 / h^2 ~ 26` points. Both scale with the local `h`, so the ratios below
///   do not depend on the density except through `sigma / h`, taken at `h_dense` (worst).
/// * Bias of fitting one constant shape operator `S` over the ball: the first-order term
///   `grad S . m` cancels for a centred sample and is left by the sampling imbalance, the
///   weighted mean offset `|m| ~ R / sqrt(n)`: at most `3 L R / sqrt(n)` (3 deviations); the
///   second-order term of a normal field that is not affine in the position is
///   `kappa^3 R^2 / 2` (Taylor remainder of the normal map). On the sphere and the cylinder the
///   normal field is affine (`n = p / r`, `n = P_xy p / r`), so the fit is exact: bias 0.
/// * Noise with analytic normals (errors in the variables `e`): each sample's residual is
///   `S de`, `|de| ~ sqrt(2) sigma`, and the least-squares slope over `n` independent points
///   with lever arm `R / 2` (rms coordinate over a disc) errs by
///   `dS = 2 sqrt(2) kappa sigma / (R sqrt(n))` per entry.
/// * Computed normals (PCA of the k = 12 nearest, radius `r_k = sqrt(k / pi) h`): the plane
///   tilts towards the neighbourhood's centroid, `kappa r_k / sqrt(k)`, and with the noise,
///   `2 sigma / (r_k sqrt(k))` (Mitra and Nguyen 2003); this normal error `eps` enters the fit
///   as `dS = 2 eps / (R sqrt(n))` per entry.
/// * `k1`, `k2` move by at most `|dS|_2 <= |dS|_F ~ 2 dS` (Weyl): tolerance
///   `bias + 3 x 2 dS` (3 deviations); `H` is half the trace: `bias + 3 dS`.
#[derive(Clone, Copy, Debug)]
struct Tolerance {
    k: f64,
    h: f64,
}

fn tolerance(s: &Sampled, level: f64, normals: Normals, affine: bool) -> Tolerance {
    let n_pts = std::f64::consts::PI * 2.9f64.powi(2);
    let sqn = n_pts.sqrt();
    let (kappa, l) = (s.kappa_max, s.grad_max);
    let sigma = level * s.h_mean;
    // Ratios at the local spacing: R = 2.9 h, r_k = sqrt(k / pi) h.
    let r_over_h = 2.9;
    let rk_over_h = (DEFAULT_NORMAL_K as f64 / std::f64::consts::PI).sqrt();
    let sqk = (DEFAULT_NORMAL_K as f64).sqrt();
    let bias = if affine {
        0.0
    } else {
        let r = r_over_h * s.h_sparse;
        3.0 * l * r / sqn + 0.5 * kappa.powi(3) * r * r
    };
    let hd = s.h_dense;
    let mut ds = 2.0 * 2f64.sqrt() * kappa * sigma / (r_over_h * hd * sqn);
    if normals == Normals::Computed {
        // eps is dimensionless; dS = 2 eps / (R sqrt(n)) with R = 2.9 h at the same h for the
        // tilt term (so it does not depend on h) and at h_dense for the noise term.
        let tilt = kappa * rk_over_h / sqk; // eps / h
        let noise = 2.0 * sigma / (rk_over_h * hd * sqk); // eps
        ds += 2.0 * tilt / (r_over_h * sqn) + 2.0 * noise / (r_over_h * hd * sqn);
    }
    // Rounding: the fit of an exact sample is exact to ~1e-12 relative; 1e-9 absolute floor.
    Tolerance {
        k: bias + 6.0 * ds + 1e-9,
        h: bias + 3.0 * ds + 1e-9,
    }
}

/// One accuracy case: sample, perturb, estimate, compare with the tolerance.
fn check(
    name: &str,
    s: &dyn AnalyticSurface,
    n: usize,
    gradient: bool,
    level: f64,
    normals: Normals,
    affine: bool,
) {
    let smp = sample(s, n, gradient, 17);
    let f = estimate(noisy(&smp, level, 29), normals, &smp.normals);
    let e = rms(&smp, &f);
    let tol = tolerance(&smp, level, normals, affine);
    eprintln!(
        "{name} n={n} gradient={gradient} noise={level} {normals:?}: RMS k1 {:.4} k2 {:.4} \
         H {:.4} (tolerance k {:.4}, H {:.4}); {} evaluated",
        e.k1, e.k2, e.h, tol.k, tol.h, e.evaluated
    );
    assert_eq!(e.missing, 0, "{name}: points without an estimate");
    assert!(
        e.evaluated > n / 2,
        "{name}: only {} points evaluated",
        e.evaluated
    );
    assert!(
        e.k1 <= tol.k && e.k2 <= tol.k && e.h <= tol.h,
        "{name} gradient={gradient} noise={level} {normals:?}: {e:?} exceeds {tol:?}"
    );
}

/// The four cases of every surface: analytic normals without noise (the fit alone) and with a
/// density gradient at 5% noise; computed normals without noise (uniform) and with the
/// gradient at 2.5% noise (the whole pipeline).
fn four_cases(name: &str, s: &dyn AnalyticSurface, n: usize, affine: bool) {
    check(name, s, n, false, 0.0, Normals::Analytic, affine);
    check(name, s, n, true, 0.05, Normals::Analytic, affine);
    check(name, s, n, false, 0.0, Normals::Computed, affine);
    check(name, s, n, true, 0.025, Normals::Computed, affine);
}

/// Unit sphere, 3000 points (`h ~ 0.065`). With analytic normals and no noise the fit is
/// exact (tolerance 1e-9).
#[test]
fn sphere_cloud_accuracy() {
    let s = Sphere::default();
    check("sphere", &s, 3000, false, 0.0, Normals::Analytic, true);
    check("sphere", &s, 3000, true, 0.05, Normals::Analytic, true);
    check("sphere", &s, 3000, true, 0.025, Normals::Computed, true);
}

/// The noise-free uniform sphere with computed normals: with the thesis's weights
/// (`2 / (d_i^2 + d_j^2)`, and `1 / d^2` in the initial K-nearest fit) RMS k1 was 0.65 against
/// the derived tolerance 0.45. The median |dH| was 0.03; the RMS came from 9 of 3000 points with
/// |dH| > 1 (up to 13), every one with a nearest neighbour at 0.03 to 0.19 spacings (the
/// median is 0.48): a near-coincident pair whose PCA normals differ by their independent tilts
/// makes `dn / |e|` huge, and the unbounded weights let that one pair dominate. The default
/// weight is now softened (`SoftenedInverseSquaredDistance`, in both the initial and the robust
/// fit), which bounds it; measured RMS k1 0.17.
#[test]
fn sphere_cloud_computed_normals_noise_free() {
    check(
        "sphere",
        &Sphere::default(),
        3000,
        false,
        0.0,
        Normals::Computed,
        true,
    );
}

/// The same cloud with the thesis's unsoftened weight keeps the failure described above, which
/// shows that the softening (not another change) fixed it: RMS k1 above the tolerance.
#[test]
fn sphere_cloud_thesis_weights_are_dominated_by_near_pairs() {
    // The cloud of `check` above (same seeds).
    let smp = sample(&Sphere::default(), 3000, false, 17);
    let cloud = PointCloud::new(noisy(&smp, 0.0, 29), None).unwrap();
    let p = prepare_cloud(&cloud, &pca()).unwrap();
    let thesis = MEstimation::thesis().with_weight(InverseSquaredDistance);
    let e = rms(&smp, &thesis.estimate(Surface::Cloud(&p.geometry)).unwrap());
    let soft = rms(
        &smp,
        &MEstimation::thesis()
            .estimate(Surface::Cloud(&p.geometry))
            .unwrap(),
    );
    eprintln!(
        "sphere, thesis weights: RMS k1 {:.3}; softened {:.3}",
        e.k1, soft.k1
    );
    assert!(e.k1 > 2.0 * soft.k1, "thesis {} softened {}", e.k1, soft.k1);
}

/// Cylinder `r = 1`, height 2 (open: points within 2 spacings of the rims are excluded),
/// 3000 points. Exact with analytic normals and no noise.
#[test]
fn cylinder_cloud_accuracy() {
    four_cases("cylinder", &Cylinder::default(), 3000, true);
}

/// Torus `c = 2`, `a = 1`, 4000 points (`h ~ 0.14`): curvature varies (`L ~ 1.47`).
#[test]
fn torus_cloud_accuracy() {
    four_cases("torus", &Torus::default(), 4000, false);
}

/// Monkey saddle over `[-1, 1]^2` (open), 4000 points (`h ~ 0.048`); `L ~ 12` at the corners,
/// so the bias bound is loose here.
#[test]
fn monkey_saddle_cloud_accuracy() {
    four_cases("monkey-saddle", &MonkeySaddle::default(), 4000, false);
}

/// Orientation on a noisy torus (5% noise, 4000 points, computed normals): the normals the
/// curvature path receives agree with the true outward normal (positive dot product) at no
/// fewer than 99.9% of the points. The curvature's sign follows them, so the tube curvature
/// `1/a = 1` must come out as a positive `k1`: at no fewer than (0.999 - RMS k1^2) of the
/// points, since by Chebyshev the share of points whose `k1` is off by more than 1 is at most
/// `(RMS k1 / 1)^2`.
#[test]
fn noisy_torus_orientation_through_the_curvature_path() {
    let smp = sample(&Torus::default(), 4000, false, 5);
    let cloud = PointCloud::new(noisy(&smp, 0.05, 6), None).unwrap();
    let p = prepare_cloud(&cloud, &pca()).unwrap();
    let n = smp.points.len() as f64;
    let agree = p
        .geometry
        .normals
        .iter()
        .zip(&smp.normals)
        .filter(|(a, b)| a.dot(b) > 0.0)
        .count() as f64;
    assert!(agree >= 0.999 * n, "{agree} of {n} normals outward");
    let f = MEstimation::thesis()
        .estimate(Surface::Cloud(&p.geometry))
        .unwrap();
    let e = rms(&smp, &f);
    let positive = f.values.iter().flatten().filter(|k| k.k1 > 0.0).count() as f64;
    let bound = 0.999 - e.k1.powi(2);
    eprintln!(
        "torus orientation: {agree} of {n} normals outward; k1 > 0 at {positive} (RMS k1 {:.4}, \
         bound {:.4} n)",
        e.k1, bound
    );
    assert!(positive >= bound * n, "k1 > 0 at {positive} of {n}");
}

/// A small noisy torus cloud (1500 points, 2% noise) for the invariance properties.
fn small_torus() -> Vec<Point3> {
    let smp = sample(&Torus::default(), 1500, false, 41);
    noisy(&smp, 0.02, 42)
}

fn pipeline(points: Vec<Point3>) -> CurvatureField {
    estimate(points, Normals::Computed, &[])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    /// Rotation, translation and scale: PCA, the kd-tree support and the fit all work in
    /// local frames with bandwidths relative to the local spacing, so the whole pipeline
    /// (normals included) is equivariant up to rounding; IRLS stops on a relative step of
    /// 1e-10, so two runs may stop one iteration apart: 1e-7 relative (as on meshes).
    #[test]
    fn cloud_similarity_invariance(t in similarity3()) {
        let p = small_torus();
        let a = pipeline(p.clone());
        let b = pipeline(p.iter().map(|x| t.apply_point(x)).collect());
        check_similarity(&a, &b, &t, 1e-7)?;
    }

    /// Permuting the points permutes the output (same tolerance reasoning: sums in another
    /// order, the orientation tree grown from another root, but the same per-component
    /// outward flip).
    #[test]
    fn cloud_permutation_permutes_output(seed in any::<u64>()) {
        let p = small_torus();
        let mut perm: Vec<usize> = (0..p.len()).collect();
        let mut g = GaussianStream::new(seed);
        for i in (1..perm.len()).rev() {
            let j = ((g.uniform() * (i + 1) as f64) as usize).min(i);
            perm.swap(i, j);
        }
        let a = pipeline(p.clone());
        let b = pipeline(perm.iter().map(|&i| p[i]).collect());
        check_permutation(&a, &b, &perm, 1e-7)?;
    }
}

/// The kd-tree's support visits the points in its leaf order (for cache locality); the results
/// must be those of the same fit visiting the points in index order, bit for bit. The
/// brute-force index has no locality order and returns the same neighbourhoods (both are
/// sorted by (distance, index) by the support), so the two runs differ only in the order of
/// the work.
#[test]
fn cloud_fits_do_not_depend_on_the_visit_order() {
    use curvest::cloud::KdTree;
    use curvest::neighborhood::{BruteForceIndex, SpatialIndex};
    let pts = small_torus();
    let cloud = PointCloud::new(pts, None).unwrap();
    let p = prepare_cloud(&cloud, &pca()).unwrap();
    let tree = KdTree::new(&cloud.positions).unwrap();
    let order = tree.locality_order().unwrap();
    assert!(
        order.windows(2).any(|w| w[1] != w[0] + 1),
        "the leaf order is not the index order"
    );
    let est = MEstimation::thesis();
    let a = est.fits_cloud_with(&p.geometry, &tree).unwrap();
    let b = est
        .fits_cloud_with(&p.geometry, &BruteForceIndex::new(&cloud.positions))
        .unwrap();
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        match (x, y) {
            (Ok((fx, sx)), Ok((fy, sy))) => {
                assert_eq!(sx, sy, "point {i}");
                assert_eq!(fx.shape, fy.shape, "point {i}");
                assert_eq!(fx.report, fy.report, "point {i}");
            }
            (Err(sx), Err(sy)) => assert_eq!(sx, sy, "point {i}"),
            _ => panic!("point {i}: {x:?} vs {y:?}"),
        }
    }
}

/// `estimate_cloud_with_tree` (the CLI's path: the tree built for the normals is reused) gives
/// exactly `estimate`'s field (which builds its own tree over the same points); a tree over
/// other points is an error, not a silent misuse.
#[test]
fn reusing_the_normals_tree_changes_nothing() {
    use curvest::cloud::KdTree;
    let pts = small_torus();
    let cloud = PointCloud::new(pts.clone(), None).unwrap();
    let p = prepare_cloud(&cloud, &pca()).unwrap();
    let est = MEstimation::thesis();
    let a = est.estimate(Surface::Cloud(&p.geometry)).unwrap();
    let b = est.estimate_cloud_with_tree(&p.geometry, &p.tree).unwrap();
    assert_eq!(a.values, b.values);
    let other = KdTree::new(&pts[..100]).unwrap();
    assert!(est.estimate_cloud_with_tree(&p.geometry, &other).is_err());
}
