//! Point clouds: the spatial index and oriented normals.
//!
//! * [`KdTree`]: a static kd-tree (kiddo) answering k-nearest and radius queries, built once
//!   per cloud and queried in parallel; [`KdTree::all_k_nearest`] gives the whole cloud's
//!   k-nearest table ([`KnnTable`]) in one parallel call.

mod kdtree;

pub use kdtree::{KdTree, KnnTable, MAX_COORDINATE};
