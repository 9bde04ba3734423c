//! Degenerate geometry at scale: all vertices coincident, needle and cap triangles, a surface
//! 1e-9 thick folded onto itself, coordinates at 1e+300 and 1e-300, and a fan of 100,000
//! triangles around one vertex. Every method gives each vertex a status, no value it writes
//! is non-finite, a value is missing only where the status says so, and the run stays within
//! a bound of time and memory (this binary counts its peak allocation).
//!
//! The contract is checked by `fuzz/src/lib.rs`'s `check_field`, the fuzz targets' own check.

#[path = "../fuzz/src/lib.rs"]
#[allow(dead_code)]
mod checks;

use curvest::curvature::registry::{create, MethodOptions, METHODS};
use curvest::curvature::Surface;
use curvest::field::{CurvatureField, Status};
use curvest::geometry::orient::orient;
use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, Topology, TriMesh};
use curvest::synthetic::icosphere;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Counts the bytes allocated now and at the peak.
struct Peak;
static NOW: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
unsafe impl GlobalAlloc for Peak {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let now = NOW.fetch_add(l.size(), Ordering::Relaxed) + l.size();
        PEAK.fetch_max(now, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        NOW.fetch_sub(l.size(), Ordering::Relaxed);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if n >= l.size() {
            let now = NOW.fetch_add(n - l.size(), Ordering::Relaxed) + n - l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        } else {
            NOW.fetch_sub(l.size() - n, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, n) }
    }
}
#[global_allocator]
static GLOBAL: Peak = Peak;

/// Runs every method (or those named) on `mesh` after orientation, checks the contract and
/// returns the fields by method name. Tests run one after the other in this binary's single
/// test (see `degenerate_geometry`), so the peak counter is per case.
fn run(mesh: &TriMesh, methods: &[&str]) -> Vec<(&'static str, CurvatureField)> {
    run_with(mesh, methods, &MethodOptions::default())
}

/// [`run`] with the given method options.
fn run_with(
    mesh: &TriMesh,
    methods: &[&str],
    opts: &MethodOptions,
) -> Vec<(&'static str, CurvatureField)> {
    let o = orient(mesh, &Topology::new(mesh));
    let g = MeshGeometry::new(&o.mesh, NormalWeighting::Hybrid);
    let mut out = Vec::new();
    for m in METHODS {
        if !methods.is_empty() && !methods.contains(&m.name) {
            continue;
        }
        let e = create(m.name, opts).unwrap();
        let field = e
            .estimate(Surface::Mesh(&g))
            .unwrap_or_else(|err| panic!("{}: {err}", m.name));
        checks::check_field(&field, mesh.vertex_count());
        out.push((m.name, field));
    }
    out
}

/// A regular grid of `n x n` vertices on the unit square, two triangles per cell.
fn grid(n: u32, z: impl Fn(f64, f64) -> f64) -> TriMesh {
    let mut p = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64);
            p.push(Point3::new(x, y, z(x, y)));
        }
    }
    let mut t = Vec::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i;
            t.push([a, a + 1, a + n + 1]);
            t.push([a, a + n + 1, a + n]);
        }
    }
    TriMesh::new(p, t).unwrap()
}

fn all_coincident() {
    let mut m = grid(8, |_, _| 0.0);
    for p in &mut m.positions {
        *p = Point3::new(1.0, 2.0, 3.0);
    }
    for (name, f) in run(&m, &[]) {
        // No face has area, so no vertex has a normal: no estimate anywhere, and a status
        // saying why.
        for (v, s) in f.status.iter().enumerate() {
            assert!(
                matches!(s, Status::NoNormal | Status::InsufficientNeighbours),
                "{name}: vertex {v} has status {}",
                s.name()
            );
        }
    }
}

/// A paraboloid patch `z = (x^2 + y^2) / 2` whose columns alternate between a width of 1 and
/// of 1e-6 of the spacing (needles: long thin triangles), with every other row's vertices
/// moved onto the segment between its neighbours up to 1e-6 of the spacing (caps: a corner
/// angle near 180 degrees).
fn needles_and_caps() {
    let n = 24u32;
    let h = 1.0 / (n - 1) as f64;
    let mut xs = vec![0.0];
    for i in 1..n {
        xs.push(xs[i as usize - 1] + if i % 2 == 0 { h } else { 1e-6 * h });
    }
    let mut p = Vec::new();
    for j in 0..n {
        for (i, &x) in xs.iter().enumerate() {
            let mut y = j as f64 * h;
            if j % 2 == 1 && i % 2 == 0 {
                // a cap: this vertex sits almost on the line of its row neighbours
                y += 1e-6 * h;
            }
            p.push(Point3::new(x, y, 0.5 * (x * x + y * y)));
        }
    }
    let mut t = Vec::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i;
            t.push([a, a + 1, a + n + 1]);
            t.push([a, a + n + 1, a + n]);
        }
    }
    let m = TriMesh::new(p, t).unwrap();
    for (name, f) in run(&m, &[]) {
        let estimated = f.values.iter().filter(|v| v.is_some()).count();
        // Every vertex is on a smooth surface with neighbours on both sides: the robust fit,
        // which works from the support ball and not from the triangles, estimates most of
        // them (the others say why they cannot).
        if name == "m-estimation" {
            assert!(estimated * 2 > m.vertex_count(), "{name}: {estimated}");
        }
    }
}

/// A unit square slab 1e-9 thick: a bottom and a top sheet 1e-9 apart, joined by a strip of
/// side faces 1e-9 high, so the surface is closed, encloses a volume of 1e-9, and each sheet
/// lies within 1e-9 of the other's support.
fn folded_thin_sheet() {
    let n = 10u32;
    let bottom = grid(n, |_, _| 0.0);
    let nn = n * n;
    let mut p = bottom.positions.clone();
    p.extend(
        bottom
            .positions
            .iter()
            .map(|q| q + curvest::geometry::Vec3::new(0.0, 0.0, 1e-9)),
    );
    // bottom faces turned to face -z, top faces +z
    let mut t: Vec<[u32; 3]> = bottom
        .triangles
        .iter()
        .map(|&[a, b, c]| [a, c, b])
        .collect();
    t.extend(bottom.triangles.iter().map(|tri| tri.map(|v| v + nn)));
    // the border loop, counter-clockwise seen from +z, and a side quad per border edge
    let mut border = Vec::new();
    border.extend(0..n);
    border.extend((1..n).map(|j| j * n + n - 1));
    border.extend((0..n - 1).rev().map(|i| (n - 1) * n + i));
    border.extend((1..n - 1).rev().map(|j| j * n));
    for k in 0..border.len() {
        let (u, w) = (border[k], border[(k + 1) % border.len()]);
        t.push([u, w, w + nn]);
        t.push([u, w + nn, u + nn]);
    }
    let m = TriMesh::new(p, t).unwrap();
    let o = orient(&m, &Topology::new(&m));
    assert_eq!(o.report.components, 1);
    assert_eq!(o.report.closed_components, 1);
    assert_eq!(o.report.non_orientable_components, 0);
    // outward: the top sheet's first face points up, the bottom's down
    let top = bottom.triangles.len();
    assert!(o.mesh.face_cross(top).z > 0.0 && o.mesh.face_cross(0).z < 0.0);
    run(&m, &[]);
}

/// The unit icosphere scaled by `s`: curvature is `1 / s` (DESIGN.md §1), which is finite at
/// `s = 1e+300` and `1e-300`, though the face areas (`s^2`) are not.
fn extreme_scale(s: f64) {
    let mut m = icosphere(2, 1.0).unwrap().mesh;
    for p in &mut m.positions {
        *p = Point3::from(p.coords * s);
    }
    for (name, f) in run(&m, &[]) {
        let missing = f.missing_counts();
        eprintln!("  scale {s:e}, {name}: without an estimate {missing:?}");
        for (v, (p, st)) in f.values.iter().zip(&f.status).enumerate() {
            // Either the curvature of the scaled sphere, to the accuracy of the method on the
            // level-2 icosphere (the worst baseline errs by tens of percent there, so 0.5 only
            // rules out a wrong power of s), or no estimate with the status no-normal.
            match p {
                Some(p) => assert!(
                    (p.mean() * s - 1.0).abs() < 0.5,
                    "{name} at scale {s:e}: vertex {v}: H = {:e}",
                    p.mean()
                ),
                // The face cross products overflow (1e+300) or underflow (1e-300), so no
                // face has a usable area and the vertex has no normal.
                None => assert_eq!(*st, Status::NoNormal, "{name}: vertex {v}"),
            }
        }
    }
}

/// One vertex with `n` triangles around it: a cone of `n` rim vertices, apex at height 0.3.
fn fan(n: u32) {
    let mut p = vec![Point3::new(0.0, 0.0, 0.3)];
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        p.push(Point3::new(a.cos(), a.sin(), 0.0));
    }
    let t: Vec<[u32; 3]> = (0..n).map(|i| [0, 1 + i, 1 + (i + 1) % n]).collect();
    let m = TriMesh::new(p, t).unwrap();
    // The thesis's fixed support: the adaptive default's larger gathering radius is still
    // quadratic in the hub's valence (it did not finish a 100,000-valence fan within 12 CPU
    // minutes in a debug build, 2026-12-23; issue 30 stays open on it).
    let fixed = MethodOptions {
        support_kind: curvest::curvature::SupportKind::Fixed,
        ..MethodOptions::default()
    };
    run_with(&m, &["m-estimation", "one-ring"], &fixed);
}

/// Time and memory bounds per case: far above what a linear pass over these small meshes
/// needs (milliseconds, megabytes), far below what a pass quadratic in the fan's valence
/// would take (1e10 steps; 1e10 bytes).
const TIME: Duration = Duration::from_secs(60);
const MEMORY: usize = 1 << 30;

fn bounded(name: &str, f: impl FnOnce()) {
    let base = NOW.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let t = Instant::now();
    f();
    let (elapsed, peak) = (t.elapsed(), PEAK.load(Ordering::Relaxed) - base);
    eprintln!(
        "{name}: {:.2} s, peak {} MB",
        elapsed.as_secs_f64(),
        peak >> 20
    );
    assert!(elapsed < TIME, "{name}: {elapsed:?}");
    assert!(peak < MEMORY, "{name}: peak {peak} bytes");
}

/// One test, so that the cases run one after another and the peak counter is each case's.
#[test]
fn degenerate_geometry() {
    bounded("all vertices coincident", all_coincident);
    bounded("needles and caps", needles_and_caps);
    bounded("folded sheet 1e-9 thick", folded_thin_sheet);
    bounded("coordinates at 1e+300", || extreme_scale(1e300));
    bounded("coordinates at 1e-300", || extreme_scale(1e-300));
    bounded("100,000-valence fan", || fan(100_000));
}
