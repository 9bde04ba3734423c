//! The I/O stages of `curvest estimate` on a regular torus of 100K faces (50K vertices):
//! reading a binary PLY from memory, and writing the curvature field as CSV (the contract's
//! columns and status, as `estimate` writes them) on 1 and 2 threads.
//!
//! Run: `cargo bench --bench io`. The CSV writer formats blocks of rows in parallel, so the
//! ratio of the 1-thread to the 2-thread median is its parallel gain; the output bytes are the
//! same for both (src/io/csv.rs tests).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use curvest::curvature::{CurvatureEstimator, OneRing, Surface};
use curvest::eval::speed::speed_torus;
use curvest::geometry::{MeshGeometry, NormalWeighting};
use curvest::io::{self, Format, LoadOptions, PlyEncoding, PlyGeometry};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let m = speed_torus(100_000).unwrap();
    let vertices = m.mesh.vertex_count();
    let mut ply = Vec::new();
    io::write_ply(
        &mut ply,
        &PlyGeometry::mesh(&m.mesh),
        None,
        PlyEncoding::BinaryLittleEndian,
    )
    .unwrap();
    let field = {
        let g = MeshGeometry::new(&m.mesh, NormalWeighting::Area);
        OneRing::default().estimate(Surface::Mesh(&g)).unwrap()
    };
    let mut g = c.benchmark_group("io_100k_faces");
    g.sample_size(10);
    g.throughput(Throughput::Elements(vertices as u64));
    g.bench_function("read_binary_ply", |b| {
        b.iter(|| {
            io::load_bytes(
                &ply,
                Format::Ply,
                Path::new("torus.ply"),
                &LoadOptions::default(),
            )
            .unwrap()
        })
    });
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut out = Vec::with_capacity(200 * vertices);
        g.bench_with_input(BenchmarkId::new("write_csv", threads), &field, |b, f| {
            b.iter(|| {
                out.clear();
                pool.install(|| io::write_csv(&mut out, f)).unwrap();
                out.len()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
