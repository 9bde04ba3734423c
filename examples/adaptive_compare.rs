//! The adaptive support against the fixed one and every other method curvest carries.
//!
//! Run: `cargo run --release --example adaptive_compare -- tail [FACES]` for the 20%-noise
//! table of the 99th percentile of `|dH|` (and RMS of H) on regular meshes of the six surfaces;
//! `cargo run --release --example adaptive_compare -- bench [quick|full] OUT_DIR` for the
//! accuracy bench's noise and tessellation suites with `m-estimation` (fixed, the thesis),
//! `m-estimation-adaptive` ([`MEstimation::default().with_support_selector(SupportKind::Adaptive)`])
//! and the other methods, written as the bench's CSV and markdown files;
//! `cargo run --release --example adaptive_compare -- crease [LEVEL ...]` for the crease table:
//! the chamfered box of [`curvest::synthetic::ChamferedBox::default`] (planar faces, creases at
//! 90 and 135 degrees; truth 0 off the creases) with normal noise of each `LEVEL` (default 0,
//! 0.01, 0.02, 0.05) x the median edge, seed `AD_SEED` (default 1), and the mean and 90th
//! percentile of `|k1|`, `|k2|` per ring 1..5 from the nearest crease (and rings 6 and beyond)
//! for the fixed robust fit, the adaptive support, the one-ring fit and the fixed support
//! fitted by least squares.
//! `cargo run --release --example adaptive_compare -- zscore LEVEL` for the calibration of the
//! fits' standard errors on the noisy unit sphere.

use curvest::curvature::registry::{create_spec, MethodOptions};

/// The methods curvest carries besides the M-estimation (DESIGN.md §2).
const OTHERS: &[&str] = &[
    "one-ring",
    "rusinkiewicz",
    "meyer",
    "normal-cycle",
    "cubic-fit",
    "integral-invariant",
    "normal-sections",
];
use curvest::curvature::{Adaptive, CurvatureEstimator, MEstimation, SupportSelector, Surface};
use curvest::eval::{self, evaluate_mesh, BenchConfig, BenchMesh, SuiteKind};
use curvest::field::CurvatureField;
use curvest::geometry::NormalWeighting;
use curvest::synthetic::{tessellate, Noise, SurfaceKind, Tessellation};

/// An estimator under another name (the bench keys its results by name).
struct Named<E: ?Sized>(&'static str, Box<E>);

impl<E: CurvatureEstimator + ?Sized> CurvatureEstimator for Named<E> {
    fn name(&self) -> &str {
        self.0
    }
    fn supports_clouds(&self) -> bool {
        self.1.supports_clouds()
    }
    fn estimate(&self, s: Surface<'_>) -> curvest::Result<CurvatureField> {
        self.1.estimate(s)
    }
}

/// The adaptive selector: [`Adaptive::DEFAULT`], with `Γ` from `AD_GAMMA`, the number of radii
/// from `AD_STEPS`, the guard off if `AD_NOGUARD` is set and the robust consensus over the
/// initial candidate off if `AD_NOCONSENSUS` is set, the scale-jump stop off if `AD_NOJUMP` is
/// set, the spacing floor off if `AD_NOFLOOR` is set, the local check's ratios from `AD_CHECK`
/// and `AD_CHECKDOWN` (`none`: off) (for measurements).
fn adaptive() -> Adaptive {
    let mut a = Adaptive::DEFAULT;
    if let Some(g) = std::env::var("AD_GAMMA").ok().and_then(|g| g.parse().ok()) {
        a = a.with_gamma(g).unwrap();
    }
    if let Some(n) = std::env::var("AD_STEPS").ok().and_then(|g| g.parse().ok()) {
        a.steps = n;
    }
    if let Some(n) = std::env::var("AD_BUDGET").ok().and_then(|g| g.parse().ok()) {
        a.budget = Some(n);
    }
    if std::env::var("AD_NOFLOOR").is_ok() {
        a = a.with_spacing_floor(None).unwrap();
    }
    // `AD_TOL`: the fits' IRLS tolerance (`none`: the estimator's, the thesis's 1e-10)
    if let Ok(t) = std::env::var("AD_TOL") {
        a = a.with_tolerance(t.parse().ok()).unwrap();
    }
    // `AD_NOPOOL`: without the pooled-bias pass; `AD_SHRINK`, `AD_RINGS`, `AD_DOWN`: its
    // parameters; `AD_NOPOOLD`: the mean curvature's bias only, not the deviator's;
    // `AD_NOCORR`: without the deviator's bias correction, `AD_CORRH`: with the mean's;
    // `AD_LIFT=N`: `H` from at most N radii above (0: off); `AD_REACH=N`: the whole fit from
    // at most N fitted radii above (0: off)
    if std::env::var("AD_NOPOOL").is_ok() {
        a = a.with_bias_pooling(None);
    } else {
        let d = curvest::curvature::bias_pool::BiasPooling::DEFAULT;
        let get = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
        a = a.with_bias_pooling(Some(
            curvest::curvature::bias_pool::BiasPooling::new(
                get("AD_RINGS").map_or(d.rings, |r| r as usize),
                get("AD_SHRINK").unwrap_or(d.shrink),
                get("AD_DOWN").map_or(d.max_down, |r| r as usize),
            )
            .unwrap()
            .with_deviator(std::env::var("AD_NOPOOLD").is_err())
            .with_mean_lift(get("AD_LIFT").map_or(d.mean_lift, |r| r as usize))
            .with_reach_up(get("AD_REACH").map_or(d.reach_up, |r| r as usize))
            .with_correction(
                std::env::var("AD_CORRH").is_ok(),
                std::env::var("AD_NOCORR").is_err(),
            ),
        ));
    }
    // `AD_CHECK=λ`: the local check's ratio (`none`: off)
    if let Ok(r) = std::env::var("AD_CHECK") {
        a = a.with_local_check(r.parse().ok()).unwrap();
    }
    // `AD_CHECKDOWN=μ`: the downward half's ratio (`none`: off)
    if let Ok(r) = std::env::var("AD_CHECKDOWN") {
        a = a.with_local_check_down(r.parse().ok()).unwrap();
    }
    // `AD_NONORMALS`: the thesis's pruning normals, without the outlier guard
    a.with_robust_normals(std::env::var("AD_NONORMALS").is_err())
        .with_guard(std::env::var("AD_NOGUARD").is_err())
        .with_consensus(std::env::var("AD_NOCONSENSUS").is_err())
        .with_scale_jump(std::env::var("AD_NOJUMP").is_err())
        .with_initial(std::env::var("AD_NOINIT").is_err())
        .with_noise_step(match std::env::var("AD_NOISE") {
            Ok(k) => k.parse().ok(),
            Err(_) => Some(Adaptive::DEFAULT_NOISE_STEP),
        })
}

/// [`Adaptive`] with its decision passed through a hook `F(selector, fits, last)` (for
/// measurements: tracing, recording, recalibrated errors); everything else is the selector's.
struct Hooked<F>(Adaptive, F);

type Fits = [curvest::curvature::adaptive::RadiusFit];
type Decision = curvest::curvature::adaptive::Decision;

impl<F: Fn(&Adaptive, &Fits, bool) -> Decision + Send + Sync> SupportSelector for Hooked<F> {
    fn steps(&self) -> usize {
        self.0.steps()
    }
    fn factor(&self, k: usize, base: f64) -> f64 {
        self.0.factor(k, base)
    }
    fn needs_statistics(&self) -> bool {
        true
    }
    fn sample_budget(&self) -> Option<usize> {
        self.0.sample_budget()
    }
    fn uses_initial(&self) -> bool {
        self.0.uses_initial()
    }
    fn noise_step(&self) -> Option<usize> {
        self.0.noise_step()
    }
    fn min_samples(&self) -> usize {
        self.0.min_samples()
    }
    fn min_initial_samples(&self) -> usize {
        self.0.min_initial_samples()
    }
    fn spacing_floor(&self) -> Option<f64> {
        self.0.spacing_floor()
    }
    fn bias_pooling(&self) -> Option<curvest::curvature::bias_pool::BiasPooling> {
        self.0.bias_pooling()
    }
    fn tolerance(&self) -> Option<f64> {
        self.0.tolerance()
    }
    fn robust_normals(&self) -> bool {
        self.0.robust_normals()
    }
    fn compatible(
        &self,
        chosen: &curvest::curvature::adaptive::RadiusFit,
        other: &curvest::curvature::adaptive::RadiusFit,
    ) -> bool {
        self.0.compatible(chosen, other)
    }
    fn decide(&self, fits: &Fits, last: bool) -> Decision {
        (self.1)(&self.0, fits, last)
    }
    fn local_check(&self) -> bool {
        self.0.local_check()
    }
    fn recheck(&self, fits: &Fits, chosen: usize, medians: &[f64]) -> usize {
        self.0.recheck(fits, chosen, medians)
    }
    fn recheck_down_support(&self, fits: &Fits, chosen: usize) -> Option<usize> {
        self.0.recheck_down_support(fits, chosen)
    }
    fn recheck_down(&self, fits: &Fits, chosen: usize, small: usize, medians: &[f64]) -> usize {
        self.0.recheck_down(fits, chosen, small, medians)
    }
}

/// The decision on standard errors multiplied by a factor per candidate: `c[0]` for the
/// initial one-ring candidate, `c[1 + k]` for radius `k` (the last factor for the radii
/// beyond), from `AD_CALIB=c0,c1,...` (for measurements; empty: the plain selector).
fn calibrated(a: &Adaptive, c: &[f64], fits: &Fits, last: bool) -> Decision {
    if c.is_empty() {
        return a.decide(fits, last);
    }
    let mut scaled = fits.to_vec();
    let mut k = 0;
    for f in scaled.iter_mut() {
        let ck = if f.initial {
            c[0]
        } else {
            k += 1;
            c[k.min(c.len() - 1)]
        };
        f.std_err = f.std_err.map(|se| se.map(|x| x * ck));
    }
    a.decide(&scaled, last)
}

/// The M-estimation with the [`adaptive`] selector (its errors rescaled by `AD_CALIB`, see
/// [`calibrated`]).
fn adaptive_estimator() -> impl CurvatureEstimator + 'static {
    let c: Vec<f64> = std::env::var("AD_CALIB")
        .map(|c| c.split(',').map(|x| x.parse().unwrap()).collect())
        .unwrap_or_default();
    let mut m = MEstimation::default().with_support_selector(Hooked(
        adaptive(),
        move |a: &Adaptive, fits: &Fits, last: bool| calibrated(a, &c, fits, last),
    ));
    // `AD_NONORMALS` (see [`adaptive`]): the support options' guard off too
    m.support.robust_normals = std::env::var("AD_NONORMALS").is_err();
    // `AD_JOINT`: the joint model ([`curvest::fit::FitModel::Joint`]) in every IRLS fit
    // (`AD_JOINT=refit`: [`curvest::fit::FitModel::JointRefit`]; `AD_JOINT=plain`: thesis
    // eq. 4.5, the default)
    if let Some(model) = env_model("AD_JOINT") {
        m.model = model;
    }
    m
}

/// The fixed M-estimation at its defaults; `AD_THESISNORMALS`: with the thesis's pruning on
/// the raw normals (`SupportOptions::robust_normals` off), for measurements.
fn fixed_estimator() -> MEstimation {
    let mut fixed = MEstimation::default();
    fixed.support.robust_normals = std::env::var("AD_THESISNORMALS").is_err();
    // `AD_FJOINT`: the fixed fit with the joint model (`AD_FJOINT=refit`: the refit, `plain`:
    // thesis eq. 4.5)
    if let Some(model) = env_model("AD_FJOINT") {
        fixed.model = model;
    }
    fixed
}

/// The fit model named by the environment variable `var`: unset, none (the estimator's
/// default); `refit`,
/// [`curvest::fit::FitModel::JointRefit`]; `plain`, thesis eq. 4.5; any other value,
/// the joint model.
fn env_model(var: &str) -> Option<curvest::fit::FitModel> {
    use curvest::fit::FitModel;
    let v = std::env::var(var).ok()?;
    Some(match v.as_str() {
        "refit" => FitModel::JointRefit,
        "plain" => FitModel::Plain,
        _ => FitModel::Joint,
    })
}

/// The fixed fit, widened where its support holds too few samples: radii `3.0 h x 1.5^k`,
/// `k < steps`, the first one with at least `min` samples (measurement of the widening).
struct Widening {
    steps: usize,
    min: usize,
}

impl SupportSelector for Widening {
    fn steps(&self) -> usize {
        self.steps
    }
    fn factor(&self, k: usize, base: f64) -> f64 {
        base * 1.5f64.powi(k as i32)
    }
    fn min_samples(&self) -> usize {
        self.min
    }
    fn decide(&self, fits: &[curvest::curvature::adaptive::RadiusFit], _last: bool) -> Decision {
        Decision::Select(fits.len() - 1)
    }
}

fn methods() -> Vec<Box<dyn CurvatureEstimator>> {
    if let Ok(list) = std::env::var("AD_SPECS") {
        // `AD_SPECS=m-estimation+pooled,m-estimation+f4.5`: those methods only
        return list
            .split(',')
            .map(|m| create_spec(m, &MethodOptions::default()).unwrap())
            .collect();
    }
    let fixed = fixed_estimator();
    if let Ok(w) = std::env::var("AD_WIDEN") {
        // `AD_WIDEN=STEPS,MIN`: the fixed fit and its widened variant ([`Widening`])
        let v: Vec<usize> = w.split(',').map(|x| x.parse().unwrap()).collect();
        let mut wide = fixed_estimator().with_support_selector(Widening {
            steps: v[0],
            min: v[1],
        });
        wide.support.robust_normals = fixed.support.robust_normals;
        return vec![
            Box::new(Named("m-est-widened", Box::new(wide))),
            Box::new(Named("m-est-fixed", Box::new(fixed))),
        ];
    }
    if std::env::var("AD_ONLY").is_ok() {
        return vec![
            Box::new(Named("m-est-adaptive", Box::new(adaptive_estimator()))),
            Box::new(Named("m-est-fixed", Box::new(fixed))),
            create_spec("one-ring", &MethodOptions::default()).unwrap(),
        ];
    }
    let mut v: Vec<Box<dyn CurvatureEstimator>> = vec![
        Box::new(Named("m-est-adaptive", Box::new(adaptive_estimator()))),
        Box::new(Named("m-est-fixed", Box::new(fixed))),
    ];
    let opts = MethodOptions::default();
    for name in OTHERS {
        v.push(create_spec(name, &opts).unwrap());
        if matches!(*name, "normal-cycle" | "integral-invariant") {
            for r in [2, 5] {
                v.push(Box::new(Named(
                    if *name == "normal-cycle" {
                        if r == 2 {
                            "normal-cycle@2"
                        } else {
                            "normal-cycle@5"
                        }
                    } else if r == 2 {
                        "integral-invariant@2"
                    } else {
                        "integral-invariant@5"
                    },
                    create_spec(&format!("{name}@{r}"), &opts).unwrap(),
                )));
            }
        }
    }
    v
}

fn tail(faces: usize, level: f64) -> curvest::Result<()> {
    let methods = methods();
    let refs: Vec<&dyn CurvatureEstimator> = methods.iter().map(|m| m.as_ref()).collect();
    println!("noise {level}, regular meshes of about {faces} faces; p99 |dH| (RMS H)");
    let only = std::env::var("AD_SURF").ok();
    for kind in SurfaceKind::ALL {
        if only
            .as_ref()
            .is_some_and(|o| !o.split(',').any(|x| x == kind.name()))
        {
            continue;
        }
        let tess = std::env::var("AD_TESS")
            .ok()
            .and_then(|t| Tessellation::IRREGULAR.into_iter().find(|x| x.name() == t))
            .unwrap_or(Tessellation::Regular);
        let clean = tessellate(kind.surface().as_ref(), tess, faces, 0)?;
        // `AD_SEED`: the noise seed (default 1)
        let seed = std::env::var("AD_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(1);
        let m = if level > 0.0 {
            clean.with_noise(&Noise::new(level, seed)?)?.0
        } else {
            clean
        };
        let bm = BenchMesh {
            exclude: m.exclusion_mask(),
            truth: m.curvature.clone(),
            mesh: m.mesh.clone(),
        };
        let out = evaluate_mesh(&bm, &refs, geometry_weighting(), false)?;
        println!("{} ({} vertices)", kind.name(), m.vertex_count());
        if std::env::var("AD_DEBUG").is_ok() {
            debug(&m, refs[0]);
        }
        for (e, o) in refs.iter().zip(out) {
            let o = o?;
            println!(
                "  {:<22} p99 {:>9.4}  rms {:>9.4}  med {:>8.4}  {:.2}s",
                e.name(),
                o.metrics.p99_abs_dh.unwrap_or(f64::NAN),
                o.metrics.rms_h.unwrap_or(f64::NAN),
                o.metrics.median_abs_dh.unwrap_or(f64::NAN),
                o.seconds
            );
        }
    }
    Ok(())
}

/// Angles (degrees) of the area-, Max-, angle-weighted, jet and hybrid vertex normals to the analytic ones,
/// and of the area-weighted to the Max-weighted, median and 90th percentile per surface,
/// tessellation and noise level (`normals`).
fn normals() -> curvest::Result<()> {
    use curvest::geometry::normals::vertex_normals;
    let q = |v: &mut Vec<f64>, p: f64| {
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * p).round() as usize]
    };
    let deg = |a: &curvest::geometry::Vec3, b: &curvest::geometry::Vec3| {
        a.dot(b).clamp(-1.0, 1.0).acos().to_degrees()
    };
    for (tess, faces) in [
        (Tessellation::Regular, 2000),
        (Tessellation::PolarDistortion, 5000),
        (Tessellation::Mixed, 5000),
        (Tessellation::AspectRatio3, 5000),
    ] {
        for kind in SurfaceKind::ALL {
            let clean = tessellate(kind.surface().as_ref(), tess, faces, 0)?;
            for level in [0.0, 0.0025, 0.005, 0.01, 0.02, 0.05] {
                let m = if level > 0.0 {
                    clean.with_noise(&Noise::new(level, 1)?)?.0
                } else {
                    clean.clone()
                };
                let ex = m.exclusion_mask();
                let ns: Vec<_> = [
                    NormalWeighting::Area,
                    NormalWeighting::Max,
                    NormalWeighting::Angle,
                    NormalWeighting::Jet,
                    NormalWeighting::Hybrid,
                ]
                .iter()
                .map(|&w| vertex_normals(&m.mesh, w))
                .collect();
                let mut line = format!(
                    "{:<12} {:<13} {:>5.2}%",
                    tess.name(),
                    kind.name(),
                    level * 100.0
                );
                let idx: Vec<usize> = (0..m.vertex_count()).filter(|&i| !ex[i]).collect();
                for n in &ns {
                    let mut e: Vec<f64> = idx.iter().map(|&i| deg(&n[i], &m.normals[i])).collect();
                    line += &format!(" | {:6.3} {:6.3}", q(&mut e, 0.5), q(&mut e, 0.9));
                }
                let mut d: Vec<f64> = idx.iter().map(|&i| deg(&ns[0][i], &ns[1][i])).collect();
                line += &format!(" | area-max {:6.3} {:6.3}", q(&mut d, 0.5), q(&mut d, 0.9));
                println!("{line}");
            }
        }
    }
    Ok(())
}

/// The vertex normals of `AD_NORMALS` (`area`, `max`, `angle`, `uniform`, `jet`, `hybrid`;
/// the default, hybrid, when unset).
fn geometry_weighting() -> NormalWeighting {
    let name = std::env::var("AD_NORMALS").unwrap_or_default();
    NormalWeighting::ALL
        .into_iter()
        .find(|x| x.name() == name)
        .unwrap_or_default()
}

/// The mesh's geometry with the vertex normals of [`geometry_weighting`].
fn geometry_for(
    mesh: &curvest::geometry::TriMesh,
) -> curvest::Result<curvest::geometry::MeshGeometry<'_>> {
    Ok(curvest::geometry::MeshGeometry::new(
        mesh,
        geometry_weighting(),
    ))
}

/// The `AD_MID` configuration: the noise suite at 0, 1, 2, 5, 10, 20% noise on 2,000 faces,
/// the tessellation suite at 1,000 and 5,000 faces, one seed.
fn mid_config() -> curvest::Result<BenchConfig> {
    let mut config =
        BenchConfig::new(true).with_suites(vec![SuiteKind::Noise, SuiteKind::Tessellation])?;
    config.noise_levels = vec![0.0, 0.01, 0.02, 0.05, 0.10, 0.20];
    config.noise_faces = 2000;
    config.tessellation_faces = vec![1000, 5000];
    config.seeds = 1;
    Ok(config)
}

/// Per vertex, the adaptive support's estimate with area- or Max-weighted normals, whichever
/// gives the fixed fit the smaller IRLS scale there (`normalpick`, `AD_MID` meshes): RMS of H
/// of area, Max and the choice, per cell.
fn normal_pick() -> curvest::Result<()> {
    let config = mid_config()?;
    let (plans, _) = eval::plans(&config)?;
    let fixed = fixed_estimator();
    let adaptive = adaptive_estimator();
    println!("suite,surface,tessellation,faces,noise,area,max,pick,pick_share,pick_fixed_area,pick_fixed_max,pick_fixed");
    for plan in plans {
        let c = &plan.condition;
        let bm = eval::bench_mesh(&config, c, plan.seeds[0])?;
        let ga = curvest::geometry::MeshGeometry::new(&bm.mesh, NormalWeighting::Area);
        let gm = curvest::geometry::MeshGeometry::new(&bm.mesh, NormalWeighting::Max);
        let (fa, fm) = (
            fixed.estimate(Surface::Mesh(&ga))?,
            fixed.estimate(Surface::Mesh(&gm))?,
        );
        let (aa, am) = (
            adaptive.estimate(Surface::Mesh(&ga))?,
            adaptive.estimate(Surface::Mesh(&gm))?,
        );
        let sigma = |f: &CurvatureField| {
            f.diagnostics
                .iter()
                .find(|c| c.name == "sigma")
                .map(|c| c.values.clone())
                .unwrap_or_default()
        };
        let (sa, sm) = (sigma(&fa), sigma(&fm));
        let idx: Vec<usize> = (0..bm.mesh.vertex_count())
            .filter(|&i| !bm.exclude[i] && bm.truth[i].is_some())
            .collect();
        let pick: Vec<bool> = (0..bm.mesh.vertex_count())
            .map(|i| matches!((sa[i], sm[i]), (Some(a), Some(m)) if m < a))
            .collect();
        let rms = |get: &dyn Fn(usize) -> Option<f64>| {
            let v: Vec<f64> = idx.iter().filter_map(|&i| get(i)).collect();
            (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
        };
        let dh = |f: &CurvatureField, i: usize| Some(f.values[i]?.mean() - bm.truth[i]?.mean());
        println!(
            "{},{},{},{},{},{:.4e},{:.4e},{:.4e},{:.3},{:.4e},{:.4e},{:.4e}",
            c.suite.name(),
            c.surface,
            c.tessellation,
            c.target_faces,
            c.noise,
            rms(&|i| dh(&aa, i)),
            rms(&|i| dh(&am, i)),
            rms(&|i| dh(if pick[i] { &am } else { &aa }, i)),
            idx.iter().filter(|&&i| pick[i]).count() as f64 / idx.len().max(1) as f64,
            rms(&|i| dh(&fa, i)),
            rms(&|i| dh(&fm, i)),
            rms(&|i| dh(if pick[i] { &fm } else { &fa }, i)),
        );
    }
    Ok(())
}

/// The fixed robust fit's radii the per-vertex bound chooses from, in units of `h`.
const BOUND_FACTORS: &[f64] = &[1.5, 2.25, 3.0, 3.375, 4.5, 5.0625, 6.75];

/// The per-vertex hindsight bound of any support rule (`bound OUT.csv`, on the `AD_MID`
/// meshes): at each vertex, the least `|dH|` (and separately `|dk1|`, `|dk2|`) over the
/// one-ring fit, the fixed robust fit at each of [`BOUND_FACTORS`] and the adaptive support's
/// own output, chosen knowing the truth. Its RMS is a floor no rule that returns one of these
/// fits per vertex can go below; a cell where even it is above the best other method cannot
/// be won by choosing the support. One row per cell: the best other method and its RMS of H
/// and of k1, the adaptive support's, the best single radius's and the bound's.
fn bound(out: &str) -> curvest::Result<()> {
    use std::io::Write;
    let config = mid_config()?;
    let others = methods()
        .into_iter()
        .filter(|m| !m.name().starts_with("m-est"))
        .collect::<Vec<_>>();
    let mut family: Vec<Box<dyn CurvatureEstimator>> = vec![
        Box::new(Named("m-est-adaptive", Box::new(adaptive_estimator()))),
        create_spec("one-ring", &MethodOptions::default())?,
    ];
    for f in BOUND_FACTORS {
        family.push(create_spec(
            &format!("m-estimation+f{f}"),
            &MethodOptions::default(),
        )?);
    }
    let mut file = std::fs::File::create(out).map_err(|e| curvest::Error::InvalidParameter {
        name: "out",
        reason: e.to_string(),
    })?;
    let mut rows = vec![
        "suite,surface,tessellation,faces,noise,best_other,other_rms_H,adaptive_rms_H,radius_rms_H,bound_rms_H,\
         other_k1,other_rms_k1,adaptive_rms_k1,radius_rms_k1,bound_rms_k1"
            .to_string(),
    ];
    let (plans, _) = eval::plans(&config)?;
    for plan in plans {
        let c = &plan.condition;
        if std::env::var("AD_CLEAN").is_ok() && c.noise > 0.0 {
            continue;
        }
        // `AD_CELL=SURFACE,TESSELLATION,NOISE`: that cell only
        if let Ok(cell) = std::env::var("AD_CELL") {
            if cell != format!("{},{},{}", c.surface, c.tessellation, c.noise) {
                continue;
            }
        }
        let bm = eval::bench_mesh(&config, c, plan.seeds[0])?;
        let g = geometry_for(&bm.mesh)?;
        let fields = |ms: &[Box<dyn CurvatureEstimator>]| {
            ms.iter()
                .map(|m| Ok((m.name().to_string(), m.estimate(Surface::Mesh(&g))?)))
                .collect::<curvest::Result<Vec<_>>>()
        };
        let (fam, oth) = (fields(&family)?, fields(&others)?);
        // per vertex and part (H, k1, k2): the error of each field, `None` where unestimated
        let err = |f: &CurvatureField, i: usize| -> Option<[f64; 3]> {
            let (e, t) = (f.values[i]?, bm.truth[i]?);
            e.is_finite()
                .then(|| [e.mean() - t.mean(), e.k1 - t.k1, e.k2 - t.k2])
        };
        let eval_idx: Vec<usize> = (0..bm.mesh.vertex_count())
            .filter(|&i| !bm.exclude[i] && bm.truth[i].is_some())
            .collect();
        let rms = |f: &CurvatureField, p: usize| {
            let v: Vec<f64> = eval_idx
                .iter()
                .filter_map(|&i| err(f, i))
                .map(|e| e[p])
                .collect();
            (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
        };
        let best = |fs: &[(String, CurvatureField)], p: usize| {
            fs.iter()
                .map(|(n, f)| (n.clone(), rms(f, p)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .expect("methods")
        };
        let bound_of = |p: usize| {
            let mut s = 0.0;
            for &i in &eval_idx {
                let least = fam
                    .iter()
                    .filter_map(|(_, f)| err(f, i))
                    .map(|e| e[p].abs())
                    .fold(f64::INFINITY, f64::min);
                // a vertex no candidate estimated is left out, as the metrics do
                if least.is_finite() {
                    s += least * least;
                }
            }
            (s / eval_idx.len().max(1) as f64).sqrt()
        };
        let (oh, ok1) = (best(&oth, 0), best(&oth, 1));
        let row = format!(
            "{},{},{},{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{},{:.6e},{:.6e},{:.6e},{:.6e}",
            c.suite.name(),
            c.surface,
            c.tessellation,
            c.target_faces,
            c.noise,
            oh.0,
            oh.1,
            rms(&fam[0].1, 0),
            best(&fam[1..], 0).1,
            bound_of(0),
            ok1.0,
            ok1.1,
            rms(&fam[0].1, 1),
            best(&fam[1..], 1).1,
            bound_of(1),
        );
        println!("{row}");
        rows.push(row);
    }
    writeln!(file, "{}", rows.join("\n")).map_err(|e| curvest::Error::InvalidParameter {
        name: "out",
        reason: e.to_string(),
    })?;
    Ok(())
}

fn bench(quick: bool, out: &str) -> curvest::Result<()> {
    let mut config =
        BenchConfig::new(quick).with_suites(vec![SuiteKind::Noise, SuiteKind::Tessellation])?;
    if quick {
        config.noise_levels = vec![0.0, 0.01, 0.02, 0.05, 0.10, 0.20];
    }
    // `AD_MID`: the noise suite at the full protocol's 2,000 faces, tessellations at 1,000 and
    // 5,000 faces, one seed (a middle ground that runs in about 10 minutes on one core)
    if std::env::var("AD_MID").is_ok() {
        config.noise_faces = 2000;
        config.tessellation_faces = vec![1000, 5000];
        config.seeds = 1;
    }
    // `AD_SEEDS`: seeds per noisy condition; `AD_SUITE=noise|tessellation`: that suite only
    if let Some(n) = std::env::var("AD_SEEDS").ok().and_then(|n| n.parse().ok()) {
        config.seeds = n;
    }
    if let Ok(suite) = std::env::var("AD_SUITE") {
        let kind = match suite.as_str() {
            "noise" => SuiteKind::Noise,
            _ => SuiteKind::Tessellation,
        };
        config = config.with_suites(vec![kind])?;
    }
    // `AD_NORMALS=area|max|angle|uniform|jet|hybrid`: every method on those vertex normals
    config = config.with_normal_weighting(geometry_weighting());
    let methods = methods();
    let results = eval::run(&config, &methods, |_, _| {})?;
    eval::write_all(&results, std::path::Path::new(out)).map_err(|e| {
        curvest::Error::InvalidParameter {
            name: "out",
            reason: e.to_string(),
        }
    })?;
    println!("{}", eval::markdown_summary(&results, None));
    Ok(())
}

fn main() -> curvest::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("trace") => trace(
            &args[1],
            args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.0),
            10,
        ),
        Some("scales") => scales(
            &args[1],
            args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.0),
        ),
        Some("zscore") => zscore(args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.02)),
        Some("speed") => speed(args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100_000)),
        Some("crease") => crease(
            &args[1..]
                .iter()
                .filter_map(|s| s.parse().ok())
                .collect::<Vec<f64>>(),
        ),
        Some("normals") => normals(),
        Some("normalpick") => normal_pick(),
        Some("bound") => bound(
            args.get(1)
                .map_or("/tmp/adaptive-bound.csv", String::as_str),
        ),
        Some("bench") => bench(
            args.get(1).is_none_or(|q| q == "quick"),
            args.get(2).map_or("/tmp/adaptive-bench", String::as_str),
        ),
        _ => tail(
            args.get(1).and_then(|s| s.parse().ok()).unwrap_or(5000),
            args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.2),
        ),
    }
}

/// Histogram of the chosen radius (in median edge lengths) and the mean and max |dH| per bin.
#[allow(clippy::needless_range_loop)]
fn debug(m: &curvest::synthetic::SyntheticMesh, est: &dyn CurvatureEstimator) {
    let g = curvest::geometry::MeshGeometry::new(&m.mesh, geometry_weighting());
    let f = est.estimate(Surface::Mesh(&g)).unwrap();
    let el = m.mesh.median_edge_length();
    let col = f
        .diagnostics
        .iter()
        .find(|c| c.name == "support_radius")
        .unwrap();
    let ex = m.exclusion_mask();
    let mut bins = std::collections::BTreeMap::<i64, (usize, f64, f64, usize)>::new();
    for i in 0..m.vertex_count() {
        let (Some(t), Some(e), Some(r)) = (m.curvature[i], f.values[i], col.values[i]) else {
            continue;
        };
        if ex[i] {
            continue;
        }
        let d = (e.mean() - t.mean()).abs();
        let b = bins.entry((r / el * 4.0).round() as i64).or_default();
        b.0 += 1;
        b.1 += d;
        b.2 = b.2.max(d);
        b.3 += (f.status[i] == curvest::field::Status::Fallback) as usize;
    }
    let mut worst: Vec<(f64, usize)> = (0..m.vertex_count())
        .filter(|&i| !ex[i])
        .filter_map(|i| Some(((f.values[i]?.mean() - m.curvature[i]?.mean()).abs(), i)))
        .collect();
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    let samples = f.diagnostics.iter().find(|c| c.name == "samples").unwrap();
    let iters = f
        .diagnostics
        .iter()
        .find(|c| c.name == "iterations")
        .unwrap();
    for &(d, i) in worst.iter().take(8) {
        println!(
            "    worst v{i}: |dH| {d:.3}, H {:.3} true {:.3}, r/l {:.2}, samples {:?}, iterations {:?}, status {:?}",
            f.values[i].unwrap().mean(),
            m.curvature[i].unwrap().mean(),
            col.values[i].unwrap_or(f64::NAN) / el,
            samples.values[i],
            iters.values[i],
            f.status[i]
        );
    }
    for (k, (n, s, mx, fb)) in bins {
        println!(
            "    r/l ~ {:5.2}: {n:5} vertices, mean |dH| {:.4}, max {:.3}, fallback {fb}",
            k as f64 / 4.0,
            s / n as f64,
            mx
        );
    }
}

/// Wall-clock time of the fixed and the adaptive M-estimation on a regular torus with 2% noise.
fn speed(faces: usize) -> curvest::Result<()> {
    let clean = tessellate(
        SurfaceKind::Torus.surface().as_ref(),
        Tessellation::Regular,
        faces,
        0,
    )?;
    let m = clean.with_noise(&Noise::new(0.02, 1)?)?.0;
    // the normals of `AD_NORMALS` (default the project's, hybrid); built before the clocks start
    let g = curvest::geometry::MeshGeometry::new(&m.mesh, geometry_weighting());
    let mut fixed = fixed_estimator();
    // `AD_FTOL`: the fixed fit's IRLS tolerance (for a ratio at equal tolerances)
    if let Some(tol) = std::env::var("AD_FTOL").ok().and_then(|t| t.parse().ok()) {
        fixed = fixed.with_tol(tol)?;
    }
    let adaptive = adaptive_estimator();
    // `AD_RUN=fixed|adaptive`: that estimator only, `AD_RUN=setup` neither (for CPU counters:
    // the setup's count is subtracted)
    let run = std::env::var("AD_RUN").unwrap_or_default();
    let t = std::time::Instant::now();
    if run != "adaptive" && run != "setup" {
        fixed.estimate(Surface::Mesh(&g))?;
    }
    let tf = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    if run != "fixed" && run != "setup" {
        let f = adaptive.estimate(Surface::Mesh(&g))?;
        // `AD_COUNT`: the sums of the diagnostics columns (work done, independent of the load)
        if std::env::var("AD_COUNT").is_ok() {
            for c in &f.diagnostics {
                let sum: f64 = c.values.iter().flatten().sum();
                println!("  {}: sum {sum:.6e}", c.name);
            }
        }
    }
    let ta = t.elapsed().as_secs_f64();
    println!(
        "{} faces: fixed {tf:.2} s, adaptive {ta:.2} s, ratio {:.2}",
        m.mesh.triangles.len(),
        ta / tf
    );
    Ok(())
}

/// The decision of [`Adaptive`], with every vertex's sequence of fits printed once it is made
/// (`trace`).
fn traced(a: &Adaptive, fits: &Fits, last: bool) -> Decision {
    let d = a.decide(fits, last);
    if d != Decision::Continue {
        let mut line = String::new();
        for f in fits {
            let t = f.shape_entries();
            let se = f.std_err.unwrap_or([f64::NAN; 3]);
            line += &format!(
                " | f{:.2} n{} s{:.3} H{:.4} a{:.4}±{:.4} b{:.4}±{:.4} d{:.4}±{:.4}",
                f.factor,
                f.samples,
                f.sigma,
                0.5 * (t[0] + t[2]),
                t[0],
                se[0],
                t[1],
                se[1],
                t[2],
                se[2]
            );
        }
        println!("{d:?}{line}");
    }
    d
}

/// Prints the fits of the first vertices of a regular mesh of `surface` at `level` noise, with
/// the true H (`cargo run --release --example adaptive_compare -- trace SURFACE LEVEL N`).
#[allow(dead_code)]
fn trace(surface: &str, level: f64, n: usize) -> curvest::Result<()> {
    let kind = SurfaceKind::ALL
        .into_iter()
        .find(|k| k.name() == surface)
        .unwrap();
    let faces = std::env::var("AD_FACES")
        .ok()
        .and_then(|f| f.parse().ok())
        .unwrap_or(5000);
    let tess = std::env::var("AD_TESS")
        .ok()
        .and_then(|t| Tessellation::IRREGULAR.into_iter().find(|x| x.name() == t))
        .unwrap_or(Tessellation::Regular);
    let clean = tessellate(kind.surface().as_ref(), tess, faces, 0)?;
    let m = if level > 0.0 {
        clean.with_noise(&Noise::new(level, 1)?)?.0
    } else {
        clean
    };
    let keep: Vec<u32> = (0..m.vertex_count() as u32)
        .step_by(m.vertex_count() / n)
        .collect();
    let sub = curvest::geometry::TriMesh::new(m.mesh.positions.clone(), m.mesh.triangles.clone())?;
    let g = curvest::geometry::MeshGeometry::new(&sub, geometry_weighting());
    let mut est = MEstimation::default().with_support_selector(Hooked(adaptive(), traced));
    if let Some(model) = env_model("AD_JOINT") {
        est.model = model;
    }
    let _ = keep;
    est.estimate(Surface::Mesh(&g))?;
    Ok(())
}

/// The noise scale of [`curvest::curvature::adaptive::noise_scale`] at each radius of the
/// adaptive sequence, against the IRLS-free truth: quantiles of `sigma_k / sigma_2`
/// (`cargo run --release --example adaptive_compare -- scales SURFACE LEVEL`).
fn scales(surface: &str, level: f64) -> curvest::Result<()> {
    use curvest::curvature::adaptive::{noise_scale, StatsScratch};
    use curvest::fit::thin_samples;
    use curvest::fit::{InverseSquaredDistance, SampleBuffer, Sampler, SamplerKind};
    use curvest::neighborhood::{MeshSupport, Neighborhood, SupportOptions, SupportRegion};
    let kind = SurfaceKind::ALL
        .into_iter()
        .find(|k| k.name() == surface)
        .unwrap();
    let clean = tessellate(kind.surface().as_ref(), Tessellation::Regular, 5000, 0)?;
    let m = if level > 0.0 {
        clean.with_noise(&Noise::new(level, 1)?)?.0
    } else {
        clean
    };
    let g = curvest::geometry::MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    let a = Adaptive::DEFAULT;
    let sup = MeshSupport::new(&g, SupportOptions::default().with_factor(a.factor_of(3))?);
    let mut scratch = sup.scratch();
    let (mut nb, mut sub, mut buf, mut st) = (
        Neighborhood::new(),
        Neighborhood::new(),
        SampleBuffer::new(),
        StatsScratch::default(),
    );
    let mut ratios: Vec<Vec<f64>> = vec![Vec::new(); 4];
    for v in (0..m.vertex_count()).step_by(5) {
        sup.gather(v, &mut scratch, &mut nb);
        let Some(frame) = nb.centre_frame() else {
            continue;
        };
        let h = nb.mean_knn_distance;
        let mut s = [f64::NAN; 4];
        for (k, sk) in s.iter_mut().enumerate() {
            let r = a.factor_of(k) * h;
            sub.clone_from(&nb);
            sub.retain_points(|n, i| n.core[i] || n.offsets[i].norm() <= r);
            SamplerKind::Dense.sample(&sub, &frame, &InverseSquaredDistance, &mut buf);
            thin_samples(&mut buf.samples, 600);
            *sk = noise_scale(&buf.samples, &sub.offsets, &frame, h, &mut st).unwrap_or(f64::NAN);
        }
        for k in 0..4 {
            ratios[k].push(s[k] / s[2]);
        }
    }
    for (k, r) in ratios.iter_mut().enumerate() {
        r.retain(|x| x.is_finite());
        r.sort_by(f64::total_cmp);
        let q = |p: f64| {
            r.get((p * (r.len() as f64 - 1.0)) as usize)
                .copied()
                .unwrap_or(f64::NAN)
        };
        println!(
            "step {k}: n {} sigma_k/sigma_2 q05 {:.3} q25 {:.3} q50 {:.3} q75 {:.3} q95 {:.3}",
            r.len(),
            q(0.05),
            q(0.25),
            q(0.5),
            q(0.75),
            q(0.95)
        );
    }
    Ok(())
}

/// The crease table (module docs): per noise level, method and ring from the nearest crease,
/// the mean and 90th percentile of `|k1|` and `|k2|` (the truth is 0 on every face).
fn crease(levels: &[f64]) -> curvest::Result<()> {
    use curvest::curvature::OneRing;
    use curvest::robust::LeastSquares;
    use curvest::synthetic::{ChamferedBox, NoiseDirection};
    let levels = if levels.is_empty() {
        &[0.0, 0.01, 0.02, 0.05][..]
    } else {
        levels
    };
    let seed = std::env::var("AD_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let clean = ChamferedBox::default().mesh()?;
    let methods: Vec<(&str, Box<dyn CurvatureEstimator>)> = vec![
        ("fixed robust", Box::new(fixed_estimator())),
        ("adaptive", Box::new(adaptive_estimator())),
        ("one-ring", Box::new(OneRing::default())),
        (
            "fixed least-squares",
            Box::new(
                MEstimation::default()
                    .with_loss(LeastSquares)
                    .with_leverage(None),
            ),
        ),
    ];
    println!(
        "chamfered box {} vertices, {} faces; normal noise, seed {seed}; |k| x median edge",
        clean.vertex_count(),
        clean.synthetic.mesh.face_count()
    );
    let el = clean.synthetic.mesh.median_edge_length();
    for &level in levels {
        let m = if level > 0.0 {
            let noise = Noise::new(level, seed)?.with_direction(NoiseDirection::Normal);
            clean.with_noise(&noise)?.0
        } else {
            clean.clone()
        };
        let g = geometry_for(&m.synthetic.mesh)?;
        println!("\nnoise {:.0}%", level * 100.0);
        println!(
            "| method | ring | n | mean abs k1 | p90 abs k1 | mean abs k2 | p90 abs k2 | missing |"
        );
        println!("|---|---|---|---|---|---|---|---|");
        for (name, est) in &methods {
            let f = est.estimate(Surface::Mesh(&g))?;
            if std::env::var("AD_TRACE").is_ok() && *name == "adaptive" {
                // ring-1 vertices: chosen support radius (in h) against |k1|
                let col = f.diagnostics.iter().find(|c| c.name == "support_radius");
                let mut hist = std::collections::BTreeMap::<i64, (usize, f64)>::new();
                for i in (0..m.vertex_count()).filter(|&i| m.ring[i] == 1) {
                    let (Some(p), Some(r)) = (f.values[i], col.and_then(|c| c.values[i])) else {
                        continue;
                    };
                    let e = hist.entry((r / el * 4.0).round() as i64).or_default();
                    e.0 += 1;
                    e.1 += p.k1.abs() * el;
                }
                for (r, (n, s)) in hist {
                    println!(
                        "  ring 1, radius {:.2} h: {n} vertices, mean |k1| {:.4}",
                        r as f64 / 4.0,
                        s / n as f64
                    );
                }
            }
            for ring in 1..=6usize {
                let (mut a1, mut a2, mut missing) = (Vec::new(), Vec::new(), 0);
                for i in 0..m.vertex_count() {
                    let r = m.ring[i];
                    if r != ring && !(ring == 6 && r > 6) {
                        continue;
                    }
                    match f.values[i] {
                        Some(p) => {
                            a1.push(p.k1.abs() * el);
                            a2.push(p.k2.abs() * el);
                        }
                        None => missing += 1,
                    }
                }
                let stats = |v: &mut Vec<f64>| {
                    v.sort_by(f64::total_cmp);
                    let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
                    let p90 = v
                        .get((0.9 * (v.len() as f64 - 1.0)).round() as usize)
                        .copied()
                        .unwrap_or(f64::NAN);
                    (mean, p90)
                };
                let ((m1, q1), (m2, q2)) = (stats(&mut a1), stats(&mut a2));
                println!(
                    "| {name} | {}{} | {} | {m1:.4} | {q1:.4} | {m2:.4} | {q2:.4} | {missing} |",
                    ring,
                    if ring == 6 { "+" } else { "" },
                    a1.len()
                );
            }
        }
    }
    Ok(())
}

/// The fits of every vertex, as `zscore` collects them.
type FitLog = std::sync::Arc<std::sync::Mutex<Vec<Vec<curvest::curvature::adaptive::RadiusFit>>>>;

/// Calibration of the standard errors on the unit sphere (truth `a = d = 1`, `b = 0` in every
/// frame, up to the sign convention): per radius (the initial one-ring candidate as one row),
/// the mean error, RMS error against RMS standard error, the median `|z|` of
/// `z = error / standard error` (0.67 for a normal law), its 95% quantile (1.96) and the share
/// of fits whose three entries are all within 2 standard errors
/// (`cargo run --release --example adaptive_compare -- zscore LEVEL`; `AD_FACES`, `AD_TESS`).
fn zscore(level: f64) -> curvest::Result<()> {
    let faces = std::env::var("AD_FACES")
        .ok()
        .and_then(|f| f.parse().ok())
        .unwrap_or(5000);
    let tess = std::env::var("AD_TESS")
        .ok()
        .and_then(|t| Tessellation::IRREGULAR.into_iter().find(|x| x.name() == t))
        .unwrap_or(Tessellation::Regular);
    let clean = tessellate(SurfaceKind::Sphere.surface().as_ref(), tess, faces, 0)?;
    let m = if level > 0.0 {
        clean.with_noise(&Noise::new(level, 1)?)?.0
    } else {
        clean
    };
    let g = curvest::geometry::MeshGeometry::new(&m.mesh, NormalWeighting::Area);
    let log = FitLog::default();
    // every radius fitted, and each vertex's full sequence of fits recorded
    let record = log.clone();
    let est = MEstimation::default().with_support_selector(Hooked(
        adaptive(),
        move |a: &Adaptive, fits: &Fits, last: bool| {
            if !last {
                return Decision::Continue;
            }
            record.lock().unwrap().push(fits.to_vec());
            a.decide(fits, last)
        },
    ));
    let _ = est.estimate(Surface::Mesh(&g))?;
    let all = log.lock().unwrap().clone();
    // the sign of the curvature in the fit's convention: that of the median a of the last fits
    let mut a: Vec<f64> = all
        .iter()
        .filter_map(|f| f.last().map(|f| f.x[0]))
        .collect();
    a.sort_by(f64::total_cmp);
    let sign = a[a.len() / 2].signum();
    let mut rows: std::collections::BTreeMap<(bool, i64), Vec<[f64; 6]>> = Default::default();
    for fits in &all {
        for f in fits {
            let Some(se) = f.std_err else { continue };
            let t = f.shape_entries();
            let key = if f.initial {
                0
            } else {
                (f.factor * 100.0).round() as i64
            };
            rows.entry((f.initial, key)).or_default().push([
                t[0] - sign,
                t[1],
                t[2] - sign,
                se[0],
                se[1],
                se[2],
            ]);
        }
    }
    println!("sphere {} at {level}: {} vertices", tess.name(), all.len());
    for ((init, fac), v) in rows {
        let n = v.len() as f64;
        let rms = |k: usize| (v.iter().map(|r| r[k] * r[k]).sum::<f64>() / n).sqrt();
        let cover = v
            .iter()
            .filter(|r| (0..3).all(|k| r[k].abs() <= 2.0 * r[k + 3]))
            .count() as f64
            / n;
        let mut z: Vec<f64> = v
            .iter()
            .flat_map(|r| (0..3).map(move |k| (r[k] / r[k + 3]).abs()))
            .collect();
        z.sort_by(f64::total_cmp);
        println!(
            "{:>9} n {:5}: mean err a {:+.4} | rms err a {:.4} b {:.4} | rms se a {:.4} b {:.4} | med|z| {:.2} q95|z| {:.2} | 2se-cover {:.2}",
            if init { "initial".to_string() } else { format!("f {:.2}", fac as f64 / 100.0) },
            v.len(),
            v.iter().map(|r| r[0]).sum::<f64>() / n,
            rms(0),
            rms(1),
            rms(3),
            rms(4),
            z[z.len() / 2],
            z[(0.95 * (z.len() - 1) as f64) as usize],
            cover
        );
    }
    Ok(())
}
