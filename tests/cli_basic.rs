//! The built binary: exit codes 0 / 1 / 2 and messages naming the file, line and problem.

use std::path::PathBuf;
mod cli_support;

use cli_support::{curvest, stderr, temp_dir};

fn dir() -> PathBuf {
    temp_dir("cli")
}

fn write(name: &str, content: &[u8]) -> String {
    let p = dir().join(name);
    std::fs::write(&p, content).unwrap();
    p.to_string_lossy().into_owned()
}

const CUBE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

#[test]
fn info_on_a_valid_mesh_exits_0_with_the_report() {
    let f = write("cube.obj", CUBE_OBJ.as_bytes());
    let o = curvest(&["info", &f, "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    for key in [
        "vertices               8",
        "faces                  12",
        "6 polygons triangulated",
        "inconsistently oriented edges  0",
        "load ",
        "validate ",
    ] {
        assert!(out.contains(key), "missing `{key}` in\n{out}");
    }
}

#[test]
fn info_on_a_cloud_exits_0() {
    let f = write("pts.xyz", b"0 0 0\n1 0 0\n0 1 0 \n");
    let o = curvest(&["info", &f]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8(o.stdout)
        .unwrap()
        .contains("points                 3"));
}

#[test]
fn bad_input_exits_1_naming_file_line_and_problem() {
    let f = write("bad.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n");
    let o = curvest(&["info", &f]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("bad.obj") && e.contains("line 4") && e.contains("vertex index 0"),
        "{e}"
    );

    let f = write("nan.off", b"OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
    let o = curvest(&["info", &f]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("nan.off") && e.contains("line 4") && e.contains("non-finite"),
        "{e}"
    );
    // ... and the opt-in flag drops the vertex and its face instead.
    let o = curvest(&["info", &f, "--drop-non-finite"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8(o.stdout)
        .unwrap()
        .contains("dropped 1 vertices"));

    let o = curvest(&["info", "/nonexistent/none.ply"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("/nonexistent/none.ply"));
}

#[test]
fn bad_usage_exits_2() {
    let f = write("ok.obj", CUBE_OBJ.as_bytes());
    for args in [
        vec![],
        vec!["frobnicate"],
        vec!["info"],
        vec!["estimate", f.as_str()],
        vec!["estimate", f.as_str(), "-o", "out.txt"],
        vec!["estimate", f.as_str(), "-o", "out.csv", "--knn", "0"],
        vec!["estimate", f.as_str(), "-o", "out.csv", "--tol", "-1"],
        vec!["estimate", f.as_str(), "-o", "out.csv", "--method", "magic"],
        vec!["estimate", f.as_str(), "-o", "out.csv", "--normals", "best"],
        vec!["estimate", f.as_str(), "-o", "out.csv", "--threads", "0"],
        vec!["estimate", f.as_str(), "-o", "out.csv", "--scale", "fixed"],
        vec!["estimate", f.as_str(), "-o", "out.csv", "--weight", "heavy"],
    ] {
        let o = curvest(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn estimate_writes_the_contract_for_every_method() {
    let f = write("e.obj", CUBE_OBJ.as_bytes());
    for method in [
        "m-estimation",
        "one-ring",
        "rusinkiewicz",
        "meyer",
        "normal-cycle",
        "cubic-fit",
        "integral-invariant",
        "normal-sections",
    ] {
        let out = dir().join(format!("e-{method}.csv"));
        let o = curvest(&[
            "estimate",
            &f,
            "-o",
            out.to_str().unwrap(),
            "--method",
            method,
            "--threads",
            "2",
            "--derivatives",
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(0), "{method}: {}", stderr(&o));
        let csv = std::fs::read_to_string(&out).unwrap();
        let mut lines = csv.lines();
        let header = lines.next().unwrap();
        assert!(
            header.starts_with(
                "k1,k2,mean,gauss,d1x,d1y,d1z,d2x,d2y,d2z,dk_111,dk_112,dk_122,dk_222"
            ),
            "{method}: {header}"
        );
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 8, "{method}: one row per cube vertex");
        let cols = header.split(',').count();
        let status = header
            .split(',')
            .position(|h| h == "status")
            .unwrap_or_else(|| panic!("{method}: no status column in {header}"));
        for r in &rows {
            assert_eq!(r.split(',').count(), cols, "{method}: {r}");
            // Every row has a status; an empty value only where the status says why.
            let st = r.split(',').nth(status).unwrap();
            assert!(
                curvest::field::Status::ALL.iter().any(|s| s.name() == st),
                "{method}: status `{st}` in {r}"
            );
            // the contract's and the derivatives' columns (before `status`); a diagnostic
            // column may be empty where it does not apply (no IRLS ran: the adaptive support
            // chose the initial least-squares fit)
            if r.split(',').take(status).any(str::is_empty) {
                assert_ne!(st, "ok", "{method}: an empty value with status ok: {r}");
            }
            assert!(
                !r.to_ascii_lowercase().contains("nan") && !r.contains("inf"),
                "{method}: {r}"
            );
        }
    }
}

#[test]
fn help_version_and_demo_exit_0() {
    // the demo writes its picture into the temporary folder, not the working directory
    let demo_png = dir().join("demo.png");
    let demo_png = demo_png.to_str().unwrap();
    for args in [
        vec!["--help"],
        vec!["--version"],
        vec!["estimate", "--help"],
        vec!["demo", "-o", demo_png],
    ] {
        let o = curvest(&args);
        assert_eq!(o.status.code(), Some(0), "{args:?}");
    }
    assert!(std::fs::read(demo_png).unwrap().starts_with(b"\x89PNG"));
    let o = curvest(&["estimate", "--help"]);
    let help = String::from_utf8(o.stdout).unwrap();
    for opt in [
        "--method",
        "--sampler",
        "--loss",
        "--loss-param",
        "--scale",
        "--support-factor",
        "--knn",
        "--thesis-normals",
        "--weight",
        "--max-iter",
        "--tol",
        "--threads",
        "--normals",
        "--derivatives",
        "--drop-non-finite",
        "--quiet",
    ] {
        assert!(help.contains(opt), "{opt} missing from estimate --help");
    }
}

/// `--weight` reaches the robust fit: on a bumpy grid (heights from a fixed formula, so the
/// normals vary) the three weights run, and the uniform weight gives different numbers from the
/// default softened one (the prior weights enter every normal equation).
#[test]
fn estimate_weight_option_reaches_the_fit() {
    let obj = grid_obj(12, |i, j| {
        let (x, y) = (i as f64 / 11.0, j as f64 / 11.0);
        let z = 0.3 * (3.0 * x).sin() * (2.0 * y).cos() + 0.01 * ((i * 7 + j * 3) % 5) as f64;
        [x, y, z]
    });
    let f = write("bumpy.obj", obj.as_bytes());
    let mut outputs = Vec::new();
    for w in [
        "softened-inverse-squared-distance",
        "inverse-squared-distance",
        "uniform",
    ] {
        let out = dir().join(format!("bumpy-{w}.csv"));
        let o = curvest(&[
            "estimate",
            &f,
            "-o",
            out.to_str().unwrap(),
            "--weight",
            w,
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(0), "{w}: {}", stderr(&o));
        outputs.push(std::fs::read_to_string(&out).unwrap());
    }
    assert_ne!(outputs[0], outputs[2], "uniform weights changed nothing");
}

/// `--thesis-normals` reaches the pruning: on a flat grid with one vertex folded over its
/// neighbour (its faces flip, and the thesis's rule prunes every vertex sharing one) the
/// default guard keeps the neighbours whose only disagreeing faces are the flipped ones, so the
/// thesis's rule changes the fits around the fold.
#[test]
fn estimate_thesis_normals_option_reaches_the_pruning() {
    let obj = grid_obj(11, |i, j| {
        let mut x = i as f64 + 0.5 * j as f64;
        if (i, j) == (7, 5) {
            x -= 1.5;
        }
        let y = j as f64 * 3f64.sqrt() / 2.0;
        [x, y, 0.02 * (x * x + y * y)]
    });
    let f = write("folded.obj", obj.as_bytes());
    let mut outputs = Vec::new();
    for flag in [None, Some("--thesis-normals")] {
        let out = dir().join(format!("folded-{}.csv", flag.is_some()));
        // the option acts on the thesis's fixed support (the adaptive default always guards)
        let mut args = vec![
            "estimate",
            &f,
            "-o",
            out.to_str().unwrap(),
            "--quiet",
            "--support",
            "fixed",
        ];
        args.extend(flag);
        let o = curvest(&args);
        assert_eq!(o.status.code(), Some(0), "{flag:?}: {}", stderr(&o));
        outputs.push(std::fs::read_to_string(&out).unwrap());
    }
    assert_ne!(outputs[0], outputs[1], "the thesis's rule changed nothing");
}

/// `--normals jet` and `--normals hybrid` reach the estimator: on an irregularly sampled
/// spherical cap (noise-free) the area-weighted normals are first order in the spacing and the
/// jet's third order (`src/geometry/normals.rs`), and the hybrid takes the jet where the two
/// differ by more than noise explains (everywhere on a noise-free smooth mesh), so the fixed
/// M-estimation's error in `|H|` over the cap's interior, which follows the normals' error,
/// must be smaller with either by about `1 / h^2` (200 at `h = 1/14`); asserted: by 10.
#[test]
fn estimate_fitted_normals_options_reach_the_estimator() {
    let (n, r) = (15usize, 2.0f64);
    let obj = grid_obj(n, |i, j| {
        // a deterministic jitter of a third of the spacing
        let h = 1.0 / (n - 1) as f64;
        let jx = ((i * 7 + j * 3) % 5) as f64 / 5.0 - 0.4;
        let jy = ((i * 2 + j * 5) % 7) as f64 / 7.0 - 0.43;
        let on_border = i == 0 || j == 0 || i == n - 1 || j == n - 1;
        let (jx, jy) = if on_border { (0.0, 0.0) } else { (jx, jy) };
        let x = -0.5 + (i as f64 + 0.8 * jx) * h;
        let y = -0.5 + (j as f64 + 0.8 * jy) * h;
        [x, y, (r * r - x * x - y * y).sqrt()]
    });
    let f = write("cap.obj", obj.as_bytes());
    let mut errors = Vec::new();
    for normals in ["area", "jet", "hybrid"] {
        let out = dir().join(format!("cap-{normals}.csv"));
        let args = [
            "estimate",
            &f,
            "-o",
            out.to_str().unwrap(),
            "--normals",
            normals,
            "--quiet",
        ];
        let o = curvest(&args);
        assert_eq!(o.status.code(), Some(0), "{normals}: {}", stderr(&o));
        let csv = std::fs::read_to_string(&out).unwrap();
        let rows: Vec<&str> = csv.lines().skip(1).collect();
        assert_eq!(rows.len(), n * n);
        let mut sq = 0.0;
        let mut count = 0;
        for (k, row) in rows.iter().enumerate() {
            let (i, j) = (k % n, k / n);
            if (4..n - 4).contains(&i) && (4..n - 4).contains(&j) {
                let mean: f64 = row.split(',').nth(2).unwrap().parse().unwrap();
                sq += (mean.abs() - 1.0 / r).powi(2);
                count += 1;
            }
        }
        errors.push((sq / count as f64).sqrt());
    }
    assert!(
        errors[1] < 0.1 * errors[0],
        "RMS error of |H|, area {} jet {}",
        errors[0],
        errors[1]
    );
}

/// `--fit-model` reaches the robust fit: on the bumpy grid of the weight test (its curvature
/// varies, so the derivative unknowns of the joint model are not zero) `joint` and
/// `joint-refit` run and give other numbers than the default `plain` and than each other; an
/// unknown model is a usage error (exit 2) that names the accepted values.
#[test]
fn estimate_fit_model_option_reaches_the_fit() {
    let obj = grid_obj(12, |i, j| {
        let (x, y) = (i as f64 / 11.0, j as f64 / 11.0);
        [x, y, 0.3 * (3.0 * x).sin() * (2.0 * y).cos()]
    });
    let f = write("bumpy-model.obj", obj.as_bytes());
    let mut outputs = Vec::new();
    for model in ["plain", "joint", "joint-refit"] {
        let out = dir().join(format!("bumpy-model-{model}.csv"));
        let o = curvest(&[
            "estimate",
            &f,
            "-o",
            out.to_str().unwrap(),
            "--fit-model",
            model,
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(0), "{model}: {}", stderr(&o));
        outputs.push(std::fs::read_to_string(&out).unwrap());
    }
    assert_ne!(outputs[0], outputs[1], "the joint model changed nothing");
    assert_ne!(outputs[0], outputs[2], "the joint refit changed nothing");
    assert_ne!(outputs[1], outputs[2], "the refit is the joint IRLS fit");
    let o = curvest(&["estimate", &f, "--fit-model", "cubic", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("joint-refit"), "{}", stderr(&o));
}

/// An OBJ of an `n x n` grid of vertices at `pos(i, j)`, two triangles per cell.
fn grid_obj(n: usize, pos: impl Fn(usize, usize) -> [f64; 3]) -> String {
    let mut obj = String::new();
    for j in 0..n {
        for i in 0..n {
            let [x, y, z] = pos(i, j);
            obj.push_str(&format!("v {x} {y} {z}\n"));
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i + 1;
            let (b, c, d) = (a + 1, a + n + 1, a + n);
            obj.push_str(&format!("f {a} {b} {c}\nf {a} {c} {d}\n"));
        }
    }
    obj
}
