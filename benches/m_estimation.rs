//! Dense and edge M-estimation (thesis ch. 5) on regular tori of 10K and 100K faces, the
//! point-cloud path (dense, thesis §5.1) on 10K and 100K points, and the support selectors
//! (fixed, the thesis's; adaptive, issue 8) and the fit's models (plain, joint, joint refit) on
//! the 2%-noise torus of 10K and 100K faces, on a 2-thread rayon pool.
//!
//! Run: `cargo bench --bench m_estimation`. Criterion reports time per mesh and, through the
//! throughput, faces (or points) per second. The 1M-face and 1M-point processes, stage by
//! stage with their peak memory, are `curvest bench speed` (docs/performance.md, with the perf
//! profiles of where the time goes; a criterion sample of them would take minutes).

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use curvest::curvature::{CurvatureEstimator, MEstimation, SupportKind, Surface};
use curvest::fit::{FitModel, Sampler, SamplerKind};
use curvest::geometry::CloudGeometry;
use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, PointCloud, Vec3};
use curvest::synthetic::{regular_grid, tessellate, Noise, SurfaceKind, Tessellation, Torus};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

const THREADS: usize = 2;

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

/// The regular torus of about `faces` faces with 2% noise (seed 1), the mesh of the support
/// and model groups.
fn noisy_torus(faces: usize) -> curvest::synthetic::SyntheticMesh {
    let clean = tessellate(
        SurfaceKind::Torus.surface().as_ref(),
        Tessellation::Regular,
        faces,
        0,
    )
    .unwrap();
    clean.with_noise(&Noise::new(0.02, 1).unwrap()).unwrap().0
}

fn bench(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("m_estimation_mesh_2threads");
    // One 100K-face dense run takes ~10 s: the minimum sample count criterion accepts.
    g.sample_size(10);
    for &(nu, nv) in &[(100usize, 50usize), (316, 158)] {
        let m = regular_grid(&Torus::default(), nu, nv).unwrap();
        let faces = m.mesh.face_count();
        let geom = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
        g.throughput(Throughput::Elements(faces as u64));
        for sampler in [SamplerKind::Dense, SamplerKind::Edge] {
            let est = MEstimation::thesis().with_sampler(sampler);
            g.bench_with_input(BenchmarkId::new(sampler.name(), faces), &geom, |b, geom| {
                b.iter(|| pool.install(|| black_box(est.estimate(Surface::Mesh(geom)).unwrap())))
            });
        }
    }
    g.finish();

    let mut g = c.benchmark_group("m_estimation_cloud_2threads");
    g.sample_size(10);
    for &n in &[10_000usize, 100_000] {
        let cloud = torus_cloud(n);
        let geom = CloudGeometry {
            cloud: &cloud,
            normals: cloud.normals.clone().unwrap(),
        };
        g.throughput(Throughput::Elements(n as u64));
        let est = MEstimation::thesis();
        g.bench_with_input(BenchmarkId::new("dense", n), &geom, |b, geom| {
            b.iter(|| pool.install(|| black_box(est.estimate(Surface::Cloud(geom)).unwrap())))
        });
    }
    g.finish();

    // Issue 8 item 4 (adaptive within 3x the fixed fit): both selectors on the same noisy
    // mesh in the same run, so that their ratio is measured under the same machine load.
    let supports = [SupportKind::Fixed, SupportKind::Adaptive]
        .map(|s| (s.name(), MEstimation::thesis().with_support_selector(s)));
    noisy_torus_group(c, &pool, "m_estimation_support_2threads", &supports);

    // The fit's models (plain, thesis eq. 4.5; joint; joint refit) on the fixed support, same
    // noisy mesh, same run: their cost ratios under the same machine load.
    let models = FitModel::ALL.map(|m| (m.name(), MEstimation::thesis().with_fit_model(m)));
    noisy_torus_group(c, &pool, "m_estimation_model_2threads", &models);
}

/// A benchmark group `name` of the estimators `variants` (their ids) on the 2%-noise torus of
/// 10K and 100K faces ([`noisy_torus`]), each run on `pool`.
fn noisy_torus_group(
    c: &mut Criterion,
    pool: &rayon::ThreadPool,
    name: &str,
    variants: &[(&str, MEstimation)],
) {
    let mut g = c.benchmark_group(name);
    g.sample_size(10);
    for faces in [10_000usize, 100_000] {
        let m = noisy_torus(faces);
        let geom = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
        g.throughput(Throughput::Elements(m.mesh.face_count() as u64));
        for (id, est) in variants {
            let id = BenchmarkId::new(*id, m.mesh.face_count());
            g.bench_with_input(id, &geom, |b, geom| {
                b.iter(|| pool.install(|| black_box(est.estimate(Surface::Mesh(geom)).unwrap())))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
