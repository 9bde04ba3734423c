//! Vertex normals on regular tori of 10K and 100K faces: area weighting (the default) against
//! the fitted kinds, the cubic jet and the hybrid (`src/geometry/normals.rs`), 2 threads.
//!
//! Run: `cargo bench --bench normals`. Reports time per mesh; the ratio of a fitted kind's
//! median to area weighting's, measured in the same run, is its cost.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use curvest::geometry::normals::vertex_normals;
use curvest::geometry::NormalWeighting;
use curvest::synthetic::{regular_grid, Torus};

fn bench(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("vertex_normals_2threads");
    g.sample_size(10);
    for &(nu, nv) in &[(100usize, 50usize), (316, 158)] {
        let m = regular_grid(&Torus::default(), nu, nv).unwrap();
        let faces = m.mesh.face_count();
        g.throughput(Throughput::Elements(faces as u64));
        for w in [
            NormalWeighting::Area,
            NormalWeighting::Jet,
            NormalWeighting::Hybrid,
        ] {
            g.bench_with_input(BenchmarkId::new(w.name(), faces), &m.mesh, |b, mesh| {
                b.iter(|| pool.install(|| vertex_normals(mesh, w)))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
