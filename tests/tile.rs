//! Tiles (src/tile.rs): on a noisy non-uniform torus mesh and on clouds of its vertices, the
//! estimate at a tile's core equals the whole surface's run there bit for bit, for every
//! method tiles take; a halo narrower than the support is refused. The adaptive default, given
//! the whole surface's statistics, on a noisy polar sphere (its dense pole noise-anchored) and
//! a denser torus cloud (statistics merged from two tiles' spacings).
//!
//! The tolerance is zero on purpose: a tile holds everything the core's estimates read, in the
//! same relative order, so every floating-point operation is the same one.

use curvest::curvature::registry::{create, robust_fit, MethodOptions};
use curvest::curvature::{SupportKind, SurfaceStats};
use curvest::field::CurvatureField;
use curvest::geometry::{MeshGeometry, NormalWeighting, PointCloud, Topology};
use curvest::synthetic::{tessellate, Noise, Sphere, SyntheticMesh, Tessellation, Torus};
use curvest::tile::{
    cloud_tile_spacings, cut_mesh_tile, estimate_cloud_tile, estimate_mesh_tile, TileSupport,
};
use curvest::Error;

/// A 1,500-face non-uniform torus (ring radius 2, tube 1) with 2% noise: irregular spacing and
/// valences, so that supports differ from vertex to vertex.
/// The core's bound on `x`.
const CORE_X: f64 = -1.5;

fn torus() -> SyntheticMesh {
    let clean = tessellate(&Torus::default(), Tessellation::NonUniform, 1500, 3).unwrap();
    clean.with_noise(&Noise::new(0.02, 5).unwrap()).unwrap().0
}

/// Asserts that row `k` of `tile` is row `rows[k]` of `whole`, bit for bit.
fn assert_rows_equal(tile: &CurvatureField, whole: &CurvatureField, rows: &[u32], what: &str) {
    assert_eq!(tile.len(), rows.len(), "{what}: row count");
    let bits = |x: f64| x.to_bits();
    for (k, &g) in rows.iter().enumerate() {
        let g = g as usize;
        assert_eq!(tile.status[k], whole.status[g], "{what}: status of {g}");
        match (&tile.values[k], &whole.values[g]) {
            (Some(a), Some(b)) => {
                let fa = [a.k1, a.k2, a.d1.x, a.d1.y, a.d1.z, a.d2.x, a.d2.y, a.d2.z];
                let fb = [b.k1, b.k2, b.d1.x, b.d1.y, b.d1.z, b.d2.x, b.d2.y, b.d2.z];
                assert_eq!(fa.map(bits), fb.map(bits), "{what}: vertex {g}");
            }
            (None, None) => {}
            _ => panic!("{what}: vertex {g}: estimate on one side only"),
        }
        if let (Some(da), Some(db)) = (&tile.derivatives, &whole.derivatives) {
            assert_eq!(
                da[k].map(|d| d.c.map(bits)),
                db[g].map(|d| d.c.map(bits)),
                "{what}: derivatives of {g}"
            );
        }
        for (ca, cb) in tile.diagnostics.iter().zip(&whole.diagnostics) {
            assert_eq!(ca.name, cb.name);
            assert_eq!(
                ca.values[k].map(bits),
                cb.values[g].map(bits),
                "{what}: {} of {g}",
                ca.name
            );
        }
    }
    assert_eq!(tile.diagnostics.len(), whole.diagnostics.len());
    assert_eq!(tile.derivatives.is_some(), whole.derivatives.is_some());
}

/// The vertices with `x < -1.5`: the far end of the ring (`x` in [-3, 3]), a tile whose
/// border crosses the tube twice.
fn end(m: &SyntheticMesh) -> Vec<u32> {
    (0..m.vertex_count() as u32)
        .filter(|&v| m.mesh.positions[v as usize].x < CORE_X)
        .collect()
}

#[test]
fn mesh_tiles_equal_the_whole_mesh_for_every_tiled_method() {
    let m = torus();
    let topo = Topology::new(&m.mesh);
    let core = end(&m);
    for (method, weighting, derivatives, rings) in [
        ("m-estimation", NormalWeighting::Hybrid, false, 9),
        ("m-estimation", NormalWeighting::Area, false, 7),
        ("one-ring", NormalWeighting::Hybrid, false, 4),
        ("one-ring", NormalWeighting::Hybrid, true, 5),
        ("meyer", NormalWeighting::Area, false, 2),
        ("rusinkiewicz", NormalWeighting::Hybrid, true, 5),
        ("cubic-fit", NormalWeighting::Hybrid, false, 5),
    ] {
        let what = format!("{method} ({}, derivatives {derivatives})", weighting.name());
        // the fixed support here; the adaptive default has its own tests below
        let opts = MethodOptions {
            derivatives,
            support_kind: SupportKind::Fixed,
            ..MethodOptions::default()
        };
        let est = create(method, &opts).unwrap();
        let whole = est
            .estimate(curvest::curvature::Surface::Mesh(&MeshGeometry::new(
                &m.mesh, weighting,
            )))
            .unwrap();
        let support = TileSupport::for_method(method, &opts).unwrap();
        let tile = cut_mesh_tile(&m.mesh, &topo, &core, rings).unwrap();
        assert!(
            tile.mesh.vertex_count() < m.vertex_count(),
            "{what}: a real tile"
        );
        let g = MeshGeometry::new(&tile.mesh, weighting);
        let got = estimate_mesh_tile(est.as_ref(), &support, &g, &tile.core, &tile.complete)
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_rows_equal(&got.field, &whole, &core, &what);

        // the robust normals' reach is not a fixed ring: refused, whatever the halo
        let g = MeshGeometry::new(&tile.mesh, NormalWeighting::Robust);
        let err =
            estimate_mesh_tile(est.as_ref(), &support, &g, &tile.core, &tile.complete).unwrap_err();
        assert!(
            matches!(&err, Error::Unsupported(m) if m.contains("robust normals")),
            "{what}: {err}"
        );

        // one ring of halo is too few for any of them with fitted normals
        if weighting.is_fitted() {
            let thin = cut_mesh_tile(&m.mesh, &topo, &core, 1).unwrap();
            let g = MeshGeometry::new(&thin.mesh, weighting);
            let err = estimate_mesh_tile(est.as_ref(), &support, &g, &thin.core, &thin.complete)
                .unwrap_err();
            assert!(
                matches!(err, Error::InvalidParameter { name: "halo", .. }),
                "{what}: {err}"
            );
            // the refusal names how many rings the tile lacks; widening by that many each time
            // reaches a tile that passes (each step at least one ring, never past `rings`,
            // which passes) and equals the whole mesh
            let mut cut = 1;
            loop {
                let t = cut_mesh_tile(&m.mesh, &topo, &core, cut).unwrap();
                let g = MeshGeometry::new(&t.mesh, weighting);
                match estimate_mesh_tile(est.as_ref(), &support, &g, &t.core, &t.complete) {
                    Ok(got) => {
                        assert_rows_equal(&got.field, &whole, &core, &what);
                        break;
                    }
                    Err(Error::InvalidParameter {
                        name: "halo",
                        reason,
                    }) => {
                        let more: usize = reason
                            .rsplit("at least ")
                            .next()
                            .and_then(|r| r.split(' ').next())
                            .and_then(|n| n.parse().ok())
                            .unwrap_or_else(|| panic!("{what}: no ring count in {reason}"));
                        assert!(more >= 1, "{what}: {reason}");
                        cut += more;
                        assert!(cut <= rings, "{what}: asked for {cut} rings, {rings} pass");
                    }
                    Err(e) => panic!("{what}: {e}"),
                }
            }
        }
    }
}

#[test]
fn cloud_tiles_equal_the_whole_cloud_and_refuse_a_narrow_halo() {
    let m = torus();
    // The mesh's vertices as a cloud with the analytic normals (given normals: tiles take
    // those).
    let whole_cloud = PointCloud::new(m.mesh.positions.clone(), Some(m.normals.clone())).unwrap();
    let opts = MethodOptions {
        support_kind: SupportKind::Fixed,
        ..MethodOptions::default()
    };
    let est = create("m-estimation", &opts).unwrap();
    let prepared =
        curvest::cloud::prepare_cloud(&whole_cloud, &curvest::cloud::CloudNormalOptions::default())
            .unwrap();
    let whole = est
        .estimate_cloud_with_tree(&prepared.geometry, &prepared.tree)
        .unwrap();
    let support = TileSupport::for_method("m-estimation", &opts).unwrap();
    let core = end(&m);
    // Halo `w`: the points with x < CORE_X + w, a superset of the points within w of the core, in global order.
    const W: f64 = 2.5;
    let cut = |w: f64| {
        let global: Vec<u32> = (0..m.vertex_count() as u32)
            .filter(|&v| m.mesh.positions[v as usize].x < CORE_X + w)
            .collect();
        let positions = global
            .iter()
            .map(|&v| m.mesh.positions[v as usize])
            .collect();
        let normals = global.iter().map(|&v| m.normals[v as usize]).collect();
        let local_core: Vec<u32> = (0..global.len() as u32)
            .filter(|&i| m.mesh.positions[global[i as usize] as usize].x < CORE_X)
            .collect();
        (
            PointCloud::new(positions, Some(normals)).unwrap(),
            local_core,
        )
    };
    // The torus's spacing is about 0.3 (750 vertices over an area of 8 pi^2 = 79), up to
    // about twice that where the non-uniform tessellation is sparse; the support is 3 mean
    // 6-nearest distances, about 2 at most, so 2.5 holds it.
    let (tile, local_core) = cut(W);
    assert!(tile.len() < whole_cloud.len());
    let got = estimate_cloud_tile(est.as_ref(), &support, &tile, &local_core, W).unwrap();
    let needed = got.needed_halo.unwrap();
    assert!(needed > 0.0 && needed < W, "needed halo {needed}");
    assert_rows_equal(&got.field, &whole, &core, "cloud tile");

    // A halo narrower than the support is refused, with the width it needs.
    let (thin, thin_core) = cut(needed / 2.0);
    let err =
        estimate_cloud_tile(est.as_ref(), &support, &thin, &thin_core, needed / 2.0).unwrap_err();
    assert!(
        matches!(&err, Error::InvalidParameter { name: "halo", reason } if reason.contains("at least")),
        "{err}"
    );
    // Without normals, and with the adaptive support, tiles are refused.
    let bare = PointCloud::new(tile.positions.clone(), None).unwrap();
    assert!(matches!(
        estimate_cloud_tile(est.as_ref(), &support, &bare, &local_core, W),
        Err(Error::Unsupported(_))
    ));
    // The adaptive support without the whole surface's statistics is refused.
    assert!(matches!(
        TileSupport::for_method("m-estimation", &MethodOptions::default()),
        Err(Error::Unsupported(_))
    ));
}

/// The halo check's refusal: an [`Error::InvalidParameter`] on `halo`.
fn is_halo_error(r: &curvest::Result<curvest::tile::TileField>) -> bool {
    matches!(r, Err(Error::InvalidParameter { name: "halo", .. }))
}

/// A 4,000-face sphere (radius 1) of the polar tessellation with 2% noise: the vertices crowd
/// at the pole, where the noise exceeds a tenth of their spacing, so that the adaptive fit's
/// noise anchor replaces their spacing and normals there.
fn polar_sphere() -> SyntheticMesh {
    let clean = tessellate(&Sphere::default(), Tessellation::PolarDistortion, 4000, 0).unwrap();
    clean.with_noise(&Noise::new(0.02, 5).unwrap()).unwrap().0
}

#[test]
fn adaptive_mesh_tiles_equal_the_whole_mesh_given_its_statistics() {
    let m = polar_sphere();
    let topo = Topology::new(&m.mesh);
    let whole_g = MeshGeometry::new(&m.mesh, NormalWeighting::Hybrid);
    // the default estimator on the whole mesh computes its own statistics
    let whole = create("m-estimation", &MethodOptions::default())
        .unwrap()
        .estimate(curvest::curvature::Surface::Mesh(&whole_g))
        .unwrap();
    let fit = robust_fit(&MethodOptions::default()).unwrap();
    let stats = fit.surface_stats_mesh(&whole_g).unwrap();
    // the noise anchor's input is not 0 here
    assert!(stats.mesh_noise > 0.0, "{stats:?}");
    // the core: the vertices within 0.1 of the densest one (at the pole, where the noise anchor
    // examines the vertices)
    let anchored = fit
        .with_mesh_support(&whole_g, |_, _, prep| {
            let (dense, _) = prep.noise_fits.unwrap();
            let pole = (0..prep.h.len())
                .min_by(|&a, &b| prep.h[a].total_cmp(&prep.h[b]))
                .unwrap();
            (prep.h[pole] < dense).then_some(pole)
        })
        .unwrap()
        .expect("a vertex denser than the noise anchor's threshold");
    let pole = m.mesh.positions[anchored];
    let core: Vec<u32> = (0..m.vertex_count() as u32)
        .filter(|&v| (m.mesh.positions[v as usize] - pole).norm() < 0.1)
        .collect();
    let opts = MethodOptions {
        surface_stats: Some(stats),
        ..MethodOptions::default()
    };
    let est = create("m-estimation", &opts).unwrap();
    let support = TileSupport::for_method("m-estimation", &opts).unwrap();
    let run = |rings: usize| {
        let tile = cut_mesh_tile(&m.mesh, &topo, &core, rings).unwrap();
        assert!(tile.mesh.vertex_count() < m.vertex_count(), "a real tile");
        let g = MeshGeometry::new(&tile.mesh, NormalWeighting::Hybrid);
        estimate_mesh_tile(est.as_ref(), &support, &g, &tile.core, &tile.complete)
    };
    let got = run(RINGS_ADAPTIVE).unwrap_or_else(|e| panic!("{e}"));
    assert_rows_equal(&got.field, &whole, &core, "adaptive mesh tile");
    let err = run(3);
    assert!(is_halo_error(&err), "{:?}", err.err());
}

/// The rings of halo the adaptive fit needs on [`polar_sphere`] around its core (found by the
/// halo check: the ladder's largest ball, 5.06 times the spacing raised to the floor, then the
/// pooled pass's 2-ring and the normals' 3-ring beyond it).
const RINGS_ADAPTIVE: usize = 10;

#[test]
fn adaptive_cloud_tiles_equal_the_whole_cloud_from_merged_statistics() {
    // 3,000 points: the adaptive support reaches about 16 spacings, so a tile of the
    // 750-point torus would be all of it
    let clean = tessellate(&Torus::default(), Tessellation::NonUniform, 6000, 3).unwrap();
    let m = clean.with_noise(&Noise::new(0.02, 5).unwrap()).unwrap().0;
    let positions = &m.mesh.positions;
    let whole_cloud = PointCloud::new(positions.clone(), Some(m.normals.clone())).unwrap();
    let prepared =
        curvest::cloud::prepare_cloud(&whole_cloud, &curvest::cloud::CloudNormalOptions::default())
            .unwrap();
    let defaults = MethodOptions::default();
    let whole = create("m-estimation", &defaults)
        .unwrap()
        .estimate_cloud_with_tree(&prepared.geometry, &prepared.tree)
        .unwrap();
    // Two tiles, x < CORE_X and the rest, with halo `w`: the points within `w` in x of the
    // core (a superset of those within `w`), in global order.
    let cut = |left: bool, w: f64| {
        let x = |v: u32| positions[v as usize].x;
        let within = |v: u32| {
            if left {
                x(v) < CORE_X + w
            } else {
                x(v) >= CORE_X - w
            }
        };
        let in_core = |v: u32| (x(v) < CORE_X) == left;
        let global: Vec<u32> = (0..m.vertex_count() as u32)
            .filter(|&v| within(v))
            .collect();
        let local_core: Vec<u32> = (0..global.len() as u32)
            .filter(|&i| in_core(global[i as usize]))
            .collect();
        let cloud = PointCloud::new(
            global.iter().map(|&v| positions[v as usize]).collect(),
            Some(global.iter().map(|&v| m.normals[v as usize]).collect()),
        )
        .unwrap();
        (cloud, local_core, global)
    };
    // Pass 1: each tile's core spacings, merged into the whole cloud's median. The spacing
    // reads the 6 nearest, within 1 of every point of this torus (spacing about 0.3).
    let mut parts = Vec::new();
    for left in [true, false] {
        let (tile, core, _) = cut(left, 1.0);
        parts.extend(cloud_tile_spacings(&defaults, &tile.positions, &core, 1.0).unwrap());
    }
    assert_eq!(parts.len(), m.vertex_count());
    let merged = SurfaceStats::from_spacings(&mut parts, 0.0);
    let direct = robust_fit(&defaults)
        .unwrap()
        .surface_stats_cloud(positions, &prepared.tree)
        .unwrap();
    assert_eq!(merged, direct);
    // Pass 2: the tiles' estimates with those statistics.
    let opts = MethodOptions {
        surface_stats: Some(merged),
        ..defaults
    };
    let est = create("m-estimation", &opts).unwrap();
    let support = TileSupport::for_method("m-estimation", &opts).unwrap();
    let (tile, core, global) = cut(true, W_ADAPTIVE);
    assert!(tile.len() < m.vertex_count(), "a real tile");
    let got = estimate_cloud_tile(est.as_ref(), &support, &tile, &core, W_ADAPTIVE).unwrap();
    let needed = got.needed_halo.unwrap();
    assert!(needed > 0.0 && needed <= W_ADAPTIVE, "needed halo {needed}");
    let rows: Vec<u32> = core.iter().map(|&i| global[i as usize]).collect();
    assert_rows_equal(&got.field, &whole, &rows, "adaptive cloud tile");
    // A halo narrower than the dependency is refused, with the width it needs.
    let (thin, thin_core, _) = cut(true, needed / 2.0);
    let err = estimate_cloud_tile(est.as_ref(), &support, &thin, &thin_core, needed / 2.0);
    assert!(is_halo_error(&err), "{:?}", err.err());
}

/// The halo of the adaptive cloud tile: the ladder's largest radius (5.06 times the spacing
/// raised to the floor, the median spacing, about 0.16 on this torus and up to twice that
/// where it is sparse: up to about 1.6) plus the 2-ring of the 6-nearest graph (two steps of
/// up to about 0.5); the check measures 2.72.
const W_ADAPTIVE: f64 = 3.0;
