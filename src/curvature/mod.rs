//! Curvature: the shape operator, the estimator interface, and the estimators.

mod estimator;
mod shape_operator;

pub use estimator::{
    CloudGeometry, Column, CurvatureDerivative, CurvatureEstimator, CurvatureField, Status, Surface,
};
pub use shape_operator::{rotate_tangents_onto, PrincipalCurvatures, ShapeOperator};
