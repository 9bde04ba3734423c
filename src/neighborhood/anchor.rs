//! The noise-anchored spacing: where the noise of a mesh exceeds its local spacing (dense
//! poles, polar and locally refined tessellations), the spacing the support is sized with is
//! raised to a multiple of the local noise, and the vertex normals there are re-estimated at the
//! scale of the mesh.
//!
//! Why: the robust fit sizes its support in units of the local spacing `h` (the mean distance
//! to the `K = 6` nearest vertices). A scanner's or the bench's noise has a size in length
//! units, `σ`, that does not shrink with `h`: where the rings of a polar tessellation crowd
//! together, `σ` exceeds `h`, the vertex normals (normals of faces of size `h`, tilted by `σ`)
//! are random, and no radius of the spacing's ladder holds enough data to average them out.
//! Measured (docs/accuracy.md, density suite): the elliptic cone's polar tessellation at 1% of
//! the median edge was 7.7 (fixed) and 24 (adaptive) in RMS of H against 0.033 for a
//! quadric fit at the mesh's scale.
//!
//! The rule ([`NoiseAnchor`]). Step 0, the mesh's noise `σ_M`: the median of the noise `σ_v`
//! of steps 1 to 3 at up to 1,000 of the vertices as dense as the mesh (`h_v >= τ median(h)`),
//! fitted at the larger radius `5 median(h)` so that the inner fit has its points, with the
//! misfit of step 3 taken to grow as `r^3` (a smooth surface's against its quadric: `p = 3`
//! below; with `p = 1` the monkey saddle's misfit at that radius cancelled its noise and the
//! polar saddle at 1% noise had `σ_M = 0`), provided the mesh shows noise; `σ_M = 0`
//! otherwise. The mesh shows noise where the lower quartile of the unclamped `σ_v^2` exceeds
//! 0 by [`NoiseAnchor::QUARTILE_Z`] of its standard errors. Why the quartile: noise is at
//! every vertex, whereas a clean mesh's `σ_v^2` are the error of the `r^3` model, of either
//! sign away from its singular points (at least half of them 0 or below on the clean cones,
//! all below on the sphere, whose misfit is quartic) and positive only in the fits that reach
//! a singular point such as a cone's apex (a misfit growing as `r`). With up to half of the
//! fits reaching one, the lower quartile stays at or below 0, where the median does not as
//! soon as any fit does: at 5d95aa9 the clean regular cone of 800 faces had `σ_M = 0.060
//! median(h)` from the 31% of its fits within `5 median(h)` of the apex, and 22 anchored
//! vertices. The price: where the model's error exceeds the noise, the noise is not shown (the
//! regular cone of 2,000 faces shows none below 3.5% noise, and at 1.25% to 3.25% its RMS of H
//! is up to 1.19 times that of the median rule; the bench's noise suite, one seed). Then at every
//! vertex `v` denser than the mesh (`h_v < τ median(h)`):
//! 1. gather the vertices within the Euclidean radius `R = c median(h)` (grown over edges);
//! 2. fit the height function `z = a0 + a1 x + a2 y + a3 x^2 + a4 x y + a5 y^2` (a degree-2
//!    jet, Cazals and Pouget, "Estimating differential quantities using polynomial fitting of
//!    osculating jets", SGP 2003) robustly (Geman-McClure IRLS with the MAD scale), in the
//!    frame of the points' principal axes, on the points within `R` and on those within `R / 2`;
//! 3. the local noise `σ_v` from the two fits' residual scales `s_R` and `s_{R/2}` (each
//!    corrected for the 6 fitted unknowns by `sqrt(n / (n - 6))`): with `s_r^2 = σ^2 + (m
//!    r^p)^2`, noise plus a misfit that grows as `r^p`, `σ_v^2 = max(0, (4^p s_{R/2}^2 - s_R^2)
//!    / (4^p - 1))`; pure noise gives `s_{R/2} = s_R = σ`, pure misfit `σ_v = 0`. At the dense
//!    vertices `p = 1`, a misfit that grows linearly (a cone's apex, a crease), which removes a
//!    faster-growing smooth misfit with room to spare;
//! 4. with `σ_v` capped at `σ_M` (noise that varies little across the mesh, as a scanner's
//!    or the bench's; the cap keeps a clean mesh's dense singular points, such as a cone's
//!    apex, whose misfit no quadric removes, from being taken for noise), where `σ_v > ρ h_v`
//!    the vertex is *noise-anchored*: its spacing becomes
//!    `h'_v = min(median(h), σ_v / ρ)` and its normal the jet's, `(-a1, -a2, 1)` normalised
//!    and turned to agree with the sum of the gathered vertices' normals.
//!
//! `ρ = 0.1` puts the anchored vertex where the noise is 10% of its spacing, the middle of the
//! regular meshes' noise range on which the fit is measured (0.5% to 20% of the mean edge); the
//! cap `median(h)` makes it no coarser than the mesh's typical vertex. Vertices as dense as the
//! mesh (`h_v >= τ median(h)`, every vertex of a regular tessellation) are not examined, so the
//! rule changes nothing there.

use nalgebra::{Matrix3, SymmetricEigen};

use crate::geometry::{Frame, MeshGeometry, Vec3};
use crate::robust::{GemanMcClure, Irls, IrlsWorkspace, LinearSample, Mad, SampleSlice};

/// The noise-anchored spacing's parameters (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseAnchor {
    /// `τ`: the vertices examined are those with `h_v < τ median(h)`. Default 0.5.
    pub dense_ratio: f64,
    /// `ρ`: a vertex is anchored where `σ_v > ρ h_v`, at `h'_v = σ_v / ρ`. Default 0.1.
    pub noise_ratio: f64,
    /// `c`: the noise fit's radius `R = c median(h)`. Default 2.0 (about 12 to 20 vertices of
    /// a regular mesh's density, and two rings of faces of the median size).
    pub reach: f64,
    /// The most points a noise fit uses; beyond, every `n / max_points`-th gathered point (in
    /// the gathering's deterministic order). Default 400.
    pub max_points: usize,
}

impl Default for NoiseAnchor {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl NoiseAnchor {
    /// The defaults: `τ = 0.5`, `ρ = 0.1`, `c = 2`, 400 points.
    pub const DEFAULT: Self = Self {
        dense_ratio: 0.5,
        noise_ratio: 0.1,
        reach: 2.0,
        max_points: 400,
    };

    /// The fewest points a noise fit is made from: 15, nine equations more than the 6 unknowns.
    pub const MIN_POINTS: usize = 15;
    /// The radius of the mesh-noise fits of step 0, `G median(h)`: `G = 5`, so that the inner
    /// fit (radius `2.5 median(h)`) holds about 20 vertices of the mesh's typical density.
    pub const GLOBAL_REACH: f64 = 5.0;
    /// The most vertices step 0 fits at (every `n / 1000`-th vertex as dense as the mesh).
    pub const GLOBAL_SAMPLES: usize = 1000;
    /// How many standard errors the lower quartile of step 0's `σ_v^2` must exceed 0 by for
    /// the mesh to show noise: 3, a one-sided false alarm rate of 0.13% where the quartile's
    /// true value is 0.
    pub const QUARTILE_Z: f64 = 3.0;
}

/// The result of [`anchor_mesh`]: per vertex, the anchored spacing (0 where the vertex is not
/// anchored) and the anchored vertices' jet normals.
#[derive(Clone, Debug, Default)]
pub struct AnchoredSpacing {
    /// `h'_v` at anchored vertices, 0 elsewhere.
    pub spacing: Vec<f64>,
    /// The jet normal of every anchored vertex, by vertex index.
    pub normals: Vec<(u32, Vec3)>,
    /// How many vertices were examined (denser than `τ median(h)`).
    pub examined: usize,
    /// The mesh's noise `σ_M` (step 0; 0 where the mesh shows no noise or it could not be
    /// estimated, and on a mesh with no vertex to examine, where step 0 is not run).
    pub mesh_noise: f64,
}

impl AnchoredSpacing {
    /// The number of anchored vertices.
    pub fn anchored(&self) -> usize {
        self.normals.len()
    }
}

/// One point of a noise fit, in the fit's frame and length unit.
#[derive(Clone, Copy, Debug)]
struct JetPoint {
    x: f64,
    y: f64,
    z: f64,
}

impl LinearSample<6, 1> for JetPoint {
    fn rows(&self) -> ([[f64; 6]; 1], [f64; 1]) {
        let (x, y) = (self.x, self.y);
        ([[1.0, x, y, x * x, x * y, y * y]], [self.z])
    }
}

/// A robust degree-2 jet: its residual scale (in the fit's length unit, corrected for the
/// unknowns) and its coefficients; `None` with too few points or a singular system.
fn robust_jet(
    points: &[JetPoint],
    irls: &Irls<GemanMcClure, Mad>,
    ws: &mut IrlsWorkspace,
) -> Option<(f64, [f64; 6])> {
    let n = points.len();
    if n < NoiseAnchor::MIN_POINTS {
        return None;
    }
    let model = SampleSlice::<JetPoint, 6, 1>::new(points);
    let mut x = [0.0; 6];
    ws.least_squares(&model, &mut x).ok()?;
    let report = irls.solve(&model, &mut x, ws).ok()?;
    let dof = (n as f64 / (n - 6) as f64).sqrt();
    let sigma = report.sigma * dof;
    (sigma.is_finite() && x.iter().all(|c| c.is_finite())).then_some((sigma, x))
}

/// The noise-anchored spacing of every vertex of `geom` (module docs), given each vertex's
/// spacing `h` (the mean distance to its `K` nearest) and their median: step 0
/// ([`mesh_noise_of`]) and steps 1 to 4 ([`anchor_mesh_with_noise`]).
pub fn anchor_mesh(
    geom: &MeshGeometry<'_>,
    h: &[f64],
    median: f64,
    anchor: &NoiseAnchor,
) -> AnchoredSpacing {
    let noise = mesh_noise_of(geom, h, median, anchor);
    anchor_mesh_with_noise(geom, h, median, anchor, noise)
}

/// Whether `median` and `h` allow the rule at all (a positive finite median, one `h` a vertex).
fn applicable(geom: &MeshGeometry<'_>, h: &[f64], median: f64) -> bool {
    median > 0.0 && median.is_finite() && h.len() == geom.vertex_count()
}

/// Step 0 (module docs): the mesh's noise `σ_M`, the median of the noise fits of radius
/// `G median(h)` at every `ceil(m / 1000)`-th of the `m` vertices with `h_v >= τ median(h)`
/// (in index order) where the mesh shows noise; 0 where it shows none, where no fit could be
/// made, and on a mesh with no vertex denser than `τ median(h)` (where nothing can be
/// anchored, so no fit is made).
pub fn mesh_noise_of(geom: &MeshGeometry<'_>, h: &[f64], median: f64, anchor: &NoiseAnchor) -> f64 {
    use rayon::prelude::*;
    if !applicable(geom, h, median) || !h.iter().any(|&x| x < anchor.dense_ratio * median) {
        return 0.0;
    }
    let n = geom.vertex_count();
    // the median of the noise fits at a sample of the vertices as dense as the mesh, at the
    // scale `G median(h)` where they hold enough points
    let ordinary: Vec<u32> = (0..n as u32)
        .filter(|&v| h[v as usize] >= anchor.dense_ratio * median)
        .collect();
    let stride = ordinary.len().div_ceil(NoiseAnchor::GLOBAL_SAMPLES).max(1);
    let mut global: Vec<f64> = ordinary
        .par_iter()
        .step_by(stride)
        .with_min_len(16)
        .map_init(
            || Gather::new(n),
            |g, &v| {
                g.noise_fit(geom, v as usize, NoiseAnchor::GLOBAL_REACH * median, anchor)
                    .map(|s| s.noise_squared(3))
            },
        )
        .flatten()
        .collect();
    mesh_noise(&mut global).unwrap_or(0.0)
}

/// Steps 1 to 4 (module docs) with the mesh's noise `σ_M = mesh_noise` given (step 0,
/// [`mesh_noise_of`], on the whole mesh: a piece of it gets the whole mesh's value). With
/// `σ_M = 0` no vertex is anchored (the cap makes every `σ_v` 0), and no fit is made.
pub fn anchor_mesh_with_noise(
    geom: &MeshGeometry<'_>,
    h: &[f64],
    median: f64,
    anchor: &NoiseAnchor,
    mesh_noise: f64,
) -> AnchoredSpacing {
    use rayon::prelude::*;
    let n = geom.vertex_count();
    let mut out = AnchoredSpacing {
        spacing: vec![0.0; n],
        normals: Vec::new(),
        examined: 0,
        mesh_noise: 0.0,
    };
    if !applicable(geom, h, median) {
        return out;
    }
    let dense: Vec<u32> = (0..n as u32)
        .filter(|&v| h[v as usize] < anchor.dense_ratio * median)
        .collect();
    out.examined = dense.len();
    if dense.is_empty() {
        return out;
    }
    let global = mesh_noise;
    out.mesh_noise = global;
    if global <= 0.0 {
        return out;
    }
    let found: Vec<Option<(u32, f64, Vec3)>> = dense
        .par_iter()
        .with_min_len(16)
        .map_init(
            || Gather::new(n),
            |g, &v| {
                let fit = g.noise_fit(geom, v as usize, anchor.reach * median, anchor)?;
                let (sigma, normal) = (fit.noise(1).min(global), fit.normal);
                let hv = h[v as usize];
                (sigma > anchor.noise_ratio * hv).then(|| {
                    let spacing = (sigma / anchor.noise_ratio).min(median).max(hv);
                    (v, spacing, normal)
                })
            },
        )
        .collect();
    for (v, spacing, normal) in found.into_iter().flatten() {
        out.spacing[v as usize] = spacing;
        out.normals.push((v, normal));
    }
    out
}

/// Step 0's decision and value from the vertex estimates `σ_v^2` (unclamped; reordered): the
/// median of `max(0, σ_v^2)^(1/2)` where the lower quartile `Q` of the `σ_v^2` exceeds
/// [`NoiseAnchor::QUARTILE_Z`] standard errors, 0 elsewhere; `None` without estimates.
///
/// The standard error of a sample `p`-quantile is `sqrt(p (1 - p) / n) / f(Q)` with `f` the
/// density there; for a normal spread of scale `s` and `p = 1/4`, `f(Q) = φ(z_{1/4}) / s`
/// with `z_{1/4} = -0.6745` and `φ(z_{1/4}) = exp(-0.6745^2 / 2) / sqrt(2 π) = 0.3178`, so the
/// error is `sqrt(3 / 16 / n) s / 0.3178 = 1.3626 s / sqrt(n)`. The scale is that of the lower
/// half, `s = (median - Q) / 0.6745`, as the upper half holds the fits that reach a singular
/// point (on the clean regular cone of 2,000 faces the median absolute deviation is 1.8 times as
/// large).
fn mesh_noise(squares: &mut [f64]) -> Option<f64> {
    let n = squares.len();
    if n == 0 {
        return None;
    }
    squares.sort_unstable_by(f64::total_cmp);
    let quartile = squares[n / 4];
    let spread = (squares[n / 2] - quartile) / 0.6745;
    let error = (3.0 / 16.0 / n as f64).sqrt() / 0.3178 * spread;
    if quartile > NoiseAnchor::QUARTILE_Z * error {
        crate::geometry::median_in_place_mapped(squares, |x| x.max(0.0).sqrt())
    } else {
        Some(0.0)
    }
}

/// Per-thread scratch of [`anchor_mesh`].
struct Gather {
    seen: super::StampSet,
    points: Vec<u32>,
    jet: Vec<JetPoint>,
    inner: Vec<JetPoint>,
    ws: IrlsWorkspace,
    irls: Irls<GemanMcClure, Mad>,
}

impl Gather {
    fn new(n: usize) -> Self {
        let mut irls = Irls::new(GemanMcClure::DEFAULT, Mad::DEFAULT);
        irls.max_iter = 30;
        irls.tol = 1e-8;
        Self {
            seen: super::StampSet::new(n),
            points: Vec::new(),
            jet: Vec::new(),
            inner: Vec::new(),
            ws: IrlsWorkspace::new(),
            irls,
        }
    }

    /// Steps 1 to 3 of the rule at vertex `v` and radius `r`: the local noise `σ_v` and the jet
    /// normal.
    fn noise_fit(
        &mut self,
        geom: &MeshGeometry<'_>,
        v: usize,
        r: f64,
        anchor: &NoiseAnchor,
    ) -> Option<Scales> {
        let pos = &geom.mesh.positions;
        let ring = &geom.topology.one_ring;
        let r2 = r * r;
        let pc = pos[v];
        // step 1: the vertices within `R`, grown over edges through vertices inside the ball
        self.seen.clear();
        self.seen.insert(v);
        self.points.clear();
        self.points.push(v as u32);
        let mut next = 0;
        while next < self.points.len() {
            let x = self.points[next] as usize;
            next += 1;
            for &y in ring.row(x) {
                let yu = y as usize;
                if self.seen.insert(yu) && (pos[yu] - pc).norm_squared() <= r2 {
                    self.points.push(y);
                }
            }
        }
        let stride = self.points.len().div_ceil(anchor.max_points.max(1)).max(1);
        // the frame: principal axes of the (thinned) points about their mean; the normal's
        // sign from the sum of their vertex normals
        let kept = || self.points.iter().step_by(stride).map(|&p| pos[p as usize]);
        let count = kept().count();
        if count < NoiseAnchor::MIN_POINTS {
            return None;
        }
        let mean = kept().fold(Vec3::zeros(), |a, p| a + p.coords) / count as f64;
        let mut cov = Matrix3::zeros();
        for p in kept() {
            let d = p.coords - mean;
            cov += d * d.transpose();
        }
        let eig = SymmetricEigen::new(cov);
        let (imin, _) = eig
            .eigenvalues
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))?;
        let mut axis: Vec3 = eig.eigenvectors.column(imin).into_owned();
        let sign: Vec3 = self
            .points
            .iter()
            .map(|&p| geom.vertex_normals[p as usize])
            .sum();
        if axis.dot(&sign) < 0.0 {
            axis = -axis;
        }
        if !(axis.norm() > 0.5 && axis.iter().all(|c| c.is_finite())) {
            return None;
        }
        let frame = Frame::from_normal(axis);
        // step 2: the jets within R and within R / 2, in units of R
        self.jet.clear();
        self.inner.clear();
        for &p in self.points.iter().step_by(stride) {
            let l = frame.local(&(pos[p as usize] - pc)) / r;
            let q = JetPoint {
                x: l.x,
                y: l.y,
                z: l.z,
            };
            self.jet.push(q);
            if l.x * l.x + l.y * l.y + l.z * l.z <= 0.25 {
                self.inner.push(q);
            }
        }
        let (outer, x) = robust_jet(&self.jet, &self.irls, &mut self.ws)?;
        let (inner, _) = robust_jet(&self.inner, &self.irls, &mut self.ws)?;
        let local = Vec3::new(-x[1], -x[2], 1.0);
        let normal = frame.u * local.x + frame.v * local.y + frame.n * local.z;
        let len = normal.norm();
        (len > 0.0 && len.is_finite()).then(|| Scales {
            outer: outer * r,
            inner: inner * r,
            normal: normal / len,
        })
    }
}

/// The two residual scales of a noise fit (length units) and its jet normal.
#[derive(Clone, Copy, Debug)]
struct Scales {
    /// `s_R`.
    outer: f64,
    /// `s_{R/2}`.
    inner: f64,
    normal: Vec3,
}

impl Scales {
    /// Step 3 before the clamp: with `s_r^2 = σ^2 + (m r^p)^2`, noise plus a misfit growing
    /// as `r^p`, `σ^2 = (4^p s_{R/2}^2 - s_R^2) / (4^p - 1)`, negative where the misfit grows
    /// faster than `r^p`.
    fn noise_squared(&self, misfit_order: i32) -> f64 {
        let w = 4f64.powi(misfit_order);
        (w * self.inner * self.inner - self.outer * self.outer) / (w - 1.0)
    }

    /// Step 3: the noise left once a misfit growing as `r^p` is removed, `max(0, σ^2)^(1/2)`.
    fn noise(&self, misfit_order: i32) -> f64 {
        self.noise_squared(misfit_order).max(0.0).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` values evenly spaced over `[c - w, c + w]`.
    fn even(n: usize, c: f64, w: f64) -> Vec<f64> {
        (0..n)
            .map(|i| c + w * (2.0 * i as f64 / (n - 1) as f64 - 1.0))
            .collect()
    }

    /// Noise at every vertex: estimates `σ^2 (1 ± 1/2)`, evenly spread (an odd count, so the
    /// median is the middle one, `σ^2`). The lower quartile `0.75 σ^2` is far beyond 3 of its
    /// standard errors (`1.3626 x (0.25 / 0.6745) σ^2 / sqrt(401) = 0.025 σ^2`): `σ_M = σ`.
    #[test]
    fn noise_at_every_vertex_is_the_median() {
        let sigma = 0.01;
        let mut v = even(401, sigma * sigma, 0.5 * sigma * sigma);
        let m = mesh_noise(&mut v).unwrap();
        assert!((m / sigma - 1.0).abs() < 1e-12, "{m}");
    }

    /// A clean mesh: 60% of the estimates are the model's error, evenly over `[-a, a]`, and 40%
    /// come from fits that reach a singular point (`0.25`, a misfit of half the spacing). The
    /// median is then one of the positive model errors (the old value of step 0), the lower
    /// quartile a negative one: `σ_M = 0`.
    #[test]
    fn a_minority_of_singular_fits_is_no_noise() {
        let a = 1e-3;
        let mut v = even(300, 0.0, a);
        v.extend(std::iter::repeat_n(0.25, 200));
        let mut roots: Vec<f64> = v.iter().map(|x| x.max(0.0).sqrt()).collect();
        let median = crate::geometry::median_in_place(&mut roots).unwrap();
        assert!(median > 0.0, "the median of the roots is {median}");
        assert_eq!(mesh_noise(&mut v), Some(0.0));
        assert_eq!(mesh_noise(&mut []), None);
    }
}
