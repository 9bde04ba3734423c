//! Generator of the large input for the `curvest info` measurement (DESIGN done-means: a
//! 1M-face binary PLY in under 2 s and 300 MB). Ignored by default; run with
//! `CURVEST_BIG_PLY=/tmp/big.ply cargo test --test io_big -- --ignored`.

use curvest::geometry::{Point3, TriMesh};
use curvest::io::{write_ply_path, PlyEncoding, PlyGeometry};

/// A wavy `n x n` vertex grid with `2 (n - 1)^2` triangles.
fn grid(n: u32) -> TriMesh {
    let mut positions = Vec::with_capacity((n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64);
            positions.push(Point3::new(x, y, 0.05 * (6.0 * x).sin() * (5.0 * y).cos()));
        }
    }
    let mut triangles = Vec::with_capacity((2 * (n - 1) * (n - 1)) as usize);
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i;
            triangles.push([a, a + 1, a + n + 1]);
            triangles.push([a, a + n + 1, a + n]);
        }
    }
    TriMesh::new(positions, triangles).unwrap()
}

#[test]
#[ignore]
fn write_big_ply() {
    let path = std::env::var("CURVEST_BIG_PLY").unwrap_or_else(|_| "/tmp/curvest-big.ply".into());
    let m = grid(709);
    assert!(m.face_count() >= 1_000_000);
    write_ply_path(
        &path,
        &PlyGeometry::mesh(&m),
        None,
        PlyEncoding::BinaryLittleEndian,
    )
    .unwrap();
    eprintln!(
        "wrote {path}: {} vertices, {} faces",
        m.vertex_count(),
        m.face_count()
    );
}
