//! The suites' meshes: the plans (conditions and seeds) of a configuration, and building a
//! condition's mesh with ground truth, noise and exclusion mask from [`crate::synthetic`].

use super::config::{BenchConfig, SuiteKind};
use super::results::Condition;
use crate::field::PrincipalCurvatures;
use crate::geometry::TriMesh;
use crate::synthetic::{tessellate, Noise, SurfaceKind, SyntheticMesh, Tessellation};
use crate::{Error, Result};

/// A mesh to evaluate on: the (possibly noisy) mesh, the analytic values at its vertices and
/// the exclusion mask (`true`: left out of the errors).
#[derive(Clone, Debug)]
pub struct BenchMesh {
    /// The mesh the methods run on.
    pub mesh: TriMesh,
    /// Analytic principal curvatures per vertex (`None` where undefined).
    pub truth: Vec<Option<PrincipalCurvatures>>,
    /// `true` for vertices excluded from the errors.
    pub exclude: Vec<bool>,
}

/// One mesh-building plan: a condition and the seeds it runs with.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The condition.
    pub condition: Condition,
    /// The seeds (one if the mesh does not depend on the seed).
    pub seeds: Vec<u64>,
}

/// Whether the mesh of `condition` depends on the seed beyond its noise: the jittered
/// [`Tessellation::Mixed`] does.
pub fn tessellation_is_seeded(condition: &Condition) -> bool {
    condition.suite == SuiteKind::Tessellation
        && condition.tessellation.parse::<Tessellation>().ok() == Some(Tessellation::Mixed)
}

/// The plans of `config`: per suite, surface, tessellation and level, the seeds to run.
/// Seeds are `base_seed + s` for `s < seeds` for the noisy conditions; a noise-free condition
/// runs once, with `base_seed`. That includes the jittered [`Tessellation::Mixed`]: the thesis
/// measured one mesh per tessellation type and resolution (§6.2), and the full run's budget
/// has no room for ten (they would double the tessellation suite's cost).
///
/// Also returns notes on the run (none at present; kept for suites that cannot be built).
pub fn plans(config: &BenchConfig) -> Result<(Vec<Plan>, Vec<String>)> {
    config.validate()?;
    let seeds_all: Vec<u64> = (0..config.seeds as u64)
        .map(|s| config.base_seed + s)
        .collect();
    let seeds_for = |c: &Condition| {
        if c.noise > 0.0 {
            seeds_all.clone()
        } else {
            vec![config.base_seed]
        }
    };
    let mut out = Vec::new();
    let notes = Vec::new();
    let mut push = |condition: Condition| {
        let seeds = seeds_for(&condition);
        out.push(Plan { condition, seeds });
    };
    for &suite in &config.suites {
        match suite {
            SuiteKind::Noise => {
                for &s in &config.surfaces {
                    for &p in &config.noise_levels {
                        push(Condition {
                            suite,
                            surface: s.name().into(),
                            tessellation: Tessellation::Regular.name(),
                            target_faces: config.noise_faces,
                            noise: p,
                            reduction: 0.0,
                        });
                    }
                }
            }
            SuiteKind::Tessellation => {
                for t in &config.tessellations {
                    for &s in &config.surfaces {
                        for &f in &config.tessellation_faces {
                            push(Condition {
                                suite,
                                surface: s.name().into(),
                                tessellation: t.name(),
                                target_faces: f,
                                noise: 0.0,
                                reduction: 0.0,
                            });
                        }
                    }
                }
            }
            SuiteKind::Density => {
                for t in &config.density_tessellations {
                    for &s in &config.surfaces {
                        for &p in &config.density_levels {
                            push(Condition {
                                suite,
                                surface: s.name().into(),
                                tessellation: t.name(),
                                target_faces: config.density_faces,
                                noise: p,
                                reduction: 0.0,
                            });
                        }
                    }
                }
            }
            SuiteKind::Reduced => {
                for &s in &config.surfaces {
                    for &r in &config.reductions {
                        push(Condition {
                            suite,
                            surface: s.name().into(),
                            tessellation: DECIMATED.into(),
                            target_faces: config.reduced_faces,
                            noise: config.reduced_noise,
                            reduction: r,
                        });
                    }
                }
            }
        }
    }
    Ok((out, notes))
}

/// The tessellation label of the reduced suite's conditions (all reductions of a surface
/// share it, so that they form one figure and one table).
pub const DECIMATED: &str = "decimated";

/// The noise-free mesh of a condition, with its ground truth, from
/// [`crate::synthetic::tessellate`]:
/// * noise suite: [`Tessellation::Regular`] with about `target_faces` faces;
/// * tessellation and density suites: the condition's tessellation (by [`Tessellation::name`])
///   with about `target_faces` faces, `seed` driving the jitter of [`Tessellation::Mixed`];
/// * reduced suite: a regular mesh of about `target_faces` faces decimated by `reduction`
///   ([`Tessellation::Reduced`]), so about `target_faces (1 - reduction)` faces remain: every
///   reduction of a surface starts from the same dense mesh, as in thesis §6.3.
pub fn clean_mesh(condition: &Condition, seed: u64) -> Result<SyntheticMesh> {
    let kind: SurfaceKind = condition.surface.parse()?;
    let surface = kind.surface();
    let s = surface.as_ref();
    match condition.suite {
        SuiteKind::Noise => tessellate(s, Tessellation::Regular, condition.target_faces, seed),
        SuiteKind::Tessellation | SuiteKind::Density => {
            let t: Tessellation = condition.tessellation.parse()?;
            tessellate(s, t, condition.target_faces, seed)
        }
        SuiteKind::Reduced => {
            let r = condition.reduction;
            let faces = (condition.target_faces as f64 * (1.0 - r)).round() as usize;
            if faces < 8 {
                return Err(Error::InvalidParameter {
                    name: "reduction",
                    reason: format!(
                        "{} faces reduced by {r} leave fewer than 8",
                        condition.target_faces
                    ),
                });
            }
            tessellate(s, Tessellation::Reduced(r), faces, seed)
        }
    }
}

impl BenchMesh {
    /// A bench mesh from a synthetic mesh: its mesh, its analytic curvature, and the exclusion
    /// mask of `rings` rings around boundary vertices and vertices without ground truth
    /// ([`SyntheticMesh::exclusion_mask_rings`]).
    pub fn from_synthetic(m: SyntheticMesh, rings: usize) -> Self {
        let exclude = m.exclusion_mask_rings(rings);
        Self {
            mesh: m.mesh,
            truth: m.curvature,
            exclude,
        }
    }
}

/// The mesh of `condition` for `seed`, as the runner builds it: the clean mesh of
/// [`clean_mesh`], with the condition's noise (seeded with `seed`, [`SyntheticMesh::with_noise`])
/// and the exclusion mask of `config.exclusion_rings` rings. The mask is computed on the
/// connectivity, which noise does not change.
pub fn bench_mesh(config: &BenchConfig, condition: &Condition, seed: u64) -> Result<BenchMesh> {
    let clean = clean_mesh(condition, seed)?;
    noisy_bench_mesh(&clean, condition.noise, seed, config.exclusion_rings)
}

/// Applies noise `level` with `seed` to `clean` (none if the level is 0) and makes it a
/// [`BenchMesh`].
pub(crate) fn noisy_bench_mesh(
    clean: &SyntheticMesh,
    level: f64,
    seed: u64,
    rings: usize,
) -> Result<BenchMesh> {
    let m = if level > 0.0 {
        clean.with_noise(&Noise::new(level, seed)?)?.0
    } else {
        clean.clone()
    };
    Ok(BenchMesh::from_synthetic(m, rings))
}
