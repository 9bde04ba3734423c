//! Geometry core: meshes, point clouds, connectivity, normals, areas and frames (f64).
//!
//! Everything here is plain data and functions of it. [`MeshGeometry`] bundles the quantities
//! derived from a mesh that every estimator needs (topology, face and vertex normals, mixed
//! Voronoi corner areas); it borrows the mesh, so it cannot outlive an edit of the positions.

pub mod areas;
mod cloud;
mod csr;
pub mod fans;
mod frame;
mod mesh;
pub mod normals;
pub mod orient;
pub(crate) mod pca;
pub mod point_jet;
pub mod robust_normals;
pub mod scale;
mod topology;
pub mod validate;

pub use cloud::{CloudGeometry, PointCloud};
pub use csr::Csr;
pub use frame::Frame;
pub use mesh::TriMesh;
pub use normals::NormalWeighting;
pub use topology::{Edge, Topology};

/// A point in 3D, double precision.
pub type Point3 = nalgebra::Point3<f64>;
/// A vector in 3D, double precision.
pub type Vec3 = nalgebra::Vector3<f64>;

/// Derived per-mesh data shared by the estimators, computed once from a borrowed mesh.
#[derive(Clone, Debug)]
pub struct MeshGeometry<'a> {
    /// The mesh.
    pub mesh: &'a TriMesh,
    /// Its connectivity.
    pub topology: Topology,
    /// Unit face normals (zero for degenerate faces).
    pub face_normals: Vec<Vec3>,
    /// Face areas.
    pub face_areas: Vec<f64>,
    /// Mixed Voronoi area of each face corner (see [`areas::mixed_voronoi_areas`]).
    pub corner_areas: Vec<[f64; 3]>,
    /// Unit vertex normals (zero where a vertex has no usable face).
    pub vertex_normals: Vec<Vec3>,
    /// The weighting the vertex normals were computed with.
    pub normal_weighting: NormalWeighting,
}

impl<'a> MeshGeometry<'a> {
    /// Computes topology, normals (with `weighting`) and areas of `mesh`.
    pub fn new(mesh: &'a TriMesh, weighting: NormalWeighting) -> Self {
        Self::with_topology(mesh, Topology::new(mesh), weighting)
    }

    /// [`MeshGeometry::new`] with the topology already computed (`topology` must be
    /// `Topology::new(mesh)`; an orientation pass that reversed no face leaves it valid).
    pub fn with_topology(
        mesh: &'a TriMesh,
        topology: Topology,
        weighting: NormalWeighting,
    ) -> Self {
        let vertex_normals = normals::vertex_normals_with(mesh, &topology, weighting);
        Self::assemble(mesh, topology, vertex_normals, weighting)
    }

    /// The per-face data of `mesh` (face normals and areas, corner areas) with the given
    /// topology and vertex normals.
    fn assemble(
        mesh: &'a TriMesh,
        topology: Topology,
        vertex_normals: Vec<Vec3>,
        normal_weighting: NormalWeighting,
    ) -> Self {
        Self {
            mesh,
            topology,
            face_normals: normals::face_normals(mesh),
            face_areas: normals::face_areas(mesh),
            corner_areas: areas::mixed_voronoi_areas(mesh),
            vertex_normals,
            normal_weighting,
        }
    }

    /// Same as [`MeshGeometry::new`] but with caller-supplied vertex normals (for example the
    /// analytic normals of a synthetic surface, or normals read from a file). They must be unit
    /// length or zero; their count must match the vertex count.
    pub fn with_normals(mesh: &'a TriMesh, vertex_normals: Vec<Vec3>) -> crate::Result<Self> {
        Self::with_topology_and_normals(mesh, Topology::new(mesh), vertex_normals)
    }

    /// [`MeshGeometry::with_normals`] with the topology already computed (`topology` must be
    /// `Topology::new(mesh)`). [`MeshGeometry::normal_weighting`] is `Area`, the weighting the
    /// given normals stand in for.
    pub fn with_topology_and_normals(
        mesh: &'a TriMesh,
        topology: Topology,
        vertex_normals: Vec<Vec3>,
    ) -> crate::Result<Self> {
        if vertex_normals.len() != mesh.vertex_count() {
            return Err(crate::Error::InvalidMesh(format!(
                "{} normals given for {} vertices",
                vertex_normals.len(),
                mesh.vertex_count()
            )));
        }
        Ok(Self::assemble(
            mesh,
            topology,
            vertex_normals,
            NormalWeighting::Area,
        ))
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.mesh.vertex_count()
    }

    /// Whether face `f` is usable (distinct indices and positive finite area).
    #[inline]
    pub fn face_ok(&self, f: usize) -> bool {
        let t = self.mesh.triangles[f];
        t[0] != t[1] && t[1] != t[2] && t[0] != t[2] && self.face_areas[f] > 0.0
    }

    /// Number of degenerate (unusable) faces.
    pub fn degenerate_face_count(&self) -> usize {
        (0..self.mesh.face_count())
            .filter(|&f| !self.face_ok(f))
            .count()
    }

    /// The tangent frame at vertex `v`, or `None` if the vertex has no normal.
    #[inline]
    pub fn frame(&self, v: usize) -> Option<Frame> {
        let n = self.vertex_normals[v];
        if n == Vec3::zeros() {
            None
        } else {
            Some(Frame::from_normal(n))
        }
    }
}

/// Median of a slice, reordering it; `None` if empty. NaNs sort last (total order).
pub fn median_in_place(x: &mut [f64]) -> Option<f64> {
    median_in_place_mapped(x, |v| v)
}

/// The median of `f(x_i)` for a non-decreasing `f`, reordering `x`; `None` if empty. `f` is
/// applied to the one or two middle values only (the order of `x` is that of `f(x)`), so
/// `median_in_place_mapped(squares, f64::sqrt)` is the median of the roots with two roots.
pub fn median_in_place_mapped(x: &mut [f64], f: impl Fn(f64) -> f64) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let mid = x.len() / 2;
    let (_, m, _) = x.select_nth_unstable_by(mid, f64::total_cmp);
    let m = f(*m);
    if x.len() % 2 == 1 {
        Some(m)
    } else {
        let lower = x[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(0.5 * (f(lower) + m))
    }
}
