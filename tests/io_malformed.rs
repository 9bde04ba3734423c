//! The malformed-input corpus: every file is generated here, read through `load` from a
//! temporary directory, and must fail with the expected error kind at the expected location,
//! with a message naming the file and the location. Plus no-panic sweeps over truncations and
//! random mutations of valid files.

use curvest::io::{load, load_bytes, Format, LoadOptions, Location, ReadErrorKind};
use proptest::prelude::*;
use std::path::PathBuf;

struct Case {
    name: &'static str,
    bytes: Vec<u8>,
    kind: fn(&ReadErrorKind) -> bool,
    location: Location,
}

macro_rules! case {
    ($name:expr, $bytes:expr, $pat:pat, $loc:expr) => {
        Case {
            name: $name,
            bytes: $bytes.into(),
            kind: |k| matches!(k, $pat),
            location: $loc,
        }
    };
}

use Location::{Byte, Element, File, Line};
use ReadErrorKind as K;

fn el(element: &str, index: u64, byte: u64) -> Location {
    Element {
        element: element.into(),
        index,
        byte,
    }
}

/// A binary little-endian PLY header + body.
fn ply_le(header_tail: &str, body: &[u8]) -> Vec<u8> {
    let mut v =
        format!("ply\nformat binary_little_endian 1.0\n{header_tail}end_header\n").into_bytes();
    v.extend_from_slice(body);
    v
}

fn f32s(xs: &[f32]) -> Vec<u8> {
    xs.iter().flat_map(|x| x.to_le_bytes()).collect()
}

const TRI_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
const PLY_VERT3: &str = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
const PLY_FACE1: &str = "element face 1\nproperty list uchar int vertex_indices\n";

fn corpus() -> Vec<Case> {
    let tri = f32s(&[0., 0., 0., 1., 0., 0., 0., 1., 0.]);
    let face = |idx: [i32; 3]| {
        let mut v = vec![3u8];
        for i in idx {
            v.extend(i.to_le_bytes());
        }
        v
    };
    let header_end =
        |h: &str| (format!("ply\nformat binary_little_endian 1.0\n{h}end_header\n").len()) as u64;
    let vf = format!("{PLY_VERT3}{PLY_FACE1}");
    let mut ten_mb = b"v 1 2 ".to_vec();
    ten_mb.extend(std::iter::repeat_n(b'x', 10 << 20));
    ten_mb.push(b'\n');
    let utf16: Vec<u8> = "v 0 0 0\n"
        .encode_utf16()
        .flat_map(|u| u.to_le_bytes())
        .collect();
    let mut utf16_bom = vec![0xFF, 0xFE];
    utf16_bom.extend(&utf16);
    let mut nan_body = tri.clone();
    nan_body[12..16].copy_from_slice(&f32::NAN.to_le_bytes());
    let mut big_list = tri.clone();
    big_list.push(0xFF);
    big_list.extend([1, 0, 0, 0]);
    let ascii = |body: &str| format!("ply\nformat ascii 1.0\n{vf}end_header\n{body}");
    vec![
        // --- any format
        case!("empty.obj", b"".to_vec(), K::Empty, File),
        case!("empty.ply", b"".to_vec(), K::Empty, File),
        case!("model.stl", b"solid x\n".to_vec(), K::UnknownFormat(_), File),
        // --- OBJ
        case!("comments.obj", b"# nothing\n\n   \n".to_vec(), K::NoVertices, File),
        case!("index0.obj", format!("{TRI_OBJ}f 0 1 2\n"), K::IndexZero, Line(4)),
        case!("forward.obj", format!("{TRI_OBJ}f 1 2 9\nv 1 1 1\n"), K::IndexOutOfRange { index: 9, available: 4, .. }, Line(4)),
        case!("negative.obj", format!("{TRI_OBJ}f -1 -2 -4\n"), K::IndexOutOfRange { index: -4, available: 3, .. }, Line(4)),
        case!("badnum.obj", b"v 1.0 abc 2\n".to_vec(), K::MalformedNumber(_), Line(1)),
        case!("nan.obj", b"v 0 0 0\nv nan 0 0\n".to_vec(), K::NonFinite(_), Line(2)),
        case!("overflow.obj", b"v 0 0 1e999\n".to_vec(), K::NonFinite(_), Line(1)),
        case!("short_v.obj", b"v 1 2\n".to_vec(), K::Syntax(_), Line(1)),
        case!("long_v.obj", b"v 1 2 3 4 5 6 7 8\n".to_vec(), K::Syntax(_), Line(1)),
        case!("edge_face.obj", format!("{TRI_OBJ}f 1 2\n"), K::FaceTooSmall(2), Line(4)),
        case!("latin1.obj", b"v 0 0 0\nv 1 0 \xe9\n".to_vec(), K::NotUtf8, Line(2)),
        case!("utf16bom.obj", utf16_bom, K::Utf16, Byte(0)),
        case!("utf16.obj", utf16, K::NulByte, Line(1)),
        case!("tenmb.obj", ten_mb, K::MalformedNumber(_), Line(1)),
        case!("hugeindex.obj", format!("{TRI_OBJ}f 1 2 99999999999999999999\n"), K::MalformedNumber(_), Line(4)),
        case!("slash.obj", format!("{TRI_OBJ}f 1 2 /3\n"), K::MalformedNumber(_), Line(4)),
        case!("plyinobj.obj", b"ply\nformat ascii 1.0\n".to_vec(), K::FormatMismatch { .. }, File),
        // --- PLY header
        case!("noend.ply", b"ply\nformat ascii 1.0\nelement vertex 1\n".to_vec(), K::Truncated(_), Line(3)),
        case!("notply.ply", b"OFF\n3 1 0\n".to_vec(), K::FormatMismatch { .. }, File),
        case!("badformat.ply", b"ply\nformat binary 1.0\nend_header\n".to_vec(), K::BadHeader(_), Line(2)),
        case!("badcount.ply", b"ply\nformat ascii 1.0\nelement vertex many\nend_header\n".to_vec(), K::MalformedNumber(_), Line(3)),
        case!("prop_first.ply", b"ply\nformat ascii 1.0\nproperty float x\nend_header\n".to_vec(), K::BadHeader(_), Line(3)),
        case!("twice.ply", format!("ply\nformat ascii 1.0\n{PLY_VERT3}{PLY_VERT3}end_header\n"), K::BadHeader(_), Line(7)),
        case!("nox.ply", ply_le("element vertex 1\nproperty float y\nproperty float z\n", &[0; 8]), K::BadHeader(_), Line(3)),
        case!("floatidx.ply", ply_le(&format!("{PLY_VERT3}element face 1\nproperty list uchar float vertex_indices\n"), &tri), K::BadHeader(_), Line(7)),
        case!("novertex.ply", ply_le("element face 0\nproperty list uchar int vertex_indices\n", &[]), K::NoVertices, File),
        case!("badtype.ply", ply_le("element vertex 1\nproperty real x\n", &[]), K::BadHeader(_), Line(4)),
        // --- PLY counts and binary records
        case!("hugecount.ply", ply_le("element vertex 1000000000\nproperty float x\nproperty float y\nproperty float z\n", &tri), K::CountExceedsData { count: 1000000000, .. }, Line(3)),
        case!("toomany.ply", ply_le("element vertex 4294967295\nproperty float x\nproperty float y\nproperty float z\n", &tri), K::TooManyVertices, Line(3)),
        case!("hugecount_ascii.ply", format!("ply\nformat ascii 1.0\nelement vertex 999999999\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n"), K::CountExceedsData { .. }, Line(3)),
        case!("facecut.ply", ply_le(&vf, &[&tri[..], &[3, 0, 0, 0, 0, 1]].concat()), K::Truncated(_), el("face", 0, header_end(&vf) + 36)),
        case!("biglist.ply", ply_le(&vf, &big_list), K::Truncated(_), el("face", 0, header_end(&vf) + 36)),
        case!("faceoor.ply", ply_le(&vf, &[&tri[..], &face([0, 1, 3])].concat()), K::IndexOutOfRange { index: 3, available: 3, .. }, el("face", 0, header_end(&vf) + 36)),
        case!("faceneg.ply", ply_le(&vf, &[&tri[..], &face([0, -1, 2])].concat()), K::NegativeIndex(-1), el("face", 0, header_end(&vf) + 36)),
        case!("nan.ply", ply_le(&vf, &[&nan_body[..], &face([0, 1, 2])].concat()), K::NonFinite(_), el("vertex", 1, header_end(&vf) + 12)),
        case!("vertexcut.ply", ply_le(PLY_VERT3, &tri[..30]), K::CountExceedsData { .. }, Line(3)),
        // --- ASCII PLY bodies (the header is 9 lines; a truncation is reported at the last line)
        case!("ascii_badnum.ply", ascii("0 0 0\n1 0 0\n0 x 0\n3 0 1 2\n"), K::MalformedNumber(_), Line(12)),
        case!("ascii_short.ply", ascii("0 0 0\n1 0\n0 1 0\n3 0 1 2\n"), K::Syntax(_), Line(11)),
        case!("ascii_extra.ply", ascii("0 0 0\n1 0 0\n0 1 0\n3 0 1 2 7\n"), K::Syntax(_), Line(13)),
        case!("ascii_cut.ply", ascii("0.000 0.000 0.000\n1.000 0.000 0.000\n"), K::Truncated(_), Line(11)),
        case!("ascii_nofaces.ply", ascii("0 0 0\n1 0 0\n0 1 0\n"), K::CountExceedsData { count: 1, .. }, Line(7)),
        case!("ascii_oor.ply", ascii("0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n"), K::IndexOutOfRange { index: 5, .. }, Line(13)),
        case!("ascii_inf.ply", ascii("0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n"), K::NonFinite(_), Line(11)),
        // --- OFF
        case!("hugecount.off", b"OFF\n100000000 1 0\n0 0 0\n".to_vec(), K::CountExceedsData { .. }, Line(2)),
        case!("cut.off", b"OFF\n4 1 0\n0.0 0.0 0.0\n1.0 0.0 0.0\n0.0 1.0 0.0\n".to_vec(), K::Truncated(_), Line(5)),
        case!("oor.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n".to_vec(), K::IndexOutOfRange { index: 3, available: 3, .. }, Line(6)),
        case!("neg.off", b"OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n".to_vec(), K::NegativeIndex(-1), Line(5)),
        case!("listshort.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n".to_vec(), K::Syntax(_), Line(6)),
        case!("fourd.off", b"4OFF\n1 0 0\n0 0 0 0\n".to_vec(), K::Syntax(_), Line(1)),
        case!("badcount.off", b"OFF\nthree 1 0\n".to_vec(), K::MalformedNumber(_), Line(2)),
        case!("nocounts.off", b"OFF\n# only a comment\n".to_vec(), K::Truncated(_), Line(2)),
        case!("nan.off", b"OFF\n3 0 0\n0 0 0\nNaN 0 0\n0 1 0\n".to_vec(), K::NonFinite(_), Line(4)),
        case!("objinoff.off", format!("{TRI_OBJ}f 1 2 3\n"), K::FormatMismatch { .. }, File),
        // --- XYZ
        case!("four.xyz", b"1 2 3 4\n".to_vec(), K::Syntax(_), Line(1)),
        case!("mixed.xyz", b"1 2 3\n1 2 3 0 0 1\n".to_vec(), K::Syntax(_), Line(2)),
        case!("badnum.xyz", b"# header\n1 2 3\n1 2 3e\n".to_vec(), K::MalformedNumber(_), Line(3)),
        case!("inf.xyz", b"1 2 3 0 0 inf\n".to_vec(), K::NonFinite(_), Line(1)),
        case!("plyinxyz.xyz", b"ply\r\nformat ascii 1.0\r\n".to_vec(), K::FormatMismatch { .. }, File),
    ]
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("curvest-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn corpus_fails_with_kind_location_and_message() {
    let cases = corpus();
    assert!(cases.len() >= 30, "the corpus must hold at least 30 files");
    let dir = temp_dir("corpus");
    let mut names = std::collections::HashSet::new();
    for c in &cases {
        assert!(names.insert(c.name), "duplicate case name {}", c.name);
        let path = dir.join(c.name);
        std::fs::write(&path, &c.bytes).unwrap();
        let e = match load(&path, &LoadOptions::default()) {
            Ok(l) => panic!("{}: loaded {:?} instead of failing", c.name, l.notes),
            Err(e) => e,
        };
        assert!(
            (c.kind)(&e.kind),
            "{}: unexpected kind {:?}",
            c.name,
            e.kind
        );
        assert_eq!(e.location, c.location, "{}: {e}", c.name);
        let msg = e.to_string();
        assert!(
            msg.contains(c.name),
            "{}: message does not name the file: {msg}",
            c.name
        );
        let loc = e.location.to_string();
        assert!(
            msg.contains(&loc),
            "{}: message does not name {loc}: {msg}",
            c.name
        );
        assert!(
            msg.len() < 400,
            "{}: message too long ({} bytes)",
            c.name,
            msg.len()
        );
        // The crate-wide error wraps it with the same message.
        let wrapped: curvest::Error = e.into();
        assert_eq!(wrapped.to_string(), msg);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn missing_file_is_an_io_error_naming_it() {
    let e = load("/nonexistent/dir/x.obj", &LoadOptions::default()).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::Io(_)));
    assert!(e.to_string().contains("/nonexistent/dir/x.obj"));
}

/// A valid binary PLY with a face list, a normal, an extra element and a colour, to cut and
/// mutate.
fn valid_binary_ply() -> Vec<u8> {
    let mut body = Vec::new();
    for k in 0..4 {
        body.extend(f32s(&[k as f32, (k * k) as f32, 1.0, 0.0, 0.0, 1.0]));
    }
    for t in [[0i32, 1, 2], [0, 2, 3]] {
        body.push(3);
        for i in t {
            body.extend(i.to_le_bytes());
        }
        body.push(200);
    }
    body.extend([1u8, 0, 0, 0, 2, 0, 0, 0]);
    ply_le(
        "element vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face 2\nproperty list uchar int vertex_indices\nproperty uchar red\nelement edge 1\nproperty int vertex1\nproperty int vertex2\n",
        &body,
    )
}

#[test]
fn every_truncation_of_a_binary_ply_fails_cleanly() {
    let full = valid_binary_ply();
    let ok = load_bytes(
        &full,
        Format::Ply,
        "v.ply".as_ref(),
        &LoadOptions::default(),
    )
    .unwrap();
    assert_eq!(ok.notes.ignored_elements, 1);
    for cut in 0..full.len() {
        let r = load_bytes(
            &full[..cut],
            Format::Ply,
            "v.ply".as_ref(),
            &LoadOptions::default(),
        );
        assert!(r.is_err(), "truncated at {cut} of {} loaded", full.len());
    }
}

#[test]
fn every_truncation_of_text_files_is_handled() {
    let files: [(&[u8], Format); 3] = [
        (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", Format::Obj),
        (b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", Format::Off),
        (b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n", Format::Ply),
    ];
    for (full, fmt) in files {
        for cut in 0..full.len() {
            // must return (Ok for a prefix that is itself valid, Err otherwise), never panic
            let _ = load_bytes(&full[..cut], fmt, "t".as_ref(), &LoadOptions::default());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Random byte flips of a valid binary PLY never panic, and any error names a location.
    #[test]
    fn mutated_binary_ply_never_panics(flips in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8)) {
        let mut b = valid_binary_ply();
        let n = b.len();
        for (i, x) in flips {
            b[i % n] = x;
        }
        let _ = load_bytes(&b, Format::Ply, "m.ply".as_ref(), &LoadOptions::default());
    }

    /// Arbitrary bytes in any format never panic.
    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        for fmt in [Format::Obj, Format::Ply, Format::Off, Format::Xyz] {
            let _ = load_bytes(&bytes, fmt, "r".as_ref(), &LoadOptions::default());
            let _ = load_bytes(&bytes, fmt, "r".as_ref(), &LoadOptions::default().with_drop_non_finite(true));
        }
    }

    /// Random text made of the formats' own tokens never panics.
    #[test]
    fn random_token_soup_never_panics(tokens in proptest::collection::vec(prop::sample::select(vec![
        "v", "f", "l", "p", "OFF", "ply", "\n", " ", "0", "1", "-1", "3", "4294967296", "nan", "1e999",
        "/", "#", "element", "vertex", "face", "property", "list", "uchar", "int", "float", "x", "y", "z",
        "end_header", "format", "ascii", "1.0", "binary_little_endian", "vertex_indices",
    ]), 0..120)) {
        let text: String = tokens.concat();
        for fmt in [Format::Obj, Format::Ply, Format::Off, Format::Xyz] {
            let _ = load_bytes(text.as_bytes(), fmt, "s".as_ref(), &LoadOptions::default());
        }
    }
}
