//! The exclusion of the 2-rings of boundary vertices and of the cone's apex, counted by hand on
//! small regular grids, through the bench's own path (`BenchMesh`, `evaluate_mesh`,
//! `bench_mesh`).

use curvest::eval::{bench_mesh, evaluate_mesh, BenchConfig, BenchMesh, Condition, SuiteKind};
use curvest::geometry::NormalWeighting;
use curvest::synthetic::{regular_grid, SurfaceKind};

fn evaluated(kind: SurfaceKind, nu: usize, nv: usize) -> (usize, usize) {
    let s = kind.surface();
    let bm = BenchMesh::from_synthetic(regular_grid(s.as_ref(), nu, nv).unwrap(), 2);
    let out = evaluate_mesh(&bm, &[], NormalWeighting::Area, true).unwrap();
    let m = out[0].as_ref().unwrap().metrics;
    (m.evaluated, m.vertices)
}

/// On a regular grid every edge joins nodes whose indices differ by at most one in each
/// direction, and the grid's straight edges reach every neighbour row, so the graph distance of
/// node `(i, j)` to a boundary row `j = 0` is exactly `j`. A vertex is evaluated when its
/// distance to every boundary row or column (and to the apex) is at least 3.
#[test]
fn saddle_patch_keeps_the_inner_3x3() {
    // 8 x 8 cells, 9 x 9 nodes, boundary on all four sides: i, j in 3..=5 remain, 3 x 3 = 9
    assert_eq!(evaluated(SurfaceKind::MonkeySaddle, 8, 8), (9, 81));
    // 10 x 7 cells: i in 3..=7 (5), j in 3..=4 (2)
    assert_eq!(evaluated(SurfaceKind::MonkeySaddle, 10, 7), (10, 11 * 8));
}

#[test]
fn cylinder_keeps_the_middle_row() {
    // closed in u (12 columns), open in v: rows 0..=6, boundary rows 0 and 6; only row 3 is at
    // distance 3 from both: 12 vertices
    assert_eq!(evaluated(SurfaceKind::Cylinder, 12, 6), (12, 12 * 7));
}

#[test]
fn cone_excludes_base_and_apex_rings() {
    // closed in u (16 columns), rows 0..=8 with row 8 the apex (one vertex, no truth): rows 0,
    // 1, 2 (base) and 6, 7, 8 (apex) excluded, rows 3, 4, 5 kept: 48 of 8 * 16 + 1
    assert_eq!(
        evaluated(SurfaceKind::EllipticCone, 16, 8),
        (48, 8 * 16 + 1)
    );
}

#[test]
fn closed_surfaces_keep_everything() {
    let (e, v) = evaluated(SurfaceKind::Torus, 12, 8);
    assert_eq!((e, v), (96, 96));
}

#[test]
fn runner_path_builds_the_same_patch() {
    // The runner's regular saddle mesh: its vertices are the grid nodes (x, y) = (u, v), so the
    // grid's columns and rows are the distinct x and y values; by the rule above,
    // (columns - 6) x (rows - 6) nodes are evaluated.
    let c = Condition {
        suite: SuiteKind::Noise,
        surface: "monkey-saddle".into(),
        tessellation: "regular".into(),
        target_faces: 128,
        noise: 0.0,
        reduction: 0.0,
    };
    let bm = bench_mesh(&BenchConfig::quick(), &c, 9).unwrap();
    let distinct = |f: fn(&curvest::geometry::Point3) -> f64| {
        let mut v: Vec<f64> = bm.mesh.positions.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v.len()
    };
    let (cols, rows) = (distinct(|p| p.x), distinct(|p| p.y));
    assert_eq!(cols * rows, bm.mesh.vertex_count());
    assert!(cols >= 7 && rows >= 7, "{cols} x {rows}");
    assert_eq!(
        bm.exclude.iter().filter(|&&x| !x).count(),
        (cols - 6) * (rows - 6)
    );
    // and with noise the mask is the same (it depends on the connectivity only)
    let noisy = bench_mesh(&BenchConfig::quick(), &Condition { noise: 0.03, ..c }, 9).unwrap();
    assert_eq!(noisy.exclude, bm.exclude);
}
