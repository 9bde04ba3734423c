//! Accuracy of the six baselines on analytic surfaces (sphere, cylinder, torus, monkey saddle,
//! helicoid), with tolerances from each method's known order of accuracy.
//!
//! Unless stated otherwise the meshes carry their analytic normals, so that the tests measure
//! the method's own discretisation error and not the normals' (the normals are shared by every
//! method in a comparison, thesis ch. 6).

mod common;

use common::*;
use curvest::curvature::baselines::{
    CubicFit, IntegralInvariant, Meyer, NormalCycle, NormalSections, Radius, Rusinkiewicz,
};
use curvest::curvature::{CurvatureEstimator, Surface};
use curvest::field::{CurvatureField, Status};
use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, TriMesh};
use curvest::synthetic::{
    icosphere, regular_grid, within_rings, Cylinder, Helicoid, MonkeySaddle, SyntheticMesh, Torus,
};

fn estimate(e: &dyn CurvatureEstimator, m: &SyntheticMesh) -> CurvatureField {
    let g = MeshGeometry::with_normals(&m.mesh, m.normals.clone()).unwrap();
    e.estimate(Surface::Mesh(&g)).unwrap()
}

type Build<'a> = Box<dyn Fn(usize) -> SyntheticMesh + 'a>;

/// The regular-grid cases of the convergence tests, at three resolutions each (`k = 0, 1, 2`
/// doubles the counts): torus (c = 2, a = 1), monkey saddle on [-1, 1]^2, helicoid (c = 0.5).
fn regular_cases<'a>(
    torus: &'a Torus,
    sad: &'a MonkeySaddle,
    hel: &'a Helicoid,
) -> Vec<(&'static str, Build<'a>)> {
    vec![
        (
            "torus",
            Box::new(move |k| regular_grid(torus, 24 << k, 12 << k).unwrap()),
        ),
        (
            "monkey-saddle",
            Box::new(move |k| regular_grid(sad, 16 << k, 16 << k).unwrap()),
        ),
        (
            "helicoid",
            Box::new(move |k| regular_grid(hel, 8 << k, 16 << k).unwrap()),
        ),
    ]
}

/// Asserts that the RMS errors of k1 and k2 fall with order at least `order` in h.
fn assert_converges(e: &dyn CurvatureEstimator, name: &str, build: &Build, order: f64) {
    let (mut hs, mut e1, mut e2) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..3 {
        let m = build(k);
        let err = errors(&m, &estimate(e, &m));
        assert_eq!(
            err.missing,
            0,
            "{} on {name}: unestimated vertices",
            e.name()
        );
        hs.push(m.mesh.mean_edge_length());
        e1.push(err.k1);
        e2.push(err.k2);
    }
    for (label, err) in [("k1", &e1), ("k2", &e2)] {
        if err.iter().all(|&x| x < 1e-10) {
            continue; // exact up to rounding
        }
        assert!(
            err[1] < err[0] && err[2] < err[1],
            "{} on {name} {label}: errors {err:?} not decreasing",
            e.name()
        );
        let s = loglog_slope(&hs, err);
        assert!(
            s >= order,
            "{} on {name} {label}: slope {s:.3} < {order}, errors {err:?}, h {hs:?}",
            e.name()
        );
    }
}

/// Second-order methods on regular grids: Rusinkiewicz, Meyer, the one-ring normal cycle and
/// the cubic fit.
///
/// Why order 2: on a regular (translation-invariant, centrally symmetric) stencil the O(h)
/// error terms of each of these discretisations are odd in the edge vectors and cancel between
/// opposite neighbours, leaving O(h^2) terms whose constants are bounded by the third and
/// fourth derivatives of the surface (Rusinkiewicz 2004 §5 and Meyer et al. 2003 §6 report the
/// same; the cubic fit's truncation is the quartic term, O(h^2) in the second derivatives).
/// Over the three resolutions h halves twice; we require a log-log slope of at least 1.7 (15%
/// allowance for the higher-order terms at the coarsest level, where h is about a fifth of the
/// smallest radius of curvature) and a decrease at each step.
#[test]
fn second_order_methods_converge_quadratically_on_regular_grids() {
    let (torus, sad, hel) = (
        Torus::default(),
        MonkeySaddle::default(),
        Helicoid::default(),
    );
    let methods: Vec<Box<dyn CurvatureEstimator>> = vec![
        Box::new(Rusinkiewicz::default()),
        Box::new(Meyer::default()),
        Box::new(NormalCycle::default()),
        Box::new(CubicFit::default()),
    ];
    for e in &methods {
        for (name, build) in regular_cases(&torus, &sad, &hel) {
            assert_converges(e.as_ref(), name, &build, 1.7);
        }
    }
}

/// On the icosphere (valence 5 and 6, near-equilateral but not translation-invariant) Meyer's
/// operators and the cubic fit still converge with order 2 (Meyer et al. 2003 §6: the
/// cotangent formula converges quadratically where the one-rings are nearly symmetric;
/// Goldfeather and Interrante's fit truncates at the quartic term), and Rusinkiewicz's fit is
/// exact with exact normals: every face sees `dn = e / R`, so `II = I / R` on every face.
#[test]
fn sphere_rusinkiewicz_exact_meyer_and_cubic_quadratic() {
    for level in 2..=4 {
        let m = icosphere(level, 2.0).unwrap();
        let err = errors(&m, &estimate(&Rusinkiewicz::default(), &m));
        // rounding: normal differences of size h / R formed from unit vectors, divided by h:
        // relative error about 1e-16 / (h / R) ~ 1e-14 at level 4
        assert!(err.k1 < 1e-12 && err.k2 < 1e-12, "level {level}: {err:?}");
    }
    let build: Build = Box::new(|k| icosphere(k as u32 + 2, 2.0).unwrap());
    assert_converges(&Meyer::default(), "icosphere", &build, 1.7);
    assert_converges(&CubicFit::default(), "icosphere", &build, 1.7);
}

/// Rusinkiewicz's per-face fit on a regular cylinder of radius r gives exactly 1/r and 0 at
/// every resolution (trimesh2 2.13's `ldltdc` bug gives 1.857/r here).
///
/// Why exact: each face of the regular grid contains a horizontal chord and the axis
/// direction; with radial normals the normal difference along any edge e is `P e / r`, `P` the
/// projection onto the horizontal plane, so the six equations of the face are consistent and
/// their least-squares solution is the exact tensor (1/r along the chord, 0 along the axis).
/// Rotating a face frame onto a vertex normal is a rotation about the axis, which keeps it.
/// The vertex normals are radial for the analytic normals, and for the computed (area or Max)
/// normals at interior vertices, whose faces come in centrally symmetric pairs with horizontal
/// normals (boundary vertices have all their faces on one side, so their computed normals are
/// not radial, and the faces that touch them are skipped with them). Tolerance: rounding,
/// 1e-12 relative.
#[test]
fn rusinkiewicz_regular_cylinder_gives_one_over_r() {
    for &(r, nu, nv) in &[(1.0, 24, 8), (0.25, 7, 3), (3.0, 96, 40), (1.0, 200, 4)] {
        let cyl = Cylinder {
            radius: r,
            height: 2.0 * r,
        };
        let m = regular_grid(&cyl, nu, nv).unwrap();
        let f = estimate(&Rusinkiewicz::default(), &m);
        for p in f.values.iter().map(|v| v.unwrap()) {
            assert!(
                (p.k1 * r - 1.0).abs() < 1e-12,
                "r = {r}, {nu}x{nv}: k1 r = {}",
                p.k1 * r
            );
            assert!((p.k2 * r).abs() < 1e-12);
        }
        for w in [NormalWeighting::Area, NormalWeighting::Max] {
            let g = MeshGeometry::new(&m.mesh, w);
            let f = Rusinkiewicz::default().estimate(Surface::Mesh(&g)).unwrap();
            // boundary normals are not radial (their faces are all on one side), which spoils
            // the faces touching the boundary: skip the boundary's one-ring too
            let near = within_rings(&g.topology, &g.topology.boundary_vertex, 1);
            for (v, p) in f.values.iter().enumerate() {
                if near[v] {
                    continue;
                }
                let p = p.unwrap();
                assert!(
                    (p.k1 * r - 1.0).abs() < 1e-12,
                    "{}: k1 r = {}",
                    w.name(),
                    p.k1 * r
                );
                assert!((p.k2 * r).abs() < 1e-12);
            }
        }
    }
}

/// Rusinkiewicz's curvature derivatives (§4) on the torus: the per-face fit of tensor
/// differences is a first difference of the (second-order accurate) vertex tensors, so its
/// error is O(h) in general and O(h^2) on the regular grid's symmetric stencil. We require the
/// relative RMS error (relative to max |C|) to decrease at every refinement and to fall with a
/// log-log slope of at least 0.9 (first order with a 10% allowance), and to be below 10% at
/// 96x48 (h ~ 0.13 around the outer ring, where |C| is largest; a first-order error c h |C'| / |C|
/// with c ~ 1/2 and |C'| / |C| ~ 1 gives ~ 7%).
#[test]
fn rusinkiewicz_derivatives_converge_on_torus() {
    let est = Rusinkiewicz::default().with_derivatives(true);
    let (mut hs, mut errs) = (Vec::new(), Vec::new());
    for k in 0..3 {
        let m = regular_grid(&Torus::default(), 24 << k, 12 << k).unwrap();
        let f = estimate(&est, &m);
        hs.push(m.mesh.mean_edge_length());
        errs.push(derivative_error(&m, &f));
    }
    assert!(errs[1] < errs[0] && errs[2] < errs[1], "{errs:?}");
    let s = loglog_slope(&hs, &errs);
    assert!(s >= 0.9, "slope {s}, {errs:?}");
    assert!(errs[2] < 0.1, "{errs:?}");
}

/// Meyer et al. on the regular cylinder: every face is a right triangle with a horizontal chord
/// c and a vertical edge h. The diagonals' opposite angles are right (cot = 0); the two vertical
/// edges cancel (opposite vectors, equal weights); each chord edge has cot = h / c in both of
/// its faces and the two chords sum to 2 r (1 - cos(Delta)) = c^2 / r radially, so
/// `sum (cot + cot)(x_i - x_j) = (2h / c)(c^2 / r) = 2 h c / r` radially, and the mixed area is
/// the Voronoi cell h c: |K| = 1 / r = 2H exactly. The angle defect is 0 (the six angles of a
/// developable grid sum to 2 pi). Hence k1 = 1/r and k2 = 0 up to rounding.
/// (Directions: see below.)
#[test]
fn meyer_regular_cylinder_is_exact() {
    let m = regular_grid(&Cylinder::default(), 48, 16).unwrap();
    let f = estimate(&Meyer::default(), &m);
    let err = errors(&m, &f);
    assert!(err.k1 < 1e-12 && err.k2 < 1e-12, "{err:?}");
    // directions: the diagonals have zero weight, the chords (normal curvature > 0) and the
    // vertical edges (0) project exactly onto the circumferential and axis directions, so the
    // (rank-deficient, minimum-norm) direction fit puts d2 on the axis exactly
    for (p, s) in f.values.iter().zip(&f.status) {
        assert_eq!(*s, Status::Ok);
        assert!(p.unwrap().d2.z.abs() > 1.0 - 1e-12, "{p:?}");
    }
}

/// Meyer et al.'s direction fit (their §5) on the torus: where |k1 - k2| is large (everywhere
/// on this torus: k1 = 1 and k2 = cos v / (2 + cos v) in [-1, 1/3]), d1 must be the tube
/// direction within an angle
/// that falls with h; at 48x24 the normal curvatures of the edges carry a relative error O(h^2)
/// (~ 2% here), so the angle error, the error of k over the gap k1 - k2 >= 2/3, is below 0.05
/// rad.
#[test]
fn meyer_directions_follow_the_tube() {
    let m = regular_grid(&Torus::default(), 48, 24).unwrap();
    let f = estimate(&Meyer::default(), &m);
    for (p, t) in f.values.iter().zip(&m.curvature) {
        let (p, t) = (p.unwrap(), t.unwrap());
        let c = p.d1.dot(&t.d1).abs();
        assert!(c > (0.05f64).cos(), "angle {}", c.acos());
    }
    assert!(f.status.iter().all(|s| *s == Status::Ok));
}

/// The normal cycle over a ball of fixed radius converges as h -> 0 (Cohen-Steiner and Morvan
/// 2003 bound the error by C h / r for a fixed region) to the ball-averaged tensor, which on a
/// sphere and a cylinder is the pointwise one. We require the RMS error to fall with a log-log
/// slope of at least 0.9 (first order) over three resolutions.
#[test]
fn normal_cycle_ball_converges_on_sphere_and_cylinder() {
    let est = NormalCycle::default()
        .with_radius(Radius::Absolute(0.3))
        .unwrap();
    let cyl = Cylinder::default();
    let cases: Vec<(&str, Build)> = vec![
        (
            "icosphere",
            Box::new(|k| icosphere(k as u32 + 2, 1.0).unwrap()),
        ),
        (
            "cylinder",
            Box::new(|k| regular_grid(&cyl, 24 << k, 8 << k).unwrap()),
        ),
    ];
    for (name, build) in &cases {
        let (mut hs, mut eh) = (Vec::new(), Vec::new());
        for k in 0..3 {
            let m = build(k);
            hs.push(m.mesh.mean_edge_length());
            eh.push(errors(&m, &estimate(&est, &m)).h);
        }
        let s = loglog_slope(&hs, &eh);
        assert!(s >= 0.9, "{name}: slope {s}, errors {eh:?}");
    }
}

/// The integral invariant with a fixed radius on a sphere: the relations between the patch's
/// centroid and covariance and (k1, k2) hold exactly on a spherical cap (see the type's docs),
/// so the only error is the polyhedral patch's. An inscribed triangle of side h lies below the
/// sphere by (rho_c^2 - rho^2) / (2R) (rho_c its circumradius, rho the distance from its
/// circumcentre), whose mean over an equilateral triangle is h^2 / (8R); the centroid is
/// lowered by that much and H = -4 (c - p) . n / r^2 is biased by h^2 / (2 R r^2): relative
/// error (h / r)^2 / 2, i.e. order 2 in h at fixed r.
///
/// Two checks: (1) at fixed r = 0.3 the error falls with slope >= 1.7 over icosphere levels
/// 2-4; (2) at the default radius r = 3 h the relative error of H is the predicted constant
/// (h/r)^2 / 2 = 1/18 ~ 0.056, within 20% (the icosphere's edges vary by about 10% around the
/// mean, so the mean of h^2 differs from the squared mean edge by a few percent).
#[test]
fn integral_invariant_sphere_bias_is_the_polyhedral_one() {
    let fixed = IntegralInvariant::default()
        .with_radius(Radius::Absolute(0.3))
        .unwrap();
    let (mut hs, mut eh) = (Vec::new(), Vec::new());
    for level in 2..=4 {
        let m = icosphere(level, 1.0).unwrap();
        hs.push(m.mesh.mean_edge_length());
        eh.push(errors(&m, &estimate(&fixed, &m)).h);
    }
    let s = loglog_slope(&hs, &eh);
    assert!(s >= 1.7, "slope {s}, errors {eh:?}");
    for level in [3, 4] {
        let r = 2.0;
        let m = icosphere(level, r).unwrap();
        let rel = errors(&m, &estimate(&IntegralInvariant::default(), &m)).h * r;
        let predicted = 1.0 / 18.0;
        assert!(
            (rel / predicted - 1.0).abs() < 0.2,
            "level {level}: relative H error {rel} vs predicted {predicted}"
        );
    }
}

/// The integral invariant on a cylinder of radius 1 at a fixed ball radius r = 0.3, meshed
/// 96 x 32 (mean edge h ~ 0.075): the error is the truncation of the expansion, relative
/// O((r / rho)^2) = 0.09 (we take its constant to be at most 1), plus the polyhedral bias,
/// relative (h / r)^2 / 2 ~ 0.03 (see the sphere test): |k1 - 1| and |k2| must stay below
/// 0.15 at every vertex away from the boundary. The directions follow from the covariance
/// alone: `J_11 - J_22 = -(pi r^6 / 48)(k1^2 - k2^2)`, so the axis (k = 0) carries the larger
/// tangential variance and d1 must be the circumferential direction; it is, within 0.1 rad
/// (the tilt of the eigenvectors is O(r^2) relative, 0.09).
#[test]
fn integral_invariant_cylinder_within_truncation_and_polyhedral_error() {
    let m = regular_grid(&Cylinder::default(), 96, 32).unwrap();
    let est = IntegralInvariant::default()
        .with_radius(Radius::Absolute(0.3))
        .unwrap();
    let f = estimate(&est, &m);
    // a ball of radius 0.3 stays off the boundary for vertices at least 0.3 from the rims
    for (i, p) in m.mesh.positions.iter().enumerate() {
        if p.z.abs() > 1.0 - 0.35 {
            continue;
        }
        let (e, t) = (f.values[i].unwrap(), m.curvature[i].unwrap());
        assert!((e.k1 - 1.0).abs() < 0.15 && e.k2.abs() < 0.15, "{i}: {e:?}");
        assert!(
            e.d1.dot(&t.d1).abs() > (0.1f64).cos(),
            "{i}: d1 {:?} vs {:?}",
            e.d1,
            t.d1
        );
    }
}

/// Normal sections on a plane: every section point has y = 0 and every interpolated normal is
/// the plane's, so every fit gives a = 0 and every curvature is exactly zero.
#[test]
fn normal_sections_plane_is_flat() {
    let n = 12;
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            // a sheared, irregular-ish planar grid
            let (x, y) = (i as f64 + 0.3 * ((j * 7 % 5) as f64 / 5.0), j as f64 * 0.9);
            p.push(Point3::new(x, y, 0.0));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let m = TriMesh::new(p, t).unwrap();
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let f = NormalSections::default()
        .estimate(Surface::Mesh(&g))
        .unwrap();
    let interior = (0..m.vertex_count()).filter(|&v| !g.topology.boundary_vertex[v]);
    for v in interior {
        let q = f.values[v].unwrap();
        assert!(q.k1.abs() < 1e-12 && q.k2.abs() < 1e-12, "{v}: {q:?}");
    }
}

/// Normal sections on the sphere: the method does not converge pointwise (thesis §3.2.4: "the
/// locality error of curve fitting"), because its section points lie on chords. A point inside
/// an edge of length l sits below the sphere by at most l^2 / (8R), while its height is about
/// x^2 / (2R); the fitted parabola is therefore too deep by a relative l^2 / (4 x^2) at most in
/// its position term, and about exact in its normal term (the interpolated normal is, to
/// O(h^2), the sphere's normal above the chord point), so each section's curvature lies in
/// [1, 1 + l^2 / (8 x^2)] / R up to O(h^2). On the icosphere the first crossings lie on the link
/// edges, at x >= (sqrt 3 / 2) l_min, so l^2 / (8 x^2) <= l_max^2 / (6 l_min^2); we compute that
/// bound from the mesh and require every vertex's H to lie in
/// [1 - 0.02, 1 + bound + 0.02] / R (0.02 for the O(h^2) terms at level 3, h / R ~ 0.1).
#[test]
fn normal_sections_sphere_within_the_chord_bias() {
    let r = 1.5;
    let m = icosphere(3, r).unwrap();
    let g = MeshGeometry::with_normals(&m.mesh, m.normals.clone()).unwrap();
    let f = NormalSections::default()
        .estimate(Surface::Mesh(&g))
        .unwrap();
    let (mut lmin, mut lmax) = (f64::INFINITY, 0.0f64);
    for e in &g.topology.edges {
        let l = (m.mesh.positions[e.hi as usize] - m.mesh.positions[e.lo as usize]).norm();
        lmin = lmin.min(l);
        lmax = lmax.max(l);
    }
    let bound = lmax * lmax / (6.0 * lmin * lmin);
    for p in f.values.iter().map(|v| v.unwrap()) {
        let h = p.mean() * r;
        assert!(
            h > 0.98 && h < 1.0 + bound + 0.02,
            "H R = {h}, bound {bound}"
        );
    }
}

/// The cubic fit falls back to the quadratic terms where the neighbourhood is too small: a
/// lone triangle's corners have two neighbours (6 equations, but fewer than 3 neighbours), so
/// they get the 3-term fit and [`Status::Fallback`]; on a flat triangle that fit is exactly 0.
#[test]
fn cubic_fit_falls_back_on_tiny_rings() {
    let m = TriMesh::new(
        vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.2, 0.9, 0.0),
        ],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let f = CubicFit::default().estimate(Surface::Mesh(&g)).unwrap();
    for (v, s) in f.values.iter().zip(&f.status) {
        assert_eq!(*s, Status::Fallback);
        let v = v.unwrap();
        assert!(v.k1.abs() < 1e-12 && v.k2.abs() < 1e-12);
    }
}

/// With Max's vertex normals, which are exact on meshes inscribed in a sphere (N. Max 1999;
/// the thesis's setting, ch. 6), Rusinkiewicz's fit is exact on the icosphere (every face sees
/// `dn = e / R`), so every vertex tensor is `I / R`, every tensor difference vanishes and so do
/// the derivatives: rounding only (1e-12 of 1/R, resp. 1e-10 of 1/R^2 for the derivatives,
/// which divide differences of tensors by edge lengths h ~ R / 20).
#[test]
fn rusinkiewicz_exact_on_icosphere_with_max_normals() {
    let r = 0.7;
    let m = icosphere(3, r).unwrap();
    let g = MeshGeometry::new(&m.mesh, NormalWeighting::Max);
    let f = Rusinkiewicz::default()
        .with_derivatives(true)
        .estimate(Surface::Mesh(&g))
        .unwrap();
    for p in f.values.iter().map(|v| v.unwrap()) {
        assert!((p.k1 * r - 1.0).abs() < 1e-12 && (p.k2 * r - 1.0).abs() < 1e-12);
    }
    for c in f.derivatives.unwrap().iter().map(|c| c.unwrap()) {
        assert!(c.c.iter().all(|x| (x * r * r).abs() < 1e-10), "{:?}", c.c);
    }
}
