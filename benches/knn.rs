//! kd-tree build and all-k-nearest queries for a cloud of 1M points (issue 4, item 6: target
//! under 1 s for build plus all 6-nearest on 2 threads).
//!
//! The cloud: 1,000,000 points sampled uniformly (by area) on a torus (c = 1, a = 0.35), a
//! surface-like distribution as a scan would give. `all_k_nearest(7)` returns each point
//! itself plus its 6 nearest other points (the thesis's K = 6 core); `all_k_nearest(6)` is
//! measured too. The normal pipeline (`prepare_cloud`: normals and their orientation) is
//! measured on the first 100,000 of those points with PCA (k = 12) and with the default robust
//! jet, the PCA run being the jet's baseline in the same run.
//! Run: `cargo bench --bench knn` (uses a 2-thread rayon pool).

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use curvest::cloud::KdTree;
use curvest::geometry::Point3;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

const N: usize = 1_000_000;
const THREADS: usize = 2;

fn torus_cloud(n: usize) -> Vec<Point3> {
    let (c, a) = (1.0f64, 0.35f64);
    let mut rng = StdRng::seed_from_u64(42);
    let mut pts = Vec::with_capacity(n);
    while pts.len() < n {
        let u = rng.random::<f64>() * 2.0 * PI;
        let v = rng.random::<f64>() * 2.0 * PI;
        if rng.random::<f64>() * (c + a) > c + a * v.cos() {
            continue;
        }
        let rho = c + a * v.cos();
        pts.push(Point3::new(rho * u.cos(), rho * u.sin(), a * v.sin()));
    }
    pts
}

fn bench_knn(cr: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build()
        .unwrap();
    let pts = torus_cloud(N);
    let mut g = cr.benchmark_group("knn_1M_2threads");
    g.sample_size(10);
    g.bench_function("build", |b| {
        b.iter(|| pool.install(|| black_box(KdTree::new(black_box(&pts)).unwrap())))
    });
    let tree = KdTree::new(&pts).unwrap();
    g.bench_function("all_k_nearest_7_self_plus_6", |b| {
        b.iter(|| pool.install(|| black_box(tree.all_k_nearest(7).unwrap())))
    });
    g.bench_function("all_k_nearest_6", |b| {
        b.iter(|| pool.install(|| black_box(tree.all_k_nearest(6).unwrap())))
    });
    g.bench_function("build_plus_all_k_nearest_7", |b| {
        b.iter(|| {
            pool.install(|| {
                let t = KdTree::new(black_box(&pts)).unwrap();
                black_box(t.all_k_nearest(7).unwrap())
            })
        })
    });
    g.finish();

    // The normal pipeline on 100,000 points of the same cloud: PCA (k = 12) and the jet.
    let cloud = curvest::geometry::PointCloud::new(pts[..100_000].to_vec(), None).unwrap();
    let pca = curvest::cloud::CloudNormalOptions::default()
        .with_method(curvest::cloud::NormalMethod::Pca);
    let jet = curvest::cloud::CloudNormalOptions::default();
    let mut g = cr.benchmark_group("normals_100k_2threads");
    g.sample_size(10);
    g.bench_function("prepare_cloud_pca_k12", |b| {
        b.iter(|| pool.install(|| black_box(curvest::cloud::prepare_cloud(&cloud, &pca).unwrap())))
    });
    g.bench_function("prepare_cloud_jet", |b| {
        b.iter(|| pool.install(|| black_box(curvest::cloud::prepare_cloud(&cloud, &jet).unwrap())))
    });
    g.finish();
}

criterion_group!(benches, bench_knn);
criterion_main!(benches);
