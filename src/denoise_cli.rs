//! `curvest normals` and `curvest smooth`: robust vertex normals and feature-preserving
//! smoothing of a mesh file (issue 25; the library's `geometry::robust_normals` and
//! `smoothing`).

use super::{load_with_progress, spinner, usage, value_name, LossName};
use anyhow::{Context, Result};
use clap::Args;
use curvest::geometry::robust_normals::RobustNormals;
use curvest::geometry::{Topology, TriMesh};
use curvest::io::{self, PlyEncoding, PlyGeometry, Shape};
use curvest::robust::LossKind;
use curvest::smoothing::{defaults, FeatureSmoothing};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `curvest normals`.
#[derive(Args, Debug)]
pub struct NormalsArgs {
    /// Input mesh (.obj, .ply, .off).
    input: PathBuf,
    /// Output: .csv (columns nx,ny,nz,sigma,inlier_share,faces,iterations,jet_k) or .ply (the mesh
    /// with the normals as nx ny nz).
    #[arg(short, long)]
    output: PathBuf,
    /// Robust loss of the fit.
    #[arg(long, value_enum, default_value_t = LossName::GemanMcclure)]
    loss: LossName,
    /// The loss's tuning constant (in units of sigma); the loss's own default when absent.
    #[arg(long)]
    loss_param: Option<f64>,
    /// The ring of faces fitted: 1 the incident faces, 2 (default) those of the one-ring too.
    #[arg(long, default_value_t = curvest::geometry::robust_normals::DEFAULT_RINGS)]
    rings: usize,
    /// Write PLY as ASCII (default binary little-endian).
    #[arg(long)]
    ascii: bool,
    /// No progress spinner or notes.
    #[arg(long, short)]
    quiet: bool,
}

/// Arguments of `curvest smooth`.
#[derive(Args, Debug)]
pub struct SmoothArgs {
    /// Input mesh (.obj, .ply, .off).
    input: PathBuf,
    /// Output mesh (.ply).
    #[arg(short, long)]
    output: PathBuf,
    /// Outer iterations (normal filtering, then vertex update).
    #[arg(long, default_value_t = defaults::ITERATIONS)]
    iterations: usize,
    /// Normal-filtering passes per outer iteration.
    #[arg(long, default_value_t = defaults::NORMAL_ITERATIONS)]
    normal_iterations: usize,
    /// Vertex-update passes per outer iteration.
    #[arg(long, default_value_t = defaults::VERTEX_ITERATIONS)]
    vertex_iterations: usize,
    /// Robust loss of the normal filter's range kernel.
    #[arg(long, value_enum, default_value_t = LossName::GemanMcclure)]
    loss: LossName,
    /// The loss's tuning constant (in units of sigma); the loss's own default when absent.
    #[arg(long)]
    loss_param: Option<f64>,
    /// The range scale as a multiple of the MAD of neighbouring face-normal differences.
    #[arg(long, default_value_t = defaults::RANGE_FACTOR)]
    range_factor: f64,
    /// A fixed range scale (in units of normal difference), instead of the estimate.
    #[arg(long)]
    range_scale: Option<f64>,
    /// Let boundary vertices move (they are fixed by default).
    #[arg(long)]
    free_boundary: bool,
    /// Write PLY as ASCII (default binary little-endian).
    #[arg(long)]
    ascii: bool,
    /// No progress spinner or notes.
    #[arg(long, short)]
    quiet: bool,
}

/// The mesh of `input` (a usage error for a point cloud or an unknown extension).
fn load_mesh(input: &Path, quiet: bool) -> Result<TriMesh> {
    if io::Format::from_path(input).is_none() {
        return Err(usage(format!(
            "input {}: the extension must be .obj, .ply or .off",
            input.display()
        )));
    }
    let (loaded, _) = load_with_progress(input, false, quiet)?;
    if !quiet {
        eprint!("{}", loaded.notes);
    }
    match loaded.shape {
        Shape::Mesh(m) => Ok(m),
        Shape::Cloud(_) => Err(usage(format!(
            "{}: the file is a point cloud; this command needs a triangle mesh",
            input.display()
        ))),
    }
}

fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

fn loss(name: LossName, param: Option<f64>) -> Result<LossKind> {
    LossKind::from_name(&value_name(name), param).map_err(|e| usage(e.to_string()))
}

fn encoding(ascii: bool) -> PlyEncoding {
    if ascii {
        PlyEncoding::Ascii
    } else {
        PlyEncoding::BinaryLittleEndian
    }
}

/// `curvest normals IN -o OUT.csv|.ply`.
pub fn normals(args: &NormalsArgs) -> Result<()> {
    let csv = match extension(&args.output).as_deref() {
        Some("csv") => true,
        Some("ply") => false,
        _ => {
            return Err(usage(format!(
                "output {}: the extension must be .csv or .ply",
                args.output.display()
            )))
        }
    };
    let config = RobustNormals::default()
        .with_loss(loss(args.loss, args.loss_param)?)
        .with_rings(args.rings)
        .map_err(|e| usage(e.to_string()))?;
    let mesh = load_mesh(&args.input, args.quiet)?;
    let pb = spinner(args.quiet, "robust normals".into());
    let fits = config.compute(&mesh, &Topology::new(&mesh))?;
    pb.finish_and_clear();
    let missing = fits.iter().filter(|f| f.termination.is_none()).count();
    if missing > 0 {
        eprintln!(
            "warning: {missing} of {} vertices have no usable face and no normal; their fields \
             are empty (PLY: zero)",
            fits.len()
        );
    }
    if csv {
        let file = std::fs::File::create(&args.output)
            .with_context(|| format!("cannot create {}", args.output.display()))?;
        let mut w = std::io::BufWriter::new(file);
        writeln!(w, "nx,ny,nz,sigma,inlier_share,faces,iterations,jet_k")?;
        for f in &fits {
            if f.termination.is_none() {
                writeln!(w, ",,,,,0,0,0")?;
            } else {
                let n = f.normal;
                writeln!(
                    w,
                    "{},{},{},{},{},{},{},{}",
                    n.x, n.y, n.z, f.sigma, f.inlier_share, f.faces, f.iterations, f.jet_k
                )?;
            }
        }
        w.flush()
            .with_context(|| format!("cannot write {}", args.output.display()))?;
    } else {
        let normals: Vec<_> = fits.iter().map(|f| f.normal).collect();
        let geometry = PlyGeometry {
            normals: Some(&normals),
            ..PlyGeometry::mesh(&mesh)
        };
        io::write_ply_path(&args.output, &geometry, None, encoding(args.ascii))?;
    }
    Ok(())
}

/// `curvest smooth IN -o OUT.ply`.
pub fn smooth(args: &SmoothArgs) -> Result<()> {
    if extension(&args.output).as_deref() != Some("ply") {
        return Err(usage(format!(
            "output {}: the extension must be .ply",
            args.output.display()
        )));
    }
    let bad = |e: curvest::Error| usage(e.to_string());
    let smoother = FeatureSmoothing::default()
        .with_loss(loss(args.loss, args.loss_param)?)
        .with_iterations(args.iterations)
        .map_err(bad)?
        .with_normal_iterations(args.normal_iterations)
        .map_err(bad)?
        .with_vertex_iterations(args.vertex_iterations)
        .map_err(bad)?
        .with_range_factor(args.range_factor)
        .map_err(bad)?
        .with_range_scale(args.range_scale)
        .map_err(bad)?
        .with_fixed_boundary(!args.free_boundary);
    let mesh = load_mesh(&args.input, args.quiet)?;
    let pb = spinner(args.quiet, "smoothing".into());
    let out = smoother.smooth(&mesh)?;
    pb.finish_and_clear();
    let r = &out.report;
    if !args.quiet {
        eprintln!(
            "note: smoothing: range scale {:.4}, spatial scale {:.4}, {} face-normal fits ({} at \
             the iteration cap), {} boundary vertices fixed, enclosed volume {:.6} -> {:.6}",
            r.range_scale,
            r.spatial_scale,
            r.fits,
            r.fits_at_cap,
            r.fixed_vertices,
            r.volume_before,
            r.volume_after
        );
        if r.range_scale == 0.0 {
            eprintln!(
                "note: the face normals show no scatter (a noise-free mesh): written unchanged"
            );
        }
    }
    io::write_ply_path(
        &args.output,
        &PlyGeometry::mesh(&out.mesh),
        None,
        encoding(args.ascii),
    )?;
    Ok(())
}
