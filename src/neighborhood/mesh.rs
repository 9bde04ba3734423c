//! The support region of a mesh vertex, grown over mesh edges (thesis §5.1.3).

use super::{
    replaced_centre_normal, LocalDijkstra, Neighborhood, StampSet, SupportOptions, SupportRegion,
};
use crate::geometry::{MeshGeometry, Vec3};

/// Support regions on a triangle mesh (thesis §5.1.3, DESIGN.md §4).
///
/// For a centre vertex `c` at `p_c`:
/// 1. **Scale.** `h` is the mean Euclidean distance from `c` to its `K` nearest vertices
///    ([`SupportOptions::knn`]) among the *grown candidates*: the rings of `c` (breadth-first
///    over mesh edges) up to the first ring by which at least `K` vertices besides `c` have been
///    reached, plus one more ring, so that a vertex two edges away but close in space (common
///    on anisotropic meshes) can count. Ties are broken by vertex index.
/// 2. **Ball.** With `r = factor x h`, the region holds every vertex `x` with
///    `|p_x - p_c| <= r` that is reachable from `c` by a path of mesh edges whose vertices all lie
///    in that ball, plus the whole one-ring of `c` and the `K` nearest vertices of step 1, wherever
///    they lie (those outside the ball are kept but not grown from).
///
///    Growing over edges, instead of taking every vertex in the ball, is a deliberate choice:
///    another sheet of the surface that comes close in space (the far side of a thin plate, the
///    other jaw of a narrow slot, a separate component) is not mixed into the fit, because
///    reaching it along the surface means leaving the ball. On a single smooth sheet the two
///    definitions agree (tested on a grid against a brute-force ball).
/// 3. **Distances.** Geodesic distances to `c` are approximated by Dijkstra's algorithm along
///    the mesh edges inside the region ([`LocalDijkstra`]); a region point that cannot be
///    reached inside the region (possible only for one of the `K` nearest of step 1) gets its
///    Euclidean distance, a lower bound.
/// 4. **Core.** `c` and its one-ring.
///
/// Points are ordered: the centre, then breadth-first discovery order, then any `K`-nearest
/// vertex not reached by the growth. `min_cos` combines the vertex normal and the normals of
/// its non-degenerate incident faces. `edges` holds every mesh edge between region points.
///
/// ```
/// use curvest::geometry::{MeshGeometry, NormalWeighting, Point3, TriMesh};
/// use curvest::neighborhood::{MeshSupport, Neighborhood, SupportOptions, SupportRegion};
/// // a unit square split in two triangles
/// let m = TriMesh::new(
///     vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.), Point3::new(1., 1., 0.)],
///     vec![[0, 1, 2], [1, 3, 2]],
/// ).unwrap();
/// let g = MeshGeometry::new(&m, NormalWeighting::Area);
/// let support = MeshSupport::new(&g, SupportOptions::default());
/// let (mut scratch, mut nb) = (support.scratch(), Neighborhood::new());
/// support.gather(0, &mut scratch, &mut nb);
/// assert_eq!(nb.len(), 4); // everything is within 3 h
/// assert_eq!(nb.core_count(), 3); // the centre and its one-ring
/// assert!((nb.distances[3] - 2.0).abs() < 1e-15); // vertex 3 is two unit edges away
/// ```
#[derive(Clone, Copy, Debug)]
pub struct MeshSupport<'g> {
    geometry: &'g MeshGeometry<'g>,
    options: SupportOptions,
    anchored: Option<&'g [f64]>,
}

/// Per-thread working memory of [`MeshSupport`]: two `#V`-long arrays (stamp marks and the
/// vertex-to-entry map) and small buffers sized by the region.
#[derive(Clone, Debug)]
pub struct MeshScratch {
    seen: StampSet,
    local: Vec<u32>,
    queue: Vec<u32>,
    candidates: Vec<(f64, u32)>,
    nearest: Vec<u32>,
    dijkstra: LocalDijkstra,
    geodesic: Vec<f64>,
    faces: Vec<u32>,
}

/// The valence above which [`MeshSupport`]'s search for the `K` nearest vertices does not grow
/// through a vertex other than the centre (a regular mesh's valence is about 6; only the hub
/// of a fan of over a thousand triangles reaches this). The hub stays a candidate; its ring is
/// not scanned from every one of its neighbours, and where it lies in another centre's region
/// its edges and faces are found from the other region points (see `gather`).
pub const MAX_GROWN_VALENCE: usize = 1024;

impl<'g> MeshSupport<'g> {
    /// A provider over `geometry` (its vertex normals, face normals and topology are used).
    pub fn new(geometry: &'g MeshGeometry<'g>, options: SupportOptions) -> Self {
        Self {
            geometry,
            options,
            anchored: None,
        }
    }

    /// The same provider with a noise-anchored spacing per vertex ([`super::anchor`]; 0 where a
    /// vertex is not anchored): a region's spacing is `max(h, spacing[centre])`, and
    /// [`Neighborhood::noise_anchored`] says where it was raised. [`SupportRegion::spacing`]
    /// stays the `K`-nearest distance.
    ///
    /// # Panics
    /// If `spacing.len()` is not the vertex count.
    pub fn with_anchored_spacing(mut self, spacing: &'g [f64]) -> Self {
        assert_eq!(
            spacing.len(),
            self.geometry.vertex_count(),
            "one spacing per vertex"
        );
        self.anchored = Some(spacing);
        self
    }

    /// The options.
    pub fn options(&self) -> &SupportOptions {
        &self.options
    }

    /// The mesh geometry.
    pub fn geometry(&self) -> &'g MeshGeometry<'g> {
        self.geometry
    }

    /// Step 1: fills `s.nearest` with the `K` nearest grown candidates and returns `h`.
    fn nearest(&self, c: usize, s: &mut MeshScratch) -> f64 {
        let topo = &self.geometry.topology;
        let pos = &self.geometry.mesh.positions;
        let k = self.options.knn;
        s.seen.clear();
        s.queue.clear();
        s.queue.push(c as u32);
        s.seen.insert(c);
        let mut ring_start = 0;
        loop {
            let ring_end = s.queue.len();
            if ring_start == ring_end {
                break; // the component is exhausted
            }
            // whether K vertices besides the centre were reached before this ring: then this
            // ring is the extra one
            let had_enough = ring_end > k; // ring_end - 1 vertices besides the centre
            for i in ring_start..ring_end {
                let x = s.queue[i] as usize;
                let row = topo.one_ring.row(x);
                // The candidates grow through a vertex of very high valence only from the
                // centre: otherwise every neighbour of a fan's hub would scan the hub's whole
                // ring, a pass quadratic in its valence (the hub itself is still a candidate).
                if x != c && row.len() > MAX_GROWN_VALENCE {
                    continue;
                }
                for &y in row {
                    if s.seen.insert(y as usize) {
                        s.queue.push(y);
                    }
                }
            }
            ring_start = ring_end;
            if had_enough {
                break;
            }
        }
        s.candidates.clear();
        s.candidates.extend(
            s.queue[1..]
                .iter()
                .map(|&y| ((pos[y as usize] - pos[c]).norm(), y)),
        );
        let by = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        if k < s.candidates.len() {
            s.candidates.select_nth_unstable_by(k, by);
            s.candidates.truncate(k);
        }
        s.nearest.clear();
        s.nearest.extend(s.candidates.iter().map(|x| x.1));
        if s.candidates.is_empty() {
            0.0
        } else {
            s.candidates.iter().map(|x| x.0).sum::<f64>() / s.candidates.len() as f64
        }
    }
}

impl SupportRegion for MeshSupport<'_> {
    type Scratch = MeshScratch;

    fn spacing(&self, centre: usize, s: &mut MeshScratch) -> f64 {
        self.nearest(centre, s)
    }

    fn scratch(&self) -> MeshScratch {
        let n = self.geometry.vertex_count();
        MeshScratch {
            seen: StampSet::new(n),
            local: vec![u32::MAX; n],
            queue: Vec::new(),
            candidates: Vec::new(),
            nearest: Vec::new(),
            dijkstra: LocalDijkstra::new(),
            geodesic: Vec::new(),
            faces: Vec::new(),
        }
    }

    fn len(&self) -> usize {
        self.geometry.vertex_count()
    }

    fn gather(&self, centre: usize, s: &mut MeshScratch, out: &mut Neighborhood) {
        let g = self.geometry;
        let topo = &g.topology;
        let pos = &g.mesh.positions;
        let normals = &g.vertex_normals;
        assert!(
            s.seen.capacity() == pos.len(),
            "scratch from another provider"
        );
        out.clear();
        out.centre = centre as u32;
        out.has_edges = true;
        let nearest = self.nearest(centre, s);
        let h = self.anchored.map_or(nearest, |a| a[centre].max(nearest));
        out.noise_anchored = h > nearest;
        let r = self.options.factor * h.max(self.options.min_spacing);
        out.mean_knn_distance = h;
        out.radius = r;
        let r2 = r * r;
        let pc = pos[centre];

        // Step 2: grow over edges through vertices inside the ball.
        s.seen.clear();
        s.seen.insert(centre);
        s.local[centre] = 0;
        out.push(centre as u32, Vec3::zeros(), normals[centre], true);
        let mut next = 0;
        while next < out.points.len() {
            let x = out.points[next] as usize;
            let is_centre = next == 0;
            next += 1;
            if !is_centre && out.offsets[next - 1].norm_squared() > r2 {
                continue; // kept (one-ring or nearest) but outside the ball: not grown from
            }
            for &y in topo.one_ring.row(x) {
                let yu = y as usize;
                if !s.seen.insert(yu) {
                    continue;
                }
                let off = pos[yu] - pc;
                if is_centre || off.norm_squared() <= r2 {
                    s.local[yu] = out.points.len() as u32;
                    out.push(y, off, normals[yu], is_centre);
                } else {
                    s.local[yu] = u32::MAX;
                }
            }
        }
        for i in 0..s.nearest.len() {
            let y = s.nearest[i] as usize;
            if !s.seen.contains(y) || s.local[y] == u32::MAX {
                s.seen.insert(y);
                s.local[y] = out.points.len() as u32;
                out.push(y as u32, pos[y] - pc, normals[y], false);
            }
        }

        // Edges between region points, and the normal cosines.
        let robust = self.options.robust_normals;
        let mut nc = normals[centre];
        if robust {
            // the core's normals (the one-ring), where the surface has not yet turned by more
            // than about `kappa h`
            let core: Vec3 = (1..out.points.len())
                .filter(|&a| out.core[a])
                .map(|a| out.normals[a])
                .sum();
            if let Some(m) = replaced_centre_normal(nc, core) {
                nc = m;
                out.normals[0] = m;
                out.centre_normal_replaced = true;
            }
        }
        // A point of very high valence (a fan's hub) other than the centre is not scanned:
        // its edges to region points are found from their side, and its faces are those of
        // the other region points that contain it, so that each centre costs its region's
        // size, not the hub's valence.
        let high = |x: usize| x != centre && topo.one_ring.row(x).len() > MAX_GROWN_VALENCE;
        for a in 0..out.points.len() {
            let x = out.points[a] as usize;
            let x_high = high(x);
            if !x_high {
                for &y in topo.one_ring.row(x) {
                    let yu = y as usize;
                    if s.seen.contains(yu) {
                        let b = s.local[yu];
                        if b != u32::MAX && (b as usize > a || high(yu)) {
                            out.edges.push([a as u32, b]);
                        }
                    }
                }
            }
            let nx = out.normals[a];
            let mut mc = if nx == Vec3::zeros() {
                f64::NEG_INFINITY
            } else {
                nx.dot(&nc)
            };
            s.faces.clear();
            if x_high {
                for &y in &out.points {
                    if y as usize != x && !high(y as usize) {
                        s.faces.extend(
                            topo.vertex_faces
                                .row(y as usize)
                                .iter()
                                .filter(|&&f| g.mesh.triangles[f as usize].contains(&(x as u32))),
                        );
                    }
                }
            } else {
                s.faces.extend_from_slice(topo.vertex_faces.row(x));
            }
            for &f in &s.faces {
                if g.face_ok(f as usize) {
                    let nf = g.face_normals[f as usize];
                    let c = nf.dot(&nc);
                    // with the guard, a face flipped against its own vertex does not count
                    if c < mc && !(robust && nx != Vec3::zeros() && nf.dot(&nx) < 0.0) {
                        mc = c;
                    }
                }
            }
            out.min_cos.push(mc);
        }

        // Step 3: local geodesic distances.
        s.dijkstra
            .distances_from_first(&out.offsets, &out.edges, &mut s.geodesic);
        out.distances
            .extend(s.geodesic.iter().zip(&out.offsets).map(|(&d, o)| {
                if d.is_finite() {
                    d
                } else {
                    o.norm()
                }
            }));
    }
}
