//! Swap the loss of feature-preserving smoothing in one line and see the effect on a noisy
//! chamfered box (5% noise): the redescending Geman-McClure (the default) keeps the creases,
//! least squares (the range kernel constant: a spatially weighted mean of the face normals) and
//! Huber (bounded influence, but never zero) round them.
//!
//! `cargo run --release --example swap_smoother_loss` (a few seconds).

use curvest::geometry::normals::face_normals;
use curvest::geometry::TriMesh;
use curvest::robust::{Huber, LeastSquares, Loss, ScaleEstimator, Tukey};
use curvest::smoothing::FeatureSmoothing;
use curvest::synthetic::{ChamferedBox, CreaseMesh, Noise};

/// Mean face-normal error (degrees) against the clean box, over all faces and over the faces
/// with a corner on a crease.
fn errors(clean: &CreaseMesh, mesh: &TriMesh) -> (f64, f64) {
    let (n0, n1) = (face_normals(&clean.synthetic.mesh), face_normals(mesh));
    let (mut all, mut crease, mut nc) = (0.0, 0.0, 0);
    for f in 0..n0.len() {
        let e = n0[f].dot(&n1[f]).clamp(-1.0, 1.0).acos().to_degrees();
        all += e;
        if mesh.triangles[f]
            .iter()
            .any(|&v| clean.ring[v as usize] == 0)
        {
            crease += e;
            nc += 1;
        }
    }
    (all / n0.len() as f64, crease / nc as f64)
}

fn report<L: Loss + Clone, S: ScaleEstimator>(
    name: &str,
    smoother: FeatureSmoothing<L, S>,
    clean: &CreaseMesh,
    noisy: &TriMesh,
) -> curvest::Result<()> {
    let out = smoother.smooth(noisy)?;
    let (all, crease) = errors(clean, &out.mesh);
    println!("{name:<14} all faces {all:6.3} deg   crease faces {crease:6.3} deg");
    Ok(())
}

fn main() -> curvest::Result<()> {
    let clean = ChamferedBox::new(16, 14, 12, 5, 1.0)?.mesh()?;
    let (noisy, _) = clean.with_noise(&Noise::new(0.05, 1)?)?;
    let noisy = &noisy.synthetic.mesh;
    let (all, crease) = errors(&clean, noisy);
    println!(
        "{:<14} all faces {all:6.3} deg   crease faces {crease:6.3} deg",
        "noisy input"
    );
    let smoother = FeatureSmoothing::default();
    report("geman-mcclure", smoother.clone(), &clean, noisy)?;
    // The swap: one line each.
    report(
        "tukey",
        smoother.clone().with_loss(Tukey::DEFAULT),
        &clean,
        noisy,
    )?;
    report(
        "huber",
        smoother.clone().with_loss(Huber::DEFAULT),
        &clean,
        noisy,
    )?;
    report(
        "least-squares",
        smoother.with_loss(LeastSquares),
        &clean,
        noisy,
    )?;
    Ok(())
}
