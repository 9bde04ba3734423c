//! Non-manifold input through the binary: a vertex where two cones meet at their apex (two
//! fans) and an edge shared by three sheets. Those vertices get the status `non-manifold`,
//! with a finite estimate or none; every other vertex's status is unaffected. The fans are
//! split before the estimate, so each vertex of the sheet that keeps the shared vertices is
//! estimated as on that sheet alone.

use std::f64::consts::TAU;
use std::process::Command;

/// An OFF file of `positions` and `triangles`.
fn off(positions: &[[f64; 3]], triangles: &[[usize; 3]]) -> String {
    let mut s = format!("OFF\n{} {} 0\n", positions.len(), triangles.len());
    for p in positions {
        s += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    for t in triangles {
        s += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    s
}

/// Runs `estimate` on `text` and returns each row's status and whether k1 is present.
fn statuses(name: &str, text: &str) -> Vec<(String, bool)> {
    rows(name, text)
        .into_iter()
        .map(|(s, k)| (s, k.is_some()))
        .collect()
}

/// Runs `estimate` on `text` and returns each row's status and `(k1, k2)` where present.
fn rows(name: &str, text: &str) -> Vec<(String, Option<(f64, f64)>)> {
    let dir = std::env::temp_dir().join(format!("curvest-nm-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("m.off");
    let out = dir.join("m.csv");
    std::fs::write(&input, text).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_curvest"))
        .args([
            "estimate",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = std::fs::read_to_string(&out).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let s = header.iter().position(|&h| h == "status").unwrap();
    let rows = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            for x in &f {
                if let Ok(v) = x.parse::<f64>() {
                    assert!(v.is_finite(), "{l}");
                }
            }
            let k = (!f[0].is_empty()).then(|| (f[0].parse().unwrap(), f[1].parse().unwrap()));
            (f[s].to_string(), k)
        })
        .collect();
    std::fs::remove_dir_all(&dir).ok();
    rows
}

/// A closed cone: apex, a ring of `n` vertices at height `h` (radius 1) and a cap centre.
fn cone(apex: usize, n: usize, h: f64, p: &mut Vec<[f64; 3]>, t: &mut Vec<[usize; 3]>) {
    let first = p.len();
    for i in 0..n {
        let a = TAU * i as f64 / n as f64;
        p.push([a.cos(), a.sin(), h]);
    }
    let cap = p.len();
    p.push([0.0, 0.0, h]);
    for i in 0..n {
        let (u, w) = (first + i, first + (i + 1) % n);
        // outward for h > 0 (apex below the ring); reversed below
        if h > 0.0 {
            t.push([apex, w, u]);
            t.push([cap, u, w]);
        } else {
            t.push([apex, u, w]);
            t.push([cap, w, u]);
        }
    }
}

#[test]
fn two_cones_meeting_at_the_apex_flag_the_apex() {
    let mut p = vec![[0.0, 0.0, 0.0]];
    let mut t = Vec::new();
    cone(0, 12, 1.0, &mut p, &mut t);
    cone(0, 12, -1.0, &mut p, &mut t);
    let rows = statuses("bowtie", &off(&p, &t));
    assert_eq!(rows[0].0, "non-manifold", "the apex: {:?}", rows[0]);
    for (v, (s, _)) in rows.iter().enumerate().skip(1) {
        assert_ne!(s, "non-manifold", "vertex {v} is manifold");
    }
}

#[test]
fn an_edge_of_three_sheets_flags_its_vertices() {
    // Three rectangular sheets of 4 x 3 vertices hinged on the segment x = 0, y = 0, z in
    // [0, 2], at angles 0, 120 and 240 degrees around it.
    let mut p: Vec<[f64; 3]> = (0..3).map(|k| [0.0, 0.0, k as f64]).collect();
    let mut t = Vec::new();
    for sheet in 0..3 {
        let a = TAU * sheet as f64 / 3.0;
        let col = |c: usize, k: usize, p: &mut Vec<[f64; 3]>| -> usize {
            if c == 0 {
                return k;
            }
            p.push([c as f64 * a.cos(), c as f64 * a.sin(), k as f64]);
            p.len() - 1
        };
        let mut ids = vec![vec![0usize; 3]; 4];
        for (c, row) in ids.iter_mut().enumerate() {
            for (k, id) in row.iter_mut().enumerate() {
                *id = col(c, k, &mut p);
            }
        }
        for c in 0..3 {
            for k in 0..2 {
                let (a0, a1, b0, b1) = (ids[c][k], ids[c][k + 1], ids[c + 1][k], ids[c + 1][k + 1]);
                t.push([a0, b0, b1]);
                t.push([a0, b1, a1]);
            }
        }
    }
    let rows = statuses("book", &off(&p, &t));
    for (v, (s, _)) in rows.iter().enumerate() {
        if v < 3 {
            assert_eq!(s, "non-manifold", "hinge vertex {v}");
        } else {
            assert_ne!(s, "non-manifold", "vertex {v} is manifold");
        }
    }
}

/// The rows of `whole` from 0 to `lone.len()` carry the curvature of `lone`, a mesh whose
/// vertices are those rows: the same values to rounding (`1e-9` of the largest `|k|`), the
/// same presence of an estimate.
fn assert_same_sheet(
    whole: &[(String, Option<(f64, f64)>)],
    lone: &[(String, Option<(f64, f64)>)],
) {
    let scale = lone
        .iter()
        .filter_map(|r| r.1)
        .map(|(a, b)| a.abs().max(b.abs()))
        .fold(0.0, f64::max);
    assert!(scale > 0.1, "the lone sheet is curved: {scale}");
    for (v, (w, l)) in whole.iter().zip(lone).enumerate() {
        match (w.1, l.1) {
            (Some(a), Some(b)) => assert!(
                (a.0 - b.0).abs() <= 1e-9 * scale && (a.1 - b.1).abs() <= 1e-9 * scale,
                "vertex {v}: {a:?} on the joined mesh, {b:?} alone"
            ),
            (a, b) => assert_eq!(a.is_some(), b.is_some(), "vertex {v}: {a:?} / {b:?}"),
        }
    }
}

#[test]
fn each_cone_at_a_shared_apex_is_estimated_as_alone() {
    // Two mirror-image cones: the same edge lengths, so the estimator's mesh-wide scales are
    // those of one cone; their fans at the apex have the same area, so the first cone's (the
    // lower faces) keeps the apex's row.
    let (mut p, mut t) = (vec![[0.0, 0.0, 0.0]], Vec::new());
    cone(0, 16, 1.0, &mut p, &mut t);
    let lone = rows("lone-cone", &off(&p, &t));
    cone(0, 16, -1.0, &mut p, &mut t);
    let whole = rows("two-cones", &off(&p, &t));
    assert_eq!(whole[0].0, "non-manifold");
    assert_same_sheet(&whole[..lone.len()], &lone);
}

/// `pages` curved pages of 5 x 4 vertices (bent as `d = 0.15 c^2` across, `c` the column)
/// hinged on the spine `x = y = 0, z in [0, 3]` at angles `2 pi k / 3`.
fn book(pages: usize) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let mut p: Vec<[f64; 3]> = (0..4).map(|k| [0.0, 0.0, k as f64]).collect();
    let mut t = Vec::new();
    for page in 0..pages {
        let a = TAU * page as f64 / 3.0;
        let (dir, perp) = ([a.cos(), a.sin()], [-a.sin(), a.cos()]);
        let mut ids = vec![vec![0usize; 4]; 5];
        for (c, row) in ids.iter_mut().enumerate() {
            for (k, id) in row.iter_mut().enumerate() {
                if c == 0 {
                    *id = k;
                    continue;
                }
                let (u, d) = (c as f64, 0.15 * (c * c) as f64);
                p.push([u * dir[0] + d * perp[0], u * dir[1] + d * perp[1], k as f64]);
                *id = p.len() - 1;
            }
        }
        for c in 0..4 {
            for k in 0..3 {
                let (a0, a1, b0, b1) = (ids[c][k], ids[c][k + 1], ids[c + 1][k], ids[c + 1][k + 1]);
                t.push([a0, b0, b1]);
                t.push([a0, b1, a1]);
            }
        }
    }
    (p, t)
}

#[test]
fn each_page_of_a_book_is_estimated_as_alone() {
    // Three congruent pages: the first (the lowest faces) keeps the spine's rows.
    let (p, t) = book(1);
    let lone = rows("lone-page", &off(&p, &t));
    let (p, t) = book(3);
    let whole = rows("three-pages", &off(&p, &t));
    for (v, row) in whole.iter().enumerate().take(4) {
        assert_eq!(row.0, "non-manifold", "spine vertex {v}");
    }
    assert_same_sheet(&whole[..lone.len()], &lone);
}

/// The library's pipeline keeps the fan that lost the apex's row: on the two mirror-image
/// cones, the second cone's apex is estimated as that cone's alone, and its row is flagged.
#[test]
fn the_pipeline_returns_the_other_fans_estimates() {
    use curvest::curvature::registry::{create, MethodOptions};
    use curvest::field::Status;
    use curvest::geometry::{Point3, TriMesh};
    use curvest::pipeline::MeshPipeline;
    let mesh = |p: &[[f64; 3]], t: &[[usize; 3]]| {
        TriMesh::new(
            p.iter().map(|q| Point3::new(q[0], q[1], q[2])).collect(),
            t.iter().map(|f| f.map(|i| i as u32)).collect(),
        )
        .unwrap()
    };
    let est = create("m-estimation", &MethodOptions::default()).unwrap();
    let (mut p, mut t) = (vec![[0.0, 0.0, 0.0]], Vec::new());
    cone(0, 16, -1.0, &mut p, &mut t);
    let lone_mesh = mesh(&p, &t);
    let lone = MeshPipeline::default()
        .run(est.as_ref(), &lone_mesh, None)
        .unwrap();
    let (mut p, mut t) = (vec![[0.0, 0.0, 0.0]], Vec::new());
    cone(0, 16, 1.0, &mut p, &mut t);
    cone(0, 16, -1.0, &mut p, &mut t);
    let whole_mesh = mesh(&p, &t);
    let whole = MeshPipeline::default()
        .run(est.as_ref(), &whole_mesh, None)
        .unwrap();
    assert_eq!(whole.field.len(), p.len());
    let fans = whole.fans.expect("the apex is split");
    assert_eq!(fans.split.origin[p.len()..], [0]);
    assert_eq!(fans.field.len(), 1);
    let (a, b) = (fans.field.values[0].unwrap(), lone.field.values[0].unwrap());
    let scale = b.k1.abs().max(b.k2.abs());
    assert!(scale > 0.1);
    assert!(
        (a.k1 - b.k1).abs() <= 1e-9 * scale && (a.k2 - b.k2).abs() <= 1e-9 * scale,
        "{a:?} against {b:?}"
    );
    assert_eq!(fans.field.status[0], Status::NonManifold);
}

/// Given normals are one per input vertex, copied to a split vertex's fans: the right count
/// runs, and another count is refused with the counts named (not padded or cut).
#[test]
fn given_normals_are_the_inputs_and_counted_against_it() {
    use curvest::curvature::registry::{create, MethodOptions};
    use curvest::geometry::{normals::vertex_normals, NormalWeighting, Point3, TriMesh};
    use curvest::pipeline::MeshPipeline;
    let (mut p, mut t) = (vec![[0.0, 0.0, 0.0]], Vec::new());
    cone(0, 16, 1.0, &mut p, &mut t);
    cone(0, 16, -1.0, &mut p, &mut t);
    let m = TriMesh::new(
        p.iter().map(|q| Point3::new(q[0], q[1], q[2])).collect(),
        t.iter().map(|f| f.map(|i| i as u32)).collect(),
    )
    .unwrap();
    let est = create("m-estimation", &MethodOptions::default()).unwrap();
    let normals = vertex_normals(&m, NormalWeighting::Area);
    let run = MeshPipeline::default()
        .run(est.as_ref(), &m, Some(normals.clone()))
        .unwrap();
    assert_eq!(run.field.len(), m.vertex_count());
    let short = normals[1..].to_vec();
    let err = MeshPipeline::default()
        .run(est.as_ref(), &m, Some(short))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(&format!(
            "{} normals given for {} vertices",
            m.vertex_count() - 1,
            m.vertex_count()
        )),
        "{err}"
    );
}
