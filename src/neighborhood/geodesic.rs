//! Local geodesic distances: Dijkstra's algorithm on the edges of a small region.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::geometry::Vec3;

#[derive(Clone, Copy, Debug)]
struct Entry {
    dist: f64,
    node: u32,
}

impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    // reversed: BinaryHeap is a max-heap and we pop the smallest distance (ties: smaller node)
    fn cmp(&self, o: &Self) -> Ordering {
        o.dist.total_cmp(&self.dist).then(o.node.cmp(&self.node))
    }
}

/// Reusable working memory for single-source shortest paths over the edges of a region
/// (E. W. Dijkstra, "A note on two problems in connexion with graphs", 1959), with the
/// Euclidean length of each edge as its cost.
///
/// The graph is given as points (any coordinates, for example offsets from the centre) and
/// undirected edges between their indices; the source is point 0. Every buffer (the binary
/// heap, the adjacency in CSR form, the settled flags) is kept between calls, so a thread can
/// run it for each vertex of a large mesh without allocating. Its cost is
/// `O((n + m) log n)` for `n` points and `m` edges of the region, independent of the mesh size.
///
/// The path length along edges is an upper bound of the geodesic distance on the surface that
/// converges to it only for well-shaped, refined meshes: on a regular triangular lattice of
/// spacing `l` the edge distance is the lattice's hexagonal norm, between the Euclidean distance
/// and `2/sqrt(3)` times it.
///
/// ```
/// use curvest::geometry::Vec3;
/// use curvest::neighborhood::LocalDijkstra;
/// let p = [Vec3::zeros(), Vec3::new(1., 0., 0.), Vec3::new(1., 1., 0.), Vec3::new(5., 5., 0.)];
/// let mut d = Vec::new();
/// LocalDijkstra::new().distances_from_first(&p, &[[0, 1], [1, 2]], &mut d);
/// assert_eq!(&d[..3], &[0.0, 1.0, 2.0]);
/// assert!(d[3].is_infinite()); // not connected
/// ```
#[derive(Clone, Debug, Default)]
pub struct LocalDijkstra {
    heap: BinaryHeap<Entry>,
    start: Vec<u32>,
    adj: Vec<u32>,
    done: Vec<bool>,
}

impl LocalDijkstra {
    /// Empty working memory.
    pub fn new() -> Self {
        Self::default()
    }

    /// Fills `dist` (resized to `points.len()`) with the shortest edge-path length from
    /// `points[0]` to each point along `edges` (pairs of point indices, either order).
    /// Points that cannot be reached get `f64::INFINITY`.
    ///
    /// # Panics
    /// If an edge refers to an index `>= points.len()`.
    pub fn distances_from_first(
        &mut self,
        points: &[Vec3],
        edges: &[[u32; 2]],
        dist: &mut Vec<f64>,
    ) {
        let n = points.len();
        dist.clear();
        dist.resize(n, f64::INFINITY);
        if n == 0 {
            return;
        }
        // adjacency in CSR form by counting sort
        self.start.clear();
        self.start.resize(n + 1, 0);
        for e in edges {
            self.start[e[0] as usize + 1] += 1;
            self.start[e[1] as usize + 1] += 1;
        }
        for i in 0..n {
            self.start[i + 1] += self.start[i];
        }
        self.adj.clear();
        self.adj.resize(2 * edges.len(), 0);
        // Fill each row backwards from its end: `start[i + 1]` (the end of row `i`) is the
        // cursor. Afterwards `start[i + 1]` holds the beginning of row `i`, and row `i` ends
        // where row `i + 1` begins (`start[i + 2]`), or at `adj.len()` for the last row.
        for e in edges {
            for (a, b) in [(e[0], e[1]), (e[1], e[0])] {
                let s = &mut self.start[a as usize + 1];
                *s -= 1;
                self.adj[*s as usize] = b;
            }
        }
        self.done.clear();
        self.done.resize(n, false);
        self.heap.clear();
        dist[0] = 0.0;
        self.heap.push(Entry { dist: 0.0, node: 0 });
        while let Some(Entry { dist: d, node }) = self.heap.pop() {
            let x = node as usize;
            if self.done[x] {
                continue;
            }
            self.done[x] = true;
            let lo = self.start[x + 1] as usize;
            let hi = if x + 2 <= n {
                self.start[x + 2] as usize
            } else {
                self.adj.len()
            };
            for k in lo..hi {
                let y = self.adj[k] as usize;
                if self.done[y] {
                    continue;
                }
                let nd = d + (points[y] - points[x]).norm();
                if nd < dist[y] {
                    dist[y] = nd;
                    self.heap.push(Entry {
                        dist: nd,
                        node: y as u32,
                    });
                }
            }
        }
    }
}
