//! `curvest._curvest`: the compiled half of the Python package `curvest`.
//!
//! The functions here take numpy arrays already converted to `float64` / `int64` by the
//! package's Python half (`pysrc/curvest/__init__.py`), check their shapes and values, run the
//! crate with the GIL released, in a rayon pool of the requested size, and return plain dicts
//! of numpy arrays that the Python half wraps in a `Curvature` object.
//!
//! What `estimate` does is what `curvest estimate` does (src/main.rs): the options go through
//! the library's parsers (`LossKind::from_name`, `SupportKind::from_name`, ...) into the
//! registry's [`registry::MethodOptions`] and [`registry::create`]; a mesh then takes the library's
//! [`MeshPipeline`] (coherent orientation, vertex normals, estimate, statuses, derivatives)
//! and a cloud its [`CloudPipeline`] (normals, estimate, outliers, `nx, ny, nz` columns),
//! the same calls the command line makes. So the numbers are the CLI's, bit for bit.
//!
//! `normals` and `smooth` (module `denoise`) are `curvest normals` and `curvest smooth`.

mod convert;
mod denoise;
mod options;

use convert::{faces_from, field_to_dict, points_from};
use curvest::curvature::registry;
use curvest::curvature::{CurvatureEstimator, SurfaceStats};
use curvest::field::CurvatureField;
use curvest::geometry::{MeshGeometry, PointCloud, TriMesh, Vec3};
use curvest::io::{self, LoadOptions, Shape};
use curvest::pipeline::{CloudPipeline, MeshPipeline};
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use options::{EstimateOptions, Run};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A crate error as a Python exception carrying the crate's message: `ValueError` for bad
/// input and bad parameters, `OSError` for a file that cannot be opened, `RuntimeError`
/// otherwise.
pub(crate) fn to_py(e: curvest::Error) -> PyErr {
    match e {
        curvest::Error::InvalidMesh(_)
        | curvest::Error::InvalidParameter { .. }
        | curvest::Error::Unsupported(_) => PyValueError::new_err(e.to_string()),
        curvest::Error::Read(r) => read_error(*r),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

fn read_error(e: io::ReadError) -> PyErr {
    if matches!(e.kind, io::ReadErrorKind::Io(_)) {
        PyOSError::new_err(e.to_string())
    } else {
        PyValueError::new_err(e.to_string())
    }
}

/// The surface one call runs on, built from the arrays.
pub(crate) enum Input {
    /// Positions and triangles, with optional given vertex normals.
    Mesh(TriMesh, Option<Vec<Vec3>>),
    /// Points with optional given normals.
    Cloud(PointCloud),
}

/// Builds the input from the arrays: a mesh when `faces` is given (unless `as_cloud`), a
/// cloud otherwise.
pub(crate) fn input_from(
    vertices: &PyReadonlyArray2<'_, f64>,
    faces: Option<&PyReadonlyArray2<'_, i64>>,
    normals: Option<&PyReadonlyArray2<'_, f64>>,
    as_cloud: bool,
) -> PyResult<Input> {
    let positions = points_from("vertices", vertices)?;
    let given = match normals {
        Some(n) => {
            let n = convert::vectors_from("normals", n)?;
            if n.len() != positions.len() {
                return Err(PyValueError::new_err(format!(
                    "normals: {} rows for {} vertices",
                    n.len(),
                    positions.len()
                )));
            }
            Some(n)
        }
        None => None,
    };
    match faces {
        Some(f) if !as_cloud => {
            let triangles = faces_from(f, positions.len())?;
            let mesh = TriMesh::new(positions, triangles).map_err(to_py)?;
            // unit length, zero stays zero (MeshGeometry::with_normals takes unit normals; the
            // cloud path's prepare_cloud normalises given normals the same way)
            let given = given.map(|n| {
                n.into_iter()
                    .map(|v| {
                        let l = v.norm();
                        if l > 0.0 && l.is_finite() {
                            v / l
                        } else {
                            Vec3::zeros()
                        }
                    })
                    .collect()
            });
            Ok(Input::Mesh(mesh, given))
        }
        _ => Ok(Input::Cloud(
            PointCloud::new(positions, given).map_err(to_py)?,
        )),
    }
}

/// Runs `estimator` on `input` as `curvest estimate` does; returns the field and, on the cloud
/// path, the unit normals it refers to. Runs in the calling thread's rayon context (the
/// caller installs the pool).
pub(crate) fn run_field(
    input: &Input,
    estimator: &dyn CurvatureEstimator,
    run: &Run,
) -> curvest::Result<(CurvatureField, Option<Vec<Vec3>>)> {
    match input {
        Input::Mesh(mesh, given) => {
            if !run.cloud_only.is_empty() {
                return Err(curvest::Error::InvalidParameter {
                    name: "options",
                    reason: format!(
                        "{} appl{} to point clouds, and the input is a mesh (pass \
                         as_cloud=True to ignore its faces)",
                        run.cloud_only.join(", "),
                        if run.cloud_only.len() == 1 {
                            "ies"
                        } else {
                            "y"
                        }
                    ),
                });
            }
            let pipeline = MeshPipeline::default()
                .with_weighting(run.weighting)
                .with_keep_orientation(run.keep_orientation)
                .with_derivatives(run.derivatives);
            let out = pipeline.run(estimator, mesh, given.clone())?;
            Ok((out.field, None))
        }
        Input::Cloud(cloud) => {
            let out = CloudPipeline::new(run.cloud_normals.clone()).run(estimator, cloud)?;
            Ok((out.field, Some(out.normals)))
        }
    }
}

/// A rayon pool of `threads` workers (all cores when `None`).
pub(crate) fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    b.build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start the worker threads: {e}")))
}

/// Curvature at every vertex or point (see `curvest.estimate` for the documentation).
#[pyfunction]
#[pyo3(signature = (vertices, faces, method, normals, options))]
fn estimate<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: Option<PyReadonlyArray2<'py, i64>>,
    method: &str,
    normals: Option<PyReadonlyArray2<'py, f64>>,
    options: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = EstimateOptions::from_dict(options)?;
    let (method_options, run) = opts.build()?;
    let estimator = registry::create(method, &method_options).map_err(to_py)?;
    let input = input_from(&vertices, faces.as_ref(), normals.as_ref(), run.as_cloud)?;
    let pool = pool(run.threads)?;
    let (field, _) = py
        .detach(|| pool.install(|| run_field(&input, estimator.as_ref(), &run)))
        .map_err(to_py)?;
    field_to_dict(py, &field, None)
}

/// Reads a mesh or point cloud file (see `curvest.read`).
#[pyfunction]
#[pyo3(signature = (path, drop_non_finite=false))]
fn read<'py>(py: Python<'py>, path: &str, drop_non_finite: bool) -> PyResult<Bound<'py, PyDict>> {
    let opts = LoadOptions::default().with_drop_non_finite(drop_non_finite);
    let loaded = py
        .detach(|| io::load(path, &opts).map_err(Box::new))
        .map_err(|e| read_error(*e))?;
    let out = PyDict::new(py);
    match &loaded.shape {
        Shape::Mesh(m) => {
            out.set_item("kind", "mesh")?;
            out.set_item("vertices", convert::points_to_array(py, &m.positions))?;
            out.set_item("faces", convert::faces_to_array(py, &m.triangles))?;
            out.set_item(
                "normals",
                loaded
                    .mesh_normals
                    .as_ref()
                    .map(|n| convert::vectors_to_array(py, n)),
            )?;
        }
        Shape::Cloud(c) => {
            out.set_item("kind", "cloud")?;
            out.set_item("vertices", convert::points_to_array(py, &c.positions))?;
            out.set_item("faces", py.None())?;
            out.set_item(
                "normals",
                c.normals.as_ref().map(|n| convert::vectors_to_array(py, n)),
            )?;
        }
    }
    out.set_item("format", loaded.format.name())?;
    out.set_item("notes", loaded.notes.to_string())?;
    out.set_item(
        "kept_vertices",
        loaded
            .notes
            .kept_vertices
            .as_ref()
            .map(|k| numpy::PyArray1::from_iter(py, k.iter().map(|&i| i as i64))),
    )?;
    Ok(out)
}

/// The methods by name, with their one-line descriptions.
#[pyfunction]
fn methods(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    PyList::new(
        py,
        registry::METHODS
            .iter()
            .map(|m| (m.name, m.description))
            .collect::<Vec<_>>(),
    )
}

/// Curvature at the core vertices of a tile (see `curvest.estimate_tile`).
#[pyfunction]
#[pyo3(signature = (vertices, faces, core, method, normals, halo, complete, stats, options))]
#[allow(clippy::too_many_arguments)]
fn estimate_tile<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: Option<PyReadonlyArray2<'py, i64>>,
    core: PyReadonlyArray1<'py, i64>,
    method: &str,
    normals: Option<PyReadonlyArray2<'py, f64>>,
    halo: Option<f64>,
    complete: Option<PyReadonlyArray1<'py, bool>>,
    stats: Option<(Option<f64>, f64)>,
    options: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    use curvest::tile::{estimate_cloud_tile, estimate_mesh_tile, TileSupport};
    let opts = EstimateOptions::from_dict(options)?;
    let (mut method_options, run) = opts.build()?;
    method_options.surface_stats = stats.map(stats_from_pair);
    let support = TileSupport::for_method(method, &method_options).map_err(to_py)?;
    let estimator = registry::create(method, &method_options).map_err(to_py)?;
    let n = vertices.as_array().nrows();
    let core = convert::indices_from("core", &core, n)?;
    let input = input_from(&vertices, faces.as_ref(), normals.as_ref(), false)?;
    let pool = pool(run.threads)?;
    let result = match input {
        Input::Mesh(mesh, given) => {
            let complete = complete
                .ok_or_else(|| {
                    PyValueError::new_err(
                        "a mesh tile needs `complete`: per vertex, whether all its faces in \
                         the whole mesh are in the tile",
                    )
                })?
                .as_slice()
                .map_err(|e| PyValueError::new_err(format!("complete: {e}")))?
                .to_vec();
            py.detach(|| {
                pool.install(|| {
                    let g = match given {
                        Some(n) => MeshGeometry::with_normals(&mesh, n)?,
                        None => MeshGeometry::new(&mesh, run.weighting),
                    };
                    estimate_mesh_tile(estimator.as_ref(), &support, &g, &core, &complete)
                })
            })
        }
        Input::Cloud(cloud) => {
            let halo = halo.ok_or_else(|| {
                PyValueError::new_err(
                    "a cloud tile needs `halo`: the distance around the core within which \
                     every point of the whole cloud is in the tile",
                )
            })?;
            py.detach(|| {
                pool.install(|| {
                    estimate_cloud_tile(estimator.as_ref(), &support, &cloud, &core, halo)
                })
            })
        }
    }
    .map_err(to_py)?;
    let out = field_to_dict(py, &result.field, None)?;
    out.set_item("needed_halo", result.needed_halo)?;
    Ok(out)
}

/// The statistics from the pair `(median_spacing, mesh_noise)` the Python half passes.
fn stats_from_pair((median_spacing, mesh_noise): (Option<f64>, f64)) -> SurfaceStats {
    SurfaceStats {
        median_spacing,
        mesh_noise,
    }
}

/// The statistics as a dict `{"median_spacing", "mesh_noise"}`.
fn stats_to_dict<'py>(py: Python<'py>, s: &SurfaceStats) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("median_spacing", s.median_spacing)?;
    out.set_item("mesh_noise", s.mesh_noise)?;
    Ok(out)
}

/// The whole surface's statistics of the adaptive support (see `curvest.surface_stats`): a
/// mesh goes through the orientation and normal stages of `estimate` first.
#[pyfunction]
#[pyo3(signature = (vertices, faces, normals, options))]
fn surface_stats<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: Option<PyReadonlyArray2<'py, i64>>,
    normals: Option<PyReadonlyArray2<'py, f64>>,
    options: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = EstimateOptions::from_dict(options)?;
    let (method_options, run) = opts.build()?;
    let fit = registry::robust_fit(&method_options).map_err(to_py)?;
    let input = input_from(&vertices, faces.as_ref(), normals.as_ref(), run.as_cloud)?;
    let pool = pool(run.threads)?;
    let stats = py
        .detach(|| {
            pool.install(|| match &input {
                Input::Mesh(mesh, given) => {
                    let pipeline = MeshPipeline::default()
                        .with_weighting(run.weighting)
                        .with_keep_orientation(run.keep_orientation);
                    let (oriented, topology) = pipeline.orient(mesh);
                    let m = oriented.as_ref().map_or(mesh, |o| &*o.mesh);
                    let g =
                        pipeline.geometry(m, oriented.as_ref(), None, topology, given.clone())?;
                    fit.surface_stats_mesh(&g)
                }
                Input::Cloud(cloud) => {
                    if cloud.is_empty() {
                        return Ok(SurfaceStats::default());
                    }
                    let tree = curvest::cloud::KdTree::new(&cloud.positions)?;
                    fit.surface_stats_cloud(&cloud.positions, &tree)
                }
            })
        })
        .map_err(to_py)?;
    stats_to_dict(py, &stats)
}

/// A cloud tile's part of the median spacing (see `curvest.tile_spacings`).
#[pyfunction]
#[pyo3(signature = (vertices, core, halo, options))]
fn tile_spacings<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    core: PyReadonlyArray1<'py, i64>,
    halo: f64,
    options: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    let opts = EstimateOptions::from_dict(options)?;
    let (method_options, run) = opts.build()?;
    let positions = points_from("vertices", &vertices)?;
    let core = convert::indices_from("core", &core, positions.len())?;
    let pool = pool(run.threads)?;
    let h = py
        .detach(|| {
            pool.install(|| {
                curvest::tile::cloud_tile_spacings(&method_options, &positions, &core, halo)
            })
        })
        .map_err(to_py)?;
    Ok(numpy::PyArray1::from_vec(py, h))
}

/// The statistics from every vertex's spacing (see `curvest.stats_from_spacings`).
#[pyfunction]
fn stats_from_spacings<'py>(
    py: Python<'py>,
    spacings: PyReadonlyArray1<'py, f64>,
    mesh_noise: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let mut h = spacings.as_array().to_vec();
    if let Some(i) = h.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(PyValueError::new_err(format!(
            "spacings[{i}] = {} is not a finite spacing >= 0",
            h[i]
        )));
    }
    if !(mesh_noise.is_finite() && mesh_noise >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "mesh_noise = {mesh_noise} is not a finite noise >= 0"
        )));
    }
    stats_to_dict(py, &SurfaceStats::from_spacings(&mut h, mesh_noise))
}

/// Cuts a mesh tile with a ring halo (see `curvest.mesh_tile`).
#[pyfunction]
fn mesh_tile<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, i64>,
    core: PyReadonlyArray1<'py, i64>,
    rings: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let Input::Mesh(mesh, _) = input_from(&vertices, Some(&faces), None, false)? else {
        unreachable!("faces were given")
    };
    let core = convert::indices_from("core", &core, mesh.vertex_count())?;
    let tile = py
        .detach(|| {
            let topology = curvest::geometry::Topology::new(&mesh);
            curvest::tile::cut_mesh_tile(&mesh, &topology, &core, rings)
        })
        .map_err(to_py)?;
    let out = PyDict::new(py);
    out.set_item(
        "vertices",
        convert::points_to_array(py, &tile.mesh.positions),
    )?;
    out.set_item("faces", convert::faces_to_array(py, &tile.mesh.triangles))?;
    out.set_item(
        "global",
        numpy::PyArray1::from_iter(py, tile.global.iter().map(|&i| i as i64)),
    )?;
    out.set_item(
        "core",
        numpy::PyArray1::from_iter(py, tile.core.iter().map(|&i| i as i64)),
    )?;
    out.set_item("complete", numpy::PyArray1::from_slice(py, &tile.complete))?;
    Ok(out)
}

/// The module.
#[pymodule]
fn _curvest(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(estimate, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(methods, m)?)?;
    m.add_function(wrap_pyfunction!(estimate_tile, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_tile, m)?)?;
    m.add_function(wrap_pyfunction!(surface_stats, m)?)?;
    m.add_function(wrap_pyfunction!(tile_spacings, m)?)?;
    m.add_function(wrap_pyfunction!(stats_from_spacings, m)?)?;
    m.add_function(wrap_pyfunction!(denoise::normals, m)?)?;
    m.add_function(wrap_pyfunction!(denoise::smooth, m)?)?;
    m.add_function(wrap_pyfunction!(denoise::orient, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
