//! Geometric (prior) weights of normal-variation samples.

use crate::error::{Error, Result};

/// What a [`GeometricWeight`] may look at for one sample: the pair of points `(i, j)` it was
/// taken from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairGeometry {
    /// `l^2 = |p_j - p_i|^2`, the squared length of the sample's distance vector `e`.
    pub length_squared: f64,
    /// `[d_i, d_j]`: the distances of the two points to the centre (geodesic on meshes,
    /// Euclidean on clouds; 0 for the centre itself).
    pub distances: [f64; 2],
    /// For one-ring samples ([`OneRingSampler`](super::OneRingSampler)): the sum of the mixed
    /// Voronoi areas, at the centre's corner, of the non-degenerate faces around the centre that
    /// contain the edge. `None` for samples not taken along one-ring edges.
    pub voronoi_area: Option<f64>,
    /// The local spacing `h` at the centre (the mean distance to its `K` nearest points,
    /// [`Neighborhood::mean_knn_distance`](crate::neighborhood::Neighborhood)); 0 where the
    /// sampler does not know it (the one-ring sampler).
    pub spacing: f64,
}

/// The prior weight `w_geo` of a sample, which the robust fit multiplies with the loss weight
/// (thesis §5.1.2, after Simari et al. 2006).
///
/// `weight` returns `None` when the weight is undefined for the pair; the sampler then drops the
/// sample and counts it. A returned weight must be positive and finite (samplers drop and count
/// any other value, too).
pub trait GeometricWeight: Send + Sync {
    /// A short name for reports and the command line.
    fn name(&self) -> &'static str;

    /// The weight of a sample, or `None` if it is undefined for this pair.
    fn weight(&self, pair: &PairGeometry) -> Option<f64>;

    /// Whether the weight needs [`PairGeometry::voronoi_area`] (then only a sampler that
    /// provides it may be used with it; see [`Sampler::check_weight`](super::Sampler::check_weight)).
    fn needs_voronoi_area(&self) -> bool {
        false
    }
}

/// The one-ring weight of thesis §4.2, eq. 4.6: `W = (sum of the mixed Voronoi areas of the
/// triangles sharing the edge, with respect to the centre) / l^2` (Voronoi areas after Meyer et
/// al. 2003, as Rusinkiewicz 2004; the `1 / l^2` factor after Hameiri and Shimshoni 2003, which
/// the thesis found more accurate and stable).
///
/// ```
/// use curvest::fit::{GeometricWeight, PairGeometry, VoronoiOverLengthSquared};
/// let pair = PairGeometry {
///     length_squared: 4.0, distances: [0.0, 2.0], voronoi_area: Some(1.0), spacing: 1.0,
/// };
/// assert_eq!(VoronoiOverLengthSquared.weight(&pair), Some(0.25));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VoronoiOverLengthSquared;

impl GeometricWeight for VoronoiOverLengthSquared {
    fn name(&self) -> &'static str {
        "voronoi-over-length-squared"
    }

    /// `Some(area / l^2)`; `None` without an area or for `l = 0`.
    fn weight(&self, pair: &PairGeometry) -> Option<f64> {
        let a = pair.voronoi_area?;
        (pair.length_squared > 0.0).then(|| a / pair.length_squared)
    }

    fn needs_voronoi_area(&self) -> bool {
        true
    }
}

/// The weight of the robust fit, thesis §5.1.2: the inverse mean squared distance of the pair's
/// points to the centre, `w = 2 / (d_i^2 + d_j^2)`, with `d` geodesic on meshes and Euclidean on
/// clouds (the thesis measured the residual variance to grow with that distance, Fig. 5.1).
///
/// * A pair with the centre (`d_i = 0`) gets `2 / d_j^2`: twice the `1 / |p_j - p_c|^2` of the
///   point-cloud initial fit (thesis §5.1.4); the common factor does not change a fit.
/// * A pair with `d_i = d_j = 0` has both points at the centre; it is undefined (`None`): such a
///   pair has `e = 0` and carries no information about the derivative of the normal.
///
/// ```
/// use curvest::fit::{GeometricWeight, InverseSquaredDistance, PairGeometry};
/// let pair = |di, dj| PairGeometry {
///     length_squared: 1.0, distances: [di, dj], voronoi_area: None, spacing: 1.0,
/// };
/// assert_eq!(InverseSquaredDistance.weight(&pair(1.0, 1.0)), Some(1.0));
/// assert_eq!(InverseSquaredDistance.weight(&pair(0.0, 2.0)), Some(0.5));
/// assert_eq!(InverseSquaredDistance.weight(&pair(0.0, 0.0)), None);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InverseSquaredDistance;

impl GeometricWeight for InverseSquaredDistance {
    fn name(&self) -> &'static str {
        "inverse-squared-distance"
    }

    fn weight(&self, pair: &PairGeometry) -> Option<f64> {
        let [a, b] = pair.distances;
        let s = a * a + b * b;
        let w = 2.0 / s;
        (s > 0.0 && w.is_finite()).then_some(w)
    }
}

/// The robust fit's weight of thesis §5.1.2 with a softening length: `w = 2 / (d_i^2 + d_j^2 +
/// 2 eps^2)`, `eps = fraction x h` (`h` = [`PairGeometry::spacing`], the local spacing at the
/// centre). For pairs well away from the centre (`d >> eps`) it is the thesis's
/// [`InverseSquaredDistance`]; at `d = h` with the default `fraction = 0.25` it is 6% lower. This
/// is curvest's addition, not the thesis's: it bounds a centre pair's weight by `1 / eps^2`.
///
/// **Why.** A pair of the centre with a neighbour at a tiny distance `d` gets `2 / d^2` from
/// the thesis's weight. Its equation `X e = dn` has `|e| = d`, so in the normal equations it adds
/// `w e e^T ~ 2` (the same as any other centre pair) but `w e dn^T ~ 2 |dn| / d` to the
/// right-hand side: the error of the two normals divided by a vanishing distance. On point
/// clouds with estimated normals (independent PCA tilts) and random sampling, a few such
/// near-coincident pairs (0.03 to 0.19 spacings) took RMS k1 of a noise-free sphere from 0.03
/// (median) to 0.65 (`tests/cloud_curvature.rs`). With the softening the right-hand side is at
/// most `d |dn| / eps^2`, which vanishes with `d`. On meshes, where neighbours are at least about
/// an edge length (about `h`) away, it changes little.
///
/// With `spacing = 0` (unknown) it is exactly [`InverseSquaredDistance`].
///
/// ```
/// use curvest::fit::{GeometricWeight, PairGeometry, SoftenedInverseSquaredDistance};
/// let w = SoftenedInverseSquaredDistance::DEFAULT; // fraction 0.25
/// let pair = |di, dj| PairGeometry {
///     length_squared: 1.0, distances: [di, dj], voronoi_area: None, spacing: 4.0,
/// };
/// // eps = 1: 2 / (0 + 1 + 2).
/// assert_eq!(w.weight(&pair(0.0, 1.0)), Some(2.0 / 3.0));
/// // A near-coincident neighbour: at most 1 / eps^2 = 1 (the thesis's weight would be 2e6).
/// assert!(w.weight(&pair(0.0, 1e-3)).unwrap() <= 1.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoftenedInverseSquaredDistance {
    /// `eps / h` (finite, `>= 0`; 0 gives the thesis's weight).
    pub fraction: f64,
}

impl SoftenedInverseSquaredDistance {
    /// `fraction = 0.25`: a quarter of the local spacing (the smallest nearest-neighbour
    /// distances of uniform random samples; the near-coincident pairs above were 0.03-0.19 h).
    pub const DEFAULT: Self = Self { fraction: 0.25 };

    /// A softened weight with `eps = fraction x h` (finite, `>= 0`), else
    /// [`Error::InvalidParameter`].
    pub fn new(fraction: f64) -> Result<Self> {
        if fraction.is_finite() && fraction >= 0.0 {
            Ok(Self { fraction })
        } else {
            Err(Error::InvalidParameter {
                name: "softening fraction",
                reason: format!("must be finite and non-negative, got {fraction}"),
            })
        }
    }
}

impl Default for SoftenedInverseSquaredDistance {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl GeometricWeight for SoftenedInverseSquaredDistance {
    fn name(&self) -> &'static str {
        "softened-inverse-squared-distance"
    }

    #[inline]
    fn weight(&self, pair: &PairGeometry) -> Option<f64> {
        let [a, b] = pair.distances;
        let eps = self.fraction * pair.spacing;
        let s = a * a + b * b + 2.0 * eps * eps;
        let w = 2.0 / s;
        (s > 0.0 && w.is_finite()).then_some(w)
    }
}

/// Every sample weighs 1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Uniform;

impl GeometricWeight for Uniform {
    fn name(&self) -> &'static str {
        "uniform"
    }

    fn weight(&self, _: &PairGeometry) -> Option<f64> {
        Some(1.0)
    }
}

/// The geometric weights by name, for the command line and configuration files; dispatches to
/// the typed weights.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum WeightKind {
    /// [`VoronoiOverLengthSquared`] (one-ring samples only).
    VoronoiOverLengthSquared,
    /// [`InverseSquaredDistance`] (the thesis's robust-fit weight).
    InverseSquaredDistance,
    /// [`SoftenedInverseSquaredDistance::DEFAULT`] (the robust fit's default).
    #[default]
    SoftenedInverseSquaredDistance,
    /// [`Uniform`].
    Uniform,
}

impl WeightKind {
    /// Every kind.
    pub const ALL: [WeightKind; 4] = [
        Self::VoronoiOverLengthSquared,
        Self::InverseSquaredDistance,
        Self::SoftenedInverseSquaredDistance,
        Self::Uniform,
    ];

    /// The kind with this [`GeometricWeight::name`].
    ///
    /// ```
    /// use curvest::fit::WeightKind;
    /// assert_eq!(WeightKind::from_name("uniform")?, WeightKind::Uniform);
    /// assert!(WeightKind::from_name("nope").is_err());
    /// # Ok::<(), curvest::Error>(())
    /// ```
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| Error::InvalidParameter {
                name: "weight",
                reason: format!(
                    "unknown geometric weight `{name}` (known: {})",
                    Self::ALL.map(|k| k.name()).join(", ")
                ),
            })
    }
}

impl GeometricWeight for WeightKind {
    fn name(&self) -> &'static str {
        match self {
            Self::VoronoiOverLengthSquared => VoronoiOverLengthSquared.name(),
            Self::InverseSquaredDistance => InverseSquaredDistance.name(),
            Self::SoftenedInverseSquaredDistance => SoftenedInverseSquaredDistance::DEFAULT.name(),
            Self::Uniform => Uniform.name(),
        }
    }

    #[inline]
    fn weight(&self, pair: &PairGeometry) -> Option<f64> {
        match self {
            Self::VoronoiOverLengthSquared => VoronoiOverLengthSquared.weight(pair),
            Self::InverseSquaredDistance => InverseSquaredDistance.weight(pair),
            Self::SoftenedInverseSquaredDistance => {
                SoftenedInverseSquaredDistance::DEFAULT.weight(pair)
            }
            Self::Uniform => Uniform.weight(pair),
        }
    }

    fn needs_voronoi_area(&self) -> bool {
        matches!(self, Self::VoronoiOverLengthSquared)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_send_sync_and_named_uniquely() {
        fn assert_send_sync<T: Send + Sync>() {}
        assert_send_sync::<VoronoiOverLengthSquared>();
        assert_send_sync::<InverseSquaredDistance>();
        assert_send_sync::<SoftenedInverseSquaredDistance>();
        assert_send_sync::<Uniform>();
        assert_send_sync::<WeightKind>();
        for k in WeightKind::ALL {
            assert_eq!(WeightKind::from_name(k.name()).unwrap(), k);
        }
    }

    #[test]
    fn undefined_cases() {
        let p = PairGeometry {
            length_squared: 0.0,
            distances: [0.0, 0.0],
            voronoi_area: Some(1.0),
            spacing: 0.0,
        };
        assert_eq!(VoronoiOverLengthSquared.weight(&p), None);
        assert_eq!(InverseSquaredDistance.weight(&p), None);
        assert_eq!(Uniform.weight(&p), Some(1.0));
        let q = PairGeometry {
            length_squared: 1.0,
            distances: [1e-300, 1e-300],
            voronoi_area: None,
            spacing: 0.0,
        };
        // (1e-300)^2 underflows to 0: undefined rather than infinite
        assert_eq!(InverseSquaredDistance.weight(&q), None);
        assert_eq!(VoronoiOverLengthSquared.weight(&q), None);
        // 2 / (1 + 4) for d = (1, 2)
        let r = PairGeometry {
            distances: [1.0, 2.0],
            ..q
        };
        assert_eq!(InverseSquaredDistance.weight(&r), Some(0.4));
        // Without a spacing the softened weight is the thesis's, bit for bit.
        let soft = SoftenedInverseSquaredDistance::DEFAULT;
        for pair in [p, q, r] {
            assert_eq!(soft.weight(&pair), InverseSquaredDistance.weight(&pair));
        }
        // Both points at the centre: defined once softened, 1 / eps^2.
        let c = PairGeometry { spacing: 2.0, ..p };
        assert_eq!(soft.weight(&c), Some(4.0));
        assert!(SoftenedInverseSquaredDistance::new(-1.0).is_err());
        assert!(SoftenedInverseSquaredDistance::new(f64::NAN).is_err());
    }

    /// The softened weight is the thesis's up to a relative `2 eps^2 / (d_i^2 + d_j^2)`, and never
    /// above `1 / eps^2`.
    #[test]
    fn softened_weight_bounds() {
        let soft = SoftenedInverseSquaredDistance::DEFAULT;
        for &(di, dj) in &[
            (0.0, 1e-6),
            (0.0, 0.1),
            (0.5, 1.0),
            (3.0, 2.0),
            (10.0, 10.0),
        ] {
            let pair = PairGeometry {
                length_squared: 1.0,
                distances: [di, dj],
                voronoi_area: None,
                spacing: 1.0,
            };
            let (w, t) = (
                soft.weight(&pair).unwrap(),
                InverseSquaredDistance.weight(&pair).unwrap(),
            );
            let eps2 = 0.25f64 * 0.25;
            assert!(w <= 1.0 / eps2 * (1.0 + 1e-15), "{di} {dj}: {w}");
            let rel = 2.0 * eps2 / (di * di + dj * dj);
            assert!((t - w) / t <= rel + 1e-15 && w <= t, "{di} {dj}: {w} {t}");
        }
    }
}
