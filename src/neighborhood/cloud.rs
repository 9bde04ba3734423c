//! The support region of a point in a point cloud (thesis §5.1.3), from a spatial index.

use super::{
    replaced_centre_normal, Hit, Neighborhood, SpatialIndex, SupportOptions, SupportRegion,
};
use crate::error::{Error, Result};
use crate::geometry::CloudGeometry;
use crate::geometry::{Point3, Vec3};

/// Support regions on a point cloud (thesis §5.1.3, §5.1.4; DESIGN.md §4), built from the two
/// queries of a [`SpatialIndex`].
///
/// For a centre `c`: its `K` nearest other points ([`SupportOptions::knn`], from
/// [`SpatialIndex::k_nearest`] with `K + 1` to account for `c` itself) form the core and give
/// `h`, their mean distance; the region is the core plus every point within `r = factor x h`
/// ([`SpatialIndex::within_radius`]). Distances are Euclidean. There are no edges
/// (`has_edges = false`), so the edge sampler falls back to the pairs `(c, j)`.
///
/// Points are ordered: the centre, the core by increasing distance, the rest by increasing
/// distance (ties by index), whatever order the index returns its hits in.
///
/// ```
/// use curvest::geometry::{Point3, Vec3};
/// use curvest::neighborhood::{BruteForceIndex, CloudSupport, Neighborhood, SupportOptions, SupportRegion};
/// let p: Vec<Point3> = (0..10).map(|i| Point3::new(i as f64, 0., 0.)).collect();
/// let n = vec![Vec3::z(); 10];
/// let index = BruteForceIndex::new(&p);
/// let opts = SupportOptions::default().with_knn(2)?;
/// let support = CloudSupport::new(&p, &n, &index, opts)?;
/// let (mut scratch, mut nb) = (support.scratch(), Neighborhood::new());
/// support.gather(0, &mut scratch, &mut nb);
/// // h = (1 + 2) / 2 = 1.5, r = 4.5: points 0..=4, of which 1 and 2 are the core
/// assert_eq!(nb.points, vec![0, 1, 2, 3, 4]);
/// assert_eq!(nb.core, vec![true, true, true, false, false]);
/// # Ok::<(), curvest::Error>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct CloudSupport<'a, I: SpatialIndex> {
    positions: &'a [Point3],
    normals: &'a [Vec3],
    index: &'a I,
    options: SupportOptions,
}

/// Per-thread working memory of [`CloudSupport`]: the query results.
#[derive(Clone, Debug, Default)]
pub struct CloudScratch {
    nearest: Vec<Hit>,
    ball: Vec<Hit>,
}

impl<'a, I: SpatialIndex> CloudSupport<'a, I> {
    /// A provider over `positions` with unit `normals` (zero where a point has none), using
    /// `index`, which must index exactly `positions` (same order).
    pub fn new(
        positions: &'a [Point3],
        normals: &'a [Vec3],
        index: &'a I,
        options: SupportOptions,
    ) -> Result<Self> {
        if normals.len() != positions.len() {
            return Err(Error::InvalidMesh(format!(
                "{} normals given for {} points",
                normals.len(),
                positions.len()
            )));
        }
        if positions.len() >= u32::MAX as usize {
            return Err(Error::InvalidMesh(format!(
                "{} points exceed the limit of {}",
                positions.len(),
                u32::MAX - 1
            )));
        }
        Ok(Self {
            positions,
            normals,
            index,
            options,
        })
    }

    /// A provider over a [`CloudGeometry`]'s points and normals.
    pub fn from_geometry(
        geometry: &'a CloudGeometry<'a>,
        index: &'a I,
        options: SupportOptions,
    ) -> Result<Self> {
        Self::new(&geometry.cloud.positions, &geometry.normals, index, options)
    }

    /// The options.
    pub fn options(&self) -> &SupportOptions {
        &self.options
    }
}

impl<I: SpatialIndex> CloudSupport<'_, I> {
    /// The `K` nearest points of `centre` into `s.nearest` (by distance) and their mean
    /// distance `h` (0 when there are none).
    fn nearest(&self, centre: usize, s: &mut CloudScratch) -> f64 {
        let pc = self.positions[centre];
        self.index
            .k_nearest(&pc, self.options.knn + 1, &mut s.nearest);
        s.nearest.retain(|h| h.index as usize != centre);
        s.nearest.sort_unstable_by(Hit::cmp_by_distance);
        s.nearest.truncate(self.options.knn);
        if s.nearest.is_empty() {
            0.0
        } else {
            s.nearest
                .iter()
                .map(|x| (self.positions[x.index as usize] - pc).norm())
                .sum::<f64>()
                / s.nearest.len() as f64
        }
    }
}

impl<I: SpatialIndex> SupportRegion for CloudSupport<'_, I> {
    type Scratch = CloudScratch;

    fn scratch(&self) -> CloudScratch {
        CloudScratch::default()
    }

    fn len(&self) -> usize {
        self.positions.len()
    }

    /// The index's locality order (the kd-tree's leaf order): a cloud's points are often in no
    /// spatial order at all (scans merge passes, samplers draw at random).
    fn visit_order(&self) -> Option<&[u32]> {
        self.index
            .locality_order()
            .filter(|o| o.len() == self.positions.len())
    }

    fn spacing(&self, centre: usize, s: &mut CloudScratch) -> f64 {
        self.nearest(centre, s)
    }

    fn gather(&self, centre: usize, s: &mut CloudScratch, out: &mut Neighborhood) {
        let pc = self.positions[centre];
        let nc = self.normals[centre];
        out.clear();
        out.centre = centre as u32;
        out.has_edges = false;

        let h = self.nearest(centre, s);
        let r = self.options.factor * h.max(self.options.min_spacing);
        out.mean_knn_distance = h;
        out.radius = r;
        self.index.within_radius(&pc, r, &mut s.ball);
        s.ball.sort_unstable_by(Hit::cmp_by_distance);

        // the centre's normal against its core's, the `K` nearest
        // ([`SupportOptions::robust_normals`])
        let mut nc = nc;
        if self.options.robust_normals {
            let core: Vec3 = s
                .nearest
                .iter()
                .filter(|hit| hit.index as usize != centre)
                .map(|hit| self.normals[hit.index as usize])
                .sum();
            if let Some(m) = replaced_centre_normal(nc, core) {
                nc = m;
                out.centre_normal_replaced = true;
            }
        }
        let cos = |n: Vec3| {
            if n == Vec3::zeros() {
                f64::NEG_INFINITY
            } else {
                n.dot(&nc)
            }
        };
        out.push(centre as u32, Vec3::zeros(), nc, true);
        out.min_cos.push(cos(nc));
        for (list, core) in [(&s.nearest, true), (&s.ball, false)] {
            for hit in list.iter() {
                let j = hit.index as usize;
                if j == centre || (!core && s.nearest.iter().any(|x| x.index == hit.index)) {
                    continue;
                }
                out.push(hit.index, self.positions[j] - pc, self.normals[j], core);
                out.min_cos.push(cos(self.normals[j]));
            }
        }
        out.distances.extend(out.offsets.iter().map(|o| o.norm()));
    }
}
