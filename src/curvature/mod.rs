//! Curvature: the shape operator, the estimator interface, and the estimators.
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
mod shape_operator;
mod weights;

pub use adaptive::{Adaptive, Fixed, SupportKind, SupportSelector};
pub use estimator::{
    CloudGeometry, Column, CurvatureDerivative, CurvatureEstimator, CurvatureField, Status, Surface,
};
pub use joint::FitModel;
pub use m_estimation::MEstimation;
pub use one_ring::OneRing;
pub use samples::{
    CentrePairSampler, DenseSampler, EdgeSampler, NormalVariationSample, OneRingSampler,
    SampleBuffer, Sampler, SamplerKind,
};
pub use shape_operator::{rotate_tangents_onto, PrincipalCurvatures, ShapeOperator};
pub use weights::{
    GeometricWeight, InverseSquaredDistance, PairGeometry, SoftenedInverseSquaredDistance, Uniform,
    VoronoiOverLengthSquared, WeightKind,
};
