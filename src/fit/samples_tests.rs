//! Tests of the samplers and geometric weights, each alone.

use std::collections::BTreeSet;

use nalgebra::{Rotation3, Unit};
use proptest::prelude::*;

use super::*;
use crate::fit::weights::{InverseSquaredDistance, Uniform, VoronoiOverLengthSquared};
use crate::geometry::{MeshGeometry, NormalWeighting, Point3, TriMesh};
use crate::neighborhood::test_meshes::{hex_grid, uv_sphere};
use crate::neighborhood::{
    BruteForceIndex, CloudSupport, MeshSupport, Neighborhood, Pruning, SupportOptions,
    SupportRegion,
};

fn pruned(g: &MeshGeometry, v: usize) -> Neighborhood {
    let s = MeshSupport::new(g, SupportOptions::default());
    let mut scratch = s.scratch();
    let mut nb = Neighborhood::new();
    s.gather(v, &mut scratch, &mut nb);
    Pruning::default().apply(&mut nb);
    nb
}

/// Generating only the kept pairs gives exactly what sampling everything and thinning gives
/// (same samples, same order, same stride) when no pair is degenerate; the edge sampler's
/// default path is the thinning itself.
#[test]
fn thinned_sampling_at_source_equals_sampling_then_thinning() {
    let m = hex_grid(15, 15, 0.5);
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let (mut all, mut direct) = (SampleBuffer::new(), SampleBuffer::new());
    let nb = pruned(&g, 7 * 15 + 7);
    let frame = nb.centre_frame().unwrap();
    let n = nb.len();
    assert!(n * (n - 1) / 2 > 100, "a support with {n} points");
    for budget in [1, 10, 100, 599, n * (n - 1) / 2, 100_000] {
        for sampler in [SamplerKind::Dense, SamplerKind::Edge] {
            sampler.sample(&nb, &frame, &InverseSquaredDistance, &mut all);
            assert_eq!(all.dropped, 0);
            let s_all = crate::fit::thin_samples(&mut all.samples, budget);
            let s_direct =
                sampler.sample_thinned(&nb, &frame, &InverseSquaredDistance, &mut direct, budget);
            assert_eq!(s_all, s_direct, "{} budget {budget}", sampler.name());
            assert_eq!(
                all.samples,
                direct.samples,
                "{} budget {budget}",
                sampler.name()
            );
        }
    }
}

#[test]
fn dense_sampler_gives_every_pair_once() {
    let m = hex_grid(15, 15, 0.5);
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let mut out = SampleBuffer::new();
    for v in [7 * 15 + 7, 0, 3] {
        let nb = pruned(&g, v);
        let n = nb.len();
        let frame = nb.centre_frame().unwrap();
        DenseSampler.sample(&nb, &frame, &InverseSquaredDistance, &mut out);
        assert_eq!(out.len(), n * (n - 1) / 2);
        assert_eq!(out.dropped, 0);
        let pairs: BTreeSet<[u32; 2]> = out.samples.iter().map(|s| s.points).collect();
        assert_eq!(pairs.len(), out.len());
        for s in &out.samples {
            let [i, j] = s.points.map(|x| x as usize);
            assert!(i < j);
            // e = p_j - p_i, in a frame whose n is +z on the flat grid
            let e = nb.offsets[j] - nb.offsets[i];
            assert!((frame.local(&e) - s.a).norm() < 1e-14);
            assert_eq!(s.leverage_candidate, !(nb.core[i] && nb.core[j]));
            let (di, dj) = (nb.distances[i], nb.distances[j]);
            assert!((s.weight - 2.0 / (di * di + dj * dj)).abs() <= 1e-14 * s.weight);
            // the grid is flat with normals +z: no normal variation
            assert_eq!(s.b, Vector2::zeros());
        }
    }
}

#[test]
fn edge_sampler_gives_exactly_the_edges_inside() {
    let m = hex_grid(12, 12, 1.0);
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let mut out = SampleBuffer::new();
    for v in [5 * 12 + 5, 12] {
        let nb = pruned(&g, v);
        EdgeSampler.sample(&nb, &nb.centre_frame().unwrap(), &Uniform, &mut out);
        let inside: BTreeSet<u32> = nb.points.iter().copied().collect();
        let expected: BTreeSet<(u32, u32)> = g
            .topology
            .edges
            .iter()
            .filter(|e| inside.contains(&e.lo) && inside.contains(&e.hi))
            .map(|e| (e.lo, e.hi))
            .collect();
        let got: BTreeSet<(u32, u32)> = out
            .samples
            .iter()
            .map(|s| {
                let (a, b) = (
                    nb.points[s.points[0] as usize],
                    nb.points[s.points[1] as usize],
                );
                (a.min(b), a.max(b))
            })
            .collect();
        assert_eq!(got.len(), out.len());
        assert_eq!(got, expected);
        assert!(out.samples.iter().all(|s| s.weight == 1.0));
    }
}

#[test]
fn edge_sampler_falls_back_to_centre_pairs_on_clouds() {
    let m = hex_grid(9, 9, 1.0);
    let normals = vec![Vec3::z(); m.vertex_count()];
    let index = BruteForceIndex::new(&m.positions);
    let s = CloudSupport::new(&m.positions, &normals, &index, SupportOptions::default()).unwrap();
    let (mut scratch, mut nb, mut out) = (s.scratch(), Neighborhood::new(), SampleBuffer::new());
    s.gather(40, &mut scratch, &mut nb);
    let frame = nb.centre_frame().unwrap();
    EdgeSampler.sample(&nb, &frame, &InverseSquaredDistance, &mut out);
    assert_eq!(out.len(), nb.len() - 1);
    for (k, s) in out.samples.iter().enumerate() {
        assert_eq!(s.points, [0, k as u32 + 1]);
        let d = nb.offsets[k + 1].norm();
        assert!((s.weight - 2.0 / (d * d)).abs() < 1e-14 * s.weight);
        assert_eq!(s.leverage_candidate, !nb.core[k + 1]);
    }
    // core-only centre pairs: the K = 6 nearest (the cloud initial fit, thesis §5.1.4)
    CentrePairSampler { core_only: true }.sample(&nb, &frame, &InverseSquaredDistance, &mut out);
    assert_eq!(out.len(), 6);
    assert!(out.samples.iter().all(|s| !s.leverage_candidate));
}

#[test]
fn coincident_points_are_dropped_and_counted() {
    // a cloud with a duplicate of the centre and a duplicate of another point
    let mut p: Vec<Point3> = hex_grid(6, 6, 1.0).positions;
    p.push(p[14]);
    p.push(p[15]);
    let normals = vec![Vec3::z(); p.len()];
    let index = BruteForceIndex::new(&p);
    let s = CloudSupport::new(&p, &normals, &index, SupportOptions::default()).unwrap();
    let (mut scratch, mut nb, mut out) = (s.scratch(), Neighborhood::new(), SampleBuffer::new());
    s.gather(14, &mut scratch, &mut nb);
    let n = nb.len();
    DenseSampler.sample(
        &nb,
        &nb.centre_frame().unwrap(),
        &InverseSquaredDistance,
        &mut out,
    );
    // the pairs (14, its copy) and (15, its copy) have e = 0
    assert_eq!(out.dropped, 2);
    assert_eq!(out.len(), n * (n - 1) / 2 - 2);
    assert!(out
        .samples
        .iter()
        .all(|s| s.weight.is_finite() && s.a.norm() > 0.0));
}

#[test]
fn voronoi_weight_needs_the_one_ring_sampler() {
    assert!(DenseSampler
        .check_weight(&VoronoiOverLengthSquared)
        .is_err());
    assert!(EdgeSampler
        .check_weight(&WeightKindAlias::VoronoiOverLengthSquared)
        .is_err());
    assert!(DenseSampler.check_weight(&InverseSquaredDistance).is_ok());
    assert!(SamplerKind::Edge.check_weight(&Uniform).is_ok());
    for k in SamplerKind::ALL {
        assert_eq!(SamplerKind::from_name(k.name()).unwrap(), k);
    }
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<DenseSampler>();
    assert_send_sync::<EdgeSampler>();
    assert_send_sync::<SamplerKind>();
    assert_send_sync::<OneRingSampler<'static>>();
    assert_send_sync::<SampleBuffer>();
}

use crate::fit::weights::WeightKind as WeightKindAlias;

/// On a sphere of radius `R` with the exact normals `n = (p - c) / R`, every pair satisfies
/// `n_j - n_i = (p_j - p_i) / R` exactly, so `B = A_t / R` and the model
/// `x = (1/R, 0, 0, 1/R, 0)` has zero residual for every sample of every sampler; a sign error
/// (in `e`, `dn` or the frame) or mismatched pair would break it by `O(|e| / R)`, here ~0.1.
/// Rounding: coordinates are ~6 (centre (1, 2, 3), R = 2), so offsets carry errors of a few
/// `eps * 6 ~ 1e-15`, normals a few `eps`; `1e-13` bounds the ~10 roundings with margin.
#[test]
fn exact_sphere_normals_give_b_equal_a_over_r() {
    let c = Point3::new(1.0, 2.0, 3.0);
    let r = 2.0;
    let m = uv_sphere(c, r, 14, 28);
    let normals: Vec<Vec3> = m.positions.iter().map(|p| (p - c).normalize()).collect();
    let g = MeshGeometry::with_normals(&m, normals.clone()).unwrap();
    let x = [1.0 / r, 0.0, 0.0, 1.0 / r, 0.0];
    let check = |out: &SampleBuffer, what: &str| {
        assert!(!out.is_empty());
        let mut longest: f64 = 0.0;
        for s in &out.samples {
            let at = Vector2::new(s.a.x, s.a.y);
            assert!((s.b - at / r).norm() < 1e-13, "{what}: {s:?}");
            assert!(s.residual(&x) < 1e-13);
            longest = longest.max(at.norm());
        }
        assert!(longest > 0.2, "{what}: samples too short to test anything");
    };
    let mut out = SampleBuffer::new();
    let one_ring = OneRingSampler::new(&g);
    for v in [0, 5, 100, 200, 391] {
        let nb = pruned(&g, v);
        let frame = nb.centre_frame().unwrap();
        DenseSampler.sample(&nb, &frame, &InverseSquaredDistance, &mut out);
        check(&out, "dense");
        EdgeSampler.sample(&nb, &frame, &InverseSquaredDistance, &mut out);
        check(&out, "edge");
        one_ring.sample(v, &frame, &VoronoiOverLengthSquared, &mut out);
        check(&out, "one-ring");
    }
    // the same on the vertices as a point cloud
    let index = BruteForceIndex::new(&m.positions);
    let s = CloudSupport::new(&m.positions, &normals, &index, SupportOptions::default()).unwrap();
    let (mut scratch, mut nb) = (s.scratch(), Neighborhood::new());
    for v in [0, 150, 300] {
        s.gather(v, &mut scratch, &mut nb);
        Pruning::default().apply(&mut nb);
        DenseSampler.sample(
            &nb,
            &nb.centre_frame().unwrap(),
            &InverseSquaredDistance,
            &mut out,
        );
        check(&out, "cloud dense");
    }
}

/// The fan of the hand computation: centre 0 at the origin, neighbours A = (1, 0), B = (0, 1),
/// C = (-2, 0), D = (2, -1) and E = (0.5, 0) in the plane z = 0, faces
/// F1 = (0, A, B), F2 = (0, B, C), F3 = (0, C, D), F4 = (0, D, A) and the degenerate
/// F5 = (0, E, A) (zero area).
///
/// Mixed Voronoi areas at the centre (Meyer et al. 2003):
/// * F1, right isosceles with the right angle at 0: the Voronoi region is the square
///   0.5 x 0.5, VA = 1/4;
/// * F2, right angle at 0 with legs 1 and 2: the rectangle 0.5 x 1, VA = 1/2;
/// * F3, obtuse at 0 (C . D = -4 < 0), area |C x D| / 2 = 1: VA = area / 2 = 1/2;
/// * F4, obtuse at A ((0 - A) . (D - A) = -1 < 0), area 1/2: VA = area / 4 = 1/8.
///
/// Incident edges, W = (VA of the two faces sharing it) / l^2: 0A: (1/4 + 1/8) / 1 = 3/8;
/// 0B: (1/4 + 1/2) / 1 = 3/4; 0C: (1/2 + 1/2) / 4 = 1/4; 0D: (1/2 + 1/8) / 5 = 1/8; 0E lies
/// only on F5, so it gives no sample. Opposite edges, W = VA / l^2: AB: (1/4) / 2 = 1/8;
/// BC: (1/2) / 5 = 1/10; CD: (1/2) / 17 = 1/34; DA: (1/8) / 2 = 1/16.
#[test]
fn one_ring_weights_match_hand_computation() {
    let p = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
        Point3::new(-2.0, 0.0, 0.0),
        Point3::new(2.0, -1.0, 0.0),
        Point3::new(0.5, 0.0, 0.0),
    ];
    let m = TriMesh::new(
        p,
        vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1], [0, 5, 1]],
    )
    .unwrap();
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let frame = g.frame(0).unwrap();
    let mut out = SampleBuffer::new();
    OneRingSampler::new(&g).sample(0, &frame, &VoronoiOverLengthSquared, &mut out);
    let expected: [([u32; 2], f64); 8] = [
        ([0, 1], 3.0 / 8.0),
        ([0, 2], 3.0 / 4.0),
        ([0, 3], 1.0 / 4.0),
        ([0, 4], 1.0 / 8.0),
        ([1, 2], 1.0 / 8.0),
        ([2, 3], 1.0 / 10.0),
        ([3, 4], 1.0 / 34.0),
        ([4, 1], 1.0 / 16.0),
    ];
    assert_eq!(out.skipped_faces, 1);
    assert_eq!(out.dropped, 0);
    assert_eq!(out.len(), expected.len());
    for (pts, w) in expected {
        let s = out
            .samples
            .iter()
            .find(|s| s.points == pts)
            .unwrap_or_else(|| panic!("no sample {pts:?}"));
        // a handful of roundings of numbers of order 1
        assert!((s.weight - w).abs() < 1e-15, "{pts:?}: {} vs {w}", s.weight);
        let e = m.positions[pts[1] as usize] - m.positions[pts[0] as usize];
        assert_eq!(s.a, frame.local(&e));
        assert!(!s.leverage_candidate);
    }
}

/// A curved, irregular patch: a hexagonal grid lifted to z = 0.1 x^2 - 0.05 y^2 + 0.02 x y,
/// its vertices jittered deterministically.
fn curved_patch() -> TriMesh {
    let mut m = hex_grid(11, 11, 0.6);
    let mid = m.positions[5 * 11 + 5];
    for (i, q) in m.positions.iter_mut().enumerate() {
        let s = (i as f64 * 78.233).sin() * 43758.5453;
        let f = s - s.floor();
        let (x, y) = (
            q.x - mid.x + 0.08 * (f - 0.5),
            q.y - mid.y + 0.08 * (0.5 - f * f),
        );
        *q = Point3::new(x, y, 0.1 * x * x - 0.05 * y * y + 0.02 * x * y);
    }
    m
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Rotating and translating the mesh (and the frame with it) leaves every sample's local
    /// coordinates, normal variation and weight unchanged up to rounding. Coordinates reach
    /// ~|t| + 4 <= 22, so rounding errors of positions are ~22 eps ~ 5e-15 and grow through a
    /// few operations (the rotation, differences, face normals over edges ~0.6 long: relative
    /// error ~ 22 eps / 0.6 ~ 1e-14 in B); 1e-11 bounds them with margin, while any
    /// dependence on the world axes would show at O(1).
    #[test]
    fn samples_are_invariant_under_rigid_motions(
        axis in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
        angle in 0.0..std::f64::consts::TAU,
        t in (-15.0..15.0f64, -15.0..15.0f64, -15.0..15.0f64),
    ) {
        let axis = Vec3::new(axis.0, axis.1, axis.2 + 1e-3);
        prop_assume!(axis.norm() > 0.1);
        let rot = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
        let t = Vec3::new(t.0, t.1, t.2);
        let m = curved_patch();
        let moved = TriMesh::new(
            m.positions.iter().map(|p| rot * p + t).collect(),
            m.triangles.clone(),
        ).unwrap();
        let g = MeshGeometry::new(&m, NormalWeighting::Area);
        let h = MeshGeometry::new(&moved, NormalWeighting::Area);
        let (mut o1, mut o2) = (SampleBuffer::new(), SampleBuffer::new());
        for v in [5 * 11 + 5, 3 * 11 + 7, 0] {
            let nb1 = pruned(&g, v);
            let nb2 = pruned(&h, v);
            prop_assert_eq!(&nb1.points, &nb2.points);
            let f1 = nb1.centre_frame().unwrap();
            let f2 = crate::geometry::Frame::from_normal_and_tangent(nb2.normals[0], rot * f1.u);
            for kind in SamplerKind::ALL {
                kind.sample(&nb1, &f1, &InverseSquaredDistance, &mut o1);
                kind.sample(&nb2, &f2, &InverseSquaredDistance, &mut o2);
                prop_assert_eq!(o1.len(), o2.len());
                prop_assert!(o1.len() > 10);
                for (s1, s2) in o1.samples.iter().zip(&o2.samples) {
                    prop_assert_eq!(s1.points, s2.points);
                    prop_assert!((s1.a - s2.a).norm() < 1e-11, "{:?} {:?}", s1, s2);
                    prop_assert!((s1.b - s2.b).norm() < 1e-11, "{:?} {:?}", s1, s2);
                    prop_assert!((s1.weight - s2.weight).abs() < 1e-11 * s1.weight);
                    prop_assert_eq!(s1.leverage_candidate, s2.leverage_candidate);
                }
            }
            // and the one-ring sampler
            OneRingSampler::new(&g).sample(v, &f1, &VoronoiOverLengthSquared, &mut o1);
            OneRingSampler::new(&h).sample(v, &f2, &VoronoiOverLengthSquared, &mut o2);
            prop_assert_eq!(o1.len(), o2.len());
            for (s1, s2) in o1.samples.iter().zip(&o2.samples) {
                prop_assert!((s1.a - s2.a).norm() < 1e-11);
                prop_assert!((s1.b - s2.b).norm() < 1e-11);
                prop_assert!((s1.weight - s2.weight).abs() < 1e-11 * s1.weight);
            }
        }
    }
}

/// Throughput on a regular grid of ~100K vertices (run with
/// `cargo test --release --lib sampling_throughput -- --ignored --nocapture`). The environment
/// variable `CURVEST_PHASE` (`setup`, `gather`, `dense`, `edge`; default all) restricts it to one
/// phase, so that `perf stat` can measure the CPU time of each on a loaded machine.
#[test]
#[ignore]
fn sampling_throughput_100k() {
    use rayon::prelude::*;
    use std::time::Instant;
    let phase = std::env::var("CURVEST_PHASE").unwrap_or_default();
    let n = 317;
    let m = hex_grid(n, n, 1.0);
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let support = MeshSupport::new(&g, SupportOptions::default());
    let nv = m.vertex_count();
    let threads = rayon::current_num_threads();
    if phase.is_empty() || phase == "gather" {
        let t0 = Instant::now();
        let sizes: usize = (0..nv)
            .into_par_iter()
            .map_init(
                || (support.scratch(), Neighborhood::new()),
                |(s, nb), v| {
                    support.gather(v, s, nb);
                    Pruning::default().apply(nb);
                    nb.len()
                },
            )
            .sum();
        println!(
            "{nv} vertices, {threads} threads: gather + prune {:.3} s, mean support {:.1} points",
            t0.elapsed().as_secs_f64(),
            sizes as f64 / nv as f64
        );
    }
    for kind in SamplerKind::ALL {
        if !(phase.is_empty() || phase == kind.name()) {
            continue;
        }
        let t0 = Instant::now();
        let (count, check): (usize, f64) = (0..nv)
            .into_par_iter()
            .map_init(
                || (support.scratch(), Neighborhood::new(), SampleBuffer::new()),
                |(s, nb, out), v| {
                    support.gather(v, s, nb);
                    Pruning::default().apply(nb);
                    let frame = nb.centre_frame().unwrap();
                    kind.sample(nb, &frame, &InverseSquaredDistance, out);
                    (out.len(), out.samples.iter().map(|s| s.weight).sum::<f64>())
                },
            )
            .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        println!(
            "{}: {count} samples ({:.1} per vertex), gather + prune + sample {:.3} s \
             (checksum {check:.3e})",
            kind.name(),
            count as f64 / nv as f64,
            t0.elapsed().as_secs_f64()
        );
    }
}
