//! Self-consistency under a small perturbation (issue 30, item 5; `curvest bench stability`;
//! docs/robustness.md, "Continuity"). It says nothing about bias, only whether the output
//! moves a little when the input does.
//!
//! Protocol: the mesh is estimated as given and after Gaussian noise of standard deviation
//! `p L` per axis ([`crate::synthetic::displace`], along the area-weighted normals and in the
//! tangent plane; `L` the clean median edge), seeds `1..=n`, each through the same
//! [`MeshPipeline`] and estimator. Over the vertices with an estimate in both runs and without
//! the status [`Status::Thin`] in either, the change `dH L = (H_noisy - H_clean) L` (unitless)
//! is summarised by its RMS `sqrt(mean dH^2) L`, its 99th percentile and maximum of `|dH| L`;
//! the vertices with the status `thin` in either run and those without an estimate in either
//! are counted apart (a count per seed, summed over the seeds).

use crate::curvature::CurvatureEstimator;
use crate::field::{CurvatureField, Status};
use crate::geometry::{normals::vertex_normals, NormalWeighting, TriMesh};
use crate::pipeline::MeshPipeline;
use crate::synthetic::{displace, NoiseDirection};
use crate::Result;

/// One vertex of one noisy run: its `H L` clean and noisy and the estimator's diagnostics
/// `samples` and `support_radius / L` in both runs (`None` where the estimator has none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexChange {
    /// The noise seed.
    pub seed: u64,
    /// The vertex.
    pub vertex: usize,
    /// `H L` of the clean run.
    pub clean: f64,
    /// `H L` of the noisy run.
    pub noisy: f64,
    /// The `samples` diagnostic, clean and noisy.
    pub samples: [Option<f64>; 2],
    /// The `support_radius` diagnostic over `L`, clean and noisy.
    pub radius: [Option<f64>; 2],
}

/// The summary of [`stability`] for one mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Stability {
    /// Vertices of the mesh.
    pub vertices: usize,
    /// `sqrt(mean (dH L)^2)` over the compared vertices of every seed.
    pub rms: f64,
    /// The 99th percentile of `|dH| L`.
    pub p99: f64,
    /// The largest `|dH| L`.
    pub max: f64,
    /// `sqrt(mean (dH L)^2)` over every vertex with an estimate in both runs, those with the
    /// status `thin` included.
    pub rms_all: f64,
    /// Vertex-runs with the status `thin` in the clean or the noisy run (summed over seeds).
    pub thin: usize,
    /// Vertex-runs without an estimate in the clean or the noisy run (summed over seeds).
    pub missing: usize,
    /// The `top` compared vertex-runs of largest `|dH|`, largest first.
    pub worst: Vec<VertexChange>,
}

fn column(f: &CurvatureField, name: &str, v: usize) -> Option<f64> {
    f.diagnostics
        .iter()
        .find(|c| c.name == name)
        .and_then(|c| c.values[v])
}

/// Runs the protocol of the module docs on `mesh` with noise level `level` (a fraction of
/// `L`) and seeds `1..=seeds`, keeping the `top` vertices that move most.
pub fn stability(
    mesh: &TriMesh,
    estimator: &dyn CurvatureEstimator,
    pipeline: &MeshPipeline,
    level: f64,
    seeds: u64,
    top: usize,
) -> Result<Stability> {
    let l = mesh.median_edge_length();
    let clean = pipeline.run(estimator, mesh, None)?.field;
    let normals = vertex_normals(mesh, NormalWeighting::Area);
    let n = mesh.positions.len();
    let (mut d, mut thin, mut missing, mut worst) = (Vec::new(), 0, 0, Vec::new());
    let mut all = (0.0, 0usize);
    for seed in 1..=seeds {
        let mut p = mesh.positions.clone();
        displace(&mut p, &normals, level * l, NoiseDirection::Full, seed)?;
        let noisy = pipeline
            .run(estimator, &TriMesh::new(p, mesh.triangles.clone())?, None)?
            .field;
        for v in 0..n {
            if let (Some(a), Some(b)) = (clean.values[v], noisy.values[v]) {
                all.0 += ((b.mean() - a.mean()) * l).powi(2);
                all.1 += 1;
            }
            if clean.status[v] == Status::Thin || noisy.status[v] == Status::Thin {
                thin += 1;
                continue;
            }
            let (Some(a), Some(b)) = (clean.values[v], noisy.values[v]) else {
                missing += 1;
                continue;
            };
            let (a, b) = (a.mean() * l, b.mean() * l);
            d.push((b - a).abs());
            worst.push(VertexChange {
                seed,
                vertex: v,
                clean: a,
                noisy: b,
                samples: [column(&clean, "samples", v), column(&noisy, "samples", v)],
                radius: [
                    column(&clean, "support_radius", v).map(|r| r / l),
                    column(&noisy, "support_radius", v).map(|r| r / l),
                ],
            });
        }
    }
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt();
    d.sort_by(f64::total_cmp);
    let q = |f: f64| {
        d.get(((d.len().max(1) - 1) as f64 * f).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    worst.sort_by(|a, b| {
        (b.noisy - b.clean)
            .abs()
            .total_cmp(&(a.noisy - a.clean).abs())
    });
    worst.truncate(top);
    Ok(Stability {
        vertices: n,
        rms,
        p99: q(0.99),
        max: q(1.0),
        rms_all: (all.0 / all.1.max(1) as f64).sqrt(),
        thin,
        missing,
        worst,
    })
}
