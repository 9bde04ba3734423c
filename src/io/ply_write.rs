//! The PLY writer: the mesh or cloud, per-vertex curvature as float properties, and colours.

use super::colormap::mean_curvature_colors;
use super::csv::{CONTRACT_COLUMNS, DERIVATIVE_COLUMNS};
use super::error::WriteError;
use crate::field::{CurvatureField, Status};
use crate::geometry::{Point3, PointCloud, TriMesh, Vec3};
use std::io::{self, Write};
use std::path::Path;

/// How [`write_ply`] encodes the body.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlyEncoding {
    /// `format ascii 1.0`; numbers in shortest round-trip form.
    Ascii,
    /// `format binary_little_endian 1.0` (the default: compact and fast).
    #[default]
    BinaryLittleEndian,
}

/// What [`write_ply`] writes besides the per-vertex values: positions, optional triangles and
/// optional normals.
#[derive(Clone, Copy, Debug)]
pub struct PlyGeometry<'a> {
    /// Vertex positions, `#V`.
    pub positions: &'a [Point3],
    /// Triangles (empty for a cloud).
    pub triangles: &'a [[u32; 3]],
    /// Optional per-vertex normals, `#V`.
    pub normals: Option<&'a [Vec3]>,
}

impl<'a> PlyGeometry<'a> {
    /// A mesh without normals.
    pub fn mesh(mesh: &'a TriMesh) -> Self {
        Self {
            positions: &mesh.positions,
            triangles: &mesh.triangles,
            normals: None,
        }
    }

    /// A cloud with its normals, if it has them.
    pub fn cloud(cloud: &'a PointCloud) -> Self {
        Self {
            positions: &cloud.positions,
            triangles: &[],
            normals: cloud.normals.as_deref(),
        }
    }
}

/// `x` as `f32`, a finite value beyond `f32`'s range clamped to `±f32::MAX`, a non-finite one 0.
fn to_f32(x: f64) -> f32 {
    if !x.is_finite() {
        return 0.0;
    }
    (x as f32).clamp(-f32::MAX, f32::MAX)
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// A PLY property name: whitespace (not allowed in a name) becomes `_`.
fn property_name(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect()
}

/// Writes a PLY file.
///
/// Vertex properties, in order: `double x, y, z`; `float nx, ny, nz` when normals are given;
/// when a field is given, `float` `k1 k2 mean gauss d1x d1y d1z d2x d2y d2z`, then
/// `dk_111 dk_112 dk_122 dk_222` when it has derivatives, then each diagnostics column by name
/// (whitespace replaced by `_`) and the standard errors `se_k1 .. se_angle` when the field has
/// them ([`CurvatureField::extra_columns`]), then `uchar estimated` (1 where the vertex has an estimate, 0
/// where it has none: its values are then written as 0, PLY having no empty field),
/// `uchar status` ([`crate::field::Status::code`]; a header comment
/// `comment status 0 ok 1 insufficient-neighbours ...` names the codes) and
/// `uchar red green blue` from [`super::colormap`]. Faces as `list uchar int vertex_indices`.
/// Missing or non-finite values are written as 0; nothing written is NaN or infinite.
///
/// Positions are written as `double`, so reading the file back gives the same positions
/// bit for bit and in the same order.
///
/// ```
/// use curvest::geometry::{Point3, TriMesh};
/// use curvest::io::{load_bytes, write_ply, Format, LoadOptions, PlyEncoding, PlyGeometry, Shape};
/// let m = TriMesh::new(
///     vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.)],
///     vec![[0, 1, 2]],
/// ).unwrap();
/// let mut out = Vec::new();
/// write_ply(&mut out, &PlyGeometry::mesh(&m), None, PlyEncoding::BinaryLittleEndian).unwrap();
/// let back = load_bytes(&out, Format::Ply, "t.ply".as_ref(), &LoadOptions::default()).unwrap();
/// assert_eq!(back.shape, Shape::Mesh(m));
/// ```
pub fn write_ply(
    w: impl Write,
    geometry: &PlyGeometry<'_>,
    field: Option<&CurvatureField>,
    encoding: PlyEncoding,
) -> io::Result<()> {
    let nv = geometry.positions.len();
    if let Some(n) = geometry.normals {
        if n.len() != nv {
            return Err(invalid(format!("{} normals for {nv} vertices", n.len())));
        }
    }
    if let Some(bad) = geometry
        .triangles
        .iter()
        .flatten()
        .find(|&&i| i as usize >= nv || i > i32::MAX as u32)
    {
        return Err(invalid(format!("triangle index {bad} out of range")));
    }
    // Float columns after the positions and normals: (name, per-vertex value).
    let mut names: Vec<String> = Vec::new();
    let mut colors = Vec::new();
    let mut extra = Vec::new();
    if let Some(f) = field {
        if f.len() != nv {
            return Err(invalid(format!(
                "{} curvature rows for {nv} vertices",
                f.len()
            )));
        }
        if f.status.len() != nv {
            return Err(invalid(format!(
                "{} status rows for {nv} vertices",
                f.status.len()
            )));
        }
        names.extend(CONTRACT_COLUMNS.iter().map(|s| s.to_string()));
        if let Some(d) = &f.derivatives {
            if d.len() != nv {
                return Err(invalid("derivative rows do not match the vertices".into()));
            }
            names.extend(DERIVATIVE_COLUMNS.iter().map(|s| s.to_string()));
        }
        extra = f.extra_columns();
        for c in &extra {
            if c.values.len() != nv {
                return Err(invalid(format!("column `{}` has the wrong length", c.name)));
            }
            names.push(property_name(&c.name));
        }
        colors = mean_curvature_colors(f);
    }
    let mut w = io::BufWriter::new(w);
    writeln!(w, "ply")?;
    writeln!(
        w,
        "format {} 1.0",
        match encoding {
            PlyEncoding::Ascii => "ascii",
            PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        }
    )?;
    writeln!(
        w,
        "comment written by curvest {}",
        env!("CARGO_PKG_VERSION")
    )?;
    if field.is_some() {
        let codes: Vec<String> = Status::ALL
            .iter()
            .map(|s| format!("{} {}", s.code(), s.name()))
            .collect();
        writeln!(w, "comment status {}", codes.join(" "))?;
    }
    writeln!(w, "element vertex {nv}")?;
    for c in ["x", "y", "z"] {
        writeln!(w, "property double {c}")?;
    }
    if geometry.normals.is_some() {
        for c in ["nx", "ny", "nz"] {
            writeln!(w, "property float {c}")?;
        }
    }
    for n in &names {
        writeln!(w, "property float {n}")?;
    }
    if field.is_some() {
        for c in ["estimated", "status", "red", "green", "blue"] {
            writeln!(w, "property uchar {c}")?;
        }
    }
    if !geometry.triangles.is_empty() {
        writeln!(w, "element face {}", geometry.triangles.len())?;
        writeln!(w, "property list uchar int vertex_indices")?;
    }
    writeln!(w, "end_header")?;

    let mut row: Vec<f64> = Vec::with_capacity(names.len());
    for i in 0..nv {
        row.clear();
        let mut estimated = 0u8;
        let mut status = 0u8;
        if let Some(f) = field {
            status = f.status[i].code();
            match &f.values[i] {
                Some(p) => {
                    estimated = 1;
                    row.extend([
                        p.k1,
                        p.k2,
                        p.mean(),
                        p.gauss(),
                        p.d1.x,
                        p.d1.y,
                        p.d1.z,
                        p.d2.x,
                        p.d2.y,
                        p.d2.z,
                    ]);
                }
                None => row.extend([0.0; 10]),
            }
            if let Some(d) = &f.derivatives {
                row.extend(d[i].map(|d| d.c).unwrap_or([0.0; 4]));
            }
            row.extend(extra.iter().map(|c| c.values[i].unwrap_or(0.0)));
            for x in row.iter_mut() {
                if !x.is_finite() {
                    *x = 0.0;
                }
            }
        }
        let p = geometry.positions[i];
        let n = geometry.normals.map(|n| n[i]);
        match encoding {
            PlyEncoding::Ascii => {
                let mut first = true;
                let mut num = |w: &mut io::BufWriter<_>, x: f64| -> io::Result<()> {
                    if !first {
                        w.write_all(b" ")?;
                    }
                    first = false;
                    super::csv::write_f64(w, if x.is_finite() { x } else { 0.0 })
                };
                for x in [p.x, p.y, p.z] {
                    num(&mut w, x)?;
                }
                if let Some(n) = n {
                    for x in [n.x, n.y, n.z] {
                        num(&mut w, to_f32(x) as f64)?;
                    }
                }
                for &x in &row {
                    num(&mut w, to_f32(x) as f64)?;
                }
                if field.is_some() {
                    let c = colors[i];
                    write!(w, " {estimated} {status} {} {} {}", c[0], c[1], c[2])?;
                }
                w.write_all(b"\n")?;
            }
            PlyEncoding::BinaryLittleEndian => {
                for x in [p.x, p.y, p.z] {
                    w.write_all(&x.to_le_bytes())?;
                }
                if let Some(n) = n {
                    for x in [n.x, n.y, n.z] {
                        w.write_all(&to_f32(x).to_le_bytes())?;
                    }
                }
                for &x in &row {
                    w.write_all(&to_f32(x).to_le_bytes())?;
                }
                if field.is_some() {
                    let c = colors[i];
                    w.write_all(&[estimated, status, c[0], c[1], c[2]])?;
                }
            }
        }
    }
    for t in geometry.triangles {
        match encoding {
            PlyEncoding::Ascii => writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?,
            PlyEncoding::BinaryLittleEndian => {
                w.write_all(&[3])?;
                for &i in t {
                    w.write_all(&(i as i32).to_le_bytes())?;
                }
            }
        }
    }
    w.flush()
}

/// [`write_ply`] to a file (created or truncated).
pub fn write_ply_path(
    path: impl AsRef<Path>,
    geometry: &PlyGeometry<'_>,
    field: Option<&CurvatureField>,
    encoding: PlyEncoding,
) -> Result<(), WriteError> {
    let path = path.as_ref();
    let err = |error| WriteError {
        path: path.to_path_buf(),
        error,
    };
    let f = std::fs::File::create(path).map_err(err)?;
    write_ply(f, geometry, field, encoding).map_err(err)
}
