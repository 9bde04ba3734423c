//! The quick suite end to end on two surfaces with the one-ring estimator and the oracle:
//! records, aggregation, CSV, markdown and plots.

use curvest::curvature::{CurvatureEstimator, OneRing};
use curvest::eval::{plans, run, write_all, BenchConfig, Metric, Oracle, SuiteKind};
use curvest::synthetic::SurfaceKind;

#[test]
fn quick_suite_on_two_surfaces() {
    let config = BenchConfig::quick()
        .with_surfaces(&[SurfaceKind::Sphere, SurfaceKind::MonkeySaddle])
        .unwrap()
        .with_oracle(true);
    let methods: Vec<Box<dyn CurvatureEstimator>> = vec![Box::new(OneRing::default())];
    let (plan, _) = plans(&config).unwrap();
    let meshes: usize = plan.iter().map(|p| p.seeds.len()).sum();
    let mut calls = Vec::new();
    let results = run(&config, &methods, |done, total| calls.push((done, total))).unwrap();
    assert!(results.failures.is_empty(), "{:?}", results.failures);
    assert_eq!(
        results.methods,
        vec!["one-ring".to_string(), Oracle::NAME.to_string()]
    );
    assert_eq!(results.records.len(), 2 * meshes);
    // progress: starts at 0, ends at total = meshes x methods, never decreases
    assert_eq!(calls.first(), Some(&(0, 2 * meshes)));
    assert_eq!(calls.last(), Some(&(2 * meshes, 2 * meshes)));
    assert!(calls.windows(2).all(|w| w[0].0 <= w[1].0));

    for (c, cond) in results.conditions.iter().enumerate() {
        let oracle = results.summary(c, 1, Metric::RmsH);
        let one = results.summary(c, 0, Metric::RmsH);
        let expected_seeds = if cond.noise > 0.0 { config.seeds } else { 1 };
        // coarse open meshes can lie entirely within 2 rings of their boundary (the saddle's
        // aspect-3 grid at 200 faces has about 4 columns): then nothing is evaluated and no
        // error is defined
        if results.summary(c, 1, Metric::Evaluated).mean == Some(0.0) {
            assert_eq!(
                (oracle.mean, one.mean, one.seeds),
                (None, None, 0),
                "{cond:?}"
            );
            continue;
        }
        assert_eq!(oracle.mean, Some(0.0), "{cond:?}");
        assert_eq!(one.seeds, expected_seeds, "{cond:?}");
        assert!(one.mean.unwrap().is_finite());
    }
    // the noise reaches the estimator: at 20% noise the one-ring error in H (of order
    // sigma / h^2 = 0.2 / h for an edge length h << 1) dwarfs the noise-free one (discretisation,
    // O(h) relative)
    for surface in ["sphere", "monkey-saddle"] {
        let find = |p: f64| {
            results
                .conditions
                .iter()
                .position(|c| c.suite == SuiteKind::Noise && c.surface == surface && c.noise == p)
                .unwrap()
        };
        let clean = results.summary(find(0.0), 0, Metric::RmsH).mean.unwrap();
        let noisy = results.summary(find(0.2), 0, Metric::RmsH).mean.unwrap();
        assert!(noisy > 2.0 * clean, "{surface}: {noisy} vs {clean}");
    }

    let dir = std::env::temp_dir().join(format!("curvest-eval-quick-{}", std::process::id()));
    let written = write_all(&results, &dir).unwrap();
    let csv = std::fs::read_to_string(&written.summary_csv).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + results.conditions.len() * 2 * Metric::ALL.len()
    );
    assert!(!csv.contains("NaN") && !csv.contains("inf"));
    let md = std::fs::read_to_string(&written.markdown).unwrap();
    // the report names the normals every method shared (the configuration default, the hybrid)
    assert!(md.contains(results.normal_weighting.name()) && md.contains("sphere"));
    assert_eq!(results.normal_weighting.name(), "hybrid");
    // noise: two figures per surface (0-5%, and the extended range with 20%); tessellation: one
    // per type and surface; reduced: one per surface; density: one per type and surface
    let svgs = written
        .plots
        .files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "svg"))
        .count();
    assert_eq!(
        svgs,
        2 * 2 + config.tessellations.len() * 2 + 2 + config.density_tessellations.len() * 2
    );
    if std::env::var_os("CURVEST_KEEP").is_none() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// The whole quick configuration (six surfaces) with every method curvest has (the registry's
/// `m-estimation` and `one-ring`, and the six baselines at their defaults), for timing:
/// `cargo test --release --test eval_quick -- --ignored --nocapture`; writes into
/// `$CURVEST_BENCH_OUT` (default: a temporary directory). With `CURVEST_BENCH_FULL=1` it runs
/// the full configuration instead.
#[test]
#[ignore = "timing run, not a test"]
fn quick_suite_all_surfaces_timing() {
    let full = std::env::var_os("CURVEST_BENCH_FULL").is_some();
    let config = BenchConfig::new(!full).with_oracle(true);
    let opts = curvest::curvature::registry::MethodOptions::default();
    let mut methods: Vec<Box<dyn CurvatureEstimator>> = ["m-estimation", "one-ring"]
        .iter()
        .map(|n| curvest::curvature::registry::create(n, &opts).unwrap())
        .collect();
    methods.extend(curvest::curvature::baselines::all());
    let start = std::time::Instant::now();
    let results = run(&config, &methods, |_, _| {}).unwrap();
    let run_s = start.elapsed().as_secs_f64();
    let dir = std::env::var_os("CURVEST_BENCH_OUT")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("curvest-bench-timing"));
    write_all(&results, &dir).unwrap();
    let total_s = start.elapsed().as_secs_f64();
    let meshes = results.records.len() / results.methods.len();
    let estimate_s: f64 = results.records.iter().map(|r| r.seconds).sum();
    for (m, name) in results.methods.iter().enumerate() {
        let t: f64 = results
            .records
            .iter()
            .filter(|r| r.method == m)
            .map(|r| r.seconds)
            .sum();
        println!("  {name}: {t:.1} s");
    }
    println!(
        "{} configuration: {meshes} meshes, run {run_s:.1} s (estimation {estimate_s:.1} s), \
         with outputs {total_s:.1} s, into {}",
        if full { "full" } else { "quick" },
        dir.display()
    );
    assert!(results.failures.is_empty(), "{:?}", results.failures);
}
