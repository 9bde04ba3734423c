//! What the bench runs: suites, levels, seeds, mesh sizes; parsed from the command line's
//! strings.

use crate::geometry::NormalWeighting;
use crate::synthetic::{SurfaceKind, Tessellation};
use crate::{Error, Result};

/// The suites: the three of the protocol (DESIGN.md §5, thesis §6.1-6.3) and the density suite.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SuiteKind {
    /// Regular tessellations with noise from 0 to 5% (thesis §6.1), plus 10% and 20%.
    Noise,
    /// Noise-free irregular tessellations from about 200 to 25,000 faces (thesis §6.2).
    Tessellation,
    /// Decimated (irregular, coarse) meshes with 2% noise (thesis §6.3).
    Reduced,
    /// Sampling density that varies against the noise: polar tessellations (whose rings near
    /// the pole are many times denser than the median edge) and half-refined meshes, with
    /// noise from 0.5% to 10% of the median edge, so that near the pole the noise exceeds the
    /// local spacing. Not in the thesis.
    Density,
}

impl SuiteKind {
    /// Every suite, in run order.
    pub const ALL: [SuiteKind; 4] = [
        SuiteKind::Noise,
        SuiteKind::Tessellation,
        SuiteKind::Reduced,
        SuiteKind::Density,
    ];

    /// The name on the command line and in the outputs.
    pub fn name(self) -> &'static str {
        match self {
            SuiteKind::Noise => "noise",
            SuiteKind::Tessellation => "tessellation",
            SuiteKind::Reduced => "reduced",
            SuiteKind::Density => "density",
        }
    }

    /// A title for reports.
    pub fn title(self) -> &'static str {
        match self {
            SuiteKind::Noise => "Noisy regular tessellations (thesis §6.1)",
            SuiteKind::Tessellation => "Irregular noise-free tessellations (thesis §6.2)",
            SuiteKind::Reduced => "Decimated meshes with 2% noise (thesis §6.3)",
            SuiteKind::Density => "Sampling density against noise: polar and half-refined meshes",
        }
    }

    /// Parses one suite name.
    pub fn parse(s: &str) -> Result<SuiteKind> {
        SuiteKind::ALL
            .into_iter()
            .find(|k| k.name() == s.trim())
            .ok_or_else(|| Error::InvalidParameter {
                name: "suite",
                reason: format!(
                    "unknown suite `{s}` (expected noise, tessellation, reduced, density or all)"
                ),
            })
    }
}

/// Parses the `--suite` value: `noise`, `tessellation`, `reduced`, `density`, `all`, or a comma-separated
/// list of them (duplicates removed, run order kept as in [`SuiteKind::ALL`]).
///
/// ```
/// use curvest::eval::{parse_suites, SuiteKind};
/// assert_eq!(parse_suites("all").unwrap().len(), 4);
/// assert_eq!(parse_suites("reduced,noise").unwrap(), vec![SuiteKind::Noise, SuiteKind::Reduced]);
/// assert!(parse_suites("bogus").is_err());
/// ```
pub fn parse_suites(s: &str) -> Result<Vec<SuiteKind>> {
    let mut out = Vec::new();
    for part in s.split(',') {
        if part.trim() == "all" {
            out.extend(SuiteKind::ALL);
        } else {
            out.push(SuiteKind::parse(part)?);
        }
    }
    out.sort();
    out.dedup();
    Ok(out)
}

/// The `--methods` value parsed: estimator names for the caller's registry, and whether the
/// [`crate::eval::Oracle`] (which the runner builds per mesh) was asked for.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct MethodList {
    /// Names in the order given, without `oracle` and without duplicates.
    pub names: Vec<String>,
    /// Whether `oracle` was in the list.
    pub oracle: bool,
}

/// Parses a comma-separated method list (`one-ring,m-estimation,oracle`). Names are trimmed;
/// duplicates are dropped; `oracle` sets [`MethodList::oracle`]. Errors on an empty list or an
/// empty name. Whether a name is known is the registry's business.
///
/// ```
/// use curvest::eval::parse_method_list;
/// let m = parse_method_list("one-ring, oracle,one-ring").unwrap();
/// assert_eq!(m.names, vec!["one-ring".to_string()]);
/// assert!(m.oracle);
/// assert!(parse_method_list("a,,b").is_err());
/// ```
pub fn parse_method_list(s: &str) -> Result<MethodList> {
    let mut out = MethodList::default();
    for part in s.split(',') {
        let name = part.trim();
        if name.is_empty() {
            return Err(Error::InvalidParameter {
                name: "methods",
                reason: format!("empty method name in `{s}`"),
            });
        }
        if name == super::Oracle::NAME {
            out.oracle = true;
        } else if !out.names.iter().any(|n| n == name) {
            out.names.push(name.to_string());
        }
    }
    Ok(out)
}

/// The bench's configuration. [`BenchConfig::full`] (the default) is the protocol of DESIGN.md
/// §5; [`BenchConfig::quick`] a smaller version for a smoke run. Fields are public plain data;
/// the `with_*` setters validate.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchConfig {
    /// Suites to run, in order.
    pub suites: Vec<SuiteKind>,
    /// Surfaces (default: the six of [`SurfaceKind::ALL`]).
    pub surfaces: Vec<SurfaceKind>,
    /// Seeds per condition (the thesis used 100; default 10). Conditions whose meshes do not
    /// depend on the seed (the noise-free tessellation suite) run once.
    pub seeds: usize,
    /// The first seed; seed `s` of a condition is `base_seed + s`.
    pub base_seed: u64,
    /// Whether this is the quick configuration (recorded in the reports).
    pub quick: bool,
    /// Noise levels of the noise suite, as fractions of the median edge length.
    pub noise_levels: Vec<f64>,
    /// Approximate face count of the regular meshes of the noise suite.
    pub noise_faces: usize,
    /// Tessellation types of the tessellation suite (default: the four irregular types of
    /// thesis §6.2, [`Tessellation::IRREGULAR`]).
    pub tessellations: Vec<Tessellation>,
    /// Approximate face counts of the tessellation suite.
    pub tessellation_faces: Vec<usize>,
    /// Approximate face count of the dense regular mesh that the reduced suite decimates (a
    /// reduction `r` leaves about `reduced_faces (1 - r)` faces).
    pub reduced_faces: usize,
    /// Shares of faces removed in the reduced suite (`0.3` removes 30%), in `[0, 0.99]`.
    pub reductions: Vec<f64>,
    /// Noise level of the reduced suite (thesis §6.3: 2%).
    pub reduced_noise: f64,
    /// Tessellations of the density suite ([`Tessellation::PolarDistortion`] and
    /// [`Tessellation::HalfRefined`]).
    pub density_tessellations: Vec<Tessellation>,
    /// Noise levels of the density suite, as fractions of the median edge length.
    pub density_levels: Vec<f64>,
    /// Approximate face count of the density suite's meshes.
    pub density_faces: usize,
    /// The vertex normals every method gets (computed once per mesh).
    pub normal_weighting: NormalWeighting,
    /// Rings around boundary vertices and the cone's apex excluded from the errors (thesis: 2).
    pub exclusion_rings: usize,
    /// Whether to add the [`crate::eval::Oracle`] (analytic values) as a method.
    pub oracle: bool,
}

impl Default for BenchConfig {
    fn default() -> Self {
        Self::full()
    }
}

/// `0, 0.25%, .., 5%` as fractions, computed as `i / 400` so that every level is the double
/// nearest to its decimal value.
fn thesis_noise_levels() -> Vec<f64> {
    (0..=20).map(|i| i as f64 / 400.0).collect()
}

impl BenchConfig {
    /// The protocol of DESIGN.md §5: every suite on the six surfaces; noise 0 to 5% in 0.25%
    /// steps plus 10% and 20% on regular meshes of about 2,000 faces, 10 seeds; the four
    /// irregular tessellations from 200 to 25,000 faces; the reduced suite at 30% to 90%
    /// reduction of about 8,000 faces with 2% noise; the density suite's polar and half-refined
    /// meshes of about 5,000 faces at 0.5% to 10% noise; hybrid normals; 2 exclusion rings.
    /// The sizes keep the full run with every method near 25 minutes on 2 cores
    /// (docs/accuracy-bench.md).
    pub fn full() -> Self {
        let mut noise_levels = thesis_noise_levels();
        noise_levels.extend([0.10, 0.20]);
        Self {
            suites: SuiteKind::ALL.to_vec(),
            surfaces: SurfaceKind::ALL.to_vec(),
            seeds: 10,
            base_seed: 1,
            quick: false,
            noise_levels,
            noise_faces: 2000,
            tessellations: Tessellation::IRREGULAR.to_vec(),
            tessellation_faces: vec![200, 450, 1000, 2300, 5000, 11000, 25000],
            reduced_faces: 8000,
            reductions: vec![0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9],
            reduced_noise: 0.02,
            density_tessellations: vec![Tessellation::PolarDistortion, Tessellation::HalfRefined],
            density_levels: vec![0.005, 0.01, 0.02, 0.05, 0.10],
            density_faces: 5000,
            normal_weighting: NormalWeighting::Hybrid,
            exclusion_rings: 2,
            oracle: false,
        }
    }

    /// The quick configuration: noise 0, 1, 2, 5 and 20%, 2 seeds, smaller meshes (800 faces for
    /// the noise suite, 200 to 3200 for the tessellation suite, 3200 decimated by 50% and 90%,
    /// 2000 for the density suite at 1% and 5%).
    pub fn quick() -> Self {
        Self {
            seeds: 2,
            quick: true,
            noise_levels: vec![0.0, 0.01, 0.02, 0.05, 0.20],
            noise_faces: 800,
            tessellation_faces: vec![200, 800, 3200],
            reduced_faces: 3200,
            reductions: vec![0.5, 0.9],
            density_levels: vec![0.01, 0.05],
            density_faces: 2000,
            ..Self::full()
        }
    }

    /// [`BenchConfig::quick`] if `quick`, else [`BenchConfig::full`].
    pub fn new(quick: bool) -> Self {
        if quick {
            Self::quick()
        } else {
            Self::full()
        }
    }

    /// Builds the configuration from the command line's values: `--suite` (`None`: all),
    /// `--seeds` (`None`: the configuration's default), `--quick`.
    ///
    /// ```
    /// use curvest::eval::BenchConfig;
    /// let c = BenchConfig::from_cli(Some("noise"), Some(3), true).unwrap();
    /// assert_eq!((c.suites.len(), c.seeds, c.quick), (1, 3, true));
    /// assert!(BenchConfig::from_cli(None, Some(0), false).is_err());
    /// ```
    pub fn from_cli(suite: Option<&str>, seeds: Option<usize>, quick: bool) -> Result<Self> {
        let mut c = Self::new(quick);
        if let Some(s) = suite {
            c = c.with_suites(parse_suites(s)?)?;
        }
        if let Some(n) = seeds {
            c = c.with_seeds(n)?;
        }
        Ok(c)
    }

    /// Sets the suites (at least one).
    pub fn with_suites(mut self, suites: Vec<SuiteKind>) -> Result<Self> {
        if suites.is_empty() {
            return Err(Error::InvalidParameter {
                name: "suite",
                reason: "no suite selected".into(),
            });
        }
        self.suites = suites;
        Ok(self)
    }

    /// Sets the seed count (at least 1).
    pub fn with_seeds(mut self, seeds: usize) -> Result<Self> {
        if seeds == 0 {
            return Err(Error::InvalidParameter {
                name: "seeds",
                reason: "at least one seed is needed".into(),
            });
        }
        self.seeds = seeds;
        Ok(self)
    }

    /// Restricts the surfaces (at least one).
    pub fn with_surfaces(mut self, surfaces: &[SurfaceKind]) -> Result<Self> {
        if surfaces.is_empty() {
            return Err(Error::InvalidParameter {
                name: "surfaces",
                reason: "no surface selected".into(),
            });
        }
        self.surfaces = surfaces.to_vec();
        Ok(self)
    }

    /// Restricts the surfaces by a comma-separated list of names (`sphere,torus`; the names of
    /// [`SurfaceKind::name`]).
    ///
    /// ```
    /// use curvest::eval::BenchConfig;
    /// let c = BenchConfig::quick().with_surface_list("sphere, monkey-saddle").unwrap();
    /// assert_eq!(c.surfaces.len(), 2);
    /// assert!(BenchConfig::quick().with_surface_list("blob").is_err());
    /// ```
    pub fn with_surface_list(self, list: &str) -> Result<Self> {
        let kinds = list
            .split(',')
            .map(str::parse)
            .collect::<Result<Vec<SurfaceKind>>>()?;
        self.with_surfaces(&kinds)
    }

    /// Sets the normal weighting.
    pub fn with_normal_weighting(mut self, w: NormalWeighting) -> Self {
        self.normal_weighting = w;
        self
    }

    /// Adds (or removes) the oracle method.
    pub fn with_oracle(mut self, oracle: bool) -> Self {
        self.oracle = oracle;
        self
    }

    /// Checks every field (levels finite and in `[0, 1]`, reductions in `[0, 1)`, sizes and
    /// counts positive).
    pub fn validate(&self) -> Result<()> {
        let bad =
            |name: &'static str, reason: String| Err(Error::InvalidParameter { name, reason });
        if self.suites.is_empty() {
            return bad("suite", "no suite selected".into());
        }
        if self.seeds == 0 {
            return bad("seeds", "at least one seed is needed".into());
        }
        if self.surfaces.is_empty() {
            return bad("surfaces", "no surface selected".into());
        }
        for &p in self
            .noise_levels
            .iter()
            .chain(&self.density_levels)
            .chain([&self.reduced_noise])
        {
            if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
                return bad("noise", format!("level {p} is not in [0, 1]"));
            }
        }
        for &r in &self.reductions {
            if !(r.is_finite() && (0.0..=0.99).contains(&r)) {
                return bad("reduction", format!("{r} is not in [0, 0.99]"));
            }
        }
        for t in &self.tessellations {
            if matches!(t, Tessellation::Reduced(_)) {
                return bad(
                    "tessellation",
                    "decimated meshes belong to the reduced suite (set `reductions`)".into(),
                );
            }
        }
        if self
            .density_tessellations
            .iter()
            .any(|t| matches!(t, Tessellation::Reduced(_)))
        {
            return bad(
                "tessellation",
                "decimated meshes belong to the reduced suite (set `reductions`)".into(),
            );
        }
        if self.noise_faces < 8 || self.reduced_faces < 8 || self.density_faces < 8 {
            return bad("faces", "meshes need at least 8 faces".into());
        }
        if self.tessellation_faces.iter().any(|&f| f < 8) {
            return bad("faces", "meshes need at least 8 faces".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_noise_levels_are_the_protocols() {
        let c = BenchConfig::full();
        assert_eq!(c.noise_levels.len(), 23);
        assert_eq!(c.noise_levels[1], 0.0025);
        assert_eq!(c.noise_levels[20], 0.05);
        assert_eq!(&c.noise_levels[21..], &[0.10, 0.20]);
        assert_eq!(c.seeds, 10);
        assert_eq!(c.normal_weighting, NormalWeighting::Hybrid);
        c.validate().unwrap();
        BenchConfig::quick().validate().unwrap();
    }

    #[test]
    fn bad_values_are_rejected() {
        assert!(BenchConfig::full().with_seeds(0).is_err());
        assert!(BenchConfig::full().with_suites(vec![]).is_err());
        assert!(BenchConfig::full().with_surfaces(&[]).is_err());
        let mut c = BenchConfig::quick();
        c.noise_levels.push(f64::NAN);
        assert!(c.validate().is_err());
    }
}
