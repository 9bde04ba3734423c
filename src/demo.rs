//! `curvest demo`: the main job on a built-in default, with no input file.
//!
//! A torus (ring radius 2, tube radius 1, 120 x 60 regular grid, 14,400 faces) gets Gaussian
//! noise of 1% of its median edge length along the normal and in the tangent plane (seed 1); it
//! is written to a binary PLY in the system's temporary folder and read back (checking the
//! round trip), validated, given the default vertex normals (hybrid: area-weighted, or the
//! cubic jet's where they differ by more than the noise explains) and mixed Voronoi areas, and then every
//! mesh method estimates its curvature. For each, the RMS error of k1, k2, H and K against the
//! analytic values (over all vertices: the torus is closed) and the time are printed.

use anyhow::{ensure, Context, Result};
use curvest::curvature::registry::{self, MethodOptions};
use curvest::curvature::Surface;
use curvest::eval::mesh_metrics;
use curvest::geometry::validate::validate_mesh;
use curvest::geometry::{areas, MeshGeometry, NormalWeighting, Topology};
use curvest::io::{self, LoadOptions, PlyEncoding, PlyGeometry, Shape};
use curvest::synthetic::{regular_grid, Noise, Torus};
use std::time::Instant;

/// Runs the demo, printing to stdout.
pub fn run() -> Result<()> {
    let t0 = Instant::now();
    let clean = regular_grid(&Torus::default(), 120, 60)?;
    let (noisy, sigma) = clean.with_noise(&Noise::new(0.01, 1)?)?;
    println!(
        "demo: torus c = 2, a = 1, {} vertices, {} faces, noise 1% of the median edge (sigma = {sigma:.2e})",
        noisy.vertex_count(),
        noisy.mesh.face_count()
    );
    println!("  generated in {:.3} s", t0.elapsed().as_secs_f64());

    let path = std::env::temp_dir().join(format!("curvest-demo-{}.ply", std::process::id()));
    let t = Instant::now();
    io::write_ply_path(
        &path,
        &PlyGeometry::mesh(&noisy.mesh),
        None,
        PlyEncoding::BinaryLittleEndian,
    )?;
    let loaded = io::load(&path, &LoadOptions::default())?;
    let _ = std::fs::remove_file(&path);
    let Shape::Mesh(mesh) = loaded.shape else {
        anyhow::bail!("the demo mesh read back as a point cloud");
    };
    ensure!(
        mesh == noisy.mesh,
        "the PLY round trip changed the mesh (written {}, read back differently)",
        path.display()
    );
    println!(
        "  written to {} and read back identical in {:.3} s",
        path.display(),
        t.elapsed().as_secs_f64()
    );

    let t = Instant::now();
    let topo = Topology::new(&mesh);
    let report = validate_mesh(&mesh, &topo);
    println!("  validated in {:.3} s:", t.elapsed().as_secs_f64());
    for line in report.to_string().lines() {
        println!("    {line}");
    }
    let t = Instant::now();
    let geom = MeshGeometry::new(&mesh, NormalWeighting::default());
    let total_area: f64 = areas::vertex_areas(&mesh, &geom.corner_areas).iter().sum();
    println!(
        "  normals ({}) and mixed Voronoi areas in {:.3} s; total area {total_area:.4} \
         (analytic 4 pi^2 c a = {:.4})",
        geom.normal_weighting.name(),
        t.elapsed().as_secs_f64(),
        4.0 * std::f64::consts::PI.powi(2) * 2.0
    );

    println!("\n  curvature against the analytic values (RMS over all vertices; max|k| = 1):");
    println!(
        "  {:<20} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9}",
        "method", "k1", "k2", "H", "K", "missing", "time (s)"
    );
    for m in registry::METHODS {
        let est = registry::create(m.name, &MethodOptions::default())
            .with_context(|| format!("building {}", m.name))?;
        let t = Instant::now();
        let field = est.estimate(Surface::Mesh(&geom))?;
        let secs = t.elapsed().as_secs_f64();
        // the torus is closed: every vertex is evaluated
        let mm = mesh_metrics(&noisy.curvature, &vec![false; noisy.vertex_count()], &field)?;
        let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.5}"));
        println!(
            "  {:<20} {:>10} {:>10} {:>10} {:>10} {:>9} {secs:>9.3}",
            m.name,
            f(mm.rms_k1),
            f(mm.rms_k2),
            f(mm.rms_h),
            f(mm.rms_k),
            mm.unestimated
        );
    }
    println!("\n  total {:.2} s", t0.elapsed().as_secs_f64());
    Ok(())
}
