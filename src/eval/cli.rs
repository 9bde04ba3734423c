//! Everything `curvest bench accuracy` needs, so that the binary only parses its arguments,
//! builds the estimators by name and draws a progress bar.
//!
//! ```no_run
//! use curvest::curvature::{CurvatureEstimator, OneRing};
//! use curvest::eval::cli::{bench_accuracy, AccuracyArgs};
//! let args = AccuracyArgs {
//!     suite: Some("noise".into()),
//!     methods: "one-ring,oracle".into(),
//!     seeds: None,
//!     quick: true,
//!     out: "bench-out".into(),
//!     normals: None,
//!     peers: None,
//!     sheets: false,
//! };
//! let by_name = |name: &str| -> curvest::Result<Box<dyn CurvatureEstimator>> {
//!     match name {
//!         "one-ring" => Ok(Box::new(OneRing::default())),
//!         other => Err(curvest::Error::Unsupported(format!("unknown method `{other}`"))),
//!     }
//! };
//! let outcome = bench_accuracy(&args, by_name, |done, total| eprint!("\r{done}/{total}")).unwrap();
//! println!("wrote {}", outcome.files.markdown.display());
//! ```

use super::config::{parse_method_list, BenchConfig};
use super::report::{write_all, WrittenFiles};
use super::results::BenchResults;
use super::runner::run;
use crate::curvature::CurvatureEstimator;
use std::path::PathBuf;

/// The arguments of `curvest bench accuracy [--suite noise|tessellation|reduced|all]
/// [--methods LIST] [--seeds N] [--quick] [--normals W] [--sheets] --out DIR`, as strings and plain values.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct AccuracyArgs {
    /// `--suite`: `noise`, `tessellation`, `reduced`, `all` or a comma list; `None` is `all`.
    pub suite: Option<String>,
    /// `--methods`: comma-separated method names; `oracle` adds the analytic reference.
    pub methods: String,
    /// `--seeds N`; `None` keeps the configuration's default (10, or 2 with `--quick`).
    pub seeds: Option<usize>,
    /// `--quick`.
    pub quick: bool,
    /// `--out DIR`.
    pub out: PathBuf,
    /// `--normals`: the vertex normals every method shares; `None` keeps the configuration's
    /// ([`BenchConfig::normal_weighting`]).
    pub normals: Option<crate::geometry::NormalWeighting>,
    /// `--peers DIR`: other tools' values for the bench's meshes, each subfolder of
    /// `DIR/peers` scored as one more method ([`crate::eval::peers`]).
    pub peers: Option<PathBuf>,
    /// `--sheets`: also write the comparison sheets ([`super::sheets::write_sheets`]).
    pub sheets: bool,
}

/// Errors of [`bench_accuracy`]: bad arguments or a failing estimator constructor (usage
/// errors, exit code 2) or a failure to write the outputs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// An invalid argument, an unknown method, or a configuration error.
    #[error(transparent)]
    Config(#[from] crate::Error),
    /// Writing the outputs failed.
    #[error("writing the bench outputs: {0}")]
    Io(#[from] std::io::Error),
}

/// What [`bench_accuracy`] produced.
#[derive(Clone, Debug)]
pub struct BenchOutcome {
    /// The configuration run.
    pub config: BenchConfig,
    /// The results.
    pub results: BenchResults,
    /// The files written.
    pub files: WrittenFiles,
    /// The comparison sheets written (with `--sheets`).
    pub sheets: Vec<PathBuf>,
}

/// Parses `args` into a [`BenchConfig`] and the method names; builds every method with
/// `build(name)` (the caller's registry), plus one method per peer folder with `--peers`; runs
/// the bench ([`run`], `progress(done, total)` after each mesh and method); writes the outputs
/// into `args.out` ([`write_all`]) and, with `args.sheets`, the comparison sheets
/// ([`super::sheets::write_sheets`], default options).
pub fn bench_accuracy<B, P>(
    args: &AccuracyArgs,
    mut build: B,
    progress: P,
) -> Result<BenchOutcome, BenchError>
where
    B: FnMut(&str) -> crate::Result<Box<dyn CurvatureEstimator>>,
    P: FnMut(usize, usize),
{
    let list = parse_method_list(&args.methods)?;
    let mut config = BenchConfig::from_cli(args.suite.as_deref(), args.seeds, args.quick)?
        .with_oracle(list.oracle);
    if let Some(w) = args.normals {
        config = config.with_normal_weighting(w);
    }
    let mut methods = list
        .names
        .iter()
        .map(|n| build(n))
        .collect::<crate::Result<Vec<_>>>()?;
    if let Some(dir) = &args.peers {
        for p in super::peers::peer_methods(dir)? {
            methods.push(Box::new(p));
        }
    }
    let results = run(&config, &methods, progress)?;
    let files = write_all(&results, &args.out)?;
    let sheets = if args.sheets {
        super::sheets::write_sheets(&config, &methods, &args.out, &Default::default()).map_err(
            |e| match e {
                crate::Error::Write(w) => {
                    BenchError::Io(std::io::Error::new(w.error.kind(), w.to_string()))
                }
                e => BenchError::Config(e),
            },
        )?
    } else {
        Vec::new()
    };
    Ok(BenchOutcome {
        config,
        results,
        files,
        sheets,
    })
}
