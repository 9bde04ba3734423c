//! Byte mutations of the small seed files in `fuzz/seeds/` (one per reader), checked with the
//! same invariants as the cargo-fuzz targets (`fuzz/src/lib.rs`, included here): a reader
//! returns a valid shape or an error naming the file, and estimation on a mesh that loads
//! gives a status per vertex and finite values exactly where the status says so. The random
//! stream has a fixed seed, so CI runs the same cases every time; the long runs are the fuzz
//! targets' (docs/robustness.md).

#[path = "../fuzz/src/lib.rs"]
#[allow(dead_code)]
mod checks;

use curvest::io::{Format, Loaded, Shape};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn seed(name: &str) -> Vec<u8> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/seeds")
        .join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

const SEEDS: [(&str, Format); 5] = [
    ("cube.obj", Format::Obj),
    ("tetra.off", Format::Off),
    ("square.ply", Format::Ply),
    ("tetra_binary.ply", Format::Ply),
    ("points.xyz", Format::Xyz),
];

/// One edit of a byte string: overwrite, insert, delete, or repeat a span (at positions taken
/// modulo the current length).
#[derive(Clone, Debug)]
enum Edit {
    Set(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Repeat(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Set(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Delete),
        (any::<usize>(), 1usize..24).prop_map(|(i, n)| Edit::Repeat(i, n)),
    ]
}

fn apply(bytes: &mut Vec<u8>, e: &Edit) {
    let n = bytes.len();
    match *e {
        Edit::Set(i, b) if n > 0 => bytes[i % n] = b,
        Edit::Insert(i, b) => bytes.insert(i % (n + 1), b),
        Edit::Delete(i) if n > 0 => {
            bytes.remove(i % n);
        }
        Edit::Repeat(i, len) if n > 0 => {
            let a = i % n;
            let span: Vec<u8> = bytes[a..(a + len).min(n)].to_vec();
            bytes.splice(a..a, span);
        }
        _ => {}
    }
}

#[test]
fn every_seed_loads_and_estimates() {
    for (name, format) in SEEDS {
        let loaded = checks::check_read(&seed(name), format);
        assert!(loaded.is_some(), "{name} must load");
        if let Some(Loaded {
            shape: Shape::Mesh(m),
            ..
        }) = loaded
        {
            checks::check_mesh(&m);
        }
    }
}

/// Inputs the fuzz targets found crashing, kept as regression tests (docs/robustness.md).
#[test]
fn fuzz_crashers_are_rejected_cleanly() {
    // estimate_mesh, 2026-12-23: vertex and face counts whose sum overflows u64 (the OFF
    // reader added them for its error message).
    let crasher = b"5 000000000000000000000000000000000000000000000018446744073709551615";
    let mut off = b"OFF\n".to_vec();
    off.extend_from_slice(crasher);
    for bytes in [&crasher[..], &off[..]] {
        assert!(checks::check_read(bytes, Format::Off).is_none());
    }
}

proptest! {
    // 1,000 cases of 1 to 5 edits over the five seed files: under a second in the test
    // profile (each case reads a file of a few hundred bytes and estimates a mesh of at most
    // a few dozen vertices).
    #![proptest_config(ProptestConfig {
        cases: 1000,
        rng_seed: RngSeed::Fixed(30),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_seed_files_keep_the_contracts(
        which in 0..SEEDS.len(),
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        let (name, format) = SEEDS[which];
        let mut bytes = seed(name);
        for e in &edits {
            apply(&mut bytes, e);
        }
        if let Some(Loaded { shape: Shape::Mesh(m), .. }) = checks::check_read(&bytes, format) {
            if m.vertex_count() <= checks::MAX_ESTIMATE_VERTICES {
                checks::check_mesh(&m);
            }
        }
    }
}
