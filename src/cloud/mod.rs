//! Point clouds: the spatial index and oriented normals.
//!
//! * [`KdTree`]: a static kd-tree (kiddo) answering k-nearest and radius queries, built once
//!   per cloud and queried in parallel; [`KdTree::all_k_nearest`] gives the whole cloud's
//!   k-nearest table ([`KnnTable`]) in one parallel call.
//! * [`prepare_cloud`]: a cloud's tree and unit normals, given or computed by PCA and oriented
//!   consistently (Hoppe et al. 1992), as a [`PreparedCloud`] holding the
//!   [`CloudGeometry`](crate::curvature::CloudGeometry) the estimators take.

mod kdtree;
mod normals;

pub use kdtree::{KdTree, KnnTable, MAX_COORDINATE};
pub use normals::{
    estimate_normals, orient_normals, pca_normals, prepare_cloud, CloudNormalOptions, NormalReport,
    NormalSource, PreparedCloud, DEFAULT_NORMAL_K, DEGENERATE_RATIO,
};
