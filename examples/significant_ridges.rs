//! Creases by significance: a vertex is marked where its largest principal curvature is
//! significantly non-zero, `|k1| > 3 se_k1` (the default fit's standard error,
//! `CurvatureField::uncertainty`), against a fixed threshold `|k1| > T`.
//!
//! Run: `cargo build --release --example significant_ridges && target/release/examples/significant_ridges [MESH]`.
//!
//! Without an argument: the chamfered box of `curvest::synthetic::ChamferedBox` (4,334 vertices,
//! creases of 90 and 135 degrees) at 1%, 2%, 5% and 10% noise (seed 1). The crease vertices
//! (ring 0) are the positives; vertices one ring from a crease are neither (a support that
//! reaches the crease sees its bend, so marking them is no error and missing them none either);
//! every vertex two or more rings away is a negative. `T` is the threshold of best F1 at 1%
//! noise, chosen from the data of that level, and kept for the others, as a user who tuned a
//! threshold once would. The table gives precision and recall of the rules per level, and
//! where the significance tests' false marks lie (rings 2, 3, 4, 5 and beyond); the third rule
//! adds the bias bound `bias_k` to the interval, `|k1| > 3 se_k1 + bias_k`.
//!
//! With `MESH` (OBJ, PLY, OFF): the count of vertices each rule marks on that mesh (there is no
//! ground truth), with `T` the same rule's threshold from the box at 1%.

use curvest::curvature::{CurvatureEstimator, MEstimation, Surface};
use curvest::field::CurvatureField;
use curvest::geometry::{MeshGeometry, NormalWeighting};
use curvest::synthetic::{ChamferedBox, Noise};

/// `(|k1|, se_k1, bias_k)` per vertex, `None` without an estimate or a standard error. `|k1|`
/// is the larger magnitude of the two principal curvatures, its standard error that
/// curvature's; `bias_k` the bias bound (0 where there is none).
fn magnitudes(f: &CurvatureField) -> Vec<Option<(f64, f64, f64)>> {
    let unc = f.uncertainty.as_ref();
    (0..f.len())
        .map(|i| {
            let v = f.values[i]?;
            let u = unc?[i]?;
            let b = u.bias_k.unwrap_or(0.0);
            Some(if v.k1.abs() >= v.k2.abs() {
                (v.k1.abs(), u.se_k1, b)
            } else {
                (v.k2.abs(), u.se_k2, b)
            })
        })
        .collect()
}

/// Precision and recall of `marked` against the ring indices (0 positive, 1 ignored, 2+
/// negative).
fn score(marked: &[bool], ring: &[usize]) -> (f64, f64) {
    let (mut tp, mut fp, mut pos) = (0usize, 0usize, 0usize);
    for (&m, &r) in marked.iter().zip(ring) {
        if r == 0 {
            pos += 1;
            tp += usize::from(m);
        } else if r >= 2 {
            fp += usize::from(m);
        }
    }
    let precision = if tp + fp > 0 {
        tp as f64 / (tp + fp) as f64
    } else {
        1.0
    };
    (precision, tp as f64 / pos.max(1) as f64)
}

fn f1((p, r): (f64, f64)) -> f64 {
    if p + r > 0.0 {
        2.0 * p * r / (p + r)
    } else {
        0.0
    }
}

fn estimate(mesh: &curvest::geometry::TriMesh) -> curvest::Result<CurvatureField> {
    let geom = MeshGeometry::new(mesh, NormalWeighting::Hybrid);
    MEstimation::default().estimate(Surface::Mesh(&geom))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let boxed = ChamferedBox::default().mesh()?;
    let levels = [0.01, 0.02, 0.05, 0.10];
    let mut fields = Vec::new();
    for &p in &levels {
        let (noisy, _) = boxed.with_noise(&Noise::new(p, 1)?)?;
        fields.push(magnitudes(&estimate(&noisy.synthetic.mesh)?));
    }
    // T: the best F1 at the first level, over the observed |k1| as candidate thresholds
    let first = &fields[0];
    let mut candidates: Vec<f64> = first.iter().flatten().map(|m| m.0).collect();
    candidates.sort_by(f64::total_cmp);
    candidates.dedup();
    let mark_fixed = |ms: &[Option<(f64, f64, f64)>], t: f64| -> Vec<bool> {
        ms.iter()
            .map(|m| m.is_some_and(|(k, _, _)| k > t))
            .collect()
    };
    let t = candidates
        .iter()
        .step_by((candidates.len() / 400).max(1))
        .copied()
        .max_by(|&a, &b| {
            let fa = f1(score(&mark_fixed(first, a), &boxed.ring));
            let fb = f1(score(&mark_fixed(first, b), &boxed.ring));
            fa.total_cmp(&fb)
        })
        .unwrap_or(0.0);
    let mark_significant = |ms: &[Option<(f64, f64, f64)>]| -> Vec<bool> {
        ms.iter()
            .map(|m| m.is_some_and(|(k, se, _)| k > 3.0 * se))
            .collect()
    };
    // the same test against the bias-aware interval: |k1| beyond 3 se_k1 plus the bias bound
    let mark_biased = |ms: &[Option<(f64, f64, f64)>]| -> Vec<bool> {
        ms.iter()
            .map(|m| m.is_some_and(|(k, se, b)| k > 3.0 * se + b))
            .collect()
    };
    let false_rings = |marked: &[bool]| -> String {
        let mut by = [0usize; 4];
        for (&m, &r) in marked.iter().zip(&boxed.ring) {
            if m && r >= 2 {
                by[(r - 2).min(3)] += 1;
            }
        }
        format!("{}/{}/{}/{}", by[0], by[1], by[2], by[3])
    };
    if let Some(path) = std::env::args().nth(1) {
        let loaded = curvest::io::load(&path, &Default::default())?;
        let curvest::io::Shape::Mesh(mesh) = loaded.shape else {
            return Err(format!("{path}: not a triangle mesh").into());
        };
        let ms = magnitudes(&estimate(&mesh)?);
        let count = |m: Vec<bool>| m.iter().filter(|&&x| x).count();
        println!(
            "{path}: {} vertices; |k1| > 3 se_k1 marks {}, |k1| > 3 se_k1 + bias_k {}, |k1| > {t:.4} {}",
            ms.len(),
            count(mark_significant(&ms)),
            count(mark_biased(&ms)),
            count(mark_fixed(&ms, t))
        );
        return Ok(());
    }
    println!(
        "chamfered box, {} vertices ({} on creases); fixed threshold T = {t:.4} (best F1 at 1% noise)",
        boxed.vertex_count(),
        boxed.ring.iter().filter(|&&r| r == 0).count()
    );
    println!(
        "| noise | 3 se: precision | recall | false marks at rings 2/3/4/5+ | 3 se + bias: precision | recall | false marks | T: precision | recall |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (p, ms) in levels.iter().zip(&fields) {
        let sig = mark_significant(ms);
        let bia = mark_biased(ms);
        let (sp, sr) = score(&sig, &boxed.ring);
        let (bp, br) = score(&bia, &boxed.ring);
        let (fp, fr) = score(&mark_fixed(ms, t), &boxed.ring);
        println!(
            "| {}% | {sp:.3} | {sr:.3} | {} | {bp:.3} | {br:.3} | {} | {fp:.3} | {fr:.3} |",
            p * 100.0,
            false_rings(&sig),
            false_rings(&bia)
        );
    }
    Ok(())
}
