//! Coordinates near the ends of the double range (issue 30, item 6): a mesh or cloud is
//! estimated in a unit of a power of two and its curvature scaled back
//! (`curvest::geometry::scale`).

use curvest::cloud::CloudNormalOptions;
use curvest::curvature::registry::{create, MethodOptions};
use curvest::field::{CurvatureField, Status};
use curvest::geometry::{Point3, PointCloud, TriMesh};
use curvest::pipeline::{CloudPipeline, MeshPipeline};
use curvest::synthetic::icosphere;

fn scaled(m: &TriMesh, s: f64) -> TriMesh {
    TriMesh::new(
        m.positions
            .iter()
            .map(|p| Point3::from(p.coords * s))
            .collect(),
        m.triangles.clone(),
    )
    .unwrap()
}

fn mesh_field(method: &str, m: &TriMesh) -> CurvatureField {
    let est = create(method, &MethodOptions::default()).unwrap();
    MeshPipeline::default()
        .run(est.as_ref(), m, None)
        .unwrap()
        .field
}

fn cloud_field(m: &TriMesh) -> CurvatureField {
    let est = create("m-estimation", &MethodOptions::default()).unwrap();
    let cloud = PointCloud::new(m.positions.clone(), None).unwrap();
    CloudPipeline::new(CloudNormalOptions::default())
        .run(est.as_ref(), &cloud)
        .unwrap()
        .field
}

/// The unit icosphere `p` scaled by `2^k` (extent `2^(k+1)`) is estimated as `p / 2`, the
/// scale that brings its extent to 1, digit for digit: its field is the field of `p / 2`
/// with every curvature multiplied by the exact power of two `2^-(k+1)`.
#[test]
fn a_power_of_two_scale_gives_the_scaled_field_exactly() {
    let unit = icosphere(2, 1.0).unwrap().mesh;
    let half = scaled(&unit, 0.5);
    for method in ["m-estimation", "one-ring"] {
        let reference = mesh_field(method, &half);
        for k in [996, -498] {
            let s = 2f64.powi(k);
            let f = mesh_field(method, &scaled(&unit, s));
            assert_eq!(f.status, reference.status, "{method} at 2^{k}");
            let back = 2f64.powi(k + 1);
            for (v, (a, b)) in f.values.iter().zip(&reference.values).enumerate() {
                let (a, b) = (a.unwrap(), b.unwrap());
                assert_eq!(
                    (a.k1 * back, a.k2 * back),
                    (b.k1, b.k2),
                    "{method} 2^{k}: {v}"
                );
                assert_eq!((a.d1, a.d2), (b.d1, b.d2), "{method} 2^{k}: vertex {v}");
            }
        }
    }
    let reference = cloud_field(&half);
    let f = cloud_field(&scaled(&unit, 2f64.powi(996)));
    assert_eq!(f.status, reference.status);
    for (a, b) in f.values.iter().zip(&reference.values) {
        let (a, b) = (a.unwrap(), b.unwrap());
        assert_eq!((a.k1 * 2f64.powi(997), a.k2 * 2f64.powi(997)), (b.k1, b.k2));
    }
}

/// At scales that are not powers of two the positions `p s` are rounded, which on the
/// icosphere breaks exact ties between neighbour distances differently, so the supports can
/// differ; the estimate then stays within the unit sphere's own accuracy: `|k s - 1|` at most
/// twice the largest `|k - 1|` of the unit estimate.
#[test]
fn other_extreme_scales_keep_the_unit_accuracy() {
    let unit = icosphere(2, 1.0).unwrap().mesh;
    let error = |f: &CurvatureField, s: f64| {
        f.values
            .iter()
            .map(|p| {
                let p = p.expect("every vertex estimated");
                (p.k1 * s - 1.0).abs().max((p.k2 * s - 1.0).abs())
            })
            .fold(0.0, f64::max)
    };
    for method in ["m-estimation", "one-ring"] {
        let e0 = error(&mesh_field(method, &unit), 1.0);
        assert!(e0 < 0.1, "{method}: the unit sphere is estimated ({e0})");
        for s in [1e300, 1e150, 1e-150] {
            let e = error(&mesh_field(method, &scaled(&unit, s)), s);
            assert!(e <= 2.0 * e0, "{method} at {s:e}: {e} against {e0}");
        }
    }
    let e0 = error(&cloud_field(&unit), 1.0);
    let e = error(&cloud_field(&scaled(&unit, 1e300)), 1e300);
    assert!(e <= 2.0 * e0, "cloud at 1e300: {e} against {e0}");
}

/// At `2^-1000` the curvature (`2^1000`) is a double but the Gaussian curvature (`2^2000`) is
/// not: every vertex gets the status `not-finite` and no value, none an infinite one.
#[test]
fn a_gaussian_curvature_beyond_the_doubles_is_not_finite() {
    let m = scaled(&icosphere(2, 1.0).unwrap().mesh, 2f64.powi(-1000));
    for method in ["m-estimation", "one-ring"] {
        let f = mesh_field(method, &m);
        for (v, (p, st)) in f.values.iter().zip(&f.status).enumerate() {
            assert!(
                p.is_none() && *st == Status::NotFinite,
                "{method}: vertex {v}: {st:?}"
            );
        }
    }
}

/// `estimate` on a file at `2^996` (its own rescaling, not the library's `run`): each row is
/// the row of the same sphere at radius `1/2` times the exact factor `2^-997`, written so
/// that it parses back to that double.
#[test]
fn the_command_line_rescales_as_the_library_does() {
    let unit = icosphere(2, 1.0).unwrap().mesh;
    let dir = std::env::temp_dir().join(format!("curvest-extreme-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rows = |name: &str, m: &TriMesh| -> Vec<Vec<String>> {
        let mut off = format!("OFF\n{} {} 0\n", m.vertex_count(), m.face_count());
        for p in &m.positions {
            off += &format!("{:e} {:e} {:e}\n", p.x, p.y, p.z);
        }
        for t in &m.triangles {
            off += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
        }
        let (input, out) = (
            dir.join(format!("{name}.off")),
            dir.join(format!("{name}.csv")),
        );
        std::fs::write(&input, off).unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_curvest"))
            .args([
                "estimate",
                input.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "-q",
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(&out)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    // `{:e}` writes the shortest digits that parse back to the same double, so both files hold
    // exactly the scaled positions.
    let big = rows("big", &scaled(&unit, 2f64.powi(996)));
    let half = rows("half", &scaled(&unit, 0.5));
    assert_eq!(big.len(), half.len());
    for (v, (a, b)) in big.iter().zip(&half).enumerate() {
        for c in 0..2 {
            let (x, y): (f64, f64) = (a[c].parse().unwrap(), b[c].parse().unwrap());
            assert_eq!(x * 2f64.powi(997), y, "vertex {v}, column {c}");
        }
        assert_eq!(a[10], b[10], "vertex {v}: status");
    }
    std::fs::remove_dir_all(&dir).ok();
}
