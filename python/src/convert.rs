//! numpy arrays to the crate's types and back, with the checks that turn bad arrays into a
//! `ValueError` naming the array, the element and the problem.

use curvest::field::CurvatureField;
use curvest::geometry::{Point3, Vec3};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The rows of an `(n, 3)` float array, every entry finite.
fn rows3(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; 3]>> {
    let v = a.as_array();
    let (n, m) = v.dim();
    if m != 3 {
        return Err(PyValueError::new_err(format!(
            "{name}: shape ({n}, {m}), expected (n, 3)"
        )));
    }
    let mut out = Vec::with_capacity(n);
    for (i, row) in v.outer_iter().enumerate() {
        let r = [row[0], row[1], row[2]];
        if let Some(c) = r.iter().position(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "{name}[{i}, {c}] is {}, not a finite number",
                r[c]
            )));
        }
        out.push(r);
    }
    Ok(out)
}

/// Positions from an `(n, 3)` float array (at least one row).
pub fn points_from(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Point3>> {
    let rows = rows3(name, a)?;
    if rows.is_empty() {
        return Err(PyValueError::new_err(format!("{name}: no rows")));
    }
    Ok(rows.into_iter().map(Point3::from).collect())
}

/// Vectors from an `(n, 3)` float array.
pub fn vectors_from(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Vec3>> {
    Ok(rows3(name, a)?.into_iter().map(Vec3::from).collect())
}

/// Triangles from an `(m, 3)` integer array whose entries index `0..n`.
pub fn faces_from(a: &PyReadonlyArray2<'_, i64>, n: usize) -> PyResult<Vec<[u32; 3]>> {
    let v = a.as_array();
    let (rows, m) = v.dim();
    if m != 3 {
        return Err(PyValueError::new_err(format!(
            "faces: shape ({rows}, {m}), expected (m, 3) (triangles)"
        )));
    }
    let mut out = Vec::with_capacity(rows);
    for (f, row) in v.outer_iter().enumerate() {
        let mut t = [0u32; 3];
        for c in 0..3 {
            let x = row[c];
            if x < 0 || x as u64 >= n as u64 {
                return Err(PyValueError::new_err(format!(
                    "faces[{f}, {c}] is {x}, outside the {n} vertices (0..{n})"
                )));
            }
            t[c] = x as u32;
        }
        out.push(t);
    }
    Ok(out)
}

/// Indices from a 1-D integer array, each in `0..n`, strictly increasing.
pub fn indices_from(name: &str, a: &PyReadonlyArray1<'_, i64>, n: usize) -> PyResult<Vec<u32>> {
    let v = a.as_array();
    let mut out = Vec::with_capacity(v.len());
    for (k, &x) in v.iter().enumerate() {
        if x < 0 || x as u64 >= n as u64 {
            return Err(PyValueError::new_err(format!(
                "{name}[{k}] is {x}, outside the {n} vertices (0..{n})"
            )));
        }
        if let Some(&last) = out.last() {
            if x as u32 <= last {
                return Err(PyValueError::new_err(format!(
                    "{name}[{k}] is {x}, not above {name}[{}] = {last}: the indices must be \
                     strictly increasing",
                    k - 1
                )));
            }
        }
        out.push(x as u32);
    }
    Ok(out)
}

fn array_n3<'py>(
    py: Python<'py>,
    rows: impl ExactSizeIterator<Item = [f64; 3]>,
) -> Bound<'py, PyArray2<f64>> {
    let n = rows.len();
    let flat: Vec<f64> = rows.flatten().collect();
    Array2::from_shape_vec((n, 3), flat)
        .expect("n rows of 3")
        .into_pyarray(py)
}

/// Positions as an `(n, 3)` float array.
pub fn points_to_array<'py>(py: Python<'py>, p: &[Point3]) -> Bound<'py, PyArray2<f64>> {
    array_n3(py, p.iter().map(|x| [x.x, x.y, x.z]))
}

/// Vectors as an `(n, 3)` float array.
pub fn vectors_to_array<'py>(py: Python<'py>, p: &[Vec3]) -> Bound<'py, PyArray2<f64>> {
    array_n3(py, p.iter().map(|x| [x.x, x.y, x.z]))
}

/// Triangles as an `(m, 3)` int64 array.
pub fn faces_to_array<'py>(py: Python<'py>, t: &[[u32; 3]]) -> Bound<'py, PyArray2<i64>> {
    let flat: Vec<i64> = t.iter().flatten().map(|&i| i as i64).collect();
    Array2::from_shape_vec((t.len(), 3), flat)
        .expect("m rows of 3")
        .into_pyarray(py)
}

/// A field as a dict of numpy arrays: `k1, k2, mean, gauss` (n,), `d1, d2` (n, 3), NaN where
/// a vertex has no estimate (the CSV's empty fields); `status` (list of names);
/// `derivatives` ((n, 4), `[C111, C112, C122, C222]`, or None); `diagnostics` (dict of name to
/// (n,) array, NaN for a missing value: the CSV's columns after `status`, the method's
/// diagnostics and, with the adaptive support, the standard errors and bias bounds). Only the
/// rows in `rows` when given.
pub fn field_to_dict<'py>(
    py: Python<'py>,
    field: &CurvatureField,
    rows: Option<&[u32]>,
) -> PyResult<Bound<'py, PyDict>> {
    let idx: Vec<usize> = match rows {
        Some(r) => r.iter().map(|&i| i as usize).collect(),
        None => (0..field.len()).collect(),
    };
    let nan3 = [f64::NAN; 3];
    let pick = |f: &dyn Fn(&curvest::field::PrincipalCurvatures) -> f64| {
        PyArray1::from_iter(
            py,
            idx.iter()
                .map(|&i| field.values[i].as_ref().map_or(f64::NAN, f)),
        )
    };
    let out = PyDict::new(py);
    out.set_item("k1", pick(&|p| p.k1))?;
    out.set_item("k2", pick(&|p| p.k2))?;
    out.set_item("mean", pick(&|p| p.mean()))?;
    out.set_item("gauss", pick(&|p| p.gauss()))?;
    out.set_item(
        "d1",
        array_n3(
            py,
            idx.iter()
                .map(|&i| field.values[i].as_ref().map_or(nan3, |p| p.d1.into())),
        ),
    )?;
    out.set_item(
        "d2",
        array_n3(
            py,
            idx.iter()
                .map(|&i| field.values[i].as_ref().map_or(nan3, |p| p.d2.into())),
        ),
    )?;
    out.set_item(
        "status",
        idx.iter()
            .map(|&i| field.status[i].name())
            .collect::<Vec<_>>(),
    )?;
    match &field.derivatives {
        Some(d) => {
            let flat: Vec<f64> = idx
                .iter()
                .flat_map(|&i| d[i].map_or([f64::NAN; 4], |x| x.c))
                .collect();
            out.set_item(
                "derivatives",
                Array2::from_shape_vec((idx.len(), 4), flat)
                    .expect("n rows of 4")
                    .into_pyarray(py),
            )?;
        }
        None => out.set_item("derivatives", py.None())?,
    }
    let diag = PyDict::new(py);
    for c in &field.extra_columns() {
        diag.set_item(
            &c.name,
            PyArray1::from_iter(py, idx.iter().map(|&i| c.values[i].unwrap_or(f64::NAN))),
        )?;
    }
    out.set_item("diagnostics", diag)?;
    Ok(out)
}
