//! Tests of the synthetic surfaces, meshes, noise and similarity transforms.

use super::*;
use crate::geometry::{normals::face_normals, Point3, Topology, Vec3};
use proptest::prelude::*;
use std::f64::consts::{PI, TAU};

fn all_surfaces() -> Vec<Box<dyn AnalyticSurface>> {
    SurfaceKind::ALL.iter().map(|k| k.surface()).collect()
}

/// Interior sample points of a surface's domain, away from poles and the apex (fractions
/// 0.1 .. 0.9 of each range, 7 x 7).
fn samples(s: &dyn AnalyticSurface) -> Vec<[f64; 2]> {
    let d = s.domain();
    let mut out = Vec::new();
    for i in 0..7 {
        for j in 0..7 {
            out.push(d.at(0.1 + 0.8 * i as f64 / 6.0, 0.1 + 0.8 * j as f64 / 6.0));
        }
    }
    out
}

/// Central differences of the position only. With step `h`, the first derivatives carry a
/// truncation error `h^2 |x'''| / 6` and the second `h^2 |x''''| / 12` (mixed: `h^2 / 6`
/// times fourth derivatives); rounding adds about `4 eps |x| / h^2`. With `h = 2e-4` and
/// derivatives of the default surfaces below ~30, both are below ~3e-7.
fn fd_derivatives(s: &dyn AnalyticSurface, u: f64, v: f64) -> Derivatives {
    let h = 2e-4;
    let x = |a: f64, b: f64| s.position(a, b).coords;
    let c = x(u, v);
    Derivatives {
        xu: (x(u + h, v) - x(u - h, v)) / (2.0 * h),
        xv: (x(u, v + h) - x(u, v - h)) / (2.0 * h),
        xuu: (x(u + h, v) - c * 2.0 + x(u - h, v)) / (h * h),
        xvv: (x(u, v + h) - c * 2.0 + x(u, v - h)) / (h * h),
        xuv: (x(u + h, v + h) - x(u + h, v - h) - x(u - h, v + h) + x(u - h, v - h))
            / (4.0 * h * h),
    }
}

/// `(k1, k2, d1)` from derivatives by the classical route, independent of the crate's
/// shape-operator code: the eigen-decomposition of the Weingarten matrix `W = I^{-1} II` in
/// the parameter basis (DESIGN.md sign: `L = -n . x_uu`).
fn classical(d: &Derivatives) -> (f64, f64, Vec3, Vec3) {
    let n = d.xu.cross(&d.xv).normalize();
    let (e, f, g) = (d.xu.dot(&d.xu), d.xu.dot(&d.xv), d.xv.dot(&d.xv));
    let (l, m, nn) = (-n.dot(&d.xuu), -n.dot(&d.xuv), -n.dot(&d.xvv));
    let det = e * g - f * f;
    // W = I^{-1} II
    let w = nalgebra::Matrix2::new(
        (g * l - f * m) / det,
        (g * m - f * nn) / det,
        (e * m - f * l) / det,
        (e * nn - f * m) / det,
    );
    let h = 0.5 * w.trace();
    let k = w.determinant();
    let r = (h * h - k).max(0.0).sqrt();
    let (k1, k2) = (h + r, h - r);
    // eigenvector of W for k1: (W - k1) c = 0
    let c1 = nalgebra::Vector2::new(w[(0, 1)], k1 - w[(0, 0)]);
    let c2 = nalgebra::Vector2::new(k1 - w[(1, 1)], w[(1, 0)]);
    let c = if c1.norm() > c2.norm() { c1 } else { c2 };
    let d1 = (d.xu * c[0] + d.xv * c[1]).normalize();
    (k1, k2, d1, n)
}

#[test]
fn analytic_derivatives_match_finite_differences() {
    // Tolerance: the second derivatives err by < 3e-7 (see fd_derivatives), and the curvature
    // is a ratio of them to |x_u|^2 ~ 1, so 1e-5 leaves a margin of 30.
    for s in all_surfaces() {
        for [u, v] in samples(s.as_ref()) {
            let a = s.derivatives(u, v);
            let f = fd_derivatives(s.as_ref(), u, v);
            for (x, y) in [
                (a.xu, f.xu),
                (a.xv, f.xv),
                (a.xuu, f.xuu),
                (a.xuv, f.xuv),
                (a.xvv, f.xvv),
            ] {
                assert!((x - y).norm() < 1e-5, "{} at ({u}, {v})", s.name());
            }
        }
    }
}

#[test]
fn principal_curvatures_match_finite_difference_fundamental_forms() {
    // k from finite differences errs by < ~3e-7 / |x_u|^2 (see above): tolerance 1e-5.
    // Directions err by about dk / |k1 - k2|: compared where |k1 - k2| > 0.1, tolerance 1e-4.
    for s in all_surfaces() {
        for [u, v] in samples(s.as_ref()) {
            let p = s.principal(u, v).unwrap();
            let n = s.normal(u, v).unwrap();
            let (k1, k2, d1, nf) = classical(&fd_derivatives(s.as_ref(), u, v));
            let tag = format!("{} at ({u:.3}, {v:.3})", s.name());
            assert!((p.k1 - k1).abs() < 1e-5, "{tag}: k1 {} vs {k1}", p.k1);
            assert!((p.k2 - k2).abs() < 1e-5, "{tag}: k2 {} vs {k2}", p.k2);
            assert!((p.mean() - 0.5 * (k1 + k2)).abs() < 1e-5, "{tag}");
            assert!(
                (p.gauss() - k1 * k2).abs() < 1e-5 * (1.0 + k1.abs()),
                "{tag}"
            );
            assert!((n - nf).norm() < 1e-6, "{tag}");
            if k1 - k2 > 0.1 {
                assert!(p.d1.cross(&d1).norm() < 1e-4, "{tag}: d1");
            }
            // frame laws
            assert!(p.k1 >= p.k2);
            assert!((p.d1.norm() - 1.0).abs() < 1e-14 && (p.d2.norm() - 1.0).abs() < 1e-14);
            assert!(p.d1.dot(&p.d2).abs() < 1e-14);
            assert!((p.d1.cross(&p.d2) - n).norm() < 1e-14, "{tag}: d1 x d2 = n");
        }
    }
}

#[test]
fn closed_forms_of_thesis_chapter_6() {
    // Analytic vs closed form: both exact, tolerance is rounding (1e-12).
    let tol = 1e-12;
    let sphere = Sphere { radius: 2.5 };
    for [u, v] in samples(&sphere)
        .into_iter()
        .chain([[0.3, PI / 2.0], [1.0, -PI / 2.0]])
    {
        let p = sphere.principal(u, v).unwrap();
        assert!((p.k1 - 0.4).abs() < tol && (p.k2 - 0.4).abs() < tol);
        let x = sphere.position(u, v).coords / 2.5;
        assert!((sphere.normal(u, v).unwrap() - x).norm() < tol);
    }

    let t = Torus::default();
    let (c, a) = (t.ring_radius, t.tube_radius);
    for [u, v] in samples(&t) {
        let p = t.principal(u, v).unwrap();
        let cv = v.cos();
        assert!((p.k1 - 1.0 / a).abs() < tol);
        assert!((p.k2 - cv / (c + a * cv)).abs() < tol);
        // DESIGN.md §1: H = (c + 2a cos v) / (2a (c + a cos v)), K = cos v / (a (c + a cos v))
        assert!((p.mean() - (c + 2.0 * a * cv) / (2.0 * a * (c + a * cv))).abs() < tol);
        assert!((p.gauss() - cv / (a * (c + a * cv))).abs() < tol);
        let xv = t.derivatives(u, v).xv.normalize();
        assert!(p.d1.cross(&xv).norm() < 1e-12, "torus d1 along the tube");
    }

    let cyl = Cylinder::default();
    for [u, v] in samples(&cyl) {
        let p = cyl.principal(u, v).unwrap();
        assert!((p.k1 - 1.0).abs() < tol && p.k2.abs() < tol);
        assert!(
            p.d2.cross(&Vec3::z()).norm() < tol,
            "cylinder d2 along the axis"
        );
    }

    let ms = MonkeySaddle::default();
    for [u, v] in samples(&ms) {
        let p = ms.principal(u, v).unwrap();
        let r2 = u * u + v * v;
        let w2 = 1.0 + 9.0 * r2 * r2;
        let k = -36.0 * r2 / (w2 * w2);
        // DESIGN.md §1 sign with the upward normal: minus the thesis's (textbook) H.
        let h = -27.0 * u * (-u.powi(4) + 2.0 * u * u * v * v + 3.0 * v.powi(4)) / w2.powf(1.5);
        assert!((p.gauss() - k).abs() < tol, "saddle K at ({u}, {v})");
        assert!(
            (p.mean() - h).abs() < tol,
            "saddle H at ({u}, {v}): {} vs {h}",
            p.mean()
        );
        assert!(r2 < 1e-12 || (p.k1 > 0.0 && p.k2 < 0.0));
    }
    let cone = EllipticCone::default();
    let (ca, cb, ch) = (cone.a, cone.b, cone.height);
    for [u, v] in samples(&cone) {
        let p = cone.principal(u, v).unwrap();
        let (c2, s2) = (u.cos().powi(2), u.sin().powi(2));
        let den = 2.0 * ca * ca * cb * cb
            + (ca * ca + cb * cb) * ch * ch
            + (cb * cb - ca * ca) * ch * ch * (2.0 * u).cos();
        let h = 2f64.sqrt() * ca * cb * ch * ch * (ch * ch + ca * ca * c2 + cb * cb * s2)
            / ((ch - v) * den.powf(1.5));
        assert!(p.gauss().abs() < tol, "cone K");
        assert!(
            (p.mean() - h).abs() < 1e-11 * h.abs().max(1.0),
            "cone H at ({u}, {v})"
        );
        assert!(
            p.k2.abs() < tol,
            "cone k2 = 0 (developable, k1 > 0 outward)"
        );
    }
    assert!(cone.principal(1.0, ch).is_none() && cone.normal(1.0, ch).is_none());

    let hel = Helicoid::default();
    let hc = hel.pitch;
    for [u, v] in samples(&hel) {
        let p = hel.principal(u, v).unwrap();
        assert!(p.mean().abs() < tol, "helicoid H");
        assert!(
            (p.gauss() + hc * hc / (hc * hc + u * u).powi(2)).abs() < tol,
            "helicoid K"
        );
    }
}

#[test]
fn normals_are_unit_and_outward() {
    for s in all_surfaces() {
        for [u, v] in samples(s.as_ref()) {
            let n = s.normal(u, v).unwrap();
            let x = s.position(u, v).coords;
            assert!((n.norm() - 1.0).abs() < 1e-14);
            let out = match s.name() {
                "sphere" => n.dot(&x),
                "torus" => n.dot(&(x - Vec3::new(u.cos(), u.sin(), 0.0) * 2.0)),
                "cylinder" | "elliptic-cone" => n.dot(&Vec3::new(x.x, x.y, 0.0)),
                "monkey-saddle" => n.z,
                // no inside: the documented orientation x_u x x_v = (c sin v, -c cos v, u)
                "helicoid" => n.dot(&Vec3::new(0.5 * v.sin(), -0.5 * v.cos(), u)),
                other => panic!("unknown {other}"),
            };
            assert!(out > 0.0, "{} at ({u}, {v})", s.name());
        }
    }
}

#[test]
fn curvature_derivatives_match_finite_differences_of_k() {
    // Independent check: in a principal frame C111 = d1(k1), C112 = d2(k1), C122 = d1(k2)
    // (Codazzi), C222 = d2(k2). k_i along d_j is differenced at step eps = 1e-4 in arc length
    // (parameters moved by the coefficients of d_j); truncation eps^2 |k'''| / 6 < 1e-7 for
    // the default surfaces, rounding 1e-16 / 1e-4 = 1e-12, and the parameter step follows the
    // direction to first order only, which changes the difference by O(eps^2) as well.
    // Compared where |k1 - k2| > 0.1 (k_i is smooth there). Tolerance 1e-5 (1e-5 relative for
    // the cone, whose derivatives grow like 1/(h - v)^2).
    for s in all_surfaces() {
        for [u, v] in samples(s.as_ref()) {
            let p = s.principal(u, v).unwrap();
            if p.k1 - p.k2 < 0.1 {
                continue;
            }
            let d = s.derivatives(u, v);
            let forms = s.fundamental_forms(u, v).unwrap();
            let eps = 1e-4;
            let along = |dir: &Vec3, which: usize| {
                let [a, b] = forms.coefficients(&d, dir);
                let k = |t: f64| {
                    let q = s.principal(u + a * t, v + b * t).unwrap();
                    if which == 1 {
                        q.k1
                    } else {
                        q.k2
                    }
                };
                (k(eps) - k(-eps)) / (2.0 * eps)
            };
            let want = [
                along(&p.d1, 1),
                along(&p.d2, 1),
                along(&p.d1, 2),
                along(&p.d2, 2),
            ];
            let got = s.curvature_derivative(u, v).unwrap().c;
            for i in 0..4 {
                let tol = 1e-5 * want[i].abs().max(1.0);
                // sign: C_ijk flips with each index on a flipped direction; the differences
                // above use the same d1, d2 as the tensor, so signs must agree exactly.
                assert!(
                    (got[i] - want[i]).abs() < tol,
                    "{} at ({u:.3}, {v:.3}) C[{i}] = {} vs {}",
                    s.name(),
                    got[i],
                    want[i]
                );
            }
        }
    }
}

#[test]
fn torus_closed_form_derivative_matches_numerical() {
    let t = Torus::default();
    for [u, v] in samples(&t) {
        let a = t.curvature_derivative(u, v).unwrap().c;
        let n = numerical_curvature_derivative(&t, u, v).unwrap().c;
        for i in 0..4 {
            // numerical error ~1e-9 (see the trait docs)
            assert!((a[i] - n[i]).abs() < 1e-7, "C[{i}] {} vs {}", a[i], n[i]);
        }
        assert!(
            v.sin().abs() < 0.05 || a[2].abs() > 1e-3,
            "C122 is not trivially 0"
        );
    }
    for s in [
        &Sphere::default() as &dyn AnalyticSurface,
        &Cylinder::default(),
    ] {
        for [u, v] in samples(s) {
            let n = numerical_curvature_derivative(s, u, v).unwrap().c;
            assert!(n.iter().all(|x| x.abs() < 1e-8), "{}: {n:?}", s.name());
        }
    }
}

fn euler(m: &SyntheticMesh, topo: &Topology) -> i64 {
    m.vertex_count() as i64 - topo.edges.len() as i64 + m.mesh.face_count() as i64
}

/// Face normals vs analytic vertex normals. On a sphere of curvature `kappa` the face normal of
/// an inscribed triangle points at the centre of its circumcircle, so it is at angle
/// `asin(kappa rho)` from each corner's normal, `rho` the circumradius `abc / (4 area)` (which
/// exceeds the longest edge for obtuse triangles). On a general surface with curvatures up to
/// `kappa` the same holds to first order in `kappa rho`; we allow twice `kappa max(rho, L)`.
fn assert_face_normals_agree(m: &SyntheticMesh, name: &str) {
    let fnormals = face_normals(&m.mesh);
    for (f, t) in m.mesh.triangles.iter().enumerate() {
        let [a, b, c] = m.mesh.corners(f);
        let (ea, eb, ec) = ((b - a).norm(), (c - b).norm(), (a - c).norm());
        let rho = ea * eb * ec / (2.0 * m.mesh.face_cross(f).norm());
        let l = ea.max(eb).max(ec).max(rho);
        let kappa = t
            .iter()
            .filter_map(|&i| m.curvature[i as usize])
            .map(|k| k.k1.abs().max(k.k2.abs()))
            .fold(0.0, f64::max);
        for &i in t {
            let n = m.normals[i as usize];
            if n == Vec3::zeros() {
                continue;
            }
            let bound = (2.0 * kappa * l).min(PI / 2.0);
            assert!(
                fnormals[f].dot(&n) >= bound.cos() - 1e-12,
                "{name}: face {f} vertex {i}: {} < cos {bound}",
                fnormals[f].dot(&n)
            );
        }
    }
}

#[test]
fn regular_grids_are_closed_oriented_and_agree_with_normals() {
    for kind in SurfaceKind::ALL {
        let s = kind.surface();
        let (nu, nv) = (32, 16);
        let m = regular_grid(s.as_ref(), nu, nv).unwrap();
        let topo = Topology::new(&m.mesh);
        assert_eq!(topo.inconsistent_edges, 0, "{kind}");
        assert_eq!(topo.non_manifold_edge_count(), 0, "{kind}");
        assert_eq!(topo.component_count, 1, "{kind}");
        let boundary = topo.boundary_vertex.iter().filter(|&&b| b).count();
        let (chi, bnd, faces) = match kind {
            SurfaceKind::Torus => (0, 0, 2 * nu * nv),
            SurfaceKind::Sphere => (2, 0, 2 * nu * nv - 2 * nu),
            SurfaceKind::Cylinder => (0, 2 * nu, 2 * nu * nv),
            SurfaceKind::EllipticCone => (1, nu, 2 * nu * nv - nu),
            _ => (1, 2 * (nu + nv), 2 * nu * nv),
        };
        assert_eq!(euler(&m, &topo), chi, "{kind}");
        assert_eq!(boundary, bnd, "{kind}");
        assert_eq!(m.mesh.face_count(), faces, "{kind}");
        assert_face_normals_agree(&m, kind.name());
        // no duplicate positions (seams are glued)
        let mut keys: Vec<[i64; 3]> = m
            .mesh
            .positions
            .iter()
            .map(|p| p.coords.map(|x| (x * 1e9).round() as i64).into())
            .collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), m.vertex_count(), "{kind}: duplicate vertices");
    }
}

#[test]
fn icosphere_is_closed_oriented_and_exact() {
    for level in 0..4 {
        let m = icosphere(level, 2.0).unwrap();
        let topo = Topology::new(&m.mesh);
        assert_eq!(m.mesh.face_count(), 20 << (2 * level));
        assert_eq!(euler(&m, &topo), 2);
        assert!(topo.boundary_vertex.iter().all(|&b| !b));
        assert_eq!(topo.inconsistent_edges, 0);
        for (p, n) in m.mesh.positions.iter().zip(&m.normals) {
            assert!((p.coords.norm() - 2.0).abs() < 1e-14);
            assert!((p.coords / 2.0 - n).norm() < 1e-15);
        }
        for k in &m.curvature {
            let k = k.unwrap();
            assert!((k.k1 - 0.5).abs() < 1e-15 && (k.k2 - 0.5).abs() < 1e-15);
        }
        assert_face_normals_agree(&m, "icosphere");
        assert!(m.exclusion_mask().iter().all(|&e| !e));
    }
    assert!(icosphere(1, 0.0).is_err() && icosphere(10, 1.0).is_err());
}

#[test]
fn exclusion_mask_is_the_two_ring_of_the_boundary_and_apex() {
    // On the regular grid every edge changes i and j by at most one, and moving along a row
    // or column reaches the boundary, so the graph distance to the boundary is
    // min(i, n - i, j, n - j).
    let n = 12;
    let m = regular_grid(&MonkeySaddle::default(), n, n).unwrap();
    let mask = m.exclusion_mask();
    for j in 0..=n {
        for i in 0..=n {
            let id = j * (n + 1) + i;
            let dist = i.min(n - i).min(j).min(n - j);
            assert_eq!(mask[id], dist <= 2, "({i}, {j})");
        }
    }
    // Cone: base boundary rows 0..=2 and the apex (row nv) with rows nv-2, nv-1.
    let (nu, nv) = (16, 10);
    let m = regular_grid(&EllipticCone::default(), nu, nv).unwrap();
    let mask = m.exclusion_mask();
    assert!(m.curvature.last().unwrap().is_none(), "apex has no truth");
    for (id, &[_, t]) in Grid::new(EllipticCone::default().domain(), nu, nv)
        .unwrap()
        .st
        .iter()
        .enumerate()
    {
        let j = (t * nv as f64).round() as usize;
        assert_eq!(mask[id], j <= 2 || j >= nv - 2, "row {j}");
    }
}

#[test]
fn grid_rejects_bad_sizes() {
    assert!(regular_grid(&Torus::default(), 2, 8).is_err());
    assert!(regular_grid(&Torus::default(), 8, 2).is_err());
    assert!(regular_grid(&MonkeySaddle::default(), 0, 3).is_err());
    assert!(regular_grid(&Sphere::default(), 8, 1).is_err());
    assert!(regular_grid(&MonkeySaddle::default(), 1, 1).is_ok());
}

#[test]
fn noise_has_the_requested_standard_deviation() {
    // icosphere level 4: N = 2562 vertices, 3N = 7686 local components g ~ N(0, sigma^2).
    // The sample standard deviation has relative standard error 1 / sqrt(2 * 3N) = 0.0081;
    // allow 5 standard errors (4.0%); the mean has standard error sigma / sqrt(3N), allow 5.
    let m = icosphere(4, 1.0).unwrap();
    let p = 0.03;
    let (noisy, sigma) = m.with_noise(&Noise::new(p, 42).unwrap()).unwrap();
    assert!((sigma - p * m.mesh.median_edge_length()).abs() < 1e-15);
    let mut comps = Vec::new();
    for i in 0..m.vertex_count() {
        let f = crate::geometry::Frame::from_normal(m.normals[i]);
        let d = noisy.mesh.positions[i] - m.mesh.positions[i];
        comps.extend([d.dot(&f.n), d.dot(&f.u), d.dot(&f.v)]);
    }
    let n = comps.len() as f64;
    let mean = comps.iter().sum::<f64>() / n;
    let sd = (comps.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    assert!(mean.abs() < 5.0 * sigma / n.sqrt(), "mean {mean}");
    assert!(
        (sd / sigma - 1.0).abs() < 5.0 / (2.0 * n).sqrt(),
        "sd {sd} vs {sigma}"
    );

    // Normal-only: the tangent components vanish (up to rounding, |d| ~ 1e-2 times 1e-16) and
    // the normal component equals that of the full noise with the same seed.
    let (normal, _) = m
        .with_noise(
            &Noise::new(p, 42)
                .unwrap()
                .with_direction(NoiseDirection::Normal),
        )
        .unwrap();
    let mut sn = 0.0;
    for i in 0..m.vertex_count() {
        let f = crate::geometry::Frame::from_normal(m.normals[i]);
        let d = normal.mesh.positions[i] - m.mesh.positions[i];
        let full = noisy.mesh.positions[i] - m.mesh.positions[i];
        assert!(d.dot(&f.u).abs() < 1e-15 && d.dot(&f.v).abs() < 1e-15);
        assert!((d.dot(&f.n) - full.dot(&f.n)).abs() < 1e-15);
        sn += d.dot(&f.n).powi(2);
    }
    // N = 2562 samples: standard error 1 / sqrt(2N) = 0.014, allow 5 (7.0%).
    let nn = m.vertex_count() as f64;
    let sdn = (sn / nn).sqrt();
    assert!((sdn / sigma - 1.0).abs() < 5.0 / (2.0 * nn).sqrt(), "{sdn}");

    // Reproducible, seed-dependent, and the truth is unchanged.
    let (again, _) = m.with_noise(&Noise::new(p, 42).unwrap()).unwrap();
    assert_eq!(again.mesh.positions, noisy.mesh.positions);
    let (other, _) = m.with_noise(&Noise::new(p, 43).unwrap()).unwrap();
    assert_ne!(other.mesh.positions, noisy.mesh.positions);
    assert_eq!(noisy.curvature, m.curvature);
    assert!(Noise::new(-0.1, 0).is_err() && Noise::new(f64::NAN, 0).is_err());
    assert!(m
        .with_noise(&Noise {
            level: f64::INFINITY,
            ..Noise::default()
        })
        .is_err());
}

#[test]
fn noise_at_the_cone_apex_is_finite() {
    let m = regular_grid(&EllipticCone::default(), 16, 8).unwrap();
    for dir in [
        NoiseDirection::Full,
        NoiseDirection::Normal,
        NoiseDirection::Tangent,
    ] {
        let (noisy, _) = m
            .with_noise(&Noise::new(0.05, 1).unwrap().with_direction(dir))
            .unwrap();
        assert!(noisy
            .mesh
            .positions
            .iter()
            .all(|p| p.iter().all(|x| x.is_finite())));
        assert_ne!(noisy.mesh.positions.last(), m.mesh.positions.last());
    }
}

#[test]
fn surface_kind_names_roundtrip() {
    for k in SurfaceKind::ALL {
        assert_eq!(k.name().parse::<SurfaceKind>().unwrap(), k);
        assert_eq!(k.surface().name(), k.name());
    }
    assert_eq!(
        "cone".parse::<SurfaceKind>().unwrap(),
        SurfaceKind::EllipticCone
    );
    assert!("klein-bottle".parse::<SurfaceKind>().is_err());
}

#[test]
fn random_similarity_is_reproducible_and_valid() {
    let a = Similarity::random(5);
    assert_eq!(a, Similarity::random(5));
    assert_ne!(a, Similarity::random(6));
    assert!(a.scale >= 0.1 && a.scale <= 10.0);
    assert!(Similarity::new(a.rotation, a.translation, 0.0).is_err());
    assert!(Similarity::new(a.rotation, a.translation, f64::NAN).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The transformed ground truth equals the ground truth of the transformed surface: a torus
    /// with radii scaled by s, then rotated and translated. Both are exact, so the tolerance is
    /// rounding, relative to the magnitudes (1e-9 relative, the scale spans 1e-2 .. 1e2).
    #[test]
    fn similarity_transforms_truth_like_the_surface(t in testing::similarity3()) {
        let base = Torus::default();
        let m = regular_grid(&base, 12, 6).unwrap();
        let moved = t.apply_mesh(&m);
        let scaled = Torus { ring_radius: base.ring_radius * t.scale, tube_radius: base.tube_radius * t.scale };
        let reference = regular_grid(&scaled, 12, 6).unwrap();
        let s = t.scale;
        for i in 0..m.vertex_count() {
            let p = Point3::from(t.rotation * reference.mesh.positions[i].coords + t.translation);
            prop_assert!((moved.mesh.positions[i] - p).norm() < 1e-9 * (1.0 + s + t.translation.norm()));
            prop_assert!((moved.normals[i] - t.rotation * reference.normals[i]).norm() < 1e-12);
            let (a, b) = (moved.curvature[i].unwrap(), reference.curvature[i].unwrap());
            prop_assert!((a.k1 - b.k1).abs() < 1e-9 / s && (a.k2 - b.k2).abs() < 1e-9 / s);
            prop_assert!(a.d1.cross(&(t.rotation * b.d1)).norm() < 1e-9);
            prop_assert!((a.d1.cross(&a.d2) - moved.normals[i]).norm() < 1e-12);
            let (ca, cb) = (moved.derivatives[i].unwrap().c, reference.derivatives[i].unwrap().c);
            // same d1 up to sign: C122 flips with d1, the rest are zero
            prop_assert!((ca[2].abs() - cb[2].abs()).abs() < 1e-9 / (s * s));
        }
        // orientation is preserved: face normals still agree with the transformed normals
        let topo = Topology::new(&moved.mesh);
        prop_assert_eq!(topo.inconsistent_edges, 0);
        let fnormals = face_normals(&moved.mesh);
        for (f, tri) in moved.mesh.triangles.iter().enumerate() {
            prop_assert!(fnormals[f].dot(&moved.normals[tri[0] as usize]) > 0.0);
        }
    }
}

#[test]
fn parameter_ranges_cover_the_thesis_domains() {
    let d = Torus::default().domain();
    assert_eq!(d.u, [0.0, TAU]);
    assert!(d.closed_u && d.closed_v);
    let d = EllipticCone::default().domain();
    assert!(d.pole_v_max && !d.pole_v_min && d.closed_u);
}

// ------------------------------------------------------------------------------ tessellations

fn all_tessellations() -> Vec<Tessellation> {
    vec![
        Tessellation::Regular,
        Tessellation::NonUniform,
        Tessellation::AspectRatio3,
        Tessellation::PolarDistortion,
        Tessellation::Mixed,
        Tessellation::HalfRefined,
        Tessellation::Reduced(0.3),
        Tessellation::Reduced(0.9),
    ]
}

/// Per-triangle "leg ratio": the middle edge length over the shortest. For the right
/// triangles of a grid cell with sides `a >= b` it is `a / b`; 1 for equilateral triangles.
fn leg_ratio(m: &SyntheticMesh, f: usize) -> f64 {
    let [a, b, c] = m.mesh.corners(f);
    let mut l = [(b - a).norm(), (c - b).norm(), (a - c).norm()];
    l.sort_by(f64::total_cmp);
    l[1] / l[0]
}

#[test]
fn tessellations_are_valid_meshes_with_ground_truth() {
    // Face count: grid counts are rounded (relative error up to 1/(2 nu) + 1/(2 nv), a few % at
    // 2000 faces), spoke counts to multiples of 8 (up to 4/M, M >= 24: 17% at worst, 5% here),
    // and poles drop nu faces each (1/nv): allow 20%. Meshopt reaches its target exactly
    // unless the error limit stops it, which a limit of 1 (the mesh extent) does not.
    let request = 2000;
    for kind in SurfaceKind::ALL {
        let s = kind.surface();
        let reference = regular_grid(s.as_ref(), 16, 8).unwrap();
        let ref_topo = Topology::new(&reference.mesh);
        for tess in all_tessellations() {
            let tag = format!("{kind} / {tess}");
            let m = tessellate(s.as_ref(), tess, request, 7).unwrap();
            let topo = Topology::new(&m.mesh);
            let nf = m.mesh.face_count();
            assert!(
                (nf as f64 / request as f64 - 1.0).abs() < 0.2,
                "{tag}: {nf} faces"
            );
            assert_eq!(topo.inconsistent_edges, 0, "{tag}: orientation");
            assert_eq!(
                topo.non_manifold_edge_count(),
                0,
                "{tag}: non-manifold edges"
            );
            assert!(
                topo.manifold_vertex.iter().all(|&x| x),
                "{tag}: non-manifold vertex"
            );
            assert_eq!(topo.component_count, 1, "{tag}: components");
            assert_eq!(
                euler(&m, &topo),
                euler(&reference, &ref_topo),
                "{tag}: topology"
            );
            let closed = !topo.boundary_vertex.iter().any(|&b| b);
            assert_eq!(
                closed,
                !ref_topo.boundary_vertex.iter().any(|&b| b),
                "{tag}"
            );
            // no degenerate faces: distinct indices and positive area
            for (f, t) in m.mesh.triangles.iter().enumerate() {
                assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2], "{tag}");
                assert!(
                    m.mesh.face_cross(f).norm() > 0.0,
                    "{tag}: face {f} has zero area"
                );
            }
            // every vertex is on the surface at its parameters, with its analytic truth
            for i in 0..m.vertex_count() {
                let [u, v] = m.params[i];
                assert!(
                    (m.mesh.positions[i] - s.position(u, v)).norm() < 1e-12,
                    "{tag}"
                );
                assert_eq!(m.curvature[i], s.principal(u, v).filter(|k| k.is_finite()));
            }
            assert_face_normals_agree(&m, &tag);
            // the mask excludes what the protocol says and nothing on a closed surface
            let mask = m.exclusion_mask();
            assert_eq!(
                mask.iter().any(|&x| x),
                !closed || kind == SurfaceKind::EllipticCone
            );
            for (i, &excluded) in mask.iter().enumerate() {
                if topo.boundary_vertex[i] || m.curvature[i].is_none() {
                    assert!(excluded);
                }
            }
        }
    }
}

#[test]
fn tessellations_differ_as_described() {
    let torus = Torus::default();
    // half 3-12: valences 3 and 12 appear (the split half) beside 6 (the regular half)
    let m = tessellate(&torus, Tessellation::NonUniform, 2000, 0).unwrap();
    let topo = Topology::new(&m.mesh);
    let val: Vec<usize> = (0..m.vertex_count())
        .map(|i| topo.one_ring.row(i).len())
        .collect();
    for k in [3, 6, 12] {
        let share = val.iter().filter(|&&x| x == k).count() as f64 / val.len() as f64;
        assert!(share > 0.1, "valence {k}: {share}");
    }
    // polar: one vertex of valence M = 8K, K = round(sqrt(2000/16)) = 11, M = 88
    let m = tessellate(
        &MonkeySaddle::default(),
        Tessellation::PolarDistortion,
        2000,
        0,
    )
    .unwrap();
    let topo = Topology::new(&m.mesh);
    let max = (0..m.vertex_count())
        .map(|i| topo.one_ring.row(i).len())
        .max()
        .unwrap();
    assert_eq!(max, 88);
    // half refined: the faces of the refined half (s < 1/2, from the vertices' parameters) have
    // about half the edge length of the others, and about 4 times their number. The torus's
    // metric varies with v, not with u, so the two halves in u are alike but for the split;
    // the conforming strip's bisected triangles (one column of cells) blur the ratios by about
    // a cell per half-width: with 2000 faces, about 14 columns per half, allow 20%.
    let m = tessellate(&torus, Tessellation::HalfRefined, 2000, 0).unwrap();
    let d = torus.domain();
    let s_of = |i: u32| (m.params[i as usize][0] - d.u[0]) / (d.u[1] - d.u[0]);
    let (mut fine, mut coarse) = (Vec::new(), Vec::new());
    for (f, t) in m.mesh.triangles.iter().enumerate() {
        let ss: Vec<f64> = t.iter().map(|&i| s_of(i)).collect();
        // faces across the seam u = 0 = 2 pi have parameters on both ends: skip them
        if ss.iter().any(|&x| x < 0.05) && ss.iter().any(|&x| x > 0.95) {
            continue;
        }
        let [a, b, _] = m.mesh.corners(f);
        let g = ss.iter().sum::<f64>() / 3.0;
        if g < 0.45 {
            fine.push((b - a).norm());
        } else if g > 0.55 {
            coarse.push((b - a).norm());
        }
    }
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    let count_ratio = fine.len() as f64 / coarse.len() as f64;
    let length_ratio = mean(&coarse) / mean(&fine);
    assert!((count_ratio / 4.0 - 1.0).abs() < 0.2, "{count_ratio}");
    assert!((length_ratio / 2.0 - 1.0).abs() < 0.2, "{length_ratio}");
    // mixed: reproducible from the seed, different for another seed
    let a = tessellate(&torus, Tessellation::Mixed, 1500, 3).unwrap();
    let b = tessellate(&torus, Tessellation::Mixed, 1500, 3).unwrap();
    let c = tessellate(&torus, Tessellation::Mixed, 1500, 4).unwrap();
    assert_eq!(a.mesh, b.mesh);
    assert_ne!(a.mesh.positions, c.mesh.positions);
    // reduced: a subset of the dense mesh's vertices, fewer of them as the reduction grows
    let r3 = tessellate(&torus, Tessellation::Reduced(0.3), 1000, 0).unwrap();
    let r9 = tessellate(&torus, Tessellation::Reduced(0.9), 1000, 0).unwrap();
    assert!(r9.mesh.face_count() <= 1100 && r3.mesh.face_count() <= 1100);
    let dense9 = tessellate(&torus, Tessellation::Regular, 10000, 0).unwrap();
    let dense_params: std::collections::HashSet<[u64; 2]> =
        dense9.params.iter().map(|p| p.map(f64::to_bits)).collect();
    assert!(r9
        .params
        .iter()
        .all(|p| dense_params.contains(&p.map(f64::to_bits))));
    // the reduced mesh is irregular: valences other than 6 are common
    let topo = Topology::new(&r9.mesh);
    let irregular = (0..r9.vertex_count())
        .filter(|&i| topo.one_ring.row(i).len() != 6)
        .count();
    assert!(
        irregular as f64 > 0.3 * r9.vertex_count() as f64,
        "{irregular}"
    );
}

#[test]
fn aspect_ratio_3_is_measured() {
    // Cylinder: the metric is uniform, so every triangle is a right triangle with legs
    // (chord 2 r sin(pi / nu), h / nv). With Lu = 2 pi r = 6.283, Lv = 2, 1000 faces:
    // nu = round(sqrt(500 * 6.283 / (3 * 2))) = 23, nv = round(500 / 23) = 22, so the ratio is
    // (2 sin(pi / 23)) / (2 / 22) = 2.995, and integer rounding alone may move it by
    // 1/(2 nu) + 1/(2 nv) = 4.5%: allow 5%.
    let m = tessellate(&Cylinder::default(), Tessellation::AspectRatio3, 1000, 0).unwrap();
    for f in 0..m.mesh.face_count() {
        let r = leg_ratio(&m, f);
        assert!((r / 3.0 - 1.0).abs() < 0.05, "face {f}: {r}");
    }
    let m = tessellate(&Cylinder::default(), Tessellation::Regular, 1000, 0).unwrap();
    for f in 0..m.mesh.face_count() {
        assert!((leg_ratio(&m, f) - 1.0).abs() < 0.1);
    }
    // Torus: |x_u| = c + a cos v varies from 1 to 3, so the local ratio is
    // 3 (c + a cos v) / mean(c + a cos v) = 1.5 .. 4.5 around 3; per triangle the measured
    // ratio must equal the local prediction (|x_u| du) / (|x_v| dv) within the chord-vs-arc
    // and within-cell variation of |x_u| (relative (a / (c - a)) dv = 2 pi / nv: ~20% at
    // nv = 32) -- and the median over triangles is 3 within that.
    let t = Torus::default();
    let m = tessellate(&t, Tessellation::AspectRatio3, 2000, 0).unwrap();
    let mut ratios: Vec<f64> = (0..m.mesh.face_count()).map(|f| leg_ratio(&m, f)).collect();
    let med = crate::geometry::median_in_place(&mut ratios).unwrap();
    assert!((med / 3.0 - 1.0).abs() < 0.2, "torus median aspect {med}");
}

#[test]
fn tessellate_rejects_bad_requests() {
    let t = Torus::default();
    assert!(tessellate(&t, Tessellation::Regular, 4, 0).is_err());
    assert!(tessellate(&t, Tessellation::Reduced(1.0), 1000, 0).is_err());
    assert!(tessellate(&t, Tessellation::Reduced(-0.1), 1000, 0).is_err());
    assert!(tessellate(&t, Tessellation::Reduced(f64::NAN), 1000, 0).is_err());
    for tess in all_tessellations() {
        assert_eq!(tess.name().parse::<Tessellation>().unwrap(), tess);
    }
    assert_eq!(
        "reduced-0.5".parse::<Tessellation>().unwrap(),
        Tessellation::Reduced(0.5)
    );
    assert!("hexagonal".parse::<Tessellation>().is_err());
    assert!("reduced-150".parse::<Tessellation>().is_err());
}
#[test]
#[ignore]
fn print_tessellation_figures() {
    for kind in SurfaceKind::ALL {
        let s = kind.surface();
        for tess in all_tessellations() {
            let m = tessellate(s.as_ref(), tess, 2000, 7).unwrap();
            let mut r: Vec<f64> = (0..m.mesh.face_count()).map(|f| leg_ratio(&m, f)).collect();
            let med = crate::geometry::median_in_place(&mut r).unwrap();
            println!(
                "{kind} {tess}: V {} F {} median leg ratio {med:.2}",
                m.vertex_count(),
                m.mesh.face_count()
            );
        }
    }
}

/// The chamfered box is a closed, oriented, manifold genus-0 mesh (so `V - E + F = 2` and
/// `3 F = 2 E`), its face normals are the truth normals of their non-crease corners (exactly:
/// lattice points, planar faces), and without a chamfer the lattice count of a box's surface,
/// `2 (nx ny + ny nz + nz nx) + 2` vertices, `4 (nx ny + ny nz + nz nx)` faces, comes out.
#[test]
fn chamfered_box_is_closed_manifold_and_oriented() {
    for (nx, ny, nz, c) in [(6, 5, 4, 0), (8, 6, 5, 2), (12, 10, 9, 5), (5, 4, 3, 3)] {
        let b = ChamferedBox::new(nx, ny, nz, c, 0.7).unwrap();
        let m = b.mesh().unwrap();
        let s = &m.synthetic;
        let topo = Topology::new(&s.mesh);
        let name = format!("{nx}x{ny}x{nz} chamfer {c}");
        assert_eq!(topo.inconsistent_edges, 0, "{name}");
        assert_eq!(topo.non_manifold_edge_count(), 0, "{name}");
        assert!(topo.boundary_vertex.iter().all(|&x| !x), "{name}");
        assert!(topo.manifold_vertex.iter().all(|&x| x), "{name}");
        assert_eq!(topo.component_count, 1, "{name}");
        assert_eq!(euler(s, &topo), 2, "{name}");
        assert_eq!(3 * s.mesh.face_count(), 2 * topo.edges.len(), "{name}");
        if c == 0 {
            let a = nx * ny + ny * nz + nz * nx;
            assert_eq!(s.vertex_count(), 2 * a + 2, "{name}");
            assert_eq!(s.mesh.face_count(), 4 * a, "{name}");
        }
        // outward: the enclosed volume (divergence theorem) is the box's minus the chamfer's
        // prism, (nx ny - c^2 / 2) nz h^3; exact up to rounding
        let vol: f64 = s
            .mesh
            .triangles
            .iter()
            .enumerate()
            .map(|(f, _)| {
                let [p, q, r] = s.mesh.corners(f);
                p.coords.dot(&q.coords.cross(&r.coords)) / 6.0
            })
            .sum();
        let h3 = 0.7f64.powi(3);
        let want = ((nx * ny) as f64 - (c * c) as f64 / 2.0) * nz as f64 * h3;
        assert!(
            (vol - want).abs() < 1e-9 * want,
            "{name}: volume {vol} vs {want}"
        );
        let fnormals = face_normals(&s.mesh);
        for (f, t) in s.mesh.triangles.iter().enumerate() {
            for &i in t {
                if let Some(k) = m.face[i as usize] {
                    assert!(
                        (fnormals[f] - m.face_normals[k]).norm() < 1e-12,
                        "{name}: face {f}"
                    );
                    assert_eq!(s.normals[i as usize], m.face_normals[k]);
                }
            }
        }
        // no duplicate positions
        let mut keys: Vec<[i64; 3]> = s
            .mesh
            .positions
            .iter()
            .map(|p| p.coords.map(|x| (x * 1e9).round() as i64).into())
            .collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), s.vertex_count(), "{name}: duplicate vertices");
    }
}

/// Truth, rings and distances of the chamfered box: crease vertices (on two or more faces) are
/// exactly the vertices at distance 0 from a crease and carry no truth; every other vertex has
/// `k1 = k2 = 0`, the face normal, a unit `d1` orthogonal to it and `d1 x d2 = n`. The ring index
/// is tied to the distance: along a path of `ring` edges, each at most `sqrt 2 h` long, the
/// distance to the creases grows by at most the edge's length (it is 1-Lipschitz), so
/// `distance <= sqrt 2 h ring`; and each lattice edge moves a vertex by at most `h` across an
/// axis-aligned crease line and `h / sqrt 2` across the chamfer's, so `distance >= h ring /
/// sqrt 2`; on the faces `x = 0` and `y = 0` (far from the chamfer, crossed at `h` per step)
/// `distance = h ring` exactly. Finally no vertex of another face is closer to a face vertex
/// than its nearest crease (the claim on [`CreaseMesh::distance`]).
#[test]
fn chamfered_box_truth_rings_and_distances() {
    let h = 0.5;
    let b = ChamferedBox::new(14, 12, 10, 5, h).unwrap();
    let m = b.mesh().unwrap();
    let s = &m.synthetic;
    let dihedrals: Vec<f64> = m.creases.iter().map(|c| c.dihedral).collect();
    assert!(dihedrals.iter().any(|&a| (a - PI / 2.0).abs() < 1e-15));
    assert_eq!(
        dihedrals
            .iter()
            .filter(|&&a| (a - 0.75 * PI).abs() < 1e-15)
            .count(),
        2
    );
    let mut per_ring = [0usize; 6];
    for i in 0..m.vertex_count() {
        let d = m.distance[i];
        match m.face[i] {
            None => {
                assert!(d < 1e-12, "crease vertex {i} at distance {d}");
                assert_eq!(m.ring[i], 0);
                assert!(s.curvature[i].is_none() && s.derivatives[i].is_none());
                assert_eq!(s.normals[i], Vec3::zeros());
            }
            Some(f) => {
                assert!(d > 0.5 * h, "face vertex {i} at distance {d}");
                let k = s.curvature[i].unwrap();
                let n = m.face_normals[f];
                assert_eq!((k.k1, k.k2), (0.0, 0.0));
                assert!(k.d1.dot(&n).abs() < 1e-15 && (k.d1.norm() - 1.0).abs() < 1e-15);
                assert!((k.d1.cross(&k.d2) - n).norm() < 1e-15);
                assert_eq!(s.derivatives[i].unwrap().c, [0.0; 4]);
                let r = m.ring[i] as f64;
                assert!(r >= 1.0);
                assert!(
                    d <= 2f64.sqrt() * h * r + 1e-12,
                    "vertex {i}: {d} vs ring {r}"
                );
                assert!(
                    d >= h * r / 2f64.sqrt() - 1e-12,
                    "vertex {i}: {d} vs ring {r}"
                );
                if n.x < -0.5 || n.y < -0.5 {
                    assert!((d - h * r).abs() < 1e-12, "vertex {i}: {d} vs ring {r}");
                }
                per_ring[m.ring[i].min(5)] += 1;
            }
        }
    }
    // rings 1..5 (and beyond) all exist
    assert!(per_ring[1..].iter().all(|&n| n > 0), "{per_ring:?}");
    for i in 0..m.vertex_count() {
        let Some(f) = m.face[i] else { continue };
        let p = s.mesh.positions[i];
        let nearest = (0..m.vertex_count())
            .filter(|&j| m.face[j] != Some(f))
            .map(|j| (s.mesh.positions[j] - p).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest >= m.distance[i] - 1e-12, "vertex {i}");
    }
    // noise keeps the truth and the distances, moves the positions
    let (noisy, sigma) = m.with_noise(&Noise::new(0.02, 3).unwrap()).unwrap();
    assert!(
        (sigma - 0.02 * h).abs() < 1e-15,
        "median edge is h: {sigma}"
    );
    assert_eq!(noisy.ring, m.ring);
    assert_eq!(noisy.distance, m.distance);
    assert_ne!(noisy.synthetic.mesh.positions, s.mesh.positions);
    assert!(ChamferedBox::new(1, 5, 5, 0, 1.0).is_err());
    assert!(ChamferedBox::new(5, 4, 5, 4, 1.0).is_err());
    assert!(ChamferedBox::new(5, 5, 5, 1, 0.0).is_err());
}
