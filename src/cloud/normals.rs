//! Normals of point clouds: PCA of the k nearest points, consistent orientation by propagation
//! over a minimum spanning tree (Hoppe et al. 1992), and a per-component outward or
//! towards-the-viewpoint flip.
//!
//! The method is described in the [`cloud`](crate::cloud#normals-method) module documentation.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rayon::prelude::*;

use super::jet::jet_normals;
use super::kdtree::{KdTree, KnnTable};
use crate::error::{Error, Result};
use crate::geometry::pca::pca_normal;
use crate::geometry::point_jet::JetOptions;
use crate::geometry::CloudGeometry;
use crate::geometry::{Point3, PointCloud, Vec3};

/// Default number of nearest points (the point itself included) for the PCA normal and the
/// orientation graph: 12.
///
/// Why 12: on a uniform sampling of spacing `h` the 12 nearest points reach
/// `r ~ h sqrt(12 / pi) ~ 2h`: the first ring (about 6 points) and half the second. The PCA
/// normal has two errors (Mitra and Nguyen, "Estimating surface normals in noisy point cloud
/// data", SoCG 2003): noise of deviation `sigma` tilts it by about `sigma / (r sqrt(k))`, which
/// falls as the neighbourhood grows, and curvature `kappa` with irregular sampling biases it by
/// up to about `kappa r`, which grows with it. Fewer than about 8 points leave the 3x3
/// covariance ill-conditioned on irregular samplings (a neighbourhood that is nearly a line);
/// beyond about 16 the curvature bias and the blurring of sharp features dominate. 12 is in
/// the middle of that range, and its graph is well connected for the propagation.
pub const DEFAULT_NORMAL_K: usize = 12;

/// How computed normals are estimated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalMethod {
    /// PCA of the `k` nearest points (Hoppe et al. 1992).
    Pca,
    /// A robust osculating jet at a scale chosen per point, with outlier flags
    /// ([`crate::cloud#jet-normals`]). The default: on the scan-like clouds of the cloud
    /// suite (docs/clouds.md) the curvature from jet normals is far more accurate than from
    /// PCA normals on clean clouds and at most noise levels.
    #[default]
    Jet,
}

impl NormalMethod {
    /// The name on the command line: `pca`, `jet`.
    pub fn name(self) -> &'static str {
        match self {
            NormalMethod::Pca => "pca",
            NormalMethod::Jet => "jet",
        }
    }

    /// Parses `pca` or `jet`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for any other name.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "pca" => Ok(NormalMethod::Pca),
            "jet" => Ok(NormalMethod::Jet),
            _ => Err(Error::InvalidParameter {
                name: "cloud normals",
                reason: format!("unknown method `{name}` (pca or jet)"),
            }),
        }
    }
}

/// Options for [`estimate_normals`] and [`prepare_cloud`].
#[derive(Clone, Debug, PartialEq)]
pub struct CloudNormalOptions {
    /// How normals are computed. Default [`NormalMethod::Jet`].
    pub method: NormalMethod,
    /// The jet's options (used by [`NormalMethod::Jet`]).
    pub jet: JetOptions,
    /// Number of nearest points (the point itself included) for PCA and for the orientation
    /// graph; at least 3. Default [`DEFAULT_NORMAL_K`].
    pub k: usize,
    /// Scanner position: when set, each component's normals are flipped to face it (on the
    /// whole); when `None`, to point outward by the signed-volume rule.
    pub viewpoint: Option<Point3>,
    /// Recompute normals even if the cloud has some (command line: `--recompute-normals`).
    pub recompute: bool,
}

impl Default for CloudNormalOptions {
    fn default() -> Self {
        Self {
            method: NormalMethod::default(),
            jet: JetOptions::default(),
            k: DEFAULT_NORMAL_K,
            viewpoint: None,
            recompute: false,
        }
    }
}

impl CloudNormalOptions {
    /// The defaults.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets `k`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `k < 3` (a plane needs three points).
    pub fn with_k(mut self, k: usize) -> Result<Self> {
        check_k(k)?;
        self.k = k;
        Ok(self)
    }

    /// Sets the viewpoint.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if a coordinate is not finite.
    pub fn with_viewpoint(mut self, viewpoint: Option<Point3>) -> Result<Self> {
        if let Some(v) = viewpoint {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(Error::InvalidParameter {
                    name: "viewpoint",
                    reason: format!("must be finite, got ({}, {}, {})", v.x, v.y, v.z),
                });
            }
        }
        self.viewpoint = viewpoint;
        Ok(self)
    }

    /// Sets the normal method.
    pub fn with_method(mut self, method: NormalMethod) -> Self {
        self.method = method;
        self
    }

    /// Sets the jet's options.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if they are invalid ([`JetOptions::validate`]).
    pub fn with_jet(mut self, jet: JetOptions) -> Result<Self> {
        jet.validate()?;
        self.jet = jet;
        Ok(self)
    }

    /// The number of points the normals need: `k`, or the jet ladder's smallest size when
    /// that is larger and the method is the jet (larger sizes are left out on smaller
    /// clouds).
    pub fn needed_k(&self) -> usize {
        match self.method {
            NormalMethod::Pca => self.k,
            NormalMethod::Jet => self.k.max(self.jet.ladder[0]),
        }
    }

    /// Sets the recompute flag.
    pub fn with_recompute(mut self, recompute: bool) -> Self {
        self.recompute = recompute;
        self
    }
}

fn check_k(k: usize) -> Result<()> {
    if k < 3 {
        return Err(Error::InvalidParameter {
            name: "k",
            reason: format!("at least 3 points are needed for a normal, got {k}"),
        });
    }
    Ok(())
}

/// Where the normals came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalSource {
    /// Read with the cloud, used as given (normalised).
    Given,
    /// Computed by PCA and oriented.
    Computed,
}

/// What [`estimate_normals`] or [`prepare_cloud`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalReport {
    /// Given or computed.
    pub source: NormalSource,
    /// The method of computed normals (`None` for given ones).
    pub method: Option<NormalMethod>,
    /// Points left with a zero normal: degenerate PCA neighbourhoods (all coincident or
    /// collinear), or given normals that were zero or not finite. Outliers are not counted
    /// here.
    pub degenerate: usize,
    /// Points the jet flagged as outliers (zero normal, see [`PreparedCloud::outliers`]).
    pub outliers: usize,
    /// Connected components of the k-nearest graph over the points with a normal (0 for given
    /// normals).
    pub components: usize,
    /// Components whose normals were all negated by the outward or viewpoint rule.
    pub flipped_components: usize,
}

/// PCA normals (unoriented) from a k-nearest table: row `i` of `knn` is the neighbourhood of
/// point `i`. Returns the unit normals (zero for degenerate neighbourhoods, see
/// [`DEGENERATE_RATIO`](super::DEGENERATE_RATIO)) and the number of degenerate ones. Parallel, gathering.
///
/// # Errors
/// [`Error::InvalidParameter`] (`knn`) if the table does not have one row per point.
pub fn pca_normals(points: &[Point3], knn: &KnnTable) -> Result<(Vec<Vec3>, usize)> {
    check_sizes(points.len(), knn.len(), points.len())?;
    let normals: Vec<Vec3> = (0..knn.len())
        .into_par_iter()
        .map(|i| pca_normal(points, knn.indices(i)).unwrap_or_else(Vec3::zeros))
        .collect();
    let degenerate = normals.iter().filter(|n| **n == Vec3::zeros()).count();
    Ok((normals, degenerate))
}

/// Checks that a k-nearest table and a normal array match the number of points (a table's
/// indices are below its row count, so equal sizes keep every index in range).
fn check_sizes(points: usize, rows: usize, normals: usize) -> Result<()> {
    if rows != points || normals != points {
        return Err(Error::InvalidParameter {
            name: "knn",
            reason: format!(
                "{points} points, {rows} k-nearest rows and {normals} normals: they must agree"
            ),
        });
    }
    Ok(())
}

/// Orients `normals` consistently (minimum spanning tree propagation, Hoppe et al. 1992 §3.3)
/// over the symmetrised graph of `knn`, then flips each connected component outward (signed
/// volume) or towards `viewpoint`; see the
/// [`cloud` module documentation](crate::cloud#normals-method). Zero normals are left alone
/// and take no part. Returns `(components, flipped_components)`.
///
/// # Errors
/// [`Error::InvalidParameter`] (`knn`) if `points`, `knn` and `normals` differ in length.
pub fn orient_normals(
    points: &[Point3],
    knn: &KnnTable,
    normals: &mut [Vec3],
    viewpoint: Option<Point3>,
) -> Result<(usize, usize)> {
    check_sizes(points.len(), knn.len(), normals.len())?;
    let n = normals.len();
    let has: Vec<bool> = normals.iter().map(|v| *v != Vec3::zeros()).collect();
    // Symmetrised k-nearest graph over points with a normal (mutual pairs appear twice,
    // which is harmless for Prim), in CSR form: for i in increasing order and j in its row,
    // the pairs (i, j) and (j, i), each row keeping its pairs in order of appearance. Two
    // counting passes with plain loops (no iterator adaptors in the hot path).
    let edge_ok = |i: usize, j: u32| has[j as usize] && j as usize != i;
    let mut offsets = vec![0usize; n + 1];
    for i in (0..n).filter(|&i| has[i]) {
        for &j in &knn.indices(i)[1..] {
            if edge_ok(i, j) {
                offsets[i + 1] += 1;
                offsets[j as usize + 1] += 1;
            }
        }
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets[..n].to_vec();
    let mut items = vec![0u32; offsets[n]];
    for i in (0..n).filter(|&i| has[i]) {
        for &j in &knn.indices(i)[1..] {
            if edge_ok(i, j) {
                items[fill[i]] = j;
                fill[i] += 1;
                items[fill[j as usize]] = i as u32;
                fill[j as usize] += 1;
            }
        }
    }
    drop(fill);
    let row = |v: usize| &items[offsets[v]..offsets[v + 1]];

    // Prim's algorithm, lazily: `best[u]` is the lightest known edge into u from the tree;
    // the heap holds (weight bits, vertex, parent), weights in [0, 1] so their bit patterns
    // order like the values; ties go to the lower vertex index.
    const NONE: u32 = u32::MAX;
    let mut comp = vec![NONE; n];
    let mut best = vec![f64::INFINITY; n];
    let mut heap: BinaryHeap<Reverse<(u64, u32, u32)>> = BinaryHeap::new();
    let mut members: Vec<u32> = Vec::new();
    let mut components = 0usize;
    let mut flipped = 0usize;
    for root in 0..n {
        if comp[root] != NONE || !has[root] {
            continue;
        }
        let c = components as u32;
        components += 1;
        members.clear();
        heap.push(Reverse((0, root as u32, root as u32)));
        while let Some(Reverse((_, v, parent))) = heap.pop() {
            let v = v as usize;
            if comp[v] != NONE {
                continue;
            }
            comp[v] = c;
            members.push(v as u32);
            let np = normals[parent as usize];
            if normals[v].dot(&np) < 0.0 {
                normals[v] = -normals[v];
            }
            let nv = normals[v];
            for &u in row(v) {
                let u = u as usize;
                if comp[u] != NONE {
                    continue;
                }
                // `1 - |cos|`, clamped to +0 (rounding can make |cos| exceed 1).
                let w = 1.0 - nv.dot(&normals[u]).abs();
                let w = if w > 0.0 { w } else { 0.0 };
                if w < best[u] {
                    best[u] = w;
                    heap.push(Reverse((w.to_bits(), u as u32, v as u32)));
                }
            }
        }
        if component_score(points, knn, normals, &members, viewpoint) < 0.0 {
            flipped += 1;
            for &m in &members {
                normals[m as usize] = -normals[m as usize];
            }
        }
    }
    Ok((components, flipped))
}

/// The orientation score of a component (positive: keep): signed volume without a viewpoint,
/// the summed cosine towards the viewpoint with one.
fn component_score(
    points: &[Point3],
    knn: &KnnTable,
    normals: &[Vec3],
    members: &[u32],
    viewpoint: Option<Point3>,
) -> f64 {
    match viewpoint {
        Some(v) => members
            .iter()
            .map(|&m| {
                let d = v - points[m as usize];
                let len = d.norm();
                if len > 0.0 {
                    normals[m as usize].dot(&d) / len
                } else {
                    0.0
                }
            })
            .sum(),
        None => {
            let inv = 1.0 / members.len() as f64;
            let origin = points[members[0] as usize];
            let centroid = origin
                + members
                    .iter()
                    .fold(Vec3::zeros(), |s, &m| s + (points[m as usize] - origin))
                    * inv;
            let k = knn.k() as f64;
            members
                .iter()
                .map(|&m| {
                    let m = m as usize;
                    let r = knn.distances(m)[knn.k() - 1];
                    let area = std::f64::consts::PI * r * r / k;
                    area * (points[m] - centroid).dot(&normals[m])
                })
                .sum()
        }
    }
}

/// Unit normals for the points of `tree` (a cloud without normals): PCA of the `options.k`
/// nearest points or the jet ([`NormalMethod`]), oriented by propagation over the `options.k`
/// nearest graph and flipped per component (see the
/// [`cloud` module documentation](crate::cloud#normals-method)). Ignores `options.recompute`
/// and any normals the cloud has. Returns the normals (zero where the neighbourhood is
/// degenerate and for outliers), the k-nearest table of the orientation, the outlier flags and
/// the report.
///
/// ```
/// use curvest::cloud::{estimate_normals, CloudNormalOptions, KdTree};
/// use curvest::geometry::Point3;
///
/// // A 10 x 10 grid in the plane z = 0, scanned from above.
/// let pts: Vec<Point3> = (0..100)
///     .map(|i| Point3::new((i % 10) as f64, (i / 10) as f64, 0.0))
///     .collect();
/// let tree = KdTree::new(&pts).unwrap();
/// let opts = CloudNormalOptions::default()
///     .with_viewpoint(Some(Point3::new(3.0, 4.0, 10.0)))
///     .unwrap();
/// let c = estimate_normals(&tree, &opts).unwrap();
/// assert_eq!((c.report.degenerate, c.report.components), (0, 1));
/// assert!(c.normals.iter().all(|n| (n.z - 1.0).abs() < 1e-12));
/// assert_eq!(c.knn.k(), 12);
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] if `options.k < 3` or `options.k > #P` (the tree's size).
pub fn estimate_normals(tree: &KdTree, options: &CloudNormalOptions) -> Result<ComputedNormals> {
    check_k(options.k)?;
    let points: Vec<Point3> = (0..tree.len()).map(|i| tree.point(i)).collect();
    estimate_normals_of(&points, tree, options)
}

/// [`estimate_normals`] on `points`, the points `tree` was built from (same order), so that
/// a caller holding them needs no copy.
fn estimate_normals_of(
    points: &[Point3],
    tree: &KdTree,
    options: &CloudNormalOptions,
) -> Result<ComputedNormals> {
    check_k(options.k)?;
    let (mut normals, degenerate, outliers, knn) = match options.method {
        NormalMethod::Pca => {
            // One table serves the PCA and the orientation (both take the `k` nearest).
            let knn = tree.all_k_nearest(options.k)?;
            let (normals, degenerate) = pca_normals(points, &knn)?;
            (normals, degenerate, Vec::new(), knn)
        }
        NormalMethod::Jet => {
            let jets = jet_normals(points, tree, &options.jet)?;
            let degenerate = jets
                .iter()
                .filter(|j| !j.outlier && j.normal == Vec3::zeros())
                .count();
            let (normals, outliers): (Vec<Vec3>, Vec<bool>) =
                jets.into_iter().map(|j| (j.normal, j.outlier)).unzip();
            // The jets are gone before the table of the orientation is made.
            let knn = tree.all_k_nearest(options.k)?;
            (normals, degenerate, outliers, knn)
        }
    };
    let (components, flipped_components) =
        orient_normals(points, &knn, &mut normals, options.viewpoint)?;
    let report = NormalReport {
        source: NormalSource::Computed,
        method: Some(options.method),
        degenerate,
        outliers: outliers.iter().filter(|&&o| o).count(),
        components,
        flipped_components,
    };
    Ok(ComputedNormals {
        normals,
        knn,
        outliers,
        report,
    })
}

/// What [`estimate_normals`] computes.
#[derive(Debug)]
pub struct ComputedNormals {
    /// Unit normals, oriented; zero where none could be had and for outliers.
    pub normals: Vec<Vec3>,
    /// The k-nearest table of the orientation graph (`options.k` per row).
    pub knn: KnnTable,
    /// Per point, whether the jet flagged it as an outlier (empty for PCA).
    pub outliers: Vec<bool>,
    /// What was done.
    pub report: NormalReport,
}

/// A cloud ready for the estimators: its [`CloudGeometry`] (the cloud and unit normals), the
/// kd-tree over its points, the k-nearest table when normals were computed, and the report.
#[derive(Debug)]
pub struct PreparedCloud<'a> {
    /// The cloud and its normals.
    pub geometry: CloudGeometry<'a>,
    /// The spatial index over the cloud's positions (item `i` is point `i`).
    pub tree: KdTree,
    /// The k-nearest table (row `i`: point `i`, then its `k - 1` nearest), when normals were
    /// computed.
    pub knn: Option<KnnTable>,
    /// Per point, whether it is an outlier (the jet normals flag points far off their fitted
    /// surface; they have a zero normal); empty when no point was tested.
    pub outliers: Vec<bool>,
    /// What was done.
    pub report: NormalReport,
}

/// Builds the kd-tree of `cloud` and gives it unit normals: the cloud's own normals when it
/// has some and `options.recompute` is false (normalised; zero or non-finite ones become zero
/// and are counted as degenerate), otherwise [`estimate_normals`].
///
/// ```
/// use curvest::cloud::{prepare_cloud, CloudNormalOptions};
/// use curvest::geometry::{Point3, PointCloud};
///
/// // 200 points on the unit sphere (a Fibonacci spiral).
/// let n = 200;
/// let positions = (0..n)
///     .map(|i| {
///         let z = 1.0 - (2 * i + 1) as f64 / n as f64;
///         let t = i as f64 * 2.399963229728653;
///         let r = (1.0 - z * z).sqrt();
///         Point3::new(r * t.cos(), r * t.sin(), z)
///     })
///     .collect();
/// let cloud = PointCloud::new(positions, None).unwrap();
/// let prepared = prepare_cloud(&cloud, &CloudNormalOptions::default()).unwrap();
/// // Outward: the normal at p is close to p itself.
/// for (p, n) in cloud.positions.iter().zip(&prepared.geometry.normals) {
///     assert!(n.dot(&p.coords) > 0.95);
/// }
/// ```
///
/// # Errors
/// [`Error::InvalidMesh`] for an empty cloud or a non-finite or huge coordinate;
/// [`Error::InvalidParameter`] if normals are computed and `options.k` is below 3 or above the
/// number of points.
pub fn prepare_cloud<'a>(
    cloud: &'a PointCloud,
    options: &CloudNormalOptions,
) -> Result<PreparedCloud<'a>> {
    let tree = KdTree::new(&cloud.positions)?;
    match (&cloud.normals, options.recompute) {
        (Some(given), false) => {
            if given.len() != cloud.len() {
                return Err(Error::InvalidMesh(format!(
                    "{} normals given for {} points",
                    given.len(),
                    cloud.len()
                )));
            }
            let normals: Vec<Vec3> = given
                .iter()
                .map(|n| {
                    let len = n.norm();
                    if len > 0.0 && len.is_finite() {
                        n / len
                    } else {
                        Vec3::zeros()
                    }
                })
                .collect();
            let degenerate = normals.iter().filter(|n| **n == Vec3::zeros()).count();
            Ok(PreparedCloud {
                geometry: CloudGeometry { cloud, normals },
                tree,
                knn: None,
                outliers: Vec::new(),
                report: NormalReport {
                    source: NormalSource::Given,
                    method: None,
                    degenerate,
                    outliers: 0,
                    components: 0,
                    flipped_components: 0,
                },
            })
        }
        _ => {
            let c = estimate_normals_of(&cloud.positions, &tree, options)?;
            Ok(PreparedCloud {
                geometry: CloudGeometry {
                    cloud,
                    normals: c.normals,
                },
                tree,
                knn: Some(c.knn),
                outliers: c.outliers,
                report: c.report,
            })
        }
    }
}
