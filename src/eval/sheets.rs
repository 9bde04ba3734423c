//! Comparison sheets (issue 27): per surface, one picture of every method's mean curvature
//! against noise levels, on one colour scale, so that the bench's numbers can be judged by eye.
//!
//! A sheet has one column per noise level (the noise suite's levels, at most five: the first,
//! the last and evenly spaced ones between) and one row per method, under a first row with the
//! analytic values. Every panel of a column shows the same mesh: the noise suite's regular
//! mesh of the surface with that level's noise and the configuration's first seed, exactly as
//! [`crate::eval::bench_mesh`] builds it, with the configuration's vertex normals. Besides the
//! six analytic surfaces, a sheet of the [`ChamferedBox`] (planar faces meeting at 90 and 135
//! degree creases, about as many faces as the noise suite's meshes) shows what each method
//! does near a crease; its truth is zero inside faces and undefined (grey) on the creases.
//!
//! The colour scale of a sheet is symmetric: `[-m, m]` with `m` the 98th percentile of the
//! analytic `|H|` (the truth's range, so that a noisy method's spikes saturate instead of
//! washing out the others); where the truth is zero everywhere (the box) `m` is the median,
//! over the sheet's estimated panels, of each panel's 98th percentile of `|H|` (so that one
//! method's blow-up does not set the scale for all).

use super::config::{BenchConfig, SuiteKind};
use super::results::Condition;
use super::suites::bench_mesh;
use crate::curvature::{CurvatureEstimator, Surface};
use crate::field::PrincipalCurvatures;
use crate::geometry::{MeshGeometry, TriMesh};
use crate::render::{
    colour::ROBUST_QUANTILE, render, ColourScale, Figure, Geometry, Panel, Quantity, SceneOptions,
    View,
};
use crate::synthetic::{ChamferedBox, Noise};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Options of the sheets: the size of each panel and the view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheetOptions {
    /// Side of each panel in pixels.
    pub panel: usize,
    /// The viewing direction.
    pub view: View,
}

impl Default for SheetOptions {
    /// 144-pixel panels (a sheet of 5 x 5 panels stays under 300 KB), the default view
    /// (azimuth 30, elevation 35).
    fn default() -> Self {
        Self {
            panel: 144,
            view: View::default(),
        }
    }
}

/// The noise levels a sheet shows: all of `levels` if there are at most five, else the
/// first, the last and three evenly spaced between (by index).
pub fn sheet_levels(levels: &[f64]) -> Vec<f64> {
    if levels.len() <= 5 {
        return levels.to_vec();
    }
    let n = levels.len() - 1;
    (0..5).map(|k| levels[(k * n + 2) / 4]).collect()
}

/// One column of a sheet: its mesh and the truth at its vertices.
struct Column {
    level: f64,
    mesh: TriMesh,
    truth: Vec<Option<PrincipalCurvatures>>,
}

/// The chamfered box with about `faces` faces: `n x n x n` cells with `12 n^2 ~ faces`
/// (at least 6), chamfer `n / 3`.
fn chamfered_box(faces: usize) -> Result<ChamferedBox> {
    let n = ((faces as f64 / 12.0).sqrt().round() as usize).max(6);
    ChamferedBox::new(n, n, n, n / 3, 1.0)
}

/// Draws the sheet of `name` from its columns with every method.
fn sheet(
    name: &str,
    columns: &[Column],
    config: &BenchConfig,
    methods: &[Box<dyn CurvatureEstimator>],
    options: &SheetOptions,
) -> Result<crate::render::Image> {
    let mut rows: Vec<(String, Vec<Vec<Option<f64>>>)> = Vec::new();
    rows.push((
        "analytic".into(),
        columns
            .iter()
            .map(|c| {
                c.truth
                    .iter()
                    .map(|p| p.as_ref().and_then(|p| Quantity::Mean.of_curvatures(p)))
                    .collect()
            })
            .collect(),
    ));
    for m in methods {
        let mut per_level = Vec::new();
        for c in columns {
            let g = MeshGeometry::new(&c.mesh, config.normal_weighting);
            // a method that fails on a mesh leaves its panel grey, as the bench counts it
            let values = match m.estimate(Surface::Mesh(&g)) {
                Ok(field) => Quantity::Mean.values(&field),
                Err(_) => vec![None; c.mesh.vertex_count()],
            };
            per_level.push(values);
        }
        rows.push((m.name().to_string(), per_level));
    }
    let truth_scale = ColourScale::robust(
        rows[0].1.iter().flatten().flatten().copied(),
        ROBUST_QUANTILE,
        true,
    );
    let truth_is_flat = rows[0].1.iter().flatten().flatten().all(|&v| v == 0.0);
    let scale = if truth_is_flat {
        let mut m: Vec<f64> = rows[1..]
            .iter()
            .flat_map(|r| r.1.iter())
            .map(|v| ColourScale::robust(v.iter().flatten().copied(), ROBUST_QUANTILE, true).hi)
            .collect();
        if m.is_empty() {
            truth_scale
        } else {
            let mid = m.len() / 2;
            let hi = *m.select_nth_unstable_by(mid, f64::total_cmp).1;
            ColourScale::new(-hi, hi)?
        }
    } else {
        truth_scale
    };
    let scene = SceneOptions::default()
        .with_size(options.panel, options.panel)?
        .with_view(options.view);
    let mut panels = Vec::new();
    for (method, per_level) in &rows {
        for (c, values) in columns.iter().zip(per_level) {
            let geometry = Geometry::Mesh {
                mesh: &c.mesh,
                normals: None,
            };
            panels.push(Panel {
                title: format!("{method}, {}%", super::results::fmt_trim(c.level * 100.0)),
                image: render(geometry, values, &scale, None, &scene)?,
            });
        }
    }
    let faces = columns.first().map_or(0, |c| c.mesh.face_count());
    Figure::new(panels, columns.len(), scale, Quantity::Mean.label())
        .with_heading(format!(
            "{name}: mean curvature, {faces} faces, noise levels x methods"
        ))
        .draw()
}

/// Writes one sheet per surface of `config` and one of the chamfered box, as
/// `sheet-SURFACE.png` in `out`, and returns their paths.
///
/// # Errors
/// An error building a mesh, an invalid panel size, or a file that cannot be written.
pub fn write_sheets(
    config: &BenchConfig,
    methods: &[Box<dyn CurvatureEstimator>],
    out: &Path,
    options: &SheetOptions,
) -> Result<Vec<PathBuf>> {
    let levels = sheet_levels(&config.noise_levels);
    if levels.is_empty() {
        return Err(Error::InvalidParameter {
            name: "noise levels",
            reason: "the sheets need at least one noise level".into(),
        });
    }
    let seed = config.base_seed;
    let mut written = Vec::new();
    for kind in &config.surfaces {
        let columns = levels
            .iter()
            .map(|&noise| {
                let condition = Condition {
                    suite: SuiteKind::Noise,
                    surface: kind.name().to_string(),
                    tessellation: "regular".into(),
                    target_faces: config.noise_faces,
                    noise,
                    reduction: 0.0,
                };
                let m = bench_mesh(config, &condition, seed)?;
                Ok(Column {
                    level: noise,
                    mesh: m.mesh,
                    truth: m.truth,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let img = sheet(kind.name(), &columns, config, methods, options)?;
        let path = out.join(format!("sheet-{}.png", kind.name()));
        img.write_png(&path)?;
        written.push(path);
    }
    let shape = chamfered_box(config.noise_faces)?.mesh()?;
    let columns = levels
        .iter()
        .map(|&noise| {
            let m = if noise > 0.0 {
                shape.with_noise(&Noise::new(noise, seed)?)?.0
            } else {
                shape.clone()
            };
            Ok(Column {
                level: noise,
                mesh: m.synthetic.mesh,
                truth: m.synthetic.curvature,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let img = sheet("chamfered box", &columns, config, methods, options)?;
    let path = out.join("sheet-chamfered-box.png");
    img.write_png(&path)?;
    written.push(path);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curvature::OneRing;
    use crate::render::Image;
    use crate::synthetic::SurfaceKind;

    #[test]
    fn a_sheet_per_surface_and_one_of_the_box() {
        let config = BenchConfig {
            surfaces: vec![SurfaceKind::Sphere],
            noise_levels: vec![0.0, 0.05],
            noise_faces: 200,
            ..BenchConfig::quick()
        };
        let methods: Vec<Box<dyn CurvatureEstimator>> = vec![Box::new(OneRing::default())];
        let out = std::env::temp_dir().join(format!("curvest-sheets-{}", std::process::id()));
        std::fs::create_dir_all(&out).unwrap();
        let options = SheetOptions {
            panel: 48,
            ..Default::default()
        };
        let files = write_sheets(&config, &methods, &out, &options).unwrap();
        assert_eq!(
            files,
            vec![
                out.join("sheet-sphere.png"),
                out.join("sheet-chamfered-box.png")
            ]
        );
        for f in &files {
            let img = Image::from_png(&std::fs::read(f).unwrap()).unwrap();
            // two columns of 48-pixel panels and the bar's strip; a heading row and two rows
            // (analytic, one-ring) of a 14-pixel title row over a 48-pixel panel
            assert!(img.width > 2 * 48, "{}", img.width);
            assert_eq!(img.height, 14 + 2 * (14 + 48));
        }
        std::fs::remove_dir_all(&out).ok();
    }

    #[test]
    fn sheet_levels_keep_the_ends() {
        assert_eq!(sheet_levels(&[0.0, 0.01]), vec![0.0, 0.01]);
        let full: Vec<f64> = (0..=20).map(|k| k as f64 * 0.0025).collect();
        assert_eq!(
            sheet_levels(&full),
            vec![0.0, full[5], full[10], full[15], 0.05]
        );
    }
}
