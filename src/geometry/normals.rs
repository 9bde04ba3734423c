//! Face and vertex normals, face areas.

pub use super::mesh::{face_areas, face_normals};
use super::{TriMesh, Vec3};

/// How vertex normals are computed: a weighted sum of the incident face normals, or a fit.
///
/// With `e1`, `e2` the two edges of a face leaving the vertex and `f = e1 x e2` (twice the area
/// times the unit face normal), the vertex normal is the normalised sum over incident faces of:
/// * `Area`: `f` (area weighting; stable under noise, DESIGN.md §1, and the default until
///   the hybrid normals replaced it);
/// * `Max`: `f / (|e1|^2 |e2|^2)` (N. Max, "Weights for computing vertex normals from facet
///   normals", JGT 1999; exact for meshes inscribed in a sphere, used by the thesis §4.1 and by
///   Rusinkiewicz 2004);
/// * `Angle`: `theta * f / |f|` with `theta` the face's angle at the vertex (Thürmer and
///   Wüthrich 1998);
/// * `Uniform`: `f / |f|`.
///
/// `Jet` is not a weighting of the face normals but a fit ([`jet_normals`]): the normal of the
/// least-squares cubic height function over the vertex's 2-ring (an osculating jet of degree 3,
/// F. Cazals and M. Pouget, "Estimating differential quantities using polynomial fitting of
/// osculating jets", CAGD 22(2), 2005), accurate to `O(h^3)` on any tessellation, where the
/// face weightings are only first order on irregular ones. Measured (docs/accuracy.md, "Fitted
/// vertex normals"): the better choice on noise-free smooth meshes, worse near creases and under
/// noise. `Hybrid` (the default) takes the jet where the area-weighted normal differs
/// from it by more than noise explains, and blends the two near that threshold
/// ([`hybrid_normals`]). `Robust` is the robust jet of the nearest vertices' positions where
/// it agrees with a robust fit of the 2-ring's face normals whose weights reject the faces
/// beyond a crease, and that fit elsewhere ([`super::robust_normals`]; issue 25).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum NormalWeighting {
    /// Area weighting.
    Area,
    /// Max's 1999 weighting.
    Max,
    /// Incident-angle weighting.
    Angle,
    /// Every face counts the same.
    Uniform,
    /// The normal of a cubic height fit over the 2-ring ([`jet_normals`]).
    Jet,
    /// The jet's normal where the area-weighted one differs from it by more than noise
    /// explains, the area-weighted normal elsewhere, blended near the threshold
    /// ([`hybrid_normals`]); the default
    /// (docs/accuracy.md, "Fitted vertex normals").
    #[default]
    Hybrid,
    /// A first-order M-estimate (IRLS, Geman-McClure, MAD) of the normal field from the 2-ring's
    /// face normals, started at the L1 medoid of the incident faces' normals, which rejects the
    /// faces beyond a crease; replaced by the normal of the robust jet of the nearest vertices'
    /// positions where the two agree within the fit's scale and within noise
    /// ([`super::robust_normals::robust_normals`], [`super::robust_normals::RobustNormals::with_jet`]).
    Robust,
}

impl NormalWeighting {
    /// All weightings, for tests and option parsing.
    pub const ALL: [NormalWeighting; 7] = [
        Self::Area,
        Self::Max,
        Self::Angle,
        Self::Uniform,
        Self::Jet,
        Self::Hybrid,
        Self::Robust,
    ];

    /// Whether the normals are fitted (`Jet`, `Hybrid`, `Robust`: they need the mesh's rings)
    /// rather than a weighted sum of the face normals.
    pub fn is_fitted(self) -> bool {
        matches!(self, Self::Jet | Self::Hybrid | Self::Robust)
    }

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Area => "area",
            Self::Max => "max",
            Self::Angle => "angle",
            Self::Uniform => "uniform",
            Self::Jet => "jet",
            Self::Hybrid => "hybrid",
            Self::Robust => "robust",
        }
    }
}

/// Per-vertex unit normals with the given weighting.
///
/// A vertex with no non-degenerate incident face, or whose weighted sum vanishes, gets the zero
/// vector; callers treat it as "no normal" (such a vertex cannot be estimated).
///
/// ```
/// use curvest::geometry::{normals::{vertex_normals, NormalWeighting}, Point3, TriMesh};
/// let m = TriMesh::new(
///     vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.)],
///     vec![[0, 1, 2]],
/// ).unwrap();
/// let n = vertex_normals(&m, NormalWeighting::Area);
/// assert!((n[0].z - 1.0).abs() < 1e-15);
/// ```
pub fn vertex_normals(mesh: &TriMesh, weighting: NormalWeighting) -> Vec<Vec3> {
    if weighting.is_fitted() {
        return vertex_normals_with(mesh, &super::Topology::new(mesh), weighting);
    }
    face_weighted_normals(mesh, weighting)
}

/// [`vertex_normals`] with the mesh's topology already built (the fitted kinds need its
/// rings; the face weightings ignore it).
pub fn vertex_normals_with(
    mesh: &TriMesh,
    topology: &super::Topology,
    weighting: NormalWeighting,
) -> Vec<Vec3> {
    match weighting {
        NormalWeighting::Jet => jet_normals(
            mesh,
            topology,
            &face_weighted_normals(mesh, NormalWeighting::Area),
        ),
        NormalWeighting::Hybrid => hybrid_normals(
            mesh,
            topology,
            &face_weighted_normals(mesh, NormalWeighting::Area),
        ),
        NormalWeighting::Robust => super::robust_normals::robust_normals(mesh, topology),
        _ => face_weighted_normals(mesh, weighting),
    }
}

/// The normalised weighted sum of the incident face normals ([`NormalWeighting`]'s face
/// weightings; a fitted kind must not reach it).
fn face_weighted_normals(mesh: &TriMesh, weighting: NormalWeighting) -> Vec<Vec3> {
    let mut acc = vec![Vec3::zeros(); mesh.vertex_count()];
    for f in 0..mesh.face_count() {
        let t = mesh.triangles[f];
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            continue;
        }
        let p = mesh.corners(f);
        let cross = (p[1] - p[0]).cross(&(p[2] - p[0]));
        let len = cross.norm();
        if !(len > 0.0 && len.is_finite()) {
            continue;
        }
        for k in 0..3 {
            let e1 = p[(k + 1) % 3] - p[k];
            let e2 = p[(k + 2) % 3] - p[k];
            let w = match weighting {
                NormalWeighting::Area => 1.0,
                NormalWeighting::Max => 1.0 / (e1.norm_squared() * e2.norm_squared()),
                NormalWeighting::Angle => {
                    let c = e1.dot(&e2);
                    let s = e1.cross(&e2).norm();
                    s.atan2(c) / len
                }
                NormalWeighting::Uniform => 1.0 / len,
                NormalWeighting::Jet | NormalWeighting::Hybrid | NormalWeighting::Robust => {
                    unreachable!("fitted kinds go through vertex_normals_with")
                }
            };
            if w.is_finite() {
                acc[t[k] as usize] += cross * w;
            }
        }
    }
    for n in &mut acc {
        let l = n.norm();
        *n = if l > 0.0 && l.is_finite() {
            *n / l
        } else {
            Vec3::zeros()
        };
    }
    acc
}

/// The fewest points (the vertex included) a jet fit takes: the 10 unknowns plus 4, so that the
/// residual has some freedom; a 2-ring with fewer is widened to the 3-ring.
pub const JET_MIN_POINTS: usize = 14;

/// The most points a jet fit ([`jet_normals`]) takes: a vertex whose 2-ring (or 3-ring) holds
/// more keeps its starting normal. A regular mesh's 3-ring has 37 points; only a vertex beside
/// one of very high valence (the hub of a fan of thousands of triangles) reaches this, where
/// a fit over every point of the hub's ring would make the pass quadratic in the valence.
pub const JET_MAX_POINTS: usize = 1024;

/// Vertex normals of cubic height fits (the `Jet` of [`NormalWeighting`]).
///
/// At vertex `v`, in the frame `(u, w, n)` of its starting normal `n = start[v]`, the points
/// `q` of its 2-ring (the 3-ring when the 2-ring holds fewer than [`JET_MIN_POINTS`], `v`
/// itself included) give `x = (q - v).u`, `y = (q - v).w`, `z = (q - v).n`, scaled by their
/// RMS distance `s` to `v` (for the conditioning), and the least-squares fit
/// `z = D x + E y + F + A x^2 + B x y + C y^2 + G x^3 + H x^2 y + I x y^2 + J y^3`; the
/// surface's normal at the vertex is `(n - D u - E w) / |n - D u - E w|` (the height's
/// gradient does not change with the scale). The fit is done again once in the frame of that
/// normal, where the height's slope is small (Cazals and Pouget 2005: a degree-3 jet's normal
/// is exact to `O(h^3)` on a smooth surface sampled at spacing `h`, whatever the tessellation).
///
/// A vertex keeps `start[v]` when it is zero, when fewer than [`JET_MIN_POINTS`] points are
/// within 3 rings, when more than [`JET_MAX_POINTS`] are within the rings it needs, or when the normal equations are not positive definite (points on a line or
/// a conic of the plane). Creases: the cubic cannot follow a normal jump, so near a sharp edge
/// these normals turn towards the other side (measured on the chamfered box in
/// docs/accuracy.md); noise: the fits of neighbouring vertices share most of their points, so
/// their errors are correlated.
pub fn jet_normals(mesh: &TriMesh, topology: &super::Topology, start: &[Vec3]) -> Vec<Vec3> {
    jet_fits(mesh, topology, start)
        .into_iter()
        .zip(start)
        .map(|(fit, &s0)| fit.map_or(s0, |f| f.normal))
        .collect()
}

/// A vertex's cubic height fit ([`jet_normals`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JetFit {
    /// The fitted unit normal.
    pub normal: Vec3,
    /// The residual standard deviation of the heights, `sqrt(RSS / (n - 10))` over the `n`
    /// points of the fit, in the mesh's length unit: on a smooth noise-free surface the
    /// cubic's misfit (`O(h^4)`), under noise about the standard deviation of the points'
    /// displacement along the normal, and large where the fit spans a crease.
    pub height_sd: f64,
}

/// The cubic height fit of every vertex ([`jet_normals`]); `None` where the vertex keeps its
/// starting normal.
pub fn jet_fits(mesh: &TriMesh, topology: &super::Topology, start: &[Vec3]) -> Vec<Option<JetFit>> {
    use rayon::prelude::*;
    let p = &mesh.positions;
    let n = start.len().min(p.len()).min(topology.vertex_count());
    let mut out: Vec<Option<JetFit>> = (0..n)
        .into_par_iter()
        .with_min_len(256)
        .map_init(
            || (Vec::new(), JetRows::new()),
            |(ring, rows), v| {
                if start[v] == Vec3::zeros() {
                    return None;
                }
                for rings in [2, 3] {
                    if !topology
                        .one_ring
                        .rings_into_capped(v as u32, rings, JET_MAX_POINTS, ring)
                    {
                        return None;
                    }
                    if ring.len() >= JET_MIN_POINTS {
                        break;
                    }
                }
                if ring.len() < JET_MIN_POINTS {
                    return None;
                }
                let first = jet_fit_in_frame(p, v, ring, start[v], rows)?;
                jet_fit_in_frame(p, v, ring, first.normal, rows)
            },
        )
        .collect();
    out.resize(start.len(), None);
    out
}

/// The per-thread scratch of [`jet_fits`]: each ring point's basis row and scaled height.
type JetRows = Vec<(nalgebra::SVector<f64, 10>, f64)>;

/// One cubic height fit of [`jet_normals`] at `v` over `ring`, in the frame of `normal`; `None`
/// when the normal equations are not positive definite or the result is not finite.
///
/// Each point's basis row is formed once, into `rows`, and read by both the normal equations
/// and the residuals; the normal equations accumulate only their lower triangle (the upper is
/// its mirror, `r_i r_j = r_j r_i` exactly), in the points' order.
fn jet_fit_in_frame(
    p: &[super::Point3],
    v: usize,
    ring: &[u32],
    normal: Vec3,
    rows: &mut JetRows,
) -> Option<JetFit> {
    let f = super::Frame::from_normal(normal);
    rows.clear();
    let mut s2 = 0.0;
    for &q in ring {
        let d: Vec3 = p[q as usize] - p[v];
        let (x, y, z) = (d.dot(&f.u), d.dot(&f.v), d.dot(&f.n));
        s2 += x * x + y * y;
        // (x, y) and z for now; scaled and expanded below, once the scale is known
        let mut r = nalgebra::SVector::<f64, 10>::zeros();
        (r[0], r[1]) = (x, y);
        rows.push((r, z));
    }
    let s2 = s2 / ring.len() as f64;
    if !(s2 > 0.0 && s2.is_finite()) {
        return None;
    }
    let scale = s2.sqrt();
    let inv = 1.0 / scale;
    let mut lower = [0.0f64; 55];
    let mut atb = nalgebra::SVector::<f64, 10>::zeros();
    for (r, z) in rows.iter_mut() {
        let (x, y) = (r[0] * inv, r[1] * inv);
        *r = nalgebra::SVector::<f64, 10>::from([
            x,
            y,
            1.0,
            x * x,
            x * y,
            y * y,
            x * x * x,
            x * x * y,
            x * y * y,
            y * y * y,
        ]);
        *z *= inv;
        let mut k = 0;
        for i in 0..10 {
            for j in 0..=i {
                lower[k] += r[i] * r[j];
                k += 1;
            }
        }
        for i in 0..10 {
            atb[i] += r[i] * *z;
        }
    }
    let mut ata = nalgebra::SMatrix::<f64, 10, 10>::zeros();
    let mut k = 0;
    for i in 0..10 {
        for j in 0..=i {
            ata[(i, j)] = lower[k];
            ata[(j, i)] = lower[k];
            k += 1;
        }
    }
    let sol = ata.cholesky()?.solve(&atb);
    let rss: f64 = rows.iter().map(|(r, z)| (z - r.dot(&sol)).powi(2)).sum();
    let height_sd = scale * (rss / (ring.len() - 10) as f64).sqrt();
    let m = f.n - f.u * sol[0] - f.v * sol[1];
    let len = m.norm();
    (len > 0.0 && len.is_finite() && height_sd.is_finite()).then(|| JetFit {
        normal: m / len,
        height_sd,
    })
}

/// The factor of [`hybrid_normals`]' test: the jet replaces the area-weighted normal where the
/// angle between them exceeds `HYBRID_FACTOR x height_sd / l` (radians; `l` the RMS length of
/// the vertex's edges), the 99.7% quantile of that angle under noise alone. Derivation: a
/// displacement of standard deviation `sigma` along the normal at each of the `k` neighbours of
/// a regular fan of arm `l` tilts the area-weighted normal by `sum_i z_i (cos t_i, sin t_i) /
/// (k l / 2)` in the tangent plane, of standard deviation `sigma / (sqrt(k / 2) l)` per
/// component, `sigma / (sqrt 3 l)` for `k = 6`; the jet's tilt is taken as noisy (measured
/// 1.17-1.35x at 2-5% noise on the regular meshes, `docs/results/adaptive/normals.txt`, so
/// this is a round figure, not a bound), and the two as at most independent (they share the
/// displaced points, so positively correlated), which bounds the difference's per-component
/// deviation by `sqrt(2 / 3) sigma / l`; its length then has a Rayleigh law, whose 99.7%
/// quantile is `sqrt(-2 ln 0.003) = 3.41` deviations: `3.41 x 0.816 = 2.78`.
pub const HYBRID_FACTOR: f64 = 2.78;

/// The half-width of [`hybrid_normals`]' blend, in units of its threshold: the weight of the
/// jet rises from 0 at `(1 - HYBRID_BLEND)` times the threshold to 1 at `(1 + HYBRID_BLEND)`
/// times it. Measured (docs/robustness.md, "Continuity"; accuracy bench `--quick --seeds 1`,
/// default method, 862a8a8 against the blend): RMS of H geometric mean 0.985 of the switch's,
/// 99th percentile of `|dH|` 0.984.
pub const HYBRID_BLEND: f64 = 0.5;

/// The jet's weight in [`hybrid_normals`] at the ratio `r` of the angle between the jet's and
/// the area-weighted normal to the threshold `HYBRID_FACTOR s / l`: with
/// `t = clamp((r - 1 + b) / (2 b), 0, 1)` (`b` = [`HYBRID_BLEND`]), the smoothstep
/// `3 t^2 - 2 t^3`, continuous with a continuous derivative, 0 below `1 - b`, 1 above `1 + b`,
/// 1/2 at the threshold. A NaN ratio (a zero threshold and angle) gives 0.
pub fn hybrid_weight(r: f64) -> f64 {
    let t = ((r - 1.0 + HYBRID_BLEND) / (2.0 * HYBRID_BLEND)).clamp(0.0, 1.0);
    if t.is_nan() {
        return 0.0;
    }
    t * t * (3.0 - 2.0 * t)
}

/// Vertex normals that take the jet's normal ([`jet_normals`]) only where the area-weighted
/// normal `area[v]` differs from it by more than noise explains (the `Hybrid` of
/// [`NormalWeighting`]): with `d` the angle between the two, `s` the jet's
/// [`JetFit::height_sd`] and `l` the RMS length of the vertex's edges, the normalised blend
/// `(1 - w) n_area + w n_jet` with `w = hybrid_weight(d / (HYBRID_FACTOR s / l))`
/// ([`hybrid_weight`]): the area-weighted normal well below the threshold, the jet's well
/// above it, and between them a blend, so that the normal moves continuously with the
/// vertices instead of jumping where the angle crosses the threshold.
///
/// Why: the face weightings are first order in the spacing on irregular tessellations (the
/// area-weighted normal of the clean mixed tessellation is off by 1.1-1.8 degrees, median)
/// while the jet is third order; but under noise the jets of neighbouring vertices share most
/// of their points and so their errors, which the curvature fits do not average out (measured
/// 1.0-2.4x worse on the noisy regular meshes). On a noise-free mesh `s` is the cubic's
/// misfit, far below the tessellation's bias, and the jet is taken; under noise `s` is the
/// noise, and the jet is taken only where the area-weighted normal's bias stands out of it;
/// across a crease the cubic misfits, `s` is large, and the area-weighted normal (exact on
/// the planar faces beside a crease) stays.
pub fn hybrid_normals(mesh: &TriMesh, topology: &super::Topology, area: &[Vec3]) -> Vec<Vec3> {
    let p = &mesh.positions;
    jet_fits(mesh, topology, area)
        .into_iter()
        .enumerate()
        .map(|(v, fit)| {
            let Some(fit) = fit else {
                return area[v];
            };
            let ring = topology.one_ring.row(v);
            if ring.is_empty() {
                return area[v];
            }
            let l = rms_edge_length(p, ring, v);
            let angle = area[v].dot(&fit.normal).clamp(-1.0, 1.0).acos();
            let w = hybrid_weight(angle / (HYBRID_FACTOR * fit.height_sd / l));
            let n = area[v] * (1.0 - w) + fit.normal * w;
            if w == 0.0 || n.norm() == 0.0 {
                area[v]
            } else if w == 1.0 {
                fit.normal
            } else {
                n.normalize()
            }
        })
        .collect()
}

/// The RMS length `sqrt(sum_q |p_q - p_v|^2 / k)` of the edges from vertex `v` to its `k`
/// one-ring neighbours `ring` (NaN for an empty ring): the length unit of the noise thresholds
/// of [`hybrid_normals`] and of the robust normals' position jet.
pub(crate) fn rms_edge_length(positions: &[super::Point3], ring: &[u32], v: usize) -> f64 {
    (ring
        .iter()
        .map(|&q| (positions[q as usize] - positions[v]).norm_squared())
        .sum::<f64>()
        / ring.len() as f64)
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point3;

    /// A random-ish irregular triangulation of points on a sphere: Max's weighting must give the
    /// exact radial normal up to rounding (Max 1999 proves exactness for inscribed meshes).
    #[test]
    fn max_normals_exact_on_inscribed_fan() {
        let r = 2.5;
        let centre = Point3::new(0.3, -0.2, 0.1);
        let dir = |th: f64, ph: f64| Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
        let mut p = vec![centre + dir(0.4, 0.3) * r];
        let ang: [f64; 7] = [0.0, 0.9, 1.7, 2.2, 3.6, 4.4, 5.5];
        let tilt: [f64; 7] = [0.2, 0.35, 0.15, 0.3, 0.25, 0.4, 0.18];
        let top = dir(0.4, 0.3);
        // build a fan around the apex with irregular angular steps and distances
        let (a, b) = {
            let t = if top.x.abs() < 0.9 {
                Vec3::x()
            } else {
                Vec3::y()
            };
            let a = top.cross(&t).normalize();
            (a, top.cross(&a))
        };
        for (k, &phi) in ang.iter().enumerate() {
            let d =
                (top * tilt[k].cos() + (a * phi.cos() + b * phi.sin()) * tilt[k].sin()).normalize();
            p.push(centre + d * r);
        }
        let n = ang.len() as u32;
        let t: Vec<[u32; 3]> = (0..n).map(|k| [0, 1 + k, 1 + (k + 1) % n]).collect();
        let m = TriMesh::new(p.clone(), t).unwrap();
        let normals = vertex_normals(&m, NormalWeighting::Max);
        let exact = (p[0] - centre).normalize();
        assert!((normals[0] - exact).norm() < 1e-12, "{:?}", normals[0]);
        // area weighting is not exact on this irregular fan
        let area = vertex_normals(&m, NormalWeighting::Area);
        assert!((area[0] - exact).norm() > 1e-6);
    }

    #[test]
    fn degenerate_faces_are_skipped() {
        let p = vec![
            Point3::new(0., 0., 0.),
            Point3::new(1., 0., 0.),
            Point3::new(0., 1., 0.),
            Point3::new(2., 0., 0.),
        ];
        // the second face is collinear (zero area), the third has a repeated index
        let m = TriMesh::new(p, vec![[0, 1, 2], [0, 1, 3], [1, 1, 2]]).unwrap();
        for w in NormalWeighting::ALL {
            let n = vertex_normals(&m, w);
            assert!((n[0] - Vec3::z()).norm() < 1e-15, "{}", w.name());
            assert_eq!(n[3], Vec3::zeros());
        }
    }

    /// Angles (degrees) of `n` to the analytic normals of `m`, over its unmasked vertices.
    fn angle_errors(m: &crate::synthetic::SyntheticMesh, n: &[Vec3]) -> Vec<f64> {
        let ex = m.exclusion_mask();
        let mut e: Vec<f64> = (0..m.vertex_count())
            .filter(|&i| !ex[i])
            .map(|i| n[i].dot(&m.normals[i]).clamp(-1.0, 1.0).acos().to_degrees())
            .collect();
        e.sort_by(f64::total_cmp);
        e
    }

    /// On an irregular tessellation the face weightings are first order in the spacing `h`
    /// (their error halves when `h` does) and the cubic jet's normal is third order (Cazals
    /// and Pouget 2005: the error of a degree-`d` jet's normal is `O(h^d)`): with 4 times the
    /// faces (`h` halved) its 90th percentile must fall by more than 4, the bound of a second
    /// order method, and be below area weighting's.
    #[test]
    fn jet_normals_are_higher_order_on_an_irregular_mesh() {
        use crate::synthetic::{tessellate, SurfaceKind, Tessellation};
        for kind in [
            SurfaceKind::Sphere,
            SurfaceKind::Torus,
            SurfaceKind::MonkeySaddle,
        ] {
            let p90 = |faces: usize| {
                let m = tessellate(kind.surface().as_ref(), Tessellation::Mixed, faces, 0).unwrap();
                let jet = angle_errors(&m, &vertex_normals(&m.mesh, NormalWeighting::Jet));
                let area = angle_errors(&m, &vertex_normals(&m.mesh, NormalWeighting::Area));
                let q = |e: &[f64]| e[(0.9 * (e.len() - 1) as f64).round() as usize];
                (q(&jet), q(&area))
            };
            let (coarse, coarse_area) = p90(2000);
            let (fine, fine_area) = p90(8000);
            assert!(
                coarse > 4.0 * fine,
                "{}: jet p90 {coarse} -> {fine} degrees",
                kind.name()
            );
            assert!(
                fine < fine_area && coarse < coarse_area,
                "{}: jet {coarse}, {fine}; area {coarse_area}, {fine_area}",
                kind.name()
            );
        }
    }

    /// A plane, sampled irregularly and tilted: the fit's height is linear, so the jet normal
    /// is the plane's to rounding, from any starting normal within the fit's reach.
    #[test]
    fn jet_normals_are_exact_on_a_plane() {
        let normal = Vec3::new(0.3, -0.5, 0.8).normalize();
        let f = crate::geometry::Frame::from_normal(normal);
        let m = crate::synthetic::testing::grid_mesh(9, 9, |i, j| {
            // a deterministic jitter of the grid
            let jx = 0.3 * ((i * 7 + j * 3) % 5) as f64 / 5.0;
            let jy = 0.3 * ((i * 2 + j * 5) % 7) as f64 / 7.0;
            let (x, y) = (i as f64 + jx, j as f64 + jy);
            Point3::new(1.0, 2.0, 3.0) + f.u * x + f.v * y
        });
        let topo = crate::geometry::Topology::new(&m);
        // a start 20 degrees off; vertices with fewer than `JET_MIN_POINTS` within 3 rings (the
        // grid's corners) keep it
        let off = (normal + f.u * 0.36).normalize();
        let start = vec![off; m.vertex_count()];
        let mut fitted = 0;
        for (v, n) in jet_normals(&m, &topo, &start).iter().enumerate() {
            if topo.k_ring(v as u32, 3).len() < JET_MIN_POINTS {
                assert_eq!(*n, off, "vertex {v}");
            } else {
                assert!((n - normal).norm() < 1e-12, "vertex {v}: {n:?}");
                fitted += 1;
            }
        }
        assert!(fitted > 70, "{fitted} of 81 fitted");
    }

    /// The straightforward form of [`jet_fit_in_frame`] (rows formed twice, the full outer
    /// product accumulated), which the scratch-row form must reproduce bit for bit.
    fn jet_fit_reference(p: &[Point3], v: usize, ring: &[u32], normal: Vec3) -> Option<JetFit> {
        let f = crate::geometry::Frame::from_normal(normal);
        let local = |q: u32| {
            let d: Vec3 = p[q as usize] - p[v];
            (d.dot(&f.u), d.dot(&f.v), d.dot(&f.n))
        };
        let s2 = ring
            .iter()
            .map(|&q| {
                let (x, y, _) = local(q);
                x * x + y * y
            })
            .sum::<f64>()
            / ring.len() as f64;
        if !(s2 > 0.0 && s2.is_finite()) {
            return None;
        }
        let scale = s2.sqrt();
        let inv = 1.0 / scale;
        let row = |q: u32| {
            let (x, y, z) = local(q);
            let (x, y) = (x * inv, y * inv);
            (
                nalgebra::SVector::<f64, 10>::from([
                    x,
                    y,
                    1.0,
                    x * x,
                    x * y,
                    y * y,
                    x * x * x,
                    x * x * y,
                    x * y * y,
                    y * y * y,
                ]),
                z * inv,
            )
        };
        let mut ata = nalgebra::SMatrix::<f64, 10, 10>::zeros();
        let mut atb = nalgebra::SVector::<f64, 10>::zeros();
        for &q in ring {
            let (r, z) = row(q);
            ata += r * r.transpose();
            atb += r * z;
        }
        let sol = ata.cholesky()?.solve(&atb);
        let rss: f64 = ring
            .iter()
            .map(|&q| {
                let (r, z) = row(q);
                (z - r.dot(&sol)).powi(2)
            })
            .sum();
        let height_sd = scale * (rss / (ring.len() - 10) as f64).sqrt();
        let m = f.n - f.u * sol[0] - f.v * sol[1];
        let len = m.norm();
        (len > 0.0 && len.is_finite() && height_sd.is_finite()).then(|| JetFit {
            normal: m / len,
            height_sd,
        })
    }

    /// The jet fits are bit for bit those of the reference form, on a noisy irregular mesh
    /// (both fits of every vertex, from the area-weighted start) and on a clean regular one.
    #[test]
    fn jet_fits_match_the_reference_form_bit_for_bit() {
        use crate::synthetic::{regular_grid, tessellate, Noise, SurfaceKind, Tessellation, Torus};
        let irregular = tessellate(
            SurfaceKind::MonkeySaddle.surface().as_ref(),
            Tessellation::Mixed,
            1500,
            0,
        )
        .unwrap()
        .with_noise(&Noise::new(0.02, 5).unwrap())
        .unwrap()
        .0;
        let regular = regular_grid(&Torus::default(), 40, 20).unwrap();
        for m in [&irregular.mesh, &regular.mesh] {
            let topo = crate::geometry::Topology::new(m);
            let start = vertex_normals(m, NormalWeighting::Area);
            let fits = jet_fits(m, &topo, &start);
            let (mut ring, mut rows, mut fitted) = (Vec::new(), JetRows::new(), 0);
            for v in 0..m.vertex_count() {
                topo.one_ring
                    .rings_into_capped(v as u32, 2, JET_MAX_POINTS, &mut ring);
                if ring.len() < JET_MIN_POINTS {
                    continue;
                }
                let a = jet_fit_in_frame(&m.positions, v, &ring, start[v], &mut rows);
                let b = jet_fit_reference(&m.positions, v, &ring, start[v]);
                assert_eq!(a, b, "vertex {v}, first fit");
                if let Some(first) = a {
                    let again = jet_fit_reference(&m.positions, v, &ring, first.normal);
                    assert_eq!(fits[v], again, "vertex {v}");
                    fitted += 1;
                }
            }
            assert!(fitted * 10 > 9 * m.vertex_count(), "{fitted} fitted");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        /// Similarity transforms (rotation, translation, scale) move the jet normals with the
        /// mesh: the fit is done in the vertex's own frame, with coordinates scaled by their RMS
        /// distance. Rounding: positions are rounded relative to their magnitude `R` (the
        /// largest `|p|`, which a translation raises), the fit sees offsets of about the mean
        /// edge `l`, so the offsets carry a relative error of about `1e-16 R / l`; the normal
        /// equations square the condition number of the cubic basis, about 1e7 on the
        /// one-sided rings of boundary vertices. Bound: `1e-16 x 1e7 x (1 + R / l)` for each
        /// mesh, times a margin of 10 (a bound of `1e-8` without the `R / l` term fails: a
        /// translation by 7 units gives 1.03e-8).
        #[test]
        fn jet_normals_follow_similarity_transforms(t in crate::synthetic::testing::similarity3()) {
            use crate::synthetic::{tessellate, SurfaceKind, Tessellation};
            let m = tessellate(
                SurfaceKind::MonkeySaddle.surface().as_ref(),
                Tessellation::NonUniform,
                300,
                0,
            )
            .unwrap();
            let moved: Vec<Point3> = m.mesh.positions.iter().map(|q| t.apply_point(q)).collect();
            let m2 = TriMesh::new(moved, m.mesh.triangles.clone()).unwrap();
            let (a, b) = (
                vertex_normals(&m.mesh, NormalWeighting::Jet),
                vertex_normals(&m2, NormalWeighting::Jet),
            );
            let worst = a
                .iter()
                .zip(&b)
                .map(|(na, nb)| (t.apply_direction(na) - nb).norm())
                .fold(0.0, f64::max);
            let magnitude = |mesh: &TriMesh| {
                let r = mesh.positions.iter().map(|q| q.coords.norm()).fold(0.0, f64::max);
                let (mut sum, mut count) = (0.0, 0usize);
                for tri in &mesh.triangles {
                    for k in 0..3 {
                        let (p, q) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
                        sum += (mesh.positions[p] - mesh.positions[q]).norm();
                        count += 1;
                    }
                }
                r / (sum / count as f64)
            };
            let tol = 1e-8 * (1.0 + magnitude(&m.mesh).max(magnitude(&m2)));
            proptest::prop_assert!(worst < tol, "largest difference {} (bound {})", worst, tol);
        }
    }

    /// The hybrid's three regimes. Noise-free irregular tessellation: the jet's misfit is far
    /// below the area-weighted normal's first-order bias, so the hybrid is the jet (8,000
    /// faces: its 90th percentile within 1.5x the jet's, and below a quarter of area
    /// weighting's, which is 10-50x the jet's there, `jet_normals_are_higher_order...`). A regular mesh with 5% noise: the angle between the two normals is
    /// noise, so the hybrid keeps the area-weighted normal at most vertices away from the
    /// boundary (the blend starts at half the test's 99.7% quantile, which noise exceeds at
    /// 23% of the vertices at most; asserted: 72%). The chamfered box
    /// (planar faces, sharp creases), noise-free: on the faces the two normals agree, beside the
    /// creases the cubic misfits, so the hybrid is the area-weighted normal everywhere.
    #[test]
    fn hybrid_normals_take_the_jet_only_where_the_face_weighting_is_biased() {
        use crate::synthetic::{tessellate, ChamferedBox, Noise, SurfaceKind, Tessellation};
        let q90 = |e: &[f64]| e[(0.9 * (e.len() - 1) as f64).round() as usize];
        for kind in [
            SurfaceKind::Sphere,
            SurfaceKind::Torus,
            SurfaceKind::MonkeySaddle,
        ] {
            let m = tessellate(kind.surface().as_ref(), Tessellation::Mixed, 8000, 0).unwrap();
            let [area, jet, hybrid] = [
                NormalWeighting::Area,
                NormalWeighting::Jet,
                NormalWeighting::Hybrid,
            ]
            .map(|w| q90(&angle_errors(&m, &vertex_normals(&m.mesh, w))));
            assert!(
                hybrid < 1.5 * jet && hybrid < 0.25 * area,
                "{}: p90 area {area}, jet {jet}, hybrid {hybrid} degrees",
                kind.name()
            );
            let clean =
                tessellate(kind.surface().as_ref(), Tessellation::Regular, 2000, 0).unwrap();
            let noisy = clean.with_noise(&Noise::new(0.05, 3).unwrap()).unwrap().0;
            let a = vertex_normals(&noisy.mesh, NormalWeighting::Area);
            let h = vertex_normals(&noisy.mesh, NormalWeighting::Hybrid);
            // (away from the boundary, where the one-sided fans bias the area-weighted normal)
            let ex = noisy.exclusion_mask();
            let inner: Vec<usize> = (0..a.len()).filter(|&i| !ex[i]).collect();
            // the blend gives the jet a weight only above `1 - HYBRID_BLEND` = half the
            // threshold, `0.5 x 3.41` deviations of the angle's Rayleigh law, which noise
            // alone exceeds with probability `exp(-1.705^2 / 2) = 0.234` at most; asserted
            // with three binomial deviations (4% of 974 vertices) to spare: 72%
            let kept = inner.iter().filter(|&&i| a[i] == h[i]).count();
            assert!(
                kept as f64 >= 0.72 * inner.len() as f64,
                "{}: area normal kept at {kept} of {} inner vertices",
                kind.name(),
                inner.len()
            );
        }
        let b = ChamferedBox::default().mesh().unwrap().synthetic.mesh;
        let (a, h) = (
            vertex_normals(&b, NormalWeighting::Area),
            vertex_normals(&b, NormalWeighting::Hybrid),
        );
        let worst = a
            .iter()
            .zip(&h)
            .map(|(x, y)| (x - y).norm())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9,
            "the box's hybrid normals differ from area's by {worst}"
        );
    }
}
