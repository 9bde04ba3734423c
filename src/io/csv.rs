//! The CSV writer (DESIGN.md §2).

use super::error::WriteError;
use crate::field::CurvatureField;
use std::io::{self, Write};
use std::path::Path;

/// The contract's first ten columns.
pub const CONTRACT_COLUMNS: [&str; 10] = [
    "k1", "k2", "mean", "gauss", "d1x", "d1y", "d1z", "d2x", "d2y", "d2z",
];

/// The derivative columns, `CurvatureDerivative::c` in order.
pub const DERIVATIVE_COLUMNS: [&str; 4] = ["dk_111", "dk_112", "dk_122", "dk_222"];

/// Writes a finite `f64` so that parsing it gives the same bits back, in the shortest form
/// (plain notation for moderate magnitudes, scientific otherwise); nothing for a non-finite one.
pub(crate) fn write_f64(w: &mut impl Write, x: f64) -> io::Result<()> {
    if !x.is_finite() {
        return Ok(());
    }
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        write!(w, "{x}")
    } else {
        write!(w, "{x:e}")
    }
}

fn check_len(name: &str, len: usize, rows: usize) -> io::Result<()> {
    if len != rows {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("column `{name}` has {len} values for {rows} rows"),
        ));
    }
    Ok(())
}

/// The name of the per-vertex status column ([`crate::field::Status::name`] per row).
pub const STATUS_COLUMN: &str = "status";

/// Writes `field` as CSV: the header
/// `k1,k2,mean,gauss,d1x,d1y,d1z,d2x,d2y,d2z`, then `dk_111,dk_112,dk_122,dk_222` when the field
/// has derivatives, then `status` (the vertex's [`crate::field::Status::name`]: `ok`, or why
/// it has no estimate or how it got one), then every diagnostics column by name, then
/// `se_k1,se_k2,se_mean,se_gauss,se_angle` when the field has standard errors
/// ([`CurvatureField::extra_columns`]); then one row
/// per vertex in input order. A vertex without an estimate (and any missing or non-finite
/// value) has empty fields.
/// Numbers round-trip exactly (`"{}"`-style shortest representation of the `f64`).
///
/// ```
/// use curvest::field::{CurvatureField, PrincipalCurvatures, Status};
/// use curvest::geometry::Vec3;
/// let p = PrincipalCurvatures { k1: 1.0, k2: 0.5, d1: Vec3::x(), d2: Vec3::y() };
/// let field = CurvatureField::from_results(vec![Ok(p), Err(Status::NoNormal)]);
/// let mut out = Vec::new();
/// curvest::io::write_csv(&mut out, &field).unwrap();
/// let text = String::from_utf8(out).unwrap();
/// let rows: Vec<&str> = text.lines().collect();
/// assert_eq!(rows[0], "k1,k2,mean,gauss,d1x,d1y,d1z,d2x,d2y,d2z,status");
/// assert_eq!(rows[1], "1,0.5,0.75,0.5,1,0,0,0,1,0,ok");
/// assert_eq!(rows[2], ",,,,,,,,,,no-normal");
/// ```
pub fn write_csv(w: impl Write, field: &CurvatureField) -> io::Result<()> {
    let rows = field.len();
    check_len("status", field.status.len(), rows)?;
    if let Some(d) = &field.derivatives {
        check_len("derivatives", d.len(), rows)?;
    }
    let extra = field.extra_columns();
    for c in &extra {
        check_len(&c.name, c.values.len(), rows)?;
        if c.name.contains([',', '"', '\n', '\r']) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("column name {:?} needs quoting in CSV", c.name),
            ));
        }
    }
    let mut w = io::BufWriter::new(w);
    let mut header: Vec<&str> = CONTRACT_COLUMNS.to_vec();
    if field.derivatives.is_some() {
        header.extend(DERIVATIVE_COLUMNS);
    }
    header.push(STATUS_COLUMN);
    header.extend(extra.iter().map(|c| c.name.as_str()));
    writeln!(w, "{}", header.join(","))?;
    for i in 0..rows {
        match &field.values[i] {
            Some(p) => {
                let v = [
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
                ];
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        w.write_all(b",")?;
                    }
                    write_f64(&mut w, *x)?;
                }
            }
            None => w.write_all(b",,,,,,,,,")?,
        }
        if let Some(d) = &field.derivatives {
            match &d[i] {
                Some(d) => {
                    for x in d.c {
                        w.write_all(b",")?;
                        write_f64(&mut w, x)?;
                    }
                }
                None => w.write_all(b",,,,")?,
            }
        }
        write!(w, ",{}", field.status[i].name())?;
        for c in &extra {
            w.write_all(b",")?;
            if let Some(x) = c.values[i] {
                write_f64(&mut w, x)?;
            }
        }
        w.write_all(b"\n")?;
    }
    w.flush()
}

/// [`write_csv`] to a file (created or truncated).
pub fn write_csv_path(path: impl AsRef<Path>, field: &CurvatureField) -> Result<(), WriteError> {
    let path = path.as_ref();
    let err = |error| WriteError {
        path: path.to_path_buf(),
        error,
    };
    let f = std::fs::File::create(path).map_err(err)?;
    write_csv(f, field).map_err(err)
}
