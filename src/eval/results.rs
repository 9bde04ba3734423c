//! The bench's raw results (one record per mesh and method), their aggregation over seeds, and
//! the CSV writer.

use super::config::SuiteKind;
use super::metrics::{MeshMetrics, Metric};
use crate::geometry::NormalWeighting;
use std::io::{self, Write};

/// One test condition: a surface, a tessellation at a resolution, a noise level and a
/// reduction. Each condition is run once per seed.
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// The suite it belongs to.
    pub suite: SuiteKind,
    /// The surface's name (`sphere`, `torus`, ...).
    pub surface: String,
    /// The tessellation's name (`regular`, ...; `decimated` in the reduced suite).
    pub tessellation: String,
    /// The requested number of faces (of the dense mesh before decimation in the reduced
    /// suite).
    pub target_faces: usize,
    /// Noise level `p`: the per-axis standard deviation of the displacement is
    /// `p x median edge length` (DESIGN.md §1). A fraction: `0.02` is 2%.
    pub noise: f64,
    /// Share of the faces removed by decimation (`0.3` is 30%; 0 without decimation).
    pub reduction: f64,
}

impl Condition {
    /// A label for tables: the varying parameter of the suite.
    pub fn label(&self) -> String {
        match self.suite {
            SuiteKind::Noise => format!("{}%", fmt_trim(self.noise * 100.0)),
            SuiteKind::Tessellation => format!("{} faces", self.target_faces),
            SuiteKind::Reduced => format!("{}% reduced", fmt_trim(self.reduction * 100.0)),
            SuiteKind::Density => {
                format!("{} {}%", self.tessellation, fmt_trim(self.noise * 100.0))
            }
        }
    }
}

/// `x` with up to 2 decimals and no trailing zeros.
pub(crate) fn fmt_trim(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// The metrics of one method on one mesh (one condition, one seed).
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Index into [`BenchResults::conditions`].
    pub condition: usize,
    /// The seed of the mesh (noise and random tessellation).
    pub seed: u64,
    /// Index into [`BenchResults::methods`].
    pub method: usize,
    /// Number of faces of the mesh actually run.
    pub faces: usize,
    /// The errors.
    pub metrics: MeshMetrics,
    /// Wall-clock time of the estimate, in seconds.
    pub seconds: f64,
}

/// Everything a bench run produced.
#[derive(Clone, Debug, Default)]
pub struct BenchResults {
    /// The conditions, in run order.
    pub conditions: Vec<Condition>,
    /// The methods' names, in the order given.
    pub methods: Vec<String>,
    /// One record per condition, seed and method.
    pub records: Vec<Record>,
    /// The vertex-normal weighting every method used.
    pub normal_weighting: NormalWeighting,
    /// The number of seeds per condition requested (a condition whose meshes do not depend on
    /// the seed, such as the noise-free tessellation suite, runs once).
    pub seeds: usize,
    /// Whether this was the quick configuration.
    pub quick: bool,
    /// Exclusion rings around boundary vertices and the cone's apex.
    pub exclusion_rings: usize,
    /// Wall-clock time of the whole run, in seconds.
    pub elapsed_seconds: f64,
    /// Meshes that could not be built or estimated, with the reason (counted, never silent).
    pub failures: Vec<String>,
    /// Remarks on the run (for example a suite skipped because its meshes are not available).
    pub notes: Vec<String>,
}

/// Statistics of one metric of one method under one condition, over the seeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// Index into [`BenchResults::conditions`].
    pub condition: usize,
    /// Index into [`BenchResults::methods`].
    pub method: usize,
    /// The metric.
    pub metric: Metric,
    /// Number of seeds with a value (a seed where the metric is undefined, for example every
    /// evaluated vertex unestimated, is left out).
    pub seeds: usize,
    /// Mean over those seeds; `None` if there is none.
    pub mean: Option<f64>,
    /// Sample standard deviation over those seeds, `sqrt(sum (x - mean)^2 / (n - 1))`; `None`
    /// for fewer than two.
    pub std: Option<f64>,
    /// Smallest value over the seeds.
    pub min: Option<f64>,
    /// Largest value over the seeds.
    pub max: Option<f64>,
    /// Mean number of faces of the meshes.
    pub faces: f64,
}

/// Mean, sample standard deviation, min and max of `x` (two-pass, for accuracy).
pub(crate) fn stats(x: &[f64]) -> (Option<f64>, Option<f64>, Option<f64>, Option<f64>) {
    if x.is_empty() {
        return (None, None, None, None);
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let std = (x.len() > 1).then(|| {
        let ss: f64 = x.iter().map(|v| (v - mean).powi(2)).sum();
        (ss / (n - 1.0)).sqrt()
    });
    let min = x.iter().copied().fold(f64::INFINITY, f64::min);
    let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (Some(mean), std, Some(min), Some(max))
}

impl BenchResults {
    /// The records of one condition and method (one per seed).
    pub fn records_of(&self, condition: usize, method: usize) -> impl Iterator<Item = &Record> {
        self.records
            .iter()
            .filter(move |r| r.condition == condition && r.method == method)
    }

    /// The statistics of `metric` for one condition and method over its seeds.
    pub fn summary(&self, condition: usize, method: usize, metric: Metric) -> Summary {
        let mut values = Vec::new();
        let mut faces = 0.0;
        let mut runs = 0usize;
        for r in self.records_of(condition, method) {
            runs += 1;
            faces += r.faces as f64;
            if let Some(v) = metric.value(&r.metrics) {
                values.push(v);
            }
        }
        let (mean, std, min, max) = stats(&values);
        Summary {
            condition,
            method,
            metric,
            seeds: values.len(),
            mean,
            std,
            min,
            max,
            faces: if runs > 0 { faces / runs as f64 } else { 0.0 },
        }
    }

    /// Every summary: per condition, per method, per metric of [`Metric::ALL`], in that order.
    pub fn summaries(&self) -> Vec<Summary> {
        let mut out = Vec::new();
        for c in 0..self.conditions.len() {
            for m in 0..self.methods.len() {
                if self.records_of(c, m).next().is_none() {
                    continue;
                }
                for metric in Metric::ALL {
                    out.push(self.summary(c, m, metric));
                }
            }
        }
        out
    }

    /// The suites present, in [`SuiteKind::ALL`] order.
    pub fn suites(&self) -> Vec<SuiteKind> {
        SuiteKind::ALL
            .into_iter()
            .filter(|s| self.conditions.iter().any(|c| c.suite == *s))
            .collect()
    }

    /// The CSV header of [`BenchResults::write_csv`].
    pub const CSV_HEADER: &'static str = "suite,surface,tessellation,target_faces,faces,noise,\
        reduction,method,metric,seeds,mean,std,min,max";

    /// Writes one row per surface x condition x method x metric:
    /// `suite,surface,tessellation,target_faces,faces,noise,reduction,method,metric,seeds,mean,
    /// std,min,max`, where `faces` is the mean face count of the meshes run, `noise` and
    /// `reduction` are fractions, `seeds` the number of seeds with a value, and `mean`, `std`
    /// (sample standard deviation), `min`, `max` are over those seeds. Undefined values are
    /// empty fields (never NaN). Numbers are written with 17 significant digits (`{:e}` round
    /// trip).
    pub fn write_csv<W: Write>(&self, mut w: W) -> io::Result<()> {
        writeln!(w, "{}", Self::CSV_HEADER)?;
        let opt = |x: Option<f64>| x.map(|v| format!("{v:e}")).unwrap_or_default();
        for s in self.summaries() {
            let c = &self.conditions[s.condition];
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                c.suite.name(),
                csv_field(&c.surface),
                csv_field(&c.tessellation),
                c.target_faces,
                s.faces,
                c.noise,
                c.reduction,
                csv_field(&self.methods[s.method]),
                s.metric.name(),
                s.seeds,
                opt(s.mean),
                opt(s.std),
                opt(s.min),
                opt(s.max),
            )?;
        }
        Ok(())
    }

    /// Writes every record (one row per condition, seed and method, a column per metric): the
    /// unaggregated data, for reanalysis.
    pub fn write_records_csv<W: Write>(&self, mut w: W) -> io::Result<()> {
        write!(
            w,
            "suite,surface,tessellation,target_faces,noise,reduction,seed,method,faces,seconds"
        )?;
        for m in Metric::ALL {
            write!(w, ",{}", m.name())?;
        }
        writeln!(w)?;
        for r in &self.records {
            let c = &self.conditions[r.condition];
            write!(
                w,
                "{},{},{},{},{},{},{},{},{},{:e}",
                c.suite.name(),
                csv_field(&c.surface),
                csv_field(&c.tessellation),
                c.target_faces,
                c.noise,
                c.reduction,
                r.seed,
                csv_field(&self.methods[r.method]),
                r.faces,
                r.seconds
            )?;
            for m in Metric::ALL {
                match m.value(&r.metrics) {
                    Some(v) => write!(w, ",{v:e}")?,
                    None => write!(w, ",")?,
                }
            }
            writeln!(w)?;
        }
        Ok(())
    }
}

/// Quotes a CSV field if it holds a comma, a quote or a line break (RFC 4180).
pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_known_values() {
        // mean 2, deviations -1, 0, 1: sample variance 2 / 2 = 1
        let (m, s, lo, hi) = stats(&[1.0, 2.0, 3.0]);
        assert_eq!((m, s, lo, hi), (Some(2.0), Some(1.0), Some(1.0), Some(3.0)));
        assert_eq!(stats(&[5.0]).1, None);
        assert_eq!(stats(&[]).0, None);
    }

    #[test]
    fn csv_quoting() {
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("x\"y"), "\"x\"\"y\"");
        assert_eq!(csv_field("plain"), "plain");
    }

    #[test]
    fn label_trims() {
        assert_eq!(fmt_trim(0.25), "0.25");
        assert_eq!(fmt_trim(2.0), "2");
        assert_eq!(fmt_trim(2.5), "2.5");
    }
}
