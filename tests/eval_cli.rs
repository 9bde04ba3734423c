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
        normals: None,
        peers: None,
        sheets: false,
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
fn reduced_suite_runs_and_writes() {
    let a = args("reduced", "one-ring,oracle", Some(2));
    let mut last = (0, 0);
    let out = bench_accuracy(&a, registry, |d, t| last = (d, t)).unwrap();
    assert_eq!(out.config.suites, vec![SuiteKind::Reduced]);
    assert_eq!(out.results.methods, vec!["one-ring", "oracle"]);
    // 6 surfaces x 2 reductions (quick) x 2 seeds (2% noise) x 2 methods
    let n = 6 * 2 * 2 * 2;
    assert_eq!(out.results.records.len(), n);
    assert_eq!(last, (n, n));
    assert!(out.files.summary_csv.exists() && out.files.markdown.exists());
    assert!(
        out.results.failures.is_empty(),
        "{:?}",
        out.results.failures
    );
    // the oracle scores zero on the decimated meshes too, wherever a vertex is evaluated (the
    // cylinder decimated by 90% keeps its boundary dense and spans the height with slivers, so
    // every vertex is within 2 rings of the boundary: nothing to evaluate, and no value)
    use curvest::eval::Metric;
    for c in 0..out.results.conditions.len() {
        let s = out.results.summary(c, 1, Metric::RmsH);
        let evaluated = out.results.summary(c, 1, Metric::Evaluated).mean.unwrap();
        if evaluated > 0.0 {
            assert_eq!(s.mean, Some(0.0));
        } else {
            assert_eq!((s.mean, s.seeds), (None, 0));
        }
    }
    std::fs::remove_dir_all(&a.out).unwrap();
}
