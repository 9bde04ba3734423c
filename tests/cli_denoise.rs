//! `curvest normals`, `curvest smooth` and `estimate --normals robust` on a small noisy
//! chamfered box: exit codes, outputs, and usage errors.

use curvest::geometry::Vec3;
use curvest::io::{load, write_ply_path, LoadOptions, PlyEncoding, PlyGeometry, Shape};
use curvest::synthetic::{ChamferedBox, Noise};
use std::path::PathBuf;
mod cli_support;

use cli_support::{curvest, temp_dir};

fn dir() -> PathBuf {
    temp_dir("cli-denoise")
}

fn path(name: &str) -> String {
    dir().join(name).to_string_lossy().into_owned()
}

/// A noisy chamfered box written as PLY; returns its path and the clean mesh.
fn noisy_box() -> (String, curvest::synthetic::CreaseMesh) {
    let clean = ChamferedBox::new(8, 7, 6, 3, 1.0).unwrap().mesh().unwrap();
    let (noisy, _) = clean.with_noise(&Noise::new(0.05, 1).unwrap()).unwrap();
    let p = path("box.ply");
    write_ply_path(
        &p,
        &PlyGeometry::mesh(&noisy.synthetic.mesh),
        None,
        PlyEncoding::BinaryLittleEndian,
    )
    .unwrap();
    (p, clean)
}

#[test]
fn normals_writes_unit_normals_and_diagnostics() {
    let (input, clean) = noisy_box();
    let out = path("normals.csv");
    let o = curvest(&["normals", &input, "-o", &out, "-q"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("nx,ny,nz,sigma,inlier_share,faces,iterations,jet_k")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), clean.vertex_count());
    for (v, r) in rows.iter().enumerate() {
        let n = Vec3::new(r[0], r[1], r[2]);
        assert!((n.norm() - 1.0).abs() < 1e-12, "row {v}");
        assert!((0.0..=1.0).contains(&r[4]) && r[5] >= 3.0, "row {v}");
        if clean.ring[v] > 0 {
            // 5% noise tilts a face by about 0.1 rad; the fit averages a dozen or more faces,
            // so an error above 0.3 rad (3 face tilts) would be a wrong side of a crease.
            assert!(n.angle(&clean.synthetic.normals[v]) < 0.3, "row {v}");
        }
    }
    let ply = path("normals.ply");
    let o = curvest(&["normals", &input, "-o", &ply, "-q", "--loss", "huber"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let back = load(&ply, &LoadOptions::default()).unwrap();
    assert_eq!(
        back.mesh_normals.map(|n| n.len()),
        Some(clean.vertex_count())
    );
}

#[test]
fn smooth_keeps_the_connectivity_and_estimate_takes_robust_normals() {
    let (input, clean) = noisy_box();
    let out = path("smoothed.ply");
    let o = curvest(&["smooth", &input, "-o", &out, "--iterations", "2"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("range scale"));
    let Shape::Mesh(m) = load(&out, &LoadOptions::default()).unwrap().shape else {
        panic!("not a mesh")
    };
    assert_eq!(m.triangles, clean.synthetic.mesh.triangles);
    let csv = path("k.csv");
    let o = curvest(&["estimate", &out, "-o", &csv, "--normals", "robust", "-q"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn bad_usage_exits_2() {
    let (input, _) = noisy_box();
    for args in [
        vec!["smooth", input.as_str(), "-o", "out.csv"],
        vec!["normals", input.as_str(), "-o", "out.txt"],
        vec![
            "smooth",
            input.as_str(),
            "-o",
            "out.ply",
            "--iterations",
            "0",
        ],
        vec!["normals", input.as_str(), "-o", "out.csv", "--rings", "9"],
    ] {
        let o = curvest(&args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let cloud = path("pts.xyz");
    std::fs::write(&cloud, "0 0 0\n1 0 0\n0 1 0\n").unwrap();
    let o = curvest(&["smooth", &cloud, "-o", &path("c.ply")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("point cloud"));
}
