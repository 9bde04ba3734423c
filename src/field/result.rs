//! The per-vertex output of an estimator: the field of principal curvatures, each vertex's
//! status, curvature derivatives and named diagnostic columns.

use super::PrincipalCurvatures;

/// Why a vertex has (or lacks) an estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Status {
    /// Estimated normally.
    #[default]
    Ok,
    /// Too few usable neighbours for the fit (the system was singular): no estimate.
    InsufficientNeighbours,
    /// The vertex has no normal (isolated, or all its faces degenerate): no estimate.
    NoNormal,
    /// The fit produced non-finite numbers: no estimate.
    NotFinite,
    /// Estimated by a fallback (for example fewer terms or the initial guess), still valid.
    Fallback,
    /// Estimated on a non-orientable component (a Möbius strip): the normal follows a local
    /// orientation of the vertex's neighbourhood, so the sign of `k1`, `k2` and `H` has no
    /// global meaning (see [`crate::geometry::orient`]).
    NonOrientable,
    /// Estimated at a non-manifold vertex: its faces form several fans, or it lies on an edge
    /// shared by more than two faces. Where its faces form several fans, the vertex is split
    /// into one per fan ([`crate::geometry::fans::split_fans`]) and the value is that of its
    /// largest fan's sheet alone; where they form one fan (the sheets of an edge of more than
    /// two faces joined round the vertex by other edges), the support mixes the sheets and the
    /// value describes none of them alone (see docs/robustness.md, "Non-manifold input").
    NonManifold,
    /// A point of a cloud that lies farther from the surface its neighbours define than their
    /// noise explains (a stray scanner return): no estimate.
    Outlier,
    /// Estimated at a vertex of a thin part: the support ball holds the surface's other side
    /// (points whose normal opposes the centre's, closer along the centre's normal than the
    /// support radius), so a small perturbation can move the estimate by much more than its
    /// size (see docs/robustness.md, "Continuity").
    Thin,
}

impl Status {
    /// Name used in CSV diagnostics and warnings.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::InsufficientNeighbours => "insufficient-neighbours",
            Status::NoNormal => "no-normal",
            Status::NotFinite => "not-finite",
            Status::Fallback => "fallback",
            Status::NonOrientable => "non-orientable",
            Status::NonManifold => "non-manifold",
            Status::Outlier => "outlier",
            Status::Thin => "thin",
        }
    }

    /// Whether the vertex has an estimate.
    pub fn has_estimate(self) -> bool {
        matches!(
            self,
            Status::Ok
                | Status::Fallback
                | Status::NonOrientable
                | Status::NonManifold
                | Status::Thin
        )
    }

    /// Every status, in the order of [`Status::code`].
    pub const ALL: [Status; 9] = [
        Status::Ok,
        Status::InsufficientNeighbours,
        Status::NoNormal,
        Status::NotFinite,
        Status::Fallback,
        Status::NonOrientable,
        Status::NonManifold,
        Status::Outlier,
        Status::Thin,
    ];

    /// A small stable number for formats without text fields (the PLY writer's `status`
    /// property, whose header lists `code name` for every status): `ok` is 0, and
    /// `Status::ALL[s.code()] == s` for every status.
    pub fn code(self) -> u8 {
        match self {
            Status::Ok => 0,
            Status::InsufficientNeighbours => 1,
            Status::NoNormal => 2,
            Status::NotFinite => 3,
            Status::Fallback => 4,
            Status::NonOrientable => 5,
            Status::NonManifold => 6,
            Status::Outlier => 7,
            Status::Thin => 8,
        }
    }
}

/// The derivative of the shape operator at a vertex, a symmetric 2x2x2 tensor (thesis §4.4,
/// Rusinkiewicz 2004 §4), stored by its four distinct entries in the principal frame
/// `(d1, d2)` of the vertex:
/// `c[0] = C111`, `c[1] = C112`, `c[2] = C122`, `c[3] = C222`, where
/// `C_ijk = (D_{e_k} II)(e_i, e_j)` (with `e_1 = d1`, `e_2 = d2`). In particular `C111` is the
/// derivative of `k1` along `d1` and `C222` that of `k2` along `d2`. Units: 1/length^2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvatureDerivative {
    /// `[C111, C112, C122, C222]` in the principal frame.
    pub c: [f64; 4],
}

/// A named per-vertex numeric column (fit diagnostics and other extras), written after the
/// contract's columns; `None` is written as an empty field.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Header name.
    pub name: String,
    /// One value per vertex.
    pub values: Vec<Option<f64>>,
    /// The power of length in the column's unit: 1 for a length (a support radius), 0 for a
    /// count, a share or a unitless scale ([`CurvatureField::scale_lengths`] reads it).
    pub length_power: i32,
}

/// The result of an estimator: one entry per vertex or point, in input order.
#[derive(Clone, Debug, Default)]
pub struct CurvatureField {
    /// Principal curvatures, `None` where [`CurvatureField::status`] says there is no estimate.
    pub values: Vec<Option<PrincipalCurvatures>>,
    /// Per-vertex status.
    pub status: Vec<Status>,
    /// Curvature derivatives, when requested and supported.
    pub derivatives: Option<Vec<Option<CurvatureDerivative>>>,
    /// Extra per-vertex columns (diagnostics).
    pub diagnostics: Vec<Column>,
    /// Standard errors of the estimate, for estimators whose fit gives them (the robust
    /// M-estimation, [`crate::curvature::uncertainty`]); `None` for the others.
    pub uncertainty: Option<Vec<Option<CurvatureUncertainty>>>,
}

/// The standard errors of one vertex's curvature estimate (1/length for `k1`, `k2`, `H`;
/// 1/length^2 for `K`; radians for the angle of `d1`), from the covariance of the fitted
/// shape-operator entries ([`crate::curvature::uncertainty`] writes out the propagation).
///
/// `se_angle` is `None` where the principal directions are not determined by the data: where
/// the gap `k1 - k2` is below twice its own standard error (near umbilics the first-order error
/// of the angle, `se(gap) / gap`, is unbounded, and the angle is uniform on `[-pi/2, pi/2)`
/// at an exact umbilic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvatureUncertainty {
    /// Standard error of `k1`.
    pub se_k1: f64,
    /// Standard error of `k2`.
    pub se_k2: f64,
    /// Standard error of the mean curvature `H`.
    pub se_mean: f64,
    /// Standard error of the Gaussian curvature `K`.
    pub se_gauss: f64,
    /// Standard error of the angle of `d1` in the tangent plane (radians), `None` near umbilics.
    pub se_angle: Option<f64>,
    /// The estimated size of the bias of `H` at the fit's support radius, `None` where the fit
    /// has no bias estimate ([`crate::curvature::uncertainty::bias_bound`]). The bias-aware
    /// interval of `H` at level `gamma` is `H +- se_mean cv_gamma(bias_mean / se_mean)`,
    /// `cv_gamma(t)` the `gamma` quantile of `|N(t, 1)|`
    /// ([`crate::curvature::uncertainty::bias_aware_half_width`]).
    pub bias_mean: Option<f64>,
    /// The estimated size of the bias of `k1` and of `k2`: that of `H` plus that of
    /// `D = (k1 - k2) / 2` (`k1,2 = H +- D`), plus, where the gap `k1 - k2` is below twice its
    /// standard error, the estimated `D` itself (near an umbilic `D >= 0` is biased upwards by
    /// up to its own value). The bias-aware interval of `k1` is
    /// `k1 +- se_k1 cv_gamma(bias_k / se_k1)`, as for `H`.
    pub bias_k: Option<f64>,
    /// The umbilic part of [`CurvatureUncertainty::bias_k`]: `(k1 - k2) / 2` where the gap is
    /// below twice its standard error, else 0.
    pub umbilic_bias: f64,
}

impl CurvatureUncertainty {
    /// The column names, in the order of [`CurvatureUncertainty::values`].
    pub const COLUMNS: [&'static str; 7] = [
        "se_k1",
        "se_k2",
        "se_mean",
        "se_gauss",
        "se_angle",
        "bias_mean",
        "bias_k",
    ];

    /// The power of length in each column's unit, in the order of
    /// [`CurvatureUncertainty::COLUMNS`]: -1 for the curvatures' errors and bounds, -2 for
    /// `K`'s, 0 for the angle.
    pub const LENGTH_POWERS: [i32; 7] = [-1, -1, -1, -2, 0, -1, -1];

    /// The same standard errors for the surface scaled by `s` (curvatures divide by `s`).
    pub fn scaled(self, s: f64) -> Self {
        Self {
            se_k1: self.se_k1 / s,
            se_k2: self.se_k2 / s,
            se_mean: self.se_mean / s,
            se_gauss: self.se_gauss / (s * s),
            se_angle: self.se_angle,
            bias_mean: self.bias_mean.map(|b| b / s),
            bias_k: self.bias_k.map(|b| b / s),
            umbilic_bias: self.umbilic_bias / s,
        }
    }

    /// The values in the order of [`CurvatureUncertainty::COLUMNS`].
    pub fn values(&self) -> [Option<f64>; 7] {
        [
            Some(self.se_k1),
            Some(self.se_k2),
            Some(self.se_mean),
            Some(self.se_gauss),
            self.se_angle,
            self.bias_mean,
            self.bias_k,
        ]
    }

    /// The same standard errors with the bias bounds `bias_mean` of `H` and `bias_deviator` of
    /// `D = (k1 - k2) / 2`.
    pub fn with_bias(self, bias_mean: f64, bias_deviator: f64) -> Self {
        Self {
            bias_mean: Some(bias_mean),
            bias_k: Some(bias_mean + bias_deviator + self.umbilic_bias),
            ..self
        }
    }
}

impl CurvatureField {
    /// A field from per-vertex results, deriving the status from the option (`Ok` / given
    /// `missing` status) and turning any non-finite estimate into `NotFinite`.
    pub fn from_results(results: Vec<std::result::Result<PrincipalCurvatures, Status>>) -> Self {
        let mut values = Vec::with_capacity(results.len());
        let mut status = Vec::with_capacity(results.len());
        for r in results {
            match r {
                Ok(p) if p.is_finite() => {
                    values.push(Some(p));
                    status.push(Status::Ok);
                }
                Ok(_) => {
                    values.push(None);
                    status.push(Status::NotFinite);
                }
                Err(s) => {
                    values.push(None);
                    status.push(s);
                }
            }
        }
        Self {
            values,
            status,
            derivatives: None,
            diagnostics: Vec::new(),
            uncertainty: None,
        }
    }

    /// The columns written after the contract's, the derivatives' and `status`: every
    /// diagnostics column, then the standard errors `se_k1, se_k2, se_mean, se_gauss,
    /// se_angle, bias_mean, bias_k` when the field has them (empty where the vertex has no estimate or the value
    /// is undefined).
    /// The diagnostics are borrowed; the standard-error columns are made from the per-vertex
    /// values.
    pub fn extra_columns(&self) -> Vec<std::borrow::Cow<'_, Column>> {
        let mut out: Vec<_> = self
            .diagnostics
            .iter()
            .map(std::borrow::Cow::Borrowed)
            .collect();
        if let Some(u) = &self.uncertainty {
            for (k, name) in CurvatureUncertainty::COLUMNS.iter().enumerate() {
                out.push(std::borrow::Cow::Owned(Column {
                    name: (*name).to_string(),
                    length_power: CurvatureUncertainty::LENGTH_POWERS[k],
                    values: u
                        .iter()
                        .zip(&self.values)
                        .map(|(u, v)| {
                            v.and(*u)
                                .and_then(|u| u.values()[k])
                                .filter(|x| x.is_finite())
                        })
                        .collect(),
                }));
            }
        }
        out
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether the field has no rows.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The field of the same surface scaled by `s` about the origin (`s` positive and finite):
    /// curvatures and their standard errors divide by `s`, the Gaussian curvature, the
    /// derivatives and their errors by `s^2`, a diagnostics column by `s^-p` for its
    /// [`Column::length_power`] `p`; directions, statuses and unitless columns are unchanged.
    /// With `s` a power of two every finite value is scaled exactly (unless it leaves the
    /// range of normal doubles). A row whose value or Gaussian curvature is no longer finite
    /// gets the status `not-finite` and no estimate; a diagnostics value or standard error
    /// that is no longer finite is left out (the CSV writes it empty).
    pub fn scale_lengths(&mut self, s: f64) {
        let mut lost = vec![false; self.len()];
        for (i, v) in self.values.iter_mut().enumerate() {
            if let Some(p) = v {
                p.k1 /= s;
                p.k2 /= s;
                lost[i] = !(p.is_finite() && p.gauss().is_finite());
            }
        }
        if let Some(d) = self.derivatives.as_mut() {
            for (i, c) in d.iter_mut().enumerate() {
                if let Some(c) = c {
                    for x in &mut c.c {
                        *x /= s * s;
                    }
                    lost[i] |= !c.c.iter().all(|x| x.is_finite());
                }
            }
        }
        if let Some(u) = self.uncertainty.as_mut() {
            for x in u.iter_mut() {
                *x = x.map(|e| e.scaled(s));
            }
        }
        for c in &mut self.diagnostics {
            if c.length_power != 0 {
                let f = s.powi(c.length_power);
                for x in &mut c.values {
                    *x = x.map(|y| y * f).filter(|y| y.is_finite());
                }
            }
        }
        self.mark(&lost, Status::NotFinite);
    }

    /// Splits the field at row `at`: `self` keeps rows `..at`, the returned field holds rows
    /// `at..` (every column, derivative and standard error with its row). `at` past the end
    /// leaves `self` whole and returns an empty field with the same columns.
    pub fn split_off(&mut self, at: usize) -> CurvatureField {
        let at = at.min(self.len());
        CurvatureField {
            values: self.values.split_off(at),
            status: self.status.split_off(at),
            derivatives: self
                .derivatives
                .as_mut()
                .map(|d| d.split_off(at.min(d.len()))),
            diagnostics: self
                .diagnostics
                .iter_mut()
                .map(|c| Column {
                    name: c.name.clone(),
                    length_power: c.length_power,
                    values: c.values.split_off(at.min(c.values.len())),
                })
                .collect(),
            uncertainty: self
                .uncertainty
                .as_mut()
                .map(|u| u.split_off(at.min(u.len()))),
        }
    }

    /// Sets the status of every vertex `v` with `which[v]` that has an estimate to `status`
    /// (vertices without an estimate keep the status that says why). `which` has one entry per
    /// row; rows past its end are left alone.
    pub fn flag(&mut self, which: &[bool], status: Status) {
        for ((s, v), &w) in self.status.iter_mut().zip(&self.values).zip(which) {
            if w && v.is_some() {
                *s = status;
            }
        }
    }

    /// Gives every row `i` with `mask[i]` the status `status` and no estimate (nor derivative).
    /// An empty mask changes nothing; otherwise its length must be the field's (rows past the
    /// shorter of the two are left alone).
    pub fn mark(&mut self, mask: &[bool], status: Status) {
        for (i, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
            if i >= self.values.len() {
                break;
            }
            self.values[i] = None;
            self.status[i] = status;
            if let Some(d) = self.derivatives.as_mut() {
                d[i] = None;
            }
            if let Some(u) = self.uncertainty.as_mut() {
                u[i] = None;
            }
        }
    }

    /// Count of vertices without an estimate, by status (for warnings).
    pub fn missing_counts(&self) -> Vec<(Status, usize)> {
        let mut out: Vec<(Status, usize)> = Vec::new();
        for (s, v) in self.status.iter().zip(&self.values) {
            if v.is_none() {
                match out.iter_mut().find(|(t, _)| t == s) {
                    Some((_, n)) => *n += 1,
                    None => out.push((*s, 1)),
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::Status;

    #[test]
    fn status_codes_index_the_list_and_names_are_distinct() {
        for (i, s) in Status::ALL.iter().enumerate() {
            assert_eq!(s.code() as usize, i, "{s:?}");
        }
        let mut names: Vec<_> = Status::ALL.iter().map(|s| s.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Status::ALL.len());
    }
}
