//! Support regions around a vertex or point: which points a per-vertex fit looks at, their
//! distances to the centre, and which of them form the trusted core.
//!
//! The robust fit (thesis ch. 5) works on a [`Neighborhood`]: a plain struct of point indices,
//! positions relative to the centre, normals, distances to the centre and core flags, filled by a
//! [`SupportRegion`] provider. Two providers exist:
//! * [`MeshSupport`]: the support of thesis §5.1.3 on a triangle mesh, grown over mesh edges,
//!   with local geodesic (Dijkstra) distances; the core is the one-ring;
//! * [`CloudSupport`]: the same support on a point cloud, from any [`SpatialIndex`] (a kd-tree,
//!   or the [`BruteForceIndex`] used in tests), with Euclidean distances; the core is the `K`
//!   nearest points.
//!
//! The samplers and the fit see only the [`Neighborhood`], so a new kind of surface needs only a
//! new provider. [`Pruning`] then drops points whose normals turn away from the centre's
//! (thesis §5.1.1).
//!
//! Per-vertex work allocates nothing once warm: every provider hands out a per-thread scratch
//! ([`SupportRegion::scratch`]), for `rayon`'s `map_init`, and the [`Neighborhood`] itself is
//! reused across vertices.

pub mod anchor;
mod cloud;
mod geodesic;
mod mesh;
mod options;
mod prune;
mod region;
mod stamp;
#[cfg(test)]
pub(crate) mod test_meshes;
#[cfg(test)]
mod tests;

pub use anchor::{
    anchor_mesh, anchor_mesh_with_noise, mesh_noise_of, AnchoredSpacing, NoiseAnchor,
};
pub use cloud::{CloudScratch, CloudSupport};
pub use geodesic::LocalDijkstra;
pub use mesh::{MeshScratch, MeshSupport, MAX_GROWN_VALENCE};
pub use options::SupportOptions;
pub use prune::Pruning;
pub use region::{replaced_centre_normal, Neighborhood, SupportRegion, CENTRE_NORMAL_MIN_COS};
pub use stamp::StampSet;

use crate::geometry::Point3;

/// One result of a [`SpatialIndex`] query: a point's index and its squared Euclidean distance
/// to the query position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Index of the point in the indexed point set.
    pub index: u32,
    /// Squared Euclidean distance `|p_index - q|^2` to the query position `q`.
    pub distance_squared: f64,
}

impl Hit {
    /// Orders hits by distance, then by index: the deterministic order [`CloudSupport`] sorts
    /// every query result into, so that an index may return its hits in any order.
    #[inline]
    pub fn cmp_by_distance(&self, other: &Hit) -> std::cmp::Ordering {
        self.distance_squared
            .total_cmp(&other.distance_squared)
            .then(self.index.cmp(&other.index))
    }
}

/// The two queries a point-cloud support region needs from a spatial index (a kd-tree, a grid,
/// or brute force).
///
/// Both methods replace the content of `out` with their hits, in any order (callers sort them
/// with [`Hit::cmp_by_distance`]). The indexed points include the query point itself when it is
/// one of them: implementations must not filter it out (the caller does, by index).
/// Implementations must be deterministic: the same query on the same index gives the same set.
pub trait SpatialIndex: Send + Sync {
    /// The `k` points nearest to `query` (all of them if the index holds fewer than `k`). Among
    /// points at the same distance, any deterministic choice is allowed.
    fn k_nearest(&self, query: &Point3, k: usize, out: &mut Vec<Hit>);

    /// Every point whose Euclidean distance to `query` is at most `radius` (inclusive:
    /// `|p - q|^2 <= radius^2`).
    fn within_radius(&self, query: &Point3, radius: f64, out: &mut Vec<Hit>);

    /// A permutation of the point indices in which consecutive points are close in space (for
    /// a kd-tree: the order of its leaves), if the index has one. Visiting centres in this order
    /// keeps the index's nodes and the points' data in cache; it never changes a result.
    fn locality_order(&self) -> Option<&[u32]> {
        None
    }
}

/// A [`SpatialIndex`] that scans every point, `O(#P)` per query. Exact and simple: the reference
/// the kd-tree is tested against, and fine for small clouds.
///
/// ```
/// use curvest::geometry::Point3;
/// use curvest::neighborhood::{BruteForceIndex, SpatialIndex};
/// let p = vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(3., 0., 0.)];
/// let index = BruteForceIndex::new(&p);
/// let mut hits = Vec::new();
/// index.k_nearest(&Point3::new(0.9, 0., 0.), 2, &mut hits);
/// hits.sort_by(|a, b| a.cmp_by_distance(b));
/// assert_eq!(hits.iter().map(|h| h.index).collect::<Vec<_>>(), vec![1, 0]);
/// index.within_radius(&Point3::origin(), 1.0, &mut hits);
/// assert_eq!(hits.len(), 2);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct BruteForceIndex<'a> {
    points: &'a [Point3],
}

impl<'a> BruteForceIndex<'a> {
    /// An index over `points` (borrowed; indices are positions in the slice).
    pub fn new(points: &'a [Point3]) -> Self {
        Self { points }
    }
}

impl SpatialIndex for BruteForceIndex<'_> {
    fn k_nearest(&self, query: &Point3, k: usize, out: &mut Vec<Hit>) {
        out.clear();
        out.extend(self.points.iter().enumerate().map(|(i, p)| Hit {
            index: i as u32,
            distance_squared: (p - query).norm_squared(),
        }));
        if k < out.len() {
            out.select_nth_unstable_by(k, Hit::cmp_by_distance);
            out.truncate(k);
        }
    }

    fn within_radius(&self, query: &Point3, radius: f64, out: &mut Vec<Hit>) {
        out.clear();
        let r2 = radius * radius;
        out.extend(
            self.points
                .iter()
                .enumerate()
                .map(|(i, p)| Hit {
                    index: i as u32,
                    distance_squared: (p - query).norm_squared(),
                })
                .filter(|h| h.distance_squared <= r2),
        );
    }
}
