//! # curvest
//!
//! Robust estimation of curvature (principal curvatures and directions, mean and Gaussian
//! curvature, curvature derivatives) on triangle meshes and point clouds, after E. Kalogerakis,
//! "A robust statistical approach for curvature estimation in discretized surfaces" (thesis).
//!
//! Data flows one way: geometry -> neighbourhoods -> samples -> fit -> curvature. Each stage is
//! a module:
//! * [`io`]: OBJ, PLY, OFF and XYZ readers with located errors; CSV and PLY writers;
//! * [`field`]: the output quantities: shape operator, principal curvatures, derivative tensor,
//!   the per-vertex field and its status;
//! * [`geometry`]: [`geometry::TriMesh`], [`geometry::PointCloud`], topology, normals, areas;
//! * [`neighborhood`]: support regions around each vertex or point, local geodesics, pruning;
//! * [`robust`]: the geometry-free M-estimation framework (losses, scales, IRLS);
//! * [`fit`]: the pieces a curvature fit is made of: samples and samplers, geometric weights,
//!   the linear models, the one-ring system;
//! * [`curvature`]: the estimator trait and the estimators (one-ring, M-estimation with its
//!   support selection, the comparison methods);
//! * [`cloud`]: the kd-tree of a point cloud and its oriented normals;
//! * [`pipeline`]: the whole estimate of a mesh or cloud as the command line and the Python
//!   bindings run it (orientation, normals, estimate, statuses);
//! * [`tile`]: estimation at the core of a tile given a halo, equal to the whole surface's
//!   run there (for distributed engines);
//! * [`synthetic`]: test surfaces with analytic curvature, meshes of them, noise;
//! * [`eval`]: the accuracy bench (thesis ch. 6);
//! * [`render`]: pictures of curvature (a software rasteriser, colour map and bar, PNG);
//! * [`simd`]: the vector arithmetic of the hot loops (AVX2/FMA where the CPU has it, the
//!   scalar reference everywhere), below every module that uses it.
//!
//! Conventions (DESIGN.md §1): a sphere of radius `R` with outward normals has
//! `k1 = k2 = +1/R`; `k1 >= k2`; `H = (k1 + k2) / 2`; `K = k1 k2`; `d1 x d2 = n`.

#![warn(missing_docs)]

pub mod cloud;
pub mod curvature;
pub mod error;
pub mod eval;
pub mod field;
pub mod fit;
pub mod geometry;
pub mod io;
pub mod neighborhood;
pub mod pipeline;
pub mod render;
pub mod robust;
pub mod simd;
pub mod smoothing;
pub mod synthetic;
pub mod tile;

pub use error::{Error, Result};
