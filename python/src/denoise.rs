//! `normals` and `smooth`: robust vertex normals and feature-preserving smoothing of a mesh,
//! what `curvest normals` and `curvest smooth` do (src/denoise_cli.rs), on arrays; and
//! `orient`, the coherent orientation that `curvest estimate` applies first.
//!
//! Both build the library's configuration with the CLI's defaults
//! ([`curvest::geometry::robust_normals::DEFAULT_RINGS`], [`curvest::smoothing::defaults`])
//! and its parsers, run it with the GIL released in a pool of the requested size, and return
//! dicts of numpy arrays that the Python half wraps.

use crate::convert::{faces_from, faces_to_array, points_from, points_to_array, vectors_to_array};
use crate::{pool, to_py};
use curvest::geometry::robust_normals::{RobustNormals, DEFAULT_RINGS};
use curvest::geometry::{Topology, TriMesh};
use curvest::robust::LossKind;
use curvest::smoothing::{defaults, FeatureSmoothing};
use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The mesh of the arrays (the same checks as `estimate`'s mesh path).
fn mesh_from(
    vertices: &PyReadonlyArray2<'_, f64>,
    faces: &PyReadonlyArray2<'_, i64>,
) -> PyResult<TriMesh> {
    let positions = points_from("vertices", vertices)?;
    let triangles = faces_from(faces, positions.len())?;
    TriMesh::new(positions, triangles).map_err(to_py)
}

fn loss_from(name: &str, param: Option<f64>) -> PyResult<LossKind> {
    LossKind::from_name(name, param).map_err(to_py)
}

/// Robust vertex normals (see `curvest.normals` for the documentation).
#[pyfunction]
#[pyo3(signature = (vertices, faces, loss, loss_param, rings, threads))]
pub(crate) fn normals<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, i64>,
    loss: &str,
    loss_param: Option<f64>,
    rings: Option<usize>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let config = RobustNormals::default()
        .with_loss(loss_from(loss, loss_param)?)
        .with_rings(rings.unwrap_or(DEFAULT_RINGS))
        .map_err(to_py)?;
    let mesh = mesh_from(&vertices, &faces)?;
    let pool = pool(threads)?;
    let fits = py
        .detach(|| pool.install(|| config.compute(&mesh, &Topology::new(&mesh))))
        .map_err(to_py)?;
    // The CSV's fields: empty (NaN here) where the vertex has no usable face, and the counts 0.
    let nan = f64::NAN;
    let normals: Vec<_> = fits
        .iter()
        .map(|f| {
            if f.termination.is_some() {
                f.normal
            } else {
                curvest::geometry::Vec3::from_element(nan)
            }
        })
        .collect();
    let ok = |f: &curvest::geometry::robust_normals::RobustNormal, v: f64| {
        if f.termination.is_some() {
            v
        } else {
            nan
        }
    };
    let out = PyDict::new(py);
    out.set_item("normals", vectors_to_array(py, &normals))?;
    out.set_item(
        "sigma",
        PyArray1::from_iter(py, fits.iter().map(|f| ok(f, f.sigma))),
    )?;
    out.set_item(
        "inlier_share",
        PyArray1::from_iter(py, fits.iter().map(|f| ok(f, f.inlier_share))),
    )?;
    let count = |f: &curvest::geometry::robust_normals::RobustNormal, v: usize| {
        if f.termination.is_some() {
            v as i64
        } else {
            0
        }
    };
    out.set_item(
        "faces",
        PyArray1::from_iter(py, fits.iter().map(|f| count(f, f.faces))),
    )?;
    out.set_item(
        "iterations",
        PyArray1::from_iter(py, fits.iter().map(|f| count(f, f.iterations))),
    )?;
    out.set_item(
        "jet_k",
        PyArray1::from_iter(py, fits.iter().map(|f| count(f, f.jet_k))),
    )?;
    out.set_item(
        "ok",
        PyArray1::from_iter(py, fits.iter().map(|f| f.termination.is_some())),
    )?;
    Ok(out)
}

/// Feature-preserving smoothing (see `curvest.smooth` for the documentation).
#[pyfunction]
#[pyo3(signature = (vertices, faces, iterations, normal_iterations, vertex_iterations, loss,
    loss_param, range_factor, range_scale, free_boundary, threads))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn smooth<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, i64>,
    iterations: Option<usize>,
    normal_iterations: Option<usize>,
    vertex_iterations: Option<usize>,
    loss: &str,
    loss_param: Option<f64>,
    range_factor: Option<f64>,
    range_scale: Option<f64>,
    free_boundary: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let smoother = FeatureSmoothing::default()
        .with_loss(loss_from(loss, loss_param)?)
        .with_iterations(iterations.unwrap_or(defaults::ITERATIONS))
        .and_then(|s| {
            s.with_normal_iterations(normal_iterations.unwrap_or(defaults::NORMAL_ITERATIONS))
        })
        .and_then(|s| {
            s.with_vertex_iterations(vertex_iterations.unwrap_or(defaults::VERTEX_ITERATIONS))
        })
        .and_then(|s| s.with_range_factor(range_factor.unwrap_or(defaults::RANGE_FACTOR)))
        .and_then(|s| s.with_range_scale(range_scale))
        .map_err(to_py)?
        .with_fixed_boundary(!free_boundary);
    let mesh = mesh_from(&vertices, &faces)?;
    let pool = pool(threads)?;
    let out = py
        .detach(|| pool.install(|| smoother.smooth(&mesh)))
        .map_err(to_py)?;
    let r = &out.report;
    let report = PyDict::new(py);
    report.set_item("range_scale", r.range_scale)?;
    report.set_item("spatial_scale", r.spatial_scale)?;
    report.set_item("fits", r.fits)?;
    report.set_item("fits_at_cap", r.fits_at_cap)?;
    report.set_item("fixed_vertices", r.fixed_vertices)?;
    report.set_item("volume_before", r.volume_before)?;
    report.set_item("volume_after", r.volume_after)?;
    let d = PyDict::new(py);
    d.set_item("vertices", points_to_array(py, &out.mesh.positions))?;
    d.set_item("faces", faces_to_array(py, &out.mesh.triangles))?;
    d.set_item(
        "filtered_normals",
        vectors_to_array(py, &out.filtered_normals),
    )?;
    d.set_item("report", report)?;
    Ok(d)
}

/// Coherent orientation of a mesh (see `curvest.orient` for the documentation).
#[pyfunction]
pub(crate) fn orient<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let mesh = mesh_from(&vertices, &faces)?;
    let (triangles, report, non_orientable) = py.detach(|| {
        let o = curvest::geometry::orient::orient(&mesh, &Topology::new(&mesh));
        (o.mesh.triangles.clone(), o.report, o.non_orientable_vertex)
    });
    let d = PyDict::new(py);
    d.set_item("faces", faces_to_array(py, &triangles))?;
    d.set_item("faces_flipped", report.faces_flipped)?;
    d.set_item("components", report.components)?;
    d.set_item("closed_components", report.closed_components)?;
    d.set_item(
        "non_orientable_components",
        report.non_orientable_components,
    )?;
    d.set_item("seam_edges", report.seam_edges)?;
    d.set_item("non_orientable", PyArray1::from_slice(py, &non_orientable))?;
    Ok(d)
}
