//! `curvest render IN -o OUT.png`: a shaded picture of a mesh or point cloud coloured by a
//! curvature quantity, with a colour bar (issue 27; the drawing is `curvest::render`).
//!
//! The values come from `--values FILE.csv` (a result of `curvest estimate`, or any CSV with a
//! header and one row per vertex) or, without it, from the estimate path itself
//! ([`super::compute_estimate`], default method and options unless given). `--quantity error`
//! colours by the estimate minus a truth CSV's value of the same column (`--truth`).

use super::{compute_estimate, usage, value_name, Cli, Command, Method, NormalsName};
use anyhow::{Context, Result};
use clap::Args;
use curvest::cloud::{prepare_cloud, CloudNormalOptions};
use curvest::field::CurvatureField;
use curvest::geometry::{PointCloud, Vec3};
use curvest::io::{self, CsvTable, LoadOptions, Shape};
use curvest::render::{
    colour::ROBUST_QUANTILE, render, ColourScale, Figure, Geometry, Panel, Quantity, SceneOptions,
    Shading, View,
};
use std::path::{Path, PathBuf};

/// Options of `curvest render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Input mesh or point cloud (.obj, .ply, .off, .xyz).
    pub input: PathBuf,
    /// Output picture (.png).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The quantity that colours the surface: mean, gauss, k1, k2, curvedness, shape-index,
    /// or error (the value minus the --truth CSV's, of --column, default mean).
    #[arg(long, default_value = "mean")]
    pub quantity: String,
    /// Colour by a column of this CSV (one row per vertex, a header line) instead of
    /// estimating.
    #[arg(long, value_name = "FILE.csv")]
    pub values: Option<PathBuf>,
    /// The column to colour by. Default: the quantity's (mean, gauss, k1, k2; curvedness and
    /// shape-index are computed from k1 and k2); any column name of the CSV, or of the
    /// estimate's diagnostics, works.
    #[arg(long)]
    pub column: Option<String>,
    /// The truth for `--quantity error`: a CSV with the same column, one row per vertex.
    #[arg(long, value_name = "FILE.csv")]
    pub truth: Option<PathBuf>,
    /// Viewing direction: azimuth and elevation in degrees.
    #[arg(
        long,
        value_name = "AZ,EL",
        allow_hyphen_values = true,
        default_value = "30,35"
    )]
    pub view: String,
    /// Side of the square surface panel in pixels (a title row and the colour bar's strip are
    /// added).
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(64..=8192))]
    pub size: u32,
    /// Draw short principal-direction segments (d1 dark, d2 grey).
    #[arg(long)]
    pub directions: bool,
    /// Shading: gouraud (light interpolated from the vertex normals) or flat (face normals).
    #[arg(long, default_value = "gouraud", value_parser = ["gouraud", "flat"])]
    pub shading: String,
    /// Colour range LO,HI (must contain 0); default: symmetric at the 98th percentile of
    /// |value| (shape index: -1,1).
    #[arg(long, value_name = "LO,HI", allow_hyphen_values = true)]
    pub range: Option<String>,
    /// Estimation method when no --values is given.
    #[arg(long, value_enum, default_value_t = Method::MEstimation)]
    pub method: Method,
    /// Vertex normals of the estimate (meshes).
    #[arg(long, value_enum, default_value_t = NormalsName::Hybrid)]
    pub normals: NormalsName,
    /// Worker threads of the estimate.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
    /// No progress display and no notes.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Parses `A,B` into two finite numbers; `what` names the option in messages.
fn pair(s: &str, what: &str) -> Result<(f64, f64)> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || {
        usage(format!(
            "{what} `{s}`: expected two comma-separated numbers"
        ))
    };
    if parts.len() != 2 {
        return Err(bad());
    }
    let a: f64 = parts[0].parse().map_err(|_| bad())?;
    let b: f64 = parts[1].parse().map_err(|_| bad())?;
    if !(a.is_finite() && b.is_finite()) {
        return Err(bad());
    }
    Ok((a, b))
}

/// The per-vertex values of `name` in a CSV table: the column itself, or a [`Quantity`]
/// computed from the `k1` and `k2` columns.
fn table_values(table: &CsvTable, name: &str, path: &Path) -> Result<Vec<Option<f64>>> {
    if let Some(c) = table.column(name) {
        return Ok(c.to_vec());
    }
    if let (Ok(q), Some(k1), Some(k2)) = (
        name.parse::<Quantity>(),
        table.column("k1"),
        table.column("k2"),
    ) {
        return Ok(k1
            .iter()
            .zip(k2)
            .map(|(a, b)| a.zip(*b).and_then(|(a, b)| q.of(a, b)))
            .collect());
    }
    Err(anyhow::anyhow!(
        "{}: no column `{name}` (the header has {})",
        path.display(),
        table.names.join(", ")
    ))
}

/// The per-vertex values of `name` in an estimated field: a [`Quantity`] or a diagnostic
/// column.
fn field_values(field: &CurvatureField, name: &str) -> Result<Vec<Option<f64>>> {
    if let Ok(q) = name.parse::<Quantity>() {
        return Ok(q.values(field));
    }
    field
        .diagnostics
        .iter()
        .find(|c| c.name == name)
        .map(|c| c.values.clone())
        .ok_or_else(|| {
            usage(format!(
                "--column {name}: the estimate has no such column (quantities: {}; \
                 diagnostics: {})",
                Quantity::ALL.map(|q| q.name()).join(", "),
                field
                    .diagnostics
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
}

/// Reads a CSV of one row per vertex, checking the row count.
fn read_table(path: &Path, vertices: usize) -> Result<CsvTable> {
    let table = io::read_csv_path(path, &["status"])?;
    anyhow::ensure!(
        table.rows() == vertices,
        "{}: {} data rows, but the input has {vertices} vertices (one row per vertex, in input \
         order)",
        path.display(),
        table.rows()
    );
    Ok(table)
}

/// The directions `(d1, d2)` of a CSV's `d1x ... d2z` columns, if it has them.
fn table_directions(table: &CsvTable) -> Option<Vec<Option<(Vec3, Vec3)>>> {
    let names = ["d1x", "d1y", "d1z", "d2x", "d2y", "d2z"];
    let cols: Vec<&[Option<f64>]> = names
        .iter()
        .map(|n| table.column(n))
        .collect::<Option<_>>()?;
    Some(
        (0..table.rows())
            .map(|i| {
                let c: Option<Vec<f64>> = cols.iter().map(|col| col[i]).collect();
                c.map(|c| (Vec3::new(c[0], c[1], c[2]), Vec3::new(c[3], c[4], c[5])))
            })
            .collect(),
    )
}

/// Runs `curvest render`.
pub fn run(a: &RenderArgs) -> Result<()> {
    let ext = a
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref() != Some("png") {
        return Err(usage(format!(
            "output {}: the extension must be .png",
            a.output.display()
        )));
    }
    let error = a.quantity == "error";
    let quantity = if error {
        None
    } else {
        Some(
            a.quantity
                .parse::<Quantity>()
                .map_err(|e| usage(e.to_string()))?,
        )
    };
    if error && a.truth.is_none() {
        return Err(usage(
            "--quantity error needs --truth FILE.csv (the true values, one row per vertex)",
        ));
    }
    if !error && a.truth.is_some() {
        return Err(usage("--truth is only read with --quantity error"));
    }
    let (az, el) = pair(&a.view, "--view")?;
    let view = View::new(az, el).map_err(|e| usage(e.to_string()))?;
    let given_range = match &a.range {
        Some(r) => {
            let (lo, hi) = pair(r, "--range")?;
            Some(ColourScale::new(lo, hi).map_err(|e| usage(e.to_string()))?)
        }
        None => None,
    };
    let column = a
        .column
        .clone()
        .unwrap_or_else(|| quantity.map_or("mean".to_string(), |q| q.name().to_string()));

    // values and directions: from the CSV, or from the estimate path
    let (loaded, values, directions, cloud_normals) = if let Some(vpath) = &a.values {
        let loaded = io::load(&a.input, &LoadOptions::default())?;
        let n = loaded.shape.vertex_count();
        let table = read_table(vpath, n)?;
        let values = table_values(&table, &column, vpath)?;
        let dirs = if a.directions {
            Some(table_directions(&table).ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: --directions needs the columns d1x, d1y, d1z, d2x, d2y, d2z",
                    vpath.display()
                )
            })?)
        } else {
            None
        };
        (loaded, values, dirs, None)
    } else {
        // The estimate's defaults live in the clap attributes of `EstimateArgs`: parsing an
        // `estimate` command line gives exactly them (plus the few options render passes on),
        // so the picture shows what `curvest estimate` would write. The output name is never
        // written: only `compute_estimate` runs.
        let mut v = vec![
            "curvest".to_string(),
            "estimate".into(),
            a.input.display().to_string(),
            "-o".into(),
            "render.csv".into(),
            "--method".into(),
            value_name(a.method),
            "--normals".into(),
            value_name(a.normals),
        ];
        if let Some(t) = a.threads {
            v.extend(["--threads".into(), t.to_string()]);
        }
        if a.quiet {
            v.push("-q".into());
        }
        let Command::Estimate(eargs) = <Cli as clap::Parser>::try_parse_from(v)
            .context("building the estimate's options")?
            .command
        else {
            unreachable!("the vector names the estimate command")
        };
        let estimator = super::make_estimator(&eargs)?
            .ok_or_else(|| usage(format!("no estimator for `{}`", value_name(a.method))))?;
        let computed = compute_estimate(&eargs, estimator.as_ref(), &mut crate::Clock::start())?;
        let values = field_values(&computed.field, &column)?;
        let dirs = a.directions.then(|| {
            computed
                .field
                .values
                .iter()
                .map(|p| p.as_ref().map(|p| (p.d1, p.d2)))
                .collect()
        });
        (computed.loaded, values, dirs, computed.cloud_normals)
    };
    let n = loaded.shape.vertex_count();
    let values = if let Some(tpath) = &a.truth {
        let table = read_table(tpath, n)?;
        let truth = table_values(&table, &column, tpath)?;
        values
            .iter()
            .zip(&truth)
            .map(|(v, t)| v.zip(*t).map(|(v, t)| v - t))
            .collect()
    } else {
        values
    };
    let missing = values.iter().filter(|v| v.is_none()).count();
    if missing > 0 {
        eprintln!("warning: {missing} of {n} vertices have no value; they are drawn grey");
    }
    let label = match (error, quantity) {
        (true, _) => format!("error of {column}"),
        (false, Some(q)) if a.column.is_none() => q.label().to_string(),
        _ => column.clone(),
    };
    let scale = given_range.unwrap_or_else(|| {
        if quantity == Some(Quantity::ShapeIndex) && a.column.is_none() {
            ColourScale { lo: -1.0, hi: 1.0 }
        } else {
            let signed = error || values.iter().flatten().any(|&v| v < 0.0);
            ColourScale::robust(values.iter().flatten().copied(), ROBUST_QUANTILE, signed)
        }
    });
    let size = a.size as usize;
    let options = SceneOptions::default()
        .with_size(size, size)?
        .with_view(view)
        .with_directions(a.directions)
        .with_shading(if a.shading == "flat" {
            Shading::Flat
        } else {
            Shading::Gouraud
        });
    let image = match &loaded.shape {
        Shape::Mesh(mesh) if cloud_normals.is_none() => render(
            Geometry::Mesh {
                mesh,
                normals: None,
            },
            &values,
            &scale,
            directions.as_deref(),
            &options,
        )?,
        shape => {
            let positions = shape.positions();
            let normals = match cloud_normals {
                Some(nv) => nv,
                None => {
                    let cloud = match shape {
                        Shape::Cloud(c) => c.clone(),
                        Shape::Mesh(m) => PointCloud::new(m.positions.clone(), None)?,
                    };
                    prepare_cloud(&cloud, &CloudNormalOptions::default())
                        .with_context(|| format!("{}: normals for the splats", a.input.display()))?
                        .geometry
                        .normals
                }
            };
            render(
                Geometry::Cloud {
                    positions,
                    normals: &normals,
                },
                &values,
                &scale,
                directions.as_deref(),
                &options,
            )?
        }
    };
    let title = a
        .input
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let figure = Figure::new(vec![Panel { title, image }], 1, scale, &label);
    figure.draw()?.write_png(&a.output)?;
    Ok(())
}
