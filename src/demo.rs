//! `curvest demo`: the main job on a built-in default, with no input file.
//!
//! A torus (ring radius 2, tube radius 1, 120 x 60 regular grid, 14,400 faces) gets Gaussian
//! noise of 1% of its median edge length along the normal and in the tangent plane (seed 1); it
//! is written to a binary PLY in the system's temporary folder and read back (checking the
//! round trip), validated, given the default vertex normals (hybrid: area-weighted, or the
//! cubic jet's where they differ by more than the noise explains) and mixed Voronoi areas, and then every
//! mesh method estimates its curvature. For each, the RMS error of k1, k2, H and K against the
//! analytic values (over all vertices: the torus is closed) and the time are printed.
//!
//! Last, it writes a picture (`--output`, default `curvest-demo.png`): the noisy torus coloured
//! by the default method's mean curvature beside the one-ring fit's, two panels of `--size`
//! pixels (default 400) on one colour scale (symmetric at the 98th percentile of `|H|` over
//! both), drawn by `curvest::render`.

use anyhow::{ensure, Context, Result};
use curvest::curvature::registry::{self, MethodOptions};
use curvest::curvature::Surface;
use curvest::eval::mesh_metrics;
use curvest::geometry::validate::validate_mesh;
use curvest::geometry::{areas, MeshGeometry, NormalWeighting, Topology};
use curvest::io::{self, LoadOptions, PlyEncoding, PlyGeometry, Shape};
use curvest::render::{
    colour::ROBUST_QUANTILE, render, ColourScale, Figure, Geometry, Panel, Quantity, SceneOptions,
    View,
};
use curvest::synthetic::{regular_grid, Noise, Torus};
use std::path::PathBuf;
use std::time::Instant;

/// Options of `curvest demo`.
#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// The picture written at the end (PNG).
    #[arg(short, long, default_value = "curvest-demo.png")]
    pub output: PathBuf,
    /// Side of each of the picture's two panels, in pixels.
    #[arg(long, default_value_t = 400, value_parser = clap::value_parser!(u32).range(64..=4096))]
    pub size: u32,
}

/// The picture of the demo: the mean curvature of `fields` (title, field) side by side on one
/// robust scale.
fn picture(
    mesh: &curvest::geometry::TriMesh,
    fields: &[(String, curvest::field::CurvatureField)],
    size: usize,
) -> Result<curvest::render::Image> {
    let values: Vec<Vec<Option<f64>>> = fields
        .iter()
        .map(|(_, f)| Quantity::Mean.values(f))
        .collect();
    let scale = ColourScale::robust(
        values.iter().flatten().flatten().copied(),
        ROBUST_QUANTILE,
        true,
    );
    let options = SceneOptions::default()
        .with_size(size, size)?
        .with_view(View::new(30.0, 40.0)?);
    let panels = fields
        .iter()
        .zip(&values)
        .map(|((title, _), v)| {
            let geometry = Geometry::Mesh {
                mesh,
                normals: None,
            };
            Ok(Panel {
                title: title.clone(),
                image: render(geometry, v, &scale, None, &options)?,
            })
        })
        .collect::<curvest::Result<Vec<_>>>()?;
    let figure = Figure::new(panels, 2, scale, Quantity::Mean.label())
        .with_heading("noisy torus (1% noise), mean curvature");
    Ok(figure.draw()?)
}

/// Runs the demo, printing to stdout.
pub fn run(args: &DemoArgs) -> Result<()> {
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
    let mut shown = Vec::new();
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
        if m.name == "m-estimation" || m.name == "one-ring" {
            let title = if m.name == "m-estimation" {
                "m-estimation (default)".to_string()
            } else {
                "one-ring fit".to_string()
            };
            shown.push((title, field));
        }
    }
    let t = Instant::now();
    let img = picture(&mesh, &shown, args.size as usize)?;
    img.write_png(&args.output)?;
    println!(
        "\n  picture of {} in {:.2} s: {} ({} x {})",
        shown
            .iter()
            .map(|(t, _)| t.as_str())
            .collect::<Vec<_>>()
            .join(" and "),
        t.elapsed().as_secs_f64(),
        args.output.display(),
        img.width,
        img.height
    );
    println!("\n  total {:.2} s", t0.elapsed().as_secs_f64());
    Ok(())
}
