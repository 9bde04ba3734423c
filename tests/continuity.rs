//! Continuity in the input (issue 30, item 5; docs/robustness.md, "Continuity"): a tube
//! thinner than the smallest support gets the status `thin`, a thick one does not.

use curvest::curvature::registry::{create, MethodOptions};
use curvest::field::Status;
use curvest::geometry::{Point3, TriMesh};
use curvest::pipeline::MeshPipeline;
use std::f64::consts::TAU;

/// An open tube of `around` vertices per ring on a circle of radius `rho`, `rings` rings
/// `pitch` apart along z, each quad split in two triangles (outward winding).
fn tube(around: usize, rho: f64, rings: usize, pitch: f64) -> TriMesh {
    let mut p = Vec::new();
    for j in 0..rings {
        for i in 0..around {
            let t = TAU * i as f64 / around as f64;
            p.push(Point3::new(rho * t.cos(), rho * t.sin(), j as f64 * pitch));
        }
    }
    let id = |i: usize, j: usize| (j * around + i % around) as u32;
    let mut f = Vec::new();
    for j in 0..rings - 1 {
        for i in 0..around {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(p, f).unwrap()
}

/// The statuses of the default estimate of `m`, for the vertices at least two rings from
/// either end.
fn interior_statuses(m: &TriMesh, around: usize, rings: usize) -> Vec<Status> {
    let est = create("m-estimation", &MethodOptions::default()).unwrap();
    let field = MeshPipeline::default()
        .run(est.as_ref(), m, None)
        .unwrap()
        .field;
    (2 * around..(rings - 2) * around)
        .map(|v| field.status[v])
        .collect()
}

/// A hexagonal tube of radius 1 with rings 2 apart: the spacing `h` (mean distance to the 6
/// nearest vertices) is `(2 x 1 + 2 x sqrt 3 + 2 x 2) / 6 = 1.58`, so the smallest support
/// radius `1.5 h = 2.37` holds the vertices 120 and 180 degrees around (at `sqrt 3` and 2),
/// whose normals oppose the centre's and which lie behind its tangent plane: every interior
/// vertex is `thin`, and still has an estimate.
#[test]
fn a_tube_thinner_than_the_support_is_thin() {
    let (around, rings) = (6, 10);
    let m = tube(around, 1.0, rings, 2.0);
    let s = interior_statuses(&m, around, rings);
    assert!(s.iter().all(|&x| x == Status::Thin), "{s:?}");
    assert!(Status::Thin.has_estimate());
}

/// A tube of 32 vertices around, its edges about as long as its pitch: the nearest point
/// more than 90 degrees around is `sqrt 2 rho = 7.2` edges away, beyond the largest support
/// radius `5.06 h` (`h` about 1.2 edges), so no vertex is `thin`.
#[test]
fn a_thick_tube_is_not_thin() {
    let (around, rings) = (32, 10);
    let rho = 1.0;
    let m = tube(around, rho, rings, TAU * rho / around as f64);
    let s = interior_statuses(&m, around, rings);
    assert!(s.iter().all(|&x| x != Status::Thin), "{s:?}");
}

/// The hybrid normals' weight of the jet: 0 and 1 outside the band, 1/2 at the threshold,
/// and Lipschitz with constant `1.5 / (2 b)` (the smoothstep's largest slope, 3/2, over the
/// band's width `2 b`).
#[test]
fn the_hybrid_weight_is_a_continuous_ramp() {
    use curvest::geometry::normals::{hybrid_weight, HYBRID_BLEND as B};
    assert_eq!(hybrid_weight(1.0 - B), 0.0);
    assert_eq!(hybrid_weight(1.0 + B), 1.0);
    assert!((hybrid_weight(1.0) - 0.5).abs() < 1e-15);
    assert_eq!(hybrid_weight(f64::NAN), 0.0);
    let d = 1e-4;
    for i in 0..30_000 {
        let r = i as f64 * d;
        let step = (hybrid_weight(r + d) - hybrid_weight(r)).abs();
        assert!(
            step <= 1.5 / (2.0 * B) * d * (1.0 + 1e-9),
            "r = {r}: {step}"
        );
    }
}

/// A small perturbation moves the hybrid normal by O(perturbation): the area-weighted normal
/// of a vertex of a rough paraboloid patch is turned away from the jet's by an angle `theta`
/// from 0 to twice the blend's threshold `T = HYBRID_FACTOR s / l`, in 2,000 steps. With `w`
/// the jet's weight, `n = normalize((1 - w) a + w j)` moves by at most
/// `(|da| + |a - j| |dw|) / |(1 - w) a + w j|` per step: `|da| = dtheta`,
/// `|a - j| <= theta <= 2 T` and `|dw| <= 1.5 dtheta / (2 b T)`, so by at most
/// `(1 + 3 / (2 b)) dtheta / cos T`. A switch would jump by the whole angle `T` = 1,000 steps.
#[test]
fn hybrid_normals_move_continuously_with_the_area_normal() {
    use curvest::geometry::normals::{
        hybrid_normals, jet_fits, vertex_normals, HYBRID_BLEND as B, HYBRID_FACTOR,
    };
    use curvest::geometry::{NormalWeighting, Topology, Vec3};
    let n = 9;
    let mut p = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f64 - 4.0, j as f64 - 4.0);
            // a deterministic roughness of about 1% of the spacing
            let rough = 0.02 * (((i * 7919 + j * 104_729) % 97) as f64 / 97.0 - 0.5);
            p.push(Point3::new(x, y, 0.05 * (x * x + 0.5 * y * y) + rough));
        }
    }
    let mut f = Vec::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let v = (j * n + i) as u32;
            let n = n as u32;
            f.push([v, v + 1, v + n + 1]);
            f.push([v, v + n + 1, v + n]);
        }
    }
    let m = TriMesh::new(p, f).unwrap();
    let topo = Topology::new(&m);
    let c = 4 * n + 4;
    let area = vertex_normals(&m, NormalWeighting::Area);
    let fit = jet_fits(&m, &topo, &area)[c].unwrap();
    let l = (topo.one_ring.row(c).iter())
        .map(|&q| (m.positions[q as usize] - m.positions[c]).norm_squared())
        .sum::<f64>()
        .sqrt()
        / (topo.one_ring.row(c).len() as f64).sqrt();
    let t = HYBRID_FACTOR * fit.height_sd / l;
    assert!(t > 0.0 && t < 0.2, "threshold {t}");
    // the area normal turned away from the jet's about an axis normal to both
    let axis = fit.normal.cross(&Vec3::x()).normalize();
    let steps = 2000;
    let dtheta = 2.0 * t / steps as f64;
    let bound = (1.0 + 3.0 / (2.0 * B)) * dtheta / t.cos();
    let mut prev: Option<Vec3> = None;
    let mut largest: f64 = 0.0;
    for k in 0..=steps {
        let theta = k as f64 * dtheta;
        let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), theta);
        let mut a = area.clone();
        a[c] = rot * fit.normal;
        let h = hybrid_normals(&m, &topo, &a)[c];
        if let Some(q) = prev {
            largest = largest.max((h - q).norm());
        }
        prev = Some(h);
    }
    assert!(largest <= bound, "largest step {largest}, bound {bound}");
}
