//! Scan-like point clouds of the analytic surfaces: random sampling (not a grid), a region
//! ten times denser than the rest holding half the points, Gaussian noise in absolute units,
//! and optionally stray points scattered in the bounding box.
//!
//! **Sampling.** Candidates are drawn uniformly by area (rejection on the parameter rectangle
//! with acceptance `|x_u x x_v| / max |x_u x x_v|`, the maximum taken on a 200 x 200 grid with
//! a 1% margin). The *dense region* is the part of the surface with the largest `x`
//! coordinates covering `1/11` of its area (the `10/11` quantile of `x` over 20,000 area-uniform
//! candidates); a candidate outside it is kept with probability `1/10`. The density inside is
//! then 10 times the density outside, and since `10 * (1/11) = 1 * (10/11)` each part holds
//! half the points. With `A` the surface's area and `n` points the local spacings
//! (`1 / sqrt(density)`) are `h_dense = sqrt(A / (11 n / 2))` and
//! `h_sparse = sqrt(10) h_dense`.
//!
//! **Noise.** Each point moves by an isotropic 3D Gaussian of deviation `sigma` (absolute
//! units; scanners' noise is mostly along the line of sight, which is in no fixed relation to
//! the surface). The truth stays that of the surface point before the move.
//!
//! **Outliers.** `m` further points uniform in the bounding box of the clean points, enlarged
//! by 10% on every side, appended after the surface points.

use super::noise::GaussianStream;
use super::surface::AnalyticSurface;
use crate::error::{Error, Result};
use crate::field::PrincipalCurvatures;
use crate::geometry::{Point3, Vec3};

/// Grid resolution for the area integrals and the bound of the area element.
const GRID: usize = 200;
/// Candidates for the quantile that bounds the dense region.
const QUANTILE_CANDIDATES: usize = 20_000;

/// A scan-like cloud with its ground truth (see the module docs).
#[derive(Clone, Debug)]
pub struct ScanCloud {
    /// Positions: `surface_points` noisy surface points, then the outliers.
    pub points: Vec<Point3>,
    /// The number of surface points (the first ones).
    pub surface_points: usize,
    /// True unit normals (outward) of the surface points.
    pub normals: Vec<Vec3>,
    /// True curvature of the surface points.
    pub truth: Vec<PrincipalCurvatures>,
    /// Parameters `(u, v)` of the surface points.
    pub params: Vec<[f64; 2]>,
    /// Whether each surface point lies in the dense region.
    pub dense: Vec<bool>,
    /// The spacing `1 / sqrt(density)` in the dense region.
    pub h_dense: f64,
    /// The spacing in the sparse region (`sqrt(10) h_dense`).
    pub h_sparse: f64,
    /// The surface's area (midpoint rule on a 200 x 200 parameter grid).
    pub area: f64,
}

impl ScanCloud {
    /// The local spacing of surface point `i`.
    pub fn spacing(&self, i: usize) -> f64 {
        if self.dense[i] {
            self.h_dense
        } else {
            self.h_sparse
        }
    }

    /// Surface points whose parameter distance to the boundary of an open patch is below
    /// `margin` (on the library's surfaces `|x_u|, |x_v| >= 1` wherever the domain is open, so
    /// the parameter distance bounds the distance on the surface from above, and every point
    /// within `margin` of the boundary on the surface is marked).
    pub fn near_boundary(&self, surface: &dyn AnalyticSurface, margin: f64) -> Vec<bool> {
        let dom = surface.domain();
        self.params
            .iter()
            .map(|&[u, v]| {
                let mut d = f64::INFINITY;
                if !dom.closed_u {
                    d = d.min(u - dom.u[0]).min(dom.u[1] - u);
                }
                if !dom.closed_v && !dom.pole_v_min {
                    d = d.min(v - dom.v[0]);
                }
                if !dom.closed_v && !dom.pole_v_max {
                    d = d.min(dom.v[1] - v);
                }
                d < margin
            })
            .collect()
    }
}

/// The recipe of a [`ScanCloud`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanOptions {
    /// Surface points (at least 100).
    pub points: usize,
    /// Noise deviation in units of `h_dense` (finite, `>= 0`).
    pub noise: f64,
    /// Outliers as a fraction of the surface points (finite, in `[0, 1]`).
    pub outliers: f64,
    /// The seed.
    pub seed: u64,
}

impl Default for ScanOptions {
    fn default() -> Self {
        Self {
            points: 10_000,
            noise: 0.0,
            outliers: 0.0,
            seed: 1,
        }
    }
}

impl ScanOptions {
    /// Checks the fields.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: String| Err(Error::InvalidParameter { name, reason });
        if self.points < 100 {
            return bad("points", format!("at least 100, got {}", self.points));
        }
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return bad("noise", format!("finite and >= 0, got {}", self.noise));
        }
        if !(self.outliers.is_finite() && (0.0..=1.0).contains(&self.outliers)) {
            return bad("outliers", format!("in [0, 1], got {}", self.outliers));
        }
        Ok(())
    }
}

/// A scan-like cloud of `surface` (see the module docs). Deterministic for a given seed.
///
/// ```
/// use curvest::synthetic::{scan_cloud, ScanOptions, Sphere};
/// let c = scan_cloud(&Sphere::default(), &ScanOptions { points: 2000, ..Default::default() })
///     .unwrap();
/// assert_eq!(c.points.len(), 2000);
/// let dense = c.dense.iter().filter(|&&d| d).count();
/// assert!((dense as f64 - 1000.0).abs() < 150.0); // half, within about 7 binomial sd
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] for invalid options.
pub fn scan_cloud(surface: &dyn AnalyticSurface, options: &ScanOptions) -> Result<ScanCloud> {
    options.validate()?;
    let dom = surface.domain();
    let [du, dv] = dom.extent();
    let jac = |u: f64, v: f64| {
        let d = surface.derivatives(u, v);
        d.xu.cross(&d.xv).norm()
    };
    let (mut jmax, mut area) = (0f64, 0.0);
    let cell = du * dv / (GRID * GRID) as f64;
    for i in 0..=GRID {
        for j in 0..=GRID {
            let [u, v] = dom.at(i as f64 / GRID as f64, j as f64 / GRID as f64);
            jmax = jmax.max(jac(u, v));
            if i < GRID && j < GRID {
                let [u, v] = dom.at(
                    (i as f64 + 0.5) / GRID as f64,
                    (j as f64 + 0.5) / GRID as f64,
                );
                area += jac(u, v) * cell;
            }
        }
    }
    jmax *= 1.01;
    let mut g = GaussianStream::new(options.seed);
    let candidate = |g: &mut GaussianStream| loop {
        let [u, v] = dom.at(g.uniform(), g.uniform());
        if g.uniform() * jmax <= jac(u, v) {
            break [u, v];
        }
    };
    let mut xs: Vec<f64> = (0..QUANTILE_CANDIDATES)
        .map(|_| {
            let [u, v] = candidate(&mut g);
            surface.position(u, v).x
        })
        .collect();
    xs.sort_by(f64::total_cmp);
    let threshold = xs[(QUANTILE_CANDIDATES * 10) / 11];
    let n = options.points;
    let mut c = ScanCloud {
        points: Vec::with_capacity(n),
        surface_points: n,
        normals: Vec::with_capacity(n),
        truth: Vec::with_capacity(n),
        params: Vec::with_capacity(n),
        dense: Vec::with_capacity(n),
        h_dense: (area / (11.0 * n as f64 / 2.0)).sqrt(),
        h_sparse: (10.0 * area / (11.0 * n as f64 / 2.0)).sqrt(),
        area,
    };
    let sigma = options.noise * c.h_dense;
    while c.points.len() < n {
        let [u, v] = candidate(&mut g);
        let p = surface.position(u, v);
        let dense = p.x > threshold;
        if !dense && g.uniform() >= 0.1 {
            continue;
        }
        let (Some(nrm), Some(k)) = (surface.normal(u, v), surface.principal(u, v)) else {
            continue;
        };
        c.points.push(p);
        c.normals.push(nrm);
        c.truth.push(k);
        c.params.push([u, v]);
        c.dense.push(dense);
    }
    let (mut lo, mut hi) = (c.points[0], c.points[0]);
    for p in &c.points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    if sigma > 0.0 {
        for p in &mut c.points {
            *p += Vec3::new(g.normal(), g.normal(), g.normal()) * sigma;
        }
    }
    let m = (options.outliers * n as f64).round() as usize;
    let pad = (hi - lo) * 0.1;
    let (lo, size) = (lo - pad, (hi - lo) + 2.0 * pad);
    for _ in 0..m {
        let t = Vec3::new(g.uniform(), g.uniform(), g.uniform());
        c.points.push(lo + size.component_mul(&t));
    }
    Ok(c)
}
