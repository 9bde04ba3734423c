//! The markdown summary of a bench run, and writing every output into a directory.

use super::metrics::{Metric, DIRECTION_GAP};
use super::plot::{method_colour, write_plots, PlotReport};
use super::results::{fmt_trim, BenchResults};
use super::Oracle;
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

/// Writes the markdown summary.
///
/// A header states the protocol (seeds, normal weighting, exclusions, how unestimated vertices
/// are treated, the direction threshold); then, per suite and per surface (and tessellation
/// type), a table with a row per condition: the method with the lowest mean RMS error of `H`,
/// that error, and each method's mean RMS `H` divided by the best one (1.00 for the best), with
/// the mean face and evaluated-vertex counts (a `-` where no vertex could be evaluated). The
/// oracle, if present, is a check of the bench, not a competitor: it is left out of the "best"
/// and listed in its own column. Then the unestimated-vertex counts and the time per method.
pub fn markdown_summary(results: &BenchResults, plots: Option<&PlotReport>) -> String {
    let mut s = String::new();
    let oracle = results.methods.iter().position(|m| m == Oracle::NAME);
    let competitors: Vec<usize> = (0..results.methods.len())
        .filter(|&m| Some(m) != oracle)
        .collect();
    let _ = writeln!(s, "# curvest accuracy bench\n");
    let _ = writeln!(
        s,
        "Configuration: {}; {} seed(s) per noisy condition (noise-free conditions run once); \
         vertex normals: **{}** weighting, computed once per mesh and shared by every method; \
         run time {:.1} s.\n",
        if results.quick { "quick" } else { "full" },
        results.seeds,
        results.normal_weighting.name(),
        results.elapsed_seconds
    );
    let _ = writeln!(
        s,
        "Errors are measured against the analytic values at each vertex's surface parameters \
         (the unperturbed point), over the *evaluated* vertices: those farther than {} edges \
         from every boundary vertex and from the cone's apex. Evaluated vertices that a method \
         leaves unestimated are counted (table below) and **excluded from the RMS errors**. \
         The angular error of d1 (modulo 180 degrees) is averaged where |k1 - k2| > {} x max |k|, \
         the maximum taken over the analytic values of the mesh's evaluated vertices. Each value \
         is the mean over seeds; the CSV also has the standard deviation over seeds.\n",
        results.exclusion_rings, DIRECTION_GAP
    );
    for n in &results.notes {
        let _ = writeln!(s, "Note: {n}.\n");
    }
    if !results.failures.is_empty() {
        let _ = writeln!(s, "**{} failure(s)**:\n", results.failures.len());
        for f in &results.failures {
            let _ = writeln!(s, "- {f}");
        }
        let _ = writeln!(s);
    }
    if let Some(note) = plots.and_then(|p| p.note.as_ref()) {
        let _ = writeln!(s, "Note on plots: {note}.\n");
        let _ = writeln!(s, "| method | colour |\n|---|---|");
        for (i, m) in results.methods.iter().enumerate() {
            let c = method_colour(i);
            let _ = writeln!(s, "| {m} | #{:02x}{:02x}{:02x} |", c.0, c.1, c.2);
        }
        let _ = writeln!(s);
    }

    for suite in results.suites() {
        let _ = writeln!(s, "## {}\n", suite.title());
        let mut groups: Vec<(String, String)> = Vec::new();
        for c in results.conditions.iter().filter(|c| c.suite == suite) {
            let key = (c.surface.clone(), c.tessellation.clone());
            if !groups.contains(&key) {
                groups.push(key);
            }
        }
        for (surface, tess) in groups {
            let _ = writeln!(s, "### {surface}, {tess} tessellation\n");
            let _ = write!(
                s,
                "| condition | faces | evaluated | best (RMS H) | RMS H of best |"
            );
            for &m in &competitors {
                let _ = write!(s, " {} / best |", results.methods[m]);
            }
            if oracle.is_some() {
                let _ = write!(s, " oracle RMS H |");
            }
            let _ = writeln!(s);
            let _ = write!(s, "|---|---:|---:|---|---:|");
            for _ in &competitors {
                let _ = write!(s, "---:|");
            }
            if oracle.is_some() {
                let _ = write!(s, "---:|");
            }
            let _ = writeln!(s);
            for c in 0..results.conditions.len() {
                let cond = &results.conditions[c];
                if cond.suite != suite || cond.surface != surface || cond.tessellation != tess {
                    continue;
                }
                let rms: Vec<Option<f64>> = (0..results.methods.len())
                    .map(|m| results.summary(c, m, Metric::RmsH).mean)
                    .collect();
                let faces = results
                    .records
                    .iter()
                    .find(|r| r.condition == c)
                    .map(|_| results.summary(c, 0, Metric::Vertices).faces)
                    .unwrap_or(0.0);
                let best = competitors
                    .iter()
                    .filter_map(|&m| rms[m].map(|v| (m, v)))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                let evaluated = results.summary(c, 0, Metric::Evaluated).mean.unwrap_or(0.0);
                let _ = write!(s, "| {} | {:.0} | {:.0} |", cond.label(), faces, evaluated);
                match best {
                    Some((bm, bv)) => {
                        let _ = write!(s, " {} | {:.4e} |", results.methods[bm], bv);
                    }
                    None => {
                        let _ = write!(s, " - | - |");
                    }
                }
                for &m in &competitors {
                    let cell = match (rms[m], best) {
                        (Some(v), Some((_, b))) if b > 0.0 => format!("{:.2}", v / b),
                        (Some(0.0), Some(_)) => "1.00".to_string(),
                        (Some(_), Some(_)) => "inf".to_string(),
                        _ => "-".to_string(),
                    };
                    let _ = write!(s, " {cell} |");
                }
                if let Some(o) = oracle {
                    let cell = rms[o].map(|v| format!("{v:.1e}")).unwrap_or("-".into());
                    let _ = write!(s, " {cell} |");
                }
                let _ = writeln!(s);
            }
            let _ = writeln!(s);
        }
        // unestimated vertices and time per method over the suite
        let _ = writeln!(
            s,
            "Unestimated evaluated vertices (summed over conditions and seeds) and estimation \
             time in this suite:\n"
        );
        let _ = writeln!(
            s,
            "| method | unestimated | evaluated | share | time (s) |\n|---|---:|---:|---:|---:|"
        );
        for (m, name) in results.methods.iter().enumerate() {
            let (mut un, mut ev, mut t) = (0usize, 0usize, 0.0f64);
            for r in results
                .records
                .iter()
                .filter(|r| r.method == m && results.conditions[r.condition].suite == suite)
            {
                un += r.metrics.unestimated;
                ev += r.metrics.evaluated;
                t += r.seconds;
            }
            let share = if ev > 0 {
                format!("{}%", fmt_trim(100.0 * un as f64 / ev as f64))
            } else {
                "-".into()
            };
            let _ = writeln!(s, "| {name} | {un} | {ev} | {share} | {t:.2} |");
        }
        let _ = writeln!(s);
    }
    if let Some(p) = plots {
        let figs: Vec<String> = p
            .files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == "svg"))
            .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect();
        if !figs.is_empty() {
            let _ = writeln!(s, "## Plots\n");
            for f in figs {
                let _ = writeln!(s, "- [{f}](plots/{f})");
            }
        }
    }
    s
}

/// The files [`write_all`] wrote.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WrittenFiles {
    /// `summary.csv`: a row per surface x condition x method x metric (mean and standard
    /// deviation over seeds).
    pub summary_csv: PathBuf,
    /// `records.csv`: a row per mesh (condition and seed) and method.
    pub records_csv: PathBuf,
    /// `summary.md`: the markdown summary.
    pub markdown: PathBuf,
    /// The plots under `plots/`.
    pub plots: PlotReport,
}

/// Writes every output of a run into `dir` (created if needed): `summary.csv`, `records.csv`,
/// `summary.md` and `plots/*.svg`, `plots/*.png`.
pub fn write_all(results: &BenchResults, dir: &Path) -> io::Result<WrittenFiles> {
    std::fs::create_dir_all(dir)?;
    let summary_csv = dir.join("summary.csv");
    let mut w = io::BufWriter::new(std::fs::File::create(&summary_csv)?);
    results.write_csv(&mut w)?;
    io::Write::flush(&mut w)?;
    let records_csv = dir.join("records.csv");
    let mut w = io::BufWriter::new(std::fs::File::create(&records_csv)?);
    results.write_records_csv(&mut w)?;
    io::Write::flush(&mut w)?;
    let plots = write_plots(results, &dir.join("plots"))?;
    let markdown = dir.join("summary.md");
    std::fs::write(&markdown, markdown_summary(results, Some(&plots)))?;
    Ok(WrittenFiles {
        summary_csv,
        records_csv,
        markdown,
        plots,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{Condition, MeshMetrics, Record, SuiteKind};

    /// Two methods on two noise levels, two seeds: method `b` has twice `a`'s RMS H.
    fn fake() -> BenchResults {
        let mut r = BenchResults {
            methods: vec!["a".into(), "b".into(), Oracle::NAME.into()],
            seeds: 2,
            exclusion_rings: 2,
            ..Default::default()
        };
        for (c, noise) in [0.0, 0.01].into_iter().enumerate() {
            r.conditions.push(Condition {
                suite: SuiteKind::Noise,
                surface: "sphere".into(),
                tessellation: "regular".into(),
                target_faces: 100,
                noise,
                reduction: 0.0,
            });
            for seed in 0..2u64 {
                for m in 0..3 {
                    let h = [1.0, 2.0, 0.0][m] * (1.0 + c as f64) * (1.0 + seed as f64);
                    r.records.push(Record {
                        condition: c,
                        seed,
                        method: m,
                        faces: 100,
                        metrics: MeshMetrics {
                            vertices: 60,
                            evaluated: 50,
                            unestimated: m,
                            rms_h: Some(h),
                            rms_k1: Some(h),
                            rms_k2: Some(h),
                            rms_k: Some(h),
                            ..Default::default()
                        },
                        seconds: 0.0,
                    });
                }
            }
        }
        r
    }

    #[test]
    fn markdown_names_the_best_and_the_ratios() {
        let md = markdown_summary(&fake(), None);
        // condition 0: a has mean RMS H (1 + 2) / 2 = 1.5, b 3.0: best a, ratio 2.00
        assert!(
            md.contains("| 0% | 100 | 50 | a | 1.5000e0 | 1.00 | 2.00 | 0.0e0 |"),
            "{md}"
        );
        assert!(
            md.contains("| 1% | 100 | 50 | a | 3.0000e0 | 1.00 | 2.00 | 0.0e0 |"),
            "{md}"
        );
        // unestimated: method b has 1 per record, 4 records of 50 evaluated vertices
        assert!(md.contains("| b | 4 | 200 | 2% |"), "{md}");
        assert!(md.contains("excluded from the RMS errors"));
    }

    #[test]
    fn csv_has_a_row_per_condition_method_and_metric() {
        let r = fake();
        let mut buf = Vec::new();
        r.write_csv(&mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], BenchResults::CSV_HEADER);
        assert_eq!(lines.len(), 1 + 2 * 3 * Metric::ALL.len());
        // a's RMS H at 1% noise: values 2 and 4: mean 3, sample std sqrt(2)
        let row = lines
            .iter()
            .find(|l| l.contains(",0.01,0,a,rms_H,"))
            .unwrap();
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[9], "2");
        assert_eq!(f[10].parse::<f64>().unwrap(), 3.0);
        assert!((f[11].parse::<f64>().unwrap() - 2f64.sqrt()).abs() < 1e-15);
        assert!(!text.contains("NaN") && !text.contains("inf"));
    }

    #[test]
    fn write_all_writes_every_file() {
        let dir = std::env::temp_dir().join(format!("curvest-eval-{}", std::process::id()));
        let w = write_all(&fake(), &dir).unwrap();
        assert!(w.summary_csv.exists() && w.records_csv.exists() && w.markdown.exists());
        let svg = w
            .plots
            .files
            .iter()
            .filter(|f| f.extension().unwrap() == "svg");
        assert_eq!(svg.count(), 1); // one surface in one suite
        if w.plots.font.is_some() {
            assert!(dir.join("plots/noise_sphere.png").exists());
        }
        if std::env::var_os("CURVEST_KEEP").is_none() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
}
