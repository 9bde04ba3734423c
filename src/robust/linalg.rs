//! Dense weighted least squares: the normal equations `(A^T W A) x = A^T W b` and their solve.
//!
//! This is the only module of the crate that calls faer (its API changes between minor
//! versions). Two backends solve the same `p x p` system behind one function,
//! [`LinearSolver::solve`]:
//! * [`Backend::Faer`]: faer's in-place Cholesky (`LL^T`) and full-pivoting LU, on buffers kept in
//!   the solver (no allocation once they have grown to `p`);
//! * [`Backend::Fixed`]: nalgebra's fixed-size `SMatrix<f64, N, N>` on the stack, for
//!   `p <= `[`FIXED_MAX`]; the per-vertex curvature systems (5 and 7 unknowns) use it.
//!
//! [`Backend::Auto`] (the default) picks the fixed-size path whenever `p <= FIXED_MAX`. It avoids
//! heap scratch and measured slightly faster here (`benches/solve.rs`, criterion medians on a
//! shared 2-core machine, whole `solve` call including equilibration: 5 x 5: 477 ns fixed vs
//! 631 ns faer, 1.3x; 7 x 7: 620 ns vs 681 ns, 1.1x). In a full IRLS run (5 parameters, 200
//! two-row samples, 5 iterations: ~62-67 us either way) the solves are under 5% of the time;
//! the per-sample residual, weight and accumulation dominate.
//!
//! Both backends run the same algorithm, so they agree to rounding:
//! 1. **Equilibrate** (Jacobi scaling): `D = diag(N)`, `N' = D^-1/2 N D^-1/2` (unit diagonal),
//!    `b' = D^-1/2 b`, and `x = D^-1/2 y` with `N' y = b'`. A zero (or non-finite) diagonal entry
//!    means a parameter no sample constrains: the system is singular. Scaling makes the test below
//!    independent of the units of the parameters (curvature in 1/length next to its derivative
//!    in 1/length^2).
//! 2. **Cholesky** `N' = L L^T`. Accepted when every pivot `L_jj^2 >= rcond_min`
//!    ([`RCOND_MIN`](crate::robust::defaults::RCOND_MIN) = 1e-12 by default).
//! 3. **Fallback**: when Cholesky breaks down (a non-positive pivot, which rounding produces on
//!    nearly singular positive semi-definite matrices) or a pivot is below the threshold, LU with
//!    full pivoting of `N'`; accepted when `min_j |U_jj| / max_j |U_jj| >= rcond_min`.
//! 4. Otherwise, or if the solution is not finite, the system is reported [`Singular`].
//!
//! The pivot tests estimate the reciprocal condition number of `N'`: a system that fails them
//! would lose more than about 12 of the 16 significant digits.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt;
use faer::linalg::lu::full_pivoting;
use faer::{Conj, MatMut, MatRef, Par};
use nalgebra::{Const, DimMin, SMatrix};

use super::defaults;

/// The largest parameter count solved by the fixed-size (nalgebra, stack) backend.
pub const FIXED_MAX: usize = 8;

/// Weighted normal equations of a `p`-parameter linear least-squares problem:
/// `N = sum_k w_k a_k a_k^T` (`p x p`, symmetric positive semi-definite) and
/// `c = sum_k w_k b_k a_k`, for rows `a_k . x ~ b_k` with weights `w_k >= 0`.
///
/// Only the upper triangle of `N` is accumulated. [`NormalEquations::reset`] reuses the
/// storage, so one value serves a whole hot loop without allocating.
///
/// ```
/// use curvest::robust::{LinearSolver, NormalEquations};
/// // Fit y = x0 + x1 t to (t, y) = (0, 1), (1, 3), (2, 5).
/// let mut ne = NormalEquations::new(2);
/// for (t, y) in [(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)] {
///     ne.add_row(1.0, &[1.0, t], y);
/// }
/// let mut x = [0.0; 2];
/// LinearSolver::default().solve(&ne, &mut x).unwrap();
/// assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 2.0).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, Default)]
pub struct NormalEquations {
    p: usize,
    /// Column-major `p x p`; entry `(i, j)`, `i <= j`, at `i + j p`.
    n: Vec<f64>,
    c: Vec<f64>,
}

impl NormalEquations {
    /// Zero normal equations for `p` parameters.
    pub fn new(p: usize) -> Self {
        let mut ne = Self::default();
        ne.reset(p);
        ne
    }

    /// Set to zero for `p` parameters, reusing the storage (no allocation when it has held `p`
    /// or more parameters before).
    pub fn reset(&mut self, p: usize) {
        self.p = p;
        self.n.clear();
        self.n.resize(p * p, 0.0);
        self.c.clear();
        self.c.resize(p, 0.0);
    }

    /// The parameter count `p`.
    pub fn dim(&self) -> usize {
        self.p
    }

    /// Add the row `a . x ~ b` with weight `w`: `N += w a a^T`, `c += w b a`.
    ///
    /// `a.len()` must be `p` (checked in debug builds; a shorter row is padded with zeros in
    /// effect, a longer one panics).
    #[inline]
    pub fn add_row(&mut self, w: f64, a: &[f64], b: f64) {
        let p = self.p;
        debug_assert_eq!(a.len(), p, "row length must equal the parameter count");
        for (j, &aj) in a.iter().enumerate() {
            let waj = w * aj;
            let col = &mut self.n[j * p..j * p + j + 1];
            for (nij, &ai) in col.iter_mut().zip(a) {
                *nij += waj * ai;
            }
            self.c[j] += waj * b;
        }
    }

    /// [`NormalEquations::add_row`] for a row of compile-time length `P` (`P` must equal `p`),
    /// which the compiler can unroll.
    #[inline]
    pub fn add_row_fixed<const P: usize>(&mut self, w: f64, a: &[f64; P], b: f64) {
        assert_eq!(P, self.p, "row length must equal the parameter count");
        let n = &mut self.n[..P * P];
        for j in 0..P {
            let waj = w * a[j];
            for i in 0..=j {
                n[i + j * P] += waj * a[i];
            }
            self.c[j] += waj * b;
        }
    }

    /// Adds `w a a^T` and `w b a` for a sparse row `a` with `K` non-zero entries `vals` at the
    /// strictly increasing column indices `idx` (all below the parameter count): `K (K + 1) / 2`
    /// updates instead of `P (P + 1) / 2`, for models whose rows are mostly zeros (the curvature
    /// model's two rows have 3 non-zeros of 5).
    #[inline(always)]
    pub fn add_sparse_row<const K: usize>(
        &mut self,
        w: f64,
        idx: [usize; K],
        vals: [f64; K],
        b: f64,
    ) {
        let p = self.p;
        debug_assert!(idx.windows(2).all(|x| x[0] < x[1]) && idx.iter().all(|&i| i < p));
        for jj in 0..K {
            let (j, waj) = (idx[jj], w * vals[jj]);
            for ii in 0..=jj {
                self.n[idx[ii] + j * p] += waj * vals[ii];
            }
            self.c[j] += waj * b;
        }
    }

    /// A mutable reference to entry `(i, j)`, `i <= j`, of the accumulated upper triangle of
    /// `N`, for models that accumulate a batch of samples in registers and add the sums at the
    /// end ([`LinearModel::accumulate_weighted`](crate::robust::LinearModel::accumulate_weighted)).
    /// Panics if `i > j` or `j >= p`.
    #[inline]
    pub fn upper_mut(&mut self, i: usize, j: usize) -> &mut f64 {
        assert!(
            i <= j && j < self.p,
            "({i}, {j}) is not in the upper triangle"
        );
        &mut self.n[i + j * self.p]
    }

    /// The right-hand side `c`, mutable (see [`NormalEquations::upper_mut`]).
    #[inline]
    pub fn rhs_mut(&mut self) -> &mut [f64] {
        &mut self.c
    }

    /// Entry `(i, j)` of `N` (symmetric: either order).
    pub fn matrix(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        self.n[i + j * self.p]
    }

    /// The right-hand side `c = sum_k w_k b_k a_k`.
    pub fn rhs(&self) -> &[f64] {
        &self.c
    }
}

/// Which linear-algebra path solves the normal equations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// Fixed-size nalgebra for `p <= FIXED_MAX`, faer otherwise.
    #[default]
    Auto,
    /// faer, whatever `p`.
    Faer,
    /// nalgebra `SMatrix` when `p <= FIXED_MAX`, faer otherwise.
    Fixed,
}

/// How a system was solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolveMethod {
    /// Cholesky of the equilibrated matrix.
    Cholesky,
    /// The fallback: LU with full pivoting of the equilibrated matrix.
    PivotedLu,
}

/// The normal equations are singular or too ill-conditioned to solve (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("singular or ill-conditioned normal equations")]
pub struct Singular;

/// Solves [`NormalEquations`]; keeps its own scratch, so a solver per thread solves any number
/// of systems without allocating (once its buffers have grown to the largest `p`).
pub struct LinearSolver {
    backend: Backend,
    rcond_min: f64,
    scaled: Vec<f64>,
    work: Vec<f64>,
    rhs: Vec<f64>,
    inv_sqrt_d: Vec<f64>,
    perm: [Vec<usize>; 4],
    mem: MemBuffer,
    mem_dim: usize,
}

impl std::fmt::Debug for LinearSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinearSolver")
            .field("backend", &self.backend)
            .field("rcond_min", &self.rcond_min)
            .finish_non_exhaustive()
    }
}

impl Default for LinearSolver {
    fn default() -> Self {
        Self::new(Backend::Auto)
    }
}

impl Clone for LinearSolver {
    fn clone(&self) -> Self {
        // Scratch is not state: a clone starts with empty buffers.
        Self::new(self.backend).with_rcond_min_unchecked(self.rcond_min)
    }
}

impl LinearSolver {
    /// A solver using `backend`, with the default threshold
    /// [`RCOND_MIN`](crate::robust::defaults::RCOND_MIN).
    pub fn new(backend: Backend) -> Self {
        Self {
            backend,
            rcond_min: defaults::RCOND_MIN,
            scaled: Vec::new(),
            work: Vec::new(),
            rhs: Vec::new(),
            inv_sqrt_d: Vec::new(),
            perm: Default::default(),
            mem: MemBuffer::new(StackReq::EMPTY),
            mem_dim: 0,
        }
    }

    /// Set the pivot threshold (finite, in `(0, 1)`), else
    /// [`Error::InvalidParameter`](crate::Error::InvalidParameter).
    pub fn with_rcond_min(self, rcond_min: f64) -> crate::Result<Self> {
        if rcond_min.is_finite() && rcond_min > 0.0 && rcond_min < 1.0 {
            Ok(self.with_rcond_min_unchecked(rcond_min))
        } else {
            Err(crate::Error::InvalidParameter {
                name: "rcond_min",
                reason: format!("must be in (0, 1), got {rcond_min}"),
            })
        }
    }

    fn with_rcond_min_unchecked(mut self, rcond_min: f64) -> Self {
        self.rcond_min = rcond_min;
        self
    }

    pub(crate) fn set_rcond_min(&mut self, rcond_min: f64) {
        self.rcond_min = rcond_min;
    }

    /// The backend.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// The pivot threshold.
    pub fn rcond_min(&self) -> f64 {
        self.rcond_min
    }

    /// Solve `N x = c` into `x` (`x.len()` must be `ne.dim()`; panics otherwise). On `Err`, `x`
    /// is left unchanged. A system with `p = 0` is trivially solved.
    pub fn solve(&mut self, ne: &NormalEquations, x: &mut [f64]) -> Result<SolveMethod, Singular> {
        let p = ne.dim();
        assert_eq!(x.len(), p, "solution length must equal the parameter count");
        if p == 0 {
            return Ok(SolveMethod::Cholesky);
        }
        self.equilibrate(ne)?;
        let fixed = matches!(self.backend, Backend::Auto | Backend::Fixed) && p <= FIXED_MAX;
        let method = if fixed {
            match p {
                1 => self.solve_fixed::<1>(),
                2 => self.solve_fixed::<2>(),
                3 => self.solve_fixed::<3>(),
                4 => self.solve_fixed::<4>(),
                5 => self.solve_fixed::<5>(),
                6 => self.solve_fixed::<6>(),
                7 => self.solve_fixed::<7>(),
                8 => self.solve_fixed::<8>(),
                _ => unreachable!("p <= FIXED_MAX"),
            }
        } else {
            self.solve_faer()
        }?;
        // self.rhs holds y; x = D^-1/2 y.
        if self.rhs.iter().any(|v| !v.is_finite()) {
            return Err(Singular);
        }
        for ((xj, &yj), &sj) in x.iter_mut().zip(&self.rhs).zip(&self.inv_sqrt_d) {
            *xj = sj * yj;
        }
        Ok(method)
    }

    /// Fill `scaled` (full, column-major) with `N'` and `rhs` with `b'`.
    fn equilibrate(&mut self, ne: &NormalEquations) -> Result<(), Singular> {
        let p = ne.dim();
        self.inv_sqrt_d.clear();
        for j in 0..p {
            let d = ne.n[j + j * p];
            if !(d.is_finite() && d > 0.0) {
                return Err(Singular);
            }
            self.inv_sqrt_d.push(1.0 / d.sqrt());
        }
        self.scaled.clear();
        self.scaled.resize(p * p, 0.0);
        for j in 0..p {
            for i in 0..=j {
                let v = ne.n[i + j * p] * self.inv_sqrt_d[i] * self.inv_sqrt_d[j];
                if !v.is_finite() {
                    return Err(Singular);
                }
                self.scaled[i + j * p] = v;
                self.scaled[j + i * p] = v;
            }
        }
        self.rhs.clear();
        self.rhs
            .extend(ne.c.iter().zip(&self.inv_sqrt_d).map(|(c, s)| c * s));
        if self.rhs.iter().any(|v| !v.is_finite()) {
            return Err(Singular);
        }
        Ok(())
    }

    fn solve_fixed<const N: usize>(&mut self) -> Result<SolveMethod, Singular>
    where
        Const<N>: DimMin<Const<N>, Output = Const<N>>,
    {
        let m = SMatrix::<f64, N, N>::from_column_slice(&self.scaled[..N * N]);
        let mut y = nalgebra::SVector::<f64, N>::from_column_slice(&self.rhs[..N]);
        let method = if let Some(l) = nalgebra::Cholesky::new(m).map(|c| c.unpack_dirty()) {
            let ok = (0..N).all(|j| l[(j, j)] * l[(j, j)] >= self.rcond_min);
            if ok && l.solve_lower_triangular_mut(&mut y) && l.tr_solve_lower_triangular_mut(&mut y)
            {
                Some(SolveMethod::Cholesky)
            } else {
                y.copy_from_slice(&self.rhs[..N]);
                None
            }
        } else {
            None
        };
        let method = match method {
            Some(m) => m,
            None => {
                let lu = m.full_piv_lu();
                let u = lu.u();
                let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
                for j in 0..N {
                    lo = lo.min(u[(j, j)].abs());
                    hi = hi.max(u[(j, j)].abs());
                }
                if !(hi > 0.0 && lo >= self.rcond_min * hi && lu.solve_mut(&mut y)) {
                    return Err(Singular);
                }
                SolveMethod::PivotedLu
            }
        };
        self.rhs[..N].copy_from_slice(y.as_slice());
        Ok(method)
    }

    fn solve_faer(&mut self) -> Result<SolveMethod, Singular> {
        let p = self.inv_sqrt_d.len();
        if self.mem_dim < p {
            let req = StackReq::any_of(&[
                llt::factor::cholesky_in_place_scratch::<f64>(p, Par::Seq, Default::default()),
                llt::solve::solve_in_place_scratch::<f64>(p, 1, Par::Seq),
                full_pivoting::factor::lu_in_place_scratch::<usize, f64>(
                    p,
                    p,
                    Par::Seq,
                    Default::default(),
                ),
                full_pivoting::solve::solve_in_place_scratch::<usize, f64>(p, 1, Par::Seq),
            ]);
            self.mem = MemBuffer::new(req);
            self.mem_dim = p;
        }
        self.work.clear();
        self.work.extend_from_slice(&self.scaled);
        let stack = MemStack::new(&mut self.mem);
        {
            let mut a = MatMut::from_column_major_slice_mut(&mut self.work, p, p);
            let chol = llt::factor::cholesky_in_place(
                a.as_mut(),
                Default::default(),
                Par::Seq,
                stack,
                Default::default(),
            );
            let ok = chol.is_ok() && (0..p).all(|j| a[(j, j)] * a[(j, j)] >= self.rcond_min);
            if ok {
                let rhs = MatMut::from_column_major_slice_mut(&mut self.rhs, p, 1);
                llt::solve::solve_in_place_with_conj(a.as_ref(), Conj::No, rhs, Par::Seq, stack);
                return Ok(SolveMethod::Cholesky);
            }
        }
        // Fallback: full-pivoting LU of a fresh copy.
        self.work.clear();
        self.work.extend_from_slice(&self.scaled);
        for v in &mut self.perm {
            v.clear();
            v.resize(p, 0);
        }
        let [rp, rpi, cp, cpi] = &mut self.perm;
        let mut a = MatMut::from_column_major_slice_mut(&mut self.work, p, p);
        let (_, row_perm, col_perm) = full_pivoting::factor::lu_in_place(
            a.as_mut(),
            rp,
            rpi,
            cp,
            cpi,
            Par::Seq,
            stack,
            Default::default(),
        );
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for j in 0..p {
            lo = lo.min(a[(j, j)].abs());
            hi = hi.max(a[(j, j)].abs());
        }
        if !(hi > 0.0 && lo >= self.rcond_min * hi) {
            return Err(Singular);
        }
        let lu: MatRef<'_, f64> = a.as_ref();
        let rhs = MatMut::from_column_major_slice_mut(&mut self.rhs, p, 1);
        full_pivoting::solve::solve_in_place_with_conj(
            lu,
            lu,
            row_perm,
            col_perm,
            Conj::No,
            rhs,
            Par::Seq,
            stack,
        );
        Ok(SolveMethod::PivotedLu)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_dense(p: usize, a: &[f64], c: &[f64]) -> NormalEquations {
        let mut ne = NormalEquations::new(p);
        for j in 0..p {
            for i in 0..=j {
                ne.n[i + j * p] = a[i + j * p];
            }
        }
        ne.c.copy_from_slice(c);
        ne
    }

    const BACKENDS: [Backend; 2] = [Backend::Faer, Backend::Fixed];

    #[test]
    fn indefinite_system_falls_back_to_lu() {
        // [[1, 2], [2, 1]] is symmetric, nonsingular (det -3) and indefinite: Cholesky must fail
        // at the second pivot (1 - 4 < 0) and pivoted LU must solve it exactly (x = (1, 1) for
        // c = (3, 3)); rounding on these small integers is below 4 eps.
        let ne = from_dense(2, &[1.0, 2.0, 2.0, 1.0], &[3.0, 3.0]);
        for b in BACKENDS {
            let mut x = [0.0; 2];
            let m = LinearSolver::new(b).solve(&ne, &mut x).unwrap();
            assert_eq!(m, SolveMethod::PivotedLu, "{b:?}");
            assert!((x[0] - 1.0).abs() < 4.0 * f64::EPSILON, "{b:?} {x:?}");
            assert!((x[1] - 1.0).abs() < 4.0 * f64::EPSILON, "{b:?} {x:?}");
        }
    }

    #[test]
    fn singular_and_unconstrained_are_rejected() {
        // Rank one: rows (1, 1) only.
        let mut ne = NormalEquations::new(2);
        ne.add_row(1.0, &[1.0, 1.0], 1.0);
        ne.add_row(2.0, &[1.0, 1.0], 3.0);
        // A parameter no row touches.
        let mut ne2 = NormalEquations::new(3);
        ne2.add_row(1.0, &[1.0, 0.0, 0.0], 1.0);
        ne2.add_row(1.0, &[0.0, 1.0, 0.0], 1.0);
        for b in BACKENDS {
            let mut x = [7.0; 2];
            assert_eq!(LinearSolver::new(b).solve(&ne, &mut x), Err(Singular));
            assert_eq!(x, [7.0; 2], "x untouched on failure");
            let mut x = [0.0; 3];
            assert_eq!(LinearSolver::new(b).solve(&ne2, &mut x), Err(Singular));
        }
    }

    #[test]
    fn backends_agree_on_badly_scaled_spd_systems() {
        // Columns in very different units (scales 1e-3, 1, 1e3) and a consistent right-hand
        // side with the exact solution x_j = (j + 1) / scale_j, so every term a_j x_j is O(1)
        // and b carries no cancellation. After equilibration the matrix is that of 4p + 3
        // random O(1) rows (condition number O(10..100)), so the solution's relative error is
        // O(cond * p * eps) < 1e-12; 1e-10 leaves a margin and still fails on any unscaled
        // pivot test or a wrong back-substitution.
        for p in [1usize, 3, 5, 7, 9, 12] {
            let scale = |j: usize| 10f64.powi(3 * (j as i32 % 3) - 3);
            let truth: Vec<f64> = (0..p).map(|j| (j as f64 + 1.0) / scale(j)).collect();
            let mut state = 12345u64;
            let mut rnd = || {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            };
            let mut ne = NormalEquations::new(p);
            for _ in 0..(4 * p + 3) {
                let a: Vec<f64> = (0..p).map(|j| rnd() * scale(j)).collect();
                let b: f64 = a.iter().zip(&truth).map(|(a, x)| a * x).sum();
                ne.add_row(1.0 + rnd(), &a, b);
            }
            for back in BACKENDS {
                let mut x = vec![0.0; p];
                let m = LinearSolver::new(back).solve(&ne, &mut x).unwrap();
                assert_eq!(m, SolveMethod::Cholesky);
                for (xj, tj) in x.iter().zip(&truth) {
                    assert!(
                        (xj - tj).abs() <= 1e-10 * tj.abs(),
                        "p={p} {back:?}: {xj} vs {tj}"
                    );
                }
            }
        }
    }

    #[test]
    fn add_sparse_row_matches_add_row() {
        let mut a = NormalEquations::new(5);
        let mut b = NormalEquations::new(5);
        a.add_row(0.7, &[0.0, 1.5, 0.0, -2.0, 0.25], 1.5);
        b.add_sparse_row(0.7, [1, 3, 4], [1.5, -2.0, 0.25], 1.5);
        assert_eq!(a.n, b.n);
        assert_eq!(a.c, b.c);
    }

    #[test]
    fn add_row_fixed_matches_add_row() {
        let mut a = NormalEquations::new(5);
        let mut b = NormalEquations::new(5);
        let row = [1.0, -2.0, 0.5, 3.0, 0.25];
        a.add_row(0.7, &row, 1.5);
        b.add_row_fixed(0.7, &row, 1.5);
        assert_eq!(a.n, b.n);
        assert_eq!(a.c, b.c);
    }
}
