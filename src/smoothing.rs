//! Feature-preserving mesh smoothing: robust filtering of the face normals, then a vertex update
//! that makes the faces agree with them (issue 25, item 2).
//!
//! One outer iteration of [`FeatureSmoothing::smooth`] has two steps, on the mesh as given (no
//! remeshing; the connectivity never changes).
//!
//! 1. **Normal filtering** (bilateral normal filtering, Y. Zheng, H. Fu, O. K.-C. Au, C.-L. Tai,
//!    "Bilateral normal filtering for mesh denoising", IEEE TVCG 17(10), 2011, with the IRLS
//!    weights as the range kernel). Each face `i` gets the robust location fit of the normals
//!    `m_j` of the faces `j` sharing a vertex with it (itself included), with prior weights
//!    `a_j exp(-|c_i - c_j|^2 / (2 sigma_s^2))` (areas `a_j`, centroids `c_j`):
//!
//!    `m_i' = x / |x|`, `x = argmin_x sum_j a_j W_s(|c_i - c_j|) rho(|x - m_j| / sigma_r)`,
//!
//!    solved by the crate's [`Irls`] started at `m_i` ([`fit_direction`], the same fit as the
//!    robust vertex normals). One IRLS step is Zheng's bilateral update with the range kernel
//!    `W_r(t) = weight(t)` of the loss; iterating it to convergence finds the local mode of the
//!    neighbourhood's normals nearest to `m_i`, so a redescending loss (Geman-McClure, the
//!    default) keeps the two sides of a crease apart. The pass is repeated
//!    [`FeatureSmoothing::with_normal_iterations`] times (Jacobi: each pass reads the previous
//!    pass's normals). `sigma_s` is the mean distance between the centroids of faces that share
//!    an edge; `sigma_r` is the scale estimator's value (default the MAD) of `|m_i - m_j|` over
//!    all pairs of faces that share an edge in the input, times
//!    [`FeatureSmoothing::with_range_factor`], or the value of
//!    [`FeatureSmoothing::with_range_scale`]. Most pairs lie inside smooth or planar parts, so
//!    the MAD measures the noise's scatter of the normals, not the creases.
//! 2. **Vertex update** (X. Sun, P. L. Rosin, R. R. Martin, F. C. Langbein, "Fast and effective
//!    feature-preserving mesh denoising", IEEE TVCG 13(5), 2007, eq. 9): each vertex `x_v`
//!    moves towards the planes of its faces through their centroids with the filtered normals,
//!
//!    `x_v <- x_v + (1 / |F_v|) sum_{f in F_v} m_f' (m_f' . (c_f - x_v))`,
//!
//!    repeated [`FeatureSmoothing::with_vertex_iterations`] times (centroids recomputed each
//!    time). This is gradient descent on `sum_f sum_{v in f} (m_f' . (x_v - c_f))^2`; a vertex
//!    moves only along the filtered normals of its faces, so a planar region moves only across
//!    its plane (no tangential drift, no shrinkage of the kind Laplacian smoothing has: a
//!    vertex of a flat face does not move when its normals agree). Boundary vertices stay fixed
//!    by default.
//!
//! No global solve is used: the vertex update is local and explicit, as in Sun et al., so there
//! is no sparse factorisation to reuse.
//!
//! A vertex of a face whose three corners lie on its plane is already on every incident face's
//! plane: with unfiltered normals the vertex update is the identity. A noise-free mesh, whose
//! face normals agree exactly with more than half their neighbours, gets `sigma_r = 0`; its
//! normals are then left as they are and the mesh is returned unchanged.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::geometry::normals::{face_areas, face_normals};
use crate::geometry::robust_normals::{fit_direction, NormalSample};
use crate::geometry::{Csr, Point3, Topology, TriMesh, Vec3};
use crate::robust::{
    FixedScale, GemanMcClure, Irls, IrlsWorkspace, Loss, Mad, ScaleEstimator, Termination,
};

/// The configuration of feature-preserving smoothing (see the module docs): plain data with
/// validating builder setters; the loss and the range scale's estimator are type parameters.
///
/// ```
/// use curvest::smoothing::FeatureSmoothing;
/// use curvest::synthetic::{ChamferedBox, Noise};
/// let clean = ChamferedBox::new(6, 6, 6, 2, 1.0)?.mesh()?;
/// let (noisy, _) = clean.with_noise(&Noise::new(0.05, 1)?)?;
/// let out = FeatureSmoothing::default().with_iterations(2)?.smooth(&noisy.synthetic.mesh)?;
/// assert_eq!(out.mesh.triangles, noisy.synthetic.mesh.triangles); // no remeshing
/// # Ok::<(), curvest::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct FeatureSmoothing<L = GemanMcClure, S = Mad> {
    loss: L,
    scale: S,
    iterations: usize,
    normal_iterations: usize,
    vertex_iterations: usize,
    range_factor: f64,
    range_scale: Option<f64>,
    fix_boundary: bool,
}

/// The defaults of [`FeatureSmoothing`], in one place.
pub mod defaults {
    /// Outer iterations (normal filtering, then vertex update).
    pub const ITERATIONS: usize = 3;
    /// Normal-filtering passes per outer iteration.
    pub const NORMAL_ITERATIONS: usize = 8;
    /// Vertex-update passes per outer iteration.
    pub const VERTEX_ITERATIONS: usize = 10;
    /// `sigma_r` in units of the MAD of the input's neighbouring face-normal differences.
    pub const RANGE_FACTOR: f64 = 1.0;
}

impl Default for FeatureSmoothing {
    /// Geman-McClure, the MAD, and the values of [`defaults`]; boundary vertices fixed.
    fn default() -> Self {
        Self {
            loss: GemanMcClure::DEFAULT,
            scale: Mad::DEFAULT,
            iterations: defaults::ITERATIONS,
            normal_iterations: defaults::NORMAL_ITERATIONS,
            vertex_iterations: defaults::VERTEX_ITERATIONS,
            range_factor: defaults::RANGE_FACTOR,
            range_scale: None,
            fix_boundary: true,
        }
    }
}

/// The result of [`FeatureSmoothing::smooth`].
#[derive(Clone, Debug)]
pub struct Smoothed {
    /// The smoothed mesh: the input's triangles, moved vertices.
    pub mesh: TriMesh,
    /// The last filtered unit face normals (zero for degenerate faces).
    pub filtered_normals: Vec<Vec3>,
    /// What happened.
    pub report: SmoothingReport,
}

/// Diagnostics of a smoothing run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothingReport {
    /// The range scale `sigma_r` used (0: a noise-free input, left unchanged).
    pub range_scale: f64,
    /// The spatial scale `sigma_s` used.
    pub spatial_scale: f64,
    /// Face-normal fits done.
    pub fits: usize,
    /// Fits that stopped at the iteration cap.
    pub fits_at_cap: usize,
    /// Boundary vertices held fixed.
    pub fixed_vertices: usize,
    /// The enclosed volume before ([`enclosed_volume`]).
    pub volume_before: f64,
    /// The enclosed volume after.
    pub volume_after: f64,
}

impl<L: Loss + Clone, S: ScaleEstimator> FeatureSmoothing<L, S> {
    /// Replace the loss (the range kernel's weight function).
    pub fn with_loss<L2: Loss>(self, loss: L2) -> FeatureSmoothing<L2, S> {
        FeatureSmoothing {
            loss,
            scale: self.scale,
            iterations: self.iterations,
            normal_iterations: self.normal_iterations,
            vertex_iterations: self.vertex_iterations,
            range_factor: self.range_factor,
            range_scale: self.range_scale,
            fix_boundary: self.fix_boundary,
        }
    }

    /// Replace the estimator of the range scale.
    pub fn with_scale<S2: ScaleEstimator>(self, scale: S2) -> FeatureSmoothing<L, S2> {
        FeatureSmoothing {
            loss: self.loss,
            scale,
            iterations: self.iterations,
            normal_iterations: self.normal_iterations,
            vertex_iterations: self.vertex_iterations,
            range_factor: self.range_factor,
            range_scale: self.range_scale,
            fix_boundary: self.fix_boundary,
        }
    }

    /// Outer iterations (at least 1).
    pub fn with_iterations(mut self, n: usize) -> Result<Self> {
        self.iterations = at_least_one("iterations", n)?;
        Ok(self)
    }

    /// Normal-filtering passes per outer iteration (at least 1).
    pub fn with_normal_iterations(mut self, n: usize) -> Result<Self> {
        self.normal_iterations = at_least_one("normal-iterations", n)?;
        Ok(self)
    }

    /// Vertex-update passes per outer iteration (at least 1).
    pub fn with_vertex_iterations(mut self, n: usize) -> Result<Self> {
        self.vertex_iterations = at_least_one("vertex-iterations", n)?;
        Ok(self)
    }

    /// `sigma_r` as a multiple of the estimated scale (finite, positive).
    pub fn with_range_factor(mut self, factor: f64) -> Result<Self> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(Error::InvalidParameter {
                name: "range-factor",
                reason: format!("must be finite and positive, got {factor}"),
            });
        }
        self.range_factor = factor;
        Ok(self)
    }

    /// A fixed `sigma_r` in units of normal difference `|m_i - m_j|` (finite, positive), or
    /// `None` to estimate it (the default).
    pub fn with_range_scale(mut self, scale: Option<f64>) -> Result<Self> {
        if let Some(s) = scale {
            FixedScale::new(s).map_err(|_| Error::InvalidParameter {
                name: "range-scale",
                reason: format!("must be finite and positive, got {s}"),
            })?;
        }
        self.range_scale = scale;
        Ok(self)
    }

    /// Hold boundary vertices fixed (default `true`).
    pub fn with_fixed_boundary(mut self, fixed: bool) -> Self {
        self.fix_boundary = fixed;
        self
    }

    /// The loss.
    pub fn loss(&self) -> &L {
        &self.loss
    }

    /// Smooths `mesh` (see the module docs). Errors ([`Error::InvalidMesh`]) on a mesh without
    /// faces; the result's positions are finite.
    pub fn smooth(&self, mesh: &TriMesh) -> Result<Smoothed> {
        if mesh.face_count() == 0 {
            return Err(Error::InvalidMesh(
                "smoothing needs a mesh with faces".into(),
            ));
        }
        let topology = Topology::new(mesh);
        let neighbours = face_neighbourhoods(mesh, &topology);
        let normals0 = face_normals(mesh);
        let centroids0 = centroids(mesh);
        let (range_scale, spatial_scale) = self.scales(&topology, &normals0, &centroids0);
        let fixed: Vec<bool> = if self.fix_boundary {
            topology.boundary_vertex.clone()
        } else {
            vec![false; mesh.vertex_count()]
        };
        let mut out = mesh.clone();
        let mut filtered = normals0;
        let mut report = SmoothingReport {
            range_scale,
            spatial_scale,
            fits: 0,
            fits_at_cap: 0,
            fixed_vertices: fixed.iter().filter(|&&f| f).count(),
            volume_before: enclosed_volume(mesh),
            volume_after: 0.0,
        };
        if range_scale > 0.0 && spatial_scale > 0.0 {
            let irls = Irls::new(self.loss.clone(), FixedScale(range_scale));
            for _ in 0..self.iterations {
                let areas = face_areas(&out);
                let c = centroids(&out);
                filtered = face_normals(&out);
                for _ in 0..self.normal_iterations {
                    let pass: Vec<(Vec3, Option<Termination>)> = (0..out.face_count())
                        .into_par_iter()
                        .map_init(FilterScratch::default, |s, f| {
                            filter_face(
                                &irls,
                                f,
                                &neighbours,
                                &filtered,
                                &areas,
                                &c,
                                spatial_scale,
                                s,
                            )
                        })
                        .collect();
                    for (f, (n, t)) in pass.into_iter().enumerate() {
                        filtered[f] = n;
                        if let Some(t) = t {
                            report.fits += 1;
                            report.fits_at_cap += usize::from(t == Termination::MaxIterations);
                        }
                    }
                }
                for _ in 0..self.vertex_iterations {
                    update_vertices(&mut out, &topology, &filtered, &fixed);
                }
            }
        }
        report.volume_after = enclosed_volume(&out);
        Ok(Smoothed {
            mesh: out,
            filtered_normals: filtered,
            report,
        })
    }

    /// `(sigma_r, sigma_s)` of the module docs, from the input's normals and centroids.
    fn scales(&self, topology: &Topology, normals: &[Vec3], centroids: &[Point3]) -> (f64, f64) {
        let (mut diffs, mut dist) = (Vec::new(), 0.0);
        for e in &topology.edges {
            if e.face_count != 2 {
                continue;
            }
            let [a, b] = e.faces.map(|f| f as usize);
            if normals[a] == Vec3::zeros() || normals[b] == Vec3::zeros() {
                continue;
            }
            diffs.push((normals[a] - normals[b]).norm());
            dist += (centroids[a] - centroids[b]).norm();
        }
        if diffs.is_empty() {
            return (0.0, 0.0);
        }
        let spatial = dist / diffs.len() as f64;
        let range = match self.range_scale {
            Some(s) => s,
            None => {
                let s = self.scale.scale(&diffs, &mut Vec::new()) * self.range_factor;
                if s.is_finite() {
                    s
                } else {
                    0.0
                }
            }
        };
        (range, spatial)
    }
}

fn at_least_one(name: &'static str, n: usize) -> Result<usize> {
    if n == 0 {
        return Err(Error::InvalidParameter {
            name,
            reason: "must be at least 1".into(),
        });
    }
    Ok(n)
}

/// Per-thread working memory of the normal filter.
#[derive(Default)]
struct FilterScratch {
    samples: Vec<NormalSample>,
    priors: Vec<f64>,
    ws: IrlsWorkspace,
}

/// The filtered normal of face `f` and the fit's termination (`None`: degenerate face, kept).
#[allow(clippy::too_many_arguments)]
fn filter_face<L: Loss>(
    irls: &Irls<L, FixedScale>,
    f: usize,
    neighbours: &Csr,
    normals: &[Vec3],
    areas: &[f64],
    centroids: &[Point3],
    spatial_scale: f64,
    s: &mut FilterScratch,
) -> (Vec3, Option<Termination>) {
    if normals[f] == Vec3::zeros() {
        return (normals[f], None);
    }
    s.samples.clear();
    s.priors.clear();
    let inv = 1.0 / (2.0 * spatial_scale * spatial_scale);
    for &g in neighbours.row(f) {
        let g = g as usize;
        if normals[g] == Vec3::zeros()
            || areas[g].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
        {
            continue;
        }
        let d2 = (centroids[f] - centroids[g]).norm_squared();
        s.samples.push(NormalSample {
            normal: normals[g].into(),
        });
        s.priors.push(areas[g] * (-d2 * inv).exp());
    }
    match fit_direction(irls, &s.samples, &s.priors, normals[f], &mut s.ws) {
        Ok(fit) if fit.direction != Vec3::zeros() => (fit.direction, Some(fit.termination)),
        // A fit that cannot run or vanishes keeps the face's normal.
        _ => (normals[f], None),
    }
}

/// For each face, the faces sharing a vertex with it (itself included), each once.
fn face_neighbourhoods(mesh: &TriMesh, topology: &Topology) -> Csr {
    let mut mark = vec![usize::MAX; mesh.face_count()];
    Csr::from_rows((0..mesh.face_count()).map(|f| {
        let mut row = Vec::new();
        for &v in &mesh.triangles[f] {
            for &g in topology.vertex_faces.row(v as usize) {
                if mark[g as usize] != f {
                    mark[g as usize] = f;
                    row.push(g);
                }
            }
        }
        row
    }))
}

fn centroids(mesh: &TriMesh) -> Vec<Point3> {
    (0..mesh.face_count())
        .map(|f| {
            let p = mesh.corners(f);
            Point3::from((p[0].coords + p[1].coords + p[2].coords) / 3.0)
        })
        .collect()
}

/// One pass of the vertex update of the module docs (Jacobi: every vertex reads the positions
/// before the pass). Vertices marked `fixed`, and vertices without a usable face, stay.
fn update_vertices(mesh: &mut TriMesh, topology: &Topology, normals: &[Vec3], fixed: &[bool]) {
    let c = centroids(mesh);
    let next: Vec<Point3> = (0..mesh.vertex_count())
        .into_par_iter()
        .map(|v| {
            let x = mesh.positions[v];
            if fixed[v] {
                return x;
            }
            let (mut step, mut count) = (Vec3::zeros(), 0usize);
            for &f in topology.vertex_faces.row(v) {
                let n = normals[f as usize];
                if n == Vec3::zeros() {
                    continue;
                }
                step += n * n.dot(&(c[f as usize] - x));
                count += 1;
            }
            if count == 0 {
                return x;
            }
            let y = x + step / count as f64;
            if y.coords.iter().all(|v| v.is_finite()) {
                y
            } else {
                x
            }
        })
        .collect();
    mesh.positions = next;
}

/// The signed volume enclosed by a closed, consistently wound mesh (positive for outward
/// normals), by the divergence theorem: `V = sum_f a_f . (b_f x c_f) / 6` over the faces
/// `(a_f, b_f, c_f)`. For an open mesh it is the signed volume of the cone from the origin.
pub fn enclosed_volume(mesh: &TriMesh) -> f64 {
    (0..mesh.face_count())
        .map(|f| {
            let p = mesh.corners(f);
            p[0].coords.dot(&p[1].coords.cross(&p[2].coords)) / 6.0
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robust::{Huber, LeastSquares, LossKind};
    use crate::synthetic::{CappedCylinder, ChamferedBox, CylinderPart, Noise};

    fn angle(a: &Vec3, b: &Vec3) -> f64 {
        a.dot(b).clamp(-1.0, 1.0).acos()
    }

    #[test]
    fn strategies_are_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<FeatureSmoothing>();
        check::<FeatureSmoothing<LossKind>>();
    }

    #[test]
    fn options_are_validated() {
        let s = FeatureSmoothing::default();
        assert!(s.clone().with_iterations(0).is_err());
        assert!(s.clone().with_normal_iterations(0).is_err());
        assert!(s.clone().with_vertex_iterations(0).is_err());
        assert!(s.clone().with_range_factor(0.0).is_err());
        assert!(s.clone().with_range_factor(f64::NAN).is_err());
        assert!(s.clone().with_range_scale(Some(-1.0)).is_err());
        assert!(s.with_range_scale(Some(0.3)).is_ok());
        let empty = TriMesh::new(vec![Point3::origin()], vec![]).unwrap();
        assert!(FeatureSmoothing::default().smooth(&empty).is_err());
    }

    /// A noise-free CAD shape is returned unchanged (its range scale is 0: more than half the
    /// neighbouring face pairs are coplanar).
    #[test]
    fn a_clean_mesh_is_unchanged() {
        let m = ChamferedBox::new(6, 5, 4, 2, 1.0).unwrap().mesh().unwrap();
        let out = FeatureSmoothing::default()
            .smooth(&m.synthetic.mesh)
            .unwrap();
        assert_eq!(out.report.range_scale, 0.0);
        assert_eq!(out.mesh, m.synthetic.mesh);
    }

    /// Errors of `mesh` against the clean box `clean`: RMS distance of the vertices inside the
    /// faces to their clean planes (in L), the mean face-normal angle over all faces and over
    /// the faces with a corner on a crease (radians).
    fn errors(clean: &crate::synthetic::CreaseMesh, mesh: &TriMesh) -> (f64, f64, f64) {
        let l = clean.synthetic.mesh.median_edge_length();
        let inside: Vec<usize> = (0..mesh.vertex_count())
            .filter(|&v| clean.ring[v] > 0)
            .collect();
        let d2: f64 = inside
            .iter()
            .map(|&v| {
                let n = clean.synthetic.normals[v];
                ((mesh.positions[v] - clean.synthetic.mesh.positions[v]).dot(&n) / l).powi(2)
            })
            .sum();
        let (n0, n1) = (face_normals(&clean.synthetic.mesh), face_normals(mesh));
        let (mut all, mut crease, mut nc) = (0.0, 0.0, 0usize);
        for f in 0..n0.len() {
            let e = angle(&n0[f], &n1[f]);
            all += e;
            if mesh.triangles[f]
                .iter()
                .any(|&v| clean.ring[v as usize] == 0)
            {
                crease += e;
                nc += 1;
            }
        }
        (
            (d2 / inside.len() as f64).sqrt(),
            all / n0.len() as f64,
            crease / nc as f64,
        )
    }

    /// The chamfered box at 5% noise. Noise of `sigma = 0.05 L` per axis puts the vertices
    /// `0.05 L` (RMS) off their planes and tilts the faces by about `2 sigma / L` = 0.1 rad
    /// (two independent heights over a leg of length L). MeshLab's best smoother on this shape
    /// (docs/results/denoise) leaves 0.037 L and 0.046 rad (2.6 degrees); the issue asks for at
    /// most half of each: `0.5 x 0.037 L` and `0.5 x 0.046 rad`; the faces at the creases must
    /// not get worse than in the noisy input. Least squares as the range kernel blurs the
    /// creases (each crease face then averages normals 45 or 90 degrees apart): its crease
    /// faces must come out worse than the robust loss's, so the test sees the robustness.
    #[test]
    fn the_chamfered_box_at_five_percent_noise() {
        let clean = ChamferedBox::new(12, 10, 8, 4, 1.0)
            .unwrap()
            .mesh()
            .unwrap();
        let (noisy, _) = clean.with_noise(&Noise::new(0.05, 2).unwrap()).unwrap();
        let before = errors(&clean, &noisy.synthetic.mesh);
        let out = FeatureSmoothing::default()
            .smooth(&noisy.synthetic.mesh)
            .unwrap();
        let after = errors(&clean, &out.mesh);
        assert!(after.0 <= 0.5 * 0.037, "plane distance {after:?}");
        assert!(after.1 <= 0.5 * 0.046, "face normals {after:?}");
        assert!(after.2 <= before.2, "crease faces {after:?} {before:?}");
        let ls = FeatureSmoothing::default()
            .with_loss(LeastSquares)
            .smooth(&noisy.synthetic.mesh)
            .unwrap();
        let blurred = errors(&clean, &ls.mesh);
        assert!(blurred.2 > 2.0 * after.2, "{blurred:?} {after:?}");
        // A swapped loss runs through the same code (one line).
        let huber = FeatureSmoothing::default().with_loss(Huber::DEFAULT);
        assert!(huber.smooth(&noisy.synthetic.mesh).is_ok());
    }

    /// No shrinkage. The vertex update moves each vertex along its faces' filtered normals,
    /// with no systematic inward component; the volume change is then the sum of the noise's
    /// leftover normal offsets times their areas. Bound: a quarter of the volume between the
    /// surface and its offset by one noise sigma, `0.25 sigma A` (A the area), which a shift of
    /// every vertex inward by sigma / 4 would remove. The noise's own volume fluctuation has the
    /// standard deviation `sigma sqrt(sum_v a_v^2)`, about `sigma A / sqrt(N)` for `N` vertices
    /// of similar area `a_v`: with the mesh's N = 242 the bound is `sqrt(N) / 4`, 3.9 such
    /// deviations, and the smoothing removes most of the noise. The clean volume is the
    /// reference.
    #[test]
    fn the_volume_is_kept_on_the_capped_cylinder() {
        let clean = CappedCylinder::new(4.0, 6.0, 24, 6, 4)
            .unwrap()
            .mesh()
            .unwrap();
        assert_eq!(clean.vertex_count(), 242);
        let v0 = enclosed_volume(&clean.synthetic.mesh);
        let area: f64 = face_areas(&clean.synthetic.mesh).iter().sum();
        for level in [0.05, 0.10] {
            let (noisy, sigma) = clean.with_noise(&Noise::new(level, 1).unwrap()).unwrap();
            let out = FeatureSmoothing::default()
                .smooth(&noisy.synthetic.mesh)
                .unwrap();
            let dv = out.report.volume_after - v0;
            assert!(
                dv.abs() <= 0.25 * sigma * area,
                "{level}: {dv} vs {}",
                0.25 * sigma * area
            );
            // The caps come out flatter than the noise left them.
            let cap_rms = |m: &TriMesh| {
                let d: Vec<f64> = (0..m.vertex_count())
                    .filter_map(|v| match clean.part[v] {
                        p @ (CylinderPart::Top | CylinderPart::Bottom) => {
                            clean.distance_to_part(p, &m.positions[v])
                        }
                        _ => None,
                    })
                    .collect();
                (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt()
            };
            let (b, a) = (cap_rms(&noisy.synthetic.mesh), cap_rms(&out.mesh));
            assert!(a <= 0.5 * b, "{level}: caps {a} vs noisy {b}");
        }
    }

    /// Boundary vertices stay where they are (by default), and move when freed.
    #[test]
    fn boundary_vertices_are_fixed() {
        let clean = ChamferedBox::new(6, 5, 4, 0, 1.0).unwrap().mesh().unwrap();
        let (noisy, _) = clean.with_noise(&Noise::new(0.1, 4).unwrap()).unwrap();
        // Open the box: drop the faces of the top (z = 4) cap.
        let mut m = noisy.synthetic.mesh.clone();
        let z = |v: u32| clean.synthetic.mesh.positions[v as usize].z;
        m.triangles.retain(|t| !t.iter().all(|&v| z(v) == 4.0));
        let m = TriMesh::new(m.positions, m.triangles).unwrap();
        let boundary = Topology::new(&m).boundary_vertex;
        assert!(boundary.iter().any(|&b| b));
        let fixed = FeatureSmoothing::default().smooth(&m).unwrap();
        let free = FeatureSmoothing::default()
            .with_fixed_boundary(false)
            .smooth(&m)
            .unwrap();
        assert_eq!(
            fixed.report.fixed_vertices,
            boundary.iter().filter(|&&b| b).count()
        );
        let mut moved = 0;
        for v in (0..m.vertex_count()).filter(|&v| boundary[v]) {
            assert_eq!(fixed.mesh.positions[v], m.positions[v]);
            moved += usize::from(free.mesh.positions[v] != m.positions[v]);
        }
        assert!(moved > 0);
    }
}
