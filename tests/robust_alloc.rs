//! A solve with a warmed-up workspace allocates nothing (the per-vertex hot-loop contract).
//! Its own test binary: the counting allocator sees only this test's thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use curvest::robust::{Backend, Irls, IrlsWorkspace, LinearSample, SampleSlice};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(p, l, n) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

/// A curvature-like sample: 5 unknowns, a 2-vector residual.
struct S {
    a: [[f64; 5]; 2],
    b: [f64; 2],
}
impl LinearSample<5, 2> for S {
    fn rows(&self) -> ([[f64; 5]; 2], [f64; 2]) {
        (self.a, self.b)
    }
    fn leverage_candidate(&self) -> bool {
        self.b[0] > 0.5
    }
}

fn samples(n: usize, seed: u64) -> Vec<S> {
    let mut s = seed;
    let mut rnd = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    (0..n)
        .map(|k| {
            let a = [
                [rnd(), rnd(), rnd(), rnd(), rnd()],
                [rnd(), rnd(), rnd(), rnd(), rnd()],
            ];
            let truth = [1.0, -0.5, 0.25, 2.0, 0.1];
            let mut b = [0.0; 2];
            for r in 0..2 {
                b[r] = (0..5).map(|j| a[r][j] * truth[j]).sum::<f64>() + 0.01 * rnd();
                if k % 4 == 0 {
                    b[r] += 5.0;
                }
            }
            S { a, b }
        })
        .collect()
}

#[test]
fn warmed_up_solves_do_not_allocate() {
    let big = samples(300, 1);
    let small = samples(150, 2);
    for backend in [Backend::Fixed, Backend::Faer] {
        let irls = Irls::<curvest::robust::GemanMcClure, curvest::robust::Mad>::default()
            .with_backend(backend)
            .with_history(true)
            .with_final_weights(true);
        let mut ws = IrlsWorkspace::new();
        // Warm up on the larger problem: every buffer grows to its final size.
        let mut x = [0.0; 5];
        irls.solve(&SampleSlice::new(&big), &mut x, &mut ws)
            .unwrap();
        for data in [&small, &big] {
            let model = SampleSlice::new(data);
            let mut x = [0.9, -0.4, 0.2, 1.9, 0.0];
            let before = ALLOCS.load(Ordering::SeqCst);
            let rep = irls.solve(&model, &mut x, &mut ws).unwrap();
            let after = ALLOCS.load(Ordering::SeqCst);
            assert!(rep.iterations > 1, "{rep:?}");
            assert_eq!(
                after - before,
                0,
                "{backend:?}: {} allocations",
                after - before
            );
        }
    }
}
