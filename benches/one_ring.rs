//! The one-ring fit on regular tori of 10K, 100K and 1M faces (without I/O).
//!
//! Run: `cargo bench --bench one_ring`. Reports time per mesh; faces per second is the face
//! count divided by the median.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use curvest::curvature::{CurvatureEstimator, OneRing, Surface};
use curvest::geometry::{MeshGeometry, NormalWeighting};
use curvest::synthetic::{regular_grid, Torus};

fn bench(c: &mut Criterion) {
    // The target (issue 2) is for 2 threads.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("one_ring_2threads");
    g.sample_size(10);
    for &(nu, nv) in &[(100usize, 50usize), (316, 158), (1000, 500)] {
        let m = regular_grid(&Torus::default(), nu, nv).unwrap();
        let faces = m.mesh.face_count();
        let geom = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
        g.throughput(Throughput::Elements(faces as u64));
        g.bench_with_input(BenchmarkId::new("fit", faces), &geom, |b, geom| {
            b.iter(|| pool.install(|| OneRing::default().estimate(Surface::Mesh(geom)).unwrap()))
        });
        g.bench_with_input(
            BenchmarkId::new("geometry+fit", faces),
            &m.mesh,
            |b, mesh| {
                b.iter(|| {
                    pool.install(|| {
                        let geom = MeshGeometry::new(mesh, NormalWeighting::Area);
                        OneRing::default().estimate(Surface::Mesh(&geom)).unwrap()
                    })
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
