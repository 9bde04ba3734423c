//! The noise model of the accuracy protocol (thesis ch. 6, DESIGN.md §1): Gaussian vertex
//! displacement with standard deviation `p x median edge length`, seeded and reproducible.
//!
//! # Distribution
//! At each vertex with unit normal `n` and tangent frame `(t1, t2)` (from
//! [`Frame::from_normal`]), the displacement is `sigma (g_n n + g_1 t1 + g_2 t2)` with
//! independent standard normal `g`'s: **sigma is per axis** (per component of the local
//! frame). [`NoiseDirection::Full`] keeps all three terms (an isotropic 3D Gaussian, expected
//! squared length `3 sigma^2`), [`NoiseDirection::Normal`] only `g_n` (the thesis's Fig. 5.5
//! and §6.3 use normal noise), [`NoiseDirection::Tangent`] only `g_1, g_2`.
//!
//! # Reproducibility
//! The stream is `rand::rngs::ChaCha8Rng::seed_from_u64(seed)` (ChaCha with 8 rounds, a fixed
//! algorithm whose output is specified, unlike `StdRng`), read as raw `u64`s and turned into
//! normals by our own Box-Muller transform (`u = (x >> 11) 2^-53`, `r = sqrt(-2 ln(1 - u1))`,
//! `g = r cos(2 pi u2), r sin(2 pi u2)`), so the displacements depend only on the seed and
//! the vertex order, not on the versions of `rand` or `rand_distr`. Three normals are drawn
//! per vertex in vertex order whatever the direction, so the normal component of `Full` and
//! `Normal` noise with the same seed are equal.

use super::mesh::SyntheticMesh;
use crate::geometry::{normals, Frame, NormalWeighting, Point3, Vec3};
use crate::{Error, Result};
use rand::rngs::ChaCha8Rng;
use rand::{Rng, SeedableRng};

/// Which components of the displacement are applied (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum NoiseDirection {
    /// Along the normal and in the tangent plane (the thesis's §6.1 noise).
    #[default]
    Full,
    /// Along the normal only.
    Normal,
    /// In the tangent plane only.
    Tangent,
}

impl NoiseDirection {
    /// Name for the CLI and reports: `full`, `normal`, `tangent`.
    pub fn name(self) -> &'static str {
        match self {
            NoiseDirection::Full => "full",
            NoiseDirection::Normal => "normal",
            NoiseDirection::Tangent => "tangent",
        }
    }
}

/// A noise specification: level `p` (a fraction: `0.02` is 2%), direction and seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// `p`: the standard deviation per axis is `p x median edge length`.
    pub level: f64,
    /// Which components are applied.
    pub direction: NoiseDirection,
    /// Seed of the ChaCha8 stream.
    pub seed: u64,
}

impl Default for Noise {
    /// No noise (`level = 0`), full direction, seed 0.
    fn default() -> Self {
        Self {
            level: 0.0,
            direction: NoiseDirection::Full,
            seed: 0,
        }
    }
}

impl Noise {
    /// Noise of level `p` along the normal and in the tangent plane. Errors if `p` is
    /// negative or not finite.
    pub fn new(level: f64, seed: u64) -> Result<Self> {
        Self::default().with_seed(seed).with_level(level)
    }

    /// Sets the level; errors if negative or not finite.
    pub fn with_level(mut self, level: f64) -> Result<Self> {
        if !(level.is_finite() && level >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "noise",
                reason: format!("level {level} is not a finite number >= 0"),
            });
        }
        self.level = level;
        Ok(self)
    }

    /// Sets the direction.
    pub fn with_direction(mut self, direction: NoiseDirection) -> Self {
        self.direction = direction;
        self
    }

    /// Sets the seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
}

/// A standard-normal stream from ChaCha8 (see the module docs); stable across crate versions.
#[derive(Debug)]
pub struct GaussianStream {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl GaussianStream {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }

    /// A uniform number in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal number (Box-Muller; finite: `1 - u1` is in `(0, 1]`).
    pub fn normal(&mut self) -> f64 {
        if let Some(x) = self.spare.take() {
            return x;
        }
        let u1 = self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * (1.0 - u1).ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// Displaces `positions` in place by the Gaussian noise of the module docs with per-axis
/// standard deviation `sigma`, using the unit `normals` (one per position). Where a normal is
/// zero or not finite, the `z` axis stands in (the distribution of `Full` noise does not
/// depend on the frame; for the others pass usable normals). Errors if the lengths differ or
/// `sigma` is negative or not finite.
pub fn displace(
    positions: &mut [Point3],
    normals: &[Vec3],
    sigma: f64,
    direction: NoiseDirection,
    seed: u64,
) -> Result<()> {
    if positions.len() != normals.len() {
        return Err(Error::InvalidParameter {
            name: "normals",
            reason: format!(
                "{} normals for {} positions",
                normals.len(),
                positions.len()
            ),
        });
    }
    if !(sigma.is_finite() && sigma >= 0.0) {
        return Err(Error::InvalidParameter {
            name: "sigma",
            reason: format!("{sigma} is not a finite number >= 0"),
        });
    }
    let mut g = GaussianStream::new(seed);
    for (p, n) in positions.iter_mut().zip(normals) {
        let (gn, g1, g2) = (g.normal(), g.normal(), g.normal());
        let n = if n.iter().all(|x| x.is_finite()) && n.norm() > 0.5 {
            *n
        } else {
            Vec3::z()
        };
        let f = Frame::from_normal(n);
        let d = match direction {
            NoiseDirection::Full => f.n * gn + f.u * g1 + f.v * g2,
            NoiseDirection::Normal => f.n * gn,
            NoiseDirection::Tangent => f.u * g1 + f.v * g2,
        };
        *p += d * sigma;
    }
    Ok(())
}

impl SyntheticMesh {
    /// A copy with noise applied: per-axis `sigma = noise.level x median edge length` of this
    /// mesh, along the analytic normals (the area-weighted mesh normal where the analytic one
    /// is undefined, as at the cone's apex). The ground truth is kept (it belongs to the
    /// vertex's parameters). Returns the mesh and the `sigma` used.
    ///
    /// ```
    /// use curvest::synthetic::{icosphere, Noise};
    /// let m = icosphere(2, 1.0).unwrap();
    /// let (noisy, sigma) = m.with_noise(&Noise::new(0.01, 7).unwrap()).unwrap();
    /// assert!(sigma > 0.0 && noisy.mesh.positions != m.mesh.positions);
    /// ```
    pub fn with_noise(&self, noise: &Noise) -> Result<(SyntheticMesh, f64)> {
        let noise = Noise::default()
            .with_direction(noise.direction)
            .with_seed(noise.seed)
            .with_level(noise.level)?;
        let sigma = noise.level * self.mesh.median_edge_length();
        let mut out = self.clone();
        let computed = normals::vertex_normals(&self.mesh, NormalWeighting::Area);
        let dirs: Vec<Vec3> = self
            .normals
            .iter()
            .zip(&computed)
            .map(|(a, c)| if *a == Vec3::zeros() { *c } else { *a })
            .collect();
        displace(
            &mut out.mesh.positions,
            &dirs,
            sigma,
            noise.direction,
            noise.seed,
        )?;
        Ok((out, sigma))
    }
}
