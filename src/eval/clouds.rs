//! The cloud suite of the accuracy bench (issue 24): scan-like clouds of five analytic
//! surfaces ([`crate::synthetic::scan`]: random sampling, half the points in a region ten
//! times denser, isotropic Gaussian noise in units of the dense region's spacing), no normals
//! given; RMS of `H` of the curvest pipeline (computed normals, then the robust fit) against a
//! plain degree-2 jet fit at `k = 20, 50, 150` nearest points given the true orientation
//! ([`jet_fit_mean_curvature`], the method of CGAL's jet fitting: Cazals and Pouget,
//! "Estimating differential quantities using polynomial fitting of osculating jets", CAGD
//! 22(2), 2005).
//!
//! **Evaluated points.** Surface points farther than `sqrt(150 / pi) h_sparse` (the radius of
//! the largest jet's neighbourhood in the sparse region) from the boundary of an open patch,
//! so that no method is measured on a one-sided neighbourhood.
//!
//! **Orientation.** The baseline is given the true normal's side. The pipeline orients its own
//! normals; where more than half of the evaluated points have a normal on the wrong side (an
//! open patch's arbitrary outward choice) the sign of its `H` is flipped for the comparison,
//! and the share of points on the wrong side after that is reported (`wrong_side`).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, SMatrix, SVector, SymmetricEigen};
use plotters::prelude::{IntoDrawingArea, SVGBackend};
use rayon::prelude::*;

use super::plot::{draw_figure, register_font, Figure, Panel, Series};
use crate::cloud::{prepare_cloud, CloudNormalOptions, KdTree, NormalMethod};
use crate::curvature::{CurvatureEstimator, MEstimation};
use crate::error::{Error, Result};
use crate::geometry::{Frame, Point3, PointCloud, Vec3};
use crate::synthetic::{scan_cloud, ScanCloud, ScanOptions, SurfaceKind};

/// The neighbourhood sizes of the baseline jet.
pub const BASELINE_KS: [usize; 3] = [20, 50, 150];

/// The surfaces of the suite.
pub const CLOUD_SURFACES: [SurfaceKind; 5] = [
    SurfaceKind::Sphere,
    SurfaceKind::Torus,
    SurfaceKind::MonkeySaddle,
    SurfaceKind::Helicoid,
    SurfaceKind::Cylinder,
];

/// The noise levels of the suite, in units of the dense region's spacing.
pub const CLOUD_NOISE: [f64; 6] = [0.0, 0.25, 0.5, 1.0, 2.0, 3.0];

/// A method of the cloud suite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CloudMethod {
    /// The pipeline: normals by `normals`, then the default M-estimation.
    Pipeline(NormalMethod),
    /// The baseline jet at `k` nearest points with the true orientation.
    Jet(usize),
}

impl CloudMethod {
    /// The name in the tables: `curvest-pca`, `curvest-jet`, `jet-20`.
    pub fn name(&self) -> String {
        match self {
            CloudMethod::Pipeline(m) => format!("curvest-{}", m.name()),
            CloudMethod::Jet(k) => format!("jet-{k}"),
        }
    }
}

/// What the suite runs.
#[derive(Clone, Debug, PartialEq)]
pub struct CloudSuiteConfig {
    /// Surfaces.
    pub surfaces: Vec<SurfaceKind>,
    /// Noise levels (units of `h_dense`).
    pub noise: Vec<f64>,
    /// Surface points per cloud.
    pub points: usize,
    /// Seeds per condition.
    pub seeds: usize,
    /// Methods.
    pub methods: Vec<CloudMethod>,
}

impl Default for CloudSuiteConfig {
    fn default() -> Self {
        let mut methods = vec![
            CloudMethod::Pipeline(NormalMethod::Pca),
            CloudMethod::Pipeline(NormalMethod::Jet),
        ];
        methods.extend(BASELINE_KS.iter().map(|&k| CloudMethod::Jet(k)));
        Self {
            surfaces: CLOUD_SURFACES.to_vec(),
            noise: CLOUD_NOISE.to_vec(),
            points: 20_000,
            seeds: 2,
            methods,
        }
    }
}

/// One (surface, noise, seed, method) result.
#[derive(Clone, Debug, PartialEq)]
pub struct CloudRecord {
    /// Surface name.
    pub surface: String,
    /// Noise in units of `h_dense`.
    pub noise: f64,
    /// Seed.
    pub seed: u64,
    /// Method name ([`CloudMethod::name`]).
    pub method: String,
    /// RMS of `H - H_true` over the evaluated points with an estimate.
    pub rms_h: f64,
    /// Evaluated points.
    pub evaluated: usize,
    /// Evaluated points without an estimate.
    pub missing: usize,
    /// Share of evaluated points whose normal is on the wrong side (see the module docs).
    pub wrong_side: f64,
    /// Wall time of the method on this cloud, seconds.
    pub seconds: f64,
}

/// Mean curvature of a least-squares degree-2 jet on the `k` nearest points of each of the
/// first `cloud.surface_points` points (the point itself included), in the frame of the
/// neighbourhood's PCA normal turned to the side of the true normal; `None` where the fit is
/// singular.
///
/// The jet `z = a0 + a1 x + a2 y + a3 x^2 + a4 x y + a5 y^2` is a graph over the frame's
/// tangent plane, centred at the point. With `f_x = a1`, `f_y = a2`, `f_xx = 2 a3`,
/// `f_xy = a4`, `f_yy = 2 a5`, `w = sqrt(1 + f_x^2 + f_y^2)` and the normal
/// `(-f_x, -f_y, 1) / w` (the side of `+z`), the mean curvature at the origin in the sign
/// convention of DESIGN.md §1 (positive where the surface bends away from the normal) is
/// `H = -((1 + f_y^2) f_xx - 2 f_x f_y f_xy + (1 + f_x^2) f_yy) / (2 w^3)` (do Carmo,
/// "Differential Geometry of Curves and Surfaces", §3.3, the mean curvature of a graph, with
/// the opposite sign for the normal that points away from the bending).
///
/// # Errors
/// [`Error::InvalidParameter`] if `k < 6` or `k` exceeds the number of points.
pub fn jet_fit_mean_curvature(
    cloud: &ScanCloud,
    tree: &KdTree,
    k: usize,
) -> Result<Vec<Option<f64>>> {
    if k < 6 || k > cloud.points.len() {
        return Err(Error::InvalidParameter {
            name: "k",
            reason: format!("between 6 and {}, got {k}", cloud.points.len()),
        });
    }
    Ok((0..cloud.surface_points)
        .into_par_iter()
        .map_init(Vec::new, |hits, i| {
            let p = cloud.points[i];
            tree.k_nearest_into(&p, k, hits);
            jet_h(&cloud.points, p, hits, cloud.normals[i])
        })
        .collect())
}

fn jet_h(points: &[Point3], p: Point3, hits: &[(u32, f64)], side: Vec3) -> Option<f64> {
    let inv = 1.0 / hits.len() as f64;
    let mean = hits
        .iter()
        .fold(Vec3::zeros(), |s, &(j, _)| s + (points[j as usize] - p))
        * inv;
    let mut c = Matrix3::zeros();
    for &(j, _) in hits {
        let d = points[j as usize] - p - mean;
        c += d * d.transpose();
    }
    let eig = SymmetricEigen::new(c);
    let imin = eig.eigenvalues.imin();
    let mut n: Vec3 = eig.eigenvectors.column(imin).into_owned();
    if n.dot(&side) < 0.0 {
        n = -n;
    }
    let frame = Frame::from_normal(n);
    let unit = hits.last().map(|h| h.1).filter(|&d| d > 0.0)?;
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    let mut rhs = SVector::<f64, 6>::zeros();
    for &(j, _) in hits {
        let l = frame.local(&(points[j as usize] - p)) / unit;
        let a = SVector::<f64, 6>::from([1.0, l.x, l.y, l.x * l.x, l.x * l.y, l.y * l.y]);
        m += a * a.transpose();
        rhs += a * l.z;
    }
    let x = m.cholesky()?.solve(&rhs);
    let (fx, fy) = (x[1], x[2]);
    // Second derivatives in the scaled coordinates: divide by `unit` to return to lengths.
    let (fxx, fxy, fyy) = (2.0 * x[3] / unit, x[4] / unit, 2.0 * x[5] / unit);
    let w2 = 1.0 + fx * fx + fy * fy;
    let h = -((1.0 + fy * fy) * fxx - 2.0 * fx * fy * fxy + (1.0 + fx * fx) * fyy)
        / (2.0 * w2 * w2.sqrt());
    h.is_finite().then_some(h)
}

/// The evaluated points of a cloud (see the module docs).
pub fn evaluated_points(cloud: &ScanCloud, kind: SurfaceKind) -> Vec<bool> {
    let margin = (BASELINE_KS[2] as f64 / std::f64::consts::PI).sqrt() * cloud.h_sparse;
    cloud
        .near_boundary(kind.surface().as_ref(), margin)
        .into_iter()
        .map(|b| !b)
        .collect()
}

/// RMS of `H - H_true` over `eval` points: `(rms, evaluated, missing)`.
fn rms_h(cloud: &ScanCloud, eval: &[bool], h: &[Option<f64>]) -> (f64, usize, usize) {
    let (mut s, mut n, mut evaluated, mut missing) = (0.0, 0usize, 0usize, 0usize);
    for i in 0..cloud.surface_points {
        if !eval[i] {
            continue;
        }
        evaluated += 1;
        match h[i] {
            Some(v) => {
                s += (v - cloud.truth[i].mean()).powi(2);
                n += 1;
            }
            None => missing += 1,
        }
    }
    ((s / n.max(1) as f64).sqrt(), evaluated, missing)
}

/// Runs the pipeline on `cloud`: `H` per surface point and the computed normals.
fn pipeline(cloud: &ScanCloud, method: CloudMethod) -> Result<(Vec<Option<f64>>, Vec<Vec3>)> {
    let pc = PointCloud::new(cloud.points.clone(), None)?;
    let normals = match method {
        CloudMethod::Pipeline(m) => m,
        _ => NormalMethod::Jet,
    };
    let prepared = prepare_cloud(&pc, &CloudNormalOptions::default().with_method(normals))?;
    let field =
        MEstimation::default().estimate_cloud_with_tree(&prepared.geometry, &prepared.tree)?;
    let h = field.values[..cloud.surface_points]
        .iter()
        .map(|v| v.map(|p| p.mean()))
        .collect();
    Ok((h, prepared.geometry.normals))
}

/// Evaluates one method on one cloud.
///
/// # Errors
/// Any error of the method (invalid parameters for a cloud too small for it).
pub fn evaluate_cloud(
    cloud: &ScanCloud,
    kind: SurfaceKind,
    method: CloudMethod,
) -> Result<(f64, usize, usize, f64)> {
    let eval = evaluated_points(cloud, kind);
    let (mut h, wrong) = match method {
        CloudMethod::Jet(k) => {
            let tree = KdTree::new(&cloud.points)?;
            (jet_fit_mean_curvature(cloud, &tree, k)?, 0.0)
        }
        _ => {
            let (h, normals) = pipeline(cloud, method)?;
            let (mut wrong, mut total) = (0usize, 0usize);
            for i in (0..cloud.surface_points).filter(|&i| eval[i]) {
                total += 1;
                wrong += usize::from(normals[i].dot(&cloud.normals[i]) < 0.0);
            }
            (h, wrong as f64 / total.max(1) as f64)
        }
    };
    let mut wrong = wrong;
    if wrong > 0.5 {
        for v in h.iter_mut().flatten() {
            *v = -*v;
        }
        wrong = 1.0 - wrong;
    }
    let (rms, evaluated, missing) = rms_h(cloud, &eval, &h);
    Ok((rms, evaluated, missing, wrong))
}

/// Runs the suite, calling `progress` after each cloud.
///
/// # Errors
/// The first error of a cloud's generation or of a method.
pub fn run_cloud_suite(
    config: &CloudSuiteConfig,
    mut progress: impl FnMut(&str),
) -> Result<Vec<CloudRecord>> {
    let mut out = Vec::new();
    for &kind in &config.surfaces {
        let surface = kind.surface();
        for &noise in &config.noise {
            for seed in 1..=config.seeds as u64 {
                let cloud = scan_cloud(
                    surface.as_ref(),
                    &ScanOptions {
                        points: config.points,
                        noise,
                        outliers: 0.0,
                        seed,
                    },
                )?;
                for &method in &config.methods {
                    let t = std::time::Instant::now();
                    let (rms_h, evaluated, missing, wrong_side) =
                        evaluate_cloud(&cloud, kind, method)?;
                    out.push(CloudRecord {
                        surface: kind.name().into(),
                        noise,
                        seed,
                        method: method.name(),
                        rms_h,
                        evaluated,
                        missing,
                        wrong_side,
                        seconds: t.elapsed().as_secs_f64(),
                    });
                }
                progress(&format!("{} noise {noise} seed {seed}", kind.name()));
            }
        }
    }
    Ok(out)
}

/// Mean over seeds of `rms_h` per (surface, noise, method), in first-appearance order.
pub fn seed_means(records: &[CloudRecord]) -> Vec<(String, f64, String, f64)> {
    let mut keys: Vec<(String, f64, String)> = Vec::new();
    for r in records {
        let k = (r.surface.clone(), r.noise, r.method.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.into_iter()
        .map(|(s, n, m)| {
            let v: Vec<f64> = records
                .iter()
                .filter(|r| r.surface == s && r.noise == n && r.method == m)
                .map(|r| r.rms_h)
                .collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            (s, n, m, mean)
        })
        .collect()
}

/// Writes `records.csv`, `summary.md` (per surface and noise: each method's seed-mean RMS H,
/// the best baseline jet, and the pipeline's ratio to it) and `rms-h.svg` into `dir`.
///
/// # Errors
/// I/O errors.
pub fn write_cloud_results(records: &[CloudRecord], dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let csv = dir.join("records.csv");
    let mut f = std::fs::File::create(&csv)?;
    writeln!(
        f,
        "surface,noise,seed,method,rms_h,evaluated,missing,wrong_side,seconds"
    )?;
    for r in records {
        writeln!(
            f,
            "{},{},{},{},{:.6e},{},{},{:.4},{:.3}",
            r.surface,
            r.noise,
            r.seed,
            r.method,
            r.rms_h,
            r.evaluated,
            r.missing,
            r.wrong_side,
            r.seconds
        )?;
    }
    let means = seed_means(records);
    let mut methods: Vec<String> = Vec::new();
    for (_, _, m, _) in &means {
        if !methods.contains(m) {
            methods.push(m.clone());
        }
    }
    let mut conds: Vec<(String, f64)> = Vec::new();
    for (s, n, _, _) in &means {
        if !conds.iter().any(|(a, b)| a == s && b == n) {
            conds.push((s.clone(), *n));
        }
    }
    let get = |s: &str, n: f64, m: &str| {
        means
            .iter()
            .find(|(a, b, c, _)| a == s && *b == n && c == m)
            .map(|x| x.3)
    };
    let md = dir.join("summary.md");
    let mut f = std::fs::File::create(&md)?;
    writeln!(
        f,
        "RMS of H (mean over seeds); `best jet` is the smallest of the jet-k columns; \
         `ratio` is each curvest column over it.\n"
    )?;
    write!(f, "| surface | noise / h_dense |")?;
    for m in &methods {
        write!(f, " {m} |")?;
    }
    writeln!(f, " best jet | ratios |")?;
    write!(f, "|---|---|")?;
    for _ in &methods {
        write!(f, "---|")?;
    }
    writeln!(f, "---|---|")?;
    for (s, n) in &conds {
        write!(f, "| {s} | {n} |")?;
        for m in &methods {
            match get(s, *n, m) {
                Some(v) => write!(f, " {v:.4} |")?,
                None => write!(f, " |")?,
            }
        }
        let best = methods
            .iter()
            .filter(|m| m.starts_with("jet-"))
            .filter_map(|m| get(s, *n, m))
            .fold(f64::INFINITY, f64::min);
        let ratios: Vec<String> = methods
            .iter()
            .filter(|m| m.starts_with("curvest-"))
            .filter_map(|m| get(s, *n, m).map(|v| format!("{}: {:.2}", m, v / best)))
            .collect();
        writeln!(f, " {best:.4} | {} |", ratios.join(", "))?;
    }
    let font = register_font();
    let panels = {
        let mut surfaces: Vec<String> = Vec::new();
        for (s, _) in &conds {
            if !surfaces.contains(s) {
                surfaces.push(s.clone());
            }
        }
        surfaces
            .iter()
            .map(|s| Panel {
                title: format!("{s}: RMS H"),
                series: methods
                    .iter()
                    .map(|m| Series {
                        name: m.clone(),
                        points: conds
                            .iter()
                            .filter(|(a, _)| a == s)
                            .filter_map(|(_, n)| get(s, *n, m).map(|v| (*n, v)))
                            .collect(),
                    })
                    .collect(),
            })
            .collect()
    };
    let fig = Figure {
        stem: "rms-h".into(),
        title: "Scan-like clouds: RMS H against noise".into(),
        x_label: "noise deviation / dense spacing".into(),
        log_x: false,
        panels,
    };
    let svg = dir.join("rms-h.svg");
    draw_figure(
        &SVGBackend::new(&svg, (1200, 1200)).into_drawing_area(),
        &fig,
        font.is_some(),
    )?;
    Ok(vec![csv, md, svg])
}
