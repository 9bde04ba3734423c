//! Point clouds: the spatial index and oriented normals.
//!
//! * [`KdTree`]: a static kd-tree (kiddo) answering k-nearest and radius queries, built once
//!   per cloud and queried in parallel; [`KdTree::all_k_nearest`] gives the whole cloud's
//!   k-nearest table ([`KnnTable`]) in one parallel call.
//! * [`prepare_cloud`]: a cloud's tree and unit normals, given or computed by PCA and oriented
//!   consistently (Hoppe et al. 1992), as a [`PreparedCloud`] holding the
//!   [`CloudGeometry`](crate::geometry::CloudGeometry) the estimators take.
//!
//! # Normals: method
//! 1. **PCA** (Hoppe, DeRose, Duchamp, McDonald, Stuetzle, "Surface reconstruction from
//!    unorganized points", SIGGRAPH 1992, §3.2 "tangent plane estimation"): for point `i` with
//!    k nearest points `N(i)` (itself included), centroid `m = (1/k) sum_j p_j` and covariance
//!    `C = sum_j (p_j - m)(p_j - m)^T`, the normal is the unit eigenvector of the smallest
//!    eigenvalue of `C` (the direction of least spread, the normal of the least-squares
//!    plane). With eigenvalues `l0 <= l1 <= l2`, a neighbourhood is *degenerate* when
//!    `l2 <= 0` (all points coincide) or `l1 <= DEGENERATE_RATIO * l2` (all on a line): its
//!    normal is the zero vector and it is counted.
//! 2. **Propagation** (Hoppe et al. 1992, §3.3 "consistent tangent plane orientation"): on the
//!    symmetrised k-nearest graph over the points with a normal, edge weights
//!    `w_ij = 1 - |n_i . n_j|` (small between nearly parallel planes), a minimum spanning tree
//!    is grown by Prim's algorithm from the lowest-index point of each connected component;
//!    each point reached from its tree parent `q` is flipped if `n_i . n_q < 0`. Walking the
//!    tree of the most parallel pairs first avoids crossing sharp bends where the sign test
//!    is unreliable.
//! 3. **Per-component flip**. Each connected component now has one of two consistent
//!    orientations; the component's normals are all negated when its score is negative:
//!    * without a viewpoint, the score is the *signed volume*: by the divergence theorem a
//!      closed surface `S` bounding a volume `V` with outward normals has
//!      `V = (1/3) \oint_S (p - c) . n dA > 0` for any point `c`, whatever its shape or
//!      genus (a torus, a non-convex shape). The integral is estimated as
//!      `sum_i a_i (p_i - c) . n_i` with `c` the component's centroid and
//!      `a_i = pi r_i^2 / k` the area per point of a disc holding the k nearest
//!      (`r_i` the distance to the farthest of them). Unlike a majority vote on the sign of
//!      `(p - c) . n`, which can fail on shapes that are not star-shaped about `c` (a torus
//!      has `(p - c) . n < 0` on its inner side; a thick U-shape can have more area with the
//!      "wrong" sign than the right one), this rule has the right sign for every closed
//!      surface, and noise averages out in the sum. For
//!      an open surface the volume is not defined: the rule then makes the normals point to
//!      the convex side of a cap-like patch, and is arbitrary for a flat one, so scans should
//!      give a viewpoint;
//!    * with a viewpoint `v` (a scanner's position), the score is
//!      `sum_i n_i . (v - p_i) / |v - p_i|`: the component's normals face the viewpoint on the
//!      whole (a per-point flip, as PCL does, would break the consistency at grazing angles).
//!
//! Everything is deterministic: PCA runs in parallel by gathering, propagation and scores are
//! serial in index order, so the normals are bitwise identical for any thread count.

mod kdtree;
mod normals;

pub use kdtree::{KdTree, KnnTable, MAX_COORDINATE};
pub use normals::{
    estimate_normals, orient_normals, pca_normals, prepare_cloud, CloudNormalOptions, NormalReport,
    NormalSource, PreparedCloud, DEFAULT_NORMAL_K, DEGENERATE_RATIO,
};
