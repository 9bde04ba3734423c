//! Experiment: the curvature fit of thesis eq. 4.5 with the curvature's first
//! derivative as unknowns, against the plain fit, by weighted least squares (no IRLS) at the
//! support factors 1.5, 2.25, 3.0, 3.375 and 4.5, on the cells of `adaptive_compare`'s
//! `AD_MID` set (`cargo run --release --example joint_fit [NOISE ...]`; default noise 0).
//!
//! **Why.** Thesis eq. 4.5 models every pair's normal difference as `S e` with one shape
//! operator `S` over the whole support. With the tangential normal field
//! `n_t(x) = S x + C(x, x) / 2 + O(|x|^3)` (`C` the symmetric derivative tensor of thesis §4.4)
//! the difference over a pair `(p_i, p_j)` is exactly `S e + C(m, e) + O(r^3)`, `e = p_j - p_i`,
//! `m = (p_i + p_j) / 2`: the plain fit's estimate of `S` is biased by `C` applied to the
//! weighted mean midpoint, which is not zero wherever the support is not symmetric (irregular
//! tessellations, the parametric spacing of a torus, supports that reach a boundary). The
//! joint model adds the four entries of `C` as unknowns (rows `(e_u, e_v, m_u e_u,
//! m_v e_u + m_u e_v, m_v e_v, 0)` and `(0, e_u, e_v, 0, m_u e_u, m_v e_u + m_u e_v, m_v e_v)`
//! on `(a, b, d, C_uuu, C_uuv, C_uvv, C_vvv)`) and drops the thesis's two normal-component
//! columns: `e_n = e^T S m + O(r^3)` is itself of the form `C(m, e)`, and with both sets the
//! normal equations are near singular (`JOINT9=1` keeps them: 9 unknowns, the clean polar
//! cylinder 5-35x worse than the plain fit).
//!
//! Output: one CSV row per cell, the RMS of `H - H_true` of the plain and the joint fit at each
//! factor, then three Richardson extrapolations of the plain fits to `r = 0` (bias taken as
//! `r^2`; pairs of factors 2.25/3.375, 3/4.5, 1.5/3). With `ROBUST=1` both fits are IRLS fits
//! with the estimator's defaults, each from its own least-squares solution (the Richardson
//! columns then extrapolate the robust plain fits); `docs/results/adaptive/joint-robust.csv`
//! is that run at noise 0, 0.01, 0.02, 0.05, 0.1, 0.2, read with `joint.py` there.
//!
//! `worst SURFACE TESS FACES`: the ten vertices of largest `|dH|` of the adaptive support with
//! the plain and with the library's joint model ([`curvest::fit::FitModel`]) on that
//! noise-free cell, with their diagnostics (how the variance-inflation fallback was found).

use curvest::curvature::MEstimation;
use curvest::eval::{self, BenchConfig, SuiteKind};
use curvest::field::ShapeOperator;
use curvest::fit::joint::JointBatch;
use curvest::fit::model::CurvatureModel;
use curvest::fit::{DenseSampler, SampleBuffer, Sampler, SoftenedInverseSquaredDistance};
use curvest::geometry::{MeshGeometry, NormalWeighting};
use curvest::neighborhood::{MeshSupport, Neighborhood, Pruning, SupportOptions, SupportRegion};
use curvest::robust::{Irls, IrlsWorkspace};
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

const FACTORS: &[f64] = &[1.5, 2.25, 3.0, 3.375, 4.5];

/// The robust fits of the library's defaults (Geman-McClure, MAD, leverage cut, Anderson
/// acceleration), each started from its own model's least-squares solution.
fn robust_h(
    buf: &SampleBuffer,
    mid: &[[f64; 2]],
    x5: [f64; 5],
    x7: [f64; 7],
    frame: curvest::geometry::Frame,
) -> Option<(f64, f64)> {
    let d = MEstimation::default();
    let mut irls = Irls::new(d.loss, d.scale);
    irls.leverage = d.leverage;
    irls.acceleration = d.acceleration;
    irls.tol = d.tol;
    irls.max_iter = d.max_iter;
    let mut ws = IrlsWorkspace::new();
    let mut p = x5;
    irls.solve(&CurvatureModel(&buf.samples), &mut p, &mut ws)
        .ok()?;
    let mut j = x7;
    let mut joint = JointBatch::new();
    joint.load(&buf.samples, mid).ok()?;
    irls.solve(&joint, &mut j, &mut ws).ok()?;
    let h = |a: f64, b: f64, d: f64| ShapeOperator::new(frame, a, b, d).principal().mean();
    Some((h(p[0], p[1], p[3]), h(j[0], j[1], j[2])))
}

/// `H` of the plain (5 unknowns) and joint (9 unknowns) weighted least-squares fits at vertex
/// `v` with support factor `f`.
fn fits(sup: &MeshSupport<'_>, v: usize) -> Option<(f64, f64)> {
    let mut scratch = sup.scratch();
    let (mut nb, mut buf) = (Neighborhood::new(), SampleBuffer::new());
    sup.gather(v, &mut scratch, &mut nb);
    Pruning::default().apply(&mut nb);
    let frame = nb.centre_frame()?;
    DenseSampler.sample(
        &nb,
        &frame,
        &SoftenedInverseSquaredDistance::DEFAULT,
        &mut buf,
    );
    let local: Vec<_> = nb.offsets.iter().map(|o| frame.local(o)).collect();
    let mut mid = Vec::with_capacity(buf.samples.len());
    let mut m9 = SMatrix::<f64, 9, 9>::zeros();
    let mut r9 = SVector::<f64, 9>::zeros();
    let mut m5 = SMatrix::<f64, 5, 5>::zeros();
    let mut r5 = SVector::<f64, 5>::zeros();
    for s in &buf.samples {
        let (i, j) = (s.points[0] as usize, s.points[1] as usize);
        let mid_ij = 0.5 * (local[i] + local[j]);
        mid.push([mid_ij.x, mid_ij.y]);
        let mid = mid_ij;
        let (eu, ev, en) = (s.a.x, s.a.y, s.a.z);
        let (mu, mv) = (mid.x, mid.y);
        let ru = [
            eu,
            ev,
            en,
            0.0,
            0.0,
            mu * eu,
            mv * eu + mu * ev,
            mv * ev,
            0.0,
        ];
        let rv = [
            0.0,
            eu,
            0.0,
            ev,
            en,
            0.0,
            mu * eu,
            mv * eu + mu * ev,
            mv * ev,
        ];
        for (row, y) in [(ru, s.b.x), (rv, s.b.y)] {
            let w = s.weight;
            for a in 0..9 {
                r9[a] += w * row[a] * y;
                for b in 0..9 {
                    m9[(a, b)] += w * row[a] * row[b];
                }
            }
            for a in 0..5 {
                r5[a] += w * row[a] * y;
                for b in 0..5 {
                    m5[(a, b)] += w * row[a] * row[b];
                }
            }
        }
    }
    let x5 = m5.cholesky()?.solve(&r5);
    let x9 = if std::env::var("JOINT9").is_err() {
        // without the normal-component columns (2 and 4): the 7 unknowns a, b, d, C
        let keep = [0usize, 1, 3, 5, 6, 7, 8];
        let m7 = SMatrix::<f64, 7, 7>::from_fn(|i, j| m9[(keep[i], keep[j])]);
        let r7 = SVector::<f64, 7>::from_fn(|i, _| r9[keep[i]]);
        let y = m7.cholesky()?.solve(&r7);
        let mut x = SVector::<f64, 9>::zeros();
        for (k, &i) in keep.iter().enumerate() {
            x[i] = y[k];
        }
        x
    } else {
        m9.cholesky()?.solve(&r9)
    };
    if std::env::var("ROBUST").is_ok() {
        let keep = [0usize, 1, 3, 5, 6, 7, 8];
        return robust_h(
            &buf,
            &mid,
            [x5[0], x5[1], x5[2], x5[3], x5[4]],
            std::array::from_fn(|k| x9[keep[k]]),
            frame,
        );
    }
    let h = |a: f64, b: f64, d: f64| ShapeOperator::new(frame, a, b, d).principal().mean();
    Some((h(x5[0], x5[1], x5[3]), h(x9[0], x9[1], x9[3])))
}

/// `worst SURFACE TESS FACES`: the adaptive support with the joint model on that noise-free
/// cell, the ten vertices of largest `|dH|` with their diagnostics.
fn worst(args: &[String]) -> curvest::Result<()> {
    use curvest::curvature::{CurvatureEstimator, SupportKind, Surface};
    use curvest::fit::FitModel;
    use curvest::synthetic::{tessellate, SurfaceKind, Tessellation};
    let kind = SurfaceKind::ALL
        .into_iter()
        .find(|k| k.name() == args[0])
        .unwrap();
    let tess = [Tessellation::Regular]
        .into_iter()
        .chain(Tessellation::IRREGULAR)
        .find(|t| t.name() == args[1])
        .unwrap();
    let m = tessellate(kind.surface().as_ref(), tess, args[2].parse().unwrap(), 0)?;
    let g = MeshGeometry::new(&m.mesh, NormalWeighting::Hybrid);
    let keep = m.exclusion_mask();
    for model in [FitModel::Plain, FitModel::Joint] {
        let est = MEstimation::default()
            .with_support_selector(SupportKind::Adaptive)
            .with_fit_model(model);
        let f = est.estimate(Surface::Mesh(&g))?;
        let mut err: Vec<(f64, usize)> = (0..m.vertex_count())
            .filter(|&i| !keep[i])
            .filter_map(|i| Some(((f.values[i]?.mean() - m.curvature[i]?.mean()).abs(), i)))
            .collect();
        err.sort_by(|a, b| b.0.total_cmp(&a.0));
        println!("{}:", model.name());
        for &(e, i) in err.iter().take(10) {
            let d: Vec<String> = f
                .diagnostics
                .iter()
                .map(|c| format!("{}={:.3e}", c.name, c.values[i].unwrap_or(f64::NAN)))
                .collect();
            println!(
                "  v{i} |dH| {e:.3e} p {:?} {}",
                m.mesh.positions[i],
                d.join(" ")
            );
        }
    }
    Ok(())
}

fn main() -> curvest::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("worst") {
        return worst(&args[1..]);
    }
    let levels: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|s| s.parse().ok())
        .collect();
    let mut config =
        BenchConfig::new(true).with_suites(vec![SuiteKind::Noise, SuiteKind::Tessellation])?;
    config.noise_levels = if levels.is_empty() { vec![0.0] } else { levels };
    config.noise_faces = 2000;
    config.tessellation_faces = vec![1000, 5000];
    config.seeds = 1;
    let (plans, _) = eval::plans(&config)?;
    print!("surface,tess,faces,noise");
    for f in FACTORS {
        print!(",plain{f},joint{f}");
    }
    print!(",rich2.25-3.375,rich3-4.5,rich1.5-3");
    println!();
    for plan in plans {
        let c = &plan.condition;
        let bm = eval::bench_mesh(&config, c, plan.seeds[0])?;
        let g = MeshGeometry::new(&bm.mesh, NormalWeighting::Hybrid);
        let idx: Vec<usize> = (0..bm.mesh.vertex_count())
            .filter(|&i| !bm.exclude[i] && bm.truth[i].is_some())
            .collect();
        print!(
            "{},{},{},{}",
            c.surface, c.tessellation, c.target_faces, c.noise
        );
        // per factor, per vertex: (plain - truth, joint - truth)
        let mut errs: Vec<Vec<(f64, f64)>> = Vec::new();
        for &f in FACTORS {
            let sup = MeshSupport::new(&g, SupportOptions::default().with_factor(f)?);
            errs.push(
                idx.par_iter()
                    .map(|&v| {
                        let t = bm.truth[v].unwrap().mean();
                        fits(&sup, v).map_or((f64::NAN, f64::NAN), |(p, j)| (p - t, j - t))
                    })
                    .collect(),
            );
        }
        let rms = |v: Vec<f64>| {
            let v: Vec<f64> = v.into_iter().filter(|x| x.is_finite()).collect();
            (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
        };
        for e in &errs {
            print!(
                ",{:.4e},{:.4e}",
                rms(e.iter().map(|x| x.0).collect()),
                rms(e.iter().map(|x| x.1).collect())
            );
        }
        // Richardson extrapolation to r = 0 of the plain fits, bias ~ r^2: pairs (i, j)
        for (i, j) in [(1usize, 3usize), (2, 4), (0, 2)] {
            let (a, b) = (FACTORS[i].powi(2), FACTORS[j].powi(2));
            let ex: Vec<f64> = errs[i]
                .iter()
                .zip(&errs[j])
                .map(|(x, y)| (b * x.0 - a * y.0) / (b - a))
                .collect();
            print!(",{:.4e}", rms(ex));
        }
        println!();
    }
    Ok(())
}
