//! Pruning of points whose normals turn away from the centre's (thesis §5.1.1).

use super::Neighborhood;
use crate::error::{Error, Result};

/// Drops from a [`Neighborhood`] every point whose normal makes more than `max_angle_degrees`
/// with the centre normal and, on meshes, every point one of whose non-degenerate incident
/// faces does (thesis §5.1.1: pi/2; DESIGN.md §4). Points without a normal are always dropped
/// (they have no normal variation). The centre is never dropped.
///
/// A point is kept iff its `min_cos` ([`Neighborhood::min_cos`]) is at least
/// `cos(max_angle_degrees)`; for the default 90 degrees the threshold is exactly 0, so a point at
/// exactly 90 degrees is kept and one past it is dropped.
///
/// Pruning runs after the geodesic distances were computed on the whole support, so paths may
/// pass through pruned points; it renumbers `edges`.
///
/// ```
/// use curvest::neighborhood::Pruning;
/// assert_eq!(Pruning::default().max_angle_degrees, 90.0);
/// assert!(Pruning::default().with_max_angle(0.0).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pruning {
    /// The largest angle, in degrees, in `(0, 180]`, allowed between the centre normal and the
    /// normals attached to a point. 180 keeps every point that has a normal.
    pub max_angle_degrees: f64,
}

impl Pruning {
    /// The thesis's angle, pi/2.
    pub const DEFAULT_MAX_ANGLE_DEGREES: f64 = 90.0;

    /// Pruning at 90 degrees.
    pub fn new() -> Self {
        Self {
            max_angle_degrees: Self::DEFAULT_MAX_ANGLE_DEGREES,
        }
    }

    /// Sets the angle; it must be in `(0, 180]` degrees.
    pub fn with_max_angle(mut self, degrees: f64) -> Result<Self> {
        if !(degrees > 0.0 && degrees <= 180.0) {
            return Err(Error::InvalidParameter {
                name: "prune-angle",
                reason: format!("must be in (0, 180] degrees, got {degrees}"),
            });
        }
        self.max_angle_degrees = degrees;
        Ok(self)
    }

    /// The cosine threshold, with the exact values 0 at 90 degrees and -1 at 180.
    pub fn cos_threshold(&self) -> f64 {
        let d = self.max_angle_degrees;
        if d == 90.0 {
            0.0
        } else if d == 180.0 {
            -1.0
        } else {
            d.to_radians().cos()
        }
    }

    /// Removes the pruned points from `nb`, compacting it; returns how many were removed.
    pub fn apply(&self, nb: &mut Neighborhood) -> usize {
        let t = self.cos_threshold();
        nb.retain_points(|nb, k| nb.min_cos[k] >= t)
    }
}

impl Default for Pruning {
    fn default() -> Self {
        Self::new()
    }
}
