//! The neighbourhood of one centre point, and the trait of its providers.

use crate::geometry::{Frame, Vec3};

/// The support region of one centre vertex or point, as plain parallel arrays.
///
/// Entry `0` is always the centre itself; entries are in a deterministic order fixed by the
/// provider. For every entry `k`:
/// * `points[k]`: the index of the point in the mesh or cloud;
/// * `offsets[k] = p_k - p_centre` (world axes; `offsets[0] = 0`);
/// * `normals[k]`: its unit normal (zero if it has none);
/// * `distances[k]`: its distance to the centre, geodesic (Dijkstra along mesh edges, limited
///   to the support) on meshes, Euclidean on clouds; `distances[0] = 0`;
/// * `core[k]`: whether it belongs to the trusted core, the one-ring on meshes or the `K`
///   nearest on clouds (the centre is core); a sample with a non-core point is a leverage
///   candidate (DESIGN.md §4);
/// * `min_cos[k]`: the smallest cosine between the centre normal and a normal attached to the
///   point: its own normal and, on meshes, the normals of its non-degenerate incident faces.
///   `-inf` if the point has no normal (such a point is always pruned). Used by [`Pruning`].
///
/// `edges` lists the mesh edges with both ends in the region, each once, as pairs of entry
/// indices `[a, b]` with `a < b`, grouped by `a` in increasing order (within a group in the
/// provider's deterministic order); it is meaningful only when `has_edges` is true (meshes).
///
/// [`Pruning`]: super::Pruning
#[derive(Clone, Debug, Default)]
pub struct Neighborhood {
    /// Index of the centre in the mesh or cloud.
    pub centre: u32,
    /// Indices of the region's points, centre first.
    pub points: Vec<u32>,
    /// `p_k - p_centre` for each point.
    pub offsets: Vec<Vec3>,
    /// Unit normal of each point (zero if none).
    pub normals: Vec<Vec3>,
    /// Distance of each point to the centre (geodesic on meshes, Euclidean on clouds).
    pub distances: Vec<f64>,
    /// Whether each point is in the core (one-ring / `K` nearest, and the centre).
    pub core: Vec<bool>,
    /// Smallest cosine between the centre normal and the normals attached to each point.
    pub min_cos: Vec<f64>,
    /// Mesh edges inside the region, as pairs `[a, b]`, `a < b`, of entry indices.
    pub edges: Vec<[u32; 2]>,
    /// Whether the provider knows edges (meshes) or not (clouds).
    pub has_edges: bool,
    /// `h`, the mean Euclidean distance from the centre to its `K` nearest points (0 if it has
    /// none), or the noise-anchored spacing where that is larger ([`super::anchor`],
    /// [`Neighborhood::noise_anchored`]).
    pub mean_knn_distance: f64,
    /// Whether `mean_knn_distance` is the noise-anchored spacing, larger than the `K`-nearest
    /// distance: the local noise exceeds the local spacing ([`super::anchor`]).
    pub noise_anchored: bool,
    /// The radius `factor x h` of the support ball.
    pub radius: f64,
    /// Whether the centre's normal was replaced by its core's mean normal
    /// ([`crate::neighborhood::SupportOptions::robust_normals`]): `normals[0]` is then that
    /// mean, not the centre's own normal.
    pub centre_normal_replaced: bool,
    pub(super) remap: Vec<u32>,
}

impl Neighborhood {
    /// An empty neighbourhood, to be filled by [`SupportRegion::gather`] and reused.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of points, the centre included.
    #[inline]
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the region holds no point at all (not even a centre: a fresh value).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Number of points in the core, the centre included.
    pub fn core_count(&self) -> usize {
        self.core.iter().filter(|&&c| c).count()
    }

    /// The centre's normal (zero if it has none or the region is empty).
    pub fn centre_normal(&self) -> Vec3 {
        self.normals.first().copied().unwrap_or_else(Vec3::zeros)
    }

    /// The frame [`Frame::from_normal`] of the centre's normal, or `None` if it has none.
    pub fn centre_frame(&self) -> Option<Frame> {
        let n = self.centre_normal();
        (n != Vec3::zeros()).then(|| Frame::from_normal(n))
    }

    /// Empties every array and resets the scalars, keeping the allocations.
    pub fn clear(&mut self) {
        self.points.clear();
        self.offsets.clear();
        self.normals.clear();
        self.distances.clear();
        self.core.clear();
        self.min_cos.clear();
        self.edges.clear();
        self.has_edges = false;
        self.centre_normal_replaced = false;
        self.noise_anchored = false;
        self.mean_knn_distance = 0.0;
        self.radius = 0.0;
    }

    /// Appends a point (distance and `min_cos` to be filled by the provider).
    #[inline]
    pub(super) fn push(&mut self, index: u32, offset: Vec3, normal: Vec3, core: bool) {
        self.points.push(index);
        self.offsets.push(offset);
        self.normals.push(normal);
        self.core.push(core);
    }

    /// The distance to the surface's other side: the smallest `|offsets[k]|` over the points
    /// whose normal opposes the centre's (`n_k . n_0 < 0`, more than 90 degrees) and that lie
    /// behind the centre's tangent plane (`offsets[k] . n_0 < 0`), as the far sheet of a thin
    /// plate or the far wall of a thin tube does; infinity where there is none (or the centre
    /// has no normal). A region that holds such a point mixes two sheets of the surface, and
    /// which of the points between them the pruning keeps is decided by the noise
    /// (docs/robustness.md, "Continuity").
    pub fn other_side_distance(&self) -> f64 {
        let n0 = self.centre_normal();
        if n0 == Vec3::zeros() {
            return f64::INFINITY;
        }
        (1..self.len())
            .filter(|&k| self.normals[k].dot(&n0) < 0.0 && self.offsets[k].dot(&n0) < 0.0)
            .map(|k| self.offsets[k].norm())
            .fold(f64::INFINITY, f64::min)
    }

    /// Fills `self` with the entries `k` of `src` for which `keep(src, k)` is true (the centre,
    /// entry 0, always), in order, with `edges` renumbered (edges with a dropped end are left
    /// out) and the scalars copied: the same result as `self.clone_from(src)` followed by
    /// [`Neighborhood::retain_points`], without copying the dropped entries. Allocation-free
    /// once warm.
    pub fn subset_of(&mut self, src: &Neighborhood, keep: impl Fn(&Neighborhood, usize) -> bool) {
        self.clear();
        self.centre = src.centre;
        self.has_edges = src.has_edges;
        self.mean_knn_distance = src.mean_knn_distance;
        self.noise_anchored = src.noise_anchored;
        self.radius = src.radius;
        self.centre_normal_replaced = src.centre_normal_replaced;
        self.remap.clear();
        for k in 0..src.len() {
            if k == 0 || keep(src, k) {
                self.remap.push(self.points.len() as u32);
                self.points.push(src.points[k]);
                self.offsets.push(src.offsets[k]);
                self.normals.push(src.normals[k]);
                self.core.push(src.core[k]);
                if let Some(&d) = src.distances.get(k) {
                    self.distances.push(d);
                }
                if let Some(&c) = src.min_cos.get(k) {
                    self.min_cos.push(c);
                }
            } else {
                self.remap.push(u32::MAX);
            }
        }
        for e in &src.edges {
            let (a, b) = (self.remap[e[0] as usize], self.remap[e[1] as usize]);
            if a != u32::MAX && b != u32::MAX {
                self.edges.push([a, b]);
            }
        }
    }

    /// Keeps the entries `k` for which `keep(self, k)` is true (the centre, entry 0, is always
    /// kept), compacting every array in place, in order, and renumbering `edges` (edges with a
    /// removed end are dropped). Returns the number of entries removed. Allocation-free once
    /// warm.
    pub fn retain_points(&mut self, keep: impl Fn(&Neighborhood, usize) -> bool) -> usize {
        let n = self.len();
        let mut remap = std::mem::take(&mut self.remap);
        remap.clear();
        let mut next = 0u32;
        for k in 0..n {
            if k == 0 || keep(self, k) {
                remap.push(next);
                next += 1;
            } else {
                remap.push(u32::MAX);
            }
        }
        self.remap = remap;
        let kept = next as usize;
        if kept == n {
            return 0;
        }
        for k in 0..n {
            let t = self.remap[k];
            if t != u32::MAX {
                let t = t as usize;
                self.points[t] = self.points[k];
                self.offsets[t] = self.offsets[k];
                self.normals[t] = self.normals[k];
                if k < self.distances.len() {
                    self.distances[t] = self.distances[k];
                }
                if k < self.min_cos.len() {
                    self.min_cos[t] = self.min_cos[k];
                }
                self.core[t] = self.core[k];
            }
        }
        self.points.truncate(kept);
        self.offsets.truncate(kept);
        self.normals.truncate(kept);
        self.distances.truncate(kept);
        self.min_cos.truncate(kept);
        self.core.truncate(kept);
        let remap = &self.remap;
        self.edges.retain_mut(|e| {
            let (a, b) = (remap[e[0] as usize], remap[e[1] as usize]);
            *e = [a, b];
            a != u32::MAX && b != u32::MAX
        });
        n - kept
    }
}

/// A provider of support regions: fills a [`Neighborhood`] for any centre.
///
/// Providers are shared by reference between threads; each thread asks for its own
/// [`SupportRegion::Scratch`] once (for example in rayon's `map_init`) and reuses it, so that
/// [`SupportRegion::gather`] does not allocate once the buffers have grown.
pub trait SupportRegion: Sync {
    /// Per-thread working memory.
    type Scratch: Send;

    /// Fresh working memory for one thread.
    fn scratch(&self) -> Self::Scratch;

    /// Number of points (valid centres are `0..len()`).
    fn len(&self) -> usize;

    /// Whether there are no points.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Replaces the content of `out` with the support region of `centre`.
    ///
    /// # Panics
    /// If `centre >= self.len()`, or if `scratch` comes from a different provider.
    fn gather(&self, centre: usize, scratch: &mut Self::Scratch, out: &mut Neighborhood);

    /// The spacing `h` of `centre` ([`Neighborhood::mean_knn_distance`] of its region). The
    /// default gathers the whole region; providers override it with the `K`-nearest step alone.
    fn spacing(&self, centre: usize, scratch: &mut Self::Scratch) -> f64 {
        let mut nb = Neighborhood::new();
        self.gather(centre, scratch, &mut nb);
        nb.mean_knn_distance
    }

    /// An order in which to visit the centres so that consecutive ones are close in space (a
    /// permutation of `0..len()`), when the provider knows one cheaper to follow than the index
    /// order; `None` (the default) means the index order. Results must not depend on it.
    fn visit_order(&self) -> Option<&[u32]> {
        None
    }
}

/// The cosine below which the outlier guard of
/// [`crate::neighborhood::SupportOptions::robust_normals`] replaces a centre normal by the mean
/// normal of its core: `1 / sqrt 2`, 45 degrees. The core (the one-ring, or the `K` nearest on
/// a cloud) lies within about `h` of the centre, where a smooth surface turns by about
/// `kappa h`, a few degrees on any mesh that resolves its curvature, so 45 degrees between the
/// centre's normal and the core's is an outlier, not curvature. Measured (examples/adaptive_compare.rs of commit cc2b691, `tail
/// 5000 0.2` over seeds 1-5, `crease`, `AD_MID` bench): at 90 degrees the 20%-noise UV
/// sphere's tilted polar normals stay (p99 of `|dH|` 1.03 at seed 1, the best other method
/// 0.96); at 60 degrees the sphere is won at 3 of 5 seeds; at 45 degrees at all 5 (0.62-0.83
/// against 0.91-1.16), with the chamfered box's crease table unchanged at 0-5% noise and the
/// `AD_MID` cells within 4% of 60 degrees'; at 30 degrees the elliptic cone's tail is worse
/// (11.5 against 10.7 at seed 1) and one `AD_MID` p99 1.14x.
pub const CENTRE_NORMAL_MIN_COS: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// The centre normal the outlier guard of [`crate::neighborhood::SupportOptions::robust_normals`]
/// puts in place of `nc`: with `m` the sum of the unit normals of the centre's core, `m / |m|`
/// when `nc` is nonzero and `nc . m < c |m|`, `c` = [`CENTRE_NORMAL_MIN_COS`] (more than 45
/// degrees between them); `None` (keep `nc`) otherwise, or when `m` is zero or not finite.
pub fn replaced_centre_normal(nc: Vec3, m: Vec3) -> Option<Vec3> {
    let norm = m.norm();
    let outlier = nc.dot(&m) < CENTRE_NORMAL_MIN_COS * norm;
    (nc != Vec3::zeros() && outlier && norm > 0.0 && norm.is_finite()).then(|| m / norm)
}
