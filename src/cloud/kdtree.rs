//! A static kd-tree over a point cloud (k nearest and radius queries), on kiddo 6.
//!
//! # Choice of tree
//! The tree is kiddo's [`kiddo::ImmutableKdTree`] (`f64`, 3 dimensions, 32 points per bucket,
//! Eytzinger-ordered stems, arena leaves). A cloud is known up front and never edited, so the
//! immutable layout fits: it is built in one pass by median splits (balanced, depth
//! `log2(#P / 32)`), its stems are one contiguous array in breadth-first (Eytzinger) order,
//! which keeps the top of the tree in cache for millions of points, and its leaves are "soft"
//! buckets: a bucket that cannot be split because all its points are equal along the split
//! axis simply grows. This last point matters: kiddo's mutable trees have hard bucket limits
//! and fail to insert more than a bucket's worth of identical points, while the immutable
//! tree accepts any number of duplicates (tested with 1000 copies of one point, alone and mixed
//! into a cloud). Construction runs on the current rayon pool above kiddo's threshold
//! (262,144 points) and is deterministic (same tree for any thread count).
//!
//! # Queries
//! Distances are Euclidean (kiddo computes squared distances; we take the root). Results are
//! sorted by `(distance, index)`, so ties (coincident points) come out in index order and the
//! output does not depend on the tree's internal order. The tree is `Sync`: query it from many
//! threads at once; [`KdTree::all_k_nearest`] does so for a whole cloud, running the queries
//! in the tree's leaf order (neighbouring queries touch the same nodes, which halved its
//! time on 1M points against the input order of a randomly ordered cloud) and gathering the
//! rows back into input order.

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::geometry::Point3;

/// Coordinates beyond this magnitude are rejected: squared distances of such points could
/// overflow `f64` (`(2 * 1e150)^2 * 3 < 1.8e308`), and kiddo reserves `f64::MAX` as a
/// sentinel.
pub const MAX_COORDINATE: f64 = 1e150;

/// A kd-tree over a fixed set of points, answering k-nearest and radius queries.
///
/// Items are the indices of the points in the slice given to [`KdTree::new`], as `u32`.
///
/// ```
/// use curvest::cloud::KdTree;
/// use curvest::geometry::Point3;
///
/// let pts = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(3.0, 0.0, 0.0)];
/// let tree = KdTree::new(&pts).unwrap();
/// let mut out = Vec::new();
/// tree.k_nearest_into(&Point3::new(0.9, 0.0, 0.0), 2, &mut out);
/// assert_eq!(out[0].0, 1);
/// assert_eq!(out[1].0, 0);
/// assert!((out[1].1 - 0.9).abs() < 1e-12);
/// tree.within_radius_into(&Point3::new(0.0, 0.0, 0.0), 1.0, &mut out);
/// assert_eq!(out.iter().map(|r| r.0).collect::<Vec<_>>(), vec![0, 1]);
/// ```
pub struct KdTree {
    tree: ImmutableKdTree<f64, 3>,
    points: Vec<[f64; 3]>,
    /// The items in the tree's leaf order (a spatially coherent order of the points).
    leaf_order: Vec<u32>,
}

impl std::fmt::Debug for KdTree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KdTree")
            .field("len", &self.points.len())
            .field("leaves", &self.tree.leaf_count())
            .finish()
    }
}

impl KdTree {
    /// Builds the tree over `points` (copied; `#P <= u32::MAX`).
    ///
    /// # Errors
    /// [`Error::InvalidMesh`] if `points` is empty, has more than `u32::MAX` points, or has a
    /// coordinate that is not finite or exceeds [`MAX_COORDINATE`] in magnitude (the message
    /// names the first such point).
    pub fn new(points: &[Point3]) -> Result<Self> {
        if points.is_empty() {
            return Err(Error::InvalidMesh("empty point cloud".into()));
        }
        if points.len() > u32::MAX as usize {
            return Err(Error::InvalidMesh(format!(
                "{} points: at most {} are supported",
                points.len(),
                u32::MAX
            )));
        }
        if let Some(i) = points
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite() || c.abs() > MAX_COORDINATE))
        {
            let p = points[i];
            return Err(Error::InvalidMesh(format!(
                "point {i} has a non-finite or out-of-range coordinate ({}, {}, {}); \
                 coordinates must be finite and at most {MAX_COORDINATE:e} in magnitude",
                p.x, p.y, p.z
            )));
        }
        let pts: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
        let tree = ImmutableKdTree::<f64, 3>::new_from_slice(&pts)
            .map_err(|e| Error::InvalidMesh(format!("kd-tree construction failed: {e}")))?;
        let leaf_order: Vec<u32> = tree.iter().map(|(item, _)| item).collect();
        // `all_k_nearest` relies on the leaves holding every point exactly once.
        let mut seen = vec![false; pts.len()];
        let permutation = leaf_order.len() == pts.len()
            && leaf_order.iter().all(|&i| {
                seen.get_mut(i as usize)
                    .is_some_and(|s| !std::mem::replace(s, true))
            });
        if !permutation {
            return Err(Error::InvalidMesh(
                "kd-tree construction failed: the leaves do not hold every point once".into(),
            ));
        }
        Ok(Self {
            tree,
            points: pts,
            leaf_order,
        })
    }

    /// Number of points `#P`.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false: a tree has at least one point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Point `i` as given to [`KdTree::new`].
    #[inline]
    pub fn point(&self, i: usize) -> Point3 {
        let p = self.points[i];
        Point3::new(p[0], p[1], p[2])
    }

    /// The `k` points nearest to `query`, written to `out` (cleared first) as
    /// `(index, Euclidean distance)` sorted by `(distance, index)`; fewer than `k` if the tree
    /// has fewer points, none if `k == 0`. A query at a point of the set finds that point at
    /// distance 0 (with `k` or more coincident points, the `k` smallest-distance entries may be
    /// other copies; ties are resolved by index among those kiddo returns).
    ///
    /// kiddo's `nearest_n` returns a fresh `Vec` per call (its API has no into-buffer form), so
    /// one small allocation per query happens inside kiddo; `out` itself is reused.
    pub fn k_nearest_into(&self, query: &Point3, k: usize, out: &mut Vec<(u32, f64)>) {
        out.clear();
        self.visit_k_nearest(query, k, |i, d2| out.push((i, d2.sqrt())));
        sort_results(out);
    }

    /// All points within Euclidean distance `r` of `query` (inclusive: `|p - q| <= r`), written
    /// to `out` (cleared first) as `(index, distance)` sorted by `(distance, index)`. Nothing
    /// if `r` is negative or NaN. No allocation beyond the growth of `out`.
    pub fn within_radius_into(&self, query: &Point3, r: f64, out: &mut Vec<(u32, f64)>) {
        out.clear();
        self.visit_within(query, r, |i, d2| out.push((i, d2.sqrt())));
        sort_results(out);
    }

    /// The `k` nearest points of every point of the tree, in parallel: row `i` is point `i`
    /// itself (distance 0) followed by its `k - 1` nearest other points, sorted by
    /// `(distance, index)`. If point `i` has `k` or more coincident copies the row still starts
    /// with `i` and the rest are copies at distance 0.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`k`) if `k == 0` or `k > #P`.
    pub fn all_k_nearest(&self, k: usize) -> Result<KnnTable> {
        let n = self.len();
        if k == 0 || k > n {
            return Err(Error::InvalidParameter {
                name: "k",
                reason: format!("must be between 1 and the number of points ({n}), got {k}"),
            });
        }
        // Queries run in the tree's leaf order (points close in space one after the other, so
        // the tree's nodes stay in cache), each writing its row straight into the table at the
        // point's own index (no second table and gather pass).
        let mut indices = vec![0u32; n * k];
        let mut distances = vec![0f64; n * k];
        let rows = RowWriter {
            indices: indices.as_mut_ptr(),
            distances: distances.as_mut_ptr(),
        };
        self.leaf_order.par_iter().for_each_init(
            || Vec::with_capacity(k),
            |buf, &i| {
                self.k_nearest_into(&self.point(i as usize), k, buf);
                self_first(i, buf, k);
                // SAFETY: `leaf_order` is a permutation of 0..n (checked in `KdTree::new`), so
                // row `i` (entries i*k .. i*k + k, inside both tables of length n*k) is written
                // by exactly this one call, and no other reference to the tables is alive until
                // the loop has finished.
                unsafe { rows.write(i as usize * k, buf) };
            },
        );
        Ok(KnnTable {
            k,
            indices,
            distances,
        })
    }
}

/// Raw access to the two tables of [`KdTree::all_k_nearest`], for writing disjoint rows from
/// several threads.
struct RowWriter {
    indices: *mut u32,
    distances: *mut f64,
}

// SAFETY: the writer only gives access through `write`, whose callers write disjoint rows.
unsafe impl Sync for RowWriter {}
unsafe impl Send for RowWriter {}

impl RowWriter {
    /// Writes `row` at entry `start` of both tables.
    ///
    /// # Safety
    /// `start + row.len()` must not exceed the tables' length, and no other thread may access
    /// these entries at the same time.
    #[inline]
    unsafe fn write(&self, start: usize, row: &[(u32, f64)]) {
        for (j, &(item, d)) in row.iter().enumerate() {
            // SAFETY: in bounds and unshared, by the caller's contract.
            unsafe {
                *self.indices.add(start + j) = item;
                *self.distances.add(start + j) = d;
            }
        }
    }
}

/// Sorts query results by `(distance, index)`.
#[inline]
fn sort_results(out: &mut [(u32, f64)]) {
    out.sort_unstable_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
}

/// Makes `i` the first entry of a sorted k-nearest row of point `i`: moves it to the front if
/// present; otherwise (more than `k` coincident points) drops the last entry and puts `i`
/// first. The rest keeps its `(distance, index)` order.
pub(super) fn self_first(i: u32, row: &mut Vec<(u32, f64)>, k: usize) {
    match row.iter().position(|r| r.0 == i) {
        Some(pos) => row[..=pos].rotate_right(1),
        None => {
            row.truncate(k - 1);
            row.insert(0, (i, 0.0));
        }
    }
    row[0].1 = 0.0;
}

/// The k nearest neighbours of every point of a cloud, as one flat table with `k` entries per
/// point (fixed stride, so no offsets are needed): row `i` holds
/// `indices[i*k .. (i+1)*k]` and `distances[i*k .. (i+1)*k]`, the point itself first (at
/// distance 0), then its `k - 1` nearest other points sorted by `(distance, index)`.
#[derive(Clone, Debug, PartialEq)]
pub struct KnnTable {
    k: usize,
    indices: Vec<u32>,
    distances: Vec<f64>,
}

impl KnnTable {
    /// Entries per row (the point itself included).
    pub fn k(&self) -> usize {
        self.k
    }

    /// Number of rows (points).
    pub fn len(&self) -> usize {
        self.indices.len().checked_div(self.k).unwrap_or(0)
    }

    /// Whether the table has no row.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// Indices of row `i`: `i` first, then its nearest other points.
    #[inline]
    pub fn indices(&self, i: usize) -> &[u32] {
        &self.indices[i * self.k..(i + 1) * self.k]
    }

    /// Euclidean distances of row `i`, non-decreasing, the first 0.
    #[inline]
    pub fn distances(&self, i: usize) -> &[f64] {
        &self.distances[i * self.k..(i + 1) * self.k]
    }

    /// Row `i` as `(index, distance)` pairs.
    pub fn row(&self, i: usize) -> impl ExactSizeIterator<Item = (u32, f64)> + '_ {
        self.indices(i)
            .iter()
            .copied()
            .zip(self.distances(i).iter().copied())
    }

    /// The table of the first `k` entries of each row: the point itself and its `k - 1`
    /// nearest (for example the K = 6 core of the curvature fit, from the k = 12 table of
    /// the normals). Equal to [`KdTree::all_k_nearest`]`(k)` except possibly in which of
    /// several points exactly tied at the `k`-th distance is kept.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`k`) if `k == 0` or `k > self.k()`.
    pub fn truncated(&self, k: usize) -> Result<KnnTable> {
        if k == 0 || k > self.k {
            return Err(Error::InvalidParameter {
                name: "k",
                reason: format!("must be between 1 and the table's {}, got {k}", self.k),
            });
        }
        let mut indices = Vec::with_capacity(self.len() * k);
        let mut distances = Vec::with_capacity(self.len() * k);
        for i in 0..self.len() {
            indices.extend_from_slice(&self.indices(i)[..k]);
            distances.extend_from_slice(&self.distances(i)[..k]);
        }
        Ok(KnnTable {
            k,
            indices,
            distances,
        })
    }

    /// The flat index array, `#P * k`.
    pub fn all_indices(&self) -> &[u32] {
        &self.indices
    }

    /// The flat distance array, `#P * k`.
    pub fn all_distances(&self) -> &[f64] {
        &self.distances
    }
}

impl KdTree {
    /// Calls `f(index, squared distance)` for the `k` nearest points, in kiddo's order.
    fn visit_k_nearest(&self, query: &Point3, k: usize, mut f: impl FnMut(u32, f64)) {
        let Some(k) = NonZeroUsize::new(k.min(self.len())) else {
            return;
        };
        let q = [query.x, query.y, query.z];
        let res = self
            .tree
            .query(&q)
            .nearest_n::<SquaredEuclidean<f64>>(k)
            .unsorted()
            .execute();
        for r in &res {
            f(r.item, r.distance);
        }
    }

    /// Calls `f(index, squared distance)` for every point within distance `r` (none if `r` is
    /// negative or NaN), in kiddo's order.
    fn visit_within(&self, query: &Point3, r: f64, mut f: impl FnMut(u32, f64)) {
        if r.is_nan() || r < 0.0 {
            return;
        }
        let q = [query.x, query.y, query.z];
        self.tree
            .query(&q)
            .within::<SquaredEuclidean<f64>>(r * r)
            .unsorted()
            .visit(|item| f(item.item, item.distance));
    }
}

/// The kd-tree serves the point-cloud support regions ([`crate::neighborhood::CloudSupport`]):
/// the two queries write kiddo's squared distances straight into the caller's hit buffer (the
/// support sorts them itself).
impl crate::neighborhood::SpatialIndex for KdTree {
    fn k_nearest(&self, query: &Point3, k: usize, out: &mut Vec<crate::neighborhood::Hit>) {
        out.clear();
        self.visit_k_nearest(query, k, |index, distance_squared| {
            out.push(crate::neighborhood::Hit {
                index,
                distance_squared,
            })
        });
    }

    fn within_radius(&self, query: &Point3, radius: f64, out: &mut Vec<crate::neighborhood::Hit>) {
        out.clear();
        self.visit_within(query, radius, |index, distance_squared| {
            out.push(crate::neighborhood::Hit {
                index,
                distance_squared,
            })
        });
    }

    fn locality_order(&self) -> Option<&[u32]> {
        Some(&self.leaf_order)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute_knn(pts: &[Point3], q: &Point3, k: usize) -> Vec<(u32, f64)> {
        let mut all: Vec<(u32, f64)> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| (i as u32, (p - q).norm()))
            .collect();
        sort_results(&mut all);
        all.truncate(k);
        all
    }

    fn cloud_strategy(max: usize) -> impl Strategy<Value = Vec<Point3>> {
        prop::collection::vec(
            (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y, z)| Point3::new(x, y, z)),
            1..max,
        )
    }

    // Distances: kiddo sums squared coordinate differences like `norm()` does, up to the
    // order of summation; for coordinates in [-1, 1] the squared distance (<= 12) has
    // rounding error below 4 * eps * 12, so after the root the two agree to 1e-12. Random
    // continuous coordinates have no exact ties, so the index sequences must agree too (a
    // near-tie closer than 1e-12 has probability ~1e-10 per pair).
    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        #[test]
        fn knn_matches_brute_force(pts in cloud_strategy(300), k in 1usize..20,
                                   q in (-1.5f64..1.5, -1.5f64..1.5, -1.5f64..1.5)) {
            let tree = KdTree::new(&pts).unwrap();
            let q = Point3::new(q.0, q.1, q.2);
            let mut out = Vec::new();
            tree.k_nearest_into(&q, k, &mut out);
            let expect = brute_knn(&pts, &q, k);
            prop_assert_eq!(out.len(), expect.len());
            for (a, b) in out.iter().zip(&expect) {
                prop_assert_eq!(a.0, b.0);
                prop_assert!((a.1 - b.1).abs() <= 1e-12);
            }
        }

        #[test]
        fn radius_matches_brute_force(pts in cloud_strategy(300), r in 0.0f64..1.0,
                                      q in (-1.5f64..1.5, -1.5f64..1.5, -1.5f64..1.5)) {
            let tree = KdTree::new(&pts).unwrap();
            let q = Point3::new(q.0, q.1, q.2);
            let mut out = Vec::new();
            tree.within_radius_into(&q, r, &mut out);
            // Points within 1e-12 of the sphere |p - q| = r may fall either side by rounding:
            // the brute force excludes them from both comparisons.
            let near = |d: f64| (d - r).abs() <= 1e-12;
            let mut expect: Vec<(u32, f64)> = pts.iter().enumerate()
                .map(|(i, p)| (i as u32, (p - q).norm()))
                .filter(|&(_, d)| d <= r)
                .collect();
            sort_results(&mut expect);
            let got: Vec<u32> = out.iter().filter(|a| !near(a.1)).map(|a| a.0).collect();
            let want: Vec<u32> = expect.iter().filter(|a| !near(a.1)).map(|a| a.0).collect();
            prop_assert_eq!(got, want);
            for w in out.windows(2) {
                prop_assert!(w[0].1 <= w[1].1);
            }
            for a in &out {
                prop_assert!(a.1 <= r + 1e-12);
            }
        }

        #[test]
        fn all_knn_rows_match_brute_force(pts in cloud_strategy(200), k in 1usize..12) {
            prop_assume!(k <= pts.len());
            let tree = KdTree::new(&pts).unwrap();
            let table = tree.all_k_nearest(k).unwrap();
            prop_assert_eq!(table.len(), pts.len());
            if k > 1 {
                prop_assert_eq!(table.truncated(k - 1).unwrap(), tree.all_k_nearest(k - 1).unwrap());
            }
            prop_assert!(table.truncated(k + 1).is_err());
            for i in 0..pts.len() {
                let expect = brute_knn(&pts, &pts[i], k);
                prop_assert_eq!(table.indices(i)[0], i as u32);
                prop_assert_eq!(table.distances(i)[0], 0.0);
                // Without duplicates the point itself is the unique nearest (distance 0).
                for (j, (a, b)) in table.row(i).zip(&expect).enumerate() {
                    prop_assert_eq!(a.0, b.0, "row {} entry {}", i, j);
                    prop_assert!((a.1 - b.1).abs() <= 1e-12);
                }
            }
        }
    }

    #[test]
    fn thousand_copies_of_one_point() {
        let p = Point3::new(0.25, -1.0, 3.0);
        let pts = vec![p; 1000];
        let tree = KdTree::new(&pts).unwrap();
        let mut out = Vec::new();
        tree.k_nearest_into(&p, 10, &mut out);
        assert_eq!(out.len(), 10);
        assert!(out.iter().all(|r| r.1 == 0.0));
        tree.within_radius_into(&p, 0.0, &mut out);
        assert_eq!(out.len(), 1000);
        let ids: Vec<u32> = out.iter().map(|r| r.0).collect();
        assert_eq!(ids, (0..1000).collect::<Vec<u32>>());
        let table = tree.all_k_nearest(6).unwrap();
        for i in 0..1000 {
            assert_eq!(table.indices(i)[0], i as u32);
            assert!(table.distances(i).iter().all(|&d| d == 0.0));
            let mut row: Vec<u32> = table.indices(i).to_vec();
            row.sort_unstable();
            row.dedup();
            assert_eq!(row.len(), 6, "row {i} repeats an index");
        }
    }

    #[test]
    fn duplicates_mixed_into_a_cloud() {
        // 1000 copies of the origin plus a 10x10x10 grid of spacing 1 (which also contains
        // the origin): queries away from the pile must be unaffected by it.
        let mut pts = vec![Point3::origin(); 1000];
        for x in 0..10 {
            for y in 0..10 {
                for z in 0..10 {
                    pts.push(Point3::new(x as f64, y as f64, z as f64));
                }
            }
        }
        let tree = KdTree::new(&pts).unwrap();
        let mut out = Vec::new();
        let q = Point3::new(5.1, 5.0, 5.0);
        tree.k_nearest_into(&q, 1, &mut out);
        assert_eq!(tree.point(out[0].0 as usize), Point3::new(5.0, 5.0, 5.0));
        tree.within_radius_into(&Point3::origin(), 0.5, &mut out);
        assert_eq!(out.len(), 1001);
        tree.within_radius_into(&Point3::new(0.0, 0.0, 1.0), 1.0, &mut out);
        // The pile (1001 points at distance 1), (0,0,1) itself, (1,0,1), (0,1,1), (0,0,2).
        assert_eq!(out.len(), 1001 + 4);
        let table = tree.all_k_nearest(4).unwrap();
        assert_eq!(table.indices(1000 + 555)[0], 1555);
        assert_eq!(&table.distances(1555)[1..], &[1.0, 1.0, 1.0]);
    }

    #[test]
    fn rejects_bad_input() {
        assert!(KdTree::new(&[]).is_err());
        assert!(KdTree::new(&[Point3::new(f64::NAN, 0.0, 0.0)]).is_err());
        assert!(KdTree::new(&[Point3::new(0.0, f64::INFINITY, 0.0)]).is_err());
        assert!(KdTree::new(&[Point3::new(0.0, 0.0, f64::MAX)]).is_err());
        let tree = KdTree::new(&[Point3::origin(), Point3::new(1.0, 0.0, 0.0)]).unwrap();
        assert!(tree.all_k_nearest(0).is_err());
        assert!(tree.all_k_nearest(3).is_err());
        let mut out = vec![(7, 7.0)];
        tree.within_radius_into(&Point3::origin(), f64::NAN, &mut out);
        assert!(out.is_empty());
        tree.k_nearest_into(&Point3::origin(), 5, &mut out);
        assert_eq!(out.len(), 2);
    }

    #[test]
    fn tree_is_send_sync() {
        fn assert_send_sync<T: Send + Sync>() {}
        assert_send_sync::<KdTree>();
        assert_send_sync::<KnnTable>();
    }

    #[test]
    fn all_knn_is_thread_count_independent() {
        let pts: Vec<Point3> = (0..3000)
            .map(|i| {
                let t = i as f64 * 0.618_033_988_749;
                Point3::new(t.fract(), (t * 7.3).fract(), (t * 13.1).fract())
            })
            .collect();
        let tree = KdTree::new(&pts).unwrap();
        let a = tree.all_k_nearest(8).unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let b = pool.install(|| tree.all_k_nearest(8).unwrap());
        assert_eq!(a, b);
    }
}
