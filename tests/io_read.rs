//! Readers: numbering (row i is the file's i-th vertex), every format and encoding, clouds,
//! polygons, the drop-non-finite option, and writer round trips.

use curvest::field::{Column, CurvatureDerivative, CurvatureField, PrincipalCurvatures, Status};
use curvest::geometry::{Point3, PointCloud, TriMesh, Vec3};
use curvest::io::{
    load, load_bytes, write_csv, write_ply, Format, LoadOptions, Loaded, PlyEncoding, PlyGeometry,
    Shape,
};
use proptest::prelude::*;

fn read(bytes: &[u8], fmt: Format) -> Loaded {
    load_bytes(bytes, fmt, "test".as_ref(), &LoadOptions::default()).unwrap()
}

fn mesh(l: &Loaded) -> &TriMesh {
    match &l.shape {
        Shape::Mesh(m) => m,
        Shape::Cloud(_) => panic!("expected a mesh"),
    }
}

fn p(x: f64, y: f64, z: f64) -> Point3 {
    Point3::new(x, y, z)
}

/// Two groups share vertices 2 and 3; vertex 5 (1-based 6) is unused; faces are listed in an
/// order that is not the order of first use; `l` and `p` statements reference vertices.
const GROUPED_OBJ: &str = "\
# two groups sharing an edge
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 2 0 0
v 9 9 9
v 2 1 0
o first
g a
f 4 1 3
f -7 2 3
g b
usemtl m
f 2/1 5/2/3 7//1 3
l 1 6
p 6
";

#[test]
fn obj_keeps_the_file_numbering() {
    let l = read(GROUPED_OBJ.as_bytes(), Format::Obj);
    let m = mesh(&l);
    assert_eq!(m.vertex_count(), 7, "unreferenced vertex 6 must stay");
    assert_eq!(m.positions[5], p(9., 9., 9.));
    assert_eq!(m.positions[6], p(2., 1., 0.));
    // `f -7 2 3` after 7 vertices: -7 is vertex 0.
    assert_eq!(
        m.triangles,
        vec![[3, 0, 2], [0, 1, 2], [1, 4, 6], [1, 6, 2]],
        "shared vertices stay one vertex across groups; the quad is fanned from its first corner"
    );
    assert_eq!((l.notes.polygons, l.notes.polygon_triangles), (1, 2));
    assert_eq!(l.notes.ignored_elements, 2, "`l` and `p` are not faces");
}

/// The reason the OBJ reader is our own: tobj with any of its options does not give the file's
/// numbering. If tobj ever does, this test says so.
#[test]
fn tobj_renumbers_which_is_why_we_do_not_use_it() {
    for single_index in [false, true] {
        let opts = tobj::LoadOptions {
            single_index,
            triangulate: true,
            ignore_points: true,
            ignore_lines: true,
        };
        let (models, _) = tobj::load_obj_buf(
            &mut std::io::Cursor::new(GROUPED_OBJ.as_bytes()),
            &opts,
            |_| Ok(Default::default()),
        )
        .unwrap();
        let total: usize = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
        let first = &models[0].mesh;
        // tobj drops the unused vertex, or duplicates shared ones, or reorders by first use.
        let keeps = total == 7
            && models.len() == 1
            && first.positions[..3] == [0.0, 0.0, 0.0]
            && first.positions[15..18] == [9.0, 9.0, 9.0];
        assert!(
            !keeps,
            "tobj kept the numbering with single_index={single_index}"
        );
    }
}

#[test]
fn obj_forward_references_and_negative_indices() {
    let l = read(
        b"f 1 2 3\nv 0 0 0\nv 1 0 0 1.0\nv 0 1 0 0.5 0.5 0.5\nf -3 -2 -1\n",
        Format::Obj,
    );
    assert_eq!(mesh(&l).triangles, vec![[0, 1, 2], [0, 1, 2]]);
    assert_eq!(
        mesh(&l).positions[2],
        p(0., 1., 0.),
        "w and colours are read past"
    );
}

#[test]
fn obj_without_faces_is_a_cloud() {
    let l = read(b"v 0 0 0\nv 1 0 0\nl 1 2\n", Format::Obj);
    assert_eq!(
        l.shape,
        Shape::Cloud(PointCloud {
            positions: vec![p(0., 0., 0.), p(1., 0., 0.)],
            normals: None
        })
    );
}

/// The same mesh (a quad as one polygon, an unused vertex, normals, an extra property and an
/// extra element) in ASCII, binary little endian and binary big endian PLY.
fn ply_variants() -> Vec<Vec<u8>> {
    let header = |fmt: &str| {
        format!(
            "ply\nformat {fmt} 1.0\ncomment test\nobj_info x\nelement vertex 5\nproperty double x\nproperty float y\nproperty short z\nproperty uchar quality\nproperty float nx\nproperty float ny\nproperty float nz\nelement face 2\nproperty uchar flags\nproperty list uint int vertex_index\nelement material 1\nproperty list uchar uchar name\nend_header\n"
        )
    };
    let verts: [(f64, f32, i16); 5] = [
        (0.0, 0.0, 0),
        (1.5, 0.0, 0),
        (1.5, 2.0, 0),
        (0.0, 2.0, -3),
        (0.1, 0.2, 7),
    ];
    let faces: [&[i32]; 2] = [&[0, 1, 2, 3], &[0, 2, 4]];
    let mut ascii = header("ascii");
    for (x, y, z) in verts {
        ascii += &format!("{x} {y} {z} 7 0 0 1\n");
    }
    for f in faces {
        ascii += &format!(
            "9 {} {}\n",
            f.len(),
            f.iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    ascii += "2 65 66\n";
    let mut out = vec![ascii.into_bytes()];
    for big in [false, true] {
        let mut b = header(if big {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        })
        .into_bytes();
        macro_rules! put {
            ($v:expr) => {
                if big {
                    b.extend($v.to_be_bytes())
                } else {
                    b.extend($v.to_le_bytes())
                }
            };
        }
        for (x, y, z) in verts {
            put!(x);
            put!(y);
            put!(z);
            b.push(7);
            put!(0f32);
            put!(0f32);
            put!(1f32);
        }
        for f in faces {
            b.push(9);
            put!(f.len() as u32);
            for &i in f {
                put!(i);
            }
        }
        b.extend([2, 65, 66]);
        out.push(b);
    }
    out
}

#[test]
fn ply_ascii_and_both_binary_encodings_agree() {
    let loaded: Vec<Loaded> = ply_variants()
        .iter()
        .map(|b| read(b, Format::Ply))
        .collect();
    let m = mesh(&loaded[0]);
    assert_eq!(m.positions[3], p(0.0, 2.0, -3.0));
    assert_eq!(m.positions[4], p(0.1, 0.2f32 as f64, 7.0));
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 2, 4]]);
    assert_eq!(loaded[0].notes.polygons, 1);
    assert_eq!(loaded[0].notes.ignored_elements, 1);
    assert_eq!(loaded[0].mesh_normals.as_ref().unwrap()[2], Vec3::z());
    for l in &loaded[1..] {
        assert_eq!(l, &loaded[0]);
    }
}

#[test]
fn ply_cloud_keeps_normals_and_crlf_header() {
    let mut b = b"ply\r\nformat binary_little_endian 1.0\r\nelement vertex 2\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nproperty float nx\r\nproperty float ny\r\nproperty float nz\r\nend_header\r\n".to_vec();
    for v in [[1f32, 2., 3., 0., 1., 0.], [4., 5., 6., 1., 0., 0.]] {
        for x in v {
            b.extend(x.to_le_bytes());
        }
    }
    let l = read(&b, Format::Ply);
    let Shape::Cloud(c) = l.shape else { panic!() };
    assert_eq!(c.positions, vec![p(1., 2., 3.), p(4., 5., 6.)]);
    assert_eq!(c.normals, Some(vec![Vec3::y(), Vec3::x()]));
}

#[test]
fn off_comments_colours_normals_and_headerless() {
    let coff = b"COFF # coloured\n# a comment line\n\n4 2 5\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255 # red\n1 1 0 0 0 255 255\n0 1 0 9 9 9 9\n4 0 1 2 3 0.5 0.5 0.5 1\n3 0 2 3 1 2 3\n";
    let l = read(coff, Format::Off);
    let m = mesh(&l);
    assert_eq!(m.positions[2], p(1., 1., 0.));
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
    assert_eq!(l.notes.polygons, 1);

    let noff = b"NOFF 2 0 0\n0 0 0 0 0 1\n1 0 0 0 1 0\n";
    let Shape::Cloud(c) = read(noff, Format::Off).shape else {
        panic!()
    };
    assert_eq!(c.normals, Some(vec![Vec3::z(), Vec3::y()]));

    let bare = b"3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 2 1 0\n";
    assert_eq!(mesh(&read(bare, Format::Off)).triangles, vec![[2, 1, 0]]);
}

#[test]
fn xyz_three_and_six_columns() {
    let Shape::Cloud(c) = read(b"# pts\n1 2 3\n\n4,5,6\n", Format::Xyz).shape else {
        panic!()
    };
    assert_eq!((c.positions.len(), c.normals.is_none()), (2, true));
    assert_eq!(c.positions[1], p(4., 5., 6.));
    let Shape::Cloud(c) = read(b"1 2 3 0 0 1\r\n4 5 6 1 0 0\r\n", Format::Xyz).shape else {
        panic!()
    };
    assert_eq!(c.normals, Some(vec![Vec3::z(), Vec3::x()]));
}

#[test]
fn drop_non_finite_removes_vertices_and_their_faces() {
    let obj = b"v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 1 0\nv 1 1 inf\nf 1 2 4\nf 1 3 4\nf 2 5 4\n";
    let opts = LoadOptions::default().with_drop_non_finite(true);
    let l = load_bytes(obj, Format::Obj, "d.obj".as_ref(), &opts).unwrap();
    let m = mesh(&l);
    assert_eq!(
        m.positions,
        vec![p(0., 0., 0.), p(1., 0., 0.), p(0., 1., 0.)]
    );
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
    assert_eq!((l.notes.dropped_vertices, l.notes.dropped_faces), (2, 2));
    assert_eq!(l.notes.kept_vertices, Some(vec![0, 1, 3]));
    assert!(l.notes.to_string().contains("dropped 2 vertices"));
    // Without the option it is an error at the vertex's line.
    let e = load_bytes(obj, Format::Obj, "d.obj".as_ref(), &LoadOptions::default()).unwrap_err();
    assert_eq!(e.location, curvest::io::Location::Line(3));
}

#[test]
fn load_by_extension_and_mismatch() {
    let dir = std::env::temp_dir().join(format!("curvest-ext-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("Tri.OBJ");
    std::fs::write(&f, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let l = load(&f, &LoadOptions::default()).unwrap();
    assert_eq!((l.format, mesh(&l).face_count()), (Format::Obj, 1));
    let g = dir.join("tri.off");
    std::fs::write(&g, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let e = load(&g, &LoadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("extension says OFF"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

fn sample_field(n: usize) -> CurvatureField {
    let results = (0..n)
        .map(|i| {
            if i % 3 == 2 {
                Err(Status::NoNormal)
            } else {
                let x = (i as f64 * 0.37).sin();
                Ok(PrincipalCurvatures {
                    k1: 1.0 / 3.0 + x,
                    k2: -x * 1e-7,
                    d1: Vec3::new(0.6, 0.8, 0.0),
                    d2: Vec3::new(-0.8, 0.6, 0.0),
                })
            }
        })
        .collect();
    let mut f = CurvatureField::from_results(results);
    f.derivatives = Some(
        (0..n)
            .map(|i| {
                (i % 2 == 0).then_some(CurvatureDerivative {
                    c: [1e-20, 2.5, -3.0, 1e300],
                })
            })
            .collect(),
    );
    f.diagnostics.push(Column {
        name: "iterations".into(),
        length_power: 0,
        values: (0..n).map(|i| (i != 1).then_some(i as f64)).collect(),
    });
    f.diagnostics.push(Column {
        name: "bad value".into(),
        length_power: 0,
        values: vec![Some(f64::NAN); n],
    });
    f
}

#[test]
fn ply_writer_round_trips_geometry_in_both_encodings() {
    let m = TriMesh::new(
        vec![
            p(0.1, 0.2, 0.3),
            p(1.0 / 3.0, 0.0, 1e-300),
            p(0.0, 1.0, -2.5),
            p(7.0, 7.0, 7.0),
        ],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let field = sample_field(4);
    for enc in [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian] {
        let mut out = Vec::new();
        write_ply(&mut out, &PlyGeometry::mesh(&m), Some(&field), enc).unwrap();
        let head = String::from_utf8_lossy(&out[..out.len().min(1200)]).to_string();
        for prop in [
            "float k1",
            "float dk_222",
            "float iterations",
            "float bad_value",
            "uchar estimated",
            "uchar status",
            "comment status 0 ok 1 insufficient-neighbours 2 no-normal",
            "uchar red",
        ] {
            assert!(head.contains(prop), "{prop} missing in {head}");
        }
        let back = read(&out, Format::Ply);
        assert_eq!(
            mesh(&back),
            &m,
            "{enc:?}: positions must round-trip bit for bit"
        );
    }
    // A cloud with normals.
    let c = PointCloud::new(vec![p(1., 2., 3.)], Some(vec![Vec3::z()])).unwrap();
    let mut out = Vec::new();
    write_ply(&mut out, &PlyGeometry::cloud(&c), None, PlyEncoding::Ascii).unwrap();
    assert_eq!(read(&out, Format::Ply).shape, Shape::Cloud(c));
}

#[test]
fn csv_contract_header_rows_and_empty_fields() {
    let field = sample_field(3);
    let mut out = Vec::new();
    write_csv(&mut out, &field).unwrap();
    let text = String::from_utf8(out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "k1,k2,mean,gauss,d1x,d1y,d1z,d2x,d2y,d2z,dk_111,dk_112,dk_122,dk_222,status,iterations,bad value"
    );
    assert_eq!(lines.len(), 4, "one row per vertex");
    for l in &lines[1..] {
        assert_eq!(l.split(',').count(), 17);
        assert!(!l.contains("NaN") && !l.contains("inf"));
    }
    // row 2 (index 1): estimated, no derivative, missing iterations, NaN written empty
    let r1: Vec<&str> = lines[2].split(',').collect();
    assert_eq!(&r1[10..], &["", "", "", "", "ok", "", ""]);
    // row 3 (index 2): no estimate
    let r2: Vec<&str> = lines[3].split(',').collect();
    assert!(r2[..10].iter().all(|s| s.is_empty()));
    assert_eq!(r2[10..14], ["1e-20", "2.5", "-3", "1e300"]);
    assert_eq!(
        r2[14], "no-normal",
        "the status says why the fields are empty"
    );
    assert_eq!(r2[15], "2");
    // values round-trip exactly
    let r0: Vec<f64> = lines[1]
        .split(',')
        .take(4)
        .map(|s| s.parse().unwrap())
        .collect();
    let p0 = field.values[0].unwrap();
    assert_eq!(r0, vec![p0.k1, p0.k2, p0.mean(), p0.gauss()]);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Every finite f64 written to CSV parses back to the same bits.
    #[test]
    fn csv_numbers_round_trip(bits in proptest::collection::vec(any::<u64>(), 4)) {
        let v: Vec<f64> = bits.iter().map(|&b| f64::from_bits(b)).map(|x| if x.is_finite() { x } else { 0.5 }).collect();
        let field = CurvatureField::from_results(vec![Ok(PrincipalCurvatures { k1: v[0], k2: v[1], d1: Vec3::new(v[2], 0.0, 0.0), d2: Vec3::new(0.0, v[3], 0.0) })]);
        let mut out = Vec::new();
        write_csv(&mut out, &field).unwrap();
        let text = String::from_utf8(out).unwrap();
        let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        let parsed = |i: usize| row[i].parse::<f64>().unwrap().to_bits();
        if field.values[0].is_some() {
            prop_assert_eq!(parsed(0), v[0].to_bits());
            prop_assert_eq!(parsed(1), v[1].to_bits());
            prop_assert_eq!(parsed(4), v[2].to_bits());
            prop_assert_eq!(parsed(8), v[3].to_bits());
        }
    }

    /// Any mesh written as binary or ASCII PLY reads back identical (order and bits).
    #[test]
    fn ply_mesh_round_trip(coords in proptest::collection::vec(-1e6f64..1e6, 9..60), seed in any::<u64>()) {
        let n = coords.len() / 3;
        let positions: Vec<Point3> = (0..n).map(|i| p(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2])).collect();
        let triangles: Vec<[u32; 3]> = (0..n as u64).map(|k| {
            let h = |j: u64| ((seed ^ (k * 3 + j)).wrapping_mul(0x9E3779B97F4A7C15) >> 33) as u32 % n as u32;
            [h(0), h(1), h(2)]
        }).collect();
        let m = TriMesh::new(positions, triangles).unwrap();
        for enc in [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian] {
            let mut out = Vec::new();
            write_ply(&mut out, &PlyGeometry::mesh(&m), None, enc).unwrap();
            let back = read(&out, Format::Ply);
            prop_assert_eq!(mesh(&back), &m);
        }
    }
}
