//! Plots laid out as the thesis's ch. 6 figures: per surface (and tessellation type) a 2x2 grid
//! of panels, RMS error of `k1`, `k2`, `H` and `K` against the suite's parameter, one line per
//! method. Written with plotters as SVG and PNG.
//!
//! Text needs a TrueType font (plotters' `ab_glyph` backend has no built-in one): the first of
//! [`FONT_CANDIDATES`] that exists (or the file named by the `CURVEST_FONT` environment variable)
//! is registered once per process. Without one, plots are drawn as SVG only, without any text,
//! and [`PlotReport::note`] says so (the markdown report then lists the method colours).

use super::config::SuiteKind;
use super::metrics::Metric;
use super::results::BenchResults;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Font files tried in order for the text of PNG and SVG plots.
pub const FONT_CANDIDATES: [&str; 6] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Family name under which the font is registered with plotters.
const FAMILY: &str = "sans-serif";

/// Registers a font with plotters (once per process; plotters keeps a process-wide font table,
/// so the bytes are leaked deliberately, a few hundred kilobytes). Returns the file used, or
/// `None` if no candidate could be read and parsed.
pub fn register_font() -> Option<&'static Path> {
    static FONT: OnceLock<Option<PathBuf>> = OnceLock::new();
    FONT.get_or_init(|| {
        let env = std::env::var_os("CURVEST_FONT").map(PathBuf::from);
        let candidates = env
            .into_iter()
            .chain(FONT_CANDIDATES.iter().map(PathBuf::from));
        for path in candidates {
            let Ok(bytes) = std::fs::read(&path) else {
                continue;
            };
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font(FAMILY, FontStyle::Normal, bytes).is_ok() {
                return Some(path);
            }
        }
        None
    })
    .as_deref()
}

/// One line of a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend entry (the method's name).
    pub name: String,
    /// `(x, y)` points in increasing `x`.
    pub points: Vec<(f64, f64)>,
}

/// One panel: a title and its lines.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// The panel's caption (`RMS k1`, ...).
    pub title: String,
    /// Lines, one per method, in method order (the colours follow the order).
    pub series: Vec<Series>,
}

/// A figure: a grid of panels sharing the x axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// File name without extension.
    pub stem: String,
    /// Caption over the grid.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Whether the x axis is logarithmic (resolution in faces).
    pub log_x: bool,
    /// The panels, drawn row by row in a 2-column grid.
    pub panels: Vec<Panel>,
}

/// What [`write_plots`] wrote.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlotReport {
    /// Files written.
    pub files: Vec<PathBuf>,
    /// The font used for text, if any.
    pub font: Option<PathBuf>,
    /// A remark for the report (for example the missing font).
    pub note: Option<String>,
}

/// Colour of the `i`-th method: a fixed palette of eight well-separated colours, then
/// plotters' 99-colour palette.
pub fn method_colour(i: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    if i < C.len() {
        C[i]
    } else {
        let c = Palette99::pick(i).to_rgba();
        RGBColor(c.0, c.1, c.2)
    }
}

fn to_io<E: std::fmt::Display>(e: E) -> io::Error {
    io::Error::other(e.to_string())
}

/// The x coordinate of a condition in its suite's plots: noise in percent, faces (the mean
/// face count of the meshes run), or reduction in percent.
fn x_of(results: &BenchResults, suite: SuiteKind, c: usize) -> f64 {
    let cond = &results.conditions[c];
    match suite {
        SuiteKind::Noise | SuiteKind::Density => cond.noise * 100.0,
        SuiteKind::Tessellation => {
            let s = results.summary(c, 0, Metric::Vertices);
            if s.faces > 0.0 {
                s.faces
            } else {
                cond.target_faces as f64
            }
        }
        SuiteKind::Reduced => cond.reduction * 100.0,
    }
}

/// The thesis-style figures of a result set: for the noise and reduced suites one figure per
/// surface; for the tessellation suite one per tessellation type and surface. Each has the
/// four RMS panels with a line per method (mean over seeds). The noise figures span the
/// thesis's 0-5%; when there are higher levels, a second figure per surface
/// (`noise_SURFACE_extended`) spans them all.
pub fn figures(results: &BenchResults) -> Vec<Figure> {
    let mut out = Vec::new();
    for suite in results.suites() {
        // groups: (surface, tessellation) in first-appearance order
        let mut groups: Vec<(String, String)> = Vec::new();
        for c in results.conditions.iter().filter(|c| c.suite == suite) {
            let key = (c.surface.clone(), c.tessellation.clone());
            if !groups.contains(&key) {
                groups.push(key);
            }
        }
        for (surface, tess) in groups {
            let all: Vec<usize> = (0..results.conditions.len())
                .filter(|&i| {
                    let c = &results.conditions[i];
                    c.suite == suite && c.surface == surface && c.tessellation == tess
                })
                .collect();
            // the noise figures keep the thesis's 0-5% range; the extra levels (10%, 20%) get
            // a second figure over the whole range
            let thesis: Vec<usize> = all
                .iter()
                .copied()
                .filter(|&c| results.conditions[c].noise <= THESIS_MAX_NOISE + 1e-12)
                .collect();
            let mut sets = vec![(all.clone(), "")];
            if suite == SuiteKind::Noise && thesis.len() < all.len() && !thesis.is_empty() {
                sets = vec![(thesis, ""), (all, "_extended")];
            }
            for (conds, suffix) in sets {
                out.push(figure(results, suite, &surface, &tess, &conds, suffix));
            }
        }
    }
    out
}

/// The largest noise level of the thesis's plots (5%).
const THESIS_MAX_NOISE: f64 = 0.05;

/// One figure of `conds` (conditions of one suite, surface and tessellation).
fn figure(
    results: &BenchResults,
    suite: SuiteKind,
    surface: &str,
    tess: &str,
    conds: &[usize],
    suffix: &str,
) -> Figure {
    let panels = Metric::RMS
        .iter()
        .map(|&metric| Panel {
            title: metric.label().to_string(),
            series: (0..results.methods.len())
                .map(|m| {
                    let mut points: Vec<(f64, f64)> = conds
                        .iter()
                        .filter_map(|&c| {
                            let y = results.summary(c, m, metric).mean?;
                            Some((x_of(results, suite, c), y))
                        })
                        .collect();
                    points.sort_by(|a, b| a.0.total_cmp(&b.0));
                    Series {
                        name: results.methods[m].clone(),
                        points,
                    }
                })
                .collect(),
        })
        .collect();
    let (stem, title, x_label, log_x) = match suite {
        SuiteKind::Noise => (
            format!("noise_{surface}{suffix}"),
            format!("{surface}: RMS error against noise ({tess} tessellation)"),
            "noise (% of median edge length)".to_string(),
            false,
        ),
        SuiteKind::Tessellation => (
            format!("tessellation_{tess}_{surface}{suffix}"),
            format!("{surface}: RMS error against resolution ({tess} tessellation)"),
            "faces".to_string(),
            true,
        ),
        SuiteKind::Density => (
            format!("density_{tess}_{surface}{suffix}"),
            format!("{surface}: RMS error against noise ({tess} tessellation)"),
            "noise (% of median edge length)".to_string(),
            false,
        ),
        SuiteKind::Reduced => (
            format!("reduced_{surface}{suffix}"),
            format!(
                "{surface}: RMS error of decimated meshes with {}% noise",
                super::results::fmt_trim(
                    conds.first().map_or(0.0, |&c| results.conditions[c].noise) * 100.0
                )
            ),
            "reduction (% of faces removed)".to_string(),
            false,
        ),
    };
    Figure {
        stem,
        title,
        x_label,
        log_x,
        panels,
    }
}

/// Writes every figure of `results` into `dir` as `STEM.svg` and (with a font) `STEM.png`.
pub fn write_plots(results: &BenchResults, dir: &Path) -> io::Result<PlotReport> {
    std::fs::create_dir_all(dir)?;
    let font = register_font().map(Path::to_path_buf);
    let mut report = PlotReport {
        font: font.clone(),
        ..Default::default()
    };
    if font.is_none() {
        report.note = Some(
            "no TrueType font found (tried CURVEST_FONT and the usual system paths): plots are \
             SVG only and carry no text; the method colours are listed in the summary"
                .into(),
        );
    }
    for fig in figures(results) {
        let svg = dir.join(format!("{}.svg", fig.stem));
        draw_figure(
            &SVGBackend::new(&svg, (1200, 900)).into_drawing_area(),
            &fig,
            font.is_some(),
        )?;
        report.files.push(svg);
        if font.is_some() {
            let png = dir.join(format!("{}.png", fig.stem));
            draw_figure(
                &BitMapBackend::new(&png, (1200, 900)).into_drawing_area(),
                &fig,
                true,
            )?;
            report.files.push(png);
        }
    }
    Ok(report)
}

/// Draws one figure on a drawing area (any backend).
pub fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    text: bool,
) -> io::Result<()> {
    root.fill(&WHITE).map_err(to_io)?;
    let area = if text {
        root.titled(&fig.title, (FAMILY, 24)).map_err(to_io)?
    } else {
        root.clone()
    };
    let rows = fig.panels.len().div_ceil(2).max(1);
    let cells = area.split_evenly((rows, 2));
    for (panel, cell) in fig.panels.iter().zip(cells.iter()) {
        draw_panel(cell, panel, &fig.x_label, fig.log_x, text)?;
    }
    root.present().map_err(to_io)?;
    Ok(())
}

/// A compact tick label: plain decimals between 0.01 and 1000, scientific otherwise.
fn tick_label(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if (0.01..1000.0).contains(&a) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.2e}")
    }
}

/// The data range of a panel, padded so that flat lines stay visible.
fn ranges(panel: &Panel, log_x: bool) -> ((f64, f64), (f64, f64)) {
    let pts = || panel.series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    let mut ymin = f64::INFINITY;
    for &(x, y) in pts() {
        if log_x && x <= 0.0 {
            continue;
        }
        x0 = x0.min(x);
        x1 = x1.max(x);
        if y.is_finite() {
            y1 = y1.max(y);
            if y > 0.0 {
                ymin = ymin.min(y);
            }
        }
    }
    if !(x0.is_finite() && x1.is_finite()) {
        (x0, x1) = if log_x { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    if x1 <= x0 {
        if log_x {
            (x0, x1) = (x0 / 2.0, x1 * 2.0);
        } else {
            (x0, x1) = (x0 - 0.5, x1 + 0.5);
        }
    }
    // The y axis is logarithmic (errors span many decades between methods; a linear axis is
    // decided by the worst method alone). Six decades below the largest value are shown; smaller
    // values (exact methods, at rounding level) are drawn on the floor.
    let y1 = if y1 > 0.0 && y1.is_finite() { y1 } else { 1.0 };
    let y0 = if ymin.is_finite() {
        ymin.max(y1 * 1e-6)
    } else {
        y1 * 1e-6
    };
    ((x0, x1), (y0 / 1.5, y1 * 1.5))
}

fn draw_panel<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x_label: &str,
    log_x: bool,
    text: bool,
) -> io::Result<()> {
    let ((x0, x1), (y0, y1)) = ranges(panel, log_x);
    let mut builder = ChartBuilder::on(cell);
    builder.margin(12);
    if text {
        builder
            .caption(&panel.title, (FAMILY, 18))
            .x_label_area_size(40)
            .y_label_area_size(70);
    } else {
        builder.x_label_area_size(0).y_label_area_size(0);
    }
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            let x_fmt = |v: &f64| {
                if log_x {
                    format!("{v:.0}")
                } else {
                    tick_label(*v)
                }
            };
            let y_fmt = |v: &f64| tick_label(*v);
            {
                let mut mesh = chart.configure_mesh();
                if text {
                    mesh.x_desc(x_label)
                        .y_desc(&panel.title)
                        .label_style((FAMILY, 13))
                        .x_label_formatter(&x_fmt)
                        .y_label_formatter(&y_fmt);
                } else {
                    mesh.disable_x_axis().disable_y_axis();
                }
                mesh.draw().map_err(to_io)?;
            }
            for (i, s) in panel.series.iter().enumerate() {
                let colour = method_colour(i);
                let pts: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|&(x, y)| (!log_x || x > 0.0) && y.is_finite())
                    .map(|(x, y)| (x, y.max(y0)))
                    .collect();
                let line = chart
                    .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                    .map_err(to_io)?;
                if text {
                    line.label(s.name.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                }
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                    .map_err(to_io)?;
            }
            if text {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .label_font((FAMILY, 13))
                    // errors grow with noise (upper left free) and fall with resolution (upper
                    // right free)
                    .position(if log_x {
                        SeriesLabelPosition::UpperRight
                    } else {
                        SeriesLabelPosition::UpperLeft
                    })
                    .draw()
                    .map_err(to_io)?;
            }
        }};
    }
    if log_x {
        body!(builder
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(to_io)?);
    } else {
        body!(builder
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(to_io)?);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig(log_x: bool) -> Figure {
        Figure {
            stem: "t".into(),
            title: "test figure".into(),
            x_label: "x".into(),
            log_x,
            panels: (0..4)
                .map(|k| Panel {
                    title: format!("panel {k}"),
                    series: vec![
                        Series {
                            name: "a".into(),
                            points: vec![(200.0, 1.0), (800.0, 0.5), (3200.0, 0.25)],
                        },
                        Series {
                            name: "b".into(),
                            points: vec![(200.0, 0.0), (800.0, 0.0)],
                        },
                    ],
                })
                .collect(),
        }
    }

    #[test]
    fn draws_svg_with_and_without_text() {
        // text needs a font; draw without it in any case, and with it when the machine has one
        for log_x in [false, true] {
            let mut buf = String::new();
            draw_figure(
                &SVGBackend::with_string(&mut buf, (600, 450)).into_drawing_area(),
                &fig(log_x),
                false,
            )
            .unwrap();
            assert!(buf.contains("<svg") && buf.contains("polyline"));
            assert!(!buf.contains("<text"));
            if register_font().is_some() {
                let mut buf = String::new();
                draw_figure(
                    &SVGBackend::with_string(&mut buf, (600, 450)).into_drawing_area(),
                    &fig(log_x),
                    true,
                )
                .unwrap();
                assert!(buf.contains("test figure") && buf.contains("panel 3"));
            }
        }
    }

    #[test]
    fn ranges_are_padded() {
        let mut f = fig(false);
        f.panels[0].series = vec![Series {
            name: "flat".into(),
            points: vec![(1.0, 0.0)],
        }];
        let ((x0, x1), (y0, y1)) = ranges(&f.panels[0], false);
        assert!(x0 < 1.0 && x1 > 1.0 && y0 > 0.0 && y1 > y0);
    }
}
