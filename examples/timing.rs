//! Measured timings of the big cases of issues 2, 3 and 4, with the M-estimation split into its
//! phases (neighbourhoods, sampling, IRLS).
//!
//! Run: `cargo run --release --example timing -- [OPTIONS]`. At its default sizes (a million
//! faces and a million points) it runs for several minutes on two cores: they are the sizes the
//! measurements are of; `--faces 20000 --points 20000` runs in well under a minute.
//!
//! * `--faces N`: the regular torus (c = 2, a = 1, a `2n x n` grid, `4 n^2` faces) closest to
//!   `N` faces (default 1,000,000);
//! * `--points N`: the point cloud's size (default 1,000,000; points uniform by area on the same
//!   torus, with their analytic normals);
//! * `--threads T`: the rayon pool (default 2);
//! * `--sampler dense|edge` (default dense);
//! * `--skip mesh|cloud|split|full`: leave a part out (repeatable);
//! * `--noise P`: normal and tangential noise of `P` x the median edge (default 0);
//! * `--accel none|anderson|anderson:M`: the IRLS acceleration (default: the estimator's,
//!   Anderson of depth 3; `none` is the thesis's plain iteration).
//!
//! Every line reports wall time and the process's CPU time (user + system, from
//! `/proc/self/stat`; the machine is shared, so CPU time is the steadier figure).
//!
//! **The phase split** re-runs the estimator's per-vertex steps
//! ([`MEstimation`](curvest::curvature::MEstimation)'s `fit_one`: support gathering, initial
//! fit, pruning, sampling, IRLS) from their public parts, with a clock around each, summed per
//! thread. It is a faithful copy of the pipeline, checked against the estimator's own output
//! (same k1 at every vertex up to rounding, printed as `max |dk1|`), not a hook inside it: the
//! split's total is therefore a little above the un-instrumented `full` run (the clock reads
//! cost about 100 ns per vertex and phase).

use std::f64::consts::PI;
use std::time::{Duration, Instant};

use curvest::cloud::{prepare_cloud, CloudNormalOptions, KdTree};
use curvest::curvature::{CurvatureEstimator, MEstimation, OneRing, Surface};
use curvest::field::CurvatureField;
use curvest::fit::model::CurvatureBatch;
use curvest::fit::ring::{accumulate_one_ring, TensorSystem};
use curvest::fit::{CentrePairSampler, InverseSquaredDistance, SampleBuffer, Sampler, SamplerKind};
use curvest::geometry::CloudGeometry;
use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, PointCloud, Topology, Vec3};
use curvest::neighborhood::{
    CloudSupport, MeshSupport, Neighborhood, Pruning, SupportOptions, SupportRegion,
};
use curvest::robust::{Acceleration, GemanMcClure, Irls, IrlsWorkspace, Mad};
use curvest::synthetic::{regular_grid, Noise, Torus};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;

/// CPU seconds (user + system) of this process so far, from `/proc/self/stat` (clock ticks of
/// 1/100 s); 0 where that file does not exist.
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the command name (which is in parentheses and may contain spaces).
    let rest = s.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of the full line, 12 and 13 after the name.
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

/// Runs `f`, prints `label: wall, cpu` and returns its value.
fn timed<T>(label: &str, f: impl FnOnce() -> T) -> T {
    let (w, c) = (Instant::now(), cpu_seconds());
    let out = f();
    let (w, c) = (w.elapsed().as_secs_f64(), cpu_seconds() - c);
    println!("  {label:<44} wall {w:>8.3} s   cpu {c:>8.2} s");
    out
}

struct Options {
    faces: usize,
    points: usize,
    threads: usize,
    sampler: SamplerKind,
    skip: Vec<String>,
    noise: f64,
    accel: Acceleration,
}

fn parse() -> Options {
    let mut o = Options {
        faces: 1_000_000,
        points: 1_000_000,
        threads: 2,
        sampler: SamplerKind::Dense,
        skip: Vec::new(),
        noise: 0.0,
        accel: MEstimation::default().acceleration,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        let v = args.get(i + 1).cloned().unwrap_or_default();
        match args[i].as_str() {
            "--faces" => o.faces = v.parse().expect("--faces N"),
            "--points" => o.points = v.parse().expect("--points N"),
            "--threads" => o.threads = v.parse().expect("--threads T"),
            "--sampler" => o.sampler = SamplerKind::from_name(&v).expect("--sampler dense|edge"),
            "--skip" => o.skip.push(v),
            "--noise" => o.noise = v.parse().expect("--noise P"),
            "--accel" => o.accel = Acceleration::from_name(&v).expect("--accel none|anderson"),
            a => panic!("unknown argument {a}"),
        }
        i += 2;
    }
    o
}

/// Per-thread clocks of the phase split.
#[derive(Clone, Copy, Default)]
struct Split {
    gather: Duration,
    initial: Duration,
    prune_sample: Duration,
    irls: Duration,
    samples: u64,
    iterations: u64,
    vertices: u64,
}

impl Split {
    fn add(mut self, o: Split) -> Split {
        self.gather += o.gather;
        self.initial += o.initial;
        self.prune_sample += o.prune_sample;
        self.irls += o.irls;
        self.samples += o.samples;
        self.iterations += o.iterations;
        self.vertices += o.vertices;
        self
    }

    fn print(&self, wall: f64) {
        let total = (self.gather + self.initial + self.prune_sample + self.irls).as_secs_f64();
        let row = |name: &str, d: Duration| {
            let s = d.as_secs_f64();
            println!(
                "    {name:<34} {s:>8.2} thread-s  {:>5.1}%",
                100.0 * s / total.max(1e-12)
            );
        };
        row("neighbourhoods (support, geodesics)", self.gather);
        row("initial fit", self.initial);
        row("pruning + sampling", self.prune_sample);
        row("IRLS", self.irls);
        let v = self.vertices.max(1) as f64;
        println!(
            "    {} vertices, {:.0} samples and {:.1} IRLS iterations per vertex on average; \
             {:.1} us per vertex (thread time), wall {wall:.2} s",
            self.vertices,
            self.samples as f64 / v,
            self.iterations as f64 / v,
            1e6 * total / v
        );
    }
}

enum Init<'a> {
    OneRing(&'a MeshGeometry<'a>),
    KNearest,
}

/// The per-vertex pipeline of `MEstimation::fit_one`, with a clock around each phase. Returns
/// the k1 of every vertex (NaN where the fit failed) and the summed clocks.
fn split_run<R: SupportRegion>(
    region: &R,
    init: Init<'_>,
    sampler: SamplerKind,
    accel: Acceleration,
) -> (Vec<f64>, Split) {
    let est = MEstimation::default();
    let mut irls = Irls::new(GemanMcClure::DEFAULT, Mad::DEFAULT);
    irls.max_iter = est.max_iter;
    irls.tol = est.tol;
    irls.leverage = est.leverage;
    irls.floor_at_initial = est.floor_at_initial;
    irls.acceleration = accel;
    irls.record_weights = true;
    let pruning = Pruning::default();
    let weight = est.weight;
    let init = &init;
    let parts: Vec<(Vec<f64>, Split)> = (0..region.len())
        .into_par_iter()
        .with_min_len(64)
        .fold(
            || {
                (
                    Vec::new(),
                    Split::default(),
                    region.scratch(),
                    Neighborhood::new(),
                    SampleBuffer::new(),
                    SampleBuffer::new(),
                    (IrlsWorkspace::new(), CurvatureBatch::new()),
                )
            },
            |(mut k1s, mut sp, mut rs, mut nb, mut samples, mut initbuf, (mut ws, mut batch)),
             v| {
                let t0 = Instant::now();
                region.gather(v, &mut rs, &mut nb);
                let t1 = Instant::now();
                sp.gather += t1 - t0;
                let mut k1 = f64::NAN;
                if let Some(frame) = nb.centre_frame() {
                    let mut sys = TensorSystem::default();
                    match init {
                        Init::OneRing(g) => accumulate_one_ring(g, v, &frame, &mut sys),
                        Init::KNearest => {
                            CentrePairSampler { core_only: true }.sample(
                                &nb,
                                &frame,
                                &InverseSquaredDistance,
                                &mut initbuf,
                            );
                            for s in &initbuf.samples {
                                sys.add([s.a.x, s.a.y, s.a.z], [s.b.x, s.b.y], s.weight);
                            }
                        }
                    }
                    let x0 = sys.solve();
                    let t2 = Instant::now();
                    sp.initial += t2 - t1;
                    if let Some((x0, _)) = x0 {
                        let mut x: [f64; 5] = x0.into();
                        pruning.apply(&mut nb);
                        sampler.sample(&nb, &frame, &weight, &mut samples);
                        let t3 = Instant::now();
                        sp.prune_sample += t3 - t2;
                        sp.samples += samples.len() as u64;
                        if samples.len() >= 3 {
                            batch.load(&samples.samples);
                            if let Ok(r) = irls.solve(&batch, &mut x, &mut ws) {
                                sp.iterations += r.iterations as u64;
                            } else {
                                x = x0.into();
                            }
                        }
                        sp.irls += t3.elapsed();
                        let s = curvest::field::ShapeOperator::new(frame, x[0], x[1], x[3]);
                        k1 = s.principal().k1;
                    }
                }
                sp.vertices += 1;
                k1s.push(k1);
                (k1s, sp, rs, nb, samples, initbuf, (ws, batch))
            },
        )
        .map(|(k, s, ..)| (k, s))
        .collect();
    let mut k1 = Vec::with_capacity(region.len());
    let mut split = Split::default();
    for (k, s) in parts {
        k1.extend(k);
        split = split.add(s);
    }
    (k1, split)
}

fn max_dk1(a: &[f64], f: &CurvatureField) -> f64 {
    a.iter()
        .zip(&f.values)
        .map(|(x, v)| match v {
            Some(p) if x.is_finite() => (x - p.k1).abs(),
            None if !x.is_finite() => 0.0,
            _ => f64::INFINITY,
        })
        .fold(0.0, f64::max)
}

fn mean_iterations(f: &CurvatureField) -> f64 {
    let it = f.diagnostics.iter().find(|c| c.name == "iterations");
    let v: Vec<f64> = it.map_or(Vec::new(), |c| c.values.iter().flatten().copied().collect());
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn mesh_part(o: &Options) {
    let n = ((o.faces as f64 / 4.0).sqrt().round() as usize).max(3);
    let m = regular_grid(&Torus::default(), 2 * n, n).unwrap();
    let m = if o.noise > 0.0 {
        m.with_noise(&Noise::new(o.noise, 1).unwrap()).unwrap().0
    } else {
        m
    };
    let faces = m.mesh.face_count();
    println!(
        "mesh: regular torus, {} vertices, {faces} faces, noise {}",
        m.vertex_count(),
        o.noise
    );
    timed("Topology::new", || Topology::new(&m.mesh));
    let geom = timed("MeshGeometry::new (topology, normals, areas)", || {
        MeshGeometry::new(&m.mesh, NormalWeighting::Area)
    });
    let w = Instant::now();
    timed("one-ring fit", || {
        OneRing::default().estimate(Surface::Mesh(&geom)).unwrap()
    });
    println!(
        "    {:.2e} faces per second (wall)",
        faces as f64 / w.elapsed().as_secs_f64()
    );
    let est = MEstimation::default()
        .with_sampler(o.sampler)
        .with_acceleration(o.accel)
        .unwrap();
    let mut full = None;
    if !o.skip.iter().any(|s| s == "full") {
        let w = Instant::now();
        let f = timed(
            &format!("M-estimation ({}), full", o.sampler.name()),
            || est.estimate(Surface::Mesh(&geom)).unwrap(),
        );
        println!(
            "    {:.2e} faces per second (wall), {:.1} IRLS iterations per vertex",
            faces as f64 / w.elapsed().as_secs_f64(),
            mean_iterations(&f)
        );
        full = Some(f);
    }
    if !o.skip.iter().any(|s| s == "split") {
        let support = MeshSupport::new(&geom, SupportOptions::default());
        let w = Instant::now();
        let (k1, split) = timed(
            &format!("M-estimation ({}), split", o.sampler.name()),
            || split_run(&support, Init::OneRing(&geom), o.sampler, o.accel),
        );
        split.print(w.elapsed().as_secs_f64());
        if let Some(f) = &full {
            println!("    max |dk1| split vs full: {:.1e}", max_dk1(&k1, f));
        }
    }
}

/// `n` points uniform by area on the torus (c = 2, a = 1) with their outward normals.
fn torus_cloud(n: usize) -> PointCloud {
    let (c, a) = (2.0f64, 1.0f64);
    let mut rng = StdRng::seed_from_u64(42);
    let (mut pts, mut nrm) = (Vec::with_capacity(n), Vec::with_capacity(n));
    while pts.len() < n {
        let u = rng.random::<f64>() * 2.0 * PI;
        let v = rng.random::<f64>() * 2.0 * PI;
        if rng.random::<f64>() * (c + a) > c + a * v.cos() {
            continue;
        }
        let rho = c + a * v.cos();
        pts.push(Point3::new(rho * u.cos(), rho * u.sin(), a * v.sin()));
        nrm.push(Vec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin()));
    }
    PointCloud::new(pts, Some(nrm)).unwrap()
}

fn cloud_part(o: &Options) {
    let cloud = torus_cloud(o.points);
    println!(
        "cloud: {} points on the torus, analytic normals",
        cloud.len()
    );
    let tree = timed("kd-tree build", || KdTree::new(&cloud.positions).unwrap());
    timed("all 6 nearest (k = 7 with the point itself)", || {
        tree.all_k_nearest(7).unwrap()
    });
    timed("kd-tree build + all 6 nearest", || {
        KdTree::new(&cloud.positions)
            .unwrap()
            .all_k_nearest(7)
            .unwrap()
    });
    timed("prepare_cloud, recomputed normals (k = 12)", || {
        prepare_cloud(&cloud, &CloudNormalOptions::default().with_recompute(true)).unwrap()
    });
    let geom = CloudGeometry {
        cloud: &cloud,
        normals: cloud.normals.clone().unwrap(),
    };
    let est = MEstimation::default().with_acceleration(o.accel).unwrap();
    let mut full = None;
    if !o.skip.iter().any(|s| s == "full") {
        let w = Instant::now();
        let f = timed("cloud M-estimation (dense), full", || {
            est.estimate(Surface::Cloud(&geom)).unwrap()
        });
        println!(
            "    {:.2e} points per second (wall), {:.1} IRLS iterations per point",
            cloud.len() as f64 / w.elapsed().as_secs_f64(),
            mean_iterations(&f)
        );
        full = Some(f);
    }
    if !o.skip.iter().any(|s| s == "split") {
        let w = Instant::now();
        let (k1, split) = timed("cloud M-estimation (dense), split", || {
            let support =
                CloudSupport::from_geometry(&geom, &tree, SupportOptions::default()).unwrap();
            split_run(&support, Init::KNearest, SamplerKind::Dense, o.accel)
        });
        split.print(w.elapsed().as_secs_f64());
        if let Some(f) = &full {
            println!("    max |dk1| split vs full: {:.1e}", max_dk1(&k1, f));
        }
    }
}

fn main() {
    let o = parse();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.threads)
        .build()
        .unwrap();
    println!("timing: {} rayon threads", o.threads);
    pool.install(|| {
        if !o.skip.iter().any(|s| s == "mesh") {
            mesh_part(&o);
        }
        if !o.skip.iter().any(|s| s == "cloud") {
            cloud_part(&o);
        }
    });
}
