//! Point clouds.

use super::{Point3, Vec3};
use crate::error::{Error, Result};

/// A set of points with optional per-point unit normals.
///
/// * `positions`: `#P` points, in the input's order.
/// * `normals`: `None`, or `#P` unit vectors given with the data (a scanner's, a PLY file's
///   `nx ny nz`); estimators that need normals and find none compute them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointCloud {
    /// Point positions, `#P`.
    pub positions: Vec<Point3>,
    /// Optional per-point normals, `#P` when present.
    pub normals: Option<Vec<Vec3>>,
}

impl PointCloud {
    /// Builds a cloud, checking that the normals, when given, have one entry per point.
    pub fn new(positions: Vec<Point3>, normals: Option<Vec<Vec3>>) -> Result<Self> {
        if let Some(n) = &normals {
            if n.len() != positions.len() {
                return Err(Error::InvalidMesh(format!(
                    "{} normals given for {} points",
                    n.len(),
                    positions.len()
                )));
            }
        }
        Ok(Self { positions, normals })
    }

    /// Number of points `#P`.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// Per-point data of a point cloud that the estimators need: the cloud and unit normals (given
/// or computed; zero where none could be had).
#[derive(Clone, Debug)]
pub struct CloudGeometry<'a> {
    /// The cloud.
    pub cloud: &'a PointCloud,
    /// Unit normals, one per point.
    pub normals: Vec<Vec3>,
}
