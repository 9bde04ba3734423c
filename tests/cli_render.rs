//! `curvest render` and `curvest demo`'s picture through the built binary.

use std::path::PathBuf;
mod cli_support;

use cli_support::{curvest, stderr, temp_dir};

fn dir() -> PathBuf {
    temp_dir("cli-render")
}

fn write(name: &str, content: &str) -> String {
    let p = dir().join(name);
    std::fs::write(&p, content).unwrap();
    p.to_string_lossy().into_owned()
}

/// An octahedron (6 vertices, 8 faces, outward winding).
const OCTA: &str = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n\
f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";

fn values_csv(rows: usize) -> String {
    let mut s = String::from("k1,k2,mean,gauss,d1x,d1y,d1z,d2x,d2y,d2z,status\n");
    for i in 0..rows {
        let k = i as f64 * 0.25;
        s += &format!("{k},0,{},0,1,0,0,0,1,0,ok\n", k / 2.0);
    }
    s
}

#[test]
fn render_draws_a_png_from_a_values_file() {
    let mesh = write("octa.obj", OCTA);
    let csv = write("octa.csv", &values_csv(6));
    let out = dir().join("octa.png");
    let o = curvest(&[
        "render",
        &mesh,
        "-o",
        out.to_str().unwrap(),
        "--values",
        &csv,
        "--size",
        "64",
        "--directions",
        "--range",
        "-1,1",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let bytes = std::fs::read(&out).unwrap();
    let img = curvest::render::Image::from_png(&bytes).unwrap();
    assert!(
        img.height > 64 && img.width > 64,
        "{} x {}",
        img.width,
        img.height
    );
    // same command, same bytes
    let again = curvest(&[
        "render",
        &mesh,
        "-o",
        out.to_str().unwrap(),
        "--values",
        &csv,
        "--size",
        "64",
        "--directions",
        "--range",
        "-1,1",
    ]);
    assert_eq!(again.status.code(), Some(0));
    assert_eq!(std::fs::read(&out).unwrap(), bytes);
}

#[test]
fn a_bad_values_file_is_an_error_naming_the_file_and_line() {
    let mesh = write("octa2.obj", OCTA);
    let out = dir().join("bad.png");
    let out = out.to_str().unwrap();
    // a malformed number on line 3
    let bad = values_csv(6).replacen("0.25,0,", "0.25,zero,", 1);
    let csv = write("bad.csv", &bad);
    let o = curvest(&["render", &mesh, "-o", out, "--values", &csv, "--size", "64"]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("bad.csv: line 3: column `k2`: `zero` is not a number"),
        "{e}"
    );
    // one row short
    let short = write("short.csv", &values_csv(5));
    let o = curvest(&[
        "render", &mesh, "-o", out, "--values", &short, "--size", "64",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("short.csv: 5 data rows, but the input has 6 vertices"));
    // a column that is not there
    let csv = write("ok.csv", &values_csv(6));
    let o = curvest(&[
        "render", &mesh, "-o", out, "--values", &csv, "--column", "nope", "--size", "64",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no column `nope`"), "{}", stderr(&o));
    // usage errors: error without a truth, a range without zero, a bad view, not a .png
    for (extra, needle) in [
        (&["--quantity", "error"][..], "--truth"),
        (&["--range", "1,2"][..], "contain 0"),
        (&["--view", "10"][..], "--view"),
    ] {
        let mut a = vec!["render", &mesh, "-o", out, "--values", &csv];
        a.extend_from_slice(extra);
        let o = curvest(&a);
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        assert!(stderr(&o).contains(needle), "{extra:?}: {}", stderr(&o));
    }
    let o = curvest(&["render", &mesh, "-o", "x.jpg", "--values", &csv]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn error_is_the_estimate_minus_the_truth() {
    let mesh = write("octa3.obj", OCTA);
    let est = write("est.csv", &values_csv(6));
    let truth = write("truth.csv", &values_csv(6));
    let out = dir().join("err.png");
    let o = curvest(&[
        "render",
        &mesh,
        "-o",
        out.to_str().unwrap(),
        "--values",
        &est,
        "--quantity",
        "error",
        "--truth",
        &truth,
        "--size",
        "64",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // zero error everywhere: every surface pixel is the map's white, shaded (equal channels)
    let img = curvest::render::Image::from_png(&std::fs::read(&out).unwrap()).unwrap();
    let centre = img.get(32, 32 + (img.height - 64) / 2);
    assert!(
        centre[0] == centre[1] && centre[1] == centre[2],
        "{centre:?}"
    );
    assert_ne!(
        centre, [255; 3],
        "the centre shows the surface, not the background"
    );
}

#[test]
fn without_values_render_estimates_with_the_default_method() {
    let mesh = write("octa4.obj", OCTA);
    let out = dir().join("est.png");
    let o = curvest(&[
        "render",
        &mesh,
        "-o",
        out.to_str().unwrap(),
        "--size",
        "64",
        "--quantity",
        "curvedness",
        "--shading",
        "flat",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(curvest::render::Image::from_png(&std::fs::read(&out).unwrap()).is_ok());
}
