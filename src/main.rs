//! The `curvest` command line: `info`, `estimate`, `normals`, `smooth`, `render`, `demo`,
//! `bench`.
//!
//! Exit codes: 0 success, 1 bad input (the message names the file, the line or element, and the
//! problem) or another runtime failure, 2 bad usage (clap's own errors, unsupported option
//! combinations, no estimator available for the chosen method).

mod demo;
mod denoise_cli;
mod render_cmd;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use curvest::cloud::{
    CloudNormalOptions, NormalMethod, NormalReport, NormalSource, DEFAULT_NORMAL_K,
};
use curvest::curvature::{CurvatureEstimator, Surface};
use curvest::field::{Column, CurvatureField, Status};
use curvest::geometry::validate::{validate_cloud, validate_mesh};
use curvest::geometry::{NormalWeighting, Point3, PointCloud, Topology, Vec3};
use curvest::io::{self, LoadOptions, Loaded, PlyEncoding, PlyGeometry, Shape};
use curvest::pipeline::{CloudPipeline, CloudRun, MeshPipeline};
use indicatif::ProgressBar;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

#[derive(Parser, Debug)]
#[command(
    name = "curvest",
    version,
    about = "Robust curvature estimation on triangle meshes and point clouds"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Read a mesh or point cloud and print its validation report and timings.
    Info(InfoArgs),
    /// Estimate curvature per vertex and write it as CSV or PLY.
    Estimate(EstimateArgs),
    /// Robust vertex normals of a mesh (rejecting the faces beyond a crease), as CSV or PLY.
    Normals(denoise_cli::NormalsArgs),
    /// Feature-preserving smoothing of a mesh (robust face-normal filtering, then a vertex
    /// update), written as PLY.
    Smooth(denoise_cli::SmoothArgs),
    /// Run the built-in demonstration (no input file needed).
    Demo(demo::DemoArgs),
    /// Draw a shaded picture of a mesh or point cloud coloured by curvature (PNG).
    Render(render_cmd::RenderArgs),
    /// Benchmarks of the project.
    #[command(subcommand)]
    Bench(BenchCommand),
}

#[derive(Subcommand, Debug)]
enum BenchCommand {
    /// The accuracy bench of thesis ch. 6: analytic surfaces, noise and tessellation suites,
    /// every method, CSV + markdown + plots in --out.
    Accuracy(AccuracyCliArgs),
    /// Writes the accuracy bench's meshes (OFF, named by a hash of their content) and a
    /// manifest into OUT/meshes, for other tools to run on (scripts/peers.py); their values in
    /// OUT/peers/NAME are then scored by `bench accuracy --peers OUT`.
    Export(ExportCliArgs),
    /// The cloud suite (issue 24): scan-like clouds of five surfaces, the pipeline's RMS H with
    /// PCA and jet normals against plain jet fits at k = 20, 50, 150; CSV + markdown + SVG in
    /// --out.
    Clouds(CloudsCliArgs),
    /// The speed bench (issue 28): the whole `estimate` process (binary PLY in, CSV out) per
    /// method on regular tori of the given sizes, clean or noisy, and on point clouds of their
    /// vertices, one child process per run; prints the stage times, throughput and peak
    /// memory, and writes them to OUT/speed.md.
    Speed(SpeedCliArgs),
    /// One run of the speed bench: `estimate` with the same options, then one line of stage
    /// times and peak memory on stdout.
    #[command(hide = true)]
    SpeedRun(EstimateArgs),
    /// The calibration of the default fit's standard errors (issue 29): coverage of H, k1 and
    /// k2 by estimate +- z se at nominal levels 50% to 99%, per surface, tessellation and noise
    /// level; CSV + markdown + reliability plots (SVG) in --out.
    Calibration(CalibrationCliArgs),
    /// Self-consistency (issue 30): per mesh, the change of H x L (L the median edge) between
    /// the mesh and copies with Gaussian noise of --level x L, with the default pipeline;
    /// prints RMS, 99th percentile, maximum and the vertices given the status `thin`.
    Stability(StabilityCliArgs),
}

#[derive(Args, Debug)]
struct StabilityCliArgs {
    /// Mesh files.
    #[arg(required = true)]
    meshes: Vec<PathBuf>,
    /// Method (an `estimate --method` name, optionally `@R` for a ball radius).
    #[arg(long, default_value = "m-estimation")]
    method: String,
    /// Noise standard deviation per axis, as a fraction of the median edge.
    #[arg(long, value_parser = positive_f64, default_value_t = 0.01)]
    level: f64,
    /// Noise seeds 1..=N.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..), default_value_t = 3)]
    seeds: u64,
    /// Also print the N vertices that move most, with their sample counts and support radii.
    #[arg(long, default_value_t = 0)]
    top: usize,
    /// Vertex-normal weighting.
    #[arg(long, value_enum, default_value_t = NormalsName::Hybrid)]
    normals: NormalsName,
}

/// `curvest bench stability`.
fn bench_stability(a: &StabilityCliArgs) -> Result<()> {
    use curvest::curvature::registry::{create_spec, MethodOptions};
    use curvest::io::{load, LoadOptions, Shape};
    let est =
        create_spec(&a.method, &MethodOptions::default()).map_err(|e| usage(e.to_string()))?;
    let pipeline = curvest::pipeline::MeshPipeline::default().with_weighting(a.normals.into());
    println!(
        "bench stability: {}, {} normals, noise {} L per axis, seeds 1..={}\n\
         | mesh | vertices | RMS dH L | p99 | max | thin | no estimate | RMS with thin |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        a.method,
        value_name(a.normals),
        a.level,
        a.seeds
    );
    let fmt = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.2}"));
    for path in &a.meshes {
        let Shape::Mesh(mesh) = load(path, &LoadOptions::default())?.shape else {
            anyhow::bail!(
                "{}: a point cloud; bench stability takes meshes",
                path.display()
            );
        };
        let s = curvest::eval::stability::stability(
            &mesh,
            est.as_ref(),
            &pipeline,
            a.level,
            a.seeds,
            a.top,
        )?;
        let name = path.file_stem().unwrap_or_default().to_string_lossy();
        println!(
            "| {name} | {} | {:.4} | {:.4} | {:.3} | {} | {} | {:.4} |",
            s.vertices, s.rms, s.p99, s.max, s.thin, s.missing, s.rms_all
        );
        for w in &s.worst {
            println!(
                "    seed {} vertex {}: H L {:.3} -> {:.3}, samples {} -> {}, radius/L {} -> {}",
                w.seed,
                w.vertex,
                w.clean,
                w.noisy,
                fmt(w.samples[0]),
                fmt(w.samples[1]),
                fmt(w.radius[0]),
                fmt(w.radius[1]),
            );
        }
    }
    Ok(())
}

#[derive(Args, Debug)]
struct SpeedCliArgs {
    /// Comma-separated sizes: face counts of the meshes (each the nearest regular torus, a
    /// `2n x n` grid), point counts of the cloud.
    #[arg(long, default_value = "10000,100000")]
    sizes: String,
    /// Comma-separated inputs: `torus` (clean), `noisy-torus` (Gaussian noise of 1% of the
    /// median edge), `cloud` (the noisy torus's vertices, no normals; methods that take no
    /// cloud are left out).
    #[arg(long, default_value = "torus")]
    shapes: String,
    /// Comma-separated methods (`estimate --method` names; `m-estimation+fixed` and
    /// `m-estimation+adaptive` set `--support`).
    #[arg(long, default_value = "one-ring,m-estimation+fixed,m-estimation")]
    methods: String,
    /// Worker threads of each run (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    threads: Option<u32>,
    /// Output folder: the inputs (INPUT-SIZE.ply, kept for other tools and profilers) and
    /// speed.md.
    #[arg(long)]
    out: PathBuf,
    /// No progress lines.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Args, Debug)]
struct CalibrationCliArgs {
    /// Seeds per noisy cell.
    #[arg(long, default_value_t = 10)]
    seeds: usize,
    /// Approximate faces per mesh.
    #[arg(long, default_value_t = 2000)]
    faces: usize,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// No progress line.
    #[arg(long, short)]
    quiet: bool,
}

/// A method of `bench speed`: the `--method` name and the `--support` kind, if given.
fn speed_method(spec: &str) -> Result<(String, Option<String>)> {
    let (name, support) = match spec.split_once('+') {
        Some((n, s @ ("fixed" | "adaptive"))) if n == "m-estimation" => (n, Some(s.to_string())),
        Some(_) => {
            return Err(usage(format!(
                "bench speed: method `{spec}`: the only options are m-estimation+fixed and \
                 m-estimation+adaptive"
            )))
        }
        None => (spec, None),
    };
    Method::from_str(name, false)
        .map_err(|_| usage(format!("bench speed: unknown method `{name}`")))?;
    Ok((name.to_string(), support))
}

/// `curvest bench speed`.
fn bench_speed(a: &SpeedCliArgs) -> Result<()> {
    use curvest::eval::speed::{speed_table, SpeedRecord, SpeedRun, SpeedShape};
    let sizes: Vec<usize> = a
        .sizes
        .split(',')
        .map(|s| s.trim().parse().ok().filter(|&n: &usize| n > 0))
        .collect::<Option<_>>()
        .ok_or_else(|| usage(format!("--sizes `{}`: not a list of face counts", a.sizes)))?;
    // (label, (method, support), whether it takes point clouds)
    let methods: Vec<(String, (String, Option<String>), bool)> = a
        .methods
        .split(',')
        .map(|m| {
            let (name, support) = speed_method(m.trim())?;
            let takes_clouds = curvest::curvature::registry::create(&name, &Default::default())
                .is_ok_and(|e| e.supports_clouds());
            Ok((m.trim().to_string(), (name, support), takes_clouds))
        })
        .collect::<Result<_>>()?;
    let shapes: Vec<SpeedShape> = a
        .shapes
        .split(',')
        .map(|s| SpeedShape::from_name(s.trim()))
        .collect::<Option<_>>()
        .ok_or_else(|| {
            usage(format!(
                "--shapes `{}`: not a list of torus, noisy-torus, cloud",
                a.shapes
            ))
        })?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let exe = std::env::current_exe().context("cannot find the curvest binary")?;
    let mut records = Vec::new();
    for (shape, size) in shapes
        .iter()
        .flat_map(|&shape| sizes.iter().map(move |&size| (shape, size)))
    {
        let m = shape.build(size)?;
        let vertices = m.mesh.vertex_count();
        let faces = if shape.is_cloud() {
            vertices
        } else {
            m.mesh.face_count()
        };
        let ply = a.out.join(format!("{}-{faces}.ply", shape.name()));
        {
            let cloud = shape
                .is_cloud()
                .then(|| curvest::geometry::PointCloud::new(m.mesh.positions.clone(), None))
                .transpose()?;
            let geometry = cloud
                .as_ref()
                .map_or_else(|| PlyGeometry::mesh(&m.mesh), PlyGeometry::cloud);
            io::write_ply_path(&ply, &geometry, None, PlyEncoding::BinaryLittleEndian)?;
        }
        drop(m);
        let csv = a.out.join("speed-run.csv");
        for (label, (name, support), takes_clouds) in &methods {
            if shape.is_cloud() && !takes_clouds {
                continue;
            }
            let mut cmd = std::process::Command::new(&exe);
            cmd.args(["bench", "speed-run", "-q", "--method", name])
                .arg(&ply)
                .arg("-o")
                .arg(&csv);
            if let Some(s) = support {
                cmd.args(["--support", s]);
            }
            if let Some(t) = a.threads {
                cmd.args(["--threads", &t.to_string()]);
            }
            let started = Instant::now();
            let out = cmd
                .output()
                .with_context(|| format!("cannot run {}", exe.display()))?;
            let process_seconds = started.elapsed().as_secs_f64();
            let stdout = String::from_utf8_lossy(&out.stdout);
            let run = SpeedRun::from_output(&stdout).filter(|_| out.status.success());
            let Some(run) = run else {
                anyhow::bail!(
                    "bench speed: {label} on {}: the run failed ({}): {}",
                    ply.display(),
                    out.status,
                    String::from_utf8_lossy(&out.stderr).trim()
                );
            };
            if !a.quiet {
                eprintln!(
                    "{} {faces}, {label}: {process_seconds:.3} s, peak {:.0} MB",
                    shape.name(),
                    run.peak() as f64 * 1024.0 / 1e6
                );
            }
            records.push(SpeedRecord {
                shape,
                method: label.clone(),
                faces,
                vertices,
                run,
                process_seconds,
            });
        }
        std::fs::remove_file(&csv).ok();
    }
    let table = speed_table(&records);
    let md = a.out.join("speed.md");
    std::fs::write(
        &md,
        format!("# curvest bench speed\n\n{}\n{table}", machine_line()),
    )
    .with_context(|| format!("cannot write {}", md.display()))?;
    print!("{table}");
    println!("bench speed: wrote {}", md.display());
    Ok(())
}

/// `nproc` and the CPU's model name, for the speed bench's report.
fn machine_line() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("model name"))
                .map(|r| r.trim_start_matches([' ', '\t', ':']).to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let threads = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("Machine: {threads} hardware threads, CPU {cpu}.\n")
}

/// `curvest bench speed-run`: `estimate` with a clock around each stage; prints the
/// [`curvest::eval::speed::SpeedRun`] line.
fn speed_run(args: &EstimateArgs) -> Result<()> {
    let kind = output_kind(args)?;
    let Some(estimator) = make_estimator(args)? else {
        return Err(usage("bench speed-run: no estimator for the method"));
    };
    let mut clock = Clock::start();
    let computed = compute_estimate(args, estimator.as_ref(), &mut clock)?;
    write_estimate(args, kind, &computed)?;
    clock.lap(4);
    println!("{}", clock.run.to_line());
    Ok(())
}

/// The clock of `bench speed-run`: wall time and peak memory at the end of each stage
/// ([`curvest::eval::speed::STAGES`]).
struct Clock {
    run: curvest::eval::speed::SpeedRun,
    last: Instant,
}

impl Clock {
    fn start() -> Self {
        Self {
            run: Default::default(),
            last: Instant::now(),
        }
    }

    /// Ends stage `k` (adding the time since the last lap) and records the peak memory.
    fn lap(&mut self, k: usize) {
        let now = Instant::now();
        self.run.seconds[k] += (now - self.last).as_secs_f64();
        self.run.peak_kib[k] = curvest::eval::speed::peak_rss_kib().unwrap_or(0);
        self.last = now;
    }
}

/// `curvest bench calibration`.
fn bench_calibration(a: &CalibrationCliArgs) -> Result<()> {
    use curvest::eval::calibration::{run_calibration, write_calibration, CalibrationConfig};
    if a.seeds == 0 || a.faces < 50 {
        return Err(usage("--seeds must be at least 1 and --faces at least 50"));
    }
    let config = CalibrationConfig {
        seeds: a.seeds,
        faces: a.faces,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let cells = run_calibration(&config, |done, total| {
        if !a.quiet {
            eprint!("\rbench calibration: mesh {done}/{total}");
        }
    })?;
    if !a.quiet {
        eprintln!();
    }
    let files = write_calibration(&cells, &a.out)
        .with_context(|| format!("cannot write to {}", a.out.display()))?;
    println!(
        "bench calibration: {} cells in {:.1} s; wrote {}",
        cells.len(),
        t.elapsed().as_secs_f64(),
        files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

#[derive(Args, Debug)]
struct ExportCliArgs {
    /// Suite: noise, tessellation, reduced, density, all (or a comma list).
    #[arg(long, default_value = "all")]
    suite: String,
    /// Seeds per noisy condition (default 10; 2 with --quick).
    #[arg(long)]
    seeds: Option<usize>,
    /// The quick configuration's levels, seeds and sizes.
    #[arg(long)]
    quick: bool,
    /// Output folder (the meshes go to OUT/meshes).
    #[arg(long)]
    out: PathBuf,
}

fn bench_export(a: &ExportCliArgs) -> Result<()> {
    let config = curvest::eval::BenchConfig::from_cli(Some(&a.suite), a.seeds, a.quick)
        .map_err(|e| usage(e.to_string()))?;
    let n = curvest::eval::peers::export_meshes(&config, &a.out)?;
    println!(
        "bench export: {n} meshes in {}",
        a.out.join("meshes").display()
    );
    Ok(())
}

#[derive(Args, Debug)]
struct CloudsCliArgs {
    /// Surface points per cloud.
    #[arg(long, default_value_t = 20_000)]
    points: usize,
    /// Seeds per condition.
    #[arg(long, default_value_t = 2)]
    seeds: usize,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// No progress lines.
    #[arg(long, short)]
    quiet: bool,
}

/// `curvest bench clouds`.
fn bench_clouds(a: &CloudsCliArgs) -> Result<()> {
    use curvest::eval::clouds::{run_cloud_suite, write_cloud_results, CloudSuiteConfig};
    let config = CloudSuiteConfig {
        points: a.points,
        seeds: a.seeds.max(1),
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let records = run_cloud_suite(&config, |msg| {
        if !a.quiet {
            eprintln!("{msg} ({:.0} s)", t.elapsed().as_secs_f64());
        }
    })?;
    let files = write_cloud_results(&records, &a.out)
        .with_context(|| format!("cannot write to {}", a.out.display()))?;
    println!(
        "bench clouds: {} records in {:.1} s; wrote {}",
        records.len(),
        t.elapsed().as_secs_f64(),
        files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

#[derive(Args, Debug)]
struct AccuracyCliArgs {
    /// Suite: noise, tessellation, reduced, density, all (or a comma list).
    #[arg(long, default_value = "all")]
    suite: String,
    /// Comma-separated methods (registry names, `name@R` for a ball radius of R mean edge
    /// lengths, `m-estimation+OPT` for a variant such as `+fixed`, the thesis's support,
    /// `oracle` for the analytic reference). The default is every method at its default, the
    /// thesis's fixed support, and the ball methods at 2 and 5 mean edges.
    #[arg(
        long,
        default_value = "m-estimation,m-estimation+fixed,one-ring,rusinkiewicz,meyer,normal-cycle,normal-cycle@2,normal-cycle@5,cubic-fit,integral-invariant,integral-invariant@2,integral-invariant@5,normal-sections"
    )]
    methods: String,
    /// Seeds per noisy condition (default 10; 2 with --quick).
    #[arg(long)]
    seeds: Option<usize>,
    /// Fewer levels, seeds and smaller meshes (under 2 minutes).
    #[arg(long)]
    quick: bool,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Vertex normals shared by every method (meshes).
    #[arg(long, value_enum, default_value_t = NormalsName::Hybrid)]
    normals: NormalsName,
    /// Other tools' values for the bench's meshes (`bench export`, then scripts/peers.py):
    /// every folder in DIR/peers is scored as one more method.
    #[arg(long)]
    peers: Option<PathBuf>,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
    /// Also write comparison sheets (sheet-SURFACE.png: methods x noise levels, one colour
    /// scale per sheet) into --out.
    #[arg(long)]
    sheets: bool,
}

fn bench_accuracy(a: &AccuracyCliArgs) -> Result<()> {
    use curvest::curvature::registry::{create_spec, MethodOptions};
    use curvest::eval::cli::{bench_accuracy, AccuracyArgs, BenchError};
    let args = AccuracyArgs {
        suite: Some(a.suite.clone()),
        methods: a.methods.clone(),
        seeds: a.seeds,
        quick: a.quick,
        out: a.out.clone(),
        normals: Some(a.normals.into()),
        peers: a.peers.clone(),
        sheets: a.sheets,
    };
    let pb = if a.quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(0)
    };
    let opts = MethodOptions::default();
    let outcome = bench_accuracy(
        &args,
        |name| create_spec(name, &opts),
        |done, total| {
            pb.set_length(total as u64);
            pb.set_position(done as u64);
        },
    );
    pb.finish_and_clear();
    let outcome = match outcome {
        Ok(o) => o,
        Err(BenchError::Config(e)) => return Err(usage(e.to_string())),
        Err(e) => return Err(e.into()),
    };
    println!(
        "bench accuracy: {} meshes in {:.1} s; wrote {}",
        outcome.results.conditions.len(),
        outcome.results.elapsed_seconds,
        outcome.files.markdown.display()
    );
    for s in &outcome.sheets {
        println!("  sheet {}", s.display());
    }
    Ok(())
}

#[derive(Args, Debug)]
struct InfoArgs {
    /// Input file (.obj, .ply, .off, .xyz).
    file: PathBuf,
    /// Skip vertices with NaN or infinite coordinates (and their faces) instead of failing.
    #[arg(long)]
    drop_non_finite: bool,
    /// No progress display.
    #[arg(long, short)]
    quiet: bool,
}

/// Curvature estimation methods (DESIGN.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Robust M-estimation (thesis ch. 5), the default.
    MEstimation,
    /// Least-squares fit over the one-ring (thesis ch. 4).
    OneRing,
    /// Rusinkiewicz 2004, per-face fit.
    Rusinkiewicz,
    /// Meyer et al. 2003, discrete operators.
    Meyer,
    /// Normal cycle (Cohen-Steiner and Morvan 2003).
    NormalCycle,
    /// Cubic fit of the height function.
    CubicFit,
    /// Integral invariants.
    IntegralInvariant,
    /// Normal sections.
    NormalSections,
}

/// How normal-variation samples are formed (thesis §5.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SamplerKind {
    /// All pairs of points in the support region.
    Dense,
    /// Mesh edges inside the support region.
    Edge,
}

/// Robust loss functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LossName {
    /// Geman-McClure (thesis default).
    GemanMcclure,
    /// Huber.
    Huber,
    /// Tukey's biweight.
    Tukey,
    /// Cauchy (Lorentzian).
    Cauchy,
    /// Welsch.
    Welsch,
    /// Ordinary least squares (no robustness).
    LeastSquares,
}

/// How the residual scale sigma is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ScaleName {
    /// 1.4826 x median absolute residual, re-estimated every iteration (thesis §5.2).
    Mad,
    /// A fixed sigma given by `--sigma`.
    Fixed,
}

/// Vertex-normal weightings (DESIGN.md §1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum NormalsName {
    /// Area-weighted.
    Area,
    /// Max 1999.
    Max,
    /// Incident angle.
    Angle,
    /// Uniform.
    Uniform,
    /// Cubic height fit over the 2-ring (osculating jet; for noise-free smooth meshes).
    Jet,
    /// The jet where the area-weighted normal differs from it by more than noise explains,
    /// the area-weighted normal where it does not, a blend between (default).
    Hybrid,
    /// The robust jet of the nearest vertices' positions where it agrees with a robust (IRLS)
    /// fit of the 2-ring's face normals that rejects the faces beyond a crease, that fit
    /// elsewhere.
    Robust,
}

impl From<NormalsName> for NormalWeighting {
    fn from(n: NormalsName) -> Self {
        match n {
            NormalsName::Area => NormalWeighting::Area,
            NormalsName::Max => NormalWeighting::Max,
            NormalsName::Angle => NormalWeighting::Angle,
            NormalsName::Uniform => NormalWeighting::Uniform,
            NormalsName::Jet => NormalWeighting::Jet,
            NormalsName::Hybrid => NormalWeighting::Hybrid,
            NormalsName::Robust => NormalWeighting::Robust,
        }
    }
}

/// Parses `x,y,z` (three finite numbers, commas, optional spaces) into a point.
fn point3(s: &str) -> std::result::Result<Point3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("`{s}` is not three comma-separated numbers x,y,z"));
    }
    let mut c = [0.0; 3];
    for (ci, part) in c.iter_mut().zip(&parts) {
        let x: f64 = part
            .parse()
            .map_err(|_| format!("`{part}` in `{s}` is not a number"))?;
        if !x.is_finite() {
            return Err(format!("`{part}` in `{s}` is not finite"));
        }
        *ci = x;
    }
    Ok(Point3::new(c[0], c[1], c[2]))
}

fn positive_f64(s: &str) -> std::result::Result<f64, String> {
    let x: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(format!("`{s}` must be a positive finite number"))
    }
}

/// Options of `curvest estimate` (DESIGN.md §2); defaults are the thesis's, except the
/// softened sample weight (`--weight`).
#[derive(Args, Debug)]
pub struct EstimateArgs {
    /// Input file (.obj, .ply, .off, .xyz).
    pub input: PathBuf,
    /// Output file: .csv (the CSV contract) or .ply (mesh or cloud with per-vertex values and
    /// colours).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Estimation method.
    #[arg(long, value_enum, default_value_t = Method::MEstimation)]
    pub method: Method,
    /// Sample formation for the robust fit.
    #[arg(long, value_enum, default_value_t = SamplerKind::Dense)]
    pub sampler: SamplerKind,
    /// Robust loss.
    #[arg(long, value_enum, default_value_t = LossName::GemanMcclure)]
    pub loss: LossName,
    /// The loss's tuning constant (in units of sigma); the loss's own default when absent.
    #[arg(long, value_parser = positive_f64)]
    pub loss_param: Option<f64>,
    /// Residual scale estimator.
    #[arg(long, value_enum, default_value_t = ScaleName::Mad)]
    pub scale: ScaleName,
    /// The fixed sigma for `--scale fixed`.
    #[arg(long, value_parser = positive_f64)]
    pub sigma: Option<f64>,
    /// Support radius as a multiple of the mean distance to the K nearest points.
    #[arg(long, value_parser = positive_f64, default_value_t = 3.0)]
    pub support_factor: f64,
    /// Support region of the robust fit: `adaptive` (the default: a sequence of radii chosen
    /// per vertex by intersecting confidence intervals) or `fixed` (the thesis: one radius of
    /// `--support-factor` times the local spacing).
    #[arg(long, default_value = "adaptive", value_parser = ["fixed", "adaptive"])]
    pub support: String,
    /// Normal-variation model of the robust fit: `plain` (thesis eq. 4.5, the default),
    /// `joint` (the shape operator with its first derivative as unknowns, which removes the
    /// plain model's first-order bias on asymmetric supports; experimental) or `joint-refit`
    /// (the plain robust fit, then one weighted least-squares solve of the joint model with
    /// its final weights; experimental).
    #[arg(long, default_value = "plain", value_parser = ["plain", "joint", "joint-refit"])]
    pub fit_model: String,
    /// Prior weight of the robust fit's samples: `softened-inverse-squared-distance`
    /// (2 / (d_i^2 + d_j^2 + 2 (0.25 h)^2), the default), `inverse-squared-distance` (the
    /// thesis's 2 / (d_i^2 + d_j^2)) or `uniform`.
    #[arg(long, default_value = "softened-inverse-squared-distance", value_parser = [
        "softened-inverse-squared-distance", "inverse-squared-distance", "uniform"])]
    pub weight: String,
    /// Prune with the thesis's rule on the raw normals (§5.1), without the default outlier
    /// guard (by default a face normal counts against the centre only when it agrees with its
    /// own vertex's normal, and a centre normal more than 45 degrees from the mean of its
    /// core's is replaced by that mean). Ignored with `--support adaptive`, whose guard is
    /// always on.
    #[arg(long)]
    pub thesis_normals: bool,
    /// K, the number of nearest points defining the local spacing.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), default_value_t = 6)]
    pub knn: u32,
    /// Maximum IRLS iterations.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), default_value_t = 50)]
    pub max_iter: u32,
    /// Convergence tolerance on the relative change of the parameters (with `--support
    /// adaptive` the fits stop at the looser of this and 1e-6, `Adaptive::DEFAULT_TOL`).
    #[arg(long, value_parser = positive_f64, default_value_t = 1e-10)]
    pub tol: f64,
    /// Acceleration of the IRLS iteration: `anderson` (safeguarded Anderson acceleration,
    /// depth 3; the default), `anderson:M` (depth M, 1 to 8) or `none` (the thesis's plain
    /// iteration). It changes the path and the number of iterations, not the convergence test.
    #[arg(long, default_value = "anderson")]
    pub irls_acceleration: String,
    /// Worker threads (a local pool; results are identical for any count). Default: all cores.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
    /// Vertex-normal weighting (meshes).
    #[arg(long, value_enum, default_value_t = NormalsName::Hybrid)]
    pub normals: NormalsName,
    /// Treat a mesh file as a point cloud: its faces are ignored and its vertices take the
    /// point-cloud path (normals by `--cloud-normals`, kd-tree support), so that mesh and
    /// cloud results can be compared on the same vertices. XYZ files and PLY files without
    /// faces take that path anyway.
    #[arg(long)]
    pub as_cloud: bool,
    /// Point clouds: compute normals (PCA of the --normal-k nearest points, oriented by
    /// propagation) even when the file gives some (PLY nx ny nz, XYZ with 6 columns), which
    /// are otherwise used as they are.
    #[arg(long)]
    pub recompute_normals: bool,
    /// Point clouds: the scanner position x,y,z; computed normals then face it (per connected
    /// component) instead of pointing outward.
    #[arg(long, value_parser = point3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub viewpoint: Option<Point3>,
    /// Point clouds: the number of nearest points (the point itself included) for computed
    /// normals; at least 3. Default 12 (see `curvest::cloud::DEFAULT_NORMAL_K`).
    #[arg(long, value_parser = clap::value_parser!(u32).range(3..), value_name = "K")]
    pub normal_k: Option<u32>,
    /// Point clouds: how computed normals are estimated: `jet` (a robust osculating jet at a
    /// scale chosen per point; points far off their fitted surface get the status `outlier`)
    /// or `pca` (PCA of the --normal-k nearest points). See `curvest::cloud::NormalMethod`.
    #[arg(long, value_name = "METHOD")]
    pub cloud_normals: Option<String>,
    /// Also estimate the derivatives of curvature (columns dk_111 ... dk_222).
    #[arg(long)]
    pub derivatives: bool,
    /// Skip vertices with NaN or infinite coordinates (and their faces) instead of failing.
    #[arg(long)]
    pub drop_non_finite: bool,
    /// Meshes: keep the file's winding. By default every connected component is oriented
    /// coherently (closed ones outward, open ones by the majority of the file's winding; see
    /// `curvest::geometry::orient`), with a note counting the faces flipped.
    #[arg(long)]
    pub keep_orientation: bool,
    /// Write PLY output as ASCII instead of binary little endian.
    #[arg(long)]
    pub ascii: bool,
    /// No progress display and no notes (warnings and errors are still printed).
    #[arg(long, short)]
    pub quiet: bool,
}

/// Bad usage: exit code 2.
#[derive(Debug)]
struct Usage(String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

fn usage(msg: impl Into<String>) -> anyhow::Error {
    Usage(msg.into()).into()
}

/// The one place that maps the command line to an estimator, through the library's registry
/// (`curvest::curvature::registry`). `None` while no estimator for the method is available.
fn make_estimator(args: &EstimateArgs) -> Result<Option<Box<dyn CurvatureEstimator>>> {
    use curvest::curvature::registry::{self, MethodOptions};
    use curvest::neighborhood::SupportOptions;
    use curvest::robust::{FixedScale, LossKind, Mad, ScaleKind};
    let name = value_name(args.method);
    if !registry::METHODS.iter().any(|m| m.name == name) {
        return Ok(None);
    }
    let bad = |e: curvest::Error| usage(e.to_string());
    let opts = MethodOptions {
        sampler: match args.sampler {
            SamplerKind::Dense => curvest::fit::SamplerKind::Dense,
            SamplerKind::Edge => curvest::fit::SamplerKind::Edge,
        },
        loss: LossKind::from_name(&value_name(args.loss), args.loss_param).map_err(bad)?,
        scale: match args.scale {
            ScaleName::Mad => ScaleKind::Mad(Mad::DEFAULT),
            ScaleName::Fixed => {
                ScaleKind::Fixed(FixedScale::new(args.sigma.unwrap_or(0.0)).map_err(bad)?)
            }
        },
        support: SupportOptions::default()
            .with_factor(args.support_factor)
            .and_then(|s| s.with_knn(args.knn as usize))
            .map(|s| s.with_robust_normals(!args.thesis_normals))
            .map_err(bad)?,
        support_kind: curvest::curvature::SupportKind::from_name(&args.support).map_err(bad)?,
        fit_model: curvest::fit::FitModel::from_name(&args.fit_model).map_err(bad)?,
        weight: curvest::fit::WeightKind::from_name(&args.weight).map_err(bad)?,
        max_iter: args.max_iter as usize,
        tol: args.tol,
        acceleration: curvest::robust::Acceleration::from_name(&args.irls_acceleration)
            .map_err(bad)?,
        derivatives: args.derivatives,
        radius: None,
        surface_stats: None,
    };
    Ok(Some(registry::create(&name, &opts).map_err(bad)?))
}

/// The command-line name of a clap value.
fn value_name<T: ValueEnum>(v: T) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

/// A spinner on stderr with `msg`, hidden when `quiet` or when stderr is not a terminal.
fn spinner(quiet: bool, msg: String) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new_spinner();
    pb.set_message(msg);
    pb.enable_steady_tick(Duration::from_millis(100));
    pb
}

fn load_with_progress(
    path: &Path,
    drop_non_finite: bool,
    quiet: bool,
) -> Result<(Loaded, Duration)> {
    let pb = spinner(quiet, format!("reading {}", path.display()));
    let t = Instant::now();
    let r = io::load(
        path,
        &LoadOptions::default().with_drop_non_finite(drop_non_finite),
    );
    pb.finish_and_clear();
    Ok((r?, t.elapsed()))
}

fn info(args: &InfoArgs) -> Result<()> {
    let (loaded, load_time) = load_with_progress(&args.file, args.drop_non_finite, args.quiet)?;
    println!("file {} ({})", args.file.display(), loaded.format.name());
    print!("{}", loaded.notes);
    let pb = spinner(args.quiet, "validating".into());
    let mut topology_time = None;
    let t = Instant::now();
    match &loaded.shape {
        Shape::Mesh(m) => {
            let topo = Topology::new(m);
            topology_time = Some(t.elapsed());
            let report = validate_mesh(m, &topo);
            let oriented = curvest::geometry::orient::orient(m, &topo);
            pb.finish_and_clear();
            print!("{report}");
            println!("orientation (applied by estimate unless --keep-orientation)");
            println!("  {}", oriented.report);
        }
        Shape::Cloud(c) => {
            let report = validate_cloud(c);
            pb.finish_and_clear();
            print!("{report}");
        }
    }
    let total = t.elapsed();
    println!("timings");
    println!("  load                   {:.3} s", load_time.as_secs_f64());
    if let Some(tt) = topology_time {
        println!("  topology               {:.3} s", tt.as_secs_f64());
        println!(
            "  validate               {:.3} s",
            (total - tt).as_secs_f64()
        );
    } else {
        println!("  validate               {:.3} s", total.as_secs_f64());
    }
    Ok(())
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum OutputKind {
    Csv,
    Ply,
}

/// The output kind from `-o`'s extension.
fn output_kind(args: &EstimateArgs) -> Result<OutputKind> {
    Ok(
        match args
            .output
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("csv") => OutputKind::Csv,
            Some("ply") => OutputKind::Ply,
            _ => {
                return Err(usage(format!(
                    "output {}: the extension must be .csv or .ply",
                    args.output.display()
                )))
            }
        },
    )
}

fn estimate(args: &EstimateArgs) -> Result<()> {
    let kind = output_kind(args)?;
    if args.scale == ScaleName::Fixed && args.sigma.is_none() {
        return Err(usage("--scale fixed needs --sigma VALUE"));
    }
    if io::Format::from_path(&args.input).is_none() {
        return Err(usage(format!(
            "input {}: the extension must be .obj, .ply, .off or .xyz",
            args.input.display()
        )));
    }
    let Some(estimator) = make_estimator(args)? else {
        return Err(usage(format!(
            "no estimator is available for method `{}` yet",
            args.method
                .to_possible_value()
                .map(|v| v.get_name().to_string())
                .unwrap_or_default()
        )));
    };
    run_estimate(args, kind, estimator.as_ref())
}

/// The normal options of the cloud path, from the command line.
fn cloud_normal_options(args: &EstimateArgs) -> Result<CloudNormalOptions> {
    let bad = |e: curvest::Error| usage(e.to_string());
    CloudNormalOptions::default()
        .with_k(args.normal_k.map_or(DEFAULT_NORMAL_K, |k| k as usize))
        .and_then(|o| o.with_viewpoint(args.viewpoint))
        .map(|o| o.with_recompute(args.recompute_normals))
        .and_then(|o| match &args.cloud_normals {
            Some(name) => NormalMethod::from_name(name).map(|m| o.with_method(m)),
            None => Ok(o),
        })
        .map_err(bad)
}

/// The options that only the cloud path reads, by their command-line names, when given.
fn cloud_only_options(args: &EstimateArgs) -> Vec<&'static str> {
    let mut v = Vec::new();
    if args.recompute_normals {
        v.push("--recompute-normals");
    }
    if args.viewpoint.is_some() {
        v.push("--viewpoint");
    }
    if args.normal_k.is_some() {
        v.push("--normal-k");
    }
    if args.cloud_normals.is_some() {
        v.push("--cloud-normals");
    }
    v
}

/// The note printed for the normals of the cloud path.
fn normal_note(report: &NormalReport, options: &CloudNormalOptions, points: usize) -> String {
    match report.source {
        NormalSource::Given => format!(
            "note: normals: the {points} given in the file, used as they are (normalised; \
             --recompute-normals to compute them); {} zero or not finite\n",
            report.degenerate
        ),
        NormalSource::Computed => format!(
            "note: normals: computed by {} and oriented by propagation \
             over {} connected component{}, {} flipped to {}; {} degenerate (coincident or \
             collinear neighbours){}\n",
            match options.method {
                NormalMethod::Pca => format!("PCA of the {} nearest points", options.k),
                NormalMethod::Jet => format!(
                    "a robust jet on {:?} nearest points (chosen per point)",
                    options.jet.ladder
                ),
            },
            report.components,
            if report.components == 1 { "" } else { "s" },
            report.flipped_components,
            if options.viewpoint.is_some() {
                "face the viewpoint"
            } else {
                "point outward"
            },
            report.degenerate,
            if options.method == NormalMethod::Jet {
                format!("; {} outliers", report.outliers)
            } else {
                String::new()
            }
        ),
    }
}

/// The cloud path: unit normals by [`prepare_cloud`] (given ones kept unless
/// `--recompute-normals`), then the estimator on [`Surface::Cloud`]. Prints the normal report
/// as a note (unless `--quiet`) and warns about points left without a normal.
fn estimate_cloud(
    args: &EstimateArgs,
    cloud: &PointCloud,
    estimator: &dyn CurvatureEstimator,
    pool: &rayon::ThreadPool,
    clock: &mut Clock,
) -> Result<CloudRun> {
    let options = cloud_normal_options(args)?;
    if (cloud.normals.is_none() || options.recompute) && cloud.len() < options.needed_k() {
        return Err(usage(format!(
            "{}: {} points, fewer than the {} nearest points that computed normals need \
             (lower --normal-k)",
            args.input.display(),
            cloud.len(),
            options.needed_k()
        )));
    }
    let pipeline = CloudPipeline::new(options.clone());
    let pb = spinner(args.quiet, "estimating normals".into());
    let prepared = pool.install(|| pipeline.prepare(estimator, cloud));
    pb.finish_and_clear();
    let prepared =
        prepared.with_context(|| format!("{}: cannot prepare the cloud", args.input.display()))?;
    clock.lap(2);
    let n = cloud.len();
    if !args.quiet {
        eprint!("{}", normal_note(&prepared.report, &options, n));
    }
    if prepared.report.degenerate > 0 {
        eprintln!(
            "warning: {} of {n} points have no usable normal ({}); they get no estimate",
            prepared.report.degenerate,
            match prepared.report.source {
                NormalSource::Given => "the given normal is zero or not finite",
                NormalSource::Computed => "their nearest points are coincident or collinear",
            }
        );
    }
    let pb = spinner(
        args.quiet,
        format!("estimating curvature ({})", estimator.name()),
    );
    let run = pool.install(|| pipeline.estimate(estimator, prepared));
    pb.finish_and_clear();
    let run = run?;
    if args.derivatives && run.field.derivatives.is_none() {
        eprintln!(
            "warning: method `{}` gives no curvature derivatives on point clouds; \
             the dk columns are not written",
            estimator.name()
        );
    }
    Ok(run)
}

/// Everything `estimate` does once the options are checked and the estimator chosen: load,
/// compute normals, estimate in a local thread pool, warn about missing estimates, write.
///
/// Point clouds (XYZ, PLY without faces) and meshes under `--as-cloud` take the cloud path
/// ([`estimate_cloud`]); meshes the mesh path (vertex normals by `--normals`).
fn run_estimate(
    args: &EstimateArgs,
    kind: OutputKind,
    estimator: &dyn CurvatureEstimator,
) -> Result<()> {
    let computed = compute_estimate(args, estimator, &mut Clock::start())?;
    write_estimate(args, kind, &computed)
}

/// What the estimate path computes before writing (also the input of `render`).
struct Computed {
    /// The file as read.
    loaded: Loaded,
    /// The cloud of a mesh file's vertices under `--as-cloud`.
    as_cloud: Option<PointCloud>,
    /// The curvature.
    field: CurvatureField,
    /// The normals of the cloud path.
    cloud_normals: Option<Vec<Vec3>>,
    /// The coherently oriented mesh where it differs from the file's (faces were reversed),
    /// which the PLY output writes.
    oriented: Option<curvest::geometry::TriMesh>,
}

impl Computed {
    /// The cloud the cloud path ran on, if it did.
    fn cloud(&self) -> Option<&PointCloud> {
        match (&self.as_cloud, &self.loaded.shape) {
            (Some(c), _) | (None, Shape::Cloud(c)) => Some(c),
            _ => None,
        }
    }
}

/// Load, compute normals, estimate in a local thread pool, warn about missing estimates.
fn compute_estimate(
    args: &EstimateArgs,
    estimator: &dyn CurvatureEstimator,
    clock: &mut Clock,
) -> Result<Computed> {
    let (mut loaded, _) = load_with_progress(&args.input, args.drop_non_finite, args.quiet)?;
    clock.lap(0);
    if !args.quiet {
        eprint!("{}", loaded.notes);
    }
    // An extent near the ends of the double range is estimated in a unit of a power of two
    // (curvest::geometry::scale); the file's positions come back before the output.
    fn positions(shape: &mut Shape) -> &mut Vec<curvest::geometry::Point3> {
        match shape {
            Shape::Mesh(m) => &mut m.positions,
            Shape::Cloud(c) => &mut c.positions,
        }
    }
    let unit = curvest::geometry::scale::unit_scale(positions(&mut loaded.shape)).map(|s| {
        let p = positions(&mut loaded.shape);
        let original = std::mem::replace(p, curvest::geometry::scale::scaled(p, s));
        if !args.quiet {
            eprintln!(
                "note: the extent of the coordinates is near the ends of the double range: \
                 estimated in a unit 2^{} times the file's, the output is in the file's units",
                -(s.log2().round() as i64)
            );
        }
        (s, original)
    });
    let as_cloud: Option<PointCloud> = match &loaded.shape {
        Shape::Cloud(_) => None,
        Shape::Mesh(m) if args.as_cloud => {
            if !args.quiet {
                eprintln!(
                    "note: --as-cloud: the {} faces are ignored; the {} vertices are estimated \
                     as a point cloud",
                    m.triangles.len(),
                    m.positions.len()
                );
            }
            Some(PointCloud::new(m.positions.clone(), None)?)
        }
        Shape::Mesh(_) => {
            let given = cloud_only_options(args);
            if !given.is_empty() {
                return Err(usage(format!(
                    "{}: {} appl{} to point clouds, and the file is a mesh (add --as-cloud to \
                     ignore its faces)",
                    args.input.display(),
                    given.join(", "),
                    if given.len() == 1 { "ies" } else { "y" }
                )));
            }
            None
        }
    };
    let cloud: Option<&PointCloud> = match (&as_cloud, &loaded.shape) {
        (Some(c), _) | (None, Shape::Cloud(c)) => Some(c),
        _ => None,
    };
    if cloud.is_some() && !estimator.supports_clouds() {
        return Err(usage(format!(
            "{}: {}, and method `{}` runs on meshes only",
            args.input.display(),
            if matches!(loaded.shape, Shape::Cloud(_)) {
                "the file is a point cloud"
            } else {
                "--as-cloud asks for the point-cloud path"
            },
            estimator.name()
        )));
    }
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        pool = pool.num_threads(n as usize);
    }
    let pool = pool.build().context("cannot start the worker threads")?;
    // Meshes are oriented coherently unless --keep-orientation (DESIGN.md §2).
    let pipeline = MeshPipeline::default()
        .with_weighting(args.normals.into())
        .with_keep_orientation(args.keep_orientation)
        .with_derivatives(args.derivatives);
    let (oriented, mut topology) = match (&loaded.shape, cloud) {
        (Shape::Mesh(m), None) => pipeline.orient(m),
        _ => (None, None),
    };
    if let Some(o) = &oriented {
        if !args.quiet {
            eprintln!(
                "note: orientation: {} (--keep-orientation keeps the file's winding)",
                o.report
            );
        }
        if o.report.non_orientable_components > 0 {
            let flagged = o.non_orientable_vertex.iter().filter(|&&b| b).count();
            eprintln!(
                "warning: {} non-orientable component{} ({} seam edge{}): the sign of the \
                 curvature of its {flagged} vertices follows a local orientation (status \
                 non-orientable)",
                o.report.non_orientable_components,
                if o.report.non_orientable_components == 1 {
                    ""
                } else {
                    "s"
                },
                o.report.seam_edges,
                if o.report.seam_edges == 1 { "" } else { "s" },
            );
        }
    }
    clock.lap(1);
    let (field, cloud_normals) = match (&loaded.shape, cloud) {
        (_, Some(c)) => {
            let run = estimate_cloud(args, c, estimator, &pool, clock)?;
            (run.field, Some(run.normals))
        }
        (Shape::Mesh(m), None) => {
            let m = oriented.as_ref().map_or(m, |o| &*o.mesh);
            let pb = spinner(
                args.quiet,
                format!("estimating curvature ({})", estimator.name()),
            );
            let field = pool.install(|| -> Result<CurvatureField> {
                let split = pipeline.fans(m, &mut topology);
                let m = split.as_ref().map_or(m, |s| &s.mesh);
                let g = pipeline.geometry(
                    m,
                    oriented.as_ref(),
                    split.as_ref(),
                    topology.take(),
                    None,
                )?;
                clock.lap(2);
                let mut field = estimator.estimate(Surface::Mesh(&g))?;
                let (flagged, _) =
                    pipeline.finish(&mut field, &g, oriented.as_ref(), split.as_ref());
                let thin = field.status.iter().filter(|&&s| s == Status::Thin).count();
                if thin > 0 {
                    eprintln!(
                        "warning: {thin} vertices lie on a part thinner than the support (its \
                         other side within the smallest support ball): a small perturbation can \
                         move their estimate by much more than its size (status thin)"
                    );
                }
                if flagged > 0 {
                    eprintln!(
                        "warning: {flagged} estimated vertices are non-manifold (several fans, or \
                         on an edge of more than two faces): each is estimated on the sheet of its \
                         largest fan, or mixes the sheets where they are joined round it (status \
                         non-manifold)"
                    );
                }
                Ok(field)
            });
            pb.finish_and_clear();
            (field?, None)
        }
        (Shape::Cloud(_), None) => unreachable!("a cloud always takes the cloud path"),
    };
    let mut field = field;
    if let Some((s, _)) = &unit {
        field.scale_lengths(1.0 / s);
    }
    let n = loaded.shape.vertex_count();
    anyhow::ensure!(
        field.len() == n,
        "the estimator returned {} rows for {n} vertices",
        field.len()
    );
    let missing = field.missing_counts();
    if !missing.is_empty() {
        let total: usize = missing.iter().map(|(_, c)| c).sum();
        let parts: Vec<String> = missing
            .iter()
            .map(|(s, c)| format!("{c} {}", s.name()))
            .collect();
        eprintln!(
            "warning: {total} of {n} {} have no estimate ({}); their fields are empty",
            if cloud.is_some() {
                "points"
            } else {
                "vertices"
            },
            parts.join(", ")
        );
    }
    if let Some(kept) = &loaded.notes.kept_vertices {
        field.diagnostics.push(Column {
            name: "file_vertex".into(),
            length_power: 0,
            values: kept.iter().map(|&i| Some(i as f64)).collect(),
        });
    }
    clock.lap(3);
    let mut oriented = oriented.and_then(|o| match o.mesh {
        std::borrow::Cow::Owned(m) => Some(m),
        std::borrow::Cow::Borrowed(_) => None,
    });
    let mut as_cloud = as_cloud;
    if let Some((_, original)) = unit {
        for p in [
            as_cloud.as_mut().map(|c| &mut c.positions),
            oriented.as_mut().map(|m| &mut m.positions),
        ]
        .into_iter()
        .flatten()
        {
            p.clone_from(&original);
        }
        *positions(&mut loaded.shape) = original;
    }
    Ok(Computed {
        loaded,
        as_cloud,
        field,
        cloud_normals,
        oriented,
    })
}

/// Writes what [`compute_estimate`] computed as CSV or PLY.
fn write_estimate(args: &EstimateArgs, kind: OutputKind, computed: &Computed) -> Result<()> {
    let (loaded, field, cloud_normals, oriented) = (
        &computed.loaded,
        &computed.field,
        &computed.cloud_normals,
        &computed.oriented,
    );
    let cloud = computed.cloud();
    let pb = spinner(args.quiet, format!("writing {}", args.output.display()));
    match kind {
        OutputKind::Csv => io::write_csv_path(&args.output, field)?,
        OutputKind::Ply => {
            let geometry = match (&loaded.shape, cloud, cloud_normals) {
                (_, Some(c), Some(normals)) => PlyGeometry {
                    positions: &c.positions,
                    triangles: &[],
                    normals: Some(normals),
                },
                (Shape::Mesh(m), _, _) => PlyGeometry::mesh(oriented.as_ref().unwrap_or(m)),
                (Shape::Cloud(c), _, _) => PlyGeometry::cloud(c),
            };
            let enc = if args.ascii {
                PlyEncoding::Ascii
            } else {
                PlyEncoding::BinaryLittleEndian
            };
            io::write_ply_path(&args.output, &geometry, Some(field), enc)?
        }
    }
    pb.finish_and_clear();
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match &cli.command {
        Command::Info(a) => info(a),
        Command::Estimate(a) => estimate(a),
        Command::Demo(a) => demo::run(a),
        Command::Render(a) => render_cmd::run(a),
        Command::Normals(a) => denoise_cli::normals(a),
        Command::Smooth(a) => denoise_cli::smooth(a),
        Command::Bench(BenchCommand::Accuracy(a)) => bench_accuracy(a),
        Command::Bench(BenchCommand::Export(a)) => bench_export(a),
        Command::Bench(BenchCommand::Clouds(a)) => bench_clouds(a),
        Command::Bench(BenchCommand::Speed(a)) => bench_speed(a),
        Command::Bench(BenchCommand::SpeedRun(a)) => speed_run(a),
        Command::Bench(BenchCommand::Calibration(a)) => bench_calibration(a),
        Command::Bench(BenchCommand::Stability(a)) => bench_stability(a),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("curvest: error: {e:#}");
            let usage_error = e.downcast_ref::<Usage>().is_some()
                || matches!(
                    e.downcast_ref::<curvest::Error>(),
                    Some(curvest::Error::InvalidParameter { .. } | curvest::Error::Unsupported(_))
                );
            ExitCode::from(if usage_error { 2 } else { 1 })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvest::field::PrincipalCurvatures;

    /// A stand-in estimator: k1 = vertex index, k2 = 0, no estimate at the last vertex; it
    /// records the number of threads it ran on.
    struct Fake(std::sync::atomic::AtomicUsize);

    impl CurvatureEstimator for Fake {
        fn name(&self) -> &str {
            "fake"
        }
        fn supports_clouds(&self) -> bool {
            true
        }
        fn estimate(&self, s: Surface<'_>) -> curvest::Result<CurvatureField> {
            self.0.store(
                rayon::current_num_threads(),
                std::sync::atomic::Ordering::SeqCst,
            );
            let n = s.len();
            Ok(CurvatureField::from_results(
                (0..n)
                    .map(|i| {
                        if i + 1 == n {
                            Err(Status::NoNormal)
                        } else {
                            Ok(PrincipalCurvatures {
                                k1: i as f64,
                                k2: 0.0,
                                d1: Vec3::x(),
                                d2: Vec3::y(),
                            })
                        }
                    })
                    .collect(),
            ))
        }
    }

    fn args(input: &Path, output: &Path, extra: &[&str]) -> EstimateArgs {
        let mut v = vec![
            "curvest",
            "estimate",
            input.to_str().unwrap(),
            "-o",
            output.to_str().unwrap(),
            "-q",
        ];
        v.extend(extra);
        match Cli::try_parse_from(v).unwrap().command {
            Command::Estimate(a) => a,
            _ => unreachable!(),
        }
    }

    #[test]
    fn estimate_pipeline_writes_csv_and_ply_in_a_local_pool() {
        let dir = std::env::temp_dir().join(format!("curvest-main-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let input = dir.join("m.obj");
        std::fs::write(
            &input,
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 nan\nv 0 1 0\nf 1 2 3\nf 1 3 5\n",
        )
        .unwrap();
        let csv = dir.join("out.csv");
        let fake = Fake(Default::default());
        let a = args(&input, &csv, &["--threads", "3", "--drop-non-finite"]);
        run_estimate(&a, OutputKind::Csv, &fake).unwrap();
        assert_eq!(fake.0.load(std::sync::atomic::Ordering::SeqCst), 3);
        let text = std::fs::read_to_string(&csv).unwrap();
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(
            rows[0],
            "k1,k2,mean,gauss,d1x,d1y,d1z,d2x,d2y,d2z,status,file_vertex"
        );
        assert_eq!(rows.len(), 5, "4 kept vertices");
        assert!(rows[3].starts_with("2,0,1,0,1,0,0,0,1,0,ok,2"));
        assert_eq!(
            rows[4], ",,,,,,,,,,no-normal,4",
            "the last kept row is file vertex 4"
        );

        let ply = dir.join("out.ply");
        run_estimate(
            &args(&input, &ply, &["--drop-non-finite"]),
            OutputKind::Ply,
            &fake,
        )
        .unwrap();
        let back = io::load(&ply, &LoadOptions::default()).unwrap();
        assert_eq!(back.shape.vertex_count(), 4);
        std::fs::remove_dir_all(&dir).ok();
    }
}
