//! The estimate of a whole surface as `curvest estimate` runs it, in one place for the command
//! line and the Python bindings, so that both give the same numbers bit for bit.
//!
//! **A mesh** ([`MeshPipeline`]) goes through five stages:
//! 1. [`MeshPipeline::orient`]: every connected component's faces are made coherent
//!    ([`orient`]: closed components outward, open ones by the majority of the input's
//!    winding), unless the pipeline keeps the input's winding;
//! 2. [`MeshPipeline::fans`]: a vertex whose faces form several fans (sheets meeting at a
//!    vertex, or on an edge of more than two faces) is split into one vertex per fan
//!    ([`split_fans`]), so that each sheet is estimated as a surface of its own;
//! 3. [`MeshPipeline::geometry`]: vertex normals by the chosen [`NormalWeighting`] (or the
//!    given ones), with the vertices of a non-orientable component's seam taking their own
//!    fan's normal ([`local_fan_normal`]);
//! 4. the estimator on [`Surface::Mesh`];
//! 5. [`MeshPipeline::finish`]: the derivatives by [`derivative::fit_derivatives_from_field`]
//!    when asked for and the method gives none; the split vertices' rows taken out (the
//!    input vertex's row is its largest fan's, [`MeshRun::fans`] holds the others); and the
//!    statuses `non-orientable` (vertices of a non-orientable component, whose sign follows a
//!    local orientation) and `non-manifold` (several fans, or an edge of more than two faces:
//!    the row is the estimate of its largest fan's sheet where the fans were split, and mixes
//!    the sheets where they could not be).
//!
//! [`MeshPipeline::run`] does the five in a row; the command line calls them one by one to
//! time each.
//!
//! **A point cloud** ([`CloudPipeline`]): unit normals by [`prepare_cloud`] (the given ones
//! unless recomputed), the estimator on the cloud with the kd-tree the normals were computed
//! with, the status `outlier` where the jet normals found a point far off its fitted surface,
//! and the normals the curvature refers to as the diagnostic columns `nx, ny, nz` (empty where
//! a point has none).

use crate::cloud::{prepare_cloud, CloudNormalOptions, NormalReport, PreparedCloud};
use crate::curvature::{derivative, CurvatureEstimator, Surface};
use crate::field::{Column, CurvatureField, Status};
use crate::geometry::fans::{non_manifold_vertices, split_fans, FanSplit};
use crate::geometry::orient::{local_fan_normal, orient, Oriented};
use crate::geometry::scale::{self, unit_scale};
use crate::geometry::{MeshGeometry, NormalWeighting, PointCloud, Topology, TriMesh, Vec3};
use crate::{Error, Result};
use std::borrow::Cow;

/// The mesh path's options: `curvest estimate`'s `--normals`, `--keep-orientation` and
/// `--derivatives`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshPipeline {
    /// Vertex normals when none are given.
    pub weighting: NormalWeighting,
    /// Keep the input's winding (no [`orient`] stage).
    pub keep_orientation: bool,
    /// Fit the curvature derivatives where the method gives none.
    pub derivatives: bool,
}

impl Default for MeshPipeline {
    /// The command line's defaults: [`NormalWeighting::default`], coherent orientation, no
    /// derivatives.
    fn default() -> Self {
        Self {
            weighting: NormalWeighting::default(),
            keep_orientation: false,
            derivatives: false,
        }
    }
}

/// What [`MeshPipeline::run`] gives.
#[derive(Clone, Debug)]
pub struct MeshRun<'m> {
    /// The curvature, in the input's vertex order.
    pub field: CurvatureField,
    /// The orientation stage's result (None when the input's winding is kept).
    pub oriented: Option<Oriented<'m>>,
    /// The estimated vertices flagged `non-manifold`.
    pub non_manifold: usize,
    /// The fans that did not keep their vertex's row, where vertices were split
    /// ([`MeshPipeline::fans`]).
    pub fans: Option<FanEstimates>,
}

/// The estimates of the split vertices' further fans ([`split_fans`]): the fans that did not
/// keep their input vertex's index, each estimated on its own sheet.
#[derive(Clone, Debug)]
pub struct FanEstimates {
    /// The split: the split mesh and each of its vertices' input vertex.
    pub split: FanSplit,
    /// Row `i` is the estimate at the split mesh's vertex `split.input_vertices() + i`, a fan
    /// of the input vertex `split.origin[split.input_vertices() + i]`.
    pub field: CurvatureField,
}

impl MeshPipeline {
    /// Sets the normal weighting.
    pub fn with_weighting(mut self, weighting: NormalWeighting) -> Self {
        self.weighting = weighting;
        self
    }

    /// Keeps (true) or orients (false, the default) the input's winding.
    pub fn with_keep_orientation(mut self, keep: bool) -> Self {
        self.keep_orientation = keep;
        self
    }

    /// Asks for the curvature derivatives.
    pub fn with_derivatives(mut self, on: bool) -> Self {
        self.derivatives = on;
        self
    }

    /// Stage 1: the coherently oriented mesh (None when the input's winding is kept) and, when
    /// no face had to be reversed, the input's topology, which stage 2 then reuses.
    pub fn orient<'m>(&self, mesh: &'m TriMesh) -> (Option<Oriented<'m>>, Option<Topology>) {
        if self.keep_orientation {
            return (None, None);
        }
        let topology = Topology::new(mesh);
        let oriented = orient(mesh, &topology);
        let unchanged = oriented.report.faces_flipped == 0;
        (Some(oriented), unchanged.then_some(topology))
    }

    /// Stage 2: the split of the vertices of several fans of `mesh` (the oriented mesh when
    /// stage 1 ran), `None` when it has none ([`split_fans`]). `topology` is `mesh`'s when
    /// given and is computed otherwise; it is left for stage 3 when nothing is split and
    /// emptied when the split mesh replaces `mesh`.
    pub fn fans(&self, mesh: &TriMesh, topology: &mut Option<Topology>) -> Option<FanSplit> {
        let split = split_fans(mesh, topology.get_or_insert_with(|| Topology::new(mesh)));
        if split.is_some() {
            *topology = None;
        }
        split
    }

    /// Stage 3: the geometry of `mesh` (the split mesh when stage 2 split vertices, else the
    /// oriented mesh when stage 1 ran; `topology` its topology when an earlier stage gave
    /// one): the given unit normals (one per input vertex, copied to its fans), else normals
    /// by the weighting; seam vertices of a non-orientable component take their own fan's
    /// normal, with the sign of the one they had.
    pub fn geometry<'m>(
        &self,
        mesh: &'m TriMesh,
        oriented: Option<&Oriented<'_>>,
        split: Option<&FanSplit>,
        topology: Option<Topology>,
        given: Option<Vec<Vec3>>,
    ) -> Result<MeshGeometry<'m>> {
        let topology = topology.unwrap_or_else(|| Topology::new(mesh));
        let input = |v: usize| split.map_or(v, |s| s.origin[v] as usize);
        // Given normals are the input's: a split mesh's copies take their vertex's.
        let given = match (given, split) {
            (Some(n), Some(s)) => {
                if n.len() != s.input_vertices() {
                    return Err(Error::InvalidMesh(format!(
                        "{} normals given for {} vertices",
                        n.len(),
                        s.input_vertices()
                    )));
                }
                Some(s.origin.iter().map(|&o| n[o as usize]).collect())
            }
            (given, _) => given,
        };
        let mut g = match given {
            Some(n) => MeshGeometry::with_topology_and_normals(mesh, topology, n)?,
            None => MeshGeometry::with_topology(mesh, topology, self.weighting),
        };
        if let Some(o) = oriented {
            for v in (0..mesh.vertex_count()).filter(|&v| o.seam_vertex[input(v)]) {
                let n = local_fan_normal(g.mesh, &g.topology, v);
                let old = g.vertex_normals[v];
                g.vertex_normals[v] = if n.dot(&old) < 0.0 { -n } else { n };
            }
        }
        Ok(g)
    }

    /// Stage 5: the derivatives when asked for; the rows of the split vertices' further fans
    /// taken out of `field` (which then has one row per input vertex); the statuses of the
    /// orientation and of non-manifold vertices (the further fans' rows are all
    /// `non-manifold` where estimated). Returns the number of estimated input vertices flagged
    /// `non-manifold`, and the further fans' rows ([`FanEstimates::field`]).
    pub fn finish(
        &self,
        field: &mut CurvatureField,
        g: &MeshGeometry<'_>,
        oriented: Option<&Oriented<'_>>,
        split: Option<&FanSplit>,
    ) -> (usize, Option<CurvatureField>) {
        if self.derivatives && field.derivatives.is_none() {
            field.derivatives = Some(derivative::fit_derivatives_from_field(g, field));
        }
        let (non_manifold, rest) = match split {
            Some(split) => {
                let mut rest = field.split_off(split.input_vertices());
                rest.flag(&vec![true; rest.len()], Status::NonManifold);
                (split.non_manifold.clone(), Some(rest))
            }
            // Without a split, a vertex is non-manifold only on an edge of more than two faces.
            None if g.topology.edges.iter().any(|e| e.face_count > 2) => {
                (non_manifold_vertices(g.mesh, &g.topology), None)
            }
            None => (Vec::new(), None),
        };
        if let Some(o) = oriented {
            field.flag(&o.non_orientable_vertex, Status::NonOrientable);
        }
        field.flag(&non_manifold, Status::NonManifold);
        let count = field
            .status
            .iter()
            .filter(|&&s| s == Status::NonManifold)
            .count();
        (count, rest)
    }

    /// The five stages in a row, in the caller's rayon context. `given` are unit vertex
    /// normals that replace the weighting's (a zero vector: no normal).
    ///
    /// A mesh whose extent is near the ends of the double range is estimated in a unit of a
    /// power of two and its curvature scaled back ([`crate::geometry::scale`]); the returned
    /// meshes have the input's positions.
    pub fn run<'m>(
        &self,
        estimator: &dyn CurvatureEstimator,
        mesh: &'m TriMesh,
        given: Option<Vec<Vec3>>,
    ) -> Result<MeshRun<'m>> {
        let Some(s) = unit_scale(&mesh.positions) else {
            return self.run_in_units(estimator, mesh, given);
        };
        let scaled = TriMesh {
            positions: scale::scaled(&mesh.positions, s),
            triangles: mesh.triangles.clone(),
        };
        let run = self.run_in_units(estimator, &scaled, given)?;
        let mut field = run.field;
        field.scale_lengths(1.0 / s);
        let oriented = run.oriented.map(|o| Oriented {
            mesh: match o.mesh {
                Cow::Borrowed(_) => Cow::Borrowed(mesh),
                Cow::Owned(m) => Cow::Owned(TriMesh {
                    positions: mesh.positions.clone(),
                    triangles: m.triangles,
                }),
            },
            report: o.report,
            non_orientable_vertex: o.non_orientable_vertex,
            seam_vertex: o.seam_vertex,
        });
        let fans = run.fans.map(|mut f| {
            f.field.scale_lengths(1.0 / s);
            for (p, &o) in f.split.mesh.positions.iter_mut().zip(&f.split.origin) {
                *p = mesh.positions[o as usize];
            }
            f
        });
        Ok(MeshRun {
            field,
            oriented,
            non_manifold: run.non_manifold,
            fans,
        })
    }

    /// [`MeshPipeline::run`] in the mesh's own units.
    fn run_in_units<'m>(
        &self,
        estimator: &dyn CurvatureEstimator,
        mesh: &'m TriMesh,
        given: Option<Vec<Vec3>>,
    ) -> Result<MeshRun<'m>> {
        let (oriented, mut topology) = self.orient(mesh);
        let m = oriented.as_ref().map_or(mesh, |o| &*o.mesh);
        let split = self.fans(m, &mut topology);
        let m = split.as_ref().map_or(m, |s| &s.mesh);
        let g = self.geometry(m, oriented.as_ref(), split.as_ref(), topology, given)?;
        let mut field = estimator.estimate(Surface::Mesh(&g))?;
        let (non_manifold, rest) = self.finish(&mut field, &g, oriented.as_ref(), split.as_ref());
        drop(g);
        let fans = split
            .zip(rest)
            .map(|(split, field)| FanEstimates { split, field });
        Ok(MeshRun {
            field,
            oriented,
            non_manifold,
            fans,
        })
    }
}

/// The cloud path's options: how normals are computed when the cloud has none (or they are
/// recomputed).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CloudPipeline {
    /// The normal options.
    pub normals: CloudNormalOptions,
}

/// What [`CloudPipeline::run`] gives.
#[derive(Clone, Debug)]
pub struct CloudRun {
    /// The curvature, with the diagnostic columns `nx, ny, nz` last.
    pub field: CurvatureField,
    /// The unit normals the curvature refers to (zero where a point has none).
    pub normals: Vec<Vec3>,
    /// What the normal stage did.
    pub report: NormalReport,
}

impl CloudPipeline {
    /// The pipeline with these normal options.
    pub fn new(normals: CloudNormalOptions) -> Self {
        Self { normals }
    }

    /// Stage 1: the kd-tree and the unit normals. A cloud with fewer points than computed
    /// normals need is an [`Error::InvalidParameter`] on `normal_k`; a method that runs on
    /// meshes only is [`Error::Unsupported`].
    pub fn prepare<'c>(
        &self,
        estimator: &dyn CurvatureEstimator,
        cloud: &'c PointCloud,
    ) -> Result<PreparedCloud<'c>> {
        if !estimator.supports_clouds() {
            return Err(Error::Unsupported(format!(
                "the input is a point cloud, and method `{}` runs on meshes only",
                estimator.name()
            )));
        }
        let options = &self.normals;
        if (cloud.normals.is_none() || options.recompute) && cloud.len() < options.needed_k() {
            return Err(Error::InvalidParameter {
                name: "normal_k",
                reason: format!(
                    "{} points, fewer than the {} nearest points that computed normals need",
                    cloud.len(),
                    options.needed_k()
                ),
            });
        }
        prepare_cloud(cloud, options)
    }

    /// Stage 2: the estimate, the status `outlier`, and the normal columns.
    pub fn estimate(
        &self,
        estimator: &dyn CurvatureEstimator,
        prepared: PreparedCloud<'_>,
    ) -> Result<CloudRun> {
        // The tree built for the normals serves the support regions too (built once per cloud);
        // the k-nearest table of the orientation is not used past it, and is dropped before
        // the fits (`12 x 12` bytes a point at the default `k`).
        let PreparedCloud {
            geometry,
            tree,
            knn,
            outliers,
            report,
        } = prepared;
        drop(knn);
        let mut field = estimator.estimate_cloud_with_tree(&geometry, &tree)?;
        drop(tree);
        field.mark(&outliers, Status::Outlier);
        drop(outliers);
        let normals = geometry.normals;
        for (axis, name) in ["nx", "ny", "nz"].iter().enumerate() {
            field.diagnostics.push(Column {
                name: (*name).into(),
                length_power: 0,
                values: normals
                    .iter()
                    .map(|v| (*v != Vec3::zeros()).then_some(v[axis]))
                    .collect(),
            });
        }
        Ok(CloudRun {
            field,
            normals,
            report,
        })
    }

    /// The two stages in a row, in the caller's rayon context.
    ///
    /// A cloud whose extent is near the ends of the double range is estimated in a unit of a
    /// power of two and its curvature scaled back ([`crate::geometry::scale`]).
    pub fn run(&self, estimator: &dyn CurvatureEstimator, cloud: &PointCloud) -> Result<CloudRun> {
        if let Some(s) = unit_scale(&cloud.positions) {
            let scaled =
                PointCloud::new(scale::scaled(&cloud.positions, s), cloud.normals.clone())?;
            let mut run = self.run_in_units(estimator, &scaled)?;
            run.field.scale_lengths(1.0 / s);
            return Ok(run);
        }
        self.run_in_units(estimator, cloud)
    }

    /// [`CloudPipeline::run`] in the cloud's own units.
    fn run_in_units(
        &self,
        estimator: &dyn CurvatureEstimator,
        cloud: &PointCloud,
    ) -> Result<CloudRun> {
        let prepared = self.prepare(estimator, cloud)?;
        self.estimate(estimator, prepared)
    }
}
