//! The robust osculating jet of a point among its nearest neighbours, at a scale chosen by the
//! intersection of confidence intervals: its normal, and whether the point lies far off it.
//! The neighbours come as a row of indices by increasing distance, from a kd-tree for point
//! clouds ([`crate::cloud::jet_normals`]) or from a mesh's rings
//! ([`crate::geometry::robust_normals`]).
//!
//! The method is described in the [`cloud`](crate::cloud#jet-normals) module documentation.

use super::pca::pca_normal;
use crate::error::{Error, Result};
use crate::geometry::Frame;
use crate::geometry::{Point3, Vec3};
use crate::robust::scale::median_in_place;
use crate::robust::{FixedScale, GemanMcClure, Irls, IrlsWorkspace, LinearSample, SampleSlice};
use nalgebra::{SMatrix, SVector};

/// The default ladder of neighbourhood sizes (the point itself included) the jet is fitted
/// on: 20, 35, 60, 100, 170, 290, a geometric sequence of ratio about 1.7 (the radius grows by
/// about 1.3 per step on a surface).
///
/// Why these: the smallest leaves 14 degrees of freedom over the 6 unknowns of the degree-2
/// jet, so its robust scale and standard errors are usable; starting at 12 (6 left) the
/// robust fit can lock onto half the points and tilt (measured on the scan-like unit sphere of
/// 5,000 points at noise 0.25 h_dense, examples/jet_debug.rs, with the frame then taken from
/// the smallest size: p99 angle error 3.7 degrees from 12, 3.1 from 20). The largest reaches a
/// radius of about `sqrt(290 / pi) h = 9.6 h`; the rule stops below it wherever the bias
/// shows, so it only sets how far noise can be averaged, and the cost (linear in the sizes).
/// Measured at commit cf0fef4 with the ladder ending at 100, 170 and 290: on a
/// 100,000-point torus scan (R = 2, r = 1, noise 0.07 spacings) RMS of `|H|` error 0.0286,
/// 0.0170, 0.0111 for 10.4, 12.7, 16.7 s end to end; CGAL's sphere_20k 0.548, 0.342, 0.212;
/// the cloud suite's noisy conditions at or below the best plain jet 21, 22, 22 of 25
/// (docs/clouds.md).
pub const DEFAULT_JET_LADDER: [usize; 6] = [20, 35, 60, 100, 170, 290];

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

/// The default outlier threshold: a point whose distance to the surface of its neighbours
/// exceeds `5.0` times their noise scale is an outlier ([`is_outlier`]).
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

/// Options of the jet normals ([`crate::cloud::jet_normals`], the mesh's robust normals).
#[derive(Clone, Debug, PartialEq)]
pub struct JetOptions {
    /// Neighbourhood sizes to fit, increasing, the smallest above the number of unknowns.
    /// Default [`DEFAULT_JET_LADDER`].
    pub ladder: Vec<usize>,
    /// The ICI threshold `Γ` (finite, positive). Default [`DEFAULT_JET_GAMMA`].
    pub gamma: f64,
    /// Degree of the jet. Default [`JetDegree::Two`].
    pub degree: JetDegree,
    /// Outlier threshold in units of the neighbours' noise scale ([`is_outlier`]; positive,
    /// infinity turns the test off). Default [`DEFAULT_OUTLIER_THRESHOLD`].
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

    /// These options with the ladder's sizes above `n` points dropped (a small cloud or mesh
    /// component fits what it has); `None` when none is left.
    pub fn within(&self, n: usize) -> Option<JetOptions> {
        let ladder: Vec<usize> = self.ladder.iter().copied().filter(|&k| k <= n).collect();
        (!ladder.is_empty()).then(|| JetOptions {
            ladder,
            ..self.clone()
        })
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
    /// The point lies farther from the surface of its neighbours than the outlier threshold
    /// allows ([`is_outlier`]). The test needs the neighbours' jets, so it is set by
    /// [`crate::cloud::jet_normals`] after all of them; a single fit leaves it `false`.
    pub outlier: bool,
    /// The chosen fit's robust residual scale, in the points' length unit (0 without a fit):
    /// the noise of the positions along the normal, where the jet is the surface.
    pub scale: f64,
    /// The start's residual scale `sigma0`, in the points' length unit (0 without a fit):
    /// the noise measured on the smallest neighbourhood, the point itself left out.
    pub start_scale: f64,
    /// The point's distance to the surface of its neighbours, in the points' length unit:
    /// `|a0|` of the start, which leaves the point out (0 without a fit).
    pub offset: f64,
    /// The frame's length unit: the distance to the farthest point of the smallest
    /// neighbourhood (0 without a fit).
    pub unit: f64,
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

/// Per-thread scratch of [`point_jet`]'s callers: the neighbour query's hits and row, and the
/// fit's buffers.
#[derive(Default)]
pub(crate) struct Scratch {
    ws: IrlsWorkspace,
    samples: Vec<JetPoint>,
    /// The neighbour query's `(index, distance)` hits (for the caller; the mesh's robust normals
    /// keep squared distances, only their order matters).
    pub(crate) hits: Vec<(u32, f64)>,
    /// The neighbour row (for the caller).
    pub(crate) row: Vec<u32>,
    /// `(|residual|, position)` pairs of the robust plane and the band.
    order: Vec<(f64, u32)>,
    /// 0/1 weights of the band start, positions of the robust plane.
    weights: Vec<f64>,
    subset: Vec<u32>,
    next: Vec<u32>,
}

/// The jet of the point `row[0]` over its neighbours `row[1..]` (at least the ladder's largest
/// size, by increasing distance), at `options`' degree (see the module docs of
/// [`crate::cloud`]). `options` must be valid and its ladder no longer than `row`.
pub(crate) fn fit_row(
    points: &[Point3],
    row: &[u32],
    options: &JetOptions,
    s: &mut Scratch,
) -> JetNormal {
    match options.degree {
        JetDegree::Two => point_jet::<6>(points, row, options, s),
        JetDegree::Three => point_jet::<10>(points, row, options, s),
    }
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
        scale: 0.0,
        start_scale: 0.0,
        offset: 0.0,
        unit: 0.0,
    };
    let centre = points[row[0] as usize];
    // The frame: the robust plane of the smallest neighbourhood's other points (the point
    // itself left out, so that a stray point takes the frame of the surface near it).
    let k0 = options.ladder[0];
    let Some(plane) = robust_plane(points, &row[1..k0], s) else {
        return none;
    };
    // Length unit: the distance to the farthest point of the smallest neighbourhood, so the
    // normal equations are well scaled whatever the cloud's units.
    let unit = (points[row[k0 - 1] as usize] - centre).norm();
    if !(unit > 0.0 && unit.is_finite()) {
        return none;
    }
    // The start: the least-squares jet of the smallest size's points near the plane, and the
    // robust scale of its residuals. A start whose gradient is steeper than 1 (its normal
    // more than 45 degrees from the frame's) says the plane was not the surface's: the frame
    // is rebuilt once from the start's normal.
    let mut x = [0.0; P];
    let mut frame = Frame::from_normal(plane.normal);
    let mut attempt = 0;
    let sigma0 = loop {
        s.samples.clear();
        s.samples.extend(row[..options.max_k()].iter().map(|&j| {
            let l = frame.local(&(points[j as usize] - centre)) / unit;
            JetPoint {
                x: l.x,
                y: l.y,
                z: l.z,
            }
        }));
        let offset = frame.n.dot(&(plane.centroid - centre)) / unit;
        let Some(sigma) = band_start::<P>(
            &s.samples,
            k0,
            offset,
            &mut x,
            &mut s.ws,
            &mut s.order,
            &mut s.weights,
        ) else {
            return none;
        };
        if attempt == 1 || x[1] * x[1] + x[2] * x[2] <= 1.0 {
            break sigma;
        }
        attempt += 1;
        let tilted = frame.u * -x[1] + frame.v * -x[2] + frame.n;
        frame = Frame::from_normal(tilted / tilted.norm());
    };
    let samples = &s.samples;
    // The start leaves the point out: its value at the origin is the point's distance to
    // the surface of its neighbours, which the outlier test reads ([`is_outlier`]).
    let a0_start = x[0];
    let start_bound = sigma0 * start_scale_bound(k0 - 1);
    let irls = jet_irls(start_bound);
    // The running intersection of the confidence intervals of (a1, a2).
    let (mut lo, mut hi) = ([f64::NEG_INFINITY; 2], [f64::INFINITY; 2]);
    let mut chosen: Option<([f64; P], f64, usize)> = None;

    for &k in &options.ladder {
        let model = SampleSlice::<JetPoint, P, 1>::new(&samples[..k]);
        let mut xk = x;
        if let Some(irls) = &irls {
            if irls.solve(&model, &mut xk, &mut s.ws).is_err() {
                break;
            }
        }
        // (sigma0 = 0: the start is exact on the band's points; every size keeps it.)
        if !xk.iter().all(|v| v.is_finite()) {
            break;
        }
        let sigma = if k == k0 {
            sigma0
        } else {
            residual_mad::<P>(&samples[..k], &xk, &mut s.weights) * dof_correction(k, P)
        };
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
    JetNormal {
        normal: normal / len,
        k,
        outlier: false,
        scale: sigma * unit,
        start_scale: sigma0 * unit,
        offset: a0_start.abs() * unit,
        unit,
    }
}

/// The outlier test of a point with the jet `jet`, among neighbours whose start scales
/// ([`JetNormal::start_scale`]) have the median `pooled`: its distance to the surface of its
/// neighbours ([`JetNormal::offset`]) exceeds `max(threshold pooled, OUTLIER_FLOOR unit)`.
///
/// The scale is the neighbourhood's, not the point's own: a stray point's own neighbourhood
/// is sparse and holds other strays, so its own scale is inflated (a point 0.48 off the unit
/// sphere of `tests/cloud_jet.rs`, noise 0.017, had its own `sigma0` 0.09, which put it at
/// 2.8 scales), while most of its neighbours are surface points whose scales are the noise.
/// The median of the smallest neighbourhood's 20 scales is also steadier than one MAD of 19
/// residuals, which at five scales flagged 0.1% of a Gaussian scan.
pub fn is_outlier(jet: &JetNormal, pooled: f64, options: &JetOptions) -> bool {
    jet.unit > 0.0
        && jet.offset > (options.outlier_threshold * pooled).max(OUTLIER_FLOOR * jet.unit)
}

/// `1 + 3 x 1.166 / sqrt(n)`: an upper confidence bound, in units of the estimate, on the
/// noise scale a MAD of `n` residuals estimates. For Gaussian data the MAD's relative standard
/// deviation is `1.166 / sqrt(n)` (its asymptotic efficiency is 37% of the standard
/// deviation's, whose variance is `sigma^2 / 2n`: `Var(MAD) = 1.36 sigma^2 / n`; Rousseeuw and
/// Croux, "Alternatives to the median absolute deviation", JASA 88, 1993), so the bound is
/// three of them above the estimate: 1.80 for the 19 others of the smallest neighbourhood.
/// The jet's IRLS runs at this bound times the start's scale ([`jet_irls`]).
fn start_scale_bound(n: usize) -> f64 {
    1.0 + 3.0 * 1.166 / (n.max(1) as f64).sqrt()
}

/// `1 + 5 / (n - p)`: the finite-sample factor of the least-median scale (Rousseeuw and
/// Leroy 1987, §5.1): distances to a plane chosen to make their median small understate the
/// noise, the more so the fewer points per unknown (1.56 for the 12 nearest and a plane).
fn lms_correction(n: usize, p: usize) -> f64 {
    1.0 + 5.0 / n.saturating_sub(p).max(1) as f64
}

/// `sqrt(k / (k - p))`: the residuals of a least-squares fit of `p` unknowns to `k` points
/// have variance `sigma^2 (1 - h_ii)`, on average `sigma^2 (k - p) / k`, so a scale measured
/// on them underestimates the noise by this factor.
fn dof_correction(k: usize, p: usize) -> f64 {
    (k as f64 / k.saturating_sub(p).max(1) as f64).sqrt()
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

/// The jet's IRLS: Geman-McClure at the fixed scale `scale`, no leverage cut, at most
/// [`JET_MAX_ITER`] solves to a relative step of [`JET_TOL`]; `None` when `scale` is 0 (the
/// start is exact on its points and is kept). The scale is the start's (`sigma0`,
/// [`band_start`]) times its upper bound [`start_scale_bound`], 1.80 `sigma0`.
///
/// Why a fixed scale: the scale is measured where the point's own surface is the clearest
/// majority, on the points of the smallest neighbourhood within the band of the robust plane.
/// A scale re-estimated on a larger neighbourhood (the MAD of all its residuals) breaks down
/// once half of it is on another surface: two sheets `2 h` apart hold about 44 of the 100
/// nearest points each other's, and an edge of the sheets more.
///
/// Why the upper bound: a MAD of 19 residuals is uncertain by 27% (one standard deviation),
/// and a Geman-McClure scale below the noise down-weights good points and leaves the normal
/// as noisy as a fit of fewer points. CGAL's `sphere_1k.xyz` (1,050 points, radial noise
/// 0.0038 on a unit sphere): RMS of `|H| - 1/R` 0.0151 at `sigma0`, 0.0074 at 1.80 `sigma0`
/// (0.0073 at 2, 0.0058 at 4, 0.0054 by least squares, which a second sheet or stray points
/// would tilt); the cloud suite's noisy conditions at or below the best plain jet go from 19
/// to 21 of 25 (docs/clouds.md).
fn jet_irls(scale: f64) -> Option<Irls<GemanMcClure, FixedScale>> {
    (scale > 0.0).then(|| Irls {
        max_iter: JET_MAX_ITER,
        tol: JET_TOL,
        leverage: None,
        acceleration: crate::robust::Acceleration::ANDERSON,
        ..Irls::new(GemanMcClure::DEFAULT, FixedScale(scale))
    })
}

/// The IRLS cap of a jet fit: 5 solves, with Anderson acceleration of depth 3
/// ([`Acceleration::ANDERSON`](crate::robust::Acceleration::ANDERSON)). Each size after the
/// first starts from the previous size's solution, and the first from the least-squares start,
/// so the iteration starts in the basin it ends in. Geman-McClure's IRLS converges linearly
/// and slowly at a scale near the noise (where `psi'` is negative for part of the points): at
/// a cap of 15 and a relative step of [`JET_TOL`], 81% to 98% of the fits per size stopped at
/// the cap (plain, 20,000 points of a torus scan with noise 0.07 spacings), 50% with Anderson.
/// Measured at commit 1a5eb55 on the 100,000-point torus scan (RMS of `|H|` error, time end
/// to end): cap 15 plain 0.0111, 16.7 s; 15 with Anderson 0.0099, 16.2 s; 8 with Anderson
/// 0.0105, 14.8 s; 5 with Anderson 0.0095, 10.4 s. The cloud suite is unchanged within
/// -0.07..+0.04 of the best jet's RMS per condition, and the outlier and two-sheet tests pass.
pub const JET_MAX_ITER: usize = 5;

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
    let se = [
        sigma * inv[(1, 1)].max(0.0).sqrt(),
        sigma * inv[(2, 2)].max(0.0).sqrt(),
    ];
    se.iter().all(|v| v.is_finite()).then_some(se)
}

/// A plane: unit normal and the centroid of the points it was fitted to.
#[derive(Clone, Copy, Debug)]
struct Plane {
    normal: Vec3,
    centroid: Point3,
}

/// The PCA plane of `points[idx]` (normal of least spread through the centroid), `None` when
/// degenerate (see [`pca_normal`]).
fn pca_plane(points: &[Point3], idx: &[u32]) -> Option<Plane> {
    let normal = pca_normal(points, idx)?;
    let origin = points[idx[0] as usize];
    let mean = idx
        .iter()
        .fold(Vec3::zeros(), |s, &j| s + (points[j as usize] - origin))
        / idx.len() as f64;
    Some(Plane {
        normal,
        centroid: origin + mean,
    })
}

/// The limit of refinements of the robust plane of the jet's frame: 5. Each replaces the
/// plane by the PCA plane of the points in its band; from the least-median plane the band is
/// stable after one or two.
pub const TRIM_STEPS: usize = 5;

/// A robust plane of `points[idx]` (the point's nearest other points, by distance): the
/// least-median-of-squares plane (Rousseeuw and Leroy 1987, ch. 5) among the candidates, the
/// planes through three of the [`ELEMENTAL_POINTS`] nearest (elemental sets), the PCA plane of
/// the [`FRAME_POINTS`] nearest and that of all of them (the first on a tie); then, at most
/// [`TRIM_STEPS`] times, the PCA plane of the points within three robust scales of it (scale
/// `1.4826 (1 + 5 / (n - 3)) sqrt(med d^2)`, [`lms_correction`]; at least [`BAND_FLOOR`]
/// times the neighbourhood's radius). A median is moved only by a majority: a stray point or
/// a few, or a second sheet that holds fewer than half the neighbours, take no part. `None`
/// when every candidate is degenerate.
fn robust_plane(points: &[Point3], idx: &[u32], s: &mut Scratch) -> Option<Plane> {
    let n = idx.len();
    // The median squared distance of the points to a plane; `s.order` is left holding the
    // squared distances, the median at position `n / 2`.
    let median = |plane: &Plane, order: &mut Vec<(f64, u32)>, idx: &[u32]| -> f64 {
        let n = idx.len();
        order.clear();
        order.extend(idx.iter().map(|&j| {
            let d = plane.normal.dot(&(points[j as usize] - plane.centroid));
            (d * d, j)
        }));
        order.select_nth_unstable_by(n / 2, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        order[n / 2].0
    };
    let mut best: Option<(f64, Plane)> = None;
    let mut consider = |plane: Plane, order: &mut Vec<(f64, u32)>| {
        let c = median(&plane, order, &idx[..n.min(MEDIAN_POINTS)]);
        if c.is_finite() && best.is_none_or(|(b, _)| c < b) {
            best = Some((c, plane));
        }
    };
    // Elemental starts: the planes through three of the nearest points.
    let m = ELEMENTAL_POINTS.min(n);
    for a in 0..m {
        let pa = points[idx[a] as usize];
        for b in a + 1..m {
            let ab = points[idx[b] as usize] - pa;
            for c in b + 1..m {
                let ac = points[idx[c] as usize] - pa;
                let nrm = ab.cross(&ac);
                let len = nrm.norm();
                if len > 1e-12 * ab.norm() * ac.norm() {
                    consider(
                        Plane {
                            normal: nrm / len,
                            centroid: pa,
                        },
                        &mut s.order,
                    );
                }
            }
        }
    }
    for start in [FRAME_POINTS.min(n), n] {
        if let Some(plane) = pca_plane(points, &idx[..start]) {
            consider(plane, &mut s.order);
        }
    }
    let (_, mut plane) = best?;
    // Refinement: the PCA plane of the points within the band (three robust scales) of the
    // least-median plane.
    for _ in 0..TRIM_STEPS {
        let med2 = median(&plane, &mut s.order, idx);
        let band =
            3.0 * crate::robust::defaults::MAD_CONSISTENCY * lms_correction(n, 3) * med2.sqrt();
        let band2 = band
            .max(BAND_FLOOR * (points[idx[n - 1] as usize] - points[idx[0] as usize]).norm())
            .powi(2);
        s.next.clear();
        s.next
            .extend(s.order.iter().filter(|o| o.0 <= band2).map(|o| o.1));
        s.next.sort_unstable();
        if s.next.len() < 3 || s.next == s.subset {
            break;
        }
        std::mem::swap(&mut s.next, &mut s.subset);
        match pca_plane(points, &s.subset) {
            Some(p) => plane = p,
            None => break,
        }
    }
    s.subset.clear();
    Some(plane)
}

/// Points over which the candidate planes of the jet's frame are ranked by their median
/// squared distance, and over which the band of the jet's start is measured: the 12 nearest.
/// On a surface of spacing `h_s` they reach about `2 h_s`, so a second sheet `2 h_s` away
/// holds few of them; over all 19 other points of the smallest neighbourhood a stray point
/// 0.48 from the sphere of the outlier test keeps its normal (measured on the committed test).
pub const MEDIAN_POINTS: usize = 12;

/// Points whose triples give candidate planes of the jet's frame: the 6 nearest (20 planes).
/// On a surface of spacing `h_s` they lie within about `1.4 h_s`, so most triples are of the
/// point's own surface even with a second sheet `2 h_s` away or a stray point among them.
pub const ELEMENTAL_POINTS: usize = 6;

/// The start of the jet's robust fit, into `x`: the least-squares jet of the samples within
/// the band `|z - offset| <= max(3 sigma_p, BAND_FLOOR)` about the robust plane
/// `z = offset` ([`robust_plane`]), with `sigma_p = 1.4826 (1 + 5 / (n - 3)) median_j |z_j - offset|` the scale of
/// the samples' distances to it (the three-sigma rule on a robust scale; Rousseeuw and Leroy,
/// "Robust regression and outlier detection", 1987, §5.1, use the same reweighting after a
/// least-median fit). Points of a second sheet or stray points, far from the plane of the
/// majority, are outside the band and do not tilt the start; on a curved surface the band
/// grows with the plane's misfit and keeps the neighbourhood. When fewer than `P + 2` samples
/// are in the band, the `P + 2` nearest the plane are used (the fewest the ladder allows).
/// When the band's points do not determine the jet ([`determines`]: they lie on one conic,
/// as the points of a circle of latitude of a sphere sampled in rings, which the least-median
/// plane fits exactly), it is widened in order of distance to the plane to the fewest that
/// do, plus [`BAND_SPARE`]; if the smallest size's points never do, over the points of the
/// largest size (`samples`; the smallest size is `samples[..k0]`). The point itself (the first sample)
/// is left out: the start is the surface of its neighbours, so a stray point does not pull it.
/// Returns the MAD of the fit's residuals over the band's points (`1.4826` times their median),
/// the scale of the robust fit ([`jet_irls`]); `None` when the fit is singular or not finite.
/// `order` and `weights` are scratch.
fn band_start<const P: usize>(
    samples: &[JetPoint],
    k0: usize,
    offset: f64,
    x: &mut [f64; P],
    ws: &mut IrlsWorkspace,
    order: &mut Vec<(f64, u32)>,
    weights: &mut Vec<f64>,
) -> Option<f64> {
    let by_distance = |order: &mut Vec<(f64, u32)>, len: usize| {
        order.clear();
        order.extend(
            samples[..len]
                .iter()
                .enumerate()
                .skip(1)
                .map(|(j, q)| ((q.z - offset).abs(), j as u32)),
        );
    };
    by_distance(order, k0);
    // The scale over the MEDIAN_POINTS nearest (where the point's own surface is the
    // majority), the band over all.
    let mut near = [0.0; MEDIAN_POINTS];
    let n_near = order.len().min(MEDIAN_POINTS);
    for (v, o) in near.iter_mut().zip(order.iter()) {
        *v = o.0;
    }
    let median = median_in_place(&mut near[..n_near]).unwrap_or(0.0) * lms_correction(n_near, 3);
    let band = (3.0 * crate::robust::defaults::MAD_CONSISTENCY * median).max(BAND_FLOOR);
    let sort = |order: &mut Vec<(f64, u32)>| {
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    };
    // The band is a prefix of `order` (sorted by distance to the plane): its points within
    // `band`, at least `P + 2` of them, widened while they do not determine the jet (then the
    // fewest that do, `BAND_SPARE` more).
    let prefix = |order: &[(f64, u32)]| -> Option<usize> {
        let n = order.len();
        let m = order
            .iter()
            .take_while(|o| o.0 <= band)
            .count()
            .max((P + 2).min(n));
        if determines::<P>(samples, &order[..m]) {
            return Some(m);
        }
        let first = (m + 1..=n).find(|&len| determines::<P>(samples, &order[..len]))?;
        Some((first + BAND_SPARE).min(n))
    };
    sort(order);
    let mut used = k0;
    let m = match prefix(order) {
        Some(m) => m,
        None => {
            // The smallest neighbourhood's other points do not determine a jet (a pole of a
            // sphere sampled in rings has the points of one circle around it): the band
            // takes the points of the largest size too.
            used = samples.len();
            by_distance(order, used);
            sort(order);
            prefix(order)?
        }
    };
    let samples = &samples[..used];
    weights.clear();
    weights.resize(used, 0.0);
    for &(_, j) in &order[..m] {
        weights[j as usize] = 1.0;
    }
    *x = [0.0; P];
    let model = SampleSlice::<JetPoint, P, 1>::new(samples);
    if ws.least_squares_with(&model, weights, x).is_err() || !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut residuals: Vec<f64> = std::mem::take(weights);
    let mut m = 0;
    for (j, q) in samples.iter().enumerate() {
        if residuals[j] > 0.0 {
            residuals[m] = jet_residual::<P>(q, x).abs();
            m += 1;
        }
    }
    residuals.truncate(m);
    let sigma = median_in_place(&mut residuals)
        .map_or(0.0, |med| crate::robust::defaults::MAD_CONSISTENCY * med)
        * dof_correction(m, P);
    *weights = residuals;
    sigma.is_finite().then_some(sigma)
}

/// Whether the samples `order[..].1` determine a jet: the design matrix `A` (rows the
/// monomials of [`JetPoint`]) has full column rank, measured on its normal matrix
/// `M = A^T A` by the Cholesky factorisation `M = L L^T`: column `c` of `A` keeps the share
/// `L_cc^2 / M_cc` (the squared sine of its angle to the span of the columns before it) of its
/// norm outside that span, which must be at least [`DETERMINED_SHARE`] for every column.
///
/// A band can have `P` or more points and still leave the jet undetermined: points on one
/// conic of the frame's plane (a circle of latitude of a sphere sampled in rings, two lines
/// of a grid on a cylinder) make `1, x, y, x^2, x y, y^2` linearly dependent on them, and
/// such a set is exactly coplanar, so it is the majority the least-median plane fits exactly.
fn determines<const P: usize>(samples: &[JetPoint], order: &[(f64, u32)]) -> bool {
    if order.len() < P {
        return false;
    }
    let mut m = SMatrix::<f64, P, P>::zeros();
    for &(_, j) in order {
        let ([a], _): ([[f64; P]; 1], [f64; 1]) = samples[j as usize].rows();
        let a = SVector::<f64, P>::from_column_slice(&a);
        m += a * a.transpose();
    }
    let diag: [f64; P] = std::array::from_fn(|c| m[(c, c)]);
    // In-place Cholesky, lower triangle: after column `c`, `m[(c, c)]` is `L_cc^2`
    // before its square root.
    for c in 0..P {
        let mut d = m[(c, c)];
        for k in 0..c {
            d -= m[(c, k)] * m[(c, k)];
        }
        if d.is_nan() || d <= DETERMINED_SHARE * diag[c] {
            return false;
        }
        let l = d.sqrt();
        m[(c, c)] = l;
        for r in c + 1..P {
            let mut v = m[(r, c)];
            for k in 0..c {
                v -= m[(r, k)] * m[(c, k)];
            }
            m[(r, c)] = v / l;
        }
    }
    true
}

/// The least share of each column's squared norm the design of the band of the jet's start
/// must keep outside the span of the columns before it, for the band to determine the jet:
/// with `M = A^T A = L L^T` (Cholesky; `A` the band's rows of the monomials
/// `1, x, y, x^2, x y, y^2`), `L_cc^2 / M_cc >= 1e-8` for every column `c` (a sine of `1e-4`).
/// Points on one conic of the frame's plane make the monomials dependent (share 0). The 19 nearest
/// others of a point of a circle of 44 points, coordinates rounded to 6 significant digits
/// (CGAL's `sphere926.pwn`), keep `1.5e-11`; points uniform in the unit disc keep at least
/// `3.2e-5` (8 points), `5.1e-3` (12) and `3.0e-2` (19) in 20,000 draws each.
pub const DETERMINED_SHARE: f64 = 1e-8;

/// Points a widened band of the jet's start takes beyond the fewest that determine the jet
/// (see [`DETERMINED_SHARE`]): 2, the redundancy `P + 2` points give a jet of `P` unknowns in general
/// position, so that the start's residuals have a scale.
pub const BAND_SPARE: usize = 2;

/// The smallest half-width of the band of the jet's start, in the frame's length unit:
/// `1e-12`. Coordinates are of order 1 in that unit, so rounding puts the points of an exact
/// plane within about `1e-15` of it; the floor keeps them in the band when its MAD is 0.
pub const BAND_FLOOR: f64 = 1e-12;

/// The MAD scale `1.4826 median_j |z_j - f(x_j, y_j)|` of a jet's residuals over `samples`
/// (0 for none); `scratch` is reused.
fn residual_mad<const P: usize>(samples: &[JetPoint], x: &[f64; P], scratch: &mut Vec<f64>) -> f64 {
    scratch.clear();
    scratch.extend(samples.iter().map(|q| jet_residual::<P>(q, x).abs()));
    median_in_place(scratch).map_or(0.0, |m| crate::robust::defaults::MAD_CONSISTENCY * m)
}

/// The residual `f(x, y) - z` of one sample under the jet `x`.
#[inline]
fn jet_residual<const P: usize>(q: &JetPoint, x: &[f64; P]) -> f64 {
    let ([a], [b]): ([[f64; P]; 1], [f64; 1]) = q.rows();
    a.iter().zip(x).map(|(a, x)| a * x).sum::<f64>() - b
}
