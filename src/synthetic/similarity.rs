//! Similarity transforms `x -> s R x + t` and the matching transform of the ground truth.
//!
//! Under `x' = s R x + t` with `s > 0` and `R` a proper rotation: normals and principal
//! directions rotate (`n' = R n`, `d' = R d`), curvatures scale by `1/s` (`k' = k / s`), and
//! derivatives of curvature by `1/s^2` (DESIGN.md §1). Orientation is preserved (`det R = 1`,
//! `s > 0`), so `k1 >= k2` and `d1 x d2 = n` still hold and the derivative tensor keeps its
//! entries up to the factor (it is written in the rotated principal frame).

use super::mesh::SyntheticMesh;
use super::noise::GaussianStream;
use crate::field::{CurvatureDerivative, PrincipalCurvatures};
use crate::geometry::{Point3, Vec3};
use crate::{Error, Result};
use nalgebra::{Quaternion, UnitQuaternion};

/// A similarity transform `x -> scale * rotation * x + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    /// Proper rotation `R`.
    pub rotation: UnitQuaternion<f64>,
    /// Translation `t`.
    pub translation: Vec3,
    /// Uniform scale `s > 0`.
    pub scale: f64,
}

impl Default for Similarity {
    /// The identity.
    fn default() -> Self {
        Self {
            rotation: UnitQuaternion::identity(),
            translation: Vec3::zeros(),
            scale: 1.0,
        }
    }
}

impl Similarity {
    /// A transform from its parts; errors if `scale` is not positive and finite or the
    /// translation is not finite.
    pub fn new(rotation: UnitQuaternion<f64>, translation: Vec3, scale: f64) -> Result<Self> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(Error::InvalidParameter {
                name: "scale",
                reason: format!("{scale} is not a positive finite number"),
            });
        }
        if !translation.iter().all(|x| x.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "translation",
                reason: "not finite".into(),
            });
        }
        Ok(Self {
            rotation,
            translation,
            scale,
        })
    }

    /// A random transform from `seed` (the stream of [`GaussianStream`]): a rotation uniform
    /// on SO(3) (a normalised 4D Gaussian quaternion), a translation with independent `N(0, 1)`
    /// components, and a scale `exp(U(ln 0.1, ln 10))`, log-uniform on `[0.1, 10]`.
    pub fn random(seed: u64) -> Self {
        let mut g = GaussianStream::new(seed);
        let q = loop {
            let q = Quaternion::new(g.normal(), g.normal(), g.normal(), g.normal());
            if q.norm() > 1e-6 {
                break q;
            }
        };
        let translation = Vec3::new(g.normal(), g.normal(), g.normal());
        let l = 10f64.ln();
        let scale = (-l + 2.0 * l * g.uniform()).exp();
        Self {
            rotation: UnitQuaternion::from_quaternion(q),
            translation,
            scale,
        }
    }

    /// `s R p + t`.
    pub fn apply_point(&self, p: &Point3) -> Point3 {
        Point3::from(self.rotation * p.coords * self.scale + self.translation)
    }

    /// `R v` (for normals and directions).
    pub fn apply_direction(&self, v: &Vec3) -> Vec3 {
        self.rotation * v
    }

    /// `k / s`, `R d1`, `R d2`.
    pub fn apply_curvature(&self, p: &PrincipalCurvatures) -> PrincipalCurvatures {
        PrincipalCurvatures {
            k1: p.k1 / self.scale,
            k2: p.k2 / self.scale,
            d1: self.rotation * p.d1,
            d2: self.rotation * p.d2,
        }
    }

    /// `C / s^2` (the tensor is written in the transformed principal frame).
    pub fn apply_derivative(&self, d: &CurvatureDerivative) -> CurvatureDerivative {
        let f = 1.0 / (self.scale * self.scale);
        CurvatureDerivative {
            c: d.c.map(|x| x * f),
        }
    }

    /// The transformed mesh with its ground truth transformed to match (parameters kept).
    pub fn apply_mesh(&self, m: &SyntheticMesh) -> SyntheticMesh {
        let mut out = m.clone();
        for p in &mut out.mesh.positions {
            *p = self.apply_point(p);
        }
        for n in &mut out.normals {
            *n = self.apply_direction(n);
        }
        for k in out.curvature.iter_mut().flatten() {
            *k = self.apply_curvature(k);
        }
        for d in out.derivatives.iter_mut().flatten() {
            *d = self.apply_derivative(d);
        }
        out
    }
}
