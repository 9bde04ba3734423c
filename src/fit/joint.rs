//! The normal-variation model with the curvature's first derivative as unknowns (the "joint"
//! model): a higher-order alternative to thesis eq. 4.5 for the robust fit
//! ([`FitModel::Joint`]).
//!
//! **Why.** Thesis eq. 4.5 models the normal difference of every pair `(p_i, p_j)` of the
//! support as `S e`, `e = p_j - p_i`, with one shape operator `S` over the whole support. Write
//! the tangential part of the normal field around the centre, in the centre's frame `(u, v, n)`,
//! as `n_t(x) = S x + C(x, x) / 2 + O(|x|^3)`, with `C` the symmetric derivative tensor of the
//! second fundamental form (thesis §4.4: `C_uuu, C_uuv, C_uvv, C_vvv`). Then, exactly up to
//! `O(r^3)` on a support of radius `r`,
//!
//! ```text
//! n_t(p_j) - n_t(p_i) = S e + (C(p_j, p_j) - C(p_i, p_i)) / 2 = S e + C(m, e),
//! m = (p_i + p_j) / 2 (the pair's midpoint, tangential coordinates).
//! ```
//!
//! The plain fit therefore estimates `S + C(m_bar, .)`, `m_bar` a weighted mean midpoint: a
//! first-order bias wherever the support is not symmetric about the centre (irregular
//! tessellations, a non-uniform parametric spacing, supports reaching a boundary). No choice of
//! radius removes it. The joint model fits `C` along with `S`, which removes that term.
//!
//! **The rows.** Unknowns `y = (a, b, d, C_uuu, C_uuv, C_uvv, C_vvv)`, `S = [[a, b], [b, d]]`;
//! a sample with `e = (e_u, e_v, e_n)`, midpoint `(m_u, m_v)` and normal difference
//! `(dn_u, dn_v)` gives
//!
//! ```text
//! [e_u, e_v, 0,   m_u e_u, m_v e_u + m_u e_v, m_v e_v,           0      ] . y = dn_u
//! [0,   e_u, e_v, 0,       m_u e_u,           m_v e_u + m_u e_v, m_v e_v] . y = dn_v
//! ```
//!
//! The thesis's two normal-component unknowns (the `e_n` columns of eq. 4.5) are left out:
//! `e_n = m^T S e + O(r^3)` is quadratic in position like the `C` columns, so with both the
//! normal equations are near singular (measured with all nine unknowns: the clean polar
//! cylinder 5-35x worse than the plain fit; `examples/joint_fit.rs` of commit cc2b691).
//!
//! **Cost and variance.** Two more unknowns than the plain fit; where `C = 0` or the support is
//! symmetric they only add variance. Measured (docs/accuracy.md, "The fit's model on
//! asymmetric supports"): on the full accuracy bench the fixed fit's RMS of H, joint / plain,
//! geometric mean 0.947 on the noise suite, 0.824 on the tessellations, 0.902 on the decimated
//! meshes, single cells up to 1.18-1.56x worse (the sphere at 20% noise, the coarse mixed
//! cylinder), RMS of k1 1.007 / 0.951 / 0.981; the adaptive support wins 44 of the 84
//! `AD_MID` cells with it against 39 with the plain model. With the batch's vector passes
//! the fixed joint fit of the 100K-face torus at 2% noise takes 1.5x the fixed
//! plain fit's time (2.45 s against 1.59 s, medians of 3; 3.60 s before them).

//!
//! **The refit** ([`FitModel::JointRefit`]). The plain model's robust fit runs as
//! usual; then the joint model is solved once by weighted least squares,
//! `y = argmin sum_i w_i |A_i y - b_i|^2`, with that fit's final IRLS weights (prior x loss
//! weight at the plain solution, leverage cut applied), except that samples with a point the
//! plain fit does not explain get weight 0 ([`RefitWeights`]). The plain fit decides which
//! samples are outliers; the refit only removes the derivative's bias from the shape operator
//! of the others. It falls back to the plain fit where the derivative unknowns and the points
//! left out together widen the variances of `(a, b, d)` more than [`JOINT_MAX_INFLATION`]
//! times against the S-only fit on the plain fit's samples ([`refit_inflation`]), and where it
//! would change the shape operator by more than half of the plain fit's (the trust region,
//! [`REFIT_MAX_CHANGE`]: beside a crease the derivative unknowns absorb the
//! crease's normals as a steep ramp of curvature). A weighted least-squares fit of a model
//! exact to `O(r^2)` is second order for any bounded positive weights, so the refit keeps the
//! joint model's order on one-sided supports (tests/joint_model.rs). Measured
//! (docs/accuracy.md, "The one-step joint refit" and "The refit's trust region"): on the full
//! accuracy bench, RMS of H refit / plain 0.944 (noise suite), 0.813 (tessellations), 0.897
//! (decimated), RMS of k1 0.967 / 0.941 / 0.966 (without the trust region 0.937 / 0.795 /
//! 0.891 and 0.965 / 0.913 / 0.965), each better than the joint IRLS fit's; the fixed refit
//! costs 1.1-1.2x the plain fit. Beside the chamfered box's creases at 1-5% noise its ring-1
//! mean `|k1|` is 0.062-0.067 median edges against the plain fit's 0.061-0.065 (without the
//! trust region 0.12-0.14). Beside a crease between curved faces the trust region, relative to
//! `|S|`, does not act: on the capped cylinder of thesis Fig. 5.6 (2% noise) the first row
//! below the rim has mean `|k2|` 0.079 against the plain fit's 0.041, which is why the refit
//! is not the default.

use super::samples::NormalVariationSample;
use crate::error::{Error, Result};
use crate::geometry::{Frame, Vec3};
use crate::robust::{LinearModel, NormalEquations};
use crate::simd::{Kernel, PairTable, Simd};
use nalgebra::SMatrix;

/// The number of unknowns of the joint model.
pub const JOINT_UNKNOWNS: usize = 7;

/// Which normal-variation model the robust fit solves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum FitModel {
    /// Thesis eq. 4.5: the shape operator and the two normal-component unknowns (5 unknowns).
    #[default]
    Plain,
    /// The shape operator and its first derivative `C` (7 unknowns; the module docs).
    Joint,
    /// The plain model's robust fit, then one weighted least-squares solve of the joint
    /// model with the plain fit's final IRLS weights (the module docs, "The refit"). The
    /// diagnostics (iterations, termination, sigma, inlier share) are the plain fit's.
    JointRefit,
}

impl FitModel {
    /// Every model.
    pub const ALL: [FitModel; 3] = [FitModel::Plain, FitModel::Joint, FitModel::JointRefit];

    /// The model's name: `plain`, `joint` or `joint-refit`.
    pub fn name(&self) -> &'static str {
        match self {
            FitModel::Plain => "plain",
            FitModel::Joint => "joint",
            FitModel::JointRefit => "joint-refit",
        }
    }

    /// The model of a name ([`FitModel::name`]).
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| Error::InvalidParameter {
                name: "fit model",
                reason: format!("unknown model '{name}' (expected plain, joint or joint-refit)"),
            })
    }
}

/// The tangential coordinates of each sample's midpoint in `frame`, divided by `scale`, for
/// samples whose [`NormalVariationSample::points`] index `offsets` (a neighbourhood's
/// `p_k - p_centre`).
///
/// **The scale.** With midpoints in units of `scale` (the robust fit passes the local spacing
/// `h`) the model's `C` columns scale with lengths as its `S` columns do, so the normal
/// equations' conditioning, and with it every decision the solver takes from it, does not
/// depend on the mesh's units; the fitted derivative entries are then `scale x C`. A `scale`
/// that is not positive and finite is taken as 1.
///
/// `out` is replaced. Samples whose indices are out of range get the midpoint of nothing
/// (`[0, 0]`); the region samplers never produce them.
pub fn midpoints_into(
    samples: &[NormalVariationSample],
    offsets: &[Vec3],
    frame: &Frame,
    scale: f64,
    out: &mut Vec<[f64; 2]>,
) {
    let inv = if scale > 0.0 && scale.is_finite() {
        1.0 / scale
    } else {
        1.0
    };
    out.clear();
    out.extend(samples.iter().map(|s| {
        let get = |k: u32| offsets.get(k as usize).map_or(Vec3::zeros(), |o| *o);
        let m = (0.5 * inv) * (get(s.points[0]) + get(s.points[1]));
        [m.dot(&frame.u), m.dot(&frame.v)]
    }));
}

/// The joint model over a set of samples and their midpoints, laid out for the IRLS solver
/// (reusable: [`JointBatch::load`] refills it without allocating once its buffers have grown).
///
/// **Layout.** Both rows of a sample carry the same five coefficients
/// `q = (e_u, e_v, m_u e_u, m_v e_u + m_u e_v, m_v e_v)`, on the unknowns `(0, 1, 3, 4, 5)`
/// (the `u` row) and `(1, 2, 4, 5, 6)` (the `v` row): so `sum w A^T A` is fixed by the 15
/// distinct sums `sum w q_k q_l`, each added at two places, and `A^T W b` by the 10 sums
/// `sum w q_k b_u`, `sum w q_k b_v`. The batch stores `q` and the right-hand sides `(b_u, b_v)`
/// column by column (one vector per coefficient, so the passes run four samples per
/// instruction), the prior weights and the leverage flags per sample.
///
/// **The batched sums.** [`LinearModel::accumulate_weighted`] forms the 25 sums in four
/// partial sums each (sample `i` into lane `i mod 4`, every term `(w q_k) q_l` added by one
/// fused multiply-add, lanes added pairwise at the end) by [`Simd::pair_sums`], with AVX2/FMA
/// instructions where the CPU has them and the same operations in scalar code otherwise, so
/// both give the same values bit for bit; they equal the per-row accumulation up to the order
/// of the sums.
#[derive(Clone, Debug, Default)]
pub struct JointBatch {
    /// `q_0 .. q_4`, `b_u`, `b_v`, one column each.
    cols: [Vec<f64>; 7],
    weight: Vec<f64>,
    leverage: Vec<bool>,
    points: Vec<[u32; 2]>,
}

/// The unknowns of the `u` and the `v` row that the coefficients `q` multiply.
const U_COLS: [usize; 5] = [0, 1, 3, 4, 5];
const V_COLS: [usize; 5] = [1, 2, 4, 5, 6];

/// The batch's column of `b_u` and of `b_v`.
const BU: usize = 5;
const BV: usize = 6;

/// The 25 sums of [`JointBatch::accumulate_weighted`], in this order: the 15 products
/// `(k, l)`, `k <= l < 5`, of [`PAIRS`], then `q_k b_u` and `q_k b_v` for `k = 0 .. 4`
/// (the pair `(k, BU)`, `(k, BV)`).
const SUMS: usize = 25;

/// Every `(k, l)` column pair whose weighted product the batch sums (the order of [`SUMS`]).
/// The first [`SPLIT`] are those with `k < 2`, the rest those with `k >= 2` (two passes of the
/// vector code, each with few enough accumulators to stay in registers).
const PAIRS: [(usize, usize); SUMS] = [
    (0, 0),
    (0, 1),
    (0, 2),
    (0, 3),
    (0, 4),
    (0, BU),
    (0, BV),
    (1, 1),
    (1, 2),
    (1, 3),
    (1, 4),
    (1, BU),
    (1, BV),
    (2, 2),
    (2, 3),
    (2, 4),
    (2, BU),
    (2, BV),
    (3, 3),
    (3, 4),
    (3, BU),
    (3, BV),
    (4, 4),
    (4, BU),
    (4, BV),
];
const SPLIT: usize = 13;

impl JointBatch {
    /// An empty batch.
    pub fn new() -> Self {
        Self::default()
    }

    /// Replaces the content with `samples` and their midpoints `mid` (one per sample,
    /// [`midpoints_into`]; in units of a scale `l`, the fitted derivative entries are
    /// `l x C`). Errors if the lengths differ.
    pub fn load(&mut self, samples: &[NormalVariationSample], mid: &[[f64; 2]]) -> Result<()> {
        if samples.len() != mid.len() {
            return Err(Error::InvalidParameter {
                name: "midpoints",
                reason: format!("{} midpoints for {} samples", mid.len(), samples.len()),
            });
        }
        let n = samples.len();
        for c in &mut self.cols {
            c.resize(n, 0.0);
        }
        self.weight.resize(n, 0.0);
        self.leverage.resize(n, false);
        self.points.resize(n, [0, 0]);
        let [q0, q1, q2, q3, q4, bu, bv] = &mut self.cols;
        let (q0, q1, q2, q3, q4, bu, bv) = (
            &mut q0[..n],
            &mut q1[..n],
            &mut q2[..n],
            &mut q3[..n],
            &mut q4[..n],
            &mut bu[..n],
            &mut bv[..n],
        );
        let (weight, leverage, points) = (
            &mut self.weight[..n],
            &mut self.leverage[..n],
            &mut self.points[..n],
        );
        for i in 0..n {
            let s = &samples[i];
            let [mu, mv] = mid[i];
            let (eu, ev) = (s.a.x, s.a.y);
            q0[i] = eu;
            q1[i] = ev;
            q2[i] = mu * eu;
            q3[i] = mv * eu + mu * ev;
            q4[i] = mv * ev;
            bu[i] = s.b.x;
            bv[i] = s.b.y;
            weight[i] = s.weight;
            leverage[i] = s.leverage_candidate;
            points[i] = s.points;
        }
        Ok(())
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.weight.len()
    }

    /// Whether the batch holds no sample.
    pub fn is_empty(&self) -> bool {
        self.weight.is_empty()
    }

    /// The five coefficients `q` of sample `i`.
    #[inline]
    fn q(&self, i: usize) -> [f64; 5] {
        std::array::from_fn(|k| self.cols[k][i])
    }

    /// The two rows and right-hand sides of sample `i` (the module docs).
    #[inline]
    pub fn rows(&self, i: usize) -> ([[f64; JOINT_UNKNOWNS]; 2], [f64; 2]) {
        let q = self.q(i);
        let mut r = [[0.0; JOINT_UNKNOWNS]; 2];
        for k in 0..5 {
            r[0][U_COLS[k]] = q[k];
            r[1][V_COLS[k]] = q[k];
        }
        (r, [self.cols[BU][i], self.cols[BV][i]])
    }

    /// The residual vector of sample `i` at `x`.
    #[inline]
    fn residual_vector(&self, i: usize, x: &[f64]) -> (f64, f64) {
        let q = self.q(i);
        let ru = q[0] * x[0] + q[1] * x[1] + q[2] * x[3] + q[3] * x[4] + q[4] * x[5];
        let rv = q[0] * x[1] + q[1] * x[2] + q[2] * x[4] + q[3] * x[5] + q[4] * x[6];
        (ru - self.cols[BU][i], rv - self.cols[BV][i])
    }

    /// The sample count, after checking that `weights` and every column have it.
    fn check_lengths(&self, weights: &[f64]) -> usize {
        let n = self.weight.len();
        assert_eq!(weights.len(), n, "one weight per sample");
        for c in &self.cols {
            assert_eq!(c.len(), n, "columns of equal length");
        }
        n
    }
}

impl LinearModel for JointBatch {
    fn parameters(&self) -> usize {
        JOINT_UNKNOWNS
    }
    fn samples(&self) -> usize {
        self.weight.len()
    }
    #[inline]
    fn residual(&self, i: usize, x: &[f64]) -> f64 {
        let (u, v) = self.residual_vector(i, x);
        (u * u + v * v).sqrt()
    }
    #[inline]
    fn accumulate(&self, i: usize, weight: f64, ne: &mut NormalEquations) {
        let (r, y) = self.rows(i);
        ne.add_row(weight, &r[0], y[0]);
        ne.add_row(weight, &r[1], y[1]);
    }
    fn prior_weight(&self, i: usize) -> f64 {
        self.weight[i]
    }
    fn leverage_candidate(&self, i: usize) -> bool {
        self.leverage[i]
    }
    /// `ru^2 + rv^2` per sample, the same arithmetic as [`JointBatch::residual`] before its
    /// square root (so the same values), compiled for the detected [`Simd`] path.
    fn squared_residuals_into(&self, x: &[f64], out: &mut [f64]) -> bool {
        Simd::detect().run(JointSquaredResiduals { m: self, x, out })
    }
    /// The 25 sums of the type's docs, then each placed at its entries.
    fn accumulate_weighted(&self, weights: &[f64], ne: &mut NormalEquations) {
        place_sums(&joint_sums(Simd::detect(), self, weights), ne)
    }
}

/// `out[i] = ru^2 + rv^2` for every sample, in one pass compiled for the [`Simd`] path;
/// whether all are finite.
struct JointSquaredResiduals<'a> {
    m: &'a JointBatch,
    x: &'a [f64],
    out: &'a mut [f64],
}

impl Kernel for JointSquaredResiduals<'_> {
    type Output = bool;
    #[inline(always)]
    fn run(self) -> bool {
        let Self { m, x, out } = self;
        let x: [f64; JOINT_UNKNOWNS] = x[..JOINT_UNKNOWNS].try_into().expect("7 parameters");
        let n = m.weight.len();
        assert_eq!(out.len(), n, "one residual per sample");
        let [q0, q1, q2, q3, q4, bu, bv] = &m.cols;
        let (q0, q1, q2, q3, q4, bu, bv) = (
            &q0[..n],
            &q1[..n],
            &q2[..n],
            &q3[..n],
            &q4[..n],
            &bu[..n],
            &bv[..n],
        );
        let mut bad = 0usize;
        for i in 0..n {
            let ru = q0[i] * x[0] + q1[i] * x[1] + q2[i] * x[3] + q3[i] * x[4] + q4[i] * x[5];
            let rv = q0[i] * x[1] + q1[i] * x[2] + q2[i] * x[4] + q3[i] * x[5] + q4[i] * x[6];
            let (u, v) = (ru - bu[i], rv - bv[i]);
            let s = u * u + v * v;
            bad += usize::from(!s.is_finite());
            out[i] = s;
        }
        bad == 0
    }
}

/// The first [`SPLIT`] pairs of [`PAIRS`] (one pass of [`Simd::pair_sums`]).
struct LowPairs;
impl PairTable<SPLIT> for LowPairs {
    const PAIRS: [(usize, usize); SPLIT] = sub_table::<0, SPLIT>();
}

/// The pairs of [`PAIRS`] from [`SPLIT`] on (the second pass).
struct HighPairs;
impl PairTable<{ SUMS - SPLIT }> for HighPairs {
    const PAIRS: [(usize, usize); SUMS - SPLIT] = sub_table::<SPLIT, { SUMS - SPLIT }>();
}

/// `PAIRS[LO .. LO + N]`.
const fn sub_table<const LO: usize, const N: usize>() -> [(usize, usize); N] {
    let mut out = [(0, 0); N];
    let mut j = 0;
    while j < N {
        out[j] = PAIRS[LO + j];
        j += 1;
    }
    out
}

/// The 25 sums (the order of [`PAIRS`]) on the [`Simd`] path, in two passes of
/// [`Simd::pair_sums`] over the columns (13 and 12 accumulators, few enough to stay in
/// registers); each sum's value does not depend on the pass it is in.
fn joint_sums(simd: Simd, m: &JointBatch, weights: &[f64]) -> [f64; SUMS] {
    let n = m.check_lengths(weights);
    let cols: [&[f64]; 7] = std::array::from_fn(|k| &m.cols[k][..n]);
    let low = simd.pair_sums(LowPairs, weights, cols);
    let high = simd.pair_sums(HighPairs, weights, cols);
    std::array::from_fn(|p| if p < SPLIT { low[p] } else { high[p - SPLIT] })
}

/// Where each of the 15 matrix sums goes: `(sum, (i, j) of the u rows, (i, j) of the v
/// rows)`, `i <= j`; and each of the 10 right-hand-side sums: `(sum, entry)`.
const MATRIX_TARGETS: [(usize, [usize; 2], [usize; 2]); 15] = matrix_targets();
const RHS_TARGETS: [(usize, usize); 10] = rhs_targets();

const fn upper(a: usize, b: usize) -> [usize; 2] {
    if a <= b {
        [a, b]
    } else {
        [b, a]
    }
}

const fn matrix_targets() -> [(usize, [usize; 2], [usize; 2]); 15] {
    let mut out = [(0, [0, 0], [0, 0]); 15];
    let (mut p, mut o) = (0, 0);
    while p < SUMS {
        let (k, l) = PAIRS[p];
        if l < 5 {
            out[o] = (p, upper(U_COLS[k], U_COLS[l]), upper(V_COLS[k], V_COLS[l]));
            o += 1;
        }
        p += 1;
    }
    out
}

const fn rhs_targets() -> [(usize, usize); 10] {
    let mut out = [(0, 0); 10];
    let (mut p, mut o) = (0, 0);
    while p < SUMS {
        let (k, l) = PAIRS[p];
        if l == BU {
            out[o] = (p, U_COLS[k]);
            o += 1;
        } else if l == BV {
            out[o] = (p, V_COLS[k]);
            o += 1;
        }
        p += 1;
    }
    out
}

/// The sums placed at their entries of `sum w A^T A` and `A^T W b` (the type's docs).
fn place_sums(s: &[f64; SUMS], ne: &mut NormalEquations) {
    for (p, [ui, uj], [vi, vj]) in MATRIX_TARGETS {
        *ne.upper_mut(ui, uj) += s[p];
        *ne.upper_mut(vi, vj) += s[p];
    }
    let rhs = ne.rhs_mut();
    for (p, r) in RHS_TARGETS {
        rhs[r] += s[p];
    }
}

/// The sample weights of the one-step refit ([`FitModel::JointRefit`]; reusable scratch).
///
/// **Points the plain fit does not explain are left out.** For each point `p` of the support
/// (offset `o_p = p - centre`, normal `n_p`, both in the centre's frame) the plain fit
/// `x = (a, b, c, d, e)` predicts the tangential normal difference to the centre (thesis
/// eq. 4.5 for the pair `(centre, p)`); its residual is
/// `r_p = |(a o_u + b o_v + c o_n - n_u, b o_u + d o_v + e o_n - n_v)|`. With the thesis's
/// MAD scale of those residuals, `s = 1.4826 median(r_p)`, a point with `r_p > 2 s` (the
/// thesis's 2-sigma cut, applied to points) is left out with every pair it is in; the other
/// samples keep the plain fit's final weights. Why: beside a crease the points across it
/// (their normals off by the crease angle) carry a share of the plain fit's weight, and the
/// derivative unknowns bend the normal field toward them; measured on the chamfered box at
/// 1-5% noise, the fixed refit's ring-1 mean `|k1|` falls from 0.170-0.181 to 0.120-0.139
/// (docs/accuracy.md, "The one-step joint refit"). The refit then checks its conditioning
/// against the plain fit's samples ([`refit_inflation`]).
#[derive(Clone, Debug, Default)]
pub struct RefitWeights {
    residuals: Vec<f64>,
    sorted: Vec<f64>,
    weights: Vec<f64>,
}

impl RefitWeights {
    /// The refit's weights for `samples` (whose point indices index `offsets` and `normals`),
    /// from the plain fit `x` in `frame` and that fit's final weights `weights` (one per
    /// sample). Samples with an index out of range get weight 0.
    pub fn compute(
        &mut self,
        samples: &[NormalVariationSample],
        offsets: &[Vec3],
        normals: &[Vec3],
        frame: &Frame,
        x: &[f64; 5],
        weights: &[f64],
    ) -> &[f64] {
        self.residuals.clear();
        for (o, n) in offsets.iter().zip(normals) {
            let e = [o.dot(&frame.u), o.dot(&frame.v), o.dot(&frame.n)];
            let r0 = x[0] * e[0] + x[1] * e[1] + x[2] * e[2] - n.dot(&frame.u);
            let r1 = x[1] * e[0] + x[3] * e[1] + x[4] * e[2] - n.dot(&frame.v);
            self.residuals.push((r0 * r0 + r1 * r1).sqrt());
        }
        self.sorted.clear();
        self.sorted.extend_from_slice(&self.residuals);
        let mid = self.sorted.len() / 2;
        let median = if self.sorted.is_empty() {
            0.0
        } else {
            *self
                .sorted
                .select_nth_unstable_by(mid, |a, b| a.total_cmp(b))
                .1
        };
        let cut = 2.0 * 1.4826 * median;
        let kept = |k: u32| self.residuals.get(k as usize).is_some_and(|&r| r <= cut);
        self.weights.clear();
        self.weights
            .extend(samples.iter().zip(weights).map(|(smp, &w)| {
                if kept(smp.points[0]) && kept(smp.points[1]) {
                    w
                } else {
                    0.0
                }
            }));
        &self.weights
    }

    /// The weights of the last [`RefitWeights::compute`].
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
}

/// The joint model's start from a plain fit `x = (a, b, c, d, e)`: `(a, b, d, 0, 0, 0, 0)`.
pub fn start_from_plain(x: &[f64; 5]) -> [f64; JOINT_UNKNOWNS] {
    [x[0], x[1], x[3], 0.0, 0.0, 0.0, 0.0]
}

/// The joint solution `y` written in the plain model's slots, `(a, b, 0, d, 0)`, so that
/// `[x[0], x[1], x[3]]` are the shape-operator entries as for a plain fit.
pub fn as_plain(y: &[f64; JOINT_UNKNOWNS]) -> [f64; 5] {
    [y[0], y[1], 0.0, y[2], 0.0]
}

/// The joint model's weighted normal matrix `M = sum_i w_i A_i^T A_i`.
pub type JointMatrix = SMatrix<f64, JOINT_UNKNOWNS, JOINT_UNKNOWNS>;

/// Per-thread scratch of [`joint_normal_matrix`] and [`joint_standard_errors`].
#[derive(Clone, Debug, Default)]
pub struct JointScratch {
    ne: NormalEquations,
    g: Vec<[f64; 5]>,
}

/// The weighted normal matrix of `model` with weights `weights` (the batched pass of
/// [`JointBatch`]), computed once per fit for both [`variance_inflation`] and
/// [`joint_standard_errors`]. `None` when `weights` has the wrong length.
pub fn joint_normal_matrix(
    model: &JointBatch,
    weights: &[f64],
    scratch: &mut JointScratch,
) -> Option<JointMatrix> {
    if weights.len() != model.len() {
        return None;
    }
    scratch.ne.reset(JOINT_UNKNOWNS);
    model.accumulate_weighted(weights, &mut scratch.ne);
    joint_matrix_of(&scratch.ne)
}

/// The matrix of normal equations of the joint model (for example those a
/// [`crate::robust::IrlsWorkspace::weighted_least_squares`] solve assembled), as a
/// [`JointMatrix`]; `None` when they are not of 7 unknowns.
pub fn joint_matrix_of(ne: &NormalEquations) -> Option<JointMatrix> {
    (ne.dim() == JOINT_UNKNOWNS).then(|| JointMatrix::from_fn(|i, j| ne.matrix(i.min(j), i.max(j))))
}

/// Standard errors of `(a, b, d)` of a joint fit with final weights `weights` and their normal
/// matrix `m` ([`joint_normal_matrix`]), by the per-point sandwich of
/// [`crate::curvature::adaptive::fit_standard_errors`] written for the 7 unknowns.
///
/// With `A_i` the 2x7 rows of sample `i`, `M = sum_i w_i A_i^T A_i` and, for each point `p`,
/// `G_p = sum_{samples (p, j)} w A^T - sum_{samples (i, p)} w A^T` (a normal perturbation of
/// point `p` enters the residual of `(i, j)` as `+eps_i`, `-eps_j`):
/// `Cov(y) = tau^2 M^-1 (sum_p G_p G_p^T) M^-1`, `tau = sigma / (1.7456 sqrt 2)` (the MAD scale
/// of a pair's residual norm for Gaussian noise of `tau` per point and component). Returns
/// `None` when the lengths differ, `M` is singular or a result is not finite.
pub fn joint_standard_errors(
    model: &JointBatch,
    weights: &[f64],
    m: &JointMatrix,
    points: usize,
    sigma: f64,
    scratch: &mut JointScratch,
) -> Option<[f64; 3]> {
    if weights.len() != model.len() {
        return None;
    }
    // Both columns of G_p carry the same five sums g_p = sum (+-) w q, on the rows U_COLS and
    // V_COLS (the two rows of a sample share q; the batch's docs), so
    // sum_p G_p G_p^T = U(T) + V(T) with the 5x5 T = sum_p g_p g_p^T placed at U_COLS x U_COLS
    // and at V_COLS x V_COLS.
    let g = &mut scratch.g;
    g.clear();
    g.resize(points, [0.0; 5]);
    for (i, &w) in weights.iter().enumerate() {
        if w == 0.0 {
            continue;
        }
        let q = model.q(i);
        let [a, b] = model.points[i];
        let gp = g.get_mut(a as usize)?;
        for k in 0..5 {
            gp[k] += w * q[k];
        }
        let gq = g.get_mut(b as usize)?;
        for k in 0..5 {
            gq[k] -= w * q[k];
        }
    }
    let mut t = [[0.0f64; 5]; 5];
    for gp in g.iter() {
        for k in 0..5 {
            for l in k..5 {
                t[k][l] += gp[k] * gp[l];
            }
        }
    }
    let minv = m.try_inverse()?;
    let mut meat = JointMatrix::zeros();
    for k in 0..5 {
        for l in k..5 {
            for cols in [U_COLS, V_COLS] {
                let (i, j) = (cols[k], cols[l]);
                meat[(i, j)] += t[k][l];
                if i != j {
                    meat[(j, i)] += t[k][l];
                }
            }
        }
    }
    let tau = sigma / (1.745_6 * std::f64::consts::SQRT_2);
    let cov = minv * meat * minv * (tau * tau);
    let se = [cov[(0, 0)], cov[(1, 1)], cov[(2, 2)]].map(|v| v.max(0.0).sqrt());
    se.iter().all(|v| v.is_finite()).then_some(se)
}

/// The largest variance inflation the joint fit accepts ([`variance_inflation`]): 10, the
/// usual rule of thumb for harmful collinearity in regression diagnostics (Belsley, Kuh and
/// Welsch, "Regression Diagnostics", Wiley 1980; Marquardt, Technometrics 12(3), 1970): the
/// derivative unknowns then widen the shape operator's standard errors by at most
/// `sqrt(10) = 3.2x`. Where the midpoints are nearly collinear with the distance vectors (the
/// slivers of a polar fan, one-sided supports of few points) the inflation is much larger and
/// the robust fit falls back to the plain model (measured: the clean polar monkey saddle of
/// 5,000 faces, `|dH|` up to 6.3 beside the pole without the fallback, 0.13 with it).
pub const JOINT_MAX_INFLATION: f64 = 10.0;

/// The largest change of the shape operator the refit may make ([`FitModel::JointRefit`],
/// [`refit_within_trust`]), relative to the plain fit's: 0.5.
///
/// Why: the plain fit estimates `S + C(m_bar, .)` (the module docs), and the refit removes
/// that term, so its change is `|C(m_bar, .)|`, about `|S| |m_bar| / L` for a curvature that
/// changes by its own size over a length `L`. The expansion `S + C x` the refit rests on holds
/// while `L` is long against the support; a change of more than half the curvature itself means
/// it does not, and the common cause is not a smooth surface at all but a crease in the
/// support, whose normals the derivative unknowns absorb as a steep ramp of curvature. Where the
/// faces beside the crease are themselves curved, `|S|` is large and a smear of a tenth of it
/// passes (the capped cylinder of thesis Fig. 5.6; docs/accuracy.md, "The refit's trust
/// region").
///
/// Measured (the fixed refit's change `|y_S - x_S| / |x_S|` per vertex, Frobenius norms;
/// examples/adaptive_compare.rs of commit cc2b691): above 0.5 at 0-2.8% of the vertices of the regular sphere,
/// torus, monkey saddle and elliptic cone (2,000 faces, 0% and 2% noise) and 0.1-1.4% of the
/// clean mixed, non-uniform and aspect-3 tori and monkey saddles (5,000 faces, every radius of
/// the adaptive sequence); on the chamfered box at 2% noise at 95% of ring 1 (97% of those
/// whose refit `|k|` exceeded 0.2 median edges) and 72% of ring 2.
pub const REFIT_MAX_CHANGE: f64 = 0.5;

/// Whether the refit's shape operator `(a', b', d')` stays within [`REFIT_MAX_CHANGE`] of the
/// plain fit's `(a, b, d)`: `|S' - S| <= REFIT_MAX_CHANGE |S|`, with the rotation-invariant
/// Frobenius norm `|S|^2 = a^2 + 2 b^2 + d^2`. False for a non-finite change; a plain fit of
/// `S = 0` admits no change.
pub fn refit_within_trust(plain: [f64; 3], refit: [f64; 3]) -> bool {
    let norm = |a: f64, b: f64, d: f64| (a * a + 2.0 * b * b + d * d).sqrt();
    let change = norm(
        refit[0] - plain[0],
        refit[1] - plain[1],
        refit[2] - plain[2],
    );
    change <= REFIT_MAX_CHANGE * norm(plain[0], plain[1], plain[2])
}

/// The variance inflation of the shape operator's entries `(a, b, d)` in the joint model with
/// the weighted normal matrix `m` ([`joint_normal_matrix`]): the largest over the three of
/// `[M^-1]_kk / [M_S^-1]_kk`, `M_S` the `(a, b, d)` block of `M`, i.e. how much fitting the
/// derivative too widens each entry's variance (1 when the derivative columns are orthogonal
/// to the shape operator's). `None` when a matrix is singular.
pub fn variance_inflation(m: &JointMatrix) -> Option<f64> {
    largest_ratio(&m.try_inverse()?, &shape_part(m))
}

/// The `(a, b, d)` block of a joint matrix.
fn shape_part(m: &JointMatrix) -> SMatrix<f64, 3, 3> {
    SMatrix::<f64, 3, 3>::from_fn(|i, j| m[(i, j)])
}

/// The largest of `[M^-1]_kk / [B^-1]_kk` over `k` in `(a, b, d)`, given `minv = M^-1` and a
/// shape-operator block `B` (of `M` itself or of a fit on more samples), so that each ratio is
/// at least 1: by the Schur complement, fitting more unknowns (or fewer samples) never narrows
/// a variance. A ratio below 1 means that an inverse is not accurate (a matrix singular to
/// working precision that the solver's pivot test let through): `None`, as for a singular
/// `B`.
fn largest_ratio(minv: &JointMatrix, block: &SMatrix<f64, 3, 3>) -> Option<f64> {
    let binv = block.try_inverse()?;
    let ratios: [f64; 3] = std::array::from_fn(|k| minv[(k, k)] / binv[(k, k)]);
    if !ratios
        .iter()
        .all(|r| r.is_finite() && *r >= 1.0 - INFLATION_ROUNDING)
    {
        return None;
    }
    Some(ratios.into_iter().fold(0.0f64, f64::max))
}

/// The `(a, b, d)` block of the joint model's weighted normal matrix with weights `weights`:
/// the shape-operator columns carry `(e_u, e_v)` in the `u` row and in the `v` row (the
/// batch's docs), so the block is fixed by three sums, `s_uu = sum w e_u^2`,
/// `s_uv = sum w e_u e_v`, `s_vv = sum w e_v^2`:
/// `[[s_uu, s_uv, 0], [s_uv, s_uu + s_vv, s_uv], [0, s_uv, s_vv]]`. Weights that are not
/// positive add nothing. `None` when the lengths differ.
pub fn shape_block(model: &JointBatch, weights: &[f64]) -> Option<SMatrix<f64, 3, 3>> {
    if weights.len() != model.len() {
        return None;
    }
    let (mut uu, mut uv, mut vv) = (0.0, 0.0, 0.0);
    for ((&w, &eu), &ev) in weights.iter().zip(&model.cols[0]).zip(&model.cols[1]) {
        if w > 0.0 {
            uu += w * eu * eu;
            uv += w * eu * ev;
            vv += w * ev * ev;
        }
    }
    Some(SMatrix::<f64, 3, 3>::new(
        uu,
        uv,
        0.0,
        uv,
        uu + vv,
        uv,
        0.0,
        uv,
        vv,
    ))
}

/// The variance inflation of a refit's `(a, b, d)` against the S-only fit on more samples:
/// the largest over the three of `[M^-1]_kk / [F_S^-1]_kk`, `M` the refit's joint normal
/// matrix and `F_S` the shape-operator block of the normal matrix with the weights of every
/// sample the plain fit kept ([`shape_block`]). It is at least [`variance_inflation`]`(m)`
/// when `M`'s samples are a subset of `F_S`'s. `None` when a matrix is singular or the
/// inverse is not accurate (a ratio below 1).
pub fn refit_inflation(m: &JointMatrix, fs: &SMatrix<f64, 3, 3>) -> Option<f64> {
    let minv = m.try_inverse()?;
    largest_ratio(&minv, &shape_part(m))?;
    largest_ratio(&minv, fs)
}

/// How far below 1 a computed variance inflation may fall by rounding alone (in a
/// well-conditioned 7x7 inverse, rounding moves the ratios by about 1e-13; a singular matrix
/// gives arbitrary values).
const INFLATION_ROUNDING: f64 = 1e-6;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robust::IrlsWorkspace;
    use nalgebra::{SVector, Vector2};

    /// The batch of `samples` with their midpoints over `offsets` at `scale`, in the frame of
    /// the `z` normal (tangents `x` and `y`, in which the samples are written).
    fn batch_of(samples: &[NormalVariationSample], offsets: &[Vec3], scale: f64) -> JointBatch {
        let mut mid = Vec::new();
        midpoints_into(
            samples,
            offsets,
            &Frame::from_normal(Vec3::z()),
            scale,
            &mut mid,
        );
        let mut model = JointBatch::new();
        model.load(samples, &mid).unwrap();
        model
    }

    /// Samples of the exact quadratic normal field `n_t(x) = S x + C(x, x) / 2` over points
    /// on one side of the centre (an asymmetric support), with all pairs.
    fn field_samples(s: [f64; 3], c: [f64; 4]) -> (Vec<NormalVariationSample>, Vec<Vec3>) {
        let pts: Vec<[f64; 2]> = (0..12)
            .map(|k| {
                let t = k as f64 * 0.7;
                [0.3 + 0.5 * t.cos().abs(), 0.8 * t.sin()]
            })
            .chain(std::iter::once([0.0, 0.0]))
            .collect();
        let [a, b, d] = s;
        let nt = |x: [f64; 2]| {
            let (u, v) = (x[0], x[1]);
            // C(x, x) components: u-row C_uuu u^2 + 2 C_uuv u v + C_uvv v^2, v-row shifted
            let cu = c[0] * u * u + 2.0 * c[1] * u * v + c[2] * v * v;
            let cv = c[1] * u * u + 2.0 * c[2] * u * v + c[3] * v * v;
            Vector2::new(a * u + b * v + 0.5 * cu, b * u + d * v + 0.5 * cv)
        };
        let offsets: Vec<Vec3> = pts.iter().map(|p| Vec3::new(p[0], p[1], 0.0)).collect();
        let mut out = Vec::new();
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                let e = offsets[j] - offsets[i];
                out.push(NormalVariationSample {
                    a: e,
                    b: nt(pts[j]) - nt(pts[i]),
                    points: [i as u32, j as u32],
                    leverage_candidate: false,
                    weight: 1.0 / (1.0 + e.norm_squared()),
                });
            }
        }
        (out, offsets)
    }

    #[test]
    fn recovers_shape_and_derivative_of_an_exact_quadratic_field() {
        let (s, c) = ([0.7, -0.2, 1.3], [0.9, -0.4, 0.25, 1.1]);
        let (samples, offsets) = field_samples(s, c);
        let model = batch_of(&samples, &offsets, 1.0);
        let mut y = [0.0; JOINT_UNKNOWNS];
        IrlsWorkspace::new().least_squares(&model, &mut y).unwrap();
        let want = [s[0], s[1], s[2], c[0], c[1], c[2], c[3]];
        for (got, w) in y.iter().zip(want) {
            assert!((got - w).abs() < 1e-10, "{y:?} against {want:?}");
        }
        // every residual vanishes at the truth
        for i in 0..samples.len() {
            assert!(model.residual(i, &want) < 1e-12);
        }
    }

    #[test]
    fn the_plain_model_is_biased_on_the_same_support() {
        // the same field: the plain fit of thesis eq. 4.5 misses S by about |C| |m_bar|
        let (s, c) = ([0.7, -0.2, 1.3], [0.9, -0.4, 0.25, 1.1]);
        let (samples, _) = field_samples(s, c);
        let mut m = SMatrix::<f64, 5, 5>::zeros();
        let mut rhs = SVector::<f64, 5>::zeros();
        for smp in &samples {
            let (rows, y) = crate::robust::LinearSample::<5, 2>::rows(smp);
            for k in 0..2 {
                let row = SVector::<f64, 5>::from_column_slice(&rows[k]);
                m += smp.weight * row * row.transpose();
                rhs += smp.weight * y[k] * row;
            }
        }
        // the points are planar (e_n = 0): the normal-component unknowns are undetermined, so
        // solve the tangential 3x3 block (a, b, d)
        let idx = [0usize, 1, 3];
        let m3 = SMatrix::<f64, 3, 3>::from_fn(|i, j| m[(idx[i], idx[j])]);
        let r3 = SVector::<f64, 3>::from_fn(|i, _| rhs[idx[i]]);
        let x = m3.cholesky().unwrap().solve(&r3);
        let err = (x[0] - s[0]).abs().max((x[2] - s[2]).abs());
        assert!(
            err > 0.1,
            "plain fit error {err}: the support should bias it"
        );
    }

    #[test]
    fn standard_errors_are_linear_in_sigma() {
        let (samples, offsets) = field_samples([0.5, 0.0, 0.5], [0.0; 4]);
        let mut model = batch_of(&samples, &offsets, 1.0);
        let w: Vec<f64> = samples.iter().map(|s| s.weight).collect();
        let mut scratch = JointScratch::default();
        let m = joint_normal_matrix(&model, &w, &mut scratch).unwrap();
        let n = offsets.len();
        let a = joint_standard_errors(&model, &w, &m, n, 1.0, &mut scratch).unwrap();
        let b = joint_standard_errors(&model, &w, &m, n, 2.0, &mut scratch).unwrap();
        for k in 0..3 {
            assert!(a[k] > 0.0);
            assert!((b[k] - 2.0 * a[k]).abs() < 1e-12 * a[k].max(1.0));
        }
        // the lengths must match
        assert!(joint_standard_errors(&model, &w[1..], &m, n, 1.0, &mut scratch).is_none());
        assert!(joint_normal_matrix(&model, &w[1..], &mut scratch).is_none());
        let mid = vec![[0.0; 2]; samples.len() - 1];
        assert!(model.load(&samples, &mid).is_err());
    }

    #[test]
    fn batched_passes_match_the_per_sample_ones() {
        let (samples, offsets) = field_samples([0.7, -0.2, 1.3], [0.9, -0.4, 0.25, 1.1]);
        let model = batch_of(&samples, &offsets, 0.5);
        let x = [0.3, -0.1, 0.8, 0.2, -0.5, 0.4, 0.1];
        let mut sq = vec![0.0; model.len()];
        assert!(model.squared_residuals_into(&x, &mut sq));
        for (i, v) in sq.iter().enumerate() {
            let r = model.residual(i, &x);
            assert!((v.sqrt() - r).abs() <= 1e-15 * (1.0 + r));
        }
        // weights with a zero and a NaN, which both passes skip
        let w: Vec<f64> = (0..model.len())
            .map(|i| match i % 7 {
                0 => 0.0,
                3 => f64::NAN,
                k => k as f64 * 0.3,
            })
            .collect();
        let (mut a, mut b) = (
            NormalEquations::new(JOINT_UNKNOWNS),
            NormalEquations::new(JOINT_UNKNOWNS),
        );
        model.accumulate_weighted(&w, &mut a);
        for (i, &wi) in w.iter().enumerate() {
            if wi > 0.0 {
                model.accumulate(i, wi, &mut b);
            }
        }
        for i in 0..JOINT_UNKNOWNS {
            for j in i..JOINT_UNKNOWNS {
                let (p, q) = (a.matrix(i, j), b.matrix(i, j));
                assert!(
                    (p - q).abs() <= 1e-12 * (1.0 + q.abs()),
                    "({i}, {j}): {p} {q}"
                );
            }
            assert!((a.rhs()[i] - b.rhs()[i]).abs() <= 1e-12 * (1.0 + b.rhs()[i].abs()));
        }
    }

    /// The detected path (AVX2/FMA where the CPU has them) performs the scalar path's
    /// operations lane by lane, so its 25 sums and its squared residuals equal the scalar
    /// ones bit for bit, for every sample count (the vector body takes multiples of 4, the
    /// tail the rest) and with weights that are zero, negative or NaN (all skipped by both).
    #[test]
    fn vector_passes_equal_the_scalar_path() {
        let (samples, offsets) = field_samples([0.7, -0.2, 1.3], [0.9, -0.4, 0.25, 1.1]);
        let x = [0.3, -1.2, 0.8, 2.5, -0.6, 0.1, 1.7];
        for n in (0..12).chain([samples.len()]) {
            let model = batch_of(&samples[..n], &offsets, 0.5);
            let w: Vec<f64> = (0..n)
                .map(|i| match i % 5 {
                    0 => 0.0,
                    2 => f64::NAN,
                    4 => -1.0,
                    k => 0.7 + k as f64 * 0.3,
                })
                .collect();
            let scalar = joint_sums(Simd::scalar(), &model, &w);
            assert!(scalar.iter().all(|v| v.is_finite()));
            let vector = joint_sums(Simd::detect(), &model, &w);
            for (k, (v, s)) in vector.iter().zip(&scalar).enumerate() {
                assert_eq!(v.to_bits(), s.to_bits(), "n {n}, sum {k}: {v} {s}");
            }
            let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
            let run = |simd: Simd, out: &mut [f64]| {
                simd.run(JointSquaredResiduals {
                    m: &model,
                    x: &x,
                    out,
                })
            };
            assert!(run(Simd::scalar(), &mut a));
            assert!(run(Simd::detect(), &mut b));
            for (i, (p, q)) in a.iter().zip(&b).enumerate() {
                assert_eq!(p.to_bits(), q.to_bits(), "n {n}, residual {i}: {p} {q}");
                assert_eq!(p.sqrt(), model.residual(i, &x));
            }
        }
    }

    /// The refit leaves out a point whose normal the plain fit misses by more than 2 sigma of
    /// the points' residuals (MAD scale), with every pair it is in, and keeps the plain
    /// weights of all other samples: 12 points on a plane whose normals deviate from the plain
    /// fit's prediction by 0.01-0.02 (so the cut is at least 2 x 1.4826 x 0.01 = 0.03) and one
    /// point whose normal is turned by 30 degrees (residual 0.5).
    #[test]
    fn refit_weights_leave_out_unexplained_points() {
        let frame = Frame::from_normal(Vec3::z());
        let (u, v) = (frame.u, frame.v);
        let x = [0.4, 0.1, 0.0, -0.2, 0.0];
        // the centre, then 13 points; normals unnormalised (the residual reads only their
        // tangential components): the plain prediction plus a deviation along u
        let mut offsets = vec![Vec3::zeros()];
        let mut normals = vec![Vec3::z()];
        for k in 1..=13 {
            let t = k as f64 * 0.5;
            let o = u * t.cos() + v * (0.7 * t.sin());
            let (ou, ov) = (o.dot(&u), o.dot(&v));
            let dev = if k == 8 { 0.5 } else { 0.01 + 0.001 * k as f64 };
            normals
                .push(u * (x[0] * ou + x[1] * ov + dev) + v * (x[1] * ou + x[3] * ov) + Vec3::z());
            offsets.push(o);
        }
        let samples: Vec<NormalVariationSample> = (0..offsets.len() as u32)
            .flat_map(|i| (i + 1..offsets.len() as u32).map(move |j| (i, j)))
            .map(|(i, j)| NormalVariationSample {
                a: Vec3::zeros(),
                b: Vector2::zeros(),
                points: [i, j],
                leverage_candidate: false,
                weight: 1.0,
            })
            .collect();
        let w: Vec<f64> = (0..samples.len()).map(|i| 1.0 + i as f64).collect();
        let mut refit = RefitWeights::default();
        let out = refit
            .compute(&samples, &offsets, &normals, &frame, &x, &w)
            .to_vec();
        assert_eq!(out.len(), samples.len());
        for (i, smp) in samples.iter().enumerate() {
            if smp.points.contains(&8) {
                assert_eq!(out[i], 0.0, "pair {:?}", smp.points);
            } else {
                assert_eq!(out[i], w[i], "pair {:?}", smp.points);
            }
        }
        assert_eq!(refit.weights(), &out[..]);
    }

    /// `refit_inflation` against the same samples is the plain variance inflation; against a
    /// superset it is larger (fewer samples widen the variances); with a singular refit
    /// matrix (one pair left) it is `None`, not an arbitrary number.
    #[test]
    fn refit_inflation_counts_the_samples_left_out() {
        let (samples, offsets) = field_samples([0.7, -0.2, 1.3], [0.9, -0.4, 0.25, 1.1]);
        let model = batch_of(&samples, &offsets, 0.5);
        let mut scratch = JointScratch::default();
        let all = vec![1.0; model.len()];
        let full = joint_normal_matrix(&model, &all, &mut scratch).unwrap();
        let fs = shape_block(&model, &all).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let (a, b) = (fs[(i, j)], full[(i, j)]);
                assert!(
                    (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                    "({i}, {j}): {a} {b}"
                );
            }
        }
        let same = refit_inflation(&full, &fs).unwrap();
        let plain = variance_inflation(&full).unwrap();
        assert!((same - plain).abs() <= 1e-9 * plain, "{same} {plain}");
        let half: Vec<f64> = (0..model.len()).map(|i| (i % 2) as f64).collect();
        let m = joint_normal_matrix(&model, &half, &mut scratch).unwrap();
        let f = refit_inflation(&m, &fs).unwrap();
        assert!(f > variance_inflation(&m).unwrap(), "{f}");
        let one: Vec<f64> = (0..model.len()).map(|i| f64::from(i == 3)).collect();
        let m = joint_normal_matrix(&model, &one, &mut scratch).unwrap();
        assert_eq!(refit_inflation(&m, &fs), None);
    }

    #[test]
    fn names_round_trip() {
        for m in FitModel::ALL {
            assert_eq!(FitModel::from_name(m.name()).unwrap(), m);
        }
        let e = FitModel::from_name("cubic").unwrap_err().to_string();
        assert!(e.contains("cubic"), "{e}");
    }
}
