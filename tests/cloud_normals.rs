//! Normals of point clouds: PCA accuracy on a sphere against a derived bound, orientation on
//! noisy closed and open surfaces, the viewpoint rule, given normals, degenerate input, and
//! invariance under similarities and permutations.
//!
//! The clouds are sampled here from closed-form parametrisations (uniform by area, seeded).

use std::f64::consts::PI;

use curvest::cloud::{
    prepare_cloud, CloudNormalOptions, NormalMethod, NormalSource, DEFAULT_NORMAL_K,
};
use curvest::geometry::{Frame, Point3, PointCloud, Vec3};
use nalgebra::{Matrix2, Quaternion, UnitQuaternion};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

/// The options of these tests: PCA normals (their tolerances are PCA's; the jet, the default
/// method, has its own tests in tests/cloud_jet.rs).
fn pca() -> CloudNormalOptions {
    CloudNormalOptions::default().with_method(NormalMethod::Pca)
}

/// Points with their true unit normals (outward for closed surfaces).
struct Sample {
    points: Vec<Point3>,
    normals: Vec<Vec3>,
    /// Mean spacing `sqrt(area / #P)`.
    spacing: f64,
}

fn gauss3(rng: &mut StdRng) -> Vec3 {
    Vec3::new(
        StandardNormal.sample(rng),
        StandardNormal.sample(rng),
        StandardNormal.sample(rng),
    )
}

/// Uniform on the sphere of radius `r` about the origin (normalised Gaussian vectors).
fn sphere(n: usize, r: f64, seed: u64) -> Sample {
    let mut rng = StdRng::seed_from_u64(seed);
    let normals: Vec<Vec3> = (0..n)
        .map(|_| loop {
            let g = gauss3(&mut rng);
            if g.norm() > 1e-6 {
                break g.normalize();
            }
        })
        .collect();
    Sample {
        points: normals.iter().map(|n| Point3::from(n * r)).collect(),
        normals,
        spacing: (4.0 * PI * r * r / n as f64).sqrt(),
    }
}

/// Uniform by area on the torus with centre radius `c` and tube radius `a`:
/// `p(u, v) = ((c + a cos v) cos u, (c + a cos v) sin u, a sin v)`, outward normal
/// `(cos v cos u, cos v sin u, sin v)`; the area element `a (c + a cos v) du dv` is sampled by
/// rejection in `v`.
fn torus(n: usize, c: f64, a: f64, seed: u64) -> Sample {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut points = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    while points.len() < n {
        let u = rng.random::<f64>() * 2.0 * PI;
        let v = rng.random::<f64>() * 2.0 * PI;
        if rng.random::<f64>() * (c + a) > c + a * v.cos() {
            continue;
        }
        let rho = c + a * v.cos();
        points.push(Point3::new(rho * u.cos(), rho * u.sin(), a * v.sin()));
        normals.push(Vec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin()));
    }
    Sample {
        points,
        normals,
        spacing: (4.0 * PI * PI * c * a / n as f64).sqrt(),
    }
}

/// Uniform on the open cylinder `x^2 + y^2 = r^2`, `|z| <= h / 2`; outward normal radial.
fn cylinder(n: usize, r: f64, h: f64, seed: u64) -> Sample {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut points = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    for _ in 0..n {
        let u = rng.random::<f64>() * 2.0 * PI;
        let z = (rng.random::<f64>() - 0.5) * h;
        points.push(Point3::new(r * u.cos(), r * u.sin(), z));
        normals.push(Vec3::new(u.cos(), u.sin(), 0.0));
    }
    Sample {
        points,
        normals,
        spacing: (2.0 * PI * r * h / n as f64).sqrt(),
    }
}

/// The height field `z = 0.1 sin(2x) cos(2y)` over `[-1, 1]^2`, sampled uniformly in `(x, y)`
/// (the slope is at most 0.2 sqrt 2, so the density varies by under 8%); normal
/// `(-f_x, -f_y, 1)` normalised (upward).
fn height_field(n: usize, seed: u64) -> Sample {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut points = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    for _ in 0..n {
        let x = rng.random::<f64>() * 2.0 - 1.0;
        let y = rng.random::<f64>() * 2.0 - 1.0;
        let z = 0.1 * (2.0 * x).sin() * (2.0 * y).cos();
        let fx = 0.2 * (2.0 * x).cos() * (2.0 * y).cos();
        let fy = -0.2 * (2.0 * x).sin() * (2.0 * y).sin();
        points.push(Point3::new(x, y, z));
        normals.push(Vec3::new(-fx, -fy, 1.0).normalize());
    }
    Sample {
        points,
        normals,
        spacing: (4.0 / n as f64).sqrt(),
    }
}

/// Adds isotropic Gaussian noise of deviation `sigma` to every coordinate.
fn add_noise(points: &mut [Point3], sigma: f64, seed: u64) {
    let mut rng = StdRng::seed_from_u64(seed);
    for p in points {
        *p += gauss3(&mut rng) * sigma;
    }
}

fn computed_normals(points: Vec<Point3>, options: &CloudNormalOptions) -> Vec<Vec3> {
    let cloud = PointCloud::new(points, None).unwrap();
    let prepared = prepare_cloud(&cloud, options).unwrap();
    assert_eq!(prepared.report.source, NormalSource::Computed);
    assert!(prepared
        .geometry
        .normals
        .iter()
        .all(|n| n.iter().all(|c| c.is_finite())));
    prepared.geometry.normals
}

/// Share of points whose normal has a positive dot product with the true one.
fn agreement(normals: &[Vec3], truth: &[Vec3]) -> f64 {
    let ok = normals
        .iter()
        .zip(truth)
        .filter(|(n, t)| n.dot(t) > 0.0)
        .count();
    ok as f64 / normals.len() as f64
}

/// PCA normals on a clean sphere are within a bound derived from the chord of each
/// neighbourhood.
///
/// Derivation. Let point `p` have unit radial `e = p / R`, and let its k nearest points
/// `x_j` (centroid-centred `y_j`) lie within chord `d` of `p` (`d` = the largest neighbour
/// distance), hence within the angle `alpha = 2 asin(d / 2R)` of `e` as seen from the centre.
/// Then `e . x_j` lies in `[R cos alpha, R]`, so (Popoviciu) its standard deviation is
/// `s_n <= R (1 - cos alpha) / 2`. Let `s_t` be the smallest standard deviation of the
/// neighbours along a tangent direction at `p` (the square root of the smaller eigenvalue of
/// their 2x2 tangential covariance). Write the PCA normal as `n = cos(phi) e + sin(phi) t`, `t`
/// a unit tangent, `phi` in `[0, pi/2]` (the sign of `n` is irrelevant). Since
/// `SD(A + B) >= |SD(A) - SD(B)|`, `SD(n . y) >= sin(phi) s_t - cos(phi) s_n`; and
/// `SD(n . y) <= SD(e . y) = s_n` because `n` minimises the spread. Hence
/// `sin(phi) <= 2 s_n / s_t`. Rounding (positions ~1, covariances ~d^2 ~ 1e-3) adds under
/// 1e-9 to `sin(phi)`. The bound is of the order of the chord angle `d / R`: for the k = 12
/// neighbourhoods of 4000 points, `d ~ 0.1` and the bound ~ 0.1 rad; we also check that the
/// typical (median) bound is below 0.15 rad, so that the test is not vacuous.
#[test]
fn sphere_pca_normals_within_chord_bound() {
    let r = 1.0;
    let s = sphere(4000, r, 1);
    let cloud = PointCloud::new(s.points.clone(), None).unwrap();
    let prepared = prepare_cloud(&cloud, &pca()).unwrap();
    let knn = prepared.knn.as_ref().unwrap();
    assert_eq!(knn.k(), DEFAULT_NORMAL_K);
    assert_eq!(prepared.report.degenerate, 0);
    let mut bounds = Vec::new();
    for i in 0..s.points.len() {
        let e = s.normals[i];
        let n = prepared.geometry.normals[i];
        let sin_phi = n.cross(&e).norm();
        let d = *knn.distances(i).last().unwrap();
        let alpha = 2.0 * (d / (2.0 * r)).asin();
        let s_n = r * (1.0 - alpha.cos()) / 2.0;
        let idx = knn.indices(i);
        let kk = idx.len() as f64;
        let mean = idx
            .iter()
            .fold(Vec3::zeros(), |acc, &j| acc + s.points[j as usize].coords)
            / kk;
        let f = Frame::from_normal(e);
        let mut c = Matrix2::zeros();
        for &j in idx {
            let y = s.points[j as usize].coords - mean;
            let t = nalgebra::Vector2::new(y.dot(&f.u), y.dot(&f.v));
            c += t * t.transpose() / kk;
        }
        let s_t = c.symmetric_eigenvalues().min().sqrt();
        let bound = 2.0 * s_n / s_t;
        assert!(
            sin_phi <= bound + 1e-9,
            "point {i}: sin(phi) = {sin_phi} > bound {bound}"
        );
        bounds.push(bound);
        // Orientation: outward everywhere on a clean sphere.
        assert!(n.dot(&e) > 0.0, "point {i} points inward");
    }
    bounds.sort_by(f64::total_cmp);
    assert!(
        bounds[bounds.len() / 2] < 0.15,
        "median bound {}",
        bounds[bounds.len() / 2]
    );
}

/// Orientation on a noisy torus: at least 99.9% of the normals agree in sign with the true
/// outward normal, at noise 1%, 10% and 25% of the mean spacing (isotropic Gaussian,
/// deviation `p h` per coordinate, `h = sqrt(area / #P)`).
///
/// 20,000 points on the torus c = 1, a = 0.35: `h ~ 0.026`, the tube radius is ~13 spacings
/// and the k = 12 neighbourhoods reach ~2h, so the surface is well resolved. (Measured while
/// writing this test, for information: agreement 100% up to 25%, 99.7% at 50%, 96% at 100%
/// of the spacing, where the PCA normals themselves err by 30 degrees in the median.) The
/// signed-volume rule must pick the outward side of the one component; the torus is not
/// star-shaped about its centre (`(p - c) . n = c cos v + a < 0` on the inner third), which
/// the volume rule does not mind.
#[test]
fn noisy_torus_orientation() {
    for (noise, seed) in [(0.01, 2u64), (0.1, 3), (0.25, 4)] {
        let mut s = torus(20_000, 1.0, 0.35, seed);
        add_noise(&mut s.points, noise * s.spacing, seed + 100);
        let cloud = PointCloud::new(s.points.clone(), None).unwrap();
        let prepared = prepare_cloud(&cloud, &pca()).unwrap();
        let share = agreement(&prepared.geometry.normals, &s.normals);
        assert!(share >= 0.999, "noise {noise}: agreement {share}");
        assert_eq!(prepared.report.degenerate, 0);
    }
}

/// The outward rule on a torus and a cylinder in any position: the same sampling, shifted
/// far from the origin and rotated, still points outward.
#[test]
fn outward_rule_is_not_fooled_by_position() {
    let q = UnitQuaternion::from_euler_angles(0.3, -1.1, 2.0);
    let t = Vec3::new(40.0, -25.0, 10.0);
    let s = torus(8000, 1.0, 0.3, 4);
    let pts: Vec<Point3> = s.points.iter().map(|p| q * p + t).collect();
    let truth: Vec<Vec3> = s.normals.iter().map(|n| q * n).collect();
    let n = computed_normals(pts, &pca());
    assert!(agreement(&n, &truth) >= 0.999);

    // An open cylinder has no volume, but its lateral flux sum a (p - c) . n = 2 pi r^2 h > 0
    // still selects the outward side.
    let s = cylinder(6000, 1.0, 2.0, 5);
    let n = computed_normals(s.points.clone(), &pca());
    assert!(agreement(&n, &s.normals) >= 0.999);
}

/// A viewpoint flips each component to face it: inside an open cylinder (on its axis) the
/// normals point inward; above and below a noisy height field they point up and down.
#[test]
fn viewpoint_rule() {
    let s = cylinder(6000, 1.0, 2.0, 6);
    let opts = pca()
        .with_viewpoint(Some(Point3::new(0.0, 0.0, 0.1)))
        .unwrap();
    let n = computed_normals(s.points.clone(), &opts);
    let inward: Vec<Vec3> = s.normals.iter().map(|n| -n).collect();
    assert!(agreement(&n, &inward) >= 0.999);

    let mut s = height_field(5000, 7);
    add_noise(&mut s.points, 0.05 * s.spacing, 8);
    for (eye, sign) in [
        (Point3::new(0.3, -0.2, 5.0), 1.0),
        (Point3::new(0.0, 0.5, -3.0), -1.0),
    ] {
        let opts = pca().with_viewpoint(Some(eye)).unwrap();
        let n = computed_normals(s.points.clone(), &opts);
        let truth: Vec<Vec3> = s.normals.iter().map(|n| n * sign).collect();
        let share = agreement(&n, &truth);
        assert!(share >= 0.999, "eye {eye:?}: {share}");
    }
}

/// Given normals are used as they are (normalised) unless `recompute` is set; zero and
/// non-finite ones become zero and are counted.
#[test]
fn given_normals_and_recompute() {
    let s = sphere(500, 2.0, 9);
    let mut given: Vec<Vec3> = s.normals.iter().map(|n| -n * 3.0).collect(); // inward, long
    given[7] = Vec3::zeros();
    given[8] = Vec3::new(f64::NAN, 0.0, 1.0);
    let cloud = PointCloud::new(s.points.clone(), Some(given)).unwrap();
    let p = prepare_cloud(&cloud, &pca()).unwrap();
    assert_eq!(p.report.source, NormalSource::Given);
    assert_eq!(p.report.degenerate, 2);
    assert!(p.knn.is_none());
    for (i, (n, t)) in p.geometry.normals.iter().zip(&s.normals).enumerate() {
        if i == 7 || i == 8 {
            assert_eq!(*n, Vec3::zeros());
        } else {
            assert!((n + t).norm() < 1e-15, "given normal changed at {i}");
        }
    }
    let p = prepare_cloud(&cloud, &pca().with_recompute(true)).unwrap();
    assert_eq!(p.report.source, NormalSource::Computed);
    assert!(agreement(&p.geometry.normals, &s.normals) == 1.0);

    // A count mismatch (the fields are public) is a typed error.
    let bad = PointCloud {
        positions: s.points.clone(),
        normals: Some(vec![Vec3::z(); 3]),
    };
    assert!(prepare_cloud(&bad, &pca()).is_err());
}

/// Bad input: typed errors, never a panic; degenerate neighbourhoods get zero normals and are
/// counted.
#[test]
fn errors_and_degenerate_neighbourhoods() {
    let empty = PointCloud::default();
    assert!(prepare_cloud(&empty, &pca()).is_err());
    assert!(pca().with_k(2).is_err());
    assert!(pca()
        .with_viewpoint(Some(Point3::new(f64::NAN, 0.0, 0.0)))
        .is_err());
    let few = PointCloud::new(sphere(10, 1.0, 10).points, None).unwrap();
    assert!(prepare_cloud(&few, &pca()).is_err()); // k = 12 > 10
    let nan = PointCloud::new(vec![Point3::new(0.0, f64::NAN, 0.0); 20], None).unwrap();
    assert!(prepare_cloud(&nan, &pca()).is_err());

    // All on a line: every neighbourhood is collinear.
    let line: Vec<Point3> = (0..50)
        .map(|i| Point3::new(i as f64 * 0.1, 2.0 * i as f64, -1.0))
        .collect();
    let cloud = PointCloud::new(line, None).unwrap();
    let p = prepare_cloud(&cloud, &pca()).unwrap();
    assert_eq!(p.report.degenerate, 50);
    assert_eq!(p.report.components, 0);
    assert!(p.geometry.normals.iter().all(|n| *n == Vec3::zeros()));

    // 1000 copies of the centre inside a sphere of 3000 points: the copies' neighbourhoods
    // are all copies (degenerate, zero normals, counted); the sphere's are untouched (its
    // nearest copies are at distance 1, far beyond its neighbours at ~0.1).
    let s = sphere(3000, 1.0, 11);
    let mut pts = s.points.clone();
    pts.extend(std::iter::repeat_n(Point3::origin(), 1000));
    let cloud = PointCloud::new(pts, None).unwrap();
    let p = prepare_cloud(&cloud, &pca()).unwrap();
    assert_eq!(p.report.degenerate, 1000);
    assert_eq!(p.report.components, 1);
    assert!(agreement(&p.geometry.normals[..3000], &s.normals) == 1.0);
    assert!(p.geometry.normals[3000..]
        .iter()
        .all(|n| *n == Vec3::zeros()));
}

/// Results do not depend on the number of threads (bitwise).
#[test]
fn thread_count_independent() {
    let mut s = torus(5000, 1.0, 0.3, 12);
    add_noise(&mut s.points, 0.1 * s.spacing, 13);
    let a = computed_normals(s.points.clone(), &pca());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = pool.install(|| computed_normals(s.points.clone(), &pca()));
    assert_eq!(a, b);
}

fn similarity() -> impl Strategy<Value = (UnitQuaternion<f64>, Vec3, f64)> {
    (
        prop::array::uniform4(-1.0f64..1.0),
        prop::array::uniform3(-10.0f64..10.0),
        -2.0f64..2.0,
    )
        .prop_filter("non-degenerate quaternion", |(q, _, _)| {
            q.iter().map(|x| x * x).sum::<f64>() > 1e-2
        })
        .prop_map(|(q, t, e)| {
            (
                UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
                Vec3::new(t[0], t[1], t[2]),
                10f64.powf(e),
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Under `p -> s R p + t` (s > 0) the normals become `R n`, orientation included.
    ///
    /// Tolerance: the transformed coordinates carry rounding errors of about
    /// `eps (s R_max + |t|) <= 2.2e-16 * (100 * 1.4 + 17) ~ 4e-14` absolute, against point
    /// spacings of `s h >= 0.01 * 0.04`, i.e. relative perturbations below 1e-10 of each
    /// neighbourhood; the PCA normal moves by that times the conditioning
    /// `l2 / (l1 - l0) ~ 10` of a planar neighbourhood, under 1e-9; with exact arithmetic the
    /// neighbour sets are the same (no ties in a random sampling). We allow 1e-7.
    #[test]
    fn normals_invariant_under_similarity((q, t, s) in similarity(), seed in 0u64..1000) {
        let sample = torus(1500, 1.0, 0.4, seed);
        let opts = pca();
        let base = computed_normals(sample.points.clone(), &opts);
        let moved: Vec<Point3> = sample.points.iter().map(|p| Point3::from((q * p.coords) * s) + t).collect();
        let after = computed_normals(moved, &opts);
        for (i, (a, b)) in base.iter().zip(&after).enumerate() {
            prop_assert!((q * a - b).norm() <= 1e-7, "point {}: {:?} vs {:?}", i, q * a, b);
        }
    }

    /// Reordering the points reorders the normals (same values; tolerance as above for the
    /// summation order within neighbourhoods, which the sort by distance keeps, so in fact
    /// bitwise; 1e-12 leaves room for an eigen-solver that is not).
    #[test]
    fn normals_invariant_under_permutation(seed in 0u64..1000) {
        let sample = torus(1500, 1.0, 0.4, seed);
        let mut rng = StdRng::seed_from_u64(seed);
        let mut perm: Vec<usize> = (0..sample.points.len()).collect();
        for i in (1..perm.len()).rev() {
            let j = rng.random_range(0..=i);
            perm.swap(i, j);
        }
        let opts = pca();
        let base = computed_normals(sample.points.clone(), &opts);
        let shuffled: Vec<Point3> = perm.iter().map(|&i| sample.points[i]).collect();
        let after = computed_normals(shuffled, &opts);
        for (new, &old) in perm.iter().enumerate() {
            prop_assert!((base[old] - after[new]).norm() <= 1e-12);
        }
    }
}
