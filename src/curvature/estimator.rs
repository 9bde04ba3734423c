//! The one interface every curvature estimator implements, and the surface it runs on.

use crate::field::CurvatureField;
use crate::geometry::{CloudGeometry, MeshGeometry, Vec3};
use crate::Result;

/// What an estimator runs on: a mesh with its derived data, or a point cloud with normals.
#[derive(Clone, Copy, Debug)]
pub enum Surface<'a> {
    /// A triangle mesh.
    Mesh(&'a MeshGeometry<'a>),
    /// A point cloud.
    Cloud(&'a CloudGeometry<'a>),
}

impl Surface<'_> {
    /// Number of vertices or points: the number of output rows.
    pub fn len(&self) -> usize {
        match self {
            Surface::Mesh(m) => m.vertex_count(),
            Surface::Cloud(c) => c.cloud.len(),
        }
    }

    /// Whether there is no vertex or point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The unit normals the estimators use.
    pub fn normals(&self) -> &[Vec3] {
        match self {
            Surface::Mesh(m) => &m.vertex_normals,
            Surface::Cloud(c) => &c.normals,
        }
    }
}

/// A curvature estimator: given a surface and its normals, per-vertex curvature.
///
/// Implementations are plain configuration structs (with `Default`); the CLI, the benches and
/// the accuracy suite treat every method alike through this trait. Results must be in input
/// order, follow the conventions of DESIGN.md §1, never contain NaN or infinity (use a
/// [`Status`](crate::field::Status) instead), and be bitwise identical for any number of threads.
pub trait CurvatureEstimator: Send + Sync {
    /// The method's name on the command line (`one-ring`, `m-estimation`, ...).
    fn name(&self) -> &str;

    /// Whether the method runs on point clouds (meshes are always supported).
    fn supports_clouds(&self) -> bool {
        false
    }

    /// Estimates curvature at every vertex or point.
    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField>;

    /// [`CurvatureEstimator::estimate`] on a point cloud whose kd-tree the caller already has
    /// (for instance [`crate::cloud::PreparedCloud::tree`], built for the normals), so that a
    /// method that needs one does not build it again. `tree` must be over `cloud`'s positions.
    /// The default ignores it.
    fn estimate_cloud_with_tree(
        &self,
        cloud: &CloudGeometry<'_>,
        tree: &crate::cloud::KdTree,
    ) -> Result<CurvatureField> {
        let _ = tree;
        self.estimate(Surface::Cloud(cloud))
    }
}
