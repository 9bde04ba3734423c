//! The quantities the estimators produce, as plain data: the shape operator in a tangent
//! frame and its principal decomposition, the curvature-derivative tensor, and the per-vertex
//! field with each vertex's status and diagnostic columns.
//!
//! This module sits below `io`, `synthetic`, `cloud` and the estimators: the writers, the
//! analytic surfaces' ground truth and every estimator speak these types without depending on
//! one another (DESIGN.md §3).

mod result;
mod shape_operator;

pub use result::{Column, CurvatureDerivative, CurvatureField, CurvatureUncertainty, Status};
pub use shape_operator::{rotate_tangents_onto, PrincipalCurvatures, ShapeOperator};
