//! The built binary on point clouds: XYZ with 3 and 6 columns and a PLY without faces take the
//! cloud path, `--as-cloud` sends a mesh's vertices down it, and the CSV keeps the contract
//! (one row per point, the contract's header, no NaN or infinity); methods without cloud
//! support and mesh-only misuse of the cloud options exit 2.
//!
//! The clouds are Fibonacci spirals on the unit sphere (near-uniform, deterministic), so
//! every point has an estimate and `k1 = k2 = 1` is known.

use std::path::PathBuf;
mod cli_support;

use cli_support::{curvest, stderr, temp_dir};

use curvest::synthetic::icosphere;

fn dir() -> PathBuf {
    temp_dir("cli-cloud")
}

fn path(name: &str) -> String {
    dir().join(name).to_string_lossy().into_owned()
}

fn write(name: &str, content: &str) -> String {
    let p = path(name);
    std::fs::write(&p, content).unwrap();
    p
}

/// `n` points of the Fibonacci spiral on the unit sphere (the outward normal is the point).
fn fibonacci(n: usize) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2 * i + 1) as f64 / n as f64;
            let r = (1.0 - z * z).sqrt();
            let t = i as f64 * golden;
            [r * t.cos(), r * t.sin(), z]
        })
        .collect()
}

fn xyz(points: &[[f64; 3]], with_normals: bool) -> String {
    let mut s = String::new();
    for p in points {
        if with_normals {
            s += &format!("{} {} {} {} {} {}\n", p[0], p[1], p[2], p[0], p[1], p[2]);
        } else {
            s += &format!("{} {} {}\n", p[0], p[1], p[2]);
        }
    }
    s
}

fn ply_without_faces(points: &[[f64; 3]]) -> String {
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nend_header\n",
        points.len()
    );
    for p in points {
        s += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    s
}

const CONTRACT: &str = "k1,k2,mean,gauss,d1x,d1y,d1z,d2x,d2y,d2z";

/// A parsed output CSV: the header and the rows, every field empty or a finite number, except
/// the `status` column (kept as text in `status`); a row with empty contract fields has a
/// status other than `ok`.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<Option<f64>>>,
    status: Vec<String>,
}

impl Csv {
    fn read(p: &str) -> Csv {
        let text = std::fs::read_to_string(p).unwrap();
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .expect("a header")
            .split(',')
            .map(String::from)
            .collect();
        let s = header
            .iter()
            .position(|h| h == "status")
            .expect("a status column");
        let mut status = Vec::new();
        let rows = lines
            .enumerate()
            .map(|(i, l)| {
                let st = l.split(',').nth(s).unwrap_or_default().to_string();
                assert!(!st.is_empty(), "row {i}: no status in `{l}`");
                if l.split(',').take(10).any(str::is_empty) {
                    assert_ne!(st, "ok", "row {i}: empty fields with status ok: `{l}`");
                }
                status.push(st);
                let fields: Vec<Option<f64>> = l
                    .split(',')
                    .enumerate()
                    .map(|(j, f)| {
                        (j != s && !f.is_empty()).then(|| {
                            let x: f64 = f.parse().unwrap_or_else(|_| {
                                panic!("row {i}: `{f}` is not a number in `{l}`")
                            });
                            assert!(x.is_finite(), "row {i}: `{f}` is not finite");
                            x
                        })
                    })
                    .collect();
                assert_eq!(fields.len(), header.len(), "row {i}: `{l}`");
                fields
            })
            .collect();
        Csv {
            header,
            rows,
            status,
        }
    }

    fn column(&self, name: &str) -> Vec<Option<f64>> {
        let j = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows.iter().map(|r| r[j]).collect()
    }

    /// RMS of `column - truth` over the rows with a value, and the number without one.
    fn rms(&self, name: &str, truth: f64) -> (f64, usize) {
        let c = self.column(name);
        let vals: Vec<f64> = c.iter().flatten().copied().collect();
        let s: f64 = vals.iter().map(|x| (x - truth).powi(2)).sum();
        ((s / vals.len().max(1) as f64).sqrt(), c.len() - vals.len())
    }
}

/// Runs `estimate` and checks the contract: exit 0, the header starts with the contract's
/// ten columns and carries the normals, one row per point, every value finite, every point
/// estimated.
fn estimate_ok(input: &str, out: &str, extra: &[&str], points: usize) -> (Csv, String) {
    let mut args = vec!["estimate", input, "-o", out];
    args.extend(extra);
    let o = curvest(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let csv = Csv::read(out);
    assert!(
        csv.header.join(",").starts_with(CONTRACT),
        "{:?}",
        csv.header
    );
    for n in ["nx", "ny", "nz"] {
        assert!(csv.header.iter().any(|h| h == n), "{:?}", csv.header);
    }
    assert_eq!(csv.rows.len(), points, "one row per point");
    assert_eq!(csv.rms("k1", 1.0).1, 0, "every point is estimated");
    assert!(
        csv.status.iter().all(|s| s == "ok" || s == "fallback"),
        "an estimated point's status: {:?}",
        csv.status
    );
    (csv, stderr(&o))
}

/// Accuracy on the spiral, a smoke check that the cloud path is wired to the right normals,
/// not a test of the estimator: with exact normals (6 columns) the fit is exact on a sphere
/// (`n = p` makes every normal difference `S e` exactly; rounding only, 1e-9); with PCA
/// normals the spiral's near-uniform spacing `h = sqrt(4 pi / n)` leaves a tilt of the PCA
/// plane of at most about `h` (the neighbourhood's centroid offset times the curvature
/// `1`), whose variation over the support radius `R ~ 3 h` bounds the error at about
/// `h / R ~ 1/3`; a sign error (inward normals) would give `k ~ -1`, an error of 2.
const SPIRAL: usize = 1500;

#[test]
fn xyz_with_three_columns_takes_the_cloud_path_with_computed_normals() {
    let pts = fibonacci(SPIRAL);
    let f = write("s3.xyz", &xyz(&pts, false));
    let out = path("s3.csv");
    let (csv, err) = estimate_ok(&f, &out, &["--cloud-normals", "pca"], SPIRAL);
    assert!(
        err.contains("normals: computed by PCA of the 12 nearest points"),
        "{err}"
    );
    assert!(err.contains("1 connected component"), "{err}");
    for c in ["k1", "k2", "mean"] {
        let (rms, _) = csv.rms(c, 1.0);
        assert!(rms < 1.0 / 3.0, "{c}: RMS {rms}");
    }
    // Normals outward: n . p > 0 at every point.
    let (nx, ny, nz) = (csv.column("nx"), csv.column("ny"), csv.column("nz"));
    for (i, p) in pts.iter().enumerate() {
        let d = nx[i].unwrap() * p[0] + ny[i].unwrap() * p[1] + nz[i].unwrap() * p[2];
        assert!(d > 0.9, "point {i}: n . p = {d}");
    }
    // --quiet drops the notes.
    let (_, err) = estimate_ok(&f, &out, &["-q"], SPIRAL);
    assert!(!err.contains("note:"), "{err}");
}

#[test]
fn xyz_with_six_columns_uses_the_given_normals_unless_recomputed() {
    let pts = fibonacci(SPIRAL);
    let f = write("s6.xyz", &xyz(&pts, true));
    let out = path("s6.csv");
    let (csv, err) = estimate_ok(&f, &out, &["--threads", "2"], SPIRAL);
    assert!(err.contains("given in the file"), "{err}");
    for c in ["k1", "k2", "mean", "gauss"] {
        let (rms, _) = csv.rms(c, 1.0);
        assert!(rms < 1e-9, "{c}: RMS {rms} with exact normals");
    }
    let (csv, err) = estimate_ok(
        &f,
        &out,
        &["--recompute-normals", "--cloud-normals", "pca"],
        SPIRAL,
    );
    assert!(err.contains("computed by PCA"), "{err}");
    let (rms, _) = csv.rms("mean", 1.0);
    assert!(
        rms > 1e-6 && rms < 1.0 / 3.0,
        "H RMS {rms} with PCA normals"
    );
    // A viewpoint at the centre makes the normals face it: inward, so k ~ -1.
    let (csv, err) = estimate_ok(
        &f,
        &out,
        &[
            "--recompute-normals",
            "--viewpoint",
            "0,0,0",
            "--normal-k",
            "16",
            "--cloud-normals",
            "pca",
        ],
        SPIRAL,
    );
    assert!(
        err.contains("16 nearest") && err.contains("face the viewpoint"),
        "{err}"
    );
    let (rms, _) = csv.rms("mean", -1.0);
    assert!(
        rms < 1.0 / 3.0,
        "H RMS {rms} against -1 with inward normals"
    );
}

#[test]
fn ply_without_faces_takes_the_cloud_path() {
    let pts = fibonacci(SPIRAL);
    let f = write("s.ply", &ply_without_faces(&pts));
    let (csv, err) = estimate_ok(&f, &path("sply.csv"), &["--cloud-normals", "pca"], SPIRAL);
    assert!(err.contains("computed by PCA"), "{err}");
    let (rms, _) = csv.rms("mean", 1.0);
    assert!(rms < 1.0 / 3.0, "H RMS {rms}");
    // PLY output: a cloud (no faces) with the normals used.
    let out = path("sply-out.ply");
    let o = curvest(&["estimate", &f, "-o", &out, "-q", "--ascii"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains(&format!("element vertex {SPIRAL}")),
        "{text:.400}"
    );
    assert!(text.contains("property float nx"), "{text:.400}");
    assert!(!text.contains("element face"), "{text:.400}");
}

#[test]
fn a_mesh_with_as_cloud_ignores_its_faces() {
    // Icosphere level 3: 642 vertices on the unit sphere.
    let m = icosphere(3, 1.0).unwrap().mesh;
    let mut obj = String::new();
    for p in &m.positions {
        obj += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for t in &m.triangles {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let f = write("ico.obj", &obj);
    let nv = m.positions.len();
    let (cloud, err) = estimate_ok(
        &f,
        &path("ico-cloud.csv"),
        &["--as-cloud", "--cloud-normals", "pca"],
        nv,
    );
    assert!(
        err.contains("--as-cloud: the 1280 faces are ignored"),
        "{err}"
    );
    assert!(err.contains("computed by PCA"), "{err}");
    let (rms, _) = cloud.rms("mean", 1.0);
    assert!(rms < 1.0 / 3.0, "H RMS {rms}");
    // The mesh path on the same file: same rows, no normal columns.
    let o = curvest(&["estimate", &f, "-o", &path("ico-mesh.csv"), "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mesh = Csv::read(&path("ico-mesh.csv"));
    assert_eq!(mesh.rows.len(), nv);
    assert!(!mesh.header.iter().any(|h| h == "nx"));
    // Cloud options on a mesh without --as-cloud are bad usage.
    let o = curvest(&["estimate", &f, "-o", &path("x.csv"), "--viewpoint", "0,0,5"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--viewpoint applies to point clouds"));
}

#[test]
fn methods_without_cloud_support_and_bad_cloud_options_exit_2() {
    let pts = fibonacci(200);
    let f = write("small.xyz", &xyz(&pts, false));
    let out = path("small.csv");
    let o = curvest(&["estimate", &f, "-o", &out, "--method", "one-ring"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("point cloud") && stderr(&o).contains("one-ring"),
        "{}",
        stderr(&o)
    );
    for bad in [
        &["--viewpoint", "1,2"][..],
        &["--viewpoint", "1,2,x"],
        &["--viewpoint", "1,2,inf"],
        &["--normal-k", "2"],
        &["--normal-k", "201"], // more than the cloud's 200 points
    ] {
        let mut args = vec!["estimate", f.as_str(), "-o", out.as_str()];
        args.extend(bad);
        let o = curvest(&args);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", stderr(&o));
    }
    // A mesh under --as-cloud with a mesh-only method is bad usage too.
    let g = write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let o = curvest(&[
        "estimate",
        &g,
        "-o",
        &out,
        "--as-cloud",
        "--method",
        "one-ring",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn degenerate_normals_are_counted_in_the_warning() {
    // 100 spiral points and 20 on a line far away: the line's PCA neighbourhoods are
    // collinear, so those 20 points get no normal and no estimate, and are counted.
    let mut pts = fibonacci(100);
    pts.extend((0..20).map(|i| [10.0 + i as f64, 10.0, 10.0]));
    let f = write("line.xyz", &xyz(&pts, false));
    let out = path("line.csv");
    let o = curvest(&["estimate", &f, "-o", &out, "--cloud-normals", "pca"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("20 degenerate"), "{err}");
    assert!(
        err.contains("warning: 20 of 120 points have no usable normal"),
        "{err}"
    );
    let csv = Csv::read(&out);
    assert_eq!(csv.rows.len(), 120);
    let k1 = csv.column("k1");
    assert!(k1[100..].iter().all(Option::is_none), "{:?}", &k1[100..]);
}
