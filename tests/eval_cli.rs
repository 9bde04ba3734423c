//! The library side of `curvest bench accuracy`: argument errors and one small run.

use curvest::curvature::{CurvatureEstimator, OneRing};
use curvest::eval::cli::{bench_accuracy, AccuracyArgs, BenchError};
use curvest::eval::SuiteKind;

fn registry(name: &str) -> curvest::Result<Box<dyn CurvatureEstimator>> {
    match name {
        "one-ring" => Ok(Box::new(OneRing::default())),
        other => Err(curvest::Error::Unsupported(format!(
            "unknown method `{other}`"
        ))),
    }
}

fn args(suite: &str, methods: &str, seeds: Option<usize>) -> AccuracyArgs {
    AccuracyArgs {
        suite: Some(suite.into()),
        methods: methods.into(),
        seeds,
        quick: true,
        out: std::env::temp_dir().join(format!("curvest-eval-cli-{}", std::process::id())),
    }
}

#[test]
fn bad_arguments_are_typed_errors() {
    let none = |_: usize, _: usize| {};
    for a in [
        args("bogus", "one-ring", None),
        args("noise", "one-ring,,", None),
        args("noise", "no-such-method", None),
        args("noise", "one-ring", Some(0)),
    ] {
        match bench_accuracy(&a, registry, none) {
            Err(BenchError::Config(_)) => {}
            other => panic!("{a:?}: {other:?}"),
        }
    }
}

#[test]
fn tessellation_suite_runs_and_writes() {
    let a = args("tessellation", "one-ring,oracle", Some(3));
    let mut last = (0, 0);
    let out = bench_accuracy(&a, registry, |d, t| last = (d, t)).unwrap();
    assert_eq!(out.config.suites, vec![SuiteKind::Tessellation]);
    assert_eq!(out.results.methods, vec!["one-ring", "oracle"]);
    // 6 surfaces x 3 resolutions x 1 seed (noise-free) x 2 methods
    assert_eq!(out.results.records.len(), 6 * 3 * 2);
    assert_eq!(last, (36, 36));
    assert!(out.files.summary_csv.exists() && out.files.markdown.exists());
    std::fs::remove_dir_all(&a.out).unwrap();
}
