//! Curvature: the shape operator, the estimator interface, and the estimators.

pub mod derivative;
mod estimator;
pub mod one_ring;
mod samples;
mod shape_operator;
mod weights;

pub use estimator::{
    CloudGeometry, Column, CurvatureDerivative, CurvatureEstimator, CurvatureField, Status, Surface,
};
pub use one_ring::OneRing;
pub use samples::{
    CentrePairSampler, DenseSampler, EdgeSampler, NormalVariationSample, OneRingSampler,
    SampleBuffer, Sampler, SamplerKind,
};
pub use shape_operator::{rotate_tangents_onto, PrincipalCurvatures, ShapeOperator};
pub use weights::{
    GeometricWeight, InverseSquaredDistance, PairGeometry, Uniform, VoronoiOverLengthSquared,
    WeightKind,
};
