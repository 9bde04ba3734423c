//! The curvature estimators and their common interface: the one-ring fit (thesis ch. 4), the
//! robust M-estimation with its support selection (ch. 5), and the comparison methods. The
//! pieces a fit is made of live in [`crate::fit`]; the quantities they produce in
//! [`crate::field`].
//!
//! [`baselines`]: the six comparison methods of the thesis (ch. 3, 6).

pub mod adaptive;
pub mod baselines;
pub mod bias_pool;
pub mod derivative;
mod estimator;
pub mod m_estimation;
pub mod one_ring;
mod radius_fit;
pub mod registry;
pub mod uncertainty;

pub use adaptive::{Adaptive, Fixed, SupportKind, SupportSelector, SurfaceStats};
pub use estimator::{CurvatureEstimator, Surface};
pub use m_estimation::MEstimation;
pub use one_ring::OneRing;
