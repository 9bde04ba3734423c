//! Exact rescaling of extreme coordinates.
//!
//! A mesh or cloud whose extent is near the ends of the double range cannot be estimated in its
//! own units. Face cross products grow as the square of the extent, and the fits' normal
//! equations as its fourth power. At an extent of `1e+300` they overflow; at `1e-300` they
//! underflow to zero, and no face has a usable area.
//!
//! The curvature of a surface scaled by `s` is its curvature divided by `s`. So such an input
//! is estimated at a scale where its extent is about 1, and the result is scaled back
//! ([`crate::field::CurvatureField::scale_lengths`]). The factor is a power of two, which
//! multiplies every double exactly, so the scaled input is the input, digit for digit, in
//! another unit.

use super::Point3;

/// The widest binary exponent of the extent estimated in its own units: `2^-200` to `2^200`
/// (about `6e-61` to `1.6e60`). Fourth powers of lengths in that range stay well inside the
/// normal doubles (`2^±800` against `2^±1022`).
pub const MAX_EXTENT_EXPONENT: i32 = 200;

/// The power of two `s = 2^-e` that brings the largest extent of `positions`' bounding box
/// (over their finite coordinates) to `[1, 2)`, where that extent lies outside
/// `2^±`[`MAX_EXTENT_EXPONENT`]. `None` for an ordinary extent, for an extent of zero, and
/// where `s` or a scaled coordinate would not be finite.
///
/// ```
/// use curvest::geometry::{scale::unit_scale, Point3};
/// let p = [Point3::new(0.0, 0.0, 0.0), Point3::new(3e300, 1e300, 0.0)];
/// let s = unit_scale(&p).unwrap();
/// assert_eq!(s * 2f64.powi(998), 1.0); // 3e300 is 1.3 x 2^998
/// assert!(unit_scale(&[Point3::origin(), Point3::new(1e6, 0.0, 0.0)]).is_none());
/// ```
pub fn unit_scale(positions: &[Point3]) -> Option<f64> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut largest = 0.0f64;
    for p in positions {
        for k in 0..3 {
            let x = p[k];
            if x.is_finite() {
                lo[k] = lo[k].min(x);
                hi[k] = hi[k].max(x);
                largest = largest.max(x.abs());
            }
        }
    }
    // Half the extent, which cannot overflow where the extent itself would (coordinates of
    // opposite signs near the largest double).
    let half = (0..3)
        .map(|k| 0.5 * hi[k] - 0.5 * lo[k])
        .filter(|d| d.is_finite())
        .fold(0.0f64, f64::max);
    if half.is_nan() || half <= 0.0 {
        return None;
    }
    let e = binary_exponent(half) + 1;
    if e.abs() <= MAX_EXTENT_EXPONENT {
        return None;
    }
    let s = power_of_two(-e)?;
    (largest * s).is_finite().then_some(s)
}

/// `floor(log2(x))` of a positive finite `x` (subnormals included).
fn binary_exponent(x: f64) -> i32 {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    if biased == 0 {
        // Subnormal: the value is m 2^-1074 with m < 2^52.
        let m = bits & ((1u64 << 52) - 1);
        63 - m.leading_zeros() as i32 - 1074
    } else {
        biased - 1023
    }
}

/// `2^e` where it is a finite double (`-1074 <= e <= 1023`; below `-1022` a subnormal, still
/// exact).
fn power_of_two(e: i32) -> Option<f64> {
    match e {
        -1022..=1023 => Some(f64::from_bits(((e + 1023) as u64) << 52)),
        -1074..=-1023 => Some(f64::from_bits(1u64 << (e + 1074))),
        _ => None,
    }
}

/// `positions` multiplied by `s`.
pub fn scaled(positions: &[Point3], s: f64) -> Vec<Point3> {
    positions
        .iter()
        .map(|p| Point3::from(p.coords * s))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponents_and_powers_are_exact() {
        // `powi` is not exact for subnormal results in every build profile: the bounds come
        // from `power_of_two` itself, checked against exact constants below.
        for x in [1.0, 1.5, 2.0, 3e300, 1e-300, 5e-324, 3e-320, f64::MAX] {
            let e = binary_exponent(x);
            assert!(power_of_two(e).unwrap() <= x, "{x}");
            if let Some(hi) = power_of_two(e + 1) {
                assert!(x < hi, "{x}");
            }
        }
        assert_eq!(binary_exponent(5e-324), -1074);
        assert_eq!(binary_exponent(1.5), 0);
        assert_eq!(binary_exponent(f64::MAX), 1023);
        assert_eq!(power_of_two(0), Some(1.0));
        assert_eq!(power_of_two(-1), Some(0.5));
        assert_eq!(power_of_two(-1022), Some(f64::MIN_POSITIVE));
        assert_eq!(power_of_two(1023), Some(f64::MAX / (2.0 - f64::EPSILON)));
        assert_eq!(power_of_two(1024), None);
        assert_eq!(power_of_two(-1074), Some(5e-324));
        assert_eq!(power_of_two(-1075), None);
    }

    #[test]
    fn only_extreme_extents_are_scaled() {
        let at = |x: f64| [Point3::new(-x, 0.0, 0.0), Point3::new(x, 0.5 * x, 0.0)];
        for x in [1e-50, 1.0, 1e50] {
            assert_eq!(unit_scale(&at(x)), None, "{x}");
        }
        for x in [1e-300, 1e-100, 1e100, 1e300, 8e307] {
            let s = unit_scale(&at(x)).unwrap();
            // The extent 2x comes to [1, 2).
            let e = 2.0 * x * s;
            assert!((1.0..2.0).contains(&e), "{x}: {e}");
        }
        // Coordinates of opposite signs near the largest double: the extent overflows, its
        // half does not.
        let s = unit_scale(&at(1.5e308)).unwrap();
        assert!((1.0..2.0).contains(&(1.5e308 * s * 2.0)));
        // No extent, or nothing finite: nothing to scale.
        assert_eq!(unit_scale(&[Point3::new(1e300, 1e300, 1e300)]), None);
        assert_eq!(unit_scale(&[Point3::new(f64::NAN, 0.0, 0.0)]), None);
        assert_eq!(unit_scale(&[]), None);
    }
}
