//! The checks the fuzz targets run, shared with the main crate's byte-mutation property test
//! (`tests/io_mutation.rs` includes this file), so that CI and the long fuzzing runs assert
//! the same invariants.
//!
//! A reader, on any bytes, returns either an error whose message names the file, or a shape
//! that satisfies the library's invariants (indices in range, every coordinate and normal
//! finite). Estimation on a mesh that loads gives one row and one status per vertex; a value
//! is present exactly where the status says the vertex has an estimate, and every value
//! present is finite.

use curvest::curvature::{CurvatureEstimator, MEstimation, OneRing, Surface};
use curvest::field::CurvatureField;
use curvest::geometry::orient::orient;
use curvest::geometry::validate::validate_mesh;
use curvest::geometry::{MeshGeometry, NormalWeighting, Topology, TriMesh};
use curvest::io::{load_bytes, Format, LoadOptions, Loaded, Shape};
use std::path::Path;

/// Largest mesh [`check_estimate`] estimates (larger inputs only load), so that one
/// execution stays in the milliseconds.
pub const MAX_ESTIMATE_VERTICES: usize = 300;

fn file_name(format: Format) -> String {
    format!(
        "fuzz.{}",
        match format {
            Format::Obj => "obj",
            Format::Ply => "ply",
            Format::Off => "off",
            Format::Xyz => "xyz",
        }
    )
}

/// Reads `data` as `format` with and without `drop_non_finite` and asserts the reader's
/// contract; returns the shape loaded with the default options, if any.
pub fn check_read(data: &[u8], format: Format) -> Option<Loaded> {
    let name = file_name(format);
    let mut first = None;
    for drop in [false, true] {
        let options = LoadOptions::default().with_drop_non_finite(drop);
        match load_bytes(data, format, Path::new(&name), &options) {
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains(&name),
                    "the error does not name the file: {msg}"
                );
            }
            Ok(loaded) => {
                check_shape(&loaded.shape);
                if !drop {
                    first = Some(loaded);
                }
            }
        }
    }
    first
}

fn check_shape(shape: &Shape) {
    let finite = |p: &curvest::geometry::Point3| p.iter().all(|x| x.is_finite());
    match shape {
        Shape::Mesh(m) => {
            assert!(
                m.positions.iter().all(finite),
                "a non-finite position loaded"
            );
            assert!(
                TriMesh::new(m.positions.clone(), m.triangles.clone()).is_ok(),
                "an index out of range loaded"
            );
        }
        Shape::Cloud(c) => {
            assert!(
                c.positions.iter().all(finite),
                "a non-finite position loaded"
            );
            if let Some(n) = &c.normals {
                assert_eq!(n.len(), c.positions.len());
                assert!(n.iter().all(|v| v.iter().all(|x| x.is_finite())));
            }
        }
    }
}

/// Asserts the field's contract for a mesh of `n` vertices.
pub fn check_field(field: &CurvatureField, n: usize) {
    assert_eq!(field.values.len(), n, "one row per vertex");
    assert_eq!(field.status.len(), n, "one status per vertex");
    for (v, (p, s)) in field.values.iter().zip(&field.status).enumerate() {
        assert_eq!(
            p.is_some(),
            s.has_estimate(),
            "vertex {v}: value {p:?} with status {}",
            s.name()
        );
        if let Some(p) = p {
            let all = [p.k1, p.k2, p.d1.x, p.d1.y, p.d1.z, p.d2.x, p.d2.y, p.d2.z];
            assert!(all.iter().all(|x| x.is_finite()), "vertex {v}: {p:?}");
            assert!(
                p.mean().is_finite() && p.gauss().is_finite(),
                "vertex {v}: {p:?}"
            );
        }
    }
    for c in &field.diagnostics {
        assert_eq!(c.values.len(), n, "column {}", c.name);
        assert!(
            c.values.iter().flatten().all(|x| x.is_finite()),
            "column {} has a non-finite value",
            c.name
        );
    }
}

/// Estimates `mesh` (validated, oriented, hybrid normals) with the one-ring fit and the
/// default M-estimation and checks each field; an estimator's error must carry a message.
pub fn check_mesh(mesh: &TriMesh) {
    let topology = Topology::new(mesh);
    let _ = validate_mesh(mesh, &topology);
    let oriented = orient(mesh, &topology);
    let g = MeshGeometry::new(&oriented.mesh, NormalWeighting::Hybrid);
    let estimators: [Box<dyn CurvatureEstimator>; 2] = [
        Box::new(OneRing::default()),
        Box::new(MEstimation::default()),
    ];
    for e in &estimators {
        match e.estimate(Surface::Mesh(&g)) {
            Ok(field) => check_field(&field, mesh.vertex_count()),
            Err(err) => assert!(!err.to_string().is_empty()),
        }
    }
}

/// Reads `data` as OFF and, where a mesh of at most [`MAX_ESTIMATE_VERTICES`] vertices
/// loads, runs [`check_mesh`] on it.
pub fn check_estimate(data: &[u8]) {
    if let Some(Loaded {
        shape: Shape::Mesh(m),
        ..
    }) = check_read(data, Format::Off)
    {
        if m.vertex_count() <= MAX_ESTIMATE_VERTICES && m.face_count() <= 2 * MAX_ESTIMATE_VERTICES
        {
            check_mesh(&m);
        }
    }
}
