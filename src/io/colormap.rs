//! The colour map of the PLY writer: diverging on mean curvature.
//!
//! With `H` the mean curvature of a vertex and `s` the 95th percentile of `|H|` over the
//! vertices that have an estimate (a robust scale: a few spikes at noisy or degenerate vertices
//! do not wash out the rest), the vertex's colour is `diverging(clamp(H / s, -1, 1))`: blue for
//! `H / s = -1` (bending towards the normal), white for `0`, red for `+1` (bending away from the
//! normal, as a sphere with outward normals does, DESIGN.md §1), linearly in between. Vertices
//! without an estimate are mid grey. If `s = 0` (a flat surface) every estimated vertex is white.

use crate::field::CurvatureField;

/// Colour of vertices without an estimate.
pub const MISSING: [u8; 3] = [128, 128, 128];
/// Colour at `t = -1`.
pub const NEGATIVE: [u8; 3] = [33, 102, 172];
/// Colour at `t = 0`.
pub const ZERO: [u8; 3] = [247, 247, 247];
/// Colour at `t = +1`.
pub const POSITIVE: [u8; 3] = [178, 24, 43];
/// The quantile of `|H|` the map saturates at.
pub const CLIP_QUANTILE: f64 = 0.95;

/// The diverging map: `t` in `[-1, 1]` (clamped; NaN gives [`MISSING`]) to RGB.
///
/// ```
/// use curvest::io::colormap::{diverging, NEGATIVE, POSITIVE, ZERO};
/// assert_eq!(diverging(-1.0), NEGATIVE);
/// assert_eq!(diverging(0.0), ZERO);
/// assert_eq!(diverging(7.0), POSITIVE);
/// ```
pub fn diverging(t: f64) -> [u8; 3] {
    if t.is_nan() {
        return MISSING;
    }
    let t = t.clamp(-1.0, 1.0);
    let (end, s) = if t < 0.0 {
        (NEGATIVE, -t)
    } else {
        (POSITIVE, t)
    };
    let mut c = [0u8; 3];
    for k in 0..3 {
        let v = ZERO[k] as f64 + s * (end[k] as f64 - ZERO[k] as f64);
        c[k] = v.round().clamp(0.0, 255.0) as u8;
    }
    c
}

/// The `q`-quantile (nearest rank, `0 <= q <= 1`) of `|x|` over the finite values; 0 if none.
pub fn abs_quantile(values: impl IntoIterator<Item = f64>, q: f64) -> f64 {
    let mut a: Vec<f64> = values
        .into_iter()
        .filter(|x| x.is_finite())
        .map(f64::abs)
        .collect();
    if a.is_empty() {
        return 0.0;
    }
    let k = ((q.clamp(0.0, 1.0) * (a.len() - 1) as f64).round() as usize).min(a.len() - 1);
    let (_, v, _) = a.select_nth_unstable_by(k, f64::total_cmp);
    *v
}

/// One colour per vertex of `field`, by the map described in the module docs.
pub fn mean_curvature_colors(field: &CurvatureField) -> Vec<[u8; 3]> {
    let s = abs_quantile(
        field.values.iter().flatten().map(|p| p.mean()),
        CLIP_QUANTILE,
    );
    field
        .values
        .iter()
        .map(|v| match v {
            None => MISSING,
            Some(p) if s > 0.0 => diverging(p.mean() / s),
            Some(_) => ZERO,
        })
        .collect()
}
