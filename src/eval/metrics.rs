//! Error metrics of one estimate against the analytic truth on one mesh (thesis ch. 6).

use crate::field::{CurvatureField, PrincipalCurvatures};
use crate::{Error, Result};

/// Share of the largest analytic curvature magnitude below which the principal directions are
/// not compared: the angular error of `d1` is measured only where
/// `|k1 - k2| > DIRECTION_GAP * max |k|` (issue 5; near umbilics `d1` is ill-defined).
pub const DIRECTION_GAP: f64 = 0.1;

/// The errors of one estimator on one mesh.
///
/// The *evaluated* vertices are those not excluded by the mask (the protocol's mask excludes the
/// 2-ring of every boundary vertex and of the cone's apex) that have an analytic value. With `E`
/// the evaluated vertices that have an estimate, `n = |E|`,
/// `x~` the estimate and `x` the analytic value:
/// * `rms_x = sqrt( (1/n) sum_{i in E} (x~_i - x_i)^2 )` for `x` in `k1`, `k2`, `H`, `K`
///   (thesis ch. 6, "RMS error");
/// * `angle_d1_deg`: the mean over the vertices of `E` with `|k1 - k2| > 0.1 max |k|` of the angle
///   between the estimated and the analytic `d1` modulo 180 degrees, `acos(|d1~ . d1| / (|d1~| |d1|))`,
///   in degrees (in `[0, 90]`). `max |k|` is the largest `max(|k1|, |k2|)` of the *analytic* values
///   over the evaluated vertices of this mesh (estimated or not), so the set of compared vertices
///   does not depend on the method;
/// * `median_abs_dh`, `p99_abs_dh`: the median and the 99th percentile of `|H~ - H|` over `E`, by
///   linear interpolation between order statistics (Hyndman and Fan 1996, definition 7: with the
///   sorted values `y_0 <= .. <= y_{n-1}` and `h = (n - 1) q`, the `q`-quantile is
///   `y_floor(h) + (h - floor(h)) (y_floor(h)+1 - y_floor(h))`).
///
/// Evaluated vertices without an estimate are *not* in `E`: they are counted in
/// [`MeshMetrics::unestimated`] and left out of every error. A value is `None` when its set is
/// empty (never NaN).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MeshMetrics {
    /// Number of vertices of the mesh.
    pub vertices: usize,
    /// Number of evaluated vertices (outside the exclusion mask).
    pub evaluated: usize,
    /// Evaluated vertices without an estimate (left out of the errors).
    pub unestimated: usize,
    /// Vertices of the whole mesh without an estimate (excluded ones included).
    pub unestimated_all: usize,
    /// RMS error of `k1`.
    pub rms_k1: Option<f64>,
    /// RMS error of `k2`.
    pub rms_k2: Option<f64>,
    /// RMS error of the mean curvature `H`.
    pub rms_h: Option<f64>,
    /// RMS error of the Gaussian curvature `K`.
    pub rms_k: Option<f64>,
    /// Mean angular error of `d1` modulo 180 degrees, in degrees.
    pub angle_d1_deg: Option<f64>,
    /// Number of vertices the angular error is averaged over.
    pub angle_vertices: usize,
    /// Median of `|H~ - H|`.
    pub median_abs_dh: Option<f64>,
    /// 99th percentile of `|H~ - H|`.
    pub p99_abs_dh: Option<f64>,
    /// `max(|k1|, |k2|)` of the analytic values over the evaluated vertices (the reference of the
    /// direction threshold).
    pub max_abs_k: f64,
}

/// Reusable buffers of [`mesh_metrics_with`].
#[derive(Clone, Debug, Default)]
pub struct MetricsScratch {
    abs_dh: Vec<f64>,
}

/// Computes the [`MeshMetrics`] of `field` against `truth` (analytic values per vertex, `None`
/// where undefined), over the vertices `i` with `exclude[i] == false` and `truth[i]` defined.
///
/// Errors: [`Error::InvalidParameter`] if the three lengths differ or a truth value is not
/// finite.
///
/// ```
/// use curvest::field::{CurvatureField, PrincipalCurvatures};
/// use curvest::eval::mesh_metrics;
/// use curvest::geometry::Vec3;
/// let t = PrincipalCurvatures { k1: 2.0, k2: 1.0, d1: Vec3::x(), d2: Vec3::y() };
/// let mut e = t;
/// e.k1 += 0.5;
/// let field = CurvatureField::from_results(vec![Ok(e), Ok(t)]);
/// let m = mesh_metrics(&[Some(t), Some(t)], &[false, false], &field).unwrap();
/// // errors of k1: 0.5 and 0, so RMS = sqrt(0.25 / 2)
/// assert!((m.rms_k1.unwrap() - (0.125f64).sqrt()).abs() < 1e-15);
/// assert_eq!(m.rms_k2, Some(0.0));
/// ```
pub fn mesh_metrics(
    truth: &[Option<PrincipalCurvatures>],
    exclude: &[bool],
    field: &CurvatureField,
) -> Result<MeshMetrics> {
    mesh_metrics_with(truth, exclude, field, &mut MetricsScratch::default())
}

/// [`mesh_metrics`] with caller-owned scratch buffers.
pub fn mesh_metrics_with(
    truth: &[Option<PrincipalCurvatures>],
    exclude: &[bool],
    field: &CurvatureField,
    scratch: &mut MetricsScratch,
) -> Result<MeshMetrics> {
    let n = truth.len();
    if exclude.len() != n || field.values.len() != n {
        return Err(Error::InvalidParameter {
            name: "truth",
            reason: format!(
                "{} truth values, {} mask entries and {} estimates: the counts must agree",
                n,
                exclude.len(),
                field.values.len()
            ),
        });
    }
    if let Some(i) = truth.iter().position(|t| t.is_some_and(|t| !t.is_finite())) {
        return Err(Error::InvalidParameter {
            name: "truth",
            reason: format!("the analytic value at vertex {i} is not finite"),
        });
    }
    let mut m = MeshMetrics {
        vertices: n,
        ..Default::default()
    };
    m.unestimated_all = field.values.iter().filter(|v| v.is_none()).count();
    // the direction threshold: analytic values over every evaluated vertex
    let mut max_abs_k = 0.0f64;
    for (t, _) in truth.iter().zip(exclude).filter(|(_, &x)| !x) {
        if let Some(t) = t {
            max_abs_k = max_abs_k.max(t.k1.abs()).max(t.k2.abs());
        }
    }
    m.max_abs_k = max_abs_k;
    let gap = DIRECTION_GAP * max_abs_k;

    let (mut s1, mut s2, mut sh, mut sk, mut sa) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut count = 0usize;
    scratch.abs_dh.clear();
    for i in 0..n {
        let Some(t) = truth[i].as_ref().filter(|_| !exclude[i]) else {
            continue;
        };
        m.evaluated += 1;
        let Some(e) = field.values[i] else {
            m.unestimated += 1;
            continue;
        };
        if !e.is_finite() {
            // the estimator contract forbids it; count it as unestimated rather than poison the mean
            m.unestimated += 1;
            continue;
        }
        count += 1;
        s1 += (e.k1 - t.k1).powi(2);
        s2 += (e.k2 - t.k2).powi(2);
        let dh = e.mean() - t.mean();
        sh += dh * dh;
        sk += (e.gauss() - t.gauss()).powi(2);
        scratch.abs_dh.push(dh.abs());
        if (t.k1 - t.k2).abs() > gap {
            if let Some(a) = axis_angle_deg(&e.d1, &t.d1) {
                sa += a;
                m.angle_vertices += 1;
            }
        }
    }
    if count > 0 {
        let c = count as f64;
        m.rms_k1 = Some((s1 / c).sqrt());
        m.rms_k2 = Some((s2 / c).sqrt());
        m.rms_h = Some((sh / c).sqrt());
        m.rms_k = Some((sk / c).sqrt());
        scratch.abs_dh.sort_unstable_by(f64::total_cmp);
        m.median_abs_dh = quantile_sorted(&scratch.abs_dh, 0.5);
        m.p99_abs_dh = quantile_sorted(&scratch.abs_dh, 0.99);
    }
    if m.angle_vertices > 0 {
        m.angle_d1_deg = Some(sa / m.angle_vertices as f64);
    }
    Ok(m)
}

/// The angle in degrees between two lines spanned by `a` and `b` (modulo 180 degrees, so in
/// `[0, 90]`): `acos(|a . b| / (|a| |b|))`. `None` if either vector is zero or not finite.
///
/// ```
/// use curvest::eval::axis_angle_deg;
/// use curvest::geometry::Vec3;
/// assert!((axis_angle_deg(&Vec3::x(), &-Vec3::x()).unwrap()).abs() < 1e-12);
/// assert!((axis_angle_deg(&Vec3::x(), &Vec3::new(1.0, 1.0, 0.0)).unwrap() - 45.0).abs() < 1e-12);
/// ```
pub fn axis_angle_deg(a: &crate::geometry::Vec3, b: &crate::geometry::Vec3) -> Option<f64> {
    let l = a.norm() * b.norm();
    if !(l > 0.0 && l.is_finite()) {
        return None;
    }
    // atan2 of |a x b| and |a . b| is accurate near 0 and 90 degrees, unlike acos
    let c = a.dot(b).abs();
    let s = a.cross(b).norm();
    Some(s.atan2(c).to_degrees())
}

/// The `q`-quantile (`0 <= q <= 1`) of sorted values by linear interpolation between order
/// statistics (Hyndman and Fan 1996, definition 7, R's default). `None` if `sorted` is empty.
///
/// ```
/// use curvest::eval::quantile_sorted;
/// assert_eq!(quantile_sorted(&[1.0, 2.0, 3.0, 4.0], 0.5), Some(2.5));
/// assert_eq!(quantile_sorted(&[1.0, 2.0, 3.0, 4.0], 1.0), Some(4.0));
/// ```
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let h = (sorted.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// The metrics written per (mesh, method), in the order of the CSV and the reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Metric {
    /// [`MeshMetrics::rms_k1`].
    RmsK1,
    /// [`MeshMetrics::rms_k2`].
    RmsK2,
    /// [`MeshMetrics::rms_h`].
    RmsH,
    /// [`MeshMetrics::rms_k`].
    RmsK,
    /// [`MeshMetrics::angle_d1_deg`].
    AngleD1,
    /// [`MeshMetrics::median_abs_dh`].
    MedianAbsDh,
    /// [`MeshMetrics::p99_abs_dh`].
    P99AbsDh,
    /// [`MeshMetrics::unestimated`].
    Unestimated,
    /// [`MeshMetrics::unestimated_all`].
    UnestimatedAll,
    /// [`MeshMetrics::evaluated`].
    Evaluated,
    /// [`MeshMetrics::angle_vertices`].
    AngleVertices,
    /// [`MeshMetrics::vertices`].
    Vertices,
}

impl Metric {
    /// Every metric, in output order.
    pub const ALL: [Metric; 12] = [
        Metric::RmsK1,
        Metric::RmsK2,
        Metric::RmsH,
        Metric::RmsK,
        Metric::AngleD1,
        Metric::MedianAbsDh,
        Metric::P99AbsDh,
        Metric::Unestimated,
        Metric::UnestimatedAll,
        Metric::Evaluated,
        Metric::AngleVertices,
        Metric::Vertices,
    ];

    /// The four RMS metrics, in the order of the thesis's plots.
    pub const RMS: [Metric; 4] = [Metric::RmsK1, Metric::RmsK2, Metric::RmsH, Metric::RmsK];

    /// The name in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Metric::RmsK1 => "rms_k1",
            Metric::RmsK2 => "rms_k2",
            Metric::RmsH => "rms_H",
            Metric::RmsK => "rms_K",
            Metric::AngleD1 => "angle_d1_deg",
            Metric::MedianAbsDh => "median_abs_dH",
            Metric::P99AbsDh => "p99_abs_dH",
            Metric::Unestimated => "unestimated",
            Metric::UnestimatedAll => "unestimated_all",
            Metric::Evaluated => "evaluated",
            Metric::AngleVertices => "angle_vertices",
            Metric::Vertices => "vertices",
        }
    }

    /// A label for plots and tables.
    pub fn label(self) -> &'static str {
        match self {
            Metric::RmsK1 => "RMS k1",
            Metric::RmsK2 => "RMS k2",
            Metric::RmsH => "RMS H",
            Metric::RmsK => "RMS K",
            Metric::AngleD1 => "mean angle of d1 (deg)",
            Metric::MedianAbsDh => "median |dH|",
            Metric::P99AbsDh => "99th percentile |dH|",
            Metric::Unestimated => "unestimated (evaluated)",
            Metric::UnestimatedAll => "unestimated (all)",
            Metric::Evaluated => "evaluated vertices",
            Metric::AngleVertices => "vertices with a d1 error",
            Metric::Vertices => "vertices",
        }
    }

    /// The value of this metric in `m` (`None` where its set was empty).
    pub fn value(self, m: &MeshMetrics) -> Option<f64> {
        match self {
            Metric::RmsK1 => m.rms_k1,
            Metric::RmsK2 => m.rms_k2,
            Metric::RmsH => m.rms_h,
            Metric::RmsK => m.rms_k,
            Metric::AngleD1 => m.angle_d1_deg,
            Metric::MedianAbsDh => m.median_abs_dh,
            Metric::P99AbsDh => m.p99_abs_dh,
            Metric::Unestimated => Some(m.unestimated as f64),
            Metric::UnestimatedAll => Some(m.unestimated_all as f64),
            Metric::Evaluated => Some(m.evaluated as f64),
            Metric::AngleVertices => Some(m.angle_vertices as f64),
            Metric::Vertices => Some(m.vertices as f64),
        }
    }

    /// Parses a CSV name.
    pub fn from_name(s: &str) -> Option<Metric> {
        Metric::ALL.into_iter().find(|m| m.name() == s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Status;
    use crate::geometry::Vec3;

    fn pc(k1: f64, k2: f64, d1: Vec3) -> PrincipalCurvatures {
        PrincipalCurvatures::from_values(k1, k2, d1, Vec3::z())
    }

    #[test]
    fn mask_and_missing_are_excluded() {
        let t = [Some(pc(1.0, 0.0, Vec3::x())); 5];
        // vertex 0 excluded (huge error), vertex 1 unestimated, vertices 2, 3 errors 0.3 and 0.4 in k1
        let res = vec![
            Ok(pc(100.0, 0.0, Vec3::x())),
            Err(Status::InsufficientNeighbours),
            Ok(pc(1.3, 0.0, Vec3::x())),
            Ok(pc(1.4, 0.0, Vec3::y())),
            Ok(pc(7.0, 0.0, Vec3::y())),
        ];
        let f = CurvatureField::from_results(res);
        let mut t = t;
        t[4] = None; // no truth: not evaluated even though the mask keeps it
        let m = mesh_metrics(&t, &[true, false, false, false, false], &f).unwrap();
        assert_eq!(m.evaluated, 3);
        assert_eq!(m.unestimated, 1);
        assert_eq!(m.unestimated_all, 1);
        // sqrt((0.09 + 0.16) / 2), exact up to a few ulps
        assert!((m.rms_k1.unwrap() - (0.125f64).sqrt()).abs() < 1e-15);
        assert_eq!(m.rms_k2, Some(0.0));
        // d1 errors 0 and 90 degrees: mean 45
        assert_eq!(m.angle_vertices, 2);
        assert!((m.angle_d1_deg.unwrap() - 45.0).abs() < 1e-12);
        // |dH| = 0.15, 0.2: median 0.175, p99 = 0.15 + 0.99 * 0.05
        assert!((m.median_abs_dh.unwrap() - 0.175).abs() < 1e-15);
        assert!((m.p99_abs_dh.unwrap() - (0.15 + 0.99 * 0.05)).abs() < 1e-15);
    }

    #[test]
    fn directions_skipped_near_umbilics() {
        // max|k| = 2 (vertex 1); vertex 0 has a gap 0.1 < 0.2: not compared
        let t = [Some(pc(1.0, 0.9, Vec3::x())), Some(pc(2.0, 0.0, Vec3::x()))];
        let f = CurvatureField::from_results(vec![
            Ok(pc(1.0, 0.9, Vec3::y())),
            Ok(pc(2.0, 0.0, Vec3::x())),
        ]);
        let m = mesh_metrics(&t, &[false, false], &f).unwrap();
        assert_eq!(m.max_abs_k, 2.0);
        assert_eq!(m.angle_vertices, 1);
        assert_eq!(m.angle_d1_deg, Some(0.0));
    }

    #[test]
    fn empty_sets_give_none_and_bad_lengths_error() {
        let t = [Some(pc(1.0, 0.0, Vec3::x()))];
        let f = CurvatureField::from_results(vec![Err(Status::NoNormal)]);
        let m = mesh_metrics(&t, &[false], &f).unwrap();
        assert_eq!(m.rms_h, None);
        assert_eq!(m.p99_abs_dh, None);
        assert_eq!(m.angle_d1_deg, None);
        assert!(mesh_metrics(&t, &[true, false], &f).is_err());
    }

    #[test]
    fn metric_names_round_trip() {
        for m in Metric::ALL {
            assert_eq!(Metric::from_name(m.name()), Some(m));
        }
    }
}
