//! The diverging colour map and the colour scale that maps a value to it.
//!
//! The map runs through the eleven colours of ColorBrewer's RdBu scheme (C. Brewer,
//! colorbrewer2.org; M. Harrower and C. Brewer, "ColorBrewer.org: an online tool for selecting
//! colour schemes for maps", The Cartographic Journal 40(1), 2003), at `t = -1, -0.8, ..., 1`,
//! linearly in sRGB between them: dark blue at `t = -1` (the surface bends towards its normal),
//! near-white at `t = 0`, dark red at `t = +1` (it bends away from its normal, as a sphere with
//! outward normals does; DESIGN.md §1). The PLY writer's three-colour map
//! ([`crate::io::colormap`]) has the same ends' hues, so both read the same way.

use crate::{Error, Result};

/// The map's colours at `t = -1, -0.8, ..., +1` (RdBu, blue for negative).
pub const STOPS: [[u8; 3]; 11] = [
    [0x05, 0x30, 0x61],
    [0x21, 0x66, 0xac],
    [0x43, 0x93, 0xc3],
    [0x92, 0xc5, 0xde],
    [0xd1, 0xe5, 0xf0],
    [0xf7, 0xf7, 0xf7],
    [0xfd, 0xdb, 0xc7],
    [0xf4, 0xa5, 0x82],
    [0xd6, 0x60, 0x4d],
    [0xb2, 0x18, 0x2b],
    [0x67, 0x00, 0x1f],
];

/// The colour of vertices or points without a value: a dark grey, distinct from the shaded
/// near-white of values close to zero.
pub const MISSING: [u8; 3] = [80, 80, 80];

/// The default quantile of `|value|` a robust scale saturates at.
pub const ROBUST_QUANTILE: f64 = 0.98;

/// The diverging map at `t` (clamped to `[-1, 1]`; NaN gives [`MISSING`]).
///
/// ```
/// use curvest::render::colour::{diverging, STOPS};
/// assert_eq!(diverging(-1.0), STOPS[0]);
/// assert_eq!(diverging(0.0), STOPS[5]);
/// assert_eq!(diverging(3.0), STOPS[10]);
/// ```
pub fn diverging(t: f64) -> [u8; 3] {
    if t.is_nan() {
        return MISSING;
    }
    let s = (t.clamp(-1.0, 1.0) + 1.0) * 5.0; // in [0, 10]
    let i = (s.floor() as usize).min(9);
    let f = s - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mut c = [0u8; 3];
    for k in 0..3 {
        c[k] = (a[k] as f64 + f * (b[k] as f64 - a[k] as f64))
            .round()
            .clamp(0.0, 255.0) as u8;
    }
    c
}

/// A colour scale `[lo, hi]` with `lo <= 0 <= hi` and `lo < hi`: zero is always the map's
/// middle colour, and each sign has its own half, so the map is symmetric about zero even
/// when the range is not. A value `v` maps to `t = v / hi` for `v >= 0` and `t = -v / lo` for
/// `v < 0` (0 when that half is empty), clamped to `[-1, 1]`: values beyond the range take
/// the end colours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourScale {
    /// The value drawn in the darkest blue.
    pub lo: f64,
    /// The value drawn in the darkest red.
    pub hi: f64,
}

impl ColourScale {
    /// The scale `[lo, hi]`, checking `lo <= 0 <= hi`, `lo < hi` and finiteness.
    pub fn new(lo: f64, hi: f64) -> Result<Self> {
        if !(lo.is_finite() && hi.is_finite() && lo <= 0.0 && hi >= 0.0 && lo < hi) {
            return Err(Error::InvalidParameter {
                name: "range",
                reason: format!(
                    "[{lo}, {hi}]: the range must be finite, contain 0 (the map's middle \
                     colour) and have lo < hi"
                ),
            });
        }
        Ok(Self { lo, hi })
    }

    /// The symmetric scale `[-m, m]` with `m` the `q`-quantile (nearest rank) of `|v|` over the
    /// finite values: a few spikes at noisy or degenerate vertices do not wash out the rest.
    /// When every value is zero (or none is finite) the scale is `[-1, 1]`. With `signed =
    /// false` (a quantity that is never negative, such as curvedness) it is `[0, m]`.
    pub fn robust(values: impl IntoIterator<Item = f64>, q: f64, signed: bool) -> Self {
        let m = crate::io::colormap::abs_quantile(values, q);
        let m = if m > 0.0 && m.is_finite() { m } else { 1.0 };
        Self {
            lo: if signed { -m } else { 0.0 },
            hi: m,
        }
    }

    /// The map's parameter `t` in `[-1, 1]` of a finite `v` (see the type's docs); NaN for a
    /// non-finite `v`.
    pub fn t(&self, v: f64) -> f64 {
        if !v.is_finite() {
            return f64::NAN;
        }
        let t = if v >= 0.0 {
            if self.hi > 0.0 {
                v / self.hi
            } else {
                0.0
            }
        } else if self.lo < 0.0 {
            -v / self.lo
        } else {
            0.0
        };
        t.clamp(-1.0, 1.0)
    }

    /// The colour of a value; [`MISSING`] for `None` or a non-finite value.
    pub fn colour(&self, v: Option<f64>) -> [u8; 3] {
        v.map_or(MISSING, |v| diverging(self.t(v)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_map_is_symmetric_in_lightness_and_monotone_per_half() {
        // each half darkens monotonically away from zero (sum of channels decreases)
        let lum = |c: [u8; 3]| c.iter().map(|&x| x as u32).sum::<u32>();
        for k in 0..20 {
            let (a, b) = (k as f64 / 20.0, (k + 1) as f64 / 20.0);
            assert!(lum(diverging(b)) <= lum(diverging(a)));
            assert!(lum(diverging(-b)) <= lum(diverging(-a)));
        }
        assert_eq!(diverging(f64::NAN), MISSING);
    }

    #[test]
    fn the_scale_keeps_zero_white_for_an_asymmetric_range() {
        let s = ColourScale::new(-1.0, 4.0).unwrap();
        assert_eq!(s.colour(Some(0.0)), STOPS[5]);
        assert_eq!(s.colour(Some(-1.0)), STOPS[0]);
        assert_eq!(s.colour(Some(4.0)), STOPS[10]);
        assert_eq!(s.colour(Some(2.0)), diverging(0.5));
        assert_eq!(s.colour(Some(f64::NAN)), MISSING);
        assert_eq!(s.colour(None), MISSING);
        assert!(ColourScale::new(0.5, 1.0).is_err());
        assert!(ColourScale::new(0.0, 0.0).is_err());
        assert!(ColourScale::new(-1.0, f64::INFINITY).is_err());
    }

    #[test]
    fn the_robust_scale_ignores_a_few_spikes() {
        // 100 values of magnitude 1 and one spike: the 98th percentile is 1
        let v = (0..100)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .chain([1e6]);
        let s = ColourScale::robust(v, ROBUST_QUANTILE, true);
        assert_eq!((s.lo, s.hi), (-1.0, 1.0));
        let flat = ColourScale::robust([0.0, 0.0], ROBUST_QUANTILE, false);
        assert_eq!((flat.lo, flat.hi), (0.0, 1.0));
    }
}
