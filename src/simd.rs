//! The crate's vector arithmetic, in one place: a token [`Simd`] naming the instruction set a
//! kernel runs with (AVX2 with FMA where an x86-64 CPU has both, portable scalar code
//! everywhere else), the one way to run code compiled for it ([`Simd::run`]), and the one
//! kernel written with explicit vector instructions ([`Simd::pair_sums`]).
//!
//! **Two kinds of kernel.**
//! * A [`Kernel`] is portable code that [`Simd::run`] compiles twice, for the baseline target
//!   and with AVX2 and FMA enabled, and picks at run time. The compiler may turn its loops
//!   into 4-wide vector arithmetic but keeps every IEEE operation and its order: Rust never
//!   contracts `a * b + c` into a fused multiply-add on its own and never reassociates a sum,
//!   and `f64::mul_add` is fused (rounded once) whether it becomes the FMA instruction or a
//!   call to the C library's `fma`. So both compilations give the same values bit for bit.
//! * [`Simd::pair_sums`], the weighted column-pair sums of the normal equations, is written
//!   with AVX2/FMA intrinsics and has a scalar reference that performs the same operations
//!   lane by lane: each term `(w_i a_i) b_i` is added by a fused multiply-add (one rounding,
//!   `f64::mul_add` in the reference, `vfmadd` in the vector code) into partial sum `i mod 4`,
//!   and the four partial sums are added as `(s_0 + s_1) + (s_2 + s_3)`. So the two paths agree
//!   bit for bit too, for any input (the unit tests check it on random columns and weights).
//!
//! Their common rounding differs from a sequential sum `sum_i (w_i a_i) b_i` by reassociation
//! and fusion only: with `u = 2^-53`, `gamma_k = k u / (1 - k u)` and `m = ceil(n / 4)` the
//! length of a partial sum, each term carries one rounding of `w_i a_i`, at most `m` of its
//! partial sum and 2 of the final additions, so the result `S^` of `S = sum_i w_i a_i b_i`
//! obeys `|S^ - S| <= gamma_(m + 3) sum_i |w_i a_i b_i|` (N. J. Higham, *Accuracy and
//! Stability of Numerical Algorithms*, 2nd ed., 2002, §4.2 and Lemma 3.1).
//!
//! The scalar path is the tested reference: [`Simd::scalar`] forces it, so a test compares the
//! two on the machine that runs it, and a target without AVX2 (aarch64, x86-64 CPUs before
//! Haswell) runs the same scalar code that those tests check.

/// The instruction set a kernel runs with. A value is either [`Simd::scalar`] or one that
/// [`Simd::detect`] found the CPU to support, so running a kernel with it is always sound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Simd(Path);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Path {
    Scalar,
    #[cfg(target_arch = "x86_64")]
    Avx2Fma,
}

impl Default for Simd {
    /// [`Simd::detect`].
    fn default() -> Self {
        Self::detect()
    }
}

impl Simd {
    /// The widest path this CPU supports: AVX2 with FMA on an x86-64 CPU that has both, else
    /// scalar code. Cheap (the standard library caches the CPU's feature bits), so a hot
    /// function may call it on every call.
    #[inline]
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return Simd(Path::Avx2Fma);
        }
        Simd(Path::Scalar)
    }

    /// The portable scalar path, on every CPU (the reference the vector path is tested
    /// against).
    pub const fn scalar() -> Self {
        Simd(Path::Scalar)
    }

    /// Whether this is a vector path (not [`Simd::scalar`]).
    pub fn is_vector(self) -> bool {
        self.0 != Path::Scalar
    }

    /// The path's name: `"scalar"` or `"avx2+fma"`.
    pub fn name(self) -> &'static str {
        match self.0 {
            Path::Scalar => "scalar",
            #[cfg(target_arch = "x86_64")]
            Path::Avx2Fma => "avx2+fma",
        }
    }

    /// Runs `kernel`, compiled for this path: as it is on the scalar path, compiled with AVX2
    /// and FMA enabled on that path. Both compute the same values bit for bit (module docs).
    #[inline]
    pub fn run<K: Kernel>(self, kernel: K) -> K::Output {
        match self.0 {
            Path::Scalar => kernel.run(),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: an `Avx2Fma` token is only made by `detect`, after checking that the CPU
            // has AVX2 and FMA.
            Path::Avx2Fma => unsafe { run_avx2_fma(kernel) },
        }
    }

    /// The `N` sums `S_j = sum_i w_i a_i b_i` over the samples `i`, where `(a, b)` is the
    /// column pair `(cols[k], cols[l])` for `(k, l) = T::PAIRS[j]` and `w_i = weights[i]` if it
    /// is positive, else 0 (a zero, negative or NaN weight adds nothing). Each sum is kept in
    /// four partial sums (sample `i` into partial sum `i mod 4`, every term `(w_i a_i) b_i`
    /// added by one fused multiply-add) that are added as `(s_0 + s_1) + (s_2 + s_3)`; the
    /// vector path runs four samples per instruction with the same operations, so both paths
    /// give the same values bit for bit. Error against the exact sums: the module docs. Keep
    /// `N` at most 13, so that the accumulators stay in the 16 vector registers.
    ///
    /// Panics if a column's length is not `weights.len()`, or a pair names a column beyond
    /// `C`.
    #[inline]
    pub fn pair_sums<T: PairTable<N>, const C: usize, const N: usize>(
        self,
        _table: T,
        weights: &[f64],
        cols: [&[f64]; C],
    ) -> [f64; N] {
        let n = weights.len();
        for c in &cols {
            assert_eq!(c.len(), n, "one value per sample in every column");
        }
        match self.0 {
            Path::Scalar => pair_sums_scalar::<T, C, N>(weights, cols),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the CPU has AVX2 and FMA (an `Avx2Fma` token comes from `detect`), and
            // every column has `weights.len()` values (asserted above).
            Path::Avx2Fma => unsafe { pair_sums_avx2_fma::<T, C, N>(weights, cols) },
        }
    }
}

/// Portable code that [`Simd::run`] compiles for each path. Implement `run` with
/// `#[inline(always)]`: only code inlined into the path's entry is compiled with its
/// instructions (a call to a function that is not inlined runs that function's baseline
/// compilation, with the same values but no wider instructions).
pub trait Kernel {
    /// What the kernel returns.
    type Output;
    /// The kernel's work.
    fn run(self) -> Self::Output;
}

/// The column pairs `(k, l)` whose weighted products [`Simd::pair_sums`] sums, as a type (so
/// that the pairs are constants of the compiled kernel and each column's address is formed
/// once per pass, not looked up per pair).
pub trait PairTable<const N: usize> {
    /// The pairs, in the order of the sums.
    const PAIRS: [(usize, usize); N];
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_avx2_fma<K: Kernel>(kernel: K) -> K::Output {
    kernel.run()
}

/// Sample `i`'s terms into partial sum `l` of each of the `N` sums.
#[inline(always)]
fn add_sample<T: PairTable<N>, const C: usize, const N: usize>(
    lanes: &mut [[f64; 4]; N],
    l: usize,
    i: usize,
    weights: &[f64],
    cols: &[&[f64]; C],
) {
    // Weights that are not positive (0, negative, NaN) add nothing.
    let w = if weights[i] > 0.0 { weights[i] } else { 0.0 };
    for (acc, &(k, c)) in lanes.iter_mut().zip(T::PAIRS.iter()) {
        // One rounding for the weighted value and one per term, as the vector path.
        acc[l] = (w * cols[k][i]).mul_add(cols[c][i], acc[l]);
    }
}

/// The samples from `from` (a multiple of 4) on, sample `i` into partial sum `i mod 4`.
#[inline(always)]
fn add_samples<T: PairTable<N>, const C: usize, const N: usize>(
    lanes: &mut [[f64; 4]; N],
    from: usize,
    weights: &[f64],
    cols: &[&[f64]; C],
) {
    let n = weights.len();
    let full = from + (n - from) / 4 * 4;
    for i in (from..full).step_by(4) {
        for l in 0..4 {
            add_sample::<T, C, N>(lanes, l, i + l, weights, cols);
        }
    }
    for i in full..n {
        add_sample::<T, C, N>(lanes, i - full, i, weights, cols);
    }
}

/// Each sum's four partial sums added pairwise.
#[inline(always)]
fn finish<const N: usize>(lanes: &[[f64; 4]; N]) -> [f64; N] {
    lanes.map(|s| (s[0] + s[1]) + (s[2] + s[3]))
}

/// [`Simd::pair_sums`] in scalar code: the reference.
fn pair_sums_scalar<T: PairTable<N>, const C: usize, const N: usize>(
    weights: &[f64],
    cols: [&[f64]; C],
) -> [f64; N] {
    let mut lanes = [[0.0f64; 4]; N];
    add_samples::<T, C, N>(&mut lanes, 0, weights, &cols);
    finish(&lanes)
}

/// [`Simd::pair_sums`] with explicit 4-wide AVX2/FMA arithmetic: lane `l` of each vector
/// performs exactly [`add_sample`]'s operations on sample `4 q + l`; the last `n mod 4`
/// samples go through [`add_samples`] (into the lanes `0 .. n mod 4`, as in the reference).
///
/// # Safety
/// The CPU supports AVX2 and FMA, and every column has `weights.len()` values.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn pair_sums_avx2_fma<T: PairTable<N>, const C: usize, const N: usize>(
    weights: &[f64],
    cols: [&[f64]; C],
) -> [f64; N] {
    use std::arch::x86_64::*;
    let n = weights.len();
    let full = n - n % 4;
    let zero = _mm256_setzero_pd();
    let mut acc = [zero; N];
    let mut i = 0;
    while i < full {
        // SAFETY: i + 4 <= full <= n, the length of `weights` and of every column (the
        // contract).
        let ld = |v: &[f64]| unsafe { _mm256_loadu_pd(v.as_ptr().add(i)) };
        let w = ld(weights);
        // w if w > 0, else +0 (a NaN compares false).
        let w = _mm256_and_pd(w, _mm256_cmp_pd::<_CMP_GT_OQ>(w, zero));
        // each column once, and each weighted column once
        let v: [__m256d; C] = std::array::from_fn(|k| ld(cols[k]));
        let wv: [__m256d; C] = v.map(|x| _mm256_mul_pd(w, x));
        for (a, &(k, c)) in acc.iter_mut().zip(T::PAIRS.iter()) {
            *a = _mm256_fmadd_pd(wv[k], v[c], *a);
        }
        i += 4;
    }
    let mut lanes = [[0.0f64; 4]; N];
    for (out, a) in lanes.iter_mut().zip(acc) {
        // SAFETY: `out` holds 4 f64.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), a) };
    }
    add_samples::<T, C, N>(&mut lanes, full, weights, &cols);
    finish(&lanes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Three columns, five pairs (squares, cross products, a repeated first column).
    struct Five;
    impl PairTable<5> for Five {
        const PAIRS: [(usize, usize); 5] = [(0, 0), (0, 1), (1, 1), (0, 2), (2, 1)];
    }

    /// Values over 60 decades, both signs, and exact zeros: sums with cancellation.
    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![
            1 => Just(0.0),
            8 => (-1.0f64..1.0, -30i32..30).prop_map(|(m, e)| m * 10f64.powi(e)),
        ]
    }

    /// Positive weights and the ones that must be skipped: 0, negative, NaN.
    fn weight() -> impl Strategy<Value = f64> {
        prop_oneof![
            1 => Just(0.0),
            1 => Just(-2.5),
            1 => Just(f64::NAN),
            6 => (0.0f64..1.0, -10i32..10).prop_map(|(m, e)| m * 10f64.powi(e)),
        ]
    }

    /// Sample counts 0 .. 40 (every remainder mod 4), with weights and three columns.
    fn batch() -> impl Strategy<Value = (Vec<f64>, [Vec<f64>; 3])> {
        (0usize..40).prop_flat_map(|n| {
            (
                prop::collection::vec(weight(), n),
                [
                    prop::collection::vec(value(), n),
                    prop::collection::vec(value(), n),
                    prop::collection::vec(value(), n),
                ],
            )
        })
    }

    /// `gamma_k = k u / (1 - k u)`, `u = 2^-53` (Higham, Lemma 3.1).
    fn gamma(k: usize) -> f64 {
        let ku = k as f64 * f64::EPSILON / 2.0;
        ku / (1.0 - ku)
    }

    #[test]
    fn detect_picks_the_vector_path_where_the_cpu_has_it() {
        assert!(!Simd::scalar().is_vector());
        assert_eq!(Simd::scalar().name(), "scalar");
        #[cfg(target_arch = "x86_64")]
        assert_eq!(
            Simd::detect().is_vector(),
            std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
        );
        #[cfg(not(target_arch = "x86_64"))]
        assert!(!Simd::detect().is_vector());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        /// The detected path (AVX2/FMA on a CPU that has them) equals the scalar reference
        /// bit for bit: the same fused operations in the same partial sums (module docs).
        #[test]
        fn vector_pair_sums_equal_the_scalar_reference((w, cols) in batch()) {
            let cols = [&cols[0][..], &cols[1][..], &cols[2][..]];
            let s = Simd::scalar().pair_sums(Five, &w, cols);
            let v = Simd::detect().pair_sums(Five, &w, cols);
            for j in 0..5 {
                prop_assert_eq!(v[j].to_bits(), s[j].to_bits(), "sum {}: {} {}", j, v[j], s[j]);
            }
        }

        /// The reference against a sequential sum `fl(fl(fl(w a) b) + s)`: the two roundings
        /// differ by at most the sum of their bounds, `gamma_(m + 3)` for the partial sums
        /// (module docs, `m = ceil(n / 4)`) and `gamma_(n + 2)` for the sequential sum (two
        /// product roundings, `n` additions), times `sum |w a b|`; the computed absolute sum
        /// is itself within a factor `1 + gamma_(n + 2)` of the exact one.
        #[test]
        fn scalar_pair_sums_within_the_rounding_bound((w, cols) in batch()) {
            let n = w.len();
            let s = Simd::scalar().pair_sums(Five, &w, [&cols[0], &cols[1], &cols[2]]);
            for (j, &(k, c)) in Five::PAIRS.iter().enumerate() {
                let (mut seq, mut abs) = (0.0f64, 0.0f64);
                for i in (0..n).filter(|&i| w[i] > 0.0) {
                    let t = w[i] * cols[k][i] * cols[c][i];
                    seq += t;
                    abs += t.abs();
                }
                let bound = (gamma(n.div_ceil(4) + 3) + gamma(n + 2)) * abs * (1.0 + gamma(n + 2));
                prop_assert!((s[j] - seq).abs() <= bound, "sum {}: {} {} > {}", j, s[j], seq, bound);
            }
        }
    }
}
