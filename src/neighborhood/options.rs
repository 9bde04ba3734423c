//! Options of the support region (thesis §5.1.3).

use crate::error::{Error, Result};

/// How large a support region is: all points within `factor x h` of the centre, where `h` is
/// the mean Euclidean distance from the centre to its `knn` nearest points (thesis §5.1.3:
/// factor 3.0, `K = 6`; the thesis found the `K` nearest a better yardstick than the one-ring
/// even on meshes). On meshes the whole one-ring is always included as well.
///
/// ```
/// use curvest::neighborhood::SupportOptions;
/// let o = SupportOptions::default().with_factor(2.5)?.with_knn(8)?;
/// assert_eq!((o.factor, o.knn), (2.5, 8));
/// assert!(SupportOptions::default().with_factor(-1.0).is_err());
/// # Ok::<(), curvest::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupportOptions {
    /// Radius of the support ball in units of `h` (thesis: 3.0; CLI `--support-factor`).
    pub factor: f64,
    /// Number of nearest points whose mean distance is `h` (thesis: 6; CLI `--knn`). On point
    /// clouds these points also form the core (DESIGN.md §4, leverage rule).
    pub knn: usize,
    /// The least spacing a region's radius is sized with: radius
    /// `factor x max(h, min_spacing)` (default 0: `factor x h`). `h` itself, reported as
    /// [`crate::neighborhood::Neighborhood::mean_knn_distance`], is not changed. A floor lets
    /// a selector reach supports wider than the local spacing allows where a vertex is much
    /// denser than its surroundings (the poles of a UV sphere; [`crate::curvature::Adaptive`]).
    pub min_spacing: f64,
    /// Whether the normals the pruning compares are guarded against outliers (beyond the
    /// thesis; default true). Off, it is the thesis's rule of §5.1: a point is pruned when its
    /// normal or, on meshes, one of its incident face normals is more than the pruning angle
    /// from the centre's normal. With the guard:
    /// - the centre's normal is replaced by the mean of its core's unit normals (the one-ring
    ///   on meshes, the `K` nearest on clouds), `m / |m|` with
    ///   `m = sum over the core of n_j`, when it is more than 45 degrees from it
    ///   ([`crate::neighborhood::replaced_centre_normal`]: a normal flipped or tilted by noise,
    ///   which prunes most of the region and tilts the fit's frame), and the region records it
    ///   ([`crate::neighborhood::Neighborhood::centre_normal_replaced`]);
    /// - on meshes, an incident face normal counts only when it is within 90 degrees of its own
    ///   vertex's normal (`n_f . n_x >= 0`): a face flipped against the vertex it belongs to
    ///   (a sliver under noise, as at the poles of a UV sphere) says nothing about a crease,
    ///   while the faces across a crease agree with their own vertices and still count.
    ///
    /// Why it is the default (docs/accuracy.md, "Pruning's normal guard"): at 20% noise the
    /// thesis's rule empties the regions of the UV sphere's polar rows (10 of 67 points kept
    /// at the pole), and the fixed fit's RMS of H on the 2,000-face sphere is 6.3 with it and
    /// 0.41 with the guard; on the bench's other cells the guard changes the fixed fit's
    /// figures by at most about 1%, and it prunes what the thesis's rule prunes across a
    /// crease.
    pub robust_normals: bool,
}

impl SupportOptions {
    /// The thesis's support factor.
    pub const DEFAULT_FACTOR: f64 = 3.0;
    /// The thesis's number of nearest points.
    pub const DEFAULT_KNN: usize = 6;

    /// The defaults (factor 3.0, `K = 6`).
    pub fn new() -> Self {
        Self {
            factor: Self::DEFAULT_FACTOR,
            knn: Self::DEFAULT_KNN,
            min_spacing: 0.0,
            robust_normals: true,
        }
    }

    /// Sets whether the pruning's normals are guarded against outliers
    /// ([`SupportOptions::robust_normals`]).
    pub fn with_robust_normals(mut self, on: bool) -> Self {
        self.robust_normals = on;
        self
    }

    /// Sets the floor of the spacing the radius is sized with ([`SupportOptions::min_spacing`]);
    /// it must be finite and `>= 0`.
    pub fn with_min_spacing(mut self, min_spacing: f64) -> Result<Self> {
        if !(min_spacing >= 0.0 && min_spacing.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "min-spacing",
                reason: format!("must be a finite number >= 0, got {min_spacing}"),
            });
        }
        self.min_spacing = min_spacing;
        Ok(self)
    }

    /// Sets the support factor; it must be positive and finite.
    pub fn with_factor(mut self, factor: f64) -> Result<Self> {
        if !(factor > 0.0 && factor.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "support-factor",
                reason: format!("must be a positive finite number, got {factor}"),
            });
        }
        self.factor = factor;
        Ok(self)
    }

    /// Sets `K`; it must be at least 1.
    pub fn with_knn(mut self, knn: usize) -> Result<Self> {
        if knn == 0 {
            return Err(Error::InvalidParameter {
                name: "knn",
                reason: "must be at least 1".into(),
            });
        }
        self.knn = knn;
        Ok(self)
    }
}

impl Default for SupportOptions {
    fn default() -> Self {
        Self::new()
    }
}
