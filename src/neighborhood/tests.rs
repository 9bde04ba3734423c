//! Tests of the neighbourhood stage, each part alone.

use std::collections::BTreeSet;

use super::test_meshes::hex_grid;
use super::*;
use crate::geometry::{MeshGeometry, NormalWeighting, Point3, TriMesh, Vec3};

fn gather(g: &MeshGeometry, v: usize, opts: SupportOptions) -> Neighborhood {
    let s = MeshSupport::new(g, opts);
    let mut scratch = s.scratch();
    let mut nb = Neighborhood::new();
    s.gather(v, &mut scratch, &mut nb);
    nb
}

/// Brute force: every vertex within `r` of `v` (the same arithmetic as the provider,
/// `|p - p_v|^2 <= r^2`, so boundary cases decide alike), plus the one-ring, plus the `k`
/// nearest vertices (by distance, then index) over the whole mesh.
fn brute_force_support_k(g: &MeshGeometry, v: usize, r: f64, k: usize) -> BTreeSet<u32> {
    let p = &g.mesh.positions;
    let mut s: BTreeSet<u32> = (0..p.len() as u32)
        .filter(|&i| (p[i as usize] - p[v]).norm_squared() <= r * r)
        .collect();
    s.extend(g.topology.one_ring.row(v));
    let mut d: Vec<(f64, u32)> = (0..p.len())
        .filter(|&i| i != v)
        .map(|i| ((p[i] - p[v]).norm(), i as u32))
        .collect();
    d.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    s.extend(d.iter().take(k).map(|x| x.1));
    s
}

fn brute_force_support(g: &MeshGeometry, v: usize, r: f64) -> BTreeSet<u32> {
    brute_force_support_k(g, v, r, 0)
}

#[test]
fn grid_support_is_the_ball_plus_one_ring() {
    let m = hex_grid(15, 15, 0.7);
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    // interior, boundary and corner vertices
    let centres = [7 * 15 + 7, 7, 15 * 7, 0, 15 * 15 - 1, 3 * 15 + 4];
    for factor in [3.0, 2.5, 1.7, 0.5] {
        let opts = SupportOptions::default().with_factor(factor).unwrap();
        for &v in &centres {
            let nb = gather(&g, v, opts);
            assert_eq!(nb.points[0] as usize, v);
            let got: BTreeSet<u32> = nb.points.iter().copied().collect();
            assert_eq!(got.len(), nb.len(), "duplicate entries");
            // on a single flat sheet growing over edges finds the whole ball
            let expected = brute_force_support_k(&g, v, nb.radius, 6);
            assert_eq!(got, expected, "v {v} factor {factor}");
            // the core is exactly the centre and its one-ring
            let core: BTreeSet<u32> = (0..nb.len())
                .filter(|&k| nb.core[k])
                .map(|k| nb.points[k])
                .collect();
            let mut ring: BTreeSet<u32> = g.topology.one_ring.row(v).iter().copied().collect();
            ring.insert(v as u32);
            assert_eq!(core, ring);
            // offsets are positions relative to the centre
            for k in 0..nb.len() {
                let d = m.positions[nb.points[k] as usize] - m.positions[v];
                assert_eq!(nb.offsets[k], d);
            }
        }
    }
    // an interior vertex of the regular grid: its 6 nearest are its one-ring at distance l, so
    // h = l up to the rounding of six unit-ish lengths (a few ulp of 0.7)
    let nb = gather(&g, 7 * 15 + 7, SupportOptions::default());
    assert!((nb.mean_knn_distance - 0.7).abs() < 1e-14);
    assert!((nb.radius - 2.1).abs() < 1e-13);
    // factor 0.5: the ball holds only the centre, so the region is the centre plus one-ring
    let nb = gather(
        &g,
        7 * 15 + 7,
        SupportOptions::default().with_factor(0.5).unwrap(),
    );
    assert_eq!(nb.len(), 7);
}

#[test]
fn mesh_edges_are_exactly_the_edges_inside() {
    let m = hex_grid(12, 12, 1.0);
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    for v in [5 * 12 + 6, 0, 11] {
        let nb = gather(&g, v, SupportOptions::default());
        let inside: BTreeSet<u32> = nb.points.iter().copied().collect();
        let expected: BTreeSet<(u32, u32)> = g
            .topology
            .edges
            .iter()
            .filter(|e| inside.contains(&e.lo) && inside.contains(&e.hi))
            .map(|e| (e.lo, e.hi))
            .collect();
        let got: BTreeSet<(u32, u32)> = nb
            .edges
            .iter()
            .map(|e| {
                let (a, b) = (nb.points[e[0] as usize], nb.points[e[1] as usize]);
                (a.min(b), a.max(b))
            })
            .collect();
        assert_eq!(got.len(), nb.edges.len());
        assert_eq!(got, expected);
        assert!(nb.edges.iter().all(|e| e[0] < e[1]));
        assert!(nb.edges.windows(2).all(|w| w[0][0] <= w[1][0]));
    }
}

/// Dijkstra on the regular triangular lattice of spacing `l`: a displacement
/// `P = a e1 + b e2` (`e1 = (l, 0)`, `e2 = (l/2, l sqrt(3)/2)`, integers `a, b`) has edge-path
/// length `l (|a| + |b|)` if `a b >= 0` and `l max(|a|, |b|)` otherwise (the lattice's hexagonal
/// norm), which lies between `|P|` and `2/sqrt(3) |P|`. The optimal path runs along the sides of
/// a parallelogram whose corners are no farther than `|P|` from the centre, so restricting the
/// search to the support ball does not lengthen it. The only error is rounding: a path of at
/// most ~8 edges sums lengths each within a few ulp, so 1e-13 is ample and still far below the
/// 0.15 l gap between the norms.
#[test]
fn dijkstra_on_flat_grid_is_the_lattice_norm() {
    let l = 0.3;
    let nx = 17;
    let m = hex_grid(nx, nx, l);
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let c = 8 * nx + 8;
    let nb = gather(&g, c, SupportOptions::default());
    assert!(nb.len() > 30);
    let mut reached_far = false;
    for k in 0..nb.len() {
        let p = nb.points[k] as usize;
        let (a, b) = (
            (p % nx) as i64 - (c % nx) as i64,
            (p / nx) as i64 - (c / nx) as i64,
        );
        let lattice = if a * b >= 0 {
            (a.abs() + b.abs()) as f64
        } else {
            a.abs().max(b.abs()) as f64
        } * l;
        let d = nb.distances[k];
        let e = nb.offsets[k].norm();
        assert!((d - lattice).abs() < 1e-13, "{a} {b}: {d} vs {lattice}");
        assert!(d >= e - 1e-13 && d <= 2.0 / 3f64.sqrt() * e + 1e-13);
        reached_far |= a.abs() + b.abs() >= 3;
    }
    assert!(reached_far);
}

#[test]
fn dijkstra_alone() {
    // a square with a diagonal and a dangling far point
    let p = [
        Vec3::zeros(),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(9.0, 9.0, 9.0),
    ];
    let mut w = LocalDijkstra::new();
    let mut d = Vec::new();
    w.distances_from_first(&p, &[[0, 1], [1, 2], [2, 3], [3, 0], [2, 0]], &mut d);
    assert_eq!(d[..4], [0.0, 1.0, 2f64.sqrt(), 1.0]);
    assert_eq!(d[4], f64::INFINITY);
    // reuse with fewer points and other edges
    w.distances_from_first(&p[..3], &[[2, 1], [1, 0]], &mut d);
    assert_eq!(d, vec![0.0, 1.0, 2.0]);
    w.distances_from_first(&[], &[], &mut d);
    assert!(d.is_empty());
}

/// Two parallel sheets 0.5 l apart: a Euclidean ball around a vertex of one sheet holds many
/// vertices of the other, the region grown over edges none.
#[test]
fn other_sheets_are_not_included() {
    let a = hex_grid(9, 9, 1.0);
    let n = a.vertex_count() as u32;
    let mut p = a.positions.clone();
    p.extend(a.positions.iter().map(|q| q + Vec3::new(0.0, 0.0, 0.5)));
    let mut t = a.triangles.clone();
    t.extend(a.triangles.iter().map(|f| f.map(|i| i + n)));
    let m = TriMesh::new(p, t).unwrap();
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let v = 4 * 9 + 4;
    let nb = gather(&g, v, SupportOptions::default());
    assert!(nb.points.iter().all(|&x| x < n));
    let ball = brute_force_support(&g, v, nb.radius);
    assert!(ball.iter().filter(|&&x| x >= n).count() > 20);
}

#[test]
fn isolated_vertex_and_small_components() {
    let mut m = hex_grid(2, 2, 1.0); // 4 vertices, 2 faces
    m.positions.push(Point3::new(5.0, 5.0, 0.0));
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let nb = gather(&g, 4, SupportOptions::default());
    assert_eq!(nb.points, vec![4]);
    assert_eq!((nb.mean_knn_distance, nb.radius), (0.0, 0.0));
    assert!(nb.edges.is_empty() && nb.has_edges);
    // fewer than K = 6 other vertices: h is the mean over the 3 there are
    let nb = gather(&g, 0, SupportOptions::default());
    assert_eq!(nb.len(), 4);
    let expected = (1.0 + 1.0 + 3f64.sqrt()) / 3.0;
    assert!((nb.mean_knn_distance - expected).abs() < 1e-15);
}

/// A one-ring vertex outside the ball is kept (it is core) but not grown from: a vertex close to
/// the centre in space but reachable only through it stays out.
#[test]
fn one_ring_outside_the_ball_is_kept_not_grown() {
    let p = vec![
        Point3::new(0.0, 0.0, 0.0),   // 0: centre
        Point3::new(1.0, 0.0, 0.0),   // 1
        Point3::new(0.0, 1.0, 0.0),   // 2
        Point3::new(10.0, -1.0, 0.0), // 3: one-ring, far
        Point3::new(0.5, -1.5, 0.0),  // 4: near in space, only connected through 3
        Point3::new(10.0, -5.0, 0.0), // 5
    ];
    let m = TriMesh::new(p, vec![[0, 1, 2], [0, 3, 1], [3, 4, 5]]).unwrap();
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    // K = 2: h = 1 (vertices 1 and 2), r = 3, which holds vertex 4 but not vertex 3
    let nb = gather(&g, 0, SupportOptions::default().with_knn(2).unwrap());
    assert_eq!(nb.mean_knn_distance, 1.0);
    assert_eq!(
        nb.points.iter().copied().collect::<BTreeSet<_>>(),
        BTreeSet::from([0, 1, 2, 3])
    );
    assert_eq!(nb.core, vec![true; 4]);
    assert!(brute_force_support(&g, 0, nb.radius).contains(&4));
}

/// An 11 x 11 hex grid with vertex (7, 5) folded over its neighbour (6, 5): moved 1.5 units in
/// -x it lands between the centre (5, 5) and (6, 5), and faces it shares with its neighbours
/// flip. Returns the mesh, the centre and the folded vertex.
fn folded_grid() -> (TriMesh, usize, usize) {
    let nx = 11;
    let mut m = hex_grid(nx, nx, 1.0);
    let fold = 5 * nx + 7;
    m.positions[fold].x -= 1.5;
    (m, 5 * nx + 5, fold)
}

#[test]
fn pruning_removes_folded_over_and_normal_less_points() {
    let (m, v, fold) = folded_grid();
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let flipped = g
        .topology
        .vertex_faces
        .row(fold)
        .iter()
        .filter(|&&f| g.face_normals[f as usize].z < 0.0)
        .count();
    assert!(flipped > 0);
    // the thesis's rule (the default guard is tested below)
    let mut nb = gather(&g, v, SupportOptions::default().with_robust_normals(false));
    let n0 = nb.len();
    let k = nb.points.iter().position(|&x| x as usize == fold).unwrap();
    assert!(nb.min_cos[k] < 0.0);
    // the neighbours of the folded vertex share flipped faces too and are pruned as well: the
    // rule is "any incident face past 90 degrees"
    let expected: BTreeSet<u32> = nb
        .points
        .iter()
        .copied()
        .filter(|&x| {
            x as usize == v
                || g.topology
                    .vertex_faces
                    .row(x as usize)
                    .iter()
                    .all(|&f| g.face_normals[f as usize].dot(&g.vertex_normals[v]) >= 0.0)
                    && g.vertex_normals[x as usize].dot(&g.vertex_normals[v]) >= 0.0
        })
        .collect();
    let edges_before: BTreeSet<(u32, u32)> = nb
        .edges
        .iter()
        .map(|e| (nb.points[e[0] as usize], nb.points[e[1] as usize]))
        .collect();
    let removed = Pruning::default().apply(&mut nb);
    assert!(removed >= 1);
    assert_eq!(nb.len(), n0 - removed);
    assert!(!nb.points.contains(&(fold as u32)));
    assert_eq!(nb.points.iter().copied().collect::<BTreeSet<_>>(), expected);
    // arrays stay parallel and consistent, edges renumbered to the surviving entries
    assert_eq!(nb.offsets.len(), nb.len());
    assert_eq!(nb.distances.len(), nb.len());
    assert_eq!(nb.min_cos.len(), nb.len());
    for k in 0..nb.len() {
        assert_eq!(
            nb.offsets[k],
            m.positions[nb.points[k] as usize] - m.positions[v]
        );
    }
    let edges_after: BTreeSet<(u32, u32)> = nb
        .edges
        .iter()
        .map(|e| (nb.points[e[0] as usize], nb.points[e[1] as usize]))
        .collect();
    let survivors: BTreeSet<(u32, u32)> = edges_before
        .into_iter()
        .filter(|(a, b)| expected.contains(a) && expected.contains(b))
        .collect();
    assert_eq!(edges_after, survivors);

    // with 180 degrees nothing that has a normal is pruned
    let mut nb = gather(&g, v, SupportOptions::default());
    assert_eq!(
        Pruning::default()
            .with_max_angle(180.0)
            .unwrap()
            .apply(&mut nb),
        0
    );
}

#[test]
fn pruning_uses_the_vertex_normal_too() {
    let nx = 9;
    let m = hex_grid(nx, nx, 1.0);
    let v = 4 * nx + 4;
    let flipped = 4 * nx + 6;
    let none = 6 * nx + 4;
    let mut normals = vec![Vec3::z(); m.vertex_count()];
    // a normal 100 degrees from the centre's, and a vertex with no normal
    let t = 100f64.to_radians();
    normals[flipped] = Vec3::new(t.sin(), 0.0, t.cos());
    normals[none] = Vec3::zeros();
    // and one at 80 degrees, which stays
    let kept = 2 * nx + 4;
    let t = 80f64.to_radians();
    normals[kept] = Vec3::new(0.0, t.sin(), t.cos());
    let g = MeshGeometry::with_normals(&m, normals).unwrap();
    let mut nb = gather(&g, v, SupportOptions::default());
    for x in [flipped, none, kept] {
        assert!(nb.points.contains(&(x as u32)));
    }
    assert_eq!(Pruning::default().apply(&mut nb), 2);
    assert!(!nb.points.contains(&(flipped as u32)) && !nb.points.contains(&(none as u32)));
    assert!(nb.points.contains(&(kept as u32)));
    // at 75 degrees the 80-degree point goes too
    let mut nb = gather(&g, v, SupportOptions::default());
    assert_eq!(
        Pruning::default()
            .with_max_angle(75.0)
            .unwrap()
            .apply(&mut nb),
        3
    );
}

#[test]
fn replaced_centre_normal_only_past_forty_five_degrees() {
    let tilted = |deg: f64| {
        let t = deg.to_radians();
        Vec3::new(t.sin(), 0.0, t.cos())
    };
    // the sum of a core's normals, here four along +z
    let core = 4.0 * Vec3::z();
    // within 45 degrees of the mean (here exactly +z) the centre keeps its normal
    for deg in [0.0, 30.0, 44.0] {
        assert_eq!(replaced_centre_normal(tilted(deg), core), None, "{deg}");
    }
    // past it, tilted or flipped, it gets the unit mean
    for deg in [46.0, 90.0, 180.0] {
        let m = replaced_centre_normal(tilted(deg), core).unwrap();
        assert!((m - Vec3::z()).norm() < 1e-15, "{deg}");
    }
    assert_eq!(CENTRE_NORMAL_MIN_COS, 0.5f64.sqrt());
    // no normal, or no mean, keeps what there is
    assert_eq!(replaced_centre_normal(Vec3::zeros(), core), None);
    assert_eq!(replaced_centre_normal(-Vec3::z(), Vec3::zeros()), None);
}

#[test]
fn robust_normals_replace_a_flipped_centre_normal() {
    let nx = 11;
    let m = hex_grid(nx, nx, 1.0);
    let v = 5 * nx + 5;
    let mut normals = vec![Vec3::z(); m.vertex_count()];
    normals[v] = -Vec3::z();
    let g = MeshGeometry::with_normals(&m, normals).unwrap();
    // the thesis's rule: every other point is more than 90 degrees from the centre's normal
    let mut nb = gather(&g, v, SupportOptions::default().with_robust_normals(false));
    let n = nb.len();
    assert!(!nb.centre_normal_replaced);
    assert_eq!(Pruning::default().apply(&mut nb), n - 1);
    // the guard: the centre's normal is its core's mean, and nothing is pruned
    let mut nb = gather(&g, v, SupportOptions::default().with_robust_normals(true));
    assert_eq!(nb.len(), n);
    assert!(nb.centre_normal_replaced);
    assert!((nb.normals[0] - Vec3::z()).norm() < 1e-15);
    assert_eq!(Pruning::default().apply(&mut nb), 0);
    // the flag follows the region into its subsets and is cleared by the next gather
    let mut sub = Neighborhood::new();
    sub.subset_of(&nb, |n, k| n.core[k]);
    assert!(sub.centre_normal_replaced);
    let s = MeshSupport::new(&g, SupportOptions::default().with_robust_normals(true));
    let mut scratch = s.scratch();
    s.gather(v + 2, &mut scratch, &mut nb);
    assert!(!nb.centre_normal_replaced);

    // the same on a cloud, where the core is the `K` nearest
    let p = m.positions.clone();
    let mut normals = vec![Vec3::z(); p.len()];
    normals[v] = -Vec3::z();
    let index = BruteForceIndex::new(&p);
    for (robust, kept) in [(false, 1), (true, n)] {
        let opts = SupportOptions::default().with_robust_normals(robust);
        let s = CloudSupport::new(&p, &normals, &index, opts).unwrap();
        let mut scratch = s.scratch();
        let mut nb = Neighborhood::new();
        s.gather(v, &mut scratch, &mut nb);
        assert_eq!(nb.centre_normal_replaced, robust);
        Pruning::default().apply(&mut nb);
        if robust {
            assert_eq!(nb.len(), nb.points.len());
            assert!(nb.min_cos.iter().all(|&c| c == 1.0));
        } else {
            assert_eq!(nb.len(), kept);
        }
    }
}

#[test]
fn robust_normals_ignore_faces_flipped_against_their_own_vertex() {
    // the faces around the folded vertex flip, and the thesis's rule prunes every vertex that
    // shares one
    let (m, v, _) = folded_grid();
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let nv = g.vertex_normals[v];
    let mut thesis = gather(&g, v, SupportOptions::default().with_robust_normals(false));
    let mut robust = gather(&g, v, SupportOptions::default().with_robust_normals(true));
    assert!(!robust.centre_normal_replaced);
    assert_eq!(thesis.points, robust.points);
    // with the guard a point goes when its own normal, or an incident face normal that agrees
    // with that normal, is past 90 degrees from the centre's
    let expected: BTreeSet<u32> = robust
        .points
        .iter()
        .copied()
        .filter(|&x| {
            let nx = g.vertex_normals[x as usize];
            x as usize == v
                || nx.dot(&nv) >= 0.0
                    && g.topology.vertex_faces.row(x as usize).iter().all(|&f| {
                        let nf = g.face_normals[f as usize];
                        nf.dot(&nx) < 0.0 || nf.dot(&nv) >= 0.0
                    })
        })
        .collect();
    let removed_thesis = Pruning::default().apply(&mut thesis);
    let removed_robust = Pruning::default().apply(&mut robust);
    assert_eq!(
        robust.points.iter().copied().collect::<BTreeSet<_>>(),
        expected
    );
    // fewer go: the neighbours whose only disagreeing faces are the flipped ones stay
    assert!(
        removed_robust < removed_thesis,
        "{removed_robust} {removed_thesis}"
    );
    assert!(thesis.points.iter().all(|p| robust.points.contains(p)));
}

#[test]
fn robust_normals_still_prune_across_a_crease() {
    // a roof: the grid folded along x = 5 so that the far side's normals are 120 degrees from
    // the near side's
    let nx = 11;
    let mut m = hex_grid(nx, nx, 1.0);
    let x0 = m.positions[5].x;
    let t = 120f64.to_radians();
    for p in m.positions.iter_mut() {
        let d = p.x - x0;
        if d > 0.0 {
            p.x = x0 + d * t.cos();
            p.z = d * t.sin();
        }
    }
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    // the centre at x = 3.5, its support reaching past the fold at x = 5
    let v = 5 * nx + 1;
    let opts = SupportOptions::default()
        .with_factor(4.0)
        .unwrap()
        .with_robust_normals(false);
    let mut thesis = gather(&g, v, opts);
    let mut robust = gather(&g, v, opts.with_robust_normals(true));
    let (a, b) = (
        Pruning::default().apply(&mut thesis),
        Pruning::default().apply(&mut robust),
    );
    assert!(a > 0);
    assert_eq!((a, &thesis.points), (b, &robust.points));
    // no point of the far side survives
    assert!(thesis.offsets.iter().all(|o| o.z.abs() < 1e-12));
    let far = gather(&g, v, opts);
    assert!(far.offsets.iter().any(|o| o.z > 0.5));
}

#[test]
fn cloud_support_matches_brute_force() {
    let m = hex_grid(13, 13, 0.4);
    let mut p = m.positions.clone();
    // jitter (deterministic) so that distances have no ties
    for (i, q) in p.iter_mut().enumerate() {
        let s = (i as f64 * 12.9898).sin() * 43758.5453;
        let f = s - s.floor();
        q.x += 0.05 * (f - 0.5);
        q.y += 0.05 * (2.0 * f - 1.0).abs();
        q.z += 0.03 * f;
    }
    let normals = vec![Vec3::z(); p.len()];
    let index = BruteForceIndex::new(&p);
    for knn in [6, 3] {
        let opts = SupportOptions::default().with_knn(knn).unwrap();
        let s = CloudSupport::new(&p, &normals, &index, opts).unwrap();
        let mut scratch = s.scratch();
        let mut nb = Neighborhood::new();
        for c in [6 * 13 + 6, 0, 20] {
            s.gather(c, &mut scratch, &mut nb);
            let mut d: Vec<(f64, u32)> = (0..p.len())
                .filter(|&j| j != c)
                .map(|j| ((p[j] - p[c]).norm(), j as u32))
                .collect();
            d.sort_by(|a, b| a.0.total_cmp(&b.0));
            let h = d[..knn].iter().map(|x| x.0).sum::<f64>() / knn as f64;
            assert!((nb.mean_knn_distance - h).abs() < 1e-15);
            let core: Vec<u32> = d[..knn].iter().map(|x| x.1).collect();
            assert_eq!(&nb.points[1..=knn], &core[..]);
            assert!(nb.core[..=knn].iter().all(|&x| x) && nb.core[knn + 1..].iter().all(|&x| !x));
            let r = nb.radius;
            let mut expected: BTreeSet<u32> = (0..p.len() as u32)
                .filter(|&j| (p[j as usize] - p[c]).norm_squared() <= r * r)
                .collect();
            expected.extend(&core);
            assert_eq!(nb.points.iter().copied().collect::<BTreeSet<_>>(), expected);
            assert_eq!(nb.points.len(), expected.len());
            assert!(!nb.has_edges);
            for k in 0..nb.len() {
                assert_eq!(nb.distances[k], nb.offsets[k].norm());
            }
        }
    }
    // mismatched normals are a typed error
    assert!(CloudSupport::new(&p, &normals[1..], &index, SupportOptions::default()).is_err());
}

#[test]
fn providers_are_send_sync() {
    fn assert_sync<T: Sync>() {}
    fn assert_send<T: Send>() {}
    assert_sync::<MeshSupport<'static>>();
    assert_sync::<CloudSupport<'static, BruteForceIndex<'static>>>();
    assert_send::<MeshScratch>();
    assert_send::<CloudScratch>();
    assert_send::<Neighborhood>();
}

fn same(a: &Neighborhood, b: &Neighborhood) -> bool {
    a.centre == b.centre
        && a.points == b.points
        && a.offsets == b.offsets
        && a.normals == b.normals
        && a.distances
            .iter()
            .map(|x| x.to_bits())
            .eq(b.distances.iter().map(|x| x.to_bits()))
        && a.core == b.core
        && a.min_cos
            .iter()
            .map(|x| x.to_bits())
            .eq(b.min_cos.iter().map(|x| x.to_bits()))
        && a.edges == b.edges
        && a.has_edges == b.has_edges
        && a.radius.to_bits() == b.radius.to_bits()
}

/// Reused scratch and neighbourhood (stamp marks, vertex-to-entry map, heap) leave no stale
/// state: every vertex, gathered after all the others with one scratch, equals a fresh gather;
/// and a parallel gather (rayon, per-thread scratch) equals the sequential one bitwise.
#[test]
fn reused_scratch_and_threads_give_identical_regions() {
    use rayon::prelude::*;
    let mut m = hex_grid(20, 20, 1.0);
    for (i, q) in m.positions.iter_mut().enumerate() {
        q.z = 0.3 * ((i as f64) * 0.37).sin();
    }
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let s = MeshSupport::new(&g, SupportOptions::default());
    let mut scratch = s.scratch();
    let mut reused = Neighborhood::new();
    let mut sequential = Vec::new();
    for v in (0..m.vertex_count()).rev() {
        s.gather(v, &mut scratch, &mut reused);
        Pruning::default().apply(&mut reused);
        let fresh = {
            let mut nb = gather(&g, v, SupportOptions::default());
            Pruning::default().apply(&mut nb);
            nb
        };
        assert!(same(&reused, &fresh), "vertex {v}");
        sequential.push(fresh);
    }
    sequential.reverse();
    let parallel: Vec<Neighborhood> = (0..m.vertex_count())
        .into_par_iter()
        .map_init(
            || s.scratch(),
            |sc, v| {
                let mut nb = Neighborhood::new();
                s.gather(v, sc, &mut nb);
                Pruning::default().apply(&mut nb);
                nb
            },
        )
        .collect();
    assert!(parallel.iter().zip(&sequential).all(|(a, b)| same(a, b)));
}

/// The spacing floor (`SupportOptions::min_spacing`) widens the region's radius to
/// `factor x max(h, min_spacing)` and nothing else: `h` and the ball rule are as without it, a
/// floor below `h` changes nothing, and `spacing` is `h` (mesh and cloud providers).
#[test]
fn spacing_floor_widens_the_radius_only() {
    let m = hex_grid(15, 15, 0.7);
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    let v = 7 * 15 + 7;
    let plain = gather(&g, v, SupportOptions::default());
    let low = gather(
        &g,
        v,
        SupportOptions::default().with_min_spacing(0.3).unwrap(),
    );
    assert!(same(&plain, &low));
    let wide = gather(
        &g,
        v,
        SupportOptions::default().with_min_spacing(1.4).unwrap(),
    );
    assert_eq!(wide.mean_knn_distance, plain.mean_knn_distance);
    assert!((wide.radius - 3.0 * 1.4).abs() < 1e-12);
    let got: BTreeSet<u32> = wide.points.iter().copied().collect();
    assert_eq!(got, brute_force_support_k(&g, v, wide.radius, 6));
    assert!(wide.len() > plain.len());
    let s = MeshSupport::new(&g, SupportOptions::default());
    assert_eq!(s.spacing(v, &mut s.scratch()), plain.mean_knn_distance);
    // clouds
    let normals = vec![Vec3::z(); m.positions.len()];
    let index = BruteForceIndex::new(&m.positions);
    let opts = SupportOptions::default().with_min_spacing(1.4).unwrap();
    let c = CloudSupport::new(&m.positions, &normals, &index, opts).unwrap();
    let mut scratch = c.scratch();
    let mut nb = Neighborhood::new();
    c.gather(v, &mut scratch, &mut nb);
    assert!((nb.radius - 3.0 * 1.4).abs() < 1e-12);
    assert_eq!(c.spacing(v, &mut scratch), nb.mean_knn_distance);
    assert!((nb.mean_knn_distance - 0.7).abs() < 1e-12);
    // invalid floors
    assert!(SupportOptions::default().with_min_spacing(-1.0).is_err());
    assert!(SupportOptions::default()
        .with_min_spacing(f64::NAN)
        .is_err());
}

/// `subset_of` is `clone_from` then `retain_points`, field by field (edges renumbered, dropped
/// ends left out), for a keep rule that drops interior and boundary entries alike.
#[test]
fn subset_of_equals_clone_then_retain() {
    let m = hex_grid(15, 15, 0.7);
    let g = MeshGeometry::new(&m, NormalWeighting::Area);
    for v in [7 * 15 + 7, 3 * 15 + 4, 0] {
        let nb = gather(&g, v, SupportOptions::default());
        let keep = |n: &Neighborhood, k: usize| {
            n.core[k] || (!k.is_multiple_of(3) && n.distances[k] < 1.6)
        };
        let mut expected = nb.clone();
        let removed = expected.retain_points(keep);
        assert!(removed > 0, "the rule drops entries at v {v}");
        let mut got = Neighborhood::new();
        // a warm buffer holding another region must not leak into the result
        got.subset_of(&gather(&g, 5, SupportOptions::default()), |_, _| true);
        got.subset_of(&nb, keep);
        assert_eq!(got.points, expected.points);
        assert_eq!(got.offsets, expected.offsets);
        assert_eq!(got.normals, expected.normals);
        assert_eq!(got.distances, expected.distances);
        assert_eq!(got.core, expected.core);
        assert_eq!(got.min_cos, expected.min_cos);
        assert_eq!(got.edges, expected.edges);
        assert!(!got.edges.is_empty());
        assert_eq!(
            (got.centre, got.has_edges, got.mean_knn_distance, got.radius),
            (
                expected.centre,
                expected.has_edges,
                expected.mean_knn_distance,
                expected.radius
            )
        );
    }
}
