//! Normal-variation samples and the samplers that draw them from a neighbourhood.
//!
//! A sample is one pair of points `(i, j)` of a support region: its distance vector
//! `e = p_j - p_i` in the centre's frame `(u, v, n)`, `A = (e.u, e.v, e.n)`, and the tangential
//! part of the normal difference `dn = n_j - n_i`, `B = (dn.u, dn.v)` (thesis eq. 4.5). The
//! curvature model `X = [[a, b, c], [b, d, e]]` predicts `X A = B`; its first two columns are
//! the shape operator (DESIGN.md §1), the third absorbs the normal component of `e`.
//!
//! The stages before a robust fit, on a mesh (a point cloud differs only in the provider,
//! [`CloudSupport`](crate::neighborhood::CloudSupport)):
//!
//! ```
//! use curvest::fit::{EdgeSampler, InverseSquaredDistance, SampleBuffer, Sampler};
//! use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, TriMesh};
//! use curvest::neighborhood::{MeshSupport, Neighborhood, Pruning, SupportOptions, SupportRegion};
//! // a bent strip: two triangles flat, two folded up by 60 degrees
//! let p = vec![
//!     Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.),
//!     Point3::new(1., 1., 0.), Point3::new(0., 1.5, 0.866), Point3::new(1., 1.5, 0.866),
//! ];
//! let m = TriMesh::new(p, vec![[0, 1, 2], [1, 3, 2], [2, 3, 4], [3, 5, 4]])?;
//! let g = MeshGeometry::new(&m, NormalWeighting::Area);
//! let support = MeshSupport::new(&g, SupportOptions::default());
//! // per thread: scratch, neighbourhood and sample buffer, reused for every vertex
//! let (mut scratch, mut nb, mut out) = (support.scratch(), Neighborhood::new(), SampleBuffer::new());
//! support.gather(0, &mut scratch, &mut nb);
//! let removed = Pruning::default().apply(&mut nb);
//! assert_eq!((nb.len(), removed), (6, 0));
//! let frame = nb.centre_frame().expect("vertex 0 has a normal");
//! EdgeSampler.check_weight(&InverseSquaredDistance)?; // once, when configuring
//! EdgeSampler.sample(&nb, &frame, &InverseSquaredDistance, &mut out);
//! assert_eq!(out.len(), 9); // the strip's 9 edges
//! // samples with a point outside the one-ring of vertex 0 are leverage candidates
//! assert_eq!(out.samples.iter().filter(|s| s.leverage_candidate).count(), 6);
//! # Ok::<(), curvest::Error>(())
//! ```

use nalgebra::Vector2;

use super::weights::{GeometricWeight, PairGeometry};
use crate::error::{Error, Result};
use crate::geometry::{Frame, MeshGeometry, Vec3};
use crate::neighborhood::Neighborhood;

/// One normal-variation sample (thesis eq. 4.5, §5.1.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalVariationSample {
    /// `A = (e.u, e.v, e.n)`: the distance vector `e = p_j - p_i` in the centre's frame.
    pub a: Vec3,
    /// `B = (dn.u, dn.v)`: the tangential components of `dn = n_j - n_i`.
    pub b: Vector2<f64>,
    /// `[i, j]`: the pair's points. For the [`Sampler`]s these are entry indices into the
    /// [`Neighborhood`] (map them with `nb.points` to mesh or cloud indices); for
    /// [`OneRingSampler`] they are mesh vertex indices.
    pub points: [u32; 2],
    /// Whether a point of the pair lies outside the core (the one-ring on meshes, the `K`
    /// nearest on clouds): such a sample is dropped in an iteration where its residual exceeds
    /// 2 sigma (DESIGN.md §4, thesis §5.2 "leverage").
    pub leverage_candidate: bool,
    /// The prior (geometric) weight, positive and finite ([`GeometricWeight`]).
    pub weight: f64,
}

impl NormalVariationSample {
    /// `X A - B` for the model `x = [a, b, c, d, e]`, `X = [[a, b, c], [b, d, e]]`
    /// (thesis eq. 4.5).
    #[inline]
    pub fn residual_vector(&self, x: &[f64; 5]) -> Vector2<f64> {
        let [a, b, c, d, e] = *x;
        let s = &self.a;
        Vector2::new(
            a * s.x + b * s.y + c * s.z - self.b.x,
            b * s.x + d * s.y + e * s.z - self.b.y,
        )
    }

    /// The residual `|X A - B|` (Euclidean norm; DESIGN.md §4).
    #[inline]
    pub fn residual(&self, x: &[f64; 5]) -> f64 {
        self.residual_vector(x).norm()
    }
}

/// A flat, reusable buffer of samples with the counts of what was dropped, plus the scratch
/// the samplers need. One per thread; every sampler replaces its content.
#[derive(Clone, Debug, Default)]
pub struct SampleBuffer {
    /// The samples, in the sampler's deterministic order.
    pub samples: Vec<NormalVariationSample>,
    /// Pairs dropped: coincident points (`e = 0`) or a weight that was undefined, not positive
    /// or not finite.
    pub dropped: usize,
    /// Degenerate faces skipped ([`OneRingSampler`] only).
    pub skipped_faces: usize,
    local_pos: Vec<Vec3>,
    local_normal: Vec<Vector2<f64>>,
    ring_area: Vec<f64>,
}

impl SampleBuffer {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of samples.
    #[inline]
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there is no sample.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Removes every sample and resets the counts, keeping the allocations.
    pub fn clear(&mut self) {
        self.samples.clear();
        self.dropped = 0;
        self.skipped_faces = 0;
    }

    /// Clears, then projects every point of `nb` into `frame` once, so that each pair costs two
    /// subtractions.
    fn prepare(&mut self, nb: &Neighborhood, frame: &Frame) {
        self.clear();
        self.local_pos.clear();
        self.local_pos
            .extend(nb.offsets.iter().map(|o| frame.local(o)));
        self.local_normal.clear();
        self.local_normal.extend(
            nb.normals
                .iter()
                .map(|n| Vector2::new(n.dot(&frame.u), n.dot(&frame.v))),
        );
    }

    /// Emits the sample of entries `(i, j)` of `nb` (after [`SampleBuffer::prepare`]).
    #[inline(always)]
    fn push_pair<W: GeometricWeight + ?Sized>(
        &mut self,
        nb: &Neighborhood,
        i: usize,
        j: usize,
        weight: &W,
    ) {
        let a = self.local_pos[j] - self.local_pos[i];
        let pair = PairGeometry {
            length_squared: a.norm_squared(),
            distances: [nb.distances[i], nb.distances[j]],
            voronoi_area: None,
            spacing: nb.mean_knn_distance,
        };
        self.push_checked(
            a,
            self.local_normal[j] - self.local_normal[i],
            [i as u32, j as u32],
            !(nb.core[i] && nb.core[j]),
            &pair,
            weight,
        );
    }

    #[inline(always)]
    fn push_checked<W: GeometricWeight + ?Sized>(
        &mut self,
        a: Vec3,
        b: Vector2<f64>,
        points: [u32; 2],
        leverage_candidate: bool,
        pair: &PairGeometry,
        weight: &W,
    ) {
        let w = if pair.length_squared > 0.0 {
            weight.weight(pair)
        } else {
            None
        };
        match w {
            Some(w) if w > 0.0 && w.is_finite() => self.samples.push(NormalVariationSample {
                a,
                b,
                points,
                leverage_candidate,
                weight: w,
            }),
            _ => self.dropped += 1,
        }
    }
}

/// Turns a [`Neighborhood`] into normal-variation samples (thesis §5.1.1).
///
/// The neighbourhood is normally pruned first ([`Pruning`](crate::neighborhood::Pruning)).
/// `frame` is the centre's frame (usually [`Neighborhood::centre_frame`]); every coordinate of a
/// sample is taken in it, so samples are invariant under rigid motions that carry the frame
/// along. Implementations replace the content of `out`, emit pairs in a deterministic order,
/// give each the prior weight `weight` assigns, and drop (counting them in
/// [`SampleBuffer::dropped`]) pairs of coincident points and pairs whose weight is undefined.
pub trait Sampler: Send + Sync {
    /// The name on the command line (`--sampler`).
    fn name(&self) -> &'static str;

    /// Fills `out` with the samples of `nb`.
    fn sample<W: GeometricWeight + ?Sized>(
        &self,
        nb: &Neighborhood,
        frame: &Frame,
        weight: &W,
        out: &mut SampleBuffer,
    );

    /// The samples of [`Sampler::sample`] thinned to about `budget` by
    /// [`thin_samples`]'s rule (keep the pairs whose entry indices differ by a
    /// multiple of a stride `s`); returns `s`. The default samples everything and thins; a
    /// sampler that knows its pair count beforehand generates only the kept pairs (the dense
    /// sampler does: `s = ceil(P / budget)` with `P = n (n - 1) / 2` its candidate pairs, which
    /// equals the default's stride unless some pairs are dropped as degenerate).
    fn sample_thinned<W: GeometricWeight + ?Sized>(
        &self,
        nb: &Neighborhood,
        frame: &Frame,
        weight: &W,
        out: &mut SampleBuffer,
        budget: usize,
    ) -> usize {
        self.sample(nb, frame, weight, out);
        thin_samples(&mut out.samples, budget)
    }

    /// Whether the sampler gives its pairs a [`PairGeometry::voronoi_area`]. The samplers of
    /// support regions do not.
    fn provides_voronoi_area(&self) -> bool {
        false
    }

    /// Checks that `weight` can be computed for this sampler's samples (an estimator calls it
    /// once, on construction, so that a weight that would drop every sample is an error, not a
    /// silent empty fit).
    fn check_weight<W: GeometricWeight + ?Sized>(&self, weight: &W) -> Result<()> {
        if weight.needs_voronoi_area() && !self.provides_voronoi_area() {
            return Err(Error::InvalidParameter {
                name: "weight",
                reason: format!(
                    "the `{}` weight needs one-ring Voronoi areas, which the `{}` sampler does not provide",
                    weight.name(),
                    self.name()
                ),
            });
        }
        Ok(())
    }
}

/// All unordered pairs of points of the support, the centre included: `n (n - 1) / 2` samples
/// for `n` points, in the order `(0, 1), (0, 2), ..., (1, 2), ...` with `e = p_j - p_i`, `i < j`
/// (thesis §5.1.1: the default, "dense sampling", more accurate than edges on irregular and
/// noisy meshes).
///
/// ```
/// use curvest::fit::{DenseSampler, SampleBuffer, Sampler, Uniform};
/// use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, TriMesh};
/// use curvest::neighborhood::{MeshSupport, Neighborhood, SupportOptions, SupportRegion};
/// let m = TriMesh::new(
///     vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.), Point3::new(1., 1., 0.)],
///     vec![[0, 1, 2], [1, 3, 2]],
/// ).unwrap();
/// let g = MeshGeometry::new(&m, NormalWeighting::Area);
/// let support = MeshSupport::new(&g, SupportOptions::default());
/// let (mut scratch, mut nb, mut out) = (support.scratch(), Neighborhood::new(), SampleBuffer::new());
/// support.gather(0, &mut scratch, &mut nb);
/// DenseSampler.sample(&nb, &nb.centre_frame().unwrap(), &Uniform, &mut out);
/// assert_eq!(out.len(), 6); // 4 points, 4 * 3 / 2 pairs
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DenseSampler;

impl Sampler for DenseSampler {
    fn name(&self) -> &'static str {
        "dense"
    }

    fn sample<W: GeometricWeight + ?Sized>(
        &self,
        nb: &Neighborhood,
        frame: &Frame,
        weight: &W,
        out: &mut SampleBuffer,
    ) {
        out.prepare(nb, frame);
        let n = nb.len();
        out.samples.reserve(n * n.saturating_sub(1) / 2);
        for i in 0..n {
            for j in i + 1..n {
                out.push_pair(nb, i, j, weight);
            }
        }
    }

    /// Only the pairs `(i, j)`, `i < j`, with `j - i` a multiple of the stride, generated
    /// directly (the support's other pairs are never formed).
    fn sample_thinned<W: GeometricWeight + ?Sized>(
        &self,
        nb: &Neighborhood,
        frame: &Frame,
        weight: &W,
        out: &mut SampleBuffer,
        budget: usize,
    ) -> usize {
        let n = nb.len();
        let pairs = n * n.saturating_sub(1) / 2;
        let stride = thinning_stride(pairs, budget);
        out.prepare(nb, frame);
        out.samples.reserve(pairs / stride + n);
        for i in 0..n {
            for j in (i + stride..n).step_by(stride) {
                out.push_pair(nb, i, j, weight);
            }
        }
        stride
    }
}

/// The mesh edges with both ends in the (pruned) support, in the order of
/// [`Neighborhood::edges`], each with `e = p_b - p_a` for its entries `a < b` (thesis §5.1.1,
/// "edge sampling", about 3-4 times faster than dense). On a neighbourhood without edges (a
/// point cloud) it falls back to the pairs `(centre, j)` for every other point `j`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EdgeSampler;

impl Sampler for EdgeSampler {
    fn name(&self) -> &'static str {
        "edge"
    }

    fn sample<W: GeometricWeight + ?Sized>(
        &self,
        nb: &Neighborhood,
        frame: &Frame,
        weight: &W,
        out: &mut SampleBuffer,
    ) {
        out.prepare(nb, frame);
        if nb.has_edges {
            out.samples.reserve(nb.edges.len());
            for e in &nb.edges {
                out.push_pair(nb, e[0] as usize, e[1] as usize, weight);
            }
        } else {
            CentrePairSampler { core_only: false }.push_all(nb, weight, out);
        }
    }
}

/// The pairs `(centre, j)`, `e = p_j - p_centre`, for every other point `j` of the support, or
/// only for the core (`core_only`). With `core_only` on a point cloud and
/// [`InverseSquaredDistance`](super::InverseSquaredDistance) this is the initial fit of thesis
/// §5.1.4 (the `K` nearest, weighted by the inverse squared distance).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CentrePairSampler {
    /// Only pairs with a core point.
    pub core_only: bool,
}

impl CentrePairSampler {
    fn push_all<W: GeometricWeight + ?Sized>(
        &self,
        nb: &Neighborhood,
        weight: &W,
        out: &mut SampleBuffer,
    ) {
        for j in 1..nb.len() {
            if !self.core_only || nb.core[j] {
                out.push_pair(nb, 0, j, weight);
            }
        }
    }
}

impl Sampler for CentrePairSampler {
    fn name(&self) -> &'static str {
        if self.core_only {
            "centre-core-pairs"
        } else {
            "centre-pairs"
        }
    }

    fn sample<W: GeometricWeight + ?Sized>(
        &self,
        nb: &Neighborhood,
        frame: &Frame,
        weight: &W,
        out: &mut SampleBuffer,
    ) {
        out.prepare(nb, frame);
        self.push_all(nb, weight, out);
    }
}

/// The support-region samplers by name, for the command line (`--sampler dense|edge`);
/// dispatches to the typed samplers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SamplerKind {
    /// [`DenseSampler`] (the thesis's default).
    #[default]
    Dense,
    /// [`EdgeSampler`].
    Edge,
}

impl SamplerKind {
    /// Every kind.
    pub const ALL: [SamplerKind; 2] = [Self::Dense, Self::Edge];

    /// The kind with this [`Sampler::name`].
    ///
    /// ```
    /// use curvest::fit::SamplerKind;
    /// assert_eq!(SamplerKind::from_name("edge")?, SamplerKind::Edge);
    /// assert!(SamplerKind::from_name("sparse").is_err());
    /// # Ok::<(), curvest::Error>(())
    /// ```
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| Error::InvalidParameter {
                name: "sampler",
                reason: format!("unknown sampler `{name}` (known: dense, edge)"),
            })
    }
}

impl Sampler for SamplerKind {
    fn name(&self) -> &'static str {
        match self {
            Self::Dense => DenseSampler.name(),
            Self::Edge => EdgeSampler.name(),
        }
    }

    fn sample<W: GeometricWeight + ?Sized>(
        &self,
        nb: &Neighborhood,
        frame: &Frame,
        weight: &W,
        out: &mut SampleBuffer,
    ) {
        match self {
            Self::Dense => DenseSampler.sample(nb, frame, weight, out),
            Self::Edge => EdgeSampler.sample(nb, frame, weight, out),
        }
    }

    fn sample_thinned<W: GeometricWeight + ?Sized>(
        &self,
        nb: &Neighborhood,
        frame: &Frame,
        weight: &W,
        out: &mut SampleBuffer,
        budget: usize,
    ) -> usize {
        match self {
            Self::Dense => DenseSampler.sample_thinned(nb, frame, weight, out, budget),
            Self::Edge => EdgeSampler.sample_thinned(nb, frame, weight, out, budget),
        }
    }
}

/// The samples of the one-ring fit (thesis ch. 4, §4.2): every edge of the one-ring of a mesh
/// vertex `c`, both the edges incident to `c` and the opposite edges of its faces.
///
/// * Incident edge `(c, x)`: `e = p_x - p_c`, `dn = n_x - n_c`, with
///   `voronoi_area` = the sum of the mixed Voronoi areas at `c`'s corner of the (one or two)
///   faces around `c` that contain the edge.
/// * Opposite edge `(x, y)` of a face `(c, x, y)` (in the face's winding order): `e = p_y - p_x`,
///   `dn = n_y - n_x`, with `voronoi_area` = that face's mixed Voronoi area at `c`'s corner.
///
/// With [`VoronoiOverLengthSquared`](super::VoronoiOverLengthSquared) this is eq. 4.6's
/// `W_i = (sum VA_j) / l_i^2`. Degenerate faces ([`MeshGeometry::face_ok`]) are skipped and
/// counted in [`SampleBuffer::skipped_faces`]; an incident edge all of whose faces are
/// degenerate gives no sample. Incident edges come first, in one-ring order, then opposite edges
/// in the order of the incident faces. `points` holds mesh vertex indices; no sample is a
/// leverage candidate; the distances given to the weight are Euclidean distances to `c`.
///
/// ```
/// use curvest::fit::{OneRingSampler, SampleBuffer, VoronoiOverLengthSquared};
/// use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, TriMesh};
/// // one right isosceles triangle with the right angle at vertex 0 (Voronoi area 1/4 there)
/// let m = TriMesh::new(
///     vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.)],
///     vec![[0, 1, 2]],
/// ).unwrap();
/// let g = MeshGeometry::new(&m, NormalWeighting::Area);
/// let mut out = SampleBuffer::new();
/// OneRingSampler::new(&g).sample(0, &g.frame(0).unwrap(), &VoronoiOverLengthSquared, &mut out);
/// let w: Vec<f64> = out.samples.iter().map(|s| s.weight).collect();
/// // edges 0-1 and 0-2: (1/4) / 1; the opposite edge 1-2: (1/4) / 2
/// assert_eq!(w, vec![0.25, 0.25, 0.125]);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct OneRingSampler<'g> {
    geometry: &'g MeshGeometry<'g>,
}

impl<'g> OneRingSampler<'g> {
    /// A sampler over `geometry` (its positions, vertex normals, corner areas and topology).
    pub fn new(geometry: &'g MeshGeometry<'g>) -> Self {
        Self { geometry }
    }

    /// Fills `out` with the one-ring samples of vertex `centre`, in `frame` (the centre's).
    ///
    /// # Panics
    /// If `centre` is not a vertex of the mesh.
    pub fn sample<W: GeometricWeight + ?Sized>(
        &self,
        centre: usize,
        frame: &Frame,
        weight: &W,
        out: &mut SampleBuffer,
    ) {
        let g = self.geometry;
        let pos = &g.mesh.positions;
        let nrm = &g.vertex_normals;
        let ring = g.topology.one_ring.row(centre);
        out.clear();
        out.ring_area.clear();
        out.ring_area.resize(ring.len(), 0.0);
        let corner = |f: usize| {
            let t = g.mesh.triangles[f];
            let k = t.iter().position(|&x| x as usize == centre).unwrap_or(0);
            (t[(k + 1) % 3], t[(k + 2) % 3], g.corner_areas[f][k])
        };
        let faces = g.topology.vertex_faces.row(centre);
        for &f in faces {
            let f = f as usize;
            if !g.face_ok(f) {
                out.skipped_faces += 1;
                continue;
            }
            let (x, y, va) = corner(f);
            for z in [x, y] {
                if let Some(s) = ring.iter().position(|&r| r == z) {
                    out.ring_area[s] += va;
                }
            }
        }
        let pc = pos[centre];
        let sample = |a: usize, b: usize, va: f64, out: &mut SampleBuffer| {
            let e = frame.local(&(pos[b] - pos[a]));
            let dn = nrm[b] - nrm[a];
            let pair = PairGeometry {
                length_squared: e.norm_squared(),
                distances: [(pos[a] - pc).norm(), (pos[b] - pc).norm()],
                voronoi_area: Some(va),
                spacing: 0.0,
            };
            out.push_checked(
                e,
                Vector2::new(dn.dot(&frame.u), dn.dot(&frame.v)),
                [a as u32, b as u32],
                false,
                &pair,
                weight,
            );
        };
        for (s, &x) in ring.iter().enumerate() {
            let va = out.ring_area[s];
            if va > 0.0 {
                sample(centre, x as usize, va, out);
            }
        }
        for &f in faces {
            let f = f as usize;
            if g.face_ok(f) {
                let (x, y, va) = corner(f);
                sample(x as usize, y as usize, va, out);
            }
        }
    }
}

/// Thins `samples` to about `budget` when there are more: with `s = ceil(len / budget)`, keeps
/// the samples whose two entry indices `[i, j]` differ by a multiple of `s`. For the dense
/// sampler's pairs of `n` points (about `n^2 / 2`) that keeps about `n^2 / (2 s)` pairs, every
/// point paired with about `n / s` partners spread over the whole support (entries are in
/// breadth-first order, near to far), so the long baselines that carry the curvature stay and
/// every point's noise still enters. Deterministic; in place, order kept. Returns `s`.
pub fn thin_samples(samples: &mut Vec<NormalVariationSample>, budget: usize) -> usize {
    let stride = thinning_stride(samples.len(), budget);
    if stride > 1 {
        let s32 = stride as u32;
        samples.retain(|s| s.points[1].abs_diff(s.points[0]) % s32 == 0);
    }
    stride
}

/// The stride of [`thin_samples`] for `len` samples and a `budget` (at least 1):
/// `ceil(len / budget)`, or 1 when `len <= budget`.
pub fn thinning_stride(len: usize, budget: usize) -> usize {
    let budget = budget.max(1);
    if len <= budget {
        1
    } else {
        len.div_ceil(budget)
    }
}

#[cfg(test)]
#[path = "samples_tests.rs"]
mod tests;
