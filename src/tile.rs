//! Tiles: curvature at the *core* vertices of a piece of a larger surface, given the piece and
//! a *halo* around it, equal to what a run over the whole surface gives at those vertices.
//!
//! This is what lets a distributed engine (Dask, Ray, Spark; docs/scaling.md) split a surface
//! too large for one machine: each task gets a tile (its core) plus the halo the method's
//! support reaches into, estimates, and keeps the core's rows.
//!
//! # What the halo must hold
//! An estimate at a vertex `c` reads a bounded part of the surface, its *dependency*:
//! * **Clouds**, m-estimation with the fixed support (thesis §5.1.3, [`SupportOptions`]): the
//!   `K` nearest points of `c` (their mean distance is `h`) and every point within
//!   `r = factor x h`; the fit reads their positions and normals only. So the estimate is the
//!   whole cloud's if the tile holds every point within `R_c = max(r, d_K)` of `c`, `d_K` the
//!   distance to the `K`-th nearest. A cloud tile is given with its halo width `W`: the
//!   promise that every point of the whole cloud within `W` of a core point is in the tile.
//!   [`estimate_cloud_tile`] computes `R_c` on the tile (exact wherever `R_c <= W`, because
//!   then the tile holds all points that could be nearer) and fails, naming the width needed,
//!   unless `R_c <= W` at every core point. The normals must be given: computed normals are
//!   oriented by propagation over the whole cloud (Hoppe et al. 1992, §3.3), which no tile sees.
//! * **Meshes**: the support is grown over mesh edges (the rings of `c` up to the one after
//!   the first that holds `K` vertices, for `h`; then the ball of radius `factor x h` grown
//!   along edges; [`crate::neighborhood::MeshSupport`]), and every region vertex's normal
//!   reads up to its 3-ring (the jet of the `Hybrid` and `Jet` weightings) or its one-ring
//!   (the face weightings). A mesh tile is given with a flag per vertex, *complete*: all of
//!   that vertex's faces in the whole mesh are in the tile. With `dist(x)` the ring distance
//!   from `x` to the nearest incomplete vertex, the estimate at `c` is the whole mesh's when
//!   `dist(c) > d` (`d` the last ring the spacing search expands) and `dist(x) >= q` for every
//!   region vertex `x`, `q` = 3 for fitted normals and 1 otherwise: then every ring, face and
//!   normal the estimate reads is the whole mesh's. The one-ring methods read the rings up to
//!   `k` ([`TileSupport::Rings`]) and need `dist(c) >= k + q`. [`cut_mesh_tile`] cuts a tile
//!   with a halo of a given number of rings and computes the flags.
//! * **The adaptive support** (the default; [`crate::curvature::adaptive`],
//!   [`crate::curvature::bias_pool`]) reads two whole-surface statistics,
//!   [`crate::curvature::SurfaceStats`]: the median spacing `m` (its spacing floor is `m`, so
//!   every region reaches `5.06 max(h, m)`, the ladder's largest radius) and, on meshes, the
//!   mesh's noise `σ_M` of the noise anchor. Given them (`MethodOptions::surface_stats`,
//!   computed once over the whole surface), the rest is local. The fit at `w` reads the region
//!   of radius `r_w = 5.06 max(h'_w, m)` (`h'_w` the noise-anchored spacing) and its vertices'
//!   normals; where `σ_M > 0`, each vertex `x` with `h_x < τ m` is examined by a noise fit over
//!   the vertices within `2 m` of it (grown over edges), which can replace `x`'s spacing and
//!   normal; and the pooled pass at `c` reads the fits of `c`'s rings up to 2 (the mesh's
//!   edges, or a cloud's graph of each point's `K` nearest). So, on a **cloud**, `c` depends
//!   on the points within `R_c = max over w in the 2-ring of c of (|w - c| + max(r_w, d_K(w)))`
//!   of it, and [`estimate_cloud_tile`] checks `R_c <= W` as for the fixed support (exact
//!   where it holds, for the same reason: every ball it is computed from lies within `W` of
//!   `c`). On a **mesh**, [`estimate_mesh_tile`] checks for every vertex `w` of the core's
//!   2-rings (`dist(c) >= 2`) that `dist(w) > d_w`, and for `w` and every vertex `x` of its
//!   region that `dist(x) >= q` and, where `x` can be examined, that its spacing search and
//!   every vertex of its noise fit stay inside complete vertices (`dist > d_x`, `dist >= q`).
//!   [`cloud_tile_spacings`] gives a cloud tile's part of the median (the exact median needs
//!   every `h`; the parts of disjoint cores merge by
//!   [`crate::curvature::SurfaceStats::from_spacings`]); `σ_M` is computed on the whole mesh
//!   (`MEstimation::surface_stats_mesh`: the spacing search at every vertex and at most 1,000
//!   noise fits, against a fit per vertex for the estimate).
//!
//! # Bitwise equality
//! The tile's points must keep the whole surface's relative order (increasing global index)
//! and a mesh tile its faces in the whole mesh's order: ties in the support's orderings break
//! by index, and sums run in region order, so the same order gives the same bits
//! ([`cut_mesh_tile`] does this). Tested in tests/tile.rs on meshes and clouds.

use crate::cloud::{prepare_cloud, CloudNormalOptions, KdTree};
use crate::curvature::registry::{robust_fit, ConfiguredFit, MethodOptions};
use crate::curvature::{CurvatureEstimator, SupportKind, Surface};
use crate::field::{Column, CurvatureField};
use crate::geometry::{MeshGeometry, PointCloud, TriMesh};
use crate::neighborhood::{CloudSupport, MeshSupport, Neighborhood, SupportOptions, SupportRegion};
use crate::{Error, Result};

/// The part of the surface an estimate at a vertex depends on, by method.
#[derive(Clone, Debug)]
pub enum TileSupport {
    /// The fixed support ball of the robust fit (m-estimation, thesis §5.1.3).
    Ball(SupportOptions),
    /// The rings up to `k` of the vertex (meshes only).
    Rings(usize),
    /// The robust fit with the adaptive support and the whole surface's statistics
    /// ([`crate::curvature::SurfaceStats`]): the ladder's largest ball (raised to the spacing
    /// floor, and the noise-anchored spacing), the pooled pass's rings, and each support
    /// vertex's normal (module docs).
    Adaptive(Box<ConfiguredFit>),
}

impl TileSupport {
    /// The dependency of method `name` (a [`crate::curvature::registry::METHODS`] name) with
    /// `opts`: [`TileSupport::Ball`] for `m-estimation` with the fixed support;
    /// [`TileSupport::Adaptive`] for `m-estimation` with the adaptive support and
    /// `opts.surface_stats` (without them, [`Error::Unsupported`]: the fit reads the whole
    /// surface's median spacing and noise); [`TileSupport::Rings`] 1 for `one-ring`, `meyer`
    /// and `rusinkiewicz` (2 with `opts.derivatives`, which read the neighbours' fits) and 2
    /// for `cubic-fit`. The others (ball radii in units of the whole mesh's mean edge length;
    /// grown normal sections) have no local bound here: [`Error::Unsupported`].
    pub fn for_method(name: &str, opts: &MethodOptions) -> Result<Self> {
        match name {
            "m-estimation" if opts.support_kind == SupportKind::Fixed => {
                Ok(Self::Ball(opts.support))
            }
            "m-estimation" if opts.surface_stats.is_some() => {
                Ok(Self::Adaptive(Box::new(robust_fit(opts)?)))
            }
            "m-estimation" => Err(Error::Unsupported(
                "tiles of m-estimation with the adaptive support need the whole surface's \
                 statistics (`MethodOptions::surface_stats`: the median spacing and the mesh's \
                 noise, computed once over the whole surface by `surface_stats_mesh`, \
                 `surface_stats_cloud` or `SurfaceStats::from_spacings`)"
                    .into(),
            )),
            "one-ring" | "meyer" | "rusinkiewicz" => {
                Ok(Self::Rings(1 + usize::from(opts.derivatives)))
            }
            "cubic-fit" => Ok(Self::Rings(2)),
            _ => Err(Error::Unsupported(format!(
                "tiles of method `{name}`: its estimate has no local bound on what it reads \
                 (tiles take m-estimation, one-ring, meyer, rusinkiewicz, cubic-fit)"
            ))),
        }
    }
}

/// The estimate at a tile's core vertices.
#[derive(Clone, Debug)]
pub struct TileField {
    /// One row per core vertex, in the order of `core`.
    pub field: CurvatureField,
    /// Clouds: the largest dependency radius `R_c` over the core (the least halo width the
    /// tile needs); meshes: `None`.
    pub needed_halo: Option<f64>,
}

/// The rows `rows` of `field`, in that order.
fn rows_of(field: &CurvatureField, rows: &[u32]) -> CurvatureField {
    let pick = |i: &u32| *i as usize;
    CurvatureField {
        values: rows.iter().map(|i| field.values[pick(i)]).collect(),
        status: rows.iter().map(|i| field.status[pick(i)]).collect(),
        derivatives: field
            .derivatives
            .as_ref()
            .map(|d| rows.iter().map(|i| d[pick(i)]).collect()),
        diagnostics: field
            .diagnostics
            .iter()
            .map(|c| Column {
                name: c.name.clone(),
                length_power: c.length_power,
                values: rows.iter().map(|i| c.values[pick(i)]).collect(),
            })
            .collect(),
        uncertainty: field
            .uncertainty
            .as_ref()
            .map(|u| rows.iter().map(|i| u[pick(i)]).collect()),
    }
}

fn check_core(core: &[u32], n: usize) -> Result<()> {
    for (k, w) in core.iter().enumerate() {
        if *w as usize >= n {
            return Err(Error::InvalidParameter {
                name: "core",
                reason: format!("core[{k}] = {w} is outside the tile's {n} vertices"),
            });
        }
        if k > 0 && core[k - 1] >= *w {
            return Err(Error::InvalidParameter {
                name: "core",
                reason: format!(
                    "core[{k}] = {w} is not above core[{}]: not increasing",
                    k - 1
                ),
            });
        }
    }
    Ok(())
}

/// Estimates with `estimator` on the cloud tile `cloud` (core and halo points, with given
/// normals, in the whole cloud's relative order) and returns the rows of the `core` points
/// (tile indices, increasing). `halo` is the tile's promise: every point of the whole cloud
/// within `halo` of a core point is in `cloud`. The rows equal the whole cloud's run (with the
/// same given normals) bit for bit.
///
/// # Errors
/// [`Error::InvalidParameter`] (`halo`) when a core point's dependency radius exceeds `halo`
/// (the message gives the width needed), (`core`) for bad indices; [`Error::Unsupported`] for
/// a cloud without normals or a support other than [`TileSupport::Ball`].
pub fn estimate_cloud_tile(
    estimator: &dyn CurvatureEstimator,
    support: &TileSupport,
    cloud: &PointCloud,
    core: &[u32],
    halo: f64,
) -> Result<TileField> {
    if let TileSupport::Rings(_) = support {
        return Err(Error::Unsupported(
            "a cloud tile needs the m-estimation's support (ring supports are for meshes)".into(),
        ));
    }
    if cloud.normals.is_none() {
        return Err(Error::Unsupported(
            "a cloud tile needs given normals: computed normals are oriented by propagation \
             over the whole cloud, which a tile does not see (compute them once for the whole \
             cloud, or take the scanner's)"
                .into(),
        ));
    }
    if !(halo.is_finite() && halo >= 0.0) {
        return Err(Error::InvalidParameter {
            name: "halo",
            reason: format!("{halo} is not a finite width >= 0"),
        });
    }
    check_core(core, cloud.len())?;
    let prepared = prepare_cloud(cloud, &CloudNormalOptions::default())?;
    let normals = &prepared.geometry.normals;
    let needed = match support {
        TileSupport::Ball(options) => {
            cloud_dependency(normals, cloud, &prepared.tree, options, core)?
        }
        TileSupport::Adaptive(fit) => {
            adaptive_cloud_dependency(normals, cloud, &prepared.tree, fit, core)?
        }
        TileSupport::Rings(_) => unreachable!("refused above"),
    };
    if needed > halo {
        return Err(Error::InvalidParameter {
            name: "halo",
            reason: format!(
                "a core point's support reaches {needed} from it, beyond the tile's halo of \
                 {halo}: cut the tile with a halo of at least {needed}"
            ),
        });
    }
    let field = estimator.estimate_cloud_with_tree(&prepared.geometry, &prepared.tree)?;
    Ok(TileField {
        field: rows_of(&field, core),
        needed_halo: Some(needed),
    })
}

/// The spacing `h_c` (the mean distance to the `K` nearest, `K = opts.support.knn`) of the
/// `core` points of the cloud tile `positions` (tile indices, increasing), in that order: a
/// tile's part of the whole cloud's median spacing, [`crate::curvature::SurfaceStats::from_spacings`]
/// over every tile's part (each point in the core of one tile). `halo` is the tile's promise
/// as in [`estimate_cloud_tile`]; `h_c` is the whole cloud's where `d_K <= halo`.
///
/// # Errors
/// [`Error::InvalidParameter`] (`halo`) when a core point's `K`-th nearest lies beyond `halo`
/// (the message gives the width needed), (`core`) for bad indices, (`knn`) for a tile of no
/// more than `K` points.
pub fn cloud_tile_spacings(
    opts: &MethodOptions,
    positions: &[crate::geometry::Point3],
    core: &[u32],
    halo: f64,
) -> Result<Vec<f64>> {
    use rayon::prelude::*;
    if !(halo.is_finite() && halo >= 0.0) {
        return Err(Error::InvalidParameter {
            name: "halo",
            reason: format!("{halo} is not a finite width >= 0"),
        });
    }
    check_core(core, positions.len())?;
    let k = opts.support.knn;
    if positions.len() <= k {
        return Err(Error::InvalidParameter {
            name: "knn",
            reason: format!(
                "the tile has {} points, and a spacing reads the {k} nearest besides the point",
                positions.len()
            ),
        });
    }
    let tree = KdTree::new(positions)?;
    // the `K + 1` nearest hold the point's `K` nearest others
    let reach = core
        .par_iter()
        .map_init(Vec::new, |hits, &c| {
            tree.k_nearest_into(&positions[c as usize], k + 1, hits);
            hits.iter().map(|h| h.1).fold(0.0, f64::max)
        })
        .reduce(|| 0.0, f64::max);
    if reach > halo {
        return Err(Error::InvalidParameter {
            name: "halo",
            reason: format!(
                "a core point's {k} nearest reach {reach} from it, beyond the tile's halo of \
                 {halo}: cut the tile with a halo of at least {reach}"
            ),
        });
    }
    robust_fit(opts)?.cloud_spacings(positions, &tree, core)
}

/// The largest dependency radius `max(r, d_K)` over `core` (module docs).
fn cloud_dependency(
    normals: &[crate::geometry::Vec3],
    cloud: &PointCloud,
    tree: &KdTree,
    options: &SupportOptions,
    core: &[u32],
) -> Result<f64> {
    use rayon::prelude::*;
    let support = CloudSupport::new(&cloud.positions, normals, tree, *options)?;
    Ok(core
        .par_iter()
        .map_init(
            || (support.scratch(), Neighborhood::new()),
            |(s, nb), &c| {
                support.gather(c as usize, s, nb);
                gathered_reach(nb)
            },
        )
        .reduce(|| 0.0, f64::max))
}

/// How far from its centre a gathered cloud region reads: `R = max(r, d_K)`, the support
/// radius `r` or the distance `d_K` to the farthest of the `K` nearest (the core points), the
/// larger (module docs).
fn gathered_reach(nb: &Neighborhood) -> f64 {
    let d_k = nb
        .distances
        .iter()
        .zip(&nb.core)
        .filter(|(_, &k)| k)
        .map(|(d, _)| *d)
        .fold(0.0, f64::max);
    nb.radius.max(d_k)
}

/// The largest dependency radius of the adaptive fit over `core` (module docs): with `R_w =
/// max(r_w, d_K(w))` for the region `fit` gathers at `w` (the ladder's largest radius over the
/// spacing raised to the floor), the largest `|w - c| + R_w` over `c` and the points `w` of its
/// rings in the graph of the `K` nearest that the pooled pass reads.
fn adaptive_cloud_dependency(
    normals: &[crate::geometry::Vec3],
    cloud: &PointCloud,
    tree: &KdTree,
    fit: &ConfiguredFit,
    core: &[u32],
) -> Result<f64> {
    use rayon::prelude::*;
    let options = fit.cloud_gather_options()?;
    let support = CloudSupport::new(&cloud.positions, normals, tree, options)?;
    let reach: Vec<f64> = (0..cloud.len())
        .into_par_iter()
        .with_min_len(256)
        .map_init(
            || (support.scratch(), Neighborhood::new()),
            |(s, nb), w| {
                support.gather(w, s, nb);
                gathered_reach(nb)
            },
        )
        .collect();
    let rings = fit.pooled_rings();
    let graph = crate::curvature::m_estimation::nearest_graph(&cloud.positions, tree, options.knn);
    let p = &cloud.positions;
    Ok(core
        .par_iter()
        .map_init(Vec::new, |seen, &c| {
            graph.rings_into(c, rings, seen);
            seen.iter()
                .map(|&w| (p[w as usize] - p[c as usize]).norm() + reach[w as usize])
                .fold(0.0, f64::max)
        })
        .reduce(|| 0.0, f64::max))
}

/// The ring distance from every vertex to the nearest vertex that is not `complete`
/// (`usize::MAX` where none is reachable).
fn distance_to_incomplete(g: &MeshGeometry<'_>, complete: &[bool]) -> Vec<usize> {
    let n = g.vertex_count();
    let mut dist = vec![usize::MAX; n];
    let mut queue: std::collections::VecDeque<usize> = (0..n).filter(|&v| !complete[v]).collect();
    for &v in &queue {
        dist[v] = 0;
    }
    while let Some(v) = queue.pop_front() {
        for &w in g.topology.one_ring.row(v) {
            let w = w as usize;
            if dist[w] == usize::MAX {
                dist[w] = dist[v] + 1;
                queue.push_back(w);
            }
        }
    }
    dist
}

/// The last ring the spacing search of [`MeshSupport`] expands from `c`: the first ring by
/// which at least `k` vertices besides `c` have been reached (or the last ring of the
/// component).
fn spacing_rings(g: &MeshGeometry<'_>, c: usize, k: usize) -> usize {
    let mut seen = std::collections::HashSet::from([c]);
    let mut ring = vec![c];
    let mut depth = 0;
    loop {
        if seen.len() > k {
            return depth;
        }
        let mut next = Vec::new();
        for &x in &ring {
            for &y in g.topology.one_ring.row(x) {
                if seen.insert(y as usize) {
                    next.push(y as usize);
                }
            }
        }
        if next.is_empty() {
            return depth;
        }
        ring = next;
        depth += 1;
    }
}

/// Estimates with `estimator` on the mesh tile `geometry` (its vertices and faces in the whole
/// mesh's relative order, as [`cut_mesh_tile`] gives them) and returns the rows of the `core`
/// vertices (tile indices, increasing). `complete[v]`: every face of `v` in the whole mesh is
/// in the tile. The rows equal the whole mesh's run bit for bit.
///
/// # Errors
/// [`Error::InvalidParameter`] (`halo`) when a core vertex's dependency reaches an incomplete
/// vertex (the message names it and the rings the tile lacks for it, a lower bound: "cut the
/// tile with at least N more rings"), (`core`, `complete`) for bad indices or lengths; [`Error::Unsupported`] for the robust normals
/// ([`NormalWeighting::Robust`](crate::geometry::NormalWeighting::Robust)), whose reach is not
/// a fixed ring.
pub fn estimate_mesh_tile(
    estimator: &dyn CurvatureEstimator,
    support: &TileSupport,
    geometry: &MeshGeometry<'_>,
    core: &[u32],
    complete: &[bool],
) -> Result<TileField> {
    let n = geometry.vertex_count();
    if complete.len() != n {
        return Err(Error::InvalidParameter {
            name: "complete",
            reason: format!("{} flags for the tile's {n} vertices", complete.len()),
        });
    }
    check_core(core, n)?;
    if geometry.normal_weighting == crate::geometry::NormalWeighting::Robust {
        // Its position jet reads the graph ball that holds the 100 nearest vertices, a number
        // of rings that depends on the tessellation, where the check below bounds a normal's
        // reach by a fixed ring.
        return Err(Error::Unsupported(
            "mesh tiles with the robust normals: their position jet reads a neighbourhood of \
             100 vertices, not a fixed ring; tile with another weighting or estimate the whole \
             mesh"
                .into(),
        ));
    }
    let dist = distance_to_incomplete(geometry, complete);
    let q = if geometry.normal_weighting.is_fitted() {
        3
    } else {
        1
    };
    // `more`: the rings the tile lacks for this dependency (cutting it with that many more
    // moves every inner vertex that much farther from the incomplete ones); a wider tile can
    // reveal a farther dependency, so it is a lower bound.
    let short = |c: u32, what: String, more: usize| Error::InvalidParameter {
        name: "halo",
        reason: format!(
            "core vertex {c} (tile index): {what}; the halo is too narrow, cut the tile with \
             at least {more} more ring{}",
            if more == 1 { "" } else { "s" }
        ),
    };
    match support {
        TileSupport::Rings(k) => {
            for &c in core {
                let need = k + q;
                if dist[c as usize] < need {
                    return Err(short(
                        c,
                        format!(
                            "its estimate reads its {need}-ring, and a vertex {} rings away \
                             lacks faces",
                            dist[c as usize]
                        ),
                        need - dist[c as usize],
                    ));
                }
            }
        }
        TileSupport::Ball(options) => {
            let ms = MeshSupport::new(geometry, *options);
            let (mut s, mut nb) = (ms.scratch(), Neighborhood::new());
            for &c in core {
                let d = spacing_rings(geometry, c as usize, options.knn);
                if dist[c as usize] <= d {
                    return Err(short(
                        c,
                        format!(
                            "its spacing search expands {d} rings, and a vertex {} rings away \
                             lacks faces",
                            dist[c as usize]
                        ),
                        d + 1 - dist[c as usize],
                    ));
                }
                ms.gather(c as usize, &mut s, &mut nb);
                if let Some(&x) = nb.points.iter().find(|&&x| dist[x as usize] < q) {
                    return Err(short(
                        c,
                        format!(
                            "its support holds vertex {x}, whose normal reads its {q}-ring, \
                             and a vertex {} rings from it lacks faces",
                            dist[x as usize]
                        ),
                        q - dist[x as usize],
                    ));
                }
            }
        }
        TileSupport::Adaptive(fit) => {
            fit.with_mesh_support(geometry, |support, g, prep| {
                adaptive_mesh_check(support, g, prep, fit.support.knn, core, &dist, q)
            })?
            .map_err(|(c, what, more)| short(c, what, more))?;
        }
    }
    let field = estimator.estimate(Surface::Mesh(geometry))?;
    Ok(TileField {
        field: rows_of(&field, core),
        needed_halo: None,
    })
}

/// The vertices within the Euclidean radius `r` of `v` grown over edges through vertices
/// inside the ball: the region of a noise fit ([`crate::neighborhood::anchor`], step 1).
fn ball_over_edges(g: &MeshGeometry<'_>, v: usize, r: f64, out: &mut Vec<u32>) {
    let pos = &g.mesh.positions;
    out.clear();
    out.push(v as u32);
    let mut seen = std::collections::HashSet::from([v as u32]);
    let mut next = 0;
    while next < out.len() {
        let x = out[next] as usize;
        next += 1;
        for &y in g.topology.one_ring.row(x) {
            if seen.insert(y) && (pos[y as usize] - pos[v]).norm_squared() <= r * r {
                out.push(y);
            }
        }
    }
}

/// The adaptive fit's halo check on a mesh tile (module docs): `Err((c, why, more))` for the
/// first core vertex `c` whose estimate reads past the complete vertices, `more` the rings the
/// tile lacks for that dependency. `dist` is the ring
/// distance to the nearest incomplete vertex, `q` the rings a vertex normal reads.
fn adaptive_mesh_check(
    support: &MeshSupport<'_>,
    g: &MeshGeometry<'_>,
    prep: &crate::curvature::m_estimation::MeshPrep,
    knn: usize,
    core: &[u32],
    dist: &[usize],
    q: usize,
) -> std::result::Result<(), (u32, String, usize)> {
    use rayon::prelude::*;
    let n = g.vertex_count();
    // the vertices the core's pooled passes read the fits of
    let mut needed = vec![false; n];
    let mut ring = Vec::new();
    for &c in core {
        if dist[c as usize] < prep.pool_rings {
            return Err((
                c,
                format!(
                    "its pooled pass reads its {}-ring, and a vertex {} rings away lacks faces",
                    prep.pool_rings, dist[c as usize]
                ),
                prep.pool_rings - dist[c as usize],
            ));
        }
        g.topology
            .one_ring
            .rings_into(c, prep.pool_rings, &mut ring);
        for &w in &ring {
            needed[w as usize] = true;
        }
    }
    // the spacing search of `x` stays inside complete vertices (once per vertex)
    // (the rings the tile lacks for it, 0 when it stays inside)
    let spacing_short: Vec<usize> = (0..n)
        .into_par_iter()
        .with_min_len(256)
        .map(|x| (spacing_rings(g, x, knn) + 1).saturating_sub(dist[x]))
        .collect();
    // why the normal of `x` (the weighting's, or the noise fit's jet normal where `x` is
    // dense) may differ from the whole mesh's, if it may
    let normal_issue = |x: usize, region: &mut Vec<u32>| -> Option<(String, usize)> {
        if dist[x] < q {
            return Some((
                format!(
                    "vertex {x}, whose normal reads its {q}-ring, lies {} rings from a vertex \
                     lacking faces",
                    dist[x]
                ),
                q - dist[x],
            ));
        }
        let (dense, radius) = prep.noise_fits?;
        if spacing_short[x] > 0 {
            return Some((
                format!(
                    "vertex {x}, whose spacing decides whether its noise fit replaces its \
                     normal, expands its spacing search to a vertex lacking faces"
                ),
                spacing_short[x],
            ));
        }
        if prep.h[x] >= dense {
            return None;
        }
        ball_over_edges(g, x, radius, region);
        region.iter().find(|&&y| dist[y as usize] < q).map(|&y| {
            (
                format!(
                    "vertex {x}'s noise fit (radius {radius}) holds vertex {y}, whose normal \
                     reads its {q}-ring, {} rings from a vertex lacking faces",
                    dist[y as usize]
                ),
                q - dist[y as usize],
            )
        })
    };
    let issues: Vec<Option<(String, usize)>> = (0..n)
        .into_par_iter()
        .with_min_len(64)
        .map_init(
            || (support.scratch(), Neighborhood::new(), Vec::new()),
            |(s, nb, region), w| {
                if !needed[w] {
                    return None;
                }
                if spacing_short[w] > 0 {
                    return Some((
                        format!(
                            "the fit at vertex {w} expands its spacing search {} rings, and a \
                             vertex {} rings away lacks faces",
                            spacing_rings(g, w, knn),
                            dist[w]
                        ),
                        spacing_short[w],
                    ));
                }
                if let Some((why, more)) = normal_issue(w, region) {
                    return Some((format!("the fit at vertex {w} reads {why}"), more));
                }
                support.gather(w, s, nb);
                nb.points.iter().find_map(|&x| {
                    normal_issue(x as usize, region)
                        .map(|(why, more)| (format!("the support of vertex {w} holds {why}"), more))
                })
            },
        )
        .collect();
    for &c in core {
        g.topology
            .one_ring
            .rings_into(c, prep.pool_rings, &mut ring);
        if let Some((why, more)) = ring.iter().find_map(|&w| issues[w as usize].as_ref()) {
            return Err((c, why.clone(), *more));
        }
    }
    Ok(())
}

/// A tile of a mesh, cut by [`cut_mesh_tile`].
#[derive(Clone, Debug)]
pub struct MeshTile {
    /// The tile: the faces with a vertex within the halo's rings of the core, in the whole
    /// mesh's order, over their vertices and the core's in increasing global index.
    pub mesh: TriMesh,
    /// The global index of each tile vertex (increasing).
    pub global: Vec<u32>,
    /// The tile indices of the core vertices (increasing).
    pub core: Vec<u32>,
    /// Per tile vertex: whether all its faces of the whole mesh are in the tile.
    pub complete: Vec<bool>,
}

/// Cuts the tile of `core` (global vertex indices, increasing) with a halo of `rings` rings
/// from `mesh` (whose topology is `topology`): the vertices within `rings` rings of the core
/// (breadth-first over mesh edges), the faces with a vertex among them, and the flags
/// [`estimate_mesh_tile`] needs. Memory and time are linear in the tile, plus one pass over
/// the faces.
pub fn cut_mesh_tile(
    mesh: &TriMesh,
    topology: &crate::geometry::Topology,
    core: &[u32],
    rings: usize,
) -> Result<MeshTile> {
    let n = mesh.vertex_count();
    check_core(core, n)?;
    let mut within = vec![false; n];
    let mut frontier: Vec<u32> = core.to_vec();
    for &c in core {
        within[c as usize] = true;
    }
    for _ in 0..rings {
        let mut next = Vec::new();
        for &v in &frontier {
            for &w in topology.one_ring.row(v as usize) {
                if !within[w as usize] {
                    within[w as usize] = true;
                    next.push(w);
                }
            }
        }
        frontier = next;
    }
    let faces: Vec<usize> = (0..mesh.face_count())
        .filter(|&f| mesh.triangles[f].iter().any(|&v| within[v as usize]))
        .collect();
    let mut in_tile = within.clone();
    let mut tile_faces_of = vec![0u32; n];
    for &f in &faces {
        for &v in &mesh.triangles[f] {
            in_tile[v as usize] = true;
            tile_faces_of[v as usize] += 1;
        }
    }
    let global: Vec<u32> = (0..n as u32).filter(|&v| in_tile[v as usize]).collect();
    let mut local = vec![u32::MAX; n];
    for (i, &v) in global.iter().enumerate() {
        local[v as usize] = i as u32;
    }
    let positions = global.iter().map(|&v| mesh.positions[v as usize]).collect();
    let triangles = faces
        .iter()
        .map(|&f| mesh.triangles[f].map(|v| local[v as usize]))
        .collect();
    let complete = global
        .iter()
        .map(|&v| tile_faces_of[v as usize] as usize == topology.vertex_faces.row(v as usize).len())
        .collect();
    Ok(MeshTile {
        mesh: TriMesh::new(positions, triangles)?,
        core: core.iter().map(|&c| local[c as usize]).collect(),
        global,
        complete,
    })
}
