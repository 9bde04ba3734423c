//! Non-manifold input through the binary: a vertex where two cones meet at their apex (two
//! fans) and an edge shared by three sheets. Those vertices get the status `non-manifold`,
//! with a finite estimate or none; every other vertex's status is unaffected.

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
            (f[s].to_string(), !f[0].is_empty())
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
