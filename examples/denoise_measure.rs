//! The measurements of docs/denoising.md: robust against area-weighted vertex normals on the
//! generated CAD shapes and a smooth torus, feature-preserving smoothing on the CAD shapes, and
//! the curvature of planar vertices beside a crease with the robust normals.
//!
//! `cargo run --release --example denoise_measure -- [normals|smooth|curvature|export DIR]`
//! (all three tables without an argument). `export DIR` writes, for the MeshLab comparison
//! script (docs/results/denoise/meshlab.py), each shape's clean mesh, its noisy copies at 5% and
//! 10% and curvest's smoothing of them as PLY, and the per-vertex truth as CSV.
//!
//! Noise: `curvest::synthetic::Noise` (Gaussian, `sigma = p x median edge`, along the normal and
//! in the tangent plane, DESIGN.md §1), seeds 1 to 5.

use curvest::curvature::registry::{self, MethodOptions};
use curvest::curvature::Surface;
use curvest::geometry::robust_normals::RobustNormals;
use curvest::geometry::{
    normals::vertex_normals, MeshGeometry, NormalWeighting, Topology, TriMesh, Vec3,
};
use curvest::io::{write_ply_path, PlyEncoding, PlyGeometry};
use curvest::smoothing::FeatureSmoothing;
use curvest::synthetic::{regular_grid, ChamferedBox, CreaseMesh, Noise, Torus};
use std::fmt::Write as _;
use std::path::Path;

const SEEDS: u64 = 5;

fn shapes() -> curvest::Result<Vec<(&'static str, CreaseMesh)>> {
    Ok(vec![
        ("chamfered box", ChamferedBox::default().mesh()?),
        ("cube", ChamferedBox::new(20, 20, 20, 0, 1.0)?.mesh()?),
    ])
}

fn angle_deg(a: &Vec3, b: &Vec3) -> f64 {
    a.dot(b).clamp(-1.0, 1.0).acos().to_degrees()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// Area-weighted (`k = 0`) or robust normals (`k = 1`; `DENOISE_RINGS` and `DENOISE_CONSTANT`
/// set the ring and the constant model, `DENOISE_FACES_ONLY` turns the position jet off, for
/// the variants measured in docs/denoising.md).
fn normals_of(mesh: &TriMesh, k: usize) -> curvest::Result<Vec<Vec3>> {
    if k == 0 {
        return Ok(vertex_normals(mesh, NormalWeighting::Area));
    }
    let rings = std::env::var("DENOISE_RINGS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    let constant = std::env::var("DENOISE_CONSTANT").is_ok();
    let jet = (std::env::var("DENOISE_FACES_ONLY").is_err())
        .then(curvest::geometry::robust_normals::mesh_jet_options);
    let fits = RobustNormals::default()
        .with_jet(jet)?
        .with_rings(rings)?
        .with_first_order(!constant)
        .compute(mesh, &Topology::new(mesh))?;
    Ok(fits.into_iter().map(|f| f.normal).collect())
}

/// Mean angle error (degrees) of vertex normals by region: near a crease (rings 1 to 3) and
/// flat (ring 4 and beyond).
fn normals_table() -> curvest::Result<String> {
    let mut out = String::new();
    writeln!(
        out,
        "| shape | noise | region | area-weighted (deg) | robust (deg) | robust / area |"
    )
    .unwrap();
    writeln!(out, "|---|---|---|---|---|---|").unwrap();
    for (name, clean) in shapes()? {
        for level in [0.0, 0.01, 0.02, 0.05, 0.10] {
            let (mut near, mut flat) = ([Vec::new(), Vec::new()], [Vec::new(), Vec::new()]);
            for seed in 1..=if level == 0.0 { 1 } else { SEEDS } {
                let m = if level == 0.0 {
                    clean.clone()
                } else {
                    clean.with_noise(&Noise::new(level, seed)?)?.0
                };
                let mesh = &m.synthetic.mesh;
                for k in 0..2 {
                    let n = normals_of(mesh, k)?;
                    for (v, nv) in n.iter().enumerate() {
                        if m.ring[v] == 0 {
                            continue;
                        }
                        let e = angle_deg(nv, &m.synthetic.normals[v]);
                        if m.ring[v] <= 3 {
                            &mut near[k]
                        } else {
                            &mut flat[k]
                        }
                        .push(e);
                    }
                }
            }
            for (region, e) in [("rings 1-3", &near), ("ring >= 4", &flat)] {
                let (a, r) = (mean(&e[0]), mean(&e[1]));
                writeln!(
                    out,
                    "| {name} | {:.0}% | {region} | {a:.3} | {r:.3} | {:.2} |",
                    level * 100.0,
                    if a > 0.0 { r / a } else { f64::NAN }
                )
                .unwrap();
            }
        }
    }
    // A smooth surface: the torus (c = 2, a = 1) on a 96 x 48 grid.
    let clean = regular_grid(&Torus::default(), 96, 48)?;
    for level in [0.0, 0.01, 0.02, 0.05, 0.10] {
        let mut e = [Vec::new(), Vec::new()];
        for seed in 1..=if level == 0.0 { 1 } else { SEEDS } {
            let m = if level == 0.0 {
                clean.clone()
            } else {
                clean.with_noise(&Noise::new(level, seed)?)?.0
            };
            for (k, ek) in e.iter_mut().enumerate() {
                let n = normals_of(&m.mesh, k)?;
                ek.extend(n.iter().zip(&m.normals).map(|(a, b)| angle_deg(a, b)));
            }
        }
        let (a, r) = (mean(&e[0]), mean(&e[1]));
        writeln!(
            out,
            "| torus 96x48 | {:.0}% | all | {a:.3} | {r:.3} | {:.2} |",
            level * 100.0,
            r / a
        )
        .unwrap();
    }
    Ok(out)
}

/// Smoothing errors against the clean shape: planar vertices' distance to their clean plane (in
/// median edges L, RMS), the mean face-normal error over all faces and over faces touching a
/// crease (degrees), and the relative volume change.
#[derive(Clone, Copy, Debug, Default)]
struct SmoothErrors {
    plane_rms: f64,
    normal_mean: f64,
    crease_normal_mean: f64,
}

fn smooth_errors(clean: &CreaseMesh, mesh: &TriMesh) -> SmoothErrors {
    let l = clean.synthetic.mesh.median_edge_length();
    let mut d = Vec::new();
    for v in 0..mesh.vertex_count() {
        if clean.ring[v] == 0 {
            continue;
        }
        let n = clean.synthetic.normals[v];
        d.push((mesh.positions[v] - clean.synthetic.mesh.positions[v]).dot(&n) / l);
    }
    let n0 = curvest::geometry::normals::face_normals(&clean.synthetic.mesh);
    let n1 = curvest::geometry::normals::face_normals(mesh);
    let (mut all, mut crease) = (Vec::new(), Vec::new());
    for f in 0..n0.len() {
        let e = angle_deg(&n0[f], &n1[f]);
        all.push(e);
        if mesh.triangles[f]
            .iter()
            .any(|&v| clean.ring[v as usize] == 0)
        {
            crease.push(e);
        }
    }
    SmoothErrors {
        plane_rms: rms(&d),
        normal_mean: mean(&all),
        crease_normal_mean: mean(&crease),
    }
}

fn smooth_table() -> curvest::Result<String> {
    let mut out = String::new();
    writeln!(out, "| shape | noise | mesh | plane distance RMS (L) | face-normal error (deg) | crease faces (deg) | volume change |").unwrap();
    writeln!(out, "|---|---|---|---|---|---|---|").unwrap();
    let smoother = FeatureSmoothing::default();
    for (name, clean) in shapes()? {
        let v0 = curvest::smoothing::enclosed_volume(&clean.synthetic.mesh);
        for level in [0.05, 0.10] {
            let (mut noisy, mut smooth) = (Vec::new(), Vec::new());
            let mut dv = Vec::new();
            for seed in 1..=SEEDS {
                let (m, _) = clean.with_noise(&Noise::new(level, seed)?)?;
                noisy.push(smooth_errors(&clean, &m.synthetic.mesh));
                let s = smoother.smooth(&m.synthetic.mesh)?;
                smooth.push(smooth_errors(&clean, &s.mesh));
                dv.push(s.report.volume_after / v0 - 1.0);
            }
            for (label, e, vol) in [
                ("noisy", &noisy, None),
                ("smoothed", &smooth, Some(mean(&dv))),
            ] {
                let f = |g: fn(&SmoothErrors) -> f64| mean(&e.iter().map(g).collect::<Vec<_>>());
                writeln!(
                    out,
                    "| {name} | {:.0}% | {label} | {:.4} | {:.3} | {:.3} | {} |",
                    level * 100.0,
                    f(|e| e.plane_rms),
                    f(|e| e.normal_mean),
                    f(|e| e.crease_normal_mean),
                    vol.map_or("".into(), |v| format!("{:+.4}%", v * 100.0))
                )
                .unwrap();
            }
        }
    }
    Ok(out)
}

/// RMS |k| x L (k = k1 and k2 together) of the default fit on planar vertices within 3 rings of
/// a crease, with the default (hybrid), area-weighted and robust normals.
fn curvature_table() -> curvest::Result<String> {
    let mut out = String::new();
    writeln!(
        out,
        "| shape | noise | ring | hybrid | area | robust | robust, face fit only | robust / hybrid |"
    )
    .unwrap();
    writeln!(out, "|---|---|---|---|---|---|---|---|").unwrap();
    let est = registry::create("m-estimation", &MethodOptions::default())?;
    for (name, clean) in shapes()? {
        let l = clean.synthetic.mesh.median_edge_length();
        for level in [0.0, 0.01, 0.02] {
            let mut k: [[Vec<f64>; 4]; 3] = Default::default();
            for seed in 1..=if level == 0.0 { 1 } else { 2 } {
                let m = if level == 0.0 {
                    clean.clone()
                } else {
                    clean.with_noise(&Noise::new(level, seed)?)?.0
                };
                for (j, w) in [
                    Some(NormalWeighting::Hybrid),
                    Some(NormalWeighting::Area),
                    Some(NormalWeighting::Robust),
                    None,
                ]
                .into_iter()
                .enumerate()
                {
                    let mesh = &m.synthetic.mesh;
                    let g = match w {
                        Some(w) => MeshGeometry::new(mesh, w),
                        // the face fit alone (RobustNormals::with_jet(None))
                        None => {
                            let t = Topology::new(mesh);
                            let n = RobustNormals::default()
                                .with_jet(None)?
                                .compute(mesh, &t)?
                                .into_iter()
                                .map(|f| f.normal)
                                .collect();
                            MeshGeometry::with_topology_and_normals(mesh, t, n)?
                        }
                    };
                    let field = est.estimate(Surface::Mesh(&g))?;
                    for v in 0..m.vertex_count() {
                        let r = m.ring[v];
                        if !(1..=3).contains(&r) {
                            continue;
                        }
                        if let Some(p) = field.values[v] {
                            k[r - 1][j].push(p.k1 * l);
                            k[r - 1][j].push(p.k2 * l);
                        }
                    }
                }
            }
            for (r, k) in k.iter().enumerate() {
                let (h, a, rb, rf) = (rms(&k[0]), rms(&k[1]), rms(&k[2]), rms(&k[3]));
                writeln!(
                    out,
                    "| {name} | {:.0}% | {} | {h:.2e} | {a:.2e} | {rb:.2e} | {rf:.2e} | {:.2} |",
                    level * 100.0,
                    r + 1,
                    rb / h
                )
                .unwrap();
            }
        }
    }
    Ok(out)
}

/// Writes the meshes and truth the MeshLab comparison reads.
fn export(dir: &Path) -> curvest::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| curvest::Error::Unsupported(e.to_string()))?;
    let smoother = FeatureSmoothing::default();
    for (name, clean) in shapes()? {
        let stem = name.replace(' ', "_");
        let write = |file: String, m: &TriMesh| {
            write_ply_path(
                dir.join(file),
                &PlyGeometry::mesh(m),
                None,
                PlyEncoding::Ascii,
            )
        };
        write(format!("{stem}_clean.ply"), &clean.synthetic.mesh)?;
        let mut truth = String::from("ring,nx,ny,nz\n");
        for v in 0..clean.vertex_count() {
            let n = clean.synthetic.normals[v];
            writeln!(truth, "{},{},{},{}", clean.ring[v], n.x, n.y, n.z).unwrap();
        }
        std::fs::write(dir.join(format!("{stem}_truth.csv")), truth)
            .map_err(|e| curvest::Error::Unsupported(e.to_string()))?;
        for level in [0.05, 0.10] {
            for seed in 1..=SEEDS {
                let (m, _) = clean.with_noise(&Noise::new(level, seed)?)?;
                let tag = format!("{stem}_{:02}_{seed}", (level * 100.0).round() as u32);
                write(format!("{tag}_noisy.ply"), &m.synthetic.mesh)?;
                write(
                    format!("{tag}_curvest.ply"),
                    &smoother.smooth(&m.synthetic.mesh)?.mesh,
                )?;
            }
        }
    }
    Ok(())
}

fn main() -> curvest::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("normals") => print!("{}", normals_table()?),
        Some("smooth") => print!("{}", smooth_table()?),
        Some("curvature") => print!("{}", curvature_table()?),
        Some("export") => export(Path::new(
            args.get(1).map_or("denoise-meshes", |s| s.as_str()),
        ))?,
        _ => {
            print!(
                "{}\n{}\n{}",
                normals_table()?,
                smooth_table()?,
                curvature_table()?
            );
        }
    }
    Ok(())
}
