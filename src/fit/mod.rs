//! The pieces a curvature fit is made of, between the neighbourhoods and the estimators:
//! normal-variation samples and the samplers that draw them from a support region
//! ([`Sampler`]), their geometric prior weights ([`GeometricWeight`]), the linear models the robust
//! framework fits to them ([`model`] for thesis eq. 4.5, [`joint`] for the model with the
//! curvature's first derivative), and the one-ring system of thesis ch. 4 ([`ring`]).
//!
//! Data flows one way: `neighborhood` -> `fit` (with `robust`) -> `curvature`. Nothing here
//! knows which estimator uses it.

pub mod joint;
pub mod model;
pub mod ring;
mod samples;
mod weights;

pub use joint::FitModel;
pub use samples::{
    thin_samples, thinning_stride, CentrePairSampler, DenseSampler, EdgeSampler,
    NormalVariationSample, OneRingSampler, SampleBuffer, Sampler, SamplerKind,
};
pub use weights::{
    GeometricWeight, InverseSquaredDistance, PairGeometry, SoftenedInverseSquaredDistance, Uniform,
    VoronoiOverLengthSquared, WeightKind,
};
