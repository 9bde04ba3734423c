//! Coherent orientation (`curvest::geometry::orient`): shuffled windings of closed and open
//! meshes come back to the clean winding and to the clean sign of H; a Möbius strip is found
//! non-orientable and its vertices flagged; components with opposite windings are each
//! oriented on their own. The last tests run the binary (default and `--keep-orientation`).

use curvest::curvature::{CurvatureEstimator, OneRing, Surface};
use curvest::geometry::orient::{orient, Oriented};
use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, Topology, TriMesh, Vec3};
use curvest::synthetic::{icosphere, regular_grid, Cylinder, Torus};
use std::f64::consts::TAU;
use std::process::Command;

/// Reverses each face with probability `share`, by a fixed linear congruential stream (the
/// test needs any reproducible shuffle, not a good generator).
fn shuffled(m: &TriMesh, share: f64, seed: u64) -> TriMesh {
    let mut s = seed;
    let mut out = m.clone();
    for t in &mut out.triangles {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        if ((s >> 11) as f64) / ((1u64 << 53) as f64) < share {
            t.swap(1, 2);
        }
    }
    out
}

fn oriented(m: &TriMesh) -> Oriented<'_> {
    orient(m, &Topology::new(m))
}

/// Mean curvature per vertex by the one-ring fit with area-weighted normals.
fn mean_curvature(m: &TriMesh) -> Vec<Option<f64>> {
    let g = MeshGeometry::new(m, NormalWeighting::Area);
    let f = OneRing::default().estimate(Surface::Mesh(&g)).unwrap();
    f.values.iter().map(|p| p.map(|p| p.mean())).collect()
}

/// Vertices off the boundary (every vertex of a closed mesh).
fn interior(m: &TriMesh) -> Vec<bool> {
    Topology::new(m)
        .boundary_vertex
        .iter()
        .map(|b| !b)
        .collect()
}

/// Share of interior vertices where the sign of H of `a` and `b` agrees (both estimated).
fn sign_agreement(a: &TriMesh, b: &TriMesh) -> f64 {
    let (ha, hb) = (mean_curvature(a), mean_curvature(b));
    let inner = interior(a);
    let (mut n, mut agree) = (0, 0);
    for ((x, y), i) in ha.iter().zip(&hb).zip(&inner) {
        if *i {
            n += 1;
            if let (Some(x), Some(y)) = (x, y) {
                if x.signum() == y.signum() {
                    agree += 1;
                }
            }
        }
    }
    agree as f64 / n as f64
}

#[test]
fn shuffled_closed_meshes_come_back_outward() {
    let sphere = icosphere(2, 1.5).unwrap().mesh;
    let torus = regular_grid(&Torus::default(), 32, 16).unwrap().mesh;
    for (name, clean) in [("sphere", &sphere), ("torus", &torus)] {
        for (share, seed) in [(0.4, 1), (0.5, 2), (0.9, 3)] {
            let bad = shuffled(clean, share, seed);
            // The shuffle really breaks the sign (so the check below can fail).
            assert!(sign_agreement(clean, &bad) < 0.9, "{name} {share}");
            let o = oriented(&bad);
            assert_eq!(o.report.components, 1, "{name}");
            assert_eq!(o.report.closed_components, 1, "{name}");
            assert_eq!(o.report.non_orientable_components, 0, "{name}");
            let reversed = bad
                .triangles
                .iter()
                .zip(&clean.triangles)
                .filter(|(a, b)| a != b)
                .count();
            assert_eq!(o.report.faces_flipped, reversed, "{name} {share}");
            assert_eq!(o.mesh.triangles, clean.triangles, "{name} {share}");
            assert_eq!(sign_agreement(clean, &o.mesh), 1.0, "{name} {share}");
        }
        // A mesh wound inward everywhere is turned outward.
        let inward = clean.flipped();
        let o = oriented(&inward);
        assert_eq!(o.mesh.triangles, clean.triangles, "{name} inward");
    }
}

#[test]
fn shuffled_open_meshes_follow_the_majority() {
    let cylinder = regular_grid(&Cylinder::default(), 24, 10).unwrap().mesh;
    for (share, seed) in [(0.3, 4), (0.45, 5)] {
        let bad = shuffled(&cylinder, share, seed);
        assert!(sign_agreement(&cylinder, &bad) < 0.9, "{share}");
        let o = oriented(&bad);
        assert_eq!(o.report.components, 1);
        assert_eq!(o.report.closed_components, 0);
        assert_eq!(o.mesh.triangles, cylinder.triangles, "{share}");
        assert_eq!(sign_agreement(&cylinder, &o.mesh), 1.0, "{share}");
    }
    // With most faces reversed, the majority is the reversed winding.
    let bad = shuffled(&cylinder, 0.8, 6);
    assert_eq!(oriented(&bad).mesh.triangles, cylinder.flipped().triangles);
}

#[test]
fn components_with_opposite_windings_are_oriented_each_on_its_own() {
    // Two spheres, the second wound inward and moved away: both come out outward.
    let a = icosphere(1, 1.0).unwrap().mesh;
    let b = a.flipped();
    let two = |a: &TriMesh, b: &TriMesh, shift: f64| {
        let n = a.vertex_count() as u32;
        let mut positions = a.positions.clone();
        positions.extend(b.positions.iter().map(|p| p + Vec3::new(shift, 0.0, 0.0)));
        let mut triangles = a.triangles.clone();
        triangles.extend(b.triangles.iter().map(|t| t.map(|i| i + n)));
        TriMesh::new(positions, triangles).unwrap()
    };
    let both = two(&a, &b, 5.0);
    let o = oriented(&both);
    assert_eq!(o.report.components, 2);
    assert_eq!(o.report.closed_components, 2);
    assert_eq!(o.report.faces_flipped, b.face_count());
    assert_eq!(o.mesh.triangles, two(&a, &a, 5.0).triangles);

    // Two open cylinders with opposite windings: each keeps its own (its majority).
    let c = regular_grid(&Cylinder::default(), 12, 4).unwrap().mesh;
    let both = two(&c, &c.flipped(), 5.0);
    let o = oriented(&both);
    assert_eq!(o.report.components, 2);
    assert_eq!(o.report.closed_components, 0);
    assert_eq!(o.report.faces_flipped, 0);
}

/// A Möbius strip of `n` quads around a circle of radius 2, width 1 (two rows of vertices),
/// each quad split in two triangles wound coherently along the strip.
fn moebius(n: u32) -> TriMesh {
    let mut p = Vec::new();
    for i in 0..n {
        let u = TAU * i as f64 / n as f64;
        for s in [-0.5, 0.5] {
            let r = 2.0 + s * (u / 2.0).cos();
            p.push(Point3::new(r * u.cos(), r * u.sin(), s * (u / 2.0).sin()));
        }
    }
    let mut t = Vec::new();
    for i in 0..n {
        let (a, b) = (2 * i, 2 * i + 1);
        // The last quad closes the loop with the rows swapped (the half twist).
        let (c, d) = if i + 1 < n {
            (2 * i + 2, 2 * i + 3)
        } else {
            (1, 0)
        };
        t.push([a, c, d]);
        t.push([a, d, b]);
    }
    TriMesh::new(p, t).unwrap()
}

#[test]
fn a_moebius_strip_is_non_orientable_and_flagged() {
    let m = moebius(40);
    for bad in [m.clone(), shuffled(&m, 0.5, 7)] {
        let o = oriented(&bad);
        assert_eq!(o.report.components, 1);
        assert_eq!(o.report.non_orientable_components, 1);
        // One traversal leaves one edge (a rung of the strip) whose faces disagree.
        assert_eq!(o.report.seam_edges, 1);
        assert!(o.non_orientable_vertex.iter().all(|&b| b));
        assert_eq!(o.seam_vertex.iter().filter(|&&b| b).count(), 2);
        // Every other manifold edge is coherent after orientation.
        assert_eq!(Topology::new(&o.mesh).inconsistent_edges, 1);
    }
}

// ---- the binary ----

fn curvest(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_curvest"))
        .args(args)
        .output()
        .expect("run curvest")
}

fn write_off(path: &std::path::Path, m: &TriMesh) {
    let mut s = format!("OFF\n{} {} 0\n", m.vertex_count(), m.face_count());
    for p in &m.positions {
        s += &format!("{} {} {}\n", p.x, p.y, p.z);
    }
    for t in &m.triangles {
        s += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    std::fs::write(path, s).unwrap();
}

/// The `status` and `mean` columns of an output CSV.
fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Option<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let s = header.iter().position(|&h| h == "status").unwrap();
    let (mut status, mut mean) = (Vec::new(), Vec::new());
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        status.push(f[s].to_string());
        mean.push(f[2].parse::<f64>().ok());
        for x in f.iter().filter(|x| !x.is_empty()) {
            if let Ok(v) = x.parse::<f64>() {
                assert!(v.is_finite(), "{l}");
            }
        }
    }
    (status, mean)
}

#[test]
fn the_binary_orients_by_default_and_keeps_the_winding_on_request() {
    let dir = std::env::temp_dir().join(format!("curvest-orient-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("shuffled.off");
    write_off(&input, &shuffled(&icosphere(2, 1.0).unwrap().mesh, 0.5, 8));
    let out = dir.join("out.csv");
    let (i, o) = (input.to_str().unwrap(), out.to_str().unwrap());
    let run = curvest(&["estimate", i, "-o", o, "--method", "one-ring"]);
    assert_eq!(run.status.code(), Some(0));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("note: orientation: "), "{err}");
    assert!(err.contains("faces flipped over 1 component"), "{err}");
    let (status, mean) = read_csv(&out);
    assert!(status.iter().all(|s| s == "ok"), "{status:?}");
    // The unit sphere with outward normals: H = +1 at every vertex.
    assert!(mean.iter().all(|h| h.is_some_and(|h| h > 0.0)), "{mean:?}");

    let run = curvest(&[
        "estimate",
        i,
        "-o",
        o,
        "--method",
        "one-ring",
        "--keep-orientation",
    ]);
    assert_eq!(run.status.code(), Some(0));
    let (_, mean) = read_csv(&out);
    assert!(mean.iter().any(|h| h.is_some_and(|h| h < 0.0)));

    let info = curvest(&["info", i, "--quiet"]);
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(text.contains("orientation (applied by estimate"), "{text}");

    // A Möbius strip: every vertex flagged, values finite.
    write_off(&input, &moebius(40));
    let run = curvest(&["estimate", i, "-o", o]);
    assert_eq!(run.status.code(), Some(0));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("1 non-orientable component"), "{err}");
    let (status, mean) = read_csv(&out);
    assert!(status.iter().all(|s| s == "non-orientable"), "{status:?}");
    assert!(mean.iter().all(Option::is_some));
    std::fs::remove_dir_all(&dir).ok();
}
