//! Robust vertex normals: an M-estimate of the normal from the face normals around a vertex,
//! whose weights reject the faces beyond a crease (issue 25, item 1).
//!
//! **The model.** At a vertex `v`, the samples are the unit normals `m_f` of the non-degenerate
//! faces of its `k`-ring (the faces incident to `v` or to a vertex at most `k - 1` edges away;
//! `k = 2` by default), with prior weights their areas `a_f`. The normal is the location `x` in
//! R^3 that minimises
//!
//! `E(x) = sum_f a_f rho(|x - m_f| / sigma)`,
//!
//! a robust mean of the face normals (residual `r_f = |x - m_f|`, three rows `I x ~ m_f` per
//! sample in the crate's [`LinearModel`] terms), solved by the
//! crate's [`Irls`] with its loss and scale estimator (default Geman-McClure and the MAD, as the
//! curvature fit; thesis §5.2), and normalised: `n = x / |x|`. With `rho = t^2 / 2` this is the
//! area-weighted mean of the `k`-ring's face normals; a redescending loss instead gives the faces
//! of the far side of a crease, whose normals differ from the near side's by the crease's turn
//! angle `theta` (`|m - m'| = 2 sin(theta / 2)`, 0.77 at 45 degrees), weights that vanish when
//! `theta` is large against the faces' scatter `sigma`.
//!
//! **The start.** IRLS from the area-weighted mean would start half-way between the two sides
//! of a crease; it starts instead at the weighted L1 medoid of the normals of the faces incident
//! to `v`: the `m_g` minimising `sum_f a_f |m_g - m_f|` over the `k`-ring's faces. Every face
//! incident to a vertex that lies inside a planar face of a CAD model lies in that plane (its
//! three corners do), so on such a vertex the start is on the correct side, whatever the
//! crease beyond; the L1 medoid has a breakdown point of one half. On a clean planar
//! neighbourhood at least half the residuals at the start are zero, the MAD is 0 and the solver
//! stops with [`Termination::ZeroScale`], keeping the start: the exact face normal.
//!
//! This is the same robust location fit as the face-normal filter of feature-preserving
//! smoothing ([`crate::smoothing`]): both call [`fit_direction`].
//!
//! **The position jet.** By default ([`RobustNormals::with_jet`]) the vertex also fits the
//! robust osculating jet of its nearest vertices' positions (the point clouds' jet normal,
//! [`crate::geometry::point_jet`]), and takes its normal where it agrees with the face fit's
//! within the face fit's scale and within noise; elsewhere (a jet bent across a crease, a
//! crease vertex, a clean plane) the face fit's normal stays.

use rayon::prelude::*;

use super::point_jet::{self, fit_row, JetOptions};
use super::{Frame, Point3};
use super::{Topology, TriMesh, Vec3};
use crate::error::{Error, Result};
use crate::robust::{
    GemanMcClure, Irls, IrlsWorkspace, LinearModel, LinearSample, Loss, Mad, SampleSlice,
    ScaleEstimator, Termination,
};

/// One unit normal as a sample of the robust location fit: three rows `I x ~ m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalSample {
    /// The sample's unit normal `m`.
    pub normal: [f64; 3],
}

impl LinearSample<3, 3> for NormalSample {
    fn rows(&self) -> ([[f64; 3]; 3], [f64; 3]) {
        (
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            self.normal,
        )
    }
}

/// The outcome of a robust location fit of unit normals ([`fit_direction`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionFit {
    /// The fitted direction `x / |x|` (unit; zero if the fit vanished).
    pub direction: Vec3,
    /// The final scale sigma of the residuals `|x - m_f|`.
    pub sigma: f64,
    /// The share of the prior weight on samples whose loss weight is at least half the loss's
    /// weight at 0 (the inliers), in `[0, 1]`.
    pub inlier_share: f64,
    /// The number of IRLS steps.
    pub iterations: usize,
    /// How the solver ended.
    pub termination: Termination,
}

/// The weighted L1 medoid among `candidates` (indices into `samples`): the sample normal `m_g`
/// minimising `sum_f priors[f] |m_g - m_f|`. `None` when `candidates` is empty.
pub fn l1_medoid(samples: &[NormalSample], priors: &[f64], candidates: &[usize]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for &g in candidates {
        let mg = Vec3::from(samples[g].normal);
        let cost: f64 = samples
            .iter()
            .zip(priors)
            .map(|(s, &a)| a * (mg - Vec3::from(s.normal)).norm())
            .sum();
        if best.is_none_or(|(_, c)| cost < c) {
            best = Some((g, cost));
        }
    }
    best.map(|(g, _)| g)
}

/// The robust location fit of the module docs: IRLS (`irls`) of the mean of the unit normals
/// `samples` with prior weights `priors` (finite, non-negative, one per sample), started at
/// `start`, then normalised.
///
/// Errors ([`Error::InvalidParameter`]) when the lengths differ, `start` or a prior is not
/// finite, or the solver rejects its options.
///
/// ```
/// use curvest::geometry::robust_normals::{fit_direction, NormalSample};
/// use curvest::geometry::Vec3;
/// use curvest::robust::{Irls, IrlsWorkspace};
/// // Six normals of one plane, slightly scattered, and three of a plane turned by 90 degrees.
/// let mut s: Vec<NormalSample> = (0..6)
///     .map(|i| NormalSample { normal: Vec3::new(0.01 * (i as f64 - 2.5), 0.0, 1.0).normalize().into() })
///     .collect();
/// s.extend((0..3).map(|_| NormalSample { normal: [1.0, 0.0, 0.0] }));
/// let irls: Irls = Irls::default();
/// let fit = fit_direction(&irls, &s, &[1.0; 9], Vec3::z(), &mut IrlsWorkspace::new())?;
/// // The far plane is rejected: the result is the near plane's normal.
/// assert!(fit.direction.angle(&Vec3::z()) < 1e-3, "{:?}", fit);
/// # Ok::<(), curvest::Error>(())
/// ```
pub fn fit_direction<L: Loss, S: ScaleEstimator>(
    irls: &Irls<L, S>,
    samples: &[NormalSample],
    priors: &[f64],
    start: Vec3,
    ws: &mut IrlsWorkspace,
) -> Result<DirectionFit> {
    let model = SampleSlice::new(samples).with_priors(priors)?;
    let mut x = [start.x, start.y, start.z];
    let report = irls.solve(&model, &mut x, ws)?;
    let x = Vec3::from(x);
    let residuals: Vec<f64> = samples
        .iter()
        .map(|m| (x - Vec3::from(m.normal)).norm())
        .collect();
    Ok(direction_fit(irls, x, &residuals, priors, &report))
}

/// A face normal with the tangent coordinates `(u, w)` of its face's centroid relative to the
/// vertex, as a sample of the first-order fit `m_f ~ x + u_f g_u + w_f g_w` (nine parameters:
/// the normal `x` at the vertex and its two tangent derivatives `g_u`, `g_w`; three rows per
/// sample, residual `|x + u g_u + w g_w - m_f|`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldSample {
    /// The face's unit normal `m_f`.
    pub normal: [f64; 3],
    /// Tangent coordinate along the frame's first axis (scaled to order 1).
    pub u: f64,
    /// Tangent coordinate along the frame's second axis (scaled to order 1).
    pub w: f64,
}

impl LinearSample<9, 3> for FieldSample {
    fn rows(&self) -> ([[f64; 9]; 3], [f64; 3]) {
        let mut a = [[0.0; 9]; 3];
        for (k, row) in a.iter_mut().enumerate() {
            row[k] = 1.0;
            row[3 + k] = self.u;
            row[6 + k] = self.w;
        }
        (a, self.normal)
    }
}

/// The first-order robust fit of the normal field ([`FieldSample`]): IRLS of
/// `m_f ~ x + u_f g_u + w_f g_w` with prior weights `priors`, started at `x = start`,
/// `g_u = g_w = 0`; the direction is `x / |x|`, the normal at `(u, w) = (0, 0)`. A constant fit
/// ([`fit_direction`]) of a curved neighbourhood is pulled towards wherever its weights
/// concentrate (with a redescending loss, towards the start); the first-order term takes up the
/// normal's variation across the neighbourhood, so the fit is unbiased to first order on a
/// smooth surface and exact on a plane.
pub fn fit_normal_field<L: Loss, S: ScaleEstimator>(
    irls: &Irls<L, S>,
    samples: &[FieldSample],
    priors: &[f64],
    start: Vec3,
    ws: &mut IrlsWorkspace,
) -> Result<DirectionFit> {
    let model = SampleSlice::new(samples).with_priors(priors)?;
    let mut x = [start.x, start.y, start.z, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let report = irls.solve(&model, &mut x, ws)?;
    let residuals: Vec<f64> = (0..samples.len()).map(|i| model.residual(i, &x)).collect();
    Ok(direction_fit(
        irls,
        Vec3::new(x[0], x[1], x[2]),
        &residuals,
        priors,
        &report,
    ))
}

/// The [`DirectionFit`] of a solved fit: `x` normalised, the inlier share of the final
/// residuals (loss weight at least half the weight at 0, at the final scale; for a zero scale,
/// the exact fits).
fn direction_fit<L: Loss, S: ScaleEstimator>(
    irls: &Irls<L, S>,
    x: Vec3,
    residuals: &[f64],
    priors: &[f64],
    report: &crate::robust::IrlsReport,
) -> DirectionFit {
    let len = x.norm();
    let direction = if len > 0.0 && len.is_finite() {
        x / len
    } else {
        Vec3::zeros()
    };
    let w0 = irls.loss.weight(0.0);
    let sigma = report.sigma;
    let (mut inlier, mut total) = (0.0, 0.0);
    for (&r, &a) in residuals.iter().zip(priors) {
        let t = if sigma > 0.0 {
            r / sigma
        } else if r == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        total += a;
        if irls.loss.weight(t) >= 0.5 * w0 {
            inlier += a;
        }
    }
    DirectionFit {
        direction,
        sigma,
        inlier_share: if total > 0.0 { inlier / total } else { 0.0 },
        iterations: report.iterations,
        termination: report.termination,
    }
}

/// A robust vertex normal and its diagnostics ([`RobustNormals::compute`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustNormal {
    /// The unit normal (zero when the vertex has no non-degenerate face around it).
    pub normal: Vec3,
    /// The neighbourhood size of the position jet when its normal was taken (see
    /// [`RobustNormals::with_jet`]), 0 when the face fit's normal was kept.
    pub jet_k: usize,
    /// The final scale of the residuals `|x - m_f|` (0 when the fit stopped on a zero scale, as
    /// on a clean plane).
    pub sigma: f64,
    /// The share of the faces' area the fit treats as inliers ([`DirectionFit::inlier_share`]).
    pub inlier_share: f64,
    /// The number of faces in the fit.
    pub faces: usize,
    /// IRLS steps.
    pub iterations: usize,
    /// How the solver ended (`None`: no fit, the vertex has no usable face).
    pub termination: Option<Termination>,
}

impl RobustNormal {
    const NONE: Self = Self {
        normal: Vec3::new(0.0, 0.0, 0.0),
        jet_k: 0,
        sigma: 0.0,
        inlier_share: 0.0,
        faces: 0,
        iterations: 0,
        termination: None,
    };
}

/// The configuration of robust vertex normals (see the module docs): the IRLS solver (loss and
/// scale estimator) and the ring of faces.
///
/// ```
/// use curvest::geometry::robust_normals::RobustNormals;
/// use curvest::robust::Huber;
/// // Huber's loss instead of Geman-McClure, over the 3-ring's faces.
/// let n = RobustNormals::default().with_loss(Huber::DEFAULT).with_rings(3)?;
/// assert_eq!(n.rings(), 3);
/// # Ok::<(), curvest::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct RobustNormals<L = GemanMcClure, S = Mad> {
    irls: Irls<L, S>,
    rings: usize,
    first_order: bool,
    jet: Option<JetOptions>,
}

/// The default ring of faces: the 2-ring (faces incident to the vertex's one-ring).
pub const DEFAULT_RINGS: usize = 2;

impl Default for RobustNormals {
    /// Geman-McClure, the MAD, the thesis's IRLS settings, the 2-ring's faces, the position
    /// jet's check ([`mesh_jet_options`]).
    fn default() -> Self {
        Self {
            irls: Irls::default(),
            rings: DEFAULT_RINGS,
            first_order: true,
            jet: Some(mesh_jet_options()),
        }
    }
}

impl<L: Loss, S: ScaleEstimator> RobustNormals<L, S> {
    /// Replace the loss.
    pub fn with_loss<L2: Loss>(self, loss: L2) -> RobustNormals<L2, S> {
        RobustNormals {
            irls: self.irls.with_loss(loss),
            rings: self.rings,
            first_order: self.first_order,
            jet: self.jet,
        }
    }

    /// Replace the whole solver (loss, scale and options; validated when it runs).
    pub fn with_irls<L2: Loss, S2: ScaleEstimator>(
        self,
        irls: Irls<L2, S2>,
    ) -> Result<RobustNormals<L2, S2>> {
        irls.validate()?;
        Ok(RobustNormals {
            irls,
            rings: self.rings,
            first_order: self.first_order,
            jet: self.jet,
        })
    }

    /// The ring of faces: the faces incident to a vertex at most `rings - 1` edges from the
    /// centre (1: the incident faces; 2, the default: those of the one-ring too). 1 to 4.
    pub fn with_rings(mut self, rings: usize) -> Result<Self> {
        if !(1..=4).contains(&rings) {
            return Err(Error::InvalidParameter {
                name: "rings",
                reason: format!("must be 1 to 4, got {rings}"),
            });
        }
        self.rings = rings;
        Ok(self)
    }

    /// Fit the normal field to first order ([`fit_normal_field`], the default) or as a constant
    /// ([`fit_direction`]).
    pub fn with_first_order(mut self, on: bool) -> Self {
        self.first_order = on;
        self
    }

    /// The position jet (`None`: the face fit alone). With `Some(options)`, each vertex also
    /// fits the robust jet of the positions of its nearest vertices on the mesh
    /// ([`crate::geometry::point_jet`], the point clouds' jet normal; the neighbours are the
    /// `options.max_k()` vertices nearest in space among those of its graph ball, the rings
    /// that hold them and one more) and takes the jet's normal where its angle `d` to the face
    /// fit's normal passes two tests, `d < sigma` and `d < HYBRID_FACTOR s / l`:
    /// - `sigma` is the face fit's robust scale of the residuals `|x - m_f|` (chords between
    ///   unit normals, so angles for small ones): the jet must lie within the scatter of the
    ///   faces the face fit accepted. The test is strict, so a clean planar neighbourhood
    ///   (`sigma = 0`) keeps the face fit's exact normal.
    /// - `s` is the jet's residual scale ([`JetNormal::scale`](point_jet::JetNormal::scale))
    ///   and `l` the RMS length of the vertex's edges: [`HYBRID_FACTOR`](super::normals::HYBRID_FACTOR)
    ///   `s / l` is the 99.7% quantile of the angle between two normals that differ by noise
    ///   alone (its derivation is there). Where a crease runs through the vertex the face fit's
    ///   `sigma` measures the turn, not the noise, and this test is the one that holds.
    ///
    /// Why: a jet of the positions uses every vertex of its neighbourhood, where a mean of the
    /// face normals depends only on the neighbourhood's boundary (the faces' vector areas sum
    /// to the area vector of the boundary loop), so under noise its normal is several times
    /// tighter (mean angle error 0.11-0.12x the area-weighted normal's at 1-10% noise on the
    /// flat faces of the chamfered box and the cube, against the face fit's 0.64-0.66x;
    /// docs/denoising.md). The face fit, started on the vertex's incident faces, is on the
    /// vertex's side of a crease, where the jet can bend across it; the tests keep the jet
    /// where the two agree and the face fit elsewhere (measured, `d < t sigma` alone, rings 1-3
    /// of both shapes at 10% noise: `t = 0.5` 0.31-0.34x area-weighted, `t = 1` 0.34-0.37x,
    /// `t = 2` 0.50-0.53x; in the flat regions 0.15x, 0.11x and 0.11x; `t = 1` is the round
    /// middle). The noise test leaves these figures as they are and cuts the default
    /// curvature fit's error at ring 2 of a crease, where the crease vertices' own normals
    /// enter the fit, by 4 to 6 times at 1% noise (docs/denoising.md).
    pub fn with_jet(mut self, jet: Option<JetOptions>) -> Result<Self> {
        if let Some(o) = &jet {
            o.validate()?;
        }
        self.jet = jet;
        Ok(self)
    }

    /// The position jet's options (`None`: the face fit alone).
    pub fn jet(&self) -> Option<&JetOptions> {
        self.jet.as_ref()
    }

    /// The ring of faces.
    pub fn rings(&self) -> usize {
        self.rings
    }

    /// The solver.
    pub fn irls(&self) -> &Irls<L, S> {
        &self.irls
    }

    /// The robust normal of every vertex of `mesh` (in vertex order), computed in parallel
    /// (each vertex gathers its own faces; the result does not depend on the thread count).
    ///
    /// Errors only when the solver's options are invalid.
    pub fn compute(&self, mesh: &TriMesh, topology: &Topology) -> Result<Vec<RobustNormal>> {
        self.irls.validate()?;
        let normals = super::mesh::face_normals(mesh);
        let areas = super::mesh::face_areas(mesh);
        let centroids: Vec<Point3> = (0..mesh.face_count())
            .map(|f| {
                let p = mesh.corners(f);
                Point3::from((p[0].coords + p[1].coords + p[2].coords) / 3.0)
            })
            .collect();
        let faces = Faces {
            normals: &normals,
            areas: &areas,
            centroids: &centroids,
        };
        let nv = mesh.vertex_count();
        (0..nv)
            .into_par_iter()
            .map_init(
                || Scratch::new(nv, mesh.face_count()),
                |s, v| {
                    let fit = self.at_vertex(topology, &mesh.positions[v], &faces, v, s)?;
                    Ok(match &self.jet {
                        Some(o) if fit.normal != Vec3::zeros() => {
                            self.checked_jet(mesh, topology, o, v, fit, s)
                        }
                        _ => fit,
                    })
                },
            )
            .collect()
    }

    /// The position jet at `v` (see [`RobustNormals::with_jet`]) in place of the face fit
    /// `fit` where they agree.
    fn checked_jet(
        &self,
        mesh: &TriMesh,
        topology: &Topology,
        options: &JetOptions,
        v: usize,
        fit: RobustNormal,
        s: &mut Scratch,
    ) -> RobustNormal {
        let kmax = options.max_k();
        // The graph ball: rings are added until it holds `kmax` vertices, then one more, so
        // that the `kmax` nearest in space are among its vertices on any fair tessellation.
        s.stamp += 1;
        let stamp = s.stamp;
        let ball = &mut s.ring;
        ball.clear();
        ball.push(v as u32);
        s.vertex_mark[v] = stamp;
        let (mut start, mut extra) = (0, 1);
        while start < ball.len() {
            let end = ball.len();
            for i in start..end {
                for &y in topology.one_ring.row(ball[i] as usize) {
                    if s.vertex_mark[y as usize] != stamp {
                        s.vertex_mark[y as usize] = stamp;
                        ball.push(y);
                    }
                }
            }
            start = end;
            if ball.len() >= kmax {
                if extra == 0 {
                    break;
                }
                extra -= 1;
            }
        }
        let p = &mesh.positions;
        let centre = p[v];
        let jet = &mut s.jet;
        jet.hits.clear();
        jet.hits.extend(
            ball.iter()
                .map(|&u| (u, (p[u as usize] - centre).norm_squared())),
        );
        // The vertex first, then by distance (index on a tie: the same row for any order of
        // the graph's traversal).
        jet.hits[1..].sort_unstable_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        jet.hits.truncate(kmax);
        jet.row.clear();
        jet.row.extend(jet.hits.iter().map(|h| h.0));
        let row = std::mem::take(&mut jet.row);
        let j = if row.len() >= kmax {
            fit_row(p, &row, options, jet)
        } else {
            // A small component: the ladder's sizes it can fill.
            let Some(o) = options.within(row.len()) else {
                s.jet.row = row;
                return fit;
            };
            fit_row(p, &row, &o, jet)
        };
        s.jet.row = row;
        let n = if j.normal.dot(&fit.normal) < 0.0 {
            -j.normal
        } else {
            j.normal
        };
        let l = super::normals::rms_edge_length(p, topology.one_ring.row(v), v);
        // The two bounds of `with_jet`; strict, so that a zero scale keeps the face fit.
        let bound = fit.sigma.min(super::normals::HYBRID_FACTOR * j.scale / l);
        let agree = n.dot(&fit.normal).clamp(-1.0, 1.0).acos() < bound;
        if j.normal == Vec3::zeros() || !agree {
            return fit;
        }
        RobustNormal {
            normal: n,
            jet_k: j.k,
            ..fit
        }
    }

    fn at_vertex(
        &self,
        topology: &Topology,
        at: &Point3,
        faces: &Faces<'_>,
        v: usize,
        s: &mut Scratch,
    ) -> Result<RobustNormal> {
        let (normals, areas) = (faces.normals, faces.areas);
        s.stamp += 1;
        let stamp = s.stamp;
        let usable =
            |f: usize| areas[f] > 0.0 && areas[f].is_finite() && normals[f] != Vec3::zeros();
        topology.k_ring_into(
            v as u32,
            self.rings - 1,
            &mut s.vertex_mark,
            stamp,
            &mut s.ring,
        );
        s.samples.clear();
        s.priors.clear();
        s.incident.clear();
        s.faces.clear();
        for &f in topology.vertex_faces.row(v) {
            let f = f as usize;
            if usable(f) && s.face_mark[f] != stamp {
                s.face_mark[f] = stamp;
                s.incident.push(s.samples.len());
                s.samples.push(NormalSample {
                    normal: normals[f].into(),
                });
                s.priors.push(areas[f]);
                s.faces.push(f);
            }
        }
        for &u in &s.ring {
            for &f in topology.vertex_faces.row(u as usize) {
                let f = f as usize;
                if usable(f) && s.face_mark[f] != stamp {
                    s.face_mark[f] = stamp;
                    s.samples.push(NormalSample {
                        normal: normals[f].into(),
                    });
                    s.priors.push(areas[f]);
                    s.faces.push(f);
                }
            }
        }
        let Some(g) = l1_medoid(&s.samples, &s.priors, &s.incident) else {
            return Ok(RobustNormal::NONE);
        };
        let start = Vec3::from(s.samples[g].normal);
        let fit = if self.first_order {
            // Tangent coordinates of the centroids in the start's frame, scaled by their RMS
            // distance from the vertex (the conditioning; the normal does not depend on it).
            let frame = Frame::from_normal(start);
            s.field.clear();
            let mut ss = 0.0;
            for (&f, m) in s.faces.iter().zip(&s.samples) {
                let d = faces.centroids[f] - at;
                let (u, w) = (d.dot(&frame.u), d.dot(&frame.v));
                ss += u * u + w * w;
                s.field.push(FieldSample {
                    normal: m.normal,
                    u,
                    w,
                });
            }
            let scale = (ss / s.field.len() as f64).sqrt();
            if scale > 0.0 && scale.is_finite() {
                for x in &mut s.field {
                    x.u /= scale;
                    x.w /= scale;
                }
            }
            fit_normal_field(&self.irls, &s.field, &s.priors, start, &mut s.ws)?
        } else {
            fit_direction(&self.irls, &s.samples, &s.priors, start, &mut s.ws)?
        };
        Ok(RobustNormal {
            normal: fit.direction,
            jet_k: 0,
            sigma: fit.sigma,
            inlier_share: fit.inlier_share,
            faces: s.samples.len(),
            iterations: fit.iterations,
            termination: Some(fit.termination),
        })
    }
}

/// The options of [`RobustNormals`]' default position jet: the point clouds' defaults
/// ([`JetOptions::default`]: degree 2, `Γ = 4`) on the ladder [`MESH_JET_LADDER`], without
/// the outlier test (a mesh's vertices are its surface; with the test, 10% noise flagged 39
/// of the 11,415 flat vertices of five noisy chamfered boxes, whose jets are then lost).
/// Degree 3 was measured worse under noise (flat regions 0.44-0.47x area-weighted
/// against 0.11-0.12x, docs/denoising.md).
pub fn mesh_jet_options() -> JetOptions {
    JetOptions {
        ladder: MESH_JET_LADDER.to_vec(),
        outlier_threshold: f64::INFINITY,
        ..JetOptions::default()
    }
}

/// The neighbourhood sizes of the mesh's position jet: 20, 35, 60, 100 nearest vertices, the
/// first four of the clouds' [`DEFAULT_JET_LADDER`](point_jet::DEFAULT_JET_LADDER). The
/// robust normals' figures in docs/denoising.md are measured on it; the clouds' larger sizes
/// were not measured on meshes, whose tiles bound a normal's reach by the graph ball of the
/// 100 nearest.
pub const MESH_JET_LADDER: [usize; 4] = [20, 35, 60, 100];

/// Per-thread working memory of [`RobustNormals::compute`].
struct Scratch {
    vertex_mark: Vec<u32>,
    face_mark: Vec<u32>,
    stamp: u32,
    ring: Vec<u32>,
    samples: Vec<NormalSample>,
    priors: Vec<f64>,
    incident: Vec<usize>,
    faces: Vec<usize>,
    field: Vec<FieldSample>,
    ws: IrlsWorkspace,
    jet: point_jet::Scratch,
}

/// The per-face data [`RobustNormals::compute`] reads.
struct Faces<'a> {
    normals: &'a [Vec3],
    areas: &'a [f64],
    centroids: &'a [Point3],
}

impl Scratch {
    fn new(nv: usize, nf: usize) -> Self {
        Self {
            vertex_mark: vec![0; nv],
            face_mark: vec![0; nf],
            stamp: 0,
            ring: Vec::new(),
            samples: Vec::new(),
            priors: Vec::new(),
            incident: Vec::new(),
            faces: Vec::new(),
            field: Vec::new(),
            ws: IrlsWorkspace::new(),
            jet: point_jet::Scratch::default(),
        }
    }
}

/// The unit robust normals of [`RobustNormals::default`] (zero where a vertex has no usable
/// face): the `Robust` of [`NormalWeighting`](super::NormalWeighting).
pub fn robust_normals(mesh: &TriMesh, topology: &Topology) -> Vec<Vec3> {
    match RobustNormals::default().compute(mesh, topology) {
        Ok(v) => v.into_iter().map(|r| r.normal).collect(),
        // The default options are valid; keep the no-panic contract all the same.
        Err(_) => vec![Vec3::zeros(); mesh.vertex_count()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::normals::{vertex_normals, NormalWeighting};
    use crate::robust::LeastSquares;
    use crate::synthetic::{CappedCylinder, ChamferedBox, CylinderPart, Noise};

    fn angle(a: &Vec3, b: &Vec3) -> f64 {
        a.dot(b).clamp(-1.0, 1.0).acos()
    }

    #[test]
    fn strategies_are_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<RobustNormals>();
        check::<RobustNormals<crate::robust::LossKind>>();
    }

    /// On a clean CAD shape every vertex inside a planar face gets its face's normal exactly:
    /// the start (the medoid of the incident faces, which all lie in the plane) is exact, at
    /// least half the residuals are 0, the MAD is 0 and the solver keeps the start.
    #[test]
    fn exact_inside_the_faces_of_clean_cad_shapes() {
        let b = ChamferedBox::new(12, 10, 8, 3, 1.0)
            .unwrap()
            .mesh()
            .unwrap();
        let n = robust_normals(&b.synthetic.mesh, &Topology::new(&b.synthetic.mesh));
        for v in (0..b.vertex_count()).filter(|&v| b.ring[v] > 0) {
            assert!(
                (n[v] - b.synthetic.normals[v]).norm() < 1e-12,
                "box vertex {v}"
            );
        }
        let c = CappedCylinder::default().mesh().unwrap();
        let n = robust_normals(&c.synthetic.mesh, &Topology::new(&c.synthetic.mesh));
        for (v, nv) in n.iter().enumerate() {
            if matches!(c.part[v], CylinderPart::Top | CylinderPart::Bottom) {
                assert!(
                    (nv - c.synthetic.normals[v]).norm() < 1e-12,
                    "cap vertex {v}"
                );
            }
        }
    }

    /// With least squares the constant fit is the area-weighted mean of the ring's face normals, in
    /// closed form (one weighted solve; agreement to rounding).
    #[test]
    fn least_squares_is_the_area_weighted_mean_of_the_ring() {
        let (m, _) = ChamferedBox::new(6, 5, 4, 2, 1.0)
            .unwrap()
            .mesh()
            .unwrap()
            .with_noise(&Noise::new(0.05, 3).unwrap())
            .unwrap();
        let mesh = &m.synthetic.mesh;
        let t = Topology::new(mesh);
        let fits = RobustNormals::default()
            .with_loss(LeastSquares)
            .with_first_order(false)
            .with_jet(None)
            .unwrap()
            .compute(mesh, &t)
            .unwrap();
        let (fnorm, area) = (
            crate::geometry::normals::face_normals(mesh),
            crate::geometry::normals::face_areas(mesh),
        );
        for (v, fit) in fits.iter().enumerate() {
            let mut faces: Vec<u32> = t.vertex_faces.row(v).to_vec();
            for &u in t.one_ring.row(v) {
                faces.extend_from_slice(t.vertex_faces.row(u as usize));
            }
            faces.sort_unstable();
            faces.dedup();
            let s: Vec3 = faces
                .iter()
                .map(|&f| fnorm[f as usize] * area[f as usize])
                .sum();
            assert!((fit.normal - s.normalize()).norm() < 1e-12, "vertex {v}");
            assert_eq!(fit.faces, faces.len());
        }
    }

    /// Mean angle errors (area-weighted, robust) over the vertices of `ring` in `rings`.
    fn errors(
        m: &crate::synthetic::CreaseMesh,
        rings: std::ops::RangeInclusive<usize>,
    ) -> (f64, f64) {
        let mesh = &m.synthetic.mesh;
        let (a, r) = (
            vertex_normals(mesh, NormalWeighting::Area),
            vertex_normals(mesh, NormalWeighting::Robust),
        );
        let vs: Vec<usize> = (0..mesh.vertex_count())
            .filter(|&v| rings.contains(&m.ring[v]))
            .collect();
        let mean = |n: &[Vec3]| {
            vs.iter()
                .map(|&v| angle(&n[v], &m.synthetic.normals[v]))
                .sum::<f64>()
                / vs.len() as f64
        };
        (mean(&a), mean(&r))
    }

    /// The issue's goal on the chamfered box at 1%, 5% and 10% noise: the robust normals' mean
    /// error at most half the area-weighted one near the creases (rings 1 to 3, the region of
    /// docs/denoising.md) and inside the faces (ring 4 and beyond). Where the position jet is taken its normal is a
    /// least-squares gradient over at least the 20 nearest vertices: on a regular grid of
    /// spacing `l` the 18 of its 2-ring have, per axis, `sum_i x_i^2 = 24 l^2` (half of
    /// `6 x 1 + 6 x 3 + 6 x 4 = 48` squared spacings), so a normal displacement of deviation
    /// `sigma` tilts it by `sigma / (sqrt 24 l)` per component, against `sigma / (sqrt 3 l)`
    /// for the area-weighted normal of the six incident faces (see
    /// [`HYBRID_FACTOR`](super::super::normals::HYBRID_FACTOR)): a ratio of `sqrt(1 / 8) =
    /// 0.35` in the errors' means, which the larger sizes of the ladder only lower. Where the
    /// face fit is kept (a bent jet beside a crease) the ratio is about 0.7 (docs/denoising.md);
    /// the far side's faces, about a third of the 2-ring, and the far side's vertices, up to
    /// half of a jet's, would tilt either by degrees if they were not rejected.
    #[test]
    fn half_the_area_weighted_error_beside_creases_and_inside_faces() {
        let clean = ChamferedBox::new(16, 14, 12, 5, 1.0)
            .unwrap()
            .mesh()
            .unwrap();
        for level in [0.01, 0.05, 0.10] {
            let (m, _) = clean.with_noise(&Noise::new(level, 1).unwrap()).unwrap();
            let (a, r) = errors(&m, 1..=3);
            assert!(
                r <= 0.5 * a,
                "{level}: near the creases robust {r} area {a}"
            );
            let (a, r) = errors(&m, 4..=usize::MAX - 1);
            assert!(
                r <= 0.5 * a,
                "{level}: inside the faces robust {r} area {a}"
            );
        }
    }

    /// A smooth surface under noise: the torus (c = 2, a = 1) on a 64 x 32 grid at 5% noise.
    /// The area-weighted normal's error is noise only (its discretisation error is under 0.1
    /// degree on a regular grid); the robust fit averages about four times as many faces, which
    /// halves the noise's part, and adds the second-order variation of the normal over a
    /// 2-ring, which the first-order model leaves (0.23 degrees on the clean 96 x 48 torus,
    /// growing as the square of the spacing: about 0.5 degrees here), against an area-weighted
    /// error of about 2 degrees. No worse than area weighting is the issue's line.
    #[test]
    fn no_worse_than_area_weighted_on_a_noisy_torus() {
        let clean =
            crate::synthetic::regular_grid(&crate::synthetic::Torus::default(), 64, 32).unwrap();
        let (m, _) = clean.with_noise(&Noise::new(0.05, 1).unwrap()).unwrap();
        let mean = |w| {
            let n = vertex_normals(&m.mesh, w);
            n.iter()
                .zip(&m.normals)
                .map(|(a, b)| angle(a, b))
                .sum::<f64>()
                / n.len() as f64
        };
        let (a, r) = (mean(NormalWeighting::Area), mean(NormalWeighting::Robust));
        assert!(r <= a, "robust {r} area {a}");
    }

    #[test]
    fn rings_are_validated() {
        assert!(RobustNormals::default().with_rings(0).is_err());
        assert!(RobustNormals::default().with_rings(5).is_err());
        assert_eq!(RobustNormals::default().with_rings(1).unwrap().rings(), 1);
    }
}
