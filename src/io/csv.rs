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

/// Appends the text of a finite `f64` to `out` so that parsing it gives the same bits back, in
/// the shortest form (plain notation for magnitudes in `[1e-5, 1e16)` and zero, scientific
/// otherwise, no trailing `.0`); nothing for a non-finite one.
///
/// The digits are Ryu's (U. Adams, "Ryū: fast float-to-string conversion", PLDI 2018: the
/// shortest decimal that rounds to the same double), through the `ryu` crate, which switches
/// to scientific notation at the same magnitudes as Rust's `{}` / `{:e}`; the `.0` that `ryu`
/// appends to integral values is cut. The text is then what `"{x}"` (or `"{x:e}"` outside
/// `[1e-5, 1e16)`) prints, except where two shortest decimals are equally near `x` (a double
/// half-way between them, about 1 in 15,000 random bit patterns, at magnitudes above 1e13):
/// Ryu takes the even last digit, the standard library the upper one; both parse to `x`.
#[inline]
pub(crate) fn push_f64(out: &mut Vec<u8>, digits: &mut ryu::Buffer, x: f64) {
    if !x.is_finite() {
        return;
    }
    let s = digits.format_finite(x).as_bytes();
    out.extend_from_slice(s.strip_suffix(b".0").unwrap_or(s));
}

/// [`push_f64`] to a writer.
pub(crate) fn write_f64(w: &mut impl Write, x: f64) -> io::Result<()> {
    if !x.is_finite() {
        return Ok(());
    }
    let mut digits = ryu::Buffer::new();
    let s = digits.format_finite(x).as_bytes();
    w.write_all(s.strip_suffix(b".0").unwrap_or(s))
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
/// Numbers round-trip exactly (the shortest representation of the `f64`, as `"{}"` prints it,
/// from Ryu's digits). Rows are formatted in blocks of 8,192 under rayon and
/// written in order with one `write_all` per block (so `w` needs no buffering of its own); the
/// text is the same for any number of threads.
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
    let mut w = w;
    let mut header: Vec<&str> = CONTRACT_COLUMNS.to_vec();
    if field.derivatives.is_some() {
        header.extend(DERIVATIVE_COLUMNS);
    }
    header.push(STATUS_COLUMN);
    header.extend(extra.iter().map(|c| c.name.as_str()));
    let mut line = header.join(",");
    line.push('\n');
    w.write_all(line.as_bytes())?;
    // Blocks of rows are formatted in parallel, each into its own reused buffer, and written
    // in order: the bytes do not depend on the thread count, and memory stays at a few blocks.
    use rayon::prelude::*;
    let blocks = rows.div_ceil(CSV_BLOCK_ROWS);
    let batch = rayon::current_num_threads().max(1) * 2;
    let mut buffers: Vec<Vec<u8>> = vec![Vec::new(); batch.min(blocks)];
    let mut start = 0;
    while start < blocks {
        let end = (start + batch).min(blocks);
        buffers[..end - start]
            .par_iter_mut()
            .enumerate()
            .for_each(|(k, buf)| {
                buf.clear();
                let first = (start + k) * CSV_BLOCK_ROWS;
                let mut digits = ryu::Buffer::new();
                for i in first..(first + CSV_BLOCK_ROWS).min(rows) {
                    push_row(buf, &mut digits, field, &extra, i);
                }
            });
        for buf in &buffers[..end - start] {
            w.write_all(buf)?;
        }
        start = end;
    }
    w.flush()
}

/// Rows per block of [`write_csv`]: about 2 MB of text for the contract's columns.
const CSV_BLOCK_ROWS: usize = 8192;

/// Appends row `i` of `field` (lengths already checked) to `out`.
fn push_row(
    out: &mut Vec<u8>,
    digits: &mut ryu::Buffer,
    field: &CurvatureField,
    extra: &[std::borrow::Cow<'_, crate::field::Column>],
    i: usize,
) {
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
                    out.push(b',');
                }
                push_f64(out, digits, *x);
            }
        }
        None => out.extend_from_slice(b",,,,,,,,,"),
    }
    if let Some(d) = &field.derivatives {
        match &d[i] {
            Some(d) => {
                for x in d.c {
                    out.push(b',');
                    push_f64(out, digits, x);
                }
            }
            None => out.extend_from_slice(b",,,,"),
        }
    }
    out.push(b',');
    out.extend_from_slice(field.status[i].name().as_bytes());
    for c in extra {
        out.push(b',');
        if let Some(x) = c.values[i] {
            push_f64(out, digits, x);
        }
    }
    out.push(b'\n');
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{Column, PrincipalCurvatures, Status};
    use crate::geometry::Vec3;

    /// SplitMix64 (Steele, Lea and Flood 2014), a fixed stream of test bit patterns.
    fn splitmix(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// The text `"{}"` (or `"{:e}"` outside `[1e-5, 1e16)`) gives, the writer's contract.
    fn std_text(x: f64) -> String {
        let a = x.abs();
        if a == 0.0 || (1e-5..1e16).contains(&a) {
            format!("{x}")
        } else {
            format!("{x:e}")
        }
    }

    /// Every finite double parses back to its own bits, and the text is the standard
    /// library's: random bit patterns over the whole range (every exponent), random values of
    /// the magnitudes curvature takes, the switches to scientific notation and their
    /// neighbours, integers, signed zeros, subnormals and the extremes.
    #[test]
    fn floats_round_trip_and_match_the_standard_text() {
        let mut state = 7;
        let mut values = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1e-5,
            1e16,
            123456789.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            f64::EPSILON,
            5e-324,
            -5e-324,
        ];
        for edge in [1e-5f64, 1e16, 1e15, 1e-4] {
            values.extend([edge, edge.next_up(), edge.next_down()]);
        }
        for _ in 0..50_000 {
            let bits = splitmix(&mut state);
            values.push(f64::from_bits(bits));
            let u = (bits >> 11) as f64 / (1u64 << 53) as f64;
            values.push((u - 0.5) * 10f64.powi((bits % 13) as i32 - 6));
            values.push(((bits >> 20) % 100_000) as f64 - 50_000.0);
        }
        let mut out = Vec::new();
        let mut digits = ryu::Buffer::new();
        let (mut checked, mut ties) = (0, 0);
        for x in values.into_iter().filter(|x| x.is_finite()) {
            out.clear();
            push_f64(&mut out, &mut digits, x);
            let text = std::str::from_utf8(&out).unwrap();
            let back: f64 = text.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{text}");
            // Where two shortest decimals are equally near (the double lies half-way between
            // them, seen at magnitudes above 1e13), Ryu takes the even last digit and the
            // standard library the upper one: both are as short and both parse to `x`.
            let std = std_text(x);
            if text != std {
                assert_eq!(text.len(), std.len(), "{text} against {std}");
                assert_eq!(std.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{std}");
                ties += 1;
            }
            checked += 1;
        }
        assert!(checked > 140_000);
        assert!(ties * 1000 < checked, "{ties} ties in {checked}");
        out.clear();
        push_f64(&mut out, &mut digits, f64::NAN);
        push_f64(&mut out, &mut digits, f64::INFINITY);
        assert!(out.is_empty(), "non-finite values write nothing");
    }

    /// More rows than one block, with derivatives-free rows, missing rows and a diagnostics
    /// column: the same bytes on 1 and 3 threads, and each row as the row formatter alone
    /// writes it.
    #[test]
    fn blocks_are_written_in_order_for_any_thread_count() {
        let rows = 2 * CSV_BLOCK_ROWS + 17;
        let mut state = 3;
        let mut r = || (splitmix(&mut state) >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let results = (0..rows)
            .map(|i| {
                if i % 1000 == 999 {
                    Err(Status::NoNormal)
                } else {
                    let d1 = Vec3::new(r(), r(), r()).normalize();
                    Ok(PrincipalCurvatures {
                        k1: 1.0 + r(),
                        k2: r(),
                        d1,
                        d2: d1.cross(&Vec3::z()).normalize(),
                    })
                }
            })
            .collect();
        let mut field = CurvatureField::from_results(results);
        field.diagnostics.push(Column {
            name: "iterations".into(),
            length_power: 0,
            values: (0..rows)
                .map(|i| (i % 7 != 0).then_some(i as f64))
                .collect(),
        });
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut out = Vec::new();
            pool.install(|| write_csv(&mut out, &field)).unwrap();
            out
        };
        let one = run(1);
        assert_eq!(one, run(3));
        let text = String::from_utf8(one).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), rows + 1);
        let mut digits = ryu::Buffer::new();
        for i in [0, CSV_BLOCK_ROWS - 1, CSV_BLOCK_ROWS, 999, rows - 1] {
            let mut row = Vec::new();
            push_row(&mut row, &mut digits, &field, &field.extra_columns(), i);
            assert_eq!(
                format!("{}\n", lines[i + 1]).as_bytes(),
                &row[..],
                "row {i}"
            );
        }
        assert!(lines[1000].starts_with(",,,,,,,,,,no-normal,"));
    }
}
