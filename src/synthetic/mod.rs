//! Synthetic test surfaces with analytic ground truth, for tests, benches and the demo
//! (thesis ch. 6; DESIGN.md §1, §5).
//!
//! * [`surface`]: the six parametric test surfaces ([`Sphere`], [`Torus`], [`Cylinder`],
//!   [`MonkeySaddle`], [`EllipticCone`], [`Helicoid`]) behind the [`AnalyticSurface`] trait,
//!   with analytic normals, principal curvatures and directions, and curvature derivatives;
//!   [`SurfaceKind`] names them.
//! * [`mesh`]: [`SyntheticMesh`] (a mesh with per-vertex ground truth), [`regular_grid`],
//!   [`icosphere`], and the exclusion mask of the accuracy protocol.
//! * [`noise`]: the Gaussian noise model, seeded and reproducible.
//! * [`tessellation`]: [`Tessellation`] patterns and [`tessellate`] for the accuracy suites
//!   (regular, half 3-12, aspect ratio 3, polar distortion, mixed, decimated).
//! * [`crease`]: [`ChamferedBox`], a CAD-like shape of planar faces meeting at sharp creases
//!   (dihedral angles 90 and 135 degrees), with flat truth inside faces and each vertex's
//!   distance (in rings and in length) to the nearest crease ([`CreaseMesh`]).
//! * [`capped_cylinder`]: [`CappedCylinder`], a cylinder closed by flat caps (a smooth side, two
//!   planes, two circular creases).
//! * [`similarity`]: similarity transforms with the matching transform of the ground truth.
//! * `testing` (with the `proptest-support` feature): the `similarity3()` proptest strategy.
//!
//! ```
//! use curvest::synthetic::{regular_grid, Noise, SurfaceKind};
//! let torus = SurfaceKind::Torus.surface();
//! let m = regular_grid(torus.as_ref(), 48, 24).unwrap();
//! let (noisy, _sigma) = m.with_noise(&Noise::new(0.01, 1).unwrap()).unwrap();
//! let k = noisy.curvature[0].unwrap();
//! assert!((k.k1 - 1.0).abs() < 1e-12); // the tube curvature 1/a, a = 1
//! let excluded = noisy.exclusion_mask();
//! assert!(excluded.iter().all(|&e| !e)); // a torus has no boundary
//! ```

pub mod capped_cylinder;
pub mod crease;
pub mod mesh;
pub mod noise;
pub mod scan;
pub mod similarity;
pub mod surface;
pub mod tessellation;
#[cfg(any(test, feature = "proptest-support"))]
pub mod testing;

#[cfg(test)]
mod tests;

pub use capped_cylinder::{CappedCylinder, CappedCylinderMesh, CylinderPart};
pub use crease::{ChamferedBox, Crease, CreaseMesh};
pub use mesh::{icosphere, regular_grid, ring_distance, within_rings, Grid, SyntheticMesh};
pub use noise::{displace, GaussianStream, Noise, NoiseDirection};
pub use scan::{scan_cloud, ScanCloud, ScanOptions};
pub use similarity::Similarity;
pub use surface::{
    ambient_tensor, numerical_curvature_derivative, AnalyticSurface, Cylinder, Derivatives, Domain,
    EllipticCone, FundamentalForms, Helicoid, MonkeySaddle, Sphere, SurfaceKind, Torus,
};
pub use tessellation::{decimate, tessellate, Tessellation};
