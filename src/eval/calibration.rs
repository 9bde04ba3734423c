//! The calibration bench of the robust fit's standard errors (`curvest bench calibration`):
//! how often the analytic value lies within `estimate +- z se` for nominal levels from 50% to
//! 99%, for `H`, `k1` and `k2`, per surface, tessellation and noise level, over seeds.
//!
//! A vertex counts where it has an estimate, standard errors and a ground truth, and lies
//! outside the exclusion mask of the accuracy protocol (2 rings around boundaries and the
//! cone's apex). The interval at nominal level `gamma` is `estimate +- z_gamma se` with
//! `z_gamma = Phi^-1((1 + gamma) / 2)` ([`NOMINAL`], [`Z`]); a calibrated standard error gives
//! an observed share near `gamma` at every level (the reliability plot's diagonal). With `n`
//! independent vertices the share's own standard deviation is `sqrt(gamma (1 - gamma) / n)`;
//! the vertices of one mesh are not independent (neighbours share points), so the spread
//! over seeds is the honest measure of a cell's uncertainty, and the table reports the
//! smallest and largest per-seed share at 95%.

use super::plot::{draw_figure, register_font, Figure, Panel, Series};
use crate::curvature::uncertainty::bias_aware_half_width;
use crate::curvature::{CurvatureEstimator, MEstimation, Surface};
use crate::field::{CurvatureField, PrincipalCurvatures};
use crate::geometry::{MeshGeometry, NormalWeighting};
use crate::synthetic::{tessellate, Noise, SurfaceKind, Tessellation};
use crate::Result;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The nominal coverage levels of the table and the reliability plot.
pub const NOMINAL: [f64; 7] = [0.5, 0.68, 0.8, 0.9, 0.95, 0.98, 0.99];

/// The standard normal quantiles `Phi^-1((1 + gamma) / 2)` of [`NOMINAL`] (to 4 decimals; e.g.
/// Abramowitz and Stegun 1964, table 26.5): the half-widths of the intervals in standard
/// errors.
pub const Z: [f64; 7] = [0.6745, 0.9945, 1.2816, 1.6449, 1.9600, 2.3263, 2.5758];

/// The index of 95% in [`NOMINAL`].
pub const AT_95: usize = 4;

/// The intervals whose coverage is measured, in the order of [`Coverage::inside`]: `H`, `k1`
/// and `k2` by `estimate +- z se`, then by the bias-aware `estimate +- se cv_gamma(B / se)`
/// with the bias bound `B` ([`crate::field::CurvatureUncertainty::bias_mean`], `bias_k`; 0
/// where the vertex has none) and `cv_gamma(t)` the `gamma` quantile of `|N(t, 1)|`
/// ([`crate::curvature::uncertainty::bias_aware_half_width`]).
pub const QUANTITIES: [&str; 6] = ["H", "k1", "k2", "H_biased", "k1_biased", "k2_biased"];

/// The configuration of the calibration bench.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationConfig {
    /// Surfaces (default: the six of [`SurfaceKind::ALL`]).
    pub surfaces: Vec<SurfaceKind>,
    /// Tessellations (default: regular and the irregular half 3-12).
    pub tessellations: Vec<Tessellation>,
    /// Approximate face count of every mesh (default 2,000, the accuracy bench's noise suite).
    pub faces: usize,
    /// Noise levels, fractions of the median edge length (default 0, 1%, 2%, 5%, 10%).
    pub noise_levels: Vec<f64>,
    /// Seeds per noisy cell (a clean cell runs once).
    pub seeds: usize,
    /// The first seed.
    pub base_seed: u64,
    /// Rings excluded around boundaries and the cone's apex (thesis: 2).
    pub exclusion_rings: usize,
    /// The normals the estimator gets.
    pub normal_weighting: NormalWeighting,
}

impl Default for CalibrationConfig {
    fn default() -> Self {
        Self {
            surfaces: SurfaceKind::ALL.to_vec(),
            tessellations: vec![Tessellation::Regular, Tessellation::NonUniform],
            faces: 2000,
            noise_levels: vec![0.0, 0.01, 0.02, 0.05, 0.10],
            seeds: 10,
            base_seed: 1,
            exclusion_rings: 2,
            normal_weighting: NormalWeighting::Hybrid,
        }
    }
}

/// Counts of one mesh (or a sum over meshes): vertices counted and, per quantity of
/// [`QUANTITIES`] and level of [`NOMINAL`], how many intervals hold the truth.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Coverage {
    /// Vertices counted.
    pub vertices: usize,
    /// `inside[q][l]`: vertices whose interval for quantity `q` at level `l` holds the truth.
    pub inside: [[usize; 7]; 6],
}

impl Coverage {
    /// The observed share of quantity `q` at level `l` (`None` without vertices).
    pub fn share(&self, q: usize, l: usize) -> Option<f64> {
        (self.vertices > 0).then(|| self.inside[q][l] as f64 / self.vertices as f64)
    }

    /// Adds another count.
    pub fn add(&mut self, o: &Coverage) {
        self.vertices += o.vertices;
        for q in 0..QUANTITIES.len() {
            for l in 0..NOMINAL.len() {
                self.inside[q][l] += o.inside[q][l];
            }
        }
    }
}

/// The coverage counts of `field` against `truth`, over the vertices not in `exclude`.
pub fn coverage_of(
    field: &CurvatureField,
    truth: &[Option<PrincipalCurvatures>],
    exclude: &[bool],
) -> Coverage {
    let mut out = Coverage::default();
    let Some(unc) = &field.uncertainty else {
        return out;
    };
    for (i, ((v, u), t)) in field.values.iter().zip(unc).zip(truth).enumerate() {
        let (Some(v), Some(u), Some(t)) = (v, u, t) else {
            continue;
        };
        if exclude.get(i).copied().unwrap_or(true) {
            continue;
        }
        out.vertices += 1;
        let (bh, bk) = (u.bias_mean.unwrap_or(0.0), u.bias_k.unwrap_or(0.0));
        let cases = [
            (v.mean() - t.mean(), u.se_mean, 0.0),
            (v.k1 - t.k1, u.se_k1, 0.0),
            (v.k2 - t.k2, u.se_k2, 0.0),
            (v.mean() - t.mean(), u.se_mean, bh),
            (v.k1 - t.k1, u.se_k1, bk),
            (v.k2 - t.k2, u.se_k2, bk),
        ];
        for (q, (err, se, b)) in cases.iter().enumerate() {
            for (l, (z, level)) in Z.iter().zip(NOMINAL).enumerate() {
                let half = if q < 3 {
                    z * se
                } else {
                    bias_aware_half_width(*se, *b, level)
                };
                if err.abs() <= half {
                    out.inside[q][l] += 1;
                }
            }
        }
    }
    out
}

/// One cell of the table: a surface, tessellation and noise level, summed over its seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationCell {
    /// Surface name.
    pub surface: String,
    /// Tessellation name.
    pub tessellation: String,
    /// Noise level.
    pub noise: f64,
    /// Seeds run.
    pub seeds: usize,
    /// The counts summed over seeds.
    pub total: Coverage,
    /// The per-seed share at 95% of each interval of [`QUANTITIES`]: smallest and largest.
    pub range_95: [(f64, f64); 6],
    /// Median over counted vertices and seeds of `|error| / se` of `H` (0.674 when
    /// calibrated and Gaussian).
    pub median_z_h: f64,
}

/// Runs the default robust fit ([`MEstimation::default`]) on every cell of `config`;
/// `progress(done, total)` after each mesh.
pub fn run_calibration(
    config: &CalibrationConfig,
    mut progress: impl FnMut(usize, usize),
) -> Result<Vec<CalibrationCell>> {
    let est = MEstimation::default();
    let seeds_of = |p: f64| if p > 0.0 { config.seeds.max(1) } else { 1 };
    let total: usize = config.surfaces.len()
        * config.tessellations.len()
        * config
            .noise_levels
            .iter()
            .map(|&p| seeds_of(p))
            .sum::<usize>();
    let mut done = 0;
    let mut cells = Vec::new();
    for &kind in &config.surfaces {
        let surface = kind.surface();
        for &t in &config.tessellations {
            for &p in &config.noise_levels {
                let mut sum = Coverage::default();
                let mut range = [(f64::INFINITY, f64::NEG_INFINITY); 6];
                let mut zs = Vec::new();
                let n = seeds_of(p);
                for s in 0..n as u64 {
                    let seed = config.base_seed + s;
                    let clean = tessellate(surface.as_ref(), t, config.faces, seed)?;
                    let m = if p > 0.0 {
                        clean.with_noise(&Noise::new(p, seed)?)?.0
                    } else {
                        clean
                    };
                    let exclude = m.exclusion_mask_rings(config.exclusion_rings);
                    let geom = MeshGeometry::new(&m.mesh, config.normal_weighting);
                    let field = est.estimate(Surface::Mesh(&geom))?;
                    let c = coverage_of(&field, &m.curvature, &exclude);
                    for (q, r) in range.iter_mut().enumerate() {
                        if let Some(x) = c.share(q, AT_95) {
                            r.0 = r.0.min(x);
                            r.1 = r.1.max(x);
                        }
                    }
                    sum.add(&c);
                    zs.extend(z_of_mean(&field, &m.curvature, &exclude));
                    done += 1;
                    progress(done, total);
                }
                let median_z_h = crate::geometry::median_in_place(&mut zs).unwrap_or(f64::NAN);
                cells.push(CalibrationCell {
                    surface: kind.name().to_string(),
                    tessellation: t.name(),
                    noise: p,
                    seeds: n,
                    total: sum,
                    range_95: range,
                    median_z_h,
                });
            }
        }
    }
    Ok(cells)
}

/// `|error of H| / se_mean` over the counted vertices.
fn z_of_mean(
    field: &CurvatureField,
    truth: &[Option<PrincipalCurvatures>],
    exclude: &[bool],
) -> Vec<f64> {
    let Some(unc) = &field.uncertainty else {
        return Vec::new();
    };
    field
        .values
        .iter()
        .zip(unc)
        .zip(truth)
        .zip(exclude)
        .filter_map(|(((v, u), t), &x)| {
            let (v, u, t) = (v.as_ref()?, u.as_ref()?, t.as_ref()?);
            (!x && u.se_mean > 0.0).then(|| (v.mean() - t.mean()).abs() / u.se_mean)
        })
        .collect()
}

/// Writes `calibration.csv` (one row per cell: counts and shares at every level),
/// `calibration.md` (the shares at 95% and the per-seed range) and one reliability plot per
/// quantity (`reliability_H.svg`, ...: nominal level against observed share, a panel per
/// surface, a line per tessellation and noise level) into `dir`. Returns the files written.
pub fn write_calibration(cells: &[CalibrationCell], dir: &Path) -> io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    let csv = dir.join("calibration.csv");
    {
        let mut w = io::BufWriter::new(std::fs::File::create(&csv)?);
        write!(w, "surface,tessellation,noise,seeds,vertices")?;
        for q in QUANTITIES {
            for l in NOMINAL {
                write!(w, ",cover_{q}_{l}")?;
            }
        }
        writeln!(w, ",median_z_H")?;
        for c in cells {
            write!(
                w,
                "{},{},{},{},{}",
                c.surface, c.tessellation, c.noise, c.seeds, c.total.vertices
            )?;
            for q in 0..QUANTITIES.len() {
                for l in 0..NOMINAL.len() {
                    write!(w, ",{:.4}", c.total.share(q, l).unwrap_or(f64::NAN))?;
                }
            }
            writeln!(w, ",{:.3}", c.median_z_h)?;
        }
        w.flush()?;
    }
    files.push(csv);
    let md = dir.join("calibration.md");
    {
        let mut w = io::BufWriter::new(std::fs::File::create(&md)?);
        writeln!(
            w,
            "| surface | tessellation | noise | seeds | vertices | H 95% [seed range] | k1 95% | k2 95% | H 95% with bias bound [seed range] | k1 95% with bound | k2 95% with bound | median \\|dH\\|/se |"
        )?;
        writeln!(w, "|---|---|---|---|---|---|---|---|---|---|---|---|")?;
        for c in cells {
            write!(
                w,
                "| {} | {} | {}% | {} | {} |",
                c.surface,
                c.tessellation,
                c.noise * 100.0,
                c.seeds,
                c.total.vertices
            )?;
            for q in 0..QUANTITIES.len() {
                let share = c.total.share(q, AT_95).unwrap_or(f64::NAN);
                if q % 3 == 0 {
                    let (lo, hi) = c.range_95[q];
                    write!(w, " {share:.3} [{lo:.3}, {hi:.3}] |")?;
                } else {
                    write!(w, " {share:.3} |")?;
                }
            }
            writeln!(w, " {:.2} |", c.median_z_h)?;
        }
        w.flush()?;
    }
    files.push(md);
    let text = register_font().is_some();
    for (q, name) in QUANTITIES.iter().enumerate() {
        let fig = reliability_figure(cells, q, name);
        let path = dir.join(format!("{}.svg", fig.stem));
        {
            let backend = plotters::prelude::SVGBackend::new(&path, (1000, 1100));
            use plotters::prelude::IntoDrawingArea;
            draw_figure(&backend.into_drawing_area(), &fig, text)?;
        }
        files.push(path);
    }
    Ok(files)
}

/// The reliability figure of quantity `q`: a panel per surface, the diagonal and a line per
/// tessellation and noise level.
pub fn reliability_figure(cells: &[CalibrationCell], q: usize, name: &str) -> Figure {
    let mut surfaces: Vec<&str> = Vec::new();
    for c in cells {
        if !surfaces.contains(&c.surface.as_str()) {
            surfaces.push(&c.surface);
        }
    }
    let panels = surfaces
        .iter()
        .map(|s| {
            let mut series = vec![Series {
                name: "nominal".into(),
                points: NOMINAL.iter().map(|&x| (x, x)).collect(),
            }];
            series.extend(cells.iter().filter(|c| c.surface == *s).map(|c| {
                Series {
                    name: format!("{} {}%", c.tessellation, c.noise * 100.0),
                    points: NOMINAL
                        .iter()
                        .enumerate()
                        .filter_map(|(l, &x)| Some((x, c.total.share(q, l)?)))
                        .collect(),
                }
            }));
            Panel {
                title: format!("{s}: coverage of {name}"),
                series,
            }
        })
        .collect();
    Figure {
        stem: format!("reliability_{name}"),
        title: match name.strip_suffix("_biased") {
            Some(base) => format!("Coverage of {base} +- se cv(B / se) (observed against nominal)"),
            None => format!("Coverage of {name} +- z se (observed against nominal)"),
        },
        x_label: "nominal level".into(),
        log_x: false,
        panels,
    }
}
