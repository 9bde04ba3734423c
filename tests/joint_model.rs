//! The joint normal-variation model ([`FitModel::Joint`], `src/curvature/joint.rs`) inside the
//! robust fit: its order of accuracy against the plain model of thesis eq. 4.5, and the
//! similarity invariance of both models under the fixed and the adaptive support.

mod common;

use common::*;
use curvest::curvature::{Adaptive, CurvatureEstimator, MEstimation, Surface};
use curvest::fit::FitModel;
use curvest::geometry::{MeshGeometry, NormalWeighting};
use curvest::synthetic::testing::similarity3;
use curvest::synthetic::{regular_grid, tessellate, Noise, SurfaceKind, Tessellation, Torus};
use proptest::prelude::*;

/// RMS of `H - H_true` at the boundary vertices of a regular tessellation of `kind` with about
/// `faces` faces, with the surface's exact normals (so that only the fit's model is measured,
/// not the normals' discretisation).
fn boundary_rms_h(kind: SurfaceKind, faces: usize, est: &dyn CurvatureEstimator) -> f64 {
    let m = tessellate(kind.surface().as_ref(), Tessellation::Regular, faces, 0).unwrap();
    let g = MeshGeometry::with_normals(&m.mesh, m.normals.clone()).unwrap();
    let f = est.estimate(Surface::Mesh(&g)).unwrap();
    let mut on = vec![false; m.vertex_count()];
    for e in g.topology.boundary_edges() {
        on[e.lo as usize] = true;
        on[e.hi as usize] = true;
    }
    let mut sum = 0.0;
    let mut n = 0usize;
    for (i, v) in f.values.iter().enumerate() {
        if let (true, Some(v), Some(t)) = (on[i], v, &m.curvature[i]) {
            sum += (v.mean() - t.mean()).powi(2);
            n += 1;
        }
    }
    assert!(n > 50, "{n} boundary vertices");
    (sum / n as f64).sqrt()
}

/// Order of accuracy where the support is one-sided: at a boundary vertex the support is a
/// half disc, its pairs' weighted mean midpoint `m_bar` is a fixed fraction of the radius
/// `r = 3 h`, and the plain model's estimate is `S + C(m_bar, .)` plus `O(r^2)`: first order in
/// `h`. The joint model fits `C`, which leaves the `O(r^2)` terms: second order. Refining from
/// about 2,000 to 8,000 faces halves `h`, so the error falls about 2x for the plain model and
/// about 4x for the joint one. Asserted: the plain ratio below 3 and the joint ratio above 3
/// (the midpoint between the two orders), on two surfaces whose `C` does not vanish, and the
/// joint error below the plain one at both resolutions. The same for the one-step refit
/// ([`FitModel::JointRefit`]): a weighted least-squares fit of a model exact to `O(r^2)` in
/// the normals is second order whatever its (positive, bounded) weights, here the plain
/// fit's final IRLS weights.
#[test]
fn joint_model_is_second_order_on_one_sided_supports() {
    let plain = MEstimation::thesis();
    for kind in [SurfaceKind::MonkeySaddle, SurfaceKind::Helicoid] {
        let p = [2000, 8000].map(|f| boundary_rms_h(kind, f, &plain));
        let rp = p[0] / p[1];
        assert!(rp < 3.0, "{}: plain ratio {rp}", kind.name());
        for model in [FitModel::Joint, FitModel::JointRefit] {
            let joint = MEstimation::thesis().with_fit_model(model);
            let j = [2000, 8000].map(|f| boundary_rms_h(kind, f, &joint));
            let rj = j[0] / j[1];
            eprintln!(
                "{}: plain {:.3e} -> {:.3e} ({rp:.2}), {} {:.3e} -> {:.3e} ({rj:.2})",
                kind.name(),
                p[0],
                p[1],
                model.name(),
                j[0],
                j[1]
            );
            assert!(rj > 3.0, "{} {}: ratio {rj}", kind.name(), model.name());
            assert!(
                j[0] < p[0] && j[1] < p[1],
                "{} {}",
                kind.name(),
                model.name()
            );
        }
    }
}

fn run(
    est: &dyn CurvatureEstimator,
    m: &curvest::geometry::TriMesh,
) -> curvest::field::CurvatureField {
    let g = MeshGeometry::new(m, NormalWeighting::Area);
    est.estimate(Surface::Mesh(&g)).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    /// Rotation, translation and scale: the midpoints are taken in the centre's frame in units
    /// of the local spacing and the radii relative to it, so the joint fit is equivariant up to
    /// rounding; the tolerance is tests/m_estimation.rs's (1e-7 relative: IRLS runs in two
    /// coordinate systems may stop one iteration apart at the relative tolerance 1e-10). Both
    /// models, for the fixed support and for the adaptive one at the same IRLS tolerance (its
    /// default, 1e-6, would let two runs differ by about that much). The adaptive rule compares
    /// fits entry by entry, so it needs a tangent basis that turns with the mesh (the initial
    /// estimate's principal one, `principal_basis` in src/curvature/m_estimation.rs; with the
    /// frame's arbitrary basis a pure rotation moved a torus vertex's k1 by 1.3e-4).
    #[test]
    fn fits_similarity_invariance(t in similarity3()) {
        let m = regular_grid(&Torus::default(), 20, 10).unwrap();
        let m = m.with_noise(&Noise::new(0.02, 4).unwrap()).unwrap().0;
        let tm = t.apply_mesh(&m);
        for model in FitModel::ALL {
            let fixed = MEstimation::thesis().with_fit_model(model);
            let adaptive = MEstimation::thesis()
                .with_support_selector(Adaptive::DEFAULT.with_tolerance(None).unwrap())
                .with_fit_model(model);
            check_similarity(&run(&fixed, &m.mesh), &run(&fixed, &tm.mesh), &t, 1e-7)?;
            check_similarity(&run(&adaptive, &m.mesh), &run(&adaptive, &tm.mesh), &t, 1e-7)?;
        }
    }
}

/// The refit's trust region ([`curvest::fit::joint::refit_within_trust`]): a change of
/// the shape operator up to half of the plain fit's Frobenius norm passes, beyond it fails; the
/// verdict does not depend on the units (both operators scaled) nor on the tangent basis (both
/// rotated, `S -> R S R^T`), since `a^2 + 2 b^2 + d^2 = k1^2 + k2^2`; a plain fit of 0 admits no
/// change, and a non-finite refit none.
#[test]
fn refit_trust_region_is_relative_and_basis_free() {
    use curvest::fit::joint::{refit_within_trust, REFIT_MAX_CHANGE};
    let plain = [1.0, 0.5, -2.0];
    let norm = |s: [f64; 3]| (s[0] * s[0] + 2.0 * s[1] * s[1] + s[2] * s[2]).sqrt();
    let dir = [0.3, -0.2, 0.6];
    let step = |t: f64| {
        let f = t * REFIT_MAX_CHANGE * norm(plain) / norm(dir);
        [
            plain[0] + f * dir[0],
            plain[1] + f * dir[1],
            plain[2] + f * dir[2],
        ]
    };
    let rotate = |s: [f64; 3], th: f64| {
        let (c, n) = (th.cos(), th.sin());
        // R S R^T for S = [[a, b], [b, d]] and R the rotation by th
        let a = c * c * s[0] - 2.0 * c * n * s[1] + n * n * s[2];
        let b = c * n * (s[0] - s[2]) + (c * c - n * n) * s[1];
        let d = n * n * s[0] + 2.0 * c * n * s[1] + c * c * s[2];
        [a, b, d]
    };
    for (t, inside) in [(0.0, true), (0.98, true), (1.02, false), (3.0, false)] {
        let refit = step(t);
        assert_eq!(refit_within_trust(plain, refit), inside, "t {t}");
        let scaled = |s: [f64; 3]| s.map(|x| 7.5 * x);
        assert_eq!(refit_within_trust(scaled(plain), scaled(refit)), inside);
        for th in [0.3, 1.1, 2.9] {
            assert_eq!(
                refit_within_trust(rotate(plain, th), rotate(refit, th)),
                inside,
                "t {t}, rotation {th}"
            );
        }
    }
    assert!(refit_within_trust([0.0; 3], [0.0; 3]));
    assert!(!refit_within_trust([0.0; 3], [1e-12, 0.0, 0.0]));
    assert!(!refit_within_trust(plain, [f64::NAN, 0.5, -2.0]));
    assert!(!refit_within_trust(plain, [f64::INFINITY, 0.5, -2.0]));
}
