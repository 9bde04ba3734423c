//! Acceleration of the IRLS fixed-point iteration (an option of [`crate::robust::Irls`]).
//!
//! IRLS is the fixed-point iteration `x_{k+1} = G(x_k)`, where `G(x)` solves the weighted normal
//! equations with the weights of the residuals at `x`. Its convergence is linear: near the
//! solution `|x_{k+1} - x*| ~ q |x_k - x*|` with a rate `q < 1` that grows with the share of
//! samples in the loss's bend; the curvature fit's default (Geman-McClure, MAD, tolerance 1e-10)
//! takes about 30 iterations on average and hits the cap of 50 at several per cent of the
//! vertices.
//!
//! **Anderson acceleration** (D. G. Anderson, "Iterative procedures for nonlinear integral
//! equations", J. ACM 12 (1965); in the form of H. F. Walker and P. Ni, "Anderson acceleration
//! for fixed-point iterations", SIAM J. Numer. Anal. 49 (2011), with `beta = 1`) keeps the last
//! `m` differences of the fixed-point residuals `f_j = G(x_j) - x_j` and of the images
//! `g_j = G(x_j)`:
//!
//! ```text
//! dF = [f_{k-m+1} - f_{k-m}, ..., f_k - f_{k-1}],   dG = [g_{k-m+1} - g_{k-m}, ..., g_k - g_{k-1}]
//! gamma = argmin_gamma |f_k - dF gamma|              (an m x m least-squares problem)
//! x_{k+1} = g_k - dG gamma
//! ```
//!
//! For an affine `G` this is GMRES on `x = G(x)` and finds the fixed point of a
//! `p`-parameter problem in at most `p + 1` steps with `m >= p`; for IRLS it turns the linear
//! rate into a faster, locally superlinear one. Each step costs what a plain step costs (one
//! weighted solve and one pass over the residuals) plus the `m x m` problem.
//!
//! **What stays the same.** Every fixed point of the accelerated iteration is a fixed point of
//! `G` (if `f_k = 0` then `gamma = 0` and `x_{k+1} = g_k = x_k`), and the convergence test is the
//! plain one applied to the plain step: stop when `|G(x_k) - x_k| <= tol |x_k|` (for
//! [`crate::robust::Convergence::StepNorm`]), so a converged result is a fixed point of the
//! thesis's iteration to the thesis's tolerance. The solver then takes the plain step
//! `x_{k+1} = G(x_k)`, evaluates it and returns the lowest-cost iterate, as plain IRLS does.
//!
//! **The safeguard** (a residual test, as in the safeguarded Anderson methods of J. Zhang,
//! B. O'Donoghue and S. Boyd, "Globally convergent type-I Anderson acceleration for nonsmooth
//! fixed-point iterations", SIAM J. Optim. 30 (2020)): an extrapolated iterate `x_{k+1}` is kept
//! only if its own plain step is no longer than the plain step of the iterate it came from,
//! `|G(x_{k+1}) - x_{k+1}| <= |G(x_k) - x_k|`. That is checked with the weighted solve the next
//! iteration makes anyway; when it fails, the solver replaces `x_{k+1}` by the plain step
//! `G(x_k)` it had set aside, evaluates it and clears the history (the solve at the rejected
//! point is counted as an iteration). An extrapolated point whose residuals, scale or cost are
//! not finite is replaced at once. The cost is not the test: with the leverage cut, plain IRLS
//! steps themselves raise the cost at about one step in four on the curvature fits (the cut
//! samples are out of the weighted solve but in the cost), so a cost test rejects most
//! extrapolations (measured: 4 per vertex, leaving 18 iterations instead of 13).
//!
//! **A restart where the map changes.** The leverage cut makes `G` piecewise smooth: each set
//! of cut samples defines its own reweighting map. Differences taken across a change of that
//! set mix two maps, so the history is cleared whenever the cut set of the new iterate differs
//! from the previous one's.
//!
//! **What is returned.** Plain IRLS returns the lowest-cost of all its iterates (thesis §5.3,
//! DESIGN.md §4). With the cut, the cost (over all samples) is not what the weighted solves
//! lower, and its minimum along the path is often an iterate before the fixed point. Along an
//! accelerated path the intermediate points are search points whose positions depend on the
//! extrapolation, and on rounding: taking their minimum made the result depend on the path
//! (measured on a noisy 1,500-point torus cloud: 24 points moved by up to 1.6e-5 under a pure
//! rotation of the input, where plain IRLS moves none by more than 5e-9). So with acceleration
//! the candidates are `x_0` and the result: the iterate after a converged test (the plain step
//! `G(x_k)`), or, if the run stops otherwise, its last iterate; the lower-cost one is returned
//! (so a run that only makes things worse still returns `x_0`). With that rule the same
//! rotation moves no point by more than 3e-10.
//!
//! **The `m x m` problem** is solved through its Gram matrix `dF^T dF` by Cholesky; when a
//! pivot falls below `1e-10` of its diagonal entry (the newest column is, to 5 digits, a
//! combination of the older ones, which happens near convergence), the oldest column is dropped
//! and the factorisation repeated; with no column left the step is the plain one.

use crate::error::{Error, Result};

/// The largest Anderson depth accepted (the `m x m` problem is held in fixed arrays).
pub const MAX_DEPTH: usize = 8;

/// How [`crate::robust::Irls`] runs its fixed-point iteration (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Acceleration {
    /// Plain IRLS, `x_{k+1} = G(x_k)` (thesis §5.3.1).
    #[default]
    None,
    /// Safeguarded Anderson acceleration with memory `depth` (1 to [`MAX_DEPTH`]).
    Anderson {
        /// The number of past differences kept, `m`.
        depth: usize,
    },
}

impl Acceleration {
    /// Anderson acceleration with the depth used by the curvature fits' default, 3 (measured
    /// in docs/accuracy.md: depths 2 to 5 take the same number of iterations within 10% on the
    /// 5-parameter curvature fit).
    pub const ANDERSON: Self = Self::Anderson { depth: 3 };

    /// Checks the depth (1 to [`MAX_DEPTH`]), else [`Error::InvalidParameter`].
    pub fn validate(&self) -> Result<()> {
        match *self {
            Acceleration::None => Ok(()),
            Acceleration::Anderson { depth } if (1..=MAX_DEPTH).contains(&depth) => Ok(()),
            Acceleration::Anderson { depth } => Err(Error::InvalidParameter {
                name: "anderson depth",
                reason: format!("must be in 1..={MAX_DEPTH}, got {depth}"),
            }),
        }
    }

    /// Parses `none`, `anderson` (depth 3) or `anderson:M`.
    pub fn from_name(name: &str) -> Result<Self> {
        let bad = || Error::InvalidParameter {
            name: "acceleration",
            reason: format!(
                "`{name}`: expected none, anderson or anderson:M (M in 1..={MAX_DEPTH})"
            ),
        };
        let a = match name.split_once(':') {
            None if name == "none" => Acceleration::None,
            None if name == "anderson" => Self::ANDERSON,
            Some(("anderson", m)) => Acceleration::Anderson {
                depth: m.parse().map_err(|_| bad())?,
            },
            _ => return Err(bad()),
        };
        a.validate().map_err(|_| bad())?;
        Ok(a)
    }

    /// The name [`Acceleration::from_name`] reads back (`none`, `anderson:M`).
    pub fn name(&self) -> String {
        match self {
            Acceleration::None => "none".into(),
            Acceleration::Anderson { depth } => format!("anderson:{depth}"),
        }
    }

    /// The depth `m` (0 for plain IRLS).
    pub fn depth(&self) -> usize {
        match self {
            Acceleration::None => 0,
            Acceleration::Anderson { depth } => *depth,
        }
    }
}

/// The history of an Anderson-accelerated iteration, reusable across solves (no allocation once
/// its buffers have grown to `depth x p`).
#[derive(Clone, Debug, Default)]
pub struct AndersonState {
    p: usize,
    depth: usize,
    /// Number of stored difference columns (`<= depth`).
    cols: usize,
    /// `f_{k-1}` and `g_{k-1}`, when `has_prev`.
    f_prev: Vec<f64>,
    g_prev: Vec<f64>,
    has_prev: bool,
    /// Column-major `p x depth`: column `j` (oldest first) of dF and dG.
    df: Vec<f64>,
    dg: Vec<f64>,
    f: Vec<f64>,
}

impl AndersonState {
    /// Clears the history and sets the sizes for a problem with `p` parameters and memory
    /// `depth` (0: every step is the plain one).
    pub fn reset(&mut self, p: usize, depth: usize) {
        self.p = p;
        self.depth = depth.min(MAX_DEPTH);
        self.cols = 0;
        self.has_prev = false;
        for v in [
            &mut self.f_prev,
            &mut self.g_prev,
            &mut self.f,
            &mut self.df,
            &mut self.dg,
        ] {
            v.clear();
        }
        self.f_prev.resize(p, 0.0);
        self.g_prev.resize(p, 0.0);
        self.f.resize(p, 0.0);
        self.df.resize(p * self.depth, 0.0);
        self.dg.resize(p * self.depth, 0.0);
    }

    /// Forgets the past (after a rejected extrapolation); sizes stay.
    pub fn forget(&mut self) {
        self.cols = 0;
        self.has_prev = false;
    }

    /// Records the plain step `g = G(x)` from the iterate `x` and writes the accelerated next
    /// iterate into `out` (see the module docs). Returns `false`, leaving `out` untouched, when
    /// there is no usable history (the first step after a reset, or every column dropped): the
    /// next iterate is then the plain `g`. All slices have length `p`.
    pub fn extrapolate(&mut self, x: &[f64], g: &[f64], out: &mut [f64]) -> bool {
        let p = self.p;
        if self.depth == 0 {
            return false;
        }
        for i in 0..p {
            self.f[i] = g[i] - x[i];
        }
        if self.has_prev {
            if self.cols == self.depth {
                self.drop_oldest();
            }
            let c = self.cols;
            let df = &mut self.df[c * p..(c + 1) * p];
            let dg = &mut self.dg[c * p..(c + 1) * p];
            for (i, (d, e)) in df.iter_mut().zip(dg.iter_mut()).enumerate() {
                *d = self.f[i] - self.f_prev[i];
                *e = g[i] - self.g_prev[i];
            }
            self.cols += 1;
        }
        self.f_prev.copy_from_slice(&self.f);
        self.g_prev.copy_from_slice(g);
        self.has_prev = true;
        let Some(gamma) = self.coefficients() else {
            return false;
        };
        let c = self.cols;
        out.copy_from_slice(g);
        for (j, &gj) in gamma.iter().enumerate().take(c) {
            let col = &self.dg[j * p..(j + 1) * p];
            for i in 0..p {
                out[i] -= gj * col[i];
            }
        }
        out.iter().all(|v| v.is_finite())
    }

    /// Drops the oldest stored column of dF and dG (`cols >= 1`).
    fn drop_oldest(&mut self) {
        let p = self.p;
        self.df.copy_within(p.., 0);
        self.dg.copy_within(p.., 0);
        self.cols -= 1;
    }

    /// `gamma = argmin |f - dF gamma|` over the stored columns, by Cholesky of the Gram matrix,
    /// dropping the oldest column while a pivot is below `1e-10` of its diagonal entry; `None`
    /// when no column is left.
    fn coefficients(&mut self) -> Option<[f64; MAX_DEPTH]> {
        let p = self.p;
        loop {
            let c = self.cols;
            if c == 0 {
                return None;
            }
            let col = |j: usize| &self.df[j * p..(j + 1) * p];
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(u, v)| u * v).sum::<f64>();
            let mut l = [[0.0f64; MAX_DEPTH]; MAX_DEPTH];
            let mut rhs = [0.0f64; MAX_DEPTH];
            let mut ok = true;
            for j in 0..c {
                rhs[j] = dot(col(j), &self.f);
                for k in 0..=j {
                    let mut s = dot(col(j), col(k));
                    for (lj, lk) in l[j][..k].iter().zip(&l[k][..k]) {
                        s -= lj * lk;
                    }
                    if k == j {
                        let diag = dot(col(j), col(j));
                        if !(s > 1e-10 * diag && s.is_finite()) {
                            ok = false;
                            break;
                        }
                        l[j][j] = s.sqrt();
                    } else {
                        l[j][k] = s / l[k][k];
                    }
                }
                if !ok {
                    break;
                }
            }
            if !ok {
                self.drop_oldest();
                continue;
            }
            // Forward then back substitution: L L^T gamma = rhs.
            let mut y = [0.0f64; MAX_DEPTH];
            for j in 0..c {
                let s: f64 = (0..j).map(|k| l[j][k] * y[k]).sum();
                y[j] = (rhs[j] - s) / l[j][j];
            }
            let mut gamma = [0.0f64; MAX_DEPTH];
            for j in (0..c).rev() {
                let s: f64 = (j + 1..c).map(|k| l[k][j] * gamma[k]).sum();
                gamma[j] = (y[j] - s) / l[j][j];
            }
            return Some(gamma);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An affine map G(x) = A x + b with a contraction A (spectral radius 0.9): plain iteration
    /// needs about 220 steps for 1e-10; Anderson with m >= p = 3 is GMRES and reaches the fixed
    /// point (to rounding) within p + 1 = 4 extrapolated steps after the first plain one.
    #[test]
    fn anderson_solves_an_affine_fixed_point_in_p_plus_one_steps() {
        let a = [[0.9, 0.05, 0.0], [0.0, 0.5, 0.1], [0.02, 0.0, -0.7]];
        let b = [1.0, -2.0, 0.5];
        let g_of = |x: &[f64]| -> Vec<f64> {
            (0..3)
                .map(|i| (0..3).map(|j| a[i][j] * x[j]).sum::<f64>() + b[i])
                .collect()
        };
        // The fixed point x* = (I - A)^{-1} b, by plain iteration run long.
        let mut xs = vec![0.0; 3];
        for _ in 0..2000 {
            xs = g_of(&xs);
        }
        let mut st = AndersonState::default();
        st.reset(3, 3);
        let mut x = vec![0.0; 3];
        let mut out = vec![0.0; 3];
        for _ in 0..5 {
            let g = g_of(&x);
            if st.extrapolate(&x, &g, &mut out) {
                x.copy_from_slice(&out);
            } else {
                x = g;
            }
        }
        let err: f64 = x.iter().zip(&xs).map(|(u, v)| (u - v).abs()).sum();
        assert!(err < 1e-9, "after 5 steps: {x:?} vs {xs:?}");
    }

    #[test]
    fn fixed_points_are_kept_and_names_round_trip() {
        // At a fixed point f = 0, so gamma = 0 and the step is g = x.
        let mut st = AndersonState::default();
        st.reset(2, 2);
        let mut out = [0.0; 2];
        assert!(!st.extrapolate(&[1.0, 2.0], &[1.5, 2.0], &mut out));
        // Second call at the fixed point of some map: f = 0, dF = (-0.5, 0).
        assert!(st.extrapolate(&[3.0, 4.0], &[3.0, 4.0], &mut out));
        assert_eq!(out, [3.0, 4.0]);
        for a in [Acceleration::None, Acceleration::Anderson { depth: 5 }] {
            assert_eq!(Acceleration::from_name(&a.name()).unwrap(), a);
        }
        assert_eq!(
            Acceleration::from_name("anderson").unwrap(),
            Acceleration::ANDERSON
        );
        for bad in ["anderson:0", "anderson:9", "anderson:x", "fast", ""] {
            assert!(Acceleration::from_name(bad).is_err(), "{bad}");
        }
    }
}
