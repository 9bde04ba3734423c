//! Curvature: the estimator interface, the pieces a fit is made of, and the estimators. The
//! quantities they produce live in [`crate::field`].
//!
//! [`baselines`]: the six comparison methods of the thesis (ch. 3, 6).

pub mod adaptive;
pub mod baselines;
pub mod bias_pool;
pub mod derivative;
mod estimator;
pub mod joint;
pub mod m_estimation;
pub mod model;
pub mod one_ring;
pub mod registry;
mod samples;
mod weights;

pub use adaptive::{Adaptive, Fixed, SupportKind, SupportSelector};
pub use estimator::{CurvatureEstimator, Surface};
pub use joint::FitModel;
pub use m_estimation::MEstimation;
pub use one_ring::OneRing;
pub use samples::{
    CentrePairSampler, DenseSampler, EdgeSampler, NormalVariationSample, OneRingSampler,
    SampleBuffer, Sampler, SamplerKind,
};
pub use weights::{
    GeometricWeight, InverseSquaredDistance, PairGeometry, SoftenedInverseSquaredDistance, Uniform,
    VoronoiOverLengthSquared, WeightKind,
};
