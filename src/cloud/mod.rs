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
//! # Jet normals
//! [`NormalMethod::Jet`] ([`jet_normals`]) replaces step 1; steps 2 and 3 are unchanged, over
//! the points that have a normal (outliers have none, so they take no part in the tree).
//! For point `p` with its nearest points `q_1 = p, q_2, ...` (increasing distance) and `k0`
//! the ladder's smallest size (default 20):
//! 1. **Frame.** A robust plane of the other points `q_2 .. q_k0` (`p` left out, so a stray
//!    point takes the frame of the surface near it). Candidates: the planes through three of
//!    the 6 nearest (elemental sets), the PCA planes of the 8 nearest and of all; the one of
//!    least median squared distance over the 12 nearest wins (least median of squares, Rousseeuw and
//!    Leroy, "Robust regression and outlier detection", 1987: a second sheet or scattered
//!    points, while fewer than half the neighbours, do not move it). It is refined by PCA of
//!    the points within three robust scales of it (the scale
//!    `1.4826 (1 + 5 / (n - 3)) sqrt(med d^2)`, with the least-median finite-sample factor).
//!    It gives an orthonormal frame `(u, v, n0)` at `p`; coordinates `(x, y, z)` of `q_j - p`
//!    in it are divided by the distance to `q_k0` (unit-free fits).
//! 2. **Jet.** The osculating jet of degree 2,
//!    `z = a0 + a1 x + a2 y + a3 x^2 + a4 x y + a5 y^2` (Cazals and Pouget, "Estimating
//!    differential quantities using polynomial fitting of osculating jets", CAGD 22(2), 2005;
//!    optionally degree 3). *Start*: the least-squares jet of the other points of the
//!    smallest neighbourhood within the band `|z - z_plane| <= 3 sigma_p` of the plane
//!    (`sigma_p` its robust scale, as above): a second sheet and stray
//!    points are outside the band. A band whose points do not determine the jet (points on
//!    one conic of the plane, as a circle of latitude of a sphere sampled in rings, which the
//!    least-median plane fits exactly) is widened in order of distance to the plane to the
//!    fewest that do, plus 2. If that jet's gradient exceeds 1 (the plane was not the
//!    surface's), the frame is rebuilt once from its normal. *Scale*: the MAD of the start's
//!    residuals on the band's `m` points times `sqrt(m / (m - 6))` (the residuals of a
//!    least-squares fit are shrunk by the fitted unknowns), `sigma0`, measured where the
//!    point's own surface is the clearest majority. *Fit*: on each size `k` of the ladder
//!    (default 20, 35, 60, 100, 170, 290) the jet is fitted by IRLS with the Geman-McClure loss at the
//!    fixed scale `1.80 sigma0` ([`crate::robust`], thesis ch. 5; 1.80 is the upper 3-sd
//!    bound `1 + 3 x 1.166 / sqrt(19)` of a MAD of 19 residuals, Rousseeuw and Croux 1993: a
//!    scale below the noise down-weights good points), each size from the previous
//!    size's fit, 5 solves with Anderson acceleration (the iteration converges slowly near
//!    the noise scale; [`JET_MAX_ITER`]); `sigma0 = 0` (the start is exact on its points) keeps the start. A scale
//!    re-estimated on a large neighbourhood would break down where half of it is on another
//!    sheet (two sheets `2 h` apart share about 44 of the 100 nearest).
//! 3. **Scale.** The normal of the graph at `p` is `(-a1, -a2, 1)` normalised. Its error is a
//!    bias that grows with the neighbourhood (the unmodelled cubic terms tilt the gradient by
//!    `O(r^2)`) and a variance that shrinks with it (noise of deviation `sigma` gives a
//!    standard error `~ sigma / (r sqrt k)`). The size is chosen by the intersection of
//!    confidence intervals (ICI; Katkovnik 1999, a form of Lepski's method, the rule the
//!    adaptive support of the mesh estimator uses, [`crate::curvature::Adaptive`]): each fit
//!    gives intervals `a_c +- Γ s_c` (`c = 1, 2`, `s_c` the least-squares standard error of
//!    `a_c` on the fit's inliers at the fit's residual scale: `sigma0` for the smallest size,
//!    the dof-corrected MAD of all `k` residuals for the larger ones; `Γ = 4`); the largest `k` whose intervals
//!    still meet those of every smaller size is kept, and the ladder stops at the first size
//!    where they do not. While the bias is below the standard error, successive estimates agree
//!    within shrinking intervals; once a larger size is biased by more than its interval, the
//!    intersection empties. On clean surfaces the residual scale is the model's misfit, which
//!    shrinks the intervals with `r` slower than the bias grows, so the rule stops at small
//!    sizes; with noise the intervals are wide and it goes on averaging.
//! 4. **Outliers.** After every point's jet, `p` is an outlier when its distance to the
//!    surface of its neighbours exceeds the outlier threshold (default 5) times their noise
//!    scale, floored at a quarter spacing. The distance is `|a0|` of the start, which leaves
//!    `p` out; the scale is the median of the start scales `sigma0` of `p`'s 20 nearest
//!    points, `p` included: both are measured on smallest neighbourhoods, where the jet's
//!    misfit is least (a larger fit's distance against this scale flagged 78 of the 37,706
//!    vertices of CGAL's bunny00 taken as a cloud, against 2). A stray point's own neighbourhood is sparse and holds other strays, so its own
//!    scale is inflated (5x the noise for a point 0.48 off the sphere of `tests/cloud_jet.rs`),
//!    while its neighbours' scales are the surface's; the median of 20 scales is also steadier
//!    than one MAD of 19 residuals. On a Gaussian scan (a torus, R = 2, r = 1, noise 0.002
//!    per axis, 100,000 points) 8 points, 8e-5, are flagged, against the `5.7e-7` of a
//!    Gaussian tail at 5 exact scales (a distance to a fitted surface also carries that fit's
//!    error, and the scales are estimates). Outliers
//!    get a zero normal, so that the estimators leave them out of every neighbour's fit, and
//!    [`PreparedCloud::outliers`] lists them (the CLI gives them the status `outlier`).
//!
//! Everything is deterministic: PCA runs in parallel by gathering, propagation and scores are
//! serial in index order, so the normals are bitwise identical for any thread count.

mod jet;
mod kdtree;
mod normals;

pub use crate::geometry::pca::DEGENERATE_RATIO;
pub use crate::geometry::point_jet::{
    JetDegree, JetNormal, JetOptions, BAND_FLOOR, BAND_SPARE, DEFAULT_JET_GAMMA,
    DEFAULT_JET_LADDER, DEFAULT_OUTLIER_THRESHOLD, DETERMINED_SHARE, ELEMENTAL_POINTS,
    FRAME_POINTS, JET_MAX_ITER, JET_TOL, MEDIAN_POINTS, OUTLIER_FLOOR, TRIM_STEPS,
};
pub use jet::jet_normals;
pub use kdtree::{KdTree, KnnTable, MAX_COORDINATE};
pub use normals::{
    estimate_normals, orient_normals, pca_normals, prepare_cloud, CloudNormalOptions,
    ComputedNormals, NormalMethod, NormalReport, NormalSource, PreparedCloud, DEFAULT_NORMAL_K,
};
