//! The suites' meshes: the plans (conditions and seeds) of a configuration, and building a
//! condition's mesh with ground truth, noise and exclusion mask from [`crate::synthetic`].

use super::config::{BenchConfig, SuiteKind};
use super::results::Condition;
use super::runner::{BenchMesh, Plan};
use crate::synthetic::{regular_grid, AnalyticSurface, Noise, SurfaceKind, SyntheticMesh};
use crate::{Error, Result};

/// Tessellation types the bench can build now, by name. `regular` is
/// [`crate::synthetic::regular_grid`]. The irregular types of thesis §6.2 (non-uniform with
/// valence switching, aspect ratio 3, polar distortion, mixed) and the decimated meshes of §6.3
/// come with the second phase of [`crate::synthetic`]; until then the tessellation suite runs
/// the regular type at every resolution and the reduced suite is skipped (with a note in the
/// results).
pub const TESSELLATIONS: [&str; 1] = ["regular"];

/// Whether the reduced suite's decimation is available (see [`TESSELLATIONS`]).
pub const DECIMATION_AVAILABLE: bool = false;

/// Grid cells `(nu, nv)` of a regular tessellation of `surface` with about `faces` triangles
/// and cells of about unit aspect ratio on the surface.
///
/// The mean lengths of the domain's two parameter lines are estimated as
/// `L_u = mean |x_u| (u1 - u0)` and `L_v = mean |x_v| (v1 - v0)` over a 16 x 16 midpoint
/// sample of the domain; cells of side `L_u / nu` and `L_v / nv` are square when
/// `nu / nv = L_u / L_v`, and the grid has `2 nu nv` triangles (fewer by `nu` per pole), so
/// `nu = sqrt(faces / 2 x L_u / L_v)`, `nv = faces / (2 nu)`, each rounded and at least 3.
pub fn grid_cells(surface: &dyn AnalyticSurface, faces: usize) -> (usize, usize) {
    let d = surface.domain();
    let (du, dv) = (d.u[1] - d.u[0], d.v[1] - d.v[0]);
    let (mut lu, mut lv) = (0.0, 0.0);
    const S: usize = 16;
    for a in 0..S {
        for b in 0..S {
            let u = d.u[0] + du * (a as f64 + 0.5) / S as f64;
            let v = d.v[0] + dv * (b as f64 + 0.5) / S as f64;
            let x = surface.derivatives(u, v);
            lu += x.xu.norm();
            lv += x.xv.norm();
        }
    }
    let n = (S * S) as f64;
    let (lu, lv) = (lu / n * du.abs(), lv / n * dv.abs());
    let ratio = if lu > 0.0 && lv > 0.0 && (lu / lv).is_finite() {
        lu / lv
    } else {
        1.0
    };
    let half = faces as f64 / 2.0;
    let nu = (half * ratio).sqrt().round().max(3.0);
    let nv = (half / nu).round().max(3.0);
    (nu as usize, nv as usize)
}

/// The plans of `config`: per suite, surface, tessellation and level, the seeds to run.
/// Seeds are `base_seed + s` for `s < seeds`; a condition whose mesh does not depend on the
/// seed (no noise on a deterministic tessellation) gets the first seed only.
///
/// Also returns notes on what is skipped (the reduced suite while decimation is not
/// available).
pub fn plans(config: &BenchConfig) -> Result<(Vec<Plan>, Vec<String>)> {
    config.validate()?;
    for t in &config.tessellations {
        if !TESSELLATIONS.contains(&t.as_str()) {
            return Err(Error::InvalidParameter {
                name: "tessellation",
                reason: format!(
                    "tessellation `{t}` is not available (available: {})",
                    TESSELLATIONS.join(", ")
                ),
            });
        }
    }
    let seeds_all: Vec<u64> = (0..config.seeds as u64)
        .map(|s| config.base_seed + s)
        .collect();
    let seeds_for = |noise: f64| {
        if noise > 0.0 {
            seeds_all.clone()
        } else {
            vec![config.base_seed]
        }
    };
    let mut out = Vec::new();
    let mut notes = Vec::new();
    for &suite in &config.suites {
        match suite {
            SuiteKind::Noise => {
                for &s in &config.surfaces {
                    for &p in &config.noise_levels {
                        out.push(Plan {
                            condition: Condition {
                                suite,
                                surface: s.name().into(),
                                tessellation: "regular".into(),
                                target_faces: config.noise_faces,
                                noise: p,
                                reduction: 0.0,
                            },
                            seeds: seeds_for(p),
                        });
                    }
                }
            }
            SuiteKind::Tessellation => {
                for t in &config.tessellations {
                    for &s in &config.surfaces {
                        for &f in &config.tessellation_faces {
                            out.push(Plan {
                                condition: Condition {
                                    suite,
                                    surface: s.name().into(),
                                    tessellation: t.clone(),
                                    target_faces: f,
                                    noise: 0.0,
                                    reduction: 0.0,
                                },
                                seeds: seeds_for(0.0),
                            });
                        }
                    }
                }
            }
            SuiteKind::Reduced => {
                if !DECIMATION_AVAILABLE {
                    notes.push(
                        "the reduced suite was skipped: decimated meshes are not yet provided \
                         by curvest::synthetic (its phase 2)"
                            .to_string(),
                    );
                    continue;
                }
                for &s in &config.surfaces {
                    for &r in &config.reductions {
                        out.push(Plan {
                            condition: Condition {
                                suite,
                                surface: s.name().into(),
                                tessellation: "decimated".into(),
                                target_faces: config.reduced_faces,
                                noise: config.reduced_noise,
                                reduction: r,
                            },
                            seeds: seeds_for(config.reduced_noise),
                        });
                    }
                }
            }
        }
    }
    Ok((out, notes))
}

/// The noise-free mesh of a condition, with its ground truth.
pub fn clean_mesh(condition: &Condition) -> Result<SyntheticMesh> {
    let kind: SurfaceKind = condition.surface.parse()?;
    let surface = kind.surface();
    match (condition.suite, condition.tessellation.as_str()) {
        (SuiteKind::Noise | SuiteKind::Tessellation, "regular") => {
            let (nu, nv) = grid_cells(surface.as_ref(), condition.target_faces);
            regular_grid(surface.as_ref(), nu, nv)
        }
        (_, t) => Err(Error::Unsupported(format!(
            "tessellation `{t}` in the {} suite is not available yet",
            condition.suite.name()
        ))),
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
    let clean = clean_mesh(condition)?;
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
