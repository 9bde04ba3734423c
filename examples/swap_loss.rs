//! Swapping the robust loss of the M-estimation is one line.
//!
//! Run: `cargo run --release --example swap_loss`. Estimates curvature on a noisy torus with the
//! thesis's Geman-McClure loss and with Huber's, and prints the RMS error of H and the mean
//! number of IRLS iterations of each.

use curvest::curvature::{CurvatureEstimator, MEstimation, Surface};
use curvest::field::CurvatureField;
use curvest::geometry::{MeshGeometry, NormalWeighting};
use curvest::robust::Huber;
use curvest::synthetic::{regular_grid, Noise, Torus};

fn summary(name: &str, truth: &curvest::synthetic::SyntheticMesh, f: &CurvatureField) {
    let (mut s, mut n) = (0.0, 0usize);
    for (t, e) in truth.curvature.iter().zip(&f.values) {
        if let (Some(t), Some(e)) = (t, e) {
            s += (e.mean() - t.mean()).powi(2);
            n += 1;
        }
    }
    let iters = f
        .diagnostics
        .iter()
        .find(|c| c.name == "iterations")
        .unwrap();
    let it: Vec<f64> = iters.values.iter().flatten().copied().collect();
    println!(
        "{name:<14} RMS H = {:.5}, mean IRLS iterations = {:.1}",
        (s / n as f64).sqrt(),
        it.iter().sum::<f64>() / it.len().max(1) as f64
    );
}

fn main() -> curvest::Result<()> {
    let clean = regular_grid(&Torus::default(), 80, 40)?;
    let (noisy, _) = clean.with_noise(&Noise::new(0.05, 7)?)?;
    let geom = MeshGeometry::new(&noisy.mesh, NormalWeighting::Area);

    let gm = MEstimation::default();
    // The one-line swap:
    let huber = MEstimation::default().with_loss(Huber::DEFAULT);

    summary("geman-mcclure", &noisy, &gm.estimate(Surface::Mesh(&geom))?);
    summary("huber", &noisy, &huber.estimate(Surface::Mesh(&geom))?);
    Ok(())
}
