//! The default fit's standard errors (issue 29) follow the similarity transforms and reach the
//! writers: the formula's own laws (`sigma / sqrt n`, coverage of generated replicates) are
//! tested beside it, in src/curvature/uncertainty.rs.

use curvest::curvature::{CurvatureEstimator, MEstimation, Surface};
use curvest::field::CurvatureField;
use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, TriMesh};
use curvest::synthetic::{icosphere, Noise};

fn estimate(mesh: &TriMesh) -> CurvatureField {
    let geom = MeshGeometry::new(mesh, NormalWeighting::Hybrid);
    MEstimation::default()
        .estimate(Surface::Mesh(&geom))
        .unwrap()
}

/// A scale of `s` multiplies every curvature's standard error by `1 / s`, `se_gauss` by
/// `1 / s^2` and leaves `se_angle` as it is: the fit's bandwidths are relative to the local
/// spacing, so the scaled mesh gives the same fits in scaled units. Tolerance: rounding of the
/// scaled coordinates carried through the fits, relative 1e-6 (the fits agree to about 1e-12;
/// the margin covers IRLS stopping one iteration apart on a tie).
#[test]
fn a_scale_of_s_multiplies_the_standard_errors_by_one_over_s() {
    let m = icosphere(3, 1.0).unwrap();
    let (noisy, _) = m.with_noise(&Noise::new(0.02, 3).unwrap()).unwrap();
    let s = 8.0;
    let scaled = TriMesh::new(
        noisy
            .mesh
            .positions
            .iter()
            .map(|p| Point3::from(p.coords * s))
            .collect(),
        noisy.mesh.triangles.clone(),
    )
    .unwrap();
    let (a, b) = (estimate(&noisy.mesh), estimate(&scaled));
    let (ua, ub) = (a.uncertainty.unwrap(), b.uncertainty.unwrap());
    let mut compared = 0;
    for (x, y) in ua.iter().zip(&ub) {
        let (Some(x), Some(y)) = (x, y) else {
            assert_eq!(x.is_some(), y.is_some());
            continue;
        };
        let close = |p: f64, q: f64| (p - q).abs() <= 1e-6 * p.abs().max(q.abs()) + 1e-300;
        assert!(close(x.se_k1, s * y.se_k1), "{} {}", x.se_k1, y.se_k1);
        assert!(close(x.se_k2, s * y.se_k2));
        assert!(close(x.se_mean, s * y.se_mean));
        assert!(close(x.se_gauss, s * s * y.se_gauss));
        assert_eq!(x.se_angle.is_some(), y.se_angle.is_some());
        if let (Some(p), Some(q)) = (x.se_angle, y.se_angle) {
            assert!(close(p, q));
        }
        if let (Some(p), Some(q)) = (x.bias_k, y.bias_k) {
            assert!(close(p, s * q));
        }
        compared += 1;
    }
    assert!(compared > 600, "{compared} vertices compared");
}

/// The CSV carries the standard errors after the diagnostics, finite and non-negative where
/// the vertex has an estimate.
#[test]
fn the_csv_writes_the_standard_errors_last() {
    let m = icosphere(2, 1.0).unwrap();
    let (noisy, _) = m.with_noise(&Noise::new(0.02, 1).unwrap()).unwrap();
    let f = estimate(&noisy.mesh);
    let mut out = Vec::new();
    curvest::io::write_csv(&mut out, &f).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let tail = &header[header.len() - 7..];
    assert_eq!(
        tail,
        [
            "se_k1",
            "se_k2",
            "se_mean",
            "se_gauss",
            "se_angle",
            "bias_mean",
            "bias_k"
        ]
    );
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        for c in &cells[cells.len() - 7..cells.len() - 3] {
            let v: f64 = c.parse().unwrap();
            assert!(v.is_finite() && v >= 0.0);
        }
    }
}
