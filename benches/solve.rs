//! Normal-equation solves (faer vs nalgebra fixed-size), a full IRLS run, and the weighted
//! column-pair sums of the curvature model's normal equations on the scalar and the detected
//! vector path (`curvest::simd`).
//!
//! `cargo bench --bench solve -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use curvest::robust::{
    Backend, GemanMcClure, Irls, IrlsWorkspace, LinearSample, LinearSolver, Mad, NormalEquations,
    SampleSlice,
};
use curvest::simd::{PairTable, Simd};

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// Normal equations of 4p random rows (a well-conditioned SPD system).
fn system(p: usize) -> NormalEquations {
    let mut rng = Lcg(p as u64);
    let mut ne = NormalEquations::new(p);
    for _ in 0..4 * p {
        let a: Vec<f64> = (0..p).map(|_| rng.next()).collect();
        let b = rng.next();
        ne.add_row(1.0 + rng.next(), &a, b);
    }
    ne
}

fn solves(c: &mut Criterion) {
    let mut g = c.benchmark_group("normal_equations");
    for p in [5usize, 7] {
        let ne = system(p);
        for (name, backend) in [("faer", Backend::Faer), ("nalgebra_fixed", Backend::Fixed)] {
            let mut solver = LinearSolver::new(backend);
            let mut x = vec![0.0; p];
            g.bench_with_input(BenchmarkId::new(name, p), &ne, |b, ne| {
                b.iter(|| {
                    solver.solve(black_box(ne), &mut x).unwrap();
                    black_box(&x);
                })
            });
        }
    }
    g.finish();
}

/// A curvature-like sample: 5 unknowns, a 2-vector residual.
struct Sample {
    a: [[f64; 5]; 2],
    b: [f64; 2],
}
impl LinearSample<5, 2> for Sample {
    fn rows(&self) -> ([[f64; 5]; 2], [f64; 2]) {
        (self.a, self.b)
    }
}

fn irls(c: &mut Criterion) {
    // 200 samples, 25% gross outliers, noise 1%; x0 a perturbed truth (as a one-ring fit).
    let mut rng = Lcg(99);
    let truth = [1.0, -0.5, 0.25, 2.0, 0.1];
    let samples: Vec<Sample> = (0..200)
        .map(|k| {
            let mut a = [[0.0; 5]; 2];
            let mut b = [0.0; 2];
            for r in 0..2 {
                for v in a[r].iter_mut() {
                    *v = rng.next();
                }
                b[r] = (0..5).map(|j| a[r][j] * truth[j]).sum::<f64>() + 0.01 * rng.next();
                if k % 4 == 0 {
                    b[r] += 3.0;
                }
            }
            Sample { a, b }
        })
        .collect();
    let model = SampleSlice::new(&samples);
    let x0 = [1.1, -0.4, 0.3, 1.8, 0.0];
    let mut g = c.benchmark_group("irls_5x200");
    for (name, backend) in [("faer", Backend::Faer), ("nalgebra_fixed", Backend::Fixed)] {
        let solver = Irls::<GemanMcClure, Mad>::default().with_backend(backend);
        let mut ws = IrlsWorkspace::new();
        let mut x = x0;
        let rep = solver.solve(&model, &mut x, &mut ws).unwrap();
        eprintln!("irls {name}: {rep:?}");
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut x = x0;
                let rep = solver.solve(black_box(&model), &mut x, &mut ws).unwrap();
                black_box((x, rep));
            })
        });
    }
    g.finish();
}

/// The 12 column pairs of the curvature model's normal equations over `(x, y, z, B_u, B_v)`
/// (the products `S_xx .. S_zz` and the right-hand sides, as `fit::CurvatureBatch` sums them).
struct CurvaturePairs;
impl PairTable<12> for CurvaturePairs {
    const PAIRS: [(usize, usize); 12] = [
        (0, 0),
        (0, 1),
        (1, 1),
        (0, 2),
        (1, 2),
        (2, 2),
        (0, 3),
        (1, 3),
        (0, 4),
        (2, 3),
        (1, 4),
        (2, 4),
    ];
}

fn pair_sums(c: &mut Criterion) {
    // 600 samples: a dense support of about 35 points (the adaptive support's large radius).
    let n = 600;
    let mut rng = Lcg(7);
    let cols: Vec<Vec<f64>> = (0..5)
        .map(|_| (0..n).map(|_| rng.next()).collect())
        .collect();
    let w: Vec<f64> = (0..n).map(|_| 0.5 + rng.next()).collect();
    let cols = [
        &cols[0][..],
        &cols[1][..],
        &cols[2][..],
        &cols[3][..],
        &cols[4][..],
    ];
    let mut g = c.benchmark_group("pair_sums_12x600");
    // the scalar path, and the vector path where the CPU has one
    let mut paths = vec![Simd::scalar()];
    paths.extend(Some(Simd::detect()).filter(|s| s.is_vector()));
    for simd in paths {
        g.bench_function(simd.name(), |b| {
            b.iter(|| black_box(simd.pair_sums(CurvaturePairs, black_box(&w), cols)))
        });
    }
    g.finish();
}

criterion_group!(benches, solves, irls, pair_sums);
criterion_main!(benches);
