//! The record of one robust fit at one support radius: what the support selection
//! ([`super::adaptive`]) and its pooled-bias pass ([`super::bias_pool`]) both read.

/// One robust fit at one support radius, as a [`SupportSelector`](super::SupportSelector) sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadiusFit {
    /// The support factor (radius in units of `h`).
    pub factor: f64,
    /// The support radius.
    pub radius: f64,
    /// The fitted parameters `(a, b, c, d, e)` in the vertex's frame (for a selector that
    /// compares fits, the initial estimate's principal basis). A fit of the joint model
    /// ([`crate::fit::FitModel::Joint`]) has `c = e = 0`: the shape operator `(a, b, d)` is kept, its
    /// derivative unknowns are not.
    pub x: [f64; 5],
    /// Standard errors of `(a, b, d)` ([`super::adaptive::fit_standard_errors`]); `None` when they were not
    /// computed ([`SupportSelector::needs_statistics`](super::SupportSelector::needs_statistics) is false) or are undefined.
    pub std_err: Option<[f64; 3]>,
    /// The final IRLS scale.
    pub sigma: f64,
    /// Number of samples of the fit.
    pub samples: usize,
    /// Whether this is the initial least-squares estimate ([`SupportSelector::uses_initial`](super::SupportSelector::uses_initial)),
    /// not an IRLS fit.
    pub initial: bool,
}

impl RadiusFit {
    /// The shape-operator entries `(a, b, d)`.
    #[inline]
    pub fn shape_entries(&self) -> [f64; 3] {
        [self.x[0], self.x[1], self.x[3]]
    }
}
