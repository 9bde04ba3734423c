//! Normals of point clouds from a robustly fitted osculating jet, at a scale chosen per point
//! by the intersection of confidence intervals; points far off their fitted surface are
//! flagged as outliers.
//!
//! The method is described in the [`cloud`](crate::cloud#jet-normals) module documentation.

use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

use super::kdtree::{self_first, KdTree};
use super::pca::pca_normal;
use crate::error::{Error, Result};
use crate::geometry::Frame;
use crate::geometry::{Point3, Vec3};
use crate::robust::{GemanMcClure, Irls, IrlsWorkspace, LinearSample, Mad, SampleSlice};

/// The default ladder of neighbourhood sizes (the point itself included) the jet is fitted
/// on: 20, 35, 60, 100, a geometric sequence of ratio about 1.7 (the radius grows by about 1.3
/// per step on a surface).
///
/// Why these: the smallest leaves 14 degrees of freedom over the 6 unknowns of the degree-2
/// jet, so its robust scale and standard errors are usable; starting at 12 (6 left) the
/// robust fit can lock onto half the points and tilt (measured on the scan-like unit sphere of
/// 5,000 points at noise 0.25 h_dense, examples/jet_debug.rs, with the frame then taken from
/// the smallest size: p99 angle error 3.7 degrees from 12, 3.1 from 20). The largest bounds the cost (linear in the sizes) and reaches a radius of
/// about `5.6 h`.
pub const DEFAULT_JET_LADDER: [usize; 4] = [20, 35, 60, 100];

/// The default ICI threshold `Γ`: 4.0, the value the adaptive support of the mesh estimator
/// measured best ([`crate::curvature::Adaptive::DEFAULT_GAMMA`]).
///
/// Katkovnik (1999) takes `Γ` as a normal quantile (about 2) when the standard errors are
/// exact. Ours are a least-squares model on the inliers at a robust scale from 20 to 100
/// points, which underestimates the spread of a jet's gradient on a random, lopsided sampling;
/// with `Γ = 2` too many points stop at a small size on a noise that is too small to call for
/// it (same measurement as [`DEFAULT_JET_LADDER`]: p99 angle error at noise 0.25 h_dense 10.3
/// degrees at `Γ = 2`, 3.1 at `Γ = 4`; clean, 0.039 and 0.065 degrees).
pub const DEFAULT_JET_GAMMA: f64 = 4.0;

/// The default outlier threshold: a point whose distance to its own fitted jet exceeds
/// `5.0` times the fit's robust residual scale is an outlier.
///
/// Why 5: for Gaussian noise the two-sided tail beyond 5 standard deviations holds
/// `5.7e-7` of the points (under one false alarm per million-point scan); a point of a
/// uniform scatter in a bounding box is that close to the surface only with probability
/// `~ 10 sigma area / volume`, small for every scan whose noise is small against its extent.
pub const DEFAULT_OUTLIER_THRESHOLD: f64 = 5.0;

/// Degree of the osculating jet.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum JetDegree {
    /// `z = a0 + a1 x + a2 y + a3 x^2 + a4 x y + a5 y^2`: 6 unknowns.
    #[default]
    Two,
    /// Degree 2 plus the four cubic monomials: 10 unknowns.
    Three,
}

impl JetDegree {
    /// The number of unknowns.
    pub fn unknowns(self) -> usize {
        match self {
            JetDegree::Two => 6,
            JetDegree::Three => 10,
        }
    }
}

/// Options of the jet normals ([`jet_normals`]).
#[derive(Clone, Debug, PartialEq)]
pub struct JetOptions {
    /// Neighbourhood sizes to fit, increasing, the smallest above the number of unknowns.
    /// Default [`DEFAULT_JET_LADDER`].
    pub ladder: Vec<usize>,
    /// The ICI threshold `Γ` (finite, positive). Default [`DEFAULT_JET_GAMMA`].
    pub gamma: f64,
    /// Degree of the jet. Default [`JetDegree::Two`].
    pub degree: JetDegree,
    /// Outlier threshold in units of the fit's residual scale (finite, positive; infinity
    /// turns the test off). Default [`DEFAULT_OUTLIER_THRESHOLD`].
    pub outlier_threshold: f64,
}

impl Default for JetOptions {
    fn default() -> Self {
        Self {
            ladder: DEFAULT_JET_LADDER.to_vec(),
            gamma: DEFAULT_JET_GAMMA,
            degree: JetDegree::Two,
            outlier_threshold: DEFAULT_OUTLIER_THRESHOLD,
        }
    }
}

impl JetOptions {
    /// The defaults.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the ladder of neighbourhood sizes.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if it is empty, not strictly increasing, or its smallest
    /// size is not above the degree's number of unknowns plus 2.
    pub fn with_ladder(mut self, ladder: Vec<usize>) -> Result<Self> {
        self.ladder = ladder;
        self.validate()?;
        Ok(self)
    }

    /// Sets `Γ`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless finite and positive.
    pub fn with_gamma(mut self, gamma: f64) -> Result<Self> {
        self.gamma = gamma;
        self.validate()?;
        Ok(self)
    }

    /// Sets the degree.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if the ladder's smallest size is too small for it.
    pub fn with_degree(mut self, degree: JetDegree) -> Result<Self> {
        self.degree = degree;
        self.validate()?;
        Ok(self)
    }

    /// Sets the outlier threshold.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless positive (infinity allowed: no outliers).
    pub fn with_outlier_threshold(mut self, threshold: f64) -> Result<Self> {
        self.outlier_threshold = threshold;
        self.validate()?;
        Ok(self)
    }

    /// The largest neighbourhood size of the ladder.
    pub fn max_k(&self) -> usize {
        self.ladder.last().copied().unwrap_or(0)
    }

    /// Checks every field (see the setters).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: String| Err(Error::InvalidParameter { name, reason });
        let need = self.degree.unknowns() + 2;
        match self.ladder.first() {
            None => return bad("jet ladder", "is empty".into()),
            Some(&k) if k < need => {
                return bad(
                    "jet ladder",
                    format!(
                        "smallest size {k}, a degree-{} jet needs at least {need}",
                        {
                            if self.degree == JetDegree::Two {
                                2
                            } else {
                                3
                            }
                        }
                    ),
                )
            }
            _ => {}
        }
        if self.ladder.windows(2).any(|w| w[1] <= w[0]) {
            return bad(
                "jet ladder",
                format!("must increase strictly, got {:?}", self.ladder),
            );
        }
        if !(self.gamma.is_finite() && self.gamma > 0.0) {
            return bad(
                "jet gamma",
                format!("must be finite and positive, got {}", self.gamma),
            );
        }
        if self.outlier_threshold.is_nan() || self.outlier_threshold <= 0.0 {
            return bad(
                "outlier threshold",
                format!("must be positive, got {}", self.outlier_threshold),
            );
        }
        Ok(())
    }
}

/// The jet at one point: its unit normal (unoriented; zero when no fit could be had), the
/// neighbourhood size the ICI rule chose, and whether the point is an outlier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JetNormal {
    /// Unit normal, zero when no fit was possible (and for outliers).
    pub normal: Vec3,
    /// The chosen neighbourhood size (0 without a fit).
    pub k: usize,
    /// The point lies farther from its fitted surface than the outlier threshold allows.
    pub outlier: bool,
}

/// One point of a jet fit in the local frame, coordinates divided by the frame's length unit.
#[derive(Clone, Copy, Debug)]
struct JetPoint {
    x: f64,
    y: f64,
    z: f64,
}

impl<const P: usize> LinearSample<P, 1> for JetPoint {
    #[inline]
    fn rows(&self) -> ([[f64; P]; 1], [f64; 1]) {
        let (x, y) = (self.x, self.y);
        let mut a = [0.0; P];
        let m = [
            1.0,
            x,
            y,
            x * x,
            x * y,
            y * y,
            x * x * x,
            x * x * y,
            x * y * y,
            y * y * y,
        ];
        a.copy_from_slice(&m[..P]);
        ([a], [self.z])
    }
}

/// Per-thread scratch of [`jet_normals`].
#[derive(Default)]
struct Scratch {
    ws: IrlsWorkspace,
    samples: Vec<JetPoint>,
    hits: Vec<(u32, f64)>,
    row: Vec<u32>,
}

/// Jet normals (unoriented) and outlier flags of the points of `tree` (`points[i]` is its
/// point `i`). Each point queries its own `options.max_k()` nearest points (no table of that
/// size is held, so memory stays at one row per thread). Parallel, gathering: each point's
/// result depends only on its own neighbours, so the output is the same for any thread count.
///
/// # Errors
/// [`Error::InvalidParameter`] for invalid options, a point count that differs from the
/// tree's, or a cloud smaller than the ladder's smallest size (larger sizes than the cloud
/// has points are left out).
pub fn jet_normals(
    points: &[Point3],
    tree: &KdTree,
    options: &JetOptions,
) -> Result<Vec<JetNormal>> {
    options.validate()?;
    if tree.len() != points.len() {
        return Err(Error::InvalidParameter {
            name: "points",
            reason: format!("{} points, the tree has {}", points.len(), tree.len()),
        });
    }
    // Sizes above the cloud's size are dropped (a small cloud fits what it has).
    let ladder: Vec<usize> = options
        .ladder
        .iter()
        .copied()
        .filter(|&k| k <= points.len())
        .collect();
    if ladder.is_empty() {
        return Err(Error::InvalidParameter {
            name: "jet ladder",
            reason: format!(
                "its smallest neighbourhood has {} points, the cloud {}",
                options.ladder[0],
                points.len()
            ),
        });
    }
    let options = &JetOptions {
        ladder,
        ..options.clone()
    };
    let kmax = options.max_k();
    let out = (0..points.len())
        .into_par_iter()
        .map_init(Scratch::default, |s, i| {
            tree.k_nearest_into(&points[i], kmax, &mut s.hits);
            self_first(i as u32, &mut s.hits, kmax);
            s.row.clear();
            s.row.extend(s.hits.iter().map(|h| h.0));
            let row = std::mem::take(&mut s.row);
            let r = match options.degree {
                JetDegree::Two => point_jet::<6>(points, &row, options, s),
                JetDegree::Three => point_jet::<10>(points, &row, options, s),
            };
            s.row = row;
            r
        })
        .collect();
    Ok(out)
}

/// The jet of one point (see the module docs of [`crate::cloud`]).
fn point_jet<const P: usize>(
    points: &[Point3],
    row: &[u32],
    options: &JetOptions,
    s: &mut Scratch,
) -> JetNormal {
    let none = JetNormal {
        normal: Vec3::zeros(),
        k: 0,
        outlier: false,
    };
    let centre = points[row[0] as usize];
    // The frame: PCA of the FRAME_POINTS nearest other points (the point itself left out, so
    // that a stray point takes the frame of the surface near it), or of the ladder's sizes
    // where that is degenerate.
    let Some(n0) = std::iter::once(FRAME_POINTS + 1)
        .chain(options.ladder.iter().copied())
        .filter(|&k| k <= row.len())
        .find_map(|k| pca_normal(points, &row[1..k]))
    else {
        return none;
    };
    let frame = Frame::from_normal(n0);
    // Length unit: the distance to the farthest point of the smallest neighbourhood, so the
    // normal equations are well scaled whatever the cloud's units.
    let k0 = options.ladder[0];
    let unit = (points[row[k0 - 1] as usize] - centre).norm();
    if !(unit > 0.0 && unit.is_finite()) {
        return none;
    }
    s.samples.clear();
    s.samples.extend(row[..options.max_k()].iter().map(|&j| {
        let l = frame.local(&(points[j as usize] - centre)) / unit;
        JetPoint {
            x: l.x,
            y: l.y,
            z: l.z,
        }
    }));
    let samples = &s.samples;
    let irls = jet_irls();
    // The start: the least-squares jet of the smallest size.
    let mut x = [0.0; P];
    let mut started = false;
    // The running intersection of the confidence intervals of (a1, a2).
    let (mut lo, mut hi) = ([f64::NEG_INFINITY; 2], [f64::INFINITY; 2]);
    let mut chosen: Option<([f64; P], f64, usize)> = None;

    for &k in &options.ladder {
        let model = SampleSlice::<JetPoint, P, 1>::new(&samples[..k]);
        if !started {
            if s.ws.least_squares(&model, &mut x).is_err() {
                continue;
            }
            started = true;
        }
        let mut xk = x;
        let Ok(report) = irls.solve(&model, &mut xk, &mut s.ws) else {
            break;
        };
        if !xk.iter().all(|v| v.is_finite()) {
            break;
        }
        let sigma = report.sigma;
        let Some(se) = gradient_standard_errors::<P>(&samples[..k], &xk, sigma) else {
            break;
        };
        let mut empty = false;
        for c in 0..2 {
            let t = xk[1 + c];
            lo[c] = lo[c].max(t - options.gamma * se[c]);
            hi[c] = hi[c].min(t + options.gamma * se[c]);
            empty |= lo[c] > hi[c];
        }
        if empty && chosen.is_some() {
            break;
        }
        chosen = Some((xk, sigma, k));
        x = xk;
        if empty {
            break;
        }
    }
    let Some((xk, sigma, k)) = chosen else {
        return none;
    };
    // The normal of the graph z = f(x, y) at the origin: (-f_x, -f_y, 1) normalised (the
    // gradient is unit-free, so the length unit drops out).
    let local = Vec3::new(-xk[1], -xk[2], 1.0);
    let normal = frame.u * local.x + frame.v * local.y + frame.n * local.z;
    let len = normal.norm();
    if !(len > 0.0 && len.is_finite()) {
        return none;
    }
    let outlier = is_outlier::<P>(xk[0], sigma, k, options);
    JetNormal {
        normal: if outlier { Vec3::zeros() } else { normal / len },
        k,
        outlier,
    }
}

/// The outlier test of a point whose own residual in a fit of `k` points is `|a0|` (in the
/// frame's length unit) at robust scale `sigma`: `|a0| > max(threshold sigma sqrt(k / (k -
/// p)), OUTLIER_FLOOR)`. The factor `sqrt(k / (k - p))` undoes the shrinking of residuals by
/// the `p` fitted unknowns (a least-squares residual has variance `sigma^2 (1 - h_ii)`, on
/// average `sigma^2 (k - p) / k`).
fn is_outlier<const P: usize>(a0: f64, sigma: f64, k: usize, options: &JetOptions) -> bool {
    let dof = (k as f64 / (k - P).max(1) as f64).sqrt();
    a0.abs() > (options.outlier_threshold * sigma * dof).max(OUTLIER_FLOOR)
}

/// The smallest distance from its fitted jet at which a point can be an outlier, in the
/// frame's length unit (the distance to the farthest of the 20 nearest points, about `2.5 h`
/// for spacing `h`): 0.1, a quarter of a spacing. On a clean surface the jet's misfit is
/// structured, not noise: the centre's residual absorbs the mean of the unmodelled terms and
/// can exceed a tiny MAD many times over; a point that close to its neighbours' surface cannot
/// be told from a surface point, and harms no fit.
pub const OUTLIER_FLOOR: f64 = 0.1;

/// Points of the frame's PCA: 8 nearest, the point itself left out. Within the radius of 8
/// points (about `1.6 h` on a surface of spacing `h`) a second sheet `2 h` away has no point,
/// and 8 points are enough for a well-conditioned covariance.
pub const FRAME_POINTS: usize = 8;

/// The jet's IRLS: Geman-McClure with the MAD scale floored at its value at the start
/// (thesis §5.2: it keeps the weights from collapsing onto a subset), no leverage cut, at most [`JET_MAX_ITER`] solves to a relative step of
/// [`JET_TOL`].
fn jet_irls() -> Irls<GemanMcClure, Mad> {
    Irls {
        max_iter: JET_MAX_ITER,
        tol: JET_TOL,
        leverage: None,
        ..Irls::new(GemanMcClure::DEFAULT, Mad::DEFAULT)
    }
}

/// The IRLS cap of a jet fit: 15 solves. Each size after the first starts from the previous
/// size's solution, so the iteration starts close to its fixed point; a normal needs the gradient to about
/// `1e-4` rad, far looser than the curvature fit's `1e-10`.
pub const JET_MAX_ITER: usize = 15;

/// The relative step at which a jet fit's IRLS stops: `1e-6` (see [`JET_MAX_ITER`]).
pub const JET_TOL: f64 = 1e-6;

/// Standard errors of the gradient coefficients `(a1, a2)` of a jet fit: with `A` the design
/// matrix over the fit's inliers (points whose residual is within `3 sigma`), the least-squares
/// covariance `sigma^2 (A^T A)^{-1}`; `None` if that matrix is singular. For a Gaussian noise
/// of deviation `sigma` along the normal this is the covariance of the least-squares fit on
/// the inliers (the Geman-McClure weights are near 1 on them).
fn gradient_standard_errors<const P: usize>(
    samples: &[JetPoint],
    x: &[f64; P],
    sigma: f64,
) -> Option<[f64; 2]> {
    let mut m = SMatrix::<f64, P, P>::zeros();
    let xv = SVector::<f64, P>::from_column_slice(x);
    for sample in samples {
        let ([a], [b]): ([[f64; P]; 1], [f64; 1]) = sample.rows();
        let a = SVector::<f64, P>::from_column_slice(&a);
        let r = a.dot(&xv) - b;
        if r.abs() <= 3.0 * sigma || sigma == 0.0 {
            m += a * a.transpose();
        }
    }
    let inv = m.try_inverse()?;
    // The residual scale of a fit of p unknowns to k points underestimates the noise by
    // sqrt((k - p) / k) on average: undo it.
    let k = samples.len();
    let sigma = sigma * (k as f64 / (k - P).max(1) as f64).sqrt();
    let se = [
        sigma * inv[(1, 1)].max(0.0).sqrt(),
        sigma * inv[(2, 2)].max(0.0).sqrt(),
    ];
    se.iter().all(|v| v.is_finite()).then_some(se)
}
