//! The runner: builds each condition's meshes, runs every method on the same mesh with the
//! same normals, and collects the metrics.

use super::config::BenchConfig;
use super::metrics::{mesh_metrics_with, MeshMetrics, MetricsScratch};
use super::results::{BenchResults, Condition, Record};
use super::suites::{BenchMesh, Plan};
use super::Oracle;
use crate::curvature::{CurvatureEstimator, Surface};
use crate::geometry::{MeshGeometry, NormalWeighting};
use crate::synthetic::SyntheticMesh;
use crate::{Error, Result};
use std::time::Instant;

/// The result of one method on one [`BenchMesh`].
#[derive(Clone, Debug, PartialEq)]
pub struct MethodOutcome {
    /// The errors.
    pub metrics: MeshMetrics,
    /// Wall-clock time of the estimate, in seconds.
    pub seconds: f64,
}

/// Runs every method on `mesh` with the same normals (computed once, with `weighting`) and
/// measures its errors. With `oracle`, an [`Oracle`] holding this mesh's truth runs last.
///
/// Returns one outcome per method (then the oracle), in order; a method that returns an error
/// gives `Err` in its slot, so one failing method does not stop the others. Errors of the
/// whole call: the truth or the mask has the wrong length.
pub fn evaluate_mesh(
    mesh: &BenchMesh,
    methods: &[&dyn CurvatureEstimator],
    weighting: NormalWeighting,
    oracle: bool,
) -> Result<Vec<Result<MethodOutcome>>> {
    evaluate_mesh_with(mesh, methods, weighting, oracle, &mut || {})
}

/// [`evaluate_mesh`], calling `after_each()` when each method is done.
fn evaluate_mesh_with(
    mesh: &BenchMesh,
    methods: &[&dyn CurvatureEstimator],
    weighting: NormalWeighting,
    oracle: bool,
    after_each: &mut dyn FnMut(),
) -> Result<Vec<Result<MethodOutcome>>> {
    let n = mesh.mesh.vertex_count();
    if mesh.truth.len() != n || mesh.exclude.len() != n {
        return Err(Error::InvalidParameter {
            name: "truth",
            reason: format!(
                "{} truth values and {} mask entries for {} vertices",
                mesh.truth.len(),
                mesh.exclude.len(),
                n
            ),
        });
    }
    let geometry = MeshGeometry::new(&mesh.mesh, weighting);
    let surface = Surface::Mesh(&geometry);
    let oracle_method = oracle.then(|| Oracle::new(mesh.truth.clone()));
    let all: Vec<&dyn CurvatureEstimator> = methods
        .iter()
        .copied()
        .chain(oracle_method.as_ref().map(|o| o as &dyn CurvatureEstimator))
        .collect();
    let mut scratch = MetricsScratch::default();
    let mut out = Vec::with_capacity(all.len());
    for method in all {
        let start = Instant::now();
        let field = method.estimate(surface);
        let seconds = start.elapsed().as_secs_f64();
        out.push(field.and_then(|f| {
            if f.len() != n {
                return Err(Error::InvalidParameter {
                    name: "estimator",
                    reason: format!(
                        "method `{}` returned {} rows for {} vertices",
                        method.name(),
                        f.len(),
                        n
                    ),
                });
            }
            let metrics = mesh_metrics_with(&mesh.truth, &mesh.exclude, &f, &mut scratch)?;
            Ok(MethodOutcome { metrics, seconds })
        }));
        after_each();
    }
    Ok(out)
}

/// Runs the bench: the suites of `config` ([`crate::eval::plans`]) with `methods` (and the
/// [`Oracle`] if [`BenchConfig::oracle`]), every method on the same mesh with the same normals
/// (computed once per mesh with [`BenchConfig::normal_weighting`]). `progress(done, total)` is
/// called after each (mesh, method) pair. Conditions run one after another; the estimators
/// parallelise over vertices.
///
/// Errors: an invalid configuration, no method, duplicate method names. A mesh that cannot be
/// built or a method that fails on a mesh is recorded in [`BenchResults::failures`].
///
/// ```
/// use curvest::curvature::{CurvatureEstimator, OneRing};
/// use curvest::eval::{run, BenchConfig, Metric, SuiteKind};
/// use curvest::synthetic::SurfaceKind;
/// let mut config = BenchConfig::quick()
///     .with_suites(vec![SuiteKind::Noise]).unwrap()
///     .with_surfaces(&[SurfaceKind::Torus]).unwrap()
///     .with_oracle(true);
/// config.noise_levels = vec![0.0, 0.01];
/// config.noise_faces = 400;
/// let methods: Vec<Box<dyn CurvatureEstimator>> = vec![Box::new(OneRing::default())];
/// let results = run(&config, &methods, |_, _| {}).unwrap();
/// // 1 noise-free mesh + 2 seeds at 1%, two methods each
/// assert_eq!(results.records.len(), 6);
/// let oracle = results.summary(1, 1, Metric::RmsH);
/// assert_eq!((oracle.seeds, oracle.mean), (2, Some(0.0)));
/// ```
pub fn run<P: FnMut(usize, usize)>(
    config: &BenchConfig,
    methods: &[Box<dyn CurvatureEstimator>],
    progress: P,
) -> Result<BenchResults> {
    let (plans, notes) = super::suites::plans(config)?;
    // the clean mesh of the current condition, reused across its seeds (unless the
    // tessellation itself is seeded)
    let mut cache: Option<(Condition, u64, SyntheticMesh)> = None;
    let build = |c: &Condition, seed: u64| -> Result<BenchMesh> {
        let mesh_seed = if super::suites::tessellation_is_seeded(c) {
            seed
        } else {
            0
        };
        if cache
            .as_ref()
            .is_some_and(|(cc, s, _)| cc != c || *s != mesh_seed)
        {
            cache = None;
        }
        let (_, _, clean) = match cache {
            Some(ref entry) => entry,
            None => cache.insert((
                c.clone(),
                mesh_seed,
                super::suites::clean_mesh(c, mesh_seed)?,
            )),
        };
        super::suites::noisy_bench_mesh(clean, c.noise, seed, config.exclusion_rings)
    };
    let mut results = run_plans(config, &plans, methods, build, progress)?;
    results.notes = notes;
    Ok(results)
}

/// Runs `plans` with `methods`, building each mesh with `build(condition, seed)`; calls
/// `progress(done, total)` after each (mesh, method) pair, `total` being the number of pairs.
///
/// Failures to build a mesh or of a method on a mesh are recorded in
/// [`BenchResults::failures`] and the run goes on; errors in the arguments stop it.
pub fn run_plans<B, P>(
    config: &BenchConfig,
    plans: &[Plan],
    methods: &[Box<dyn CurvatureEstimator>],
    mut build: B,
    mut progress: P,
) -> Result<BenchResults>
where
    B: FnMut(&Condition, u64) -> Result<BenchMesh>,
    P: FnMut(usize, usize),
{
    config.validate()?;
    let mut names: Vec<String> = methods.iter().map(|m| m.name().to_string()).collect();
    if config.oracle {
        names.push(Oracle::NAME.to_string());
    }
    if names.is_empty() {
        return Err(Error::InvalidParameter {
            name: "methods",
            reason: "no method to run".into(),
        });
    }
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(Error::InvalidParameter {
                name: "methods",
                reason: format!("method `{n}` is given twice"),
            });
        }
    }
    let refs: Vec<&dyn CurvatureEstimator> = methods.iter().map(|m| m.as_ref()).collect();
    let total: usize = plans.iter().map(|p| p.seeds.len()).sum::<usize>() * names.len();
    let mut results = BenchResults {
        methods: names.clone(),
        normal_weighting: config.normal_weighting,
        seeds: config.seeds,
        quick: config.quick,
        exclusion_rings: config.exclusion_rings,
        ..Default::default()
    };
    let start = Instant::now();
    let mut done = 0usize;
    progress(0, total);
    for plan in plans {
        let c = results.conditions.len();
        results.conditions.push(plan.condition.clone());
        for &seed in &plan.seeds {
            let what = || {
                format!(
                    "{} / {} / {} / {} faces / noise {} / reduction {} / seed {}",
                    plan.condition.suite.name(),
                    plan.condition.surface,
                    plan.condition.tessellation,
                    plan.condition.target_faces,
                    plan.condition.noise,
                    plan.condition.reduction,
                    seed
                )
            };
            let mesh = match build(&plan.condition, seed) {
                Ok(m) => m,
                Err(e) => {
                    results.failures.push(format!("{}: mesh: {e}", what()));
                    done += names.len();
                    progress(done, total);
                    continue;
                }
            };
            let faces = mesh.mesh.face_count();
            let outcomes = evaluate_mesh_with(
                &mesh,
                &refs,
                config.normal_weighting,
                config.oracle,
                &mut || {
                    done += 1;
                    progress(done, total);
                },
            )?;
            for (m, outcome) in outcomes.into_iter().enumerate() {
                match outcome {
                    Ok(o) => results.records.push(Record {
                        condition: c,
                        seed,
                        method: m,
                        faces,
                        metrics: o.metrics,
                        seconds: o.seconds,
                    }),
                    Err(e) => {
                        results
                            .failures
                            .push(format!("{}: method {}: {e}", what(), names[m]))
                    }
                }
            }
        }
    }
    results.elapsed_seconds = start.elapsed().as_secs_f64();
    Ok(results)
}
