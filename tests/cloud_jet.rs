//! Jet normals of point clouds (issue 24): exactness on a plane, the bias bound on a clean
//! sphere, outliers in the bounding box (flagged, and the surface's curvature unmoved), two
//! sheets two spacings apart (no mixing), and the command line's `--cloud-normals`.

use std::process::Command;

use curvest::cloud::{jet_normals, prepare_cloud, CloudNormalOptions, JetOptions, KdTree};
use curvest::curvature::{CurvatureEstimator, MEstimation};
use curvest::field::Status;
use curvest::geometry::{Point3, PointCloud};
use curvest::synthetic::{scan_cloud, GaussianStream, ScanOptions, Sphere};

/// `m x m` points on the unit square at height `z`, one uniform in each cell of side `1 / m`
/// (a jittered grid: spacing `1 / m`, the sampling of a scan at one resolution).
fn jittered_square(m: usize, z: f64, seed: u64) -> Vec<Point3> {
    let mut g = GaussianStream::new(seed);
    let h = 1.0 / m as f64;
    (0..m * m)
        .map(|c| {
            let (i, j) = ((c % m) as f64, (c / m) as f64);
            Point3::new((i + g.uniform()) * h, (j + g.uniform()) * h, z)
        })
        .collect()
}

/// `n` points uniform on the unit square at height `z`.
fn square(n: usize, z: f64, seed: u64) -> Vec<Point3> {
    let mut g = GaussianStream::new(seed);
    (0..n)
        .map(|_| Point3::new(g.uniform(), g.uniform(), z))
        .collect()
}

fn angle_deg(a: &curvest::geometry::Vec3, b: &curvest::geometry::Vec3) -> f64 {
    a.dot(b).abs().min(1.0).acos().to_degrees()
}

/// On a plane every jet is exact: the normal is the plane's up to rounding (coordinates of
/// order 1, sums of 100 terms: 1e-9 leaves six orders of magnitude), and no point is an
/// outlier.
#[test]
fn plane_normals_are_exact() {
    let pts = square(600, 0.25, 3);
    let tree = KdTree::new(&pts).unwrap();
    let jets = jet_normals(&pts, &tree, &JetOptions::default()).unwrap();
    for j in &jets {
        assert!(!j.outlier);
        assert!((j.normal.z.abs() - 1.0).abs() < 1e-9, "{j:?}");
    }
}

/// The least-squares degree-2 jet's normal at `points[i]` over its `k` nearest points, in
/// the plane's frame (`z` up): `(-a1, -a2, 1)` normalised, from the 6 x 6 normal equations.
fn least_squares_jet_normal(
    points: &[Point3],
    tree: &KdTree,
    i: usize,
    k: usize,
) -> curvest::geometry::Vec3 {
    let mut hits = Vec::new();
    tree.k_nearest_into(&points[i], k, &mut hits);
    let mut m = nalgebra::SMatrix::<f64, 6, 6>::zeros();
    let mut b = nalgebra::SVector::<f64, 6>::zeros();
    for &(j, _) in &hits {
        let d = points[j as usize] - points[i];
        let a = nalgebra::SVector::<f64, 6>::from([1.0, d.x, d.y, d.x * d.x, d.x * d.y, d.y * d.y]);
        m += a * a.transpose();
        b += a * d.z;
    }
    let x = m
        .cholesky()
        .expect("a jet over a grid's nearest points")
        .solve(&b);
    curvest::geometry::Vec3::new(-x[1], -x[2], 1.0).normalize()
}

/// The asymptotic efficiency, relative to least squares, of a Geman-McClure fit at scale
/// `c sigma` under Gaussian noise of deviation `sigma`: `e(c) = E[psi']^2 / E[psi^2]` with
/// `psi(t) = t / (1 + t^2)^2` and `t = x / c` (Huber 1981, §3.2), by the midpoint rule on
/// `[-12, 12]` (0.444 at `c = 1`, 0.738 at `c = 1.8`).
fn geman_mcclure_efficiency(c: f64) -> f64 {
    let n = 200_000;
    let dx = 24.0 / n as f64;
    let (mut dpsi, mut psi2) = (0.0, 0.0);
    for i in 0..n {
        let x = -12.0 + (i as f64 + 0.5) * dx;
        let phi = (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let t2 = (x / c).powi(2);
        dpsi += (1.0 - 3.0 * t2) / (1.0 + t2).powi(3) / c * phi * dx;
        psi2 += t2 / (1.0 + t2).powi(4) * phi * dx;
    }
    dpsi * dpsi / psi2
}

/// On a noisy plane the jet has no bias, so its normal's error is the noise's, and the robust
/// fit's variance is that of least squares over the same points divided by the loss's
/// efficiency at the IRLS scale ([`geman_mcclure_efficiency`]). The fit runs at 1.8 times the
/// start's scale `sigma0`, a MAD of about 19 residuals (relative spread 27%; its 10th
/// percentile is at 0.63 `sigma` here), so 90% of the points fit at `c >= 1.14`. The gradient
/// error is a 2-D Gaussian, whose angle's median scales with its deviation, so the squared
/// ratio of the median angles is the variance ratio: it must stay within `1 / e(1.1) = 2.03`
/// of the least-squares jet's at the largest size, which the rule reaches on a plane
/// (measured 1.75; at the start's scale alone, 3.5). The median leaves out the few points whose
/// smallest fits tilt and stop the rule early (docs/clouds.md, "Known weakness").
#[test]
fn noisy_plane_normals_keep_the_least_squares_efficiency() {
    let m = 70;
    let h = 1.0 / m as f64;
    let mut g = GaussianStream::new(11);
    let pts: Vec<Point3> = jittered_square(m, 0.0, 7)
        .into_iter()
        .map(|p| Point3::new(p.x, p.y, 0.5 * h * g.normal()))
        .collect();
    let tree = KdTree::new(&pts).unwrap();
    let options = JetOptions::default();
    let jets = jet_normals(&pts, &tree, &options).unwrap();
    let up = curvest::geometry::Vec3::z();
    let kmax = options.max_k();
    // Interior: the largest size's points reach about sqrt(kmax / pi) h.
    let margin = 1.5 * (kmax as f64 / std::f64::consts::PI).sqrt() * h;
    let (mut robust, mut ls) = (Vec::new(), Vec::new());
    for (i, (p, j)) in pts.iter().zip(&jets).enumerate() {
        if p.x.min(p.y).min(1.0 - p.x).min(1.0 - p.y) < margin {
            continue;
        }
        assert!(!j.outlier, "point {i} flagged on a Gaussian plane");
        robust.push(angle_deg(&j.normal, &up));
        ls.push(angle_deg(
            &least_squares_jet_normal(&pts, &tree, i, kmax),
            &up,
        ));
    }
    assert!(robust.len() > 1500, "{} interior points", robust.len());
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let ratio = (median(&mut robust) / median(&mut ls)).powi(2);
    let bound = 1.0 / geman_mcclure_efficiency(1.1);
    assert!((bound - 2.03).abs() < 0.01, "e(1.1) = {}", 1.0 / bound);
    assert!(
        ratio <= bound,
        "squared median angle {ratio} times the least-squares jet's, bound {bound}"
    );
}

/// On the clean unit sphere the degree-2 jet's only error is the unmodelled quartic term
/// `rho^4 / (8 R^3)` of `z = R - sqrt(R^2 - rho^2)`, which a lopsided neighbourhood of radius
/// `r` can turn into a tilt of at most about `r^3 / (8 R^3)` radians. The largest
/// neighbourhood (`kmax` = 290 points) in the sparse region of a 2,000-point scan has
/// `r = sqrt(kmax / pi) h_sparse`; every normal must be within that bound.
#[test]
fn clean_sphere_normals_within_the_quartic_bias() {
    let c = scan_cloud(
        &Sphere::default(),
        &ScanOptions {
            points: 2000,
            ..Default::default()
        },
    )
    .unwrap();
    let tree = KdTree::new(&c.points).unwrap();
    let jets = jet_normals(&c.points, &tree, &JetOptions::default()).unwrap();
    let kmax = JetOptions::default().max_k() as f64;
    let r = (kmax / std::f64::consts::PI).sqrt() * c.h_sparse;
    let bound = (r.powi(3) / 8.0).to_degrees();
    let worst = jets
        .iter()
        .zip(&c.normals)
        .map(|(j, n)| angle_deg(&j.normal, n))
        .fold(0.0, f64::max);
    assert!(jets.iter().all(|j| !j.outlier));
    assert!(worst < bound, "worst {worst} degrees, bound {bound}");
}

/// A sphere of radius 10 sampled on 21 circles of latitude (polar angles `i pi / 22`) of 44
/// points each, and its two poles: 926 points, the sampling of CGAL's `sphere926.pwn`. The
/// nearest points of a point near a pole are mostly of its own circle, which lies exactly in
/// a plane that is not the tangent plane (8.2 degrees from it on the first circle) and leaves
/// the jet undetermined; the 19 nearest of a pole are all on the first circle. Every point
/// must get a normal, and no outlier flag, within the quartic bias bound of
/// `clean_sphere_normals_within_the_quartic_bias`, `r^3 / (8 R^3)` radians, with `r` the
/// distance to its own farthest point of the ladder's largest size.
#[test]
fn sphere_sampled_in_rings_gets_its_normals() {
    let r_sphere = 10.0;
    let mut pts = vec![
        Point3::new(0.0, 0.0, r_sphere),
        Point3::new(0.0, 0.0, -r_sphere),
    ];
    for i in 1..22 {
        let theta = i as f64 * std::f64::consts::PI / 22.0;
        for j in 0..44 {
            let phi = j as f64 * std::f64::consts::TAU / 44.0;
            pts.push(Point3::new(
                r_sphere * theta.sin() * phi.cos(),
                r_sphere * theta.sin() * phi.sin(),
                r_sphere * theta.cos(),
            ));
        }
    }
    assert_eq!(pts.len(), 926);
    let tree = KdTree::new(&pts).unwrap();
    let jets = jet_normals(&pts, &tree, &JetOptions::default()).unwrap();
    let mut hits = Vec::new();
    for (i, (p, j)) in pts.iter().zip(&jets).enumerate() {
        tree.k_nearest_into(p, JetOptions::default().max_k(), &mut hits);
        let r = hits.iter().map(|h| h.1).fold(0.0, f64::max);
        let bound = (r.powi(3) / (8.0 * r_sphere.powi(3))).to_degrees();
        let err = angle_deg(&j.normal, &(p.coords / r_sphere));
        assert!(
            !j.outlier && err < bound,
            "point {i} at z = {}: {j:?}, {err} degrees, bound {bound}",
            p.z
        );
    }
}

/// Mean-curvature errors of the pipeline (jet normals, default estimator) on the surface
/// points of a scan.
fn pipeline_h_errors(c: &curvest::synthetic::ScanCloud) -> (Vec<Option<f64>>, Vec<Status>) {
    let pc = PointCloud::new(c.points.clone(), None).unwrap();
    let prepared = prepare_cloud(&pc, &CloudNormalOptions::default()).unwrap();
    let mut field = MEstimation::default()
        .estimate_cloud_with_tree(&prepared.geometry, &prepared.tree)
        .unwrap();
    field.mark(&prepared.outliers, Status::Outlier);
    let errs = (0..c.points.len())
        .map(|i| {
            field.values[i]
                .filter(|_| i < c.surface_points)
                .map(|p| p.mean() - c.truth[i].mean())
        })
        .collect();
    (errs, field.status)
}

fn rms(v: &[Option<f64>]) -> f64 {
    let e: Vec<f64> = v.iter().flatten().copied().collect();
    (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
}

/// 5% of the points scattered in the bounding box of a 2,000-point sphere scan with noise 0.5
/// h_dense. A scattered point farther than `0.1` (about 10 dense spacings, 100 noise
/// deviations) from the sphere is no surface point by any reading and must get the status
/// `outlier`; at most 1% of the surface points may (the threshold's Gaussian tail is
/// `5.7e-7`; the rest is the MAD's sampling error on 20-100 points). The surface's RMS error
/// of `H` may grow by at most its own clean value (the outliers have no normal and take no
/// part in the fits; what is left is their effect on the neighbourhood sizes).
#[test]
fn outliers_are_flagged_and_leave_the_surface_alone() {
    let opts = ScanOptions {
        points: 2000,
        noise: 0.5,
        ..Default::default()
    };
    let clean = scan_cloud(&Sphere::default(), &opts).unwrap();
    let dirty = scan_cloud(
        &Sphere::default(),
        &ScanOptions {
            outliers: 0.05,
            ..opts
        },
    )
    .unwrap();
    assert_eq!(dirty.points.len(), 2100);
    let (e_clean, _) = pipeline_h_errors(&clean);
    let (e_dirty, status) = pipeline_h_errors(&dirty);
    let strays = dirty.points.iter().zip(&status).skip(dirty.surface_points);
    for (i, (p, s)) in strays.enumerate() {
        let d = (p.coords.norm() - 1.0).abs();
        if d > 0.1 {
            assert_eq!(*s, Status::Outlier, "stray point {i} at distance {d}");
        }
    }
    let flagged = status[..dirty.surface_points]
        .iter()
        .filter(|s| **s == Status::Outlier)
        .count();
    assert!(flagged <= 20, "{flagged} surface points flagged");
    let (a, b) = (rms(&e_clean[..2000]), rms(&e_dirty[..2000]));
    assert!(b <= 2.0 * a, "RMS H clean {a}, with outliers {b}");
}

/// Two parallel unit squares `2 h` apart, each a jittered grid of spacing `h = 1 / 30` (with
/// uniform sampling, spacing is not defined: its gaps leave points whose 12 nearest are
/// mostly of the other sheet, and no neighbourhood rule can tell their sheet): every jet
/// normal stays the sheets' own (exact planes: within rounding, 1e-9), no point is an
/// outlier, each sheet's normals agree in sign, and the curvature is 0 on both (exact
/// normals and planar positions make every normal-variation sample exact; 1e-6 leaves room
/// for the robust fit's tolerance).
#[test]
fn two_sheets_do_not_mix() {
    let (m, n) = (30, 900);
    let h = 1.0 / m as f64;
    let mut pts = jittered_square(m, 0.0, 5);
    pts.extend(jittered_square(m, 2.0 * h, 6));
    let pc = PointCloud::new(pts.clone(), None).unwrap();
    let prepared = prepare_cloud(&pc, &CloudNormalOptions::default()).unwrap();
    let normals = &prepared.geometry.normals;
    assert!(prepared.outliers.iter().all(|o| !o));
    for (i, nrm) in normals.iter().enumerate() {
        assert!((nrm.z.abs() - 1.0).abs() < 1e-9, "point {i}: {nrm:?}");
    }
    for sheet in [0..n, n..2 * n] {
        let up = normals[sheet.clone()].iter().filter(|v| v.z > 0.0).count();
        assert!(up == 0 || up == n, "a sheet with {up} of {n} normals up");
    }
    let field = MEstimation::default()
        .estimate_cloud_with_tree(&prepared.geometry, &prepared.tree)
        .unwrap();
    for (i, v) in field.values.iter().enumerate() {
        let p = v.expect("every point estimated");
        assert!(p.k1.abs() < 1e-6 && p.k2.abs() < 1e-6, "point {i}: {p:?}");
    }
}

/// `--cloud-normals jet` leaves stray points without an estimate (empty fields) and counts
/// them as `outlier` in the warning; an unknown method exits 2.
#[test]
fn cli_cloud_normals_and_outlier_status() {
    let dir = std::env::temp_dir().join(format!("curvest-cloud-jet-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let c = scan_cloud(
        &Sphere::default(),
        &ScanOptions {
            points: 1500,
            ..Default::default()
        },
    )
    .unwrap();
    let mut text: String = c
        .points
        .iter()
        .map(|p| format!("{} {} {}\n", p.x, p.y, p.z))
        .collect();
    // Three stray points far outside the sphere.
    text.push_str("3 0 0\n0 -3 0\n0 0 2.5\n");
    let input = dir.join("sphere.xyz");
    std::fs::write(&input, text).unwrap();
    let out = dir.join("sphere.csv");
    let run = |method: &str| {
        Command::new(env!("CARGO_BIN_EXE_curvest"))
            .args([
                "estimate",
                input.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
            ])
            .args(["--cloud-normals", method])
            .output()
            .unwrap()
    };
    let o = run("jet");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("3 outlier"), "{err}");
    let csv = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 1503);
    assert!(rows[1500..].iter().all(|r| r[0].is_empty()));
    assert!(rows[..1500].iter().all(|r| !r[0].is_empty()));
    let o = run("bogus");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bogus"));
}
